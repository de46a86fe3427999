//! The leaf exemplar: a fine, open venation grown by space colonisation (Runions, Fuhrer,
//! Lane, Federl, Rolland-Lagan & Prusinkiewicz 2005, "Modeling and visualization of leaf
//! venation patterns", SIGGRAPH), on a torus so that the exemplar tiles without seams.
//!
//! Auxin sources (attraction points) are scattered at random; each pulls its nearest vein node
//! within the influence radius; every pulled node grows one step towards the mean direction of
//! its sources; sources within the kill radius of a node are used up. Vein width follows the
//! pipe model: thicker where more of the network drains through.

use rand::{Rng, SeedableRng};

/// Exemplar edge length, pixels.
pub const EXEMPLAR_SIZE: usize = 128;

/// Two channels over the exemplar, each in [0, 1]: vein coverage and a tissue mottle.
#[derive(Clone, Debug, PartialEq)]
pub struct Exemplar {
    pub size: usize,
    pub veins: Vec<f32>,
    pub mottle: Vec<f32>,
}

struct Node {
    pos: [f64; 2],
    parent: Option<usize>,
}

/// Shortest displacement from a to b on the unit torus.
fn wrap_delta(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = |x: f64| x - crate::fastmath::round(x);
    [d(b[0] - a[0]), d(b[1] - a[1])]
}

fn len(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// Grows the exemplar's venation and mottle from `seed`.
pub fn grow(seed: u64) -> Exemplar {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7e1a);
    let (influence, kill, step) = (0.12, 0.025, 0.012);
    let sources: Vec<[f64; 2]> = (0..700)
        .map(|_| [rng.gen::<f64>(), rng.gen::<f64>()])
        .collect();
    let mut nodes: Vec<Node> = (0..5)
        .map(|_| Node {
            pos: [rng.gen(), rng.gen()],
            parent: None,
        })
        .collect();
    let mut grid = NodeGrid::default();
    for (k, node) in nodes.iter().enumerate() {
        grid.insert(k, node.pos);
    }
    // Each source's nearest node among the 3 × 3 cells around it, kept up to date as nodes are
    // added (only a new node in those cells can change it), instead of searched afresh every
    // step: the same node the search would find (the nearest, the lowest index of equally near
    // ones), so the same venation.
    let mut nearest: Vec<Option<(usize, f64)>> =
        sources.iter().map(|s| grid.nearest(&nodes, *s)).collect();
    let mut alive = vec![true; sources.len()];
    let mut by_cell = SourceGrid::new(&sources);
    for _ in 0..160 {
        if !alive.contains(&true) {
            break;
        }
        let mut pull = vec![[0.0f64; 2]; nodes.len()];
        let mut pulled = vec![false; nodes.len()];
        for (k, s) in sources.iter().enumerate() {
            // Only a node within the influence radius pulls: the nearest among the grid cells
            // around the source is the nearest of all whenever it is that close.
            let (true, Some(nearest)) = (alive[k], nearest[k]) else {
                continue;
            };
            if nearest.1 < influence && nearest.1 > 1e-9 {
                let d = wrap_delta(nodes[nearest.0].pos, *s);
                pull[nearest.0][0] += d[0] / nearest.1;
                pull[nearest.0][1] += d[1] / nearest.1;
                pulled[nearest.0] = true;
            }
        }
        let before = nodes.len();
        for k in 0..before {
            let l = len(pull[k]);
            if pulled[k] && l > 1e-9 {
                let p = nodes[k].pos;
                let next = [
                    (p[0] + step * pull[k][0] / l).rem_euclid(1.0),
                    (p[1] + step * pull[k][1] / l).rem_euclid(1.0),
                ];
                grid.insert(nodes.len(), next);
                nodes.push(Node {
                    pos: next,
                    parent: Some(k),
                });
            }
        }
        if nodes.len() == before {
            break;
        }
        // Only the new nodes can use a source up (older ones were checked already), and only
        // one in the cells around it (the kill radius is well inside a cell); the rest that
        // are near enough may now be its nearest.
        for (k, node) in nodes.iter().enumerate().skip(before) {
            for i in by_cell.around(node.pos) {
                let d = len(wrap_delta(node.pos, sources[i]));
                if d <= kill {
                    alive[i] = false;
                }
                let closer = match nearest[i] {
                    None => true,
                    Some((bk, bd)) => d < bd || (d == bd && k < bk),
                };
                if closer {
                    nearest[i] = Some((k, d));
                }
            }
        }
        by_cell.retain(&alive);
    }
    // Pipe model: a node's width grows with the nodes that drain through it.
    let mut drained = vec![1.0f64; nodes.len()];
    for k in (0..nodes.len()).rev() {
        if let Some(p) = nodes[k].parent {
            drained[p] += drained[k];
        }
    }
    let size = EXEMPLAR_SIZE;
    let mut veins = vec![0.0f32; size * size];
    for (k, node) in nodes.iter().enumerate() {
        let Some(p) = node.parent else { continue };
        let width_px = (0.7 + 0.35 * drained[k].powf(0.4)).min(2.6);
        stamp_segment(&mut veins, size, nodes[p].pos, node.pos, width_px);
    }
    let mottle = (0..size * size)
        .map(|i| {
            let (x, y) = (
                (i % size) as f32 / size as f32,
                (i / size) as f32 / size as f32,
            );
            periodic_noise(x, y, seed, 6)
        })
        .collect();
    Exemplar {
        size,
        veins,
        mottle,
    }
}

