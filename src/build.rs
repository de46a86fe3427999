//! The pipeline driver: species table → geometry → animation → scene → glTF writer → file.
//! One function per step, called in order by [`plant_scene`]; [`build_all`] runs it for each
//! requested species, keeps going past a failed one, and writes each file atomically (temporary
//! file, then rename) so a failed build never leaves a half-written or clobbered `.glb`.
//!
//! Order of the checks, cheapest first, so that a mistake is found before minutes of
//! simulation: the inputs (names, duplicate stems) and the output folder, then each table, then
//! its output path; previews are rendered from the encoded bytes before anything is renamed, so
//! a species is written completely or not at all. A panic inside one species (a bug a table
//! found) is caught and reported as that species' failure; the others still build.
//!
//! Parallelism: species are independent builds, the three winds of one species are
//! independent simulations, and a species' textures do not depend on its falls, so
//! [`build_all`] runs species, and [`plant_scene`] their winds beside their scene and textures,
//! as tasks on one pool of [`BuildConfig::jobs`] threads (rayon: nested tasks share one bounded,
//! work-stealing pool, which a hand-made `thread::scope` would have to reinvent). No task
//! shares mutable state and results are gathered in input order, so the bytes written do not
//! depend on the thread count.

use crate::animation::fall::{self, FallReport, FallSettings};
use crate::animation::flutter_contact::FlowerProxies;
use crate::animation::seasons::{self, SeasonTimes};
use crate::animation::{bloom, Clip};
use crate::geometry::bezier::Resolution;
use crate::geometry::plant;
use crate::names;
use crate::physics::Beaufort;
use crate::scene::{self, MaterialMode, Scene};
use crate::species::source::SourceError;
use crate::species::{self, SpeciesTable, TableError, TableSource};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// What to build and where; built by the CLI or directly by tests.
#[derive(Clone, Debug)]
pub struct BuildConfig {
    /// Species names or paths to table files; empty = every bundled table (or every table in
    /// `species_dir`).
    pub inputs: Vec<String>,
    /// Folder to look names up in instead of the tables bundled into the binary (`--species-dir`).
    pub species_dir: Option<PathBuf>,
    /// Folder the `.glb` files go to (default `out/`).
    pub out_dir: PathBuf,
    /// Tessellation of every petal and leaf patch.
    pub resolution: Resolution,
    /// Also render a contact sheet per clip into `out_dir/previews/<species>-<clip>.png`.
    pub previews: bool,
    /// The wind of the `lifecycle` clip (default breeze).
    pub lifecycle_wind: Beaufort,
    /// Core materials only, or with the tables' optics as glTF extensions (default).
    pub materials: MaterialMode,
    /// Threads building species and winds at once (default: the available parallelism).
    pub jobs: usize,
    /// How the files are written: texture encoding and size, compression. A table's
    /// `texture_size` replaces `write.textures.max_size` for its plant unless `texture_size`
    /// below is given.
    pub write: crate::gltf_writer::WriteOptions,
    /// Largest stored texture edge for every plant, overriding the tables' `texture_size`
    /// (`--texture-size`); None: each table's, else `write.textures.max_size`.
    pub texture_size: Option<u32>,
    /// Individuals drawn from the tables' ranges instead of each table's typical plant
    /// (`--variants`, `--seed`); None = one typical plant per species, `<name>.glb`.
    pub population: Option<Population>,
    /// One node and mesh per part (default) or one skinned mesh per material (`--layout`).
    pub layout: crate::layout::Layout,
}

/// Which individuals of each species to build: seeds `first_seed`, `first_seed + 1`, … (`count`
/// of them), individual `s` written to `<name>.v<s>.glb`, so `--seed s` alone rebuilds the same
/// bytes as the `s`-th file of a population.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Population {
    /// Seed of the first individual (`--seed`, default 0).
    pub first_seed: u64,
    /// How many individuals per species (`--variants`, default 1), at least 1.
    pub count: u32,
}

