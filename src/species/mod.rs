//! The morphology table of one species: the JSON a botanist or artist writes, read leniently by
//! serde and then validated completely (every problem, with its field path) before any geometry
//! is made. The Rust types here are the single source of the published JSON Schema
//! (`species/schema.json`), so the schema and the reader cannot drift apart.
//!
//! Units: metres, seconds, kg/m²; angles say their unit in the field name.

pub mod habit;
mod optics;
pub mod organs;
pub mod ranges;
pub mod source;
mod validate;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

pub use habit::{
    AxisSpec, Branch, BranchRule, FlowerKind, FlowerPlan, FlowerSite, Habit, Inflorescence,
    LeafArrangement, LeafKind,
};
pub use optics::{Optics, MAX_VEIN_RELIEF};
pub use organs::{
    Androecium, Anther, AntherAttachment, AntherCap, AntherShape, Calyx, Column, Filament,
    Gynoecium, Lobe, Ovary, SeedHead, StalkPose, StalkShapes, Stigma, Style,
};
pub use ranges::Individual;
pub use source::TableSource;
pub use validate::{compact, validate};

/// One species' table, as in `species/<name>.json`.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeciesTable {
    /// Path or URL of the JSON Schema, for editors; ignored by florigen.
    #[serde(rename = "$schema", default, skip_serializing_if = "Option::is_none")]
    pub schema: Option<String>,
    /// Common name, e.g. "Tulip".
    pub common_name: String,
    /// Botanical name with cultivar, e.g. "Tulipa gesneriana 'Golden Apeldoorn'".
    pub latin_name: String,
    /// Where the figures come from (keys and references as in shared/botany.md). At least one.
    pub sources: Vec<String>,
    /// Free notes: which values are UNCONFIRMED and how they were chosen.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Seed for everything random in this plant (bloom jitter, fall release, gusts). Default 0.
    #[serde(default)]
    pub seed: u64,
    pub stem: Stem,
    pub flower: Flower,
    pub leaves: Leaves,
    /// The plant's architecture beyond one stem: several flowers (raceme, cyme), pedicels,
    /// branches. Absent: one terminal flower at the stem's top.
    #[serde(default, skip_serializing_if = "is_default_habit")]
    pub habit: Habit,
    /// How the petals detach and fall; every field has a default.
    #[serde(default)]
    pub fall: FallTable,
    /// What the plane y = 0 is: "soil" (default), where fallen petals come to rest, or "water"
    /// (the lotus's pond), its surface, on which they float and drift slowly downwind.
    #[serde(default, skip_serializing_if = "is_soil")]
    pub ground: Ground,
    /// Largest edge of the textures stored in this species' file, pixels (8–4096): larger
    /// images are downsampled and the leaf laminas synthesised at this size (at most 512).
    /// Absent: 256 (`texture::DEFAULT_MAX_SIZE`). `florigen build --texture-size` overrides it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture_size: Option<u32>,
}

fn is_default_habit(habit: &Habit) -> bool {
    *habit == Habit::default()
}

fn is_soil(ground: &Ground) -> bool {
    *ground == Ground::Soil
}

/// What the plane y = 0 is.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Ground {
    /// Soil: a fallen petal slides, settles and comes to rest; those at rest raise the ground
    /// for the next.
    #[default]
    Soil,
    /// A water surface: a fallen petal floats on it, settles lying as it landed, and drifts
    /// downwind at the leeway of floating matter (`physics::contact::WATER_LEEWAY` × the mean
    /// wind at 10 m); floating petals do not pile up.
    Water,
}

