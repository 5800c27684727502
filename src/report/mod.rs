//! The verification report: turns the [`CaseOutcome`]s of a `chainsph verify` run into
//! evidence on disk.
//!
//! Layout of a report folder (default `reports/`):
//!
//! ```text
//! reports/
//!   index.md                 header (tier, UTC date, git commit, machine), the summary table
//!                            of every case, the speed–accuracy section (cases `tradeoff_*`),
//!                            then one section per case: requirement, reference, tolerance,
//!                            headline, a table of ALL checks, links to the CSVs, the figures
//!   <case>/checks.csv        every check: quantity, measured, reference, error, tolerance,
//!                            kind, pass (numbers at 7 significant figures)
//!   <case>/<table>.csv       one per `Table` (7 significant figures, `output::CsvOut`)
//!   <case>/<figure>.png      one per `Figure` (900×600, `output::figures::render_png`)
//!   <case>/outcome.toml      the case's whole outcome (texts, checks, tables, figure specs)
//!   report.toml              tier, date, commit, machine, case order
//! ```
//!
//! The two TOML files are what `chainsph report --from DIR` re-renders `index.md` and every
//! PNG from, without running a simulation ([`stored`], [`rerender`]), and what
//! `chainsph report --from DIR1 --from DIR2 … --out DIR` merges the shards of one verification
//! run from (cases run as separate jobs, [`merge`]).
//!
//! A figure that cannot be rendered (e.g. no positive data on a log axis) does not stop the
//! report: the failure is written into `index.md` in place of the image and returned in
//! [`ReportSummary::warnings`]. I/O errors do stop it ([`ReportError`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub mod stored;

use crate::output::figures::render_png;
use crate::output::{fmt_sig, CsvOut};
use crate::verify::{Case, CaseOutcome, Check, CheckKind, Tier};

/// Significant figures of every CSV value in a report.
pub const CSV_SIGNIFICANT_FIGURES: usize = 7;

/// Why a report could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Csv { path: PathBuf, source: csv::Error },
    #[error("cannot store the report data in {path}")]
    Store {
        path: PathBuf,
        #[source]
        source: toml::ser::Error,
    },
    #[error("cannot read {path} (is it a report folder written by `chainsph verify`?)")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot load the stored report data {path}")]
    Load {
        path: PathBuf,
        #[source]
        source: Box<toml::de::Error>,
    },
    #[error("{path} is stored format {found}; this chainsph reads format {expected}: re-run `chainsph verify`")]
    Format {
        path: PathBuf,
        found: u32,
        expected: u32,
    },
    #[error(
        "cannot merge {path}: its {what} is {other}, the first report's is {first} (merge only \
         reports of one commit and one tier)"
    )]
    Mixed {
        path: PathBuf,
        what: &'static str,
        first: String,
        other: String,
    },
    #[error("cannot merge {path}: case {case} is in an earlier report too")]
    Duplicate { path: PathBuf, case: String },
    #[error("nothing to merge: no report folder given")]
    NoReports,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ReportError + '_ {
    move |source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// What was written.
#[derive(Debug, Clone, Default)]
pub struct ReportSummary {
    /// Path of `index.md`.
    pub index: PathBuf,
    pub passed: usize,
    pub failed: usize,
    /// Non-fatal problems (figures that could not be rendered, malformed tables).
    pub warnings: Vec<String>,
}

/// The machine and version a report was produced on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// Seconds since the Unix epoch.
    pub unix_seconds: u64,
    /// `git rev-parse HEAD`, with " (uncommitted changes)" if the tree is dirty.
    pub git: Option<String>,
    /// Logical CPUs available (`nproc`).
    pub cpus: usize,
    /// CPU model from /proc/cpuinfo, if readable.
    pub cpu_model: Option<String>,
    /// Cases selected for the run that have not run (yet): `verify` rewrites the report after
    /// every case, so a run that is stopped keeps the finished cases and names the others.
    #[serde(default)]
    pub not_run: Vec<String>,
}

