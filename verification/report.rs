//! The report writer (`chainsph verify`'s back end): a tiny synthetic case outcome written into
//! a temporary folder must give an `index.md` naming the case and all its checks, CSV tables
//! with the table's header and every value at exactly 7 significant figures, and PNG figures
//! that are well-formed 900×600 images.

use std::path::{Path, PathBuf};

use chainsph::report::{write_report_with, RunInfo};
use chainsph::verify::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};

fn synthetic_run(_: Tier) -> CaseOutcome {
    unreachable!("the synthetic case is never executed")
}

fn synthetic() -> (Case, CaseOutcome) {
    let case = Case {
        name: "synthetic_decay",
        requirement: "The synthetic decay shall match exp(-t) within 1e-3.",
        reference: "Exact: exp(-t).",
        tolerance: "1e-3 absolute | chosen for the test.",
        run: synthetic_run,
    };
    let t: Vec<f64> = (0..20).map(|i| 0.25 * i as f64).collect();
    let exact: Vec<f64> = t.iter().map(|&t| (-t).exp()).collect();
    let measured: Vec<f64> = exact
        .iter()
        .enumerate()
        .map(|(i, e)| e * (1.0 + 1e-4 * (i as f64).sin()))
        .collect();
    let se: Vec<f64> = exact.iter().map(|e| 0.02 * e + 1e-3).collect();
    let out = CaseOutcome {
        checks: vec![
            Check::abs("y(t=1)", measured[4], exact[4], 1e-3),
            Check::at_most("max |error|", 2e-4, 0.0, 1e-3),
            Check::at_least("slope", -0.9, -1.0, 0.3),
        ],
        tables: vec![Table {
            name: "decay vs t".into(),
            header: vec!["t [s]".into(), "y".into(), "y_se".into(), "exact".into()],
            rows: (0..t.len())
                .map(|i| vec![t[i], measured[i], se[i], exact[i]])
                .collect(),
        }],
        figures: vec![
            Figure {
                name: "decay".into(),
                title: "Synthetic decay: measured vs exact".into(),
                x_label: "t [s]".into(),
                y_label: "y [-]".into(),
                log_x: false,
                log_y: true,
                series: vec![
                    Series {
                        label: "measured".into(),
                        x: t.clone(),
                        y: measured.clone(),
                        yerr: Some(se.clone()),
                        style: Style::Points,
                    },
                    Series {
                        label: "exact".into(),
                        x: t.clone(),
                        y: exact.clone(),
                        yerr: None,
                        style: Style::Line,
                    },
                    Series {
                        label: "guide slope -1".into(),
                        x: vec![0.0, 4.0],
                        y: vec![0.5, 0.5 * (-4.0f64).exp()],
                        yerr: None,
                        style: Style::Dashed,
                    },
                ],
            },
            Figure {
                name: "loglog".into(),
                title: "Log-log with a non-positive value that must be skipped".into(),
                x_label: "N [-]".into(),
                y_label: "error [-]".into(),
                log_x: true,
                log_y: true,
                series: vec![Series {
                    label: "error".into(),
                    x: vec![0.0, 10.0, 100.0, 1000.0],
                    y: vec![1.0, 0.3, -0.1, 0.01],
                    yerr: Some(vec![0.1, 0.05, 0.01, 0.02]),
                    style: Style::Points,
                }],
            },
        ],
        headline: "max |error| 2.0e-4".into(),
        wall_seconds: 0.5,
    };
    (case, out)
}

/// Number of significant digits of a CSV value written in scientific notation (`d.ddddddde±x`).
fn significant_digits(v: &str) -> usize {
    let mantissa = v.split(['e', 'E']).next().unwrap_or("");
    mantissa.chars().filter(|c| c.is_ascii_digit()).count()
}

fn check_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        bytes.len() > 5_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "PNG signature of {}",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk of {}", path.display());
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), (900, 600), "size of {}", path.display());
    // walk the chunks to IEND: lengths must be consistent
    let mut pos = 8usize;
    let mut idat = 0usize;
    let mut ended = false;
    while pos + 12 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        let kind = &bytes[pos + 4..pos + 8];
        if kind == b"IDAT" {
            idat += len;
        }
        if kind == b"IEND" {
            ended = true;
            break;
        }
        pos += 12 + len;
    }
    assert!(ended, "{}: no IEND chunk (truncated PNG)", path.display());
    assert!(
        idat > 2_000,
        "{}: only {idat} bytes of image data",
        path.display()
    );
}

