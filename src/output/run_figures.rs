//! PNG figures of a finished (or stopped) `chainsph run`, made from the CSVs the run wrote,
//! so they are independent of the drivers and work for any stop (end, instability, signal).
//!
//! * Channel scenes (`history.csv`, `profile.csv`): velocity and τ_p,xy at the probe heights
//!   vs t (τ_p,xy with ±2 SE bars over the N_f fields), profiles u(y) and τ_p,xy(y) at up to
//!   four output times (about t_end/8, t_end/4, t_end/2, t_end), and the molecular
//!   observables at the probes when the scene records them.
//! * Homogeneous scenes (`history.csv`): τ_xy, N1 and, when recorded, stretch, orientation
//!   angle and thickness vs t, all with ±2 SE bars.
//! * Reference solutions as solid lines where the scene has one: Newtonian start-up series
//!   (no polymer), the Oldroyd-B Fourier series for Couette flow of Hookean dumbbells and
//!   Rouse chains (METHOD.md §7.4), Waters–King for Poiseuille flow of Hookean dumbbells
//!   (§7.5), and the exact Rouse-mode start-up for homogeneous Hookean chains (§7.2).
//!
//! Rendering goes through [`crate::output::figures::render_png`], the plotter of the
//! verification reports.

use std::path::{Path, PathBuf};

use nalgebra::Matrix3;
use thiserror::Error;

use crate::analytic::oldroyd_couette::{OldroydCouette, WeightConvention};
use crate::analytic::waters_king::WatersKing;
use crate::analytic::{newtonian, rouse};
use crate::output::csv_in::{CsvReadError, CsvTable};
use crate::output::figures::{render_png, FigureError};
use crate::output::plot::{line, points_opt as points, Figure};
use crate::polymer::Spring;
use crate::scene::{ChannelKind, ChannelScene, HomogeneousScene, Scene, StressScale};

/// At most this many markers per data series (rows are thinned evenly beyond it, the last row
/// always kept), so that ±2 SE bars stay readable.
pub const MAX_MARKERS: usize = 120;
/// Points of a reference curve.
const CURVE_POINTS: usize = 200;
/// Fourier terms of the Oldroyd-B Couette series in figures (the series converges like 1/n²
/// in the stress; 200 terms are below the line width at the probe heights).
const COUETTE_TERMS: usize = 200;

