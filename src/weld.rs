//! Vertices written once: a mesh whose vertices repeat one another in every attribute and every
//! morph target's deltas is written with each such vertex once and the triangles pointing at
//! it. Patch-built surfaces repeat the vertices of the edges their patches share (the lotus's
//! peltate blade repeats each ring seam, 175 of its 1,440 vertices, 116 bytes each with its
//! targets and tangent); written apart they only cost bytes, since a client draws and morphs
//! the two copies alike. The comparison is of the f32 bits, so nothing a client reads changes:
//! the same triangles with the same corner values. The scene itself keeps its vertices (the
//! physics and the tests' tessellations number them so): a build welds the composed scene's
//! meshes just before laying them out, so that the skinned layout's merged meshes, and the
//! vertex ranges it lists per part, are made of the welded meshes.

use crate::scene::{Mesh, MorphTarget, Scene, VertexSkin};
use std::collections::HashMap;

/// `scene` with every mesh [`welded`].
pub fn weld_meshes(mut scene: Scene) -> Scene {
    for mesh in &mut scene.meshes {
        if let Some(welded) = welded(mesh) {
            *mesh = welded;
        }
    }
    scene
}

/// `mesh` with each vertex that repeats an earlier one (see the module note) left out and its
/// corners moved to the first, the others in their order; `None` if no vertex repeats.
pub fn welded(mesh: &Mesh) -> Option<Mesh> {
    let count = mesh.surface.positions.len();
    let mut first: HashMap<Vec<u32>, u32> = HashMap::with_capacity(count);
    let mut kept = Vec::with_capacity(count);
    let mut new_index = Vec::with_capacity(count);
    for v in 0..count {
        let next = kept.len() as u32;
        let index = *first.entry(vertex_bits(mesh, v)).or_insert(next);
        if index == next {
            kept.push(v);
        }
        new_index.push(index);
    }
    if kept.len() == count {
        return None;
    }
    let pick = |values: &[glam::Vec3]| kept.iter().map(|&v| values[v]).collect::<Vec<_>>();
    let s = &mesh.surface;
    let surface = crate::geometry::Surface {
        positions: pick(&s.positions),
        normals: pick(&s.normals),
        uvs: select(&s.uvs, &kept),
        indices: s.indices.iter().map(|&i| new_index[i as usize]).collect(),
    };
    Some(Mesh {
        name: mesh.name.clone(),
        surface,
        targets: mesh
            .targets
            .iter()
            .map(|t| MorphTarget {
                name: t.name.clone(),
                position_deltas: pick(&t.position_deltas),
                normal_deltas: pick(&t.normal_deltas),
            })
            .collect(),
        material: mesh.material,
        tangents: select(&mesh.tangents, &kept),
        skinning: select(&mesh.skinning, &kept),
    })
}

/// The entries of `values` at `kept`, or none if `values` is empty (an attribute the mesh has
/// not).
fn select<T: Clone>(values: &[T], kept: &[usize]) -> Vec<T> {
    if values.is_empty() {
        Vec::new()
    } else {
        kept.iter().map(|&v| values[v].clone()).collect()
    }
}

/// Every value vertex `v` carries, as bits: position, normal, texture coordinates, tangent,
/// skin, and each target's deltas (an empty attribute adds nothing).
fn vertex_bits(mesh: &Mesh, v: usize) -> Vec<u32> {
    let s = &mesh.surface;
    let mut bits = Vec::with_capacity(32);
    let mut floats = |values: &[f32]| bits.extend(values.iter().map(|x| x.to_bits()));
    floats(&s.positions[v].to_array());
    floats(&s.normals[v].to_array());
    if let Some(uv) = s.uvs.get(v) {
        floats(&uv.to_array());
    }
    if let Some(t) = mesh.tangents.get(v) {
        floats(&t.to_array());
    }
    if let Some(VertexSkin { weights, .. }) = mesh.skinning.get(v) {
        floats(weights);
    }
    for t in &mesh.targets {
        floats(&t.position_deltas[v].to_array());
        floats(&t.normal_deltas[v].to_array());
    }
    if let Some(VertexSkin { joints, .. }) = mesh.skinning.get(v) {
        bits.extend(joints.iter().map(|&j| u32::from(j)));
    }
    bits
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Vec2, Vec3};

    /// Two triangles sharing an edge whose two vertices are written twice, the second copy of
    /// one differing in its morph delta only.
    fn strip() -> Mesh {
        let positions = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::X,
            Vec3::Y,
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let mut deltas = vec![Vec3::ZERO; 6];
        deltas[4] = Vec3::Z;
        Mesh {
            name: "strip".into(),
            surface: crate::geometry::Surface {
                normals: vec![Vec3::Z; 6],
                uvs: positions.iter().map(|p| Vec2::new(p.x, p.y)).collect(),
                positions,
                indices: vec![0, 1, 2, 3, 5, 4],
            },
            targets: vec![MorphTarget {
                name: "open".into(),
                position_deltas: deltas,
                normal_deltas: vec![Vec3::ZERO; 6],
            }],
            material: 0,
            tangents: Vec::new(),
            skinning: Vec::new(),
        }
    }

    #[test]
    fn a_vertex_repeated_in_every_value_is_written_once_and_the_corners_keep_their_values() {
        let mesh = strip();
        let welded = welded(&mesh).expect("vertex 3 repeats vertex 1");
        // Vertex 3 repeats 1; vertex 4 differs from 2 in its delta and stays.
        assert_eq!(welded.surface.positions.len(), 5);
        assert_eq!(welded.surface.indices, vec![0, 1, 2, 1, 4, 3]);
        let corner = |m: &Mesh, k: usize| {
            let v = m.surface.indices[k] as usize;
            (
                m.surface.positions[v],
                m.surface.normals[v],
                m.surface.uvs[v],
                m.targets[0].position_deltas[v],
            )
        };
        for k in 0..mesh.surface.indices.len() {
            assert_eq!(corner(&welded, k), corner(&mesh, k), "corner {k}");
        }
    }

    #[test]
    fn a_mesh_without_repeats_is_left_alone() {
        let mut mesh = strip();
        mesh.surface.positions[3].z = 1e-7;
        mesh.surface.positions[4].z = 1e-7;
        assert!(welded(&mesh).is_none());
    }
}
