//! The flower's organs besides its petals, grown from the table's optional organ blocks:
//! stamens (`stamen.<i>` with its `stamen.<i>.anther`), the pistil (`pistil` = the ovary, with
//! `pistil.style` and `pistil.stigma`), the calyx (`calyx`), the lotus' seed head (`seed_head`)
//! and the orchid's column (`column` with `column.anther_cap`), all in the flower's frame.
//!
//! Which geometry and why: stalks (filaments, styles, the column) are swept tubes ([`tube`]) —
//! thin round solids, not blades; anthers, stigmas, ovaries and the anther cap are revolved
//! profiles ([`solid`]) placed by a frame at the stalk's tip; calyx lobes are blades like the
//! petals (Bezier patches from [`lamina`]) on a revolved tube; the seed head is a revolved
//! obconical side with a pitted flat top (a height field over a polar grid). Every moving part
//! is linear in its control data (tube controls, tip frames, lobe control points), so its key
//! shapes tessellated alike give exact morph targets.

use super::lamina;
use super::plant::Placement;
use super::solid::{self, lobes, profile, Frame, Revolved};
use super::tube::{self, StalkTip, TubeControls, TubeResolution};
use super::Surface;
use crate::species::{
    Androecium, AntherAttachment, AntherShape, Calyx, Colour, Column, Gynoecium, Ovary, SeedHead,
    SpeciesTable, StalkPose, Stigma,
};
use glam::{DQuat, DVec3};
use std::f64::consts::TAU;

/// Facets of a small solid (anther, stigma, cap): along and around.
const SOLID_ROWS: usize = 8;
const SOLID_COLUMNS: usize = 10;
/// Facets of the seed head's top: rings and segments.
const SEED_HEAD_RINGS: usize = 28;
const SEED_HEAD_SEGMENTS: usize = 72;
/// Rows up the seed head's side. Its profile r = base + (top − base)·s^0.85 is nearly straight:
/// four rows follow it within 2 % of the flare (0.1 mm of the lotus' 5.5 mm, at the base
/// where the receptacle hides it; the smooth normals are exact at every row), twelve rows cost a
/// fifth of the lotus' geometry for that.
const SEED_HEAD_SIDE_ROWS: usize = 4;
/// An anther's thickness (towards the flower's centre) over its width.
const ANTHER_DEPTH_RATIO: f64 = 0.7;
/// How far a style's base sinks into the ovary's top, fraction of the ovary's length.
const STYLE_SINK: f64 = 0.08;

/// One mesh of the organs: a surface per key shape (one if it never moves), one colour.
#[derive(Clone, Debug)]
pub struct PartMesh {
    pub name: String,
    pub colour: Colour,
    pub roughness: f32,
    /// Bud, opening, bloom (same topology), or one surface for a part that does not move.
    pub keys: Vec<Surface>,
}

/// A node of the organs: placed in its parent (the flower, or the organ it belongs to).
#[derive(Clone, Debug)]
pub struct PartNode {
    pub name: String,
    pub mesh: usize,
    pub placement: Placement,
    /// What it is, for the node's extras: "stamen", "anther", "pistil", …
    pub organ: &'static str,
    pub children: Vec<PartNode>,
}

/// Every organ of the flower besides its petals.
#[derive(Clone, Debug, Default)]
pub struct FlowerOrgans {
    pub meshes: Vec<PartMesh>,
    /// Top-level organs, children of `flower`.
    pub nodes: Vec<PartNode>,
}

impl FlowerOrgans {
    fn mesh(&mut self, name: &str, colour: &Colour, roughness: f32, keys: Vec<Surface>) -> usize {
        self.meshes.push(PartMesh {
            name: name.to_string(),
            colour: colour.clone(),
            roughness,
            keys,
        });
        self.meshes.len() - 1
    }

