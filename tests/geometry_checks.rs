//! The geometric predicates of tests/common/geometry.rs against known answers: triangles that
//! cross (one way, both ways), touch, are separated by a hair, are coplanar and overlap or
//! not; a vertex just inside and just outside a tetrahedron; the mesh-wide searches (shared
//! vertices left out, the grid against testing every pair, the cost of a call).

mod common;
use common::geometry::*;
use common::self_scenes::{grid, square_cloth};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::box_tets;
use std::time::Instant;

fn v(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

/// The unit right triangle in the plane z = 0.
fn base() -> [Vec3; 3] {
    [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)]
}

/// Both argument orders and every cyclic and reversed order of each triangle's vertices
/// give the same answer, which is returned.
fn intersect(a: [Vec3; 3], b: [Vec3; 3]) -> bool {
    let orders = |t: [Vec3; 3]| {
        [[t[0], t[1], t[2]], [t[1], t[2], t[0]], [t[2], t[0], t[1]], [t[0], t[2], t[1]], [t[2], t[1], t[0]]]
    };
    let first = triangles_intersect(a, b);
    for a2 in orders(a) {
        for b2 in orders(b) {
            assert_eq!(triangles_intersect(a2, b2), first, "order changed the answer: {a2:?} {b2:?}");
            assert_eq!(triangles_intersect(b2, a2), first, "argument order changed the answer: {b2:?} {a2:?}");
        }
    }
    first
}

#[test]
fn a_triangle_through_another_intersects() {
    // b stands in the plane x = 0.25, one edge piercing a's interior at (0.25, 0.25, 0):
    // an edge of b crosses a, no edge of a crosses b
    let b = [v(0.25, 0.25, -1.0), v(0.25, 0.25, 1.0), v(0.25, 3.0, 0.0)];
    assert!(intersect(base(), b));
    // the same, b's piercing edge moved off a (x + y = 1.5 > 1): no intersection
    let b = [v(0.75, 0.75, -1.0), v(0.75, 0.75, 1.0), v(0.75, 3.0, 0.0)];
    assert!(!intersect(base(), b));
}

#[test]
fn two_triangles_linked_like_a_chain_intersect() {
    // each pierces the other through one edge: a in z = 0, b in y = 0.2 reaching from z = -1
    // to z = 1 at x = 0.2 .. 2 (a's edge y = 0 .. 1 at x = 0 is not crossed; a's
    // hypotenuse crosses b's interior and b's edge along x crosses a's interior)
    let b = [v(0.2, 0.2, -1.0), v(2.0, 0.2, -1.0), v(0.2, 0.2, 1.0)];
    assert!(intersect(base(), b));
}

#[test]
fn touching_triangles_intersect_and_a_hair_apart_do_not() {
    // b's vertex on a's interior, b above a
    let b = |z0: f64| [v(0.2, 0.2, z0), v(0.5, 0.2, 1.0), v(0.2, 0.5, 1.0)];
    assert!(intersect(base(), b(0.0)));
    // 1e-9 m above: well outside the 1e-12 relative tolerance
    assert!(!intersect(base(), b(1e-9)));
    // within it (1e-14 of a 1.7 m configuration): taken as touching
    assert!(intersect(base(), b(1e-14)));
    // edge against edge: b's edge crosses a's hypotenuse x + y = 1 at right angles, above it
    let e = |z0: f64| [v(0.25, 0.75, z0), v(0.75, 0.25, z0), v(0.5, 0.5, 1.0)];
    assert!(!intersect(base(), e(1e-9)));
    let crossing = [v(0.75, 0.75, 0.0), v(0.25, 0.25, 1.0), v(0.25, 0.25, -1.0)];
    assert!(intersect(base(), crossing));
    // b's edge lying on a's hypotenuse from the outside (touching along a segment)
    let along = [v(0.8, 0.2, 0.0), v(0.2, 0.8, 0.0), v(0.5, 0.5, 1.0)];
    assert!(intersect(base(), along));
    // vertex to vertex
    assert!(intersect(base(), [v(1.0, 0.0, 0.0), v(2.0, 0.0, 1.0), v(2.0, 1.0, 0.0)]));
}

#[test]
fn separated_triangles_do_not_intersect() {
    // parallel planes 1 cm apart
    assert!(!intersect(base(), base().map(|p| p + v(0.0, 0.0, 0.01))));
    // b's plane cuts a's plane, but on the line x + y = 2, away from a
    assert!(!intersect(base(), [v(1.0, 1.0, -1.0), v(1.0, 1.0, 1.0), v(2.0, 2.0, 0.0)]));
    // boxes overlap, triangles do not: b over a's missing half of the unit square
    assert!(!intersect(base(), [v(1.0, 1.0, 0.1), v(0.6, 1.0, -0.1), v(1.0, 0.6, 0.0)]));
}