/// Why the run figures could not be made.
#[derive(Debug, Error)]
pub enum RunFiguresError {
    #[error(transparent)]
    Csv(#[from] CsvReadError),
    #[error(transparent)]
    Figure(#[from] FigureError),
}

/// Indices of at most [`MAX_MARKERS`] rows of `n`, evenly spaced, the first and last included.
pub fn thin(n: usize) -> Vec<usize> {
    if n <= MAX_MARKERS {
        return (0..n).collect();
    }
    let stride = n.div_ceil(MAX_MARKERS - 1);
    let mut v: Vec<usize> = (0..n).step_by(stride).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

fn pick(v: &[f64], idx: &[usize]) -> Vec<f64> {
    idx.iter().map(|&i| v[i]).collect()
}

fn curve_times(t_max: f64) -> Vec<f64> {
    (0..CURVE_POINTS)
        .map(|i| t_max * i as f64 / (CURVE_POINTS - 1) as f64)
        .collect()
}

/// The reference solution of a channel scene: u(y, t), τ_p,xy(y, t) at many (y, t).
enum ChannelReference {
    Newtonian { kind: ChannelKind, re: f64 },
    Couette(OldroydCouette),
    WatersKing(WatersKing),
}

impl ChannelReference {
    fn of(scene: &ChannelScene) -> Option<Self> {
        match (&scene.polymer, scene.wi) {
            (None, _) => Some(ChannelReference::Newtonian {
                kind: scene.kind,
                re: scene.re,
            }),
            (Some(p), Some(wi)) if p.spring.is_hookean() => match scene.kind {
                ChannelKind::Couette => {
                    let conv = match p.stress_scale {
                        StressScale::Dumbbell => WeightConvention::Dumbbell,
                        StressScale::ZeroShear => WeightConvention::ZeroShear,
                    };
                    Some(ChannelReference::Couette(
                        OldroydCouette::rouse_chain(scene.re, wi, scene.beta, p.beads, conv)
                            .with_terms(COUETTE_TERMS),
                    ))
                }
                // Waters–King is single-mode: dumbbells only (C = 1 in both conventions)
                ChannelKind::Poiseuille if p.beads == 2 => Some(ChannelReference::WatersKing(
                    WatersKing::new(scene.re, wi, scene.beta),
                )),
                ChannelKind::Poiseuille => None,
            },
            _ => None,
        }
    }

    fn label(&self) -> &'static str {
        match self {
            ChannelReference::Newtonian { .. } => "Newtonian series",
            ChannelReference::Couette(_) => "Oldroyd-B series (Hookean)",
            ChannelReference::WatersKing(_) => "Waters–King (Oldroyd-B)",
        }
    }

    /// (u, τ_p,xy) at heights `ys` and time `t`.
    fn eval(&self, ys: &[f64], t: f64) -> (Vec<f64>, Vec<f64>) {
        match self {
            ChannelReference::Newtonian { kind, re } => {
                let u = ys
                    .iter()
                    .map(|&y| match kind {
                        ChannelKind::Couette => newtonian::couette_velocity(y, t, *re),
                        ChannelKind::Poiseuille => newtonian::poiseuille_velocity(y, t, *re),
                    })
                    .collect();
                (u, vec![0.0; ys.len()])
            }
            ChannelReference::Couette(c) => {
                let s = c.snapshot(t);
                (
                    ys.iter().map(|&y| s.velocity(y)).collect(),
                    ys.iter().map(|&y| s.tau_p_xy(y)).collect(),
                )
            }
            ChannelReference::WatersKing(w) => (
                ys.iter().map(|&y| w.velocity(y, t)).collect(),
                ys.iter().map(|&y| w.tau_p_xy(y, t)).collect(),
            ),
        }
    }
}

/// Probe heights from the `u_y<h>` columns of a channel history.
fn probe_heights(h: &CsvTable) -> Vec<(String, f64)> {
    h.header
        .iter()
        .filter_map(|c| c.strip_prefix("u_y"))
        .filter_map(|s| s.parse::<f64>().ok().map(|y| (s.to_string(), y)))
        .collect()
}

/// Output times of a profile table (in order).
fn profile_times(p: &CsvTable) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::new();
    for r in &p.rows {
        if v.last() != Some(&r[0]) {
            v.push(r[0]);
        }
    }
    v
}

/// Up to four output times near t_max/8, t_max/4, t_max/2 and t_max (t > 0, distinct).
pub fn profile_snapshot_times(times: &[f64]) -> Vec<f64> {
    let Some(&t_max) = times.last() else {
        return Vec::new();
    };
    let mut out: Vec<f64> = Vec::new();
    for f in [0.125, 0.25, 0.5, 1.0] {
        let target = f * t_max;
        let best = times
            .iter()
            .copied()
            .filter(|&t| t > 0.0)
            .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()));
        if let Some(t) = best {
            if !out.contains(&t) {
                out.push(t);
            }
        }
    }
    out
}

