//! The plant's sway in each wind, baked into joint tracks: the main stem's chain of links
//! (`physics::sway`) loaded by everything that rides on it, simulated in the same wind field as
//! the petals, its joints `stem.joint.<j>` (one per frustum, at its base) animated by rotation.
//!
//! What rides on which joint: a part rides rigidly on the link it grows from (a leaf or pedicel
//! on the stem's frustum it leaves, a flower on its pedicel's top link, a branch's leaves and
//! flowers on the branch's links), so it stays exactly where the drawn axis is. Branches and
//! pedicels bend as chains of their own (`physics::sway::side_chain`), base-excited by the stem
//! link they grow from, their joints `<axis>.joint.<j>` children of that link's joint; links are
//! numbered stem first, then each bending axis's ([`Anchors`]). Each leaf also flutters about
//! its attachment (`physics::flutter`), driven by its link's motion and the same wind, baked as
//! rotation keys of its node `leaf.<i>`. [`Sway::transform`] is where any part is drawn at a time:
//! whatever needs the plant's parts where a client draws them (the fall's obstacles) asks it.
//!
//! Time: a sway starts bent by the mean wind (the static deflection) at t = 0 of its fall clip;
//! `lifecycle` holds that pose until its fall begins and then plays the same sway, so a petal's
//! release sees the same flower in both clips.

use super::fall::PetalFall;
use super::flutter_contact;
use super::keyframes::{reduce_with_clearance, same_hemisphere, Tolerance};
use super::{Interpolation, Track, TrackValues};
use crate::geometry::plant::{AxisRef, Placement, PlantGeometry};
use crate::geometry::Surface;
use crate::physics::flutter::{self, Attachment, Base, FlutterRecord, LeafPlate};
use crate::physics::sway::{self, Chain, Drag, Load, SwayError, SwayRecord};
use crate::physics::wind::FixedPoint;
use crate::physics::{Beaufort, Wind};
use crate::species::SpeciesTable;
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Mutex;

/// Largest error of any drawn vertex from the reduced joint tracks, m (the fall's 1 mm key
/// budget, shared out over the chain's joints, whose errors add up the chain).
pub const SWAY_TOLERANCE_M: f64 = 1e-3;
/// Interval the sway is sampled at for key reduction, s (the stem's modes above ~10 Hz carry
/// sub-millimetre motion).
pub const SWAY_SAMPLE_S: f64 = 0.02;

/// Which link each part rides on, by link id: the main stem's links are 0 … n − 1, then each
/// bending side axis's (branches and pedicels, [`bends`]) follow in turn ([`SideAnchor::first`]
/// onwards, base first). None for a part growing from the crown at the ground (a rosette's
/// leaves and their petioles: a lotus leaf rises from the rhizome, not from the flower's
/// peduncle), which the stem neither carries nor moves.
#[derive(Clone, Debug, PartialEq)]
pub struct Anchors {
    pub leaves: Vec<Option<usize>>,
    /// Per `PlantGeometry::axes`: the link it rides on (a bending axis: the link its base
    /// grows from; its own links carry what grows on it).
    pub axes: Vec<Option<usize>>,
    pub flowers: Vec<usize>,
    /// The side axes that bend as chains of their own.
    pub sides: Vec<SideAnchor>,
    /// Links of the main stem.
    pub main_links: usize,
}

/// A side axis that bends: a chain of its own on the link it grows from.
#[derive(Clone, Debug, PartialEq)]
pub struct SideAnchor {
    /// Index into `PlantGeometry::axes`.
    pub axis: usize,
    /// The main stem's link its base grows from (None: from the ground).
    pub parent: Option<usize>,
    /// The link id of its first link.
    pub first: usize,
    /// Its frustums' centres at rest, plant frame, base first.
    pub centres: Vec<DVec3>,
}

impl SideAnchor {
    /// Its links.
    pub fn links(&self) -> usize {
        self.centres.len() - 1
    }
}

impl Anchors {
    /// The side axis (index into `sides`) and its own link for a link id, None for the main
    /// stem's.
    pub fn side_of(&self, link: usize) -> Option<(usize, usize)> {
        let s = self.sides.iter().rposition(|side| side.first <= link)?;
        Some((s, link - self.sides[s].first))
    }

    /// The main stem's link a link id rides on (itself, or the one its side axis grows from).
    pub fn main_link(&self, link: usize) -> Option<usize> {
        match self.side_of(link) {
            None => Some(link),
            Some((s, _)) => self.sides[s].parent,
        }
    }
}

/// Whether a side axis bends as a chain of its own: branches and pedicels do; a petiole does
/// not (its bending is its leaf's flutter spring, `physics::flutter`'s petiole attachment: a
/// chain would count that compliance twice).
pub fn bends(side: &crate::geometry::plant::SideAxis) -> bool {
    side.kind != crate::geometry::plant::AxisKind::Petiole
}

/// The link whose segment lies nearest to `p` (the upper one where two meet).
pub fn link_of(centres: &[DVec3], p: DVec3) -> usize {
    let mut best = (f64::INFINITY, 0);
    for k in 0..centres.len() - 1 {
        let (a, b) = (centres[k], centres[k + 1]);
        let ab = b - a;
        let s = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
        let d = (p - (a + ab * s)).length();
        if d <= best.0 + 1e-12 {
            best = (d, k);
        }
    }
    best.1
}

/// Where each part of the plant rides.
pub fn anchors(table: &SpeciesTable, plant: &PlantGeometry) -> Anchors {
    let centres = &plant.stem_axis.centres;
    let main_links = centres.len() - 1;
    let top = main_links - 1;
    let mut axes: Vec<Option<usize>> = plant
        .axes
        .iter()
        .map(|a| Some(link_of(centres, a.placement.translation)))
        .collect();
    let mut sides: Vec<SideAnchor> = Vec::new();
    let mut side_of_axis = vec![None; plant.axes.len()];
    for (a, side) in plant.axes.iter().enumerate().filter(|(_, s)| bends(s)) {
        let path = &plant.axis_shapes[side.shape].shape.path;
        let first = sides.last().map_or(main_links, |s| s.first + s.links());
        side_of_axis[a] = Some(sides.len());
        sides.push(SideAnchor {
            axis: a,
            parent: axes[a],
            first,
            centres: path
                .centres
                .iter()
                .map(|&c| side.placement.apply(c))
                .collect(),
        });
    }
    let on_side = |a: usize, p: Option<DVec3>| {
        side_of_axis[a].map(|s: usize| {
            let side = &sides[s];
            side.first + p.map_or(side.links() - 1, |p| link_of(&side.centres, p))
        })
    };
    let rosette = table
        .leaves
        .arrangement
        .as_ref()
        .is_some_and(|a| a.kind == crate::species::LeafKind::Rosette);
    let leaves: Vec<Option<usize>> = plant
        .leaf_sites
        .iter()
        .map(|site| match site.parent {
            AxisRef::Stem if rosette && site.field == "leaves.arrangement" => None,
            AxisRef::Stem => Some(link_of(centres, site.attach)),
            AxisRef::Side(a) => on_side(a, Some(site.attach)).or(axes[a]),
        })
        .collect();
    for (site, &link) in plant.leaf_sites.iter().zip(&leaves) {
        if let Some(p) = site.petiole {
            axes[p] = link;
        }
    }
    let flowers = plant
        .flowers
        .iter()
        .map(|f| match (f.pedicel, f.plan.site) {
            (Some(p), _) => on_side(p, None).or(axes[p]).unwrap_or(top),
            (None, crate::species::FlowerSite::BranchTip(b)) => {
                on_side(b, None).or(axes[b]).unwrap_or(top)
            }
            (None, _) => top,
        })
        .collect();
    Anchors {
        leaves,
        axes,
        flowers,
        sides,
        main_links,
    }
}

