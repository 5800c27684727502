//! `chainsph run --check`: what a scene's run will be, before it is spent. Sizes (particles,
//! fields, chains), the time step and the condition that limits it, flow and polymer steps,
//! spring-updates, memory of the big arrays, and a wall-time estimate extrapolated from a
//! short calibration of the real set-up (build it, time a few flow + polymer steps and one
//! output sample). Nothing is written to disk.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use super::channel::ChannelRun;
use super::homogeneous::{history_row_cv, HomogeneousState};
use crate::coupling::stress_prefactor;
use crate::coupling::Solver;
use crate::polymer::{PolymerModel, Spring};
use crate::run::RunError;
use crate::scene::{
    ChannelKind, ChannelScene, ChannelSolver, FlowType, HomogeneousScene, PolymerParams,
};

/// Bytes of one f64.
const F64: f64 = 8.0;
/// f64 arrays per SPH particle (x, y, v, ρ, p, m, τ_p, κ, κ_prev; `src/sph/particles.rs`),
/// without the neighbour lists.
const SPH_ARRAYS: f64 = 18.0;

/// The answer of `--check`: labelled lines, printed in order.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// (label, text) pairs.
    pub lines: Vec<(&'static str, String)>,
    /// Estimated wall time of the whole run (s).
    pub estimated_seconds: f64,
}

impl std::fmt::Display for CheckReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let w = self.lines.iter().map(|(l, _)| l.len()).max().unwrap_or(0);
        for (l, t) in &self.lines {
            writeln!(f, "  {:<w$}  {t}", format!("{l}:"), w = w + 1)?;
        }
        Ok(())
    }
}

/// A byte count as "12.3 MB".
pub fn human_bytes(b: f64) -> String {
    if b < 1e3 {
        format!("{b:.0} B")
    } else if b < 1e6 {
        format!("{:.1} kB", b / 1e3)
    } else if b < 1e9 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.2} GB", b / 1e9)
    }
}

/// A duration in seconds as "42 s", "12.5 min" or "3.2 h".
pub fn human_seconds(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.1} s")
    } else if s < 5400.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

fn spring_name(p: &PolymerParams) -> String {
    let what = if p.beads == 2 {
        "dumbbells".to_string()
    } else {
        format!("chains, M = {} beads", p.beads)
    };
    match p.spring {
        Spring::Hookean => format!("Hookean {what}"),
        Spring::Fene { b } => format!("FENE {what}, b = {b}"),
    }
}

/// Memory of the configuration fields (Q: 3 f64 per spring per chain) and of the shared noise
/// table (3 f64 per spring per field), in bytes; with the control fields (`hookean`: at every
/// point, `equilibrium`: one point).
fn field_bytes(p: &PolymerParams, points: usize) -> (f64, f64) {
    let springs = (p.beads - 1) as f64;
    if p.model == PolymerModel::Conformation {
        // one 3×3 moment per Rouse mode per point, no noise table
        return (9.0 * F64 * springs * points as f64, 0.0);
    }
    let f = p.fields as f64;
    let control = match p.variance_reduction {
        crate::polymer::VarianceReduction::None => 0.0,
        crate::polymer::VarianceReduction::Equilibrium => 1.0,
        crate::polymer::VarianceReduction::Hookean => points as f64,
    };
    (
        3.0 * F64 * springs * f * (points as f64 + control),
        3.0 * F64 * springs * f,
    )
}

/// The estimate line, with the caveats that apply.
fn wall_line(est: f64, p: Option<&PolymerParams>) -> String {
    let fene = p.is_some_and(|p| !p.spring.is_hookean());
    format!(
        "≈ {} (an estimate: the calibration extrapolated to every step{}; other load on the machine changes it)",
        human_seconds(est),
        if fene {
            "; FENE corrector sweeps grow as the chains stretch, so it can be low"
        } else {
            ""
        }
    )
}

/// Number of flow steps the driver takes to reach `t_end` with step `dt` (its loop runs while
/// t < t_end − 1e-9 Δt).
fn flow_steps(t_end: f64, dt: f64) -> u64 {
    ((t_end / dt) - 1e-9).ceil().max(0.0) as u64
}

