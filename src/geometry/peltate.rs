//! The round peltate blade (the lotus leaf): an orbicular blade with its petiole attached at the
//! blade's centre, made of several bicubic patches.
//!
//! Why several patches: the paper's single patch merges its base row into the petiole's
//! attachment at the blade's edge, so it can only make a blade that grows out of one point of
//! its outline. A peltate blade grows out of its centre in every direction: it is cut into
//! [`SECTORS`] sectors around the centre and [`RINGS`] rings out to the rim, one patch each
//! (u runs outwards from the centre, v around). The inner ring's patches merge their first row
//! into the centre, the attachment point, as the plain blade merges its base.
//!
//! Each key shape is first an analytic map of the flat outline (the ellipse with the table's
//! length along and width across, cupped, its margin waved, each half rolled inwards; see
//! [`flat_point`]); every patch's 16 control points are then fitted so that the patch passes
//! through that map at its 4 × 4 parameter nodes u, v ∈ {0, ⅓, ⅔, 1}. Neighbours share the four
//! nodes of their common edge, and a patch's edge curve depends on those four nodes only, so
//! the blade is watertight (bit for bit: see [`fit`]). The tilt is a rotation of the control
//! points. The senescent shape is derived from the mature control points by the curl factor
//! K_ij = a·K_i + b·K_j exactly as for the plain blade (paper §4), so every key shape is a set
//! of control points on one tessellation grid and the morphs stay exact.
//!
//! Frame (as for a plain leaf, see [`super::lamina`]): the attachment at the origin; at
//! `tilt_deg` = 90 the blade lies in the XZ plane, its apex towards +X and its adaxial side up
//! (+Y); smaller tilts raise the apex side towards +Y (a young leaf stands up).
//!
//! Texture: each sector carries the leaf texture once, its midrib along the sector's middle from
//! the centre (the texture's base) to the rim (its tip), so the blade shows [`SECTORS`] primary
//! veins radiating from the petiole as a lotus leaf does; the texture's left and right edges
//! are alike, so neighbouring sectors meet without a seam.

use super::bezier::{self, ControlGrid, Resolution};
use super::Surface;
use crate::species::{LaminaShape, Senescence};
use glam::{DVec3, Vec2, Vec3};
use std::collections::BTreeMap;

/// Sectors around the centre (22.5° each): each carries one primary vein of the texture.
pub const SECTORS: usize = 16;
/// Rings from the centre to the rim: enough patches across a half for the young leaf's roll.
pub const RINGS: usize = 3;
/// Waves of the margin around the rim (one every two sectors, so each sector's cubic follows
/// half a wave).
pub const MARGIN_WAVES: f64 = (SECTORS / 2) as f64;

