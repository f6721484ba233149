//! Contact and friction costs (criterion, `cargo bench --bench contact`):
//! - a resting ~10k-tet block: one step with contact on a kinematic ground, against the
//!   same block held by its animated bottom vertices without contact;
//! - the friction stage's share of a step with about 100, 1k and 10k active contacts
//!   (flat slabs resting on a rough ground, below the friction angle); printed, with the
//!   medians of the steps.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{BodyId, SolidParams, World, WorldSettings};

fn world() -> World {
    World::new(WorldSettings { thread_count: 2, ..Default::default() }).unwrap()
}

fn block(w: &mut World, cells: [usize; 3], size: Vec3) -> (BodyId, Vec<Vec3>) {
    let (p, t) = box_tets(Vec3::zeros(), size, cells);
    (w.add_solid(&SolidParams::default(), p.clone(), t).unwrap(), p)
}

fn on_ground(w: &mut World, body: BodyId, half: f64, mu: f64) {
    let (gp, gt) = ground_grid(0.0, 0.0, half, 0.0, 16);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    w.add_contact(ground, body, &ContactParams { friction: mu, ..Default::default() }).unwrap();
}

fn bench_contact(c: &mut Criterion) {
    let mut group = c.benchmark_group("contact");
    group.sample_size(10);
    // resting 10k-tet block (12^3 cells x 6 = 10368 tets), with and without contact
    let size = Vec3::new(0.1, 0.1, 0.1);
    let mut with = world();
    let (b, _) = block(&mut with, [12, 12, 12], size);
    on_ground(&mut with, b, 1.0, 0.0);
    for _ in 0..20 {
        with.step(0.01).unwrap();
    }
    group
        .bench_function(BenchmarkId::new("resting_block_step", "contact"), |bch| bch.iter(|| with.step(0.01).unwrap()));
    eprintln!(
        "  with contact: {} Newton iterations, {} active contacts",
        with.step_stats().newton_iterations,
        with.step_stats().active_contacts
    );
    let mut without = world();
    let (b, p) = block(&mut without, [12, 12, 12], size);
    let bottom: Vec<u32> = (0..p.len() as u32).filter(|&i| p[i as usize].y == 0.0).collect();
    without.set_animated_vertices(b, &bottom).unwrap();
    for _ in 0..20 {
        without.step(0.01).unwrap();
    }
    group.bench_function(BenchmarkId::new("resting_block_step", "animated_bottom"), |bch| {
        bch.iter(|| without.step(0.01).unwrap())
    });
    eprintln!("  held, no contact: {} Newton iterations", without.step_stats().newton_iterations);

    // friction share at ~100, ~1k, ~10k contacts: slabs of n x n x 1 cells on a 20 degree slope
    let theta = 20f64.to_radians();
    for n in [10usize, 32, 100] {
        let mut w = World::new(WorldSettings {
            thread_count: 2,
            gravity: Vec3::new(9.81 * theta.sin(), -9.81 * theta.cos(), 0.0),
            ..Default::default()
        })
        .unwrap();
        let side = 0.01 * n as f64;
        let (b, _) = block(&mut w, [n, 1, n], Vec3::new(side, 0.01, side));
        on_ground(&mut w, b, side, 0.5);
        for _ in 0..5 {
            w.step(0.01).unwrap();
        }
        let mut total = 0.0;
        let mut friction = 0.0;
        group.bench_function(BenchmarkId::new("rough_slab_step", n * n), |bch| {
            bch.iter(|| {
                w.step(0.01).unwrap();
                total += w.step_stats().seconds;
                friction += w.step_stats().friction_seconds;
            })
        });
        eprintln!(
            "  slab {n}x{n}: {} active contacts; friction stage {:.1}% of the step time",
            w.step_stats().active_contacts,
            100.0 * friction / total
        );
    }
    group.finish();
}

criterion_group!(benches, bench_contact);
criterion_main!(benches);
