//! The only module that knows glTF: turns a [`Scene`] into a self-contained binary glTF (.glb).
//!
//! Layout: one buffer (the GLB's BIN chunk); one bufferView per vertex or index accessor and per
//! image, and one per kind of animation data (key times and weights; translations and scales;
//! rotations) that all animation accessors of that kind share at their own byteOffset (fewer
//! views, a smaller JSON, and runs of like data for a compressor). Views start on a 4-byte
//! boundary and are tightly packed (no byteStride); only vertex and index views have a target.
//! Identical accessor data is written once and shared. Rotations are stored as normalized
//! 16-bit integers (core glTF allows them for rotation outputs; error below 2·10⁻⁵ per
//! component, far inside the 1° key tolerance); images as [`texture::encode`] chooses. POSITION accessors (base and targets) and animation inputs carry min/max, computed from
//! the very f32 values written. Morph targets all have POSITION and NORMAL, names go in
//! `mesh.extras.targetNames`. Output depends only on the scene: the same scene, the same bytes.

use crate::animation::{Interpolation, TrackValues};
use crate::scene::{Scene, SurfaceOptics};
use crate::texture;
use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use std::collections::{BTreeMap, HashMap};

/// A primitive's vertex attributes, by semantic.
type Attributes =
    BTreeMap<json::validation::Checked<json::mesh::Semantic>, json::Index<json::Accessor>>;

mod compress;
pub use compress::ViewRole;

/// Why a scene could not be written. The writer refuses rather than write a file a validator
/// or client would reject.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("scene is inconsistent: {0}")]
    Inconsistent(String),
    #[error("a value is not finite in {0}")]
    NotFinite(String),
    #[error("cannot encode the glTF JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("cannot assemble the GLB: {0}")]
    Glb(#[source] gltf::Error),
    #[error("cannot compress: {0}")]
    Compress(String),
    #[error("cannot encode texture {name}: {source}")]
    Texture {
        name: String,
        source: image::ImageError,
    },
}

/// How to write: image encoding, and whether to compress.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WriteOptions {
    pub textures: texture::Encoding,
    /// EXT_meshopt_compression on every vertex, index and animation view (with its filters for
    /// rotations and translations); `textures.webp` adds EXT_texture_webp. Both are declared
    /// required: a client without them cannot read the file.
    pub compress: bool,
}

impl WriteOptions {
    /// `--compress`: meshopt-compressed data and lossy WebP textures.
    pub fn compressed(textures: texture::Encoding) -> WriteOptions {
        WriteOptions {
            textures: texture::Encoding {
                webp: Some(textures.webp.unwrap_or(texture::DEFAULT_WEBP_QUALITY)),
                ..textures
            },
            compress: true,
        }
    }
}

/// Encodes the scene as GLB bytes with the default options.
pub fn to_glb(scene: &Scene) -> Result<Vec<u8>, WriteError> {
    to_glb_with(scene, &WriteOptions::default())
}

