//! What a fluttering leaf can strike (issue 12's defect, issue 11 item 3): the petals and organs
//! still on a flower, as point proxies riding on the flower as the file draws it
//! ([`Sway::transform`]), each part an obstacle until it leaves the flower. The leaf's flutter
//! (`physics::flutter`) keeps its own proxy points out of them.
//!
//! Why points: a leaf and a petal are thin sheets whose drawn triangles cross only where a point
//! of one lies within the other's; both are thinned to points [`PROXY_SPACING_M`] apart, and
//! each set's coverage c (the farthest any point of its drawn triangles lies from its nearest
//! proxy point, measured on the mesh) bounds the rest: two drawn triangles that cross share a
//! point within c_leaf of a leaf point and within c_part of a part point, so keeping every pair
//! of proxy points c_leaf + c_part apart keeps the meshes apart.
//!
//! Which parts: every petal and organ of every flower, the receptacle with them, in the
//! fall clips' shape (full bloom; an unopened bud's shape for a bud), each an obstacle until
//! its release (a part the fall does not shed, forever). A wilting petal stops being one when it
//! starts to droop (its droop is not followed). Pairs already within their distance in the
//! drawn rest pose (none in the bundled plants) are left out: the drawing put them there.

use super::fall::PetalFall;
use super::sway::Rigid;
use crate::geometry::intersect::blend;
use crate::geometry::plant::PlantGeometry;
use crate::physics::flutter::Touch;
use crate::species::{Shedding, SpeciesTable};
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::sync::Mutex;

/// Spacing of the proxy points a leaf and a flower part are thinned to, m: fine enough that a
/// leaf stops within about twice this of a petal (c_leaf + c_part), coarse enough that a leaf
/// pressed on a flower costs little per step (a few hundred point pairs).
pub const PROXY_SPACING_M: f64 = 0.004;
/// How much farther than its reach a leaf's flower parts are looked for at rest, m: a
/// prefilter only (the step-by-step test of [`LeafObstacles::touches`] is exact), more than a
/// flower and a leaf of one bundled plant move apart or together in the strong breeze (the
/// tops of the bundled stems sway by at most a few centimetres, README "Stem sway").
/// UNCONFIRMED as a bound for any table: a taller, softer plant may need more.
pub const NEAR_SLACK_M: f64 = 0.1;
/// Allowance for rounding where a sphere about proxy points rules them out, m: far above the
/// few ulps by which the distances worked out may differ from the true ones, so a point left
/// out is one the exact test would have found clear.
const PRUNING_ROUNDING_M: f64 = 1e-9;
/// Steps of a leaf's flutter judged at once in the search for its first touch
/// ([`LeafObstacles::first_touch`]): long enough that a leaf kept clear of the flowers costs
/// one broad-phase test per window, short enough (64 ms) that the flowers and the leaf move
/// little in it.
pub const FIRST_TOUCH_WINDOW_STEPS: usize = 16;
/// Allowance for rounding in a window's swept spheres, m (the angles between nearly equal
/// rotations, worked out by an arccosine, may be off by some 10⁻⁸ rad).
const WINDOW_ROUNDING_M: f64 = 1e-6;
/// Points of a leaf's or a part's proxy per broad-phase sphere.
pub const CLUSTER_POINTS: usize = 12;

/// Spheres about runs of [`CLUSTER_POINTS`] of `points`, in order.
pub fn clusters(points: &[DVec3]) -> Vec<(DVec3, f64)> {
    points.chunks(CLUSTER_POINTS).map(mean_sphere).collect()
}

/// A sphere about the mean of `points` holding them all (centre, radius); the origin and 0 for
/// none.
fn mean_sphere(points: &[DVec3]) -> (DVec3, f64) {
    let centre = points.iter().sum::<DVec3>() / points.len().max(1) as f64;
    let radius = points
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0, f64::max);
    (centre, radius)
}

/// Barycentric divisions of each triangle edge at which a proxy's coverage is measured (the
/// farthest of those sample points from their nearest proxy point).
const COVERAGE_DIVISIONS: usize = 4;

/// Points thinned from a mesh and how far its drawn triangles lie from them at most.
#[derive(Clone, Debug, PartialEq)]
pub struct Proxy {
    pub points: Vec<DVec3>,
    /// The farthest a sampled point of any triangle lies from its nearest proxy point, m.
    pub coverage: f64,
    /// A sphere holding every point (centre, radius), m.
    pub centre: DVec3,
    pub radius: f64,
}

