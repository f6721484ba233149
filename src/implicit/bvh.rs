//! A bounding volume hierarchy of axis-aligned boxes with a branch-and-bound nearest query
//! (closest triangle for the polygonal baseline, closest sample for the MLS background).
//!
//! Built top-down by median splits on the longest axis of the primitive centroids; nodes are
//! stored depth first (left child right after its parent). Depth is about log2(n / LEAF).

use crate::math::Vec3;

const LEAF: usize = 4;
/// Enough for any tree we can build (depth <= log2(u32::MAX) + 1).
const STACK: usize = 64;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Leaf: first primitive slot. Interior: index of the right child.
    start: u32,
    /// Leaf: primitive count (> 0). Interior: 0.
    count: u32,
}

#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    prims: Vec<u32>,
    /// The build's scratch (empty between builds; its room is kept, see [`Bvh::reserve`]).
    items: Vec<Item>,
}

#[derive(Clone, Copy, Debug)]
struct Item {
    lo: [f64; 3],
    hi: [f64; 3],
    c: [f64; 3],
    id: u32,
}

impl Bvh {
    /// Builds over the boxes `(lo, hi)` of primitives `ids` (primitives not listed are skipped).
    pub(crate) fn build(boxes: impl Iterator<Item = (u32, Vec3, Vec3)>) -> Bvh {
        let mut bvh = Bvh::default();
        bvh.rebuild(boxes);
        // a one-off tree keeps no scratch
        bvh.items = Vec::new();
        bvh
    }

    /// Room to build over up to `count` primitives without allocating (`OutOfMemory`
    /// otherwise): the tree, the leaf order and the build's scratch. Each leaf holds at
    /// least 2 primitives (a split halves more than `LEAF`), so there are at most
    /// `count` nodes.
    pub(crate) fn reserve(&mut self, count: usize) -> crate::error::Result<()> {
        crate::alloc::reserve(&mut self.nodes, count.max(1), "the bounding volume hierarchy")?;
        crate::alloc::reserve(&mut self.prims, count, "the bounding volume hierarchy's leaves")?;
        crate::alloc::reserve(&mut self.items, count, "the bounding volume hierarchy's build")
    }

    /// Rebuilds over new boxes in place: allocates nothing within the room of
    /// [`Bvh::reserve`].
    pub(crate) fn rebuild(&mut self, boxes: impl Iterator<Item = (u32, Vec3, Vec3)>) {
        let mut items = std::mem::take(&mut self.items);
        items.clear();
        items.extend(boxes.map(|(id, lo, hi)| Item {
            lo: [lo.x, lo.y, lo.z],
            hi: [hi.x, hi.y, hi.z],
            c: [(lo.x + hi.x) * 0.5, (lo.y + hi.y) * 0.5, (lo.z + hi.z) * 0.5],
            id,
        }));
        self.nodes.clear();
        self.prims.clear();
        if !items.is_empty() {
            self.build_node(&mut items);
        }
        items.clear();
        self.items = items;
    }

    fn build_node(&mut self, items: &mut [Item]) -> usize {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut clo = [f64::INFINITY; 3];
        let mut chi = [f64::NEG_INFINITY; 3];
        for it in items.iter() {
            for k in 0..3 {
                lo[k] = lo[k].min(it.lo[k]);
                hi[k] = hi[k].max(it.hi[k]);
                clo[k] = clo[k].min(it.c[k]);
                chi[k] = chi[k].max(it.c[k]);
            }
        }
        let me = self.nodes.len();
        self.nodes.push(Node { lo, hi, start: 0, count: 0 });
        if items.len() <= LEAF {
            self.nodes[me].start = self.prims.len() as u32;
            self.nodes[me].count = items.len() as u32;
            self.prims.extend(items.iter().map(|it| it.id));
            return me;
        }
        let ext = [chi[0] - clo[0], chi[1] - clo[1], chi[2] - clo[2]];
        let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
            0
        } else if ext[1] >= ext[2] {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        // Ties broken by id: the tree, and so every query, is a function of the input alone.
        items.select_nth_unstable_by(mid, |a, b| a.c[axis].total_cmp(&b.c[axis]).then(a.id.cmp(&b.id)));
        let (left, right) = items.split_at_mut(mid);
        self.build_node(left);
        let r = self.build_node(right);
        self.nodes[me].start = r as u32;
        me
    }

    /// Recomputes every box for new primitive boxes, keeping the tree (O(n)). Queries stay
    /// exact; only their speed degrades when primitives have moved far relative to their size.
    pub(crate) fn refit(&mut self, mut prim_box: impl FnMut(u32) -> (Vec3, Vec3)) {
        // children come after their parent: a reverse sweep sees children first
        for i in (0..self.nodes.len()).rev() {
            let n = self.nodes[i];
            let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            if n.count > 0 {
                for &id in &self.prims[n.start as usize..(n.start + n.count) as usize] {
                    let (a, b) = prim_box(id);
                    for k in 0..3 {
                        lo[k] = lo[k].min(a[k]);
                        hi[k] = hi[k].max(b[k]);
                    }
                }
            } else {
                let (l, r) = (&self.nodes[i + 1], &self.nodes[n.start as usize]);
                for k in 0..3 {
                    lo[k] = l.lo[k].min(r.lo[k]);
                    hi[k] = l.hi[k].max(r.hi[k]);
                }
            }
            self.nodes[i].lo = lo;
            self.nodes[i].hi = hi;
        }
    }