/// Encodes the scene as GLB bytes.
pub fn to_glb_with(scene: &Scene, options: &WriteOptions) -> Result<Vec<u8>, WriteError> {
    crate::scene::check_tracks(scene).map_err(WriteError::Inconsistent)?;
    let mut w = Writer {
        options: options.clone(),
        ..Default::default()
    };
    w.root.asset = json::Asset {
        generator: Some(concat!("florigen ", env!("CARGO_PKG_VERSION")).to_string()),
        version: "2.0".to_string(),
        copyright: None,
        extensions: None,
        extras: None,
        min_version: None,
    };
    w.write_textures(scene)?;
    w.write_materials(scene);
    w.write_meshes(scene)?;
    w.write_nodes(scene)?;
    w.write_skins(scene)?;
    w.write_animations(scene)?;
    let roots = scene
        .roots
        .iter()
        .map(|&i| json::Index::new(i as u32))
        .collect();
    let extras = raw(&scene.extras);
    w.root.scenes.push(json::Scene {
        nodes: roots,
        name: Some(scene.name.clone()),
        extensions: None,
        extras,
    });
    w.root.scene = Some(json::Index::new(0));
    w.flush_pools();

    while !w.bin.len().is_multiple_of(4) {
        w.bin.push(0);
    }
    w.root.buffers.push(json::Buffer {
        byte_length: USize64(w.bin.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    let mut json_value = serde_json::to_value(&w.root)?;
    omit_defaults(&mut json_value);
    shortest_f32_numbers(&mut json_value);
    let mut extensions = compress::webp_textures(&mut json_value);
    if options.compress {
        w.bin = compress::meshopt(&mut json_value, &w.bin, &w.roles)?;
        extensions.push("EXT_meshopt_compression");
    }
    if w.quantised {
        extensions.push("KHR_mesh_quantization");
    }
    if !extensions.is_empty() {
        // Added to the material extensions already used (which are never required).
        let mut used: Vec<String> = json_value["extensionsUsed"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|e| e.as_str().map(str::to_string))
            .chain(extensions.iter().map(|e| e.to_string()))
            .collect();
        used.sort_unstable();
        used.dedup();
        extensions.sort_unstable();
        json_value["extensionsUsed"] = used.into();
        json_value["extensionsRequired"] = extensions.into();
    }
    let json_bytes = serde_json::to_vec(&json_value)?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: json_bytes.into(),
        bin: Some(w.bin.into()),
    };
    glb.to_vec().map_err(WriteError::Glb)
}

fn raw(value: &serde_json::Value) -> Option<Box<serde_json::value::RawValue>> {
    serde_json::value::to_raw_value(value).ok()
}

#[derive(Default)]
struct Writer {
    options: WriteOptions,
    root: json::Root,
    bin: Vec<u8>,
    /// Animation data by (component type, components per element, quaternion filter bits):
    /// one shared view each, placed in `bin` by [`Writer::flush_pools`] once everything is
    /// written.
    pools: BTreeMap<(u32, usize, i32), Pool>,
    /// The quaternion filter bits of the track being written (`--compress`): a skin joint's
    /// rotations go to a view of their own at [`compress::JOINT_QUATERNION_BITS`].
    quaternion_bits: i32,
    /// What each bufferView holds, by view index (how it may be compressed).
    roles: Vec<ViewRole>,
    /// Some attribute is quantised (KHR_mesh_quantization).
    quantised: bool,
    /// Accessors already written, by their exact bytes and layout: identical data (the leaf
    /// stage meshes share geometry and targets) is stored once and referenced again.
    written: HashMap<AccessorKey, json::Index<json::Accessor>>,
    /// Sparse accessors already written, by length, rows, values and bounds.
    sparse_written: HashMap<SparseKey, json::Index<json::Accessor>>,
    /// The zero base view of sparse vec3 accessors, by element count.
    zero_views: HashMap<usize, json::Index<json::buffer::View>>,
    /// Views of sparse row indices already written, by their bytes.
    sparse_index_views: HashMap<Vec<u8>, json::Index<json::buffer::View>>,
}

type SparseKey = (usize, Vec<u8>, Vec<u8>, bool);

/// Mesh `m`'s default morph weights: those every node drawing it has (the spring stage of a
/// leaf: shown, young), else zeros. Clients that read a mesh's weights rather than its node's
/// then still draw the default pose.
fn default_weights(scene: &Scene, m: usize) -> Vec<f32> {
    let targets = scene.meshes[m].targets.len();
    let mut users = scene.nodes.iter().filter(|n| n.mesh == Some(m));
    match users.next().map(|n| &n.weights) {
        Some(w) if w.len() == targets && users.all(|n| &n.weights == w) => w.clone(),
        _ => vec![0.0; targets],
    }
}

/// The rows where a morph target's position or normal deltas are not zero, if so few that a
/// sparse accessor is smaller (fewer than a third of the vertices; a part's own target in the
/// skinned layout's merged mesh), and at least one (a sparse accessor needs one).
fn sparse_rows(positions: &[Vec3], normals: &[Vec3]) -> Option<Vec<u32>> {
    let rows: Vec<u32> = (0..positions.len())
        .filter(|&k| positions[k] != Vec3::ZERO || normals.get(k).is_some_and(|n| *n != Vec3::ZERO))
        .map(|k| k as u32)
        .collect();
    (!rows.is_empty() && rows.len() * 3 < positions.len() && normals.len() == positions.len())
        .then_some(rows)
}

#[derive(PartialEq, Eq, Hash)]
struct AccessorKey {
    bytes: Vec<u8>,
    component: u32,
    kind: u32,
    target: Option<u32>,
    bounds: bool,
    normalized: bool,
    /// The pool's quaternion bits (animation data only): a joint's rotations are not shared
    /// with the coarser view.
    quaternion_bits: i32,
}

/// One shared animation view: the data of each accessor over it in the order written, placed
/// by [`Writer::flush_pools`].
struct Pool {
    view: json::Index<json::buffer::View>,
    /// Per accessor: its index and its bytes.
    blobs: Vec<(json::Index<json::Accessor>, Vec<u8>)>,
}

enum Data<'a> {
    F32(&'a [f32]),
    /// Vec3 floats that the EXPONENTIAL filter (`--compress`) gives back unchanged, filtered
    /// with that many mantissa bits.
    F32Exponential(&'a [f32], i32),
    U16(&'a [u16]),
    U32(&'a [u32]),
    /// Bytes, as integers (joint indices) or normalized to [0, 1] (skin weights).
    U8 {
        values: &'a [u8],
        normalized: bool,
    },
    /// Values in [−1, 1] stored as normalized signed 16-bit integers.
    I16Normalized(&'a [f32]),
    /// Values in [0, 1] stored as normalized unsigned 16-bit integers (core glTF allows them
    /// for texture coordinates and animated rotations and weights).
    U16Normalized(&'a [f32]),
    /// Vec3s in [−1, 1] as normalized signed bytes, each padded to 4 (KHR_mesh_quantization);
    /// `unit` vectors go through meshopt's OCTAHEDRAL filter.
    I8Normalized {
        values: &'a [f32],
        unit: bool,
    },
}

/// Accessor data encoded: its bytes and what the accessor says of them.
struct Encoded {
    bytes: Vec<u8>,
    component: json::accessor::ComponentType,
    /// Elements.
    count: usize,
    /// The values as a client reads them (for min/max; empty where no bounds are written).
    values: Vec<f64>,
    normalized: bool,
    /// The meshopt filter `--compress` gives the view.
    filter: compress::Filter,
}

impl Data<'_> {
    /// The bytes of `width`-component elements; non-finite floats are refused (`what` names
    /// the data in the error).
    fn encode(self, width: usize, what: &str) -> Result<Encoded, WriteError> {
        use json::accessor::ComponentType;
        let finite = |v: &[f32]| match v.iter().all(|x| x.is_finite()) {
            true => Ok(()),
            false => Err(WriteError::NotFinite(what.to_string())),
        };
        let filter = match self {
            Data::I8Normalized { unit: true, .. } => compress::Filter::Octahedral,
            Data::F32Exponential(_, bits) => compress::Filter::Exponential { bits },
            _ => compress::Filter::None,
        };
        let normalized = matches!(
            self,
            Data::I16Normalized(_)
                | Data::U16Normalized(_)
                | Data::I8Normalized { .. }
                | Data::U8 {
                    normalized: true,
                    ..
                }
        );
        let as_f64 = |v: &[f32]| v.iter().map(|&x| x as f64).collect();
        let (bytes, component, count, values): (Vec<u8>, ComponentType, usize, Vec<f64>) =
            match self {
                Data::F32(v) | Data::F32Exponential(v, _) => {
                    finite(v)?;
                    (
                        le_bytes(v, f32::to_le_bytes),
                        ComponentType::F32,
                        v.len() / width,
                        as_f64(v),
                    )
                }
                Data::U16(v) => {
                    let values = v.iter().map(|&x| x as f64).collect();
                    (
                        le_bytes(v, u16::to_le_bytes),
                        ComponentType::U16,
                        v.len() / width,
                        values,
                    )
                }
                Data::U8 { values: v, .. } => (
                    v.to_vec(),
                    ComponentType::U8,
                    v.len() / width,
                    v.iter().map(|&x| x as f64).collect(),
                ),
                Data::U32(v) => {
                    let values = v.iter().map(|&x| x as f64).collect();
                    (
                        le_bytes(v, u32::to_le_bytes),
                        ComponentType::U32,
                        v.len(),
                        values,
                    )
                }
                Data::I16Normalized(v) => {
                    finite(v)?;
                    let ints: Vec<i16> = v.iter().map(|&x| quantise_i16(x)).collect();
                    let values = ints.iter().map(|&i| i as f64 / 32767.0).collect();
                    (
                        le_bytes(&ints, i16::to_le_bytes),
                        ComponentType::I16,
                        v.len() / width,
                        values,
                    )
                }
                Data::U16Normalized(v) => {
                    finite(v)?;
                    let ints: Vec<u16> = v.iter().map(|&x| quantise_u16(x)).collect();
                    let values = ints.iter().map(|&i| i as f64 / 65535.0).collect();
                    (
                        le_bytes(&ints, u16::to_le_bytes),
                        ComponentType::U16,
                        v.len() / width,
                        values,
                    )
                }
                Data::I8Normalized { values: v, .. } => {
                    let bytes = v
                        .chunks_exact(3)
                        .flat_map(|c| {
                            let [x, y, z] = [0, 1, 2].map(|k| quantise_i8(c[k]).to_le_bytes()[0]);
                            [x, y, z, 0]
                        })
                        .collect();
                    (bytes, ComponentType::I8, v.len() / 3, Vec::new())
                }
            };
        Ok(Encoded {
            bytes,
            component,
            count,
            values,
            normalized,
            filter,
        })
    }
}

/// Little-endian bytes of `values`, one after another.
fn le_bytes<T: Copy, const N: usize>(values: &[T], to_le: fn(T) -> [u8; N]) -> Vec<u8> {
    values.iter().flat_map(|&x| to_le(x)).collect()
}

impl Writer {
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
        role: ViewRole,
    ) -> json::Index<json::buffer::View> {
        self.roles.push(role);
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        })
    }

    /// An accessor over freshly written data. `bounds` adds per-component min/max.
    fn accessor(
        &mut self,
        data: Data,
        kind: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounds: bool,
        what: &str,
    ) -> Result<json::Index<json::Accessor>, WriteError> {
        let width = kind.multiplicity();
        let encoded = data.encode(width, what)?;
        let component = encoded.component;
        let key = AccessorKey {
            bytes: encoded.bytes,
            component: component.as_gl_enum(),
            kind: width as u32,
            target: target.map(|t| t as u32),
            bounds,
            normalized: encoded.normalized,
            quaternion_bits: self.pool_bits(target.is_none(), component.as_gl_enum(), width),
        };
        if let Some(&index) = self.written.get(&key) {
            return Ok(index);
        }
        let (min, max) = if bounds {
            component_bounds(&encoded.values, width)
        } else {
            (None, None)
        };
        let view = self.accessor_view(&key, target, (component, width), encoded.filter);
        let index = self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(encoded.count as u64),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: encoded.normalized,
            sparse: None,
        });
        if target.is_none() {
            self.pool_blob(key.component, width, index, key.bytes.clone());
        }
        self.written.insert(key, index);
        Ok(index)
    }

    /// The view an accessor's data (`key.bytes`, elements of `width` `component`s) goes in: a
    /// view of its own for indices and vertex data (strided where its elements are padded to
    /// 4 bytes, which only KHR_mesh_quantization allows), the shared pool of its layout for
    /// animation data.
    fn accessor_view(
        &mut self,
        key: &AccessorKey,
        target: Option<json::buffer::Target>,
        (component, width): (json::accessor::ComponentType, usize),
        filter: compress::Filter,
    ) -> json::Index<json::buffer::View> {
        match target {
            Some(json::buffer::Target::ElementArrayBuffer) => {
                let role = ViewRole::Indices {
                    index_bytes: component.size(),
                };
                self.view(&key.bytes, target, role)
            }
            Some(_) => {
                // Normalized bytes are padded to 4 per element (attribute alignment).
                let stride = (component.size() * width).div_ceil(4) * 4;
                let role = ViewRole::Attributes { stride, filter };
                let view = self.view(&key.bytes, target, role);
                if stride != component.size() * width {
                    self.root.buffer_views[view.value()].byte_stride =
                        Some(json::buffer::Stride(stride));
                    self.quantised = true;
                }
                view
            }
            None => self.pool_view(key.component, width),
        }
    }

    /// The quaternion bits that tell pooled data of this layout apart: only rotations (i16×4)
    /// are filtered by them.
    fn pool_bits(&self, pooled: bool, component: u32, width: usize) -> i32 {
        if pooled && (component, width) == (5122, 4) {
            self.quaternion_bits
        } else {
            0
        }
    }

    /// The shared animation view of this kind of data (made on first use).
    fn pool_view(&mut self, component: u32, width: usize) -> json::Index<json::buffer::View> {
        let pool_key = (component, width, self.pool_bits(true, component, width));
        if let Some(pool) = self.pools.get(&pool_key) {
            return pool.view;
        }
        // Placed and sized by flush_pools.
        self.roles.push(ViewRole::Attributes {
            stride: component_size(component) * width,
            filter: compress::Filter::for_animation(component, width, self.quaternion_bits),
        });
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(0),
            byte_offset: None,
            byte_stride: None,
            name: None,
            target: None,
            extensions: None,
            extras: None,
        });
        self.pools.insert(
            pool_key,
            Pool {
                view,
                blobs: Vec::new(),
            },
        );
        view
    }

    /// Files accessor `index`'s bytes with the shared view of its kind (see [`Self::pool_view`]).
    fn pool_blob(
        &mut self,
        component: u32,
        width: usize,
        index: json::Index<json::Accessor>,
        bytes: Vec<u8>,
    ) {
        let pool_key = (component, width, self.pool_bits(true, component, width));
        let pool = self.pools.get_mut(&pool_key).expect("made by pool_view");
        pool.blobs.push((index, bytes));
    }

    /// Places each shared animation view's bytes in the buffer, sizes the view and sets each
    /// accessor's offset in it. An accessor whose bytes lie inside another one's, element for
    /// element, reads them there instead of a copy of its own: a floating petal's track in a
    /// fall clip is the start of the same petal's track in `lifecycle`, which drifts on past it
    /// (`fall::carry_drift`), and a leaf's flutter in the breeze is its flutter in `lifecycle`
    /// after the key that holds it until the fall begins. The rest keep the order they were
    /// written in; elements are multiples of 4 bytes (8 for 16-bit rotations), so every offset
    /// stays aligned to its component size.
    fn flush_pools(&mut self) {
        for (&(component, width, _), pool) in std::mem::take(&mut self.pools).iter() {
            let blobs = &pool.blobs;
            let element = component_size(component) * width;
            let homes = pool_homes(blobs, element);
            let mut bytes = Vec::new();
            let mut offsets = vec![0usize; blobs.len()];
            for k in (0..blobs.len()).filter(|&k| homes[k] == (k, 0)) {
                offsets[k] = bytes.len();
                bytes.extend_from_slice(&blobs[k].1);
            }
            for (k, (index, _)) in blobs.iter().enumerate() {
                let (home, at) = homes[k];
                let offset = offsets[home] + at;
                self.root.accessors[index.value()].byte_offset =
                    (offset > 0).then_some(USize64(offset as u64));
            }
            while !self.bin.len().is_multiple_of(4) {
                self.bin.push(0);
            }
            let view = &mut self.root.buffer_views[pool.view.value()];
            view.byte_offset = Some(USize64(self.bin.len() as u64));
            view.byte_length = USize64(bytes.len() as u64);
            self.bin.extend_from_slice(&bytes);
        }
    }

    /// Normals or normal deltas: f32, or with `compress` normalized bytes where every
    /// component lies in [−1, 1] (a normal's error then stays below 1/254 per component).
    fn normals(
        &mut self,
        v: &[Vec3],
        unit: bool,
        what: &str,
    ) -> Result<json::Index<json::Accessor>, WriteError> {
        let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
        if !self.options.compress || flat.iter().any(|x| !(-1.0..=1.0).contains(x)) {
            return self.vec3s(v, false, what);
        }
        self.accessor(
            Data::I8Normalized {
                values: &flat,
                unit,
            },
            json::accessor::Type::Vec3,
            Some(json::buffer::Target::ArrayBuffer),
            false,
            what,
        )
    }

    /// Vec3 floats; with `bounds` (positions and their morph deltas) and `compress`, rounded
    /// to what the EXPONENTIAL filter keeps ([`compress::POSITION_MANTISSA_BITS`]), which
    /// meshopt then packs far tighter than raw floats.
    fn vec3s(
        &mut self,
        v: &[Vec3],
        bounds: bool,
        what: &str,
    ) -> Result<json::Index<json::Accessor>, WriteError> {
        let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
        let bits = compress::POSITION_MANTISSA_BITS;
        let rounded = (bounds && self.options.compress && flat.iter().all(|x| x.is_finite()))
            .then(|| compress::exponential_fixed_point(&flat, bits))
            .flatten();
        let data = match &rounded {
            Some(values) => Data::F32Exponential(values, bits),
            None => Data::F32(&flat),
        };
        self.accessor(
            data,
            json::accessor::Type::Vec3,
            Some(json::buffer::Target::ArrayBuffer),
            bounds,
            what,
        )
    }

    /// A vec3 accessor of `v` stored sparse: a base view of zeros (one per length, shared; a
    /// real view, as some loaders mishandle sparse accessors without one) overridden at `rows`
    /// (strictly increasing u32 indices) by their f32 values. Bounds, if asked, are over every
    /// element, zeros included. Identical data is written once.
    fn sparse_vec3s(
        &mut self,
        v: &[Vec3],
        rows: &[u32],
        bounds: bool,
    ) -> Result<json::Index<json::Accessor>, WriteError> {
        use json::accessor::{sparse, ComponentType, GenericComponentType, IndexComponentType};
        if v.iter().any(|x| !x.is_finite()) {
            return Err(WriteError::NotFinite("sparse morph target".into()));
        }
        let values: Vec<u8> = rows
            .iter()
            .flat_map(|&r| v[r as usize].to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let indices: Vec<u8> = rows.iter().flat_map(|r| r.to_le_bytes()).collect();
        let key = (v.len(), indices.clone(), values.clone(), bounds);
        if let Some(&index) = self.sparse_written.get(&key) {
            return Ok(index);
        }
        let base = match self.zero_views.get(&v.len()) {
            Some(&view) => view,
            None => {
                let zeros = vec![0u8; v.len() * 12];
                let role = ViewRole::Attributes {
                    stride: 12,
                    filter: compress::Filter::None,
                };
                let view = self.view(&zeros, Some(json::buffer::Target::ArrayBuffer), role);
                // Several accessors share it: the validator then wants the stride said.
                self.root.buffer_views[view.value()].byte_stride = Some(json::buffer::Stride(12));
                self.zero_views.insert(v.len(), view);
                view
            }
        };
        let plain = |stride| ViewRole::Attributes {
            stride,
            filter: compress::Filter::None,
        };
        // Positions and normals of one target share their rows: one index view for both.
        let index_view = match self.sparse_index_views.get(&indices) {
            Some(&view) => view,
            None => {
                let view = self.view(&indices, None, plain(4));
                self.sparse_index_views.insert(indices.clone(), view);
                view
            }
        };
        let value_view = self.view(&values, None, plain(12));
        let (min, max) = if bounds {
            let all: Vec<f64> = v.iter().flat_map(|x| x.to_array()).map(f64::from).collect();
            component_bounds(&all, 3)
        } else {
            (None, None)
        };
        let index = self.root.push(json::Accessor {
            buffer_view: Some(base),
            byte_offset: None,
            count: USize64(v.len() as u64),
            component_type: Valid(GenericComponentType(ComponentType::F32)),
            extensions: None,
            extras: None,
            type_: Valid(json::accessor::Type::Vec3),
            min,
            max,
            name: None,
            normalized: false,
            sparse: Some(sparse::Sparse {
                count: USize64(rows.len() as u64),
                indices: sparse::Indices {
                    buffer_view: index_view,
                    byte_offset: USize64(0),
                    component_type: Valid(IndexComponentType(ComponentType::U32)),
                    extensions: None,
                    extras: None,
                },
                values: sparse::Values {
                    buffer_view: value_view,
                    byte_offset: USize64(0),
                    extensions: None,
                    extras: None,
                },
                extensions: None,
                extras: None,
            }),
        });
        self.sparse_written.insert(key, index);
        Ok(index)
    }

    fn write_textures(&mut self, scene: &Scene) -> Result<(), WriteError> {
        if scene.textures.is_empty() {
            return Ok(());
        }
        self.root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
            wrap_s: Valid(json::texture::WrappingMode::Repeat),
            wrap_t: Valid(json::texture::WrappingMode::Repeat),
            ..Default::default()
        });
        // Images are encoded in parallel (JPEG of a 512² lamina takes a few ms each); the
        // order of the results, and so the bytes, does not depend on it.
        let encoding = self.options.textures;
        let encoded: Vec<texture::Encoded> = {
            use rayon::prelude::*;
            scene
                .textures
                .par_iter()
                .map(|tex| {
                    texture::encode(&tex.image, &encoding).map_err(|source| WriteError::Texture {
                        name: tex.name.clone(),
                        source,
                    })
                })
                .collect::<Result<_, _>>()?
        };
        // Textures whose encoded bytes are identical (the petals' vein normal maps are the same
        // fan on every whorl) share one image, named after the first: each keeps its own
        // texture, so materials still say which part's texture they use.
        let mut images: HashMap<Vec<u8>, json::Index<json::Image>> = HashMap::new();
        for (tex, image) in scene.textures.iter().zip(encoded) {
            let source = match images.get(&image.bytes) {
                Some(&index) => index,
                None => {
                    let view = self.view(&image.bytes, None, ViewRole::Image);
                    let index = self.root.push(json::Image {
                        buffer_view: Some(view),
                        mime_type: Some(json::image::MimeType(image.mime.into())),
                        name: Some(tex.name.clone()),
                        uri: None,
                        extensions: None,
                        extras: None,
                    });
                    images.insert(image.bytes, index);
                    index
                }
            };
            self.root.push(json::Texture {
                name: Some(tex.name.clone()),
                sampler: Some(json::Index::new(0)),
                source,
                extensions: None,
                extras: None,
            });
        }
        Ok(())
    }

    fn write_materials(&mut self, scene: &Scene) {
        let mut used = std::collections::BTreeSet::new();
        for m in &scene.materials {
            let texture = m.texture.map(|t| json::texture::Info {
                index: json::Index::new(t as u32),
                tex_coord: 0,
                extensions: None,
                extras: None,
            });
            let normal_texture = m.normal_texture.map(|t| json::material::NormalTexture {
                index: json::Index::new(t as u32),
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: None,
            });
            let others = m.optics.as_ref().map(material_extensions);
            let extensions = others.filter(|e| !e.is_empty()).map(|others| {
                used.extend(others.keys().cloned());
                json::extensions::material::Material { others }
            });
            self.root.push(json::Material {
                name: Some(m.name.clone()),
                double_sided: m.double_sided,
                pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                    base_color_factor: json::material::PbrBaseColorFactor(m.base_colour),
                    base_color_texture: texture,
                    metallic_factor: json::material::StrengthFactor(0.0),
                    roughness_factor: json::material::StrengthFactor(m.roughness),
                    ..Default::default()
                },
                normal_texture,
                extensions,
                ..Default::default()
            });
        }
        // Used, never required: a client without them still draws the core material.
        self.root.extensions_used.extend(used);
    }

    fn write_meshes(&mut self, scene: &Scene) -> Result<(), WriteError> {
        for (m, mesh) in scene.meshes.iter().enumerate() {
            // Accessors in a fixed order (attributes, indices, targets): the bytes depend on it.
            let attributes = self.vertex_attributes(scene, mesh)?;
            let indices = self.triangle_indices(mesh)?;
            let targets = self.morph_targets(mesh)?;
            let names: Vec<&str> = mesh.targets.iter().map(|t| t.name.as_str()).collect();
            let has_targets = !targets.is_empty();
            self.root.push(json::Mesh {
                name: Some(mesh.name.clone()),
                primitives: vec![json::mesh::Primitive {
                    attributes,
                    indices: Some(indices),
                    material: Some(json::Index::new(mesh.material as u32)),
                    mode: Valid(json::mesh::Mode::Triangles),
                    targets: has_targets.then_some(targets),
                    extensions: None,
                    extras: None,
                }],
                weights: has_targets.then(|| default_weights(scene, m)),
                extensions: None,
                extras: if has_targets {
                    raw(&serde_json::json!({ "targetNames": names }))
                } else {
                    None
                },
            });
        }
        Ok(())
    }

    /// A mesh's vertex attributes: positions, normals, tangents where it has them, texture
    /// coordinates where its material has a texture, and its skin's joints and weights.
    fn vertex_attributes(
        &mut self,
        scene: &Scene,
        mesh: &crate::scene::Mesh,
    ) -> Result<Attributes, WriteError> {
        use json::mesh::Semantic;
        let s = &mesh.surface;
        let what = |part: &str| format!("mesh {} {part}", mesh.name);
        let mut attributes = BTreeMap::new();
        attributes.insert(
            Valid(Semantic::Positions),
            self.vec3s(&s.positions, true, &what("POSITION"))?,
        );
        attributes.insert(
            Valid(Semantic::Normals),
            self.normals(&s.normals, true, &what("NORMAL"))?,
        );
        if !mesh.tangents.is_empty() {
            let flat: Vec<f32> = mesh.tangents.iter().flat_map(|t| t.to_array()).collect();
            let tangents = self.accessor(
                Data::F32(&flat),
                json::accessor::Type::Vec4,
                Some(json::buffer::Target::ArrayBuffer),
                false,
                &what("TANGENT"),
            )?;
            attributes.insert(Valid(Semantic::Tangents), tangents);
        }
        // Texture coordinates only where a texture reads them (unused data is flagged).
        if scene.materials[mesh.material].texture.is_some() {
            let uvs: Vec<f32> = s.uvs.iter().flat_map(|t| t.to_array()).collect();
            // Normalized u16 where every coordinate lies in [0, 1] (1/65535 of the
            // texture, under a texel of the largest image), half the bytes of f32.
            let data = if uvs.iter().all(|u| (0.0..=1.0).contains(u)) {
                Data::U16Normalized(&uvs)
            } else {
                Data::F32(&uvs)
            };
            let uv = self.accessor(
                data,
                json::accessor::Type::Vec2,
                Some(json::buffer::Target::ArrayBuffer),
                false,
                &what("TEXCOORD_0"),
            )?;
            attributes.insert(Valid(Semantic::TexCoords(0)), uv);
        }
        if !mesh.skinning.is_empty() {
            self.write_skinning(mesh, &mut attributes)?;
        }
        Ok(attributes)
    }

    /// A mesh's triangles, as u16 where every vertex index fits (half the bytes).
    fn triangle_indices(
        &mut self,
        mesh: &crate::scene::Mesh,
    ) -> Result<json::Index<json::Accessor>, WriteError> {
        let s = &mesh.surface;
        let what = format!("mesh {} indices", mesh.name);
        let element = Some(json::buffer::Target::ElementArrayBuffer);
        let scalar = json::accessor::Type::Scalar;
        if s.positions.len() <= u16::MAX as usize {
            let short: Vec<u16> = s.indices.iter().map(|&i| i as u16).collect();
            self.accessor(Data::U16(&short), scalar, element, false, &what)
        } else {
            self.accessor(Data::U32(&s.indices), scalar, element, false, &what)
        }
    }

    /// A mesh's morph targets: sparse where few vertices move, dense otherwise.
    fn morph_targets(
        &mut self,
        mesh: &crate::scene::Mesh,
    ) -> Result<Vec<json::mesh::MorphTarget>, WriteError> {
        let what = |part: &str| format!("mesh {} {part}", mesh.name);
        let mut targets = Vec::new();
        for t in &mesh.targets {
            let rows = sparse_rows(&t.position_deltas, &t.normal_deltas);
            let (positions, normals) = match rows {
                // Zero normal deltas (the target that shows a leaf's season stage) as zero
                // positions, bounds and all (allowed on normal deltas): one accessor,
                // shared with the stage's collapsed base.
                None if t.normal_deltas.iter().all(|n| *n == Vec3::ZERO) => (
                    self.vec3s(&t.position_deltas, true, &what(&t.name))?,
                    self.vec3s(&t.normal_deltas, true, &what(&t.name))?,
                ),
                Some(rows) => (
                    self.sparse_vec3s(&t.position_deltas, &rows, true)?,
                    self.sparse_vec3s(&t.normal_deltas, &rows, false)?,
                ),
                None => (
                    self.vec3s(&t.position_deltas, true, &what(&t.name))?,
                    self.normals(&t.normal_deltas, false, &what(&t.name))?,
                ),
            };
            targets.push(json::mesh::MorphTarget {
                positions: Some(positions),
                normals: Some(normals),
                tangents: None,
            });
        }
        Ok(targets)
    }

    fn write_nodes(&mut self, scene: &Scene) -> Result<(), WriteError> {
        let mesh_weights: Vec<Vec<f32>> = (0..scene.meshes.len())
            .map(|m| default_weights(scene, m))
            .collect();
        for n in &scene.nodes {
            if !(n.translation.is_finite() && n.rotation.is_finite() && n.scale.is_finite()) {
                return Err(WriteError::NotFinite(format!("node {}", n.name)));
            }
            self.root.push(json::Node {
                name: Some(n.name.clone()),
                mesh: n.mesh.map(|m| json::Index::new(m as u32)),
                children: (!n.children.is_empty()).then(|| {
                    n.children
                        .iter()
                        .map(|&c| json::Index::new(c as u32))
                        .collect()
                }),
                translation: (n.translation != Vec3::ZERO).then(|| n.translation.to_array()),
                rotation: (n.rotation != Quat::IDENTITY)
                    .then(|| json::scene::UnitQuaternion(n.rotation.to_array())),
                scale: (n.scale != Vec3::ONE).then(|| n.scale.to_array()),
                // The mesh's default weights already say this unless the node differs.
                weights: n
                    .mesh
                    .filter(|&m| {
                        !n.weights.is_empty()
                            && !scene.meshes[m].targets.is_empty()
                            && n.weights != mesh_weights[m]
                    })
                    .map(|_| n.weights.clone()),
                extras: n.extras.as_ref().and_then(raw),
                skin: n.skin.map(|k| json::Index::new(k as u32)),
                ..Default::default()
            });
        }
        Ok(())
    }

    /// JOINTS_0 (unsigned bytes where every joint index fits, else shorts) and WEIGHTS_0
    /// (normalized bytes where every weight is 0 or 1, exact as 0/255 and 255/255 — a rigid
    /// part's vertices ride on one joint —, else floats; each vertex's summing to 1).
    fn write_skinning(
        &mut self,
        mesh: &crate::scene::Mesh,
        attributes: &mut Attributes,
    ) -> Result<(), WriteError> {
        use json::mesh::Semantic;
        let what = |part: &str| format!("mesh {} {part}", mesh.name);
        if mesh.skinning.len() != mesh.surface.positions.len() {
            return Err(WriteError::Inconsistent(what(
                "skinning: one entry per vertex",
            )));
        }
        let joints: Vec<u16> = mesh.skinning.iter().flat_map(|s| s.joints).collect();
        let weights: Vec<f32> = mesh.skinning.iter().flat_map(|s| s.weights).collect();
        let array = Some(json::buffer::Target::ArrayBuffer);
        let vec4 = json::accessor::Type::Vec4;
        let small: Option<Vec<u8>> = joints.iter().map(|&j| u8::try_from(j).ok()).collect();
        let j = match &small {
            Some(bytes) => Data::U8 {
                values: bytes,
                normalized: false,
            },
            None => Data::U16(&joints),
        };
        let j = self.accessor(j, vec4, array, false, &what("JOINTS_0"))?;
        let rigid: Option<Vec<u8>> = weights
            .iter()
            .map(|&w| match w {
                0.0 => Some(0),
                1.0 => Some(255),
                _ => None,
            })
            .collect();
        let w = match &rigid {
            Some(bytes) => Data::U8 {
                values: bytes,
                normalized: true,
            },
            None => Data::F32(&weights),
        };
        let w = self.accessor(w, vec4, array, false, &what("WEIGHTS_0"))?;
        attributes.insert(Valid(Semantic::Joints(0)), j);
        attributes.insert(Valid(Semantic::Weights(0)), w);
        Ok(())
    }

    /// Skins: joint nodes and inverse bind matrices (MAT4 floats, column-major).
    fn write_skins(&mut self, scene: &Scene) -> Result<(), WriteError> {
        for skin in &scene.skins {
            let what = format!("skin {}", skin.name);
            if skin.joints.len() != skin.inverse_bind.len()
                || skin.joints.iter().any(|&j| j >= scene.nodes.len())
            {
                return Err(WriteError::Inconsistent(format!(
                    "{what}: one inverse bind matrix per joint, joints among the nodes"
                )));
            }
            let flat: Vec<f32> = skin
                .inverse_bind
                .iter()
                .flat_map(|m| m.to_cols_array())
                .collect();
            let ibm = self.accessor(
                Data::F32(&flat),
                json::accessor::Type::Mat4,
                None,
                false,
                &what,
            )?;
            self.root.push(json::Skin {
                inverse_bind_matrices: Some(ibm),
                joints: skin
                    .joints
                    .iter()
                    .map(|&j| json::Index::new(j as u32))
                    .collect(),
                name: Some(skin.name.clone()),
                skeleton: None,
                extensions: None,
                extras: None,
            });
        }
        Ok(())
    }

    fn write_animations(&mut self, scene: &Scene) -> Result<(), WriteError> {
        use json::accessor::Type;
        use json::animation::{Channel, Sampler, Target};
        for clip in &scene.clips {
            if clip.tracks.is_empty() {
                return Err(WriteError::Inconsistent(format!(
                    "clip {} has no tracks (a glTF animation needs at least one channel)",
                    clip.name
                )));
            }
            let mut channels = Vec::new();
            let mut samplers = Vec::new();
            for track in &clip.tracks {
                check_key_counts(&clip.name, track)?;
                let node = scene
                    .node_index(&track.target)
                    .expect("checked by check_tracks");
                let what = format!("clip {} track {}", clip.name, track.target);
                if track.times.windows(2).any(|w| w[1] <= w[0])
                    || track.times.first().is_some_and(|&t| t < 0.0)
                {
                    return Err(WriteError::Inconsistent(format!(
                        "{what}: times must be ≥ 0 and increasing"
                    )));
                }
                let input =
                    self.accessor(Data::F32(&track.times), Type::Scalar, None, true, &what)?;
                self.quaternion_bits = if scene.skins.iter().any(|s| s.joints.contains(&node)) {
                    compress::JOINT_QUATERNION_BITS
                } else {
                    compress::QUATERNION_BITS
                };
                let (path, output) = self.track_output(&track.values, &what)?;
                let interpolation = match track.interpolation {
                    Interpolation::Linear => json::animation::Interpolation::Linear,
                    Interpolation::Step => json::animation::Interpolation::Step,
                };
                // Channels with the same keys share one sampler (the accessors are already
                // shared): a fall clip holds a hundred organs' bloom weights with a few.
                let same = |s: &Sampler| {
                    s.input == input
                        && s.output == output
                        && s.interpolation == Valid(interpolation)
                };
                let sampler = match samplers.iter().position(same) {
                    Some(k) => k,
                    None => {
                        samplers.push(Sampler {
                            input,
                            interpolation: Valid(interpolation),
                            output,
                            extensions: None,
                            extras: None,
                        });
                        samplers.len() - 1
                    }
                };
                channels.push(Channel {
                    sampler: json::Index::new(sampler as u32),
                    target: Target {
                        node: json::Index::new(node as u32),
                        path: Valid(path),
                        extensions: None,
                        extras: None,
                    },
                    extensions: None,
                    extras: None,
                });
            }
            self.root.push(json::Animation {
                name: Some(clip.name.clone()),
                channels,
                samplers,
                extensions: None,
                extras: None,
            });
        }
        Ok(())
    }
}

