//! The command line, run as a user would: the real binary in a temporary folder.

mod common;
use common::*;

fn run(args: &[&str]) -> std::process::Output {
    florigen().args(args).output().expect("run florigen")
}

#[test]
fn help_explains_every_subcommand() {
    let out = run(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for word in ["build", "preview", "inspect", "schema"] {
        assert!(text.contains(word), "{text}");
    }
    let build = String::from_utf8_lossy(&run(&["build", "--help"]).stdout).to_string();
    for flag in [
        "--out",
        "--previews",
        "--report",
        "--wind",
        "--layout",
        "species/<name>.json",
    ] {
        assert!(build.contains(flag), "build --help lacks {flag}: {build}");
    }
}

#[test]
fn inspect_reports_what_the_file_holds() {
    let file = glb("orchid");
    let out = run(&["inspect", file.to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "node tree:",
        "petal.2.0",
        "bloom",
        "fall_strong",
        "lifecycle",
        "targets: opening, bloom",
        "draw calls",
    ] {
        assert!(text.contains(needle), "inspect lacks {needle}:\n{text}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&run(&["inspect", "--json", file.to_str().unwrap()]).stdout)
            .unwrap();
    let asset = florigen::gltf_reader::load(&file).unwrap();
    assert_eq!(json["nodes"], asset.nodes.len());
    assert_eq!(json["clips"].as_array().unwrap().len(), 6);
    let b = &json["bytes"];
    let parts = b["json"].as_u64().unwrap()
        + b["geometry"].as_u64().unwrap()
        + b["animation"].as_u64().unwrap()
        + b["images"].as_u64().unwrap();
    let total = json["file_bytes"].as_u64().unwrap();
    assert!(
        parts <= total && parts as f64 > 0.95 * total as f64,
        "parts {parts} of {total}"
    );
}

#[test]
fn preview_renders_a_frame_and_a_contact_sheet_from_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = glb("tulip");
    let frame = dir.path().join("frame.png");
    let out = run(&[
        "preview",
        file.to_str().unwrap(),
        "--clip",
        "bloom",
        "--time",
        "5",
        "--size",
        "96",
        "-o",
        frame.to_str().unwrap(),
    ]);
    assert_success(&out, "preview of the tulip");
    let img = image::open(&frame).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (96, 96));
    // The yellow flower is in the picture.
    assert!(
        img.pixels().any(|p| p[0] > 180 && p[1] > 140 && p[2] < 90),
        "no tulip-yellow pixel"
    );
    let sheet = dir.path().join("sheet.png");
    let out = run(&[
        "preview",
        file.to_str().unwrap(),
        "--clip",
        "fall_breeze",
        "--frames",
        "4",
        "--columns",
        "2",
        "--size",
        "64",
        "-o",
        sheet.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert_eq!(
        image::open(&sheet).unwrap().to_rgb8().dimensions(),
        (128, 128)
    );
    let out = run(&["preview", file.to_str().unwrap(), "--clip", "nope"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no clip named \"nope\" (clips: bloom, fall_calm, fall_breeze, fall_strong, seasons, lifecycle)"));
}

#[test]
fn build_writes_previews_and_prints_the_fall_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[
        "build",
        "lily",
        "--previews",
        "--report",
        "--wind",
        "strong",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    assert_success(&out, "build lily --previews --report");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("[1/1] lily") && text.contains("built 1 species"),
        "{text}"
    );
    // It says what it wrote and where.
    let folder = dir.path().join("previews");
    assert!(
        text.contains(&format!(
            "previews: 6 contact sheets in {}",
            folder.display()
        )) && text.contains("lily-bloom.png, lily-fall_calm.png"),
        "{text}"
    );
    for wind in ["calm", "breeze", "strong"] {
        assert!(
            text.lines()
                .any(|l| l.starts_with("lily") && l.contains(wind)),
            "report row for {wind}: {text}"
        );
    }
    for clip in [
        "bloom",
        "fall_calm",
        "fall_breeze",
        "fall_strong",
        "seasons",
        "lifecycle",
    ] {
        assert!(
            dir.path()
                .join(format!("previews/lily-{clip}.png"))
                .exists(),
            "{clip} preview"
        );
    }
    let asset = florigen::gltf_reader::load(&dir.path().join("lily.glb")).unwrap();
    let life = asset.clip("lifecycle").unwrap();
    let strong = asset.clip("fall_strong").unwrap();
    let bloom = asset.clip("bloom").unwrap();
    // Bloom, pause, the strong fall, then the leaves' ageing (lily: senescent_s − mature_s).
    let table = florigen::species::load(&table_path("lily")).unwrap();
    let ageing = (table.leaves.seasons.senescent_s - table.leaves.seasons.mature_s) as f32;
    let expected =
        bloom.duration() + florigen::build::LIFECYCLE_PAUSE_S + strong.duration() + ageing;
    assert!(
        (life.duration() - expected).abs() < 1e-3,
        "--wind strong picks the strong fall: {} vs {expected}",
        life.duration()
    );
}

// ---- issue 14: previews, inspect and the bundled species, as a user meets them ----

/// Tulip yellow (lit or in shade): clearly more red and green than blue.
fn is_yellow(p: &image::Rgb<u8>) -> bool {
    p[0] > 110 && p[1] > 80 && (p[2] as f32) < 0.6 * p[0] as f32
}

/// Part of the plant, not sky (blue strongest) or ground (grey, red barely strongest): green
/// strongest, or red strongest and clearly saturated (petals).
fn is_plant(p: &image::Rgb<u8>) -> bool {
    let [r, g, b] = p.0.map(i32::from);
    let spread = r.max(g).max(b) - r.min(g).min(b);
    (g > r && g > b && spread > 8) || (r >= g && r >= b && spread > 40)
}

fn fraction(img: &image::RgbImage, which: fn(&image::Rgb<u8>) -> bool) -> f64 {
    img.pixels().filter(|p| which(p)).count() as f64 / (img.width() * img.height()) as f64
}

/// Rows from the first to the last holding a pixel of that kind, as a fraction of the height.
fn vertical_extent(img: &image::RgbImage, which: fn(&image::Rgb<u8>) -> bool) -> f64 {
    let rows: Vec<u32> = (0..img.height())
        .filter(|&y| (0..img.width()).any(|x| which(img.get_pixel(x, y))))
        .collect();
    match (rows.first(), rows.last()) {
        (Some(a), Some(b)) => (b - a + 1) as f64 / img.height() as f64,
        _ => 0.0,
    }
}

fn preview(args: &[&str]) -> (std::process::Output, image::RgbImage, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("p.png");
    let mut all: Vec<&str> = vec!["preview"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--size", "120", "-o", png.to_str().unwrap()]);
    let out = run(&all);
    assert_success(&out, &all);
    let img = image::open(&png).unwrap().to_rgb8();
    (out, img, dir)
}

fn stderr_of(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "{args:?} should be refused");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn single_frame_frames_the_camera_on_the_pose_at_its_time() {
    let tulip = glb("tulip");
    let file = tulip.to_str().unwrap();
    let asset = florigen::gltf_reader::load(&tulip).unwrap();
    let bloom_end = asset.clip("bloom").unwrap().duration().to_string();
    // Full bloom, framed on the flower: the open flower fills the frame and is not cropped
    // (framed at t = 0 the bud's small box cut the open flower off at every edge: it covered
    // 0.59 of the frame and touched all four edges; now 0.23 and none).
    let (_, img, _d) = preview(&[
        file, "--clip", "bloom", "--time", &bloom_end, "--focus", "flower",
    ]);
    let yellow = fraction(&img, is_yellow);
    assert!(yellow > 0.15, "open flower covers {yellow:.2} of the frame");
    let (w, h) = img.dimensions();
    let on_border = (0..w)
        .flat_map(|x| [(x, 0), (x, h - 1)])
        .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]))
        .filter(|&(x, y)| is_yellow(img.get_pixel(x, y)))
        .count();
    assert_eq!(on_border, 0, "the open flower touches the frame's edge");
    // A falling petal at 3 s of the calm fall, framed on itself: the petal, not the sky
    // (framed on its pose at t = 0 it covered 0.007 of the frame; now 0.13).
    let (_, img, _d) = preview(&[
        file,
        "--clip",
        "fall_calm",
        "--time",
        "3",
        "--focus",
        "petal.0.0",
    ]);
    let yellow = fraction(&img, is_yellow);
    assert!(yellow > 0.08, "petal covers {yellow:.3} of the frame");
}

#[test]
fn time_without_clip_is_refused_naming_the_flag() {
    let err = stderr_of(&["preview", glb("tulip").to_str().unwrap(), "--time", "2"]);
    assert!(err.contains("--time needs --clip"), "{err}");
    assert!(err.contains("clips: bloom, fall_calm"), "{err}");
}

#[test]
fn frames_and_times_out_of_range_are_refused() {
    let tulip = glb("tulip");
    let file = tulip.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["--frames", "0"], "--frames must be in 1..=64 (got 0)"),
        (&["--frames", "65"], "--frames must be in 1..=64 (got 65)"),
        (
            &["--clip", "bloom", "--time", "NaN"],
            "--time must be a finite number",
        ),
        (
            &["--clip", "bloom", "--time", "inf"],
            "--time must be a finite number",
        ),
        (
            &["--clip", "bloom", "--time=-1"],
            "--time must be a finite number",
        ),
        (
            &["--clip", "bloom", "--time", "60"],
            "past the end of clip \"bloom\"",
        ),
        (
            &["--clip", "bloom", "--time", "1", "--frames", "4"],
            "give one of them",
        ),
        (&["--frames", "64", "--size", "4096"], "Mpx sheet"),
    ];
    for (args, expected) in cases {
        let mut all = vec!["preview", file];
        all.extend_from_slice(args);
        let err = stderr_of(&all);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    let help = String::from_utf8_lossy(&run(&["preview", "--help"]).stdout).into_owned();
    assert!(
        help.contains("1..=64"),
        "--help states the frame cap: {help}"
    );
}

