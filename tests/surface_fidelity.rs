//! The smooth surface on the meshes users have (issue 9): coarse boxes, fan-capped
//! cylinders, UV spheres with pole fans, slivers, mixed sizes. Known answers: the plane
//! distance and the signed distance to the analytic shape.

use smoothcontact::implicit::{ImplicitSurface, KernelParams};
use smoothcontact::math::Vec3;
use std::f64::consts::PI;

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

/// A box of 8 vertices and 12 triangles (two per face), outward.
fn box12(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    // quads (a, b, c, d) counter-clockwise seen from outside
    let quads = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
    let mut t = Vec::new();
    for [a, b, c, d] in quads {
        t.push([a, b, c]);
        t.push([a, c, d]);
    }
    (p, t)
}

/// A closed cylinder about the z axis (radius r, length len, centred at 0) with n facets:
/// each side facet is two triangles, each cap a fan from its first rim vertex.
fn fan_cylinder(r: f64, len: f64, n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let h = 0.5 * len;
    let mut p = Vec::new();
    for z in [-h, h] {
        for i in 0..n {
            let a = 2.0 * PI * i as f64 / n as f64;
            p.push(Vec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let (b, t) = (|i: u32| i % n, |i: u32| n + i % n);
    let mut tris = Vec::new();
    for i in 0..n {
        tris.push([b(i), b(i + 1), t(i + 1)]);
        tris.push([b(i), t(i + 1), t(i)]);
    }
    for i in 1..n - 1 {
        tris.push([t(0), t(i), t(i + 1)]);
        tris.push([b(0), b(i + 1), b(i)]);
    }
    (p, tris)
}

/// Signed distance to the closed cylinder of `fan_cylinder`.
fn cylinder_distance(r: f64, len: f64, q: &Vec3) -> f64 {
    let dr = (q.x * q.x + q.y * q.y).sqrt() - r;
    let dz = q.z.abs() - 0.5 * len;
    dr.max(0.0).hypot(dz.max(0.0)) + dr.max(dz).min(0.0)
}

fn surface(p: &[Vec3], t: &[[u32; 3]]) -> ImplicitSurface {
    ImplicitSurface::new(p, t, KernelParams::default())
}

/// max |phi - d| over points `d` above the interiors of the six faces of the unit box
/// [0,1]^3 (at least `margin` from the edges), |d| <= `band`; and phi at 1 cm above the top
/// face's middle.
fn box_errors(surf: &ImplicitSurface, margin: f64, band: f64) -> (f64, f64) {
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    for _ in 0..6000 {
        let axis = (rng.uniform() * 3.0) as usize % 3;
        let side = rng.uniform() < 0.5;
        let d = rng.range(-band, band);
        let mut q = Vec3::new(rng.range(margin, 1.0 - margin), rng.range(margin, 1.0 - margin), 0.0);
        q = match axis {
            0 => Vec3::new(0.0, q.x, q.y),
            1 => Vec3::new(q.x, 0.0, q.y),
            _ => q,
        };
        q[axis] = if side { 1.0 + d } else { -d };
        worst = worst.max((surf.potential(&q) - d).abs());
    }
    (worst, surf.potential(&Vec3::new(0.5, 1.01, 0.5)))
}

/// max |phi - distance to the cylinder| over points within `band` of the side (at least
/// `margin` from the rims) and of the caps (at least `margin` inside the rim).
fn cylinder_errors(surf: &ImplicitSurface, r: f64, len: f64, margin: f64, band: f64) -> (f64, f64) {
    let mut rng = Rng(11);
    let (mut side, mut caps): (f64, f64) = (0.0, 0.0);
    for _ in 0..6000 {
        let a = rng.range(0.0, 2.0 * PI);
        let d = rng.range(-band, band);
        let z = rng.range(-0.5 * len + margin, 0.5 * len - margin);
        let q = Vec3::new((r + d) * a.cos(), (r + d) * a.sin(), z);
        side = side.max((surf.potential(&q) - cylinder_distance(r, len, &q)).abs());
        let rho = (r - margin) * rng.uniform().sqrt();
        let z = if rng.uniform() < 0.5 { 0.5 * len + d } else { -0.5 * len - d };
        let q = Vec3::new(rho * a.cos(), rho * a.sin(), z);
        caps = caps.max((surf.potential(&q) - cylinder_distance(r, len, &q)).abs());
    }
    (side, caps)
}

#[test]
fn measurements_before_and_after() {
    let (p, t) = box12(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0));
    let s = surface(&p, &t);
    let (e, top) = box_errors(&s, 0.1, 0.05);
    println!("box 12 triangles: max |phi - d| above face interiors (10 cm from edges, |d| <= 5 cm) = {e:.4e} m; phi 1 cm above the top middle = {top:.4e} m");
    let (e, _) = box_errors(&s, 0.1, 0.01);
    println!("box 12 triangles: same with |d| <= 1 cm: {e:.4e} m");
    for n in [16, 32, 64, 128, 256] {
        let (p, t) = fan_cylinder(0.5, 0.6, n);
        let s = surface(&p, &t);
        let sag = 0.5 * (1.0 - (PI / n as f64).cos());
        let (side, caps) = cylinder_errors(&s, 0.5, 0.6, 0.1, 0.01);
        println!("fan cylinder {n:>3} facets: max |phi - d| (|d| <= 1 cm, 10 cm from rims): side {side:.4e} m, caps {caps:.4e} m; sagitta {sag:.3e} m");
    }
}
