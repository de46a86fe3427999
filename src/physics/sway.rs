//! The sway of the plant's axes in the wind (the main stem, and each branch and pedicel as a
//! chain of its own on the link it grows from, [`side_chain`], [`Chain::simulate_on`]): the
//! five frustums as a chain of rigid links hinged at the frustum joints, each hinge a rotational spring matched to the beam's bending stiffness EI,
//! loaded by gravity (P-Delta) and by the drag of the stem, the leaves and the flower heads on
//! their velocity relative to the air (the same wind field as the petals, `wind`).
//!
//! Why rigid links and not beam elements: the stem is drawn as five rigid frustums, and a part
//! riding rigidly on its frustum's joint (a leaf, a pedicel, a flower) then stays exactly on the
//! drawn stem; a hinge spring of k = EI/ℓ over the stretch of stem the hinge stands for (half a
//! link at the base) gives the cantilever's tip deflection under a tip load within 2 % with five
//! links (the midpoint rule of ∫(L−x)²/EI dx) and its tip rotation exactly.
//!
//! Degrees of freedom: per link, its small rotation about world X and world Z (absolute, not
//! relative to the link below), so a point r on link j moves by Σ_{i<j} φᵢ × ℓᵢ + φⱼ × (r − cⱼ).
//! The motion is linear (mass, stiffness and damping matrices fixed at the drawn pose, which is
//! taken to be the equilibrium under gravity); the drawn rotation of a link is the exact
//! rotation of its rotation vector, so links keep their length. Integration: Newmark's average
//! acceleration rule (unconditionally stable, no numerical damping) with the air load taken from
//! the previous step, which is stable while the drag's relaxation rate times the step stays
//! well below 2 (at most ~0.2 here).

use super::flutter::Base;
use super::wind::FixedPoint;
use super::{Wind, AIR_DENSITY, GRAVITY};
use glam::{DQuat, DVec3};

/// Effective Young's modulus of a herbaceous flower stem, Pa. UNCONFIRMED: plant tissues span
/// 0.3 MPa (parenchyma) to 30 GPa (Gibson 2012, J R Soc Interface 9:2749); for tulip and lily
/// scapes physics-references.md §7 estimates 0.1–0.5 GPa from the demand that a stem carrying
/// its flower stands well below buckling. The upper end is taken: a 0.75 m lily stem of
/// 10 → 7 mm with four 10 g flowers at its top has a buckling load π²EI/(4L²) of only 1.7 times
/// their weight at 0.5 GPa (and below their weight at 0.1 GPa), so a lower modulus would have the
/// bundled lily buckle.
pub const STEM_YOUNGS_MODULUS_PA: f64 = 0.5e9;
/// Density of fresh stem tissue, kg/m³ (UNCONFIRMED: physics-references.md §7, 800–1000 for
/// water and air spaces; the middle).
pub const STEM_DENSITY_KG_M3: f64 = 900.0;
/// Structural damping ratio of the stem's first two modes (UNCONFIRMED: physics-references.md
/// §7, flower stalks 0.03–0.10, higher with leaves and flower; trees below 0.05 internally,
/// Moore & Maguire 2004). The air's damping comes on top from the relative-velocity drag.
pub const STEM_DAMPING_RATIO: f64 = 0.05;
/// Drag coefficient of the stem in cross-flow (physics-references.md §7: C_D ≈ 1 + 10 Re^(−2/3),
/// 1.0–1.2 for Re 10³–10⁵; stems of 3–10 mm in 1–8 m/s have Re 200–5000).
pub const STEM_DRAG_COEFFICIENT: f64 = 1.2;
/// Normal-force coefficient of a leaf blade and of a flower head seen as a plate (aero.rs's
/// finite-plate normal drag, Hoerner 1965).
pub const PLATE_DRAG_COEFFICIENT: f64 = super::aero::FINITE_PLATE_NORMAL_DRAG;
/// Vogel exponent of a leaf's drag, F ∝ U^(2+𝒱) above the onset of reconfiguration: −2/3 for
/// flexible slender plates (Alben, Shelley & Zhang 2002, Nature 420:479, via
/// physics-references.md §7); broad leaves roll into cones and their C_D falls with speed
/// (Vogel 1989, J Exp Bot 40:941).
pub const LEAF_VOGEL_EXPONENT: f64 = -2.0 / 3.0;
/// Relative air speed at which a leaf starts to reconfigure, m/s. UNCONFIRMED: reconfiguration
/// starts at a Cauchy number Ca = ρ C_D U² L³/(2EI) ~ 1 (physics-references.md §7); a strap
/// leaf 15 cm long, 0.3 mm thick, of lamina modulus ~50 MPa (estimate) gives U ≈ 0.2 m/s per
/// unit width, a broader, stiffer blade more: 1 m/s is taken, so a leaf is a rigid plate in the
/// calm and the lightest breeze and reconfigures in the breeze and the strong breeze.
pub const LEAF_RECONFIGURATION_ONSET_M_S: f64 = 1.0;
/// Fresh mass of a leaf blade per area, kg/m² (UNCONFIRMED: a herb's dry leaf mass per area of
/// ~50 g/m² at 80 % water).
pub const LEAF_AREAL_DENSITY_KG_M2: f64 = 0.25;
/// Time step of the sway, s: the first modes are 0.3–5 Hz; the stiff top modes (tens of Hz)
/// are integrated stably by the implicit rule and damped.
pub const SWAY_STEP_S: f64 = 0.004;
/// Steps between evaluations of the wind at the loads, interpolated linearly between (20 ms:
/// the field's shortest time scale at stem heights, L_w/U ≈ 0.03 s in the strong breeze at
/// 0.5 m, is longer; `wind::GUST_SPAN_S` is 10 ms for the faster petals).
pub const WIND_SPAN_STEPS: usize = 5;

