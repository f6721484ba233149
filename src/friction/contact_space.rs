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

use crate::contact::{ContactPair, ContactRow, ContactSet, Placement, RowKind, SurfaceCache, SurfaceView};
use crate::math::{Mat3, Vec3};
use crate::system::dofs::unknown_index;
use crate::system::DofMap;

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
    /// The same map over the unknowns: `v_rel = sum_n N_n qdot_n` over (node, N_n), one
    /// entry per node (a rigid body's vertices all reach its two nodes); see [`node_terms`].
    pub nodes: Vec<(u32, Mat3)>,
}

/// The velocity map `terms` (per vertex) over the unknowns, at the configuration `at`
/// where the unknowns are `x`: `N_n = sum_k B_k G_kn^T` (`DofMap::vertex_nodes`), so a
/// world impulse `f` at the contact is the generalised force `N_n^T f` on node n. Vertices
/// without unknowns drop out. Nodes in order of first appearance.
pub fn node_terms(terms: &[(u32, u32, Mat3)], dofs: &DofMap, at: &[Vec<Vec3>], x: &[f64]) -> Vec<(u32, Mat3)> {
    let mut out: Vec<(u32, Mat3)> = Vec::with_capacity(terms.len());
    for (s, v, b) in terms {
        let (s, v) = (*s as usize, *v as usize);
        dofs.vertex_nodes(s, v, &at[s][v], x, |node, g| {
            let n = b * g.transpose();
            match out.iter_mut().find(|e| e.0 == node) {
                Some(e) => e.1 += n,
                None => out.push((node, n)),
            }
        });
    }
    out
}

/// Builds the friction contacts for the rows i of `set` that are `loaded(i)` (a
/// multiplier that is not negligible) and whose pair has friction, at the configuration
/// `at` (per body slot; the surfaces of the pairs with rows are placed there) where the
/// unknowns are `x`.
pub fn friction_contacts(
    set: &ContactSet,
    loaded: impl Fn(usize) -> bool,
    pairs: &[ContactPair],
    surfaces: &mut SurfaceCache,
    at: &Placement,
    dofs: &DofMap,
    x: &[f64],
) -> Vec<FrictionContact> {
    crate::contact::constraints::place_pairs_with_rows(set, pairs, surfaces, at);
    let mut out = Vec::new();
    let mut weights = Vec::new();
    let positions = at.positions;
    for (i, row) in set.rows.iter().enumerate() {
        let pair = &pairs[row.pair as usize];
        if !loaded(i) || pair.params.friction <= 0.0 {
            continue;
        }
        let surface = surfaces.view(pair.surface);
        if let Some(c) = velocity_map(pair, surface, row, positions, &mut weights) {
            let nodes = node_terms(&c.terms, dofs, positions, x);
            out.push(FrictionContact { row: i as u32, pair: row.pair, mu: pair.params.friction, nodes, ..c });
        }
    }
    out
}

