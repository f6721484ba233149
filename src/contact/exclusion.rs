//! A self pair's exclusion: per contact point, the triangles of its own body's surface that
//! it does not see, fixed from the rest shape when the pair is declared.
//!
//! A point of a body always lies on its own surface, where that surface reads phi = 0
//! (and, seen from a sheet's side, -thickness / 2 short of its clearance): contact against
//! the whole surface would push every point off itself. So a point ignores its own
//! triangles (the one-ring, which it moves with) and every triangle that came within
//! [`EXCLUSION_RADII`] kernel radii of it at rest, and is kept off the rest: parts of the
//! body that were far from it at rest and came near by folding or coiling.
//!
//! Why more than one kernel radius: the MLS potential is a normalised weighted mean, so a
//! single coplanar sample entering a point's kernel, however small its weight, makes phi
//! read that sample's plane distance, 0 on a flat sheet. A sheet compressed in its plane,
//! or a solid squashed along its surface, brings samples beyond the rest radius into the
//! kernel: two radii keep a point blind to its own neighbourhood under compression up to
//! one half (cloth buckles long before that). The cost: a fold tighter than about two
//! kernel radii across is not resolved by the self pair (bending resists such folds).

use super::Seen;
use crate::error::Result;
use crate::implicit::{closest_point_on_triangle, TriangleFilter};
use crate::math::Vec3;

/// How many kernel radii around a point's rest position its own surface is ignored.
pub const EXCLUSION_RADII: f64 = 2.0;

/// Per vertex of the point body, the sorted triangles it does not see (CSR: vertex v's are
/// `triangles[first[v]..first[v + 1]]`); empty for a pair of two bodies. `ring`: for a
/// sheet (whose mesh distance is unsigned), the triangles its mesh distance does not see,
/// only its own (the one-ring: a point of a flat sheet is an edge's height or more from
/// every other triangle, so the polygonal distance resolves folds down to that); empty
/// for a solid, whose mesh distance ignores the same triangles as its smooth potential (a
/// signed distance to its own surface beside a point is tangent there, its sign
/// undefined).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Exclusion {
    first: Vec<u32>,
    triangles: Vec<u32>,
    ring_first: Vec<u32>,
    ring: Vec<u32>,
}

impl Exclusion {
    /// The exclusion of a body against itself: for each of `points`, the triangles within
    /// `radius` (m) of its rest position `rest[v]` (closest-point distance) and those it is a
    /// corner of. `OutOfMemory` when the lists do not fit.
    ///
    /// `sheet`: the body is a two-sided sheet; its mesh distance then ignores only each
    /// point's own triangles. `edges`: the edges whose midpoints are contact points
    /// `rest.len() + k` (`ContactPair::edges`); such a point ignores what either end does.
    pub fn of_rest_shape(
        rest: &[Vec3],
        triangles: &[[u32; 3]],
        points: &[u32],
        edges: &[[u32; 2]],
        radius: f64,
        sheet: bool,
    ) -> Result<Exclusion> {
        let cells = TriangleCells::new(rest, triangles, radius)?;
        let ids = rest.len() + edges.len();
        let mut first = crate::alloc::filled(ids + 1, 0u32, "the self pair's exclusion")?;
        let mut is_point = crate::alloc::filled(ids, false, "the self pair's exclusion")?;
        points.iter().for_each(|&v| is_point[v as usize] = true);
        let mut lists: Vec<u32> = Vec::new();
        let mut near = Vec::new();
        for v in 0..ids {
            if is_point[v] {
                let (q, corners) = match v.checked_sub(rest.len()) {
                    None => (rest[v], [v as u32, v as u32]),
                    Some(k) => {
                        let [a, b] = edges[k];
                        (0.5 * (rest[a as usize] + rest[b as usize]), [a, b])
                    }
                };
                cells.near(rest, triangles, &q, radius, corners, &mut near);
                lists.try_reserve(near.len()).map_err(|_| {
                    crate::alloc::out_of_memory::<u32>("the self pair's exclusion", lists.len() + near.len())
                })?;
                lists.extend_from_slice(&near);
            }
            first[v + 1] = lists.len() as u32;
        }
        let (ring_first, ring) =
            if sheet { one_rings(rest.len(), triangles, edges)? } else { (Vec::new(), Vec::new()) };
        Ok(Exclusion { first, triangles: lists, ring_first, ring })
    }

