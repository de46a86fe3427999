//! The fall clips (paper §3.2): after full bloom the petals detach, outer whorl first, and fall
//! as rigid bodies in one of three winds; the simulation is baked into each petal node's
//! translation and rotation, reduced to the keys LINEAR interpolation needs within
//! [`Tolerance`] (1 mm at every vertex, and 1°, by default).
//!
//! Each petal is its full-bloom shape frozen at release (a rigid shell with fixed-resolution
//! aerodynamic and contact proxies, `physics::shell`), released from its pose on the swaying
//! flower with the flower's velocity and spin there (`sway`: the plant sways in the same wind,
//! simulated first); its keys are baked in its node's parent's frame as a client draws it: the
//! still `petals` node at the flower's rest frame, the petal following the swaying flower by
//! keys until its release ([`petals_held_apart`]), or the moving flower itself where the whole
//! flower falls. Petals are simulated one after
//! another in release order; those that landed raise the ground for the next (see
//! `physics::contact`). One seeded turbulent wind field is shared by all petals of one clip. A petal
//! not at rest on the ground within [`FallSettings::flight_cap_s`] is an error, never a petal
//! frozen in the air.
//!
//! On water (the table's `ground: water`) a petal is never at rest: "done" is settled afloat,
//! at rest relative to the drifting surface for the rest criteria's `hold_s`. From then on it
//! lies as it landed and drifts with the surface at a constant velocity ([`PetalFall::drift`]),
//! which the clips carry on to their end ([`carry_drift`]); floating petals do not raise the
//! ground, so they neither pile up nor push each other (two that meet overlap).

use super::flutter_contact::FlowerProxies;
use super::keyframes::{reduce_with_clearance_at, same_hemisphere, Tolerance};
use super::sway::{self, PlantSwayError, Sway};
use super::{Clip, Interpolation, Track, TrackValues};
use crate::geometry::plant::{FlowerGeometry, Placement, PlantGeometry};
use crate::physics::contact::{Capsule, HeightField, Obstacles, Touching, WATER_LEEWAY};
use crate::physics::shell::{Part, ProxyResolutions};
use crate::physics::step::{step, StepParams};
use crate::physics::{aero, AeroModel, Beaufort, BodyState, Inertia, RigidShell, Wind, GRAVITY};
use crate::species::{AeroChoice, Ground, Shedding, SpeciesTable};
use glam::{DQuat, DVec3, Quat, Vec3};
use std::time::Instant;

/// Name of the fall clip in a wind: `fall_calm`, `fall_breeze`, `fall_strong`.
pub fn clip_name(wind: Beaufort) -> String {
    format!("fall_{}", wind.name())
}

/// When a petal on the ground counts as at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestCriteria {
    /// Mean speed below which a petal on the ground counts as at rest, m/s (default 1 mm/s).
    pub speed: f64,
    /// Mean angular speed below which it counts as at rest, rad/s (default 0.05).
    pub spin: f64,
    /// Over how long that is judged, s (default 0.3). Judged on displacement over this
    /// window, not on the instantaneous velocity, which contact jitter keeps at ~1 mm/s while
    /// the petal stays put.
    pub hold_s: f64,
    /// Contact flickers for a step or two while a petal rocks: off the ground for longer than
    /// this is flight again, s (default 0.05).
    pub contact_gap_s: f64,
    /// A petal wedged between stem, ground and other petals can creep by contact jitter for
    /// ever; the longer it has lain there, the more creep counts as rest: (after lying this
    /// long in contact, s; speed and spin bounds multiplied by this). Default ×5 after 2 s,
    /// ×20 after 4 s. The file then holds it still.
    pub creep_allowance: [(f64, f64); 2],
}

impl Default for RestCriteria {
    fn default() -> Self {
        RestCriteria {
            speed: 1e-3,
            spin: 0.05,
            hold_s: 0.3,
            contact_gap_s: 0.05,
            creep_allowance: [(2.0, 5.0), (4.0, 20.0)],
        }
    }
}

/// Settings of a fall simulation.
#[derive(Clone, Copy, Debug)]
pub struct FallSettings {
    pub step: StepParams,
    /// Interval of the recorded samples before reduction, s (default 0.01).
    pub sample_interval_s: f64,
    /// Interval while touching the ground, s (default 0.002): a petal rocking on landing turns
    /// fast, and interpolating 10 ms apart would cut a fraction of a millimetre into the ground.
    pub contact_sample_interval_s: f64,
    /// Longest a petal is followed after release, s (default 120). A petal not at rest on the
    /// ground by then fails the build with [`FallError::NotAtRest`]: it is never left frozen in
    /// the air.
    pub flight_cap_s: f64,
    pub rest: RestCriteria,
    pub tolerance: Tolerance,
    /// Resolutions of the aerodynamic and contact proxies (fixed: the fall's cost does not
    /// depend on the drawing resolution; `physics::shell`).
    pub proxies: ProxyResolutions,
}

impl Default for FallSettings {
    fn default() -> Self {
        FallSettings {
            step: StepParams::default(),
            sample_interval_s: 0.01,
            contact_sample_interval_s: 0.002,
            flight_cap_s: 120.0,
            rest: RestCriteria::default(),
            // 0.1 mm of the 1 mm budget is kept for lifting keys clear of the ground.
            tolerance: Tolerance {
                translation_m: 0.9e-3,
                ..Tolerance::default()
            },
            proxies: ProxyResolutions::default(),
        }
    }
}

/// Why a fall could not be baked.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FallError {
    #[error("{clip}: {source}")]
    Sway {
        clip: String,
        source: PlantSwayError,
    },
    #[error(
        "{node} in {clip} did not come to rest {on} within {cap_s} s of its release: \
         it was {height_m:.2} m up{where_}"
    )]
    NotAtRest {
        node: String,
        clip: String,
        /// "on the ground", or "afloat on the water".
        on: &'static str,
        cap_s: f64,
        height_m: f64,
        /// ", caught on the stem" or "".
        where_: &'static str,
    },
}

/// One petal's baked fall, in its node's parent's frame: the still `petals` node at the
/// flower's rest frame where the petals are held apart ([`petals_held_apart`]), else the
/// swaying flower ([`PetalFall::frame`]).
#[derive(Clone, Debug)]
pub struct PetalFall {
    pub node: String,
    /// A petal; false for an organ carried by a whole falling flower (no bloom weights).
    pub petal: bool,
    pub release_s: f64,
    /// When it came to rest, s from the clip's start.
    pub rest_s: Option<f64>,
    /// Samples every `sample_interval_s` from release, node translation and rotation.
    pub times: Vec<f64>,
    pub translations: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    /// Indices of `times` kept as keys.
    pub keys: Vec<usize>,
    /// Keys while still attached, before the release (time from the clip's start,
    /// translation, rotation): the attached pose from the start and, for a wilting segment,
    /// the onset of its droop (the flight's first key holds the wilted pose).
    pub attached: Vec<(f64, DVec3, DQuat)>,
    /// Height lost in the air divided by the time in the air, m/s.
    pub descent_speed: f64,
    /// Displacement of the centre of mass along the wind (+X), m.
    pub drift_m: f64,
    /// Oscillation frequency of the petal's tilt in free flight (before landing, not touching
    /// the stem), Hz.
    pub flutter_hz: f64,
    /// The link of the stem its flower rides on and the flower's rest frame: at rest on the
    /// ground it is held still in the world while the flower sways on.
    pub link: usize,
    pub flower_rest: Placement,
    /// Whether its node hangs under the still `petals` node (at `flower_rest`) rather than
    /// under the swaying flower.
    pub held_apart: bool,
    /// Farthest a vertex lies from the node's origin, m (for the held keys' tolerance).
    pub reach_m: f64,
    /// A box holding every drawn vertex, node frame (least, greatest corner; m), for a node
    /// that is the body itself (a petal shed alone), else `None`: the follow keys' tolerance
    /// judged at its corners ([`Tolerance::vertex_box`]).
    pub vertex_box: Option<(DVec3, DVec3)>,
    /// Velocity it drifts at once settled (`rest_s`), plant frame, m/s: the water surface's
    /// drift, held to the clip's end; zero on soil.
    pub drift: DVec3,
}

