//! Hyperelastic energy densities Psi(F), their first Piola-Kirchhoff stress P = dPsi/dF and the
//! 9x9 stiffness dvec(P)/dvec(F), exact and projected to positive semi-definite.
//!
//! Both models are functions of the invariants `I_C = tr(F^T F)` and `J = det F` only, so
//! everything is written once in terms of the partial derivatives `Psi_I, Psi_II, Psi_J, Psi_JJ`
//! (`Psi_IJ = 0` for both):
//!
//! ```text
//! P    = 2 Psi_I F + Psi_J cof(F)                          cof(F) = dJ/dF = J F^-T
//! dPdF = 2 Psi_I I_9 + 4 Psi_II f f^T + Psi_JJ g g^T + Psi_J H_J,  f = vec F, g = vec cof F
//! ```
//!
//! with `H_J = d^2 J / dF^2` (3x3 blocks `-eps_jlm [f_m]x` on the columns f_j, f_l of F).
//!
//! ## Analytic eigensystem (after Smith, de Goes & Kim 2019)
//! With the rotation-variant SVD `F = U diag(s) V^T` (det U = det V = 1) the nine eigenvectors of
//! dPdF are `vec(U Q V^T)` for these Q, with closed-form eigenvalues (w = 2 Psi_I, r = Psi_J,
//! {j, k, l} = a permutation of {0, 1, 2}):
//! - twist `(e_j e_k^T - e_k e_j^T) / sqrt 2`: `w + r s_l`;
//! - flip  `(e_j e_k^T + e_k e_j^T) / sqrt 2`: `w - r s_l`;
//! - scaling `diag(e)`, e an eigenvector of the 3x3 block
//!   `A = w I + 4 Psi_II s s^T + Psi_JJ c c^T + r N`, `c = (s1 s2, s0 s2, s0 s1)`,
//!   `N_mn = s_(3-m-n)` off the diagonal, 0 on it.
//!
//! None of these has a denominator, so repeated (or zero, or negative) singular values need no
//! special case: any valid rotation-variant SVD gives the same matrix. The projection clamps the
//! six twist/flip eigenvalues at 0 and replaces A by its PSD part (A itself when a 3x3 LDL^T
//! succeeds, which is the common case; otherwise a 3x3 symmetric eigen-decomposition).
//!
//! ## Stable neo-Hookean constants
//! docs/DESIGN.md Sec. 3:
//! `Psi = mu'/2 (I_C - 3) + lambda'/2 (J - alpha)^2 - mu'/2 log(I_C + 1)` with
//! `mu' = 4 mu / 3`, `lambda' = lambda + 5 mu / 6`, `alpha = 1 + 3 mu' / (4 lambda') = 1 + mu / lambda'`.
//! Checked (and tested): P(I) = (3/4 mu' + lambda' (1 - alpha)) I = 0, and the Hessian at I is
//! `(3/4) mu' (I_9 + T) + (lambda' - 5/8 mu') 1 1^T = mu (I_9 + T) + lambda 1 1^T`, exactly the
//! linear-elastic tensor with Lamé parameters (mu, lambda) (T: the transposition permutation).
//! So these constants are right. The formula as written is *not* zero at rest:
//! `Psi(I) = mu^2 / (2 lambda') - (4/3) mu log 2` (e.g. -0.73 mu at nu = 0.4). We subtract that
//! constant, which changes no derivative, so that `Psi(I) = 0` exactly and the energy of a body
//! at rest is 0 (also better conditioned in line searches). Expanded about J = 1 and I_C = 3:
//!
//! ```text
//! Psi = 2 mu / 3 [ (I_C - 3) - log(1 + (I_C - 3) / 4) ] + lambda' / 2 (J - 1)^2 - mu (J - 1)
//! ```
//!
//! (`I_C - 3` and `J - 1` are computed from `F - I` without cancellation).

use crate::math::{Mat3, Mat9, Vec3};
use nalgebra::SymmetricEigen;

use super::lame::Lame;
use super::svd::{svd3_rv, Svd3};

