//! Air forces on a petal, summed over its facets, with the torque τ = Σ (rᵢ − x) × Fᵢ (paper
//! eq. 11).
//!
//! Default, [`ThinPlate`]: quasi-steady thin-plate aerodynamics per facet on the velocity
//! relative to the air, uᵢ = v + ω×rᵢ − w(pᵢ, t), after Andersen, Pesavento & Wang 2005
//! (J. Fluid Mech. 541, 65–90), generalised to 3D facet by facet as MuJoCo's ellipsoid fluid
//! model does:
//! - normal pressure drag −½ρ·C_N·A·(n·u)|n·u|·n (a plate's pressure acts along its normal),
//! - skin friction −½ρ·C_F·A·|u_t|·u_t along the plate,
//! - circulation (Kutta) lift ρ·C_T·A·|u|²·sin α·cos α, perpendicular to u in the plane of u and
//!   n (α the angle of attack, sin α = |n·û|): APW's translational circulation
//!   Γ_T = C_T·l·|u|·sin α cos α per unit span, i.e. C_L = C_T·sin 2α, written per facet as
//!   ρ·C_T·A·(n·u)·((n×u)×u)/|u|. (Before, this term was short by a factor |u|: kg/s, not N.)
//! - added mass along the mean normal, with its Munk moment, and the rotational circulation
//!   ½ρ·C_R·A·l·(ω_p × u) of a pitching plate (both applied in `step`).
//!   Rotation enters through ω×rᵢ, so spinning facets feel drag and lift too (rotational damping
//!   and the Magnus-like rotational lift of APW).
//!
//! The paper's model, [`PaperAero`], is kept as printed, with two repairs said here: its facet
//! drag k·(n·v)·v does positive work whenever n·v < 0, so |n·v| is used; and it acts on the
//! petal's own velocity, with the wind as a separate force ½·C·ρ·|w|²·S (eq. 10). That separate
//! force is only consistent because the drag ignores the air's motion: once drag uses the
//! relative velocity (the default model), a wind force on top counts the wind twice (in a 12 m/s
//! wind about 170× a petal's weight, and it never vanishes as the petal catches up with the air).

use super::shell::RigidShell;
use super::wind::WindColumn;
use super::AIR_DENSITY;
use glam::{DQuat, DVec3};

/// Quasi-steady thin-plate coefficients (dimensionless), after Andersen, Pesavento & Wang 2005
/// (APW, JFM 541, 65–90 and 91–104), who fit C_T = 1.2, C_R = π, A = 1.4, B = 1.0 to measured
/// plates (drag from Wang, Birch & Dickinson 2004: C_D(α) = A − B·cos 2α).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinPlate {
    /// Normal (pressure) drag coefficient of a plate broadside to the flow. APW's 2D fit gives
    /// A + B = 2.4 for an infinite strip ([`ThinPlate::apw_strip`]); a finite plate of aspect
    /// ratio ~1 (a petal) has 1.17 (Hoerner 1965, §3), so the default is 1.2.
    pub normal_drag: f64,
    /// Tangential (edgewise) drag coefficient for flow along the plate; 0.4, APW's edgewise
    /// value A − B at Re ~ 10³ — skin friction plus the pressure drag of the edges, far above a
    /// smooth plate's 1.33/√Re. A smooth-plate 0.05 lets a strip glide edgewise until the Munk
    /// moment tumbles it at any inertia (`examples/strip.rs`).
    pub friction: f64,
    /// APW's translational circulation coefficient C_T (lift C_L = C_T·sin 2α); 1.2.
    pub lift: f64,
    /// Include added mass along the plate normal (default true).
    pub added_mass: bool,
    /// Rotational circulation coefficient C_R of APW's Γ_R = ½·C_R·l²·ω: a plate pitching at
    /// ω_p while moving at u through the air feels ½ρ·C_R·A·l·(ω_p × u), l = 2r the chord of the
    /// disc of equal area (default π, APW's value). Applied in `step` as an exact rotation of u.
    ///
    /// Rotational damping has no separate coefficient: each facet's normal drag on its own
    /// velocity ω×r gives a torque ∝ |ω|ω. On a 2D strip of half-chord a that is
    /// ρ·C_N·a⁴·|ω|ω/4, APW's μ₂ term πρa⁴μ₂|ω|ω with μ₂ = C_N/(4π): 0.19 with C_N = 2.4,
    /// where APW chose μ₂ = 0.2. Their linear μ₁ term (viscous) is left out: at Re ~ 10³ it is
    /// smaller than the quadratic one once the plate turns at more than U/a.
    pub rotational_lift: f64,
}

