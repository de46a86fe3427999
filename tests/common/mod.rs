//! Helpers shared by the integration tests: the bundled species, a build of all of them into a
//! temporary folder (once per test binary), and the Khronos validator.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// Every table in `species/` (but the schema), sorted: per-species tests run over all of them,
/// so a table added there is tested without a code change. `for name in SPECIES` yields
/// `&'static str`; `SPECIES.len()` and `SPECIES.iter()` work as on an array.
pub const SPECIES: BundledSpecies = BundledSpecies;

#[derive(Clone, Copy, Debug)]
pub struct BundledSpecies;

impl BundledSpecies {
    pub fn names(self) -> &'static [&'static str] {
        static NAMES: OnceLock<Vec<&'static str>> = OnceLock::new();
        NAMES.get_or_init(|| {
            let mut names: Vec<&'static str> = std::fs::read_dir(repo().join("species"))
                .expect("species/ lists")
                .map(|e| e.expect("species/ entry").path())
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .filter(|s| s != "schema")
                .map(|s| &*Box::leak(s.into_boxed_str()))
                .collect();
            names.sort();
            assert!(names.len() >= 5, "species/ holds {names:?}");
            names
        })
    }

    pub fn len(self) -> usize {
        self.names().len()
    }

    pub fn is_empty(self) -> bool {
        self.names().is_empty()
    }

    pub fn iter(self) -> std::slice::Iter<'static, &'static str> {
        self.names().iter()
    }
}

impl IntoIterator for BundledSpecies {
    type Item = &'static str;
    type IntoIter = std::iter::Copied<std::slice::Iter<'static, &'static str>>;
    fn into_iter(self) -> Self::IntoIter {
        self.names().iter().copied()
    }
}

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

/// Runs a command and fails the test, with the command line and its stderr, unless it succeeds.
pub fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("run the command");
    assert_success(&out, &*cmd);
    out
}

/// Fails the test, saying what ran and its stderr, unless `out` is a success.
pub fn assert_success(out: &Output, what: impl std::fmt::Debug) {
    assert!(
        out.status.success(),
        "{what:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Builds every bundled species once per test binary into a folder of its own in the target's
/// temporary directory (emptied first) and returns it. Not a `TempDir`: kept in a static, which
/// is never dropped, one was left behind by every test binary of every run.
pub fn built() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("the test binary's path");
        let binary = exe.file_stem().expect("a file name").to_string_lossy();
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("built-{binary}"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir).expect("empty the last run's build");
        }
        std::fs::create_dir_all(&dir).expect("build folder");
        run_ok(florigen().args(["build", "-o"]).arg(&dir));
        dir
    })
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

/// The JSON lines a client script printed behind FLORIGEN_RESULT, one per file of `files`
/// (asserted, with the script's output shown when not).
#[allow(dead_code)]
pub fn client_results(
    output: std::process::Output,
    client: &str,
    files: usize,
) -> Vec<serde_json::Value> {
    let stdout = String::from_utf8_lossy(&output.stdout);
    let found: Vec<serde_json::Value> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("FLORIGEN_RESULT "))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(
        found.len(),
        files,
        "{client} reported on every file:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    found
}

/// Runs one of `tools/clients/`'s Blender scripts headless on `files` and returns its
/// FLORIGEN_RESULT line for each file (`client_results`).
pub fn blender_results(script: &str, files: &[PathBuf]) -> Vec<serde_json::Value> {
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(repo().join("tools/clients").join(script))
        .arg("--")
        .args(files)
        .output()
        .expect("run blender (scripts/setup.sh installs it)");
    client_results(out, "blender", files.len())
}

/// Runs one of `tools/clients/`'s node scripts on `files` and returns its FLORIGEN_RESULT line
/// for each file (`client_results`); `client` names the client in a failure.
pub fn node_results(script: &str, client: &str, files: &[PathBuf]) -> Vec<serde_json::Value> {
    let out = Command::new("node")
        .arg(repo().join("tools/clients").join(script))
        .args(files)
        .output()
        .expect("run node (scripts/setup.sh installs the clients and chromium)");
    client_results(out, client, files.len())
}

/// A box as Blender reports it, in glTF's axes: Blender (x, y, z) is glTF (x, z, −y).
pub fn blender_box_in_gltf(lo: glam::Vec3, hi: glam::Vec3) -> (glam::Vec3, glam::Vec3) {
    (
        glam::Vec3::new(lo.x, lo.z, -hi.y),
        glam::Vec3::new(hi.x, hi.z, -lo.y),
    )
}

/// The largest coordinate difference between the corresponding corners of two boxes
/// (lower, upper), m.
pub fn largest_corner_offset(a: (glam::Vec3, glam::Vec3), b: (glam::Vec3, glam::Vec3)) -> f32 {
    (a.0 - b.0)
        .abs()
        .max_element()
        .max((a.1 - b.1).abs().max_element())
}

