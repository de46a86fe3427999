//! The flower's organs: stamens, pistil, calyx, seed head and column, read back from the written
//! files and checked against direct evaluation of their control data; the tables that describe
//! them, and the ones that must be refused; and whether organs pass through each other.

mod common;
use common::*;
use florigen::animation::bloom::{self, PetalSchedule};
use florigen::geometry::bezier::{self, Resolution};
use florigen::geometry::tube::{self, TubeResolution};
use florigen::geometry::{intersect, lamina, organs, plant};
use florigen::gltf_reader::{self, Asset, Pose};
use florigen::names;
use florigen::species::{self, SpeciesTable};
use glam::{DVec3, Vec3};

fn table(name: &str) -> SpeciesTable {
    species::load(&table_path(name)).unwrap()
}

/// The first flower to open (None: the plant's only flower), for names of its parts.
fn first_flower(table: &SpeciesTable) -> Option<usize> {
    bloom::opening_flowers(table)[0].0
}

fn parent_of(asset: &Asset, child: usize) -> Option<usize> {
    (0..asset.nodes.len()).find(|&p| asset.nodes[p].children.contains(&child))
}

/// Node names each bundled flower must carry under `flower`, and how many stamens.
const ORGANS: [(&str, &[&str], usize); 5] = [
    ("tulip", &["pistil"], 6),
    ("lily", &["pistil"], 6),
    ("gardenia", &["pistil", "calyx"], 6),
    ("lotus", &["seed_head"], 60),
    ("orchid", &["column"], 0),
];

#[test]
fn every_flower_carries_its_organs_under_the_flower_node() {
    let (mut checked, mut expected) = (0, 0);
    for (name, organs, stamens) in ORGANS {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        // Every flower of the plant, buds included, carries them under its own node.
        let plant = plant::grow(&table(name), Resolution::default());
        for f in &plant.flowers {
            let flower = asset.node(&f.frame.name).unwrap();
            let stamen_names = (0..stamens).map(|i| format!("stamen.{i}"));
            for organ in organs.iter().map(|s| s.to_string()).chain(stamen_names) {
                let organ = f.part_name(&organ);
                let node = asset
                    .node(&organ)
                    .unwrap_or_else(|| panic!("{name}: no node {organ}"));
                assert_eq!(parent_of(&asset, node), Some(flower), "{name}: {organ}");
                checked += 1;
            }
            let extra = f.part_name(&format!("stamen.{stamens}"));
            assert!(asset.node(&extra).is_none(), "{name}");
        }
        expected += plant.flowers.len() * (organs.len() + stamens);
    }
    // At least one flower of each: (1 + 6) + (1 + 6) + (2 + 6) + (1 + 60) + 1.
    assert!(expected >= 90);
    assert_eq!(checked, expected);
    // No green collar: the tulip's receptacle is hidden.
    let tulip = gltf_reader::load(&glb("tulip")).unwrap();
    assert!(tulip.node("receptacle").is_none());
}

/// glTF's morph of node i in the flower frame, as f64.
fn morphed(asset: &Asset, pose: &Pose, node: usize) -> Vec<DVec3> {
    morphed_local(asset, pose, node)
        .into_iter()
        .map(|p| p.as_dvec3())
        .collect()
}

/// The paper's control-point interpolation: key data at time t on a schedule.
fn lerp_at<T: Copy>(
    keys: &[T; 3],
    s: &PetalSchedule,
    t: f64,
    lerp: impl Fn(&T, &T, f64) -> T,
) -> T {
    if t <= s.bud {
        keys[0]
    } else if t < s.opening {
        lerp(&keys[0], &keys[1], (t - s.bud) / (s.opening - s.bud))
    } else if t < s.bloom {
        lerp(&keys[1], &keys[2], (t - s.opening) / (s.bloom - s.opening))
    } else {
        keys[2]
    }
}

