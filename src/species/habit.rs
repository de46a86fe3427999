//! The plant's growth habit in a table (issue #10): side axes (branches, pedicels, petioles)
//! given compactly as [`AxisSpec`], the leaves' arrangement on an axis ([`LeafArrangement`]),
//! the flowers' arrangement ([`Inflorescence`]) and the branches ([`Branch`], [`BranchRule`]).
//! A table without a `habit` block (and without `leaves.arrangement`) is today's plant: one
//! terminal flower and the leaves listed in `leaves.items`.
//!
//! This module also owns the plant's *census* from the table alone — which flowers there are,
//! in which order they open, on which axis they sit, and how many leaves there are — so that
//! geometry, clips and validation agree on the numbering without passing geometry around.

use super::validate::{compact, Checker};
use super::{Colour, SpeciesTable};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A side axis (branch, pedicel, petiole): the paper's chain of five frustums, given compactly.
/// Its local frame: base at the attachment point on the parent's centre line, +Y along the
/// parent axis there, +X towards the side the axis grows to (its azimuth). Segment k (0..5)
/// leans `angle_deg + bend_deg·k/4` from +Y towards +X, each `length_m`/5 long; the radius
/// tapers linearly from `base_radius_m` to `top_radius_m`.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Length along the axis, base to tip, m, in [0.001, 5] (a pedicel at most 0.5, a petiole
    /// at most 2).
    pub length_m: f64,
    /// Radius at the base, m, in [0.0002, 0.2]; at most the parent's radius where it attaches
    /// (the base sits inside the parent).
    pub base_radius_m: f64,
    /// Radius at the tip, m, in [0.0002, 0.2].
    pub top_radius_m: f64,
    /// Angle of the first segment from the parent axis, degrees, in [0, 180]: 0 continues the
    /// parent, 90 stands square to it (default 45).
    #[serde(default = "forty_five")]
    pub angle_deg: f64,
    /// How far the axis turns further away from the parent's direction from base to tip,
    /// degrees, in [-180, 180], spread evenly over its five segments: a nodding pedicel or an
    /// arching spike on an upright parent is positive (it turns downwards), negative turns it
    /// back up towards the parent's direction. The tip's angle from the parent axis,
    /// `angle_deg + bend_deg`, must stay in [0, 180].
    #[serde(default)]
    pub bend_deg: f64,
    /// Colour "#rrggbb"; default the stem's colour.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<Colour>,
}

fn forty_five() -> f64 {
    45.0
}

/// How leaves are arranged along an axis (phyllotaxis).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LeafKind {
    /// A basal rosette: one leaf per node, crowded near the axis' base (`from_m`..`to_m` may be
    /// equal), turning by the divergence (default 137.5°).
    Rosette,
    /// One leaf per node, turning by the divergence between nodes (default 137.5°).
    Alternate,
    /// One leaf per node in two ranks: divergence 180°.
    Distichous,
    /// Two leaves per node, 180° apart; successive pairs turn by the divergence (default 90°:
    /// decussate).
    Opposite,
    /// `per_node` leaves per node, evenly around; successive whorls turn by the divergence
    /// (default 180°/per_node, so each leaf stands over a gap of the whorl below).
    Whorled,
    /// One leaf per node on a spiral (the golden angle 137.5° by default).
    Spiral,
}

/// Leaves placed by rule on an axis: `count` leaves at nodes spread evenly from `from_m` to
/// `to_m` along the axis. Node j (0 = lowest) turns by `phase_deg + j·divergence_deg`; the leaves
/// of one node stand 360°/per_node apart; sizes go linearly from `scale_from` (lowest node) to
/// `scale_to` (highest).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LeafArrangement {
    pub kind: LeafKind,
    /// Number of leaves, 1–64; a multiple of the leaves per node (2 for opposite, `per_node`
    /// for whorled).
    pub count: u32,
    /// Leaves per node of a whorled arrangement, 3–8 (default 3); only for `whorled`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_node: Option<u32>,
    /// Distance along the axis of the lowest node from the axis' base, m, in [0, axis length].
    pub from_m: f64,
    /// Distance along the axis of the highest node, m, in [from_m, axis length]; nodes are at
    /// least 2 mm apart (a rosette's may coincide).
    pub to_m: f64,
    /// Turn between successive nodes about the axis, degrees, in [-360, 360]; default by kind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub divergence_deg: Option<f64>,
    /// Azimuth of the lowest node's first leaf, degrees about the axis (on the main stem:
    /// about +Y from +X).
    #[serde(default)]
    pub phase_deg: f64,
    /// Size of the lowest node's leaves relative to the table's blade, in [0.05, 4] (default 1).
    #[serde(default = "one")]
    pub scale_from: f64,
    /// Size of the highest node's leaves, in [0.05, 4] (default 1).
    #[serde(default = "one")]
    pub scale_to: f64,
    /// Length of the lowest node's petioles relative to `leaves.petiole.length_m`, in
    /// [0.1, 4] (default 1); only with a petiole.
    #[serde(default = "one")]
    pub petiole_scale_from: f64,
    /// Length of the highest node's petioles relative to `leaves.petiole.length_m`, in
    /// [0.1, 4] (default 1): petiole lengths go linearly from node to node, as the sizes do.
    #[serde(default = "one")]
    pub petiole_scale_to: f64,
}

