//! Wind near the ground: a mean speed from the Beaufort scale at 10 m, a logarithmic profile
//! over grass, and a seeded, spatially coherent turbulent field with surface-layer scales.
//!
//! - Beaufort speeds at 10 m (WMO, Manual on Codes No. 306): 0 calm < 0.3 m/s; 3 gentle breeze
//!   3.4–5.4 m/s; 6 strong breeze 10.8–13.8 m/s. The presets take 0.2, 4.4 and 12.3 m/s.
//! - Mean profile U(z) = U₁₀·ln(z/z₀)/ln(10/z₀), zero below z₀, with z₀ = 0.03 m for short
//!   grass (WMO Guide No. 8, Annex: Davenport roughness class 3 "open"); friction velocity
//!   u* = κ·U₁₀/ln(10/z₀), κ = 0.40 (the same log law).
//! - Turbulence at the reference height z_r (the flower's height): standard deviations
//!   σ_u, σ_v, σ_w = 2.5, 1.9, 1.25 u*, constant with height in the neutral surface layer
//!   (Panofsky & Dutton 1984; Kaimal & Finnigan 1994 give σ_w = 1.25 u*); integral length
//!   scales L_u, L_v, L_w = 5.5, 1.6, 0.34 z_r, those of Kaimal et al. 1972's neutral spectra
//!   nS/u*² = A·f/(1 + B·f)^{5/3} (L = B·z/6; L_u ≈ 2.7 m at 0.5 m): the vertical eddies are
//!   about a third of the height, the along-wind ones several times it.
//! - The field: random Fourier modes (Kraichnan 1970), `MODES_PER_COMPONENT` per component,
//!   each σ·√(2/N)·cos(k·(x − U_r·t) + ω·t + φ): carried by the mean wind at z_r (Taylor's
//!   frozen turbulence) and decaying in the moving frame. Wave vectors are drawn from the 3D
//!   Cauchy law of scale 1/L and frequencies from the Cauchy law of scale 1/T_m, which makes
//!   the ensemble correlation exactly R(r, τ) = σ²·exp(−|r − U_r·τ|/L)·exp(−|τ|/T_m): an
//!   exponential (von Kármán-like, f⁻² tail) correlation of integral scale L in every
//!   direction, the gust a petal 25 m away feels is independent of this one's. At a fixed
//!   point the integral time scale is T_E = 1/(U_r/L + 1/T_m).
//! - Why the eddies decay (T_m = L/σ, the eddy turnover time; derived, not measured): a frozen
//!   field carried at the mean wind gives a petal drifting with the air one constant gust, and
//!   a lotus petal (descent 0.3–0.4 m/s) hovered for 120 s on an updraft of σ_w ≈ 1 m/s in
//!   the strong breeze (tried and reverted in session 2). With decay, the vertical gust a
//!   drifting petal feels changes over T_m,w = L_w/σ_w = 0.27·z/u* (0.45 s at 0.5 m in the
//!   breeze; Hanna 1982's Lagrangian 0.5·z/σ_w = 0.4·z/u* is of the same size), and one that
//!   falls through eddies of L_w ≈ 0.34·z meets new ones within L_w/v_fall: up- and downdrafts
//!   alternate and cancel, so a petal lingers but is not held up. The price: T_E is shorter
//!   than Kaimal's frozen L/U by the factor 1/(1 + σ/U_r) (−26 % for u, −15 % for w at 0.5 m).
//! - Near the ground the fluctuations die with the mean wind: below z_r they scale with
//!   U(z)/U(z_r) (zero at z₀, where the grass blocks the flow), above it they stay at their
//!   reference size (σ constant with height). This is also what keeps a petal that has
//!   landed from being lifted again by a vertical gust.
//! - Cost: a petal samples the field at its centre of mass (a petal of a few cm is far smaller
//!   than L_u and L_v and about a third of L_w) at the ends of 10 ms spans of its path, and
//!   interpolates between them, as the former gust history did; `air_load` spreads it over
//!   the facets with the mean profile. 3 × 24 modes with a polynomial cosine.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::cell::Cell;

/// The three winds of the paper, by Beaufort number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Beaufort {
    /// Force 0.
    Calm,
    /// Force 3, "gentle breeze".
    Breeze,
    /// Force 6, "strong breeze".
    Strong,
}

impl Beaufort {
    pub const ALL: [Beaufort; 3] = [Beaufort::Calm, Beaufort::Breeze, Beaufort::Strong];

    /// Mean speed at 10 m, m/s: the middle of the Beaufort band (calm: below 0.3).
    pub fn speed_at_10m(self) -> f64 {
        match self {
            Beaufort::Calm => 0.2,
            Beaufort::Breeze => 4.4,
            Beaufort::Strong => 12.3,
        }
    }

    /// `calm`, `breeze`, `strong`: the clip suffix and the CLI word.
    pub fn name(self) -> &'static str {
        match self {
            Beaufort::Calm => "calm",
            Beaufort::Breeze => "breeze",
            Beaufort::Strong => "strong",
        }
    }

    pub fn from_name(name: &str) -> Option<Beaufort> {
        Beaufort::ALL.into_iter().find(|b| b.name() == name)
    }
}

