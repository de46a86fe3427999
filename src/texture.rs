//! Procedural textures for petals and the stem (leaves: see `leaves`), painted from the table's colours so a new
//! species needs no image files. Deterministic: the same table and seed give the same pixels.
//!
//! Texture space follows the tessellation (`geometry::bezier`): s runs across the blade, t from
//! the tip (t = 0, top row) to the base (t = 1). Because the patch maps s linearly to the
//! position across each row, vertical lines in the image become veins that fan out from the
//! base and meet at the tip, as a petal's do.
//!
//! [`encode`] stores each image the way its content needs, judged by the image itself: it is
//! encoded both ways and PNG is kept when lossless costs little more than JPEG (flat colour,
//! line art: where JPEG would ring at the edges), JPEG otherwise (the noisy laminas, petals and
//! stem, where PNG spends ~8 bits a channel on noise the eye never sees). Images larger than the chosen edge
//! length are downsampled first.

use crate::species::PetalColour;
use image::{Rgb, RgbImage};

/// Edge length of every generated texture, pixels.
pub const SIZE: u32 = 256;

/// How the writer stores images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoding {
    /// Largest edge length stored, pixels: larger images are downsampled (Lanczos-3).
    pub max_size: u32,
    /// JPEG quality of continuous-tone images, 1–100 (chosen by looking at previews: at 85 the
    /// leaves' fine veins and mottle render as at PNG; below ~75 the fine veins block).
    pub jpeg_quality: u8,
    /// Lossy WebP of this quality (0–100) instead of JPEG (`--compress`; needs
    /// EXT_texture_webp, which the writer then declares).
    pub webp: Option<f32>,
}

impl Default for Encoding {
    fn default() -> Self {
        Encoding {
            max_size: DEFAULT_MAX_SIZE,
            jpeg_quality: DEFAULT_JPEG_QUALITY,
            webp: None,
        }
    }
}

/// Default largest stored edge, pixels (the leaf laminas are then synthesised at 256², not at
/// 512²). With JPEG alone at 512 the gardenia and lily files stayed above 400 KB (the vein
/// normal maps add 50–60 KB); at 256, seen whole or at a 640-pixel close-up of one leaf, only
/// the finest veins soften. `--texture-size 512` keeps the full synthesis.
pub const DEFAULT_MAX_SIZE: u32 = 256;
/// The range of a stored texture's largest edge, pixels (`--texture-size`, a table's
/// `texture_size`).
pub const TEXTURE_SIZES: std::ops::RangeInclusive<u32> = 8..=4096;
/// Default JPEG quality (see [`Encoding::jpeg_quality`]).
pub const DEFAULT_JPEG_QUALITY: u8 = 85;
/// Default WebP quality of `--compress` (see the README's "Build time" section for the look).
pub const DEFAULT_WEBP_QUALITY: f32 = 80.0;
/// PNG is kept while it is at most this many times the JPEG's size: flat colour and line art
/// compress well losslessly (and would ring as JPEG), noise does not.
pub const LOSSLESS_PREMIUM: f64 = 1.5;

/// An encoded image and its MIME type.
#[derive(Clone, Debug)]
pub struct Encoded {
    pub bytes: Vec<u8>,
    pub mime: &'static str,
}

