//! Mass properties of a petal as an open triangle shell of uniform areal density (not a closed
//! solid): per triangle, ∫ x xᵀ dA = (A/12)·(Σ vᵢvᵢᵀ + s·sᵀ) with s = v₁ + v₂ + v₃, the second
//! moment that gives the inertia tensor I = tr(C)·1 − C about the centre of mass.
//!
//! The fall's cost must not grow with the drawing resolution, so [`RigidShell::from_patch`]
//! takes the mass properties from the drawn mesh (once) but gives the integrator two coarse
//! proxies of the same Bezier patch at fixed resolutions:
//! - the aerodynamic facets, moment-matched to the drawn mesh: their areas scaled to its area,
//!   their centroids centred on its centre of mass and mapped by the linear T with
//!   T·C_proxy·Tᵀ = C_drawn (C = Σ Aᵢ cᵢcᵢᵀ vs ∫ x xᵀ dA), so area, first and second area
//!   moments agree with the drawn mesh's to rounding;
//! - the contact vertices, with a margin: the largest distance of a drawn vertex from the proxy
//!   surface (its chord error, measured per petal) plus half the petal's thickness, so that
//!   keeping every proxy vertex `contact_margin` clear of a plane keeps the drawn petal clear.

use crate::geometry::bezier::{self, ControlGrid, Resolution};
use crate::geometry::Surface;
use glam::{DMat3, DVec3, Vec3};

/// One facet in the body frame (origin at the centre of mass).
#[derive(Clone, Copy, Debug)]
pub struct Facet {
    pub centroid: DVec3,
    /// Unit normal.
    pub normal: DVec3,
    /// Area, m².
    pub area: f64,
}

/// A rigid petal: everything the integrator and contacts need, in the body frame.
#[derive(Clone, Debug)]
pub struct RigidShell {
    /// kg.
    pub mass: f64,
    /// Total area, m².
    pub area: f64,
    /// Centre of mass in the mesh's frame, m (body frame = mesh frame shifted by this).
    pub centre_of_mass: DVec3,
    /// Inertia tensor about the centre of mass, body frame, kg·m².
    pub inertia: DMat3,
    pub facets: Vec<Facet>,
    /// Mesh vertices in the body frame (for contacts), m.
    pub vertices: Vec<DVec3>,
    /// The same vertices as three coordinate columns (x, y, z), so that a projection on one
    /// direction over all of them is a loop the compiler vectorises.
    columns: [Vec<f64>; 3],
    /// Runs of consecutive vertices, each in a bounding sphere: a broad phase finer than the
    /// whole petal's, so that a petal grazing the stem tests the few runs near it.
    clusters: Vec<VertexCluster>,
    /// Area-weighted mean normal, unit (the direction added mass acts along).
    pub mean_normal: DVec3,
    /// Radius of the disc of the same area, m.
    pub equivalent_radius: f64,
    /// Largest distance of a vertex from the centre of mass, m (a broad-phase bound).
    pub bounding_radius: f64,
    /// Clearance the contact vertices keep from what they touch, m: the drawn surface's largest
    /// distance from the contact proxy plus half the petal's thickness (0 for a shell whose
    /// contact vertices are its drawn ones).
    pub contact_margin: f64,
    /// Largest distance of a drawn vertex from the contact proxy's surface, m (part of
    /// `contact_margin`).
    pub chord_error_m: f64,
    /// Area second moment ∫ x xᵀ dA about the centre of mass, body frame, m⁴.
    pub area_second_moment: DMat3,
}

/// A run of consecutive contact vertices and a sphere (body frame) holding them all.
#[derive(Clone, Debug)]
pub struct VertexCluster {
    pub centre: DVec3,
    pub radius: f64,
    pub range: std::ops::Range<usize>,
}

/// Contact vertices per [`VertexCluster`]: on the 17 × 9 grid of the default contact proxy,
/// a strip of about two rows across the blade (10 clusters a petal).
const CLUSTER_VERTICES: usize = 16;

