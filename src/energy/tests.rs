//! Tests of the material models and the tet element: finite differences, rest state, linear
//! limit (E, nu), PSD projection (analytic vs generic), inversion behaviour, masses.

use super::material::{modal_sym9, sym9_to_mat9, Kinematics};
use super::test_util::Rng;
use super::*;
use crate::math::{vec9, Mat12, Mat3, Mat9, Vec12, Vec3};
use nalgebra::SymmetricEigen;

const E: f64 = 1.0e6;
const NU: f64 = 0.4;

fn snh() -> Material {
    Material::new(ElasticModel::StableNeoHookean, E, NU)
}
fn nh() -> Material {
    Material::new(ElasticModel::NeoHookean, E, NU)
}

/// max |a - b| / max |b| over the entries (norm-wise relative error).
fn rel_err<const R: usize, const C: usize>(a: &nalgebra::SMatrix<f64, R, C>, b: &nalgebra::SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

/// The transposition permutation T on vec(F): vec(G^T) = T vec(G).
fn transposition() -> Mat9 {
    let mut t = Mat9::zeros();
    for i in 0..3 {
        for j in 0..3 {
            t[(3 * j + i, 3 * i + j)] = 1.0;
        }
    }
    t
}

fn min_eig<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> f64
where
    nalgebra::Const<N>: nalgebra::DimSub<nalgebra::Const<1>>,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<nalgebra::Const<N>>
        + nalgebra::allocator::Allocator<<nalgebra::Const<N> as nalgebra::DimSub<nalgebra::Const<1>>>::Output>,
{
    SymmetricEigen::new(*m).eigenvalues.min()
}

/// A random, reasonably shaped, positively oriented rest tet of size ~`size`.
fn random_rest_tet(rng: &mut Rng, size: f64) -> [Vec3; 4] {
    loop {
        let c = rng.vec3(3.0);
        let x = [c + rng.vec3(size), c + rng.vec3(size), c + rng.vec3(size), c + rng.vec3(size)];
        let det = (x[1] - x[0]).cross(&(x[2] - x[0])).dot(&(x[3] - x[0]));
        let lmax = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
            .iter()
            .map(|&(i, j)| (x[i] - x[j]).norm())
            .fold(0.0, f64::max);
        if det > 0.1 * lmax.powi(3) {
            return x;
        }
    }
}

/// Applies x -> F_target-style deformation: x' = R (x + perturbation), with a given F on the rest.
fn deform(rest: &[Vec3; 4], f: &Mat3, t: Vec3) -> [Vec3; 4] {
    [f * rest[0] + t, f * rest[1] + t, f * rest[2] + t, f * rest[3] + t]
}

fn flatten(x: &[Vec3; 4]) -> Vec12 {
    Vec12::from_fn(|r, _| x[r / 3][r % 3])
}
fn unflatten(v: &Vec12) -> [Vec3; 4] {
    [
        Vec3::new(v[0], v[1], v[2]),
        Vec3::new(v[3], v[4], v[5]),
        Vec3::new(v[6], v[7], v[8]),
        Vec3::new(v[9], v[10], v[11]),
    ]
}

/// Random deformation gradients: near identity, large, and (if `inverted`) with det < 0,
/// plus configurations with (nearly) repeated singular values.
fn sample_fs(rng: &mut Rng, n: usize, inverted: bool) -> Vec<Mat3> {
    let mut out = Vec::new();
    for _ in 0..n {
        out.push(rng.near_identity(0.05));
        out.push(rng.near_identity(0.4));
        let s = Vec3::new(rng.range(0.5, 1.8), rng.range(0.5, 1.8), rng.range(0.5, 1.8));
        out.push(rng.with_singular_values(s));
        let a = rng.range(0.6, 1.5);
        let b = rng.range(0.5, 1.5);
        out.push(rng.with_singular_values(Vec3::new(a, a * (1.0 + 1e-9), b)));
        out.push(rng.with_singular_values(Vec3::new(a, a, a)));
        if inverted {
            out.push(rng.with_singular_values(Vec3::new(s[0], s[1], -s[2])));
            out.push(rng.with_singular_values(Vec3::new(a, a, -a)));
            out.push(rng.with_singular_values(Vec3::new(a, -0.3 * a, -0.3 * a)));
            out.push(rng.with_singular_values(Vec3::new(a, 0.7, 1e-10)));
            let f = rng.mat3(1.5);
            out.push(f);
        }
    }
    out
}

// ---------------------------------------------------------------- material level

#[test]
fn rest_state_zero_energy_zero_stress() {
    for m in [snh(), nh()] {
        let i = Mat3::identity();
        assert_eq!(m.energy_density(&i), 0.0, "{:?}", m.model);
        let p = m.pk1(&i);
        assert!(p.amax() <= 1e-12 * m.lame.mu, "{:?}: P(I) = {p}", m.model);
        // Rigid rotations: no energy, no stress (to round-off).
        let mut rng = Rng::new(3);
        for _ in 0..20 {
            let r = rng.rotation();
            assert!(m.energy_density(&r).abs() <= 1e-12 * m.lame.mu);
            assert!(m.pk1(&r).amax() <= 1e-12 * m.lame.mu);
        }
    }
}

#[test]
fn snh_matches_design_formula_up_to_the_rest_constant() {
    let m = snh();
    let (mu, lambda) = (m.lame.mu, m.lame.lambda);
    let mup = 4.0 * mu / 3.0;
    let lp = lambda + 5.0 * mu / 6.0;
    let alpha = 1.0 + 3.0 * mup / (4.0 * lp);
    let design = |f: &Mat3| {
        let ic = f.norm_squared();
        let j = f.determinant();
        0.5 * mup * (ic - 3.0) + 0.5 * lp * (j - alpha).powi(2) - 0.5 * mup * (ic + 1.0).ln()
    };
    let rest = design(&Mat3::identity());
    let expected_rest = mu * mu / (2.0 * lp) - 4.0 / 3.0 * mu * 2f64.ln();
    assert!((rest - expected_rest).abs() <= 1e-12 * mu, "{rest} vs {expected_rest}");
    assert!(rest.abs() > 0.1 * mu, "the rest constant is not negligible: {rest}");
    let mut rng = Rng::new(11);
    for f in sample_fs(&mut rng, 20, true) {
        let ours = m.energy_density(&f);
        let theirs = design(&f) - rest;
        assert!((ours - theirs).abs() <= 1e-9 * mu.max(theirs.abs()), "{ours} vs {theirs} at {f}");
    }
}

#[test]
fn rest_stiffness_is_linear_elasticity() {
    let t = transposition();
    let one = vec9(&Mat3::identity());
    for m in [snh(), nh(), Material::new(ElasticModel::StableNeoHookean, 3.0e4, 0.0)] {
        let (mu, lambda) = (m.lame.mu, m.lame.lambda);
        let c = (Mat9::identity() + t) * mu + one * one.transpose() * lambda;
        let s = m.dpdf(&Mat3::identity());
        assert!((s - c).amax() <= 1e-12 * (mu + lambda), "{:?}: {}", m.model, s - c);
        // Already PSD at rest: the projections must return it unchanged.
        assert!((m.dpdf_projected(&Mat3::identity()) - c).amax() <= 1e-12 * (mu + lambda));
        assert!((m.dpdf_projected_eigen(&Mat3::identity()) - c).amax() <= 1e-9 * (mu + lambda));
    }
}

#[test]
fn pk1_and_dpdf_match_finite_differences() {
    let mut rng = Rng::new(5);
    for m in [snh(), nh()] {
        let inverted = m.model == ElasticModel::StableNeoHookean;
        for f in sample_fs(&mut rng, 10, inverted) {
            let p = m.pk1(&f);
            let s = m.dpdf(&f);
            let h = 1e-6;
            let mut p_fd = Mat3::zeros();
            let mut s_fd = Mat9::zeros();
            for c in 0..9 {
                let mut fp = f;
                let mut fm = f;
                fp.as_mut_slice()[c] += h;
                fm.as_mut_slice()[c] -= h;
                p_fd.as_mut_slice()[c] = (m.energy_density(&fp) - m.energy_density(&fm)) / (2.0 * h);
                let dp = (vec9(&m.pk1(&fp)) - vec9(&m.pk1(&fm))) / (2.0 * h);
                s_fd.set_column(c, &dp);
            }
            // Stress magnitudes here are >= ~1e-2 mu except near rest; compare against mu.
            let ep = (p_fd - p).amax() / p.amax().max(m.lame.mu);
            let es = rel_err(&s_fd, &s);
            assert!(ep < 1e-6, "{:?} P: {ep:e} at {f}", m.model);
            assert!(es < 1e-6, "{:?} dPdF: {es:e} at {f}", m.model);
            assert!(rel_err(&s.transpose(), &s) < 1e-14);
        }
    }
}

#[test]
fn analytic_eigensystem_reproduces_exact_dpdf() {
    // The unclamped modal sum must equal the world-frame exact dPdF: this checks the twist,
    // flip and scaling eigenvalues and vectors (and the SVD sign conventions) exactly.
    let mut rng = Rng::new(17);
    for m in [snh(), nh()] {
        let inverted = m.model == ElasticModel::StableNeoHookean;
        for f in sample_fs(&mut rng, 20, inverted) {
            let k = Kinematics::new(&f);
            let d = m.derivs(&k);
            let svd = svd3_rv(&f);
            let modal = Material::modal_from(&d, &svd);
            let s = sym9_to_mat9(&modal_sym9(&svd.v, &svd.u, &modal));
            let exact = m.dpdf(&f);
            assert!(rel_err(&s, &exact) < 1e-12, "{:?}: {:e} at {f}", m.model, rel_err(&s, &exact));
            // And the analytic eigenvalues are the eigenvalues.
            let mut ana = m.dpdf_eigenvalues(&f);
            ana.sort_by(|a, b| a.total_cmp(b));
            let mut gen: Vec<f64> = SymmetricEigen::new(exact).eigenvalues.iter().copied().collect();
            gen.sort_by(|a, b| a.total_cmp(b));
            let scale = exact.amax();
            for (a, g) in ana.iter().zip(&gen) {
                assert!((a - g).abs() <= 1e-10 * scale, "{ana:?} vs {gen:?}");
            }
        }
    }
}

#[test]
fn projected_dpdf_is_psd_and_matches_generic_projection() {
    let mut rng = Rng::new(23);
    let mut n_indefinite = 0;
    for m in [
        snh(),
        nh(),
        Material::new(ElasticModel::StableNeoHookean, 1e5, 0.0),
        Material::new(ElasticModel::StableNeoHookean, 1e5, 0.49),
    ] {
        let inverted = m.model == ElasticModel::StableNeoHookean;
        for f in sample_fs(&mut rng, 30, inverted) {
            let exact = m.dpdf(&f);
            let scale = exact.amax();
            if min_eig(&exact) < -1e-6 * scale {
                n_indefinite += 1;
            }
            let ana = m.dpdf_projected(&f);
            let gen = m.dpdf_projected_eigen(&f);
            assert!(min_eig(&ana) >= -1e-9 * scale, "{:?}: min eig {} at {f}", m.model, min_eig(&ana));
            assert!((ana - gen).amax() <= 1e-8 * scale, "{:?}: {:e} at {f}", m.model, (ana - gen).amax() / scale);
            assert!(rel_err(&ana.transpose(), &ana) < 1e-13);
            // A PSD matrix is its own projection.
            if min_eig(&exact) >= 0.0 {
                assert!((ana - exact).amax() <= 1e-10 * scale);
            }
        }
    }
    // The samples must exercise the clamping.
    assert!(n_indefinite > 50, "only {n_indefinite} indefinite samples");
}

#[test]
fn inverted_and_degenerate_behaviour() {
    let mut rng = Rng::new(29);
    let s = snh();
    let n = nh();
    for f in sample_fs(&mut rng, 20, true) {
        if f.determinant() <= 0.0 {
            assert!(s.energy_density(&f).is_finite());
            assert!(s.pk1(&f).iter().all(|v| v.is_finite()));
            assert!(s.dpdf_projected(&f).iter().all(|v| v.is_finite()));
            assert_eq!(n.energy_density(&f), f64::INFINITY);
        }
    }
    // Flat (det = 0) and reflected: NH infinite, SNH finite with a restoring (nonzero) stress.
    for f in
        [Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.0)), Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0)), Mat3::zeros()]
    {
        assert_eq!(n.energy_density(&f), f64::INFINITY);
        assert!(s.energy_density(&f).is_finite() && s.energy_density(&f) > 0.0);
        assert!(s.pk1(&f).iter().all(|v| v.is_finite()));
    }
    // Known answer at the flat F = diag(1, 1, 0) (I_C = 2, J = 0, cof F = diag(0, 0, 1)), by
    // hand from Psi = mu'/2 (I_C - 3) + lambda'/2 (J - alpha)^2 - mu'/2 log(I_C + 1) - Psi0,
    // mu' = 4 mu / 3, lambda' = lambda + 5 mu / 6, alpha = 1 + mu / lambda',
    // Psi0 = mu^2 / (2 lambda') - (4/3) mu log 2 (the shift making Psi(I) = 0):
    //   2 Psi_I = mu' (1 - 1 / (I_C + 1)) = (4 mu / 3)(2 / 3) = 8 mu / 9,
    //   Psi_J = lambda' (J - alpha) = -(lambda' + mu) = -(lambda + 11 mu / 6),
    //   P = 2 Psi_I F + Psi_J cof F = diag(8 mu / 9, 8 mu / 9, -(lambda + 11 mu / 6)),
    //   Psi = -mu' / 2 + lambda' alpha^2 / 2 - mu' / 2 log 3 - Psi0
    //       = 2 mu / 3 (log(4 / 3) - 1) + lambda' / 2 + mu   (the expanded form, G = F - I).
    {
        let super::Lame { mu, lambda } = s.lame;
        let lp = lambda + 5.0 * mu / 6.0;
        let f = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.0));
        let want = Mat3::from_diagonal(&Vec3::new(8.0 * mu / 9.0, 8.0 * mu / 9.0, -(lambda + 11.0 * mu / 6.0)));
        let got = s.pk1(&f);
        assert!(rel_err(&got, &want) < 1e-12, "SNH P at diag(1, 1, 0): {got} vs {want}");
        // the off-diagonal entries are exactly zero
        assert!((0..3).all(|i| (0..3).all(|j| i == j || got[(i, j)] == 0.0)), "{got}");
        let mp = 4.0 * mu / 3.0;
        let alpha = 1.0 + mu / lp;
        let psi0 = mu * mu / (2.0 * lp) - 4.0 / 3.0 * mu * 2f64.ln();
        let psi_def = -mp / 2.0 + lp * alpha * alpha / 2.0 - mp / 2.0 * 3f64.ln() - psi0;
        let psi_exp = 2.0 * mu / 3.0 * ((4.0f64 / 3.0).ln() - 1.0) + lp / 2.0 + mu;
        assert!((psi_def - psi_exp).abs() < 1e-12 * psi_exp.abs(), "{psi_def} vs {psi_exp}");
        let e = s.energy_density(&f);
        assert!((e - psi_exp).abs() < 1e-12 * psi_exp.abs(), "SNH Psi at diag(1, 1, 0): {e} vs {psi_exp}");
    }
    // Inverting through a face should cost energy: SNH energy increases as det goes 1 -> -1.
    let e1 = s.energy_density(&Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 0.5)));
    let e2 = s.energy_density(&Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -0.5)));
    assert!(e2 > e1 && e1 > 0.0);
}

