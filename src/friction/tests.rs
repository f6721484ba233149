//! Known-answer tests of the friction solvers.

use nalgebra::{DMatrix, DVector};

use super::local::{disc_minimiser, polar_newton, Sym2};
use super::*;
use crate::math::{Mat3, Vec3};

// ---------------------------------------------------------------- helpers

/// SplitMix64: a small deterministic generator for test problems.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.normal(), self.normal(), self.normal());
            if v.norm() > 1e-3 {
                return v.normalize();
            }
        }
    }
}

/// A dense W with every block stored (for small reference problems).
fn sparse_from_dense(w: &DMatrix<f64>) -> BlockSparseDelassus {
    let m = w.nrows() / 3;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            let blk: Mat3 = w.fixed_view::<3, 3>(3 * i, 3 * j).into_owned();
            if blk.iter().any(|x| *x != 0.0) || i == j {
                t.push((i, j, blk));
            }
        }
    }
    BlockSparseDelassus::from_triplets(m, t).unwrap()
}

/// A frame (n, t1, t2) as the rows of a matrix.
fn frame(n: Vec3) -> Mat3 {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    Mat3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}

/// Random rigid bodies (plus static ground) and contacts between them: W = J M^-1 J^T,
/// of rank <= 6 x bodies.
fn rigid_problem(rng: &mut Rng, m: usize, bodies: usize) -> DMatrix<f64> {
    let mut minv = DMatrix::<f64>::zeros(6 * bodies, 6 * bodies);
    for k in 0..bodies {
        let mass = rng.range(0.5, 3.0);
        for d in 0..3 {
            minv[(6 * k + d, 6 * k + d)] = 1.0 / mass;
        }
        let g = DMatrix::<f64>::from_fn(3, 3, |_, _| rng.normal());
        let iinv = &g * g.transpose() + DMatrix::<f64>::identity(3, 3) * 0.2;
        minv.view_mut((6 * k + 3, 6 * k + 3), (3, 3)).copy_from(&iinv);
    }
    let mut j = DMatrix::<f64>::zeros(3 * m, 6 * bodies);
    for i in 0..m {
        let a = (rng.next_u64() % bodies as u64) as usize;
        let b = (rng.next_u64() % (bodies as u64 + 1)) as usize; // == bodies or == a: ground
        let p = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let f = frame(rng.unit());
        for (body, sign) in [(a, 1.0), (b, -1.0)] {
            if body == bodies || (sign < 0.0 && body == a) {
                continue;
            }
            let c = Vec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)); // body centre
            let arm = p - c;
            for row in 0..3 {
                let e: Vec3 = f.row(row).transpose();
                let ang = arm.cross(&e);
                for d in 0..3 {
                    j[(3 * i + row, 6 * body + d)] += sign * e[d];
                    j[(3 * i + row, 6 * body + 3 + d)] += sign * ang[d];
                }
            }
        }
    }
    &j * minv * j.transpose()
}

/// Random SPD W.
fn spd_problem(rng: &mut Rng, m: usize) -> DMatrix<f64> {
    let g = DMatrix::<f64>::from_fn(3 * m, 3 * m, |_, _| rng.normal());
    &g * g.transpose() / (3 * m) as f64 + DMatrix::<f64>::identity(3 * m, 3 * m) * 0.05
}

/// Tangential part of the problem for fixed r_N: (A = W_TT, c = b_T + W_TN r_N).
fn tangential_qp(w: &DMatrix<f64>, b: &[f64], rn: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let m = rn.len();
    let a = DMatrix::<f64>::from_fn(2 * m, 2 * m, |p, q| w[(3 * (p / 2) + 1 + p % 2, 3 * (q / 2) + 1 + q % 2)]);
    let c = DVector::<f64>::from_fn(2 * m, |p, _| {
        let row = 3 * (p / 2) + 1 + p % 2;
        b[row] + (0..m).map(|j| w[(row, 3 * j)] * rn[j]).sum::<f64>()
    });
    (a, c)
}

