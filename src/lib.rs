//! florigen grows flowers from morphology tables into animated, self-contained glTF assets,
//! after Jiao, Yang & Yang 2018, "Physically-based dynamic algorithms for time-varying of
//! flowers and leaves".
//!
//! The pipeline, one module a stage, data flowing one way:
//! [`species`] (table) → [`geometry`] (Bezier petals and leaves, stem) → [`animation`]
//! (bloom, fall with [`physics`], seasons with [`leaves`]' textures) → [`scene`] (nodes, meshes, clips, with [`texture`]s, [`relief`] normal maps and [`resample`]d images), laid out by [`layout`] (one node per part, or one skinned mesh per material) → [`gltf_writer`] (the only
//! module that knows glTF). [`build`] drives it; the `florigen` binary is a thin CLI over it;
//! [`view`] plays a plant in a browser and rebuilds its table on save.
//! Reading back: [`gltf_reader`] loads a written file and samples its clips per the spec;
//! [`preview`] renders it on the CPU; [`inspect`] describes it; [`listing`] lists the species.

pub mod animation;
pub mod build;
pub mod fastmath;
pub mod geometry;
pub mod gltf_reader;
pub mod gltf_writer;
pub mod guard;
pub mod inspect;
pub mod layout;
pub mod leaves;
pub mod listing;
pub mod names;
pub mod physics;
pub mod preview;
pub mod relief;
pub mod resample;
pub mod scene;
pub mod species;
pub mod texture;
pub mod view;
pub mod weld;
