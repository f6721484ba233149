//! One linear tetrahedron: rest data, energy, gradient and (projected) Hessian.
//!
//! With `F = Ds Dm^-1` and `D = Dm^-1` (rows d_a, a = 1..3 for the vertices x1..x3),
//! `dF/dx_a = I_3 (x) d_a^T` and x0 carries minus the sum of the others. So
//! - the gradient of vertex a is column a of `V P D^T` (vertex 0: minus their sum);
//! - the Hessian block (a, b) is `V sum_jl D_aj D_bl S_(j,l)` for the 3x3 blocks S_(j,l) of
//!   dPdF. This is never formed as a dense `B^T S B`:
//!   * exact: from the invariant form, `w (D D^T) (x) I_3 + 4 Psi_II phi phi^T + Psi_JJ gam gam^T
//!     - Psi_J [F (d_a x d_b)]x` with `phi = vec(F D^T)`, `gam = vec(cof F D^T)` (~300 flops);
//!   * projected (analytic): the modal sum of `material.rs` with the mode vectors mapped through
//!     `D`: `d_(m,n) = (D v_n) (x) u_m`, i.e. `c = D V` (nine rank-1/rank-3 updates of a 9x9);
//!   * projected (generic eigensolver, the reference): `(D (x) I_3) S+ (D (x) I_3)^T` blockwise.
//!
//!   The 9x9 over x1..x3 is then bordered with the x0 rows and columns (minus the block sums).

use crate::math::{Mat12, Mat3, Mat9, Vec12, Vec3};

use super::material::{modal_sym9, project_psd_eigen9, Kinematics, Material, Sym9};
use super::svd::svd3_rv;

/// Which Hessian [`TetElement::energy_gradient_hessian_with`] computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HessianKind {
    /// The exact d^2E/dx^2 (may be indefinite).
    Exact,
    /// PSD-projected with the analytic eigensystem (the fast path).
    ProjectedAnalytic,
    /// PSD-projected with a generic 9x9 symmetric eigensolver (reference, slower).
    ProjectedEigen,
}

/// Precomputed rest data of one linear tet.
#[derive(Clone, Copy, Debug)]
pub struct TetElement {
    pub rest_volume: f64,
    pub dm_inv: Mat3,
}

#[inline]
fn ds_of(x: &[Vec3; 4]) -> Mat3 {
    Mat3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]])
}

impl TetElement {
    /// Rest corners x0..x3, positively oriented (det[x1-x0, x2-x0, x3-x0] > 0).
    ///
    /// Panics on a non-positive or non-finite rest volume ([`crate::mesh::TetMesh`] rejects
    /// degenerate tets and reorients negative ones before this is called); see
    /// [`TetElement::try_new`] for the non-panicking form.
    pub fn new(rest: &[Vec3; 4]) -> TetElement {
        match Self::try_new(rest) {
            Some(e) => e,
            None => panic!("TetElement::new: rest tet {rest:?} is degenerate or negatively oriented"),
        }
    }

    /// As [`TetElement::new`]; `None` when det Dm <= 0 or not finite.
    pub fn try_new(rest: &[Vec3; 4]) -> Option<TetElement> {
        let dm = ds_of(rest);
        let det = dm.determinant();
        if !(det > 0.0 && det.is_finite()) {
            return None;
        }
        let dm_inv = dm.try_inverse()?;
        Some(TetElement { rest_volume: det / 6.0, dm_inv })
    }

    /// Lumped mass of each corner: density * rest_volume / 4 (kg).
    pub fn corner_mass(&self, density: f64) -> f64 {
        0.25 * density * self.rest_volume
    }

    /// F = Ds Dm^-1, Ds = [x1-x0, x2-x0, x3-x0].
    #[inline]
    pub fn deformation_gradient(&self, x: &[Vec3; 4]) -> Mat3 {
        ds_of(x) * self.dm_inv
    }

    /// V * Psi(F) (J).
    pub fn energy(&self, m: &Material, x: &[Vec3; 4]) -> f64 {
        self.rest_volume * m.energy_density(&self.deformation_gradient(x))
    }

