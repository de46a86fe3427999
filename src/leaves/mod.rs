//! Leaf textures through the seasons (paper §4, after Chi et al. 2009): a venation exemplar
//! grown by space colonisation (`venation`), synthesised into a seamless lamina
//! (`synthesis`), then coloured once per season stage from PROSPECT-D pigment colours
//! (`pigment_table`), with senescence spreading from the margin and between the veins inwards.
//! The structure is synthesised once, so veins and blotches stay put across the stages.

pub mod pigment_table;
pub mod synthesis;
pub mod venation;

use crate::species::Leaves;
use image::{Rgb, RgbImage};

/// Edge length of the full synthesis, pixels: one exemplar texel per texel (the lamina spans
/// `SYNTHESIS_CELLS`/2 exemplar widths).
pub const FULL_SIZE: usize = 512;
/// Edge length of the half-resolution synthesis, pixels: what the default files store
/// (`texture::DEFAULT_MAX_SIZE`), made directly from a prefiltered exemplar instead of at
/// [`FULL_SIZE`] and then downsampled.
pub const HALF_SIZE: usize = FULL_SIZE / 2;

/// The synthesis size for images stored at most `max_stored` pixels across: the full one only
/// where it is stored whole, else half (the writer downsamples anything smaller still).
pub fn synthesis_size(max_stored: u32) -> usize {
    if max_stored as usize >= FULL_SIZE {
        FULL_SIZE
    } else {
        HALF_SIZE
    }
}
/// Lattice cells across the synthesised lamina (even, for seamless tiling).
pub const SYNTHESIS_CELLS: usize = 8;

/// A season stage: its name (node and texture suffix) and where it sits on the pigment path
/// (0 spring, 1 summer, 2 autumn, 3 senescent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    pub name: &'static str,
    pub progress: f32,
}

/// The four stages, in order.
pub const STAGES: [Stage; 4] = [
    Stage {
        name: "spring",
        progress: 0.3,
    },
    Stage {
        name: "summer",
        progress: 1.0,
    },
    Stage {
        name: "autumn",
        progress: 2.0,
    },
    Stage {
        name: "senescent",
        progress: 2.9,
    },
];

/// The season-independent structure of a leaf texture, each map `size`² in [0, 1].
#[derive(Clone, Debug)]
pub struct LeafStructure {
    /// Edge length of every map, pixels ([`FULL_SIZE`] or [`HALF_SIZE`]).
    pub size: usize,
    /// Synthesised fine venation (seamless, non-repeating).
    pub fine_veins: Vec<f32>,
    /// Synthesised tissue mottle.
    pub mottle: Vec<f32>,
    /// Midrib and secondary veins, drawn in the blade's texture space.
    pub major_veins: Vec<f32>,
    /// How early each texel ages: high at the margin and between veins.
    pub susceptibility: Vec<f32>,
}

/// Grows the exemplar, synthesises the lamina and lays out the major veins, `size`² texels
/// ([`FULL_SIZE`] or [`HALF_SIZE`]).
///
/// At half size the result stands in for the full one downsampled by the writer's Lanczos-3
/// (what the files stored before): the exemplar is prefiltered by that very filter
/// ([`synthesis::prefilter_halving`], keeping its 128² texels, so each output texel fetches the
/// filtered value of the full-size texels it replaces); the drawn veins are smooth and sampled
/// at the texel centres. Only the nonlinear steps (the histogram transform, the colours, sRGB)
/// do not commute with the filter; the README gives the difference.
pub fn structure(seed: u64, size: usize) -> LeafStructure {
    let halved = match size {
        FULL_SIZE => false,
        HALF_SIZE => true,
        _ => panic!("a leaf structure is {FULL_SIZE}² or {HALF_SIZE}², not {size}²"),
    };
    let exemplar = venation::grow(seed);
    let (veins, mottle) = if halved {
        let e = exemplar.size;
        (
            synthesis::prefilter_halving(&exemplar.veins, e),
            synthesis::prefilter_halving(&exemplar.mottle, e),
        )
    } else {
        (exemplar.veins, exemplar.mottle)
    };
    let mut synthesised = synthesis::tile_and_blend(
        &[&veins, &mottle],
        exemplar.size,
        size,
        SYNTHESIS_CELLS,
        seed,
    );
    let mottle = synthesised.pop().expect("two channels");
    let fine_veins = synthesised.pop().expect("two channels");
    let (major_veins, susceptibility) = major_veins_and_susceptibility(&fine_veins, size, seed);
    LeafStructure {
        size,
        fine_veins,
        mottle,
        major_veins,
        susceptibility,
    }
}