/// The farthest any of the points sampled on each triangle ([`COVERAGE_DIVISIONS`] per edge)
/// lies from its nearest proxy point, as `nearest` measures it, m.
fn coverage(triangles: &[[DVec3; 3]], nearest: impl Fn(DVec3) -> f64) -> f64 {
    let d = COVERAGE_DIVISIONS;
    let mut coverage: f64 = 0.0;
    for [a, b, c] in triangles {
        for i in 0..=d {
            for j in 0..=d - i {
                let (u, v) = (i as f64 / d as f64, j as f64 / d as f64);
                coverage = coverage.max(nearest(*a + (*b - *a) * u + (*c - *a) * v));
            }
        }
    }
    coverage
}

impl Proxy {
    /// Thins the vertices of `triangles` to points at least `spacing` apart (greedy, in the
    /// triangles' order: the same points every run) and measures the coverage. Both look only
    /// in the cells of a grid near each point ([`Grid`]), the same answers as trying every
    /// point (a mesh of a thousand triangles has a few hundred points).
    pub fn of(triangles: &[[DVec3; 3]], spacing: f64) -> Proxy {
        let mut grid = Grid::new(triangles, spacing);
        for v in triangles.iter().flatten() {
            if grid.all_near(*v, |p| (p - *v).length() >= spacing) {
                grid.push(*v);
            }
        }
        let coverage = coverage(triangles, |x| grid.nearest(x));
        let points = grid.points;
        let (centre, radius) = mean_sphere(&points);
        Proxy {
            points,
            coverage,
            centre,
            radius,
        }
    }
}

/// Most cells along an axis of a [`Grid`]: a cell grows past the spacing rather than the grid
/// past this (a larger cell answers the same, more slowly).
const GRID_CELLS_PER_AXIS: f64 = 64.0;

/// Points in cubic cells at least a little larger than a spacing (so two points nearer than it
/// lie in neighbouring cells despite the rounding of the cell index), over a box holding every
/// point and query, in the order pushed.
struct Grid {
    cell: f64,
    origin: DVec3,
    dims: [i64; 3],
    cells: Vec<Vec<u32>>,
    points: Vec<DVec3>,
}

impl Grid {
    /// A grid over the box of `within` for points `spacing` apart.
    fn new(within: &[[DVec3; 3]], spacing: f64) -> Grid {
        let (lo, hi) = (within.iter().flatten()).fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        let extent = if within.is_empty() {
            0.0
        } else {
            (hi - lo).max_element()
        };
        let cell = (spacing * (1.0 + 1e-6))
            .max(extent / GRID_CELLS_PER_AXIS)
            .max(1e-12);
        let origin = if within.is_empty() { DVec3::ZERO } else { lo };
        let dims = if within.is_empty() {
            [0; 3]
        } else {
            ((hi - lo) / cell).floor().to_array().map(|x| x as i64 + 1)
        };
        Grid {
            cell,
            origin,
            dims,
            cells: vec![Vec::new(); dims.iter().map(|&d| d as usize).product()],
            points: Vec::new(),
        }
    }

    /// The cell index of x (continuous: its whole part is the cell) per axis.
    fn at(&self, x: DVec3) -> DVec3 {
        (x - self.origin) / self.cell
    }

    fn slot(&self, c: [i64; 3]) -> Option<usize> {
        let inside = (0..3).all(|a| (0..self.dims[a]).contains(&c[a]));
        inside.then(|| ((c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]) as usize)
    }

    fn index(&self, x: DVec3) -> [i64; 3] {
        self.at(x).floor().to_array().map(|x| x as i64)
    }

    fn push(&mut self, p: DVec3) {
        let slot = self
            .slot(self.index(p))
            .expect("a point inside the grid's box");
        self.cells[slot].push(self.points.len() as u32);
        self.points.push(p);
    }

    fn cell(&self, c: [i64; 3]) -> &[u32] {
        self.slot(c).map_or(&[], |s| &self.cells[s])
    }

    /// Whether `test` holds for every point in the cells next to x's and its own.
    fn all_near(&self, x: DVec3, mut test: impl FnMut(DVec3) -> bool) -> bool {
        let c = self.index(x);
        (-1..=1).all(|i| {
            (-1..=1).all(|j| {
                (-1..=1).all(|k| {
                    (self.cell([c[0] + i, c[1] + j, c[2] + k]).iter())
                        .all(|&n| test(self.points[n as usize]))
                })
            })
        })
    }

