//! By-example texture synthesis: a larger, seamless, non-repeating lamina from the small
//! exemplar, by Heitz & Neyret 2018, "High-Performance By-Example Noise using a
//! Histogram-Preserving Blending Operator" (Proc. ACM CGIT 1(2)).
//!
//! Each channel is first Gaussianised through its histogram (T: value → Φ⁻¹(rank)); the output
//! plane is cut into a triangle lattice whose vertices each pick a random offset into the
//! exemplar; a pixel blends the three patches of its triangle with barycentric weights wᵢ and
//! the variance-preserving operator (Σ wᵢ(Gᵢ − ½))/√(Σ wᵢ²) + ½, then maps back through T⁻¹, so
//! the output keeps the exemplar's histogram instead of washing out to its mean as plain
//! blending would. Notes: the lattice here is square cells split on a diagonal (not the paper's
//! equilateral one) so that it is periodic over the output and the result tiles without seams;
//! the exemplar is itself toroidal (see `venation`), so patch fetches wrap without seams.
//! Alternatives considered: image quilting (Efros & Freeman 2001) needs a minimum-error-cut
//! search per overlap and is an order of magnitude slower; neighbourhood matching (Wei & Levoy
//! 2000) slower still. Tiling and blending is O(pixels) and keeps statistics by construction.

use crate::fastmath::floor_f32 as floor;
use rand::{Rng, SeedableRng};

/// Standard normal quantile (Acklam's rational approximation, |error| < 1.2e-9).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let p = p.clamp(1e-12, 1.0 - 1e-12);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Standard normal CDF (Abramowitz & Stegun 7.1.26 via erf, |error| < 1.5e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.3275911 * z);
    let erf = 1.0
        - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t
            + 0.254829592)
            * t
            * (-z * z).exp();
    0.5 * (1.0 + if x >= 0.0 { erf } else { -erf })
}

/// One channel, Gaussianised, with the lookup table back to its own histogram.
struct Gaussianised {
    values: Vec<f32>,
    inverse: Vec<f32>,
}

const LUT: usize = 1024;

impl Gaussianised {
    fn new(channel: &[f32]) -> Gaussianised {
        let n = channel.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| channel[a].total_cmp(&channel[b]).then(a.cmp(&b)));
        let mut values = vec![0.0f32; n];
        for (rank, &i) in order.iter().enumerate() {
            // Mean ½ and standard deviation 1/6, as in the paper, so the blend stays in [0, 1].
            values[i] = (0.5 + normal_quantile((rank as f64 + 0.5) / n as f64) / 6.0) as f32;
        }
        let sorted: Vec<f32> = order.iter().map(|&i| channel[i]).collect();
        let inverse = (0..LUT)
            .map(|k| {
                let g = (k as f64 + 0.5) / LUT as f64;
                let u = normal_cdf((g - 0.5) * 6.0);
                sorted[((u * n as f64) as usize).min(n - 1)]
            })
            .collect();
        Gaussianised { values, inverse }
    }

    fn back(&self, g: f32) -> f32 {
        self.inverse[((g.clamp(0.0, 1.0) * LUT as f32) as usize).min(LUT - 1)]
    }
}

