//! Exact replacements for the library's `round`, `floor` and `rem_euclid` where they are hot: the baseline
//! x86-64 target has no SSE4.1 rounding instruction, so `f64::round`, `f32::round` and
//! `f32::floor` are calls into libm (a few percent of a build in the wind's cosines, the
//! venation's torus distances, the leaf synthesis' lattice and the textures' value noise). Same
//! results (but for the sign of a zero), no call.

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

/// `x.round()` (half away from zero) for every finite f32; NaN and infinities pass through.
/// The sign of a zero result may differ. Through [`round`]: an f32 widens to f64 exactly, and
/// its rounded value (an integer of at most 24 significant bits, or x itself) narrows back
/// exactly, so this is the f32 rounding bit for bit.
#[inline]
pub fn round_f32(x: f32) -> f32 {
    round(f64::from(x)) as f32
}

/// `x.floor()` for every finite f32; NaN and infinities pass through. The sign of a zero
/// result may differ (−0.0 gives +0).
#[inline]
pub fn floor_f32(x: f32) -> f32 {
    if x.is_nan() || x.abs() >= 8_388_608.0 {
        return x;
    }
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// `v.rem_euclid(n)` for n > 0, without a 64-bit division where it is cheap to avoid: by a
/// mask when n is a power of two (two's complement makes it the Euclidean remainder for
/// negative v too), as is when v already lies in [0, n). The lattices of the textures' noise
/// wrap a few indices per texel, and a division costs tens of cycles.
#[inline]
pub fn wrap(v: i64, n: i64) -> i64 {
    if n > 0 && n & (n - 1) == 0 {
        v & (n - 1)
    } else if 0 <= v && v < n {
        v
    } else {
        v.rem_euclid(n)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn wrap_is_rem_euclid() {
        for n in 1..70 {
            for v in -300..300 {
                assert_eq!(super::wrap(v, n), v.rem_euclid(n), "{v} mod {n}");
            }
        }
        for (v, n) in [(i64::MIN, 8), (i64::MAX, 8), (i64::MIN, 5), (-1, 1 << 40)] {
            assert_eq!(super::wrap(v, n), v.rem_euclid(n), "{v} mod {n}");
        }
    }

    #[test]
    fn f32_round_and_floor_are_the_librarys() {
        // Every f32 from −2²⁴ to 2²⁴ by a stride that visits each binade's fractions, and the
        // values around every half and whole below 1000.
        let mut checked = 0;
        let (lo, hi) = ((-16_777_216.0f32).to_bits(), 16_777_216.0f32.to_bits());
        let every = (0..hi).step_by(101).chain((0x8000_0000..lo).step_by(101));
        for bits in every {
            let y = f32::from_bits(bits);
            assert_eq!(super::round_f32(y), y.round(), "{y}");
            assert_eq!(super::floor_f32(y), y.floor(), "{y}");
            checked += 1;
        }
        for k in -2000..2000 {
            let h = k as f32 * 0.5;
            for y in [
                h,
                f32::from_bits(h.to_bits() + 1),
                f32::from_bits(h.to_bits().max(1) - 1),
            ] {
                assert_eq!(super::round_f32(y), y.round(), "{y}");
                assert_eq!(super::floor_f32(y), y.floor(), "{y}");
            }
        }
        for y in [1e30f32, -1e30, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(super::round_f32(y), y.round());
            assert_eq!(super::floor_f32(y), y.floor());
        }
        assert!(super::round_f32(f32::NAN).is_nan() && super::floor_f32(f32::NAN).is_nan());
        assert!(checked > 20_000_000, "{checked}");
    }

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