/// Detachment timing and the air model of the fall. Each time is in [0, 60] s, and the last
/// petal's release (start + interval per whorl + interval per petal + jitter) at most 600 s.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FallTable {
    /// Air model: "thin_plate" (default, quasi-steady thin plate on the relative velocity) or
    /// "paper" (the paper's facet drag plus a separate wind force).
    pub aero: AeroChoice,
    /// Time of the first release after the fall clip starts, s (default 0.3).
    pub release_start_s: f64,
    /// Delay between whorls, s (default 1.0): the outer whorl falls first.
    pub whorl_interval_s: f64,
    /// Delay between petals of one whorl, s (default 0.35).
    pub petal_interval_s: f64,
    /// Seeded extra delay per petal in [0, jitter], s (default 0.25).
    pub jitter_s: f64,
    /// How the perianth is shed (default "petal_by_petal").
    pub shedding: Shedding,
    /// Strength of a petal's attachment at the clip's start, in multiples of the shed body's
    /// weight, in [0, 1000] (default 20; UNCONFIRMED: no breaking force of a senescent
    /// abscission zone was found). It weakens linearly to nothing at the scheduled release,
    /// and the body lets go as soon as the air load on it, still attached, exceeds what is
    /// left: a gust releases it earlier. 0 releases at the schedule, whatever the wind.
    pub detach_load_weights: f64,
    /// `wilt_then_drop`: how long before its release a segment wilts, s, in [0, 60]
    /// (default 1.5).
    pub wilt_s: f64,
    /// `wilt_then_drop`: how far a wilted segment droops about its base, outwards and
    /// down, degrees, in [0, 60] (default 20).
    pub wilt_droop_deg: f64,
}

/// How a flower sheds (shared/botany-organs-habit.md, "shedding" rows).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Shedding {
    /// Each segment falls on its own, turgid and in its full-bloom shape (the lotus's
    /// caducous tepals).
    #[default]
    PetalByPetal,
    /// Each segment wilts first (droops, limp, about its base over `wilt_s`), then falls on
    /// its own from the wilted pose (lily, tulip).
    WiltThenDrop,
    /// The fused corolla falls as one rigid body, all its lobes together (gardenia).
    WholeCorolla,
    /// The whole flower falls as one rigid body: perianth and organs (Phalaenopsis).
    WholeFlower,
}

impl Default for FallTable {
    fn default() -> Self {
        FallTable {
            aero: AeroChoice::ThinPlate,
            release_start_s: 0.3,
            whorl_interval_s: 1.0,
            petal_interval_s: 0.35,
            jitter_s: 0.25,
            shedding: Shedding::PetalByPetal,
            detach_load_weights: 20.0,
            wilt_s: 1.5,
            wilt_droop_deg: 20.0,
        }
    }
}

/// Which air model the fall uses.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AeroChoice {
    #[default]
    ThinPlate,
    Paper,
}

/// The stem: five chained 16-sided frustums (paper Fig. 4).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stem {
    /// Exactly five segments, bottom to top. Each segment's bottom radius must equal the
    /// previous segment's top radius, since the paper chains them.
    pub segments: Vec<StemSegment>,
    /// Stem colour, "#rrggbb" (sRGB).
    pub color: Colour,
    /// Tied to a stake (default false): the stem does not sway, as a cultivated moth orchid's
    /// flower spike is usually staked; what rides on it still moves with its own joints.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub staked: bool,
}

/// One frustum of the stem.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StemSegment {
    /// Radius of the bottom ring, m, in [0.0002, 0.2].
    pub bottom_radius_m: f64,
    /// Radius of the top ring, m, in [0.0002, 0.2].
    pub top_radius_m: f64,
    /// Offset angle α: tilt of the segment's axis from the vertical, degrees, in [0, 60).
    pub alpha_deg: f64,
    /// Direction the segment leans towards, degrees about +Y from +X (0 = towards +X).
    #[serde(default)]
    pub azimuth_deg: f64,
    /// Height l of the segment (vertical rise of its axis), m, in [0.001, 5].
    pub height_m: f64,
}

