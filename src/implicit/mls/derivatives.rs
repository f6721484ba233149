//! The derivatives of the MLS potential beyond its gradient (see the formulas in the
//! parent module): the Hessian in q, the Jacobian in the surface vertex positions, and the
//! normalised weights the friction Jacobian transports with.

use super::ImplicitSurface;
use crate::implicit::TriangleFilter;
use crate::math::{Mat3, Vec3};

impl ImplicitSurface {
    /// phi, its gradient and its Hessian with respect to q.
    pub fn potential_hessian(&self, q: &Vec3) -> (f64, Vec3, Mat3) {
        let seen = TriangleFilter::All;
        let Some(s) = self.sums_grad(q, seen) else {
            return match self.background(q, seen) {
                Some((_, sign, d, r)) => {
                    let u = d / r;
                    (sign * r, u * sign, (Mat3::identity() - u * u.transpose()) * (sign / r))
                }
                None => (self.no_background(), Vec3::zeros(), Mat3::zeros()),
            };
        };
        let inv = 1.0 / s.w;
        let dphi = s.wpsi * inv;
        let phi = s.psi_ref + dphi;
        let g = (s.gpsi - dphi * s.gw + s.wn) * inv;
        let mut diag = 0.0;
        let mut h = Mat3::zeros();
        self.for_each_neighbour(q, seen, |_, rec, d, u| {
            let n = self.facing_sign(&rec.n, &d) * rec.n;
            let (_, a, b) = self.kernel.weight_hess(u);
            // chain rule: one 1 / R_s^2 per derivative of u, times the area weight
            let a = rec.a * a * rec.inv_r2;
            let b = rec.a * b * rec.inv_r2 * rec.inv_r2;
            let e = n.dot(&d) - phi;
            diag += a * e;
            let gw = a * d;
            // b e d d^T + gw (n - g)^T + n gw^T  (the -g gw^T half of -(gW g^T + g gW^T) per sample)
            h += (b * e) * d * d.transpose() + gw * (n - g).transpose() + n * gw.transpose() - g * gw.transpose();
        });
        h[(0, 0)] += diag;
        h[(1, 1)] += diag;
        h[(2, 2)] += diag;
        h *= inv;
        // symmetric by construction; remove the round-off asymmetry
        let h = (h + h.transpose()) * 0.5;
        (phi, g, h)
    }

    /// d phi(q) / d x_v for each surface vertex v that phi(q) depends on, as (vertex, gradient)
    /// pairs sorted by vertex, each vertex once (`out` is cleared first). Vertex indices are
    /// indices into the positions given to [`new`](Self::new) / [`update`](Self::update).
    ///
    /// With a non-empty neighbourhood: through the sample positions (`beta_k` of the parent's
    /// vertex k each) and the parents' unit normals. With an empty one: the background's
    /// dependence through the closest sample's position, `-beta_k grad phi` on vertex k of its
    /// parent (the normal enters the background only through its sign). Without samples:
    /// empty.
    pub fn vertex_jacobian(&self, q: &Vec3, out: &mut Vec<(u32, Vec3)>) {
        self.potential_gradient_vertex_jacobian(q, out);
    }

    /// [`potential_gradient`](Self::potential_gradient) and
    /// [`vertex_jacobian`](Self::vertex_jacobian) in one neighbour search (the same values,
    /// bitwise).
    pub fn potential_gradient_vertex_jacobian(&self, q: &Vec3, out: &mut Vec<(u32, Vec3)>) -> (f64, Vec3) {
        self.potential_gradient_vertex_jacobian_among(q, TriangleFilter::All, out)
    }

    /// [`potential_gradient_vertex_jacobian`](Self::potential_gradient_vertex_jacobian) of
    /// the triangles `seen` alone.
    pub fn potential_gradient_vertex_jacobian_among(
        &self,
        q: &Vec3,
        seen: TriangleFilter,
        out: &mut Vec<(u32, Vec3)>,
    ) -> (f64, Vec3) {
        out.clear();
        let Some(s) = self.sums_grad(q, seen) else {
            let Some((smp, sign, d, r)) = self.background(q, seen) else {
                return (self.no_background(), Vec3::zeros());
            };
            let g = d * (sign / r);
            let beta = self.beta[smp as usize];
            for (k, &v) in self.triangles[self.parent[smp as usize] as usize].iter().enumerate() {
                out.push((v, g * -beta[k]));
            }
            merge_by_vertex(out);
            return (sign * r, g);
        };
        let inv = 1.0 / s.w;
        let dphi = s.wpsi * inv;
        let phi = s.psi_ref + dphi;
        let grad = (s.gpsi - dphi * s.gw + s.wn) * inv;
        self.for_each_neighbour(q, seen, |slot, rec, d, u| {
            let sigma = self.facing_sign(&rec.n, &d);
            let n = sigma * rec.n;
            let (w, a) = self.wg(rec, u);
            let e = n.dot(&d) - phi;
            let gs = (a * e * d + w * n) * -inv;
            let smp = self.sid[slot] as usize;
            let t = self.parent[smp] as usize;
            let beta = self.beta[smp];
            let gn = d * (w * inv);
            // through the parent's own normal (a sheet's sample faces q: sigma n)
            let u = sigma * (gn - n * n.dot(&gn)) / self.area2[t];
            let [ia, ib, ic] = self.triangles[t];
            let (pa, pb, pc) = (self.positions[ia as usize], self.positions[ib as usize], self.positions[ic as usize]);
            out.push((ia, gs * beta[0] + u.cross(&(pc - pb))));
            out.push((ib, gs * beta[1] + u.cross(&(pa - pc))));
            out.push((ic, gs * beta[2] + u.cross(&(pb - pa))));
        });
        merge_by_vertex(out);
        (phi, grad)
    }

    /// The neighbourhood of q: (sample index, normalised weight wbar_s) pairs in a fixed
    /// order, the weights summing to 1 (`out` is cleared first). A sample's surface point
    /// moves with `sum_k beta_k v_k` over its parent's vertices
    /// ([`sample_triangle`](Self::sample_triangle), [`sample_beta`](Self::sample_beta)).
    /// Empty neighbourhood: empty (the background is not a weighted sum).
    pub fn weights(&self, q: &Vec3, out: &mut Vec<(u32, f64)>) {
        self.weights_among(q, TriangleFilter::All, out)
    }

    /// [`weights`](Self::weights) over the samples of the triangles `seen` alone.
    pub fn weights_among(&self, q: &Vec3, seen: TriangleFilter, out: &mut Vec<(u32, f64)>) {
        out.clear();
        let mut sw = 0.0;
        self.for_each_neighbour(q, seen, |slot, rec, _, u| {
            let w = rec.a * self.kernel.weight(u);
            sw += w;
            out.push((self.sid[slot], w));
        });
        if sw > 0.0 {
            let inv = 1.0 / sw;
            for e in out.iter_mut() {
                e.1 *= inv;
            }
        } else {
            out.clear();
        }
    }
}

/// Sorts (vertex, gradient) pairs by vertex and sums the duplicates, in place.
fn merge_by_vertex(out: &mut Vec<(u32, Vec3)>) {
    out.sort_unstable_by_key(|e| e.0);
    let mut k = 0;
    for i in 0..out.len() {
        if k > 0 && out[k - 1].0 == out[i].0 {
            let g = out[i].1;
            out[k - 1].1 += g;
        } else {
            out[k] = out[i];
            k += 1;
        }
    }
    out.truncate(k);
}
