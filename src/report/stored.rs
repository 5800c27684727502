//! What `chainsph report --from DIR` needs to re-render a report without running anything:
//! the run information (`DIR/report.toml`: format, tier, date, commit, machine, case order)
//! and each case's whole outcome (`DIR/<case>/outcome.toml`: its texts, every check, every
//! table, every figure specification with its series data, the headline and the wall time).
//!
//! TOML because it is already the scene format, a user can read and edit it (restyle a
//! figure: change a title, a label, a log axis, drop a series), and it writes every f64 in
//! its shortest round-trip form, NaN and ±inf included, so a re-rendered report is the same
//! bytes as the first one (same markdown, same PNGs).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{ReportError, RunInfo};
use crate::verify::{Case, CaseOutcome, Tier};

/// Version of the stored layout; a report stored by another version is refused by name.
pub const STORED_FORMAT: u32 = 1;
/// File name of the run information in a report folder.
pub const REPORT_FILE: &str = "report.toml";
/// File name of a case's stored outcome in its folder.
pub const OUTCOME_FILE: &str = "outcome.toml";

#[derive(Debug, Serialize, Deserialize)]
struct StoredReport {
    format: u32,
    tier: Tier,
    info: RunInfo,
    /// Case folder names (file stems), in report order.
    cases: Vec<String>,
}

#[derive(Debug, Serialize, Deserialize)]
struct StoredCase {
    name: String,
    requirement: String,
    reference: String,
    tolerance: String,
    outcome: CaseOutcome,
}

fn not_runnable(_: Tier) -> CaseOutcome {
    panic!("a case loaded from a stored report is re-rendered, never run")
}

/// Store what a re-render needs into `dir` (next to the CSVs written by the report).
pub fn save(
    dir: &Path,
    stems: &[String],
    outcomes: &[(Case, CaseOutcome)],
    tier: Tier,
    info: &RunInfo,
) -> Result<(), ReportError> {
    for (stem, (c, o)) in stems.iter().zip(outcomes) {
        let sc = StoredCase {
            name: c.name.to_string(),
            requirement: c.requirement.to_string(),
            reference: c.reference.to_string(),
            tolerance: c.tolerance.to_string(),
            outcome: o.clone(),
        };
        write_toml(&dir.join(stem).join(OUTCOME_FILE), &sc)?;
    }
    let sr = StoredReport {
        format: STORED_FORMAT,
        tier,
        info: info.clone(),
        cases: stems.to_vec(),
    };
    write_toml(&dir.join(REPORT_FILE), &sr)
}

/// A report loaded from its folder: what `write_report_with` takes.
pub struct Loaded {
    pub outcomes: Vec<(Case, CaseOutcome)>,
    pub tier: Tier,
    pub info: RunInfo,
}

/// Load a report stored by [`save`] from `dir`.
///
/// The loaded cases carry their stored texts (requirement, reference, tolerance), so the
/// markdown is the one of the original run even if the case definitions have changed since.
/// (The texts are leaked to get the `&'static str` a [`Case`] holds: a few kB, once per
/// process.)
pub fn load(dir: &Path) -> Result<Loaded, ReportError> {
    let sr: StoredReport = read_toml(&dir.join(REPORT_FILE))?;
    if sr.format != STORED_FORMAT {
        return Err(ReportError::Format {
            path: dir.join(REPORT_FILE),
            found: sr.format,
            expected: STORED_FORMAT,
        });
    }
    let mut outcomes = Vec::with_capacity(sr.cases.len());
    for stem in &sr.cases {
        let sc: StoredCase = read_toml(&dir.join(stem).join(OUTCOME_FILE))?;
        let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
        let case = Case {
            name: leak(sc.name),
            requirement: leak(sc.requirement),
            reference: leak(sc.reference),
            tolerance: leak(sc.tolerance),
            run: not_runnable,
        };
        outcomes.push((case, sc.outcome));
    }
    Ok(Loaded {
        outcomes,
        tier: sr.tier,
        info: sr.info,
    })
}

fn write_toml<T: Serialize>(path: &Path, value: &T) -> Result<(), ReportError> {
    let text = toml::to_string(value).map_err(|source| ReportError::Store {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReportError::Read {
        path: PathBuf::from(path),
        source,
    })?;
    toml::from_str(&text).map_err(|source| ReportError::Load {
        path: path.to_path_buf(),
        source: Box::new(source),
    })
}
