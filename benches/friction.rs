//! The friction stage alone: staggered projections (polar cone) on a soft block resting
//! and partly sliding on a deformable plane, at about 100, 1k and 10k contacts.
//!
//! `W = J M^-1 J^T` with lumped masses: contact i sits between vertex i of the block and
//! the sheet vertices around it (a 2x2 patch: each contact couples with its 8 grid
//! neighbours; the "dense" case uses a 3x3 patch: 24 neighbours), frames tilted a little so
//! that W_NT != 0. `b`: approaching normal velocity, a common slip plus noise (about half
//! the contacts stick). Cold start: r_N from the diagonal, r_T = 0; warm start: the
//! previous solution with `b` perturbed by 1%.
//!
//! `cargo bench --bench friction` (prints medians of its own runs on 1 and 2 threads, then
//! criterion's on the global pool).

use std::time::Instant;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use smoothcontact::friction::{BlockSparseDelassus, ConeKind, FrictionProblem, FrictionSettings};
use smoothcontact::math::{Mat3, Vec3};

struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

fn frame(n: Vec3) -> Mat3 {
    let a = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    Mat3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}

/// `n x n` contacts; each contact's sheet patch is `patch x patch` vertices.
fn problem(n: usize, patch: usize) -> (BlockSparseDelassus, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = Lcg(12345);
    let m = n * n;
    let (inv_point, inv_sheet) = (1.0 / 0.01, 1.0 / 0.02);
    let wgt = 1.0 / (patch * patch) as f64;
    let frames: Vec<Mat3> =
        (0..m).map(|_| frame(Vec3::new(0.1 * rng.sym(), 0.1 * rng.sym(), 1.0).normalize())).collect();
    let reach = patch as isize - 1;
    let mut t = Vec::new();
    for i in 0..m {
        let (x, y) = ((i % n) as isize, (i / n) as isize);
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (xj, yj) = (x + dx, y + dy);
                if xj < 0 || yj < 0 || xj >= n as isize || yj >= n as isize {
                    continue;
                }
                let j = xj as usize + n * yj as usize;
                // Shared sheet vertices of the two patches.
                let shared = ((patch as isize - dx.abs()) * (patch as isize - dy.abs())) as f64;
                let mut s = shared * wgt * wgt * inv_sheet;
                if i == j {
                    s += inv_point;
                }
                t.push((i, j, frames[i] * frames[j].transpose() * s));
            }
        }
    }
    let w = BlockSparseDelassus::from_triplets(m, t).unwrap();
    let mut b = vec![0.0; 3 * m];
    let mut r = vec![0.0; 3 * m];
    for i in 0..m {
        b[3 * i] = -0.1 * (1.0 + 0.5 * rng.uniform());
        b[3 * i + 1] = 0.03 + 0.03 * rng.sym();
        b[3 * i + 2] = 0.03 * rng.sym();
        let wii = w.block(i, i).unwrap()[(0, 0)];
        r[3 * i] = -b[3 * i] / wii;
    }
    (w, b, vec![0.5; m], r)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn report(threads: usize) {
    let settings = FrictionSettings::default();
    println!("friction stage, polar cone, {threads} thread(s), default settings {settings:?}");
    println!(
        "{:>22} {:>8} {:>7} {:>9} {:>9} {:>7} {:>9} {:>10} {:>10}",
        "case", "contacts", "colours", "setup ms", "solve ms", "rounds", "sweeps", "residual", "warm ms"
    );
    for (label, n, patch) in [
        ("grid 8-nbr", 10, 2),
        ("grid 8-nbr", 32, 2),
        ("grid 8-nbr", 100, 2),
        ("dense 24-nbr", 32, 3),
        ("dense 24-nbr", 100, 3),
    ] {
        let (w, b, mu, r0) = problem(n, patch);
        let runs = if n >= 100 { 7 } else { 21 };
        let mut setup = Vec::new();
        let mut solve = Vec::new();
        let mut warm = Vec::new();
        let mut last = None;
        for _ in 0..runs {
            let t0 = Instant::now();
            let p = FrictionProblem::new(&w, &b, &mu).unwrap();
            let t1 = Instant::now();
            let res = p.solve_staggered(&r0, &settings).unwrap();
            let t2 = Instant::now();
            // Next step: b perturbed by 1%, warm start from this result.
            let b2: Vec<f64> =
                b.iter().enumerate().map(|(k, x)| x * (1.0 + 0.01 * ((k % 7) as f64 - 3.0) / 3.0)).collect();
            let p2 = FrictionProblem::new(&w, &b2, &mu).unwrap();
            let t3 = Instant::now();
            let _ = p2.solve_staggered(&res.impulses, &settings).unwrap();
            let t4 = Instant::now();
            setup.push((t1 - t0).as_secs_f64() * 1e3);
            solve.push((t2 - t1).as_secs_f64() * 1e3);
            warm.push((t4 - t3).as_secs_f64() * 1e3);
            last = Some((p.colour_count(), res));
        }
        let (colours, res) = last.unwrap();
        println!(
            "{:>22} {:>8} {:>7} {:>9.2} {:>9.2} {:>7} {:>9} {:>10.1e} {:>10.2}{}",
            label,
            n * n,
            colours,
            median(setup),
            median(solve),
            res.iterations,
            res.sweeps,
            res.residual,
            median(warm),
            if res.converged { "" } else { "  (not converged)" }
        );
    }
    // Pyramid baseline for comparison at 10k.
    let (w, b, mu, r0) = problem(100, 2);
    let p = FrictionProblem::new(&w, &b, &mu).unwrap();
    for k in [4u32, 8] {
        let s = FrictionSettings { cone: ConeKind::Pyramid(k), ..Default::default() };
        let t: Vec<f64> = (0..5)
            .map(|_| {
                let t0 = Instant::now();
                let _ = p.solve_staggered(&r0, &s).unwrap();
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        println!("{:>22} {:>8} solve ms {:.2}", format!("pyramid {k}, 8-nbr"), 10_000, median(t));
    }
}

fn bench(c: &mut Criterion) {
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| report(threads));
    }
    let settings = FrictionSettings::default();
    let mut g = c.benchmark_group("friction_staggered");
    g.sample_size(10);
    for (label, n, patch) in [("grid", 10, 2), ("grid", 32, 2), ("grid", 100, 2), ("dense", 100, 3)] {
        let (w, b, mu, r0) = problem(n, patch);
        g.bench_with_input(BenchmarkId::new(label, n * n), &n, |bch, _| {
            bch.iter(|| FrictionProblem::new(&w, &b, &mu).unwrap().solve_staggered(&r0, &settings).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
