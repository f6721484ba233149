//! The contact surfaces of a world: one per (surface body, surface model, kernel parameters),
//! shared by every pair that declares it, and moved once per change of its body's positions.
//!
//! Nothing here is state: every entry can be dropped and rebuilt from the body's rest shape
//! and the pair's parameters ([`SurfaceCache::rebuild`]), and a rebuilt entry gives the same
//! results bitwise. A deforming body's (solid, shell, kinematic mesh) surface is moved to its
//! positions by a full rebuild from the positions alone (`ContactSurface::update`), skipped
//! when they did not change. A rigid body's surface is built once in its own frame (the
//! positions it was created with) and never moved: a query at q is made at
//! `q_local = R^T (q - c) + c_body` (c, R the body's centre and rotation, `c_body` the centre
//! in the frame of the given positions) and its vectors are rotated back.
//!
//! Rollback (a failed step) does not need to copy surfaces: the next use moves a deforming
//! surface to where its body is again, and a rigid one is placed by its body's frame.

use super::surface::{ContactSurface, GuardRow, GuardSearch, Seen};
use super::{ContactPair, ContactParams, KernelKind, RowKind, SurfaceModel};
use crate::body::{Body, BodyId};
use crate::error::Result;
use crate::implicit::{ClosestPoint, ImplicitSurface, PolygonalSurface};
use crate::math::{Mat3, Vec3};
use crate::system::{DofMap, RigidTerm};

/// What identifies a shared surface: the body and every parameter the surface is built from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SurfaceKey {
    pub body: BodyId,
    pub surface: SurfaceModel,
    pub kernel: KernelKind,
    /// Bits of the kernel radius multiplier and of the kernel tolerance (f64::to_bits).
    radius_multiplier: u64,
    kernel_tolerance: u64,
}

impl SurfaceKey {
    pub fn new(body: BodyId, params: &ContactParams) -> SurfaceKey {
        SurfaceKey {
            body,
            surface: params.surface,
            kernel: params.kernel,
            radius_multiplier: params.radius_multiplier.to_bits(),
            kernel_tolerance: params.kernel_tolerance.to_bits(),
        }
    }
}

/// Where a rigid body is: world `x = c + R (p - c_body)` for a point `p` in the frame of
/// the positions it was created with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidFrame {
    /// Body to world rotation R.
    pub rotation: Mat3,
    /// Centre of mass c (m, world).
    pub center: Vec3,
    /// Centre of mass in the body frame, `c_body` (m).
    pub body_center: Vec3,
}

impl RigidFrame {
    /// World point -> body frame: `R^T (q - c) + c_body`.
    pub fn to_local(&self, q: &Vec3) -> Vec3 {
        self.rotation.tr_mul(&(q - self.center)) + self.body_center
    }

    /// Body frame point -> world: `c + R (p - c_body)` (the same arithmetic as the body's
    /// vertices, `c + R offset`).
    pub fn to_world(&self, p: &Vec3) -> Vec3 {
        self.center + self.rotation * (p - self.body_center)
    }
}

/// Where each body is at one configuration: every vertex (per body slot) and, for each
/// rigid body, its frame (`None` for the other kinds). The two must agree: a rigid body's
/// vertices at `positions` are its frame's images of its given positions.
#[derive(Clone, Copy)]
pub struct Placement<'a> {
    pub positions: &'a [Vec<Vec3>],
    pub frames: &'a [Option<RigidFrame>],
}

/// The frames of the rigid bodies at the unknowns `x` (per body slot, `None` for other
/// kinds): centre `x_c`, rotation `exp([theta]x) R0` with R0 the substep's start rotation,
/// as `system::scatter` places their vertices.
pub fn rigid_frames(bodies: &[Option<Body>], dofs: &DofMap, terms: &[RigidTerm], x: &[f64]) -> Vec<Option<RigidFrame>> {
    let mut out = vec![None; bodies.len()];
    for (nodes, term) in dofs.rigid.iter().zip(terms) {
        let Some(rigid) = bodies[nodes.slot as usize].as_ref().and_then(|b| b.rigid()) else { continue };
        let (center, theta) = nodes.read(x);
        out[nodes.slot as usize] = Some(RigidFrame {
            rotation: crate::body::rigid::rotation_of(&theta) * term.r0,
            center,
            body_center: rigid.center_body,
        });
    }
    out
}

