//! Known-answer and finite-difference tests of the implicit and polygonal surfaces.

use super::*;
use crate::math::{Mat3, Vec3};
use crate::mesh::generate::{box_tets, ground_grid, icosphere};
use crate::mesh::TetMesh;

mod derivatives;
mod filter_and_sheets;
mod known_answers;
mod polygonal;
mod queries;

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

const KINDS: [KernelKind; 3] = [KernelKind::Local, KernelKind::LocalOriginal, KernelKind::Cubic];

fn params(kind: KernelKind) -> KernelParams {
    KernelParams { kind, ..KernelParams::default() }
}

/// The boundary of a tet box, with the tet mesh's positions (interior vertices unused).
fn box_surface(lo: Vec3, hi: Vec3, n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (p, t) = box_tets(lo, hi, [n, n, n]);
    let m = TetMesh::new(p, t).unwrap();
    (m.positions, m.boundary)
}

/// An L-shaped prism: [0,2] x [0,2] x [0,1] without the cell [1,2] x [1,2] (a concave edge).
fn l_surface() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(2.0, 2.0, 1.0), [2, 2, 1]);
    let keep: Vec<[u32; 4]> = t
        .into_iter()
        .filter(|tet| {
            let c = tet.iter().map(|&i| p[i as usize]).sum::<Vec3>() / 4.0;
            !(c.x > 1.0 && c.y > 1.0)
        })
        .collect();
    let mut map = vec![u32::MAX; p.len()];
    let mut q = Vec::new();
    let tets: Vec<[u32; 4]> = keep
        .iter()
        .map(|tet| {
            tet.map(|i| {
                if map[i as usize] == u32::MAX {
                    map[i as usize] = q.len() as u32;
                    q.push(p[i as usize]);
                }
                map[i as usize]
            })
        })
        .collect();
    let m = TetMesh::new(q, tets).unwrap();
    (m.positions, m.boundary)
}

/// Generalised winding number of a closed mesh at q (1 inside, 0 outside).
fn winding_number(p: &[Vec3], tris: &[[u32; 3]], q: &Vec3) -> f64 {
    let mut s = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|i| p[i as usize] - q);
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let num = a.dot(&b.cross(&c));
        let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
        s += 2.0 * num.atan2(den);
    }
    s / (4.0 * std::f64::consts::PI)
}

/// Whether some sample s of `surf` is within `band` (relative) of its kernel edge r = R_s at q.
fn near_kernel_edge(surf: &ImplicitSurface, q: &Vec3, band: f64) -> bool {
    (0..surf.sample_count() as u32)
        .filter(|&s| surf.sample_active(s))
        .any(|s| ((q - surf.sample_position(s)).norm() / surf.sample_radius(s) - 1.0).abs() < band)
}

/// The samples within their own radius of q (brute force), ascending.
fn brute_neighbours(surf: &ImplicitSurface, q: &Vec3) -> Vec<u32> {
    (0..surf.sample_count() as u32)
        .filter(|&s| surf.sample_active(s) && (q - surf.sample_position(s)).norm() < surf.sample_radius(s))
        .collect()
}

/// Random points within the radius of a random sample, with that radius (the local length).
fn near_sample_points(surf: &ImplicitSurface, rng: &mut Rng, n: usize) -> Vec<(Vec3, f64)> {
    let ns = surf.sample_count() as f64;
    (0..n)
        .map(|_| {
            let s = ((rng.uniform() * ns) as u32).min(ns as u32 - 1);
            let r = surf.sample_radius(s);
            (surf.sample_position(s) + rng.unit() * rng.range(0.0, 0.95) * r, r)
        })
        .collect()
}

/// Query points near a unit-ish sphere surface: radial offsets in [-k R, k R].
fn shell_points(rng: &mut Rng, center: Vec3, r: f64, spread: f64, n: usize) -> Vec<Vec3> {
    (0..n).map(|_| center + rng.unit() * (r + rng.range(-spread, spread))).collect()
}

fn max_abs(m: &Mat3) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}
