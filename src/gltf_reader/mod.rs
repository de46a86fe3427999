//! Reads a written `.glb` back through the `gltf` crate into plain arrays, and samples its clips
//! exactly as the glTF 2.0 specification says. Previews, `inspect` and the tests use this, so
//! they show the file, not the model that made it.

mod check;
mod sampler;

pub use check::{MAX_DECODED_BYTES, MAX_NODE_DEPTH};

pub use sampler::{sample_channel, Pose};

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use std::path::{Path, PathBuf};

/// Why a file could not be read; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    /// The `gltf` crate refused the file (syntax, GLB framing, its own validation).
    #[error("{}: invalid glTF: {source}", file.display())]
    Gltf { file: PathBuf, source: gltf::Error },
    /// A check of this reader refused it: the message names the object and what is wrong.
    #[error("{}: {message}", file.display())]
    Invalid { file: PathBuf, message: String },
}

/// What went wrong inside the reader, before the file's name is attached.
enum Refusal {
    Gltf(gltf::Error),
    Invalid(String),
}

impl From<String> for Refusal {
    fn from(message: String) -> Self {
        Refusal::Invalid(message)
    }
}

/// A glTF asset as plain data.
#[derive(Clone, Debug, Default)]
pub struct Asset {
    pub nodes: Vec<NodeData>,
    /// Root nodes of the default scene.
    pub roots: Vec<usize>,
    pub meshes: Vec<MeshData>,
    pub materials: Vec<MaterialData>,
    /// Decoded images, RGBA8 (sRGB as stored).
    pub images: Vec<image::RgbaImage>,
    /// Bytes of each image as stored in the file (encoded PNG/JPEG).
    pub image_file_bytes: Vec<usize>,
    /// Each image's name in the file (empty if it has none).
    pub image_names: Vec<String>,
    /// Texture index → image index.
    pub texture_images: Vec<usize>,
    pub skins: Vec<SkinData>,
    pub clips: Vec<ClipData>,
    pub extensions_used: Vec<String>,
    /// Bytes of the whole file.
    pub file_size: usize,
    /// Bytes of the JSON chunk (whole file for .gltf).
    pub json_size: usize,
    /// Bytes of the distinct accessors that meshes use (shared data counted once).
    pub geometry_bytes: usize,
    /// Bytes of the buffer that animations read (an accessor read from inside another's bytes
    /// counted once).
    pub animation_bytes: usize,
    /// The default scene's extras say `"ground": "water"`: the plane y = 0 is a water surface
    /// (a florigen plant whose table stands it in water), not soil.
    pub stands_in_water: bool,
}

#[derive(Clone, Debug)]
pub struct NodeData {
    pub name: String,
    pub mesh: Option<usize>,
    pub skin: Option<usize>,
    pub children: Vec<usize>,
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
    /// Node weights if given, else the mesh's, else zeros.
    pub weights: Vec<f32>,
    pub extras: Option<String>,
}

#[derive(Clone, Debug)]
pub struct MeshData {
    pub name: String,
    pub primitives: Vec<PrimitiveData>,
    pub target_names: Vec<String>,
}

#[derive(Clone, Debug, Default)]
pub struct PrimitiveData {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<Vec4>,
    /// Per target: position and normal deltas (zeros where absent).
    pub targets: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    pub material: Option<usize>,
    /// Bytes of vertex and index data (accessors shared with other primitives included).
    pub bytes: usize,
}

#[derive(Clone, Debug)]
pub struct MaterialData {
    pub name: String,
    pub base_colour: [f32; 4],
    pub texture: Option<usize>,
    pub double_sided: bool,
    /// Texture index of the tangent-space normal map, if any.
    pub normal_texture: Option<usize>,
    /// `KHR_materials_transmission`'s factor, 0 without the extension.
    pub transmission: f32,
}