/// One shared surface.
#[derive(Clone, Debug)]
struct Entry {
    key: SurfaceKey,
    /// What it was built with (to rebuild it).
    params: ContactParams,
    /// In the world (a deforming body), or in the body frame (a rigid body).
    surface: ContactSurface,
    /// For a rigid body: where it was last placed (`None` for a deforming body).
    frame: Option<RigidFrame>,
    rigid: bool,
}

/// The world's contact surfaces (see the module doc).
#[derive(Clone, Debug, Default)]
pub struct SurfaceCache {
    entries: Vec<Entry>,
    /// Search-structure rebuilds of deforming surfaces so far (moves to new positions).
    rebuilds: u64,
}

impl SurfaceCache {
    /// The entry for the surface of `body` (slot `id`) with `params`: the shared one if
    /// some pair declared it already, else a new one built from the body's rest shape.
    /// Errors as [`ContactSurface::new`] (nothing added).
    pub fn entry_for(&mut self, id: BodyId, body: &Body, params: &ContactParams) -> Result<u32> {
        let key = SurfaceKey::new(id, params);
        if let Some(i) = self.entries.iter().position(|e| e.key == key) {
            return Ok(i as u32);
        }
        let surface = surface_of(body, params)?;
        self.entries
            .try_reserve(1)
            .map_err(|_| crate::alloc::out_of_memory::<Entry>("the contact surface cache", self.entries.len() + 1))?;
        let rigid = body.rigid().is_some();
        self.entries.push(Entry { key, params: *params, surface, frame: None, rigid });
        Ok(self.entries.len() as u32 - 1)
    }

    /// Drops the entries after the first `len`: undoes the [`SurfaceCache::entry_for`] calls
    /// that added entries since the cache held `len` (no pair may use them).
    pub fn truncate(&mut self, len: usize) {
        self.entries.truncate(len);
    }

    /// Adds a deforming body's surface built elsewhere (in world axes), unshared.
    #[cfg(test)]
    pub(crate) fn insert(&mut self, body: BodyId, params: &ContactParams, surface: ContactSurface) -> u32 {
        self.entries.push(Entry {
            key: SurfaceKey::new(body, params),
            params: *params,
            surface,
            frame: None,
            rigid: false,
        });
        self.entries.len() as u32 - 1
    }

    /// Drops the entries no pair uses any more (after pairs or bodies were removed) and
    /// renumbers the pairs' indices.
    pub fn retain_used(&mut self, pairs: &mut [ContactPair]) {
        let mut used = vec![false; self.entries.len()];
        pairs.iter().for_each(|p| used[p.surface as usize] = true);
        let mut new_index = vec![u32::MAX; self.entries.len()];
        let mut next = 0u32;
        for (i, &u) in used.iter().enumerate() {
            if u {
                new_index[i] = next;
                next += 1;
            }
        }
        let mut i = 0;
        self.entries.retain(|_| {
            i += 1;
            used[i - 1]
        });
        pairs.iter_mut().for_each(|p| p.surface = new_index[p.surface as usize]);
    }

    /// Rebuilds every entry from its body's rest shape (after a panic may have interrupted
    /// one of its moves, leaving new positions with an old search structure). A surface was
    /// built from its rest shape once already, so this cannot fail the same way; if it
    /// fails or panics anyway the message says so.
    pub fn rebuild(&mut self, bodies: &[Option<Body>]) -> std::result::Result<(), String> {
        for entry in self.entries.iter_mut() {
            let Some(body) = &bodies[entry.key.body.index as usize] else { continue };
            match crate::panic::catch(|| surface_of(body, &entry.params)) {
                Ok(Ok(surface)) => {
                    entry.surface = surface;
                    entry.frame = None;
                }
                Ok(Err(e)) => {
                    return Err(format!("rebuilding the contact surface of body {}: {}", entry.key.body, e.message()))
                }
                Err(text) => return Err(format!("rebuilding the contact surface of body {}: {text}", entry.key.body)),
            }
        }
        Ok(())
    }

