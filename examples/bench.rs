//! Benchmarks with their baselines measured in the same run (the machine is noisy: each figure
//! is the median of five runs, and what matters is the ratio):
//! `cargo run --release --example bench`.
//!
//! - key reduction: the library's galloping scan against the one-sample-at-a-time scan it
//!   replaced, on the tulip's baked falls;
//! - fall simulation: simulated petal-seconds per CPU second (baseline: real time), its cost at
//!   two drawing resolutions, and the aerodynamic proxy against the full per-facet model;
//! - leaf texture: Heitz–Neyret synthesis of a 512² lamina against plainly tiling the exemplar,
//!   colouring one 512² stage, and its Lanczos-3 downsampling to 256² against the `image`
//!   crate's resize (the same bytes);
//! - the whole build of every bundled species: wall time per pipeline stage (summed over the
//!   species, one thread), and the whole build on 1 thread (the baseline) and on N;
//! - bytes per part (JSON, images, geometry, animation) of the default and the `--compress`
//!   files, against the same textures stored as PNG (the writer's former encoding).
//!
//! `-- --quick` skips the micro-benchmarks above the build; `-- --species-dir DIR` measures the
//! tables in DIR instead of the bundled ones (the fall, the build and the bytes); `-- --baseline
//! BIN` measures the whole build against another florigen binary's (e.g. main's) in the same
//! run, alternating, and prints the README's stage table with both.
use florigen::animation::fall::{self, FallSettings};
use florigen::animation::keyframes::{reduce, Tolerance};
use florigen::leaves::{self, synthesis, venation};
use florigen::physics::Beaufort;
use glam::{DQuat, DVec3};
use std::path::Path;
use std::time::Instant;

/// The path given after `flag` on the command line, if any.
fn path_after(flag: &str) -> Option<std::path::PathBuf> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == flag)
        .and_then(|k| args.get(k + 1))
        .map(std::path::PathBuf::from)
}

/// The folder given by `--species-dir`, if any.
fn species_dir() -> Option<std::path::PathBuf> {
    path_after("--species-dir")
}

/// The florigen binary given by `--baseline`, if any: its whole build is measured in the same
/// run, alternating with this one's, stage by stage (its `build --timings`).
fn baseline_binary() -> Option<std::path::PathBuf> {
    path_after("--baseline")
}

/// Fields of /proc/self/stat after the command name (which may hold spaces), as numbers.
fn stat_fields() -> Vec<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    after
        .split_whitespace()
        .map(|f| f.parse().unwrap_or(0.0))
        .collect()
}

/// CPU time of the children this process has waited for, s (cutime + cstime, fields 16 and 17
/// of /proc/self/stat, 14 and 15 after the name; every thread of each child).
fn children_cpu_seconds() -> f64 {
    let fields = stat_fields();
    (fields.get(13).unwrap_or(&0.0) + fields.get(14).unwrap_or(&0.0)) / 100.0
}

/// CPU time of every thread of this process so far, s (user + system, /proc/self/stat, in
/// clock ticks of 10 ms): what the whole build costs whatever the thread count.
fn process_cpu_seconds() -> f64 {
    let fields = stat_fields();
    // utime and stime are fields 14 and 15 of the whole line, 12 and 13 after the name.
    (fields.get(11).unwrap_or(&0.0) + fields.get(12).unwrap_or(&0.0)) / 100.0
}

/// CPU time of this (single-threaded) process, s: Linux's /proc/self/schedstat, in ns. The
/// wall clock is no measure on a machine shared with other work.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// Median wall and CPU time of five runs, s.
fn median_with_cpu(mut f: impl FnMut()) -> (f64, f64) {
    let mut runs: Vec<(f64, f64)> = (0..5)
        .map(|_| {
            let (t, c) = (Instant::now(), cpu_seconds());
            f();
            (t.elapsed().as_secs_f64(), cpu_seconds() - c)
        })
        .collect();
    runs.sort_by(|a, b| a.1.total_cmp(&b.1));
    runs[2]
}

