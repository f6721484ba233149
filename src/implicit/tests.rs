//! Known-answer and finite-difference tests of the implicit and polygonal surfaces.

use super::*;
use crate::math::{Mat3, Vec3};
use crate::mesh::generate::{box_tets, ground_grid, icosphere};
use crate::mesh::TetMesh;

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

const KINDS: [KernelKind; 3] = [KernelKind::Local, KernelKind::LocalOriginal, KernelKind::Cubic];

fn params(kind: KernelKind) -> KernelParams {
    KernelParams { kind, ..KernelParams::default() }
}

/// The boundary of a tet box, with the tet mesh's positions (interior vertices unused).
fn box_surface(lo: Vec3, hi: Vec3, n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (p, t) = box_tets(lo, hi, [n, n, n]);
    let m = TetMesh::new(p, t).unwrap();
    (m.positions, m.boundary)
}

/// An L-shaped prism: [0,2] x [0,2] x [0,1] without the cell [1,2] x [1,2] (a concave edge).
fn l_surface() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(2.0, 2.0, 1.0), [2, 2, 1]);
    let keep: Vec<[u32; 4]> = t
        .into_iter()
        .filter(|tet| {
            let c = tet.iter().map(|&i| p[i as usize]).sum::<Vec3>() / 4.0;
            !(c.x > 1.0 && c.y > 1.0)
        })
        .collect();
    let mut map = vec![u32::MAX; p.len()];
    let mut q = Vec::new();
    let tets: Vec<[u32; 4]> = keep
        .iter()
        .map(|tet| {
            tet.map(|i| {
                if map[i as usize] == u32::MAX {
                    map[i as usize] = q.len() as u32;
                    q.push(p[i as usize]);
                }
                map[i as usize]
            })
        })
        .collect();
    let m = TetMesh::new(q, tets).unwrap();
    (m.positions, m.boundary)
}

/// Generalised winding number of a closed mesh at q (1 inside, 0 outside).
fn winding_number(p: &[Vec3], tris: &[[u32; 3]], q: &Vec3) -> f64 {
    let mut s = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|i| p[i as usize] - q);
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let num = a.dot(&b.cross(&c));
        let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
        s += 2.0 * num.atan2(den);
    }
    s / (4.0 * std::f64::consts::PI)
}

/// Whether some sample s of `surf` is within `band` (relative) of its kernel edge r = R_s at q.
fn near_kernel_edge(surf: &ImplicitSurface, q: &Vec3, band: f64) -> bool {
    (0..surf.sample_count() as u32)
        .filter(|&s| surf.sample_active(s))
        .any(|s| ((q - surf.sample_position(s)).norm() / surf.sample_radius(s) - 1.0).abs() < band)
}

/// The samples within their own radius of q (brute force), ascending.
fn brute_neighbours(surf: &ImplicitSurface, q: &Vec3) -> Vec<u32> {
    (0..surf.sample_count() as u32)
        .filter(|&s| surf.sample_active(s) && (q - surf.sample_position(s)).norm() < surf.sample_radius(s))
        .collect()
}

/// Random points within the radius of a random sample, with that radius (the local length).
fn near_sample_points(surf: &ImplicitSurface, rng: &mut Rng, n: usize) -> Vec<(Vec3, f64)> {
    let ns = surf.sample_count() as f64;
    (0..n)
        .map(|_| {
            let s = ((rng.uniform() * ns) as u32).min(ns as u32 - 1);
            let r = surf.sample_radius(s);
            (surf.sample_position(s) + rng.unit() * rng.range(0.0, 0.95) * r, r)
        })
        .collect()
}

/// Query points near a unit-ish sphere surface: radial offsets in [-k R, k R].
fn shell_points(rng: &mut Rng, center: Vec3, r: f64, spread: f64, n: usize) -> Vec<Vec3> {
    (0..n).map(|_| center + rng.unit() * (r + rng.range(-spread, spread))).collect()
}

fn max_abs(m: &Mat3) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

