//! The exact per-contact subproblems of the Gauss–Seidel sweeps:
//! `min q(x) = 1/2 x^T A x + c^T x` over a disc (polar coordinates, projected Newton) or
//! over an inscribed regular polygon (the pyramidal baseline, exact active-set enumeration),
//! and over `x >= 0` in one dimension (the normal projection).

// `!(x > 0.0)` is meant: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// A symmetric 2x2 matrix `[[a, b], [b, c]]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Sym2 {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

impl Sym2 {
    #[inline]
    pub fn mul(&self, x: [f64; 2]) -> [f64; 2] {
        [self.a * x[0] + self.b * x[1], self.b * x[0] + self.c * x[1]]
    }
    #[inline]
    pub fn quad(&self, x: [f64; 2], y: [f64; 2]) -> f64 {
        let ax = self.mul(x);
        ax[0] * y[0] + ax[1] * y[1]
    }
    #[inline]
    pub fn det(&self) -> f64 {
        self.a * self.c - self.b * self.b
    }
    #[inline]
    pub fn shifted(&self, s: f64) -> Sym2 {
        Sym2 { a: self.a + s, b: self.b, c: self.c + s }
    }
    /// The larger eigenvalue.
    #[inline]
    pub fn max_eig(&self) -> f64 {
        let m = 0.5 * (self.a + self.c);
        let d = (0.25 * (self.a - self.c) * (self.a - self.c) + self.b * self.b).sqrt();
        m + d
    }
}

#[inline]
fn dot(x: [f64; 2], y: [f64; 2]) -> f64 {
    x[0] * y[0] + x[1] * y[1]
}

#[inline]
fn q(a: &Sym2, c: [f64; 2], x: [f64; 2]) -> f64 {
    0.5 * a.quad(x, x) + dot(c, x)
}

/// The unconstrained minimiser `-A^-1 c`, when `A` is (numerically) positive definite.
#[inline]
fn predictor(a: &Sym2, c: [f64; 2]) -> Option<[f64; 2]> {
    let det = a.det();
    let tr = a.a + a.c;
    if !(tr > 0.0) || !(det > 1e-14 * tr * tr) {
        return None;
    }
    Some([-(a.c * c[0] - a.b * c[1]) / det, -(a.a * c[1] - a.b * c[0]) / det])
}

/// Iteration cap of the polar Newton method (it converges quadratically; 4-6 is typical).
const POLAR_MAX_ITERATIONS: usize = 60;

/// Exact minimiser of `q` over the disc `|x| <= radius`, in polar coordinates.
///
/// Starts from the predictor `-A^-1 c` clamped to the disc (exact when it lies inside), then
/// runs [`polar_newton`] from the clamped point.
pub(crate) fn disc_minimiser(a: &Sym2, c: [f64; 2], radius: f64) -> [f64; 2] {
    if !(radius > 0.0) {
        return [0.0, 0.0];
    }
    let start = match predictor(a, c) {
        Some(x) => {
            let n2 = dot(x, x);
            if n2 <= radius * radius {
                return x; // sticking: the unconstrained minimiser is feasible
            }
            x
        }
        // Singular A: start on the boundary, opposite the linear term.
        None => {
            if c == [0.0, 0.0] {
                return [0.0, 0.0];
            }
            [-c[0], -c[1]]
        }
    };
    let n = (start[0] * start[0] + start[1] * start[1]).sqrt();
    polar_newton(a, c, radius, radius, [start[0] / n, start[1] / n])
}

