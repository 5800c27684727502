//! VTK XML unstructured-grid (.vtu) particle snapshots for ParaView: one vertex cell per
//! particle, with point data velocity, density, pressure, kind (0 fluid, 1 wall) and, for a
//! polymer, τ_p (xx, yy, xy) in η₀U/L. ASCII, so files are self-describing and diffable.

use std::io::Write;
use std::path::Path;

use crate::sph::particles::Particles;

/// Write all particles to `path`.
pub fn write_particles(
    path: &Path,
    p: &Particles,
    fluid: usize,
    polymer: bool,
) -> std::io::Result<()> {
    let n = p.len();
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(
        w,
        "<UnstructuredGrid><Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    )?;
    writeln!(
        w,
        r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )?;
    for i in 0..n {
        writeln!(w, "{:.9e} {:.9e} 0", p.x()[i], p.y()[i])?;
    }
    writeln!(w, "</DataArray></Points>")?;
    writeln!(
        w,
        "<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for i in 0..n {
        write!(w, "{i} ")?;
    }
    writeln!(
        w,
        "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    for i in 0..n {
        write!(w, "{} ", i + 1)?;
    }
    writeln!(
        w,
        "</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    )?;
    for _ in 0..n {
        write!(w, "1 ")?;
    }
    writeln!(w, "</DataArray></Cells>")?;
    writeln!(w, "<PointData>")?;
    writeln!(
        w,
        r#"<DataArray type="Float64" Name="velocity" NumberOfComponents="3" format="ascii">"#
    )?;
    for i in 0..n {
        writeln!(w, "{:.9e} {:.9e} 0", p.vx()[i], p.vy()[i])?;
    }
    writeln!(w, "</DataArray>")?;
    let scalar = |w: &mut dyn Write, name: &str, v: &[f64]| -> std::io::Result<()> {
        writeln!(
            w,
            r#"<DataArray type="Float64" Name="{name}" format="ascii">"#
        )?;
        for x in v {
            writeln!(w, "{x:.9e}")?;
        }
        writeln!(w, "</DataArray>")
    };
    scalar(&mut w, "rho", p.rho())?;
    scalar(&mut w, "p", p.p())?;
    let kind: Vec<f64> = (0..n).map(|i| if i < fluid { 0.0 } else { 1.0 }).collect();
    scalar(&mut w, "wall", &kind)?;
    if polymer {
        scalar(&mut w, "tau_p_xx", p.tau_xx())?;
        scalar(&mut w, "tau_p_yy", p.tau_yy())?;
        scalar(&mut w, "tau_p_xy", p.tau_xy())?;
    }
    writeln!(w, "</PointData></Piece></UnstructuredGrid></VTKFile>")?;
    w.flush()
}