#[test]
fn gradient_and_hessian_match_finite_differences_for_all_kernels() {
    let center = Vec3::new(0.1, -0.2, 0.3);
    let (p, t) = icosphere(center, 1.0, 2);
    let (bp, bt) = box_surface(Vec3::new(-1.0, -0.5, -0.7), Vec3::new(1.0, 0.5, 0.7), 2);
    for kind in KINDS {
        for (pos, tris) in [(&p, &t), (&bp, &bt)] {
            let surf = ImplicitSurface::new(pos, tris, params(kind));
            let mut rng = Rng(99);
            let mut worst_g: f64 = 0.0;
            let mut worst_h: f64 = 0.0;
            let mut tested = 0;
            // points within the radius of a random sample (the samples are subdivided on the
            // coarse box: radii differ between faces and edges)
            let pts = near_sample_points(&surf, &mut rng, 400);
            for (q, r) in pts {
                if !surf.has_neighbours(&q) || near_kernel_edge(&surf, &q, 1e-3) {
                    continue;
                }
                tested += 1;
                let (phi, g, hess) = surf.potential_hessian(&q);
                let (phi2, g2) = surf.potential_gradient(&q);
                assert_eq!(phi, phi2);
                assert_eq!(g, g2);
                assert_eq!(surf.potential(&q).to_bits(), phi.to_bits());
                let h = 1e-6 * r;
                let mut gfd = Vec3::zeros();
                let mut hfd = Mat3::zeros();
                for k in 0..3 {
                    let mut e = Vec3::zeros();
                    e[k] = h;
                    let (fp, gp) = surf.potential_gradient(&(q + e));
                    let (fm, gm) = surf.potential_gradient(&(q - e));
                    gfd[k] = (fp - fm) / (2.0 * h);
                    hfd.set_column(k, &((gp - gm) / (2.0 * h)));
                }
                let eg = (gfd - g).norm() / g.norm().max(1.0);
                let eh = max_abs(&(hfd - hess)) / max_abs(&hess).max(1.0 / r);
                worst_g = worst_g.max(eg);
                worst_h = worst_h.max(eh);
                assert!(eg < 1e-6, "{kind:?}: gradient at {q:?}: {g:?} vs fd {gfd:?} (rel {eg:e})");
                assert!(eh < 1e-5, "{kind:?}: hessian at {q:?}: {hess} vs fd {hfd} (rel {eh:e})");
                assert!((hess - hess.transpose()).norm() <= 1e-12 * hess.norm());
            }
            assert!(tested > 100, "{kind:?}: only {tested} points tested");
            println!(
                "{kind:?} ({} tris): {tested} points, max rel err gradient {worst_g:.1e}, hessian {worst_h:.1e}",
                tris.len()
            );
        }
    }
}

/// d phi / d x_v by central differences over every surface vertex (update after each move).
fn fd_vertex_jacobian(surf: &ImplicitSurface, q: &Vec3, h: f64) -> Vec<Vec3> {
    let base = surf.positions().to_vec();
    let mut s = surf.clone();
    let mut out = vec![Vec3::zeros(); base.len()];
    let used: std::collections::BTreeSet<u32> = surf.triangles().iter().flatten().copied().collect();
    for &v in &used {
        for k in 0..3 {
            let mut p = base.clone();
            p[v as usize][k] += h;
            s.update(&p);
            let fp = s.potential(q);
            p[v as usize][k] -= 2.0 * h;
            s.update(&p);
            let fm = s.potential(q);
            out[v as usize][k] = (fp - fm) / (2.0 * h);
        }
    }
    out
}

fn check_vertex_jacobian(surf: &ImplicitSurface, q: &Vec3, tol: f64) -> f64 {
    let mut jac = Vec::new();
    let (phi, grad) = surf.potential_gradient_vertex_jacobian(q, &mut jac);
    let (phi2, grad2) = surf.potential_gradient(q);
    assert_eq!(
        (phi.to_bits(), grad.x.to_bits(), grad.y.to_bits(), grad.z.to_bits()),
        (phi2.to_bits(), grad2.x.to_bits(), grad2.y.to_bits(), grad2.z.to_bits())
    );
    for w in jac.windows(2) {
        assert!(w[0].0 < w[1].0, "vertex_jacobian: vertices sorted and unique");
    }
    let fd = fd_vertex_jacobian(surf, q, 1e-6 * surf.radius());
    let mut dense = vec![Vec3::zeros(); fd.len()];
    for &(v, g) in &jac {
        dense[v as usize] = g;
    }
    let scale = fd.iter().map(|g| g.norm()).fold(0.0, f64::max).max(1e-3);
    let mut worst: f64 = 0.0;
    for v in 0..fd.len() {
        let e = (dense[v] - fd[v]).norm() / scale;
        worst = worst.max(e);
        assert!(e < tol, "vertex {v} at q {q:?}: analytic {:?} vs fd {:?} (rel {e:e})", dense[v], fd[v]);
    }
    // translation invariance: sum_v dphi/dx_v = -grad phi
    let (_, g) = surf.potential_gradient(q);
    let sum: Vec3 = jac.iter().map(|e| e.1).sum();
    assert!((sum + g).norm() < 1e-9 * (1.0 + g.norm()), "sum of vertex gradients {sum:?} vs -grad {:?}", -g);
    worst
}

#[test]
fn vertex_jacobian_matches_finite_differences_for_all_kernels() {
    let center = Vec3::new(0.0, 0.1, 0.0);
    let (p, t) = icosphere(center, 1.0, 1);
    // a slightly irregular sphere, so that no symmetry hides an error
    let mut rng = Rng(5);
    let p: Vec<Vec3> = p.iter().map(|x| x + rng.unit() * 0.03).collect();
    let (bp, bt) = box_surface(Vec3::new(-1.0, -0.5, -0.7), Vec3::new(1.0, 0.5, 0.7), 2);
    for kind in KINDS {
        for (pos, tris) in [(&p, &t), (&bp, &bt)] {
            let surf = ImplicitSurface::new(pos, tris, params(kind));
            let r = surf.radius();
            let mut tested = 0;
            let mut worst: f64 = 0.0;
            let mut rng = Rng(17);
            while tested < 6 {
                let q = if pos.len() == p.len() {
                    center + rng.unit() * (1.0 + rng.range(-0.5, 0.5) * r)
                } else {
                    Vec3::new(rng.range(-1.1, 1.1), rng.range(-0.6, 0.6), rng.range(-0.8, 0.8))
                };
                if !surf.has_neighbours(&q) || near_kernel_edge(&surf, &q, 1e-3) {
                    continue;
                }
                worst = worst.max(check_vertex_jacobian(&surf, &q, 1e-6));
                tested += 1;
            }
            println!("{kind:?} ({} tris): vertex jacobian max rel err {worst:.1e}", tris.len());
        }
    }
}

