//! The `bloom` clip (paper §3.1): each petal moves from bud G1 through about-to-open G2 to full
//! bloom G3 by linear interpolation of its control points, in two phases.
//!
//! A Bezier surface is linear in its control points, so with the bud as the base mesh and
//! targets ΔG2 = G2 − G1, ΔG3 = G3 − G1 (tessellated on one grid), the weights
//! phase 1: (w2, w3) = (s, 0) and phase 2: (w2, w3) = (1 − s, s) reproduce the interpolated
//! control points exactly; both are linear in time, so LINEAR keys at t1, t2, t3 suffice.
//! Each whorl further in lags by `whorl_lag_s`, and each petal by a seeded jitter, so the outer
//! whorl leads. The organs (stamens, style, column, calyx lobes) have their own three key shapes
//! and follow the innermost whorl's clock ([`organ_tracks`]).

use super::{Clip, Interpolation, Track, TrackValues};
use crate::geometry::organs::FlowerOrgans;
use crate::species::SpeciesTable;

/// Name of the clip.
pub const CLIP: &str = crate::names::BLOOM_CLIP;

/// Times (t1, t2, t3) at which one petal leaves the bud, is about to open, and is in full bloom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PetalSchedule {
    pub bud: f64,
    pub opening: f64,
    pub bloom: f64,
}

impl PetalSchedule {
    /// Morph weights (w_opening, w_bloom) at time t: piecewise linear, held outside [t1, t3].
    pub fn weights(&self, t: f64) -> [f64; 2] {
        super::two_phase_weights(t, self.bud, self.opening, self.opening, self.bloom)
    }
}

/// The schedule of every petal of the first flower, `[whorl][petal]`, from the table's timing
/// and seed.
pub fn schedules(table: &SpeciesTable) -> Vec<Vec<PetalSchedule>> {
    flower_schedules(table, 0, 0.0)
}

/// The schedule of flower k's petals, `[whorl][petal]`: the table's timing `offset_s` later,
/// with the flower's own seeded jitter (flower 0's stream is the single flower's).
pub fn flower_schedules(table: &SpeciesTable, k: usize, offset_s: f64) -> Vec<Vec<PetalSchedule>> {
    let timing = &table.flower.bloom;
    let salt = 0xb100 ^ ((k as u64) << 32);
    let lags = super::per_petal(table, salt, timing.petal_jitter_s, |w, _, jitter| {
        offset_s + w as f64 * timing.whorl_lag_s + jitter
    });
    lags.into_iter()
        .map(|whorl| {
            whorl
                .into_iter()
                .map(|lag| PetalSchedule {
                    bud: timing.bud_s + lag,
                    opening: timing.opening_s + lag,
                    bloom: timing.bloom_s + lag,
                })
                .collect()
        })
        .collect()
}

/// The node-name prefix of each flower that opens (None: the plant's only flower) with its
/// index and offset: the flowers the clips open and shed.
pub fn opening_flowers(table: &SpeciesTable) -> Vec<(Option<usize>, usize, f64)> {
    let plans = table.flower_plans();
    let single = plans.len() == 1;
    plans
        .iter()
        .filter(|p| p.opens)
        .map(|p| ((!single).then_some(p.index), p.index, p.offset_s))
        .collect()
}

/// The `bloom` clip: one LINEAR weights track per petal node of every flower that opens
/// (`petal.<whorl>.<i>`, or `flower.<k>.petal.<whorl>.<i>`), each flower on its own clock; the
/// unopened buds have no track and stay closed.
pub fn clip(table: &SpeciesTable) -> Clip {
    let mut tracks = Vec::new();
    for (prefix, k, offset) in opening_flowers(table) {
        for (w, whorl) in flower_schedules(table, k, offset).into_iter().enumerate() {
            for (i, s) in whorl.into_iter().enumerate() {
                let name = crate::names::in_flower(prefix, &crate::names::petal(w, i));
                tracks.push(weight_track(name, &s));
            }
        }
    }
    Clip {
        name: CLIP.to_string(),
        tracks,
    }
}

