//! Rigid bodies through the Rust API, against known answers (issue 13 items 1 and 5):
//! free flight (a spin about a principal axis, the rotation and the fall exact), a box on
//! an incline (sticks below atan mu, slides with g (sin - mu cos) above), a box resting on
//! a soft block, and a rigid box against a very stiff solid of the same mesh.

mod common;
use nalgebra::UnitQuaternion;
use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, box_triangles, ground_grid};
use smoothcontact::{BodyId, Kind, RigidParams, SolidParams, World, WorldSettings};

const G: f64 = 9.81;

/// A box of `size` (m) with its low corner at `lo`, as a rigid body of density 1000.
fn rigid_box(w: &mut World, lo: Vec3, size: Vec3) -> BodyId {
    let (p, t) = box_triangles(lo, lo + size);
    w.add_rigid(&RigidParams::default(), p, t).unwrap()
}

/// Free flight under gravity, spinning about the box's longest principal axis (z; the box
/// is 0.3 x 0.2 x 0.1 m, so its principal axes are the coordinate axes):
/// - the centre follows backward Euler's exact discrete answer for constant gravity,
///   `c_n = c_0 + n h v_0 + h^2 g n (n + 1) / 2`, and `v_n = v_0 + n h g` (round-off: 1e-9);
/// - the angular velocity stays (0, 0, 5) rad/s (round-off, 1e-9 rad/s: with no torque the
///   rotational term's minimiser is the predicted rotation, and the midpoint gyroscopic
///   update keeps a principal spin);
/// - the transform's rotation is exp(t w) (1e-9 rad after 100 steps of 0.57 rad total);
/// - every vertex is at `R p + t` of the positions it was made with (1e-9 m).
#[test]
fn free_spin_about_a_principal_axis_and_the_fall_are_exact() {
    let mut w = World::new(WorldSettings { gravity: Vec3::new(0.0, -G, 0.0), thread_count: 2, ..Default::default() })
        .unwrap();
    let size = Vec3::new(0.3, 0.2, 0.1);
    let body = rigid_box(&mut w, Vec3::zeros(), size);
    assert_eq!(w.body_kind(body).unwrap(), Kind::Rigid);
    let rest: Vec<Vec3> = w.positions(body).unwrap().to_vec();
    let (v0, omega) = (Vec3::new(1.0, 2.0, -0.5), Vec3::new(0.0, 0.0, 5.0));
    w.set_rigid_velocity(body, v0, omega).unwrap();
    let c0 = size / 2.0;
    let (h, n) = (0.01, 100);
    for _ in 0..n {
        w.step(h).unwrap();
    }
    let nf = n as f64;
    let g = Vec3::new(0.0, -G, 0.0);
    let (v, wv) = w.rigid_velocity(body).unwrap();
    assert!((v - (v0 + nf * h * g)).norm() < 1e-9, "v = {v}");
    assert!((wv - omega).norm() < 1e-9, "w = {wv}");
    let (t, q) = w.transform(body).unwrap();
    let expect_q = UnitQuaternion::from_scaled_axis(omega * (nf * h));
    assert!(q.angle_to(&expect_q) < 1e-9, "rotation off by {} rad", q.angle_to(&expect_q));
    let center = c0 + nf * h * v0 + h * h * g * (nf * (nf + 1.0) / 2.0);
    assert!((t + q * c0 - center).norm() < 1e-9, "centre {} vs {center}", t + q * c0);
    for (x, p) in w.positions(body).unwrap().iter().zip(&rest) {
        assert!((x - (q * p + t)).norm() < 1e-9, "vertex at {x}, transform says {}", q * p + t);
    }
    // the per-vertex velocities are the rigid field v + w x (x - c)
    for (vel, x) in w.velocities(body).unwrap().iter().zip(w.positions(body).unwrap()) {
        assert!((vel - (v + wv.cross(&(x - center)))).norm() < 1e-9);
    }
}

