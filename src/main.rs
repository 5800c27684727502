//! The `chainsph` command line: `run`, `verify`, `report`. Errors become messages here.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use chainsph::run::{Monitor, StopReason};
use chainsph::scene::{self, Scene};

#[derive(Parser)]
#[command(name = "chainsph", version, about = "Multiscale SPH + Brownian configuration fields of bead-spring chains")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene file (TOML).
    Run {
        /// The scene file.
        scene: PathBuf,
        /// Output directory (default: runs/<scene file stem>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only validate the scene and print what would run.
        #[arg(long)]
        check: bool,
    },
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
    let stem = scene_path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "run".into());
    PathBuf::from("runs").join(stem)
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Run { scene: path, out, check } => {
            let sc = scene::load(&path).with_context(|| format!("scene {}", path.display()))?;
            if check {
                eprintln!("{}: valid\n{sc:#?}", path.display());
                return Ok(());
            }
            let out = out.unwrap_or_else(|| default_out(&path));
            ctrlc::set_handler(chainsph::run::request_stop).context("installing the SIGINT/SIGTERM handler")?;
            let pb = ProgressBar::new(1);
            pb.set_style(
                ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            let mut bar = Bar(pb);
            let summary = match &sc {
                Scene::Homogeneous(h) => chainsph::scene::homogeneous::run(h, &out, &mut bar),
                Scene::Channel(c) => chainsph::scene::channel::run(c, &out, &mut bar),
            };
            bar.0.finish_and_clear();
            let summary = summary.with_context(|| format!("run of {} (output so far kept in {})", path.display(), out.display()))?;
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