/// Calibration: run `cycle` steps once as warm-up (thread pool, caches), then whole cycles
/// until `budget` has passed (at least one, at most `max_steps` in all). Returns (steps
/// timed, time), or the warm-up itself when it already took longer than the budget.
fn calibrate(
    cycle: u64,
    max_steps: u64,
    budget: Duration,
    mut step: impl FnMut() -> Result<(), RunError>,
) -> Result<(u64, Duration), RunError> {
    let cycle = cycle.max(1);
    let t0 = Instant::now();
    let mut done = 0u64;
    for _ in 0..cycle.min(max_steps) {
        step()?;
        done += 1;
    }
    let warm = t0.elapsed();
    if warm >= budget || done >= max_steps {
        return Ok((done, warm));
    }
    let t1 = Instant::now();
    let mut timed = 0u64;
    while (timed == 0 || t1.elapsed() < budget) && done + cycle <= max_steps {
        for _ in 0..cycle {
            step()?;
        }
        done += cycle;
        timed += cycle;
    }
    if timed == 0 {
        return Ok((done, warm));
    }
    Ok((timed, t1.elapsed()))
}

/// The plan of a channel scene, with a calibration of at most about `budget` of stepping.
pub fn check_channel(scene: &ChannelScene, budget: Duration) -> Result<CheckReport, RunError> {
    let mut r = CheckReport::default();
    let kind = match scene.kind {
        ChannelKind::Couette => "Couette",
        ChannelKind::Poiseuille => "Poiseuille",
    };
    let solver = match scene.solver {
        ChannelSolver::Sph => "SPH",
        ChannelSolver::Channel1d => "1-D finite-difference reference solver",
    };
    let mut flow = format!("start-up {kind}, {solver}, Re = {}", scene.re);
    if let Some(wi) = scene.wi {
        let _ = write!(flow, ", Wi = {wi}, β = {}", scene.beta);
    }
    let _ = write!(flow, "; to t = {} L/U", scene.t_end);
    r.lines.push(("flow", flow));

    let t_setup = Instant::now();
    let mut run = ChannelRun::new(scene)?;
    let setup = t_setup.elapsed();
    let dt = run.dt();
    let (points, extra_bytes) = match &run {
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let n = sim.particles().len();
            let nf = sim.fluid_count();
            let cols = (nf as f64 / scene.particles_across as f64).round();
            r.lines.push((
                "particles",
                format!(
                    "{nf} fluid + {} wall = {n} ({} across, {cols} columns, spacing {:.4} L)",
                    n - nf,
                    scene.particles_across,
                    sim.spacing()
                ),
            ));
            (nf, SPH_ARRAYS * F64 * n as f64)
        }
        ChannelRun::OneD(c) => {
            r.lines.push((
                "grid",
                format!(
                    "{} cells across (1-D, Δy = {:.4} L), polymer at the cell centres",
                    c.n, c.dy
                ),
            ));
            (c.n, 4.0 * F64 * c.n as f64)
        }
    };
    let substeps = scene.polymer.as_ref().map_or(1, |p| p.substeps) as u64;
    if let (Some(p), Some(wi)) = (&scene.polymer, scene.wi) {
        let micro = match p.model {
            PolymerModel::Fields => format!(
                "model \"fields\": N_f = {} fields per point → {} chains",
                p.fields,
                p.fields * points
            ),
            PolymerModel::Conformation => format!(
                "model \"conformation\" (Oldroyd-B, {} mode{}: exact second moments, no noise, SE columns 0): {} moment tensors",
                p.beads - 1,
                if p.beads == 2 { "" } else { "s" },
                (p.beads - 1) * points
            ),
        };
        r.lines.push((
            "polymer",
            format!(
                "{}, {micro}; G_p = {:.4} η₀U/L, λ₁ = {:.4} L/U",
                spring_name(p),
                stress_prefactor(p, wi, scene.beta),
                wi * p.longest_relaxation()
            ),
        ));
    } else {
        r.lines.push(("polymer", "none (Newtonian)".into()));
    }
    // the time step and what limits it
    let dt_line = match &run {
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let l = sim.limits();
            let fmt_lim = |v: f64| {
                if v.is_finite() {
                    format!("{v:.3e}")
                } else {
                    "none".to_string()
                }
            };
            let viscous_rule = if scene.solvent_viscous_limit {
                format!(
                    "0.125h²ρ₀/η_v with η_v = η_s + G_p(M−1)Δt_Q = {:.4} η₀ (sph.viscous_limit = \"solvent\")",
                    l.viscous_viscosity
                )
            } else {
                "0.125h²ρ₀/η₀".to_string()
            };
            let mut limits = format!(
                "CFL 0.25h/c = {}, viscous {viscous_rule} = {}, body force 0.25√(h/|f|) = {}",
                fmt_lim(l.cfl),
                fmt_lim(l.viscous),
                fmt_lim(l.body_force)
            );
            if let crate::sph::Viscosity::Implicit { tolerance, .. } = scene.viscosity {
                let _ = write!(
                    limits,
                    "; the viscous limit is not binding: sph.viscosity = \"implicit\" (backward Euler, relative residual {tolerance:e}; {:.1}× the viscous limit)",
                    l.stable() / l.viscous
                );
                if l.explicit_viscous.is_finite() {
                    let _ = write!(
                        limits,
                        ", the polymer's explicit viscous response limits Δt to {}",
                        fmt_lim(l.explicit_viscous)
                    );
                }
            }
            if !scene.solvent_viscous_limit && scene.polymer.is_some() && scene.beta > 0.0 {
                // What the solvent rule would allow (README "SPH time step").
                let mut alt = scene.clone();
                alt.solvent_viscous_limit = true;
                let cfg = super::channel::sph_config(&alt);
                if let Ok(a) = crate::sph::TimeStepLimits::with_viscous_limit(
                    l.h,
                    l.sound_speed,
                    cfg.re,
                    1.0,
                    cfg.body_force(),
                    &cfg.viscous_limit,
                ) {
                    if a.stable() > 1.05 * l.stable() {
                        let _ = write!(
                            limits,
                            "; sph.viscous_limit = \"solvent\" would allow Δt = {:.4e} ({:.1}× larger: the {} limit)",
                            a.stable(),
                            a.stable() / l.stable(),
                            a.limiting()
                        );
                    }
                }
            }
            match scene.dt {
                Some(d) => format!(
                    "Δt = {d:.4e} L/U, set by the scene (sph.dt); stability limit {:.4e} ({}); limits: {limits}",
                    l.stable(),
                    l.limiting()
                ),
                None => format!(
                    "Δt = {dt:.4e} L/U, limited by the {} condition; limits: {limits}",
                    l.limiting()
                ),
            }
        }
        ChannelRun::OneD(c) => {
            let diffusion = 0.2 * scene.re * c.dy * c.dy;
            let why = if scene.dt.is_some_and(|d| d <= dt) {
                "set by the scene (sph.dt)"
            } else if dt < diffusion {
                "limited by the elastic-wave condition 0.5Δy/√(G_p/Re)"
            } else {
                "limited by the diffusion condition 0.2 Re Δy²"
            };
            format!("Δt = {dt:.4e} L/U, {why}")
        }
    };
    r.lines.push(("time step", dt_line));
    let n_flow = flow_steps(scene.t_end, dt);
    let rows = (scene.t_end / scene.output_interval).round() as u64 + 1;
    let n_poly = if scene.polymer.is_some() {
        n_flow / substeps
    } else {
        0
    };
    r.lines.push((
        "steps",
        if scene.polymer.is_some() {
            format!(
                "{n_flow} flow steps, {n_poly} polymer steps (fields advanced every {substeps} flow step{}, Δt_Q = {:.4e} L/U)",
                if substeps == 1 { "" } else { "s" },
                dt * substeps as f64
            )
        } else {
            format!("{n_flow} flow steps")
        },
    ));
    let (fb, nb) = match &scene.polymer {
        Some(p) => {
            let springs = (p.beads - 1) as f64;
            match p.model {
                PolymerModel::Fields => {
                    let updates = n_poly as f64 * (p.fields * points) as f64 * springs;
                    r.lines.push((
                        "spring-updates",
                        format!(
                            "{updates:.3e} (polymer steps × chains × {} spring{})",
                            p.beads - 1,
                            if p.beads == 2 { "" } else { "s" }
                        ),
                    ));
                }
                PolymerModel::Conformation => {
                    let updates = n_poly as f64 * points as f64 * springs;
                    r.lines.push((
                        "moment-updates",
                        format!(
                            "{updates:.3e} (polymer steps × points × {} Rouse mode{}, one 3×3 congruence each)",
                            p.beads - 1,
                            if p.beads == 2 { "" } else { "s" }
                        ),
                    ));
                }
            }
            field_bytes(p, points)
        }
        None => (0.0, 0.0),
    };
    r.lines.push((
        "memory",
        if scene.polymer.is_some() {
            format!(
                "{} in all: {} {}, noise table {}, {} {}",
                human_bytes(fb + nb + extra_bytes),
                match scene.polymer.as_ref().map(|p| p.model) {
                    Some(PolymerModel::Conformation) => "moment arrays (9 f64 per mode per point)",
                    _ => "field arrays (Q, 3 f64 per spring per chain)",
                },
                human_bytes(fb),
                human_bytes(nb),
                if scene.solver == ChannelSolver::Sph {
                    "particle arrays"
                } else {
                    "grid arrays"
                },
                human_bytes(extra_bytes)
            )
        } else {
            format!("{} (particle arrays)", human_bytes(extra_bytes))
        },
    ));
    r.lines.push((
        "output",
        format!(
            "{rows} rows every {} L/U (profile.csv with {} bins, history.csv){}",
            scene.output_interval,
            match scene.solver {
                ChannelSolver::Sph => scene.bins,
                ChannelSolver::Channel1d => scene.particles_across,
            },
            if scene.vtk {
                format!(", {rows} particle snapshots (.vtu) + particles.pvd")
            } else {
                String::new()
            }
        ),
    ));
    // calibration
    let (timed, took) = calibrate(substeps, n_flow, budget, || run.step())?;
    let bins = match scene.solver {
        ChannelSolver::Sph => scene.bins,
        ChannelSolver::Channel1d => scene.particles_across,
    };
    let t_frame = Instant::now();
    let f = run.frame(scene, bins);
    std::hint::black_box(&f);
    let per_frame = t_frame.elapsed().as_secs_f64();
    let per_step = took.as_secs_f64() / timed.max(1) as f64;
    let est = setup.as_secs_f64() + per_step * n_flow as f64 + per_frame * rows as f64;
    r.estimated_seconds = est;
    r.lines.push((
        "calibration",
        format!(
            "set-up {:.2} s; {timed} flow steps{} in {:.2} s ({:.3e} s per flow step); one output sample {:.1e} s; {} threads",
            setup.as_secs_f64(),
            if scene.polymer.is_some() {
                format!(" ({} polymer steps)", timed / substeps)
            } else {
                String::new()
            },
            took.as_secs_f64(),
            per_step,
            per_frame,
            rayon::current_num_threads()
        ),
    ));
    r.lines
        .push(("wall time", wall_line(est, scene.polymer.as_ref())));
    Ok(r)
}

