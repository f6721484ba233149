//! Shells and cloth: a triangle mesh with membrane and bending energy (docs/DESIGN.md
//! Sec. 6, `energy/shell.rs`), lumped mass rho t A / 3 per corner. Its vertices are nodes
//! like a solid's (3 unknowns each unless animated, e.g. pinned corners).

use crate::energy::shell::{Hinge, Membrane, MembraneMaterial};
use crate::error::{Error, Params, Problem, Result, Subject};
use crate::math::Vec3;
use crate::mesh::TriMesh;
use std::collections::HashMap;

/// Material and mass parameters of a shell (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellParams {
    /// kg/m^3, > 0.
    pub density: f64,
    /// m, > 0.
    pub thickness: f64,
    /// Pa, > 0 (membrane).
    pub youngs_modulus: f64,
    /// In (-1, 0.5).
    pub poisson_ratio: f64,
    /// Flexural rigidity D (N m), >= 0: a sheet bent to radius R stores D / (2 R^2) per
    /// area. 0 makes a membrane.
    pub bending_stiffness: f64,
    /// Rayleigh stiffness damping coefficient (s), >= 0.
    pub damping: f64,
}

impl Default for ShellParams {
    fn default() -> Self {
        ShellParams {
            density: 200.0,
            thickness: 1e-3,
            youngs_modulus: 1e6,
            poisson_ratio: 0.3,
            bending_stiffness: 1e-4,
            damping: 0.0,
        }
    }
}

impl ShellParams {
    /// Checks every field; the message names the field and its value.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name, v: f64, want| Err(Error::bad_value(Subject::field(Params::Shell, name), v, Problem::Must(want)));
        for (name, v) in
            [("density", self.density), ("thickness", self.thickness), ("youngs_modulus", self.youngs_modulus)]
        {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v, "finite and > 0");
            }
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return bad("poisson_ratio", self.poisson_ratio, "in (-1, 0.5)");
        }
        for (name, v) in [("bending_stiffness", self.bending_stiffness), ("damping", self.damping)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "finite and >= 0");
            }
        }
        Ok(())
    }
}

/// One interior edge's bending element: its rest data and corners (edge a, b; wings c, d).
#[derive(Clone, Copy, Debug)]
pub struct HingeRef {
    pub hinge: Hinge,
    pub corners: [u32; 4],
}

/// A shell: its mesh, rest data per triangle and per interior edge, lumped masses.
#[derive(Clone, Debug)]
pub struct Shell {
    pub mesh: TriMesh,
    pub params: ShellParams,
    pub material: MembraneMaterial,
    /// Aligned with `mesh.triangles`.
    pub membranes: Vec<Membrane>,
    /// One per edge shared by two triangles (none when bending_stiffness is 0).
    pub hinges: Vec<HingeRef>,
    /// kg per vertex.
    pub mass: Vec<f64>,
}

impl Shell {
    /// Checks the mesh: every triangle of positive area, every vertex in a triangle, every
    /// edge in at most two triangles, which traverse it in opposite directions (a
    /// consistently oriented manifold; open boundaries are fine).
    pub fn new(params: ShellParams, mesh: TriMesh) -> Result<Shell> {
        params.validate()?;
        let triangles = &mesh.triangles;
        if triangles.is_empty() {
            let need = "a shell needs at least one triangle";
            return Err(Error::input_without_value(
                crate::ErrorKind::InvalidArgument,
                Subject::argument("triangles"),
                Problem::Empty { need },
            ));
        }
        let mut membranes = crate::alloc::vec_with_capacity(triangles.len(), "the shell's membranes")?;
        let mut mass = crate::alloc::filled(mesh.positions.len(), 0.0, "the shell's vertex masses")?;
        for (t, tri) in triangles.iter().enumerate() {
            let corners = tri.map(|v| mesh.positions[v as usize]);
            let Some(m) = Membrane::new(&corners) else {
                return Err(Error::invalid_mesh(format!(
                    "triangles[{t}] = {tri:?} has zero area: a shell triangle needs an area"
                )));
            };
            for &v in tri {
                mass[v as usize] += params.density * params.thickness * m.area / 3.0;
            }
            membranes.push(m);
        }
        if let Some(v) = mass.iter().position(|&m| m == 0.0) {
            return Err(Error::invalid_mesh(format!("vertex {v} is in no triangle: every shell vertex needs mass")));
        }
        // directed edge -> (triangle, opposite corner)
        let mut directed: HashMap<(u32, u32), (usize, u32)> =
            crate::alloc::hash_map(3 * triangles.len(), "the shell's edge map")?;
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if directed.contains_key(&(a, b)) {
                    return Err(Error::invalid_mesh(format!(
                        "triangles[{t}] uses the edge {a} -> {b} that another triangle uses in the same direction: \
                         a shell must be consistently oriented with at most two triangles per edge"
                    )));
                }
                directed.insert((a, b), (t, tri[(k + 2) % 3]));
            }
        }
        // one hinge per edge with a twin: counted first, so the list is allocated once
        let interior = directed.keys().filter(|&&(a, b)| a < b && directed.contains_key(&(b, a))).count();
        let mut hinges = crate::alloc::vec_with_capacity(interior, "the shell's hinges")?;
        for (&(a, b), &(t, c)) in &directed {
            if a < b {
                if let Some(&(_, d)) = directed.get(&(b, a)) {
                    let corners = [a, b, c, d];
                    let rest = corners.map(|v| mesh.positions[v as usize]);
                    let hinge = Hinge::new(&rest).ok_or_else(|| {
                        Error::invalid_mesh(format!("the edge {a}-{b} of triangles[{t}] has a degenerate neighbour"))
                    })?;
                    hinges.push(HingeRef { hinge, corners });
                }
            }
        }
        // a fixed order (the map's is random): the energy sum's rounding must not vary
        hinges.sort_unstable_by_key(|h| h.corners);
        if params.bending_stiffness == 0.0 {
            hinges.clear();
        }
        let material = MembraneMaterial::new(params.youngs_modulus, params.poisson_ratio, params.thickness);
        Ok(Shell { mesh, params, material, membranes, hinges, mass })
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// The corners of triangle `t` from `positions`.
    pub fn triangle(&self, t: usize, positions: &[Vec3]) -> [Vec3; 3] {
        self.mesh.triangles[t].map(|v| positions[v as usize])
    }
}
