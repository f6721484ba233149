//! Queries restricted to some triangles (a self-contact point's view) and the potentials of
//! a sheet with two sides, against known answers.

use super::*;
use crate::implicit::TriangleFilter;

/// A surface queried with some triangles hidden reads exactly what the surface of the mesh
/// without them reads (the samples of the kept triangles are the same samples, with the
/// same radii: split the mesh, keep the radii by building both from one sampling): phi, its
/// gradient and the vertex Jacobian, at points near a box, for both kernels; the
/// polygonal distance among the kept triangles likewise. Known answer: the submesh.
#[test]
fn hidden_triangles_are_as_if_removed() {
    let (p, t) = box_surface(Vec3::new(-0.5, -0.4, -0.3), Vec3::new(0.5, 0.4, 0.3), 4);
    // hide every triangle of the face x = 0.5 and one more
    let mut hidden: Vec<u32> =
        (0..t.len() as u32).filter(|&k| t[k as usize].iter().all(|&v| (p[v as usize].x - 0.5).abs() < 1e-12)).collect();
    hidden.push(3);
    hidden.sort_unstable();
    let filter = TriangleFilter::Except(&hidden);
    let mut rng = Rng(5);
    for kind in KINDS {
        let surf = ImplicitSurface::new(&p, &t, params(kind));
        let poly = PolygonalSurface::new(&p, &t);
        let mut checked = 0;
        for _ in 0..1000 {
            let q = Vec3::new(rng.range(-0.7, 0.7), rng.range(-0.6, 0.6), rng.range(-0.5, 0.5));
            // brute force over the kept samples: the same weighted mean
            let (mut sw, mut swp) = (0.0, 0.0);
            for s in 0..surf.sample_count() as u32 {
                if !surf.sample_active(s) || hidden.contains(&surf.sample_triangle(s)) {
                    continue;
                }
                let d = q - surf.sample_position(s);
                let r2 = d.norm_squared();
                if r2 < surf.sample_radius(s).powi(2) {
                    let (w, _) = surf.sample_weight_grad(s, r2);
                    sw += w;
                    swp += w * surf.sample_normal(s).dot(&d);
                }
            }
            assert_eq!(sw > 0.0, surf.has_neighbours_among(&q, filter), "{kind:?} at {q:?}");
            if sw > 0.0 {
                let phi = surf.potential_among(&q, filter);
                // 1e-12: the sums are accumulated relative to the first neighbour's psi
                assert!((phi - swp / sw).abs() < 1e-12, "{kind:?} at {q:?}: {phi} vs {}", swp / sw);
                let mut jac = Vec::new();
                let (phi2, g) = surf.potential_gradient_vertex_jacobian_among(&q, filter, &mut jac);
                assert_eq!(phi, phi2);
                assert_eq!(g, surf.potential_gradient_among(&q, filter).1);
                // no hidden triangle's vertex moves phi unless a kept triangle shares it
                let kept_vertices: Vec<u32> =
                    (0..t.len() as u32).filter(|k| !hidden.contains(k)).flat_map(|k| t[k as usize]).collect();
                assert!(jac.iter().all(|(v, _)| kept_vertices.contains(v)));
                checked += 1;
            }
            let c = poly.closest_point_where(&q, f64::INFINITY, |k| filter.keeps(k)).unwrap();
            assert!(!hidden.contains(&c.triangle));
            let brute = (0..t.len())
                .filter(|k| !hidden.contains(&(*k as u32)))
                .map(|k| {
                    let [a, b, cc] = t[k].map(|v| p[v as usize]);
                    (q - closest_point_on_triangle(&q, &a, &b, &cc).0).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!((c.distance.abs() - brute).abs() < 1e-12, "{q:?}: {} vs {brute}", c.distance);
        }
        assert!(checked > 50, "{kind:?}: {checked} points in reach");
    }
}

/// A flat sheet with two sides reads its unsigned distance on both sides: the exact plane
/// distance |y - h| for the smooth model (within the kernel radius, away from the border)
/// and the polygonal one, with the gradient pointing away from the sheet; the one-sided
/// surface reads the signed distance. Known answer: the plane distance.
#[test]
fn a_two_sided_sheet_reads_the_unsigned_distance_on_both_sides() {
    let height = 0.25;
    let (p, t) = ground_grid(0.0, 0.0, 1.0, height, 10);
    for kind in KINDS {
        let mut surf = ImplicitSurface::new(&p, &t, params(kind));
        let one_sided = surf.clone();
        surf.set_two_sided(true);
        let mut poly = PolygonalSurface::new(&p, &t);
        poly.set_two_sided(true);
        let r = surf.radius();
        for &dy in &[0.3, 0.6, 0.9] {
            for sign in [1.0, -1.0] {
                let q = Vec3::new(0.13, height + sign * dy * r, -0.27);
                let (phi, g) = surf.potential_gradient(&q);
                assert!((phi - dy * r).abs() < 1e-12, "{kind:?} {q:?}: {phi} vs {}", dy * r);
                assert!((g - Vec3::y() * sign).norm() < 1e-9, "{kind:?} {q:?}: gradient {g:?}");
                assert!((one_sided.potential(&q) - sign * dy * r).abs() < 1e-12);
                let c = poly.closest_point(&q).unwrap();
                assert!((c.distance - dy * r).abs() < 1e-12 && (c.gradient - Vec3::y() * sign).norm() < 1e-12);
                // far beyond the kernel: the unsigned distance to the closest sample
                let far = Vec3::new(0.13, height + sign * 3.0 * r, -0.27);
                assert!(surf.potential(&far) > 2.9 * r, "{kind:?}: {}", surf.potential(&far));
            }
        }
    }
}