impl Writer {
    /// A track's output accessor and target property: translations, scales and weights as
    /// f32 (core glTF requires floats for the first two), rotations as normalized i16.
    fn track_output(
        &mut self,
        values: &TrackValues,
        what: &str,
    ) -> Result<(json::animation::Property, json::Index<json::Accessor>), WriteError> {
        use json::accessor::Type;
        use json::animation::Property;
        let vec3s = |v: &[Vec3]| -> Vec<f32> { v.iter().flat_map(|x| x.to_array()).collect() };
        Ok(match values {
            TrackValues::Translation(v) => (
                Property::Translation,
                self.accessor(Data::F32(&vec3s(v)), Type::Vec3, None, false, what)?,
            ),
            TrackValues::Scale(v) => (
                Property::Scale,
                self.accessor(Data::F32(&vec3s(v)), Type::Vec3, None, false, what)?,
            ),
            TrackValues::Rotation(v) => {
                let flat: Vec<f32> = v
                    .iter()
                    .flat_map(|q| unit_i16_quaternion(q.normalize().to_array()))
                    .collect();
                (
                    Property::Rotation,
                    self.accessor(Data::I16Normalized(&flat), Type::Vec4, None, false, what)?,
                )
            }
            TrackValues::Weights { values, .. } => (
                Property::MorphTargetWeights,
                self.accessor(Data::F32(values), Type::Scalar, None, false, what)?,
            ),
        })
    }
}

