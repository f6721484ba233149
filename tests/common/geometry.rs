//! Geometric predicates in f64 for the self-contact tests: where the vertices actually are,
//! independent of the library's contact model. Two triangles that share a point, a vertex
//! inside a tetrahedron, and the same over whole meshes through a uniform grid of bounding
//! boxes (every step of a test calls them, so each call over ~2000 triangles costs well under
//! a millisecond).
//!
//! Tolerances. Every decision "is this length zero" compares against [`REL_TOL`] x the size
//! of what is compared (the diagonal of the two triangles' common bounding box, or of the
//! whole mesh for the grid's padding). Coordinates of O(1 m) carry f64 round-off of ~1e-16 m,
//! and the plane distances and in-plane distances below, formed from cross products of
//! differences, a few times that; 1e-12 x the size is 10^4 above it, so a decision is never
//! decided by round-off in general position, and 10^8 below the smallest gap the physics
//! keeps between sheets (half a shell's 1 mm thickness), so a real gap is never mistaken for
//! contact. Within that tolerance "touching" counts as intersecting: the predicates report
//! closed sets meeting.
//!
//! A vertex is inside a tetrahedron only when it is deeper than a stated depth (its distance
//! to the tetrahedron's boundary): [`TET_DEPTH`] by default, see there.

use smoothcontact::math::Vec3;

/// Relative length tolerance: a length below `REL_TOL` x the size of the configuration is
/// taken as zero (see the module doc).
pub const REL_TOL: f64 = 1e-12;

/// Depth (m) by which a vertex must be inside a tetrahedron for [`point_in_tet`] to count it:
/// 10 um. Contact keeps a point outside a smooth surface to the step's length tolerance
/// (1e-6 x the scene's size, ~1 um here) and the smooth surface lies within a few um of the
/// facets it interpolates where they meet at an angle (the 1e-5 m the other contact tests of
/// this suite allow for the same reason); a vertex that passed through its own body is
/// millimetres inside. Use [`point_in_tet_deeper_than`] for another depth.
pub const TET_DEPTH: f64 = 1e-5;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    fn of(points: &[Vec3]) -> Aabb {
        let mut b = Aabb { lo: points[0], hi: points[0] };
        for p in &points[1..] {
            b.lo = b.lo.inf(p);
            b.hi = b.hi.sup(p);
        }
        b
    }

    fn padded(self, pad: f64) -> Aabb {
        Aabb { lo: self.lo.add_scalar(-pad), hi: self.hi.add_scalar(pad) }
    }

    fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.lo[k] <= o.hi[k] && o.lo[k] <= self.hi[k])
    }

    fn diagonal(&self) -> f64 {
        (self.hi - self.lo).norm()
    }

    fn max_extent(&self) -> f64 {
        (self.hi - self.lo).max()
    }
}

/// The sign of `x` with |x| <= tol taken as 0.
fn sign(x: f64, tol: f64) -> i8 {
    if x > tol {
        1
    } else if x < -tol {
        -1
    } else {
        0
    }
}

/// The plane of a triangle: a point on it and the unit normal (the triangle is
/// counter-clockwise about it).
struct Plane {
    origin: Vec3,
    normal: Vec3,
}

impl Plane {
    /// `None` for a triangle whose height over its longest edge is within `tol` of zero (a
    /// segment or a point, as far as the tolerance can tell).
    fn of(t: &[Vec3; 3], tol: f64) -> Option<Plane> {
        let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
        let longest = edges(t).map(|(p, q)| (q - p).norm_squared()).fold(0.0, f64::max);
        // |n| = longest edge x the height over it
        let n2 = n.norm_squared();
        if longest == 0.0 || n2 <= tol * tol * longest {
            return None;
        }
        Some(Plane { origin: t[0], normal: n / n2.sqrt() })
    }

    fn distance(&self, p: &Vec3) -> f64 {
        self.normal.dot(&(p - self.origin))
    }
}

/// The three edges of a triangle.
fn edges(t: &[Vec3; 3]) -> impl Iterator<Item = (Vec3, Vec3)> + '_ {
    (0..3).map(move |k| (t[k], t[(k + 1) % 3]))
}

/// Whether `x`, taken to lie in the plane of `t` (its distance from it is ignored), is in
/// the triangle: its in-plane distance to each edge line, positive inside, is >= -tol.
fn point_in_triangle(x: &Vec3, t: &[Vec3; 3], plane: &Plane, tol: f64) -> bool {
    edges(t).all(|(u, v)| {
        let e = v - u;
        // the triangle is counter-clockwise about the normal: inside is to the left of e
        e.cross(&(x - u)).dot(&plane.normal) >= -tol * e.norm()
    })
}