    /// Spreads a 3x3 "per-vertex" matrix G (columns: vertices 1..3) to the 12-vector, vertex 0
    /// getting minus the sum.
    #[inline]
    fn spread(g: &Mat3) -> Vec12 {
        let mut out = Vec12::zeros();
        for i in 0..3 {
            let (a, b, c) = (g[(i, 0)], g[(i, 1)], g[(i, 2)]);
            out[i] = -(a + b + c);
            out[3 + i] = a;
            out[6 + i] = b;
            out[9 + i] = c;
        }
        out
    }

    /// dE/dx, 12-vector ordered x0 y0 z0 x1 ... (N). NeoHookean with det F <= 0: NaN.
    pub fn gradient(&self, m: &Material, x: &[Vec3; 4]) -> Vec12 {
        let k = Kinematics::new(&self.deformation_gradient(x));
        let d = m.derivs(&k);
        let p = Material::pk1_from(&k, &d);
        Self::spread(&(p * self.dm_inv.transpose() * self.rest_volume))
    }

    /// Energy and gradient together (line searches, residual norms), F and its invariants once.
    pub fn energy_gradient(&self, m: &Material, x: &[Vec3; 4]) -> (f64, Vec12) {
        let k = Kinematics::new(&self.deformation_gradient(x));
        let d = m.derivs(&k);
        let p = Material::pk1_from(&k, &d);
        (self.rest_volume * d.psi, Self::spread(&(p * self.dm_inv.transpose() * self.rest_volume)))
    }

    /// d^2E/dx^2, 12x12; `projected` = true gives the PSD-projected Hessian (V B^T S+ B) from
    /// the analytic eigensystem. NeoHookean with det F <= 0: NaN.
    pub fn hessian(&self, m: &Material, x: &[Vec3; 4], projected: bool) -> Mat12 {
        let kind = if projected { HessianKind::ProjectedAnalytic } else { HessianKind::Exact };
        self.hessian_with(m, x, kind)
    }

    /// d^2E/dx^2 of the given kind.
    pub fn hessian_with(&self, m: &Material, x: &[Vec3; 4], kind: HessianKind) -> Mat12 {
        let k = Kinematics::new(&self.deformation_gradient(x));
        let d = m.derivs(&k);
        self.hessian_from(&k, &d, kind)
    }

    /// All three at once (the hot path of assembly): (V Psi, dE/dx, d^2E/dx^2).
    pub fn energy_gradient_hessian(&self, m: &Material, x: &[Vec3; 4], projected: bool) -> (f64, Vec12, Mat12) {
        let kind = if projected { HessianKind::ProjectedAnalytic } else { HessianKind::Exact };
        self.energy_gradient_hessian_with(m, x, kind)
    }

    /// As [`TetElement::energy_gradient_hessian`] with an explicit Hessian kind.
    pub fn energy_gradient_hessian_with(&self, m: &Material, x: &[Vec3; 4], kind: HessianKind) -> (f64, Vec12, Mat12) {
        let k = Kinematics::new(&self.deformation_gradient(x));
        let d = m.derivs(&k);
        let p = Material::pk1_from(&k, &d);
        let g = Self::spread(&(p * self.dm_inv.transpose() * self.rest_volume));
        (self.rest_volume * d.psi, g, self.hessian_from(&k, &d, kind))
    }

    fn hessian_from(&self, k: &Kinematics, d: &super::material::Derivs, kind: HessianKind) -> Mat12 {
        let h9 = match kind {
            HessianKind::Exact => self.exact_sym9(k, d),
            HessianKind::ProjectedAnalytic => {
                let svd = svd3_rv(&k.f);
                let modal = Material::modal_from(d, &svd).projected();
                modal_sym9(&(self.dm_inv * svd.v), &svd.u, &modal)
            }
            HessianKind::ProjectedEigen => {
                let s = project_psd_eigen9(&Material::dpdf_from(k, d));
                self.kron_sym9(&s)
            }
        };
        border(&h9, self.rest_volume)
    }

