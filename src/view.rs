//! `florigen view`: a local web page that plays a plant in three.js while its table is edited.
//!
//! It owns three small parts. A watcher thread polls the input file and, for a table, rebuilds
//! it with the library's pipeline into memory (nothing is written, least of all `out/`) whenever
//! its content changes or the page asks for another lifecycle wind; a `.glb` is reloaded as it
//! is. A tiny HTTP/1.1 server on 127.0.0.1 (std::net, one short-lived thread per connection,
//! `Connection: close`: the page makes a few requests a second, so an HTTP crate or an async
//! runtime would cost more build time than it saves) serves a fixed set of routes: the page,
//! the three.js modules vendored in `assets/viewer/three` and embedded in the binary (so an
//! installed binary works with no repository and no network), the current model and its status
//! as JSON. Request paths are matched exactly, never mapped to files, so no path can reach the
//! disk; requests whose `Host` is not a loopback name are refused (a page elsewhere cannot reach
//! it by DNS rebinding), and so is a wind POST from another origin.

use crate::build::{self, BuildConfig};
use crate::physics::Beaufort;
use crate::species::{self, source::Origin, TableSource};
use std::borrow::Cow;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// How often the watcher looks at the input file (an edit shows about this much later, plus the
/// build time).
pub const POLL_INTERVAL: Duration = Duration::from_millis(250);
/// How long a changed file must stay the same before it is rebuilt.
pub const SETTLE: Duration = Duration::from_millis(60);
/// Longest request head (request line and headers) accepted, bytes; the page's are ~500.
pub const MAX_REQUEST_HEAD: u64 = 16 * 1024;
/// How long a client may take to send its request before the connection is dropped.
pub const READ_TIMEOUT: Duration = Duration::from_secs(10);
/// How long a refused client gets to finish sending before the connection closes.
pub const LINGER: Duration = Duration::from_secs(1);
/// The default port of `florigen view` (0 asks the system for a free one).
pub const DEFAULT_PORT: u16 = 8417;

const JS: &str = "text/javascript; charset=utf-8";

/// The fixed routes of static content: request path, content type, bytes.
const STATIC_ROUTES: [(&str, &str, &[u8]); 8] = [
    (
        "/",
        "text/html; charset=utf-8",
        include_bytes!("../assets/viewer/index.html"),
    ),
    (
        "/viewer.js",
        JS,
        include_bytes!("../assets/viewer/viewer.js"),
    ),
    (
        "/three/build/three.module.js",
        JS,
        include_bytes!("../assets/viewer/three/build/three.module.js"),
    ),
    (
        "/three/build/three.core.js",
        JS,
        include_bytes!("../assets/viewer/three/build/three.core.js"),
    ),
    (
        "/three/examples/jsm/loaders/GLTFLoader.js",
        JS,
        include_bytes!("../assets/viewer/three/examples/jsm/loaders/GLTFLoader.js"),
    ),
    (
        "/three/examples/jsm/utils/BufferGeometryUtils.js",
        JS,
        include_bytes!("../assets/viewer/three/examples/jsm/utils/BufferGeometryUtils.js"),
    ),
    (
        "/three/examples/jsm/utils/SkeletonUtils.js",
        JS,
        include_bytes!("../assets/viewer/three/examples/jsm/utils/SkeletonUtils.js"),
    ),
    (
        "/three/examples/jsm/controls/OrbitControls.js",
        JS,
        include_bytes!("../assets/viewer/three/examples/jsm/controls/OrbitControls.js"),
    ),
];

/// What the page shows.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// A species table: rebuilt whenever it changes (a file) or the page picks another wind.
    Table(TableSource),
    /// A built file: reloaded when it changes; its lifecycle wind is fixed in it.
    Glb(PathBuf),
}

