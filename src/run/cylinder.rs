//! The cylinder driver: the confined cylinder of [`crate::sph::cylinder`] (Newtonian, or
//! with a polymer at every fluid particle), stepped to `t_end` with the flow-rate controller.
//!
//! Output (units R, U, η₀: time R/U, lengths R, velocity U, stress and pressure η₀U/R, drag
//! and lift per unit length in η₀U):
//! * `history.csv`, one row per output time: `t`, `drag` (K = (F_x + G A_cyl)/(η₀Ū)), `lift`
//!   (F_y/(η₀Ū)), `mean_velocity` (Ū/U), `body_force` (G = ρ₀g, η₀U/R²), the parts of the
//!   cylinder's `x`-force `drag_pressure`, `drag_viscous`, `drag_polymer` (without the
//!   G A_cyl term), and `max_density_deviation` (largest fluid |ρ/ρ₀ − 1|);
//! * `profile.csv`, the binned 2-D field: one row per bin of [`FIELD_BIN`] × [`FIELD_BIN`] per
//!   output time with `t, x, y, count, u, v, p` and, with a polymer, `tau_p_xx, tau_p_yy,
//!   tau_p_xy` (means over the fluid particles in the bin; empty bins are left out);
//! * `wake.csv`, the centreline `y = H` every [`WAKE_SPACING`] in `x` outside the cylinder:
//!   `t, x, u, v, p` (+ `tau_p_xx, tau_p_yy, tau_p_xy`), Shepard-normalised kernel
//!   interpolations `Σ V_b φ_b W / Σ V_b W` over the fluid particles;
//! * VTU particle snapshots with `[output] vtk = true`.
//!
//! `run` reports the time-averaged drag over the last half of the run with its batch-means
//! standard error ([`drag_average`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::coupling::{stress_prefactor, CoupledCylinder, PolymerCoupling, Solver};
use crate::output::CsvTable;
use crate::run::driver::{
    drive, Collector, CsvObserver, Driven, Observer, Plan, Sample, Schedule, TableSpec,
};
use crate::run::{Monitor, RunError, RunOptions, RunSummary};
use crate::scene::{CylinderScene, KernelChoice};
use crate::sph::cylinder::{CylinderConfig, CylinderForces, CYLINDER};
use crate::sph::kernel::Kernel;
use crate::sph::SphError;

/// Bin size of `profile.csv` (R).
pub const FIELD_BIN: f64 = 0.25;

/// Spacing of the `wake.csv` samples along the centreline (R).
pub const WAKE_SPACING: f64 = 0.1;

/// Largest |lift|/|drag| a run may show at an output time before it is stopped as unstable
/// (the exact flow has no lift; stable runs stay below 10⁻⁶ of K).
pub const LIFT_LIMIT: f64 = 0.05;

/// The SPH configuration a cylinder scene describes.
pub fn sph_config(scene: &CylinderScene) -> CylinderConfig {
    let mut cfg = CylinderConfig {
        re: scene.re,
        eta_s: scene.beta,
        blockage: scene.blockage,
        cell_length: scene.cell_length,
        particles_per_radius: scene.particles_per_radius,
        kernel: match scene.kernel {
            KernelChoice::Quintic => Kernel::Quintic,
            KernelChoice::WendlandC2 => Kernel::WendlandC2,
        },
        dt: scene.dt,
        allow_unstable_dt: scene.allow_unstable_dt,
        sound_speed: scene.sound_speed,
        density_error_limit: scene.density_error_limit,
        background_pressure: scene.background_pressure,
        viscosity: scene.viscosity,
        ..CylinderConfig::default()
    };
    if let (Some(p), Some(wi)) = (&scene.polymer, scene.wi) {
        cfg.g_p = stress_prefactor(p, wi, scene.beta);
    }
    cfg
}

/// The cylinder run: the coupled cylinder.
pub struct CylinderRun(pub CoupledCylinder);

/// What the observers receive at an output time.
#[derive(Debug, Clone)]
pub struct CylinderFrame {
    pub t: f64,
    pub forces: CylinderForces,
    pub max_density_deviation: f64,
    /// `profile.csv` rows.
    pub field: Vec<Vec<f64>>,
    /// `wake.csv` rows.
    pub wake: Vec<Vec<f64>>,
}

