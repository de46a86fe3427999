//! Checks of an untrusted glTF document that the `gltf` crate does not make, run before any of
//! its data is touched, so that a hostile file is refused with a message instead of a panic, a
//! stack overflow, an endless loop or an allocation of gigabytes:
//! - before the crate's own validation: the POSITION accessor indices (gltf-json 1.4 indexes
//!   them unchecked) and every URI (only embedded data and `data:` buffers are read: an external
//!   path could name `/dev/zero`, and the crate panics on a malformed relative URI);
//! - after it: every buffer view inside its buffer, every accessor inside its view (strides,
//!   offsets, sparse parts), the node graph a forest no deeper than [`MAX_NODE_DEPTH`], and the
//!   memory that decoding would take under [`MAX_DECODED_BYTES`].

use gltf_json as json;
use json::validation::Checked;

/// Deepest node tree read: real assets nest a few dozen levels; recursion over a deeper tree
/// (in `inspect`, in clients) could overflow the stack.
pub const MAX_NODE_DEPTH: usize = 256;
/// Most memory the decoded vertex, index and key arrays may take, bytes (1 GiB).
pub const MAX_DECODED_BYTES: u64 = 1 << 30;

type Check = Result<(), String>;

/// What must hold before `gltf` validates the document: its validation indexes POSITION
/// accessors unchecked, and its accessors (`Channel::node`, …) unwrap indices it never checked,
/// so every index in the document is checked here.
pub fn before_validation(root: &json::Root) -> Check {
    references(root)?;
    for (i, b) in root.buffers.iter().enumerate() {
        if let Some(uri) = &b.uri {
            if !uri.starts_with("data:") {
                return Err(format!(
                    "buffers[{i}]: external URI {:?}: only self-contained files (.glb, or data: URIs) are read",
                    shorten(uri)
                ));
            }
        }
    }
    for (i, image) in root.images.iter().enumerate() {
        if let Some(uri) = &image.uri {
            return Err(format!(
                "images[{i}]: image by URI {:?}: only images embedded in a buffer view are read",
                shorten(uri)
            ));
        }
    }
    Ok(())
}

/// `index` must name one of `len` objects of the kind `kind`.
fn index<T>(at: impl Fn() -> String, kind: &str, index: json::Index<T>, len: usize) -> Check {
    if index.value() < len {
        Ok(())
    } else {
        Err(format!(
            "{}: {kind} {} does not exist ({len} {kind}s)",
            at(),
            index.value()
        ))
    }
}

/// Every index in the document names an existing object.
fn references(root: &json::Root) -> Check {
    scene_references(root)?;
    node_references(root)?;
    mesh_references(root)?;
    data_references(root)?;
    skin_references(root)?;
    animation_references(root)?;
    material_references(root)
}

fn scene_references(root: &json::Root) -> Check {
    if let Some(s) = root.scene {
        index(|| "scene".into(), "scene", s, root.scenes.len())?;
    }
    for (i, scene) in root.scenes.iter().enumerate() {
        for &n in &scene.nodes {
            index(|| format!("scenes[{i}].nodes"), "node", n, root.nodes.len())?;
        }
    }
    Ok(())
}

fn node_references(root: &json::Root) -> Check {
    for (i, node) in root.nodes.iter().enumerate() {
        let at = || format!("nodes[{i}]");
        for &c in node.children.iter().flatten() {
            index(at, "node", c, root.nodes.len())?;
        }
        if let Some(m) = node.mesh {
            index(at, "mesh", m, root.meshes.len())?;
        }
        if let Some(s) = node.skin {
            index(at, "skin", s, root.skins.len())?;
        }
        if let Some(c) = node.camera {
            index(at, "camera", c, root.cameras.len())?;
        }
    }
    Ok(())
}