/// Drops properties that only restate glTF's defaults (LINEAR interpolation, OPAQUE alpha,
/// black emission, texture coordinate set 0, normal scale 1): every reader assumes them, and
/// a plant with 100 animation channels saves a few KB of JSON.
fn omit_defaults(root: &mut serde_json::Value) {
    use serde_json::json;
    // `get_mut`, not indexing: indexing a missing key would insert a null.
    fn drop_if(object: Option<&mut serde_json::Value>, key: &str, default: &serde_json::Value) {
        if let Some(map) = object.and_then(|o| o.as_object_mut()) {
            if map.get(key) == Some(default) {
                map.remove(key);
            }
        }
    }
    let (linear, opaque) = (json!("LINEAR"), json!("OPAQUE"));
    let (black, zero, one) = (json!([0.0, 0.0, 0.0]), json!(0), json!(1.0));
    if let Some(animations) = root.get_mut("animations").and_then(|a| a.as_array_mut()) {
        for animation in animations {
            if let Some(samplers) = animation.get_mut("samplers").and_then(|s| s.as_array_mut()) {
                for sampler in samplers {
                    drop_if(Some(sampler), "interpolation", &linear);
                }
            }
        }
    }
    if let Some(materials) = root.get_mut("materials").and_then(|m| m.as_array_mut()) {
        for material in materials {
            drop_if(Some(material), "alphaMode", &opaque);
            drop_if(Some(material), "emissiveFactor", &black);
            let colour = material
                .get_mut("pbrMetallicRoughness")
                .and_then(|p| p.get_mut("baseColorTexture"));
            drop_if(colour, "texCoord", &zero);
            drop_if(material.get_mut("normalTexture"), "texCoord", &zero);
            drop_if(material.get_mut("normalTexture"), "scale", &one);
        }
    }
}