impl PetalFall {
    /// Its node's parent's frame at clip time t (plant frame): the flower's rest frame for a
    /// petal held apart, else the swaying flower's.
    pub fn frame(&self, sway: &Sway, t: f64) -> Placement {
        baked_frame(self.held_apart, self.link, &self.flower_rest, sway, t)
    }
}

/// The frame a petal's keys are baked in at clip time t (its node's parent, plant frame): the
/// flower's rest frame where the petals are held apart, else the flower swaying on `link`.
fn baked_frame(
    held_apart: bool,
    link: usize,
    flower_rest: &Placement,
    sway: &Sway,
    t: f64,
) -> Placement {
    if held_apart {
        flower_rest.clone()
    } else {
        sway.placement(link, flower_rest, t)
    }
}

/// Whether a table's petals hang under a still node of their own (`petals`, at the flower's
/// rest frame) instead of under the flower: all but those of a whole falling flower, whose
/// petals fall with its organs as one body under the flower. A petal resting on the ground
/// under a swaying flower needs a key for every sway step of the flower to stay still in the
/// world (thousands per clip); under a still node it needs one, and it follows the flower by
/// keys only while attached (README, Sway).
pub fn petals_held_apart(table: &SpeciesTable) -> bool {
    table.fall.shedding != Shedding::WholeFlower
}

/// All petals in one wind.
#[derive(Clone, Debug)]
pub struct FallResult {
    pub wind: Beaufort,
    pub petals: Vec<PetalFall>,
    /// The plant's sway in this wind: the frames the petals are baked in move with it.
    pub sway: Sway,
    /// Wall-clock time of the simulation, s.
    pub wall_s: f64,
}

impl FallResult {
    pub fn duration(&self) -> f64 {
        self.petals
            .iter()
            .map(|p| {
                p.rest_s
                    .unwrap_or(p.release_s + p.times.last().copied().unwrap_or(0.0))
            })
            .fold(0.0, f64::max)
    }
}

fn aero_model(table: &SpeciesTable) -> AeroModel {
    match table.fall.aero {
        AeroChoice::ThinPlate => AeroModel::ThinPlate(aero::ThinPlate::default()),
        AeroChoice::Paper => AeroModel::Paper(aero::PaperAero::default()),
    }
}

/// Release times of every petal of the first flower, `[whorl][petal]`, s from the clip's
/// start: outer whorl first.
pub fn release_times(table: &SpeciesTable) -> Vec<Vec<f64>> {
    flower_release_times(table, 0)
}

/// Release times of flower k's petals, `[whorl][petal]`, before its own offset: the same rule
/// as the first flower's, with its own seeded jitter (flower 0's is [`release_times`]).
pub fn flower_release_times(table: &SpeciesTable, k: usize) -> Vec<Vec<f64>> {
    let f = &table.fall;
    let salt = 0xfa11 ^ ((k as u64) << 32);
    super::per_petal(table, salt, f.jitter_s, |w, i, jitter| {
        f.release_start_s + w as f64 * f.whorl_interval_s + i as f64 * f.petal_interval_s + jitter
    })
}

/// Capsules around the stem's segments, the branches and pedicels, and every receptacle (with
/// the link of the stem each rides on); the ground, soil or (for `ground: water`) a surface
/// drifting in `wind`.
fn obstacles(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    wind: &Wind,
) -> (Obstacles, Vec<Option<usize>>) {
    let anchors = sway::anchors(table, plant);
    let chain = |axis: &crate::geometry::stem::StemAxis, place: &dyn Fn(DVec3) -> DVec3| {
        (0..axis.centres.len() - 1)
            .map(|k| Capsule {
                a: place(axis.centres[k]),
                b: place(axis.centres[k + 1]),
                radius: axis.radii[k].max(axis.radii[k + 1]),
            })
            .collect::<Vec<_>>()
    };
    let mut capsules = chain(&plant.stem_axis, &|p| p);
    let mut links: Vec<Option<usize>> = (0..capsules.len()).map(Some).collect();
    for (a, (side, &link)) in plant.axes.iter().zip(&anchors.axes).enumerate() {
        if side.kind == crate::geometry::plant::AxisKind::Petiole {
            continue;
        }
        let shape = &plant.axis_shapes[side.shape].shape;
        capsules.extend(chain(&shape.path, &|p| side.placement.apply(p)));
        // A bending axis's segment k rides on its own link k.
        match anchors.sides.iter().find(|s| s.axis == a) {
            Some(bent) => links.extend((0..bent.links()).map(|k| Some(bent.first + k))),
            None => links.resize(capsules.len(), link),
        }
    }
    let r = table.flower.receptacle_radius_m;
    for (flower, &link) in plant.flowers.iter().zip(&anchors.flowers) {
        links.push(Some(link));
        let base = flower.frame.translation;
        let up = flower.frame.rotation * DVec3::Y;
        // Half the receptacle's radius: attached petals' bases sit at its rim and must not
        // start inside the proxy.
        capsules.push(Capsule {
            a: base,
            b: base + up * r,
            radius: 0.5 * r,
        });
    }
    let ground_drift = match table.ground {
        Ground::Soil => DVec3::ZERO,
        Ground::Water => water_drift(wind),
    };
    let obstacles = Obstacles {
        ground: HeightField::default(),
        has_ground: true,
        ground_drift,
        capsules,
    };
    (obstacles, links)
}

/// The water surface's drift in a wind, m/s: [`WATER_LEEWAY`] × the mean wind at 10 m, along it.
pub fn water_drift(wind: &Wind) -> DVec3 {
    wind.direction * (WATER_LEEWAY * wind.speed_at_10m)
}

/// What every petal of one fall shares.
struct FallWorld<'a> {
    params: StepParams,
    ground: Ground,
    wind: Wind,
    obstacles: Obstacles,
    /// The link of the stem each capsule of `obstacles` rides on (None: on the ground).
    capsule_links: Vec<Option<usize>>,
    sway: Sway,
    settings: &'a FallSettings,
    clip: String,
}

/// A node carried by a shed body, with its pose in the body's frame.
#[derive(Clone, Debug)]
struct Member {
    node: String,
    /// A petal (its bloom weights are held in the fall clips), not an organ.
    petal: bool,
    translation: DVec3,
    rotation: DQuat,
}

/// One body to shed: a petal, or several parts falling as one rigid body (a fused corolla, a
/// whole flower), and when and how it lets go.
struct ShedBody {
    shell: RigidShell,
    /// The frame of the flower it grows on (plant frame, at rest).
    flower: Placement,
    /// The link of the stem that flower rides on.
    link: usize,
    /// Whether the members' nodes hang under the still `petals` node ([`petals_held_apart`]):
    /// the body is baked in the flower's rest frame, not in the swaying flower's.
    held_apart: bool,
    /// The body's frame in the flower's frame while attached and wilted, when it lets go.
    placement: Placement,
    /// Its frame before it wilted (the same as `placement` if it does not wilt).
    turgid: Placement,
    members: Vec<Member>,
    /// Scheduled release by age, s from the clip's start.
    scheduled_s: f64,
    /// Angular velocity at release, rad/s, flower frame (zero but for a whole corolla, which
    /// tips off the ovary it sits on; a whole flower breaks off its pedicel at rest).
    spin: DVec3,
}

