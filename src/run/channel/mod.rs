//! The channel-flow driver (Couette / Poiseuille) for both solvers: SPH (coupled to the
//! configuration fields when the scene has a polymer) and the 1-D channel solver.
//!
//! Output (time in L/U, lengths in L, velocity in U, stress in η₀U/L, density in the units
//! of ρ₀ = Re, pressure in η₀U/L):
//! * `profile.csv`: one row per y-bin per output time: `t,y,u,v,rho,p` and, with a polymer,
//!   `tau_p_xx,tau_p_yy,tau_p_xy,tau_p_xy_se,n1,n1_se` (+ `stretch,orientation_angle,thickness`
//!   with `[observables] molecular = true`; angle in degrees).
//! * `history.csv`: one row per output time: `t`, the total wall shear stress
//!   (β u_y + τ_p,xy) at both walls, and the profile quantities at the probe heights
//!   (quadratic interpolation between bin centres, [`interp_weights`]), with suffix
//!   `_y<height>`.
//!
//! Output rows are written when the simulated time first reaches each multiple of
//! `output_interval` (SPH steps are not shortened to land on it: the `t` column is the
//! actual time), and flushed at once.
//!
//! Bin averages of τ_p over SPH particles: the fields are driven by shared noise (BCF
//! rule), so particle estimates in one bin are strongly correlated; the bin SE is the mean
//! of the particles' SEs (conservative), not divided by √(count).
//!
//! Files: `frame.rs` (profile data and CSV schema), `stability.rs` (frame check and the
//! transverse-velocity monitor); here the solver, its set-up from the scene, the observers'
//! list and the entry points ([`run_with`], [`collect`]).

mod frame;
mod stability;

pub use frame::{history_header, interp_weights, profile_header, qinterp, Frame};
pub use stability::StabilityMonitor;

use std::path::{Path, PathBuf};
use std::time::Instant;

use stability::check_frame;

use crate::channel1d::{Channel1d, Channel1dConfig, Channel1dState};
use crate::coupling::{
    stress_prefactor, CoupledChannel, CoupledChannelState, PolymerCoupling, Solver,
};
use crate::output::CsvTable;
use crate::run::driver::{
    drive, Collector, CsvObserver, Driven, Observer, Plan, Sample, Schedule, TableSpec,
};
use crate::run::{Monitor, RestoreError, RunError, RunOptions, RunSummary};
use crate::scene::{ChannelKind, ChannelScene, ChannelSolver, KernelChoice};
use crate::sph::channel::{ChannelConfig, ChannelSim};
use crate::sph::kernel::Kernel;
use crate::sph::ViscousLimit;

/// Per-point polymer output (τ in η₀U/L with SEs, and molecular info) for `points`.
fn point_polymer(pc: &PolymerCoupling, molecular: bool) -> (Vec<[f64; 6]>, Vec<[f64; 3]>) {
    use rayon::prelude::*;
    let g = pc.g_p;
    (0..pc.points())
        .into_par_iter()
        .map(|p| {
            let e = pc.estimate(p);
            let t = [
                g * e.tau[0],
                g * e.tau[1],
                g * e.tau[3],
                g * e.tau_se[3],
                g * e.n1,
                g * e.n1_se,
            ];
            let m = if molecular {
                // validation refuses molecular output for the conformation model
                pc.molecular(p).map_or([f64::NAN; 3], |m| {
                    [m.stretch, m.orientation_angle, m.thickness]
                })
            } else {
                [0.0; 3]
            };
            (t, m)
        })
        .unzip()
}

/// The SPH configuration a channel scene describes (G_p enters the sound speed).
pub fn sph_config(scene: &ChannelScene) -> ChannelConfig {
    let mut cfg = match scene.kind {
        ChannelKind::Couette => ChannelConfig::couette(scene.re, scene.particles_across),
        ChannelKind::Poiseuille => ChannelConfig::poiseuille(scene.re, scene.particles_across),
    };
    cfg.eta_s = scene.beta;
    cfg.kernel = match scene.kernel {
        KernelChoice::Quintic => Kernel::Quintic,
        KernelChoice::WendlandC2 => Kernel::WendlandC2,
    };
    if let Some(c) = scene.columns {
        cfg.columns = c;
    }
    cfg.dt = scene.dt;
    cfg.allow_unstable_dt = scene.allow_unstable_dt;
    cfg.density_error_limit = scene.density_error_limit;
    cfg.wall_tau = scene.wall_stress;
    cfg.background_pressure = scene.background_pressure;
    cfg.artificial_stress = scene.artificial_stress;
    cfg.viscosity = scene.viscosity;
    if let (Some(p), Some(wi)) = (&scene.polymer, scene.wi) {
        cfg.g_p = stress_prefactor(p, wi, scene.beta);
    }
    if scene.solvent_viscous_limit {
        let (modulus, substeps) = match &scene.polymer {
            // M − 1 springs, each with instantaneous modulus G_p near equilibrium.
            Some(p) => (cfg.g_p * (p.beads - 1) as f64, p.substeps),
            None => (0.0, 1),
        };
        cfg.viscous_limit = ViscousLimit::Solvent {
            eta_s: scene.beta,
            modulus,
            substeps,
        };
    }
    cfg
}

