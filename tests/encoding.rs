//! How the default files store their data: images in the format their content needs (and
//! labelled with it), rotations as normalized 16-bit integers that read back within their
//! rounding, and a size budget for the images.

mod common;
use common::*;
use florigen::build::{self, BuildConfig};
use florigen::gltf_reader::{self, Path_};

/// Images of one plant, KiB: under half of the 400 KB a whole plant may take (issue 13).
const IMAGE_BUDGET_KIB: f64 = 200.0;

fn magic_mime(bytes: &[u8]) -> &'static str {
    match bytes {
        [0x89, b'P', b'N', b'G', ..] => "image/png",
        [0xff, 0xd8, 0xff, ..] => "image/jpeg",
        [b'R', b'I', b'F', b'F', _, _, _, _, b'W', b'E', b'B', b'P', ..] => "image/webp",
        _ => "unknown",
    }
}

#[test]
fn every_image_is_labelled_with_its_format_and_the_laminas_are_jpeg_within_budget() {
    let (mut checked, mut laminas) = (0, 0);
    for name in SPECIES {
        let bytes = std::fs::read(glb(name)).unwrap();
        let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
        let root: serde_json::Value = serde_json::from_slice(&glb.json).unwrap();
        let bin = glb.bin.unwrap();
        let mut image_bytes = 0;
        for image in root["images"].as_array().unwrap() {
            let view = &root["bufferViews"][image["bufferView"].as_u64().unwrap() as usize];
            let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
            let length = view["byteLength"].as_u64().unwrap() as usize;
            let data = &bin[offset..offset + length];
            let label = image["name"].as_str().unwrap();
            assert_eq!(
                image["mimeType"].as_str().unwrap(),
                magic_mime(data),
                "{name}: image {label}"
            );
            // Resource names carry the species: `<species>.leaf.<stage>`.
            let organ = label.strip_prefix(&format!("{name}.")).unwrap_or(label);
            if organ.starts_with("leaf.") {
                assert_eq!(magic_mime(data), "image/jpeg", "{name}: {label}");
                laminas += 1;
            }
            image_bytes += length;
            checked += 1;
        }
        let kib = image_bytes as f64 / 1024.0;
        assert!(kib <= IMAGE_BUDGET_KIB, "{name}: images {kib:.0} KiB");
    }
    // Stem + four leaf stages + one per whorl: at least 7 per species.
    assert!(checked >= 7 * SPECIES.len(), "{checked} images checked");
    // Four season stages (and the vein relief) per species.
    assert!(
        laminas >= 4 * SPECIES.len(),
        "{laminas} leaf images checked"
    );
}

#[test]
fn rotations_read_back_within_the_16_bit_rounding_and_translations_exactly() {
    let config = BuildConfig::default();
    let table = florigen::species::load(&table_path("tulip")).unwrap();
    let (scene, _, _) = build::plant_scene("tulip", &table, &config).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tulip.glb");
    std::fs::write(&path, florigen::gltf_writer::to_glb(&scene).unwrap()).unwrap();
    let asset = gltf_reader::load(&path).unwrap();
    let (mut rotations, mut translations) = (0, 0);
    let mut worst_rotation = 0f32;
    for (clip, read) in scene.clips.iter().zip(&asset.clips) {
        assert_eq!(clip.name, read.name);
        for (track, channel) in clip.tracks.iter().zip(&read.channels) {
            match &track.values {
                florigen::animation::TrackValues::Rotation(v) => {
                    assert_eq!(channel.path, Path_::Rotation);
                    let written = v.iter().flat_map(|q| q.normalize().to_array());
                    for (a, b) in written.zip(&channel.values) {
                        worst_rotation = worst_rotation.max((a - b).abs());
                    }
                    rotations += 1;
                }
                florigen::animation::TrackValues::Translation(v) => {
                    let written: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
                    assert_eq!(written, channel.values);
                    translations += 1;
                }
                _ => {}
            }
        }
    }
    assert!(
        rotations >= 18 && translations >= 18,
        "{rotations} {translations}"
    );
    // Half a step of a normalized i16 (1/32767) for the rounding, plus at most one step by which
    // the writer nudges a component to bring the length closer to 1, with float slack.
    assert!(worst_rotation <= 1.5 / 32767.0 + 1e-7, "{worst_rotation}");
}

#[test]
fn a_smaller_texture_size_downsamples_every_larger_image() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        florigen()
            .args(["build", "tulip", "--texture-size", "128", "-o"])
            .arg(dir.path()),
    );
    let asset = gltf_reader::load(&dir.path().join("tulip.glb")).unwrap();
    assert!(asset.images.len() >= 7);
    for image in &asset.images {
        assert_eq!((image.width(), image.height()), (128, 128));
    }
}

#[test]
fn the_laminas_are_synthesised_at_the_size_stored_and_in_full_at_512() {
    // By default the leaf stages are made at 256², the size stored; `--texture-size 512`
    // stores the full synthesis, the petals and stem staying at their 256².
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        florigen()
            .args(["build", "tulip", "--texture-size", "512", "-o"])
            .arg(dir.path()),
    );
    let full = gltf_reader::load(&dir.path().join("tulip.glb")).unwrap();
    let table = florigen::species::load(&table_path("tulip")).unwrap();
    let structure = florigen::leaves::structure(table.seed, florigen::leaves::FULL_SIZE);
    let leaf = |asset: &gltf_reader::Asset, stage: &str| {
        let name = format!("tulip.leaf.{stage}");
        let i = asset
            .image_names
            .iter()
            .position(|n| *n == name)
            .unwrap_or_else(|| panic!("{name}"));
        image::DynamicImage::ImageRgba8(asset.images[i].clone()).to_rgb8()
    };
    let spring = leaf(&full, "spring");
    assert_eq!((spring.width(), spring.height()), (512, 512));
    // The stored image is the full synthesis (JPEG at the default quality: close, not exact).
    let made =
        florigen::leaves::stage_texture(&structure, florigen::leaves::STAGES[0], &table.leaves);
    let mean_error = spring
        .as_raw()
        .iter()
        .zip(made.as_raw())
        .map(|(&a, &b)| a.abs_diff(b) as f64)
        .sum::<f64>()
        / made.as_raw().len() as f64;
    assert!(mean_error < 2.0, "mean error {mean_error:.2} of 255");
    run_ok(florigen().args(["build", "tulip", "-o"]).arg(dir.path()));
    let default = gltf_reader::load(&dir.path().join("tulip.glb")).unwrap();
    let spring = leaf(&default, "spring");
    assert_eq!((spring.width(), spring.height()), (256, 256));
}

#[test]
fn a_tables_texture_size_sets_its_images_and_the_command_line_overrides_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(table_path("tulip")).unwrap()).unwrap();
    table["texture_size"] = serde_json::json!(64);
    let path = dir.path().join("tulip.json");
    std::fs::write(&path, table.to_string()).unwrap();
    let sizes = |args: &[&str]| {
        run_ok(
            florigen()
                .arg("build")
                .arg(&path)
                .args(args)
                .arg("-o")
                .arg(dir.path()),
        );
        let asset = gltf_reader::load(&dir.path().join("tulip.glb")).unwrap();
        assert!(asset.images.len() >= 7);
        let mut sizes: Vec<_> = asset
            .images
            .iter()
            .map(|i| (i.width(), i.height()))
            .collect();
        sizes.dedup();
        sizes
    };
    assert_eq!(sizes(&[]), [(64, 64)], "the table's size");
    assert_eq!(
        sizes(&["--texture-size", "128"]),
        [(128, 128)],
        "the command line's"
    );
}
