//! Helpers shared by the integration tests: the bundled species, a build of all of them into a
//! temporary folder (once per test binary), and the Khronos validator.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub const SPECIES: [&str; 5] = ["gardenia", "lily", "lotus", "orchid", "tulip"];

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn table_path(name: &str) -> PathBuf {
    repo().join("species").join(format!("{name}.json"))
}

pub fn florigen() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_florigen"));
    cmd.current_dir(repo());
    cmd
}

/// Builds every bundled species once into a temporary folder and returns it.
pub fn built() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = florigen().args(["build", "-o"]).arg(dir.path()).output().expect("run florigen");
        assert!(out.status.success(), "build failed: {}", String::from_utf8_lossy(&out.stderr));
        dir
    })
    .path()
}

pub fn glb(name: &str) -> PathBuf {
    built().join(format!("{name}.glb"))
}

/// One validator report line.
#[derive(Debug, serde::Deserialize)]
pub struct Report {
    pub file: String,
    pub errors: u64,
    pub warnings: u64,
    pub infos: u64,
    pub hints: u64,
    pub messages: Vec<String>,
}

/// Runs the Khronos glTF-Validator (installed by scripts/setup.sh) on the files.
pub fn validate(files: &[PathBuf]) -> Vec<Report> {
    let script = repo().join("tools/validator/validate.mjs");
    assert!(
        repo().join("tools/validator/node_modules/gltf-validator").exists(),
        "the Khronos validator is not installed: run scripts/setup.sh (the README's test command does)"
    );
    let out = Command::new("node").arg(script).args(files).output().expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    stdout.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad report {l}: {e}"))).collect()
}
