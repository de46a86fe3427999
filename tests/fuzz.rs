//! Property tests (issue 15): random valid tables within the schema's ranges build a
//! validator-clean file with no NaN or are refused naming a field; mutated bytes of a good
//! `.glb` never make the reader, `inspect` or the preview renderer panic, hang or run away with
//! memory. Case counts are modest and the tessellation coarse so this runs in well under a
//! minute; proptest's seed is fixed (the default deterministic runner), so a failure repeats.

mod common;
use common::*;
use florigen::build::{self, BuildConfig, BuildError};
use florigen::geometry::bezier::Resolution;
use florigen::gltf_reader;
use florigen::species::TableSource;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::{json, Value};
use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

const COARSE: Resolution = Resolution { nu: 4, nv: 2 };
/// Random tables built (each a full pipeline run, about a second at this tessellation).
const TABLES: u32 = 24;
/// Mutated files read (a few milliseconds each).
const MUTATIONS: u32 = 500;

fn tulip() -> Value {
    serde_json::from_str(&std::fs::read_to_string(table_path("tulip")).unwrap()).unwrap()
}

/// A runner with a fixed seed, so every run tries the same cases.
fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
}

/// A blade shape anywhere in the schema's ranges.
fn lamina() -> impl Strategy<Value = Value> {
    (
        (0.001f64..0.3, 0.001f64..0.2, 0.35f64..0.65, 0.0f64..1.0),
        (0.0f64..0.9, 0.0f64..89.0, -30.0f64..180.0),
        (-180.0f64..180.0, 0.0f64..0.9),
    )
        .prop_map(
            |((length, width, widest, cup), (groove, fold, tilt), (curl, curl_from))| {
                json!({
                    "length_m": length, "width_m": width, "widest_at": widest,
                    "cup_m": cup * length * 0.5, "groove": groove, "fold_deg": fold,
                    "tilt_deg": tilt, "curl_deg": curl, "curl_from": curl_from
                })
            },
        )
}

/// Up to three leaves, each drawn with its blade's place on the stem: a random blade of any
/// stance kept at the table's own heights would be judged mostly on where the tulip puts its
/// basal leaves (4 mm above the soil, where almost any drooping or long blade buries itself),
/// not on the shape. Heights run over the stem's lower 60 % (0–0.3 m of 0.5 m), from the soil
/// itself, so the burying refusal stays among the outcomes.
fn leaf_items() -> impl Strategy<Value = Value> {
    prop::collection::vec((0.0f64..0.3, 0.0f64..360.0, 0.3f64..1.2), 0..4).prop_map(|items| {
        let items: Vec<Value> = items
            .into_iter()
            .map(|(height, azimuth, scale)| {
                json!({"attach_height_m": height, "azimuth_deg": azimuth, "scale": scale})
            })
            .collect();
        json!(items)
    })
}

/// The tulip with its shapes, counts, timing and mass drawn at random within the ranges.
fn table() -> impl Strategy<Value = Value> {
    (
        (lamina(), lamina(), lamina(), lamina(), lamina()),
        (1u32..8, leaf_items(), 0.005f64..0.5, any::<u64>()),
        (0.0f64..5.0, 0.01f64..5.0, 0.01f64..5.0, 0.0f64..1.0),
    )
        .prop_map(
            |((bud, opening, bloom, young, mature), (count, leaves, sigma, seed), times)| {
                let mut t = tulip();
                let w = &mut t["flower"]["whorls"][0];
                w["count"] = json!(count);
                w.as_object_mut().unwrap().remove("angles_deg");
                w["shapes"] = json!({"bud": bud, "opening": opening, "bloom": bloom});
                t["flower"]["petal_areal_density_kg_m2"] = json!(sigma);
                t["seed"] = json!(seed);
                let (bud_s, open_gap, bloom_gap, lag) = times;
                t["flower"]["bloom"] = json!({
                    "bud_s": bud_s, "opening_s": bud_s + open_gap,
                    "bloom_s": bud_s + open_gap + bloom_gap, "whorl_lag_s": lag
                });
                t["leaves"]["young"] = young;
                t["leaves"]["mature"] = mature;
                t["leaves"]["items"] = leaves;
                t
            },
        )
}