#[test]
fn coplanar_triangles_intersect_when_they_overlap() {
    // overlapping (b shifted by a quarter)
    assert!(intersect(base(), base().map(|p| p + v(0.25, 0.25, 0.0))));
    // one inside the other, no edges crossing
    let small = [v(0.1, 0.1, 0.0), v(0.3, 0.1, 0.0), v(0.1, 0.3, 0.0)];
    assert!(intersect(base(), small));
    // star of David: each edge of one crosses edges of the other, no vertex inside
    let up = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.5, 0.9, 0.0)];
    let down = [v(0.0, 0.6, 0.0), v(0.5, -0.3, 0.0), v(1.0, 0.6, 0.0)];
    assert!(intersect(up, down));
    // sharing an edge
    assert!(intersect(base(), [v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(1.0, 1.0, 0.0)]));
    // disjoint: the other half of the unit square, moved 1e-9 away along the diagonal
    let d = 1e-9;
    assert!(!intersect(base(), [v(1.0 + d, d, 0.0), v(1.0 + d, 1.0 + d, 0.0), v(d, 1.0 + d, 0.0)]));
    // disjoint, far
    assert!(!intersect(base(), base().map(|p| p + v(2.0, 0.0, 0.0))));
}

#[test]
fn degenerate_triangles_are_their_edges() {
    // a needle (all three vertices on a line) through a's interior, and one beside it
    let needle = |x: f64| [v(x, 0.2, -1.0), v(x, 0.2, 1.0), v(x, 0.2, 0.5)];
    assert!(intersect(base(), needle(0.2)));
    assert!(!intersect(base(), needle(0.9)));
    // two needles that cross, and two that miss by 1 mm
    let n1 = [v(-1.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 0.0, 0.0)];
    assert!(intersect(n1, [v(0.0, -1.0, 0.0), v(0.0, 1.0, 0.0), v(0.0, 0.5, 0.0)]));
    assert!(!intersect(n1, [v(0.0, -1.0, 1e-3), v(0.0, 1.0, 1e-3), v(0.0, 0.5, 1e-3)]));
}

/// Every pair of triangles of a mesh tested, no grid: the reference for the grid searches.
fn brute_pairs(p: &[Vec3], t: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in 0..t.len() {
        for j in i + 1..t.len() {
            if t[i].iter().any(|a| t[j].contains(a)) {
                continue;
            }
            if triangles_intersect(t[i].map(|k| p[k as usize]), t[j].map(|k| p[k as usize])) {
                out.push((i as u32, j as u32));
            }
        }
    }
    out
}

#[test]
fn a_flat_cloth_and_its_neighbours_do_not_count() {
    // a flat grid: every triangle touches its neighbours (shared vertices), no other
    let (p, t) = square_cloth(1.0, 20, 0.3);
    assert!(intersecting_pairs(&p, &t).is_empty());
    // one quad: its two triangles share an edge
    let (p, t) = grid(Vec3::zeros(), Vec3::x(), Vec3::z(), 1, 1);
    assert!(triangles_intersect(t[0].map(|k| p[k as usize]), t[1].map(|k| p[k as usize])));
    assert!(intersecting_pairs(&p, &t).is_empty());
    // a strip of 10 x 1 cells of 0.1 m along x folded back over itself at x = 0.5, the
    // returning half tilted, y = 0.1 x - 0.032, so that it passes through the flat half
    // along x = 0.32, inside flat cell 3 (triangles 6: z <= x - 0.3 and 7: z >= x - 0.3)
    // and returning cell 6 (from x 0.4 to 0.3; triangles 12: z <= 0.4 - x, 13: above). On
    // that line 6 holds z in [0, 0.02], 7 [0.02, 0.1], 12 [0, 0.08], 13 [0.08, 0.1]: the
    // overlapping pairs are (6, 12), (7, 12), (7, 13). The triangles at the fold share its
    // vertices and are left out.
    let (mut p, t) = grid(Vec3::zeros(), v(0.1, 0.0, 0.0), v(0.0, 0.0, 0.1), 10, 1);
    for q in &mut p {
        if q.x > 0.5 + 1e-9 {
            let x = 1.0 - q.x;
            *q = v(x, 0.1 * x - 0.032, q.z);
        }
    }
    let found = intersecting_pairs(&p, &t);
    assert_eq!(found, vec![(6, 12), (7, 12), (7, 13)]);
    assert_eq!(found, brute_pairs(&p, &t));
}

