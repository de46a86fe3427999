//! Grows the whole plant's geometry from its table: the stem, the receptacle, every whorl's
//! key-shape control points and tessellations, the leaves', and where each organ sits.
//!
//! Frames: the plant stands on the origin, +Y up, metres. Petals are placed in the flower's
//! frame (origin at the receptacle's base centre, +Y along the flower's axis); leaves, side
//! axes (branches, pedicels, petioles, `axis`) and the flowers' frames in the plant's, so that
//! every placement is a child of the root.

use super::axis::{self, AxisFrame, AxisShape};
use super::bezier::{self, ControlGrid, Resolution};
use super::stem::{self, StemAxis};
use super::{lamina, Surface};
use crate::species::{AxisSpec, Colour, FlowerPlan, FlowerSite, LaminaShape, SpeciesTable};
use glam::{DQuat, DVec3};

/// Where one part sits relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Node name per the shared contract, e.g. `petal.0.2`, `leaf.3`.
    pub name: String,
    pub translation: DVec3,
    pub rotation: DQuat,
    /// Uniform scale.
    pub scale: f64,
}

impl Placement {
    /// Maps a point of the part's local frame into its parent's frame.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.translation + self.rotation * (p * self.scale)
    }
}

/// The key shapes of one organ kind and the organs that share them.
#[derive(Clone, Debug)]
pub struct OrganSet {
    /// Control points per key shape (petals: bud, opening, bloom; leaves: young, mature,
    /// senescent); of a petal's main blade only when it carries lobes (see
    /// `lamina::blade_patches`), of a peltate leaf's first patch only (see [`leaf_patches`]).
    pub keys: Vec<ControlGrid>,
    /// Each key tessellated on the same (u, v) grid, so vertex k of one is vertex k of all.
    pub surfaces: Vec<Surface>,
    /// The organs, each with its own node.
    pub placements: Vec<Placement>,
}

/// One whorl of the flower.
#[derive(Clone, Debug)]
pub struct WhorlGeometry {
    /// Counted from the outside, 0 = outermost.
    pub index: usize,
    pub organ: String,
    pub set: OrganSet,
}

/// Everything with a shape in one plant.
#[derive(Clone, Debug)]
pub struct PlantGeometry {
    pub stem_axis: StemAxis,
    pub stem: Surface,
    /// The first flower's frame in the plant's frame (`flowers[0].frame`).
    pub flower: Placement,
    /// Every flower of the plant in opening order, each with its frame in the plant's frame.
    /// The petals, receptacle and organs below are each flower's, in the flower's frame: every
    /// flower of a plant has the same parts (and shares their meshes).
    pub flowers: Vec<FlowerGeometry>,
    pub receptacle: Surface,
    /// The whorls, their placements named as for a single flower (`petal.<w>.<i>`); a flower
    /// of several names them through [`FlowerGeometry::part_name`].
    pub whorls: Vec<WhorlGeometry>,
    /// Stamens, pistil, calyx, seed head and column (whatever the table has).
    pub organs: super::organs::FlowerOrgans,
    pub leaves: OrganSet,
    /// Where each leaf (of `leaves.placements`, same order) grows from.
    pub leaf_sites: Vec<LeafSite>,
    /// Branches, pedicels and petioles, in that order, placed in the plant's frame.
    pub axes: Vec<SideAxis>,
    /// The shapes the side axes use (axes of one spec share one).
    pub axis_shapes: Vec<AxisMesh>,
}

/// One flower of the plant.
#[derive(Clone, Debug)]
pub struct FlowerGeometry {
    pub plan: FlowerPlan,
    /// The flower head's frame in the plant's frame, named `flower` or `flower.<k>`.
    pub frame: Placement,
    /// None when the plant has one flower (today's names), else Some(k).
    pub prefix: Option<usize>,
    /// Index into `PlantGeometry::axes` of its pedicel.
    pub pedicel: Option<usize>,
}