/// The machine's available parallelism (1 if unknown): the default of [`BuildConfig::jobs`].
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl BuildConfig {
    /// This config for one plant: its textures at the size the command line gives, else at its
    /// table's `texture_size`, else at `write.textures.max_size`.
    pub fn for_table(&self, table: &SpeciesTable) -> BuildConfig {
        let mut config = self.clone();
        let size = self.texture_size.or(table.texture_size);
        config.write.textures.max_size = size.unwrap_or(self.write.textures.max_size);
        config
    }
}

impl Default for BuildConfig {
    fn default() -> Self {
        BuildConfig {
            inputs: Vec::new(),
            species_dir: None,
            out_dir: PathBuf::from("out"),
            resolution: Resolution::default(),
            previews: false,
            lifecycle_wind: Beaufort::Breeze,
            materials: MaterialMode::default(),
            jobs: default_jobs(),
            write: Default::default(),
            texture_size: None,
            population: None,
            layout: crate::layout::Layout::default(),
        }
    }
}

/// Why the inputs could not be resolved or one species could not be built. Every message
/// names the file (or folder) it concerns.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error(
        "--seed {first_seed} --variants {count}: the seeds would pass the largest, {}",
        u64::MAX
    )]
    Seeds { first_seed: u64, count: u32 },
    #[error("{} and {}: both would be written to {name}.glb; rename one table", first.display(), second.display())]
    SameName {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("{}: {problem}", dir.display())]
    OutputFolder { dir: PathBuf, problem: String },
    #[error("{}: {source}", file.display())]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {source}", file.display())]
    Geometry {
        file: PathBuf,
        source: GeometryError,
    },
    #[error("{}: {source}", file.display())]
    Write {
        file: PathBuf,
        source: crate::gltf_writer::WriteError,
    },
    #[error("{}: cannot read back for previews: {source}", file.display())]
    ReadBack {
        file: PathBuf,
        source: crate::gltf_reader::ReadError,
    },
    #[error("{}: {source}", file.display())]
    Png {
        file: PathBuf,
        source: image::ImageError,
    },
    #[error("{}: the tessellation {nu} × {nv} must have 2..=256 intervals along and 1..=256 across a blade (--resolution-u, --resolution-v)", file.display())]
    Resolution { file: PathBuf, nu: usize, nv: usize },
    #[error("cannot start {jobs} build threads: {source}")]
    Threads {
        jobs: usize,
        source: rayon::ThreadPoolBuildError,
    },
    #[error("{}: internal error (a bug, please report it with this table): {message}", file.display())]
    Panicked { file: PathBuf, message: String },
}

/// A table whose fields are each in range but whose plant cannot be built as it stands.
#[derive(Debug, thiserror::Error)]
#[error("{field}: {message}")]
pub struct GeometryError {
    /// The table field to change, e.g. `leaves.items[0]`.
    pub field: String,
    pub message: String,
}