#[derive(Clone, Debug)]
pub struct SkinData {
    pub joints: Vec<usize>,
    pub inverse_bind: Vec<Mat4>,
}

/// What a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path_ {
    Translation,
    Rotation,
    Scale,
    Weights,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    Step,
    Linear,
    CubicSpline,
}

#[derive(Clone, Debug)]
pub struct ChannelData {
    pub node: usize,
    pub path: Path_,
    pub interpolation: Interp,
    pub times: Vec<f32>,
    /// Key-major values: `width` floats per element, ×3 elements per key for CUBICSPLINE
    /// (in-tangent, value, out-tangent).
    pub values: Vec<f32>,
    /// Floats per element: 3, 4, 3, or the number of morph targets.
    pub width: usize,
}

#[derive(Clone, Debug)]
pub struct ClipData {
    pub name: String,
    pub channels: Vec<ChannelData>,
    /// Bytes of key data.
    pub bytes: usize,
}

impl ClipData {
    /// Time of the last key, s.
    pub fn duration(&self) -> f32 {
        self.channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0, f32::max)
    }
}

impl Asset {
    /// The clip of that name.
    pub fn clip(&self, name: &str) -> Option<&ClipData> {
        self.clips.iter().find(|c| c.name == name)
    }

    /// The node of that name.
    pub fn node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Bytes of all images as stored in the file.
    pub fn image_bytes(&self) -> usize {
        self.image_file_bytes.iter().sum()
    }
}

/// Largest file read, bytes (256 MiB; a florigen plant is a few MiB). Reading stops there.
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Largest image decoded, pixels per side.
pub const MAX_IMAGE_SIDE: u32 = 8192;

fn fail(file: &Path, refusal: impl Into<Refusal>) -> ReadError {
    let file = file.to_path_buf();
    match refusal.into() {
        Refusal::Gltf(source) => ReadError::Gltf { file, source },
        Refusal::Invalid(message) => ReadError::Invalid { file, message },
    }
}

/// Reads a `.glb` or `.gltf` file (at most [`MAX_FILE_BYTES`]).
pub fn load(path: &Path) -> Result<Asset, ReadError> {
    let bytes = read_capped(path).map_err(|source| ReadError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    from_bytes(&bytes, path)
}

fn read_capped(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB, the cap on a file read",
                MAX_FILE_BYTES >> 20
            ),
        ));
    }
    Ok(bytes)
}

/// Reads glTF from bytes (`name` is used in messages only). Every index, range and size the
/// file declares is checked before it is used, so a hostile file is an error, never a panic.
pub fn from_bytes(bytes: &[u8], name: &Path) -> Result<Asset, ReadError> {
    let err = |message: String| fail(name, message);
    let (doc, blob) = parse(bytes).map_err(|r| fail(name, r))?;
    let buffers =
        gltf::import_buffers(&doc, None, blob).map_err(|e| fail(name, Refusal::Gltf(e)))?;
    let lengths: Vec<usize> = buffers.iter().map(|b| b.0.len()).collect();
    check::layout(doc.as_json(), &lengths).map_err(err)?;
    check::node_forest(doc.as_json()).map_err(err)?;
    check::decoded_size(doc.as_json()).map_err(err)?;
    let mut asset = Asset {
        file_size: bytes.len(),
        json_size: json_size(bytes),
        extensions_used: doc.extensions_used().map(str::to_string).collect(),
        ..Default::default()
    };
    read_images(&doc, &buffers, &mut asset).map_err(err)?;
    read_materials(&doc, &mut asset);
    read_meshes(&doc, &buffers, &mut asset).map_err(err)?;
    read_skins(&doc, &buffers, &mut asset).map_err(err)?;
    read_nodes(&doc, &mut asset).map_err(err)?;
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    asset.roots = scene
        .as_ref()
        .map_or_else(Vec::new, |s| s.nodes().map(|n| n.index()).collect());
    asset.stands_in_water = scene
        .and_then(|s| s.extras().as_ref().map(|raw| raw.get().to_string()))
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(&raw).ok())
        .is_some_and(|extras| extras.get("ground").and_then(|g| g.as_str()) == Some("water"));
    read_clips(&doc, &buffers, &mut asset).map_err(err)?;
    Ok(asset)
}