fn one() -> f64 {
    1.0
}

/// How the flowers of the main stem are arranged.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FlowerKind {
    /// One flower at the stem's tip (count 1), on the pedicel if one is given.
    #[default]
    Terminal,
    /// Flowers on pedicels along the stem from `from` to `to`, opening from the bottom up
    /// (flower 0 is the lowest); the last `unopened_buds` at the tip stay buds.
    Raceme,
    /// A terminal flower at the tip opens first (flower 0); the others on pedicels below it
    /// (from `to` down to `from`) open after it, the highest first.
    Cyme,
}

/// The flowers of the main stem.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Inflorescence {
    #[serde(default)]
    pub kind: FlowerKind,
    /// Number of flowers on the main stem, 0–32 (terminal: 0 or 1; 0 only when branches bear
    /// the flowers).
    #[serde(default = "one_flower")]
    pub count: u32,
    /// Lowest lateral flower, as a fraction of the stem's length along its axis, in [0, 1]
    /// (default 0.6).
    #[serde(default = "six_tenths")]
    pub from: f64,
    /// Highest lateral flower, fraction of the stem's length, in [from, 1] (default 1).
    #[serde(default = "one")]
    pub to: f64,
    /// Turn about the stem between successive lateral flowers, degrees (default 137.5).
    #[serde(default = "golden_angle")]
    pub divergence_deg: f64,
    /// Azimuth of the first lateral flower, degrees about +Y from +X.
    #[serde(default)]
    pub phase_deg: f64,
    /// Flower k opens this much after flower k − 1, s, in [0, 60] (default 2); applies to the
    /// bloom and to the fall alike.
    #[serde(default = "two")]
    pub open_interval_s: f64,
    /// The last n flowers (the raceme's tip) stay closed buds in every clip, 0 to count − 1.
    #[serde(default)]
    pub unopened_buds: u32,
    /// Each lateral flower's stalk (required for raceme and cyme laterals; optional for a
    /// terminal flower, which then sits on it at the stem's tip).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pedicel: Option<AxisSpec>,
    /// Hold each flower on a pedicel upright, facing outwards, whatever the slope of the axis
    /// it sits on (default false: the flower's axis continues its pedicel's tip). Upright: the
    /// flower's axis points horizontally the way its pedicel's tip leans (then down by
    /// `flower.head_tilt_deg`), turned about it so that the whorls' azimuth 180° points up and
    /// 0° down: a moth orchid's resupinate flowers, lip lowermost, face out from its arching
    /// spike rather than tipping with it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub upright: bool,
}

fn one_flower() -> u32 {
    1
}
fn six_tenths() -> f64 {
    0.6
}
fn golden_angle() -> f64 {
    137.5
}
fn two() -> f64 {
    2.0
}

/// One side axis of the main stem, given explicitly.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Branch {
    /// Where it leaves the main stem, as a fraction of the stem's length, in [0, 1].
    pub at: f64,
    /// Side it grows to, degrees about +Y from +X.
    pub azimuth_deg: f64,
    pub axis: AxisSpec,
    /// Its leaves (sharing the table's blade, colour and petiole), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leaves: Option<LeafArrangement>,
    /// A flower (the table's flower) at its tip (default false).
    #[serde(default)]
    pub flower: bool,
}