/// The flower head at the top of the stem.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Flower {
    /// Tilt of the flower's axis from the stem's top direction, degrees (0 = facing up; a moth
    /// orchid faces sideways, about 80).
    #[serde(default)]
    pub head_tilt_deg: f64,
    /// Radius of the receptacle where the petals attach, m, in [0.0005, 0.1].
    pub receptacle_radius_m: f64,
    /// Receptacle colour, "#rrggbb".
    pub receptacle_color: Colour,
    /// Petal mass per area, kg/m², in [0.005, 2]: fresh tissue is mostly water, so about
    /// 850 kg/m³ × the thickness (0.05–1.5 mm: 0.04–1.3 kg/m²; UNCONFIRMED estimates).
    pub petal_areal_density_kg_m2: f64,
    /// Petal thickness, m, in [0.00001, 0.01] (for the record and contact margins; petals are
    /// shells).
    pub petal_thickness_m: f64,
    /// Timing of the opening: the three key shapes' times and the lag between whorls.
    pub bloom: BloomTiming,
    /// Whorls from the outside in (index 0 = outermost), at least one.
    pub whorls: Vec<Whorl>,
    /// Draw the receptacle (default true). A tulip's tepals sit straight on the scape's top:
    /// no collar shows there, so its table hides the receptacle inside the organs.
    #[serde(default = "shown")]
    pub receptacle_visible: bool,
    /// The stamens, if modelled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub androecium: Option<Androecium>,
    /// The pistil (ovary, style, stigma), if modelled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gynoecium: Option<Gynoecium>,
    /// The calyx (tube and lobes), where the species has one apart from its petals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calyx: Option<Calyx>,
    /// The lotus' seed head (an enlarged receptacle with carpels in pits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed_head: Option<SeedHead>,
    /// The orchid's column with its anther cap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<Column>,
}

fn shown() -> bool {
    true
}

/// When the three key shapes are reached, seconds from the start of the `bloom` clip.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BloomTiming {
    /// t1: the outer whorl leaves its bud shape, s, in [0, 600].
    pub bud_s: f64,
    /// t2: the outer whorl is about to open, s (at least 0.01 s after t1).
    pub opening_s: f64,
    /// t3: the outer whorl is in full bloom, s (at least 0.01 s after t2; with the lags, the
    /// last petal opens by 600 s).
    pub bloom_s: f64,
    /// Each whorl further in starts and ends this much later, s (≥ 0): the outer whorl leads.
    #[serde(default)]
    pub whorl_lag_s: f64,
    /// Seeded per-petal lag in [0, jitter], s (≥ 0), so petals of a whorl do not move in lockstep.
    #[serde(default)]
    pub petal_jitter_s: f64,
}

/// One whorl (or spiral turn) of petals, tepals or sepals, sharing one shape.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Whorl {
    /// Organ name, e.g. "tepal", "petal", "sepal", "labellum" (kept in the node's extras).
    pub organ: String,
    /// Number of organs in the whorl, 1–64.
    pub count: u32,
    /// Explicit azimuths of the organs about the flower axis, degrees (zygomorphic flowers);
    /// if given, its length must equal `count`. Otherwise phase + i·divergence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<f64>>,
    /// Azimuth of the first organ, degrees.
    #[serde(default)]
    pub phase_deg: f64,
    /// Angle between consecutive organs, degrees; default 360/count (137.5 for a spiral).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub divergence_deg: Option<f64>,
    /// Height of the attachment above the receptacle base, m (≥ 0); inner whorls sit higher.
    #[serde(default)]
    pub attach_height_m: f64,
    /// Radius of the attachment ring, m, in [0.0005, 0.2]; default the receptacle radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attach_radius_m: Option<f64>,
    /// Colours of the petal texture.
    pub color: PetalColour,
    /// The paper's three key shapes G1, G2, G3.
    pub shapes: KeyShapes,
    /// Blunt or round apex: the fraction of each key shape's width kept at the tip, in
    /// [0, 0.9] (default 0: the paper's pointed tip, its tip row merged into one point).
    #[serde(default)]
    pub tip_round: f64,
    /// Extra blades carried on this one (an orchid lip's side lobes, callus and tendrils).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lobes: Vec<Lobe>,
    /// How the petals' tissue meets light (translucency, sheen, gloss, vein relief); none = a
    /// plain core material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optics: Option<Optics>,
}