/// The frame and velocity map of contact point `point` of `pair` at `at` (of its guard row:
/// the polygonal map on the mesh), `surface` the pair's surface placed at `at`; `None` where
/// the normal is undefined. Its `nodes` are left empty (see [`node_terms`]). On a rigid
/// body's surface (kept in its body frame) the query is made in the body frame and the
/// normals are rotated to world axes: the same map.
pub fn velocity_map(
    pair: &ContactPair,
    surface: SurfaceView,
    row: &ContactRow,
    at: &[Vec<Vec3>],
    weights: &mut Vec<(u32, f64)>,
) -> Option<FrictionContact> {
    let (ss, ps) = (pair.surface_body.index, pair.point_body.index);
    let (point, kind) = (row.point, row.kind);
    let seen = pair.seen(point);
    let q = pair.point_at(&at[ps as usize], point, row.along);
    let mut terms = Vec::new();
    pair.for_each_point_vertex(point, row.along, |v, w| terms.push((ps, v, Mat3::identity() * w)));
    let point_terms = terms.len();
    let smooth = surface.smooth().filter(|_| kind == RowKind::Own);
    let normal = match smooth {
        Some(s) => {
            let ql = surface.to_local(&q);
            let (_, g) = s.potential_gradient_among(&ql, seen.smooth);
            let n = surface.rotate(&g).try_normalize(1e-300)?;
            s.weights_among(&ql, seen.smooth, weights);
            let tris = s.triangles();
            for &(smp, w) in weights.iter() {
                // the sample's surface point moves with sum_k beta_k v_k of its parent
                // a sheet's sample faces the point (see `ImplicitSurface::set_two_sided`)
                let qs = minimal_rotation(&surface.rotate(&s.sample_normal_facing(smp, &ql)), &n) * -w;
                let beta = s.sample_beta(smp);
                for (k, &v) in tris[s.sample_triangle(smp) as usize].iter().enumerate() {
                    terms.push((ss, v, qs * beta[k]));
                }
            }
            n
        }
        None => {
            let c = match kind {
                RowKind::Own => surface.closest_point(&q, seen)?,
                _ => surface.row_closest(&q, kind, seen)?,
            };
            terms.extend(surface.mesh().closest_weights(&c).map(|(v, beta)| (ss, v, Mat3::identity() * -beta)));
            c.gradient.try_normalize(1e-300)?
        }
    };
    // merge repeated vertices (a vertex shared by several triangles of the neighbourhood)
    terms[point_terms..].sort_by_key(|t| (t.0, t.1));
    let mut merged: Vec<(u32, u32, Mat3)> = Vec::with_capacity(terms.len());
    for t in terms {
        match merged.last_mut() {
            Some(last) if last.0 == t.0 && last.1 == t.1 => last.2 += t.2,
            _ => merged.push(t),
        }
    }
    let frame = contact_frame(&normal);
    Some(FrictionContact { row: 0, pair: 0, point, kind, frame, mu: 0.0, terms: merged, nodes: Vec::new() })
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
/// `inverse_mass` per node (3 x 3): `I / m` for a vertex or a rigid body's centre, the
/// world inverse inertia for its rotation (the rigid body's 6 x 6 effective mass, block
/// diagonal about its centre).
pub fn lumped_delassus(contacts: &[FrictionContact], inverse_mass: &[Mat3]) -> BlockSparseDelassus {
    // per node: the contacts touching it with their frame-rotated maps F_i N_in
    let mut by_node: Vec<Vec<(usize, Mat3)>> = vec![Vec::new(); inverse_mass.len()];
    for (i, c) in contacts.iter().enumerate() {
        for (node, b) in &c.nodes {
            by_node[*node as usize].push((i, c.frame * b));
        }
    }
    let mut triplets = Vec::new();
    for (node, list) in by_node.iter().enumerate() {
        let inv_m = &inverse_mass[node];
        for (i, fi) in list {
            for (j, fj) in list {
                triplets.push((*i, *j, fi * inv_m * fj.transpose()));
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
fn generalized(contacts: &[FrictionContact], r: &[f64], out: &mut [f64]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for (i, c) in contacts.iter().enumerate() {
        let world = c.frame.transpose() * Vec3::new(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
        if world == Vec3::zeros() {
            continue;
        }
        for (node, b) in &c.nodes {
            let f = b.transpose() * world;
            for k in 0..3 {
                out[unknown_index(*node, k)] += f[k];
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
/// growing amplitude at dt = 0.01 s). Dense over the contacts.
///
/// With `H = P^T L L^T P`, `W = Y^T Y / h^2` for `Y = L^-1 P J^T`: one forward
/// triangular solve per contact direction (3 per contact, all in one blocked pass) and a
/// product, half the triangular work of solving `H X = J^T` (in blocks of columns, then
/// `W = J X / h^2` through each contact's nodes: when `Y` would exceed [`DELASSUS_Y_MAX`],
/// or when the dense product would cost more than the second triangular pass and the
/// sparse one, as with many contacts on few unknowns).
pub fn delassus_through_newton_matrix(
    contacts: &[FrictionContact],
    dofs: &DofMap,
    chol: &mut SparseCholesky,
    h: f64,
    scratch: &mut Vec<Mat3>,
) -> BlockSparseDelassus {
    let m = contacts.len();
    let n = dofs.node_count();
    let work = DelassusWork::of(contacts, dofs, chol);
    // the m^2 unsymmetrised blocks, in room kept from call to call (megabytes at a few
    // hundred contacts: fresh pages each time cost more than filling them)
    scratch.clear();
    scratch.resize(m * m, Mat3::zeros());
    let blocks = &mut scratch[..];
    if 9 * n * m <= DELASSUS_Y_MAX && work.product <= work.full {
        delassus_blocks_by_forward_solves(contacts, dofs, chol, h, blocks);
    } else {
        delassus_blocks_by_full_solves(contacts, dofs, chol, h, blocks);
    }
    // symmetrise the round-off: W_ij <- (W_ij + W_ji^T) / 2
    BlockSparseDelassus::from_dense(m, |i, j| (blocks[i * m + j] + blocks[j * m + i].transpose()) * 0.5)
}

/// The work of [`delassus_through_newton_matrix`] (multiply-adds, about).
#[derive(Clone, Copy, Debug)]
pub struct DelassusWork {
    /// The forward triangular solves of the `3m` columns `J^T e`: `3m` x the factor's
    /// nonzeros.
    pub forward: f64,
    /// The dense product `Y^T Y`: `(3m)^2 / 2` dot products over the `3n` rows.
    pub product: f64,
    /// Instead of the product: the second triangular pass of full solves, and then each
    /// `W_ij` column as `F_i N_i y` over contact i's nodes only (the dearer with many
    /// unknowns, the cheaper with many contacts on few: rigid bodies have 2 nodes each).
    pub full: f64,
}

impl DelassusWork {
    /// For `contacts` on the unknowns `dofs` whose Newton matrix `chol` holds.
    pub fn of(contacts: &[FrictionContact], dofs: &DofMap, chol: &SparseCholesky) -> DelassusWork {
        let (cols, rows) = ((3 * contacts.len()) as f64, dofs.unknown_count() as f64);
        let factor = chol.factor_bytes() as f64 / 8.0;
        let node_terms: usize = contacts.iter().map(|c| c.nodes.len()).sum();
        DelassusWork {
            forward: cols * factor,
            product: 0.5 * cols * cols * rows,
            full: cols * (factor + 9.0 * node_terms as f64),
        }
    }

    /// The whole, by the cheaper of the two ways.
    pub fn total(&self) -> f64 {
        self.forward + self.product.min(self.full)
    }
}

/// The largest `Y = L^-1 P J^T` [`delassus_through_newton_matrix`] forms (f64 entries:
/// 32 MB); beyond it the columns go through full solves in blocks.
pub const DELASSUS_Y_MAX: usize = 1 << 22;

/// The blocks `W_ij` (row-major over contacts, unsymmetrised) as `Y^T Y / h^2`, into
/// `blocks` (m^2).
fn delassus_blocks_by_forward_solves(
    contacts: &[FrictionContact],
    dofs: &DofMap,
    chol: &mut SparseCholesky,
    h: f64,
    blocks: &mut [Mat3],
) {
    let m = contacts.len();
    let n = dofs.node_count();
    let (rows, cols) = (3 * n, 3 * m);
    let mut y = vec![0.0; rows * cols];
    for col in 0..cols {
        unit_impulse_column(contacts, col, &mut y[rows * col..rows * (col + 1)]);
    }
    chol.forward_solve_many_in_place(&mut y, cols);
    // W = Y^T Y / h^2, 3m x 3m column-major
    let mut w = vec![0.0; cols * cols];
    if chol.is_supernodal() {
        // faer's product, where the factor's dense kernels run (see DenseKernels)
        let yr = faer::MatRef::from_column_major_slice(&y, rows, cols);
        let wm = faer::MatMut::from_column_major_slice_mut(&mut w, cols, cols);
        chol.kernels.run(|| {
            faer::linalg::matmul::matmul(wm, faer::Accum::Replace, yr.transpose(), yr, 1.0 / (h * h), faer::Par::Seq)
        });
    } else {
        // small factors: dot products over the rows where both columns may be nonzero
        let first: Vec<usize> =
            y.chunks_exact(rows).map(|c| c.iter().position(|&v| v != 0.0).unwrap_or(rows)).collect();
        for a in 0..cols {
            for b in a..cols {
                let from = first[a].max(first[b]);
                let (ya, yb) = (&y[rows * a + from..rows * (a + 1)], &y[rows * b + from..rows * (b + 1)]);
                let dot = ya.iter().zip(yb).map(|(p, q)| p * q).sum::<f64>() / (h * h);
                w[a * cols + b] = dot;
                w[b * cols + a] = dot;
            }
        }
    }
    for i in 0..m {
        for j in 0..m {
            blocks[i * m + j] = Mat3::from_fn(|a, d| w[(3 * j + d) * cols + 3 * i + a]);
        }
    }
}

/// `J^T e_col` over the free nodes (3 per node) into `out`: the generalised force of a
/// unit impulse along direction `col % 3` of contact `col / 3`'s frame.
fn unit_impulse_column(contacts: &[FrictionContact], col: usize, out: &mut [f64]) {
    let (j, d) = (col / 3, col % 3);
    out.iter_mut().for_each(|v| *v = 0.0);
    let world = contacts[j].frame.row(d).transpose();
    for (node, b) in &contacts[j].nodes {
        let f = b.transpose() * world;
        for q in 0..3 {
            out[unknown_index(*node, q)] += f[q];
        }
    }
}

/// The blocks `W_ij` (row-major over contacts, unsymmetrised) from full solves
/// `y = H^-1 J^T e` in blocks of columns: `W_ij` column d is `F_i sum_k B_ik y_k / h^2`,
/// into `blocks` (m^2; every entry is written).
fn delassus_blocks_by_full_solves(
    contacts: &[FrictionContact],
    dofs: &DofMap,
    chol: &mut SparseCholesky,
    h: f64,
    blocks: &mut [Mat3],
) {
    /// Right-hand sides per blocked solve (bounds the workspace to CHUNK x 3 x nodes).
    const CHUNK: usize = 48;
    let m = contacts.len();
    let n = dofs.node_count();
    let mut cols = vec![0.0; 3 * n * CHUNK.min(3 * m)];
    // each contact's map on the free nodes only: (3 x index of the node, B_ik premultiplied by F_i)
    let maps: Vec<Vec<(usize, Mat3)>> = contacts
        .iter()
        .map(|c| c.nodes.iter().map(|(node, b)| (unknown_index(*node, 0), c.frame * b / (h * h))).collect())
        .collect();
    for start in (0..3 * m).step_by(CHUNK) {
        let k = CHUNK.min(3 * m - start);
        for c in 0..k {
            unit_impulse_column(contacts, start + c, &mut cols[3 * n * c..3 * n * (c + 1)]);
        }
        chol.solve_many_in_place(&mut cols[..3 * n * k], k);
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
    let mut rhs = vec![0.0; dofs.unknown_count()];
    generalized(contacts, dr, &mut rhs);
    chol.solve_in_place(&mut rhs);
    rhs.iter_mut().for_each(|v| *v /= h);
    rhs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::cholesky::FactorKind;
    use crate::solver::sparse::BlockPattern;
    use crate::solver::BlockSparseMatrix;
    use crate::system::NO_NODE;
    use nalgebra::DMatrix;

    /// Both ways of forming `J H^-1 J^T / h^2` (forward solves and a product; full solves)
    /// against the dense inverse, for three contacts whose maps touch free nodes and a
    /// vertex without a node, one contact sharing nodes with another.
    #[test]
    fn delassus_through_the_factor_matches_the_dense_inverse() {
        // 6 nodes in a chain of coupled 3x3 blocks plus a diagonal shift: SPD
        let stencils: Vec<[u32; 2]> = (0..5).map(|i| [i, i + 1]).collect();
        let mut a = BlockSparseMatrix::new(BlockPattern::from_stencils(6, stencils.iter().map(|s| &s[..])));
        for (k, s) in stencils.iter().enumerate() {
            let t = 0.1 * k as f64;
            let b = Mat3::new(2.0 + t, 0.3, -0.2, 0.3, 1.0, 0.1 + t, -0.2, 0.1 + t, 1.5);
            a.add_block(s[0], s[0], &b);
            a.add_block(s[1], s[1], &b);
            a.add_block(s[0], s[1], &(-b * 0.9));
        }
        for i in 0..6 {
            a.add_block(i, i, &(Mat3::identity() * 0.2));
        }
        let dofs = DofMap {
            node_of: vec![vec![0, 1, 2, 3, 4, 5, NO_NODE]],
            vertex_of: (0..6).map(|v| (0, v)).collect(),
            ..Default::default()
        };
        let at = vec![vec![Vec3::zeros(); 7]];
        let b = |s: f64| Mat3::new(1.0, 0.2 * s, 0.0, -0.1, 1.0, 0.3 * s, 0.0, 0.1, 1.0 - 0.2 * s);
        let contact = |normal: Vec3, terms: Vec<(u32, u32, Mat3)>| FrictionContact {
            row: 0,
            pair: 0,
            point: terms[0].1,
            frame: crate::friction::transport::contact_frame(&normal.normalize()),
            mu: 0.5,
            kind: crate::contact::RowKind::Own,
            nodes: node_terms(&terms, &dofs, &at, &[0.0; 18]),
            terms,
        };
        let contacts = vec![
            contact(Vec3::new(0.0, 1.0, 0.0), vec![(0, 0, Mat3::identity()), (0, 6, -b(1.0))]),
            contact(Vec3::new(0.3, 1.0, -0.2), vec![(0, 2, Mat3::identity()), (0, 3, -b(0.5)), (0, 6, -b(2.0))]),
            contact(Vec3::new(-0.1, 0.7, 0.5), vec![(0, 5, Mat3::identity()), (0, 3, -b(-1.0))]),
        ];
        let h = 0.01;
        // the known answer: J (3m x 3n over the free nodes) times the dense inverse
        let dense = DMatrix::from_fn(18, 18, |r, c| a.get(r, c));
        let inv = dense.try_inverse().expect("SPD");
        let mut j = DMatrix::<f64>::zeros(9, 18);
        for (i, c) in contacts.iter().enumerate() {
            for (_, v, bk) in &c.terms {
                let node = dofs.node_of[0][*v as usize];
                if node != NO_NODE {
                    let fb = c.frame * bk;
                    for (r, col) in block_entries() {
                        j[(3 * i + r, unknown_index(node, col))] += fb[(r, col)];
                    }
                }
            }
        }
        let w_exact = &j * inv * j.transpose() / (h * h);
        let scale = w_exact.amax();
        // both factor kinds' forward solves and products, and the full solves
        for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
            let mut chol = SparseCholesky::new();
            chol.kind = kind;
            chol.factorize(&a).unwrap();
            assert_eq!(chol.is_supernodal(), kind == FactorKind::Supernodal);
            let w = delassus_through_newton_matrix(&contacts, &dofs, &mut chol, h, &mut Vec::new());
            let mut full = vec![Mat3::zeros(); contacts.len() * contacts.len()];
            delassus_blocks_by_full_solves(&contacts, &dofs, &mut chol, h, &mut full);
            for i in 0..3 {
                for k in 0..3 {
                    let wf = w.block(i, k).expect("dense over the contacts");
                    for (r, c) in block_entries() {
                        let exact = w_exact[(3 * i + r, 3 * k + c)];
                        // round-off of an 18-unknown factorisation: 1e-12 of the largest entry
                        let err = (wf[(r, c)] - exact).abs();
                        assert!(err < 1e-12 * scale, "{kind:?} W[{i},{k}]({r},{c}) {} vs {exact}", wf[(r, c)]);
                        assert!((full[3 * i + k][(r, c)] - exact).abs() < 1e-12 * scale);
                        // exactly symmetric
                        assert_eq!(wf[(r, c)], w.block(k, i).unwrap()[(c, r)]);
                    }
                }
            }
        }
    }

    /// The 9 index pairs of a 3x3 block.
    fn block_entries() -> impl Iterator<Item = (usize, usize)> {
        (0..3).flat_map(|r| (0..3).map(move |c| (r, c)))
    }
}