#[test]
fn report_writes_index_csv_and_png() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (case, out) = synthetic();
    let info = RunInfo {
        unix_seconds: 1_700_000_000,
        git: Some("0123abcd".into()),
        cpus: 2,
        cpu_model: None,
        not_run: Vec::new(),
    };
    let summary =
        write_report_with(&[(case, out)], Tier::Quick, dir.path(), &info).expect("report written");
    assert_eq!((summary.passed, summary.failed), (1, 0));
    assert!(
        summary.warnings.is_empty(),
        "warnings: {:?}",
        summary.warnings
    );

    let index = std::fs::read_to_string(dir.path().join("index.md")).expect("index.md");
    for needle in [
        "synthetic_decay",
        "The synthetic decay shall match exp(-t) within 1e-3.",
        "2023-11-14 22:13:20 UTC",
        "0123abcd",
        "tier",
        "y(t=1)",
        "max \\|error\\|",
        "slope",
        "](synthetic_decay/decay_vs_t.csv)",
        "![Synthetic decay: measured vs exact](synthetic_decay/decay.png)",
        "synthetic_decay/loglog.png",
        "PASS",
    ] {
        assert!(
            index.contains(needle),
            "index.md lacks {needle:?}:\n{index}"
        );
    }
    assert!(
        !index.contains("Not run"),
        "a complete run names no missing case:\n{index}"
    );
    // A stopped `verify` run (the report is rewritten after every case) names the selected
    // cases without a result.
    let partial = RunInfo {
        not_run: vec!["later_case_a".into(), "later_case_b".into()],
        ..info.clone()
    };
    let pdir = tempfile::tempdir().expect("temporary directory");
    let (case2, out2) = synthetic();
    write_report_with(&[(case2, out2)], Tier::Quick, pdir.path(), &partial)
        .expect("partial report written");
    let pindex = std::fs::read_to_string(pdir.path().join("index.md")).expect("index.md");
    assert!(
        pindex.contains("**Not run**") && pindex.contains("later_case_a, later_case_b"),
        "partial report lacks the not-run line:\n{pindex}"
    );
    // the summary table row of the case, with the escaped pipe of the tolerance text kept out
    assert!(
        index.lines().any(|l| l.starts_with("| [synthetic_decay]")),
        "no summary row:\n{index}"
    );

    let csv_path = dir.path().join("synthetic_decay").join("decay_vs_t.csv");
    let text = std::fs::read_to_string(&csv_path).expect("table csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t [s],y,y_se,exact"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 20);
    for r in &rows {
        for v in r.split(',') {
            assert_eq!(
                significant_digits(v),
                7,
                "value {v:?} in row {r:?} is not at 7 significant figures"
            );
            v.parse::<f64>()
                .unwrap_or_else(|_| panic!("{v:?} is not a number"));
        }
    }
    // the exact column round-trips to 7 significant figures
    let e1: f64 = rows[4].split(',').nth(3).unwrap().parse().unwrap();
    assert!((e1 - (-1.0f64).exp()).abs() < 5e-7 * (-1.0f64).exp());

    let checks = std::fs::read_to_string(dir.path().join("synthetic_decay").join("checks.csv"))
        .expect("checks.csv");
    assert!(checks.starts_with("quantity,measured,reference,error,tolerance,kind,pass"));
    assert_eq!(checks.lines().count(), 4);

    check_png(&dir.path().join("synthetic_decay").join("decay.png"));
    check_png(&dir.path().join("synthetic_decay").join("loglog.png"));
}

#[test]
fn failing_and_unrenderable_cases_are_reported_not_fatal() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (case, mut out) = synthetic();
    out.checks
        .push(Check::abs("deliberately wrong", 2.0, 1.0, 0.1));
    out.figures.push(Figure {
        name: "empty".into(),
        title: "nothing positive on a log axis".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        log_x: false,
        log_y: true,
        series: vec![Series {
            label: "neg".into(),
            x: vec![1.0, 2.0],
            y: vec![-1.0, 0.0],
            yerr: None,
            style: Style::Line,
        }],
    });
    let info = RunInfo {
        unix_seconds: 0,
        git: None,
        cpus: 1,
        cpu_model: None,
        not_run: Vec::new(),
    };
    let summary =
        write_report_with(&[(case, out)], Tier::Full, dir.path(), &info).expect("report written");
    assert_eq!((summary.passed, summary.failed), (0, 1));
    assert_eq!(summary.warnings.len(), 1, "{:?}", summary.warnings);
    let index = std::fs::read_to_string(dir.path().join("index.md")).unwrap();
    assert!(index.contains("FAIL"));
    assert!(index.contains("deliberately wrong"));
    assert!(index.contains("could not be rendered"));
    check_png(&dir.path().join("synthetic_decay").join("decay.png"));
}

