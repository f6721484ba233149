//! A validated tetrahedral mesh with positively oriented tets and an outward boundary.

use std::collections::HashMap;

use crate::error::{Error, ErrorKind, Problem, Result, Subject};
use crate::math::Vec3;

fn positions_arg() -> Subject {
    Subject::argument("positions")
}

fn tets_arg() -> Subject {
    Subject::argument("tets")
}

/// A tetrahedral mesh. Every tet is positively oriented
/// (`det[x1 - x0, x2 - x0, x3 - x0] > 0`), every vertex is used by some tet.
#[derive(Clone, Debug)]
pub struct TetMesh {
    /// Vertex positions (m), as given.
    pub positions: Vec<Vec3>,
    /// Tets as 4 vertex indices each, reoriented to positive volume.
    pub tets: Vec<[u32; 4]>,
    /// Boundary triangles (faces of exactly one tet), counter-clockwise seen from outside.
    pub boundary: Vec<[u32; 3]>,
    /// The vertices of the boundary triangles, ascending.
    pub boundary_vertices: Vec<u32>,
}

/// The faces of a positively oriented tet, each counter-clockwise seen from outside.
pub const TET_FACES: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

/// Signed volume times 6: `det[b - a, c - a, d - a]`.
#[inline]
pub fn tet_det(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a))
}