/// The document, checked where `gltf` would panic, then validated by `gltf`, and the BIN chunk.
fn parse(bytes: &[u8]) -> Result<(gltf::Document, Option<Vec<u8>>), Refusal> {
    if bytes.starts_with(b"glTF") {
        check_glb_header(bytes)?;
    }
    let parsed = crate::guard::catch_silently(|| gltf::Gltf::from_slice_without_validation(bytes))
        .map_err(|panic| format!("invalid glTF: the parser failed ({panic})"))?
        .map_err(Refusal::Gltf)?;
    let gltf::Gltf { document, blob } = parsed;
    let root = document.into_json();
    check::before_validation(&root)?;
    let doc = crate::guard::catch_silently(|| gltf::Document::from_json(root))
        .map_err(|panic| format!("invalid glTF: validation failed ({panic})"))?
        .map_err(Refusal::Gltf)?;
    Ok((doc, blob))
}

/// The GLB header's total length must be the file's (12-byte header, then chunks).
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err("GLB header cut short (12 bytes expected)".into());
    };
    if version != 2 {
        return Err(format!("GLB version {version}; only glTF 2.0 is read"));
    }
    if length < 20 || length > bytes.len() {
        return Err(format!(
            "GLB header declares {length} bytes, the file has {} (truncated or not a GLB)",
            bytes.len()
        ));
    }
    Ok(())
}

fn json_size(bytes: &[u8]) -> usize {
    if bytes.starts_with(b"glTF") {
        bytes.get(12..16).map_or(bytes.len(), |b| {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize
        })
    } else {
        bytes.len()
    }
}

fn read_images(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    asset: &mut Asset,
) -> Result<(), String> {
    for image in doc.images() {
        let gltf::image::Source::View { view, .. } = image.source() else {
            return Err(format!("images[{}]: not embedded", image.index()));
        };
        let start = view.offset();
        let encoded = buffers
            .get(view.buffer().index())
            .and_then(|b| b.0.get(start..start + view.length()))
            .ok_or_else(|| format!("images[{}]: its buffer view is out of range", image.index()))?;
        let decoded = decode_image(encoded)
            .map_err(|e| format!("images[{}]: cannot decode: {e}", image.index()))?;
        asset.images.push(decoded);
        asset.image_file_bytes.push(view.length());
    }
    asset.image_names = doc
        .images()
        .map(|i| i.name().unwrap_or_default().to_string())
        .collect();
    asset.texture_images = doc.textures().map(|t| t.source().index()).collect();
    Ok(())
}

/// Decodes PNG (or any format the `image` crate was built with) under a size limit, so that a
/// small file declaring a huge image is refused before the pixels are allocated.
fn decode_image(encoded: &[u8]) -> Result<image::RgbaImage, String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(encoded))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(512 << 20);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| e.to_string())?.to_rgba8();
    if image.width() == 0 || image.height() == 0 {
        return Err("the image is empty".into());
    }
    Ok(image)
}

fn read_materials(doc: &gltf::Document, asset: &mut Asset) {
    for (m, json) in doc.materials().zip(&doc.as_json().materials) {
        let pbr = m.pbr_metallic_roughness();
        let transmission = json
            .extensions
            .as_ref()
            .and_then(|e| e.others.get("KHR_materials_transmission"))
            .and_then(|t| t.get("transmissionFactor"))
            .and_then(serde_json::Value::as_f64)
            .filter(|t| t.is_finite())
            .map_or(0.0, |t| t.clamp(0.0, 1.0) as f32);
        asset.materials.push(MaterialData {
            name: m.name().unwrap_or("").to_string(),
            base_colour: pbr.base_color_factor(),
            texture: pbr.base_color_texture().map(|t| t.texture().index()),
            double_sided: m.double_sided(),
            normal_texture: m.normal_texture().map(|t| t.texture().index()),
            transmission,
        });
    }
}

