//! The contact surface of a body: the smooth MLS implicit surface of its triangle mesh
//! (docs/DESIGN.md Sec. 4.1) with all analytic derivatives, and the polygonal signed-distance baseline
//! (docs/DESIGN.md Sec. 4.3).
//!
//! - [`ImplicitSurface`]: `phi(q) = sum_s w_s n_s . (q - s) / sum_s w_s`,
//!   `w_s = A_s k(|q - s|^2 / R_s^2)`, over samples that follow the surface (each triangle
//!   split by longest-edge bisection to the local spacing, at most the component's box
//!   diagonal / 32; a sample has fixed barycentric coordinates in its triangle, its rest
//!   area A_s and its own radius R_s), and the signed distance to the closest sample where
//!   no sample reaches. Gradient and Hessian in q, Jacobian in the vertex positions, the
//!   normalised weights (for the friction Jacobian), batch queries on rayon.
//! - [`PolygonalSurface`]: signed distance to the closest point of the mesh, signed by the
//!   angle-weighted pseudo-normal of the closest face, edge or vertex.
//!
//! Neighbour search: one dense uniform grid per radius class (radii within a factor 2; cell =
//! the class's largest radius), counting-sorted so that a ball query is 9 contiguous runs
//! per class, each candidate tested against its own R_s; rebuilt by `update`. Closest-sample (background)
//! and closest-triangle queries: a median-split BVH with branch-and-bound.
//!
//! Queries take `&self`, allocate nothing and may run on many threads at once.

mod batch;
mod bvh;
mod filter;
mod grid;
pub mod kernel;
mod mls;
pub mod polygonal;
mod sampling;

pub use filter::TriangleFilter;
pub use kernel::{KernelKind, KernelParams};
pub use mls::ImplicitSurface;
pub use polygonal::{closest_point_on_triangle, ClosestPoint, Feature, PolygonalSurface};
pub use sampling::{
    base_radius, drop_opposite_pairs, duplicate_triangles, opposite_pairs, SAMPLE_BUDGET_EXTRA, SPACING_DIVISOR,
};

#[cfg(test)]
mod tests;
