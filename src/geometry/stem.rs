//! The stem as five chained 16-sided frustums (paper Fig. 4), and the receptacle.
//!
//! Segment k rises `height_m` (l) with its axis tilted `alpha_deg` (α) from the vertical
//! towards `azimuth_deg`; its bottom centre is the previous segment's top centre and its bottom
//! radius the previous top radius. Where two segments meet, the shared ring lies in the plane
//! that bisects their axes, so the tube is watertight with no wedge gaps or overlaps; the ring on
//! the ground is horizontal, so nothing dips below y = 0.

use super::Surface;
use crate::species::Stem;
use glam::{DQuat, DVec3, Vec2};
use std::f64::consts::TAU;

/// Sides of every frustum (the paper's sixteen-sided prisms).
pub const SIDES: usize = 16;

/// A ring of the tube: centre, the normal of its plane, radius, and distance along the axis.
#[derive(Clone, Copy, Debug)]
struct Ring {
    centre: DVec3,
    axis: DVec3,
    radius: f64,
    along: f64,
}

/// The stem's axis: where each segment starts and ends, for placing leaves and the flower.
#[derive(Clone, Debug)]
pub struct StemAxis {
    /// Six centres, ground to top.
    pub centres: Vec<DVec3>,
    /// Six radii, ground to top.
    pub radii: Vec<f64>,
}

impl StemAxis {
    /// From the table's segments.
    pub fn new(stem: &Stem) -> StemAxis {
        let mut centres = vec![DVec3::ZERO];
        let mut radii = vec![stem.segments[0].bottom_radius_m];
        for seg in &stem.segments {
            let last = *centres.last().expect("starts with the ground centre");
            centres
                .push(last + segment_direction(seg.alpha_deg, seg.azimuth_deg) * seg_length(seg));
            radii.push(seg.top_radius_m);
        }
        StemAxis { centres, radii }
    }

    /// Height of the top centre above the ground, m.
    pub fn height(&self) -> f64 {
        self.centres.last().map_or(0.0, |c| c.y)
    }

    /// Unit direction of the top segment.
    pub fn top_direction(&self) -> DVec3 {
        let n = self.centres.len();
        (self.centres[n - 1] - self.centres[n - 2]).normalize()
    }

    /// Unit direction of the segment the axis is in at height `y` (clamped to the stem).
    pub fn direction_at_height(&self, y: f64) -> DVec3 {
        let y = y.clamp(0.0, self.height());
        let n = self.centres.len();
        let k = (0..n - 1)
            .find(|&k| y <= self.centres[k + 1].y)
            .unwrap_or(n - 2);
        (self.centres[k + 1] - self.centres[k]).normalize()
    }

    /// Centre and radius where the axis reaches height `y` (clamped to the stem).
    pub fn at_height(&self, y: f64) -> (DVec3, f64) {
        let y = y.clamp(0.0, self.height());
        for k in 0..self.centres.len() - 1 {
            let (a, b) = (self.centres[k], self.centres[k + 1]);
            if y <= b.y || k + 2 == self.centres.len() {
                let s = ((y - a.y) / (b.y - a.y)).clamp(0.0, 1.0);
                return (
                    a.lerp(b, s),
                    self.radii[k] + (self.radii[k + 1] - self.radii[k]) * s,
                );
            }
        }
        unreachable!("the loop returns on its last segment")
    }
}

/// A point on an axis at a distance along it: centre, radius, and the unit direction of the
/// segment it lies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisPoint {
    pub centre: DVec3,
    pub radius: f64,
    pub direction: DVec3,
    /// Index of the segment (0..5) it lies on.
    pub segment: usize,
}

impl StemAxis {
    /// Length along the axis, base to top, m.
    pub fn length(&self) -> f64 {
        self.centres
            .windows(2)
            .map(|w| (w[1] - w[0]).length())
            .sum()
    }

    /// The point `s` metres along the axis from its base (clamped to the axis).
    pub fn at_length(&self, s: f64) -> AxisPoint {
        let last = self.centres.len() - 2;
        let mut left = s.max(0.0);
        for k in 0..=last {
            let (a, b) = (self.centres[k], self.centres[k + 1]);
            let l = (b - a).length();
            if left <= l || k == last {
                let f = (left / l.max(1e-12)).clamp(0.0, 1.0);
                return AxisPoint {
                    centre: a.lerp(b, f),
                    radius: self.radii[k] + (self.radii[k + 1] - self.radii[k]) * f,
                    direction: (b - a).normalize_or_zero(),
                    segment: k,
                };
            }
            left -= l;
        }
        unreachable!("the loop returns on its last segment")
    }
}

