//! One time step, in stages (DESIGN Sec. 1):
//!
//! 1. **prescribe**: animated vertices get the position they must reach at the end of the
//!    substep (linear in time over the whole step, exact at its end);
//! 2. **assemble**: node numbering, element stencils and the Hessian pattern, rebuilt only
//!    when the unknowns or the contact couplings change ([`crate::system::Assembly`]);
//! 3. **contact**: each pair's surface moved to x0, constraints linearised there
//!    ([`crate::contact`]); carried friction transported to the new frames and applied as
//!    a force ([`crate::friction::forwarding`]);
//! 4. **solve**: minimise the incremental potential under the constraints (interior point,
//!    [`crate::solver`]); outer passes re-linearise when points newly violate;
//! 5. **friction**: tangential polar projection on the active contacts with the step's
//!    implicit Delassus operator ([`crate::friction`]); `friction_iterations` rounds;
//! 6. **commit**: the corrector, `x = x0 + h v`, impulses, stats;
//!
//! and on failure: roll back, split the step in two halves (bounded depth), else report
//! `SolverFailed` with the world unchanged.

use std::time::Instant;

use crate::body::{Body, BodyKind};
use crate::error::{Error, Result};
use crate::math::{bounding_box, Vec3};
use std::collections::HashMap;

use crate::contact;
use crate::friction::contact_jacobian::{self, FrictionContact};
use crate::friction::forwarding;
use crate::solver::interior_point::{minimize_constrained, InteriorPointSettings, InteriorPointWorkspace};
use crate::solver::newton::{minimize, NewtonFailure, NewtonReport, NewtonSettings, NewtonWorkspace, Objective};
use crate::solver::{BlockSparseMatrix, SparseCholesky};
use crate::system::{Assembly, IncrementalPotential, StepTerms};
use crate::world::World;

/// How many times a step may be halved (up to 2^depth substeps).
pub const MAX_SPLIT_DEPTH: u32 = 5;

/// What a step keeps between steps: the assembly for the current topology, the matrix,
/// and the Cholesky factor's symbolic analysis.
pub struct StepCache {
    pub(crate) version: u64,
    pub(crate) assembly: Assembly,
    pub(crate) matrix: BlockSparseMatrix,
    pub(crate) chol: SparseCholesky,
    pub(crate) newton: NewtonWorkspace,
    pub(crate) interior: InteriorPointWorkspace,
}

/// Above this many friction contacts the friction stage uses the lumped Delassus operator.
pub const IMPLICIT_DELASSUS_MAX_CONTACTS: usize = 256;
/// ... and above this much work for it (3 solves per contact, each about the factor's
/// nonzero count in multiply-adds; 3e8 is some 0.1 s on one core).
pub const IMPLICIT_DELASSUS_MAX_WORK: f64 = 3e8;

/// A multiplier below this fraction of the step's force scale carries no contact (friction
/// skips it; the active_contacts stat does not count it).
pub const NEGLIGIBLE_MULTIPLIER: f64 = 1e-6;

/// Outer contact passes per substep (re-linearisations when points newly violate).
pub const MAX_CONTACT_PASSES: usize = 5;

/// What one committed substep did.
#[derive(Clone, Copy, Debug, Default)]
pub struct SubstepReport {
    pub newton_iterations: u32,
    /// Largest component of the last Newton step (m).
    pub last_step: f64,
    pub active_contacts: u32,
    /// m, committed positions.
    pub max_penetration: f64,
    /// Wall time of the friction stage (s).
    pub friction_seconds: f64,
}

/// Why a substep failed (with the Newton iterations it spent).
#[derive(Clone, Debug)]
pub enum SubstepFailure {
    Newton(NewtonFailure, u32),
    /// Points still violate by this much (m) after every outer pass.
    Penetration(f64, u32),
    /// The friction problem was refused (e.g. a non-finite velocity or operator entry).
    Friction(String, u32),
}

impl SubstepFailure {
    fn iterations(&self) -> u32 {
        match self {
            SubstepFailure::Newton(_, k) | SubstepFailure::Penetration(_, k) | SubstepFailure::Friction(_, k) => *k,
        }
    }
    fn describe(&self) -> String {
        match self {
            SubstepFailure::Newton(f, _) => describe(f),
            SubstepFailure::Penetration(d, _) => {
                format!("points still penetrate by {d:e} m after {MAX_CONTACT_PASSES} contact passes")
            }
            SubstepFailure::Friction(why, _) => format!("the friction problem was refused: {why}"),
        }
    }
}

