//! A rigid body's rotational term of the incremental potential (docs/DESIGN.md Sec. 6).
//!
//! Its mass points `m_i` at `c + R p_i` give the inertia `sum m_i / (2 h^2) |x_i - xhat_i|^2`
//! with `xhat_i = chat + Rhat p_i`; the centre's part is the node term `m / (2 h^2) |c - chat|^2`
//! (as for any node), the rotation's is `1/(2 h^2) tr((R - Rhat) J (R - Rhat)^T)`, with
//! `J = sum m_i p_i p_i^T = tr(I)/2 - I` the body's second moment: up to a constant,
//! `-tr(R J Rhat^T) / h^2`. The predicted rotation is `Rhat = exp(h [w]x) R0`, `w` the
//! angular velocity after the gyroscopic update (`Rigid::gyroscopic_update`); with no
//! torque the minimiser is `R = Rhat`. Per-vertex external forces `f_i` (fixed in world
//! axes, applied at the body's points) add `-sum f_i . R p_i = -tr(R S)`, `S = sum p_i f_i^T`;
//! forwarded friction adds a torque `-tau . theta`. Over the rotation vector theta,
//! `R = exp([theta]x) R0`:
//!
//! `E(theta) = -tr(exp([theta]x) K) - tau . theta`, `K = R0 J Rhat^T / h^2 + R0 S`.
//!
//! With Rodrigues `exp([t]x) = I + a(s) [t]x + b(s) [t]x^2`, `s = |t|^2`,
//! `tr([t]x K) = t . kappa` and `tr([t]x^2 K) = t^T (sym K - tr K) t`, so E is a smooth
//! function of theta whose exact gradient and Hessian come from forward differentiation
//! (`energy/dual2.rs`).

use crate::energy::dual2::Dual2;
use crate::math::{Mat3, Vec3};
use nalgebra::SVector;

use super::dofs::RigidNodes;

/// The rotational term of one rigid body over one substep.
#[derive(Clone, Copy, Debug)]
pub struct RigidTerm {
    pub nodes: RigidNodes,
    /// Rotation at the start of the substep.
    pub r0: Mat3,
    /// `K` of `E = -tr(exp([theta]x) K) - tau . theta` (J).
    pub k: Mat3,
    /// Generalised torque (N m) acting linearly: forwarded friction.
    pub torque: Vec3,
    /// The smallest eigenvalue the projected Hessian keeps (J): a fraction of `J / h^2`'s,
    /// so the Newton matrix stays definite where the term is not convex.
    pub floor: f64,
}

/// `a(s) = sin t / t` and `b(s) = (1 - cos t) / t^2` of `s = t^2`, each with its first and
/// second derivatives in s; series below s = 1e-2 (the closed forms cancel there; the
/// first omitted term is below 1e-12 relative).
fn rodrigues_coefficients(s: f64) -> ([f64; 3], [f64; 3]) {
    if s < 1e-2 {
        let a = 1.0 - s / 6.0 + s * s / 120.0 - s * s * s / 5040.0 + s.powi(4) / 362_880.0;
        let a1 = -1.0 / 6.0 + s / 60.0 - s * s / 1680.0 + s * s * s / 90_720.0;
        let a2 = 1.0 / 60.0 - s / 840.0 + s * s / 30_240.0 - s * s * s / 2_217_600.0;
        let b = 0.5 - s / 24.0 + s * s / 720.0 - s * s * s / 40_320.0 + s.powi(4) / 3_628_800.0;
        let b1 = -1.0 / 24.0 + s / 360.0 - s * s / 13_440.0 + s * s * s / 907_200.0;
        let b2 = 1.0 / 360.0 - s / 6720.0 + s * s / 302_400.0 - s * s * s / 26_611_200.0;
        return ([a, a1, a2], [b, b1, b2]);
    }
    let t = s.sqrt();
    let a = t.sin() / t;
    let b = (1.0 - t.cos()) / s;
    let a1 = (t.cos() - a) / (2.0 * s);
    let a2 = (-0.5 * a - 3.0 * a1) / (2.0 * s);
    let b1 = (0.5 * a - b) / s;
    let b2 = (0.5 * a1 - 2.0 * b1) / s;
    ([a, a1, a2], [b, b1, b2])
}

impl RigidTerm {
    /// `kappa` with `tr([t]x K) = t . kappa`, and `Q = sym K - tr K` with
    /// `tr([t]x^2 K) = t^T Q t`.
    fn parts(&self) -> (Vec3, Mat3) {
        let k = &self.k;
        let kappa = Vec3::new(k[(1, 2)] - k[(2, 1)], k[(2, 0)] - k[(0, 2)], k[(0, 1)] - k[(1, 0)]);
        let q = (k + k.transpose()) * 0.5 - Mat3::identity() * k.trace();
        (kappa, q)
    }

    /// The energy (J) at rotation vector `theta` (the constant `-tr K` left out).
    pub fn energy(&self, theta: &Vec3) -> f64 {
        let (kappa, q) = self.parts();
        let ([a, ..], [b, ..]) = rodrigues_coefficients(theta.norm_squared());
        -(a * theta.dot(&kappa) + b * theta.dot(&(q * theta))) - self.torque.dot(theta)
    }

