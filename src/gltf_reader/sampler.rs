//! Clip sampling per the glTF 2.0 specification (§3.11 and Appendix C):
//! before the first key the first value holds, after the last key the last; STEP holds a key's
//! value until the next key; LINEAR interpolates (rotations by spherical linear interpolation
//! along the shorter arc); CUBICSPLINE is the cubic Hermite spline with tangents scaled by the
//! key interval, its rotations normalised. Then node world transforms, morphed and skinned
//! vertices follow.

use super::{Asset, ChannelData, ClipData, Interp, Path_};
use glam::{Mat3, Mat4, Quat, Vec3};

/// Every node's local transform and morph weights at one instant.
#[derive(Clone, Debug)]
pub struct Pose {
    pub translation: Vec<Vec3>,
    pub rotation: Vec<Quat>,
    pub scale: Vec<Vec3>,
    pub weights: Vec<Vec<f32>>,
}

/// The value of one channel at time t (`width` floats). A time that is not a number holds the
/// first key (as before the clip starts); ±∞ hold the first or last key. A channel without keys
/// (which the reader refuses) gives zeros.
pub fn sample_channel(ch: &ChannelData, t: f32) -> Vec<f32> {
    let w = ch.width;
    let n = ch.times.len();
    let t = if t.is_nan() { f32::NEG_INFINITY } else { t };
    let per_key = if ch.interpolation == Interp::CubicSpline {
        3 * w
    } else {
        w
    };
    if n == 0 || ch.values.len() < n * per_key || (ch.path == Path_::Rotation && w != 4) {
        return vec![0.0; w];
    }
    let stride = per_key;
    // The value of key k (the middle element of a cubic-spline triplet).
    let value = |k: usize| -> &[f32] {
        let start = k * stride
            + if ch.interpolation == Interp::CubicSpline {
                w
            } else {
                0
            };
        &ch.values[start..start + w]
    };
    if t <= ch.times[0] || n == 1 {
        return value(0).to_vec();
    }
    if t >= ch.times[n - 1] {
        return value(n - 1).to_vec();
    }
    // The key interval [k, k+1) containing t.
    let k = ch.times.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
    let (t0, t1) = (ch.times[k], ch.times[k + 1]);
    let dt = t1 - t0;
    let s = (t - t0) / dt;
    let out = match ch.interpolation {
        Interp::Step => value(k).to_vec(),
        Interp::Linear if ch.path == Path_::Rotation => {
            let (a, b) = (Quat::from_slice(value(k)), Quat::from_slice(value(k + 1)));
            a.normalize().slerp(b.normalize(), s).to_array().to_vec()
        }
        Interp::Linear => value(k)
            .iter()
            .zip(value(k + 1))
            .map(|(a, b)| a + (b - a) * s)
            .collect(),
        Interp::CubicSpline => {
            let out_tangent = &ch.values[k * stride + 2 * w..k * stride + 3 * w];
            let in_tangent = &ch.values[(k + 1) * stride..(k + 1) * stride + w];
            let (s2, s3) = (s * s, s * s * s);
            let (h00, h10, h01, h11) = (
                2.0 * s3 - 3.0 * s2 + 1.0,
                s3 - 2.0 * s2 + s,
                -2.0 * s3 + 3.0 * s2,
                s3 - s2,
            );
            (0..w)
                .map(|i| {
                    h00 * value(k)[i]
                        + h10 * dt * out_tangent[i]
                        + h01 * value(k + 1)[i]
                        + h11 * dt * in_tangent[i]
                })
                .collect()
        }
    };
    if ch.path == Path_::Rotation {
        return Quat::from_slice(&out).normalize().to_array().to_vec();
    }
    out
}

impl Pose {
    /// The rest pose: nodes' own transforms and default weights.
    pub fn rest(asset: &Asset) -> Pose {
        Pose {
            translation: asset.nodes.iter().map(|n| n.translation).collect(),
            rotation: asset.nodes.iter().map(|n| n.rotation).collect(),
            scale: asset.nodes.iter().map(|n| n.scale).collect(),
            weights: asset.nodes.iter().map(|n| n.weights.clone()).collect(),
        }
    }

    /// The pose at time t of a clip (None: the rest pose). Channels override the rest values;
    /// a channel whose node or width does not fit the asset (the reader refuses such files) is
    /// skipped.
    pub fn at(asset: &Asset, clip: Option<&ClipData>, t: f32) -> Pose {
        let mut pose = Pose::rest(asset);
        for ch in clip.map_or(&[][..], |c| &c.channels[..]) {
            let v = sample_channel(ch, t);
            let node = ch.node;
            if node >= asset.nodes.len() {
                continue;
            }
            match (ch.path, v.len()) {
                (Path_::Translation, 3) => pose.translation[node] = Vec3::from_slice(&v),
                (Path_::Rotation, 4) => pose.rotation[node] = Quat::from_slice(&v),
                (Path_::Scale, 3) => pose.scale[node] = Vec3::from_slice(&v),
                (Path_::Weights, _) => pose.weights[node] = v,
                _ => {}
            }
        }
        pose
    }

