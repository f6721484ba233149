//! One backward Euler substep as a sequence of stages over one context ([`Substep`]):
//! prescribe and inertial target (`targets.rs`), linearise contacts, solve with contact
//! passes, friction rounds (`friction_round.rs`), commit.

use std::collections::{HashMap, HashSet};
use std::time::Instant;

use super::context::{Substep, SubstepFailure, SubstepReport};
use super::energy_check::{EnergyCheck, ENERGY_SLACK};
use super::friction_round::{push_impulses, FrictionOutcome, FrictionRound};
use super::start;
use super::targets::{
    add_node_forces, inertial_target, newton_step_tolerance, prescribe, prescribed_speed, step_terms,
};
use super::{Scene, Span, StepFrame, Workspace, NEGLIGIBLE_MULTIPLIER};
use crate::body::Body;
use crate::contact::constraints::{Guarding, LinearizationPoint};
use crate::contact::{self, ContactPair, ContactSet, Placement, RigidFrame, RowKind};
use crate::friction::contact_space::velocity_map;
use crate::friction::forwarding;
use crate::math::Vec3;
use crate::solver::interior_point::{minimize_constrained, Constraints, InteriorPointSettings, COLD_BARRIER_START};
use crate::solver::newton::{minimize, NewtonFailure, NewtonReport, NewtonSettings};
use crate::system::IncrementalPotential;

impl<'a> Substep<'a> {
    /// Runs one substep over `span` (its end is where animated vertices are prescribed).
    pub(super) fn run(
        scene: Scene<'a>,
        work: &'a mut Workspace,
        frame: &'a StepFrame<'a>,
        span: Span,
    ) -> Result<SubstepReport, SubstepFailure> {
        let mut s = Substep::new(scene, work, frame, span)?;
        s.linearise_contacts()?;
        s.start_point()?;
        let mut round = FrictionRound::Open { rounds: 0 };
        let friction = loop {
            s.solve_with_contact_passes()?;
            round = s.friction_round(round)?;
            if let FrictionRound::Closed(friction) = round {
                break friction;
            }
        };
        if !s.contacts.is_empty() {
            // the stat sees crossing edges too (`edge_penetration`)
            let frames = s.frames(&s.x);
            let at = Placement { positions: &s.config, frames: &frames };
            let edges = contact::constraints::edge_penetration(s.contacts, s.surfaces, s.bodies, &at);
            s.report.max_penetration = s.report.max_penetration.max(edges);
            let check = EnergyCheck {
                bodies: s.bodies,
                asm: &s.work.assembly,
                rigid: &s.terms.rigid,
                config: &s.config,
                x: &s.x,
                gravity: s.frame.settings.gravity,
                h: s.h,
                slack: ENERGY_SLACK * s.force_scale * s.tol_len,
                tol_len: s.tol_len,
            };
            // a substep that starts with points inside (the host put bodies into each other)
            // is exempt: pushing them out supplies energy
            if let Some((gain, scale)) = check.gain() {
                if !s.started_inside()? {
                    s.report.energy_gain = Some((gain, scale));
                }
            }
        }
        s.commit(friction)
    }

    /// Whether a contact point was inside its surface body by more than the length
    /// tolerance at the substep's start (`OutOfMemory` when the start unknowns do not fit).
    fn started_inside(&mut self) -> crate::error::Result<bool> {
        let x0 = start::unknowns_at_start(self.bodies, &self.work.assembly)?;
        let frames = self.frames(&x0);
        let at = Placement { positions: &self.terms.x0, frames: &frames };
        Ok(contact::constraints::penetration(self.contacts, self.surfaces, &at, self.tol_len).points_inside > 0)
    }