#[test]
fn background_potential_and_its_vertex_jacobian() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 2);
    let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
    for q in [Vec3::new(3.0, 0.5, -0.2), Vec3::new(0.05, 0.1, -0.02)] {
        assert!(!surf.has_neighbours(&q));
        let (c, d) = surf.closest_sample(&q).unwrap();
        let brute =
            (0..surf.sample_count() as u32).map(|s| (q - surf.sample_position(s)).norm()).fold(f64::INFINITY, f64::min);
        assert_eq!(d.norm(), brute);
        let sign = if q.norm() > 1.0 { 1.0 } else { -1.0 };
        let (phi, g, h) = surf.potential_hessian(&q);
        assert_eq!(phi, sign * brute);
        assert!((g - sign * d / d.norm()).norm() < 1e-15);
        let mut w = Vec::new();
        surf.weights(&q, &mut w);
        assert!(w.is_empty(), "background: no weights");
        // the background's Jacobian: the closest sample's triangle only
        let mut jac = Vec::new();
        surf.vertex_jacobian(&q, &mut jac);
        let mut verts: Vec<u32> = t[surf.sample_triangle(c) as usize].to_vec();
        verts.sort_unstable();
        assert_eq!(jac.iter().map(|e| e.0).collect::<Vec<_>>(), verts);
        check_vertex_jacobian(&surf, &q, 1e-6);
        // Hessian by differences
        let hh = 1e-6;
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = hh;
            let col = (surf.potential_gradient(&(q + e)).1 - surf.potential_gradient(&(q - e)).1) / (2.0 * hh);
            assert!((col - h.column(k)).norm() < 1e-6);
        }
    }
    assert!(surf.potential(&Vec3::new(f64::NAN, 0.0, 0.0)).is_nan());
    assert!(surf.potential_gradient(&Vec3::new(f64::INFINITY, 0.0, 0.0)).0.is_nan());
    let empty = ImplicitSurface::new(&p, &[], KernelParams::default());
    assert_eq!(empty.potential(&Vec3::zeros()), f64::INFINITY);
    let mut jac = vec![(0, Vec3::zeros())];
    empty.vertex_jacobian(&Vec3::zeros(), &mut jac);
    assert!(jac.is_empty());
}

#[test]
fn c1_kernel_derivative_is_continuous_at_the_radius_and_the_original_jumps() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 2);
    let eps = 1e-3;
    let mut rng = Rng(3);
    let mut checked = 0;
    let probe = ImplicitSurface::new(&p, &t, KernelParams { tolerance: eps, ..KernelParams::default() });
    let ns = probe.sample_count() as u32;
    while checked < 10 {
        // q0: exactly at distance R_s from sample s* (outside the sphere, so psi - phi != 0)
        let s = (rng.uniform() * ns as f64) as u32;
        let r = probe.sample_radius(s);
        let c = probe.sample_position(s);
        let u = (probe.sample_normal(s) + rng.unit() * 0.7).normalize();
        let q0 = c + u * r;
        let others_clear = (0..ns)
            .filter(|&k| k != s)
            .all(|k| ((q0 - probe.sample_position(k)).norm() / probe.sample_radius(k) - 1.0).abs() > 1e-3);
        let mut nb = Vec::new();
        probe.samples_within(&q0, 1e-9 * r, &mut nb);
        // a jump needs psi_s* != phi: s* must see samples of another facet (its own facet's
        // samples are coplanar with it)
        let off_plane = (probe.sample_normal(s).dot(&(q0 - c)) - probe.potential(&q0)).abs() > 1e-3 * r;
        if !others_clear || nb.len() < 3 || !off_plane {
            continue;
        }
        checked += 1;
        let delta = 1e-12 * r;
        let jump = |kind: KernelKind| {
            let surf = ImplicitSurface::new(&p, &t, KernelParams { kind, radius_multiplier: 1.5, tolerance: eps });
            let (_, gin) = surf.potential_gradient(&(q0 - u * delta));
            let (_, gout) = surf.potential_gradient(&(q0 + u * delta));
            // the analytic gradient is right on both sides
            for side in [-1.0, 1.0] {
                let qq = q0 + u * (side * 1e-4 * r);
                let h = 1e-7 * r;
                let fd = (surf.potential(&(qq + u * h)) - surf.potential(&(qq - u * h))) / (2.0 * h);
                let an = surf.potential_gradient(&qq).1.dot(&u);
                assert!((fd - an).abs() < 1e-6 * (1.0 + an.abs()), "{kind:?}: {fd} vs {an}");
            }
            // the predicted jump of the original: s*'s term grad w (psi - phi) / W at r = R_s,
            // grad w = A_s slope / R_s u, slope = dw/dd(1) = -4 (1 + eps)^-3 / g(0)
            let wsum: f64 = {
                let qq = q0 - u * delta;
                brute_neighbours(&surf, &qq)
                    .into_iter()
                    .map(|k| {
                        let x = (qq - surf.sample_position(k)).norm_squared();
                        surf.sample_weight_grad(k, x).0
                    })
                    .sum()
            };
            let phi = surf.potential(&q0);
            let psi = surf.sample_normal(s).dot(&(q0 - c));
            let g0 = (1.0 + 2.0 * eps) / (eps * eps * (1.0 + eps).powi(2));
            let slope = -4.0 * (1.0 + eps).powi(-3) / g0;
            let predicted = u * (surf.sample_area_weight(s) * slope / r * (psi - phi) / wsum);
            (gin - gout, predicted)
        };
        let (j_c1, _) = jump(KernelKind::Local);
        let (j_c0, predicted) = jump(KernelKind::LocalOriginal);
        println!(
            "sample {s}: |jump| C1 {:.2e}, original {:.2e} (predicted {:.2e}; 4 eps^2 = {:.1e})",
            j_c1.norm(),
            j_c0.norm(),
            predicted.norm(),
            4.0 * eps * eps
        );
        assert!(predicted.norm() > 1e-8, "the test point must show a jump: {predicted:?}, C0 jump {j_c0:?}");
        assert!(
            (j_c0 - predicted).norm() < 1e-2 * predicted.norm(),
            "original: jump {j_c0:?} vs predicted {predicted:?}"
        );
        assert!(j_c1.norm() < 1e-3 * predicted.norm(), "C1 kernel: gradient jumps by {:e}", j_c1.norm());
    }
}