#[test]
fn default_single_frame_names_hold_clip_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tulip.glb");
    std::fs::copy(glb("tulip"), &file).unwrap();
    for t in ["1", "2.5"] {
        let out = run(&[
            "preview",
            file.to_str().unwrap(),
            "--clip",
            "bloom",
            "--time",
            t,
            "--size",
            "32",
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success() && stdout.contains(&format!("tulip-bloom-{t}s.png")));
    }
    let a = std::fs::read(dir.path().join("tulip-bloom-1s.png")).unwrap();
    let b = std::fs::read(dir.path().join("tulip-bloom-2.5s.png")).unwrap();
    assert_ne!(a, b, "two times, two pictures");
}

/// The clip with the stem's joints held at rest and every petal's keys taken back into its
/// flower's frame as the clip sways it (a petal hangs apart from its flower, under `petals`,
/// and follows the swaying flower by keys until it is shed: README's node table), so that
/// the petals keep their place relative to the unswayed flower, in flight too.
fn unswayed(
    asset: &florigen::gltf_reader::Asset,
    clip: &florigen::gltf_reader::ClipData,
) -> florigen::gltf_reader::ClipData {
    use florigen::gltf_reader::{Path_, Pose};
    let parent = |i: usize| (0..asset.nodes.len()).find(|&p| asset.nodes[p].children.contains(&i));
    let mut out = clip.clone();
    out.channels
        .retain(|c| !asset.nodes[c.node].name.starts_with("stem.joint."));
    for channel in out.channels.iter_mut() {
        let name = &asset.nodes[channel.node].name;
        let Some(holder) = parent(channel.node).filter(|_| florigen::names::is_petal(name)) else {
            continue;
        };
        let holder_name = &asset.nodes[holder].name;
        let Some(head) = holder_name
            .strip_suffix(florigen::names::PETALS)
            .map(|prefix| match prefix.strip_suffix('.') {
                Some(flower) => flower.to_string(),
                None => florigen::names::FLOWER.to_string(),
            })
            .and_then(|flower| asset.node(&flower))
        else {
            continue;
        };
        let width = channel.width;
        for (k, &t) in channel.times.iter().enumerate() {
            let pose = Pose::at(asset, Some(clip), t);
            let world = pose.world(asset);
            let swayed = world[holder].inverse() * world[head];
            let (_, r, tr) =
                (swayed.inverse() * pose.local(channel.node)).to_scale_rotation_translation();
            let value = &mut channel.values[k * width..(k + 1) * width];
            match channel.path {
                Path_::Translation => value.copy_from_slice(&tr.to_array()),
                Path_::Rotation => value.copy_from_slice(&r.to_array()),
                _ => {}
            }
        }
    }
    out
}

