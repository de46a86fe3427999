//! Leaves through the seasons: the curl factor, the sampled `seasons` shapes against the
//! control-point model, the synthesised textures' seams, histogram, repetition and hue, and
//! which texture is visible when.

mod common;
use common::*;
use florigen::animation::seasons::{variant_name, SeasonTimes};
use florigen::geometry::bezier::{self, Resolution};
use florigen::geometry::{lamina, peltate, plant};
use florigen::gltf_reader::{self, Pose};
use florigen::leaves::{self, synthesis, venation, FULL_SIZE, HALF_SIZE, STAGES};
use florigen::texture::psnr_and_largest_error;

#[test]
fn curl_factor_grows_towards_the_margins_and_more_across_than_along_for_every_species() {
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        if table.leaves.peltate {
            // A round blade: from its centre O to the rim across, and across against along.
            let (m, sen) = (&table.leaves.mature, &table.leaves.senescence);
            let k = |x: f64, y: f64| peltate::curl_factor(m, sen, glam::DVec3::new(x, y, 0.0));
            let (w, l) = (0.5 * m.width_m, 0.5 * m.length_m);
            assert!(k(w, 0.0) > k(0.5 * w, 0.0) && k(0.5 * w, 0.0) > k(0.0, 0.0));
            assert!(k(w, 0.0) > k(0.0, l), "{name}: across vs along");
            continue;
        }
        let k = lamina::curl_factors(&table.leaves.mature, &table.leaves.senescence);
        for i in [1, 2] {
            assert!(
                k[i][0] > k[i][1] && k[i][3] > k[i][2],
                "{name}: margin vs centre {k:?}"
            );
        }
        // The widest margin (at full distance across) against the tip (at full distance along).
        assert!(
            k[1][0].max(k[2][0]) > k[3][0],
            "{name}: across vs along {k:?}"
        );
    }
}

