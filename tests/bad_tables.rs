//! Bad tables stop with a message naming the file, the field and what was wrong, a non-zero exit,
//! and no output written or overwritten. One test per class of mistake.

mod common;
use common::*;
use florigen::species::{self, TableProblem};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Output;

fn tulip() -> Value {
    serde_json::from_str(&std::fs::read_to_string(table_path("tulip")).unwrap()).unwrap()
}

/// The problems the library reports for a table text.
fn problems(text: &str) -> Vec<TableProblem> {
    species::parse(text).expect_err("table should be rejected")
}

/// Writes `table` as `dir/file` and runs `florigen build` on it into `dir`.
fn build_written(dir: &Path, file: &str, table: &Value) -> (PathBuf, Output) {
    let path = dir.join(file);
    std::fs::write(&path, serde_json::to_string(table).unwrap()).unwrap();
    let out = florigen()
        .arg("build")
        .arg(&path)
        .arg("-o")
        .arg(dir)
        .output()
        .unwrap();
    (path, out)
}

fn problems_of(table: &Value) -> Vec<TableProblem> {
    problems(&serde_json::to_string_pretty(table).unwrap())
}

fn has(problems: &[TableProblem], path: &str, fragment: &str) -> bool {
    problems
        .iter()
        .any(|p| p.path == path && p.message.contains(fragment))
}

