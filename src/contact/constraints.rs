//! Linearised contact constraints of one step: for every pair and every contact point
//! within reach of the surface, `c_i = phi(x_lin) - offset + J_i (x - x_lin) >= 0`, with
//! J_i coupling the point's node and the nodes of the surface vertices around it.

use std::collections::{HashMap, HashSet};

use rayon::prelude::*;

use super::broadphase::{body_bounds, rounding_pad};
use super::surface::GuardRow;
use super::surface::GuardSearch;
use super::{ContactPair, Placement, RowKind, SurfaceCache};
use crate::body::Body;
use crate::math::Vec3;
use crate::solver::interior_point::LinearConstraints;
use crate::system::DofMap;

/// One constraint with its Jacobian on every vertex involved (free or not), so that its
/// impulse can be reported on each body.
#[derive(Clone, Debug)]
pub struct ContactRow {
    pub pair: u32,
    /// The contact point: a vertex of the pair's point body.
    pub point: u32,
    /// The surface's own potential, or a guard row on the distance to the mesh (or to one
    /// of its face groups), added where the smooth surface is not conservative (see
    /// `ContactSurface::guard_rows`).
    pub kind: RowKind,
    /// phi - offset at the linearisation point (m).
    pub value: f64,
    /// grad phi at the point (d c / d x_point).
    pub normal: Vec3,
    /// d c / d x_v for the surface body's vertices v.
    pub surface_jacobian: Vec<(u32, Vec3)>,
    /// Where on its edge an edge point's row acts (0..1, see `ContactPair::point_at`); 0
    /// for a vertex.
    pub along: f64,
}

/// The constraints of one solve: rows for reporting, and the same rows over the
/// unknowns for the solver.
#[derive(Clone, Debug, Default)]
pub struct ContactSet {
    pub rows: Vec<ContactRow>,
    pub linear: LinearConstraints,
    /// (pair, point, triangle): the mesh triangle closest to each point within reach at
    /// the linearisation (what [`Guarding::held`] collects over a substep's passes).
    pub closest: Vec<(u32, u32, u32)>,
    /// Pairs whose bodies' boxes were within reach of each other (the broadphase's
    /// survivors, see `broadphase.rs`): the pairs that were queried at all.
    pub pairs_in_reach: u32,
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

/// The state a linearisation reads, three views of it and the map between them: the
/// configuration `at` (per body slot, with the rigid frames), its unknowns `x` (3 per free
/// node, m) as `dofs` numbers them, and `end`, where vertices without a node (animated,
/// kinematic) are at the end of the substep (per body slot, m).
#[derive(Clone, Copy)]
pub struct LinearizationPoint<'a> {
    pub dofs: &'a DofMap,
    pub at: &'a Placement<'a>,
    pub x: &'a [f64],
    pub end: &'a [Vec<Vec3>],
}