fn mesh_references(root: &json::Root) -> Check {
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let at = || format!("meshes[{m}].primitives[{p}]");
            for (semantic, &a) in &prim.attributes {
                let name = match semantic {
                    Checked::Valid(s) => s.to_string(),
                    Checked::Invalid => "?".into(),
                };
                index(
                    || format!("{}.attributes.{name}", at()),
                    "accessor",
                    a,
                    accessors,
                )?;
            }
            if let Some(a) = prim.indices {
                index(|| format!("{}.indices", at()), "accessor", a, accessors)?;
            }
            if let Some(material) = prim.material {
                index(at, "material", material, root.materials.len())?;
            }
            for target in prim.targets.iter().flatten() {
                for a in [target.positions, target.normals, target.tangents]
                    .into_iter()
                    .flatten()
                {
                    index(|| format!("{}.targets", at()), "accessor", a, accessors)?;
                }
            }
        }
    }
    Ok(())
}

/// Accessors into views, views into buffers, images into views.
fn data_references(root: &json::Root) -> Check {
    let views = root.buffer_views.len();
    for (i, a) in root.accessors.iter().enumerate() {
        let at = || format!("accessors[{i}]");
        if let Some(v) = a.buffer_view {
            index(at, "bufferView", v, views)?;
        }
        if let Some(sparse) = &a.sparse {
            index(at, "bufferView", sparse.indices.buffer_view, views)?;
            index(at, "bufferView", sparse.values.buffer_view, views)?;
        }
    }
    for (i, v) in root.buffer_views.iter().enumerate() {
        index(
            || format!("bufferViews[{i}]"),
            "buffer",
            v.buffer,
            root.buffers.len(),
        )?;
    }
    for (i, image) in root.images.iter().enumerate() {
        if let Some(v) = image.buffer_view {
            index(|| format!("images[{i}]"), "bufferView", v, views)?;
        }
    }
    Ok(())
}

fn skin_references(root: &json::Root) -> Check {
    for (i, skin) in root.skins.iter().enumerate() {
        let at = || format!("skins[{i}]");
        for &j in &skin.joints {
            index(at, "node", j, root.nodes.len())?;
        }
        if let Some(s) = skin.skeleton {
            index(at, "node", s, root.nodes.len())?;
        }
        if let Some(a) = skin.inverse_bind_matrices {
            index(at, "accessor", a, root.accessors.len())?;
        }
    }
    Ok(())
}

fn animation_references(root: &json::Root) -> Check {
    for (k, anim) in root.animations.iter().enumerate() {
        for (c, ch) in anim.channels.iter().enumerate() {
            let at = || format!("animations[{k}].channels[{c}]");
            index(at, "sampler", ch.sampler, anim.samplers.len())?;
            index(at, "node", ch.target.node, root.nodes.len())?;
            // The gltf crate unwraps the path when a channel is read.
            if let Checked::Invalid = ch.target.path {
                return Err(format!("{}.target.path: not a glTF animation path", at()));
            }
        }
        for (s, sampler) in anim.samplers.iter().enumerate() {
            let at = || format!("animations[{k}].samplers[{s}]");
            if let Checked::Invalid = sampler.interpolation {
                return Err(format!("{}.interpolation: not a glTF interpolation", at()));
            }
            index(at, "accessor", sampler.input, root.accessors.len())?;
            index(at, "accessor", sampler.output, root.accessors.len())?;
        }
    }
    Ok(())
}

/// Textures into images and samplers, materials into textures.
fn material_references(root: &json::Root) -> Check {
    for (i, t) in root.textures.iter().enumerate() {
        let at = || format!("textures[{i}]");
        index(at, "image", t.source, root.images.len())?;
        if let Some(s) = t.sampler {
            index(at, "sampler", s, root.samplers.len())?;
        }
    }
    for (i, m) in root.materials.iter().enumerate() {
        let pbr = &m.pbr_metallic_roughness;
        let textures = [
            pbr.base_color_texture.as_ref().map(|t| t.index),
            pbr.metallic_roughness_texture.as_ref().map(|t| t.index),
            m.emissive_texture.as_ref().map(|t| t.index),
            m.normal_texture.as_ref().map(|t| t.index),
            m.occlusion_texture.as_ref().map(|t| t.index),
        ];
        for t in textures.into_iter().flatten() {
            index(
                || format!("materials[{i}]"),
                "texture",
                t,
                root.textures.len(),
            )?;
        }
    }
    Ok(())
}

