//! The node and clip names of a written plant (the contract in DESIGN.md and the README's node
//! tree), in one place: the geometry, the clips that target nodes, the scene and the tools that
//! look nodes up all take them from here, so a name cannot drift between writer and reader.

/// The stem node.
pub const STEM: &str = "stem";
/// The flower head at the stem's top.
pub const FLOWER: &str = "flower";

/// Clip names.
pub const BLOOM_CLIP: &str = "bloom";
pub const SEASONS_CLIP: &str = "seasons";
pub const LIFECYCLE_CLIP: &str = "lifecycle";

/// Petal `i` of whorl `whorl` (0 = outermost).
pub fn petal(whorl: usize, i: usize) -> String {
    format!("petal.{whorl}.{i}")
}

/// Leaf `i`.
pub fn leaf(i: usize) -> String {
    format!("leaf.{i}")
}

/// Leaf `i`'s variant for a season stage (`spring`, `summer`, …).
pub fn leaf_stage(i: usize, stage: &str) -> String {
    format!("leaf.{i}.{stage}")
}

/// The fall clip in a wind named `wind` (`calm`, `breeze`, `strong`).
pub fn fall_clip(wind: &str) -> String {
    format!("fall_{wind}")
}

/// Flower `k` of a plant with several flowers (k = 0 opens first).
pub fn flower(k: usize) -> String {
    format!("flower.{k}")
}

/// The node name of a part of a flower: as named (`petal.0.1`, `stamen.3`, `pistil`) when the
/// plant has one flower (`flower`: None), else prefixed by its flower, `flower.<k>.petal.0.1`.
pub fn in_flower(flower: Option<usize>, part: &str) -> String {
    match flower {
        None => part.to_string(),
        Some(k) => format!("flower.{k}.{part}"),
    }
}

/// Side branch `b` of the main stem.
pub fn branch(b: usize) -> String {
    format!("branch.{b}")
}

/// The pedicel of flower `k` (`pedicel` when the plant has one flower).
pub fn pedicel(flower: Option<usize>) -> String {
    match flower {
        None => "pedicel".into(),
        Some(k) => format!("pedicel.{k}"),
    }
}

/// The petiole of leaf `i`.
pub fn petiole(i: usize) -> String {
    format!("petiole.{i}")
}

/// The node of the skinned layout's merged mesh for material `part` (`stem`, `petal.0`,
/// `leaf.spring`, …): `mesh.<part>`, never a part's own name.
pub fn skinned_mesh(part: &str) -> String {
    format!("mesh.{part}")
}