/// The fall's cost at two drawing resolutions (it must not grow), and the aerodynamic proxy's
/// error against the full per-facet model on the drawn mesh: per species, the means over
/// petals and winds of descent speed, drift and flutter (single falls are chaotic; their
/// statistics are what the proxy must keep).
fn fall_cost_and_proxy_error(settings: &FallSettings) {
    use florigen::geometry::bezier::Resolution;
    use florigen::physics::shell::ProxyResolutions;
    let full = FallSettings {
        proxies: ProxyResolutions {
            aero: Resolution::default(),
            ..settings.proxies
        },
        ..*settings
    };
    println!("species | petal-s | CPU s 16×8 | CPU s 256×128 | × real time 16×8 / 256×128 | descent m/s proxy / full | drift m proxy / full | flutter Hz proxy / full");
    let dir = species_dir().unwrap_or_else(|| "species".into());
    for name in ["gardenia", "lily", "lotus", "orchid", "tulip"] {
        let table = florigen::species::load(&dir.join(format!("{name}.json"))).unwrap();
        let run = |plant: &florigen::geometry::plant::PlantGeometry, s: &FallSettings| {
            let c = cpu_seconds();
            let reports: Vec<_> = Beaufort::ALL
                .iter()
                .map(|&w| fall::report(&fall::simulate(&table, plant, w, s).unwrap()))
                .collect();
            let mean = |f: &dyn Fn(&fall::FallReport) -> f64| {
                reports.iter().map(f).sum::<f64>() / reports.len() as f64
            };
            let petal_seconds: f64 = reports
                .iter()
                .map(|r| r.release_to_rest_s * r.petals as f64)
                .sum();
            (
                (cpu_seconds() - c, petal_seconds),
                mean(&|r| r.descent_speed),
                mean(&|r| r.drift_m),
                mean(&|r| r.flutter_hz),
            )
        };
        let coarse = florigen::geometry::plant::grow(&table, Resolution::default());
        let fine = florigen::geometry::plant::grow(&table, Resolution { nu: 256, nv: 128 });
        let ((cpu_coarse, secs), v, d, f) = run(&coarse, settings);
        let ((cpu_fine, secs_fine), ..) = run(&fine, settings);
        let (_, v_full, d_full, f_full) = run(&coarse, &full);
        println!(
            "{name} | {secs:.1} | {cpu_coarse:.3} | {cpu_fine:.3} | {:.0} / {:.0} | {v:.2} / {v_full:.2} ({:+.0} %) | {d:.2} / {d_full:.2} ({:+.0} %) | {f:.1} / {f_full:.1} ({:+.0} %)",
            secs / cpu_coarse,
            secs_fine / cpu_fine,
            (v / v_full - 1.0) * 100.0,
            (d / d_full - 1.0) * 100.0,
            (f / f_full - 1.0) * 100.0
        );
    }
}

fn median(mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[2]
}

/// The first version of the reduction: extend the span one sample at a time.
fn reduce_linear(times: &[f64], tr: &[DVec3], rot: &[DQuat], tol: Tolerance) -> Vec<usize> {
    let n = times.len();
    let fits = |a: usize, b: usize| {
        (a + 1..b).all(|k| {
            let s = (times[k] - times[a]) / (times[b] - times[a]);
            (tr[a].lerp(tr[b], s) - tr[k]).length() <= tol.translation_m
                && rot[a].slerp(rot[b], s).angle_between(rot[k]) <= tol.rotation_rad
        })
    };
    let (mut keep, mut anchor, mut end) = (vec![0], 0, 2);
    while end < n {
        if !fits(anchor, end) {
            anchor = end - 1;
            keep.push(anchor);
        }
        end += 1;
    }
    keep.push(n - 1);
    keep
}

fn main() {
    if !std::env::args().any(|a| a == "--quick") {
        micro_benchmarks();
    }
    whole_build();
    bytes_per_part();
}

