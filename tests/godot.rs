//! Every generated file in a game engine: Debian's Godot 3 imports all five plants into ONE
//! project headless (under Xvfb, with tools/godot's import settings), then tools/godot/check.gd
//! samples every clip there; here that is compared with florigen's own sampler. Five plants in
//! one project also show that no plant picks up another's materials (Godot writes each material
//! to a file named after it). scripts/setup.sh installs godot3; where it cannot be installed
//! (not root, no Debian package) the tests say SKIPPED on the terminal, and on CI they fail.

mod common;
use common::*;
use florigen::gltf_reader::{self, Asset, Interp, Path_, Pose};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Instant;

/// Import runs allowed: the editor's first exit may crash (after it wrote the files, usually);
/// a run that left any import missing is repeated.
const IMPORT_ATTEMPTS: usize = 3;
/// The file the editor plugin (tools/godot/addons/florigen_import) writes once all is imported.
const IMPORTED_MARKER: &str = "florigen_imported.txt";
/// Seconds the editor is given to exit by itself after the marker appears.
const IMPORT_EXIT_GRACE_S: f64 = 10.0;
/// Wall-time bound of one Godot run, seconds (an import of the five plants takes ~10 s here).
const GODOT_TIMEOUT_S: u32 = 300;
/// Agreement of every vertex's position (through the node's world transform), metres, and of
/// every blend-shape weight.
const POSITION_TOLERANCE_M: f32 = 1e-3;
const WEIGHT_TOLERANCE: f32 = 1e-3;
/// What Godot's resampling of node motion at the import fps (960 in tools/godot) may lose
/// between its frames, metres of vertex position. NOT the 1 mm the import itself holds:
/// florigen's falling petals spin fast (up to 300 rad/s between keys, 50–85 rad/s at the 90th
/// percentile; measured from the files' rotation keys) and Godot 3 interpolates
/// linearly between its frames, so the loss falls only as 1/fps. Measured worst (every clip,
/// every frame interval, before the turbulent wind): 1.3 cm at 480 fps (node origins 4.5 mm),
/// 7 cm at 120, 50 cm at Godot's default 15 (node origins 16 cm); with the turbulent wind and
/// release by load a strong-breeze lily tepal lost 2.8 cm at 480 fps, so the import runs at
/// 960; 1 mm would need several thousand fps.
/// docs/godot.md has the table.
const RESAMPLING_LOSS_LIMIT_M: f32 = 0.02;
/// Colour agreement (Godot stores 8-bit colours as floats).
const COLOUR_TOLERANCE: f32 = 1.5 / 255.0;
/// How far two conforming JPEG decoders (ours: zune-jpeg; Godot's: jpgd) may disagree on a
/// texel of a 4:4:4 JPEG: ISO/IEC 10918-2 allows each decoded Y, Cb, Cr sample ±1 of the
/// reference IDCT, which JFIF's B = Y + 1.772·(Cb − 128) turns into up to ±2.8 in blue.
const JPEG_DECODER_SPREAD: f32 = 2.8 / 255.0;

/// What Godot reported about each plant, with the time the import and check took.
struct GodotRun {
    results: BTreeMap<String, Value>,
    import_s: f64,
    check_s: f64,
}

/// Imports every built plant into one Godot project (once per test run) and runs
/// check.gd there; None when Godot cannot run on this machine (and this is not CI).
fn godot() -> Option<&'static GodotRun> {
    static RUN: OnceLock<Option<GodotRun>> = OnceLock::new();
    RUN.get_or_init(|| {
        let missing: Vec<&str> = ["godot3", "xvfb-run", "timeout"]
            .into_iter()
            .filter(|p| !installed(p))
            .collect();
        if missing.is_empty() {
            return Some(run_godot());
        }
        assert!(
            std::env::var_os("CI").is_none() && !installable(),
            "{missing:?} missing, yet Godot can be installed here (or this is CI): \
             run scripts/setup.sh (it installs godot3, xvfb and xauth)"
        );
        None
    })
    .as_ref()
}

/// The Godot report, or None after telling the terminal (past the test harness's capture)
/// that the test is skipped and why.
fn godot_or_skip(test: &str) -> Option<&'static GodotRun> {
    let run = godot();
    if run.is_none() {
        // One write straight to the terminal: the test harness captures print!, not this.
        let line = format!(
            "SKIPPED tests/godot.rs {test}: godot3 or xvfb-run is not installed and cannot be \
             here (scripts/setup.sh installs them as root on Debian)\n"
        );
        let _ = std::io::stderr().lock().write_all(line.as_bytes());
    }
    run
}

