//! The `florigen` command line: parses arguments into the library's plain configs and reports.

use clap::{Parser, Subcommand};
use florigen::build::{self, BuildConfig};
use florigen::geometry::bezier::Resolution;
use florigen::scene::MaterialMode;
use std::path::PathBuf;
use std::process::ExitCode;

/// Grows flowers from morphology tables into animated glTF (.glb) assets.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build species into DIR/<name>.glb (default: every bundled species into out/).
    ///
    /// Each name is a bundled species (a table species/<name>.json compiled into florigen, so
    /// it works from any folder; see `florigen list`) or a path to a JSON table. With
    /// --species-dir DIR a name means DIR/<name>.json instead. A species whose table is invalid
    /// is reported with the file and field and writes no file (an existing one is left
    /// untouched); the others are still built; the exit code is non-zero if any failed.
    Build(BuildArgs),
    /// List the species florigen can build (bundled, or in --species-dir) and their clips.
    List {
        /// List this folder's tables instead of the bundled ones.
        #[arg(long)]
        species_dir: Option<PathBuf>,
        /// Folder of built files: their clip durations are shown.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
    },
    /// Render a .glb to PNG on the CPU: one frame, or a contact sheet of frames across a clip.
    ///
    /// One frame: the rest pose, or with --clip the pose at --time (default 0), the camera
    /// framed on that pose (on the --focus node, if given). A flower that faces sideways is
    /// seen from the front.
    Preview {
        /// The .glb file.
        file: PathBuf,
        /// Clip to play (default: the rest pose, or the first clip with --frames).
        #[arg(long)]
        clip: Option<String>,
        /// Time in the clip, s (needs --clip; finite, 0 to the clip's duration).
        #[arg(long)]
        time: Option<f32>,
        /// Render a contact sheet of this many frames spread over the clip (1..=64).
        #[arg(long)]
        frames: Option<usize>,
        /// Frames per row of the contact sheet.
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u16).range(1..=64))]
        columns: u16,
        /// Width and height of each frame, pixels (16..=4096).
        #[arg(long, default_value_t = 480)]
        size: u32,
        /// Frame the camera on this node and what hangs below it (e.g. `flower`, `petal.0.0`).
        #[arg(long)]
        focus: Option<String>,
        /// Output PNG (default: beside the file, <name>.png for the rest pose,
        /// <name>-<clip>-<time>s.png for one frame, <name>-<clip>.png for a sheet).
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
    },
    /// Show what a .glb holds: nodes, meshes, draw calls, morph targets, clips, textures, sizes.
    Inspect {
        /// The .glb file.
        file: PathBuf,
        /// Print JSON for scripts instead of text (the same summary, with the node tree).
        #[arg(long)]
        json: bool,
    },
    /// Print the JSON Schema of the species tables (as committed in species/schema.json).
    Schema,
    /// Play a plant in the browser (three.js on a local page at 127.0.0.1): clip picker, play,
    /// pause, scrub, loop, lifecycle wind. Given a table (or a species name) it rebuilds on every
    /// save and the page reloads the model, or shows the build error.
    View {
        /// A species table (.json), a species name (bundled, or in --species-dir), or a built .glb.
        input: String,
        /// Port on 127.0.0.1 (0 = any free port; the URL printed says which).
        #[arg(long, default_value_t = florigen::view::DEFAULT_PORT)]
        port: u16,
        /// Lifecycle wind of the first build of a table: calm, breeze or strong (the page can
        /// change it; a .glb's wind is fixed).
        #[arg(long, value_parser = ["calm", "breeze", "strong"])]
        wind: Option<String>,
        /// Read a species name from DIR/<name>.json instead of the bundled tables (a file is
        /// watched; a bundled table is built once).
        #[arg(long)]
        species_dir: Option<PathBuf>,
    },
}