#[test]
fn every_bundled_table_is_valid() {
    for name in SPECIES {
        species::load(&table_path(name)).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn syntax_error_names_line_and_column() {
    let p = problems("{\n  \"common_name\": \"x\",\n  oops\n}");
    assert_eq!(p.len(), 1);
    assert!(p[0].message.contains("line 3 column 3"), "{:?}", p[0]);
}

#[test]
fn unknown_field_is_named_with_its_path() {
    let mut t = tulip();
    t["flower"]["whorls"][1]["colour"] = json!("#ffffff");
    let p = problems_of(&t);
    assert!(
        p[0].path == "flower.whorls[1].colour"
            && p[0]
                .message
                .contains("unknown field `colour`, expected one of"),
        "{p:?}"
    );
}

#[test]
fn missing_field_is_named_with_its_path() {
    let mut t = tulip();
    t["stem"].as_object_mut().unwrap().remove("color");
    let p = problems_of(&t);
    assert!(
        p[0].path == "stem" && p[0].message.contains("missing field `color`"),
        "{p:?}"
    );
}

#[test]
fn wrong_type_says_what_was_expected() {
    let mut t = tulip();
    t["flower"]["whorls"][0]["count"] = json!("three");
    let p = problems_of(&t);
    assert!(
        p[0].path == "flower.whorls[0].count" && p[0].message.contains("expected u32"),
        "{p:?}"
    );
}

#[test]
fn negative_and_zero_lengths_are_rejected_with_the_value_found() {
    let mut t = tulip();
    t["flower"]["whorls"][0]["shapes"]["bud"]["width_m"] = json!(-0.1);
    t["stem"]["segments"][2]["height_m"] = json!(0.0);
    let p = problems_of(&t);
    assert!(
        has(
            &p,
            "flower.whorls[0].shapes.bud.width_m",
            "must be > 0 (got -0.1)"
        ),
        "{p:?}"
    );
    assert!(
        has(&p, "stem.segments[2].height_m", "must be > 0 (got 0)"),
        "{p:?}"
    );
    assert_eq!(p.len(), 2, "every problem reported, nothing else: {p:?}");
}

#[test]
fn nan_is_not_a_number_json_accepts() {
    // JSON has no NaN: a bare NaN is a syntax error, a quoted one a type error.
    let text = serde_json::to_string_pretty(&tulip())
        .unwrap()
        .replacen("0.6,", "NaN,", 1);
    assert!(
        problems(&text)[0].message.contains("expected value"),
        "{:?}",
        problems(&text)
    );
    let mut t = tulip();
    t["flower"]["petal_thickness_m"] = json!("NaN");
    let p = problems_of(&t);
    assert!(
        p[0].path == "flower.petal_thickness_m" && p[0].message.contains("expected f64"),
        "{p:?}"
    );
}

#[test]
fn absurd_counts_are_rejected() {
    let mut t = tulip();
    t["flower"]["whorls"][0]["count"] = json!(1_000_000);
    let p = problems_of(&t);
    assert!(
        has(
            &p,
            "flower.whorls[0].count",
            "must be in [1, 64] (got 1000000)"
        ),
        "{p:?}"
    );
    assert!(
        has(&p, "flower.whorls", "at most 200 organs in all"),
        "{p:?}"
    );
    let mut t = tulip();
    t["stem"]["segments"].as_array_mut().unwrap().pop();
    assert!(has(
        &problems_of(&t),
        "stem.segments",
        "exactly 5 segments (got 4)"
    ));
}

#[test]
fn cross_field_rules_are_checked() {
    let mut t = tulip();
    t["flower"]["bloom"]["bloom_s"] = json!(1.0);
    t["stem"]["segments"][3]["bottom_radius_m"] = json!(0.01);
    t["flower"]["whorls"][0]["angles_deg"] = json!([0, 120]);
    t["flower"]["whorls"][0]["shapes"]["bloom"]["widest_at"] = json!(0.9);
    t["stem"]["color"] = json!("green");
    let p = problems_of(&t);
    assert!(
        has(&p, "flower.bloom.bloom_s", "must be later than opening_s"),
        "{p:?}"
    );
    assert!(
        has(
            &p,
            "stem.segments[3].bottom_radius_m",
            "previous segment's top_radius_m"
        ),
        "{p:?}"
    );
    assert!(
        has(
            &p,
            "flower.whorls[0].angles_deg",
            "one angle per organ: 3 (got 2)"
        ),
        "{p:?}"
    );
    assert!(
        has(
            &p,
            "flower.whorls[0].shapes.bloom.widest_at",
            "must be in [0.35, 0.65] (got 0.9)"
        ),
        "{p:?}"
    );
    assert!(has(&p, "stem.color", "\"#rrggbb\""), "{p:?}");
}

#[test]
fn cli_names_file_and_field_exits_non_zero_and_leaves_outputs_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = tulip();
    t["flower"]["whorls"][0]["shapes"]["bud"]["length_m"] = json!(-1);
    let bad = dir.path().join("rosa.json");
    std::fs::write(&bad, serde_json::to_string(&t).unwrap()).unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let existing = out_dir.join("rosa.glb");
    std::fs::write(&existing, b"previous build").unwrap();

    let out = florigen()
        .args(["build"])
        .arg(&bad)
        .arg("lily")
        .arg("-o")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let expected = format!(
        "{}: flower.whorls[0].shapes.bud.length_m: must be > 0 (got -1)",
        bad.display()
    );
    assert!(stderr.contains(&expected), "{stderr}");
    assert!(stderr.contains("1 failed"), "{stderr}");
    assert_eq!(
        std::fs::read(&existing).unwrap(),
        b"previous build",
        "existing output untouched"
    );
    assert!(
        out_dir.join("lily.glb").exists(),
        "the other species is still built"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 2, "no temporary files left: {leftovers:?}");
}

#[test]
fn unknown_species_name_is_an_error_that_lists_where_it_looked() {
    let out = florigen().args(["build", "rosa"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("rosa: no such species among the bundled tables"));
}

#[test]
fn a_new_species_needs_no_code_change() {
    // A user's table under another name builds like a bundled one.
    let dir = tempfile::tempdir().unwrap();
    let mut t = tulip();
    t["common_name"] = json!("Crocus-like test flower");
    t["flower"]["whorls"][0]["count"] = json!(5);
    let (_, out) = build_written(dir.path(), "my_crocus.json", &t);
    assert_success(&out, "build my_crocus.json");
    let (doc, _, _) = gltf::import(dir.path().join("my_crocus.glb")).unwrap();
    assert_eq!(
        doc.nodes()
            .filter(|n| n.name().is_some_and(|s| s.starts_with("petal.0.")))
            .count(),
        5
    );
    assert_eq!(validate(&[dir.path().join("my_crocus.glb")])[0].errors, 0);
}

#[test]
fn published_schema_matches_the_reader_and_tables_reference_it() {
    let committed = std::fs::read_to_string(repo().join("species/schema.json")).unwrap();
    assert_eq!(
        committed,
        species::json_schema(),
        "regenerate with: cargo run -- schema > species/schema.json"
    );
    for name in SPECIES {
        assert_eq!(tulip_like(name)["$schema"], json!("schema.json"), "{name}");
    }
}

fn tulip_like(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(table_path(name)).unwrap()).unwrap()
}

#[test]
fn a_leaf_that_would_reach_below_the_ground_is_refused_with_its_field() {
    // Valid field by field, but the senescent leaf droops into the soil.
    let dir = tempfile::tempdir().unwrap();
    let mut t = tulip();
    t["leaves"]["items"][0]["attach_height_m"] = json!(0.001);
    t["leaves"]["senescence"]["droop_deg"] = json!(80.0);
    let (_, out) = build_written(dir.path(), "buried.json", &t);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("buried.json: leaves.items[0]: the senescent leaf reaches"),
        "{stderr}"
    );
    assert!(!dir.path().join("buried.glb").exists());
}

