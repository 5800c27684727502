//! Reading numeric CSV files back (the ones [`super::CsvOut`] writes, and the reference data):
//! one reader for the run figures, the verification cases and the tests.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why a CSV file could not be read as numbers.
#[derive(Debug, Error)]
pub enum CsvReadError {
    #[error("cannot read {}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
    #[error("{}, line {line}: not a number", .path.display())]
    Number {
        path: PathBuf,
        line: usize,
        #[source]
        source: std::num::ParseFloatError,
    },
    #[error("{} has no column {column:?}", .path.display())]
    Column { path: PathBuf, column: String },
}

/// A CSV file as named columns of numbers.
#[derive(Debug, Clone, Default)]
pub struct CsvTable {
    pub path: PathBuf,
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl CsvTable {
    /// Read a CSV with a header line and numeric rows (`NaN` and `inf` included). A last line
    /// cut short by a hard kill (fewer fields than the header) is skipped.
    pub fn read(path: &Path) -> Result<Self, CsvReadError> {
        let err = |source| CsvReadError::Read {
            path: path.to_path_buf(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .flexible(true)
            .from_path(path)
            .map_err(err)?;
        let header: Vec<String> = rdr
            .headers()
            .map_err(err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(err)?;
            if rec.len() != header.len() {
                continue;
            }
            let row: Result<Vec<f64>, _> = rec.iter().map(|v| v.trim().parse::<f64>()).collect();
            match row {
                Ok(r) => rows.push(r),
                Err(source) => {
                    return Err(CsvReadError::Number {
                        path: path.to_path_buf(),
                        line: rows.len() + 2,
                        source,
                    })
                }
            }
        }
        Ok(CsvTable {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Index of a column.
    pub fn index(&self, name: &str) -> Result<usize, CsvReadError> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| CsvReadError::Column {
                path: self.path.clone(),
                column: name.to_string(),
            })
    }

    /// Whether a column exists.
    pub fn has(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// One column.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, CsvReadError> {
        let i = self.index(name)?;
        Ok(self.rows.iter().map(|r| r[i]).collect())
    }

    /// One column; panics naming the file and the column if it is absent (for verification
    /// cases and tests, where a missing column is a bug).
    pub fn col(&self, name: &str) -> Vec<f64> {
        self.column(name).unwrap_or_else(|e| panic!("{e}"))
    }
}