    /// The distance from x to its nearest point (infinite for none): the cells in rings of
    /// growing Chebyshev radius r about x's, until the nearest found is nearer than any point
    /// in the rings beyond can be (r cells plus x's least distance to its own cell's faces,
    /// less a margin far above the rounding of the index) or every cell is seen. The least of
    /// the same squared distances as trying every point, so the same value.
    fn nearest(&self, x: DVec3) -> f64 {
        if self.points.is_empty() {
            return f64::INFINITY;
        }
        let at = self.at(x);
        let c = at.floor().to_array().map(|x| x as i64);
        let frac = at - at.floor();
        let to_faces = frac.min(DVec3::ONE - frac).min_element();
        let last = (0..3)
            .map(|a| c[a].abs().max((self.dims[a] - 1 - c[a]).abs()))
            .max()
            .unwrap_or(0);
        let mut best = f64::INFINITY;
        for r in 0..=last {
            for i in -r..=r {
                for j in -r..=r {
                    let edge = i.abs().max(j.abs()) == r;
                    let ks: &mut dyn Iterator<Item = i64> = if edge {
                        &mut (-r..=r)
                    } else {
                        &mut [-r, r].into_iter().take(if r == 0 { 1 } else { 2 })
                    };
                    for k in ks {
                        for &n in self.cell([c[0] + i, c[1] + j, c[2] + k]) {
                            best = best.min((self.points[n as usize] - x).length_squared());
                        }
                    }
                }
            }
            let clear = ((r as f64 + to_faces) * (1.0 - 1e-9) - 1e-9) * self.cell;
            if clear > 0.0 && best <= clear * clear {
                break;
            }
        }
        best.sqrt()
    }
}

impl Proxy {
    /// The proxy of the mesh placed by `place` (a rigid map scaled by `scale`).
    pub fn placed(&self, place: impl Fn(DVec3) -> DVec3, scale: f64) -> Proxy {
        Proxy {
            points: self.points.iter().map(|p| place(*p)).collect(),
            coverage: self.coverage * scale,
            centre: place(self.centre),
            radius: self.radius * scale,
        }
    }
}

/// One part of a flower as an obstacle: its proxy (plant frame, at rest) and until when.
#[derive(Clone, Debug)]
pub struct FlowerPart {
    pub flower: usize,
    pub proxy: Proxy,
    /// When it stops being an obstacle, s from the clip's start (infinite: never).
    pub until_s: f64,
    /// The proxy's points in runs of [`CLUSTER_POINTS`] (their order), each in a sphere
    /// (centre, radius): a leaf point farther than the contact distance from a sphere is
    /// farther from every point in it.
    pub clusters: Vec<(DVec3, f64)>,
}

fn local(indices: &[u32], positions: &[DVec3]) -> Vec<[DVec3; 3]> {
    indices
        .chunks_exact(3)
        .map(|t| [0, 1, 2].map(|k| positions[t[k] as usize]))
        .collect()
}

/// Every flower part's proxy as [`flower_proxies`] makes them, in its order, and the leaf
/// blades' as they are asked for: the same in every wind, so thinned once per plant and shared
/// by its three falls (the thinning, redone in each, was 4 % of the build's CPU).
#[derive(Debug, Default)]
pub struct FlowerProxies {
    parts: Vec<(usize, String, Proxy)>,
    /// The leaf blade's proxy in a leaf's own frame, by the bits of the leaf's scale.
    blades: Mutex<HashMap<u64, Proxy>>,
}

impl FlowerProxies {
    /// The proxies of `plant`'s flower parts; none where the plant has no leaf blade to meet
    /// them (as [`crate::animation::sway::Sway::meet_flowers`] then looks for none).
    pub fn of(plant: &PlantGeometry) -> FlowerProxies {
        if plant.leaves.surfaces.get(1).is_none() {
            return FlowerProxies::default();
        }
        FlowerProxies {
            parts: flower_proxies(plant),
            blades: Mutex::default(),
        }
    }

    /// The blade's proxy for a leaf drawn at `scale`: `thin()` the first time it is asked
    /// for (a function of the scale alone, so whichever wind thins it first, the same points).
    pub fn blade(&self, scale: f64, thin: impl FnOnce() -> Proxy) -> Proxy {
        let key = scale.to_bits();
        let known = self.blades.lock().map(|b| b.get(&key).cloned());
        if let Ok(Some(proxy)) = known {
            return proxy;
        }
        // Thinned outside the lock: another wind may thin the same blade meanwhile (the same
        // points), which costs less than holding every other wind up.
        let proxy = thin();
        if let Ok(mut blades) = self.blades.lock() {
            blades.entry(key).or_insert_with(|| proxy.clone());
        }
        proxy
    }
}