/// The figures of a channel run from its `history.csv` and `profile.csv` in `dir` (not
/// rendered). Empty when fewer than two output rows were written.
pub fn channel_figures(scene: &ChannelScene, dir: &Path) -> Result<Vec<Figure>, RunFiguresError> {
    let hist = CsvTable::read(&dir.join("history.csv"))?;
    let prof = CsvTable::read(&dir.join("profile.csv"))?;
    if hist.rows.len() < 2 {
        return Ok(Vec::new());
    }
    let polymer = hist.header.iter().any(|c| c.starts_with("tau_p_xy_y"));
    let reference = ChannelReference::of(scene);
    let t = hist.column("t")?;
    let t_max = *t.last().unwrap_or(&0.0);
    let idx = thin(t.len());
    let probes = probe_heights(&hist);
    let ys: Vec<f64> = probes.iter().map(|p| p.1).collect();
    let ref_curves = reference.as_ref().map(|r| {
        let ts = curve_times(t_max);
        let vals: Vec<(Vec<f64>, Vec<f64>)> = ts.iter().map(|&t| r.eval(&ys, t)).collect();
        (ts, vals)
    });
    let ref_label = reference.as_ref().map(|r| r.label()).unwrap_or("");
    let mut figs = Vec::new();

    // probe histories: u, τ_p,xy
    let mut quantities = vec![("u", "u", "u [U]", false)];
    if polymer {
        quantities.push(("tau_p_xy", "τ_p,xy", "τ_p,xy [η₀U/L]", true));
    }
    for (k, (col, sym, ylabel, has_se)) in quantities.iter().enumerate() {
        let mut series = Vec::new();
        for (j, (tag, _)) in probes.iter().enumerate() {
            let v = hist.column(&format!("{col}_y{tag}"))?;
            let se = if *has_se {
                Some(pick(&hist.column(&format!("{col}_se_y{tag}"))?, &idx))
            } else {
                None
            };
            series.push(points(
                format!("{sym} at y = {tag}"),
                pick(&t, &idx),
                pick(&v, &idx),
                se,
            ));
            if let Some((ts, vals)) = &ref_curves {
                let y: Vec<f64> = vals
                    .iter()
                    .map(|(u, tau)| if k == 0 { u[j] } else { tau[j] })
                    .collect();
                series.push(line(format!("{ref_label}, y = {tag}"), ts.clone(), y));
            }
        }
        figs.push(Figure {
            name: format!("history_{col}"),
            title: format!("{sym} at the probes vs time"),
            x_label: "t [L/U]".into(),
            y_label: ylabel.to_string(),
            series,
            ..Default::default()
        });
    }
    // molecular observables at the probes (no SE column in channel histories)
    for (col, sym, ylabel) in [
        ("stretch", "stretch", "stretch √⟨R²⟩/L [-]"),
        (
            "orientation_angle",
            "orientation angle",
            "orientation angle χ [deg]",
        ),
        ("thickness", "thickness", "thickness √⟨G_yy⟩ [√(kT/H)]"),
    ] {
        if probes.is_empty() || !hist.has(&format!("{col}_y{}", probes[0].0)) {
            continue;
        }
        let mut series = Vec::new();
        for (tag, _) in &probes {
            let v = hist.column(&format!("{col}_y{tag}"))?;
            series.push(points(
                format!("y = {tag}"),
                pick(&t, &idx),
                pick(&v, &idx),
                None,
            ));
        }
        figs.push(Figure {
            name: format!("history_{col}"),
            title: format!("{sym} at the probes vs time"),
            x_label: "t [L/U]".into(),
            y_label: ylabel.into(),
            series,
            ..Default::default()
        });
    }

    // profiles at a few times
    let times = profile_snapshot_times(&profile_times(&prof));
    let ti = prof.index("t")?;
    let yi = prof.index("y")?;
    let mut quantities = vec![("u", "u", "u [U]", None)];
    if polymer {
        quantities.push(("tau_p_xy", "τ_p,xy", "τ_p,xy [η₀U/L]", Some("tau_p_xy_se")));
    }
    for (k, (col, sym, xlabel, se_col)) in quantities.iter().enumerate() {
        let ci = prof.index(col)?;
        let si = se_col.map(|s| prof.index(s)).transpose()?;
        let mut series = Vec::new();
        for &tk in &times {
            let rows: Vec<&Vec<f64>> = prof.rows.iter().filter(|r| r[ti] == tk).collect();
            let y: Vec<f64> = rows.iter().map(|r| r[yi]).collect();
            let v: Vec<f64> = rows.iter().map(|r| r[ci]).collect();
            let se = si.map(|si| rows.iter().map(|r| r[si]).collect());
            let tl = crate::output::figures::tick_label(tk);
            series.push(points(format!("t = {tl}"), y, v, se));
            if let Some(r) = &reference {
                let yy: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
                let (u, tau) = r.eval(&yy, tk);
                series.push(line(
                    format!("{}, t = {tl}", r.label()),
                    yy,
                    if k == 0 { u } else { tau },
                ));
            }
        }
        figs.push(Figure {
            name: format!("profiles_{col}"),
            title: format!("{sym} across the channel at several times"),
            x_label: "y [L]".into(),
            y_label: xlabel.to_string(),
            series,
            ..Default::default()
        });
    }
    Ok(figs)
}

