//! Lanczos-3 resampling of RGB images: the same bytes as `image::imageops::resize(…,
//! FilterType::Lanczos3)` (image 0.25), without its cost. The writer downsamples any image
//! larger than `--texture-size` (until session 10 every 512² leaf stage to 256²; the laminas
//! are now synthesised at the size stored, from an exemplar prefiltered by this filter's
//! [`halving_weights`]), and that library call was 7 % of a whole build: each pixel went through
//! generic `get_pixel`/`put_pixel` with four channels (the fourth, alpha, unused for RGB), and
//! each output value through libm's `roundf` (the baseline x86-64 target has no SSE4.1
//! rounding instruction).
//!
//! The arithmetic is the library's, operation for operation, so the result is bit for bit the
//! same (tested against the library on noise and on the textures the build makes): the same
//! kernel weights (f32 sinc, normalised by their sum in the same order), a vertical pass into
//! f32 then a horizontal pass, each sum accumulated tap by tap from 0 in the same order, then
//! clamped to [0, 255] and rounded half away from zero. What differs is only the loop order
//! (a whole row at a time, which the compiler vectorises; the horizontal pass on the transposed
//! intermediate, so it runs along rows too) and the exact inline rounding.

use image::RgbImage;

/// Half-width of the Lanczos window, in source pixels at scale 1 (Lanczos-3).
const SUPPORT: f32 = 3.0;

/// The image's `sinc`: sin(πt)/(πt), 1 at 0.
fn sinc(t: f32) -> f32 {
    let a = t * std::f32::consts::PI;
    if t == 0.0 {
        1.0
    } else {
        a.sin() / a
    }
}

/// The image's Lanczos-3 kernel.
fn lanczos3(x: f32) -> f32 {
    if x.abs() < SUPPORT {
        sinc(x) * sinc(x / SUPPORT)
    } else {
        0.0
    }
}

/// The taps of one output pixel: the first source index and the normalised weights.
struct Taps {
    first: usize,
    weights: Vec<f32>,
}

/// The taps of every output pixel along one axis, from `from` source pixels to `to`, as the
/// library computes them.
fn taps(from: u32, to: u32) -> Vec<Taps> {
    let ratio = from as f32 / to as f32;
    let sratio = if ratio < 1.0 { 1.0 } else { ratio };
    let src_support = SUPPORT * sratio;
    (0..to)
        .map(|out| {
            let input = (out as f32 + 0.5) * ratio;
            let left = ((input - src_support).floor() as i64).clamp(0, from as i64 - 1);
            let right = ((input + src_support).ceil() as i64).clamp(left + 1, from as i64);
            let input = input - 0.5;
            let mut weights: Vec<f32> = (left..right)
                .map(|i| lanczos3((i as f32 - input) / sratio))
                .collect();
            let mut sum = 0.0;
            for w in &weights {
                sum += w;
            }
            for w in &mut weights {
                *w /= sum;
            }
            Taps {
                first: left as usize,
                weights,
            }
        })
        .collect()
}

/// The weights by which an image halved by [`lanczos3_resize`] takes its source texels away from
/// the edges: output texel X is Σₖ wₖ·source[2X − [`HALVING_FIRST`] + k] (per axis), centred
/// half-way between source texels 2X and 2X + 1.
pub fn halving_weights() -> Vec<f32> {
    // Any texel whose taps the border does not clip.
    let inner = 2 * HALVING_FIRST as u32;
    let t = taps(4 * inner, 2 * inner)
        .into_iter()
        .nth(inner as usize)
        .expect("an interior texel");
    debug_assert_eq!(t.first, 2 * inner as usize - HALVING_FIRST);
    t.weights
}

/// How many source texels before texel 2X the halving filter reaches (its support is 3 output
/// texels = 6 source texels either side of 2X + ½).
pub const HALVING_FIRST: usize = 5;

/// A value in [0, 255] as the library stores it: clamped, then rounded half away from zero
/// (`f32::round`), exactly, without the libm call.
#[inline]
fn to_byte(v: f32) -> u8 {
    let v = v.clamp(0.0, 255.0);
    // v ≥ 0 here (NaN, which the sums never give, becomes 0): truncation is the floor, and
    // v minus it is exact.
    let t = v as u32;
    (if v - t as f32 >= 0.5 { t + 1 } else { t }) as u8
}