fn sph_setup_error(e: SphError) -> RunError {
    use crate::scene::SceneError;
    match e {
        SphError::TimeStepTooLarge { requested, limit, limiting } => SceneError::range(
            "sph.dt",
            requested,
            &format!(
                "dt ≤ the SPH stability limit {limit:.6e} R/U (the {limiting} limit), or set [sph] allow_unstable_dt = true to run anyway"
            ),
        )
        .into(),
        e => RunError::SphSetup(e),
    }
}

/// The checks that need the SPH set-up (an explicit `sph.dt` against the stability limit).
pub fn preflight(scene: &CylinderScene) -> Result<(), RunError> {
    crate::sph::CylinderSim::new(&sph_config(scene)).map_err(sph_setup_error)?;
    Ok(())
}

impl CylinderRun {
    /// Build the run a scene asks for.
    pub fn new(scene: &CylinderScene) -> Result<Self, RunError> {
        let polymer = match (&scene.polymer, scene.wi) {
            (Some(p), Some(wi)) => Some((p, wi)),
            _ => None,
        };
        Ok(CylinderRun(
            CoupledCylinder::new(&sph_config(scene), polymer).map_err(sph_setup_error)?,
        ))
    }

    fn polymer_stress(&self) -> Option<Vec<[f64; 3]>> {
        self.0
            .polymer
            .as_ref()
            .map(PolymerCoupling::stress_components)
    }

    /// The frame at the current time.
    pub fn frame(&mut self) -> Result<CylinderFrame, RunError> {
        let sim = &mut self.0.sim;
        let forces = sim.forces().map_err(RunError::SphSetup)?;
        let max_density_deviation = sim.max_density_deviation();
        let tau = self.polymer_stress();
        let sim = &self.0.sim;
        let sys = sim.system();
        let p = sys.particles();
        let n = p.fluid_count();
        let cfg = sim.config();
        let lx = sys.lx();
        let h2 = 2.0 * cfg.half_width();
        // the binned field
        let (nbx, nby) = (
            (lx / FIELD_BIN).ceil() as usize,
            (h2 / FIELD_BIN).ceil() as usize,
        );
        let width = if tau.is_some() { 6 } else { 3 };
        let mut sum = vec![0.0; nbx * nby * width];
        let mut count = vec![0usize; nbx * nby];
        for a in 0..n {
            let i = ((p.x()[a] / FIELD_BIN) as usize).min(nbx - 1);
            let j = ((p.y()[a].max(0.0) / FIELD_BIN) as usize).min(nby - 1);
            let k = j * nbx + i;
            count[k] += 1;
            let s = &mut sum[k * width..(k + 1) * width];
            s[0] += p.vx()[a];
            s[1] += p.vy()[a];
            s[2] += p.p()[a];
            if let Some(t) = &tau {
                s[3] += t[a][0];
                s[4] += t[a][1];
                s[5] += t[a][2];
            }
        }
        let mut field = Vec::new();
        for j in 0..nby {
            for i in 0..nbx {
                let k = j * nbx + i;
                if count[k] == 0 {
                    continue;
                }
                let c = count[k] as f64;
                let mut row = vec![
                    sim.time(),
                    (i as f64 + 0.5) * FIELD_BIN,
                    (j as f64 + 0.5) * FIELD_BIN,
                    c,
                ];
                row.extend(sum[k * width..(k + 1) * width].iter().map(|v| v / c));
                field.push(row);
            }
        }
        // the wake centreline: Shepard interpolation
        let kernel = sys.kernel();
        let shape = sys.walls().shape(CYLINDER);
        let yc = cfg.half_width();
        let mut wake = Vec::new();
        let samples = (lx / WAKE_SPACING).round() as usize;
        for s in 0..samples {
            let x = (s as f64 + 0.5) * WAKE_SPACING;
            if shape.signed_distance([x, yc]) <= 0.0 {
                continue;
            }
            let mut acc = [0.0; 7];
            for a in 0..n {
                let mut dx = p.x()[a] - x;
                dx -= lx * (dx / lx).round();
                let dy = p.y()[a] - yc;
                let r = (dx * dx + dy * dy).sqrt();
                if r >= kernel.radius {
                    continue;
                }
                let w = kernel.value(r) * p.mass()[a] / p.rho()[a];
                acc[0] += w;
                acc[1] += w * p.vx()[a];
                acc[2] += w * p.vy()[a];
                acc[3] += w * p.p()[a];
                if let Some(t) = &tau {
                    acc[4] += w * t[a][0];
                    acc[5] += w * t[a][1];
                    acc[6] += w * t[a][2];
                }
            }
            if acc[0] <= 0.0 {
                continue;
            }
            let mut row = vec![sim.time(), x];
            row.extend(acc[1..width + 1].iter().map(|v| v / acc[0]));
            wake.push(row);
        }
        Ok(CylinderFrame {
            t: sim.time(),
            forces,
            max_density_deviation,
            field,
            wake,
        })
    }
}

