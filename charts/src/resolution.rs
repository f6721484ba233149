//! Mesh resolution on a curved surface (the paper's Fig. 6 claim): a soft block (edge 0.1 m,
//! 3x3x3 cells) released 1 mm above the top of a kinematic curved surface, gravity tilted
//! 20 deg toward +x, mu 0.2, slides over it for 0.6 s at dt 0.01. Two surfaces, each at
//! several tessellations: an icosphere of radius 1 m (a vertex on top) and a cylinder of
//! radius 0.5 m across the slide (axis z, the upper 200 deg of a tube, a facet on top: the block tips over facet edges,
//! where a polygonal surface's normal jumps). The answer for the true curved surface is
//! taken from the finest tessellation (icosphere 81920 triangles, cylinder 1024 segments);
//! the error is the distance of the final centre of mass from that run's.

use std::time::Instant;

use smoothcontact::contact::{ContactParams, SurfaceModel};
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, icosphere};
use smoothcontact::{SolidParams, World, WorldSettings};

use crate::plot::{loglog, logx, Series};
use crate::{mean_position, mean_velocity, surface_name, tilted_gravity, Ctx, THREADS};

/// The upper part of a cylinder along z (radius `r`, length `length`, the arc within
/// `arc_deg` degrees of the top), open, as if cut from a tube of `segments` facets around;
/// a facet on top, its top at y = 0. The facets are split along z into rings about as long
/// as they are wide, so the triangles are well shaped (the smooth surface's kernel radius
/// follows the largest triangle: slivers would blur it).
fn cylinder(r: f64, length: f64, segments: usize, arc_deg: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let step = 2.0 * std::f64::consts::PI / segments as f64;
    // an odd number of facets, centred on the top
    let m = (((arc_deg.to_radians() / step).round() as usize) / 2) * 2 + 1;
    let rings = ((length / (r * step)).round() as usize).max(1);
    let cy = -r * (0.5 * step).cos();
    let mut p = vec![];
    for j in 0..=rings {
        let z = -0.5 * length + length * j as f64 / rings as f64;
        for k in 0..=m {
            let a = std::f64::consts::FRAC_PI_2 - 0.5 * step * m as f64 + step * k as f64;
            p.push(Vec3::new(r * a.cos(), cy + r * a.sin(), z));
        }
    }
    let row = (m + 1) as u32;
    let mut t = vec![];
    for j in 0..rings as u32 {
        for k in 0..m as u32 {
            let (a, b, c, d) = (j * row + k, j * row + k + 1, (j + 1) * row + k, (j + 1) * row + k + 1);
            // outward (away from the axis): counter-clockwise seen from outside
            t.push([a, d, c]);
            t.push([a, b, d]);
        }
    }
    (p, t)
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
    println!("[6] mesh resolution: a block sliding over a tessellated sphere and cylinder");
    let scenes = [
        Scene {
            name: "sphere",
            unit: "triangles",
            levels: if ctx.quick { vec![2, 3, 4] } else { vec![2, 3, 4, 5] },
            reference: if ctx.quick { 5 } else { 6 },
            build: |s| icosphere(Vec3::new(0.0, -1.0, 0.0), 1.0, s),
            elements: |s| 20 * 4usize.pow(s as u32),
        },
        Scene {
            name: "cylinder",
            unit: "segments",
            levels: if ctx.quick { vec![8, 32, 128] } else { vec![8, 16, 32, 64, 128, 256] },
            reference: 1024,
            build: |n| cylinder(0.5, 0.2, n, 200.0),
            elements: |n| n,
        },
    ];
    let mut rows = vec![];
    let (mut pos_series, mut vel_series, mut err_series) = (vec![], vec![], vec![]);
    for scene in &scenes {
        for surface in [SurfaceModel::Smooth, SurfaceModel::Polygonal] {
            let reference = slide_over((scene.build)(scene.reference), surface);
            let name = format!("{} {}", scene.name, surface_name(surface));
            ctx.note(format!(
                "{name:18} reference ({} {}): x = {:.5} m, |v| = {:.5} m/s{}",
                (scene.elements)(scene.reference),
                scene.unit,
                reference.x.x,
                reference.speed,
                if reference.failed { " (FAILED)" } else { "" }
            ));
            let (mut pp, mut vv, mut ee, mut labels) = (vec![], vec![], vec![], vec![]);
            for &level in &scene.levels {
                let r = slide_over((scene.build)(level), surface);
                let elements = (scene.elements)(level);
                let err = (r.x - reference.x).norm();
                rows.push(format!(
                    "{},{},{elements},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}",
                    scene.name,
                    surface_name(surface),
                    r.x.x,
                    r.x.y,
                    r.speed,
                    err,
                    reference.x.x,
                    r.cost,
                    r.failed
                ));
                ctx.note(format!(
                    "{name:18} {elements:6} {}: x = {:.5} m, |v| = {:.5} m/s, |x - x_ref| = {err:.2e} m, cost {:.3} s/s{}",
                    scene.unit,
                    r.x.x,
                    r.speed,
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
    }
    ctx.write_csv(
        "resolution.csv",
        "scene,surface,elements,com_x,com_y,speed,distance_from_reference,reference_com_x,wall_per_sim_second,failed",
        &rows,
    );
    loglog(
        &ctx.out.join("resolution_error.svg"),
        "Block over a tessellated sphere / cylinder, 0.6 s: error vs cost (labels: triangles / segments)",
        "wall seconds per simulated second",
        "|final centre of mass - finest mesh's| (m)",
        &err_series,
    );
    logx(
        &ctx.out.join("resolution_position.svg"),
        "Block over a tessellated sphere / cylinder, 0.6 s: final position",
        "triangles (sphere) / segments (cylinder)",
        "final centre-of-mass x (m)",
        &pos_series,
    );
    logx(
        &ctx.out.join("resolution_velocity.svg"),
        "Block over a tessellated sphere / cylinder, 0.6 s: final speed",
        "triangles (sphere) / segments (cylinder)",
        "final centre-of-mass speed (m/s)",
        &vel_series,
    );
}
