//! Keyframe reduction for baked rigid motion: keeps the fewest keys such that LINEAR
//! translation and spherical-linear rotation between them stay within a stated error of
//! every sample.
//!
//! Greedy forward scan: from the last kept key, find a far span end whose interpolation keeps
//! every sample inside within tolerance (galloping, then bisecting), and make it the next key.
//! Alternatives: extending one sample at a time (the first version) checked O(n²) samples and
//! took half of the fall's build time; Douglas–Peucker (recursive split at the worst sample)
//! keeps a similar number of keys with a quadratic worst case. Every kept span is checked, so
//! the tolerance holds by construction.
//!
//! Keys lie at sample times, but their values may be fitted: a span's end at the least-squares
//! fit of the samples inside it (its start fixed at the previous key) puts the line through the
//! middle of a curving path instead of on its end, so the same bound reaches farther. A fitted
//! key starts the next span off the path, which a motion of short irregular spans (the breeze's
//! leaf flutter) pays for, so the motion is reduced both ways and the placement with fewer keys
//! kept (the samples' on a tie). The first and last keys are the samples, so reduced pieces of
//! one motion (held, released, at rest) meet where their samples do. The check is on the keys
//! as written, at every sample (a key at its sample stands for it exactly).

use glam::{DQuat, DVec3};

/// Error bounds of the reduced motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest translation error of the node, m (default 1 mm); with `vertex_reach_m`, of
    /// every vertex.
    pub translation_m: f64,
    /// Largest rotation error, radians (default 1°).
    pub rotation_rad: f64,
    /// Farthest a vertex lies from the node's origin, m (default 0: the node alone). A vertex
    /// at r moves by at most |Δt| + |Δθ|·|r| when the node's translation errs by Δt and its
    /// rotation by Δθ, so with this set the bound `translation_m` holds at every vertex.
    pub vertex_reach_m: f64,
    /// A box (least, greatest corner; node frame, m) holding every vertex, or `None`. The
    /// error of a vertex v, Δt + (R − R_k)·v, is affine in v, so its length is largest at a
    /// corner of any box holding the vertices: with the box, a sample whose |Δt| + |Δθ|·|r|
    /// bound fails is judged by the largest error at the eight corners, the same bound
    /// `translation_m` at every vertex measured more closely (a petal turning about its
    /// midrib moves its edges by its half-width, not its length).
    pub vertex_box: Option<(DVec3, DVec3)>,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            translation_m: 1e-3,
            rotation_rad: 1f64.to_radians(),
            vertex_reach_m: 0.0,
            vertex_box: None,
        }
    }
}

/// Quaternions made continuous: each one in the hemisphere of the previous, so that glTF's
/// shorter-arc slerp follows the sampled path.
pub fn same_hemisphere(rotations: &mut [DQuat]) {
    for k in 1..rotations.len() {
        if rotations[k].dot(rotations[k - 1]) < 0.0 {
            rotations[k] = -rotations[k];
        }
    }
}

/// The reduced motion: the samples its keys lie at (always the first and the last) and the
/// keys' values, fitted (module doc; the first and last are the samples').
#[derive(Clone, Debug, PartialEq)]
pub struct Keys {
    /// Sample index of each key, increasing.
    pub indices: Vec<usize>,
    /// Translation of each key.
    pub translations: Vec<DVec3>,
    /// Rotation of each key, each in the hemisphere of the one before.
    pub rotations: Vec<DQuat>,
}

impl Keys {
    /// Number of keys.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether there are none (no samples).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// (sample index, translation, rotation) of each key.
    pub fn iter(&self) -> impl Iterator<Item = (usize, DVec3, DQuat)> + '_ {
        self.indices
            .iter()
            .zip(&self.translations)
            .zip(&self.rotations)
            .map(|((&k, &t), &r)| (k, t, r))
    }
}

/// The keys of the samples (always the first and the last). `allowed` is asked about
/// interpolated poses at every sample and half-way between samples (e.g. "no vertex below the
/// ground"); a span whose interpolation it refuses is split.
pub fn reduce(
    times: &[f64],
    translations: &[DVec3],
    rotations: &[DQuat],
    tol: Tolerance,
    allowed: impl Fn(DVec3, DQuat) -> bool,
) -> Keys {
    reduce_with_clearance(times, translations, rotations, tol, &[], allowed)
}

