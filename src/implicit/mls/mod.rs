//! The MLS implicit surface of a triangle mesh (docs/DESIGN.md Sec. 4.1, 4.1b) and its analytic
//! derivatives.
//!
//! Samples follow the surface, not the triangle list: each triangle of positive rest area is
//! split by longest-edge bisection until every piece's longest edge is at most the local
//! target spacing (see [`ImplicitSurface::new`]); each piece (leaf) is one sample s, at fixed
//! barycentric coordinates `beta_s` of its parent triangle t(s) (so it follows the deforming
//! triangle), with the parent's current unit normal n_s, its rest area A_s as weight and its
//! own radius R_s (radius_multiplier x the leaf's largest centroid-to-vertex distance at
//! rest). With `d_s = q - s`, `psi_s = n_s . d_s`, `u_s = |d_s|^2 / R_s^2`, the unit-radius
//! kernel k (see [`kernel`](super::kernel)), `w_s = A_s k(u_s)` and `W = sum_s w_s`:
//!
//! ```text
//! phi      = sum_s w_s psi_s / W
//! grad phi = sum_s [ grad w_s (psi_s - phi) + w_s n_s ] / W,     grad w_s = A_s k'(u_s) 2 d_s / R_s^2
//! hess phi = ( sum_s [ hess w_s (psi_s - phi) + grad w_s n_s^T + n_s grad w_s^T ]
//!              - grad W grad phi^T - grad phi grad W^T ) / W
//! dphi/ds    = -[ grad w_s (psi_s - phi) + w_s n_s ] / W        (s = sum_k beta_sk x_k)
//! dphi/dn_s  = w_s d_s / W,   n_s = m / |m|,  m = (b - a) x (c - a) of the parent
//! dphi/da    = sum_{s in t} [ beta_sa dphi/ds + u_s x (c - b) ],   u_s = (I - n n^T) dphi/dn_s / |m|
//! ```
//!
//! (and cyclically for b, c). Sums are accumulated relative to the first neighbour's `psi`
//! so that a flat neighbourhood gives the plane distance to round-off.

use std::sync::OnceLock;

use super::bvh::Bvh;
use super::grid::PointGrid;
use super::kernel::{Kernel, KernelParams};
#[cfg(doc)]
use super::sampling::SAMPLE_BUDGET_EXTRA;
use super::sampling::{area_normal, rest_samples, RestSamples};
use crate::math::Vec3;

mod derivatives;
mod query;

/// The smooth MLS potential of a triangle mesh: `phi < 0` inside, `> 0` outside (for a closed
/// mesh whose triangles are counter-clockwise seen from outside), approximately the signed
/// distance near the surface.
///
/// Samples are numbered `0..sample_count()`, grouped by parent triangle in triangle order.
/// A triangle of zero rest area carries none; a triangle whose current area is zero (or
/// round-off) contributes none of its samples until it has an area again. Radii and area
/// weights are fixed at construction.
///
/// Cheap to share between threads: every query takes `&self` and allocates nothing.
#[derive(Clone)]
pub struct ImplicitSurface {
    params: KernelParams,
    /// The kernel at unit radius (evaluated at `u = r^2 / R_s^2`).
    kernel: Kernel,
    cells_per_radius: u32,
    /// A sheet seen from both sides: each sample's normal turned to face the query.
    two_sided: bool,
    triangles: Vec<[u32; 3]>,
    positions: Vec<Vec3>,
    /// Per triangle (current): unit normal (zero when degenerate) and |area normal| (0 then).
    normals: Vec<Vec3>,
    area2: Vec<f64>,
    /// Per triangle: its samples are `first[t]..first[t + 1]`.
    first: Vec<u32>,
    /// Per sample, fixed: parent triangle, barycentric coordinates, radius R_s (m), area
    /// weight (rest area over the largest rest leaf area), radius class.
    parent: Vec<u32>,
    beta: Vec<[f64; 3]>,
    radius: Vec<f64>,
    weight: Vec<f64>,
    class: Vec<u8>,
    /// The largest of `radius` (m; 0 without samples): asked for per contact point and
    /// pass, so kept rather than recomputed over every sample.
    max_radius: f64,
    /// Per sample (current): position.
    spos: Vec<Vec3>,
    /// Samples whose parent currently has a normal, ascending.
    active: Vec<u32>,
    /// One grid per radius class (radii within a factor 2), cell = the class's largest radius.
    classes: Vec<Class>,
    /// Sample data in grid order, classes one after the other (slot -> ...).
    srec: Vec<SampleRec>,
    srad: Vec<f64>,
    sid: Vec<u32>,
    /// The grid rebuild's scratch: per radius class its active samples, and their positions
    /// (room for every sample of the class, reserved at construction).
    members: Vec<Vec<u32>>,
    pts: Vec<Vec3>,
    /// Built on the first query with an empty neighbourhood after construction or `update`.
    background: OnceLock<Bvh>,
}