/// Every flower's parts in the fall clips' shape, by node name: the receptacle, each petal,
/// each organ part, as proxies (plant frame, at rest). Each shape is thinned once in its own
/// frame and placed (the petals of a whorl, the organs of every flower share theirs).
fn flower_proxies(plant: &PlantGeometry) -> Vec<(usize, String, Proxy)> {
    // Thinned in their own frames at the spacing they are drawn at (one scale per kind).
    let scale = |set: Option<&crate::geometry::plant::Placement>| {
        set.map_or(1.0, |p| p.scale) * plant.flowers.first().map_or(1.0, |f| f.frame.scale)
    };
    let spacing = |s: f64| PROXY_SPACING_M / s.max(1e-9);
    // The fall clips hold an open flower in full bloom, a bud in its bud shape.
    let shapes = |weights: [f64; 2]| {
        let whorls: Vec<Proxy> = plant
            .whorls
            .iter()
            .map(|w| {
                let keys = &w.set.surfaces;
                let at = spacing(scale(w.set.placements.first()));
                Proxy::of(&local(&keys[0].indices, &blend(keys, weights)), at)
            })
            .collect();
        let placed = plant.organs.flattened();
        let organs: Vec<Proxy> = (0..plant.organs.meshes.len())
            .map(|k| {
                let m = &plant.organs.meshes[k];
                let first = placed.iter().find(|(n, _)| n.mesh == k).map(|(_, p)| p);
                let at = spacing(scale(first));
                Proxy::of(&local(&m.keys[0].indices, &blend(&m.keys, weights)), at)
            })
            .collect();
        (whorls, organs)
    };
    let open = shapes([0.0, 1.0]);
    let bud = plant
        .flowers
        .iter()
        .any(|f| !f.plan.opens)
        .then(|| shapes([0.0; 2]));
    let receptacle: Vec<[DVec3; 3]> = plant
        .receptacle
        .triangles()
        .map(|t| t.map(|p| p.as_dvec3()))
        .collect();
    let receptacle = Proxy::of(&receptacle, spacing(scale(None)));
    let mut out = Vec::new();
    for (k, flower) in plant.flowers.iter().enumerate() {
        let (whorls, organs) = match (&bud, flower.plan.opens) {
            (Some(bud), false) => bud,
            _ => &open,
        };
        let frame = &flower.frame;
        let name = |part: &str| flower.part_name(part);
        out.push((
            k,
            name("receptacle"),
            receptacle.placed(|p| frame.apply(p), frame.scale),
        ));
        for (whorl, proxy) in plant.whorls.iter().zip(whorls) {
            for place in &whorl.set.placements {
                let placed =
                    proxy.placed(|p| frame.apply(place.apply(p)), frame.scale * place.scale);
                out.push((k, name(&place.name), placed));
            }
        }
        for (node, place) in plant.organs.flattened() {
            let placed = organs[node.mesh]
                .placed(|p| frame.apply(place.apply(p)), frame.scale * place.scale);
            out.push((k, name(&node.name), placed));
        }
    }
    out
}

/// Every flower part near enough to some leaf to be met (its proxy sphere within `reach` of
/// one of `near`, spheres (centre, radius) of where the leaves can go), as an obstacle until
/// its release among `petals` (a wilting petal until its droop begins; the whole flower's
/// parts with its first shed member where the whole flower falls). `proxies` are
/// [`FlowerProxies::of`] `plant`.
pub fn flower_parts(
    table: &SpeciesTable,
    plant: &PlantGeometry,
    proxies: &FlowerProxies,
    petals: &[PetalFall],
    near: &[(DVec3, f64)],
) -> Vec<FlowerPart> {
    let wilt = match table.fall.shedding {
        Shedding::WiltThenDrop => table.fall.wilt_s,
        _ => 0.0,
    };
    let release = |name: &str| {
        petals
            .iter()
            .find(|p| p.node == name)
            .map(|p| (p.release_s - wilt).max(0.0))
    };
    let whole = table.fall.shedding == Shedding::WholeFlower;
    (proxies.parts.iter())
        .filter_map(|(k, name, proxy)| {
            let k = *k;
            let reached = near
                .iter()
                .any(|(c, r)| (*c - proxy.centre).length() < r + proxy.radius + proxy.coverage);
            if !reached || proxy.points.is_empty() {
                return None;
            }
            let flower_gone = if whole {
                petals
                    .iter()
                    .filter(|p| in_flower(plant, k, &p.node))
                    .map(|p| p.release_s)
                    .fold(f64::INFINITY, f64::min)
            } else {
                f64::INFINITY
            };
            let until_s = release(name).unwrap_or(flower_gone).min(flower_gone);
            Some(FlowerPart {
                flower: k,
                clusters: clusters(&proxy.points),
                proxy: proxy.clone(),
                until_s,
            })
        })
        .collect()
}

