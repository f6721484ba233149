//! A dense uniform grid over points, stored as a counting-sorted (CSR) permutation.
//!
//! Cells are ordered x fastest, so the cells of one x-row of a query box are contiguous: a
//! ball query is `ny x nz` contiguous index ranges (9 for a ball of radius <= cell size), not
//! one look-up per cell. The grid covers the bounding box of the points only; when a very
//! spread-out point set would need more than [`MAX_CELLS_PER_POINT`] cells per point the cell
//! size grows (queries stay exact, they only scan more candidates).

use crate::math::Vec3;

/// Cap on the cell count, relative to the point count (plus a constant).
pub(crate) const MAX_CELLS_PER_POINT: usize = 8;
const MAX_CELLS_EXTRA: usize = 1 << 15;

#[derive(Clone, Debug, Default)]
pub(crate) struct PointGrid {
    origin: Vec3,
    cell: f64,
    inv_cell: f64,
    dims: [usize; 3],
    /// `starts[c]..starts[c + 1]` are the slots of cell c in `order`.
    starts: Vec<u32>,
    /// Point indices sorted by cell.
    order: Vec<u32>,
}

impl PointGrid {
    /// Builds the grid with cells of (at least) `cell` over `points`; `cell > 0`.
    #[cfg(test)]
    pub(crate) fn build(points: &[Vec3], cell: f64) -> PointGrid {
        let mut g = PointGrid::default();
        g.rebuild(points, cell);
        g
    }

    /// Rebuilds in place (keeps the allocations).
    pub(crate) fn rebuild(&mut self, points: &[Vec3], cell: f64) {
        self.order.clear();
        self.starts.clear();
        let Some((lo, hi)) = crate::math::bounding_box(points.iter()) else {
            self.dims = [0; 3];
            self.cell = cell;
            self.inv_cell = 1.0 / cell;
            return;
        };
        let ext = hi - lo;
        let cap = MAX_CELLS_PER_POINT * points.len() + MAX_CELLS_EXTRA;
        let mut cell = cell;
        let dims = loop {
            let d = [0, 1, 2].map(|k| (ext[k] / cell).floor() as usize + 1);
            let n = d[0] as f64 * d[1] as f64 * d[2] as f64;
            if n <= cap as f64 {
                break d;
            }
            cell *= (n / cap as f64).cbrt() * 1.01;
        };
        self.origin = lo;
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.dims = dims;
        let ncells = dims[0] * dims[1] * dims[2];
        self.starts.resize(ncells + 1, 0);
        let mut cells: Vec<u32> = Vec::with_capacity(points.len());
        for p in points {
            let c = self.cell_of(p);
            cells.push(c as u32);
            self.starts[c + 1] += 1;
        }
        for c in 0..ncells {
            self.starts[c + 1] += self.starts[c];
        }
        self.order.resize(points.len(), 0);
        let mut fill: Vec<u32> = self.starts[..ncells].to_vec();
        for (i, &c) in cells.iter().enumerate() {
            let slot = &mut fill[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Linear index of the (clamped) cell containing p.
    #[inline]
    fn cell_of(&self, p: &Vec3) -> usize {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let f = ((p[k] - self.origin[k]) * self.inv_cell).floor();
            idx[k] = if f <= 0.0 { 0 } else { (f as usize).min(self.dims[k] - 1) };
        }
        idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2])
    }

    /// The permutation: slot -> point index.
    #[inline]
    pub(crate) fn order(&self) -> &[u32] {
        &self.order
    }

    /// Calls `visit(lo, hi)` for slot ranges that together hold every point within
    /// `radius` of q (and some farther ones: callers test the distance). Deterministic order.
    #[inline]
    pub(crate) fn for_each_range(&self, q: &Vec3, radius: f64, mut visit: impl FnMut(usize, usize)) {
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for k in 0..3 {
            let n = self.dims[k];
            if n == 0 {
                return;
            }
            // In cell units; floor() is a libm call on baseline x86-64, but for x >= 0 the
            // truncating cast is the floor.
            let a = (q[k] - radius - self.origin[k]) * self.inv_cell;
            let b = (q[k] + radius - self.origin[k]) * self.inv_cell;
            // `!(..)` also rejects NaN queries.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(b >= 0.0 && a < n as f64) {
                return;
            }
            lo[k] = if a <= 0.0 { 0 } else { a as usize };
            hi[k] = (b as usize).min(n - 1);
        }
        let [nx, ny, _] = self.dims;
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                let row = nx * (j + ny * k);
                let s = self.starts[row + lo[0]] as usize;
                let e = self.starts[row + hi[0] + 1] as usize;
                if s < e {
                    visit(s, e);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ball_queries_find_exactly_the_brute_force_sets() {
        // A deterministic scatter, with a far outlier that forces the cell cap.
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            pts.push(Vec3::new(rnd(), rnd() * 0.5, rnd() * 0.1));
        }
        for (cell, extra) in [(0.05, None), (0.05, Some(Vec3::new(1e4, 0.0, 0.0))), (0.2, None)] {
            let mut p = pts.clone();
            if let Some(e) = extra {
                p.push(e);
            }
            let g = PointGrid::build(&p, cell);
            let ncells = g.starts.len() - 1;
            assert!(ncells <= MAX_CELLS_PER_POINT * p.len() + MAX_CELLS_EXTRA);
            for t in 0..300 {
                let q = Vec3::new(rnd() * 1.2 - 0.1, rnd() * 0.7 - 0.1, rnd() * 0.3 - 0.1);
                let radius = if t % 2 == 0 { 0.05 } else { 0.13 };
                let mut found = Vec::new();
                g.for_each_range(&q, radius, |a, b| {
                    for slot in a..b {
                        let i = g.order()[slot] as usize;
                        if (p[i] - q).norm_squared() < radius * radius {
                            found.push(i);
                        }
                    }
                });
                let mut brute: Vec<usize> =
                    (0..p.len()).filter(|&i| (p[i] - q).norm_squared() < radius * radius).collect();
                found.sort_unstable();
                brute.sort_unstable();
                assert_eq!(found, brute);
            }
        }
    }

    #[test]
    fn empty_grid_visits_nothing() {
        let g = PointGrid::build(&[], 1.0);
        g.for_each_range(&Vec3::zeros(), 10.0, |_, _| panic!("visited an empty grid"));
    }
}