impl Source {
    /// A `.glb` path, or a table path or species name resolved as `build` resolves them (a
    /// name is a bundled table unless `species_dir` is given).
    pub fn from_input(input: &str, species_dir: Option<&Path>) -> Result<Source, ViewError> {
        let refuse = |message: String| ViewError::Input {
            input: input.to_string(),
            message,
        };
        if input.to_ascii_lowercase().ends_with(".glb") {
            let path = PathBuf::from(input);
            if !path.is_file() {
                return Err(refuse(format!("no such file ({})", path.display())));
            }
            return Ok(Source::Glb(path));
        }
        let table = species::source::resolve(&[input.to_string()], species_dir)
            .map_err(|e| refuse(e.to_string()))?
            .remove(0);
        if let Origin::File(path) = &table.origin {
            if !path.is_file() {
                return Err(refuse(format!(
                    "no such file ({}); give a species table (.json), a species name or a .glb",
                    path.display()
                )));
            }
        }
        Ok(Source::Table(table))
    }

    /// The file name shown and printed.
    pub fn label(&self) -> PathBuf {
        match self {
            Source::Table(table) => table.label(),
            Source::Glb(path) => path.clone(),
        }
    }

    fn name(&self) -> String {
        match self {
            Source::Table(table) => table.name.clone(),
            Source::Glb(path) => build::species_name(path),
        }
    }

    /// What the watcher compares: the file's bytes (a bundled table never changes).
    fn content(&self) -> Result<Vec<u8>, String> {
        let path = match self {
            Source::Table(TableSource {
                origin: Origin::Bundled(text),
                ..
            }) => return Ok(text.as_bytes().to_vec()),
            Source::Table(TableSource {
                origin: Origin::File(path),
                ..
            })
            | Source::Glb(path) => path,
        };
        std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))
    }

    fn kind(&self) -> &'static str {
        match self {
            Source::Table(TableSource {
                origin: Origin::Bundled(_),
                ..
            }) => "bundled",
            Source::Table(_) => "table",
            Source::Glb(_) => "glb",
        }
    }
}

/// What `florigen view` was asked for.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    pub source: Source,
    /// Port on 127.0.0.1; 0 = any free port (the URL printed says which).
    pub port: u16,
    /// The lifecycle wind of the first build of a table (the page can change it).
    pub wind: Beaufort,
}

/// Why the viewer could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("{input}: {message}")]
    Input { input: String, message: String },
    #[error(
        "cannot listen on {address}: {source} (pick another --port, or --port 0 for a free one)"
    )]
    Bind {
        address: SocketAddr,
        source: std::io::Error,
    },
}

/// What the page sees: the current model, the last build's error, the wind.
#[derive(Debug)]
struct State {
    source: Source,
    /// The model shown and its version (bumped with every new model; 0 = none yet).
    model: Option<Arc<Vec<u8>>>,
    model_version: u64,
    /// The last build's or load's error; the last good model stays shown meanwhile.
    error: Option<String>,
    /// The wind of the model shown, and the one the page asked for.
    wind: Beaufort,
    wanted_wind: Beaufort,
    building: bool,
}

type Shared = Arc<Mutex<State>>;

fn lock(shared: &Shared) -> MutexGuard<'_, State> {
    // A panic in a connection thread must not take the viewer down with a poisoned lock.
    shared
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Binds 127.0.0.1:port, prints the URL, starts the watcher and serves until the process ends
/// (Ctrl-C).
pub fn serve(options: &ViewOptions) -> Result<(), ViewError> {
    let listener = bind(options.port)?;
    let address = listener.local_addr().map_err(|source| ViewError::Bind {
        address: SocketAddr::from((Ipv4Addr::LOCALHOST, options.port)),
        source,
    })?;
    println!(
        "florigen view: {} at http://{address}/ (Ctrl-C to stop)",
        options.source.label().display()
    );
    let shared: Shared = Arc::new(Mutex::new(State {
        source: options.source.clone(),
        model: None,
        model_version: 0,
        error: None,
        wind: options.wind,
        wanted_wind: options.wind,
        building: false,
    }));
    let watched = Arc::clone(&shared);
    std::thread::spawn(move || watch(&watched));
    for stream in listener.incoming() {
        match stream {
            Ok(stream) => {
                let shared = Arc::clone(&shared);
                std::thread::spawn(move || handle_connection(stream, &shared));
            }
            Err(e) => eprintln!("florigen view: connection failed: {e}"),
        }
    }
    Ok(())
}

