//! The `chainsph` command line: `run`, `verify`, `report`. Errors become messages here.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use chainsph::run::{Monitor, StopReason};
use chainsph::scene::{self, Scene};

#[derive(Parser)]
#[command(
    name = "chainsph",
    version,
    about = "Multiscale SPH + Brownian configuration fields of bead-spring chains"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene file (TOML).
    Run {
        /// The scene file (omit with --resume: the scene copy in the run directory is used).
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// Output directory (default: runs/<scene file stem>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only validate the scene and print what would run.
        #[arg(long)]
        check: bool,
        /// Write DIR/checkpoint.bin (atomically) at the first output row after every T of
        /// simulated time (scene time units).
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
        /// Continue the run in DIR from its checkpoint (same scene, same seed).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out"])]
        resume: Option<PathBuf>,
    },
    /// Run verification cases and write the report (index.md, CSV tables, PNG figures).
    /// Exits non-zero if any case fails (after writing everything).
    Verify {
        /// Tier: quick (what `cargo test --release` runs) or full (higher resolution).
        #[arg(long, value_enum, default_value_t = TierArg::Quick)]
        tier: TierArg,
        /// Output folder of the report.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Run only these cases (repeat or list several; default: all).
        #[arg(long = "case", num_args = 1..)]
        cases: Vec<String>,
        /// List the cases with their requirements and exit.
        #[arg(long)]
        list: bool,
    },
    /// Re-render a report (index.md and every PNG) from the data an earlier `verify` stored
    /// in its folder (report.toml, <case>/outcome.toml), without running any case. Edit an
    /// outcome.toml to restyle a figure, then re-render. With several --from, merge the
    /// reports of separate `verify --case` runs (one commit, one tier) into one.
    Report {
        /// A report folder written by `chainsph verify` (repeat to merge several).
        #[arg(long, value_name = "DIR", required = true)]
        from: Vec<PathBuf>,
        /// Where to write the report (default: the --from folder itself; required when
        /// merging several).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

/// `chainsph verify --tier`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum TierArg {
    Quick,
    Full,
}

struct Bar(ProgressBar);

impl Monitor for Bar {
    fn progress(&mut self, done: u64, total: u64) {
        self.0.set_length(total);
        self.0.set_position(done);
    }
    fn message(&mut self, text: &str) {
        self.0.suspend(|| eprintln!("{text}"));
    }
}

fn default_out(scene_path: &Path) -> PathBuf {
    let stem = scene_path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("runs").join(stem)
}