/// Area, area-weighted unit normal, centroid and the farthest vertex from it of a surface.
fn plate(surface: &Surface, place: &Placement) -> (f64, DVec3, DVec3, f64) {
    let (mut area, mut normal, mut centroid) = (0.0, DVec3::ZERO, DVec3::ZERO);
    for [a, b, c] in surface.triangles() {
        let [a, b, c] = [a, b, c].map(|v| place.apply(v.as_dvec3()));
        let n = (b - a).cross(c - a) * 0.5;
        area += n.length();
        normal += n;
        centroid += (a + b + c) / 3.0 * n.length();
    }
    let centroid = centroid / area.max(1e-300);
    let extent = surface
        .positions
        .iter()
        .map(|v| (place.apply(v.as_dvec3()) - centroid).length())
        .fold(0.0, f64::max);
    (area, normal.normalize_or_zero(), centroid, extent)
}

/// A load and how far the part it stands for reaches from its point, m.
type Rider = (Load, f64);

/// Every leaf's and flower's mass and air load with the link id it rides on: leaves as plates
/// of their mature shape that reconfigure, flowers as bluff bodies of their open petals'
/// silhouette across the wind (half their area projected on the plane normal to +X: the near
/// and far sides of a flower overlap). Each load's `link` is left 0 for its chain to set.
fn part_riders(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    anchors: &Anchors,
) -> Vec<(usize, Rider)> {
    let mut riders = Vec::new();
    let leaf_shape = &plant.leaves.surfaces[1.min(plant.leaves.surfaces.len() - 1)];
    for (place, &link) in plant.leaves.placements.iter().zip(&anchors.leaves) {
        let Some(link) = link else { continue };
        let (area, normal, centroid, extent) = plate(leaf_shape, place);
        let load = Load {
            link: 0,
            point: centroid,
            mass: area * sway::LEAF_AREAL_DENSITY_KG_M2,
            drag: Drag::Plate {
                normal,
                area,
                reconfigures: true,
            },
        };
        riders.push((link, (load, extent)));
    }
    let sigma = table.flower.petal_areal_density_kg_m2;
    for (flower, &link) in plant.flowers.iter().zip(&anchors.flowers) {
        let (mut mass, mut frontal, mut moment, mut extent) = (0.0, 0.0, DVec3::ZERO, 0.0f64);
        for whorl in &plant.whorls {
            let shape = whorl.set.surfaces.last().expect("three keys");
            for placement in &whorl.set.placements {
                let world = Placement {
                    name: String::new(),
                    translation: flower.frame.apply(placement.translation),
                    rotation: flower.frame.rotation * placement.rotation,
                    scale: flower.frame.scale * placement.scale,
                };
                let (area, normal, centroid, reach) = plate(shape, &world);
                mass += area * sigma;
                frontal += 0.5 * area * normal.x.abs();
                moment += centroid * area * sigma;
                extent = extent.max(reach + (centroid - flower.frame.translation).length());
            }
        }
        let point = if mass > 0.0 {
            moment / mass
        } else {
            flower.frame.translation
        };
        let load = Load {
            link: 0,
            point,
            mass,
            drag: Drag::Bluff { area: frontal },
        };
        riders.push((link, (load, extent)));
    }
    riders
}