/// Listens on the loopback address only: the viewer is for the person at this machine.
pub fn bind(port: u16) -> Result<TcpListener, ViewError> {
    let address = SocketAddr::from((Ipv4Addr::LOCALHOST, port));
    TcpListener::bind(address).map_err(|source| ViewError::Bind { address, source })
}

/// Polls the input; rebuilds (table) or reloads (.glb) when its content or the wanted wind
/// changes. Content, not mtime, decides: an editor's save within one timestamp tick still counts.
fn watch(shared: &Shared) {
    let source = lock(shared).source.clone();
    let mut seen: Option<(Result<Vec<u8>, String>, Beaufort)> = None;
    loop {
        let wanted = lock(shared).wanted_wind;
        let current = (source.content(), wanted);
        if seen.as_ref() != Some(&current) && settled(&source, &current.0) {
            lock(shared).building = true;
            let started = Instant::now();
            let outcome = match (&current.0, &source) {
                (Err(e), _) => Err(e.clone()),
                (Ok(_), Source::Table(table)) => rebuild(table, wanted),
                (Ok(_), Source::Glb(file)) => reload(file),
            };
            publish(shared, outcome, wanted, started.elapsed());
            seen = Some(current);
        }
        std::thread::sleep(POLL_INTERVAL);
    }
}

/// An editor that truncates then writes can be caught mid-save: act on content only once it
/// reads the same again a moment later.
fn settled(source: &Source, content: &Result<Vec<u8>, String>) -> bool {
    std::thread::sleep(SETTLE);
    &source.content() == content
}

/// Builds the table with the library's pipeline, as `build` does (load and validate, plant
/// scene, glTF writer), and keeps the bytes in memory: nothing is written, least of all `out/`.
fn rebuild(table: &TableSource, wind: Beaufort) -> Result<Vec<u8>, String> {
    let config = BuildConfig {
        lifecycle_wind: wind,
        ..BuildConfig::default()
    };
    let parsed = table.load().map_err(|e| e.to_string())?;
    let config = config.for_table(&parsed);
    let label = table.label();
    let (scene, _falls, _timings) = build::plant_scene(&table.name, &parsed, &config)
        .map_err(|message| format!("{}: {message}", label.display()))?;
    crate::gltf_writer::to_glb_with(&scene, &config.write)
        .map_err(|e| format!("{}: {e}", label.display()))
}

/// Reads a built file, refusing one that is not a readable glTF binary.
fn reload(file: &Path) -> Result<Vec<u8>, String> {
    crate::gltf_reader::load(file).map_err(|e| e.to_string())?;
    std::fs::read(file).map_err(|e| format!("{}: cannot read: {e}", file.display()))
}

/// Stores a build's outcome for the page and prints one line about it.
fn publish(shared: &Shared, outcome: Result<Vec<u8>, String>, wind: Beaufort, took: Duration) {
    let mut state = lock(shared);
    state.building = false;
    let name = state.source.label().display().to_string();
    match outcome {
        Ok(bytes) => {
            state.model_version += 1;
            let what = match state.source {
                Source::Table(_) => format!("rebuilt, lifecycle wind {}", wind.name()),
                Source::Glb(_) => "loaded".to_string(),
            };
            println!(
                "model {}: {name} {what} in {:.2} s ({:.0} KiB)",
                state.model_version,
                took.as_secs_f64(),
                bytes.len() as f64 / 1024.0
            );
            state.model = Some(Arc::new(bytes));
            state.error = None;
            state.wind = wind;
        }
        Err(message) => {
            println!(
                "build failed in {:.2} s: {}",
                took.as_secs_f64(),
                message.replace('\n', "; ")
            );
            state.error = Some(message);
        }
    }
}

/// One HTTP response.
struct Response {
    status: u16,
    content_type: &'static str,
    body: Cow<'static, [u8]>,
}

impl Response {
    fn text(status: u16, message: &str) -> Response {
        Response {
            status,
            content_type: "text/plain; charset=utf-8",
            body: Cow::Owned(format!("{message}\n").into_bytes()),
        }
    }

    fn json(value: &serde_json::Value) -> Response {
        Response {
            status: 200,
            content_type: "application/json",
            body: Cow::Owned(value.to_string().into_bytes()),
        }
    }
}