impl RunInfo {
    /// Gather the information of this process's machine and working tree.
    pub fn collect() -> Self {
        let unix_seconds = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let git_in = |dir: &Path| -> Option<String> {
            let out = std::process::Command::new("git")
                .arg("-C")
                .arg(dir)
                .args(["rev-parse", "HEAD"])
                .output()
                .ok()?;
            if !out.status.success() {
                return None;
            }
            let head = String::from_utf8_lossy(&out.stdout).trim().to_string();
            if head.is_empty() {
                return None;
            }
            let dirty = std::process::Command::new("git")
                .arg("-C")
                .arg(dir)
                .args(["status", "--porcelain", "--untracked-files=no"])
                .output()
                .ok()
                .map(|o| o.status.success() && !o.stdout.is_empty())
                .unwrap_or(false);
            Some(if dirty {
                format!("{head} (uncommitted changes)")
            } else {
                head
            })
        };
        let git = git_in(Path::new(".")).or_else(|| git_in(Path::new(env!("CARGO_MANIFEST_DIR"))));
        let cpus = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let cpu_model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        RunInfo {
            unix_seconds,
            git,
            cpus,
            cpu_model,
            not_run: Vec::new(),
        }
    }

    /// `YYYY-MM-DD HH:MM:SS UTC`.
    pub fn date(&self) -> String {
        utc_date(self.unix_seconds)
    }
}

/// Format seconds since the Unix epoch as `YYYY-MM-DD HH:MM:SS UTC` (proleptic Gregorian;
/// days-from-civil inverse of H. Hinnant).
pub fn utc_date(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Run a case and time it; a panic inside the case becomes a failed outcome (so a report
/// run continues past it) with the panic message in the headline.
pub fn run_case(case: &Case, tier: Tier) -> CaseOutcome {
    let t = Instant::now();
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| case.execute(tier)));
    match res {
        Ok(o) => o,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "non-string panic payload".into());
            CaseOutcome {
                checks: vec![Check::abs(
                    "case ran to completion (1 = yes)",
                    0.0,
                    1.0,
                    0.0,
                )],
                headline: format!("PANICKED: {}", one_line(&msg)),
                wall_seconds: t.elapsed().as_secs_f64(),
                ..Default::default()
            }
        }
    }
}

/// How much of its tolerance a check uses: |e|/tol (two-sided) or the signed excess toward
/// failure over tol (one-sided); ≤ 1 passes. Non-finite errors count as infinitely bad.
pub fn tolerance_used(c: &Check) -> f64 {
    let e = c.error();
    if !e.is_finite() || !c.tolerance.is_finite() {
        return f64::INFINITY;
    }
    let v = match c.kind {
        CheckKind::Abs => e.abs(),
        CheckKind::AtLeast => -e,
        CheckKind::AtMost => e,
    };
    if c.tolerance > 0.0 {
        v / c.tolerance
    } else if c.passed() {
        0.0
    } else {
        f64::INFINITY
    }
}

/// The check closest to (or furthest past) its tolerance.
pub fn worst_check(o: &CaseOutcome) -> Option<&Check> {
    o.checks.iter().max_by(|a, b| {
        tolerance_used(a)
            .partial_cmp(&tolerance_used(b))
            .unwrap_or(std::cmp::Ordering::Less)
    })
}

/// A file-name-safe stem (letters, digits, `_`, `-`, `.`; anything else becomes `_`).
pub fn file_stem(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if t.is_empty() || t.starts_with('.') {
        format!("_{t}")
    } else {
        t
    }
}

/// Markdown table-cell text: no newlines, `|` escaped.
fn cell(s: &str) -> String {
    one_line(s).replace('|', "\\|")
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A number for the markdown tables: 4 significant digits.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

fn criterion(c: &Check) -> &'static str {
    match c.kind {
        CheckKind::Abs => "\\|e\\| ≤ tol",
        CheckKind::AtLeast => "e ≥ −tol",
        CheckKind::AtMost => "e ≤ tol",
    }
}

