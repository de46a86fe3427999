//! Bicubic Bezier patches (paper eq. 1): evaluation, partial derivatives, normals and
//! tessellation on a fixed (u, v) grid.
//!
//! Conventions: `grid[i][j]`, with `i` along `u` (base → tip of the blade) and `j` along `v`
//! (one edge → the other). Petal and leaf patches merge row 0 into the base point and row 3 into
//! the tip point, so ∂P/∂v vanishes on those rows; normals there are the analytic limit
//! (see [`normal`]), never NaN.
//!
//! The tessellation's topology depends on the resolution alone, never on the control points, so
//! key shapes tessellated alike are vertex-for-vertex comparable (what morph targets need).

use super::Surface;
use glam::{DVec3, Vec2};

/// 4 × 4 control points, `[i along u][j along v]`, metres.
pub type ControlGrid = [[DVec3; 4]; 4];

/// How finely a patch is cut: `nu` intervals along the blade, `nv` across.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resolution {
    pub nu: usize,
    pub nv: usize,
}

impl Default for Resolution {
    /// 16 × 8 intervals: smooth at a petal's size on screen, 153 vertices a petal.
    fn default() -> Self {
        Resolution { nu: 16, nv: 8 }
    }
}

/// Cubic Bernstein basis B_{k,3}(t), k = 0..3.
pub fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t]
}

/// Derivatives dB_{k,3}/dt.
pub fn bernstein_derivative(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        -3.0 * s * s,
        3.0 * s * (s - 2.0 * t),
        3.0 * t * (2.0 * s - t),
        3.0 * t * t,
    ]
}

fn combine(grid: &ControlGrid, bu: [f64; 4], bv: [f64; 4]) -> DVec3 {
    let mut p = DVec3::ZERO;
    for i in 0..4 {
        for j in 0..4 {
            p += grid[i][j] * (bu[i] * bv[j]);
        }
    }
    p
}

/// P(u, v).
pub fn eval(grid: &ControlGrid, u: f64, v: f64) -> DVec3 {
    combine(grid, bernstein(u), bernstein(v))
}

/// (∂P/∂u, ∂P/∂v).
pub fn partials(grid: &ControlGrid, u: f64, v: f64) -> (DVec3, DVec3) {
    let (bu, bv) = (bernstein(u), bernstein(v));
    (
        combine(grid, bernstein_derivative(u), bv),
        combine(grid, bu, bernstein_derivative(v)),
    )
}

/// Unit normal ∂P/∂v × ∂P/∂u (for petals: the adaxial side, facing the flower's centre).
///
/// Where a row is merged into one point, ∂P/∂v = 0 there and the cross product vanishes. Near
/// u = 0, ∂P/∂v ≈ u·∂²P/∂u∂v, so the normal's limit is ∂²P/∂u∂v × ∂P/∂u; near u = 1 the sign
/// flips. If even that vanishes (a fully degenerate corner), the normal one step inside is used.
pub fn normal(grid: &ControlGrid, u: f64, v: f64) -> DVec3 {
    let (pu, pv) = partials(grid, u, v);
    let n = pv.cross(pu);
    let scale = pu.length_squared().max(pv.length_squared()).max(1e-300);
    if n.length_squared() > 1e-20 * scale {
        return n.normalize();
    }
    let puv = combine(grid, bernstein_derivative(u), bernstein_derivative(v));
    let limit = if u < 0.5 {
        puv.cross(pu)
    } else {
        pu.cross(puv)
    };
    if limit.length_squared() > 1e-20 * scale.max(puv.length_squared()) {
        return limit.normalize();
    }
    let inside = u.clamp(1e-4, 1.0 - 1e-4);
    let (pu, pv) = partials(grid, inside, v.clamp(1e-4, 1.0 - 1e-4));
    pv.cross(pu).normalize_or(DVec3::Y)
}

/// Vertex (i, j) of the grid lies at u = i/nu, v = j/nv; its index is i·(nv+1) + j.
pub fn tessellate(grid: &ControlGrid, res: Resolution) -> Surface {
    let mut surface = Surface::default();
    for i in 0..=res.nu {
        let u = i as f64 / res.nu as f64;
        for j in 0..=res.nv {
            let v = j as f64 / res.nv as f64;
            surface.positions.push(eval(grid, u, v).as_vec3());
            surface.normals.push(normal(grid, u, v).as_vec3());
            // The blade's tip at the image's top, its base at the bottom.
            surface.uvs.push(Vec2::new(v as f32, 1.0 - u as f32));
        }
    }
    surface.indices = merged_row_indices(res);
    surface
}

/// Like [`tessellate`], for a blade whose tip row is not merged (a blunt or round apex): the
/// triangles along the tip row are kept.
pub fn tessellate_open_tip(grid: &ControlGrid, res: Resolution) -> Surface {
    let mut surface = tessellate(grid, res);
    surface.indices = blade_indices(res, false);
    surface
}