/// Branches generated by rule: `count` axes alike from `from` to `to` along the main stem, each
/// turned by `divergence_deg` from the one below, lengths scaled linearly from 1 (lowest) to
/// `length_scale_top` (highest).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BranchRule {
    /// Number of branches, 1–16.
    pub count: u32,
    /// Lowest branch, fraction of the stem's length, in [0, 1].
    pub from: f64,
    /// Highest branch, fraction of the stem's length, in [from, 1].
    pub to: f64,
    /// Turn between successive branches, degrees (default 137.5).
    #[serde(default = "golden_angle")]
    pub divergence_deg: f64,
    /// Azimuth of the lowest branch, degrees about +Y from +X.
    #[serde(default)]
    pub phase_deg: f64,
    /// The lowest branch's axis; higher ones are shorter or longer by `length_scale_top`.
    pub axis: AxisSpec,
    /// Length of the highest branch relative to the lowest, in [0.1, 2] (default 1).
    #[serde(default = "one")]
    pub length_scale_top: f64,
    /// Leaves of each branch, if any (distances scale with the branch's length).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leaves: Option<LeafArrangement>,
    /// A flower at each branch's tip (default false).
    #[serde(default)]
    pub flower: bool,
}

/// The whole plant's architecture beyond the main stem (issue #10).
#[derive(Clone, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Habit {
    /// The flowers of the main stem; default one terminal flower.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flowers: Option<Inflorescence>,
    /// Side axes of the main stem given one by one, numbered `branch.0`, `branch.1`, … in this
    /// order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub branches: Vec<Branch>,
    /// Side axes generated by rule, numbered after the explicit ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub branching: Option<BranchRule>,
}

/// The arrangement of one leaf axis, with every default resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phyllotaxis {
    pub per_node: u32,
    pub nodes: u32,
    pub divergence_deg: f64,
}

impl LeafArrangement {
    /// Leaves per node, nodes and divergence with the kind's defaults.
    pub fn resolved(&self) -> Phyllotaxis {
        let per_node = match self.kind {
            LeafKind::Opposite => 2,
            LeafKind::Whorled => self.per_node.unwrap_or(3),
            _ => 1,
        }
        .max(1);
        let default = match self.kind {
            LeafKind::Distichous => 180.0,
            LeafKind::Opposite => 90.0,
            LeafKind::Whorled => 180.0 / per_node as f64,
            _ => 137.5,
        };
        Phyllotaxis {
            per_node,
            nodes: self.count / per_node,
            divergence_deg: self.divergence_deg.unwrap_or(default),
        }
    }

    /// Each leaf's petiole length relative to the table's petiole, in the order of
    /// [`LeafArrangement::leaves`].
    pub fn petiole_scales(&self) -> Vec<f64> {
        let p = self.resolved();
        (0..p.nodes)
            .flat_map(|j| {
                let s = if p.nodes > 1 {
                    j as f64 / (p.nodes - 1) as f64
                } else {
                    0.0
                };
                let scale =
                    self.petiole_scale_from + (self.petiole_scale_to - self.petiole_scale_from) * s;
                std::iter::repeat_n(scale, p.per_node as usize)
            })
            .collect()
    }

    /// Each leaf's (distance along the axis, azimuth in degrees, scale), lowest node first, in
    /// the axis' own length `length_scale` times the table's distances.
    pub fn leaves(&self, length_scale: f64) -> Vec<(f64, f64, f64)> {
        let p = self.resolved();
        let mut out = Vec::new();
        for j in 0..p.nodes {
            let s = if p.nodes > 1 {
                j as f64 / (p.nodes - 1) as f64
            } else {
                0.0
            };
            let along = (self.from_m + (self.to_m - self.from_m) * s) * length_scale;
            let scale = self.scale_from + (self.scale_to - self.scale_from) * s;
            let node_azimuth = self.phase_deg + j as f64 * p.divergence_deg;
            for m in 0..p.per_node {
                let azimuth = node_azimuth + 360.0 * m as f64 / p.per_node as f64;
                out.push((along, azimuth, scale));
            }
        }
        out
    }
}

/// Where one flower of the plant sits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlowerSite {
    /// At the main stem's tip (on the inflorescence's pedicel if it has one).
    StemTip,
    /// On a pedicel at this fraction of the main stem's length and azimuth (degrees).
    Lateral { at: f64, azimuth_deg: f64 },
    /// At the tip of branch b.
    BranchTip(usize),
}

