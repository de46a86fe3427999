//! Keyframe reduction for baked rigid motion: keeps the fewest samples such that LINEAR
//! translation and spherical-linear rotation between kept keys stay within a stated error of
//! every dropped sample.
//!
//! Greedy forward scan: from the last kept key, find a far span end whose interpolation keeps
//! every sample inside within tolerance (galloping, then bisecting), and make it the next key.
//! Alternatives: extending one sample at a time (the first version) checked O(n²) samples and
//! took half of the fall's build time; Douglas–Peucker (recursive split at the worst sample)
//! keeps a similar number of keys with a quadratic worst case. Every kept span is checked, so
//! the tolerance holds by construction.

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

/// Indices of the samples to keep (always the first and the last). `allowed` is asked about
/// interpolated poses at every dropped sample and half-way between samples (e.g. "no vertex
/// below the ground"); a span whose interpolation it refuses is split.
pub fn reduce(
    times: &[f64],
    translations: &[DVec3],
    rotations: &[DQuat],
    tol: Tolerance,
    allowed: impl Fn(DVec3, DQuat) -> bool,
) -> Vec<usize> {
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
) -> Vec<usize> {
    reduce_with_clearance_at(times, translations, rotations, tol, clearance, |_, t, r| {
        allowed(t, r)
    })
}

/// [`reduce_with_clearance`] whose `allowed` is also told the time of the pose it judges (for
/// a node whose parent moves: a swaying flower's petal).
pub fn reduce_with_clearance_at(
    times: &[f64],
    translations: &[DVec3],
    rotations: &[DQuat],
    tol: Tolerance,
    clearance: &[f64],
    allowed: impl Fn(f64, DVec3, DQuat) -> bool,
) -> Vec<usize> {
    let n = times.len();
    if n <= 2 {
        return (0..n).collect();
    }
    let clear = |k: usize, error: f64| clearance.get(k).is_some_and(|&c| error <= c);
    let pose = |a: usize, b: usize, t: f64| {
        let s = (t - times[a]) / (times[b] - times[a]);
        (
            translations[a].lerp(translations[b], s),
            rotations[a].slerp(rotations[b], s),
        )
    };
    // The error bound of the interpolated pose at sample k (None if over the tolerance).
    let sample_error = |a: usize, b: usize, k: usize| -> Option<f64> {
        let (t, r) = pose(a, b, times[k]);
        let (moved, turned) = (
            (t - translations[k]).length(),
            r.angle_between(rotations[k]),
        );
        if turned > tol.rotation_rad {
            return None;
        }
        let bound = moved + turned * tol.vertex_reach_m;
        let error = if bound <= tol.translation_m {
            bound
        } else {
            corner_error(tol.vertex_box?, t - translations[k], r, rotations[k])
        };
        (error <= tol.translation_m && (clear(k, error) || allowed(times[k], t, r)))
            .then_some(error)
    };
    let fits = |a: usize, b: usize| -> bool {
        // Between samples k and k + 1 the interpolation moves a vertex by at most the span's
        // own motion times the fraction of the span: with the error at k, a bound half-way.
        let span = (translations[b] - translations[a]).length()
            + rotations[a].angle_between(rotations[b]) * tol.vertex_reach_m;
        (a..b).all(|k| {
            let error = if k == a {
                0.0
            } else {
                match sample_error(a, b, k) {
                    Some(e) => e,
                    None => return false,
                }
            };
            let mid = 0.5 * (times[k] + times[k + 1]);
            let along = span * (mid - times[k]) / (times[b] - times[a]);
            clear(k, error + along) || {
                let (t, r) = pose(a, b, mid);
                allowed(mid, t, r)
            }
        })
    };
    // From each key, gallop out (2, 4, 8 … samples) while the span fits, then bisect between
    // the last span that fitted and the first that did not: O(n log n) checks rather than the
    // O(n²) of extending one sample at a time. Adjacent samples always make a span.
    let mut keep = vec![0];
    let mut anchor = 0;
    while anchor < n - 1 {
        let mut good = anchor + 1;
        let mut bad = None;
        let mut step = 2;
        while bad.is_none() && good < n - 1 {
            let candidate = (anchor + step).min(n - 1);
            if fits(anchor, candidate) {
                good = candidate;
                step *= 2;
            } else {
                bad = Some(candidate);
            }
        }
        if let Some(mut bad) = bad {
            while bad - good > 1 {
                let mid = (good + bad) / 2;
                if fits(anchor, mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
        }
        keep.push(good);
        anchor = good;
    }
    keep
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

    #[test]
    fn straight_motion_needs_two_keys_and_a_turn_needs_more() {
        let times: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
        let line: Vec<DVec3> = times
            .iter()
            .map(|&t| DVec3::new(t, -2.0 * t, 0.0))
            .collect();
        let still = vec![DQuat::IDENTITY; 100];
        assert_eq!(
            reduce(&times, &line, &still, Tolerance::default(), |_, _| true),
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
        for w in keys.windows(2) {
            for k in w[0]..=w[1] {
                let s = (times[k] - times[w[0]]) / (times[w[1]] - times[w[0]]);
                assert!(
                    (path[w[0]].lerp(path[w[1]], s) - path[k]).length()
                        <= tol.translation_m + 1e-12
                );
                assert!(
                    rot[w[0]].slerp(rot[w[1]], s).angle_between(rot[k]) <= tol.rotation_rad + 1e-9
                );
            }
        }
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
        for w in keys_box.windows(2) {
            for k in w[0]..=w[1] {
                let s = (times[k] - times[w[0]]) / (times[w[1]] - times[w[0]]);
                let (t, r) = (
                    path[w[0]].lerp(path[w[1]], s),
                    rot[w[0]].slerp(rot[w[1]], s),
                );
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
