//! Animation: clips as plain keyframe tracks that name their target node. `bloom` opens the
//! flower by morph weights (paper §3.1); `fall` bakes the petals' simulated fall into node
//! translation and rotation (paper §3.2), reduced by `keyframes`; `seasons` ages the leaves
//! (paper §4). Tracks hold only the keys
//! their interpolation needs.

pub mod bloom;
pub mod fall;
pub mod flutter_contact;
pub mod keyframes;
pub mod seasons;
pub mod sway;

use crate::species::SpeciesTable;
use glam::{Quat, Vec3};
use rand::{Rng, SeedableRng};

/// Calls `time(whorl, petal, jitter)` for every petal, `[whorl][petal]`, with a seeded jitter
/// uniform in [0, max_jitter) drawn from the table's seed mixed with `salt` (one stream per use,
/// so bloom and fall jitter independently).
pub fn per_petal(
    table: &SpeciesTable,
    salt: u64,
    max_jitter: f64,
    mut time: impl FnMut(usize, usize, f64) -> f64,
) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(table.seed ^ salt);
    table
        .flower
        .whorls
        .iter()
        .enumerate()
        .map(|(w, whorl)| {
            (0..whorl.count as usize)
                .map(|i| {
                    let jitter = if max_jitter > 0.0 {
                        rng.gen_range(0.0..max_jitter)
                    } else {
                        0.0
                    };
                    time(w, i, jitter)
                })
                .collect()
        })
        .collect()
}

/// Weights (w₁, w₂) of two morph targets that take a shape from key 0 to key 1 over
/// [start, middle] and on to key 2 over [hold_until, end] (paper eqs. 2–4 and 12–13): with key 0
/// as the base and targets ΔG₁, ΔG₂, phase 1 is (s, 0) and phase 2 (1 − s, s).
pub fn two_phase_weights(t: f64, start: f64, middle: f64, hold_until: f64, end: f64) -> [f64; 2] {
    if t <= start {
        [0.0, 0.0]
    } else if t < middle {
        [(t - start) / (middle - start), 0.0]
    } else if t < hold_until {
        [1.0, 0.0]
    } else if t < end {
        let s = (t - hold_until) / (end - hold_until);
        [1.0 - s, s]
    } else {
        [0.0, 1.0]
    }
}

/// A named animation: tracks that play together.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub name: String,
    pub tracks: Vec<Track>,
}

impl Clip {
    /// Time of the last key of any track, s.
    pub fn duration(&self) -> f32 {
        self.tracks
            .iter()
            .filter_map(|t| t.times.last().copied())
            .fold(0.0, f32::max)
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
    Weights {
        per_key: usize,
        values: Vec<f32>,
    },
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
            .map(|t| Track {
                times: t.times.iter().map(|x| x + offset).collect(),
                ..t.clone()
            })
            .collect()
    }
}