/// One flower of the plant: its place, when it opens and falls, and whether it opens at all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowerPlan {
    /// k: flowers are numbered in opening order, 0 opens first.
    pub index: usize,
    pub site: FlowerSite,
    /// Delay of its bloom (and of its petals' release in the falls), s.
    pub offset_s: f64,
    /// False for the unopened buds at a raceme's tip: they stay closed and shed nothing.
    pub opens: bool,
}

impl SpeciesTable {
    /// The main stem's inflorescence (default: one terminal flower).
    pub fn inflorescence(&self) -> Inflorescence {
        self.habit.flowers.clone().unwrap_or(Inflorescence {
            kind: FlowerKind::Terminal,
            count: 1,
            from: 0.6,
            to: 1.0,
            divergence_deg: 137.5,
            phase_deg: 0.0,
            open_interval_s: 2.0,
            unopened_buds: 0,
            pedicel: None,
            upright: false,
        })
    }

    /// Every side branch, explicit ones first, then the generated ones, each with the scale of
    /// its leaf distances (1 for explicit branches).
    pub fn all_branches(&self) -> Vec<(Branch, f64)> {
        let mut out: Vec<(Branch, f64)> = self
            .habit
            .branches
            .iter()
            .map(|b| (b.clone(), 1.0))
            .collect();
        if let Some(rule) = &self.habit.branching {
            for j in 0..rule.count {
                let s = if rule.count > 1 {
                    j as f64 / (rule.count - 1) as f64
                } else {
                    0.0
                };
                let scale = 1.0 + (rule.length_scale_top - 1.0) * s;
                let mut axis = rule.axis.clone();
                axis.length_m *= scale;
                out.push((
                    Branch {
                        at: rule.from + (rule.to - rule.from) * s,
                        azimuth_deg: rule.phase_deg + j as f64 * rule.divergence_deg,
                        axis,
                        leaves: rule.leaves.clone(),
                        flower: rule.flower,
                    },
                    scale,
                ));
            }
        }
        out
    }

    /// Every flower of the plant in opening order: the main stem's (raceme bottom-up; cyme tip
    /// first, then down), then one per flowering branch in branch order.
    pub fn flower_plans(&self) -> Vec<FlowerPlan> {
        let inflo = self.inflorescence();
        let n = inflo.count as usize;
        let mut sites = Vec::new();
        let lateral = |j: usize, laterals: usize| {
            let s = if laterals > 1 {
                j as f64 / (laterals - 1) as f64
            } else {
                1.0
            };
            FlowerSite::Lateral {
                at: inflo.from + (inflo.to - inflo.from) * s,
                azimuth_deg: inflo.phase_deg + j as f64 * inflo.divergence_deg,
            }
        };
        match inflo.kind {
            FlowerKind::Terminal => sites.extend((0..n.min(1)).map(|_| FlowerSite::StemTip)),
            FlowerKind::Raceme => sites.extend((0..n).map(|j| lateral(j, n))),
            FlowerKind::Cyme if n > 0 => {
                sites.push(FlowerSite::StemTip);
                // Laterals from the highest down: the cyme opens from the tip downwards.
                sites.extend((0..n - 1).rev().map(|j| lateral(j, n - 1)));
            }
            FlowerKind::Cyme => {}
        }
        let buds_from = n.saturating_sub(inflo.unopened_buds as usize);
        let mut plans: Vec<FlowerPlan> = sites
            .into_iter()
            .enumerate()
            .map(|(k, site)| FlowerPlan {
                index: k,
                site,
                offset_s: k as f64 * inflo.open_interval_s,
                opens: k < buds_from,
            })
            .collect();
        for (b, (branch, _)) in self.all_branches().iter().enumerate() {
            if branch.flower {
                let k = plans.len();
                plans.push(FlowerPlan {
                    index: k,
                    site: FlowerSite::BranchTip(b),
                    offset_s: k as f64 * inflo.open_interval_s,
                    opens: true,
                });
            }
        }
        plans
    }

    /// Whether the plant has one flower (today's names: `flower`, `petal.<w>.<i>`) or several
    /// (`flower.<k>`, `flower.<k>.petal.<w>.<i>`).
    pub fn single_flower(&self) -> bool {
        self.flower_plans().len() == 1
    }