/// APW's fitted coefficients (JFM 541, §4 of the companion paper, 91–104).
pub mod apw {
    /// Translational circulation C_T.
    pub const C_T: f64 = 1.2;
    /// Rotational circulation C_R.
    pub const C_R: f64 = std::f64::consts::PI;
    /// Drag C_D(α) = A − B·cos 2α.
    pub const A: f64 = 1.4;
    pub const B: f64 = 1.0;
}

/// Broadside drag coefficient of a finite flat plate of aspect ratio ~1 (Hoerner 1965: 1.17).
pub const FINITE_PLATE_NORMAL_DRAG: f64 = 1.2;

impl Default for ThinPlate {
    fn default() -> Self {
        ThinPlate {
            normal_drag: FINITE_PLATE_NORMAL_DRAG,
            friction: apw::A - apw::B,
            lift: apw::C_T,
            added_mass: true,
            rotational_lift: apw::C_R,
        }
    }
}

impl ThinPlate {
    /// APW's 2D coefficients unchanged (broadside drag A + B): for a long strip, the case they
    /// fitted and mapped.
    pub fn apw_strip() -> ThinPlate {
        ThinPlate {
            normal_drag: apw::A + apw::B,
            ..ThinPlate::default()
        }
    }
}

/// The paper's model: facet drag on the petal's own velocity plus a separate wind force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperAero {
    /// Air damping coefficient per unit petal area, kg/m³ (k = this × S). Default ½ρC_N with
    /// C_N = 1.2, which gives the same broadside terminal speed as the thin plate.
    pub damping_per_area: f64,
    /// Wind force coefficient C in ½·C·ρ·v²·S; default 1.2.
    pub wind_coefficient: f64,
}