/// Roughness length of short grass, m.
pub const GRASS_ROUGHNESS_M: f64 = 0.03;
/// Default reference height of the turbulence statistics (a flower's height), m.
pub const GUST_REFERENCE_HEIGHT_M: f64 = 0.5;
/// Lowest reference height, m: the surface-layer scalings hold above the grass (2–3 times its
/// height, Kaimal & Finnigan 1994), not inside it.
pub const MIN_REFERENCE_HEIGHT_M: f64 = 0.1;
/// Von Kármán's constant of the log law.
pub const VON_KARMAN: f64 = 0.40;
/// σ/u* along, across and vertical in the neutral surface layer (Panofsky & Dutton 1984:
/// 2.4–2.55, 1.9, 1.25; Kaimal & Finnigan 1994: σ_w = 1.25 u*).
pub const SIGMA_OVER_FRICTION_VELOCITY: [f64; 3] = [2.5, 1.9, 1.25];
/// Integral length scale over height, along, across and vertical: Kaimal et al. 1972's
/// neutral spectra nS/u*² = A·f/(1 + B·f)^{5/3} (B = 33, 9.5; w: 2f/(1 + 5.3 f^{5/3})) have
/// L = B·z/6 = 5.5 z, 1.6 z and 0.34 z (derived in shared/physics-references.md §6).
pub const LENGTH_OVER_HEIGHT: [f64; 3] = [5.5, 1.6, 0.34];
/// Random Fourier modes per velocity component.
pub const MODES_PER_COMPONENT: usize = 24;
/// Wave numbers and frequencies are redrawn beyond this many times their scale (1/L, 1/T_m):
/// the Cauchy laws' far tails (0.1 % of the modes) would carry nothing a petal can feel and
/// only make phases huge.
const CAUCHY_TAIL_CUT: f64 = 1e3;

/// A point the wind is sampled at over time, with what does not depend on the time
/// ([`Wind::fixed_point`]).
#[derive(Clone, Debug)]
pub struct FixedPoint {
    pub point: DVec3,
    /// The mean wind there, m/s.
    pub mean: DVec3,
    /// [`Wind::turbulence_scale`] at its height.
    pub turbulence_scale: f64,
    /// Each mode's k·x there, rad.
    spatial: Vec<f64>,
}

/// One random Fourier mode: amplitude·cos(k·x + ν·t + φ), with ν = ω − k·U_r the frequency
/// at a fixed point of a mode that decays at ω in the frame moving with the mean wind.
#[derive(Clone, Copy, Debug)]
struct Mode {
    /// Wave vector, rad/m (world frame).
    k: DVec3,
    /// Frequency at a fixed point, rad/s.
    nu: f64,
    /// Phase, rad.
    phase: f64,
    /// World-frame velocity amplitude, m/s.
    amplitude: DVec3,
}

/// A wind: mean profile plus one seeded turbulent field shared by every petal of one fall.
#[derive(Clone, Debug)]
pub struct Wind {
    /// Mean speed at 10 m, m/s.
    pub speed_at_10m: f64,
    /// Unit direction the wind blows towards (horizontal), default +X.
    pub direction: DVec3,
    /// Roughness length z₀, m.
    pub roughness_m: f64,
    /// Height at which the turbulence has the scales below, m.
    pub reference_height_m: f64,
    /// Friction velocity u*, m/s.
    pub friction_velocity: f64,
    /// Standard deviations of the turbulence (along, across, vertical), m/s.
    pub gust_sigma: DVec3,
    /// Integral length scales (along, across, vertical), m.
    pub gust_length_m: DVec3,
    /// Lifetime of the eddies in the frame moving with the mean wind, L/σ (along, across,
    /// vertical), s.
    pub eddy_lifetime_s: DVec3,
    /// A uniform velocity added everywhere, m/s (zero for the Beaufort winds).
    pub uniform: DVec3,
    modes: Vec<Mode>,
    /// The same modes by component (structure of arrays), as `gust` reads them.
    field: ModeField,
    /// The span of the path last sampled (`sample`): one petal at a time samples a wind.
    span: Cell<Option<GustSpan>>,
}

/// The turbulence at both ends of one span of a body's path, from `start` at `velocity`.
#[derive(Clone, Copy, Debug)]
struct GustSpan {
    /// The span's index, t/`GUST_SPAN_S` rounded down.
    slot: f64,
    start: DVec3,
    velocity: DVec3,
    begin: DVec3,
    end: DVec3,
}

/// Length of the spans over which a body's turbulence is interpolated, s (the field's
/// shortest time scale at petal heights, L_w/U ≈ 0.03 s in the strong breeze at 0.5 m, is
/// three spans).
pub const GUST_SPAN_S: f64 = 0.01;
/// How far a body may stray from the span's straight path before the span is re-evaluated,
/// m: curvature within 10 ms (gravity: 0.5 mm) stays inside it.
pub const GUST_PATH_TOLERANCE_M: f64 = 2e-3;

impl Wind {
    /// A wind of the given strength towards +X with its turbulence at the default reference
    /// height, seeded by `seed`.
    pub fn new(strength: Beaufort, seed: u64) -> Wind {
        Wind::with_speed(strength.speed_at_10m(), seed, GUST_REFERENCE_HEIGHT_M)
    }

    /// A wind of the given strength whose turbulence has the scales of `reference_height_m`
    /// (clamped to at least [`MIN_REFERENCE_HEIGHT_M`]).
    pub fn at_reference_height(strength: Beaufort, seed: u64, reference_height_m: f64) -> Wind {
        Wind::with_speed(strength.speed_at_10m(), seed, reference_height_m)
    }

