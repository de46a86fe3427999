//! How far two builds of one plant draw apart: for every clip both files hold, every mesh
//! node's vertices in the world, sampled every 10 ms as florigen's reader plays them, and the
//! largest distance between the two files' copies of a vertex (with the node, the clip and the
//! time where it is largest). The error study behind a change that alters files but should keep
//! the motion within the key tolerances (1 mm at any vertex).
//!
//! `cargo run --release --example motion_diff -- BEFORE.glb AFTER.glb`
use florigen::gltf_reader::{self, Pose};

/// Sampling interval, s (the simulation's sample, finer than any key span).
const SAMPLE_S: f32 = 0.01;

/// How many of the nodes that moved most are listed under each clip.
const NODES_LISTED: usize = 6;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [before, after] = args.as_slice() else {
        eprintln!("usage: motion_diff BEFORE.glb AFTER.glb");
        std::process::exit(2);
    };
    let a = gltf_reader::load(before.as_ref()).expect("first file reads");
    let b = gltf_reader::load(after.as_ref()).expect("second file reads");
    assert_eq!(a.nodes.len(), b.nodes.len(), "the same node tree");
    println!("clip | duration s | samples | max vertex distance mm | node | at s");
    for clip_a in &a.clips {
        let Some(clip_b) = b.clip(&clip_a.name) else {
            println!("{} | only in the first file", clip_a.name);
            continue;
        };
        let duration = clip_a.duration().max(clip_b.duration());
        let samples = (duration / SAMPLE_S).ceil() as usize + 1;
        let mut worst = (0.0f32, 0usize, 0.0f32);
        let mut per_node = vec![(0.0f32, 0.0f32); a.nodes.len()];
        for k in 0..samples {
            let t = (k as f32 * SAMPLE_S).min(duration);
            let (pa, pb) = (Pose::at(&a, Some(clip_a), t), Pose::at(&b, Some(clip_b), t));
            let (wa, wb) = (pa.world(&a), pb.world(&b));
            for i in (0..a.nodes.len()).filter(|&i| a.nodes[i].mesh.is_some()) {
                let (va, vb) = (pa.vertices(&a, &wa, i), pb.vertices(&b, &wb, i));
                for ((ra, _), (rb, _)) in va.iter().zip(&vb) {
                    for (p, q) in ra.iter().zip(rb) {
                        let d = p.distance(*q);
                        if d > worst.0 {
                            worst = (d, i, t);
                        }
                        if d > per_node[i].0 {
                            per_node[i] = (d, t);
                        }
                    }
                }
            }
        }
        println!(
            "{} | {duration:.2} | {samples} | {:.4} | {} | {:.2}",
            clip_a.name,
            worst.0 * 1e3,
            a.nodes[worst.1].name,
            worst.2
        );
        let mut moved: Vec<usize> = (0..a.nodes.len())
            .filter(|&i| per_node[i].0 > 0.0)
            .collect();
        moved.sort_by(|&i, &j| per_node[j].0.total_cmp(&per_node[i].0));
        for &i in moved.iter().take(NODES_LISTED) {
            let (d, t) = per_node[i];
            println!("    {} {:.4} mm at {t:.2} s", a.nodes[i].name, d * 1e3);
        }
        if moved.len() > NODES_LISTED {
            println!("    ... {} nodes moved in all", moved.len());
        }
        let changed = changed_channels(clip_a, clip_b);
        for (node, path, keys_a, keys_b) in changed.iter().take(NODES_LISTED) {
            let name = &a.nodes[*node].name;
            println!("    keys changed: {name} {path:?} {keys_a} -> {keys_b}");
        }
        if changed.len() > NODES_LISTED {
            println!("    ... {} channels changed in all", changed.len());
        }
        for (clip, other, which) in [(clip_a, clip_b, "first"), (clip_b, clip_a, "second")] {
            for c in clip.channels.iter().filter(|c| {
                !other
                    .channels
                    .iter()
                    .any(|o| o.node == c.node && o.path == c.path)
            }) {
                let name = &a.nodes[c.node].name;
                println!(
                    "    only in the {which} file: {name} {:?} ({} keys)",
                    c.path,
                    c.times.len()
                );
            }
        }
    }
}

/// The channels (node, path) whose keys differ between the two clips, with their key counts;
/// channels are matched by node and path, the sway's joints first.
fn changed_channels(
    a: &gltf_reader::ClipData,
    b: &gltf_reader::ClipData,
) -> Vec<(usize, gltf_reader::Path_, usize, usize)> {
    a.channels
        .iter()
        .filter_map(|ca| {
            let cb = b
                .channels
                .iter()
                .find(|cb| cb.node == ca.node && cb.path == ca.path)?;
            (ca.times != cb.times || ca.values != cb.values).then_some((
                ca.node,
                ca.path,
                ca.times.len(),
                cb.times.len(),
            ))
        })
        .collect()
}
