//! The homogeneous-flow driver: one material point, a prescribed velocity gradient, no SPH.
//!
//! Time in λ_H. The fields start at equilibrium (exact sampling) and the flow starts at
//! t = 0⁺; with `flow_stop` it stops at that time (relaxation). Output: `history.csv`.

use std::path::Path;
use std::time::Instant;

use crate::coupling::Solver;
use crate::output::CsvTable;
use crate::polymer::observables::MolecularEstimate;
use crate::polymer::snapshot::{restore_control, restore_fields, ControlSnapshot, ShapeMismatch};
use crate::polymer::{
    observables, ChainIntegrator, ConfigFields, ControlVariate, Mat3, NoiseTable, SweepStats, ZERO3,
};
use crate::run::driver::{drive, Collector, CsvObserver, Driven, Plan, Schedule, TableSpec};
use crate::run::{Monitor, RunError, RunOptions, RunSummary};
use crate::scene::{FlowType, HomogeneousScene};

/// Column names of `history.csv`.
pub fn history_header(molecular: bool) -> Vec<String> {
    let mut h: Vec<String> = [
        "t",
        "tau_xx",
        "tau_yy",
        "tau_zz",
        "tau_xy",
        "tau_xy_se",
        "n1",
        "n1_se",
        "n2",
        "n2_se",
        "tau_xx_se",
        "tau_yy_se",
        "tau_zz_se",
        "q2",
        "q2_se",
        "mean_sweeps",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if molecular {
        h.extend(MolecularEstimate::COLUMNS.iter().map(|s| s.to_string()));
    }
    h
}

/// One `history.csv` row from the current fields.
pub fn history_row(
    scene: &HomogeneousScene,
    fields: &ConfigFields,
    t: f64,
    mean_sweeps: f64,
) -> Vec<f64> {
    history_row_cv(scene, fields, None, t, mean_sweeps)
}

/// One `history.csv` row; with a control variate the stress columns (and their SEs) are the
/// corrected estimates of [`ControlVariate::corrected_stress`]; molecular columns are not
/// corrected.
pub fn history_row_cv(
    scene: &HomogeneousScene,
    fields: &ConfigFields,
    control: Option<&ControlVariate>,
    t: f64,
    mean_sweeps: f64,
) -> Vec<f64> {
    let p = &scene.polymer;
    let (qx, qy, qz) = fields.point(0);
    let s = match control {
        Some(cv) => cv.corrected_stress(&p.spring, fields, 0),
        None => observables::stress(&p.spring, fields.springs, qx, qy, qz),
    };
    let mut row = vec![
        t,
        s.tau[0],
        s.tau[1],
        s.tau[2],
        s.tau[3],
        s.tau_se[3],
        s.n1,
        s.n1_se,
        s.n2,
        s.n2_se,
        s.tau_se[0],
        s.tau_se[1],
        s.tau_se[2],
        s.q2,
        s.q2_se,
        mean_sweeps,
    ];
    if scene.molecular {
        let m = observables::molecular(&p.spring, fields.springs, qx, qy, qz);
        row.extend_from_slice(&m.columns());
    }
    row
}

/// κ̂ on the step [t0, t0 + dt]: the flow is piecewise constant, switched on at 0⁺ and off at
/// `flow_stop` (a step boundary, checked by validation), so κⁿ = κⁿ⁺¹ = κ(step midpoint).
pub fn kappa_on_step(scene: &HomogeneousScene, t0: f64) -> Mat3 {
    let mid = t0 + 0.5 * scene.dt;
    match scene.flow_stop {
        Some(fs) if mid > fs => ZERO3,
        _ => scene.flow.kappa(scene.rate),
    }
}

/// Everything a homogeneous run evolves (used by the driver and by tests/benches).
pub struct HomogeneousState {
    pub fields: ConfigFields,
    pub noise: NoiseTable,
    pub step: u64,
    pub sweeps: crate::polymer::SweepStats,
    /// Control variate (`polymer.variance_reduction`), if any.
    pub control: Option<ControlVariate>,
}

impl HomogeneousState {
    /// Equilibrium start.
    pub fn new(scene: &HomogeneousScene) -> Self {
        let p = &scene.polymer;
        let integ = p.integrator();
        let fields = ConfigFields::equilibrium(1, p.fields, &integ.chain, &p.spring, p.seed);
        let noise = NoiseTable::new(p.fields, &integ.chain);
        let control = ControlVariate::new(p.variance_reduction, &integ, &fields);
        HomogeneousState {
            fields,
            noise,
            step: 0,
            sweeps: Default::default(),
            control,
        }
    }

    /// Advance one step.
    pub fn advance(
        &mut self,
        scene: &HomogeneousScene,
        integ: &crate::polymer::ChainIntegrator,
    ) -> Result<(), RunError> {
        let p = &scene.polymer;
        let t0 = self.step as f64 * scene.dt;
        let k = kappa_on_step(scene, t0);
        let err = |e| RunError::Polymer {
            t: t0,
            units: "λ_H",
            source: e,
        };
        let ctx = integ.context(&k, &k, scene.dt, self.step, 0).map_err(err)?;
        self.noise.fill(p.seed, self.step, scene.dt, &integ.chain);
        let st = integ
            .advance(
                &mut self.fields,
                std::slice::from_ref(&ctx),
                &self.noise,
                self.step,
            )
            .map_err(err)?;
        if let Some(cv) = self.control.as_mut() {
            cv.advance(&[k], &[k], scene.dt, &self.noise, self.step)
                .map_err(err)?;
        }
        self.sweeps = self.sweeps.merge(st);
        self.step += 1;
        Ok(())
    }
}

/// What a homogeneous checkpoint stores: the evolving part of [`HomogeneousState`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HomogeneousSnapshot {
    pub fields: ConfigFields,
    pub step: u64,
    pub sweeps: SweepStats,
    pub control: Option<ControlSnapshot>,
}