    /// Moves entry `i` to the placement: a deforming surface to its body's positions
    /// (rebuilt only when they changed), a rigid one to its body's frame.
    pub fn place(&mut self, i: u32, at: &Placement) {
        let entry = &mut self.entries[i as usize];
        let slot = entry.key.body.index as usize;
        if entry.rigid {
            entry.frame = Some(at.frames[slot].expect("a rigid surface body's frame"));
        } else if entry.surface.update(&at.positions[slot]) {
            self.rebuilds += 1;
        }
    }

    /// Entry `i` where it was last placed.
    pub fn view(&self, i: u32) -> SurfaceView<'_> {
        let entry = &self.entries[i as usize];
        debug_assert!(!entry.rigid || entry.frame.is_some(), "a rigid surface used before it was placed");
        SurfaceView { surface: &entry.surface, frame: entry.frame }
    }

    /// The kernel radius of entry `i` (fixed from the rest shape: no placement needed).
    pub fn radius(&self, i: u32) -> f64 {
        self.entries[i as usize].surface.radius()
    }

    /// Surfaces held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Search-structure rebuilds of deforming surfaces since the cache was made (a rigid
    /// surface is never rebuilt).
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
}

/// A placed surface as the constraint assembly and friction see it: every point and vector
/// in and out is in world axes.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceView<'a> {
    surface: &'a ContactSurface,
    /// A rigid body's frame (the surface is in the body frame), else `None`.
    frame: Option<RigidFrame>,
}

impl<'a> SurfaceView<'a> {
    /// A surface already in world axes (a deforming body's, or one outside a world).
    pub fn world(surface: &'a ContactSurface) -> SurfaceView<'a> {
        SurfaceView { surface, frame: None }
    }

    /// A surface in the frame of a rigid body placed at `frame`.
    pub fn rigid(surface: &'a ContactSurface, frame: RigidFrame) -> SurfaceView<'a> {
        SurfaceView { surface, frame: Some(frame) }
    }

    /// The rigid body's frame, if the surface is a rigid body's.
    pub fn frame(&self) -> Option<&RigidFrame> {
        self.frame.as_ref()
    }

    /// A world point in the surface's own frame.
    pub fn to_local(&self, q: &Vec3) -> Vec3 {
        self.frame.as_ref().map_or(*q, |f| f.to_local(q))
    }

    /// A body-frame vector in world axes.
    pub fn rotate(&self, v: &Vec3) -> Vec3 {
        self.frame.as_ref().map_or(*v, |f| f.rotation * v)
    }

    fn unrotate(&self, v: &Vec3) -> Vec3 {
        self.frame.as_ref().map_or(*v, |f| f.rotation.tr_mul(v))
    }

    /// A body-frame closest point in world axes (point and gradient; the rest does not
    /// depend on the frame).
    fn closest_to_world(&self, c: ClosestPoint) -> ClosestPoint {
        match &self.frame {
            None => c,
            Some(f) => ClosestPoint { point: f.to_world(&c.point), gradient: f.rotation * c.gradient, ..c },
        }
    }

    /// The kind of a row in world axes (a face group's normal rotated) or in the body frame.
    fn kind_to_world(&self, kind: RowKind) -> RowKind {
        match kind {
            RowKind::Group { slot, normal } => RowKind::Group { slot, normal: self.rotate(&normal) },
            k => k,
        }
    }

    fn kind_to_local(&self, kind: RowKind) -> RowKind {
        match kind {
            RowKind::Group { slot, normal } => RowKind::Group { slot, normal: self.unrotate(&normal) },
            k => k,
        }
    }

    /// The kernel radius (or polygonal range), m.
    pub fn radius(&self) -> f64 {
        self.surface.radius()
    }

    /// The surface in its own frame (the body frame for a rigid body).
    pub fn surface(&self) -> &'a ContactSurface {
        self.surface
    }

    /// The MLS surface, if smooth (in its own frame).
    pub fn smooth(&self) -> Option<&'a ImplicitSurface> {
        match self.surface {
            ContactSurface::Smooth { surface, .. } => Some(surface),
            ContactSurface::Polygonal { .. } => None,
        }
    }

