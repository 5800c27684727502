//! The one run loop of every scene kind: a [`Driven`] solver stepped to the end of its
//! [`Schedule`], a frame taken at every output time, checked by the solver's stability hook
//! ([`Driven::check`]) and handed to the [`Observer`]s in order (history CSV, profile CSV,
//! VTU, the stability monitor, or an in-memory [`Collector`]); checkpoints after output rows,
//! resume (observers truncate their files to the checkpointed lengths and append), stop
//! requests and progress.
//!
//! Order of one output time: frame → [`Driven::check`] (refuses a frame with a non-finite
//! value before anything is written) → each observer in the order given; the first error
//! stops the run with every row written before it kept. An observer that stops the run (the
//! SPH transverse-velocity monitor) therefore keeps the frame in the observers before it and
//! not in those after it.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::coupling::Solver;
use crate::output::{fmt_sig, CsvOut, CsvTable};
use crate::parallel::on_pool;
use crate::run::{
    read_checkpoint, stop_requested, truncate_output, write_checkpoint, CheckpointHeader, Monitor,
    RestoreError, RunError, RunOptions, RunSummary, StopReason, CHECKPOINT_FILE,
};
use crate::scene::Fingerprint;

/// A solver the driver can run: a [`Solver`] that also produces output frames.
pub trait Driven: Solver<Error = RunError> {
    /// What observers receive at an output time.
    type Frame;
    /// What frames are sampled with besides the solver (the channel scene: bins, probes,
    /// molecular columns; `()` when the solver holds all it needs).
    type Context: ?Sized;
    /// The solver's name in checkpoints and messages (`"homogeneous"`, `"channel_1d"`,
    /// `"channel_sph"`).
    fn name(&self) -> &'static str;
    /// The frame at the current time (called once per output time, in order).
    fn frame(&mut self, ctx: &Self::Context) -> Self::Frame;
    /// Stability diagnosis of a frame before any observer sees it (default: none).
    fn check(&self, _frame: &Self::Frame) -> Result<(), RunError> {
        Ok(())
    }
    /// Mean corrector sweeps per chain-step over the run (0 without chains).
    fn mean_sweeps(&self) -> f64;
}

/// When output frames are taken (the initial state is always frame 0 of a fresh run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// Run `total` steps; a frame after every `every`-th step and after the last one
    /// (homogeneous scenes, whose steps land exactly on the output times).
    Steps { every: u64, total: u64 },
    /// Run until `t_end`; frame k when the time first reaches k·`interval` (steps are not
    /// shortened to land on it), and at `t_end` (channel scenes). Times are compared with a
    /// tolerance of 10⁻⁹ Δt.
    Time { interval: f64, t_end: f64 },
}

impl Schedule {
    fn running<S: Solver>(&self, s: &S, eps: f64) -> bool {
        match *self {
            Schedule::Steps { total, .. } => s.steps() < total,
            Schedule::Time { t_end, .. } => s.time() < t_end - eps,
        }
    }

    fn due<S: Solver>(&self, s: &S, next: u64, eps: f64) -> bool {
        match *self {
            Schedule::Steps { every, total } => {
                let step = s.steps();
                step.is_multiple_of(every) || step == total
            }
            Schedule::Time { interval, t_end } => {
                s.time() >= next as f64 * interval - eps || s.time() >= t_end - eps
            }
        }
    }

    /// The index of the next frame after one was taken at index `next`.
    fn after<S: Solver>(&self, s: &S, mut next: u64, eps: f64) -> u64 {
        match *self {
            Schedule::Steps { every, .. } => s.steps() / every + 1,
            Schedule::Time { interval, .. } => {
                while next as f64 * interval <= s.time() + eps {
                    next += 1;
                }
                next
            }
        }
    }

    /// `next_output` as the checkpoint header records it. (The step schedule's frames are
    /// keyed to the restored step count, so its value is informational: the last frame's
    /// index.)
    fn header_index<S: Solver>(&self, s: &S, next: u64) -> u64 {
        match *self {
            Schedule::Steps { every, .. } => s.steps() / every,
            Schedule::Time { .. } => next,
        }
    }

    fn total_steps(&self, dt: f64) -> u64 {
        match *self {
            Schedule::Steps { total, .. } => total,
            Schedule::Time { t_end, .. } => (t_end / dt).ceil() as u64,
        }
    }
}

/// A frame with its output index and the solver it came from (VTU snapshots and the
/// stability monitor read the particles).
pub struct Sample<'a, S: Driven> {
    /// Output index (VTU snapshot number).
    pub index: u64,
    pub solver: &'a S,
    pub frame: &'a S::Frame,
}

