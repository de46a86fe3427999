//! Populations (issue #10 item 4): a table may give any number as a range `{"min": a, "max":
//! b}`; `build --variants N` / `--seed S` write individuals drawn from the ranges, each
//! reproducible from its seed, and the default build stays the one typical plant. The table
//! used is tests/data/tulip_population.json (the tulip with sourced ranges, see its notes).

mod common;
use common::*;
use florigen::species::{self, Individual, SpeciesTable, TableProblem};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn population_path() -> PathBuf {
    repo().join("tests/data/tulip_population.json")
}

fn population() -> Value {
    serde_json::from_str(&std::fs::read_to_string(population_path()).unwrap()).unwrap()
}

fn individual(table: &Value, who: Individual) -> Result<SpeciesTable, Vec<TableProblem>> {
    species::parse_individual(&serde_json::to_string(table).unwrap(), who)
}

fn problems_of(table: &Value) -> Vec<TableProblem> {
    individual(table, Individual::Typical).expect_err("table should be rejected")
}

fn has(problems: &[TableProblem], path: &str, fragment: &str) -> bool {
    problems
        .iter()
        .any(|p| p.path == path && p.message.contains(fragment))
}

/// Builds the population table with extra arguments into `out`; panics on failure. Returns
/// what it printed on stderr.
fn build(out: &Path, args: &[&str]) -> String {
    let run = run_ok(
        florigen()
            .arg("build")
            .arg(population_path())
            .args(args)
            .arg("-o")
            .arg(out),
    );
    String::from_utf8_lossy(&run.stderr).into_owned()
}

fn file(dir: &Path, stem: &str) -> Vec<u8> {
    std::fs::read(dir.join(format!("{stem}.glb")))
        .unwrap_or_else(|e| panic!("{stem}.glb in {}: {e}", dir.display()))
}

/// The .glb files in a folder, sorted.
fn glbs(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".glb"))
        .collect();
    names.sort();
    names
}

