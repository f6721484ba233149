//! Mesh generators for tests, benches and the demo.

use std::collections::HashMap;

use crate::math::Vec3;

/// A box `[lo, hi]` split into `n[0] x n[1] x n[2]` cells of 6 tets each (Kuhn
/// subdivision: conforming, every tet positively oriented).
/// Returns (positions, tets); vertex (i, j, k) has index `i + (n0 + 1) (j + (n1 + 1) k)`.
pub fn box_tets(lo: Vec3, hi: Vec3, n: [usize; 3]) -> (Vec<Vec3>, Vec<[u32; 4]>) {
    let [nx, ny, nz] = n.map(|c| c.max(1));
    let id = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u32;
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                let t = Vec3::new(i as f64 / nx as f64, j as f64 / ny as f64, k as f64 / nz as f64);
                positions.push(lo + (hi - lo).component_mul(&t));
            }
        }
    }
    const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for p in PERMS {
                    let mut c = [i, j, k];
                    let mut tet = [id(c[0], c[1], c[2]); 4];
                    for (s, &axis) in p.iter().enumerate() {
                        c[axis] += 1;
                        tet[s + 1] = id(c[0], c[1], c[2]);
                    }
                    let x = tet.map(|v| positions[v as usize]);
                    if super::tet_mesh::tet_det(&x[0], &x[1], &x[2], &x[3]) < 0.0 {
                        tet.swap(2, 3);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    (positions, tets)
}

/// The 12 outward triangles of the box [lo, hi]: corner k at (bit 0 of k: x, bit 1: y,
/// bit 2: z) taken from hi where the bit is set, from lo where not.
pub fn box_triangles(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let pick = |k: usize, bit: usize, axis: usize| if k >> bit & 1 == 1 { hi[axis] } else { lo[axis] };
    let p = (0..8).map(|k| Vec3::new(pick(k, 0, 0), pick(k, 1, 1), pick(k, 2, 2))).collect();
    // each face's quad counter-clockwise seen from outside
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let t = quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
    (p, t)
}

/// A flat square grid of `n x n` cells (2 triangles each) in the plane y = `height`,
/// centred on (cx, cz), facing +y. Returns (positions, triangles).
pub fn ground_grid(cx: f64, cz: f64, half_size: f64, height: f64, n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = n.max(1);
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let u = -half_size + 2.0 * half_size * i as f64 / n as f64;
            let w = -half_size + 2.0 * half_size * j as f64 / n as f64;
            positions.push(Vec3::new(cx + u, height, cz + w));
        }
    }
    let id = |i: usize, j: usize| (i + (n + 1) * j) as u32;
    let mut tris = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            // (x, z) grid: counter-clockwise seen from +y is (i,j) -> (i,j+1) -> (i+1,j).
            tris.push([id(i, j), id(i, j + 1), id(i + 1, j)]);
            tris.push([id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)]);
        }
    }
    (positions, tris)
}

/// An icosphere of radius `r` about `center`, `subdivisions` times refined (20 4^s faces),
/// counter-clockwise seen from outside.
pub fn icosphere(center: Vec3, r: f64, subdivisions: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|c| Vec3::new(c[0], c[1], c[2]).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                p.push(((p[a as usize] + p[b as usize]) / 2.0).normalize());
                (p.len() - 1) as u32
            })
        };
        let mut g = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            g.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    (p.into_iter().map(|q| center + r * q).collect(), f)
}

