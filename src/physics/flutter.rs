//! A leaf's flutter about its attachment (issue 12): each leaf a rigid plate on a torsional
//! spring at its attachment (a petiole's tip, or a sessile blade's base), turned by three small
//! rotations about that point (the attachment bending about the two axes across it and
//! twisting about its own), loaded by the same relative-velocity plate drag as the stem's loads
//! ([`sway::air_force`]) on four pieces of the blade, by gravity's second-order moment, and by
//! the motion of the link it rides on (the attachment's acceleration and the link's angular
//! acceleration, as inertial loads in the link's frame).
//!
//! Why a rigid plate on a spring: the leaf node `leaf.<i>` turns about its origin, the
//! attachment, so a rotation track on it draws this motion exactly, in every client and layout;
//! the blade's own bending is not drawn. Why four pieces: a single load at the centroid has no
//! moment about a peltate leaf's attachment (the lotus's, at its centre); quadrants about the
//! centroid give the pitching and rolling moments of an uneven pressure on the blade.
//!
//! The coupling is one-way: the stem's chain already carries every leaf's mass and drag at its
//! centroid (`animation::sway::plant_chain`); the leaf's own turn is not fed back (its spring's
//! moment on the stem is a few mN·m against the stem's N·m). Integration: Newmark's average
//! acceleration rule on the stem's 4 ms grid with the air load from the previous step, as the
//! stem ([`sway`]), stable while the drag's relaxation rate (ρ C U/σ, about 20 /s for a leaf in
//! the strong breeze) times the step stays well below 2.

use super::sway::{self, Drag, Matrix, SwayError};
use super::GRAVITY;
use glam::{DMat3, DQuat, DVec3};

/// Twist-to-bend ratio EI/GJ of a leaf's attachment: 4.3 measured on the petioles of four tree
/// species (Louf et al. 2018, Sci Rep 8:16486, "How wind drives the correlation between leaf
/// shape and mechanical properties"; Vogel 1992 reports 2.7–8.0 for similar species). A
/// sessile blade's base twisting about its midrib is taken to keep the same ratio
/// (UNCONFIRMED: no measurement of a sessile base found).
pub const TWIST_TO_BEND_RATIO: f64 = 4.3;
/// Young's modulus of a petiole, Pa: the stem's (UNCONFIRMED, `sway::STEM_YOUNGS_MODULUS_PA`:
/// herbaceous petioles and scapes are built alike, a turgid parenchyma stiffened by a
/// collenchyma and fibre sheath).
pub const PETIOLE_YOUNGS_MODULUS_PA: f64 = sway::STEM_YOUNGS_MODULUS_PA;
/// How far a sessile blade sags from its drawn pose under its own weight, rad, held out level
/// (the stiffness of its base is set to carry its weight's moment m·g·|r| with this turn).
/// UNCONFIRMED: no bending stiffness of a sessile leaf base found; the drawn leaves are taken to
/// be the plant's pose under gravity, which the tables' sources show as held out and only
/// gently arched, so a base that let the blade droop by more than ~0.1 rad (6°) would not hold
/// it where the botanies draw it, and one much stiffer is unlike a herb's soft leaf base.
pub const SESSILE_SAG_RAD: f64 = 0.1;
/// Structural damping ratio of a leaf's modes (UNCONFIRMED: the stem's,
/// `sway::STEM_DAMPING_RATIO`; the relative-velocity drag adds the air's, which dominates for a
/// blade).
pub const LEAF_DAMPING_RATIO: f64 = sway::STEM_DAMPING_RATIO;
/// Static iterations of the start bent by the mean wind (the drag's normal turns with the leaf;
/// each iteration gains about the ratio of aerodynamic to elastic stiffness, well below 1).
const STATIC_ITERATIONS: usize = 4;

/// One piece of a blade: its area, unit normal and centroid's offset from the attachment
/// (world, at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    pub offset: DVec3,
    pub area: f64,
    pub normal: DVec3,
}

/// How a leaf is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attachment {
    /// At a petiole's tip: bending stiffness `bending` N·m/rad (1 / ∫dx/EI along it), twist
    /// about its tip direction `axis`.
    Petiole { axis: DVec3, bending: f64 },
    /// A sessile blade: its base's stiffness from [`SESSILE_SAG_RAD`], twist about its midrib
    /// (attachment to centroid).
    Sessile,
}

