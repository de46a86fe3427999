//! The round peltate blade (the lotus leaf, `leaves.peltate`): analytic checks of its shape
//! (round, attached at its centre, normals unit and up, area π r²), its seams, the exactness of
//! its morphs, the refusals of tables that cannot be peltate, and a built file's leaves against
//! the control-point model.

mod common;
use common::*;
use florigen::geometry::bezier::{self, ControlGrid, Resolution};
use florigen::geometry::peltate::{self, RINGS, SECTORS};
use florigen::geometry::{plant, Surface};
use florigen::species::{LaminaShape, Senescence};
use glam::Vec3;
use std::f64::consts::PI;

fn disc(diameter: f64, cup: f64) -> LaminaShape {
    LaminaShape {
        length_m: diameter,
        width_m: diameter,
        widest_at: 0.5,
        cup_m: cup,
        groove: 0.0,
        fold_deg: 0.0,
        tilt_deg: 90.0,
        curl_deg: 0.0,
        curl_from: 0.0,
    }
}

/// Vertices of the rim: the last row of every outer-ring patch.
fn rim(surface: &Surface) -> Vec<Vec3> {
    let per = peltate::patch_resolution(Resolution::default());
    let per_patch = (per.nu + 1) * (per.nv + 1);
    let mut out = Vec::new();
    for sector in 0..SECTORS {
        let first = (sector * RINGS + RINGS - 1) * per_patch + per.nu * (per.nv + 1);
        out.extend_from_slice(&surface.positions[first..first + per.nv + 1]);
    }
    out
}

fn surface_of(shape: &LaminaShape, wave: f64) -> Surface {
    peltate::surface(&peltate::patches(shape, wave), Resolution::default())
}

#[test]
fn a_flat_peltate_blade_is_round_centred_on_its_attachment_with_area_pi_r_squared() {
    let r = 0.17;
    let s = surface_of(&disc(2.0 * r, 0.0), 0.0);
    let rim = rim(&s);
    assert_eq!(
        rim.len(),
        SECTORS * (peltate::patch_resolution(Resolution::default()).nv + 1)
    );
    for p in &rim {
        let radius = (p.x as f64).hypot(p.z as f64);
        assert!(
            (radius / r - 1.0).abs() < 1e-4,
            "rim point {p:?} at {radius} m"
        );
        assert!(p.y.abs() < 1e-7, "a level blade: {p:?}");
    }
    let mean: Vec3 = rim.iter().copied().sum::<Vec3>() / rim.len() as f32;
    assert!(
        mean.length() < 1e-6 * r as f32,
        "rim centred on the attachment: {mean:?}"
    );
    // The centre row of every inner patch is the attachment point, the origin.
    let per = peltate::patch_resolution(Resolution::default());
    let per_patch = (per.nu + 1) * (per.nv + 1);
    let mut centre = 0;
    for sector in 0..SECTORS {
        for j in 0..=per.nv {
            assert_eq!(s.positions[sector * RINGS * per_patch + j], Vec3::ZERO);
            centre += 1;
        }
    }
    assert_eq!(centre, SECTORS * (per.nv + 1));
    // Area against π r², less the polygon's shortfall on its rim chords (sin x / x, x = 2π/chords).
    let chords = (SECTORS * per.nv) as f64;
    let x = 2.0 * PI / chords;
    let want = PI * r * r * x.sin() / x;
    assert!(
        (s.area() / want - 1.0).abs() < 2e-3,
        "{} vs {want}",
        s.area()
    );
    assert!((s.area() / (PI * r * r) - 1.0).abs() < 0.01);
}