    /// Every node with its placement composed into the flower's frame, depth first.
    pub fn flattened(&self) -> Vec<(&PartNode, Placement)> {
        fn walk<'a>(n: &'a PartNode, parent: &Placement, out: &mut Vec<(&'a PartNode, Placement)>) {
            let placed = Placement {
                name: n.name.clone(),
                translation: parent.apply(n.placement.translation),
                rotation: parent.rotation * n.placement.rotation,
                scale: parent.scale * n.placement.scale,
            };
            out.push((n, placed.clone()));
            for c in &n.children {
                walk(c, &placed, out);
            }
        }
        let root = Placement {
            name: "flower".into(),
            translation: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            scale: 1.0,
        };
        let mut out = Vec::new();
        for n in &self.nodes {
            walk(n, &root, &mut out);
        }
        out
    }
}

/// Height in the flower's frame where the organs stand: the petals' attachment ring.
fn base_height(table: &SpeciesTable) -> f64 {
    super::plant::petal_attach_height(table.flower.receptacle_radius_m)
}

fn at(name: String, translation: DVec3, azimuth_deg: f64) -> Placement {
    Placement {
        name,
        translation,
        rotation: DQuat::from_rotation_y(azimuth_deg.to_radians()),
        scale: 1.0,
    }
}

/// Grows every organ block the table has.
pub fn grow(table: &SpeciesTable) -> FlowerOrgans {
    let mut organs = FlowerOrgans::default();
    let flower = &table.flower;
    if let Some(calyx) = &flower.calyx {
        add_calyx(&mut organs, table, calyx);
    }
    if let Some(head) = &flower.seed_head {
        add_seed_head(&mut organs, table, head);
    }
    if let Some(andro) = &flower.androecium {
        add_stamens(&mut organs, table, andro);
    }
    if let Some(gyn) = &flower.gynoecium {
        add_pistil(&mut organs, table, gyn);
    }
    if let Some(column) = &flower.column {
        add_column(&mut organs, table, column);
    }
    organs
}

/// The frame of an organ carried on a stalk's tip, at `tip_angle_deg` from the tip's direction
/// (turned outwards for positive angles): y along the organ, x across it in the stalk's plane,
/// z across the plane. `attach` is where on the organ's length the stalk joins (0 = its base).
pub fn tip_frame(tip: &StalkTip, tip_angle_deg: f64, length: f64, attach: f64) -> Frame {
    let (s, c) = tip_angle_deg.to_radians().sin_cos();
    let along = c * tip.tangent + s * tip.normal;
    let across = -s * tip.tangent + c * tip.normal;
    Frame {
        origin: tip.point - along * (attach * length),
        x: across,
        y: along,
        z: along.cross(across),
    }
}

/// Filament controls and anther frame of one stamen row in one key shape.
pub fn stamen_key(andro: &Androecium, row: u32, pose: &StalkPose) -> (TubeControls, Frame) {
    let tilt = pose.tilt_deg + row as f64 * andro.row_tilt_deg;
    let r = andro.filament.radius_m;
    let (controls, tip) = tube::arc(
        pose.length_m,
        tilt,
        pose.curl_deg,
        r * andro.filament.base_widening,
        r,
    );
    let anther = &andro.anther;
    let attach = match anther.attachment {
        AntherAttachment::Basifixed => 0.0,
        AntherAttachment::Dorsifixed => 1.0 / 3.0,
        AntherAttachment::Versatile => 0.5,
    };
    let frame = tip_frame(&tip, pose.tip_angle_deg, anther.length_m, attach);
    (controls, frame)
}

