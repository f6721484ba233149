//! The potential of one contact pair's surface: smooth (MLS) or polygonal, behind one
//! interface that the constraint assembly uses.

use super::{ContactParams, RowKind, SurfaceModel, GUARD_SLOTS};
use crate::error::{Error, Result};
use crate::implicit::polygonal::{closest_point_on_triangle, ClosestPoint, Feature};
use crate::implicit::{ImplicitSurface, KernelParams, PolygonalSurface, TriangleFilter};
use crate::math::Vec3;

/// A pair's surface potential.
// One per contact pair, held in place and never in a hot array: boxing the larger variant
// would only add an indirection to every query.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum ContactSurface {
    /// The MLS surface, with the signed distance to the same mesh (moved with it) as its
    /// guard: the smooth potential is conservative at convex edges (phi <= the polygonal
    /// distance) but not at concave creases, where the guard adds a row (see
    /// [`ContactSurface::guard_rows`]) and the penetration stat measures against the mesh.
    Smooth { surface: ImplicitSurface, guard: PolygonalSurface },
    /// Signed distance to the mesh; `range` plays the role of the kernel radius (points
    /// farther than it from the mesh are not constrained), so both models constrain the
    /// same points.
    Polygonal { surface: PolygonalSurface, range: f64 },
}

/// What one contact point sees of its pair's surface: which triangles its smooth potential
/// sums over, and which its mesh distance (the polygonal model, the smooth model's guard)
/// searches. All of them for a pair of two bodies; for a self pair, all but the point's own
/// neighbourhood at rest (`contact::exclusion`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Seen<'a> {
    pub smooth: TriangleFilter<'a>,
    pub mesh: TriangleFilter<'a>,
}

impl Seen<'_> {
    /// Every triangle, by both measures.
    pub const ALL: Seen<'static> = Seen { smooth: TriangleFilter::All, mesh: TriangleFilter::All };
}

