//! Every generated file in real clients: Blender's glTF importer (headless), and three.js's
//! GLTFLoader and Babylon.js's glTF loader in headless Chromium. scripts/setup.sh installs them.

mod common;
use common::*;
use florigen::gltf_reader::{self, Path_, Pose};
use florigen::names;
use serde_json::Value;
use std::collections::BTreeSet;
use std::process::Command;

fn need(program: &str) {
    let ok = Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {program}"))
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "{program} is not installed: run scripts/setup.sh (the README's test command does)"
    );
}

#[test]
fn blender_imports_every_file_with_objects_shape_keys_and_an_action_per_clip() {
    need("blender");
    let files: Vec<_> = SPECIES.iter().map(|s| glb(s)).collect();
    for (name, r) in SPECIES
        .iter()
        .zip(blender_results("blender_import.py", &files))
    {
        assert_eq!(r["errors"], Value::Array(vec![]), "{name}: {}", r["errors"]);
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let objects = r["objects"].as_object().unwrap();
        let bones: BTreeSet<&str> = strings(&r["bones"]).collect();
        // A skin's joints (the stem's) are bones of Blender's armature; every other node is an
        // object.
        let joints: BTreeSet<usize> = asset.skins.iter().flat_map(|s| s.joints.clone()).collect();
        for (i, node) in asset.nodes.iter().map(|n| &n.name).enumerate() {
            if joints.contains(&i) {
                assert!(
                    bones.contains(node.as_str()),
                    "{name}: Blender has no bone {node}"
                );
            } else {
                assert!(
                    objects.contains_key(node),
                    "{name}: Blender has no object {node}"
                );
            }
        }
        let petals = objects.iter().filter(|(k, _)| names::is_petal(k));
        assert!(petals.clone().count() > 0, "{name}: no petal object");
        for (obj, data) in petals {
            assert_eq!(
                data["shape_keys"],
                serde_json::json!(["Basis", "opening", "bloom"]),
                "{name}/{obj}"
            );
        }
        let actions: Vec<&str> = strings(&r["actions"]).collect();
        for clip in &asset.clips {
            assert!(
                actions
                    .iter()
                    .any(|a| a.starts_with(&format!("{}_", clip.name))),
                "{name}: no action for {}",
                clip.name
            );
        }
        blender_imported_the_images(name, &asset, &r["images"]);
        blender_applied_the_materials(name, &r["materials"]);
    }
}

/// Blender imports every image the file holds, by its name, and no other image but those its
/// KHR_materials_specular conversion bakes: Blender 3.4 turns a material's specular colour
/// over a texture into images of its own, "Specular" and "Specular Tint" (numbered `.001`, …
/// when several materials need one; none when the result is uniform), so at most two per
/// material that has the extension and a texture.
fn blender_imported_the_images(name: &str, asset: &gltf_reader::Asset, reported: &Value) {
    let blender: BTreeSet<&str> = strings(reported).collect();
    let file: BTreeSet<&str> = asset.image_names.iter().map(String::as_str).collect();
    assert_eq!(file.len(), asset.images.len(), "{name}: images named apart");
    assert!(!file.contains(""), "{name}: an unnamed image");
    let missing: Vec<_> = file.difference(&blender).collect();
    assert!(
        missing.is_empty(),
        "{name}: Blender lacks images {missing:?}"
    );
    let baked: Vec<&str> = blender.difference(&file).copied().collect();
    let is_bake = |image: &str| {
        let stem = image.split_once('.').map_or(image, |(s, n)| {
            if n.len() == 3 && n.bytes().all(|b| b.is_ascii_digit()) {
                s
            } else {
                image
            }
        });
        stem == "Specular" || stem == "Specular Tint"
    };
    for image in &baked {
        assert!(
            is_bake(image),
            "{name}: Blender has an image {image} the file lacks"
        );
    }
    let specular = file_materials(&glb(name))
        .iter()
        .filter(|m| m.base_texture && m.extensions.contains_key("KHR_materials_specular"))
        .count();
    assert!(
        baked.len() <= 2 * specular,
        "{name}: {} baked images {baked:?} for {specular} specular materials",
        baked.len()
    );
}