impl ShedBody {
    /// The frame its keys are baked in at clip time t (the members' parent, plant frame).
    fn frame(&self, sway: &Sway, t: f64) -> Placement {
        baked_frame(self.held_apart, self.link, &self.flower, sway, t)
    }
}

/// Simulates every petal's fall in one wind.
pub fn simulate(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    wind_kind: Beaufort,
    settings: &FallSettings,
) -> Result<FallResult, FallError> {
    let proxies = FlowerProxies::of(plant);
    simulate_sharing(table, plant, wind_kind, settings, &proxies)
}

/// [`simulate`] with the flower parts' proxies the leaves meet, [`FlowerProxies::of`] `plant`,
/// worked out once for all its winds (the same bytes as [`simulate`]).
pub fn simulate_sharing(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    wind_kind: Beaufort,
    settings: &FallSettings,
    proxies: &FlowerProxies,
) -> Result<FallResult, FallError> {
    let started = Instant::now();
    let bodies = shed_bodies(table, plant, settings);
    let clip = clip_name(wind_kind);
    let last_release = bodies.iter().map(|b| b.scheduled_s).fold(0.0, f64::max);
    // The sway is simulated before the petals, over as long as the fall will take; a fall that
    // outlasts the guess is run again over a sway long enough (the same bytes either way).
    let mut horizon = last_release + SWAY_FLIGHT_ALLOWANCE_S;
    loop {
        let sway =
            Sway::simulate(table, plant, wind_kind, horizon).map_err(|source| FallError::Sway {
                clip: clip.clone(),
                source,
            })?;
        let mut result = fall_in(table, plant, wind_kind, settings, &bodies, sway, proxies)?;
        let needed = result.duration() + END_HOLD_S;
        if needed <= horizon {
            // The clips end there: so do the joints' tracks, and the frames held petals are
            // baked in with them.
            result.sway.end_at(needed);
            result.wall_s = started.elapsed().as_secs_f64();
            return Ok(result);
        }
        horizon = needed + SWAY_FLIGHT_ALLOWANCE_S;
    }
}

/// How long after the last scheduled release the sway is first simulated for, s (a petal takes
/// a few seconds to fall and settle; a longer fall runs again). The bundled plants' falls end
/// at most 1.4–3.2 s after their last scheduled release (the lotus in calm air the latest), so
/// 5 s leaves them room; the sway and the leaves' flutter cost in proportion to it (with 12 s
/// the whole build took 1/0.87 of the CPU, README "Build time and file size").
pub const SWAY_FLIGHT_ALLOWANCE_S: f64 = 5.0;

/// Every body's fall in one wind, the plant swaying as `sway` says.
fn fall_in(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    wind_kind: Beaufort,
    settings: &FallSettings,
    bodies: &[ShedBody],
    sway: Sway,
    proxies: &FlowerProxies,
) -> Result<FallResult, FallError> {
    let mut params = settings.step;
    params.aero = aero_model(table);
    // The turbulence has the surface layer's scales at the flower's height (the sway's field).
    let wind = sway::petal_wind(wind_kind, table, plant);
    let (obstacles, capsule_links) = obstacles(table, plant, &wind);
    let mut world = FallWorld {
        params,
        ground: table.ground,
        obstacles,
        capsule_links,
        sway,
        wind,
        settings,
        clip: clip_name(wind_kind),
    };
    let mut order: Vec<(f64, usize)> = bodies
        .iter()
        .enumerate()
        .map(|(k, body)| (release_by_load(table, body, &world), k))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut petals = Vec::new();
    for (release_s, k) in order {
        petals.extend(fall_one(&bodies[k], release_s, table, &mut world)?);
    }
    petals.sort_by(|a, b| a.node.cmp(&b.node));
    // The leaves' flutter against the petals still on their flowers (their releases known now).
    world
        .sway
        .meet_flowers(table, plant, proxies, &world.wind, &petals)
        .map_err(|source| FallError::Sway {
            clip: world.clip.clone(),
            source,
        })?;
    Ok(FallResult {
        wind: wind_kind,
        petals,
        sway: world.sway,
        wall_s: 0.0,
    })
}

/// The bodies the flower sheds, by the table's `fall.shedding`.
fn shed_bodies(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    settings: &FallSettings,
) -> Vec<ShedBody> {
    let flower = &table.flower;
    // Every petal of a whorl has the whorl's bloom shape: one shell per whorl.
    let shells: Vec<RigidShell> = plant
        .whorls
        .iter()
        .map(|whorl| {
            RigidShell::from_patch(
                &whorl.set.keys[2],
                &whorl.set.surfaces[2],
                settings.proxies,
                flower.petal_areal_density_kg_m2,
                flower.petal_thickness_m,
            )
        })
        .collect();
    let mut bodies = Vec::new();
    let links = sway::anchors(table, plant).flowers;
    for (head, &link) in plant
        .flowers
        .iter()
        .zip(&links)
        .filter(|(h, _)| h.plan.opens)
    {
        let releases: Vec<Vec<f64>> = flower_release_times(table, head.plan.index)
            .into_iter()
            .map(|whorl| whorl.into_iter().map(|t| t + head.plan.offset_s).collect())
            .collect();
        match table.fall.shedding {
            Shedding::PetalByPetal | Shedding::WiltThenDrop => bodies.extend(single_bodies(
                table,
                plant,
                (head, link),
                &shells,
                &releases,
            )),
            Shedding::WholeCorolla | Shedding::WholeFlower => {
                bodies.push(whole_body(table, plant, (head, link), &shells, &releases))
            }
        }
    }
    bodies
}

/// Each petal of one flower its own body, released at its own time (wilted first for
/// `wilt_then_drop`).
fn single_bodies(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    (head, link): (&FlowerGeometry, usize),
    shells: &[RigidShell],
    releases: &[Vec<f64>],
) -> Vec<ShedBody> {
    let fall = &table.fall;
    let mut bodies = Vec::new();
    for (w, whorl) in plant.whorls.iter().enumerate() {
        for (i, placement) in whorl.set.placements.iter().enumerate() {
            let wilted = match fall.shedding {
                Shedding::WiltThenDrop => wilted(placement, fall.wilt_droop_deg),
                _ => placement.clone(),
            };
            bodies.push(ShedBody {
                shell: shells[w].clone(),
                flower: head.frame.clone(),
                link,
                held_apart: petals_held_apart(table),
                placement: wilted,
                turgid: placement.clone(),
                members: vec![Member {
                    node: head.part_name(&placement.name),
                    petal: true,
                    translation: DVec3::ZERO,
                    rotation: DQuat::IDENTITY,
                }],
                scheduled_s: releases[w][i],
                spin: DVec3::ZERO,
            });
        }
    }
    bodies
}

