//! Contacts of a falling petal with cheap proxies of what it can hit.
//!
//! - The ground y = 0, raised by a height field of the petals that already landed (cells of
//!   [`HeightField::CELL_M`], block maxima as the broad phase), so later petals come to lie on
//!   earlier ones instead of through them. Error: up to one cell (5 mm) sideways and the landed
//!   petal's cupping within a cell; between cell centres the field is bilinear, so it has no
//!   steps to catch on.
//! - The stem as capsules along its five segments, and the receptacle as a capsule.
//!   The petal's contact vertices (a fixed-resolution proxy, `shell`) keep its contact margin —
//!   half its thickness plus the proxy's chord error — from each obstacle; penetration is
//!   removed by moving the petal out along the contact normal, then inelastic normal impulses
//!   with Coulomb friction act at each contact (two Gauss–Seidel passes; a ground manifold is
//!   reduced to its four corner points). Petals still in the air do not collide with each
//!   other, nor with leaves (issue 11). Only ground contacts count as touching the ground.
//! - A water surface (the lotus's pond) is the same plane y = 0 moving sideways at the drift of
//!   floating matter, [`WATER_LEEWAY`] × the mean wind at 10 m: a petal that lands is pushed
//!   out, stopped and settled by the same contact, but relative to the moving surface, so it
//!   comes to lie as it landed and is carried downwind. Why not the air model alone: below the
//!   roughness length the log profile has no wind, so a floating petal would feel none; the
//!   leeway rule is the measured balance of wind on its top and water on its underside.

use super::body::{BodyState, Inertia};
use super::shell::RigidShell;
use glam::DVec3;

/// A capsule: the segment a–b thickened by `radius`.
#[derive(Clone, Copy, Debug)]
pub struct Capsule {
    pub a: DVec3,
    pub b: DVec3,
    pub radius: f64,
}

/// Friction of a petal on the smooth, waxy stem: low, so that petals slide off it to the
/// ground rather than hang on it.
pub const STEM_FRICTION: f64 = 0.1;

/// Drift of floating matter over the water, as a fraction of the mean wind at 10 m: the "3 %
/// rule". Flotsam of every size, from oil slicks to icebergs, moves at 2–4 % of the wind
/// relative to the water, ≈ √(ρ_air/ρ_water) times the ratio of its drag coefficients in air
/// and water (Wagner, Eisenman, Ceroli & Constantinou 2022, J. Phys. Oceanogr. 52(5),
/// doi:10.1175/JPO-D-20-0275.1; the AMS Glossary of Meteorology, "wind drift": 3 %); leeway is
/// reckoned on the 10 m wind (Breivik, Allen, Maisondieu & Roth 2011, Appl. Ocean Res. 33,
/// 100–109). UNCONFIRMED for a petal: a 0.3 mm tepal is the thin end member for which Wagner et
/// al. find the rule may not hold, and no leeway of a petal was found; the pond's own
/// wind-driven surface current is left out (still water).
pub const WATER_LEEWAY: f64 = 0.03;

/// Heights of what has landed, over a square grid centred on the origin, with the highest
/// height per block of cells as a broad phase.
#[derive(Clone, Debug)]
pub struct HeightField {
    half_cells: i64,
    /// Cell heights by block: `block_cells[b]` indexes the block's `BLOCK`² heights (row-major
    /// within it) in `cells`, or is `EMPTY` for a block nothing has landed on (all zero). A
    /// fall fills a few blocks of the 4 m field; clearing all of it (5 MB) cost more than the
    /// lookups.
    block_cells: Vec<u32>,
    cells: Vec<[f64; (Self::BLOCK * Self::BLOCK) as usize]>,
    /// Highest height per block of `BLOCK` × `BLOCK` cells.
    block_max: Vec<f64>,
    /// Highest cell, m.
    pub max_height: f64,
}

impl Default for HeightField {
    fn default() -> Self {
        HeightField::new(2.0)
    }
}

impl HeightField {
    /// Cell size, m.
    pub const CELL_M: f64 = 0.005;
    /// Cells per block side of the broad phase (8 cm blocks; a power of two).
    const BLOCK: i64 = 16;
    /// A block with no cells stored.
    const EMPTY: u32 = u32::MAX;

    /// A flat field covering |x|, |z| ≤ half_extent (m); outside it the ground is flat.
    pub fn new(half_extent: f64) -> HeightField {
        let half_cells =
            (half_extent / Self::CELL_M / Self::BLOCK as f64).ceil() as i64 * Self::BLOCK;
        let n = (2 * half_cells) as usize;
        let blocks = n / Self::BLOCK as usize;
        HeightField {
            half_cells,
            block_cells: vec![Self::EMPTY; blocks * blocks],
            cells: Vec::new(),
            block_max: vec![0.0; blocks * blocks],
            max_height: 0.0,
        }
    }

