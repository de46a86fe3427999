//! `build --layout skinned` against the default node layout: the same plant, vertex for vertex,
//! at sampled times of every clip; clean in the Khronos validator; fewer draw calls, as
//! `inspect` reports them.

mod common;
use common::*;
use florigen::gltf_reader::{self, Asset, Pose};
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Every bundled species built in the skinned layout, once per test binary.
fn skinned_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temp dir");
        run_ok(
            florigen()
                .args(["build", "--layout", "skinned", "-o"])
                .arg(dir.path()),
        );
        dir
    })
    .path()
}

fn skinned(name: &str) -> PathBuf {
    skinned_dir().join(format!("{name}.glb"))
}

/// World positions of every drawn part at time t of a clip, by the part's node name in the
/// node layout: a node's own mesh there, its vertex span (`extras.parts`) of a merged mesh here.
fn parts_at(asset: &Asset, clip: &str, t: f32) -> BTreeMap<String, Vec<Vec3>> {
    let pose = Pose::at(asset, asset.clip(clip), t);
    let world = pose.world(asset);
    let mut parts = BTreeMap::new();
    for (i, node) in asset.nodes.iter().enumerate() {
        if node.mesh.is_none() {
            continue;
        }
        let positions = pose.vertices(asset, &world, i).remove(0).0;
        let listing = node
            .extras
            .as_deref()
            .and_then(|e| serde_json::from_str::<serde_json::Value>(e).ok())
            .and_then(|e| e.get("parts").cloned());
        match listing {
            None => {
                parts.insert(node.name.clone(), positions);
            }
            Some(listing) => {
                for p in listing.as_array().expect("parts is a list") {
                    let first = p["first_vertex"].as_u64().unwrap() as usize;
                    let count = p["vertices"].as_u64().unwrap() as usize;
                    let name = p["node"].as_str().unwrap().to_string();
                    parts.insert(name, positions[first..first + count].to_vec());
                }
            }
        }
    }
    parts
}

#[test]
fn both_layouts_give_the_same_world_vertices_at_sampled_times_of_every_clip() {
    const SAMPLES: usize = 13;
    let mut compared = 0usize;
    for name in SPECIES {
        let nodes = gltf_reader::load(&glb(name)).unwrap();
        let skin = gltf_reader::load(&skinned(name)).unwrap();
        let clip_names: Vec<&str> = nodes.clips.iter().map(|c| c.name.as_str()).collect();
        let theirs: Vec<&str> = skin.clips.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(clip_names, theirs, "{name}: the same clips");
        for clip in &nodes.clips {
            let duration = clip.duration();
            let mut worst = (0.0f32, String::new());
            for k in 0..SAMPLES {
                let t = duration * k as f32 / (SAMPLES - 1) as f32;
                let a = parts_at(&nodes, &clip.name, t);
                let b = parts_at(&skin, &clip.name, t);
                assert_eq!(
                    a.keys().collect::<Vec<_>>(),
                    b.keys().collect::<Vec<_>>(),
                    "{name} {}: the same parts",
                    clip.name
                );
                for (part, pa) in &a {
                    let pb = &b[part];
                    assert_eq!(pa.len(), pb.len(), "{name} {part}: vertex count");
                    for (p, q) in pa.iter().zip(pb) {
                        let d = p.distance(*q);
                        if d > worst.0 {
                            worst = (d, format!("{part} at {t:.3} s"));
                        }
                        compared += 1;
                    }
                }
            }
            assert!(
                worst.0 < 1e-3,
                "{name} {}: skinned vertex {} m from the node layout's ({})",
                clip.name,
                worst.0,
                worst.1
            );
        }
    }
    // 5 species × 6 clips × 13 times × thousands of vertices.
    assert!(compared > SPECIES.len() * 6 * SAMPLES * 1000, "{compared}");
}

#[test]
fn skinned_files_pass_the_khronos_validator_with_no_errors_or_warnings() {
    let files: Vec<PathBuf> = SPECIES.iter().map(|s| skinned(s)).collect();
    assert_validator_clean(&files);
}