/// The samples of one radius class.
#[derive(Clone, Debug, Default)]
struct Class {
    /// Largest radius of the class (m).
    rmax: f64,
    grid: PointGrid,
    /// First slot of the class in `srec`.
    offset: usize,
}

impl std::fmt::Debug for ImplicitSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImplicitSurface")
            .field("params", &self.params)
            .field("largest radius", &self.radius())
            .field("triangles", &self.triangles.len())
            .field("samples", &self.parent.len())
            .field("radius classes", &self.radius_class_count())
            .finish()
    }
}

/// A sample in grid order: position, unit normal, 1 / R_s^2 and area weight (one cache line).
#[derive(Clone, Copy, Debug)]
pub(super) struct SampleRec {
    p: Vec3,
    n: Vec3,
    inv_r2: f64,
    a: f64,
}

/// A caller-side sum over the neighbourhood, shared by the potential and its gradient.
pub(super) struct Sums {
    psi_ref: f64,
    w: f64,
    wpsi: f64,
    gw: Vec3,
    gpsi: Vec3,
    wn: Vec3,
}

impl ImplicitSurface {
    /// Builds the surface from the rest mesh. `triangles` must index `positions` (validated by
    /// the caller, e.g. [`TriMesh`](crate::mesh::TriMesh)).
    ///
    /// Samples: each triangle t of positive area is split by longest-edge bisection until
    /// every piece's longest edge is <= `h_t = min(longest edge of t, D / 32)`, D the rest
    /// bounding-box diagonal of t's connected component (a well-shaped mesh finer than D / 32
    /// keeps one sample per triangle, at its centroid). Each piece is a sample with radius
    /// `R_s = radius_multiplier x` its largest centroid-to-vertex distance and its rest area
    /// as weight. At most [`SAMPLE_BUDGET_EXTRA`] samples beyond one per triangle: over it,
    /// the cap D / 32 is doubled (for every component) until the samples fit. A triangle that
    /// repeats an earlier one with the same orientation carries no sample (it would count
    /// twice); [`ContactSurface::new`](crate::contact::ContactSurface::new) refuses a triangle
    /// repeated with the opposite orientation.
    ///
    /// Panics when `radius_multiplier` or `tolerance` is not positive and finite. Aborts
    /// like any `Vec` when the allocator refuses; [`ImplicitSurface::try_new`] reports that.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], params: KernelParams) -> ImplicitSurface {
        Self::try_new(positions, triangles, params).unwrap_or_else(|_| {
            std::alloc::handle_alloc_error(std::alloc::Layout::array::<Vec3>(positions.len().max(1)).expect("a layout"))
        })
    }

    /// [`ImplicitSurface::new`], with `OutOfMemory` when the samples, their grids or the
    /// room the later updates need (reserved here, so that [`ImplicitSurface::update`]
    /// allocates nothing) do not fit.
    pub fn try_new(positions: &[Vec3], triangles: &[[u32; 3]], params: KernelParams) -> crate::error::Result<Self> {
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
        let RestSamples { first, parent, beta, radius, weight, class } =
            rest_samples(positions, triangles, params.radius_multiplier)?;
        let max_radius = radius.iter().fold(0.0f64, |m, &r| m.max(r));
        let mut me = ImplicitSurface {
            params,
            kernel: Kernel::new(&params, 1.0),
            cells_per_radius: 1,
            two_sided: false,
            triangles: crate::alloc::copy(triangles, "the surface's triangles")?,
            positions: Vec::new(),
            normals: Vec::new(),
            area2: Vec::new(),
            first,
            parent,
            beta,
            radius,
            weight,
            class,
            max_radius,
            spos: Vec::new(),
            active: Vec::new(),
            classes: Vec::new(),
            srec: Vec::new(),
            srad: Vec::new(),
            sid: Vec::new(),
            members: Vec::new(),
            pts: Vec::new(),
            background: OnceLock::new(),
        };
        me.reserve(positions.len())?;
        me.update(positions);
        Ok(me)
    }

    /// Room for every buffer [`ImplicitSurface::update`] fills, so that it allocates
    /// nothing (the background search, built on demand, aside).
    fn reserve(&mut self, vertices: usize) -> crate::error::Result<()> {
        use crate::alloc::reserve;
        let (nt, ns) = (self.triangles.len(), self.parent.len());
        reserve(&mut self.positions, vertices, "the surface's positions")?;
        reserve(&mut self.normals, nt, "the surface's normals")?;
        reserve(&mut self.area2, nt, "the surface's areas")?;
        reserve(&mut self.spos, ns, "the sample positions")?;
        reserve(&mut self.active, ns, "the active samples")?;
        reserve(&mut self.srec, ns, "the samples in grid order")?;
        reserve(&mut self.srad, ns, "the samples in grid order")?;
        reserve(&mut self.sid, ns, "the samples in grid order")?;
        let nclass = self.class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
        let mut size = crate::alloc::filled(nclass, 0usize, "the radius classes")?;
        self.class.iter().for_each(|&c| size[c as usize] += 1);
        reserve(&mut self.members, nclass, "the radius classes")?;
        reserve(&mut self.classes, nclass, "the radius classes")?;
        for &n in &size {
            self.members.push(crate::alloc::vec_with_capacity(n, "the radius classes' samples")?);
            let mut class = Class::default();
            class.grid.reserve(n)?;
            self.classes.push(class);
        }
        reserve(&mut self.pts, size.iter().copied().max().unwrap_or(0), "the radius classes' positions")
    }

    /// Moves the surface (same topology, same vertex count, finite positions): recomputes
    /// sample positions and normals and rebuilds the neighbour grids. Radii and weights are
    /// unchanged. A triangle's samples drop out while its area is zero.
    pub fn update(&mut self, positions: &[Vec3]) {
        if !self.positions.is_empty() {
            assert_eq!(positions.len(), self.positions.len(), "update: vertex count changed");
        }
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        let nt = self.triangles.len();
        self.normals.resize(nt, Vec3::zeros());
        self.area2.resize(nt, 0.0);
        self.spos.resize(self.parent.len(), Vec3::zeros());
        self.active.clear();
        for (t, tri) in self.triangles.iter().enumerate() {
            let x = tri.map(|i| positions[i as usize]);
            let (m, len, ok) = area_normal(&x[0], &x[1], &x[2]);
            let range = self.first[t] as usize..self.first[t + 1] as usize;
            for s in range.clone() {
                let b = self.beta[s];
                self.spos[s] = x[0] * b[0] + x[1] * b[1] + x[2] * b[2];
            }
            if ok && !range.is_empty() {
                self.normals[t] = m / len;
                self.area2[t] = len;
                self.active.extend(range.map(|s| s as u32));
            } else {
                self.normals[t] = Vec3::zeros();
                self.area2[t] = 0.0;
            }
        }
        self.rebuild_grid();
        self.background = OnceLock::new();
    }

    fn rebuild_grid(&mut self) {
        let nclass = self.class.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
        let mut members = std::mem::take(&mut self.members);
        members.resize_with(nclass, Vec::new);
        members.iter_mut().for_each(|m| m.clear());
        for &s in &self.active {
            members[self.class[s as usize] as usize].push(s);
        }
        let mut classes = std::mem::take(&mut self.classes);
        classes.resize_with(nclass, Class::default);
        self.srec.clear();
        self.srad.clear();
        self.sid.clear();
        let mut pts = std::mem::take(&mut self.pts);
        for (class, list) in classes.iter_mut().zip(&members) {
            class.rmax = list.iter().fold(0.0f64, |m, &s| m.max(self.radius[s as usize]));
            class.offset = self.srec.len();
            pts.clear();
            pts.extend(list.iter().map(|&s| self.spos[s as usize]));
            let cell = if class.rmax > 0.0 { class.rmax / self.cells_per_radius as f64 } else { 1.0 };
            class.grid.rebuild(&pts, cell);
            for &i in class.grid.order() {
                let s = list[i as usize] as usize;
                let r = self.radius[s];
                self.srec.push(SampleRec {
                    p: self.spos[s],
                    n: self.normals[self.parent[s] as usize],
                    inv_r2: 1.0 / (r * r),
                    a: self.weight[s],
                });
                self.srad.push(r);
                self.sid.push(s as u32);
            }
        }
        // a class without samples stays (with its grid's room, for when its samples come
        // back); its empty grid visits nothing
        self.classes = classes;
        self.members = members;
        self.pts = pts;
    }

    /// Makes the potential that of a sheet with two sides (a shell): each sample's plane
    /// distance is taken from the side of the query, `psi_s = |n_s . (q - s)|` (its normal
    /// turned to face q), and the background is the unsigned distance to the closest
    /// sample. So phi >= 0 on both sides, and between two layers of a folded sheet it is
    /// the weighted mean of the distances to them, not a cancelling sum of opposite signs.
    /// Smooth except where q lies in a sample's tangent plane (never for a point kept off
    /// a locally flat sheet). The derivatives follow with `n_s` replaced by the facing one.
    pub fn set_two_sided(&mut self, on: bool) {
        self.two_sided = on;
    }

    /// Whether the surface is a two-sided sheet ([`ImplicitSurface::set_two_sided`]).
    pub fn is_two_sided(&self) -> bool {
        self.two_sided
    }

    /// Grid cells per class radius (default 1: a ball query scans 3 x 3 x 3 cells as 9 rows
    /// per class; 2 scans 5 x 5 x 5 smaller cells). For benchmarking; results do not depend
    /// on it beyond round-off in the summation order.
    #[doc(hidden)]
    pub fn set_cells_per_radius(&mut self, k: u32) {
        self.cells_per_radius = k.max(1);
        self.rebuild_grid();
    }

    /// The largest sample radius max R_s (m); 0 without samples.
    pub fn radius(&self) -> f64 {
        self.max_radius
    }

    /// The largest sample radius over radius_multiplier (m): the largest centroid-to-vertex
    /// distance of a sample's leaf at rest.
    pub fn base_radius(&self) -> f64 {
        self.radius() / self.params.radius_multiplier
    }

    /// The number of radius classes (grids) the neighbour search visits.
    pub fn radius_class_count(&self) -> usize {
        self.classes.iter().filter(|c| c.rmax > 0.0).count()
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

    /// The number of samples (fixed at construction; see [`new`](Self::new)).
    pub fn sample_count(&self) -> usize {
        self.parent.len()
    }

    /// The samples of triangle t: `samples_of(t)` is a range of sample indices (empty for a
    /// zero-area or duplicated triangle).
    pub fn samples_of(&self, t: u32) -> std::ops::Range<u32> {
        self.first[t as usize]..self.first[t as usize + 1]
    }

    /// The unit normal of sample s (its parent triangle's, current); zero while the parent
    /// has no area.
    pub fn sample_normal(&self, s: u32) -> Vec3 {
        self.normals[self.parent[s as usize] as usize]
    }

    /// The current position of sample s: `sum_k beta_k x_k` over its parent's vertices.
    pub fn sample_position(&self, s: u32) -> Vec3 {
        self.spos[s as usize]
    }

    /// The parent triangle of sample s.
    pub fn sample_triangle(&self, s: u32) -> u32 {
        self.parent[s as usize]
    }

    /// The fixed barycentric coordinates of sample s in its parent triangle (summing to 1).
    pub fn sample_beta(&self, s: u32) -> [f64; 3] {
        self.beta[s as usize]
    }

    /// The radius R_s of sample s (m, fixed).
    pub fn sample_radius(&self, s: u32) -> f64 {
        self.radius[s as usize]
    }

    /// The area weight A_s of sample s (its rest area over the largest sample's rest area).
    pub fn sample_area_weight(&self, s: u32) -> f64 {
        self.weight[s as usize]
    }

    /// Whether sample s currently contributes (its parent has an area).
    pub fn sample_active(&self, s: u32) -> bool {
        self.area2[self.parent[s as usize] as usize] > 0.0
    }

    /// Whether triangle t currently carries samples.
    pub fn has_sample(&self, t: u32) -> bool {
        self.area2[t as usize] > 0.0
    }

    /// The weight of sample s at squared distance `r2 < R_s^2` and its radial factor:
    /// `(w, a)` with `grad_q w = a (q - s)`. Exposed for benchmarks and cross-checks.
    #[doc(hidden)]
    #[inline]
    pub fn sample_weight_grad(&self, s: u32, r2: f64) -> (f64, f64) {
        let s = s as usize;
        let inv_r2 = 1.0 / (self.radius[s] * self.radius[s]);
        let (w, a) = self.kernel.weight_grad(r2 * inv_r2);
        (self.weight[s] * w, self.weight[s] * a * inv_r2)
    }
}
