//! Writers for frames: Wavefront OBJ (surfaces) and legacy VTK (tet meshes).

use std::io::{self, Write};

use crate::math::Vec3;

/// Writes a surface as OBJ (1-based indices). `name` becomes the object name.
pub fn write_obj(out: &mut impl Write, name: &str, positions: &[Vec3], triangles: &[[u32; 3]]) -> io::Result<()> {
    writeln!(out, "o {name}")?;
    for p in positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in triangles {
        writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// Writes a tet mesh as a legacy ASCII VTK unstructured grid (cell type 10).
pub fn write_vtk_tets(out: &mut impl Write, positions: &[Vec3], tets: &[[u32; 4]]) -> io::Result<()> {
    writeln!(out, "# vtk DataFile Version 3.0\nsmoothcontact\nASCII\nDATASET UNSTRUCTURED_GRID")?;
    writeln!(out, "POINTS {} double", positions.len())?;
    for p in positions {
        writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
    }
    writeln!(out, "CELLS {} {}", tets.len(), tets.len() * 5)?;
    for t in tets {
        writeln!(out, "4 {} {} {} {}", t[0], t[1], t[2], t[3])?;
    }
    writeln!(out, "CELL_TYPES {}", tets.len())?;
    for _ in tets {
        writeln!(out, "10")?;
    }
    Ok(())
}
