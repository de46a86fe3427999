//! How a plant's parts become glTF meshes: the default `nodes` layout (every rigid part its own
//! node and mesh, moved by TRS channels, bloom by that node's morph weights) or the `skinned`
//! layout made from it here: one skinned mesh per material for the whole plant, every node of
//! the plant's tree a joint of one skin, the same clips driving the joints.
//!
//! The skinned layout is a transformation of the plain-data [`Scene`], not a second writer: the
//! composer and the clips stay as they are (one source of geometry and motion), the writer only
//! encodes what it is given (it learns JOINTS_0, WEIGHTS_0 and skins, nothing about plants), and
//! the tests can compare the two layouts' files vertex for vertex. What it keeps exact:
//! - **Motion.** Each joint is the very node the clips already animate (same name, same parent,
//!   same rest transform); each vertex rides wholly on the joint of the part it came from, bound
//!   by `B_j`, that joint's rest world matrix with any zero scale taken as 1 (a node may rest
//!   hidden at scale 0, and a bind matrix must be invertible). The merged
//!   mesh stores `B_j·p`, the skin `B_j⁻¹`, so a skinned vertex is `W_j(t)·B_j⁻¹·B_j·p =
//!   W_j(t)·p`, what the node layout draws. A part scaled to 0 collapses its vertices onto its
//!   joint's origin, as it does there: the file is drawn with degenerate triangles, not hidden.
//!   Its joint *rests* at [`HIDDEN_REST_SCALE`] rather than 0 (Godot 3 cannot invert a zero
//!   rest and would never show the part), a difference of that fraction of the part's size.
//!   (A leaf's season stages no longer rest at scale 0: they collapse by their own morph
//!   targets, which each part keeps, below.)
//! - **Bloom.** Morph targets are linear, so each part's targets become targets of the merged
//!   mesh that are non-zero only on that part's vertices (`<node>.<target>`, e.g.
//!   `petal.0.1.bloom`); one weights channel per merged mesh and clip carries every part's
//!   weights, sampled at the union of the parts' key times: piecewise-linear (or stepped)
//!   weights evaluated at a superset of their keys interpolate back to themselves exactly.
//! - **Already skinned meshes** (a skinned stem): their joints are nodes of the tree, so they
//!   are joints of the whole-plant skin too; their vertices keep their joints and weights,
//!   moved into the merged mesh's bind space (refused if their bind pose is not the tree's).
//!
//! Each merged mesh's node (`mesh.<part>`, a scene root beside the plant's, as the validator
//! wants for skinned meshes) lists in `extras.parts` which vertices came from which part.

use crate::animation::{Clip, Interpolation, Track, TrackValues};
use crate::scene::{Mesh, MorphTarget, Node, Scene, Skin, VertexSkin};
use glam::{DMat3, DMat4, DVec3, Vec3};

/// Which layout a build writes (`--layout`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Layout {
    /// Every part its own node and mesh (today's files; what the README's node tree shows).
    #[default]
    Nodes,
    /// One skinned mesh per material, every node a joint.
    Skinned,
}

impl Layout {
    /// The layout of that `--layout` name.
    pub fn from_name(name: &str) -> Option<Layout> {
        match name {
            "nodes" => Some(Layout::Nodes),
            "skinned" => Some(Layout::Skinned),
            _ => None,
        }
    }

    /// The scene in this layout (the node layout is the composed scene itself).
    pub fn apply(self, scene: Scene) -> Result<Scene, LayoutError> {
        match self {
            Layout::Nodes => Ok(scene),
            Layout::Skinned => skinned(&scene),
        }
    }
}

/// Why a scene could not be laid out as one skin (each names the node or clip).
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    #[error(
        "skinned layout: the scene has {0} roots besides skinned meshes; one skin needs one tree"
    )]
    Roots(usize),
    #[error("skinned layout: skinned mesh node {0} has children")]
    SkinnedWithChildren(String),
    #[error("skinned layout: skinned mesh {mesh} is bound in a pose that is not the tree's rest pose (joint {joint})")]
    BindPose { mesh: String, joint: String },
    #[error("skinned layout: clip {clip}: {node} has two weight tracks")]
    TwoWeightTracks { clip: String, node: String },
    #[error(
        "skinned layout: clip {clip}: mesh {mesh} mixes stepped and linear weights that change"
    )]
    MixedInterpolation { clip: String, mesh: String },
    #[error("skinned layout: clip {0} animates nothing that stays")]
    EmptyClip(String),
}

