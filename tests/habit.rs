//! Whole-plant architecture (issue #10): leaf arrangements, several flowers on pedicels,
//! branches. No leaf passes through an axis, another leaf or a flower at any season stage and
//! nothing goes below the ground, for every bundled table and for generated ones (a 30-leaf
//! spiral, a 12-flower raceme, a branched shrub, a rosette on petioles); a raceme opens from
//! the bottom up, read back from the written file.

mod common;
use common::*;
use florigen::geometry::bezier::Resolution;
use florigen::geometry::intersect::{
    self, leaf_crossings, lowest_point, posed_flowers, posed_plant,
};
use florigen::geometry::plant::{self, PlantGeometry};
use florigen::species::{self, SpeciesTable};
use serde_json::{json, Value};

fn base(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(table_path(name)).unwrap()).unwrap()
}

fn parsed(value: &Value) -> SpeciesTable {
    species::parse(&serde_json::to_string(value).unwrap()).unwrap_or_else(|p| panic!("{p:?}"))
}

/// A lily stem with a spiral of 30 leaves and one terminal flower (the bundled lily's raceme
/// taken away).
fn spiral_of_30() -> Value {
    let mut t = base("lily");
    t.as_object_mut().unwrap().remove("habit");
    t["leaves"].as_object_mut().unwrap().remove("items");
    t["leaves"]["arrangement"] = json!({
        "kind": "spiral", "count": 30, "from_m": 0.04, "to_m": 0.5,
        "scale_from": 1.0, "scale_to": 0.6
    });
    t
}

/// A lily stem whose top fifth carries a 12-flower raceme (two buds at the tip) on nodding
/// pedicels, with a spiral of leaves below.
fn raceme_of_12() -> Value {
    let mut t = base("lily");
    t["leaves"].as_object_mut().unwrap().remove("items");
    t["leaves"]["arrangement"] = json!({
        "kind": "alternate", "count": 10, "from_m": 0.04, "to_m": 0.3, "divergence_deg": 137.5
    });
    t["flower"]["head_tilt_deg"] = json!(10);
    t["habit"] = json!({"flowers": {
        "kind": "raceme", "count": 12, "from": 0.55, "to": 1.0, "open_interval_s": 0.8,
        "unopened_buds": 2, "divergence_deg": 137.5,
        "pedicel": {"length_m": 0.06, "base_radius_m": 0.002, "top_radius_m": 0.0015,
                    "angle_deg": 50, "bend_deg": 50}
    }});
    t
}

/// A gardenia with five generated branches, each with whorls of three leaves and a flower at
/// its tip, opposite leaves on the main stem and its terminal flower.
fn branched_shrub() -> Value {
    let mut t = base("gardenia");
    t["leaves"].as_object_mut().unwrap().remove("items");
    t["leaves"]["arrangement"] = json!({
        "kind": "opposite", "count": 4, "from_m": 0.05, "to_m": 0.09, "scale_from": 0.8,
        "scale_to": 0.7
    });
    t["habit"] = json!({"branching": {
        "count": 4, "from": 0.35, "to": 0.8, "divergence_deg": 90,
        "axis": {"length_m": 0.3, "base_radius_m": 0.003, "top_radius_m": 0.002,
                 "angle_deg": 55, "bend_deg": -25},
        "length_scale_top": 0.7,
        "leaves": {"kind": "whorled", "per_node": 3, "count": 6, "from_m": 0.08, "to_m": 0.2,
                   "scale_from": 0.7, "scale_to": 0.6},
        "flower": true
    }});
    t
}

/// An orchid with a basal rosette of five leaves on short petioles.
fn rosette_on_petioles() -> Value {
    let mut t = base("orchid");
    t["leaves"].as_object_mut().unwrap().remove("items");
    t["leaves"]["arrangement"] = json!({
        "kind": "rosette", "count": 5, "from_m": 0.02, "to_m": 0.04
    });
    t["leaves"]["petiole"] = json!({
        "length_m": 0.02, "base_radius_m": 0.002, "top_radius_m": 0.0015, "angle_deg": 70,
        "bend_deg": 0
    });
    t
}