/// Synthesises `channels` (each `size_in`² values, toroidal) into `size_out`² values each, with
/// `cells` lattice cells across the output (each patch spans about size_out/cells pixels).
pub fn tile_and_blend(
    channels: &[&[f32]],
    size_in: usize,
    size_out: usize,
    cells: usize,
    seed: u64,
) -> Vec<Vec<f32>> {
    let gauss: Vec<Gaussianised> = channels.iter().map(|c| Gaussianised::new(c)).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5e17);
    // One random exemplar offset per lattice vertex, periodic over the output.
    let offsets: Vec<(f32, f32)> = (0..cells * cells)
        .map(|_| (rng.gen::<f32>(), rng.gen::<f32>()))
        .collect();
    // The same indices as `rem_euclid`, by masks for the bundled sizes (8 cells, a 128²
    // exemplar) instead of a 64-bit division per fetch.
    let wrap = |v: i64, n: usize| crate::fastmath::wrap(v, n as i64) as usize;
    let offset = |i: i64, j: i64| offsets[wrap(j, cells) * cells + wrap(i, cells)];
    // Exemplar widths per output pixel: a lattice cell shows half the exemplar, so the output
    // spans cells/2 exemplar widths, a whole number for even `cells`, and tiles seamlessly.
    assert!(
        cells.is_multiple_of(2),
        "an even number of lattice cells keeps the output periodic"
    );
    let per_pixel = 0.5 * cells as f32 / size_out as f32;
    let mut out = vec![vec![0.0f32; size_out * size_out]; channels.len()];
    for y in 0..size_out {
        for x in 0..size_out {
            let (gx, gy) = (
                (x as f32 + 0.5) * cells as f32 / size_out as f32,
                (y as f32 + 0.5) * cells as f32 / size_out as f32,
            );
            let (ix, iy) = (floor(gx) as i64, floor(gy) as i64);
            let (fx, fy) = (gx - floor(gx), gy - floor(gy));
            // Split each cell on its diagonal; barycentric weights of the three corners.
            let corners = if fx + fy < 1.0 {
                [
                    ((ix, iy), 1.0 - fx - fy),
                    ((ix + 1, iy), fx),
                    ((ix, iy + 1), fy),
                ]
            } else {
                [
                    ((ix + 1, iy + 1), fx + fy - 1.0),
                    ((ix, iy + 1), 1.0 - fx),
                    ((ix + 1, iy), 1.0 - fy),
                ]
            };
            let norm = corners
                .iter()
                .map(|c| c.1 * c.1)
                .sum::<f32>()
                .sqrt()
                .max(1e-6);
            for (c, g) in gauss.iter().enumerate() {
                let mut sum = 0.0;
                for &((i, j), w) in &corners {
                    let (ox, oy) = offset(i, j);
                    let sx = floor((x as f32 * per_pixel + ox) * size_in as f32) as i64;
                    let sy = floor((y as f32 * per_pixel + oy) * size_in as f32) as i64;
                    let idx = wrap(sy, size_in) * size_in + wrap(sx, size_in);
                    sum += w * (g.values[idx] - 0.5);
                }
                out[c][y * size_out + x] = g.back(sum / norm + 0.5);
            }
        }
    }
    out
}

/// A toroidal `size`² channel filtered as the writer's Lanczos-3 halves an image
/// ([`crate::resample::halving_weights`]), but kept at every texel: texel j becomes what a
/// halved image's texel would be if its two source texels were j and j + 1 (per axis). A
/// lamina synthesised at half size from this exemplar fetches, at each of its texels, the value
/// the full-size lamina's downsampling would average there.
pub fn prefilter_halving(channel: &[f32], size: usize) -> Vec<f32> {
    assert_eq!(channel.len(), size * size, "a square channel");
    let weights = crate::resample::halving_weights();
    let first = crate::resample::HALVING_FIRST as i64;
    let wrap = |v: i64| crate::fastmath::wrap(v, size as i64) as usize;
    let filter = |at: &dyn Fn(usize) -> f32, j: usize| {
        let mut sum = 0.0;
        for (k, w) in weights.iter().enumerate() {
            sum += w * at(wrap(j as i64 - first + k as i64));
        }
        sum
    };
    let mut rows = vec![0.0f32; size * size];
    for y in 0..size {
        for x in 0..size {
            rows[y * size + x] = filter(&|i| channel[y * size + i], x);
        }
    }
    let mut out = vec![0.0f32; size * size];
    for y in 0..size {
        for x in 0..size {
            out[y * size + x] = filter(&|i| rows[i * size + x], y);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prefilter_keeps_a_constant_and_spreads_a_line_by_the_halving_weights() {
        let size = 16;
        let flat = prefilter_halving(&vec![0.25; size * size], size);
        assert!(flat.iter().all(|v| (v - 0.25).abs() < 1e-6));
        // A single bright column j0: filtered texel j holds the weight of tap j0 − j + first,
        // largest at j0 − 1 and j0 (the two whose source pairs hold j0).
        let j0 = 8;
        let column: Vec<f32> = (0..size * size)
            .map(|i| if i % size == j0 { 1.0 } else { 0.0 })
            .collect();
        let f = prefilter_halving(&column, size);
        let w = crate::resample::halving_weights();
        let first = crate::resample::HALVING_FIRST;
        for (k, weight) in w.iter().enumerate() {
            let j = (j0 + size + first - k) % size;
            assert!((f[3 * size + j] - weight).abs() < 1e-6, "tap {k}");
        }
        assert!(f[3 * size + j0] > 0.3 && f[3 * size + j0 - 1] > 0.3);
    }

    #[test]
    fn quantile_and_cdf_are_inverse() {
        for p in [0.001, 0.02, 0.3, 0.5, 0.77, 0.99] {
            assert!((normal_cdf(normal_quantile(p)) - p).abs() < 1e-6, "{p}");
        }
    }
}