/// The 1-D channel configuration a channel scene describes (N = `particles_across` cells).
pub fn channel1d_config(scene: &ChannelScene) -> Channel1dConfig {
    Channel1dConfig {
        kind: scene.kind,
        cells: scene.particles_across,
        re: scene.re,
        beta: scene.beta,
        polymer: match (&scene.polymer, scene.wi) {
            (Some(p), Some(wi)) => Some((p.clone(), wi)),
            _ => None,
        },
        dt: scene.dt,
    }
}

/// A channel simulation of either kind, stepping and sampling frames. (One per run, never
/// in a hot container, so the size difference of the variants does not matter.)
#[allow(clippy::large_enum_variant)]
pub enum ChannelRun {
    Sph(Box<CoupledChannel>),
    OneD(Box<Channel1d>),
}

/// An SPH set-up error as a scene error when a scene key caused it (a `dt` above the stability
/// limit, too few columns), so the message names the key, the value and what is allowed.
fn sph_setup_error(e: crate::sph::SphError) -> RunError {
    use crate::scene::SceneError;
    use crate::sph::SphError;
    match e {
        SphError::TimeStepTooLarge { requested, limit, limiting } => SceneError::range(
            "sph.dt",
            requested,
            &format!(
                "dt ≤ the SPH stability limit {limit:.6e} L/U (the {limiting} limit), or set [sph] allow_unstable_dt = true to run anyway"
            ),
        )
        .into(),
        SphError::InvalidParameter { name: "columns", value, reason } => {
            SceneError::range("sph.columns", value, reason.trim_start_matches("must be ")).into()
        }
        e => RunError::SphSetup(e),
    }
}

/// The checks of a channel scene that need the SPH set-up (sound speed, smoothing length):
/// the stability limit on an explicit `sph.dt` and the minimum number of columns. Builds the
/// particle lattice only (no polymer fields); the CLI calls it before writing anything.
pub fn preflight(scene: &ChannelScene) -> Result<(), RunError> {
    if scene.solver == ChannelSolver::Sph {
        ChannelSim::new(&sph_config(scene)).map_err(sph_setup_error)?;
    }
    Ok(())
}

impl ChannelRun {
    /// Build the solver a scene asks for.
    pub fn new(scene: &ChannelScene) -> Result<Self, RunError> {
        match scene.solver {
            ChannelSolver::Channel1d => Ok(ChannelRun::OneD(Box::new(Channel1d::new(
                &channel1d_config(scene),
            )))),
            ChannelSolver::Sph => {
                let polymer = match (&scene.polymer, scene.wi) {
                    (Some(p), Some(wi)) => Some((p, wi)),
                    _ => None,
                };
                let c =
                    CoupledChannel::new(&sph_config(scene), polymer).map_err(sph_setup_error)?;
                Ok(ChannelRun::Sph(Box::new(c)))
            }
        }
    }

    /// The polymer coupling, if any.
    pub fn polymer(&self) -> Option<&PolymerCoupling> {
        match self {
            ChannelRun::Sph(c) => c.polymer.as_ref(),
            ChannelRun::OneD(c) => c.polymer.as_ref(),
        }
    }