/// Which hyperelastic energy density.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElasticModel {
    /// Smith, de Goes & Kim 2018, with the Lamé reparametrisation of docs/DESIGN.md Sec. 3;
    /// finite and smooth for inverted elements.
    StableNeoHookean,
    /// `mu/2 (I_C - 3) - mu log J + lambda/2 (log J)^2`: infinite for J <= 0, needs nu >= 0.
    NeoHookean,
}

/// An isotropic hyperelastic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub model: ElasticModel,
    pub lame: Lame,
}

/// Invariant quantities of a deformation gradient.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kinematics {
    pub f: Mat3,
    /// cof F = dJ/dF, columns (f1 x f2, f2 x f0, f0 x f1).
    pub cof: Mat3,
    pub ic: f64,
    /// I_C - 3, without cancellation near F = I.
    pub ic_m3: f64,
    pub j: f64,
    /// J - 1, without cancellation near F = I.
    pub j_m1: f64,
}

impl Kinematics {
    #[inline]
    pub fn new(f: &Mat3) -> Kinematics {
        let f0 = f.column(0).into_owned();
        let f1 = f.column(1).into_owned();
        let f2 = f.column(2).into_owned();
        let cof = Mat3::from_columns(&[f1.cross(&f2), f2.cross(&f0), f0.cross(&f1)]);
        let j = f0.dot(&cof.column(0));
        let ic = f.norm_squared();
        // G = F - I: I_C - 3 = |G|^2 + 2 tr G; J - 1 = tr G + e2(G) + det G (e2: sum of the
        // principal 2x2 minors).
        let g = f - Mat3::identity();
        let tr = g[(0, 0)] + g[(1, 1)] + g[(2, 2)];
        let ic_m3 = g.norm_squared() + 2.0 * tr;
        let e2 = g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)] + g[(0, 0)] * g[(2, 2)] - g[(0, 2)] * g[(2, 0)]
            + g[(1, 1)] * g[(2, 2)]
            - g[(1, 2)] * g[(2, 1)];
        let j_m1 = tr + e2 + g.determinant();
        Kinematics { f: *f, cof, ic, ic_m3, j, j_m1 }
    }
}

/// Psi and its partial derivatives with respect to I_C and J.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Derivs {
    pub psi: f64,
    pub d_i: f64,
    pub d_ii: f64,
    pub d_j: f64,
    pub d_jj: f64,
}

/// The eigen-structure of dPdF in the SVD frame (see the module documentation).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Modal {
    /// The 3x3 scaling block A (or its PSD part).
    pub scale: Mat3,
    /// Flip eigenvalue of pair l (pairs (1,2), (2,0), (0,1) for l = 0, 1, 2).
    pub flip: [f64; 3],
    /// Twist eigenvalue of pair l.
    pub twist: [f64; 3],
}

/// The index pairs (j, k) of the twist/flip modes, l = 3 - j - k.
pub(crate) const PAIRS: [(usize, usize); 3] = [(1, 2), (2, 0), (0, 1)];

impl Modal {
    /// Clamps the twist/flip eigenvalues at 0 and replaces the scaling block by its PSD part.
    pub fn projected(&self) -> Modal {
        Modal {
            scale: project_psd3(&self.scale),
            flip: self.flip.map(|x| x.max(0.0)),
            twist: self.twist.map(|x| x.max(0.0)),
        }
    }
}

/// PSD part of a symmetric 3x3 matrix: itself when positive definite (checked by LDL^T),
/// otherwise from its eigen-decomposition with the negative eigenvalues set to 0.
pub(crate) fn project_psd3(a: &Mat3) -> Mat3 {
    let d0 = a[(0, 0)];
    if d0 > 0.0 {
        let l10 = a[(1, 0)] / d0;
        let l20 = a[(2, 0)] / d0;
        let d1 = a[(1, 1)] - l10 * a[(1, 0)];
        if d1 > 0.0 {
            let l21 = (a[(2, 1)] - l20 * a[(1, 0)]) / d1;
            let d2 = a[(2, 2)] - l20 * a[(2, 0)] - l21 * l21 * d1;
            if d2 > 0.0 {
                return *a;
            }
        }
    }
    let eig = SymmetricEigen::new(*a);
    let mut out = Mat3::zeros();
    for k in 0..3 {
        let l = eig.eigenvalues[k];
        if l > 0.0 {
            let q = eig.eigenvectors.column(k);
            out += q * q.transpose() * l;
        }
    }
    out
}