/// A leaf as a rigid plate on a torsional spring.
#[derive(Clone, Debug, PartialEq)]
pub struct LeafPlate {
    /// Its pieces (four quadrants about the centroid).
    pub pieces: Vec<Piece>,
    pub mass: f64,
    /// Centroid's offset from the attachment, world, m.
    pub centroid: DVec3,
    /// Farthest vertex from the attachment, m.
    pub reach: f64,
    /// Inertia about the attachment, world axes, kg·m².
    pub inertia: DMat3,
    /// Spring stiffness about the attachment, N·m/rad (bending across the attachment axis,
    /// twist about it).
    pub spring: DMat3,
    pub damping_ratio: f64,
    /// Gravity, m/s² (0 to compare with the spring alone).
    pub gravity: f64,
    /// Restitution of its contacts ([`LEAF_CONTACT_RESTITUTION`]).
    pub restitution: f64,
}

/// The leaf's base motion at one step: what the link it rides on does there.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Base {
    /// The link's rotation (world).
    pub rotation: DQuat,
    /// Velocity of the attachment, m/s, and its acceleration, m/s².
    pub velocity: DVec3,
    pub acceleration: DVec3,
    /// The link's angular velocity, rad/s, and angular acceleration, rad/s² (world).
    pub spin: DVec3,
    pub angular_acceleration: DVec3,
}

impl Base {
    /// A still base.
    pub const STILL: Base = Base {
        rotation: DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        acceleration: DVec3::ZERO,
        spin: DVec3::ZERO,
        angular_acceleration: DVec3::ZERO,
    };
}

/// The leaf's turn about its attachment per step, in its link's frame (rotation vectors, rad)
/// and their rates, rad/s.
#[derive(Clone, Debug, PartialEq)]
pub struct FlutterRecord {
    pub dt: f64,
    pub turn: Vec<DVec3>,
    pub rate: Vec<DVec3>,
}

