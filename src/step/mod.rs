//! One time step, in stages (docs/DESIGN.md Sec. 1). [`Stepper`] holds the step's scratch (the
//! assembly, the Hessian, the Cholesky factor and the solvers' buffers); the world's state
//! (bodies, contact pairs) is borrowed for the step as a [`Scene`]. One substep runs these
//! stages over one [`substep::Substep`] context:
//!
//! | stage | function | module |
//! |---|---|---|
//! | prescribe: animated vertices at their end-of-substep positions (linear in time over the step, exact at its end) | [`substep::prescribe`] | `substep.rs` |
//! | inertial target `xhat = x0 + h v0 + h^2 (g + f / m)`, damping | [`substep::inertial_target`] | `substep.rs` |
//! | linearise contacts at x0; carried friction transported to the new frames as a force | `Substep::linearise_contacts` | `substep.rs` |
//! | solve: interior-point Newton under the constraints, outer passes re-linearise where points newly violate | `Substep::solve_with_contact_passes` | `substep.rs` |
//! | friction round: tangential polar projection with the Delassus operator through the step's Newton matrix, `friction_iterations` rounds ([`friction_round::FrictionRound`]) | `Substep::friction_round` | `friction_round.rs` |
//! | corrector `x = x0 + h (v + H^-1 J^T dr / h)`, else one more solve with friction as a force | `Substep::correct` | `friction_round.rs` |
//! | commit: contact memory, impulses, `x`, `v = (x - x0) / h` | `Substep::commit` | `substep.rs` |
//!
//! On failure a substep is rolled back and split in two halves (bounded depth), else the
//! step reports `SolverFailed` with the world unchanged. The quasi-static solve is in
//! `quasi_static.rs`.

mod friction_round;
mod quasi_static;
mod substep;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::time::Instant;

use crate::body::Body;
use crate::contact::{ContactPair, PointMemory};
use crate::error::{Error, ErrorKind, Result};
use crate::friction::ConeKind;
use crate::math::{bounding_box, Vec3};
use crate::parallel::Executor;
use crate::solver::interior_point::InteriorPointWorkspace;
use crate::solver::newton::{NewtonFailure, NewtonWorkspace};
use crate::solver::{BlockSparseMatrix, SparseCholesky};
use crate::system::Assembly;

use substep::Substep;

/// How many times a step may be halved (up to 2^depth substeps).
pub const MAX_SPLIT_DEPTH: u32 = 5;

/// Above this many friction contacts the friction round uses the lumped Delassus operator
/// instead of the one through the step's Newton matrix.
pub const NEWTON_DELASSUS_MAX_CONTACTS: usize = 256;
/// ... and above this much work for it (3 solves per contact, each about the factor's
/// nonzero count in multiply-adds; 3e8 is some 0.1 s on one core).
pub const NEWTON_DELASSUS_MAX_WORK: f64 = 3e8;

/// A multiplier below this fraction of the step's force scale carries no contact (friction
/// skips it; the active_contacts stat does not count it).
pub const NEGLIGIBLE_MULTIPLIER: f64 = 1e-6;

/// Outer contact passes per substep (re-linearisations when points newly violate).
pub const MAX_CONTACT_PASSES: usize = 5;

/// What a step needs of the world's settings (see `WorldSettings` for each field).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSettings {
    /// m/s^2.
    pub gravity: Vec3,
    /// Dimensionless: lengths are judged against `tolerance x` the scene diagonal.
    pub tolerance: f64,
    pub max_iterations: u32,
    pub friction_iterations: u32,
    pub friction_cone: ConeKind,
    pub nonlinear_contact: bool,
}

/// What the last step did (see `ScStepStats`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// All Newton iterations of the last step, rolled-back attempts included.
    pub newton_iterations: u32,
    /// Committed substeps: 1 unless the step had to be split.
    pub substeps: u32,
    /// Constraints with a non-negligible multiplier, last substep.
    pub active_contacts: u32,
    /// Dimensionless: the last Newton step's largest component over the scene's
    /// bounding-box diagonal; converged means newton_step <= tolerance. (The C field
    /// `ScStepStats.residual`.)
    pub newton_step: f64,
    /// m: max over every contact point of every pair of max(0, offset - d), d the signed
    /// distance to the surface mesh (pseudo-normal sign), committed positions, whatever
    /// the surface model; points beside an open edge of a mesh do not count.
    pub max_penetration: f64,
    /// Contact points deeper than the length tolerance by that measure, committed
    /// positions (non-zero only when a step could not push every point out). Rust-side only.
    pub points_inside: u32,
    /// Wall time of the last step, all attempts (s).
    pub seconds: f64,
    /// Of which the friction round (frames, Delassus, projections, corrector), committed
    /// substeps (s). Rust-side only.
    pub friction_seconds: f64,
}

