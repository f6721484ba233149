//! The world: bodies, settings and per-step statistics, and the Rust API that the C layer
//! wraps. The world holds state; a step's scratch and stages are [`crate::step`]'s
//! [`Stepper`].

use std::sync::atomic::{AtomicU32, Ordering};

use crate::body::{
    Animated, Body, BodyId, BodyKind, BodyState, Kind, Kinematic, KinematicPoints, Rigid, RigidParams, Shell,
    ShellParams, Solid, SolidParams,
};
use crate::contact::{ContactPair, SurfaceCache};
use crate::error::{check_finite_points, Error, ErrorKind, Params, Problem, Result, Subject};
use crate::math::Vec3;
use crate::mesh::{TetMesh, TriMesh};
pub use crate::step::StepStats;
use crate::step::{Scene, StepSettings, Stepper};

pub use crate::energy::ElasticModel;

mod contacts;
mod rigid;
mod saved_state;

/// Settings of a world (see `ScWorldDef`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldSettings {
    /// m/s^2.
    pub gravity: Vec3,
    /// Dimensionless, > 0: lengths are judged against `tolerance x` the bounding-box
    /// diagonal of the non-kinematic vertices at the start of a step.
    pub tolerance: f64,
    /// Newton iterations per solve, >= 1.
    pub max_iterations: u32,
    /// Solve <-> friction passes per step, >= 1.
    pub friction_iterations: u32,
    /// Threads of the world's own pool; 0: the machine's available parallelism.
    pub thread_count: usize,
    /// The friction cone (Rust-side option for comparisons): the exact circular cone by
    /// default, or an inscribed pyramid.
    pub friction_cone: crate::friction::ConeKind,
    /// Contact constraints linearised once at the start of the step (false, the paper's
    /// default; re-linearised only when points newly violate), or fully nonlinear (true):
    /// re-linearised at each solution until the linearisation matches the true potential
    /// within the length tolerance at every constrained point (sequential linearisation).
    pub nonlinear_contact: bool,
}

impl Default for WorldSettings {
    fn default() -> Self {
        WorldSettings {
            gravity: Vec3::new(0.0, -9.81, 0.0),
            tolerance: 1e-6,
            max_iterations: 50,
            friction_iterations: 1,
            thread_count: 0,
            friction_cone: crate::friction::ConeKind::Polar,
            nonlinear_contact: false,
        }
    }
}

impl WorldSettings {
    pub fn validate(&self) -> Result<()> {
        let field = |name| Subject::field(Params::World, name);
        for k in 0..3 {
            if !self.gravity[k].is_finite() {
                return Err(Error::bad_value(field("gravity").at(k), self.gravity[k], Problem::NotFinite));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(Error::bad_value(field("tolerance"), self.tolerance, Problem::Must("finite and > 0")));
        }
        if self.max_iterations < 1 {
            return Err(Error::bad_value(field("max_iterations"), self.max_iterations, Problem::Must(">= 1")));
        }
        if self.friction_iterations < 1 {
            return Err(Error::bad_value(
                field("friction_iterations"),
                self.friction_iterations,
                Problem::Must(">= 1"),
            ));
        }
        if self.thread_count > MAX_THREADS {
            return Err(Error::bad_value(
                field("thread_count"),
                self.thread_count,
                Problem::Other(format!("is more than {MAX_THREADS} (0: the machine's available parallelism)")),
            ));
        }
        Ok(())
    }
}

impl WorldSettings {
    /// What a step needs of these settings.
    fn step_settings(&self) -> StepSettings {
        StepSettings {
            gravity: self.gravity,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            friction_iterations: self.friction_iterations,
            friction_cone: self.friction_cone,
            nonlinear_contact: self.nonlinear_contact,
        }
    }
}

/// Process-wide generation counter: ids are never reused, across worlds too.
static NEXT_GENERATION: AtomicU32 = AtomicU32::new(1);

/// The next unused generation; `None` once all 2^32 - 1 are spent (never wraps to reuse).
fn next_generation() -> Option<u32> {
    NEXT_GENERATION.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |g| g.checked_add(1)).ok()
}