/// The solver's name in checkpoints.
const SOLVER: &str = "homogeneous";

/// A homogeneous scene's state with the scene and integrator it advances with: the
/// [`Solver`] the driver runs (time in λ_H).
pub struct HomogeneousRun<'a> {
    pub scene: &'a HomogeneousScene,
    pub integ: ChainIntegrator,
    pub state: HomogeneousState,
    /// Sweep counters at the last frame (the `mean_sweeps` column is the mean since then;
    /// a checkpoint follows a frame, so on resume it is the restored counters).
    sweeps_at_frame: SweepStats,
}

impl<'a> HomogeneousRun<'a> {
    /// Equilibrium start.
    pub fn new(scene: &'a HomogeneousScene) -> Self {
        HomogeneousRun {
            scene,
            integ: scene.polymer.integrator(),
            state: HomogeneousState::new(scene),
            sweeps_at_frame: SweepStats::default(),
        }
    }
}

impl Solver for HomogeneousRun<'_> {
    type State = HomogeneousSnapshot;
    type Error = RunError;
    type RestoreError = ShapeMismatch;

    fn time(&self) -> f64 {
        self.state.step as f64 * self.scene.dt
    }
    fn dt(&self) -> f64 {
        self.scene.dt
    }
    fn steps(&self) -> u64 {
        self.state.step
    }
    fn step(&mut self) -> Result<(), RunError> {
        self.state.advance(self.scene, &self.integ)
    }
    fn state(&self) -> HomogeneousSnapshot {
        let st = &self.state;
        HomogeneousSnapshot {
            fields: st.fields.clone(),
            step: st.step,
            sweeps: st.sweeps,
            control: st.control.as_ref().map(ControlSnapshot::of),
        }
    }
    fn restore(&mut self, s: HomogeneousSnapshot) -> Result<(), ShapeMismatch> {
        let st = &mut self.state;
        restore_fields(&mut st.fields, s.fields, "connector fields")?;
        restore_control(st.control.as_mut(), s.control)?;
        st.step = s.step;
        st.sweeps = s.sweeps;
        self.sweeps_at_frame = s.sweeps;
        Ok(())
    }
}

/// What a homogeneous run hands its observers at an output time.
#[derive(Debug, Clone, PartialEq)]
pub struct HomogeneousFrame {
    /// The `history.csv` row ([`history_header`] columns).
    pub row: Vec<f64>,
}

impl Driven for HomogeneousRun<'_> {
    type Frame = HomogeneousFrame;
    type Context = ();

    fn name(&self) -> &'static str {
        SOLVER
    }
    /// The history row at the current time; `mean_sweeps` is the mean over the chain-steps
    /// since the previous frame (0 at t = 0).
    fn frame(&mut self, _: &()) -> HomogeneousFrame {
        let now = self.state.sweeps;
        let window = SweepStats {
            chains: now.chains - self.sweeps_at_frame.chains,
            sweeps: now.sweeps - self.sweeps_at_frame.sweeps,
            max_sweeps: now.max_sweeps,
        };
        self.sweeps_at_frame = now;
        HomogeneousFrame {
            row: history_row_cv(
                self.scene,
                &self.state.fields,
                self.state.control.as_ref(),
                self.time(),
                window.mean(),
            ),
        }
    }
    fn mean_sweeps(&self) -> f64 {
        self.state.sweeps.mean()
    }
}

