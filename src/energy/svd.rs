//! Rotation-variant SVD of a 3x3 matrix: `F = U diag(sigma) V^T` with `det U = det V = +1`,
//! `sigma_0 >= sigma_1 >= |sigma_2|` and the sign of `det F` carried by `sigma_2`.
//!
//! Method: one-sided (Hestenes) Jacobi. Plane rotations `V` are applied to the columns of
//! `B = F V` until they are mutually orthogonal to working precision (|b_p . b_q| <= eps |b_p| |b_q|);
//! then `u_0 = b_0 / |b_0|`, `u_1` is `b_1` orthogonalised against `u_0` and normalised,
//! `u_2 = u_0 x u_1`, and `sigma_2 = u_2 . b_2` (signed). Working on `F` itself (not on `F^T F`)
//! keeps small singular values accurate to working precision relative to `|F|`.

use crate::math::{Mat3, Vec3};

/// `F = u * diag(sigma) * v^T`, u and v proper rotations.
#[derive(Clone, Copy, Debug)]
pub struct Svd3 {
    pub u: Mat3,
    pub sigma: Vec3,
    pub v: Mat3,
}

const MAX_SWEEPS: usize = 16;

/// Rotates columns p, q of `b` and `v` by the same plane rotation so that b_p . b_q = 0.
/// Returns false when they are already orthogonal to working precision.
#[inline(always)]
fn jacobi_pair(b: &mut [Vec3; 3], v: &mut [Vec3; 3], p: usize, q: usize) -> bool {
    let alpha = b[p].norm_squared();
    let beta = b[q].norm_squared();
    let gamma = b[p].dot(&b[q]);
    // |gamma| <= eps sqrt(alpha beta), squared (no sqrt; fine below |F| ~ 1e75).
    if gamma * gamma <= (f64::EPSILON * f64::EPSILON) * (alpha * beta) || gamma == 0.0 {
        return false;
    }
    let diff = beta - alpha;
    let (c, s) = if diff.abs() > 1e8 * gamma.abs() {
        // Small rotation (the common case after the first sweeps): t = gamma / diff to relative
        // accuracy 1e-17, c = 1 - t^2 / 2 exactly in double (|t| < 1e-8); one division, no sqrt.
        let t = gamma / diff;
        let c = 1.0 - 0.5 * t * t;
        (c, c * t)
    } else {
        let zeta = diff / (2.0 * gamma);
        // The smaller root of t^2 + 2 zeta t - 1 = 0 (|t| <= 1: rotation angle <= pi/4).
        let sign = if zeta >= 0.0 { 1.0 } else { -1.0 };
        let t = sign / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
        let c = 1.0 / (1.0 + t * t).sqrt();
        (c, c * t)
    };
    let (bp, bq) = (b[p], b[q]);
    b[p] = bp * c - bq * s;
    b[q] = bp * s + bq * c;
    let (vp, vq) = (v[p], v[q]);
    v[p] = vp * c - vq * s;
    v[q] = vp * s + vq * c;
    true
}

/// Swaps columns i, j of both b and v, negating the new column j so that det V stays +1
/// (and B = F V still holds).
#[inline(always)]
fn swap_cols(b: &mut [Vec3; 3], v: &mut [Vec3; 3], i: usize, j: usize) {
    b.swap(i, j);
    v.swap(i, j);
    b[j] = -b[j];
    v[j] = -v[j];
}

/// Rotation-variant SVD (see the module documentation).
pub fn svd3_rv(f: &Mat3) -> Svd3 {
    svd3_impl(f).0
}