/// Whether a node belongs to flower k.
fn in_flower(plant: &PlantGeometry, k: usize, node: &str) -> bool {
    match plant.flowers[k].prefix {
        None => true,
        Some(_) => crate::names::flower_part(node).0 == Some(k),
    }
}

/// The most a point within `reach` of `attach` riding on the link drawn at `link` moves, over
/// the steps, relative to the flower drawn at `flower`: the attachment's own displacement in
/// the flower's rest frame plus the turn of the link relative to the flower times the reach
/// (|R − I| ≤ the angle of R).
pub fn drift(link: Option<&[Rigid]>, flower: &[Rigid], attach: DVec3, reach: f64) -> f64 {
    flower
        .iter()
        .enumerate()
        .map(|(n, f)| {
            let l = link.map_or(Rigid::IDENTITY, |l| l[n.min(l.len() - 1)]);
            let map = relative(f, &l);
            (map.apply(attach) - attach).length()
                + map.rotation.angle_between(DQuat::IDENTITY) * reach
        })
        .fold(0.0, f64::max)
}

/// Allowance for rounding in [`Sweep::drift_bound`], m: far above the few ulps by which the
/// drift worked out step by step may differ from the real bound it is held under.
const DRIFT_ROUNDING_M: f64 = 1e-6;

/// How far a sequence of rigid maps (a flower or link drawn at every step) moves points at
/// most: each map moves `origin` by at most `moved` and turns by at most `turned`, so a point x
/// by at most `moved` + `turned`·|x − origin| (|R − I| ≤ the angle of R).
#[derive(Clone, Copy, Debug)]
pub struct Sweep {
    origin: DVec3,
    moved: f64,
    turned: f64,
}

impl Sweep {
    pub fn of(steps: &[Rigid], origin: DVec3) -> Sweep {
        let (moved, turned) = steps.iter().fold((0.0f64, 0.0f64), |(m, t), s| {
            (
                m.max((s.apply(origin) - origin).length()),
                t.max(s.rotation.angle_between(DQuat::IDENTITY)),
            )
        });
        Sweep {
            origin,
            moved,
            turned,
        }
    }

    fn moves(&self, x: DVec3) -> f64 {
        self.moved + self.turned * (x - self.origin).length()
    }

    /// An upper bound of [`drift`] for a point within `reach` of `attach` riding on what
    /// `link` sweeps (None: nothing that moves) relative to what `flower` sweeps: at each step
    /// |l(x) − f(x)| ≤ |l(x) − x| + |f(x) − x|, and the angle between the two rotations is at
    /// most the sum of their angles; plus [`DRIFT_ROUNDING_M`].
    pub fn drift_bound(link: Option<&Sweep>, flower: &Sweep, attach: DVec3, reach: f64) -> f64 {
        let (link_moves, link_turns) = link.map_or((0.0, 0.0), |l| (l.moves(attach), l.turned));
        flower.moves(attach) + link_moves + (flower.turned + link_turns) * reach + DRIFT_ROUNDING_M
    }
}

/// The map of points drawn by `link` back into the rest frame of what `flower` draws.
fn relative(flower: &Rigid, link: &Rigid) -> Rigid {
    let back = flower.rotation.inverse();
    Rigid {
        rotation: (back * link.rotation).normalize(),
        translation: back * (link.translation - flower.translation),
    }
}

/// A leaf's obstacles in one sway: the parts it can meet and its own proxy.
pub struct LeafObstacles<'a> {
    /// Per step, where the leaf's link is drawn (None: it rides on nothing that moves).
    pub link: Option<&'a [Rigid]>,
    /// Per flower index, where it is drawn at every step (only those of `parts`).
    pub flowers: &'a [Option<Vec<Rigid>>],
    /// The leaf's attachment, plant frame at rest.
    pub attach: DVec3,
    /// The leaf's proxy points as offsets from its attachment (plant frame, at rest) and its
    /// coverage.
    pub points: Vec<DVec3>,
    pub coverage: f64,
    /// A sphere about the attachment's offset `centre` holding every proxy point.
    pub centre: DVec3,
    pub radius: f64,
    /// The points in runs of [`CLUSTER_POINTS`] (their order), each in a sphere (centre as an
    /// offset from the attachment, radius): the broad phase against a part.
    pub clusters: Vec<(DVec3, f64)>,
    pub parts: Vec<&'a FlowerPart>,
    /// Per part, the leaf points already within its distance at rest (left out).
    pub excluded: Vec<Vec<usize>>,
    pub dt: f64,
}