    /// Sample a frame with `bins` bins (SPH) or at the cell centres (1-D).
    pub fn frame(&self, scene: &ChannelScene, bins: usize) -> Frame {
        let molecular = scene.molecular;
        match self {
            ChannelRun::OneD(c) => {
                let n = c.n;
                let y: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) * c.dy).collect();
                let (tau, mol) = match &c.polymer {
                    Some(pc) => point_polymer(pc, molecular),
                    None => (vec![], vec![]),
                };
                Frame {
                    t: c.t,
                    u: c.u_centres(),
                    v: vec![0.0; n],
                    rho: vec![c.re; n],
                    p: vec![0.0; n],
                    tau,
                    mol: if molecular { mol } else { vec![] },
                    wall: c.wall_shear_stress(),
                    y,
                }
            }
            ChannelRun::Sph(c) => {
                let (sim, polymer) = (&c.sim, &c.polymer);
                let rows = sim.profile(bins);
                let y: Vec<f64> = rows.iter().map(|r| r.y).collect();
                let u: Vec<f64> = rows.iter().map(|r| r.u).collect();
                let mut tau = vec![];
                let mut mol = vec![];
                if let Some(pc) = polymer {
                    let (pt, pm) = point_polymer(pc, molecular);
                    let ys = sim.particles().y();
                    let mut sum = vec![[0.0; 6]; bins];
                    let mut msum = vec![[0.0; 3]; bins];
                    let mut cnt = vec![0usize; bins];
                    for i in 0..pt.len() {
                        let b = ((ys[i] * bins as f64).floor().max(0.0) as usize).min(bins - 1);
                        cnt[b] += 1;
                        for k in 0..6 {
                            sum[b][k] += pt[i][k];
                        }
                        for k in 0..3 {
                            msum[b][k] += pm[i][k];
                        }
                    }
                    for b in 0..bins {
                        let c = cnt[b].max(1) as f64;
                        for k in 0..6 {
                            sum[b][k] /= c;
                        }
                        for k in 0..3 {
                            msum[b][k] /= c;
                        }
                    }
                    tau = sum;
                    if molecular {
                        mol = msum;
                    }
                }
                // wall stress: quadratic through the wall value and the first two bin centres
                let h = 1.0 / bins as f64;
                let top_u = match scene.kind {
                    ChannelKind::Couette => 1.0,
                    ChannelKind::Poiseuille => 0.0,
                };
                let nb = u.len();
                let (uy0, uy1, t0, t1) = if nb >= 2 {
                    let uy0 = (9.0 * u[0] - u[1]) / (3.0 * h);
                    let uy1 = (8.0 * top_u - 9.0 * u[nb - 1] + u[nb - 2]) / (3.0 * h);
                    let (t0, t1) = if tau.len() >= 2 {
                        (
                            1.5 * tau[0][2] - 0.5 * tau[1][2],
                            1.5 * tau[nb - 1][2] - 0.5 * tau[nb - 2][2],
                        )
                    } else {
                        (0.0, 0.0)
                    };
                    (uy0, uy1, t0, t1)
                } else {
                    (0.0, 0.0, 0.0, 0.0)
                };
                Frame {
                    t: sim.time(),
                    v: rows.iter().map(|r| r.v).collect(),
                    rho: rows.iter().map(|r| r.rho).collect(),
                    p: rows.iter().map(|r| r.p).collect(),
                    wall: (scene.beta * uy0 + t0, scene.beta * uy1 + t1),
                    tau,
                    mol,
                    y,
                    u,
                }
            }
        }
    }
}

/// The evolving state of a [`ChannelRun`] (serialisable: checkpoints).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[allow(clippy::large_enum_variant)]
pub enum ChannelState {
    OneD(Channel1dState),
    Sph(CoupledChannelState),
}

impl ChannelRun {
    /// The solver's name in checkpoints and messages.
    pub fn solver_name(&self) -> &'static str {
        match self {
            ChannelRun::OneD(_) => "channel_1d",
            ChannelRun::Sph { .. } => "channel_sph",
        }
    }
}

impl Solver for ChannelRun {
    type State = ChannelState;
    type Error = RunError;
    type RestoreError = RestoreError;

    /// Simulated time (L/U).
    fn time(&self) -> f64 {
        match self {
            ChannelRun::Sph(c) => c.sim.time(),
            ChannelRun::OneD(c) => c.t,
        }
    }

    /// Flow time step (L/U).
    fn dt(&self) -> f64 {
        match self {
            ChannelRun::Sph(c) => c.sim.dt(),
            ChannelRun::OneD(c) => c.dt,
        }
    }

    /// Steps taken.
    fn steps(&self) -> u64 {
        match self {
            ChannelRun::Sph(c) => c.sim.step_count(),
            ChannelRun::OneD(c) => c.steps,
        }
    }

    /// One flow step (and the polymer update it triggers).
    fn step(&mut self) -> Result<(), RunError> {
        match self {
            ChannelRun::OneD(c) => {
                let t = c.t;
                c.step().map_err(|source| RunError::Polymer {
                    t,
                    units: "L/U",
                    source,
                })
            }
            ChannelRun::Sph(c) => Ok(c.step()?),
        }
    }

