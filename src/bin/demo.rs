//! The demo scene (the README's main job): the grasp of `smoothcontact::scenes::grasp`.
//! Two soft fingertips whose back faces are animated squeeze a rigid glass and lift it
//! 10 cm (friction mu = 1: the glass rises with them). Writes every other step as a frame,
//! OBJ (the glass's and the fingertips' surfaces) and VTK (the fingertips' tets), plus
//! per-step statistics (CSV), under `out/demo/` (or the folder given with `--out DIR`).

use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use smoothcontact::math::Vec3;
use smoothcontact::mesh::write::{write_obj, write_vtk_tets};
use smoothcontact::scenes::grasp::{Grasp, DT, SQUEEZE_STEPS, STEPS};

const USAGE: &str = "\
usage: demo [--out DIR] [--help]

The grasp: two soft fingertips (3^3-cell tet boxes, E 1e5 Pa) squeeze a rigid glass (r 3 cm,
10 cm tall, 57 g) for 0.2 s, lift it 10 cm in 0.5 s and hold it 0.1 s (mu = 1, dt 0.01 s).
Writes 41 frames at 50 frames/s as OBJ (glass_NNNN.obj, fingertips_NNNN.obj) and VTK
(fingertips_NNNN.vtk), with per-step statistics, heights and slip in stats.csv.

  --out DIR   the folder to write into (created if missing; default out/demo)
  -h, --help  print this and exit
";

/// Friction between the fingertips and the glass (the firm grasp of tests/grasp.rs).
const FRICTION: f64 = 1.0;
/// Steps per written frame (50 frames/s at dt 0.01 s).
const STEPS_PER_FRAME: usize = 2;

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

/// Writes one frame: the glass's and the fingertips' surfaces as OBJ, their tets as VTK.
fn write_frame(out: &Path, frame: usize, g: &Grasp) -> Result<(), Box<dyn std::error::Error>> {
    let w = &g.world;
    let glass = File::create(out.join(format!("glass_{frame:04}.obj")))?;
    write_obj(&mut BufWriter::new(glass), "glass", w.positions(g.glass)?, w.surface_triangles(g.glass)?)?;
    // both fingertips in one mesh: the second's indices after the first's vertices
    let (mut points, mut triangles, mut tets) = (Vec::<Vec3>::new(), Vec::<[u32; 3]>::new(), Vec::<[u32; 4]>::new());
    for tip in g.tips {
        let base = points.len() as u32;
        triangles.extend(w.surface_triangles(tip)?.iter().map(|t| t.map(|i| i + base)));
        tets.extend(g.tets.iter().map(|t| t.map(|i| i + base)));
        points.extend_from_slice(w.positions(tip)?);
    }
    let obj = File::create(out.join(format!("fingertips_{frame:04}.obj")))?;
    write_obj(&mut BufWriter::new(obj), "fingertips", &points, &triangles)?;
    write_vtk_tets(&mut BufWriter::new(File::create(out.join(format!("fingertips_{frame:04}.vtk")))?), &points, &tets)?;
    Ok(())
}

fn run(out: PathBuf) -> Result<(), Box<dyn std::error::Error>> {
    fs::create_dir_all(&out).map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    let mut g = Grasp::new(FRICTION, 0)?;
    let mut stats = BufWriter::new(File::create(out.join("stats.csv"))?);
    writeln!(
        stats,
        "frame,step,time,newton_iterations,substeps,active_contacts,max_penetration,residual,seconds,\
         glass_height,fingertip_height,slip"
    )?;
    // slip: how much further the fingertip's front face has risen than the glass since t = 0
    let offset0 = g.fingertip_height()? - g.glass_height()?;
    let (glass0, tip0) = (g.glass_height()?, g.fingertip_height()?);
    let (mut total, mut worst_penetration, mut lift_start) = (0.0, 0.0f64, (0.0, 0.0));
    let frames = STEPS / STEPS_PER_FRAME;
    for frame in 0..=frames {
        write_frame(&out, frame, &g)?;
        if frame == frames {
            break;
        }
        for s in 0..STEPS_PER_FRAME {
            g.step()
                .map_err(|e| format!("step {} (t = {:.2} s) failed: {}", g.steps() + 1, g.time() + DT, e.message()))?;
            let st = g.world.step_stats();
            total += st.seconds;
            worst_penetration = worst_penetration.max(st.max_penetration);
            let (glass, tip) = (g.glass_height()?, g.fingertip_height()?);
            if g.steps() == SQUEEZE_STEPS {
                lift_start = (glass, tip);
            }
            writeln!(
                stats,
                "{frame},{s},{:.4},{},{},{},{:e},{:e},{:e},{glass:.9},{tip:.9},{:e}",
                g.time(),
                st.newton_iterations,
                st.substeps,
                st.active_contacts,
                st.max_penetration,
                st.newton_step,
                st.seconds,
                tip - glass - offset0
            )?;
        }
    }
    let (glass, tip) = (g.glass_height()?, g.fingertip_height()?);
    let slip = (tip - lift_start.1) - (glass - lift_start.0);
    println!(
        "demo: grasp (mu {FRICTION}, {} tets): the glass rose {:.4} m with the fingertips ({:.4} m), slip over the lift \
         and hold {slip:.2e} m; {} steps in {total:.2} s of stepping; worst penetration {worst_penetration:.2e} m; \
         {} frames and stats.csv in {}",
        2 * g.tets.len(),
        glass - glass0,
        tip - tip0,
        STEPS,
        frames + 1,
        out.display()
    );
    Ok(())
}
