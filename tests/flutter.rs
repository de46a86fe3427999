//! The leaves' flutter against the flowers, read back from the written files (issue 12's
//! defect, issue 11 item 3): every leaf blade posed by the clip sampler (node transforms, morph
//! weights and skins as the file draws them) at every 20 ms of each fall clip and `lifecycle`
//! and at every key of a leaf's track, tested triangle against triangle with every petal and
//! organ still on its flower.

mod common;
use common::*;
use florigen::animation::fall::{self, FallSettings};
use florigen::animation::{bloom, Clip};
use florigen::build::LIFECYCLE_PAUSE_S;
use florigen::geometry::bezier::Resolution;
use florigen::geometry::intersect::triangles_intersect;
use florigen::gltf_reader::{self, Asset, ClipData, Pose};
use florigen::names;
use florigen::physics::Beaufort;
use glam::DVec3;
use std::collections::HashMap;

/// Longest interval between two checked instants, s.
const FRAME_S: f32 = 0.02;

/// A node's drawn triangles at a pose with their bounding box (a hidden season stage, scaled or
/// morphed to nothing, has none).
struct Drawn {
    node: usize,
    triangles: Vec<[DVec3; 3]>,
    boxes: Vec<(DVec3, DVec3)>,
    bounds: (DVec3, DVec3),
}

fn box_of(points: &[DVec3]) -> (DVec3, DVec3) {
    points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        })
}

fn overlap(a: &(DVec3, DVec3), b: &(DVec3, DVec3)) -> bool {
    a.0.cmple(b.1).all() && b.0.cmple(a.1).all()
}

fn drawn(asset: &Asset, pose: &Pose, world: &[glam::Mat4], node: usize) -> Option<Drawn> {
    let mesh = &asset.meshes[asset.nodes[node].mesh?];
    let mut triangles = Vec::new();
    for (prim, (positions, _)) in mesh
        .primitives
        .iter()
        .zip(pose.vertices(asset, world, node))
    {
        for t in prim.indices.chunks_exact(3) {
            let tri = [0, 1, 2].map(|k| positions[t[k] as usize].as_dvec3());
            if (tri[1] - tri[0]).cross(tri[2] - tri[0]).length() > 1e-14 {
                triangles.push(tri);
            }
        }
    }
    let boxes: Vec<_> = triangles.iter().map(|t| box_of(t)).collect();
    let bounds = boxes.iter().fold(
        (DVec3::INFINITY, DVec3::NEG_INFINITY),
        |(lo, hi), (a, b)| (lo.min(*a), hi.max(*b)),
    );
    (!triangles.is_empty()).then_some(Drawn {
        node,
        triangles,
        boxes,
        bounds,
    })
}

/// How close two triangles' boxes come for the pair to be tested exactly, m: more than the
/// boxes' overlap alone, so that parts kept a few millimetres apart are still counted as
/// checked (the contact keeps them about 8 mm apart, README "Leaves flutter").
const NEAR_M: f64 = 0.01;

fn grown(b: &(DVec3, DVec3)) -> (DVec3, DVec3) {
    (b.0 - DVec3::splat(NEAR_M), b.1 + DVec3::splat(NEAR_M))
}

/// Triangle pairs of `a` and `b` whose boxes come within [`NEAR_M`] (tested exactly) and those
/// that cross.
fn crossing(a: &Drawn, b: &Drawn) -> (usize, usize) {
    let (mut tested, mut crossed) = (0, 0);
    if !overlap(&grown(&a.bounds), &b.bounds) {
        return (0, 0);
    }
    for (ta, ba) in a.triangles.iter().zip(&a.boxes) {
        let ba = &grown(ba);
        if !overlap(ba, &b.bounds) {
            continue;
        }
        for (tb, bb) in b.triangles.iter().zip(&b.boxes) {
            if overlap(ba, bb) {
                tested += 1;
                crossed += usize::from(triangles_intersect(ta, tb));
            }
        }
    }
    (tested, crossed)
}

/// Whether a node holds a flower's parts: a flower's own node or its petals' holder.
fn is_flower_root(name: &str) -> bool {
    name == names::FLOWER
        || name == names::PETALS
        || matches!(names::flower_part(name), (Some(_), "" | "petals"))
}

