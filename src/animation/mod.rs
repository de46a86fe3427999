//! Animation: clips as plain keyframe tracks that name their target node. `bloom` opens the
//! flower by morph weights (paper §3.1); `fall` bakes the petals' simulated fall into node
//! translation and rotation (paper §3.2), reduced by `keyframes`; `seasons` ages the leaves
//! (paper §4). Tracks hold only the keys
//! their interpolation needs.

pub mod bloom;
pub mod fall;
pub mod keyframes;
pub mod seasons;

use glam::{Quat, Vec3};

/// A named animation: tracks that play together.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub name: String,
    pub tracks: Vec<Track>,
}

impl Clip {
    /// Time of the last key of any track, s.
    pub fn duration(&self) -> f32 {
        self.tracks.iter().filter_map(|t| t.times.last().copied()).fold(0.0, f32::max)
    }
}

/// Keyframes of one property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Name of the target node.
    pub target: String,
    /// Key times, s, strictly increasing, ≥ 0.
    pub times: Vec<f32>,
    pub values: TrackValues,
    pub interpolation: Interpolation,
}

/// What a track animates, one value (or one group of weights) per key.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackValues {
    Translation(Vec<Vec3>),
    Rotation(Vec<Quat>),
    Scale(Vec<Vec3>),
    /// `per_key` morph weights per key, key-major.
    Weights { per_key: usize, values: Vec<f32> },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Step,
}

impl Clip {
    /// This clip's tracks shifted later by `offset` seconds.
    pub fn shifted(&self, offset: f32) -> Vec<Track> {
        self.tracks
            .iter()
            .map(|t| Track { times: t.times.iter().map(|x| x + offset).collect(), ..t.clone() })
            .collect()
    }
}