#[test]
fn a_cupped_blade_has_the_paraboloids_area_and_unit_normals_facing_up() {
    let (r, cup) = (0.17, 0.04);
    let s = surface_of(&disc(2.0 * r, cup), 0.0);
    // z = c ρ²/R² over the disc: area = π R⁴/(6c²)·((1 + 4c²/R²)^{3/2} − 1).
    let k = cup / (r * r);
    let want = PI / (6.0 * k * k) * ((1.0 + 4.0 * k * k * r * r).powf(1.5) - 1.0);
    assert!(want > PI * r * r * 1.03, "the cup adds area");
    assert!(
        (s.area() / want - 1.0).abs() < 0.01,
        "{} vs {want}",
        s.area()
    );
    // The rim stands `cup` above the centre.
    for p in rim(&s) {
        assert!((p.y as f64 - cup).abs() < 1e-6, "{p:?}");
    }
    // The waved mature blade: unit normals, facing up, and wound the way they face.
    let s = surface_of(&disc(2.0 * r, cup), 0.06);
    for n in &s.normals {
        assert!((n.length() - 1.0).abs() < 1e-5 && n.y > 0.5, "{n:?}");
    }
    let mut triangles = 0;
    for t in s.indices.chunks(3) {
        let [a, b, c] = [0, 1, 2].map(|k| s.positions[t[k] as usize]);
        let face = (b - a).cross(c - a);
        assert!(face.length() > 0.0, "degenerate triangle {t:?}");
        for &i in t {
            assert!(
                face.dot(s.normals[i as usize]) > 0.0,
                "triangle {t:?} wound against its normals"
            );
        }
        triangles += 1;
    }
    assert_eq!(triangles, s.indices.len() / 3);
    assert!(triangles > 1000, "{triangles}");
}

#[test]
fn the_young_blade_is_rolled_inwards_from_both_margins() {
    let mut young = disc(0.16, 0.0);
    young.curl_deg = 170.0;
    young.curl_from = 0.15;
    let flat = peltate::flat_patches(&young, 0.0);
    let width = |patches: &[ControlGrid]| {
        let s = peltate::surface(patches, Resolution::default());
        let xs = s.positions.iter().map(|p| p.x);
        xs.clone().fold(f32::MIN, f32::max) - xs.fold(f32::MAX, f32::min)
    };
    // Rolled: narrower than half the flat blade, and the margins lie above the midline strip.
    let rolled = width(&flat);
    assert!(rolled < 0.5 * 0.16, "{rolled}");
    let margin = peltate::flat_point(&young, 0.0, 1.0, PI / 2.0);
    let other = peltate::flat_point(&young, 0.0, 1.0, -PI / 2.0);
    assert!(margin.z > 0.02 && other.z > 0.02, "{margin:?} {other:?}");
    assert!(margin.x > 0.0 && other.x < 0.0, "each half on its own side");
    assert!((margin.x + other.x).abs() < 1e-12 && (margin.z - other.z).abs() < 1e-12);
}