/// Bernstein collocation matrix at t = 0, ⅓, ⅔, 1, inverted: the control points of the cubic
/// through four points at those parameters.
const INTERPOLATE: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [-5.0 / 6.0, 3.0, -1.5, 1.0 / 3.0],
    [1.0 / 3.0, -1.5, 3.0, -5.0 / 6.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// The blade's patches of one key shape in the leaf's frame, sector by sector, each sector
/// from the centre out: patch `sector * RINGS + ring`.
///
/// `shape`: the key shape (length along, width across the blade, `cup_m` how far the centre lies
/// below the rim, `curl_deg` how far each half's margin rolls inwards, `curl_from` the fraction
/// of each half that stays flat); `wave`: the margin's wave amplitude over the blade's radius.
pub fn patches(shape: &LaminaShape, wave: f64) -> Vec<ControlGrid> {
    tilt(&flat_patches(shape, wave), shape.tilt_deg)
}

/// The patches before the tilt: x across, y along the midline (apex at +y), z towards the
/// adaxial side, centre at the origin.
pub fn flat_patches(shape: &LaminaShape, wave: f64) -> Vec<ControlGrid> {
    let mut out = Vec::with_capacity(SECTORS * RINGS);
    for sector in 0..SECTORS {
        for ring in 0..RINGS {
            out.push(fit(|a, b| {
                let rho = (3 * ring + a) as f64 / (3 * RINGS) as f64;
                let k = (3 * sector + b) % (3 * SECTORS);
                let theta = std::f64::consts::TAU * k as f64 / (3 * SECTORS) as f64;
                flat_point(shape, wave, rho, theta)
            }));
        }
    }
    out
}

/// The control points of the patch through `node(a, b)` at u = a/3, v = b/3: the tensor
/// product of the cubic interpolation. The edge rows and columns come from their own nodes
/// alone (the interpolation's first and last rows are exact zeros and ones), by the same
/// operations in either neighbour, so shared edges carry the same control points bit for bit.
/// A first row whose nodes are all one point (the centre) is merged into that point exactly.
fn fit(node: impl Fn(usize, usize) -> DVec3) -> ControlGrid {
    let mut samples = [[DVec3::ZERO; 4]; 4];
    for (a, row) in samples.iter_mut().enumerate() {
        for (b, p) in row.iter_mut().enumerate() {
            *p = node(a, b);
        }
    }
    let mut along = [[DVec3::ZERO; 4]; 4];
    for i in 0..4 {
        for b in 0..4 {
            along[i][b] = (0..4).map(|a| samples[a][b] * INTERPOLATE[i][a]).sum();
        }
    }
    let mut grid = [[DVec3::ZERO; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            grid[i][j] = (0..4).map(|b| along[i][b] * INTERPOLATE[j][b]).sum();
        }
    }
    if samples[0].iter().all(|p| *p == samples[0][0]) {
        grid[0] = [samples[0][0]; 4];
    }
    grid
}

/// A point of the flat key shape at normalised radius `rho` in [0, 1] and angle `theta` from
/// the apex (towards +x): on the ellipse's polar grid, lowered by the cup (a paraboloid, the
/// centre `cup_m` below the rim), waved at the margin (amplitude `wave`·radius, growing as
/// ρ⁴ so the centre stays calm), then rolled (see [`roll`]).
pub fn flat_point(shape: &LaminaShape, wave: f64, rho: f64, theta: f64) -> DVec3 {
    let (half_width, half_length) = (0.5 * shape.width_m, 0.5 * shape.length_m);
    let (sin_t, cos_t) = theta.sin_cos();
    let radius = half_width.min(half_length);
    let depth =
        shape.cup_m * rho * rho + wave * radius * rho.powi(4) * (MARGIN_WAVES * theta).sin();
    roll(
        shape,
        half_width * rho * sin_t,
        half_length * rho * cos_t,
        depth,
    )
}

/// Rolls each half of the blade inwards over its adaxial side (involute, as the young lotus
/// leaf is): the strip |x| ≤ x₀ = `curl_from`·half-width stays flat, the rest wraps onto a
/// cylinder of radius r = (half-width − x₀)/φ, φ = `curl_deg`, tangent to the strip, so the
/// widest margin turns by φ; `depth` is laid along the rolled surface's normal. With φ ≤ 180°
/// each half stays on its own side, above the strip.
fn roll(shape: &LaminaShape, x: f64, y: f64, depth: f64) -> DVec3 {
    let half_width = 0.5 * shape.width_m;
    let phi_max = shape.curl_deg.to_radians();
    let x0 = shape.curl_from * half_width;
    let beyond = x.abs() - x0;
    if phi_max < 1e-9 || beyond <= 0.0 {
        return DVec3::new(x, y, depth);
    }
    let side = x.signum();
    let radius = (half_width - x0) / phi_max;
    let (sin_p, cos_p) = (beyond / radius).sin_cos();
    DVec3::new(
        side * (x0 + radius * sin_p - sin_p * depth),
        y,
        radius * (1.0 - cos_p) + cos_p * depth,
    )
}

/// Turns flat control points to the blade's tilt: a rotation about +Z taking the flat +y (the
/// apex) to `tilt_deg` from the leaf's +Y and the flat +z (adaxial) to the matching normal, as
/// the plain blade's base leaves the stem (its straight midrib, [`super::lamina`]).
fn tilt(flat: &[ControlGrid], tilt_deg: f64) -> Vec<ControlGrid> {
    let (sin0, cos0) = tilt_deg.to_radians().sin_cos();
    let apex = DVec3::new(sin0, cos0, 0.0);
    let normal = DVec3::new(-cos0, sin0, 0.0);
    flat.iter()
        .map(|grid| grid.map(|row| row.map(|p| p.y * apex + p.z * normal + p.x * DVec3::Z)))
        .collect()
}

/// The curl factor K = a·K_i + b·K_j of a flat control point (paper eq. 14): K_i its distance
/// from the centre O along the blade over the half-length, K_j across over the half-width,
/// each at most 1 and raised to the profile exponent. The centre has K = 0.
pub fn curl_factor(shape: &LaminaShape, senescence: &Senescence, p: DVec3) -> f64 {
    let e = senescence.profile_exponent;
    let along = (p.y.abs() / (0.5 * shape.length_m)).min(1.0).powf(e);
    let across = (p.x.abs() / (0.5 * shape.width_m)).min(1.0).powf(e);
    senescence.a * along + senescence.b * across
}

/// The senescent blade from the mature one, as [`super::lamina::senescent_control_points`]
/// does for a plain blade: each flat control point shrinks towards the centre O by
/// `shrink`·K and rolls about the midline towards the adaxial side by `curl_deg`·K; the blade
/// droops by `droop_deg`. The centre stays on the petiole.
pub fn senescent_patches(mature: &LaminaShape, wave: f64, sen: &Senescence) -> Vec<ControlGrid> {
    let dry: Vec<ControlGrid> = flat_patches(mature, wave)
        .iter()
        .map(|grid| {
            grid.map(|row| {
                row.map(|p| {
                    let k = curl_factor(mature, sen, p);
                    let keep = 1.0 - sen.shrink * k;
                    let (x, y) = (p.x * keep, p.y * keep);
                    let (sin_r, cos_r) = (sen.curl_deg * k).to_radians().sin_cos();
                    let side = if p.x < 0.0 { -1.0 } else { 1.0 };
                    DVec3::new(
                        x * cos_r - side * p.z * sin_r,
                        y,
                        side * x * sin_r + p.z * cos_r,
                    )
                })
            })
        })
        .collect();
    tilt(&dry, mature.tilt_deg + sen.droop_deg)
}

/// Intervals of each patch for a blade tessellated at `res` (a plain blade's resolution):
/// `res.nu` along the radius over all rings, 8·`res.nv` around the rim (each half-wave of the
/// margin gets four), at least two each way.
pub fn patch_resolution(res: Resolution) -> Resolution {
    Resolution {
        nu: (res.nu / RINGS).max(2),
        nv: (8 * res.nv / SECTORS).max(2),
    }
}

/// The tessellation of one key shape's patches (from [`patches`]), every key alike: vertex k of
/// one key is vertex k of all. The normals of vertices that several patches share (the seams,
/// the centre) are averaged so the blade shades smoothly; UVs as in the module note.
pub fn surface(patches: &[ControlGrid], res: Resolution) -> Surface {
    let per = patch_resolution(res);
    let mut surface = Surface::default();
    for (k, grid) in patches.iter().enumerate() {
        let ring = k % RINGS;
        let mut part = bezier::tessellate(grid, per);
        part.indices = bezier::grid_indices(per, ring == 0, false);
        for (n, uv) in part.uvs.iter_mut().enumerate() {
            let (i, j) = (n / (per.nv + 1), n % (per.nv + 1));
            let rho = (ring as f32 + i as f32 / per.nu as f32) / RINGS as f32;
            *uv = Vec2::new(j as f32 / per.nv as f32, 1.0 - rho);
        }
        surface.append(&part);
    }
    smooth_shared_normals(&mut surface);
    surface
}

/// Averages the normals of vertices at the same position (bit for bit: shared edges are
/// evaluated from the same control points with the same weights).
fn smooth_shared_normals(surface: &mut Surface) {
    let mut groups: BTreeMap<[u32; 3], Vec<usize>> = BTreeMap::new();
    for (i, p) in surface.positions.iter().enumerate() {
        groups
            .entry([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .or_default()
            .push(i);
    }
    for members in groups.values().filter(|m| m.len() > 1) {
        let sum: Vec3 = members.iter().map(|&i| surface.normals[i]).sum();
        let n = sum.normalize_or(surface.normals[members[0]]);
        for &i in members {
            surface.normals[i] = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(diameter: f64) -> LaminaShape {
        LaminaShape {
            length_m: diameter,
            width_m: diameter,
            widest_at: 0.5,
            cup_m: 0.0,
            groove: 0.0,
            fold_deg: 0.0,
            tilt_deg: 90.0,
            curl_deg: 0.0,
            curl_from: 0.0,
        }
    }

    #[test]
    fn fitted_patches_pass_through_their_nodes() {
        let mut s = disc(0.4);
        s.cup_m = 0.05;
        s.curl_deg = 150.0;
        s.curl_from = 0.2;
        let flat = flat_patches(&s, 0.05);
        let mut checked = 0;
        for (k, grid) in flat.iter().enumerate() {
            let (sector, ring) = (k / RINGS, k % RINGS);
            for a in 0..4 {
                for b in 0..4 {
                    let rho = (3 * ring + a) as f64 / (3 * RINGS) as f64;
                    let theta = std::f64::consts::TAU * (3 * sector + b) as f64 / 48.0;
                    let want = flat_point(&s, 0.05, rho, theta);
                    let got = bezier::eval(grid, a as f64 / 3.0, b as f64 / 3.0);
                    assert!((got - want).length() < 1e-12, "patch {k} node {a},{b}");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, SECTORS * RINGS * 16);
    }

    #[test]
    fn rolled_halves_stay_on_their_own_side_above_the_strip() {
        let mut s = disc(0.2);
        s.curl_deg = 180.0;
        s.curl_from = 0.25;
        for k in 0..=100 {
            let x = -0.1 + 0.2 * k as f64 / 100.0;
            let p = roll(&s, x, 0.0, 0.0);
            assert!(p.x * x >= 0.0 && p.z >= 0.0, "{x}: {p:?}");
            assert!(p.x.abs() >= x.abs().min(0.025) - 1e-12, "{x}: {p:?}");
        }
        // The margin has turned by 180°: above the strip's edge, at twice the roll's radius.
        let margin = roll(&s, 0.1, 0.0, 0.0);
        let radius = 0.075 / std::f64::consts::PI;
        assert!((margin - DVec3::new(0.025, 0.0, 2.0 * radius)).length() < 1e-12);
    }
}