impl FlowerGeometry {
    /// The node name of one of its parts (`petal.0.1` → `flower.<k>.petal.0.1`).
    pub fn part_name(&self, part: &str) -> String {
        crate::names::in_flower(self.prefix, part)
    }
}

/// Which axis a leaf grows on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisRef {
    Stem,
    /// Index into `PlantGeometry::axes`.
    Side(usize),
}

/// Where a leaf grows from, for refusals and the collision tests.
#[derive(Clone, Debug)]
pub struct LeafSite {
    /// The table field that placed it, e.g. `leaves.items[2]`, `habit.branches[1].leaves`.
    pub field: String,
    pub parent: AxisRef,
    /// Its attachment point on the parent's centre line, plant frame.
    pub attach: DVec3,
    /// The parent's radius there, m.
    pub parent_radius: f64,
    /// Index into `PlantGeometry::axes` of its petiole.
    pub petiole: Option<usize>,
}

/// A branch, pedicel or petiole placed in the plant's frame.
#[derive(Clone, Debug)]
pub struct SideAxis {
    /// Node name (`branch.<b>`, `pedicel.<k>`, `petiole.<i>`), position and turn of its frame.
    pub placement: Placement,
    /// What the axis is (the name says it too, but code decides by this).
    pub kind: AxisKind,
    /// Index into `PlantGeometry::axis_shapes`.
    pub shape: usize,
    /// The table field that gives it, for refusals.
    pub field: String,
}

/// What a side axis carries: the sway and the fall treat a petiole apart (its bending is its
/// leaf's flutter spring).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisKind {
    Branch,
    Pedicel,
    Petiole,
}

/// One side-axis shape and its tube, shared by the axes of one spec.
#[derive(Clone, Debug)]
pub struct AxisMesh {
    /// `branch.<b>`, `pedicel` or `petiole`.
    pub name: String,
    pub shape: AxisShape,
    pub surface: Surface,
    /// Colour of the axis; none = the stem's.
    pub colour: Option<Colour>,
}

/// Names of the key shapes of petals, in the order of `OrganSet::keys`.
pub const PETAL_KEYS: [&str; 3] = ["bud", "opening", "bloom"];
/// Names of the key shapes of leaves, in the order of `OrganSet::keys`.
pub const LEAF_KEYS: [&str; 3] = ["young", "mature", "senescent"];

/// Builds the plant's geometry from a validated table.
pub fn grow(table: &SpeciesTable, res: Resolution) -> PlantGeometry {
    let stem_axis = StemAxis::new(&table.stem);
    // A stem whose top bears no flower (a raceme's) ends in a rounded apex, not a cut.
    let flower_on_top = table
        .flower_plans()
        .iter()
        .any(|p| p.site == FlowerSite::StemTip);
    let stem_surface = if flower_on_top {
        stem::stem_surface(&stem_axis)
    } else {
        stem::stem_surface_with_apex(&stem_axis)
    };
    let receptacle_radius = table.flower.receptacle_radius_m;
    let stem_top_radius = *stem_axis.radii.last().expect("six radii");
    let whorls = table
        .flower
        .whorls
        .iter()
        .enumerate()
        .map(|(w, whorl)| whorl_geometry(w, whorl, receptacle_radius, res))
        .collect();
    let mut habit = HabitBuilder {
        table,
        stem: &stem_axis,
        axes: Vec::new(),
        shapes: Vec::new(),
        petioles: Vec::new(),
    };
    let branches = habit.branches();
    let flowers = habit.flowers(&branches);
    let mut leaves = leaf_set(&table.leaves, res, Vec::new());
    let (leaf_placements, leaf_sites) = habit.leaves(&branches, &leaves.surfaces);
    leaves.placements = leaf_placements;
    PlantGeometry {
        stem: stem_surface,
        flower: flowers[0].frame.clone(),
        flowers,
        receptacle: receptacle_surface(receptacle_radius, stem_top_radius),
        whorls,
        organs: super::organs::grow(table),
        leaves,
        leaf_sites,
        axes: habit.axes,
        axis_shapes: habit.shapes,
        stem_axis,
    }
}