/// `image` resampled to `width` × `height` with the Lanczos-3 filter: byte for byte what
/// `image::imageops::resize(image, width, height, FilterType::Lanczos3)` gives.
pub fn lanczos3_resize(image: &RgbImage, width: u32, height: u32) -> RgbImage {
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 || width == 0 || height == 0 {
        return RgbImage::new(width, height);
    }
    if (width, height) == (w, h) {
        return image.clone();
    }
    let row = 3 * w as usize;
    let src = image.as_raw();
    // Vertical pass: `height` rows of `w` pixels, f32, as the library's intermediate.
    let mut tall = vec![0.0f32; row * height as usize];
    for (out, t) in tall.chunks_exact_mut(row).zip(taps(h, height)) {
        for (k, weight) in t.weights.iter().enumerate() {
            let line = &src[(t.first + k) * row..][..row];
            for (acc, &v) in out.iter_mut().zip(line) {
                *acc += v as f32 * weight;
            }
        }
    }
    // Horizontal pass on the transposed intermediate, so that it too runs along whole rows
    // (each output value still sums its taps in order from 0), then transposed back and
    // rounded to bytes.
    let (rows, cols) = (height as usize, w as usize);
    let mut turned = vec![0.0f32; tall.len()];
    for y in 0..rows {
        for x in 0..cols {
            turned[3 * (x * rows + y)..][..3].copy_from_slice(&tall[3 * (y * cols + x)..][..3]);
        }
    }
    let column = 3 * rows;
    let mut wide = vec![0.0f32; column * width as usize];
    for (out, t) in wide.chunks_exact_mut(column).zip(taps(w, width)) {
        for (k, weight) in t.weights.iter().enumerate() {
            let line = &turned[(t.first + k) * column..][..column];
            for (acc, &v) in out.iter_mut().zip(line) {
                *acc += v * weight;
            }
        }
    }
    let mut out = vec![0u8; 3 * width as usize * rows];
    for y in 0..rows {
        for x in 0..width as usize {
            for c in 0..3 {
                out[3 * (y * width as usize + x) + c] = to_byte(wide[3 * (x * rows + y) + c]);
            }
        }
    }
    RgbImage::from_raw(width, height, out).expect("width × height pixels")
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::imageops::{resize, FilterType};
    use rand::{Rng, SeedableRng};

    fn noise(w: u32, h: u32, seed: u64) -> RgbImage {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        RgbImage::from_fn(w, h, |_, _| image::Rgb(rng.gen()))
    }

    #[test]
    fn the_same_bytes_as_the_librarys_lanczos3() {
        // Downsampling by two (the writer's case), odd ratios, upsampling, one axis only, and
        // extremes that clamp (pure noise rings past 0 and 255 under Lanczos).
        let cases = [
            (512, 512, 256, 256),
            (300, 200, 97, 61),
            (64, 64, 200, 130),
            (256, 128, 256, 64),
            (5, 3, 2, 7),
            (1, 1, 4, 4),
        ];
        for (seed, (w, h, nw, nh)) in cases.into_iter().enumerate() {
            let image = noise(w, h, seed as u64);
            assert_eq!(
                lanczos3_resize(&image, nw, nh),
                resize(&image, nw, nh, FilterType::Lanczos3),
                "{w}×{h} → {nw}×{nh}"
            );
        }
    }

    #[test]
    fn the_same_bytes_on_a_leaf_stage_the_build_downsamples() {
        let table = crate::species::load(std::path::Path::new("species/tulip.json")).unwrap();
        let structure = crate::leaves::structure(table.seed, crate::leaves::FULL_SIZE);
        let stage =
            crate::leaves::stage_texture(&structure, crate::leaves::STAGES[3], &table.leaves);
        assert_eq!(
            lanczos3_resize(&stage, 256, 256),
            resize(&stage, 256, 256, FilterType::Lanczos3)
        );
    }

    #[test]
    fn the_halving_weights_are_the_resizes_own() {
        // An impulse at source texel 2X − HALVING_FIRST + k shows up in output X with weight k.
        let w = halving_weights();
        assert_eq!(w.len(), 12);
        for (k, &weight) in w.iter().enumerate() {
            let mut line = vec![0.0f32; 64];
            line[40 - HALVING_FIRST + k] = 1.0;
            let image = RgbImage::from_fn(64, 1, |x, _| {
                image::Rgb([(200.0 * line[x as usize]) as u8; 3])
            });
            let halved = lanczos3_resize(&image, 32, 1);
            let expected = to_byte(200.0 * weight);
            assert_eq!(halved.get_pixel(20, 0)[0], expected, "tap {k}");
        }
    }

    #[test]
    fn rounding_is_fs_round_at_every_boundary() {
        for bits in (0.0f32.to_bits()..=256.0f32.to_bits()).step_by(97) {
            let v = f32::from_bits(bits);
            assert_eq!(to_byte(v), v.round() as u8, "{v}");
        }
        for v in [0.49999997f32, 0.5, 1.5, 2.5, 254.5, 254.49998, -0.6, 255.7] {
            assert_eq!(to_byte(v), v.clamp(0.0, 255.0).round() as u8, "{v}");
        }
    }
}