/// A closed cylinder as DCC tools export it: axis along z, radius `r`, length `length`,
/// centred at `center`, `facets` side facets each split into two triangles spanning the
/// whole length, and each cap a fan from its first rim vertex. `angle` (rad) is the angle
/// of the first rim vertex about the axis (from +x towards +y). Counter-clockwise seen
/// from outside.
pub fn fan_cylinder(center: Vec3, r: f64, length: f64, facets: usize, angle: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = facets.max(3) as u32;
    let mut p = Vec::with_capacity(2 * n as usize);
    for z in [-0.5 * length, 0.5 * length] {
        for i in 0..n {
            let a = angle + std::f64::consts::TAU * i as f64 / n as f64;
            p.push(center + Vec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let (lo, hi) = (|i: u32| i % n, |i: u32| n + i % n);
    let mut t = Vec::with_capacity(4 * n as usize);
    for i in 0..n {
        t.push([lo(i), lo(i + 1), hi(i + 1)]);
        t.push([lo(i), hi(i + 1), hi(i)]);
    }
    for i in 1..n - 1 {
        t.push([hi(0), hi(i), hi(i + 1)]);
        t.push([lo(0), lo(i + 1), lo(i)]);
    }
    (p, t)
}

/// A UV sphere of radius `r` about `center`: `rings` latitude bands (>= 2) and `segments`
/// longitude segments (>= 3), poles on the y axis closed by triangle fans, each band's
/// quads split in two. Counter-clockwise seen from outside.
pub fn uv_sphere(center: Vec3, r: f64, rings: usize, segments: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (rings, segs) = (rings.max(2) as u32, segments.max(3) as u32);
    let pi = std::f64::consts::PI;
    let mut p = vec![center + Vec3::new(0.0, r, 0.0)];
    for i in 1..rings {
        let th = pi * i as f64 / rings as f64;
        for j in 0..segs {
            let ph = 2.0 * pi * j as f64 / segs as f64;
            p.push(center + Vec3::new(r * th.sin() * ph.cos(), r * th.cos(), -r * th.sin() * ph.sin()));
        }
    }
    p.push(center + Vec3::new(0.0, -r, 0.0));
    let south = p.len() as u32 - 1;
    let v = |i: u32, j: u32| 1 + (i - 1) * segs + j % segs;
    let mut t = Vec::new();
    for j in 0..segs {
        t.push([0, v(1, j), v(1, j + 1)]);
        t.push([south, v(rings - 1, j + 1), v(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segs {
            t.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            t.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    (p, t)
}

/// A ball of radius `r` about `center`: the cube [-1, 1]^3 of `n^3` Kuhn cells (n even, so
/// the centre is vertex `centre_index`) mapped onto the ball along rays,
/// `p -> p |p|_inf / |p|_2`, which sends the cube's surface onto the sphere.
/// Returns (positions, tets, centre vertex index).
pub fn ball_tets(center: Vec3, r: f64, n: usize) -> (Vec<Vec3>, Vec<[u32; 4]>, u32) {
    let n = n.max(2).div_ceil(2) * 2;
    let (p, t) = box_tets(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0), [n, n, n]);
    let mapped = p
        .iter()
        .map(|q| {
            let l2 = q.norm();
            let linf = q.amax();
            if l2 == 0.0 {
                center
            } else {
                center + q * (r * linf / l2)
            }
        })
        .collect();
    let h = n / 2;
    let centre = (h + (n + 1) * (h + (n + 1) * h)) as u32;
    (mapped, t, centre)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_faces_outward() {
        let (p, f) = icosphere(Vec3::new(1.0, 2.0, 3.0), 2.0, 2);
        assert_eq!(f.len(), 320);
        for t in &f {
            let [a, b, c] = t.map(|i| p[i as usize]);
            let n = (b - a).cross(&(c - a));
            assert!(n.dot(&((a + b + c) / 3.0 - Vec3::new(1.0, 2.0, 3.0))) > 0.0);
        }
    }

    #[test]
    fn ground_grid_faces_up() {
        let (p, f) = ground_grid(0.0, 0.0, 1.0, -0.5, 3);
        for t in &f {
            let [a, b, c] = t.map(|i| p[i as usize]);
            assert!((b - a).cross(&(c - a)).y > 0.0);
        }
    }

    /// Closed and outward: every edge is shared by exactly two triangles in opposite
    /// directions, and the enclosed volume (divergence theorem) is positive and close to
    /// the shape's (the inscribed polytope's volume, within 5% at these resolutions).
    fn closed_outward(p: &[Vec3], t: &[[u32; 3]], volume: f64) {
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        let mut v6 = 0.0;
        for tri in t {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
            let [a, b, c] = tri.map(|i| p[i as usize]);
            v6 += a.dot(&b.cross(&c));
        }
        assert!(edges.values().all(|&s| s == 0), "an edge not shared by two opposite triangles");
        let v = v6 / 6.0;
        assert!(v > 0.0 && (v - volume).abs() < 0.05 * volume, "volume {v} vs {volume}");
    }

    #[test]
    fn fan_cylinder_and_uv_sphere_are_closed_and_outward() {
        let pi = std::f64::consts::PI;
        let (p, t) = fan_cylinder(Vec3::new(0.1, -0.2, 0.3), 0.5, 0.6, 32, 0.3);
        assert_eq!((p.len(), t.len()), (64, 2 * 32 + 2 * 30));
        closed_outward(&p, &t, pi * 0.25 * 0.6);
        let (p, t) = uv_sphere(Vec3::new(0.0, -1.0, 0.0), 1.0, 16, 32);
        assert_eq!(t.len(), 2 * 32 * 15);
        closed_outward(&p, &t, 4.0 / 3.0 * pi);
    }
}