fn whorl_geometry(
    w: usize,
    whorl: &crate::species::Whorl,
    receptacle_radius: f64,
    res: Resolution,
) -> WhorlGeometry {
    let shapes = [
        &whorl.shapes.bud,
        &whorl.shapes.opening,
        &whorl.shapes.bloom,
    ];
    let radius = whorl.attach_radius_m.unwrap_or(receptacle_radius);
    let height = petal_attach_height(receptacle_radius) + whorl.attach_height_m;
    let placements = azimuths(whorl)
        .into_iter()
        .enumerate()
        .map(|(i, azimuth)| {
            let rotation = DQuat::from_rotation_y(azimuth.to_radians());
            Placement {
                name: crate::names::petal(w, i),
                translation: rotation * DVec3::new(radius, height, 0.0),
                rotation,
                scale: 1.0,
            }
        })
        .collect();
    let mut set = organ_set(&shapes, res, placements);
    // Round tips and lobes: the whole blade's patches, main blade first.
    set.keys = (0..3).map(|k| lamina::blade_patches(whorl, k)[0]).collect();
    set.surfaces = (0..3)
        .map(|k| lamina::blade_surface(whorl, k, res))
        .collect();
    WhorlGeometry {
        index: w,
        organ: whorl.organ.clone(),
        set,
    }
}

/// Places the side axes, flowers and leaves of the habit, collecting the axes in node order.
struct HabitBuilder<'a> {
    table: &'a SpeciesTable,
    stem: &'a StemAxis,
    axes: Vec<SideAxis>,
    shapes: Vec<AxisMesh>,
    /// Petiole shapes made so far, by their length relative to the table's.
    petioles: Vec<(f64, usize)>,
}

/// Where one leaf grows, as [`HabitBuilder::leaf_spots`] finds it.
struct LeafSpot {
    /// The frame on its axis at the node.
    frame: AxisFrame,
    /// The leaf's own rotation (its azimuth about the axis).
    rotation: DQuat,
    /// The blade's scale.
    scale: f64,
    /// Leaves at its node (a blade stands off further when several share a node).
    per_node: u32,
    /// Its petiole's length against the table's.
    petiole_scale: f64,
    /// The table field it comes from, for messages.
    field: String,
    /// The axis it grows on.
    parent: AxisRef,
}

/// A placed branch: its axis index and the scale of its leaf distances.
struct PlacedBranch {
    axis: usize,
    leaves: Option<crate::species::LeafArrangement>,
    leaf_scale: f64,
    field: String,
}