/// The Cartesian reference: a primal log-barrier method on the convex problem
/// `min 1/2 x^T A x + c^T x`, `|x_i|^2 <= R_i^2`, with dense Newton steps, followed until
/// the duality-gap bound `n / t` is 1e-15 of the objective scale. Slow and certain.
fn cartesian_reference(a: &DMatrix<f64>, c: &DVector<f64>, radius: &[f64]) -> DVector<f64> {
    let act: Vec<usize> = (0..radius.len()).filter(|&i| radius[i] > 0.0).collect();
    let n = act.len();
    let mut x = DVector::<f64>::zeros(2 * radius.len());
    if n == 0 {
        return x;
    }
    let idx: Vec<usize> = act.iter().flat_map(|&i| [2 * i, 2 * i + 1]).collect();
    let aa = DMatrix::<f64>::from_fn(2 * n, 2 * n, |p, q| a[(idx[p], idx[q])]);
    let cc = DVector::<f64>::from_fn(2 * n, |p, _| c[idx[p]]);
    let rr: Vec<f64> = act.iter().map(|&i| radius[i]).collect();
    let rmax = rr.iter().cloned().fold(0.0, f64::max);
    let lmax = (0..2 * n).map(|p| (0..2 * n).map(|q| aa[(p, q)].abs()).sum::<f64>()).fold(0.0, f64::max);
    let fs = (cc.amax() * rmax).max(lmax * rmax * rmax).max(1e-300);
    let phi = |x: &DVector<f64>, t: f64| -> f64 {
        let mut v = t * (0.5 * x.dot(&(&aa * x)) + cc.dot(x));
        for k in 0..n {
            let s = rr[k] * rr[k] - x[2 * k] * x[2 * k] - x[2 * k + 1] * x[2 * k + 1];
            if s <= 0.0 {
                return f64::INFINITY;
            }
            v -= s.ln();
        }
        v
    };
    let mut y = DVector::<f64>::zeros(2 * n);
    let mut t = 1.0 / fs;
    loop {
        for _ in 0..500 {
            let mut g = (&aa * &y + &cc) * t;
            let mut h = &aa * t;
            for k in 0..n {
                let (x0, x1) = (y[2 * k], y[2 * k + 1]);
                let s = rr[k] * rr[k] - x0 * x0 - x1 * x1;
                g[2 * k] += 2.0 * x0 / s;
                g[2 * k + 1] += 2.0 * x1 / s;
                let xs = [x0, x1];
                for p in 0..2 {
                    h[(2 * k + p, 2 * k + p)] += 2.0 / s;
                    for q in 0..2 {
                        h[(2 * k + p, 2 * k + q)] += 4.0 * xs[p] * xs[q] / (s * s);
                    }
                }
            }
            // SPD in exact arithmetic; at the end of the path it may be too ill-conditioned.
            let Some(ch) = h.cholesky() else { break };
            let dx = -ch.solve(&g);
            let dec2 = -g.dot(&dx);
            if dec2 < 1e-10 {
                break;
            }
            let f0 = phi(&y, t);
            let mut alpha = 1.0;
            while phi(&(&y + &dx * alpha), t) > f0 - 0.25 * alpha * dec2 && alpha > 1e-12 {
                alpha *= 0.5;
            }
            if alpha <= 1e-12 {
                break; // no progress left at rounding level
            }
            y += &dx * alpha;
        }
        if n as f64 / t < 1e-15 * fs {
            break;
        }
        t *= 10.0;
    }
    for (k, &i) in act.iter().enumerate() {
        x[2 * i] = y[2 * k];
        x[2 * i + 1] = y[2 * k + 1];
    }
    x
}

