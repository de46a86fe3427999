//! `--compress`: EXT_meshopt_compression, KHR_mesh_quantization and EXT_texture_webp, declared
//! used and required (the default file requires none); validator clean; three.js (with its MeshoptDecoder) loads it and plays
//! the same motion as the default file within 1 mm.

mod common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The motion of the compressed file may differ from the default file's by at most this, m.
const MOTION_TOLERANCE_M: f64 = 1e-3;
/// Two plants: the smallest and the one with the most animation.
const COMPRESSED: [&str; 2] = ["tulip", "lotus"];

/// Builds `species` into `dir`, with `--compress` or without.
fn build(dir: &Path, species: &[&str], compress: bool) {
    let mut cmd = florigen();
    cmd.arg("build").args(species).arg("-o").arg(dir);
    if compress {
        cmd.arg("--compress");
    }
    run_ok(&mut cmd);
}

fn json_of(file: &Path) -> Value {
    let bytes = std::fs::read(file).unwrap();
    let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
    serde_json::from_slice(&glb.json).unwrap()
}

fn three(files: &[PathBuf]) -> Vec<Value> {
    node_results("three_check.mjs", "three.js", files)
}

/// Largest distance between the sampled node points of two three.js results, m, and how many
/// points were compared.
fn largest_difference(a: &Value, b: &Value) -> (f64, usize) {
    let (mut worst, mut compared) = (0f64, 0);
    let clips_b = b["clips"].as_array().unwrap();
    for clip in a["clips"].as_array().unwrap() {
        let other = clips_b
            .iter()
            .find(|c| c["name"] == clip["name"])
            .unwrap_or_else(|| panic!("clip {} missing", clip["name"]));
        let samples = clip["points"].as_array().unwrap();
        let other_samples = other["points"].as_array().unwrap();
        assert_eq!(samples.len(), other_samples.len());
        for (pa, pb) in samples.iter().zip(other_samples) {
            for (name, p) in pa.as_object().unwrap() {
                let q = &pb[name.as_str()];
                for point in 0..2 {
                    let d: f64 = (0..3)
                        .map(|k| {
                            let i = point * 3 + k;
                            (p[i].as_f64().unwrap() - q[i].as_f64().unwrap()).powi(2)
                        })
                        .sum::<f64>()
                        .sqrt();
                    worst = worst.max(d);
                    compared += 1;
                }
            }
        }
    }
    (worst, compared)
}

#[test]
fn compressed_files_declare_their_extensions_pass_the_validator_and_play_the_same_motion() {
    let (plain, packed) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    build(plain.path(), &COMPRESSED, false);
    build(packed.path(), &COMPRESSED, true);
    let files = |dir: &Path| -> Vec<PathBuf> {
        COMPRESSED
            .iter()
            .map(|s| dir.join(format!("{s}.glb")))
            .collect()
    };
    let (plain_files, packed_files) = (files(plain.path()), files(packed.path()));

    for (a, b) in plain_files.iter().zip(&packed_files) {
        let (size_a, size_b) = (
            std::fs::metadata(a).unwrap().len(),
            std::fs::metadata(b).unwrap().len(),
        );
        assert!(
            size_b * 3 <= size_a * 2,
            "{}: compressed {size_b} B vs default {size_a} B",
            b.display()
        );
        let root = json_of(b);
        let expected = [
            "EXT_meshopt_compression",
            "EXT_texture_webp",
            "KHR_mesh_quantization",
        ];
        assert_eq!(
            root["extensionsRequired"],
            serde_json::json!(expected),
            "{}",
            b.display()
        );
        // Used: the default file's (material extensions, never required) and these three.
        let default = json_of(a);
        assert_eq!(
            default.get("extensionsRequired"),
            None,
            "the default needs none"
        );
        let mut used: Vec<String> = default["extensionsUsed"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|e| e.as_str().unwrap().to_string())
            .chain(expected.iter().map(|e| e.to_string()))
            .collect();
        used.sort();
        assert_eq!(
            root["extensionsUsed"],
            serde_json::json!(used),
            "{}",
            b.display()
        );
        let webp_images = root["images"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|i| i["mimeType"] == "image/webp")
            .count();
        assert!(webp_images >= 5, "{webp_images} WebP images");
    }

    assert_validator_clean(&packed_files);

    let results = three(&[plain_files.clone(), packed_files.clone()].concat());
    let (plain_results, packed_results) = results.split_at(COMPRESSED.len());
    for ((name, a), b) in COMPRESSED.iter().zip(plain_results).zip(packed_results) {
        for r in [a, b] {
            assert_eq!(r["errors"], Value::Array(vec![]), "{name}: {}", r["errors"]);
            assert_eq!(r["webgl"], 0, "{name}: WebGL error");
        }
        let (worst, compared) = largest_difference(a, b);
        // Six clips, nine samples, two points per node, 30-odd nodes.
        assert!(compared > 6 * 9 * 2 * 20, "{name}: {compared} points");
        assert!(
            worst <= MOTION_TOLERANCE_M,
            "{name}: compressed motion differs by {:.3} mm",
            worst * 1e3
        );
        eprintln!(
            "{name}: largest difference {:.4} mm over {compared} points",
            worst * 1e3
        );
    }
}

/// glTF-Transform's CLI, pinned in tools/gltf-transform (installed by scripts/setup.sh).
fn gltf_transform() -> PathBuf {
    repo().join("tools/gltf-transform/node_modules/@gltf-transform/cli/bin/cli.js")
}

#[test]
fn every_compressed_plant_is_no_larger_than_gltf_transform_optimize_of_its_default_file() {
    let cli = gltf_transform();
    assert!(
        cli.exists(),
        "{} missing: run scripts/setup.sh",
        cli.display()
    );
    let (plain, packed, theirs) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    build(plain.path(), SPECIES.names(), false);
    build(packed.path(), SPECIES.names(), true);
    for name in SPECIES {
        let file = format!("{name}.glb");
        let reference = theirs.path().join(&file);
        let out = Command::new("node")
            .arg(&cli)
            .arg("optimize")
            .arg(plain.path().join(&file))
            .arg(&reference)
            .args(["--compress", "meshopt", "--texture-compress", "webp"])
            .output()
            .expect("run node");
        assert_success(&out, format!("gltf-transform on {name}"));
        let size = |p: PathBuf| std::fs::metadata(p).unwrap().len();
        let (ours, reference) = (size(packed.path().join(&file)), size(reference));
        eprintln!(
            "{name}: --compress {ours} B, glTF-Transform optimize {reference} B ({:.3}x)",
            ours as f64 / reference as f64
        );
        assert!(
            ours <= reference,
            "{name}: --compress {ours} B is larger than glTF-Transform's {reference} B"
        );
    }
}