impl Solver for CylinderRun {
    type State = <CoupledCylinder as Solver>::State;
    type Error = RunError;
    type RestoreError = crate::coupling::channel::CoupledRestoreError;
    fn time(&self) -> f64 {
        self.0.sim.time()
    }
    fn dt(&self) -> f64 {
        self.0.sim.dt()
    }
    fn steps(&self) -> u64 {
        self.0.sim.step_count()
    }
    fn step(&mut self) -> Result<(), RunError> {
        Ok(self.0.step()?)
    }
    fn state(&self) -> Self::State {
        Solver::state(&self.0)
    }
    fn restore(&mut self, s: Self::State) -> Result<(), Self::RestoreError> {
        Solver::restore(&mut self.0, s)
    }
}

impl Driven for CylinderRun {
    type Frame = CylinderFrame;
    type Context = ();
    fn name(&self) -> &'static str {
        "cylinder_sph"
    }
    fn frame(&mut self, _: &()) -> CylinderFrame {
        match CylinderRun::frame(self) {
            Ok(f) => f,
            Err(_) => CylinderFrame {
                t: self.0.sim.time(),
                forces: CylinderForces {
                    drag: f64::NAN,
                    lift: f64::NAN,
                    parts: Default::default(),
                    mean_velocity: f64::NAN,
                    body_force: f64::NAN,
                },
                max_density_deviation: f64::NAN,
                field: vec![],
                wake: vec![],
            },
        }
    }
    /// No non-finite drag or lift reaches the output, and the lift stays below
    /// [`LIFT_LIMIT`] × |K|.
    fn check(&self, f: &CylinderFrame) -> Result<(), RunError> {
        let fc = &f.forces;
        let step = self.0.sim.step_count();
        for (quantity, value) in [
            ("drag", fc.drag),
            ("lift", fc.lift),
            ("mean_velocity", fc.mean_velocity),
        ] {
            if !value.is_finite() {
                return Err(RunError::CylinderUnstable {
                    step,
                    t: f.t,
                    what: format!("{quantity} = {value}"),
                });
            }
        }
        if fc.lift.abs() > LIFT_LIMIT * fc.drag.abs() {
            return Err(RunError::CylinderUnstable {
                step,
                t: f.t,
                what: format!(
                    "|lift| = {:.4e} exceeds {LIFT_LIMIT} × |drag| = {:.4e} (the symmetric flow has no lift)",
                    fc.lift.abs(),
                    LIFT_LIMIT * fc.drag.abs()
                ),
            });
        }
        Ok(())
    }
    fn mean_sweeps(&self) -> f64 {
        self.0
            .polymer
            .as_ref()
            .map(|p| p.sweeps.mean())
            .unwrap_or(0.0)
    }
}

