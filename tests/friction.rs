//! Coulomb friction through the Rust API, against known answers: a soft block (edge 0.1 m,
//! E = 1e5 Pa, nu = 0.4, rho = 1000) on a kinematic plane, g = 9.81. The slope is made by
//! tilting gravity (the same physics as tilting the plane, and exact for every azimuth).

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::{BodyId, SolidParams, World, WorldSettings};

const G: f64 = 9.81;

/// Gravity for a slope of `theta` (rad) whose downhill direction has azimuth `phi` in the
/// ground plane (x-z).
fn tilted_gravity(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(G * theta.sin() * phi.cos(), -G * theta.cos(), G * theta.sin() * phi.sin())
}

fn block_on_plane(settings: WorldSettings, mu: f64, surface: SurfaceModel, density: f64) -> (World, BodyId, BodyId) {
    let mut w = World::new(settings).unwrap();
    let (gp, gt) = ground_grid(0.05, 0.05, 2.0, 0.0, 40);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [3, 3, 3]);
    let block = w.add_solid(&SolidParams { density, ..Default::default() }, p, t).unwrap();
    w.add_contact(ground, block, &ContactParams { friction: mu, surface, ..Default::default() }).unwrap();
    (w, ground, block)
}

fn mean_velocity(w: &World, id: BodyId) -> Vec3 {
    let m = w.masses(id).unwrap();
    let total: f64 = m.iter().sum();
    w.velocities(id).unwrap().iter().zip(m).map(|(v, m)| v * *m).sum::<Vec3>() / total
}

/// Below the threshold (tan 20 deg = 0.36 < mu = 0.5) the block sticks: after it settles
/// its mean velocity stays below 1e-5 m/s, i.e. it creeps less than 10 um per second.
#[test]
fn block_sticks_below_the_friction_angle() {
    let settings = WorldSettings { gravity: tilted_gravity(20f64.to_radians(), 0.0), thread_count: 2, ..Default::default() };
    let (mut w, _, block) = block_on_plane(settings, 0.5, SurfaceModel::Smooth, 1000.0);
    let dt = 0.01;
    for _ in 0..60 {
        w.step(dt).unwrap();
    }
    let x_settled = w.positions(block).unwrap()[0];
    for _ in 0..50 {
        w.step(dt).unwrap();
        let v = mean_velocity(&w, block);
        assert!(v.norm() < 1e-5, "creeping at {:?}", v);
    }
    let drift = (w.positions(block).unwrap()[0] - x_settled).norm();
    assert!(drift < 1e-5, "moved {drift} m in 0.5 s");
}

/// Above the threshold (tan 35 deg = 0.70 > 0.5) it slides with a = g (sin - mu cos)
/// (2%), measured from the mean velocity over the second half of a 0.6 s slide.
#[test]
fn block_slides_with_the_coulomb_acceleration() {
    let theta = 35f64.to_radians();
    let settings = WorldSettings { gravity: tilted_gravity(theta, 0.0), thread_count: 2, ..Default::default() };
    let (mut w, _, block) = block_on_plane(settings, 0.5, SurfaceModel::Smooth, 1000.0);
    let dt = 0.01;
    let expect = G * (theta.sin() - 0.5 * theta.cos());
    let mut v_mid = 0.0;
    for k in 1..=60 {
        w.step(dt).unwrap();
        if k == 30 {
            v_mid = mean_velocity(&w, block).x;
        }
    }
    let a = (mean_velocity(&w, block).x - v_mid) / (30.0 * dt);
    assert!((a - expect).abs() < 0.02 * expect, "a = {a}, expected {expect}");
}