/// A simulation world.
pub struct World {
    pub(crate) settings: WorldSettings,
    pub(crate) pool: crate::parallel::Executor,
    /// Body slots; `None` where a body was removed.
    pub(crate) bodies: Vec<Option<Body>>,
    /// Generation of the body in each slot.
    pub(crate) generations: Vec<u32>,
    /// Bumped whenever the unknowns or the coupling pattern change.
    pub(crate) topology_version: u64,
    pub(crate) stats: StepStats,
    /// The step's scratch (not state: a fresh one gives the same results).
    pub(crate) stepper: Stepper,
    /// Declared contact pairs, in declaration order.
    pub(crate) contacts: Vec<ContactPair>,
    /// Their surfaces, one per surface body and parameters (not state).
    pub(crate) surfaces: SurfaceCache,
    /// The host's interrupt poll (none by default).
    pub(crate) interrupt: crate::interrupt::Interrupt,
}

/// The most threads a world's pool may have (a larger `thread_count` is refused rather
/// than silently clamped, or failing to spawn as an internal error).
pub const MAX_THREADS: usize = 1024;

impl World {
    /// Creates a world with its own thread pool of `settings.thread_count` threads.
    pub fn new(settings: WorldSettings) -> Result<World> {
        settings.validate()?;
        let threads = if settings.thread_count == 0 {
            std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
        } else {
            settings.thread_count
        };
        let pool = crate::parallel::Executor::new(threads)
            .map_err(|e| Error::internal(format!("could not start {threads} threads: {e}")))?;
        Ok(World {
            settings,
            pool,
            bodies: Vec::new(),
            generations: Vec::new(),
            topology_version: 0,
            stats: StepStats::default(),
            stepper: Stepper::new(),
            contacts: Vec::new(),
            surfaces: SurfaceCache::default(),
            interrupt: crate::interrupt::Interrupt::none(),
        })
    }

    pub fn settings(&self) -> &WorldSettings {
        &self.settings
    }

    /// Threads in the world's pool.
    pub fn thread_count(&self) -> usize {
        self.pool.threads()
    }

    pub fn set_gravity(&mut self, g: Vec3) -> Result<()> {
        for k in 0..3 {
            if !g[k].is_finite() {
                return Err(Error::bad_value(Subject::argument("gravity").at(k), g[k], Problem::NotFinite));
            }
        }
        self.settings.gravity = g;
        Ok(())
    }

    /// Statistics of the last successful step (zero before the first).
    pub fn step_stats(&self) -> StepStats {
        self.stats
    }

    pub fn contains(&self, id: BodyId) -> bool {
        self.body(id).is_ok()
    }

    pub(crate) fn body(&self, id: BodyId) -> Result<&Body> {
        let i = id.index as usize;
        match (self.generations.get(i), self.bodies.get(i)) {
            (Some(&g), Some(Some(b))) if g == id.generation && id.generation != 0 => Ok(b),
            _ => Err(Error::invalid_handle(format!(
                "body {{index {}, generation {}}} is not a body of this world (removed, foreign or never created)",
                id.index, id.generation
            ))),
        }
    }

    pub(crate) fn body_mut(&mut self, id: BodyId) -> Result<&mut Body> {
        self.body(id)?;
        Ok(self.bodies[id.index as usize].as_mut().expect("checked"))
    }