/// [`reduce`], told for each sample k a clearance, m: `allowed` holds for every pose none of
/// whose vertices (those `tol.vertex_reach_m` or `tol.vertex_box` bounds) lies farther than
/// `clearance[k]` from where it is at sample k (a petal 5 cm above the ground may move 5 cm).
/// An interpolated pose whose error bound is within it is allowed without asking; the keys are
/// those [`reduce`] keeps, with `allowed` asked only near the limit (an empty `clearance` asks
/// every time).
pub fn reduce_with_clearance(
    times: &[f64],
    translations: &[DVec3],
    rotations: &[DQuat],
    tol: Tolerance,
    clearance: &[f64],
    allowed: impl Fn(DVec3, DQuat) -> bool,
) -> Keys {
    reduce_with_clearance_at(times, translations, rotations, tol, clearance, |_, t, r| {
        allowed(t, r)
    })
}

/// A key's value: translation and rotation.
type Pose = (DVec3, DQuat);

/// [`reduce_with_clearance`] whose `allowed` is also told the time of the pose it judges (for
/// a node whose parent moves: a swaying flower's petal).
pub fn reduce_with_clearance_at(
    times: &[f64],
    translations: &[DVec3],
    rotations: &[DQuat],
    tol: Tolerance,
    clearance: &[f64],
    allowed: impl Fn(f64, DVec3, DQuat) -> bool,
) -> Keys {
    let n = times.len();
    let spans = Spans {
        times,
        translations,
        rotations,
        tol,
        clearance,
        allowed,
    };
    if n <= 2 {
        return spans.at_samples((0..n).collect());
    }
    // Fitted keys start each span off the path, which a motion of short irregular spans pays
    // for in the next: of the two placements the one with fewer keys is kept (the samples' on
    // a tie, so a motion the fit does not help is written as before). The two are placed side
    // by side, a key at a time to the one with fewer so far, and the one that can no longer
    // win is left unfinished: the same keys as placing both to the end, for about the cost of
    // the winner twice over instead of both.
    let mut samples = Placement::new(&spans, false);
    let mut fitted = Placement::new(&spans, true);
    loop {
        if samples.done(n) && fitted.least(n) >= samples.keys.len() {
            return samples.finish();
        }
        if fitted.done(n) && samples.least(n) > fitted.keys.len() {
            return fitted.finish();
        }
        let fitted_next =
            samples.done(n) || (!fitted.done(n) && fitted.keys.len() < samples.keys.len());
        if fitted_next {
            fitted.step(&spans);
        } else {
            samples.step(&spans);
        }
    }
}

/// One greedy placement of keys in progress ([`Spans::next_key`] a key at a time).
struct Placement {
    /// With fitted span ends, or at the samples.
    fit: bool,
    keys: Keys,
    /// The last key placed: its sample and value.
    anchor: (usize, Pose),
}

impl Placement {
    fn new<F: Fn(f64, DVec3, DQuat) -> bool>(spans: &Spans<'_, F>, fit: bool) -> Placement {
        Placement {
            fit,
            keys: spans.at_samples(vec![0]),
            anchor: (0, spans.sample(0)),
        }
    }

    /// Whether the last sample has its key (of `n`).
    fn done(&self, n: usize) -> bool {
        self.anchor.0 >= n - 1
    }

    /// The fewest keys this placement can end with.
    fn least(&self, n: usize) -> usize {
        self.keys.len() + usize::from(!self.done(n))
    }

    fn step<F: Fn(f64, DVec3, DQuat) -> bool>(&mut self, spans: &Spans<'_, F>) {
        let key = spans.next_key(self.anchor, self.fit);
        self.keys.indices.push(key.0);
        self.keys.translations.push(key.1 .0);
        self.keys.rotations.push(key.1 .1);
        self.anchor = key;
    }

    fn finish(mut self) -> Keys {
        same_hemisphere(&mut self.keys.rotations);
        self.keys
    }
}

/// A span's interpolation with its slerp's angle worked out once: glam's `DQuat::slerp` (0.29)
/// step for step, so bit for bit its values, without an arccosine and a sine per pose.
struct Line {
    /// The span's start and end times, s.
    times: (f64, f64),
    from: Pose,
    to: Pose,
    /// The end rotation in the start's hemisphere, the angle θ between them and 1/sin θ, or
    /// None where glam interpolates linearly (nearly equal rotations).
    arc: Option<(DQuat, f64, f64)>,
}