/// Projected Newton method on `(rho, theta)`, `x = rho (cos theta, sin theta)`, with
/// `0 <= rho <= radius` and `theta` free, from `rho0` and the unit vector
/// `u0 = (cos theta0, sin theta0)`. The angle is carried as its unit vector `u` and each
/// step `dtheta` applied as the exact rotation of `u` by `dtheta`, which saves the
/// `atan2` and one `sin_cos` per call without changing the method.
///
/// Gradient and exact Hessian, with `u = (cos, sin)`, `u' = (-sin, cos)`, `g = A x + c`:
/// `q_rho = u.g`, `q_theta = rho u'.g`,
/// `q_rho,rho = u^T A u`, `q_rho,theta = rho u^T A u' + u'.g`,
/// `q_theta,theta = rho^2 u'^T A u' - rho u.g` (the last terms are the polar chain rule).
///
/// * `rho = radius` with `q_rho < 0` is an active bound: Newton in `theta` alone, whose
///   curvature `rho^2 u'^T A u' - rho u.g` is then positive.
/// * otherwise a 2x2 Newton step with the Hessian's eigenvalues replaced by their absolute
///   values (floored), which is a descent direction where the polar Hessian is indefinite.
/// * `rho = 0` is treated explicitly: `theta` is undefined there and the polar gradient in
///   `theta` vanishes, so `theta` is set to the steepest descent direction `-c/|c|` and `rho`
///   to the exact minimiser along that ray (or `x = 0` is optimal when `c = 0`).
/// * an Armijo backtracking search along the projection arc keeps every step a descent.
///
/// Any point this can stop at (`rho > 0`, `q_theta = 0`, `q_rho = 0` inside or `q_rho <= 0`
/// on the bound) is a KKT point of the convex Cartesian problem, hence its global minimiser:
/// `q_theta = 0` makes `g` parallel to `u`, and then `g = 0` (inside) or `g = -lambda u`,
/// `lambda >= 0` (on the circle). The spurious stationary points of the circle alone have
/// `q_rho > 0` and are left inwards.
pub(crate) fn polar_newton(a: &Sym2, c: [f64; 2], radius: f64, rho0: f64, u0: [f64; 2]) -> [f64; 2] {
    let mut rho = rho0.clamp(0.0, radius);
    let mut u = u0;
    let scale = a.max_eig().max(0.0);
    let mut x = [0.0, 0.0];
    let mut have_x = false;
    for _ in 0..POLAR_MAX_ITERATIONS {
        if rho <= 0.0 {
            // rho = 0: pick the descent direction explicitly.
            let gn = dot(c, c).sqrt();
            if gn == 0.0 {
                return [0.0, 0.0];
            }
            u = [-c[0] / gn, -c[1] / gn];
            let uau = a.quad(u, u);
            rho = if uau > gn / radius { gn / uau } else { radius };
            have_x = false;
            continue;
        }
        let up = [-u[1], u[0]];
        if !have_x {
            x = [rho * u[0], rho * u[1]];
        }
        let ax = a.mul(x);
        let g = [ax[0] + c[0], ax[1] + c[1]];
        let g_r = dot(u, g);
        let g_t = rho * dot(up, g);
        let aup = a.mul(up);
        let h_tt = rho * rho * dot(up, aup) - rho * g_r;
        let active = rho >= radius && g_r < 0.0;
        let (d_r, d_t, convex) = if active {
            if h_tt > 0.0 {
                (0.0, -g_t / h_tt, true)
            } else {
                // Only with A = 0 along u': a gradient step scaled by the curvature bound.
                (0.0, -g_t / (rho * rho * scale + rho * g_r.abs()).max(f64::MIN_POSITIVE), false)
            }
        } else {
            let h_rr = a.quad(u, u);
            let h_rt = rho * dot(u, aup) + dot(up, g);
            modified_newton_step(h_rr, h_rt, h_tt, g_r, g_t, scale * (1.0 + rho * rho))
        };
        let step = (d_r * d_r + rho * rho * d_t * d_t).sqrt();
        if step <= 1e-13 * radius {
            return x; // converged to rounding
        }
        if convex && step <= 1e-5 * radius {
            // Quadratic regime of a convex model: the decrease of q is at rounding level
            // here and carries no information, so take the full Newton step (the next one
            // is ~step^2 / radius).
            rho = (rho + d_r).clamp(0.0, radius);
            u = rotate(u, d_t);
            x = [rho * u[0], rho * u[1]];
            have_x = true;
            if step <= 1e-9 * radius {
                return x;
            }
            continue;
        }
        // Armijo backtracking along the projection arc.
        let f0 = q(a, c, x);
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let rn = (rho + alpha * d_r).clamp(0.0, radius);
            let un = rotate(u, alpha * d_t);
            let xn = [rn * un[0], rn * un[1]];
            let fnew = q(a, c, xn);
            let pred = g_r * (rn - rho) + g_t * alpha * d_t;
            if fnew <= f0 + 1e-4 * pred && (pred < 0.0 || fnew < f0) {
                accepted = Some((rn, un, xn));
                break;
            }
            alpha *= 0.5;
        }
        let Some((rn, un, xn)) = accepted else {
            return x; // no decrease left at machine precision: converged
        };
        rho = rn;
        u = un;
        x = xn;
        have_x = true;
    }
    x
}

/// `u` rotated by the angle `t` (renormalised against drift).
#[inline]
fn rotate(u: [f64; 2], t: f64) -> [f64; 2] {
    let (s, c) = t.sin_cos();
    let v = [c * u[0] - s * u[1], s * u[0] + c * u[1]];
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
    [v[0] / n, v[1] / n]
}

