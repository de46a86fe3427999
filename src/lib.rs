//! florigen grows flowers from morphology tables into animated, self-contained glTF assets,
//! after Jiao, Yang & Yang 2018, "Physically-based dynamic algorithms for time-varying of
//! flowers and leaves".
//!
//! The pipeline, one module a stage, data flowing one way:
//! [`species`] (table) → [`geometry`] (Bezier petals and leaves, stem) → [`animation`]
//! (bloom, fall with [`physics`], seasons with [`leaves`]' textures) → [`scene`] (nodes, meshes, clips, with [`texture`]s) → [`gltf_writer`] (the only
//! module that knows glTF). [`build`] drives it; the `florigen` binary is a thin CLI over it.
//! Reading back: [`gltf_reader`] loads a written file and samples its clips per the spec;
//! [`preview`] renders it on the CPU.

pub mod animation;
pub mod build;
pub mod geometry;
pub mod gltf_reader;
pub mod gltf_writer;
pub mod inspect;
pub mod leaves;
pub mod physics;
pub mod preview;
pub mod scene;
pub mod species;
pub mod texture;

/// `florigen preview`: renders `file` and writes a PNG; returns its path.
pub fn cli_preview(
    file: &std::path::Path,
    clip: Option<&str>,
    time: f32,
    frames: Option<usize>,
    columns: usize,
    size: u32,
    focus: Option<&str>,
    out: Option<&std::path::Path>,
) -> Result<std::path::PathBuf, String> {
    let asset = gltf_reader::load(file).map_err(|e| e.to_string())?;
    let clip_data = match clip {
        Some(name) => Some(asset.clip(name).ok_or_else(|| {
            let names: Vec<&str> = asset.clips.iter().map(|c| c.name.as_str()).collect();
            format!("{}: no clip named {name:?} (clips: {})", file.display(), names.join(", "))
        })?),
        None if frames.is_some() => asset.clips.first(),
        None => None,
    };
    if !(16..=4096).contains(&size) {
        return Err(format!("--size must be in 16..=4096 (got {size})"));
    }
    let focus = match focus {
        Some(name) => Some(asset.node(name).ok_or_else(|| format!("{}: no node named {name:?}", file.display()))?),
        None => None,
    };
    let opts = preview::PreviewOptions { width: size, height: size, ..Default::default() };
    let image = match frames {
        Some(n) => preview::contact_sheet(&asset, clip_data, n, columns, focus, &opts),
        None => {
            let (min, max) = preview::clip_bounds(&asset, clip_data, 1, focus);
            let camera = preview::Camera::framing(min, max, &opts);
            preview::render(&asset, clip_data, time, &camera, &opts)
        }
    };
    let path = match out {
        Some(p) => p.to_path_buf(),
        None => {
            let stem = file.file_stem().map_or("preview".into(), |s| s.to_string_lossy().into_owned());
            let suffix = clip_data.map_or(String::new(), |c| format!("-{}", c.name));
            file.with_file_name(format!("{stem}{suffix}.png"))
        }
    };
    image.save(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}