/// A source part of a merged mesh: the node it was drawn by and its first vertex and first
/// target in the merged mesh.
struct Part {
    node: usize,
    first_vertex: usize,
    first_target: usize,
    targets: usize,
}

/// The tree's nodes in the skinned file: which old nodes stay (all but skinned-mesh holders),
/// their new indices, and every kept node's bind matrix.
struct Tree {
    /// Old index → new index (None: dropped).
    new_index: Vec<Option<usize>>,
    /// Old indices of kept nodes, in new order (= the skin's joint order).
    kept: Vec<usize>,
    /// Bind matrix of each old node (rest world, zero scales as 1).
    bind: Vec<DMat4>,
}

/// The scene in the skinned layout (see the module doc).
pub fn skinned(scene: &Scene) -> Result<Scene, LayoutError> {
    let tree = Tree::of(scene)?;
    let mut out = Scene {
        nodes: tree
            .kept
            .iter()
            .map(|&i| joint(&scene.nodes[i], &tree))
            .collect(),
        roots: Vec::new(),
        meshes: Vec::new(),
        skins: vec![skin(scene, &tree)],
        clips: Vec::new(),
        ..scene.clone()
    };
    out.roots = scene
        .roots
        .iter()
        .filter_map(|&r| tree.new_index[r])
        .collect();
    let mut merged: Vec<(usize, Vec<Part>)> = Vec::new();
    for material in 0..scene.materials.len() {
        let users: Vec<usize> = tree
            .kept
            .iter()
            .copied()
            .chain(
                scene
                    .nodes
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| n.skin.is_some())
                    .map(|(i, _)| i),
            )
            .filter(|&i| {
                scene.nodes[i]
                    .mesh
                    .is_some_and(|m| scene.meshes[m].material == material)
            })
            .collect();
        if users.is_empty() {
            continue;
        }
        let (mesh, parts) = merge(scene, &tree, material, &users)?;
        let node = mesh_node(scene, &mesh, &parts, out.meshes.len());
        out.meshes.push(mesh);
        out.roots.push(out.nodes.len());
        out.nodes.push(node);
        merged.push((out.nodes.len() - 1, parts));
    }
    out.clips = scene
        .clips
        .iter()
        .map(|clip| relay_clip(scene, &out, &tree, &merged, clip))
        .collect::<Result<_, _>>()?;
    Ok(out)
}

impl Tree {
    fn of(scene: &Scene) -> Result<Tree, LayoutError> {
        let n = scene.nodes.len();
        let mut new_index = vec![None; n];
        let mut kept = Vec::new();
        let mut bind = vec![DMat4::IDENTITY; n];
        let mut tree_roots = 0;
        for &root in &scene.roots {
            let node = &scene.nodes[root];
            if node.skin.is_some() {
                if !node.children.is_empty() {
                    return Err(LayoutError::SkinnedWithChildren(node.name.clone()));
                }
                continue;
            }
            tree_roots += 1;
            let mut stack = vec![(root, DMat4::IDENTITY)];
            while let Some((i, above)) = stack.pop() {
                bind[i] = above * bind_local(&scene.nodes[i]);
                new_index[i] = Some(kept.len());
                kept.push(i);
                stack.extend(scene.nodes[i].children.iter().rev().map(|&c| (c, bind[i])));
            }
        }
        if tree_roots != 1 {
            return Err(LayoutError::Roots(tree_roots));
        }
        Ok(Tree {
            new_index,
            kept,
            bind,
        })
    }
}

