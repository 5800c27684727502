//! A CSV writer for result tables: header row, values in scientific notation at a fixed
//! number of significant figures (so files are byte-stable and diff-friendly), flushed after
//! every row so that a stopped run keeps everything written before the stop.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Format `v` with `sig` significant figures in scientific notation (`1.234500000e-3`).
/// Non-finite values are written as `nan`/`inf`/`-inf`.
pub fn fmt_sig(v: f64, sig: usize) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else if v == 0.0 {
        // avoid "-0e0" differences between runs that produce ±0
        format!("{:.*e}", sig.saturating_sub(1), 0.0)
    } else {
        format!("{:.*e}", sig.saturating_sub(1), v)
    }
}

/// A result table being written.
pub struct CsvOut {
    w: csv::Writer<BufWriter<File>>,
    path: PathBuf,
    sig: usize,
    columns: usize,
}

impl CsvOut {
    /// Create (truncate) `path` and write the header.
    pub fn create(path: &Path, header: &[String], sig: usize) -> std::io::Result<Self> {
        let f = File::create(path)?;
        let mut w = csv::WriterBuilder::new().from_writer(BufWriter::new(f));
        w.write_record(header).map_err(std::io::Error::other)?;
        w.flush()?;
        Ok(CsvOut {
            w,
            path: path.to_path_buf(),
            sig,
            columns: header.len(),
        })
    }

    /// Open an existing file for appending (used on resume; no header is written).
    pub fn append(path: &Path, columns: usize, sig: usize) -> std::io::Result<Self> {
        let f = std::fs::OpenOptions::new().append(true).open(path)?;
        let w = csv::WriterBuilder::new().from_writer(BufWriter::new(f));
        Ok(CsvOut {
            w,
            path: path.to_path_buf(),
            sig,
            columns,
        })
    }

    /// Write one row of numbers and flush it to the file.
    pub fn row(&mut self, values: &[f64]) -> std::io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        let rec: Vec<String> = values.iter().map(|&v| fmt_sig(v, self.sig)).collect();
        self.w.write_record(&rec).map_err(std::io::Error::other)?;
        self.w.flush()
    }

    /// Bytes on disk so far (every row is flushed).
    pub fn bytes(&self) -> std::io::Result<u64> {
        Ok(std::fs::metadata(&self.path)?.len())
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