/// How far from each joint of `chain` the parts it carries (`riders`) reach, m (for the key
/// tolerance).
fn reach(chain: &Chain, riders: &[Rider]) -> Vec<f64> {
    (0..chain.joints.len() - 1)
        .map(|j| {
            let c = chain.joints[j];
            riders
                .iter()
                .filter(|(l, _)| l.link >= j)
                .map(|(l, e)| (l.point - c).length() + e)
                .chain([(chain.joints[chain.joints.len() - 1] - c).length()])
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The stem's chain with every part's mass and air load on the main link it rides on (the
/// parts of a bending side axis on the link that axis grows from: the side axis's dynamics do
/// not push back on the stem), the side axes as stretches of stem; and each joint's reach.
pub fn plant_chain(table: &SpeciesTable, plant: &PlantGeometry) -> (Chain, Vec<f64>) {
    let axis = &plant.stem_axis;
    let mut chain = sway::stem_chain(&axis.centres, &axis.radii, sway::STEM_YOUNGS_MODULUS_PA);
    let anchors = anchors(table, plant);
    let top = anchors.main_links - 1;
    let mut riders: Vec<Rider> = chain.loads.iter().map(|l| (*l, 0.0)).collect();
    for (link, (load, extent)) in part_riders(table, plant, &anchors) {
        let is_leaf = matches!(load.drag, Drag::Plate { .. });
        let main = match (anchors.main_link(link), is_leaf) {
            (Some(main), _) => main,
            (None, true) => continue,
            (None, false) => top,
        };
        riders.push((Load { link: main, ..load }, extent));
    }
    for (side, &link) in plant.axes.iter().zip(&anchors.axes) {
        let Some(link) = link.and_then(|l| anchors.main_link(l)) else {
            continue;
        };
        let path = &plant.axis_shapes[side.shape].shape.path;
        for k in 0..path.centres.len() - 1 {
            let (a, b) = (
                side.placement.apply(path.centres[k]),
                side.placement.apply(path.centres[k + 1]),
            );
            let r = 0.5 * (path.radii[k] + path.radii[k + 1]);
            let length = (b - a).length();
            let load = Load {
                link,
                point: a.lerp(b, 0.5),
                mass: sway::STEM_DENSITY_KG_M3 * std::f64::consts::PI * r * r * length,
                drag: Drag::Cylinder {
                    axis: (b - a).normalize_or(DVec3::Y),
                    frontal_area: 2.0 * r * length,
                },
            };
            riders.push((load, 0.5 * length));
        }
    }
    chain.loads = riders.iter().map(|(l, _)| *l).collect();
    let reach = reach(&chain, &riders);
    (chain, reach)
}

/// Each bending side axis's own chain ([`sway::side_chain`], its frustums' radii as placed)
/// with the leaves and flowers growing on it as its loads, and each joint's reach.
pub fn side_chains(table: &SpeciesTable, plant: &PlantGeometry) -> Vec<(Chain, Vec<f64>)> {
    let anchors = anchors(table, plant);
    let parts = part_riders(table, plant, &anchors);
    anchors
        .sides
        .iter()
        .map(|side| {
            let axis = &plant.axes[side.axis];
            let path = &plant.axis_shapes[axis.shape].shape.path;
            let radii: Vec<f64> = path
                .radii
                .iter()
                .map(|r| r * axis.placement.scale)
                .collect();
            let mut chain = sway::side_chain(&side.centres, &radii, sway::STEM_YOUNGS_MODULUS_PA);
            let mut riders: Vec<Rider> = chain.loads.iter().map(|l| (*l, 0.0)).collect();
            riders.extend(parts.iter().filter_map(|&(link, (load, extent))| {
                let own = link.checked_sub(side.first).filter(|&j| j < side.links())?;
                Some((Load { link: own, ..load }, extent))
            }));
            chain.loads = riders.iter().map(|(l, _)| *l).collect();
            let reach = reach(&chain, &riders);
            (chain, reach)
        })
        .collect()
}

/// The written sway of one wind: per joint, its local rotation keys (the parent joint's frame;
/// the first joint's, the plant's), and the simulation behind them.
#[derive(Clone, Debug)]
pub struct Sway {
    pub wind: Beaufort,
    /// Rest positions of the joints (n) and the stem's top, plant frame.
    pub joints: Vec<DVec3>,
    /// Per joint, key times (s from the clip's start) and local rotations as a client reads
    /// them from the file (`gltf_writer::as_written` of `written`): the frames petals are baked
    /// in.
    pub keys: Vec<(Vec<f64>, Vec<DQuat>)>,
    /// Per joint, the rotations its track hands the writer (which rounds them to `keys`).
    pub written: Vec<Vec<DQuat>>,
    pub chain: Chain,
    pub record: Option<SwayRecord>,
    /// Where each part rides.
    pub anchors: Anchors,
    /// Per leaf (`PlantGeometry::leaves` order), its flutter.
    pub leaves: Vec<LeafSway>,
    /// Per bending side axis (`anchors.sides` order), its own chain's sway.
    pub sides: Vec<SideSway>,
    /// Steps of [`sway::SWAY_STEP_S`] the sway and the leaves' flutter were simulated for.
    pub steps: usize,
    /// Link poses already worked out (see [`PoseCache`]).
    poses: PoseCache,
}

/// A bending side axis's sway as written: its joints `<axis>.joint.<j>` (one per frustum, at
/// its base; joint 0 a child of the stem joint it grows from) turned relative to the link it
/// grows from.
#[derive(Clone, Debug)]
pub struct SideSway {
    /// Its node name (`branch.<b>`, `pedicel.<k>`).
    pub name: String,
    /// Rest positions of its joints and its tip, plant frame.
    pub joints: Vec<DVec3>,
    /// Per joint, key times and local rotations as a client reads them, and as handed to the
    /// writer (as the main stem's).
    pub keys: Vec<(Vec<f64>, Vec<DQuat>)>,
    pub written: Vec<Vec<DQuat>>,
    pub chain: Chain,
    /// Its motion relative to the link it grows from; None where its bending never moves a
    /// vertex by [`SWAY_TOLERANCE_M`] (then it has no tracks and rides rigidly).
    pub record: Option<SwayRecord>,
    /// The most its bending moves any vertex over the clip, m (an upper bound: every hinge's
    /// largest turn times the reach of what it carries, summed).
    pub peak_m: f64,
}

/// One leaf's flutter as written.
#[derive(Clone, Debug)]
pub struct LeafSway {
    /// Its plate on its spring.
    pub plate: LeafPlate,
    /// Its attachment (its node's origin) and rest rotation, plant frame.
    pub attach: DVec3,
    pub rest: DQuat,
    /// Key times (s from the clip's start) and the node's local rotations as a client reads
    /// them; none if the leaf never moves a vertex by [`SWAY_TOLERANCE_M`] from its rest (it
    /// then has no track and holds its rest rotation).
    pub keys: (Vec<f64>, Vec<DQuat>),
    /// The rotations its track hands the writer.
    pub written: Vec<DQuat>,
    /// Its largest turn about its attachment over the clip, rad, and the largest excursion of
    /// a vertex that gives, m (|θ| × reach).
    pub peak_turn_rad: f64,
    /// The simulated turn its keys were reduced from.
    pub record: FlutterRecord,
}

/// A rigid map of plant-frame points, p ↦ rotation·p + translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid {
    pub rotation: DQuat,
    pub translation: DVec3,
}

impl Rigid {
    pub const IDENTITY: Rigid = Rigid {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }
}

/// A part of the plant, for [`Sway::transform`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// `leaf.<i>`.
    Leaf(usize),
    /// `PlantGeometry::axes[a]` (a branch, pedicel or petiole) as a rigid part: where the link
    /// it rides on carries it (a bending axis: the stem link its base grows from; its own
    /// links bend from there, each a [`Part::Link`] of its skinned mesh's joints).
    Axis(usize),
    /// `PlantGeometry::flowers[k]`'s frame.
    Flower(usize),
    /// A link by its id ([`Anchors`]): where anything riding on it rigidly is drawn.
    Link(usize),
}

/// Link poses already worked out, by link and the bits of their clip time. A petal's frame is
/// asked for at the same instants by its flight, by its key baking (twice per sample) and, on
/// the sway's grid, by every petal held under the same flower; each pose is j + 1 slerps. The
/// cached pose is the very value [`Sway::link_pose`] computes, so nothing changes but the
/// time. Emptied whenever the keys change ([`Sway::end_at`]) and when it grows past
/// [`POSE_CACHE_ENTRIES`]; a clone starts empty.
#[derive(Debug, Default)]
struct PoseCache(Mutex<PoseMap>);

/// A link pose (joint position, world rotation) by (link, clip time bits).
/// Links' poses at every sway step, by link id ([`Sway::drawn_every_step`]).
pub type PoseTables = HashMap<usize, Vec<(DVec3, DQuat)>>;
type PoseMap = HashMap<(usize, u64), (DVec3, DQuat), BuildHasherDefault<PoseHasher>>;

/// Poses a cache holds at most before it starts again (about 80 bytes each: a few MB).
const POSE_CACHE_ENTRIES: usize = 1 << 16;

impl Clone for PoseCache {
    fn clone(&self) -> PoseCache {
        PoseCache::default()
    }
}

/// Multiply-rotate hashing of a (link, time bits) key: the default SipHash costs about as much
/// as a cheap pose.
#[derive(Default)]
struct PoseHasher(u64);

impl Hasher for PoseHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// Why a plant cannot sway.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlantSwayError {
    #[error("stem: {0}; a stiffer or thicker stem (stem.segments radii), or stem.staked")]
    Chain(#[from] SwayError),
    #[error("{axis}: {source}; a stiffer or thicker axis (its spec's radii)")]
    Side { axis: String, source: SwayError },
    #[error(
        "leaf {leaf} ({field}): its attachment does not carry its weight (gravity's moment \
         exceeds its spring); a stiffer or thicker leaves.petiole"
    )]
    Leaf { leaf: usize, field: String },
}

/// Steps of the sway between the samples a leaf's keys are reduced from (8 ms: a leaf's
/// modes are 2–10 Hz, sampled ≥ 12 times a cycle).
pub const LEAF_SAMPLE_STEPS: usize = 2;