impl TetMesh {
    /// Validates and builds the mesh. Positions must be finite. Errors name the tet index:
    /// an index >= vertex count, a repeated index, a zero-volume tet, an unused vertex.
    /// Negatively oriented tets are reoriented (two indices swapped).
    pub fn new(positions: Vec<Vec3>, tets: Vec<[u32; 4]>) -> Result<TetMesh> {
        let n = positions.len();
        if n == 0 {
            let need = "a solid needs vertices";
            return Err(Error::input_without_value(
                ErrorKind::InvalidArgument,
                positions_arg(),
                Problem::Empty { need },
            ));
        }
        // arguments left to right: the coordinates before the tet count
        crate::error::check_finite_points("positions", &positions)?;
        if tets.is_empty() {
            let need = "a solid needs at least one tet";
            return Err(Error::input_without_value(ErrorKind::InvalidArgument, tets_arg(), Problem::Empty { need }));
        }
        let mut tets = tets;
        let mut used = crate::alloc::filled(n, false, "the vertex use flags")?;
        for (t, tet) in tets.iter_mut().enumerate() {
            for (k, &v) in tet.iter().enumerate() {
                if v as usize >= n {
                    let problem = Problem::CornerOutOfRange { corner: k, vertex: v, vertex_count: n };
                    return Err(Error::input_without_value(ErrorKind::InvalidMesh, tets_arg().at(t), problem));
                }
            }
            for a in 0..4 {
                for b in a + 1..4 {
                    if tet[a] == tet[b] {
                        let problem = Problem::Other(format!("repeats vertex {}", tet[a]));
                        return Err(Error::input(
                            ErrorKind::InvalidMesh,
                            tets_arg().at(t),
                            format!("{tet:?}"),
                            problem,
                        ));
                    }
                }
            }
            let x = tet.map(|v| positions[v as usize]);
            let det = tet_det(&x[0], &x[1], &x[2], &x[3]);
            let mut longest: f64 = 0.0;
            for a in 0..4 {
                for b in a + 1..4 {
                    longest = longest.max((x[a] - x[b]).norm());
                }
            }
            // 6 V of a regular tet is about 0.12 L^3; 1e-12 L^3 is a flat element (NaN too).
            let has_volume = det.abs() > 1e-12 * longest.powi(3);
            if !has_volume {
                let problem = Problem::Other(format!("has zero volume (6V = {det:e})"));
                return Err(Error::input(ErrorKind::InvalidMesh, tets_arg().at(t), format!("{tet:?}"), problem));
            }
            if det < 0.0 {
                tet.swap(2, 3);
            }
            for &v in tet.iter() {
                used[v as usize] = true;
            }
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(Error::invalid_mesh(format!("vertex {v} is not used by any tet")));
        }
        let boundary = extract_boundary(&tets)?;
        let mut boundary_vertices = crate::alloc::vec_with_capacity(3 * boundary.len(), "the boundary vertices")?;
        boundary_vertices.extend(boundary.iter().flatten().copied());
        boundary_vertices.sort_unstable();
        boundary_vertices.dedup();
        Ok(TetMesh { positions, tets, boundary, boundary_vertices })
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
}

/// Faces that belong to exactly one tet, oriented outward, in tet order (`OutOfMemory` when
/// the face table does not fit).
fn extract_boundary(tets: &[[u32; 4]]) -> Result<Vec<[u32; 3]>> {
    let mut count: HashMap<[u32; 3], u32> = HashMap::new();
    let faces = tets.len().saturating_mul(4);
    count.try_reserve(faces).map_err(|_| crate::alloc::out_of_memory::<([u32; 3], u32)>("the face table", faces))?;
    for tet in tets {
        for f in TET_FACES {
            let mut key = [tet[f[0]], tet[f[1]], tet[f[2]]];
            key.sort_unstable();
            *count.entry(key).or_insert(0) += 1;
        }
    }
    let boundary_faces = count.values().filter(|&&c| c == 1).count();
    let mut out = crate::alloc::vec_with_capacity(boundary_faces, "the boundary triangles")?;
    for tet in tets {
        for f in TET_FACES {
            let tri = [tet[f[0]], tet[f[1]], tet[f[2]]];
            let mut key = tri;
            key.sort_unstable();
            if count[&key] == 1 {
                out.push(tri);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_tet() -> Vec<Vec3> {
        vec![Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()]
    }

    #[test]
    fn single_tet_boundary_faces_outward() {
        let m = TetMesh::new(unit_tet(), vec![[0, 1, 2, 3]]).unwrap();
        assert_eq!(m.boundary.len(), 4);
        let centroid = m.positions.iter().sum::<Vec3>() / 4.0;
        for f in &m.boundary {
            let [a, b, c] = f.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(&(c - a));
            assert!(n.dot(&((a + b + c) / 3.0 - centroid)) > 0.0, "face {f:?} points inward");
        }
    }

    #[test]
    fn negative_tet_is_reoriented() {
        let m = TetMesh::new(unit_tet(), vec![[0, 2, 1, 3]]).unwrap();
        let x = m.tets[0].map(|i| m.positions[i as usize]);
        assert!(tet_det(&x[0], &x[1], &x[2], &x[3]) > 0.0);
    }

    #[test]
    fn bad_meshes_are_refused_with_the_index() {
        let e = TetMesh::new(unit_tet(), vec![[0, 1, 2, 7]]).unwrap_err();
        assert!(e.message().contains("tets[0]") && e.message().contains('7'), "{}", e.message());
        let e = TetMesh::new(unit_tet(), vec![[0, 1, 1, 3]]).unwrap_err();
        assert!(e.message().contains("repeats"), "{}", e.message());
        let flat = vec![Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::new(1.0, 1.0, 0.0)];
        let e = TetMesh::new(flat, vec![[0, 1, 2, 3]]).unwrap_err();
        assert!(e.message().contains("zero volume"), "{}", e.message());
        let mut extra = unit_tet();
        extra.push(Vec3::new(5.0, 5.0, 5.0));
        let e = TetMesh::new(extra, vec![[0, 1, 2, 3]]).unwrap_err();
        assert!(e.message().contains("vertex 4"), "{}", e.message());
    }

    #[test]
    fn box_mesh_boundary_is_closed_and_has_the_box_area() {
        let m = crate::mesh::generate::box_tets(Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0), [2, 3, 4]);
        let m = TetMesh::new(m.0, m.1).unwrap();
        let area: f64 = m
            .boundary
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| m.positions[i as usize]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum();
        assert!((area - 2.0 * (2.0 + 3.0 + 6.0)).abs() < 1e-12);
        // Closed and outward: the divergence theorem gives the volume.
        let vol: f64 = m
            .boundary
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| m.positions[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        assert!((vol - 6.0).abs() < 1e-12);
    }
}