/// A client's reported number equals the file's, to f32 precision.
fn same(client: &Value, file: Option<f64>, what: &str) {
    let (got, want) = (client.as_f64(), file.unwrap_or(f64::NAN));
    assert!(
        got.is_some_and(|g| (g - want).abs() < 1e-5),
        "{what}: client {client}, file {want}"
    );
}

/// Blender 3.4's importer maps transmission, ior and clear coat to the Principled BSDF and the
/// normal map to its Normal input; it does not import KHR_materials_sheen, so sheen is not
/// checked here (three.js is).
fn blender_applied_the_materials(name: &str, reported: &Value) {
    let mut checked = 0;
    for m in file_materials(&glb(name)) {
        let b = &reported[m.name.as_str()];
        let what = |input: &str| format!("{name} {} {input}", m.name);
        let ext = &m.extensions;
        if ext.contains_key("KHR_materials_transmission") {
            let want = factor(ext, "KHR_materials_transmission", "transmissionFactor");
            same(&b["Transmission"], want, &what("Transmission"));
        }
        if ext.contains_key("KHR_materials_ior") {
            same(
                &b["IOR"],
                factor(ext, "KHR_materials_ior", "ior"),
                &what("IOR"),
            );
        }
        if ext.contains_key("KHR_materials_clearcoat") {
            let want = factor(ext, "KHR_materials_clearcoat", "clearcoatFactor");
            same(&b["Clearcoat"], want, &what("Clearcoat"));
        }
        assert_eq!(b["Normal"] == "linked", m.normal_map, "{}", what("Normal"));
        checked += 1;
    }
    assert!(checked > 0, "{name}: no material checked");
}

/// three.js makes a MeshPhysicalMaterial of every material with an extension and applies each.
fn three_applied_the_materials(name: &str, reported: &Value) {
    let mut checked = 0;
    for m in file_materials(&glb(name)) {
        let t = &reported[m.name.as_str()];
        let what = |field: &str| format!("{name} {} {field}", m.name);
        let ext = &m.extensions;
        let pairs = [
            (
                "KHR_materials_transmission",
                "transmissionFactor",
                "transmission",
            ),
            ("KHR_materials_ior", "ior", "ior"),
            (
                "KHR_materials_specular",
                "specularFactor",
                "specularIntensity",
            ),
            (
                "KHR_materials_sheen",
                "sheenRoughnessFactor",
                "sheenRoughness",
            ),
            ("KHR_materials_clearcoat", "clearcoatFactor", "clearcoat"),
            (
                "KHR_materials_clearcoat",
                "clearcoatRoughnessFactor",
                "clearcoatRoughness",
            ),
        ];
        for (extension, field, property) in pairs {
            if ext.contains_key(extension) {
                same(&t[property], factor(ext, extension, field), &what(property));
                checked += 1;
            }
        }
        if !ext.is_empty() {
            assert_eq!(t["type"], "MeshPhysicalMaterial", "{}", what("type"));
        }
        if ext.contains_key("KHR_materials_sheen") {
            assert!(t["sheen"].as_f64() == Some(1.0), "{}", what("sheen on"));
        }
        assert_eq!(t["normalMap"], m.normal_map, "{}", what("normalMap"));
        assert_eq!(t["vertexTangents"], m.normal_map, "{}", what("tangents"));
    }
    assert!(checked > 0, "{name}: no extension checked");
}