/// How the air pushes on one load point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drag {
    /// A stretch of stem: cross-flow drag on the velocity across `axis`, per `diameter × length`.
    Cylinder { axis: DVec3, frontal_area: f64 },
    /// A plate of one-sided `area` with unit `normal`: pressure drag along the normal, reduced
    /// above [`LEAF_RECONFIGURATION_ONSET_M_S`] if it `reconfigures` (a leaf).
    Plate {
        normal: DVec3,
        area: f64,
        reconfigures: bool,
    },
    /// A bluff body (a flower head) of frontal `area` whatever the direction.
    Bluff { area: f64 },
}

/// A mass and air load riding on one link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    pub link: usize,
    /// Its point at rest, world, m.
    pub point: DVec3,
    pub mass: f64,
    pub drag: Drag,
}

/// The stem as hinged links with its loads.
#[derive(Clone, Debug)]
pub struct Chain {
    /// The hinge points c₀ … c_{n−1} and the top c_n at rest, world, m.
    pub joints: Vec<DVec3>,
    /// Per hinge, N·m/rad.
    pub stiffness: Vec<f64>,
    pub loads: Vec<Load>,
    /// Structural damping ratio of the first two modes.
    pub damping_ratio: f64,
    /// Gravity, m/s² ([`GRAVITY`]; 0 to compare with the beam formulas, which have none).
    pub gravity: f64,
    /// The two world axes every link's rotations are about ([`STEM_AXES`] for the main stem;
    /// for a side axis two unit vectors across its chord, [`bending_axes`]): the bending
    /// planes. A rotation about the chord itself would be torsion, which the chain leaves out.
    pub axes: [DVec3; 2],
}

/// Dense square matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    pub n: usize,
    pub a: Vec<f64>,
}

impl Matrix {
    fn zeros(n: usize) -> Matrix {
        Matrix {
            n,
            a: vec![0.0; n * n],
        }
    }
    fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }
    fn add(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.n + j] += v;
    }
    fn mul(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| (0..self.n).map(|j| self.at(i, j) * x[j]).sum())
            .collect()
    }
    /// [`Matrix::mul`] into `out`, the same sums.
    fn mul_into(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = (0..self.n).map(|j| self.at(i, j) * x[j]).sum();
        }
    }
    fn combine(&self, s: f64, other: &Matrix, t: f64) -> Matrix {
        Matrix {
            n: self.n,
            a: self
                .a
                .iter()
                .zip(&other.a)
                .map(|(x, y)| s * x + t * y)
                .collect(),
        }
    }
}

/// Lower Cholesky factor of a symmetric positive definite matrix, or None if it is not.
fn cholesky(m: &Matrix) -> Option<Matrix> {
    let n = m.n;
    let mut l = Matrix::zeros(n);
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l.at(i, k) * l.at(j, k)).sum();
            if i == j {
                let d = m.at(i, i) - s;
                if d <= 0.0 {
                    return None;
                }
                l.a[i * n + i] = d.sqrt();
            } else {
                l.a[i * n + j] = (m.at(i, j) - s) / l.at(j, j);
            }
        }
    }
    Some(l)
}

/// Solves L Lᵀ x = b.
fn solve(l: &Matrix, b: &[f64]) -> Vec<f64> {
    let n = l.n;
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l.at(i, k) * y[k]).sum::<f64>()) / l.at(i, i);
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l.at(k, i) * x[k]).sum::<f64>()) / l.at(i, i);
    }
    x
}

/// [`solve`] into `x`, its forward substitution in `y`: the same sums, no allocation.
fn solve_into(l: &Matrix, b: &[f64], y: &mut [f64], x: &mut [f64]) {
    let n = l.n;
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l.at(i, k) * y[k]).sum::<f64>()) / l.at(i, i);
    }
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l.at(k, i) * x[k]).sum::<f64>()) / l.at(i, i);
    }
}

/// The buffers one Newmark step of [`Chain::simulate_on`] works in, one per degree of
/// freedom each, allocated once per simulation.
struct StepScratch {
    mass_part: Vec<f64>,
    damp_part: Vec<f64>,
    mm: Vec<f64>,
    cc: Vec<f64>,
    rhs: Vec<f64>,
    forward: Vec<f64>,
    next: Vec<f64>,
}

impl StepScratch {
    fn new(dofs: usize) -> StepScratch {
        let zeros = || vec![0.0; dofs];
        StepScratch {
            mass_part: zeros(),
            damp_part: zeros(),
            mm: zeros(),
            cc: zeros(),
            rhs: zeros(),
            forward: zeros(),
            next: zeros(),
        }
    }
}

/// Eigenvalues of a symmetric matrix by cyclic Jacobi rotations, ascending.
fn symmetric_eigenvalues(m: &Matrix) -> Vec<f64> {
    let n = m.n;
    let mut a = m.clone();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a.at(i, j).powi(2))
            .sum();
        if off < 1e-30 * a.a.iter().map(|x| x * x).sum::<f64>().max(1e-300) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a.at(p, q);
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a.at(q, q) - a.at(p, p)) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..n {
                    let (akp, akq) = (a.at(k, p), a.at(k, q));
                    a.a[k * n + p] = c * akp - s * akq;
                    a.a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a.at(p, k), a.at(q, k));
                    a.a[p * n + k] = c * apk - s * aqk;
                    a.a[q * n + k] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut values: Vec<f64> = (0..n).map(|i| a.at(i, i)).collect();
    values.sort_by(f64::total_cmp);
    values
}

/// Why a chain cannot sway.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SwayError {
    #[error(
        "the stem buckles under its load: its stiffness does not carry the weight above it \
         (gravity's P-Delta exceeds the hinge springs)"
    )]
    Buckles,
}