impl Line {
    fn new(times: (f64, f64), from: Pose, to: Pose) -> Line {
        // glam's slerp: the shorter arc, linear above this dot product.
        const DOT_THRESHOLD: f64 = 1.0 - f64::EPSILON;
        let (mut end, mut dot) = (to.1, from.1.dot(to.1));
        if dot < 0.0 {
            end = -end;
            dot = -dot;
        }
        let arc = (dot <= DOT_THRESHOLD).then(|| {
            let theta = dot.clamp(-1.0, 1.0).acos();
            (end, theta, 1.0 / theta.sin())
        });
        Line {
            times,
            from,
            to,
            arc,
        }
    }

    fn at(&self, t: f64) -> Pose {
        let (ta, tb) = self.times;
        let s = (t - ta) / (tb - ta);
        let rotation = match self.arc {
            None => self.from.1.slerp(self.to.1, s),
            Some((end, theta, inverse_sin)) => {
                let (scale1, scale2) = ((theta * (1.0 - s)).sin(), (theta * s).sin());
                ((self.from.1 * scale1) + (end * scale2)) * inverse_sin
            }
        };
        (self.from.0.lerp(self.to.0, s), rotation)
    }
}

/// The samples, the bound and the checks a span between two keys is judged by.
struct Spans<'a, F> {
    times: &'a [f64],
    translations: &'a [DVec3],
    rotations: &'a [DQuat],
    tol: Tolerance,
    clearance: &'a [f64],
    allowed: F,
}