fn shorten(text: &str) -> String {
    let short: String = text.chars().take(60).collect();
    if short.len() < text.len() {
        format!("{short}…")
    } else {
        short
    }
}

/// Bytes of one element of an accessor (component size × components), or None if its types
/// are not valid glTF.
pub fn element_size(a: &json::Accessor) -> Option<usize> {
    let (Checked::Valid(component), Checked::Valid(kind)) = (&a.component_type, &a.type_) else {
        return None;
    };
    Some(component.0.size() * kind.multiplicity())
}

/// Every buffer view inside its buffer; every accessor, sparse part included, inside its view.
pub fn layout(root: &json::Root, buffer_lengths: &[usize]) -> Check {
    for (i, view) in root.buffer_views.iter().enumerate() {
        let offset = view.byte_offset.map_or(0, |o| o.0);
        let available = buffer_lengths
            .get(view.buffer.value())
            .copied()
            .unwrap_or(0) as u64;
        if offset
            .checked_add(view.byte_length.0)
            .is_none_or(|end| end > available)
        {
            return Err(format!(
                "bufferViews[{i}]: bytes {offset}..+{} run past the end of buffer {} ({available} bytes)",
                view.byte_length.0,
                view.buffer.value()
            ));
        }
    }
    for (i, a) in root.accessors.iter().enumerate() {
        accessor_layout(root, i, a)?;
    }
    Ok(())
}

fn accessor_layout(root: &json::Root, i: usize, a: &json::Accessor) -> Check {
    let at = format!("accessors[{i}]");
    let size = element_size(a).ok_or_else(|| format!("{at}: invalid componentType or type"))?;
    let count = a.count.0;
    if count == 0 {
        return Err(format!("{at}: count must be at least 1 (got 0)"));
    }
    if let Some(view) = a.buffer_view {
        let v = &root.buffer_views[view.value()];
        let stride = match v.byte_stride {
            Some(s) if s.0 < size || s.0 % 4 != 0 => {
                return Err(format!(
                    "bufferViews[{}].byteStride {} is smaller than accessor {i}'s element ({size} bytes) or not a multiple of 4",
                    view.value(),
                    s.0
                ))
            }
            Some(s) => s.0 as u64,
            None => size as u64,
        };
        let offset = a.byte_offset.map_or(0, |o| o.0);
        let end = (count - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(offset))
            .and_then(|x| x.checked_add(size as u64));
        if end.is_none_or(|end| end > v.byte_length.0) {
            return Err(format!(
                "{at}: out of bounds: {count} elements of {size} bytes from offset {offset} do not fit in bufferViews[{}] ({} bytes)",
                view.value(),
                v.byte_length.0
            ));
        }
    }
    if let Some(sparse) = &a.sparse {
        sparse_layout(root, &at, a, size, sparse)?;
    }
    Ok(())
}

fn sparse_layout(
    root: &json::Root,
    at: &str,
    a: &json::Accessor,
    size: usize,
    sparse: &json::accessor::sparse::Sparse,
) -> Check {
    let n = sparse.count.0;
    if n == 0 || n > a.count.0 {
        return Err(format!(
            "{at}.sparse.count must be in [1, {}] (got {n})",
            a.count.0
        ));
    }
    let index_size = match &sparse.indices.component_type {
        Checked::Valid(t) => t.0.size() as u64,
        Checked::Invalid => return Err(format!("{at}.sparse.indices: invalid componentType")),
    };
    for (part, view, offset, element) in [
        (
            "indices",
            sparse.indices.buffer_view,
            sparse.indices.byte_offset.0,
            index_size,
        ),
        (
            "values",
            sparse.values.buffer_view,
            sparse.values.byte_offset.0,
            size as u64,
        ),
    ] {
        let v = &root.buffer_views[view.value()];
        if v.byte_stride.is_some() {
            return Err(format!(
                "{at}.sparse.{part}: its buffer view has a byteStride"
            ));
        }
        let end = n.checked_mul(element).and_then(|x| x.checked_add(offset));
        if end.is_none_or(|end| end > v.byte_length.0) {
            return Err(format!(
                "{at}.sparse.{part}: out of bounds of bufferViews[{}] ({} bytes)",
                view.value(),
                v.byte_length.0
            ));
        }
    }
    Ok(())
}