/// PSD part of a symmetric 9x9 matrix by a generic symmetric eigensolver (the reference).
pub fn project_psd_eigen9(s: &Mat9) -> Mat9 {
    let eig = SymmetricEigen::new(*s);
    let mut out = Mat9::zeros();
    for k in 0..9 {
        let l = eig.eigenvalues[k];
        if l > 0.0 {
            let q = eig.eigenvectors.column(k);
            out += q * q.transpose() * l;
        }
    }
    // Symmetrise the round-off.
    (out + out.transpose()) * 0.5
}

/// A symmetric 9x9 as rows (row-major), the working format of the assembly kernels.
pub(crate) type Sym9 = [[f64; 9]; 9];

/// `sum_pq K_pq d_p d_q^T` for the modal matrix K of `modal` and the vectors
/// `d_(m,n)[3 a + i] = c[(a, n)] * u[(i, m)]` (p = (m, n) indexes the SVD-frame entry E_mn).
///
/// With `c = V` this is dPdF (in vec(F) coordinates); with `c = Dm^-1 V` it is the stiffness with
/// respect to the vertices x1, x2, x3 of a tet (before the rest volume and the x0 rows).
pub(crate) fn modal_sym9(c: &Mat3, u: &Mat3, modal: &Modal) -> Sym9 {
    #[inline(always)]
    fn dvec(c: &Mat3, u: &Mat3, m: usize, n: usize) -> [f64; 9] {
        let mut d = [0.0; 9];
        for a in 0..3 {
            let ca = c[(a, n)];
            for i in 0..3 {
                d[3 * a + i] = ca * u[(i, m)];
            }
        }
        d
    }
    #[inline(always)]
    fn add_outer(h: &mut Sym9, s: f64, x: &[f64; 9], y: &[f64; 9]) {
        for r in 0..9 {
            let sx = s * x[r];
            for q in 0..9 {
                h[r][q] += sx * y[q];
            }
        }
    }
    let mut h = [[0.0; 9]; 9];
    // Scaling block: sum_mn A_mn d_mm d_nn^T.
    let dd = [dvec(c, u, 0, 0), dvec(c, u, 1, 1), dvec(c, u, 2, 2)];
    for m in 0..3 {
        let mut e = [0.0; 9];
        for (n, dn) in dd.iter().enumerate() {
            let a = modal.scale[(m, n)];
            for r in 0..9 {
                e[r] += a * dn[r];
            }
        }
        add_outer(&mut h, 1.0, &dd[m], &e);
    }
    // Twist and flip pairs: eigenvectors (d_jk -+ d_kj) / sqrt 2.
    for (l, &(j, k)) in PAIRS.iter().enumerate() {
        let (lf, lt) = (modal.flip[l], modal.twist[l]);
        if lf == 0.0 && lt == 0.0 {
            continue;
        }
        let djk = dvec(c, u, j, k);
        let dkj = dvec(c, u, k, j);
        let mut p = [0.0; 9];
        let mut q = [0.0; 9];
        for r in 0..9 {
            p[r] = djk[r] + dkj[r];
            q[r] = djk[r] - dkj[r];
        }
        if lf != 0.0 {
            add_outer(&mut h, 0.5 * lf, &p, &p);
        }
        if lt != 0.0 {
            add_outer(&mut h, 0.5 * lt, &q, &q);
        }
    }
    h
}

pub(crate) fn sym9_to_mat9(h: &Sym9) -> Mat9 {
    Mat9::from_fn(|r, c| h[r][c])
}

impl Material {
    /// From Young's modulus (Pa) and Poisson ratio.
    pub fn new(model: ElasticModel, youngs_modulus: f64, poisson_ratio: f64) -> Material {
        Material { model, lame: Lame::from_young_poisson(youngs_modulus, poisson_ratio) }
    }