    /// Local matrix of node i.
    pub fn local(&self, i: usize) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale[i], self.rotation[i], self.translation[i])
    }

    /// World matrix of every node (parents before children; nodes outside the scene relative to
    /// their own parents all the same). Iterative, so a deep tree cannot overflow the stack; a
    /// cycle (which the reader refuses) is cut where it closes.
    pub fn world(&self, asset: &Asset) -> Vec<Mat4> {
        let n = asset.nodes.len();
        let mut parent = vec![None; n];
        for (i, node) in asset.nodes.iter().enumerate() {
            for &c in &node.children {
                if c < n && c != i {
                    parent[c] = Some(i);
                }
            }
        }
        let mut world: Vec<Option<Mat4>> = vec![None; n];
        let mut chain = Vec::new();
        for start in 0..n {
            // Climb to the nearest node already known (or a root), then come back down.
            let mut i = start;
            while world[i].is_none() && chain.len() <= n {
                chain.push(i);
                match parent[i] {
                    Some(p) => i = p,
                    None => break,
                }
            }
            while let Some(k) = chain.pop() {
                let above = parent[k].and_then(|p| world[p]).unwrap_or(Mat4::IDENTITY);
                world[k] = Some(above * self.local(k));
            }
        }
        world
            .into_iter()
            .map(|m| m.unwrap_or(Mat4::IDENTITY))
            .collect()
    }

    /// World positions and normals of each primitive of node i's mesh, morphed and skinned.
    pub fn vertices(&self, asset: &Asset, world: &[Mat4], i: usize) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
        let Some(mesh) = asset.nodes[i].mesh.and_then(|m| asset.meshes.get(m)) else {
            return Vec::new();
        };
        let weights = &self.weights[i];
        let skin = asset.nodes[i].skin.and_then(|s| asset.skins.get(s));
        let joint_matrices: Vec<Mat4> = skin.map_or_else(Vec::new, |s| {
            s.joints
                .iter()
                .zip(&s.inverse_bind)
                .map(|(&j, ib)| world.get(j).copied().unwrap_or(Mat4::IDENTITY) * *ib)
                .collect()
        });
        mesh.primitives
            .iter()
            .map(|prim| {
                let mut positions = prim.positions.clone();
                let mut normals = prim.normals.clone();
                for (k, (dp, dn)) in prim.targets.iter().enumerate() {
                    let w = weights.get(k).copied().unwrap_or(0.0);
                    if w == 0.0 {
                        continue;
                    }
                    for (p, d) in positions.iter_mut().zip(dp) {
                        *p += *d * w;
                    }
                    for (n, d) in normals.iter_mut().zip(dn) {
                        *n += *d * w;
                    }
                }
                for (v, position) in positions.iter_mut().enumerate() {
                    // A skinned mesh ignores its node's transform (spec §3.7.3).
                    let skinning = prim.joints.get(v).zip(prim.weights.get(v));
                    let m = if let (Some(_), Some((j, w))) = (skin, skinning) {
                        (0..4).fold(Mat4::ZERO, |acc, c| {
                            let joint = joint_matrices.get(j[c] as usize);
                            acc + joint.copied().unwrap_or(Mat4::IDENTITY) * w[c]
                        })
                    } else {
                        world[i]
                    };
                    *position = m.transform_point3(*position);
                    if let Some(n) = normals.get_mut(v) {
                        *n = (Mat3::from_mat4(m).inverse().transpose() * *n).normalize_or_zero();
                    }
                }
                (positions, normals)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf_reader::{MeshData, NodeData, PrimitiveData, SkinData};
    use glam::Vec4;

    fn node(name: &str, translation: Vec3, children: Vec<usize>) -> NodeData {
        NodeData {
            name: name.into(),
            mesh: None,
            skin: None,
            children,
            translation,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            weights: Vec::new(),
            extras: None,
        }
    }

    /// Worked by hand: joint `a` at (0, 1, 0), its child `b` 1 m along x and turned 90° about z;
    /// both bound unturned (inverse binds: translations by −(0, 1, 0) and −(1, 1, 0)). The vertex
    /// (2, 1, 0), morphed by half of (0, 0, 1) first, rides half on each joint:
    /// on `a` it stays at (2, 1, 0.5); on `b` it is (1, 0, 0.5) from b's origin, turned to
    /// (0, 1, 0.5), then moved to (1, 2, 0.5); half of each is (1.5, 1.5, 0.5). The skinned
    /// mesh's own node sits at (5, 5, 5), which a skinned mesh ignores (spec §3.7.3).
    #[test]
    fn a_morphed_vertex_on_two_joints_lands_where_worked_by_hand() {
        let mut b = node("b", Vec3::X, vec![]);
        b.rotation = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let mut holder = node("mesh", Vec3::splat(5.0), vec![]);
        holder.mesh = Some(0);
        holder.skin = Some(0);
        holder.weights = vec![0.5];
        let asset = Asset {
            nodes: vec![node("a", Vec3::Y, vec![1]), b, holder],
            roots: vec![0, 2],
            meshes: vec![MeshData {
                name: "m".into(),
                primitives: vec![PrimitiveData {
                    positions: vec![Vec3::new(2.0, 1.0, 0.0)],
                    normals: vec![Vec3::Z],
                    joints: vec![[0, 1, 0, 0]],
                    weights: vec![Vec4::new(0.5, 0.5, 0.0, 0.0)],
                    targets: vec![(vec![Vec3::Z], vec![Vec3::ZERO])],
                    ..Default::default()
                }],
                target_names: vec!["t".into()],
            }],
            skins: vec![SkinData {
                joints: vec![0, 1],
                inverse_bind: vec![
                    Mat4::from_translation(-Vec3::Y),
                    Mat4::from_translation(-Vec3::new(1.0, 1.0, 0.0)),
                ],
            }],
            ..Default::default()
        };
        let pose = Pose::rest(&asset);
        let world = pose.world(&asset);
        let (positions, normals) = pose.vertices(&asset, &world, 2).remove(0);
        let want = Vec3::new(1.5, 1.5, 0.5);
        assert!(positions[0].distance(want) < 1e-6, "{:?}", positions[0]);
        assert!((normals[0] - Vec3::Z).length() < 1e-6, "{:?}", normals[0]);
    }
}