/// Whether scripts/setup.sh could install Godot here: root, and Debian's godot3 package known.
fn installable() -> bool {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    root && installed("apt-cache")
        && Command::new("apt-cache")
            .args(["show", "godot3"])
            .output()
            .is_ok_and(|o| o.status.success())
}

fn installed(program: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {program}"))
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run_godot() -> GodotRun {
    // A folder whose name does not start with a dot: both times we saw the editor hang on its
    // first exit were in hidden folders (a hang is handled anyway, see `import`). One fixed
    // folder in the target's own temporary directory, emptied at each run: the run lives in a
    // static, which is never dropped, so a temporary directory was left behind by every run
    // (1.2 GB each with Godot's import cache).
    let project = Path::new(env!("CARGO_TARGET_TMPDIR")).join("godot-project");
    if project.exists() {
        std::fs::remove_dir_all(&project).expect("empty the last run's Godot project");
    }
    std::fs::create_dir_all(&project).expect("Godot project folder");
    copy_dir(&repo().join("tools/godot"), &project);
    for name in SPECIES {
        std::fs::copy(glb(name), project.join(format!("{name}.glb"))).unwrap();
    }
    let start = Instant::now();
    let endings = import_until_complete(&project);
    let import_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let results = check(&project);
    let check_s = start.elapsed().as_secs_f64();
    let _ = writeln!(
        std::io::stderr(),
        "tests/godot.rs: Godot imported {} plants in {import_s:.1} s (editor runs: {}), \
         check.gd took {check_s:.1} s",
        SPECIES.len(),
        endings.join("; ")
    );
    GodotRun {
        results,
        import_s,
        check_s,
    }
}

/// Runs the editor until every plant is imported (at most IMPORT_ATTEMPTS runs); returns how
/// each run ended.
fn import_until_complete(project: &Path) -> Vec<String> {
    let logs = tempfile::tempdir().expect("temp dir");
    let mut report = String::new();
    let mut endings = Vec::new();
    while !missing_imports(project).is_empty() && endings.len() < IMPORT_ATTEMPTS {
        let log = logs
            .path()
            .join(format!("import-{}.log", endings.len() + 1));
        endings.push(import(project, &log));
        report += &format!(
            "--- import run {}: {}\n",
            endings.len(),
            endings.last().unwrap()
        );
        report += &std::fs::read_to_string(&log).unwrap_or_default();
    }
    let missing = missing_imports(project);
    assert!(
        missing.is_empty(),
        "Godot did not import {missing:?} in {} runs:\n{report}",
        endings.len()
    );
    endings
}

/// Runs check.gd in the imported project: its report per plant, by species.
fn check(project: &Path) -> BTreeMap<String, Value> {
    let out = godot_command(project, &["-s", "res://check.gd"])
        .output()
        .expect("run godot3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let results: BTreeMap<String, Value> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("FLORIGEN_RESULT "))
        .map(|l| serde_json::from_str::<Value>(l).expect("check.gd prints JSON"))
        .map(|r| {
            (
                r["file"]
                    .as_str()
                    .unwrap()
                    .trim_end_matches(".glb")
                    .to_string(),
                r,
            )
        })
        .collect();
    assert_eq!(
        results.len(),
        SPECIES.len(),
        "check.gd reported on every plant ({:?}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    results
}

/// One headless editor run that imports the project's .glb files, output to `log`. The editor
/// plugin writes its marker once every import is done and then quits; an editor that has not
/// exited IMPORT_EXIT_GRACE_S after the marker (its first exit can hang) is stopped: its
/// process group, by id. Returns how the run ended.
fn import(project: &Path, log: &Path) -> String {
    use std::os::unix::process::CommandExt;
    let file = std::fs::File::create(log).unwrap();
    let mut child = godot_command(project, &["--editor"])
        .stdin(std::process::Stdio::null())
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .process_group(0)
        .spawn()
        .expect("run godot3");
    let marker = project.join(IMPORTED_MARKER);
    let mut marked: Option<Instant> = None;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return format!("exited: {status}");
        }
        if marked.is_none() && marker.exists() {
            marked = Some(Instant::now());
        }
        if marked.is_some_and(|m| m.elapsed().as_secs_f64() > IMPORT_EXIT_GRACE_S) {
            // The shell's kill (no procps needed) signals the whole group: timeout, xvfb-run,
            // Xvfb and the editor. Debian's sh (dash) refuses `kill -TERM -- -<pgid>` ("Illegal
            // number: -"): the negative id goes straight after the signal.
            let group = format!("kill -TERM -{}", child.id());
            let _ = Command::new("sh").args(["-c", &group]).status();
            let status = child.wait().unwrap();
            return format!("stopped {IMPORT_EXIT_GRACE_S} s after the import ({status})");
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}

/// godot3 under a virtual X server, bounded by GODOT_TIMEOUT_S.
fn godot_command(project: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new("timeout");
    cmd.args(["-k", "10", &GODOT_TIMEOUT_S.to_string()])
        .args(["xvfb-run", "-a", "godot3", "--path"])
        .arg(project)
        .args(args)
        .env("LANG", "C.UTF-8");
    cmd
}

/// The plants whose import is not (yet) complete: no .import file, or not the scene it names.
fn missing_imports(project: &Path) -> Vec<&'static str> {
    SPECIES
        .into_iter()
        .filter(|name| {
            let config = project.join(format!("{name}.glb.import"));
            let Ok(text) = std::fs::read_to_string(config) else {
                return true;
            };
            let imported = text
                .lines()
                .find_map(|l| l.strip_prefix("path=\"res://"))
                .map(|p| project.join(p.trim_end_matches('"')));
            !imported.is_some_and(|p| p.exists())
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target: PathBuf = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            std::fs::create_dir_all(&target).unwrap();
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Godot drops the dots from node names (`petal.0.0` → `petal00`) and renames a root whose
/// name clashes with the scene's (the file's) name by appending " 2": the plant's root, not the
/// skinned stem's node beside it (Godot puts that under the Skeleton its joints become, whose
/// bones check.gd reports by name with dots and underscores dropped: `stemjoint0`).
fn godot_name(asset: &Asset, i: usize) -> String {
    let name = asset.nodes[i].name.replace('.', "");
    if asset.roots.contains(&i) && asset.nodes[i].skin.is_none() {
        format!("{name} 2")
    } else {
        name
    }
}

/// Godot's tracks for our channels: one transform track per animated node, one value track
/// per blend shape of each node with a weights channel.
fn expected_tracks(clip: &gltf_reader::ClipData) -> usize {
    let transformed: std::collections::BTreeSet<usize> = clip
        .channels
        .iter()
        .filter(|c| c.path != Path_::Weights)
        .map(|c| c.node)
        .collect();
    let weights: usize = clip
        .channels
        .iter()
        .filter(|c| c.path == Path_::Weights)
        .map(|c| c.width)
        .sum();
    transformed.len() + weights
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

#[test]
fn godot_imports_every_plant_with_its_nodes_and_every_clip_unlooped() {
    let Some(run) = godot_or_skip("imports every plant") else {
        return;
    };
    for name in SPECIES {
        let r = &run.results[name];
        let asset = gltf_reader::load(&glb(name)).unwrap();
        assert_eq!(r["scene_root"], name, "{name}: scene named after the file");
        let nodes: Vec<&str> = strings(&r["nodes"]).collect();
        for i in 0..asset.nodes.len() {
            let want = godot_name(&asset, i);
            assert!(
                nodes.contains(&want.as_str()),
                "{name}: Godot has no {want}"
            );
        }
        let clips = r["clips"].as_array().unwrap();
        assert_eq!(clips.len(), asset.clips.len(), "{name}: clips");
        for ours in &asset.clips {
            let theirs = client_clip(name, "Godot", clips, ours, "length");
            assert_eq!(theirs["loop"], false, "{name} {} loops", ours.name);
            assert_eq!(
                theirs["tracks"].as_u64().unwrap() as usize,
                expected_tracks(ours),
                "{name} {}: tracks",
                ours.name
            );
        }
    }
}

/// The farthest any vertex of node i's mesh (in any key shape) lies from the node's origin, in
/// the node's frame; 0 for a node without a mesh.
fn mesh_reach(asset: &Asset, i: usize) -> f32 {
    let Some(mesh) = asset.nodes[i].mesh else {
        return 0.0;
    };
    let mut reach = 0.0f32;
    for prim in &asset.meshes[mesh].primitives {
        for (v, p) in prim.positions.iter().enumerate() {
            reach = reach.max(p.length());
            for (dp, _) in &prim.targets {
                reach = reach.max((*p + dp[v]).length());
            }
        }
    }
    reach
}

/// How far a vertex of node i can be from where our sampler puts it, given Godot's world
/// transform `g` (origin, then the basis columns): the origin's error plus the basis error
/// (Frobenius norm) times the mesh's reach.
fn vertex_error(g: &[f32], want: glam::Mat4, reach: f32) -> f32 {
    let origin = (glam::Vec3::from_slice(&g[0..3]) - want.w_axis.truncate()).length();
    let basis: f32 = [want.x_axis, want.y_axis, want.z_axis]
        .iter()
        .enumerate()
        .map(|(k, axis)| {
            (glam::Vec3::from_slice(&g[3 + 3 * k..6 + 3 * k]) - axis.truncate()).length_squared()
        })
        .sum();
    origin + basis.sqrt() * reach
}

/// The nodes whose motion in the clip is STEP only (the season-stage switches): Godot holds
/// their baked frames without interpolating (tools/godot/post_import.gd).
fn switched(clip: &gltf_reader::ClipData) -> BTreeSet<usize> {
    let motion = || clip.channels.iter().filter(|c| c.path != Path_::Weights);
    motion()
        .map(|c| c.node)
        .filter(|&n| {
            motion()
                .filter(|c| c.node == n)
                .all(|c| c.interpolation == Interp::Step)
        })
        .collect()
}

/// Our sampler's pose as Godot's import holds it: node motion sampled at Godot's baked frame
/// times and interpolated between them as Godot does (translation and scale linearly, rotation
/// by slerp; `switched` nodes hold the frame at or before t); morph weights, which Godot keeps
/// key for key, at t itself.
fn baked_pose(
    asset: &Asset,
    clip: &gltf_reader::ClipData,
    frames: &[f32],
    switched: &BTreeSet<usize>,
    t: f32,
) -> Pose {
    let exact = Pose::at(asset, Some(clip), t);
    let Some(k) = frames.windows(2).position(|f| f[0] <= t && t <= f[1]) else {
        return exact;
    };
    let (t0, t1) = (frames[k], frames[k + 1]);
    let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    let (a, b) = (
        Pose::at(asset, Some(clip), t0),
        Pose::at(asset, Some(clip), t1),
    );
    let mut pose = Pose {
        translation: a
            .translation
            .iter()
            .zip(&b.translation)
            .map(|(p, q)| p.lerp(*q, s))
            .collect(),
        rotation: a
            .rotation
            .iter()
            .zip(&b.rotation)
            .map(|(p, q)| p.slerp(*q, s))
            .collect(),
        scale: a
            .scale
            .iter()
            .zip(&b.scale)
            .map(|(p, q)| p.lerp(*q, s))
            .collect(),
        weights: exact.weights,
    };
    let held = if t >= t1 { &b } else { &a };
    for &i in switched {
        pose.translation[i] = held.translation[i];
        pose.rotation[i] = held.rotation[i];
        pose.scale[i] = held.scale[i];
    }
    pose
}

/// The worst errors of one clip of one plant, with where they happened: Godot against the
/// file baked at Godot's frames (`import_m`: what the import must get right), and against the
/// file itself (`file_m`: that plus what interpolating between baked frames loses), at any
/// sample and at samples on a baked frame (`on_frame_m`).
#[derive(Default, Debug)]
struct Worst {
    import_m: f32,
    import_at: String,
    file_m: f32,
    file_at: String,
    on_frame_m: f32,
    weight: f32,
    weight_at: String,
}

fn raise(worst: &mut f32, at: &mut String, err: f32, here: impl Fn() -> String) {
    if err > *worst {
        (*worst, *at) = (err, here());
    }
}

/// A plant's file with what the comparisons need: Godot's name for each node and how far each
/// node's mesh reaches.
struct Plant {
    name: &'static str,
    asset: Asset,
    by_godot_name: BTreeMap<String, usize>,
    reach: Vec<f32>,
}

impl Plant {
    fn load(name: &'static str) -> Plant {
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let by_godot_name: BTreeMap<String, usize> = (0..asset.nodes.len())
            .map(|i| (godot_name(&asset, i), i))
            .collect();
        assert_eq!(
            by_godot_name.len(),
            asset.nodes.len(),
            "{name}: names stay unique"
        );
        let reach = (0..asset.nodes.len())
            .map(|i| mesh_reach(&asset, i))
            .collect();
        Plant {
            name,
            asset,
            by_godot_name,
            reach,
        }
    }
}

/// How many node transforms (all, on baked frames) and weights a comparison saw.
#[derive(Default)]
struct Counts {
    transforms: usize,
    on_frame: usize,
    weights: usize,
}

/// Compares what check.gd sampled of one clip with our sampler, raising `w` and `n`.
fn compare_clip(plant: &Plant, theirs: &Value, w: &mut Worst, n: &mut Counts) {
    let (name, asset) = (plant.name, &plant.asset);
    let clip_name = theirs["name"].as_str().unwrap();
    let clip = asset.clip(clip_name).unwrap();
    let frames = floats(&theirs["frames"]);
    let switches = switched(clip);
    let nearest: BTreeSet<&str> = strings(&theirs["nearest"]).collect();
    let want: BTreeSet<String> = switches.iter().map(|&i| godot_name(asset, i)).collect();
    assert_eq!(
        nearest,
        want.iter().map(String::as_str).collect(),
        "{name} {clip_name}: switch tracks held without interpolating"
    );
    for sample in theirs["samples"].as_array().unwrap() {
        let t = sample["t"].as_f64().unwrap() as f32;
        let exact = Pose::at(asset, Some(clip), t);
        let file = exact.world(asset);
        let baked = baked_pose(asset, clip, &frames, &switches, t).world(asset);
        let is_frame = frames.iter().any(|f| (f - t).abs() < 1e-6);
        for (node, &i) in &plant.by_godot_name {
            let g = floats(&sample["transforms"][node.as_str()]);
            let here = || format!("{node} t={t:.4}");
            let file_err = vertex_error(&g, file[i], plant.reach[i]);
            let import_err = vertex_error(&g, baked[i], plant.reach[i]);
            raise(&mut w.import_m, &mut w.import_at, import_err, here);
            raise(&mut w.file_m, &mut w.file_at, file_err, here);
            if is_frame {
                w.on_frame_m = w.on_frame_m.max(file_err);
                n.on_frame += 1;
            }
            n.transforms += 1;
            if exact.weights[i].is_empty() {
                continue;
            }
            let got = floats(&sample["weights"][node.as_str()]);
            assert_eq!(got.len(), exact.weights[i].len(), "{name}: {node} shapes");
            for (g, ours) in got.iter().zip(&exact.weights[i]) {
                raise(&mut w.weight, &mut w.weight_at, (g - ours).abs(), here);
                n.weights += 1;
            }
        }
    }
}

#[test]
fn godot_motion_matches_our_sampler_within_a_millimetre_in_every_clip() {
    let Some(run) = godot_or_skip("motion matches our sampler") else {
        return;
    };
    let mut n = Counts::default();
    let mut worst: BTreeMap<(String, String), Worst> = BTreeMap::new();
    for name in SPECIES {
        let plant = Plant::load(name);
        for theirs in run.results[name]["clips"].as_array().unwrap() {
            let clip = theirs["name"].as_str().unwrap().to_string();
            let w = worst.entry((name.to_string(), clip)).or_default();
            compare_clip(&plant, theirs, w, &mut n);
        }
    }
    let Counts {
        transforms,
        on_frame,
        weights,
    } = n;
    let mut table = String::new();
    for ((name, clip), w) in &worst {
        table += &format!(
            "  {name:9} {clip:12} import {:.1e} m ({}), file {:.1e} m ({}), on frames {:.1e} m, \
             weight {:.1e} ({})\n",
            w.import_m, w.import_at, w.file_m, w.file_at, w.on_frame_m, w.weight, w.weight_at
        );
    }
    let _ = writeln!(
        std::io::stderr(),
        "tests/godot.rs: {transforms} node transforms ({on_frame} on baked frames) and {weights} \
         weights compared (import {:.1} s, check {:.1} s); worst vertex error per clip:\n{table}",
        run.import_s,
        run.check_s
    );
    // Five plants × six clips × 22 times × every node.
    assert_eq!(worst.len(), 5 * 6, "plants × clips sampled");
    assert!(
        transforms > 5 * 6 * 22 * 25,
        "{transforms} transforms compared"
    );
    assert!(
        on_frame > 5 * 6 * 10 * 25,
        "{on_frame} transforms on baked frames"
    );
    assert!(weights > 5 * 6 * 22 * 10, "{weights} weights compared");
    for ((name, clip), w) in &worst {
        assert!(
            w.import_m < POSITION_TOLERANCE_M
                && w.on_frame_m < POSITION_TOLERANCE_M
                && w.weight < WEIGHT_TOLERANCE,
            "{name} {clip}: {w:?}\n{table}"
        );
    }
}

/// The key times of node i's STEP channels in the clip.
fn switch_times(clip: &gltf_reader::ClipData, i: usize) -> Vec<f32> {
    clip.channels
        .iter()
        .filter(|c| c.node == i && c.path != Path_::Weights)
        .flat_map(|c| c.times.iter().copied())
        .collect()
}

/// A world transform as Godot reports it: origin, then the basis columns.
fn godot_layout(m: glam::Mat4) -> Vec<f32> {
    [m.w_axis, m.x_axis, m.y_axis, m.z_axis]
        .iter()
        .flat_map(|v| v.truncate().to_array())
        .collect()
}

/// What resampling one clip at Godot's frames loses against the file: the worst vertex error
/// at the frame intervals' midpoints (with where), the intervals measured, and the switches
/// skipped (a switch lands on the first frame at or after its time, up to 1/fps late).
fn resampling_loss(
    plant: &Plant,
    clip: &gltf_reader::ClipData,
    frames: &[f32],
) -> (f32, String, usize, usize) {
    let asset = &plant.asset;
    let switches = switched(clip);
    let times: BTreeMap<usize, Vec<f32>> = switches
        .iter()
        .map(|&i| (i, switch_times(clip, i)))
        .collect();
    let (mut worst, mut at, mut late_switches) = (0.0f32, String::new(), 0);
    for f in frames.windows(2) {
        let t = 0.5 * (f[0] + f[1]);
        let file = Pose::at(asset, Some(clip), t).world(asset);
        let baked = baked_pose(asset, clip, frames, &switches, t).world(asset);
        for i in 0..asset.nodes.len() {
            let switching = times
                .get(&i)
                .is_some_and(|ts| ts.iter().any(|&s| f[0] < s && s <= f[1]));
            if switching {
                late_switches += 1;
                continue;
            }
            let err = vertex_error(&godot_layout(baked[i]), file[i], plant.reach[i]);
            raise(&mut worst, &mut at, err, || {
                format!("{} t={t:.4}", asset.nodes[i].name)
            });
        }
    }
    (worst, at, frames.len().saturating_sub(1), late_switches)
}

#[test]
fn resampling_at_the_import_fps_loses_under_two_centimetres_between_frames() {
    // Godot resamples node motion at the import's animation/fps and interpolates between those
    // frames; the test above shows it holds exactly that. Here what that resampling loses
    // against the file is measured densely with our own sampler: at every frame interval's
    // midpoint (where linear interpolation errs most), every node of every clip.
    let Some(run) = godot_or_skip("resampling loss") else {
        return;
    };
    let (mut intervals, mut late_switches) = (0, 0);
    let mut table = String::new();
    let mut worst_all = 0.0f32;
    for name in SPECIES {
        let plant = Plant::load(name);
        for theirs in run.results[name]["clips"].as_array().unwrap() {
            let clip_name = theirs["name"].as_str().unwrap();
            let clip = plant.asset.clip(clip_name).unwrap();
            let frames = floats(&theirs["frames"]);
            let (worst, at, measured, late) = resampling_loss(&plant, clip, &frames);
            (intervals, late_switches) = (intervals + measured, late_switches + late);
            worst_all = worst_all.max(worst);
            table += &format!(
                "  {name:9} {clip_name:12} {:5} frames, worst {worst:.2e} m ({at})\n",
                frames.len()
            );
        }
    }
    let _ = writeln!(
        std::io::stderr(),
        "tests/godot.rs: resampling loss over {intervals} baked frame intervals \
         ({late_switches} switches land up to one frame late):\n{table}"
    );
    assert!(intervals > 5 * 1000, "{intervals} intervals");
    assert!(
        worst_all < RESAMPLING_LOSS_LIMIT_M,
        "the import's animation/fps is too low for this motion:\n{table}"
    );
}

/// The sRGB encoding of a linear channel (Godot shows glTF's linear colour factors so).
fn srgb(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// Checks Godot's material on node i against ours: its name and file (the plant's own), its
/// albedo, and for a textured one the texture's place and texels.
fn check_material(plant: &Plant, i: usize, theirs: &Value) {
    let (name, asset) = (plant.name, &plant.asset);
    let node = &asset.nodes[i];
    let mesh = &asset.meshes[node.mesh.unwrap()];
    let ours = &asset.materials[mesh.primitives[0].material.unwrap()];
    assert_eq!(theirs["name"], ours.name.as_str(), "{name}: {}", node.name);
    let path = theirs["path"].as_str().unwrap();
    assert!(
        path.starts_with(&format!("res://{name}_")),
        "{name}: {} uses {path}",
        node.name
    );
    let albedo = floats(&theirs["albedo"]);
    for c in 0..3 {
        assert!(
            (albedo[c] - srgb(ours.base_colour[c])).abs() < COLOUR_TOLERANCE,
            "{name}: {} albedo {albedo:?} vs ours {:?} (linear)",
            node.name,
            ours.base_colour
        );
    }
    let Some(texture) = ours.texture else { return };
    let texture_path = theirs["texture_path"].as_str().unwrap();
    assert!(
        texture_path.starts_with(path),
        "{name}: {} texture {texture_path} outside its material {path}",
        node.name
    );
    let image_index = asset.texture_images[texture];
    let image = &asset.images[image_index];
    let tolerance = COLOUR_TOLERANCE
        + if is_jpeg(name, image_index) {
            JPEG_DECODER_SPREAD
        } else {
            0.0
        };
    let texels = theirs["texels"].as_array().unwrap();
    assert_eq!(texels.len(), 16, "{name}: {} texels", node.name);
    for texel in texels {
        let v = floats(texel);
        let want = image.get_pixel(v[0] as u32, v[1] as u32);
        for c in 0..3 {
            assert!(
                (v[2 + c] - want[c] as f32 / 255.0).abs() < tolerance,
                "{name}: {} texel {v:?} vs ours {want:?}",
                node.name
            );
        }
    }
}

/// Whether image `index` of the species' file is stored as JPEG (lossy: decoders may differ).
fn is_jpeg(name: &str, index: usize) -> bool {
    let doc = gltf::Gltf::open(glb(name)).unwrap();
    let image = doc.images().nth(index).unwrap();
    matches!(
        image.source(),
        gltf::image::Source::View {
            mime_type: "image/jpeg",
            ..
        }
    )
}

#[test]
fn two_species_in_one_godot_project_keep_their_own_materials() {
    let Some(run) = godot_or_skip("species keep their own materials") else {
        return;
    };
    // All five share the project; the tulip and the lotus are the pair that collided when
    // every file named its receptacle material `receptacle` (the lotus's won in both).
    let mut checked = 0;
    for name in SPECIES {
        let plant = Plant::load(name);
        let materials = run.results[name]["materials"].as_object().unwrap();
        for (i, node) in plant.asset.nodes.iter().enumerate() {
            if node.mesh.is_some() {
                check_material(&plant, i, &materials[&godot_name(&plant.asset, i)]);
                checked += 1;
            }
        }
    }
    assert!(checked > 5 * 20, "{checked} mesh nodes checked");
    // The tulip's receptacle is hidden now (no node): the lily's and the
    // lotus's, of different colours, stand in for the pair.
    // The receptacle of each plant's first flower (`receptacle` or `flower.0.receptacle`).
    let receptacle = |name: &'static str| {
        let plant = Plant::load(name);
        let table = florigen::species::load(&table_path(name)).unwrap();
        let first = (!table.single_flower()).then_some(0);
        let node = plant
            .asset
            .node(&florigen::names::in_flower(first, "receptacle"))
            .unwrap_or_else(|| panic!("{name}: no receptacle"));
        let godot = godot_name(&plant.asset, node);
        floats(&run.results[name]["materials"][godot.as_str()]["albedo"])
    };
    assert_ne!(
        receptacle("lily"),
        receptacle("lotus"),
        "lily and lotus receptacles"
    );
}
