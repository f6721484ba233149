//! Linearised contact constraints of one step: for every pair and every contact point
//! within reach of the surface, `c_i = phi(x_lin) - offset + J_i (x - x_lin) >= 0`, with
//! J_i coupling the point's node and the nodes of the surface vertices around it.

use rayon::prelude::*;

use super::ContactPair;
use crate::body::Body;
use crate::math::Vec3;
use crate::solver::interior_point::LinearConstraints;
use crate::system::{DofMap, NO_NODE};

/// One constraint with its Jacobian on every vertex involved (free or not), so that its
/// impulse can be reported on each body.
#[derive(Clone, Debug)]
pub struct ContactRow {
    pub pair: u32,
    /// The contact point: a vertex of the pair's point body.
    pub point: u32,
    /// phi - offset at the linearisation point (m).
    pub value: f64,
    /// grad phi at the point (d c / d x_point).
    pub normal: Vec3,
    /// d c / d x_v for the surface body's vertices v.
    pub surface_jacobian: Vec<(u32, Vec3)>,
}

/// The constraints of one solve: rows for reporting, and the same rows over the
/// unknowns for the solver.
#[derive(Clone, Debug, Default)]
pub struct ContactSet {
    pub rows: Vec<ContactRow>,
    pub linear: LinearConstraints,
}

impl ContactSet {
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The node stencil of each row (for the Hessian pattern).
    pub fn stencils(&self) -> impl Iterator<Item = Vec<u32>> + '_ {
        (0..self.linear.len()).map(|i| self.linear.stencil(i).collect())
    }
}

/// Builds the constraints of every pair linearised at the configuration `at` (per body
/// slot). Vertices without a node (animated, kinematic) move to `end` during the solve,
/// so their motion enters each row's constant. `margin[p]` inflates pair p's search
/// radius by how far points and surface can approach each other in the step.
/// Rows whose Jacobian touches no unknown are dropped. Each pair's surface is moved to `at`.
pub fn linearize(
    pairs: &mut [ContactPair],
    bodies: &[Option<Body>],
    dofs: &DofMap,
    at: &[Vec<Vec3>],
    end: &[Vec<Vec3>],
    margin: &[f64],
) -> ContactSet {
    let mut set = ContactSet { rows: Vec::new(), linear: LinearConstraints::new() };
    for (p, pair) in pairs.iter_mut().enumerate() {
        let (ss, ps) = (pair.surface_body.index as usize, pair.point_body.index as usize);
        debug_assert!(bodies[ss].is_some() && bodies[ps].is_some());
        pair.surface.update(&at[ss]);
        let surface = &pair.surface;
        let offset = pair.params.offset;
        let m = margin[p];
        let row = |jac: &mut Vec<(u32, Vec3)>, &v: &u32| {
            let q = at[ps][v as usize];
            let (phi, grad) = surface.query(&q, m, jac)?;
            Some(ContactRow {
                pair: p as u32,
                point: v,
                value: phi - offset,
                normal: grad,
                surface_jacobian: jac.clone(),
            })
        };
        let rows: Vec<Option<ContactRow>> = if crate::parallel::inline() {
            let mut jac = Vec::new();
            pair.points.iter().map(|v| row(&mut jac, v)).collect()
        } else {
            pair.points.par_iter().map_init(Vec::new, row).collect()
        };
        for row in rows.into_iter().flatten() {
            let mut constant = row.value;
            let mut entries: Vec<(u32, Vec3, Vec3)> = Vec::with_capacity(1 + row.surface_jacobian.len());
            let mut push = |slot: usize, v: u32, j: Vec3| {
                let node = dofs.node_of[slot][v as usize];
                let x = at[slot][v as usize];
                if node == NO_NODE {
                    constant += j.dot(&(end[slot][v as usize] - x));
                } else {
                    entries.push((node, j, x));
                }
            };
            push(ps, row.point, row.normal);
            for &(v, j) in &row.surface_jacobian {
                push(ss, v, j);
            }
            if entries.is_empty() {
                continue;
            }
            set.linear.push_linearized(constant, entries);
            set.rows.push(row);
        }
    }
    set
}

/// The largest penetration max(0, offset - phi) over the contact points within reach of
/// each surface at the configuration `at` (surfaces are moved there).
pub fn max_penetration(pairs: &mut [ContactPair], at: &[Vec<Vec3>]) -> f64 {
    let mut worst: f64 = 0.0;
    for pair in pairs.iter_mut() {
        let (ss, ps) = (pair.surface_body.index as usize, pair.point_body.index as usize);
        pair.surface.update(&at[ss]);
        let surface = &pair.surface;
        let offset = pair.params.offset;
        // a NaN potential counts as infinitely deep, not as clear (f64::max would drop it)
        let depth = |&v: &u32| {
            surface.potential_in_range(&at[ps][v as usize]).map_or(0.0, |phi| {
                let d = offset - phi;
                if d.is_nan() {
                    f64::INFINITY
                } else {
                    d.max(0.0)
                }
            })
        };
        let w = if crate::parallel::inline() {
            pair.points.iter().map(depth).fold(0.0f64, f64::max)
        } else {
            pair.points.par_iter().map(depth).reduce(|| 0.0, f64::max)
        };
        worst = worst.max(w);
    }
    worst
}

/// The largest gap between the linearised and the true constraint values at the
/// configuration `at` (whose unknowns are `x`), over the rows of `set`; surfaces are moved to `at`.
pub fn linearization_error(set: &ContactSet, pairs: &mut [ContactPair], at: &[Vec<Vec3>], x: &[f64]) -> f64 {
    let mut lin = vec![0.0; set.linear.len()];
    set.linear.eval(x, &mut lin);
    for pair in pairs.iter_mut() {
        pair.surface.update(&at[pair.surface_body.index as usize]);
    }
    let pairs = &*pairs;
    let gap = |(row, c): (&ContactRow, &f64)| {
        let pair = &pairs[row.pair as usize];
        let q = at[pair.point_body.index as usize][row.point as usize];
        let (phi, _) = pair.surface.potential_gradient(&q);
        let e = (phi - pair.params.offset - c).abs();
        // NaN is the largest error, not none (f64::max would drop it)
        if e.is_nan() {
            f64::INFINITY
        } else {
            e
        }
    };
    if crate::parallel::inline() {
        set.rows.iter().zip(&lin).map(gap).fold(0.0f64, f64::max)
    } else {
        set.rows.par_iter().zip(&lin).map(gap).reduce(|| 0.0, f64::max)
    }
}

/// Adds each row's impulse `h lambda_i J_i` to the per-vertex impulses of both bodies.
pub fn add_impulses(set: &ContactSet, pairs: &[ContactPair], lambda: &[f64], h: f64, impulses: &mut [Vec<Vec3>]) {
    for (row, &l) in set.rows.iter().zip(lambda) {
        let pair = &pairs[row.pair as usize];
        let r = h * l;
        impulses[pair.point_body.index as usize][row.point as usize] += r * row.normal;
        for &(v, j) in &row.surface_jacobian {
            impulses[pair.surface_body.index as usize][v as usize] += r * j;
        }
    }
}
