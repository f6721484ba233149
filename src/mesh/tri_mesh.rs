//! A validated triangle mesh (kinematic colliders, shells, rigid bodies).

use crate::error::{Error, Result};
use crate::math::Vec3;

/// A triangle mesh, never reoriented: triangle (p0, p1, p2) faces the side of
/// `(p1 - p0) x (p2 - p0)`. Zero-area triangles are kept (they carry no contact sample).
#[derive(Clone, Debug)]
pub struct TriMesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Validates: finite positions; every index < vertex count; no repeated index in a
    /// triangle (the messages name the triangle).
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<TriMesh> {
        let n = positions.len();
        if n == 0 {
            return Err(Error::invalid_argument("vertex_count = 0: a mesh needs vertices"));
        }
        crate::error::check_finite_points("positions", &positions)?;
        for (t, tri) in triangles.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if v as usize >= n {
                    return Err(Error::invalid_mesh(format!(
                        "triangles[{t}] corner {k} is vertex {v}, but vertex_count = {n}"
                    )));
                }
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(Error::invalid_mesh(format!("triangles[{t}] = {tri:?} repeats a vertex")));
            }
        }
        Ok(TriMesh { positions, triangles })
    }
}
