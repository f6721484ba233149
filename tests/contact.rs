//! Frictionless contact through the Rust API, against known answers.

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{BodyId, SolidParams, World, WorldSettings};

const G: f64 = 9.81;

fn scene(surface: SurfaceModel, height: f64, n: usize) -> (World, BodyId, BodyId) {
    let mut w = World::new(WorldSettings { thread_count: 2, ..Default::default() }).unwrap();
    let (gp, gt) = ground_grid(0.05, 0.05, 0.3, 0.0, 12);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let (p, t) = box_tets(Vec3::new(0.0, height, 0.0), Vec3::new(0.1, height + 0.1, 0.1), [n, n, n]);
    let block = w.add_solid(&SolidParams::default(), p, t).unwrap();
    w.add_contact(ground, block, &ContactParams { surface, ..Default::default() }).unwrap();
    (w, ground, block)
}

fn tol_len(w: &World, block: BodyId) -> f64 {
    let p = w.positions(block).unwrap();
    let (lo, hi) = smoothcontact::math::bounding_box(p.iter()).unwrap();
    w.settings().tolerance * (hi - lo).norm()
}

/// A block resting on a kinematic ground: every step the contact impulses on the block sum
/// to its weight times dt (1%), the ground receives the opposite, and no point
/// penetrates beyond the tolerance.
#[test]
fn resting_block_impulses_balance_its_weight() {
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let (mut w, ground, block) = scene(surface, 0.0, 3);
        let mass: f64 = w.masses(block).unwrap().iter().sum();
        let dt = 0.01;
        for step in 0..60 {
            w.step(dt).unwrap();
            let st = w.step_stats();
            assert!(st.max_penetration <= tol_len(&w, block) * 1.0001, "{surface:?} step {step}: penetration {}", st.max_penetration);
            if step >= 40 {
                let on_block: Vec3 = w.contact_impulses(block).unwrap().iter().sum();
                let on_ground: Vec3 = w.contact_impulses(ground).unwrap().iter().sum();
                let weight_dt = mass * G * dt;
                assert!((on_block.y - weight_dt).abs() < 0.01 * weight_dt, "{surface:?} step {step}: {} vs {weight_dt}", on_block.y);
                assert!((on_block + on_ground).norm() < 1e-9 * weight_dt, "{surface:?}: not equal and opposite");
                assert!(st.active_contacts > 0);
            }
        }
        // at rest on the plane: the bottom stays at y = 0 to the tolerance
        let min_y = w.positions(block).unwrap().iter().fold(f64::INFINITY, |m, p| m.min(p.y));
        assert!(min_y > -tol_len(&w, block) * 1.0001 && min_y < 1e-4, "{surface:?}: bottom at {min_y}");
    }
}

/// A block dropped from a height lands and never penetrates beyond the tolerance.
#[test]
fn dropped_block_never_penetrates() {
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let (mut w, _, block) = scene(surface, 0.2, 2);
        let mut landed = false;
        for _ in 0..60 {
            w.step(1.0 / 60.0).unwrap();
            let st = w.step_stats();
            assert!(st.max_penetration <= tol_len(&w, block) * 1.0001, "{surface:?}: penetration {}", st.max_penetration);
            landed |= st.active_contacts > 0;
        }
        assert!(landed, "{surface:?}: never touched the ground");
        let min_y = w.positions(block).unwrap().iter().fold(f64::INFINITY, |m, p| m.min(p.y));
        assert!(min_y > -tol_len(&w, block) * 1.0001 && min_y < 2e-3, "{surface:?}: bottom at {min_y}");
    }
}