/// Runs the Khronos validator on `files` and asserts one report per file, each with no error
/// and no warning (its messages shown when not).
#[allow(dead_code)]
pub fn assert_validator_clean(files: &[PathBuf]) {
    let reports = validate(files);
    assert_eq!(reports.len(), files.len(), "one report per file");
    for r in &reports {
        assert_eq!(
            (r.errors, r.warnings),
            (0, 0),
            "{}: {:?}",
            r.file,
            r.messages
        );
    }
}

/// Runs the Khronos glTF-Validator (installed by scripts/setup.sh) on the files.
pub fn validate(files: &[PathBuf]) -> Vec<Report> {
    let script = repo().join("tools/validator/validate.mjs");
    assert!(
        repo().join("tools/validator/node_modules/gltf-validator").exists(),
        "the Khronos validator is not installed: run scripts/setup.sh (the README's test command does)"
    );
    let out = Command::new("node")
        .arg(script)
        .args(files)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("bad report {l}: {e}")))
        .collect()
}

/// `values` at each triangle corner of `indices`, in order: what a mesh draws, whichever
/// vertices it repeats or writes once (the writer writes a vertex repeated in every value once).
pub fn corners<T: Copy>(values: &[T], indices: &[u32]) -> Vec<T> {
    indices.iter().map(|&i| values[i as usize]).collect()
}

/// Morphed positions of node i's mesh in the mesh's own frame (glTF: base + Σ wₖ·Δₖ).
pub fn morphed_local(
    asset: &florigen::gltf_reader::Asset,
    pose: &florigen::gltf_reader::Pose,
    i: usize,
) -> Vec<glam::Vec3> {
    let prim = &asset.meshes[asset.nodes[i].mesh.unwrap()].primitives[0];
    let mut p = prim.positions.clone();
    for (k, (dp, _)) in prim.targets.iter().enumerate() {
        for (v, d) in p.iter_mut().zip(dp) {
            *v += *d * pose.weights[i][k];
        }
    }
    p
}

/// The lowest world-space vertex of each node matching `which` in a clip at time t, with the
/// node's name.
pub fn lowest_vertices(
    asset: &florigen::gltf_reader::Asset,
    clip: Option<&florigen::gltf_reader::ClipData>,
    t: f32,
    which: impl Fn(&str) -> bool,
) -> Vec<(String, f32)> {
    let pose = florigen::gltf_reader::Pose::at(asset, clip, t);
    let world = pose.world(asset);
    let mut out = Vec::new();
    for i in (0..asset.nodes.len()).filter(|&i| which(&asset.nodes[i].name)) {
        for (positions, _) in pose.vertices(asset, &world, i) {
            out.push((
                asset.nodes[i].name.clone(),
                positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min),
            ));
        }
    }
    out
}

/// One material as the file declares it: its extensions (name → object) and whether it has a
/// normal map.
pub struct FileMaterial {
    pub name: String,
    pub extensions: serde_json::Map<String, serde_json::Value>,
    pub normal_map: bool,
    /// Whether its base colour comes from a texture.
    pub base_texture: bool,
}

/// The materials of a written file, read from its JSON chunk by the gltf crate.
pub fn file_materials(path: &Path) -> Vec<FileMaterial> {
    let gltf = gltf::Gltf::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    gltf.document
        .as_json()
        .materials
        .iter()
        .map(|m| FileMaterial {
            name: m.name.clone().unwrap_or_default(),
            extensions: m
                .extensions
                .as_ref()
                .map(|e| e.others.clone())
                .unwrap_or_default(),
            normal_map: m.normal_texture.is_some(),
            base_texture: m.pbr_metallic_roughness.base_color_texture.is_some(),
        })
        .collect()
}

/// A number inside an extension object, e.g. `factor(ext, "KHR_materials_sheen", "sheenRoughnessFactor")`.
pub fn factor(
    extensions: &serde_json::Map<String, serde_json::Value>,
    extension: &str,
    field: &str,
) -> Option<f64> {
    extensions.get(extension)?.get(field)?.as_f64()
}

/// The strings of a JSON array a client reported (node, action or morph names).
pub fn strings(list: &serde_json::Value) -> impl Iterator<Item = &str> {
    list.as_array()
        .unwrap_or_else(|| panic!("a client's list is not a JSON array: {list}"))
        .iter()
        .filter_map(serde_json::Value::as_str)
}

/// The clip a client reported under our clip's name, with its length (the client's field
/// `length_field`, s) checked against ours within 0.1 ms: one frame is 17–33 ms, so a client
/// that dropped or added one would fail, while f32 times read back pass.
pub fn client_clip<'a>(
    species: &str,
    client: &str,
    clips: &'a [serde_json::Value],
    ours: &florigen::gltf_reader::ClipData,
    length_field: &str,
) -> &'a serde_json::Value {
    let theirs = clips
        .iter()
        .find(|c| c["name"] == ours.name.as_str())
        .unwrap_or_else(|| panic!("{species}: {client} has no clip {}", ours.name));
    let length = theirs[length_field]
        .as_f64()
        .unwrap_or_else(|| panic!("{species} {}: {client} gave no {length_field}", ours.name));
    assert!(
        (length - f64::from(ours.duration())).abs() < 1e-4,
        "{species} {}: {client} {length} s, ours {} s",
        ours.name,
        ours.duration()
    );
    theirs
}
