//! Mesh resolution on curved surfaces (the paper's Fig. 6 claim), on meshes as DCC tools
//! export them: a soft block (edge 0.1 m, 3x3x3 cells) released 1 mm above the top of a
//! kinematic closed surface, gravity tilted 20 deg toward +x, mu 0.2, slides over it for
//! 0.6 s at dt 0.01. Two surfaces, each at several tessellations: a UV sphere of radius 1 m
//! (pole fans, the north pole on top) and a closed cylinder of radius 0.5 m and length
//! 0.6 m across the slide (axis z, each side facet two triangles the whole length, the caps
//! triangle fans; a facet on top: the block tips over facet edges, where a polygonal
//! surface's normal jumps). The converged answer is each model's run on the finest
//! tessellation (UV sphere 128 x 256, cylinder 1024 facets); the error is the distance of
//! the final centre of mass from it, also relative to the distance that run slid.

use std::time::Instant;

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, fan_cylinder, uv_sphere};
use smoothcontact::{SolidParams, World, WorldSettings};

use crate::plot::{loglog, logx, Series};
use crate::{mean_position, mean_velocity, surface_name, tilted_gravity, Ctx, THREADS};

/// The closed fan-capped cylinder (axis z, radius `r`, length `length`, `facets` facets)
/// with a facet on top, its top at y = 0.
fn cylinder(r: f64, length: f64, facets: usize) -> TriangleMesh {
    let half = std::f64::consts::PI / facets as f64;
    fan_cylinder(Vec3::new(0.0, -r * half.cos(), 0.0), r, length, facets, std::f64::consts::FRAC_PI_2 - half)
}

struct Run {
    x: Vec3,
    speed: f64,
    cost: f64,
    failed: bool,
}

fn slide_over(mesh: (Vec<Vec3>, Vec<[u32; 3]>), surface: SurfaceModel) -> Run {
    let (dt, steps) = (0.01, 60);
    let mut w = World::new(WorldSettings {
        gravity: tilted_gravity(20f64.to_radians(), 0.0),
        thread_count: THREADS,
        ..Default::default()
    })
    .unwrap();
    let under = w.add_kinematic_mesh(mesh.0, mesh.1).unwrap();
    let (p, t) = box_tets(Vec3::new(-0.05, 0.001, -0.05), Vec3::new(0.05, 0.101, 0.05), [3, 3, 3]);
    let block = w.add_solid(&SolidParams::default(), p, t).unwrap();
    w.add_contact(under, block, &ContactParams { friction: 0.2, surface, ..Default::default() }).unwrap();
    let mut wall = 0.0;
    let mut failed = false;
    for _ in 0..steps {
        let t0 = Instant::now();
        let r = w.step(dt);
        wall += t0.elapsed().as_secs_f64();
        if r.is_err() {
            failed = true;
            break;
        }
    }
    Run {
        x: mean_position(&w, block),
        speed: mean_velocity(&w, block).norm(),
        cost: wall / (steps as f64 * dt),
        failed,
    }
}

/// A triangle mesh: positions (m) and triangles.
type TriangleMesh = (Vec<Vec3>, Vec<[u32; 3]>);

/// A curved surface at increasing resolutions: (name, element noun, resolutions as
/// (label, element count, mesh builder argument), the reference's argument).
struct Scene {
    name: &'static str,
    unit: &'static str,
    levels: Vec<usize>,
    reference: usize,
    build: fn(usize) -> TriangleMesh,
    /// Elements (triangles or segments) at a level.
    elements: fn(usize) -> usize,
}