/// Reference τ_xy, N1 (nkT) of a homogeneous scene at times `ts` (Hookean chains: exact
/// Rouse-mode start-up, up to `flow_stop`), or None.
fn homogeneous_reference(
    scene: &HomogeneousScene,
    t_max: f64,
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    if !matches!(scene.polymer.spring, Spring::Hookean) {
        return None;
    }
    let k = scene.flow.kappa(scene.rate);
    let kappa = Matrix3::from_fn(|i, j| k[i][j]);
    let t_end = scene.flow_stop.map_or(t_max, |fs| fs.min(t_max));
    let ts = curve_times(t_end);
    let (mut txy, mut n1) = (Vec::new(), Vec::new());
    for &t in &ts {
        let s = rouse::startup_stress(scene.polymer.beads, &kappa, t);
        txy.push(s[(0, 1)]);
        n1.push(s[(0, 0)] - s[(1, 1)]);
    }
    Some((ts, txy, n1))
}

/// The figures of a homogeneous run from its `history.csv` in `dir` (not rendered).
pub fn homogeneous_figures(
    scene: &HomogeneousScene,
    dir: &Path,
) -> Result<Vec<Figure>, RunFiguresError> {
    let hist = CsvTable::read(&dir.join("history.csv"))?;
    if hist.rows.len() < 2 {
        return Ok(Vec::new());
    }
    let t = hist.column("t")?;
    let idx = thin(t.len());
    let t_max = *t.last().unwrap_or(&0.0);
    let reference = homogeneous_reference(scene, t_max);
    let mut figs = Vec::new();
    let mut add = |col: &str, sym: &str, ylabel: &str, r: Option<(Vec<f64>, Vec<f64>)>| {
        let v = hist.column(col)?;
        let se = hist.column(&format!("{col}_se"))?;
        let mut series = vec![points(
            format!("{sym}, BCF (N_f = {})", scene.polymer.fields),
            pick(&t, &idx),
            pick(&v, &idx),
            Some(pick(&se, &idx)),
        )];
        if let Some((ts, y)) = r {
            series.push(line("Rouse modes, exact (Hookean)", ts, y));
        }
        figs.push(Figure {
            name: format!("history_{col}"),
            title: format!("{sym} vs time"),
            x_label: "t [λ_H]".into(),
            y_label: ylabel.into(),
            series,
            ..Default::default()
        });
        Ok::<(), RunFiguresError>(())
    };
    add(
        "tau_xy",
        "τ_xy",
        "τ_p,xy [nkT]",
        reference
            .as_ref()
            .map(|(ts, txy, _)| (ts.clone(), txy.clone())),
    )?;
    add(
        "n1",
        "N1",
        "N1 = τxx − τyy [nkT]",
        reference
            .as_ref()
            .map(|(ts, _, n1)| (ts.clone(), n1.clone())),
    )?;
    if hist.has("stretch") {
        add("stretch", "stretch", "stretch [-]", None)?;
        add(
            "orientation_angle",
            "orientation angle",
            "orientation angle χ [deg]",
            None,
        )?;
        add(
            "thickness",
            "thickness",
            "thickness √⟨G_yy⟩ [√(kT/H)]",
            None,
        )?;
    }
    Ok(figs)
}

/// The benchmark's creeping-flow drag (Alves et al. 2001), drawn in the drag history.
const CYLINDER_BENCHMARK_DRAG: f64 = 132.36;

