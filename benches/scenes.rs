//! Whole scenes on one thread (issue 12, item 5): wall time per simulated second and
//! Newton iterations per step.
//!
//! - `pinned_bar_dt5`: a 0.1 x 1.0 x 0.1 m bar (2 x 20 x 2 Kuhn cells, 480 tets; E 1e6,
//!   nu 0.4, rho 1000) pinned at its top, one 5 s step from rest (nearly a static solve).
//! - `slide_384`: a 0.1 m soft cube (4 x 4 x 4 Kuhn cells, 384 tets; E 1e5, nu 0.4,
//!   rho 1000) launched at 1 m/s along a flat kinematic plane, mu 0.5, dt 0.01, for 1 s
//!   (it slides for v / (mu g) = 0.2 s, then rests).
//!
//! Factorisations per step are not printed: the step stats do not count them (each
//! Newton iteration factorises once, twice when the exact Hessian is indefinite).
//!
//! `cargo bench --bench scenes`

use std::time::Instant;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{SolidParams, World, WorldSettings};

/// A scene: a fresh world and the step length and count that simulate it (s).
struct Scene {
    world: World,
    dt: f64,
    steps: usize,
}

fn pinned_bar() -> Scene {
    let mut w =
        World::new(WorldSettings { gravity: Vec3::new(0.0, -9.81, 0.0), thread_count: 1, ..Default::default() })
            .unwrap();
    let (p, t) = box_tets(Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.1, 0.0, 0.1), [2, 20, 2]);
    let params = SolidParams { youngs_modulus: 1e6, poisson_ratio: 0.4, density: 1000.0, ..Default::default() };
    let id = w.add_solid(&params, p.clone(), t).unwrap();
    let top: Vec<u32> = (0..p.len() as u32).filter(|&i| p[i as usize].y.abs() < 1e-12).collect();
    w.set_animated_vertices(id, &top).unwrap();
    Scene { world: w, dt: 5.0, steps: 1 }
}

fn slide() -> Scene {
    let mut w =
        World::new(WorldSettings { gravity: Vec3::new(0.0, -9.81, 0.0), thread_count: 1, ..Default::default() })
            .unwrap();
    let (gp, gt) = ground_grid(0.3, 0.05, 1.0, 0.0, 20);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [4, 4, 4]);
    let params = SolidParams { youngs_modulus: 1e5, poisson_ratio: 0.4, density: 1000.0, ..Default::default() };
    let cube = w.add_solid(&params, p, t).unwrap();
    w.add_contact(ground, cube, &ContactParams { friction: 0.5, ..Default::default() }).unwrap();
    let n = w.vertex_count(cube).unwrap();
    w.set_velocities(cube, &vec![Vec3::new(1.0, 0.0, 0.0); n]).unwrap();
    Scene { world: w, dt: 0.01, steps: 100 }
}

/// Runs the scene once; returns wall seconds and the Newton iterations of every step.
fn run(mut s: Scene) -> (f64, Vec<u32>) {
    let t0 = Instant::now();
    let mut its = Vec::with_capacity(s.steps);
    for _ in 0..s.steps {
        s.world.step(s.dt).unwrap();
        its.push(s.world.step_stats().newton_iterations);
    }
    (t0.elapsed().as_secs_f64(), its)
}

fn bench_scenes(c: &mut Criterion) {
    let mut group = c.benchmark_group("scenes");
    group.sample_size(10);
    for (name, make) in [("pinned_bar_dt5", pinned_bar as fn() -> Scene), ("slide_384", slide)] {
        let probe = make();
        let simulated = probe.dt * probe.steps as f64;
        let (seconds, its) = run(probe);
        let total: u32 = its.iter().sum();
        eprintln!(
            "{name}: {:.4} wall s per simulated s (one run), {:.2} Newton iterations per step (max {}) over {} steps",
            seconds / simulated,
            total as f64 / its.len() as f64,
            its.iter().max().unwrap(),
            its.len()
        );
        group.bench_function(name, |b| b.iter_batched(make, run, BatchSize::PerIteration));
        eprintln!("  (criterion's time is per run of {simulated} simulated s)");
    }
    group.finish();
}

// no plots: criterion's plotting backend panics where no font is installed
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench_scenes
}
criterion_main!(benches);