#[test]
fn stalks_and_anthers_morph_exactly_as_their_control_data_interpolate() {
    let res = TubeResolution::default();
    let mut checked = 0;
    for name in ["tulip", "lily", "gardenia", "lotus", "orchid"] {
        let table = table(name);
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let clip = asset.clip("bloom").unwrap();
        // The first flower to open, on the organ schedule of flower 0.
        let first = first_flower(&table);
        let schedule = bloom::organ_schedule(&table);
        // (node, key tube controls, key tip frames, tip node)
        let mut stalks = Vec::new();
        if let Some(a) = &table.flower.androecium {
            let keys = a.shapes.keys().map(|(_, p)| organs::stamen_key(a, 0, p));
            stalks.push((
                "stamen.0",
                keys.map(|k| k.0),
                keys.map(|k| k.1),
                "stamen.0.anther",
            ));
        }
        if let Some(g) = &table.flower.gynoecium {
            let keys = g.style.shapes.keys().map(|(_, p)| organs::style_key(g, p));
            if keys.iter().all(|k| k.0.is_some()) {
                let tubes = keys.map(|k| k.0.unwrap());
                stalks.push(("pistil.style", tubes, keys.map(|k| k.1), "pistil.stigma"));
            }
        }
        if let Some(c) = &table.flower.column {
            let keys = c.shapes.keys().map(|(_, p)| organs::column_key(c, p));
            stalks.push((
                "column",
                keys.map(|k| k.0),
                keys.map(|k| k.1),
                "column.anther_cap",
            ));
        }
        assert!(!stalks.is_empty(), "{name} has a stalk");
        for (node, tubes, frames, tip) in stalks {
            let part = |n: &str| asset.node(&names::in_flower(first, n)).unwrap();
            let (node, tip) = (part(node), part(tip));
            // The tip organ in its own frame, from the bud (frames are orthonormal at keys).
            let bud = morphed(&asset, &Pose::at(&asset, Some(clip), 0.0), tip);
            let local: Vec<DVec3> = bud
                .iter()
                .map(|p| {
                    let d = *p - frames[0].origin;
                    DVec3::new(d.dot(frames[0].x), d.dot(frames[0].y), d.dot(frames[0].z))
                })
                .collect();
            for k in 0..=30 {
                let t = clip.duration() as f64 * k as f64 / 30.0 + 0.011;
                let pose = Pose::at(&asset, Some(clip), t as f32);
                let want =
                    tube::tessellate(&lerp_at(&tubes, &schedule, t, |a, b, s| a.lerp(b, s)), res);
                let frame = lerp_at(&frames, &schedule, t, |a, b, s| a.lerp(b, s));
                let worst_tube = morphed(&asset, &pose, node)
                    .iter()
                    .zip(&want.positions)
                    .map(|(h, w)| (*h - w.as_dvec3()).length())
                    .fold(0.0, f64::max);
                let worst_tip = morphed(&asset, &pose, tip)
                    .iter()
                    .zip(&local)
                    .map(|(h, l)| (*h - frame.point(*l)).length())
                    .fold(0.0, f64::max);
                assert!(
                    worst_tube < 1e-5 && worst_tip < 1e-5,
                    "{name} at t={t:.2}: stalk off by {worst_tube:e} m, tip organ by {worst_tip:e} m"
                );
                checked += 1;
            }
        }
    }
    // Stamens of four species, the styles of the lily and the gardenia (the tulip's stigma is
    // sessile), the orchid's column.
    assert_eq!(checked, 31 * (4 + 2 + 1));
}