/// The accessor must have one of these types (glTF 2.0 §3.7.2.1), else reading it would
/// misinterpret its bytes.
fn expect_kind(
    what: &str,
    a: &gltf::Accessor,
    kind: gltf::accessor::Dimensions,
    components: &[gltf::accessor::DataType],
) -> Result<(), String> {
    if a.dimensions() != kind || !components.contains(&a.data_type()) {
        return Err(format!(
            "{what}: accessor {} is {:?} {:?}; expected {kind:?} of {components:?}",
            a.index(),
            a.dimensions(),
            a.data_type()
        ));
    }
    if a.view().is_none() && a.sparse().is_none() {
        return Err(format!("{what}: accessor {} has no data", a.index()));
    }
    Ok(())
}

fn all_finite(what: &str, values: impl IntoIterator<Item = f32>) -> Result<(), String> {
    if values.into_iter().all(f32::is_finite) {
        Ok(())
    } else {
        Err(format!("{what}: holds a value that is not a finite number"))
    }
}

/// What an accessor stores, keyed so that shared data counts once: a dense accessor its
/// elements (key: the accessor), a sparse one its base view (shared zeros, key: the view) and
/// its indices and values (keys: their views).
fn stored_bytes(a: &gltf::Accessor) -> Vec<((u8, usize), usize)> {
    let Some(sparse) = a.sparse() else {
        return vec![((0, a.index()), a.count() * a.size())];
    };
    let base = a.view().map(|v| ((1, v.index()), v.length()));
    let indices = sparse.indices();
    let index_size = match indices.index_type() {
        gltf::accessor::sparse::IndexType::U8 => 1,
        gltf::accessor::sparse::IndexType::U16 => 2,
        gltf::accessor::sparse::IndexType::U32 => 4,
    };
    let rows = sparse.count();
    base.into_iter()
        .chain([
            ((1, indices.view().index()), rows * index_size),
            ((1, sparse.values().view().index()), rows * a.size()),
        ])
        .collect()
}

fn read_meshes(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    asset: &mut Asset,
) -> Result<(), String> {
    let mut geometry_accessors = std::collections::BTreeMap::new();
    for mesh in doc.meshes() {
        let mut primitives = Vec::new();
        for prim in mesh.primitives() {
            let at = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
            primitives.push(read_primitive(&at, &prim, buffers)?);
            for a in primitive_accessors(&prim) {
                geometry_accessors.extend(stored_bytes(&a));
            }
        }
        let counts: Vec<usize> = primitives.iter().map(|p| p.targets.len()).collect();
        if counts.windows(2).any(|w| w[0] != w[1]) {
            return Err(format!(
                "meshes[{}]: its primitives have different numbers of morph targets {counts:?}",
                mesh.index()
            ));
        }
        let target_names = mesh
            .extras()
            .as_ref()
            .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
            .and_then(|v| v.get("targetNames").cloned())
            .and_then(|v| serde_json::from_value(v).ok())
            .unwrap_or_default();
        asset.meshes.push(MeshData {
            name: mesh.name().unwrap_or("").to_string(),
            primitives,
            target_names,
        });
    }
    asset.geometry_bytes = geometry_accessors.values().sum();
    Ok(())
}

/// Every accessor a primitive uses.
fn primitive_accessors<'a>(
    prim: &gltf::Primitive<'a>,
) -> impl Iterator<Item = gltf::Accessor<'a>> + 'a {
    prim.attributes()
        .map(|(_, a)| a)
        .chain(prim.indices())
        .chain(
            prim.morph_targets()
                .flat_map(|t| t.positions().into_iter().chain(t.normals())),
        )
        .collect::<Vec<_>>()
        .into_iter()
}