/// Petal texture colours, "#rrggbb" (sRGB).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PetalColour {
    /// Colour at the petal's base.
    pub base: Colour,
    /// Colour over most of the blade and at the tip.
    pub tip: Colour,
    /// Colour of the veins.
    pub vein: Colour,
    /// Optional spots (orchid lip, lily throat), drawn in the lower half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spots: Option<Colour>,
}

/// Bud, about to open, full bloom.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KeyShapes {
    /// G1, the closed bud.
    pub bud: LaminaShape,
    /// G2, about to open: mainly longer and wider than the bud.
    pub opening: LaminaShape,
    /// G3, full bloom: mainly tilted, bent and wider than G2.
    pub bloom: LaminaShape,
}

/// The shape of a petal or leaf blade, from which its 16 Bezier control points are placed.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LaminaShape {
    /// Length along the midrib, base to tip, m, in [0.001, 2].
    pub length_m: f64,
    /// Widest width, edge to edge, m, in [0.001, 2].
    pub width_m: f64,
    /// Where the blade is widest, as a fraction of the length from the base, in [0.35, 0.65]
    /// (obovate petals ~0.6, lanceolate leaves ~0.4).
    pub widest_at: f64,
    /// Cup depth: how far the midrib lies below the edges at the widest row, m (≥ 0).
    #[serde(default)]
    pub cup_m: f64,
    /// Midrib groove in [0, 0.9]: pulls the midrib control points towards the midline, turning
    /// the cross-section from a round cup into a keeled V.
    #[serde(default)]
    pub groove: f64,
    /// Fold of each half about the midrib, degrees in [0, 89] (a leaf in bud is folded shut).
    #[serde(default)]
    pub fold_deg: f64,
    /// Angle of the blade at its base from the flower (or stem) axis, degrees in [-30, 180]:
    /// 0 = upright, 90 = horizontal, more = recurved downwards.
    pub tilt_deg: f64,
    /// How far the midrib turns between base and tip, degrees in [-180, 180]
    /// (positive bends outwards/down, negative curls the tip inwards).
    #[serde(default)]
    pub curl_deg: f64,
    /// Fraction of the length, in [0, 0.9], that stays straight before the curl begins
    /// (0: the midrib curls evenly from the base; a lily's trumpet is straight, then recurves).
    #[serde(default)]
    pub curl_from: f64,
}

/// The leaves, sharing one blade shape, each placed and scaled on the stem.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Leaves {
    /// Leaf colours, "#rrggbb".
    pub color: LeafColour,
    /// Young leaf shape (the file's default pose).
    pub young: LaminaShape,
    /// Mature leaf shape.
    pub mature: LaminaShape,
    /// Leaves placed one by one on the main stem, 0–64 (numbered first: `leaf.0`, …).
    #[serde(default)]
    pub items: Vec<LeafPlacement>,
    /// Leaves placed by rule on the main stem (numbered after `items`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arrangement: Option<LeafArrangement>,
    /// Every leaf's stalk (main stem and branches alike); none = sessile blades. The blade's
    /// base sits at the petiole's tip, its `tilt_deg` still measured from the parent axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub petiole: Option<AxisSpec>,
    /// A round blade attached at its centre (peltate: the lotus leaf), made of several patches
    /// (default false: the paper's single patch attached at its base). The key shapes then
    /// read: `length_m` and `width_m` the blade's diameters along and across (equal for an
    /// orbicular blade), `widest_at` 0.5, `cup_m` how far the centre lies below the rim,
    /// `curl_deg` in [0, 180] how far each half's margin rolls inwards over the upper side (the
    /// young lotus leaf is rolled from both margins), `curl_from` the fraction of each half
    /// that stays flat, `tilt_deg` the blade's angle from the leaf's axis (90: level, upper side
    /// up); `groove` and `fold_deg` 0. The attachment (the petiole's tip) is the blade's centre.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub peltate: bool,
    /// Peltate blades only: amplitude of the margin's waves over the blade's radius, in
    /// [0, 0.2] (default 0: an entire margin); eight waves around the rim.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub margin_wave: f64,
    /// How the mature blade dries and curls into the senescent one (paper §4, eq. 14).
    #[serde(default)]
    pub senescence: Senescence,
    /// When the leaves unfold, mature and wither in the `seasons` clip.
    #[serde(default)]
    pub seasons: SeasonTiming,
    /// How the leaf tissue meets light (translucency, gloss, vein relief); none = a plain core
    /// material.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optics: Option<Optics>,
}