fn micro_benchmarks() {
    let table = florigen::species::load(std::path::Path::new("species/tulip.json")).unwrap();
    let plant = florigen::geometry::plant::grow(&table, Default::default());
    let settings = FallSettings::default();

    let mut results = Vec::new();
    let (sim, sim_cpu) = median_with_cpu(|| {
        results = Beaufort::ALL
            .iter()
            .map(|&w| fall::simulate(&table, &plant, w, &settings).unwrap())
            .collect()
    });
    let petal_seconds: f64 = results
        .iter()
        .flat_map(|r| &r.petals)
        .map(|p| *p.times.last().unwrap())
        .sum();
    println!(
        "fall simulation (tulip, 3 winds, drawn 16×8): {petal_seconds:.1} petal-seconds in {sim:.3} s wall, {sim_cpu:.3} s CPU = {:.0}x real time per petal (CPU; {:.0}x by the wall on this shared machine)",
        petal_seconds / sim_cpu,
        petal_seconds / sim
    );
    fall_cost_and_proxy_error(&settings);
    let tol = Tolerance::default();
    let petals: Vec<_> = results.iter().flat_map(|r| r.petals.clone()).collect();
    let (mut keys_fast, mut keys_slow) = (0, 0);
    let fast = median(|| {
        keys_fast = petals
            .iter()
            .map(|p| reduce(&p.times, &p.translations, &p.rotations, tol, |_, _| true).len())
            .sum()
    });
    let slow = median(|| {
        keys_slow = petals
            .iter()
            .map(|p| reduce_linear(&p.times, &p.translations, &p.rotations, tol).len())
            .sum()
    });
    let samples: usize = petals.iter().map(|p| p.times.len()).sum();
    println!(
        "key reduction of {samples} samples: galloping {fast:.4} s ({keys_fast} keys) vs one-at-a-time {slow:.4} s ({keys_slow} keys): {:.1}x faster",
        slow / fast
    );

    let exemplar = venation::grow(table.seed);
    let n = leaves::FULL_SIZE;
    let synth = median(|| {
        synthesis::tile_and_blend(
            &[&exemplar.veins, &exemplar.mottle],
            exemplar.size,
            n,
            leaves::SYNTHESIS_CELLS,
            1,
        );
    });
    let tiled = median(|| {
        let e = exemplar.size;
        let _: Vec<Vec<f32>> = [&exemplar.veins, &exemplar.mottle]
            .iter()
            .map(|c| (0..n * n).map(|i| c[(i / n % e) * e + i % n % e]).collect())
            .collect();
    });
    let structure = leaves::structure(table.seed, leaves::FULL_SIZE);
    let stage = median(|| {
        leaves::stage_texture(&structure, leaves::STAGES[2], &table.leaves);
    });
    println!("512² lamina: tiling and blending {:.1} ms vs plain tiling {:.2} ms ({:.0}x); colouring one stage {:.1} ms", synth * 1e3, tiled * 1e3, synth / tiled, stage * 1e3);

    // The writer's downsampling of a leaf stage (512² → 256²): ours against the library's
    // resize it replaced, which gives the same bytes.
    let image = leaves::stage_texture(&structure, leaves::STAGES[2], &table.leaves);
    let half = leaves::FULL_SIZE as u32 / 2;
    let (mut ours, mut theirs) = (None, None);
    let (ours_cpu, theirs_cpu) = (
        median_with_cpu(|| ours = Some(florigen::resample::lanczos3_resize(&image, half, half))).1,
        median_with_cpu(|| {
            let filter = image::imageops::FilterType::Lanczos3;
            theirs = Some(image::imageops::resize(&image, half, half, filter))
        })
        .1,
    );
    println!(
        "Lanczos-3 512² → 256²: ours {:.2} ms CPU vs image's resize {:.2} ms ({:.1}x), same bytes: {}",
        ours_cpu * 1e3,
        theirs_cpu * 1e3,
        theirs_cpu / ours_cpu,
        ours == theirs
    );
}