/// The main stem's rotation axes: world X and Z (a near-vertical stem bends about both).
pub const STEM_AXES: [DVec3; 2] = [DVec3::X, DVec3::Z];

/// Two orthonormal axes across a chord from `base` to `tip` (the planes a side axis bends in):
/// the horizontal one first (Y × chord), then chord × it; X and Z for a vertical chord.
pub fn bending_axes(base: DVec3, tip: DVec3) -> [DVec3; 2] {
    let chord = (tip - base).normalize_or(DVec3::Y);
    let across = DVec3::Y.cross(chord);
    if across.length() < 1e-6 {
        return STEM_AXES;
    }
    let first = across.normalize();
    [first, chord.cross(first).normalize()]
}

/// The rotation vector of `link` for degrees of freedom `q` about `axes`.
pub fn rotation_vector(axes: &[DVec3; 2], q: &[f64], link: usize) -> DVec3 {
    let (a, b) = (q[2 * link], q[2 * link + 1]);
    if *axes == STEM_AXES {
        // Built as before the axes were a field, so the main stem's keys keep their bits
        // (X·a + Z·b would give a −0 where a and b are both negative).
        return DVec3::new(a, 0.0, b);
    }
    axes[0] * a + axes[1] * b
}

impl Chain {
    /// Degrees of freedom: two per link.
    pub fn dofs(&self) -> usize {
        2 * (self.joints.len() - 1)
    }

    /// How a point riding on `link` (rest position `p`) moves per unit of each degree of
    /// freedom: (dof, displacement per radian).
    pub fn jacobian(&self, link: usize, p: DVec3) -> Vec<(usize, DVec3)> {
        let mut out = Vec::with_capacity(2 * (link + 1));
        for i in 0..=link {
            let lever = if i < link {
                self.joints[i + 1] - self.joints[i]
            } else {
                p - self.joints[i]
            };
            for (a, axis) in self.axes.iter().enumerate() {
                out.push((2 * i + a, axis.cross(lever)));
            }
        }
        out
    }

    /// Mass matrix of the loads, kg·m².
    pub fn mass_matrix(&self) -> Matrix {
        let mut m = Matrix::zeros(self.dofs());
        for load in &self.loads {
            let jac = self.jacobian(load.link, load.point);
            for &(i, ji) in &jac {
                for &(j, jj) in &jac {
                    m.add(i, j, load.mass * ji.dot(jj));
                }
            }
        }
        m
    }

    /// Stiffness: the hinge springs on the relative rotation of neighbouring links, less
    /// gravity's geometric stiffness (the second-order drop of a tilted link, ½ φ × (φ × r),
    /// whose height is ½[φ_y (φ·r) − r_y |φ|²]: about horizontal axes, a load h above a hinge
    /// it hangs on adds −m g h; about an axis with a vertical part, as a side axis's, the first
    /// term adds m g (a_y (b·r) + b_y (a·r))/2, which makes a horizontal branch's geometric
    /// stiffness vanish as it should).
    pub fn stiffness_matrix(&self) -> Matrix {
        let mut k = Matrix::zeros(self.dofs());
        for (h, &kh) in self.stiffness.iter().enumerate() {
            for a in 0..2 {
                let i = 2 * h + a;
                k.add(i, i, kh);
                if h > 0 {
                    let j = 2 * (h - 1) + a;
                    k.add(j, j, kh);
                    k.add(i, j, -kh);
                    k.add(j, i, -kh);
                }
            }
        }
        for load in &self.loads {
            for i in 0..=load.link {
                let top = if i < load.link {
                    self.joints[i + 1]
                } else {
                    load.point
                };
                let rise = top.y - self.joints[i].y;
                for a in 0..2 {
                    k.add(2 * i + a, 2 * i + a, -load.mass * self.gravity * rise);
                }
                if self.axes.iter().all(|e| e.y == 0.0) {
                    continue;
                }
                let r = top - self.joints[i];
                let weight = load.mass * self.gravity;
                for a in 0..2 {
                    for b in 0..2 {
                        let (ea, eb) = (self.axes[a], self.axes[b]);
                        let v = 0.5 * weight * (ea.y * eb.dot(r) + eb.y * ea.dot(r));
                        k.add(2 * i + a, 2 * i + b, v);
                    }
                }
            }
        }
        k
    }

    /// Natural frequencies, Hz, ascending.
    pub fn natural_frequencies_hz(&self) -> Result<Vec<f64>, SwayError> {
        frequencies_hz(&self.mass_matrix(), &self.stiffness_matrix())
    }

    /// The generalised forces of world forces on the loads.
    fn generalised(&self, forces: &[DVec3]) -> Vec<f64> {
        let mut f = vec![0.0; self.dofs()];
        for (load, force) in self.loads.iter().zip(forces) {
            for (i, j) in self.jacobian(load.link, load.point) {
                f[i] += j.dot(*force);
            }
        }
        f
    }

    /// The link rotations under steady forces on the loads (K q = f).
    pub fn static_response(&self, forces: &[DVec3]) -> Result<Vec<f64>, SwayError> {
        let l = cholesky(&self.stiffness_matrix()).ok_or(SwayError::Buckles)?;
        Ok(solve(&l, &self.generalised(forces)))
    }

    /// Displacement of a point riding on `link` for link rotations `q` (linear).
    pub fn displacement(&self, link: usize, p: DVec3, q: &[f64]) -> DVec3 {
        self.jacobian(link, p)
            .into_iter()
            .map(|(i, j)| j * q[i])
            .sum()
    }
}