/// Receives the frames of a run.
pub trait Observer<S: Driven> {
    /// Whether the checkpoint records the length of this observer's file (appended to row
    /// by row; truncated to that length on resume).
    fn checkpointed(&self) -> bool {
        false
    }
    /// Start: `None` for a fresh run (create files, write headers), `Some(len)` on resume
    /// for a [`checkpointed`](Observer::checkpointed) observer (truncate to `len`, append).
    fn open(&mut self, _resume_at: Option<u64>) -> Result<(), RunError> {
        Ok(())
    }
    /// One frame.
    fn observe(&mut self, sample: &Sample<'_, S>) -> Result<(), RunError>;
    /// Current length of the checkpointed file (bytes).
    fn file_length(&self) -> Result<u64, RunError> {
        Ok(0)
    }
    /// The files (or file patterns) this observer writes, for the run summary.
    fn files(&self) -> Vec<PathBuf> {
        Vec::new()
    }
}

/// Where and how a run checkpoints.
pub struct Checkpoints<'a> {
    /// The checkpoint file.
    pub path: PathBuf,
    /// The scene's physics fingerprint (recorded; compared on resume).
    pub fingerprint: &'a Fingerprint,
    /// Checkpoint at the first output after every this much simulated time.
    pub every: Option<f64>,
    /// Continue from `path`.
    pub resume: bool,
}

/// What the driver needs besides the solver and the observers.
pub struct Plan<'a> {
    pub schedule: Schedule,
    /// `None`: neither checkpoints nor resume (in-memory runs).
    pub checkpoints: Option<Checkpoints<'a>>,
    /// When the run started (wall time in the summary).
    pub started: Instant,
}

impl<'a> Plan<'a> {
    /// A run writing into `out_dir`: checkpoints in `out_dir/checkpoint.bin` as `opts` ask.
    pub fn in_dir(
        schedule: Schedule,
        out_dir: &Path,
        fingerprint: &'a Fingerprint,
        opts: &RunOptions,
        started: Instant,
    ) -> Self {
        Plan {
            schedule,
            checkpoints: Some(Checkpoints {
                path: out_dir.join(CHECKPOINT_FILE),
                fingerprint,
                every: opts.checkpoint_every,
                resume: opts.resume,
            }),
            started,
        }
    }

    /// A run without checkpoints (in memory).
    pub fn in_memory(schedule: Schedule, started: Instant) -> Self {
        Plan {
            schedule,
            checkpoints: None,
            started,
        }
    }
}

/// Take a frame, check it, hand it to every observer in order.
fn emit<S: Driven>(
    solver: &mut S,
    ctx: &S::Context,
    index: u64,
    observers: &mut [&mut dyn Observer<S>],
) -> Result<(), RunError> {
    let frame = solver.frame(ctx);
    solver.check(&frame)?;
    let sample = Sample {
        index,
        solver: &*solver,
        frame: &frame,
    };
    for o in observers.iter_mut() {
        o.observe(&sample)?;
    }
    Ok(())
}

/// Restore `solver` and the observers from the checkpoint of `ck`; returns the next output
/// index.
fn resume<S: Driven>(
    solver: &mut S,
    ck: &Checkpoints<'_>,
    schedule: &Schedule,
    observers: &mut [&mut dyn Observer<S>],
    monitor: &mut dyn Monitor,
) -> Result<u64, RunError>
where
    S::RestoreError: Into<RestoreError>,
{
    let path = &ck.path;
    let (h, state) = read_checkpoint::<S::State>(path, solver.name(), ck.fingerprint)?;
    let expected = observers.iter().filter(|o| o.checkpointed()).count();
    if h.file_lengths.len() != expected {
        return Err(crate::output::checkpoint::CheckpointError::Mismatch {
            path: path.display().to_string(),
            what: format!(
                "{} output file lengths, expected {expected}",
                h.file_lengths.len()
            ),
        }
        .into());
    }
    solver.restore(state).map_err(|e| RunError::Restore {
        path: path.clone(),
        source: e.into(),
    })?;
    let mut lengths = h.file_lengths.iter().copied();
    for o in observers.iter_mut() {
        let at = if o.checkpointed() {
            lengths.next()
        } else {
            None
        };
        o.open(at)?;
    }
    monitor.message(&match schedule {
        Schedule::Steps { .. } => {
            format!("resumed from {} at step {}", path.display(), solver.steps())
        }
        Schedule::Time { .. } => {
            format!("resumed from {} at t = {}", path.display(), solver.time())
        }
    });
    Ok(h.next_output)
}

