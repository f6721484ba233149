//! One time step, in stages (docs/DESIGN.md Sec. 1). [`Stepper`] holds the step's scratch (the
//! assembly, the Hessian, the Cholesky factor and the solvers' buffers); the world's state
//! (bodies, contact pairs) is borrowed for the step as a [`Scene`]. One substep runs these
//! stages over one `context::Substep`:
//!
//! | stage | function | module |
//! |---|---|---|
//! | prescribe: animated vertices at their end-of-substep positions (linear in time over the step, exact at its end) | `targets::prescribe` | `targets.rs` |
//! | inertial target `xhat = x0 + h v0 + h^2 (g + f / m)`, damping | `targets::inertial_target` | `targets.rs` |
//! | linearise contacts at x0; carried friction transported to the new frames as a force | `Substep::linearise_contacts` | `substep.rs` |
//! | solve: interior-point Newton under the constraints, outer passes re-linearise where points newly violate | `Substep::solve_with_contact_passes` | `substep.rs` |
//! | friction round: tangential polar projection with the Delassus operator through the step's Newton matrix, `friction_iterations` rounds (`friction_round::FrictionRound`) | `Substep::friction_round` | `friction_round.rs` |
//! | corrector `x = x0 + h (v + H^-1 J^T dr / h)`, else one more solve with friction as a force | `Substep::correct` | `friction_round.rs` |
//! | commit: contact memory, impulses, `x`, `v = (x - x0) / h` | `Substep::commit` | `substep.rs` |
//!
//! On failure a substep is rolled back and split in two halves (bounded depth), else the
//! step reports `SolverFailed` with the world unchanged. The quasi-static solve is in
//! `quasi_static.rs`.

mod context;
mod energy_check;
mod friction_round;
mod quasi_static;
mod start;
mod substep;
mod targets;
#[cfg(test)]
mod tests;

use std::time::Instant;

use crate::body::{Body, BodyState};
use crate::contact::{ContactPair, PairMemory, SurfaceCache};
use crate::error::{Error, ErrorKind, Result};
use crate::friction::ConeKind;
use crate::math::{bounding_box, Vec3};
use crate::parallel::Executor;
use crate::solver::interior_point::InteriorPointWorkspace;
use crate::solver::newton::{NewtonFailure, NewtonWorkspace};
use crate::solver::{BlockSparseMatrix, SparseCholesky};
use crate::system::Assembly;

use context::Substep;

/// The shortest step honoured (s). Velocities are `(x - x0) / dt` from f64 positions, so
/// they resolve no better than `2.2e-16 x |x| / dt`: 2.2e-7 m/s per metre of coordinate at
/// 1e-9 s, and 0.2 m/s at 1e-15 s. There is no upper bound: a step whose positions,
/// velocities or impulses a float cannot hold fails instead (see `check_representable`).
pub const MIN_DT: f64 = 1e-9;

/// Test hook, not API: when set, the next step (of any world) panics inside, on the world's
/// thread or pool, as a bug would (to test the panic boundary; one atomic load per step).
#[doc(hidden)]
pub static INJECT_PANIC: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// How many times a step may be halved (up to 2^depth substeps).
pub const MAX_SPLIT_DEPTH: u32 = 5;

/// Above this many friction contacts the friction round uses the lumped Delassus operator
/// instead of the one through the step's Newton matrix.
pub const NEWTON_DELASSUS_MAX_CONTACTS: usize = 256;
/// ... and above this much work for it (multiply-adds: 3 triangular solves per contact,
/// each about the factor's nonzero count, and forming W from them, see
/// `friction::contact_space::DelassusWork`; 3e8 is some 0.1 s on one core).
pub const NEWTON_DELASSUS_MAX_WORK: f64 = 3e8;

/// A multiplier below this fraction of the step's force scale carries no contact (friction
/// skips it; the active_contacts stat does not count it).
pub const NEGLIGIBLE_MULTIPLIER: f64 = 1e-6;

/// Outer contact passes per substep (re-linearisations when points newly violate).
pub const MAX_CONTACT_PASSES: usize = 5;