/// Stores `image` as its content needs (see the module note), downsampled to
/// `encoding.max_size` if larger.
pub fn encode(image: &RgbImage, encoding: &Encoding) -> Result<Encoded, image::ImageError> {
    let resized;
    let image = if image.width().max(image.height()) > encoding.max_size {
        let scale = encoding.max_size as f64 / image.width().max(image.height()) as f64;
        let (w, h) = (
            ((image.width() as f64 * scale).round() as u32).max(1),
            ((image.height() as f64 * scale).round() as u32).max(1),
        );
        resized = crate::resample::lanczos3_resize(image, w, h);
        &resized
    } else {
        image
    };
    let mut png = Vec::new();
    image.write_with_encoder(image::codecs::png::PngEncoder::new(&mut png))?;
    let lossy = match encoding.webp {
        Some(quality) => Encoded {
            bytes: webp::Encoder::from_rgb(image.as_raw(), image.width(), image.height())
                .encode(quality.clamp(0.0, 100.0))
                .to_vec(),
            mime: "image/webp",
        },
        None => {
            let mut jpeg = Vec::new();
            image.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
                &mut jpeg,
                encoding.jpeg_quality.clamp(1, 100),
            ))?;
            Encoded {
                bytes: jpeg,
                mime: "image/jpeg",
            }
        }
    };
    Ok(
        if png.len() as f64 <= LOSSLESS_PREMIUM * lossy.bytes.len() as f64 {
            Encoded {
                bytes: png,
                mime: "image/png",
            }
        } else {
            lossy
        },
    )
}

/// A named image handed to the writer.
#[derive(Clone, Debug)]
pub struct Texture {
    pub name: String,
    pub image: RgbImage,
}

/// Petal texture: base-to-tip gradient, fanned veins, faint mottling, optional spots.
pub fn petal(colour: &PetalColour, seed: u64) -> RgbImage {
    let base = rgb(&colour.base.rgb());
    let tip = rgb(&colour.tip.rgb());
    let vein = rgb(&colour.vein.rgb());
    let spots = colour.spots.as_ref().map(|s| rgb(&s.rgb()));
    let spot_centres = spot_layout(seed, 28);
    let across = vein_across(SIZE as usize);
    let noise = Fbm::new(seed, 8);
    let mut image = RgbImage::new(SIZE, SIZE);
    let mut near = Vec::with_capacity(spot_centres.len());
    for (y, row) in image.rows_mut().enumerate() {
        let along = 1.0 - (y as f32 + 0.5) / SIZE as f32; // 0 at the base, 1 at the tip
        let gradient = mix(base, tip, smoothstep(0.0, 0.5, along));
        let fade = vein_fade(along);
        // Only a spot this row passes through can colour a texel of it (in their order: the
        // same mixes as testing every spot).
        near.clear();
        near.extend(
            spot_centres
                .iter()
                .filter(|&&(_, sy, r)| (along - sy * 0.5) * (along - sy * 0.5) < r * r),
        );
        for (x, (texel, &vein_x)) in row.zip(&across).enumerate() {
            let s = (x as f32 + 0.5) / SIZE as f32;
            let mut c = mix(gradient, vein, 0.45 * (vein_x * fade));
            if let Some(spot) = spots {
                for &&(sx, sy, r) in &near {
                    let (dx, dy) = (s - sx, along - sy * 0.5);
                    if dx * dx + dy * dy < r * r {
                        c = mix(c, spot, 0.85);
                    }
                }
            }
            let n = noise.at(s * 8.0, along * 8.0);
            *texel = shade(c, 1.0 + 0.08 * (n - 0.5));
        }
    }
    image
}

/// Veins fanned across the blade: [`petal_vein`]'s profile across, per column of a
/// `size`-wide image (it depends on s alone).
fn vein_across(size: usize) -> Vec<f32> {
    (0..size)
        .map(|x| {
            let s = (x as f32 + 0.5) / size as f32;
            let veins = 15.0;
            let d = ((s * veins).fract() - 0.5).abs() / veins;
            (-(d / 0.006).powi(2)).exp()
        })
        .collect()
}

/// [`petal_vein`]'s fading towards the tip (it depends on `along` alone).
fn vein_fade(along: f32) -> f32 {
    1.0 - 0.7 * along
}

/// Veins fanning from a petal's base to its tip: 15 across, each a Gaussian ridge that fades
/// towards the tip, in [0, 1]. `s` runs across the blade, `along` from the base (0) to the tip
/// (1). The colour and the relief (normal map) both read it, so a vein's tint and its ridge
/// coincide.
pub fn petal_vein(s: f32, along: f32) -> f32 {
    let veins = 15.0;
    let d = ((s * veins).fract() - 0.5).abs() / veins;
    (-(d / 0.006).powi(2)).exp() * vein_fade(along)
}

