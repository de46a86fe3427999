//! The fall clips (paper §3.2): after full bloom the petals detach, outer whorl first, and fall
//! as rigid bodies in one of three winds; the simulation is baked into each petal node's
//! translation and rotation, reduced to the keys LINEAR interpolation needs within
//! [`Tolerance`] (1 mm at every vertex, and 1°, by default).
//!
//! Each petal is its full-bloom shape frozen at release (a rigid shell with fixed-resolution
//! aerodynamic and contact proxies, `physics::shell`), released from its pose on the flower at
//! rest (so its motion is continuous with the still flower). Petals are simulated one after
//! another in release order; those that landed raise the ground for the next (see
//! `physics::contact`). The wind's gust history is shared by all petals of one clip. A petal
//! not at rest on the ground within [`FallSettings::flight_cap_s`] is an error, never a petal
//! frozen in the air.

use super::keyframes::{reduce, same_hemisphere, Tolerance};
use super::{Clip, Interpolation, Track, TrackValues};
use crate::geometry::plant::{Placement, PlantGeometry};
use crate::physics::contact::{Capsule, HeightField, Obstacles};
use crate::physics::shell::ProxyResolutions;
use crate::physics::step::{step, StepParams};
use crate::physics::{aero, AeroModel, Beaufort, BodyState, Inertia, RigidShell, Wind};
use crate::species::{AeroChoice, SpeciesTable};
use glam::{DQuat, DVec3};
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
    #[error(
        "{node} in {clip} did not come to rest on the ground within {cap_s} s of its release: \
         it was {height_m:.2} m up{where_}"
    )]
    NotAtRest {
        node: String,
        clip: String,
        cap_s: f64,
        height_m: f64,
        /// ", caught on the stem" or "".
        where_: &'static str,
    },
}

/// One petal's baked fall, in the flower's frame (the node's parent).
#[derive(Clone, Debug)]
pub struct PetalFall {
    pub node: String,
    pub release_s: f64,
    /// When it came to rest, s from the clip's start.
    pub rest_s: Option<f64>,
    /// Samples every `sample_interval_s` from release, node translation and rotation.
    pub times: Vec<f64>,
    pub translations: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    /// Indices of `times` kept as keys.
    pub keys: Vec<usize>,
    /// Height lost in the air divided by the time in the air, m/s.
    pub descent_speed: f64,
    /// Displacement of the centre of mass along the wind (+X), m.
    pub drift_m: f64,
    /// Oscillation frequency of the petal's tilt in free flight (before landing, not touching
    /// the stem), Hz.
    pub flutter_hz: f64,
}

/// All petals in one wind.
#[derive(Clone, Debug)]
pub struct FallResult {
    pub wind: Beaufort,
    pub petals: Vec<PetalFall>,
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

/// Capsules around the stem's segments, the branches and pedicels, and every receptacle.
fn obstacles(table: &SpeciesTable, plant: &PlantGeometry) -> Obstacles {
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
    for side in plant
        .axes
        .iter()
        .filter(|a| !a.placement.name.starts_with("petiole"))
    {
        let shape = &plant.axis_shapes[side.shape].shape;
        capsules.extend(chain(&shape.path, &|p| side.placement.apply(p)));
    }
    let r = table.flower.receptacle_radius_m;
    for flower in &plant.flowers {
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
    Obstacles {
        ground: HeightField::default(),
        has_ground: true,
        capsules,
    }
}

/// What every petal of one fall shares.
struct FallWorld<'a> {
    params: StepParams,
    wind: Wind,
    obstacles: Obstacles,
    settings: &'a FallSettings,
    clip: String,
}

/// One petal to release: its rigid shell, where it sits on its flower (named for that flower),
/// the flower's frame, and when it lets go.
struct Release<'a> {
    shell: &'a RigidShell,
    placement: Placement,
    flower: &'a Placement,
    release_s: f64,
}

/// Every open flower's petals as (release time, flower, whorl, petal), in release order: each
/// flower's releases shifted by its offset, so a raceme sheds from the bottom up.
pub fn release_order(table: &SpeciesTable) -> Vec<(f64, usize, usize, usize)> {
    let mut order = Vec::new();
    for (f, plan) in table.flower_plans().iter().enumerate() {
        if !plan.opens {
            continue;
        }
        for (w, whorl) in flower_release_times(table, f).iter().enumerate() {
            order.extend(
                whorl
                    .iter()
                    .enumerate()
                    .map(|(i, &t)| (t + plan.offset_s, f, w, i)),
            );
        }
    }
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    order
}

