//! Output: CSV at fixed significant figures (flushed row by row), VTU snapshots, checkpoint
//! files, and figures (specifications in [`plot`], PNG rendering in [`figures`]).

pub mod checkpoint;
pub mod csv_in;
pub mod csv_out;
pub mod figures;
pub mod plot;
pub mod run_figures;
pub mod vtk;

pub use csv_in::{CsvReadError, CsvTable};
pub use csv_out::{fmt_sig, CsvOut};