    /// Number of leaves over the whole plant: `leaves.items`, then the main stem's arrangement,
    /// then each branch's, in branch order (their `leaf.<i>` numbering).
    pub fn leaf_count(&self) -> usize {
        let arranged = |a: &Option<LeafArrangement>| {
            a.as_ref().map_or(0, |a| {
                let p = a.resolved();
                p.nodes as usize * p.per_node as usize
            })
        };
        self.leaves.items.len()
            + arranged(&self.leaves.arrangement)
            + self
                .all_branches()
                .iter()
                .map(|(b, _)| arranged(&b.leaves))
                .sum::<usize>()
    }
}

/// Longest pedicel, m: a flower's stalk beyond this is a branch.
pub const MAX_PEDICEL_M: f64 = 0.5;
/// Longest petiole, m (a lotus leaf stands on up to about 2 m of stalk).
pub const MAX_PETIOLE_M: f64 = 2.0;
/// Longest branch, m.
pub const MAX_BRANCH_M: f64 = 5.0;
/// Closest two nodes (of leaves or lateral flowers) may be along an axis, m: closer and the
/// organs of one would sit inside the next's.
pub const MIN_INTERNODE_M: f64 = 2e-3;
/// Most leaves on a whole plant.
pub const MAX_PLANT_LEAVES: usize = 128;
/// Most flowers on the main stem.
pub const MAX_STEM_FLOWERS: u32 = 32;
/// Most flowers on a whole plant.
pub const MAX_PLANT_FLOWERS: usize = 48;
/// Most branches listed one by one.
pub const MAX_EXPLICIT_BRANCHES: usize = 32;
/// Most generated branches.
pub const MAX_GENERATED_BRANCHES: u32 = 16;

/// The habit's checks: ranges of every field, and whether what they ask for fits on its axis.
pub(super) fn validate(c: &mut Checker, table: &SpeciesTable) {
    let stem = stem_shape(table);
    let stem_length = stem.as_ref().map(|s| s.length());
    let petiole = table.leaves.petiole.as_ref();
    if let Some(a) = &table.leaves.arrangement {
        arrangement(c, "leaves.arrangement", a, stem_length);
        petiole_scales(c, "leaves.arrangement", a, petiole);
    }
    if let Some(p) = &table.leaves.petiole {
        axis(c, "leaves.petiole", p, MAX_PETIOLE_M, None);
    }
    let radius_at = |fraction: f64| -> Option<f64> {
        let s = stem.as_ref()?;
        Some(s.at_length(fraction.clamp(0.0, 1.0) * s.length()).radius)
    };
    inflorescence(c, table, stem_length, &radius_at);
    for (b, branch) in table.habit.branches.iter().enumerate() {
        let p = format!("habit.branches[{b}]");
        c.range(&format!("{p}.at"), branch.at, 0.0, 1.0);
        c.angle(&format!("{p}.azimuth_deg"), branch.azimuth_deg);
        let parent = radius_at(branch.at);
        axis(c, &format!("{p}.axis"), &branch.axis, MAX_BRANCH_M, parent);
        if let Some(a) = &branch.leaves {
            arrangement(c, &format!("{p}.leaves"), a, Some(branch.axis.length_m));
            petiole_scales(c, &format!("{p}.leaves"), a, petiole);
        }
    }
    if let Some(rule) = &table.habit.branching {
        branch_rule(c, rule, &radius_at);
        if let Some(a) = &rule.leaves {
            petiole_scales(c, "habit.branching.leaves", a, petiole);
        }
    }
    // The census below lists every flower and branch: only once their counts are known sane.
    let counts_sane = table
        .habit
        .flowers
        .as_ref()
        .is_none_or(|f| f.count <= MAX_STEM_FLOWERS)
        && table.habit.branches.len() <= MAX_EXPLICIT_BRANCHES
        && table
            .habit
            .branching
            .as_ref()
            .is_none_or(|r| r.count <= MAX_GENERATED_BRANCHES);
    if table.habit.branches.len() > MAX_EXPLICIT_BRANCHES {
        c.fail(
            "habit.branches",
            format!(
                "at most {MAX_EXPLICIT_BRANCHES} branches (got {})",
                table.habit.branches.len()
            ),
        );
    }
    if !counts_sane {
        return;
    }
    let leaves = table.leaf_count();
    if leaves > MAX_PLANT_LEAVES {
        c.fail(
            "leaves",
            format!("at most {MAX_PLANT_LEAVES} leaves on the whole plant (got {leaves})"),
        );
    }
    let plans = table.flower_plans();
    if plans.len() > MAX_PLANT_FLOWERS {
        c.fail(
            "habit",
            format!(
                "at most {MAX_PLANT_FLOWERS} flowers on the whole plant (got {})",
                plans.len()
            ),
        );
    }
    if !plans.iter().any(|p| p.opens) {
        c.fail(
            "habit.flowers.count",
            "the plant needs at least one flower that opens (give the stem a flower, or a branch flower: true)",
        );
    }
    let last = plans.last().map_or(0.0, |p| p.offset_s);
    let last_open = last + table.flower.bloom.bloom_s;
    if last_open.is_finite() && last_open > super::validate::MAX_TIME_S {
        c.fail(
            "habit.flowers.open_interval_s",
            format!(
                "the last flower would open at {} s (open_interval_s per flower + flower.bloom.bloom_s); at most {} s",
                compact(last_open),
                super::validate::MAX_TIME_S
            ),
        );
    }
}