    fn side(&self) -> i64 {
        2 * self.half_cells
    }

    fn cell(&self, i: i64, k: i64) -> f64 {
        let n = self.side();
        if i >= 0 && k >= 0 && i < n && k < n {
            let (b, c) = self.block_and_cell(i, k);
            match self.block_cells[b] {
                Self::EMPTY => 0.0,
                slot => self.cells[slot as usize][c],
            }
        } else {
            0.0
        }
    }

    /// The block of cell (i, k) and the cell's index within it.
    fn block_and_cell(&self, i: i64, k: i64) -> (usize, usize) {
        let blocks = self.side() / Self::BLOCK;
        (
            ((i / Self::BLOCK) * blocks + k / Self::BLOCK) as usize,
            ((i % Self::BLOCK) * Self::BLOCK + k % Self::BLOCK) as usize,
        )
    }

    /// Ground height at (x, z), m (≥ 0): bilinear between cell centres, so a petal slides
    /// over the edge of one below instead of catching on a step.
    pub fn height(&self, x: f64, z: f64) -> f64 {
        let (fx, fz) = (x / Self::CELL_M - 0.5, z / Self::CELL_M - 0.5);
        let (x0, z0) = (floor(fx), floor(fz));
        let (sx, sz) = (fx - x0 as f64, fz - z0 as f64);
        let (i, k) = (x0 + self.half_cells, z0 + self.half_cells);
        // The four cells, from one block when they share it (15 of 16 rows and columns).
        let (last, edge) = (self.side() - 1, Self::BLOCK - 1);
        let [c00, c10, c01, c11] =
            if i >= 0 && k >= 0 && i < last && k < last && i & edge != edge && k & edge != edge {
                // Both indices are non-negative here: the block and cell by shifts and masks
                // (BLOCK is a power of two), the same numbers as `block_and_cell`.
                let (i, k) = (i as usize, k as usize);
                let (shift, mask) = (Self::BLOCK.trailing_zeros(), edge as usize);
                let blocks = (self.side() / Self::BLOCK) as usize;
                let b = (i >> shift) * blocks + (k >> shift);
                let c = ((i & mask) << shift) + (k & mask);
                match self.block_cells[b] {
                    Self::EMPTY => return 0.0,
                    slot => {
                        let cells = &self.cells[slot as usize];
                        let row = Self::BLOCK as usize;
                        [cells[c], cells[c + row], cells[c + 1], cells[c + row + 1]]
                    }
                }
            } else {
                [
                    self.cell(i, k),
                    self.cell(i + 1, k),
                    self.cell(i, k + 1),
                    self.cell(i + 1, k + 1),
                ]
            };
        let near = c00 + (c10 - c00) * sx;
        let far = c01 + (c11 - c01) * sx;
        near + (far - near) * sz
    }

    /// The highest the field rises within `radius` of (x, z), m: a bound from the blocks.
    pub fn max_near(&self, x: f64, z: f64, radius: f64) -> f64 {
        if self.max_height <= 0.0 {
            return 0.0;
        }
        let blocks = self.side() / Self::BLOCK;
        let block_of =
            |c: f64| ((c / Self::CELL_M).floor() as i64 + self.half_cells).div_euclid(Self::BLOCK);
        let (i0, i1) = (
            block_of(x - radius).max(0),
            block_of(x + radius).min(blocks - 1),
        );
        let (k0, k1) = (
            block_of(z - radius).max(0),
            block_of(z + radius).min(blocks - 1),
        );
        let mut highest = 0.0f64;
        for i in i0..=i1 {
            for k in k0..=k1 {
                highest = highest.max(self.block_max[(i * blocks + k) as usize]);
            }
        }
        highest
    }

    /// Raises the field to include these points (a landed petal's top surface).
    pub fn add_points(&mut self, points: impl IntoIterator<Item = DVec3>) {
        let n = self.side();
        let blocks = n / Self::BLOCK;
        for p in points {
            let i = (p.x / Self::CELL_M).floor() as i64 + self.half_cells;
            let k = (p.z / Self::CELL_M).floor() as i64 + self.half_cells;
            if i >= 0 && k >= 0 && i < n && k < n {
                let (b, c) = self.block_and_cell(i, k);
                if self.block_cells[b] == Self::EMPTY {
                    self.block_cells[b] = self.cells.len() as u32;
                    self.cells.push([0.0; (Self::BLOCK * Self::BLOCK) as usize]);
                }
                let cell = &mut self.cells[self.block_cells[b] as usize][c];
                *cell = cell.max(p.y);
                let block =
                    &mut self.block_max[((i / Self::BLOCK) * blocks + k / Self::BLOCK) as usize];
                // The bilinear field carries a cell's height up to a cell beyond it: callers
                // of `max_near` widen their radius by a cell.
                *block = block.max(p.y);
                self.max_height = self.max_height.max(p.y);
            }
        }
    }
}

