//! The leaf laminas synthesised at the stored 256² (a prefiltered exemplar) against the full
//! 512² synthesis downsampled by the writer's Lanczos-3 (what the files stored before): per
//! species and stage the PSNR and the largest per-channel error (and, for scale, those of the
//! old image's JPEG at the writer's quality 85), the same for the vein relief's
//! normal map, the CPU of each way, and 4×-magnified crops (full-then-halved | half-size |
//! difference × 8) into the given folder:
//! `cargo run --release --example leaf_halving -- /tmp/halving`.
use florigen::leaves::{self, FULL_SIZE, HALF_SIZE, STAGES};
use florigen::relief::{self, NORMAL_MAP_SIZE};
use florigen::texture::psnr_and_largest_error;
use image::{imageops, RgbImage};
use std::time::Instant;

const SPECIES: [&str; 5] = ["gardenia", "lily", "lotus", "orchid", "tulip"];
const CROP: u32 = 64;
const ZOOM: u32 = 4;

/// Old | new | |difference| × 8, each a magnified crop at (x, y).
fn crops(old: &RgbImage, new: &RgbImage, x: u32, y: u32) -> RgbImage {
    let diff = RgbImage::from_fn(old.width(), old.height(), |i, j| {
        let (p, q) = (old.get_pixel(i, j), new.get_pixel(i, j));
        image::Rgb([0, 1, 2].map(|c| p[c].abs_diff(q[c]).saturating_mul(8)))
    });
    let mut strip = RgbImage::new(3 * CROP * ZOOM, CROP * ZOOM);
    for (k, img) in [old, new, &diff].into_iter().enumerate() {
        let c = imageops::crop_imm(img, x, y, CROP, CROP).to_image();
        let big = imageops::resize(&c, CROP * ZOOM, CROP * ZOOM, imageops::FilterType::Nearest);
        imageops::replace(&mut strip, &big, (k as u32 * CROP * ZOOM) as i64, 0);
    }
    strip
}

/// CPU time of this thread so far, s (the scheduler's count, as `examples/bench.rs` reads it).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or("/tmp/halving".into()));
    std::fs::create_dir_all(&out).unwrap();
    let stored = NORMAL_MAP_SIZE as u32;
    let (mut full_cpu, mut half_cpu) = (0.0, 0.0);
    for name in SPECIES {
        let table =
            florigen::species::load(std::path::Path::new(&format!("species/{name}.json"))).unwrap();
        let (cpu, wall) = (cpu_seconds(), Instant::now());
        let full = leaves::structure(table.seed, FULL_SIZE);
        let old: Vec<RgbImage> = STAGES
            .iter()
            .map(|s| {
                let image = leaves::stage_texture(&full, *s, &table.leaves);
                florigen::resample::lanczos3_resize(&image, stored, stored)
            })
            .collect();
        let old_height = relief::downsample(&leaves::relief_height(&full), FULL_SIZE, 2);
        let full_s = (cpu_seconds() - cpu, wall.elapsed().as_secs_f64());
        let (cpu, wall) = (cpu_seconds(), Instant::now());
        let half = leaves::structure(table.seed, HALF_SIZE);
        let new: Vec<RgbImage> = STAGES
            .iter()
            .map(|s| leaves::stage_texture(&half, *s, &table.leaves))
            .collect();
        let new_height = leaves::relief_height(&half);
        let half_s = (cpu_seconds() - cpu, wall.elapsed().as_secs_f64());
        full_cpu += full_s.0;
        half_cpu += half_s.0;
        for (k, stage) in STAGES.iter().enumerate() {
            let (psnr, max) = psnr_and_largest_error(&old[k], &new[k]);
            // For scale: what the writer's JPEG (quality 85) keeps of the old image.
            let mut jpeg = Vec::new();
            old[k]
                .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
                    &mut jpeg, 85,
                ))
                .unwrap();
            let decoded = image::load_from_memory(&jpeg).unwrap().to_rgb8();
            let (jpeg_psnr, jpeg_max) = psnr_and_largest_error(&old[k], &decoded);
            println!(
                "{name:9} {:10} PSNR {psnr:5.1} dB, largest error {max:3} (its JPEG q85: {jpeg_psnr:.1} dB, {jpeg_max})",
                stage.name
            );
            crops(&old[k], &new[k], 96, 40)
                .save(out.join(format!("{name}-{}.png", stage.name)))
                .unwrap();
        }
        let relief = table
            .leaves
            .optics
            .as_ref()
            .map_or(0.0, |o| o.vein_relief as f32);
        if relief > 0.0 {
            let a = relief::normal_map(&old_height, NORMAL_MAP_SIZE, relief);
            let b = relief::normal_map(&new_height, NORMAL_MAP_SIZE, relief);
            let (psnr, max) = psnr_and_largest_error(&a, &b);
            println!(
                "{name:9} {:10} PSNR {psnr:5.1} dB, largest error {max:3}",
                "relief"
            );
            crops(&a, &b, 96, 40)
                .save(out.join(format!("{name}-relief.png")))
                .unwrap();
        }
        println!(
            "{name:9} CPU full + Lanczos {:.1} ms, half {:.1} ms (wall {:.1} / {:.1} ms)",
            full_s.0 * 1e3,
            half_s.0 * 1e3,
            full_s.1 * 1e3,
            half_s.1 * 1e3
        );
    }
    println!(
        "all species: CPU full + Lanczos {:.1} ms, half {:.1} ms ({:.2}x)",
        full_cpu * 1e3,
        half_cpu * 1e3,
        full_cpu / half_cpu
    );
}
