//! The `bloom` clip, sampled from the written file with the clip sampler, against the paper's
//! control-point interpolation evaluated directly.

mod common;
use common::*;
use florigen::animation::bloom;
use florigen::geometry::bezier::{self, ControlGrid, Resolution};
use florigen::geometry::lamina;
use florigen::gltf_reader::{self, Asset, Pose};
use florigen::names;
use glam::DVec3;

/// The paper's eqs. (2)–(4): the control points of a petal at time t.
fn control_points_at(keys: &[ControlGrid; 3], s: &bloom::PetalSchedule, t: f64) -> ControlGrid {
    if t <= s.bud {
        keys[0]
    } else if t < s.opening {
        bezier::lerp_grid(&keys[0], &keys[1], (t - s.bud) / (s.opening - s.bud))
    } else if t < s.bloom {
        bezier::lerp_grid(&keys[1], &keys[2], (t - s.opening) / (s.bloom - s.opening))
    } else {
        keys[2]
    }
}

#[test]
fn sampled_bloom_matches_control_point_interpolation_to_10_micrometres() {
    let mut checked = 0;
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let asset = gltf_reader::load(&glb(name)).unwrap();
        // Every flower that opens, each on its own clock.
        for (prefix, k, offset) in bloom::opening_flowers(&table) {
            let schedules = bloom::flower_schedules(&table, k, offset);
            checked += check_flower(&asset, &table, prefix, &schedules, name);
        }
    }
    assert!(checked > 1500, "checked {checked} petal poses");
}

/// One flower's petals sampled against the interpolation of their control points; returns the
/// poses checked.
fn check_flower(
    asset: &Asset,
    table: &florigen::species::SpeciesTable,
    prefix: Option<usize>,
    schedules: &[Vec<bloom::PetalSchedule>],
    name: &str,
) -> usize {
    let res = Resolution::default();
    let clip = asset.clip("bloom").unwrap();
    let mut checked = 0;
    for (w, whorl) in table.flower.whorls.iter().enumerate() {
        // The main blade (with its round apex if the whorl has one); tests/organs.rs checks
        // the lobes carried on it.
        let keys = [0, 1, 2].map(|k| lamina::blade_patches(whorl, k)[0]);
        for (i, schedule) in schedules[w].iter().enumerate() {
            let petal = names::in_flower(prefix, &names::petal(w, i));
            let node = asset.node(&petal).unwrap();
            for k in 0..=48 {
                let t = clip.duration() as f64 * k as f64 / 48.0 + 0.013;
                let pose = Pose::at(asset, Some(clip), t as f32);
                let got = morphed_local(asset, &pose, node);
                let grid = control_points_at(&keys, schedule, t);
                let mut worst = 0.0f64;
                for a in 0..=res.nu {
                    for b in 0..=res.nv {
                        let want =
                            bezier::eval(&grid, a as f64 / res.nu as f64, b as f64 / res.nv as f64);
                        let have = got[a * (res.nv + 1) + b].as_dvec3();
                        worst = worst.max((have - want).length());
                    }
                }
                assert!(
                    worst < 1e-5,
                    "{name} {petal} at t={t:.3}: off by {worst:e} m"
                );
                checked += 1;
            }
        }
    }
    checked
}

/// Flower-frame position of petal node i's tip (u = 1) and its distance from the flower axis.
fn tip_radius(asset: &Asset, pose: &Pose, i: usize) -> f64 {
    let tip = *morphed_local(asset, pose, i).last().unwrap();
    let local = glam::Mat4::from_scale_rotation_translation(
        pose.scale[i],
        pose.rotation[i],
        pose.translation[i],
    );
    let p = local.transform_point3(tip).as_dvec3();
    DVec3::new(p.x, 0.0, p.z).length()
}