    #[inline]
    fn box_dist2(n: &Node, q: &Vec3) -> f64 {
        let mut s = 0.0;
        for k in 0..3 {
            let d = (n.lo[k] - q[k]).max(q[k] - n.hi[k]).max(0.0);
            s += d * d;
        }
        s
    }

    /// The primitive minimising `dist2(prim)` (a squared distance that is >= the squared
    /// distance from q to the primitive's box), among those with `dist2 < bound2`.
    /// Ties go to the first primitive met in a fixed traversal order.
    #[inline]
    pub(crate) fn nearest(&self, q: &Vec3, bound2: f64, mut dist2: impl FnMut(u32) -> f64) -> Option<(u32, f64)> {
        let prims = &self.prims;
        self.nearest_slot(q, bound2, |slot| dist2(prims[slot])).map(|(slot, d)| (prims[slot], d))
    }

    /// Primitive ids in leaf order (slot -> id): callers may keep primitive data in this
    /// order for [`nearest_slot`](Self::nearest_slot).
    pub(crate) fn prims(&self) -> &[u32] {
        &self.prims
    }

    /// As [`nearest`](Self::nearest), with primitives named by their leaf slot.
    #[inline]
    pub(crate) fn nearest_slot(
        &self,
        q: &Vec3,
        bound2: f64,
        mut dist2: impl FnMut(usize) -> f64,
    ) -> Option<(usize, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = bound2;
        let mut best_id = None;
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                for slot in n.start as usize..(n.start + n.count) as usize {
                    let d = dist2(slot);
                    if d < best {
                        best = d;
                        best_id = Some(slot);
                    }
                }
            } else {
                let (l, r) = (node + 1, n.start as usize);
                let dl = Self::box_dist2(&self.nodes[l], q);
                let dr = Self::box_dist2(&self.nodes[r], q);
                let (near, far, dn, df) = if dl <= dr { (l, r, dl, dr) } else { (r, l, dr, dl) };
                if dn < best {
                    if df < best {
                        stack[top] = far as u32;
                        top += 1;
                    }
                    node = near;
                    continue;
                }
            }
            // pop the next node that can still hold something closer
            loop {
                if top == 0 {
                    return best_id.map(|id| (id, best));
                }
                top -= 1;
                let cand = stack[top] as usize;
                if Self::box_dist2(&self.nodes[cand], q) < best {
                    node = cand;
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_point_matches_brute_force() {
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<Vec3> = (0..3000).map(|_| Vec3::new(rnd(), rnd(), rnd() * 0.01)).collect();
        let bvh = Bvh::build(pts.iter().enumerate().map(|(i, p)| (i as u32, *p, *p)));
        for _ in 0..500 {
            let q = Vec3::new(rnd() * 3.0 - 1.0, rnd() * 3.0 - 1.0, rnd() * 2.0 - 1.0);
            let (id, d2) = bvh.nearest(&q, f64::INFINITY, |i| (pts[i as usize] - q).norm_squared()).unwrap();
            let brute = pts.iter().map(|p| (p - q).norm_squared()).fold(f64::INFINITY, f64::min);
            assert_eq!(d2, brute);
            assert_eq!((pts[id as usize] - q).norm_squared(), brute);
        }
        // refit after moving every point: still exact
        let moved: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p.y * 2.0, -p.x, p.z + p.x)).collect();
        let mut refit = bvh.clone();
        refit.refit(|i| (moved[i as usize], moved[i as usize]));
        for _ in 0..200 {
            let q = Vec3::new(rnd() * 3.0 - 1.0, rnd() * 3.0 - 1.0, rnd() * 2.0 - 1.0);
            let (_, d2) = refit.nearest(&q, f64::INFINITY, |i| (moved[i as usize] - q).norm_squared()).unwrap();
            let brute = moved.iter().map(|p| (p - q).norm_squared()).fold(f64::INFINITY, f64::min);
            assert_eq!(d2, brute);
        }
        // bounded: nothing closer than the bound
        assert!(bvh
            .nearest(&Vec3::new(10.0, 10.0, 10.0), 1.0, |i| (pts[i as usize] - Vec3::new(10.0, 10.0, 10.0))
                .norm_squared())
            .is_none());
        assert!(Bvh::build(std::iter::empty()).nearest(&Vec3::zeros(), f64::INFINITY, |_| 0.0).is_none());
    }
}
