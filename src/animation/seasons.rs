//! The `seasons` clip (paper §4): every leaf unfolds from its young shape H1 (t0) to mature H2
//! (t1), then dries and curls into H3 (t2) — exact morph targets as in `bloom`, with the
//! erratum's second phase from t1 to t2 — while its colour steps through the season stages.
//!
//! Core glTF cannot animate a texture, and colour morphs and KHR_animation_pointer do not play
//! everywhere, so each leaf node `leaf.<i>` holds one child per stage, `leaf.<i>.<stage>`, with
//! that stage's texture and the same morphing geometry, whose base collapses onto the leaf's
//! origin and whose `shown` target expands it to the young shape. One weights channel per
//! stage node and clip shows exactly one stage at a time (`shown` 1, with the shape's `mature`
//! and `senescent` weights) and hides the others (every weight 0). Every client plays morph
//! weights. A switch is a ramp of a few tenths of a millisecond ([`stage_ramp`]: a linear
//! channel cannot jump, and a stepped one could not unfold the leaf), after which the new stage
//! is shown whole. (Until session 6 STEP scale channels switched the stages: twice the channels.)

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

/// The target that shows a stage (its young shape, from the collapsed base), after `mature`
/// and `senescent`.
pub const SHOWN_TARGET: &str = "shown";

/// How long a stage switch takes at least, s: the old stage shrinks onto the leaf's origin
/// while the new one grows from it. Far shorter than a frame (16.7 ms at 60 fps).
pub const STAGE_RAMP_S: f64 = 1e-4;

/// A switch at time t (in its clip) takes at least this fraction of t: ten times the
/// tolerance within which Godot 3 takes two key times for one (`Math::is_equal_approx`,
/// relative 10⁻⁵ above 1 s) and would merge the ramp's keys — tried: with 0.1 ms throughout,
/// `lifecycle`'s switch at 26.9 s became a blend over seconds there. 3 ms at 30 s.
pub const STAGE_RAMP_PER_S: f64 = 1e-4;

/// The ramp of a switch at `t` s into its clip.
pub fn stage_ramp(t: f64) -> f64 {
    STAGE_RAMP_S.max(STAGE_RAMP_PER_S * t)
}

/// Stage `stage`'s morph weights (mature, senescent, shown) while stage `shown` is shown with
/// shape weights `shape` (mature, senescent): those and 1 if it is this stage, else all 0 (a
/// hidden stage's deltas must not move its collapsed vertices either).
pub fn stage_weights(stage: usize, shown: usize, shape: [f32; 2]) -> Vec<f32> {
    if stage == shown {
        vec![shape[0], shape[1], 1.0]
    } else {
        vec![0.0; 3]
    }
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
            let held = stage_weights(stage, FALL_STAGE, [1.0, 0.0]);
            out.push(Track {
                target: variant_name(leaf, stage),
                times: vec![0.0, end.max(1e-3)],
                values: TrackValues::Weights {
                    per_key: held.len(),
                    values: [held.clone(), held].concat(),
                },
                interpolation: Interpolation::Linear,
            });
        }
    }
    out
}

/// Key times of the season, s from its start: the shape's corners (t0 only when it is after
/// 0; the hold's end only when it is after t1) and each stage switch's ramp.
fn key_times(times: &SeasonTimes, offset: f64) -> Vec<f64> {
    let mut keys = vec![0.0, times.unfold, times.mature, times.senescent];
    if times.ageing_start > times.mature {
        keys.push(times.ageing_start);
    }
    for &start in &times.stage_starts[1..] {
        keys.extend([start - stage_ramp(offset + start), start]);
    }
    keys.retain(|&t| t >= 0.0);
    keys.sort_by(f64::total_cmp);
    keys
}

/// Tracks for `leaves` leaves, every key shifted by `offset` seconds: one weights track per
/// stage node, linear, keyed at the shape's corners and the stage switches (the weights between
/// keys are then exactly the two-phase shape weights on the stage started last).
pub fn tracks(leaves: usize, times: &SeasonTimes, offset: f64) -> Vec<Track> {
    let mut key_at: Vec<f32> = Vec::new();
    let mut per_stage = vec![Vec::new(); STAGES.len()];
    for t in key_times(times, offset) {
        // Compared as the f32 that is written, so close keys cannot give two at one time.
        let at = (offset + t) as f32;
        if key_at.last().is_some_and(|&last| at <= last) {
            continue;
        }
        key_at.push(at);
        let shape = times.weights(t).map(|w| w as f32);
        for (stage, values) in per_stage.iter_mut().enumerate() {
            values.extend(stage_weights(stage, times.stage_at(t), shape));
        }
    }
    let mut out = Vec::new();
    for leaf in 0..leaves {
        for (stage, values) in per_stage.iter().enumerate() {
            out.push(Track {
                target: variant_name(leaf, stage),
                times: key_at.clone(),
                values: TrackValues::Weights {
                    per_key: 3,
                    values: values.clone(),
                },
                interpolation: Interpolation::Linear,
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
    fn each_switch_shows_the_new_stage_whole_after_a_ramp_no_client_merges() {
        let times = SeasonTimes::new(0.5, 3.0, 8.0);
        for offset in [0.0, 25.0, 90.0] {
            let all = tracks(1, &times, offset);
            let key_times = &all[0].times;
            let shown = |k: usize| -> Vec<usize> {
                (0..STAGES.len())
                    .filter(|&s| match &all[s].values {
                        TrackValues::Weights { values, .. } => values[k * 3 + 2] == 1.0,
                        _ => false,
                    })
                    .collect()
            };
            for (k, &t) in key_times.iter().enumerate() {
                let stage = times.stage_at(f64::from(t) - offset + 1e-9);
                assert_eq!(shown(k), vec![stage], "t = {t}");
            }
            for &start in &times.stage_starts[1..] {
                let at = (offset + start) as f32;
                let k = key_times.iter().position(|&t| t == at).expect("a key");
                let gap = f64::from(at - key_times[k - 1]);
                // Godot 3 merges key times within 1e-5 of their value.
                assert!(gap > 1e-5 * f64::from(at) && gap < 0.01, "{gap} at {at}");
                assert_ne!(shown(k), shown(k - 1));
            }
        }
    }

    #[test]
    fn a_tiny_unfold_time_gives_no_second_key_at_zero() {
        let tracks = tracks(1, &SeasonTimes::new(1e-300, 3.0, 8.0), 0.0);
        let times = &tracks[0].times;
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    }
}