#[test]
fn two_crossing_sheets_intersect_along_the_line_where_they_cross() {
    // a horizontal 1 m sheet of 4 x 4 cells at y = 0 (x, z in [-0.5, 0.5]) and a vertical
    // one in the plane x = 0.1 with its grid shifted (y from -0.4, z from -0.45), as one
    // mesh. They meet along the line x = 0.1, y = 0: the horizontal sheet's triangles of the
    // cell column x in [0, 0.25] cut it into pieces with ends at z = -0.5 + 0.25 k and 0.1
    // beyond, the vertical sheet's row y in [-0.15, 0.1] at z = -0.45 + 0.25 k and 0.15
    // beyond. No two ends coincide, so every piece of the common refinement over the
    // common range [-0.45, 0.5] is one intersecting pair: 7 + 7 interior ends, 15 pairs,
    // 8 triangles of each sheet.
    let n = 4;
    let h = 1.0 / n as f64;
    let (pa, ta) = square_cloth(1.0, n, 0.0);
    let (pb, tb) = grid(v(0.1, -0.4, -0.45), v(0.0, h, 0.0), v(0.0, 0.0, h), n, n);
    let mut p = pa.clone();
    p.extend(&pb);
    let offset = pa.len() as u32;
    let mut t = ta.clone();
    t.extend(tb.iter().map(|tri| tri.map(|k| k + offset)));
    let found = intersecting_pairs(&p, &t);
    assert_eq!(found.len(), 15, "{found:?}");
    assert_eq!(found, brute_pairs(&p, &t));
    let horizontal: std::collections::BTreeSet<u32> = found.iter().map(|&(i, _)| i).collect();
    let vertical: std::collections::BTreeSet<u32> = found.iter().map(|&(_, j)| j).collect();
    assert_eq!((horizontal.len(), vertical.len()), (8, 8));
    // square_cloth's triangle 2 (i + n j) + 0/1 is in the cell of column j along x
    assert!(horizontal.iter().all(|&i| (i / 2) as usize / n == 2), "{horizontal:?}");
    // the same sheets as two meshes
    let m = ta.len() as u32;
    let between = intersecting_pairs_between(&pa, &ta, &pb, &tb);
    assert_eq!(between, found.iter().map(|&(i, j)| (i, j - m)).collect::<Vec<_>>());
    // the vertical sheet moved to x = 0.6, beyond the horizontal one: nothing
    let moved: Vec<Vec3> = pb.iter().map(|q| q + v(0.5, 0.0, 0.0)).collect();
    assert!(intersecting_pairs_between(&pa, &ta, &moved, &tb).is_empty());
}

/// A deterministic pseudo-random sequence in [0, 1) (64-bit LCG, top 53 bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn the_grid_finds_what_testing_every_pair_finds() {
    // 600 random triangles of ~5 cm in a 30 cm box (no shared vertices): dense overlaps
    let mut r = Lcg(7);
    let mut p = Vec::new();
    let mut t = Vec::new();
    for k in 0..600u32 {
        let c = v(r.next(), r.next(), r.next()) * 0.3;
        for _ in 0..3 {
            p.push(c + v(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5) * 0.05);
        }
        t.push([3 * k, 3 * k + 1, 3 * k + 2]);
    }
    let found = intersecting_pairs(&p, &t);
    let expected = brute_pairs(&p, &t);
    assert!(expected.len() > 50, "the test should have intersections to find: {}", expected.len());
    assert_eq!(found, expected);
    // between: the first 300 against the last 300
    let (ta, tb) = t.split_at(300);
    let tb: Vec<[u32; 3]> = tb.iter().map(|x| x.map(|k| k - 900)).collect();
    let between = intersecting_pairs_between(&p[..900], ta, &p[900..], &tb);
    let expected: Vec<(u32, u32)> =
        expected.iter().filter(|&&(i, j)| i < 300 && j >= 300).map(|&(i, j)| (i, j - 300)).collect();
    assert_eq!(between, expected);
}

#[test]
fn a_call_over_2000_triangles_costs_well_under_a_millisecond() {
    // a 32 x 32 cloth (2048 triangles) crumpled by two crossing waves: many boxes overlap
    let (mut p, t) = square_cloth(1.0, 32, 0.0);
    for q in &mut p {
        q.y = 0.05 * (12.0 * q.x).sin() * (9.0 * q.z).cos();
    }
    assert_eq!(t.len(), 2048);
    let found = intersecting_pairs(&p, &t);
    assert!(found.is_empty());
    let (calls, start) = (200, Instant::now());
    for _ in 0..calls {
        std::hint::black_box(intersecting_pairs(std::hint::black_box(&p), &t));
    }
    let ms = start.elapsed().as_secs_f64() * 1e3 / calls as f64;
    eprintln!("intersecting_pairs over {} triangles: {ms:.3} ms per call", t.len());
    // generous against a loaded 2-core machine (measured well under 1 ms)
    assert!(ms < 10.0, "{ms} ms per call");
}