/// Builds the constraints of every pair linearised at the configuration `at` (per body
/// slot), where the unknowns are `x` (a rigid body's rows reach its centre and rotation
/// through `x_i = c + R p_i`, `DofMap::vertex_nodes`). Vertices without a node (animated, kinematic) move to `end` during the solve,
/// so their motion enters each row's constant. `margin[p]` inflates pair p's search
/// radius by how far points and surface can approach each other in the step.
/// Rows whose Jacobian touches no unknown are dropped; a pair's interior vertices
/// (`ContactPair::interior`) get rows only when one of them reads within the margin.
/// A pair whose bodies' boxes are farther apart than the surface's reach (kernel radius
/// plus margin) is skipped (`broadphase.rs`: it has no row); the others' surfaces are
/// placed at `at`. On a rigid surface body the smooth surface's own row reaches the body's
/// nodes through [`SurfaceView::rigid_jacobian`](super::SurfaceView::rigid_jacobian).
/// Guard rows: see [`Guarding`].
pub fn linearize(
    pairs: &[ContactPair],
    surfaces: &mut SurfaceCache,
    bodies: &[Option<Body>],
    state: &LinearizationPoint,
    margin: &[f64],
    guarding: &Guarding,
) -> ContactSet {
    let LinearizationPoint { dofs, at, x, end } = *state;
    let Guarding { tol_len, guarded, held } = *guarding;
    let mut set = ContactSet { linear: LinearConstraints::new(), ..Default::default() };
    let bounds = body_bounds(at.positions);
    let positions = at.positions;
    for (p, pair) in pairs.iter().enumerate() {
        let (ss, ps) = (pair.surface_body.index as usize, pair.point_body.index as usize);
        debug_assert!(bodies[ss].is_some() && bodies[ps].is_some());
        let m = margin[p];
        let reach = surfaces.radius(pair.surface) + m.max(0.0) + rounding_pad(&bounds[ss]);
        if !bounds[ss].overlaps(&bounds[ps], reach) {
            continue;
        }
        set.pairs_in_reach += 1;
        surfaces.place(pair.surface, at);
        let surface = surfaces.view(pair.surface);
        let rigid_smooth = surface.frame().is_some() && surface.smooth().is_some();
        let memory = &pair.memory;
        let offset = pair.clearance();
        // a smooth sheet's self pair: its smooth potential ignores the point's neighbourhood,
        // its guard only the point's own triangles
        let sheet = surface.surface().is_two_sided();
        let sheet_self = pair.is_self() && surface.smooth().is_some() && sheet;
        // a point's rows and the mesh triangle closest to it
        type PointRows = (Vec<ContactRow>, Option<u32>);
        let rows_of = |(jac, guards): &mut (Vec<(u32, Vec3)>, Vec<GuardRow>), &v: &u32| -> PointRows {
            let seen = pair.seen(v);
            let along = match pair.is_edge_point(v) {
                true => match nearest_along(pair, &positions[ps], v, &surface, seen, m) {
                    Some(s) => s,
                    None => return (Vec::new(), None),
                },
                false => 0.0,
            };
            let q = pair.point_at(&positions[ps], v, along);
            let guard_row = |g: GuardRow| ContactRow {
                pair: p as u32,
                point: v,
                kind: g.kind,
                value: g.distance - offset,
                normal: g.gradient,
                surface_jacobian: g.jacobian,
                along,
            };
            // a solid's self pair sees its own body only within the kernel radius: beyond,
            // the background potential (the distance to the closest sample it sees, signed by
            // that sample's normal) is that of a part of its own surface lying alongside it,
            // whose sign says nothing (later passes add what the solve brings within reach;
            // a sheet's background is unsigned, and it keeps the margin)
            let reach_margin = if pair.is_self() && !sheet { 0.0 } else { m };
            let Some((phi, grad)) = surface.query(&q, reach_margin, seen, jac) else {
                if !sheet_self {
                    return (Vec::new(), None);
                }
                // a sheet's own neighbourhood beyond its one-ring: the mesh distance alone
                guards.clear();
                let search = GuardSearch { margin: m, tol_len, sticky: true, held: &[], seen };
                let closest = surface.guard_rows(&q, f64::INFINITY, &search, guards);
                return (guards.drain(..).map(guard_row).collect(), closest);
            };
            let mut rows = vec![ContactRow {
                pair: p as u32,
                point: v,
                kind: RowKind::Own,
                value: phi - offset,
                normal: grad,
                surface_jacobian: jac.clone(),
                along,
            }];
            guards.clear();
            let sticky = guarded.contains(&(p as u32, v))
                || memory.get(v).is_some_and(|m| m.guards.iter().any(|g| g.multiplier > 0.0));
            let before = held.get(&(p as u32, v)).map_or(&[][..], |h| &h[..]);
            let search = GuardSearch { margin: m, tol_len, sticky, held: before, seen };
            let closest = surface.guard_rows(&q, phi, &search, guards);
            if rigid_smooth {
                // forces at the closest triangle's corners with the row's exact rigid sum and moment
                let t = closest.or_else(|| surface.closest_point(&q, seen).map(|c| c.triangle));
                if let Some(t) = t {
                    surface.rigid_jacobian(t, &q, &grad, &mut rows[0].surface_jacobian);
                }
            }
            rows.extend(guards.drain(..).map(guard_row));
            (rows, closest)
        };
        // an interior vertex only once within reach of the surface (see `ContactPair::interior`)
        let interior_rows_of = |scratch: &mut (Vec<(u32, Vec3)>, Vec<GuardRow>), v: &u32| -> PointRows {
            let (rows, closest) = rows_of(scratch, v);
            if rows.iter().any(|r| r.value <= m) {
                (rows, closest)
            } else {
                (Vec::new(), None)
            }
        };
        let rows: Vec<PointRows> = if crate::parallel::inline() {
            let mut scratch = (Vec::new(), Vec::new());
            let boundary = pair.points.iter().map(|v| rows_of(&mut scratch, v)).collect::<Vec<_>>();
            let interior = pair.interior.iter().map(|v| interior_rows_of(&mut scratch, v));
            boundary.into_iter().chain(interior).collect()
        } else {
            let mut rows: Vec<PointRows> =
                pair.points.par_iter().map_init(|| (Vec::new(), Vec::new()), rows_of).collect();
            rows.par_extend(pair.interior.par_iter().map_init(|| (Vec::new(), Vec::new()), interior_rows_of));
            rows
        };
        let points = pair.points.iter().chain(&pair.interior);
        set.closest.extend(points.zip(&rows).filter_map(|(&v, r)| r.1.map(|t| (p as u32, v, t))));
        let rows = rows.into_iter().map(|r| r.0);
        for row in rows.into_iter().flatten() {
            let mut constant = row.value;
            let mut entries: Vec<(u32, Vec3, Vec3)> = Vec::with_capacity(1 + row.surface_jacobian.len());
            let mut push = |slot: usize, v: u32, j: Vec3| {
                let p = positions[slot][v as usize];
                if !dofs.is_free(slot, v as usize) {
                    constant += j.dot(&(end[slot][v as usize] - p));
                    return;
                }
                dofs.vertex_nodes(slot, v as usize, &p, x, |node, g| {
                    let gj = g * j;
                    // a rigid body's vertices share its two nodes: one entry per node
                    match entries.iter_mut().find(|e| e.0 == node) {
                        Some(e) => e.1 += gj,
                        None => entries.push((node, gj, crate::system::dofs::node_value(x, node))),
                    }
                });
            };
            pair.for_each_point_vertex(row.point, row.along, |v, w| push(ps, v, w * row.normal));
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

/// Samples along an edge at which [`nearest_along`] compares the mesh distance (its ends
/// are vertices with points of their own).
const EDGE_SAMPLES: [f64; 7] = [0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875];

/// Where along edge point `id`'s edge the seen mesh is nearest (among [`EDGE_SAMPLES`],
/// the unsigned mesh distance), if within the surface's reach (kernel radius + `margin`).
/// Two sheets' edges can cross with every vertex and midpoint clear of the other sheet;
/// the nearest place of an edge is where it would cross first.
fn nearest_along(
    pair: &ContactPair,
    positions: &[Vec3],
    id: u32,
    surface: &super::SurfaceView,
    seen: super::Seen,
    margin: f64,
) -> Option<f64> {
    let reach = surface.radius() + margin.max(0.0);
    let mesh = surface.mesh();
    let mut best: Option<(f64, f64)> = None;
    for s in EDGE_SAMPLES {
        let q = surface.to_local(&pair.point_at(positions, id, s));
        let bound = best.map_or(reach, |b| b.1.min(reach));
        if let Some(c) = mesh.closest_point_where(&q, bound, |t| seen.mesh.keeps(t)) {
            let d = c.distance.abs();
            if best.is_none_or(|b| d < b.1) {
                best = Some((s, d));
            }
        }
    }
    best.map(|b| b.0)
}

/// Which points of a smooth surface get guard rows on the distance to the mesh
/// (`ContactSurface::guard_rows`): those where the surface is not conservative by more
/// than `tol_len` (m); and, within reach, those that had guard rows before: in `guarded`
/// (pair, point), the previous pass's, or with a guard multiplier in the pair's memory, the
/// previous step's. (Otherwise a row added at one pass, which moved its point out to where
/// phi reads conservative, would be dropped at the next and let the point back in.)
///
/// `held`: per (pair, point), the triangles closest to it at the substep's earlier
/// linearisations (in the order first met); they get face rows (see
/// [`ContactSurface::guard_rows`](super::ContactSurface::guard_rows)).
#[derive(Clone, Copy, Debug)]
pub struct Guarding<'a> {
    pub tol_len: f64,
    pub guarded: &'a HashSet<(u32, u32)>,
    pub held: &'a HashMap<(u32, u32), Vec<u32>>,
}

/// What the penetration check found at a configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Penetration {
    /// m: the largest `max(0, offset - d)` over every contact point of every pair, d the
    /// signed distance to the surface mesh (angle-weighted pseudo-normal sign), whatever
    /// the surface model, found by an unbounded search (a point that went through a body
    /// counts, however deep). A point whose closest feature is an open edge or vertex of
    /// the mesh does not count (it is beside an open sheet, not through it).
    pub depth: f64,
    /// Contact points deeper than the tolerance by that measure.
    pub points_inside: u32,
    /// m: what drives the outer contact passes: `depth`, or the largest
    /// `max(0, offset - phi)` over the points within reach of the surface if larger (a row
    /// of the surface's own potential that the linearisation left violated).
    pub pass_depth: f64,
}

/// The penetration at the configuration `at` (surfaces are placed there); points deeper
/// than `tol_len` (m) count as inside. A pair whose point body's box is farther from its
/// surface body's box than the kernel radius and the offset is skipped: none of its
/// points can count.
///
/// A two-sided sheet's distance is unsigned: a point is too near it on either side. A
/// self pair counts only points within reach of its surface (a point's own body, beyond
/// the part it ignores, lies at a distance from it whose sign says nothing about an
/// inside).
pub fn penetration(pairs: &[ContactPair], surfaces: &mut SurfaceCache, at: &Placement, tol_len: f64) -> Penetration {
    // a NaN depth counts as infinitely deep, not as clear (f64::max would drop it)
    let clean = |d: f64| if d.is_nan() { f64::INFINITY } else { d.max(0.0) };
    let mut out = Penetration::default();
    let bounds = body_bounds(at.positions);
    for pair in pairs.iter() {
        let (ss, ps) = (pair.surface_body.index as usize, pair.point_body.index as usize);
        let offset = pair.clearance();
        let reach = surfaces.radius(pair.surface) + offset.max(0.0) + rounding_pad(&bounds[ss]);
        if !bounds[ss].overlaps(&bounds[ps], reach) {
            continue;
        }
        surfaces.place(pair.surface, at);
        let surface = surfaces.view(pair.surface);
        let mesh = surface.mesh();
        let depth = |&v: &u32| -> (f64, f64) {
            let seen = pair.seen(v);
            // an edge point: where its edge comes nearest (no nearer part: nothing to count)
            let along = match pair.is_edge_point(v) {
                true => nearest_along(pair, &at.positions[ps], v, &surface, seen, f64::INFINITY),
                false => Some(0.0),
            };
            let Some(along) = along else { return (0.0, 0.0) };
            let q = pair.point_at(&at.positions[ps], v, along);
            let geometric = match surface.closest_point(&q, seen) {
                Some(c) if pair.is_self() && c.distance.abs() > reach => 0.0,
                Some(c) if !(c.distance < 0.0 && mesh.on_boundary(&c)) => clean(offset - c.distance),
                Some(_) => 0.0,
                // no closest point: a mesh without triangles has no inside, unless q is NaN
                None => clean(if q.iter().all(|c| c.is_finite()) { 0.0 } else { f64::NAN }),
            };
            let own = surface.potential_in_range(&q, seen).map_or(0.0, |phi| clean(offset - phi));
            if pair.is_edge_point(v) {
                // an edge's row holds its nearest sample at the linearisation, its neighbours
                // come within round-off of the clearance: it counts once it is half-way in
                let count = |d: f64| if d > 0.5 * offset { d } else { 0.0 };
                return (count(geometric), count(own));
            }
            (geometric, own)
        };
        // interior vertices too: a body crushed through its own boundary carries them out
        let depths: Vec<(f64, f64)> = if crate::parallel::inline() {
            pair.points.iter().chain(&pair.interior).map(depth).collect()
        } else {
            pair.points.par_iter().chain(&pair.interior).map(depth).collect()
        };
        for (g, own) in depths {
            out.depth = out.depth.max(g);
            out.pass_depth = out.pass_depth.max(g).max(own);
            if g > tol_len {
                out.points_inside += 1;
            }
        }
    }
    out
}

/// An edge whose midpoint is inside a surface by more than this fraction of its length has
/// gone through it: not a chord over a ridge between two held ends (the vertex-face
/// model lets an edge dip between its constrained vertices: 2.5 mm for a 3.3 cm edge over a
/// 90-degree edge, 1 mm where a box corner slips over the one below).
pub const EDGE_THROUGH: f64 = 0.1;

/// m: the largest `max(0, offset - d)` over the midpoints of the point bodies' surface edges
/// whose two ends are contact points of the pair and which are deeper than [`EDGE_THROUGH`]
/// x the edge's length, d the signed distance to the surface mesh (as for
/// [`Penetration::depth`]; midpoints whose closest feature is an open edge or vertex do not
/// count), at `at` (surfaces are moved there). The vertices alone are blind to two
/// bodies whose edges cross: two 1-cell cubes sink into each other with every vertex on or
/// outside the other's mesh while a bottom edge of the upper one runs through the lower one
/// (the vertex-face model constrains vertices only). Reported in `max_penetration`; it does
/// not drive the contact passes (nothing constrains an edge).
///
/// A two-sided sheet and a self pair: as [`penetration`], an edge seeing what its first
/// end sees.
pub fn edge_penetration(
    pairs: &[ContactPair],
    surfaces: &mut SurfaceCache,
    bodies: &[Option<Body>],
    at: &Placement,
) -> f64 {
    let clean = |d: f64| if d.is_nan() { f64::INFINITY } else { d.max(0.0) };
    let mut worst = 0.0f64;
    let bounds = body_bounds(at.positions);
    for pair in pairs.iter() {
        let (ss, ps) = (pair.surface_body.index as usize, pair.point_body.index as usize);
        let reach = surfaces.radius(pair.surface) + pair.clearance().max(0.0) + rounding_pad(&bounds[ss]);
        if !bounds[ss].overlaps(&bounds[ps], reach) {
            continue;
        }
        let Some(body) = bodies[ps].as_ref() else { continue };
        let triangles = body.surface_triangles();
        if triangles.is_empty() {
            continue;
        }
        let at_ps = &at.positions[ps];
        let mut is_point = vec![false; at_ps.len()];
        for &v in pair.points.iter().filter(|&&v| v < pair.edge_base) {
            is_point[v as usize] = true;
        }
        // each edge of a closed mesh once (where it runs from the lower index; an open edge
        // running the other way is left out)
        let mut midpoints = Vec::new();
        for tri in triangles {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a < b && is_point[a as usize] && is_point[b as usize] {
                    let (x, y) = (at_ps[a as usize], at_ps[b as usize]);
                    midpoints.push((0.5 * (x + y), (y - x).norm(), a));
                }
            }
        }
        surfaces.place(pair.surface, at);
        let surface = surfaces.view(pair.surface);
        let offset = pair.clearance();
        let mesh = surface.mesh();
        let depth = |(q, length, a): &(Vec3, f64, u32)| match surface.closest_point(q, pair.seen(*a)) {
            Some(c) if pair.is_self() && c.distance.abs() > reach => 0.0,
            Some(c) if !(c.distance < 0.0 && mesh.on_boundary(&c)) => {
                let d = clean(offset - c.distance);
                if d > EDGE_THROUGH * length {
                    d
                } else {
                    0.0
                }
            }
            _ => 0.0,
        };
        let deepest = if crate::parallel::inline() {
            midpoints.iter().map(depth).fold(0.0, f64::max)
        } else {
            midpoints.par_iter().map(depth).reduce(|| 0.0, f64::max)
        };
        worst = worst.max(deepest);
    }
    worst
}