/// The plan of a homogeneous scene, with a calibration of at most about `budget`.
pub fn check_homogeneous(
    scene: &HomogeneousScene,
    budget: Duration,
) -> Result<CheckReport, RunError> {
    let mut r = CheckReport::default();
    let p = &scene.polymer;
    let flow = match scene.flow {
        FlowType::Shear => "start-up shear",
        FlowType::PlanarExtension => "start-up planar extension",
        FlowType::UniaxialExtension => "start-up uniaxial extension",
        FlowType::None => "no flow (equilibrium / relaxation)",
    };
    let mut line = format!(
        "{flow}, rate·λ_H = {}, to t = {} λ_H",
        scene.rate, scene.t_end
    );
    if let Some(fs) = scene.flow_stop {
        let _ = write!(line, ", flow stops at t = {fs} λ_H");
    }
    r.lines.push(("flow", line));
    r.lines.push((
        "polymer",
        format!(
            "{}, N_f = {} fields (one material point); λ₁ = {:.4} λ_H",
            spring_name(p),
            p.fields,
            p.longest_relaxation()
        ),
    ));
    r.lines.push((
        "time step",
        format!("Δt = {} λ_H, set by the scene (scene.dt)", scene.dt),
    ));
    r.lines.push((
        "steps",
        format!("{} polymer steps (no flow solver)", scene.steps),
    ));
    let updates = scene.steps as f64 * p.fields as f64 * (p.beads - 1) as f64;
    r.lines.push((
        "spring-updates",
        format!("{updates:.3e} (steps × fields × {} springs)", p.beads - 1),
    ));
    let (fb, nb) = field_bytes(p, 1);
    r.lines.push((
        "memory",
        format!(
            "{} in all: field arrays {} (Q, 3 f64 per spring per field), noise table {}",
            human_bytes(fb + nb),
            human_bytes(fb),
            human_bytes(nb)
        ),
    ));
    let rows = scene.steps / scene.output_every + 1;
    r.lines.push((
        "output",
        format!(
            "{rows} rows every {} λ_H (history.csv{})",
            scene.output_interval,
            if scene.molecular {
                ", with molecular observables"
            } else {
                ""
            }
        ),
    ));
    let t_setup = Instant::now();
    let mut state = HomogeneousState::new(scene);
    let setup = t_setup.elapsed();
    let integ = p.integrator();
    let (timed, took) = calibrate(1, scene.steps, budget, || state.advance(scene, &integ))?;
    let t_row = Instant::now();
    std::hint::black_box(history_row_cv(
        scene,
        &state.fields,
        state.control.as_ref(),
        0.0,
        0.0,
    ));
    let per_row = t_row.elapsed().as_secs_f64();
    let per_step = took.as_secs_f64() / timed.max(1) as f64;
    let est = setup.as_secs_f64() + per_step * scene.steps as f64 + per_row * rows as f64;
    r.estimated_seconds = est;
    r.lines.push((
        "calibration",
        format!(
            "set-up {:.2} s; {timed} steps in {:.2} s ({per_step:.3e} s per step); one output row {per_row:.1e} s; {} threads",
            setup.as_secs_f64(),
            took.as_secs_f64(),
            rayon::current_num_threads()
        ),
    ));
    r.lines.push(("wall time", wall_line(est, Some(p))));
    Ok(r)
}

