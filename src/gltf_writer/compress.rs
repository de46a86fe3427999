//! `--compress` for the writer: EXT_meshopt_compression on the data views and EXT_texture_webp
//! on the WebP images, applied to the finished glTF JSON and buffer.
//!
//! Every index view is stored in meshopt's TRIANGLES mode (its triangles reordered for the
//! vertex cache first, which that codec compresses best), every vertex and animation view in
//! ATTRIBUTES mode (vertex codec version 0, the one EXT_meshopt_compression defines), rotations
//! through the QUATERNION filter and translations/scales through the EXPONENTIAL filter, which
//! round them to [`QUATERNION_BITS`] (a skin joint's, [`JOINT_QUATERNION_BITS`]) and
//! [`EXPONENT_MANTISSA_BITS`] so that the codec finds
//! repeated bytes; normals (quantised to bytes by the writer, KHR_mesh_quantization) through
//! the OCTAHEDRAL filter. The uncompressed layout stays as a fallback buffer without data (so the
//! extension is required), images stay as they are in the GLB's buffer. Views that carry
//! accessor bounds are filtered only where the writer stored the values the filter gives back
//! (vertex positions, [`exponential_fixed_point`]), so the bounds stay exact; key times are not
//! filtered.

use super::WriteError;
use serde_json::{json, Value};

/// What a bufferView holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ViewRole {
    /// Encoded image bytes: stored as they are.
    Image,
    /// Triangle indices of `index_bytes` each.
    Indices { index_bytes: usize },
    /// Elements of `stride` bytes (vertex attributes, animation keys).
    Attributes { stride: usize, filter: Filter },
}

/// A meshopt filter applied before the codec.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    None,
    /// Unit quaternions as normalized i16×4, `bits` per component.
    Quaternion {
        bits: i32,
    },
    /// f32×3 with a shared exponent per vector and `bits` of mantissa.
    Exponential {
        bits: i32,
    },
    /// Unit vectors as normalized i8×4 (x, y, z, padding).
    Octahedral,
}

/// Bits per quaternion component through the QUATERNION filter: a rotation error below
/// 1/2¹¹ per component, ~0.03° (gltfpack's default for rotations is 12 too).
pub const QUATERNION_BITS: i32 = 12;
/// The same for a skin joint's rotations (the stem's), kept in a view of their own: all 16 of
/// the writer's normalized i16, so the filter loses nothing. Each joint carries every part
/// above it: at 12 bits, through five joints, a petal held on the ground metres from its
/// swaying flower moved by 4.6 mm (the tulip) against the 1 mm the compressed file is held to.
pub const JOINT_QUATERNION_BITS: i32 = 16;
/// Mantissa bits of translations and scales through the EXPONENTIAL filter: relative to the
/// largest component of each vector, an error below 2⁻¹⁹: 0.07 mm for a petal blown 35 m
/// (the lotus in a strong wind), where 16 bits would already err by 1.1 mm.
pub const EXPONENT_MANTISSA_BITS: i32 = 20;
/// Mantissa bits of vertex positions and their morph deltas through the EXPONENTIAL filter:
/// an error below 2⁻¹⁵ of each vector's largest component, 12 µm for the tallest stem vertex
/// (0.4 m from its node), under 2 µm on a petal or organ (within 5 cm of its node) — far inside
/// the 1 mm the compressed file is held to, and under a texel of any texture.
pub const POSITION_MANTISSA_BITS: i32 = 16;

/// `values` (x, y, z, …) as the EXPONENTIAL filter with `bits` of mantissa gives them back, and
/// unchanged by it once more: the writer stores these, so the accessor's min/max are those of the
/// very values a client decodes. None if a few rounds do not settle (the data then goes
/// unfiltered).
pub fn exponential_fixed_point(values: &[f32], bits: i32) -> Option<Vec<f32>> {
    let mut current: Vec<[f32; 3]> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    for _ in 0..4 {
        let mut encoded =
            meshopt::encode_filter_exp(&current, bits, meshopt::EncodeExpMode::SharedVector);
        meshopt::decode_filter_exp(&mut encoded);
        let decoded: Vec<[f32; 3]> = encoded.iter().map(|v| v.map(f32::from_bits)).collect();
        if decoded == current {
            return Some(current.into_iter().flatten().collect());
        }
        current = decoded;
    }
    None
}