/// A node's local matrix with each zero scale component taken as 1 (its bind pose).
fn bind_local(node: &Node) -> DMat4 {
    let scale = node.scale.as_dvec3();
    let scale = DVec3::select(scale.cmpeq(DVec3::ZERO), DVec3::ONE, scale);
    DMat4::from_scale_rotation_translation(
        scale,
        node.rotation.as_dquat().normalize(),
        node.translation.as_dvec3(),
    )
}

/// The rest scale of a joint whose node rests at scale 0 (a hidden part): small enough
/// to hide it (a 20 cm leaf becomes 2 µm), but not 0, because engines that store bone animation
/// relative to the bone's rest (Godot 3 does) invert the rest transform: with a zero rest scale
/// they cannot, and the part would never show. Its clips still scale it to 0 or 1.
pub const HIDDEN_REST_SCALE: f32 = 1e-5;

/// The node as a joint: same name, transform (a zero rest scale as [`HIDDEN_REST_SCALE`]) and
/// children (renumbered), no mesh of its own.
fn joint(node: &Node, tree: &Tree) -> Node {
    let hidden = node.scale.cmpeq(Vec3::ZERO);
    Node {
        scale: Vec3::select(hidden, Vec3::splat(HIDDEN_REST_SCALE), node.scale),
        mesh: None,
        weights: Vec::new(),
        skin: None,
        children: node
            .children
            .iter()
            .filter_map(|&c| tree.new_index[c])
            .collect(),
        ..node.clone()
    }
}

/// The whole plant's skin: every kept node, in order, with the inverse of its bind matrix.
fn skin(scene: &Scene, tree: &Tree) -> Skin {
    Skin {
        name: format!("{}.skin", scene.name),
        joints: (0..tree.kept.len()).collect(),
        inverse_bind: tree
            .kept
            .iter()
            .map(|&i| tree.bind[i].inverse().as_mat4())
            .collect(),
    }
}

/// How one source part's vertices go into the merged mesh: the matrix into bind space and the
/// joints they ride on.
struct Placing {
    /// Bind-space matrix of positions (and its linear part for deltas and tangents).
    matrix: DMat4,
    /// Normals: inverse transpose of the linear part, rescaled to keep unit normals unit under a
    /// uniform scale (deltas and base normals alike).
    normal: DMat3,
    skinning: Vec<VertexSkin>,
}

fn placing(scene: &Scene, tree: &Tree, i: usize) -> Result<Placing, LayoutError> {
    let node = &scene.nodes[i];
    let mesh = &scene.meshes[node.mesh.expect("users carry a mesh")];
    let vertices = mesh.surface.positions.len();
    let (matrix, skinning) = match node.skin {
        None => {
            let j = tree.new_index[i].expect("a kept node") as u16;
            let rigid = VertexSkin {
                joints: [j, 0, 0, 0],
                weights: [1.0, 0.0, 0.0, 0.0],
            };
            (tree.bind[i], vec![rigid; vertices])
        }
        Some(s) => rebind(scene, tree, &scene.skins[s], mesh)?,
    };
    let linear = DMat3::from_mat4(matrix);
    let normal = linear.inverse().transpose() * linear.determinant().cbrt();
    Ok(Placing {
        matrix,
        normal,
        skinning,
    })
}

/// An already skinned mesh in the whole-plant skin: its joints renumbered, and the one matrix
/// `B_j·S_j` (the tree's bind times its own inverse bind) that takes its vertices into the
/// merged mesh's bind space — the same for every joint, or the mesh is refused.
fn rebind(
    scene: &Scene,
    tree: &Tree,
    skin: &Skin,
    mesh: &Mesh,
) -> Result<(DMat4, Vec<VertexSkin>), LayoutError> {
    let mut common: Option<DMat4> = None;
    for (&j, ib) in skin.joints.iter().zip(&skin.inverse_bind) {
        let m = tree.bind[j] * ib.as_dmat4();
        let joint = || scene.nodes[j].name.clone();
        if tree.new_index[j].is_none() {
            return Err(LayoutError::BindPose {
                mesh: mesh.name.clone(),
                joint: joint(),
            });
        }
        match common {
            None => common = Some(m),
            Some(c) if c.abs_diff_eq(m, 1e-5) => {}
            Some(_) => {
                return Err(LayoutError::BindPose {
                    mesh: mesh.name.clone(),
                    joint: joint(),
                })
            }
        }
    }
    let skinning = mesh
        .skinning
        .iter()
        .map(|v| {
            let mut joints = [0u16; 4];
            for (slot, (&k, &w)) in v.joints.iter().zip(&v.weights).enumerate() {
                // An unused slot stays joint 0 (the validator's ACCESSOR_JOINTS_USED_ZERO_WEIGHT:
                // a joint named with zero weight), whatever joint 0 is renumbered to.
                if w > 0.0 {
                    let old = skin.joints[k as usize];
                    joints[slot] = tree.new_index[old].expect("checked above") as u16;
                }
            }
            VertexSkin {
                joints,
                weights: v.weights,
            }
        })
        .collect();
    Ok((common.unwrap_or(DMat4::IDENTITY), skinning))
}

