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
use crate::run::{
    read_checkpoint, stop_requested, truncate_output, write_checkpoint, CheckpointHeader, Monitor,
    RestoreError, RunError, RunSummary, StopReason,
};
use crate::scene::Fingerprint;

/// A solver the driver can run: a [`Solver`] that also produces output frames.
pub trait Driven: Solver<Error = RunError> {
    /// What observers receive at an output time.
    type Frame;
    /// The solver's name in checkpoints and messages (`"homogeneous"`, `"channel_1d"`,
    /// `"channel_sph"`).
    fn name(&self) -> &'static str;
    /// The frame at the current time (called once per output time, in order).
    fn frame(&mut self) -> Self::Frame;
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

/// Take a frame, check it, hand it to every observer in order.
fn emit<S: Driven>(
    solver: &mut S,
    index: u64,
    observers: &mut [&mut dyn Observer<S>],
) -> Result<(), RunError> {
    let frame = solver.frame();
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
/// frame to `observers` in order. A fresh run starts with frame 0 (the initial state); a
/// resumed one continues after the checkpoint's last frame, so its files end up
/// byte-identical to an uninterrupted run's. The summary has no stability record
/// (the scene driver adds its monitor's).
pub fn drive<S: Driven>(
    solver: &mut S,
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
        emit(solver, 0, observers)?;
    }
    let total = schedule.total_steps(solver.dt());
    let every = ck.and_then(|c| c.every);
    let mut next_ckpt = every.map(|d| solver.time() + d);
    let mut stop = StopReason::Completed;
    while schedule.running(solver, eps) {
        solver.step()?;
        if schedule.due(solver, next, eps) {
            emit(solver, next, observers)?;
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

/// A result table of a run: its column names and the rows one frame adds.
pub struct TableSpec<'a, F> {
    pub header: Vec<String>,
    pub rows: Box<dyn Fn(&F) -> Vec<Vec<f64>> + 'a>,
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