    /// The triangle mesh (in its own frame): for triangle and feature lookups.
    pub fn mesh(&self) -> &'a PolygonalSurface {
        self.surface.mesh()
    }

    /// [`ContactSurface::query`] at a world point. On a rigid body's smooth surface `jac` is
    /// left empty: its row reaches the body's two nodes through [`SurfaceView::rigid_jacobian`]
    /// instead of the per-vertex Jacobian. A polygonal (closest-point) Jacobian is rotated
    /// to world axes: it is the true per-vertex one.
    ///
    /// `seen`: what the point sees ([`ContactSurface::query_seen`]).
    pub fn query(&self, q: &Vec3, margin: f64, seen: Seen, jac: &mut Vec<(u32, Vec3)>) -> Option<(f64, Vec3)> {
        let Some(f) = &self.frame else { return self.surface.query_seen(q, margin, seen, jac) };
        let ql = f.to_local(q);
        match self.surface {
            ContactSurface::Smooth { .. } => {
                jac.clear();
                let (phi, g) = self.surface.query_seen(&ql, margin, seen, &mut Vec::new())?;
                Some((phi, f.rotation * g))
            }
            ContactSurface::Polygonal { .. } => {
                let (phi, g) = self.surface.query_seen(&ql, margin, seen, jac)?;
                jac.iter_mut().for_each(|e| e.1 = f.rotation * e.1);
                Some((phi, f.rotation * g))
            }
        }
    }

    /// [`ContactSurface::guard_rows`] at a world point q where the potential is `phi`, with
    /// the search's `margin`, `tol_len`, `sticky` and `held` from `search`: the rows'
    /// gradients, Jacobians and face-group normals in world axes (closest-point Jacobians:
    /// rotated, exact).
    pub fn guard_rows(&self, q: &Vec3, phi: f64, search: &GuardSearch, out: &mut Vec<GuardRow>) -> Option<u32> {
        let Some(f) = &self.frame else { return self.surface.guard_rows(q, phi, search, out) };
        let first = out.len();
        let closest = self.surface.guard_rows(&f.to_local(q), phi, search, out);
        for g in &mut out[first..] {
            g.kind = self.kind_to_world(g.kind);
            g.gradient = f.rotation * g.gradient;
            g.jacobian.iter_mut().for_each(|e| e.1 = f.rotation * e.1);
        }
        closest
    }

    /// phi and its world gradient anywhere (see [`ContactSurface::potential_gradient_seen`]).
    pub fn potential_gradient(&self, q: &Vec3, seen: Seen) -> (f64, Vec3) {
        let (phi, g) = self.surface.potential_gradient_seen(&self.to_local(q), seen);
        (phi, self.rotate(&g))
    }

    /// phi within reach (see [`ContactSurface::potential_in_range_seen`]).
    pub fn potential_in_range(&self, q: &Vec3, seen: Seen) -> Option<f64> {
        self.surface.potential_in_range_seen(&self.to_local(q), seen)
    }

    /// The closest point of the mesh to a world point (unbounded, among the triangles
    /// `seen`), in world axes.
    pub fn closest_point(&self, q: &Vec3, seen: Seen) -> Option<ClosestPoint> {
        self.surface.closest_point_seen(&self.to_local(q), seen).map(|c| self.closest_to_world(c))
    }

    /// [`ContactSurface::row_closest`] at a world point, in world axes (a face group's
    /// normal in `kind` is in world axes).
    pub fn row_closest(&self, q: &Vec3, kind: RowKind, seen: Seen) -> Option<ClosestPoint> {
        self.surface.row_closest(&self.to_local(q), self.kind_to_local(kind), seen).map(|c| self.closest_to_world(c))
    }

    /// [`ContactSurface::row_potential`] at a world point.
    pub fn row_potential(&self, q: &Vec3, kind: RowKind, seen: Seen) -> f64 {
        self.surface.row_potential(&self.to_local(q), self.kind_to_local(kind), seen)
    }

    /// The Jacobian of a row on a rigid surface body, as forces at three of its vertices
    /// (`out`, cleared first, sorted by vertex): the row's value at the world point q with
    /// world gradient g is invariant under a rigid motion of body and point together, so
    /// `d c / d centre = -g` and `d c / d rotation = -(q - c) x g`. Those are the sum and
    /// the moment about the centre of `out`'s vectors `j_v` at the vertices' positions
    /// (what `DofMap::vertex_nodes` maps them to): the corners x_v of `triangle` (the mesh
    /// triangle closest to q) carry `j_v = -g / 3 + w x (x_v - m)`, m their centroid, with
    /// `w = J^-1 ((q - m) x -g)` and `J = sum_v (|r_v|^2 I - r_v r_v^T)`, `r_v = x_v - m` (the
    /// corners' own inertia-like matrix, invertible for a triangle with area): the sum is
    /// `-g` and the moment `(q - m) x -g` about m, exactly. When g is normal to the
    /// triangle this is the barycentric split of the force at the foot of q on its plane.
    /// Reported impulses use the same vectors (`add_impulses`): their sum and moment are
    /// exact. Falls back on the mesh's largest triangle when `triangle` has no area.
    pub fn rigid_jacobian(&self, triangle: u32, q: &Vec3, g: &Vec3, out: &mut Vec<(u32, Vec3)>) {
        out.clear();
        let Some(f) = &self.frame else { return };
        let mesh = self.mesh();
        let support = |t: u32| -> Option<[(u32, Vec3); 3]> {
            let corners = mesh.corners(t).map(|p| f.to_world(&p));
            let m = (corners[0] + corners[1] + corners[2]) / 3.0;
            let mut j = Mat3::zeros();
            for x in &corners {
                let r = x - m;
                j += Mat3::identity() * r.norm_squared() - r * r.transpose();
            }
            let w = j.try_inverse()? * (q - m).cross(&-g);
            if !w.iter().all(|c| c.is_finite()) {
                return None;
            }
            let tri = mesh.triangles()[t as usize];
            Some([0, 1, 2].map(|k| (tri[k], -g / 3.0 + w.cross(&(corners[k] - m)))))
        };
        let entries = support(triangle).or_else(|| support(largest_triangle(mesh)));
        if let Some(e) = entries {
            out.extend(e);
            out.sort_unstable_by_key(|e| e.0);
        }
    }
}

/// A body's contact surface from its rest shape: two-sided for a shell (a sheet), one-sided
/// for the other kinds (a solid's closed boundary, a kinematic mesh, a rigid body).
fn surface_of(body: &Body, params: &ContactParams) -> Result<ContactSurface> {
    let (rest, triangles) = (body.rest_positions(), body.surface_triangles());
    match body.shell() {
        Some(_) => ContactSurface::two_sided(rest, triangles, params),
        None => ContactSurface::new(rest, triangles, params),
    }
}

/// The mesh triangle of largest area (the support of last resort of a rigid row).
fn largest_triangle(mesh: &PolygonalSurface) -> u32 {
    let area = |t: usize| {
        let [a, b, c] = mesh.corners(t as u32);
        (b - a).cross(&(c - a)).norm()
    };
    (0..mesh.triangles().len()).max_by(|&a, &b| area(a).total_cmp(&area(b))).unwrap_or(0) as u32
}

#[cfg(test)]
#[path = "cache_tests.rs"]
mod tests;