impl Sway {
    /// The sway in `wind_kind` over `duration_s`, in the petals' wind field (same seed and
    /// scales); a staked stem stands still (no record, one key per joint), its leaves still
    /// flutter.
    pub fn simulate(
        table: &SpeciesTable,
        plant: &PlantGeometry,
        wind_kind: Beaufort,
        duration_s: f64,
    ) -> Result<Sway, PlantSwayError> {
        let (chain, reach) = plant_chain(table, plant);
        let links = chain.joints.len() - 1;
        let wind = petal_wind(wind_kind, table, plant);
        let record = match table.stem.staked {
            true => None,
            false => Some(chain.simulate(&wind, duration_s)?),
        };
        let (keys, written) = match &record {
            Some(record) => joint_keys(record, &reach),
            None => (
                vec![(vec![0.0], vec![DQuat::IDENTITY]); links],
                vec![vec![DQuat::IDENTITY]; links],
            ),
        };
        let anchors = anchors(table, plant);
        let steps = (duration_s / sway::SWAY_STEP_S).ceil() as usize;
        let sides = side_sways(table, plant, (&chain, record.as_ref()), &wind, duration_s)?;
        let context = LeafContext {
            chain: &chain,
            record: record.as_ref(),
            wind: &wind,
            steps,
            anchors: &anchors,
            sides: &sides,
        };
        let unit_box = leaf_unit_box(plant);
        let leaves = leaf_plates(plant)
            .into_iter()
            .enumerate()
            .map(|(i, (plate, attach))| {
                let rest = &plant.leaves.placements[i];
                let at = (attach, anchors.leaves[i]);
                context
                    .flutter(plate, at, (rest, unit_box), |_, _| Vec::new(), None)
                    .map_err(|_| leaf_error(plant, i))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Sway {
            wind: wind_kind,
            joints: chain.joints.clone(),
            keys,
            written,
            chain,
            record,
            anchors,
            leaves,
            sides,
            steps,
            poses: PoseCache::default(),
        })
    }

    /// Simulates again, against the flowers' petals and organs still on them
    /// ([`flutter_contact`]), the flutter of every leaf that can reach one; `wind` is this
    /// sway's ([`petal_wind`]), `petals` the fall's (their releases), `proxies`
    /// [`flutter_contact::FlowerProxies::of`] `plant`.
    pub fn meet_flowers(
        &mut self,
        table: &SpeciesTable,
        plant: &PlantGeometry,
        proxies: &flutter_contact::FlowerProxies,
        wind: &Wind,
        petals: &[PetalFall],
    ) -> Result<(), PlantSwayError> {
        let Some(blade) = plant.leaves.surfaces.get(1) else {
            return Ok(());
        };
        let near: Vec<(DVec3, f64)> = self
            .leaves
            .iter()
            .map(|l| (l.attach, l.plate.reach + flutter_contact::NEAR_SLACK_M))
            .collect();
        let parts = flutter_contact::flower_parts(table, plant, proxies, petals, &near);
        if parts.is_empty() {
            return Ok(());
        }
        let dt = sway::SWAY_STEP_S;
        let mut tables = PoseTables::default();
        let mut flowers: Vec<Option<Vec<Rigid>>> = vec![None; plant.flowers.len()];
        for p in &parts {
            if flowers[p.flower].is_none() {
                let j = self.anchors.flowers[p.flower];
                flowers[p.flower] = Some(self.drawn_every_step(j, self.steps, dt, &mut tables));
            }
        }
        // The leaves whose reach comes near a part at rest, and the links they ride on, drawn.
        let candidates: Vec<usize> = (0..self.leaves.len())
            .filter(|&i| {
                let (attach, reach) = near[i];
                parts
                    .iter()
                    .any(|p| (p.proxy.centre - attach).length() < reach + p.proxy.radius)
            })
            .collect();
        let mut links: HashMap<usize, Vec<Rigid>> = HashMap::default();
        for &i in &candidates {
            if let Some(j) = self.anchors.leaves[i].filter(|j| !links.contains_key(j)) {
                let drawn = self.drawn_every_step(j, self.steps, dt, &mut tables);
                links.insert(j, drawn);
            }
        }
        let flower_sweeps: Vec<Option<flutter_contact::Sweep>> = (flowers.iter().enumerate())
            .map(|(k, f)| {
                let origin = plant.flowers[k].frame.translation;
                f.as_ref().map(|f| flutter_contact::Sweep::of(f, origin))
            })
            .collect();
        let link_sweeps: HashMap<usize, flutter_contact::Sweep> = (links.iter())
            .map(|(&j, l)| (j, flutter_contact::Sweep::of(l, self.rest_joint(j))))
            .collect();
        // Thinned once per leaf size (a leaf's frame is at unit scale) for every wind.
        let mut met = Vec::new();
        for i in candidates {
            let place = &plant.leaves.placements[i];
            let local = proxies.blade(place.scale, || leaf_blade_proxy(blade, place.scale));
            let proxy = local.placed(|p| place.apply(p), place.scale);
            let drawn = Drawn {
                flowers: &flowers,
                links: &links,
                flower_sweeps: &flower_sweeps,
                link_sweeps: &link_sweeps,
            };
            let Some(obstacles) = self.leaf_obstacles(i, &proxy, &parts, drawn) else {
                continue;
            };
            if let Some(touched) = self.flutter_against(i, plant, wind, &obstacles)? {
                met.push((i, touched));
            }
        }
        for (i, leaf) in met {
            self.leaves[i] = leaf;
        }
        Ok(())
    }

    /// What leaf i (its blade's proxy `proxy`, placed) may strike: the parts close enough
    /// that it can reach them as the flowers and its link are drawn (`drawn`: per flower and
    /// per link, every step), or None if none is.
    fn leaf_obstacles<'a>(
        &self,
        i: usize,
        proxy: &flutter_contact::Proxy,
        parts: &'a [flutter_contact::FlowerPart],
        drawn: Drawn<'a>,
    ) -> Option<flutter_contact::LeafObstacles<'a>> {
        let Drawn {
            flowers,
            links,
            flower_sweeps,
            link_sweeps,
        } = drawn;
        let leaf = &self.leaves[i];
        let attach = leaf.attach;
        let link_steps = self.anchors.leaves[i].map(|j| &links[&j][..]);
        let link_sweep = self.anchors.leaves[i].map(|j| &link_sweeps[&j]);
        // How far each flower moves relative to the leaf's link over the clip, at most: worked
        // out step by step only for a flower with a part its bound cannot settle (within reach
        // without it, or out of reach even with it).
        let mut drift: Vec<Option<f64>> = vec![None; flowers.len()];
        let close: Vec<&flutter_contact::FlowerPart> = parts
            .iter()
            .filter(|p| {
                let apart = (p.proxy.centre - attach).length();
                let within = leaf.plate.reach + p.proxy.radius + proxy.coverage;
                let bare = within + p.proxy.coverage;
                let k = p.flower;
                let Some(sweep) = &flower_sweeps[k] else {
                    return apart < bare;
                };
                let bound = flutter_contact::Sweep::drift_bound(
                    link_sweep,
                    sweep,
                    attach,
                    leaf.plate.reach,
                );
                apart < bare
                    || (apart < bare + bound && {
                        let drift = *drift[k].get_or_insert_with(|| {
                            let f = flowers[k].as_ref().expect("a swept flower's steps");
                            flutter_contact::drift(link_steps, f, attach, leaf.plate.reach)
                        });
                        apart < bare + drift
                    })
            })
            .collect();
        if close.is_empty() {
            return None;
        }
        let points: Vec<DVec3> = proxy.points.iter().map(|p| *p - attach).collect();
        let excluded = flutter_contact::excluded_at_rest(attach, &points, proxy.coverage, &close);
        Some(flutter_contact::LeafObstacles {
            link: link_steps,
            flowers,
            attach,
            coverage: proxy.coverage,
            centre: proxy.centre - attach,
            radius: proxy.radius,
            clusters: flutter_contact::clusters(&points),
            points,
            parts: close,
            excluded,
            dt: sway::SWAY_STEP_S,
        })
    }

    /// Leaf i's flutter simulated again against `obstacles` from the step before its free
    /// flutter first meets one, or None if it never does.
    fn flutter_against(
        &self,
        i: usize,
        plant: &PlantGeometry,
        wind: &Wind,
        obstacles: &flutter_contact::LeafObstacles,
    ) -> Result<Option<LeafSway>, PlantSwayError> {
        let leaf = &self.leaves[i];
        let earlier = &leaf.record;
        let found = obstacles.first_touch(&earlier.turn);
        let Some(first) = found else {
            return Ok(None);
        };
        let context = LeafContext {
            chain: &self.chain,
            record: self.record.as_ref(),
            wind,
            steps: self.steps,
            anchors: &self.anchors,
            sides: &self.sides,
        };
        let rest = &plant.leaves.placements[i];
        let resume = (first > 0).then_some((earlier, first - 1));
        context
            .flutter(
                leaf.plate.clone(),
                (leaf.attach, self.anchors.leaves[i]),
                (rest, leaf_unit_box(plant)),
                |n, turn| obstacles.touches(n, turn),
                resume,
            )
            .map(Some)
            .map_err(|_| leaf_error(plant, i))
    }

    /// Where the points of part `part` are drawn at clip time t, as a client draws them from
    /// the written keys: the rigid map of its rest points (plant frame) to their places then,
    /// its link's motion and, for a leaf, its flutter about its attachment. The one answer to
    /// "where is this part now" (the fall's obstacles are to follow it; [`Sway::part_pose`]
    /// is its placement form).
    pub fn transform(&self, part: Part, t: f64) -> Rigid {
        let (link, own) = match part {
            Part::Leaf(i) => {
                let leaf = &self.leaves[i];
                let own = (!leaf.keys.0.is_empty()).then(|| {
                    let turn = (interpolate(&leaf.keys, t) * leaf.rest.inverse()).normalize();
                    Rigid {
                        rotation: turn,
                        translation: leaf.attach - turn * leaf.attach,
                    }
                });
                (self.anchors.leaves[i], own.unwrap_or(Rigid::IDENTITY))
            }
            Part::Axis(a) => (self.anchors.axes[a], Rigid::IDENTITY),
            Part::Flower(k) => (Some(self.anchors.flowers[k]), Rigid::IDENTITY),
            Part::Link(j) => (Some(j), Rigid::IDENTITY),
        };
        let Some(j) = link else {
            return own;
        };
        self.carried(j, self.link_pose(j, t), own)
    }

    /// The map `own` (about the plant's rest frame) carried by link j at the pose `(at,
    /// rotation)` of its joint.
    fn carried(&self, j: usize, (at, rotation): (DVec3, DQuat), own: Rigid) -> Rigid {
        Rigid {
            rotation: (rotation * own.rotation).normalize(),
            translation: rotation * (own.translation - self.rest_joint(j)) + at,
        }
    }

    /// [`Sway::transform`] of what rides on link j unturned (a flower, the link itself) at
    /// every step n·dt, n = 0..=steps, with `tables` of links' poses at those steps.
    pub fn drawn_every_step(
        &self,
        j: usize,
        steps: usize,
        dt: f64,
        tables: &mut PoseTables,
    ) -> Vec<Rigid> {
        self.poses_every_step(j, steps, dt, tables);
        (tables[&j].iter())
            .map(|&pose| self.carried(j, pose, Rigid::IDENTITY))
            .collect()
    }

    /// Link j's pose ([`Sway::link_pose`]) at every step n·dt, n = 0..=steps, into `tables`
    /// (with those of the links below it): each from the pose of the link below at the same
    /// step, the operations of [`compose`] in its order, so bit for bit its values with one
    /// slerp per link and step instead of one per link below, and no pose cache.
    fn poses_every_step(&self, j: usize, steps: usize, dt: f64, tables: &mut PoseTables) {
        if tables.contains_key(&j) {
            return;
        }
        let side = self.anchors.side_of(j);
        let (joints, keys, i) = match side {
            None => (&self.joints[..], &self.keys[..], j),
            Some((s, i)) => (&self.sides[s].joints[..], &self.sides[s].keys[..], i),
        };
        let below: Vec<(DVec3, DQuat)> = if i > 0 {
            self.poses_every_step(j - 1, steps, dt, tables);
            (tables[&(j - 1)].iter())
                .map(|&(at, rotation)| (at + rotation * (joints[i] - joints[i - 1]), rotation))
                .collect()
        } else {
            match side.and_then(|(s, _)| self.anchors.sides[s].parent) {
                Some(p) => {
                    self.poses_every_step(p, steps, dt, tables);
                    (tables[&p].iter())
                        .map(|&(at, rotation)| {
                            (at + rotation * (joints[0] - self.joints[p]), rotation)
                        })
                        .collect()
                }
                None => vec![(joints[0], DQuat::IDENTITY); steps + 1],
            }
        };
        let table = (below.into_iter().enumerate())
            .map(|(n, (at, rotation))| {
                (
                    at,
                    (rotation * interpolate(&keys[i], n as f64 * dt)).normalize(),
                )
            })
            .collect();
        tables.insert(j, table);
    }

    /// A part's rest placement `rest` (plant frame) as drawn at clip time t ([`Sway::transform`]).
    pub fn part_pose(&self, part: Part, rest: &Placement, t: f64) -> Placement {
        let map = self.transform(part, t);
        Placement {
            name: rest.name.clone(),
            translation: map.apply(rest.translation),
            rotation: (map.rotation * rest.rotation).normalize(),
            scale: rest.scale,
        }
    }

    /// Joint j's local rotation at clip time t as a client interpolates its keys.
    pub fn local_rotation(&self, j: usize, t: f64) -> DQuat {
        interpolate(&self.keys[j], t)
    }

    /// The rest position of link `link`'s joint (a link id, [`Anchors`]), plant frame.
    pub fn rest_joint(&self, link: usize) -> DVec3 {
        match self.anchors.side_of(link) {
            None => self.joints[link],
            Some((s, j)) => self.sides[s].joints[j],
        }
    }

    /// Whether link `link` (a link id) moves in this sway: the main stem's if it is not
    /// staked, a side axis's if it bends by the key tolerance or the link it grows from moves.
    pub fn moves(&self, link: usize) -> bool {
        match self.anchors.side_of(link) {
            None => self.record.is_some(),
            Some((s, _)) => {
                self.sides[s].record.is_some()
                    || self.anchors.sides[s].parent.is_some_and(|p| self.moves(p))
            }
        }
    }

    /// The world pose of link j at clip time t: its joint's position and rotation.
    pub fn link_pose(&self, j: usize, t: f64) -> (DVec3, DQuat) {
        if self.record.is_none() && self.sides.iter().all(|s| s.record.is_none()) {
            return self.compose_pose(j, t);
        }
        let key = (j, t.to_bits());
        if let Some(&pose) = self.poses.0.lock().expect("pose cache").get(&key) {
            return pose;
        }
        let pose = self.compose_pose(j, t);
        let mut cache = self.poses.0.lock().expect("pose cache");
        if cache.len() >= POSE_CACHE_ENTRIES {
            cache.clear();
        }
        cache.insert(key, pose);
        pose
    }

    /// [`Sway::link_pose`] worked out: the joints' local rotations composed up the chain (a
    /// side axis's from the pose of the link it grows from).
    fn compose_pose(&self, j: usize, t: f64) -> (DVec3, DQuat) {
        let Some((s, j)) = self.anchors.side_of(j) else {
            return compose(
                &self.joints,
                &self.keys,
                j,
                t,
                (self.joints[0], DQuat::IDENTITY),
            );
        };
        let side = &self.sides[s];
        let base = match self.anchors.sides[s].parent {
            Some(p) => {
                let (at, rotation) = self.link_pose(p, t);
                (at + rotation * (side.joints[0] - self.joints[p]), rotation)
            }
            None => (side.joints[0], DQuat::IDENTITY),
        };
        compose(&side.joints, &side.keys, j, t, base)
    }

    /// Where a point riding on link j (rest position p) is drawn at clip time t.
    pub fn place(&self, j: usize, p: DVec3, t: f64) -> DVec3 {
        let (at, rotation) = self.link_pose(j, t);
        at + rotation * (p - self.rest_joint(j))
    }

    /// A rest placement (plant frame) riding on link j, as drawn at clip time t.
    pub fn placement(&self, j: usize, rest: &Placement, t: f64) -> Placement {
        let (at, rotation) = self.link_pose(j, t);
        Placement {
            name: rest.name.clone(),
            translation: at + rotation * (rest.translation - self.rest_joint(j)),
            rotation: (rotation * rest.rotation).normalize(),
            scale: rest.scale,
        }
    }

    /// Velocity of a point riding on link j (rest position p) at clip time t, m/s, and the
    /// link's angular velocity, rad/s (from the simulation; zero if still).
    pub fn velocity(&self, j: usize, p: DVec3, t: f64) -> (DVec3, DVec3) {
        if let Some((s, own)) = self.anchors.side_of(j) {
            let parent = self.anchors.sides[s].parent;
            let (v, spin) = parent.map_or((DVec3::ZERO, DVec3::ZERO), |l| self.velocity(l, p, t));
            let side = &self.sides[s];
            let (dv, dspin) = chain_velocity(&side.chain, side.record.as_ref(), own, p, t);
            return (v + dv, spin + dspin);
        }
        chain_velocity(&self.chain, self.record.as_ref(), j, p, t)
    }

    /// Ends the written sway at `end_s` (s from the fall clip's start; the clip's end): keys
    /// after it dropped, and one at it where the sway is interpolated to, rounded as the file
    /// rounds it. From then on each joint holds its last key, in a client as here, so the
    /// frames petals are held in to the clip's end are the file's to the end.
    pub fn end_at(&mut self, end_s: f64) {
        self.poses.0.lock().expect("pose cache").clear();
        if self.record.is_some() {
            for (keys, written) in self.keys.iter_mut().zip(&mut self.written) {
                cut_at(keys, written, end_s);
            }
        }
        for side in self.sides.iter_mut().filter(|s| s.record.is_some()) {
            for (keys, written) in side.keys.iter_mut().zip(&mut side.written) {
                cut_at(keys, written, end_s);
            }
        }
        for leaf in self.leaves.iter_mut().filter(|l| !l.keys.0.is_empty()) {
            cut_at(&mut leaf.keys, &mut leaf.written, end_s);
        }
    }

    /// The joint tracks of this sway in a clip and its leaves' rotation tracks, shifted by
    /// `offset_s` (held at their first key before it); no joint tracks for a still stem, no
    /// track for a leaf that stays put. Their last key is the end the sway was cut at
    /// ([`Sway::end_at`]).
    pub fn tracks(&self, offset_s: f64) -> Vec<Track> {
        let joints = self
            .keys
            .iter()
            .zip(&self.written)
            .enumerate()
            .filter(|_| self.record.is_some())
            .map(|(j, ((times, _), written))| (crate::names::stem_joint(j), times, written));
        let sides = self
            .sides
            .iter()
            .filter(|side| side.record.is_some())
            .flat_map(|side| {
                side.keys
                    .iter()
                    .zip(&side.written)
                    .enumerate()
                    .map(|(j, ((times, _), w))| (crate::names::axis_joint(&side.name, j), times, w))
            });
        let leaves = self
            .leaves
            .iter()
            .enumerate()
            .filter(|(_, l)| !l.keys.0.is_empty())
            .map(|(i, l)| (crate::names::leaf(i), &l.keys.0, &l.written));
        joints
            .chain(sides)
            .chain(leaves)
            .map(|(target, times, written)| rotation_track(target, times, written, offset_s))
            .collect()
    }
}