impl LeafObstacles<'_> {
    /// The map of the leaf's link frame (plant frame at rest) into flower k's rest frame at
    /// step n.
    fn to_flower(&self, k: usize, n: usize) -> Rigid {
        let flowers = self.flowers[k].as_ref().expect("a met flower's steps");
        let n = n.min(flowers.len() - 1);
        let link = self.link.map_or(Rigid::IDENTITY, |l| l[n.min(l.len() - 1)]);
        relative(&flowers[n], &link)
    }

    /// The first step n at which the leaf turned by `turns[n]` touches a part ([`touches`]
    /// not empty), if any: windows of [`FIRST_TOUCH_WINDOW_STEPS`] that [`Self::clear_over`]
    /// shows clear are passed over, the others tried step by step (the same step found).
    ///
    /// [`touches`]: Self::touches
    pub fn first_touch(&self, turns: &[DVec3]) -> Option<usize> {
        let mut n = 0;
        while n < turns.len() {
            let end = (n + FIRST_TOUCH_WINDOW_STEPS).min(turns.len());
            if !self.clear_over(n, &turns[n..end]) {
                if let Some(m) = (n..end).find(|&m| !self.touches(m, turns[m]).is_empty()) {
                    return Some(m);
                }
            }
            n = end;
        }
        None
    }

    /// Whether no step from `start` on, the leaf turned by `turns` (one per step), can touch a
    /// part: each cluster of the leaf's points, where it is at the first step, is farther from
    /// every part still there than the cluster test of [`Self::touches`] lets through, by more
    /// than the most it can move over the steps. A point at offset q from the attachment, drawn
    /// at M(attach + R·q) (M the map into the flower's frame, R the leaf's turn), moves from
    /// the first step by at most |M(attach) − M₀(attach)| + (∠(M, M₀) + ∠(R, R₀))·|q|.
    fn clear_over(&self, start: usize, turns: &[DVec3]) -> bool {
        let t = start as f64 * self.dt;
        let rotations: Vec<DQuat> = turns.iter().map(|&v| DQuat::from_scaled_axis(v)).collect();
        let leaf_turn = (rotations.iter())
            .map(|r| r.angle_between(rotations[0]))
            .fold(0.0, f64::max);
        let mut flower: Option<(usize, Vec<(DVec3, f64)>)> = None;
        for part in self.parts.iter().filter(|p| t <= p.until_s) {
            let k = part.flower;
            if flower.as_ref().is_none_or(|f| f.0 != k) {
                let first = self.to_flower(k, start);
                let (mut moved, mut turned) = (0.0f64, 0.0f64);
                for n in start..start + turns.len() {
                    let map = self.to_flower(k, n);
                    moved = moved.max((map.apply(self.attach) - first.apply(self.attach)).length());
                    turned = turned.max(map.rotation.angle_between(first.rotation));
                }
                let swept = (self.clusters.iter())
                    .map(|(c, r)| {
                        let at = first.apply(self.attach + rotations[0] * *c);
                        let motion = moved + (turned + leaf_turn) * (c.length() + r);
                        (at, r + motion + WINDOW_ROUNDING_M)
                    })
                    .collect();
                flower = Some((k, swept));
            }
            let (_, swept) = flower.as_ref().expect("set above");
            let reach = part.proxy.radius + self.coverage + part.proxy.coverage;
            if (swept.iter()).any(|(at, r)| (*at - part.proxy.centre).length() <= reach + r) {
                return false;
            }
        }
        true
    }

    /// Where the leaf turned by `turn` at step n lies inside a part's proxy.
    pub fn touches(&self, n: usize, turn: DVec3) -> Vec<Touch> {
        let t = n as f64 * self.dt;
        let mut out = Vec::new();
        let turned = DQuat::from_scaled_axis(turn);
        let centre = self.attach + turned * self.centre;
        // Per flower met in turn (parts come flower by flower): its map, the leaf's centre,
        // its clusters' centres there (once a part is near) and the points of each cluster
        // there (once a part reaches that cluster: most of a leaf near a flower stays clear).
        let mut flower: Option<(usize, Rigid, DVec3)> = None;
        let (mut clusters, mut points): (Vec<DVec3>, Vec<DVec3>) = (Vec::new(), Vec::new());
        let mut placed: Vec<bool> = Vec::new();
        for (p, part) in self.parts.iter().enumerate() {
            if t > part.until_s {
                continue;
            }
            let k = part.flower;
            if flower.as_ref().is_none_or(|f| f.0 != k) {
                let map = self.to_flower(k, n);
                flower = Some((k, map, map.apply(centre)));
                clusters.clear();
                placed.clear();
            }
            let (_, map, leaf_centre) = flower.as_ref().expect("set above");
            let distance = self.coverage + part.proxy.coverage;
            let reach = part.proxy.radius + distance;
            if (*leaf_centre - part.proxy.centre).length() > self.radius + reach {
                continue;
            }
            let at = |q: &DVec3| map.apply(self.attach + turned * *q);
            if clusters.is_empty() {
                clusters.extend(self.clusters.iter().map(|(c, _)| at(c)));
                placed.resize(clusters.len(), false);
                points.resize(self.points.len(), DVec3::ZERO);
            }
            // The flower's map a step before, once a point touches (most steps none does).
            let mut before: Option<Option<Rigid>> = None;
            let back = map.rotation.inverse();
            for (m, (c, (_, r))) in clusters.iter().zip(&self.clusters).enumerate() {
                if (*c - part.proxy.centre).length() > reach + r {
                    continue;
                }
                let run = m * CLUSTER_POINTS..((m + 1) * CLUSTER_POINTS).min(points.len());
                if !placed[m] {
                    for i in run.clone() {
                        points[i] = at(&self.points[i]);
                    }
                    placed[m] = true;
                }
                for i in run {
                    let at = points[i];
                    if (at - part.proxy.centre).length() > reach || self.excluded[p].contains(&i) {
                        continue;
                    }
                    let near = (part.clusters.iter().enumerate())
                        .filter(|(_, (centre, r))| {
                            (at - *centre).length() <= distance + r + PRUNING_ROUNDING_M
                        })
                        .flat_map(|(q, _)| {
                            let run = q * CLUSTER_POINTS
                                ..((q + 1) * CLUSTER_POINTS).min(part.proxy.points.len());
                            &part.proxy.points[run]
                        });
                    for c in near {
                        let d = at - *c;
                        let gap = d.length() - distance;
                        if gap >= 0.0 {
                            continue;
                        }
                        let normal = back * d.normalize_or(DVec3::Y);
                        // The obstacle point in the link frame now and a step before.
                        let inverse = |m: &Rigid| m.rotation.inverse() * (*c - m.translation);
                        let before = *before
                            .get_or_insert_with(|| (n > 0).then(|| self.to_flower(k, n - 1)));
                        let speed = before
                            .map_or(0.0, |b| (inverse(map) - inverse(&b)).dot(normal) / self.dt);
                        out.push(Touch {
                            offset: turned * self.points[i],
                            normal,
                            gap,
                            obstacle_speed: speed,
                        });
                    }
                }
            }
        }
        out
    }
}

