//! The MLS implicit surface of a triangle mesh (DESIGN Sec. 4.1) and its analytic derivatives.
//!
//! With samples s (triangle centroids, unit normals n_s), `d_s = q - s`, `psi_s = n_s . d_s`,
//! weights `w_s = w(|d_s|)` (see [`kernel`](super::kernel)) and `W = sum_s w_s`:
//!
//! ```text
//! phi      = sum_s w_s psi_s / W
//! grad phi = sum_s [ grad w_s (psi_s - phi) + w_s n_s ] / W
//! hess phi = ( sum_s [ hess w_s (psi_s - phi) + grad w_s n_s^T + n_s grad w_s^T ]
//!              - grad W grad phi^T - grad phi grad W^T ) / W
//! dphi/ds    = -[ grad w_s (psi_s - phi) + w_s n_s ] / W        (s = (a + b + c) / 3)
//! dphi/dn_s  = w_s d_s / W,   n_s = m / |m|,  m = (b - a) x (c - a)
//! dphi/da    = dphi/ds / 3 + u x (c - b),   u = (I - n n^T) dphi/dn_s / |m|   (and cyclically)
//! ```
//!
//! Sums are accumulated relative to the first neighbour's `psi` so that a flat neighbourhood
//! gives the plane distance to round-off.

use std::sync::OnceLock;

use rayon::prelude::*;

use super::bvh::Bvh;
use super::grid::PointGrid;
use super::kernel::{Kernel, KernelParams};
use crate::math::{Mat3, Vec3};

/// Batch queries are split into parallel tasks of at least this many points.
pub(crate) const BATCH_MIN_LEN: usize = 256;

/// The smooth MLS potential of a triangle mesh: `phi < 0` inside, `> 0` outside (for a closed
/// mesh whose triangles are counter-clockwise seen from outside), approximately the signed
/// distance near the surface.
///
/// A sample is the centroid of a triangle with positive area; sample indices are triangle
/// indices (a zero-area triangle has none, and its [`sample_normal`](Self::sample_normal) is
/// zero). The kernel radius R is fixed at construction.
///
/// Cheap to share between threads: every query takes `&self` and allocates nothing.
#[derive(Clone)]
pub struct ImplicitSurface {
    params: KernelParams,
    kernel: Kernel,
    base_radius: f64,
    cells_per_radius: u32,
    triangles: Vec<[u32; 3]>,
    positions: Vec<Vec3>,
    /// Per triangle: centroid, unit normal (zero without sample), |area normal| (0 without).
    centroids: Vec<Vec3>,
    normals: Vec<Vec3>,
    area2: Vec<f64>,
    /// Triangles that carry a sample, ascending.
    samples: Vec<u32>,
    grid: PointGrid,
    /// Sample data in grid order (slot -> ...).
    srec: Vec<SampleRec>,
    sid: Vec<u32>,
    /// Built on the first query with an empty neighbourhood after construction or `update`.
    background: OnceLock<Bvh>,
}

impl std::fmt::Debug for ImplicitSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImplicitSurface")
            .field("params", &self.params)
            .field("radius", &self.kernel.radius())
            .field("triangles", &self.triangles.len())
            .field("samples", &self.samples.len())
            .finish()
    }
}

/// The sample of a triangle: (centroid, area normal m, |m|, sample?).
#[inline]
fn triangle_sample(a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, Vec3, f64, bool) {
    let m = (b - a).cross(&(c - a));
    let len = m.norm();
    let lmax2 = (b - a).norm_squared().max((c - b).norm_squared()).max((a - c).norm_squared());
    // Below this the normal is round-off: no sample.
    let ok = len > 1e-14 * lmax2 && len.is_finite();
    ((a + b + c) / 3.0, m, len, ok)
}

/// A sample in grid order: centroid and unit normal side by side (one cache line pair).
#[derive(Clone, Copy, Debug)]
struct SampleRec {
    p: Vec3,
    n: Vec3,
}

/// A caller-side sum over the neighbourhood, shared by the potential and its gradient.
struct Sums {
    psi_ref: f64,
    w: f64,
    wpsi: f64,
    gw: Vec3,
    gpsi: Vec3,
    wn: Vec3,
}