/// The SVD and the number of Jacobi sweeps it took.
fn svd3_impl(f: &Mat3) -> (Svd3, usize) {
    let mut sweeps = 0;
    let mut b = [f.column(0).into_owned(), f.column(1).into_owned(), f.column(2).into_owned()];
    let mut v = [Vec3::x(), Vec3::y(), Vec3::z()];
    for _ in 0..MAX_SWEEPS {
        let r01 = jacobi_pair(&mut b, &mut v, 0, 1);
        let r02 = jacobi_pair(&mut b, &mut v, 0, 2);
        let r12 = jacobi_pair(&mut b, &mut v, 1, 2);
        sweeps += 1;
        if !(r01 || r02 || r12) {
            break;
        }
    }
    // Sort by column norm, descending.
    let mut n = [b[0].norm_squared(), b[1].norm_squared(), b[2].norm_squared()];
    if n[0] < n[1] {
        swap_cols(&mut b, &mut v, 0, 1);
        n.swap(0, 1);
    }
    if n[0] < n[2] {
        swap_cols(&mut b, &mut v, 0, 2);
        n.swap(0, 2);
    }
    if n[1] < n[2] {
        swap_cols(&mut b, &mut v, 1, 2);
        n.swap(1, 2);
    }
    let s0 = n[0].sqrt();
    let u0 = if s0 > 0.0 { b[0] / s0 } else { Vec3::x() };
    let w = b[1] - u0 * u0.dot(&b[1]);
    let wn = w.norm();
    let u1 = if wn > 0.0 { w / wn } else { crate::math::perpendicular(&u0) };
    let u2 = u0.cross(&u1);
    let sigma = Vec3::new(s0, u1.dot(&b[1]), u2.dot(&b[2]));
    let svd = Svd3 { u: Mat3::from_columns(&[u0, u1, u2]), sigma, v: Mat3::from_columns(&v) };
    (svd, sweeps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::test_util::Rng;

    fn check(f: &Mat3) {
        let s = svd3_rv(f);
        let rec = s.u * Mat3::from_diagonal(&s.sigma) * s.v.transpose();
        let scale = f.norm().max(1e-300);
        assert!((rec - f).norm() <= 1e-14 * scale, "reconstruction {:e} for {f}", (rec - f).norm());
        assert!((s.u.transpose() * s.u - Mat3::identity()).norm() < 1e-14, "U not orthonormal");
        assert!((s.v.transpose() * s.v - Mat3::identity()).norm() < 1e-14, "V not orthonormal");
        assert!((s.u.determinant() - 1.0).abs() < 1e-13 && (s.v.determinant() - 1.0).abs() < 1e-13);
        let tol = 1e-14 * scale;
        assert!(s.sigma[0] >= s.sigma[1] - tol && s.sigma[1] >= s.sigma[2].abs() - tol, "{:?}", s.sigma);
        if f.determinant().abs() > 1e-12 * scale.powi(3) {
            assert_eq!(s.sigma[2] < 0.0, f.determinant() < 0.0);
        }
    }

    #[test]
    fn sweep_counts_are_small() {
        // Quadratic convergence: 3-5 sweeps (the last one only confirms) for any F.
        let mut rng = Rng::new(9);
        for _ in 0..10000 {
            let f = if rng.uniform() < 0.5 { rng.near_identity(0.1) } else { rng.mat3(1.0) };
            let n = svd3_impl(&f).1;
            assert!(n <= 7, "{n} sweeps for {f}");
        }
    }

    #[test]
    fn random_and_special_matrices() {
        let mut rng = Rng::new(7);
        for _ in 0..2000 {
            check(&rng.mat3(2.0));
            let r = rng.rotation();
            check(&(r * Mat3::from_diagonal(&Vec3::new(1.3, 1.3, -0.2)) * rng.rotation()));
            check(&(r * Mat3::from_diagonal(&Vec3::new(0.9, 0.9, 0.9)) * rng.rotation()));
            check(&(r * Mat3::from_diagonal(&Vec3::new(2.0, 1e-9, 1e-9)) * rng.rotation()));
        }
        check(&Mat3::zeros());
        check(&Mat3::identity());
        check(&-Mat3::identity());
        check(&Mat3::from_diagonal(&Vec3::new(1.0, -1.0, 1.0)));
        check(&Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        check(&Mat3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0));
        check(&Mat3::new(1e100, 0.0, 0.0, 0.0, 1e-100, 0.0, 0.0, 0.0, 1.0));
    }
}