/// The major veins and the ageing susceptibility over `size`² texels, point-sampled at the
/// texel centres (at half size too: the Lanczos-3 kernel the exemplar is prefiltered with has
/// zero second moment, so it would not widen these smooth profiles to first order).
fn major_veins_and_susceptibility(
    fine_veins: &[f32],
    size: usize,
    seed: u64,
) -> (Vec<f32>, Vec<f32>) {
    let n = size;
    let mut major_veins = vec![0.0; n * n];
    let mut susceptibility = vec![0.0; n * n];
    // What depends on the column alone, once per column (the same numbers as per texel).
    let columns: Vec<[f32; 5]> = (0..n)
        .map(|x| {
            let s = (x as f32 + 0.5) / n as f32;
            let from_mid = (s - 0.5).abs();
            [
                s,
                from_mid,
                (-(from_mid / 0.012).powi(2)).exp(),
                smoothstep(0.02, 0.06, from_mid),
                smoothstep(0.25, 1.0, 2.0 * from_mid),
            ]
        })
        .collect();
    for y in 0..n {
        let along = 1.0 - (y as f32 + 0.5) / n as f32; // 0 at the base, 1 at the tip
        let tip_margin = 0.6 * along.powi(4);
        for (x, &[s, from_mid, midrib, off_midrib, side_margin]) in columns.iter().enumerate() {
            let i = y * n + x;
            let w = along - 0.8 * from_mid;
            let count = 9.0;
            let d = ((w * count).fract() - 0.5).abs() / count;
            let secondary = (-(d / 0.005).powi(2)).exp() * off_midrib;
            major_veins[i] = (midrib + 0.8 * secondary).min(1.0);
            let margin = side_margin.max(tip_margin);
            let veins = major_veins[i].max(0.6 * fine_veins[i]);
            // Blotches: smooth, larger than a synthesis patch, seeded with the leaf.
            let blotch = venation::periodic_noise(s, along, seed ^ 0xb107, 5);
            susceptibility[i] =
                (0.55 * margin + 0.3 * (1.0 - veins) + 0.5 * (blotch - 0.5)).clamp(0.0, 1.0);
        }
    }
    (major_veins, susceptibility)
}

/// Linear RGB on the pigment path at progress p in [0, 3], between yellowing and reddening.
pub fn pigment_colour(p: f32, autumn_red: f32) -> [f32; 3] {
    let x = (p.clamp(0.0, 3.0) * 10.0).min(29.999);
    // x ≥ 0 (or NaN, which both send to 0): truncation is the floor, without the library
    // call `f32::floor` is on the baseline x86-64 target.
    let k = x as usize;
    let f = x - k as f32;
    let (yellow, red) = (&pigment_table::YELLOW_PATH, &pigment_table::RED_PATH);
    // Per channel, written out rather than `[0, 1, 2].map`, which the compiler left as a call
    // per texel (the same arithmetic).
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let y = yellow[k][c] + (yellow[k + 1][c] - yellow[k][c]) * f;
        let r = red[k][c] + (red[k + 1][c] - red[k][c]) * f;
        *o = y + (r - y) * autumn_red;
    }
    out
}

/// The texture of one stage. Texels further along (the margin, between veins) age first: the
/// local progress moves ahead of the stage's by up to ±0.5 while the leaf turns.
pub fn stage_texture(structure: &LeafStructure, stage: Stage, leaves: &Leaves) -> RgbImage {
    let n = structure.size;
    let red = leaves.seasons.autumn_red as f32;
    // The species' own green tints the pigment colours while the leaf is green.
    let summer = pigment_colour(1.0, red);
    let table = leaves.color.lamina.linear();
    let tint: [f32; 3] = [0, 1, 2].map(|c| (table[c] / summer[c].max(1e-4)).clamp(0.5, 2.0));
    let vein = leaves.color.vein.linear();
    let turning = smoothstep(1.0, 1.6, stage.progress);
    let lamina = |p: f32| {
        let green = 1.0 - smoothstep(1.0, 2.0, p);
        let mut c = pigment_colour(p, red);
        for k in 0..3 {
            c[k] *= 1.0 + (tint[k] - 1.0) * green;
        }
        (green, c)
    };
    // Before the leaf turns every texel's progress is the stage's own (p + 0·(s − ½) = p
    // exactly), so its lamina colour is one, computed once.
    let uniform = (turning == 0.0).then(|| lamina(stage.progress));
    let lookup = srgb_lookup();
    let srgb = |c: f32| linear_to_srgb_in(lookup, c);
    RgbImage::from_fn(n as u32, n as u32, |x, y| {
        let i = y as usize * n + x as usize;
        let (green, mut c) = uniform.unwrap_or_else(|| {
            lamina(stage.progress + turning * (structure.susceptibility[i] - 0.5))
        });
        // Veins are paler than the lamina; major ones take the table's vein colour while green.
        let fine = 0.25 * structure.fine_veins[i];
        let major = structure.major_veins[i];
        for k in 0..3 {
            let vein_c = vein[k] * green + c[k] * 1.3 * (1.0 - green);
            c[k] = (c[k] * (1.0 + fine)) * (1.0 - 0.7 * major) + vein_c * 0.7 * major;
            c[k] *= 1.0 + 0.16 * (structure.mottle[i] - 0.5);
        }
        Rgb([srgb(c[0]), srgb(c[1]), srgb(c[2])])
    })
}