#[test]
fn three_js_loads_every_file_and_plays_every_clip_with_our_durations() {
    need("chromium");
    assert!(
        repo().join("tools/clients/node_modules/three").exists(),
        "three.js missing: run scripts/setup.sh"
    );
    let files: Vec<_> = SPECIES.iter().map(|s| glb(s)).collect();
    for (name, r) in SPECIES
        .iter()
        .zip(node_results("three_check.mjs", "three.js", &files))
    {
        assert_eq!(r["errors"], Value::Array(vec![]), "{name}: {}", r["errors"]);
        assert_eq!(r["webgl"], 0, "{name}: WebGL error while drawing");
        three_applied_the_materials(name, &r["materials"]);
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let three: Vec<&str> = strings(&r["names"]).collect();
        let table = florigen::species::load(&table_path(name)).unwrap();
        let single = table.single_flower();
        let first = (!single).then_some(0);
        for node in [
            names::STEM.to_string(),
            names::flower_node(single, 0),
            names::in_flower(first, &names::petal(0, 0)),
            names::leaf(0),
        ] {
            assert!(
                three.contains(&node.as_str()),
                "{name}: three.js has no {node}"
            );
        }
        let morphed = asset
            .nodes
            .iter()
            .filter(|n| {
                n.mesh
                    .is_some_and(|m| !asset.meshes[m].target_names.is_empty())
            })
            .count();
        assert_eq!(
            r["morphMeshes"].as_u64().unwrap() as usize,
            morphed,
            "{name}: morphed meshes"
        );
        let clips = r["clips"].as_array().unwrap();
        assert_eq!(clips.len(), asset.clips.len(), "{name}: clips");
        for ours in &asset.clips {
            let theirs = client_clip(name, "three.js", clips, ours, "duration");
            assert_eq!(
                theirs["tracks"].as_u64().unwrap() as usize,
                ours.channels.len(),
                "{name} {}",
                ours.name
            );
            three_shows_one_leaf_stage(name, &asset, ours, &theirs["stages"]);
            for b in theirs["bounds"].as_array().unwrap() {
                let low = b[0][1].as_f64().unwrap();
                assert!(
                    low > -1e-4,
                    "{name} {}: three.js sees the plant below ground ({low})",
                    ours.name
                );
            }
        }
    }
}

/// Blender 3.4 plays every clip of every default file (the first, middle and last frame, on a
/// fresh import each: `tools/clients/blender_skinned.py`, which takes any file) with exactly
/// one season stage of each leaf drawn, the one florigen's sampler shows, and its evaluated
/// vertices' bounds within 2 mm of the sampler's; the hidden stages collapse onto one point.
#[test]
fn blender_shows_one_leaf_stage_at_a_time_in_every_clip() {
    need("blender");
    let files: Vec<_> = SPECIES.iter().map(|s| glb(s)).collect();
    let mut checked = 0;
    for (name, r) in SPECIES
        .iter()
        .zip(blender_results("blender_skinned.py", &files))
    {
        assert_eq!(r["errors"], Value::Array(vec![]), "{name}: {}", r["errors"]);
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let leaves = (0..)
            .take_while(|&i| asset.node(&names::leaf(i)).is_some())
            .count();
        assert!(leaves > 0, "{name}: no leaves");
        for clip in &asset.clips {
            let played = &r["clips"][&clip.name];
            let fps = played["fps"].as_f64().unwrap() as f32;
            let frames = played["frames"].as_array().unwrap();
            for (frame, bounds) in frames.iter().zip(played["bounds"].as_array().unwrap()) {
                let t = (frame.as_f64().unwrap() as f32 / fps).min(clip.duration());
                let pose = Pose::at(&asset, Some(clip), t);
                let world = pose.world(&asset);
                for leaf in 0..leaves {
                    let mut shown = Vec::new();
                    for (s, stage) in florigen::leaves::STAGES.iter().enumerate() {
                        let node = florigen::animation::seasons::variant_name(leaf, s);
                        let i = asset.node(&node).unwrap();
                        let positions = &pose.vertices(&asset, &world, i)[0].0;
                        let lo = positions
                            .iter()
                            .fold(glam::Vec3::INFINITY, |a, p| a.min(*p));
                        let hi = positions
                            .iter()
                            .fold(glam::Vec3::NEG_INFINITY, |a, p| a.max(*p));
                        let b = &bounds[node.as_str()];
                        let (blo, bhi) = (floats(&b[0]), floats(&b[1]));
                        let (tlo, thi) = blender_box_in_gltf(
                            glam::Vec3::from_slice(&blo),
                            glam::Vec3::from_slice(&bhi),
                        );
                        let off = largest_corner_offset((tlo, thi), (lo, hi));
                        assert!(
                            off < 2e-3,
                            "{name} {} at {t:.3} s, {node}: Blender {tlo}..{thi}, ours {lo}..{hi}",
                            clip.name
                        );
                        if (thi - tlo).max_element() > 1e-6 {
                            shown.push(stage.name);
                        }
                        checked += 1;
                    }
                    assert_eq!(
                        shown.len(),
                        1,
                        "{name} {} at {t:.3} s: leaf.{leaf} shows {shown:?} in Blender",
                        clip.name
                    );
                }
            }
        }
    }
    assert!(checked >= SPECIES.len() * 6 * 3 * 4, "{checked}");
}