/// The senescent shape H3, derived from the mature H2 by the curl factor
/// K_ij = a·K_i + b·K_j (K_i, K_j: a control point's distance from the blade's centre O along
/// and across the blade, over the half-length and half-width, raised to `profile_exponent`).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Senescence {
    /// Weight a of the along-the-blade factor K_i, in [0.01, 2] (default 0.3).
    pub a: f64,
    /// Weight b of the across-the-blade factor K_j (> a: margins roll more across than the
    /// tip curls along; default 0.7).
    pub b: f64,
    /// Exponent of the K profiles (1 = proportional to the distance, as in the paper).
    pub profile_exponent: f64,
    /// Roll of a control point with K = 1 about the midrib, degrees (default 110).
    pub curl_deg: f64,
    /// Shrinkage towards O of a control point with K = 1, fraction (default 0.15).
    pub shrink: f64,
    /// Extra droop of the whole blade at its base, degrees (default 25).
    pub droop_deg: f64,
}

impl Default for Senescence {
    fn default() -> Self {
        Senescence {
            a: 0.3,
            b: 0.7,
            profile_exponent: 1.0,
            curl_deg: 110.0,
            shrink: 0.15,
            droop_deg: 25.0,
        }
    }
}

/// Times of the leaf shapes (paper eqs. 12–13 with the erratum: phase 2 runs from t1 to t2) and
/// the autumn colour, seconds from the start of the `seasons` clip.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SeasonTiming {
    /// t0: the young leaf starts to unfold, s (default 0.5).
    pub unfold_s: f64,
    /// t1: mature and flat, s (default 3; at least 0.01 s after t0).
    pub mature_s: f64,
    /// t2: senescent, s (default 8; at least 0.01 s after t1, at most 600).
    pub senescent_s: f64,
    /// How red the autumn leaf turns (anthocyanins), 0 = yellow to 1 = red (default 0).
    pub autumn_red: f64,
}

impl Default for SeasonTiming {
    fn default() -> Self {
        SeasonTiming {
            unfold_s: 0.5,
            mature_s: 3.0,
            senescent_s: 8.0,
            autumn_red: 0.0,
        }
    }
}

/// Leaf colours through the seasons, "#rrggbb".
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LeafColour {
    /// Lamina colour of a mature, healthy leaf.
    pub lamina: Colour,
    /// Colour of the veins.
    pub vein: Colour,
}

/// Where one leaf sits on the stem.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LeafPlacement {
    /// Height of the attachment along the stem, m, from 0 to the stem's height.
    pub attach_height_m: f64,
    /// Direction the leaf points to, degrees about +Y from +X.
    pub azimuth_deg: f64,
    /// Size relative to the table's leaf shape, in [0.05, 4]; default 1.
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A colour written "#rrggbb" (sRGB).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema, PartialEq)]
#[serde(transparent)]
pub struct Colour(#[schemars(regex(pattern = r"^#[0-9a-fA-F]{6}$"))] pub String);

impl Colour {
    /// The sRGB bytes, or None if the text is not "#rrggbb".
    pub fn rgb(&self) -> Option<[u8; 3]> {
        let hex = self.0.strip_prefix('#')?;
        if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
            return None;
        }
        let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
        Some([byte(0)?, byte(2)?, byte(4)?])
    }

    /// The colour in linear light, 0..1 per channel; black if invalid (validation rejects that).
    pub fn linear(&self) -> [f32; 3] {
        let [r, g, b] = self.rgb().unwrap_or([0, 0, 0]);
        [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b)]
    }
}