/// The petal's vein field sampled on a `size`² grid in the petal texture's layout (row 0 at the
/// tip), the height signal of its normal map.
pub fn petal_vein_height(size: usize) -> Vec<f32> {
    // [`petal_vein`] per texel, its two factors once per column and per row.
    let across = vein_across(size);
    let mut height = Vec::with_capacity(size * size);
    for y in 0..size {
        let fade = vein_fade(1.0 - (y as f32 + 0.5) / size as f32);
        height.extend(across.iter().map(|v| v * fade));
    }
    height
}

/// Stem texture: fine lengthwise striations; tiles in both directions (the stem repeats it).
pub fn stem(colour: [u8; 3], seed: u64) -> RgbImage {
    let c = rgb(&Some(colour));
    // The stripes depend on the column alone: once per column.
    let stripes: Vec<f32> = (0..SIZE)
        .map(|x| 0.5 + 0.5 * (x as f32 / SIZE as f32 * std::f32::consts::TAU * 24.0).sin())
        .collect();
    let noise = Fbm::new(seed, 8);
    let mut image = RgbImage::new(SIZE, SIZE);
    for (y, row) in image.rows_mut().enumerate() {
        let t = y as f32 / SIZE as f32;
        for (x, (texel, stripes)) in row.zip(&stripes).enumerate() {
            let s = x as f32 / SIZE as f32;
            let n = noise.at(s * 8.0, t * 8.0);
            *texel = shade(c, 0.92 + 0.1 * stripes * 0.5 + 0.12 * (n - 0.5));
        }
    }
    image
}

fn rgb(c: &Option<[u8; 3]>) -> [f32; 3] {
    let [r, g, b] = c.unwrap_or([128, 128, 128]);
    [r as f32, g as f32, b as f32]
}

fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

fn shade(c: [f32; 3], k: f32) -> Rgb<u8> {
    // Per channel, written out rather than `c.map`, which the compiler left as a call per texel.
    let byte = |v: f32| crate::fastmath::round_f32(v * k).clamp(0.0, 255.0) as u8;
    Rgb([byte(c[0]), byte(c[1]), byte(c[2])])
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Spots in the lower half: (s, t, radius), from a seeded generator.
fn spot_layout(seed: u64, count: usize) -> Vec<(f32, f32, f32)> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5b07);
    (0..count)
        .map(|_| {
            (
                rng.gen_range(0.2..0.8),
                rng.gen_range(0.1..0.9),
                rng.gen_range(0.008..0.02),
            )
        })
        .collect()
}

/// Integer hash → [0, 1): a stateless lattice for value noise.
fn lattice(x: i64, y: i64, seed: u64) -> f32 {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 31;
    h = h.wrapping_mul(0xD6E8_FEB8_6659_FD93);
    h ^= h >> 32;
    (h >> 40) as f32 / (1u64 << 24) as f32
}

use crate::fastmath::floor_f32 as floor;

/// Value noise with period `period` lattice cells in both directions, in [0, 1): the reference
/// [`Fbm`] is tested against.
#[cfg(test)]
fn value_noise(x: f32, y: f32, seed: u64, period: i64) -> f32 {
    let (x0, y0) = (floor(x), floor(y));
    let (fx, fy) = (x - x0, y - y0);
    let (ix, iy) = (x0 as i64, y0 as i64);
    let wrap = crate::fastmath::wrap;
    let (i0, i1) = (wrap(ix, period), wrap(ix + 1, period));
    let (j0, j1) = (wrap(iy, period), wrap(iy + 1, period));
    // Each corner hashed once (the lattice is a pure function).
    let [c00, c10, c01, c11] = [
        lattice(i0, j0, seed),
        lattice(i1, j0, seed),
        lattice(i0, j1, seed),
        lattice(i1, j1, seed),
    ];
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let top = c00 + (c10 - c00) * sx;
    let bottom = c01 + (c11 - c01) * sx;
    top + (bottom - top) * sy
}