#[test]
fn multi_patch_lip_and_round_petals_morph_exactly_patch_by_patch() {
    let res = Resolution::default();
    let table = table("orchid");
    let asset = gltf_reader::load(&glb("orchid")).unwrap();
    let clip = asset.clip("bloom").unwrap();
    let schedules = bloom::schedules(&table);
    let per_patch = (res.nu + 1) * (res.nv + 1);
    let mut checked = 0;
    for (w, whorl) in table.flower.whorls.iter().enumerate() {
        let keys = [0, 1, 2].map(|k| lamina::blade_patches(whorl, k));
        let petal = names::in_flower(first_flower(&table), &names::petal(w, 0));
        let node = asset.node(&petal).unwrap();
        for k in 0..=24 {
            let t = clip.duration() as f64 * k as f64 / 24.0 + 0.017;
            let pose = Pose::at(&asset, Some(clip), t as f32);
            let got = morphed(&asset, &pose, node);
            assert_eq!(got.len(), per_patch * keys[0].len());
            for (m, _) in keys[0].iter().enumerate() {
                let patch = [keys[0][m], keys[1][m], keys[2][m]];
                let grid = lerp_at(&patch, &schedules[w][0], t, |a, b, s| {
                    bezier::lerp_grid(a, b, s)
                });
                for a in 0..=res.nu {
                    for b in 0..=res.nv {
                        let want =
                            bezier::eval(&grid, a as f64 / res.nu as f64, b as f64 / res.nv as f64);
                        let have = got[m * per_patch + a * (res.nv + 1) + b];
                        assert!(
                            (have - want).length() < 1e-5,
                            "orchid whorl {w} patch {m} t={t:.2}"
                        );
                    }
                }
                checked += 1;
            }
        }
    }
    // Sepals and petals are one patch each; the lip has its blade and five lobes.
    assert_eq!(checked, 25 * (1 + 1 + 6));
}

/// Distance of a point from the flower's axis (+Y of the flower frame).
fn off_axis(p: DVec3) -> f64 {
    DVec3::new(p.x, 0.0, p.z).length()
}

#[test]
fn stamens_spread_as_the_flower_opens_and_stay_when_the_petals_fall() {
    for name in ["lily", "lotus", "tulip"] {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let bloom = asset.clip("bloom").unwrap();
        let first = first_flower(&table(name));
        let part = |n: &str| asset.node(&names::in_flower(first, n)).unwrap();
        let (anther, stamen) = (part("stamen.0.anther"), part("stamen.0"));
        let reach = |clip, t: f32| {
            let pose = Pose::at(&asset, Some(clip), t);
            let m = glam::Mat4::from_scale_rotation_translation(
                pose.scale[stamen],
                pose.rotation[stamen],
                pose.translation[stamen],
            );
            morphed_local(&asset, &pose, anther)
                .into_iter()
                .map(|p| off_axis(m.transform_point3(p).as_dvec3()))
                .fold(0.0, f64::max)
        };
        let (bud, open) = (reach(bloom, 0.0), reach(bloom, bloom.duration()));
        assert!(
            open > 1.2 * bud,
            "{name}: anther reach {bud:.4} -> {open:.4} m"
        );
        let life = asset.clip("lifecycle").unwrap();
        let end = reach(life, life.duration());
        assert!(
            (end - open).abs() < 1e-6,
            "{name}: stamens stay open to the end: {open} vs {end}"
        );
        assert!(
            !life
                .channels
                .iter()
                .any(|c| c.node == stamen && c.path != gltf_reader::Path_::Weights),
            "{name}: the stamens do not fall"
        );
    }
}

#[test]
fn the_lotus_seed_head_stays_and_enlarges_after_its_petals_have_fallen() {
    let table = table("lotus");
    let head = table.flower.seed_head.as_ref().unwrap();
    let asset = gltf_reader::load(&glb("lotus")).unwrap();
    let node = asset.node("seed_head").unwrap();
    for clip_name in ["lifecycle", "fall_breeze"] {
        let clip = asset.clip(clip_name).unwrap();
        let scale_at = |t: f32| Pose::at(&asset, Some(clip), t).scale[node];
        assert_eq!(scale_at(0.0), Vec3::ONE, "{clip_name}");
        let grown = scale_at(clip.duration());
        assert!(
            (grown - Vec3::splat(head.fruit_scale as f32)).length() < 1e-5,
            "{clip_name}: {grown:?}"
        );
        // It only starts to grow once every petal has landed: at the start of growth the
        // petals are lower than the seed head's base.
        let track = clip.channels.iter().find(|c| c.node == node).unwrap();
        let start = track.times[track.times.len() - 2];
        let petals = lowest_vertices(&asset, Some(clip), start, |n| n.starts_with("petal."));
        let flower_y = Pose::at(&asset, Some(clip), start).world(&asset)[node]
            .transform_point3(Vec3::ZERO)
            .y;
        assert!(
            petals.iter().all(|(_, y)| *y < flower_y),
            "{clip_name}: a petal is still on the flower when the seed head starts to grow"
        );
    }
}

