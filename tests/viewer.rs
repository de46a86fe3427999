//! `florigen view`: the page in headless Chromium (tools/clients/viewer_check.mjs) plays a clip,
//! follows edits of the table and shows its errors; raw HTTP requests check that only the fixed
//! routes are served, to loopback hosts only; the vendored three.js is the pinned package.

mod common;
use common::*;
use florigen::gltf_reader;
use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

/// Longest wait for the viewer's first model (a build is ~1 s; the machine may be busy).
const FIRST_MODEL_TIMEOUT: Duration = Duration::from_secs(120);

/// A running `florigen view`, ended when dropped; its stdout lines arrive on `lines`.
struct Viewer {
    child: Child,
    port: u16,
    lines: Receiver<String>,
}

impl Viewer {
    fn start(input: &Path) -> Viewer {
        Viewer::start_in(input.as_os_str(), &repo())
    }

    fn start_in(input: &std::ffi::OsStr, folder: &Path) -> Viewer {
        let mut child = florigen()
            .current_dir(folder)
            .arg("view")
            .arg(input)
            .args(["--port", "0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start florigen view");
        let (send, lines) = mpsc::channel();
        let stdout = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = send.send(line);
            }
        });
        let first = lines
            .recv_timeout(Duration::from_secs(30))
            .expect("florigen view prints its URL");
        let port = first
            .split("http://127.0.0.1:")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no 127.0.0.1 URL in {first:?}"));
        Viewer { child, port, lines }
    }

    fn url(&self) -> String {
        format!("http://127.0.0.1:{}/", self.port)
    }

    /// One raw request; returns the status code and the body.
    fn request(&self, head: &str) -> (u16, Vec<u8>) {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port)).expect("connect");
        stream.write_all(head.as_bytes()).unwrap();
        let mut reply = Vec::new();
        stream.read_to_end(&mut reply).unwrap();
        let split = reply
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("a response head");
        let status = String::from_utf8_lossy(&reply[9..12]).parse().unwrap();
        (status, reply[split + 4..].to_vec())
    }

    fn get(&self, path: &str) -> (u16, Vec<u8>) {
        self.request(&format!(
            "GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n",
            self.port
        ))
    }

    fn status(&self) -> Value {
        serde_json::from_slice(&self.get("/status").1).unwrap()
    }

    fn wait_for_model(&self) -> Value {
        let started = Instant::now();
        loop {
            let status = self.status();
            if status["model_version"].as_u64().unwrap() >= 1 {
                return status;
            }
            assert!(
                started.elapsed() < FIRST_MODEL_TIMEOUT,
                "no model: {status}"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The lines printed so far, after giving the last events a moment to arrive.
    fn printed(&self) -> Vec<String> {
        std::thread::sleep(Duration::from_millis(500));
        self.lines.try_iter().collect()
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn need_chromium_and_clients() {
    assert!(
        Path::new("/usr/bin/chromium").exists() && repo().join("tools/clients/node_modules/playwright-core").exists(),
        "chromium or playwright-core missing: run scripts/setup.sh (the README's test command does)"
    );
}

/// Runs tools/clients/viewer_check.mjs on the viewer's page; its steps, after checking that
/// the page had no errors and fetched nothing from elsewhere.
fn page_check(viewer: &Viewer, table_or_glb_flag: &str) -> Vec<Value> {
    let out = std::process::Command::new("node")
        .arg(repo().join("tools/clients/viewer_check.mjs"))
        .arg(viewer.url())
        .arg(table_or_glb_flag)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let steps: Vec<Value> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("FLORIGEN_RESULT "))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let end = step(&steps, "end");
    assert_eq!(
        end["errors"],
        Value::Array(vec![]),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        end["foreign"],
        Value::Array(vec![]),
        "requests off the viewer"
    );
    steps
}

fn step<'a>(steps: &'a [Value], name: &str) -> &'a Value {
    steps
        .iter()
        .find(|s| s["step"] == name)
        .unwrap_or_else(|| panic!("the page check did not reach step {name}: {steps:#?}"))
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, got {v}"))
}

#[test]
fn the_page_plays_a_clip_follows_table_edits_and_shows_errors() {
    need_chromium_and_clients();
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("tulip.json");
    std::fs::copy(table_path("tulip"), &table).unwrap();
    let viewer = Viewer::start(&table);
    viewer.wait_for_model();
    let model = dir.path().join("served.glb");
    std::fs::write(&model, viewer.get("/model.glb").1).unwrap();
    let asset = gltf_reader::load(&model).expect("the served model is a valid glb");

    let steps = page_check(&viewer, table.to_str().unwrap());
    assert_eq!(steps.len(), 10, "every step reported: {steps:#?}");

    check_clips_and_playback(&steps, &asset);
    check_edit_error_and_mend(&steps, &table);

    let printed = viewer.printed();
    let rebuilt = printed.iter().filter(|l| l.contains(" rebuilt")).count();
    assert!(
        rebuilt >= 3,
        "one line per rebuild (edit, mend, wind): {printed:#?}"
    );
    assert!(
        printed
            .iter()
            .any(|l| l.starts_with("build failed") && l.contains("stem.segments[0].height_m")),
        "the failed build is printed: {printed:#?}"
    );
    let mut beside: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    beside.sort();
    assert_eq!(
        beside,
        ["served.glb", "tulip.json"],
        "the viewer writes nothing beside the table"
    );
    eprintln!("viewer page test: {:.1} s", started.elapsed().as_secs_f64());
}

/// Clip names and durations as florigen's reader sees them; play, pause, scrub and loop.
fn check_clips_and_playback(steps: &[Value], asset: &gltf_reader::Asset) {
    let load = step(steps, "load");
    let clips = load["clips"].as_array().unwrap();
    assert_eq!(clips.len(), asset.clips.len());
    for (page, ours) in clips.iter().zip(&asset.clips) {
        assert_eq!(page["name"], ours.name.as_str());
        assert!((f64_of(&page["duration"]) - ours.duration() as f64).abs() < 1e-4);
    }
    assert_eq!(load["options"].as_array().unwrap().len(), asset.clips.len());

    let play = step(steps, "play");
    assert_eq!(play["clip"], "fall_breeze");
    let petals = asset
        .nodes
        .iter()
        .filter(|n| n.name.starts_with("petal."))
        .count();
    assert_eq!(play["petals"].as_u64().unwrap() as usize, petals);
    let advanced = f64_of(&play["t1"]) - f64_of(&play["t0"]);
    assert!(
        advanced > 0.5,
        "2 s of playing advanced the clip {advanced} s"
    );
    assert!(
        f64_of(&play["moved"]) > 0.05,
        "a falling petal moved {} m",
        play["moved"]
    );

    let pause = step(steps, "pause");
    assert_eq!(pause["ta"], pause["tb"], "paused time stays");
    assert_eq!(pause["playing"], false);
    assert!((f64_of(&step(steps, "scrub")["time"]) - 1.25).abs() < 1e-9);

    let looped = step(steps, "loop");
    let (duration, from) = (f64_of(&looped["duration"]), f64_of(&looped["from"]));
    assert!(
        f64_of(&looped["on"]["time"]) < from && looped["on"]["playing"] == true,
        "loop on wraps past the end: {looped}"
    );
    assert!(
        (f64_of(&looped["off"]["time"]) - duration).abs() < 1e-4
            && looped["off"]["playing"] == false,
        "loop off stops at the end: {looped}"
    );
}

/// The table edit moves the flower up, a broken table shows its error (and keeps the model),
/// the mended one clears it, and the wind choice rebuilds.
fn check_edit_error_and_mend(steps: &[Value], table: &Path) {
    let edit = step(steps, "edit");
    // The top segment grew by 0.1 m; the flower rises by 0.1·cos(the segment's tilt), and the
    // tulip's stem leans less than 8° (cos 8° = 0.990). The page measured it in `bloom`, where
    // the stem stands at rest, so the upper bound is exact.
    let dy = f64_of(&edit["dy"]);
    assert!(
        (0.099..=0.1 + 1e-6).contains(&dy),
        "the flower rose {dy} m, expected 0.1 m"
    );
    assert_eq!(edit["clip"], "bloom", "the clip survives a reload");
    eprintln!(
        "viewer: save -> page shows the edit: {} ms",
        edit["latency_ms"]
    );

    let broken = step(steps, "break");
    let error = broken["error"].as_str().unwrap();
    for part in [
        table.display().to_string().as_str(),
        "stem.segments[0].height_m",
        "must be > 0",
    ] {
        assert!(
            error.contains(part),
            "the page's error names {part}: {error}"
        );
    }
    assert_eq!(broken["visible"], true);
    assert_eq!(
        broken["version"], broken["before"],
        "the last good model stays"
    );
    eprintln!(
        "viewer: save -> page shows the error: {} ms",
        broken["latency_ms"]
    );

    let mend = step(steps, "mend");
    assert_eq!(mend["error"], "");
    assert!(f64_of(&mend["dy"]).abs() < 1e-6, "the flower is back");
    let wind = step(steps, "wind");
    assert_eq!(wind["wind"], "calm");
    assert_eq!(wind["disabled"], false);
}

#[test]
fn only_the_fixed_routes_are_served_to_loopback_hosts_and_a_glb_keeps_its_wind() {
    let dir = tempfile::tempdir().unwrap();
    let built = florigen()
        .args(["build", "tulip", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(built.status.success());
    let file = dir.path().join("tulip.glb");
    let viewer = Viewer::start(&file);
    let status = viewer.wait_for_model();
    assert_eq!(status["source"], "glb");
    assert_eq!(status["wind_fixed"], true);
    assert_eq!(
        viewer.get("/model.glb"),
        (200, std::fs::read(&file).unwrap())
    );

    let (code, page) = viewer.get("/");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&page).contains("/viewer.js"));
    let vendored = repo().join("assets/viewer/three/build/three.module.js");
    assert_eq!(
        viewer.get("/three/build/three.module.js"),
        (200, std::fs::read(vendored).unwrap())
    );
    let refused = [
        "/../Cargo.toml",
        "/three/../../Cargo.toml",
        "/three/build/../../../../etc/passwd",
        "/%2e%2e/%2e%2e/Cargo.toml",
        "/three/build/",
        "/assets/viewer/index.html",
        "//etc/passwd",
    ];
    for path in refused {
        assert_eq!(viewer.get(path).0, 404, "{path}");
    }
    let port = viewer.port;
    let cases = [
        (
            format!("GET / HTTP/1.1\r\nHost: evil.example:{port}\r\n\r\n"),
            403,
        ),
        ("GET / HTTP/1.1\r\n\r\n".to_string(), 403),
        ("garbage\r\n\r\n".to_string(), 400),
        (
            "GET ../Cargo.toml HTTP/1.1\r\nHost: localhost\r\n\r\n".to_string(),
            400,
        ),
        (
            "POST / HTTP/1.1\r\nHost: localhost\r\n\r\n".to_string(),
            405,
        ),
        (
            "DELETE /model.glb HTTP/1.1\r\nHost: localhost\r\n\r\n".to_string(),
            405,
        ),
        (
            "POST /wind?name=gale HTTP/1.1\r\nHost: localhost\r\n\r\n".to_string(),
            400,
        ),
        (
            "POST /wind?name=calm HTTP/1.1\r\nHost: localhost\r\n\r\n".to_string(),
            409,
        ),
        (
            "POST /wind?name=calm HTTP/1.1\r\nHost: localhost\r\nOrigin: http://evil.example\r\n\r\n".to_string(),
            403,
        ),
        (
            format!(
                "GET / HTTP/1.1\r\nHost: localhost\r\nX: {}\r\n\r\n",
                "a".repeat(20_000)
            ),
            400,
        ),
    ];
    for (head, expected) in &cases {
        let shown: String = head.chars().take(60).collect();
        assert_eq!(viewer.request(head).0, *expected, "{shown:?}");
    }
    assert_eq!(cases.len() + refused.len(), 17);
    // The page says the wind is fixed and plays the file.
    need_chromium_and_clients();
    let steps = page_check(&viewer, "--glb");
    let page = step(&steps, "glb");
    assert!(
        page["note"]
            .as_str()
            .unwrap()
            .contains("the wind is fixed in a .glb"),
        "{page}"
    );
    assert_eq!(page["disabled"], true, "no wind choice for a .glb");
    assert_eq!(page["playing"], true);
    assert!(f64_of(&page["time"]) > 0.0);

    let printed = viewer.printed();
    assert!(
        printed.len() == 1 && printed[0].starts_with("model 1: ") && printed[0].contains("loaded"),
        "one line, the file loaded once: {printed:?}"
    );
}

#[test]
fn a_missing_input_or_a_taken_port_is_refused_with_a_message() {
    let out = florigen()
        .args(["view", "no/such/rose.json", "--port", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no/such/rose.json") && stderr.contains("no such file"),
        "{stderr}"
    );

    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let out = florigen()
        .args(["view", "tulip", "--port", &port])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("cannot listen on 127.0.0.1:{port}"))
            && stderr.contains("--port 0"),
        "{stderr}"
    );
}