    /// The bodies in slot order, for the stages of a step.
    pub fn bodies(&self) -> impl Iterator<Item = (BodyId, &Body)> {
        self.bodies
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.as_ref().map(|b| (BodyId { index: i as u32, generation: self.generations[i] }, b)))
    }

    /// The body slots (`None` where a body was removed), for benches and diagnostics.
    pub fn body_slots(&self) -> &[Option<Body>] {
        &self.bodies
    }

    /// Bytes held by the numeric Cholesky factor of the last step (0 before the first).
    pub fn factor_bytes(&self) -> usize {
        self.stepper.factor_bytes()
    }

    /// The linear solver's cumulative work since the world was made (symbolic analyses,
    /// numeric factorisations, right-hand sides solved), failed and rolled-back attempts
    /// included; for benches and diagnostics (Rust-side only). Restarts from zero after an
    /// internal error (the step's workspace is rebuilt).
    pub fn solver_counts(&self) -> crate::solver::SolverCounts {
        self.stepper.solver_counts()
    }

    /// Advances the world by `dt` seconds (finite, >= [`crate::step::MIN_DT`]). On failure
    /// the world is unchanged; [`ErrorKind::Interrupted`] when the interrupt poll stopped it.
    /// Messages (substep splits, a refused or failed step) go to the process's log sink
    /// ([`crate::log`]) on this thread before it returns.
    pub fn step(&mut self, dt: f64) -> Result<()> {
        let settings = self.settings.step_settings();
        let scene = Scene { bodies: &mut self.bodies, contacts: &mut self.contacts, surfaces: &mut self.surfaces };
        self.stepper.set_interrupt(&self.interrupt);
        let result = self.stepper.step(scene, &settings, self.topology_version, &self.pool, dt);
        self.stepper.log.flush();
        match result {
            Ok(stats) => {
                self.stats = stats;
                if crate::log::enabled() {
                    crate::log::emit(
                        crate::log::Level::Debug,
                        &format!(
                            "step of {dt} s: {} substeps, {} Newton iterations, {} active contacts, max penetration {:e} m",
                            stats.substeps, stats.newton_iterations, stats.active_contacts, stats.max_penetration
                        ),
                    );
                }
                Ok(())
            }
            Err(e) => {
                Self::log_refusal("step", &e);
                Err(e)
            }
        }
    }

    /// A failed or refused call, to the log sink: interruptions as info, the rest as errors.
    pub(crate) fn log_refusal(what: &str, e: &Error) {
        if crate::log::enabled() {
            let level = if e.kind == crate::ErrorKind::Interrupted {
                crate::log::Level::Info
            } else {
                crate::log::Level::Error
            };
            crate::log::emit(level, &format!("{what} refused ({:?}), the world is unchanged: {}", e.kind, e.message()));
        }
    }

    /// Installs the interrupt poll (`None` removes it): called at the start of every
    /// Newton iteration of later steps and quasi-static solves, on the thread that runs
    /// them (this one for `thread_count` 1, else one of the world's pool); `true` stops
    /// the step with `ErrorKind::Interrupted` and the world unchanged.
    pub fn set_interrupt(&mut self, poll: Option<std::sync::Arc<crate::interrupt::InterruptFn>>) {
        self.interrupt = poll.map_or_else(crate::interrupt::Interrupt::none, crate::interrupt::Interrupt::new);
    }

    /// A rest pose: minimises elastic energy minus the work of gravity and the external
    /// forces, with animated vertices at their targets (no inertia, damping or friction).
    /// Velocities become zero. Needs enough animated vertices to hold every solid in place
    /// (else the problem has rigid null directions and is regularised). On failure the
    /// world is unchanged.
    /// A world with a rigid body is refused (`InvalidArgument`): a free rigid body has no
    /// rest pose without contact, which this solve does not include.
    pub fn solve_quasi_static(&mut self) -> Result<crate::solver::newton::NewtonReport> {
        if let Some((id, _)) = self.bodies().find(|(_, b)| b.kind() == Kind::Rigid) {
            let e = Error::invalid_argument(format!(
                "body {id} is a rigid body: the quasi-static solve has no contact to hold it and does not take rigid                  bodies; step the world instead"
            ));
            Self::log_refusal("solve_quasi_static", &e);
            return Err(e);
        }
        let settings = self.settings.step_settings();
        let scene = Scene { bodies: &mut self.bodies, contacts: &mut self.contacts, surfaces: &mut self.surfaces };
        self.stepper.set_interrupt(&self.interrupt);
        self.stepper
            .solve_quasi_static(scene, &settings, self.topology_version, &self.pool)
            .inspect_err(|e| Self::log_refusal("solve_quasi_static", e))
    }

    /// Runs `f` on the world's own thread pool (one thread: inline on this thread).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// Where this world runs its dense kernels (for a [`crate::solver::SparseCholesky`] used
    /// outside a step, and to see whether a 1-thread world started its kernel thread).
    pub fn dense_kernels(&self) -> crate::parallel::DenseKernels {
        self.pool.dense_kernels()
    }

    fn insert(&mut self, body: Body) -> Result<BodyId> {
        let generation = next_generation()
            .ok_or_else(|| Error::internal("all 2^32 - 1 body generations of this process are used"))?;
        let index = match self.bodies.iter().position(|b| b.is_none()) {
            Some(i) => {
                self.bodies[i] = Some(body);
                self.generations[i] = generation;
                i
            }
            None => {
                self.bodies.push(Some(body));
                self.generations.push(generation);
                self.bodies.len() - 1
            }
        };
        self.topology_version += 1;
        Ok(BodyId { index: index as u32, generation })
    }

    /// A body of `kind` at rest in its rest shape `rest`, with no external forces; every
    /// vertex animated (kinematic kinds) or none.
    fn at_rest(kind: BodyKind) -> Result<Body> {
        let n = kind.rest_positions().len();
        let positions = crate::alloc::copy(kind.rest_positions(), "the body's positions")?;
        let animated = if matches!(kind, BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_)) {
            Animated::all(&positions)?
        } else {
            Animated::none(n)?
        };
        let rigid = match &kind {
            BodyKind::Rigid(r) => Some(r.rest_state()),
            _ => None,
        };
        Ok(Body { kind, state: BodyState::at_rest(positions, animated, rigid)? })
    }

    /// Adds a tetrahedral solid at rest in the shape given (which is its rest shape).
    pub fn add_solid(&mut self, params: &SolidParams, positions: Vec<Vec3>, tets: Vec<[u32; 4]>) -> Result<BodyId> {
        params.validate()?;
        let solid = Solid::new(*params, TetMesh::new(positions, tets)?)?;
        self.insert(Self::at_rest(BodyKind::Solid(solid))?)
    }

    /// Adds a shell (cloth, sheet): a triangle mesh with membrane and bending energy, every
    /// vertex free until animated (`set_animated_vertices`, e.g. pinned corners). As a
    /// contact surface it is a sheet with two sides: points are kept at least
    /// `thickness / 2 + offset` from its mid-surface on whichever side they are.
    pub fn add_shell(
        &mut self,
        params: &ShellParams,
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<BodyId> {
        params.validate()?;
        let shell = Shell::new(*params, TriMesh::new(positions, triangles)?)?;
        self.insert(Self::at_rest(BodyKind::Shell(shell))?)
    }

    /// Adds a rigid body at rest at the identity transform: `positions` are its vertices
    /// there, `triangles` its outward surface (empty: a point-sampled body, which needs
    /// `params.mass > 0`). With `params.mass` 0 the closed mesh and the density give mass,
    /// centre and inertia; else they are `params`'.
    pub fn add_rigid(
        &mut self,
        params: &RigidParams,
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<BodyId> {
        params.validate()?;
        let rigid = Rigid::new(*params, TriMesh::new(positions, triangles)?)?;
        self.insert(Self::at_rest(BodyKind::Rigid(Box::new(rigid)))?)
    }

    /// Adds a triangle mesh moved only by the host (all vertices animated, in mesh order).
    pub fn add_kinematic_mesh(&mut self, positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<BodyId> {
        let mesh = TriMesh::new(positions, triangles)?;
        self.insert(Self::at_rest(BodyKind::Kinematic(Kinematic { mesh }))?)
    }

    /// Adds a point cloud moved only by the host (all points animated, in the given order;
    /// see [`World::set_animated_positions`]). It has no surface: in a contact pair it can
    /// only be the point body.
    pub fn add_kinematic_points(&mut self, positions: Vec<Vec3>) -> Result<BodyId> {
        let points = KinematicPoints::new(positions)?;
        self.insert(Self::at_rest(BodyKind::KinematicPoints(points))?)
    }

    /// What kind of body `id` is.
    pub fn body_kind(&self, id: BodyId) -> Result<Kind> {
        Ok(self.body(id)?.kind())
    }

    /// Removes a body and every contact pair it is part of.
    pub fn remove_body(&mut self, id: BodyId) -> Result<()> {
        self.body(id)?;
        self.contacts.retain(|c| c.surface_body != id && c.point_body != id);
        self.surfaces.retain_used(&mut self.contacts);
        self.bodies[id.index as usize] = None;
        self.topology_version += 1;
        Ok(())
    }

    /// Replaces the animated list of a solid (count 0 clears it). Each target becomes the
    /// vertex's current position.
    pub fn set_animated_vertices(&mut self, id: BodyId, indices: &[u32]) -> Result<()> {
        let body = self.body(id)?;
        let why = match body.kind() {
            Kind::KinematicMesh => Some("is a kinematic mesh: all its vertices are animated, in mesh order"),
            Kind::KinematicPoints => Some("is a kinematic point set: all its points are animated, in order"),
            Kind::Rigid => Some(
                "is a rigid body: its vertices move with it, none can be animated (move it with \
                 sc_body_set_transform / set_transform)",
            ),
            Kind::Solid | Kind::Shell => None,
        };
        if let Some(why) = why {
            let problem = Problem::Other(format!("{why}; its list cannot be set"));
            return Err(Error::bad_value(Subject::argument("body"), id, problem));
        }
        let animated = Animated::from_list(indices, &body.state.positions)?;
        self.body_mut(id)?.state.animated = animated;
        self.topology_version += 1;
        Ok(())
    }

    /// Targets for the next step, in list order (kinematic: every vertex, mesh order).
    pub fn set_animated_positions(&mut self, id: BodyId, positions: &[Vec3]) -> Result<()> {
        let body = self.body(id)?;
        if positions.len() != body.state.animated.len() {
            return Err(Error::input_without_value(
                ErrorKind::InvalidArgument,
                Subject::argument("positions"),
                Problem::Length { len: positions.len(), expected: body.state.animated.len(), of: "animated vertices" },
            ));
        }
        check_finite_points("positions", positions)?;
        self.body_mut(id)?.state.animated.targets.copy_from_slice(positions);
        Ok(())
    }

    pub fn vertex_count(&self, id: BodyId) -> Result<usize> {
        Ok(self.body(id)?.vertex_count())
    }

    fn check_count(body: &Body, what: &'static str, count: usize) -> Result<()> {
        if count != body.vertex_count() {
            return Err(Error::input_without_value(
                ErrorKind::InvalidArgument,
                Subject::argument(what),
                Problem::Length { len: count, expected: body.vertex_count(), of: "vertices" },
            ));
        }
        Ok(())
    }

    pub fn positions(&self, id: BodyId) -> Result<&[Vec3]> {
        Ok(&self.body(id)?.state.positions)
    }

    pub fn velocities(&self, id: BodyId) -> Result<&[Vec3]> {
        Ok(&self.body(id)?.state.velocities)
    }

    pub fn set_velocities(&mut self, id: BodyId, v: &[Vec3]) -> Result<()> {
        self.refuse_rigid(id, "set_velocities", "sc_body_set_rigid_velocity (set_rigid_velocity)")?;
        Self::check_count(self.body(id)?, "velocities", v.len())?;
        check_finite_points("velocities", v)?;
        self.body_mut(id)?.state.velocities.copy_from_slice(v);
        Ok(())
    }

    /// Moves every vertex (the rest shape is unchanged). Animated targets become the new
    /// positions; carried friction impulses are cleared.
    pub fn set_positions(&mut self, id: BodyId, p: &[Vec3]) -> Result<()> {
        self.refuse_rigid(id, "set_positions", "sc_body_set_transform (set_transform)")?;
        Self::check_count(self.body(id)?, "positions", p.len())?;
        check_finite_points("positions", p)?;
        for c in self.contacts.iter_mut().filter(|c| c.surface_body == id || c.point_body == id) {
            c.forget();
        }
        let body = self.body_mut(id)?;
        body.state.positions.copy_from_slice(p);
        let Animated { vertices, targets, .. } = &mut body.state.animated;
        for (t, &v) in targets.iter_mut().zip(vertices.iter()) {
            *t = p[v as usize];
        }
        Ok(())
    }

    /// Per-vertex external forces (N) applied in every step until replaced; `None` clears.
    pub fn set_external_forces(&mut self, id: BodyId, f: Option<&[Vec3]>) -> Result<()> {
        let body = self.body(id)?;
        if let Some(f) = f {
            Self::check_count(body, "forces", f.len())?;
            check_finite_points("forces", f)?;
        }
        let forces = f.map(|f| crate::alloc::copy(f, "forces")).transpose()?;
        self.body_mut(id)?.state.external_forces = forces;
        Ok(())
    }

    pub fn surface_triangles(&self, id: BodyId) -> Result<&[[u32; 3]]> {
        Ok(self.body(id)?.surface_triangles())
    }

    /// Contact impulse per vertex during the last step (N s); zero before the first.
    pub fn contact_impulses(&self, id: BodyId) -> Result<&[Vec3]> {
        Ok(&self.body(id)?.state.contact_impulses)
    }

    /// Lumped vertex masses (kg) of a solid; empty for a kinematic body (no inertia).
    pub fn masses(&self, id: BodyId) -> Result<&[f64]> {
        Ok(match &self.body(id)?.kind {
            BodyKind::Solid(s) => &s.mass,
            BodyKind::Shell(s) => &s.mass,
            BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_) | BodyKind::Rigid(_) => &[],
        })
    }

    /// The animated vertex list of a body and its pending targets.
    pub fn animated(&self, id: BodyId) -> Result<(&[u32], &[Vec3])> {
        let b = self.body(id)?;
        Ok((&b.state.animated.vertices, &b.state.animated.targets))
    }
}
