//! Does any organ of the flower pass through another? The flower posed at a time of the `bloom`
//! clip (petals and organs by their key shapes and two-phase weights, exactly as the clip plays
//! them), then every pair of organs tested triangle against triangle.
//!
//! An organ is a petal, a stamen (filament and anther), the pistil (ovary, style, stigma), the
//! calyx, the seed head or the column (with its anther cap): parts of one organ may touch each
//! other, organs may not. Two triangles intersect when an edge of one crosses the other
//! (segment–triangle test both ways); triangles lying in one plane are not counted (two distinct
//! curved organs never share a plane over a whole triangle).

use super::plant::{Placement, PlantGeometry};
use super::Surface;
use crate::animation::bloom;
use crate::species::SpeciesTable;
use glam::DVec3;

/// One organ's triangles at one moment, in the flower's frame.
#[derive(Clone, Debug)]
pub struct PosedOrgan {
    pub name: String,
    pub triangles: Vec<[DVec3; 3]>,
}

/// Key surfaces blended with two-phase weights: base + w₁·(key₁ − base) + w₂·(key₂ − base),
/// as the bloom clip draws them.
pub fn blend(keys: &[Surface], weights: [f64; 2]) -> Vec<DVec3> {
    let base = &keys[0];
    (0..base.positions.len())
        .map(|k| {
            let b = base.positions[k].as_dvec3();
            if keys.len() < 3 {
                return b;
            }
            b + weights[0] * (keys[1].positions[k].as_dvec3() - b)
                + weights[1] * (keys[2].positions[k].as_dvec3() - b)
        })
        .collect()
}

fn triangles(indices: &[u32], positions: &[DVec3], place: &Placement) -> Vec<[DVec3; 3]> {
    // Each vertex placed once, not once per triangle it is a corner of (about six).
    let placed: Vec<DVec3> = positions.iter().map(|&p| place.apply(p)).collect();
    indices
        .chunks_exact(3)
        .map(|t| [0, 1, 2].map(|k| placed[t[k] as usize]))
        .collect()
}

/// Every petal of the flower at time `t` of the `bloom` clip, with its whorl and index.
pub fn posed_petals(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    t: f64,
) -> Vec<((usize, usize), PosedOrgan)> {
    let mut out = Vec::new();
    let schedules = bloom::schedules(table);
    for whorl in &plant.whorls {
        let keys = &whorl.set.surfaces;
        // The petals of a whorl at the same weights (no lag between them, or all open) share
        // one blend.
        let mut blended: Option<([f64; 2], Vec<DVec3>)> = None;
        for (i, place) in whorl.set.placements.iter().enumerate() {
            let weights = schedules[whorl.index][i].weights(t);
            let positions = match blended.take() {
                Some((w, positions)) if w.map(f64::to_bits) == weights.map(f64::to_bits) => {
                    positions
                }
                _ => blend(keys, weights),
            };
            let organ = PosedOrgan {
                name: place.name.clone(),
                triangles: triangles(&keys[0].indices, &positions, place),
            };
            blended = Some((weights, positions));
            out.push(((whorl.index, i), organ));
        }
    }
    out
}

/// Two petals that pass through each other: when (s into the `bloom` clip) and which, as
/// (whorl, petal) with `a` the outer (or the same) whorl.
#[derive(Clone, Debug, PartialEq)]
pub struct PetalCrossing {
    pub t: f64,
    pub a: (usize, usize),
    pub b: (usize, usize),
}

/// The first two petals found passing through each other at the [`check_times`] with
/// `between` samples, the times in order, if any. Why a build checks this: petals of a whorl
/// are copies on one ring and whorls are placed by the table alone, so a table can be valid
/// field by field and still push a many-whorl flower's petals through each other.
pub fn first_petal_crossing(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    between: usize,
) -> Option<PetalCrossing> {
    use rayon::prelude::*;
    // The earliest time with a crossing, whatever the thread count.
    check_times(table, between)
        .into_par_iter()
        .find_map_first(|t| {
            let petals = posed_petals(table, plant, t);
            // Each petal's triangles boxed and sorted once per time, not once per pair.
            let sweeps: Vec<Sweep> = petals.iter().map(|(_, p)| Sweep::of(p)).collect();
            for (k, (a, _)) in petals.iter().enumerate() {
                for (l, (b, _)) in petals.iter().enumerate().skip(k + 1) {
                    if sweeps[k].crosses(&sweeps[l]) {
                        return Some(PetalCrossing { t, a: *a, b: *b });
                    }
                }
            }
            None
        })
}