/// Every petal (and for `whole_flower` every organ) of one flower as one rigid body in the
/// flower's frame, released at the first scheduled time.
fn whole_body(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    (head, link): (&FlowerGeometry, usize),
    shells: &[RigidShell],
    releases: &[Vec<f64>],
) -> ShedBody {
    let shedding = table.fall.shedding;
    let first = releases
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mut members = Vec::new();
    let mut parts: Vec<(RigidShell, DVec3, DQuat, bool)> = Vec::new();
    for (w, whorl) in plant.whorls.iter().enumerate() {
        for placement in &whorl.set.placements {
            members.push(Member {
                node: head.part_name(&placement.name),
                petal: true,
                translation: placement.translation,
                rotation: placement.rotation,
            });
            parts.push((
                shells[w].clone(),
                placement.translation,
                placement.rotation,
                true,
            ));
        }
    }
    if shedding == Shedding::WholeFlower {
        carry_organs(plant, table, head, &mut members, &mut parts);
    }
    let parts: Vec<Part> = parts
        .iter()
        .map(|(shell, translation, rotation, aerodynamic)| Part {
            shell,
            translation: *translation,
            rotation: *rotation,
            aerodynamic: *aerodynamic,
        })
        .collect();
    let frame = Placement {
        name: crate::names::FLOWER.to_string(),
        translation: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
        scale: 1.0,
    };
    ShedBody {
        shell: RigidShell::compound(&parts),
        flower: head.frame.clone(),
        link,
        held_apart: petals_held_apart(table),
        placement: frame.clone(),
        turgid: frame,
        members,
        scheduled_s: first,
        spin: if shedding == Shedding::WholeCorolla {
            tip_off(table)
        } else {
            DVec3::ZERO
        },
    }
}

/// Rate at which a shed corolla or flower tips off what it sat on, rad/s (UNCONFIRMED: a
/// fused corolla threaded on the style and sitting on the ovary cannot fall straight down, and
/// a real one leaves by tipping over the side; 3 rad/s turns it 10° in 60 ms).
pub const TIP_OFF_RAD_S: f64 = 3.0;

/// The spin a whole corolla or flower is released with: [`TIP_OFF_RAD_S`] about a
/// horizontal axis of the flower at a seeded azimuth.
fn tip_off(table: &SpeciesTable) -> DVec3 {
    let azimuth =
        (table.seed ^ 0x7199) as f64 * 0.618_033_988_749_895 % 1.0 * std::f64::consts::TAU;
    DVec3::new(azimuth.cos(), 0.0, azimuth.sin()) * TIP_OFF_RAD_S
}

/// The organs join a whole falling flower: each top-level organ node is a member, and every
/// organ's open shape (its last key, in the flower's frame) adds its mass, at the petals'
/// areal density, and its contact vertices; organs are small beside the perianth, so their
/// air load is left out.
fn carry_organs(
    plant: &PlantGeometry,
    table: &SpeciesTable,
    head: &FlowerGeometry,
    members: &mut Vec<Member>,
    parts: &mut Vec<(RigidShell, DVec3, DQuat, bool)>,
) {
    for node in &plant.organs.nodes {
        members.push(Member {
            node: head.part_name(&node.placement.name),
            petal: false,
            translation: node.placement.translation,
            rotation: node.placement.rotation,
        });
    }
    for (node, placed) in plant.organs.flattened() {
        let Some(surface) = plant.organs.meshes[node.mesh].keys.last() else {
            continue;
        };
        let mut moved = surface.clone();
        for p in &mut moved.positions {
            *p = placed.apply(p.as_dvec3()).as_vec3();
        }
        if moved.triangles().next().is_none() {
            continue;
        }
        let shell = RigidShell::new(&moved, table.flower.petal_areal_density_kg_m2);
        if shell.area > 0.0 {
            parts.push((shell, DVec3::ZERO, DQuat::IDENTITY, false));
        }
    }
}

/// A segment's wilted pose: turned about its base, outwards and down, by `droop_deg` (about
/// the tangent of the receptacle at its base, the flower's +Y being its axis).
fn wilted(placement: &Placement, droop_deg: f64) -> Placement {
    let radial = DVec3::new(placement.translation.x, 0.0, placement.translation.z);
    let radial = if radial.length() > 1e-9 {
        radial.normalize()
    } else {
        // A segment attached on the axis: outwards is where its blade points.
        let tip = placement.rotation * DVec3::Y;
        DVec3::new(tip.x, 0.0, tip.z).normalize_or(DVec3::X)
    };
    let axis = DVec3::Y.cross(radial).normalize();
    Placement {
        rotation: DQuat::from_axis_angle(axis, droop_deg.to_radians()) * placement.rotation,
        ..placement.clone()
    }
}

/// When a body lets go: at its scheduled time, or earlier once the air load on it, still
/// attached, exceeds its weakening attachment (`fall.detach_load_weights` body weights at the
/// clip's start, nothing at the schedule). Checked every sample interval.
fn release_by_load(table: &SpeciesTable, body: &ShedBody, world: &FallWorld) -> f64 {
    let scheduled = body.scheduled_s;
    let strength = table.fall.detach_load_weights * body.shell.mass * GRAVITY;
    let step = world.settings.sample_interval_s;
    if strength <= 0.0 || scheduled <= 0.0 {
        return scheduled;
    }
    let rotation = body.flower.rotation * body.placement.rotation;
    let centre =
        body.flower.apply(body.placement.translation) + rotation * body.shell.centre_of_mass;
    let samples = (scheduled / step).floor() as usize;
    // No air can load the body more than this (its highest facet bounds the wind over it):
    // while the attachment holds more, the sample needs no evaluation (in calm air, none do).
    let top = centre.y
        + body
            .shell
            .facets
            .iter()
            .map(|f| f.centroid.length())
            .fold(0.0, f64::max);
    let most = aero::rest_load_bound(
        &world.params.aero,
        &body.shell,
        world.wind.speed_bound_below(top),
    );
    for k in 0..samples {
        let t = k as f64 * step;
        if most < strength * (1.0 - t / scheduled) {
            continue;
        }
        let column = world.wind.column_at(centre, t);
        let load = aero::air_load(
            &world.params.aero,
            &body.shell,
            centre,
            rotation,
            DVec3::ZERO,
            DVec3::ZERO,
            &column,
        );
        if load.force.length() >= strength * (1.0 - t / scheduled) {
            return t;
        }
    }
    scheduled
}

/// Samples of one petal's flight: node poses in the flower's frame, and the tilt in free flight
/// (before landing, touching nothing) for the flutter frequency.
struct FlightRecord {
    times: Vec<f64>,
    translations: Vec<DVec3>,
    rotations: Vec<DQuat>,
    tilt: Vec<f64>,
}

impl FlightRecord {
    fn push(&mut self, t: f64, shell: &RigidShell, flower: &Placement, state: &BodyState) {
        let inv = flower.rotation.inverse();
        let origin = state.position - state.orientation * shell.centre_of_mass;
        self.times.push(t);
        self.translations.push(inv * (origin - flower.translation));
        self.rotations.push((inv * state.orientation).normalize());
    }
}

/// Watches a petal's contacts and says when it is at rest on the ground (relative to its
/// surface: afloat, drifting with the water).
#[derive(Default)]
struct RestWatch {
    /// The ground's drift, m/s (zero on soil).
    drift: DVec3,
    /// The states since the petal came onto the ground (time, position, orientation), from
    /// the latest one at least a judging window old: the window slides with every step.
    recent: std::collections::VecDeque<(f64, DVec3, DQuat)>,
    touching_since: Option<f64>,
    last_ground_touch: Option<f64>,
}

impl RestWatch {
    /// Whether the ground was touched within the contact gap (so the petal is on it).
    fn on_ground(&self, t: f64, rest: &RestCriteria) -> bool {
        self.last_ground_touch
            .is_some_and(|last| t - last < rest.contact_gap_s)
    }