#[test]
fn sign_is_negative_inside_and_positive_outside() {
    let (sp, st) = icosphere(Vec3::new(0.5, 0.0, 0.0), 1.0, 3);
    let (bp, bt) = box_surface(Vec3::new(-1.0, -0.8, -0.9), Vec3::new(1.0, 0.8, 0.9), 4);
    let mut rng = Rng(11);
    for kind in KINDS {
        for (pos, tris) in [(&sp, &st), (&bp, &bt)] {
            let surf = ImplicitSurface::new(pos, tris, params(kind));
            let poly = PolygonalSurface::new(pos, tris);
            let r = surf.radius();
            let (mut n_support, mut n_background) = ([0; 2], [0; 2]);
            let mut near = [[0usize; 2]; 4];
            let mut tried = 0;
            while tried < 4000 {
                let q = Vec3::new(rng.range(-1.6, 2.1), rng.range(-1.3, 1.3), rng.range(-1.3, 1.3));
                let inside = winding_number(pos, tris, &q) > 0.5;
                let sd = poly.signed_distance(&q);
                assert_eq!(inside, sd < 0.0, "polygonal sign at {q:?}");
                // keep off the surface itself (phi crosses zero there) by a fifth of R;
                // closer in, count the sign disagreements for the record
                if sd.abs() < 0.2 * r {
                    let band = ((sd.abs() / r) * 20.0) as usize;
                    near[band][0] += 1;
                    if (surf.potential(&q) < 0.0) != inside {
                        near[band][1] += 1;
                    }
                    continue;
                }
                tried += 1;
                let phi = surf.potential(&q);
                let k = inside as usize;
                if surf.has_neighbours(&q) {
                    n_support[k] += 1;
                } else {
                    n_background[k] += 1;
                }
                assert_eq!(phi < 0.0, inside, "{kind:?} ({} tris): phi {phi} at {q:?}, sd {sd}", tris.len());
            }
            println!(
                "{kind:?} ({} tris): sign disagreements with |sd| in [0, .05, .1, .15, .2) R: {:?}",
                tris.len(),
                near.map(|b| format!("{}/{}", b[1], b[0]))
            );
            assert!(
                n_support.iter().chain(&n_background).all(|&n| n > 20),
                "{kind:?} ({} tris): [outside, inside] in support {n_support:?}, background {n_background:?}",
                tris.len()
            );
        }
    }
}

#[test]
fn flat_mesh_gives_the_exact_plane_distance() {
    let height = 0.25;
    let (p, t) = ground_grid(0.3, -0.2, 1.0, height, 10);
    let mut rng = Rng(21);
    for kind in KINDS {
        let surf = ImplicitSurface::new(&p, &t, params(kind));
        let r = surf.radius();
        let mut w = Vec::new();
        for _ in 0..500 {
            let lim = 1.0 - r * 1.01;
            let q =
                Vec3::new(0.3 + rng.range(-lim, lim), height + rng.range(-0.99, 0.99) * r, -0.2 + rng.range(-lim, lim));
            if !surf.has_neighbours(&q) {
                continue;
            }
            let (phi, g, h) = surf.potential_hessian(&q);
            assert!((phi - (q.y - height)).abs() < 1e-12, "{kind:?}: {phi} vs {}", q.y - height);
            assert!((g - Vec3::y()).norm() < 1e-12, "{kind:?}: {g:?}");
            assert!(max_abs(&h) < 1e-9 / r, "{kind:?}: hessian {h}");
            surf.weights(&q, &mut w);
            let sum: f64 = w.iter().map(|e| e.1).sum();
            assert!((sum - 1.0).abs() < 1e-14);
        }
    }
}