/// Every file of a report folder, by path relative to it, with its bytes.
fn tree(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// Requirement (issue: `chainsph report --from DIR`): a stored report re-renders to the same
/// bytes (index.md, every CSV and PNG) without running anything, through the library and
/// through the CLI, with non-finite values kept; an edited figure spec restyles the figure;
/// a folder that is not a report, or of another stored format, is refused by name.
#[test]
fn report_rerenders_from_its_stored_data() {
    let a = tempfile::tempdir().expect("temporary directory");
    let b = tempfile::tempdir().expect("temporary directory");
    let c = tempfile::tempdir().expect("temporary directory");
    let (case, mut out) = synthetic();
    // Non-finite values must survive the round trip.
    out.checks
        .push(Check::at_most("a NaN measurement", f64::NAN, 0.0, 1.0));
    out.checks.push(Check::at_least(
        "an unbounded tolerance",
        1.0,
        0.0,
        f64::INFINITY,
    ));
    out.tables[0].rows[1][2] = f64::NEG_INFINITY;
    let info = RunInfo {
        unix_seconds: 1_700_000_000,
        git: Some("0123abcd".into()),
        cpus: 2,
        cpu_model: Some("test CPU".into()),
        not_run: Vec::new(),
    };
    write_report_with(&[(case, out.clone())], Tier::Full, a.path(), &info).expect("report written");
    let first = tree(a.path());
    assert!(first.contains_key(Path::new("report.toml")));
    assert!(first.contains_key(Path::new("synthetic_decay/outcome.toml")));
    assert!(first.contains_key(Path::new("synthetic_decay/decay.png")));

    // Library: load gives back the same outcome; re-render gives the same bytes.
    let loaded = chainsph::report::stored::load(a.path()).expect("stored report loads");
    assert_eq!(loaded.tier, Tier::Full);
    assert_eq!(loaded.info, info);
    let (lc, lo) = &loaded.outcomes[0];
    assert_eq!(lc.name, "synthetic_decay");
    assert!(lo.checks[3].measured.is_nan());
    assert_eq!(lo.checks[4].tolerance, f64::INFINITY);
    assert_eq!(lo.tables[0].rows[1][2], f64::NEG_INFINITY);
    assert_eq!(lo.figures, out.figures);
    chainsph::report::rerender(a.path(), b.path()).expect("re-rendered");
    assert_eq!(tree(b.path()), first, "library re-render is byte-identical");

    // CLI, in place into another folder.
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_chainsph"))
        .args(["report", "--from"])
        .arg(a.path())
        .arg("--out")
        .arg(c.path())
        .output()
        .expect("chainsph runs");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(String::from_utf8_lossy(&st.stdout).contains("nothing was run"));
    assert_eq!(tree(c.path()), first, "CLI re-render is byte-identical");

    // Restyle: edit the stored title, re-render, the markdown and the PNG change.
    let p = a.path().join("synthetic_decay").join("outcome.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("Synthetic decay: measured vs exact"));
    std::fs::write(
        &p,
        text.replace("Synthetic decay: measured vs exact", "Restyled title"),
    )
    .unwrap();
    chainsph::report::rerender(a.path(), a.path()).expect("re-rendered in place");
    let index = std::fs::read_to_string(a.path().join("index.md")).unwrap();
    assert!(index.contains("Restyled title"));
    assert_ne!(
        std::fs::read(a.path().join("synthetic_decay").join("decay.png")).unwrap(),
        first[Path::new("synthetic_decay/decay.png")]
    );

    // Refusals: not a report folder; another stored format.
    let e = chainsph::report::rerender(&a.path().join("synthetic_decay"), b.path()).unwrap_err();
    assert!(e.to_string().contains("report.toml"), "{e}");
    let rp = a.path().join("report.toml");
    let text = std::fs::read_to_string(&rp).unwrap();
    std::fs::write(&rp, text.replace("format = 1", "format = 99")).unwrap();
    let e = chainsph::report::rerender(a.path(), b.path()).unwrap_err();
    assert!(e.to_string().contains("format 99"), "{e}");
}

/// Run `chainsph` with `args`, asserting success.
fn chainsph(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_chainsph"))
        .args(args)
        .output()
        .expect("chainsph runs");
    assert!(
        out.status.success(),
        "chainsph {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The stored outcomes of a report folder with the wall times set to zero, re-written with
/// one fixed run information into a fresh folder: its files, for comparing two reports of
/// the same cases wall times aside.
fn without_wall_times(dir: &Path, info: &RunInfo) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut loaded = chainsph::report::stored::load(dir).expect("stored report loads");
    for (_, o) in loaded.outcomes.iter_mut() {
        o.wall_seconds = 0.0;
    }
    let t = tempfile::tempdir().expect("temporary directory");
    write_report_with(&loaded.outcomes, loaded.tier, t.path(), info).expect("report written");
    tree(t.path())
}

/// Requirement (issue: verification that shards): three cases run as three separate
/// `chainsph verify --case` jobs and merged by `chainsph report --from … --from … --out`
/// give the same report as the three run at once (wall times and date aside: every
/// index.md line, CSV, PNG and stored outcome); reports of another commit or tier, or with
/// a case twice, are refused by name. Reference: the all-at-once run. Tolerance: exact.
#[test]
fn shards_merge_into_the_report_of_one_run() {
    // in the registry's order (`verify --case` keeps the order given)
    let cases = [
        "polymer_equilibrium_sampling",
        "polymer_dt_range",
        "polymer_thread_independence",
    ];
    let root = tempfile::tempdir().expect("temporary directory");
    let dir = |n: &str| root.path().join(n);
    let os = |s: &str| std::ffi::OsString::from(s);
    let mut all: Vec<std::ffi::OsString> = ["verify", "--tier", "quick", "--out"].map(os).to_vec();
    all.push(dir("all").into());
    all.push(os("--case"));
    all.extend(cases.map(os));
    chainsph(&all.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    // the shards in another order than the registry's: the merge restores it
    let mut merge: Vec<std::ffi::OsString> = vec![os("report")];
    for (i, c) in cases.iter().enumerate().rev() {
        let d = dir(&format!("shard{i}"));
        let args = [
            os("verify"),
            os("--out"),
            d.clone().into(),
            os("--case"),
            os(c),
        ];
        chainsph(&args.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
        merge.push(os("--from"));
        merge.push(d.into());
    }
    merge.push(os("--out"));
    merge.push(dir("merged").into());
    let out = chainsph(&merge.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert!(String::from_utf8_lossy(&out.stdout).contains("3 of 3 cases pass"));

    let merged = chainsph::report::stored::load(&dir("merged")).expect("merged report");
    let at_once = chainsph::report::stored::load(&dir("all")).expect("all-at-once report");
    assert_eq!(merged.info.git, at_once.info.git);
    let names = |l: &chainsph::report::stored::Loaded| -> Vec<String> {
        l.outcomes.iter().map(|(c, _)| c.name.to_string()).collect()
    };
    assert_eq!(names(&merged), names(&at_once), "registry order");
    assert_eq!(
        without_wall_times(&dir("merged"), &at_once.info),
        without_wall_times(&dir("all"), &at_once.info),
        "the merged report is the all-at-once report, wall times aside"
    );

    // Refusals: a case twice; another commit; another tier.
    let shard = |i: usize| dir(&format!("shard{i}"));
    let e = chainsph::report::merge(&[shard(0), shard(0)], &dir("x")).unwrap_err();
    assert!(
        e.to_string().contains("polymer_equilibrium_sampling"),
        "{e}"
    );
    let rp = shard(1).join("report.toml");
    let text = std::fs::read_to_string(&rp).unwrap();
    let git = at_once.info.git.clone().unwrap_or_default();
    let other = text.replace("tier = \"quick\"", "tier = \"full\"");
    assert_ne!(other, text, "the stored tier is named in report.toml");
    std::fs::write(&rp, &other).unwrap();
    let e = chainsph::report::merge(&[shard(0), shard(1)], &dir("x")).unwrap_err();
    assert!(e.to_string().contains("tier is full"), "{e}");
    let mut info = at_once.info.clone();
    info.git = Some(format!("{git}-other"));
    let loaded = chainsph::report::stored::load(&shard(2)).unwrap();
    write_report_with(&loaded.outcomes, loaded.tier, &shard(2), &info).unwrap();
    let e = chainsph::report::merge(&[shard(0), shard(2)], &dir("x")).unwrap_err();
    assert!(e.to_string().contains("commit is"), "{e}");
}