    /// Prescribe and inertial target: the configuration, `xhat`, damping and the force scale.
    /// `OutOfMemory` when its buffers of O(vertices) do not fit.
    fn new(
        scene: Scene<'a>,
        work: &'a mut Workspace,
        frame: &'a StepFrame<'a>,
        span: Span,
    ) -> crate::error::Result<Substep<'a>> {
        let Scene { bodies, contacts, surfaces } = scene;
        let h = span.t1 - span.t0;
        let config = prescribe(bodies, frame.start, span.t1, frame.dt)?;
        let (x_ref, scales) =
            inertial_target(bodies, &work.assembly, frame.settings.gravity, h, prescribed_speed(bodies, &config, h))?;
        let tol_len = frame.settings.tolerance * frame.scale;
        let step_tol = newton_step_tolerance(bodies, &config, &x_ref, frame, h, tol_len);
        let terms = step_terms(bodies, &work.assembly, h, x_ref)?;
        Ok(Substep {
            bodies,
            contacts,
            surfaces,
            work,
            frame,
            h,
            tol_len,
            step_tol,
            force_scale: scales.total,
            barrier_scale: scales.barrier,
            config,
            base_x_ref: Vec::new(),
            terms,
            margins: Vec::new(),
            set: ContactSet::default(),
            lambda: Vec::new(),
            has_friction: false,
            forwarded: HashMap::new(),
            friction_in_solve: Vec::new(),
            held: HashMap::new(),
            x: Vec::new(),
            solves: 0,
            moved: f64::INFINITY,
            report: SubstepReport::default(),
        })
    }

    /// Linearise contacts at x0 (the search widened by how far each body can move in the
    /// substep), and the friction carried from the last step, transported to the frames
    /// at x0, as an external force on the nodes (the forwarded impulse over h).
    fn linearise_contacts(&mut self) -> Result<(), SubstepFailure> {
        let (h, g) = (self.h, self.frame.settings.gravity.norm());
        let reach: Vec<f64> = self
            .bodies
            .iter()
            .enumerate()
            .map(|(slot, b)| {
                b.as_ref().map_or(0.0, |b| {
                    b.state
                        .positions
                        .iter()
                        .zip(&b.state.velocities)
                        .zip(&self.config[slot])
                        .fold(0.0f64, |r, ((x, v), e)| r.max((h * v).norm() + h * h * g).max((e - x).norm()))
                })
            })
            .collect();
        self.margins = self
            .contacts
            .iter()
            .map(|c| reach[c.surface_body.index as usize] + reach[c.point_body.index as usize] + self.tol_len)
            .collect();
        let x0 = start::unknowns_at_start(self.bodies, &self.work.assembly)?;
        let frames = self.frames(&x0);
        let asm = &mut self.work.assembly;
        let at = Placement { positions: &self.terms.x0, frames: &frames };
        self.set = contact::constraints::linearize(
            self.contacts,
            self.surfaces,
            self.bodies,
            &LinearizationPoint { dofs: &asm.dofs, at: &at, x: &x0, end: &self.config },
            &self.margins,
            &Guarding { tol_len: self.tol_len, guarded: &HashSet::new(), held: &self.held },
        );
        self.report.pairs_in_reach = self.set.pairs_in_reach;
        hold(&mut self.held, &self.set);
        if asm.set_extra_stencils(self.set.stencils()) {
            self.work.matrix = asm.new_matrix();
        }
        self.has_friction = self.contacts.iter().any(|c| c.params.friction > 0.0);
        self.base_x_ref = self.terms.x_ref.clone();
        if self.has_friction {
            let asm = &self.work.assembly;
            let (per_row, node_force) =
                forwarding::transported_forces(&self.set, self.contacts, self.surfaces, &self.terms.x0, &x0, &asm.dofs);
            let mut weights = Vec::new();
            for (row, f) in self.set.rows.iter().zip(per_row) {
                if let Some(f) = f {
                    self.forwarded.insert((row.pair, row.point, row.kind.key()), f);
                    let pair = &self.contacts[row.pair as usize];
                    let surface = self.surfaces.view(pair.surface);
                    if let Some(map) = velocity_map(pair, surface, row, &self.terms.x0, &mut weights) {
                        push_impulses(&map.terms, &f, h, &mut self.friction_in_solve);
                    }
                }
            }
            add_node_forces(&mut self.terms, &self.base_x_ref, &node_force, &asm.node_mass, h);
        }
        Ok(())
    }

    /// The solve's start: the cheapest of xhat, x0 + h v0 and x0 by the incremental
    /// potential, among those that keep the contact constraints linearised at x0 no more
    /// violated than x0 does (`start.rs`). Multipliers warm-start from the last committed
    /// substep.
    fn start_point(&mut self) -> Result<(), SubstepFailure> {
        let bodies: &[Option<Body>] = self.bodies;
        let asm = &self.work.assembly;
        let mut objective =
            IncrementalPotential { bodies, asm, terms: &self.terms, config: &mut self.config, projected: true };
        let constraints = (!self.set.is_empty()).then_some(&self.set.linear);
        start::cheapest_start(&mut objective, bodies, asm, &self.terms.x_ref, self.h, constraints, &mut self.x)?;
        let contacts: &[ContactPair] = self.contacts;
        self.lambda = self
            .set
            .rows
            .iter()
            .map(|r| contacts[r.pair as usize].memory.get(r.point).map_or(0.0, |m| m.of(r.kind).multiplier))
            .collect();
        Ok(())
    }

    /// Solve: elasticity + inertia + forwarded friction, under the contact constraints;
    /// outer passes re-linearise every constraint at the solution while points violate
    /// (or, with nonlinear contact, while the linearisation is off by more than the
    /// tolerance), warm-starting the multipliers of the points that stay constrained.
    pub(super) fn solve_with_contact_passes(&mut self) -> Result<(), SubstepFailure> {
        self.solves += 1;
        let mut before = crate::alloc::vec_with_capacity(self.x.len(), "the unknowns before a solve")?;
        before.extend_from_slice(&self.x);
        let result = self.solve_passes();
        self.moved = before.iter().zip(&self.x).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        result
    }

    fn solve_passes(&mut self) -> Result<(), SubstepFailure> {
        let passes = super::contact_passes(self.contacts);
        for pass in 0..passes {
            // a re-solve under new friction starts from the last solution, its multipliers at
            // the barrier's floor; a new pass's constraints are new rows, started cold
            let warm = pass == 0 && self.solves > 1;
            let result = self.newton_solve(warm);
            let r = result.map_err(|failure| {
                self.report.newton_iterations += failure.report().iterations;
                SubstepFailure::Newton { failure, iterations: self.report.newton_iterations }
            })?;
            self.report.newton_iterations += r.iterations;
            self.report.last_step = r.last_step;
            if self.contacts.is_empty() {
                break;
            }
            let tol_len = self.tol_len;
            let frames = self.frames(&self.x);
            let at = Placement { positions: &self.config, frames: &frames };
            let pen = contact::constraints::penetration(self.contacts, self.surfaces, &at, tol_len);
            self.report.max_penetration = pen.depth;
            self.report.points_inside = pen.points_inside;
            let settled = pen.pass_depth <= tol_len
                && (!self.frame.settings.nonlinear_contact
                    || contact::constraints::linearization_error(
                        &self.set,
                        self.contacts,
                        self.surfaces,
                        &at,
                        &self.x,
                    ) <= tol_len);
            if settled {
                break;
            }
            if pass + 1 == passes {
                if pen.pass_depth > tol_len {
                    let (depth, iterations) = (pen.pass_depth, self.report.newton_iterations);
                    return Err(SubstepFailure::Penetration { depth, iterations, passes });
                }
                break; // feasible; the nonlinear variant's linearisation is as good as it gets
            }
            let previous: HashMap<(u32, u32, (u8, u32)), f64> =
                self.set.rows.iter().zip(&self.lambda).map(|(r, &l)| ((r.pair, r.point, r.kind.key()), l)).collect();
            let guarded: HashSet<(u32, u32)> =
                self.set.rows.iter().filter(|r| r.kind != RowKind::Own).map(|r| (r.pair, r.point)).collect();
            let asm = &mut self.work.assembly;
            let at = Placement { positions: &self.config, frames: &frames };
            self.set = contact::constraints::linearize(
                self.contacts,
                self.surfaces,
                self.bodies,
                &LinearizationPoint { dofs: &asm.dofs, at: &at, x: &self.x, end: &self.config },
                &self.margins,
                &Guarding { tol_len: self.tol_len, guarded: &guarded, held: &self.held },
            );
            self.report.pairs_in_reach = self.set.pairs_in_reach;
            hold(&mut self.held, &self.set);
            self.lambda = self
                .set
                .rows
                .iter()
                .map(|r| previous.get(&(r.pair, r.point, r.kind.key())).copied().unwrap_or(0.0))
                .collect();
            if asm.set_extra_stencils(self.set.stencils()) {
                self.work.matrix = asm.new_matrix();
            }
        }
        Ok(())
    }

    /// One Newton (or, with constraints, interior-point) minimisation from `x`; leaves the
    /// configuration at the solution, for the true potentials after it.
    fn newton_solve(&mut self, warm: bool) -> Result<NewtonReport, NewtonFailure> {
        let settings = self.frame.settings;
        let newton_settings = NewtonSettings {
            max_iterations: settings.max_iterations,
            step_tolerance: self.step_tol,
            ..Default::default()
        };
        let Workspace { assembly, matrix, chol, newton, interior, .. } = &mut *self.work;
        let mut objective = IncrementalPotential {
            bodies: self.bodies,
            asm: assembly,
            terms: &self.terms,
            config: &mut self.config,
            projected: true,
        };
        let result = if self.set.is_empty() {
            minimize(&mut objective, &mut self.x, matrix, chol, newton, &newton_settings)
        } else {
            let ip_settings = InteriorPointSettings {
                max_iterations: settings.max_iterations,
                step_tolerance: self.step_tol,
                // the barrier's floor (1e-2 x step_tolerance x force_scale) is a length x
                // force: kept at the length tolerance, so that the resting gap it leaves
                // (and with it where a resting body sits) does not change with h; and
                // over the loads, not the momenta (`ForceScales::barrier`)
                force_scale: self.barrier_scale * (self.tol_len / self.step_tol),
                armijo: newton_settings.armijo,
                max_halvings: newton_settings.max_halvings,
                barrier_start: if warm { 1.0 } else { COLD_BARRIER_START },
            };
            let constraints = Constraints { linear: &self.set.linear, lambda: &mut self.lambda };
            minimize_constrained(&mut objective, constraints, &mut self.x, matrix, chol, interior, &ip_settings)
                .map(|r| r.newton)
        };
        if result.is_ok() {
            // a copy, not an energy evaluation: nothing after the solve needs the energy
            objective.scatter(&self.x);
        }
        result
    }

    /// Commit: the contact memory (multipliers and carried friction), the impulses, and
    /// positions and velocities of every vertex.
    /// `OutOfMemory` (before anything is committed) when the impulses do not fit.
    fn commit(self, friction: Option<FrictionOutcome>) -> Result<SubstepReport, SubstepFailure> {
        let Substep {
            bodies,
            contacts,
            work,
            h,
            tol_len,
            force_scale,
            set,
            lambda,
            x,
            config,
            friction_in_solve,
            mut report,
            ..
        } = self;
        // impulses: the normal ones of the solve, plus friction (the tangential projection
        // keeps the normal impulses, so friction adds tangential ones only)
        let mut impulses: Vec<Vec<Vec3>> = crate::alloc::vec_with_capacity(bodies.len(), "the contact impulses")?;
        for b in bodies.iter() {
            let copy = b.as_ref().map(|b| crate::alloc::copy(&b.state.contact_impulses, "the contact impulses"));
            impulses.push(copy.transpose()?.unwrap_or_default());
        }
        let asm = &work.assembly;
        report.active_contacts =
            active_rows(&set, &x, &lambda, NEGLIGIBLE_MULTIPLIER * force_scale, tol_len).iter().filter(|&&a| a).count()
                as u32;
        // room for every row's record first (a point has one record for all its rows), so
        // that filling the memory allocates nothing
        let mut rows_of = crate::alloc::filled(contacts.len(), 0usize, "the contact memory's room")?;
        set.rows.iter().for_each(|r| rows_of[r.pair as usize] += 1);
        for (c, &n) in contacts.iter_mut().zip(&rows_of) {
            c.memory.reserve(n)?;
        }
        for c in contacts.iter_mut() {
            c.forget();
        }
        for (r, &l) in set.rows.iter().zip(&lambda) {
            if let Some(m) = contacts[r.pair as usize].memory.entry(r.point).of_mut(r.kind) {
                m.multiplier = l;
            }
        }
        contact::constraints::add_impulses(&set, contacts, &lambda, h, &mut impulses);
        for (slot, v, r) in friction_in_solve {
            impulses[slot as usize][v as usize] += r;
        }
        if let Some(f) = &friction {
            f.commit(contacts, h, &mut impulses);
        }
        for (slot, body) in bodies.iter_mut().enumerate() {
            let Some(body) = body else { continue };
            for &v in &body.state.animated.vertices {
                let v = v as usize;
                body.state.velocities[v] = (config[slot][v] - body.state.positions[v]) / h;
                body.state.positions[v] = config[slot][v];
            }
            body.state.contact_impulses = std::mem::take(&mut impulses[slot]);
        }
        for (_, s, v, xn) in asm.dofs.vertex_values(&x) {
            let body = bodies[s as usize].as_mut().expect("live body");
            body.state.velocities[v as usize] = (xn - body.state.positions[v as usize]) / h;
            body.state.positions[v as usize] = xn;
        }
        for nodes in &asm.dofs.rigid {
            let Some(Body { kind: crate::body::BodyKind::Rigid(rigid), state: body }) =
                &mut bodies[nodes.slot as usize]
            else {
                continue;
            };
            let (center, theta) = nodes.read(&x);
            // theta is the rotation over the substep in world axes: R1 = exp([theta]x) R0
            let turn = nalgebra::UnitQuaternion::from_scaled_axis(theta);
            let state = body.rigid.as_mut().expect("a rigid body's motion");
            state.linear = (center - state.center) / h;
            state.angular = theta / h;
            state.center = center;
            state.rotation = nalgebra::UnitQuaternion::new_normalize((turn * state.rotation).into_inner());
            rigid.write_vertices(state, &mut body.positions, &mut body.velocities);
        }
        Ok(report)
    }

    /// The rigid bodies' frames at the unknowns `x` (per body slot), as the configuration
    /// places their vertices.
    pub(super) fn frames(&self, x: &[f64]) -> Vec<Option<RigidFrame>> {
        contact::cache::rigid_frames(self.bodies, &self.work.assembly.dofs, &self.terms.rigid, x)
    }

    /// Wall time since `started` into the friction stat.
    pub(super) fn add_friction_time(&mut self, started: Instant) {
        self.report.friction_seconds += started.elapsed().as_secs_f64();
    }
}

/// Adds the triangles closest to the points at `set`'s linearisation to `held` (each
/// once, in the order first met).
fn hold(held: &mut HashMap<(u32, u32), Vec<u32>>, set: &ContactSet) {
    for &(pair, point, t) in &set.closest {
        let list = held.entry((pair, point)).or_default();
        if !list.contains(&t) {
            list.push(t);
        }
    }
}

/// The contacts counted as active at the solution `x`: a non-negligible multiplier and the
/// point at the surface (its linearised gap within 100 length tolerances). Constraints
/// off the surface keep only the barrier's residual multiplier `mu / s`, which is not contact.
fn active_rows(set: &ContactSet, x: &[f64], lambda: &[f64], min_lambda: f64, tol_len: f64) -> Vec<bool> {
    let mut c = vec![0.0; set.linear.len()];
    set.linear.eval(x, &mut c);
    c.iter().zip(lambda).map(|(&c, &l)| l > min_lambda && c <= 100.0 * tol_len).collect()
}