/// The anther (and its appendage) in its own frame: from y = 0 to its length.
fn anther_solid(andro: &Androecium) -> Surface {
    let a = &andro.anther;
    let total = a.length_m + a.appendage_length_m;
    let anther_part = a.length_m / total;
    let shape = a.shape;
    let outline = move |s: f64| -> f64 {
        if s <= anther_part {
            let t = s / anther_part;
            match shape {
                AntherShape::Linear => profile::spindle(t),
                AntherShape::Oblong => profile::oblong(t),
                AntherShape::Ellipsoid => profile::ellipse(t),
            }
        } else {
            // A club: narrow neck, swelling to 0.6 of the anther's width, round end.
            let t = (s - anther_part) / (1.0 - anther_part);
            0.6 * (0.35 + 0.65 * profile::ellipse(0.5 + 0.5 * t).max(0.0) * (t * 3.0).min(1.0))
        }
    };
    // Two pollen sacs: a shallow groove down each side.
    let thecae = lobes::cut(2, 0.18);
    Revolved {
        start: 0.0,
        length: total,
        radius_x: 0.5 * a.width_m * ANTHER_DEPTH_RATIO,
        radius_z: 0.5 * a.width_m,
        profile: &outline,
        lobe: &|alpha| thecae(alpha + 0.5 * std::f64::consts::PI),
    }
    .surface(SOLID_ROWS + 4, SOLID_COLUMNS)
}

/// The filament and anther meshes of one row of stamens (their key shapes differ by row).
fn stamen_row_meshes(
    organs: &mut FlowerOrgans,
    andro: &Androecium,
    row: u32,
    anther_local: &Surface,
) -> (usize, usize) {
    let res = TubeResolution::default();
    let keys = andro
        .shapes
        .keys()
        .map(|(_, pose)| stamen_key(andro, row, pose));
    let filaments = keys.iter().map(|(c, _)| tube::tessellate(c, res)).collect();
    let anthers = keys.iter().map(|(_, f)| f.place(anther_local)).collect();
    let suffix = if andro.rows > 1 {
        format!(".row{row}")
    } else {
        String::new()
    };
    let filament = &andro.filament.color;
    (
        organs.mesh(&format!("filament{suffix}"), filament, 0.6, filaments),
        organs.mesh(
            &format!("anther{suffix}"),
            &andro.anther.color,
            0.8,
            anthers,
        ),
    )
}

fn add_stamens(organs: &mut FlowerOrgans, table: &SpeciesTable, andro: &Androecium) {
    let anther_local = anther_solid(andro);
    let rows = andro.rows.max(1);
    let meshes: Vec<(usize, usize)> = (0..rows)
        .map(|row| stamen_row_meshes(organs, andro, row, &anther_local))
        .collect();
    let step = andro.divergence_deg.unwrap_or(360.0 / andro.count as f64);
    let height = base_height(table) + andro.attach_height_m;
    for i in 0..andro.count {
        let row = i % rows;
        let azimuth = andro.phase_deg + step * i as f64;
        let radius = andro.attach_radius_m + row as f64 * andro.row_spacing_m;
        let rotation = DQuat::from_rotation_y(azimuth.to_radians());
        let (filament, anther) = meshes[row as usize];
        organs.nodes.push(PartNode {
            name: format!("stamen.{i}"),
            mesh: filament,
            placement: Placement {
                name: format!("stamen.{i}"),
                translation: rotation * DVec3::new(radius, height, 0.0),
                rotation,
                scale: 1.0,
            },
            organ: "stamen",
            children: vec![PartNode {
                name: format!("stamen.{i}.anther"),
                mesh: anther,
                placement: at(format!("stamen.{i}.anther"), DVec3::ZERO, 0.0),
                organ: "anther",
                children: Vec::new(),
            }],
        });
    }
}

/// Style controls (None for a sessile stigma) and the stigma's frame in one key shape, in the
/// style's frame (origin at the style's base in the ovary's top).
pub fn style_key(gyn: &Gynoecium, pose: &StalkPose) -> (Option<TubeControls>, Frame) {
    let r = gyn.style.radius_m;
    let (controls, tip) = tube::arc(pose.length_m, pose.tilt_deg, pose.curl_deg, r, 0.8 * r);
    let stigma = tip_frame(&tip, pose.tip_angle_deg, gyn.stigma.length_m, 0.1);
    ((pose.length_m > 0.0).then_some(controls), stigma)
}