fn organ_problems(edit: impl Fn(&mut serde_json::Value)) -> Vec<String> {
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(table_path("lily")).unwrap()).unwrap();
    edit(&mut value);
    match species::parse(&value.to_string()) {
        Ok(_) => Vec::new(),
        Err(problems) => problems.iter().map(|p| p.to_string()).collect(),
    }
}

/// (the problem expected, the edit of the lily's table that causes it, what it is)
type RefusalCase = (&'static str, fn(&mut serde_json::Value), &'static str);

#[test]
fn impossible_organs_are_refused_with_field_and_expected_range() {
    let cases: [RefusalCase; 5] = [
        (
            "flower.androecium.count: must be in [1, 400] (got 0)",
            |v| v["flower"]["androecium"]["count"] = 0.into(),
            "zero stamens",
        ),
        (
            "flower.gynoecium.style.shapes.bud.length_m: the pistil reaches 0.2450 m: longer than the flower can hold in its bud shape; expected at most the longest bud petal, 0.1400 m",
            |v| v["flower"]["gynoecium"]["style"]["shapes"]["bud"]["length_m"] = 0.2.into(),
            "a style longer than the bud",
        ),
        (
            "flower.androecium.shapes.bloom.length_m: a stamen reaches",
            |v| v["flower"]["androecium"]["shapes"]["bloom"]["length_m"] = 0.3.into(),
            "a stamen longer than the open flower",
        ),
        (
            "flower.androecium.shapes: only a versatile anther swings",
            |v| v["flower"]["androecium"]["anther"]["attachment"] = "basifixed".into(),
            "a basifixed anther that swings",
        ),
        (
            "flower.gynoecium.style.shapes: a style is either absent",
            |v| v["flower"]["gynoecium"]["style"]["shapes"]["bud"]["length_m"] = 0.0.into(),
            "a style absent in bud only",
        ),
    ];
    for (want, edit, what) in cases {
        let problems = organ_problems(edit);
        assert!(
            problems.iter().any(|p| p.starts_with(want)),
            "{what}: expected {want:?}, got {problems:?}"
        );
    }
    assert_eq!(cases.len(), 5);
}

#[test]
fn a_refused_organ_block_names_the_file_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(table_path("tulip")).unwrap()).unwrap();
    value["flower"]["androecium"]["count"] = 0.into();
    let path = dir.path().join("bad_tulip.json");
    std::fs::write(&path, value.to_string()).unwrap();
    let out = florigen()
        .args(["build", "-o"])
        .arg(dir.path())
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("bad_tulip.json")
            && stderr.contains("flower.androecium.count: must be in [1, 400] (got 0)"),
        "{stderr}"
    );
    assert!(!dir.path().join("bad_tulip.glb").exists());
}

#[test]
fn a_table_without_organ_blocks_still_builds() {
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(table_path("lotus")).unwrap()).unwrap();
    let flower = value["flower"].as_object_mut().unwrap();
    for block in [
        "androecium",
        "gynoecium",
        "calyx",
        "seed_head",
        "column",
        "receptacle_visible",
    ] {
        flower.remove(block);
    }
    for whorl in flower["whorls"].as_array_mut().unwrap() {
        let whorl = whorl.as_object_mut().unwrap();
        whorl.remove("tip_round");
        whorl.remove("lobes");
    }
    let table = species::parse(&value.to_string()).unwrap();
    let geometry = plant::grow(&table, Resolution::default());
    assert!(geometry.organs.nodes.is_empty() && geometry.organs.meshes.is_empty());
    let (scene, _, _) = florigen::build::plant_scene("plain", &table, &Default::default()).unwrap();
    let receptacle = scene.node_index("receptacle").unwrap();
    assert!(scene.nodes[receptacle].mesh.is_some() && scene.node_index("stamen.0").is_none());
}

