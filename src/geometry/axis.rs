//! Side axes — branches, pedicels, petioles — as the paper's chain of five frustums, and the
//! frames at which leaves and flowers sit on any axis (main stem included).
//!
//! A side axis is built once in its own frame from its [`AxisSpec`] (base at the origin, +Y
//! along the parent axis, +X towards the side it grows to; segment k leans
//! `angle_deg + bend_deg·k/4` from +Y towards +X) and placed on its parent by a [`Placement`]
//! in the plant's frame, so axes with one spec share one mesh (every petiole of a plant, every
//! pedicel of a raceme). The tube itself is [`super::stem::axis_surface`], the stem's.

use super::plant::Placement;
use super::stem::{self, StemAxis};
use super::Surface;
use crate::species::AxisSpec;
use glam::{DQuat, DVec3};

/// Segments of every axis (the paper's five frustums).
pub const SEGMENTS: usize = 5;

/// A frame on an axis, in the plant's frame: origin on the centre line, rotation taking +Y to
/// the axis' direction there (and, on a side axis, +X to its outward side), and the radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisFrame {
    pub origin: DVec3,
    pub rotation: DQuat,
    pub radius: f64,
}

impl AxisFrame {
    /// The frame of something growing out of the axis here, turned by `azimuth_deg` about the
    /// axis: +Y still along the axis, +X towards that side.
    pub fn turned(&self, azimuth_deg: f64) -> DQuat {
        self.rotation * DQuat::from_rotation_y(azimuth_deg.to_radians())
    }
}

/// One side axis' shape in its own frame.
#[derive(Clone, Debug)]
pub struct AxisShape {
    /// Six centres and radii, base to tip.
    pub path: StemAxis,
    /// Angle of each segment from the local +Y towards +X, degrees.
    pub angles_deg: [f64; SEGMENTS],
}

impl AxisShape {
    /// The axis a spec describes.
    pub fn new(spec: &AxisSpec) -> AxisShape {
        let step = spec.length_m / SEGMENTS as f64;
        let mut angles_deg = [0.0; SEGMENTS];
        let mut centres = vec![DVec3::ZERO];
        let mut radii = vec![spec.base_radius_m];
        for (k, angle) in angles_deg.iter_mut().enumerate() {
            *angle = spec.angle_deg + spec.bend_deg * k as f64 / (SEGMENTS - 1) as f64;
            let last = *centres.last().expect("starts at the base");
            centres.push(last + direction(*angle) * step);
            let f = (k + 1) as f64 / SEGMENTS as f64;
            radii.push(spec.base_radius_m + (spec.top_radius_m - spec.base_radius_m) * f);
        }
        AxisShape {
            path: StemAxis { centres, radii },
            angles_deg,
        }
    }

    /// The tube, its base ring square to the first segment (it sits inside the parent).
    pub fn surface(&self) -> Surface {
        stem::axis_surface(&self.path, direction(self.angles_deg[0]))
    }

    /// The frame `s` metres along the axis, for an axis placed by `placement`.
    pub fn frame_at(&self, placement: &Placement, s: f64) -> AxisFrame {
        let point = self.path.at_length(s);
        self.frame(placement, point.centre, point.segment, point.radius)
    }

    /// The frame at the tip (the last segment's direction).
    pub fn tip(&self, placement: &Placement) -> AxisFrame {
        let n = self.path.centres.len();
        self.frame(
            placement,
            self.path.centres[n - 1],
            SEGMENTS - 1,
            self.path.radii[n - 1],
        )
    }

    fn frame(
        &self,
        placement: &Placement,
        centre: DVec3,
        segment: usize,
        radius: f64,
    ) -> AxisFrame {
        AxisFrame {
            origin: placement.apply(centre),
            rotation: placement.rotation * lean(self.angles_deg[segment]),
            radius,
        }
    }
}

/// Unit direction `angle_deg` from +Y towards +X.
pub fn direction(angle_deg: f64) -> DVec3 {
    lean(angle_deg) * DVec3::Y
}

/// The rotation leaning +Y by `angle_deg` towards +X (about −Z), keeping +Z.
pub fn lean(angle_deg: f64) -> DQuat {
    DQuat::from_rotation_z(-angle_deg.to_radians())
}

/// The main stem's frame `s` metres along it: +Y along its segment there by the shortest turn
/// from the vertical (the stem leans less than 60°, so azimuths stay about +Y from +X).
pub fn stem_frame(stem: &StemAxis, s: f64) -> AxisFrame {
    let point = stem.at_length(s);
    AxisFrame {
        origin: point.centre,
        rotation: DQuat::from_rotation_arc(DVec3::Y, point.direction),
        radius: point.radius,
    }
}

/// The stem's frame at its top.
pub fn stem_top(stem: &StemAxis) -> AxisFrame {
    AxisFrame {
        origin: *stem.centres.last().expect("six centres"),
        rotation: DQuat::from_rotation_arc(DVec3::Y, stem.top_direction()),
        radius: *stem.radii.last().expect("six radii"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(angle: f64, bend: f64) -> AxisSpec {
        AxisSpec {
            length_m: 0.05,
            base_radius_m: 0.002,
            top_radius_m: 0.001,
            angle_deg: angle,
            bend_deg: bend,
            color: None,
        }
    }

    #[test]
    fn segments_lean_from_the_angle_to_angle_plus_bend_and_keep_the_length() {
        let shape = AxisShape::new(&spec(30.0, 80.0));
        assert_eq!(shape.angles_deg, [30.0, 50.0, 70.0, 90.0, 110.0]);
        assert!((shape.path.length() - 0.05).abs() < 1e-12);
        // The last segment points 110° from +Y towards +X: outwards and below the horizontal.
        let n = shape.path.centres.len();
        let last = (shape.path.centres[n - 1] - shape.path.centres[n - 2]).normalize();
        assert!((last.angle_between(DVec3::Y).to_degrees() - 110.0).abs() < 1e-9);
        assert!(last.x > 0.0 && last.y < 0.0 && last.z.abs() < 1e-12);
        assert_eq!(shape.path.radii[0], 0.002);
        assert!((shape.path.radii[5] - 0.001).abs() < 1e-15);
    }

    #[test]
    fn the_tip_frame_follows_the_placement_and_the_last_segment() {
        let shape = AxisShape::new(&spec(90.0, 0.0));
        let placement = Placement {
            name: "pedicel".into(),
            translation: DVec3::new(0.0, 1.0, 0.0),
            rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            scale: 1.0,
        };
        let tip = shape.tip(&placement);
        // Square to the vertical parent, turned 90° about +Y: +X goes to −Z.
        assert!((tip.origin - DVec3::new(0.0, 1.0, -0.05)).length() < 1e-12);
        assert!((tip.rotation * DVec3::Y - DVec3::NEG_Z).length() < 1e-12);
        assert!((tip.radius - 0.001).abs() < 1e-15);
    }
}