fn kind_name(k: CheckKind) -> &'static str {
    match k {
        CheckKind::Abs => "abs",
        CheckKind::AtLeast => "at_least",
        CheckKind::AtMost => "at_most",
    }
}

fn tier_name(t: Tier) -> &'static str {
    match t {
        Tier::Quick => "quick",
        Tier::Full => "full",
    }
}

fn pass_word(o: &CaseOutcome) -> &'static str {
    if o.passed() {
        "PASS"
    } else {
        "FAIL"
    }
}

/// Files written for one case (relative to the report folder).
struct CaseFiles {
    dir: String,
    csvs: Vec<(String, String)>,
    /// (title, relative path or Err(message)).
    figures: Vec<(String, Result<String, String>)>,
}

fn write_case_files(
    dir: &Path,
    case: &Case,
    o: &CaseOutcome,
    warnings: &mut Vec<String>,
) -> Result<CaseFiles, ReportError> {
    let stem = file_stem(case.name);
    let cdir = dir.join(&stem);
    std::fs::create_dir_all(&cdir).map_err(io_err(&cdir))?;
    let mut used = std::collections::HashSet::new();
    used.insert("checks".to_string());
    let mut unique = |name: &str| {
        let base = file_stem(name);
        let mut n = base.clone();
        let mut k = 2;
        while !used.insert(n.clone()) {
            n = format!("{base}_{k}");
            k += 1;
        }
        n
    };
    // checks.csv
    let cpath = cdir.join("checks.csv");
    {
        let mut w = csv::Writer::from_path(&cpath).map_err(|source| ReportError::Csv {
            path: cpath.clone(),
            source,
        })?;
        let werr = |source| ReportError::Csv {
            path: cpath.clone(),
            source,
        };
        w.write_record([
            "quantity",
            "measured",
            "reference",
            "error",
            "tolerance",
            "kind",
            "pass",
        ])
        .map_err(werr)?;
        let sig = CSV_SIGNIFICANT_FIGURES;
        for c in &o.checks {
            w.write_record([
                c.quantity.clone(),
                fmt_sig(c.measured, sig),
                fmt_sig(c.reference, sig),
                fmt_sig(c.error(), sig),
                fmt_sig(c.tolerance, sig),
                kind_name(c.kind).to_string(),
                if c.passed() { "1".into() } else { "0".into() },
            ])
            .map_err(werr)?;
        }
        w.flush().map_err(io_err(&cpath))?;
    }
    let mut csvs = vec![("checks".to_string(), format!("{stem}/checks.csv"))];
    for t in &o.tables {
        let name = unique(&t.name);
        let path = cdir.join(format!("{name}.csv"));
        let ncol = t.header.len();
        let mut out =
            CsvOut::create(&path, &t.header, CSV_SIGNIFICANT_FIGURES).map_err(io_err(&path))?;
        let mut bad = 0usize;
        for r in &t.rows {
            if r.len() == ncol {
                out.row(r).map_err(io_err(&path))?;
            } else {
                bad += 1;
                let mut rr = r.clone();
                rr.resize(ncol, f64::NAN);
                out.row(&rr).map_err(io_err(&path))?;
            }
        }
        if bad > 0 {
            warnings.push(format!(
                "{}: table {}: {bad} row(s) did not have {ncol} values (padded with nan / truncated)",
                case.name, t.name
            ));
        }
        csvs.push((t.name.clone(), format!("{stem}/{name}.csv")));
    }
    let mut figures = Vec::new();
    let mut used_png = std::collections::HashSet::new();
    for f in &o.figures {
        let base = file_stem(&f.name);
        let mut name = base.clone();
        let mut k = 2;
        while !used_png.insert(name.clone()) {
            name = format!("{base}_{k}");
            k += 1;
        }
        let path = cdir.join(format!("{name}.png"));
        let title = if f.title.is_empty() {
            f.name.clone()
        } else {
            f.title.clone()
        };
        match render_png(f, &path) {
            Ok(()) => figures.push((title, Ok(format!("{stem}/{name}.png")))),
            Err(e) => {
                warnings.push(format!("{}: {e}", case.name));
                figures.push((title, Err(e.to_string())));
            }
        }
    }
    Ok(CaseFiles {
        dir: stem,
        csvs,
        figures,
    })
}