#[test]
fn random_valid_tables_build_clean_files_or_are_refused_naming_a_field() {
    let dir = tempfile::tempdir().unwrap();
    let outputs: RefCell<Vec<PathBuf>> = RefCell::default();
    let (built, refused) = (Cell::new(0), Cell::new(0));
    let mut runner = runner(TABLES);
    runner
        .run(&table(), |t| {
            let k = built.get() + refused.get();
            let path = dir.path().join(format!("random{k}.json"));
            std::fs::write(&path, t.to_string()).unwrap();
            let config = BuildConfig {
                inputs: vec![path.display().to_string()],
                out_dir: dir.path().join("out"),
                resolution: COARSE,
                ..Default::default()
            };
            match build::build_one(&TableSource::file(&path), &config) {
                Ok(b) => {
                    built.set(built.get() + 1);
                    outputs.borrow_mut().push(b.output);
                }
                Err(BuildError::Table(e)) => {
                    eprintln!("refused: {e}");
                    refused.set(refused.get() + 1);
                    for p in e.problems() {
                        prop_assert!(!p.path.is_empty(), "{e}");
                    }
                }
                Err(BuildError::Geometry { source, .. }) => {
                    eprintln!("refused: {source}");
                    refused.set(refused.get() + 1);
                    prop_assert!(
                        source.field.starts_with("flower.") || source.field.starts_with("leaves."),
                        "{source}"
                    );
                }
                Err(other) => prop_assert!(false, "neither built nor refused by field: {other}"),
            }
            Ok(())
        })
        .unwrap();
    let (built, refused, outputs) = (built.get(), refused.get(), outputs.into_inner());
    eprintln!("random tables: {built} built, {refused} refused");
    assert_eq!(built + refused, TABLES, "every case checked");
    assert!(
        built >= TABLES / 3,
        "most random valid tables build: {built} of {TABLES}"
    );
    let reports = validate(&outputs);
    assert_eq!(reports.len(), outputs.len());
    for r in &reports {
        assert_eq!((r.errors, r.warnings), (0, 0), "{r:?}");
    }
    // The reader refuses any value that is not finite, so each file reading back means no NaN.
    for o in &outputs {
        gltf_reader::load(o).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// A good file to mutate: the tulip at a coarse tessellation.
fn good_glb() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let table = table_path("tulip");
        let config = BuildConfig {
            out_dir: dir.path().to_path_buf(),
            resolution: COARSE,
            ..Default::default()
        };
        let b = build::build_one(&TableSource::file(&table), &config).unwrap();
        std::fs::read(b.output).unwrap()
    })
}

/// Ways to spoil a file: change digits of the JSON (keeps it parseable, so the numbers that
/// reach the checks are hostile), flip bytes anywhere, or cut it short.
#[derive(Clone, Debug)]
enum Mutation {
    Digits(Vec<(prop::sample::Index, u8)>),
    Bytes(Vec<(prop::sample::Index, u8)>),
    Truncate(prop::sample::Index),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let edits = || prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..12);
    prop_oneof![
        3 => edits().prop_map(Mutation::Digits),
        2 => edits().prop_map(Mutation::Bytes),
        1 => any::<prop::sample::Index>().prop_map(Mutation::Truncate),
    ]
}

fn apply(good: &[u8], m: &Mutation) -> Vec<u8> {
    let mut bytes = good.to_vec();
    match m {
        Mutation::Digits(edits) => {
            let json_end = 20 + u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
            let digits: Vec<usize> = (20..json_end)
                .filter(|&i| good[i].is_ascii_digit())
                .collect();
            for (at, value) in edits {
                bytes[digits[at.index(digits.len())]] = b'0' + value % 10;
            }
        }
        Mutation::Bytes(edits) => {
            for (at, value) in edits {
                let i = at.index(bytes.len());
                bytes[i] = *value;
            }
        }
        Mutation::Truncate(at) => bytes.truncate(at.index(good.len())),
    }
    bytes
}

/// Peak resident memory of this process, bytes (Linux).
fn peak_memory() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches(" kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

#[test]
fn mutated_files_never_panic_hang_or_run_away_with_memory_in_the_readers() {
    use florigen::preview::{clip_bounds, render, Camera, PreviewOptions};
    let good = good_glb();
    let opts = PreviewOptions {
        width: 32,
        height: 32,
        supersample: 1,
        ..Default::default()
    };
    let (read, refused) = (Cell::new(0), Cell::new(0));
    let mut runner = runner(MUTATIONS);
    runner
        .run(&mutation(), |m| {
            let bytes = apply(good, &m);
            let started = Instant::now();
            match gltf_reader::from_bytes(&bytes, Path::new("mutated.glb")) {
                Ok(asset) => {
                    read.set(read.get() + 1);
                    let _ = florigen::inspect::report("mutated.glb", &asset);
                    let _ = florigen::inspect::summary(&asset);
                    let clip = asset.clips.first();
                    let t = clip.map_or(0.0, |c| c.duration() * 0.5);
                    let (min, max) = clip_bounds(&asset, clip, 2, None);
                    let camera = Camera::framing(min, max, &opts);
                    let _ = render(&asset, clip, t, &camera, &opts);
                }
                Err(e) => {
                    refused.set(refused.get() + 1);
                    prop_assert!(e.to_string().starts_with("mutated.glb: "), "{e}");
                }
            }
            let seconds = started.elapsed().as_secs_f64();
            prop_assert!(seconds < 10.0, "{m:?} took {seconds:.1} s");
            Ok(())
        })
        .unwrap();
    let (read, refused) = (read.get(), refused.get());
    eprintln!("mutated files: {read} read, {refused} refused");
    assert_eq!(read + refused, MUTATIONS, "every case checked");
    assert!(read > 0 && refused > 0, "read {read}, refused {refused}");
    let peak = peak_memory();
    assert!(peak < 2 << 30, "peak memory {} MiB", peak >> 20);
}