/// At each of three.js's sampled times of a clip, every leaf shows exactly the season stage
/// florigen's sampler shows — that stage's mesh drawn with the bounds the sampler gives its
/// vertices (within 1 mm), every other stage's collapsed onto one point.
fn three_shows_one_leaf_stage(
    name: &str,
    asset: &gltf_reader::Asset,
    clip: &gltf_reader::ClipData,
    stages: &Value,
) {
    let samples = stages.as_array().unwrap();
    let leaves = asset
        .nodes
        .iter()
        .filter(|n| {
            n.name
                .strip_prefix("leaf.")
                .is_some_and(|k| k.parse::<usize>().is_ok())
        })
        .count();
    assert!(leaves > 0, "{name}: no leaves");
    for (k, sample) in samples.iter().enumerate() {
        let t = clip.duration() * k as f32 / (samples.len() - 1) as f32;
        let pose = Pose::at(asset, Some(clip), t);
        let world = pose.world(asset);
        for leaf in 0..leaves {
            let mut shown = Vec::new();
            for (s, stage) in florigen::leaves::STAGES.iter().enumerate() {
                let node = florigen::animation::seasons::variant_name(leaf, s);
                let i = asset.node(&node).unwrap();
                let positions = &pose.vertices(asset, &world, i)[0].0;
                let lo = positions
                    .iter()
                    .fold(glam::Vec3::INFINITY, |a, p| a.min(*p));
                let hi = positions
                    .iter()
                    .fold(glam::Vec3::NEG_INFINITY, |a, p| a.max(*p));
                let ours = [lo.to_array(), hi.to_array()].concat();
                let theirs = floats(&sample[node.as_str()]);
                assert_eq!(theirs.len(), 6, "{name}: three.js has no {node}");
                for (a, b) in theirs.iter().zip(&ours) {
                    assert!(
                        (a - b).abs() < 1e-3,
                        "{name} {} t = {t}: {node} bounds {theirs:?} in three.js, {ours:?} ours",
                        clip.name
                    );
                }
                if (hi - lo).max_element() > 1e-6 {
                    shown.push(stage.name);
                }
            }
            assert_eq!(
                shown.len(),
                1,
                "{name} {} t = {t}: leaf.{leaf} shows {shown:?}",
                clip.name
            );
        }
    }
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

/// What a clip changes from its first to its last key, by florigen's reader: how far the
/// petals' origins travel, the largest change of a morph weight, and of a node's world scale.
fn clip_change(asset: &gltf_reader::Asset, clip: &gltf_reader::ClipData) -> [f64; 3] {
    let at = |t: f32| {
        let pose = Pose::at(asset, Some(clip), t);
        let world = pose.world(asset);
        (pose, world)
    };
    let ((p0, w0), (p1, w1)) = (at(0.0), at(clip.duration()));
    let mut change = [0.0f64; 3];
    for i in 0..asset.nodes.len() {
        if names::is_petal(&asset.nodes[i].name) {
            change[0] = change[0].max(f64::from(w0[i].w_axis.distance(w1[i].w_axis)));
        }
        for (a, b) in p0.weights[i].iter().zip(&p1.weights[i]) {
            change[1] = change[1].max(f64::from((a - b).abs()));
        }
        let scale = |m: &glam::Mat4| m.to_scale_rotation_translation().0;
        change[2] = change[2].max(f64::from(scale(&w0[i]).abs().distance(scale(&w1[i]).abs())));
    }
    change
}

/// Babylon makes one animation per channel, and per morph target and primitive for weights.
fn babylon_animations(asset: &gltf_reader::Asset, clip: &gltf_reader::ClipData) -> usize {
    clip.channels
        .iter()
        .map(|c| match c.path {
            Path_::Weights => {
                c.width
                    * asset.meshes[asset.nodes[c.node].mesh.unwrap()]
                        .primitives
                        .len()
            }
            _ => 1,
        })
        .sum()
}

#[test]
fn babylon_js_loads_every_file_and_plays_every_clip_with_our_durations() {
    need("chromium");
    assert!(
        repo()
            .join("tools/clients/node_modules/babylonjs-loaders")
            .exists(),
        "Babylon.js missing: run scripts/setup.sh"
    );
    let files: Vec<_> = SPECIES.iter().map(|s| glb(s)).collect();
    let mut clips_checked = 0;
    for (name, r) in SPECIES
        .iter()
        .zip(node_results("babylon_check.mjs", "Babylon.js", &files))
    {
        assert_eq!(r["errors"], Value::Array(vec![]), "{name}: {}", r["errors"]);
        assert_eq!(r["webgl"], 0, "{name}: WebGL error while drawing");
        let asset = gltf_reader::load(&glb(name)).unwrap();
        let names: Vec<&str> = strings(&r["names"]).collect();
        for node in &asset.nodes {
            assert!(
                names.contains(&node.name.as_str()),
                "{name}: Babylon has no {}",
                node.name
            );
        }
        babylon_morph_targets_match(name, &asset, &r["morphs"]);
        let groups = r["groups"].as_array().unwrap();
        assert_eq!(groups.len(), asset.clips.len(), "{name}: animation groups");
        for ours in &asset.clips {
            let theirs = groups
                .iter()
                .find(|g| g["name"] == ours.name.as_str())
                .unwrap_or_else(|| panic!("{name}: no animation group {}", ours.name));
            let clip = format!("{name} {}", ours.name);
            let to = theirs["to"].as_f64().unwrap();
            assert!(
                (to - ours.duration() as f64).abs() < 1e-4,
                "{clip}: Babylon ends at {to} s, ours {}",
                ours.duration()
            );
            assert_eq!(theirs["from"].as_f64().unwrap(), 0.0, "{clip}");
            assert_eq!(
                theirs["animations"].as_u64().unwrap() as usize,
                babylon_animations(&asset, ours),
                "{clip}"
            );
            // Played from its first to its last frame, each clip changes what florigen's own
            // reader says it does: the petals travel as far (Babylon flips z; distances are
            // unchanged), morph influences and the season stages' scales change as much.
            let ours_change = clip_change(&asset, ours);
            for (k, key) in ["petalMoved", "influenceChanged", "scaleChanged"]
                .iter()
                .enumerate()
            {
                let theirs = theirs[key].as_f64().unwrap();
                assert!(
                    (theirs - ours_change[k]).abs() < 1e-3,
                    "{clip}: {key} {theirs} in Babylon, {} by our reader",
                    ours_change[k]
                );
            }
            assert!(
                ours_change.iter().any(|&c| c > 0.1),
                "{clip} animates something: {ours_change:?}"
            );
            clips_checked += 1;
        }
    }
    assert_eq!(clips_checked, SPECIES.len() * 6, "six clips per species");
}

/// Every node with a morphed mesh is a Babylon mesh (per primitive) with that many targets.
fn babylon_morph_targets_match(name: &str, asset: &gltf_reader::Asset, morphs: &Value) {
    let morphs = morphs.as_array().unwrap();
    let mut expected = 0;
    for node in &asset.nodes {
        let Some(mesh) = node.mesh.map(|m| &asset.meshes[m]) else {
            continue;
        };
        if mesh.target_names.is_empty() {
            continue;
        }
        expected += mesh.primitives.len();
        let found = morphs.iter().find(|m| {
            let n = m["name"].as_str().unwrap();
            n == node.name || n.starts_with(&format!("{}_primitive", node.name))
        });
        let targets = found
            .unwrap_or_else(|| panic!("{name}: {} has no morph targets in Babylon", node.name))
            ["targets"]
            .as_u64();
        assert_eq!(
            targets,
            Some(mesh.target_names.len() as u64),
            "{name}/{}",
            node.name
        );
    }
    assert_eq!(morphs.len(), expected, "{name}: morphed meshes");
}