fn tables() -> Vec<florigen::species::source::TableSource> {
    let config = florigen::build::BuildConfig {
        species_dir: species_dir(),
        ..Default::default()
    };
    florigen::build::resolve_inputs(&config).expect("bundled species")
}

fn config(
    out: &Path,
    jobs: usize,
    write: florigen::gltf_writer::WriteOptions,
) -> florigen::build::BuildConfig {
    florigen::build::BuildConfig {
        out_dir: out.to_path_buf(),
        species_dir: species_dir(),
        jobs,
        write,
        ..Default::default()
    }
}

/// Builds every species; returns (wall s, CPU s of all threads, per-stage s summed over
/// species, in stage order).
fn build_everything(out: &Path, jobs: usize) -> (f64, f64, Vec<(&'static str, f64)>) {
    let tables = tables();
    let config = config(out, jobs, Default::default());
    let (started, cpu) = (Instant::now(), process_cpu_seconds());
    let results = florigen::build::build_all(&tables, &config, |_, _| {}).unwrap();
    let wall = started.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds() - cpu;
    let mut stages: Vec<(&'static str, f64)> = Vec::new();
    for built in results.into_iter().map(|r| r.expect("species builds")) {
        for (stage, t) in built.timings.stages {
            match stages.iter_mut().find(|(s, _)| *s == stage) {
                Some(entry) => entry.1 += t,
                None => stages.push((stage, t)),
            }
        }
    }
    (wall, cpu, stages)
}

/// Builds every species with another florigen binary as the CLI runs it (`build --timings`);
/// returns (wall s, CPU s of all its threads, per-stage s summed over species, in stage order).
fn build_with(binary: &Path, out: &Path, jobs: usize) -> (f64, f64, Vec<(String, f64)>) {
    let mut command = std::process::Command::new(binary);
    command
        .args(["build", "--timings", "--jobs", &jobs.to_string(), "-o"])
        .arg(out);
    if let Some(dir) = species_dir() {
        command.arg("--species-dir").arg(dir);
    }
    let (started, cpu) = (Instant::now(), children_cpu_seconds());
    let output = command.output().expect("the baseline binary runs");
    let (wall, cpu) = (
        started.elapsed().as_secs_f64(),
        children_cpu_seconds() - cpu,
    );
    assert!(output.status.success(), "the baseline build failed");
    let mut stages: Vec<(String, f64)> = Vec::new();
    let text = String::from_utf8_lossy(&output.stdout);
    // Lines "      timings: geometry 0.010 s, bloom 0.000 s, fall (3 winds) 1.320 s, ...".
    for line in text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("timings: "))
    {
        for item in line.split(", ") {
            let Some((stage, t)) = item
                .strip_suffix(" s")
                .and_then(|i| i.rsplit_once(' '))
                .and_then(|(stage, t)| Some((stage, t.parse::<f64>().ok()?)))
            else {
                continue;
            };
            match stages.iter_mut().find(|(s, _)| s == stage) {
                Some(entry) => entry.1 += t,
                None => stages.push((stage.to_string(), t)),
            }
        }
    }
    (wall, cpu, stages)
}

/// Median of a sample.
fn med(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Of several runs' stage times, the run whose total is nearest `total`.
fn nearest_run<S>(runs: &[Vec<(S, f64)>], total: f64) -> &Vec<(S, f64)> {
    let sum = |s: &Vec<(S, f64)>| s.iter().map(|x| x.1).sum::<f64>();
    runs.iter()
        .min_by(|a, b| (sum(a) - total).abs().total_cmp(&(sum(b) - total).abs()))
        .expect("at least one run")
}

/// The whole build against `--baseline`'s, alternating run by run: whole-build wall and CPU on
/// 1 and `jobs` threads, and the README's stage table (one thread, summed over species).
fn whole_build_against(baseline: &Path, jobs: usize, runs: usize) {
    let (ours_dir, theirs_dir) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // Per thread count (1, jobs): wall and CPU samples, ours and the baseline's.
    let mut ours = [[Vec::new(), Vec::new()], [Vec::new(), Vec::new()]];
    let mut theirs = [[Vec::new(), Vec::new()], [Vec::new(), Vec::new()]];
    let (mut our_stages, mut their_stages) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        for (k, threads) in [1, jobs].into_iter().enumerate() {
            let (wall, cpu, stages) = build_everything(ours_dir.path(), threads);
            ours[k][0].push(wall);
            ours[k][1].push(cpu);
            let (b_wall, b_cpu, b_stages) = build_with(baseline, theirs_dir.path(), threads);
            theirs[k][0].push(b_wall);
            theirs[k][1].push(b_cpu);
            if threads == 1 {
                our_stages.push(stages);
                their_stages.push(b_stages);
            }
        }
    }
    println!(
        "\nwhole build against {} (median of {runs}, alternating):",
        baseline.display()
    );
    for (k, threads) in [1, jobs].into_iter().enumerate() {
        let (w, c) = (med(&mut ours[k][0]), med(&mut ours[k][1]));
        let (bw, bc) = (med(&mut theirs[k][0]), med(&mut theirs[k][1]));
        println!(
            "  {threads} thread(s): baseline {bw:.2} s wall, {bc:.2} s CPU; this {w:.2} s wall, {c:.2} s CPU: {:.2}x the wall, {:.2}x the CPU",
            w / bw,
            c / bc
        );
    }
    let ours_run = nearest_run(&our_stages, med(&mut ours[0][0]));
    let theirs_run = nearest_run(&their_stages, med(&mut theirs[0][0]));
    let (total, b_total) = (
        ours_run.iter().map(|x| x.1).sum::<f64>(),
        theirs_run.iter().map(|x| x.1).sum::<f64>(),
    );
    println!("\n| stage | baseline s | share | this s | share | this / baseline |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (stage, t) in ours_run {
        let b = theirs_run
            .iter()
            .find(|(s, _)| s == stage)
            .map_or(f64::NAN, |x| x.1);
        // A stage under a millisecond has no ratio worth printing.
        let ratio = match b >= 1e-3 {
            true => format!("{:.2}", t / b),
            false => "—".to_string(),
        };
        println!(
            "| {stage} | {b:.3} | {:.0} % | {t:.3} | {:.0} % | {ratio} |",
            100.0 * b / b_total,
            100.0 * t / total,
        );
    }
}

fn whole_build() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = florigen::build::default_jobs();
    let runs = 3;
    if let Some(baseline) = baseline_binary() {
        whole_build_against(&baseline, jobs, runs);
        return;
    }
    let (mut one, mut many, mut cpu) = (Vec::new(), Vec::new(), Vec::new());
    let mut stages = Vec::new();
    for _ in 0..runs {
        let (wall, c, s) = build_everything(dir.path(), 1);
        one.push(wall);
        cpu.push(c);
        stages.push(s);
        many.push(build_everything(dir.path(), jobs).0);
    }
    let (t1, tn, c1) = (med(&mut one), med(&mut many), med(&mut cpu));
    println!(
        "\nwhole build of {} species (median of {runs}):",
        tables().len()
    );
    println!(
        "  1 thread (baseline) {t1:.2} s wall, {c1:.2} s CPU; {jobs} threads {tn:.2} s wall: {:.2}x faster; CPU over {jobs} cores {:.2} s (the wall time a machine with {jobs} free cores approaches)",
        t1 / tn,
        c1 / jobs as f64
    );
    let median_run = nearest_run(&stages, t1);
    let total: f64 = median_run.iter().map(|x| x.1).sum();
    println!("  stages on 1 thread, summed over species:");
    for (stage, t) in median_run {
        println!("    {stage:<18} {t:>6.3} s  {:>4.0} %", 100.0 * t / total);
    }
}