/// [`fbm`] with its lattice values hashed once: a table per octave over its period, read
/// where `value_noise` would hash (the same values, interpolated the same way).
struct Fbm {
    /// Per octave: its period and the lattice values, row-major (`j * period + i`).
    octaves: Vec<(i64, Vec<f32>)>,
}

impl Fbm {
    fn new(seed: u64, period: i64) -> Fbm {
        let octaves = (0..FBM_OCTAVES)
            .map(|octave| {
                let p = period << octave;
                let values = (0..p * p)
                    .map(|k| lattice(k % p, k / p, seed + octave))
                    .collect();
                (p, values)
            })
            .collect();
        Fbm { octaves }
    }

    fn at(&self, x: f32, y: f32) -> f32 {
        let mut sum = 0.0;
        let mut amplitude = 0.5;
        let mut scale = 1.0;
        for (period, values) in &self.octaves {
            let (x, y) = (x * scale, y * scale);
            let (x0, y0) = (floor(x), floor(y));
            let (fx, fy) = (x - x0, y - y0);
            let (ix, iy) = (x0 as i64, y0 as i64);
            let wrap = crate::fastmath::wrap;
            let (i0, i1) = (wrap(ix, *period), wrap(ix + 1, *period));
            let (j0, j1) = (wrap(iy, *period), wrap(iy + 1, *period));
            let at = |i: i64, j: i64| values[(j * period + i) as usize];
            let [c00, c10, c01, c11] = [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)];
            let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
            let top = c00 + (c10 - c00) * sx;
            let bottom = c01 + (c11 - c01) * sx;
            sum += amplitude * (top + (bottom - top) * sy);
            amplitude *= 0.5;
            scale *= 2.0;
        }
        sum / 0.875
    }
}

/// Octaves of [`fbm`].
const FBM_OCTAVES: u64 = 3;

/// Three octaves of periodic value noise, in [0, 1).
#[cfg(test)]
fn fbm(x: f32, y: f32, seed: u64, period: i64) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 0.5;
    let mut scale = 1.0;
    for octave in 0..3 {
        sum += amplitude * value_noise(x * scale, y * scale, seed + octave, period * scale as i64);
        amplitude *= 0.5;
        scale *= 2.0;
    }
    sum / 0.875
}

/// PSNR (dB, peak 255) and the largest per-channel difference of two equal-sized images: how
/// the tests and `examples/leaf_halving` judge a change of synthesis or encoding. Identical
/// images give about 168 dB (the squared error is floored at 10⁻¹²).
pub fn psnr_and_largest_error(a: &RgbImage, b: &RgbImage) -> (f64, u8) {
    let (mut sq, mut max) = (0.0f64, 0u8);
    for (&x, &y) in a.as_raw().iter().zip(b.as_raw()) {
        let d = x.abs_diff(y);
        sq += (d as f64).powi(2);
        max = max.max(d);
    }
    let mse = sq / a.as_raw().len() as f64;
    (10.0 * (255.0f64.powi(2) / mse.max(1e-12)).log10(), max)
}

#[cfg(test)]
mod tests {
    #[test]
    fn psnr_of_an_error_of_one_everywhere_is_twenty_log_255() {
        let a = RgbImage::from_pixel(4, 4, image::Rgb([10, 20, 30]));
        let mut b = a.clone();
        b.pixels_mut().for_each(|p| p.0 = p.0.map(|c| c + 1));
        let (psnr, largest) = psnr_and_largest_error(&a, &b);
        assert!((psnr - 20.0 * 255f64.log10()).abs() < 1e-9, "{psnr}");
        assert_eq!(largest, 1);
        b.put_pixel(0, 0, image::Rgb([13, 21, 31]));
        assert_eq!(psnr_and_largest_error(&a, &b).1, 3);
    }

    use super::*;
    use crate::species::Colour;