/// Run `solver` to the end of the plan's schedule (or a stop request), handing every output
/// frame (sampled with `ctx`) to `observers` in order. A fresh run starts with frame 0 (the initial state); a
/// resumed one continues after the checkpoint's last frame, so its files end up
/// byte-identical to an uninterrupted run's. The summary has no stability record
/// (the scene driver adds its monitor's).
pub fn drive<S: Driven + Send>(
    solver: &mut S,
    ctx: &S::Context,
    plan: Plan<'_>,
    observers: &mut [&mut dyn Observer<S>],
    monitor: &mut dyn Monitor,
) -> Result<RunSummary, RunError>
where
    S::RestoreError: Into<RestoreError>,
{
    let schedule = plan.schedule;
    let eps = 1e-9 * solver.dt();
    let ck = plan.checkpoints.as_ref();
    let mut next = 1u64;
    if let Some(ck) = ck.filter(|c| c.resume) {
        next = resume(solver, ck, &schedule, observers, monitor)?;
    } else {
        for o in observers.iter_mut() {
            o.open(None)?;
        }
        emit(solver, ctx, 0, observers)?;
    }
    let total = schedule.total_steps(solver.dt());
    let every = ck.and_then(|c| c.every);
    let mut next_ckpt = every.map(|d| solver.time() + d);
    let mut stop = StopReason::Completed;
    while schedule.running(solver, eps) {
        // the steps up to the next output time (or stop) on a pool worker: the step's
        // parallel loops then start there instead of each waking one (`on_pool`)
        let to_output = |solver: &mut S| -> Result<(), RunError> {
            loop {
                solver.step()?;
                if !schedule.running(solver, eps)
                    || schedule.due(solver, next, eps)
                    || stop_requested()
                {
                    return Ok(());
                }
            }
        };
        on_pool(|| to_output(solver))?;
        if schedule.due(solver, next, eps) {
            emit(solver, ctx, next, observers)?;
            next = schedule.after(solver, next, eps);
            monitor.progress(solver.steps(), total);
            if let (Some(nc), Some(every), Some(ck)) = (next_ckpt, every, ck) {
                if solver.time() >= nc - eps {
                    let header = CheckpointHeader {
                        solver: solver.name().into(),
                        fingerprint: ck.fingerprint.clone(),
                        file_lengths: observers
                            .iter()
                            .filter(|o| o.checkpointed())
                            .map(|o| o.file_length())
                            .collect::<Result<_, _>>()?,
                        next_output: schedule.header_index(solver, next),
                    };
                    write_checkpoint(&ck.path, &header, &solver.state())?;
                    next_ckpt = Some(solver.time() + every);
                }
            }
        }
        if stop_requested() {
            stop = StopReason::Interrupted;
            break;
        }
    }
    Ok(RunSummary {
        steps: solver.steps(),
        t_reached: solver.time(),
        wall_seconds: plan.started.elapsed().as_secs_f64(),
        stop,
        mean_sweeps: solver.mean_sweeps(),
        files: observers.iter().flat_map(|o| o.files()).collect(),
        stability: None,
    })
}

// ---------------------------------------------------------------------------------------
// Table observers: a CSV file or memory.
// ---------------------------------------------------------------------------------------

/// The rows one frame adds to a table.
pub type RowsOf<'a, F> = Box<dyn Fn(&F) -> Vec<Vec<f64>> + 'a>;

/// A result table of a run: its column names and the rows one frame adds.
pub struct TableSpec<'a, F> {
    pub header: Vec<String>,
    pub rows: RowsOf<'a, F>,
}

impl<'a, F> TableSpec<'a, F> {
    /// A table from its header and row function.
    pub fn new(header: Vec<String>, rows: impl Fn(&F) -> Vec<Vec<f64>> + 'a) -> Self {
        TableSpec {
            header,
            rows: Box::new(rows),
        }
    }
}

/// Writes a table to a CSV file ([`CsvOut`]: `sig` significant figures, flushed per row);
/// checkpointed.
pub struct CsvObserver<'a, F> {
    table: TableSpec<'a, F>,
    path: PathBuf,
    sig: usize,
    out: Option<CsvOut>,
}

impl<'a, F> CsvObserver<'a, F> {
    /// The table `table` at `path` (opened by the driver).
    pub fn new(path: PathBuf, table: TableSpec<'a, F>, sig: usize) -> Self {
        CsvObserver {
            table,
            path,
            sig,
            out: None,
        }
    }