    /// Updates with the state after the step ending at `t`; true once at rest: once the
    /// last `hold_s` on the ground (a window ending at any step, not only at multiples of
    /// `hold_s` from the landing) moved and turned it less than the criteria allow. Only the
    /// ground holds a petal at rest: one caught on the stem slides off it.
    fn update(&mut self, t: f64, state: &BodyState, ground: bool, rest: &RestCriteria) -> bool {
        if ground {
            self.last_ground_touch = Some(t);
        }
        if !self.on_ground(t, rest) {
            self.recent.clear();
            self.touching_since = None;
            return false;
        }
        let touch_start = *self.touching_since.get_or_insert(t);
        self.recent
            .push_back((t, state.position, state.orientation));
        while self.recent.len() > 1 && t - self.recent[1].0 >= rest.hold_s {
            self.recent.pop_front();
        }
        let (t0, position, orientation) = self.recent[0];
        if t - t0 < rest.hold_s {
            return false;
        }
        let lain = t - touch_start;
        let allowance = rest
            .creep_allowance
            .iter()
            .filter(|(after, _)| lain > *after)
            .map(|(_, factor)| *factor)
            .fold(1.0, f64::max);
        let moved = (state.position - position - self.drift * (t - t0)).length() / (t - t0);
        moved < allowance * rest.speed
            && state.orientation.angle_between(orientation) / (t - t0) < allowance * rest.spin
    }
}

/// The end of one body's flight.
struct Flight {
    record: FlightRecord,
    /// The ground's drift from `rest_s` on, plant frame, m/s (zero on soil).
    drift: DVec3,
    start: DVec3,
    end: BodyState,
    landed_at: Option<f64>,
    rest_s: f64,
}

/// Sheds one body at `release_s` and bakes the fall of every node it carries.
fn fall_one(
    body: &ShedBody,
    release_s: f64,
    table: &SpeciesTable,
    world: &mut FallWorld,
) -> Result<Vec<PetalFall>, FallError> {
    let (shell, settings) = (&body.shell, world.settings);
    let flower = &world.sway.placement(body.link, &body.flower, release_s);
    // It lets go of what it grew on (the receptacle, for a whole flower): capsules its
    // contact vertices start inside are no obstacle to it. The stem and the receptacles stand
    // where the sway has them at the release (and stay there for this flight).
    let rotation = flower.rotation * body.placement.rotation;
    let centre = flower.apply(body.placement.translation) + rotation * shell.centre_of_mass;
    let all = std::mem::take(&mut world.obstacles.capsules);
    let moved: Vec<Capsule> = all
        .iter()
        .zip(&world.capsule_links)
        .map(|(c, &link)| match link {
            Some(link) => Capsule {
                a: world.sway.place(link, c.a, release_s),
                b: world.sway.place(link, c.b, release_s),
                radius: c.radius,
            },
            None => *c,
        })
        .collect();
    world.obstacles.capsules = moved
        .iter()
        .filter(|c| {
            !shell
                .vertices
                .iter()
                .any(|v| capsule_contains(c, centre + rotation * *v))
        })
        .copied()
        .collect();
    let flight = fly(body, release_s, world);
    world.obstacles.capsules = all;
    let mut flight = flight?;
    // A body at rest on the ground joins the ground the next ones land on: its top surface,
    // half a thickness (and the proxy's chord error) above its contact vertices. One afloat
    // drifts away: it raises nothing.
    let (end, margin) = (flight.end, shell.contact_margin);
    if world.ground == Ground::Soil {
        world.obstacles.ground.add_points(
            shell
                .vertices
                .iter()
                .map(|v| end.position + end.orientation * *v + DVec3::Y * margin),
        );
    }
    let frame_at = |t: f64| body.frame(&world.sway, release_s + t);
    let keys = bake_keys(&mut flight.record, shell, &frame_at, settings.tolerance);
    let attached = attached_keys(body, release_s, table.fall.wilt_s);
    let reach = shell
        .vertices
        .iter()
        .map(|v| (*v + shell.centre_of_mass).length())
        .fold(0.0, f64::max);
    Ok(body
        .members
        .iter()
        .map(|m| PetalFall {
            link: body.link,
            flower_rest: body.flower.clone(),
            held_apart: body.held_apart,
            reach_m: reach + m.translation.length(),
            vertex_box: (m.translation == DVec3::ZERO && m.rotation == DQuat::IDENTITY)
                .then(|| drawn_box(shell)),
            ..member_fall(m, &flight, &keys, &attached, release_s, settings)
        })
        .collect())
}

/// The baked fall of one node a body carries: the body's poses composed with the node's.
fn member_fall(
    m: &Member,
    flight: &Flight,
    keys: &[usize],
    attached: &[(f64, DVec3, DQuat)],
    release_s: f64,
    settings: &FallSettings,
) -> PetalFall {
    let record = &flight.record;
    let carry = |t: DVec3, r: DQuat| (t + r * m.translation, (r * m.rotation).normalize());
    let (translations, rotations) = record
        .translations
        .iter()
        .zip(&record.rotations)
        .map(|(t, r)| carry(*t, *r))
        .unzip();
    let air_time = flight
        .landed_at
        .unwrap_or(*record.times.last().unwrap_or(&0.0))
        .max(1e-9);
    let end = flight.end.position;
    PetalFall {
        drift: flight.drift,
        node: m.node.clone(),
        petal: m.petal,
        release_s,
        rest_s: Some(flight.rest_s),
        attached: attached
            .iter()
            .map(|(at, t, r)| {
                let (t, r) = carry(*t, *r);
                (*at, t, r)
            })
            .collect(),
        descent_speed: (flight.start.y - end.y).max(0.0) / air_time,
        drift_m: end.x - flight.start.x,
        flutter_hz: oscillation_hz(&record.tilt, settings.sample_interval_s),
        times: record.times.clone(),
        translations,
        rotations,
        keys: keys.to_vec(),
        link: 0,
        held_apart: false,
        flower_rest: Placement {
            name: String::new(),
            translation: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            scale: 1.0,
        },
        reach_m: 0.0,
        vertex_box: None,
    }
}

