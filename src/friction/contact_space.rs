//! Contact space, for friction: the friction contacts of a step (each active contact's
//! frame and velocity map, i.e. the rows of the contact Jacobian `J`), and what is built
//! from them: relative velocities `J v`, impulses `J^T r`, the lumped Delassus operator
//! `J M^-1 J^T`, and the solves through the step's Newton matrix `H` (the Delassus
//! operator `J H^-1 J^T / h^2` and the corrector's position change).
//!
//! Each contact's velocity map
//! (the paper's parallel-transport approximation, docs/DESIGN.md Sec. 5): the velocity of the
//! implicit surface at contact point x is
//! `u(x) = sum_s wbar_s(x) Q_s(x) sum_{k in tri(s)} beta_sk v_k`, with wbar the normalised
//! weights, beta_s the sample's barycentric coordinates in its parent triangle and Q_s the minimal rotation taking the sample normal onto the contact normal;
//! the relative velocity is `v_rel = v_point - u(x)`. For the polygonal baseline,
//! u is the barycentric interpolation on the closest triangle.

use crate::contact::{ContactPair, ContactSet, ContactSurface, RowKind};
use crate::math::{Mat3, Vec3};
use crate::system::{DofMap, NO_NODE};

use super::transport::{contact_frame, minimal_rotation};
use super::BlockSparseDelassus;
use crate::solver::SparseCholesky;

/// One contact as friction sees it.
#[derive(Clone, Debug)]
pub struct FrictionContact {
    /// Index of its row in the step's [`ContactSet`].
    pub row: u32,
    pub pair: u32,
    /// The contact point (a vertex of the pair's point body).
    pub point: u32,
    /// The kind of its row (a guard row: the velocity map of the mesh's closest point).
    pub kind: RowKind,
    /// Rows (n, t1, t2): world -> contact frame.
    pub frame: Mat3,
    /// Coulomb coefficient of its pair.
    pub mu: f64,
    /// `v_rel = sum_k B_k v_k` over (body slot, vertex, B_k), both bodies.
    pub terms: Vec<(u32, u32, Mat3)>,
}

/// Builds the friction contacts for the rows of `set` whose multiplier exceeds
/// `threshold` and whose pair has friction, at the configuration `at` (per body slot;
/// each pair's surface is moved there).
pub fn friction_contacts(
    set: &ContactSet,
    lambda: &[f64],
    threshold: f64,
    pairs: &mut [ContactPair],
    at: &[Vec<Vec3>],
) -> Vec<FrictionContact> {
    for pair in pairs.iter_mut() {
        if pair.params.friction > 0.0 {
            let slot = pair.surface_body.index as usize;
            pair.surface.update(&at[slot]);
        }
    }
    let mut out = Vec::new();
    let mut weights = Vec::new();
    for (i, (row, &l)) in set.rows.iter().zip(lambda).enumerate() {
        let pair = &pairs[row.pair as usize];
        if l <= threshold || pair.params.friction <= 0.0 {
            continue;
        }
        if let Some(c) = velocity_map(pair, row.point, row.kind, at, &mut weights) {
            out.push(FrictionContact { row: i as u32, pair: row.pair, mu: pair.params.friction, ..c });
        }
    }
    out
}

