//! The `seasons` clip (paper §4): every leaf unfolds from its young shape H1 (t0) to mature H2
//! (t1), then dries and curls into H3 (t2) — exact morph targets as in `bloom`, with the
//! erratum's second phase from t1 to t2 — while its colour steps through the season stages.
//!
//! Core glTF cannot animate a texture, and colour morphs and KHR_animation_pointer do not play
//! everywhere, so each leaf node `leaf.<i>` holds one child per stage, `leaf.<i>.<stage>`, with
//! the same morphing mesh and that stage's texture; STEP scale channels show exactly one at a
//! time (scale 1) and hide the others (scale 0). Every client plays that.

use super::{Clip, Interpolation, Track, TrackValues};
use crate::leaves::STAGES;
use crate::species::SpeciesTable;

pub const CLIP: &str = crate::names::SEASONS_CLIP;

/// When the leaf shapes are reached and when each colour stage begins, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeasonTimes {
    /// t0, t1, t2: young → mature → senescent; the drying starts at `ageing_start` (t1 in the
    /// paper; later in `lifecycle`, where the leaves stay mature while the petals fall).
    pub unfold: f64,
    pub mature: f64,
    pub ageing_start: f64,
    pub senescent: f64,
    /// Start of each stage (spring, summer, autumn, senescent).
    pub stage_starts: [f64; 4],
}

impl SeasonTimes {
    /// Stages: spring until t1, summer for the first 35 % of the ageing, autumn until 75 %,
    /// then senescent.
    pub fn new(unfold: f64, mature: f64, senescent: f64) -> SeasonTimes {
        SeasonTimes::with_hold(unfold, mature, mature, senescent)
    }

    /// As `new`, but the leaf stays mature (and summer-green) until `ageing_start`.
    pub fn with_hold(unfold: f64, mature: f64, ageing_start: f64, senescent: f64) -> SeasonTimes {
        let age = senescent - ageing_start;
        SeasonTimes {
            unfold,
            mature,
            ageing_start,
            senescent,
            stage_starts: [
                0.0,
                mature,
                ageing_start + 0.35 * age,
                ageing_start + 0.75 * age,
            ],
        }
    }

    pub fn from_table(table: &SpeciesTable) -> SeasonTimes {
        let s = &table.leaves.seasons;
        SeasonTimes::new(s.unfold_s, s.mature_s, s.senescent_s)
    }

    /// Morph weights (mature, senescent) at time t.
    pub fn weights(&self, t: f64) -> [f64; 2] {
        super::two_phase_weights(
            t,
            self.unfold,
            self.mature,
            self.ageing_start,
            self.senescent,
        )
    }

    /// The stage shown at time t.
    pub fn stage_at(&self, t: f64) -> usize {
        (0..4)
            .rev()
            .find(|&k| t >= self.stage_starts[k])
            .unwrap_or(0)
    }
}

/// Node name of leaf i's stage variant.
pub fn variant_name(leaf: usize, stage: usize) -> String {
    crate::names::leaf_stage(leaf, STAGES[stage].name)
}

/// Stage the fall clips show: summer, as `lifecycle` shows it while the petals fall.
pub const FALL_STAGE: usize = 1;

/// Tracks that hold `leaves` leaves mature and summer-green from 0 to `end` (the fall clips:
/// their petals collide with the mature leaves, so the clips show those, not the young shape
/// of the default pose).
pub fn mature_hold_tracks(leaves: usize, end: f32) -> Vec<Track> {
    let mut out = Vec::new();
    for leaf in 0..leaves {
        for stage in 0..STAGES.len() {
            let target = variant_name(leaf, stage);
            out.push(Track {
                target: target.clone(),
                times: vec![0.0, end.max(1e-3)],
                values: TrackValues::Weights {
                    per_key: 2,
                    values: vec![1.0, 0.0, 1.0, 0.0],
                },
                interpolation: Interpolation::Linear,
            });
            let shown = if stage == FALL_STAGE { 1.0 } else { 0.0 };
            out.push(Track {
                target,
                times: vec![0.0],
                values: TrackValues::Scale(vec![glam::Vec3::splat(shown)]),
                interpolation: Interpolation::Step,
            });
        }
    }
    out
}