    /// Checks the parameters: E > 0 finite, -1 < nu < 1/2 (i.e. mu > 0 and lambda > -2 mu / 3,
    /// finite), and for NeoHookean nu >= 0 (lambda >= 0; with lambda < 0 it is unbounded below).
    pub fn validate(&self) -> crate::Result<()> {
        let Lame { mu, lambda } = self.lame;
        if !(mu.is_finite() && lambda.is_finite() && mu > 0.0 && 3.0 * lambda + 2.0 * mu > 0.0) {
            return Err(crate::Error::invalid_argument(format!(
                "material: Lamé parameters mu = {mu}, lambda = {lambda} need mu > 0 and lambda > -2 mu / 3, \
                 i.e. Young's modulus > 0 and -1 < Poisson ratio < 0.5"
            )));
        }
        if self.model == ElasticModel::NeoHookean && lambda < 0.0 {
            return Err(crate::Error::invalid_argument(format!(
                "material: NeoHookean needs Poisson ratio >= 0 (lambda = {lambda} < 0 makes it unbounded below)"
            )));
        }
        Ok(())
    }

    /// Psi and its invariant derivatives. NeoHookean with J <= 0: psi = +inf, derivatives NaN.
    #[inline]
    pub(crate) fn derivs(&self, k: &Kinematics) -> Derivs {
        let Lame { mu, lambda } = self.lame;
        match self.model {
            ElasticModel::StableNeoHookean => {
                let lp = lambda + 5.0 * mu / 6.0;
                let d = k.ic_m3;
                let psi = 2.0 * mu / 3.0 * (d - (0.25 * d).ln_1p()) + 0.5 * lp * k.j_m1 * k.j_m1 - mu * k.j_m1;
                // 2 Psi_I = mu' (1 - 1 / (I_C + 1)) = mu (1 + d / (3 (d + 4))): exactly mu at rest.
                let d_i = 0.5 * mu * (1.0 + d / (3.0 * (d + 4.0)));
                let ic1 = k.ic + 1.0;
                let d_ii = 2.0 * mu / (3.0 * ic1 * ic1);
                // lambda' (J - alpha) = lambda' (J - 1) - mu.
                let d_j = lp * k.j_m1 - mu;
                Derivs { psi, d_i, d_ii, d_j, d_jj: lp }
            }
            ElasticModel::NeoHookean => {
                if k.j.is_nan() || k.j <= 0.0 {
                    return Derivs { psi: f64::INFINITY, d_i: f64::NAN, d_ii: f64::NAN, d_j: f64::NAN, d_jj: f64::NAN };
                }
                let log_j = k.j_m1.ln_1p();
                let psi = 0.5 * mu * k.ic_m3 - mu * log_j + 0.5 * lambda * log_j * log_j;
                let inv_j = 1.0 / k.j;
                Derivs {
                    psi,
                    d_i: 0.5 * mu,
                    d_ii: 0.0,
                    d_j: (lambda * log_j - mu) * inv_j,
                    d_jj: (mu + lambda * (1.0 - log_j)) * inv_j * inv_j,
                }
            }
        }
    }

    /// Energy per unit rest volume (J/m^3); 0 at F = I for both models.
    /// NeoHookean: f64::INFINITY when det F <= 0.
    pub fn energy_density(&self, f: &Mat3) -> f64 {
        self.derivs(&Kinematics::new(f)).psi
    }

    #[inline]
    pub(crate) fn pk1_from(k: &Kinematics, d: &Derivs) -> Mat3 {
        k.f * (2.0 * d.d_i) + k.cof * d.d_j
    }

    /// First Piola-Kirchhoff stress dPsi/dF (Pa). NeoHookean with det F <= 0: NaN.
    pub fn pk1(&self, f: &Mat3) -> Mat3 {
        let k = Kinematics::new(f);
        Self::pk1_from(&k, &self.derivs(&k))
    }