/// `history.csv` columns.
pub fn history_header() -> Vec<String> {
    [
        "t",
        "drag",
        "lift",
        "mean_velocity",
        "body_force",
        "drag_pressure",
        "drag_viscous",
        "drag_polymer",
        "max_density_deviation",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn history_row(f: &CylinderFrame) -> Vec<Vec<f64>> {
    let c = &f.forces;
    vec![vec![
        f.t,
        c.drag,
        c.lift,
        c.mean_velocity,
        c.body_force,
        c.parts.pressure[0],
        c.parts.viscous[0],
        c.parts.polymer[0],
        f.max_density_deviation,
    ]]
}

fn with_tau(mut h: Vec<&str>, polymer: bool) -> Vec<String> {
    if polymer {
        h.extend(["tau_p_xx", "tau_p_yy", "tau_p_xy"]);
    }
    h.iter().map(|s| s.to_string()).collect()
}

/// `profile.csv` columns.
pub fn profile_header(polymer: bool) -> Vec<String> {
    with_tau(vec!["t", "x", "y", "count", "u", "v", "p"], polymer)
}

/// `wake.csv` columns.
pub fn wake_header(polymer: bool) -> Vec<String> {
    with_tau(vec!["t", "x", "u", "v", "p"], polymer)
}

fn tables<'a>(polymer: bool) -> [(&'static str, TableSpec<'a, CylinderFrame>); 3] {
    [
        ("history.csv", TableSpec::new(history_header(), history_row)),
        (
            "profile.csv",
            TableSpec::new(profile_header(polymer), |f: &CylinderFrame| f.field.clone()),
        ),
        (
            "wake.csv",
            TableSpec::new(wake_header(polymer), |f: &CylinderFrame| f.wake.clone()),
        ),
    ]
}

fn announce(scene: &CylinderScene, run: &CylinderRun, monitor: &mut dyn Monitor) {
    let sim = &run.0.sim;
    let l = sim.limits();
    monitor.message(&format!(
        "SPH cylinder: {} fluid particles, h = {:.5} R, c = {:.4} U, dt limits CFL {:.3e} viscous {:.3e} body {:.3e}; dt = {:.3e} R/U ({} limit); controller G₀ = {:.5}, τ_i = {:.4} R/U",
        sim.fluid_count(),
        l.h,
        l.sound_speed,
        l.cfl,
        l.viscous,
        l.body_force,
        l.dt,
        l.limiting(),
        sim.controller().feed_forward,
        sim.controller().integral_time,
    ));
    if let Some(w) = sim.dt_warning() {
        monitor.message(&format!(
            "warning: {}",
            w.strip_prefix("warning: ").unwrap_or(w)
        ));
    }
    if let (Some(p), Some(wi)) = (&scene.polymer, scene.wi) {
        monitor.message(&format!(
            "polymer: M = {}, {:?}, Wi = {wi}, β = {}, G_p = {:.6} η₀U/R",
            p.beads,
            p.spring,
            scene.beta,
            stress_prefactor(p, wi, scene.beta)
        ));
    }
}

fn schedule(scene: &CylinderScene) -> Schedule {
    Schedule::Time {
        interval: scene.output_interval,
        t_end: scene.t_end,
    }
}

/// VTU particle snapshots.
struct VtuObserver {
    dir: PathBuf,
}

impl Observer<CylinderRun> for VtuObserver {
    fn observe(&mut self, s: &Sample<'_, CylinderRun>) -> Result<(), RunError> {
        let c = &s.solver.0;
        let k = s.index as usize;
        crate::output::vtk::write_snapshot(
            &self.dir,
            k,
            c.sim.time(),
            c.sim.system().particles(),
            c.sim.fluid_count(),
            c.polymer.is_some(),
        )
        .map_err(|e| RunError::io(self.dir.join(crate::output::vtk::snapshot_name(k)), e))?;
        Ok(())
    }
    fn files(&self) -> Vec<PathBuf> {
        vec![
            self.dir.join("particles_*.vtu"),
            self.dir.join(crate::output::vtk::COLLECTION_FILE),
        ]
    }
}

/// Run a cylinder scene, writing its CSVs into `out_dir`.
pub fn run_with(
    scene: &CylinderScene,
    out_dir: &Path,
    monitor: &mut dyn Monitor,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let started = Instant::now();
    let mut run = CylinderRun::new(scene)?;
    announce(scene, &run, monitor);
    std::fs::create_dir_all(out_dir).map_err(|e| RunError::io(out_dir, e))?;
    let sig = scene.significant_figures;
    let [a, b, c] = tables(scene.polymer.is_some());
    let mut obs_a = CsvObserver::new(out_dir.join(a.0), a.1, sig);
    let mut obs_b = CsvObserver::new(out_dir.join(b.0), b.1, sig);
    let mut obs_c = CsvObserver::new(out_dir.join(c.0), c.1, sig);
    let mut vtu = VtuObserver {
        dir: out_dir.to_path_buf(),
    };
    let mut observers: Vec<&mut dyn Observer<CylinderRun>> =
        vec![&mut obs_a, &mut obs_b, &mut obs_c];
    if scene.vtk {
        observers.push(&mut vtu);
    }
    let plan = Plan::in_dir(schedule(scene), out_dir, &scene.fingerprint, opts, started);
    let summary = drive(&mut run, &(), plan, &mut observers, monitor)?;
    drop(observers);
    if let Ok(h) = CsvTable::read(&out_dir.join("history.csv")) {
        if let Some(d) = drag_average(&h) {
            monitor.message(&d.to_string());
        }
    }
    Ok(summary)
}

/// The tables of a cylinder run kept in memory.
#[derive(Debug, Clone, Default)]
pub struct CylinderTables {
    pub history: CsvTable,
    pub profile: CsvTable,
    pub wake: CsvTable,
}

/// Run a cylinder scene in memory (rows rounded as the files would be).
pub fn collect(
    scene: &CylinderScene,
    monitor: &mut dyn Monitor,
) -> (Result<RunSummary, RunError>, CylinderTables) {
    let started = Instant::now();
    let mut run = match CylinderRun::new(scene) {
        Ok(r) => r,
        Err(e) => return (Err(e), CylinderTables::default()),
    };
    announce(scene, &run, monitor);
    let round = Some(scene.significant_figures);
    let [a, b, c] = tables(scene.polymer.is_some());
    let mut obs_a = Collector::new(a.0, a.1, round);
    let mut obs_b = Collector::new(b.0, b.1, round);
    let mut obs_c = Collector::new(c.0, c.1, round);
    let mut observers: Vec<&mut dyn Observer<CylinderRun>> =
        vec![&mut obs_a, &mut obs_b, &mut obs_c];
    let plan = Plan::in_memory(schedule(scene), started);
    let res = drive(&mut run, &(), plan, &mut observers, monitor);
    drop(observers);
    (
        res,
        CylinderTables {
            history: obs_a.into_table(),
            profile: obs_b.into_table(),
            wake: obs_c.into_table(),
        },
    )
}

/// The time-averaged drag over the last half of a run with its batch-means SE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragAverage {
    /// Mean K over the rows with `t ≥ t_last/2`.
    pub mean: f64,
    /// Batch-means standard error (8 batches; 0 if fewer than 8 rows).
    pub se: f64,
    /// Rows averaged.
    pub rows: usize,
    /// Start of the averaging window (R/U).
    pub from: f64,
}

