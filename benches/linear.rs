//! The step's linear algebra on the real Newton matrices of soft cubes (E 1e5, nu 0.4,
//! rho 1000, h = 0.01 s, at rest): numeric factorisation simplicial vs supernodal vs dense,
//! and solving the friction round's right-hand sides (3 per bottom-face vertex).
//!
//! Then the numeric factorisation alone at larger sizes: faer's sequential supernodal
//! factor against ours (`FactorKind::Tiled`, src/solver/tiled.rs) on 1 and 2 threads,
//! wall and process CPU time (median of a few runs: the machine is shared).
//!
//! `cargo bench --bench linear` (`SC_LINEAR_CELLS=8,12,16,20,26` picks the cubes of the
//! second part, the default stops at 20: 26 (105k tets) takes about 2 minutes;
//! `SC_LINEAR_VARIANTS=faer1,tiled1,tiled2` the factorisations and thread counts;
//! `SC_LINEAR_TILES=128x512` the tiles; `SC_LINEAR_ONLY_LARGE=1` skips the first part)

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltRegularization};
use faer::{Mat, Par};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::box_tets;
use smoothcontact::solver::cholesky::FactorKind;
use smoothcontact::solver::newton::Objective;
use smoothcontact::solver::tiled::Tiles;
use smoothcontact::solver::{BlockSparseMatrix, SparseCholesky};
use smoothcontact::system::{Assembly, IncrementalPotential, StepTerms};
use smoothcontact::{SolidParams, World, WorldSettings};

/// Median wall time of `f` over enough repetitions to fill ~0.3 s (s).
fn median(mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    f();
    let once = t0.elapsed().as_secs_f64().max(1e-7);
    let reps = ((0.3 / once) as usize).clamp(5, 2000);
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// Process CPU seconds so far (all threads).
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// The Newton matrix of an `n^3`-cell soft cube at rest (E 1e5, nu 0.4, rho 1000, h 0.01).
fn cube_hessian(n: usize) -> BlockSparseMatrix {
    let mut w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [n, n, n]);
    let params = SolidParams { youngs_modulus: 1e5, poisson_ratio: 0.4, density: 1000.0, ..Default::default() };
    w.add_solid(&params, p.clone(), t).unwrap();
    let asm = Assembly::new(w.body_slots());
    let x_ref: Vec<f64> = p.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
    let terms = StepTerms { h: 0.01, inertia: true, x_ref: x_ref.clone(), x0: vec![p.clone()], ..Default::default() };
    let mut config = vec![p.clone()];
    let mut obj =
        IncrementalPotential { bodies: w.body_slots(), asm: &asm, terms: &terms, config: &mut config, projected: true };
    let mut h: BlockSparseMatrix = asm.new_matrix();
    let mut g = vec![0.0; x_ref.len()];
    obj.gradient_hessian(&x_ref, &mut g, &mut h);
    h
}

/// Median wall and process-CPU seconds of `runs` numeric factorisations after one untimed.
fn factor_time(chol: &mut SparseCholesky, h: &BlockSparseMatrix, runs: usize) -> (f64, f64) {
    chol.factorize(h).unwrap();
    let mut wall = vec![];
    let mut cpu = vec![];
    for _ in 0..runs {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        chol.factorize(h).unwrap();
        wall.push(t0.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c0);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[runs / 2], cpu[runs / 2])
}