/// The coordinate columns and the clusters of a shell's contact vertices.
fn vertex_index(vertices: &[DVec3]) -> ([Vec<f64>; 3], Vec<VertexCluster>) {
    let columns = [
        vertices.iter().map(|v| v.x).collect(),
        vertices.iter().map(|v| v.y).collect(),
        vertices.iter().map(|v| v.z).collect(),
    ];
    let clusters = (0..vertices.len())
        .step_by(CLUSTER_VERTICES)
        .map(|start| {
            let range = start..(start + CLUSTER_VERTICES).min(vertices.len());
            let run = &vertices[range.clone()];
            let (lo, hi) = run.iter().fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), v| (lo.min(*v), hi.max(*v)),
            );
            let centre = (lo + hi) * 0.5;
            let radius = run
                .iter()
                .map(|v| (*v - centre).length())
                .fold(0.0, f64::max);
            VertexCluster {
                centre,
                radius,
                range,
            }
        })
        .collect();
    (columns, clusters)
}

/// The fixed resolutions of a petal's proxies (independent of the drawing resolution).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProxyResolutions {
    /// Aerodynamic facets.
    pub aero: Resolution,
    /// Contact vertices.
    pub contact: Resolution,
}

impl Default for ProxyResolutions {
    /// Aerodynamics on 4 × 2 quads (12 facets); contacts on the default drawing grid, 16 × 8
    /// (153 vertices), whose chord error is a few hundredths of a millimetre on a petal.
    fn default() -> Self {
        ProxyResolutions {
            aero: Resolution { nu: 4, nv: 2 },
            contact: Resolution { nu: 16, nv: 8 },
        }
    }
}

impl RigidShell {
    /// The shell of a surface with areal density `sigma` (kg/m²): the full per-facet model,
    /// every facet and vertex its own.
    pub fn new(surface: &Surface, sigma: f64) -> RigidShell {
        let moments = AreaMoments::of(surface);
        let com = moments.centre();
        let facets = surface
            .triangles()
            .map(|t| t.map(|p| p.as_dvec3()))
            .map(|[a, b, c]| {
                let cross = (b - a).cross(c - a);
                Facet {
                    centroid: (a + b + c) / 3.0 - com,
                    normal: cross.normalize(),
                    area: 0.5 * cross.length(),
                }
            })
            .collect();
        let vertices = surface
            .positions
            .iter()
            .map(|p| p.as_dvec3() - com)
            .collect();
        RigidShell::assemble(&moments, sigma, facets, vertices)
    }

    fn assemble(
        moments: &AreaMoments,
        sigma: f64,
        facets: Vec<Facet>,
        vertices: Vec<DVec3>,
    ) -> RigidShell {
        let area = moments.area;
        assert!(area > 0.0, "a petal has area");
        let com = moments.centre();
        // Second moment about the centre of mass (parallel axis theorem).
        let central = moments.second - outer(com, com) * area;
        let c = central * sigma;
        let inertia = DMat3::from_diagonal(DVec3::splat(c.x_axis.x + c.y_axis.y + c.z_axis.z)) - c;
        let bounding_radius = vertices
            .iter()
            .map(|v: &DVec3| v.length())
            .fold(0.0, f64::max);
        let (columns, clusters) = vertex_index(&vertices);
        RigidShell {
            bounding_radius,
            columns,
            clusters,
            contact_margin: 0.0,
            chord_error_m: 0.0,
            area_second_moment: central,
            mass: sigma * area,
            area,
            centre_of_mass: com,
            inertia,
            facets,
            vertices,
            mean_normal: moments.normal_sum.normalize(),
            equivalent_radius: (area / std::f64::consts::PI).sqrt(),
        }
    }
}

/// Area, first and second area moments and the area-weighted normal sum of a mesh, about its
/// own frame's origin, accumulated without storing its facets.
struct AreaMoments {
    area: f64,
    first: DVec3,
    second: DMat3,
    normal_sum: DVec3,
}