/// The habit (issue #10): arrangements that cannot fit on their axis, stalks out of range, and
/// inflorescences that contradict themselves are refused with their field and the range.
#[test]
fn habit_arrangements_that_cannot_fit_are_refused_with_field_and_range() {
    let arranged = |arrangement: Value| {
        let mut t = tulip();
        t["leaves"].as_object_mut().unwrap().remove("items");
        t["leaves"]["arrangement"] = arrangement;
        problems_of(&t)
    };
    let flowers = |flowers: Value| {
        let mut t = tulip();
        t["habit"] = json!({ "flowers": flowers });
        problems_of(&t)
    };
    let pedicel = json!({"length_m": 0.05, "base_radius_m": 0.002, "top_radius_m": 0.0015});
    let with_pedicel = |edit: &dyn Fn(&mut Value)| {
        let mut p = pedicel.clone();
        edit(&mut p);
        flowers(json!({"kind": "raceme", "count": 3, "from": 0.7, "pedicel": p}))
    };
    let cases: Vec<(Vec<TableProblem>, &str, &str)> = vec![
        (
            arranged(json!({"kind": "spiral", "count": 40, "from_m": 0.1, "to_m": 0.15})),
            "leaves.arrangement.count",
            "40 nodes do not fit between from_m and to_m (0.05 m) at least 0.002 m apart: at most 26 leaves",
        ),
        (
            arranged(json!({"kind": "alternate", "count": 4, "from_m": 0.3, "to_m": 0.1})),
            "leaves.arrangement.to_m",
            "must be at least from_m 0.3 (got 0.1)",
        ),
        (
            arranged(json!({"kind": "alternate", "count": 4, "from_m": 0.1, "to_m": 5.0})),
            "leaves.arrangement.to_m",
            "must be in [0.1, 0.5",
        ),
        (
            arranged(json!({"kind": "opposite", "count": 5, "from_m": 0.1, "to_m": 0.2})),
            "leaves.arrangement.count",
            "multiple of the 2 leaves per node",
        ),
        (
            arranged(json!({"kind": "spiral", "per_node": 3, "count": 6, "from_m": 0.1, "to_m": 0.2})),
            "leaves.arrangement.per_node",
            "only for kind \"whorled\"",
        ),
        (
            arranged(json!({"kind": "whorled", "per_node": 12, "count": 12, "from_m": 0.1, "to_m": 0.2})),
            "leaves.arrangement.per_node",
            "must be in [3, 8] (got 12)",
        ),
        (
            with_pedicel(&|p| p["length_m"] = json!(0.8)),
            "habit.flowers.pedicel.length_m",
            "must be in [0.001, 0.5] (got 0.8)",
        ),
        (
            with_pedicel(&|p| p["base_radius_m"] = json!(0.02)),
            "habit.flowers.pedicel.base_radius_m",
            "must be at most the stem's radius where it attaches",
        ),
        (
            with_pedicel(&|p| {
                p["angle_deg"] = json!(120);
                p["bend_deg"] = json!(90);
            }),
            "habit.flowers.pedicel.bend_deg",
            "the tip would lean 210° from the parent axis",
        ),
        (
            flowers(json!({"kind": "raceme", "count": 3})),
            "habit.flowers.pedicel",
            "needs a pedicel",
        ),
        (
            flowers(json!({"kind": "raceme", "count": 3, "unopened_buds": 3, "pedicel": pedicel})),
            "habit.flowers.unopened_buds",
            "must be in [0, 2]: at least one flower opens (got 3)",
        ),
        (
            flowers(json!({"kind": "terminal", "count": 2})),
            "habit.flowers.count",
            "at most 1 flowers",
        ),
        (
            flowers(json!({"kind": "raceme", "count": 3, "from": 0.9, "to": 0.5, "pedicel": pedicel})),
            "habit.flowers.to",
            "must be in [0.9, 1] (got 0.5)",
        ),
        (
            flowers(json!({"kind": "terminal", "count": 0})),
            "habit.flowers.count",
            "needs at least one flower that opens",
        ),
    ];
    let mut checked = 0;
    for (problems, path, fragment) in &cases {
        assert!(
            has(problems, path, fragment),
            "{path}: {fragment}\n{problems:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 14);
}

/// Valid field by field, but placed leaves or a branch would reach below the ground: the build
/// names the file and the field and writes nothing.
#[test]
fn a_habit_that_buries_a_leaf_or_a_branch_is_refused_and_writes_nothing() {
    let mut rosette = tulip();
    rosette["leaves"].as_object_mut().unwrap().remove("items");
    rosette["leaves"]["arrangement"] =
        json!({"kind": "rosette", "count": 4, "from_m": 0.0, "to_m": 0.0});
    rosette["leaves"]["senescence"]["droop_deg"] = json!(80.0);
    let mut branch = tulip();
    branch["habit"] = json!({"branches": [{"at": 0.05, "azimuth_deg": 0, "axis": {
        "length_m": 0.3, "base_radius_m": 0.002, "top_radius_m": 0.0015,
        "angle_deg": 90, "bend_deg": 60}}]});
    let cases = [
        (rosette, "leaves.arrangement: the senescent leaf reaches"),
        (branch, "habit.branches[0].axis: branch.0 reaches"),
    ];
    for (k, (table, message)) in cases.iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        let (_, out) = build_written(dir.path(), &format!("buried{k}.json"), table);
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(&format!("buried{k}.json: {message}")),
            "{stderr}"
        );
        assert!(!dir.path().join(format!("buried{k}.glb")).exists());
    }
}

