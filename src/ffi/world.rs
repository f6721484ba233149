//! `ScWorld`: creation from an `ScWorldDef`, stepping, gravity, step statistics.

use super::args::{clear, require};
use super::defs::{check_def, Def};
use super::opaque::{self, Opaque};
use super::status::{guard, guard_query, ScStatus};
use crate::error::{Detail, Input, Subject};
use crate::math::Vec3;
use crate::{StepStats, World, WorldSettings};

/// A simulation world (opaque). Made by `sc_world_create`, freed by `sc_world_destroy`.
/// One world is mutated by one thread at a time; `const ScWorld*` calls may run
/// concurrently with each other. Each world runs its parallel work on its own thread pool.
pub struct ScWorld {
    pub(crate) world: World,
}

/// Settings of a world. Make it with `sc_default_world_def()`, then edit the fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScWorldDef {
    /// Gravity (m/s^2), any up axis; default {0, -9.81, 0}. Finite.
    pub gravity: [f64; 3],
    /// Relative solver tolerance, > 0 and finite; default 1e-6. Lengths are judged against
    /// tolerance x the bounding-box diagonal of the non-kinematic vertices at the start of
    /// the step (Newton step size, allowed penetration, re-linearisation trigger); forces
    /// against the same scale of the scene.
    pub tolerance: f64,
    /// Newton iterations per solve, >= 1; default 50.
    pub max_iterations: u32,
    /// Solve <-> friction passes per step, >= 1; default 1.
    pub friction_iterations: u32,
    /// Threads of the world's own pool. 0: the machine's available parallelism; 1: no pool,
    /// the step runs on the calling thread (which waits while the sparse factorisation's
    /// dense kernels run on one thread of the world's own, started at the first supernodal
    /// factorisation and joined by sc_world_destroy); at most 1024. Default 0. Results are
    /// bitwise identical for every value.
    pub thread_count: u32,
    /// Set by sc_default_world_def; do not touch.
    pub internal_cookie: u32,
}

impl Def for ScWorldDef {
    const COOKIE: u32 = 0x5343_7764; // "SCwd"
    const TYPE_NAME: &'static str = "ScWorldDef";
    const MAKER: &'static str = "sc_default_world_def";
    fn cookie(&self) -> u32 {
        self.internal_cookie
    }
}

impl ScWorldDef {
    fn from_settings(s: &WorldSettings) -> ScWorldDef {
        ScWorldDef {
            gravity: [s.gravity.x, s.gravity.y, s.gravity.z],
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            friction_iterations: s.friction_iterations,
            thread_count: u32::try_from(s.thread_count).unwrap_or(u32::MAX),
            internal_cookie: Self::COOKIE,
        }
    }

    fn to_settings(self) -> WorldSettings {
        WorldSettings {
            gravity: Vec3::from(self.gravity),
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            friction_iterations: self.friction_iterations,
            thread_count: self.thread_count as usize,
            ..WorldSettings::default()
        }
    }
}

/// Statistics of the last step. Zero before the first step; unchanged by a failed step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScStepStats {
    /// All Newton iterations of the last step, rolled-back attempts included.
    pub newton_iterations: u32,
    /// Committed substeps: 1 unless the step had to be split.
    pub substeps: u32,
    /// Constraints with a non-negligible multiplier, last substep.
    pub active_contacts: u32,
    /// Dimensionless; converged means residual <= tolerance.
    pub residual: f64,
    /// Metres: max over every contact point of every pair of max(0, offset - d), d the
    /// signed distance to the surface body's mesh (whatever the surface model, however
    /// deep), committed positions; points beside an open edge of a mesh do not count.
    pub max_penetration: f64,
    /// Wall time of the last step (s), all attempts.
    pub seconds: f64,
}

impl From<StepStats> for ScStepStats {
    fn from(s: StepStats) -> ScStepStats {
        ScStepStats {
            newton_iterations: s.newton_iterations,
            substeps: s.substeps,
            active_contacts: s.active_contacts,
            residual: s.newton_step,
            max_penetration: s.max_penetration,
            seconds: s.seconds,
        }
    }
}

