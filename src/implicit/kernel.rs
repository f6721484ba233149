//! Compactly supported MLS weight kernels (docs/DESIGN.md Sec. 4.1).
//!
//! Every kernel is a function of the squared distance `x = r^2` between a query point q and a
//! sample s, zero for `r >= R`. Besides the weight `w` we return the two scalars that give its
//! derivatives with respect to q, with `d = q - s`:
//!
//! ```text
//! grad_q w = a d,        hess_q w = a I + b d d^T
//! ```
//!
//! so that `a = 2 f'(x)` and `b = 4 f''(x)` for `w = f(x)`.
//!
//! All formulas are written without cancellation near `r = R` (where the naive
//! `(d^2 + eps)^-2 - (1 + eps)^-2 + ...` loses every digit and can even turn negative).

/// Which weight function the MLS potential uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// The C1-corrected approximately-interpolating local kernel (default):
    /// `g(u) = (u + eps)^-2 - (1 + eps)^-2 + 2 (1 + eps)^-3 (u - 1)`, `u = (r / R)^2`,
    /// normalised by `g(0)`; `g(1) = g'(1) = 0`.
    Local,
    /// The paper's (and the authors' code's) local kernel,
    /// `[(u + eps)^-2 - (1 + eps)^-2] / [eps^-2 - (1 + eps)^-2]`: only C0 at `r = R`, where its
    /// slope in `r / R` is about `-4 eps^2`.
    ///
    /// That slope is small only next to the weights of nearby samples: a sample crossing R
    /// changes grad phi by `slope / R (psi_s - phi) / W`, and away from the samples W itself
    /// is O(eps^2) (the weights fall off like `eps^2 / d^4`), so the jump in grad phi can be a
    /// sizeable fraction of |grad phi| (0.1 to 0.2 at eps = 1e-3 in the tests).
    LocalOriginal,
    /// The cubic `1 - 3 d^2 + 2 d^3`, `d = r / R` (C1 at `r = R`).
    Cubic,
}

/// Kernel parameters of an [`ImplicitSurface`](super::ImplicitSurface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelParams {
    pub kind: KernelKind,
    /// Each sample's kernel radius R_s over its local spacing (the largest centroid-to-vertex
    /// distance of the sample's piece of triangle, at rest; see
    /// [`ImplicitSurface::new`](super::ImplicitSurface::new)). Typical 1.25 to 2.0 (at 1 the
    /// supports barely cover the surface); must be > 0.
    pub radius_multiplier: f64,
    /// eps of the local kernels (ignored by `Cubic`): how tightly phi hugs the mesh.
    /// Typical 1e-5 to 1e-3; must be > 0.
    pub tolerance: f64,
}

impl Default for KernelParams {
    fn default() -> Self {
        KernelParams { kind: KernelKind::Local, radius_multiplier: 1.5, tolerance: 1e-3 }
    }
}

/// A kernel with its constants precomputed for a fixed radius R.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kernel {
    kind: KernelKind,
    radius: f64,
    inv_r: f64,
    inv_r2: f64,
    eps: f64,
    /// 1 + eps, its inverse and inverse cube
    b: f64,
    inv_b: f64,
    inv_b3: f64,
    /// 1 / g(0)
    inv_g0: f64,
}

impl Kernel {
    pub(crate) fn new(params: &KernelParams, radius: f64) -> Kernel {
        let eps = params.tolerance;
        let b = 1.0 + eps;
        let inv_g0 = match params.kind {
            // g(0) = (1 + 3 eps) / ((1 + eps)^3 eps^2)
            KernelKind::Local => (b * b * b * eps * eps) / (1.0 + 3.0 * eps),
            // g(0) = eps^-2 - (1 + eps)^-2 = (1 + 2 eps) / (eps^2 (1 + eps)^2)
            KernelKind::LocalOriginal => (eps * eps * b * b) / (1.0 + 2.0 * eps),
            KernelKind::Cubic => 1.0,
        };
        let (inv_r, inv_r2) = if radius > 0.0 { (1.0 / radius, 1.0 / (radius * radius)) } else { (0.0, 0.0) };
        let inv_b = 1.0 / b;
        Kernel { kind: params.kind, radius, inv_r, inv_r2, eps, b, inv_b, inv_b3: inv_b * inv_b * inv_b, inv_g0 }
    }