#[test]
fn outer_whorl_leads_inner_whorl_of_the_same_organ_during_the_opening() {
    let mut compared = 0;
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let clip = asset.clip("bloom").unwrap();
        let whorls = &table.flower.whorls;
        for w in 1..whorls.len() {
            if whorls[w].organ != whorls[w - 1].organ {
                continue;
            }
            // Each flower that opens, from its own opening to the clip's end.
            for (prefix, _, offset) in bloom::opening_flowers(&table) {
                let mean = |whorl: usize, pose: &Pose| {
                    let n = whorls[whorl].count as usize;
                    (0..n)
                        .map(|i| {
                            let petal = names::in_flower(prefix, &names::petal(whorl, i));
                            tip_radius(&asset, pose, asset.node(&petal).unwrap())
                        })
                        .sum::<f64>()
                        / n as f64
                };
                let start = table.flower.bloom.opening_s + offset;
                for k in 0..=20 {
                    let t = start + (clip.duration() as f64 - start) * k as f64 / 20.0;
                    let pose = Pose::at(&asset, Some(clip), t as f32);
                    let (outer, inner) = (mean(w - 1, &pose), mean(w, &pose));
                    assert!(
                        outer > inner,
                        "{name} {prefix:?}: whorl {} tips at {outer:.4} m, whorl {w} at {inner:.4} m, t = {t:.2}",
                        w - 1
                    );
                    compared += 1;
                }
            }
        }
    }
    // 21 instants per pair of like whorls; the bundled tables have several such pairs.
    assert!(
        compared >= 21 && compared % 21 == 0,
        "compared {compared} instants"
    );
}

#[test]
fn open_flower_is_wider_than_the_bud_by_a_species_appropriate_factor() {
    // Tulips stay a cup; lilies a trumpet; gardenia, lotus and orchid open flat.
    let expected = [
        ("tulip", 1.6, 3.5),
        ("lily", 3.0, 7.0),
        ("gardenia", 3.0, 7.0),
        ("lotus", 2.0, 5.0),
        ("orchid", 3.0, 6.0),
    ];
    for name in SPECIES {
        assert!(
            expected.iter().any(|e| e.0 == name),
            "{name}: give its expected open/bud radius here"
        );
    }
    for (name, low, high) in expected {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let clip = asset.clip("bloom").unwrap();
        // The first flower's radius: the farthest point of its petals from its axis.
        let table = florigen::species::load(&table_path(name)).unwrap();
        let (first, _, _) = bloom::opening_flowers(&table)[0];
        let own = |i: &usize| {
            let (flower, part) = names::flower_part(&asset.nodes[*i].name);
            flower == first && part.starts_with("petal.")
        };
        let radius = |t: f32| {
            let pose = Pose::at(&asset, Some(clip), t);
            let mut r = 0.0f64;
            for i in (0..asset.nodes.len()).filter(own) {
                let local = glam::Mat4::from_scale_rotation_translation(
                    pose.scale[i],
                    pose.rotation[i],
                    pose.translation[i],
                );
                for p in morphed_local(&asset, &pose, i) {
                    let q = local.transform_point3(p).as_dvec3();
                    r = r.max(DVec3::new(q.x, 0.0, q.z).length());
                }
            }
            r
        };
        let factor = radius(clip.duration()) / radius(0.0);
        assert!(
            factor > low && factor < high,
            "{name}: open/bud radius {factor:.2}, expected {low}..{high}"
        );
    }
}

#[test]
fn bloom_weights_use_only_the_keys_linear_interpolation_needs() {
    let asset = gltf_reader::load(&glb("tulip")).unwrap();
    let clip = asset.clip("bloom").unwrap();
    // One channel per tepal; the organs (6 stamens, each with its anther, and the stigma)
    // have theirs too, with the same keys.
    let petals = clip
        .channels
        .iter()
        .filter(|c| asset.nodes[c.node].name.starts_with("petal."))
        .count();
    assert_eq!(petals, 6);
    assert_eq!(clip.channels.len(), 6 + 2 * 6 + 1);
    for ch in &clip.channels {
        assert_eq!(ch.times.len(), 4, "hold, t1, t2, t3");
        assert_eq!(ch.width, 2);
    }
}