/// The dynamic state a failed step restores.
struct Snapshot {
    warm: Vec<std::collections::HashMap<u32, f64>>,
    carried: Vec<std::collections::HashMap<u32, forwarding::Carried>>,
    positions: Vec<Option<Vec<Vec3>>>,
    velocities: Vec<Option<Vec<Vec3>>>,
    impulses: Vec<Option<Vec<Vec3>>>,
}

impl Snapshot {
    fn take(bodies: &[Option<Body>], contacts: &[crate::contact::ContactPair]) -> Snapshot {
        Snapshot {
            warm: contacts.iter().map(|c| c.warm.clone()).collect(),
            carried: contacts.iter().map(|c| c.carried.clone()).collect(),
            positions: bodies.iter().map(|b| b.as_ref().map(|b| b.positions.clone())).collect(),
            velocities: bodies.iter().map(|b| b.as_ref().map(|b| b.velocities.clone())).collect(),
            impulses: bodies.iter().map(|b| b.as_ref().map(|b| b.contact_impulses.clone())).collect(),
        }
    }
    fn restore(&self, bodies: &mut [Option<Body>], contacts: &mut [crate::contact::ContactPair]) {
        for ((c, w), f) in contacts.iter_mut().zip(&self.warm).zip(&self.carried) {
            c.warm.clone_from(w);
            c.carried.clone_from(f);
        }
        for (i, b) in bodies.iter_mut().enumerate() {
            if let Some(b) = b {
                b.positions.clone_from(self.positions[i].as_ref().expect("same bodies"));
                b.velocities.clone_from(self.velocities[i].as_ref().expect("same bodies"));
                b.contact_impulses.clone_from(self.impulses[i].as_ref().expect("same bodies"));
            }
        }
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

/// Where animated vertex `k` of `body` must be at time `t` of a step of length `dt` that
/// started at `start`: linear, and exactly the target at `t = dt`.
#[inline]
fn prescribed(start: &Vec3, target: &Vec3, t: f64, dt: f64) -> Vec3 {
    if t >= dt {
        *target
    } else {
        start + (target - start) * (t / dt)
    }
}

impl World {
    /// Advances the world by `dt` seconds (> 0, finite). On failure the world is unchanged.
    pub fn step(&mut self, dt: f64) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid_argument(format!("dt = {dt} must be finite and > 0")));
        }
        let started = Instant::now();
        let snapshot = Snapshot::take(&self.bodies, &self.contacts);
        for b in self.bodies.iter_mut().flatten() {
            b.contact_impulses.iter_mut().for_each(|r| *r = Vec3::zeros());
        }
        let mut stats = crate::world::StepStats::default();
        let scale = scene_scale(&self.bodies);
        let pool = self.pool.clone();
        // A panic inside must not leave the world half-stepped: caught here, rolled back below.
        let result = pool.install(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                self.advance(&snapshot, 0.0, dt, dt, 0, scale, &mut stats)
            }))
            .unwrap_or_else(|payload| {
                Err(Error::internal(format!("panic inside the step: {}", crate::error::panic_text(&*payload))))
            })
        });
        match result {
            Ok(()) => {
                stats.seconds = started.elapsed().as_secs_f64();
                self.stats = stats;
                Ok(())
            }
            Err(e) => {
                snapshot.restore(&mut self.bodies, &mut self.contacts);
                if e.kind == crate::error::ErrorKind::Internal {
                    // the step cache may hold a half-updated state: rebuild it next time
                    self.cache = None;
                }
                Err(e)
            }
        }
    }

    /// Advances from step time `t0` to `t1` (of a step of length `dt`), splitting on failure.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &mut self,
        start: &Snapshot,
        t0: f64,
        t1: f64,
        dt: f64,
        depth: u32,
        scale: f64,
        stats: &mut crate::world::StepStats,
    ) -> Result<()> {
        let before = if depth < MAX_SPLIT_DEPTH { Some(Snapshot::take(&self.bodies, &self.contacts)) } else { None };
        match self.substep(start, t1 - t0, t1, dt, scale) {
            Ok(report) => {
                stats.newton_iterations += report.newton_iterations;
                stats.substeps += 1;
                stats.residual = report.last_step / scale;
                stats.active_contacts = report.active_contacts;
                stats.max_penetration = report.max_penetration;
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
                before.restore(&mut self.bodies, &mut self.contacts);
                let mid = 0.5 * (t0 + t1);
                self.advance(start, t0, mid, dt, depth + 1, scale, stats)?;
                self.advance(start, mid, t1, dt, depth + 1, scale, stats)
            }
        }
    }

    /// Rebuilds the step cache (node numbering, element stencils, matrix pattern) when the
    /// unknowns changed; the Cholesky and Newton workspaces are kept.
    fn ensure_cache(&mut self) {
        if self.cache.as_ref().map(|c| c.version) == Some(self.topology_version) {
            return;
        }
        let assembly = Assembly::new(&self.bodies);
        let matrix = assembly.new_matrix();
        let (chol, newton, interior) = match self.cache.take() {
            Some(c) => (c.chol, c.newton, c.interior),
            None => Default::default(),
        };
        self.cache = Some(StepCache { version: self.topology_version, assembly, matrix, chol, newton, interior });
    }

    /// One backward Euler substep of length `h` ending at step time `t_end`.
    fn substep(
        &mut self,
        start: &Snapshot,
        h: f64,
        t_end: f64,
        dt: f64,
        scale: f64,
    ) -> std::result::Result<SubstepReport, SubstepFailure> {
        self.ensure_cache();
        let mut cache = self.cache.take().expect("cache present");
        let result = self.solve_substep(&mut cache, start, h, t_end, dt, scale);
        self.cache = Some(cache);
        result
    }

    fn solve_substep(
        &mut self,
        cache: &mut StepCache,
        start: &Snapshot,
        h: f64,
        t_end: f64,
        dt: f64,
        scale: f64,
    ) -> std::result::Result<SubstepReport, SubstepFailure> {
        let World { bodies, contacts, settings, .. } = self;
        let asm = &mut cache.assembly;
        let gravity = settings.gravity;
        let tol_len = settings.tolerance * scale;
        // prescribe: the configuration buffer holds every vertex; animated ones at their
        // end-of-substep positions.
        let mut config: Vec<Vec<Vec3>> = Vec::with_capacity(bodies.len());
        for (slot, body) in bodies.iter().enumerate() {
            let Some(body) = body else {
                config.push(Vec::new());
                continue;
            };
            let mut c = body.positions.clone();
            let step_start = start.positions[slot].as_ref().expect("same bodies");
            for (&v, target) in body.animated.vertices.iter().zip(&body.animated.targets) {
                c[v as usize] = prescribed(&step_start[v as usize], target, t_end, dt);
            }
            config.push(c);
        }
        // the inertial target xhat = x0 + h v0 + h^2 (g + f / m), and the force scale
        let n = asm.node_count();
        let mut x_ref = vec![0.0; 3 * n];
        let mut force_scale = 0.0;
        for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
            let body = bodies[s as usize].as_ref().expect("live body");
            let m = asm.node_mass[node];
            let f = body.external_forces.as_ref().map_or(Vec3::zeros(), |f| f[v as usize]);
            let v0 = body.velocities[v as usize];
            let xhat = body.positions[v as usize] + h * v0 + h * h * (gravity + f / m);
            x_ref[3 * node..3 * node + 3].copy_from_slice(xhat.as_slice());
            force_scale += m * (gravity.norm() + v0.norm() / h) + f.norm();
        }
        let force_scale = force_scale.max(1e-12);
        let damped = bodies.iter().flatten().any(|b| matches!(&b.kind, BodyKind::Solid(s) if s.params.damping > 0.0));
        let x0: Vec<Vec<Vec3>> =
            bodies.iter().map(|b| b.as_ref().map_or(Vec::new(), |b| b.positions.clone())).collect();
        let damping = if damped { damping_terms(bodies, asm, &x0, h) } else { Vec::new() };
        let mut terms = StepTerms { h, inertia: true, x_ref, force: Vec::new(), damping, x0 };
        let newton_settings =
            NewtonSettings { max_iterations: settings.max_iterations, step_tolerance: tol_len, ..Default::default() };
        let ip_settings = InteriorPointSettings {
            max_iterations: settings.max_iterations,
            step_tolerance: tol_len,
            force_scale,
            armijo: newton_settings.armijo,
            max_halvings: newton_settings.max_halvings,
        };
        // contact: how far each body can move in the substep widens the search
        let reach: Vec<f64> = bodies
            .iter()
            .enumerate()
            .map(|(slot, b)| {
                b.as_ref().map_or(0.0, |b| {
                    b.positions.iter().zip(&b.velocities).zip(&config[slot]).fold(0.0f64, |r, ((x, v), e)| {
                        r.max((h * v).norm() + h * h * gravity.norm()).max((e - x).norm())
                    })
                })
            })
            .collect();
        let margins: Vec<f64> = contacts
            .iter()
            .map(|c| reach[c.surface_body.index as usize] + reach[c.point_body.index as usize] + tol_len)
            .collect();
        let mut set = contact::constraints::linearize(contacts, bodies, &asm.dofs, &terms.x0, &config, &margins);
        if asm.set_extra_stencils(set.stencils()) {
            cache.matrix = asm.new_matrix();
        }
        // friction carried from the last step, transported to the frames at x0, acts as an
        // external force on the nodes (the forwarded impulse over h)
        let has_friction = contacts.iter().any(|c| c.params.friction > 0.0);
        let base_x_ref = terms.x_ref.clone();
        let mut forwarded: HashMap<(u32, u32), Vec3> = HashMap::new();
        if has_friction {
            let (per_row, node_force) = forwarding::transported_forces(&set, contacts, &terms.x0, &asm.dofs);
            for (row, f) in set.rows.iter().zip(per_row) {
                if let Some(f) = f {
                    forwarded.insert((row.pair, row.point), f);
                }
            }
            add_node_forces(&mut terms.x_ref, &base_x_ref, &node_force, &asm.node_mass, h);
        }
        let mut x = terms.x_ref.clone();
        // Start from xhat (the answer in free flight); with contact constraints, or where
        // xhat is outside the energy's domain (an inverted classic neo-Hookean element),
        // from x0, which satisfies the constraints linearised there.
        {
            let mut objective =
                IncrementalPotential { bodies, asm, terms: &terms, config: &mut config, projected: true };
            if !set.is_empty() || !objective.energy(&x).is_finite() {
                for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
                    let p = bodies[s as usize].as_ref().expect("live").positions[v as usize];
                    x[3 * node..3 * node + 3].copy_from_slice(p.as_slice());
                }
            }
        }
        let mut report = SubstepReport::default();
        let mut lambda: Vec<f64> =
            set.rows.iter().map(|r| contacts[r.pair as usize].warm.get(&r.point).copied().unwrap_or(0.0)).collect();
        // `friction`: the outcome of the last friction stage, its impulses in the solved
        // positions (through the corrector, or as forces in a final solve).
        let mut friction: Option<FrictionOutcome> = None;
        let mut resolve_with: Option<FrictionOutcome> = None;
        let mut round = 0;
        loop {
            // solve: elasticity + inertia + forwarded friction, under the contact constraints
            for pass in 0..MAX_CONTACT_PASSES {
                let mut objective =
                    IncrementalPotential { bodies, asm, terms: &terms, config: &mut config, projected: true };
                let result = if set.is_empty() {
                    minimize(
                        &mut objective,
                        &mut x,
                        &mut cache.matrix,
                        &mut cache.chol,
                        &mut cache.newton,
                        &newton_settings,
                    )
                } else {
                    minimize_constrained(
                        &mut objective,
                        &set.linear,
                        &mut x,
                        &mut lambda,
                        &mut cache.matrix,
                        &mut cache.chol,
                        &mut cache.interior,
                        &ip_settings,
                    )
                    .map(|r| r.newton)
                };
                let r = result.map_err(|f| {
                    report.newton_iterations += f.report().iterations;
                    SubstepFailure::Newton(f, report.newton_iterations)
                })?;
                report.newton_iterations += r.iterations;
                report.last_step = r.last_step;
                // the configuration at the solution, for the true potentials below (a
                // copy, not an energy evaluation: nothing here needs the energy)
                objective.scatter(&x);
                if contacts.is_empty() {
                    break;
                }
                report.max_penetration = contact::constraints::max_penetration(contacts, &config);
                let settled = report.max_penetration <= tol_len
                    && (!settings.nonlinear_contact
                        || contact::constraints::linearization_error(&set, contacts, &config, &x) <= tol_len);
                if settled {
                    break;
                }
                if pass + 1 == MAX_CONTACT_PASSES {
                    if report.max_penetration > tol_len {
                        return Err(SubstepFailure::Penetration(report.max_penetration, report.newton_iterations));
                    }
                    break; // feasible; the nonlinear variant's linearisation is as good as it gets
                }
                // outer pass: re-linearise every constraint at the solution and re-solve,
                // warm-starting the multipliers of the points that stay constrained
                let previous: HashMap<(u32, u32), f64> =
                    set.rows.iter().zip(&lambda).map(|(r, &l)| ((r.pair, r.point), l)).collect();
                set = contact::constraints::linearize(contacts, bodies, &asm.dofs, &config, &config, &margins);
                lambda = set.rows.iter().map(|r| previous.get(&(r.pair, r.point)).copied().unwrap_or(0.0)).collect();
                if asm.set_extra_stencils(set.stencils()) {
                    cache.matrix = asm.new_matrix();
                }
            }
            if let Some(outcome) = resolve_with.take() {
                friction = Some(outcome);
                break;
            }
            if !has_friction {
                break;
            }
            // friction: the tangential projection on the active contacts at the solution
            let velocities: Vec<Vec<Vec3>> = config
                .iter()
                .zip(&terms.x0)
                .map(|(c, x0)| c.iter().zip(x0).map(|(c, x0)| (c - x0) / h).collect())
                .collect();
            let friction_started = Instant::now();
            // friction acts wherever the normal impulse is not negligible (a lightly loaded
            // contact may sit a little off the surface and still carry load)
            let outcome = friction_stage(
                &set,
                &lambda,
                NEGLIGIBLE_MULTIPLIER * force_scale,
                contacts,
                &config,
                &velocities,
                &forwarded,
                asm,
                &mut cache.chol,
                h,
                settings.friction_cone,
            )
            .map_err(|why| SubstepFailure::Friction(why, report.newton_iterations))?;
            round += 1;
            report.friction_seconds += friction_started.elapsed().as_secs_f64();
            if outcome.contacts.is_empty() {
                break;
            }
            if round < settings.friction_iterations {
                // another round: the new friction becomes the forwarded force and the
                // elasticity solve runs again from here
                forwarded = outcome.forwarded(h);
                let node_force = outcome.node_forces(h, &asm.dofs);
                add_node_forces(&mut terms.x_ref, &base_x_ref, &node_force, &asm.node_mass, h);
                continue;
            }
            // corrector: x = x0 + h (v + M^-1 J^T (r - r_old)), through the step's matrix
            let corrector_started = Instant::now();
            let change: Vec<f64> = outcome.r_new.iter().zip(&outcome.r_old).map(|(a, b)| a - b).collect();
            let dx =
                contact_jacobian::implicit_position_change(&outcome.contacts, &change, &asm.dofs, &mut cache.chol, h);
            let mut corrected = config.clone();
            for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
                corrected[s as usize][v as usize] += Vec3::new(dx[3 * node], dx[3 * node + 1], dx[3 * node + 2]);
            }
            let penetration = contact::constraints::max_penetration(contacts, &corrected);
            report.friction_seconds += corrector_started.elapsed().as_secs_f64();
            if penetration <= tol_len {
                config = corrected;
                for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
                    x[3 * node..3 * node + 3].copy_from_slice(config[s as usize][v as usize].as_slice());
                }
                report.max_penetration = penetration;
                friction = Some(outcome);
                break;
            }
            // The correction would push points into a surface (its elastic response moves
            // contact points that carry no normal force): instead solve once more with the
            // new friction as a force, under the constraints.
            forwarded = outcome.forwarded(h);
            let node_force = outcome.node_forces(h, &asm.dofs);
            add_node_forces(&mut terms.x_ref, &base_x_ref, &node_force, &asm.node_mass, h);
            resolve_with = Some(outcome);
        }
        report.active_contacts =
            active_rows(&set, &x, &lambda, NEGLIGIBLE_MULTIPLIER * force_scale, tol_len).iter().filter(|&&a| a).count()
                as u32;
        for c in contacts.iter_mut() {
            c.warm.clear();
            c.carried.clear();
        }
        for (r, &l) in set.rows.iter().zip(&lambda) {
            contacts[r.pair as usize].warm.insert(r.point, l);
        }
        // impulses: the normal ones of the solve, plus friction (the tangential projection
        // keeps the normal impulses, so friction adds tangential ones only)
        let mut impulses: Vec<Vec<Vec3>> =
            bodies.iter().map(|b| b.as_ref().map_or(Vec::new(), |b| b.contact_impulses.clone())).collect();
        contact::constraints::add_impulses(&set, contacts, &lambda, h, &mut impulses);
        if let Some(f) = &friction {
            let mut tangential = f.r_new.clone();
            for i in 0..f.contacts.len() {
                tangential[3 * i] = 0.0;
            }
            contact_jacobian::add_impulses(&f.contacts, &tangential, &mut impulses);
            for (i, c) in f.contacts.iter().enumerate() {
                let carried =
                    forwarding::Carried { force: f.tangential_force(i, h), normal: c.frame.row(0).transpose() };
                contacts[c.pair as usize].carried.insert(c.point, carried);
            }
        }
        // commit
        for (slot, body) in bodies.iter_mut().enumerate() {
            let Some(body) = body else { continue };
            for &v in &body.animated.vertices {
                let v = v as usize;
                body.velocities[v] = (config[slot][v] - body.positions[v]) / h;
                body.positions[v] = config[slot][v];
            }
            body.contact_impulses = std::mem::take(&mut impulses[slot]);
        }
        for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
            let body = bodies[s as usize].as_mut().expect("live body");
            let xn = Vec3::new(x[3 * node], x[3 * node + 1], x[3 * node + 2]);
            body.velocities[v as usize] = (xn - body.positions[v as usize]) / h;
            body.positions[v as usize] = xn;
        }
        Ok(report)
    }

    /// A rest pose: minimises elastic energy minus the work of gravity and the external
    /// forces, with animated vertices at their targets (no inertia, damping or friction).
    /// Velocities become zero. Needs enough animated vertices to hold every solid in place
    /// (else the problem has rigid null directions and is regularised). On failure the
    /// world is unchanged.
    pub fn solve_quasi_static(&mut self) -> Result<NewtonReport> {
        let snapshot = Snapshot::take(&self.bodies, &self.contacts);
        let scale = scene_scale(&self.bodies);
        self.ensure_cache();
        let mut cache = self.cache.take().expect("cache present");
        let asm = &cache.assembly;
        let mut config: Vec<Vec<Vec3>> = Vec::with_capacity(self.bodies.len());
        for body in &self.bodies {
            let Some(body) = body else {
                config.push(Vec::new());
                continue;
            };
            let mut c = body.positions.clone();
            for (&v, t) in body.animated.vertices.iter().zip(&body.animated.targets) {
                c[v as usize] = *t;
            }
            config.push(c);
        }
        let n = asm.node_count();
        let mut x_ref = vec![0.0; 3 * n];
        let mut force = vec![0.0; 3 * n];
        for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
            let body = self.bodies[s as usize].as_ref().expect("live body");
            let f = body.external_forces.as_ref().map_or(Vec3::zeros(), |f| f[v as usize])
                + self.settings.gravity * asm.node_mass[node];
            x_ref[3 * node..3 * node + 3].copy_from_slice(body.positions[v as usize].as_slice());
            force[3 * node..3 * node + 3].copy_from_slice(f.as_slice());
        }
        let terms = StepTerms { h: 1.0, inertia: false, x_ref, force, damping: Vec::new(), x0: Vec::new() };
        let settings = NewtonSettings {
            max_iterations: self.settings.max_iterations.max(100),
            step_tolerance: self.settings.tolerance * scale,
            ..Default::default()
        };
        let mut x = terms.x_ref.clone();
        let bodies = &self.bodies;
        let pool = self.pool.clone();
        let result = pool.install(|| {
            let mut objective =
                IncrementalPotential { bodies, asm, terms: &terms, config: &mut config, projected: true };
            minimize(&mut objective, &mut x, &mut cache.matrix, &mut cache.chol, &mut cache.newton, &settings)
        });
        let out = match result {
            Ok(report) => {
                for (slot, body) in self.bodies.iter_mut().enumerate() {
                    let Some(body) = body else { continue };
                    for &v in &body.animated.vertices {
                        body.positions[v as usize] = config[slot][v as usize];
                    }
                    body.velocities.iter_mut().for_each(|v| *v = Vec3::zeros());
                }
                for (node, &(s, v)) in asm.dofs.vertex_of.iter().enumerate() {
                    let body = self.bodies[s as usize].as_mut().expect("live body");
                    body.positions[v as usize] = Vec3::new(x[3 * node], x[3 * node + 1], x[3 * node + 2]);
                }
                // the bodies moved (as with set_positions): carried friction and warm starts
                // belong to the old pose
                for c in self.contacts.iter_mut() {
                    c.carried.clear();
                    c.warm.clear();
                }
                Ok(report)
            }
            Err(f) => {
                snapshot.restore(&mut self.bodies, &mut self.contacts);
                Err(Error::solver_failed(format!("the quasi-static solve did not converge ({})", describe(&f))))
            }
        };
        self.cache = Some(cache);
        out
    }
}

