//! Lowest vertex of one petal around a time in a fall clip, from the written file and from the
//! simulation: `cargo run --release --example dip -- gardenia fall_calm petal.0.4 2.48`.
use florigen::gltf_reader::{self, Pose};
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let asset = gltf_reader::load(std::path::Path::new(&format!("out/{}.glb", a[0]))).unwrap();
    let clip = asset.clip(&a[1]).unwrap();
    let node = asset.node(&a[2]).unwrap();
    let t0: f32 = a[3].parse().unwrap();
    let ch = clip.channels.iter().find(|c| c.node == node && c.path == gltf_reader::Path_::Translation).unwrap();
    let near: Vec<_> = ch.times.iter().filter(|&&t| (t - t0).abs() < 0.1).collect();
    println!("keys near: {near:?}");
    for k in -5..=5 {
        let t = t0 + k as f32 * 0.005;
        let pose = Pose::at(&asset, Some(clip), t);
        let world = pose.world(&asset);
        let low = pose.vertices(&asset, &world, node)[0].0.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        println!("t={t:.3} low={low:.6}");
    }
}