#[test]
fn whole_plant_fall_sheets_keep_the_plant_large() {
    // Lotus in a strong breeze: petals carried 20 m downwind once shrank the plant to under
    // a third of the frame's height (0.28 measured); now the view covers the plant and the petals' path near it.
    for species in ["lotus", "tulip"] {
        let (_, img, _d) = preview(&[
            glb(species).to_str().unwrap(),
            "--clip",
            "fall_strong",
            "--frames",
            "1",
        ]);
        let extent = vertical_extent(&img, is_plant);
        // The plant itself sways in the clip (the lotus's top swings by up to 0.46 m, README's
        // Sway), which lowers its share of the frame whatever the petals do:
        // the framing is judged on the same clip, petals and all, with the joints held at rest
        // (the library's sheet, as the CLI draws it). Petals flown unclamped far downwind
        // would shrink the plant there just the same.
        let asset = florigen::gltf_reader::load(&glb(species)).unwrap();
        let unswayed = unswayed(&asset, asset.clip("fall_strong").unwrap());
        let opts = florigen::preview::PreviewOptions {
            width: 120,
            height: 120,
            water: asset.stands_in_water,
            ..Default::default()
        };
        let still = florigen::preview::contact_sheet(&asset, Some(&unswayed), 1, 4, None, &opts);
        let held = vertical_extent(&still, is_plant);
        eprintln!("{species}: the plant spans {extent:.3} of the frame swaying, {held:.3} held");
        assert!(
            held > 0.55,
            "{species}: the plant spans {held:.2} of the frame's height (swaying, {extent:.2})"
        );
    }
}