/// A rotation track of `written` at `times` shifted by `offset_s` (held at its first key from 0).
fn rotation_track(target: String, times: &[f64], written: &[DQuat], offset_s: f64) -> Track {
    let mut t: Vec<f32> = Vec::new();
    let mut r: Vec<glam::Quat> = Vec::new();
    if offset_s > 0.0 {
        t.push(0.0);
        r.push(written[0].as_quat().normalize());
    }
    for (time, rotation) in times.iter().zip(written) {
        let time = (offset_s + time) as f32;
        if t.last().is_some_and(|&last| time <= last) {
            continue;
        }
        t.push(time);
        r.push(rotation.as_quat().normalize());
    }
    Track {
        target,
        times: t,
        values: TrackValues::Rotation(r),
        interpolation: Interpolation::Linear,
    }
}

/// The rotation at time t of keys as a client interpolates them (held before the first and
/// after the last).
fn interpolate((times, rotations): &(Vec<f64>, Vec<DQuat>), t: f64) -> DQuat {
    if t <= times[0] {
        return rotations[0];
    }
    match Some(times.partition_point(|&x| x < t)).filter(|&b| b < times.len()) {
        None => *rotations.last().expect("a key"),
        Some(b) => {
            let a = b - 1;
            let s = (t - times[a]) / (times[b] - times[a]);
            rotations[a].slerp(rotations[b], s)
        }
    }
}