/// Cells per side of [`NodeGrid`]: 1/8 of the torus is more than the influence radius, so the
/// 3 × 3 cells around a source hold every node that can pull towards it.
const GRID_CELLS: usize = 8;

/// The vein nodes by cell of the unit torus, for the nearest-node search.
struct NodeGrid {
    cells: Vec<Vec<usize>>,
}

impl Default for NodeGrid {
    fn default() -> Self {
        NodeGrid {
            cells: vec![Vec::new(); GRID_CELLS * GRID_CELLS],
        }
    }
}

impl NodeGrid {
    fn cell_of(p: f64) -> usize {
        ((p * GRID_CELLS as f64) as usize).min(GRID_CELLS - 1)
    }

    fn insert(&mut self, k: usize, pos: [f64; 2]) {
        let (i, j) = (Self::cell_of(pos[0]), Self::cell_of(pos[1]));
        self.cells[i * GRID_CELLS + j].push(k);
    }

    /// The nearest node (index, torus distance) among the 3 × 3 cells around `s`, the lowest
    /// index among equally near ones, as a scan of every node would choose it (`min_by`).
    fn nearest(&self, nodes: &[Node], s: [f64; 2]) -> Option<(usize, f64)> {
        let (i, j) = (Self::cell_of(s[0]), Self::cell_of(s[1]));
        let n = GRID_CELLS;
        let mut best: Option<(usize, f64)> = None;
        for di in [n - 1, 0, 1] {
            for dj in [n - 1, 0, 1] {
                let cell = &self.cells[(i + di) % n * n + (j + dj) % n];
                for &k in cell {
                    let d = len(wrap_delta(nodes[k].pos, s));
                    let better = match best {
                        None => true,
                        Some((bk, bd)) => d < bd || (d == bd && k < bk),
                    };
                    if better {
                        best = Some((k, d));
                    }
                }
            }
        }
        best
    }
}

/// The live auxin sources by cell of the unit torus (the cells of [`NodeGrid`]), in their
/// original order within each cell.
struct SourceGrid {
    cells: Vec<Vec<usize>>,
}