pub fn chart_resolution(ctx: &mut Ctx) {
    println!("[6] mesh resolution: a block sliding over a UV sphere and a fan-capped cylinder");
    let scenes = [
        Scene {
            name: "uv sphere",
            unit: "triangles",
            levels: if ctx.quick { vec![8, 16, 32] } else { vec![8, 16, 32, 64] },
            reference: if ctx.quick { 64 } else { 128 },
            build: |n| uv_sphere(Vec3::new(0.0, -1.0, 0.0), 1.0, n, 2 * n),
            elements: |n| 4 * n * (n - 1),
        },
        Scene {
            name: "cylinder",
            unit: "facets",
            levels: if ctx.quick { vec![16, 64, 256] } else { vec![16, 32, 64, 128, 256] },
            reference: if ctx.quick { 512 } else { 1024 },
            build: |n| cylinder(0.5, 0.6, n),
            elements: |n| n,
        },
    ];
    // the block's centre of mass at release
    let start = Vec3::new(0.0, 0.051, 0.0);
    let mut rows = vec![];
    let (mut pos_series, mut vel_series, mut err_series) = (vec![], vec![], vec![]);
    for scene in &scenes {
        let mut converged = vec![];
        for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
            let reference = slide_over((scene.build)(scene.reference), surface);
            converged.push(reference.x);
            let name = format!("{} {}", scene.name, surface_name(surface));
            ctx.note(format!(
                "{name:18} reference ({} {}): x = {:.5} m, |v| = {:.5} m/s{}",
                (scene.elements)(scene.reference),
                scene.unit,
                reference.x.x,
                reference.speed,
                if reference.failed { " (FAILED)" } else { "" }
            ));
            let slid = (reference.x - start).norm();
            let (mut pp, mut vv, mut ee, mut labels) = (vec![], vec![], vec![], vec![]);
            for &level in &scene.levels {
                let r = slide_over((scene.build)(level), surface);
                let elements = (scene.elements)(level);
                let err = (r.x - reference.x).norm();
                rows.push(format!(
                    "{},{},{elements},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                    scene.name,
                    surface_name(surface),
                    r.x.x,
                    r.x.y,
                    r.speed,
                    err,
                    err / slid,
                    reference.x.x,
                    r.cost,
                    r.failed
                ));
                ctx.note(format!(
                    "{name:18} {elements:6} {}: x = {:.5} m, |v| = {:.5} m/s, |x - x_ref| = {err:.2e} m ({:.1}% of {slid:.3} m slid), cost {:.3} s/s{}",
                    scene.unit,
                    r.x.x,
                    r.speed,
                    100.0 * err / slid,
                    r.cost,
                    if r.failed { " (FAILED)" } else { "" }
                ));
                pp.push((elements as f64, r.x.x));
                vv.push((elements as f64, r.speed));
                ee.push((r.cost, err.max(1e-7)));
                labels.push(format!("{elements}"));
            }
            pos_series.push(Series::new(name.clone(), pp, labels.clone()));
            vel_series.push(Series::new(name.clone(), vv, labels.clone()));
            err_series.push(Series::new(name, ee, labels));
        }
        ctx.note(format!(
            "{} {} {}: the two models' converged answers differ by {:.2e} m",
            scene.name,
            (scene.elements)(scene.reference),
            scene.unit,
            (converged[0] - converged[1]).norm()
        ));
    }
    ctx.write_csv(
        "resolution.csv",
        "scene,surface,elements,com_x,com_y,speed,distance_from_reference,relative_to_slid,reference_com_x,wall_per_sim_second,failed",
        &rows,
    );
    loglog(
        &ctx.out.join("resolution_error.svg"),
        "Block over a UV sphere / fan-capped cylinder, 0.6 s: error vs cost (labels: triangles / facets)",
        "wall seconds per simulated second",
        "|final centre of mass - finest mesh's| (m)",
        &err_series,
    );
    logx(
        &ctx.out.join("resolution_position.svg"),
        "Block over a UV sphere / fan-capped cylinder, 0.6 s: final position",
        "triangles (sphere) / facets (cylinder)",
        "final centre-of-mass x (m)",
        &pos_series,
    );
    logx(
        &ctx.out.join("resolution_velocity.svg"),
        "Block over a UV sphere / fan-capped cylinder, 0.6 s: final speed",
        "triangles (sphere) / facets (cylinder)",
        "final centre-of-mass speed (m/s)",
        &vel_series,
    );
}