// `height` finds blocks and cells by shifts and masks.
const _: () = assert!(HeightField::BLOCK.count_ones() == 1);

/// ⌊x⌋ as an integer, for |x| < 2⁶³: the same as `x.floor()` without its library call (no
/// SSE4.1 rounding on the baseline x86-64 target).
#[inline]
fn floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// What a petal can collide with.
#[derive(Clone, Debug, Default)]
pub struct Obstacles {
    pub ground: HeightField,
    /// Use the ground at all (tests of free flight turn it off).
    pub has_ground: bool,
    /// Horizontal velocity of the ground's surface, m/s: zero for soil, the drift of floating
    /// matter for water. Ground contacts stop and settle a petal relative to it.
    pub ground_drift: DVec3,
    pub capsules: Vec<Capsule>,
}

/// Which obstacles a petal touched in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Touching {
    pub ground: bool,
    pub other: bool,
}

impl Touching {
    pub fn any(self) -> bool {
        self.ground || self.other
    }
}

/// Below these speeds (relative to the ground's surface) a petal touching the ground settles:
/// its velocities decay by [`SETTLE_DECAY`] per millisecond. A wet, limp petal conforms to the
/// ground and sticks (on water: is held in the surface); rigid contacts alone would leave it
/// creeping by solver jitter (~1 mm/s) for ever.
pub const SETTLE_SPEED: f64 = 0.1;
/// Angular speed below which a grounded petal settles, rad/s.
pub const SETTLE_SPIN: f64 = 5.0;
/// Velocity kept per millisecond while settling.
pub const SETTLE_DECAY: f64 = 0.97;

#[derive(Clone, Copy)]
struct Contact {
    point: DVec3,
    normal: DVec3,
    friction: f64,
    /// Velocity of the surface touched, m/s (the water's drift; zero for soil and stem).
    surface: DVec3,
}

/// Gauss–Seidel passes over the contacts per step.
const CONTACT_PASSES: usize = 2;

/// Pushes the petal out of every obstacle and applies contact impulses; says what it touches.
/// Every contact vertex keeps `shell.contact_margin` (half the petal's thickness and the
/// proxy's chord error) from what it touches. `friction` is the ground's and the landed
/// petals'; the stem's is [`STEM_FRICTION`].
pub fn resolve_contacts(
    shell: &RigidShell,
    inertia: &Inertia,
    state: &mut BodyState,
    obstacles: &Obstacles,
    friction: f64,
    dt: f64,
) -> Touching {
    let mut contacts = Vec::new();
    let stem = push_out_of_capsules(shell, state, &obstacles.capsules, &mut contacts);
    // Ground last: the deepest vertex sets the lift, so no vertex stays below the surface
    // whatever the stem's push did.
    let ground = obstacles.has_ground
        && push_out_of_ground(shell, state, obstacles, friction, &mut contacts);
    let touching = Touching {
        ground,
        other: stem,
    };
    if contacts.is_empty() {
        return touching;
    }
    apply_impulses(inertia, state, &contacts);
    let relative = state.velocity - obstacles.ground_drift;
    if ground && relative.length() < SETTLE_SPEED && state.angular_velocity.length() < SETTLE_SPIN {
        let keep = SETTLE_DECAY.powf(dt / 1e-3);
        state.velocity = relative * keep + obstacles.ground_drift;
        state.angular_velocity *= keep;
    }
    touching
}

/// Slack of the vertex clusters' broad phase against a capsule, m: rounding of the distances
/// is ~1e-16 m on a plant a metre across.
const CLUSTER_SLACK_M: f64 = 1e-9;