/// The distance between segments [p1, q1] and [p2, q2] (closest points of the two lines,
/// clamped to the segments). The parallel test and the line parameter use |d1 x d2|^2 and
/// (d2 x r).(d1 x d2) rather than their expanded forms a e - b^2 and b f - c e (equal by
/// Lagrange's identity), which cancel catastrophically for nearly parallel segments.
fn segment_distance(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e) = (d1.norm_squared(), d2.norm_squared());
    let (s, t) = if a == 0.0 && e == 0.0 {
        (0.0, 0.0)
    } else if a == 0.0 {
        (0.0, (d2.dot(&r) / e).clamp(0.0, 1.0))
    } else if e == 0.0 {
        ((-d1.dot(&r) / a).clamp(0.0, 1.0), 0.0)
    } else {
        let (b, c, f) = (d1.dot(&d2), d1.dot(&r), d2.dot(&r));
        let cross = d1.cross(&d2);
        let denom = cross.norm_squared();
        // parallel (to the last bits): any s works for the lines; start from p1's end
        let s = if denom > f64::EPSILON * f64::EPSILON * a * e {
            (d2.cross(&r).dot(&cross) / denom).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let t = (b * s + f) / e;
        if t < 0.0 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else if t > 1.0 {
            (((b - c) / a).clamp(0.0, 1.0), 1.0)
        } else {
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// Whether segment [p, q], lying in the plane of `t` (to the tolerance), meets `t`: an end
/// inside it or the segment within `tol` of one of its edges.
fn coplanar_segment_meets_triangle(p: &Vec3, q: &Vec3, t: &[Vec3; 3], plane: &Plane, tol: f64) -> bool {
    point_in_triangle(p, t, plane, tol)
        || point_in_triangle(q, t, plane, tol)
        || edges(t).any(|(u, v)| segment_distance(p, q, &u, &v) <= tol)
}

/// Whether segment [p, q] meets triangle `t` (with its plane).
fn segment_meets_triangle(p: &Vec3, q: &Vec3, t: &[Vec3; 3], plane: &Plane, tol: f64) -> bool {
    let (dp, dq) = (plane.distance(p), plane.distance(q));
    let (sp, sq) = (sign(dp, tol), sign(dq, tol));
    if sp == sq && sp != 0 {
        return false; // both ends strictly on one side
    }
    if sp == 0 && sq == 0 {
        return coplanar_segment_meets_triangle(p, q, t, plane, tol);
    }
    let x = if sp == 0 {
        *p
    } else if sq == 0 {
        *q
    } else {
        p + (q - p) * (dp / (dp - dq))
    };
    point_in_triangle(&x, t, plane, tol)
}

/// Whether two triangles share a point (closed triangles; touching within the tolerance of
/// the module doc counts). General position: some edge of one meets the other (the two
/// triangles' intersection is a segment of the line where their planes meet, and each end
/// of it is on an edge of one triangle, inside the other). Coplanar triangles: an edge of
/// one meets the other, or one lies inside the other. A degenerate triangle (a segment or a
/// point, to the tolerance) is taken as its edges.
pub fn triangles_intersect(a: [Vec3; 3], b: [Vec3; 3]) -> bool {
    let (ba, bb) = (Aabb::of(&a), Aabb::of(&b));
    let tol = REL_TOL * Aabb { lo: ba.lo.inf(&bb.lo), hi: ba.hi.sup(&bb.hi) }.diagonal();
    if !ba.padded(tol).overlaps(&bb) {
        return false;
    }
    // one triangle strictly on one side of the other's plane: apart (the common case of
    // neighbours in a mesh, tested first)
    let one_side = |t: &[Vec3; 3], plane: &Plane| {
        let s = t.map(|p| sign(plane.distance(&p), tol));
        (s.iter().all(|&s| s == 1) || s.iter().all(|&s| s == -1), s.iter().all(|&s| s == 0))
    };
    let pa = Plane::of(&a, tol);
    let mut coplanar = false;
    if let Some(pa) = &pa {
        let (apart, in_plane) = one_side(&b, pa);
        if apart {
            return false;
        }
        coplanar = in_plane;
    }
    let pb = Plane::of(&b, tol);
    if let Some(pb) = &pb {
        if !coplanar && one_side(&a, pb).0 {
            return false;
        }
    }
    match (pa, pb) {
        (Some(pa), Some(pb)) if coplanar => {
            edges(&a).any(|(p, q)| coplanar_segment_meets_triangle(&p, &q, &b, &pb, tol))
                || point_in_triangle(&b[0], &a, &pa, tol)
        }
        (Some(pa), Some(pb)) => {
            edges(&a).any(|(p, q)| segment_meets_triangle(&p, &q, &b, &pb, tol))
                || edges(&b).any(|(p, q)| segment_meets_triangle(&p, &q, &a, &pa, tol))
        }
        (None, Some(pb)) => edges(&a).any(|(p, q)| segment_meets_triangle(&p, &q, &b, &pb, tol)),
        (Some(pa), None) => edges(&b).any(|(p, q)| segment_meets_triangle(&p, &q, &a, &pa, tol)),
        (None, None) => edges(&a).any(|(p, q)| edges(&b).any(|(u, v)| segment_distance(&p, &q, &u, &v) <= tol)),
    }
}

/// The distance from `p` to the boundary of tetrahedron `t` when `p` is inside it (the
/// smallest distance to the four face planes, each measured towards the opposite corner);
/// negative outside; `None` for a tetrahedron of no volume (its height over some face within
/// the relative tolerance of zero: it has no inside).
pub fn depth_in_tet(p: &Vec3, t: &[Vec3; 4]) -> Option<f64> {
    let size = Aabb::of(t).diagonal();
    let mut depth = f64::INFINITY;
    for k in 0..4 {
        let [f0, f1, f2] = [t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]];
        let n = (f1 - f0).cross(&(f2 - f0));
        let height = n.dot(&(t[k] - f0));
        if n.norm() == 0.0 || height.abs() <= REL_TOL * size * n.norm() {
            return None;
        }
        // the unit normal of face k, pointing towards corner k
        let inward = n * (height.signum() / n.norm());
        depth = depth.min(inward.dot(&(p - f0)));
    }
    Some(depth)
}

/// Whether `p` is inside tetrahedron `t` by more than `depth` (m): its distance to the
/// tetrahedron's boundary exceeds `depth`. A tetrahedron of no volume contains nothing.
pub fn point_in_tet_deeper_than(p: Vec3, t: [Vec3; 4], depth: f64) -> bool {
    depth_in_tet(&p, &t).is_some_and(|d| d > depth)
}

/// Whether `p` is strictly inside tetrahedron `t`, by more than [`TET_DEPTH`].
pub fn point_in_tet(p: Vec3, t: [Vec3; 4]) -> bool {
    point_in_tet_deeper_than(p, t, TET_DEPTH)
}

/// Every pair `(i, j)`, `i < j`, of boxes that overlap, once each, sorted, through a uniform
/// grid: each box is entered in every cell it overlaps (cells of the mean box extent, so a
/// typical box is in a few), and a pair is reported by the one cell holding the low corner
/// of the two boxes' overlap. `keep(i, j)` is asked first, so that callers skip pairs they
/// never want tested (two triangles of the same mesh in a between-meshes query).
fn overlapping_pairs(boxes: &[Aabb], keep: impl Fn(u32, u32) -> bool) -> Vec<(u32, u32)> {
    if boxes.is_empty() {
        return Vec::new();
    }
    let mut all = boxes[0];
    for b in boxes {
        all.lo = all.lo.inf(&b.lo);
        all.hi = all.hi.sup(&b.hi);
    }
    // a run that blew up: say so rather than build a grid of no meaning
    assert!(all.diagonal().is_finite(), "non-finite positions (the boxes span {:?} .. {:?})", all.lo, all.hi);
    let extents: Vec<f64> = boxes.iter().map(Aabb::max_extent).filter(|&e| e > 0.0).collect();
    let mean = if extents.is_empty() { 1.0 } else { extents.iter().sum::<f64>() / extents.len() as f64 };
    // cells of twice the mean extent (a typical box in 1 or 2 cells along each axis), at
    // most 1024 along an axis (keys below 2^30), so that a few far outliers do not make the
    // grid fine everywhere
    let cell = (2.0 * mean).max(all.max_extent() / 1024.0);
    let counts: [u64; 3] = std::array::from_fn(|k| ((all.hi[k] - all.lo[k]) / cell) as u64 + 1);
    let coord = |x: f64, k: usize| (((x - all.lo[k]) / cell) as u64).min(counts[k] - 1);
    let key = |c: [u64; 3]| c[0] + counts[0] * (c[1] + counts[1] * c[2]);
    let cell_of = |p: &Vec3| key(std::array::from_fn(|k| coord(p[k], k)));
    // (cell key << 32) | box: sorting groups each cell's boxes
    let mut entries: Vec<u64> = Vec::with_capacity(4 * boxes.len());
    for (i, b) in boxes.iter().enumerate() {
        let (lo, hi): ([u64; 3], [u64; 3]) =
            (std::array::from_fn(|k| coord(b.lo[k], k)), std::array::from_fn(|k| coord(b.hi[k], k)));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    entries.push(key([x, y, z]) << 32 | i as u64);
                }
            }
        }
    }
    entries.sort_unstable();
    let mut pairs = Vec::new();
    for run in entries.chunk_by(|a, b| a >> 32 == b >> 32) {
        let here = run[0] >> 32;
        for (n, &i) in run.iter().enumerate() {
            let (i, bi) = (i as u32, &boxes[i as u32 as usize]);
            for &j in &run[n + 1..] {
                let (j, bj) = (j as u32, &boxes[j as u32 as usize]);
                if bi.overlaps(bj) && keep(i, j) && cell_of(&bi.lo.sup(&bj.lo)) == here {
                    pairs.push((i, j));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// The bounding boxes of `triangles`, padded by `pad`.
fn triangle_boxes(positions: &[Vec3], triangles: &[[u32; 3]], pad: f64) -> Vec<Aabb> {
    triangles.iter().map(|t| Aabb::of(&t.map(|v| positions[v as usize])).padded(pad)).collect()
}

/// The grid's padding for a set of points: the relative tolerance of their diagonal (at
/// least what any one pair's test tolerates, since a pair is smaller than the set).
fn padding(positions: &[Vec3]) -> f64 {
    if positions.is_empty() {
        0.0
    } else {
        REL_TOL * Aabb::of(positions).diagonal()
    }
}

fn corners<const N: usize>(positions: &[Vec3], element: &[u32; N]) -> [Vec3; N] {
    element.map(|v| positions[v as usize])
}

/// Every pair `(i, j)`, `i < j`, of triangles of one mesh that share no vertex and intersect
/// ([`triangles_intersect`]), sorted. Triangles that share a vertex or an edge touch there
/// by construction and are left out.
pub fn intersecting_pairs(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let boxes = triangle_boxes(positions, triangles, padding(positions));
    let disjoint = |i: u32, j: u32| {
        let (a, b) = (&triangles[i as usize], &triangles[j as usize]);
        !a.iter().any(|v| b.contains(v))
    };
    let mut pairs = overlapping_pairs(&boxes, disjoint);
    pairs.retain(|&(i, j)| {
        triangles_intersect(corners(positions, &triangles[i as usize]), corners(positions, &triangles[j as usize]))
    });
    pairs
}

/// Every pair `(i, j)` of a triangle `i` of mesh a and a triangle `j` of mesh b that
/// intersect, sorted.
pub fn intersecting_pairs_between(pa: &[Vec3], ta: &[[u32; 3]], pb: &[Vec3], tb: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let pad = padding(pa).max(padding(pb));
    let mut boxes = triangle_boxes(pa, ta, pad);
    boxes.extend(triangle_boxes(pb, tb, pad));
    let n = ta.len() as u32;
    // indices below n are a's triangles, from n on b's; a pair (i, j) has i < j
    let across = |i: u32, j: u32| i < n && j >= n;
    let mut pairs = overlapping_pairs(&boxes, across);
    pairs.retain(|&(i, j)| triangles_intersect(corners(pa, &ta[i as usize]), corners(pb, &tb[(j - n) as usize])));
    pairs.iter_mut().for_each(|p| p.1 -= n);
    pairs
}

/// Every `(vertex, tet)` such that the vertex is inside the tetrahedron by more than
/// [`TET_DEPTH`] and is not one of its corners, sorted.
pub fn vertices_in_foreign_tets(positions: &[Vec3], tets: &[[u32; 4]]) -> Vec<(u32, u32)> {
    vertices_in_foreign_tets_deeper_than(positions, tets, TET_DEPTH)
}

/// [`vertices_in_foreign_tets`] with a depth of one's own (m).
pub fn vertices_in_foreign_tets_deeper_than(positions: &[Vec3], tets: &[[u32; 4]], depth: f64) -> Vec<(u32, u32)> {
    let pad = padding(positions);
    // tets first, then every vertex as a box of no extent
    let mut boxes: Vec<Aabb> = tets.iter().map(|t| Aabb::of(&corners(positions, t)).padded(pad)).collect();
    boxes.extend(positions.iter().map(|&p| Aabb { lo: p, hi: p }));
    let n = tets.len() as u32;
    let foreign = |i: u32, j: u32| i < n && j >= n && !tets[i as usize].contains(&(j - n));
    let mut found: Vec<(u32, u32)> = overlapping_pairs(&boxes, foreign)
        .into_iter()
        .filter(|&(t, v)| {
            point_in_tet_deeper_than(positions[(v - n) as usize], corners(positions, &tets[t as usize]), depth)
        })
        .map(|(t, v)| (v - n, t))
        .collect();
    found.sort_unstable();
    found
}