/// The largest gap between the linearised and the true constraint values at the
/// configuration `at` (whose unknowns are `x`), over the rows of `set`; the surfaces of the
/// pairs with rows are placed at `at`.
pub fn linearization_error(
    set: &ContactSet,
    pairs: &[ContactPair],
    surfaces: &mut SurfaceCache,
    at: &Placement,
    x: &[f64],
) -> f64 {
    let mut lin = vec![0.0; set.linear.len()];
    set.linear.eval(x, &mut lin);
    place_pairs_with_rows(set, pairs, surfaces, at);
    let surfaces = &*surfaces;
    let gap = |(row, c): (&ContactRow, &f64)| {
        let pair = &pairs[row.pair as usize];
        let q = pair.point_at(&at.positions[pair.point_body.index as usize], row.point, row.along);
        let phi = surfaces.view(pair.surface).row_potential(&q, row.kind, pair.seen(row.point));
        let e = (phi - pair.clearance() - c).abs();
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

/// Places the surfaces of the pairs that have rows in `set` at `at` (each once).
pub fn place_pairs_with_rows(set: &ContactSet, pairs: &[ContactPair], surfaces: &mut SurfaceCache, at: &Placement) {
    let mut done = vec![false; pairs.len()];
    for row in &set.rows {
        if !std::mem::replace(&mut done[row.pair as usize], true) {
            surfaces.place(pairs[row.pair as usize].surface, at);
        }
    }
}

/// Adds each row's impulse `h lambda_i J_i` to the per-vertex impulses of both bodies. On a
/// rigid surface body a smooth surface's own row has no per-vertex Jacobian: its vectors
/// are forces at the closest triangle's corners with the row's exact sum and moment
/// ([`SurfaceView::rigid_jacobian`](super::SurfaceView::rigid_jacobian)), so the body's
/// reported impulses add up to its momentum change and its angular one.
pub fn add_impulses(set: &ContactSet, pairs: &[ContactPair], lambda: &[f64], h: f64, impulses: &mut [Vec<Vec3>]) {
    for (row, &l) in set.rows.iter().zip(lambda) {
        let pair = &pairs[row.pair as usize];
        let r = h * l;
        let body = &mut impulses[pair.point_body.index as usize];
        pair.for_each_point_vertex(row.point, row.along, |v, w| body[v as usize] += (r * w) * row.normal);
        for &(v, j) in &row.surface_jacobian {
            impulses[pair.surface_body.index as usize][v as usize] += r * j;
        }
    }
}

#[cfg(test)]
#[path = "constraints_tests.rs"]
mod tests;