#[test]
fn a_sideways_flower_is_seen_from_the_front() {
    let orchid = glb("orchid");
    let asset = florigen::gltf_reader::load(&orchid).unwrap();
    // The flower's axis (+Y of its node) in the rest pose, projected on the ground.
    let world = florigen::gltf_reader::Pose::rest(&asset).world(&asset);
    // The first flower to open: the one the preview faces.
    let table = florigen::species::load(&table_path("orchid")).unwrap();
    let first = florigen::names::flower_node(table.single_flower(), 0);
    let axis = world[asset.node(&first).unwrap()].transform_vector3(glam::Vec3::Y);
    let facing_deg = axis.x.atan2(axis.z).to_degrees();
    assert!(
        axis.y < 0.9,
        "the orchid faces sideways (axis {axis:?}), else this test checks nothing"
    );
    let (out, _, _d) = preview(&[orchid.to_str().unwrap(), "--clip", "bloom", "--time", "5"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let azimuth: f32 = stdout
        .split("azimuth ")
        .nth(1)
        .and_then(|s| s.split('°').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no azimuth in {stdout}"));
    let off = (azimuth - facing_deg).rem_euclid(360.0);
    let off = off.min(360.0 - off);
    assert!(
        off < 45.0,
        "camera at {azimuth}°, flower faces {facing_deg:.0}°: {off:.0}° off its front"
    );
}

#[test]
fn inspect_of_a_species_table_says_it_is_one_and_to_build_it() {
    let table = table_path("tulip");
    let err = stderr_of(&["inspect", table.to_str().unwrap()]);
    assert!(
        err.contains("this is a species table, not a glTF file"),
        "{err}"
    );
    assert!(err.contains("florigen build"), "{err}");
    assert!(!err.contains("missing field"), "{err}");
    // A bundled species' name where a file was meant.
    let err = stderr_of(&["inspect", "tulip"]);
    assert!(
        err.contains("tulip is a bundled species: build it with `florigen build tulip`"),
        "{err}"
    );
}

#[test]
fn an_edited_local_copy_of_a_bundled_table_is_pointed_out() {
    // The bundled table is built; the user is told their edit in ./species/ was not used.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("species")).unwrap();
    let text = std::fs::read_to_string(table_path("tulip")).unwrap();
    let edited = text.replacen("\"seed\": 1", "\"seed\": 2", 1);
    assert_ne!(edited, text, "the edit changed the table");
    std::fs::write(dir.path().join("species/tulip.json"), edited).unwrap();
    let out = florigen()
        .current_dir(dir.path())
        .args(["build", "tulip", "-o", "."])
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("note: species/tulip.json differs from the bundled tulip table")
            && err.contains("--species-dir species"),
        "{err}"
    );
}

#[test]
fn inspect_json_holds_the_node_tree_and_texture_names() {
    let file = glb("orchid");
    let json: serde_json::Value =
        serde_json::from_slice(&run(&["inspect", "--json", file.to_str().unwrap()]).stdout)
            .unwrap();
    let roots = json["node_tree"].as_array().unwrap();
    // The plant's tree, and beside it the skinned stem's node (a skinned mesh ignores its
    // node's transform: the validator wants it a root), whose joints are in the plant's tree;
    // so too each bending side axis's (the orchid's seven pedicels, `pedicel.<k>`).
    let pedicels: Vec<String> = (0..7).map(|k| florigen::names::pedicel(Some(k))).collect();
    assert_eq!(
        roots.len(),
        2 + pedicels.len(),
        "the plant, its skinned stem and its skinned pedicels"
    );
    let root = |name: &str| {
        roots
            .iter()
            .find(|r| r["name"] == name)
            .unwrap_or_else(|| panic!("a root {name}"))
    };
    let (plant, stem) = (root("orchid"), root("stem"));
    assert!(stem["mesh"].is_string());
    assert_eq!(count(stem), 1, "the skinned stem's node holds nothing");
    fn find<'a>(node: &'a serde_json::Value, name: &str) -> Option<&'a serde_json::Value> {
        if node["name"] == name {
            return Some(node);
        }
        node["children"]
            .as_array()?
            .iter()
            .find_map(|c| find(c, name))
    }
    /// Each named node is a child of the one before it, the first of `top`.
    fn hangs_in_a_chain(top: &serde_json::Value, names: impl Iterator<Item = String>) {
        let mut joint = top;
        for name in names {
            joint = joint["children"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["name"] == name.as_str())
                .unwrap_or_else(|| panic!("{name} hangs under the joint below it"));
        }
    }
    fn count(node: &serde_json::Value) -> usize {
        1 + node["children"]
            .as_array()
            .map_or(0, |c| c.iter().map(count).sum())
    }
    for pedicel in &pedicels {
        let node = root(pedicel);
        assert!(node["mesh"].is_string());
        assert_eq!(count(node), 1, "the skinned {pedicel}'s node holds nothing");
        // Its joints hang in a chain under the stem joint it grows from.
        let first = find(plant, &florigen::names::axis_joint(pedicel, 0))
            .unwrap_or_else(|| panic!("{pedicel}.joint.0 in the tree"));
        hangs_in_a_chain(
            first,
            (1..5).map(|j| florigen::names::axis_joint(pedicel, j)),
        );
    }
    assert_eq!(
        count(plant) + count(stem) + pedicels.iter().map(|p| count(root(p))).sum::<usize>(),
        json["nodes"].as_u64().unwrap() as usize
    );
    // The stem's joints hang in a chain from its fixed base, under the plant's root.
    let base = find(plant, florigen::names::STEM_BASE).expect("stem.base in the tree");
    hangs_in_a_chain(base, (0..5).map(florigen::names::stem_joint));
    let table = florigen::species::load(&table_path("orchid")).unwrap();
    let single = table.single_flower();
    let flowers = table.flower_plans().len();
    for k in 0..flowers {
        let head = florigen::names::flower_node(single, k);
        let petal = florigen::names::in_flower((!single).then_some(k), "petal.2.0");
        let flower = find(plant, &head).unwrap_or_else(|| panic!("{head} in the tree"));
        assert!(find(flower, &petal).is_some(), "{petal} hangs under {head}");
    }
    let leaf = find(plant, "leaf.0.spring").expect("leaf.0.spring in the tree");
    assert!(leaf["mesh"].is_string());
    // Texture names as the text shows them.
    let text =
        String::from_utf8_lossy(&run(&["inspect", file.to_str().unwrap()]).stdout).into_owned();
    let textures = json["textures"].as_array().unwrap();
    assert!(!textures.is_empty());
    for t in textures {
        let name = t["name"].as_str().unwrap();
        assert!(!name.is_empty() && text.contains(name), "texture {name}");
    }
}

