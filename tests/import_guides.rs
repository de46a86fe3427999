//! The import guides' tools, tried on a written file: `tools/blender/one_action_per_clip.py`
//! makes one clip play on the whole plant in Blender (docs/import-guides.md).

mod common;
use common::*;
use florigen::gltf_reader::{self, Pose};
use std::process::Command;

/// Printed by the probe run after the guide's script: every petal's world position at the
/// given frames, Blender's axes (Z up).
const PROBE: &str = r#"
import bpy, json
scene = bpy.context.scene
out = {}
for frame in (48, scene.frame_end):
    scene.frame_set(frame)
    out[str(frame)] = {o.name: list(o.matrix_world.translation)
                       for o in bpy.data.objects if o.name.startswith("petal.")}
print("FLORIGEN_PROBE " + json.dumps(out), flush=True)
"#;

#[test]
fn blender_script_plays_one_clip_on_the_whole_plant() {
    let ok = Command::new("sh")
        .args(["-c", "command -v blender"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(ok, "blender is not installed: run scripts/setup.sh");
    let file = glb("tulip");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(repo().join("tools/blender/one_action_per_clip.py"))
        .args(["--python-expr", PROBE, "--"])
        .arg(&file)
        .args(["--clip", "fall_breeze"])
        .output()
        .expect("run blender");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = |marker: &str| -> serde_json::Value {
        let text = stdout
            .lines()
            .find_map(|l| l.strip_prefix(marker))
            .unwrap_or_else(|| {
                panic!(
                    "no {marker} in:\n{stdout}\n{}",
                    String::from_utf8_lossy(&out.stderr)
                )
            });
        serde_json::from_str(text).unwrap()
    };
    let report = line("FLORIGEN_CLIP ");
    let asset = gltf_reader::load(&file).unwrap();
    let clip = asset.clip("fall_breeze").unwrap();
    // Every petal moves (object transform) and keeps its open shape (shape keys), and the
    // organs that stay hold their open shape (shape keys): one Blender data block per animated
    // node and kind (transform or weights) of the clip.
    let petals = asset
        .nodes
        .iter()
        .filter(|n| n.name.starts_with("petal."))
        .count();
    assert_eq!(petals, 6);
    let blocks: std::collections::BTreeSet<(usize, bool)> = clip
        .channels
        .iter()
        .map(|c| (c.node, c.path == florigen::gltf_reader::Path_::Weights))
        .collect();
    let petal_blocks = blocks
        .iter()
        .filter(|(n, _)| asset.nodes[*n].name.starts_with("petal."))
        .count();
    assert_eq!(
        petal_blocks,
        2 * petals,
        "every petal moves and keeps its shape"
    );
    // A skin's joints (the stem's, which the wind clips turn) are bones of one armature
    // object in Blender: that object is one data block for all of them.
    let joints: std::collections::BTreeSet<usize> =
        asset.skins.iter().flat_map(|s| s.joints.clone()).collect();
    let on_joints = blocks.iter().filter(|(n, _)| joints.contains(n)).count();
    assert!(on_joints > 0, "the breeze turns the stem's joints");
    assert_eq!(report["blocks"], blocks.len() - on_joints + 1, "{report}");
    let fps = report["fps"].as_f64().unwrap() as f32;
    let probe = line("FLORIGEN_PROBE ");
    let mut compared = 0;
    for (frame, positions) in probe.as_object().unwrap() {
        let t = frame.parse::<f32>().unwrap() / fps;
        let pose = Pose::at(&asset, Some(clip), t.min(clip.duration()));
        let world = pose.world(&asset);
        for (name, p) in positions.as_object().unwrap() {
            let i = asset.node(name).unwrap();
            let ours = world[i].w_axis.truncate();
            let p: Vec<f32> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
                .collect();
            // glTF (x, y, z) is Blender (x, -z, y).
            let theirs = glam::Vec3::new(p[0], p[2], -p[1]);
            assert!(
                (theirs - ours).length() < 1e-3,
                "{name} at {t:.2} s: Blender {theirs:?}, florigen {ours:?}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 2 * petals, "two frames of every petal compared");
}