    /// What point `v` sees: every triangle for a pair of two bodies, all but its own
    /// neighbourhood for a self pair (see the fields).
    pub fn seen(&self, v: u32) -> Seen<'_> {
        if self.first.is_empty() {
            return Seen::ALL;
        }
        let v = v as usize;
        let smooth = TriangleFilter::Except(&self.triangles[self.first[v] as usize..self.first[v + 1] as usize]);
        let mesh = match self.ring_first.is_empty() {
            true => smooth,
            false => TriangleFilter::Except(&self.ring[self.ring_first[v] as usize..self.ring_first[v + 1] as usize]),
        };
        Seen { smooth, mesh }
    }
}

/// Per vertex, the triangles it is a corner of, sorted (CSR); then per edge k (id
/// `vertices + k`) those of either end.
fn one_rings(vertices: usize, triangles: &[[u32; 3]], edges: &[[u32; 2]]) -> Result<(Vec<u32>, Vec<u32>)> {
    let mut first = crate::alloc::filled(vertices + 1, 0u32, "the self pair's one-rings")?;
    triangles.iter().flatten().for_each(|&v| first[v as usize + 1] += 1);
    for v in 1..first.len() {
        first[v] += first[v - 1];
    }
    let mut ring = crate::alloc::filled(3 * triangles.len(), 0u32, "the self pair's one-rings")?;
    let mut fill = first.clone();
    // triangles in ascending order: each vertex's list comes out sorted
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            ring[fill[v as usize] as usize] = t as u32;
            fill[v as usize] += 1;
        }
    }
    let of = |v: u32| &ring[first[v as usize] as usize..first[v as usize + 1] as usize];
    let mut edge_rings: Vec<u32> = Vec::new();
    let mut edge_first = crate::alloc::vec_with_capacity(edges.len(), "the self pair's one-rings")?;
    for &[a, b] in edges {
        let mut both: Vec<u32> = of(a).iter().chain(of(b)).copied().collect();
        both.sort_unstable();
        both.dedup();
        edge_rings.try_reserve(both.len()).map_err(|_| {
            crate::alloc::out_of_memory::<u32>("the self pair's one-rings", edge_rings.len() + both.len())
        })?;
        edge_rings.extend_from_slice(&both);
        edge_first.push(edge_rings.len() as u32);
    }
    let total = ring.len() as u32;
    let want = first.len() + edges.len();
    crate::alloc::reserve(&mut first, want, "the self pair's one-rings")?;
    first.extend(edge_first.iter().map(|&e| total + e));
    let want = ring.len() + edge_rings.len();
    crate::alloc::reserve(&mut ring, want, "the self pair's one-rings")?;
    ring.extend_from_slice(&edge_rings);
    Ok((first, ring))
}

