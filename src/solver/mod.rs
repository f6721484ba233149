//! Linear algebra and minimisation: block-sparse matrices, the faer sparse Cholesky
//! wrapper, and the Newton method with a backtracking line search.

pub mod barrier_update;
pub mod cholesky;
pub mod interior_point;
pub mod newton;
pub mod sparse;
pub mod tiled;

pub use cholesky::{CholeskyError, SolverCounts, SparseCholesky};
pub use sparse::{BlockPattern, BlockSparseMatrix};