impl Default for PaperAero {
    fn default() -> Self {
        PaperAero {
            damping_per_area: 0.5 * AIR_DENSITY * 1.2,
            wind_coefficient: 1.2,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AeroModel {
    ThinPlate(ThinPlate),
    Paper(PaperAero),
}

impl Default for AeroModel {
    fn default() -> Self {
        AeroModel::ThinPlate(ThinPlate::default())
    }
}

/// Net air force (N) and torque about the centre of mass (N·m), world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirLoad {
    pub force: DVec3,
    pub torque: DVec3,
}

/// The air load on a petal at position `x` (its centre of mass), orientation `q`, velocity `v`
/// and angular velocity `omega`, in the wind `wind` (at this instant, by height). Computed in
/// the body frame, where the facets are stored: one rotation in and one out per call.
/// An upper bound of |force| that [`air_load`] gives on a body at rest (no velocity, no spin)
/// in winds no faster than `wind_speed` anywhere over it, N: per facet each term is at most
/// its coefficient × area × |u|² (½ρC_N, ½ρC_F and ρC_T for the thin plate; ½ρ·C_wind for
/// the paper's wind force, its drag being zero at rest), with a 1e-6 slack for rounding.
pub fn rest_load_bound(model: &AeroModel, shell: &RigidShell, wind_speed: f64) -> f64 {
    let per_area = match model {
        AeroModel::ThinPlate(p) => {
            0.5 * AIR_DENSITY * (p.normal_drag.abs() + p.friction.abs())
                + AIR_DENSITY * p.lift.abs()
        }
        AeroModel::Paper(p) => 0.5 * AIR_DENSITY * p.wind_coefficient.abs(),
    };
    let area: f64 = shell.facets.iter().map(|f| f.area).sum();
    per_area * area * wind_speed * wind_speed * (1.0 + 1e-6)
}

pub fn air_load(
    model: &AeroModel,
    shell: &RigidShell,
    x: DVec3,
    q: DQuat,
    v: DVec3,
    omega: DVec3,
    wind: &WindColumn,
) -> AirLoad {
    let to_body = q.inverse();
    let (v_b, omega_b, up_b) = (to_body * v, to_body * omega, to_body * DVec3::Y);
    let wind_b = wind.rotated(to_body);
    let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
    let half_rho = 0.5 * AIR_DENSITY;
    for facet in &shell.facets {
        let (r, n) = (facet.centroid, facet.normal);
        let facet_velocity = v_b + omega_b.cross(r);
        let w = wind_b.at_height(x.y + r.dot(up_b));
        let f = match model {
            AeroModel::ThinPlate(p) => {
                let u = facet_velocity - w;
                let un = n.dot(u);
                let tangential = u - n * un;
                let mut f = -n * (half_rho * p.normal_drag * facet.area * un * un.abs())
                    - tangential * (half_rho * p.friction * facet.area * tangential.length());
                let speed_squared = u.length_squared();
                if speed_squared > 1e-18 {
                    f += n.cross(u).cross(u)
                        * (AIR_DENSITY * p.lift * facet.area * un / speed_squared.sqrt());
                }
                f
            }
            AeroModel::Paper(p) => {
                // Eq. (8)–(9): F_d = Σ fᵢ·sᵢ/S with fᵢ = −k|n·vᵢ|vᵢ and k = damping × S, so each
                // facet carries −damping·sᵢ·|n·vᵢ|·vᵢ. Eq. (10): the wind force on the windward
                // area, shared among facets by their projected area.
                let drag = -facet_velocity
                    * (p.damping_per_area * facet.area * n.dot(facet_velocity).abs());
                let speed = w.length();
                let wind_force = if speed > 1e-12 {
                    w * (half_rho
                        * p.wind_coefficient
                        * speed
                        * facet.area
                        * n.dot(w / speed).abs())
                } else {
                    DVec3::ZERO
                };
                drag + wind_force
            }
        };
        force += f;
        torque += r.cross(f);
    }
    AirLoad {
        force: q * force,
        torque: q * torque,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Surface;
    use glam::{Vec2, Vec3};

    fn square() -> RigidShell {
        let mut s = Surface::default();
        for (x, z) in [(-0.02, -0.02), (0.02, -0.02), (0.02, 0.02), (-0.02, 0.02)] {
            s.positions.push(Vec3::new(x, 0.0, z));
            s.normals.push(Vec3::Y);
            s.uvs.push(Vec2::ZERO);
        }
        s.indices = vec![0, 2, 1, 0, 3, 2];
        RigidShell::new(&s, 0.1)
    }

    /// The thin-plate model with only its translational circulation (lift) left on.
    fn lift_only() -> AeroModel {
        AeroModel::ThinPlate(ThinPlate {
            normal_drag: 0.0,
            friction: 0.0,
            added_mass: false,
            rotational_lift: 0.0,
            ..ThinPlate::default()
        })
    }

    #[test]
    fn broadside_drag_is_half_rho_cn_a_v_squared_against_the_motion() {
        let shell = square();
        let model = AeroModel::default();
        let load = air_load(
            &model,
            &shell,
            DVec3::ZERO,
            DQuat::IDENTITY,
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::ZERO,
            &WindColumn::uniform(DVec3::ZERO),
        );
        let want = 0.5 * AIR_DENSITY * 1.2 * 0.04 * 0.04;
        assert!(
            (load.force - DVec3::new(0.0, want, 0.0)).length() < 1e-6 * want,
            "{:?}",
            load.force
        );
        assert!(load.torque.length() < 1e-15);
    }

    /// The bound `release_by_load` skips samples by holds in every direction of the wind, for
    /// both models, and is within a small factor of the broadside load (it is no vacuous cap).
    #[test]
    fn the_rest_load_bound_holds_in_every_wind_direction_and_is_near_the_broadside_load() {
        let shell = square();
        let paper = AeroModel::Paper(PaperAero::default());
        for model in [AeroModel::default(), lift_only(), paper] {
            let speed = 3.0;
            let bound = rest_load_bound(&model, &shell, speed);
            let mut largest = 0.0f64;
            for k in 0..200 {
                let (a, b) = (k as f64 * 0.37, k as f64 * 0.11);
                let dir = DVec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos());
                let q = DQuat::from_rotation_x(k as f64 * 0.05);
                let wind = WindColumn::uniform(dir * speed);
                let load = air_load(
                    &model,
                    &shell,
                    DVec3::ZERO,
                    q,
                    DVec3::ZERO,
                    DVec3::ZERO,
                    &wind,
                );
                assert!(
                    load.force.length() <= bound,
                    "{model:?} {k}: {:?} > {bound}",
                    load.force
                );
                largest = largest.max(load.force.length());
            }
            assert!(largest > 0.2 * bound, "{model:?}: {largest} vs {bound}");
        }
    }

    #[test]
    fn lift_is_perpendicular_to_the_relative_velocity_and_upwards_for_a_gliding_plate() {
        let shell = square();
        let model = lift_only();
        let v = DVec3::new(1.0, -0.2, 0.0);
        let load = air_load(
            &model,
            &shell,
            DVec3::ZERO,
            DQuat::IDENTITY,
            v,
            DVec3::ZERO,
            &WindColumn::uniform(DVec3::ZERO),
        );
        assert!(load.force.dot(v).abs() < 1e-12, "lift does no work");
        assert!(load.force.y > 0.0, "{:?}", load.force);
    }

    #[test]
    fn lift_is_rho_ct_a_u_squared_sin_cos_and_scales_with_the_square_of_the_speed() {
        let shell = square();
        let model = lift_only();
        let alpha = 0.3f64;
        let lift_at = |speed: f64| {
            let v = DVec3::new(alpha.cos(), -alpha.sin(), 0.0) * speed;
            air_load(
                &model,
                &shell,
                DVec3::ZERO,
                DQuat::IDENTITY,
                v,
                DVec3::ZERO,
                &WindColumn::uniform(DVec3::ZERO),
            )
            .force
            .length()
        };
        for speed in [0.25, 1.0, 8.0] {
            let want =
                AIR_DENSITY * apw::C_T * 0.04 * 0.04 * speed * speed * alpha.sin() * alpha.cos();
            let got = lift_at(speed);
            assert!(
                (got / want - 1.0).abs() < 1e-6,
                "|u| {speed}: {got} N vs {want} N"
            );
            let ratio = lift_at(2.0 * speed) / got;
            assert!(
                (ratio - 4.0).abs() < 1e-9,
                "doubling |u| multiplies lift by {ratio}"
            );
        }
    }

    #[test]
    fn thin_plate_sees_only_the_relative_velocity() {
        let shell = square();
        let model = AeroModel::default();
        let w = DVec3::new(5.0, 0.3, -1.0);
        let moving = air_load(
            &model,
            &shell,
            DVec3::ZERO,
            DQuat::from_rotation_x(0.4),
            w + DVec3::Y,
            DVec3::new(0.0, 2.0, 1.0),
            &WindColumn::uniform(w),
        );
        let still = air_load(
            &model,
            &shell,
            DVec3::ZERO,
            DQuat::from_rotation_x(0.4),
            DVec3::Y,
            DVec3::new(0.0, 2.0, 1.0),
            &WindColumn::uniform(DVec3::ZERO),
        );
        assert!(
            (moving.force - still.force).length() < 1e-12
                && (moving.torque - still.torque).length() < 1e-12
        );
    }

    #[test]
    fn paper_drag_with_absolute_value_never_does_positive_work() {
        let shell = square();
        let model = AeroModel::Paper(PaperAero::default());
        for k in 0..50 {
            let a = k as f64 * 0.37;
            let v = DVec3::new(a.cos(), (1.3 * a).sin(), (0.7 * a).cos());
            let omega = DVec3::new((0.5 * a).sin(), a.cos(), 0.2) * 10.0;
            let q = DQuat::from_euler(glam::EulerRot::XYZ, a, 0.5 * a, 0.1);
            let load = air_load(
                &model,
                &shell,
                DVec3::ZERO,
                q,
                v,
                omega,
                &WindColumn::uniform(DVec3::ZERO),
            );
            assert!(
                load.force.dot(v) + load.torque.dot(omega) <= 1e-15,
                "power at k={k}"
            );
        }
    }
}
