use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{ball_tets, ground_grid};
use smoothcontact::{SolidParams, World, WorldSettings};
#[test]
fn probe() {
    let (r, e, nu, rho, g) = (0.05f64, 1e5f64, 0.4f64, 1000.0f64, 9.81f64);
    for n in [6usize, 8, 10] {
    let mut w = World::new(WorldSettings { thread_count: 2, ..Default::default() }).unwrap();
    let (gp, gt) = ground_grid(0.0, 0.0, 0.1, 0.0, 20);
    let ground = w.add_kinematic_mesh(gp, gt).unwrap();
    let (p, t, c) = ball_tets(Vec3::new(0.0, r, 0.0), r, n);
    let ball = w.add_solid(&SolidParams { youngs_modulus: e, poisson_ratio: nu, density: rho, damping: 0.02, ..Default::default() }, p, t).unwrap();
    w.add_contact(ground, ball, &ContactParams { surface: SurfaceModel::Smooth, ..Default::default() }).unwrap();
    let t0 = std::time::Instant::now();
    let dt = 0.05;
    for k in 0..30 { w.step(dt).unwrap(); if k % 5 == 4 { eprintln!("step {k}: it {} sub {}", w.step_stats().newton_iterations, w.step_stats().substeps); } }
    let m: f64 = w.masses(ball).unwrap().iter().sum();
    let f = m * g;
    let estar = e / (1.0 - nu * nu);
    let delta_h = (3.0 * f / (4.0 * estar * r.sqrt())).powf(2.0 / 3.0);
    let a_h = (3.0 * f * r / (4.0 * estar)).powf(1.0 / 3.0);
    let x = w.positions(ball).unwrap();
    let delta = r - x[c as usize].y;
    let imp = w.contact_impulses(ball).unwrap();
    let tot: f64 = imp.iter().map(|i| i.y).sum();
    let cx: Vec3 = x[c as usize];
    let m2: f64 = imp.iter().zip(x).map(|(i, p)| i.y * ((p.x - cx.x).powi(2) + (p.z - cx.z).powi(2))).sum::<f64>() / tot;
    let a = (2.5 * m2).sqrt();
    eprintln!("n {n}: tets {} F {:.4} imp/dt {:.4}; delta {:.4e} hertz {:.4e} ({:+.1}%); a {:.4e} hertz {:.4e} ({:+.1}%) it {} {:.1}s", w.body_slots().iter().flatten().map(|b| match &b.kind { smoothcontact::body::BodyKind::Solid(s) => s.mesh.tets.len(), _ => 0}).sum::<usize>(), f, tot/dt, delta, delta_h, 100.0*(delta/delta_h-1.0), a, a_h, 100.0*(a/a_h-1.0), w.step_stats().newton_iterations, t0.elapsed().as_secs_f64());
    }
}