/// Unit axis of a segment tilted `alpha_deg` from +Y towards the azimuth (about +Y from +X).
pub fn segment_direction(alpha_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (sa, ca) = alpha_deg.to_radians().sin_cos();
    DQuat::from_rotation_y(azimuth_deg.to_radians()) * DVec3::new(sa, ca, 0.0)
}

fn seg_length(seg: &crate::species::StemSegment) -> f64 {
    seg.height_m / seg.alpha_deg.to_radians().cos()
}

/// The stem's tube with its two caps. Texture v runs along the stem, one repeat per
/// circumference of the bottom ring, so the texture is not stretched.
pub fn stem_surface(axis: &StemAxis) -> Surface {
    axis_surface(axis, DVec3::Y)
}

/// The stem's tube closed at the top by a rounded apex instead of a flat cut: the stem of a
/// raceme (its flowers all on pedicels along it) ends in its growing tip, not in a cut tube.
pub fn stem_surface_with_apex(axis: &StemAxis) -> Surface {
    let n = axis.centres.len();
    // The tube without its top cap: the apex closes it.
    let top = Ring {
        centre: axis.centres[n - 1],
        axis: axis.top_direction(),
        radius: axis.radii[n - 1],
        along: axis.length(),
    };
    let mut surface = axis_surface_open_top(axis, DVec3::Y);
    surface.append(&apex(&top, TAU * axis.radii[0]));
    surface
}

/// Quarter-circle profile steps of a rounded apex: angles from the top ring towards the tip.
const APEX_STEPS: [f64; 4] = [0.0, 30.0, 60.0, 80.0];

/// A dome on a tube's top ring: rings on a quarter circle of the ring's radius, shrinking to a
/// small flat cap at the tip; texture v continues the tube's (`v_repeat` m per repeat).
fn apex(top: &Ring, v_repeat: f64) -> Surface {
    let rings: Vec<Ring> = APEX_STEPS
        .iter()
        .map(|deg| {
            let (sin, cos) = deg.to_radians().sin_cos();
            Ring {
                centre: top.centre + top.axis * top.radius * sin,
                axis: top.axis,
                radius: top.radius * cos,
                along: top.along + top.radius * deg.to_radians(),
            }
        })
        .collect();
    let mut surface = tube(&rings, v_repeat);
    surface.append(&cap(&rings[rings.len() - 1], true));
    surface
}

/// The tube of any chained axis (stem, branch, pedicel, petiole) with its two caps; the base
/// ring lies square to `base_normal` (the ground's normal for the stem, the first segment's
/// direction for a side axis, whose base sits inside its parent).
pub fn axis_surface(axis: &StemAxis, base_normal: DVec3) -> Surface {
    let mut surface = axis_surface_open_top(axis, base_normal);
    let n = axis.centres.len();
    surface.append(&cap(
        &Ring {
            centre: axis.centres[n - 1],
            axis: axis.top_direction(),
            radius: axis.radii[n - 1],
            along: axis.length(),
        },
        true,
    ));
    surface
}

/// The tube of a chained axis with its base cap only.
fn axis_surface_open_top(axis: &StemAxis, base_normal: DVec3) -> Surface {
    let n = axis.centres.len();
    let mut rings = Vec::with_capacity(n);
    let mut along = 0.0;
    for k in 0..n {
        let ring_axis = if k == 0 {
            base_normal
        } else if k == n - 1 {
            axis.top_direction()
        } else {
            let before = (axis.centres[k] - axis.centres[k - 1]).normalize();
            let after = (axis.centres[k + 1] - axis.centres[k]).normalize();
            (before + after).normalize()
        };
        if k > 0 {
            along += (axis.centres[k] - axis.centres[k - 1]).length();
        }
        rings.push(Ring {
            centre: axis.centres[k],
            axis: ring_axis,
            radius: axis.radii[k],
            along,
        });
    }
    let repeat = TAU * axis.radii[0];
    let mut surface = tube(&rings, repeat);
    surface.append(&cap(&rings[0], false));
    surface
}

