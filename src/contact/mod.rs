//! Contact: declared pairs (surface body, point body), the contact surface of each pair,
//! and the linearised constraints `phi_S(x_i) - offset >= 0` on the points of the point
//! body (docs/DESIGN.md Sec. 4.2), with the polygonal baseline through the same path
//! (docs/DESIGN.md Sec. 4.3).

pub mod constraints;
pub mod surface;

pub use constraints::{ContactRow, ContactSet};
pub use surface::ContactSurface;

use std::collections::HashMap;

use crate::body::BodyId;
use crate::error::{Error, Params, Problem, Result, Subject};
pub use crate::implicit::KernelKind;
use crate::math::Vec3;

/// Which potential a pair's surface uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceModel {
    /// The MLS implicit surface (the paper's method).
    Smooth,
    /// Baseline: signed distance to the triangle mesh.
    Polygonal,
}

/// Parameters of a contact pair (see `ScContactDef`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Coulomb coefficient mu, >= 0.
    pub friction: f64,
    /// Kernel radius over the base radius, > 0.
    pub radius_multiplier: f64,
    /// eps of the local kernel, > 0.
    pub kernel_tolerance: f64,
    /// Points are kept at phi >= offset (m).
    pub offset: f64,
    pub surface: SurfaceModel,
    /// The MLS kernel (Rust-side option, for comparisons): the C1-corrected local kernel
    /// by default.
    pub kernel: KernelKind,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            friction: 0.0,
            radius_multiplier: 1.5,
            kernel_tolerance: 1e-3,
            offset: 0.0,
            surface: SurfaceModel::Smooth,
            kernel: KernelKind::Local,
        }
    }
}

impl ContactParams {
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name, v: f64, want| Err(Error::bad_value(Subject::field(Params::Contact, name), v, Problem::Must(want)));
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "finite and >= 0");
        }
        if !(self.radius_multiplier.is_finite() && self.radius_multiplier > 0.0) {
            return bad("radius_multiplier", self.radius_multiplier, "finite and > 0");
        }
        if !(self.kernel_tolerance.is_finite() && self.kernel_tolerance > 0.0) {
            return bad("kernel_tolerance", self.kernel_tolerance, "finite and > 0");
        }
        if !self.offset.is_finite() {
            return bad("offset", self.offset, "finite");
        }
        Ok(())
    }
}

/// A declared pair: the points of `point_body` are kept outside the surface of
/// `surface_body`.
#[derive(Clone, Debug)]
pub struct ContactPair {
    pub surface_body: BodyId,
    pub point_body: BodyId,
    pub params: ContactParams,
    /// The surface, built from the surface body's rest shape (which fixes the kernel
    /// radius) and moved to the current positions at every use.
    pub surface: ContactSurface,
    /// The vertices of the point body that act as contact points.
    pub points: Vec<u32>,
    /// What the last committed substep left at each contact point (by point): the next
    /// solve's warm start and the friction carried into the next step.
    pub memory: HashMap<u32, PointMemory>,
}

impl ContactPair {
    /// Forgets the multipliers and carried friction (the bodies moved, or a new pose).
    pub fn forget(&mut self) {
        self.memory.clear();
    }
}

/// One contact point's record from the last committed substep: its smooth (or polygonal)
/// row and, for a smooth surface, its guard row (see [`ContactSurface::guard_query`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointMemory {
    pub row: RowMemory,
    pub guard: RowMemory,
}

impl PointMemory {
    /// The record of the row of this kind (`guard`: the guard row).
    pub fn of(&self, guard: bool) -> &RowMemory {
        if guard {
            &self.guard
        } else {
            &self.row
        }
    }

    pub fn of_mut(&mut self, guard: bool) -> &mut RowMemory {
        if guard {
            &mut self.guard
        } else {
            &mut self.row
        }
    }
}

/// What one row of a contact point left.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowMemory {
    /// The constraint's multiplier (N): the next solve's warm start (0 where the row did
    /// not exist).
    pub multiplier: f64,
    /// The friction it carries into the next step, if it had friction.
    pub friction: Option<CarriedFriction>,
}

/// Friction carried by one contact point into the next step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarriedFriction {
    /// The friction force (N, world axes): the step's friction impulse over its length,
    /// so that a next step of another length carries the same force.
    pub force: Vec3,
    /// The contact normal it was computed with.
    pub normal: Vec3,
}