/// Every organ of the flower at time `t` of the `bloom` clip.
pub fn posed_organs(table: &SpeciesTable, plant: &PlantGeometry, t: f64) -> Vec<PosedOrgan> {
    let mut out: Vec<PosedOrgan> = posed_petals(table, plant, t)
        .into_iter()
        .map(|(_, organ)| organ)
        .collect();
    let weights = bloom::organ_schedule(table).weights(t);
    let organs = &plant.organs;
    for (node, place) in organs.flattened() {
        let mesh = &organs.meshes[node.mesh];
        let positions = blend(&mesh.keys, weights);
        let tris = triangles(&mesh.keys[0].indices, &positions, &place);
        // Parts (`stamen.3.anther`, `pistil.style`) belong to the organ named before the dot.
        let organ = match node.name.split_once('.') {
            Some(("stamen", tail)) => {
                format!("stamen.{}", tail.split('.').next().unwrap_or(tail))
            }
            Some((head, _)) => head.to_string(),
            None => node.name.clone(),
        };
        match out.iter_mut().find(|o: &&mut PosedOrgan| o.name == organ) {
            Some(existing) => existing.triangles.extend(tris),
            None => out.push(PosedOrgan {
                name: organ,
                triangles: tris,
            }),
        }
    }
    out
}

/// The whole plant posed at one moment, in the plant's frame, grouped for the habit's checks.
#[derive(Clone, Debug)]
pub struct PosedPlant {
    /// Per leaf: its blade and its own petiole (one organ: they meet at the blade's base).
    pub leaves: Vec<PosedOrgan>,
    /// The stem and every branch and pedicel, by node name.
    pub axes: Vec<PosedOrgan>,
    /// Per flower: its receptacle, petals and organs (one organ each).
    pub flowers: Vec<PosedOrgan>,
}

/// The plant with every leaf at morph weights `leaf_weights` (mature, senescent) and every
/// flower's petals and organs at `flower_weights` (opening, bloom): the poses the clips pass
/// through at their key times (the `seasons` and `bloom` two-phase weights).
pub fn posed_plant(
    plant: &PlantGeometry,
    leaf_weights: [f64; 2],
    flower_weights: [f64; 2],
) -> PosedPlant {
    let identity = |name: &str| Placement {
        name: name.into(),
        translation: DVec3::ZERO,
        rotation: glam::DQuat::IDENTITY,
        scale: 1.0,
    };
    let axis_triangles = |side: &super::plant::SideAxis| {
        let surface = &plant.axis_shapes[side.shape].surface;
        let positions: Vec<DVec3> = surface.positions.iter().map(|p| p.as_dvec3()).collect();
        triangles(&surface.indices, &positions, &side.placement)
    };
    let blade = blend(&plant.leaves.surfaces, leaf_weights);
    let leaves = plant
        .leaves
        .placements
        .iter()
        .zip(&plant.leaf_sites)
        .map(|(place, site)| {
            let mut tris = triangles(&plant.leaves.surfaces[0].indices, &blade, place);
            if let Some(petiole) = site.petiole {
                tris.extend(axis_triangles(&plant.axes[petiole]));
            }
            PosedOrgan {
                name: place.name.clone(),
                triangles: tris,
            }
        })
        .collect();
    let stem: Vec<DVec3> = plant.stem.positions.iter().map(|p| p.as_dvec3()).collect();
    let mut axes = vec![PosedOrgan {
        name: crate::names::STEM.into(),
        triangles: triangles(&plant.stem.indices, &stem, &identity(crate::names::STEM)),
    }];
    // Petioles belong to their leaves above; the others (branches, pedicels) are axes.
    let petioles: Vec<usize> = plant.leaf_sites.iter().filter_map(|l| l.petiole).collect();
    axes.extend(
        plant
            .axes
            .iter()
            .enumerate()
            .filter(|(k, _)| !petioles.contains(k))
            .map(|(_, a)| PosedOrgan {
                name: a.placement.name.clone(),
                triangles: axis_triangles(a),
            }),
    );
    let head = posed_head(plant, flower_weights);
    let flowers = plant
        .flowers
        .iter()
        .map(|f| PosedOrgan {
            name: f.frame.name.clone(),
            triangles: head.iter().map(|t| t.map(|p| f.frame.apply(p))).collect(),
        })
        .collect();
    PosedPlant {
        leaves,
        axes,
        flowers,
    }
}

