//! Throughput of the implicit-surface queries (single core unless the name says otherwise).
//!
//! `cargo bench --bench implicit` (all), or e.g. `cargo bench --bench implicit -- smooth/`.
//! Queries: random points within +-R/2 (normal and tangential) of random samples.
//! The `kiddo` rows do the same work with the neighbour search done by a kiddo k-d tree.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, BenchmarkId, Criterion, Throughput};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use smoothcontact::implicit::{ImplicitSurface, KernelParams, PolygonalSurface};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, icosphere};
use smoothcontact::mesh::TetMesh;

const QUERIES: usize = 100_000;

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

type Mesh = (&'static str, Vec<Vec3>, Vec<[u32; 3]>);

fn meshes() -> Vec<Mesh> {
    let (p, t) = icosphere(Vec3::zeros(), 1.0, 5);
    let (bp, bt) = box_tets(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0), [29, 29, 29]);
    let bm = TetMesh::new(bp, bt).unwrap();
    // the box boundary projected onto the unit sphere: a curved 10k-triangle surface
    let cube_sphere: Vec<Vec3> = bm.positions.iter().map(|x| if x.norm() > 0.0 { x.normalize() } else { *x }).collect();
    vec![
        ("box10k", bm.positions, bm.boundary.clone()),
        ("cubesphere10k", cube_sphere, bm.boundary),
        ("sphere20k", p, t),
    ]
}

/// Thread CPU time, so that the per-core rate does not depend on what else the machine runs.
fn cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Queries per CPU-second of `f` over `qs` (best of 5 passes).
fn rate(qs: &[Vec3], mut f: impl FnMut(&Vec3) -> f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t0 = cpu_seconds();
        black_box(qs.iter().map(&mut f).sum::<f64>());
        best = best.min(cpu_seconds() - t0);
    }
    qs.len() as f64 / best
}

/// A table of single-thread rates in CPU time, random and spatially coherent query order.
fn cpu_report() {
    println!("\nqueries per CPU-second, one thread ({QUERIES} queries near the surface; M = 1e6)");
    println!(
        "{:<14} {:>8} {:>5} | {:>9} {:>9} {:>9} {:>9} | {:>9} {:>9} | {:>9} {:>9}",
        "mesh", "tris", "nbrs", "grid", "grid/2", "kiddo", "coherent", "search", "kiddo-s", "polygonal", "coherent"
    );
    for (name, p, t) in meshes() {
        let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
        let mut half = surf.clone();
        half.set_cells_per_radius(2);
        let kd = KiddoSurface::new(&surf);
        let poly = PolygonalSurface::new(&p, &t);
        let qs = queries(&surf, QUERIES);
        let coherent = coherent_queries(&surf, QUERIES);
        let mut v = Vec::new();
        let nb = qs
            .iter()
            .map(|q| {
                surf.samples_within(q, 0.0, &mut v);
                v.len()
            })
            .sum::<usize>() as f64
            / qs.len() as f64;
        let m = |x: f64| format!("{:.2}M", x / 1e6);
        println!(
            "{:<14} {:>8} {:>5.1} | {:>9} {:>9} {:>9} {:>9} | {:>9} {:>9} | {:>9} {:>9}",
            name,
            t.len(),
            nb,
            m(rate(&qs, |q| surf.potential_gradient(q).0)),
            m(rate(&qs, |q| half.potential_gradient(q).0)),
            m(rate(&qs, |q| kd.potential_gradient(q).0)),
            m(rate(&coherent, |q| surf.potential_gradient(q).0)),
            m(rate(&qs, |q| {
                surf.samples_within(q, 0.0, &mut v);
                v.len() as f64
            })),
            m(rate(&qs, |q| kd.count(q) as f64)),
            m(rate(&qs, |q| poly.signed_distance_gradient(q).0)),
            m(rate(&coherent, |q| poly.signed_distance_gradient(q).0))
        );
    }
    println!("\nother queries (per CPU-second, random order) and rebuilds (CPU ms per update)");
    println!(
        "{:<14} | {:>9} {:>9} {:>9} {:>9} | {:>9} {:>9} {:>9}",
        "mesh", "potential", "hessian", "jacobian", "weights", "smooth-up", "poly-up", "poly-refit"
    );
    for (name, p, t) in meshes() {
        let mut surf = ImplicitSurface::new(&p, &t, KernelParams::default());
        let mut poly = PolygonalSurface::new(&p, &t);
        let qs = queries(&surf, QUERIES);
        let m = |x: f64| format!("{:.2}M", x / 1e6);
        let mut jac = Vec::new();
        let mut w = Vec::new();
        let line = format!(
            "{:<14} | {:>9} {:>9} {:>9} {:>9} |",
            name,
            m(rate(&qs, |q| surf.potential(q))),
            m(rate(&qs, |q| surf.potential_hessian(q).2[(0, 0)])),
            m(rate(&qs, |q| {
                surf.vertex_jacobian(q, &mut jac);
                jac.len() as f64
            })),
            m(rate(&qs, |q| {
                surf.weights(q, &mut w);
                w.len() as f64
            }))
        );
        let ups = |f: &mut dyn FnMut()| {
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let t0 = cpu_seconds();
                f();
                best = best.min(cpu_seconds() - t0);
            }
            best * 1e3
        };
        let su = ups(&mut || surf.update(black_box(&p)));
        let pu = ups(&mut || poly.update(black_box(&p)));
        let pr = ups(&mut || poly.update_refit(black_box(&p)));
        println!("{line} {su:>9.2} {pu:>9.2} {pr:>9.2}");
    }
    println!();
}