#[test]
fn n_variants_differ_pass_the_validator_and_are_the_same_bytes_from_their_seed_for_any_jobs() {
    let (one, three, alone) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let stderr = build(one.path(), &["--variants", "3", "--jobs", "1"]);
    assert!(!stderr.contains("note:"), "a table with ranges: {stderr}");
    build(three.path(), &["--variants", "3", "--jobs", "3"]);
    build(alone.path(), &["--seed", "1"]);
    let stems = [
        "tulip_population.v0",
        "tulip_population.v1",
        "tulip_population.v2",
    ];
    let expected: Vec<String> = stems.iter().map(|s| format!("{s}.glb")).collect();
    assert_eq!(
        glbs(one.path()),
        expected,
        "N individuals, the default file not written"
    );
    assert_eq!(glbs(alone.path()), ["tulip_population.v1.glb"]);
    let files: Vec<Vec<u8>> = stems.iter().map(|s| file(one.path(), s)).collect();
    let mut compared = 0;
    for (k, stem) in stems.iter().enumerate() {
        assert!(
            files[k] == file(three.path(), stem),
            "{stem}: --jobs 1 and 3 differ"
        );
        for (j, other) in stems.iter().enumerate().skip(k + 1) {
            assert!(
                files[k] != files[j],
                "{stem} and {other} are the same plant"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 3, "every pair compared");
    assert!(
        files[1] == file(alone.path(), stems[1]),
        "--seed 1 alone rebuilds the second individual of --variants 3"
    );
    let paths: Vec<PathBuf> = expected.iter().map(|n| one.path().join(n)).collect();
    assert_eq!(paths.len(), 3, "one file per individual");
    assert_validator_clean(&paths);
}

#[test]
fn the_default_build_of_a_table_with_ranges_is_one_plant_and_the_same_bytes_run_to_run() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    build(a.path(), &[]);
    build(b.path(), &["--jobs", "1"]);
    assert_eq!(glbs(a.path()), ["tulip_population.glb"]);
    assert!(file(a.path(), "tulip_population") == file(b.path(), "tulip_population"));
    // The root keeps the species' name in the individuals too (the file name says which).
    let (doc, _, _) = gltf::import(a.path().join("tulip_population.glb")).unwrap();
    assert!(doc.nodes().any(|n| n.name() == Some("tulip_population")));
}

#[test]
fn the_typical_plant_takes_every_range_at_its_midpoint() {
    let t = species::load(&population_path()).unwrap_or_else(|e| panic!("{e}"));
    for (i, segment) in t.stem.segments.iter().enumerate() {
        assert!(
            (segment.height_m - 0.1).abs() < 1e-12,
            "segment {i}: {}",
            segment.height_m
        );
    }
    assert!((t.leaves.mature.length_m - 0.3).abs() < 1e-12);
    assert!((t.flower.whorls[1].shapes.bloom.length_m - 0.06).abs() < 1e-12);
    assert_eq!(t.seed, 500_000, "an integer's midpoint");
    assert!((t.leaves.items[2].azimuth_deg - 250.0).abs() < 1e-12);
}

#[test]
fn individuals_differ_in_every_ranged_field_and_stay_within_the_ranges() {
    let table = population();
    let seeds = 0..12u64;
    let plants: Vec<SpeciesTable> = seeds
        .clone()
        .map(|s| individual(&table, Individual::Seeded(s)).unwrap_or_else(|p| panic!("{s}: {p:?}")))
        .collect();
    // Each ranged field: its value per individual, and its range.
    type Field = (&'static str, fn(&SpeciesTable) -> f64, f64, f64);
    let fields: [Field; 6] = [
        (
            "stem.segments[0].height_m",
            |t| t.stem.segments[0].height_m,
            0.08,
            0.12,
        ),
        (
            "stem.segments[4].height_m",
            |t| t.stem.segments[4].height_m,
            0.08,
            0.12,
        ),
        (
            "leaves.mature.length_m",
            |t| t.leaves.mature.length_m,
            0.2,
            0.4,
        ),
        (
            "leaves.items[1].azimuth_deg",
            |t| t.leaves.items[1].azimuth_deg,
            100.0,
            180.0,
        ),
        (
            "flower.whorls[0].shapes.bloom.width_m",
            |t| t.flower.whorls[0].shapes.bloom.width_m,
            0.025,
            0.04,
        ),
        ("seed", |t| t.seed as f64, 0.0, 1e6),
    ];
    for (name, get, lo, hi) in fields {
        let mut values: Vec<f64> = plants.iter().map(get).collect();
        for v in &values {
            assert!((lo..=hi).contains(v), "{name}: {v} outside [{lo}, {hi}]");
        }
        values.sort_by(f64::total_cmp);
        values.dedup();
        assert_eq!(values.len(), plants.len(), "{name}: a value per individual");
    }
    // Fields without a range are the same in every individual.
    for t in &plants {
        assert_eq!(t.leaves.items[0].attach_height_m, 0.02);
        assert_eq!(t.flower.whorls[0].shapes.bud.length_m, 0.046);
    }
    let again = individual(&table, Individual::Seeded(7)).unwrap();
    assert_eq!(
        format!("{again:?}"),
        format!("{:?}", plants[7]),
        "same seed, same plant"
    );
}

#[test]
fn a_range_on_any_number_field_works_with_no_code_for_that_field() {
    // Fields nobody gave a range before: a u32 count, an element of a list of angles, an
    // optional field, a field with a default.
    let mut t = population();
    t["flower"]["whorls"][0]["count"] = json!({"min": 3, "max": 5});
    t["flower"]["whorls"][1]["angles_deg"] =
        json!([{"min": 50, "max": 70}, 180, {"min": 290, "max": 310}]);
    t["flower"]["head_tilt_deg"] = json!({"min": 0, "max": 10});
    t["fall"] = json!({"jitter_s": {"min": 0.1, "max": 0.4}});
    let mut counts = std::collections::BTreeSet::new();
    for seed in 0..40 {
        let p = individual(&t, Individual::Seeded(seed)).unwrap_or_else(|p| panic!("{p:?}"));
        counts.insert(p.flower.whorls[0].count);
        let angles = p.flower.whorls[1].angles_deg.as_ref().unwrap();
        assert!(
            (50.0..=70.0).contains(&angles[0]) && angles[1] == 180.0,
            "{angles:?}"
        );
        assert!((0.0..=10.0).contains(&p.flower.head_tilt_deg));
        assert!((0.1..=0.4).contains(&p.fall.jitter_s));
    }
    assert_eq!(counts.into_iter().collect::<Vec<_>>(), vec![3, 4, 5]);
}

#[test]
fn a_range_with_min_above_max_is_refused_with_its_field() {
    let mut t = population();
    t["leaves"]["mature"]["length_m"] = json!({"min": 0.4, "max": 0.2});
    let p = problems_of(&t);
    assert!(
        has(
            &p,
            "leaves.mature.length_m",
            "range min 0.4 is greater than max 0.2: expected min ≤ max"
        ),
        "{p:?}"
    );
}

#[test]
fn a_range_whose_end_is_invalid_for_the_field_is_refused_with_the_expected_range() {
    let mut t = population();
    t["stem"]["segments"][2]["height_m"] = json!({"min": 0.0, "max": 0.1});
    t["flower"]["whorls"][0]["count"] = json!({"min": 1, "max": 100});
    t["flower"]["whorls"][1]["count"] = json!({"min": -1, "max": 3});
    let p = problems_of(&t);
    assert!(
        has(
            &p,
            "stem.segments[2].height_m",
            "the range 0..0.1's min 0 is refused: must be > 0 (got 0)"
        ),
        "{p:?}"
    );
    assert!(
        has(
            &p,
            "flower.whorls[0].count",
            "the range 1..100's max 100 is refused: must be in [1, 64] (got 100)"
        ),
        "{p:?}"
    );
    assert!(
        has(
            &p,
            "flower.whorls[1].count",
            "min -1 is refused: invalid value: integer `-1`, expected u32"
        ),
        "{p:?}"
    );
    assert_eq!(p.len(), 3, "each bad end once, nothing else: {p:?}");
}

#[test]
fn a_malformed_range_says_what_a_range_is() {
    let cases: [(&str, Value, &str, &str); 5] = [
        ("/flower/whorls/0/count", json!({"min": 2.5, "max": 3}), "flower.whorls[0].count",
         "expected a whole number or a range {\"min\": a, \"max\": b} of whole numbers; found min 2.5, max 3"),
        ("/leaves/mature/width_m", json!({"min": 0.03}), "leaves.mature.width_m", "both min and max are needed"),
        ("/leaves/mature/width_m", json!({"min": 0.03, "max": 0.05, "mode": 0.04}), "leaves.mature.width_m",
         "unknown key(s) mode"),
        ("/leaves/mature/width_m", json!({"min": "3 cm", "max": 0.05}), "leaves.mature.width_m",
         "found min \"3 cm\", max 0.05"),
        ("/stem/color", json!({"min": "#000000", "max": "#ffffff"}), "stem.color",
         "a range {\"min\": a, \"max\": b} stands only for a number, and this field is not one"),
    ];
    let mut checked = 0;
    for (pointer, bad, path, fragment) in cases {
        let mut t = population();
        *t.pointer_mut(pointer).unwrap() = bad;
        let p = problems_of(&t);
        assert!(has(&p, path, fragment), "{pointer}: {p:?}");
        checked += 1;
    }
    assert_eq!(checked, 5);
}

#[test]
fn an_individual_is_validated_like_any_table_and_its_problem_names_the_individual() {
    // Each end of this range is fine alone, but the stem's segments are chained: the second
    // segment's bottom radius must equal the first's top, so only the individual whose draw
    // lands on 4.8 mm could be built; the typical plant (4.9 mm) is refused too.
    let mut t = population();
    t["stem"]["segments"][0]["top_radius_m"] = json!({"min": 0.0048, "max": 0.005});
    let p = individual(&t, Individual::Seeded(3)).expect_err("a chained radius drawn alone");
    assert!(
        has(
            &p,
            "stem.segments[1].bottom_radius_m",
            "must equal the previous segment's top_radius_m"
        ) && p.iter().all(|p| p
            .message
            .ends_with("(in individual v3, drawn from the ranges)")),
        "{p:?}"
    );
    assert!(has(
        &problems_of(&t),
        "stem.segments[1].bottom_radius_m",
        "segments are chained"
    ));
}

#[test]
fn the_cli_refuses_a_bad_range_with_file_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = population();
    t["flower"]["whorls"][0]["shapes"]["bloom"]["length_m"] = json!({"min": 0.07, "max": 0.05});
    let bad = dir.path().join("rosa.json");
    std::fs::write(&bad, serde_json::to_string(&t).unwrap()).unwrap();
    let out_dir = dir.path().join("out");
    for args in [&["--variants", "2"][..], &[]] {
        let out = florigen()
            .arg("build")
            .arg(&bad)
            .args(args)
            .arg("-o")
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let expected = format!(
            "{}: flower.whorls[0].shapes.bloom.length_m: range min 0.07 is greater than max 0.05",
            bad.display()
        );
        assert!(stderr.contains(&expected), "{args:?}: {stderr}");
        assert!(glbs(&out_dir).is_empty(), "{args:?}: nothing written");
    }
}

#[test]
fn the_published_schema_lets_every_number_be_a_range() {
    let schema: Value =
        serde_json::from_str(&std::fs::read_to_string(repo().join("species/schema.json")).unwrap())
            .unwrap();
    let height = &schema["definitions"]["StemSegment"]["properties"]["height_m"];
    assert_eq!(height["anyOf"][0]["type"], json!("number"), "{height}");
    assert_eq!(
        height["anyOf"][1]["$ref"],
        json!("#/definitions/NumberRange")
    );
    let count = &schema["definitions"]["Whorl"]["properties"]["count"];
    assert_eq!(
        count["anyOf"][1]["$ref"],
        json!("#/definitions/IntegerRange"),
        "{count}"
    );
    let range = &schema["definitions"]["NumberRange"];
    assert_eq!(range["required"], json!(["max", "min"]));
    assert_eq!(range["additionalProperties"], json!(false));
}

#[test]
fn seeds_past_the_largest_are_refused_before_anything_is_built() {
    let out_dir = tempfile::tempdir().unwrap();
    let out = florigen()
        .args([
            "build",
            "tulip",
            "--seed",
            &u64::MAX.to_string(),
            "--variants",
            "2",
            "-o",
        ])
        .arg(out_dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the seeds would pass the largest"),
        "{stderr}"
    );
    assert!(glbs(out_dir.path()).is_empty());
}

#[test]
fn more_ranges_than_the_cap_are_refused_at_once() {
    let mut t = population();
    let angles: Vec<Value> = (0..species::ranges::MAX_RANGES)
        .map(|i| json!({"min": i, "max": i + 1}))
        .collect();
    t["flower"]["whorls"][0]["angles_deg"] = Value::Array(angles);
    let p = problems_of(&t);
    assert!(
        p.iter().any(|p| p.path.is_empty()
            && p.message.contains(&format!(
                "at most {} in one table",
                species::ranges::MAX_RANGES
            ))),
        "{p:?}"
    );
    assert_eq!(p.len(), 1, "refused before any end is read: {p:?}");
}

/// Every number of the value replaced by the range {"min": n, "max": n}; returns how many.
fn every_number_a_range(value: &mut Value) -> usize {
    match value {
        Value::Number(n) => {
            *value = json!({"min": n.clone(), "max": n.clone()});
            1
        }
        Value::Array(items) => items.iter_mut().map(every_number_a_range).sum(),
        Value::Object(map) => map.values_mut().map(every_number_a_range).sum(),
        _ => 0,
    }
}

#[test]
fn every_number_of_every_bundled_table_may_be_a_range_and_a_one_point_range_is_the_number() {
    let mut tables = 0;
    for name in SPECIES {
        let text = std::fs::read_to_string(table_path(name)).unwrap();
        let original = species::parse(&text).unwrap_or_else(|p| panic!("{name}: {p:?}"));
        let mut ranged: Value = serde_json::from_str(&text).unwrap();
        let count = every_number_a_range(&mut ranged);
        assert!(count > 100, "{name}: {count} numbers");
        for who in [Individual::Typical, Individual::Seeded(5)] {
            let plant = individual(&ranged, who).unwrap_or_else(|p| panic!("{name}: {p:?}"));
            assert_eq!(
                format!("{plant:?}"),
                format!("{original:?}"),
                "{name} {who:?}: every field through a range of one point"
            );
        }
        tables += 1;
    }
    assert_eq!(tables, SPECIES.len());
}

#[test]
fn a_table_without_ranges_makes_the_same_plant_for_every_seed_and_the_build_says_so() {
    let (typical, seeded) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // The population table with each range replaced by its min: a table with no range.
    let mut plain = population();
    let ranges = without_ranges(&mut plain);
    assert!(ranges >= 16, "{ranges} ranges replaced");
    let table = typical.path().join("plain.json");
    std::fs::write(&table, serde_json::to_string(&plain).unwrap()).unwrap();
    let run = |dir: &Path, args: &[&str]| {
        let out = run_ok(
            florigen()
                .arg("build")
                .arg(&table)
                .args(args)
                .arg("-o")
                .arg(dir),
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    assert!(!run(typical.path(), &[]).contains("note:"));
    let stderr = run(seeded.path(), &["--seed", "9"]);
    assert!(
        stderr.contains("plain.json gives no number as a range")
            && stderr.contains("every individual of it is the same plant"),
        "{stderr}"
    );
    assert!(file(typical.path(), "plain") == file(seeded.path(), "plain.v9"));
}

/// Every range {"min", "max"} of the value replaced by its min; returns how many.
fn without_ranges(value: &mut Value) -> usize {
    if let Some(min) = value.get("min").cloned() {
        *value = min;
        return 1;
    }
    match value {
        Value::Array(items) => items.iter_mut().map(without_ranges).sum(),
        Value::Object(map) => map.values_mut().map(without_ranges).sum(),
        _ => 0,
    }
}

/// JSON pointers of every number in the value.
fn number_pointers(value: &Value, at: String, out: &mut Vec<String>) {
    match value {
        Value::Number(_) => out.push(at),
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                number_pointers(item, format!("{at}/{i}"), out);
            }
        }
        Value::Object(map) => {
            for (key, item) in map {
                number_pointers(item, format!("{at}/{key}"), out);
            }
        }
        _ => {}
    }
}

#[test]
fn random_ranges_on_random_fields_give_an_individual_within_them_or_a_refusal_naming_the_field() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let base: Value =
        serde_json::from_str(&std::fs::read_to_string(table_path("tulip")).unwrap()).unwrap();
    let mut pointers = Vec::new();
    number_pointers(&base, String::new(), &mut pointers);
    // Up to six fields, each given ends at a random multiple of its value (reversed, negative,
    // far out of range or within it), and a seed.
    let ranges = prop::collection::vec((0..pointers.len(), -1.0..2.5f64, -1.0..2.5f64), 1..6);
    let config = Config {
        cases: 96,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let (built, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&(ranges, any::<u64>()), |(picks, seed)| {
            let mut t = base.clone();
            let mut given = Vec::new();
            for (k, a, b) in picks {
                let slot = t.pointer_mut(&pointers[k]).unwrap();
                let Some(v) = slot.as_f64() else { continue };
                let (lo, hi) = if slot.is_u64() {
                    (
                        json!((v * a).round().max(0.0) as u64),
                        json!((v * b).round().max(0.0) as u64),
                    )
                } else {
                    (json!(v * a), json!(v * b))
                };
                *slot = json!({"min": lo, "max": hi});
                given.push((
                    pointers[k].clone(),
                    lo.as_f64().unwrap(),
                    hi.as_f64().unwrap(),
                ));
            }
            match individual(&t, Individual::Seeded(seed)) {
                Ok(plant) => {
                    let back = serde_json::to_value(&plant).unwrap();
                    for (pointer, lo, hi) in &given {
                        let x = back.pointer(pointer).and_then(Value::as_f64).unwrap();
                        prop_assert!(*lo <= x && x <= *hi, "{pointer}: {x} outside [{lo}, {hi}]");
                    }
                    built.set(built.get() + 1);
                }
                Err(problems) => {
                    prop_assert!(!problems.is_empty());
                    for p in &problems {
                        prop_assert!(!p.path.is_empty(), "a problem without its field: {p:?}");
                    }
                    for (pointer, _, _) in given.iter().filter(|(_, lo, hi)| lo > hi) {
                        let named = problems.iter().any(|p| {
                            p.path == field_path(pointer)
                                && p.message.contains("is greater than max")
                        });
                        prop_assert!(named, "{pointer} reversed: {problems:?}");
                    }
                    refused.set(refused.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "{} individuals built, {} tables refused",
        built.get(),
        refused.get()
    );
    assert_eq!(built.get() + refused.get(), 96, "every case checked");
    assert!(
        built.get() >= 5 && refused.get() >= 5,
        "both outcomes tried: {built:?} built, {refused:?} refused"
    );
}

/// A JSON pointer into a table as problems name the field: `/stem/segments/0/height_m` →
/// `stem.segments[0].height_m` (no table key is a number).
fn field_path(pointer: &str) -> String {
    let mut out = String::new();
    for step in pointer.split('/').skip(1) {
        if step.parse::<usize>().is_ok() {
            out.push_str(&format!("[{step}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(step);
        }
    }
    out
}