impl ContactSurface {
    /// Built from the rest shape (`positions`), which fixes the samples and their radii for
    /// good (see [`ImplicitSurface::new`]). Refused: a mesh without a triangle of positive
    /// area (no sample, no surface); and a `radius_multiplier` whose kernel radius (or its
    /// square) is not finite.
    ///
    /// Dropped, with a log warning naming them: pairs of triangles with the same three
    /// vertices in opposite cyclic orders ([`crate::implicit::opposite_pairs`]): such a pair
    /// encloses no volume and changes no winding number (an exporter's merged faces), for
    /// both surface models. Triangle indices of the surface are those of the mesh without
    /// them.
    ///
    /// Accepted: a triangle given twice with the same orientation (the repeat carries no
    /// sample, so it does not count twice; the polygonal distance is unchanged by it), and
    /// open edges and fins (edges shared by one or by more than two triangles): phi stays
    /// well defined there (a weighted mean of the nearby samples' plane distances), but a
    /// surface that does not enclose a volume has no inside to keep points out of.
    ///
    /// `OutOfMemory` when the surface, or the room its updates need (reserved here, so
    /// that [`ContactSurface::update`] allocates nothing), does not fit.
    ///
    /// One-sided (the closed surface of a solid, a kinematic mesh): see [`Self::two_sided`].
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], params: &ContactParams) -> Result<ContactSurface> {
        Self::build(positions, triangles, params, false)
    }

    /// As [`Self::new`], for a sheet with two sides (a shell): both potentials unsigned
    /// (see [`ImplicitSurface::set_two_sided`], [`PolygonalSurface::set_two_sided`]), so a
    /// point on either side, or between two layers of a folded sheet, is kept off the
    /// layers it is near instead of being pushed through to their front.
    pub fn two_sided(positions: &[Vec3], triangles: &[[u32; 3]], params: &ContactParams) -> Result<ContactSurface> {
        Self::build(positions, triangles, params, true)
    }

    fn build(
        positions: &[Vec3],
        triangles: &[[u32; 3]],
        params: &ContactParams,
        two_sided: bool,
    ) -> Result<ContactSurface> {
        if triangles.is_empty() {
            return Err(Error::invalid_argument("the surface has no triangles: nothing to contact"));
        }
        let kept = crate::implicit::drop_opposite_pairs(positions, triangles, "contact surface")?;
        let triangles = kept.as_deref().unwrap_or(triangles);
        let base = crate::implicit::base_radius(positions, triangles);
        if base == 0.0 {
            return Err(Error::invalid_mesh(format!(
                "none of the {} triangles has a positive area: the mesh has no surface (zero-area \
                 triangles carry no sample)",
                triangles.len()
            )));
        }
        let radius = params.radius_multiplier * base;
        if !(radius * radius).is_finite() {
            return Err(Error::invalid_argument(format!(
                "radius_multiplier = {} times the mesh's base radius {base} m is too large (the kernel \
                 radius squared is not finite)",
                params.radius_multiplier
            )));
        }
        let kernel = KernelParams {
            kind: params.kernel,
            radius_multiplier: params.radius_multiplier,
            tolerance: params.kernel_tolerance,
        };
        let mut mesh = PolygonalSurface::try_new(positions, triangles)?;
        mesh.set_two_sided(two_sided);
        Ok(match params.surface {
            SurfaceModel::Smooth => {
                let mut surface = ImplicitSurface::try_new(positions, triangles, kernel)?;
                surface.set_two_sided(two_sided);
                ContactSurface::Smooth { surface, guard: mesh }
            }
            SurfaceModel::Polygonal => ContactSurface::Polygonal { range: radius, surface: mesh },
        })
    }

    /// Moves the surface to `positions` (same topology; the radius is kept); whether it was
    /// rebuilt (false: the positions are the ones it is at).
    pub fn update(&mut self, positions: &[Vec3]) -> bool {
        // a step moves a surface to the same positions several times (linearisation,
        // penetration check, friction frames): rebuild the search structure only on change
        let current = match self {
            ContactSurface::Smooth { surface, .. } => surface.positions(),
            ContactSurface::Polygonal { surface, .. } => surface.positions(),
        };
        if current == positions {
            return false;
        }
        match self {
            ContactSurface::Smooth { surface, guard } => {
                surface.update(positions);
                guard.update(positions);
            }
            ContactSurface::Polygonal { surface, .. } => surface.update(positions),
        }
        true
    }

    /// Whether the surface is a sheet with two sides (see [`Self::two_sided`]).
    pub fn is_two_sided(&self) -> bool {
        self.mesh().is_two_sided()
    }

    /// The largest sample radius max R_s (m), or the polygonal range.
    pub fn radius(&self) -> f64 {
        match self {
            ContactSurface::Smooth { surface, .. } => surface.radius(),
            ContactSurface::Polygonal { range, .. } => *range,
        }
    }

    /// When q is within R + `margin` of the surface: (phi, grad phi) with `jac` set to
    /// d phi / d x_v of the surface vertices it depends on. Otherwise `None`.
    pub fn query(&self, q: &Vec3, margin: f64, jac: &mut Vec<(u32, Vec3)>) -> Option<(f64, Vec3)> {
        self.query_seen(q, margin, Seen::ALL, jac)
    }

    /// [`Self::query`] of the triangles `seen` alone.
    pub fn query_seen(&self, q: &Vec3, margin: f64, seen: Seen, jac: &mut Vec<(u32, Vec3)>) -> Option<(f64, Vec3)> {
        match self {
            ContactSurface::Smooth { surface: s, .. } => {
                if !s.has_neighbours_within_among(q, margin, seen.smooth) {
                    return None;
                }
                Some(s.potential_gradient_vertex_jacobian_among(q, seen.smooth, jac))
            }
            ContactSurface::Polygonal { surface, range } => {
                let c = surface.closest_point_where(q, range + margin.max(0.0), |t| seen.mesh.keeps(t))?;
                surface.closest_jacobian(&c, jac);
                Some((c.distance, c.gradient))
            }
        }
    }

    /// phi and its gradient at any q: beyond the kernel radius the smooth model gives the
    /// background potential (signed distance to the closest sample); the polygonal model
    /// is the signed distance to the mesh everywhere.
    pub fn potential_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        self.potential_gradient_seen(q, Seen::ALL)
    }

    /// [`Self::potential_gradient`] of the triangles `seen` alone.
    pub fn potential_gradient_seen(&self, q: &Vec3, seen: Seen) -> (f64, Vec3) {
        match self {
            ContactSurface::Smooth { surface, .. } => surface.potential_gradient_among(q, seen.smooth),
            ContactSurface::Polygonal { surface, .. } => surface
                .closest_point_where(q, f64::INFINITY, |t| seen.mesh.keeps(t))
                .map_or((f64::INFINITY, Vec3::zeros()), |c| (c.distance, c.gradient)),
        }
    }

    /// phi at q when q is within R of the surface (the points whose penetration counts).
    pub fn potential_in_range(&self, q: &Vec3) -> Option<f64> {
        self.potential_in_range_seen(q, Seen::ALL)
    }

    /// [`Self::potential_in_range`] of the triangles `seen` alone.
    pub fn potential_in_range_seen(&self, q: &Vec3, seen: Seen) -> Option<f64> {
        match self {
            ContactSurface::Smooth { surface: s, .. } => {
                s.has_neighbours_among(q, seen.smooth).then(|| s.potential_among(q, seen.smooth))
            }
            ContactSurface::Polygonal { surface, range } => {
                surface.closest_point_where(q, *range, |t| seen.mesh.keeps(t)).map(|c| c.distance)
            }
        }
    }

    /// The closest point of the mesh among the triangles `seen` (unbounded).
    pub fn closest_point_seen(&self, q: &Vec3, seen: Seen) -> Option<ClosestPoint> {
        self.mesh().closest_point_where(q, f64::INFINITY, |t| seen.mesh.keeps(t))
    }

    /// The signed distance to the mesh, whatever the model (the polygonal surface itself,
    /// or the smooth surface's guard).
    pub fn mesh(&self) -> &PolygonalSurface {
        match self {
            ContactSurface::Smooth { guard, .. } => guard,
            ContactSurface::Polygonal { surface, .. } => surface,
        }
    }

    /// The guard rows of a smooth surface at q, given the smooth potential `phi` there,
    /// appended to `out`; returns the mesh triangle closest to q within reach (R +
    /// `margin`), if any. `held`: the triangles that were q's closest at the earlier
    /// linearisations of this substep (see `held_face_rows`). The MLS blend is conservative at convex edges
    /// (phi <= the mesh distance) but not at concave creases and corners, where phi stays
    /// positive behind each face near the crease. So, within reach of q:
    /// - the distance d to the whole mesh (closest feature, pseudo-normal sign) where
    ///   phi - d > `tol_len` ([`RowKind::Guard`]);
    /// - then, up to [`GUARD_SLOTS`] - 1 times, the closest triangle whose normal is farther
    ///   than the group angle from every group found so far starts a group (its normal);
    ///   the distance to the group's triangles (normal within the group angle of it) is a
    ///   row where phi exceeds it by more than `tol_len` and the group's closest feature is
    ///   surrounded by the group's triangles (not its border or an open edge, where its
    ///   sign would say nothing) ([`RowKind::Group`]);
    /// - the face rows ([`RowKind::Face`]) of the held triangles where phi exceeds their
    ///   plane distance by more than `tol_len`.
    ///
    /// At a concave corner every wall gets its row, whichever is closest. `sticky`: add
    /// every row whose feature qualifies, conservative or not (a point that had guard rows).
    /// Nothing for the polygonal model (its own row is the distance).
    pub fn guard_rows(&self, q: &Vec3, phi: f64, search: &GuardSearch, out: &mut Vec<GuardRow>) -> Option<u32> {
        if self.is_two_sided() {
            return self.sheet_rows(q, phi, search, out);
        }
        let GuardSearch { margin, tol_len, sticky, held, seen } = *search;
        let ContactSurface::Smooth { surface, guard } = self else { return None };
        let keep = |t: u32| seen.mesh.keeps(t);
        let reach = surface.radius() + margin.max(0.0);
        let c0 = guard.closest_point_where(q, reach, keep)?;
        // a NaN phi adds the guard (the mesh distance is then the only sound row)
        let not_conservative = |d: f64| sticky || (phi - d).is_nan() || phi - d > tol_len;
        if not_conservative(c0.distance) {
            out.push(GuardRow::new(guard, RowKind::Guard, &c0));
        }
        let mut normals = [Vec3::zeros(); GUARD_SLOTS];
        normals[0] = guard.face_normal(c0.triangle);
        for slot in 1..GUARD_SLOTS {
            let known = &normals[..slot];
            let new_group = |t: u32| {
                let n = guard.face_normal(t);
                n != Vec3::zeros() && known.iter().all(|m| n.dot(m) < GROUP_COS) && keep(t)
            };
            let Some(first) = guard.closest_point_where(q, reach, new_group) else { break };
            let normal = guard.face_normal(first.triangle);
            normals[slot] = normal;
            let kind = RowKind::Group { slot: slot as u8, normal };
            let Some(c) = self.group_closest(q, reach, &normal, seen) else { continue };
            if guard.feature_among(&c, |t| in_group(guard, t, &normal) && keep(t)) && not_conservative(c.distance) {
                out.push(GuardRow::new(guard, kind, &c));
            }
        }
        let faces = FaceSearch { held, reach, tol_len };
        held_face_rows(guard, q, &c0, &faces, not_conservative, out);
        Some(c0.triangle)
    }

    /// The guard rows of a two-sided sheet (both models) at q, where the potential is
    /// `phi`; returns the mesh triangle closest to q within reach. A point near a sheet can
    /// be over several of its triangles at once: under a tent the sheet makes around it (a
    /// point pushing it from behind), in a fold. The closest feature's distance alone would
    /// hold it off one face per linearisation and let the next pass find it behind another.
    /// So, within reach (R + `margin`), among the triangles `seen`:
    /// - the smooth model's guard on the distance to the closest feature, where phi exceeds
    ///   it by more than `tol_len` (or `sticky`), as for a one-sided surface ([`RowKind::Guard`]);
    /// - the distance to each of the next [`SHEET_FACES`] nearest triangles, unsigned (the
    ///   point-triangle distance, [`RowKind::Face`]), one per place (a shared edge or vertex
    ///   closest for several triangles counts once, as the closest triangle's).
    fn sheet_rows(&self, q: &Vec3, phi: f64, search: &GuardSearch, out: &mut Vec<GuardRow>) -> Option<u32> {
        let GuardSearch { margin, tol_len, sticky, seen, .. } = *search;
        let mesh = self.mesh();
        let keep = |t: u32| seen.mesh.keeps(t);
        let reach = self.radius() + margin.max(0.0);
        let c0 = mesh.closest_point_where(q, reach, keep)?;
        let smooth = matches!(self, ContactSurface::Smooth { .. });
        if smooth && (sticky || (phi - c0.distance).is_nan() || phi - c0.distance > tol_len) {
            out.push(GuardRow::new(mesh, RowKind::Guard, &c0));
        }
        let mut found = [c0.triangle; SHEET_FACES + 1];
        let mut points = [c0.point; SHEET_FACES + 1];
        for k in 1..=SHEET_FACES {
            let Some(c) = mesh.closest_point_where(q, reach, |t| keep(t) && !found[..k].contains(&t)) else { break };
            found[k] = c.triangle;
            points[k] = c.point;
            // a point on an edge or vertex met before is the same distance again (a row
            // repeated would only split its load): one row per place
            let size = 1e-9 * (1.0 + q.norm());
            if points[..k].iter().all(|p| (p - c.point).norm() > size) {
                out.push(GuardRow::new(
                    mesh,
                    RowKind::Face { triangle: c.triangle },
                    &triangle_point(mesh, q, c.triangle),
                ));
            }
        }
        Some(c0.triangle)
    }

    /// The closest point of the group of triangles within the group angle of `normal`
    /// (among those `seen`).
    fn group_closest(&self, q: &Vec3, reach: f64, normal: &Vec3, seen: Seen) -> Option<ClosestPoint> {
        let mesh = self.mesh();
        mesh.closest_point_where(q, reach, |t| in_group(mesh, t, normal) && seen.mesh.keeps(t))
    }

    /// The closest point that a guard row of this kind measures from (unbounded search,
    /// among the triangles `seen`); `None` for an own row or an empty mesh.
    pub fn row_closest(&self, q: &Vec3, kind: RowKind, seen: Seen) -> Option<ClosestPoint> {
        match kind {
            RowKind::Own => None,
            RowKind::Guard => self.closest_point_seen(q, seen),
            RowKind::Group { normal, .. } => self.group_closest(q, f64::INFINITY, &normal, seen),
            RowKind::Face { triangle } => Some(face_point(self.mesh(), q, triangle)),
        }
    }

    /// The value of a row's potential at q: the smooth (or polygonal) phi, or for a guard
    /// row its distance to the mesh (or to its group), of the triangles `seen`.
    pub fn row_potential(&self, q: &Vec3, kind: RowKind, seen: Seen) -> f64 {
        match kind {
            RowKind::Own => self.potential_gradient_seen(q, seen).0,
            _ => self.row_closest(q, kind, seen).map_or(f64::INFINITY, |c| c.distance),
        }
    }
}