impl<F: Fn(f64, DVec3, DQuat) -> bool> Spans<'_, F> {
    fn sample(&self, k: usize) -> Pose {
        (self.translations[k], self.rotations[k])
    }

    fn at_samples(&self, indices: Vec<usize>) -> Keys {
        Keys {
            translations: indices.iter().map(|&k| self.translations[k]).collect(),
            rotations: indices.iter().map(|&k| self.rotations[k]).collect(),
            indices,
        }
    }

    fn clear(&self, k: usize, error: f64) -> bool {
        self.clearance.get(k).is_some_and(|&c| error <= c)
    }

    /// The error bound of `pose` standing for sample k, if within the tolerance.
    fn error(&self, k: usize, (t, r): Pose) -> Option<f64> {
        let tol = &self.tol;
        let moved = (t - self.translations[k]).length();
        // The turn's bounds from the dot product settle most samples without its arccosine:
        // turned too far, or far enough that the bound fails and the box's corners judge
        // (which do not need the angle); the same answers as working the angle out.
        let (least, most) = turn_bounds(r.dot(self.rotations[k]).abs());
        if least > tol.rotation_rad {
            return None;
        }
        if most < tol.rotation_rad && moved + least * tol.vertex_reach_m > tol.translation_m {
            let error = corner_error(
                tol.vertex_box?,
                t - self.translations[k],
                r,
                self.rotations[k],
            );
            return (error <= tol.translation_m).then_some(error);
        }
        let turned = r.angle_between(self.rotations[k]);
        if turned > tol.rotation_rad {
            return None;
        }
        let bound = moved + turned * tol.vertex_reach_m;
        let error = if bound <= tol.translation_m {
            bound
        } else {
            corner_error(
                tol.vertex_box?,
                t - self.translations[k],
                r,
                self.rotations[k],
            )
        };
        (error <= tol.translation_m).then_some(error)
    }

    /// Whether the interpolation from `start` to `end` stays within the tolerance of every
    /// sample from the one to the other (the keys' own included) and is allowed there and
    /// half-way between samples.
    fn fits(&self, start: (usize, Pose), end: (usize, Pose)) -> bool {
        let ((a, from), (b, to)) = (start, end);
        let times = self.times;
        let line = Line::new((times[a], times[b]), from, to);
        // Between samples k and k + 1 the interpolation moves a vertex by at most the span's
        // own motion times the fraction of the span: with the error at k, a bound half-way.
        let span = (to.0 - from.0).length() + from.1.angle_between(to.1) * self.tol.vertex_reach_m;
        // A key at its sample stands for it exactly and is not asked about (as the samples
        // are not); a fitted key is judged as any interpolated pose.
        let at_sample = |k: usize| {
            if (k == a && from == self.sample(a)) || (k == b && to == self.sample(b)) {
                return Some(0.0);
            }
            let pose = line.at(times[k]);
            let error = self.error(k, pose)?;
            (self.clear(k, error) || (self.allowed)(times[k], pose.0, pose.1)).then_some(error)
        };
        // From the end back: a span too long fails mostly near its end (the samples it added),
        // so the checks that fail stop early; every check is pure, so the answer is the same.
        at_sample(b).is_some()
            && (a..b).rev().all(|k| {
                let Some(error) = at_sample(k) else {
                    return false;
                };
                let mid = 0.5 * (times[k] + times[k + 1]);
                let along = span * (mid - times[k]) / (times[b] - times[a]);
                self.clear(k, error + along) || {
                    let (t, r) = line.at(mid);
                    (self.allowed)(mid, t, r)
                }
            })
    }

    /// The next key after `anchor`, placed greedily: gallop out (2, 4, 8 … samples) while the
    /// span fits, then bisect between the last span that fitted and the first that did not:
    /// O(n log n) checks rather than the O(n²) of extending one sample at a time. Adjacent
    /// samples always make a span (ended at the sample). With `fit`, a longer span ends at
    /// [`Spans::fitted_end`]; the last key is the last sample.
    fn next_key(&self, anchor: (usize, Pose), fit: bool) -> (usize, Pose) {
        let n = self.times.len();
        // Each sample's offset and turn from the anchor, for the fits (the same for every
        // candidate end; worked out as far as one has reached).
        let mut from_anchor = Vec::new();
        let mut end_that_fits = |start: (usize, Pose), b: usize| -> Option<Pose> {
            // Fitted ends only, but for the last key and a span of one sample (which always
            // fits at the sample): trying the sample after a failed fit costs about a third
            // more checks and changed the files by −0.4 % to +0.1 % (lotus, gardenia).
            let to = if fit && b < n - 1 && b > start.0 + 1 {
                self.fitted_end(start, b, &mut from_anchor)
            } else {
                self.sample(b)
            };
            self.fits(start, (b, to)).then_some(to)
        };
        let a = anchor.0;
        let mut good = (a + 1, self.sample(a + 1));
        let mut bad = None;
        let mut step = 2;
        while bad.is_none() && good.0 < n - 1 {
            let candidate = (a + step).min(n - 1);
            match end_that_fits(anchor, candidate) {
                Some(to) => {
                    good = (candidate, to);
                    step *= 2;
                }
                None => bad = Some(candidate),
            }
        }
        if let Some(mut bad) = bad {
            while bad - good.0 > 1 {
                let mid = (good.0 + bad) / 2;
                match end_that_fits(anchor, mid) {
                    Some(to) => good = (mid, to),
                    None => bad = mid,
                }
            }
        }
        good
    }

    /// The least-squares end of a span from `start` (its key, fixed) to sample `b`: the line
    /// start + s·(end − start) nearest the samples inside (s the fraction of the span), and the
    /// rotation start·exp(s·ω) nearest them in the start's tangent space (where slerp from the
    /// start is exactly that line). `from_anchor` holds each sample's offset and turn from the
    /// start, k = a + 1 first, as far as worked out (extended here).
    fn fitted_end(
        &self,
        (a, (t0, r0)): (usize, Pose),
        b: usize,
        from_anchor: &mut Vec<(DVec3, DVec3)>,
    ) -> Pose {
        let times = self.times;
        let inverse = r0.inverse();
        for k in a + 1 + from_anchor.len()..=b {
            let mut relative = inverse * self.rotations[k];
            if relative.w < 0.0 {
                relative = -relative;
            }
            from_anchor.push((self.translations[k] - t0, relative.to_scaled_axis()));
        }
        let (mut along, mut turn, mut weight) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for (k, (offset, axis)) in (a + 1..=b).zip(from_anchor.iter()) {
            let s = (times[k] - times[a]) / (times[b] - times[a]);
            along += s * *offset;
            turn += s * *axis;
            weight += s * s;
        }
        (
            t0 + along / weight,
            (r0 * DQuat::from_scaled_axis(turn / weight)).normalize(),
        )
    }
}