#[test]
fn shared_edges_coincide_in_every_key_and_the_morphs_are_exact() {
    let table = lotus_peltate();
    let leaves = &table.leaves;
    let res = Resolution::default();
    let keys = plant::leaf_patches(leaves);
    let surfaces: Vec<Surface> = keys
        .iter()
        .map(|k| plant::leaf_surface(leaves, k, res))
        .collect();
    let per = peltate::patch_resolution(res);
    let per_patch = (per.nu + 1) * (per.nv + 1);
    let mut seams = 0;
    for s in &surfaces {
        assert_eq!(s.indices, surfaces[0].indices, "one grid for every key");
        for sector in 0..SECTORS {
            let next = (sector + 1) % SECTORS;
            for ring in 0..RINGS {
                for i in 0..=per.nu {
                    let a = (sector * RINGS + ring) * per_patch + i * (per.nv + 1) + per.nv;
                    let b = (next * RINGS + ring) * per_patch + i * (per.nv + 1);
                    assert_eq!(s.positions[a], s.positions[b], "sector seam");
                    assert_eq!(s.normals[a], s.normals[b], "smoothed across the seam");
                    seams += 1;
                }
                if ring + 1 < RINGS {
                    for j in 0..=per.nv {
                        let a = (sector * RINGS + ring) * per_patch + per.nu * (per.nv + 1) + j;
                        let b = (sector * RINGS + ring + 1) * per_patch + j;
                        assert_eq!(s.positions[a], s.positions[b], "ring seam");
                        seams += 1;
                    }
                }
            }
        }
    }
    assert_eq!(
        seams,
        3 * SECTORS * (RINGS * (per.nu + 1) + (RINGS - 1) * (per.nv + 1))
    );
    // glTF morphs blend vertices linearly; the paper blends control points: the same surface.
    for (a, b) in [(0, 1), (1, 2)] {
        for s in [0.25, 0.5, 0.8] {
            let blended: Vec<ControlGrid> = keys[a]
                .iter()
                .zip(&keys[b])
                .map(|(p, q)| bezier::lerp_grid(p, q, s))
                .collect();
            let want = plant::leaf_surface(leaves, &blended, res);
            for (k, w) in want.positions.iter().enumerate() {
                let got = surfaces[a].positions[k].lerp(surfaces[b].positions[k], s as f32);
                assert!((got - *w).length() < 1e-6, "key {a}→{b} at {s}: vertex {k}");
            }
        }
    }
}

