//! A validated triangle mesh (kinematic colliders, shells, rigid bodies).

use crate::error::{Error, ErrorKind, Problem, Result, Subject};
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
            let need = "a mesh needs vertices";
            let positions = Subject::argument("positions");
            return Err(Error::input_without_value(ErrorKind::InvalidArgument, positions, Problem::Empty { need }));
        }
        crate::error::check_finite_points("positions", &positions)?;
        for (t, tri) in triangles.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if v as usize >= n {
                    let problem = Problem::CornerOutOfRange { corner: k, vertex: v, vertex_count: n };
                    let subject = Subject::argument("triangles").at(t);
                    return Err(Error::input_without_value(ErrorKind::InvalidMesh, subject, problem));
                }
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                let subject = Subject::argument("triangles").at(t);
                let problem = Problem::Other("repeats a vertex".into());
                return Err(Error::input(ErrorKind::InvalidMesh, subject, format!("{tri:?}"), problem));
            }
        }
        Ok(TriMesh { positions, triangles })
    }
}

/// Every edge of `triangles` once, as `[low, high]` vertex pairs in ascending order (an edge
/// shared by several triangles counts once). `OutOfMemory` when the list does not fit.
pub fn unique_edges(triangles: &[[u32; 3]]) -> crate::error::Result<Vec<[u32; 2]>> {
    let mut edges = crate::alloc::vec_with_capacity(3 * triangles.len(), "the mesh's edges")?;
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.push([a.min(b), a.max(b)]);
        }
    }
    edges.sort_unstable();
    edges.dedup();
    Ok(edges)
}