/// Write the report of `outcomes` (run at `tier`) into `dir` (created if needed).
pub fn write_report(
    outcomes: &[(Case, CaseOutcome)],
    tier: Tier,
    dir: &Path,
) -> Result<(), ReportError> {
    write_report_with(outcomes, tier, dir, &RunInfo::collect()).map(|_| ())
}

/// [`write_report`] with given run information, returning what was written.
pub fn write_report_with(
    outcomes: &[(Case, CaseOutcome)],
    tier: Tier,
    dir: &Path,
    info: &RunInfo,
) -> Result<ReportSummary, ReportError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut warnings = Vec::new();
    let mut files = Vec::new();
    for (c, o) in outcomes {
        files.push(write_case_files(dir, c, o, &mut warnings)?);
    }
    let passed = outcomes.iter().filter(|(_, o)| o.passed()).count();
    let failed = outcomes.len() - passed;
    let total_wall: f64 = outcomes.iter().map(|(_, o)| o.wall_seconds).sum();

    let mut md = String::new();
    let _ = writeln!(md, "# chainsph verification report\n");
    let _ = writeln!(
        md,
        "* **Tier:** {} (`chainsph verify --tier {}`)",
        tier_name(tier),
        tier_name(tier)
    );
    let _ = writeln!(
        md,
        "* **Date:** {} (Unix time {})",
        info.date(),
        info.unix_seconds
    );
    let _ = writeln!(
        md,
        "* **Git commit:** {}",
        info.git
            .as_deref()
            .unwrap_or("unknown (not a git work tree)")
    );
    let _ = writeln!(
        md,
        "* **Machine:** {} logical CPUs (nproc){}; {} {}",
        info.cpus,
        info.cpu_model
            .as_deref()
            .map(|m| format!(", {m}"))
            .unwrap_or_default(),
        std::env::consts::OS,
        std::env::consts::ARCH
    );
    let _ = writeln!(md, "* **crate:** chainsph {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(
        md,
        "* **Result:** {passed} of {} cases pass, {failed} fail; total wall time {:.1} s\n",
        outcomes.len(),
        total_wall
    );
    if !info.not_run.is_empty() {
        let _ = writeln!(
            md,
            "* **Not run** (the run was stopped or is still going; {} selected cases have no result here): {}\n",
            info.not_run.len(),
            info.not_run.join(", ")
        );
    }
    let _ = writeln!(
        md,
        "Wall times are measured on the machine above while other work may share it; they are reported, never asserted. \
         CSV values are written at {CSV_SIGNIFICANT_FIGURES} significant figures. Error bars in the figures are ±2 standard errors.\n"
    );
    if !warnings.is_empty() {
        let _ = writeln!(md, "**Warnings:**\n");
        for w in &warnings {
            let _ = writeln!(md, "* {}", one_line(w));
        }
        let _ = writeln!(md);
    }

    let _ = writeln!(md, "## Summary\n");
    let _ = writeln!(md, "| case | requirement | headline | reference | worst check (error vs tolerance) | result | wall [s] |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---:|");
    for ((c, o), f) in outcomes.iter().zip(&files) {
        let worst = match worst_check(o) {
            Some(w) => format!(
                "{}: error {} vs tol {} ({:.0} % used)",
                cell(&w.quantity),
                num(w.error()),
                num(w.tolerance),
                100.0 * tolerance_used(w).min(1e9)
            ),
            None => "no checks".into(),
        };
        let _ = writeln!(
            md,
            "| [{}](#{}) | {} | {} | {} | {} | **{}** ({}/{}) | {:.1} |",
            c.name,
            anchor(c.name),
            cell(c.requirement),
            cell(&o.headline),
            cell(c.reference),
            worst,
            pass_word(o),
            o.checks.iter().filter(|k| k.passed()).count(),
            o.checks.len(),
            o.wall_seconds
        );
        let _ = f;
    }
    let _ = writeln!(md);

    let trade: Vec<_> = outcomes
        .iter()
        .filter(|(c, _)| c.name.starts_with("tradeoff_"))
        .collect();
    if !trade.is_empty() {
        let _ = writeln!(md, "## Speed–accuracy trade-offs\n");
        let _ = writeln!(
            md,
            "Cheapest measured settings reaching each error target (full grids, Pareto fronts and figures in each case's section).\n"
        );
        for (c, o) in trade {
            let _ = writeln!(md, "**[{}](#{})**\n", c.name, anchor(c.name));
            for part in o.headline.split("; ") {
                let _ = writeln!(md, "* {}", one_line(part));
            }
            let _ = writeln!(md);
        }
    }

    for ((c, o), f) in outcomes.iter().zip(&files) {
        let _ = writeln!(
            md,
            "<a id=\"{}\"></a>\n## {} — {}\n",
            anchor(c.name),
            c.name,
            pass_word(o)
        );
        let _ = writeln!(md, "**Requirement.** {}\n", one_line(c.requirement));
        let _ = writeln!(
            md,
            "**Reference and provenance.** {}\n",
            one_line(c.reference)
        );
        let _ = writeln!(md, "**Tolerance.** {}\n", one_line(c.tolerance));
        let _ = writeln!(md, "**Headline.** {}\n", one_line(&o.headline));
        let npass = o.checks.iter().filter(|k| k.passed()).count();
        let _ = writeln!(
            md,
            "**Result.** {}: {npass} of {} checks pass; wall time {:.2} s.\n",
            pass_word(o),
            o.checks.len(),
            o.wall_seconds
        );
        let failing: Vec<&Check> = o.checks.iter().filter(|k| !k.passed()).collect();
        if !failing.is_empty() {
            let _ = writeln!(md, "Failing checks:\n");
            for k in failing {
                let _ = writeln!(
                    md,
                    "* {}: measured {}, reference {}, error {}, tolerance {} ({})",
                    cell(&k.quantity),
                    num(k.measured),
                    num(k.reference),
                    num(k.error()),
                    num(k.tolerance),
                    criterion(k)
                );
            }
            let _ = writeln!(md);
        }
        let _ = writeln!(
            md,
            "| # | quantity | measured | reference | error | tolerance | criterion | pass |"
        );
        let _ = writeln!(md, "|---:|---|---:|---:|---:|---:|---|---|");
        for (i, k) in o.checks.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                i + 1,
                cell(&k.quantity),
                num(k.measured),
                num(k.reference),
                num(k.error()),
                num(k.tolerance),
                criterion(k),
                if k.passed() { "yes" } else { "**NO**" }
            );
        }
        let _ = writeln!(md);
        let links: Vec<String> = f
            .csvs
            .iter()
            .map(|(n, p)| format!("[{}]({})", n, p))
            .collect();
        let _ = writeln!(
            md,
            "**Data** (CSV, {CSV_SIGNIFICANT_FIGURES} significant figures, in `{}/`): {}\n",
            f.dir,
            links.join(", ")
        );
        for (title, r) in &f.figures {
            match r {
                Ok(p) => {
                    let _ = writeln!(md, "![{}]({})\n\n*{}*\n", cell(title), p, one_line(title));
                }
                Err(e) => {
                    let _ = writeln!(
                        md,
                        "*Figure \"{}\" could not be rendered: {}*\n",
                        one_line(title),
                        one_line(e)
                    );
                }
            }
        }
    }
    let index = dir.join("index.md");
    std::fs::write(&index, md).map_err(io_err(&index))?;
    let stems: Vec<String> = files.iter().map(|f| f.dir.clone()).collect();
    stored::save(dir, &stems, outcomes, tier, info)?;
    Ok(ReportSummary {
        index,
        passed,
        failed,
        warnings,
    })
}