/// Tracks for `leaves` leaves, every key shifted by `offset` seconds.
pub fn tracks(leaves: usize, times: &SeasonTimes, offset: f64) -> Vec<Track> {
    let mut out = Vec::new();
    let mut weight_times = vec![];
    let mut weight_values = vec![];
    for (k, t) in [
        0.0,
        times.unfold,
        times.mature,
        times.ageing_start,
        times.senescent,
    ]
    .into_iter()
    .enumerate()
    {
        // Key 0 holds the young shape until t0 and is needed only when t0 > 0 (compared as the
        // f32 that is written, so a tiny t0 cannot give two keys at one time).
        let t0_is_zero = (offset + times.unfold) as f32 <= offset as f32;
        if (k == 0 && t0_is_zero) || (k == 3 && times.ageing_start <= times.mature) {
            continue;
        }
        weight_times.push((offset + t) as f32);
        weight_values.extend(times.weights(t).map(|w| w as f32));
    }
    for leaf in 0..leaves {
        for stage in 0..STAGES.len() {
            let target = variant_name(leaf, stage);
            out.push(Track {
                target: target.clone(),
                times: weight_times.clone(),
                values: TrackValues::Weights {
                    per_key: 2,
                    values: weight_values.clone(),
                },
                interpolation: Interpolation::Linear,
            });
            let (scale_times, scales): (Vec<f32>, Vec<glam::Vec3>) = times
                .stage_starts
                .iter()
                .enumerate()
                .map(|(k, &start)| {
                    (
                        (offset + start) as f32,
                        glam::Vec3::splat(if k == stage { 1.0 } else { 0.0 }),
                    )
                })
                .unzip();
            out.push(Track {
                target,
                times: scale_times,
                values: TrackValues::Scale(scales),
                interpolation: Interpolation::Step,
            });
        }
    }
    out
}

/// The `seasons` clip of a table. A leafless plant (a magnolia in flower) still has the clip,
/// so every file has the same clip names, but a glTF animation needs at least one channel: it
/// then holds the stem's base (`stem.base`: the stem's own node holds a skinned mesh, which TRS
/// channels do not move) at scale 1 over the season's length, which changes nothing.
pub fn clip(table: &SpeciesTable) -> Clip {
    let times = SeasonTimes::from_table(table);
    let mut tracks = tracks(table.leaf_count(), &times, 0.0);
    if tracks.is_empty() {
        tracks.push(still_track(crate::names::STEM_BASE, times.senescent));
    }
    Clip {
        name: CLIP.into(),
        tracks,
    }
}

/// A STEP scale track that holds `node` at scale 1 from 0 to `until` s.
pub fn still_track(node: &str, until: f64) -> Track {
    let mut times = vec![0.0];
    if until as f32 > 0.0 {
        times.push(until as f32);
    }
    Track {
        target: node.into(),
        values: TrackValues::Scale(vec![glam::Vec3::ONE; times.len()]),
        times,
        interpolation: Interpolation::Step,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_leaves_the_clip_holds_the_stem_for_the_season() {
        let tracks = tracks(0, &SeasonTimes::new(0.5, 3.0, 8.0), 0.0);
        assert!(tracks.is_empty());
        let still = still_track("stem", 8.0);
        assert_eq!(still.times, vec![0.0, 8.0]);
        assert_eq!(still.values, TrackValues::Scale(vec![glam::Vec3::ONE; 2]));
    }

    #[test]
    fn a_tiny_unfold_time_gives_no_second_key_at_zero() {
        let tracks = tracks(1, &SeasonTimes::new(1e-300, 3.0, 8.0), 0.0);
        let times = &tracks[0].times;
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    }
}