impl Filter {
    /// The filter of an animation view of `width` components of GL type `component`
    /// (rotations at `quaternion_bits`).
    pub fn for_animation(component: u32, width: usize, quaternion_bits: i32) -> Filter {
        match (component, width) {
            (5122, 4) => Filter::Quaternion {
                bits: quaternion_bits,
            },
            (5126, 3) => Filter::Exponential {
                bits: EXPONENT_MANTISSA_BITS,
            },
            _ => Filter::None,
        }
    }
}

/// Points textures whose image is WebP at it through EXT_texture_webp (no fallback image:
/// core glTF does not know WebP). Returns the extensions now used.
pub fn webp_textures(root: &mut Value) -> Vec<&'static str> {
    let webp: Vec<bool> = root["images"].as_array().map_or_else(Vec::new, |images| {
        images
            .iter()
            .map(|i| i["mimeType"] == "image/webp")
            .collect()
    });
    let mut used = false;
    if let Some(textures) = root.get_mut("textures").and_then(Value::as_array_mut) {
        for texture in textures {
            let Some(source) = texture["source"].as_u64() else {
                continue;
            };
            if webp.get(source as usize) == Some(&true) {
                let texture = texture.as_object_mut().expect("texture is an object");
                texture.remove("source");
                texture.insert(
                    "extensions".into(),
                    json!({ "EXT_texture_webp": { "source": source } }),
                );
                used = true;
            }
        }
    }
    if used {
        vec!["EXT_texture_webp"]
    } else {
        Vec::new()
    }
}

/// Compresses every index and attribute view of `bin` (laid out as `root` says, one role per
/// view) into a new buffer, and rewrites the views and buffers of `root` to match.
pub fn meshopt(root: &mut Value, bin: &[u8], roles: &[ViewRole]) -> Result<Vec<u8>, WriteError> {
    let views = root["bufferViews"]
        .as_array_mut()
        .ok_or_else(|| WriteError::Inconsistent("no bufferViews".into()))?;
    if views.len() != roles.len() {
        return Err(WriteError::Inconsistent(format!(
            "{} views, {} roles",
            views.len(),
            roles.len()
        )));
    }
    let (mut out, mut fallback_length) = (Vec::new(), 0usize);
    for (view, role) in views.iter_mut().zip(roles) {
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
        let length = view["byteLength"].as_u64().unwrap_or(0) as usize;
        let data = &bin[offset..offset + length];
        pad4(&mut out);
        let (encoded, extension) = match *role {
            ViewRole::Image => {
                view["byteOffset"] = out.len().into();
                out.extend_from_slice(data);
                continue;
            }
            ViewRole::Indices { index_bytes } => {
                let indices: Vec<u32> = match index_bytes {
                    2 => data
                        .chunks_exact(2)
                        .map(|c| u16::from_le_bytes([c[0], c[1]]) as u32)
                        .collect(),
                    _ => data
                        .chunks_exact(4)
                        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                        .collect(),
                };
                let vertices = indices.iter().max().map_or(0, |&m| m as usize + 1);
                // Triangles in vertex-cache order: the TRIANGLES codec then finds the edges it
                // predicts (a quarter fewer bytes of indices). Only the order of the triangles
                // changes, not a vertex nor a winding, so the drawn surface is the same.
                let indices = meshopt::optimize_vertex_cache(&indices, vertices);
                let encoded = meshopt::encode_index_buffer(&indices, vertices)
                    .map_err(|e| WriteError::Compress(format!("meshopt indices: {e}")))?;
                let ext = json!({ "byteStride": index_bytes, "count": indices.len(), "mode": "TRIANGLES" });
                (encoded, ext)
            }
            ViewRole::Attributes { stride, filter } => {
                let filtered = apply_filter(data, filter);
                let encoded = encode_vertices(&filtered, stride)?;
                let mut ext =
                    json!({ "byteStride": stride, "count": length / stride, "mode": "ATTRIBUTES" });
                match filter {
                    Filter::None => {}
                    Filter::Quaternion { .. } => ext["filter"] = "QUATERNION".into(),
                    Filter::Exponential { .. } => ext["filter"] = "EXPONENTIAL".into(),
                    Filter::Octahedral => ext["filter"] = "OCTAHEDRAL".into(),
                }
                (encoded, ext)
            }
        };
        let mut ext = extension;
        ext["buffer"] = 0.into();
        ext["byteOffset"] = out.len().into();
        ext["byteLength"] = encoded.len().into();
        out.extend_from_slice(&encoded);
        fallback_length = fallback_length.div_ceil(4) * 4;
        view["buffer"] = 1.into();
        view["byteOffset"] = fallback_length.into();
        fallback_length += length;
        view["extensions"] = json!({ "EXT_meshopt_compression": ext });
    }
    pad4(&mut out);
    root["buffers"] = json!([
        { "byteLength": out.len() },
        { "byteLength": fallback_length, "extensions": { "EXT_meshopt_compression": { "fallback": true } } }
    ]);
    Ok(out)
}