#[test]
fn no_organ_passes_through_another_from_bud_to_bloom() {
    let mut checked = 0;
    for name in SPECIES {
        let table = table(name);
        let geometry = plant::grow(&table, Resolution::default());
        for t in intersect::check_times(&table, 12) {
            let pairs =
                intersect::intersecting_pairs(&intersect::posed_organs(&table, &geometry, t));
            assert!(pairs.is_empty(), "{name} at t={t:.2}: {pairs:?}");
            checked += 1;
        }
    }
    // Every petal's and the organs' key times plus 12 samples between, per species.
    assert!(checked >= 20 * SPECIES.len(), "checked {checked} moments");
}

#[test]
fn the_check_finds_the_old_tangled_tulip_bud() {
    // The tulip's bud before its shapes were solved (tilt 6/4, curl -22, cup 11 mm): its tepals
    // overlapped their neighbours, 12 pairs in all.
    let mut table = table("tulip");
    for (whorl, tilt) in table.flower.whorls.iter_mut().zip([6.0, 4.0]) {
        let bud = &mut whorl.shapes.bud;
        (bud.tilt_deg, bud.curl_deg, bud.cup_m) = (tilt, -22.0, 0.011);
    }
    table.flower.whorls[1].shapes.bud.width_m = 0.025;
    let geometry = plant::grow(&table, Resolution::default());
    let pairs = intersect::intersecting_pairs(&intersect::posed_organs(&table, &geometry, 0.0));
    let petal_pairs = pairs
        .iter()
        .filter(|(a, b)| a.starts_with("petal.") && b.starts_with("petal."))
        .count();
    assert_eq!(petal_pairs, 12, "{pairs:?}");
}

/// A 5-8-13-21 double rose (whorls listed from the outside in), generated from the tulip's
/// table with its organs taken away. `nested`: written as a many-whorl table must be (see the
/// README, "Many whorls"): each inner whorl attached inside and above the one around it, more
/// upright at every key shape, and every petal narrower than its whorl's share of the ring
/// (width at most 0.75 · 2ρ·tan(180°/n), ρ the widest point's distance from the axis).
/// Otherwise the naive table: every whorl on the receptacle's ring with the same broad shapes.
fn double_rose(nested: bool) -> serde_json::Value {
    let text = std::fs::read_to_string(table_path("tulip")).unwrap();
    let mut t: serde_json::Value = serde_json::from_str(&text).unwrap();
    let flower = t["flower"].as_object_mut().unwrap();
    for organ in ["androecium", "gynoecium", "calyx", "seed_head", "column"] {
        flower.remove(organ);
    }
    flower.insert("receptacle_visible".into(), true.into());
    let shape = |length: f64, width: f64, tilt: f64, curl: f64, cup: f64| {
        serde_json::json!({ "length_m": length, "width_m": width, "widest_at": 0.6,
                            "cup_m": cup, "tilt_deg": tilt, "curl_deg": curl })
    };
    let colour = serde_json::json!({ "base": "#f4c6cc", "tip": "#d8344a", "vein": "#c02a40" });
    let mut whorls = Vec::new();
    for (w, n) in [5u32, 8, 13, 21].into_iter().enumerate() {
        let whorl = if nested {
            let (r, h) = (0.0056 - 0.0007 * w as f64, 0.0012 * w as f64);
            let length = [0.040, 0.036, 0.031, 0.026][w];
            // Bud, opening, bloom: (length, tilt).
            let keys = [
                (0.7 * length, [16.0, 12.0, 8.0, 5.0][w]),
                (0.9 * length, [30.0, 22.0, 14.0, 7.0][w]),
                (length, [74.0, 56.0, 38.0, 20.0][w]),
            ];
            let [bud, opening, bloom] = keys.map(|(l, tilt): (f64, f64)| {
                let rho = r + 0.6 * l * tilt.to_radians().sin();
                let share = 2.0 * rho * (std::f64::consts::PI / n as f64).tan();
                shape(l, 0.75 * share, tilt, 0.0, 0.0)
            });
            let phase = [0.0, 22.5, 7.0, 4.0][w];
            serde_json::json!({ "organ": "petal", "count": n, "phase_deg": phase,
                "attach_radius_m": r, "attach_height_m": h, "tip_round": 0.3, "color": colour,
                "shapes": { "bud": bud, "opening": opening, "bloom": bloom } })
        } else {
            serde_json::json!({ "organ": "petal", "count": n, "phase_deg": 17.0 * w as f64,
                "color": colour, "shapes": {
                    "bud": shape(0.03, 0.02, 10.0, -20.0, 0.004),
                    "opening": shape(0.035, 0.028, 30.0, -10.0, 0.005),
                    "bloom": shape(0.04, 0.034, 70.0, 10.0, 0.006) } })
        };
        whorls.push(whorl);
    }
    flower.insert("whorls".into(), whorls.into());
    t
}

