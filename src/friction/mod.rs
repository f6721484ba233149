//! Coulomb friction solvers in contact space (docs/DESIGN.md Sec. 5): the tangential projection
//! with an exact circular cone in polar coordinates, the normal projection, staggered
//! projections (Kaufman et al. 2008), and a k-sided pyramidal baseline.
//!
//! # The problem
//! `m` contacts, contact `i` with frame `(n_i, t1_i, t2_i)` and impulse
//! `r_i = (r_N, r_T1, r_T2)`. The post-impulse relative velocity is `v = W r + b` with `W`
//! the (symmetric PSD, possibly singular) Delassus operator, given through the
//! [`Delassus`] trait. With `r_N` fixed the friction impulses minimise
//! `1/2 r_T^T W_TT r_T + r_T^T (b_T + W_TN r_N)` over `|r_T,i| <= mu_i r_N,i`; in polar
//! coordinates `r_T,i = rho_i (cos theta_i, sin theta_i)` the constraints are the bounds
//! `0 <= rho_i <= mu_i r_N,i` and nothing else.
//!
//! # Algorithm: block Gauss–Seidel over contacts, each block solved exactly in polar form
//! Each sweep visits the contacts and replaces `r_T,i` by the exact minimiser of the
//! objective in `r_T,i` alone (the others fixed): a 2-D problem
//! `min 1/2 x^T A x + c^T x`, `|x| <= mu r_N`, `A = W_TT,ii`. It is solved from the predictor
//! `-A^-1 c` clamped to the disc (exact when the contact sticks) by a projected Newton
//! method on `(rho, theta)` with the exact polar Hessian (chain-rule terms included),
//! its eigenvalues made positive where it is indefinite, an Armijo search along the
//! projection arc, and `rho = 0` treated explicitly (see `local::polar_newton`). Every
//! point at which it can stop with `rho > 0` is a KKT point of the convex Cartesian block
//! problem, so the non-convexity of the polar form costs nothing: the block minimiser is
//! global, to rounding.
//!
//! Why this scheme rather than a global projected Newton on all `(rho, theta)`:
//! * it is certain: for a convex quadratic over a product of compact convex sets, cyclic
//!   exact block minimisation converges to a minimiser; a tiny proximal term
//!   (1e-12 of the mean diagonal) makes every block strictly convex even when `W` is
//!   singular, without moving the fixed point. A global polar Newton has to handle the
//!   indefinite polar Hessian and the `rho = 0` singularity for all contacts at once,
//!   with a sparse factorisation of a matrix whose values change every iteration.
//! * it is cheap per sweep (one pass over the nonzero blocks, no factorisation, no
//!   fill-in), warm-starts across staggered rounds and steps, and needs only the
//!   row blocks of `W`;
//! * it is deterministic and parallel: contacts are reordered by a greedy colouring of the
//!   coupling graph; contacts of one colour are not coupled, so they are updated
//!   simultaneously (rayon) from values of other colours only, and every reduction is
//!   summed in a fixed order. The bits do not depend on the thread count.
//!
//! Its weakness is the usual one of Gauss–Seidel: slow convergence on badly conditioned
//! `W` (many contacts on one rigid body); [`FrictionResult::residual`] reports how far the
//! result is from the KKT conditions.
//!
//! # Stopping rules
//! * A projection stops when one sweep changes the impulses by at most its tolerance
//!   relative, in the block-diagonal W-norm (`sqrt(sum_i d_i^T W_ii d_i)` over
//!   `sqrt(sum_i r_i^T W_ii r_i)`), or after [`FrictionSettings::max_sweeps`] sweeps. The
//!   tolerance is [`FrictionSettings::sweep_tolerance`] for a tangential projection alone;
//!   inside staggered projections it starts at 1e-2 and is a tenth of the previous round's
//!   change, never below `sweep_tolerance` (inexact early rounds, exact last ones).
//! * Staggered projections stop when one round (tangential + normal projection) changes
//!   `r` by at most [`FrictionSettings::tolerance`] relative in the W-norm
//!   (`|r - r_prev|_W <= tol |r|_W`) with inner projections at least as tight as
//!   `max(sweep_tolerance, tolerance / 10)`, or after [`FrictionSettings::max_iterations`]
//!   rounds; a last tangential projection then puts `r_T` in the cone of the final `r_N`.
//! * Either way [`FrictionResult::residual`] is a stopping-rule-independent check.
//!
//! # Pyramidal baseline
//! [`ConeKind::Pyramid`]`(k)` replaces each disc by the inscribed regular `k`-gon with
//! facet normals `d_j = (cos 2 pi j/k, sin 2 pi j/k)` and facets `d_j . r_T <= mu r_N cos(pi/k)`;
//! the block problems are solved exactly by enumerating the interior and the edges.
//! It exists for comparison only (its sliding threshold is off by `1 - cos(pi/k)` in the
//! worst direction: 29.3% for k = 4, 7.6% for k = 8).