/// The arguments of `florigen build` (its help is the doc of `Command::Build`).
#[derive(clap::Args)]
struct BuildArgs {
    /// Species names or table paths; none = every bundled table (or every table in
    /// --species-dir).
    species: Vec<String>,
    /// Output folder.
    #[arg(short = 'o', long = "out", default_value = "out")]
    out: PathBuf,
    /// Read species names from this folder's tables instead of the bundled ones.
    #[arg(long)]
    species_dir: Option<PathBuf>,
    /// Also write a contact sheet of every clip to DIR/previews/<species>-<clip>.png.
    #[arg(long)]
    previews: bool,
    /// Print the fall figures per species and wind (release-to-rest time, descent speed,
    /// drift, flutter frequency, keyframes before/after reduction, simulation time).
    #[arg(long)]
    report: bool,
    /// Print the wall time of each pipeline stage per species.
    #[arg(long)]
    timings: bool,
    /// Wind of the lifecycle clip: calm, breeze or strong.
    #[arg(long, default_value = "breeze", value_parser = ["calm", "breeze", "strong"])]
    wind: String,
    /// Materials: `extended` adds the tables' translucency, sheen and gloss as glTF
    /// extensions (used, not required: other clients show the core material); `core` writes
    /// core metallic-roughness only. Normal maps are core glTF and kept in both.
    #[arg(long, default_value = "extended", value_parser = ["extended", "core"])]
    materials: String,
    /// Layout: `nodes` gives every part its own node and mesh moved by TRS channels (the
    /// README's node tree); `skinned` writes one skinned mesh per material for the whole
    /// plant, every part a joint, the same clips as joint animation (fewest draw calls;
    /// what Unreal imports animated).
    #[arg(long, default_value = "nodes", value_parser = ["nodes", "skinned"])]
    layout: String,
    /// Tessellation intervals along each petal and leaf, 2..=256 (base and tip are single
    /// points, so one interval would hold no triangle).
    #[arg(long, default_value_t = Resolution::default().nu as u16,
          value_parser = clap::value_parser!(u16).range(2..=256))]
    resolution_u: u16,
    /// Tessellation intervals across each petal and leaf, 1..=256.
    #[arg(long, default_value_t = Resolution::default().nv as u16,
          value_parser = clap::value_parser!(u16).range(1..=256))]
    resolution_v: u16,
    /// Threads building species and winds at once (default: the available parallelism).
    /// The files are the same bytes whatever the count.
    #[arg(short = 'j', long, value_parser = clap::value_parser!(u16).range(1..=256))]
    jobs: Option<u16>,
    /// Largest edge of the stored textures, pixels (larger ones are downsampled; the
    /// leaves are synthesised at this size up to 512, petals and stem at 256). Default: each
    /// table's `texture_size`, else 256.
    #[arg(long, value_parser = clap::value_parser!(u32).range(
        *florigen::texture::TEXTURE_SIZES.start() as i64..=*florigen::texture::TEXTURE_SIZES.end() as i64
    ))]
    texture_size: Option<u32>,
    /// Smaller files for clients that read EXT_meshopt_compression and EXT_texture_webp
    /// (declared required): meshopt-compressed geometry and animation, lossy WebP
    /// textures. Motion stays within 0.1 mm of the default file.
    #[arg(long)]
    compress: bool,
    /// Build N individuals of each species instead of its typical plant: each number a
    /// table gives as a range {"min": a, "max": b} is drawn anew per individual. Individual
    /// k has seed S + k (S from --seed, default 0) and is written to
    /// DIR/<species>.v<S+k>.glb; the same seed gives the same bytes.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10_000))]
    variants: Option<u32>,
    /// Build the individual of seed S of each species (with --variants: the first of N),
    /// written to DIR/<species>.v<S>.glb.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
}

