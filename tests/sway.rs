//! The plant's sway as written (issue 12): sampled back from the built files, the stem top's
//! displacement in each wind, nothing below the ground, and the parts staying on the stem.

mod common;

use common::{built, table_path, SPECIES};
use florigen::animation::sway::plant_chain;
use florigen::geometry::bezier::Resolution;
use florigen::geometry::plant;
use florigen::gltf_reader::{self, Asset, Pose};
use florigen::physics::sway::air_force;
use florigen::physics::wind::{
    log_profile, GRASS_ROUGHNESS_M, SIGMA_OVER_FRICTION_VELOCITY, VON_KARMAN,
};
use florigen::physics::Beaufort;
use florigen::species::SpeciesTable;
use glam::{DVec3, Vec3};

fn table(name: &str) -> SpeciesTable {
    florigen::species::load(&table_path(name)).expect("bundled table loads")
}

/// The bundled plant as drawn by default, and its strong-breeze fall (with the sway behind it).
fn strong_breeze_fall(
    name: &str,
) -> (
    florigen::geometry::plant::PlantGeometry,
    florigen::animation::fall::FallResult,
) {
    use florigen::animation::fall::{self, FallSettings};
    let t = table(name);
    let geometry = plant::grow(&t, Resolution::default());
    let result =
        fall::simulate(&t, &geometry, Beaufort::Strong, &FallSettings::default()).expect("falls");
    (geometry, result)
}

fn asset(name: &str) -> Asset {
    gltf_reader::load(&built().join(format!("{name}.glb"))).expect("built file reads")
}

/// World position of the stem's top centre at time t of a clip: the top joint's frame applied
/// to the top centre's rest position.
fn stem_top(asset: &Asset, clip: &str, t: f32, top_rest: Vec3, joints: usize) -> Vec3 {
    let pose = Pose::at(asset, asset.clip(clip), t);
    let world = pose.world(asset);
    let j = asset
        .node(&format!("stem.joint.{}", joints - 1))
        .expect("top joint");
    let rest = Pose::rest(asset).world(asset)[j];
    (world[j] * rest.inverse()).transform_point3(top_rest)
}

/// The largest horizontal displacement of the stem's top from its rest over a clip, m.
fn top_sway(name: &str, clip: &str) -> f32 {
    let asset = asset(name);
    let geometry = plant::grow(&table(name), Resolution::default());
    let centres = &geometry.stem_axis.centres;
    let top = centres.last().unwrap().as_vec3();
    let duration = asset.clip(clip).expect("clip").duration();
    let steps = (duration / 0.05) as usize;
    (0..=steps)
        .map(|k| {
            let p = stem_top(&asset, clip, k as f32 * 0.05, top, centres.len() - 1);
            Vec3::new(p.x - top.x, 0.0, p.z - top.z).length()
        })
        .fold(0.0, f32::max)
}

/// The swaying species (a staked stem stands still).
fn swaying() -> Vec<&'static str> {
    SPECIES
        .into_iter()
        .filter(|name| !table(name).stem.staked)
        .collect()
}

/// The stem's top displaced by the steady drag of a wind of `speed_at_10m` plus `gusts`
/// standard deviations of its along-wind turbulence at every load, m (the library's chain).
fn static_top_deflection(name: &str, speed_at_10m: f64, gusts: f64) -> f64 {
    let t = table(name);
    let geometry = plant::grow(&t, Resolution::default());
    let (chain, _) = plant_chain(&t, &geometry);
    let z0 = GRASS_ROUGHNESS_M;
    let u_star = VON_KARMAN * speed_at_10m / (10.0 / z0).ln();
    let forces: Vec<DVec3> = chain
        .loads
        .iter()
        .map(|l| {
            let u = log_profile(speed_at_10m, l.point.y, z0)
                + gusts * SIGMA_OVER_FRICTION_VELOCITY[0] * u_star;
            air_force(&l.drag, DVec3::X * u, DVec3::ZERO)
        })
        .collect();
    let q = chain.static_response(&forces).expect("the stem stands");
    let n = chain.joints.len() - 1;
    chain.displacement(n - 1, chain.joints[n], &q).length()
}