mod delassus;
mod local;
mod solver;
#[cfg(test)]
mod tests;

// The step's side of friction: contact frames and velocity maps, forwarding.
pub mod contact_space;
pub mod forwarding;
pub mod transport;

pub use delassus::{BlockSparseDelassus, Delassus};
pub use solver::FrictionProblem;

use crate::error::Result;

/// The friction cone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeKind {
    /// The exact circular cone, in polar coordinates (the default).
    Polar,
    /// The inscribed regular pyramid with this many sides (>= 3), for comparison.
    Pyramid(u32),
}

/// Settings of the friction solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionSettings {
    pub cone: ConeKind,
    /// Staggered rounds (tangential + normal projection) at most.
    pub max_iterations: usize,
    /// Relative W-norm change of `r` over one staggered round at which the rounds stop.
    pub tolerance: f64,
    /// Gauss–Seidel sweeps per projection at most.
    pub max_sweeps: usize,
    /// Relative (block-diagonal W-norm) change over one sweep at which a projection stops.
    pub sweep_tolerance: f64,
}

impl Default for FrictionSettings {
    fn default() -> Self {
        FrictionSettings {
            cone: ConeKind::Polar,
            max_iterations: 50,
            tolerance: 1e-6,
            max_sweeps: 500,
            sweep_tolerance: 1e-7,
        }
    }
}

/// The outcome of a friction solve.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionResult {
    /// `3m` impulses, per contact `(r_N, r_T1, r_T2)` in the contact frame, in the caller's
    /// contact order. The tangential parts lie in the cone of the normal parts.
    pub impulses: Vec<f64>,
    /// Staggered rounds (1 for a tangential projection).
    pub iterations: usize,
    /// Gauss–Seidel sweeps in all, tangential and normal.
    pub sweeps: usize,
    /// Whether every stopping rule was met before its iteration cap.
    pub converged: bool,
    /// The last relative change: of the staggered round (W-norm), or of the last sweep for
    /// a tangential projection (block-diagonal W-norm).
    pub change: f64,
    /// The relative natural KKT residual of the result:
    /// `max_i |r_i - P_i(r_i - D_i^-1 v_i)| / max_i |r_i|`, with
    /// `v = W r + b`, `P_i` the projection on the cone section (and on `r_N >= 0` after
    /// staggered projections), `D_i` the largest eigenvalue of the diagonal block. 0 at
    /// an exact solution.
    pub residual: f64,
}

/// Tangential projection for fixed normal impulses (see
/// [`FrictionProblem::solve_tangential`]); prepares the problem and solves it once.
pub fn solve_tangential<D: Delassus + ?Sized>(
    w: &D,
    b: &[f64],
    mu: &[f64],
    r: &[f64],
    settings: &FrictionSettings,
) -> Result<FrictionResult> {
    FrictionProblem::new(w, b, mu)?.solve_tangential(r, settings)
}

/// Staggered projections (see [`FrictionProblem::solve_staggered`]); prepares the problem
/// and solves it once.
pub fn solve_staggered<D: Delassus + ?Sized>(
    w: &D,
    b: &[f64],
    mu: &[f64],
    r: &[f64],
    settings: &FrictionSettings,
) -> Result<FrictionResult> {
    FrictionProblem::new(w, b, mu)?.solve_staggered(r, settings)
}