/// The attributes florigen reads have the element types glTF allows them.
fn attribute_kinds(at: &str, prim: &gltf::Primitive) -> Result<(), String> {
    use gltf::accessor::{DataType as D, Dimensions as K};
    use gltf::Semantic as S;
    for (semantic, a) in prim.attributes() {
        let what = format!("{at}.attributes.{}", semantic.to_string());
        match semantic {
            S::Positions | S::Normals => expect_kind(&what, &a, K::Vec3, &[D::F32])?,
            S::TexCoords(_) => expect_kind(&what, &a, K::Vec2, &[D::F32, D::U8, D::U16])?,
            S::Joints(_) => expect_kind(&what, &a, K::Vec4, &[D::U8, D::U16])?,
            S::Weights(_) => expect_kind(&what, &a, K::Vec4, &[D::F32, D::U8, D::U16])?,
            _ => {}
        }
    }
    Ok(())
}

/// An optional vertex attribute `what` of primitive `at`: absent, or one element per vertex
/// (`vertices` of them), every component finite.
fn vertex_attribute<T, const N: usize>(
    at: &str,
    what: &str,
    values: Vec<T>,
    vertices: usize,
    components: impl Fn(&T) -> [f32; N],
) -> Result<Vec<T>, String> {
    if !values.is_empty() && values.len() != vertices {
        return Err(format!(
            "{at}.{what}: {} elements for {vertices} vertices",
            values.len()
        ));
    }
    all_finite(&format!("{at}.{what}"), values.iter().flat_map(components))?;
    Ok(values)
}

fn read_primitive(
    at: &str,
    prim: &gltf::Primitive,
    buffers: &[gltf::buffer::Data],
) -> Result<PrimitiveData, String> {
    attribute_kinds(at, prim)?;
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| format!("{at}: no POSITION attribute"))?
        .map(Vec3::from)
        .collect();
    let n = positions.len();
    let positions = vertex_attribute(at, "POSITION", positions, n, Vec3::to_array)?;
    let normals = reader
        .read_normals()
        .map_or_else(Vec::new, |r| r.map(Vec3::from).collect());
    let normals = vertex_attribute(at, "NORMAL", normals, n, Vec3::to_array)?;
    let uvs = reader
        .read_tex_coords(0)
        .map_or_else(Vec::new, |r| r.into_f32().map(Vec2::from).collect());
    let uvs = vertex_attribute(at, "TEXCOORD_0", uvs, n, Vec2::to_array)?;
    let indices = read_indices(at, prim, &reader, n)?;
    let joints: Vec<[u16; 4]> = reader
        .read_joints(0)
        .map_or_else(Vec::new, |r| r.into_u16().collect());
    let joints = vertex_attribute(at, "JOINTS_0", joints, n, |j| j.map(f32::from))?;
    let weights = reader
        .read_weights(0)
        .map_or_else(Vec::new, |r| r.into_f32().map(Vec4::from).collect());
    let weights = vertex_attribute(at, "WEIGHTS_0", weights, n, Vec4::to_array)?;
    if joints.len() != weights.len() {
        return Err(format!("{at}: JOINTS_0 and WEIGHTS_0 must come together"));
    }
    let targets = read_targets(at, prim, &reader, n)?;
    let bytes = primitive_accessors(prim)
        .map(|a| a.count() * a.size())
        .sum::<usize>();
    Ok(PrimitiveData {
        positions,
        normals,
        uvs,
        indices,
        joints,
        weights,
        targets,
        material: prim.material().index(),
        bytes,
    })
}