    /// A copy of the evolving state.
    fn state(&self) -> ChannelState {
        match self {
            ChannelRun::OneD(c) => ChannelState::OneD(Solver::state(c.as_ref())),
            ChannelRun::Sph(c) => ChannelState::Sph(Solver::state(c.as_ref())),
        }
    }

    /// Continue from a state taken by [`Solver::state`] for the same scene.
    fn restore(&mut self, s: ChannelState) -> Result<(), RestoreError> {
        match (self, s) {
            (ChannelRun::OneD(c), ChannelState::OneD(s)) => Ok(Solver::restore(c.as_mut(), s)?),
            (ChannelRun::Sph(c), ChannelState::Sph(s)) => Ok(Solver::restore(c.as_mut(), s)?),
            (run, s) => Err(RestoreError::Solver {
                found: match s {
                    ChannelState::OneD(_) => "channel_1d",
                    ChannelState::Sph(_) => "channel_sph",
                }
                .into(),
                expected: run.solver_name(),
            }),
        }
    }
}

/// Profile bins of a channel scene's frames (SPH: `output.bins`; 1-D: the cells).
pub fn frame_bins(scene: &ChannelScene) -> usize {
    match scene.solver {
        ChannelSolver::Sph => scene.bins,
        ChannelSolver::Channel1d => scene.particles_across,
    }
}

impl Driven for ChannelRun {
    type Frame = Frame;
    type Context = ChannelScene;

    fn name(&self) -> &'static str {
        self.solver_name()
    }
    fn frame(&mut self, scene: &ChannelScene) -> Frame {
        ChannelRun::frame(self, scene, frame_bins(scene))
    }
    /// No non-finite value reaches the output (`stability::check_frame`).
    fn check(&self, f: &Frame) -> Result<(), RunError> {
        check_frame(self, f)
    }
    fn mean_sweeps(&self) -> f64 {
        self.polymer().map(|p| p.sweeps.mean()).unwrap_or(0.0)
    }
}

/// The `profile.csv` table (one row per bin per frame).
fn profile_table<'a>(scene: &ChannelScene) -> TableSpec<'a, Frame> {
    TableSpec::new(
        profile_header(scene.polymer.is_some(), scene.molecular),
        Frame::profile_rows,
    )
}

/// The `history.csv` table (one row per frame, probes interpolated).
fn history_table(scene: &ChannelScene) -> TableSpec<'_, Frame> {
    TableSpec::new(
        history_header(scene.polymer.is_some(), scene.molecular, &scene.probes),
        |f: &Frame| vec![f.history_row(&scene.probes)],
    )
}

/// The output schedule of a channel scene.
fn schedule(scene: &ChannelScene) -> Schedule {
    Schedule::Time {
        interval: scene.output_interval,
        t_end: scene.t_end,
    }
}

/// VTU particle snapshots of an SPH run (`particles_<index>.vtu` and the collection
/// `particles.pvd`).
pub struct VtuObserver {
    dir: PathBuf,
}