impl SourceGrid {
    fn new(sources: &[[f64; 2]]) -> SourceGrid {
        let mut cells = vec![Vec::new(); GRID_CELLS * GRID_CELLS];
        for (k, s) in sources.iter().enumerate() {
            cells[NodeGrid::cell_of(s[0]) * GRID_CELLS + NodeGrid::cell_of(s[1])].push(k);
        }
        SourceGrid { cells }
    }

    /// The sources in the 3 × 3 cells around `p`: those whose own 3 × 3 cells hold `p`.
    fn around(&self, p: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let (i, j) = (NodeGrid::cell_of(p[0]), NodeGrid::cell_of(p[1]));
        let n = GRID_CELLS;
        [n - 1, 0, 1].into_iter().flat_map(move |di| {
            [n - 1, 0, 1]
                .into_iter()
                .flat_map(move |dj| self.cells[(i + di) % n * n + (j + dj) % n].iter().copied())
        })
    }

    /// Drops the sources used up.
    fn retain(&mut self, alive: &[bool]) {
        for cell in &mut self.cells {
            cell.retain(|&k| alive[k]);
        }
    }
}

/// Adds a soft line of `width` pixels from a to b (torus coordinates) to the coverage map.
fn stamp_segment(map: &mut [f32], size: usize, a: [f64; 2], b: [f64; 2], width: f64) {
    let d = wrap_delta(a, b);
    let (ax, ay) = (a[0] * size as f64, a[1] * size as f64);
    let (dx, dy) = (d[0] * size as f64, d[1] * size as f64);
    let reach = width + 1.5;
    let (x0, x1) = (
        (ax.min(ax + dx) - reach).floor() as i64,
        (ax.max(ax + dx) + reach).ceil() as i64,
    );
    let (y0, y1) = (
        (ay.min(ay + dy) - reach).floor() as i64,
        (ay.max(ay + dy) + reach).ceil() as i64,
    );
    let seg2 = (dx * dx + dy * dy).max(1e-12);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f64 + 0.5 - ax, y as f64 + 0.5 - ay);
            let s = ((px * dx + py * dy) / seg2).clamp(0.0, 1.0);
            let dist = ((px - s * dx).powi(2) + (py - s * dy).powi(2)).sqrt();
            let cover = (0.5 * width + 0.5 - dist).clamp(0.0, 1.0) as f32;
            let i = y.rem_euclid(size as i64) as usize * size + x.rem_euclid(size as i64) as usize;
            map[i] = map[i].max(cover);
        }
    }
}

/// Smooth value noise periodic over the unit square with `cells` lattice cells, in [0, 1).
pub fn periodic_noise(x: f32, y: f32, seed: u64, cells: i64) -> f32 {
    let hash = |i: i64, j: i64| {
        let wrap = crate::fastmath::wrap;
        let mut h = (wrap(i, cells) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (wrap(j, cells) as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
        h ^= h >> 29;
        h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h ^= h >> 32;
        (h >> 40) as f32 / (1u64 << 24) as f32
    };
    let (fx, fy) = (x * cells as f32, y * cells as f32);
    let floor = crate::fastmath::floor_f32;
    let (ix, iy) = (floor(fx) as i64, floor(fy) as i64);
    let (tx, ty) = (fx - floor(fx), fy - floor(fy));
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    // Each corner hashed once (a pure function).
    let [c00, c10, c01, c11] = [
        hash(ix, iy),
        hash(ix + 1, iy),
        hash(ix, iy + 1),
        hash(ix + 1, iy + 1),
    ];
    let top = c00 + (c10 - c00) * sx;
    let bottom = c01 + (c11 - c01) * sx;
    top + (bottom - top) * sy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn venation_covers_a_fair_share_and_is_seeded() {
        let e = grow(3);
        let covered = e.veins.iter().filter(|&&v| v > 0.5).count() as f64 / e.veins.len() as f64;
        assert!(covered > 0.05 && covered < 0.45, "vein coverage {covered}");
        assert_eq!(grow(3), e);
        assert_ne!(grow(4).veins, e.veins);
    }
}
