//! Where a world's work runs (docs/API.md "Threads"): `thread_count = 1` steps on the calling
//! thread (its supernodal kernels, then whole steps, on one thread of its own); more threads
//! are the world's own pool; the results are bitwise the same for every thread count,
//! contact and friction included.

use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{SolidParams, World, WorldSettings};

#[test]
fn one_thread_is_the_calling_thread() {
    let w = World::new(WorldSettings { thread_count: 1, ..Default::default() }).unwrap();
    let me = std::thread::current().id();
    assert_eq!(w.install(|| std::thread::current().id()), me);
    assert_eq!(w.thread_count(), 1);
    let w2 = World::new(WorldSettings { thread_count: 2, ..Default::default() }).unwrap();
    assert_ne!(w2.install(|| std::thread::current().id()), me, "two threads run on the world's pool");
    assert_eq!(w2.thread_count(), 2);
}

/// A soft block sliding on a rough slope (contact, friction, damping): positions after 15
/// steps for 1, 2 and 3 threads. Its 192 unknowns get a supernodal factor, so the 1-thread
/// world runs its steps after the first on its kernel thread.
#[test]
fn contact_and_friction_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let theta = 30f64.to_radians();
        let mut w = World::new(WorldSettings {
            gravity: Vec3::new(9.81 * theta.sin(), -9.81 * theta.cos(), 0.0),
            thread_count: threads,
            ..Default::default()
        })
        .unwrap();
        let (gp, gt) = ground_grid(0.05, 0.05, 1.0, 0.0, 20);
        let ground = w.add_kinematic_mesh(gp, gt).unwrap();
        let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [3, 3, 3]);
        let block = w.add_solid(&SolidParams { damping: 0.01, ..Default::default() }, p, t).unwrap();
        w.add_contact(ground, block, &ContactParams { friction: 0.5, ..Default::default() }).unwrap();
        for _ in 0..15 {
            w.step(0.01).unwrap();
        }
        assert!(w.step_stats().active_contacts > 0, "the block must be in contact");
        if threads == 1 {
            assert!(w.dense_kernels().own_thread_started(), "the 1-thread world's kernel thread did not start");
        }
        (w.positions(block).unwrap().to_vec(), w.contact_impulses(block).unwrap().to_vec())
    };
    same_for_2_and_3_threads(run);
}

/// A rigid box (a 4^3-cell mesh's boundary, 125 contact points) dropped spinning onto a
/// soft block, contact both ways with friction: the rigid motion, every vertex and the
/// impulses after 15 steps are bitwise the same for 1, 2 and 3 threads.
#[test]
fn rigid_contact_does_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let mut w = World::new(WorldSettings { thread_count: threads, ..Default::default() }).unwrap();
        let (sp, st) = box_tets(Vec3::zeros(), Vec3::new(0.3, 0.1, 0.3), [6, 2, 6]);
        let bottom: Vec<u32> = (0..sp.len() as u32).filter(|&i| sp[i as usize].y == 0.0).collect();
        let soft = w.add_solid(&SolidParams { damping: 0.01, ..Default::default() }, sp, st).unwrap();
        w.set_animated_vertices(soft, &bottom).unwrap();
        let (p, t) = box_tets(Vec3::new(0.1, 0.102, 0.1), Vec3::new(0.2, 0.202, 0.2), [4, 4, 4]);
        let mut scratch = World::new(WorldSettings::default()).unwrap();
        let s = scratch.add_solid(&SolidParams::default(), p.clone(), t).unwrap();
        let boundary = scratch.surface_triangles(s).unwrap().to_vec();
        let rigid = w.add_rigid(&smoothcontact::RigidParams::default(), p, boundary).unwrap();
        w.set_rigid_velocity(rigid, Vec3::new(0.1, -0.2, 0.0), Vec3::new(0.5, 2.0, -0.3)).unwrap();
        let params = ContactParams { friction: 0.5, ..Default::default() };
        w.add_contact(soft, rigid, &params).unwrap();
        w.add_contact(rigid, soft, &params).unwrap();
        for _ in 0..15 {
            w.step(0.01).unwrap();
        }
        assert!(w.step_stats().active_contacts > 0, "the box must be in contact");
        let (t, q) = w.transform(rigid).unwrap();
        let (v, om) = w.rigid_velocity(rigid).unwrap();
        (
            [t, q.into_inner().coords.xyz(), v, om],
            w.positions(soft).unwrap().to_vec(),
            w.contact_impulses(rigid).unwrap().to_vec(),
        )
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        assert!(one.0 == other.0, "rigid motion differs between 1 and {threads} threads");
        assert!(one.1 == other.1, "soft block positions differ between 1 and {threads} threads");
        assert!(one.2 == other.2, "rigid contact impulses differ between 1 and {threads} threads");
    }
}

/// A soft cube of 12^3 cells (6591 unknowns: a factor big enough for the tiled parallel
/// factorisation, src/solver/tiled.rs) dropped 1 mm onto a rough plane: positions and
/// impulses after 6 steps are bitwise the same for 1, 2 and 3 threads.
#[test]
fn a_large_scene_factorised_in_parallel_does_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let mut w = World::new(WorldSettings { thread_count: threads, ..Default::default() }).unwrap();
        let (gp, gt) = ground_grid(0.05, 0.05, 1.0, 0.0, 20);
        let ground = w.add_kinematic_mesh(gp, gt).unwrap();
        let (p, t) = box_tets(Vec3::new(0.0, 0.001, 0.0), Vec3::new(0.1, 0.101, 0.1), [12, 12, 12]);
        let block = w.add_solid(&SolidParams { damping: 0.01, ..Default::default() }, p, t).unwrap();
        w.add_contact(ground, block, &ContactParams { friction: 0.5, ..Default::default() }).unwrap();
        for _ in 0..6 {
            w.step(0.01).unwrap();
        }
        assert!(w.step_stats().active_contacts > 0, "the cube must be in contact");
        let counts = w.solver_counts();
        assert!(
            counts.tiled_factorizations > 0 && counts.tiled_factorizations == counts.factorizations,
            "{threads} threads: {counts:?} (the scene must take the tiled factorisation)"
        );
        (w.positions(block).unwrap().to_vec(), w.contact_impulses(block).unwrap().to_vec())
    };
    same_for_2_and_3_threads(run);
}

/// Runs `run` with 1, 2 and 3 threads; its (positions, impulses) must be bitwise the same.
fn same_for_2_and_3_threads(run: impl Fn(usize) -> (Vec<Vec3>, Vec<Vec3>)) {
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        assert!(one.0 == other.0, "positions differ between 1 and {threads} threads");
        assert!(one.1 == other.1, "contact impulses differ between 1 and {threads} threads");
    }
}