    /// A wind of mean speed `speed_at_10m` (m/s) towards +X.
    pub fn with_speed(speed_at_10m: f64, seed: u64, reference_height_m: f64) -> Wind {
        let z0 = GRASS_ROUGHNESS_M;
        let z_r = reference_height_m.max(MIN_REFERENCE_HEIGHT_M);
        let u_star = VON_KARMAN * speed_at_10m / (10.0 / z0).ln();
        let sigma = DVec3::from_array(SIGMA_OVER_FRICTION_VELOCITY) * u_star;
        let length = DVec3::from_array(LENGTH_OVER_HEIGHT) * z_r;
        let mut wind = Wind {
            speed_at_10m,
            direction: DVec3::X,
            roughness_m: z0,
            reference_height_m: z_r,
            friction_velocity: u_star,
            gust_sigma: sigma,
            gust_length_m: length,
            eddy_lifetime_s: length / sigma.max(DVec3::splat(1e-12)),
            uniform: DVec3::ZERO,
            modes: Vec::new(),
            field: ModeField::default(),
            span: Cell::new(None),
        };
        if u_star > 0.0 {
            wind.modes = wind.draw_modes(seed);
            wind.field = ModeField::of(&wind.modes);
        }
        wind
    }

    /// A steady, uniform wind (no profile, no turbulence): for tests of invariance.
    pub fn uniform(velocity: DVec3) -> Wind {
        let mut w = Wind::with_speed(0.0, 0, GUST_REFERENCE_HEIGHT_M);
        w.uniform = velocity;
        w
    }

    /// Mean wind speed at height z, m/s.
    pub fn mean_speed(&self, z: f64) -> f64 {
        log_profile(self.speed_at_10m, z, self.roughness_m)
    }

    /// The mean wind at the reference height, which carries the eddies, m/s.
    pub fn advection(&self) -> DVec3 {
        self.direction * self.mean_speed(self.reference_height_m)
    }

    /// Integral time scale of each component at a fixed point at the reference height,
    /// T_E = 1/(U_r/L + 1/T_m), s.
    pub fn eulerian_time_scale_s(&self) -> DVec3 {
        let u = self.mean_speed(self.reference_height_m);
        DVec3::ONE / (DVec3::splat(u) / self.gust_length_m + DVec3::ONE / self.eddy_lifetime_s)
    }

    /// How much of the turbulence is left at height z: U(z)/U(z_r) below the reference
    /// height (0 at z₀), 1 above.
    pub fn turbulence_scale(&self, z: f64) -> f64 {
        if z <= self.roughness_m {
            return 0.0;
        }
        ((z / self.roughness_m).ln() / (self.reference_height_m / self.roughness_m).ln()).min(1.0)
    }

    /// The turbulent velocity field (before the near-ground scaling) at a world point and
    /// time, m/s: one cosine per mode.
    pub fn gust(&self, p: DVec3, t: f64) -> DVec3 {
        let f = &self.field;
        self.sum_modes(|i| f.kx[i] * p.x + f.ky[i] * p.y + f.kz[i] * p.z + f.nu[i] * t + f.phase[i])
    }

    /// [`Wind::gust`] at a fixed point: each mode's k·x taken from `p` (summed in the same
    /// order, so the same angle and the same velocity bit for bit).
    fn gust_fixed(&self, p: &FixedPoint, t: f64) -> DVec3 {
        let f = &self.field;
        self.sum_modes(|i| p.spatial[i] + f.nu[i] * t + f.phase[i])
    }

    /// Σ amplitude·cos(arg(i)) over the modes.
    #[inline(always)]
    fn sum_modes(&self, arg: impl Fn(usize) -> f64) -> DVec3 {
        let f = &self.field;
        let mut value = DVec3::ZERO;
        // The cosines in chunks of eight, in mode order, each mode's term added in turn: the
        // same sum as one mode at a time, from flat arrays the compiler can keep in registers
        // and the cosines of a chunk side by side in vector lanes (`cos_lanes`).
        let mut cosines = [0.0f64; LANES];
        for start in (0..f.nu.len()).step_by(LANES) {
            let end = (start + LANES).min(f.nu.len());
            if end - start == LANES {
                let mut theta = [0.0f64; LANES];
                for (j, th) in theta.iter_mut().enumerate() {
                    *th = arg(start + j);
                }
                cosines = cos_lanes(theta);
            } else {
                for (j, c) in cosines[..end - start].iter_mut().enumerate() {
                    *c = cos(arg(start + j));
                }
            }
            for (j, c) in cosines[..end - start].iter().enumerate() {
                value += f.amplitude[start + j] * *c;
            }
        }
        value
    }

    /// An upper bound of the wind speed anywhere at or below height `z` at any time, m/s:
    /// the mean profile there, every mode's amplitude at once (no cosine exceeds 1, the
    /// polynomial one by less than 1e-8, covered by the 1e-6 slack) and the uniform wind.
    pub fn speed_bound_below(&self, z: f64) -> f64 {
        let modes: f64 = self.field.amplitude.iter().map(|a| a.length()).sum();
        (self.mean_speed(z) + modes * (1.0 + 1e-6) + self.uniform.length()) * (1.0 + 1e-6)
    }