/// The 2-D reference by the secular equation: `x = -(A + l I)^-1 c` with the smallest
/// `l >= 0` such that `|x| <= R` (bisection on the monotone `|x(l)|`).
fn secular_reference(a: &Sym2, c: [f64; 2], radius: f64) -> [f64; 2] {
    let solve = |l: f64| {
        let s = a.shifted(l);
        let det = s.det();
        [-(s.c * c[0] - s.b * c[1]) / det, -(s.a * c[1] - s.b * c[0]) / det]
    };
    let norm = |x: [f64; 2]| (x[0] * x[0] + x[1] * x[1]).sqrt();
    if a.det() > 0.0 && norm(solve(0.0)) <= radius {
        return solve(0.0);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while norm(solve(hi)) > radius {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if norm(solve(mid)) > radius {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    solve(hi)
}

fn tight() -> FrictionSettings {
    FrictionSettings {
        max_sweeps: 200_000,
        sweep_tolerance: 1e-14,
        max_iterations: 500,
        tolerance: 1e-12,
        ..Default::default()
    }
}

fn objective(a: &DMatrix<f64>, c: &DVector<f64>, x: &DVector<f64>) -> f64 {
    0.5 * x.dot(&(a * x)) + c.dot(x)
}

fn tangential_of(r: &[f64]) -> DVector<f64> {
    let m = r.len() / 3;
    DVector::from_fn(2 * m, |p, _| r[3 * (p / 2) + 1 + p % 2])
}

/// Checks maximal dissipation: sticking contacts have v_T ~ 0, sliding ones have
/// r_T = -mu r_N v_T / |v_T|. Returns the number of (sticking, sliding) contacts.
fn check_coulomb(w: &DMatrix<f64>, b: &[f64], mu: &[f64], r: &[f64], tol: f64) -> (usize, usize) {
    let m = mu.len();
    let v = w * DVector::from_column_slice(r) + DVector::from_column_slice(b);
    let vscale = v.amax().max(1e-300);
    let (mut stick, mut slide) = (0, 0);
    for i in 0..m {
        let radius = mu[i] * r[3 * i];
        let rt = [r[3 * i + 1], r[3 * i + 2]];
        let vt = [v[3 * i + 1], v[3 * i + 2]];
        let rho = (rt[0] * rt[0] + rt[1] * rt[1]).sqrt();
        let sv = (vt[0] * vt[0] + vt[1] * vt[1]).sqrt();
        assert!(rho <= radius * (1.0 + 1e-12) + 1e-300, "contact {i}: outside the cone ({rho} > {radius})");
        if rho < radius * (1.0 - 1e-6) {
            assert!(sv <= tol * vscale, "contact {i} sticks but slips at {sv} (scale {vscale})");
            stick += 1;
        } else if sv > tol * vscale && radius > 0.0 {
            for d in 0..2 {
                let want = -radius * vt[d] / sv;
                assert!(
                    (rt[d] - want).abs() <= 1e3 * tol * radius,
                    "contact {i}: impulse {rt:?} does not oppose slip {vt:?}"
                );
            }
            slide += 1;
        }
    }
    (stick, slide)
}

// ---------------------------------------------------------------- single contact

#[test]
fn single_contact_diagonal_is_projection_of_predictor() {
    let mut rng = Rng(1);
    let (mut n_stick, mut n_slide) = (0, 0);
    for case in 0..200 {
        let (wn, wt) = (rng.range(0.5, 2.0), rng.range(0.1, 3.0));
        let w = BlockSparseDelassus::from_triplets(1, [(0, 0, Mat3::from_diagonal(&Vec3::new(wn, wt, wt)))]).unwrap();
        let bt = [rng.normal(), rng.normal()];
        let (rn, mu) = (rng.range(0.0, 1.0), rng.range(0.1, 1.0));
        let b = [rng.normal(), bt[0], bt[1]];
        let res = solve_tangential(&w, &b, &[mu], &[rn, 0.0, 0.0], &FrictionSettings::default()).unwrap();
        let pred = [-bt[0] / wt, -bt[1] / wt];
        let np = (pred[0] * pred[0] + pred[1] * pred[1]).sqrt();
        let radius = mu * rn;
        let want = if np <= radius {
            n_stick += 1;
            pred
        } else {
            n_slide += 1;
            [pred[0] * radius / np, pred[1] * radius / np]
        };
        let r = &res.impulses;
        assert_eq!(r[0], rn, "case {case}: the normal impulse is fixed");
        assert!((r[1] - want[0]).abs() < 1e-12 && (r[2] - want[1]).abs() < 1e-12, "case {case}: {r:?} vs {want:?}");
        assert!(res.converged && res.residual < 1e-12, "case {case}: {res:?}");
        if np > radius {
            // Sliding: the impulse is opposite the slip velocity.
            let vt = [wt * r[1] + bt[0], wt * r[2] + bt[1]];
            assert!(vt[0] * r[1] + vt[1] * r[2] < 0.0);
        }
    }
    assert!(n_stick > 10 && n_slide > 10, "{n_stick} sticking, {n_slide} sliding");
}

#[test]
fn local_polar_solver_matches_secular_equation_when_anisotropic() {
    let mut rng = Rng(2);
    let mut worst: f64 = 0.0;
    for case in 0..20_000 {
        // Eigenvalues spanning up to 1e4 in ratio, random axes, small and large linear terms.
        let l1 = rng.range(0.01, 1.0);
        let l2 = l1 * 10f64.powf(rng.range(0.0, 4.0));
        let phi = rng.range(0.0, std::f64::consts::PI);
        let (s, co) = phi.sin_cos();
        let a = Sym2 { a: l1 * co * co + l2 * s * s, b: (l1 - l2) * co * s, c: l1 * s * s + l2 * co * co };
        let mag = 10f64.powf(rng.range(-3.0, 1.0));
        let c = [mag * rng.normal(), mag * rng.normal()];
        let radius = rng.range(0.05, 1.0);
        let x = disc_minimiser(&a, c, radius);
        let y = secular_reference(&a, c, radius);
        let err = ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt() / radius;
        worst = worst.max(err);
        assert!(err < 1e-12, "case {case}: polar {x:?} vs secular {y:?} (A {a:?}, c {c:?}, R {radius})");
    }
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn single_contact_anisotropic_polar_equals_cartesian() {
    let mut rng = Rng(3);
    for case in 0..50 {
        let g = DMatrix::<f64>::from_fn(3, 3, |_, _| rng.normal());
        let mut w = &g * g.transpose() + DMatrix::<f64>::identity(3, 3) * 0.01;
        // Make the tangential block strongly anisotropic.
        w[(2, 2)] *= 30.0;
        w[(2, 1)] *= 5.0;
        w[(1, 2)] *= 5.0;
        let w = &w * w.transpose(); // keep it SPD
        let b = [rng.normal(), rng.normal(), rng.normal()];
        let (rn, mu) = (rng.range(0.1, 1.0), rng.range(0.1, 1.0));
        let res = solve_tangential(&sparse_from_dense(&w), &b, &[mu], &[rn, 0.0, 0.0], &tight()).unwrap();
        let (a, c) = tangential_qp(&w, &b, &[rn]);
        let xr = cartesian_reference(&a, &c, &[mu * rn]);
        let x = tangential_of(&res.impulses);
        assert!((&x - &xr).amax() < 1e-6 * mu * rn, "case {case}: polar {x} vs Cartesian {xr}");
    }
}

// ---------------------------------------------------------------- coupled problems

fn compare_with_reference(w: &DMatrix<f64>, rng: &mut Rng, unique: bool, label: &str) {
    let m = w.nrows() / 3;
    let b: Vec<f64> = (0..3 * m).map(|_| rng.normal()).collect();
    let mu: Vec<f64> = (0..m).map(|_| rng.range(0.1, 1.0)).collect();
    let rn: Vec<f64> = (0..m).map(|i| if i % 7 == 3 { 0.0 } else { rng.range(0.0, 1.0) }).collect();
    let mut r0 = vec![0.0; 3 * m];
    for i in 0..m {
        r0[3 * i] = rn[i];
    }
    let res = solve_tangential(&sparse_from_dense(w), &b, &mu, &r0, &tight()).unwrap();
    let (a, c) = tangential_qp(w, &b, &rn);
    let radius: Vec<f64> = (0..m).map(|i| mu[i] * rn[i]).collect();
    let xr = cartesian_reference(&a, &c, &radius);
    let x = tangential_of(&res.impulses);
    // The velocities W_TT x + c are unique even where x is not (singular W).
    let (vx, vr) = (&a * &x + &c, &a * &xr + &c);
    let rmax = radius.iter().cloned().fold(0.0, f64::max);
    let scale = c.amax().max(a.amax() * rmax);
    let dv = (&vx - &vr).amax() / scale;
    assert!(
        dv < 1e-6,
        "{label}: velocities differ by {dv} (relative); sweeps {}, residual {}",
        res.sweeps,
        res.residual
    );
    let (fx, fr) = (objective(&a, &c, &x), objective(&a, &c, &xr));
    assert!((fx - fr).abs() <= 1e-9 * scale * rmax * m as f64, "{label}: objectives {fx} vs {fr}");
    if unique {
        let dx = (&x - &xr).amax() / rmax;
        assert!(dx < 1e-6, "{label}: impulses differ by {dx} (relative)");
    }
    assert!(res.residual < 1e-7, "{label}: residual {}", res.residual);
    let (stick, slide) = check_coulomb(w, &b, &mu, &res.impulses, 1e-6);
    assert!(stick + slide > 0, "{label}");
}

#[test]
fn coupled_spd_problems_polar_equals_cartesian() {
    let mut rng = Rng(4);
    for m in [2usize, 3, 5, 8, 13, 21, 34, 50] {
        for rep in 0..3 {
            let w = spd_problem(&mut rng, m);
            compare_with_reference(&w, &mut rng, true, &format!("SPD m = {m} rep {rep}"));
        }
    }
}

#[test]
fn coupled_rank_deficient_problems_polar_equals_cartesian() {
    let mut rng = Rng(5);
    for m in [2usize, 3, 5, 8, 13, 21, 34, 50] {
        for bodies in [1usize, 2, 4] {
            let w = rigid_problem(&mut rng, m, bodies);
            compare_with_reference(&w, &mut rng, false, &format!("rigid m = {m}, {bodies} bodies"));
        }
    }
}

// ---------------------------------------------------------------- rho = 0

#[test]
fn zero_slip_and_zero_normal_impulse_give_zero_friction() {
    // Contact 0: b_T = 0 exactly and no coupling -> r_T = 0 exactly (rho = 0 is the answer).
    // Contact 1: r_N = 0 -> radius 0 -> r_T = 0 whatever the slip.
    let w = BlockSparseDelassus::from_triplets(
        2,
        [
            (0, 0, Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 0.5))),
            (1, 1, Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 1.0))),
        ],
    )
    .unwrap();
    let b = [-1.0, 0.0, 0.0, -1.0, 3.0, -4.0];
    let r0 = [0.7, 0.2, -0.1, 0.0, 0.0, 0.0]; // a nonzero warm start for contact 0
    for cone in [ConeKind::Polar, ConeKind::Pyramid(8)] {
        let s = FrictionSettings { cone, ..Default::default() };
        let res = solve_tangential(&w, &b, &[0.5, 0.5], &r0, &s).unwrap();
        let r = &res.impulses;
        assert!(r[1].abs() < 1e-15 && r[2].abs() < 1e-15, "{cone:?}: {r:?}");
        assert_eq!((r[4], r[5]), (0.0, 0.0), "{cone:?}");
        assert!(res.converged);
    }
}