/// A length for a message, to the micrometre (0.05, not 0.04999999999999999).
fn rounded(metres: f64) -> f64 {
    (metres * 1e6).round() / 1e6
}

/// The main stem's axis, if its segments are usable (their own checks report otherwise).
fn stem_shape(table: &SpeciesTable) -> Option<crate::geometry::stem::StemAxis> {
    let segments = &table.stem.segments;
    let usable = segments.len() == 5
        && segments.iter().all(|s| {
            s.height_m.is_finite()
                && s.height_m > 0.0
                && (0.0..60.0).contains(&s.alpha_deg)
                && s.top_radius_m.is_finite()
                && s.bottom_radius_m.is_finite()
                && s.azimuth_deg.is_finite()
        });
    usable.then(|| crate::geometry::stem::StemAxis::new(&table.stem))
}

/// A side axis' ranges; `parent_radius`: the parent's radius where it attaches, if known.
fn axis(c: &mut Checker, p: &str, a: &AxisSpec, max_length: f64, parent_radius: Option<f64>) {
    use super::validate::MIN_STEM_RADIUS_M;
    c.positive(&format!("{p}.length_m"), a.length_m, 1e-3, max_length);
    c.positive(
        &format!("{p}.base_radius_m"),
        a.base_radius_m,
        MIN_STEM_RADIUS_M,
        0.2,
    );
    c.positive(
        &format!("{p}.top_radius_m"),
        a.top_radius_m,
        MIN_STEM_RADIUS_M,
        0.2,
    );
    c.range(&format!("{p}.angle_deg"), a.angle_deg, 0.0, 180.0);
    c.range(&format!("{p}.bend_deg"), a.bend_deg, -180.0, 180.0);
    let tip = a.angle_deg + a.bend_deg;
    if tip.is_finite() && !(0.0..=180.0).contains(&tip) {
        c.fail(
            format!("{p}.bend_deg"),
            format!(
                "the tip would lean {}° from the parent axis (angle_deg + bend_deg); it must stay in [0, 180]",
                compact(tip)
            ),
        );
    }
    if let Some(colour) = &a.color {
        c.colour(&format!("{p}.color"), colour);
    }
    if let Some(parent) = parent_radius {
        if a.base_radius_m > parent + 1e-12 {
            c.fail(
                format!("{p}.base_radius_m"),
                format!(
                    "must be at most the stem's radius where it attaches, {} m (got {}): its base sits inside the stem",
                    compact(parent),
                    compact(a.base_radius_m)
                ),
            );
        }
    }
}

/// A leaf arrangement's ranges and whether its nodes fit on an axis `axis_length` long.
fn arrangement(c: &mut Checker, p: &str, a: &LeafArrangement, axis_length: Option<f64>) {
    let field = |name: &str| format!("{p}.{name}");
    if !(1..=64).contains(&a.count) {
        c.fail(
            field("count"),
            format!("must be in [1, 64] (got {})", a.count),
        );
    }
    match (a.kind, a.per_node) {
        (LeafKind::Whorled, Some(n)) if !(3..=8).contains(&n) => {
            c.fail(field("per_node"), format!("must be in [3, 8] (got {n})"))
        }
        (LeafKind::Whorled, _) | (_, None) => {}
        (_, Some(_)) => c.fail(
            field("per_node"),
            "is only for kind \"whorled\" (opposite has 2 per node, the others 1)",
        ),
    }
    let phyllo = a.resolved();
    if !a.count.is_multiple_of(phyllo.per_node) {
        c.fail(
            field("count"),
            format!(
                "must be a multiple of the {} leaves per node of a {:?} arrangement (got {})",
                phyllo.per_node, a.kind, a.count
            ),
        );
    }
    arrangement_span(c, p, a, axis_length);
    arrangement_scales(c, p, a);
}