/// One flower's receptacle, petals and organs at `weights`, in the flower's frame.
fn posed_head(plant: &PlantGeometry, weights: [f64; 2]) -> Vec<[DVec3; 3]> {
    let mut out: Vec<[DVec3; 3]> = plant
        .receptacle
        .triangles()
        .map(|t| t.map(|p| p.as_dvec3()))
        .collect();
    for whorl in &plant.whorls {
        let positions = blend(&whorl.set.surfaces, weights);
        for place in &whorl.set.placements {
            out.extend(triangles(&whorl.set.surfaces[0].indices, &positions, place));
        }
    }
    for (node, place) in plant.organs.flattened() {
        let mesh = &plant.organs.meshes[node.mesh];
        let positions = blend(&mesh.keys, weights);
        out.extend(triangles(&mesh.keys[0].indices, &positions, &place));
    }
    out
}

/// Every flower of the plant at time `t` of the `bloom` clip, each on its own clock as the clip
/// plays it: flower k's petals on their own schedules (its offset and its own jitter,
/// [`bloom::flower_schedules`]), its organs on its organ schedule, an unopened bud held in the
/// bud shape. One organ per flower (receptacle, petals and organs), in the plant's frame.
pub fn posed_flowers(table: &SpeciesTable, plant: &PlantGeometry, t: f64) -> Vec<PosedOrgan> {
    plant
        .flowers
        .iter()
        .map(|flower| {
            let plan = flower.plan;
            let schedules = plan
                .opens
                .then(|| bloom::flower_schedules(table, plan.index, plan.offset_s));
            let mut head: Vec<[DVec3; 3]> = plant
                .receptacle
                .triangles()
                .map(|t| t.map(|p| p.as_dvec3()))
                .collect();
            for whorl in &plant.whorls {
                let keys = &whorl.set.surfaces;
                for (i, place) in whorl.set.placements.iter().enumerate() {
                    let weights = schedules
                        .as_ref()
                        .map_or([0.0; 2], |s| s[whorl.index][i].weights(t));
                    head.extend(triangles(&keys[0].indices, &blend(keys, weights), place));
                }
            }
            let weights = if plan.opens {
                bloom::organ_schedule_at(table, plan.offset_s).weights(t)
            } else {
                [0.0; 2]
            };
            for (node, place) in plant.organs.flattened() {
                let mesh = &plant.organs.meshes[node.mesh];
                let positions = blend(&mesh.keys, weights);
                head.extend(triangles(&mesh.keys[0].indices, &positions, &place));
            }
            PosedOrgan {
                name: flower.frame.name.clone(),
                triangles: head
                    .iter()
                    .map(|t| t.map(|p| flower.frame.apply(p)))
                    .collect(),
            }
        })
        .collect()
}

/// Times at which to check a plant's flowers against each other: every petal's and organ's
/// three key times of every flower that opens, and `between` evenly spaced samples over the
/// whole bloom, sorted, without repeats.
pub fn plant_check_times(table: &SpeciesTable, between: usize) -> Vec<f64> {
    let schedules = bloom::opening_flowers(table)
        .into_iter()
        .flat_map(|(_, k, offset)| {
            let organ = bloom::organ_schedule_at(table, offset);
            let petals = bloom::flower_schedules(table, k, offset);
            petals.into_iter().flatten().chain([organ])
        });
    key_and_even_times(schedules, 0.0, between)
}

/// Time 0, every schedule's three key times and `between` evenly spaced samples over (0, end)
/// (end: the latest bloom, at least `end_at_least`), sorted, without repeats.
fn key_and_even_times(
    schedules: impl IntoIterator<Item = bloom::PetalSchedule>,
    end_at_least: f64,
    between: usize,
) -> Vec<f64> {
    let mut times = vec![0.0];
    let mut end = end_at_least;
    for s in schedules {
        times.extend([s.bud, s.opening, s.bloom]);
        end = end.max(s.bloom);
    }
    times.extend((1..=between).map(|k| end * k as f64 / (between + 1) as f64));
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    times
}

/// How far from a leaf's attachment point its parent axis may touch it, m: the blade's base
/// (or petiole's) sits inside its parent, so near the node the two meet by design. Twice the
/// parent's radius there plus the petiole's base radius.
pub fn attachment_zone(plant: &PlantGeometry, leaf: usize) -> f64 {
    let site = &plant.leaf_sites[leaf];
    let petiole = site.petiole.map_or(0.0, |p| {
        plant.axis_shapes[plant.axes[p].shape].shape.path.radii[0]
    });
    super::plant::ATTACHMENT_ZONE * site.parent_radius + petiole
}