/// The merged mesh of every part drawn in `material` (`users`, old node indices), and where
/// each part went in it.
fn merge(
    scene: &Scene,
    tree: &Tree,
    material: usize,
    users: &[usize],
) -> Result<(Mesh, Vec<Part>), LayoutError> {
    let name = scene.materials[material].name.clone();
    let mut mesh = Mesh {
        name,
        surface: crate::geometry::Surface::default(),
        targets: Vec::new(),
        material,
        tangents: Vec::new(),
        skinning: Vec::new(),
    };
    let total: usize = users
        .iter()
        .map(|&i| {
            scene.meshes[scene.nodes[i].mesh.expect("a user")]
                .surface
                .positions
                .len()
        })
        .sum();
    let mut parts = Vec::new();
    for &i in users {
        let source = &scene.meshes[scene.nodes[i].mesh.expect("a user")];
        let place = placing(scene, tree, i)?;
        let first_vertex = mesh.surface.positions.len();
        parts.push(Part {
            node: i,
            first_vertex,
            first_target: mesh.targets.len(),
            targets: source.targets.len(),
        });
        append(&mut mesh, source, &place, &scene.nodes[i].name, total);
    }
    Ok((mesh, parts))
}

/// Appends `source`'s vertices, triangles and targets (each target zero outside this part's
/// `total`-vertex span of the merged mesh), placed into bind space.
fn append(mesh: &mut Mesh, source: &Mesh, place: &Placing, node: &str, total: usize) {
    let first = mesh.surface.positions.len();
    let point = |p: &Vec3| place.matrix.transform_point3(p.as_dvec3()).as_vec3();
    let vector = |d: &Vec3| place.matrix.transform_vector3(d.as_dvec3()).as_vec3();
    let normal = |n: &Vec3| (place.normal * n.as_dvec3()).as_vec3();
    let s = &source.surface;
    mesh.surface.positions.extend(s.positions.iter().map(point));
    mesh.surface.normals.extend(s.normals.iter().map(normal));
    mesh.surface.uvs.extend_from_slice(&s.uvs);
    mesh.surface
        .indices
        .extend(s.indices.iter().map(|&k| k + first as u32));
    mesh.tangents.extend(source.tangents.iter().map(|t| {
        let xyz = vector(&t.truncate()).normalize_or_zero();
        xyz.extend(t.w)
    }));
    mesh.skinning.extend_from_slice(&place.skinning);
    for target in &source.targets {
        let spread = |deltas: &[Vec3], f: &dyn Fn(&Vec3) -> Vec3| {
            let mut all = vec![Vec3::ZERO; total];
            for (k, d) in deltas.iter().enumerate() {
                all[first + k] = f(d);
            }
            all
        };
        mesh.targets.push(MorphTarget {
            name: format!("{node}.{}", target.name),
            position_deltas: spread(&target.position_deltas, &vector),
            normal_deltas: spread(&target.normal_deltas, &normal),
        });
    }
}

