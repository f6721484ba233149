//! Tests of `surface.rs`.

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
        s.guard_rows(&q, phi, &GuardSearch { margin: 0.0, tol_len: tol, sticky, held: &[], seen: Seen::ALL }, &mut out);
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