#[test]
fn resolution_u_1_is_refused_with_the_accepted_range() {
    let err = stderr_of(&["build", "tulip", "--resolution-u", "1"]);
    assert!(
        err.contains("--resolution-u") && err.contains("2..=256"),
        "{err}"
    );
    let err = stderr_of(&["build", "tulip", "--resolution-v", "0"]);
    assert!(
        err.contains("--resolution-v") && err.contains("1..=256"),
        "{err}"
    );
}

#[test]
fn list_prints_every_bundled_species_and_its_clips() {
    let out = run(&["list", "-o", built().to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let mut listed = 0;
    for name in SPECIES {
        let table = florigen::species::load(&table_path(name)).unwrap();
        assert!(
            text.contains(&format!(
                "{name:<10} {} ({})",
                table.common_name, table.latin_name
            )),
            "{name}: {text}"
        );
        listed += 1;
    }
    assert_eq!(listed, 5);
    assert_eq!(text.matches("clips: bloom ").count(), 5, "{text}");
    assert!(
        text.contains("fall_strong") && text.contains("lifecycle"),
        "{text}"
    );
    // Without built files the clip names still show.
    let empty = tempfile::tempdir().unwrap();
    let out = run(&["list", "-o", empty.path().to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("clips: bloom, fall_calm, fall_breeze, fall_strong, seasons, lifecycle"),
        "{text}"
    );
}

#[test]
fn bundled_species_build_from_any_folder_and_species_dir_overrides() {
    let dir = tempfile::tempdir().unwrap();
    let run_in = |args: &[&str]| {
        florigen()
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap()
    };
    // No species/ here: the tables are inside the binary.
    let out = run_in(&["build", "lily", "-o", "."]);
    assert_success(&out, "build lily outside the repository");
    assert!(dir.path().join("lily.glb").exists());
    // A wrong name lists what exists and says how to use a folder.
    let out = run_in(&["build", "rosa"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains(
            "rosa: no such species among the bundled tables (gardenia, lily, lotus, orchid, tulip)"
        ) && err.contains("--species-dir"),
        "{err}"
    );
    // --species-dir reads that folder: a renamed tulip builds as `rose`.
    let tables = dir.path().join("tables");
    std::fs::create_dir(&tables).unwrap();
    std::fs::copy(table_path("tulip"), tables.join("rose.json")).unwrap();
    let out = run_in(&["build", "rose", "--species-dir", "tables", "-o", "."]);
    assert_success(&out, "build rose --species-dir tables");
    assert!(dir.path().join("rose.glb").exists());
    let out = run_in(&["build", "tulip", "--species-dir", "tables"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("looked for tables/tulip.json; that folder holds: rose"),
        "{err}"
    );
}