/// Every node with a mesh below a flower's node or its petals' holder.
fn flower_parts(asset: &Asset) -> Vec<usize> {
    let mut out = Vec::new();
    let mut stack: Vec<usize> = (0..asset.nodes.len())
        .filter(|&i| is_flower_root(&asset.nodes[i].name))
        .collect();
    while let Some(i) = stack.pop() {
        if asset.nodes[i].mesh.is_some() {
            out.push(i);
        }
        stack.extend(&asset.nodes[i].children);
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The leaf index of a leaf blade's node (`leaf.<i>.<stage>`).
fn leaf_of(name: &str) -> Option<usize> {
    let rest = name.strip_prefix("leaf.")?;
    rest.split('.').next()?.parse().ok()
}

/// Each shed node's release in a clip (s from the clip's start): the fall simulation's, shifted
/// by the clip's offset. A flower part not listed (an organ of a flower that sheds its petals
/// alone) stays on its flower.
fn releases(name: &str, wind: Beaufort, offset_s: f64) -> HashMap<String, f64> {
    let table = florigen::species::load(&table_path(name)).unwrap();
    let plant = florigen::geometry::plant::grow(&table, Resolution::default());
    let result = fall::simulate(&table, &plant, wind, &FallSettings::default()).unwrap();
    result
        .petals
        .iter()
        .map(|p| (p.node.clone(), offset_s + p.release_s))
        .collect()
}

/// When node i leaves its flower: its own release, or that of the nearest node above it that is
/// shed (a whole flower's organs go with the flower's node); None if nothing above it is shed.
fn release_of(asset: &Asset, released: &HashMap<String, f64>, i: usize) -> Option<f64> {
    let mut at = Some(i);
    while let Some(k) = at {
        if let Some(&r) = released.get(&asset.nodes[k].name) {
            return Some(r);
        }
        at = (0..asset.nodes.len()).find(|&p| asset.nodes[p].children.contains(&k));
    }
    None
}

/// Where the fall starts in `lifecycle`: after the bloom (with its organs' tracks) and a pause.
fn lifecycle_offset(name: &str) -> f64 {
    let table = florigen::species::load(&table_path(name)).unwrap();
    let plant = florigen::geometry::plant::grow(&table, Resolution::default());
    let mut clip: Clip = bloom::clip(&table);
    clip.tracks
        .extend(bloom::organ_tracks(&table, &plant.organs));
    (clip.duration() + LIFECYCLE_PAUSE_S) as f64
}

/// The instants a clip is checked at: every [`FRAME_S`] and every key of a leaf's track.
fn instants(asset: &Asset, clip: &ClipData) -> Vec<f32> {
    let end = clip.duration();
    let steps = (end / FRAME_S).ceil() as usize;
    let mut times: Vec<f32> = (0..=steps).map(|k| (k as f32 * FRAME_S).min(end)).collect();
    for ch in &clip.channels {
        if leaf_of(&asset.nodes[ch.node].name).is_some()
            || asset.nodes[ch.node].name.starts_with("leaf.")
        {
            times.extend(&ch.times);
        }
    }
    times.sort_by(f32::total_cmp);
    times.dedup();
    times
}

#[derive(Default)]
struct Tally {
    frames: usize,
    pairs: usize,
    /// Triangle pairs tested and (instant, leaf, part) crossings of a leaf with another leaf,
    /// the stem or a side axis other than its own parent axis and petiole: measured, not held.
    plant_pairs: usize,
    plant_crossings: usize,
    plant_spans: std::collections::BTreeMap<(String, String, String), (f32, f32)>,
    /// (frame, leaf, flower part) crossings.
    crossings: usize,
    first: Vec<String>,
    /// Per (species clip, leaf, part): the first and last instant they cross.
    spans: std::collections::BTreeMap<(String, String, String), (f32, f32)>,
}

/// Whether a node is an axis of the plant: the stem, a branch, a pedicel or a petiole.
fn is_axis(name: &str) -> bool {
    name == names::STEM
        || ["branch.", "pedicel", "petiole."]
            .iter()
            .any(|p| name.starts_with(p))
}

/// Per leaf, the node names it meets by design: its parent axis (its base sits in it) and its
/// petiole (it is held at its tip).
fn own_axes(name: &str) -> Vec<[String; 2]> {
    use florigen::geometry::plant::AxisRef;
    let table = florigen::species::load(&table_path(name)).unwrap();
    let plant = florigen::geometry::plant::grow(&table, Resolution::default());
    let axis = |a: usize| plant.axes[a].placement.name.clone();
    plant
        .leaf_sites
        .iter()
        .map(|site| {
            let parent = match site.parent {
                AxisRef::Stem => names::STEM.to_string(),
                AxisRef::Side(a) => axis(a),
            };
            [parent, site.petiole.map(axis).unwrap_or_default()]
        })
        .collect()
}

/// Measures (not asserted) a posed leaf against the rest of the plant.
fn check_plant<'a>(
    tally: &mut Tally,
    (label, asset): (&str, &Asset),
    leaf: &Drawn,
    others: impl Iterator<Item = &'a Drawn>,
    own: &[[String; 2]],
    t: f32,
) {
    let l = &asset.nodes[leaf.node].name;
    let i = leaf_of(l).unwrap();
    for other in others {
        let o = &asset.nodes[other.node].name;
        if leaf_of(o) == Some(i) || own[i].contains(o) {
            continue;
        }
        let (tested, crossed) = crossing(leaf, other);
        tally.plant_pairs += tested;
        if crossed > 0 {
            tally.plant_crossings += 1;
            let span = tally
                .plant_spans
                .entry((label.to_string(), l.clone(), o.clone()))
                .or_insert((t, t));
            span.1 = t;
        }
    }
}

/// Checks one clip of one file.
fn check_clip(
    tally: &mut Tally,
    (name, asset): (&str, &Asset),
    clip_name: &str,
    released: &HashMap<String, f64>,
) {
    let own = own_axes(name);
    let label = format!("{name} {clip_name}");
    let clip = asset.clip(clip_name).unwrap();
    let parts = flower_parts(asset);
    assert!(!parts.is_empty(), "{name}: no flower parts");
    let leaves: Vec<usize> = (0..asset.nodes.len())
        .filter(|&i| asset.nodes[i].mesh.is_some() && leaf_of(&asset.nodes[i].name).is_some())
        .collect();
    for t in instants(asset, clip) {
        let pose = Pose::at(asset, Some(clip), t);
        let world = pose.world(asset);
        let attached: Vec<Drawn> = parts
            .iter()
            .filter(|&&i| release_of(asset, released, i).is_none_or(|r| f64::from(t) <= r))
            .filter_map(|&i| drawn(asset, &pose, &world, i))
            .collect();
        let posed_leaves: Vec<Drawn> = leaves
            .iter()
            .filter_map(|&i| drawn(asset, &pose, &world, i))
            .collect();
        let axes: Vec<Drawn> = (0..asset.nodes.len())
            .filter(|&i| is_axis(&asset.nodes[i].name))
            .filter_map(|i| drawn(asset, &pose, &world, i))
            .collect();
        for (k, leaf) in posed_leaves.iter().enumerate() {
            let others = posed_leaves[k + 1..].iter().chain(&axes);
            check_plant(tally, (&label, asset), leaf, others, &own, t);
            for part in &attached {
                let (tested, crossed) = crossing(leaf, part);
                tally.pairs += tested;
                if crossed == 0 {
                    continue;
                }
                tally.crossings += 1;
                let (l, p) = (&asset.nodes[leaf.node].name, &asset.nodes[part.node].name);
                let span = tally
                    .spans
                    .entry((format!("{name} {clip_name}"), l.clone(), p.clone()))
                    .or_insert((t, t));
                span.1 = t;
                if tally.first.len() < 12 {
                    tally
                        .first
                        .push(format!("{name} {clip_name} t = {t:.3}: {l} crosses {p}"));
                }
            }
        }
        tally.frames += 1;
    }
}

/// No leaf passes through a petal or organ still on its flower in any checked instant of a
/// fall clip or `lifecycle`, in any bundled plant.
#[test]
fn no_leaf_crosses_a_petal_or_organ_on_its_flower() {
    let mut tally = Tally::default();
    for name in SPECIES {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        for wind in Beaufort::ALL {
            let clip_name = fall::clip_name(wind);
            check_clip(
                &mut tally,
                (name, &asset),
                &clip_name,
                &releases(name, wind, 0.0),
            );
        }
        let released = releases(name, Beaufort::Breeze, lifecycle_offset(name));
        check_clip(&mut tally, (name, &asset), names::LIFECYCLE_CLIP, &released);
    }
    for ((clip, leaf, part), (from, to)) in &tally.spans {
        eprintln!("{clip}: {leaf} crosses {part} from {from:.3} to {to:.3} s");
    }
    for ((clip, leaf, part), (from, to)) in &tally.plant_spans {
        eprintln!("measured, not held: {clip}: {leaf} crosses {part} from {from:.3} to {to:.3} s");
    }
    println!(
        "measured, not held: {} triangle pairs of a leaf and another leaf or an axis tested, {} \
         (instant, leaf, part) crossings",
        tally.plant_pairs, tally.plant_crossings
    );
    println!(
        "{} instants, {} triangle pairs tested, {} (instant, leaf, part) crossings",
        tally.frames, tally.pairs, tally.crossings
    );
    assert!(
        tally.frames > SPECIES.len() * 4 * 50 && tally.pairs > 0,
        "checked {} instants, {} pairs",
        tally.frames,
        tally.pairs
    );
    assert!(
        tally.crossings == 0,
        "{} crossings over {} instants, first: {:#?}",
        tally.crossings,
        tally.frames,
        tally.first
    );
}