/// Ends keys at `end_s`: those after it dropped, one at it where they interpolate to, rounded
/// as the file rounds it.
fn cut_at(keys: &mut (Vec<f64>, Vec<DQuat>), written: &mut Vec<DQuat>, end_s: f64) {
    let at_end = interpolate(keys, end_s);
    let (times, rotations) = keys;
    let kept = times.partition_point(|&t| t < end_s);
    times.truncate(kept);
    rotations.truncate(kept);
    written.truncate(kept);
    times.push(end_s);
    rotations.push(crate::gltf_writer::as_written(at_end));
    written.push(at_end);
}

/// Each joint's reduced local rotation keys of a simulated chain: as read from the file, and
/// as handed to the writer.
#[allow(clippy::type_complexity)]
fn joint_keys(
    record: &SwayRecord,
    reach: &[f64],
) -> (Vec<(Vec<f64>, Vec<DQuat>)>, Vec<Vec<DQuat>>) {
    let links = reach.len();
    let every = (SWAY_SAMPLE_S / record.dt).round().max(1.0) as usize;
    let samples: Vec<usize> = (0..record.q.len()).step_by(every).collect();
    let times: Vec<f64> = samples.iter().map(|&k| k as f64 * record.dt).collect();
    (0..links)
        .map(|j| {
            let local: Vec<DQuat> = samples
                .iter()
                .map(|&k| {
                    let parent = if j == 0 {
                        DQuat::IDENTITY
                    } else {
                        record.rotation(k, j - 1)
                    };
                    (parent.inverse() * record.rotation(k, j)).normalize()
                })
                .collect();
            reduced(
                &times,
                local,
                SWAY_TOLERANCE_M / links as f64,
                (reach[j], None),
            )
        })
        .unzip()
}

/// Rotation keys reduced to `tolerance_m` at every vertex within `reach_m` of the node: as a
/// client reads them from the file (its rotations are 16-bit, which a petal metres away would
/// see as a millimetre: the frames petals are baked in are the file's), and as handed to the
/// writer.
fn reduced(
    times: &[f64],
    mut local: Vec<DQuat>,
    tolerance_m: f64,
    (reach_m, vertex_box): (f64, Option<(DVec3, DVec3)>),
) -> ((Vec<f64>, Vec<DQuat>), Vec<DQuat>) {
    same_hemisphere(&mut local);
    let tol = Tolerance {
        translation_m: tolerance_m,
        rotation_rad: 1f64.to_radians(),
        vertex_reach_m: reach_m,
        vertex_box,
    };
    let fixed = vec![DVec3::ZERO; local.len()];
    // Every pose is allowed: an endless clearance says so without the reducer working out the
    // poses half-way between samples to ask (the keys `reduce` with `|_, _| true` keeps).
    let clear = vec![f64::INFINITY; local.len()];
    let kept = reduce_with_clearance(times, &fixed, &local, tol, &clear, |_, _| true);
    let read = kept
        .rotations
        .iter()
        .map(|&r| crate::gltf_writer::as_written(r))
        .collect();
    let times = kept.indices.iter().map(|&k| times[k]).collect();
    ((times, read), kept.rotations)
}

/// What link `link` of `chain` does at each step (relative to the chain's base) at a point
/// (rest) `attach` riding on it: still without a record or a link.
fn chain_base<'a>(
    chain: &'a Chain,
    record: Option<&'a SwayRecord>,
    link: Option<usize>,
    attach: DVec3,
) -> impl Fn(usize) -> Base + 'a {
    let jacobian = match (record, link) {
        (Some(_), Some(j)) => chain.jacobian(j, attach),
        _ => Vec::new(),
    };
    let dt = sway::SWAY_STEP_S;
    move |n| {
        let (Some(record), Some(j)) = (record, link) else {
            return Base::STILL;
        };
        let n = n.min(record.rate.len() - 1);
        let (rate, before) = (&record.rate[n], &record.rate[n.saturating_sub(1)]);
        let at = |i: usize| (rate[i], (rate[i] - before[i]) / dt);
        let (mut velocity, mut acceleration) = (DVec3::ZERO, DVec3::ZERO);
        for &(i, lever) in &jacobian {
            let (v, a) = at(i);
            velocity += lever * v;
            acceleration += lever * a;
        }
        let ((wx, ax), (wz, az)) = (at(2 * j), at(2 * j + 1));
        Base {
            rotation: record.rotation(n, j),
            velocity,
            acceleration,
            spin: sway::rotation_vector(&record.axes, &[wx, wz], 0),
            angular_acceleration: sway::rotation_vector(&record.axes, &[ax, az], 0),
        }
    }
}