/// The ovary as a solid of revolution, ridged where the table gives ridges.
fn ovary_solid(ovary: &Ovary) -> Surface {
    let ridges = lobes::cut(
        ovary.ridges.max(1),
        if ovary.ridges > 0 { 0.18 } else { 0.0 },
    );
    Revolved {
        start: 0.0,
        length: ovary.length_m,
        radius_x: ovary.radius_m,
        radius_z: ovary.radius_m,
        profile: &|s| {
            profile::oblong(0.5 + 0.5 * s)
                .max(0.45 + 0.55 * (1.0 - s))
                .min(1.0)
        },
        lobe: &ridges,
    }
    .surface(SOLID_ROWS, 4 * SOLID_COLUMNS)
}

/// The stigma as a knob in its own frame, lobed where the table gives several lobes.
fn stigma_solid(stigma: &Stigma) -> Surface {
    let stigma_lobes = lobes::cut(
        stigma.lobes,
        if stigma.lobes > 1 {
            stigma.lobe_depth
        } else {
            0.0
        },
    );
    Revolved {
        start: 0.0,
        length: stigma.length_m,
        radius_x: stigma.radius_m,
        radius_z: stigma.radius_m,
        profile: &profile::knob,
        lobe: &stigma_lobes,
    }
    .surface(SOLID_ROWS, 4 * SOLID_COLUMNS)
}

fn add_pistil(organs: &mut FlowerOrgans, table: &SpeciesTable, gyn: &Gynoecium) {
    let (ovary, stigma) = (&gyn.ovary, &gyn.stigma);
    let stigma_local = stigma_solid(stigma);
    let keys = gyn
        .style
        .shapes
        .keys()
        .map(|(_, pose)| style_key(gyn, pose));
    let ovary_mesh = organs.mesh("ovary", &ovary.color, 0.6, vec![ovary_solid(ovary)]);
    let stigma_mesh = organs.mesh(
        "stigma",
        &stigma.color,
        0.7,
        keys.iter().map(|(_, f)| f.place(&stigma_local)).collect(),
    );
    let style_top = DVec3::new(0.0, ovary.length_m * (1.0 - STYLE_SINK), 0.0);
    let mut children = Vec::new();
    if keys.iter().all(|(c, _)| c.is_some()) {
        let res = TubeResolution::default();
        let styles = keys
            .iter()
            .filter_map(|(c, _)| c.as_ref().map(|c| tube::tessellate(c, res)))
            .collect();
        let style_mesh = organs.mesh("style", &gyn.style.color, 0.6, styles);
        children.push(PartNode {
            name: "pistil.style".into(),
            mesh: style_mesh,
            placement: at("pistil.style".into(), style_top, gyn.style.azimuth_deg),
            organ: "style",
            children: Vec::new(),
        });
    }
    children.push(PartNode {
        name: "pistil.stigma".into(),
        mesh: stigma_mesh,
        placement: at("pistil.stigma".into(), style_top, gyn.style.azimuth_deg),
        organ: "stigma",
        children: Vec::new(),
    });
    organs.nodes.push(PartNode {
        name: "pistil".into(),
        mesh: ovary_mesh,
        placement: at(
            "pistil".into(),
            DVec3::new(0.0, base_height(table), 0.0),
            0.0,
        ),
        organ: "pistil",
        children,
    });
}

/// Column controls and the anther cap's frame in one key shape, in the column's frame.
pub fn column_key(column: &Column, pose: &StalkPose) -> (TubeControls, Frame) {
    let r = column.radius_m;
    let (controls, tip) = tube::arc(pose.length_m, pose.tilt_deg, pose.curl_deg, 1.2 * r, r);
    let cap = tip_frame(&tip, pose.tip_angle_deg, column.anther_cap.radius_m, 0.35);
    (controls, cap)
}