/// Natural frequencies of M q̈ + K q = 0, Hz, ascending (K = L⁻¹ K L⁻ᵀ's eigenvalues, M = L Lᵀ);
/// `Buckles` if K is not positive definite.
pub fn frequencies_hz(m: &Matrix, k: &Matrix) -> Result<Vec<f64>, SwayError> {
    let l = cholesky(m).ok_or(SwayError::Buckles)?;
    // A = L⁻¹ K L⁻ᵀ, column by column.
    let n = m.n;
    let mut lk = Matrix::zeros(n);
    for j in 0..n {
        let col: Vec<f64> = (0..n).map(|i| k.at(i, j)).collect();
        for (i, y) in forward(&l, &col).into_iter().enumerate() {
            lk.a[i * n + j] = y;
        }
    }
    let mut a = Matrix::zeros(n);
    for i in 0..n {
        let row: Vec<f64> = (0..n).map(|j| lk.at(i, j)).collect();
        a.a[i * n..(i + 1) * n].copy_from_slice(&forward(&l, &row));
    }
    let values = symmetric_eigenvalues(&a);
    if values[0] <= 0.0 {
        return Err(SwayError::Buckles);
    }
    Ok(values
        .iter()
        .map(|w2| w2.sqrt() / std::f64::consts::TAU)
        .collect())
}

/// Forward substitution L y = b.
fn forward(l: &Matrix, b: &[f64]) -> Vec<f64> {
    let n = l.n;
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (b[i] - (0..i).map(|k| l.at(i, k) * y[k]).sum::<f64>()) / l.at(i, i);
    }
    y
}

/// The air's force on a load moving at `v` in wind `w`, N.
pub fn air_force(drag: &Drag, w: DVec3, v: DVec3) -> DVec3 {
    let u = w - v;
    let half_rho = 0.5 * AIR_DENSITY;
    match *drag {
        Drag::Cylinder { axis, frontal_area } => {
            let across = u - axis * u.dot(axis);
            half_rho * STEM_DRAG_COEFFICIENT * frontal_area * across.length() * across
        }
        Drag::Plate {
            normal,
            area,
            reconfigures,
        } => {
            let un = u.dot(normal);
            let speed = u.length();
            let factor = if reconfigures && speed > LEAF_RECONFIGURATION_ONSET_M_S {
                (speed / LEAF_RECONFIGURATION_ONSET_M_S).powf(LEAF_VOGEL_EXPONENT)
            } else {
                1.0
            };
            half_rho * PLATE_DRAG_COEFFICIENT * area * un * un.abs() * factor * normal
        }
        Drag::Bluff { area } => half_rho * PLATE_DRAG_COEFFICIENT * area * u.length() * u,
    }
}

/// The moving base a side axis grows from: its attachment point at rest (world, m) and what
/// the parent link does there at each step (the parent's record, same step).
pub struct Carrier<'a> {
    pub attach: DVec3,
    pub motion: &'a dyn Fn(usize) -> Base,
    /// The wind at every load of the carried chain every [`WIND_SPAN_STEPS`] steps from t = 0
    /// (as [`SwayRecord::span_winds`]), where the caller has it already (the parent's samples
    /// at the same points); None: sampled at the loads.
    pub winds: Option<&'a [Vec<DVec3>]>,
}

/// The chain's motion, sampled every [`SWAY_STEP_S`] from t = 0.
#[derive(Clone, Debug)]
pub struct SwayRecord {
    pub dt: f64,
    /// Link rotations per sample (two per link, about world X and Z), rad.
    pub q: Vec<Vec<f64>>,
    /// Their rates, rad/s.
    pub rate: Vec<Vec<f64>>,
    /// The axes the rotations are about (the chain's).
    pub axes: [DVec3; 2],
    /// The wind at every load's rest point every [`WIND_SPAN_STEPS`] steps from t = 0 (what
    /// the steps between interpolate), m/s: the leaves riding on the chain flutter in it.
    pub span_winds: Vec<Vec<DVec3>>,
    /// [`SwayRecord::rotation`] of every link at every sample, sample-major, worked out once:
    /// every leaf riding on a link asks for it at every step.
    rotations: Vec<DQuat>,
}

impl SwayRecord {
    /// World rotation of `link` at sample `k`: the exact rotation of its rotation vector.
    pub fn rotation(&self, k: usize, link: usize) -> DQuat {
        self.rotations[k * self.links() + link]
    }

    /// Links of the chain recorded (two rotations each).
    pub fn links(&self) -> usize {
        self.q.first().map_or(0, |q| q.len() / 2)
    }

    /// Fills [`SwayRecord::rotation`]'s table from `q`.
    fn with_rotations(mut self) -> SwayRecord {
        let links = self.links();
        self.rotations = self
            .q
            .iter()
            .flat_map(|q| {
                (0..links).map(|j| DQuat::from_scaled_axis(rotation_vector(&self.axes, q, j)))
            })
            .collect();
        self
    }
}

impl Chain {
    /// Sways the chain in `wind` from t = 0 to `duration_s`, starting bent by the mean wind
    /// at rest (so the clip opens in the wind, not with a jolt). The wind is sampled at each
    /// load's rest point: the stem moves centimetres, the eddies span metres.
    pub fn simulate(&self, wind: &Wind, duration_s: f64) -> Result<SwayRecord, SwayError> {
        self.simulate_on(wind, duration_s, None)
    }