/// What every leaf's flutter in one wind shares: the stem and side axes it rides on and the
/// air.
/// Where the flowers and the leaves' links are drawn at every sway step, for the leaves'
/// contacts: per flower index (only those with parts to meet) and per link id.
#[derive(Clone, Copy)]
struct Drawn<'a> {
    flowers: &'a [Option<Vec<Rigid>>],
    links: &'a HashMap<usize, Vec<Rigid>>,
    /// How far each of those moves at most (per flower about its rest origin, per link about
    /// its rest joint).
    flower_sweeps: &'a [Option<flutter_contact::Sweep>],
    link_sweeps: &'a HashMap<usize, flutter_contact::Sweep>,
}

struct LeafContext<'a> {
    chain: &'a Chain,
    record: Option<&'a SwayRecord>,
    wind: &'a Wind,
    /// Steps of the sway (the record's, or as many for a still stem).
    steps: usize,
    anchors: &'a Anchors,
    sides: &'a [SideSway],
}

impl LeafContext<'_> {
    /// What link `link` (a link id) does at each step at a point (rest) `attach` riding on
    /// it: on a side axis, the stem link it grows from carrying the point rigidly plus the
    /// side axis's own bending (small motions add).
    fn base(&self, link: Option<usize>, attach: DVec3) -> impl Fn(usize) -> Base + '_ {
        let main = link.and_then(|l| self.anchors.main_link(l));
        let parent = chain_base(self.chain, self.record, main, attach);
        let own = link.and_then(|l| self.anchors.side_of(l)).map(|(s, j)| {
            let side = &self.sides[s];
            chain_base(&side.chain, side.record.as_ref(), Some(j), attach)
        });
        move |n| {
            let p = parent(n);
            let Some(own) = &own else { return p };
            let o = own(n);
            Base {
                rotation: (p.rotation * o.rotation).normalize(),
                velocity: p.velocity + o.velocity,
                acceleration: p.acceleration + o.acceleration,
                spin: p.spin + o.spin,
                angular_acceleration: p.angular_acceleration + o.angular_acceleration,
            }
        }
    }

    /// A leaf's flutter, attached at `attach` on `link`, its rest rotation `rest`, against
    /// `touches` ([`LeafPlate::simulate_touching`]): simulated, sampled and reduced.
    fn flutter(
        &self,
        plate: LeafPlate,
        (attach, link): (DVec3, Option<usize>),
        (rest, unit_box): (&Placement, (DVec3, DVec3)),
        touches: impl FnMut(usize, DVec3) -> Vec<flutter::Touch>,
        resume: Option<(&FlutterRecord, usize)>,
    ) -> Result<LeafSway, SwayError> {
        let dt = sway::SWAY_STEP_S;
        let span = sway::WIND_SPAN_STEPS;
        let point = attach + plate.centroid;
        // The wind at the centroid every span of steps, interpolated between, as the stem's:
        // the stem's own samples where it carries the leaf (the same field at its load point).
        let carried = self.record.and_then(|record| {
            let load = self.chain.loads.iter().position(|l| {
                matches!(l.drag, Drag::Plate { .. }) && (l.point - point).length() < 1e-9
            })?;
            Some(
                record
                    .span_winds
                    .iter()
                    .map(|w| w[load])
                    .collect::<Vec<_>>(),
            )
        });
        let spans: Vec<DVec3> = carried.unwrap_or_else(|| {
            (0..=self.steps / span + 1)
                .map(|s| self.wind.at(point, (s * span) as f64 * dt))
                .collect()
        });
        let wind = |n: usize| {
            let s = (n / span).min(spans.len() - 2);
            spans[s].lerp(spans[s + 1], (n - s * span) as f64 / span as f64)
        };
        let mean = self.wind.direction * self.wind.mean_speed(point.y);
        let base = self.base(link, attach);
        let motion = (base, wind);
        let record = plate.simulate_touching(dt, self.steps, motion, mean, touches, resume)?;
        let vertex_box = (unit_box.0 * rest.scale, unit_box.1 * rest.scale);
        Ok(leaf_keys(
            plate,
            &record,
            (attach, rest.rotation),
            vertex_box,
        ))
    }
}

/// A leaf's reduced rotation keys from its flutter; none if no vertex ever moves by the key
/// tolerance.
fn leaf_keys(
    plate: LeafPlate,
    record: &FlutterRecord,
    (attach, rest): (DVec3, DQuat),
    vertex_box: (DVec3, DVec3),
) -> LeafSway {
    let peak_turn_rad = record.turn.iter().map(|t| t.length()).fold(0.0, f64::max);
    if peak_turn_rad * plate.reach < SWAY_TOLERANCE_M {
        return LeafSway {
            plate,
            attach,
            rest,
            keys: (Vec::new(), Vec::new()),
            written: Vec::new(),
            peak_turn_rad,
            record: record.clone(),
        };
    }
    let samples: Vec<usize> = (0..record.turn.len()).step_by(LEAF_SAMPLE_STEPS).collect();
    let times: Vec<f64> = samples.iter().map(|&k| k as f64 * record.dt).collect();
    let local = samples
        .iter()
        .map(|&k| (DQuat::from_scaled_axis(record.turn[k]) * rest).normalize())
        .collect();
    let bounds = (plate.reach, Some(vertex_box));
    let (keys, written) = reduced(&times, local, SWAY_TOLERANCE_M, bounds);
    LeafSway {
        plate,
        attach,
        rest,
        keys,
        written,
        peak_turn_rad,
        record: record.clone(),
    }
}

/// Every stage's vertices, in a leaf's frame at unit scale: a box (least, greatest corner).
fn leaf_unit_box(plant: &PlantGeometry) -> (DVec3, DVec3) {
    plant
        .leaves
        .surfaces
        .iter()
        .flat_map(|s| &s.positions)
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v.as_dvec3()), hi.max(v.as_dvec3()))
        })
}

fn leaf_error(plant: &PlantGeometry, i: usize) -> PlantSwayError {
    PlantSwayError::Leaf {
        leaf: i,
        field: plant.leaf_sites[i].field.clone(),
    }
}

/// The leaves' mature blade `shape` (what the fall clips draw) as a proxy in a leaf's own
/// frame, thinned for a leaf drawn at `scale`.
fn leaf_blade_proxy(shape: &Surface, scale: f64) -> flutter_contact::Proxy {
    let triangles: Vec<[DVec3; 3]> = shape.triangles().map(|t| t.map(|v| v.as_dvec3())).collect();
    let spacing = flutter_contact::PROXY_SPACING_M / scale.max(1e-9);
    flutter_contact::Proxy::of(&triangles, spacing)
}

/// Every leaf's plate (its mature shape, as the stem's loads take it) and attachment point
/// (plant frame): held by its petiole's tip if it has one, else by its sessile base.
pub fn leaf_plates(plant: &PlantGeometry) -> Vec<(LeafPlate, DVec3)> {
    let Some(shape) = plant.leaves.surfaces.get(1) else {
        return Vec::new();
    };
    plant
        .leaves
        .placements
        .iter()
        .zip(&plant.leaf_sites)
        .map(|(place, site)| {
            let triangles: Vec<[DVec3; 3]> = shape
                .triangles()
                .map(|t| t.map(|v| place.apply(v.as_dvec3())))
                .collect();
            let attachment = match site.petiole {
                Some(p) => petiole_attachment(plant, p),
                None => Attachment::Sessile,
            };
            let attach = place.translation;
            let plate = LeafPlate::new(
                attach,
                &triangles,
                sway::LEAF_AREAL_DENSITY_KG_M2,
                attachment,
            );
            (plate, attach)
        })
        .collect()
}