/// Whether a point lies inside a capsule.
fn capsule_contains(c: &Capsule, p: DVec3) -> bool {
    let axis = c.b - c.a;
    let s = ((p - c.a).dot(axis) / axis.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (p - (c.a + axis * s)).length() < c.radius
}

/// The body frame's keys while attached, before its release (s from the clip's start): held
/// turgid from the start and, if it wilts, drooping over `wilt_s` up to the release.
fn attached_keys(body: &ShedBody, release_s: f64, wilt_s: f64) -> Vec<(f64, DVec3, DQuat)> {
    let (turgid, wilted) = (&body.turgid, &body.placement);
    let mut keys = vec![(0.0, turgid.translation, turgid.rotation)];
    let wilts = wilted.rotation != turgid.rotation || wilted.translation != turgid.translation;
    if wilts && release_s > 0.0 {
        let onset = (release_s - wilt_s).max(0.0);
        if onset > 0.0 {
            keys.push((onset, turgid.translation, turgid.rotation));
        }
        // The flight's first key (at the release) holds the wilted pose.
    }
    keys
}

/// Follows one body from its release until it rests on the ground, or fails.
fn fly(body: &ShedBody, release_s: f64, world: &FallWorld) -> Result<Flight, FallError> {
    let (shell, settings) = (&body.shell, world.settings);
    let flower = &world.sway.placement(body.link, &body.flower, release_s);
    let inertia = Inertia::new(shell, &world.params.aero);
    let mesh_rotation = flower.rotation * body.placement.rotation;
    let mesh_origin = flower.apply(body.placement.translation);
    // It leaves with the flower's motion: the velocity of its centre on the swaying link and
    // the link's spin.
    let rest_centre = body.flower.apply(body.placement.translation)
        + body.flower.rotation * body.placement.rotation * shell.centre_of_mass;
    let (velocity, spin) = world.sway.velocity(body.link, rest_centre, release_s);
    let mut state = BodyState {
        position: mesh_origin + mesh_rotation * shell.centre_of_mass,
        orientation: mesh_rotation,
        velocity,
        angular_velocity: spin + flower.rotation * body.spin,
    };
    let start = state.position;
    let mut record = FlightRecord {
        times: Vec::new(),
        translations: Vec::new(),
        rotations: Vec::new(),
        tilt: vec![(state.orientation * shell.mean_normal).x],
    };
    // The record is in the frame the keys are baked in (the members' parent's).
    record.push(0.0, shell, &body.frame(&world.sway, release_s), &state);
    let dt = world.params.dt;
    let per_sample = (settings.sample_interval_s / dt).round().max(1.0) as usize;
    let per_contact_sample = (settings.contact_sample_interval_s / dt).round().max(1.0) as usize;
    let steps = (settings.flight_cap_s / dt) as usize;
    let drift = world.obstacles.ground_drift;
    let mut watch = RestWatch {
        drift,
        ..RestWatch::default()
    };
    let (mut landed_at, mut last_touching) = (None, Touching::default());
    for n in 1..=steps {
        let t = release_s + n as f64 * dt;
        let (next, touching) = step(
            shell,
            &inertia,
            &state,
            &world.params,
            &world.wind,
            &world.obstacles,
            t,
        );
        state = next;
        last_touching = touching;
        if touching.ground && landed_at.is_none() {
            landed_at = Some(n as f64 * dt);
        }
        let resting = watch.update(t, &state, touching.ground, &settings.rest);
        let every = if watch.on_ground(t, &settings.rest) {
            per_contact_sample
        } else {
            per_sample
        };
        if n % every == 0 || resting {
            record.push(n as f64 * dt, shell, &body.frame(&world.sway, t), &state);
        }
        if n % per_sample == 0 && landed_at.is_none() && !touching.any() {
            record.tilt.push((state.orientation * shell.mean_normal).x);
        }
        if resting {
            return Ok(Flight {
                record,
                drift,
                start,
                end: state,
                landed_at,
                rest_s: t,
            });
        }
    }
    Err(not_at_rest(body, world, &state, last_touching))
}

/// The error of a body still not at rest when the flight cap runs out, in `state`.
fn not_at_rest(
    body: &ShedBody,
    world: &FallWorld,
    state: &BodyState,
    last_touching: Touching,
) -> FallError {
    FallError::NotAtRest {
        node: body
            .members
            .first()
            .map_or_else(String::new, |m| m.node.clone()),
        clip: world.clip.clone(),
        on: match world.ground {
            Ground::Soil => "on the ground",
            Ground::Water => "afloat on the water",
        },
        cap_s: world.settings.flight_cap_s,
        height_m: state.position.y,
        where_: if last_touching.other {
            ", caught on the stem"
        } else {
            ""
        },
    }
}

/// Allowance for rounding when checking interpolated poses against the ground, m.
const GROUND_ROUNDING_M: f64 = 5e-5;

/// Lowest point of the drawn petal at a node pose (flower frame), m above the ground: the
/// lowest contact vertex less the proxy's chord error.
fn lowest_drawn_point(shell: &RigidShell, flower: &Placement, t: DVec3, r: DQuat) -> f64 {
    let (world_rotation, world_origin) = (flower.rotation * r, flower.apply(t));
    let com = world_origin + world_rotation * shell.centre_of_mass;
    // Only heights are needed: the world's up in the body frame.
    com.y + shell.lowest_along(world_rotation.inverse() * DVec3::Y) - shell.chord_error_m
}

/// A box holding the drawn body, node frame (least, greatest corner; m): the drawn petal lies
/// within the chord error of the contact proxy, whose vertices bound it as a convex hull, so
/// the proxy vertices' box widened by the chord error holds it.
fn drawn_box(shell: &RigidShell) -> (DVec3, DVec3) {
    let node_frame = shell.vertices.iter().map(|v| *v + shell.centre_of_mass);
    let (lo, hi) = node_frame.fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(v), hi.max(v)),
    );
    let widen = DVec3::splat(shell.chord_error_m);
    (lo - widen, hi + widen)
}

/// Reduces the record to keys within `tolerance` whose interpolation keeps the drawn petal
/// above the ground, then lifts keys where it still dips.
fn bake_keys(
    record: &mut FlightRecord,
    shell: &RigidShell,
    frame_at: &dyn Fn(f64) -> Placement,
    tolerance: Tolerance,
) -> Vec<usize> {
    same_hemisphere(&mut record.rotations);
    let above_ground = |time: f64, translation: DVec3, rotation: DQuat| {
        let flower = &frame_at(time);
        let com = flower.apply(translation) + flower.rotation * rotation * shell.centre_of_mass;
        // Cheap bound first: a petal whose bounding sphere clears the ground clears it.
        com.y - shell.bounding_radius - shell.chord_error_m >= 0.0
            || lowest_drawn_point(shell, flower, translation, rotation) >= -GROUND_ROUNDING_M
    };
    // The bound holds at every drawn vertex, not only at the node (the petal's base).
    let reach = shell
        .vertices
        .iter()
        .map(|v| (*v + shell.centre_of_mass).length())
        .fold(0.0, f64::max)
        + shell.chord_error_m;
    let vertex_box = drawn_box(shell);
    // How far each sample's drawn petal may move before it could reach below the ground: its
    // bounding sphere's clearance, or (near the ground) its lowest drawn point's, plus the
    // rounding allowance. Poses within it need no check (`reduce_with_clearance`).
    let times = &record.times;
    let clearance: Vec<f64> = (0..times.len())
        .map(|k| {
            let (translation, rotation) = (record.translations[k], record.rotations[k]);
            let flower = &frame_at(times[k]);
            let com = flower.apply(translation) + flower.rotation * rotation * shell.centre_of_mass;
            let sphere = com.y - shell.bounding_radius - shell.chord_error_m;
            let clear = if sphere >= tolerance.translation_m {
                sphere
            } else {
                sphere.max(
                    lowest_drawn_point(shell, flower, translation, rotation) + GROUND_ROUNDING_M,
                )
            };
            // The swaying flower carries the pose on until the next sample: the clearance is
            // what is left after that move.
            let next = &frame_at(times[(k + 1).min(times.len() - 1)]);
            let carried = (next.apply(translation) - flower.apply(translation)).length()
                + next.rotation.angle_between(flower.rotation) * reach;
            clear - carried
        })
        .collect();
    let keys = reduce_with_clearance_at(
        &record.times,
        &record.translations,
        &record.rotations,
        Tolerance {
            vertex_reach_m: reach,
            vertex_box: Some(vertex_box),
            ..tolerance
        },
        &clearance,
        above_ground,
    );
    // The keys' values are fitted: the record holds them at the key samples from here on.
    for (k, t, r) in keys.iter() {
        record.translations[k] = t;
        record.rotations[k] = r;
    }
    lift_clear_of_ground(record, &keys.indices, frame_at, shell);
    keys.indices
}

/// Raises kept keys where the interpolation between two of them still dips below the ground
/// (checked at eighths of each span): by the dip, in world +Y, so the whole span clears it.
/// Raising only lifts neighbouring spans, so one pass suffices.
fn lift_clear_of_ground(
    record: &mut FlightRecord,
    keys: &[usize],
    frame_at: &dyn Fn(f64) -> Placement,
    shell: &RigidShell,
) {
    let (translations, rotations, times) =
        (&mut record.translations, &record.rotations, &record.times);
    for w in keys.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut dip = 0.0f64;
        let mut up_local = DVec3::Y;
        for k in 1..8 {
            let s = k as f64 / 8.0;
            let (t, r) = (
                translations[a].lerp(translations[b], s),
                rotations[a].slerp(rotations[b], s),
            );
            let flower = frame_at(times[a] + (times[b] - times[a]) * s);
            let d = -lowest_drawn_point(shell, &flower, t, r);
            if d > dip {
                dip = d;
                up_local = flower.rotation.inverse() * DVec3::Y;
            }
        }
        if dip > 0.0 {
            // The flower turns a little over a span: a margin of a tenth keeps the lift clear.
            translations[a] += up_local * dip * 1.1;
            translations[b] += up_local * dip * 1.1;
        }
    }
}

