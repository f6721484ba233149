//! Elastic solids stepped through the Rust API, against known answers.

use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::box_tets;
use smoothcontact::{SolidParams, World, WorldSettings};

fn world(gravity: Vec3) -> World {
    World::new(WorldSettings { gravity, thread_count: 2, ..Default::default() }).unwrap()
}

fn cube(w: &mut World, n: usize, params: SolidParams) -> smoothcontact::BodyId {
    let (p, t) = box_tets(Vec3::zeros(), Vec3::new(0.1, 0.1, 0.1), [n, n, n]);
    w.add_solid(&params, p, t).unwrap()
}

/// An undeformed solid in free fall follows the discrete backward Euler solution
/// v_{k+1} = v_k + h g, x_{k+1} = x_k + h v_{k+1} exactly (no elastic force arises).
#[test]
fn free_fall_is_the_discrete_backward_euler_solution() {
    let g = Vec3::new(0.0, -9.81, 0.0);
    let mut w = world(g);
    let id = cube(&mut w, 2, SolidParams::default());
    let x0 = w.positions(id).unwrap().to_vec();
    let v0 = Vec3::new(0.5, 1.0, -0.25);
    w.set_velocities(id, &vec![v0; x0.len()]).unwrap();
    let h = 0.01;
    let steps = 20;
    for _ in 0..steps {
        w.step(h).unwrap();
    }
    let k = steps as f64;
    // x_k = x_0 + k h v0 + h^2 g k (k + 1) / 2
    let expect_dx = k * h * v0 + h * h * g * k * (k + 1.0) / 2.0;
    for (p, q) in w.positions(id).unwrap().iter().zip(&x0) {
        assert!((p - (q + expect_dx)).norm() < 1e-9, "{} vs {}", p, q + expect_dx);
    }
    for v in w.velocities(id).unwrap() {
        assert!((v - (v0 + k * h * g)).norm() < 1e-7);
    }
}