#[test]
fn a_nested_double_rose_has_no_petal_through_another() {
    let table = species::parse(&double_rose(true).to_string()).unwrap();
    let counts: Vec<u32> = table.flower.whorls.iter().map(|w| w.count).collect();
    assert_eq!(counts, [5, 8, 13, 21]);
    let geometry = plant::grow(&table, Resolution::default());
    let mut checked = 0;
    for t in intersect::check_times(&table, 12) {
        let posed = intersect::posed_organs(&table, &geometry, t);
        assert_eq!(posed.len(), 47, "every petal posed");
        let pairs = intersect::intersecting_pairs(&posed);
        assert!(pairs.is_empty(), "rose at t={t:.2}: {pairs:?}");
        checked += 1;
    }
    // Every petal's three key times (jittered apart) and 12 samples between.
    assert!(checked > 3 * 47, "checked {checked} moments");
    assert!(florigen::build::check_petals_apart(&table, &geometry).is_ok());
}

#[test]
fn the_naive_double_rose_tangles_and_the_build_warns_naming_the_whorl() {
    let table = species::parse(&double_rose(false).to_string()).unwrap();
    let geometry = plant::grow(&table, Resolution::default());
    // At full bloom (the last whorl's bloom time), the petals overlap in and across whorls.
    let end = *intersect::check_times(&table, 0).last().unwrap();
    let pairs = intersect::intersecting_pairs(&intersect::posed_organs(&table, &geometry, end));
    let across = pairs
        .iter()
        .filter(|(a, b)| a.split('.').nth(1) != b.split('.').nth(1))
        .count();
    assert!(
        pairs.len() > 150 && across > 100,
        "{} pairs, {across} across whorls",
        pairs.len()
    );
    let err = florigen::build::check_petals_apart(&table, &geometry).unwrap_err();
    assert_eq!(err.field, "flower.whorls[0]", "{err}");
    assert!(err.message.contains("copies on one ring"), "{err}");
    // A build writes the file and warns, naming the file and the whorl.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rose.json");
    std::fs::write(&path, double_rose(false).to_string()).unwrap();
    let out = florigen()
        .args(["build", "-o"])
        .arg(dir.path())
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && dir.path().join("rose.glb").exists(),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!(
            "warning: {}: flower.whorls[0]: petals ",
            path.display()
        )),
        "{stderr}"
    );
    // The nested rose with its second whorl opening wider than the first (85° against 74°):
    // it passes through the whorl outside it, and the inner whorl is named.
    let mut value = double_rose(true);
    value["flower"]["whorls"][1]["shapes"]["bloom"]["tilt_deg"] = 85.0.into();
    let table = species::parse(&value.to_string()).unwrap();
    let geometry = plant::grow(&table, Resolution::default());
    let err = florigen::build::check_petals_apart(&table, &geometry).unwrap_err();
    assert_eq!(err.field, "flower.whorls[1]", "{err}");
    assert!(err.message.contains("of flower.whorls[0]"), "{err}");
}