impl AreaMoments {
    fn of(surface: &Surface) -> AreaMoments {
        let mut m = AreaMoments {
            area: 0.0,
            first: DVec3::ZERO,
            second: DMat3::ZERO,
            normal_sum: DVec3::ZERO,
        };
        for [a, b, c] in surface.triangles().map(|t| t.map(|p| p.as_dvec3())) {
            let cross = (b - a).cross(c - a);
            let da = 0.5 * cross.length();
            m.area += da;
            m.normal_sum += cross * 0.5;
            let s = a + b + c;
            m.first += s * (da / 3.0);
            m.second += (outer(a, a) + outer(b, b) + outer(c, c) + outer(s, s)) * (da / 12.0);
        }
        m
    }

    fn centre(&self) -> DVec3 {
        self.first / self.area
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

impl RigidShell {
    /// The shell of the patch `grid` drawn as `drawn_surface` (its `bezier::tessellate` at
    /// some resolution; mass properties from that mesh), with aerodynamic facets and contact
    /// vertices on the fixed-resolution `proxies` (module note). `thickness_m` is the petal's
    /// thickness; `sigma` its areal density, kg/m².
    pub fn from_patch(
        grid: &ControlGrid,
        drawn_surface: &Surface,
        proxies: ProxyResolutions,
        sigma: f64,
        thickness_m: f64,
    ) -> RigidShell {
        let drawn = grid_resolution(drawn_surface);
        let moments = AreaMoments::of(drawn_surface);
        let com = moments.centre();
        let contact = bezier::tessellate(grid, proxies.contact);
        // Lobes carried on the blade (an orchid lip's) are drawn after the main blade's grid,
        // each a grid of the drawn resolution: their vertices at the contact resolution join
        // the main blade's proxy (picked from the drawn grid, so the proxy stays the same size
        // whatever the drawing), and their chord error joins the main blade's.
        let per_patch = (drawn.nu + 1) * (drawn.nv + 1);
        let lobes: Vec<Vec<Vec3>> = drawn_surface.positions[per_patch..]
            .chunks_exact(per_patch)
            .map(|lobe| subsample(lobe, drawn, proxies.contact))
            .collect();
        let vertices = contact
            .positions
            .iter()
            .chain(lobes.iter().flatten())
            .map(|p| p.as_dvec3() - com)
            .collect();
        let mut shell = RigidShell::assemble(&moments, sigma, Vec::new(), vertices);
        let aero = RigidShell::new(&bezier::tessellate(grid, proxies.aero), sigma);
        shell.facets = matched_facets(&aero, &shell);
        let drawn_lobes = drawn_surface.positions[per_patch..].chunks_exact(per_patch);
        shell.chord_error_m = drawn_lobes.zip(&lobes).fold(
            chord_error(
                &drawn_surface.positions[..per_patch],
                drawn,
                &contact.positions,
                proxies.contact,
            ),
            |worst, (lobe, proxy)| worst.max(chord_error(lobe, drawn, proxy, proxies.contact)),
        );
        shell.contact_margin = shell.chord_error_m + 0.5 * thickness_m;
        shell
    }

    /// The least projection d·v over the contact vertices (body frame), m: with d the world's
    /// up in the body frame, how far the lowest vertex lies below the centre of mass.
    pub fn lowest_along(&self, d: DVec3) -> f64 {
        let [xs, ys, zs] = &self.columns;
        xs.iter()
            .zip(ys)
            .zip(zs)
            .map(|((x, y), z)| d.x * x + d.y * y + d.z * z)
            .fold(f64::INFINITY, f64::min)
    }

    /// The contact vertices in runs, each with a bounding sphere (body frame).
    pub fn clusters(&self) -> &[VertexCluster] {
        &self.clusters
    }

    /// d·v for contact vertex k (body frame), summed x, y, z in that order (as a row of
    /// `DMat3 * DVec3` sums it).
    #[inline]
    pub fn column_projection(&self, k: usize, d: DVec3) -> f64 {
        let [xs, ys, zs] = &self.columns;
        d.x * xs[k] + d.y * ys[k] + d.z * zs[k]
    }

    /// Area, first and second area moments of the facets as point areas at their centroids
    /// (body frame): what the air load integrates.
    pub fn facet_moments(&self) -> (f64, DVec3, DMat3) {
        self.facets
            .iter()
            .fold((0.0, DVec3::ZERO, DMat3::ZERO), |(a, first, second), f| {
                (
                    a + f.area,
                    first + f.centroid * f.area,
                    second + outer(f.centroid, f.centroid) * f.area,
                )
            })
    }
}

/// The resolution a `bezier::tessellate` surface was cut at: (nu + 1)(nv + 1) vertices and
/// 2·nv·(nu − 1) triangles (the merged first and last rows drop one triangle per quad). A petal
/// may also have a round apex (its tip row open: 2·nv·nu − nv triangles) and carry lobes, more
/// patches of the same grid appended after the main blade (`lamina::blade_surface`); the main
/// blade's vertices come first, which is what the chord error reads.
fn grid_resolution(surface: &Surface) -> Resolution {
    let (vertices, triangles) = (surface.positions.len(), surface.indices.len() / 3);
    (1..vertices.min(256))
        .flat_map(|nv| (1..vertices.min(1024)).map(move |nu| Resolution { nu, nv }))
        .find(|r| {
            let per_patch = (r.nu + 1) * (r.nv + 1);
            if r.nu < 2 || vertices % per_patch != 0 {
                return false;
            }
            let lobes = vertices / per_patch - 1;
            let merged = 2 * r.nv * (r.nu - 1);
            let open_tip = 2 * r.nv * r.nu - r.nv;
            triangles == merged * (lobes + 1) || triangles == open_tip + merged * lobes
        })
        .expect("a tessellated patch")
}

/// `proxy`'s facets, re-expressed about `drawn`'s centre of mass and moment-matched to it.
fn matched_facets(proxy: &RigidShell, drawn: &RigidShell) -> Vec<Facet> {
    let shift = proxy.centre_of_mass - drawn.centre_of_mass;
    let scale = drawn.area / proxy.area;
    let mut facets: Vec<Facet> = proxy
        .facets
        .iter()
        .map(|f| Facet {
            centroid: f.centroid + shift,
            area: f.area * scale,
            ..*f
        })
        .collect();
    let total: f64 = facets.iter().map(|f| f.area).sum();
    let mean = facets.iter().map(|f| f.centroid * f.area).sum::<DVec3>() / total;
    let mut c_proxy = DMat3::ZERO;
    for f in &mut facets {
        f.centroid -= mean;
        c_proxy += outer(f.centroid, f.centroid) * f.area;
    }
    let map = sqrt_spd(&drawn.area_second_moment) * inv_sqrt_spd(&c_proxy);
    for f in &mut facets {
        f.centroid = map * f.centroid;
    }
    facets
}

/// The vertices of a grid drawn at resolution `d` (vertex (i, j) at u = i/nu, v = j/nv) that lie
/// nearest the vertices of the same grid at resolution `p`: exactly its tessellation at `p`
/// when `p` divides `d` (the default drawing is the contact proxy's own resolution).
fn subsample(grid: &[Vec3], d: Resolution, p: Resolution) -> Vec<Vec3> {
    let nearest = |k: usize, of: usize, to: usize| (k * to + of / 2) / of;
    (0..=p.nu)
        .flat_map(|i| (0..=p.nv).map(move |j| (i, j)))
        .map(|(i, j)| grid[nearest(i, p.nu, d.nu) * (d.nv + 1) + nearest(j, p.nv, d.nv)])
        .collect()
}

/// Largest distance of a drawn vertex from the proxy surface: its offset from the proxy's point
/// at the same (u, v) on the proxy's own triangles (both are `bezier::tessellate` grids of one
/// patch: vertex (i, j) at u = i/nu, v = j/nv), across the proxy cell (along the normal of its
/// quad).
fn chord_error(drawn: &[Vec3], d: Resolution, proxy: &[Vec3], p: Resolution) -> f64 {
    let at = |i: usize, j: usize| proxy[i * (p.nv + 1) + j].as_dvec3();
    let mut worst = 0.0f64;
    for i in 0..=d.nu {
        for j in 0..=d.nv {
            let (u, v) = (
                i as f64 / d.nu as f64 * p.nu as f64,
                j as f64 / d.nv as f64 * p.nv as f64,
            );
            let (ci, cj) = (
                (u.floor() as usize).min(p.nu - 1),
                (v.floor() as usize).min(p.nv - 1),
            );
            let (s, t) = (u - ci as f64, v - cj as f64);
            let (a, b, c, dd) = (
                at(ci, cj),
                at(ci + 1, cj),
                at(ci + 1, cj + 1),
                at(ci, cj + 1),
            );
            // The quad's two triangles, split as `bezier::merged_row_indices` splits them.
            let on_proxy = if 2 * cj < p.nv {
                if s >= t {
                    a + (b - a) * s + (c - b) * t
                } else {
                    a + (dd - a) * t + (c - dd) * s
                }
            } else if s + t <= 1.0 {
                a + (b - a) * s + (dd - a) * t
            } else {
                c + (dd - c) * (1.0 - s) + (b - c) * (1.0 - t)
            };
            let drawn_point = drawn[i * (d.nv + 1) + j].as_dvec3();
            // Across the proxy, not along it: the same (u, v) sits at a slightly different
            // place along the surface on the two meshes, which is no clearance lost.
            let across = (b - a).cross(c - a) + (c - a).cross(dd - a);
            let offset = drawn_point - on_proxy;
            let distance = if across.length_squared() > 0.0 {
                offset.dot(across.normalize()).abs()
            } else {
                offset.length()
            };
            worst = worst.max(distance);
        }
    }
    worst
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 3×3 matrix, by cyclic Jacobi.
fn symmetric_eigen(m: &DMat3) -> (DVec3, DMat3) {
    let mut a = m.to_cols_array_2d();
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    for _sweep in 0..32 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off <= 1e-30 * (a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2)) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    (
        DVec3::new(a[0][0], a[1][1], a[2][2]),
        // `v` was updated as rows (v[k] is row k of V): the eigenvectors are V's columns.
        DMat3::from_cols_array_2d(&v).transpose(),
    )
}

/// f(M) = V·diag(f(λ))·Vᵀ for a symmetric positive semi-definite M.
fn spd_function(m: &DMat3, f: impl Fn(f64) -> f64) -> DMat3 {
    let (values, vectors) = symmetric_eigen(m);
    let scale = values.max_element().max(1e-300);
    let d = DVec3::new(values.x, values.y, values.z).max(DVec3::splat(1e-12 * scale));
    vectors * DMat3::from_diagonal(DVec3::new(f(d.x), f(d.y), f(d.z))) * vectors.transpose()
}

fn sqrt_spd(m: &DMat3) -> DMat3 {
    spd_function(m, f64::sqrt)
}

fn inv_sqrt_spd(m: &DMat3) -> DMat3 {
    spd_function(m, |x| 1.0 / x.sqrt())
}

/// One part of a compound body: a shell and the map x ↦ translation + rotation·x from its mesh
/// frame into the compound's frame.
pub struct Part<'a> {
    pub shell: &'a RigidShell,
    pub translation: DVec3,
    pub rotation: glam::DQuat,
    /// Whether its facets feel the air (organs carried along only add mass and contacts).
    pub aerodynamic: bool,
}

impl RigidShell {
    /// Several shells as one rigid body (a fused corolla, a whole flower), in the frame the
    /// parts' maps lead into: masses, area moments and inertias summed by the parallel-axis
    /// theorem, facets and contact vertices carried over, the largest chord error and margin.
    pub fn compound(parts: &[Part]) -> RigidShell {
        let mass: f64 = parts.iter().map(|p| p.shell.mass).sum();
        let centre = |p: &Part| p.translation + p.rotation * p.shell.centre_of_mass;
        let com = parts
            .iter()
            .map(|p| centre(p) * p.shell.mass)
            .sum::<DVec3>()
            / mass;
        let (mut inertia, mut second) = (DMat3::ZERO, DMat3::ZERO);
        let (mut facets, mut vertices) = (Vec::new(), Vec::new());
        let (mut area, mut normal_sum, mut air_area) = (0.0, DVec3::ZERO, 0.0);
        for p in parts {
            let r = DMat3::from_quat(p.rotation);
            let d = centre(p) - com;
            let shift = DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer(d, d);
            inertia += r * p.shell.inertia * r.transpose() + shift * p.shell.mass;
            second += r * p.shell.area_second_moment * r.transpose() + outer(d, d) * p.shell.area;
            area += p.shell.area;
            vertices.extend(p.shell.vertices.iter().map(|v| p.rotation * *v + d));
            if p.aerodynamic {
                normal_sum += p.rotation * p.shell.mean_normal * p.shell.area;
                air_area += p.shell.area;
                facets.extend(p.shell.facets.iter().map(|f| Facet {
                    centroid: p.rotation * f.centroid + d,
                    normal: p.rotation * f.normal,
                    area: f.area,
                }));
            }
        }
        let (columns, clusters) = vertex_index(&vertices);
        let widest =
            |f: fn(&RigidShell) -> f64| parts.iter().map(|p| f(p.shell)).fold(0.0, f64::max);
        RigidShell {
            mass,
            area,
            centre_of_mass: com,
            inertia,
            facets,
            bounding_radius: vertices.iter().map(|v| v.length()).fold(0.0, f64::max),
            vertices,
            columns,
            clusters,
            mean_normal: normal_sum.normalize_or(DVec3::Y),
            equivalent_radius: (air_area / std::f64::consts::PI).sqrt(),
            contact_margin: widest(|s| s.contact_margin),
            chord_error_m: widest(|s| s.chord_error_m),
            area_second_moment: second,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::Vec3;

    /// A flat w × h rectangle in the XZ plane, cut into n × n quads, off the origin (so that
    /// centre-of-mass handling shows).
    pub fn plate(w: f32, h: f32, n: usize) -> Surface {
        let mut s = Surface::flat_plate(w, h, n);
        for p in &mut s.positions {
            *p += Vec3::new(0.3, 0.1, -0.2);
        }
        s
    }

    #[test]
    fn symmetric_square_root_squares_back() {
        let m = DMat3::from_cols(
            DVec3::new(4.0, 1.0, 0.5),
            DVec3::new(1.0, 3.0, 0.2),
            DVec3::new(0.5, 0.2, 0.1),
        );
        let r = sqrt_spd(&m);
        assert!((r * r - m).to_cols_array().iter().all(|x| x.abs() < 1e-9));
        let i = inv_sqrt_spd(&m) * r;
        assert!((i - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .all(|x| x.abs() < 1e-6));
    }

    #[test]
    fn rectangle_has_the_textbook_inertia() {
        let (w, h, sigma) = (0.04, 0.02, 0.1);
        let shell = RigidShell::new(&plate(w, h, 6), sigma);
        let m = sigma * (w * h) as f64;
        assert!(
            (shell.mass / m - 1.0).abs() < 1e-5,
            "f32 vertices: {} vs {m}",
            shell.mass
        );
        assert!((shell.centre_of_mass - DVec3::new(0.3, 0.1, -0.2)).length() < 1e-7);
        let (w, h) = (w as f64, h as f64);
        // Thin plate in XZ: I_xx = m h²/12, I_zz = m w²/12, I_yy = m (w² + h²)/12.
        let want = DVec3::new(
            m * h * h / 12.0,
            m * (w * w + h * h) / 12.0,
            m * w * w / 12.0,
        );
        let got = DVec3::new(
            shell.inertia.x_axis.x,
            shell.inertia.y_axis.y,
            shell.inertia.z_axis.z,
        );
        assert!(
            (got - want).length() < 1e-5 * want.length(),
            "{got:?} vs {want:?}"
        );
        assert!(shell.inertia.x_axis.y.abs() < 1e-15 && shell.inertia.x_axis.z.abs() < 1e-15);
        assert!((shell.mean_normal.y.abs() - 1.0).abs() < 1e-12);
    }
}