/// When the organs (stamens, style, column, calyx) of the first flower move: on the innermost
/// whorl's clock without jitter, so they straighten and spread as the centre of the flower
/// opens.
pub fn organ_schedule(table: &SpeciesTable) -> PetalSchedule {
    organ_schedule_at(table, 0.0)
}

/// When the organs of a flower that opens `offset_s` after the first move (see
/// [`organ_schedule`]).
pub fn organ_schedule_at(table: &SpeciesTable, offset_s: f64) -> PetalSchedule {
    let timing = &table.flower.bloom;
    let lag = offset_s + table.flower.whorls.len().saturating_sub(1) as f64 * timing.whorl_lag_s;
    PetalSchedule {
        bud: timing.bud_s + lag,
        opening: timing.opening_s + lag,
        bloom: timing.bloom_s + lag,
    }
}

/// Names of the organ nodes whose meshes move (their mesh has the two later key shapes), as
/// named in a single flower.
pub fn moving_organs(organs: &FlowerOrgans) -> Vec<String> {
    organs
        .flattened()
        .into_iter()
        .filter(|(n, _)| organs.meshes[n.mesh].keys.len() == 3)
        .map(|(n, _)| n.name.clone())
        .collect()
}

/// One LINEAR weights track per moving organ node of every flower that opens, with the
/// petals' two-phase weights on that flower's organ schedule: exact, since their geometry is
/// linear in its control data.
pub fn organ_tracks(table: &SpeciesTable, organs: &FlowerOrgans) -> Vec<Track> {
    let moving = moving_organs(organs);
    let mut tracks = Vec::new();
    for (prefix, _, offset) in opening_flowers(table) {
        let s = organ_schedule_at(table, offset);
        for name in &moving {
            tracks.push(weight_track(crate::names::in_flower(prefix, name), &s));
        }
    }
    tracks
}

/// Weights held at full bloom over [0, end] for the organs of every flower that opens: the
/// fall clips, where those flowers are open from the start.
pub fn organ_hold_tracks(table: &SpeciesTable, organs: &FlowerOrgans, end: f32) -> Vec<Track> {
    let moving = moving_organs(organs);
    let mut tracks = Vec::new();
    for (prefix, _, _) in opening_flowers(table) {
        for name in &moving {
            tracks.push(Track {
                target: crate::names::in_flower(prefix, name),
                times: vec![0.0, end.max(1e-3)],
                values: TrackValues::Weights {
                    per_key: 2,
                    values: vec![0.0, 1.0, 0.0, 1.0],
                },
                interpolation: Interpolation::Linear,
            });
        }
    }
    tracks
}

fn weight_track(target: String, s: &PetalSchedule) -> Track {
    let mut times = Vec::new();
    let mut values = Vec::new();
    // A key at 0 holds the bud until t1; it is needed only when t1 > 0.
    let keys = [0.0, s.bud, s.opening, s.bloom];
    for (k, t) in keys.into_iter().enumerate() {
        if k == 0 && s.bud as f32 <= 0.0 {
            continue;
        }
        times.push(t as f32);
        values.extend(s.weights(t).map(|x| x as f32));
    }
    Track {
        target,
        times,
        values: TrackValues::Weights { per_key: 2, values },
        interpolation: Interpolation::Linear,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_follow_the_two_phases() {
        let s = PetalSchedule {
            bud: 1.0,
            opening: 3.0,
            bloom: 4.0,
        };
        assert_eq!(s.weights(0.5), [0.0, 0.0]);
        assert_eq!(s.weights(2.0), [0.5, 0.0]);
        assert_eq!(s.weights(3.0), [1.0, 0.0]);
        assert_eq!(s.weights(3.25), [0.75, 0.25]);
        assert_eq!(s.weights(9.0), [0.0, 1.0]);
    }
}