    #[test]
    fn the_tabled_noise_is_fbm_bit_for_bit() {
        let noise = Fbm::new(7, 8);
        for k in 0..20_000u32 {
            // Across two periods, negative coordinates and every lattice edge.
            let (x, y) = (
                (k % 200) as f32 * 0.0831 - 3.0,
                (k / 200) as f32 * 0.17 - 2.0,
            );
            assert_eq!(
                noise.at(x, y).to_bits(),
                fbm(x, y, 7, 8).to_bits(),
                "{x} {y}"
            );
        }
    }

    #[test]
    fn same_seed_same_pixels_other_seed_other_pixels() {
        let c = Colour("#44aa33".into()).rgb().unwrap();
        assert_eq!(stem(c, 3), stem(c, 3));
        assert_ne!(stem(c, 3), stem(c, 4));
    }

    #[test]
    fn flat_images_stay_png_noisy_ones_become_jpeg_and_large_ones_shrink() {
        let flat = RgbImage::from_fn(256, 256, |x, _| {
            if x < 128 {
                Rgb([200, 30, 30])
            } else {
                Rgb([250, 250, 250])
            }
        });
        let encoded = encode(&flat, &Encoding::default()).unwrap();
        assert_eq!(encoded.mime, "image/png");
        assert_eq!(
            image::load_from_memory(&encoded.bytes).unwrap().to_rgb8(),
            flat
        );

        let noisy = stem([60, 120, 40], 1);
        let encoded = encode(&noisy, &Encoding::default()).unwrap();
        assert_eq!(encoded.mime, "image/jpeg");
        let decoded = image::load_from_memory(&encoded.bytes).unwrap().to_rgb8();
        let mean_error = decoded
            .as_raw()
            .iter()
            .zip(noisy.as_raw())
            .map(|(&a, &b)| (a as f64 - b as f64).abs())
            .sum::<f64>()
            / noisy.as_raw().len() as f64;
        assert!(mean_error < 2.0, "mean error {mean_error:.2} of 255");

        let small = Encoding {
            max_size: 64,
            ..Default::default()
        };
        let shrunk = encode(&noisy, &small).unwrap();
        let decoded = image::load_from_memory(&shrunk.bytes).unwrap();
        assert_eq!((decoded.width(), decoded.height()), (64, 64));
    }

    #[test]
    fn stem_texture_tiles_without_a_seam() {
        // The stem repeats its texture around and along: the jump across the wrap must be no
        // larger than between neighbouring interior pixels.
        let img = stem([60, 120, 40], 1);
        let diff = |a: &Rgb<u8>, b: &Rgb<u8>| {
            (0..3)
                .map(|k| (a[k] as i32 - b[k] as i32).abs())
                .sum::<i32>()
        };
        let (mut wrap, mut inner) = (0, 0);
        for y in 0..SIZE {
            wrap += diff(img.get_pixel(SIZE - 1, y), img.get_pixel(0, y));
            inner += diff(img.get_pixel(SIZE / 2, y), img.get_pixel(SIZE / 2 + 1, y));
        }
        assert!(
            wrap as f64 <= 1.5 * inner as f64 + SIZE as f64,
            "wrap {wrap} vs interior {inner}"
        );
    }

    #[test]
    fn petal_base_and_tip_take_the_table_colours() {
        let colour = PetalColour {
            base: Colour("#20a020".into()),
            tip: Colour("#f0e000".into()),
            vein: Colour("#f0e000".into()),
            spots: None,
        };
        let img = petal(&colour, 0);
        let near = |p: &Rgb<u8>, c: [u8; 3]| (0..3).all(|k| (p[k] as i32 - c[k] as i32).abs() < 30);
        // Halfway between two veins (they lie at s = (k + ½)/15).
        let between_veins = (SIZE as f32 * 7.0 / 15.0) as u32;
        assert!(near(
            img.get_pixel(between_veins, SIZE - 1),
            [0x20, 0xa0, 0x20]
        ));
        assert!(near(img.get_pixel(between_veins, 0), [0xf0, 0xe0, 0x00]));
    }
}