/// Outer contact passes per substep of a scene with a self pair or a two-sided sheet: a
/// folding sheet or a coiling rope brings new parts of itself within reach pass after pass
/// (the rope of tests/self_contact.rs settles within 12, not within 5). Other scenes keep
/// [`MAX_CONTACT_PASSES`], and their results.
pub const SHEET_CONTACT_PASSES: usize = 12;

/// The outer contact passes a substep may take with these pairs.
pub fn contact_passes(pairs: &[crate::contact::ContactPair]) -> usize {
    match pairs.iter().any(|p| p.is_self() || p.half_thickness > 0.0) {
        true => SHEET_CONTACT_PASSES,
        false => MAX_CONTACT_PASSES,
    }
}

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
    /// m: max over every contact point of every pair (a solid point body's interior
    /// vertices included) and over the midpoints of the point body's surface edges between
    /// contact points inside by more than a tenth of the edge's length (two bodies whose
    /// edges cross have no vertex inside) of max(0, offset - d), d the signed distance to the surface mesh (pseudo-normal sign), committed
    /// positions, whatever the surface model; points beside an open edge of a mesh do not
    /// count.
    pub max_penetration: f64,
    /// Contact points (interior vertices included) deeper than the length tolerance by that
    /// measure, committed positions: the points that left through the surface's inside.
    /// A substep that ends with any fails (`SolverFailed` once it cannot be split further),
    /// so a successful step reports 0. Rust-side only.
    pub points_inside: u32,
    /// Wall time of the last step, all attempts (s).
    pub seconds: f64,
    /// Of which the friction round (frames, Delassus, projections, corrector), committed
    /// substeps (s). Rust-side only.
    pub friction_seconds: f64,
    /// Contact surfaces whose search structure was rebuilt because their body moved, all
    /// attempts (a surface shared by several pairs counts once per move; a rigid body's,
    /// kept in its own frame, never). Rust-side only.
    pub surface_rebuilds: u32,
    /// Declared pairs whose bodies were within reach of each other at the last
    /// linearisation of the last substep (the broadphase's survivors: the only pairs
    /// queried). Rust-side only.
    pub pairs_in_reach: u32,
    /// J: the most mechanical energy a substep of the last step gained that no force
    /// supplied (0 when none did beyond `ENERGY_GAIN` of its energy scale, or when the
    /// check does not apply: an animated vertex or a kinematic body moved, or points
    /// started inside). Contact gone wrong (docs/known-issues.md KI-ENERGY-GAIN); the
    /// step also logs a warning. Rust-side only; not saved (0 after a restore).
    pub energy_gain: f64,
}

/// The world's state a step advances, borrowed for the step.
pub struct Scene<'a> {
    /// Body slots; `None` where a body was removed.
    pub bodies: &'a mut [Option<Body>],
    /// Declared contact pairs, in declaration order.
    pub contacts: &'a mut [ContactPair],
    /// Their surfaces (not state: rebuilt from the bodies after a panic).
    pub surfaces: &'a mut SurfaceCache,
}

/// The step's scratch, kept between steps: the assembly for the current topology, the
/// Hessian with its pattern, the Cholesky factor (and its symbolic analysis) and the
/// solvers' buffers. Nothing in it is state: a fresh one gives the same results.
pub struct Stepper {
    /// The topology version the assembly was built for (`None`: not built).
    built_for: Option<u64>,
    work: Workspace,
    /// Messages of the last step for the host's log (collected on the pool, delivered by
    /// the caller on its own thread).
    pub(crate) log: crate::log::LogBuffer,
}