/// The relief of the veins, `structure.size`² in about [0, 1]: the midrib and secondary veins
/// stand out most, the fine network less, as on a real blade. It reads the structure that
/// colours every stage, so the ridges sit under the painted veins in every season.
pub fn relief_height(structure: &LeafStructure) -> Vec<f32> {
    structure
        .major_veins
        .iter()
        .zip(&structure.fine_veins)
        .map(|(major, fine)| major + FINE_VEIN_RELIEF * fine)
        .collect()
}

/// Height of the fine vein network relative to the major veins in the relief.
const FINE_VEIN_RELIEF: f32 = 0.35;

/// The sRGB byte of a linear value in [0, 1] (clamped), by the formula: the reference that
/// [`linear_to_srgb_in`] reproduces exactly.
fn linear_to_srgb_formula(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// Buckets of the lookup in [`linear_to_srgb_in`]: the formula's steepest slope (12.92·255 per
/// unit) crosses at most one byte boundary per 1/4096.
const SRGB_BUCKETS: usize = 4096;

/// The lookup tables of [`linear_to_srgb_in`]: the byte at each bucket's low end, and for each
/// byte v the smallest linear value whose byte is at least v.
struct SrgbLookup {
    base: Vec<u8>,
    thresholds: [f32; 257],
}

fn srgb_lookup() -> &'static SrgbLookup {
    static LOOKUP: std::sync::OnceLock<SrgbLookup> = std::sync::OnceLock::new();
    LOOKUP.get_or_init(|| {
        let base = (0..=SRGB_BUCKETS)
            .map(|j| linear_to_srgb_formula(j as f32 / SRGB_BUCKETS as f32))
            .collect();
        let mut thresholds = [f32::INFINITY; 257];
        thresholds[0] = f32::NEG_INFINITY;
        for (v, t) in thresholds.iter_mut().enumerate().take(256).skip(1) {
            // Bisection on the bit patterns of [0, 1], in which order the formula rises.
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            if linear_to_srgb_formula(1.0) < v as u8 {
                continue;
            }
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if linear_to_srgb_formula(f32::from_bits(mid)) >= v as u8 {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *t = f32::from_bits(lo);
        }
        SrgbLookup { base, thresholds }
    })
}

/// The sRGB byte of a linear value (clamped to [0, 1]): the same byte as the formula
/// (`linear_to_srgb_formula`; tested over every 97th float of [0, 1] and both sides of every
/// step) from a bucket table and at most a comparison or two, instead of a `powf` per channel.
/// `lookup` is [`srgb_lookup`]'s, fetched once per texture rather than once per channel.
#[inline]
fn linear_to_srgb_in(lookup: &SrgbLookup, c: f32) -> u8 {
    if c.is_nan() || c <= 0.0 {
        return linear_to_srgb_formula(c);
    }
    let j = ((c.min(1.0) * SRGB_BUCKETS as f32) as usize).min(SRGB_BUCKETS);
    let mut v = lookup.base[j] as usize;
    while v < 255 && c >= lookup.thresholds[v + 1] {
        v += 1;
    }
    v as u8
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_srgb_lookup_gives_the_formulas_byte() {
        let mut checked = 0usize;
        // Every 97th float of [0, 1], and a few outside it.
        let mut bits = 0u32;
        while bits <= 1.0f32.to_bits() {
            let c = f32::from_bits(bits);
            assert_eq!(
                linear_to_srgb_in(srgb_lookup(), c),
                linear_to_srgb_formula(c),
                "{c}"
            );
            checked += 1;
            bits += 97;
        }
        // Both sides of every step, where a lookup would go wrong first.
        for t in &srgb_lookup().thresholds[1..256] {
            if t.is_finite() {
                for c in [
                    f32::from_bits(t.to_bits() - 1),
                    *t,
                    f32::from_bits(t.to_bits() + 1),
                ] {
                    assert_eq!(
                        linear_to_srgb_in(srgb_lookup(), c),
                        linear_to_srgb_formula(c),
                        "{c}"
                    );
                    checked += 1;
                }
            }
        }
        for c in [-1.0, -0.0, 1.0, 1.5, f32::INFINITY, f32::NAN] {
            assert_eq!(
                linear_to_srgb_in(srgb_lookup(), c),
                linear_to_srgb_formula(c),
                "{c}"
            );
            checked += 1;
        }
        assert!(checked > 10_000_000, "{checked}");
    }
}