/// Simulates every petal's fall in one wind.
pub fn simulate(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    wind_kind: Beaufort,
    settings: &FallSettings,
) -> Result<FallResult, FallError> {
    let started = Instant::now();
    let order = release_order(table);
    let mut params = settings.step;
    params.aero = aero_model(table);
    let last_release = order.iter().map(|r| r.0).fold(0.0, f64::max);
    let mut world = FallWorld {
        params,
        wind: Wind::new(
            wind_kind,
            table.seed ^ 0x3173,
            last_release + settings.flight_cap_s + 1.0,
        ),
        obstacles: obstacles(table, plant),
        settings,
        clip: clip_name(wind_kind),
    };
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
    let mut petals = Vec::new();
    for (release_s, f, w, i) in order {
        let (whorl, head) = (&plant.whorls[w], &plant.flowers[f]);
        let mut placement = whorl.set.placements[i].clone();
        placement.name = head.part_name(&placement.name);
        let release = Release {
            shell: &shells[w],
            placement,
            flower: &head.frame,
            release_s,
        };
        petals.push(fall_one(&release, &mut world)?);
    }
    petals.sort_by(|a, b| a.node.cmp(&b.node));
    Ok(FallResult {
        wind: wind_kind,
        petals,
        wall_s: started.elapsed().as_secs_f64(),
    })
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

/// Watches a petal's contacts and says when it is at rest on the ground.
#[derive(Default)]
struct RestWatch {
    /// Start of the current judging window and the state then.
    window: Option<(f64, BodyState)>,
    touching_since: Option<f64>,
    last_ground_touch: Option<f64>,
}

impl RestWatch {
    /// Whether the ground was touched within the contact gap (so the petal is on it).
    fn on_ground(&self, t: f64, rest: &RestCriteria) -> bool {
        self.last_ground_touch
            .is_some_and(|last| t - last < rest.contact_gap_s)
    }

    /// Updates with the state after the step ending at `t`; true once at rest. Only the ground
    /// holds a petal at rest: one caught on the stem slides off it.
    fn update(&mut self, t: f64, state: &BodyState, ground: bool, rest: &RestCriteria) -> bool {
        if ground {
            self.last_ground_touch = Some(t);
        }
        if !self.on_ground(t, rest) {
            self.window = None;
            self.touching_since = None;
            return false;
        }
        let touch_start = *self.touching_since.get_or_insert(t);
        let (t0, s0) = *self.window.get_or_insert((t, *state));
        if t - t0 < rest.hold_s {
            return false;
        }
        let moved = (state.position - s0.position).length() / (t - t0);
        let turned = state.orientation.angle_between(s0.orientation) / (t - t0);
        let lain = t - touch_start;
        let allowance = rest
            .creep_allowance
            .iter()
            .filter(|(after, _)| lain > *after)
            .map(|(_, factor)| *factor)
            .fold(1.0, f64::max);
        self.window = Some((t, *state));
        moved < allowance * rest.speed && turned < allowance * rest.spin
    }
}

fn fall_one(petal: &Release, world: &mut FallWorld) -> Result<PetalFall, FallError> {
    let (shell, settings, flower) = (petal.shell, world.settings, petal.flower);
    let inertia = Inertia::new(shell, &world.params.aero);
    let mesh_rotation = flower.rotation * petal.placement.rotation;
    let mesh_origin = flower.apply(petal.placement.translation);
    let mut state = BodyState {
        position: mesh_origin + mesh_rotation * shell.centre_of_mass,
        orientation: mesh_rotation,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
    };
    let start = state.position;
    let mut record = FlightRecord {
        times: Vec::new(),
        translations: Vec::new(),
        rotations: Vec::new(),
        tilt: vec![(state.orientation * shell.mean_normal).x],
    };
    record.push(0.0, shell, flower, &state);

    let dt = world.params.dt;
    let per_sample = (settings.sample_interval_s / dt).round().max(1.0) as usize;
    let per_contact_sample = (settings.contact_sample_interval_s / dt).round().max(1.0) as usize;
    let steps = (settings.flight_cap_s / dt) as usize;
    let mut watch = RestWatch::default();
    let (mut rest_s, mut landed_at, mut last_touching) = (None, None, Default::default());
    for n in 1..=steps {
        let t = petal.release_s + n as f64 * dt;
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
            record.push(n as f64 * dt, shell, flower, &state);
        }
        if n % per_sample == 0 && landed_at.is_none() && !touching.any() {
            record.tilt.push((state.orientation * shell.mean_normal).x);
        }
        if resting {
            rest_s = Some(t);
            break;
        }
    }
    if rest_s.is_none() {
        return Err(FallError::NotAtRest {
            node: petal.placement.name.clone(),
            clip: world.clip.clone(),
            cap_s: settings.flight_cap_s,
            height_m: state.position.y,
            where_: if last_touching.other {
                ", caught on the stem"
            } else {
                ""
            },
        });
    }
    // A petal at rest on the ground joins the ground the next ones land on: its top surface,
    // half a thickness (and the proxy's chord error) above its contact vertices.
    let margin = shell.contact_margin;
    world.obstacles.ground.add_points(
        shell
            .vertices
            .iter()
            .map(|v| state.position + state.orientation * *v + DVec3::Y * margin),
    );
    let keys = bake_keys(&mut record, shell, flower, settings.tolerance);
    let air_time = landed_at
        .unwrap_or(*record.times.last().unwrap_or(&0.0))
        .max(1e-9);
    Ok(PetalFall {
        node: petal.placement.name.clone(),
        release_s: petal.release_s,
        rest_s,
        descent_speed: (start.y - state.position.y).max(0.0) / air_time,
        drift_m: state.position.x - start.x,
        flutter_hz: oscillation_hz(&record.tilt, settings.sample_interval_s),
        times: record.times,
        translations: record.translations,
        rotations: record.rotations,
        keys,
    })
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

/// Reduces the record to keys within `tolerance` whose interpolation keeps the drawn petal
/// above the ground, then lifts keys where it still dips.
fn bake_keys(
    record: &mut FlightRecord,
    shell: &RigidShell,
    flower: &Placement,
    tolerance: Tolerance,
) -> Vec<usize> {
    same_hemisphere(&mut record.rotations);
    let above_ground = |translation: DVec3, rotation: DQuat| {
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
    let keys = reduce(
        &record.times,
        &record.translations,
        &record.rotations,
        Tolerance {
            vertex_reach_m: reach,
            ..tolerance
        },
        above_ground,
    );
    lift_clear_of_ground(
        &mut record.translations,
        &record.rotations,
        &keys,
        flower,
        shell,
    );
    keys
}

/// Raises kept keys where the interpolation between two of them still dips below the ground
/// (checked at eighths of each span): by the dip, in world +Y, so the whole span clears it.
/// Raising only lifts neighbouring spans, so one pass suffices.
fn lift_clear_of_ground(
    translations: &mut [DVec3],
    rotations: &[DQuat],
    keys: &[usize],
    flower: &Placement,
    shell: &RigidShell,
) {
    let up_local = flower.rotation.inverse() * DVec3::Y;
    for w in keys.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mut dip = 0.0f64;
        for k in 1..8 {
            let s = k as f64 / 8.0;
            let (t, r) = (
                translations[a].lerp(translations[b], s),
                rotations[a].slerp(rotations[b], s),
            );
            dip = dip.max(-lowest_drawn_point(shell, flower, t, r));
        }
        if dip > 0.0 {
            translations[a] += up_local * dip;
            translations[b] += up_local * dip;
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

/// Stillness at the end of every fall clip, s: the last petal has settled and nothing moves.
pub const END_HOLD_S: f64 = 0.5;

/// The clip of one wind: per petal, its bloom weights held, and translation and rotation keys
/// (the attached pose until release, then the reduced simulation, then held to the clip's end,
/// [`END_HOLD_S`] after the last petal settled). `offset_s` shifts every key (for
/// `lifecycle`); `with_weights` adds the held full-bloom weights.
pub fn clip(result: &FallResult, name: &str, offset_s: f64, with_weights: bool) -> Clip {
    let end = (offset_s + result.duration() + END_HOLD_S) as f32;
    let mut tracks = Vec::new();
    for petal in &result.petals {
        let mut times = Vec::new();
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        if petal.release_s > 0.0 || offset_s > 0.0 {
            times.push(offset_s as f32);
            translations.push(petal.translations[0].as_vec3());
            rotations.push(petal.rotations[0].as_quat());
        }
        for &k in &petal.keys {
            let t = (offset_s + petal.release_s + petal.times[k]) as f32;
            if times.last().is_some_and(|&last| t <= last) {
                continue;
            }
            times.push(t);
            translations.push(petal.translations[k].as_vec3());
            rotations.push(petal.rotations[k].as_quat().normalize());
        }
        if times.last().is_some_and(|&last| last < end) {
            times.push(end);
            translations.push(*translations.last().expect("a key"));
            rotations.push(*rotations.last().expect("a key"));
        }
        if with_weights {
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
    Clip {
        name: name.to_string(),
        tracks,
    }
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
