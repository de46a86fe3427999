//! Renders the pictures in the README from the built files in out/ (run `florigen build` first):
//! `cargo run --release --example readme_images`. Writes docs/*.png.
use florigen::gltf_reader;
use florigen::preview::{clip_bounds, contact_sheet, render, Camera, PreviewOptions};
use image::RgbImage;
use std::path::Path;

const SPECIES: [&str; 5] = ["tulip", "lily", "gardenia", "lotus", "orchid"];

fn main() {
    std::fs::create_dir_all("docs").unwrap();
    let tile = PreviewOptions { width: 300, height: 420, supersample: 3, ..Default::default() };
    let mut plants = RgbImage::new(tile.width * 5, tile.height);
    for (k, name) in SPECIES.iter().enumerate() {
        let asset = gltf_reader::load(Path::new(&format!("out/{name}.glb"))).unwrap();
        let bloom = asset.clip("bloom").unwrap();
        let (min, max) = clip_bounds(&asset, Some(bloom), 2, None);
        let img = render(&asset, Some(bloom), bloom.duration(), &Camera::framing(min, max, &tile), &tile);
        image::imageops::replace(&mut plants, &img, (k as u32 * tile.width) as i64, 0);
        let strip = PreviewOptions { width: 200, height: 200, supersample: 3, ..Default::default() };
        contact_sheet(&asset, Some(bloom), 6, 6, asset.node("flower"), &strip).save(format!("docs/bloom-{name}.png")).unwrap();
    }
    plants.save("docs/plants.png").unwrap();
    let strip = PreviewOptions { width: 200, height: 200, supersample: 3, ..Default::default() };
    for (name, clip) in [("tulip", "fall_breeze"), ("lotus", "fall_calm"), ("orchid", "fall_strong")] {
        let asset = gltf_reader::load(Path::new(&format!("out/{name}.glb"))).unwrap();
        contact_sheet(&asset, asset.clip(clip), 6, 6, None, &strip).save(format!("docs/{clip}-{name}.png")).unwrap();
    }
    println!("wrote docs/*.png");
}