/// A closed lathe about +Y through `profile` points (radius, height), bottom to top, with caps:
/// used for the receptacle.
pub fn lathe(profile: &[(f64, f64)]) -> Surface {
    let rings: Vec<Ring> = profile
        .iter()
        .map(|&(radius, y)| Ring {
            centre: DVec3::new(0.0, y, 0.0),
            axis: DVec3::Y,
            radius,
            along: y,
        })
        .collect();
    let mut surface = tube(&rings, profile.last().map_or(1.0, |p| p.1).max(1e-6));
    surface.append(&cap(&rings[0], false));
    surface.append(&cap(&rings[rings.len() - 1], true));
    surface
}

/// Basis of a ring's plane, chosen the same way for every ring so the tube does not twist.
fn ring_basis(axis: DVec3) -> (DVec3, DVec3) {
    let e1 = (DVec3::X - axis * axis.x).normalize();
    let e2 = axis.cross(e1);
    (e1, e2)
}

fn tube(rings: &[Ring], v_repeat: f64) -> Surface {
    let mut s = Surface::default();
    for (k, ring) in rings.iter().enumerate() {
        let (e1, e2) = ring_basis(ring.axis);
        // Slope of the wall: the radius changes along the axis, so normals tilt by its rate.
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(rings.len() - 1));
        let slope =
            (rings[hi].radius - rings[lo].radius) / (rings[hi].along - rings[lo].along).max(1e-9);
        for j in 0..=SIDES {
            let phi = TAU * j as f64 / SIDES as f64;
            // Going round from e1 towards e2 = axis × e1 keeps the winding counter-clockwise from outside.
            let radial = e1 * phi.cos() + e2 * phi.sin();
            s.positions
                .push((ring.centre + radial * ring.radius).as_vec3());
            s.normals
                .push((radial - ring.axis * slope).normalize().as_vec3());
            s.uvs.push(Vec2::new(
                j as f32 / SIDES as f32,
                (ring.along / v_repeat) as f32,
            ));
        }
    }
    let row = SIDES as u32 + 1;
    for k in 0..rings.len() as u32 - 1 {
        for j in 0..SIDES as u32 {
            let (a, b, c, d) = (
                k * row + j,
                k * row + j + 1,
                (k + 1) * row + j + 1,
                (k + 1) * row + j,
            );
            s.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    s
}

fn cap(ring: &Ring, top: bool) -> Surface {
    let mut s = Surface::default();
    let (e1, e2) = ring_basis(ring.axis);
    let normal = if top { ring.axis } else { -ring.axis };
    s.positions.push(ring.centre.as_vec3());
    s.normals.push(normal.as_vec3());
    s.uvs.push(Vec2::splat(0.5));
    for j in 0..SIDES {
        let phi = TAU * j as f64 / SIDES as f64;
        let radial = e1 * phi.cos() + e2 * phi.sin();
        s.positions
            .push((ring.centre + radial * ring.radius).as_vec3());
        s.normals.push(normal.as_vec3());
        s.uvs.push(Vec2::new(
            0.5 + 0.5 * phi.cos() as f32,
            0.5 + 0.5 * phi.sin() as f32,
        ));
    }
    for j in 0..SIDES as u32 {
        let (a, b) = (1 + j, 1 + (j + 1) % SIDES as u32);
        if top {
            s.indices.extend_from_slice(&[0, a, b]);
        } else {
            s.indices.extend_from_slice(&[0, b, a]);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::species::{Colour, StemSegment};

    fn stem() -> Stem {
        let seg = |r0: f64, r1: f64, alpha: f64, az: f64| StemSegment {
            bottom_radius_m: r0,
            top_radius_m: r1,
            alpha_deg: alpha,
            azimuth_deg: az,
            height_m: 0.1,
        };
        Stem {
            segments: vec![
                seg(0.005, 0.0045, 0.0, 0.0),
                seg(0.0045, 0.004, 5.0, 0.0),
                seg(0.004, 0.004, 8.0, 90.0),
                seg(0.004, 0.0035, 3.0, 200.0),
                seg(0.0035, 0.003, 10.0, 0.0),
            ],
            color: Colour("#336622".into()),
            staked: false,
        }
    }

    #[test]
    fn chained_centres_follow_offset_angle_and_height() {
        let table = stem();
        let axis = StemAxis::new(&table);
        assert_eq!(axis.centres[0], DVec3::ZERO);
        for (k, seg) in table.segments.iter().enumerate() {
            let d = axis.centres[k + 1] - axis.centres[k];
            assert!(
                (d.y - seg.height_m).abs() < 1e-12,
                "height l of segment {k}"
            );
            let tilt = d.angle_between(DVec3::Y).to_degrees();
            assert!(
                (tilt - seg.alpha_deg).abs() < 1e-9,
                "α of segment {k}: {tilt}"
            );
        }
        assert!((axis.height() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn tube_is_watertight_and_stays_above_ground() {
        let axis = StemAxis::new(&stem());
        assert_watertight_above_ground(&stem_surface(&axis));
    }

    #[test]
    fn a_stem_with_an_apex_is_closed_by_a_dome_on_its_top() {
        let axis = StemAxis::new(&stem());
        let s = stem_surface_with_apex(&axis);
        assert_watertight_above_ground(&s);
        // The dome rises over the top ring by the radius (to the small tip cap at 80°) and
        // stays inside the hemisphere on the top ring.
        let (top, r, up) = (
            *axis.centres.last().unwrap(),
            *axis.radii.last().unwrap(),
            axis.top_direction(),
        );
        let rise = s
            .positions
            .iter()
            .map(|p| (p.as_dvec3() - top).dot(up))
            .fold(f64::NEG_INFINITY, f64::max);
        let expected = r * 80f64.to_radians().sin();
        assert!((rise - expected).abs() < 1e-6, "rise {rise} vs {expected}");
        for p in &s.positions {
            let d = p.as_dvec3() - top;
            if d.dot(up) > 1e-9 {
                assert!(d.length() <= r + 1e-6, "{d:?} outside the dome");
            }
        }
        // The flat cut has no such rise.
        let flat = stem_surface(&axis);
        let flat_rise = flat
            .positions
            .iter()
            .map(|p| (p.as_dvec3() - top).dot(up))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(flat_rise < 1e-6);
    }

    fn assert_watertight_above_ground(s: &Surface) {
        assert!(
            s.positions.iter().all(|p| p.y >= -1e-7),
            "nothing below the ground"
        );
        assert!(s.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
        // Closed surface: every edge is shared by exactly two triangles, once each way, once
        // positions are welded (the UV seam duplicates a column of vertices).
        let key = |i: u32| {
            let p = s.positions[i as usize];
            (
                (p.x * 1e6).round() as i64,
                (p.y * 1e6).round() as i64,
                (p.z * 1e6).round() as i64,
            )
        };
        let mut edges = std::collections::HashMap::new();
        for t in s.indices.chunks(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((key(a), key(b))).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "edge used twice the same way");
            assert_eq!(edges.get(&(b, a)), Some(&1), "open edge");
        }
    }

    #[test]
    fn outward_normals_match_the_winding() {
        let axis = StemAxis::new(&stem());
        let s = stem_surface(&axis);
        for t in s.indices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| s.positions[i as usize]);
            let face = (b - a).cross(c - a);
            if face.length() > 1e-12 {
                assert!(face.normalize().dot(s.normals[t[0] as usize]) > 0.5);
            }
        }
    }

    #[test]
    fn volume_of_straight_frustums_is_analytic() {
        // A straight stem: the sixteen-sided frustum's volume is (h/3)(A0 + A1 + √(A0·A1)) with
        // A = ½·16·r²·sin(2π/16); the divergence theorem on the mesh must give the same.
        let mut table = stem();
        for seg in &mut table.segments {
            seg.alpha_deg = 0.0;
        }
        let s = stem_surface(&StemAxis::new(&table));
        let volume: f64 = s
            .triangles()
            .map(|[a, b, c]| a.as_dvec3().dot(b.as_dvec3().cross(c.as_dvec3())) / 6.0)
            .sum();
        let polygon = |r: f64| 0.5 * SIDES as f64 * r * r * (TAU / SIDES as f64).sin();
        let exact: f64 = table
            .segments
            .iter()
            .map(|g| {
                let (a0, a1) = (polygon(g.bottom_radius_m), polygon(g.top_radius_m));
                g.height_m / 3.0 * (a0 + a1 + (a0 * a1).sqrt())
            })
            .sum();
        assert!((volume / exact - 1.0).abs() < 1e-4, "{volume} vs {exact}");
    }
}