    /// [`Chain::simulate`] on a moving base (`carrier`: a side axis on the link it grows
    /// from), or a fixed one (None). The degrees of freedom are then the links' rotations
    /// relative to the base link, so the hinge springs are the fixed chain's: the base's rigid
    /// motion enters as d'Alembert's force −m a_b on every load and as the air's velocity
    /// relative to the moving point, v_b + J q̇ (one-way: the side axis does not push back on
    /// its parent beyond the static mass and drag the parent's chain carries for it).
    pub fn simulate_on(
        &self,
        wind: &Wind,
        duration_s: f64,
        carrier: Option<&Carrier>,
    ) -> Result<SwayRecord, SwayError> {
        let dt = SWAY_STEP_S;
        let (m, k) = (self.mass_matrix(), self.stiffness_matrix());
        let c = self.rayleigh(&m, &k)?;
        // Newmark, average acceleration: K_eff = K + (2/dt) C + (4/dt²) M.
        let keff = k
            .combine(1.0, &c, 2.0 / dt)
            .combine(1.0, &m, 4.0 / (dt * dt));
        let lk = cholesky(&keff).ok_or(SwayError::Buckles)?;
        let lm = cholesky(&m).ok_or(SwayError::Buckles)?;
        let mean: Vec<DVec3> = self
            .loads
            .iter()
            .map(|l| {
                air_force(
                    &l.drag,
                    wind.direction * wind.mean_speed(l.point.y),
                    DVec3::ZERO,
                )
            })
            .collect();
        let mut q = self.static_response(&mean)?;
        let mut rate = vec![0.0; q.len()];
        let jacobians: Vec<Vec<(usize, DVec3)>> = self
            .loads
            .iter()
            .map(|l| self.jacobian(l.link, l.point))
            .collect();
        // The wind at every load, evaluated every WIND_SPAN_STEPS steps and interpolated.
        // The wind at every load at span s (time s · WIND_SPAN_STEPS · dt): sampled here, or
        // taken from the carrier's samples.
        let sampled = carrier.and_then(|c| c.winds);
        // Each load's mean wind and turbulence scale, worked out once (the same numbers as
        // `Wind::at` works out at every sample).
        let fixed: Vec<FixedPoint> = match sampled {
            Some(_) => Vec::new(),
            None => self
                .loads
                .iter()
                .map(|l| wind.fixed_point(l.point))
                .collect(),
        };
        let winds_at = |s: usize| -> Vec<DVec3> {
            match sampled {
                Some(spans) => spans[s.min(spans.len() - 1)].clone(),
                None => {
                    let t = (s * WIND_SPAN_STEPS) as f64 * dt;
                    fixed.iter().map(|p| wind.at_fixed(p, t)).collect()
                }
            }
        };
        // Into `f` (zeroed here), so that the step loop allocates nothing per step.
        let forces_into = |f: &mut [f64], winds: &[DVec3], rate: &[f64], n: usize| {
            f.fill(0.0);
            let base = carrier.map(|c| (c.attach, (c.motion)(n)));
            for ((load, jac), w) in self.loads.iter().zip(&jacobians).zip(winds) {
                let mut v: DVec3 = jac.iter().map(|&(i, j)| j * rate[i]).sum();
                let mut force = DVec3::ZERO;
                if let Some((attach, b)) = base {
                    let arm = load.point - attach;
                    v += b.velocity + b.spin.cross(arm);
                    force = -load.mass * (b.acceleration + b.angular_acceleration.cross(arm));
                }
                let force = match base {
                    Some(_) => force + air_force(&load.drag, *w, v),
                    None => air_force(&load.drag, *w, v),
                };
                for &(i, j) in jac {
                    f[i] += j.dot(force);
                }
            }
        };
        let dofs = q.len();
        let mut f = vec![0.0; dofs];
        let mut span = (winds_at(0), winds_at(1));
        forces_into(&mut f, &span.0, &rate, 0);
        let kq = k.mul(&q);
        let mut acc = solve(
            &lm,
            &f.iter().zip(&kq).map(|(f, s)| f - s).collect::<Vec<_>>(),
        );
        let steps = (duration_s / dt).ceil() as usize;
        let mut record = SwayRecord {
            dt,
            q: Vec::with_capacity(steps + 1),
            rate: Vec::with_capacity(steps + 1),
            axes: self.axes,
            span_winds: vec![span.0.clone(), span.1.clone()],
            rotations: Vec::new(),
        };
        record.q.push(q.clone());
        record.rate.push(rate.clone());
        let mut winds = span.0.clone();
        let mut scratch = StepScratch::new(dofs);
        let (a0, v0, c0) = (4.0 / (dt * dt), 4.0 / dt, 2.0 / dt);
        for n in 1..=steps {
            let within = n % WIND_SPAN_STEPS;
            if within == 0 {
                let next = winds_at(n / WIND_SPAN_STEPS + 1);
                record.span_winds.push(next.clone());
                span = (std::mem::take(&mut span.1), next);
            }
            let s = within as f64 / WIND_SPAN_STEPS as f64;
            for (w, (a, b)) in winds.iter_mut().zip(span.0.iter().zip(&span.1)) {
                *w = a.lerp(*b, s);
            }
            forces_into(&mut f, &winds, &rate, n);
            let StepScratch {
                mass_part,
                damp_part,
                mm,
                cc,
                rhs,
                forward,
                next,
            } = &mut scratch;
            for i in 0..dofs {
                mass_part[i] = a0 * q[i] + v0 * rate[i] + acc[i];
                damp_part[i] = c0 * q[i] + rate[i];
            }
            m.mul_into(mass_part, mm);
            c.mul_into(damp_part, cc);
            for i in 0..dofs {
                rhs[i] = f[i] + mm[i] + cc[i];
            }
            solve_into(&lk, rhs, forward, next);
            for i in 0..dofs {
                let (moved, was) = (next[i] - q[i], rate[i]);
                rate[i] = c0 * moved - was;
                acc[i] = a0 * moved - v0 * was - acc[i];
                q[i] = next[i];
            }
            record.q.push(q.clone());
            record.rate.push(rate.clone());
        }
        Ok(record.with_rotations())
    }