#[test]
fn calm_stays_near_still_and_strong_sways_more_than_breeze() {
    for name in swaying() {
        let [calm, breeze, strong] =
            ["fall_calm", "fall_breeze", "fall_strong"].map(|clip| top_sway(name, clip) as f64);
        // A linear oscillator under a load that never exceeds F moves at most twice its static
        // deflection under F (a suddenly applied step, undamped); the calm's load never exceeds
        // its mean wind plus four standard deviations of the gusts at any load (a 4σ peak of a
        // Gaussian field), and the keys may err by the 1 mm of their reduction.
        let bound = 2.0 * static_top_deflection(name, Beaufort::Calm.speed_at_10m(), 4.0) + 1e-3;
        eprintln!(
            "{name}: stem top sways up to {:.1} mm (calm, bound {:.1} mm), {:.1} mm (breeze), {:.1} mm (strong)",
            calm * 1e3,
            bound * 1e3,
            breeze * 1e3,
            strong * 1e3
        );
        assert!(calm <= bound, "{name}: calm sway {calm} m over {bound} m");
        assert!(breeze > calm, "{name}: breeze {breeze} m, calm {calm} m");
        assert!(
            strong > breeze,
            "{name}: strong {strong} m, breeze {breeze} m"
        );
    }
}

/// World positions of the drawn stem axis at a pose: every joint and the top.
fn drawn_axis(asset: &Asset, world: &[glam::Mat4], centres: &[DVec3]) -> Vec<Vec3> {
    let rest = Pose::rest(asset).world(asset);
    let n = centres.len() - 1;
    (0..=n)
        .map(|k| {
            let j = asset
                .node(&format!("stem.joint.{}", k.min(n - 1)))
                .expect("joint");
            (world[j] * rest[j].inverse()).transform_point3(centres[k].as_vec3())
        })
        .collect()
}

/// The index of the stem joint node i hangs under, if it does.
fn parent_joint(asset: &Asset, i: usize) -> Option<usize> {
    let parent = (0..asset.nodes.len()).find(|&p| asset.nodes[p].children.contains(&i))?;
    asset.nodes[parent]
        .name
        .strip_prefix("stem.joint.")
        .map(|j| j.parse().expect("joint index"))
}

fn joint_of(asset: &Asset, i: usize) -> usize {
    parent_joint(asset, i).expect("hangs under a joint")
}

