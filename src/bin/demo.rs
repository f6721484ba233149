//! The demo scene (the README's main job): a soft beam clamped at one end swings down
//! under gravity. Writes each frame as OBJ (surface) and VTK (tets) plus per-step stats
//! (CSV) under `out/demo/` (or the folder given as the first argument).

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::box_tets;
use smoothcontact::mesh::write::{write_obj, write_vtk_tets};
use smoothcontact::{SolidParams, World, WorldSettings};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/demo".into()));
    fs::create_dir_all(&out)?;
    let mut world = World::new(WorldSettings::default())?;
    let (positions, tets) = box_tets(Vec3::zeros(), Vec3::new(0.4, 0.05, 0.05), [16, 2, 2]);
    let params = SolidParams { youngs_modulus: 2e5, damping: 0.002, ..Default::default() };
    let beam = world.add_solid(&params, positions.clone(), tets.clone())?;
    let clamp: Vec<u32> = (0..positions.len() as u32).filter(|&i| positions[i as usize].x == 0.0).collect();
    world.set_animated_vertices(beam, &clamp)?;

    let (fps, frames, substeps) = (30.0, 60, 2);
    let dt = 1.0 / (fps * substeps as f64);
    let mut stats = BufWriter::new(File::create(out.join("stats.csv"))?);
    writeln!(stats, "frame,step,newton_iterations,substeps,residual,seconds,tip_y")?;
    let tip = (0..positions.len()).max_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x)).unwrap_or(0);
    let triangles = world.surface_triangles(beam)?.to_vec();
    let mut total = 0.0;
    for frame in 0..=frames {
        let x = world.positions(beam)?;
        write_obj(&mut BufWriter::new(File::create(out.join(format!("frame_{frame:04}.obj")))?), "beam", x, &triangles)?;
        write_vtk_tets(&mut BufWriter::new(File::create(out.join(format!("frame_{frame:04}.vtk")))?), x, &tets)?;
        if frame == frames {
            break;
        }
        for s in 0..substeps {
            world.step(dt)?;
            let st = world.step_stats();
            total += st.seconds;
            writeln!(
                stats,
                "{frame},{s},{},{},{:e},{:e},{}",
                st.newton_iterations,
                st.substeps,
                st.residual,
                st.seconds,
                world.positions(beam)?[tip].y
            )?;
        }
    }
    println!(
        "demo: {} tets, {} frames in {:.3} s of stepping; tip at y = {:.4} m; frames and stats.csv in {}",
        tets.len(),
        frames,
        total,
        world.positions(beam)?[tip].y,
        out.display()
    );
    Ok(())
}