fn add_column(organs: &mut FlowerOrgans, table: &SpeciesTable, column: &Column) {
    let res = TubeResolution::default();
    let keys: Vec<_> = column
        .shapes
        .keys()
        .map(|(_, pose)| column_key(column, pose))
        .into_iter()
        .collect();
    let cap = &column.anther_cap;
    let cap_local = Revolved {
        start: 0.0,
        length: cap.radius_m,
        radius_x: cap.radius_m,
        radius_z: cap.radius_m,
        profile: &|s| profile::dome(s).max(0.3 * (1.0 - s)),
        lobe: &lobes::none,
    }
    .surface(SOLID_ROWS, 2 * SOLID_COLUMNS);
    let column_mesh = organs.mesh(
        "column",
        &column.color,
        0.5,
        keys.iter().map(|(c, _)| tube::tessellate(c, res)).collect(),
    );
    let cap_mesh = organs.mesh(
        "anther_cap",
        &cap.color,
        0.6,
        keys.iter().map(|(_, f)| f.place(&cap_local)).collect(),
    );
    let rotation = DQuat::from_rotation_y(column.azimuth_deg.to_radians());
    organs.nodes.push(PartNode {
        name: "column".into(),
        mesh: column_mesh,
        placement: Placement {
            name: "column".into(),
            translation: rotation * DVec3::new(column.attach_radius_m, base_height(table), 0.0),
            rotation,
            scale: 1.0,
        },
        organ: "column",
        children: vec![PartNode {
            name: "column.anther_cap".into(),
            mesh: cap_mesh,
            placement: at("column.anther_cap".into(), DVec3::ZERO, 0.0),
            organ: "anther_cap",
            children: Vec::new(),
        }],
    });
}

/// The calyx in one key shape: its tube (the same in every key) and its lobes placed round the
/// tube's rim, whose top sits just below the petals' attachment.
pub fn calyx_surface(
    table: &SpeciesTable,
    calyx: &Calyx,
    lobe: &crate::species::LaminaShape,
) -> Surface {
    let top = base_height(table) - 0.1 * calyx.tube_length_m;
    let bottom = top - calyx.tube_length_m;
    let tube = Revolved {
        start: bottom,
        length: calyx.tube_length_m,
        radius_x: calyx.tube_radius_m,
        radius_z: calyx.tube_radius_m,
        profile: &|s| 0.7 + 0.3 * s,
        lobe: &lobes::none,
    };
    let mut surface = tube.surface(4, 4 * SOLID_COLUMNS);
    let grid = lamina::control_points(lobe);
    let blade = super::bezier::tessellate(&grid, super::bezier::Resolution { nu: 10, nv: 4 });
    for k in 0..calyx.lobe_count {
        let azimuth = calyx.phase_deg + 360.0 * k as f64 / calyx.lobe_count as f64;
        let place = at(String::new(), DVec3::ZERO, azimuth);
        let mut placed = blade.clone();
        for (p, n) in placed.positions.iter_mut().zip(placed.normals.iter_mut()) {
            let local = p.as_dvec3() + DVec3::new(0.95 * calyx.tube_radius_m, top, 0.0);
            *p = place.apply(local).as_vec3();
            *n = (place.rotation * n.as_dvec3()).as_vec3();
        }
        surface.append(&placed);
    }
    surface
}

fn add_calyx(organs: &mut FlowerOrgans, table: &SpeciesTable, calyx: &Calyx) {
    let l = &calyx.lobes;
    let keys = [&l.bud, &l.opening, &l.bloom]
        .map(|shape| calyx_surface(table, calyx, shape))
        .to_vec();
    let mesh = organs.mesh("calyx", &calyx.color, 0.6, keys);
    organs.nodes.push(PartNode {
        name: "calyx".into(),
        mesh,
        placement: at("calyx".into(), DVec3::ZERO, 0.0),
        organ: "calyx",
        children: Vec::new(),
    });
}