    /// Rayleigh damping C = αM + βK with the damping ratio at the first two modes.
    fn rayleigh(&self, m: &Matrix, k: &Matrix) -> Result<Matrix, SwayError> {
        let f = self.natural_frequencies_hz()?;
        let w1 = f[0] * std::f64::consts::TAU;
        let w2 = f.get(1).map_or(w1, |x| x * std::f64::consts::TAU);
        // Each plane has the same first mode for a near-vertical stem: take the first mode
        // above it as the second.
        let w2 = f
            .iter()
            .map(|x| x * std::f64::consts::TAU)
            .find(|w| *w > 1.5 * w1)
            .unwrap_or(w2);
        let z = self.damping_ratio;
        let beta = 2.0 * z / (w1 + w2);
        let alpha = beta * w1 * w2;
        Ok(m.combine(alpha, k, beta))
    }
}

/// Stretches of stem per link that carry its mass and drag (midpoints of equal parts).
pub const STEM_POINTS_PER_LINK: usize = 4;

/// Second moment of area of a solid round stem of radius r, m⁴ (physics-references.md §7:
/// πd⁴/64).
pub fn second_moment(radius: f64) -> f64 {
    std::f64::consts::PI * radius.powi(4) / 4.0
}

/// The chain of a stem with centres `centres` (n + 1, base first) and radii `radii` (the
/// frustums' end radii), of modulus `youngs_pa`: each hinge stands for the stem from half the
/// link below it to half the link above it (the base hinge for the first half link), its
/// compliance 1/k = ∫ dx/EI(x) over that stretch; the stem's own mass and cross-flow drag on
/// [`STEM_POINTS_PER_LINK`] points per link.
pub fn stem_chain(centres: &[DVec3], radii: &[f64], youngs_pa: f64) -> Chain {
    let n = centres.len() - 1;
    let samples = 16;
    // ∫ dx / EI over a fraction [s0, s1] of link j.
    let compliance = |j: usize, s0: f64, s1: f64| -> f64 {
        let length = (centres[j + 1] - centres[j]).length();
        (0..samples)
            .map(|k| {
                let s = s0 + (s1 - s0) * (k as f64 + 0.5) / samples as f64;
                let r = radii[j] + (radii[j + 1] - radii[j]) * s;
                (s1 - s0) * length / samples as f64 / (youngs_pa * second_moment(r))
            })
            .sum()
    };
    let stiffness = (0..n)
        .map(|h| {
            let below = if h > 0 {
                compliance(h - 1, 0.5, 1.0)
            } else {
                0.0
            };
            1.0 / (below + compliance(h, 0.0, 0.5))
        })
        .collect();
    let mut loads = Vec::new();
    for j in 0..n {
        let (a, b) = (centres[j], centres[j + 1]);
        let length = (b - a).length();
        for k in 0..STEM_POINTS_PER_LINK {
            let s = (k as f64 + 0.5) / STEM_POINTS_PER_LINK as f64;
            let r = radii[j] + (radii[j + 1] - radii[j]) * s;
            let piece = length / STEM_POINTS_PER_LINK as f64;
            loads.push(Load {
                link: j,
                point: a.lerp(b, s),
                mass: STEM_DENSITY_KG_M3 * std::f64::consts::PI * r * r * piece,
                drag: Drag::Cylinder {
                    axis: (b - a).normalize(),
                    frontal_area: 2.0 * r * piece,
                },
            });
        }
    }
    Chain {
        joints: centres.to_vec(),
        stiffness,
        loads,
        damping_ratio: STEM_DAMPING_RATIO,
        gravity: GRAVITY,
        axes: STEM_AXES,
    }
}