#[test]
fn weights_are_the_normalised_kernel_weights_of_the_neighbourhood() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 2);
    let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
    let mut rng = Rng(8);
    let mut w = Vec::new();
    for q in shell_points(&mut rng, Vec3::zeros(), 1.0, 0.5 * surf.radius(), 200) {
        surf.weights(&q, &mut w);
        let mut got: Vec<u32> = w.iter().map(|e| e.0).collect();
        got.sort_unstable();
        let want = brute_neighbours(&surf, &q);
        assert_eq!(got, want);
        assert!((w.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-14);
        // Each weight independently: w_s = A_s k(|q - s|^2 / R_s^2) / sum_t (same) over the
        // samples within their R_s, with k a unit-radius kernel built here from the
        // parameters (not the surface's), and again with the DESIGN 4.1 closed form of the
        // default (Local) kernel, g(u) / g(0), g(u) = (u + eps)^-2 - (1 + eps)^-2 +
        // 2 (1 + eps)^-3 (u - 1), u = |q - s|^2 / R_s^2 (the closed form cancels near u = 1:
        // 1e-9 absolute). A_s is checked against the rest leaf areas elsewhere.
        let kernel = kernel::Kernel::new(&KernelParams::default(), 1.0);
        let eps = KernelParams::default().tolerance;
        let g = |u: f64| (u + eps).powi(-2) - (1.0 + eps).powi(-2) + 2.0 * (1.0 + eps).powi(-3) * (u - 1.0);
        let us = |s: u32| (q - surf.sample_position(s)).norm_squared() / surf.sample_radius(s).powi(2);
        let a = |s: u32| surf.sample_area_weight(s);
        let sum_k: f64 = want.iter().map(|&s| a(s) * kernel.weight(us(s))).sum();
        let sum_g: f64 = want.iter().map(|&s| a(s) * g(us(s)) / g(0.0)).sum();
        for &(s, ws) in &w {
            let k = a(s) * kernel.weight(us(s)) / sum_k;
            assert!((ws - k).abs() <= 1e-13 * k.max(1e-300) + 1e-16, "sample {s}: w {ws} vs k / sum k = {k}");
            let closed = a(s) * g(us(s)) / g(0.0) / sum_g;
            assert!((ws - closed).abs() < 1e-9, "sample {s}: w {ws} vs closed form {closed}");
        }
        // phi is the weighted mean of the samples' plane distances
        let phi: f64 = w.iter().map(|&(s, wb)| wb * surf.sample_normal(s).dot(&(q - surf.sample_position(s)))).sum();
        assert!((phi - surf.potential(&q)).abs() < 1e-14);
    }
}

#[test]
fn zero_area_triangles_carry_no_sample() {
    let p =
        vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, 0.0)];
    // triangle 1 is collinear (zero area)
    let t = vec![[0, 2, 1], [0, 1, 3]];
    let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
    assert!(surf.samples_of(1).is_empty());
    assert!(!surf.has_sample(1));
    assert_eq!(surf.samples_of(0), 0..surf.sample_count() as u32);
    // the component's diagonal is sqrt(5) m, so triangle 0 (legs 1 m) is split into leaves of
    // longest edge <= sqrt(5) / 32 = 0.0699: right isosceles halves, 2^k of them with
    // hypotenuse sqrt(2) / 2^(k/2), k = 9 (0.0625)
    assert_eq!(surf.sample_count(), 512);
    // the leaves partition the triangle: equal areas (all at depth 10), and their
    // area-weighted barycentric centroid is the triangle's centroid
    let mut sum = [0.0; 3];
    for s in 0..surf.sample_count() as u32 {
        assert_eq!(surf.sample_triangle(s), 0);
        assert!((surf.sample_normal(s) - Vec3::y()).norm() < 1e-15);
        assert!((surf.sample_area_weight(s) - 1.0).abs() < 1e-12);
        let b = surf.sample_beta(s);
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-15 && b.iter().all(|&x| x > 0.0));
        for k in 0..3 {
            sum[k] += b[k] / surf.sample_count() as f64;
        }
        // each leaf: legs l = 2^-4.5 m; its largest centroid-to-vertex distance is 2/3 of the
        // median from an acute vertex to the other leg's midpoint, (2/3) l sqrt(1 + 1/4)
        let want = 1.5 * (2.0 / 3.0) * 1.25f64.sqrt() * 2f64.powf(-4.5);
        assert!((surf.sample_radius(s) - want).abs() < 1e-12, "{} vs {want}", surf.sample_radius(s));
    }
    for k in 0..3 {
        assert!((sum[k] - 1.0 / 3.0).abs() < 1e-12, "{sum:?}");
    }
    let mut w = Vec::new();
    surf.weights(&Vec3::new(0.4, 0.01, 0.3), &mut w);
    assert!(!w.is_empty() && w.iter().all(|e| surf.sample_triangle(e.0) == 0));
    // R is fixed from the rest shape: moving the mesh keeps it
    let r = surf.radius();
    let mut moved = surf.clone();
    moved.update(&p.iter().map(|x| x * 3.0).collect::<Vec<_>>());
    assert_eq!(moved.radius(), r);
}