fn queries(surf: &ImplicitSurface, n: usize) -> Vec<Vec3> {
    tagged_queries(surf, n).into_iter().map(|e| e.1).collect()
}

/// (generating sample, query) pairs.
fn tagged_queries(surf: &ImplicitSurface, n: usize) -> Vec<(u32, Vec3)> {
    let mut rng = Lcg(42);
    let tris = surf.sample_count() as u32;
    (0..n)
        .map(|_| {
            let s = (((rng.next() + 0.5) * tris as f64) as u32).min(tris - 1);
            let r = surf.sample_radius(s);
            let c = surf.sample_position(s);
            let nrm = surf.sample_normal(s);
            let j = Vec3::new(rng.next(), rng.next(), rng.next()) * r;
            (s, c + nrm * (rng.next() * r) + (j - nrm * nrm.dot(&j)))
        })
        .collect()
}

/// The same queries in triangle order (spatially coherent, like the vertices of a mesh
/// queried in index order).
fn coherent_queries(surf: &ImplicitSurface, n: usize) -> Vec<Vec3> {
    let mut tagged = tagged_queries(surf, n);
    tagged.sort_by_key(|e| e.0);
    tagged.into_iter().map(|e| e.1).collect()
}

/// The same potential+gradient as `ImplicitSurface::potential_gradient`, with kiddo's search.
struct KiddoSurface<'a> {
    surf: &'a ImplicitSurface,
    ids: Vec<u32>,
    tree: ImmutableKdTree<f64, 3>,
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
}

impl<'a> KiddoSurface<'a> {
    fn new(surf: &'a ImplicitSurface) -> Self {
        let ids: Vec<u32> = (0..surf.sample_count() as u32).filter(|&s| surf.sample_active(s)).collect();
        let pos: Vec<Vec3> = ids.iter().map(|&t| surf.sample_position(t)).collect();
        let nrm: Vec<Vec3> = ids.iter().map(|&t| surf.sample_normal(t)).collect();
        let pts: Vec<[f64; 3]> = pos.iter().map(|p| [p.x, p.y, p.z]).collect();
        KiddoSurface { surf, ids, tree: ImmutableKdTree::new_from_slice(&pts).unwrap(), pos, nrm }
    }

    #[inline]
    fn count(&self, q: &Vec3) -> usize {
        let r = self.surf.radius();
        let mut n = 0;
        self.tree
            .query(&[q.x, q.y, q.z])
            .within::<SquaredEuclidean<f64>>(r * r)
            .unsorted()
            .exclusive_boundaries()
            .visit(|item| {
                let s = self.ids[item.item as usize];
                if item.distance < self.surf.sample_radius(s).powi(2) {
                    n += 1
                }
            });
        n
    }