/// Re-render the report stored in `from` (by an earlier `chainsph verify`) into `out`
/// (`from` itself to restyle in place): the same `index.md` and PNGs from the stored outcomes,
/// with the original run's date, commit and machine; nothing is run.
pub fn rerender(from: &Path, out: &Path) -> Result<ReportSummary, ReportError> {
    let loaded = stored::load(from)?;
    write_report_with(&loaded.outcomes, loaded.tier, out, &loaded.info)
}

/// Merge the reports stored in `froms` (separate `chainsph verify --case …` runs of one
/// commit and one tier, e.g. the jobs of a cluster job array) into one report in `out`,
/// without running anything. Refused with [`ReportError::Mixed`] if the reports differ in
/// commit (`git rev-parse HEAD`, dirty marker included) or tier, and with
/// [`ReportError::Duplicate`] if a case is in two of them. The cases keep the order of the
/// crate's registry (`verify::registry`; names it does not know follow in the order given);
/// the merged run information has the latest date of the parts, the first part's machine,
/// and as not run the cases that some part names as not run and no part ran.
pub fn merge(froms: &[PathBuf], out: &Path) -> Result<ReportSummary, ReportError> {
    let mut parts = Vec::with_capacity(froms.len());
    for f in froms {
        parts.push((f, stored::load(f)?));
    }
    let Some((_, first)) = parts.first() else {
        return Err(ReportError::NoReports);
    };
    let (tier, mut info) = (first.tier, first.info.clone());
    let commit = |i: &RunInfo| i.git.clone().unwrap_or_else(|| "unknown".into());
    for (path, l) in &parts[1..] {
        let mixed = |what, a: String, b: String| ReportError::Mixed {
            path: path.to_path_buf(),
            what,
            first: a,
            other: b,
        };
        if l.tier != tier {
            let (a, b) = (tier_name(tier).into(), tier_name(l.tier).into());
            return Err(mixed("tier", a, b));
        }
        if l.info.git != info.git {
            return Err(mixed("commit", commit(&info), commit(&l.info)));
        }
    }
    let mut outcomes: Vec<(Case, CaseOutcome)> = Vec::new();
    let mut not_run = Vec::new();
    for (path, l) in parts {
        info.unix_seconds = info.unix_seconds.max(l.info.unix_seconds);
        not_run.extend(l.info.not_run);
        for (c, o) in l.outcomes {
            if outcomes.iter().any(|(x, _)| x.name == c.name) {
                return Err(ReportError::Duplicate {
                    path: path.to_path_buf(),
                    case: c.name.to_string(),
                });
            }
            outcomes.push((c, o));
        }
    }
    let registry = crate::verify::registry();
    let rank = |name: &str| {
        registry
            .iter()
            .position(|c| c.name == name)
            .unwrap_or(usize::MAX)
    };
    outcomes.sort_by_key(|(c, _)| rank(c.name));
    not_run.retain(|n| !outcomes.iter().any(|(c, _)| c.name == n.as_str()));
    not_run.sort_by_key(|n| rank(n));
    not_run.dedup();
    info.not_run = not_run;
    write_report_with(&outcomes, tier, out, &info)
}

/// The HTML anchor of a case section.
fn anchor(name: &str) -> String {
    format!("case-{}", file_stem(name).to_lowercase())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        assert_eq!(utc_date(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc_date(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc_date(1_700_000_000), "2023-11-14 22:13:20 UTC");
    }

    #[test]
    fn tolerance_use() {
        assert!((tolerance_used(&Check::abs("a", 1.5, 1.0, 1.0)) - 0.5).abs() < 1e-12);
        assert!(tolerance_used(&Check::at_least("b", 2.0, 1.0, 0.5)) < 0.0);
        assert!(tolerance_used(&Check::at_most("c", f64::NAN, 1.0, 0.5)).is_infinite());
    }

    #[test]
    fn numbers_and_stems() {
        assert_eq!(num(0.0123456), "0.01235");
        assert_eq!(num(1234.56), "1235");
        assert_eq!(num(1.0e-7), "1.000e-7");
        assert_eq!(file_stem("tau xy/1"), "tau_xy_1");
    }
}