fn read_indices<'a, 's, F>(
    at: &str,
    prim: &gltf::Primitive,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    n: usize,
) -> Result<Vec<u32>, String>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    use gltf::accessor::{DataType as D, Dimensions as K};
    let Some(a) = prim.indices() else {
        return Ok((0..n as u32).collect());
    };
    expect_kind(
        &format!("{at}.indices"),
        &a,
        K::Scalar,
        &[D::U8, D::U16, D::U32],
    )?;
    let indices: Vec<u32> = reader
        .read_indices()
        .ok_or_else(|| format!("{at}.indices: cannot be read"))?
        .into_u32()
        .collect();
    if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!(
            "{at}.indices: index {bad} out of range ({n} vertices)"
        ));
    }
    Ok(indices)
}

type Targets = Vec<(Vec<Vec3>, Vec<Vec3>)>;

fn read_targets<'a, 's, F>(
    at: &str,
    prim: &gltf::Primitive,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    n: usize,
) -> Result<Targets, String>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    use gltf::accessor::{DataType as D, Dimensions as K};
    for (k, t) in prim.morph_targets().enumerate() {
        for (name, a) in [("POSITION", t.positions()), ("NORMAL", t.normals())] {
            if let Some(a) = a {
                let what = format!("{at}.targets[{k}].{name}");
                expect_kind(&what, &a, K::Vec3, &[D::F32])?;
                if a.count() != n {
                    return Err(format!("{what}: {} elements for {n} vertices", a.count()));
                }
            }
        }
    }
    let mut targets = Vec::new();
    for (k, (p, nrm, _)) in reader.read_morph_targets().enumerate() {
        let p: Vec<Vec3> = p.map_or_else(|| vec![Vec3::ZERO; n], |r| r.map(Vec3::from).collect());
        let nrm: Vec<Vec3> =
            nrm.map_or_else(|| vec![Vec3::ZERO; n], |r| r.map(Vec3::from).collect());
        let what = format!("{at}.targets[{k}]");
        if p.len() != n || nrm.len() != n {
            return Err(format!("{what}: cannot be read"));
        }
        all_finite(&what, p.iter().chain(&nrm).flat_map(|v| v.to_array()))?;
        targets.push((p, nrm));
    }
    Ok(targets)
}

fn read_skins(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    asset: &mut Asset,
) -> Result<(), String> {
    use gltf::accessor::{DataType as D, Dimensions as K};
    for skin in doc.skins() {
        let at = format!("skins[{}]", skin.index());
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        if let Some(a) = skin.inverse_bind_matrices() {
            let what = format!("{at}.inverseBindMatrices");
            expect_kind(&what, &a, K::Mat4, &[D::F32])?;
            if a.count() != joints.len() {
                return Err(format!(
                    "{what}: {} matrices for {} joints",
                    a.count(),
                    joints.len()
                ));
            }
        }
        let inverse_bind: Vec<Mat4> = skin
            .reader(|b| buffers.get(b.index()).map(|d| &d.0[..]))
            .read_inverse_bind_matrices()
            .map_or_else(
                || vec![Mat4::IDENTITY; joints.len()],
                |r| r.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
            );
        if inverse_bind.len() != joints.len() {
            return Err(format!("{at}.inverseBindMatrices: cannot be read"));
        }
        all_finite(&at, inverse_bind.iter().flat_map(|m| m.to_cols_array()))?;
        asset.skins.push(SkinData {
            joints,
            inverse_bind,
        });
    }
    Ok(())
}