#[test]
fn sampled_seasons_match_the_control_point_model_and_show_the_right_stage() {
    let res = Resolution::default();
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let clip = asset.clip("seasons").unwrap();
        let times = SeasonTimes::from_table(&table);
        // Every patch of the blade per key (one for a plain blade, many for a peltate one).
        let keys = plant::leaf_patches(&table.leaves);
        let lerp = |a: &[bezier::ControlGrid], b: &[bezier::ControlGrid], s: f64| -> Vec<_> {
            a.iter()
                .zip(b)
                .map(|(a, b)| bezier::lerp_grid(a, b, s))
                .collect()
        };
        for k in 0..=40 {
            let t = clip.duration() as f64 * k as f64 / 40.0 + 0.007;
            let pose = Pose::at(&asset, Some(clip), t as f32);
            // Paper eqs. 12–13 (phase 2 from t1): the control points at t.
            let grid = if t < times.mature {
                let s = ((t - times.unfold) / (times.mature - times.unfold)).clamp(0.0, 1.0);
                lerp(&keys[0], &keys[1], s)
            } else {
                let s = ((t - times.mature) / (times.senescent - times.mature)).clamp(0.0, 1.0);
                lerp(&keys[1], &keys[2], s)
            };
            let want = plant::leaf_surface(&table.leaves, &grid, res).positions;
            let stage = times.stage_at(t);
            for leaf in 0..table.leaves.items.len() {
                for (s, st) in STAGES.iter().enumerate() {
                    let node = asset.node(&variant_name(leaf, s)).unwrap();
                    let shown = pose.weights[node][2];
                    assert_eq!(
                        shown,
                        if s == stage { 1.0 } else { 0.0 },
                        "{name} t={t:.2}: leaf.{leaf}.{}",
                        st.name
                    );
                    let material = asset.meshes[asset.nodes[node].mesh.unwrap()].primitives[0]
                        .material
                        .unwrap();
                    assert_eq!(
                        asset.materials[material].name,
                        format!("{name}.leaf.{}", st.name)
                    );
                    let got = morphed_local(&asset, &pose, node);
                    assert_eq!(got.len(), want.len(), "{name} leaf.{leaf}");
                    for (g, w) in got.iter().zip(&want) {
                        // Shown: the model's shape; hidden: every vertex on the leaf's origin.
                        let (err, bound) = if s == stage {
                            ((*g - *w).length(), 1e-5)
                        } else {
                            (g.length(), 0.0)
                        };
                        assert!(
                            err <= bound,
                            "{name} leaf.{leaf}.{} at t={t:.2}: {err:e} m",
                            st.name
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn no_leaf_goes_below_the_ground_in_any_season() {
    for name in SPECIES {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        for clip_name in ["seasons", "lifecycle"] {
            let clip = asset.clip(clip_name).unwrap();
            for k in 0..=60 {
                let t = clip.duration() * k as f32 / 60.0;
                for (node, low) in
                    lowest_vertices(&asset, Some(clip), t, |n| n.starts_with("leaf."))
                {
                    assert!(
                        low >= -1e-4,
                        "{name} {clip_name}: {node} at {low} m, t = {t}"
                    );
                }
            }
        }
    }
}

/// Mean absolute difference between horizontally neighbouring texels: across the wrap, and
/// inside.
fn seam_and_interior(map: &[f32], n: usize) -> (f64, f64) {
    let (mut seam, mut inner) = (0.0, 0.0);
    for y in 0..n {
        seam += (map[y * n + n - 1] - map[y * n]).abs() as f64;
        inner += (map[y * n + n / 2] - map[y * n + n / 2 + 1]).abs() as f64;
    }
    (seam / n as f64, inner / n as f64)
}

fn transpose(map: &[f32], n: usize) -> Vec<f32> {
    (0..n * n).map(|i| map[(i % n) * n + i / n]).collect()
}

#[test]
fn synthesised_lamina_tiles_without_seams_keeps_the_histogram_and_does_not_repeat() {
    let exemplar = venation::grow(11);
    let e = exemplar.size;
    // In full, and at half size from the prefiltered exemplar (as the default build makes it).
    let halved = [
        synthesis::prefilter_halving(&exemplar.veins, e),
        synthesis::prefilter_halving(&exemplar.mottle, e),
    ];
    for (n, [veins, mottle]) in [
        (FULL_SIZE, [&exemplar.veins, &exemplar.mottle]),
        (HALF_SIZE, [&halved[0], &halved[1]]),
    ] {
        lamina_is_seamless_true_to_its_histogram_and_aperiodic(veins, mottle, e, n);
    }
}

fn lamina_is_seamless_true_to_its_histogram_and_aperiodic(
    veins: &[f32],
    mottle: &[f32],
    e: usize,
    n: usize,
) {
    let out = synthesis::tile_and_blend(&[veins, mottle], e, n, leaves::SYNTHESIS_CELLS, 11);
    for (c, (map, source)) in out.iter().zip([veins, mottle]).enumerate() {
        for (dir, m) in [("across", map.clone()), ("down", transpose(map, n))] {
            let (seam, inner) = seam_and_interior(&m, n);
            assert!(
                seam <= 1.5 * inner + 0.01,
                "{n}², channel {c} {dir}: seam {seam:.4} vs interior {inner:.4}"
            );
        }
        // 1-Wasserstein distance between the value distributions, via 200 quantiles.
        let quantiles = |v: &[f32]| {
            let mut s = v.to_vec();
            s.sort_by(f32::total_cmp);
            (0..200)
                .map(|k| s[(k * s.len() + s.len() / 2) / 200])
                .collect::<Vec<_>>()
        };
        let (a, b) = (quantiles(source), quantiles(map));
        let w1 = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs() as f64)
            .sum::<f64>()
            / 200.0;
        assert!(w1 < 0.03, "{n}², channel {c}: histogram moved by {w1:.4}");
        // A plain tiling would repeat every exemplar width (n / (cells/2) texels).
        let period = n / (leaves::SYNTHESIS_CELLS / 2);
        let shifted = |dx: usize| {
            (0..n * n)
                .map(|i| (map[i] - map[(i / n) * n + (i % n + dx) % n]).abs() as f64)
                .sum::<f64>()
        };
        assert!(
            shifted(period) > 0.6 * shifted(37),
            "{n}², channel {c} repeats with the exemplar's period"
        );
    }
}

#[test]
fn laminas_made_at_half_size_match_the_full_synthesis_downsampled() {
    // The default files store 256² laminas synthesised directly from a prefiltered exemplar;
    // they used to store the 512² synthesis halved by the writer's Lanczos-3. The two differ by
    // less than the writer's JPEG (quality 85) itself loses on those images (38–43 dB), and by
    // less than an eighth of the range anywhere. Measured (`examples/leaf_halving.rs`):
    // 40.5–46.7 dB, at most 26.
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let full = leaves::structure(table.seed, FULL_SIZE);
        let half = leaves::structure(table.seed, HALF_SIZE);
        for stage in STAGES {
            let old = florigen::resample::lanczos3_resize(
                &leaves::stage_texture(&full, stage, &table.leaves),
                HALF_SIZE as u32,
                HALF_SIZE as u32,
            );
            let new = leaves::stage_texture(&half, stage, &table.leaves);
            let (psnr, largest) = psnr_and_largest_error(&old, &new);
            assert!(
                psnr >= 40.0 && largest < 32,
                "{name} {}: {psnr:.1} dB, largest error {largest}",
                stage.name
            );
        }
    }
}

fn mean_hue_saturation_value(img: &image::RgbImage) -> (f64, f64, f64) {
    let n = img.pixels().len() as f64;
    let mean = img
        .pixels()
        .fold([0.0f64; 3], |a, p| {
            [a[0] + p[0] as f64, a[1] + p[1] as f64, a[2] + p[2] as f64]
        })
        .map(|c| c / n / 255.0);
    let (max, min) = (
        mean.iter().cloned().fold(0.0, f64::max),
        mean.iter().cloned().fold(1.0, f64::min),
    );
    let d = max - min;
    let hue = if d < 1e-9 {
        0.0
    } else if max == mean[0] {
        60.0 * (((mean[1] - mean[2]) / d).rem_euclid(6.0))
    } else if max == mean[1] {
        60.0 * ((mean[2] - mean[0]) / d + 2.0)
    } else {
        60.0 * ((mean[0] - mean[1]) / d + 4.0)
    };
    (hue, if max > 0.0 { d / max } else { 0.0 }, max)
}

#[test]
fn stage_colours_move_from_green_through_yellow_or_red_to_brown_and_are_reproducible() {
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let structure = leaves::structure(table.seed, HALF_SIZE);
        let hsv: Vec<_> = STAGES
            .iter()
            .map(|s| {
                mean_hue_saturation_value(&leaves::stage_texture(&structure, *s, &table.leaves))
            })
            .collect();
        let [spring, summer, autumn, dead] = [hsv[0], hsv[1], hsv[2], hsv[3]];
        assert!(
            (70.0..160.0).contains(&spring.0) && (70.0..160.0).contains(&summer.0),
            "{name}: green {hsv:?}"
        );
        assert!(
            autumn.0 < 65.0,
            "{name}: autumn turns yellow or red {hsv:?}"
        );
        assert!(
            dead.0 < 45.0 && dead.1 < autumn.1,
            "{name}: senescent brown is duller {hsv:?}"
        );
    }
    let table = florigen::species::load(&table_path("lily")).unwrap();
    let a = leaves::stage_texture(&leaves::structure(5, HALF_SIZE), STAGES[2], &table.leaves);
    assert_eq!(
        a,
        leaves::stage_texture(&leaves::structure(5, HALF_SIZE), STAGES[2], &table.leaves),
        "same seed, same texels"
    );
    assert_ne!(
        a,
        leaves::stage_texture(&leaves::structure(6, HALF_SIZE), STAGES[2], &table.leaves),
        "another seed, another leaf"
    );
}

/// The fall clips show the leaves the petals fall among as `lifecycle` shows them during its
/// fall: mature (the `seasons` clip's shape at t1) and summer-green, from the clip's start to
/// its end, not the young shape and spring texture of the default pose.
#[test]
fn the_fall_clips_hold_every_leaf_mature_and_summer_green() {
    let summer = STAGES
        .iter()
        .position(|s| s.name == "summer")
        .expect("a summer stage");
    let mut leaves_checked = 0;
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let seasons = asset.clip("seasons").unwrap();
        let mature = Pose::at(&asset, Some(seasons), table.leaves.seasons.mature_s as f32);
        for wind in ["calm", "breeze", "strong"] {
            let clip = asset.clip(&format!("fall_{wind}")).unwrap();
            for t in [0.0, 0.5 * clip.duration(), clip.duration()] {
                let pose = Pose::at(&asset, Some(clip), t);
                for leaf in 0..table.leaf_count() {
                    for stage in 0..STAGES.len() {
                        let node = asset.node(&variant_name(leaf, stage)).unwrap();
                        // The shape: the morph weights the seasons clip has at t1 (summer
                        // shown, the others hidden).
                        let (here, there) = (&pose.weights[node], &mature.weights[node]);
                        assert_eq!(here.len(), there.len(), "{name}");
                        let shown = if stage == summer { 1.0 } else { 0.0 };
                        assert_eq!(here[2], shown, "{name} fall_{wind}");
                        for (a, b) in here.iter().zip(there) {
                            assert!(
                                (a - b).abs() < 1e-6,
                                "{name} fall_{wind} t = {t}: leaf {leaf} weights {here:?}, mature {there:?}"
                            );
                        }
                    }
                    leaves_checked += 1;
                }
            }
        }
    }
    assert!(leaves_checked > 0);
}