impl BuildArgs {
    /// The library's build config for these arguments.
    fn config(self) -> BuildConfig {
        let textures = florigen::texture::Encoding::default();
        BuildConfig {
            inputs: self.species,
            species_dir: self.species_dir,
            out_dir: self.out,
            resolution: Resolution {
                nu: self.resolution_u.into(),
                nv: self.resolution_v.into(),
            },
            previews: self.previews,
            lifecycle_wind: florigen::physics::Beaufort::from_name(&self.wind)
                .expect("clap checked the name"),
            materials: MaterialMode::from_name(&self.materials).expect("clap checked the name"),
            layout: florigen::layout::Layout::from_name(&self.layout)
                .expect("clap checked the name"),
            jobs: self.jobs.map_or_else(build::default_jobs, usize::from),
            write: if self.compress {
                florigen::gltf_writer::WriteOptions::compressed(textures)
            } else {
                florigen::gltf_writer::WriteOptions {
                    textures,
                    compress: false,
                }
            },
            texture_size: self.texture_size,
            population: (self.variants.is_some() || self.seed.is_some()).then(|| {
                build::Population {
                    first_seed: self.seed.unwrap_or(0),
                    count: self.variants.unwrap_or(1),
                }
            }),
        }
    }
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Build(args) => {
            let (report, timings) = (args.report, args.timings);
            run_build(&args.config(), report, timings)
        }
        Command::List { species_dir, out } => {
            match florigen::listing::listing(species_dir.as_deref(), &out) {
                Ok(text) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(e),
            }
        }
        Command::Preview {
            file,
            clip,
            time,
            frames,
            columns,
            size,
            focus,
            out,
        } => run_preview(&florigen::preview::PreviewRequest {
            file,
            clip,
            time,
            frames,
            columns: columns.into(),
            size,
            focus,
            out,
        }),
        Command::Inspect { file, json } => run_inspect(&file, json),
        Command::Schema => {
            print!("{}", florigen::species::json_schema());
            ExitCode::SUCCESS
        }
        Command::View {
            input,
            port,
            wind,
            species_dir,
        } => run_view(&input, port, wind.as_deref(), species_dir.as_deref()),
    }
}

