//! The node and clip names of a written plant (the contract in DESIGN.md and the README's node
//! tree), in one place: the geometry, the clips that target nodes, the scene and the tools that
//! look nodes up all take them from here, so a name cannot drift between writer and reader.

/// The stem node.
pub const STEM: &str = "stem";
/// The flower head at the stem's top.
pub const FLOWER: &str = "flower";

/// The still node holding a flower's petals (`flower.<k>.petals` on a plant of several
/// flowers), at the flower's rest frame under the plant's root: the petals stay put there while
/// the flower sways, and follow it by keys only until they are shed. Absent where the whole
/// flower falls (its petals fall with its organs, under the flower).
pub const PETALS: &str = "petals";

/// The main stem's base, where it stands in the soil: the root of its joints (the parent of
/// `stem.joint.0`), never animated, holding the stem's bottom ring still (the stem is clamped
/// there).
pub const STEM_BASE: &str = "stem.base";

/// Joint `j` of the main stem's chain (at the base of frustum j, 0 = on the ground): the
/// skinned stem bends on them and the parts growing from frustum j ride on it.
pub fn stem_joint(j: usize) -> String {
    format!("stem.joint.{j}")
}

/// Joint `j` of a bending side axis named `axis` (`branch.<b>`, `pedicel.<k>`): as the main
/// stem's, at the base of its frustum j; joint 0 is a child of the stem joint the axis grows
/// from, and the axis's skinned mesh and the parts growing from its frustum j ride on it.
pub fn axis_joint(axis: &str, j: usize) -> String {
    format!("{axis}.joint.{j}")
}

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

/// The node name of flower `k` of a plant: `flower` when the plant has one (`single`), else
/// `flower.<k>`.
pub fn flower_node(single: bool, k: usize) -> String {
    if single {
        FLOWER.to_string()
    } else {
        flower(k)
    }
}

/// A node name split into the flower it belongs to and its name within that flower:
/// `flower.2.petal.0.1` → (Some(2), `petal.0.1`); `petal.0.1` → (None, `petal.0.1`), as for
/// every part of a one-flower plant and every node outside a flower (`leaf.3`, `stem`). The
/// inverse of [`in_flower`]; a flower's own node, `flower.2`, is (Some(2), ``).
pub fn flower_part(name: &str) -> (Option<usize>, &str) {
    let Some(rest) = name.strip_prefix("flower.") else {
        return (None, name);
    };
    let (k, part) = rest.split_once('.').unwrap_or((rest, ""));
    match k.parse::<usize>() {
        Ok(k) => (Some(k), part),
        Err(_) => (None, name),
    }
}

/// The node holding the petals of the flower whose node is named `flower` (`flower` →
/// `petals`, `flower.2` → `flower.2.petals`); None for a name that is no flower's node.
pub fn petal_holder(flower: &str) -> Option<String> {
    if flower == FLOWER {
        return Some(PETALS.to_string());
    }
    match flower_part(flower) {
        (Some(k), "") => Some(in_flower(Some(k), PETALS)),
        _ => None,
    }
}

/// Whether a node is a petal (of whichever flower): `petal.<w>.<i>` or
/// `flower.<k>.petal.<w>.<i>`.
pub fn is_petal(name: &str) -> bool {
    flower_part(name).1.starts_with("petal.")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flower_names_its_petal_holder() {
        assert_eq!(petal_holder("flower").as_deref(), Some("petals"));
        assert_eq!(petal_holder("flower.3").as_deref(), Some("flower.3.petals"));
        assert_eq!(petal_holder("flower.3.petal.0.1"), None);
        assert_eq!(petal_holder("leaf.2"), None);
        assert!(!is_petal(&petal_holder("flower.3").unwrap()));
    }

    #[test]
    fn flower_part_inverts_in_flower() {
        for (flower, part) in [
            (None, "petal.0.1"),
            (Some(3), "petal.2.0"),
            (Some(0), "pistil"),
        ] {
            assert_eq!(flower_part(&in_flower(flower, part)), (flower, part));
        }
        assert_eq!(flower_part("flower.2"), (Some(2), ""));
        assert_eq!(flower_part("flower"), (None, "flower"));
        assert_eq!(flower_part("leaf.3"), (None, "leaf.3"));
        assert!(is_petal("flower.4.petal.1.2") && is_petal("petal.0.0"));
        assert!(!is_petal("flower.4.stamen.1") && !is_petal("leaf.0"));
        assert_eq!(flower_node(true, 0), "flower");
        assert_eq!(flower_node(false, 2), "flower.2");
    }
}