impl Observer<ChannelRun> for VtuObserver {
    fn observe(&mut self, s: &Sample<'_, ChannelRun>) -> Result<(), RunError> {
        let ChannelRun::Sph(c) = s.solver else {
            return Ok(());
        };
        let k = s.index as usize;
        crate::output::vtk::write_snapshot(
            &self.dir,
            k,
            c.sim.time(),
            c.sim.particles(),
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

/// Report the set-up (SPH limits, polymer parameters) to the monitor.
fn announce(scene: &ChannelScene, run: &ChannelRun, monitor: &mut dyn Monitor) {
    if let ChannelRun::Sph(c) = run {
        let sim = &c.sim;
        let l = sim.limits();
        monitor.message(&format!(
            "SPH: {} fluid particles, h = {:.5}, c = {:.4}, dt limits CFL {:.3e} viscous {:.3e} body {:.3e}; dt = {:.3e} ({} limit)",
            sim.fluid_count(),
            l.h,
            l.sound_speed,
            l.cfl,
            l.viscous,
            l.body_force,
            l.dt,
            l.limiting()
        ));
        if let Some(w) = sim.dt_warning() {
            monitor.message(&format!(
                "warning: {}",
                w.strip_prefix("warning: ").unwrap_or(w)
            ));
        }
    }
    if let (Some(p), Some(wi)) = (&scene.polymer, scene.wi) {
        let g = stress_prefactor(p, wi, scene.beta);
        let c = p.zero_shear_factor();
        monitor.message(&format!(
            "polymer: M = {}, {:?}, {}, {:?}, substeps {}; G_p = {:.6} η₀U/L, C = {:.6}, zero-shear η_p = {:.6} η₀, λ₁ = {:.6} L/U",
            p.beads,
            p.spring,
            match p.model {
                crate::polymer::PolymerModel::Fields => format!("N_f = {}", p.fields),
                crate::polymer::PolymerModel::Conformation =>
                    "model conformation (exact Oldroyd-B moments, no fields; SE columns 0)"
                        .to_string(),
            },
            p.scheme,
            p.substeps,
            g,
            c,
            g * wi * c,
            wi * p.longest_relaxation()
        ));
    }
}

/// Run a channel scene, writing `profile.csv` and `history.csv` into `out_dir`.
pub fn run(
    scene: &ChannelScene,
    out_dir: &Path,
    monitor: &mut dyn Monitor,
) -> Result<RunSummary, RunError> {
    run_with(scene, out_dir, monitor, &RunOptions::default())
}

/// Run with checkpoint/resume options (see [`RunOptions`]).
pub fn run_with(
    scene: &ChannelScene,
    out_dir: &Path,
    monitor: &mut dyn Monitor,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let started = Instant::now();
    let mut run = ChannelRun::new(scene)?;
    announce(scene, &run, monitor);
    std::fs::create_dir_all(out_dir).map_err(|e| RunError::io(out_dir, e))?;
    let sig = scene.significant_figures;
    let mut profile = CsvObserver::new(out_dir.join("profile.csv"), profile_table(scene), sig);
    let mut history = CsvObserver::new(out_dir.join("history.csv"), history_table(scene), sig);
    let sph = matches!(run, ChannelRun::Sph(_));
    let mut stability = StabilityMonitor::new(scene.transverse_velocity_limit);
    let mut vtu = VtuObserver {
        dir: out_dir.to_path_buf(),
    };
    let mut observers: Vec<&mut dyn Observer<ChannelRun>> = vec![&mut profile, &mut history];
    if sph {
        observers.push(&mut stability);
        if scene.vtk {
            observers.push(&mut vtu);
        }
    }
    let plan = Plan::in_dir(schedule(scene), out_dir, &scene.fingerprint, opts, started);
    let mut summary = drive(&mut run, scene, plan, &mut observers, monitor)?;
    drop(observers);
    if sph {
        summary.stability = Some(stability.record);
    }
    Ok(summary)
}

/// The tables of a channel run kept in memory (see [`collect`]).
#[derive(Debug, Clone, Default)]
pub struct ChannelTables {
    pub profile: CsvTable,
    pub history: CsvTable,
}

/// Run a channel scene in memory: the summary (or the error) and the `profile.csv` and
/// `history.csv` tables, rounded exactly as the files would be (`significant_figures`), so
/// the values equal those of [`run`]'s files read back with [`CsvTable::read`]. The SPH
/// stability monitor runs as in [`run`]; no VTU is written. Rows taken before an error are
/// kept.
pub fn collect(
    scene: &ChannelScene,
    monitor: &mut dyn Monitor,
) -> (Result<RunSummary, RunError>, ChannelTables) {
    let started = Instant::now();
    let mut run = match ChannelRun::new(scene) {
        Ok(r) => r,
        Err(e) => return (Err(e), ChannelTables::default()),
    };
    announce(scene, &run, monitor);
    let round = Some(scene.significant_figures);
    let mut profile = Collector::new("profile.csv", profile_table(scene), round);
    let mut history = Collector::new("history.csv", history_table(scene), round);
    let sph = matches!(run, ChannelRun::Sph(_));
    let mut stability = StabilityMonitor::new(scene.transverse_velocity_limit);
    let mut observers: Vec<&mut dyn Observer<ChannelRun>> = vec![&mut profile, &mut history];
    if sph {
        observers.push(&mut stability);
    }
    let plan = Plan::in_memory(schedule(scene), started);
    let mut res = drive(&mut run, scene, plan, &mut observers, monitor);
    drop(observers);
    if let (Ok(s), true) = (&mut res, sph) {
        s.stability = Some(stability.record);
    }
    (
        res,
        ChannelTables {
            profile: profile.into_table(),
            history: history.into_table(),
        },
    )
}