/// Writes every number that holds an f32 (all the writer's floats: gltf-json widens them to
/// f64, printed as `0.007000000216066837`) as the shortest decimal that reads back as that same
/// f32 (`0.007`). Every reader stores these values as f32, or as a double that rounds to it, so
/// nothing changes but the length: a tenth of a plant's JSON (node transforms, material
/// factors, accessor bounds, which the validator still finds equal to the data). Numbers that
/// are not an f32 (integers, f64 extras) are left as they are.
fn shortest_f32_numbers(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().expect("an f64 number");
            let single = x as f32;
            if single as f64 == x && single.is_finite() {
                // Rust prints an f32 as the shortest decimal that parses back to it.
                let shortest: f64 = single.to_string().parse().expect("a printed f32 parses");
                if let Some(n) = serde_json::Number::from_f64(shortest) {
                    *value = serde_json::Value::Number(n);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(shortest_f32_numbers),
        serde_json::Value::Object(map) => map.values_mut().for_each(shortest_f32_numbers),
        _ => {}
    }
}

/// Bytes of a component type given by its GL enum.
/// Where each pooled blob's bytes are read, as (blob, byte offset in it): the longest blob
/// holding them at a whole element (`element` bytes), the first written of equal ones, at the
/// first such element; a blob held by none reads its own bytes, (itself, 0). The longest
/// holder holds itself, so one level of homes places every blob. Candidates are found by
/// their first element: each element of each blob is looked up once.
fn pool_homes(
    blobs: &[(json::Index<json::Accessor>, Vec<u8>)],
    element: usize,
) -> Vec<(usize, usize)> {
    let mut by_first: HashMap<&[u8], Vec<usize>> = HashMap::new();
    for (k, (_, bytes)) in blobs.iter().enumerate() {
        if bytes.len() >= element {
            by_first.entry(&bytes[..element]).or_default().push(k);
        }
    }
    let mut homes: Vec<(usize, usize)> = (0..blobs.len()).map(|k| (k, 0)).collect();
    // Holders in the order they were written, each element ascending: the first match found
    // for a (holder length) is the earliest holder at its first element.
    for (o, (_, holder)) in blobs.iter().enumerate() {
        for at in (0..holder.len()).step_by(element) {
            let Some(candidates) = by_first.get(&holder[at..(at + element).min(holder.len())])
            else {
                continue;
            };
            for &k in candidates {
                let bytes = &blobs[k].1;
                let (best, _) = homes[k];
                let longer = holder.len() > blobs[best].1.len()
                    || (holder.len() == blobs[best].1.len() && o < best);
                if longer && holder[at..].starts_with(bytes) {
                    homes[k] = (o, at);
                }
            }
        }
    }
    homes
}

fn component_size(gl: u32) -> usize {
    match gl {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    }
}

/// Rounds a value in [−1, 1] to a normalized i8 (glTF: f = max(c / 127, −1)).
fn quantise_i8(x: f32) -> i8 {
    (x.clamp(-1.0, 1.0) * 127.0).round() as i8
}

/// Rounds a value in [−1, 1] to a normalized i16 (glTF: f = max(c / 32767, −1)).
fn quantise_i16(x: f32) -> i16 {
    (x.clamp(-1.0, 1.0) * 32767.0).round() as i16
}

/// A rotation as a client reads it back from the file when a track holds `r` (as f32, normalised,
/// as `Track` values are): the normalized i16 components the writer rounds it to
/// ([`unit_i16_quaternion`], on the same f32 value), normalised (what a client's slerp works
/// on). The writer's search for the unit-closest rounding is no projection (rounding its own
/// output again can step one unit away, 3·10⁻⁵ rad: a tenth of a millimetre on a petal metres
/// from a swaying joint), so a baked frame keeps `r` for the file and this for itself.
pub fn as_written(r: glam::DQuat) -> glam::DQuat {
    let [x, y, z, w] =
        unit_i16_quaternion(r.as_quat().normalize().normalize().to_array()).map(f64::from);
    glam::DQuat::from_xyzw(x, y, z, w).normalize()
}

/// Rounds a value in [0, 1] to a normalized u16 (glTF: f = c / 65535).
fn quantise_u16(x: f32) -> u16 {
    (x.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// A unit quaternion whose normalized-i16 rounding is as close to unit length as ±1 step per
/// component can make it (plain rounding can miss by 3·10⁻⁵; clients and tests expect unit
/// rotations to 10⁻⁵), returned as the f32 values that round to exactly those integers.
fn unit_i16_quaternion(q: [f32; 4]) -> [f32; 4] {
    let rounded = q.map(quantise_i16);
    // Each component's three candidates (−1, 0, +1 step) and their squares, computed once:
    // the 81 combinations then cost four additions and a square root each.
    let options: [[i32; 3]; 4] =
        rounded.map(|r| [-1, 0, 1].map(|d| (r as i32 + d).clamp(-32767, 32767)));
    let squares = options.map(|o| o.map(|v| (v as f64 / 32767.0).powi(2)));
    // Combination n nudges component k by the k-th base-3 digit of n. Every length is summed
    // in component order (((x² + y²) + z²) + w², the partial sums shared), all 81 errors worked
    // out side by side, then the first least taken, [1; 4] (no nudge) on a tie.
    let mut errors = [0.0f64; 81];
    for (n, error) in errors.iter_mut().enumerate() {
        let [a, b, c, d] = [n % 3, n / 3 % 3, n / 9 % 3, n / 27];
        let sum = ((squares[0][a] + squares[1][b]) + squares[2][c]) + squares[3][d];
        *error = (sum.sqrt() - 1.0).abs();
    }
    let (mut best, mut best_error) = (40, errors[40]);
    for (n, &error) in errors.iter().enumerate() {
        if error < best_error {
            (best, best_error) = (n, error);
        }
    }
    let digits = [best % 3, best / 3 % 3, best / 9 % 3, best / 27];
    [0, 1, 2, 3].map(|k| options[k][digits[k]] as f32 / 32767.0)
}

/// A track has keys, and one value (or one group of weights) per key.
fn check_key_counts(clip: &str, track: &crate::animation::Track) -> Result<(), WriteError> {
    let keys = track.times.len();
    let values = match &track.values {
        TrackValues::Translation(v) | TrackValues::Scale(v) => v.len(),
        TrackValues::Rotation(v) => v.len(),
        TrackValues::Weights { per_key, values } => values.len() / (*per_key).max(1),
    };
    if keys == 0 || values != keys {
        return Err(WriteError::Inconsistent(format!(
            "clip {clip} track {}: {keys} key times for {values} values",
            track.target
        )));
    }
    Ok(())
}

/// Per-component (min, max) of key-major values with `width` components each.
/// The glTF material extensions that carry `optics`, by name, each only where it differs from
/// what a client assumes without it. Thin-walled transmission is KHR_materials_transmission
/// without KHR_materials_volume (glTF: no volume = thin walls), the one transmission model that
/// three.js, Blender and Babylon all read today (KHR_materials_diffuse_transmission, the better
/// model for scattering tissue, is read by none of them yet).
fn material_extensions(o: &SurfaceOptics) -> serde_json::Map<String, serde_json::Value> {
    use serde_json::json;
    let mut ext = serde_json::Map::new();
    if o.transmission > 0.0 {
        ext.insert(
            "KHR_materials_transmission".into(),
            json!({ "transmissionFactor": o.transmission }),
        );
    }
    if o.ior != 1.5 {
        ext.insert("KHR_materials_ior".into(), json!({ "ior": o.ior }));
    }
    if o.specular != 1.0 {
        ext.insert(
            "KHR_materials_specular".into(),
            json!({ "specularFactor": o.specular }),
        );
    }
    if let Some((colour, roughness)) = o.sheen {
        ext.insert(
            "KHR_materials_sheen".into(),
            json!({ "sheenColorFactor": colour, "sheenRoughnessFactor": roughness }),
        );
    }
    if let Some((strength, roughness)) = o.clearcoat {
        ext.insert(
            "KHR_materials_clearcoat".into(),
            json!({ "clearcoatFactor": strength, "clearcoatRoughnessFactor": roughness }),
        );
    }
    ext
}

fn component_bounds(values: &[f64], width: usize) -> (Option<json::Value>, Option<json::Value>) {
    let mut min = vec![f64::INFINITY; width];
    let mut max = vec![f64::NEG_INFINITY; width];
    for chunk in values.chunks_exact(width) {
        for (k, &x) in chunk.iter().enumerate() {
            min[k] = min[k].min(x);
            max[k] = max[k].max(x);
        }
    }
    let as_json = |v: Vec<f64>| {
        Some(json::Value::from(
            v.into_iter().map(|x| x as f32).collect::<Vec<f32>>(),
        ))
    };
    (as_json(min), as_json(max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::{Clip, Interpolation, Track};
    use crate::geometry::Surface;
    use crate::scene::{Material, Mesh, MorphTarget, Node};

    /// [`unit_i16_quaternion`] as it was first written: each combination's length summed
    /// by an iterator, the best kept as they come.
    fn unit_i16_quaternion_one_by_one(q: [f32; 4]) -> [f32; 4] {
        let rounded = q.map(quantise_i16);
        let options: [[i32; 3]; 4] =
            rounded.map(|r| [-1, 0, 1].map(|d| (r as i32 + d).clamp(-32767, 32767)));
        let squares = options.map(|o| o.map(|v| (v as f64 / 32767.0).powi(2)));
        let length_error = |d: [usize; 4]| {
            let sum: f64 = (0..4).map(|k| squares[k][d[k]]).sum();
            (sum.sqrt() - 1.0).abs()
        };
        let (mut best, mut best_error) = ([1; 4], length_error([1; 4]));
        for nudge in 0..81 {
            let d = [nudge % 3, nudge / 3 % 3, nudge / 9 % 3, nudge / 27];
            let error = length_error(d);
            if error < best_error {
                (best, best_error) = (d, error);
            }
        }
        [0, 1, 2, 3].map(|k| options[k][best[k]] as f32 / 32767.0)
    }

    /// The side-by-side search picks what the one-by-one search picks, bit for bit, over
    /// random rotations, the axes and the edges of the range (ties included).
    #[test]
    fn the_i16_rounding_search_is_the_one_by_one_search() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let mut quaternions: Vec<[f32; 4]> = vec![
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5, 0.5],
            [0.5, -0.5, 0.5, -0.5],
            [
                std::f32::consts::FRAC_1_SQRT_2,
                0.0,
                0.0,
                std::f32::consts::FRAC_1_SQRT_2,
            ],
        ];
        for _ in 0..200_000 {
            let q = glam::Quat::from_xyzw(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            );
            quaternions.push(q.normalize().to_array());
        }
        for q in quaternions {
            let (fast, slow) = (unit_i16_quaternion(q), unit_i16_quaternion_one_by_one(q));
            assert_eq!(fast.map(f32::to_bits), slow.map(f32::to_bits), "{q:?}");
        }
    }

    /// One triangle with one morph target under a root node, and a clip that moves and morphs.
    fn scene() -> Scene {
        let surface = Surface {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uvs: vec![glam::Vec2::ZERO, glam::Vec2::X, glam::Vec2::Y],
            indices: vec![0, 1, 2],
        };
        let target = MorphTarget {
            name: "open".into(),
            position_deltas: vec![Vec3::ZERO, Vec3::ZERO, Vec3::Z],
            normal_deltas: vec![Vec3::ZERO; 3],
        };
        let node = |name: &str, mesh: Option<usize>, children: Vec<usize>| Node {
            name: name.into(),
            mesh,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            children,
            weights: if mesh.is_some() { vec![0.0] } else { vec![] },
            extras: None,
            skin: None,
        };
        Scene {
            name: "test".into(),
            nodes: vec![node("petal", Some(0), vec![]), node("root", None, vec![0])],
            roots: vec![1],
            meshes: vec![Mesh {
                name: "petal".into(),
                surface,
                targets: vec![target],
                material: 0,
                tangents: vec![],
                skinning: vec![],
            }],
            materials: vec![Material {
                name: "petal".into(),
                base_colour: [1.0; 4],
                texture: None,
                roughness: 0.5,
                double_sided: true,
                normal_texture: None,
                optics: None,
            }],
            textures: vec![],
            skins: vec![],
            clips: vec![Clip {
                name: "bloom".into(),
                tracks: vec![
                    Track {
                        target: "petal".into(),
                        times: vec![0.0, 1.0],
                        values: TrackValues::Weights {
                            per_key: 1,
                            values: vec![0.0, 1.0],
                        },
                        interpolation: Interpolation::Linear,
                    },
                    Track {
                        target: "root".into(),
                        times: vec![0.0, 2.0],
                        values: TrackValues::Translation(vec![Vec3::ZERO, Vec3::X]),
                        interpolation: Interpolation::Linear,
                    },
                ],
            }],
            extras: serde_json::json!({}),
        }
    }

    fn json_of(glb: &[u8]) -> serde_json::Value {
        let length = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + length]).unwrap()
    }

    #[test]
    fn as_written_is_what_a_client_reads_for_a_track_value() {
        // Small rotations (a swaying joint's) and arbitrary ones, each as a track value (f32,
        // normalised, as `Track`s hold them), written and read back from the file.
        let mut seed = 0x5eed_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let rotations: Vec<glam::DQuat> = (0..2000)
            .map(|k| {
                let scale = if k % 2 == 0 { 0.01 } else { 1.0 };
                let axis = glam::DVec3::new(next(), next(), next()).normalize_or(glam::DVec3::Y);
                glam::DQuat::from_axis_angle(axis, next() * scale * std::f64::consts::PI)
            })
            .collect();
        let mut s = scene();
        s.clips[0].tracks.push(Track {
            target: "root".into(),
            times: (0..rotations.len()).map(|k| k as f32).collect(),
            values: TrackValues::Rotation(
                rotations.iter().map(|r| r.as_quat().normalize()).collect(),
            ),
            interpolation: Interpolation::Linear,
        });
        let glb = to_glb(&s).unwrap();
        let asset = crate::gltf_reader::from_bytes(&glb, std::path::Path::new("test.glb")).unwrap();
        let channel = asset
            .clip("bloom")
            .unwrap()
            .channels
            .iter()
            .find(|c| c.path == crate::gltf_reader::Path_::Rotation)
            .unwrap();
        for (k, r) in rotations.iter().enumerate() {
            let v = &channel.values[4 * k..4 * k + 4];
            let read = glam::DQuat::from_xyzw(v[0] as f64, v[1] as f64, v[2] as f64, v[3] as f64)
                .normalize();
            let expected = as_written(*r);
            assert!(
                expected.abs_diff_eq(read, 1e-7),
                "{r:?}: as_written {expected:?}, the file {read:?}"
            );
        }
    }

    #[test]
    fn a_scene_reads_back_as_written_with_aligned_views_and_bounds() {
        let glb = to_glb(&scene()).unwrap();
        assert_eq!(glb.len() % 4, 0);
        let asset = crate::gltf_reader::from_bytes(&glb, std::path::Path::new("test.glb")).unwrap();
        assert_eq!(
            asset.meshes[0].primitives[0].positions,
            [Vec3::ZERO, Vec3::X, Vec3::Y]
        );
        assert_eq!(asset.meshes[0].target_names, ["open"]);
        assert_eq!(asset.clip("bloom").unwrap().duration(), 2.0);
        let json = json_of(&glb);
        for view in json["bufferViews"].as_array().unwrap() {
            assert_eq!(view["byteOffset"].as_u64().unwrap_or(0) % 4, 0, "{view}");
            assert!(view.get("byteStride").is_none());
        }
        let position = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let accessor = &json["accessors"][position];
        assert_eq!(accessor["min"], serde_json::json!([0.0, 0.0, 0.0]));
        assert_eq!(accessor["max"], serde_json::json!([1.0, 1.0, 0.0]));
    }

    #[test]
    fn an_animation_output_that_begins_another_is_read_from_it() {
        // As a floating petal's keys in a fall clip begin its keys in `lifecycle`, which drifts
        // on past them: the file stores them once, inside the longer ones.
        let mut scene = scene();
        let longer = vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        scene.clips.push(Clip {
            name: "longer".into(),
            tracks: vec![Track {
                target: "root".into(),
                times: vec![0.5, 1.5, 3.0],
                values: TrackValues::Translation(longer.clone()),
                interpolation: Interpolation::Linear,
            }],
        });
        let glb = to_glb(&scene).unwrap();
        let json = json_of(&glb);
        let output = |clip: usize, channel: usize| {
            let a = &json["animations"][clip];
            let sampler = a["channels"][channel]["sampler"].as_u64().unwrap() as usize;
            let k = a["samplers"][sampler]["output"].as_u64().unwrap() as usize;
            json["accessors"][k].clone()
        };
        let (short, long) = (output(0, 1), output(1, 0));
        assert_eq!(
            (short["count"].as_u64(), long["count"].as_u64()),
            (Some(2), Some(3))
        );
        assert_eq!(short["bufferView"], long["bufferView"]);
        assert_eq!(short.get("byteOffset"), long.get("byteOffset"));
        let view = &json["bufferViews"][long["bufferView"].as_u64().unwrap() as usize];
        assert_eq!(view["byteLength"], 36, "three translations, stored once");
        let asset = crate::gltf_reader::from_bytes(&glb, std::path::Path::new("test.glb")).unwrap();
        let values = |clip: &str| {
            let c = asset.clip(clip).unwrap();
            let ch = c.channels.iter().find(|c| c.width == 3).unwrap();
            ch.values.clone()
        };
        assert_eq!(values("bloom"), [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        let flat: Vec<f32> = longer.iter().flat_map(|v| v.to_array()).collect();
        assert_eq!(values("longer"), flat);
    }

    #[test]
    fn an_animation_output_inside_another_is_read_from_inside_it() {
        // As a leaf's flutter in a fall clip is its flutter in `lifecycle` after the key that
        // holds it until the fall begins: stored once, read one element in.
        let mut scene = scene();
        let turn = |a: f32| Quat::from_rotation_y(a);
        let flutter = vec![turn(0.1), turn(0.3), turn(0.2)];
        let held = [vec![turn(0.1)], flutter.clone()].concat();
        for (name, times, values) in [
            ("fall", vec![0.0, 0.5, 1.0], flutter.clone()),
            ("life", vec![0.0, 4.0, 4.5, 5.0], held.clone()),
        ] {
            scene.clips.push(Clip {
                name: name.into(),
                tracks: vec![Track {
                    target: "root".into(),
                    times,
                    values: TrackValues::Rotation(values),
                    interpolation: Interpolation::Linear,
                }],
            });
        }
        let glb = to_glb(&scene).unwrap();
        let json = json_of(&glb);
        let output = |clip: usize| {
            let a = &json["animations"][clip];
            let k = a["samplers"][0]["output"].as_u64().unwrap() as usize;
            json["accessors"][k].clone()
        };
        let (fall, life) = (output(1), output(2));
        assert_eq!(fall["bufferView"], life["bufferView"]);
        let offset = |a: &serde_json::Value| a.get("byteOffset").map_or(0, |o| o.as_u64().unwrap());
        assert_eq!(offset(&fall), offset(&life) + 8, "one i16 quaternion in");
        let view = &json["bufferViews"][life["bufferView"].as_u64().unwrap() as usize];
        assert_eq!(view["byteLength"], 32, "four rotations, stored once");
        let asset = crate::gltf_reader::from_bytes(&glb, std::path::Path::new("test.glb")).unwrap();
        let values = |clip: &str| asset.clip(clip).unwrap().channels[0].values.clone();
        let (fall, life) = (values("fall"), values("life"));
        assert_eq!(life[4..], fall[..], "the flutter after the held key");
        for (read, q) in fall.chunks_exact(4).zip(&flutter) {
            let read = Quat::from_array([read[0], read[1], read[2], read[3]]).normalize();
            assert!(read.angle_between(*q) < 2e-4, "{read} for {q}");
        }
    }

    #[test]
    fn floats_are_written_as_their_shortest_f32_decimal_and_read_back_exactly() {
        let mut s = scene();
        s.nodes[1].translation = Vec3::new(0.007, -1.0 / 3.0, 12.5);
        let glb = to_glb(&s).unwrap();
        let length = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(&glb[20..20 + length]).unwrap();
        assert!(text.contains("[0.007,-0.33333334,12.5]"), "{text}");
        assert!(!text.contains("0.007000000"), "{text}");
        let asset = crate::gltf_reader::from_bytes(&glb, std::path::Path::new("test.glb")).unwrap();
        let root = asset.nodes.iter().find(|n| n.name == "root").unwrap();
        assert_eq!(root.translation, s.nodes[1].translation);
    }

    #[test]
    fn textures_with_identical_bytes_share_one_image() {
        let mut s = scene();
        let image = image::RgbImage::from_pixel(4, 4, image::Rgb([200, 10, 10]));
        for name in ["petal.0", "petal.1"] {
            s.textures.push(texture::Texture {
                name: name.into(),
                image: image.clone(),
            });
        }
        let json = json_of(&to_glb(&s).unwrap());
        assert_eq!(json["images"].as_array().unwrap().len(), 1);
        assert_eq!(json["textures"].as_array().unwrap().len(), 2);
        assert_eq!(json["textures"][1]["source"], 0);
    }

    #[test]
    fn the_same_scene_gives_the_same_bytes() {
        assert_eq!(to_glb(&scene()).unwrap(), to_glb(&scene()).unwrap());
    }

    #[test]
    fn scenes_that_would_give_invalid_files_are_refused() {
        let refuse = |change: &dyn Fn(&mut Scene), fragment: &str| {
            let mut s = scene();
            change(&mut s);
            let err = to_glb(&s).expect_err(fragment).to_string();
            assert!(err.contains(fragment), "{fragment:?} not in {err}");
        };
        refuse(&|s| s.clips[0].tracks.clear(), "has no tracks");
        refuse(
            &|s| s.clips[0].tracks[1].times = vec![0.0, 0.0],
            "increasing",
        );
        refuse(
            &|s| s.clips[0].tracks[1].times = vec![0.0],
            "1 key times for 2 values",
        );
        refuse(
            &|s| s.clips[0].tracks[1].target = "nobody".into(),
            "no node named nobody",
        );
        refuse(
            &|s| s.meshes[0].surface.positions[1] = Vec3::splat(f32::NAN),
            "not finite",
        );
        refuse(
            &|s| {
                s.clips[0].tracks[0].values = TrackValues::Weights {
                    per_key: 2,
                    values: vec![0.0; 4],
                }
            },
            "targets, track 2",
        );
    }
}