    /// What [`Wind::at`] works out at a point whatever the time: its mean wind, how much of
    /// the turbulence is left there (a logarithm or three) and each mode's k·x, for a point
    /// sampled at many times (a load of the sway's chains, every 20 ms).
    pub fn fixed_point(&self, p: DVec3) -> FixedPoint {
        let f = &self.field;
        FixedPoint {
            point: p,
            mean: self.direction * self.mean_speed(p.y),
            turbulence_scale: self.turbulence_scale(p.y),
            spatial: (0..f.nu.len())
                .map(|i| f.kx[i] * p.x + f.ky[i] * p.y + f.kz[i] * p.z)
                .collect(),
        }
    }

    /// [`Wind::at`] at a fixed point: the same velocity, bit for bit.
    pub fn at_fixed(&self, p: &FixedPoint, t: f64) -> DVec3 {
        p.mean + self.gust_fixed(p, t) * p.turbulence_scale + self.uniform
    }

    /// Wind velocity at a world point and time, m/s (+Y up).
    pub fn at(&self, p: DVec3, t: f64) -> DVec3 {
        self.direction * self.mean_speed(p.y)
            + self.gust(p, t) * self.turbulence_scale(p.y)
            + self.uniform
    }

    /// What one substep of a body at `p` moving at `v` needs: the wind there at `t`, at
    /// `p + v·dt` at `t + dt`, and the wind over the body's height at `t` (the turbulence of
    /// its centre spread over it with the mean profile). The turbulence is evaluated at the
    /// ends of spans of [`GUST_SPAN_S`] along the body's path and interpolated linearly
    /// between them (one evaluation per span, not two per substep: a span that continues the
    /// previous one's path starts from its end), as the former gust history was; a body that
    /// leaves the predicted path by more than [`GUST_PATH_TOLERANCE_M`] (another petal, a
    /// bounce) starts a new span from a fresh evaluation.
    pub fn sample(&self, p: DVec3, v: DVec3, t: f64, dt: f64) -> WindSample {
        let (gust, rate) = self.gust_along_path(p, v, t);
        let column = self.column_with(gust);
        let next = p + v * dt;
        WindSample {
            now: column.at_height(p.y),
            next: self.direction * self.mean_speed(next.y)
                + (gust + rate * dt) * self.turbulence_scale(next.y)
                + self.uniform,
            column,
        }
    }

    /// The turbulence at (p, t) interpolated along the span holding t, and its rate of change.
    fn gust_along_path(&self, p: DVec3, v: DVec3, t: f64) -> (DVec3, DVec3) {
        if self.modes.is_empty() {
            return (DVec3::ZERO, DVec3::ZERO);
        }
        let slot = (t / GUST_SPAN_S).floor();
        let t0 = slot * GUST_SPAN_S;
        let span = match self.span.get() {
            Some(s)
                if s.slot == slot
                    && (s.start + s.velocity * (t - t0) - p).length() < GUST_PATH_TOLERANCE_M =>
            {
                s
            }
            previous => {
                let start = p - v * (t - t0);
                // One evaluation per span, not two: where the body is still on the path the
                // previous span predicted (within the same tolerance as inside a span), that
                // span's end is this one's begin.
                let begin = match previous {
                    Some(s)
                        if s.slot + 1.0 == slot
                            && (s.start + s.velocity * GUST_SPAN_S - start).length()
                                < GUST_PATH_TOLERANCE_M =>
                    {
                        s.end
                    }
                    _ => self.gust(start, t0),
                };
                let s = GustSpan {
                    slot,
                    start,
                    velocity: v,
                    begin,
                    end: self.gust(start + v * GUST_SPAN_S, t0 + GUST_SPAN_S),
                };
                self.span.set(Some(s));
                s
            }
        };
        let rate = (span.end - span.begin) / GUST_SPAN_S;
        (span.begin + rate * (t - t0), rate)
    }

    /// The wind at time `t` as a function of height, with the turbulence of the point `p`:
    /// for evaluating it at many points of one petal cheaply.
    pub fn column_at(&self, p: DVec3, t: f64) -> WindColumn {
        self.column_with(self.gust(p, t))
    }

    fn column_with(&self, gust: DVec3) -> WindColumn {
        WindColumn {
            direction: self.direction,
            gust,
            uniform: self.uniform,
            speed_at_10m: self.speed_at_10m,
            roughness_m: self.roughness_m,
            inv_ln_ratio: 1.0 / (10.0 / self.roughness_m).ln(),
            inv_ln_reference: 1.0 / (self.reference_height_m / self.roughness_m).ln(),
        }
    }

    /// `MODES_PER_COMPONENT` modes per component: k from the 3D Cauchy law of scale 1/L
    /// (a standard normal vector over |N(0, 1)|), ω from the Cauchy law of scale 1/T_m,
    /// uniform phase, amplitude σ·√(2/N) along the component's axis.
    fn draw_modes(&self, seed: u64) -> Vec<Mode> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let across = DVec3::Y.cross(self.direction).normalize_or(DVec3::Z);
        let axes = [self.direction, across, DVec3::Y];
        let advection = self.advection();
        let share = (2.0 / MODES_PER_COMPONENT as f64).sqrt();
        let mut modes = Vec::with_capacity(3 * MODES_PER_COMPONENT);
        for (c, axis) in axes.into_iter().enumerate() {
            let (length, lifetime) = (self.gust_length_m[c], self.eddy_lifetime_s[c]);
            for _ in 0..MODES_PER_COMPONENT {
                let k = loop {
                    let normal = DVec3::new(
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                    );
                    let scale: f64 = StandardNormal.sample(&mut rng);
                    let k = normal / (scale.abs() * length);
                    if k.length() * length < CAUCHY_TAIL_CUT {
                        break k;
                    }
                };
                let omega = loop {
                    let u: f64 = rng.gen();
                    let w = (std::f64::consts::PI * (u - 0.5)).tan();
                    if w.abs() < CAUCHY_TAIL_CUT {
                        break w / lifetime;
                    }
                };
                modes.push(Mode {
                    k,
                    nu: omega - k.dot(advection),
                    phase: rng.gen::<f64>() * std::f64::consts::TAU,
                    amplitude: axis * (self.gust_sigma[c] * share),
                });
            }
        }
        modes
    }
}

