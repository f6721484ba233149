//! The step's objective: backward Euler in variational form over every free node,
//! `E(x) = sum_i m_i / (2 h^2) |x_i - xhat_i|^2 + sum_e Psi_e(x) + damping`,
//! with `xhat = x0 + h v0 + h^2 M^-1 f_ext` (docs/DESIGN.md Sec. 3), assembled in parallel.

pub mod coloring;
pub mod dofs;
pub mod element;
pub mod incremental;
pub mod rigid_term;

pub use dofs::{DofMap, RigidNodes, NO_NODE};
pub use element::{ElementKind, ElementRef};
pub use incremental::{scatter, Assembly, IncrementalPotential, StepTerms};
pub use rigid_term::RigidTerm;