#[test]
fn the_senescent_blade_is_the_mature_one_curled_by_k() {
    let mature = disc(0.34, 0.04);
    let sen = Senescence::default();
    let flat = peltate::flat_patches(&mature, 0.0);
    let dry = peltate::senescent_patches(&mature, 0.0, &sen);
    let mut checked = 0;
    for (f, d) in flat.iter().zip(&dry) {
        for (fr, dr) in f.iter().zip(d) {
            for (p, q) in fr.iter().zip(dr) {
                // The distance from the midline shrinks by `shrink`·K; the roll keeps the rest.
                let k = peltate::curl_factor(&mature, &sen, *p);
                let keep = 1.0 - sen.shrink * k;
                let radial_after = {
                    // Undo the droop's rotation about +Z to read the flat frame again.
                    let t = (mature.tilt_deg + sen.droop_deg).to_radians();
                    let y = q.x * t.sin() + q.y * t.cos();
                    let z = -q.x * t.cos() + q.y * t.sin();
                    assert!((y - p.y * keep).abs() < 1e-12, "along the midline");
                    q.z.hypot(z)
                };
                let want = (p.x * keep).hypot(p.z);
                assert!(
                    (radial_after - want).abs() < 1e-12,
                    "{want} vs {radial_after}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, SECTORS * RINGS * 16);
    // The margins rise: the senescent rim's widest points stand well above the centre.
    let s = peltate::surface(&dry, Resolution::default());
    let top = s.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    assert!(top > 0.05, "{top}");
}

/// The bundled lotus made peltate (the test's own change to the table, so this file does not
/// wait on the bundled one).
fn lotus_peltate_json() -> serde_json::Value {
    let text = std::fs::read_to_string(table_path("lotus")).unwrap();
    let mut t: serde_json::Value = serde_json::from_str(&text).unwrap();
    let leaves = &mut t["leaves"];
    leaves["peltate"] = true.into();
    leaves["margin_wave"] = 0.06.into();
    leaves["young"] = serde_json::json!({
        "length_m": 0.16, "width_m": 0.16, "widest_at": 0.5,
        "tilt_deg": 15, "curl_deg": 170, "curl_from": 0.15
    });
    leaves["mature"] = serde_json::json!({
        "length_m": 0.34, "width_m": 0.34, "widest_at": 0.5, "cup_m": 0.04, "tilt_deg": 90
    });
    t
}

fn lotus_peltate() -> florigen::species::SpeciesTable {
    florigen::species::parse(&lotus_peltate_json().to_string()).unwrap()
}

/// A refusal case: what is wrong, the change to the table, the field named, the message's gist.
type Refusal = (
    &'static str,
    fn(&mut serde_json::Value),
    &'static str,
    &'static str,
);

#[test]
fn tables_that_cannot_be_peltate_are_refused_naming_the_field() {
    let cases: [Refusal; 5] = [
        (
            "widest off-centre",
            |t| t["leaves"]["mature"]["widest_at"] = 0.4.into(),
            "leaves.mature.widest_at",
            "must be 0.5",
        ),
        (
            "grooved",
            |t| t["leaves"]["young"]["groove"] = 0.3.into(),
            "leaves.young.groove",
            "must be 0",
        ),
        (
            "folded",
            |t| t["leaves"]["mature"]["fold_deg"] = 20.into(),
            "leaves.mature.fold_deg",
            "must be 0",
        ),
        (
            "rolled outwards",
            |t| t["leaves"]["young"]["curl_deg"] = (-40).into(),
            "leaves.young.curl_deg",
            "[0, 180]",
        ),
        (
            "wave on a plain blade",
            |t| t["leaves"]["peltate"] = false.into(),
            "leaves.margin_wave",
            "only a peltate blade",
        ),
    ];
    let mut refused = 0;
    for (what, change, field, message) in cases {
        let mut t = lotus_peltate_json();
        change(&mut t);
        let problems = florigen::species::parse(&t.to_string()).expect_err(what);
        assert!(
            problems
                .iter()
                .any(|p| p.path == field && p.message.contains(message)),
            "{what}: {problems:?}"
        );
        refused += 1;
    }
    assert_eq!(refused, cases.len());
    let mut big = lotus_peltate_json();
    big["leaves"]["margin_wave"] = 0.5.into();
    let problems = florigen::species::parse(&big.to_string()).unwrap_err();
    assert!(
        problems.iter().any(|p| p.path == "leaves.margin_wave"),
        "{problems:?}"
    );
}

#[test]
fn a_built_peltate_lotus_validates_and_its_leaves_follow_the_patches() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("lotus.json");
    std::fs::write(&table, lotus_peltate_json().to_string()).unwrap();
    run_ok(florigen().args(["build", "-o"]).arg(dir.path()).arg(&table));
    let file = dir.path().join("lotus.glb");
    for report in validate(std::slice::from_ref(&file)) {
        assert_eq!(
            (report.errors, report.warnings),
            (0, 0),
            "{:?}",
            report.messages
        );
    }
    let asset = florigen::gltf_reader::load(&file).unwrap();
    let table = lotus_peltate();
    let leaves = &table.leaves;
    let tess = plant::leaf_patches(leaves);
    let want: Vec<Surface> = tess
        .iter()
        .map(|k| plant::leaf_surface(leaves, k, Resolution::default()))
        .collect();
    // The spring stage: its base collapsed, its `shown` target (the third) the young shape,
    // the first two the mature and senescent deltas.
    let node = asset.node("leaf.0.spring").unwrap();
    let prim = &asset.meshes[asset.nodes[node].mesh.unwrap()].primitives[0];
    // Compared at every triangle corner: the writer writes a vertex that repeats another in
    // every value (the ring seams) once.
    assert_eq!(prim.indices.len(), want[0].indices.len());
    assert!(
        prim.positions.len() < want[0].positions.len(),
        "the ring seams' vertices written once"
    );
    let mut checked = 0;
    for (k, key) in want.iter().enumerate() {
        let wanted = corners(&key.positions, &key.indices);
        for (corner, (&v, w)) in prim.indices.iter().zip(&wanted).enumerate() {
            let v = v as usize;
            let young = prim.positions[v] + prim.targets[2].0[v];
            let got = if k == 0 {
                young
            } else {
                young + prim.targets[k - 1].0[v]
            };
            assert!(
                (got - *w).length() < 1e-6,
                "key {k} corner {corner}: {got:?} vs {w:?}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * want[0].indices.len());
}