/// Bytes of a GLB by part: (file, JSON, images, geometry, animation), counting each
/// bufferView once at its stored (for meshopt: compressed) length.
fn parts(file: &Path) -> [usize; 5] {
    let bytes = std::fs::read(file).unwrap();
    let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
    let root: serde_json::Value = serde_json::from_slice(&glb.json).unwrap();
    let views = root["bufferViews"].as_array().unwrap();
    let stored = |v: &serde_json::Value| {
        v["extensions"]["EXT_meshopt_compression"]["byteLength"]
            .as_u64()
            .or(v["byteLength"].as_u64())
            .unwrap() as usize
    };
    let view_of = |accessor: &serde_json::Value| {
        root["accessors"][accessor.as_u64().unwrap() as usize]["bufferView"].as_u64()
    };
    let mut kind = vec![0u8; views.len()]; // 1 image, 2 geometry, 3 animation
    for image in root["images"].as_array().into_iter().flatten() {
        kind[image["bufferView"].as_u64().unwrap() as usize] = 1;
    }
    for mesh in root["meshes"].as_array().into_iter().flatten() {
        for prim in mesh["primitives"].as_array().unwrap() {
            let mut accessors: Vec<&serde_json::Value> =
                prim["attributes"].as_object().unwrap().values().collect();
            accessors.push(&prim["indices"]);
            for target in prim["targets"].as_array().into_iter().flatten() {
                accessors.extend(target.as_object().unwrap().values());
            }
            for a in accessors {
                if let Some(v) = view_of(a) {
                    kind[v as usize] = 2;
                }
            }
        }
    }
    for anim in root["animations"].as_array().into_iter().flatten() {
        for sampler in anim["samplers"].as_array().unwrap() {
            for a in [&sampler["input"], &sampler["output"]] {
                if let Some(v) = view_of(a) {
                    kind[v as usize] = 3;
                }
            }
        }
    }
    let mut out = [bytes.len(), glb.json.len(), 0, 0, 0];
    for (view, k) in views.iter().zip(&kind) {
        if *k > 0 {
            out[*k as usize + 1] += stored(view);
        }
    }
    out
}