fn read_nodes(doc: &gltf::Document, asset: &mut Asset) -> Result<(), String> {
    for node in doc.nodes() {
        let (t, r, s) = node.transform().decomposed();
        all_finite(
            &format!("nodes[{}]: its transform", node.index()),
            t.into_iter().chain(r).chain(s),
        )?;
        let target_count = node.mesh().map_or(0, |m| {
            m.primitives().next().map_or(0, |p| p.morph_targets().len())
        });
        let mesh_weights = node.mesh().and_then(|m| m.weights().map(<[f32]>::to_vec));
        let weights = node
            .weights()
            .map(<[f32]>::to_vec)
            .or(mesh_weights)
            .unwrap_or_else(|| vec![0.0; target_count]);
        all_finite(
            &format!("nodes[{}].weights", node.index()),
            weights.iter().copied(),
        )?;
        let skin = node.skin().map(|s| s.index());
        if let (Some(s), Some(m)) = (skin, node.mesh()) {
            check_joint_indices(node.index(), &asset.skins[s], &asset.meshes[m.index()])?;
        }
        asset.nodes.push(NodeData {
            name: node.name().unwrap_or("").to_string(),
            mesh: node.mesh().map(|m| m.index()),
            skin,
            children: node.children().map(|c| c.index()).collect(),
            translation: Vec3::from(t),
            rotation: Quat::from_array(r),
            scale: Vec3::from(s),
            weights,
            extras: node.extras().as_ref().map(|r| r.get().to_string()),
        });
    }
    Ok(())
}

/// Every JOINTS_0 entry of a skinned mesh must name one of its skin's joints.
fn check_joint_indices(node: usize, skin: &SkinData, mesh: &MeshData) -> Result<(), String> {
    for prim in &mesh.primitives {
        if let Some(j) = prim
            .joints
            .iter()
            .flatten()
            .find(|&&j| j as usize >= skin.joints.len())
        {
            return Err(format!(
                "nodes[{node}]: JOINTS_0 names joint {j}, its skin has {} joints",
                skin.joints.len()
            ));
        }
    }
    Ok(())
}

fn read_clips(
    doc: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    asset: &mut Asset,
) -> Result<(), String> {
    let mut animation_accessors = std::collections::BTreeMap::new();
    for anim in doc.animations() {
        for sampler in anim.samplers() {
            for a in [sampler.input(), sampler.output()] {
                let start = a
                    .view()
                    .map(|v| (v.buffer().index(), v.offset() + a.offset()));
                animation_accessors.insert(a.index(), (start, a.count() * a.size()));
            }
        }
        let mut channels = Vec::new();
        let mut bytes = 0;
        for ch in anim.channels() {
            let at = format!("animations[{}].channels[{}]", anim.index(), ch.index());
            let channel = read_channel(&at, &ch, buffers)?;
            bytes += 4 * (channel.times.len() + channel.values.len());
            channels.push(channel);
        }
        asset.clips.push(ClipData {
            name: anim.name().unwrap_or("").to_string(),
            channels,
            bytes,
        });
    }
    asset.animation_bytes = bytes_read(animation_accessors.into_values());
    Ok(())
}

/// Bytes of the buffers that accessors (at (buffer, byte offset), that long; no view: none
/// stored) read, each byte once however many of them read it.
fn bytes_read(accessors: impl Iterator<Item = (Option<(usize, usize)>, usize)>) -> usize {
    let mut ranges: Vec<(usize, usize, usize)> = accessors
        .filter_map(|(start, len)| start.map(|(buffer, at)| (buffer, at, at + len)))
        .collect();
    ranges.sort_unstable();
    let mut total = 0;
    let mut reached: Option<(usize, usize)> = None;
    for (buffer, start, end) in ranges {
        let from = match reached {
            Some((b, r)) if b == buffer => start.max(r),
            _ => start,
        };
        total += end.saturating_sub(from);
        let r = match reached {
            Some((b, r)) if b == buffer => r.max(end),
            _ => end,
        };
        reached = Some((buffer, r));
    }
    total
}