#[test]
fn polar_newton_leaves_rho_zero() {
    let mut rng = Rng(6);
    for case in 0..2000 {
        let g = [[rng.normal(), rng.normal()], [rng.normal(), rng.normal()]];
        let a = Sym2 {
            a: g[0][0] * g[0][0] + g[0][1] * g[0][1] + 0.01,
            b: g[0][0] * g[1][0] + g[0][1] * g[1][1],
            c: g[1][0] * g[1][0] + g[1][1] * g[1][1] + 0.01,
        };
        let c = [rng.normal(), rng.normal()];
        let radius = rng.range(0.01, 2.0);
        // Start at rho = 0 pointing the wrong way (along +c, where the theta-gradient is 0).
        let theta = c[1].atan2(c[0]) + rng.range(-0.1, 0.1);
        let x = polar_newton(&a, c, radius, 0.0, [theta.cos(), theta.sin()]);
        let y = secular_reference(&a, c, radius);
        let err = ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt() / radius;
        assert!(err < 1e-12, "case {case}: {x:?} vs {y:?}");
    }
    // c = 0: rho = 0 is optimal and stays.
    let a = Sym2 { a: 1.0, b: 0.2, c: 0.5 };
    assert_eq!(polar_newton(&a, [0.0, 0.0], 1.0, 0.0, [0.6, 0.8]), [0.0, 0.0]);
}