impl Opaque for ScWorld {
    type Inner = World;
    fn wrap(world: World) -> ScWorld {
        ScWorld { world }
    }
    fn inner(&self) -> &World {
        &self.world
    }
    fn inner_mut(&mut self) -> &mut World {
        &mut self.world
    }
}

/// The default world settings, with the cookie set. Does not change the last error message.
#[no_mangle]
pub extern "C" fn sc_default_world_def() -> ScWorldDef {
    let broken = ScWorldDef {
        gravity: [0.0; 3],
        tolerance: 0.0,
        max_iterations: 0,
        friction_iterations: 0,
        thread_count: 0,
        internal_cookie: 0,
    };
    guard_query("sc_default_world_def", broken, || ScWorldDef::from_settings(&WorldSettings::default()))
}

/// Creates a world with its own thread pool. On failure `*out_world` is set to NULL.
///
/// # Safety
/// `def` is NULL or points to an `ScWorldDef`; `out_world` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_create(def: *const ScWorldDef, out_world: *mut *mut ScWorld) -> ScStatus {
    clear(out_world, std::ptr::null_mut());
    guard("sc_world_create", || {
        require(def, "def")?;
        require(out_world, "out_world")?;
        let def = *def;
        check_def(&def, "def")?;
        let world = World::new(def.to_settings())?;
        out_world.write(opaque::into_raw(world));
        Ok(())
    })
}

/// Frees a world and everything in it. NULL is a no-op. Does not change the last error
/// message.
///
/// # Safety
/// `world` is NULL or a live world from `sc_world_create`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn sc_world_destroy(world: *mut ScWorld) {
    guard_query("sc_world_destroy", (), || opaque::free(world));
}

/// Advances the world by `dt` seconds: finite and at least 1e-9 s (velocities are position
/// differences over dt; below 1e-9 s they would keep too few digits), else
/// `SC_ERROR_INVALID_ARGUMENT`. No upper bound, but a step whose positions, velocities or
/// contact impulses would not fit in a float (|value| > FLT_MAX) or are not finite fails
/// with `SC_ERROR_SOLVER_FAILED`. On failure (e.g. `SC_ERROR_SOLVER_FAILED`) the world is
/// unchanged.
///
/// # Safety
/// `world` is NULL or a live world.
#[no_mangle]
pub unsafe extern "C" fn sc_world_step(world: *mut ScWorld, dt: f64) -> ScStatus {
    guard("sc_world_step", || {
        let w = opaque::get_mut(world, "world")?;
        w.step(dt)?;
        Ok(())
    })
}

/// Sets gravity (m/s^2), any direction; finite.
///
/// # Safety
/// `world` is NULL or a live world.
#[no_mangle]
pub unsafe extern "C" fn sc_world_set_gravity(world: *mut ScWorld, gx: f64, gy: f64, gz: f64) -> ScStatus {
    guard("sc_world_set_gravity", || {
        let w = opaque::get_mut(world, "world")?;
        // The Rust API takes one vector: its component k is the C argument gx, gy or gz.
        w.set_gravity(Vec3::new(gx, gy, gz)).map_err(|mut e| {
            if let Detail::Input(Input { subject, .. }) = &mut e.detail {
                if let Subject::Argument { name: "gravity", index: Some(k) } = *subject {
                    *subject = Subject::argument(["gx", "gy", "gz"][k]);
                }
            }
            e
        })?;
        Ok(())
    })
}

/// Statistics of the last step: zero before the first step, unchanged by a failed step.
/// On failure `*out_stats` is zeroed.
///
/// # Safety
/// `world` is NULL or a live world; `out_stats` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_get_step_stats(world: *const ScWorld, out_stats: *mut ScStepStats) -> ScStatus {
    clear(out_stats, ScStepStats::default());
    guard("sc_world_get_step_stats", || {
        let w = opaque::get(world, "world")?;
        require(out_stats, "out_stats")?;
        out_stats.write(w.step_stats().into());
        Ok(())
    })
}