/// The buffers one substep works in (split out of [`Stepper`] so a substep can borrow
/// them while the stepper's bookkeeping stays apart).
pub(crate) struct Workspace {
    pub(crate) assembly: Assembly,
    pub(crate) matrix: BlockSparseMatrix,
    pub(crate) chol: SparseCholesky,
    pub(crate) newton: NewtonWorkspace,
    pub(crate) interior: InteriorPointWorkspace,
    /// The dense blocks of the Delassus operator through the Newton matrix (room kept).
    pub(crate) delassus: Vec<crate::math::Mat3>,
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
                delassus: Vec::new(),
            },
            log: crate::log::LogBuffer::default(),
        }
    }

    /// Installs the host's interrupt poll for the following solves (polled once per
    /// Newton iteration).
    pub fn set_interrupt(&mut self, interrupt: &crate::interrupt::Interrupt) {
        self.work.newton.interrupt = interrupt.clone();
        self.work.interior.interrupt = interrupt.clone();
    }

    /// Bytes held by the numeric Cholesky factor of the last solve (0 before the first).
    pub fn factor_bytes(&self) -> usize {
        self.work.chol.factor_bytes()
    }

    /// The Cholesky factor's cumulative work (since this stepper was made).
    pub fn solver_counts(&self) -> crate::solver::SolverCounts {
        self.work.chol.counts()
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
        if !(dt.is_finite() && dt >= MIN_DT) {
            return Err(Error::invalid_argument(format!(
                "dt = {dt:e} s must be finite and at least {MIN_DT:e} s (below it velocities, (x - x0) / dt, \
                 keep too few digits of the positions)"
            )));
        }
        let started = Instant::now();
        self.work.chol.kernels = pool.dense_kernels();
        let Scene { bodies, contacts, surfaces } = scene;
        let rebuilds_before = surfaces.rebuilds();
        // the first allocation of the step, before anything changes
        let snapshot = Snapshot::take(bodies, contacts)?;
        for b in bodies.iter_mut().flatten() {
            b.state.contact_impulses.iter_mut().for_each(|r| *r = Vec3::zeros());
        }
        let mut stats = StepStats::default();
        let frame = StepFrame { settings, start: &snapshot, dt, scale: scene_scale(bodies) };
        let whole = Span { t0: 0.0, t1: dt, depth: 0 };
        // A 1-thread world whose factor is supernodal runs the whole step on its dense-kernel
        // thread: one hand-off per step instead of one per kernel call (each costs a sleeping
        // thread's wake-up, about 0.1 ms here). Not with an interrupt poll installed: that is
        // called on the calling thread (docs/API.md). Results do not depend on the thread.
        let kernels = pool.dense_kernels();
        let on_kernel_thread =
            pool.threads() == 1 && self.work.chol.is_supernodal() && !self.work.interior.interrupt.is_set();
        // A panic inside must not leave the world half-stepped: caught here, rolled back below.
        let mut body = || {
            pool.install(|| {
                crate::panic::catch(|| {
                    if INJECT_PANIC.swap(false, std::sync::atomic::Ordering::Relaxed) {
                        panic!("a panic injected for a test");
                    }
                    self.advance(Scene { bodies, contacts, surfaces }, &frame, whole, topology, &mut stats)
                })
                .unwrap_or_else(|text| Err(Error::internal(format!("{text} (inside the step)"))))
            })
        };
        let result = if on_kernel_thread { kernels.run(body) } else { body() };
        stats.surface_rebuilds = (surfaces.rebuilds() - rebuilds_before).min(u32::MAX as u64) as u32;
        // a step whose result a float cannot hold is refused like one that did not converge
        let result = result.and_then(|()| check_representable(bodies, contacts, dt));
        match result {
            Ok(()) => {
                stats.seconds = started.elapsed().as_secs_f64();
                Ok(stats)
            }
            Err(e) => {
                snapshot.restore(bodies, contacts);
                if e.kind == ErrorKind::Internal {
                    // the workspace may hold a half-updated state: start afresh next time
                    // (keeping the messages collected so far)
                    let log = std::mem::take(&mut self.log);
                    *self = Stepper::new();
                    self.log = log;
                    // and so may a surface: a panic inside its rebuild leaves the new
                    // positions with the old search structure, and the next update to the
                    // same positions would skip the rebuild. The cache is not state: rebuilt
                    // from the bodies' rest shapes, it gives the same results.
                    if let Err(reason) = surfaces.rebuild(bodies) {
                        return Err(Error::internal(format!("{}; {reason}", e.message())));
                    }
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
        let Scene { bodies, contacts, surfaces } = scene;
        let before = if span.depth < MAX_SPLIT_DEPTH { Some(Snapshot::take(bodies, contacts)?) } else { None };
        self.ensure_assembly(bodies, topology)?;
        match Substep::run(Scene { bodies, contacts, surfaces }, &mut self.work, frame, span) {
            Ok(report) => {
                stats.newton_iterations += report.newton_iterations;
                stats.substeps += 1;
                stats.newton_step = report.last_step / frame.scale;
                stats.active_contacts = report.active_contacts;
                stats.max_penetration = report.max_penetration;
                stats.points_inside = report.points_inside;
                stats.friction_seconds += report.friction_seconds;
                stats.pairs_in_reach = report.pairs_in_reach;
                if let Some((gain, scale)) = report.energy_gain {
                    stats.energy_gain = stats.energy_gain.max(gain);
                    self.log.push(crate::log::Level::Warning, || {
                        format!(
                            "substep [{}, {}] s of a {} s step: the bodies gained {gain:e} J of mechanical energy that \
                             no force supplied ({:.0}% of its energy scale, {scale:e} J): contact gone wrong \
                             (docs/known-issues.md KI-ENERGY-GAIN)",
                            span.t0,
                            span.t1,
                            frame.dt,
                            100.0 * gain / scale
                        )
                    });
                }
                Ok(())
            }
            Err(failure) => {
                stats.newton_iterations += failure.iterations();
                if let Some(e) = failure.newton().and_then(out_of_memory).or_else(|| failure.out_of_memory()) {
                    return Err(e); // the caller rolls the whole step back
                }
                if failure.interrupted() {
                    // the host asked to stop: no split, the caller rolls the whole step back
                    return Err(Error::interrupted(format!(
                        "the interrupt callback stopped the step in substep [{}, {}] s after {} Newton iterations; \
                         the world is unchanged",
                        span.t0, span.t1, stats.newton_iterations
                    )));
                }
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
                self.log.push(crate::log::Level::Warning, || {
                    format!(
                        "substep split: [{}, {}] s of a {} s step failed ({}); retrying as two substeps of {} s \
                         (split depth {depth} of {MAX_SPLIT_DEPTH})",
                        span.t0,
                        span.t1,
                        frame.dt,
                        failure.describe(),
                        mid - span.t0
                    )
                });
                let first = Span { t0: span.t0, t1: mid, depth };
                self.advance(Scene { bodies, contacts, surfaces }, frame, first, topology, stats)?;
                let second = Span { t0: mid, t1: span.t1, depth };
                self.advance(Scene { bodies, contacts, surfaces }, frame, second, topology, stats)
            }
        }
    }

    /// Rebuilds the assembly (node numbering, element stencils, matrix pattern) when the
    /// unknowns changed; the Cholesky and solver buffers are kept. `OutOfMemory` (rebuilt
    /// again next time) when the node numbering, the element list, the matrix or the
    /// solvers' vectors do not fit.
    fn ensure_assembly(&mut self, bodies: &[Option<Body>], topology: u64) -> Result<()> {
        if self.built_for == Some(topology) {
            return Ok(());
        }
        self.work.assembly = Assembly::try_new(bodies)?;
        self.work.matrix = self.work.assembly.try_new_matrix()?;
        // the solvers' vectors of O(unknowns), so a solve allocates none of them
        let n = self.work.assembly.dofs.unknown_count();
        self.work.newton.reserve(n)?;
        self.work.interior.reserve(n)?;
        self.built_for = Some(topology);
        Ok(())
    }
}

/// The state a failed step restores: every body's [`crate::body::BodyState`] and every
/// pair's contact memory.
struct Snapshot {
    /// Per pair.
    memory: Vec<PairMemory>,
    /// Per body slot.
    bodies: Vec<Option<BodyState>>,
}

impl Snapshot {
    /// Copies of the state; `OutOfMemory` (nothing changed) when they do not fit.
    fn take(bodies: &[Option<Body>], contacts: &[ContactPair]) -> Result<Snapshot> {
        use crate::alloc::vec_with_capacity;
        let mut memory = vec_with_capacity(contacts.len(), "the step's snapshot of the contact memory")?;
        for c in contacts {
            memory.push(c.memory.try_clone()?);
        }
        let mut states = vec_with_capacity(bodies.len(), "the step's snapshot of the bodies")?;
        for b in bodies {
            states.push(b.as_ref().map(|b| b.state.try_clone()).transpose()?);
        }
        Ok(Snapshot { memory, bodies: states })
    }

    /// Puts the copies back, moving them (no allocation: a rollback cannot fail).
    fn restore(self, bodies: &mut [Option<Body>], contacts: &mut [ContactPair]) {
        let Snapshot { memory, bodies: states } = self;
        for (c, m) in contacts.iter_mut().zip(memory) {
            c.memory = m;
        }
        for (b, state) in bodies.iter_mut().zip(states) {
            if let Some(b) = b {
                b.state = state.expect("same bodies");
            }
        }
    }

    /// The positions of body slot `slot` at the snapshot.
    fn positions(&self, slot: usize) -> &[Vec3] {
        &self.bodies[slot].as_ref().expect("same bodies").positions
    }
}

/// Refuses (`SolverFailed`) a step that leaves a position, velocity, contact impulse,
/// multiplier or carried friction force that is not finite or beyond float range
/// (|value| > f32::MAX, read back as inf through the C API). The message names the body,
/// the vertex and the value.
fn check_representable(bodies: &[Option<Body>], contacts: &[ContactPair], dt: f64) -> Result<()> {
    let fits = crate::body::state::fits_f32;
    for (slot, body) in bodies.iter().enumerate() {
        let Some(body) = body else { continue };
        if let Some((what, unit, v, p)) = body.state.first_unrepresentable() {
            return Err(Error::solver_failed(format!(
                "the step of dt = {dt:e} s would leave body slot {slot} vertex {v} with {what} ({:e}, {:e}, {:e}) \
                 {unit}, beyond float range; the world is unchanged",
                p.x, p.y, p.z
            )));
        }
    }
    for (p, pair) in contacts.iter().enumerate() {
        for (point, m) in pair.memory.iter() {
            for (slot, row) in m.rows().enumerate() {
                let kind = if slot == 0 { String::new() } else { format!("guard {slot} ") };
                let force = row.friction.map_or(Vec3::zeros(), |f| f.force);
                if !(fits(row.multiplier) && force.iter().all(|&c| fits(c))) {
                    return Err(Error::solver_failed(format!(
                        "the step of dt = {dt:e} s would leave contact pair {p} point {point} with {kind}multiplier \
                         {:e} N and {kind}friction force {:e} N, beyond float range; the world is unchanged",
                        row.multiplier,
                        force.norm()
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The length scale of a step: the bounding-box diagonal of the non-kinematic vertices
/// (1 m when there are none or they coincide).
pub fn scene_scale(bodies: &[Option<Body>]) -> f64 {
    let pts = bodies.iter().flatten().filter(|b| !b.is_kinematic()).flat_map(|b| b.state.positions.iter());
    match bounding_box(pts) {
        Some((lo, hi)) if (hi - lo).norm() > 0.0 => (hi - lo).norm(),
        _ => 1.0,
    }
}

/// The `OutOfMemory` error of a solve whose factorisation could not be allocated (`None`
/// for any other failure): splitting the step would not help, so it is reported at once.
fn out_of_memory(f: &NewtonFailure) -> Option<Error> {
    let NewtonFailure::Linear(_, crate::solver::CholeskyError::OutOfMemory(bytes)) = f else { return None };
    let size = bytes.map_or(String::new(), |b| format!(" of {b} bytes ({:.3} GiB)", b as f64 / (1u64 << 30) as f64));
    Some(Error::out_of_memory(format!(
        "out of memory: the sparse Cholesky factor of the step's Newton matrix{size} could not be allocated; \
         the world is unchanged"
    )))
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
        NewtonFailure::Interrupted(r) => {
            format!("stopped by the interrupt callback after {} Newton iterations", r.iterations)
        }
    }
}