/// Frequency of a signal's oscillation about its mean, from its mean crossings, Hz.
pub fn oscillation_hz(signal: &[f64], dt: f64) -> f64 {
    if signal.len() < 3 {
        return 0.0;
    }
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let crossings = signal
        .windows(2)
        .filter(|w| (w[0] - mean) * (w[1] - mean) < 0.0)
        .count();
    crossings as f64 / 2.0 / (dt * (signal.len() - 1) as f64)
}

/// Stillness at the end of every fall clip on soil, s: the last petal has settled and nothing
/// moves (on water the settled petals drift on through it).
pub const END_HOLD_S: f64 = 0.5;

/// Least time every floating petal is seen drifting after the last one settled afloat, s
/// (chosen): the calm's 6 mm/s carries a petal 24 mm, several times the 1 mm key tolerance and
/// plain to see, and a loop of the clip stays short. The bundled lotus's seed head grows for
/// 4 s after the fall, so its clips are no longer for it.
pub const DRIFT_TAIL_S: f64 = 4.0;

/// The clip of one wind: per petal, its bloom weights held, and translation and rotation keys
/// (the attached pose until release, then the reduced simulation, then held to the fall's end,
/// [`END_HOLD_S`] after the last petal settled, or on water carried along its drift to it).
/// `offset_s` shifts every key (for `lifecycle`); `with_weights` adds the held full-bloom
/// weights. [`carry_drift`] carries floating petals on to the end of the finished clip.
pub fn clip(result: &FallResult, name: &str, offset_s: f64, with_weights: bool) -> Clip {
    let end = (offset_s + result.duration() + END_HOLD_S) as f32;
    let mut tracks = Vec::new();
    for petal in &result.petals {
        let (times, translations, rotations) = petal_keys(result, petal, offset_s, end);
        if with_weights && petal.petal {
            tracks.push(Track {
                target: petal.node.clone(),
                times: vec![offset_s as f32],
                values: TrackValues::Weights {
                    per_key: 2,
                    values: vec![0.0, 1.0],
                },
                interpolation: Interpolation::Step,
            });
        }
        tracks.push(Track {
            target: petal.node.clone(),
            times: times.clone(),
            values: TrackValues::Translation(translations),
            interpolation: Interpolation::Linear,
        });
        tracks.push(Track {
            target: petal.node.clone(),
            times,
            values: TrackValues::Rotation(rotations),
            interpolation: Interpolation::Linear,
        });
    }
    tracks.extend(result.sway.tracks(offset_s));
    Clip {
        name: name.to_string(),
        tracks,
    }
}

/// One petal's key times (s from the clip's start), translations and rotations: the attached
/// pose, the reduced simulation, then held at rest (or on water drifted) to `end`
/// ([`held_on_ground`]).
fn petal_keys(
    result: &FallResult,
    petal: &PetalFall,
    offset_s: f64,
    end: f32,
) -> (Vec<f32>, Vec<Vec3>, Vec<Quat>) {
    let mut times = Vec::new();
    let mut translations = Vec::new();
    let mut rotations = Vec::new();
    if petal.release_s > 0.0 || offset_s > 0.0 {
        for (at, t, r) in &attached_in_frame(result, petal) {
            times.push((offset_s + at) as f32);
            translations.push(t.as_vec3());
            rotations.push(r.as_quat().normalize());
        }
    }
    // The last simulated key (fall time, s; pose), from which a settled petal is held.
    let mut settled = None;
    for &k in &petal.keys {
        let t = (offset_s + petal.release_s + petal.times[k]) as f32;
        if times.last().is_some_and(|&last| t <= last) {
            continue;
        }
        times.push(t);
        translations.push(petal.translations[k].as_vec3());
        rotations.push(petal.rotations[k].as_quat().normalize());
        settled = Some((
            petal.release_s + petal.times[k],
            petal.translations[k],
            petal.rotations[k],
        ));
    }
    if times.last().is_some_and(|&last| last < end) {
        let from = settled.unwrap_or((
            *times.last().expect("a key") as f64 - offset_s,
            translations.last().expect("a key").as_dvec3(),
            rotations.last().expect("a key").as_dquat(),
        ));
        // The end in fall time as `clip` reckons it, not read back from the f32 clip time: the
        // same value at any offset, so a floating petal drifts to the same key in `lifecycle`
        // as in its fall clip (and the file stores the keys once).
        let fall_end = result.duration() + END_HOLD_S;
        for (at, t, r) in held_on_ground(result, petal, from, fall_end) {
            times.push((offset_s + at) as f32);
            translations.push(t.as_vec3());
            rotations.push(r.as_quat().normalize());
        }
    }
    (times, translations, rotations)
}

/// Largest error of any drawn vertex of an attached petal held apart from its swaying flower,
/// which it follows by keys, m (relative to the flower as drawn).
pub const FOLLOW_TOLERANCE_M: f64 = 5e-4;

/// A petal's keys while attached, in its node's parent's frame: `attached` as it is under the
/// flower; for a petal held apart ([`PetalFall::held_apart`]) under a swaying flower, its pose
/// on the flower as the file draws the flower (joints as written) sampled every sway step up
/// to the release and reduced to [`FOLLOW_TOLERANCE_M`] at every vertex.
fn attached_in_frame(result: &FallResult, petal: &PetalFall) -> Vec<(f64, DVec3, DQuat)> {
    let sway = &result.sway;
    if !petal.held_apart || !sway.moves(petal.link) {
        return petal.attached.clone();
    }
    let rest = &petal.flower_rest;
    let rest_inv = rest.rotation.inverse();
    // The swaying flower's frame in the rest frame at clip time t.
    let relative = |t: f64| {
        let f = sway.placement(petal.link, rest, t);
        (
            rest_inv * (f.translation - rest.translation),
            rest_inv * f.rotation,
        )
    };
    // The pose on the flower at the release: the flight's first sample, back in the flower.
    let (at_release, turned) = relative(petal.release_s);
    let (first_t, first_r) = (petal.translations[0], petal.rotations[0]);
    let released = (
        turned.inverse() * (first_t - at_release),
        (turned.inverse() * first_r).normalize(),
    );
    let on_flower = |t: f64| -> (DVec3, DQuat) {
        let keys = &petal.attached;
        let b = keys.partition_point(|k| k.0 <= t);
        let (a_at, a_t, a_r) = keys[b.saturating_sub(1)];
        let (b_at, b_t, b_r) =
            keys.get(b)
                .copied()
                .unwrap_or((petal.release_s, released.0, released.1));
        let s = ((t - a_at) / (b_at - a_at).max(1e-12)).clamp(0.0, 1.0);
        (a_t.lerp(b_t, s), a_r.slerp(b_r, s))
    };
    let step = crate::physics::sway::SWAY_STEP_S;
    let mut times: Vec<f64> = (0..)
        .map(|k| k as f64 * step)
        .take_while(|&t| t < petal.release_s)
        .chain(petal.attached.iter().map(|k| k.0))
        .chain(std::iter::once(petal.release_s))
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let (translations, mut rotations): (Vec<DVec3>, Vec<DQuat>) = times
        .iter()
        .map(|&t| {
            let ((ft, fr), (lt, lr)) = (relative(t), on_flower(t));
            (ft + fr * lt, (fr * lr).normalize())
        })
        .unzip();
    same_hemisphere(&mut rotations);
    let tol = Tolerance {
        translation_m: FOLLOW_TOLERANCE_M,
        vertex_reach_m: petal.reach_m,
        vertex_box: petal.vertex_box,
        ..Tolerance::default()
    };
    let keys = super::keyframes::reduce(&times, &translations, &rotations, tol, |_, _| true);
    // The release's own key is the flight's first.
    keys.iter()
        .filter(|&(k, _, _)| times[k] < petal.release_s)
        .map(|(k, t, r)| (times[k], t, r))
        .collect()
}