/// `run --check` of a cylinder scene: the set-up, the time step and its limits, and the wall
/// time from timing the real coupled step for `budget` (at least 3 steps).
pub fn check_cylinder(
    scene: &crate::scene::CylinderScene,
    budget: Duration,
) -> Result<CheckReport, RunError> {
    use crate::run::cylinder::CylinderRun;
    let mut r = CheckReport::default();
    let mut run = CylinderRun::new(scene)?;
    let sim = &run.0.sim;
    let l = *sim.limits();
    let (nx, ny) = sim.config().lattice_size();
    r.lines.push((
        "scene",
        format!(
            "confined cylinder, blockage R/H = {}, cell {} R, Re = {}, {}",
            scene.blockage,
            scene.cell_length,
            scene.re,
            match (&scene.polymer, scene.wi) {
                (Some(p), Some(wi)) => format!(
                    "polymer M = {}, {:?}, Wi = {wi}, β = {}",
                    p.beads, p.spring, scene.beta
                ),
                _ => "Newtonian".to_string(),
            }
        ),
    ));
    r.lines.push((
        "particles",
        format!(
            "{} fluid ({} per radius, lattice {nx} × {ny}), {} wall",
            sim.fluid_count(),
            scene.particles_per_radius,
            sim.system().particles().len() - sim.fluid_count()
        ),
    ));
    r.lines.push((
        "time step",
        format!(
            "dt = {:.4e} R/U ({} limit; CFL 0.25h/c = {:.3e} with c = {:.4} U, viscous {:.3e}, body force {:.3e})",
            l.dt,
            l.limiting(),
            l.cfl,
            l.sound_speed,
            l.viscous,
            l.body_force
        ),
    ));
    let steps = (scene.t_end / l.dt).ceil();
    let start = Instant::now();
    let mut n = 0u64;
    while n < 3 || (start.elapsed() < budget && n < 10_000) {
        Solver::step(&mut run)?;
        n += 1;
    }
    let per = start.elapsed().as_secs_f64() / n as f64;
    r.estimated_seconds = per * steps;
    r.lines.push((
        "estimate",
        format!(
            "{steps:.0} steps × {:.3e} s = {:.0} s on {} thread(s) (timed over {n} steps; output rows add their cost)",
            per,
            r.estimated_seconds,
            rayon::current_num_threads()
        ),
    ));
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_matches_the_driver_loop() {
        // t_end a whole multiple of dt: exactly t_end/dt steps; otherwise one more
        assert_eq!(flow_steps(1.0, 0.25), 4);
        assert_eq!(flow_steps(1.0, 0.3), 4);
        assert_eq!(flow_steps(0.3, 0.1), 3);
    }

    #[test]
    fn units() {
        assert_eq!(human_bytes(2.5e6), "2.5 MB");
        assert_eq!(human_seconds(30.0), "30.0 s");
        assert_eq!(human_seconds(600.0), "10.0 min");
        assert_eq!(human_seconds(7200.0), "2.0 h");
    }
}
