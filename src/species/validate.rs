//! Semantic checks of a parsed table: ranges, counts and cross-field rules that serde's types
//! cannot express. Every problem is collected (not just the first) with its JSON path and a
//! message saying what was expected and what was found.
//!
//! The ranges are physical: the smallest sizes are what a visible flower part can be (a
//! millimetre-wide petal, a 10 µm tissue), not what f64 can hold; a width of 1e-320 m would pass
//! `> 0` and then give a petal without area. Key times must be at least [`MIN_KEY_INTERVAL_S`]
//! apart so that they stay distinct, increasing animation times once stored as f32.

use super::{Colour, LaminaShape, Optics, SpeciesTable, TableProblem, MAX_VEIN_RELIEF};

/// Upper bound on organs in one flower: beyond this a table is surely a typo (a double lotus has
/// about 100 tepals).
pub const MAX_PETALS_PER_FLOWER: u32 = 200;
/// Upper bound on organs in one whorl.
pub const MAX_PER_WHORL: u32 = 64;
/// Upper bound on leaves per plant.
pub const MAX_LEAVES: usize = 64;
/// Shortest petal or leaf blade, length and width, m (1 mm).
pub const MIN_BLADE_M: f64 = 1e-3;
/// Longest petal or leaf blade, length and width, m.
pub const MAX_BLADE_M: f64 = 2.0;
/// Thinnest stem segment radius, m (0.2 mm, a thread-like pedicel).
pub const MIN_STEM_RADIUS_M: f64 = 2e-4;
/// Lowest stem segment, m (1 mm).
pub const MIN_SEGMENT_HEIGHT_M: f64 = 1e-3;
/// Smallest receptacle and attachment radius, m (0.5 mm).
pub const MIN_RECEPTACLE_RADIUS_M: f64 = 5e-4;
/// Lightest petal tissue, kg/m² (5 g/m²; thin petals weigh about 30–100 g/m²).
pub const MIN_AREAL_DENSITY_KG_M2: f64 = 5e-3;
/// Thinnest petal, m (10 µm, a few cell layers).
pub const MIN_PETAL_THICKNESS_M: f64 = 1e-5;
/// Largest attachment strength at the fall clip's start, in petal weights.
pub const MAX_DETACH_LOAD_WEIGHTS: f64 = 1000.0;
/// Smallest leaf scale (a leaf 1/20 of the table's blade).
pub const MIN_LEAF_SCALE: f64 = 0.05;
/// Smallest senescence weight a or b: below this the curl factor is nil.
pub const MIN_CURL_WEIGHT: f64 = 0.01;
/// Shortest interval between consecutive key times (bud → opening → bloom, unfold → mature →
/// senescent), s: 10 ms keeps them distinct as f32 up to hours.
pub const MIN_KEY_INTERVAL_S: f64 = 0.01;
/// Latest key time of a clip's table timing, s.
pub const MAX_TIME_S: f64 = 600.0;
/// Longest lag, jitter or interval, s.
pub const MAX_DELAY_S: f64 = 60.0;

