//! Queries of the MLS potential: the neighbour loops, the background (closest sample)
//! potential, phi and its gradient. Every query can be restricted to the samples of some
//! triangles ([`TriangleFilter`]): a self-contact point does not see its own neighbourhood.

use super::{ImplicitSurface, SampleRec, Sums};
use crate::implicit::bvh::Bvh;
use crate::implicit::TriangleFilter;
use crate::math::Vec3;

impl ImplicitSurface {
    /// Calls `f(slot, rec, d, u)` for each sample within its own radius of q
    /// (`d = q - s`, `u = |d|^2 / R_s^2 < 1`), classes in order, each in grid order.
    #[inline]
    pub(super) fn for_each_neighbour(
        &self,
        q: &Vec3,
        seen: TriangleFilter,
        mut f: impl FnMut(usize, &SampleRec, Vec3, f64),
    ) {
        let srec = &self.srec[..];
        let all = seen.is_all();
        for class in &self.classes {
            let off = class.offset;
            class.grid.for_each_range(q, class.rmax, |lo, hi| {
                for (k, rec) in srec[off + lo..off + hi].iter().enumerate() {
                    let d = q - rec.p;
                    let u = d.norm_squared() * rec.inv_r2;
                    if u < 1.0 && (all || seen.keeps(self.slot_triangle(off + lo + k))) {
                        f(off + lo + k, rec, d, u);
                    }
                }
            });
        }
    }

    /// +1, or -1 where a two-sided sheet's sample normal `n` faces away from the query
    /// (`d = q - s`): every sample of a sheet is seen from the query's side.
    #[inline(always)]
    pub(super) fn facing_sign(&self, n: &Vec3, d: &Vec3) -> f64 {
        if self.two_sided && n.dot(d) < 0.0 {
            -1.0
        } else {
            1.0
        }
    }

    /// The unit normal of sample s as a query at q sees it: turned to face q on a
    /// two-sided sheet ([`ImplicitSurface::set_two_sided`]), else its own.
    pub fn sample_normal_facing(&self, s: u32, q: &Vec3) -> Vec3 {
        let n = self.sample_normal(s);
        self.facing_sign(&n, &(q - self.spos[s as usize])) * n
    }

    /// The parent triangle of the sample in grid slot `slot`.
    #[inline]
    fn slot_triangle(&self, slot: usize) -> u32 {
        self.parent[self.sid[slot] as usize]
    }

    /// Whether some sample lies within its radius R_s of q: only such points are constrained.
    pub fn has_neighbours(&self, q: &Vec3) -> bool {
        self.has_neighbours_among(q, TriangleFilter::All)
    }

    /// [`has_neighbours`](Self::has_neighbours) among the samples of the triangles `seen`.
    pub fn has_neighbours_among(&self, q: &Vec3, seen: TriangleFilter) -> bool {
        let srec = &self.srec[..];
        let all = seen.is_all();
        let mut found = false;
        for class in &self.classes {
            let off = class.offset;
            class.grid.for_each_range(q, class.rmax, |lo, hi| {
                if !found {
                    found = srec[off + lo..off + hi].iter().enumerate().any(|(k, rec)| {
                        (q - rec.p).norm_squared() * rec.inv_r2 < 1.0
                            && (all || seen.keeps(self.slot_triangle(off + lo + k)))
                    });
                }
            });
            if found {
                return true;
            }
        }
        false
    }

    /// Calls `f(slot)` for each sample within R_s + `margin` of q.
    fn for_each_within(&self, q: &Vec3, margin: f64, seen: TriangleFilter, mut f: impl FnMut(usize) -> bool) {
        let margin = margin.max(0.0);
        for class in &self.classes {
            let off = class.offset;
            let mut go = true;
            class.grid.for_each_range(q, class.rmax + margin, |lo, hi| {
                for slot in off + lo..off + hi {
                    if go {
                        let rho = self.srad[slot] + margin;
                        if (q - self.srec[slot].p).norm_squared() < rho * rho && seen.keeps(self.slot_triangle(slot)) {
                            go = f(slot);
                        }
                    }
                }
            });
            if !go {
                return;
            }
        }
    }

    /// Whether some sample s lies within R_s + `margin` of q (a caller inflating the search
    /// by how far points and samples move in a step, `|v| h`).
    pub fn has_neighbours_within(&self, q: &Vec3, margin: f64) -> bool {
        self.has_neighbours_within_among(q, margin, TriangleFilter::All)
    }

    /// [`has_neighbours_within`](Self::has_neighbours_within) among the samples of the
    /// triangles `seen`.
    pub fn has_neighbours_within_among(&self, q: &Vec3, margin: f64, seen: TriangleFilter) -> bool {
        if margin <= 0.0 {
            return self.has_neighbours_among(q, seen);
        }
        let mut found = false;
        self.for_each_within(q, margin, seen, |_| {
            found = true;
            false
        });
        found
    }

    /// The samples s within R_s + `margin` of q, in a fixed order (`out` is cleared first).
    pub fn samples_within(&self, q: &Vec3, margin: f64, out: &mut Vec<u32>) {
        out.clear();
        self.for_each_within(q, margin, TriangleFilter::All, |slot| {
            out.push(self.sid[slot]);
            true
        });
    }

    /// The closest active sample to q: (sample index, q - sample). `None` without samples.
    pub fn closest_sample(&self, q: &Vec3) -> Option<(u32, Vec3)> {
        self.closest_sample_among(q, TriangleFilter::All)
    }