fn generated() -> Vec<(&'static str, Value)> {
    vec![
        ("spiral of 30", spiral_of_30()),
        ("raceme of 12", raceme_of_12()),
        ("branched shrub", branched_shrub()),
        ("rosette on petioles", rosette_on_petioles()),
    ]
}

/// Leaf poses of the `seasons` clip at and between its key shapes (mature, senescent weights).
const LEAF_STAGES: [[f64; 2]; 5] = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.5, 0.5], [0.0, 1.0]];
/// Flower poses of the `bloom` clip at its key shapes: bud, about to open, full bloom.
const FLOWER_STAGES: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];

/// Every crossing and the lowest point over every stage pair; returns the poses checked.
fn check_plant(label: &str, geometry: &PlantGeometry) -> usize {
    let mut checked = 0;
    for leaf in LEAF_STAGES {
        for flower in FLOWER_STAGES {
            let posed = posed_plant(geometry, leaf, flower);
            let crossings = leaf_crossings(geometry, &posed);
            assert!(
                crossings.is_empty(),
                "{label}: leaves at {leaf:?}, flowers at {flower:?}: {crossings:?}"
            );
            let low = lowest_point(&posed);
            assert!(
                low > -1e-4,
                "{label}: reaches {low} m at {leaf:?}/{flower:?}"
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn no_leaf_passes_through_an_axis_a_leaf_or_a_flower_in_bundled_tables() {
    let mut checked = 0;
    for name in SPECIES {
        let table = species::load(&table_path(name)).unwrap();
        let geometry = plant::grow(&table, Resolution::default());
        assert_eq!(
            geometry.leaves.placements.len(),
            table.leaf_count(),
            "{name}"
        );
        checked += check_plant(name, &geometry);
    }
    assert_eq!(checked, SPECIES.len() * 15);
}

#[test]
fn no_leaf_passes_through_an_axis_a_leaf_or_a_flower_in_generated_tables() {
    let mut checked = 0;
    for (label, value) in generated() {
        let table = parsed(&value);
        let geometry = plant::grow(&table, Resolution::default());
        assert!(geometry.leaves.placements.len() >= 5, "{label}");
        checked += check_plant(label, &geometry);
    }
    assert_eq!(checked, 4 * 15);
}

/// Every pair of flowers that pass through each other at a check time of the whole plant's
/// bloom (each flower on its own clock); returns the moments checked.
fn check_flowers(label: &str, table: &SpeciesTable, geometry: &PlantGeometry) -> usize {
    let mut checked = 0;
    for t in intersect::plant_check_times(table, 12) {
        let pairs = intersect::intersecting_pairs(&posed_flowers(table, geometry, t));
        assert!(pairs.is_empty(), "{label} at t = {t:.2}: {pairs:?}");
        checked += 1;
    }
    checked
}

#[test]
fn no_flower_passes_through_another_at_any_bloom_stage() {
    let mut plants = 0;
    let mut checked = 0;
    let bundled = SPECIES
        .iter()
        .map(|name| (name.to_string(), species::load(&table_path(name)).unwrap()));
    let generated = generated()
        .into_iter()
        .map(|(label, value)| (label.to_string(), parsed(&value)));
    for (label, table) in bundled.chain(generated) {
        let geometry = plant::grow(&table, Resolution::default());
        if geometry.flowers.len() < 2 {
            continue;
        }
        plants += 1;
        let moments = check_flowers(&label, &table, &geometry);
        // Every flower's key times and 12 samples between.
        assert!(moments > 12, "{label}: {moments} moments");
        checked += moments;
    }
    // The bundled lily, gardenia and orchid; the generated raceme, shrub and orchid rosette
    // (on the bundled orchid's spike).
    assert_eq!(plants, 6, "plants with several flowers");
    assert!(checked > 6 * 12, "checked {checked} moments");
}

/// An edit of a table under test.
type TableEdit = dyn Fn(&mut Value);

/// Each node's petiole is the table's petiole scaled from `petiole_scale_from` (lowest node) to
/// `petiole_scale_to` (highest), its blade at its tip; leaves on them still cross nothing; a
/// scale out of range, a scaled petiole past the longest allowed, or a scale without a petiole
/// is refused naming the field.
#[test]
fn petioles_take_their_length_node_by_node_from_the_arrangement() {
    let mut v = rosette_on_petioles();
    v["leaves"]["arrangement"]["petiole_scale_from"] = json!(1.5);
    v["leaves"]["arrangement"]["petiole_scale_to"] = json!(0.5);
    let table = parsed(&v);
    let g = plant::grow(&table, Resolution::default());
    let base = table.leaves.petiole.as_ref().unwrap().length_m;
    let expected = [1.5, 1.25, 1.0, 0.75, 0.5];
    assert_eq!(g.leaf_sites.len(), expected.len());
    for (i, site) in g.leaf_sites.iter().enumerate() {
        let axis = &g.axes[site.petiole.expect("a petiole")];
        let shape = &g.axis_shapes[axis.shape].shape;
        let length = shape.path.length();
        assert!(
            (length - base * expected[i]).abs() < 1e-9,
            "leaf {i}: petiole {length} m"
        );
        let tip = shape.tip(&axis.placement).origin;
        assert!((g.leaves.placements[i].translation - tip).length() < 1e-12);
    }
    let shapes: std::collections::BTreeSet<usize> = g
        .leaf_sites
        .iter()
        .map(|s| g.axes[s.petiole.unwrap()].shape)
        .collect();
    assert_eq!(shapes.len(), 5, "one petiole shape per length");
    assert_eq!(check_plant("graded petioles", &g), 15);
    let refused = |edit: &TableEdit| -> Vec<String> {
        let mut t = rosette_on_petioles();
        edit(&mut t);
        match species::parse(&t.to_string()) {
            Ok(_) => Vec::new(),
            Err(p) => p.iter().map(|p| p.to_string()).collect(),
        }
    };
    let cases: [(&TableEdit, &str); 3] = [
        (
            &|t| t["leaves"]["arrangement"]["petiole_scale_to"] = json!(5),
            "leaves.arrangement.petiole_scale_to",
        ),
        (
            &|t| {
                t["leaves"]["petiole"]["length_m"] = json!(0.6);
                t["leaves"]["arrangement"]["petiole_scale_from"] = json!(4);
            },
            "the longest petiole would be 2.4 m",
        ),
        (
            &|t| {
                t["leaves"].as_object_mut().unwrap().remove("petiole");
                t["leaves"]["arrangement"]["petiole_scale_from"] = json!(0.5);
            },
            "petiole scales need a petiole",
        ),
    ];
    for (edit, expected) in cases {
        let problems = refused(edit);
        assert!(
            problems.iter().any(|p| p.contains(expected)),
            "{expected}: {problems:?}"
        );
    }
}

/// The flower check can fail: flower 1 moved onto flower 0 and turned a little passes through
/// it.
#[test]
fn a_flower_through_another_is_found() {
    let table = parsed(&raceme_of_12());
    let mut geometry = plant::grow(&table, Resolution::default());
    let first = geometry.flowers[0].frame.clone();
    geometry.flowers[1].frame.translation = first.translation;
    geometry.flowers[1].frame.rotation = first.rotation * glam::DQuat::from_rotation_y(0.3);
    let end = *intersect::plant_check_times(&table, 0).last().unwrap();
    let pairs = intersect::intersecting_pairs(&posed_flowers(&table, &geometry, end));
    assert!(
        pairs.contains(&("flower.0".into(), "flower.1".into())),
        "{pairs:?}"
    );
}

/// The crossing test can fail: a leaf turned back across another (an X seen from the side)
/// and a leaf pushed through the stem are found.
#[test]
fn a_leaf_across_another_or_through_the_stem_is_found() {
    let table = parsed(&spiral_of_30());
    let mut geometry = plant::grow(&table, Resolution::default());
    let first = geometry.leaves.placements[1].clone();
    // Leaf 0 starts below leaf 1's tip and points back the way leaf 1 came: they cross.
    let tip = geometry.leaves.surfaces[1]
        .positions
        .iter()
        .map(|p| first.apply(p.as_dvec3()))
        .max_by(|a, b| {
            let out =
                |p: &glam::DVec3| (*p - first.translation).dot(first.rotation * glam::DVec3::X);
            out(a).total_cmp(&out(b))
        })
        .unwrap();
    let reach = (tip - first.translation).dot(first.rotation * glam::DVec3::X);
    geometry.leaves.placements[0].translation =
        first.translation + first.rotation * glam::DVec3::new(reach, 0.0, 0.0);
    geometry.leaves.placements[0].rotation =
        first.rotation * glam::DQuat::from_rotation_y(std::f64::consts::PI);
    geometry.leaves.placements[0].scale = first.scale;
    let posed = posed_plant(&geometry, [1.0, 0.0], [0.0, 0.0]);
    let crossings = leaf_crossings(&geometry, &posed);
    assert!(
        crossings.contains(&("leaf.0".into(), "leaf.1".into())),
        "{crossings:?}"
    );
    assert!(
        crossings.contains(&("leaf.0".into(), "stem".into())),
        "{crossings:?}"
    );
}

/// Distance along the stem, mod 360° azimuth and count per node follow each arrangement rule.
#[test]
fn arrangements_place_leaves_by_their_rule() {
    let azimuth = |g: &PlantGeometry, i: usize| {
        let x = g.leaves.placements[i].rotation * glam::DVec3::X;
        (-x.z).atan2(x.x).to_degrees()
    };
    let turn = |a: f64, b: f64| (b - a).rem_euclid(360.0);
    let mut t = base("tulip");
    t["stem"]["segments"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .for_each(|s| s["alpha_deg"] = json!(0));
    let cases = [
        ("spiral", None, 137.5, 1),
        ("distichous", None, 180.0, 1),
        ("opposite", None, 90.0, 2),
        ("whorled", Some(4), 45.0, 4),
    ];
    for (kind, per_node, divergence, per) in cases {
        let mut v = t.clone();
        v["leaves"].as_object_mut().unwrap().remove("items");
        v["leaves"]["arrangement"] = json!({"kind": kind, "count": 8, "from_m": 0.05, "to_m": 0.2});
        if let Some(n) = per_node {
            v["leaves"]["arrangement"]["per_node"] = json!(n);
        }
        let g = plant::grow(&parsed(&v), Resolution::default());
        assert_eq!(g.leaves.placements.len(), 8, "{kind}");
        let nodes = 8 / per;
        for j in 0..nodes {
            let first = j * per;
            let height = 0.05 + 0.15 * j as f64 / (nodes - 1) as f64;
            for m in 0..per {
                let i = first + m;
                let y = g.leaf_sites[i].attach.y;
                assert!(
                    (y - height).abs() < 1e-9,
                    "{kind} leaf {i}: {y} vs {height}"
                );
                let expected = (360.0 * m as f64 / per as f64).rem_euclid(360.0);
                let got = turn(azimuth(&g, first), azimuth(&g, i));
                assert!(
                    (got - expected).abs() < 1e-6 || (got - expected).abs() > 359.9,
                    "{kind} {i}"
                );
            }
            if j > 0 {
                let got = turn(azimuth(&g, first - per), azimuth(&g, first));
                assert!((got - divergence).abs() < 1e-6, "{kind} node {j}: {got}");
            }
        }
    }
}

/// Writes the 12-flower raceme table into `dir`, builds it there with the CLI and returns the
/// `.glb`'s path.
fn build_raceme(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("raceme.json");
    std::fs::write(&path, serde_json::to_string(&raceme_of_12()).unwrap()).unwrap();
    run_ok(
        florigen()
            .args(["build", path.to_str().unwrap(), "-o"])
            .arg(dir),
    );
    dir.join("raceme.glb")
}

#[test]
fn several_flowers_have_their_own_nodes_and_share_the_whorl_meshes() {
    let table = parsed(&raceme_of_12());
    let dir = tempfile::tempdir().unwrap();
    let file = build_raceme(dir.path());
    let (doc, _, _) = gltf::import(&file).unwrap();
    let names: Vec<&str> = doc.nodes().filter_map(|n| n.name()).collect();
    let mut unique = names.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "names are unique");
    assert!(!names.contains(&"flower"), "several flowers are numbered");
    let petals_per_flower: usize = table.flower.whorls.iter().map(|w| w.count as usize).sum();
    for k in 0..12 {
        for name in [
            format!("flower.{k}"),
            format!("pedicel.{k}"),
            format!("flower.{k}.petal.0.0"),
        ] {
            assert!(names.contains(&name.as_str()), "{name}");
        }
        let petals = names
            .iter()
            .filter(|n| n.starts_with(&format!("flower.{k}.petal.")))
            .count();
        assert_eq!(petals, petals_per_flower, "flower {k}");
    }
    for w in 0..table.flower.whorls.len() {
        let meshes: std::collections::BTreeSet<usize> = doc
            .nodes()
            .filter(|n| {
                n.name()
                    .is_some_and(|s| s.contains(&format!(".petal.{w}.")))
            })
            .map(|n| n.mesh().unwrap().index())
            .collect();
        assert_eq!(meshes.len(), 1, "whorl {w}: one mesh for every flower");
    }
    assert_eq!(validate(&[file])[0].errors, 0);
}

/// Reads the bloom weight of each flower's first outer petal from the written file: flower k
/// reaches full bloom before flower k + 1 starts to open, after the interval; the buds at the
/// tip never open.
#[test]
fn a_raceme_opens_from_the_bottom_up_and_its_tip_buds_stay_closed() {
    use florigen::gltf_reader;
    let dir = tempfile::tempdir().unwrap();
    let asset = gltf_reader::load(&build_raceme(dir.path())).unwrap();
    let clip = asset.clip("bloom").expect("bloom clip");
    let bloom_weight = |k: usize, t: f32| -> f32 {
        let node = asset.node(&format!("flower.{k}.petal.0.0")).unwrap();
        gltf_reader::Pose::at(&asset, Some(clip), t).weights[node][1]
    };
    let table = parsed(&raceme_of_12());
    let (interval, opening) = (0.8, table.flower.bloom.opening_s as f32);
    let end = clip.duration();
    let mut checked = 0;
    for k in 0..10 {
        let start = k as f32 * interval;
        // Before its own offset's opening time the flower has not begun its last phase.
        assert!(
            bloom_weight(k, start + opening - 0.05) < 1e-3,
            "flower {k} early"
        );
        assert!(bloom_weight(k, end) > 0.999, "flower {k} open at the end");
        if k > 0 {
            let t = start + opening + 0.3;
            assert!(
                bloom_weight(k - 1, t) > bloom_weight(k, t),
                "flower {} leads flower {k} at {t} s",
                k - 1
            );
        }
        checked += 1;
    }
    for k in 10..12 {
        for t in [0.0, end * 0.5, end] {
            assert_eq!(bloom_weight(k, t), 0.0, "bud {k} at {t}");
        }
        checked += 1;
    }
    assert_eq!(checked, 12);
}