/// Centres of the carpel pits on the unit disc: one in the middle, then rings of 6, 12, 18 …
/// evenly spaced out to `outer` (the last ring takes what is left).
pub fn pit_centres(count: u32, outer: f64) -> Vec<(f64, f64)> {
    let mut centres = vec![(0.0, 0.0)];
    let mut rings = 0;
    let mut capacity = 1;
    while capacity < count {
        rings += 1;
        capacity += 6 * rings;
    }
    let mut left = count - 1;
    for ring in 1..=rings {
        let n = left.min(6 * ring);
        let radius = outer * ring as f64 / rings as f64;
        for k in 0..n {
            let a = TAU * (k as f64 + 0.5 * (ring % 2) as f64) / n as f64;
            centres.push((radius * a.cos(), radius * a.sin()));
        }
        left -= n;
    }
    centres
}

/// The seed head in its own frame (base centre at the origin): obconical side, flat top with
/// pits, each with the tip of its carpel (the near-sessile stigma) showing in the middle.
pub fn seed_head_surface(head: &SeedHead) -> Surface {
    let (top, base, height) = (head.top_radius_m, head.base_radius_m, head.height_m);
    let rim = 0.06 * height;
    // Side: from the base up, flaring, rounding over at the rim into the top.
    let mut side = solid::parametric(SEED_HEAD_SIDE_ROWS, SEED_HEAD_SEGMENTS, |s, v| {
        let a = TAU * v;
        let y = (height - rim) * s;
        let r = base + (top - base) * s.powf(0.85);
        DVec3::new(r * a.cos(), y, r * a.sin())
    });
    let pit_r = head.pit_radius_m / top;
    let centres = pit_centres(head.pits, 1.0 - 1.4 * pit_r);
    let depth_at = |x: f64, y: f64| -> f64 {
        let mut depth = 0.0;
        for &(cx, cy) in &centres {
            let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() / pit_r;
            if d < 1.0 {
                depth += head.pit_depth_m * (1.0 - d * d).powi(2);
                let nub = d / 0.4;
                if nub < 1.0 {
                    depth -= 0.7 * head.pit_depth_m * (1.0 - nub * nub).powi(2);
                }
            }
        }
        depth
    };
    let top_disc = solid::parametric(SEED_HEAD_RINGS, SEED_HEAD_SEGMENTS, |u, v| {
        let a = TAU * v;
        // u = 0 at the rounded rim, u = 1 at the centre.
        let rho = (1.0 - u).max(solid::POLE_FRACTION);
        let rounding = rim * (1.0 - ((1.0 - rho) / 0.08).min(1.0)).powi(2);
        let (x, y) = (rho * a.cos(), rho * a.sin());
        DVec3::new(top * x, height - rounding - depth_at(x, y), top * y)
    });
    side.append(&top_disc);
    side
}

fn add_seed_head(organs: &mut FlowerOrgans, table: &SpeciesTable, head: &SeedHead) {
    let mesh = organs.mesh(
        "seed_head",
        &head.color,
        0.65,
        vec![seed_head_surface(head)],
    );
    organs.nodes.push(PartNode {
        name: "seed_head".into(),
        mesh,
        placement: at(
            "seed_head".into(),
            DVec3::new(0.0, base_height(table), 0.0),
            0.0,
        ),
        organ: "seed_head",
        children: Vec::new(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pit_centres_count_and_stay_inside_the_top() {
        for n in [1, 7, 19, 20, 37, 61] {
            let c = pit_centres(n, 0.8);
            assert_eq!(c.len(), n as usize);
            assert!(c.iter().all(|(x, y)| (x * x + y * y).sqrt() <= 0.8 + 1e-12));
        }
    }

    #[test]
    fn tip_frame_puts_a_basifixed_organ_in_line_and_a_versatile_one_across_at_its_middle() {
        let (_, tip) = tube::arc(0.02, 0.0, 0.0, 0.001, 0.001);
        let inline = tip_frame(&tip, 0.0, 0.01, 0.0);
        assert!((inline.y - DVec3::Y).length() < 1e-12 && inline.origin == tip.point);
        let across = tip_frame(&tip, 90.0, 0.01, 0.5);
        assert!((across.y - DVec3::X).length() < 1e-12);
        assert!((across.point(DVec3::new(0.0, 0.005, 0.0)) - tip.point).length() < 1e-12);
    }
}