impl HabitBuilder<'_> {
    fn shape(&mut self, name: &str, spec: &AxisSpec) -> usize {
        let shape = AxisShape::new(spec);
        self.shapes.push(AxisMesh {
            name: name.to_string(),
            surface: shape.surface(),
            shape,
            colour: spec.color.clone(),
        });
        self.shapes.len() - 1
    }

    fn axis(
        &mut self,
        (name, kind): (String, AxisKind),
        frame: &AxisFrame,
        azimuth: f64,
        shape: usize,
        field: String,
    ) -> usize {
        self.axes.push(SideAxis {
            placement: Placement {
                name,
                translation: frame.origin,
                rotation: frame.turned(azimuth),
                scale: 1.0,
            },
            kind,
            shape,
            field,
        });
        self.axes.len() - 1
    }

    fn branches(&mut self) -> Vec<PlacedBranch> {
        let length = self.stem.length();
        let explicit = self.table.habit.branches.len();
        let mut out = Vec::new();
        for (b, (branch, leaf_scale)) in self.table.all_branches().into_iter().enumerate() {
            let field = if b < explicit {
                format!("habit.branches[{b}]")
            } else {
                "habit.branching".to_string()
            };
            let name = crate::names::branch(b);
            let shape = self.shape(&name, &branch.axis);
            let frame = axis::stem_frame(self.stem, branch.at * length);
            let axis = self.axis(
                (name, AxisKind::Branch),
                &frame,
                branch.azimuth_deg,
                shape,
                format!("{field}.axis"),
            );
            out.push(PlacedBranch {
                axis,
                leaves: branch.leaves,
                leaf_scale,
                field,
            });
        }
        out
    }

    /// Every flower's frame (and pedicel) in opening order.
    fn flowers(&mut self, branches: &[PlacedBranch]) -> Vec<FlowerGeometry> {
        let plans = self.table.flower_plans();
        let single = plans.len() == 1;
        let inflo = self.table.inflorescence();
        let pedicel_shape = inflo.pedicel.as_ref().map(|p| self.shape("pedicel", p));
        let length = self.stem.length();
        let mut out = Vec::new();
        for plan in plans {
            let prefix = (!single).then_some(plan.index);
            let name =
                prefix.map_or_else(|| crate::names::FLOWER.to_string(), crate::names::flower);
            let base = match plan.site {
                FlowerSite::StemTip => (axis::stem_top(self.stem), inflo.phase_deg),
                FlowerSite::Lateral { at, azimuth_deg } => {
                    (axis::stem_frame(self.stem, at * length), azimuth_deg)
                }
                FlowerSite::BranchTip(b) => {
                    let branch = &self.axes[branches[b].axis];
                    let tip = self.shapes[branch.shape].shape.tip(&branch.placement);
                    out.push(flower_at(self.table, name, &tip, plan, prefix, None));
                    continue;
                }
            };
            let (frame, azimuth) = base;
            let Some(shape) = pedicel_shape else {
                // A terminal flower without a pedicel: today's head on the stem's top.
                let mut frame = flower_placement(self.table, self.stem);
                frame.name = name;
                out.push(FlowerGeometry {
                    plan,
                    frame,
                    prefix,
                    pedicel: None,
                });
                continue;
            };
            let pedicel = self.axis(
                (crate::names::pedicel(prefix), AxisKind::Pedicel),
                &frame,
                azimuth,
                shape,
                "habit.flowers.pedicel".into(),
            );
            let axis = &self.axes[pedicel];
            let mut tip = self.shapes[shape].shape.tip(&axis.placement);
            if inflo.upright {
                tip.rotation = upright(&tip);
            }
            out.push(flower_at(
                self.table,
                name,
                &tip,
                plan,
                prefix,
                Some(pedicel),
            ));
        }
        out
    }

    /// Every leaf's placement and site: `items`, the stem's arrangement, then each branch's.
    fn leaves(
        &mut self,
        branches: &[PlacedBranch],
        keys: &[Surface],
    ) -> (Vec<Placement>, Vec<LeafSite>) {
        let spots = self.leaf_spots(branches);
        spots
            .into_iter()
            .enumerate()
            .map(|(i, spot)| self.place_leaf(i, spot, keys))
            .unzip()
    }

    /// Where each leaf grows, in the order of [`Self::leaves`], before any petiole is made.
    fn leaf_spots(&self, branches: &[PlacedBranch]) -> Vec<LeafSpot> {
        let leaves = &self.table.leaves;
        let mut spots = Vec::new();
        for (i, leaf) in leaves.items.iter().enumerate() {
            let (centre, radius) = self.stem.at_height(leaf.attach_height_m);
            let direction = self.stem.direction_at_height(leaf.attach_height_m);
            spots.push(LeafSpot {
                frame: AxisFrame {
                    origin: centre,
                    rotation: DQuat::from_rotation_arc(DVec3::Y, direction),
                    radius,
                },
                rotation: DQuat::from_rotation_y(leaf.azimuth_deg.to_radians()),
                scale: leaf.scale,
                per_node: 1,
                petiole_scale: 1.0,
                field: format!("leaves.items[{i}]"),
                parent: AxisRef::Stem,
            });
        }
        if let Some(arrangement) = &leaves.arrangement {
            let per_node = arrangement.resolved().per_node;
            let petioles = arrangement.petiole_scales();
            for ((along, azimuth, scale), petiole_scale) in
                arrangement.leaves(1.0).into_iter().zip(petioles)
            {
                let frame = axis::stem_frame(self.stem, along);
                spots.push(LeafSpot {
                    frame,
                    rotation: frame.turned(azimuth),
                    scale,
                    per_node,
                    petiole_scale,
                    field: "leaves.arrangement".into(),
                    parent: AxisRef::Stem,
                });
            }
        }
        for branch in branches {
            let Some(arrangement) = &branch.leaves else {
                continue;
            };
            let per_node = arrangement.resolved().per_node;
            let petioles = arrangement.petiole_scales();
            let axis = &self.axes[branch.axis];
            for ((along, azimuth, scale), petiole_scale) in arrangement
                .leaves(branch.leaf_scale)
                .into_iter()
                .zip(petioles)
            {
                let frame = self.shapes[axis.shape]
                    .shape
                    .frame_at(&axis.placement, along);
                spots.push(LeafSpot {
                    frame,
                    rotation: frame.turned(azimuth),
                    scale,
                    per_node,
                    petiole_scale,
                    field: format!("{}.leaves", branch.field),
                    parent: AxisRef::Side(branch.axis),
                });
            }
        }
        spots
    }

    /// Leaf `i` at `spot`: on the tip of its petiole if the table gives one, else standing off
    /// its axis as far as [`standoff`] says the blade needs.
    fn place_leaf(&mut self, i: usize, spot: LeafSpot, keys: &[Surface]) -> (Placement, LeafSite) {
        let LeafSpot {
            frame, rotation, ..
        } = spot;
        let petiole_shape = self
            .table
            .leaves
            .petiole
            .as_ref()
            .map(|spec| self.petiole_shape(spec, spot.petiole_scale));
        let (translation, petiole) = match petiole_shape {
            Some(shape) => {
                let name = crate::names::petiole(i);
                let axis = self.axis(
                    (name, AxisKind::Petiole),
                    &frame,
                    0.0,
                    shape,
                    "leaves.petiole".into(),
                );
                self.axes[axis].placement.rotation = rotation;
                let tip = self.shapes[shape].shape.tip(&self.axes[axis].placement);
                (tip.origin, Some(axis))
            }
            None => {
                let along = rotation.inverse() * (frame.rotation * DVec3::Y);
                let out = standoff(keys, spot.scale, frame.radius, along, spot.per_node);
                (frame.origin + rotation * DVec3::new(out, 0.0, 0.0), None)
            }
        };
        let placement = Placement {
            name: crate::names::leaf(i),
            translation,
            rotation,
            scale: spot.scale,
        };
        let site = LeafSite {
            field: spot.field,
            parent: spot.parent,
            attach: frame.origin,
            parent_radius: frame.radius,
            petiole,
        };
        (placement, site)
    }

    /// The shape of a petiole `scale` times the table's length, shared by the petioles of that
    /// length: `petiole` for the first length met, `petiole.<n>` for the n-th other.
    fn petiole_shape(&mut self, spec: &AxisSpec, scale: f64) -> usize {
        if let Some(&(_, shape)) = self.petioles.iter().find(|(s, _)| *s == scale) {
            return shape;
        }
        let name = match self.petioles.len() {
            0 => "petiole".to_string(),
            n => format!("petiole.{n}"),
        };
        let mut scaled = spec.clone();
        scaled.length_m *= scale;
        let shape = self.shape(&name, &scaled);
        self.petioles.push((scale, shape));
        shape
    }
}