/// The modes of a field by component, for [`Wind::gust`].
#[derive(Clone, Debug, Default)]
struct ModeField {
    kx: Vec<f64>,
    ky: Vec<f64>,
    kz: Vec<f64>,
    nu: Vec<f64>,
    phase: Vec<f64>,
    amplitude: Vec<DVec3>,
}

impl ModeField {
    fn of(modes: &[Mode]) -> ModeField {
        ModeField {
            kx: modes.iter().map(|m| m.k.x).collect(),
            ky: modes.iter().map(|m| m.k.y).collect(),
            kz: modes.iter().map(|m| m.k.z).collect(),
            nu: modes.iter().map(|m| m.nu).collect(),
            phase: modes.iter().map(|m| m.phase).collect(),
            amplitude: modes.iter().map(|m| m.amplitude).collect(),
        }
    }
}

/// θ reduced by quarter turns: the quadrant q (θ = x + q·π/2, |x| ≤ π/4) and sin x, cos x
/// from their Taylor polynomials, to ~1e-9 on [−π/4, π/4].
#[inline]
fn quarter_turn(theta: f64) -> (i64, f64, f64) {
    let q = crate::fastmath::round(theta * std::f64::consts::FRAC_2_PI);
    let (s, c) = quarter_polynomials(theta - q * std::f64::consts::FRAC_PI_2);
    (q as i64, s, c)
}

/// sin x and cos x from their Taylor polynomials, to ~1e-9 on [−π/4, π/4].
#[inline(always)]
fn quarter_polynomials(x: f64) -> (f64, f64) {
    let x2 = x * x;
    let s =
        x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 / 362_880.0))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 - x2 / 3_628_800.0))));
    (s, c)
}

/// cos θ, the same number as [`sin_cos`]'s, with the quadrant chosen without a branch.
#[inline]
fn cos(theta: f64) -> f64 {
    let (quadrant, s, c) = quarter_turn(theta);
    let v = if quadrant & 1 == 0 { c } else { s };
    // Quadrants 1 and 2 negate.
    if (quadrant + 1) & 2 == 0 {
        v
    } else {
        -v
    }
}

/// Angles [`cos_lanes`] takes at once (a chunk of [`Wind::gust`]'s modes).
const LANES: usize = 8;

/// 1.5·2⁵²: y + this − this is y rounded to the nearest integer (ties to even) for |y| < 2⁵¹,
/// where y + this lies in [2⁵², 2⁵³) and its last bits are that integer's.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;

/// [`cos`] of `LANES` angles, each bit for bit the number [`cos`] gives, without a branch or
/// an integer conversion per angle, so that the compiler puts them side by side in vector
/// lanes: the quarter turns by the 1.5·2⁵² shift (ties moved away from zero, as
/// `fastmath::round` has them), the quadrant from the shifted sum's last bits. Angles with
/// |θ·2/π| ≥ 2⁵¹ (or NaN) go to [`cos`] one by one.
#[inline(always)]
fn cos_lanes(theta: [f64; LANES]) -> [f64; LANES] {
    let mut in_range = true;
    for th in theta {
        in_range &= (th * std::f64::consts::FRAC_2_PI).abs() < 2_251_799_813_685_248.0;
    }
    let mut out = [0.0f64; LANES];
    if !in_range {
        for (o, th) in out.iter_mut().zip(theta) {
            *o = cos(th);
        }
        return out;
    }
    // Stage by stage over all lanes: simple loops the compiler vectorizes.
    let (mut x, mut quadrant) = ([0.0f64; LANES], [0u64; LANES]);
    for l in 0..LANES {
        let y = theta[l] * std::f64::consts::FRAC_2_PI;
        let shifted = y + ROUND_SHIFT;
        let even = shifted - ROUND_SHIFT;
        // A tie the shift rounded towards zero goes one further, as `fastmath::round` has it.
        let d = y - even;
        let up = d == 0.5 && y > 0.0;
        let down = d == -0.5 && y < 0.0;
        let q = even
            + if up {
                1.0
            } else if down {
                -1.0
            } else {
                0.0
            };
        quadrant[l] = shifted
            .to_bits()
            .wrapping_add(u64::from(up))
            .wrapping_sub(u64::from(down));
        x[l] = theta[l] - q * std::f64::consts::FRAC_PI_2;
    }
    let (mut s, mut c) = ([0.0f64; LANES], [0.0f64; LANES]);
    for l in 0..LANES {
        (s[l], c[l]) = quarter_polynomials(x[l]);
    }
    for l in 0..LANES {
        let v = if quadrant[l] & 1 == 0 { c[l] } else { s[l] };
        // Quadrants 1 and 2 negate: the sign bit flipped, as `-v` does.
        let negate = (quadrant[l].wrapping_add(1) & 2) << 62;
        out[l] = f64::from_bits(v.to_bits() ^ negate);
    }
    out
}