/// `-H^-1 grad` with `H`'s eigenvalues replaced by `max(|lambda|, floor)`.
#[inline]
/// Also says whether `H` was positive definite (unmodified).
fn modified_newton_step(h_rr: f64, h_rt: f64, h_tt: f64, g_r: f64, g_t: f64, scale: f64) -> (f64, f64, bool) {
    let m = 0.5 * (h_rr + h_tt);
    let d = (0.25 * (h_rr - h_tt) * (h_rr - h_tt) + h_rt * h_rt).sqrt();
    let (l1, l2) = (m + d, m - d);
    let floor = (1e-10 * scale).max(1e-300);
    // Eigenvector of l1.
    let (v0, v1) = if d == 0.0 {
        (1.0, 0.0)
    } else if h_rr >= h_tt {
        let (x, y) = (l1 - h_tt, h_rt);
        let n = (x * x + y * y).sqrt();
        (x / n, y / n)
    } else {
        let (x, y) = (h_rt, l1 - h_rr);
        let n = (x * x + y * y).sqrt();
        (x / n, y / n)
    };
    let (w0, w1) = (-v1, v0);
    let p1 = (v0 * g_r + v1 * g_t) / l1.abs().max(floor);
    let p2 = (w0 * g_r + w1 * g_t) / l2.abs().max(floor);
    (-(p1 * v0 + p2 * w0), -(p1 * v1 + p2 * w1), l2 > floor)
}

/// The facets of the regular `k`-gon inscribed in the unit circle: normals
/// `d_j = (cos 2 pi j / k, sin 2 pi j / k)`, at distance `cos(pi / k)` from the centre.
#[derive(Clone, Debug)]
pub(crate) struct Polygon {
    pub normals: Vec<[f64; 2]>,
    /// Distance of each facet from the centre, per unit radius: `cos(pi / k)`.
    pub apothem: f64,
    /// Half the length of each facet, per unit radius: `sin(pi / k)`.
    pub half_edge: f64,
}

impl Polygon {
    pub fn new(k: u32) -> Polygon {
        let kf = k as f64;
        let normals = (0..k)
            .map(|j| {
                let t = 2.0 * std::f64::consts::PI * j as f64 / kf;
                [t.cos(), t.sin()]
            })
            .collect();
        let t = std::f64::consts::PI / kf;
        Polygon { normals, apothem: t.cos(), half_edge: t.sin() }
    }
}

/// Exact minimiser of `q` over the polygon of circumradius `radius`: the unconstrained
/// minimiser if feasible, else the best of the minimisers on each (closed) edge — exact
/// for a convex `q`, whose minimiser lies on the boundary when the unconstrained one is
/// outside.
pub(crate) fn polygon_minimiser(a: &Sym2, c: [f64; 2], radius: f64, poly: &Polygon) -> [f64; 2] {
    if !(radius > 0.0) {
        return [0.0, 0.0];
    }
    let h = poly.apothem * radius;
    if let Some(x) = predictor(a, c) {
        if poly.normals.iter().all(|d| dot(*d, x) <= h) {
            return x;
        }
    } else if c == [0.0, 0.0] {
        return [0.0, 0.0];
    }
    let half = poly.half_edge * radius;
    let mut best = [0.0, 0.0];
    let mut best_f = f64::INFINITY;
    for d in &poly.normals {
        let p = [h * d[0], h * d[1]];
        let e = [-d[1], d[0]];
        let ap = a.mul(p);
        let slope = dot(e, [ap[0] + c[0], ap[1] + c[1]]);
        let curv = a.quad(e, e);
        let t = if curv > 0.0 {
            (-slope / curv).clamp(-half, half)
        } else if slope > 0.0 {
            -half
        } else {
            half
        };
        let x = [p[0] + t * e[0], p[1] + t * e[1]];
        let f = q(a, c, x);
        if f < best_f {
            best_f = f;
            best = x;
        }
    }
    best
}

/// Exact minimiser of `1/2 a x^2 + c x` over `x >= 0`; `None` when unbounded (`a <= 0`,
/// `c < 0`), which only a contact without mass on either side can produce.
#[inline]
pub(crate) fn half_line_minimiser(a: f64, c: f64) -> Option<f64> {
    if a > 0.0 {
        Some((-c / a).max(0.0))
    } else if c >= 0.0 {
        Some(0.0)
    } else {
        None
    }
}
