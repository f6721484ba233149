//! Tests of the rigid-frame surfaces (`cache.rs`).

use super::*;
use crate::body::rigid::rotation_of;
use crate::contact::Seen;
use crate::mesh::generate::{box_triangles, icosphere};

/// A 0.3 x 0.2 x 0.4 m box and a sphere of radius 0.15 m in their body frames, away from
/// the origin, with a centre of mass that is not a vertex.
fn meshes() -> Vec<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let lo = Vec3::new(0.4, -0.1, 0.2);
    vec![box_triangles(lo, lo + Vec3::new(0.3, 0.2, 0.4)), icosphere(Vec3::new(0.1, 0.3, -0.2), 0.15, 2)]
}

fn centroid(p: &[Vec3]) -> Vec3 {
    p.iter().sum::<Vec3>() / p.len() as f64
}

/// A turned and moved frame for a body whose centre (body frame) is `body_center`.
fn frame(body_center: Vec3, theta: Vec3, center: Vec3) -> RigidFrame {
    let r0 = rotation_of(&Vec3::new(0.3, -0.7, 0.4));
    RigidFrame { rotation: rotation_of(&theta) * r0, center, body_center }
}

/// Query points around the placed body: on rays from its centre through its vertices and
/// face centres, at 0.2 .. 1.5 times the kernel radius outside the surface (along the ray,
/// so near faces, edges and corners).
fn queries(p: &[Vec3], t: &[[u32; 3]], f: &RigidFrame, radius: f64) -> Vec<Vec3> {
    let c = centroid(p);
    let mut targets: Vec<Vec3> = p.to_vec();
    targets.extend(t.iter().map(|tri| (p[tri[0] as usize] + p[tri[1] as usize] + p[tri[2] as usize]) / 3.0));
    let mut out = Vec::new();
    for (i, x) in targets.iter().enumerate() {
        let d = (x - c).normalize();
        let s = [0.2, 0.5, 0.9, 1.5][i % 4] * radius;
        out.push(f.to_world(&(x + s * d)));
    }
    out
}

/// A rigid body's surface kept in its frame reads what the same surface moved to the
/// body's vertex positions reads: phi and the world gradient, at points around a turned and
/// moved box and sphere (both models). Known answer: the world surface; 1e-9 m and 1e-7
/// covers the round-off of the two evaluations (coordinates about 1 m, sample grids built
/// in different frames).
#[test]
fn a_surface_in_the_body_frame_reads_the_moved_surface() {
    for (p, t) in meshes() {
        for model in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
            let params = ContactParams { surface: model, ..Default::default() };
            let local = ContactSurface::new(&p, &t, &params).unwrap();
            let f = frame(centroid(&p), Vec3::new(0.2, 0.1, -0.3), Vec3::new(1.0, 2.0, -0.5));
            let moved: Vec<Vec3> = p.iter().map(|x| f.to_world(x)).collect();
            let mut world = ContactSurface::new(&p, &t, &params).unwrap();
            world.update(&moved);
            let view = SurfaceView::rigid(&local, f);
            let mut jac = Vec::new();
            for q in queries(&p, &t, &f, local.radius()) {
                let (a, b) = (view.potential_gradient(&q, Seen::ALL), world.potential_gradient(&q));
                assert!((a.0 - b.0).abs() < 1e-9, "{model:?} q {q:?}: phi {} vs {}", a.0, b.0);
                let (qa, qb) = (view.query(&q, 0.0, Seen::ALL, &mut jac), world.query(&q, 0.0, &mut Vec::new()));
                assert_eq!(qa.is_some(), qb.is_some(), "{model:?} q {q:?}: in reach in one frame only");
                // beyond reach the background's gradient points at the closest sample, and
                // the box's symmetric samples tie: compare gradients within reach only
                if qa.is_some() {
                    assert!((a.1 - b.1).norm() < 1e-7, "{model:?} q {q:?}: grad {:?} vs {:?}", a.1, b.1);
                }
            }
        }
    }
}

