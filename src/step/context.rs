//! What one substep works on ([`Substep`]: the borrowed scene and workspace and the
//! substep's own quantities), what it reports ([`SubstepReport`]) and how it fails
//! ([`SubstepFailure`]). Its stages are `impl Substep` blocks in `substep.rs` (prescribe,
//! linearise, solve with contact passes, commit) and `friction_round.rs` (friction rounds
//! and the corrector).

use std::collections::HashMap;

use super::{describe, StepFrame, Workspace};
use crate::body::Body;
use crate::contact::{ContactPair, ContactSet, SurfaceCache};
use crate::math::Vec3;
use crate::solver::newton::NewtonFailure;
use crate::system::StepTerms;

/// What one committed substep did.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SubstepReport {
    pub newton_iterations: u32,
    /// Largest component of the last Newton step (m).
    pub last_step: f64,
    pub active_contacts: u32,
    /// m, committed positions, against the mesh (see `contact::constraints::Penetration`).
    pub max_penetration: f64,
    /// Contact points deeper than the tolerance, committed positions.
    pub points_inside: u32,
    /// Wall time of the friction rounds and the corrector (s).
    pub friction_seconds: f64,
    /// Pairs within reach at the last linearisation (see `StepStats::pairs_in_reach`).
    pub pairs_in_reach: u32,
    /// The mechanical energy the substep gained that no force supplied, and its energy
    /// scale (J), when beyond what the check allows (`energy_check.rs`).
    pub energy_gain: Option<(f64, f64)>,
}

/// Why a substep failed, with the Newton iterations it spent.
#[derive(Clone, Debug)]
pub(super) enum SubstepFailure {
    Newton {
        failure: NewtonFailure,
        iterations: u32,
    },
    /// Points still violate by `depth` (m) after every outer pass.
    Penetration {
        depth: f64,
        iterations: u32,
        /// The contact passes it took (see `step::contact_passes`).
        passes: usize,
    },
    /// The friction problem was refused (e.g. a non-finite velocity or operator entry).
    Friction {
        reason: String,
        iterations: u32,
    },
    /// A buffer of the substep could not be allocated (`ErrorKind::OutOfMemory`).
    OutOfMemory {
        error: crate::error::Error,
        iterations: u32,
    },
}

impl From<crate::error::Error> for SubstepFailure {
    fn from(error: crate::error::Error) -> Self {
        SubstepFailure::OutOfMemory { error, iterations: 0 }
    }
}

impl SubstepFailure {
    pub(super) fn iterations(&self) -> u32 {
        match self {
            SubstepFailure::Newton { iterations, .. }
            | SubstepFailure::Penetration { iterations, .. }
            | SubstepFailure::Friction { iterations, .. }
            | SubstepFailure::OutOfMemory { iterations, .. } => *iterations,
        }
    }

    /// The out-of-memory error, when it is one (splitting would not help).
    pub(super) fn out_of_memory(&self) -> Option<crate::error::Error> {
        match self {
            SubstepFailure::OutOfMemory { error, .. } => Some(error.clone()),
            _ => None,
        }
    }

    /// The Newton failure, when it is one.
    pub(super) fn newton(&self) -> Option<&NewtonFailure> {
        match self {
            SubstepFailure::Newton { failure, .. } => Some(failure),
            _ => None,
        }
    }

    /// Whether the host's interrupt poll stopped it (not a reason to split).
    pub(super) fn interrupted(&self) -> bool {
        matches!(self, SubstepFailure::Newton { failure: NewtonFailure::Interrupted(_), .. })
    }

    pub(super) fn describe(&self) -> String {
        match self {
            SubstepFailure::Newton { failure, .. } => describe(failure),
            SubstepFailure::Penetration { depth, passes, .. } => {
                format!("points still penetrate by {depth:e} m after {passes} contact passes")
            }
            SubstepFailure::Friction { reason, .. } => format!("the friction problem was refused: {reason}"),
            SubstepFailure::OutOfMemory { error, .. } => error.message().to_string(),
        }
    }
}

/// Everything one substep works on: the borrowed scene and workspace, and the substep's
/// own quantities, filled in stage by stage.
pub(super) struct Substep<'a> {
    pub(super) bodies: &'a mut [Option<Body>],
    pub(super) contacts: &'a mut [ContactPair],
    pub(super) surfaces: &'a mut SurfaceCache,
    pub(super) work: &'a mut Workspace,
    pub(super) frame: &'a StepFrame<'a>,
    /// The substep's length (s).
    pub(super) h: f64,
    /// The length tolerance (m): settings.tolerance x the step's scale.
    pub(super) tol_len: f64,
    /// The Newton step tolerance (m): see [`newton_step_tolerance`].
    pub(super) step_tol: f64,
    /// The force scale of the problem (N).
    pub(super) force_scale: f64,
    /// The force scale of the barrier's floor (N): see `targets::ForceScales::barrier`.
    pub(super) barrier_scale: f64,
    /// Per body slot: every vertex, animated ones at their end-of-substep positions, the
    /// others at the latest solution.
    pub(super) config: Vec<Vec<Vec3>>,
    pub(super) terms: StepTerms,
    /// The inertial target before any friction force was added.
    pub(super) base_x_ref: Vec<f64>,
    /// Outer-pass search margins per pair (m).
    pub(super) margins: Vec<f64>,
    /// The contact constraints and their multipliers (N).
    pub(super) set: ContactSet,
    pub(super) lambda: Vec<f64>,
    /// Whether any pair has friction.
    pub(super) has_friction: bool,
    /// Friction acting as a force in the solve (world axes, N) by (pair, point).
    pub(super) forwarded: HashMap<(u32, u32, (u8, u32)), Vec3>,
    /// The impulses (N s) that friction force gives each (body slot, vertex) over the
    /// substep, through the velocity map it acts by: reported with the contact impulses.
    pub(super) friction_in_solve: Vec<(u32, u32, Vec3)>,
    /// Per (pair, point): the mesh triangles closest to it at this substep's linearisations
    /// so far (see `Guarding::held`).
    pub(super) held: HashMap<(u32, u32), Vec<u32>>,
    /// The unknowns: 3 per free node (m).
    pub(super) x: Vec<f64>,
    /// Solves so far ([`Substep::solve_with_contact_passes`] calls): those after the first
    /// re-solve from a solution under a changed friction force.
    pub(super) solves: u32,
    /// How far the last solve moved the unknowns (m, largest coordinate): within the step
    /// tolerance, the friction it solved under was already in balance.
    pub(super) moved: f64,
    pub(super) report: SubstepReport,
}