fn large_factorisations() {
    let cells: Vec<usize> = std::env::var("SC_LINEAR_CELLS")
        .ok()
        .map(|v| v.split(',').filter_map(|c| c.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![8, 12, 16, 20]);
    // SC_LINEAR_VARIANTS=faer1,tiled1,tiled2 (the default) picks the factorisations
    let variants: Vec<(FactorKind, usize)> = std::env::var("SC_LINEAR_VARIANTS")
        .unwrap_or_else(|_| "faer1,tiled1,tiled2".into())
        .split(',')
        .filter_map(|v| {
            let (kind, threads) = v.trim().split_at(v.trim().find(|c: char| c.is_ascii_digit())?);
            let kind = match kind {
                "faer" => FactorKind::Supernodal,
                "tiled" => FactorKind::Tiled,
                _ => return None,
            };
            Some((kind, threads.parse().ok()?))
        })
        .collect();
    // SC_LINEAR_TILES=128x512: the tiled factorisation's tile (columns x rows)
    let tiles = std::env::var("SC_LINEAR_TILES").ok().and_then(|v| {
        let (c, r) = v.split_once('x')?;
        Some(Tiles { cols: c.trim().parse().ok()?, rows: r.trim().parse().ok()? })
    });
    for n in cells {
        let h = cube_hessian(n);
        let runs = if n >= 20 { 3 } else { 7 };
        let mut line = format!("{} tets, dim {}:", 6 * n * n * n, h.dim());
        for (kind, threads) in variants.iter().copied() {
            let w = World::new(WorldSettings { thread_count: threads, ..Default::default() }).unwrap();
            let mut chol = SparseCholesky::new();
            chol.kind = kind;
            chol.kernels = w.dense_kernels();
            if let Some(tiles) = tiles {
                chol.tiles = tiles;
            }
            let (wall, cpu) = factor_time(&mut chol, &h, runs);
            line += &format!(" {kind:?} {threads} thr {:.1} ms (cpu {:.1} ms);", wall * 1e3, cpu * 1e3);
        }
        println!("{line}");
    }
}

fn main() {
    if std::env::var("SC_LINEAR_ONLY_LARGE").is_err() {
        small_scenes();
    }
    large_factorisations();
}

fn small_scenes() {
    for n in [2usize, 3, 4, 5, 6, 8] {
        let mut w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
        let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [n, n, n]);
        let params = SolidParams { youngs_modulus: 1e5, poisson_ratio: 0.4, density: 1000.0, ..Default::default() };
        w.add_solid(&params, p.clone(), t).unwrap();
        let asm = Assembly::new(w.body_slots());
        let x_ref: Vec<f64> = p.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
        let terms =
            StepTerms { h: 0.01, inertia: true, x_ref: x_ref.clone(), x0: vec![p.clone()], ..Default::default() };
        let mut config = vec![p.clone()];
        let mut obj = IncrementalPotential {
            bodies: w.body_slots(),
            asm: &asm,
            terms: &terms,
            config: &mut config,
            projected: true,
        };
        let mut h: BlockSparseMatrix = asm.new_matrix();
        let mut g = vec![0.0; x_ref.len()];
        obj.gradient_hessian(&x_ref, &mut g, &mut h);
        let dim = h.dim();
        // right-hand sides: unit vectors on the bottom face's vertices (the friction contacts)
        let bottom: Vec<usize> = (0..p.len()).filter(|&i| p[i].y == 0.0).collect();
        let k = 3 * bottom.len();
        let mut rhs = vec![0.0; dim * k];
        for (c, &v) in bottom.iter().enumerate() {
            for d in 0..3 {
                rhs[(3 * c + d) * dim + 3 * v + d] = 1.0;
            }
        }
        let mut line = format!("n {n}: dim {dim}, {k} rhs;");
        for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
            let mut chol = SparseCholesky::new();
            chol.kind = kind;
            chol.factorize(&h).unwrap();
            let tf = median(|| chol.factorize(&h).unwrap());
            let mut b = rhs.clone();
            let ts = median(|| {
                b.copy_from_slice(&rhs);
                chol.solve_many_in_place(&mut b, k)
            });
            let mut one = rhs[..dim].to_vec();
            let t1 = median(|| {
                one.copy_from_slice(&rhs[..dim]);
                chol.solve_in_place(&mut one)
            });
            let tfw = median(|| {
                b.copy_from_slice(&rhs);
                chol.forward_solve_many_in_place(&mut b, k);
            });
            line += &format!(
                " {kind:?}: L {} entries, factor {:.3} ms, {k} rhs {:.3} ms (forward only {:.3} ms), 1 rhs {:.1} us;",
                chol.factor_bytes() / 8,
                tf * 1e3,
                ts * 1e3,
                tfw * 1e3,
                t1 * 1e6
            );
        }
        let dense = Mat::<f64>::from_fn(dim, dim, |r, c| h.get(r, c));
        let mut a = dense.clone();
        let mut buf = MemBuffer::new(cholesky_in_place_scratch::<f64>(dim, Par::Seq, Default::default()));
        let tf = median(|| {
            a.copy_from(&dense);
            cholesky_in_place(
                a.as_mut(),
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            )
            .unwrap();
        });
        line += &format!(" dense factor {:.3} ms", tf * 1e3);
        println!("{line}");
    }
}