/// A stiffness that bends by `bending` about every axis across `axis` and twists about it by
/// `bending` / [`TWIST_TO_BEND_RATIO`].
pub fn spring(axis: DVec3, bending: f64) -> DMat3 {
    let e = axis.normalize();
    let along = outer(e, e);
    (DMat3::IDENTITY - along) * bending + along * (bending / TWIST_TO_BEND_RATIO)
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

fn to_matrix(m: &DMat3) -> Matrix {
    let c = m.to_cols_array_2d();
    Matrix {
        n: 3,
        a: (0..3).flat_map(|i| (0..3).map(move |j| c[j][i])).collect(),
    }
}

impl LeafPlate {
    /// The plate of a blade's triangles (world, at rest) attached at `attach`, of fresh mass
    /// `areal_density` kg/m² per area.
    pub fn new(
        attach: DVec3,
        triangles: &[[DVec3; 3]],
        areal_density: f64,
        attachment: Attachment,
    ) -> LeafPlate {
        let facets: Vec<(DVec3, f64, DVec3)> = triangles
            .iter()
            .map(|[a, b, c]| {
                let n = (*b - *a).cross(*c - *a) * 0.5;
                ((*a + *b + *c) / 3.0 - attach, n.length(), n)
            })
            .collect();
        let area: f64 = facets.iter().map(|f| f.1).sum();
        let mass = area * areal_density;
        let centroid = facets.iter().map(|f| f.0 * f.1).sum::<DVec3>() / area.max(1e-300);
        let normal = facets
            .iter()
            .map(|f| f.2)
            .sum::<DVec3>()
            .normalize_or(DVec3::Y);
        let inertia = facets.iter().fold(DMat3::ZERO, |j, (r, a, _)| {
            j + (DMat3::IDENTITY * r.length_squared() - outer(*r, *r)) * (a * areal_density)
        });
        let reach = triangles
            .iter()
            .flatten()
            .map(|v| (*v - attach).length())
            .fold(0.0, f64::max);
        // Quadrants about the centroid: along the midrib (attachment to centroid, in the
        // blade's plane) and across it.
        let midrib = centroid.reject_from_normalized(normal);
        let along = if midrib.length() > 1e-3 * reach.max(1e-9) {
            midrib.normalize()
        } else {
            normal.any_orthonormal_vector()
        };
        let across = normal.cross(along);
        let mut pieces = vec![(DVec3::ZERO, 0.0, DVec3::ZERO); 4];
        for (r, a, n) in &facets {
            let d = *r - centroid;
            let q = usize::from(d.dot(along) >= 0.0) * 2 + usize::from(d.dot(across) >= 0.0);
            pieces[q].0 += *r * *a;
            pieces[q].1 += a;
            pieces[q].2 += *n;
        }
        let pieces = pieces
            .into_iter()
            .filter(|p| p.1 > 0.0)
            .map(|(moment, area, n)| Piece {
                offset: moment / area,
                area,
                normal: n.normalize_or(normal),
            })
            .collect();
        let spring = match attachment {
            Attachment::Petiole { axis, bending } => spring(axis, bending),
            Attachment::Sessile => {
                let bending = mass * GRAVITY * centroid.length() / SESSILE_SAG_RAD;
                spring(along, bending)
            }
        };
        LeafPlate {
            pieces,
            mass,
            centroid,
            reach,
            inertia,
            spring,
            damping_ratio: LEAF_DAMPING_RATIO,
            gravity: GRAVITY,
            restitution: LEAF_CONTACT_RESTITUTION,
        }
    }

    /// The spring less gravity's geometric stiffness: the second-order change of the weight's
    /// potential −F·(R r) for a small turn θ of the centroid r, F = (0, −m g, 0), which is
    /// ½θᵀ[(F·r) I − ½(F rᵀ + r Fᵀ)]θ (a leaf hanging below its attachment is stiffened, one
    /// held above it softened).
    pub fn stiffness(&self) -> DMat3 {
        let f = DVec3::NEG_Y * (self.mass * self.gravity);
        let r = self.centroid;
        self.spring + DMat3::IDENTITY * f.dot(r) - (outer(f, r) + outer(r, f)) * 0.5
    }

    /// Natural frequencies of the leaf on its spring, Hz, ascending.
    pub fn natural_frequencies_hz(&self) -> Result<Vec<f64>, SwayError> {
        sway::frequencies_hz(&to_matrix(&self.inertia), &to_matrix(&self.stiffness()))
    }

    /// The moment of the air on the turned leaf about its attachment, in the link's frame, N·m:
    /// each piece's plate drag on its velocity relative to the air `wind`.
    fn air_moment(&self, turn: DVec3, rate: DVec3, base: &Base, wind: DVec3) -> DVec3 {
        let world = base.rotation * DQuat::from_scaled_axis(turn);
        let spin = base.spin + base.rotation * rate;
        let moment: DVec3 = self
            .pieces
            .iter()
            .map(|p| {
                let r = world * p.offset;
                let drag = Drag::Plate {
                    normal: world * p.normal,
                    area: p.area,
                    reconfigures: true,
                };
                let v = base.velocity + spin.cross(r);
                r.cross(sway::air_force(&drag, wind, v))
            })
            .sum();
        base.rotation.inverse() * moment
    }

    /// The inertial moment of the base's motion on the leaf in the link's frame, N·m: the
    /// attachment's acceleration acting on the mass at the centroid, the link's angular
    /// acceleration on the inertia.
    fn base_moment(&self, base: &Base) -> DVec3 {
        let to_link = base.rotation.inverse();
        -(self.centroid.cross(to_link * base.acceleration) * self.mass)
            - self.inertia * (to_link * base.angular_acceleration)
    }

    /// The turn a steady `wind` holds the leaf at on a still base turned as `base` is (the
    /// drag's normal turning with it: a few fixed-point iterations).
    pub fn static_turn(&self, base: &Base, wind: DVec3) -> DVec3 {
        let k_inv = self.stiffness().inverse();
        let mut turn = DVec3::ZERO;
        for _ in 0..STATIC_ITERATIONS {
            turn = k_inv * self.air_moment(turn, DVec3::ZERO, base, wind);
        }
        turn
    }

    /// Rayleigh damping C = αJ + βK with the damping ratio at the lowest and highest mode.
    fn damping(&self, k: &DMat3) -> Result<DMat3, SwayError> {
        let f = self.natural_frequencies_hz()?;
        let (w1, w2) = (f[0] * std::f64::consts::TAU, f[2] * std::f64::consts::TAU);
        let beta = 2.0 * self.damping_ratio / (w1 + w2);
        Ok(self.inertia * (beta * w1 * w2) + *k * beta)
    }

    /// The leaf's turn over `steps` steps of `dt` (sample 0 included), its base doing
    /// `base(k)` and the air at its centroid blowing `wind(k)` at step k; it starts turned by
    /// `mean_wind` on its base at rest (so a clip opens in the wind, not with a jolt).
    pub fn simulate(
        &self,
        dt: f64,
        steps: usize,
        base: impl Fn(usize) -> Base,
        wind: impl Fn(usize) -> DVec3,
        mean_wind: DVec3,
    ) -> Result<FlutterRecord, SwayError> {
        self.simulate_touching(dt, steps, (base, wind), mean_wind, |_, _| Vec::new(), None)
    }

    /// [`LeafPlate::simulate`] against obstacles: after every step (and at the start)
    /// `touches(k, turn)` says where the leaf turned by `turn` meets something at step k, and
    /// each contact is resolved as a one-sided constraint ([`resolve_touches`]). With
    /// `resume` = (an earlier record of the same leaf, base and wind, step m ≥ 1), its steps up
    /// to m are kept and the integration goes on from there (its acceleration at m the
    /// equation of motion's under the load step m had): the same motion where nothing was met
    /// before m, for the cost of the steps after it.
    pub fn simulate_touching(
        &self,
        dt: f64,
        steps: usize,
        (base, wind): (impl Fn(usize) -> Base, impl Fn(usize) -> DVec3),
        mean_wind: DVec3,
        mut touches: impl FnMut(usize, DVec3) -> Vec<Touch>,
        resume: Option<(&FlutterRecord, usize)>,
    ) -> Result<FlutterRecord, SwayError> {
        let k = self.stiffness();
        let c = self.damping(&k)?;
        let j = self.inertia;
        let keff = (k + c * (2.0 / dt) + j * (4.0 / (dt * dt))).inverse();
        let start = Base {
            velocity: DVec3::ZERO,
            spin: DVec3::ZERO,
            ..base(0)
        };
        let j_inv = j.inverse();
        let mut turn = self.static_turn(&start, mean_wind);
        let mut rate = DVec3::ZERO;
        let e = self.restitution;
        resolve_touches(&j_inv, &touches(0, turn), (&mut turn, &mut rate), e);
        let load = |turn: DVec3, rate: DVec3, n: usize| {
            let b = base(n);
            self.air_moment(turn, rate, &b, wind(n)) + self.base_moment(&b)
        };
        let mut acc = j_inv * (load(turn, rate, 0) - k * turn - c * rate);
        let mut record = FlutterRecord {
            dt,
            turn: Vec::with_capacity(steps + 1),
            rate: Vec::with_capacity(steps + 1),
        };
        record.turn.push(turn);
        record.rate.push(rate);
        let mut first = 1;
        if let Some((earlier, m)) = resume.filter(|(r, m)| *m >= 1 && *m < r.turn.len()) {
            record.turn.clone_from(&earlier.turn[..=m].to_vec());
            record.rate.clone_from(&earlier.rate[..=m].to_vec());
            let f = load(earlier.turn[m - 1], earlier.rate[m - 1], m);
            (turn, rate) = (earlier.turn[m], earlier.rate[m]);
            acc = j_inv * (f - k * turn - c * rate);
            first = m + 1;
        }
        for n in first..=steps {
            let f = load(turn, rate, n);
            let rhs = f
                + j * (turn * (4.0 / (dt * dt)) + rate * (4.0 / dt) + acc)
                + c * (turn * (2.0 / dt) + rate);
            let next = keff * rhs;
            let next_rate = (next - turn) * (2.0 / dt) - rate;
            acc = (next - turn) * (4.0 / (dt * dt)) - rate * (4.0 / dt) - acc;
            turn = next;
            rate = next_rate;
            let found = touches(n, turn);
            if !found.is_empty() {
                resolve_touches(&j_inv, &found, (&mut turn, &mut rate), e);
                // The state moved: its acceleration is the equation of motion's there.
                acc = j_inv * (f - k * turn - c * rate);
            }
            record.turn.push(turn);
            record.rate.push(rate);
        }
        Ok(record)
    }
}

/// Restitution of a leaf striking a petal, an organ or another part of the plant: 0, a
/// perfectly inelastic contact (the leaf keeps only its motion along the obstacle).
/// UNCONFIRMED: no measured restitution of a leaf on a petal found; both are soft, turgid,
/// water-filled tissues whose impacts are dissipated in the tissue and the thin air film
/// between them, and the petals' own contacts with the plant are inelastic too
/// (`physics::contact`). Any value in 0..=1 keeps the contact from adding energy.
pub const LEAF_CONTACT_RESTITUTION: f64 = 0.0;
/// Gauss–Seidel passes over a step's contacts (each corrects the gaps the earlier ones left;
/// a leaf meets a petal at a few neighbouring points, which two passes settle).
pub const CONTACT_PASSES: usize = 2;

/// One point of the leaf inside an obstacle's proxy at one step, in the leaf's link frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touch {
    /// The leaf point's offset from the attachment, as turned, m.
    pub offset: DVec3,
    /// Unit normal pushing the leaf point out of the obstacle.
    pub normal: DVec3,
    /// Distance the point lies outside the proxy, m (negative: inside).
    pub gap: f64,
    /// The obstacle's own velocity along `normal` there, m/s.
    pub obstacle_speed: f64,
}

