//! Exact replacements for the library's `round` where it is hot: the baseline x86-64 target
//! has no SSE4.1 rounding instruction, so `f64::round` is a call into libm (a few percent of a
//! build in the wind's cosines and the venation's torus distances). Same results (but for the
//! sign of a zero), no call.

/// `x.round()` (half away from zero) for every finite x; NaN and infinities pass through. The
/// sign of a zero result may differ (−0.3 gives +0).
#[inline]
pub fn round(x: f64) -> f64 {
    // From 2⁵² on every f64 is an integer already.
    if x.is_nan() || x.abs() >= 4_503_599_627_370_496.0 {
        return x;
    }
    let t = x as i64 as f64;
    // Exact: x and its truncation share the exponent range.
    let f = x - t;
    if f >= 0.5 {
        t + 1.0
    } else if f <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_is_the_librarys() {
        let mut checked = 0;
        let mut x = -1e6f64;
        while x < 1e6 {
            for y in [
                x,
                x + 0.5,
                -x - 0.5,
                f64::from_bits((x + 0.5).to_bits() - 1),
            ] {
                assert_eq!(super::round(y), y.round(), "{y}");
                checked += 1;
            }
            x += 0.37;
        }
        for y in [
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(super::round(y), y.round(), "{y}");
            checked += 1;
        }
        assert!(super::round(f64::NAN).is_nan());
        assert!(checked > 20_000_000 - 10, "{checked}");
    }
}