    #[inline]
    fn potential_gradient(&self, q: &Vec3) -> (f64, Vec3) {
        let r = self.surf.radius();
        let (mut first, mut psi_ref, mut w_sum, mut wpsi) = (true, 0.0, 0.0, 0.0);
        let (mut gw, mut gpsi, mut wn) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        self.tree
            .query(&[q.x, q.y, q.z])
            .within::<SquaredEuclidean<f64>>(r * r)
            .unsorted()
            .exclusive_boundaries()
            .visit(|item| {
                let i = item.item as usize;
                let s = self.ids[i];
                if item.distance >= self.surf.sample_radius(s).powi(2) {
                    return;
                }
                let d = q - self.pos[i];
                let n = self.nrm[i];
                let psi = n.dot(&d);
                if first {
                    psi_ref = psi;
                    first = false;
                }
                let dp = psi - psi_ref;
                let (w, a) = self.surf.sample_weight_grad(s, item.distance);
                w_sum += w;
                wpsi += w * dp;
                gw += a * d;
                gpsi += (a * dp) * d;
                wn += w * n;
            });
        if w_sum > 0.0 {
            let inv = 1.0 / w_sum;
            let dphi = wpsi * inv;
            (psi_ref + dphi, (gpsi - dphi * gw + wn) * inv)
        } else {
            self.surf.potential_gradient(q)
        }
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

fn smooth(c: &mut Criterion) {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for (name, p, t) in meshes() {
        let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
        let mut surf2 = surf.clone();
        surf2.set_cells_per_radius(2);
        let qs = queries(&surf, QUERIES);
        let nb: usize = qs
            .iter()
            .map(|q| {
                let mut v = Vec::new();
                surf.samples_within(q, 0.0, &mut v);
                v.len()
            })
            .sum();
        println!(
            "{name}: {} triangles, R = {:.4}, mean neighbourhood {:.1} samples",
            t.len(),
            surf.radius(),
            nb as f64 / qs.len() as f64
        );
        let kd = KiddoSurface::new(&surf);
        // the kiddo variant computes the same numbers (up to summation order)
        for q in qs.iter().take(1000) {
            let (a, ga) = surf.potential_gradient(q);
            let (b, gb) = kd.potential_gradient(q);
            assert!((a - b).abs() < 1e-9 && (ga - gb).norm() < 1e-6, "kiddo variant disagrees at {q:?}");
        }
        let mut g = c.benchmark_group("smooth");
        g.throughput(Throughput::Elements(qs.len() as u64));
        g.bench_function(BenchmarkId::new("potential_gradient/grid", name), |b| {
            b.iter(|| qs.iter().map(|q| surf.potential_gradient(q).0).sum::<f64>())
        });
        g.bench_function(BenchmarkId::new("potential_gradient/grid_half_cells", name), |b| {
            b.iter(|| qs.iter().map(|q| surf2.potential_gradient(q).0).sum::<f64>())
        });
        g.bench_function(BenchmarkId::new("potential_gradient/kiddo", name), |b| {
            b.iter(|| qs.iter().map(|q| kd.potential_gradient(q).0).sum::<f64>())
        });
        g.bench_function(BenchmarkId::new("potential/grid", name), |b| {
            b.iter(|| qs.iter().map(|q| surf.potential(q)).sum::<f64>())
        });
        g.bench_function(BenchmarkId::new("search_only/grid", name), |b| {
            let mut v = Vec::new();
            b.iter(|| {
                qs.iter()
                    .map(|q| {
                        surf.samples_within(q, 0.0, &mut v);
                        v.len()
                    })
                    .sum::<usize>()
            })
        });
        g.bench_function(BenchmarkId::new("search_only/kiddo", name), |b| {
            b.iter(|| qs.iter().map(|q| kd.count(q)).sum::<usize>())
        });
        g.bench_function(BenchmarkId::new("potential_hessian", name), |b| {
            b.iter(|| qs.iter().map(|q| surf.potential_hessian(q).2[(0, 0)]).sum::<f64>())
        });
        g.bench_function(BenchmarkId::new("vertex_jacobian", name), |b| {
            let mut out = Vec::new();
            b.iter(|| {
                qs.iter()
                    .map(|q| {
                        surf.vertex_jacobian(q, &mut out);
                        out.len()
                    })
                    .sum::<usize>()
            })
        });
        let (mut phi, mut grad) = (vec![0.0; qs.len()], vec![Vec3::zeros(); qs.len()]);
        g.bench_function(BenchmarkId::new("batch_1_thread", name), |b| {
            b.iter(|| one.install(|| surf.potentials(&qs, &mut phi, Some(&mut grad))))
        });
        g.bench_function(BenchmarkId::new("batch_2_threads", name), |b| {
            b.iter(|| two.install(|| surf.potentials(&qs, &mut phi, Some(&mut grad))))
        });
        g.throughput(Throughput::Elements(1));
        let mut moving = surf.clone();
        g.bench_function(BenchmarkId::new("update", name), |b| b.iter(|| moving.update(black_box(&p))));
        g.bench_function(BenchmarkId::new("build_kiddo_tree", name), |b| {
            b.iter(|| black_box(KiddoSurface::new(&surf)).pos.len())
        });
        g.finish();
    }
}

fn polygonal(c: &mut Criterion) {
    for (name, p, t) in meshes() {
        let surf = ImplicitSurface::new(&p, &t, KernelParams::default());
        let qs = queries(&surf, QUERIES);
        let poly = PolygonalSurface::new(&p, &t);
        let mut g = c.benchmark_group("polygonal");
        g.throughput(Throughput::Elements(qs.len() as u64));
        g.bench_function(BenchmarkId::new("signed_distance_gradient", name), |b| {
            b.iter(|| qs.iter().map(|q| poly.signed_distance_gradient(q).0).sum::<f64>())
        });
        g.throughput(Throughput::Elements(1));
        let mut moving = poly.clone();
        g.bench_function(BenchmarkId::new("update", name), |b| b.iter(|| moving.update(black_box(&p))));
        g.finish();
    }
}

criterion_group! { name = benches; config = config(); targets = smooth, polygonal }

fn main() {
    cpu_report();
    if std::env::var_os("SC_BENCH_CPU_ONLY").is_some() {
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