/// `chainsph verify`: run the selected cases (continuing past failures and panics), write
/// the report, exit 1 if any case failed.
fn verify(tier: TierArg, out: &Path, names: &[String], list: bool) -> Result<()> {
    use chainsph::verify::{registry, Tier};
    let all = registry();
    if list {
        println!(
            "{} verification cases. Tiers: quick = what `cargo test --release` runs (also `verify --tier quick`); \
             full = `verify --tier full` (more fields, longer times, finer grids).\n",
            all.len()
        );
        for c in &all {
            println!(
                "{}\n  requirement: {}\n  tolerance:   {}\n",
                c.name, c.requirement, c.tolerance
            );
        }
        return Ok(());
    }
    let tier = match tier {
        TierArg::Quick => Tier::Quick,
        TierArg::Full => Tier::Full,
    };
    let selected: Vec<_> = if names.is_empty() {
        all.clone()
    } else {
        let unknown: Vec<&String> = names
            .iter()
            .filter(|n| !all.iter().any(|c| c.name == n.as_str()))
            .collect();
        if !unknown.is_empty() {
            let known: Vec<&str> = all.iter().map(|c| c.name).collect();
            anyhow::bail!(
                "unknown case(s) {unknown:?}; known cases: {}",
                known.join(", ")
            );
        }
        // in the order given (a long run can put the cases it needs first)
        let mut v: Vec<_> = Vec::new();
        for n in names {
            if let Some(c) = all.iter().find(|c| c.name == n.as_str()) {
                if !v.iter().any(|x: &chainsph::verify::Case| x.name == c.name) {
                    v.push(c.clone());
                }
            }
        }
        v
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut info = chainsph::report::RunInfo::collect();
    let pb = ProgressBar::new(selected.len() as u64);
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} cases  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut outcomes = Vec::with_capacity(selected.len());
    let names_sel: Vec<String> = selected.iter().map(|c| c.name.to_string()).collect();
    for (k, c) in selected.into_iter().enumerate() {
        pb.set_message(c.name);
        if pb.is_hidden() {
            eprintln!("running {} ({:?} tier) ...", c.name, tier);
        }
        let o = chainsph::report::run_case(&c, tier);
        let line = format!(
            "{} {} ({}/{} checks, {:.1} s): {}",
            if o.passed() { "PASS" } else { "FAIL" },
            c.name,
            o.checks.iter().filter(|k| k.passed()).count(),
            o.checks.len(),
            o.wall_seconds,
            o.headline
        );
        // a hidden bar (stderr not a terminal, e.g. CI logs) would swallow println
        if pb.is_hidden() {
            eprintln!("{line}");
        } else {
            pb.println(line);
        }
        pb.inc(1);
        outcomes.push((c, o));
        // Rewrite the report after every case but the last (written below): a run stopped
        // later keeps what finished, and the index names the cases without a result.
        if k + 1 < names_sel.len() {
            let mut partial = info.clone();
            partial.unix_seconds = chainsph::report::RunInfo::collect().unix_seconds;
            partial.not_run = names_sel[k + 1..].to_vec();
            if let Err(e) = chainsph::report::write_report_with(&outcomes, tier, out, &partial) {
                eprintln!("warning: partial report not written: {e:#}");
            }
        }
    }
    pb.finish_and_clear();
    // the commit and machine as the run started (a long run must not pick up the HEAD of a
    // later commit), the date as it ended
    info.unix_seconds = chainsph::report::RunInfo::collect().unix_seconds;
    let summary = chainsph::report::write_report_with(&outcomes, tier, out, &info)
        .with_context(|| format!("writing the report into {}", out.display()))?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "{} of {} cases pass, {} fail; report in {}",
        summary.passed,
        outcomes.len(),
        summary.failed,
        summary.index.display()
    );
    if summary.failed > 0 {
        std::process::exit(1);
    }
    Ok(())
}

/// Write the PNG figures of a run from its CSVs in `out` (`[output] figures`). A figure that
/// cannot be made is a warning: the CSVs are the run's result and stay as they are.
fn write_figures(sc: &Scene, out: &Path) {
    match chainsph::output::run_figures::write_run_figures(sc, out) {
        Ok(files) if files.is_empty() => {
            eprintln!("figures: none (fewer than two output rows were written)")
        }
        Ok(files) => eprintln!(
            "figures: {} PNG file{} in {}",
            files.len(),
            if files.len() == 1 { "" } else { "s" },
            out.display()
        ),
        Err(e) => eprintln!("warning: figures not written: {e}"),
    }
}

/// Print an error as its message chain only: `error: …` then one `caused by: …` line per
/// source. User errors (bad scene, bad option, unwritable directory) are not crashes, so no
/// backtrace is printed even when `RUST_BACKTRACE` is set (anyhow captures one then, and
/// `fn main() -> Result` would print it through `{:?}`). Internal bugs panic, and a panic
/// still prints its backtrace under `RUST_BACKTRACE`.
fn print_error_chain(e: &anyhow::Error) {
    eprintln!("error: {e}");
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        let mut lines = text.lines();
        if let Some(first) = lines.next() {
            eprintln!("  caused by: {first}");
        }
        for l in lines {
            eprintln!("    {l}");
        }
    }
}

fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            print_error_chain(&e);
            std::process::ExitCode::from(1)
        }
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Verify {
            tier,
            out,
            cases,
            list,
        } => verify(tier, &out, &cases, list)?,
        Cmd::Report { from, out } => {
            let summary = match (from.as_slice(), out) {
                ([one], out) => {
                    let out = out.unwrap_or_else(|| one.clone());
                    chainsph::report::rerender(one, &out)?
                }
                (_, Some(out)) => chainsph::report::merge(&from, &out)?,
                (_, None) => anyhow::bail!(
                    "`report` with {} --from folders merges them: give --out DIR for the merged report",
                    from.len()
                ),
            };
            for w in &summary.warnings {
                eprintln!("warning: {w}");
            }
            println!(
                "{} of {} cases pass, {} fail; report re-rendered into {} (nothing was run)",
                summary.passed,
                summary.passed + summary.failed,
                summary.failed,
                summary.index.display()
            );
        }
        Cmd::Run {
            scene: path,
            out,
            check,
            checkpoint_every,
            resume,
        } => {
            let (path, out) = match (&resume, path) {
                (Some(dir), _) => (dir.join(chainsph::run::SCENE_FILE), dir.clone()),
                (None, Some(p)) => {
                    let o = out.unwrap_or_else(|| default_out(&p));
                    (p, o)
                }
                (None, None) => anyhow::bail!("a scene file or --resume DIR is required"),
            };
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read scene file {}", path.display()))?;
            let sc =
                scene::parse_scene(&text).with_context(|| format!("scene {}", path.display()))?;
            if let Some(t) = checkpoint_every {
                if !(t.is_finite() && t > 0.0) {
                    anyhow::bail!("invalid value for `--checkpoint-every`: {t} (allowed: a positive simulated time)");
                }
            }
            // checks that need the SPH set-up (stability limit of sph.dt), before anything is written
            match &sc {
                Scene::Channel(c) => chainsph::run::channel::preflight(c),
                Scene::Cylinder(c) => chainsph::run::cylinder::preflight(c),
                Scene::Homogeneous(_) => Ok(()),
            }
            .with_context(|| format!("scene {}", path.display()))?;
            if check {
                // a short calibration of the real set-up; nothing is written
                let budget = std::time::Duration::from_millis(1500);
                let plan = match &sc {
                    Scene::Homogeneous(h) => chainsph::run::check::check_homogeneous(h, budget),
                    Scene::Channel(c) => chainsph::run::check::check_channel(c, budget),
                    Scene::Cylinder(c) => chainsph::run::check::check_cylinder(c, budget),
                }
                .with_context(|| format!("calibrating scene {}", path.display()))?;
                println!(
                    "{}: valid. The run will be (output into {}):",
                    path.display(),
                    out.display()
                );
                print!("{plan}");
                return Ok(());
            }
            std::fs::create_dir_all(&out)
                .with_context(|| format!("cannot create output directory {}", out.display()))?;
            if resume.is_none() {
                std::fs::write(out.join(chainsph::run::SCENE_FILE), &text).with_context(|| {
                    format!(
                        "cannot write {}",
                        out.join(chainsph::run::SCENE_FILE).display()
                    )
                })?;
            }
            let opts = chainsph::run::RunOptions {
                checkpoint_every,
                resume: resume.is_some(),
            };
            ctrlc::set_handler(chainsph::run::request_stop)
                .context("installing the SIGINT/SIGTERM handler")?;
            let pb = ProgressBar::new(1);
            pb.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            let mut bar = Bar(pb);
            let summary = match &sc {
                Scene::Homogeneous(h) => {
                    chainsph::run::homogeneous::run_with(h, &out, &mut bar, &opts)
                }
                Scene::Channel(c) => chainsph::run::channel::run_with(c, &out, &mut bar, &opts),
                Scene::Cylinder(c) => chainsph::run::cylinder::run_with(c, &out, &mut bar, &opts),
            };
            bar.0.finish_and_clear();
            // figures from whatever the run wrote: also after an instability or a signal
            let wants_figures = match &sc {
                Scene::Homogeneous(h) => h.figures,
                Scene::Channel(c) => c.figures,
                Scene::Cylinder(c) => c.figures,
            };
            if wants_figures {
                write_figures(&sc, &out);
            }
            let summary = summary.with_context(|| {
                format!(
                    "run of {} (output so far kept in {})",
                    path.display(),
                    out.display()
                )
            })?;
            if let Some(st) = summary.stability {
                eprintln!(
                    "stability: largest bin-averaged |v| = {:.3e} U, largest |rho/rho0 - 1| = {:.3e} (at the output times)",
                    st.max_transverse_velocity, st.max_density_deviation
                );
            }
            match summary.stop {
                StopReason::Completed => eprintln!(
                    "done: {} steps to t = {} in {:.2} s (mean corrector sweeps {:.3}); output in {}",
                    summary.steps,
                    summary.t_reached,
                    summary.wall_seconds,
                    summary.mean_sweeps,
                    out.display()
                ),
                StopReason::Interrupted => {
                    eprintln!(
                        "stopped by signal after {} steps at t = {}; output up to then is complete in {}",
                        summary.steps,
                        summary.t_reached,
                        out.display()
                    );
                    std::process::exit(130);
                }
            }
        }
    }
    Ok(())
}
