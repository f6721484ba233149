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
        if guard.is_two_sided() {
            // a sheet's face groups and held faces are signed by their normals, which say
            // nothing about the side a point is on: the unsigned distance alone
            return Some(c0.triangle);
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
fn face_point(mesh: &PolygonalSurface, q: &Vec3, t: u32) -> ClosestPoint {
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
mod tests {
    use super::*;

    /// A closed unit cube [0, 1]^3 of 12 triangles, outward normals.
    fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        crate::mesh::generate::box_triangles(Vec3::zeros(), Vec3::repeat(1.0))
    }

    /// A concave corner of three separate unit sheets (floor y = 0, walls x = 0 and z = 0,
    /// each 2 triangles facing into the first octant, no shared vertices).
    fn corner() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        let mut t = Vec::new();
        // (origin, u, v) with u x v the sheet's normal
        let sheets = [
            (Vec3::z(), Vec3::x()), // floor: z x x = +y
            (Vec3::y(), Vec3::z()), // wall x = 0: y x z = +x
            (Vec3::x(), Vec3::y()), // wall z = 0: x x y = +z
        ];
        for (u, v) in sheets {
            let b = p.len() as u32;
            p.extend([Vec3::zeros(), u, u + v, v]);
            t.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        }
        (p, t)
    }

    fn smooth(p: &[Vec3], t: &[[u32; 3]]) -> ContactSurface {
        ContactSurface::new(p, t, &ContactParams::default()).unwrap()
    }

    /// Every guard row at a point outside a convex body reads at least the point's true
    /// distance to the body (so a guard never holds back a point that is outside), even
    /// with every qualifying row added (`sticky`): near the faces, edges and corners of a
    /// cube, within the kernel radius. Known answer: the Euclidean distance to [0, 1]^3;
    /// and no face-group row (see below).
    #[test]
    fn guard_rows_never_push_a_point_outside_a_convex_body() {
        let (p, t) = cube();
        let s = smooth(&p, &t);
        let r = s.radius();
        let mut out = Vec::new();
        let (mut checked, mut groups) = (0, 0);
        let n = 40;
        for i in 0..=n {
            for j in 0..=n {
                for k in 0..=n {
                    // a lattice over [-r, 1 + r]^3, outside the cube only
                    let c = |a: usize| -r + (1.0 + 2.0 * r) * a as f64 / n as f64;
                    let q = Vec3::new(c(i), c(j), c(k));
                    let outside = q.map(|x| (-x).max(x - 1.0).max(0.0));
                    let d = outside.norm();
                    if d <= 1e-9 || d >= r {
                        continue;
                    }
                    out.clear();
                    let phi = s.potential_gradient(&q).0;
                    s.guard_rows(
                        &q,
                        phi,
                        &GuardSearch { margin: 0.0, tol_len: 1e-9, sticky: true, held: &[], seen: Seen::ALL },
                        &mut out,
                    );
                    groups += out.iter().filter(|g| matches!(g.kind, RowKind::Group { .. })).count();
                    for g in &out {
                        // 1e-12: round-off of the closest-point projection on unit faces
                        assert!(g.distance >= d - 1e-12, "q {q:?}: {:?} reads {} < distance {d}", g.kind, g.distance);
                    }
                    checked += 1;
                }
            }
        }
        // the lattice (step (1 + 2R) / 40) puts points in the band above every face, beside
        // every edge and corner. Outside a convex body the closest point of every face group
        // but the nearest lies on the group's border (an edge it shares with another group),
        // where its sign says nothing: no group row at all.
        assert!(checked > 1000, "{checked} points checked, R {r}");
        assert_eq!(groups, 0, "group rows outside a convex body");
    }

    /// At a concave corner every wall can get its row: at a point in front of all three
    /// sheets near the corner, where the blended phi overestimates the distance, the
    /// qualifying rows (`sticky`) are one per sheet, reading its distance to that plane (x,
    /// y and z); without `sticky`, exactly those whose distance phi exceeds. A point 1e-4 m
    /// behind the wall x = 0 (in front of the others) gets a row reading -1e-4, pushing +x.
    /// Known answers: the coordinates.
    #[test]
    fn a_concave_corner_gets_a_row_per_wall() {
        let (p, t) = corner();
        let s = smooth(&p, &t);
        let mut out = Vec::new();
        let q = Vec3::new(0.01, 0.02, 0.03);
        let phi = s.potential_gradient(&q).0;
        assert!(phi > 0.01 + 1e-6, "the blend overestimates here: phi {phi}");
        let tol = 1e-9;
        for sticky in [true, false] {
            out.clear();
            s.guard_rows(
                &q,
                phi,
                &GuardSearch { margin: 0.0, tol_len: tol, sticky, held: &[], seen: Seen::ALL },
                &mut out,
            );
            let mut read: Vec<f64> = out.iter().map(|g| g.distance).collect();
            read.sort_by(f64::total_cmp);
            let want: Vec<f64> = [0.01, 0.02, 0.03].into_iter().filter(|&d| sticky || phi - d > tol).collect();
            assert_eq!(read.len(), want.len(), "sticky {sticky}, phi {phi}: {out:?}");
            for (got, want) in read.iter().zip(want) {
                assert!((got - want).abs() < 1e-12, "{read:?}");
            }
        }
        let q = Vec3::new(-1e-4, 0.02, 0.03);
        out.clear();
        s.guard_rows(
            &q,
            s.potential_gradient(&q).0,
            &GuardSearch { margin: 0.0, tol_len: tol, sticky: false, held: &[], seen: Seen::ALL },
            &mut out,
        );
        assert!(out.iter().any(|g| (g.distance + 1e-4).abs() < 1e-12 && g.gradient.x > 0.99), "{out:?}");
    }

    /// Two triangles folded along the edge x = 0 (0 <= z <= 1): T flat (y = 0) over
    /// x < 0, t rising over x > 0 by `h` per metre (a valley for h > 0, a ridge for h < 0).
    fn fold(h: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::zeros(), Vec3::z(), Vec3::new(-1.0, 0.0, 0.5), Vec3::new(1.0, h, 0.5)];
        (p, vec![[0, 2, 1], [0, 1, 3]])
    }

    /// The plane distance of q to triangle [a, b, c] (unit normal from its winding).
    fn plane_distance(q: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
        (b - a).cross(&(c - a)).normalize().dot(&(q - a))
    }

    /// A point resting over T next to a valley gets the face row of the held triangle t:
    /// its value is q's distance to t's plane and its Jacobian on t's corners matches
    /// central differences of that distance (known answers); a ridge or a flat
    /// continuation (t's plane above T, or T's own) gets none, nor a triangle not held.
    #[test]
    fn held_triangles_of_a_valley_get_face_rows() {
        let q = Vec3::new(-0.01, 0.001, 0.5);
        let face_rows = |h: f64, held: &[u32]| -> Vec<GuardRow> {
            let (p, t) = fold(h);
            let s = smooth(&p, &t);
            let mut out = Vec::new();
            let closest = s.guard_rows(
                &q,
                s.potential_gradient(&q).0,
                &GuardSearch { margin: 0.0, tol_len: 1e-9, sticky: true, held, seen: Seen::ALL },
                &mut out,
            );
            assert_eq!(closest, Some(0), "q is over T");
            out.retain(|g| matches!(g.kind, RowKind::Face { .. }));
            out
        };
        let h = 0.2;
        let rows = face_rows(h, &[0, 1]);
        assert_eq!(rows.len(), 1, "{rows:?}");
        assert_eq!(rows[0].kind, RowKind::Face { triangle: 1 });
        let (p, _) = fold(h);
        let d = plane_distance(&q, &p[0], &p[1], &p[3]);
        // (0.01 h + 0.001) / sqrt(1 + h^2) = 2.94e-3 m
        assert!((rows[0].distance - d).abs() < 1e-15 && (d - 0.003 / (1.0 + h * h).sqrt()).abs() < 1e-15);
        // the Jacobian on t's corners: central differences, step 1e-6 (error O(1e-12))
        for &(v, j) in &rows[0].jacobian {
            for k in 0..3 {
                let mut fd = 0.0;
                for sign in [1.0, -1.0] {
                    let mut pp = p.clone();
                    pp[v as usize][k] += sign * 1e-6;
                    fd += sign * plane_distance(&q, &pp[0], &pp[1], &pp[3]) / 2e-6;
                }
                assert!((fd - j[k]).abs() < 1e-9, "vertex {v} axis {k}: {fd} vs {}", j[k]);
            }
        }
        assert!(face_rows(h, &[0]).is_empty(), "t not held");
        assert!(face_rows(-h, &[0, 1]).is_empty(), "a ridge");
        assert!(face_rows(0.0, &[0, 1]).is_empty(), "one plane");
    }
}