/// The frame and velocity map of contact point `point` of `pair` at `at` (of its guard row:
/// the polygonal map on the mesh); `None` where the normal is undefined.
pub fn velocity_map(
    pair: &ContactPair,
    point: u32,
    kind: RowKind,
    at: &[Vec<Vec3>],
    weights: &mut Vec<(u32, f64)>,
) -> Option<FrictionContact> {
    let (ss, ps) = (pair.surface_body.index, pair.point_body.index);
    let q = at[ps as usize][point as usize];
    let mut terms = vec![(ps, point, Mat3::identity())];
    let normal = match &pair.surface {
        ContactSurface::Smooth { surface: s, .. } if kind == RowKind::Own => {
            let (_, g) = s.potential_gradient(&q);
            let n = g.try_normalize(1e-300)?;
            s.weights(&q, weights);
            let tris = s.triangles();
            for &(smp, w) in weights.iter() {
                // the sample's surface point moves with sum_k beta_k v_k of its parent
                let qs = minimal_rotation(&s.sample_normal(smp), &n) * -w;
                let beta = s.sample_beta(smp);
                for (k, &v) in tris[s.sample_triangle(smp) as usize].iter().enumerate() {
                    terms.push((ss, v, qs * beta[k]));
                }
            }
            n
        }
        _ => {
            let surface = pair.surface.mesh();
            let c = match kind {
                RowKind::Own => surface.closest_point(&q)?,
                _ => pair.surface.row_closest(&q, kind)?,
            };
            terms.extend(surface.closest_weights(&c).map(|(v, beta)| (ss, v, Mat3::identity() * -beta)));
            c.gradient.try_normalize(1e-300)?
        }
    };
    // merge repeated vertices (a vertex shared by several triangles of the neighbourhood)
    terms[1..].sort_by_key(|t| (t.0, t.1));
    let mut merged: Vec<(u32, u32, Mat3)> = Vec::with_capacity(terms.len());
    for t in terms {
        match merged.last_mut() {
            Some(last) if last.0 == t.0 && last.1 == t.1 => last.2 += t.2,
            _ => merged.push(t),
        }
    }
    Some(FrictionContact { row: 0, pair: 0, point, kind, frame: contact_frame(&normal), mu: 0.0, terms: merged })
}