/// The nodes form a forest: no node is its own ancestor or the child of two parents, and no
/// tree is deeper than [`MAX_NODE_DEPTH`]. Returns each node's parent.
pub fn node_forest(root: &json::Root) -> Result<Vec<Option<usize>>, String> {
    let n = root.nodes.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for (i, node) in root.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            let c = c.value();
            if c == i {
                return Err(format!("nodes[{i}]: is its own child (a cycle)"));
            }
            if let Some(p) = parent[c] {
                return Err(format!(
                    "nodes[{c}]: is a child of both nodes[{p}] and nodes[{i}] (glTF nodes form trees)"
                ));
            }
            parent[c] = Some(i);
        }
    }
    // Depth by walking up; `depth[i]` = 0 while unknown. A walk longer than the node count is a
    // cycle; each node's depth is computed once, so the walk is linear overall.
    let mut depth = vec![0usize; n];
    let mut path = Vec::new();
    for start in 0..n {
        path.clear();
        let mut i = start;
        let base = loop {
            if depth[i] > 0 {
                break depth[i];
            }
            path.push(i);
            if path.len() > n {
                return Err(format!("nodes[{start}]: is its own ancestor (a cycle)"));
            }
            match parent[i] {
                Some(p) => i = p,
                None => break 0,
            }
        };
        for (k, &node) in path.iter().rev().enumerate() {
            depth[node] = base + k + 1;
        }
        if depth[start] > MAX_NODE_DEPTH {
            return Err(format!(
                "nodes[{start}]: {} levels deep; at most {MAX_NODE_DEPTH} are read",
                depth[start]
            ));
        }
    }
    Ok(parent)
}

/// The memory decoding would take (vertices with every attribute, morph targets, indices,
/// skins and keys), bytes; refused above [`MAX_DECODED_BYTES`].
pub fn decoded_size(root: &json::Root) -> Check {
    let count = |a: json::Index<json::Accessor>| root.accessors[a.value()].count.0;
    let mut total: u64 = 0;
    for mesh in &root.meshes {
        for prim in &mesh.primitives {
            let vertices = prim
                .attributes
                .get(&Checked::Valid(json::mesh::Semantic::Positions))
                .map_or(0, |&a| count(a));
            let targets = prim.targets.as_ref().map_or(0, Vec::len) as u64;
            // Position, normal, uv, joints, weights: 56 bytes; each target: 24.
            let per_vertex = 56u64.saturating_add(targets.saturating_mul(24));
            let indices = prim.indices.map_or(vertices, count);
            total = total
                .saturating_add(vertices.saturating_mul(per_vertex))
                .saturating_add(indices.saturating_mul(4));
        }
    }
    for skin in &root.skins {
        total = total.saturating_add(skin.joints.len() as u64 * 72);
    }
    for anim in &root.animations {
        for ch in &anim.channels {
            let Some(s) = anim.samplers.get(ch.sampler.value()) else {
                continue;
            };
            let output = &root.accessors[s.output.value()];
            // Each component is decoded to an f32.
            let components = match &output.type_ {
                Checked::Valid(t) => t.multiplicity() as u64,
                Checked::Invalid => 1,
            };
            let values = output.count.0.saturating_mul(components * 4);
            total = total
                .saturating_add(count(s.input).saturating_mul(4))
                .saturating_add(values);
        }
    }
    if total > MAX_DECODED_BYTES {
        return Err(format!(
            "decoding would take {} MiB; at most {} MiB are read",
            total >> 20,
            MAX_DECODED_BYTES >> 20
        ));
    }
    Ok(())
}