fn run_view(
    input: &str,
    port: u16,
    wind: Option<&str>,
    species_dir: Option<&std::path::Path>,
) -> ExitCode {
    use florigen::view::{self, Source, ViewOptions};
    let source = match Source::from_input(input, species_dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if wind.is_some() && matches!(source, Source::Glb(_)) {
        eprintln!("note: the lifecycle wind is fixed in a .glb; --wind applies to tables");
    }
    let options = ViewOptions {
        source,
        port,
        wind: wind
            .and_then(florigen::physics::Beaufort::from_name)
            .unwrap_or(florigen::physics::Beaufort::Breeze),
    };
    match view::serve(&options) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_preview(request: &florigen::preview::PreviewRequest) -> ExitCode {
    match florigen::preview::render_request(request) {
        Ok(w) => {
            println!(
                "wrote {} (camera at azimuth {:.0}°, elevation {:.0}°)",
                w.path.display(),
                w.azimuth_deg,
                w.elevation_deg
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}

fn run_inspect(file: &std::path::Path, json: bool) -> ExitCode {
    match florigen::inspect::load(file) {
        Ok(asset) if json => {
            println!("{:#}", florigen::inspect::summary(&asset));
            ExitCode::SUCCESS
        }
        Ok(asset) => {
            let name = file.display().to_string();
            print!("{}", florigen::inspect::report(&name, &asset));
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}

fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}

fn run_build(config: &BuildConfig, report: bool, timings: bool) -> ExitCode {
    // Names, duplicate stems and the output folder are checked before anything is simulated.
    let tables = match build::resolve_inputs(config).and_then(|t| {
        build::check_out_dir(config)?;
        Ok(t)
    }) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for note in tables.iter().filter_map(|t| t.shadowing_note()) {
        eprintln!("{note}");
    }
    if let Some(population) = config.population {
        print_sameness_notes(&tables, population);
    }
    let started = std::time::Instant::now();
    let total = tables.len();
    let print_progress = |k: usize, result: &Result<build::Built, build::BuildError>| {
        print_progress(k, total, &tables[k].stem(), result, timings)
    };
    let results = match build::build_all(&tables, config, print_progress) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let failed = results.iter().filter(|r| r.is_err()).count();
    let reports: Vec<_> = results
        .into_iter()
        .flatten()
        .map(|b| (b.name, b.falls))
        .collect();
    let seconds = started.elapsed().as_secs_f64();
    if report {
        print_report(&reports);
    }
    print_summary(config, total, failed, seconds)
}

/// One line per species as it is done, in input order.
fn print_progress(
    k: usize,
    total: usize,
    stem: &str,
    result: &Result<build::Built, build::BuildError>,
    timings: bool,
) {
    let b = match result {
        Ok(b) => b,
        Err(e) => {
            eprintln!("[{}/{total}] {stem:<10} FAILED\nerror: {e}", k + 1);
            return;
        }
    };
    println!(
        "[{}/{total}] {:<10} -> {} ({:.0} KiB, {:.2} s)",
        k + 1,
        b.name,
        b.output.display(),
        b.bytes as f64 / 1024.0,
        b.seconds
    );
    for warning in &b.warnings {
        eprintln!("warning: {warning}");
    }
    if timings {
        let stages: Vec<String> = b
            .timings
            .stages
            .iter()
            .map(|(s, t)| format!("{s} {t:.3} s"))
            .collect();
        println!("      timings: {}", stages.join(", "));
    }
    print_previews(&b.previews);
}

/// The build's last line, and its exit code: failure if any species failed.
fn print_summary(config: &BuildConfig, total: usize, failed: usize, seconds: f64) -> ExitCode {
    let built = match config.population {
        Some(p) => format!("{total} individuals ({} per species)", p.count),
        None => format!("{total} species"),
    };
    if failed == 0 {
        println!(
            "built {built} into {} in {seconds:.2} s",
            config.out_dir.display()
        );
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "built {} of {total} species in {seconds:.2} s; {failed} failed",
            total - failed
        );
        ExitCode::FAILURE
    }
}

/// A table without ranges makes one plant whatever the seed: say so once per species, so N
/// identical files are not a surprise.
fn print_sameness_notes(tables: &[florigen::species::TableSource], population: build::Population) {
    let first = florigen::species::Individual::Seeded(population.first_seed);
    for table in tables.iter().filter(|t| t.individual == first) {
        if table.range_count() == 0 {
            eprintln!(
                "note: {} gives no number as a range {{\"min\", \"max\"}}: every individual of it is the same plant",
                table.label().display()
            );
        }
    }
}

fn print_report(reports: &[(String, Vec<florigen::animation::fall::FallReport>)]) {
    println!(
        "\n{:<10} {:<7} {:>9} {:>7} {:>10} {:>8} {:>9} {:>12} {:>8}",
        "species", "wind", "rest s", "at rest", "descent", "drift", "flutter", "keys", "sim s"
    );
    for (name, falls) in reports {
        for f in falls {
            println!(
                "{:<10} {:<7} {:>9.2} {:>7} {:>8.2}/s {:>7.2}m {:>7.2}Hz {:>5}->{:<6} {:>8.3}",
                name,
                f.wind.name(),
                f.release_to_rest_s,
                format!("{}/{}", f.petals_at_rest, f.petals),
                f.descent_speed,
                f.drift_m,
                f.flutter_hz,
                f.keys_before,
                f.keys_after,
                f.wall_s
            );
        }
    }
}

fn print_previews(previews: &[PathBuf]) {
    let Some(dir) = previews.first().and_then(|p| p.parent()) else {
        return;
    };
    let names: Vec<String> = previews
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    println!(
        "      previews: {} contact sheets in {}: {}",
        names.len(),
        dir.display(),
        names.join(", ")
    );
}