/// How one point's guard rows are searched (see [`ContactSurface::guard_rows`]).
#[derive(Clone, Copy, Debug)]
pub struct GuardSearch<'h> {
    /// m: the search's reach beyond the kernel radius.
    pub margin: f64,
    /// m: how far phi may exceed a distance before the distance gets a row.
    pub tol_len: f64,
    /// Every qualifying row, conservative or not (a point that had guard rows).
    pub sticky: bool,
    /// The triangles closest to the point at the substep's earlier linearisations.
    pub held: &'h [u32],
    /// The triangles the point sees (a self pair's point: not its own neighbourhood).
    pub seen: Seen<'h>,
}

/// Where [`held_face_rows`] looks: the held triangles, the reach (m) and the length
/// tolerance (m).
#[derive(Clone, Copy)]
struct FaceSearch<'h> {
    held: &'h [u32],
    reach: f64,
    tol_len: f64,
}

/// The face rows of q for the `held` triangles t other than its closest one T (c0's):
/// `n_t . (q - a_t) >= 0`, the plane distance d. A point resting in a fold of the mesh
/// (a valley between two triangles) is held by T's row; the solve may then let t's free
/// vertex rise over q, and the next linearisation has q behind t, held by t's row alone,
/// while T rises: the outer passes swap between the two without end. Keeping the row of
/// every triangle that held q before ends that (each pass adds a triangle or keeps the set).
/// Only where the mesh folds inward between them: T's corners all on or in front of t's
/// plane (within `tol_len`) and one in front by more than `tol_len`, so that t's plane
/// stays behind T and its row never holds back a point on the outside of T (at a ridge,
/// where q slid over onto T, t's plane is above T and its row would hold q off it; on
/// one plane the row would only repeat T's and split its load). And where q's foot point on
/// t's plane is within `reach` of t (the row's force acts there), d is within `reach` and
/// not below min(0, c0's distance) - `tol_len` (not the far side of a thin part), with
/// `keep(d)`.
fn held_face_rows(
    mesh: &PolygonalSurface,
    q: &Vec3,
    c0: &ClosestPoint,
    faces: &FaceSearch,
    keep: impl Fn(f64) -> bool,
    out: &mut Vec<GuardRow>,
) {
    let FaceSearch { held, reach, tol_len } = *faces;
    if held.is_empty() {
        return;
    }
    let floor = c0.distance.min(0.0) - tol_len;
    let own = mesh.corners(c0.triangle);
    for &t in held {
        let n = mesh.face_normal(t);
        if t == c0.triangle || n == Vec3::zeros() {
            continue;
        }
        let [a, b, c] = mesh.corners(t);
        let heights = own.map(|x| n.dot(&(x - a)));
        if !(heights.iter().all(|&h| h >= -tol_len) && heights.iter().any(|&h| h > tol_len)) {
            continue;
        }
        let f = face_point(mesh, q, t);
        let outside = (f.point - closest_point_on_triangle(&f.point, &a, &b, &c).0).norm();
        if !(outside <= reach && f.distance >= floor && f.distance <= reach && keep(f.distance)) {
            continue;
        }
        out.push(GuardRow::new(mesh, RowKind::Face { triangle: t }, &f));
    }
}

