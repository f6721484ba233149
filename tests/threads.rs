//! Where a world's work runs (docs/API.md "Threads"): `thread_count = 1` is the calling thread
//! only; more threads are the world's own pool; the results are bitwise the same for every
//! thread count, contact and friction included.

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
/// steps for 1, 2 and 3 threads.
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
        (w.positions(block).unwrap().to_vec(), w.contact_impulses(block).unwrap().to_vec())
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        assert!(one.0 == other.0, "positions differ between 1 and {threads} threads");
        assert!(one.1 == other.1, "contact impulses differ between 1 and {threads} threads");
    }
}
