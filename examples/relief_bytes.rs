//! What the leaves' vein relief (a tangent-space normal map, core glTF `normalTexture`) costs
//! per plant, stored other ways: JPEG at the writer's quality 85 (today) and lower, PNG, and at
//! 128² (the writer's Lanczos-3 halving of the 256² map, what `--texture-size 128` does to it).
//! Each is decoded and compared with the 256² map before encoding by the angle between the
//! normals it gives (the relief a renderer lights): mean and 99.9th percentile, degrees; a
//! 128² map is compared at 256² (bilinear, as a renderer magnifies it).
//! `cargo run --release --example relief_bytes`.
use florigen::leaves::{self, HALF_SIZE};
use florigen::relief::{self, NORMAL_MAP_SIZE};
use image::RgbImage;

const SPECIES: [&str; 5] = ["gardenia", "lily", "lotus", "orchid", "tulip"];

fn jpeg(image: &RgbImage, quality: u8) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(
            &mut bytes, quality,
        ))
        .unwrap();
    bytes
}

fn png(image: &RgbImage) -> Vec<u8> {
    let mut bytes = Vec::new();
    image
        .write_with_encoder(image::codecs::png::PngEncoder::new(&mut bytes))
        .unwrap();
    bytes
}

/// Mean and 99.9th percentile of the angle between the normals of two maps, degrees.
fn angles(reference: &RgbImage, other: &RgbImage) -> (f64, f64) {
    let mut a: Vec<f64> = reference
        .pixels()
        .zip(other.pixels())
        .map(|(p, q)| {
            let (n, m) = (relief::decode(*p), relief::decode(*q));
            (n.dot(m).clamp(-1.0, 1.0) as f64).acos().to_degrees()
        })
        .collect();
    a.sort_by(f64::total_cmp);
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    (mean, a[a.len() * 999 / 1000])
}

fn main() {
    println!("species   | JPEG q85 (today) | JPEG q75 | JPEG q60 | PNG | 128² JPEG q85");
    for name in SPECIES {
        let table =
            florigen::species::load(std::path::Path::new(&format!("species/{name}.json"))).unwrap();
        let Some(optics) = table.leaves.optics.as_ref().filter(|o| o.vein_relief > 0.0) else {
            println!("{name:9} | no relief");
            continue;
        };
        let structure = leaves::structure(table.seed, HALF_SIZE);
        let map = relief::normal_map(
            &leaves::relief_height(&structure),
            NORMAL_MAP_SIZE,
            optics.vein_relief as f32,
        );
        let mut cells = Vec::new();
        for quality in [85, 75, 60] {
            let bytes = jpeg(&map, quality);
            let decoded = image::load_from_memory(&bytes).unwrap().to_rgb8();
            let (mean, p999) = angles(&map, &decoded);
            cells.push(format!("{} B {mean:.2}°/{p999:.1}°", bytes.len()));
        }
        cells.push(format!("{} B 0°", png(&map).len()));
        let half = NORMAL_MAP_SIZE as u32 / 2;
        let small = florigen::resample::lanczos3_resize(&map, half, half);
        let bytes = jpeg(&small, 85);
        let decoded = image::load_from_memory(&bytes).unwrap().to_rgb8();
        let size = NORMAL_MAP_SIZE as u32;
        let magnified =
            image::imageops::resize(&decoded, size, size, image::imageops::FilterType::Triangle);
        let (mean, p999) = angles(&map, &magnified);
        cells.push(format!("{} B {mean:.2}°/{p999:.1}°", bytes.len()));
        println!("{name:9} | {}", cells.join(" | "));
    }
}