#[test]
fn convergence_on_refined_icospheres() {
    println!("\n subdiv  triangles      R        max|phi-(|q|-r)|   max normal angle (rad)");
    let mut prev = (f64::INFINITY, f64::INFINITY);
    for sub in 1..=5 {
        let (p, t) = icosphere(Vec3::zeros(), 1.0, sub);
        let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
        let r = surf.radius();
        let mut rng = Rng(1234);
        let (mut e_phi, mut e_ang) = (0.0f64, 0.0f64);
        for q in shell_points(&mut rng, Vec3::zeros(), 1.0, 0.25 * r, 20000) {
            let (phi, g) = surf.potential_gradient(&q);
            e_phi = e_phi.max((phi - (q.norm() - 1.0)).abs());
            // the normal where q is constrained (the coarse spheres deviate from the sphere by
            // more than their local radii: beyond the samples' reach is the background)
            if surf.has_neighbours(&q) {
                let cos = g.normalize().dot(&q.normalize()).clamp(-1.0, 1.0);
                e_ang = e_ang.max(cos.acos());
            }
        }
        println!(
            " {sub:>5}  {:>9}  {r:9.5}    {e_phi:12.4e}       {e_ang:12.4e}   phi ratio {:.3}",
            t.len(),
            prev.0 / e_phi
        );
        assert!(e_phi < prev.0, "errors must shrink with refinement");
        // Sub 1..3 (edges 0.55 .. 0.14 m) are coarser than the sample spacing cap (the
        // sphere's box diagonal / 32 = 0.108 m): their facets are subdivided and phi follows
        // the facets (error = their deviation from the sphere). Sub 4 and 5 sample at
        // centroids: O(h^2), each subdivision halves h, so e_phi(4) / e_phi(5) ~ 4; [3, 5].
        // The normal is O(h): ratio ~ 2, [1.5, 2.5]. (At sub 1 the worst normal, 1.9 rad, is
        // inside a convex facet edge, where phi turns from one facet's plane to the next within
        // the local radius: the rounding band of a coarse mesh.)
        if sub > 4 {
            let ratio = prev.0 / e_phi;
            assert!((3.0..=5.0).contains(&ratio), "sub {sub}: e_phi ratio {ratio} not O(h^2)");
            let ratio = prev.1 / e_ang;
            assert!((1.5..=2.5).contains(&ratio), "sub {sub}: normal-angle ratio {ratio} not O(h)");
        }
        prev = (e_phi, e_ang);
    }
}

#[test]
fn polygonal_distance_to_a_plane_and_a_triangle() {
    let (p, t) = ground_grid(0.0, 0.0, 1.0, 0.25, 6);
    let poly = PolygonalSurface::new(&p, &t);
    let mut rng = Rng(2);
    for _ in 0..300 {
        let q = Vec3::new(rng.range(-0.99, 0.99), rng.range(-0.5, 1.0), rng.range(-0.99, 0.99));
        let (d, g) = poly.signed_distance_gradient(&q);
        assert!((d - (q.y - 0.25)).abs() < 1e-12);
        assert!((g - Vec3::y()).norm() < 1e-12, "the gradient of the signed distance is +y on both sides");
    }
    // one triangle in z = 0, facing +z
    let p = vec![Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let tri = PolygonalSurface::new(&p, &[[0, 1, 2]]);
    let cases: [(Vec3, f64, Feature, Vec3); 8] = [
        (Vec3::new(0.2, 0.3, 0.5), 0.5, Feature::Face, Vec3::new(0.2, 0.3, 0.0)),
        (Vec3::new(0.2, 0.3, -0.5), -0.5, Feature::Face, Vec3::new(0.2, 0.3, 0.0)),
        (Vec3::new(0.5, -0.3, 0.4), 0.5, Feature::Edge(0), Vec3::new(0.5, 0.0, 0.0)),
        (Vec3::new(1.0, 1.0, -0.2), -(0.5f64 + 0.04).sqrt(), Feature::Edge(1), Vec3::new(0.5, 0.5, 0.0)),
        (Vec3::new(-0.3, 0.4, 0.4), 0.5, Feature::Edge(2), Vec3::new(0.0, 0.4, 0.0)),
        (Vec3::new(-0.3, -0.4, -0.1), -(0.26f64).sqrt(), Feature::Vertex(0), Vec3::zeros()),
        (Vec3::new(1.3, -0.4, 0.0), 0.5, Feature::Vertex(1), Vec3::new(1.0, 0.0, 0.0)),
        (Vec3::new(-0.1, 1.2, 0.2), (0.09f64).sqrt(), Feature::Vertex(2), Vec3::new(0.0, 1.0, 0.0)),
    ];
    for (q, d, f, cp) in cases {
        let c = tri.closest_point(&q).unwrap();
        assert_eq!(c.feature, f, "feature at {q:?}");
        assert!((c.distance - d).abs() < 1e-15, "{q:?}: {} vs {d}", c.distance);
        assert!((c.point - cp).norm() < 1e-15);
        let bsum: f64 = c.barycentric.iter().sum();
        assert!((bsum - 1.0).abs() < 1e-15);
        let rebuilt = p[0] * c.barycentric[0] + p[1] * c.barycentric[1] + p[2] * c.barycentric[2];
        assert!((rebuilt - cp).norm() < 1e-15);
    }
}

#[test]
fn polygonal_sign_at_box_edges_and_corners_and_a_concave_edge() {
    let (bp, bt) = box_surface(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0), 2);
    let bx = PolygonalSurface::new(&bp, &bt);
    let cases = [
        (Vec3::new(1.1, 1.1, 0.3), 0.02f64.sqrt(), true),
        (Vec3::new(1.3, 1.01, -0.5), (0.09f64 + 0.0001).sqrt(), true),
        (Vec3::new(1.1, 1.2, 1.3), 0.14f64.sqrt(), false),
        (Vec3::new(-1.2, 1.1, -1.05), (0.04f64 + 0.01 + 0.0025).sqrt(), false),
        (Vec3::new(0.9, 0.95, 0.97), -0.03, true),
        (Vec3::new(-0.98, 0.5, -0.98), -0.02, true),
    ];
    for (q, d, edge_or_face) in cases {
        let c = bx.closest_point(&q).unwrap();
        assert!((c.distance - d).abs() < 1e-14, "box at {q:?}: {} vs {d}", c.distance);
        if d > 0.0 {
            let want_vertex = !edge_or_face;
            assert_eq!(matches!(c.feature, Feature::Vertex(_)), want_vertex, "{q:?}: {:?}", c.feature);
            assert_eq!(matches!(c.feature, Feature::Edge(_)), !want_vertex, "{q:?}: {:?}", c.feature);
        }
    }
    // Random points near the corners and edges, against the winding number.
    let (lp, lt) = l_surface();
    let lsurf = PolygonalSurface::new(&lp, &lt);
    let mut rng = Rng(77);
    let mut features = [0usize; 3];
    for (p, t, s) in [(&bp, &bt, &bx), (&lp, &lt, &lsurf)] {
        for _ in 0..3000 {
            // snap a random point close to a random vertex of the mesh
            let v = p[t[(rng.uniform() * t.len() as f64) as usize][0] as usize];
            let q = v + Vec3::new(rng.range(-0.1, 0.1), rng.range(-0.1, 0.1), rng.range(-0.1, 0.1));
            let c = s.closest_point(&q).unwrap();
            if c.distance.abs() < 1e-9 {
                continue;
            }
            features[match c.feature {
                Feature::Face => 0,
                Feature::Edge(_) => 1,
                Feature::Vertex(_) => 2,
            }] += 1;
            assert_eq!(c.distance < 0.0, winding_number(p, t, &q) > 0.5, "sign at {q:?}: {c:?}");
        }
    }
    assert!(features.iter().all(|&n| n > 50), "every feature kind is exercised: {features:?}");
    // the concave edge of the L at x = y = 1: inside points close to it, and the notch outside
    for (q, inside) in
        [(Vec3::new(0.95, 0.97, 0.5), true), (Vec3::new(1.05, 1.02, 0.5), false), (Vec3::new(0.99, 0.99, 0.5), true)]
    {
        let d = lsurf.signed_distance(&q);
        assert_eq!(d < 0.0, inside, "L at {q:?}: {d}");
    }
}