/// Uniaxial stress: stretch eps along x, lateral stretch s solving P_yy = P_zz = 0.
fn uniaxial(m: &Material, eps: f64) -> (f64, f64) {
    let p_yy = |s: f64| m.pk1(&Mat3::from_diagonal(&Vec3::new(1.0 + eps, s, s)))[(1, 1)];
    let (mut lo, mut hi) = (1.0 - 2.0 * eps, 1.0 + 2.0 * eps);
    assert!(p_yy(lo) < 0.0 && p_yy(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if p_yy(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = 0.5 * (lo + hi);
    let f = Mat3::from_diagonal(&Vec3::new(1.0 + eps, s, s));
    let p = m.pk1(&f);
    assert!(p[(2, 2)].abs() <= 1e-6 * p[(0, 0)].abs());
    let sigma = p * f.transpose() / f.determinant();
    (sigma[(0, 0)] / eps, -(s - 1.0) / eps)
}

#[test]
fn small_uniaxial_stretch_reproduces_e_and_nu() {
    for model in [ElasticModel::StableNeoHookean, ElasticModel::NeoHookean] {
        for &(e, nu) in &[(1e6, 0.4), (2e5, 0.0), (5e7, 0.3), (1e4, 0.45), (1e6, 0.49)] {
            let m = Material::new(model, e, nu);
            let (e_fit, nu_fit) = uniaxial(&m, 1e-4);
            assert!((e_fit - e).abs() <= 0.01 * e, "{model:?} E={e} nu={nu}: E fit {e_fit}");
            assert!((nu_fit - nu).abs() <= 0.01 * nu.max(0.1), "{model:?} E={e} nu={nu}: nu fit {nu_fit}");
            // Tighter than the requirement: the linear limit is exact up to O(eps).
            assert!((e_fit - e).abs() <= 1e-3 * e && (nu_fit - nu).abs() <= 1e-3);
        }
    }
}

#[test]
fn material_validation() {
    use ElasticModel::*;
    assert!(Material::new(StableNeoHookean, 1e6, 0.4).validate().is_ok());
    assert!(Material::new(StableNeoHookean, 1e6, -0.3).validate().is_ok());
    assert!(Material::new(NeoHookean, 1e6, 0.0).validate().is_ok());
    assert!(Material::new(NeoHookean, 1e6, -0.1).validate().is_err());
    assert!(Material::new(StableNeoHookean, 1e6, 0.5).validate().is_err());
    assert!(Material::new(StableNeoHookean, 1e6, 0.7).validate().is_err());
    assert!(Material::new(StableNeoHookean, 1e6, -1.0).validate().is_err());
    assert!(Material::new(StableNeoHookean, 0.0, 0.3).validate().is_err());
    assert!(Material::new(StableNeoHookean, f64::NAN, 0.3).validate().is_err());
}

// ---------------------------------------------------------------- element level

#[test]
fn element_rest_data_and_masses() {
    let rest = [Vec3::zeros(), Vec3::x() * 2.0, Vec3::y(), Vec3::z() * 3.0];
    let el = TetElement::new(&rest);
    assert!((el.rest_volume - 1.0).abs() < 1e-15);
    assert!((el.deformation_gradient(&rest) - Mat3::identity()).amax() < 1e-15);
    assert!((el.corner_mass(1000.0) - 250.0).abs() < 1e-12);
    let f = Mat3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.3, 0.05, 0.0, 1.2);
    let x = deform(&rest, &f, Vec3::new(1.0, 2.0, 3.0));
    assert!((el.deformation_gradient(&x) - f).amax() < 1e-14);
    let flipped = [rest[0], rest[2], rest[1], rest[3]];
    assert!(TetElement::try_new(&flipped).is_none());
    assert!(TetElement::try_new(&[rest[0], rest[1], rest[1], rest[3]]).is_none());

    let (p, t) = crate::mesh::generate::box_tets(Vec3::zeros(), Vec3::new(2.0, 1.0, 0.5), [3, 2, 2]);
    let mesh = crate::mesh::TetMesh::new(p, t).unwrap();
    let els = tet_elements(&mesh).unwrap();
    let masses = lumped_masses(&mesh, &els, 800.0).unwrap();
    let total: f64 = masses.iter().sum();
    assert!((total - 800.0 * 2.0 * 1.0 * 0.5).abs() < 1e-9, "{total}");
    assert!(masses.iter().all(|&m| m > 0.0));
    assert_eq!(els.len(), mesh.tets.len());
    let vol: f64 = els.iter().map(|e| e.rest_volume).sum();
    assert!((vol - 1.0).abs() < 1e-12);
}

#[test]
fn element_zero_force_at_rest_and_under_rigid_motion() {
    let mut rng = Rng::new(31);
    for m in [snh(), nh()] {
        for _ in 0..50 {
            let size = rng.range(0.01, 2.0);
            let rest = random_rest_tet(&mut rng, size);
            let el = TetElement::new(&rest);
            // Force scale: stress E times area V^(2/3).
            let scale = E * el.rest_volume.powf(2.0 / 3.0);
            let g = el.gradient(&m, &rest);
            assert!(g.amax() <= 1e-12 * scale, "{:?}: |g| = {:e} vs {scale:e}", m.model, g.amax());
            assert!(el.energy(&m, &rest).abs() <= 1e-12 * E * el.rest_volume);
            let x = deform(&rest, &rng.rotation(), rng.vec3(5.0));
            let g = el.gradient(&m, &x);
            assert!(g.amax() <= 1e-10 * scale, "{:?}: rigid |g| = {:e} vs {scale:e}", m.model, g.amax());
            // Projected Hessian at rest = exact Hessian (it is PSD there).
            let h = el.hessian(&m, &rest, false);
            let hp = el.hessian(&m, &rest, true);
            assert!((h - hp).amax() <= 1e-10 * h.amax());
        }
    }
}

#[test]
fn element_derivatives_match_finite_differences() {
    let mut rng = Rng::new(37);
    for m in [snh(), nh()] {
        let inverted = m.model == ElasticModel::StableNeoHookean;
        for (it, f) in sample_fs(&mut rng, 6, inverted).into_iter().enumerate() {
            let size = rng.range(0.1, 2.0);
            let rest = random_rest_tet(&mut rng, size);
            let el = TetElement::new(&rest);
            // Deform by F, then perturb the vertices individually (non-affine).
            let mut x = deform(&rest, &f, rng.vec3(1.0));
            for v in x.iter_mut() {
                *v += rng.vec3(0.02 * size);
            }
            let fx = el.deformation_gradient(&x);
            if m.model == ElasticModel::NeoHookean && fx.determinant() <= 0.05 {
                continue;
            }
            let (e0, g, h) = el.energy_gradient_hessian(&m, &x, false);
            assert!((e0 - el.energy(&m, &x)).abs() <= 1e-14 * e0.abs().max(1.0));
            assert!((g - el.gradient(&m, &x)).amax() == 0.0);
            assert_eq!(el.energy_gradient(&m, &x), (e0, g));
            assert!((h - el.hessian(&m, &x, false)).amax() == 0.0);
            let step = 1e-6 * size;
            let x0 = flatten(&x);
            let mut g_fd = Vec12::zeros();
            let mut h_fd = Mat12::zeros();
            for c in 0..12 {
                let mut xp = x0;
                let mut xm = x0;
                xp[c] += step;
                xm[c] -= step;
                let (xp, xm) = (unflatten(&xp), unflatten(&xm));
                g_fd[c] = (el.energy(&m, &xp) - el.energy(&m, &xm)) / (2.0 * step);
                h_fd.set_column(c, &((el.gradient(&m, &xp) - el.gradient(&m, &xm)) / (2.0 * step)));
            }
            let eg = (g_fd - g).amax() / g.amax();
            let eh = rel_err(&h_fd, &h);
            assert!(eg < 1e-6, "{:?} #{it} gradient: {eg:e}, det F = {}", m.model, fx.determinant());
            assert!(eh < 1e-6, "{:?} #{it} Hessian: {eh:e}, det F = {}", m.model, fx.determinant());
            // Translation invariance: the gradient sums to zero per axis, and so do Hessian rows.
            for i in 0..3 {
                let s: f64 = (0..4).map(|a| g[3 * a + i]).sum();
                assert!(s.abs() <= 1e-12 * g.amax());
            }
            assert!(rel_err(&h.transpose(), &h) < 1e-13);
        }
    }
}

#[test]
fn element_exact_hessian_matches_generic_kronecker_form() {
    // Structured exact Hessian vs the generic blockwise (D (x) I) S (D (x) I)^T of dPdF
    // (the ProjectedEigen path without clamping would be the same map; here S is PSD at rest
    // and indefinite elsewhere, so compare through energy_gradient_hessian_with on a PSD state
    // and through the FD test elsewhere).
    let mut rng = Rng::new(41);
    for m in [snh(), nh()] {
        for _ in 0..20 {
            let rest = random_rest_tet(&mut rng, 1.0);
            let el = TetElement::new(&rest);
            let f = rng.near_identity(0.3);
            let x = deform(&rest, &f, Vec3::zeros());
            // B^T S B computed densely as the definition.
            let s = m.dpdf(&f);
            let mut b = nalgebra::SMatrix::<f64, 9, 12>::zeros();
            for c in 0..12 {
                let mut dx = [Vec3::zeros(); 4];
                dx[c / 3][c % 3] = 1.0;
                let df = Mat3::from_columns(&[dx[1] - dx[0], dx[2] - dx[0], dx[3] - dx[0]]) * el.dm_inv;
                b.set_column(c, &vec9(&df));
            }
            let dense = b.transpose() * s * b * el.rest_volume;
            let h = el.hessian(&m, &x, false);
            assert!(rel_err(&h, &dense) < 1e-12, "{:?}: {:e}", m.model, rel_err(&h, &dense));
            let dense_p = b.transpose() * m.dpdf_projected_eigen(&f) * b * el.rest_volume;
            let hp = el.hessian_with(&m, &x, HessianKind::ProjectedEigen);
            assert!(rel_err(&hp, &dense_p) < 1e-12);
        }
    }
}

#[test]
fn element_projected_hessian_psd_and_analytic_matches_generic() {
    let mut rng = Rng::new(43);
    for m in [snh(), nh()] {
        let inverted = m.model == ElasticModel::StableNeoHookean;
        for f in sample_fs(&mut rng, 20, inverted) {
            let size = rng.range(0.05, 3.0);
            let rest = random_rest_tet(&mut rng, size);
            let el = TetElement::new(&rest);
            let x = deform(&rest, &f, rng.vec3(1.0));
            let (e_a, g_a, h_a) = el.energy_gradient_hessian_with(&m, &x, HessianKind::ProjectedAnalytic);
            let (e_g, g_g, h_g) = el.energy_gradient_hessian_with(&m, &x, HessianKind::ProjectedEigen);
            let h_exact = el.hessian(&m, &x, false);
            assert_eq!(e_a, e_g);
            assert_eq!(g_a, g_g);
            let scale = h_exact.amax();
            assert!(min_eig(&h_a) >= -1e-9 * scale, "{:?}: min eig {:e}", m.model, min_eig(&h_a) / scale);
            assert!((h_a - h_g).amax() <= 1e-8 * scale, "{:?}: {:e} at {f}", m.model, (h_a - h_g).amax() / scale);
            assert!(rel_err(&h_a.transpose(), &h_a) < 1e-13);
            // Rigid-body modes stay in the kernel of the projected Hessian (translations exactly).
            let t = Vec12::from_fn(|r, _| if r % 3 == 0 { 1.0 } else { 0.0 });
            assert!((h_a * t).amax() <= 1e-12 * scale);
        }
    }
}