#[test]
fn skinned_files_are_one_skinned_mesh_per_material_with_every_node_a_joint() {
    for name in SPECIES {
        let asset = gltf_reader::load(&skinned(name)).unwrap();
        assert_eq!(asset.skins.len(), 1, "{name}: one skin");
        let drawn: Vec<usize> = (0..asset.nodes.len())
            .filter(|&i| asset.nodes[i].mesh.is_some())
            .collect();
        let mut materials: Vec<usize> = drawn
            .iter()
            .map(|&i| {
                asset.meshes[asset.nodes[i].mesh.unwrap()].primitives[0]
                    .material
                    .unwrap()
            })
            .collect();
        materials.sort_unstable();
        let before = materials.len();
        materials.dedup();
        assert_eq!(materials.len(), before, "{name}: one mesh per material");
        assert_eq!(
            materials.len(),
            asset.materials.len(),
            "{name}: every material drawn"
        );
        for &i in &drawn {
            assert_eq!(
                asset.nodes[i].skin,
                Some(0),
                "{name}: {}",
                asset.nodes[i].name
            );
            assert!(asset.roots.contains(&i), "{name}: skinned meshes are roots");
        }
        let joints = &asset.skins[0].joints;
        let undrawn = asset.nodes.len() - drawn.len();
        assert_eq!(joints.len(), undrawn, "{name}: every other node is a joint");
        // The contract's names are joints, so scripts find the parts by the same names.
        let table = florigen::species::load(&table_path(name)).unwrap();
        let single = table.single_flower();
        let prefix = (!single).then_some(0);
        let head = florigen::names::flower_node(single, 0);
        let petal = florigen::names::in_flower(prefix, "petal.0.0");
        // The stem's mesh is merged like any other (its node only held the skinned mesh); its
        // base and joints stay joints.
        let (base, top) = (
            florigen::names::STEM_BASE.to_string(),
            florigen::names::stem_joint(4),
        );
        assert!(
            asset.node("stem").is_none(),
            "{name}: the stem's mesh node stays"
        );
        for part in [&base, &top, &head, &petal, "leaf.0", "leaf.0.autumn"] {
            let Some(node) = asset.node(part) else {
                assert!(part.starts_with("leaf"), "{name}: no {part}");
                continue;
            };
            assert!(joints.contains(&node), "{name}: {part} is a joint");
        }
    }
}

#[test]
fn inspect_reports_fewer_draw_calls_for_the_skinned_layout() {
    for name in SPECIES {
        let calls = |file: &Path| {
            let out = florigen()
                .args(["inspect", "--json"])
                .arg(file)
                .output()
                .expect("run inspect");
            assert!(out.status.success());
            let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            json["draw_calls"].as_u64().unwrap()
        };
        let (nodes, skin) = (calls(&glb(name)), calls(&skinned(name)));
        let materials = gltf_reader::load(&skinned(name)).unwrap().materials.len() as u64;
        assert_eq!(skin, materials, "{name}: one draw call per material");
        assert!(
            skin < nodes,
            "{name}: skinned {skin} vs nodes {nodes} draw calls"
        );
        let text = florigen()
            .arg("inspect")
            .arg(skinned(name))
            .output()
            .expect("run inspect")
            .stdout;
        let text = String::from_utf8_lossy(&text);
        assert!(
            text.contains(&format!("{skin} draw calls")),
            "{name}: {text}"
        );
    }
}

/// World bounds (min, max) of the vertices node i draws at time t of a clip, by our sampler.
fn bounds_of(asset: &Asset, clip: &str, t: f32, nodes: &[usize]) -> (Vec3, Vec3) {
    let pose = Pose::at(asset, asset.clip(clip), t);
    let world = pose.world(asset);
    let mut b = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for &i in nodes {
        for p in pose.vertices(asset, &world, i).remove(0).0 {
            b = (b.0.min(p), b.1.max(p));
        }
    }
    b
}

fn vec3(v: &serde_json::Value) -> Vec3 {
    let c: Vec<f32> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    Vec3::new(c[0], c[1], c[2])
}