fn pad4(bytes: &mut Vec<u8>) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
}

/// The view's data as the filter stores it (what the decoder's filter turns back).
fn apply_filter(data: &[u8], filter: Filter) -> Vec<u8> {
    match filter {
        Filter::None => data.to_vec(),
        Filter::Quaternion { bits } => {
            let quats: Vec<[f32; 4]> = data
                .chunks_exact(8)
                .map(|c| {
                    [0, 1, 2, 3].map(|k| {
                        let v = i16::from_le_bytes([c[2 * k], c[2 * k + 1]]);
                        (v as f32 / 32767.0).max(-1.0)
                    })
                })
                .collect();
            meshopt::encode_filter_quat(&quats, bits)
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect()
        }
        Filter::Octahedral => {
            let normals: Vec<[f32; 4]> = data
                .chunks_exact(4)
                .map(|c| {
                    let [x, y, z] = [0, 1, 2].map(|k| (c[k] as i8 as f32 / 127.0).max(-1.0));
                    let length = (x * x + y * y + z * z).sqrt().max(1e-6);
                    [x / length, y / length, z / length, 0.0]
                })
                .collect();
            meshopt::encode_filter_oct::<i8>(&normals, 8)
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect()
        }
        Filter::Exponential { bits } => {
            let vectors: Vec<[f32; 3]> = data
                .chunks_exact(12)
                .map(|c| {
                    [0, 1, 2].map(|k| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap()))
                })
                .collect();
            meshopt::encode_filter_exp(&vectors, bits, meshopt::EncodeExpMode::SharedVector)
                .iter()
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect()
        }
    }
}

/// meshopt's vertex codec, version 0 (EXT_meshopt_compression's), over `stride`-byte elements.
fn encode_vertices(data: &[u8], stride: usize) -> Result<Vec<u8>, WriteError> {
    let count = data.len() / stride;
    // SAFETY: the bound and the encoder read `count * stride` bytes of `data` and write at most
    // the bound into `out`, as meshoptimizer documents; version 0 is passed explicitly, so the
    // encoder's global default version is not read.
    unsafe {
        let bound = meshopt::ffi::meshopt_encodeVertexBufferBound(count, stride);
        let mut out = vec![0u8; bound];
        let written = meshopt::ffi::meshopt_encodeVertexBufferLevel(
            out.as_mut_ptr(),
            out.len(),
            data.as_ptr().cast(),
            count,
            stride,
            2,
            0,
        );
        if written == 0 {
            return Err(WriteError::Compress(format!(
                "meshopt: cannot encode {count} elements of {stride} bytes"
            )));
        }
        out.truncate(written);
        Ok(out)
    }
}
