//! Renders the pictures in the README from the built files in out/ (run `florigen build` first):
//! `cargo run --release --example readme_images`. Writes docs/*.png.
use florigen::gltf_reader;
use florigen::preview::{contact_sheet, render, view_points, Camera, PreviewOptions};
use image::RgbImage;
use std::path::Path;

const SPECIES: [&str; 5] = ["tulip", "lily", "gardenia", "lotus", "orchid"];

/// Camera azimuth of each whole-plant picture, degrees from +Z (the orchid's flowers face +Z).
const PLANT_AZIMUTH_DEG: [f32; 5] = [25.0, 25.0, 25.0, 25.0, 25.0];

/// When each whole-plant picture is taken in `lifecycle`, as a fraction of the bloom clip's
/// length: at its end every flower that opens is open and the leaves are mature; the gardenia a
/// little earlier, its three flowers at three stages (open, opening, bud).
const PLANT_TIME_OF_BLOOM: [f32; 5] = [1.0, 1.0, 0.65, 1.0, 1.0];

/// The species whose table stands the plant in water (`"ground": "water"`): the pond surface is
/// drawn at y = 0.
const STANDS_IN_WATER: [&str; 1] = ["lotus"];

fn main() {
    std::fs::create_dir_all("docs").unwrap();
    let tile = PreviewOptions {
        width: 300,
        height: 420,
        supersample: 3,
        face_flower: false,
        ..Default::default()
    };
    let mut plants = RgbImage::new(tile.width * 5, tile.height);
    for (k, name) in SPECIES.iter().enumerate() {
        let asset = gltf_reader::load(Path::new(&format!("out/{name}.glb"))).unwrap();
        let bloom = asset.clip("bloom").unwrap();
        // The whole plant as it stands in `lifecycle` (in `bloom` the leaves keep their young
        // default pose).
        let lifecycle = asset.clip("lifecycle").unwrap();
        let t = bloom.duration() * PLANT_TIME_OF_BLOOM[k];
        let whole = |opts: &PreviewOptions| {
            let points = view_points(&asset, Some(lifecycle), &[t], None);
            render(
                &asset,
                Some(lifecycle),
                t,
                &Camera::fitting(&points, opts),
                opts,
            )
        };
        let opts = PreviewOptions {
            azimuth_deg: PLANT_AZIMUTH_DEG[k],
            water: STANDS_IN_WATER.contains(name),
            ..tile
        };
        image::imageops::replace(
            &mut plants,
            &whole(&opts),
            (k as u32 * tile.width) as i64,
            0,
        );
        let single = PreviewOptions {
            width: 480,
            height: 600,
            ..opts
        };
        whole(&single)
            .save(format!("docs/plant-{name}.png"))
            .unwrap();
        let strip = PreviewOptions {
            width: 200,
            height: 200,
            supersample: 3,
            ..Default::default()
        };
        // One flower's opening: the only one, or of several the first to open.
        let flower = asset.node("flower").or_else(|| asset.node("flower.0"));
        contact_sheet(&asset, asset.clip("bloom"), 6, 6, flower, &strip)
            .save(format!("docs/bloom-{name}.png"))
            .unwrap();
    }
    plants.save("docs/plants.png").unwrap();
    let strip = PreviewOptions {
        width: 200,
        height: 200,
        supersample: 3,
        ..Default::default()
    };
    for (name, clip) in [
        ("tulip", "fall_breeze"),
        ("lotus", "fall_calm"),
        ("orchid", "fall_strong"),
    ] {
        let asset = gltf_reader::load(Path::new(&format!("out/{name}.glb"))).unwrap();
        // The lotus's tepals fall on its pond and float.
        let sheet = PreviewOptions {
            water: STANDS_IN_WATER.contains(&name),
            ..strip
        };
        contact_sheet(&asset, asset.clip(clip), 6, 6, None, &sheet)
            .save(format!("docs/{clip}-{name}.png"))
            .unwrap();
    }
    // Season strips of the synthesised leaf textures, and each species' exemplar.
    std::fs::create_dir_all("textures").unwrap();
    for name in SPECIES {
        let table = florigen::species::load(Path::new(&format!("species/{name}.json"))).unwrap();
        let structure = florigen::leaves::structure(table.seed, florigen::leaves::HALF_SIZE);
        let tile = 192u32;
        let mut strip = RgbImage::new(tile * 4, tile);
        for (k, stage) in florigen::leaves::STAGES.iter().enumerate() {
            let img = florigen::leaves::stage_texture(&structure, *stage, &table.leaves);
            let small =
                image::imageops::resize(&img, tile, tile, image::imageops::FilterType::Triangle);
            image::imageops::replace(&mut strip, &small, (k as u32 * tile) as i64, 0);
        }
        strip.save(format!("docs/leaf-seasons-{name}.png")).unwrap();
        let e = florigen::leaves::venation::grow(table.seed);
        let exemplar = image::GrayImage::from_fn(e.size as u32, e.size as u32, |x, y| {
            let i = y as usize * e.size + x as usize;
            image::Luma([
                (255.0 * (0.55 + 0.35 * e.mottle[i] - 0.45 * e.veins[i]).clamp(0.0, 1.0)) as u8,
            ])
        });
        exemplar
            .save(format!("textures/{name}-leaf-exemplar.png"))
            .unwrap();
    }
    let asset = gltf_reader::load(Path::new("out/lotus.glb")).unwrap();
    contact_sheet(&asset, asset.clip("seasons"), 6, 6, None, &strip)
        .save("docs/seasons-lotus.png")
        .unwrap();
    let asset = gltf_reader::load(Path::new("out/tulip.glb")).unwrap();
    contact_sheet(&asset, asset.clip("seasons"), 6, 6, None, &strip)
        .save("docs/seasons-tulip.png")
        .unwrap();
    println!("wrote docs/*.png and textures/*-leaf-exemplar.png");
}