/// What the friction stage of a substep found.
struct FrictionOutcome {
    contacts: Vec<FrictionContact>,
    /// Impulses (3 per contact, contact frames) already in the solved velocities: the
    /// normal impulses h lambda and the forwarded friction.
    r_old: Vec<f64>,
    /// The impulses friction solved for.
    r_new: Vec<f64>,
}

impl FrictionOutcome {
    /// The new friction as forces (world axes) by (pair, point).
    fn forwarded(&self, h: f64) -> HashMap<(u32, u32), Vec3> {
        self.contacts.iter().enumerate().map(|(i, c)| ((c.pair, c.point), self.tangential_force(i, h))).collect()
    }

    /// Contact `i`'s new friction as a world-frame force (N): `F^T (0, r_T) / h`.
    fn tangential_force(&self, i: usize, h: f64) -> Vec3 {
        self.contacts[i].frame.transpose() * Vec3::new(0.0, self.r_new[3 * i + 1], self.r_new[3 * i + 2]) / h
    }

    /// The new friction as generalised node forces `J^T r_T / h`.
    fn node_forces(&self, h: f64, dofs: &crate::system::DofMap) -> Vec<Vec3> {
        let mut out = vec![Vec3::zeros(); dofs.node_count()];
        for (i, c) in self.contacts.iter().enumerate() {
            let f = self.tangential_force(i, h);
            for (s, v, b) in &c.terms {
                let node = dofs.node_of[*s as usize][*v as usize];
                if node != crate::system::NO_NODE {
                    out[node as usize] += b.transpose() * f;
                }
            }
        }
        out
    }
}

