//! Bodies: what each kind stores, which of its vertices are unknowns, and how the host
//! moves its animated vertices.
//!
//! | body | unknowns |
//! |---|---|
//! | [`Solid`] | 3 per free (not animated) vertex |
//! | [`Kinematic`] | none: every vertex follows the host's targets |

pub mod animated;
pub mod kinematic;
pub mod solid;

pub use animated::Animated;
pub use kinematic::Kinematic;
pub use solid::{Solid, SolidParams};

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
}

/// One body of a world: its kind plus the per-vertex state every kind has.
#[derive(Clone, Debug)]
pub struct Body {
    pub kind: BodyKind,
    /// Current vertex positions (m).
    pub positions: Vec<Vec3>,
    /// Current vertex velocities (m/s).
    pub velocities: Vec<Vec3>,
    /// Per-vertex external forces (N), applied every step until replaced.
    pub external_forces: Option<Vec<Vec3>>,
    /// Contact impulse per vertex during the last step (N s).
    pub contact_impulses: Vec<Vec3>,
    /// The animated vertices and their targets.
    pub animated: Animated,
}

impl Body {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// The outward surface triangles (a solid's boundary, a mesh's own triangles).
    pub fn surface_triangles(&self) -> &[[u32; 3]] {
        match &self.kind {
            BodyKind::Solid(s) => &s.mesh.boundary,
            BodyKind::Kinematic(k) => &k.mesh.triangles,
        }
    }

    pub fn is_kinematic(&self) -> bool {
        matches!(self.kind, BodyKind::Kinematic(_))
    }

    /// Lumped mass of vertex `v` (kg); kinematic vertices have none (infinite inertia).
    pub fn vertex_mass(&self, v: usize) -> Option<f64> {
        match &self.kind {
            BodyKind::Solid(s) => Some(s.mass[v]),
            BodyKind::Kinematic(_) => None,
        }
    }
}