/// The nodes run from `from_m` up to `to_m` on the axis, at least [`MIN_INTERNODE_M`] apart.
fn arrangement_span(c: &mut Checker, p: &str, a: &LeafArrangement, axis_length: Option<f64>) {
    let field = |name: &str| format!("{p}.{name}");
    let phyllo = a.resolved();
    let length = axis_length
        .filter(|l| l.is_finite())
        .unwrap_or(f64::INFINITY);
    c.range(&field("from_m"), a.from_m, 0.0, length);
    if a.to_m.is_finite() && a.from_m.is_finite() && a.to_m < a.from_m {
        c.fail(
            field("to_m"),
            format!(
                "must be at least from_m {} (got {}): nodes run from from_m up to to_m",
                compact(a.from_m),
                compact(a.to_m)
            ),
        );
    } else {
        c.range(&field("to_m"), a.to_m, a.from_m.max(0.0), length);
    }
    let span = a.to_m - a.from_m;
    if a.kind != LeafKind::Rosette && phyllo.nodes > 1 && span.is_finite() && span >= 0.0 {
        let fit = (span / MIN_INTERNODE_M + 1e-9).floor() as u32 + 1;
        if phyllo.nodes > fit {
            c.fail(
                field("count"),
                format!(
                    "{} nodes do not fit between from_m and to_m ({} m) at least {MIN_INTERNODE_M} m apart: at most {} leaves (lengthen the span or place fewer)",
                    phyllo.nodes,
                    compact(rounded(span)),
                    fit * phyllo.per_node
                ),
            );
        }
    }
}

/// The arrangement's angles, and its blades' and petioles' scales from the lowest node to the
/// highest.
fn arrangement_scales(c: &mut Checker, p: &str, a: &LeafArrangement) {
    let field = |name: &str| format!("{p}.{name}");
    if let Some(d) = a.divergence_deg {
        c.angle(&field("divergence_deg"), d);
    }
    c.angle(&field("phase_deg"), a.phase_deg);
    let min_scale = super::validate::MIN_LEAF_SCALE;
    c.positive(&field("scale_from"), a.scale_from, min_scale, 4.0);
    c.positive(&field("scale_to"), a.scale_to, min_scale, 4.0);
    c.positive(
        &field("petiole_scale_from"),
        a.petiole_scale_from,
        MIN_PETIOLE_SCALE,
        4.0,
    );
    c.positive(
        &field("petiole_scale_to"),
        a.petiole_scale_to,
        MIN_PETIOLE_SCALE,
        4.0,
    );
}

/// Shortest petiole relative to the table's.
pub const MIN_PETIOLE_SCALE: f64 = 0.1;

/// A scaled petiole stays within the longest a petiole may be.
fn petiole_scales(c: &mut Checker, p: &str, a: &LeafArrangement, petiole: Option<&AxisSpec>) {
    let scaled = a.petiole_scale_from != 1.0 || a.petiole_scale_to != 1.0;
    let Some(petiole) = petiole else {
        if scaled {
            c.fail(
                format!("{p}.petiole_scale_from"),
                "petiole scales need a petiole (leaves.petiole)",
            );
        }
        return;
    };
    let longest = petiole.length_m * a.petiole_scale_from.max(a.petiole_scale_to);
    if longest.is_finite() && longest > MAX_PETIOLE_M {
        c.fail(
            format!("{p}.petiole_scale_to"),
            format!(
                "the longest petiole would be {} m (leaves.petiole.length_m × the larger scale); at most {MAX_PETIOLE_M} m",
                compact(rounded(longest))
            ),
        );
    }
}

