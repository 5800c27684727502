//! VTK XML unstructured-grid (.vtu) particle snapshots for ParaView: one vertex cell per
//! particle, with point data velocity, density, pressure, kind (0 fluid, 1 wall) and, for a
//! polymer, τ_p (xx, yy, xy) in η₀U/L. ASCII, so files are self-describing and diffable.
//! Every snapshot carries its time as the field-data array `TimeValue`, and the collection
//! file `particles.pvd` lists every snapshot with its time (rewritten atomically after each
//! snapshot, so it is complete after a stop), which ParaView opens as one time series.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::sph::particles::Particles;

/// File name of the ParaView collection (`.pvd`) of a run's snapshots.
pub const COLLECTION_FILE: &str = "particles.pvd";

/// File name of snapshot number `k`.
pub fn snapshot_name(k: usize) -> String {
    format!("particles_{k:05}.vtu")
}

/// Write snapshot `k` at time `t` into `dir` (`particles_<k>.vtu`, see [`write_particles`])
/// and add it to the collection `dir/particles.pvd` (see [`update_collection`]). Returns the
/// snapshot's path.
pub fn write_snapshot(
    dir: &Path,
    k: usize,
    t: f64,
    p: &Particles,
    fluid: usize,
    polymer: bool,
) -> std::io::Result<PathBuf> {
    let path = dir.join(snapshot_name(k));
    write_particles(&path, p, fluid, polymer, Some(t))?;
    update_collection(dir, k, t)?;
    Ok(path)
}

/// One `<DataSet>` line of the collection file.
fn dataset_line(k: usize, t: f64) -> String {
    format!(
        r#"<DataSet timestep="{t:e}" group="" part="0" file="{}"/>"#,
        snapshot_name(k)
    )
}

/// Snapshot number of a `<DataSet>` line written by [`dataset_line`].
fn dataset_index(line: &str) -> Option<usize> {
    let start = line.find("file=\"particles_")? + "file=\"particles_".len();
    let rest = &line[start..];
    rest[..rest.find(".vtu")?].parse().ok()
}

/// Add snapshot `k` at time `t` to `dir/particles.pvd`, keeping the entries of the existing
/// file with a smaller snapshot number (a resumed run rewrites the later ones) and replacing
/// the file atomically (write to a temporary file, then rename).
pub fn update_collection(dir: &Path, k: usize, t: f64) -> std::io::Result<()> {
    let path = dir.join(COLLECTION_FILE);
    let mut lines: Vec<String> = match std::fs::read_to_string(&path) {
        Ok(text) => text
            .lines()
            .filter(|l| dataset_index(l).is_some_and(|i| i < k))
            .map(str::to_string)
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(e),
    };
    lines.push(dataset_line(k, t));
    let mut text = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for l in &lines {
        text.push_str(l);
        text.push('\n');
    }
    text.push_str("</Collection>\n</VTKFile>\n");
    let tmp = dir.join(format!("{COLLECTION_FILE}.tmp"));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, &path)
}

/// Write all particles to `path`; with `time`, the file carries it as the field-data array
/// `TimeValue` (the VTK convention ParaView reads).
pub fn write_particles(
    path: &Path,
    p: &Particles,
    fluid: usize,
    polymer: bool,
    time: Option<f64>,
) -> std::io::Result<()> {
    let n = p.len();
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(w, "<UnstructuredGrid>")?;
    if let Some(t) = time {
        writeln!(
            w,
            r#"<FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{t:e}</DataArray></FieldData>"#
        )?;
    }
    writeln!(w, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">")?;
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