    fn out(&self) -> &CsvOut {
        self.out.as_ref().expect("the driver opens observers first")
    }
}

impl<S: Driven<Frame = F>, F> Observer<S> for CsvObserver<'_, F> {
    fn checkpointed(&self) -> bool {
        true
    }
    fn open(&mut self, resume_at: Option<u64>) -> Result<(), RunError> {
        let path = &self.path;
        let out = match resume_at {
            None => CsvOut::create(path, &self.table.header, self.sig),
            Some(len) => {
                truncate_output(path, len)?;
                CsvOut::append(path, self.table.header.len(), self.sig)
            }
        };
        self.out = Some(out.map_err(|e| RunError::io(path, e))?);
        Ok(())
    }
    fn observe(&mut self, s: &Sample<'_, S>) -> Result<(), RunError> {
        let rows = (self.table.rows)(s.frame);
        let out = self.out.as_mut().expect("the driver opens observers first");
        for r in &rows {
            out.row(r).map_err(|e| RunError::io(&self.path, e))?;
        }
        Ok(())
    }
    fn file_length(&self) -> Result<u64, RunError> {
        self.out().bytes().map_err(|e| RunError::io(&self.path, e))
    }
    fn files(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }
}

/// Keeps a table in memory as a [`CsvTable`] (for verification cases, instead of writing a
/// CSV to a temporary directory and reading it back). With `round = Some(sig)` every value
/// is rounded exactly as [`CsvOut`] writes it and [`CsvTable::read`] reads it back
/// (`fmt_sig(v, sig)` parsed as f64), so the collected table equals the read-back file
/// value for value; with `None` the full f64 values are kept.
pub struct Collector<'a, F> {
    table: TableSpec<'a, F>,
    round: Option<usize>,
    /// The rows so far (`path` is the table's name, for messages).
    pub data: CsvTable,
}

impl<'a, F> Collector<'a, F> {
    /// Collect `table` under the name `name` (e.g. `"history.csv"`).
    pub fn new(name: &str, table: TableSpec<'a, F>, round: Option<usize>) -> Self {
        let data = CsvTable {
            path: Path::new(name).to_path_buf(),
            header: table.header.clone(),
            rows: Vec::new(),
        };
        Collector { table, round, data }
    }

    /// The collected table.
    pub fn into_table(self) -> CsvTable {
        self.data
    }
}