/// The parts of a request the routes look at.
#[derive(Debug, PartialEq)]
struct Request {
    method: String,
    path: String,
    query: String,
    host: Option<String>,
    /// Sent by browsers with a POST: the page that made it.
    origin: Option<String>,
}

fn handle_connection(mut stream: TcpStream, shared: &Shared) {
    let _ = stream.set_read_timeout(Some(READ_TIMEOUT));
    let loopback_peer = stream.peer_addr().is_ok_and(|a| a.ip().is_loopback());
    let response = match read_request(&stream) {
        Err(response) => response,
        Ok(_) if !loopback_peer => Response::text(403, "only this machine may connect"),
        Ok(request) if !host_is_loopback(request.host.as_deref()) => Response::text(
            403,
            "refused: the Host header must be 127.0.0.1 or localhost",
        ),
        Ok(request) => route(&request, shared),
    };
    let _ = write_response(&mut stream, &response);
    // Read what the client may still be sending (a refused oversized head) before closing, so
    // the close does not reset the connection and lose the response on its way.
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(LINGER));
    let _ = std::io::copy(
        &mut (&stream).take(MAX_REQUEST_HEAD * 4),
        &mut std::io::sink(),
    );
}

/// Reads the request line and headers (bounded in size and time).
fn read_request(stream: &TcpStream) -> Result<Request, Response> {
    let bad = |why: &str| Response::text(400, &format!("bad request: {why}"));
    let mut reader = BufReader::new(stream.take(MAX_REQUEST_HEAD));
    let mut line = String::new();
    reader
        .read_line(&mut line)
        .map_err(|_| bad("unreadable request line"))?;
    let mut parts = line.split_whitespace();
    let (Some(method), Some(target), Some(version), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(bad("expected METHOD PATH HTTP/1.x"));
    };
    if !version.starts_with("HTTP/1.") || !target.starts_with('/') {
        return Err(bad("expected METHOD /PATH HTTP/1.x"));
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let mut request = Request {
        method: method.to_string(),
        path: path.to_string(),
        query: query.to_string(),
        host: None,
        origin: None,
    };
    loop {
        let mut header = String::new();
        match reader.read_line(&mut header) {
            Ok(0) => return Err(bad("headers end early or are too long")),
            Ok(_) if header.trim_end().is_empty() => return Ok(request),
            Ok(_) => {
                if let Some((name, value)) = header.split_once(':') {
                    let value = Some(value.trim().to_string());
                    match name.trim().to_ascii_lowercase().as_str() {
                        "host" => request.host = value,
                        "origin" => request.origin = value,
                        _ => {}
                    }
                }
            }
            Err(_) => return Err(bad("unreadable header")),
        }
    }
}

/// `127.0.0.1`, `localhost` or `[::1]`, with or without a port.
fn host_is_loopback(host: Option<&str>) -> bool {
    let Some(host) = host else { return false };
    let name = match host.rsplit_once(':') {
        Some((name, port)) if !name.ends_with(':') && port.chars().all(|c| c.is_ascii_digit()) => {
            name
        }
        _ => host,
    };
    matches!(name, "127.0.0.1" | "localhost" | "[::1]")
}

/// No Origin (not a browser) or an http:// origin on a loopback host.
fn origin_is_loopback(origin: Option<&str>) -> bool {
    origin.is_none_or(|o| host_is_loopback(o.strip_prefix("http://")))
}

/// The fixed routes; anything else is 404, a known path with the wrong method 405.
fn route(request: &Request, shared: &Shared) -> Response {
    let get = request.method == "GET";
    if let Some((_, content_type, body)) = STATIC_ROUTES.iter().find(|r| r.0 == request.path) {
        return if get {
            Response {
                status: 200,
                content_type,
                body: Cow::Borrowed(body),
            }
        } else {
            Response::text(405, "method not allowed")
        };
    }
    match (request.method.as_str(), request.path.as_str()) {
        ("GET", "/status") => Response::json(&status(&lock(shared))),
        ("GET", "/model.glb") => match lock(shared).model.clone() {
            Some(bytes) => Response {
                status: 200,
                content_type: "model/gltf-binary",
                body: Cow::Owned(bytes.as_ref().clone()),
            },
            None => Response::text(503, "no model yet (building, or the table has an error)"),
        },
        // Another site's page can send this POST (a form needs no preflight): only this page may.
        ("POST", "/wind") if !origin_is_loopback(request.origin.as_deref()) => {
            Response::text(403, "refused: only the viewer's page may choose the wind")
        }
        ("POST", "/wind") => choose_wind(&request.query, shared),
        ("GET", "/favicon.ico") => Response {
            status: 204,
            content_type: "image/x-icon",
            body: Cow::Borrowed(b""),
        },
        (_, "/status" | "/model.glb" | "/wind") => Response::text(405, "method not allowed"),
        _ => Response::text(404, "not found"),
    }
}

/// The page's view of the state.
fn status(state: &State) -> serde_json::Value {
    serde_json::json!({
        "source": state.source.kind(),
        "file": state.source.label().display().to_string(),
        "name": state.source.name(),
        "model_version": state.model_version,
        "error": state.error,
        "building": state.building,
        "wind": state.wind.name(),
        "wanted_wind": state.wanted_wind.name(),
        "wind_fixed": matches!(state.source, Source::Glb(_)),
    })
}

/// `POST /wind?name=calm|breeze|strong`: the watcher rebuilds a table with that lifecycle wind.
fn choose_wind(query: &str, shared: &Shared) -> Response {
    let name = query
        .split('&')
        .find_map(|pair| pair.strip_prefix("name="))
        .unwrap_or("");
    let Some(wind) = Beaufort::from_name(name) else {
        return Response::text(400, "wind must be calm, breeze or strong");
    };
    let mut state = lock(shared);
    if let Source::Glb(_) = state.source {
        return Response::text(
            409,
            "the lifecycle wind is fixed in a .glb: rebuild its table with --wind",
        );
    }
    state.wanted_wind = wind;
    Response::json(&status(&state))
}

fn write_response(stream: &mut TcpStream, response: &Response) -> std::io::Result<()> {
    let reason = match response.status {
        200 => "OK",
        204 => "No Content",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        409 => "Conflict",
        _ => "Service Unavailable",
    };
    let head = format!(
        "HTTP/1.1 {} {reason}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        response.status,
        response.content_type,
        response.body.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(&response.body)?;
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_host_names_pass() {
        let passes = ["127.0.0.1:8417", "localhost:80", "localhost", "[::1]:9"];
        let refused = ["evil.example:8417", "127.0.0.2", "", "localhost.evil:1"];
        for host in passes {
            assert!(host_is_loopback(Some(host)), "{host}");
        }
        for host in refused {
            assert!(!host_is_loopback(Some(host)), "{host}");
        }
        assert!(!host_is_loopback(None));
        assert_eq!(passes.len() + refused.len(), 8);
    }

    #[test]
    fn every_static_route_is_served_and_nothing_else() {
        let shared: Shared = Arc::new(Mutex::new(State {
            source: Source::Glb(PathBuf::from("x.glb")),
            model: None,
            model_version: 0,
            error: None,
            wind: Beaufort::Breeze,
            wanted_wind: Beaufort::Breeze,
            building: false,
        }));
        let get = |path: &str| Request {
            method: "GET".into(),
            path: path.into(),
            query: String::new(),
            host: Some("127.0.0.1".into()),
            origin: None,
        };
        for (path, _, body) in STATIC_ROUTES {
            let r = route(&get(path), &shared);
            assert_eq!((r.status, r.body.len()), (200, body.len()), "{path}");
        }
        for path in [
            "/../Cargo.toml",
            "/three/../../src/view.rs",
            "/three/",
            "/%2e%2e/x",
        ] {
            assert_eq!(route(&get(path), &shared).status, 404, "{path}");
        }
        assert_eq!(route(&get("/model.glb"), &shared).status, 503);
        let wind = Request {
            method: "POST".into(),
            path: "/wind".into(),
            query: "name=calm".into(),
            host: None,
            origin: Some("http://localhost:8417".into()),
        };
        assert_eq!(route(&wind, &shared).status, 409, "a .glb's wind is fixed");
    }
}