    /// The exact 9x9 dvec(P)/dvec(F) from the invariant form.
    pub(crate) fn dpdf_from(k: &Kinematics, d: &Derivs) -> Mat9 {
        let fv = k.f.as_slice();
        let gv = k.cof.as_slice();
        let w = 2.0 * d.d_i;
        let c_ff = 4.0 * d.d_ii;
        let mut s = Mat9::from_fn(|r, c| c_ff * fv[r] * fv[c] + d.d_jj * gv[r] * gv[c]);
        for r in 0..9 {
            s[(r, r)] += w;
        }
        // Psi_J H_J: block (j, l) = -eps_jlm [f_m]x.
        for (j, l, m, sign) in
            [(0, 1, 2, -1.0), (1, 2, 0, -1.0), (2, 0, 1, -1.0), (1, 0, 2, 1.0), (2, 1, 0, 1.0), (0, 2, 1, 1.0)]
        {
            let fm: Vec3 = k.f.column(m).into_owned();
            let blk = crate::math::skew(&fm) * (sign * d.d_j);
            for a in 0..3 {
                for b in 0..3 {
                    s[(3 * j + a, 3 * l + b)] += blk[(a, b)];
                }
            }
        }
        s
    }

    /// d vec(P) / d vec(F), 9x9 (column-major vec), exact. NeoHookean with det F <= 0: NaN.
    pub fn dpdf(&self, f: &Mat3) -> Mat9 {
        let k = Kinematics::new(f);
        Self::dpdf_from(&k, &self.derivs(&k))
    }

    /// The analytic eigen-structure of dPdF in the frame of `svd` (of k.f).
    #[inline]
    pub(crate) fn modal_from(d: &Derivs, svd: &Svd3) -> Modal {
        let s = svd.sigma;
        let w = 2.0 * d.d_i;
        let r = d.d_j;
        let c = Vec3::new(s[1] * s[2], s[0] * s[2], s[0] * s[1]);
        let c_ss = 4.0 * d.d_ii;
        let mut scale = Mat3::from_fn(|m, n| c_ss * s[m] * s[n] + d.d_jj * c[m] * c[n]);
        for m in 0..3 {
            scale[(m, m)] += w;
            for n in 0..3 {
                if n != m {
                    scale[(m, n)] += r * s[3 - m - n];
                }
            }
        }
        let mut flip = [0.0; 3];
        let mut twist = [0.0; 3];
        for l in 0..3 {
            flip[l] = w - r * s[l];
            twist[l] = w + r * s[l];
        }
        Modal { scale, flip, twist }
    }

    /// The same as [`Material::dpdf`], projected to positive semi-definite with the analytic
    /// eigensystem (module documentation). NeoHookean with det F <= 0: NaN.
    pub fn dpdf_projected(&self, f: &Mat3) -> Mat9 {
        let k = Kinematics::new(f);
        let d = self.derivs(&k);
        let svd = svd3_rv(f);
        let modal = Self::modal_from(&d, &svd).projected();
        sym9_to_mat9(&modal_sym9(&svd.v, &svd.u, &modal))
    }

    /// The reference projection: [`Material::dpdf`] through a generic 9x9 symmetric
    /// eigensolver with negative eigenvalues set to 0.
    pub fn dpdf_projected_eigen(&self, f: &Mat3) -> Mat9 {
        project_psd_eigen9(&self.dpdf(f))
    }

    /// The nine analytic eigenvalues of dPdF: [scaling (3, ascending), flip (3), twist (3)].
    pub fn dpdf_eigenvalues(&self, f: &Mat3) -> [f64; 9] {
        let k = Kinematics::new(f);
        let modal = Self::modal_from(&self.derivs(&k), &svd3_rv(f));
        let se = SymmetricEigen::new(modal.scale).eigenvalues;
        let mut sc = [se[0], se[1], se[2]];
        sc.sort_by(|a, b| a.total_cmp(b));
        let mut out = [0.0; 9];
        out[..3].copy_from_slice(&sc);
        out[3..6].copy_from_slice(&modal.flip);
        out[6..].copy_from_slice(&modal.twist);
        out
    }
}