#[test]
fn coupled_contact_with_zero_own_slip_leaves_rho_zero() {
    // Contact 0 has b_T = 0 and starts at r_T = 0, but contact 1 drags it through W_01.
    let mut w = DMatrix::<f64>::identity(6, 6);
    for (p, q) in [(1, 4), (2, 5)] {
        w[(p, q)] = 0.5;
        w[(q, p)] = 0.5;
    }
    let b = [-1.0, 0.0, 0.0, -1.0, 2.0, 1.0];
    let r0 = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    let mu = [0.8, 0.3];
    let res = solve_tangential(&sparse_from_dense(&w), &b, &mu, &r0, &tight()).unwrap();
    let (a, c) = tangential_qp(&w, &b, &[1.0, 1.0]);
    let xr = cartesian_reference(&a, &c, &[0.8, 0.3]);
    let x = tangential_of(&res.impulses);
    assert!((x[0].abs() + x[1].abs()) > 0.01, "contact 0 must pick up friction: {x}");
    assert!((&x - &xr).amax() < 1e-7, "{x} vs {xr}");
}

// ---------------------------------------------------------------- staggered projections

fn staggered_single(w: &DMatrix<f64>, want: [f64; 3], vt: [f64; 2], mu: f64) {
    // b such that `want` satisfies v_N = 0 and v_T = vt.
    let r = DVector::from_column_slice(&want);
    let v = DVector::from_column_slice(&[0.0, vt[0], vt[1]]);
    let b = &v - w * &r;
    let res = solve_staggered(&sparse_from_dense(w), b.as_slice(), &[mu], &[0.3, 0.0, 0.0], &tight()).unwrap();
    for d in 0..3 {
        assert!((res.impulses[d] - want[d]).abs() < 1e-9, "{:?} vs {want:?}: {res:?}", res.impulses);
    }
    assert!(res.converged && res.iterations > 1, "{res:?}");
}