/// Per part, the leaf points (offsets from `attach`) within `distance`-plus-coverage of its
/// proxy in the rest pose.
pub fn excluded_at_rest(
    attach: DVec3,
    points: &[DVec3],
    coverage: f64,
    parts: &[&FlowerPart],
) -> Vec<Vec<usize>> {
    parts
        .iter()
        .map(|part| {
            let distance = coverage + part.proxy.coverage;
            (0..points.len())
                .filter(|&i| {
                    let at = attach + points[i];
                    part.proxy
                        .points
                        .iter()
                        .any(|c| (at - *c).length() < distance)
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One plant's proxies shared by its three winds (in the build's order and backwards,
    /// so every wind meets blades another wind thinned first) give what each wind thinning its
    /// own gives: the gardenia, whose leaves meet its flowers (36 near one, 4 touching).
    #[test]
    fn proxies_shared_by_the_winds_give_the_same_falls() {
        use crate::animation::fall::{self, FallSettings};
        use crate::physics::Beaufort;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("species/gardenia.json");
        let table = crate::species::load(&path).unwrap();
        let plant = crate::geometry::plant::grow(&table, Default::default());
        let settings = FallSettings::default();
        let drawn = |r: &fall::FallResult| format!("{:?}", (&r.petals, &r.sway));
        let own: Vec<String> = (Beaufort::ALL.iter())
            .map(|&w| drawn(&fall::simulate(&table, &plant, w, &settings).unwrap()))
            .collect();
        for order in [[0, 1, 2], [2, 1, 0]] {
            let shared = FlowerProxies::of(&plant);
            for k in order {
                let wind = Beaufort::ALL[k];
                let result = fall::simulate_sharing(&table, &plant, wind, &settings, &shared);
                assert!(
                    drawn(&result.unwrap()) == own[k],
                    "{wind:?} after {order:?}"
                );
            }
            assert!(!shared.parts.is_empty() && !shared.blades.lock().unwrap().is_empty());
        }
    }

    /// [`Proxy::of`] the plain way: every point tried against every other.
    fn proxy_by_every_point(triangles: &[[DVec3; 3]], spacing: f64) -> (Vec<DVec3>, f64) {
        let mut points: Vec<DVec3> = Vec::new();
        for v in triangles.iter().flatten() {
            if points.iter().all(|p| (*p - *v).length() >= spacing) {
                points.push(*v);
            }
        }
        let nearest = |x: DVec3| {
            (points.iter())
                .map(|p| (*p - x).length_squared())
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        };
        let coverage = coverage(triangles, nearest);
        (points, coverage)
    }

    /// A flat square sheet of side `side` m in the plane through `centre` normal to z, as
    /// triangles.
    fn sheet(centre: DVec3, side: f64) -> Vec<[DVec3; 3]> {
        let at = |i: usize, j: usize| {
            centre + DVec3::new(i as f64 / 8.0 - 0.5, j as f64 / 8.0 - 0.5, 0.0) * side
        };
        (0..8)
            .flat_map(|i| (0..8).map(move |j| (i, j)))
            .flat_map(|(i, j)| {
                [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ]
            })
            .collect()
    }

    #[test]
    fn the_first_touch_is_the_one_the_step_by_step_search_finds() {
        // A 6 cm leaf hinged at the origin, pitching up and down, under a 4 cm petal held
        // above it on a flower that sways and turns a little: for swings that never reach the
        // petal, reach it late and reach it at once, the windows find the very step that
        // trying every step finds.
        let dt = 0.004;
        let steps = 600;
        let flower: Vec<Rigid> = (0..=steps)
            .map(|n| {
                let t = n as f64 * dt;
                Rigid {
                    rotation: DQuat::from_rotation_y(0.05 * (3.0 * t).sin()),
                    translation: DVec3::new(0.01 * (2.0 * t).sin(), 0.0, 0.002 * t),
                }
            })
            .collect();
        let flowers = vec![Some(flower)];
        let petal = Proxy::of(&sheet(DVec3::new(0.03, 0.0, 0.03), 0.04), 0.004);
        let part = FlowerPart {
            flower: 0,
            clusters: clusters(&petal.points),
            proxy: petal,
            until_s: 2.0,
        };
        let leaf = Proxy::of(&sheet(DVec3::new(0.03, 0.0, 0.0), 0.06), 0.004);
        let attach = DVec3::ZERO;
        let points: Vec<DVec3> = leaf.points.iter().map(|p| *p - attach).collect();
        let parts = vec![&part];
        let obstacles = LeafObstacles {
            link: None,
            flowers: &flowers,
            attach,
            excluded: excluded_at_rest(attach, &points, leaf.coverage, &parts),
            coverage: leaf.coverage,
            centre: leaf.centre - attach,
            radius: leaf.radius,
            clusters: clusters(&points),
            points,
            parts,
            dt,
        };
        let mut found = Vec::new();
        for amplitude in [0.05, 0.3, 0.5, 0.7, 1.2] {
            let turns: Vec<DVec3> = (0..steps)
                .map(|n| DVec3::new(0.0, -amplitude * (n as f64 * dt * 2.5).sin(), 0.0))
                .collect();
            let every_step = (0..steps).find(|&n| !obstacles.touches(n, turns[n]).is_empty());
            assert_eq!(obstacles.first_touch(&turns), every_step, "{amplitude}");
            found.push(every_step);
        }
        // Some swings touch and some do not, and not all at the same step.
        assert!(found.contains(&None), "{found:?}");
        let touched: Vec<usize> = found.iter().flatten().copied().collect();
        assert!(
            touched.len() >= 2 && touched[0] != touched[touched.len() - 1],
            "{found:?}"
        );
    }

    #[test]
    fn the_grid_thins_and_covers_as_trying_every_point_does() {
        // A curled sheet (a petal-like saddle) of 40 × 25 quads, and a spacing that falls
        // between its vertex spacings and on the cells' edges.
        let vertex = |i: usize, j: usize| {
            let (u, v) = (i as f64 / 40.0, j as f64 / 25.0);
            DVec3::new(
                0.06 * u - 0.03,
                0.02 * (3.0 * u).sin() * v,
                0.04 * v - 0.017 * u * u,
            )
        };
        let mut triangles = Vec::new();
        for i in 0..40 {
            for j in 0..25 {
                let [a, b, c, d] = [
                    vertex(i, j),
                    vertex(i + 1, j),
                    vertex(i + 1, j + 1),
                    vertex(i, j + 1),
                ];
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
        for spacing in [0.0015, 0.004, 0.0071, 0.05] {
            let proxy = Proxy::of(&triangles, spacing);
            let (points, coverage) = proxy_by_every_point(&triangles, spacing);
            assert!(points.len() > 1, "{spacing}: {}", points.len());
            assert_eq!(proxy.points, points, "{spacing}");
            assert_eq!(proxy.coverage, coverage, "{spacing}");
        }
        assert_eq!(Proxy::of(&[], 0.004).coverage, 0.0);
    }
}