/// Every pair (leaf, other) where a leaf passes through an axis, another leaf or a flower,
/// in the posed plant. A leaf meeting its own parent axis within its [`attachment_zone`] is
/// its attachment, not a crossing; anywhere else it counts.
pub fn leaf_crossings(plant: &PlantGeometry, posed: &PosedPlant) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (i, leaf) in posed.leaves.iter().enumerate() {
        let site = &plant.leaf_sites[i];
        let parent = match site.parent {
            super::plant::AxisRef::Stem => crate::names::STEM.to_string(),
            super::plant::AxisRef::Side(a) => plant.axes[a].placement.name.clone(),
        };
        for axis in &posed.axes {
            let organ = if axis.name == parent {
                let zone = attachment_zone(plant, i);
                let far = |t: &[DVec3; 3]| t.iter().all(|p| (*p - site.attach).length() > zone);
                PosedOrgan {
                    name: leaf.name.clone(),
                    triangles: leaf.triangles.iter().copied().filter(far).collect(),
                }
            } else {
                leaf.clone()
            };
            if organs_intersect(&organ, axis) {
                out.push((leaf.name.clone(), axis.name.clone()));
            }
        }
        for other in posed.leaves[i + 1..].iter().chain(&posed.flowers) {
            if organs_intersect(leaf, other) {
                out.push((leaf.name.clone(), other.name.clone()));
            }
        }
    }
    out
}

/// The lowest point of the posed plant, m (the ground is y = 0).
pub fn lowest_point(posed: &PosedPlant) -> f64 {
    posed
        .leaves
        .iter()
        .chain(&posed.axes)
        .chain(&posed.flowers)
        .flat_map(|o| o.triangles.iter().flatten())
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min)
}

#[derive(Clone, Copy)]
struct Bounds {
    min: DVec3,
    max: DVec3,
}

impl Bounds {
    fn of(points: impl IntoIterator<Item = DVec3>) -> Bounds {
        let mut b = Bounds {
            min: DVec3::splat(f64::INFINITY),
            max: DVec3::splat(f64::NEG_INFINITY),
        };
        for p in points {
            b.min = b.min.min(p);
            b.max = b.max.max(p);
        }
        b
    }

    fn overlaps(&self, o: &Bounds) -> bool {
        self.min.cmple(o.max).all() && o.min.cmple(self.max).all()
    }
}

/// Does segment p→q cross triangle t (Möller–Trumbore, both ends included)?
fn segment_crosses(p: DVec3, q: DVec3, t: &[DVec3; 3]) -> bool {
    let dir = q - p;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = dir.cross(e2);
    let det = e1.dot(h);
    let scale = e1.length() * e2.length() * dir.length();
    if det.abs() <= 1e-12 * scale {
        return false;
    }
    let f = 1.0 / det;
    let s = p - t[0];
    let u = f * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(e1);
    let v = f * dir.dot(qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let along = f * e2.dot(qv);
    (0.0..=1.0).contains(&along)
}

/// Do two triangles intersect (not counting coplanar overlap)?
pub fn triangles_intersect(a: &[DVec3; 3], b: &[DVec3; 3]) -> bool {
    let edges = |t: &[DVec3; 3]| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])];
    edges(a).iter().any(|&(p, q)| segment_crosses(p, q, b))
        || edges(b).iter().any(|&(p, q)| segment_crosses(p, q, a))
}

/// Do two organs pass through each other?
pub fn organs_intersect(a: &PosedOrgan, b: &PosedOrgan) -> bool {
    contact(a, b).is_some()
}