#[test]
fn staggered_single_contact_with_normal_tangential_coupling() {
    let w = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.3, 1.5, 0.1, -0.2, 0.1, 1.0]);
    let mu = 0.5;
    // Sliding along u: r_T = -mu r_N u, v_T = 0.8 u, v_N = 0.
    let u = [0.7f64.cos(), 0.7f64.sin()];
    staggered_single(&w, [1.0, -mu * u[0], -mu * u[1]], [0.8 * u[0], 0.8 * u[1]], mu);
    // Sticking: v = 0 with |r_T| < mu r_N.
    staggered_single(&w, [1.0, 0.1, -0.2], [0.0, 0.0], mu);
    // Separating: b_N > 0 and no coupling push -> r = 0.
    let res = solve_staggered(&sparse_from_dense(&w), &[1.0, 0.2, 0.1], &[mu], &[0.5, 0.0, 0.0], &tight()).unwrap();
    assert!(res.impulses.iter().all(|x| x.abs() < 1e-14), "{res:?}");
}

/// A soft block on a plane: contact i on an `n x n` grid between the block's vertex i and
/// the four corner vertices of a deformable sheet cell (shared with the neighbours), frames
/// tilted a little: W couples each contact with its 8 neighbours.
fn grid_problem(n: usize, rng: &mut Rng) -> (BlockSparseDelassus, Vec<f64>, Vec<f64>, Vec<f64>) {
    let m = n * n;
    let sheet = |x: usize, y: usize| x + (n + 1) * y;
    let point_inv_mass = 1.0 / 0.01;
    let sheet_inv_mass = 1.0 / 0.02;
    let frames: Vec<Mat3> =
        (0..m).map(|_| frame(Vec3::new(0.1 * rng.normal(), 0.1 * rng.normal(), 1.0).normalize())).collect();
    // Per contact: the sheet vertices with weights.
    let corners = |i: usize| {
        let (x, y) = (i % n, i / n);
        [sheet(x, y), sheet(x + 1, y), sheet(x, y + 1), sheet(x + 1, y + 1)]
    };
    let mut t = Vec::new();
    for i in 0..m {
        let (x, y) = ((i % n) as isize, (i / n) as isize);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (xj, yj) = (x + dx, y + dy);
                if xj < 0 || yj < 0 || xj >= n as isize || yj >= n as isize {
                    continue;
                }
                let j = xj as usize + n * yj as usize;
                let shared = corners(i).iter().filter(|v| corners(j).contains(v)).count() as f64;
                let mut s = shared * 0.25 * 0.25 * sheet_inv_mass;
                if i == j {
                    s += point_inv_mass;
                }
                t.push((i, j, frames[i] * frames[j].transpose() * s));
            }
        }
    }
    let w = BlockSparseDelassus::from_triplets(m, t).unwrap();
    let mut b = vec![0.0; 3 * m];
    let mut r = vec![0.0; 3 * m];
    for i in 0..m {
        b[3 * i] = -0.1 - 0.05 * rng.uniform();
        b[3 * i + 1] = 0.05 * rng.normal() + 0.03;
        b[3 * i + 2] = 0.05 * rng.normal();
        r[3 * i] = 1e-3 * rng.range(0.5, 1.5);
    }
    let mu = vec![0.4; m];
    (w, b, mu, r)
}