    /// The weight at squared distance `x` (callers guarantee `x < R^2`).
    #[inline]
    pub(crate) fn weight(&self, x: f64) -> f64 {
        self.weight_grad_impl::<false>(x).0
    }

    /// `(w, a)` with `grad_q w = a (q - s)`, at squared distance `x < R^2`.
    #[inline]
    pub(crate) fn weight_grad(&self, x: f64) -> (f64, f64) {
        self.weight_grad_impl::<true>(x)
    }

    /// One division per call; `GRAD = false` skips `a` (returned as 0).
    #[inline(always)]
    fn weight_grad_impl<const GRAD: bool>(&self, x: f64) -> (f64, f64) {
        let u = x * self.inv_r2;
        match self.kind {
            KernelKind::Local => {
                let a = u + self.eps;
                let ia = 1.0 / a;
                let ia2 = ia * ia;
                let s = 1.0 - u;
                let t = s * self.inv_b;
                let w = t * t * (3.0 - 2.0 * t) * ia2 * self.inv_g0;
                if !GRAD {
                    return (w, 0.0);
                }
                // g'(u) = 2 (b^-3 - a^-3) = -2 s (a^2 + a b + b^2) / (a^3 b^3)
                let b = self.b;
                let gp = -2.0 * s * (a * a + a * b + b * b) * (ia2 * ia) * self.inv_b3;
                (w, 2.0 * gp * self.inv_r2 * self.inv_g0)
            }
            KernelKind::LocalOriginal => {
                let a = u + self.eps;
                let ia = 1.0 / a;
                let ia2 = ia * ia;
                let s = 1.0 - u;
                // (a^-2 - b^-2) = s (a + b) / (a^2 b^2)
                let w = s * (a + self.b) * ia2 * (self.inv_b * self.inv_b) * self.inv_g0;
                if !GRAD {
                    return (w, 0.0);
                }
                let gp = -2.0 * ia2 * ia;
                (w, 2.0 * gp * self.inv_r2 * self.inv_g0)
            }
            KernelKind::Cubic => {
                let d = u.sqrt();
                let t = 1.0 - d;
                (t * t * (1.0 + 2.0 * d), -6.0 * t * self.inv_r2)
            }
        }
    }