/// Triangles of a grid whose first and last rows are single points: the triangle of each quad
/// that would have two corners on a merged row is left out, so no triangle is degenerate.
/// Winding: counter-clockwise seen from the side of ∂P/∂v × ∂P/∂u.
pub fn merged_row_indices(res: Resolution) -> Vec<u32> {
    blade_indices(res, true)
}

/// Triangles of a blade grid whose base row is merged and whose tip row is merged or not.
pub fn blade_indices(res: Resolution, merged_tip: bool) -> Vec<u32> {
    grid_indices(res, true, merged_tip)
}

/// Triangles of a grid whose first row (`merged_base`) and last row (`merged_tip`) are or are
/// not single points: on a merged row the triangle with two corners there is left out.
pub fn grid_indices(res: Resolution, merged_base: bool, merged_tip: bool) -> Vec<u32> {
    let index = |i: usize, j: usize| (i * (res.nv + 1) + j) as u32;
    let mut indices = Vec::with_capacity(res.nu * res.nv * 6);
    for i in 0..res.nu {
        for j in 0..res.nv {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            // Quads split on mirrored diagonals either side of the midrib, so a symmetric blade
            // gets a symmetric mesh (its physics stays symmetric too).
            if 2 * j < res.nv {
                if i + 1 != res.nu || !merged_tip {
                    indices.extend_from_slice(&[a, c, b]);
                }
                if i != 0 || !merged_base {
                    indices.extend_from_slice(&[a, d, c]);
                }
            } else {
                if i + 1 != res.nu || !merged_tip {
                    indices.extend_from_slice(&[b, d, c]);
                }
                if i != 0 || !merged_base {
                    indices.extend_from_slice(&[a, d, b]);
                }
            }
        }
    }
    indices
}

/// (1 − s)·a + s·b, point by point: the paper's control-point interpolation (eqs. 2–4).
pub fn lerp_grid(a: &ControlGrid, b: &ControlGrid, s: f64) -> ControlGrid {
    let mut out = *a;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = a[i][j].lerp(b[i][j], s);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat_square() -> ControlGrid {
        let mut g = [[DVec3::ZERO; 4]; 4];
        for (i, row) in g.iter_mut().enumerate() {
            for (j, p) in row.iter_mut().enumerate() {
                *p = DVec3::new(j as f64 / 3.0, i as f64 / 3.0, 0.0);
            }
        }
        g
    }

    #[test]
    fn bernstein_is_a_partition_of_unity_with_zero_sum_derivative() {
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            assert!((bernstein(t).iter().sum::<f64>() - 1.0).abs() < 1e-15);
            assert!(bernstein_derivative(t).iter().sum::<f64>().abs() < 1e-14);
        }
    }

    #[test]
    fn corners_interpolate_the_corner_control_points() {
        let mut g = flat_square();
        g[0][0].z = 0.3;
        g[3][3].z = -0.2;
        assert_eq!(eval(&g, 0.0, 0.0), g[0][0]);
        assert_eq!(eval(&g, 1.0, 1.0), g[3][3]);
        assert_eq!(eval(&g, 0.0, 1.0), g[0][3]);
        assert_eq!(eval(&g, 1.0, 0.0), g[3][0]);
    }

    #[test]
    fn evenly_spaced_control_points_give_the_bilinear_map() {
        let g = flat_square();
        let p = eval(&g, 0.25, 0.7);
        assert!((p - DVec3::new(0.7, 0.25, 0.0)).length() < 1e-15);
        let (pu, pv) = partials(&g, 0.25, 0.7);
        assert!((pu - DVec3::Y).length() < 1e-14 && (pv - DVec3::X).length() < 1e-14);
        assert!((normal(&g, 0.25, 0.7) - DVec3::Z).length() < 1e-14);
    }

    #[test]
    fn merged_rows_have_finite_unit_normals_that_agree_with_the_interior() {
        let mut g = flat_square();
        g[0] = [DVec3::new(0.5, 0.0, 0.0); 4];
        g[3] = [DVec3::new(0.5, 1.0, 0.0); 4];
        for k in 0..=8 {
            let v = k as f64 / 8.0;
            for u in [0.0, 1.0] {
                let n = normal(&g, u, v);
                assert!(
                    n.is_finite() && (n.length() - 1.0).abs() < 1e-12,
                    "{n:?} at u={u} v={v}"
                );
                let inner = normal(&g, (u - 0.5) * 0.98 + 0.5, v);
                assert!(n.dot(inner) > 0.99, "{n:?} vs {inner:?}");
            }
        }
    }

    #[test]
    fn no_degenerate_triangles_on_merged_rows() {
        let res = Resolution { nu: 4, nv: 3 };
        let indices = merged_row_indices(res);
        assert_eq!(indices.len(), 3 * (2 * 4 * 3 - 2 * 3));
        let row = |idx: u32| idx as usize / (res.nv + 1);
        for t in indices.chunks(3) {
            let on_base = t.iter().filter(|&&i| row(i) == 0).count();
            let on_tip = t.iter().filter(|&&i| row(i) == res.nu).count();
            assert!(on_base <= 1 && on_tip <= 1, "{t:?}");
        }
    }
}