impl<S: Driven<Frame = F>, F> Observer<S> for Collector<'_, F> {
    fn observe(&mut self, s: &Sample<'_, S>) -> Result<(), RunError> {
        let mut rows = (self.table.rows)(s.frame);
        if let Some(sig) = self.round {
            for v in rows.iter_mut().flatten() {
                *v = fmt_sig(*v, sig)
                    .parse()
                    .expect("fmt_sig writes a number f64 parses");
            }
        }
        self.data.rows.extend(rows);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Silent;
    use crate::scene::{parse_scene, Scene};

    /// A solver whose time advances by `dt` per step and whose frame is its time.
    struct Clock {
        dt: f64,
        steps: u64,
    }

    impl Solver for Clock {
        type State = u64;
        type Error = RunError;
        type RestoreError = RestoreError;
        fn time(&self) -> f64 {
            self.steps as f64 * self.dt
        }
        fn dt(&self) -> f64 {
            self.dt
        }
        fn steps(&self) -> u64 {
            self.steps
        }
        fn step(&mut self) -> Result<(), RunError> {
            self.steps += 1;
            Ok(())
        }
        fn state(&self) -> u64 {
            self.steps
        }
        fn restore(&mut self, s: u64) -> Result<(), RestoreError> {
            self.steps = s;
            Ok(())
        }
    }

    impl Driven for Clock {
        type Frame = f64;
        type Context = ();
        fn name(&self) -> &'static str {
            "clock"
        }
        fn frame(&mut self, _: &()) -> f64 {
            self.time()
        }
        fn mean_sweeps(&self) -> f64 {
            0.0
        }
    }

    /// Records (index, step) of every frame.
    #[derive(Default)]
    struct Seen(Vec<(u64, u64)>);
    impl Observer<Clock> for Seen {
        fn observe(&mut self, s: &Sample<'_, Clock>) -> Result<(), RunError> {
            self.0.push((s.index, s.solver.steps()));
            Ok(())
        }
    }

    fn frames(dt: f64, schedule: Schedule) -> Vec<(u64, u64)> {
        let mut clock = Clock { dt, steps: 0 };
        let mut seen = Seen::default();
        let plan = Plan::in_memory(schedule, Instant::now());
        drive(&mut clock, &(), plan, &mut [&mut seen], &mut Silent).expect("clock run");
        seen.0
    }

    /// Time schedule with steps longer than the interval: a frame at the first step at or
    /// past each multiple of the interval, the index skipping the multiples a frame's time
    /// already passed, and one at t_end (the last step overshoots 1.0 to 1.2).
    #[test]
    fn time_schedule_frames_skip_jumped_intervals() {
        let f = frames(
            0.3,
            Schedule::Time {
                interval: 0.2,
                t_end: 1.0,
            },
        );
        // t = 0 (k 0); 0.3 ≥ 0.2 (k 1); 0.6 ≥ 0.4 (k 2, which also covers 0.6, so k 3 is
        // skipped); 0.9 ≥ 0.8 (k 4); 1.2 ≥ t_end (k 5)
        assert_eq!(f, vec![(0, 0), (1, 1), (2, 2), (4, 3), (5, 4)]);
    }

    /// Step schedule: every `every` steps and at the last step even off the cadence.
    #[test]
    fn step_schedule_frames_every_n_and_last() {
        let f = frames(0.1, Schedule::Steps { every: 3, total: 7 });
        let steps: Vec<u64> = f.iter().map(|x| x.1).collect();
        assert_eq!(steps, vec![0, 3, 6, 7]);
    }

    fn collect_equals_file(text: &str) {
        let dir = tempfile::tempdir().expect("temp dir");
        match parse_scene(text).expect("scene") {
            Scene::Homogeneous(h) => {
                crate::run::homogeneous::run(&h, dir.path(), &mut Silent).expect("run");
                let (res, mem) = crate::run::homogeneous::collect(&h, &mut Silent);
                res.expect("collect");
                let file = CsvTable::read(&dir.path().join("history.csv")).expect("read");
                assert!(!file.rows.is_empty(), "history.csv has rows");
                assert_eq!((&file.header, &file.rows), (&mem.header, &mem.rows));
            }
            Scene::Channel(c) => {
                crate::run::channel::run(&c, dir.path(), &mut Silent).expect("run");
                let (res, mem) = crate::run::channel::collect(&c, &mut Silent);
                res.expect("collect");
                for (name, t) in [("profile.csv", &mem.profile), ("history.csv", &mem.history)] {
                    let file = CsvTable::read(&dir.path().join(name)).expect("read");
                    assert!(!file.rows.is_empty(), "{name} has rows");
                    assert_eq!((&file.header, &file.rows), (&t.header, &t.rows), "{name}");
                }
            }
            Scene::Cylinder(c) => {
                crate::run::cylinder::run_with(&c, dir.path(), &mut Silent, &Default::default())
                    .expect("run");
                let (res, mem) = crate::run::cylinder::collect(&c, &mut Silent);
                res.expect("collect");
                for (name, t) in [
                    ("history.csv", &mem.history),
                    ("profile.csv", &mem.profile),
                    ("wake.csv", &mem.wake),
                ] {
                    let file = CsvTable::read(&dir.path().join(name)).expect("read");
                    assert!(!file.rows.is_empty(), "{name} has rows");
                    assert_eq!((&file.header, &file.rows), (&t.header, &t.rows), "{name}");
                }
            }
        }
    }

    /// The in-memory collector hands back exactly the values of the CSV file read back
    /// (bitwise f64 equality), for the homogeneous driver at 4 significant figures (so
    /// rounding matters: without it the test fails) with molecular columns.
    #[test]
    fn collector_equals_csv_read_back_homogeneous() {
        collect_equals_file(
            "[scene]\nkind = \"homogeneous\"\nflow = \"shear\"\nrate = 3.0\nt_end = 0.5\ndt = 0.01\noutput_interval = 0.05\n\n[polymer]\nspring = \"fene\"\nb = 20.0\nbeads = 3\nfields = 50\n\n[observables]\nmolecular = true\n\n[output]\nsignificant_figures = 4\n",
        );
    }

    /// The same for the 1-D channel driver (profile and history).
    #[test]
    fn collector_equals_csv_read_back_channel_1d() {
        collect_equals_file(
            "[scene]\nkind = \"poiseuille\"\nsolver = \"channel_1d\"\nt_end = 0.2\noutput_interval = 0.05\n\n[flow]\nre = 1.0\nwi = 0.5\nbeta = 0.5\n\n[sph]\nparticles_across = 10\n\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = 50\n\n[output]\nsignificant_figures = 5\n",
        );
    }
}