/// A uniform grid over the triangles' bounding boxes (cell = the search radius), for the
/// rest-shape search of [`Exclusion::of_rest_shape`]: each triangle is listed in every cell
/// its box (grown by the radius) touches, so a point's candidates are its own cell's.
struct TriangleCells {
    lo: Vec3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl TriangleCells {
    fn new(rest: &[Vec3], triangles: &[[u32; 3]], radius: f64) -> Result<TriangleCells> {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for p in rest {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if rest.is_empty() {
            lo = Vec3::zeros();
            hi = Vec3::zeros();
        }
        let extent = hi - lo;
        // at most about 64^3 cells: a coarse grid only costs more candidates per point
        let cell = radius.max(extent.max() / 64.0).max(f64::MIN_POSITIVE);
        let dims = [0, 1, 2].map(|k| ((extent[k] / cell).floor() as usize + 1).min(65));
        let cell_of = |p: &Vec3, k: usize| (((p[k] - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
        let span = |t: &[u32; 3]| {
            let c = t.map(|i| rest[i as usize]);
            let (a, b) =
                (c[0].inf(&c[1]).inf(&c[2]) - Vec3::repeat(radius), c[0].sup(&c[1]).sup(&c[2]) + Vec3::repeat(radius));
            [0, 1, 2].map(|k| (cell_of(&a, k), cell_of(&b, k)))
        };
        let total = dims[0] * dims[1] * dims[2];
        let index = |i: usize, j: usize, k: usize| (i * dims[1] + j) * dims[2] + k;
        let mut count = crate::alloc::filled(total + 1, 0u32, "the self pair's exclusion")?;
        for t in triangles {
            let s = span(t);
            for i in s[0].0..=s[0].1 {
                for j in s[1].0..=s[1].1 {
                    for k in s[2].0..=s[2].1 {
                        count[index(i, j, k) + 1] += 1;
                    }
                }
            }
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let mut items = crate::alloc::filled(count[total] as usize, 0u32, "the self pair's exclusion")?;
        let mut fill = count.clone();
        for (t, tri) in triangles.iter().enumerate() {
            let s = span(tri);
            for i in s[0].0..=s[0].1 {
                for j in s[1].0..=s[1].1 {
                    for k in s[2].0..=s[2].1 {
                        let c = index(i, j, k);
                        items[fill[c] as usize] = t as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        Ok(TriangleCells { lo, cell, dims, start: count, items })
    }

    /// The triangles within `radius` of q or with a corner in `corners`, sorted (`out`
    /// cleared first).
    fn near(
        &self,
        rest: &[Vec3],
        triangles: &[[u32; 3]],
        q: &Vec3,
        radius: f64,
        corners: [u32; 2],
        out: &mut Vec<u32>,
    ) {
        out.clear();
        let c = [0, 1, 2].map(|k| (((q[k] - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1));
        let cell = (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2];
        for &t in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize] {
            let tri = triangles[t as usize];
            let [a, b, cc] = tri.map(|i| rest[i as usize]);
            if tri.contains(&corners[0])
                || tri.contains(&corners[1])
                || (q - closest_point_on_triangle(q, &a, &b, &cc).0).norm() < radius
            {
                out.push(t);
            }
        }
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::ground_grid;

    /// On a flat 1 m sheet of 10 x 10 quads, a vertex excludes exactly the triangles within
    /// the radius of it (brute force over all triangles) and its own one-ring; a pair of two
    /// bodies excludes nothing.
    #[test]
    fn the_exclusion_is_the_rest_neighbourhood() {
        let (p, t) = ground_grid(0.5, 0.5, 0.5, 0.0, 10);
        let points: Vec<u32> = (0..p.len() as u32).collect();
        let r = 0.25;
        let ex = Exclusion::of_rest_shape(&p, &t, &points, &[], r, false).unwrap();
        let sheet = Exclusion::of_rest_shape(&p, &t, &points, &[], r, true).unwrap();
        for v in [0u32, 17, 60] {
            let want: Vec<u32> = (0..t.len() as u32)
                .filter(|&k| {
                    let tri = t[k as usize];
                    let [a, b, c] = tri.map(|i| p[i as usize]);
                    tri.contains(&v)
                        || (p[v as usize] - closest_point_on_triangle(&p[v as usize], &a, &b, &c).0).norm() < r
                })
                .collect();
            let TriangleFilter::Except(got) = ex.seen(v).smooth else { panic!("a self pair sees all") };
            assert_eq!(got, &want[..], "vertex {v}");
            assert_eq!(ex.seen(v).mesh, ex.seen(v).smooth, "a solid's mesh distance ignores the same");
            assert!(want.len() > 6, "more than the one-ring: {}", want.len());
            // a sheet's mesh distance ignores the one-ring only
            let ring: Vec<u32> = (0..t.len() as u32).filter(|&k| t[k as usize].contains(&v)).collect();
            assert_eq!(sheet.seen(v).mesh, TriangleFilter::Except(&ring), "vertex {v}");
            assert_eq!(sheet.seen(v).smooth, ex.seen(v).smooth);
        }
        assert_eq!(Exclusion::default().seen(3), Seen::ALL);
    }
}