#[test]
fn polygonal_gradient_and_vertex_jacobian_match_finite_differences() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 1);
    let mut rng = Rng(31);
    let p: Vec<Vec3> = p.iter().map(|x| x + rng.unit() * 0.05).collect();
    let poly = PolygonalSurface::new(&p, &t);
    let mut tested = 0;
    let mut jac = Vec::new();
    while tested < 40 {
        let q = rng.unit() * rng.range(0.5, 1.5);
        let c = poly.closest_point(&q).unwrap();
        if c.distance.abs() < 0.05 {
            continue;
        }
        let h = 1e-6;
        // skip points near the medial axis (the closest triangle could switch)
        let mut stable = true;
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = 2.0 * h;
            stable &= poly.closest_point(&(q + e)).unwrap().triangle == c.triangle
                && poly.closest_point(&(q - e)).unwrap().triangle == c.triangle;
        }
        if !stable {
            continue;
        }
        tested += 1;
        let (d, g) = poly.signed_distance_gradient(&q);
        let mut gfd = Vec3::zeros();
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = h;
            gfd[k] = (poly.signed_distance(&(q + e)) - poly.signed_distance(&(q - e))) / (2.0 * h);
        }
        assert!((gfd - g).norm() < 1e-7, "{q:?}: {g:?} vs {gfd:?}");
        assert!((g.norm() - 1.0).abs() < 1e-14);
        assert_eq!(d, c.distance);
        poly.vertex_jacobian(&q, &mut jac);
        let mut s = poly.clone();
        for v in 0..p.len() {
            let listed = jac.iter().find(|e| e.0 == v as u32).map_or(Vec3::zeros(), |e| e.1);
            let mut fd = Vec3::zeros();
            for k in 0..3 {
                let mut pp = p.clone();
                pp[v][k] += h;
                s.update(&pp);
                let fp = s.signed_distance(&q);
                pp[v][k] -= 2.0 * h;
                s.update(&pp);
                fd[k] = (fp - s.signed_distance(&q)) / (2.0 * h);
            }
            assert!((fd - listed).norm() < 1e-7, "vertex {v} at {q:?}: {listed:?} vs {fd:?}");
        }
    }
}

