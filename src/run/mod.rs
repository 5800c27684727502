//! The drivers: a validated scene in, a solver stepped to `t_end`, frames to the observers.
//!
//! * [`driver`]: the one run loop every scene kind goes through (output schedule, stability
//!   hook, observers, checkpoint/resume, stop requests, progress) and the table observers
//!   (CSV file or in-memory collector).
//! * [`homogeneous`]: one material point in a prescribed flow (`history.csv`).
//! * [`channel`]: Couette / Poiseuille on SPH ([`crate::coupling::CoupledChannel`]) or the
//!   1-D solver (`profile.csv`, `history.csv`, VTU snapshots).
//! * [`check`]: `chainsph run --check` (what a run will cost, from a short calibration).
//!
//! Shared here: stop requests (SIGINT/SIGTERM), progress reporting, run summaries, the run
//! error type, and the checkpoint header with the scene fingerprint ([`read_checkpoint`]
//! refuses a checkpoint of another solver or of a scene whose physics changed).

pub mod channel;
pub mod check;
pub mod cylinder;
pub mod driver;
pub mod homogeneous;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::output::checkpoint::{self, CheckpointError};
use crate::scene::fingerprint::RESUME_FREE_KEYS;
use crate::scene::{Fingerprint, KeyChange};

static STOP: AtomicBool = AtomicBool::new(false);

/// Ask every running driver to stop cleanly after its current step.
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}

/// Whether a stop was requested.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

/// Clear a stop request (tests).
pub fn clear_stop() {
    STOP.store(false, Ordering::SeqCst);
}

/// Receives progress and messages from a driver (the CLI draws a progress bar).
pub trait Monitor {
    /// `done` of `total` steps finished.
    fn progress(&mut self, done: u64, total: u64);
    /// An informational line (parameters, warnings).
    fn message(&mut self, text: &str);
}

/// A monitor that discards everything.
pub struct Silent;
impl Monitor for Silent {
    fn progress(&mut self, _: u64, _: u64) {}
    fn message(&mut self, _: &str) {}
}

/// Options of a run beyond its scene.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Write `checkpoint.bin` at the first output row after every this much simulated time
    /// (scene time units).
    pub checkpoint_every: Option<f64>,
    /// Continue from `checkpoint.bin` in the output directory (rows written after the
    /// checkpoint are dropped and recomputed, so the result is byte-identical to an
    /// uninterrupted run).
    pub resume: bool,
}

/// File name of the checkpoint inside an output directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// File name of the scene copy inside an output directory (used by `--resume`).
pub const SCENE_FILE: &str = "scene.toml";

/// Why a run ended without error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Reached t_end.
    Completed,
    /// A stop was requested (signal); output is complete up to `t_reached`.
    Interrupted,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: u64,
    pub t_reached: f64,
    pub wall_seconds: f64,
    pub stop: StopReason,
    /// Mean corrector sweeps per chain-step (0 for Euler or Newtonian runs).
    pub mean_sweeps: f64,
    pub files: Vec<PathBuf>,
    /// What the stability monitor saw (SPH channel runs only).
    pub stability: Option<StabilityRecord>,
}

/// The largest deviations from the exact solution's symmetries that an SPH channel run saw
/// at its output times.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StabilityRecord {
    /// Largest bin-averaged transverse velocity |v| (U; zero in the exact solution).
    pub max_transverse_velocity: f64,
    /// Largest particle |ρ/ρ₀ − 1|.
    pub max_density_deviation: f64,
}

/// A run that failed; all output rows written before the failure are kept on disk.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("polymer integration failed at t = {t:.6} ({units}): {source}")]
    Polymer {
        t: f64,
        units: &'static str,
        source: crate::polymer::PolymerError,
    },
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
    #[error("{0}")]
    Checkpoint(#[from] CheckpointError),
    #[error(
        "unstable run stopped at step {step}, t = {t:.6} (L/U): the bin-averaged transverse velocity |v| = {value:.3e} U at y = {y:.5} (bin {bin}) exceeds sph.transverse_velocity_limit = {limit:e} U (zero in the exact channel flow; raise the limit in the scene to run on); fastest particle in the bin: particle {particle} at (x, y) = ({px:.5}, {py:.5}) with v_y = {pv:.3e} U; the output up to and including this time is kept"
    )]
    Unstable {
        step: u64,
        t: f64,
        bin: usize,
        y: f64,
        value: f64,
        limit: f64,
        particle: usize,
        px: f64,
        py: f64,
        pv: f64,
    },
    #[error(
        "cannot resume from {}: the scene changed since the checkpoint was written: {}; only {} may change on --resume",
        .path.display(),
        list_changes(.changes),
        RESUME_FREE_KEYS.join(", ")
    )]
    SceneChanged {
        path: PathBuf,
        changes: Vec<KeyChange>,
    },
    #[error("checkpoint {} does not match the scene", .path.display())]
    Restore {
        path: PathBuf,
        #[source]
        source: RestoreError,
    },
    #[error(transparent)]
    Coupled(#[from] crate::coupling::CoupledStepError),
    #[error("SPH set-up")]
    SphSetup(#[source] crate::sph::SphError),
    #[error(
        "unstable run stopped at step {step}, t = {t:.6} (L/U): {at}; the output up to the previous output time is complete"
    )]
    NonFinite { step: u64, t: f64, at: NonFiniteAt },
    #[error(
        "unstable cylinder run stopped at step {step}, t = {t:.6} (R/U): {what}; the output up to the previous output time is complete"
    )]
    CylinderUnstable { step: u64, t: f64, what: String },
}