/// How far from its parent's centre line a sessile blade's base sits, m: 0.8 of the parent's
/// radius (the base sunk in the parent), or further out where a blade so placed would pass
/// through the parent beyond its attachment (a young leaf folded shut and nearly upright wraps
/// its margins into the stem), or, with `per_node` leaves at one node, out of its share of the
/// turn about the parent (360°/per_node) into its neighbours'. Checked at the key shapes and
/// half-way between them (the poses `seasons` passes through), vertices within
/// [`ATTACHMENT_ZONE`] parent radii of the node exempt, with the parent near the node a
/// cylinder along `axis` (its direction in the leaf's frame).
pub fn standoff(keys: &[Surface], scale: f64, radius: f64, axis: DVec3, per_node: u32) -> f64 {
    let clear = CLEARANCE * radius;
    let zone = ATTACHMENT_ZONE * radius;
    // Half the share of each leaf, less a margin for the blade's own thickness of triangles.
    let share = std::f64::consts::PI / per_node.max(1) as f64 - SHARE_MARGIN_RAD;
    let stages: Vec<Vec<DVec3>> = (0..keys.len())
        .flat_map(|k| [(k, k), (k, (k + 1).min(keys.len() - 1))])
        .map(|(a, b)| {
            keys[a]
                .positions
                .iter()
                .zip(&keys[b].positions)
                .map(|(p, q)| 0.5 * (p.as_dvec3() + q.as_dvec3()) * scale)
                .collect()
        })
        .collect();
    let clears = |d: f64| {
        stages.iter().flatten().all(|p| {
            let q = *p + DVec3::new(d, 0.0, 0.0);
            let across = q - axis * q.dot(axis);
            let turn = across.z.atan2(across.x).abs();
            q.length() <= zone || (across.length() >= clear && (per_node <= 1 || turn <= share))
        })
    };
    let mut d = 0.8 * radius;
    for _ in 0..STANDOFF_STEPS {
        if clears(d) {
            break;
        }
        d += 0.1 * radius;
    }
    d
}

