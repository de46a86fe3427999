//! Grows the whole plant's geometry from its table: the stem, the receptacle, every whorl's
//! key-shape control points and tessellations, the leaves', and where each organ sits.
//!
//! Frames: the plant stands on the origin, +Y up, metres. Petals are placed in the flower's
//! frame (origin at the stem's top centre, +Y along the flower's axis); leaves in the plant's.

use super::bezier::{self, ControlGrid, Resolution};
use super::stem::{self, StemAxis};
use super::{lamina, Surface};
use crate::species::{LaminaShape, SpeciesTable};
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
    /// The flower head's frame in the plant's frame.
    pub flower: Placement,
    pub receptacle: Surface,
    pub whorls: Vec<WhorlGeometry>,
    /// Stamens, pistil, calyx, seed head and column (whatever the table has).
    pub organs: super::organs::FlowerOrgans,
    pub leaves: OrganSet,
}

/// Names of the key shapes of petals, in the order of `OrganSet::keys`.
pub const PETAL_KEYS: [&str; 3] = ["bud", "opening", "bloom"];
/// Names of the key shapes of leaves, in the order of `OrganSet::keys`.
pub const LEAF_KEYS: [&str; 3] = ["young", "mature", "senescent"];

/// Builds the plant's geometry from a validated table.
pub fn grow(table: &SpeciesTable, res: Resolution) -> PlantGeometry {
    let stem_axis = StemAxis::new(&table.stem);
    let stem_surface = stem::stem_surface(&stem_axis);
    let flower_frame = flower_placement(table, &stem_axis);
    let receptacle_radius = table.flower.receptacle_radius_m;
    let stem_top_radius = *stem_axis.radii.last().expect("six radii");

    let whorls = table
        .flower
        .whorls
        .iter()
        .enumerate()
        .map(|(w, whorl)| {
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
        })
        .collect();

    let leaves = &table.leaves;
    let leaf_placements = leaves
        .items
        .iter()
        .enumerate()
        .map(|(i, leaf)| {
            let (centre, radius) = stem_axis.at_height(leaf.attach_height_m);
            let rotation = DQuat::from_rotation_y(leaf.azimuth_deg.to_radians());
            Placement {
                name: crate::names::leaf(i),
                translation: centre + rotation * DVec3::new(radius * 0.8, 0.0, 0.0),
                rotation,
                scale: leaf.scale,
            }
        })
        .collect();

    PlantGeometry {
        stem: stem_surface,
        flower: flower_frame,
        receptacle: receptacle_surface(receptacle_radius, stem_top_radius),
        whorls,
        organs: super::organs::grow(table),
        leaves: leaf_set(leaves, res, leaf_placements),
        stem_axis,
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