/// The ground is soil or water; anything else is refused naming the file and the field, and
/// nothing is written.
#[test]
fn a_ground_that_is_neither_soil_nor_water_is_refused_with_its_field() {
    let mut t = tulip();
    t["ground"] = json!("sand");
    assert!(
        has(
            &problems_of(&t),
            "ground",
            "unknown variant `sand`, expected `soil` or `water`"
        ),
        "{:?}",
        problems_of(&t)
    );
    t["ground"] = json!(true);
    assert!(
        has(&problems_of(&t), "ground", "expected"),
        "{:?}",
        problems_of(&t)
    );
    t["ground"] = json!("sand");
    let dir = tempfile::tempdir().unwrap();
    let (path, out) = build_written(dir.path(), "sandy.json", &t);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "{}: ground: unknown variant `sand`",
            path.display()
        )),
        "{stderr}"
    );
    assert!(!dir.path().join("sandy.glb").exists());
}

/// A table's texture size is a whole number of pixels in [8, 4096] (as `--texture-size`);
/// anything else is refused naming the file and the field, and nothing is written.
#[test]
fn a_texture_size_out_of_range_or_not_whole_pixels_is_refused_with_its_field() {
    let mut t = tulip();
    for (size, fragment) in [
        (json!(4), "must be in [8, 4096] (got 4)"),
        (json!(5000), "must be in [8, 4096] (got 5000)"),
        (json!(-3), "expected u32"),
        (json!(12.5), "expected u32"),
        (json!("256"), "expected u32"),
    ] {
        t["texture_size"] = size;
        assert!(
            has(&problems_of(&t), "texture_size", fragment),
            "{:?}",
            problems_of(&t)
        );
    }
    t["texture_size"] = json!(4);
    let dir = tempfile::tempdir().unwrap();
    let (path, out) = build_written(dir.path(), "tiny.json", &t);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!(
            "{}: texture_size: must be in [8, 4096] (got 4)",
            path.display()
        )),
        "{stderr}"
    );
    assert!(!dir.path().join("tiny.glb").exists());
}