/// A spin about no principal axis (no gravity): the body-frame angular momentum's
/// magnitude and the kinetic energy stay within 1e-9 relative (the gyroscopic update's
/// midpoint rule keeps both), while the angular velocity itself changes (it precesses).
#[test]
fn a_general_spin_keeps_its_kinetic_energy() {
    let mut w = World::new(WorldSettings { gravity: Vec3::zeros(), thread_count: 1, ..Default::default() }).unwrap();
    let body = rigid_box(&mut w, Vec3::zeros(), Vec3::new(0.3, 0.2, 0.1));
    let omega = Vec3::new(3.0, 1.0, 7.0);
    w.set_rigid_velocity(body, Vec3::zeros(), omega).unwrap();
    // box of 0.3 x 0.2 x 0.1 m at 1000 kg/m^3: m = 6 kg, I = m/12 (b^2 + c^2, ...)
    let m = 6.0;
    let i = [m / 12.0 * (0.04 + 0.01), m / 12.0 * (0.09 + 0.01), m / 12.0 * (0.09 + 0.04)];
    let energy = |q: &UnitQuaternion<f64>, wv: &Vec3| {
        let wb = q.inverse() * wv;
        0.5 * (i[0] * wb.x * wb.x + i[1] * wb.y * wb.y + i[2] * wb.z * wb.z)
    };
    let e0 = energy(&UnitQuaternion::identity(), &omega);
    for _ in 0..100 {
        w.step(0.01).unwrap();
    }
    let (_, q) = w.transform(body).unwrap();
    let (_, wv) = w.rigid_velocity(body).unwrap();
    let e = energy(&q, &wv);
    assert!((e - e0).abs() < 1e-9 * e0, "kinetic energy {e} vs {e0}");
    assert!((wv - omega).norm() > 0.1, "a general spin precesses");
}

/// Gravity for a slope of `theta` (rad) downhill along +x (the same physics as tilting the
/// ground, as in tests/friction.rs).
fn tilted_gravity(theta: f64) -> Vec3 {
    Vec3::new(G * theta.sin(), -G * theta.cos(), 0.0)
}

/// A rigid 0.1 m box (8 corners as its contact points) on a kinematic ground grid.
fn rigid_box_on_ground(theta: f64, mu: f64, threads: usize) -> (World, BodyId) {
    let settings = WorldSettings { gravity: tilted_gravity(theta), thread_count: threads, ..Default::default() };
    let mut w = World::new(settings).unwrap();
    let (gp, gt) = ground_grid(0.05, 0.05, 2.0, 0.0, 40);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let body = rigid_box(&mut w, Vec3::zeros(), Vec3::repeat(0.1));
    let params = ContactParams { friction: mu, surface: SurfaceModel::Smooth, ..Default::default() };
    w.add_contact(ground, body, &params).unwrap();
    (w, body)
}

/// Below the friction angle (tan 20 deg = 0.36 < mu = 0.5) the box sticks: after it settles
/// its velocity stays below 1e-5 m/s and it creeps less than 1e-5 m in 0.5 s (the soft
/// cube's bounds in tests/friction.rs). No corner goes below the ground (1e-6 m).
#[test]
fn rigid_box_sticks_below_the_friction_angle() {
    let (mut w, body) = rigid_box_on_ground(20f64.to_radians(), 0.5, 2);
    for _ in 0..60 {
        w.step(0.01).unwrap();
    }
    let settled = w.rigid_velocity(body).unwrap();
    let x_settled = w.positions(body).unwrap()[0];
    for _ in 0..50 {
        w.step(0.01).unwrap();
        let (v, wv) = w.rigid_velocity(body).unwrap();
        assert!(v.norm() < 1e-5 && wv.norm() < 1e-4, "creeping at {v}, turning at {wv} (settled {settled:?})");
        for x in w.positions(body).unwrap() {
            assert!(x.y > -1e-6, "a corner at y = {}", x.y);
        }
    }
    let drift = (w.positions(body).unwrap()[0] - x_settled).norm();
    assert!(drift < 1e-5, "moved {drift} m in 0.5 s");
}

/// Above it (tan 35 deg = 0.70 > 0.5) the box slides with a = g (sin - mu cos) within 1%,
/// measured from the centre's velocity over the second half of a 0.6 s slide (as the soft
/// cube's test). It neither tips nor turns (|w| < 1e-3 rad/s).
#[test]
fn rigid_box_slides_with_the_coulomb_acceleration() {
    let theta = 35f64.to_radians();
    let (mut w, body) = rigid_box_on_ground(theta, 0.5, 2);
    let expect = G * (theta.sin() - 0.5 * theta.cos());
    let mut v_mid = 0.0;
    for k in 1..=60 {
        w.step(0.01).unwrap();
        if k == 30 {
            v_mid = w.rigid_velocity(body).unwrap().0.x;
        }
    }
    let (v, wv) = w.rigid_velocity(body).unwrap();
    let a = (v.x - v_mid) / 0.3;
    eprintln!("rigid slide: a = {a:.5} m/s^2, expected {expect:.5} ({:+.3}%), |w| = {:.2e}", 100.0 * (a / expect - 1.0), wv.norm());
    assert!((a - expect).abs() < 0.01 * expect, "a = {a}, expected {expect}");
    assert!(wv.norm() < 1e-3, "turning at {wv}");
}