/// The friction stage (DESIGN Sec. 5): on the contacts active after the solve, the
/// Delassus operator and the relative velocities, then staggered projections from the
/// impulses already in the velocities (`b = v - W r_old`, so the forwarded friction is not
/// counted twice).
#[allow(clippy::too_many_arguments)]
fn friction_stage(
    set: &contact::ContactSet,
    lambda: &[f64],
    active: f64,
    contacts: &mut [contact::ContactPair],
    config: &[Vec<Vec3>],
    velocities: &[Vec<Vec3>],
    forwarded: &HashMap<(u32, u32), Vec3>,
    asm: &Assembly,
    chol: &mut SparseCholesky,
    h: f64,
    cone: crate::friction::ConeKind,
) -> std::result::Result<FrictionOutcome, String> {
    let fc = contact_jacobian::friction_contacts(set, lambda, active, contacts, config);
    if fc.is_empty() {
        return Ok(FrictionOutcome { contacts: fc, r_old: Vec::new(), r_new: Vec::new() });
    }
    // The implicit Delassus costs 3 solves per contact and is dense: beyond
    // IMPLICIT_DELASSUS_MAX_CONTACTS contacts or IMPLICIT_DELASSUS_MAX_WORK the lumped one
    // (sparse) is used; with the implicit
    // corrector it under-corrects (the elastic body is stiffer than free particles), which
    // is stable but needs a few steps to reach sticking.
    let implicit_cost = 3.0 * fc.len() as f64 * chol.factor_bytes() as f64 / 8.0;
    let w = if fc.len() <= IMPLICIT_DELASSUS_MAX_CONTACTS && implicit_cost <= IMPLICIT_DELASSUS_MAX_WORK {
        contact_jacobian::implicit_delassus(&fc, &asm.dofs, chol, h)
    } else {
        contact_jacobian::delassus(&fc, &asm.dofs, &asm.node_mass)
    };
    let v = contact_jacobian::relative_velocities(&fc, velocities);
    let mut r_old = vec![0.0; 3 * fc.len()];
    for (i, c) in fc.iter().enumerate() {
        r_old[3 * i] = h * lambda[c.row as usize];
        if let Some(f) = forwarded.get(&(c.pair, c.point)) {
            let local = c.frame * (f * h);
            r_old[3 * i + 1] = local.y;
            r_old[3 * i + 2] = local.z;
        }
    }
    let mut b = vec![0.0; v.len()];
    crate::friction::Delassus::apply(&w, &r_old, &mut b);
    for (bi, vi) in b.iter_mut().zip(&v) {
        *bi = vi - *bi;
    }
    let mu: Vec<f64> = fc.iter().map(|c| c.mu).collect();
    let fsettings = crate::friction::FrictionSettings { cone, ..Default::default() };
    // refused only for non-finite data (well formed by construction otherwise): the
    // substep fails and is split or rolled back, rather than dropping friction silently
    let r_new = crate::friction::solve_tangential(&w, &b, &mu, &r_old, &fsettings).map_err(|e| e.message())?.impulses;
    Ok(FrictionOutcome { contacts: fc, r_old, r_new })
}