/// Wall time of each pipeline stage for one species, s, in order.
#[derive(Clone, Debug, Default)]
pub struct Timings {
    pub stages: Vec<(&'static str, f64)>,
}

impl Timings {
    fn time<T>(&mut self, stage: &'static str, work: impl FnOnce() -> T) -> T {
        let started = Instant::now();
        let out = work();
        self.stages.push((stage, started.elapsed().as_secs_f64()));
        out
    }
}

/// One species built.
#[derive(Clone, Debug)]
pub struct Built {
    /// The output's file stem: the species' name, or `<name>.v<seed>` for an individual.
    pub name: String,
    pub output: PathBuf,
    pub bytes: usize,
    pub seconds: f64,
    /// One report per wind.
    pub falls: Vec<FallReport>,
    pub timings: Timings,
    /// The contact sheets written with `previews`, one per clip.
    pub previews: Vec<PathBuf>,
    /// What the table should change though the file was written, each naming the file and
    /// field: petals passing through each other ([`check_petals_apart`]).
    pub warnings: Vec<String>,
}

/// The tables to build: each input as a species name (bundled, or in `species_dir` if given)
/// or a path to a JSON table; no inputs: every bundled table (or every table in `species_dir`).
/// Two tables with the same name would write the same `.glb`: refused before anything is built.
/// With a [`BuildConfig::population`], each table is repeated once per individual (species
/// by species, seeds ascending).
pub fn resolve_inputs(config: &BuildConfig) -> Result<Vec<TableSource>, BuildError> {
    let tables = species::source::resolve(&config.inputs, config.species_dir.as_deref())?;
    let tables = match config.population {
        None => tables,
        Some(population) => individuals(&tables, population)?,
    };
    let mut seen: std::collections::BTreeMap<String, &TableSource> = Default::default();
    for table in &tables {
        if let Some(first) = seen.insert(table.stem(), table) {
            return Err(BuildError::SameName {
                name: table.stem(),
                first: first.label(),
                second: table.label(),
            });
        }
    }
    Ok(tables)
}

/// Each table once per seed of the population.
fn individuals(
    tables: &[TableSource],
    population: Population,
) -> Result<Vec<TableSource>, BuildError> {
    let Population { first_seed, count } = population;
    let last = first_seed.checked_add(u64::from(count.max(1)) - 1);
    let last = last.ok_or(BuildError::Seeds { first_seed, count })?;
    Ok(tables
        .iter()
        .flat_map(|table| {
            (first_seed..=last).map(|seed| table.with_individual(species::Individual::Seeded(seed)))
        })
        .collect())
}

/// The output folder (and its `previews/` if asked for) exists or can be made, and files can be
/// written in it: checked before any simulation, not found out after it.
pub fn check_out_dir(config: &BuildConfig) -> Result<(), BuildError> {
    check_writable_dir(&config.out_dir)?;
    if config.previews {
        check_writable_dir(&config.out_dir.join(PREVIEW_DIR))?;
    }
    Ok(())
}

fn check_writable_dir(dir: &Path) -> Result<(), BuildError> {
    let problem = |problem: String| BuildError::OutputFolder {
        dir: dir.to_path_buf(),
        problem,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(problem(
            "exists and is not a folder; give -o a folder".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| problem(format!("cannot create the folder: {e}")))?;
    let probe = dir.join(format!(".florigen-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| problem(format!("cannot write in the folder: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The species' name: its table's file stem.
pub fn species_name(table_path: &Path) -> String {
    table_path
        .file_stem()
        .map_or_else(|| "plant".into(), |s| s.to_string_lossy().into_owned())
}

/// Name of the clip that strings bloom, fall and ageing together.
pub const LIFECYCLE_CLIP: &str = names::LIFECYCLE_CLIP;

/// The clips every file holds, in file order (fixed by the contract, DESIGN.md).
pub fn clip_names() -> Vec<String> {
    let mut names = vec![bloom::CLIP.to_string()];
    names.extend(Beaufort::ALL.iter().map(|&w| fall::clip_name(w)));
    names.extend([seasons::CLIP.to_string(), LIFECYCLE_CLIP.to_string()]);
    names
}

/// Pause between the end of the bloom and the first release in `lifecycle`, s.
pub const LIFECYCLE_PAUSE_S: f32 = 0.5;

/// The whole pipeline for one table, in order:
/// geometry first (clips name the organs it places and the fall simulates its meshes), then
/// bloom, the three falls and the lifecycle that strings them together, then the scene that
/// binds meshes, nodes and clips.
pub fn plant_scene(
    name: &str,
    table: &SpeciesTable,
    config: &BuildConfig,
) -> Result<(Scene, Vec<FallReport>, Timings), GeometryError> {
    let mut timings = Timings::default();
    let geometry = timings.time("geometry", || plant::grow(table, config.resolution));
    // Before any animation: a shape below the ground is the table's mistake, not the clip's.
    check_above_ground(&geometry)?;
    check_areas(&geometry)?;
    let bloom = timings.time("bloom", || {
        let mut clip = bloom::clip(table);
        clip.tracks
            .extend(bloom::organ_tracks(table, &geometry.organs));
        clip
    });
    let settings = FallSettings::default();
    // The falls and the scene's textures do not depend on each other: they run side by side,
    // the winds in parallel among themselves; the clips join the scene once all are done.
    let ((falls, fall_s), (mut scene, scene_s)) = rayon::join(
        || {
            let started = Instant::now();
            // One result per wind in Beaufort::ALL's order; the first failure (in that order,
            // whatever the thread count) is the one reported.
            let proxies = FlowerProxies::of(&geometry);
            let falls: Vec<_> = Beaufort::ALL
                .par_iter()
                .map(|&wind| fall::simulate_sharing(table, &geometry, wind, &settings, &proxies))
                .collect();
            (falls, started.elapsed().as_secs_f64())
        },
        || {
            let started = Instant::now();
            let scene = scene::compose(
                name,
                table,
                &geometry,
                Vec::new(),
                config.materials,
                config.write.textures.max_size,
            );
            (scene, started.elapsed().as_secs_f64())
        },
    );
    timings.stages.push(("fall (3 winds)", fall_s));
    timings.stages.push(("scene + textures", scene_s));
    let falls = falls
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| GeometryError {
            field: "fall".into(),
            message: e.to_string(),
        })?;
    let mut clips = vec![bloom.clone()];
    // Where each fall clip's floating petals end their drift (s), by wind.
    let mut drift_ends = Vec::new();
    clips.extend(falls.iter().map(|f| {
        let mut clip = fall::clip(f, &fall::clip_name(f.wind), 0.0, true);
        let end = clip.duration();
        clip.tracks
            .extend(bloom::organ_hold_tracks(table, &geometry.organs, end));
        clip.tracks
            .extend(seasons::mature_hold_tracks(table.leaf_count(), end));
        clip.tracks.extend(seed_head_growth(table, end));
        // Petals afloat drift on while the seed head grows.
        drift_ends.push((f.wind, fall::carry_drift(&mut clip, f, 0.0, None)));
        clip
    }));
    clips.push(seasons::clip(table));
    let chosen = falls
        .iter()
        .find(|f| f.wind == config.lifecycle_wind)
        .expect("all winds simulated");
    let drift_end = drift_ends
        .iter()
        .find(|(wind, _)| *wind == chosen.wind)
        .map(|&(_, end)| end);
    clips.push(lifecycle(table, &bloom, chosen, drift_end));
    let reports = falls.iter().map(fall::report).collect();
    scene.clips = clips;
    let scene = timings
        .time("layout", || {
            config.layout.apply(crate::weld::weld_meshes(scene))
        })
        .map_err(|e| GeometryError {
            field: "--layout".into(),
            message: e.to_string(),
        })?;
    Ok((scene, reports, timings))
}

/// Bloom, a pause, the fall in the chosen wind (the bloom's weights already end open), then the
/// leaves age: they unfold while the flower opens, stay mature and summer-green while the petals
/// fall, then turn and wither over the table's ageing time. Its floating petals drift through
/// `drift_end` (s after the fall's start), where the wind's fall clip ends their drift, so that
/// the file stores their keys once for both clips.
fn lifecycle(
    table: &SpeciesTable,
    bloom: &Clip,
    fall_result: &fall::FallResult,
    drift_end: Option<f64>,
) -> Clip {
    let offset = bloom.duration() + LIFECYCLE_PAUSE_S;
    let falling = fall::clip(fall_result, names::LIFECYCLE_CLIP, offset as f64, false);
    let (opened, fallen) = (bloom.duration() as f64, falling.duration() as f64);
    let s = &table.leaves.seasons;
    let ageing = s.senescent_s - s.mature_s;
    let times = SeasonTimes::with_hold(0.0, opened, fallen, fallen + ageing);
    let leaves = seasons::tracks(table.leaf_count(), &times, 0.0);
    let growth = seed_head_growth(table, fallen as f32);
    let mut clip = Clip {
        name: names::LIFECYCLE_CLIP.into(),
        tracks: [bloom.tracks.clone(), falling.tracks, leaves, growth].concat(),
    };
    // Petals afloat drift on while the leaves age.
    fall::carry_drift(&mut clip, fall_result, offset as f64, drift_end);
    clip
}

/// The lotus' seed head stays when its petals have gone and enlarges towards the fruit: a
/// LINEAR scale track on each open flower's `seed_head` from 1 when the fall ends (`fallen`, s into the clip) to
/// the table's `fruit_scale` over `grow_s`. None without a seed head or when it does not grow.
fn seed_head_growth(table: &SpeciesTable, fallen: f32) -> Vec<crate::animation::Track> {
    use crate::animation::{Interpolation, Track, TrackValues};
    let Some(head) = &table.flower.seed_head else {
        return Vec::new();
    };
    if head.fruit_scale <= 1.0 {
        return Vec::new();
    }
    let grown = glam::Vec3::splat(head.fruit_scale as f32);
    bloom::opening_flowers(table)
        .into_iter()
        .map(|(prefix, _, _)| Track {
            target: names::in_flower(prefix, "seed_head"),
            times: vec![0.0, fallen.max(1e-3), fallen.max(1e-3) + head.grow_s as f32],
            values: TrackValues::Scale(vec![glam::Vec3::ONE, glam::Vec3::ONE, grown]),
            interpolation: Interpolation::Linear,
        })
        .collect()
}

/// Loads, builds and writes one species. A panic anywhere in it is caught and returned as
/// [`BuildError::Panicked`] naming the table, so the caller can go on with the next species.
pub fn build_one(source: &TableSource, config: &BuildConfig) -> Result<Built, BuildError> {
    crate::guard::catch_silently(|| build_one_unguarded(source, config)).unwrap_or_else(|message| {
        Err(BuildError::Panicked {
            file: source.label(),
            message,
        })
    })
}

fn build_one_unguarded(source: &TableSource, config: &BuildConfig) -> Result<Built, BuildError> {
    let started = Instant::now();
    // The root node is named after the species; the file (and previews) after the individual.
    let (name, stem) = (source.name.clone(), source.stem());
    let table_path = source.label();
    let table_path = table_path.as_path();
    let table = source.load()?;
    let config = &config.for_table(&table);
    check_resolution(table_path, config.resolution)?;
    let output = config.out_dir.join(format!("{stem}.glb"));
    // Before the simulation: a folder in the way of the file, or no right to write there.
    check_out_dir(config)?;
    if output.is_dir() {
        return Err(BuildError::OutputFolder {
            dir: output,
            problem: "is a folder; the .glb cannot be written in its place".into(),
        });
    }
    // The petal check reads only the geometry: it runs beside the falls and the scene.
    let (scene, (warnings, check_s)) = rayon::join(
        || plant_scene(&name, &table, config),
        || {
            let started = Instant::now();
            let geometry = plant::grow(&table, config.resolution);
            let warnings: Vec<String> = check_petals_apart(&table, &geometry)
                .err()
                .map(|w| format!("{}: {w}", table_path.display()))
                .into_iter()
                .collect();
            (warnings, started.elapsed().as_secs_f64())
        },
    );
    let (scene, falls, mut timings) = scene.map_err(|source| BuildError::Geometry {
        file: table_path.to_path_buf(),
        source,
    })?;
    timings.stages.push(("petal check", check_s));
    let bytes = timings
        .time("glTF writer", || {
            crate::gltf_writer::to_glb_with(&scene, &config.write)
        })
        .map_err(|source| BuildError::Write {
            file: output.clone(),
            source,
        })?;
    // Everything that can fail happens before a file is replaced: previews come from the bytes.
    let mut files = vec![(output.clone(), bytes.clone())];
    if config.previews {
        let dir = config.out_dir.join(PREVIEW_DIR);
        let sheets = timings.time("previews", || render_previews(&stem, &bytes, &output, &dir))?;
        files.extend(sheets);
    }
    write_all_or_nothing(&files)?;
    let previews = files.iter().skip(1).map(|(path, _)| path.clone()).collect();
    Ok(Built {
        name: stem,
        output,
        bytes: bytes.len(),
        seconds: started.elapsed().as_secs_f64(),
        falls,
        timings,
        previews,
        warnings,
    })
}

/// Builds every table of `tables` (from [`resolve_inputs`]) on a pool of `config.jobs`
/// threads. `on_done(k, result)` is called once per table, in input order (table k only after
/// tables 0..k), as soon as that table and all before it are done, so progress printed from it
/// reads in order while later species are still building. Returns the results in input order.
pub fn build_all(
    tables: &[TableSource],
    config: &BuildConfig,
    on_done: impl Fn(usize, &Result<Built, BuildError>) + Sync,
) -> Result<Vec<Result<Built, BuildError>>, BuildError> {
    let jobs = config.jobs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|source| BuildError::Threads { jobs, source })?;
    let done = Mutex::new(InOrder {
        next: 0,
        results: (0..tables.len()).map(|_| None).collect(),
    });
    pool.install(|| {
        tables.par_iter().enumerate().for_each(|(k, table)| {
            let result = build_one(table, config);
            let mut done = done.lock().unwrap_or_else(|e| e.into_inner());
            done.results[k] = Some(result);
            while let Some(Some(ready)) = done.results.get(done.next) {
                on_done(done.next, ready);
                done.next += 1;
            }
        })
    });
    let done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    Ok(done
        .results
        .into_iter()
        .map(|r| r.expect("every table built"))
        .collect())
}

/// Results arriving in any order, reported in input order.
struct InOrder {
    /// The first table not yet reported.
    next: usize,
    results: Vec<Option<Result<Built, BuildError>>>,
}

/// Every key shape of every leaf and petal, and every side axis, in place, must stay above the
/// ground y = 0: a table can be valid field by field and still bury a drooping leaf or an
/// arching spike. The error names the field.
pub fn check_above_ground(geometry: &plant::PlantGeometry) -> Result<(), GeometryError> {
    let tolerance = 1e-4;
    let lowest = |surface: &crate::geometry::Surface,
                  place: &dyn Fn(glam::DVec3) -> glam::DVec3| {
        surface
            .positions
            .iter()
            .map(|p| place(p.as_dvec3()).y)
            .fold(f64::INFINITY, f64::min)
    };
    for (k, surface) in geometry.leaves.surfaces.iter().enumerate() {
        for (i, placement) in geometry.leaves.placements.iter().enumerate() {
            let low = lowest(surface, &|p| placement.apply(p));
            if low < -tolerance {
                let site = &geometry.leaf_sites[i];
                return Err(GeometryError {
                    field: site.field.clone(),
                    message: format!(
                        "the {} leaf reaches {:.1} cm below the ground ({}); raise it (attach_height_m, from_m, a higher branch), or lessen the leaf's tilt_deg/curl_deg (or senescence.droop_deg/curl_deg, or the petiole's bend_deg)",
                        plant::LEAF_KEYS[k],
                        -low * 100.0,
                        placement.name
                    ),
                });
            }
        }
    }
    for side in &geometry.axes {
        let surface = &geometry.axis_shapes[side.shape].surface;
        let low = lowest(surface, &|p| side.placement.apply(p));
        if low < -tolerance {
            return Err(GeometryError {
                field: side.field.clone(),
                message: format!(
                    "{} reaches {:.1} cm below the ground; lessen its angle_deg/bend_deg or length_m, or attach it higher",
                    side.placement.name,
                    -low * 100.0
                ),
            });
        }
    }
    for flower in &geometry.flowers {
        for whorl in &geometry.whorls {
            for (k, surface) in whorl.set.surfaces.iter().enumerate() {
                for (i, placement) in whorl.set.placements.iter().enumerate() {
                    let low = lowest(surface, &|p| flower.frame.apply(placement.apply(p)));
                    if low < -tolerance {
                        let which = match flower.prefix {
                            None => String::new(),
                            Some(k) => format!(" of flower {k}"),
                        };
                        return Err(GeometryError {
                            field: format!(
                                "flower.whorls[{}].shapes.{}",
                                whorl.index,
                                plant::PETAL_KEYS[k]
                            ),
                            message: format!(
                                "petal {i}{which} reaches {:.1} cm below the ground",
                                -low * 100.0
                            ),
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// The tessellation is one the pipeline can use (the fall's own cost does not grow with it:
/// it simulates fixed proxies of each petal).
pub fn check_resolution(file: &Path, resolution: Resolution) -> Result<(), BuildError> {
    let (nu, nv) = (resolution.nu, resolution.nv);
    if !(2..=256).contains(&nu) || !(1..=256).contains(&nv) {
        return Err(BuildError::Resolution {
            file: file.to_path_buf(),
            nu,
            nv,
        });
    }
    Ok(())
}

/// Smallest area of a petal or leaf key shape, m² (0.001 mm²; a 1 mm blade folded to 89° still
/// has about 0.01 mm²): the fall needs a petal's area and inertia, and a blade without area
/// has neither.
pub const MIN_BLADE_AREA_M2: f64 = 1e-9;

/// Samples of the bloom clip between the key times at which petals are checked, as in
/// tests/organs.rs.
pub const PETAL_CHECK_SAMPLES: usize = 12;

/// No petal passes through another at any key time or sample of the bloom clip (see
/// [`crate::geometry::intersect::first_petal_crossing`]). The error names the inner whorl of
/// the two, the one to change, and says what a table writer must do. A build warns with it
/// rather than refusing: a flower whose petals touch is still a usable file (and random tables
/// within the schema's ranges mostly cross), but the bundled ones must not (tests/organs.rs).
pub fn check_petals_apart(
    table: &SpeciesTable,
    geometry: &plant::PlantGeometry,
) -> Result<(), GeometryError> {
    use crate::geometry::intersect;
    let Some(c) = intersect::first_petal_crossing(table, geometry, PETAL_CHECK_SAMPLES) else {
        return Ok(());
    };
    let ((wa, ia), (wb, ib)) = (c.a, c.b);
    let t = c.t;
    let message = if wa == wb {
        format!(
            "petals {ia} and {ib} of this whorl pass through each other at t = {t:.2} s of the \
             bloom clip: a whorl's petals are copies on one ring, so each must span less than \
             360°/count around the flower's axis at every height (a narrower width_m, a larger \
             attach_radius_m or tilt_deg, or fewer petals)"
        )
    } else {
        format!(
            "petal {ib} of this whorl passes through petal {ia} of flower.whorls[{wa}] at \
             t = {t:.2} s of the bloom clip: an inner whorl must stay inside and above the \
             whorl around it at every key shape (a smaller attach_radius_m, a larger \
             attach_height_m, a smaller tilt_deg, a shorter length_m; whorl_lag_s ≥ 0 keeps it \
             from opening ahead of the whorl outside)"
        )
    };
    Err(GeometryError {
        field: format!("flower.whorls[{wb}]"),
        message,
    })
}

/// Every key shape of every petal and leaf has an area: a table can keep each field in range
/// and still fold a blade flat onto its midrib.
pub fn check_areas(geometry: &plant::PlantGeometry) -> Result<(), GeometryError> {
    let area = |s: &crate::geometry::surface::Surface| -> f64 {
        s.triangles()
            .map(|[a, b, c]| 0.5 * (b - a).as_dvec3().cross((c - a).as_dvec3()).length())
            .sum()
    };
    let small = |field: String, a: f64| {
        GeometryError {
        field,
        message: format!(
            "the blade has an area of {a:.2e} m²; at least {MIN_BLADE_AREA_M2:e} m² is needed (a larger length_m or width_m, or less fold_deg)"
        ),
    }
    };
    for whorl in &geometry.whorls {
        for (k, surface) in whorl.set.surfaces.iter().enumerate() {
            let a = area(surface);
            if a.is_nan() || a < MIN_BLADE_AREA_M2 {
                let field = format!(
                    "flower.whorls[{}].shapes.{}",
                    whorl.index,
                    plant::PETAL_KEYS[k]
                );
                return Err(small(field, a));
            }
        }
    }
    for (k, surface) in geometry.leaves.surfaces.iter().enumerate() {
        let a = area(surface);
        if !geometry.leaves.placements.is_empty() && (a.is_nan() || a < MIN_BLADE_AREA_M2) {
            let key = ["young", "mature", "senescence"][k.min(2)];
            return Err(small(format!("leaves.{key}"), a));
        }
    }
    Ok(())
}

/// Folder under the output folder where previews go.
pub const PREVIEW_DIR: &str = "previews";

/// Writes each file to a temporary file beside it, and only when all are written renames them
/// into place (the `.glb` first): a failure leaves every existing file as it was.
pub fn write_all_or_nothing(files: &[(PathBuf, Vec<u8>)]) -> Result<(), BuildError> {
    if let Some((path, _)) = files.iter().find(|(path, _)| path.is_dir()) {
        return Err(BuildError::OutputFolder {
            dir: path.clone(),
            problem: "is a folder; the file cannot be written in its place".into(),
        });
    }
    let mut staged: Vec<(PathBuf, &Path)> = Vec::new();
    let clean = |staged: &[(PathBuf, &Path)]| {
        for (tmp, _) in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (path, bytes) in files {
        let io = |source| BuildError::Io {
            file: path.clone(),
            source,
        };
        let written = path
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|()| {
                let tmp = temporary_path(path);
                std::fs::write(&tmp, bytes).map(|()| tmp)
            });
        match written {
            Ok(tmp) => staged.push((tmp, path)),
            Err(e) => {
                clean(&staged);
                return Err(io(e));
            }
        }
    }
    for (k, (tmp, path)) in staged.iter().enumerate() {
        if let Err(source) = std::fs::rename(tmp, path) {
            clean(&staged[k..]);
            return Err(BuildError::Io {
                file: path.to_path_buf(),
                source,
            });
        }
    }
    Ok(())
}

/// A hidden temporary name beside `path`, unique to this process.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), BuildError> {
    write_all_or_nothing(&[(path.to_path_buf(), bytes.to_vec())])
}

/// Contact sheets of every clip, rendered from the encoded file (read back as a client would),
/// as PNG bytes with the path each goes to: `dir/<name>-<clip>.png`.
pub fn render_previews(
    name: &str,
    glb: &[u8],
    glb_path: &Path,
    dir: &Path,
) -> Result<Vec<(PathBuf, Vec<u8>)>, BuildError> {
    use crate::preview::{contact_sheet, PreviewOptions};
    let asset =
        crate::gltf_reader::from_bytes(glb, glb_path).map_err(|source| BuildError::ReadBack {
            file: glb_path.to_path_buf(),
            source,
        })?;
    let opts = PreviewOptions {
        width: 240,
        height: 240,
        supersample: 2,
        water: asset.stands_in_water,
        ..Default::default()
    };
    let mut sheets = Vec::new();
    for clip in &asset.clips {
        // The bloom happens in the head: frame the flower; other clips move over the plant.
        let focus = if clip.name == crate::animation::bloom::CLIP {
            asset
                .node(names::FLOWER)
                .or_else(|| asset.node(&names::flower(0)))
        } else {
            None
        };
        let sheet = contact_sheet(&asset, Some(clip), 6, 6, focus, &opts);
        let path = dir.join(format!("{name}-{}.png", clip.name));
        let mut png = Vec::new();
        sheet
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|source| BuildError::Png {
                file: path.clone(),
                source,
            })?;
        sheets.push((path, png));
    }
    Ok(sheets)
}