#[test]
fn vendored_three_matches_the_pinned_package() {
    let installed = repo().join("tools/clients/node_modules/three");
    assert!(installed.exists(), "three.js missing: run scripts/setup.sh");
    let files = [
        "LICENSE",
        "build/three.module.js",
        "build/three.core.js",
        "examples/jsm/loaders/GLTFLoader.js",
        "examples/jsm/utils/BufferGeometryUtils.js",
        "examples/jsm/utils/SkeletonUtils.js",
        "examples/jsm/controls/OrbitControls.js",
    ];
    for file in files {
        let vendored = std::fs::read(repo().join("assets/viewer/three").join(file)).unwrap();
        assert!(
            vendored == std::fs::read(installed.join(file)).unwrap(),
            "assets/viewer/three/{file} differs from the pinned three (see its README)"
        );
    }
    assert_eq!(files.len(), 7);
}

#[test]
fn a_bundled_species_is_shown_from_any_folder() {
    let elsewhere = tempfile::tempdir().unwrap();
    let viewer = Viewer::start_in("lotus".as_ref(), elsewhere.path());
    let status = viewer.wait_for_model();
    assert_eq!(status["source"], "bundled");
    assert_eq!(status["name"], "lotus");
    assert_eq!(status["error"], Value::Null);
    let model = elsewhere.path().join("lotus.glb");
    std::fs::write(&model, viewer.get("/model.glb").1).unwrap();
    let asset = gltf_reader::load(&model).expect("a valid glb");
    assert_eq!(asset.nodes[asset.roots[0]].name, "lotus");
    let printed = viewer.printed();
    assert!(
        printed.len() == 1 && printed[0].contains("(bundled) rebuilt"),
        "{printed:?}"
    );
}
