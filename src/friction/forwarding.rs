//! Friction forwarding (docs/DESIGN.md Sec. 5): a step's friction impulse enters the next step's
//! elasticity solve as an external force, transported to the contact's new frame by the
//! minimal rotation from the old normal to the new one (not merely projected); the
//! friction round then removes it again (`b = v - W r_fwd`) and the corrector applies the
//! difference, so the net friction impulse of a step is exactly the one it solved for.

use crate::contact::{ContactPair, ContactSet, RowKind, SurfaceCache, GROUP_COS};
use crate::math::Vec3;
use crate::system::DofMap;

use super::contact_space::velocity_map;
use super::transport::minimal_rotation;

/// The carried friction of the contacts in `set` (linearised at `at`, where the unknowns
/// are `x`; the surfaces of its pairs placed there, as `linearize` leaves them): per row, the
/// carried force transported to the row's current normal (`None` where nothing is
/// carried), and per node the generalised force `sum_i B_ik^T f_i` of them all.
pub fn transported_forces(
    set: &ContactSet,
    pairs: &[ContactPair],
    surfaces: &SurfaceCache,
    at: &[Vec<Vec3>],
    x: &[f64],
    dofs: &DofMap,
) -> (Vec<Option<Vec3>>, Vec<Vec3>) {
    let mut per_row = vec![None; set.rows.len()];
    let mut node_force = vec![Vec3::zeros(); dofs.node_count()];
    let mut weights = Vec::new();
    for (i, row) in set.rows.iter().enumerate() {
        let pair = &pairs[row.pair as usize];
        let Some(carried) = pair.memory.get(row.point).and_then(|m| m.of(row.kind).friction) else { continue };
        let Some(map) = velocity_map(pair, surfaces.view(pair.surface), row, at, &mut weights) else {
            continue;
        };
        let n = map.frame.row(0).transpose();
        // a guard slot may now hold another face group than the one its friction came from
        if row.kind != RowKind::Own && carried.normal.dot(&n) < GROUP_COS {
            continue;
        }
        let mut f = minimal_rotation(&carried.normal, &n) * carried.force;
        f -= n * n.dot(&f); // round-off: keep it tangential
        per_row[i] = Some(f);
        for (node, b) in super::contact_space::node_terms(&map.terms, dofs, at, x) {
            node_force[node as usize] += b.transpose() * f;
        }
    }
    (per_row, node_force)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carried_force_is_rotated_with_the_normal_not_projected() {
        // old normal +y, force along +x; new normal tilted 30 degrees about z
        let a = 30f64.to_radians();
        let n_new = Vec3::new(-a.sin(), a.cos(), 0.0);
        let f = minimal_rotation(&Vec3::y(), &n_new) * Vec3::new(2.0, 0.0, 0.0);
        assert!((f.norm() - 2.0).abs() < 1e-12, "magnitude kept");
        assert!(f.dot(&n_new).abs() < 1e-12, "tangential to the new normal");
        assert!((f - Vec3::new(2.0 * a.cos(), 2.0 * a.sin(), 0.0)).norm() < 1e-12);
    }
}