/// The node drawing merged mesh `mesh` (index `index`): a root named `mesh.<part>` with the
/// whole-plant skin, default weights of every part, and which vertices each part gave.
fn mesh_node(scene: &Scene, mesh: &Mesh, parts: &[Part], index: usize) -> Node {
    let part = mesh
        .name
        .strip_prefix(&format!("{}.", scene.name))
        .unwrap_or(&mesh.name);
    let weights = parts
        .iter()
        .flat_map(|p| default_weights(&scene.nodes[p.node], p.targets))
        .collect();
    let listing: Vec<serde_json::Value> = parts
        .iter()
        .map(|p| {
            let count = scene.meshes[scene.nodes[p.node].mesh.expect("a part")]
                .surface
                .positions
                .len();
            serde_json::json!({
                "node": scene.nodes[p.node].name,
                "first_vertex": p.first_vertex,
                "vertices": count,
                "first_target": p.first_target,
                "targets": p.targets,
            })
        })
        .collect();
    Node {
        name: crate::names::skinned_mesh(part),
        mesh: Some(index),
        translation: Vec3::ZERO,
        rotation: glam::Quat::IDENTITY,
        scale: Vec3::ONE,
        children: Vec::new(),
        weights,
        extras: Some(serde_json::json!({ "parts": listing })),
        skin: Some(0),
    }
}

/// A node's default weights, padded with zeros to its mesh's target count.
fn default_weights(node: &Node, targets: usize) -> Vec<f32> {
    (0..targets)
        .map(|k| node.weights.get(k).copied().unwrap_or(0.0))
        .collect()
}

/// A clip of the node layout for the skinned one: TRS tracks stay on their (renamed-free)
/// joints, every merged mesh gets one weights track for all its parts' weight tracks.
fn relay_clip(
    scene: &Scene,
    out: &Scene,
    tree: &Tree,
    merged: &[(usize, Vec<Part>)],
    clip: &Clip,
) -> Result<Clip, LayoutError> {
    let kept = |name: &str| {
        scene
            .node_index(name)
            .is_some_and(|i| tree.new_index[i].is_some())
    };
    let mut tracks: Vec<Track> = clip
        .tracks
        .iter()
        .filter(|t| !matches!(t.values, TrackValues::Weights { .. }) && kept(&t.target))
        .cloned()
        .collect();
    for (node, parts) in merged {
        if let Some(track) = merged_weights(scene, &out.nodes[*node].name, parts, clip)? {
            tracks.push(track);
        }
    }
    if tracks.is_empty() {
        return Err(LayoutError::EmptyClip(clip.name.clone()));
    }
    Ok(Clip {
        name: clip.name.clone(),
        tracks,
    })
}

/// One weights track on merged mesh node `target` carrying every part's weights at the union of
/// their key times (None if no part's weights move in this clip).
fn merged_weights(
    scene: &Scene,
    target: &str,
    parts: &[Part],
    clip: &Clip,
) -> Result<Option<Track>, LayoutError> {
    let mut sources: Vec<Option<&Track>> = Vec::new();
    for p in parts.iter().filter(|p| p.targets > 0) {
        let name = &scene.nodes[p.node].name;
        let mut own = clip
            .tracks
            .iter()
            .filter(|t| &t.target == name && matches!(t.values, TrackValues::Weights { .. }));
        let first = own.next();
        if own.next().is_some() {
            return Err(LayoutError::TwoWeightTracks {
                clip: clip.name.clone(),
                node: name.clone(),
            });
        }
        sources.push(first);
    }
    let tracks: Vec<&Track> = sources.iter().flatten().copied().collect();
    if tracks.is_empty() {
        return Ok(None);
    }
    let interpolation =
        joint_interpolation(&tracks).ok_or_else(|| LayoutError::MixedInterpolation {
            clip: clip.name.clone(),
            mesh: target.to_string(),
        })?;
    let mut times: Vec<f32> = tracks
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    times.sort_by(f32::total_cmp);
    times.dedup();
    let animated = parts.iter().filter(|p| p.targets > 0);
    let mut values = Vec::new();
    for &t in &times {
        for (p, source) in animated.clone().zip(&sources) {
            match source {
                Some(track) => values.extend(sample_weights(track, t)),
                None => values.extend(default_weights(&scene.nodes[p.node], p.targets)),
            }
        }
    }
    let per_key = parts.iter().map(|p| p.targets).sum();
    Ok(Some(Track {
        target: target.to_string(),
        times,
        values: TrackValues::Weights { per_key, values },
        interpolation,
    }))
}