#[test]
fn staggered_grid_converges_and_satisfies_coulomb() {
    let mut rng = Rng(7);
    let (w, b, mu, r0) = grid_problem(20, &mut rng);
    let res = solve_staggered(
        &w,
        &b,
        &mu,
        &r0,
        &FrictionSettings {
            tolerance: 1e-10,
            sweep_tolerance: 1e-12,
            max_sweeps: 5000,
            max_iterations: 200,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(res.converged, "{:?}", (res.iterations, res.sweeps, res.change, res.residual));
    assert!(res.residual < 1e-8, "{}", res.residual);
    // Normal complementarity and Coulomb against a dense copy.
    let m = mu.len();
    let mut wd = DMatrix::<f64>::zeros(3 * m, 3 * m);
    for i in 0..m {
        w.row_blocks(i, &mut |j, blk| wd.view_mut((3 * i, 3 * j), (3, 3)).copy_from(blk));
    }
    let v = &wd * DVector::from_column_slice(&res.impulses) + DVector::from_column_slice(&b);
    for i in 0..m {
        assert!(res.impulses[3 * i] >= 0.0 && v[3 * i] > -1e-8, "contact {i}: v_N = {}", v[3 * i]);
        assert!(res.impulses[3 * i] * v[3 * i] < 1e-10);
    }
    let (stick, slide) = check_coulomb(&wd, &b, &mu, &res.impulses, 1e-6);
    assert!(stick > 0 && slide > 0, "{stick} sticking, {slide} sliding");
}

// ---------------------------------------------------------------- pyramid baseline

/// The largest `s` for which a predictor `s e_phi` sticks, with W = I, r_N = mu = 1.
fn sliding_threshold(cone: ConeKind, phi: f64) -> f64 {
    let w = BlockSparseDelassus::from_triplets(1, [(0, 0, Mat3::identity())]).unwrap();
    let e = [phi.cos(), phi.sin()];
    let settings = FrictionSettings { cone, ..Default::default() };
    let sticks = |s: f64| {
        let b = [-1.0, -s * e[0], -s * e[1]];
        let p = FrictionProblem::new(&w, &b, &[1.0]).unwrap();
        let r = p.solve_tangential(&[1.0, 0.0, 0.0], &settings).unwrap().impulses;
        (r[1] - s * e[0]).abs() + (r[2] - s * e[1]).abs() < 1e-12
    };
    let (mut lo, mut hi) = (0.0, 2.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if sticks(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn pyramid_anisotropy_against_polar_cone() {
    let dirs: Vec<f64> = (0..720).map(|k| 2.0 * std::f64::consts::PI * k as f64 / 720.0).collect();
    for &phi in dirs.iter().step_by(7) {
        let t = sliding_threshold(ConeKind::Polar, phi);
        assert!((t - 1.0).abs() < 1e-9, "polar threshold {t} at {phi}");
    }
    for (k, expected) in
        [(4u32, 1.0 - (std::f64::consts::PI / 4.0).cos()), (8, 1.0 - (std::f64::consts::PI / 8.0).cos())]
    {
        let th: Vec<f64> = dirs.iter().map(|&phi| sliding_threshold(ConeKind::Pyramid(k), phi)).collect();
        let worst = 1.0 - th.iter().cloned().fold(f64::INFINITY, f64::min);
        let best = th.iter().cloned().fold(0.0, f64::max);
        let nominal = if k == 4 { 0.29 } else { 0.076 };
        assert!((worst - nominal).abs() < 0.005, "k = {k}: worst deficit {worst}, expected about {nominal}");
        assert!((worst - expected).abs() < 1e-9, "k = {k}: worst deficit {worst} vs 1 - cos(pi/k) = {expected}");
        assert!((best - 1.0).abs() < 1e-9, "k = {k}: vertex directions reach the circle ({best})");
    }
}

#[test]
fn pyramid_solution_is_a_polygon_kkt_point() {
    // Coupled problems: the pyramid solution must beat every feasible perturbation.
    let mut rng = Rng(8);
    for m in [3usize, 10, 30] {
        let w = spd_problem(&mut rng, m);
        let b: Vec<f64> = (0..3 * m).map(|_| rng.normal()).collect();
        let mu: Vec<f64> = (0..m).map(|_| rng.range(0.1, 1.0)).collect();
        let mut r0 = vec![0.0; 3 * m];
        for i in 0..m {
            r0[3 * i] = rng.range(0.1, 1.0);
        }
        let rn: Vec<f64> = (0..m).map(|i| r0[3 * i]).collect();
        let s = FrictionSettings { cone: ConeKind::Pyramid(6), ..tight() };
        let res = solve_tangential(&sparse_from_dense(&w), &b, &mu, &r0, &s).unwrap();
        assert!(res.converged && res.residual < 1e-9, "m = {m}: {res:?}");
        let (a, c) = tangential_qp(&w, &b, &rn);
        let x = tangential_of(&res.impulses);
        let f0 = objective(&a, &c, &x);
        let h = (std::f64::consts::PI / 6.0).cos();
        for _ in 0..200 {
            let mut y = &x + DVector::from_fn(2 * m, |_, _| 1e-3 * rng.normal());
            for i in 0..m {
                // Pull into the hexagon by scaling.
                let radius = mu[i] * rn[i];
                let worst = (0..6)
                    .map(|j| {
                        let t = 2.0 * std::f64::consts::PI * j as f64 / 6.0;
                        (t.cos() * y[2 * i] + t.sin() * y[2 * i + 1]) / (h * radius)
                    })
                    .fold(0.0, f64::max);
                if worst > 1.0 {
                    y[2 * i] /= worst;
                    y[2 * i + 1] /= worst;
                }
            }
            assert!(objective(&a, &c, &y) >= f0 - 1e-12, "m = {m}: a feasible point beats the solution");
        }
    }
}

// ---------------------------------------------------------------- operator and determinism

#[test]
fn block_sparse_apply_matches_dense() {
    let mut rng = Rng(9);
    let w = rigid_problem(&mut rng, 12, 2);
    let ws = sparse_from_dense(&w);
    let x: Vec<f64> = (0..36).map(|_| rng.normal()).collect();
    let mut y = vec![0.0; 36];
    ws.apply(&x, &mut y);
    let yd = &w * DVector::from_column_slice(&x);
    assert!((DVector::from_column_slice(&y) - yd).amax() < 1e-12);
    assert_eq!(ws.diagonal_block(3), w.fixed_view::<3, 3>(9, 9).into_owned());
    // Duplicates are summed; bad indices are rejected.
    let d = BlockSparseDelassus::from_triplets(2, [(0, 1, Mat3::identity()), (0, 1, Mat3::identity())]).unwrap();
    assert_eq!(d.block(0, 1), Some(&(Mat3::identity() * 2.0)));
    assert!(BlockSparseDelassus::from_triplets(2, [(0, 2, Mat3::identity())]).is_err());
    assert!(solve_tangential(&d, &[0.0; 5], &[0.5, 0.5], &[0.0; 6], &FrictionSettings::default()).is_err());
}

#[test]
fn bitwise_deterministic_across_thread_counts() {
    let mut rng = Rng(10);
    let (w, b, mu, r0) = grid_problem(64, &mut rng); // 4096 contacts: colours run in parallel
    let run = |threads: usize, cone: ConeKind| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let s = FrictionSettings { cone, ..Default::default() };
            let p = FrictionProblem::new(&w, &b, &mu).unwrap();
            assert!(p.colour_count() <= 6, "{} colours", p.colour_count());
            let t = p.solve_tangential(&r0, &s).unwrap();
            let st = p.solve_staggered(&r0, &s).unwrap();
            (t, st)
        })
    };
    for cone in [ConeKind::Polar, ConeKind::Pyramid(8)] {
        let (t1, s1) = run(1, cone);
        let (t2, s2) = run(2, cone);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&t1.impulses), bits(&t2.impulses), "{cone:?} tangential");
        assert_eq!(bits(&s1.impulses), bits(&s2.impulses), "{cone:?} staggered");
        assert_eq!((s1.iterations, s1.sweeps, s1.change.to_bits()), (s2.iterations, s2.sweeps, s2.change.to_bits()));
        assert!(s1.converged, "{cone:?}: {:?}", (s1.iterations, s1.sweeps, s1.change, s1.residual));
    }
}