/// Figures of a cylinder run: the drag history (with the Newtonian benchmark for a Newtonian
/// scene) and the wake centreline at the last output time (u and, with a polymer, τ_p,xx).
pub fn cylinder_figures(
    scene: &crate::scene::CylinderScene,
    dir: &Path,
) -> Result<Vec<Figure>, RunFiguresError> {
    let hist = CsvTable::read(&dir.join("history.csv"))?;
    if hist.rows.len() < 2 {
        return Ok(Vec::new());
    }
    let t = hist.column("t")?;
    // the first row (t = 0) has no flow yet
    let t1: Vec<f64> = t[1..].to_vec();
    let k: Vec<f64> = hist.column("drag")?[1..].to_vec();
    let mut series = vec![line("K, SPH", t1.clone(), k)];
    if scene.polymer.is_none() {
        let ends = vec![t1[0], *t1.last().unwrap_or(&t1[0])];
        series.push(super::plot::dashed(
            "K = 132.36, benchmark (Alves et al. 2001)",
            ends,
            vec![CYLINDER_BENCHMARK_DRAG; 2],
        ));
    }
    let mut figs = vec![Figure {
        name: "history_drag".into(),
        title: format!(
            "Drag coefficient, blockage {}, Re = {}, {} particles per radius",
            scene.blockage, scene.re, scene.particles_per_radius
        ),
        x_label: "t [R/U]".into(),
        y_label: "K = F_x/(η₀U)".into(),
        series,
        ..Default::default()
    }];
    let wake = CsvTable::read(&dir.join("wake.csv"))?;
    let wt = wake.column("t")?;
    if let Some(&last) = wt.last() {
        let rows: Vec<usize> = (0..wt.len()).filter(|&i| wt[i] == last).collect();
        let x = wake.column("x")?;
        let xs: Vec<f64> = rows.iter().map(|&i| x[i]).collect();
        let mut add = |col: &str, label: &str, ylabel: &str| -> Result<(), RunFiguresError> {
            let v = wake.column(col)?;
            figs.push(Figure {
                name: format!("wake_{col}"),
                title: format!("{label} on the centreline y = H at t = {last:.4} R/U"),
                x_label: "x [R] (cylinder at the cell centre)".into(),
                y_label: ylabel.into(),
                series: vec![line(
                    label,
                    xs.clone(),
                    rows.iter().map(|&i| v[i]).collect(),
                )],
                ..Default::default()
            });
            Ok(())
        };
        add("u", "u", "u [U]")?;
        if wake.has("tau_p_xx") {
            add("tau_p_xx", "τ_p,xx", "τ_p,xx [η₀U/R]")?;
        }
    }
    Ok(figs)
}

/// The figures of a run of `scene` whose CSVs are in `dir` (not rendered).
pub fn figures_for(scene: &Scene, dir: &Path) -> Result<Vec<Figure>, RunFiguresError> {
    match scene {
        Scene::Channel(c) => channel_figures(c, dir),
        Scene::Homogeneous(h) => homogeneous_figures(h, dir),
        Scene::Cylinder(c) => cylinder_figures(c, dir),
    }
}

/// Render the figures of a run into `dir` as `<name>.png`; returns the files written.
pub fn write_run_figures(scene: &Scene, dir: &Path) -> Result<Vec<PathBuf>, RunFiguresError> {
    let figs = figures_for(scene, dir)?;
    let mut out = Vec::with_capacity(figs.len());
    for f in &figs {
        let path = dir.join(format!("{}.png", f.name));
        render_png(f, &path)?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_ends_and_bounds_count() {
        assert_eq!(thin(5), vec![0, 1, 2, 3, 4]);
        for n in [121, 200, 1001, 10_000] {
            let v = thin(n);
            assert!(v.len() <= MAX_MARKERS, "{n}: {}", v.len());
            assert_eq!(v[0], 0);
            assert_eq!(*v.last().unwrap(), n - 1);
            assert!(v.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn snapshot_times() {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.05).collect();
        let s = profile_snapshot_times(&t);
        assert_eq!(s.len(), 4);
        assert!(
            (s[0] - 0.6).abs() < 0.03 && (s[3] - 5.0).abs() < 1e-12,
            "{s:?}"
        );
        assert_eq!(profile_snapshot_times(&[0.0, 0.1]), vec![0.1]);
    }
}