    /// Energy, gradient and Hessian (PSD-projected with the floor when `projected`).
    pub fn energy_gradient_hessian(&self, theta: &Vec3, projected: bool) -> (f64, Vec3, Mat3) {
        let (kappa, q) = self.parts();
        let t: [Dual2<3>; 3] = std::array::from_fn(|k| Dual2::input(theta[k], k));
        let cst = |v: f64| Dual2::<3> { v, g: SVector::zeros(), h: nalgebra::SMatrix::zeros() };
        let s = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
        let ([a, a1, a2], [b, b1, b2]) = rodrigues_coefficients(s.v);
        let (a, b) = (s.chain(a, a1, a2), s.chain(b, b1, b2));
        let mut lin = cst(0.0);
        let mut quad = cst(0.0);
        for i in 0..3 {
            lin = lin + t[i] * cst(kappa[i]);
            for j in 0..3 {
                quad = quad + t[i] * t[j] * cst(q[(i, j)]);
            }
        }
        let tau = t[0] * cst(self.torque.x) + t[1] * cst(self.torque.y) + t[2] * cst(self.torque.z);
        let e = -(a * lin + b * quad) - tau;
        let g = Vec3::new(e.g[0], e.g[1], e.g[2]);
        let h = Mat3::from_fn(|i, j| 0.5 * (e.h[(i, j)] + e.h[(j, i)]));
        let h = if projected { project_with_floor(&h, self.floor) } else { h };
        (e.v, g, h)
    }
}

/// The symmetric 3x3 `h` with its eigenvalues raised to at least `floor`.
fn project_with_floor(h: &Mat3, floor: f64) -> Mat3 {
    let eig = h.symmetric_eigen();
    if eig.eigenvalues.iter().all(|&l| l >= floor) {
        return *h;
    }
    let d = Mat3::from_diagonal(&eig.eigenvalues.map(|l| l.max(floor)));
    eig.eigenvectors * d * eig.eigenvectors.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::rigid::rotation_of;

    fn term() -> RigidTerm {
        let j = Mat3::new(0.7, 0.1, -0.05, 0.1, 0.4, 0.02, -0.05, 0.02, 0.2);
        let r0 = rotation_of(&Vec3::new(0.3, -0.2, 0.5));
        let rhat = rotation_of(&Vec3::new(0.05, 0.02, -0.04)) * r0;
        let s = Mat3::new(0.01, 0.2, 0.0, -0.1, 0.03, 0.05, 0.0, 0.1, -0.02);
        let h = 0.01;
        RigidTerm {
            nodes: RigidNodes { slot: 0, center: 0, rotation: 1 },
            r0,
            k: r0 * j * rhat.transpose() / (h * h) + r0 * s,
            torque: Vec3::new(0.3, -0.1, 0.2),
            floor: 0.0,
        }
    }

    /// The energy is `-tr(exp([t]x) K) - tau . t` (checked against the rotation matrix, at
    /// small and large angles, both sides of the series switch), and the gradient and
    /// Hessian match central differences of it.
    #[test]
    fn energy_is_the_trace_form_and_derivatives_match_finite_differences() {
        let rt = term();
        for theta in [Vec3::new(1e-3, -2e-3, 5e-4), Vec3::new(0.04, 0.05, -0.06), Vec3::new(0.9, -1.3, 0.4)] {
            let exact = -(rotation_of(&theta) * rt.k).trace() + rt.k.trace() - rt.torque.dot(&theta);
            let e = rt.energy(&theta);
            assert!((e - exact).abs() < 1e-11 * rt.k.norm(), "{e} vs {exact}");
            let (e2, g, h) = rt.energy_gradient_hessian(&theta, false);
            assert!((e2 - e).abs() < 1e-11 * rt.k.norm());
            let eps = 1e-6;
            for k in 0..3 {
                let mut d = Vec3::zeros();
                d[k] = eps;
                let fd = (rt.energy(&(theta + d)) - rt.energy(&(theta - d))) / (2.0 * eps);
                assert!((fd - g[k]).abs() < 1e-6 * rt.k.norm(), "g[{k}] {} vs fd {fd}", g[k]);
                let (_, gp, _) = rt.energy_gradient_hessian(&(theta + d), false);
                let (_, gm, _) = rt.energy_gradient_hessian(&(theta - d), false);
                let col = (gp - gm) / (2.0 * eps);
                assert!((col - h.column(k)).norm() < 1e-6 * rt.k.norm(), "H col {k}");
            }
        }
    }

    /// With no torque and no force, the minimiser is R = Rhat: theta = log(Rhat R0^T).
    #[test]
    fn free_rotation_minimiser_is_the_prediction() {
        let mut rt = term();
        let j = Mat3::from_diagonal(&Vec3::new(0.5, 0.3, 0.2));
        let step = Vec3::new(0.02, -0.03, 0.05);
        rt.k = rt.r0 * j * (rotation_of(&step) * rt.r0).transpose() / 1e-4;
        rt.torque = Vec3::zeros();
        let (_, g, h) = rt.energy_gradient_hessian(&step, false);
        assert!(g.norm() < 1e-9 * rt.k.norm(), "gradient {g} at the prediction");
        assert!(h.symmetric_eigen().eigenvalues.min() > 0.0, "a minimum");
    }
}