/// The Jacobian of a row on a rigid surface body, against central differences of phi under
/// a small rigid motion of the body (the query point fixed): a translation of the centre
/// along each axis, and a turn about each world axis through the centre (`R <-
/// exp([e_k eps]x) R`, the step's rotation unknown). The row's entries `j_v` at the vertex
/// positions x_v reach the body's nodes as `DofMap::vertex_nodes` maps them: `sum j_v` on
/// the centre and `sum (x_v - c) x j_v` on the rotation. Smooth: the own row through
/// [`SurfaceView::rigid_jacobian`] on the closest triangle; polygonal: the rotated
/// closest-point Jacobian. eps 1e-6 m / rad: truncation O(eps^2 phi''') about 1e-11, round-off
/// 1e-16 / 1e-6 = 1e-10; 1e-6 is far below the O(1) derivatives and far above both.
#[test]
fn a_rigid_rows_jacobian_matches_finite_differences_of_a_rigid_motion() {
    let eps = 1e-6;
    let mut checked = 0;
    for (p, t) in meshes() {
        for model in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
            let params = ContactParams { surface: model, ..Default::default() };
            let local = ContactSurface::new(&p, &t, &params).unwrap();
            let (bc, theta, c) = (centroid(&p), Vec3::new(0.2, 0.1, -0.3), Vec3::new(1.0, 2.0, -0.5));
            let f = frame(bc, theta, c);
            let phi_at = |f: RigidFrame, q: &Vec3| SurfaceView::rigid(&local, f).potential_gradient(q, Seen::ALL).0;
            let view = SurfaceView::rigid(&local, f);
            let mut jac = Vec::new();
            for q in queries(&p, &t, &f, local.radius()) {
                let Some((phi, g)) = view.query(&q, 0.0, Seen::ALL, &mut jac) else { continue };
                if model == SurfaceModel::Smooth {
                    assert!(jac.is_empty(), "a rigid smooth query leaves the per-vertex Jacobian empty");
                    let tri = view.closest_point(&q, Seen::ALL).unwrap().triangle;
                    view.rigid_jacobian(tri, &q, &g, &mut jac);
                    assert_eq!(jac.len(), 3);
                }
                let x_of = |v: u32| f.to_world(&p[v as usize]);
                let d_center: Vec3 = jac.iter().map(|e| e.1).sum();
                let d_turn: Vec3 = jac.iter().map(|e| (x_of(e.0) - c).cross(&e.1)).sum();
                for k in 0..3 {
                    let e = Vec3::ith(k, eps);
                    let moved = |sign: f64| RigidFrame { center: c + sign * e, ..f };
                    let fd_c = (phi_at(moved(1.0), &q) - phi_at(moved(-1.0), &q)) / (2.0 * eps);
                    let turned = |sign: f64| RigidFrame { rotation: rotation_of(&(sign * e)) * f.rotation, ..f };
                    let fd_t = (phi_at(turned(1.0), &q) - phi_at(turned(-1.0), &q)) / (2.0 * eps);
                    assert!(
                        (fd_c - d_center[k]).abs() < 1e-6,
                        "{model:?} q {q:?} phi {phi}: d/dc_{k} {fd_c} vs {}",
                        d_center[k]
                    );
                    assert!(
                        (fd_t - d_turn[k]).abs() < 1e-6,
                        "{model:?} q {q:?} phi {phi}: d/dtheta_{k} {fd_t} vs {}",
                        d_turn[k]
                    );
                }
                // the invariance the rows rely on: -g and -(q - c) x g
                assert!((d_center + g).norm() < 1e-9 && (d_turn + (q - c).cross(&g)).norm() < 1e-9);
                checked += 1;
            }
        }
    }
    assert!(checked > 50, "{checked} points in reach");
}

/// The forces at a triangle's corners carry a wrench exactly, whatever its direction: their
/// sum is -g and their moment about any point o is that of -g applied at q (known answer);
/// for g normal to the triangle they are the barycentric split at the foot of q.
#[test]
fn rigid_row_forces_keep_the_sum_and_the_moment() {
    let (p, t) = box_triangles(Vec3::zeros(), Vec3::repeat(1.0));
    let params = ContactParams::default();
    let s = ContactSurface::new(&p, &t, &params).unwrap();
    let f = frame(Vec3::repeat(0.5), Vec3::new(0.0, 0.4, 0.0), Vec3::new(0.0, 0.5, 0.0));
    let view = SurfaceView::rigid(&s, f);
    let mut out = Vec::new();
    let q = f.to_world(&Vec3::new(0.3, 1.1, 0.6));
    let o = Vec3::new(-2.0, 0.3, 5.0);
    for g in [Vec3::new(0.3, -0.8, 0.5), f.rotation * Vec3::y()] {
        let tri = view.closest_point(&q, Seen::ALL).unwrap().triangle;
        view.rigid_jacobian(tri, &q, &g, &mut out);
        let sum: Vec3 = out.iter().map(|e| e.1).sum();
        let moment: Vec3 = out.iter().map(|e| (f.to_world(&p[e.0 as usize]) - o).cross(&e.1)).sum();
        assert!((sum + g).norm() < 1e-14, "{sum:?}");
        assert!((moment - (q - o).cross(&-g)).norm() < 1e-13, "{moment:?}");
    }
    // normal to the top face: each corner force is -beta_v g with beta the barycentric
    // coordinates of the foot (0.3, 1, 0.6) of q in its triangle (all in [0, 1])
    for e in &out {
        let along = -e.1.dot(&(f.rotation * Vec3::y()));
        assert!((-1e-12..=1.0 + 1e-12).contains(&along), "{out:?}");
        assert!((e.1 + along * (f.rotation * Vec3::y())).norm() < 1e-12, "parallel to the normal: {out:?}");
    }
}