impl std::fmt::Display for DragAverage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "drag K = {:.5} ± {:.2e} (time average over t ≥ {:.4} R/U, {} rows, batch-means SE of 8 batches)",
            self.mean, self.se, self.from, self.rows
        )
    }
}

/// [`DragAverage`] of a `history.csv` table (None without a `drag` column or rows).
pub fn drag_average(h: &CsvTable) -> Option<DragAverage> {
    let it = h.header.iter().position(|c| c == "t")?;
    let id = h.header.iter().position(|c| c == "drag")?;
    let t_last = h.rows.last()?[it];
    let from = 0.5 * t_last;
    let v: Vec<f64> = h
        .rows
        .iter()
        .filter(|r| r[it] >= from)
        .map(|r| r[id])
        .collect();
    if v.is_empty() {
        return None;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let batches = 8;
    let se = if v.len() >= batches {
        let per = v.len() / batches;
        let means: Vec<f64> = (0..batches)
            .map(|b| v[b * per..(b + 1) * per].iter().sum::<f64>() / per as f64)
            .collect();
        let m = means.iter().sum::<f64>() / batches as f64;
        let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (batches - 1) as f64;
        (var / batches as f64).sqrt()
    } else {
        0.0
    };
    Some(DragAverage {
        mean,
        se,
        rows: v.len(),
        from,
    })
}