/// Distance from p to the polyline.
fn to_polyline(line: &[Vec3], p: Vec3) -> f32 {
    line.windows(2)
        .map(|w| {
            let ab = w[1] - w[0];
            let s = ((p - w[0]).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            (p - (w[0] + ab * s)).length()
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn leaves_flowers_and_the_skinned_stem_stay_on_the_drawn_stem() {
    for name in swaying() {
        let asset = asset(name);
        let geometry = plant::grow(&table(name), Resolution::default());
        let centres = &geometry.stem_axis.centres;
        let stem = asset.node("stem").expect("stem node");
        let riders: Vec<usize> = (0..asset.nodes.len())
            .filter(|&i| {
                let n = &asset.nodes[i].name;
                let part = (n.starts_with("leaf.") && n.matches('.').count() == 1)
                    || n == "flower"
                    || (n.starts_with("flower.") && n.matches('.').count() == 1);
                // A rosette's leaves stand on the ground beside the stem.
                part && parent_joint(&asset, i).is_some()
            })
            .collect();
        let measure = |t: Option<f32>| {
            let pose = match t {
                Some(t) => Pose::at(&asset, asset.clip("fall_strong"), t),
                None => Pose::rest(&asset),
            };
            let world = pose.world(&asset);
            let axis = drawn_axis(&asset, &world, centres);
            // Each part against the frustum of the joint it hangs under.
            let parts: Vec<f32> = riders
                .iter()
                .map(|&i| {
                    let j = joint_of(&asset, i);
                    to_polyline(&axis[j..j + 2], world[i].transform_point3(Vec3::ZERO))
                })
                .collect();
            let skin: Vec<f32> = pose.vertices(&asset, &world, stem)[0]
                .0
                .iter()
                .map(|&p| to_polyline(&axis, p))
                .collect();
            (parts, skin)
        };
        let (rest_parts, rest_skin) = measure(None);
        let duration = asset.clip("fall_strong").unwrap().duration();
        let (mut parts_off, mut skin_off, mut kink) = (0.0f32, 0.0f32, 0.0f32);
        for k in 0..=((duration / 0.25) as usize) {
            let t = k as f32 * 0.25;
            let pose = Pose::at(&asset, asset.clip("fall_strong"), t);
            for j in 1..centres.len() - 1 {
                let i = asset.node(&format!("stem.joint.{j}")).unwrap();
                let (_, r, _) = pose.local(i).to_scale_rotation_translation();
                kink = kink.max(r.angle_between(glam::Quat::IDENTITY));
            }
            let (parts, skin) = measure(Some(t));
            for (a, b) in parts.iter().zip(&rest_parts) {
                parts_off = parts_off.max((a - b).abs());
            }
            for (a, b) in skin.iter().zip(&rest_skin) {
                skin_off = skin_off.max((a - b).abs());
            }
        }
        let radius = geometry.stem_axis.radii.iter().copied().fold(0.0, f64::max) as f32;
        eprintln!(
            "{name}: parts move off the drawn axis by {:.3} mm, stem vertices by {:.3} mm (radius {:.1} mm)",
            parts_off * 1e3,
            skin_off * 1e3,
            radius * 1e3
        );
        // A part rides rigidly on its frustum: only f32 rounding moves it off the axis.
        assert!(
            parts_off < 1e-4,
            "{name}: a part leaves the stem by {parts_off} m"
        );
        // A ring where two frustums meet turns half with each: a vertex of it moves off its
        // place around the axis by at most r·sin(Δφ/2) for a kink Δφ between the frustums.
        let bound = radius * (0.5 * kink).sin() + 1e-5;
        eprintln!(
            "{name}: largest kink {kink:.3} rad, bound {:.3} mm",
            bound * 1e3
        );
        assert!(
            skin_off <= bound,
            "{name}: stem vertices move by {skin_off} m"
        );
    }
}

#[test]
fn nothing_of_the_swaying_plant_goes_below_the_ground() {
    for name in swaying() {
        let asset = asset(name);
        for clip in ["fall_calm", "fall_breeze", "fall_strong", "lifecycle"] {
            let data = asset.clip(clip).expect("clip");
            let steps = (data.duration() / 0.1) as usize;
            let mut lowest = (f32::INFINITY, String::new(), 0.0);
            for k in 0..=steps {
                let t = k as f32 * 0.1;
                for (node, y) in common::lowest_vertices(&asset, Some(data), t, |_| true) {
                    if y < lowest.0 {
                        lowest = (y, node, t);
                    }
                }
            }
            assert!(
                lowest.0 >= -1e-4,
                "{name} {clip}: {} reaches {} m at {} s",
                lowest.1,
                lowest.0,
                lowest.2
            );
        }
    }
}

#[test]
fn every_wind_clip_and_the_lifecycle_sway_the_stem() {
    for name in swaying() {
        for clip in ["fall_breeze", "fall_strong", "lifecycle"] {
            assert!(
                top_sway(name, clip) > 1e-3,
                "{name} {clip}: the stem stands still"
            );
        }
    }
}

/// Per leaf of a plant, the largest excursion of a vertex its flutter gives over a clip, m:
/// the turn of `leaf.<i>`'s rotation from its rest (sampled every 10 ms from the file) times
/// the leaf's reach from its attachment (its farthest vertex).
fn leaf_flutter(name: &str, clip: &str) -> Vec<f64> {
    let asset = asset(name);
    let geometry = plant::grow(&table(name), Resolution::default());
    let plates = florigen::animation::sway::leaf_plates(&geometry);
    let data = asset.clip(clip).expect("clip");
    let rest = Pose::rest(&asset);
    let nodes: Vec<usize> = (0..plates.len())
        .map(|i| asset.node(&format!("leaf.{i}")).expect("leaf node"))
        .collect();
    let mut peak = vec![0.0f64; plates.len()];
    for k in 0..=((data.duration() / 0.01) as usize) {
        let pose = Pose::at(&asset, Some(data), k as f32 * 0.01);
        for (i, &n) in nodes.iter().enumerate() {
            let turn = pose.rotation[n].angle_between(rest.rotation[n]) as f64;
            peak[i] = peak[i].max(turn * plates[i].0.reach);
        }
    }
    peak
}

#[test]
fn leaves_flutter_more_in_a_stronger_wind_and_stay_near_still_in_calm() {
    use florigen::physics::flutter::Base;
    for name in SPECIES {
        let geometry = plant::grow(&table(name), Resolution::default());
        let plates = florigen::animation::sway::leaf_plates(&geometry);
        if plates.is_empty() {
            continue;
        }
        let [calm, breeze, strong] =
            ["fall_calm", "fall_breeze", "fall_strong"].map(|clip| leaf_flutter(name, clip));
        // As for the stem: a linear oscillator never moves more than twice its static turn
        // under the largest load (the calm's mean wind plus 4σ gusts at the leaf's centroid),
        // plus the keys' 1 mm.
        let speed = Beaufort::Calm.speed_at_10m();
        let z0 = GRASS_ROUGHNESS_M;
        let u_star = VON_KARMAN * speed / (10.0 / z0).ln();
        for (i, (plate, attach)) in plates.iter().enumerate() {
            let y = attach.y + plate.centroid.y;
            let u = log_profile(speed, y, z0) + 4.0 * SIGMA_OVER_FRICTION_VELOCITY[0] * u_star;
            let turn = plate
                .static_turn(&Base::STILL, DVec3::X * u.max(0.0))
                .length();
            let bound = 2.0 * turn * plate.reach + 1e-3;
            assert!(
                calm[i] <= bound,
                "{name} leaf {i}: calm flutter {} m over {bound} m",
                calm[i]
            );
        }
        let most = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let frequencies: Vec<f64> = plates
            .iter()
            .map(|(p, _)| p.natural_frequencies_hz().expect("stands")[0])
            .collect();
        eprintln!(
            "{name}: {} leaves, first modes {:.1}–{:.1} Hz; the farthest vertex moves up to {:.1} mm (calm), {:.1} mm (breeze), {:.1} mm (strong)",
            plates.len(),
            frequencies.iter().copied().fold(f64::INFINITY, f64::min),
            most(&frequencies),
            most(&calm) * 1e3,
            most(&breeze) * 1e3,
            most(&strong) * 1e3
        );
        assert!(most(&breeze) >= most(&calm), "{name}: breeze under calm");
        assert!(
            most(&strong) > most(&breeze),
            "{name}: strong not over breeze"
        );
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(mean(&strong) > mean(&breeze), "{name}: leaves on average");
    }
}

#[test]
fn a_leaf_is_drawn_where_the_sway_says_every_part_is() {
    // `Sway::part_pose` (the fall's obstacles' source) against the file: every vertex of every
    // fluttering leaf at 0.5 s steps of the strong breeze, within f32 rounding.
    use florigen::animation::sway::Part;
    for name in ["tulip", "gardenia", "lotus"] {
        let (geometry, result) = strong_breeze_fall(name);
        let asset = asset(name);
        let data = asset.clip("fall_strong").expect("clip");
        let shape = &geometry.leaves.surfaces[1];
        let mut worst = 0.0f64;
        for k in 0..=((data.duration() / 0.5) as usize) {
            let time = k as f64 * 0.5;
            let world = Pose::at(&asset, Some(data), time as f32).world(&asset);
            for (i, rest) in geometry.leaves.placements.iter().enumerate() {
                let drawn = result.sway.part_pose(Part::Leaf(i), rest, time);
                let node = world[asset.node(&format!("leaf.{i}")).expect("leaf")];
                for v in shape.positions.iter().step_by(7) {
                    let ours = drawn.apply(v.as_dvec3());
                    let file = node.transform_point3(*v).as_dvec3();
                    worst = worst.max((ours - file).length());
                }
            }
        }
        eprintln!(
            "{name}: leaf vertices {:.4} mm from Sway::part_pose",
            worst * 1e3
        );
        assert!(worst < 1e-4, "{name}: {worst} m");
    }
}

/// The bending side axes of a built plant: per axis, its name, its joints' node indices (base
/// first), the stem joint it grows from and its frustums' centres at rest (plant frame).
fn bent_axes(asset: &Asset, name: &str) -> Vec<(String, Vec<usize>, usize, Vec<Vec3>)> {
    let geometry = plant::grow(&table(name), Resolution::default());
    geometry
        .axes
        .iter()
        .filter_map(|axis| {
            let n = &axis.placement.name;
            let path = &geometry.axis_shapes[axis.shape].shape.path;
            let joints: Vec<usize> = (0..path.centres.len() - 1)
                .map(|j| asset.node(&florigen::names::axis_joint(n, j)))
                .collect::<Option<_>>()?;
            let parent = (0..asset.nodes.len())
                .find(|&p| asset.nodes[p].children.contains(&joints[0]))
                .expect("joint 0 has a parent");
            let centres = path
                .centres
                .iter()
                .map(|&c| axis.placement.apply(c).as_vec3())
                .collect();
            Some((n.clone(), joints, parent, centres))
        })
        .collect()
}

/// The largest displacement of each bending axis's tip from where its parent stem joint would
/// carry it rigidly, over a clip sampled every 50 ms from the file, m; and the largest
/// distance of a part hanging under one of its joints from the drawn axis's frustum, relative
/// to its rest distance, m.
fn side_bending(name: &str, clip: &str) -> (Vec<(String, f32)>, f32) {
    let asset = asset(name);
    let axes = bent_axes(&asset, name);
    let rest = Pose::rest(&asset).world(&asset);
    let data = asset.clip(clip).expect("clip");
    let carried = |world: &[glam::Mat4], node: usize, p: Vec3| {
        (world[node] * rest[node].inverse()).transform_point3(p)
    };
    let parts_off = |world: &[glam::Mat4], joints: &[usize], centres: &[Vec3]| {
        let line: Vec<Vec3> = (0..centres.len())
            .map(|k| carried(world, joints[k.min(joints.len() - 1)], centres[k]))
            .collect();
        let rest_line: Vec<Vec3> = (0..centres.len())
            .map(|k| carried(&rest, joints[k.min(joints.len() - 1)], centres[k]))
            .collect();
        let mut off = 0.0f32;
        for (j, &joint) in joints.iter().enumerate() {
            for &c in &asset.nodes[joint].children {
                if joints.contains(&c) {
                    continue;
                }
                let now = to_polyline(&line[j..j + 2], world[c].transform_point3(Vec3::ZERO));
                let then = to_polyline(&rest_line[j..j + 2], rest[c].transform_point3(Vec3::ZERO));
                off = off.max((now - then).abs());
            }
        }
        off
    };
    let mut peak = vec![0.0f32; axes.len()];
    let mut off = 0.0f32;
    for k in 0..=((data.duration() / 0.05) as usize) {
        let world = Pose::at(&asset, Some(data), k as f32 * 0.05).world(&asset);
        for (a, (_, joints, parent, centres)) in axes.iter().enumerate() {
            let tip = *centres.last().unwrap();
            let bent = carried(&world, *joints.last().unwrap(), tip);
            let rigid = carried(&world, *parent, tip);
            peak[a] = peak[a].max((bent - rigid).length());
            off = off.max(parts_off(&world, joints, centres));
        }
    }
    let named = axes.into_iter().map(|a| a.0).zip(peak).collect();
    (named, off)
}

#[test]
fn side_axes_bend_on_their_own_and_what_grows_on_them_stays_on_them() {
    // The gardenia's branches and the staked lily's pedicels: each tip against where the stem
    // joint it grows from would carry it rigidly, read back from the file.
    for name in ["gardenia", "lily"] {
        let (breeze, breeze_off) = side_bending(name, "fall_breeze");
        let (strong, strong_off) = side_bending(name, "fall_strong");
        assert!(!strong.is_empty(), "{name}: no bending side axis");
        let most = |v: &[(String, f32)]| v.iter().map(|x| x.1).fold(0.0, f32::max);
        for ((axis, b), (_, s)) in breeze.iter().zip(&strong) {
            eprintln!(
                "{name} {axis}: tip bends {:.2} mm (breeze), {:.2} mm (strong)",
                b * 1e3,
                s * 1e3
            );
        }
        eprintln!(
            "{name}: parts under side joints move off their frustum by {:.4} mm",
            breeze_off.max(strong_off) * 1e3
        );
        assert!(
            most(&strong) > 1e-3,
            "{name}: no side axis bends by a millimetre in the strong breeze"
        );
        assert!(
            most(&strong) > most(&breeze),
            "{name}: strong not over breeze"
        );
        // A part rides rigidly on its side frustum: only f32 rounding moves it off the axis.
        assert!(
            breeze_off.max(strong_off) < 1e-4,
            "{name}: a part leaves its axis"
        );
    }
}

#[test]
fn flowers_on_bending_axes_are_drawn_where_the_sway_says() {
    // `Sway::transform` of every flower (on a pedicel or a branch tip, riding a side axis's
    // top joint) against its node in the file, at 0.5 s steps of the strong breeze.
    use florigen::animation::sway::Part;
    for name in ["gardenia", "lily"] {
        let (geometry, result) = strong_breeze_fall(name);
        let asset = asset(name);
        let data = asset.clip("fall_strong").expect("clip");
        let mut worst = 0.0f64;
        for k in 0..=((data.duration() / 0.5) as usize) {
            let time = k as f64 * 0.5;
            let world = Pose::at(&asset, Some(data), time as f32).world(&asset);
            for (f, flower) in geometry.flowers.iter().enumerate() {
                let drawn = result.sway.part_pose(Part::Flower(f), &flower.frame, time);
                let node = world[asset.node(&flower.frame.name).expect("flower node")];
                for v in [
                    DVec3::ZERO,
                    DVec3::X * 0.02,
                    DVec3::Y * 0.02,
                    DVec3::Z * 0.02,
                ] {
                    let ours = drawn.translation + drawn.rotation * (v * drawn.scale);
                    let file = node.transform_point3(v.as_vec3()).as_dvec3();
                    worst = worst.max((ours - file).length());
                }
            }
        }
        eprintln!("{name}: flowers {:.4} mm from Sway::part_pose", worst * 1e3);
        assert!(worst < 1e-4, "{name}: {worst} m");
    }
}

#[test]
fn every_bundled_side_axis_stands_as_a_cantilever_of_its_own() {
    // Each bending side axis's chain, with what grows on it, carries its load under gravity
    // (a positive first mode: no buckling, which `Sway::simulate` would refuse).
    use florigen::animation::sway::side_chains;
    for name in ["gardenia", "lily", "orchid"] {
        let t = table(name);
        let geometry = plant::grow(&t, Resolution::default());
        for (chain, _) in side_chains(&t, &geometry) {
            let f = chain.natural_frequencies_hz().expect("stands")[0];
            eprintln!(
                "{name}: side axis from {:.3?} of {} loads: f1 {f:.2} Hz",
                chain.joints[0],
                chain.loads.len()
            );
            assert!(f.is_finite() && f > 0.0, "{name}: {f}");
        }
    }
}

#[test]
fn every_link_drawn_every_step_is_bit_for_bit_where_the_sway_says() {
    // `Sway::drawn_every_step` (the leaves' contacts' flowers and links, a link from the one
    // below it step by step) against `Sway::transform` asked at each step alone: every flower
    // and every link of the gardenia's branched, swaying plant, bit for bit.
    use florigen::animation::sway::{Part, PoseTables, Rigid};
    use florigen::physics::sway::SWAY_STEP_S;
    let (_, result) = strong_breeze_fall("gardenia");
    let sway = &result.sway;
    let steps = sway.steps.min(1500);
    let mut links: Vec<usize> = (0..sway.anchors.main_links).collect();
    for side in &sway.anchors.sides {
        links.extend(side.first..side.first + side.links());
    }
    let mut parts: Vec<(usize, Part)> = (0..sway.anchors.flowers.len())
        .map(|k| (sway.anchors.flowers[k], Part::Flower(k)))
        .collect();
    let mut tables = PoseTables::default();
    let mut compared = 0;
    // Flowers and the last links first: their tables fill those below them on the way.
    parts.extend(links.iter().rev().map(|&j| (j, Part::Link(j))));
    for (j, part) in parts {
        let drawn = sway.drawn_every_step(j, steps, SWAY_STEP_S, &mut tables);
        let asked: Vec<Rigid> = (0..=steps)
            .map(|n| sway.transform(part, n as f64 * SWAY_STEP_S))
            .collect();
        assert_eq!(drawn, asked, "{part:?}");
        compared += 1;
    }
    assert!(compared > 10, "{compared}");
}