/// Margin taken off each leaf's share of the turn about its node, radians (3°).
const SHARE_MARGIN_RAD: f64 = 0.05;

/// Within this many parent radii of a leaf's node its blade may meet the parent (its base
/// sits in it); the collision tests use the same zone (`intersect::attachment_zone`).
pub const ATTACHMENT_ZONE: f64 = 2.0;
/// A blade's vertices beyond the zone stay this many parent radii from the parent's centre
/// line: the 16-sided tube's corners lie at 1, and a triangle's edge between two vertices
/// outside may cut a chord.
const CLEARANCE: f64 = 1.1;
/// Most tenths of a radius [`standoff`] moves a blade out.
const STANDOFF_STEPS: usize = 60;

/// An upright flower's frame at an axis tip (`habit.flowers.upright`): +Y horizontal, the way
/// the tip leans (the tip's own +X side where it stands vertical), −X straight up, so that
/// [`flower_at`]'s head tilt leans the face down and the whorls' azimuth 180° is up.
fn upright(tip: &AxisFrame) -> DQuat {
    let along = tip.rotation * DVec3::Y;
    let side = tip.rotation * DVec3::X;
    let level = |v: DVec3| DVec3::new(v.x, 0.0, v.z);
    let facing = if level(along).length() > 1e-6 {
        level(along).normalize()
    } else {
        level(side).normalize_or(DVec3::X)
    };
    let x = -DVec3::Y;
    DQuat::from_mat3(&glam::DMat3::from_cols(x, facing, x.cross(facing)))
}

/// A flower head at the tip of an axis: its +Y along the tip's direction, then tilted by
/// `head_tilt_deg` further outwards (the pedicel's own plane, so a nodding pedicel's flower
/// nods with it).
fn flower_at(
    table: &SpeciesTable,
    name: String,
    tip: &AxisFrame,
    plan: FlowerPlan,
    prefix: Option<usize>,
    pedicel: Option<usize>,
) -> FlowerGeometry {
    FlowerGeometry {
        plan,
        frame: Placement {
            name,
            translation: tip.origin,
            rotation: tip.rotation * axis::lean(table.flower.head_tilt_deg),
            scale: 1.0,
        },
        prefix,
        pedicel,
    }
}

