//! Bodies: what each kind stores, which of its vertices are unknowns, and how the host
//! moves its animated vertices.
//!
//! | body | unknowns |
//! |---|---|
//! | [`Solid`] | 3 per free (not animated) vertex |
//! | [`Kinematic`] | none: every vertex follows the host's targets |
//! | [`KinematicPoints`] | none: every point follows the host's targets |
//! | [`Shell`] | 3 per free (not animated) vertex |
//! | [`Rigid`] | 6: its centre of mass and a rotation vector |

pub mod animated;
pub mod kinematic;
pub mod kinematic_points;
pub mod mass_properties;
pub mod rigid;
pub mod shell;
pub mod solid;
pub mod state;

pub use animated::Animated;
pub use kinematic::Kinematic;
pub use kinematic_points::KinematicPoints;
pub use rigid::{Rigid, RigidParams, RigidState};
pub use shell::{Shell, ShellParams};
pub use solid::{Solid, SolidParams};
pub use state::BodyState;

use crate::math::Vec3;

/// A body handle: a slot index and a generation that is unique in the process, so a
/// removed body's id, or another world's, is recognised as invalid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BodyId {
    pub index: u32,
    pub generation: u32,
}

impl std::fmt::Display for BodyId {
    /// As the C API spells it: `{index 3, generation 7}`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{{index {}, generation {}}}", self.index, self.generation)
    }
}

/// The kind-specific part of a body.
#[derive(Clone, Debug)]
pub enum BodyKind {
    Solid(Solid),
    Kinematic(Kinematic),
    KinematicPoints(KinematicPoints),
    Shell(Shell),
    /// Boxed: its mass properties and motion would make every body as large.
    Rigid(Box<Rigid>),
}

impl BodyKind {
    /// The vertex positions the body was created with (m).
    pub fn rest_positions(&self) -> &[Vec3] {
        match self {
            BodyKind::Solid(s) => &s.mesh.positions,
            BodyKind::Kinematic(k) => &k.mesh.positions,
            BodyKind::KinematicPoints(p) => &p.rest,
            BodyKind::Shell(s) => &s.mesh.positions,
            BodyKind::Rigid(r) => &r.mesh.positions,
        }
    }
}

/// What kind of body a body is (the C API's `ScBodyKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A tetrahedral elastic solid.
    Solid,
    /// A triangle mesh moved only by the host.
    KinematicMesh,
    /// A point cloud moved only by the host.
    KinematicPoints,
    /// A triangle mesh with membrane and bending energy (cloth, sheets).
    Shell,
    /// A body that moves as one (6 unknowns).
    Rigid,
}

/// One body of a world: its kind (the model: mesh, material, mass properties; fixed after
/// `add_*`) and its state (what steps and setters change).
#[derive(Clone, Debug)]
pub struct Body {
    pub kind: BodyKind,
    pub state: BodyState,
}

impl Body {
    pub fn vertex_count(&self) -> usize {
        self.state.positions.len()
    }

    /// What kind of body this is.
    pub fn kind(&self) -> Kind {
        match &self.kind {
            BodyKind::Solid(_) => Kind::Solid,
            BodyKind::Kinematic(_) => Kind::KinematicMesh,
            BodyKind::KinematicPoints(_) => Kind::KinematicPoints,
            BodyKind::Shell(_) => Kind::Shell,
            BodyKind::Rigid(_) => Kind::Rigid,
        }
    }

    /// The outward surface triangles (a solid's boundary, a mesh's own triangles; none for
    /// a point set).
    pub fn surface_triangles(&self) -> &[[u32; 3]] {
        match &self.kind {
            BodyKind::Solid(s) => &s.mesh.boundary,
            BodyKind::Kinematic(k) => &k.mesh.triangles,
            BodyKind::KinematicPoints(_) => &[],
            BodyKind::Shell(s) => &s.mesh.triangles,
            BodyKind::Rigid(r) => &r.mesh.triangles,
        }
    }

    /// The vertex positions the body was created with (m): the shape its contact surface
    /// is sampled from.
    pub fn rest_positions(&self) -> &[Vec3] {
        self.kind.rest_positions()
    }

    /// True for the kinds the host moves (every vertex animated, no unknowns).
    pub fn is_kinematic(&self) -> bool {
        matches!(self.kind, BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_))
    }

    /// Lumped mass of vertex `v` (kg); kinematic vertices have none (infinite inertia), nor
    /// do a rigid body's (its mass is its centre's).
    pub fn vertex_mass(&self, v: usize) -> Option<f64> {
        match &self.kind {
            BodyKind::Solid(s) => Some(s.mass[v]),
            BodyKind::Shell(s) => Some(s.mass[v]),
            BodyKind::Kinematic(_) | BodyKind::KinematicPoints(_) | BodyKind::Rigid(_) => None,
        }
    }

    /// The shell part of a shell (its thickness makes its contact surface a two-sided sheet).
    pub fn shell(&self) -> Option<&Shell> {
        match &self.kind {
            BodyKind::Shell(s) => Some(s),
            _ => None,
        }
    }

    /// The rigid part of a rigid body.
    pub fn rigid(&self) -> Option<&Rigid> {
        match &self.kind {
            BodyKind::Rigid(r) => Some(r.as_ref()),
            _ => None,
        }
    }

    /// A rigid body's rigid part and its motion.
    pub fn rigid_motion(&self) -> Option<(&Rigid, &RigidState)> {
        self.rigid().zip(self.state.rigid.as_ref())
    }
}