/// The plane distance of q to triangle t as a closest point: the signed distance
/// `n_t . (q - a_t)`, the unit normal as gradient, and the foot point of q on the plane with
/// its affine (barycentric, possibly negative) weights in t's corners, which give the
/// distance's exact Jacobian on them, `-beta_v n_t` (the foot point is the plane's closest
/// point, so only its motion along n_t counts to first order).
///
/// On a two-sided sheet: the unsigned distance to the triangle itself (its closest point,
/// inside it or on its border; see [`ContactSurface::sheet_rows`]).
fn face_point(mesh: &PolygonalSurface, q: &Vec3, t: u32) -> ClosestPoint {
    if mesh.is_two_sided() {
        return triangle_point(mesh, q, t);
    }
    let n = mesh.face_normal(t);
    let [a, b, c] = mesh.corners(t);
    let distance = n.dot(&(q - a));
    let point = q - distance * n;
    let (e1, e2, r) = (b - a, c - a, point - a);
    let (d00, d01, d11) = (e1.dot(&e1), e1.dot(&e2), e2.dot(&e2));
    let (d20, d21) = (r.dot(&e1), r.dot(&e2));
    let denom = d00 * d11 - d01 * d01;
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    ClosestPoint { triangle: t, point, barycentric: [1.0 - v - w, v, w], feature: Feature::Face, distance, gradient: n }
}

