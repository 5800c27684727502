//! Output: CSV at fixed significant figures (flushed row by row), and figures.

pub mod csv_out;
pub mod vtk;

pub use csv_out::{fmt_sig, CsvOut};