/// The chain of a side axis (a branch or pedicel; `centres` and `radii` in the plant's frame,
/// base first): the main stem's ([`stem_chain`]), bending across its chord ([`bending_axes`]).
/// Its base hinge is clamped to the link it grows from ([`Chain::simulate_on`]).
pub fn side_chain(centres: &[DVec3], radii: &[f64], youngs_pa: f64) -> Chain {
    let mut chain = stem_chain(centres, radii, youngs_pa);
    chain.axes = bending_axes(centres[0], centres[centres.len() - 1]);
    chain
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight vertical rod of five links, radius r, with a tip mass.
    fn rod(length: f64, radius: f64, tip_mass: f64) -> Chain {
        let centres: Vec<DVec3> = (0..=5)
            .map(|k| DVec3::Y * length * k as f64 / 5.0)
            .collect();
        let mut chain = stem_chain(&centres, &[radius; 6], STEM_YOUNGS_MODULUS_PA);
        if tip_mass > 0.0 {
            chain.loads.push(Load {
                link: 4,
                point: centres[5],
                mass: tip_mass,
                drag: Drag::Bluff { area: 0.0 },
            });
        }
        chain
    }

    /// EI of the test rod.
    fn ei(radius: f64) -> f64 {
        STEM_YOUNGS_MODULUS_PA * second_moment(radius)
    }

    /// Mass per length of the test rod, kg/m.
    fn mass_per_length(radius: f64) -> f64 {
        STEM_DENSITY_KG_M3 * std::f64::consts::PI * radius * radius
    }

    /// A uniform cantilever's first natural frequency: f1 = (1.875²/2π) √(EI/(m'L⁴)).
    fn cantilever_f1_hz(length: f64, radius: f64) -> f64 {
        1.875f64.powi(2) / std::f64::consts::TAU
            * (ei(radius) / (mass_per_length(radius) * length.powi(4))).sqrt()
    }

    #[test]
    fn the_steps_buffered_products_and_solves_are_the_allocating_ones_bit_for_bit() {
        let chain = rod(0.6, 0.004, 0.01);
        let (m, k) = (chain.mass_matrix(), chain.stiffness_matrix());
        let keff = k.combine(1.0, &m, 4.0 / (SWAY_STEP_S * SWAY_STEP_S));
        let l = cholesky(&keff).expect("positive definite");
        let n = chain.dofs();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.77).sin() * 1e-3).collect();
        let (mut y, mut x, mut product) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        solve_into(&l, &b, &mut y, &mut x);
        keff.mul_into(&b, &mut product);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x), bits(&solve(&l, &b)));
        assert_eq!(bits(&product), bits(&keff.mul(&b)));
        // And the solve solves: K_eff x = b.
        for (kx, b) in keff.mul(&x).iter().zip(&b) {
            assert!((kx - b).abs() < 1e-12 * b.abs().max(1e-3), "{kx} vs {b}");
        }
    }

    #[test]
    fn a_records_rotation_table_is_the_rotation_of_each_links_rotation_vector() {
        let chain = rod(0.6, 0.004, 0.01);
        let record = chain
            .simulate(&Wind::new(crate::physics::Beaufort::Strong, 3), 0.5)
            .expect("sways");
        assert_eq!(record.links(), 5);
        let mut largest = 0.0f64;
        for (k, q) in record.q.iter().enumerate() {
            for j in 0..5 {
                let exact = DQuat::from_scaled_axis(rotation_vector(&record.axes, q, j));
                let table = record.rotation(k, j);
                assert_eq!(
                    table.to_array().map(f64::to_bits),
                    exact.to_array().map(f64::to_bits)
                );
                largest = largest.max(exact.angle_between(DQuat::IDENTITY));
            }
        }
        // The strong breeze bends the rod: the table holds more than the identity.
        assert!(largest > 1e-3, "{largest} rad");
    }

    #[test]
    fn a_tip_load_bends_the_rod_as_the_cantilever_formula_says() {
        let (length, radius, force) = (0.6, 0.004, 0.05);
        let mut chain = rod(length, radius, 0.0);
        chain.gravity = 0.0;
        chain.loads.push(Load {
            link: 4,
            point: DVec3::Y * length,
            mass: 0.0,
            drag: Drag::Bluff { area: 0.0 },
        });
        let mut forces = vec![DVec3::ZERO; chain.loads.len()];
        *forces.last_mut().unwrap() = DVec3::X * force;
        let q = chain.static_response(&forces).unwrap();
        let tip = chain.displacement(4, DVec3::Y * length, &q).x;
        // δ = PL³/(3EI) (physics-references.md §7).
        let beam = force * length.powi(3) / (3.0 * ei(radius));
        eprintln!("tip deflection {tip:.6} m, beam formula {beam:.6} m");
        assert!((tip / beam - 1.0).abs() < 0.05, "{tip} vs {beam}");
    }

    #[test]
    fn the_first_natural_frequency_is_the_cantilevers() {
        let (length, radius) = (0.6, 0.004);
        let mut chain = rod(length, radius, 0.0);
        chain.gravity = 0.0;
        let f1 = chain.natural_frequencies_hz().unwrap()[0];
        let beam = cantilever_f1_hz(length, radius);
        eprintln!("f1 {f1:.4} Hz, beam {beam:.4} Hz");
        assert!((f1 / beam - 1.0).abs() < 0.05, "{f1} vs {beam}");
        // With a tip mass: f ≈ (1/2π) √(3EI/((M + 0.236 m'L) L³)) (Rayleigh).
        let tip = 0.02;
        let mut chain = rod(length, radius, tip);
        chain.gravity = 0.0;
        let f1 = chain.natural_frequencies_hz().unwrap()[0];
        let rod_mass = mass_per_length(radius) * length;
        let rayleigh = (3.0 * ei(radius) / ((tip + 0.236 * rod_mass) * length.powi(3))).sqrt()
            / std::f64::consts::TAU;
        eprintln!("with tip mass: f1 {f1:.4} Hz, Rayleigh {rayleigh:.4} Hz");
        assert!((f1 / rayleigh - 1.0).abs() < 0.05, "{f1} vs {rayleigh}");
    }

    #[test]
    fn gravity_softens_a_top_heavy_stem_towards_buckling() {
        // A tip weight P lowers the tip-mass frequency by about √(1 − P/P_cr), P_cr = π²EI/(4L²)
        // (physics-references.md §7); past P_cr the chain refuses to sway.
        let (length, radius) = (0.6, 0.004);
        let p_cr = std::f64::consts::PI.powi(2) * ei(radius) / (4.0 * length * length);
        let tip = 0.5 * p_cr / GRAVITY;
        let mut chain = rod(length, radius, tip);
        // A stem a thousandth as heavy: the tip weight alone loads it.
        for load in chain.loads.iter_mut().filter(|l| l.mass < tip) {
            load.mass *= 1e-3;
        }
        let with = chain.natural_frequencies_hz().unwrap()[0];
        chain.gravity = 0.0;
        let without = chain.natural_frequencies_hz().unwrap()[0];
        let ratio = with / without;
        eprintln!(
            "frequency ratio at half the buckling load {ratio:.4} (≈ {:.4})",
            0.5f64.sqrt()
        );
        assert!((ratio / 0.5f64.sqrt() - 1.0).abs() < 0.05, "{ratio}");
        chain.gravity = GRAVITY * 2.5;
        assert_eq!(chain.natural_frequencies_hz(), Err(SwayError::Buckles));
    }

    /// A straight side axis of five links, radius r, from `base` along `direction`.
    fn side_rod(base: DVec3, direction: DVec3, length: f64, radius: f64) -> Chain {
        let d = direction.normalize();
        let centres: Vec<DVec3> = (0..=5)
            .map(|k| base + d * length * k as f64 / 5.0)
            .collect();
        side_chain(&centres, &[radius; 6], STEM_YOUNGS_MODULUS_PA)
    }

    #[test]
    fn an_inclined_side_axis_bends_as_the_cantilever_formula_says_in_both_planes() {
        let (length, radius, force) = (0.3, 0.0015, 0.002);
        let (base, direction) = (DVec3::new(0.02, 0.4, -0.01), DVec3::new(1.0, 0.8, 0.5));
        let mut chain = side_rod(base, direction, length, radius);
        chain.gravity = 0.0;
        let tip = base + direction.normalize() * length;
        chain.loads.push(Load {
            link: 4,
            point: tip,
            mass: 0.0,
            drag: Drag::Bluff { area: 0.0 },
        });
        // δ = PL³/(3EI) (physics-references.md §7), whichever way across the axis it pushes.
        let beam = force * length.powi(3) / (3.0 * ei(radius));
        for across in chain.axes {
            let mut forces = vec![DVec3::ZERO; chain.loads.len()];
            *forces.last_mut().unwrap() = across * force;
            let q = chain.static_response(&forces).unwrap();
            let moved = chain.displacement(4, tip, &q);
            let along = moved.dot(across);
            eprintln!("side axis tip deflection {along:.6} m, beam formula {beam:.6} m");
            assert!((along / beam - 1.0).abs() < 0.05, "{along} vs {beam}");
            assert!(moved.dot(direction.normalize()).abs() < 1e-9 * beam.max(1e-300) + 1e-12);
        }
    }

    #[test]
    fn an_inclined_side_axis_has_the_cantilevers_frequency_and_feels_gravity_along_it() {
        let (length, radius) = (0.3, 0.0015);
        // 60° from the vertical, in the XZ-diagonal plane.
        let direction = DVec3::new(0.75f64.sqrt(), 0.5, 0.0);
        let mut chain = side_rod(DVec3::new(0.0, 0.5, 0.0), direction, length, radius);
        chain.gravity = 0.0;
        let f1 = chain.natural_frequencies_hz().unwrap()[0];
        let beam = cantilever_f1_hz(length, radius);
        eprintln!("side axis f1 {f1:.4} Hz, beam {beam:.4} Hz");
        assert!((f1 / beam - 1.0).abs() < 0.05, "{f1} vs {beam}");
        // A vertical tip weight P compresses the axis by P cos 60° = P/2: at P = P_cr (the
        // upright cantilever's buckling load) its frequencies fall by √(1 − ½) in both planes.
        let p_cr = std::f64::consts::PI.powi(2) * ei(radius) / (4.0 * length * length);
        let tip = p_cr / GRAVITY;
        for load in chain.loads.iter_mut() {
            load.mass *= 1e-3;
        }
        chain.loads.push(Load {
            link: 4,
            point: chain.joints[5],
            mass: tip,
            drag: Drag::Bluff { area: 0.0 },
        });
        let without = chain.natural_frequencies_hz().unwrap();
        chain.gravity = GRAVITY;
        let with = chain.natural_frequencies_hz().unwrap();
        for plane in 0..2 {
            let ratio = with[plane] / without[plane];
            eprintln!(
                "plane {plane}: frequency ratio {ratio:.4} (≈ {:.4})",
                0.5f64.sqrt()
            );
            assert!((ratio / 0.5f64.sqrt() - 1.0).abs() < 0.05, "{ratio}");
        }
    }

    #[test]
    fn a_side_axis_on_an_accelerating_base_settles_at_the_uniform_load_deflection() {
        // A horizontal axis on a base accelerating steadily at a across it feels d'Alembert's
        // uniform load w = m′a: its tip settles at wL⁴/(8EI) against the base (physics-references.md
        // §7's cantilever under a uniform load), once the 5 % damping has let the start ring out.
        let (length, radius, accel) = (0.3, 0.0015, 2.0);
        let mut chain = side_rod(DVec3::new(0.0, 0.4, 0.0), DVec3::X, length, radius);
        chain.gravity = 0.0;
        for load in chain.loads.iter_mut() {
            if let Drag::Cylinder { frontal_area, .. } = &mut load.drag {
                *frontal_area = 0.0;
            }
        }
        let across = DVec3::Z;
        let motion = |_: usize| Base {
            acceleration: across * accel,
            ..Base::STILL
        };
        let carrier = Carrier {
            attach: chain.joints[0],
            motion: &motion,
            winds: None,
        };
        let f1 = chain.natural_frequencies_hz().unwrap()[0];
        let settle = 12.0 / (STEM_DAMPING_RATIO * std::f64::consts::TAU * f1);
        let wind = Wind::at_reference_height(super::super::Beaufort::Calm, 1, 0.4);
        let record = chain.simulate_on(&wind, settle, Some(&carrier)).unwrap();
        let q = record.q.last().unwrap();
        let tip = chain.displacement(4, chain.joints[5], q).dot(across);
        let beam = -mass_per_length(radius) * accel * length.powi(4) / (8.0 * ei(radius));
        eprintln!("settled tip {tip:.6} m, wL⁴/8EI {beam:.6} m after {settle:.1} s");
        assert!((tip / beam - 1.0).abs() < 0.05, "{tip} vs {beam}");
    }

    #[test]
    fn eigenvalues_of_a_known_matrix() {
        let m = Matrix {
            n: 2,
            a: vec![2.0, 1.0, 1.0, 2.0],
        };
        let v = symmetric_eigenvalues(&m);
        assert!(
            (v[0] - 1.0).abs() < 1e-12 && (v[1] - 3.0).abs() < 1e-12,
            "{v:?}"
        );
    }
}