/// Resolves contacts as one-sided constraints gap ≥ 0 on the leaf's turn θ, whose gap changes
/// by G·δθ with G = r × n (r the point's offset, n the normal: a small turn δθ moves the point
/// by δθ × r): each inside point is moved out along J⁻¹G, the least-inertia way, and, if it
/// approaches the obstacle faster than the obstacle recedes, given the impulse along J⁻¹G that
/// leaves it separating at [`LEAF_CONTACT_RESTITUTION`] times its approach speed. Relative to
/// the obstacle the kinetic energy ½ θ̇ᵀJθ̇ then falls by (1 − e²)·½ v²/(GᵀJ⁻¹G) for a
/// restitution e in 0 ..= 1: never a gain.
pub fn resolve_touches(
    j_inv: &DMat3,
    touches: &[Touch],
    (turn, rate): (&mut DVec3, &mut DVec3),
    restitution: f64,
) {
    let start = *turn;
    for _ in 0..CONTACT_PASSES {
        for t in touches {
            let g = t.offset.cross(t.normal);
            let dir = *j_inv * g;
            let w = g.dot(dir);
            if w <= 1e-300 {
                continue;
            }
            // The gap the earlier corrections of this step left (linearised).
            let gap = t.gap + g.dot(*turn - start);
            if gap < 0.0 {
                *turn += dir * (-gap / w);
            }
            let approach = g.dot(*rate) - t.obstacle_speed;
            if approach < 0.0 {
                *rate += dir * (-(1.0 + restitution) * approach / w);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat rectangular blade `length` × `width` out along +X from the origin, level (normal
    /// +Y), as `nx` × `nz` cells of two triangles.
    fn blade(length: f64, width: f64, nx: usize, nz: usize) -> Vec<[DVec3; 3]> {
        let p = |i: usize, k: usize| {
            DVec3::new(
                length * i as f64 / nx as f64,
                0.0,
                width * (k as f64 / nz as f64 - 0.5),
            )
        };
        (0..nx)
            .flat_map(|i| (0..nz).map(move |k| (i, k)))
            .flat_map(|(i, k)| {
                [
                    [p(i, k), p(i, k + 1), p(i + 1, k)],
                    [p(i + 1, k), p(i, k + 1), p(i + 1, k + 1)],
                ]
            })
            .collect()
    }

    const SIGMA: f64 = 0.25;

    /// A `length` × `width` blade of `cells` (along, across) on a petiole spring of `bending`
    /// N·m/rad about X, gravity off: the plate the frequency formulas are written for.
    fn weightless_hinged_plate(
        length: f64,
        width: f64,
        cells: (usize, usize),
        bending: f64,
    ) -> LeafPlate {
        let mut leaf = LeafPlate::new(
            DVec3::ZERO,
            &blade(length, width, cells.0, cells.1),
            SIGMA,
            Attachment::Petiole {
                axis: DVec3::X,
                bending,
            },
        );
        leaf.gravity = 0.0;
        leaf
    }

    #[test]
    fn a_hinged_plate_pitches_at_the_analytic_frequency() {
        // Pitch of a plate hinged at one edge: f = (1/2π)√(k / (m L²/3)); twist about its
        // midrib: (1/2π)√((k/4.3) / (m W²/12)).
        let (length, width, bending) = (0.1, 0.04, 2e-3);
        let leaf = weightless_hinged_plate(length, width, (40, 8), bending);
        let m = SIGMA * length * width;
        let pitch = (bending / (m * length * length / 3.0)).sqrt() / std::f64::consts::TAU;
        let twist = (bending / TWIST_TO_BEND_RATIO / (m * width * width / 12.0)).sqrt()
            / std::f64::consts::TAU;
        // Bending in the blade's plane: (1/2π)√(k / (m (L²/3 + W²/12))), the lowest.
        let sideways = (bending / (m * (length * length / 3.0 + width * width / 12.0))).sqrt()
            / std::f64::consts::TAU;
        let f = leaf.natural_frequencies_hz().unwrap();
        eprintln!(
            "sideways {:.4} Hz vs {sideways:.4}; pitch {:.4} vs {pitch:.4}; twist {:.4} vs {twist:.4}",
            f[0], f[1], f[2]
        );
        // The inertia sums each triangle at its centroid: low by the cells' own I (1/40², 1/8²).
        assert!((f[0] / sideways - 1.0).abs() < 0.01, "{f:?} vs {sideways}");
        assert!((f[1] / pitch - 1.0).abs() < 0.01, "{f:?} vs {pitch}");
        assert!((f[2] / twist - 1.0).abs() < 0.01, "{f:?} vs {twist}");
    }

    /// Zero crossings per second / 2 of a signal sampled every dt.
    fn crossing_frequency(x: &[f64], dt: f64) -> f64 {
        let crossings: Vec<usize> = (1..x.len())
            .filter(|&k| (x[k - 1] < 0.0) != (x[k] < 0.0))
            .collect();
        let (first, last) = (crossings[0], *crossings.last().unwrap());
        (crossings.len() - 1) as f64 / 2.0 / ((last - first) as f64 * dt)
    }

    #[test]
    fn a_released_leaf_rings_at_its_natural_frequency_and_dies_down() {
        // Bent by a steady 3 m/s wind, then the wind stops: it swings back and forth at its
        // damped natural frequency √(1 − ζ²) f about the pose it rests in.
        let (length, width, bending) = (0.1, 0.04, 2e-3);
        let leaf = weightless_hinged_plate(length, width, (20, 4), bending);
        let f = leaf.natural_frequencies_hz().unwrap()[1];
        let dt = sway::SWAY_STEP_S;
        let record = leaf
            .simulate(dt, 1000, |_| Base::STILL, |_| DVec3::ZERO, DVec3::Y * 3.0)
            .unwrap();
        let pitch: Vec<f64> = record.turn.iter().map(|t| t.z).collect();
        assert!(pitch[0] > 0.05, "bent up by the wind: {}", pitch[0]);
        let ringing = crossing_frequency(&pitch, dt);
        let damped = f * (1.0 - LEAF_DAMPING_RATIO.powi(2)).sqrt();
        eprintln!("rings at {ringing:.4} Hz, damped natural {damped:.4} Hz");
        assert!(
            (ringing / damped - 1.0).abs() < 0.02,
            "{ringing} vs {damped}"
        );
        let late = pitch[800..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(late < 0.1 * pitch[0], "dies down: {late} of {}", pitch[0]);
    }

    #[test]
    fn a_sessile_blade_sags_by_the_stated_angle_under_its_weight() {
        // The weight's moment m g |r| on the base's spring: SESSILE_SAG_RAD, less gravity's
        // own geometric softening of a level blade (about the pitch axis it is zero).
        let leaf = LeafPlate::new(
            DVec3::ZERO,
            &blade(0.1, 0.04, 20, 4),
            SIGMA,
            Attachment::Sessile,
        );
        let weight = DVec3::NEG_Y * leaf.mass * GRAVITY;
        let sag = leaf.spring.inverse() * leaf.centroid.cross(weight);
        eprintln!("sag {:.4} rad", sag.length());
        assert!((sag.length() / SESSILE_SAG_RAD - 1.0).abs() < 1e-9, "{sag}");
    }

    /// A weightless, airless, undamped 10 × 4 cm blade hinged at its base (a linear
    /// oscillator in pitch, about Z) whose only contact point is its tip, and a wall: the
    /// half-space below the plane through the hinge pitched down by `wall` rad.
    fn blade_over_a_wall(wall: f64) -> (LeafPlate, impl Fn(usize, DVec3) -> Vec<Touch>) {
        let length = 0.1;
        let mut leaf = weightless_hinged_plate(length, 0.04, (20, 4), 2e-3);
        leaf.pieces.clear();
        leaf.damping_ratio = 0.0;
        // The plane's normal, up out of the wall.
        let normal = DVec3::new(wall.sin(), wall.cos(), 0.0);
        let touches = move |_: usize, turn: DVec3| {
            let tip = DQuat::from_scaled_axis(turn) * (DVec3::X * length);
            let gap = tip.dot(normal);
            match gap < 0.0 {
                true => vec![Touch {
                    offset: tip,
                    normal,
                    gap,
                    obstacle_speed: 0.0,
                }],
                false => Vec::new(),
            }
        };
        (leaf, touches)
    }

    #[test]
    fn a_pendulum_stopped_by_a_wall_rebounds_to_the_analytic_angle() {
        // An undamped oscillator of amplitude A meets the wall at −w with speed ω√(A² − w²)
        // and leaves it at e times that: it swings back out to √(w² + e²(A² − w²)) on the far
        // side and never again below −w; without the wall it swings to −A.
        for restitution in [0.0, 0.5, 1.0] {
            let (mut leaf, touches) = blade_over_a_wall(0.1);
            leaf.restitution = restitution;
            let a = 0.2;
            let record = swing_from(&leaf, a, touches);
            let wall = 0.1;
            let low = record.iter().copied().fold(f64::INFINITY, f64::min);
            // The first swing back up after the impact: the highest pitch after the lowest.
            // The first impact (the projection leaves the leaf within 1e-6 rad of the wall).
            let hit = record
                .iter()
                .position(|&p| p <= -wall + 1e-4)
                .expect("meets the wall");
            let back = record[hit..]
                .iter()
                .position(|&p| p > 0.0)
                .map(|k| k + hit)
                .expect("swings back");
            let peak = record[back..]
                .iter()
                .take_while(|&&p| p > 0.0)
                .copied()
                .fold(0.0, f64::max);
            let analytic = (wall * wall + restitution.powi(2) * (a * a - wall * wall)).sqrt();
            eprintln!("e = {restitution}: lowest {low:.5}, rebound {peak:.5} vs {analytic:.5}");
            // The impact is found at the end of the step it happens in, the leaf up to one
            // step into the wall and slowed there by the spring by up to ω²·w·dt: the rebound
            // is low by up to e·ω·w·dt (0.0049 rad at e = 0.5), and the linearised gap leaves
            // the leaf within (ω A dt)² of the wall; the highest sample misses the swing's peak
            // by up to w (ω dt)²/8.
            let w = leaf.natural_frequencies_hz().unwrap()[1] * std::f64::consts::TAU;
            let dt = sway::SWAY_STEP_S;
            assert!(low >= -wall - (w * a * dt).powi(2), "{low}");
            assert!(
                (peak - analytic).abs() <= restitution * w * wall * dt + wall * (w * dt).powi(2),
                "{peak} vs {analytic}"
            );
        }
        let (leaf, _) = blade_over_a_wall(0.1);
        let free = swing_from(&leaf, 0.2, |_, _| Vec::new());
        let low = free.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((low + 0.2).abs() < 1e-3, "{low}");
    }

    /// The pitch of `leaf` released at rest from a pitch up of `a` rad, against `touches`.
    fn swing_from(
        leaf: &LeafPlate,
        a: f64,
        touches: impl FnMut(usize, DVec3) -> Vec<Touch>,
    ) -> Vec<f64> {
        record_from(leaf, a, touches)
            .turn
            .iter()
            .map(|t| t.z)
            .collect()
    }

    /// The record of `leaf` released at rest from a pitch up of `a` rad (turns shifted by
    /// it): an airless leaf starts straight, so a steady moment −K·a (the base's angular
    /// acceleration J⁻¹K·a) holds it about −a, and θ + a is the motion released from a.
    fn record_from(
        leaf: &LeafPlate,
        a: f64,
        mut touches: impl FnMut(usize, DVec3) -> Vec<Touch>,
    ) -> FlutterRecord {
        let shift = DVec3::Z * a;
        let held = Base {
            angular_acceleration: leaf.inertia.inverse() * (leaf.stiffness() * shift),
            ..Base::STILL
        };
        let mut record = leaf
            .simulate_touching(
                sway::SWAY_STEP_S,
                1000,
                (|_| held, |_| DVec3::ZERO),
                DVec3::ZERO,
                |n, turn| touches(n, turn + shift),
                None,
            )
            .unwrap();
        for t in record.turn.iter_mut() {
            *t += shift;
        }
        record
    }

    /// Kinetic and elastic energy of the leaf at step k of a record (turn about the origin).
    fn energy(leaf: &LeafPlate, record: &FlutterRecord, k: usize) -> f64 {
        let (t, r) = (record.turn[k], record.rate[k]);
        0.5 * r.dot(leaf.inertia * r) + 0.5 * t.dot(leaf.stiffness() * t)
    }

    #[test]
    fn the_wall_never_adds_energy() {
        // Undamped and airless, the leaf's energy holds (Newmark's average acceleration rule
        // conserves it); every impact can only take some away, all of it along the wall's
        // normal for e = 0.
        for restitution in [0.0, 0.5, 1.0] {
            let (mut leaf, touches) = blade_over_a_wall(0.1);
            leaf.restitution = restitution;
            let record = record_from(&leaf, 0.2, touches);
            let e0 = energy(&leaf, &record, 0);
            let most = (0..record.turn.len())
                .map(|k| energy(&leaf, &record, k))
                .fold(0.0, f64::max);
            let last = energy(&leaf, &record, record.turn.len() - 1);
            eprintln!("e = {restitution}: energy {e0:.3e} J at the start, at most {most:.3e}, last {last:.3e}");
            assert!(most <= e0 * (1.0 + 1e-9), "{most} > {e0}");
            if restitution < 1.0 {
                assert!(last < e0 * 0.9, "{last} vs {e0}");
            }
        }
    }

    #[test]
    fn a_leaf_blown_onto_a_wall_rests_on_it() {
        // A steady 3 m/s downward wind bends the blade down to its static pitch; a wall above
        // that pitch stops it, and with the air's damping it comes to rest against the wall.
        let length = 0.1;
        let leaf = weightless_hinged_plate(length, 0.04, (20, 4), 2e-3);
        let down = DVec3::NEG_Y * 3.0;
        let free = leaf.static_turn(&Base::STILL, down).z;
        let wall = 0.5 * free.abs();
        let (_, touches) = blade_over_a_wall(wall);
        let record = leaf
            .simulate_touching(
                sway::SWAY_STEP_S,
                1500,
                (|_| Base::STILL, |_| down),
                DVec3::ZERO,
                touches,
                None,
            )
            .unwrap();
        let pitch: Vec<f64> = record.turn.iter().map(|t| t.z).collect();
        let last = pitch[pitch.len() - 1];
        let low = pitch.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!(
            "static pitch {free:.4}, wall {:.4}, rests at {last:.4}, lowest {low:.4}",
            -wall
        );
        assert!(free < -0.1, "bent down by the wind: {free}");
        assert!(
            (last + wall).abs() < 1e-3 * wall.max(1.0),
            "{last} vs {}",
            -wall
        );
        assert!(low >= -wall - 1e-6, "{low}");
        // Against the wall in pitch (the wall leaves it free to turn along it).
        let late = record.rate[1200..]
            .iter()
            .map(|r| r.z.abs())
            .fold(0.0, f64::max);
        assert!(late < 1e-3, "at rest: {late} rad/s");
    }

    #[test]
    fn a_shaken_base_swings_the_leaf() {
        // The link turning back and forth at the leaf's own frequency drives it (resonance):
        // the leaf turns relative to its link, where a still base leaves it still.
        let mut leaf = LeafPlate::new(
            DVec3::ZERO,
            &blade(0.1, 0.04, 20, 4),
            SIGMA,
            Attachment::Sessile,
        );
        leaf.gravity = 0.0;
        let w = leaf.natural_frequencies_hz().unwrap()[1] * std::f64::consts::TAU;
        let dt = sway::SWAY_STEP_S;
        let shaken = |n: usize| Base {
            angular_acceleration: DVec3::Z * (-0.01 * w * w * (w * n as f64 * dt).sin()),
            ..Base::STILL
        };
        let record = leaf
            .simulate(dt, 500, shaken, |_| DVec3::ZERO, DVec3::ZERO)
            .unwrap();
        let peak = record.turn.iter().map(|t| t.z.abs()).fold(0.0, f64::max);
        let still = leaf
            .simulate(dt, 500, |_| Base::STILL, |_| DVec3::ZERO, DVec3::ZERO)
            .unwrap();
        assert!(peak > 0.01, "{peak}");
        assert!(still.turn.iter().all(|t| *t == DVec3::ZERO));
    }
}