fn organ_set(shapes: &[&LaminaShape], res: Resolution, placements: Vec<Placement>) -> OrganSet {
    let keys: Vec<ControlGrid> = shapes.iter().map(|s| lamina::control_points(s)).collect();
    let surfaces = keys.iter().map(|k| bezier::tessellate(k, res)).collect();
    OrganSet {
        keys,
        surfaces,
        placements,
    }
}

/// Leaves: young H1 and mature H2 from the table, senescent H3 derived from H2 by the curl.
fn leaf_set(
    leaves: &crate::species::Leaves,
    res: Resolution,
    placements: Vec<Placement>,
) -> OrganSet {
    let patches = leaf_patches(leaves);
    OrganSet {
        keys: patches.iter().map(|p| p[0]).collect(),
        surfaces: patches
            .iter()
            .map(|p| leaf_surface(leaves, p, res))
            .collect(),
        placements,
    }
}

/// Every patch of the leaf blade in each key shape (young, mature, senescent): one patch for
/// the paper's plain blade, the sectors and rings of [`super::peltate`] for a peltate one.
pub fn leaf_patches(leaves: &crate::species::Leaves) -> [Vec<ControlGrid>; 3] {
    if leaves.peltate {
        use super::peltate;
        let wave = leaves.margin_wave;
        return [
            peltate::patches(&leaves.young, wave),
            peltate::patches(&leaves.mature, wave),
            peltate::senescent_patches(&leaves.mature, wave, &leaves.senescence),
        ];
    }
    [
        vec![lamina::control_points(&leaves.young)],
        vec![lamina::control_points(&leaves.mature)],
        vec![lamina::senescent_control_points(
            &leaves.mature,
            &leaves.senescence,
        )],
    ]
}

/// The tessellation of one key shape's leaf patches (from [`leaf_patches`]); every key of a
/// table on the same grid.
pub fn leaf_surface(
    leaves: &crate::species::Leaves,
    patches: &[ControlGrid],
    res: Resolution,
) -> Surface {
    if leaves.peltate {
        super::peltate::surface(patches, res)
    } else {
        bezier::tessellate(&patches[0], res)
    }
}

/// Azimuths of a whorl's organs about the flower axis, degrees.
pub fn azimuths(whorl: &crate::species::Whorl) -> Vec<f64> {
    if let Some(angles) = &whorl.angles_deg {
        return angles.clone();
    }
    let step = whorl.divergence_deg.unwrap_or(360.0 / whorl.count as f64);
    (0..whorl.count)
        .map(|i| whorl.phase_deg + step * i as f64)
        .collect()
}

/// Height in the flower frame where the outer whorl attaches: the receptacle's widest ring.
pub fn petal_attach_height(receptacle_radius: f64) -> f64 {
    0.6 * receptacle_radius
}

/// The flower's frame: at the stem's top centre, its axis along the top segment, then tilted by
/// `head_tilt_deg` towards the flower's +X (a moth orchid's face turns sideways).
fn flower_placement(table: &SpeciesTable, axis: &StemAxis) -> Placement {
    let along_stem = DQuat::from_rotation_arc(DVec3::Y, axis.top_direction());
    let tilt = DQuat::from_rotation_z(-table.flower.head_tilt_deg.to_radians());
    Placement {
        name: crate::names::FLOWER.into(),
        translation: *axis.centres.last().expect("six centres"),
        rotation: along_stem * tilt,
        scale: 1.0,
    }
}

/// A turbinate receptacle: from the stem's radius, widening to `radius`, flat-topped.
fn receptacle_surface(radius: f64, stem_radius: f64) -> Surface {
    stem::lathe(&[
        (stem_radius.min(radius), 0.0),
        (0.8 * radius, 0.3 * radius),
        (radius, 0.6 * radius),
        (0.9 * radius, 0.85 * radius),
        (0.6 * radius, radius),
    ])
}