/// The unit corner tetrahedron: faces x = 0, y = 0, z = 0 and x + y + z = 1.
fn unit_tet() -> [Vec3; 4] {
    [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.0, 0.0, 1.0)]
}

#[test]
fn a_vertex_just_inside_a_tet_is_in_it_and_just_outside_is_not() {
    let t = unit_tet();
    let reversed = [t[0], t[2], t[1], t[3]]; // the other orientation: same answers
    let both = |p: Vec3| {
        let a = point_in_tet(p, t);
        assert_eq!(a, point_in_tet(p, reversed), "orientation changed the answer at {p:?}");
        a
    };
    assert!(both(v(0.25, 0.25, 0.25)));
    let d = depth_in_tet(&v(0.25, 0.25, 0.25), &t).unwrap();
    // the centroid's distance to the slanted face, 0.25 / sqrt(3) (the others are 0.25)
    assert!((d - 0.25 / 3f64.sqrt()).abs() < 1e-15, "{d}");
    // 2 TET_DEPTH inside the face z = 0: in; half TET_DEPTH: not deep enough
    assert!(both(v(0.2, 0.2, 2.0 * TET_DEPTH)));
    assert!(!both(v(0.2, 0.2, 0.5 * TET_DEPTH)));
    // on the face, 1e-9 outside, far outside
    assert!(!both(v(0.2, 0.2, 0.0)));
    assert!(!both(v(0.2, 0.2, -1e-9)));
    assert!(!both(v(2.0, 2.0, 2.0)));
    // just inside and just outside the slanted face x + y + z = 1, from its centroid
    // along its normal (the other faces are 1/3 away)
    let slanted = |inward: f64| v(1.0, 1.0, 1.0) * (1.0 / 3.0 - inward / 3f64.sqrt());
    assert!(both(slanted(2.0 * TET_DEPTH)));
    assert!(!both(slanted(0.5 * TET_DEPTH)));
    assert!(!both(slanted(-1e-9)));
    // a corner is not inside its own tet
    assert!(!both(t[1]));
    // a flat tet has no inside
    let flat = [t[0], t[1], t[2], v(0.3, 0.3, 0.0)];
    assert!(depth_in_tet(&v(0.1, 0.1, 0.0), &flat).is_none());
    assert!(!point_in_tet(v(0.1, 0.1, 0.0), flat));
    // another depth
    assert!(point_in_tet_deeper_than(v(0.2, 0.2, 0.01), t, 0.005));
    assert!(!point_in_tet_deeper_than(v(0.2, 0.2, 0.01), t, 0.02));
}

#[test]
fn a_vertex_moved_into_a_foreign_tet_is_found_and_only_there() {
    // 2 x 1 x 1 cells of 6 tets, 0.1 m: nothing inside anything at rest
    let (mut p, t) = box_tets(Vec3::zeros(), v(0.2, 0.1, 0.1), [2, 1, 1]);
    assert!(vertices_in_foreign_tets(&p, &t).is_empty());
    // vertex 0 (the corner at the origin) into the centroid of a tet of the far cell
    let far = t.iter().position(|tet| tet.iter().all(|&k| p[k as usize].x > 0.05)).unwrap();
    assert!(!t[far].contains(&0));
    let centroid = t[far].iter().map(|&k| p[k as usize]).sum::<Vec3>() / 4.0;
    p[0] = centroid;
    assert_eq!(vertices_in_foreign_tets(&p, &t), vec![(0, far as u32)]);
    // back out, just beside the box (1e-9 m): nothing
    p[0] = v(0.15, 0.05, -1e-9);
    assert!(vertices_in_foreign_tets(&p, &t).is_empty());
    // onto the boundary of tets not its own: in one cube of 6 Kuhn tets, the main
    // diagonal (vertex 0 to vertex 7) is an edge of all 6; vertex 2 moved to its midpoint
    // is on the boundary of the tets it is not a corner of, inside none of them
    let (mut q, t1) = box_tets(Vec3::zeros(), v(0.1, 0.1, 0.1), [1, 1, 1]);
    assert!(t1.iter().all(|tet| tet.contains(&0) && tet.contains(&7)));
    assert!(t1.iter().any(|tet| !tet.contains(&2)));
    q[2] = (q[0] + q[7]) / 2.0;
    assert!(vertices_in_foreign_tets(&q, &t1).is_empty());
}