/// Relative velocities in the contact frames (3 per contact) from per-slot vertex velocities.
pub fn relative_velocities(contacts: &[FrictionContact], velocities: &[Vec<Vec3>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(3 * contacts.len());
    for c in contacts {
        let v: Vec3 = c.terms.iter().map(|(s, v, b)| b * velocities[*s as usize][*v as usize]).sum();
        out.extend_from_slice((c.frame * v).as_slice());
    }
    out
}

/// The Delassus operator `W = J M^-1 J^T` over the free nodes (lumped masses), in the
/// contact frames. Vertices without a node (animated, kinematic) have infinite mass.
pub fn lumped_delassus(contacts: &[FrictionContact], dofs: &DofMap, node_mass: &[f64]) -> BlockSparseDelassus {
    // per node: the contacts touching it with their frame-rotated maps F_i B_ik
    let mut by_node: Vec<Vec<(usize, Mat3)>> = vec![Vec::new(); dofs.node_count()];
    for (i, c) in contacts.iter().enumerate() {
        for (s, v, b) in &c.terms {
            let node = dofs.node_of[*s as usize][*v as usize];
            if node != NO_NODE {
                by_node[node as usize].push((i, c.frame * b));
            }
        }
    }
    let mut triplets = Vec::new();
    for (node, list) in by_node.iter().enumerate() {
        let inv_m = 1.0 / node_mass[node];
        for (i, fi) in list {
            for (j, fj) in list {
                triplets.push((*i, *j, fi * fj.transpose() * inv_m));
            }
        }
    }
    BlockSparseDelassus::from_triplets(contacts.len(), triplets).expect("consistent contact indices")
}

/// Adds each contact's impulse `J^T r` (3 per contact, contact frames) to the per-vertex
/// impulses of both bodies.
pub fn add_impulses(contacts: &[FrictionContact], r: &[f64], impulses: &mut [Vec<Vec3>]) {
    for (i, c) in contacts.iter().enumerate() {
        let world = c.frame.transpose() * Vec3::new(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
        for (s, v, b) in &c.terms {
            impulses[*s as usize][*v as usize] += b.transpose() * world;
        }
    }
}

/// `J^T r` over the free nodes (3 per node), `r` in the contact frames.
fn generalized(contacts: &[FrictionContact], r: &[f64], dofs: &DofMap, out: &mut [f64]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for (i, c) in contacts.iter().enumerate() {
        let world = c.frame.transpose() * Vec3::new(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
        if world == Vec3::zeros() {
            continue;
        }
        for (s, v, b) in &c.terms {
            let node = dofs.node_of[*s as usize][*v as usize];
            if node != NO_NODE {
                let f = b.transpose() * world;
                for k in 0..3 {
                    out[3 * node as usize + k] += f[k];
                }
            }
        }
    }
}

/// The Delassus operator through the step's Newton matrix,
/// `W = J (M + h^2 K)^-1 J^T = J H^-1 J^T / h^2`,
/// with H the step's Newton matrix whose factor `chol` holds (elastic stiffness and the
/// contact barrier included): the velocity response of the contacts to an impulse once
/// the elastic body reacts within the step. With it, friction's corrector is consistent
/// with the solve; the lumped `J M^-1 J^T` treats contact vertices as free particles, and
/// when `h^2 k / m` of a vertex is large (soft solids at animation time steps) the
/// staggered scheme then pumps energy into the body (measured: a sticking block rocks with
/// growing amplitude at dt = 0.01 s). Dense over the contacts: 3 solves per contact.
pub fn delassus_through_newton_matrix(
    contacts: &[FrictionContact],
    dofs: &DofMap,
    chol: &mut SparseCholesky,
    h: f64,
) -> BlockSparseDelassus {
    /// Right-hand sides per blocked solve (bounds the workspace to CHUNK x 3 x nodes).
    const CHUNK: usize = 48;
    let m = contacts.len();
    let n = dofs.node_count();
    let mut blocks = vec![Mat3::zeros(); m * m]; // blocks[i * m + j] = W_ij
    let mut cols = vec![0.0; 3 * n * CHUNK.min(3 * m)];
    // each contact's map on the free nodes only: (3 x index of the node, B_ik premultiplied by F_i)
    let maps: Vec<Vec<(usize, Mat3)>> = contacts
        .iter()
        .map(|c| {
            c.terms
                .iter()
                .filter_map(|(s, v, b)| {
                    let node = dofs.node_of[*s as usize][*v as usize];
                    (node != NO_NODE).then(|| (3 * node as usize, c.frame * b / (h * h)))
                })
                .collect()
        })
        .collect();
    for start in (0..3 * m).step_by(CHUNK) {
        let k = CHUNK.min(3 * m - start);
        // columns: J^T e_col for the unit impulses of this chunk, then H^-1 of them
        for c in 0..k {
            let (j, d) = ((start + c) / 3, (start + c) % 3);
            let col = &mut cols[3 * n * c..3 * n * (c + 1)];
            col.iter_mut().for_each(|v| *v = 0.0);
            // J^T of the unit impulse e_d at contact j: B_jk^T F_j^T e_d on its nodes only
            let world = contacts[j].frame.row(d).transpose();
            for (s, v, b) in &contacts[j].terms {
                let node = dofs.node_of[*s as usize][*v as usize];
                if node != NO_NODE {
                    let f = b.transpose() * world;
                    for q in 0..3 {
                        col[3 * node as usize + q] += f[q];
                    }
                }
            }
        }
        chol.solve_many_in_place(&mut cols[..3 * n * k], k);
        // column d of W_ij is F_i sum_k B_ik y_k / h^2, y = H^-1 J^T e_{3j+d}
        for c in 0..k {
            let (j, d) = ((start + c) / 3, (start + c) % 3);
            let y = &cols[3 * n * c..3 * n * (c + 1)];
            for (i, map) in maps.iter().enumerate() {
                let mut v = Vec3::zeros();
                for (q, fb) in map {
                    v += fb * Vec3::new(y[*q], y[q + 1], y[q + 2]);
                }
                blocks[i * m + j].set_column(d, &v);
            }
        }
    }
    // symmetrise the round-off: W_ij <- (W_ij + W_ji^T) / 2
    let rows: Vec<Vec<(usize, Mat3)>> = (0..m)
        .map(|i| (0..m).map(|j| (j, (blocks[i * m + j] + blocks[j * m + i].transpose()) * 0.5)).collect())
        .collect();
    BlockSparseDelassus::from_rows(rows).expect("consistent contact indices")
}

/// The corrector through the step's Newton matrix: the position change
/// `h dv = H^-1 J^T dr / h` (m) of the free nodes (3 per node) for an impulse change `dr`
/// (N s, 3 per contact, contact frames).
pub fn position_change_through_newton_matrix(
    contacts: &[FrictionContact],
    dr: &[f64],
    dofs: &DofMap,
    chol: &mut SparseCholesky,
    h: f64,
) -> Vec<f64> {
    let mut rhs = vec![0.0; 3 * dofs.node_count()];
    generalized(contacts, dr, dofs, &mut rhs);
    chol.solve_in_place(&mut rhs);
    rhs.iter_mut().for_each(|v| *v /= h);
    rhs
}