#[test]
fn batch_queries_equal_single_queries_bitwise_for_any_thread_count() {
    let (p, t) = icosphere(Vec3::new(0.0, 0.2, 0.0), 1.0, 3);
    let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
    let poly = PolygonalSurface::new(&p, &t);
    let mut rng = Rng(4);
    let mut qs = shell_points(&mut rng, Vec3::new(0.0, 0.2, 0.0), 1.0, 0.5 * surf.radius(), 6000);
    qs.extend((0..1000).map(|_| rng.unit() * rng.range(0.0, 3.0)));
    let n = qs.len();
    let single: Vec<(f64, Vec3)> = qs.iter().map(|q| surf.potential_gradient(q)).collect();
    let single_phi: Vec<f64> = qs.iter().map(|q| surf.potential(q)).collect();
    let single_poly: Vec<(f64, Vec3)> = qs.iter().map(|q| poly.signed_distance_gradient(q)).collect();
    let bits = |v: &Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (mut phi, mut grad, mut phi_only) = (vec![0.0; n], vec![Vec3::zeros(); n], vec![0.0; n]);
        let (mut d, mut dg, mut d_only) = (vec![0.0; n], vec![Vec3::zeros(); n], vec![0.0; n]);
        pool.install(|| {
            surf.potentials(&qs, &mut phi, Some(&mut grad));
            surf.potentials(&qs, &mut phi_only, None);
            poly.distances(&qs, &mut d, Some(&mut dg));
            poly.distances(&qs, &mut d_only, None);
        });
        for i in 0..n {
            assert_eq!(phi[i].to_bits(), single[i].0.to_bits(), "{threads} threads, point {i}");
            assert_eq!(bits(&grad[i]), bits(&single[i].1));
            assert_eq!(phi_only[i].to_bits(), single_phi[i].to_bits());
            assert_eq!(phi_only[i].to_bits(), phi[i].to_bits(), "potential and potential_gradient agree bitwise");
            assert_eq!(d[i].to_bits(), single_poly[i].0.to_bits());
            assert_eq!(d_only[i].to_bits(), single_poly[i].0.to_bits());
            assert_eq!(bits(&dg[i]), bits(&single_poly[i].1));
        }
    }
}

#[test]
fn search_margin_widens_the_neighbourhood() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 3);
    let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
    let r = surf.radius();
    let q = Vec3::new(0.0, 1.0 + 1.5 * r, 0.0);
    assert!(!surf.has_neighbours(&q));
    assert!(surf.has_neighbours_within(&q, 1.0 * r));
    let mut s = Vec::new();
    surf.samples_within(&q, 2.0 * r, &mut s);
    let want = (0..surf.sample_count() as u32)
        .filter(|&k| (q - surf.sample_position(k)).norm() < surf.sample_radius(k) + 2.0 * r)
        .count();
    assert_eq!(s.len(), want);
    assert!(want > 0);
}

#[test]
fn grid_resolution_does_not_change_the_neighbourhood() {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 3);
    let a = ImplicitSurface::new(&p, &t, KernelParams::default());
    let mut b = a.clone();
    b.set_cells_per_radius(2);
    let mut rng = Rng(6);
    for q in shell_points(&mut rng, Vec3::zeros(), 1.0, 0.5 * a.radius(), 500) {
        let (fa, ga) = a.potential_gradient(&q);
        let (fb, gb) = b.potential_gradient(&q);
        assert!((fa - fb).abs() < 1e-13 && (ga - gb).norm() < 1e-11);
    }
}

#[test]
fn rigid_motion_moves_the_potential_with_the_mesh() {
    let (p, t) = icosphere(Vec3::new(0.2, 0.0, -0.1), 0.8, 2);
    let (bp, bt) = box_surface(Vec3::new(-1.0, -0.5, -0.7), Vec3::new(1.0, 0.5, 0.7), 2);
    let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vec3::new(0.3, -1.0, 0.5)), 0.9);
    let shift = Vec3::new(0.7, -1.3, 2.1);
    for kind in KINDS {
        for (pos, tris) in [(&p, &t), (&bp, &bt)] {
            let mut surf = ImplicitSurface::new(pos, tris, params(kind));
            let mut poly = PolygonalSurface::new(pos, tris);
            let r = surf.radius();
            let mut rng = Rng(13);
            let qs: Vec<Vec3> =
                (0..300).map(|_| Vec3::new(rng.range(-1.2, 1.2), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0))).collect();
            let before: Vec<_> =
                qs.iter().map(|q| (surf.potential_gradient(q), poly.signed_distance_gradient(q))).collect();
            let moved: Vec<Vec3> = pos.iter().map(|x| rot * x + shift).collect();
            surf.update(&moved);
            let mut refit = poly.clone();
            refit.update_refit(&moved);
            poly.update(&moved);
            assert_eq!(surf.radius(), r);
            for (q, ((f, g), (d, dg))) in qs.iter().zip(before) {
                let qm = rot * q + shift;
                let (fm, gm) = surf.potential_gradient(&qm);
                assert!((fm - f).abs() < 1e-12, "{kind:?}: {fm} vs {f}");
                assert!((gm - rot * g).norm() < 1e-9 * (1.0 + g.norm()), "{kind:?}: {gm:?} vs {:?}", rot * g);
                let (dm, dgm) = poly.signed_distance_gradient(&qm);
                assert!((dm - d).abs() < 1e-12 && (dgm - rot * dg).norm() < 1e-9);
                assert_eq!(refit.signed_distance(&qm), dm, "refit and rebuilt trees agree");
            }
        }
    }
}