/// The world's state a step advances, borrowed for the step.
pub struct Scene<'a> {
    /// Body slots; `None` where a body was removed.
    pub bodies: &'a mut [Option<Body>],
    /// Declared contact pairs, in declaration order.
    pub contacts: &'a mut [ContactPair],
}

/// The step's scratch, kept between steps: the assembly for the current topology, the
/// Hessian with its pattern, the Cholesky factor (and its symbolic analysis) and the
/// solvers' buffers. Nothing in it is state: a fresh one gives the same results.
pub struct Stepper {
    /// The topology version the assembly was built for (`None`: not built).
    built_for: Option<u64>,
    work: Workspace,
}

/// The buffers one substep works in (split out of [`Stepper`] so a substep can borrow
/// them while the stepper's bookkeeping stays apart).
pub(crate) struct Workspace {
    pub(crate) assembly: Assembly,
    pub(crate) matrix: BlockSparseMatrix,
    pub(crate) chol: SparseCholesky,
    pub(crate) newton: NewtonWorkspace,
    pub(crate) interior: InteriorPointWorkspace,
}

impl Default for Stepper {
    fn default() -> Self {
        Stepper::new()
    }
}

/// What all substeps of one step share.
struct StepFrame<'s> {
    settings: &'s StepSettings,
    /// The state at the start of the step (prescribed motion starts there).
    start: &'s Snapshot,
    /// The step's length (s).
    dt: f64,
    /// The step's length scale (m), see [`scene_scale`].
    scale: f64,
}

/// A part `[t0, t1]` of a step (s from its start), `depth` halvings deep.
#[derive(Clone, Copy)]
struct Span {
    t0: f64,
    t1: f64,
    depth: u32,
}

impl Stepper {
    pub fn new() -> Stepper {
        let assembly = Assembly::new(&[]);
        let matrix = assembly.new_matrix();
        Stepper {
            built_for: None,
            work: Workspace {
                assembly,
                matrix,
                chol: SparseCholesky::default(),
                newton: NewtonWorkspace::default(),
                interior: InteriorPointWorkspace::default(),
            },
        }
    }

    /// Bytes held by the numeric Cholesky factor of the last solve (0 before the first).
    pub fn factor_bytes(&self) -> usize {
        self.work.chol.factor_bytes()
    }

    /// How many symbolic analyses the Cholesky factor ran (to test their reuse).
    pub fn symbolic_count(&self) -> usize {
        self.work.chol.symbolic_count
    }

    /// Advances `scene` by `dt` seconds (> 0, finite) on `pool`; `topology` is the world's
    /// topology version (the assembly is rebuilt when it changes). On failure the scene is
    /// unchanged.
    pub fn step(
        &mut self,
        scene: Scene,
        settings: &StepSettings,
        topology: u64,
        pool: &Executor,
        dt: f64,
    ) -> Result<StepStats> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid_argument(format!("dt = {dt} must be finite and > 0")));
        }
        let started = Instant::now();
        let Scene { bodies, contacts } = scene;
        let snapshot = Snapshot::take(bodies, contacts);
        for b in bodies.iter_mut().flatten() {
            b.contact_impulses.iter_mut().for_each(|r| *r = Vec3::zeros());
        }
        let mut stats = StepStats::default();
        let frame = StepFrame { settings, start: &snapshot, dt, scale: scene_scale(bodies) };
        let whole = Span { t0: 0.0, t1: dt, depth: 0 };
        // A panic inside must not leave the world half-stepped: caught here, rolled back below.
        let result = pool.install(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                self.advance(Scene { bodies, contacts }, &frame, whole, topology, &mut stats)
            }))
            .unwrap_or_else(|payload| {
                Err(Error::internal(format!("panic inside the step: {}", crate::error::panic_text(&*payload))))
            })
        });
        match result {
            Ok(()) => {
                stats.seconds = started.elapsed().as_secs_f64();
                Ok(stats)
            }
            Err(e) => {
                snapshot.restore(bodies, contacts);
                if e.kind == ErrorKind::Internal {
                    // the workspace may hold a half-updated state: start afresh next time
                    *self = Stepper::new();
                }
                Err(e)
            }
        }
    }

    /// Advances over `span` of the step, splitting it in halves on failure.
    fn advance(
        &mut self,
        scene: Scene,
        frame: &StepFrame,
        span: Span,
        topology: u64,
        stats: &mut StepStats,
    ) -> Result<()> {
        let Scene { bodies, contacts } = scene;
        let before = (span.depth < MAX_SPLIT_DEPTH).then(|| Snapshot::take(bodies, contacts));
        self.ensure_assembly(bodies, topology);
        match Substep::run(Scene { bodies, contacts }, &mut self.work, frame, span) {
            Ok(report) => {
                stats.newton_iterations += report.newton_iterations;
                stats.substeps += 1;
                stats.newton_step = report.last_step / frame.scale;
                stats.active_contacts = report.active_contacts;
                stats.max_penetration = report.max_penetration;
                stats.points_inside = report.points_inside;
                stats.friction_seconds += report.friction_seconds;
                Ok(())
            }
            Err(failure) => {
                stats.newton_iterations += failure.iterations();
                let Some(before) = before else {
                    return Err(Error::solver_failed(format!(
                        "the step did not converge even split into {} substeps ({})",
                        1u32 << MAX_SPLIT_DEPTH,
                        failure.describe()
                    )));
                };
                before.restore(bodies, contacts);
                let mid = 0.5 * (span.t0 + span.t1);
                let depth = span.depth + 1;
                let first = Span { t0: span.t0, t1: mid, depth };
                self.advance(Scene { bodies, contacts }, frame, first, topology, stats)?;
                let second = Span { t0: mid, t1: span.t1, depth };
                self.advance(Scene { bodies, contacts }, frame, second, topology, stats)
            }
        }
    }

    /// Rebuilds the assembly (node numbering, element stencils, matrix pattern) when the
    /// unknowns changed; the Cholesky and solver buffers are kept.
    fn ensure_assembly(&mut self, bodies: &[Option<Body>], topology: u64) {
        if self.built_for == Some(topology) {
            return;
        }
        self.work.assembly = Assembly::new(bodies);
        self.work.matrix = self.work.assembly.new_matrix();
        self.built_for = Some(topology);
    }
}