#[test]
fn three_js_plays_every_skinned_clip_where_our_sampler_does() {
    let files: Vec<PathBuf> = SPECIES.iter().map(|s| skinned(s)).collect();
    let mut compared = 0;
    for (name, r) in SPECIES
        .iter()
        .zip(node_results("three_check.mjs", "three.js", &files))
    {
        assert_eq!(
            r["errors"],
            serde_json::json!([]),
            "{name}: {}",
            r["errors"]
        );
        assert_eq!(r["webgl"], 0, "{name}: WebGL error while drawing");
        let asset = gltf_reader::load(&skinned(name)).unwrap();
        let drawn: Vec<usize> = (0..asset.nodes.len())
            .filter(|&i| asset.nodes[i].mesh.is_some())
            .collect();
        let clips = r["clips"].as_array().unwrap();
        assert_eq!(clips.len(), asset.clips.len(), "{name}: clips");
        for ours in &asset.clips {
            let theirs = client_clip(name, "three.js", clips, ours, "duration");
            let duration = ours.duration();
            assert_eq!(
                theirs["tracks"],
                ours.channels.len(),
                "{name} {}",
                ours.name
            );
            // three.js's bounds apply the morphs and the skin (Box3.setFromObject, precise),
            // per skinned mesh: a hidden season stage drawn at full size would show.
            let each = theirs["skinnedBounds"].as_array().unwrap();
            for (meshes, f) in each.iter().zip([0.0, 0.5, 1.0]) {
                for &i in &drawn {
                    let node = &asset.nodes[i].name;
                    let b = &meshes[node.as_str()];
                    let (lo, hi) = bounds_of(&asset, &ours.name, duration * f, &[i]);
                    let (tlo, thi) = (vec3(&b[0]), vec3(&b[1]));
                    let off = largest_corner_offset((tlo, thi), (lo, hi));
                    assert!(
                        off < 2e-3,
                        "{name} {} at {f}, {node}: three.js {tlo}..{thi}, ours {lo}..{hi}",
                        ours.name
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= SPECIES.len() * 6 * 3 * 10, "{compared}");
}

#[test]
fn blender_plays_every_skinned_clip_where_our_sampler_does() {
    let files: Vec<PathBuf> = SPECIES.iter().map(|s| skinned(s)).collect();
    let mut compared = 0;
    for (name, r) in SPECIES
        .iter()
        .zip(blender_results("blender_skinned.py", &files))
    {
        assert_eq!(
            r["errors"],
            serde_json::json!([]),
            "{name}: {}",
            r["errors"]
        );
        let asset = gltf_reader::load(&skinned(name)).unwrap();
        let bones: Vec<&str> = r["bones"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|b| b.as_str())
            .collect();
        for &j in &asset.skins[0].joints {
            let joint = asset.nodes[j].name.as_str();
            assert!(bones.contains(&joint), "{name}: no bone {joint}");
        }
        let drawn: Vec<usize> = (0..asset.nodes.len())
            .filter(|&i| asset.nodes[i].mesh.is_some())
            .collect();
        // Blender names a mesh object after its node or its mesh.
        let object = |i: usize, of: &serde_json::Value| -> serde_json::Value {
            let node = &asset.nodes[i];
            let mesh = &asset.meshes[node.mesh.unwrap()].name;
            of.get(&node.name)
                .or_else(|| of.get(mesh))
                .cloned()
                .unwrap_or_else(|| panic!("{name}: Blender has no object for {}", node.name))
        };
        assert_eq!(
            r["skinned"].as_array().unwrap().len(),
            drawn.len(),
            "{name}"
        );
        for &i in &drawn {
            let mesh = &asset.meshes[asset.nodes[i].mesh.unwrap()];
            if mesh.target_names.is_empty() {
                continue;
            }
            let keys = object(i, &r["shape_keys"]);
            let keys: Vec<&str> = keys
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|k| k.as_str())
                .collect();
            assert_eq!(keys[0], "Basis");
            assert_eq!(
                keys[1..],
                mesh.target_names
                    .iter()
                    .map(String::as_str)
                    .collect::<Vec<_>>()[..],
                "{name}"
            );
        }
        for clip in &asset.clips {
            let played = &r["clips"][&clip.name];
            assert!(
                played["blocks"].as_u64().unwrap() > 0,
                "{name}: {} plays nothing",
                clip.name
            );
            let fps = played["fps"].as_f64().unwrap() as f32;
            let frames = played["frames"].as_array().unwrap();
            for (frame, bounds) in frames.iter().zip(played["bounds"].as_array().unwrap()) {
                let t = (frame.as_f64().unwrap() as f32 / fps).min(clip.duration());
                for &i in &drawn {
                    let (lo, hi) = bounds_of(&asset, &clip.name, t, &[i]);
                    let b = object(i, bounds);
                    let (tlo, thi) = blender_box_in_gltf(vec3(&b[0]), vec3(&b[1]));
                    let off = largest_corner_offset((tlo, thi), (lo, hi));
                    assert!(
                        off < 2e-3,
                        "{name} {} at {t:.3} s, {}: Blender {tlo}..{thi}, ours {lo}..{hi}",
                        clip.name,
                        asset.nodes[i].name
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= SPECIES.len() * 6 * 3 * 10, "{compared}");
}