/// The base kernel radius of a mesh (m): the largest centroid-to-vertex distance over the
/// triangles that carry a sample (positive area); 0 if none does.
pub fn base_radius(positions: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    let mut r: f64 = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let (s, _, _, ok) = triangle_sample(&a, &b, &c);
        if ok {
            r = r.max((a - s).norm()).max((b - s).norm()).max((c - s).norm());
        }
    }
    r
}

impl ImplicitSurface {
    /// Builds the surface from the rest mesh. `triangles` must index `positions` (validated by
    /// the caller, e.g. [`TriMesh`](crate::mesh::TriMesh)). R = `radius_multiplier` times the
    /// largest centroid-to-vertex distance over the triangles that carry a sample.
    ///
    /// Panics when `radius_multiplier` or `tolerance` is not positive and finite.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], params: KernelParams) -> ImplicitSurface {
        assert!(
            params.radius_multiplier > 0.0 && params.radius_multiplier.is_finite(),
            "radius_multiplier must be > 0, got {}",
            params.radius_multiplier
        );
        assert!(
            params.tolerance > 0.0 && params.tolerance.is_finite(),
            "tolerance must be > 0, got {}",
            params.tolerance
        );
        let base_radius = base_radius(positions, triangles);
        let radius = params.radius_multiplier * base_radius;
        let mut me = ImplicitSurface {
            params,
            kernel: Kernel::new(&params, radius),
            base_radius,
            cells_per_radius: 1,
            triangles: triangles.to_vec(),
            positions: Vec::new(),
            centroids: Vec::new(),
            normals: Vec::new(),
            area2: Vec::new(),
            samples: Vec::new(),
            grid: PointGrid::default(),
            srec: Vec::new(),
            sid: Vec::new(),
            background: OnceLock::new(),
        };
        me.update(positions);
        me
    }

    /// Moves the surface (same topology, same vertex count, finite positions): recomputes
    /// samples and normals and rebuilds the neighbour grid. R is unchanged. A triangle gains or loses its sample
    /// as its area becomes positive or zero.
    pub fn update(&mut self, positions: &[Vec3]) {
        if !self.positions.is_empty() {
            assert_eq!(positions.len(), self.positions.len(), "update: vertex count changed");
        }
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        let nt = self.triangles.len();
        self.centroids.resize(nt, Vec3::zeros());
        self.normals.resize(nt, Vec3::zeros());
        self.area2.resize(nt, 0.0);
        self.samples.clear();
        for (t, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            let (s, m, len, ok) = triangle_sample(&a, &b, &c);
            self.centroids[t] = s;
            if ok {
                self.normals[t] = m / len;
                self.area2[t] = len;
                self.samples.push(t as u32);
            } else {
                self.normals[t] = Vec3::zeros();
                self.area2[t] = 0.0;
            }
        }
        self.rebuild_grid();
        self.background = OnceLock::new();
    }

    fn rebuild_grid(&mut self) {
        let pts: Vec<Vec3> = self.samples.iter().map(|&t| self.centroids[t as usize]).collect();
        let radius = self.kernel.radius();
        let cell = if radius > 0.0 { radius / self.cells_per_radius as f64 } else { 1.0 };
        self.grid.rebuild(&pts, cell);
        self.srec.clear();
        self.sid.clear();
        for &i in self.grid.order() {
            let t = self.samples[i as usize];
            self.srec.push(SampleRec { p: pts[i as usize], n: self.normals[t as usize] });
            self.sid.push(t);
        }
    }

    /// Grid cells per kernel radius (default 1: a ball query scans 3 x 3 x 3 cells as 9 rows;
    /// 2 scans 5 x 5 x 5 smaller cells). For benchmarking; results do not depend on it
    /// beyond round-off in the summation order.
    #[doc(hidden)]
    pub fn set_cells_per_radius(&mut self, k: u32) {
        self.cells_per_radius = k.max(1);
        self.rebuild_grid();
    }

    /// The kernel radius R.
    pub fn radius(&self) -> f64 {
        self.kernel.radius()
    }

    /// The base radius (R / radius_multiplier), from the rest mesh.
    pub fn base_radius(&self) -> f64 {
        self.base_radius
    }

    pub fn params(&self) -> &KernelParams {
        &self.params
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The current vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The number of samples (triangles with positive area).
    pub fn sample_count(&self) -> usize {
        self.samples.len()
    }

    /// The unit normal of sample (triangle) s; zero when the triangle has no sample.
    pub fn sample_normal(&self, s: u32) -> Vec3 {
        self.normals[s as usize]
    }

    /// The position (centroid) of sample (triangle) s.
    pub fn sample_position(&self, s: u32) -> Vec3 {
        self.centroids[s as usize]
    }

    /// Whether triangle s carries a sample.
    pub fn has_sample(&self, s: u32) -> bool {
        self.area2[s as usize] > 0.0
    }

    /// The kernel weight and its radial factor at squared distance `r2 < R^2` from a sample:
    /// `(w, a)` with `grad_q w = a (q - s)`. Exposed for benchmarks and cross-checks.
    #[doc(hidden)]
    #[inline]
    pub fn kernel_weight_grad(&self, r2: f64) -> (f64, f64) {
        self.kernel.weight_grad(r2)
    }

    #[inline]
    fn for_each_neighbour(&self, q: &Vec3, mut f: impl FnMut(usize, &Vec3, Vec3, f64)) {
        let r2max = self.kernel.radius2();
        let srec = &self.srec[..];
        self.grid.for_each_range(q, self.kernel.radius(), |lo, hi| {
            for (k, rec) in srec[lo..hi].iter().enumerate() {
                let d = q - rec.p;
                let r2 = d.norm_squared();
                if r2 < r2max {
                    f(lo + k, &rec.n, d, r2);
                }
            }
        });
    }

    /// Whether some sample lies within R of q: only such points are constrained.
    pub fn has_neighbours(&self, q: &Vec3) -> bool {
        self.has_neighbours_within(q, 0.0)
    }

    /// Whether some sample lies within R + `margin` of q (a caller inflating the search by
    /// how far points and samples move in a step, `|v| h`).
    pub fn has_neighbours_within(&self, q: &Vec3, margin: f64) -> bool {
        let rho = self.kernel.radius() + margin.max(0.0);
        let r2max = rho * rho;
        let mut found = false;
        self.grid.for_each_range(q, rho, |lo, hi| {
            if !found {
                found = self.srec[lo..hi].iter().any(|rec| (q - rec.p).norm_squared() < r2max);
            }
        });
        found
    }

    /// The samples (triangle indices) within R + `margin` of q, in a fixed order (`out` is
    /// cleared first).
    pub fn samples_within(&self, q: &Vec3, margin: f64, out: &mut Vec<u32>) {
        out.clear();
        let rho = self.kernel.radius() + margin.max(0.0);
        let r2max = rho * rho;
        self.grid.for_each_range(q, rho, |lo, hi| {
            for slot in lo..hi {
                if (q - self.srec[slot].p).norm_squared() < r2max {
                    out.push(self.sid[slot]);
                }
            }
        });
    }

    /// The closest sample to q: (triangle index, q - centroid). `None` without samples.
    pub fn closest_sample(&self, q: &Vec3) -> Option<(u32, Vec3)> {
        let bvh = self.background.get_or_init(|| {
            Bvh::build(self.samples.iter().map(|&t| {
                let c = self.centroids[t as usize];
                (t, c, c)
            }))
        });
        bvh.nearest(q, f64::INFINITY, |t| (q - self.centroids[t as usize]).norm_squared())
            .map(|(t, _)| (t, q - self.centroids[t as usize]))
    }

    /// phi where there is no closest sample: `+inf` without samples, else (a NaN or
    /// infinite query) NaN.
    fn no_background(&self) -> f64 {
        if self.samples.is_empty() {
            f64::INFINITY
        } else {
            f64::NAN
        }
    }

    /// Background potential: (triangle, sign, q - c, |q - c|).
    fn background(&self, q: &Vec3) -> Option<(u32, f64, Vec3, f64)> {
        let (t, d) = self.closest_sample(q)?;
        let sign = if self.normals[t as usize].dot(&d) >= 0.0 { 1.0 } else { -1.0 };
        Some((t, sign, d, d.norm()))
    }

    #[inline]
    fn sums_grad(&self, q: &Vec3) -> Option<Sums> {
        let mut s =
            Sums { psi_ref: f64::NAN, w: 0.0, wpsi: 0.0, gw: Vec3::zeros(), gpsi: Vec3::zeros(), wn: Vec3::zeros() };
        let mut first = true;
        self.for_each_neighbour(q, |_, n, d, r2| {
            let n = *n;
            let psi = n.dot(&d);
            if first {
                s.psi_ref = psi;
                first = false;
            }
            let dp = psi - s.psi_ref;
            let (w, a) = self.kernel.weight_grad(r2);
            s.w += w;
            s.wpsi += w * dp;
            s.gw += a * d;
            s.gpsi += (a * dp) * d;
            s.wn += w * n;
        });
        (s.w > 0.0).then_some(s)
    }

    /// The potential phi(q). Beyond the kernel support: the signed distance to the closest
    /// sample. Without any sample: `+inf` (and zero derivatives). A non-finite q gives NaN.
    pub fn potential(&self, q: &Vec3) -> f64 {
        let mut first = true;
        let mut psi_ref = 0.0;
        let mut sw = 0.0;
        let mut swp = 0.0;
        self.for_each_neighbour(q, |_, n, d, r2| {
            let psi = n.dot(&d);
            if first {
                psi_ref = psi;
                first = false;
            }
            let w = self.kernel.weight(r2);
            sw += w;
            swp += w * (psi - psi_ref);
        });
        if sw > 0.0 {
            // the same operations as potential_gradient: bitwise the same phi
            let inv = 1.0 / sw;
            return psi_ref + swp * inv;
        }
        match self.background(q) {
            Some((_, sign, _, r)) => sign * r,
            None => self.no_background(),
        }
    }

    /// phi and its gradient with respect to q.
    pub fn potential_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        if let Some(s) = self.sums_grad(q) {
            let inv = 1.0 / s.w;
            let dphi = s.wpsi * inv;
            let g = (s.gpsi - dphi * s.gw + s.wn) * inv;
            return (s.psi_ref + dphi, g);
        }
        match self.background(q) {
            Some((_, sign, d, r)) => (sign * r, d * (sign / r)),
            None => (self.no_background(), Vec3::zeros()),
        }
    }

    /// phi, its gradient and its Hessian with respect to q.
    pub fn potential_hessian(&self, q: &Vec3) -> (f64, Vec3, Mat3) {
        let Some(s) = self.sums_grad(q) else {
            return match self.background(q) {
                Some((_, sign, d, r)) => {
                    let u = d / r;
                    (sign * r, u * sign, (Mat3::identity() - u * u.transpose()) * (sign / r))
                }
                None => (self.no_background(), Vec3::zeros(), Mat3::zeros()),
            };
        };
        let inv = 1.0 / s.w;
        let dphi = s.wpsi * inv;
        let phi = s.psi_ref + dphi;
        let g = (s.gpsi - dphi * s.gw + s.wn) * inv;
        let mut diag = 0.0;
        let mut h = Mat3::zeros();
        self.for_each_neighbour(q, |_, n, d, r2| {
            let n = *n;
            let (_, a, b) = self.kernel.weight_hess(r2);
            let e = n.dot(&d) - phi;
            diag += a * e;
            let gw = a * d;
            // b e d d^T + gw (n - g)^T + n gw^T  (the -g gw^T half of -(gW g^T + g gW^T) per sample)
            h += (b * e) * d * d.transpose() + gw * (n - g).transpose() + n * gw.transpose() - g * gw.transpose();
        });
        h[(0, 0)] += diag;
        h[(1, 1)] += diag;
        h[(2, 2)] += diag;
        h *= inv;
        // symmetric by construction; remove the round-off asymmetry
        let h = (h + h.transpose()) * 0.5;
        (phi, g, h)
    }

    /// d phi(q) / d x_v for each surface vertex v that phi(q) depends on, as (vertex, gradient)
    /// pairs sorted by vertex, each vertex once (`out` is cleared first). Vertex indices are
    /// indices into the positions given to [`new`](Self::new) / [`update`](Self::update).
    ///
    /// With a non-empty neighbourhood: through the centroids (1/3 each) and the unit normals
    /// of the neighbourhood's triangles. With an empty one: the background's dependence
    /// through the closest sample's centroid, `-grad phi / 3` on each vertex of its triangle
    /// (the normal enters the background only through its sign). Without samples: empty.
    pub fn vertex_jacobian(&self, q: &Vec3, out: &mut Vec<(u32, Vec3)>) {
        self.potential_gradient_vertex_jacobian(q, out);
    }

    /// [`potential_gradient`](Self::potential_gradient) and
    /// [`vertex_jacobian`](Self::vertex_jacobian) in one neighbour search (the same values,
    /// bitwise).
    pub fn potential_gradient_vertex_jacobian(&self, q: &Vec3, out: &mut Vec<(u32, Vec3)>) -> (f64, Vec3) {
        out.clear();
        let Some(s) = self.sums_grad(q) else {
            let Some((t, sign, d, r)) = self.background(q) else {
                return (self.no_background(), Vec3::zeros());
            };
            let g = d * (sign / r);
            for &v in &self.triangles[t as usize] {
                out.push((v, g * (-1.0 / 3.0)));
            }
            out.sort_unstable_by_key(|e| e.0);
            return (sign * r, g);
        };
        let inv = 1.0 / s.w;
        let dphi = s.wpsi * inv;
        let phi = s.psi_ref + dphi;
        let grad = (s.gpsi - dphi * s.gw + s.wn) * inv;
        self.for_each_neighbour(q, |slot, n, d, r2| {
            let n = *n;
            let (w, a) = self.kernel.weight_grad(r2);
            let e = n.dot(&d) - phi;
            let gs = (a * e * d + w * n) * (-inv / 3.0);
            let t = self.sid[slot] as usize;
            let gn = d * (w * inv);
            let u = (gn - n * n.dot(&gn)) / self.area2[t];
            let [ia, ib, ic] = self.triangles[t];
            let (pa, pb, pc) = (self.positions[ia as usize], self.positions[ib as usize], self.positions[ic as usize]);
            out.push((ia, gs + u.cross(&(pc - pb))));
            out.push((ib, gs + u.cross(&(pa - pc))));
            out.push((ic, gs + u.cross(&(pb - pa))));
        });
        merge_by_vertex(out);
        (phi, grad)
    }

    /// The neighbourhood of q: (sample = triangle index, normalised weight wbar_s) pairs in a
    /// fixed order, the weights summing to 1 (`out` is cleared first). Empty neighbourhood:
    /// empty (the background is not a weighted sum).
    pub fn weights(&self, q: &Vec3, out: &mut Vec<(u32, f64)>) {
        out.clear();
        let mut sw = 0.0;
        self.for_each_neighbour(q, |slot, _, _, r2| {
            let w = self.kernel.weight(r2);
            sw += w;
            out.push((self.sid[slot], w));
        });
        if sw > 0.0 {
            let inv = 1.0 / sw;
            for e in out.iter_mut() {
                e.1 *= inv;
            }
        } else {
            out.clear();
        }
    }

    /// phi (and, if asked, its gradient) at many points, in parallel on the world's rayon
    /// pool (sequentially off one: never on rayon's global pool). Each result is computed by the single-point function, so the output is bitwise
    /// the same for any number of threads. Panics when the slice lengths differ.
    pub fn potentials(&self, qs: &[Vec3], out_phi: &mut [f64], out_grad: Option<&mut [Vec3]>) {
        assert_eq!(qs.len(), out_phi.len(), "potentials: out_phi length");
        match out_grad {
            Some(out_grad) => {
                assert_eq!(qs.len(), out_grad.len(), "potentials: out_grad length");
                // Off a world's pool: here, sequentially (never on rayon's global pool).
                if crate::parallel::inline() {
                    for ((q, p), g) in qs.iter().zip(out_phi.iter_mut()).zip(out_grad.iter_mut()) {
                        (*p, *g) = self.potential_gradient(q);
                    }
                    return;
                }
                qs.par_iter()
                    .zip(out_phi.par_iter_mut())
                    .zip(out_grad.par_iter_mut())
                    .with_min_len(BATCH_MIN_LEN)
                    .for_each(|((q, p), g)| (*p, *g) = self.potential_gradient(q));
            }
            None => {
                if crate::parallel::inline() {
                    for (q, p) in qs.iter().zip(out_phi.iter_mut()) {
                        *p = self.potential(q);
                    }
                    return;
                }
                qs.par_iter()
                    .zip(out_phi.par_iter_mut())
                    .with_min_len(BATCH_MIN_LEN)
                    .for_each(|(q, p)| *p = self.potential(q));
            }
        }
    }
}

/// Sorts (vertex, gradient) pairs by vertex and sums the duplicates, in place.
pub(crate) fn merge_by_vertex(out: &mut Vec<(u32, Vec3)>) {
    out.sort_unstable_by_key(|e| e.0);
    let mut k = 0;
    for i in 0..out.len() {
        if k > 0 && out[k - 1].0 == out[i].0 {
            let g = out[i].1;
            out[k - 1].1 += g;
        } else {
            out[k] = out[i];
            k += 1;
        }
    }
    out.truncate(k);
}
