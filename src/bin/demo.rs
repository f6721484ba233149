//! The demo scene (the README's main job): a soft cube is thrown onto a kinematic ground
//! with friction (mu = 0.5): it lands, slides, tips a little and comes to rest. Writes
//! each frame as OBJ (the cube's surface and the ground) and VTK (the cube's tets), plus
//! per-step statistics (CSV), under `out/demo/` (or the folder given with `--out DIR`).

use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use smoothcontact::contact::ContactParams;
use smoothcontact::math::Vec3;
use smoothcontact::mesh::generate::{box_tets, ground_grid};
use smoothcontact::mesh::write::{write_obj, write_vtk_tets};
use smoothcontact::{SolidParams, World, WorldSettings};

const USAGE: &str = "\
usage: demo [--out DIR] [--help]

Throws a soft cube (0.1 m, 384 tets) onto a rough kinematic ground (mu = 0.5) for 2 s at
30 frames/s and writes each frame as OBJ (cube_NNNN.obj, ground.obj) and VTK (cube_NNNN.vtk),
with per-step statistics in stats.csv.

  --out DIR   the folder to write into (created if missing; default out/demo)
  -h, --help  print this and exit
";

/// What the command line asks for.
#[derive(Debug, PartialEq)]
enum Command {
    Run { out: PathBuf },
    Help,
}

/// Parses the arguments after the program name; an error is the message to print.
fn parse(args: impl IntoIterator<Item = OsString>) -> Result<Command, String> {
    let mut out = None;
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let text = arg.to_string_lossy();
        if text == "-h" || text == "--help" {
            return Ok(Command::Help);
        }
        let value = if text == "--out" {
            Some(args.next().ok_or("--out needs a folder: --out DIR")?)
        } else {
            text.strip_prefix("--out=").map(OsString::from)
        };
        match value {
            Some(dir) if dir.is_empty() => return Err("--out needs a folder, got an empty one".into()),
            Some(dir) if out.is_some() => {
                return Err(format!("--out is given twice (again as '{}')", dir.to_string_lossy()))
            }
            Some(dir) => out = Some(PathBuf::from(dir)),
            None if text.starts_with('-') => return Err(format!("unknown option '{text}'")),
            None => return Err(format!("unexpected argument '{text}' (the output folder is given with --out DIR)")),
        }
    }
    Ok(Command::Run { out: out.unwrap_or_else(|| "out/demo".into()) })
}

fn main() -> ExitCode {
    match parse(std::env::args_os().skip(1)) {
        Ok(Command::Help) => {
            print!("{USAGE}");
            ExitCode::SUCCESS
        }
        Ok(Command::Run { out }) => match run(out) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("demo: {e}");
                ExitCode::FAILURE
            }
        },
        Err(message) => {
            eprintln!("demo: {message}\n(demo --help lists the options)");
            ExitCode::from(2)
        }
    }
}

fn run(out: PathBuf) -> Result<(), Box<dyn std::error::Error>> {
    fs::create_dir_all(&out).map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    let mut world = World::new(WorldSettings::default())?;
    let (gp, gt) = ground_grid(0.5, 0.0, 1.0, 0.0, 20);
    let ground = world.add_kinematic_mesh(gp.clone(), gt.clone())?;
    let (positions, tets) = box_tets(Vec3::new(0.0, 0.15, -0.05), Vec3::new(0.1, 0.25, 0.05), [4, 4, 4]);
    let cube = world.add_solid(&SolidParams::default(), positions.clone(), tets.clone())?;
    world.set_velocities(cube, &vec![Vec3::new(1.5, 0.0, 0.0); positions.len()])?;
    world.add_contact(ground, cube, &ContactParams { friction: 0.5, ..Default::default() })?;
    write_obj(&mut BufWriter::new(File::create(out.join("ground.obj"))?), "ground", &gp, &gt)?;

    let (fps, frames, substeps) = (30.0, 60, 2);
    let dt = 1.0 / (fps * substeps as f64);
    let mut stats = BufWriter::new(File::create(out.join("stats.csv"))?);
    writeln!(
        stats,
        "frame,step,newton_iterations,substeps,active_contacts,max_penetration,residual,seconds,centre_x,centre_y"
    )?;
    let triangles = world.surface_triangles(cube)?.to_vec();
    let mut total = 0.0;
    let mut worst_penetration: f64 = 0.0;
    let centre = |w: &World| -> Result<Vec3, smoothcontact::Error> {
        let x = w.positions(cube)?;
        Ok(x.iter().sum::<Vec3>() / x.len() as f64)
    };
    for frame in 0..=frames {
        let x = world.positions(cube)?;
        write_obj(&mut BufWriter::new(File::create(out.join(format!("cube_{frame:04}.obj")))?), "cube", x, &triangles)?;
        write_vtk_tets(&mut BufWriter::new(File::create(out.join(format!("cube_{frame:04}.vtk")))?), x, &tets)?;
        if frame == frames {
            break;
        }
        for s in 0..substeps {
            world.step(dt)?;
            let st = world.step_stats();
            total += st.seconds;
            worst_penetration = worst_penetration.max(st.max_penetration);
            let c = centre(&world)?;
            writeln!(
                stats,
                "{frame},{s},{},{},{},{:e},{:e},{:e},{},{}",
                st.newton_iterations,
                st.substeps,
                st.active_contacts,
                st.max_penetration,
                st.newton_step,
                st.seconds,
                c.x,
                c.y
            )?;
        }
    }
    let c = centre(&world)?;
    println!(
        "demo: {} tets, {} frames ({} steps) in {:.3} s of stepping; the cube came to rest at x = {:.3} m, \
         centre height {:.4} m; worst penetration {:.2e} m; frames and stats.csv in {}",
        tets.len(),
        frames,
        frames * substeps,
        total,
        c.x,
        c.y,
        worst_penetration,
        out.display()
    );
    Ok(())
}