    /// The exact stiffness over x1..x3 (unscaled by V) from the invariant form.
    fn exact_sym9(&self, k: &Kinematics, d: &super::material::Derivs) -> Sym9 {
        let dmt = self.dm_inv.transpose();
        let ddt = self.dm_inv * dmt;
        let phi = k.f * dmt;
        let gam = k.cof * dmt;
        let phi = phi.as_slice();
        let gam = gam.as_slice();
        let w = 2.0 * d.d_i;
        let cff = 4.0 * d.d_ii;
        let cgg = d.d_jj;
        let mut h = [[0.0; 9]; 9];
        for r in 0..9 {
            let (a, b) = (cff * phi[r], cgg * gam[r]);
            for c in 0..9 {
                h[r][c] = a * phi[c] + b * gam[c];
            }
        }
        let rows = [self.dm_inv.row(0).transpose(), self.dm_inv.row(1).transpose(), self.dm_inv.row(2).transpose()];
        for a in 0..3 {
            for b in 0..3 {
                let iso = w * ddt[(a, b)];
                for i in 0..3 {
                    h[3 * a + i][3 * b + i] += iso;
                }
                if a < b {
                    // -Psi_J [F (d_a x d_b)]x at (a, b), its transpose (= the negative) at (b, a).
                    let t = k.f * rows[a].cross(&rows[b]) * (-d.d_j);
                    let (x, y, z) = (t.x, t.y, t.z);
                    let skew = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
                    for i in 0..3 {
                        for j in 0..3 {
                            h[3 * a + i][3 * b + j] += skew[i][j];
                            h[3 * b + i][3 * a + j] -= skew[i][j];
                        }
                    }
                }
            }
        }
        h
    }

    /// `(D (x) I_3) S (D (x) I_3)^T` for a 9x9 S in vec(F) coordinates (unscaled by V).
    fn kron_sym9(&self, s: &Mat9) -> Sym9 {
        let dm = &self.dm_inv;
        // t[3a+i][c] = sum_j D_aj S[3j+i][c]
        let mut t = [[0.0; 9]; 9];
        for a in 0..3 {
            for i in 0..3 {
                for c in 0..9 {
                    t[3 * a + i][c] = dm[(a, 0)] * s[(i, c)] + dm[(a, 1)] * s[(3 + i, c)] + dm[(a, 2)] * s[(6 + i, c)];
                }
            }
        }
        let mut h = [[0.0; 9]; 9];
        for r in 0..9 {
            for b in 0..3 {
                for k in 0..3 {
                    h[r][3 * b + k] = t[r][k] * dm[(b, 0)] + t[r][3 + k] * dm[(b, 1)] + t[r][6 + k] * dm[(b, 2)];
                }
            }
        }
        h
    }
}

/// The 12x12 from the 9x9 over x1..x3, scaled by `vol`: vertex 0 rows/columns are minus the sums.
#[inline]
fn border(h: &Sym9, vol: f64) -> Mat12 {
    let mut out = [0.0f64; 144];
    // Column-major: out[12 c + r].
    let mut col0 = [[0.0; 3]; 9]; // col0[c][i] = -sum_a h[3a+i][c]
    for c in 0..9 {
        for i in 0..3 {
            col0[c][i] = -(h[i][c] + h[3 + i][c] + h[6 + i][c]);
        }
    }
    for c in 0..9 {
        for r in 0..9 {
            out[12 * (3 + c) + 3 + r] = vol * h[r][c];
        }
        for i in 0..3 {
            let v = vol * col0[c][i];
            out[12 * (3 + c) + i] = v; // row i, column 3 + c
            out[12 * i + 3 + c] = v; // symmetric: row 3 + c, column i
        }
    }
    for i in 0..3 {
        for k in 0..3 {
            // H00 = sum_ab H_ab = -sum_b col0 of column (3b + k), row i
            let v = -(col0[k][i] + col0[3 + k][i] + col0[6 + k][i]);
            out[12 * k + i] = vol * v;
        }
    }
    Mat12::from_column_slice(&out)
}