/// Moves the petal out of each capsule it pokes into (by the deepest vertex along each contact
/// normal) and records the contacts; true if any.
fn push_out_of_capsules(
    shell: &RigidShell,
    state: &mut BodyState,
    capsules: &[Capsule],
    contacts: &mut Vec<Contact>,
) -> bool {
    let reach = shell.bounding_radius + shell.contact_margin;
    let mut any = false;
    for capsule in capsules {
        let radius = capsule.radius + shell.contact_margin;
        if (state.position - closest_on_segment(capsule.a, capsule.b, state.position)).length()
            > radius + reach
        {
            continue;
        }
        let mut push = DVec3::ZERO;
        let first = contacts.len();
        let rotation = glam::DMat3::from_quat(state.orientation);
        // Runs of vertices whose sphere clears the capsule hold no contact (the slack is far
        // above the rounding of these distances, so no vertex that touches is skipped).
        let near = |c: &&super::shell::VertexCluster| {
            let centre = state.position + rotation * c.centre;
            (centre - closest_on_segment(capsule.a, capsule.b, centre)).length()
                <= radius + c.radius + CLUSTER_SLACK_M
        };
        let nearby = shell.clusters().iter().filter(near);
        for v in nearby.flat_map(|c| &shell.vertices[c.range.clone()]) {
            let p = state.position + rotation * *v;
            let d = p - closest_on_segment(capsule.a, capsule.b, p);
            let dist = d.length();
            if dist < radius && dist > 1e-12 {
                let normal = d / dist;
                let depth = radius - dist;
                if depth > push.dot(normal) {
                    push += normal * (depth - push.dot(normal));
                }
                contacts.push(Contact {
                    point: p,
                    normal,
                    friction: STEM_FRICTION,
                    surface: DVec3::ZERO,
                });
            }
        }
        state.position += push;
        for c in &mut contacts[first..] {
            c.point += push;
        }
        any |= contacts.len() > first;
    }
    any
}

/// Lifts the petal so that no vertex is within the margin of the ground (or the landed
/// petals' field) and records the contacts; true if any.
fn push_out_of_ground(
    shell: &RigidShell,
    state: &mut BodyState,
    obstacles: &Obstacles,
    friction: f64,
    contacts: &mut Vec<Contact>,
) -> bool {
    let ground = &obstacles.ground;
    let margin = shell.contact_margin;
    let reach = shell.bounding_radius + margin;
    // One cell more than the reach: the bilinear field carries a cell's height half a cell on.
    let below = ground.max_near(
        state.position.x,
        state.position.z,
        reach + HeightField::CELL_M,
    );
    if state.position.y - reach > below {
        return false;
    }
    // Where nothing has landed the ground is the plane y = 0: no field to look up, and the
    // lowest vertex says exactly whether any touches.
    let bare = below <= 0.0;
    let up_body = state.orientation.inverse() * DVec3::Y;
    if bare && state.position.y + shell.lowest_along(up_body) >= margin {
        return false;
    }
    let first = contacts.len();
    let mut deepest = 0.0f64;
    let rotation = glam::DMat3::from_quat(state.orientation);
    // Narrow phase in two passes per vertex: its height alone first (a third of the rotation,
    // from the coordinate columns, summed in the order `DMat3 * DVec3` sums it, so it is the
    // same number), and the whole point and the field's height under it only for a vertex
    // low enough to touch (below the field's bound `below` plus the margin).
    let (row, reach_up) = (
        DVec3::new(rotation.x_axis.y, rotation.y_axis.y, rotation.z_axis.y),
        below + margin,
    );
    for (k, v) in shell.vertices.iter().enumerate() {
        let y = state.position.y + shell.column_projection(k, row);
        if y >= reach_up {
            continue;
        }
        let p = state.position + rotation * *v;
        let floor = if bare { 0.0 } else { ground.height(p.x, p.z) };
        let depth = floor + margin - p.y;
        if depth > 0.0 {
            deepest = deepest.max(depth);
            contacts.push(Contact {
                point: p,
                normal: DVec3::Y,
                friction,
                surface: obstacles.ground_drift,
            });
        }
    }
    state.position.y += deepest;
    for c in contacts.iter_mut() {
        c.point.y += deepest;
    }
    let touched = contacts.len() > first;
    reduce_manifold(contacts, first);
    touched
}

/// Most contacts kept per ground manifold.
const MANIFOLD_POINTS: usize = 4;