/// sRGB transfer function, byte to linear.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// One problem in a table: where it is and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct TableProblem {
    /// JSON path of the field, e.g. `flower.whorls[2].shapes.bud.width_m`; empty for syntax.
    pub path: String,
    pub message: String,
}

impl fmt::Display for TableProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

/// Why a table could not be used; names the file and every problem found.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{}", list_problems(file, problems))]
    Invalid {
        file: PathBuf,
        problems: Vec<TableProblem>,
    },
}

/// One line per problem, each starting with the file.
fn list_problems(file: &Path, problems: &[TableProblem]) -> String {
    let lines: Vec<String> = problems
        .iter()
        .map(|p| format!("{}: {p}", file.display()))
        .collect();
    lines.join("\n")
}

impl TableError {
    /// The problems listed, empty for I/O errors.
    pub fn problems(&self) -> &[TableProblem] {
        match self {
            TableError::Io { .. } => &[],
            TableError::Invalid { problems, .. } => problems,
        }
    }
}

/// Largest table file read, bytes (1 MiB): the bundled tables are about 5 KiB, so anything
/// near this is not a table (`/dev/zero`, a log file), and reading stops here.
pub const MAX_TABLE_BYTES: u64 = 1 << 20;

/// Reads and validates a table file: at most [`MAX_TABLE_BYTES`], UTF-8 (a leading byte-order
/// mark is skipped), one JSON object.
pub fn load(path: &Path) -> Result<SpeciesTable, TableError> {
    load_individual(path, Individual::Typical)
}

/// Reads and validates one individual of a table file (see [`parse_individual`]).
pub fn load_individual(path: &Path, who: Individual) -> Result<SpeciesTable, TableError> {
    let text = read_text(path)?;
    parse_individual(&text, who).map_err(|problems| TableError::Invalid {
        file: path.to_path_buf(),
        problems,
    })
}

