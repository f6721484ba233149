//! Elastic energy of linear tetrahedra (docs/DESIGN.md Sec. 3): material models (stable and classic
//! neo-Hookean) with their stress and stiffness, exact and projected to positive semi-definite
//! (analytic eigensystem for both models; a generic eigensolver as the reference), and the
//! per-tet energy, gradient and Hessian used by assembly.
//!
//! Units: SI. Energies are measured from the rest state: `Psi(I) = 0` for both models (the
//! stable neo-Hookean formula of docs/DESIGN.md carries a constant that is subtracted; see
//! [`material`]).

pub mod dual2;
pub mod lame;
pub mod material;
pub mod shell;
pub mod svd;
pub mod tet_element;

#[cfg(test)]
mod test_util;
#[cfg(test)]
mod tests;

pub use lame::Lame;
pub use material::{project_psd_eigen9, ElasticModel, Material};
pub use svd::{svd3_rv, Svd3};
pub use tet_element::{HessianKind, TetElement};

use crate::mesh::TetMesh;

/// Rest data of every tet of a mesh, in mesh order (`OutOfMemory` when it does not fit).
pub fn tet_elements(mesh: &TetMesh) -> crate::Result<Vec<TetElement>> {
    let elements = mesh.tets.iter().map(|t| {
        let p = |i: usize| mesh.positions[t[i] as usize];
        TetElement::new(&[p(0), p(1), p(2), p(3)])
    });
    crate::alloc::collect(elements, "the rest data of the tets")
}

/// Lumped (diagonal) vertex masses (kg): each tet's [`TetElement::corner_mass`] to each of
/// its corners; `elements` are the mesh's, in mesh order ([`tet_elements`]). `OutOfMemory`
/// when they do not fit.
pub fn lumped_masses(mesh: &TetMesh, elements: &[TetElement], density: f64) -> crate::Result<Vec<f64>> {
    let mut m = crate::alloc::filled(mesh.positions.len(), 0.0, "the vertex masses")?;
    for (t, e) in mesh.tets.iter().zip(elements) {
        for &i in t {
            m[i as usize] += e.corner_mass(density);
        }
    }
    Ok(m)
}