/// A channel's sampler has the accessor types glTF allows its target path.
fn channel_kinds(at: &str, ch: &gltf::animation::Channel) -> Result<(), String> {
    use gltf::accessor::{DataType as D, Dimensions as K};
    use gltf::animation::Property;
    let sampler = ch.sampler();
    expect_kind(
        &format!("{at}: its sampler's input"),
        &sampler.input(),
        K::Scalar,
        &[D::F32],
    )?;
    let output = sampler.output();
    let out = format!("{at}: its sampler's output");
    let any_int = [D::F32, D::I8, D::U8, D::I16, D::U16];
    match ch.target().property() {
        Property::Translation | Property::Scale => expect_kind(&out, &output, K::Vec3, &[D::F32]),
        Property::Rotation => expect_kind(&out, &output, K::Vec4, &any_int),
        Property::MorphTargetWeights => expect_kind(&out, &output, K::Scalar, &any_int),
    }
}

/// A channel's output values as f32 (normalized integers decoded), with its path and the
/// values per key of one curve (for weights, the node's morph targets).
fn channel_values<'a, 's, F>(
    at: &str,
    ch: &gltf::animation::Channel,
    reader: &gltf::animation::Reader<'a, 's, F>,
) -> Result<(Path_, Vec<f32>, usize), String>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    use gltf::animation::util::ReadOutputs;
    let values: (Path_, Vec<f32>, usize) = match reader
        .read_outputs()
        .ok_or_else(|| format!("{at}: its output cannot be read"))?
    {
        ReadOutputs::Translations(v) => (Path_::Translation, v.flatten().collect(), 3),
        ReadOutputs::Scales(v) => (Path_::Scale, v.flatten().collect(), 3),
        ReadOutputs::Rotations(v) => (Path_::Rotation, v.into_f32().flatten().collect(), 4),
        ReadOutputs::MorphTargetWeights(v) => {
            let w = ch.target().node().mesh().map_or(1, |m| {
                m.primitives()
                    .next()
                    .map_or(1, |p| p.morph_targets().len().max(1))
            });
            (Path_::Weights, v.into_f32().collect(), w)
        }
    };
    all_finite(&format!("{at}: its output"), values.1.iter().copied())?;
    Ok(values)
}

fn read_channel(
    at: &str,
    ch: &gltf::animation::Channel,
    buffers: &[gltf::buffer::Data],
) -> Result<ChannelData, String> {
    channel_kinds(at, ch)?;
    let reader = ch.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let times: Vec<f32> = reader
        .read_inputs()
        .ok_or_else(|| format!("{at}: its input cannot be read"))?
        .collect();
    if times.iter().any(|t| !t.is_finite() || *t < 0.0) || times.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!(
            "{at}: key times must be finite, non-negative and strictly increasing"
        ));
    }
    let (path, values, width) = channel_values(at, ch, &reader)?;
    let interpolation = match ch.sampler().interpolation() {
        gltf::animation::Interpolation::Step => Interp::Step,
        gltf::animation::Interpolation::Linear => Interp::Linear,
        gltf::animation::Interpolation::CubicSpline => Interp::CubicSpline,
    };
    let per_key = if interpolation == Interp::CubicSpline {
        3 * width
    } else {
        width
    };
    if times.is_empty() || values.len() != times.len() * per_key {
        return Err(format!(
            "{at}: {} output values for {} keys of {per_key}",
            values.len(),
            times.len()
        ));
    }
    Ok(ChannelData {
        node: ch.target().node().index(),
        path,
        interpolation,
        times,
        values,
        width,
    })
}

#[cfg(test)]
mod tests {
    use super::bytes_read;

    #[test]
    fn bytes_read_by_several_accessors_count_once() {
        // Buffer 0: [0, 36) and [8, 24) inside it, [40, 48) apart; buffer 1 at the same
        // offsets counts on its own; an accessor without a view stores nothing.
        let accessors = [
            (Some((0, 0)), 36),
            (Some((0, 8)), 16),
            (Some((0, 40)), 8),
            (Some((1, 8)), 16),
            (None, 100),
        ];
        assert_eq!(bytes_read(accessors.into_iter()), 36 + 8 + 16);
        assert_eq!(
            bytes_read([(Some((0, 0)), 8), (Some((0, 4)), 8)].into_iter()),
            12
        );
    }
}