/// A petiole's hold on its blade: its tip's direction and bending stiffness 1/∫dx/EI along it
/// (each frustum at its mean radius), E = [`flutter::PETIOLE_YOUNGS_MODULUS_PA`].
fn petiole_attachment(plant: &PlantGeometry, petiole: usize) -> Attachment {
    let side = &plant.axes[petiole];
    let path = &plant.axis_shapes[side.shape].shape.path;
    let n = path.centres.len();
    let at = |k: usize| side.placement.apply(path.centres[k]);
    let compliance: f64 = (0..n - 1)
        .map(|k| {
            let r = 0.5 * (path.radii[k] + path.radii[k + 1]) * side.placement.scale;
            (at(k + 1) - at(k)).length()
                / (flutter::PETIOLE_YOUNGS_MODULUS_PA * sway::second_moment(r))
        })
        .sum();
    Attachment::Petiole {
        axis: (at(n - 1) - at(n - 2)).normalize_or(DVec3::Y),
        bending: 1.0 / compliance.max(1e-300),
    }
}

/// Link `j`'s pose at clip time t of a chain with rest joints `joints` and local rotation
/// `keys`, its first joint at `base` (position, rotation).
fn compose(
    joints: &[DVec3],
    keys: &[(Vec<f64>, Vec<DQuat>)],
    j: usize,
    t: f64,
    (mut at, mut rotation): (DVec3, DQuat),
) -> (DVec3, DQuat) {
    for i in 0..=j {
        if i > 0 {
            at += rotation * (joints[i] - joints[i - 1]);
        }
        rotation = (rotation * interpolate(&keys[i], t)).normalize();
    }
    (at, rotation)
}

/// Velocity of a point riding on link j (rest position p) of a chain at clip time t, m/s, and
/// the link's angular velocity, rad/s, relative to the chain's base (zero if still).
fn chain_velocity(
    chain: &Chain,
    record: Option<&SwayRecord>,
    j: usize,
    p: DVec3,
    t: f64,
) -> (DVec3, DVec3) {
    let Some(record) = record else {
        return (DVec3::ZERO, DVec3::ZERO);
    };
    let k = ((t / record.dt).round() as usize).min(record.rate.len() - 1);
    let rate = &record.rate[k];
    let v = chain.displacement(j, p, rate);
    (v, sway::rotation_vector(&record.axes, rate, j))
}

/// The most a chain's bending moves any vertex it carries over its record, m: at every step,
/// each hinge's turn (relative to the link below) times the reach of what it carries, summed
/// up the chain (an upper bound of the linear motion).
fn peak_motion(record: &SwayRecord, reach: &[f64]) -> f64 {
    record
        .q
        .iter()
        .map(|q| {
            (0..reach.len())
                .map(|j| {
                    let own = sway::rotation_vector(&record.axes, q, j);
                    let below = match j {
                        0 => DVec3::ZERO,
                        _ => sway::rotation_vector(&record.axes, q, j - 1),
                    };
                    (own - below).length() * reach[j]
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// The wind at each load of a side chain every [`sway::WIND_SPAN_STEPS`] steps: a stretch of
/// the axis takes its link's midpoint's (the field's eddies span metres, a link centimetres),
/// and where the stem's chain samples that very point (it carries the stretch there, and the
/// leaves and flowers at their own points) its samples are taken; the rest are sampled once
/// per distinct point.
fn side_winds(
    side: &Chain,
    (chain, record): (&Chain, Option<&SwayRecord>),
    wind: &Wind,
    duration_s: f64,
) -> Vec<Vec<DVec3>> {
    let spans = (duration_s / sway::SWAY_STEP_S).ceil() as usize / sway::WIND_SPAN_STEPS + 2;
    let targets: Vec<DVec3> = side
        .loads
        .iter()
        .map(|l| match l.drag {
            Drag::Cylinder { .. } => side.joints[l.link].lerp(side.joints[l.link + 1], 0.5),
            _ => l.point,
        })
        .collect();
    let mut points: Vec<DVec3> = Vec::new();
    let source: Vec<Result<usize, usize>> = targets
        .iter()
        .map(|&p| {
            let on_stem = record.and(chain.loads.iter().position(|m| m.point == p));
            on_stem.ok_or_else(|| match points.iter().position(|&q| q == p) {
                Some(i) => i,
                None => {
                    points.push(p);
                    points.len() - 1
                }
            })
        })
        .collect();
    let fixed: Vec<FixedPoint> = points.iter().map(|&p| wind.fixed_point(p)).collect();
    (0..spans)
        .map(|s| {
            let t = (s * sway::WIND_SPAN_STEPS) as f64 * sway::SWAY_STEP_S;
            let sampled: Vec<DVec3> = fixed.iter().map(|p| wind.at_fixed(p, t)).collect();
            source
                .iter()
                .zip(&targets)
                .map(|(src, &p)| match (src, record) {
                    (Ok(i), Some(r)) => r.span_winds[s.min(r.span_winds.len() - 1)][*i],
                    (Err(i), _) => sampled[*i],
                    // (An index into the stem's loads comes only with its record.)
                    (Ok(_), None) => wind.at(p, t),
                })
                .collect()
        })
        .collect()
}

/// Every bending side axis's sway in `wind`, each on the link it grows from (`main`: the
/// stem's chain and record): its keys reduced as the stem's, none where its bending never
/// moves a vertex by [`SWAY_TOLERANCE_M`].
fn side_sways(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    (chain, record): (&Chain, Option<&SwayRecord>),
    wind: &Wind,
    duration_s: f64,
) -> Result<Vec<SideSway>, PlantSwayError> {
    let anchors = anchors(table, plant);
    side_chains(table, plant)
        .into_iter()
        .zip(&anchors.sides)
        .map(|((side_chain, reach), anchor)| {
            let name = plant.axes[anchor.axis].placement.name.clone();
            let attach = anchor.centres[0];
            let motion = chain_base(chain, record, anchor.parent, attach);
            let winds = side_winds(&side_chain, (chain, record), wind, duration_s);
            let carrier = sway::Carrier {
                attach,
                motion: &motion,
                winds: Some(&winds),
            };
            let simulated = side_chain
                .simulate_on(wind, duration_s, Some(&carrier))
                .map_err(|source| PlantSwayError::Side {
                    axis: name.clone(),
                    source,
                })?;
            let peak_m = peak_motion(&simulated, &reach);
            let links = reach.len();
            let (record, (keys, written)) = if peak_m < SWAY_TOLERANCE_M {
                let still = (
                    vec![(vec![0.0], vec![DQuat::IDENTITY]); links],
                    vec![vec![DQuat::IDENTITY]; links],
                );
                (None, still)
            } else {
                let keys = joint_keys(&simulated, &reach);
                (Some(simulated), keys)
            };
            Ok(SideSway {
                name,
                joints: side_chain.joints.clone(),
                keys,
                written,
                chain: side_chain,
                record,
                peak_m,
            })
        })
        .collect()
}

/// The wind the petals fall in (fall.rs): the same seed and turbulence scales, so that stem and
/// petals feel one field.
pub fn petal_wind(wind_kind: Beaufort, table: &SpeciesTable, plant: &PlantGeometry) -> Wind {
    Wind::at_reference_height(wind_kind, table.seed ^ 0x3173, plant.flower.translation.y)
}