/// The dynamic state a failed step restores.
struct Snapshot {
    memory: Vec<HashMap<u32, PointMemory>>,
    positions: Vec<Option<Vec<Vec3>>>,
    velocities: Vec<Option<Vec<Vec3>>>,
    impulses: Vec<Option<Vec<Vec3>>>,
}

impl Snapshot {
    fn take(bodies: &[Option<Body>], contacts: &[ContactPair]) -> Snapshot {
        Snapshot {
            memory: contacts.iter().map(|c| c.memory.clone()).collect(),
            positions: bodies.iter().map(|b| b.as_ref().map(|b| b.positions.clone())).collect(),
            velocities: bodies.iter().map(|b| b.as_ref().map(|b| b.velocities.clone())).collect(),
            impulses: bodies.iter().map(|b| b.as_ref().map(|b| b.contact_impulses.clone())).collect(),
        }
    }

    fn restore(&self, bodies: &mut [Option<Body>], contacts: &mut [ContactPair]) {
        for (c, m) in contacts.iter_mut().zip(&self.memory) {
            c.memory.clone_from(m);
        }
        for (i, b) in bodies.iter_mut().enumerate() {
            if let Some(b) = b {
                b.positions.clone_from(self.positions[i].as_ref().expect("same bodies"));
                b.velocities.clone_from(self.velocities[i].as_ref().expect("same bodies"));
                b.contact_impulses.clone_from(self.impulses[i].as_ref().expect("same bodies"));
            }
        }
    }

    /// The positions of body slot `slot` at the snapshot.
    fn positions(&self, slot: usize) -> &[Vec3] {
        self.positions[slot].as_ref().expect("same bodies")
    }
}

/// The length scale of a step: the bounding-box diagonal of the non-kinematic vertices
/// (1 m when there are none or they coincide).
pub fn scene_scale(bodies: &[Option<Body>]) -> f64 {
    let pts = bodies.iter().flatten().filter(|b| !b.is_kinematic()).flat_map(|b| b.positions.iter());
    match bounding_box(pts) {
        Some((lo, hi)) if (hi - lo).norm() > 0.0 => (hi - lo).norm(),
        _ => 1.0,
    }
}

/// A Newton failure in words (for the `SolverFailed` message).
fn describe(f: &NewtonFailure) -> String {
    match f {
        NewtonFailure::NotConverged(r) => {
            format!("no convergence in {} Newton iterations, last step {:e} m", r.iterations, r.last_step)
        }
        NewtonFailure::LineSearch(r) => format!("the line search found no decrease at iteration {}", r.iterations),
        NewtonFailure::NotFinite(r) => format!("energy or gradient not finite at iteration {}", r.iterations),
        NewtonFailure::Linear(r, e) => format!("linear solve failed at iteration {}: {e:?}", r.iterations),
    }
}