/// The `history.csv` table of a homogeneous scene.
fn history_table<'a>(scene: &HomogeneousScene) -> TableSpec<'a, HomogeneousFrame> {
    TableSpec::new(history_header(scene.molecular), |f: &HomogeneousFrame| {
        vec![f.row.clone()]
    })
}

/// The output schedule of a homogeneous scene (steps land on the output times).
fn schedule(scene: &HomogeneousScene) -> Schedule {
    Schedule::Steps {
        every: scene.output_every,
        total: scene.steps,
    }
}

/// Report the parameters (and warnings about them) to the monitor.
fn announce(scene: &HomogeneousScene, monitor: &mut dyn Monitor) {
    let p = &scene.polymer;
    monitor.message(&format!(
        "homogeneous {:?} at rate {} (λ_H units), M = {}, N_f = {}, {:?}, {} steps; C = (M²−1)/3·b/(b+5) = {:.6}, λ₁/λ_H = {:.6}",
        scene.flow,
        scene.rate,
        p.beads,
        p.fields,
        p.scheme,
        scene.steps,
        p.zero_shear_factor(),
        p.longest_relaxation()
    ));
    if scene.flow != FlowType::None
        && p.spring.is_hookean()
        && scene.flow != FlowType::Shear
        && scene.rate.abs() > 0.5 / p.longest_relaxation()
    {
        monitor.message("warning: Hookean chains are unbounded in extension above rate·λ₁ = 0.5 (coil-stretch); expect the run to diverge");
    }
    if p.variance_reduction != crate::polymer::VarianceReduction::None {
        monitor.message(&format!(
            "variance reduction: {} control variate (stress columns corrected, molecular columns not)",
            p.variance_reduction.key()
        ));
        if p.variance_reduction == crate::polymer::VarianceReduction::Hookean
            && scene.flow != FlowType::Shear
            && scene.flow != FlowType::None
            && scene.rate.abs() > 0.5 / p.longest_relaxation()
        {
            monitor.message("warning: the Hookean control fields are unbounded in extension above rate·λ₁ = 0.5; the control variate will diverge (use \"equilibrium\" or \"none\")");
        }
    }
}

/// Run a homogeneous scene, writing `out_dir/history.csv`.
pub fn run(
    scene: &HomogeneousScene,
    out_dir: &Path,
    monitor: &mut dyn Monitor,
) -> Result<RunSummary, RunError> {
    run_with(scene, out_dir, monitor, &RunOptions::default())
}

/// Run with checkpoint/resume options (see [`RunOptions`]).
pub fn run_with(
    scene: &HomogeneousScene,
    out_dir: &Path,
    monitor: &mut dyn Monitor,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let started = Instant::now();
    announce(scene, monitor);
    std::fs::create_dir_all(out_dir).map_err(|e| RunError::io(out_dir, e))?;
    let mut run = HomogeneousRun::new(scene);
    let mut history = CsvObserver::new(
        out_dir.join("history.csv"),
        history_table(scene),
        scene.significant_figures,
    );
    let plan = Plan::in_dir(schedule(scene), out_dir, &scene.fingerprint, opts, started);
    drive(&mut run, &(), plan, &mut [&mut history], monitor)
}

/// Run a homogeneous scene in memory: the summary (or the error) and the `history.csv`
/// table, rounded exactly as the file would be (`significant_figures`), so the values equal
/// those of [`run`]'s file read back with [`CsvTable::read`]. Rows taken before an error
/// are kept.
pub fn collect(
    scene: &HomogeneousScene,
    monitor: &mut dyn Monitor,
) -> (Result<RunSummary, RunError>, CsvTable) {
    let started = Instant::now();
    announce(scene, monitor);
    let mut run = HomogeneousRun::new(scene);
    let mut history = Collector::new(
        "history.csv",
        history_table(scene),
        Some(scene.significant_figures),
    );
    let plan = Plan::in_memory(schedule(scene), started);
    let res = drive(&mut run, &(), plan, &mut [&mut history], monitor);
    (res, history.into_table())
}