/// Relative allowance of [`turn_bounds`] for rounding: far above the few ulps by which the
/// bounds and glam's arccosine may err.
const TURN_BOUND_ROUNDING: f64 = 1e-6;

/// Bounds (least, most) of the angle between two unit quaternions whose dot product has
/// magnitude `dot`, as `DQuat::angle_between` works it out (2·acos(dot)), without an
/// arccosine: with x = acos(dot), 2·sin(x/2) ≤ x ≤ 2·tan(x/2), and 2·sin(x/2) = √(2(1 − dot)),
/// 2·tan(x/2) = 2·√((1 − dot)/(1 + dot)); each widened by [`TURN_BOUND_ROUNDING`].
fn turn_bounds(dot: f64) -> (f64, f64) {
    if dot >= 1.0 {
        return (0.0, 0.0);
    }
    let gap = 1.0 - dot;
    (
        2.0 * (2.0 * gap).sqrt() * (1.0 - TURN_BOUND_ROUNDING),
        4.0 * (gap / (1.0 + dot)).sqrt() * (1.0 + TURN_BOUND_ROUNDING),
    )
}

/// The largest length of Δt + (R(r) − R(r_k))·c over the corners c of `bounds`: the largest
/// error of a vertex in the box when the pose (Δt + t_k, r) stands for (t_k, r_k).
fn corner_error(bounds: (DVec3, DVec3), dt: DVec3, r: DQuat, r_k: DQuat) -> f64 {
    let m = glam::DMat3::from_quat(r) - glam::DMat3::from_quat(r_k);
    let (lo, hi) = bounds;
    let mut worst = 0.0f64;
    for corner in 0..8 {
        let c = DVec3::new(
            if corner & 1 == 0 { lo.x } else { hi.x },
            if corner & 2 == 0 { lo.y } else { hi.y },
            if corner & 4 == 0 { lo.z } else { hi.z },
        );
        worst = worst.max((dt + m * c).length_squared());
    }
    worst.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wavering path and turn of `n` samples, 10 ms apart (a leaf's irregular flutter).
    fn wavering(n: usize) -> (Vec<f64>, Vec<DVec3>, Vec<DQuat>) {
        let times: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let path = times
            .iter()
            .map(|&t| DVec3::new(0.03 * (7.0 * t).sin(), 0.01 * (13.0 * t).cos(), 0.0))
            .collect();
        let mut rot: Vec<DQuat> = times
            .iter()
            .map(|&t| {
                DQuat::from_rotation_x(0.4 * (6.0 * t).sin() + 0.1 * (17.0 * t).sin())
                    * DQuat::from_rotation_z(0.2 * (3.0 * t).cos())
            })
            .collect();
        same_hemisphere(&mut rot);
        (times, path, rot)
    }

    /// The error bound as it was worked out before [`turn_bounds`]: the angle first.
    fn error_by_angle<F>(spans: &Spans<'_, F>, k: usize, (t, r): Pose) -> Option<f64> {
        let tol = &spans.tol;
        let moved = (t - spans.translations[k]).length();
        let turned = r.angle_between(spans.rotations[k]);
        if turned > tol.rotation_rad {
            return None;
        }
        let bound = moved + turned * tol.vertex_reach_m;
        let error = if bound <= tol.translation_m {
            bound
        } else {
            let dt = t - spans.translations[k];
            corner_error(tol.vertex_box?, dt, r, spans.rotations[k])
        };
        (error <= tol.translation_m).then_some(error)
    }

    #[test]
    fn the_turn_bounds_hold_the_angle() {
        let mut checked = 0;
        for e in 0..=180 {
            // Angles from 1e-9 rad to π, and rotations about several axes.
            let angle = std::f64::consts::PI * 10f64.powf(-9.0 * e as f64 / 180.0);
            for axis in [DVec3::X, DVec3::new(0.3, -0.5, 0.8).normalize()] {
                let (a, b) = (
                    DQuat::from_rotation_y(0.7),
                    DQuat::from_axis_angle(axis, angle),
                );
                let b = b * a;
                let (least, most) = turn_bounds(a.dot(b).abs());
                let turned = a.angle_between(b);
                assert!(
                    least <= turned && turned <= most,
                    "{angle}: {least} {turned} {most}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 362);
    }

    /// The error bound with the turn's bounds first gives the angle-first answers, bit for
    /// bit, over wavering poses near and across every limit (box and no box).
    #[test]
    fn the_error_is_the_angle_first_error() {
        let (times, path, rot) = wavering(400);
        let boxed = Some((DVec3::new(-0.02, -0.01, 0.0), DVec3::new(0.03, 0.01, 0.12)));
        let (mut some, mut none) = (0, 0);
        for (reach, vertex_box) in [(0.0, None), (0.12, None), (0.12, boxed), (0.5, boxed)] {
            let tol = Tolerance {
                translation_m: 1e-3,
                rotation_rad: 1f64.to_radians(),
                vertex_reach_m: reach,
                vertex_box,
            };
            let spans = Spans {
                times: &times,
                translations: &path,
                rotations: &rot,
                tol,
                clearance: &[],
                allowed: |_: f64, _: DVec3, _: DQuat| true,
            };
            for k in 0..400usize {
                // Poses standing for sample k: its neighbours' and ones between.
                for j in k.saturating_sub(3)..(k + 4).min(400) {
                    for s in [0.0, 0.01, 0.1, 0.3, 0.5, 1.0] {
                        let pose = (
                            path[k].lerp(path[j], s) * (1.0 - 1e-4 * s),
                            rot[k].slerp(rot[j], s),
                        );
                        let (fast, slow) = (spans.error(k, pose), error_by_angle(&spans, k, pose));
                        assert_eq!(
                            fast.map(f64::to_bits),
                            slow.map(f64::to_bits),
                            "{k} {j} {s}"
                        );
                        if fast.is_some() {
                            some += 1;
                        } else {
                            none += 1;
                        }
                    }
                }
            }
        }
        assert!(some > 1000 && none > 1000, "{some} within, {none} beyond");
    }

    #[test]
    fn a_line_interpolates_bit_for_bit_as_glam_slerp() {
        let (times, path, rot) = wavering(200);
        let mut compared = 0;
        for (a, b) in [(0, 1), (0, 199), (3, 40), (50, 51), (120, 180)] {
            // Also the far hemisphere and equal rotations (glam's linear branch).
            for to_r in [rot[b], -rot[b], rot[a]] {
                let line = Line::new((times[a], times[b]), (path[a], rot[a]), (path[b], to_r));
                for k in a..=b {
                    for t in [times[k], times[k] + 0.005] {
                        let s = (t - times[a]) / (times[b] - times[a]);
                        let (lt, lr) = line.at(t);
                        assert_eq!(lt, path[a].lerp(path[b], s));
                        assert_eq!(lr, rot[a].slerp(to_r, s), "span {a}..{b} at {t}");
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 500, "{compared}");
    }

    #[test]
    fn side_by_side_placement_keeps_what_placing_both_to_the_end_keeps() {
        for n in [3, 50, 400, 1000] {
            let (times, path, rot) = wavering(n);
            let reach = Tolerance {
                vertex_reach_m: 0.05,
                ..Tolerance::default()
            };
            for tol in [Tolerance::default(), reach] {
                let spans = Spans {
                    times: &times,
                    translations: &path,
                    rotations: &rot,
                    tol,
                    clearance: &[],
                    allowed: |_: f64, t: DVec3, _: DQuat| t.y > -0.009,
                };
                let full = |fit| {
                    let mut placed = Placement::new(&spans, fit);
                    while !placed.done(n) {
                        placed.step(&spans);
                    }
                    placed.finish()
                };
                let (samples, fitted) = (full(false), full(true));
                let expected = if fitted.len() < samples.len() {
                    fitted
                } else {
                    samples
                };
                let kept =
                    reduce_with_clearance_at(&times, &path, &rot, tol, &[], |_, t, _| t.y > -0.009);
                assert_eq!(kept, expected, "{n} samples");
            }
        }
    }

    #[test]
    fn straight_motion_needs_two_keys_and_a_turn_needs_more() {
        let times: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let line: Vec<DVec3> = times
            .iter()
            .map(|&t| DVec3::new(t, -2.0 * t, 0.0))
            .collect();
        let still = vec![DQuat::IDENTITY; 100];
        assert_eq!(
            reduce(&times, &line, &still, Tolerance::default(), |_, _| true).indices,
            vec![0, 99]
        );
        let spin: Vec<DQuat> = times
            .iter()
            .map(|&t| DQuat::from_rotation_y(6.0 * t))
            .collect();
        let keys = reduce(&times, &line, &spin, Tolerance::default(), |_, _| true);
        assert!(keys.len() > 2 && keys.len() < 40, "{}", keys.len());
    }

    #[test]
    fn reduced_motion_stays_within_tolerance() {
        let times: Vec<f64> = (0..400).map(|k| k as f64 * 0.01).collect();
        let path: Vec<DVec3> = times
            .iter()
            .map(|&t| DVec3::new((3.0 * t).sin() * 0.1, -t, (2.0 * t).cos() * 0.05))
            .collect();
        let mut rot: Vec<DQuat> = times
            .iter()
            .map(|&t| DQuat::from_rotation_x((5.0 * t).sin()) * DQuat::from_rotation_y(t))
            .collect();
        same_hemisphere(&mut rot);
        let tol = Tolerance::default();
        let keys = reduce(&times, &path, &rot, tol, |_, _| true);
        let keys: Vec<_> = keys.iter().collect();
        let mut off_samples = 0;
        for w in keys.windows(2) {
            let ((a, ta, ra), (b, tb, rb)) = (w[0], w[1]);
            off_samples += usize::from(ta != path[a] || ra != rot[a]);
            for k in a..=b {
                let s = (times[k] - times[a]) / (times[b] - times[a]);
                assert!((ta.lerp(tb, s) - path[k]).length() <= tol.translation_m + 1e-12);
                assert!(ra.slerp(rb, s).angle_between(rot[k]) <= tol.rotation_rad + 1e-9);
            }
        }
        // The keys are fitted (off the samples), but the ends are the samples.
        assert!(off_samples > 0);
        let last = keys[keys.len() - 1];
        assert_eq!((last.1, last.2), (path[399], rot[399]));
    }

    #[test]
    fn a_vertex_box_keeps_fewer_keys_and_every_vertex_within_tolerance() {
        // A blade 10 cm long and 1 cm wide, rolling about its own length (the midrib, y)
        // while drifting: |Δθ|·reach counts 10 cm of lever, the box's corners 5 mm.
        let times: Vec<f64> = (0..300).map(|k| k as f64 * 0.01).collect();
        let path: Vec<DVec3> = times
            .iter()
            .map(|&t| DVec3::new(0.02 * (2.0 * t).sin(), -0.3 * t, 0.0))
            .collect();
        let rot: Vec<DQuat> = times
            .iter()
            .map(|&t| DQuat::from_rotation_y(0.8 * (4.0 * t).sin()))
            .collect();
        let bounds = (
            DVec3::new(-0.005, 0.0, -0.001),
            DVec3::new(0.005, 0.1, 0.001),
        );
        let reach = bounds.1.length();
        let by_reach = Tolerance {
            vertex_reach_m: reach,
            ..Tolerance::default()
        };
        let by_box = Tolerance {
            vertex_box: Some(bounds),
            ..by_reach
        };
        let keys_reach = reduce(&times, &path, &rot, by_reach, |_, _| true);
        let keys_box = reduce(&times, &path, &rot, by_box, |_, _| true);
        assert!(
            keys_box.len() < keys_reach.len(),
            "{} keys with the box, {} with the reach",
            keys_box.len(),
            keys_reach.len()
        );
        // Every vertex on a 5 × 11 × 3 lattice of the box stays within 1 mm at every sample.
        let mut checked = 0;
        let keys_box: Vec<_> = keys_box.iter().collect();
        for w in keys_box.windows(2) {
            let ((a, ta, ra), (b, tb, rb)) = (w[0], w[1]);
            for k in a..=b {
                let s = (times[k] - times[a]) / (times[b] - times[a]);
                let (t, r) = (ta.lerp(tb, s), ra.slerp(rb, s));
                for (i, j, l) in
                    (0..5).flat_map(|i| (0..11).flat_map(move |j| (0..3).map(move |l| (i, j, l))))
                {
                    let v = bounds.0
                        + (bounds.1 - bounds.0)
                            * DVec3::new(i as f64 / 4.0, j as f64 / 10.0, l as f64 / 2.0);
                    let error = (t + r * v - path[k] - rot[k] * v).length();
                    assert!(
                        error <= by_box.translation_m + 1e-12,
                        "sample {k}: {error} m"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked >= 300 * 165, "{checked}");
    }
}