    /// `(w, a, b)` with `grad_q w = a d` and `hess_q w = a I + b d d^T`, `d = q - s`.
    #[inline]
    pub(crate) fn weight_hess(&self, x: f64) -> (f64, f64, f64) {
        let (w, a) = self.weight_grad(x);
        let u = x * self.inv_r2;
        let b = match self.kind {
            KernelKind::Local | KernelKind::LocalOriginal => {
                let p = u + self.eps;
                let p2 = p * p;
                // g''(u) = 6 (u + eps)^-4
                4.0 * 6.0 / (p2 * p2) * self.inv_r2 * self.inv_r2 * self.inv_g0
            }
            KernelKind::Cubic => {
                // a = -6 (1 - r / R) / R^2  =>  grad a = 6 / (R^3 r) d
                let d = u.sqrt();
                if d > 0.0 {
                    6.0 * self.inv_r2 * self.inv_r / (d * self.radius)
                } else {
                    0.0
                }
            }
        };
        (w, a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kernels(eps: f64) -> [Kernel; 3] {
        [KernelKind::Local, KernelKind::LocalOriginal, KernelKind::Cubic]
            .map(|kind| Kernel::new(&KernelParams { kind, radius_multiplier: 1.0, tolerance: eps }, 2.0))
    }

    /// The naive formulas of DESIGN 4.1, to check the cancellation-free rewrites against.
    fn naive(kind: KernelKind, eps: f64, d: f64) -> f64 {
        let u = d * d;
        match kind {
            KernelKind::Local => {
                let g = |u: f64| (u + eps).powi(-2) - (1.0 + eps).powi(-2) + 2.0 * (1.0 + eps).powi(-3) * (u - 1.0);
                g(u) / g(0.0)
            }
            KernelKind::LocalOriginal => {
                ((u + eps).powi(-2) - (1.0 + eps).powi(-2)) / (eps.powi(-2) - (1.0 + eps).powi(-2))
            }
            KernelKind::Cubic => 1.0 - 3.0 * u + 2.0 * u * d,
        }
    }

    #[test]
    fn kernel_values_match_the_design_formulas() {
        for eps in [1e-1, 1e-3, 1e-5] {
            for k in kernels(eps) {
                assert!((k.weight(0.0) - 1.0).abs() < 1e-13, "{:?} w(0) = {}", k.kind, k.weight(0.0));
                for i in 0..50 {
                    let d = i as f64 / 50.0;
                    let x = (d * 2.0) * (d * 2.0);
                    let w = k.weight(x);
                    let n = naive(k.kind, eps, d);
                    assert!((w - n).abs() < 1e-10 * n.abs() + 1e-13, "{:?} eps {eps} d {d}: {w} vs {n}", k.kind);
                    assert!(w >= 0.0);
                }
            }
        }
    }

    #[test]
    fn kernel_derivatives_match_finite_differences() {
        for eps in [1e-1, 1e-3] {
            for k in kernels(eps) {
                for i in 1..40 {
                    let r = 2.0 * i as f64 / 40.0 - 1e-3;
                    let x = r * r;
                    // w as a function of r: dw/dr = a r; d2w/dr2 = a + b r^2.
                    let (w, a, b) = k.weight_hess(x);
                    assert_eq!(w, k.weight(x));
                    let h = 1e-6;
                    let wr = |r: f64| k.weight(r * r);
                    let d1 = (wr(r + h) - wr(r - h)) / (2.0 * h);
                    let d2 = (wr(r + h) - 2.0 * w + wr(r - h)) / (h * h);
                    let (_, ag) = k.weight_grad(x);
                    assert_eq!(a, ag);
                    assert!((a * r - d1).abs() < 1e-6 * (1.0 + d1.abs()), "{:?} r {r}: {} vs {d1}", k.kind, a * r);
                    let e2 = a + b * r * r;
                    assert!((e2 - d2).abs() < 1e-3 * (1.0 + d2.abs()), "{:?} r {r}: {e2} vs {d2}", k.kind);
                }
            }
        }
    }

    #[test]
    fn c1_kernel_has_zero_slope_at_the_radius_and_the_original_does_not() {
        let eps: f64 = 1e-2;
        let [local, orig, cubic] = kernels(eps);
        let radius: f64 = 2.0;
        let x = (radius * (1.0 - 1e-12)).powi(2);
        // slope in d = r / R: dw/dd = a r R
        let slope = |k: &Kernel| k.weight_grad(x).1 * radius * radius;
        assert!(slope(&local).abs() < 1e-9, "C1 local slope at R: {}", slope(&local));
        assert!(slope(&cubic).abs() < 1e-9);
        let s = slope(&orig);
        // exact: -4 (1 + eps)^-3 / g(0), about -4 eps^2
        let expected = -4.0 * (1.0f64 + eps).powi(-3) * (eps * eps * (1.0 + eps).powi(2)) / (1.0 + 2.0 * eps);
        assert!((s - expected).abs() < 1e-9 * expected.abs(), "{s} vs {expected}");
        assert!((s / (-4.0 * eps * eps) - 1.0).abs() < 0.06);
    }
}