/// A number for a message: plain when short (0.25, 12), in exponent form when it would be long
/// (1e308, 1e-320), so a huge value does not print as 309 digits.
pub fn compact(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Collects every problem of a table with its field path; the organ blocks
/// (`super::organs`) add their own checks to it.
pub(super) struct Checker {
    pub(super) problems: Vec<TableProblem>,
}

impl Checker {
    pub(super) fn fail(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.problems.push(TableProblem {
            path: path.into(),
            message: message.into(),
        });
    }

    /// `value` must lie in `[min, max]`.
    pub(super) fn range(&mut self, path: &str, value: f64, min: f64, max: f64) {
        if !value.is_finite() {
            self.fail(path, format!("must be a finite number (got {value})"));
        } else if value < min || value > max {
            self.fail(
                path,
                format!(
                    "must be in [{}, {}] (got {})",
                    compact(min),
                    compact(max),
                    compact(value)
                ),
            );
        }
    }

    /// `value` must be positive and lie in `[min, max]`; a value ≤ 0 is reported as such.
    pub(super) fn positive(&mut self, path: &str, value: f64, min: f64, max: f64) {
        if value.is_finite() && value <= 0.0 {
            self.fail(path, format!("must be > 0 (got {})", compact(value)));
        } else {
            self.range(path, value, min, max);
        }
    }

    /// Each named time must be at least [`MIN_KEY_INTERVAL_S`] later than the one before it,
    /// e.g. bud_s < opening_s < bloom_s.
    fn increasing(&mut self, prefix: &str, times: &[(&str, f64)]) {
        for pair in times.windows(2) {
            let ((before, t0), (name, t1)) = (pair[0], pair[1]);
            // The slack absorbs decimal rounding: 590.01 − 590 is 0.00999… in binary.
            if t0.is_finite() && t1.is_finite() && t1 - t0 < MIN_KEY_INTERVAL_S - 1e-9 {
                self.fail(
                    format!("{prefix}.{name}"),
                    format!(
                        "must be later than {before} {} by at least {MIN_KEY_INTERVAL_S} s (got {})",
                        compact(t0),
                        compact(t1)
                    ),
                );
            }
        }
    }

    pub(super) fn colour(&mut self, path: &str, colour: &Colour) {
        if colour.rgb().is_none() {
            let shown: String = colour.0.chars().take(40).collect();
            self.fail(
                path,
                format!("must be a colour \"#rrggbb\" (got {shown:?})"),
            );
        }
    }

    pub(super) fn angle(&mut self, path: &str, degrees: f64) {
        self.range(path, degrees, -360.0, 360.0);
    }

    fn lamina(&mut self, path: &str, s: &LaminaShape) {
        let field = |name: &str| format!("{path}.{name}");
        self.positive(&field("length_m"), s.length_m, MIN_BLADE_M, MAX_BLADE_M);
        self.positive(&field("width_m"), s.width_m, MIN_BLADE_M, MAX_BLADE_M);
        self.range(&field("widest_at"), s.widest_at, 0.35, 0.65);
        let cup_max = if s.length_m.is_finite() {
            s.length_m.max(0.0)
        } else {
            MAX_BLADE_M
        };
        self.range(&field("cup_m"), s.cup_m, 0.0, cup_max);
        self.range(&field("groove"), s.groove, 0.0, 0.9);
        self.range(&field("fold_deg"), s.fold_deg, 0.0, 89.0);
        self.range(&field("tilt_deg"), s.tilt_deg, -30.0, 180.0);
        self.range(&field("curl_deg"), s.curl_deg, -180.0, 180.0);
        self.range(&field("curl_from"), s.curl_from, 0.0, 0.9);
    }

    /// An organ's optics: fractions and roughnesses in [0, 1], a physical index of refraction.
    fn optics(&mut self, path: &str, o: &Optics) {
        let unit = [
            ("transmission", o.transmission),
            ("specular", o.specular),
            ("sheen_roughness", o.sheen_roughness),
            ("clearcoat", o.clearcoat),
            ("clearcoat_roughness", o.clearcoat_roughness),
        ];
        for (field, value) in unit {
            self.range(&format!("{path}.{field}"), value, 0.0, 1.0);
        }
        if let Some(r) = o.roughness {
            self.range(&format!("{path}.roughness"), r, 0.0, 1.0);
        }
        self.range(&format!("{path}.ior"), o.ior, 1.0, 2.5);
        self.range(
            &format!("{path}.vein_relief"),
            o.vein_relief,
            0.0,
            MAX_VEIN_RELIEF,
        );
        if let Some(sheen) = &o.sheen_color {
            self.colour(&format!("{path}.sheen_color"), sheen);
        }
    }
}

/// All problems of a parsed table; empty when it can be built.
pub fn validate(table: &SpeciesTable) -> Vec<TableProblem> {
    let mut c = Checker {
        problems: Vec::new(),
    };
    if table.sources.is_empty() {
        c.fail("sources", "must name at least one source for the figures");
    }
    check_stem(&mut c, table);
    check_flower(&mut c, table);
    check_leaves(&mut c, table);
    check_fall(&mut c, table);
    if let Some(size) = table.texture_size {
        let sizes = crate::texture::TEXTURE_SIZES;
        c.range(
            "texture_size",
            size as f64,
            *sizes.start() as f64,
            *sizes.end() as f64,
        );
    }
    super::organs::validate(&mut c, table);
    super::habit::validate(&mut c, table);
    c.problems
}

fn check_stem(c: &mut Checker, table: &SpeciesTable) {
    let segments = &table.stem.segments;
    if segments.len() != 5 {
        c.fail(
            "stem.segments",
            format!("must have exactly 5 segments (got {})", segments.len()),
        );
    }
    for (i, seg) in segments.iter().enumerate() {
        let p = format!("stem.segments[{i}]");
        let (low, high) = (MIN_STEM_RADIUS_M, 0.2);
        c.positive(
            &format!("{p}.bottom_radius_m"),
            seg.bottom_radius_m,
            low,
            high,
        );
        c.positive(&format!("{p}.top_radius_m"), seg.top_radius_m, low, high);
        c.range(&format!("{p}.alpha_deg"), seg.alpha_deg, 0.0, 59.9);
        c.angle(&format!("{p}.azimuth_deg"), seg.azimuth_deg);
        c.positive(
            &format!("{p}.height_m"),
            seg.height_m,
            MIN_SEGMENT_HEIGHT_M,
            5.0,
        );
        let previous_top = match i {
            0 => continue,
            _ => segments[i - 1].top_radius_m,
        };
        let gap = (seg.bottom_radius_m - previous_top).abs();
        if gap.is_nan() || gap > 1e-9 {
            c.fail(
                format!("{p}.bottom_radius_m"),
                format!(
                    "must equal the previous segment's top_radius_m {} (got {}): segments are chained",
                    compact(previous_top),
                    compact(seg.bottom_radius_m)
                ),
            );
        }
    }
    c.colour("stem.color", &table.stem.color);
}

fn check_flower(c: &mut Checker, table: &SpeciesTable) {
    let flower = &table.flower;
    c.range("flower.head_tilt_deg", flower.head_tilt_deg, -90.0, 90.0);
    c.positive(
        "flower.receptacle_radius_m",
        flower.receptacle_radius_m,
        MIN_RECEPTACLE_RADIUS_M,
        0.1,
    );
    c.colour("flower.receptacle_color", &flower.receptacle_color);
    c.positive(
        "flower.petal_areal_density_kg_m2",
        flower.petal_areal_density_kg_m2,
        MIN_AREAL_DENSITY_KG_M2,
        2.0,
    );
    c.positive(
        "flower.petal_thickness_m",
        flower.petal_thickness_m,
        MIN_PETAL_THICKNESS_M,
        0.01,
    );
    let b = &flower.bloom;
    c.range("flower.bloom.bud_s", b.bud_s, 0.0, MAX_TIME_S);
    c.range("flower.bloom.opening_s", b.opening_s, 0.0, MAX_TIME_S);
    c.range("flower.bloom.bloom_s", b.bloom_s, 0.0, MAX_TIME_S);
    c.increasing(
        "flower.bloom",
        &[
            ("bud_s", b.bud_s),
            ("opening_s", b.opening_s),
            ("bloom_s", b.bloom_s),
        ],
    );
    c.range("flower.bloom.whorl_lag_s", b.whorl_lag_s, 0.0, MAX_DELAY_S);
    c.range(
        "flower.bloom.petal_jitter_s",
        b.petal_jitter_s,
        0.0,
        MAX_DELAY_S,
    );

    let inner_lag = flower.whorls.len().saturating_sub(1) as f64 * b.whorl_lag_s;
    let last_open = b.bloom_s + inner_lag + b.petal_jitter_s;
    if last_open.is_finite() && last_open > MAX_TIME_S {
        c.fail(
            "flower.bloom.whorl_lag_s",
            format!(
                "the last petal would open at {} s (bloom_s + lag per whorl further in + petal_jitter_s); at most {MAX_TIME_S} s",
                compact(last_open)
            ),
        );
    }
    if flower.whorls.is_empty() {
        c.fail("flower.whorls", "must have at least one whorl");
    }
    let total: u64 = flower.whorls.iter().map(|w| w.count as u64).sum();
    if total > MAX_PETALS_PER_FLOWER as u64 {
        c.fail(
            "flower.whorls",
            format!("at most {MAX_PETALS_PER_FLOWER} organs in all (got {total})"),
        );
    }
    for (i, w) in flower.whorls.iter().enumerate() {
        check_whorl(c, &format!("flower.whorls[{i}]"), w);
    }
}

fn check_whorl(c: &mut Checker, p: &str, w: &super::Whorl) {
    if let Some(optics) = &w.optics {
        c.optics(&format!("{p}.optics"), optics);
    }
    if w.count == 0 || w.count > MAX_PER_WHORL {
        c.fail(
            format!("{p}.count"),
            format!("must be in [1, {MAX_PER_WHORL}] (got {})", w.count),
        );
    }
    if let Some(angles) = &w.angles_deg {
        if angles.len() != w.count as usize {
            c.fail(
                format!("{p}.angles_deg"),
                format!(
                    "must list one angle per organ: {} (got {})",
                    w.count,
                    angles.len()
                ),
            );
        }
        // Only the angles that can be used: a list of a million entries gives one message.
        for (k, a) in angles.iter().enumerate().take(MAX_PER_WHORL as usize) {
            c.angle(&format!("{p}.angles_deg[{k}]"), *a);
        }
    }
    c.angle(&format!("{p}.phase_deg"), w.phase_deg);
    if let Some(d) = w.divergence_deg {
        c.angle(&format!("{p}.divergence_deg"), d);
    }
    c.range(&format!("{p}.attach_height_m"), w.attach_height_m, 0.0, 0.2);
    if let Some(r) = w.attach_radius_m {
        c.positive(
            &format!("{p}.attach_radius_m"),
            r,
            MIN_RECEPTACLE_RADIUS_M,
            0.2,
        );
    }
    c.colour(&format!("{p}.color.base"), &w.color.base);
    c.colour(&format!("{p}.color.tip"), &w.color.tip);
    c.colour(&format!("{p}.color.vein"), &w.color.vein);
    if let Some(s) = &w.color.spots {
        c.colour(&format!("{p}.color.spots"), s);
    }
    c.lamina(&format!("{p}.shapes.bud"), &w.shapes.bud);
    c.lamina(&format!("{p}.shapes.opening"), &w.shapes.opening);
    c.lamina(&format!("{p}.shapes.bloom"), &w.shapes.bloom);
}

fn check_leaves(c: &mut Checker, table: &SpeciesTable) {
    let leaves = &table.leaves;
    c.colour("leaves.color.lamina", &leaves.color.lamina);
    c.colour("leaves.color.vein", &leaves.color.vein);
    c.lamina("leaves.young", &leaves.young);
    c.lamina("leaves.mature", &leaves.mature);
    check_peltate(c, leaves);
    if let Some(optics) = &leaves.optics {
        c.optics("leaves.optics", optics);
    }
    if leaves.items.len() > MAX_LEAVES {
        c.fail(
            "leaves.items",
            format!("at most {MAX_LEAVES} leaves (got {})", leaves.items.len()),
        );
    }
    let stem_height: f64 = table
        .stem
        .segments
        .iter()
        .map(|s| s.height_m)
        .filter(|h| h.is_finite())
        .map(|h| h.max(0.0))
        .sum();
    for (i, leaf) in leaves.items.iter().enumerate().take(MAX_LEAVES) {
        let p = format!("leaves.items[{i}]");
        c.range(
            &format!("{p}.attach_height_m"),
            leaf.attach_height_m,
            0.0,
            stem_height,
        );
        c.angle(&format!("{p}.azimuth_deg"), leaf.azimuth_deg);
        c.positive(&format!("{p}.scale"), leaf.scale, MIN_LEAF_SCALE, 4.0);
    }
    check_senescence(c, &leaves.senescence);
    let seasons = &leaves.seasons;
    c.range("leaves.seasons.unfold_s", seasons.unfold_s, 0.0, MAX_TIME_S);
    c.range("leaves.seasons.mature_s", seasons.mature_s, 0.0, MAX_TIME_S);
    c.increasing(
        "leaves.seasons",
        &[
            ("unfold_s", seasons.unfold_s),
            ("mature_s", seasons.mature_s),
            ("senescent_s", seasons.senescent_s),
        ],
    );
    c.range(
        "leaves.seasons.senescent_s",
        seasons.senescent_s,
        0.0,
        MAX_TIME_S,
    );
    c.range("leaves.seasons.autumn_red", seasons.autumn_red, 0.0, 1.0);
}

/// A peltate blade reads its key shapes as a round blade (see `Leaves::peltate`): widest
/// through its centre, no groove or fold, its margins rolled inwards by at most 180°.
fn check_peltate(c: &mut Checker, leaves: &super::Leaves) {
    if !leaves.peltate {
        if leaves.margin_wave != 0.0 {
            c.fail(
                "leaves.margin_wave",
                format!(
                    "only a peltate blade (leaves.peltate: true) has a waved margin here (got {})",
                    compact(leaves.margin_wave)
                ),
            );
        }
        return;
    }
    c.range("leaves.margin_wave", leaves.margin_wave, 0.0, 0.2);
    for (key, s) in [("young", &leaves.young), ("mature", &leaves.mature)] {
        let p = format!("leaves.{key}");
        let round = "a peltate blade is round, attached at its centre";
        // Out of the plain blade's ranges, `lamina` has said so already.
        if (0.35..=0.65).contains(&s.widest_at) && s.widest_at != 0.5 {
            let got = compact(s.widest_at);
            c.fail(
                format!("{p}.widest_at"),
                format!("must be 0.5 (got {got}): {round}, widest through the centre"),
            );
        }
        for (field, value) in [("groove", s.groove), ("fold_deg", s.fold_deg)] {
            if value != 0.0 {
                c.fail(
                    format!("{p}.{field}"),
                    format!("must be 0 (got {}): {round}", compact(value)),
                );
            }
        }
        if (-180.0..0.0).contains(&s.curl_deg) {
            c.fail(
                format!("{p}.curl_deg"),
                format!(
                    "must be in [0, 180] (got {}): a peltate blade's margins roll inwards",
                    compact(s.curl_deg)
                ),
            );
        }
    }
}

fn check_senescence(c: &mut Checker, sen: &super::Senescence) {
    c.positive("leaves.senescence.a", sen.a, MIN_CURL_WEIGHT, 2.0);
    c.positive("leaves.senescence.b", sen.b, MIN_CURL_WEIGHT, 2.0);
    if sen.a.is_finite() && sen.b.is_finite() && sen.b <= sen.a {
        c.fail(
            "leaves.senescence.b",
            format!(
                "must be larger than a = {} (got {}): leaves curl more across than along",
                compact(sen.a),
                compact(sen.b)
            ),
        );
    }
    let p = "leaves.senescence";
    c.range(
        &format!("{p}.profile_exponent"),
        sen.profile_exponent,
        0.25,
        4.0,
    );
    c.range(&format!("{p}.curl_deg"), sen.curl_deg, 0.0, 180.0);
    c.range(&format!("{p}.shrink"), sen.shrink, 0.0, 0.6);
    c.range(&format!("{p}.droop_deg"), sen.droop_deg, -90.0, 90.0);
}

fn check_fall(c: &mut Checker, table: &SpeciesTable) {
    let fall = &table.fall;
    for (name, value) in [
        ("release_start_s", fall.release_start_s),
        ("whorl_interval_s", fall.whorl_interval_s),
        ("petal_interval_s", fall.petal_interval_s),
        ("jitter_s", fall.jitter_s),
    ] {
        c.range(&format!("fall.{name}"), value, 0.0, MAX_DELAY_S);
    }
    c.range("fall.wilt_s", fall.wilt_s, 0.0, MAX_DELAY_S);
    c.range("fall.wilt_droop_deg", fall.wilt_droop_deg, 0.0, 60.0);
    c.range(
        "fall.detach_load_weights",
        fall.detach_load_weights,
        0.0,
        MAX_DETACH_LOAD_WEIGHTS,
    );
    let whorls = &table.flower.whorls;
    let most = whorls.iter().map(|w| w.count).max().unwrap_or(1).max(1);
    let last_release = fall.release_start_s
        + whorls.len().saturating_sub(1) as f64 * fall.whorl_interval_s
        + (most - 1) as f64 * fall.petal_interval_s
        + fall.jitter_s;
    if last_release.is_finite() && last_release > MAX_TIME_S {
        c.fail(
            "fall.petal_interval_s",
            format!(
                "the last petal would be released at {} s (release_start_s + whorl_interval_s per whorl + petal_interval_s per petal + jitter_s); at most {MAX_TIME_S} s",
                compact(last_release)
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::compact;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(compact(0.25), "0.25");
        assert_eq!(compact(-3.0), "-3");
        assert_eq!(compact(1e308), "1e308");
        assert_eq!(compact(1e-320), "1e-320");
        assert_eq!(compact(0.0), "0");
    }
}