/// Keeps at most [`MANIFOLD_POINTS`] of the ground contacts from `first` on (they share the
/// normal +Y): the lowest, the one farthest from it, the one farthest from the line through
/// those two, and the farthest on the line's other side — the corners of the contact patch, as
/// rigid-body engines reduce a manifold (Bullet, Box2D). A petal lying flat touches at dozens
/// of vertices; impulses at all of them cost most of the step and hold it no better.
fn reduce_manifold(contacts: &mut Vec<Contact>, first: usize) {
    if contacts.len() - first <= MANIFOLD_POINTS {
        return;
    }
    let points = &contacts[first..];
    let flat = |p: DVec3| DVec3::new(p.x, 0.0, p.z);
    let lowest = last_max(points.iter().map(|c| -c.point.y));
    let a = flat(points[lowest].point);
    let second = last_max(points.iter().map(|c| (flat(c.point) - a).length_squared()));
    let b = flat(points[second].point);
    let side = |p: DVec3| (b - a).cross(flat(p) - a).y;
    let third = last_max(points.iter().map(|c| side(c.point)));
    let fourth = last_max(points.iter().map(|c| -side(c.point)));
    let mut keep = [lowest, second, third, fourth];
    keep.sort_unstable();
    // Move the kept contacts, in index order and without repeats, to the front of the slice
    // (each kept index is at or after its new place, so nothing kept is overwritten first).
    let mut kept = 0;
    for (n, &k) in keep.iter().enumerate() {
        if n > 0 && k == keep[n - 1] {
            continue;
        }
        contacts[first + kept] = contacts[first + k];
        kept += 1;
    }
    contacts.truncate(first + kept);
}

/// The index of the greatest score (by `total_cmp`; the last of equal ones, as
/// `Iterator::max_by` picks), each score computed once; 0 for none.
fn last_max(scores: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (k, score) in scores.enumerate() {
        if k == 0 || score.total_cmp(&best.1).is_ge() {
            best = (k, score);
        }
    }
    best.0
}

/// Inelastic normal impulses with Coulomb friction at each contact, on the petal itself (its
/// plain inertia: the entrained air does not push back in a contact).
fn apply_impulses(inertia: &Inertia, state: &mut BodyState, contacts: &[Contact]) {
    let inv_i = {
        let rot = glam::DMat3::from_quat(state.orientation);
        rot * inertia.inv_body_inertia * rot.transpose()
    };
    let inv_m = 1.0 / inertia.mass;
    for _pass in 0..CONTACT_PASSES {
        for c in contacts {
            let r = c.point - state.position;
            let vp = state.velocity + state.angular_velocity.cross(r) - c.surface;
            let vn = vp.dot(c.normal);
            if vn >= 0.0 {
                continue;
            }
            let k_n = inv_m + c.normal.dot((inv_i * r.cross(c.normal)).cross(r));
            let jn = -vn / k_n;
            apply(state, inv_m, &inv_i, r, c.normal * jn);
            let vp = state.velocity + state.angular_velocity.cross(r) - c.surface;
            let vt = vp - c.normal * vp.dot(c.normal);
            let speed = vt.length();
            if speed > 1e-12 {
                let t = vt / speed;
                let k_t = inv_m + t.dot((inv_i * r.cross(t)).cross(r));
                let jt = (speed / k_t).min(c.friction * jn);
                apply(state, inv_m, &inv_i, r, -t * jt);
            }
        }
    }
}

fn apply(state: &mut BodyState, inv_m: f64, inv_i: &glam::DMat3, r: DVec3, impulse: DVec3) {
    state.velocity += impulse * inv_m;
    state.angular_velocity += *inv_i * r.cross(impulse);
}

fn closest_on_segment(a: DVec3, b: DVec3, p: DVec3) -> DVec3 {
    let ab = b - a;
    let s = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    a + ab * s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::shell::tests::plate;
    use crate::physics::AeroModel;

    #[test]
    fn touching_the_stem_near_the_ground_is_not_touching_the_ground() {
        let shell = RigidShell::new(&plate(0.04, 0.02, 4), 0.1);
        let inertia = Inertia::new(&shell, &AeroModel::default());
        // The horizontal plate lies 15 mm up against a vertical stem 2 mm from its centre of
        // mass: within its bounding radius of the ground, but clear of it.
        let mut state = BodyState {
            position: DVec3::new(0.0, 0.015, 0.0),
            orientation: glam::DQuat::IDENTITY,
            velocity: DVec3::new(0.0, -0.1, 0.0),
            angular_velocity: DVec3::ZERO,
        };
        let obstacles = Obstacles {
            ground: HeightField::default(),
            has_ground: true,
            ground_drift: DVec3::ZERO,
            capsules: vec![Capsule {
                a: DVec3::new(0.002, 0.0, 0.0),
                b: DVec3::new(0.002, 0.5, 0.0),
                radius: 0.004,
            }],
        };
        let touching = resolve_contacts(&shell, &inertia, &mut state, &obstacles, 0.6, 1e-3);
        assert_eq!(
            touching,
            Touching {
                ground: false,
                other: true
            }
        );
    }
}