    /// The closest active sample to q among the samples of the triangles `seen`.
    pub fn closest_sample_among(&self, q: &Vec3, seen: TriangleFilter) -> Option<(u32, Vec3)> {
        let bvh = self.background.get_or_init(|| {
            Bvh::build(self.active.iter().map(|&s| {
                let c = self.spos[s as usize];
                (s, c, c)
            }))
        });
        let all = seen.is_all();
        bvh.nearest(q, f64::INFINITY, |s| {
            if all || seen.keeps(self.parent[s as usize]) {
                (q - self.spos[s as usize]).norm_squared()
            } else {
                f64::INFINITY
            }
        })
        .map(|(s, _)| (s, q - self.spos[s as usize]))
    }

    /// phi where there is no closest sample: `+inf` without samples, else (a NaN or
    /// infinite query) NaN.
    pub(super) fn no_background(&self) -> f64 {
        if self.active.is_empty() {
            f64::INFINITY
        } else {
            f64::NAN
        }
    }

    /// Background potential: (sample, sign, q - s, |q - s|).
    pub(super) fn background(&self, q: &Vec3, seen: TriangleFilter) -> Option<(u32, f64, Vec3, f64)> {
        let (s, d) = self.closest_sample_among(q, seen)?;
        let sign = if self.two_sided || self.sample_normal(s).dot(&d) >= 0.0 { 1.0 } else { -1.0 };
        Some((s, sign, d, d.norm()))
    }

    /// Weight and gradient factor of a neighbour: `(w, a)` with `grad_q w = a d`.
    #[inline(always)]
    pub(super) fn wg(&self, rec: &SampleRec, u: f64) -> (f64, f64) {
        let (w, a) = self.kernel.weight_grad(u);
        (rec.a * w, rec.a * a * rec.inv_r2)
    }

    #[inline]
    pub(super) fn sums_grad(&self, q: &Vec3, seen: TriangleFilter) -> Option<Sums> {
        let mut s =
            Sums { psi_ref: f64::NAN, w: 0.0, wpsi: 0.0, gw: Vec3::zeros(), gpsi: Vec3::zeros(), wn: Vec3::zeros() };
        let mut first = true;
        self.for_each_neighbour(q, seen, |_, rec, d, u| {
            let n = self.facing_sign(&rec.n, &d) * rec.n;
            let psi = n.dot(&d);
            if first {
                s.psi_ref = psi;
                first = false;
            }
            let dp = psi - s.psi_ref;
            let (w, a) = self.wg(rec, u);
            s.w += w;
            s.wpsi += w * dp;
            s.gw += a * d;
            s.gpsi += (a * dp) * d;
            s.wn += w * n;
        });
        (s.w > 0.0).then_some(s)
    }

    /// The potential phi(q). Where no sample has q within its radius: the signed distance to
    /// the closest sample. Without any sample: `+inf` (and zero derivatives). A non-finite q
    /// gives NaN.
    pub fn potential(&self, q: &Vec3) -> f64 {
        self.potential_among(q, TriangleFilter::All)
    }

    /// [`potential`](Self::potential) of the triangles `seen` alone.
    pub fn potential_among(&self, q: &Vec3, seen: TriangleFilter) -> f64 {
        let mut first = true;
        let mut psi_ref = 0.0;
        let mut sw = 0.0;
        let mut swp = 0.0;
        self.for_each_neighbour(q, seen, |_, rec, d, u| {
            let psi = (self.facing_sign(&rec.n, &d) * rec.n).dot(&d);
            if first {
                psi_ref = psi;
                first = false;
            }
            let w = rec.a * self.kernel.weight(u);
            sw += w;
            swp += w * (psi - psi_ref);
        });
        if sw > 0.0 {
            // the same operations as potential_gradient: bitwise the same phi
            let inv = 1.0 / sw;
            return psi_ref + swp * inv;
        }
        match self.background(q, seen) {
            Some((_, sign, _, r)) => sign * r,
            None => self.no_background(),
        }
    }

    /// phi and its gradient with respect to q.
    pub fn potential_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        self.potential_gradient_among(q, TriangleFilter::All)
    }

    /// [`potential_gradient`](Self::potential_gradient) of the triangles `seen` alone.
    pub fn potential_gradient_among(&self, q: &Vec3, seen: TriangleFilter) -> (f64, Vec3) {
        if let Some(s) = self.sums_grad(q, seen) {
            let inv = 1.0 / s.w;
            let dphi = s.wpsi * inv;
            let g = (s.gpsi - dphi * s.gw + s.wn) * inv;
            return (s.psi_ref + dphi, g);
        }
        match self.background(q, seen) {
            Some((_, sign, d, r)) => (sign * r, d * (sign / r)),
            None => (self.no_background(), Vec3::zeros()),
        }
    }

    /// phi (and, if asked, its gradient) at many points, in parallel on the world's rayon
    /// pool (sequentially off one); bitwise the same for any number of threads. Panics when
    /// the slice lengths differ.
    pub fn potentials(&self, qs: &[Vec3], out_phi: &mut [f64], out_grad: Option<&mut [Vec3]>) {
        let (value, value_gradient) = (|q: &Vec3| self.potential(q), |q: &Vec3| self.potential_gradient(q));
        crate::implicit::batch::query_many("potentials", qs, out_phi, out_grad, value, value_gradient);
    }
}
