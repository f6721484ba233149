//! The potential of one contact pair's surface: smooth (MLS) or polygonal, behind one
//! interface that the constraint assembly uses.

use super::{ContactParams, RowKind, SurfaceModel, GUARD_SLOTS};
use crate::error::{Error, Result};
use crate::implicit::polygonal::ClosestPoint;
use crate::implicit::{ImplicitSurface, KernelParams, PolygonalSurface};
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

impl ContactSurface {
    /// Built from the rest shape (`positions`), which fixes the samples and their radii for
    /// good (see [`ImplicitSurface::new`]). Refused: a mesh without a triangle of positive
    /// area (no sample, no surface); a `radius_multiplier` whose kernel radius (or its
    /// square) is not finite; and a triangle given twice with opposite orientations (the same
    /// three vertices in the opposite cyclic order: which side is outside is ambiguous),
    /// `Error::invalid_mesh` naming both triangle indices, for both surface models.
    ///
    /// Accepted: a triangle given twice with the same orientation (the repeat carries no
    /// sample, so it does not count twice; the polygonal distance is unchanged by it), and
    /// open edges and fins (edges shared by one or by more than two triangles): phi stays
    /// well defined there (a weighted mean of the nearby samples' plane distances), but a
    /// surface that does not enclose a volume has no inside to keep points out of.
    ///
    /// `OutOfMemory` when the surface, or the room its updates need (reserved here, so
    /// that [`ContactSurface::update`] allocates nothing), does not fit.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]], params: &ContactParams) -> Result<ContactSurface> {
        let base = crate::implicit::base_radius(positions, triangles);
        if triangles.is_empty() {
            return Err(Error::invalid_argument("the surface has no triangles: nothing to contact"));
        }
        if let (_, Some((a, b))) = crate::implicit::duplicate_triangles(positions, triangles)? {
            let [i, j, k] = triangles[a as usize];
            return Err(Error::invalid_mesh(format!(
                "triangles {a} and {b} have the same vertices ({i}, {j}, {k}) in opposite orders: which \
                 side is outside is ambiguous (remove one of them)"
            )));
        }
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
        Ok(match params.surface {
            SurfaceModel::Smooth => ContactSurface::Smooth {
                surface: ImplicitSurface::try_new(positions, triangles, kernel)?,
                guard: PolygonalSurface::try_new(positions, triangles)?,
            },
            SurfaceModel::Polygonal => {
                ContactSurface::Polygonal { range: radius, surface: PolygonalSurface::try_new(positions, triangles)? }
            }
        })
    }

    /// Moves the surface to `positions` (same topology; the radius is kept).
    pub fn update(&mut self, positions: &[Vec3]) {
        // a step moves a surface to the same positions several times (linearisation,
        // penetration check, friction frames): rebuild the search structure only on change
        let current = match self {
            ContactSurface::Smooth { surface, .. } => surface.positions(),
            ContactSurface::Polygonal { surface, .. } => surface.positions(),
        };
        if current == positions {
            return;
        }
        match self {
            ContactSurface::Smooth { surface, guard } => {
                surface.update(positions);
                guard.update(positions);
            }
            ContactSurface::Polygonal { surface, .. } => surface.update(positions),
        }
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
        match self {
            ContactSurface::Smooth { surface: s, .. } => {
                if !s.has_neighbours_within(q, margin) {
                    return None;
                }
                Some(s.potential_gradient_vertex_jacobian(q, jac))
            }
            ContactSurface::Polygonal { surface, range } => {
                let c = surface.closest_point_within(q, range + margin.max(0.0))?;
                surface.closest_jacobian(&c, jac);
                Some((c.distance, c.gradient))
            }
        }
    }

    /// phi and its gradient at any q: beyond the kernel radius the smooth model gives the
    /// background potential (signed distance to the closest sample); the polygonal model
    /// is the signed distance to the mesh everywhere.
    pub fn potential_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        match self {
            ContactSurface::Smooth { surface, .. } => surface.potential_gradient(q),
            ContactSurface::Polygonal { surface, .. } => surface.signed_distance_gradient(q),
        }
    }

    /// phi at q when q is within R of the surface (the points whose penetration counts).
    pub fn potential_in_range(&self, q: &Vec3) -> Option<f64> {
        match self {
            ContactSurface::Smooth { surface: s, .. } => s.has_neighbours(q).then(|| s.potential(q)),
            ContactSurface::Polygonal { surface, range } => surface.closest_point_within(q, *range).map(|c| c.distance),
        }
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
    /// appended to `out`. The MLS blend is conservative at convex edges (phi <= the mesh
    /// distance) but not at concave creases and corners, where phi stays positive behind
    /// each face near the crease. So, within reach of q (R + `margin`):
    /// - the distance d to the whole mesh (closest feature, pseudo-normal sign) where
    ///   phi - d > `tol_len` ([`RowKind::Guard`]);
    /// - then, up to [`GUARD_SLOTS`] - 1 times, the closest triangle whose normal is farther
    ///   than the group angle from every group found so far starts a group (its normal);
    ///   the distance to the group's triangles (normal within the group angle of it) is a
    ///   row where phi exceeds it by more than `tol_len` and the group's closest feature is
    ///   surrounded by the group's triangles (not its border or an open edge, where its
    ///   sign would say nothing) ([`RowKind::Group`]).
    ///
    /// At a concave corner every wall gets its row, whichever is closest. `sticky`: add
    /// every row whose feature qualifies, conservative or not (a point that had guard rows).
    /// Nothing for the polygonal model (its own row is the distance).
    pub fn guard_rows(&self, q: &Vec3, phi: f64, margin: f64, tol_len: f64, sticky: bool, out: &mut Vec<GuardRow>) {
        let ContactSurface::Smooth { surface, guard } = self else { return };
        let reach = surface.radius() + margin.max(0.0);
        let Some(c0) = guard.closest_point_within(q, reach) else { return };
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
                n != Vec3::zeros() && known.iter().all(|m| n.dot(m) < GROUP_COS)
            };
            let Some(first) = guard.closest_point_where(q, reach, new_group) else { break };
            let normal = guard.face_normal(first.triangle);
            normals[slot] = normal;
            let kind = RowKind::Group { slot: slot as u8, normal };
            let Some(c) = self.group_closest(q, reach, &normal) else { continue };
            if guard.feature_among(&c, |t| in_group(guard, t, &normal)) && not_conservative(c.distance) {
                out.push(GuardRow::new(guard, kind, &c));
            }
        }
    }

    /// The closest point of the group of triangles within the group angle of `normal`.
    fn group_closest(&self, q: &Vec3, reach: f64, normal: &Vec3) -> Option<ClosestPoint> {
        let mesh = self.mesh();
        mesh.closest_point_where(q, reach, |t| in_group(mesh, t, normal))
    }

    /// The closest point that a guard row of this kind measures from (unbounded search);
    /// `None` for an own row or an empty mesh.
    pub fn row_closest(&self, q: &Vec3, kind: RowKind) -> Option<ClosestPoint> {
        match kind {
            RowKind::Own => None,
            RowKind::Guard => self.mesh().closest_point(q),
            RowKind::Group { normal, .. } => self.group_closest(q, f64::INFINITY, &normal),
        }
    }

    /// The value of a row's potential at q: the smooth (or polygonal) phi, or for a guard
    /// row its distance to the mesh (or to its group).
    pub fn row_potential(&self, q: &Vec3, kind: RowKind) -> f64 {
        match kind {
            RowKind::Own => self.potential_gradient(q).0,
            _ => self.row_closest(q, kind).map_or(f64::INFINITY, |c| c.distance),
        }
    }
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
                    s.guard_rows(&q, phi, 0.0, 1e-9, true, &mut out);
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
            s.guard_rows(&q, phi, 0.0, tol, sticky, &mut out);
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
        s.guard_rows(&q, s.potential_gradient(&q).0, 0.0, tol, false, &mut out);
        assert!(out.iter().any(|g| (g.distance + 1e-4).abs() < 1e-12 && g.gradient.x > 0.99), "{out:?}");
    }
}