/// The contacts counted as active at the solution `x`: a non-negligible multiplier and the
/// point at the surface (its linearised gap within 100 length tolerances). Constraints
/// off the surface keep only the barrier's residual multiplier `mu / s`, which is not contact.
fn active_rows(set: &contact::ContactSet, x: &[f64], lambda: &[f64], min_lambda: f64, tol_len: f64) -> Vec<bool> {
    let mut c = vec![0.0; set.linear.len()];
    set.linear.eval(x, &mut c);
    c.iter().zip(lambda).map(|(&c, &l)| l > min_lambda && c <= 100.0 * tol_len).collect()
}

/// `x_ref = base + h^2 f / m` per node.
fn add_node_forces(x_ref: &mut [f64], base: &[f64], force: &[Vec3], mass: &[f64], h: f64) {
    for (n, f) in force.iter().enumerate() {
        for k in 0..3 {
            x_ref[3 * n + k] = base[3 * n + k] + h * h * f[k] / mass[n];
        }
    }
}

/// `beta / h` times each element's projected elastic Hessian at the start of the step.
fn damping_terms(bodies: &[Option<Body>], asm: &Assembly, x0: &[Vec<Vec3>], h: f64) -> Vec<crate::math::Mat12> {
    use rayon::prelude::*;
    let damping = |e: &crate::system::ElementRef| {
        let Some(Body { kind: BodyKind::Solid(s), .. }) = &bodies[e.slot as usize] else {
            unreachable!("elements belong to solids")
        };
        let xe = s.corners(e.tet as usize, &x0[e.slot as usize]);
        s.elements[e.tet as usize].hessian(&s.material, &xe, true) * (s.params.damping / h)
    };
    if crate::parallel::inline() {
        asm.elements.iter().map(damping).collect()
    } else {
        asm.elements.par_iter().map(damping).collect()
    }
}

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

#[cfg(test)]
mod tests {
    use crate::math::Vec3;
    use crate::mesh::generate::box_tets;
    use crate::{SolidParams, World, WorldSettings};

    /// The symbolic analysis is computed once while the unknowns do not change, and again
    /// when the animated set changes the pattern.
    #[test]
    fn symbolic_factorisation_is_reused_while_the_pattern_holds() {
        let mut w = World::new(WorldSettings::default()).unwrap();
        let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [2, 2, 2]);
        let id = w.add_solid(&SolidParams::default(), p, t).unwrap();
        for _ in 0..5 {
            w.step(0.01).unwrap();
        }
        assert_eq!(w.cache.as_ref().unwrap().chol.symbolic_count, 1);
        w.set_animated_vertices(id, &[0]).unwrap();
        for _ in 0..3 {
            w.step(0.01).unwrap();
        }
        assert_eq!(w.cache.as_ref().unwrap().chol.symbolic_count, 2);
    }
}