fn bytes_per_part() {
    use florigen::gltf_writer::WriteOptions;
    let (plain, packed) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let tables = tables();
    let jobs = florigen::build::default_jobs();
    florigen::build::build_all(
        &tables,
        &config(plain.path(), jobs, Default::default()),
        |_, _| {},
    )
    .unwrap();
    let compressed = WriteOptions::compressed(Default::default());
    florigen::build::build_all(&tables, &config(packed.path(), jobs, compressed), |_, _| {})
        .unwrap();
    println!("\nbytes per part, KiB (PNG: the same textures stored as PNG, the former encoding):");
    println!(
        "  {:<10} {:>8} {:>7} {:>8} {:>7} {:>9} {:>10} | {:>8} {:>7} {:>7} {:>8} {:>9} {:>6}",
        "species",
        "PNG img",
        "file",
        "JSON",
        "images",
        "geometry",
        "animation",
        "compress",
        "JSON",
        "images",
        "geometry",
        "animation",
        "ratio"
    );
    let kib = |b: usize| b as f64 / 1024.0;
    for table in &tables {
        let name = table.name.clone();
        let species = table.load().unwrap();
        let (scene, _, _) =
            florigen::build::plant_scene(&name, &species, &Default::default()).unwrap();
        let png: usize = scene
            .textures
            .iter()
            .map(|t| {
                let mut png = Vec::new();
                t.image
                    .write_with_encoder(image::codecs::png::PngEncoder::new(&mut png))
                    .unwrap();
                png.len()
            })
            .sum();
        let a = parts(&plain.path().join(format!("{name}.glb")));
        let b = parts(&packed.path().join(format!("{name}.glb")));
        println!(
            "  {name:<10} {:>8.1} {:>7.1} {:>8.1} {:>7.1} {:>9.1} {:>10.1} | {:>8.1} {:>7.1} {:>7.1} {:>8.1} {:>9.1} {:>5.2}x",
            kib(png), kib(a[0]), kib(a[1]), kib(a[2]), kib(a[3]), kib(a[4]),
            kib(b[0]), kib(b[1]), kib(b[2]), kib(b[3]), kib(b[4]), b[0] as f64 / a[0] as f64
        );
    }
}
