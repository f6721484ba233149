//! Meshes: validated tetrahedral and triangle meshes, generators, and file writers.

pub mod generate;
pub mod tet_mesh;
pub mod tri_mesh;
pub mod write;

pub use tet_mesh::TetMesh;
pub use tri_mesh::{unique_edges, TriMesh};
