//! florigen grows flowers from morphology tables into animated, self-contained glTF assets,
//! after Jiao, Yang & Yang 2018, "Physically-based dynamic algorithms for time-varying of
//! flowers and leaves".
//!
//! The pipeline, one module a stage, data flowing one way:
//! [`species`] (table) → [`geometry`] (Bezier petals and leaves, stem) → [`animation`]
//! (bloom) → [`scene`] (nodes, meshes, clips, with [`texture`]s) → [`gltf_writer`] (the only
//! module that knows glTF). [`build`] drives it; the `florigen` binary is a thin CLI over it.

pub mod animation;
pub mod build;
pub mod geometry;
pub mod gltf_writer;
pub mod scene;
pub mod species;
pub mod texture;
