//! Mesh resolution on a curved surface (the paper's Fig. 6 claim).

use std::time::Instant;

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, icosphere};
use smoothcontact::{SolidParams, World, WorldSettings};

use crate::plot::{logx, Series};
use crate::{mean_position, mean_velocity, surface_name, tilted_gravity, Ctx, THREADS};

// 6. Mesh resolution on a curved surface

pub fn chart_resolution(ctx: &mut Ctx) {
    println!("[6] mesh resolution: a block sliding over a large kinematic icosphere");
    // Sphere of radius 1 m with its top at y = 0; block (edge 0.1 m) 1 mm above the top,
    // gravity tilted 20 deg toward +x, mu 0.2; 0.6 s at dt 0.01.
    let big_r = 1.0;
    let center = Vec3::new(0.0, -big_r, 0.0);
    let theta = 20f64.to_radians();
    let mu = 0.2;
    let dt = 0.01;
    let n = 60;
    let subdivs: &[usize] = if ctx.quick { &[2, 3, 4] } else { &[2, 3, 4, 5] };
    let mut rows = vec![];
    let mut pos_series = vec![];
    let mut vel_series = vec![];
    for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
        let mut pp = vec![];
        let mut vv = vec![];
        let mut labels = vec![];
        for &s in subdivs {
            let mut w = World::new(WorldSettings {
                gravity: tilted_gravity(theta, 0.0),
                thread_count: THREADS,
                ..Default::default()
            })
            .unwrap();
            let (sp, st) = icosphere(center, big_r, s);
            let tris = st.len();
            let dome = w.add_kinematic_mesh(sp, st).unwrap();
            let (p, t) = box_tets(Vec3::new(-0.05, 0.001, -0.05), Vec3::new(0.05, 0.101, 0.05), [3, 3, 3]);
            let block = w.add_solid(&SolidParams::default(), p, t).unwrap();
            w.add_contact(dome, block, &ContactParams { friction: mu, surface, ..Default::default() }).unwrap();
            let mut wall = 0.0;
            let mut failed = false;
            for _ in 0..n {
                let t0 = Instant::now();
                let r = w.step(dt);
                wall += t0.elapsed().as_secs_f64();
                if r.is_err() {
                    failed = true;
                    break;
                }
            }
            let x = mean_position(&w, block);
            let v = mean_velocity(&w, block);
            // arc angle of the centre of mass about the sphere centre, from the top
            let rel = x - center;
            let angle = rel.x.atan2(rel.y);
            let cost = wall / (n as f64 * dt);
            rows.push(format!(
                "{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                surface_name(surface),
                s,
                tris,
                x.x,
                x.y,
                x.z,
                angle.to_degrees(),
                v.norm(),
                v.x,
                cost,
                failed
            ));
            ctx.note(format!(
                "{:9} {tris:6} tris: x = {:.4} m, arc angle {:.3} deg, |v| = {:.4} m/s, cost {cost:.3} s/s{}",
                surface_name(surface),
                x.x,
                angle.to_degrees(),
                v.norm(),
                if failed { " (FAILED)" } else { "" }
            ));
            pp.push((tris as f64, x.x));
            vv.push((tris as f64, v.norm()));
            labels.push(format!("{tris}"));
        }
        pos_series.push(Series::new(surface_name(surface), pp, labels.clone()));
        vel_series.push(Series::new(surface_name(surface), vv, labels));
    }
    ctx.write_csv(
        "resolution.csv",
        "surface,subdivisions,triangles,com_x,com_y,com_z,arc_angle_deg,speed,vx,wall_per_sim_second,failed",
        &rows,
    );
    logx(
        &ctx.out.join("resolution_position.svg"),
        "Block over an icosphere (R 1 m), 0.6 s: final position vs tessellation",
        "triangles in the sphere",
        "final centre-of-mass x (m)",
        &pos_series,
    );
    logx(
        &ctx.out.join("resolution_velocity.svg"),
        "Block over an icosphere (R 1 m), 0.6 s: final speed vs tessellation",
        "triangles in the sphere",
        "final centre-of-mass speed (m/s)",
        &vel_series,
    );
}