/// Where a channel frame had a non-finite value (see [`RunError::NonFinite`]).
#[derive(Debug, Clone, PartialEq)]
pub enum NonFiniteAt {
    /// A wall shear stress column.
    Wall { quantity: &'static str, value: f64 },
    /// A cell of the 1-D solver.
    Cell {
        cell: usize,
        y: f64,
        quantity: &'static str,
        value: f64,
    },
    /// A profile bin of an SPH run, with the number of fluid particles in it and the fluid
    /// particle farthest outside the channel, if one is outside.
    Bin {
        bin: usize,
        y: f64,
        quantity: &'static str,
        value: f64,
        particles: usize,
        escaped: Option<EscapedParticle>,
    },
}

/// A fluid particle outside the channel: index, position, distance beyond the wall (L).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EscapedParticle {
    pub index: usize,
    pub x: f64,
    pub y: f64,
    pub distance: f64,
}

impl std::fmt::Display for NonFiniteAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NonFiniteAt::Wall { quantity, value } => write!(f, "non-finite {quantity} = {value}"),
            NonFiniteAt::Cell {
                cell,
                y,
                quantity,
                value,
            } => write!(
                f,
                "cell {cell} at y = {y:.5} has non-finite {quantity} = {value}"
            ),
            NonFiniteAt::Bin {
                bin,
                y,
                quantity,
                value,
                particles,
                escaped,
            } => {
                write!(
                    f,
                    "profile bin {bin} at y = {y:.5} has non-finite {quantity} = {value} ({particles} fluid particles in the bin)"
                )?;
                if let Some(e) = escaped {
                    write!(
                        f,
                        "; fluid particle {} at (x, y) = ({:.5}, {:.5}) is {:.4} L outside the channel (through a wall)",
                        e.index, e.x, e.y, e.distance
                    )?;
                }
                Ok(())
            }
        }
    }
}

fn list_changes(c: &[KeyChange]) -> String {
    c.iter()
        .map(|k| k.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a decoded checkpoint state cannot be put into the solver the scene builds.
#[derive(Debug, Error)]
pub enum RestoreError {
    #[error("it was written by the {found} solver, the scene runs the {expected} solver")]
    Solver {
        found: String,
        expected: &'static str,
    },
    #[error(transparent)]
    Polymer(#[from] crate::polymer::snapshot::ShapeMismatch),
    #[error(transparent)]
    Sph(#[from] crate::sph::SphError),
    #[error(transparent)]
    Coupled(#[from] crate::coupling::channel::CoupledRestoreError),
}

/// What every checkpoint holds besides the solver state (the envelope is
/// [`crate::output::checkpoint`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    /// The solver that wrote it (`"homogeneous"`, `"channel_1d"`, `"channel_sph"`).
    pub solver: String,
    /// The scene's fingerprint when it was written.
    pub fingerprint: Fingerprint,
    /// Byte lengths of the driver's output files at the checkpoint (in the driver's order);
    /// on resume the files are truncated to them.
    pub file_lengths: Vec<u64>,
    /// Index of the next output row.
    pub next_output: u64,
}

/// Write a checkpoint (atomically).
pub fn write_checkpoint<S: Serialize>(
    path: &Path,
    header: &CheckpointHeader,
    state: &S,
) -> Result<(), RunError> {
    Ok(checkpoint::save(path, header, state)?)
}

/// Read a checkpoint for a scene with fingerprint `now` run by `solver`: refuses another
/// solver's checkpoint and one whose scene fingerprint differs (naming the changed keys),
/// then decodes the state.
pub fn read_checkpoint<S: DeserializeOwned>(
    path: &Path,
    solver: &'static str,
    now: &Fingerprint,
) -> Result<(CheckpointHeader, S), RunError> {
    let opened = checkpoint::open::<CheckpointHeader>(path)?;
    let h = &opened.header;
    if h.solver != solver {
        return Err(RunError::Restore {
            path: path.to_path_buf(),
            source: RestoreError::Solver {
                found: h.solver.clone(),
                expected: solver,
            },
        });
    }
    let changes = h.fingerprint.changes(now);
    if !changes.is_empty() {
        return Err(RunError::SceneChanged {
            path: path.to_path_buf(),
            changes,
        });
    }
    let state = opened.state::<S>()?;
    Ok((opened.header, state))
}

/// Truncate an output file to its length at the checkpoint.
pub fn truncate_output(path: &Path, len: u64) -> Result<(), RunError> {
    checkpoint::truncate(path, len).map_err(|e| RunError::io(path, e))
}

impl RunError {
    /// Wrap an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RunError::Io {
            path: path.into(),
            source,
        }
    }
}