/// A table file's text: at most [`MAX_TABLE_BYTES`], UTF-8.
pub fn read_text(path: &Path) -> Result<String, TableError> {
    let invalid = |message: String| TableError::Invalid {
        file: path.to_path_buf(),
        problems: vec![TableProblem {
            path: String::new(),
            message,
        }],
    };
    let bytes = read_capped(path).map_err(|source| TableError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    if bytes.len() as u64 > MAX_TABLE_BYTES {
        return Err(invalid(format!(
            "larger than {} KiB, the cap on a table's size: not a species table",
            MAX_TABLE_BYTES / 1024
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        invalid(format!(
            "not UTF-8 text (invalid byte at offset {}): save the table as UTF-8",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// How many numbers a table's text gives as ranges; 0 if it is not JSON or a range is
/// malformed (reading the table says why).
pub fn range_count(text: &str) -> usize {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|value| ranges::find(&value).ok())
        .map_or(0, |found| found.len())
}

/// At most one byte more than [`MAX_TABLE_BYTES`] of the file, so an endless file is refused
/// without reading it all.
fn read_capped(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    if is_pipe(&std::fs::metadata(path)?) {
        // Opening or reading a pipe could wait for ever for a writer.
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "a pipe or socket, not a table file",
        ));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_TABLE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(unix)]
fn is_pipe(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::FileTypeExt;
    meta.file_type().is_fifo() || meta.file_type().is_socket()
}

#[cfg(not(unix))]
fn is_pipe(_: &std::fs::Metadata) -> bool {
    false
}

/// Parses and validates table text; on failure, every problem with its path. A leading UTF-8
/// byte-order mark (which some Windows editors write) is skipped; the text must be one JSON
/// object (serde would otherwise read an array positionally as the table's fields).
pub fn parse(text: &str) -> Result<SpeciesTable, Vec<TableProblem>> {
    parse_individual(text, Individual::Typical)
}

/// Parses and validates one individual of a table: its ranges (`{"min": a, "max": b}` in place
/// of a number, see [`ranges`]) checked and resolved (at their midpoints for
/// [`Individual::Typical`], drawn from the seed for [`Individual::Seeded`]) before the typed
/// parse, so nothing after it sees a range. A table without ranges is every individual.
pub fn parse_individual(text: &str, who: Individual) -> Result<SpeciesTable, Vec<TableProblem>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let whole = |message: String| {
        vec![TableProblem {
            path: String::new(),
            message,
        }]
    };
    match text.trim_start().chars().next() {
        Some('{') => {}
        None => return Err(whole("empty file: expected a JSON object {…}".into())),
        Some(c) => {
            return Err(whole(format!(
                "a table is one JSON object {{…}} (the text starts with {})",
                first_value_kind(c)
            )))
        }
    }
    // A text that is not JSON is left to the typed reader, whose messages say where.
    if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
        let found = ranges::find(&value)?;
        if !found.is_empty() {
            return ranges::individual(&value, &found, who, |resolved| {
                checked(serde_path_to_error::deserialize(resolved).map_err(typed_problem)?)
            });
        }
    }
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let table: SpeciesTable =
        serde_path_to_error::deserialize(&mut deserializer).map_err(typed_problem)?;
    deserializer.end().map_err(|e| whole(e.to_string()))?;
    checked(table)
}

/// The table if the validator finds nothing wrong with it, else every problem.
fn checked(table: SpeciesTable) -> Result<SpeciesTable, Vec<TableProblem>> {
    let problems = validate(&table);
    if problems.is_empty() {
        Ok(table)
    } else {
        Err(problems)
    }
}

/// The typed reader's refusal, with its field path.
fn typed_problem(err: serde_path_to_error::Error<serde_json::Error>) -> Vec<TableProblem> {
    let path = err.path().to_string();
    let inner = err.into_inner();
    let message = match inner.classify() {
        serde_json::error::Category::Data => strip_position(&inner.to_string()),
        _ => inner.to_string(),
    };
    vec![TableProblem {
        path: if path == "." { String::new() } else { path },
        message,
    }]
}

/// What a JSON value starting with `c` is, for the message refusing a non-object table.
fn first_value_kind(c: char) -> String {
    match c {
        '[' => "an array '['".into(),
        '"' => "a string".into(),
        '-' | '0'..='9' => "a number".into(),
        't' | 'f' => "a boolean".into(),
        'n' => "null".into(),
        other => format!("{other:?}, which is not JSON"),
    }
}

/// serde_json appends " at line L column C" to data errors; the field path says more, but the
/// position still helps in a long file, so it is kept in a shorter form.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => format!("{} ({})", &message[..i], &message[i + 4..]),
        None => message.to_string(),
    }
}

/// The JSON Schema of the tables, generated from these types.
/// Every number in it may also be a range `{"min": a, "max": b}` ([`ranges::allow_ranges`]).
pub fn json_schema() -> String {
    let mut schema = schemars::schema_for!(SpeciesTable);
    ranges::allow_ranges(&mut schema);
    serde_json::to_string_pretty(&schema).expect("schema serialises") + "\n"
}

/// The schema of the types as serde reads them (no ranges), as JSON: where [`ranges`] looks up
/// which fields are numbers.
fn raw_schema() -> &'static serde_json::Value {
    static SCHEMA: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(|| {
        serde_json::to_value(schemars::schema_for!(SpeciesTable)).expect("schema serialises")
    })
}