/// The interpolation a merged track can use exactly: all stepped, or linear where every stepped
/// track holds one value throughout; None if stepped changes meet linear ones.
fn joint_interpolation(tracks: &[&Track]) -> Option<Interpolation> {
    let constant = |t: &Track| match &t.values {
        TrackValues::Weights { per_key, values } => values
            .chunks(*per_key.max(&1))
            .all(|c| c == &values[..*per_key]),
        _ => true,
    };
    if tracks
        .iter()
        .all(|t| t.interpolation == Interpolation::Step)
    {
        return Some(Interpolation::Step);
    }
    tracks
        .iter()
        .all(|t| t.interpolation == Interpolation::Linear || constant(t))
        .then_some(Interpolation::Linear)
}

/// A weights track's value at time t as glTF samples it: the first key before it starts, the
/// last after it ends, linear or stepped between.
fn sample_weights(track: &Track, t: f32) -> Vec<f32> {
    let TrackValues::Weights { per_key, values } = &track.values else {
        return Vec::new();
    };
    let w = *per_key;
    let key = |k: usize| &values[k * w..(k + 1) * w];
    let n = track.times.len();
    if n == 1 || t <= track.times[0] {
        return key(0).to_vec();
    }
    if t >= track.times[n - 1] {
        return key(n - 1).to_vec();
    }
    let k = track.times.partition_point(|&x| x <= t) - 1;
    if track.interpolation == Interpolation::Step {
        return key(k).to_vec();
    }
    let (t0, t1) = (track.times[k], track.times[k + 1]);
    let s = (t - t0) / (t1 - t0);
    key(k)
        .iter()
        .zip(key(k + 1))
        .map(|(a, b)| a + (b - a) * s)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Surface;
    use crate::gltf_reader::Pose;
    use crate::scene::Material;
    use glam::{Mat4, Quat, Vec2};

    fn triangle() -> Surface {
        Surface {
            positions: vec![Vec3::ZERO, Vec3::X * 0.1, Vec3::Y * 0.1],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO; 3],
            indices: vec![0, 1, 2],
        }
    }

    fn node(name: &str, mesh: Option<usize>, children: Vec<usize>) -> Node {
        Node {
            name: name.into(),
            mesh,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            children,
            weights: Vec::new(),
            extras: None,
            skin: None,
        }
    }

    fn weights(target: &str, times: Vec<f32>, values: Vec<f32>, step: bool) -> Track {
        Track {
            target: target.into(),
            times,
            values: TrackValues::Weights { per_key: 1, values },
            interpolation: if step {
                Interpolation::Step
            } else {
                Interpolation::Linear
            },
        }
    }

    /// `root` → `a` (turned, scaled 2, a morphing triangle), `b` (hidden at scale 0 until 1 s,
    /// the same mesh), and a stem of two joints whose skinned mesh (a root of its own) rides on
    /// both; `a` and `b` morph on keys of their own, `b` is shown by a STEP scale track.
    fn scene() -> Scene {
        let target = MorphTarget {
            name: "open".into(),
            position_deltas: vec![Vec3::ZERO, Vec3::Z * 0.05, Vec3::Z * 0.02],
            normal_deltas: vec![Vec3::ZERO; 3],
        };
        let mesh = |name: &str, targets: Vec<MorphTarget>, skinning: Vec<VertexSkin>| Mesh {
            name: name.into(),
            surface: triangle(),
            targets,
            material: 0,
            tangents: Vec::new(),
            skinning,
        };
        let mut a = node("a", Some(0), vec![]);
        a.translation = Vec3::new(0.1, 0.3, 0.0);
        a.rotation = Quat::from_rotation_y(0.7);
        a.scale = Vec3::splat(2.0);
        a.weights = vec![0.25];
        let mut b = node("b", Some(0), vec![]);
        b.translation = Vec3::new(-0.1, 0.2, 0.05);
        b.scale = Vec3::ZERO;
        b.weights = vec![0.0];
        let mut j1 = node("j1", None, vec![]);
        j1.translation = Vec3::Y * 0.5;
        let mut stem = node("stem", Some(1), vec![]);
        stem.skin = Some(0);
        let on = |j: u16| VertexSkin {
            joints: [j, 1 - j, 0, 0],
            weights: [0.75, 0.25, 0.0, 0.0],
        };
        let bend = Track {
            target: "j1".into(),
            times: vec![0.0, 2.0],
            values: TrackValues::Rotation(vec![Quat::IDENTITY, Quat::from_rotation_z(0.4)]),
            interpolation: Interpolation::Linear,
        };
        let show = Track {
            target: "b".into(),
            times: vec![0.0, 1.0],
            values: TrackValues::Scale(vec![Vec3::ZERO, Vec3::ONE]),
            interpolation: Interpolation::Step,
        };
        Scene {
            name: "test".into(),
            nodes: vec![
                a,
                b,
                node("j0", None, vec![3]),
                j1,
                node("test", None, vec![2, 0, 1]),
                stem,
            ],
            roots: vec![4, 5],
            meshes: vec![
                mesh("petal", vec![target], Vec::new()),
                mesh("stem", Vec::new(), vec![on(0), on(1), on(1)]),
            ],
            materials: vec![Material {
                name: "test.petal".into(),
                base_colour: [1.0; 4],
                texture: None,
                roughness: 0.5,
                double_sided: true,
                normal_texture: None,
                optics: None,
            }],
            textures: Vec::new(),
            skins: vec![Skin {
                name: "stem".into(),
                joints: vec![2, 3],
                inverse_bind: vec![Mat4::IDENTITY, Mat4::from_translation(-Vec3::Y * 0.5)],
            }],
            clips: vec![Clip {
                name: "bloom".into(),
                tracks: vec![
                    weights("a", vec![0.0, 1.0], vec![0.0, 1.0], false),
                    weights("b", vec![0.5, 2.0], vec![0.2, 0.8], false),
                    bend,
                    show,
                ],
            }],
            extras: serde_json::json!({}),
        }
    }

    /// World positions of every vertex a file draws at time t, by drawing node then vertex.
    fn drawn(glb: &[u8], t: f32) -> Vec<Vec3> {
        let asset = crate::gltf_reader::from_bytes(glb, std::path::Path::new("t.glb")).unwrap();
        let pose = Pose::at(&asset, asset.clip("bloom"), t);
        let world = pose.world(&asset);
        (0..asset.nodes.len())
            .flat_map(|i| pose.vertices(&asset, &world, i))
            .flat_map(|(p, _)| p)
            .collect()
    }

    #[test]
    fn the_skinned_scene_draws_every_vertex_where_the_node_scene_does() {
        let nodes = scene();
        let skin = skinned(&nodes).unwrap();
        assert_eq!(skin.meshes.len(), 1, "one material, one mesh");
        assert_eq!(skin.skins.len(), 1);
        let (a, b) = (
            crate::gltf_writer::to_glb(&nodes).unwrap(),
            crate::gltf_writer::to_glb(&skin).unwrap(),
        );
        let mut checked = 0;
        for k in 0..=16 {
            let t = k as f32 * 0.15;
            let (pa, pb) = (drawn(&a, t), drawn(&b, t));
            // The node layout draws a, b, then the stem; the merged mesh a, b, then the stem.
            assert_eq!(pa.len(), 9);
            assert_eq!(pa.len(), pb.len());
            // Exact to f32 rounding, but for b while hidden: its joint rests at
            // HIDDEN_REST_SCALE, not 0, so its 0.1 m triangle is that much of its size.
            let tolerance = 1e-6 + HIDDEN_REST_SCALE * 0.1;
            for (p, q) in pa.iter().zip(&pb) {
                assert!(p.distance(*q) < tolerance, "at {t} s: {p} vs {q}");
                checked += 1;
            }
        }
        assert_eq!(checked, 17 * 9);
    }

    #[test]
    fn each_part_keeps_its_own_targets_and_one_track_carries_all_weights() {
        let skin = skinned(&scene()).unwrap();
        let mesh = &skin.meshes[0];
        let names: Vec<&str> = mesh.targets.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["a.open", "b.open"]);
        // b's target moves only b's vertices (3..6), and in b's frame (unscaled, unturned).
        let b = &mesh.targets[1].position_deltas;
        assert!(b[..3].iter().chain(&b[6..]).all(|d| *d == Vec3::ZERO));
        assert_eq!(b[4], Vec3::Z * 0.05);
        let track = skin.clips[0]
            .tracks
            .iter()
            .find(|t| matches!(t.values, TrackValues::Weights { .. }))
            .unwrap();
        assert_eq!(track.target, "mesh.petal");
        assert_eq!(track.times, [0.0, 0.5, 1.0, 2.0]);
        let TrackValues::Weights { per_key, values } = &track.values else {
            unreachable!()
        };
        assert_eq!(*per_key, 2);
        // a: 0 → 1 over [0, 1] then held; b: 0.2 held until 0.5, then to 0.8 at 2 s.
        let want = [0.0, 0.2, 0.5, 0.2, 1.0, 0.4, 1.0, 0.8];
        assert!(
            values.iter().zip(want).all(|(v, w)| (v - w).abs() < 1e-6),
            "{values:?}"
        );
        let holder = &skin.nodes[skin.node_index("mesh.petal").unwrap()];
        assert_eq!(holder.weights, [0.25, 0.0]);
        // b rests hidden, at a scale an engine can invert; a bound at scale 1.
        let b = &skin.nodes[skin.node_index("b").unwrap()];
        assert_eq!(b.scale, Vec3::splat(HIDDEN_REST_SCALE));
        let b_joint = skin.skins[0].joints[skin.node_index("b").unwrap()];
        let bind = skin.skins[0].inverse_bind[b_joint].inverse();
        assert!((bind.x_axis.truncate().length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn scenes_one_skin_cannot_carry_exactly_are_refused() {
        let mut mixed = scene();
        mixed.clips[0].tracks[1] = weights("b", vec![0.5, 2.0], vec![0.2, 0.8], true);
        let err = skinned(&mixed).unwrap_err().to_string();
        assert!(err.contains("mixes stepped and linear"), "{err}");

        let mut two = scene();
        two.clips[0]
            .tracks
            .push(weights("a", vec![3.0], vec![1.0], false));
        let err = skinned(&two).unwrap_err().to_string();
        assert!(err.contains("a has two weight tracks"), "{err}");

        let mut rebound = scene();
        rebound.skins[0].inverse_bind[1] = Mat4::IDENTITY;
        let err = skinned(&rebound).unwrap_err().to_string();
        assert!(err.contains("not the tree's rest pose (joint j1)"), "{err}");

        let mut forest = scene();
        forest.nodes.push(node("stray", None, vec![]));
        forest.roots.push(6);
        let err = skinned(&forest).unwrap_err().to_string();
        assert!(err.contains("2 roots"), "{err}");
    }

    #[test]
    fn a_constant_stepped_track_joins_linear_ones_and_stepped_ones_stay_stepped() {
        let mut held = scene();
        held.clips[0].tracks[1] = weights("b", vec![0.5], vec![0.6], true);
        let skin = skinned(&held).unwrap();
        let track = skin.clips[0].tracks.last().unwrap();
        assert_eq!(track.interpolation, Interpolation::Linear);
        let mut stepped = scene();
        stepped.clips[0].tracks[0] = weights("a", vec![0.0, 1.0], vec![0.0, 1.0], true);
        stepped.clips[0].tracks[1] = weights("b", vec![0.5, 2.0], vec![0.2, 0.8], true);
        let skin = skinned(&stepped).unwrap();
        let track = skin.clips[0].tracks.last().unwrap();
        assert_eq!(track.interpolation, Interpolation::Step);
        let TrackValues::Weights { values, .. } = &track.values else {
            unreachable!()
        };
        assert_eq!(values, &[0.0, 0.2, 0.0, 0.2, 1.0, 0.2, 1.0, 0.8]);
    }
}