/// Largest error of any drawn vertex of a petal held at rest under a swaying flower, m: a
/// tenth of the fall's 1 mm. A still petal is one that moves slower than the rest criteria's
/// 1 mm/s ([`RestCriteria::speed`]); the held keys' error may swing a vertex by twice the
/// tolerance between any two instants, so over the 0.2 s a client (or a test) compares it must
/// stay under 0.1 mm to read as still.
pub const HELD_TOLERANCE_M: f64 = 1e-4;

/// The keys that hold a petal at rest on the ground, still in the world (on water, drifting
/// with the surface), from `from_s` to `end_s` (fall time) while the flower it hangs under in
/// the file sways on: its pose at `from_s` carried through the flower's motion, sampled every
/// sway step (a petal metres from a flower that turns by milliradians in tens of milliseconds
/// moves millimetres between coarser samples) and reduced to the fall's tolerance at every
/// vertex. Just the end key when the flower stands still.
fn held_on_ground(
    result: &FallResult,
    petal: &PetalFall,
    (from_s, t, r): (f64, DVec3, DQuat),
    end_s: f64,
) -> Vec<(f64, DVec3, DQuat)> {
    let sway = &result.sway;
    let frame = |time: f64| petal.frame(sway, time);
    let start = frame(from_s);
    if !sway.moves(petal.link) || petal.held_apart {
        let drifted = t + start.rotation.inverse() * petal.drift * (end_s - from_s);
        return vec![(end_s, drifted, r)];
    }
    let tolerance = HELD_TOLERANCE_M;
    // Held the keys' tolerance above where it came to rest, so that no reduced key can put it
    // below the ground.
    let world = (start.apply(t) + DVec3::Y * tolerance, start.rotation * r);
    // On the sway's own grid (its keys lie on it: `SWAY_SAMPLE_S` is a whole number of steps),
    // so that every kink of the flower's interpolated motion is a sample.
    let step = crate::physics::sway::SWAY_STEP_S;
    let first = (from_s / step).floor() as usize + 1;
    let last = (end_s / step).ceil() as usize;
    let times: Vec<f64> = std::iter::once(from_s)
        .chain(
            (first..last)
                .map(|k| k as f64 * step)
                .filter(|&t| t > from_s && t < end_s),
        )
        .chain(std::iter::once(end_s))
        .collect();
    let (translations, mut rotations): (Vec<DVec3>, Vec<DQuat>) = times
        .iter()
        .map(|&time| {
            let f = frame(time);
            let inv = f.rotation.inverse();
            let at = world.0 + petal.drift * (time - from_s);
            (inv * (at - f.translation), (inv * world.1).normalize())
        })
        .unzip();
    same_hemisphere(&mut rotations);
    let tol = Tolerance {
        translation_m: tolerance,
        vertex_reach_m: petal.reach_m,
        ..Tolerance::default()
    };
    let keys = super::keyframes::reduce(&times, &translations, &rotations, tol, |_, _| true);
    keys.iter()
        .skip(1)
        .map(|(k, t, r)| (times[k], t, r))
        .collect()
}

/// Carries every floating petal's drift on to the end of `clip` (a fall clip from [`clip`] with
/// `offset_s`, and whatever else it plays, such as the seed head's growth or the leaves'
/// ageing), and at least [`DRIFT_TAIL_S`] past the last petal's settling: one more key on
/// each drifting petal's translation track, on the line of its drift (in its flower's frame
/// as the sway leaves it at the fall's end, held from then on), and its rotation held (so the
/// two tracks keep sharing their key times in the file); with `through` (s after `offset_s`)
/// a key there first, on the same line. Returns where the drift ends, s after `offset_s`. A
/// clip of soil petals is left as it is.
///
/// `lifecycle` passes through where its wind's fall clip ends the drift: its tracks then begin
/// with the very values of the fall clip's, which the file stores once (`gltf_writer`'s
/// shared animation views read the shorter inside the longer).
pub fn carry_drift(
    clip: &mut Clip,
    result: &FallResult,
    offset_s: f64,
    through: Option<f64>,
) -> f64 {
    let until = (clip.duration() as f64 - offset_s).max(result.duration() + DRIFT_TAIL_S);
    if result.petals.iter().all(|p| p.drift == DVec3::ZERO) {
        return until;
    }
    // Every drifting petal's track ends on its held key at the fall's end ([`clip`]).
    let fall_end = result.duration() + END_HOLD_S;
    let stops: Vec<f64> = through
        .into_iter()
        .chain([until])
        .filter(|&t| t > fall_end)
        .collect();
    for petal in result.petals.iter().filter(|p| p.drift != DVec3::ZERO) {
        let flower = petal.frame(&result.sway, fall_end);
        let drift = flower.rotation.inverse() * petal.drift;
        for track in clip.tracks.iter_mut().filter(|t| t.target == petal.node) {
            let (Some(&(mut last)), base) = (
                track.times.last(),
                match &track.values {
                    TrackValues::Translation(v) => v.last().map(|p| p.as_dvec3()),
                    _ => None,
                },
            ) else {
                continue;
            };
            for &stop in &stops {
                let at = (offset_s + stop) as f32;
                if last >= at {
                    continue;
                }
                match (&mut track.values, base) {
                    (TrackValues::Translation(values), Some(base)) => {
                        values.push((base + drift * (stop - fall_end)).as_vec3())
                    }
                    (TrackValues::Rotation(values), _) => values.push(values[values.len() - 1]),
                    _ => break,
                }
                track.times.push(at);
                last = at;
            }
        }
    }
    until
}

/// Summary figures of one fall, for `build --report`.
#[derive(Clone, Debug, PartialEq)]
pub struct FallReport {
    pub wind: Beaufort,
    /// Mean time from release to rest, s.
    pub release_to_rest_s: f64,
    pub petals_at_rest: usize,
    pub petals: usize,
    pub descent_speed: f64,
    pub drift_m: f64,
    pub flutter_hz: f64,
    pub keys_before: usize,
    pub keys_after: usize,
    pub wall_s: f64,
}

pub fn report(result: &FallResult) -> FallReport {
    let n = result.petals.len().max(1) as f64;
    let mean = |f: &dyn Fn(&PetalFall) -> f64| result.petals.iter().map(f).sum::<f64>() / n;
    FallReport {
        wind: result.wind,
        release_to_rest_s: mean(&|p| {
            p.rest_s
                .map_or(p.times.last().copied().unwrap_or(0.0), |r| r - p.release_s)
        }),
        petals_at_rest: result.petals.iter().filter(|p| p.rest_s.is_some()).count(),
        petals: result.petals.len(),
        descent_speed: mean(&|p| p.descent_speed),
        drift_m: mean(&|p| p.drift_m),
        flutter_hz: mean(&|p| p.flutter_hz),
        keys_before: result.petals.iter().map(|p| p.times.len()).sum(),
        keys_after: result.petals.iter().map(|p| p.keys.len()).sum(),
        wall_s: result.wall_s,
    }
}