fn inflorescence(
    c: &mut Checker,
    table: &SpeciesTable,
    stem_length: Option<f64>,
    radius_at: &dyn Fn(f64) -> Option<f64>,
) {
    let Some(f) = &table.habit.flowers else {
        return;
    };
    let p = "habit.flowers";
    let max = match f.kind {
        FlowerKind::Terminal => 1,
        _ => MAX_STEM_FLOWERS,
    };
    if f.count > max {
        c.fail(
            format!("{p}.count"),
            format!(
                "a {:?} inflorescence has at most {max} flowers on the stem (got {})",
                f.kind, f.count
            ),
        );
    }
    c.range(&format!("{p}.from"), f.from, 0.0, 1.0);
    c.range(&format!("{p}.to"), f.to, f.from.clamp(0.0, 1.0), 1.0);
    c.angle(&format!("{p}.divergence_deg"), f.divergence_deg);
    c.angle(&format!("{p}.phase_deg"), f.phase_deg);
    c.range(
        &format!("{p}.open_interval_s"),
        f.open_interval_s,
        0.0,
        super::validate::MAX_DELAY_S,
    );
    if f.count > 0 && f.unopened_buds >= f.count {
        c.fail(
            format!("{p}.unopened_buds"),
            format!(
                "must be in [0, {}]: at least one flower opens (got {})",
                f.count - 1,
                f.unopened_buds
            ),
        );
    }
    let laterals = match f.kind {
        FlowerKind::Terminal => 0,
        FlowerKind::Raceme => f.count,
        FlowerKind::Cyme => f.count.saturating_sub(1),
    };
    if laterals > 0 && f.pedicel.is_none() {
        c.fail(
            format!("{p}.pedicel"),
            format!("a {:?} needs a pedicel for its lateral flowers", f.kind),
        );
    }
    laterals_fit(c, f, laterals, stem_length);
    if let Some(pedicel) = &f.pedicel {
        // The stem is thinnest where the highest flower sits.
        let parent = radius_at(if laterals > 0 { f.to } else { 1.0 });
        axis(c, &format!("{p}.pedicel"), pedicel, MAX_PEDICEL_M, parent);
    }
}

/// `laterals` flowers fit between `from` and `to` on a stem `stem_length` long, at least
/// [`MIN_INTERNODE_M`] apart.
fn laterals_fit(c: &mut Checker, f: &Inflorescence, laterals: u32, stem_length: Option<f64>) {
    let p = "habit.flowers";
    if let (Some(length), true) = (stem_length, laterals > 1) {
        let spacing = (f.to - f.from) * length / (laterals - 1) as f64;
        if (0.0..MIN_INTERNODE_M).contains(&spacing) {
            c.fail(
                format!("{p}.count"),
                format!(
                    "{laterals} lateral flowers do not fit between from and to ({} m of stem) at least {MIN_INTERNODE_M} m apart",
                    compact(rounded((f.to - f.from) * length))
                ),
            );
        }
    }
}

fn branch_rule(c: &mut Checker, rule: &BranchRule, radius_at: &dyn Fn(f64) -> Option<f64>) {
    let p = "habit.branching";
    if !(1..=MAX_GENERATED_BRANCHES).contains(&rule.count) {
        c.fail(
            format!("{p}.count"),
            format!(
                "must be in [1, {MAX_GENERATED_BRANCHES}] (got {})",
                rule.count
            ),
        );
    }
    c.range(&format!("{p}.from"), rule.from, 0.0, 1.0);
    c.range(&format!("{p}.to"), rule.to, rule.from.clamp(0.0, 1.0), 1.0);
    c.angle(&format!("{p}.divergence_deg"), rule.divergence_deg);
    c.angle(&format!("{p}.phase_deg"), rule.phase_deg);
    c.positive(
        &format!("{p}.length_scale_top"),
        rule.length_scale_top,
        0.1,
        2.0,
    );
    let longest = rule.axis.length_m * rule.length_scale_top.max(1.0);
    if longest.is_finite() && longest > MAX_BRANCH_M {
        c.fail(
            format!("{p}.length_scale_top"),
            format!(
                "the highest branch would be {} m long; at most {MAX_BRANCH_M} m",
                compact(longest)
            ),
        );
    }
    axis(
        c,
        &format!("{p}.axis"),
        &rule.axis,
        MAX_BRANCH_M,
        radius_at(rule.to),
    );
    if let Some(a) = &rule.leaves {
        arrangement(c, &format!("{p}.leaves"), a, Some(rule.axis.length_m));
    }
}