/// Where two organs pass through each other (the centroid of the first crossing triangle of
/// `a` found), if they do. Sweeps along x over both triangle lists.
pub fn contact(a: &PosedOrgan, b: &PosedOrgan) -> Option<DVec3> {
    let (ba, bb) = (
        Bounds::of(a.triangles.iter().flatten().copied()),
        Bounds::of(b.triangles.iter().flatten().copied()),
    );
    if !ba.overlaps(&bb) {
        return None;
    }
    let near = |tris: &[[DVec3; 3]], other: &Bounds| -> Vec<([DVec3; 3], Bounds)> {
        tris.iter()
            .map(|t| (*t, Bounds::of(*t)))
            .filter(|(_, bt)| bt.overlaps(other))
            .collect()
    };
    let list_a = near(&a.triangles, &bb);
    let mut list_b = near(&b.triangles, &ba);
    if list_a.is_empty() || list_b.is_empty() {
        return None;
    }
    list_b.sort_by(|x, y| x.1.min.x.total_cmp(&y.1.min.x));
    let widest = list_b
        .iter()
        .map(|(_, bt)| bt.max.x - bt.min.x)
        .fold(0.0, f64::max);
    for (ta, bta) in &list_a {
        let start = list_b.partition_point(|(_, bt)| bt.min.x < bta.min.x - widest);
        for (tb, btb) in &list_b[start..] {
            if btb.min.x > bta.max.x {
                break;
            }
            if bta.overlaps(btb) && triangles_intersect(ta, tb) {
                return Some((ta[0] + ta[1] + ta[2]) / 3.0);
            }
        }
    }
    None
}

/// One organ's triangles with their boxes, binned on a grid, for testing it against many
/// others: the same answer as [`organs_intersect`] (a pair of triangles whose boxes overlap and
/// that intersect), without boxing both organs again for every pair, and with a triangle
/// tested only against the other's triangles in the grid cells its box meets. An x-sweep
/// (sorted by low x) did the same, but on a finely drawn petal (`--resolution-u 256`) the slab
/// of triangles within a triangle's x-range is a whole column of the petal.
struct Sweep {
    bounds: Bounds,
    triangles: Vec<([DVec3; 3], Bounds)>,
    grid: TriangleGrid,
}

/// Triangle indices binned on a uniform grid over their box: each in every cell its box meets,
/// so two triangles whose boxes overlap share a cell (the one holding a common point).
struct TriangleGrid {
    origin: DVec3,
    /// Edge of a cell, m.
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

/// Grid cells per triangle at most: bounds the grid's memory on a thin organ, whose box holds
/// far more cells of a triangle's size than it has triangles.
const CELLS_PER_TRIANGLE: f64 = 4.0;

impl TriangleGrid {
    fn of(bounds: &Bounds, boxes: &[Bounds]) -> TriangleGrid {
        let extent = (bounds.max - bounds.min).max(DVec3::ZERO);
        let mean_box = boxes
            .iter()
            .map(|b| (b.max - b.min).max_element())
            .sum::<f64>()
            / boxes.len().max(1) as f64;
        // About two triangles across a cell, coarser where that would be too many cells.
        let mut cell = (2.0 * mean_box).max(f64::MIN_POSITIVE);
        let budget = CELLS_PER_TRIANGLE * boxes.len().max(1) as f64;
        let cells_at = |cell: f64| ((extent / cell).floor() + DVec3::ONE).element_product();
        while cells_at(cell) > budget {
            cell *= 1.5;
        }
        let dims = ((extent / cell).floor() + DVec3::ONE)
            .to_array()
            .map(|d| d as usize);
        let mut grid = TriangleGrid {
            origin: bounds.min,
            cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        };
        for (k, b) in boxes.iter().enumerate() {
            grid.for_cells(b, |c| c.push(k as u32));
        }
        grid
    }

    /// The cells `b` meets (clamped to the grid), as index ranges per axis.
    fn range(&self, b: &Bounds) -> [std::ops::RangeInclusive<usize>; 3] {
        let index = |p: DVec3, axis: usize| {
            let i = ((p[axis] - self.origin[axis]) / self.cell).floor();
            (i.max(0.0) as usize).min(self.dims[axis] - 1)
        };
        [0, 1, 2].map(|axis| index(b.min, axis)..=index(b.max, axis))
    }

    fn for_cells(&mut self, b: &Bounds, mut f: impl FnMut(&mut Vec<u32>)) {
        let [xs, ys, zs] = self.range(b);
        for z in zs {
            for y in ys.clone() {
                for x in xs.clone() {
                    let i = (z * self.dims[1] + y) * self.dims[0] + x;
                    f(&mut self.cells[i]);
                }
            }
        }
    }

