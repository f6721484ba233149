//! Kinematic triangle meshes: moved only by the host, they cost no unknowns.

use crate::mesh::TriMesh;

/// A triangle mesh whose every vertex is animated, in mesh order.
#[derive(Clone, Debug)]
pub struct Kinematic {
    /// The mesh as given (rest positions and triangles; never reoriented).
    pub mesh: TriMesh,
}