/// sin θ and cos θ to ~1e-9, from a quarter-turn reduction and Taylor polynomials on
/// [−π/4, π/4]: several times cheaper than the library's, and deterministic. (The field needs
/// only [`cos`]; this is its reference in the tests.)
#[cfg(test)]
fn sin_cos(theta: f64) -> (f64, f64) {
    let (q, s, c) = quarter_turn(theta);
    match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The wind of one substep, from [`Wind::sample`].
#[derive(Clone, Copy, Debug)]
pub struct WindSample {
    /// At the body's centre now, m/s.
    pub now: DVec3,
    /// Where the body will be after the substep, then, m/s.
    pub next: DVec3,
    /// Over the body's height now.
    pub column: WindColumn,
}

/// The wind at one instant as a function of height: w(z) = U(z)·direction + s(z)·gust +
/// uniform, with the turbulence `gust` of one point and s(z) = min(1, U(z)/U(z_r)).
#[derive(Clone, Copy, Debug)]
pub struct WindColumn {
    direction: DVec3,
    gust: DVec3,
    uniform: DVec3,
    speed_at_10m: f64,
    roughness_m: f64,
    inv_ln_ratio: f64,
    inv_ln_reference: f64,
}

impl WindColumn {
    /// A uniform, steady wind.
    pub fn uniform(velocity: DVec3) -> WindColumn {
        WindColumn {
            direction: DVec3::ZERO,
            gust: DVec3::ZERO,
            uniform: velocity,
            speed_at_10m: 0.0,
            roughness_m: GRASS_ROUGHNESS_M,
            inv_ln_ratio: 0.0,
            inv_ln_reference: 0.0,
        }
    }

    /// The same column with its velocities expressed in another frame (`rotation` maps world
    /// vectors into it): heights stay world heights.
    pub fn rotated(&self, rotation: glam::DQuat) -> WindColumn {
        WindColumn {
            direction: rotation * self.direction,
            gust: rotation * self.gust,
            uniform: rotation * self.uniform,
            ..*self
        }
    }

    /// Wind velocity at height z, m/s (equal to `Wind::at` at that height, at the point whose
    /// turbulence the column carries).
    #[inline]
    pub fn at_height(&self, z: f64) -> DVec3 {
        if z <= self.roughness_m || self.speed_at_10m == 0.0 {
            return self.uniform;
        }
        let ln = (z / self.roughness_m).ln();
        let mean = self.speed_at_10m * ln * self.inv_ln_ratio;
        self.direction * mean + self.gust * (ln * self.inv_ln_reference).min(1.0) + self.uniform
    }
}

/// U(z) = U₁₀·ln(z/z₀)/ln(10/z₀), 0 at and below z₀.
pub fn log_profile(speed_at_10m: f64, z: f64, z0: f64) -> f64 {
    if z <= z0 {
        0.0
    } else {
        speed_at_10m * (z / z0).ln() / (10.0 / z0).ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_profile_is_the_ten_metre_speed_at_ten_metres_and_zero_at_the_roughness() {
        assert!((log_profile(12.3, 10.0, 0.03) - 12.3).abs() < 1e-12);
        assert_eq!(log_profile(12.3, 0.03, 0.03), 0.0);
        assert!(log_profile(12.3, 0.5, 0.03) < 0.5 * 12.3);
    }

    #[test]
    fn the_polynomial_sine_and_cosine_agree_with_the_library() {
        let mut checked = 0;
        for k in -20_000..20_000 {
            let theta = k as f64 * 0.0137 + (k as f64).powi(3) * 1e-7;
            let (s, c) = sin_cos(theta);
            assert!((s - theta.sin()).abs() < 1e-8, "sin {theta}");
            assert!((c - theta.cos()).abs() < 1e-8, "cos {theta}");
            checked += 1;
        }
        assert_eq!(checked, 40_000);
    }

    #[test]
    fn a_span_continuing_the_path_starts_from_the_previous_end_and_a_jump_starts_afresh() {
        let wind = Wind::new(Beaufort::Strong, 5);
        let (v, dt) = (DVec3::new(4.0, -0.5, 1.0), 1e-3);
        let p0 = DVec3::new(0.3, 1.5, -0.2);
        let t_start = 200.0 * GUST_SPAN_S;
        let mut checked = 0;
        // Along a straight path the continued spans' begins are the field at their start.
        for n in 0..300 {
            let t = t_start + n as f64 * dt;
            let sample = wind.sample(p0 + v * (t - t_start), v, t, dt);
            if n % 10 == 0 {
                let exact = wind.at(p0 + v * (t - t_start), t);
                assert!((sample.now - exact).length() < 1e-9, "step {n}");
                checked += 1;
            }
        }
        assert_eq!(checked, 30);
        // A jump of 5 mm (a bounce) at a span boundary: evaluated afresh there.
        let t = t_start + 0.3;
        let jumped = p0 + v * 0.3 + DVec3::Y * 5e-3;
        let sample = wind.sample(jumped, v, t, dt);
        assert!((sample.now - wind.at(jumped, t)).length() < 1e-12);
    }

    #[test]
    fn the_branchless_cosine_is_the_quadrant_cosine() {
        let mut checked = 0;
        for k in -200_000..200_000 {
            let theta = k as f64 * 0.00731 + (k as f64).powi(3) * 1e-9;
            assert_eq!(cos(theta).to_bits(), sin_cos(theta).1.to_bits(), "{theta}");
            checked += 1;
        }
        assert_eq!(checked, 400_000);
    }

    #[test]
    fn the_wind_at_a_fixed_point_is_the_wind_at_it_bit_for_bit() {
        let mut winds: Vec<Wind> = Beaufort::ALL.iter().map(|&b| Wind::new(b, 7)).collect();
        winds.push(Wind::uniform(DVec3::new(0.3, -0.1, 0.2)));
        let mut checked = 0;
        for wind in &winds {
            // Heights below the roughness (no turbulence, no mean wind) up to above the
            // reference height (the whole turbulence).
            for &y in &[-0.1, 0.0, GRASS_ROUGHNESS_M, 0.02, 0.1, 0.35, 0.8, 3.0] {
                let p = DVec3::new(0.13, y, -0.07);
                let fixed = wind.fixed_point(p);
                for k in 0..200 {
                    let t = k as f64 * 0.0137;
                    let (a, b) = (wind.at(p, t), wind.at_fixed(&fixed, t));
                    assert_eq!(
                        a.to_array().map(f64::to_bits),
                        b.to_array().map(f64::to_bits)
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 4 * 8 * 200);
    }

    #[test]
    fn the_cosines_in_lanes_are_the_scalar_cosines_bit_for_bit() {
        // Angles of every size, ties of the quarter-turn rounding (θ·2/π exactly n + ½, where
        // the lanes' shift rounds to even and `fastmath::round` away from zero) and angles the
        // lanes hand back to the scalar cosine (|θ·2/π| ≥ 2⁵¹, infinite, NaN).
        let mut angles: Vec<f64> = (-100_000..100_000)
            .map(|k| k as f64 * 0.00731 + (k as f64).powi(3) * 1e-7)
            .collect();
        let mut ties = 0;
        for n in -2000..2000 {
            let y = n as f64 + 0.5;
            let guess = y / std::f64::consts::FRAC_2_PI;
            let mut theta = guess;
            for _ in 0..64 {
                if theta * std::f64::consts::FRAC_2_PI == y {
                    angles.push(theta);
                    ties += 1;
                    break;
                }
                theta = f64::from_bits(theta.to_bits() + 1);
            }
        }
        assert!(ties > 1000, "{ties} ties");
        angles.extend([3.6e15, -3.6e15, 1e300, f64::INFINITY, f64::NAN, -0.0, 0.0]);
        for chunk in angles.chunks(LANES) {
            let mut theta = [0.25; LANES];
            theta[..chunk.len()].copy_from_slice(chunk);
            for (lane, th) in cos_lanes(theta).into_iter().zip(theta) {
                assert_eq!(lane.to_bits(), cos(th).to_bits(), "{th}");
            }
        }
        // Each lane stands for itself: one out-of-range angle sends its chunk to the scalar
        // cosine, the same numbers either way.
        let mixed = [0.1, 1e300, -7.0, 2.5, 1e4, -0.0, 3.0, 40.0];
        for (lane, th) in cos_lanes(mixed).into_iter().zip(mixed) {
            assert_eq!(lane.to_bits(), cos(th).to_bits(), "{th}");
        }
    }

    #[test]
    fn the_column_is_the_wind_at_the_point_and_the_sample_interpolates_it_along_the_path() {
        let wind = Wind::new(Beaufort::Strong, 3);
        let mut checked = 0;
        for t in [0.0, 1.234, 7.5] {
            for z in [0.02, 0.05, 0.3, 1.7] {
                let p = DVec3::new(0.4 + 3.0 * t, z, -0.1);
                assert!((wind.column_at(p, t).at_height(z) - wind.at(p, t)).length() < 1e-12);
                checked += 1;
            }
        }
        assert_eq!(checked, 12);
        // Above the reference height (turbulence and mean wind flat in z), along a level path.
        let (p, v, dt) = (DVec3::new(1.0, 0.8, 2.0), DVec3::new(3.0, 0.0, -1.0), 1e-3);
        let t0 = 400.0 * GUST_SPAN_S;
        let start = wind.sample(p, v, t0, dt);
        assert!(
            (start.now - wind.at(p, t0)).length() < 1e-12,
            "a span starts exact"
        );
        let half = 0.5 * GUST_SPAN_S;
        let middle = wind.sample(p + v * half, v, t0 + half, dt);
        let end = wind.at(p + v * GUST_SPAN_S, t0 + GUST_SPAN_S);
        let want = 0.5 * (wind.at(p, t0) + end);
        assert!(
            (middle.now - want).length() < 1e-12,
            "{} vs {want}",
            middle.now
        );
        let rate = (end - wind.at(p, t0)) / GUST_SPAN_S;
        assert!(((middle.next - middle.now) / dt - rate).length() < 1e-9);
        assert!((middle.column.at_height(0.8) - middle.now).length() < 1e-12);
        // Another body in the same span gets its own: exact at the span's start.
        let q = p + DVec3::new(5.0, 0.0, 0.0);
        let other = wind.sample(q, v, t0, dt);
        assert!((other.now - wind.at(q, t0)).length() < 1e-12);
    }

    /// Ensemble statistics of component `c` of the turbulence between (p, t) and
    /// (p + r, t + lag·k) for k = 0..lags, over `seeds` independent winds and ten far-apart
    /// base points each: E[g·g']/σ² per lag, and the count of products behind each.
    fn correlations(c: usize, r: DVec3, lag: f64, lags: usize, seeds: u64) -> (Vec<f64>, usize) {
        let mut sums = vec![0.0; lags + 1];
        let mut n = 0;
        let mut sigma = 0.0;
        // Along is +X, across Y × X = −Z, vertical +Y: the world coordinate of component c.
        let world = [0, 2, 1][c];
        for seed in 0..seeds {
            let wind = Wind::new(Beaufort::Breeze, 1000 + seed);
            sigma = wind.gust_sigma[c];
            for j in 0..10 {
                let p = DVec3::new(41.0 * j as f64, 0.5, -17.0 * j as f64);
                let t0 = 5.3 * j as f64;
                let a = wind.gust(p, t0)[world];
                for (k, sum) in sums.iter_mut().enumerate() {
                    let t = t0 + lag * k as f64;
                    *sum += a * wind.gust(p + r, t)[world];
                }
                n += 1;
            }
        }
        let norm = n as f64 * sigma * sigma;
        (sums.iter().map(|s| s / norm).collect(), n)
    }

    #[test]
    fn the_scales_are_the_surface_layers_at_half_a_metre() {
        let wind = Wind::new(Beaufort::Breeze, 1);
        let u_star = wind.friction_velocity;
        // u* = κ·U₁₀/ln(10/z₀): 0.069·U₁₀ over short grass (physics-references.md §6).
        assert!((u_star / 4.4 - 0.0689).abs() < 5e-4, "u* {u_star}");
        let sigma = wind.gust_sigma / u_star;
        assert!((sigma - DVec3::new(2.5, 1.9, 1.25)).length() < 1e-12);
        // Kaimal 1972 at 0.5 m: L_u ≈ 2.7 m; L_w about a third of the height.
        let l = wind.gust_length_m;
        assert!((l.x - 2.75).abs() < 1e-9 && (l.y - 0.8).abs() < 1e-9 && (l.z - 0.17).abs() < 1e-9);
    }

    #[test]
    fn the_sampled_field_has_the_target_variance_and_spatial_correlation() {
        let wind = Wind::new(Beaufort::Breeze, 0);
        let mut checked = 0;
        for c in 0..3 {
            let (zero, n) = correlations(c, DVec3::ZERO, 0.0, 0, 2000);
            assert_eq!(n, 20_000);
            assert!(
                (zero[0] - 1.0).abs() < 0.1,
                "component {c}: variance/σ² {}",
                zero[0]
            );
            let l = wind.gust_length_m[c];
            // At one integral scale apart along, across and up: e⁻¹.
            for r in [DVec3::X * l, DVec3::Z * l, DVec3::Y * l] {
                let (rho, _) = correlations(c, r, 0.0, 0, 2000);
                let want = (-1.0f64).exp();
                assert!(
                    (rho[0] / want - 1.0).abs() < 0.1,
                    "component {c} at {r}: ρ {} vs {want}",
                    rho[0]
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 9);
        // Petals 25 m apart feel independent vertical gusts (the old gusts were uniform).
        let (rho, _) = correlations(2, DVec3::X * 25.0, 0.0, 0, 2000);
        assert!(
            rho[0].abs() < 0.05,
            "vertical gust 25 m apart: ρ {}",
            rho[0]
        );
    }

    #[test]
    fn the_sampled_field_has_the_target_integral_time_scale_and_decays_downwind() {
        let wind = Wind::new(Beaufort::Breeze, 0);
        let target = wind.eulerian_time_scale_s();
        for c in 0..3 {
            // Lags of a tenth of the target out to ten times it: the trapezoid rule's own
            // error is below 0.1 %.
            let h = target[c] / 10.0;
            let (rho, _) = correlations(c, DVec3::ZERO, h, 100, 2000);
            let integral = h * (rho.iter().sum::<f64>() - 0.5 * (rho[0] + rho[100]));
            assert!(
                (integral / target[c] - 1.0).abs() < 0.1,
                "component {c}: integral time scale {integral} s vs {} s",
                target[c]
            );
            // Following the mean wind, an eddy dies over its lifetime (a frozen field would
            // keep its correlation at 1 and hold a drifting petal on one updraft).
            let life = wind.eddy_lifetime_s[c];
            let (moving, _) = correlations(c, wind.advection() * life, life, 1, 2000);
            let want = (-1.0f64).exp();
            assert!(
                (moving[1] / want - 1.0).abs() < 0.1,
                "component {c}: moving-frame correlation after T_m {} vs {want}",
                moving[1]
            );
        }
    }

    #[test]
    fn turbulence_vanishes_at_the_roughness_and_stays_constant_above_the_reference_height() {
        let wind = Wind::new(Beaufort::Strong, 9);
        let mut checked = 0;
        for t in [0.5, 3.0, 11.0] {
            let p = DVec3::new(2.0, GRASS_ROUGHNESS_M, 1.0);
            assert_eq!(wind.at(p, t), DVec3::ZERO);
            for z in [0.6, 2.0, 8.0] {
                let q = DVec3::new(2.0, z, 1.0);
                let gust = wind.at(q, t) - DVec3::X * wind.mean_speed(z);
                assert!((gust - wind.gust(q, t)).length() < 1e-12);
                checked += 1;
            }
        }
        assert_eq!(checked, 9);
        assert!(
            (wind.turbulence_scale(0.25) - (0.25f64 / 0.03).ln() / (0.5f64 / 0.03).ln()).abs()
                < 1e-12
        );
    }
}