/// The closest point of triangle t to q, with the unsigned distance and its gradient
/// (from the point to q; the triangle's normal turned to q where q is on it).
fn triangle_point(mesh: &PolygonalSurface, q: &Vec3, t: u32) -> ClosestPoint {
    let [a, b, c] = mesh.corners(t);
    let (point, barycentric, feature) = closest_point_on_triangle(q, &a, &b, &c);
    let d = q - point;
    let distance = d.norm();
    let n = mesh.face_normal(t);
    let gradient = if distance > 0.0 {
        d / distance
    } else if n.dot(&d) < 0.0 {
        -n
    } else {
        n
    };
    ClosestPoint { triangle: t, point, barycentric, feature, distance, gradient }
}

/// How many triangles besides the closest one a point near a two-sided sheet gets face
/// rows for (see `ContactSurface::sheet_rows`, through [`ContactSurface::guard_rows`]): the six around a vertex of a regular mesh.
pub const SHEET_FACES: usize = 6;

/// Triangles whose normals are within this cosine (30 degrees) of each other belong to one
/// face group of the guard: the walls of a concave corner are separate groups; the facets of
/// a finely tessellated curve next to each other are one.
pub const GROUP_COS: f64 = 0.866;

fn in_group(mesh: &PolygonalSurface, t: u32, normal: &Vec3) -> bool {
    mesh.face_normal(t).dot(normal) >= GROUP_COS
}

/// One guard row at the linearisation point.
#[derive(Clone, Debug)]
pub struct GuardRow {
    pub kind: RowKind,
    /// Signed distance (m) and its unit gradient in q.
    pub distance: f64,
    pub gradient: Vec3,
    /// d distance / d x_v of the mesh vertices, sorted by vertex.
    pub jacobian: Vec<(u32, Vec3)>,
}

impl GuardRow {
    fn new(mesh: &PolygonalSurface, kind: RowKind, c: &ClosestPoint) -> GuardRow {
        let mut jacobian = Vec::with_capacity(3);
        mesh.closest_jacobian(c, &mut jacobian);
        GuardRow { kind, distance: c.distance, gradient: c.gradient, jacobian }
    }
}

#[cfg(test)]
#[path = "surface_tests.rs"]
mod tests;