    /// Does any triangle in a cell `b` meets satisfy `hit`?
    fn any_near(&self, b: &Bounds, mut hit: impl FnMut(u32) -> bool) -> bool {
        let [xs, ys, zs] = self.range(b);
        for z in zs {
            for y in ys.clone() {
                for x in xs.clone() {
                    let i = (z * self.dims[1] + y) * self.dims[0] + x;
                    if self.cells[i].iter().any(|&k| hit(k)) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

impl Sweep {
    fn of(organ: &PosedOrgan) -> Sweep {
        let triangles: Vec<([DVec3; 3], Bounds)> = organ
            .triangles
            .iter()
            .map(|t| (*t, Bounds::of(*t)))
            .collect();
        let bounds = Bounds::of(organ.triangles.iter().flatten().copied());
        let boxes: Vec<Bounds> = triangles.iter().map(|(_, b)| *b).collect();
        Sweep {
            grid: TriangleGrid::of(&bounds, &boxes),
            bounds,
            triangles,
        }
    }

    /// Do the two organs pass through each other?
    fn crosses(&self, other: &Sweep) -> bool {
        if !self.bounds.overlaps(&other.bounds) {
            return false;
        }
        self.triangles
            .iter()
            .filter(|(_, b)| b.overlaps(&other.bounds))
            .any(|(ta, bta)| {
                other.grid.any_near(bta, |k| {
                    let (tb, btb) = &other.triangles[k as usize];
                    bta.overlaps(btb) && triangles_intersect(ta, tb)
                })
            })
    }
}

/// Names of every pair of organs that pass through each other.
pub fn intersecting_pairs(organs: &[PosedOrgan]) -> Vec<(String, String)> {
    let mut pairs = Vec::new();
    for i in 0..organs.len() {
        for j in i + 1..organs.len() {
            if organs_intersect(&organs[i], &organs[j]) {
                pairs.push((organs[i].name.clone(), organs[j].name.clone()));
            }
        }
    }
    pairs
}

/// Times at which to check the `bloom` clip: every petal's and the organs' three key times and
/// `between` evenly spaced samples over the clip, sorted, without repeats.
pub fn check_times(table: &SpeciesTable, between: usize) -> Vec<f64> {
    let organ = bloom::organ_schedule(table);
    let schedules = bloom::schedules(table).into_iter().flatten().chain([organ]);
    key_and_even_times(schedules, organ.bloom, between)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [DVec3; 3] {
        [DVec3::from(a), DVec3::from(b), DVec3::from(c)]
    }

    #[test]
    fn crossing_triangles_intersect_and_separate_ones_do_not() {
        let flat = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let through = tri([0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.3, 0.25, 1.0]);
        let above = tri([0.2, 0.2, 0.1], [0.2, 0.2, 1.0], [0.3, 0.25, 1.0]);
        let beside = tri([2.0, 0.2, -1.0], [2.0, 0.2, 1.0], [2.1, 0.25, 1.0]);
        assert!(triangles_intersect(&flat, &through));
        assert!(!triangles_intersect(&flat, &above));
        assert!(!triangles_intersect(&flat, &beside));
        // Symmetric, and a triangle crossing with no vertex of either inside the other.
        assert!(triangles_intersect(&through, &flat));
        let bar = tri([-1.0, 0.3, 0.0], [2.0, 0.3, 0.0], [0.5, 0.3, 0.5]);
        let wall = tri([0.0, 0.0, 0.1], [1.0, 1.0, 0.1], [0.5, 0.5, -2.0]);
        assert!(triangles_intersect(&bar, &wall));
    }

    #[test]
    fn the_gridded_sweep_answers_as_the_pairwise_test() {
        let (mut crossing, mut apart) = (0, 0);
        for name in ["lotus", "gardenia", "orchid"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("species/{name}.json"));
            let table = crate::species::load(&path).unwrap();
            let plant = crate::geometry::plant::grow(&table, Default::default());
            let times = check_times(&table, 4);
            // Petals at two different moments: the same petal in two shapes crosses itself,
            // neighbours at one moment stay apart.
            for pair in times.windows(2) {
                let mut organs: Vec<PosedOrgan> = posed_petals(&table, &plant, pair[0])
                    .into_iter()
                    .chain(posed_petals(&table, &plant, pair[1]))
                    .map(|(_, o)| o)
                    .collect();
                organs.truncate(24);
                let sweeps: Vec<Sweep> = organs.iter().map(Sweep::of).collect();
                for i in 0..organs.len() {
                    for j in i + 1..organs.len() {
                        let want = organs_intersect(&organs[i], &organs[j]);
                        assert_eq!(sweeps[i].crosses(&sweeps[j]), want, "{name} {i} {j}");
                        if want {
                            crossing += 1;
                        } else {
                            apart += 1;
                        }
                    }
                }
            }
        }
        assert!(
            crossing > 50 && apart > 50,
            "{crossing} crossing, {apart} apart"
        );
    }
}
