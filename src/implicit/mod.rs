//! The contact surface of a body: the smooth MLS implicit surface of its triangle mesh
//! (DESIGN Sec. 4.1) with all analytic derivatives, and the polygonal signed-distance baseline
//! (DESIGN Sec. 4.3).
//!
//! - [`ImplicitSurface`]: `phi(q) = sum_s w(|q - s|) n_s . (q - s) / sum_s w(|q - s|)` over
//!   the triangle centroids s within the kernel radius R, and the signed distance to the
//!   closest sample beyond it. Gradient and Hessian in q, Jacobian in the vertex positions,
//!   the normalised weights (for the friction Jacobian), batch queries on rayon.
//! - [`PolygonalSurface`]: signed distance to the closest point of the mesh, signed by the
//!   angle-weighted pseudo-normal of the closest face, edge or vertex.
//!
//! Neighbour search: a dense uniform grid (cell = R) over the samples, counting-sorted so
//! that a ball query is 9 contiguous runs, rebuilt by `update`. Closest-sample (background)
//! and closest-triangle queries: a median-split BVH with branch-and-bound.
//!
//! Queries take `&self`, allocate nothing and may run on many threads at once.

mod bvh;
mod grid;
pub mod kernel;
mod mls;
pub mod polygonal;

pub use kernel::{KernelKind, KernelParams};
pub use mls::{base_radius, duplicate_triangles, ImplicitSurface, SAMPLE_BUDGET_EXTRA, SPACING_DIVISOR};
pub use polygonal::{closest_point_on_triangle, ClosestPoint, Feature, PolygonalSurface};

#[cfg(test)]
mod tests;
