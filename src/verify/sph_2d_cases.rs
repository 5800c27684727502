//! Verification cases that exercise the transverse (`y`) components of the SPH momentum
//! equation and its pressure term, which the plane channel flows leave untested (there
//! `v_y ≈ 0` and the pressure is uniform). All three are deterministic Newtonian runs (no
//! polymer noise) against exact references:
//!
//! * `sph_hydrostatic_balance`: a channel at rest under a gravity `(0, −g)` relaxes to
//!   `dp/dy = −ρ g` (the `y` pressure term against the body force, and the wall pressure);
//! * `sph_stokes_mode_decay`: the slowest even Stokes eigenmode of the periodic channel decays
//!   at `σ = ν(k² + m²)` (the viscous term of both components, the pressure of a 2-D flow);
//! * `sph_normal_stress_balance`: a prescribed polymer stress `τ_yy = s y` in a channel at rest
//!   is balanced by `dp/dy = dτ_yy/dy` (the normal polymer stress term of the `y` equation).
//!
//! All runs use the Poiseuille channel (both walls at rest) with its `x` body force replaced
//! through [`crate::sph::SphSystem::set_body_force`]; its sound speed and time step were chosen
//! for `|f| = 8/Re`, the magnitude used here (METHOD.md §4.4: `c² ≥ |f|L/δ`).
//!
//! **Mutation record** (2026-12-24, each applied alone to `src/sph/equations.rs`, quick tier;
//! `verification/sph_newtonian_channel.rs` passed under every one of them):
//!
//! | mutation | fails |
//! |---|---|
//! | `ay -= pt * gy;` → `ay -= 1.05 * pt * gy;` | hydrostatic (slope error 4.9e-2 at 20 across vs 2.4e-3), normal stress |
//! | `(pa + nb.p_rho2)` → `(2.0 * pa)` | all three (rest runs leave the density band; σ −7.4 % at 40 across) |
//! | `ay += visc * dvy_v;` → `ay += 1.05 * visc * dvy_v;` | Stokes mode (σ +3.09 % at 40 across vs 3.7e-3) |
//! | `(txy * gx + tyy * gy)` → `(txy * gx - tyy * gy)` in `ay` | normal stress (slope error 2.0) |

use super::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};
use crate::analytic::stokes_mode::StokesChannelMode;
use crate::sph::{ChannelConfig, ChannelSim, EquationOfState, SphError};
use crate::stats::linear_fit;

/// A channel with both walls at rest and no body force, `columns` particle columns.
fn rest_channel(ny: usize, re: f64, columns: usize) -> Result<ChannelSim, SphError> {
    let cfg = ChannelConfig {
        columns,
        eos: EquationOfState::Linear,
        ..ChannelConfig::poiseuille(re, ny)
    };
    let mut sim = ChannelSim::new(&cfg)?;
    sim.system_mut().set_body_force([0.0, 0.0])?;
    Ok(sim)
}

/// One row-bin of the fluid particles: mean `y`, mean pressure (background removed), count.
#[derive(Clone, Copy, Debug)]
struct RowBin {
    y: f64,
    p: f64,
}

/// Bin the fluid particles into `n` equal bins of `y ∈ [0, 1]` (one per lattice row when
/// `n = N_y`) and return the mean `y` and mean `p − p_b` of each non-empty bin.
fn row_bins(sim: &ChannelSim, n: usize) -> Vec<RowBin> {
    let p = sim.particles();
    let p_bg = sim.background_pressure();
    let mut acc = vec![(0.0, 0.0, 0usize); n];
    for i in 0..p.fluid_count() {
        let k = ((p.y()[i] * n as f64).max(0.0) as usize).min(n - 1);
        acc[k].0 += p.y()[i];
        acc[k].1 += p.p()[i];
        acc[k].2 += 1;
    }
    acc.into_iter()
        .filter(|a| a.2 > 0)
        .map(|(y, pr, c)| RowBin {
            y: y / c as f64,
            p: pr / c as f64 - p_bg,
        })
        .collect()
}

/// Largest particle speed `|v|` over the fluid particles.
fn max_speed(sim: &ChannelSim) -> f64 {
    let p = sim.particles();
    (0..p.fluid_count())
        .map(|i| p.vx()[i].hypot(p.vy()[i]))
        .fold(0.0, f64::max)
}

/// What a rest-state run measured.
struct RestRun {
    /// `(t, max |v|)` samples.
    speed: Vec<(f64, f64)>,
    bins: Vec<RowBin>,
    /// Sound speed `c` of the run.
    c: f64,
    /// Interaction radius `3h` (interior = bins at least this far from both walls).
    radius: f64,
    steps: u64,
}

/// A channel at rest (`Re`, `N_y`, 10 columns) with body force `(0, −g)` and, if
/// `tau_slope ≠ 0`, a prescribed polymer stress `τ_yy = tau_slope · y` (written at every fluid
/// particle's current `y` before each step, walls by the configured rule), run to `t_end`.
fn rest_run(ny: usize, re: f64, g: f64, tau_slope: f64, t_end: f64) -> Result<RestRun, SphError> {
    let mut sim = rest_channel(ny, re, 10)?;
    sim.system_mut().set_body_force([0.0, -g])?;
    let c = sim.system().params().sound_speed;
    let radius = sim.system().kernel().radius;
    let write_tau = |sim: &mut ChannelSim| -> Result<(), SphError> {
        if tau_slope != 0.0 {
            let y: Vec<f64> = sim.particles().y()[..sim.fluid_count()].to_vec();
            let tau = sim.tau_mut();
            for (i, yi) in y.iter().enumerate() {
                tau.xx[i] = 0.0;
                tau.xy[i] = 0.0;
                tau.yy[i] = tau_slope * yi;
            }
            sim.sync_wall_tau()?;
        }
        Ok(())
    };
    let mut speed = vec![(0.0, 0.0)];
    let samples = 100;
    let dt = sim.dt();
    for s in 1..=samples {
        let t_next = t_end * s as f64 / samples as f64;
        while sim.time() < t_next - 1e-6 * dt {
            write_tau(&mut sim)?;
            let remaining = t_next - sim.time();
            if remaining < dt {
                sim.advance_to(t_next)?;
            } else {
                sim.step()?;
            }
        }
        speed.push((sim.time(), max_speed(&sim)));
    }
    write_tau(&mut sim)?;
    Ok(RestRun {
        speed,
        bins: row_bins(&sim, ny),
        c,
        radius,
        steps: sim.step_count(),
    })
}

/// The measured balance of one rest run against an exact pressure profile `p_exact(y)`
/// (known up to a constant): interior slope (least squares over the bins at least one kernel
/// support from both walls, the reference fitted to `p_exact` at the same `y`), the
/// wall-to-wall difference `p̄(first row) − p̄(last row)`, both relative to `scale`, and the
/// final largest speed.
struct Balance {
    slope: f64,
    slope_ref: f64,
    slope_rel_err: f64,
    diff: f64,
    diff_ref: f64,
    diff_rel_err: f64,
    residual_speed: f64,
}

fn balance(run: &RestRun, p_exact: impl Fn(f64) -> f64, scale: f64) -> Balance {
    let pairs = pair_means(&run.bins);
    let exact_pairs: Vec<f64> = run
        .bins
        .windows(2)
        .map(|w| 0.5 * (p_exact(w[0].y) + p_exact(w[1].y)))
        .collect();
    let interior: Vec<usize> = (0..pairs.len())
        .filter(|&j| pairs[j].y >= run.radius && pairs[j].y <= 1.0 - run.radius)
        .collect();
    let y: Vec<f64> = interior.iter().map(|&j| pairs[j].y).collect();
    let p: Vec<f64> = interior.iter().map(|&j| pairs[j].p).collect();
    let pe: Vec<f64> = interior.iter().map(|&j| exact_pairs[j]).collect();
    let slope = linear_fit(&y, &p).slope;
    let slope_ref = linear_fit(&y, &pe).slope;
    let last = pairs.len() - 1;
    let diff = pairs[0].p - pairs[last].p;
    let diff_ref = exact_pairs[0] - exact_pairs[last];
    Balance {
        slope,
        slope_ref,
        slope_rel_err: (slope - slope_ref).abs() / scale,
        diff,
        diff_ref,
        diff_rel_err: (diff - diff_ref).abs() / scale,
        residual_speed: run.speed.last().map_or(f64::NAN, |s| s.1),
    }
}

/// Means of adjacent rows, `((y_j + y_{j+1})/2, (p_j + p_{j+1})/2)`. This removes the
/// row-alternating pressure `(−1)^j` exactly: on a lattice that mode is in the null space of
/// the symmetric pressure gradient `Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W_ab` (the same-parity
/// rows enter with `2p_a` and sum to zero, the opposite-parity rows cancel), so it exerts no
/// force, is not damped, and the start-up transient leaves it behind (measured: the rows pair
/// up in a staircase of amplitude ≈ 0.1 ρ₀gL at 10 across); a linear profile is unchanged.
fn pair_means(bins: &[RowBin]) -> Vec<RowBin> {
    bins.windows(2)
        .map(|w| RowBin {
            y: 0.5 * (w[0].y + w[1].y),
            p: 0.5 * (w[0].p + w[1].p),
        })
        .collect()
}

/// A failed run: one failing check that names the error.
fn failed_run(out: &mut CaseOutcome, what: &str, e: &SphError) {
    out.checks.push(Check::abs(
        format!("{what} completes without a solver error ({e})"),
        f64::NAN,
        0.0,
        0.0,
    ));
}

// ---------------------------------------------------------------------------------------------
// Case 1: hydrostatic balance

/// `Re` of the hydrostatic and normal-stress cases (`ρ₀ = 1`, `ν = 1`: the lowest acoustic
/// mode, `k = π`, is damped at `νk²/2 ≈ 4.9`).
const REST_RE: f64 = 1.0;
/// Gravity `g = 8/Re` (`ρ₀ g L = 8`, the magnitude the Poiseuille channel's sound speed is
/// chosen for: `c² = 800`, so `ρ` varies by `gL/c² = 1 %` across the channel).
const REST_G: f64 = 8.0 / REST_RE;
/// Run time: the acoustic start-up transient (`|v|` up to ~0.1 U) is damped by ~`e^{−4.9 t}`.
const REST_T_END: f64 = 1.5;

/// Exact hydrostatic pressure for the linear EOS `p = c²(ρ − ρ₀)`: `dp/dy = −ρ g` gives
/// `ρ = A e^{−g y/c²}`; mass conservation `∫₀¹ ρ dy = ρ₀` gives `A = ρ₀ a/(1 − e^{−a})`,
/// `a = g/c²`. (Only differences of `p` are compared, so the mass constraint drops out of the
/// checks; it fixes `A`, which enters the differences at `O(a)`.)
pub fn hydrostatic_pressure(y: f64, rho0: f64, g: f64, c: f64) -> f64 {
    let a = g / (c * c);
    let amp = rho0 * a / (-(-a).exp_m1());
    c * c * (amp * (-a * y).exp() - rho0)
}

/// Committed ceiling on the hydrostatic interior slope error `|dp/dy − dp/dy_exact|/(ρ₀g)` at
/// `n` across: 1.3× the value measured 2026-12-24 (Re = 1, g = 8, t = 1.5, 10 columns,
/// quintic, pair-averaged rows; 3.56e-3, 1.80e-3, 1.15e-3 at 10, 20, 40 across). The
/// mutation `ay -= 1.05 * pt * gy` shifts the slope by 1/1.05 − 1 = −4.8 %.
fn hydro_slope_ceiling(n: usize) -> f64 {
    match n {
        10 => 4.7e-3,
        20 => 2.4e-3,
        _ => 1.5e-3,
    }
}

/// Committed ceiling on the wall-to-wall pressure-difference error, relative to `ρ₀gL`:
/// 1.3× the largest value measured 2026-12-24 at 10, 20, 40 across (5.76e-3, 5.56e-3,
/// 6.08e-3; unchanged to 1e-4 when run to t = 3.0). This near-wall offset does not fall with
/// `Δx` (the same ~0.6 % appears in the normal-stress case): it is held by a ceiling, and the
/// resolution check uses the interior slope.
const REST_DIFF_CEILING: f64 = 7.9e-3;

/// Committed ceiling on the largest particle speed at `t = 1.5` (U): 2× the value measured
/// 2026-12-24 in either rest case (hydrostatic 9.8e-6, 8.5e-6, 1.3e-4; normal stress 9.8e-6,
/// 1.1e-6, 1.5e-5 at 10, 20, 40 across), from a start-up transient of up to ~0.1 U. The
/// factor 2 (not 1.3) because the residual is the tail of a decaying oscillation, sensitive to
/// its phase at `t_end`; a run that has not reached rest is ≥ 1e-3.
fn rest_speed_ceiling(n: usize) -> f64 {
    match n {
        10 | 20 => 2e-5,
        _ => 2.6e-4,
    }
}

/// Checks that the error `errs[w]` at `ny[w]` across does not exceed the error at the
/// coarser `ny[w − 1]` (`what` names the error).
fn no_growth_checks(out: &mut CaseOutcome, what: &str, ny: &[usize], errs: &[f64]) {
    for w in 1..errs.len() {
        out.checks.push(Check::at_most(
            format!(
                "{what} at {} across does not exceed that at {} across",
                ny[w],
                ny[w - 1]
            ),
            errs[w],
            errs[w - 1],
            0.0,
        ));
    }
}

/// The three checks of a balance at rest (`kind` names the case): the interior slope
/// against its per-resolution ceiling `slope_ceiling`, the wall-to-wall difference and the
/// residual speed.
fn rest_checks(out: &mut CaseOutcome, kind: &str, n: usize, b: &Balance, slope_ceiling: f64) {
    out.checks.push(Check::at_most(
        format!("{kind} interior dp/dy relative error at {n} across"),
        b.slope_rel_err,
        0.0,
        slope_ceiling,
    ));
    out.checks.push(Check::at_most(
        format!("{kind} wall-to-wall pressure difference relative error at {n} across"),
        b.diff_rel_err,
        0.0,
        REST_DIFF_CEILING,
    ));
    out.checks.push(Check::at_most(
        format!("{kind} residual max |v| at t={REST_T_END}, {n} across (U)"),
        b.residual_speed,
        0.0,
        rest_speed_ceiling(n),
    ));
}

/// A balance run's pressure profile (relative to the lowest row) beside the exact one, as
/// table rows and a figure series.
fn rest_profile(
    table: &mut Table,
    prof: &mut Figure,
    n: usize,
    run: &RestRun,
    pe: &impl Fn(f64) -> f64,
) {
    let (p0, e0) = (run.bins[0].p, pe(run.bins[0].y));
    for r in &run.bins {
        table.rows.push(vec![n as f64, r.y, r.p - p0, pe(r.y) - e0]);
    }
    prof.series.push(Series {
        label: format!("SPH, {n} across"),
        x: run.bins.iter().map(|r| r.y).collect(),
        y: run.bins.iter().map(|r| r.p - p0).collect(),
        yerr: None,
        style: Style::Points,
    });
}

fn hydrostatic(tier: Tier) -> CaseOutcome {
    let ny: Vec<usize> = match tier {
        Tier::Quick => vec![10, 20],
        Tier::Full => vec![10, 20, 40],
    };
    let rho0 = REST_RE;
    let scale = rho0 * REST_G;
    let mut out = CaseOutcome::default();
    let mut table = Table {
        name: "hydrostatic_profile".into(),
        header: vec![
            "N_y".into(),
            "y (L)".into(),
            "p_sph - p_sph(first row) (eta0 U/L)".into(),
            "p_exact - p_exact(first row) (eta0 U/L)".into(),
        ],
        rows: vec![],
    };
    let mut prof = Figure {
        name: "hydrostatic_profile".into(),
        title: format!(
            "Hydrostatic balance, Re = {REST_RE}, g = {REST_G}: pressure at t = {REST_T_END}"
        ),
        x_label: "y (L)".into(),
        y_label: "p(y) − p(first row) (η₀U/L)".into(),
        ..Default::default()
    };
    let mut speed_fig = Figure {
        name: "hydrostatic_residual_speed".into(),
        title: "Hydrostatic balance: largest particle speed vs time".into(),
        x_label: "t (L/U)".into(),
        y_label: "max |v| (U)".into(),
        log_y: true,
        ..Default::default()
    };
    let mut errs = Vec::new();
    let mut headline = Vec::new();
    for &n in &ny {
        let run = match rest_run(n, REST_RE, REST_G, 0.0, REST_T_END) {
            Ok(r) => r,
            Err(e) => {
                failed_run(&mut out, &format!("hydrostatic run at {n} across"), &e);
                errs.push(f64::NAN);
                continue;
            }
        };
        let c = run.c;
        let pe = |y: f64| hydrostatic_pressure(y, rho0, REST_G, c);
        let b = balance(&run, pe, scale);
        headline.push(format!(
            "{n} across: dp/dy {:.5} vs {:.5} (err {:.2e}), wall-to-wall {:.5} vs {:.5} (err \
             {:.2e}), max |v| {:.1e} ({} steps)",
            b.slope,
            b.slope_ref,
            b.slope_rel_err,
            b.diff,
            b.diff_ref,
            b.diff_rel_err,
            b.residual_speed,
            run.steps
        ));
        rest_checks(&mut out, "hydrostatic", n, &b, hydro_slope_ceiling(n));
        errs.push(b.slope_rel_err);
        rest_profile(&mut table, &mut prof, n, &run, &pe);
        if n == ny[ny.len() - 1] {
            let ys: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
            let y0 = run.bins[0].y;
            prof.series.push(Series {
                label: "exact dp/dy = −ρ(y) g (linear EOS)".into(),
                y: ys.iter().map(|&y| pe(y) - pe(y0)).collect(),
                x: ys,
                yerr: None,
                style: Style::Line,
            });
        }
        speed_fig.series.push(Series {
            label: format!("{n} across"),
            x: run.speed.iter().skip(1).map(|s| s.0).collect(),
            y: run.speed.iter().skip(1).map(|s| s.1).collect(),
            yerr: None,
            style: Style::Line,
        });
    }
    no_growth_checks(&mut out, "hydrostatic interior slope error", &ny, &errs);
    out.headline = headline.join("; ");
    out.tables = vec![table];
    out.figures = vec![prof, speed_fig];
    out
}

// ---------------------------------------------------------------------------------------------
// Case 2: decay of a Stokes eigenmode

/// `Re` of the eigenmode case: `ν = 1/Re = 0.05`, `c = 10`, `σ = ν(k² + m²) = 2.92` for
/// `L_x = 1`, so the compressibility parameter `σ/(ck) = 0.047` is small.
const MODE_RE: f64 = 20.0;
/// Initial largest speed of the mode (U): the mode Reynolds number `ρ₀ A/(η k) = 3·10⁻³`.
const MODE_AMPLITUDE: f64 = 1e-3;
/// Fit window `[t0, t1]` of `ln a(t)`: two e-folds of the mode.
const MODE_T0: f64 = 0.05;
const MODE_T1: f64 = 0.7;
/// Committed ceiling on `|σ_SPH/σ − 1|` at `n` across: 1.3× the value measured 2026-12-24
/// (Re = 20, L_x = 1, amplitude 1e-3, fit over t ∈ [0.05, 0.7], quintic; −1.62e-2, −2.80e-3,
/// +2.92e-4 at 20, 40, 80 across, i.e. second order or better until the error changes sign).
/// At 80 across the ceiling is 1e-3 rather than 1.3 × 2.9e-4: the error has crossed zero (the
/// discretisation error and the O((σ/ck)²) compressibility error have opposite signs), and
/// 1e-3 is still 30× below the mutation's shift. The mutation `ay += 1.05 * visc * dvy_v`
/// raises σ by `0.05 D_v/D = +3.4 %` (first order, `D_v/D = 0.675`), which the 40-across
/// ceiling (3.7e-3) catches; at 20 across the two errors partly cancel.
fn mode_ceiling(n: usize) -> f64 {
    match n {
        20 => 2.1e-2,
        40 => 3.7e-3,
        _ => 1e-3,
    }
}

struct ModeRun {
    /// `(t, a(t)/a(0))`.
    amp: Vec<(f64, f64)>,
    sigma_fit: f64,
    sigma: f64,
    steps: u64,
}

/// Projection `a = Σ(u û + v v̂)/Σ(û² + v̂²)` of the fluid velocities on the unit mode.
fn project(sim: &ChannelSim, mode: &StokesChannelMode) -> f64 {
    let p = sim.particles();
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..p.fluid_count() {
        let [u, v] = mode.velocity(p.x()[i], p.y()[i]);
        num += p.vx()[i] * u + p.vy()[i] * v;
        den += u * u + v * v;
    }
    num / den
}

fn mode_run(ny: usize) -> Result<ModeRun, SphError> {
    // L_x = 1 (N_y columns): k = 2π, m = 4.358, D_v/D = 0.675.
    let mut sim = rest_channel(ny, MODE_RE, ny)?;
    let mode = StokesChannelMode::for_period(sim.system().lx());
    let (rho0, c) = (
        sim.system().params().rho0,
        sim.system().params().sound_speed,
    );
    let nu = 1.0 / MODE_RE;
    let a0 = MODE_AMPLITUDE / mode.max_speed();
    let params = *sim.system().params();
    {
        let n_fluid = sim.fluid_count();
        let p = sim.particles_mut();
        for i in 0..p.len() {
            let (x, y) = (p.x()[i], p.y()[i]);
            // Start on the incompressible mode's pressure (walls: its smooth extension), so the
            // acoustic start-up transient is small: ρ = ρ₀ + p/c².
            let rho = rho0 + a0 * mode.pressure(x, y, rho0, nu) / (c * c);
            p.rho_mut()[i] = rho;
            p.p_mut()[i] = params.pressure(rho);
            if i < n_fluid {
                let [u, v] = mode.velocity(x, y);
                p.vx_mut()[i] = a0 * u;
                p.vy_mut()[i] = a0 * v;
            }
        }
    }
    sim.refresh()?;
    let a_init = project(&sim, &mode);
    let mut amp = vec![(0.0, 1.0)];
    let samples = 70;
    for s in 1..=samples {
        sim.advance_to(MODE_T1 * s as f64 / samples as f64)?;
        amp.push((sim.time(), project(&sim, &mode) / a_init));
    }
    let (t, la): (Vec<f64>, Vec<f64>) = amp
        .iter()
        .filter(|(t, _)| *t >= MODE_T0 - 1e-9)
        .map(|&(t, a)| (t, a.ln()))
        .unzip();
    let fit = linear_fit(&t, &la);
    Ok(ModeRun {
        amp,
        sigma_fit: -fit.slope,
        sigma: mode.decay_rate(nu),
        steps: sim.step_count(),
    })
}

fn stokes_mode(tier: Tier) -> CaseOutcome {
    let ny: Vec<usize> = match tier {
        Tier::Quick => vec![20, 40],
        Tier::Full => vec![20, 40, 80],
    };
    let mut out = CaseOutcome::default();
    let mut fig = Figure {
        name: "stokes_mode_amplitude".into(),
        title: format!(
            "Stokes eigenmode decay (L_x = 1, k = 2π, Re = {MODE_RE}): a(t)/a(0) vs exp(−σt)"
        ),
        x_label: "t (L/U)".into(),
        y_label: "a(t)/a(0)".into(),
        log_y: true,
        ..Default::default()
    };
    let mut table = Table {
        name: "stokes_mode_amplitude".into(),
        header: vec![
            "N_y".into(),
            "t (L/U)".into(),
            "a_sph/a0".into(),
            "exp(-sigma t)".into(),
        ],
        rows: vec![],
    };
    let mut errs = Vec::new();
    let mut headline = Vec::new();
    let mut sigma = f64::NAN;
    for &n in &ny {
        let run = match mode_run(n) {
            Ok(r) => r,
            Err(e) => {
                failed_run(&mut out, &format!("Stokes-mode run at {n} across"), &e);
                errs.push(f64::NAN);
                continue;
            }
        };
        sigma = run.sigma;
        let rel = run.sigma_fit / run.sigma - 1.0;
        headline.push(format!(
            "{n} across: sigma {:.5} vs {:.5} ({:+.2e}, {} steps)",
            run.sigma_fit, run.sigma, rel, run.steps
        ));
        out.checks.push(Check::abs(
            format!("Stokes-mode decay rate sigma_SPH/sigma - 1 at {n} across"),
            rel,
            0.0,
            mode_ceiling(n),
        ));
        errs.push(rel.abs());
        for &(t, a) in &run.amp {
            table
                .rows
                .push(vec![n as f64, t, a, (-run.sigma * t).exp()]);
        }
        fig.series.push(Series {
            label: format!("SPH, {n} across: σ = {:.4}", run.sigma_fit),
            x: run.amp.iter().map(|a| a.0).collect(),
            y: run.amp.iter().map(|a| a.1).collect(),
            yerr: None,
            style: Style::Points,
        });
    }
    let ts: Vec<f64> = (0..=70).map(|i| MODE_T1 * i as f64 / 70.0).collect();
    fig.series.push(Series {
        label: format!("exact exp(−σt), σ = ν(k² + m²) = {sigma:.4}"),
        y: ts.iter().map(|&t| (-sigma * t).exp()).collect(),
        x: ts,
        yerr: None,
        style: Style::Line,
    });
    no_growth_checks(&mut out, "Stokes-mode |sigma error|", &ny, &errs);
    out.headline = headline.join("; ");
    out.tables = vec![table];
    out.figures = vec![fig];
    out
}

// ---------------------------------------------------------------------------------------------
// Case 3: normal polymer stress balance

/// Slope `s` of the prescribed `τ_yy = s y` (`s/ρ₀ = 8`, the body-force magnitude the sound
/// speed is chosen for).
const TAU_SLOPE: f64 = 8.0;
/// Committed ceiling on the normal-stress interior slope error `|dp/dy − s|/s` at `n` across:
/// 1.3× the value measured 2026-12-24 (Re = 1, s = 8, t = 1.5, 10 columns, quintic, walls
/// by linear extrapolation, pair-averaged rows; 1.99e-3, 3.76e-4, 2.03e-4 at 10, 20, 40
/// across). Flipping the sign of `τ_yy` in the `y` momentum equation flips the slope (200 %).
fn tau_slope_ceiling(n: usize) -> f64 {
    match n {
        10 => 2.6e-3,
        20 => 4.9e-4,
        _ => 2.7e-4,
    }
}

fn normal_stress(tier: Tier) -> CaseOutcome {
    let ny: Vec<usize> = match tier {
        Tier::Quick => vec![10, 20],
        Tier::Full => vec![10, 20, 40],
    };
    let mut out = CaseOutcome::default();
    let mut prof = Figure {
        name: "normal_stress_profile".into(),
        title: format!(
            "Prescribed τ_yy = {TAU_SLOPE} y at rest, Re = {REST_RE}: pressure at t = {REST_T_END}"
        ),
        x_label: "y (L)".into(),
        y_label: "p(y) − p(first row) (η₀U/L)".into(),
        ..Default::default()
    };
    let mut table = Table {
        name: "normal_stress_profile".into(),
        header: vec![
            "N_y".into(),
            "y (L)".into(),
            "p_sph - p_sph(first row) (eta0 U/L)".into(),
            "tau_yy - tau_yy(first row) (eta0 U/L)".into(),
        ],
        rows: vec![],
    };
    let mut errs = Vec::new();
    let mut headline = Vec::new();
    for &n in &ny {
        let run = match rest_run(n, REST_RE, 0.0, TAU_SLOPE, REST_T_END) {
            Ok(r) => r,
            Err(e) => {
                failed_run(&mut out, &format!("normal-stress run at {n} across"), &e);
                errs.push(f64::NAN);
                continue;
            }
        };
        // At rest ∇·(−pI + τ) = 0: p − τ_yy is uniform.
        let pe = |y: f64| TAU_SLOPE * y;
        let b = balance(&run, pe, TAU_SLOPE);
        headline.push(format!(
            "{n} across: dp/dy {:.5} vs {:.5} (err {:.2e}), wall-to-wall {:.5} vs {:.5} (err \
             {:.2e}), max |v| {:.1e}",
            b.slope,
            b.slope_ref,
            b.slope_rel_err,
            b.diff,
            b.diff_ref,
            b.diff_rel_err,
            b.residual_speed
        ));
        rest_checks(&mut out, "normal-stress", n, &b, tau_slope_ceiling(n));
        errs.push(b.slope_rel_err);
        rest_profile(&mut table, &mut prof, n, &run, &pe);
        if n == ny[ny.len() - 1] {
            let y0 = run.bins[0].y;
            prof.series.push(Series {
                label: "exact p − τ_yy uniform".into(),
                x: vec![0.0, 1.0],
                y: vec![pe(0.0) - pe(y0), pe(1.0) - pe(y0)],
                yerr: None,
                style: Style::Line,
            });
        }
    }
    no_growth_checks(&mut out, "normal-stress interior slope error", &ny, &errs);
    out.headline = headline.join("; ");
    out.tables = vec![table];
    out.figures = vec![prof];
    out
}

/// The cases of this module.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "sph_hydrostatic_balance",
            requirement: "A channel at rest under a uniform gravity (0, -g) shall relax to hydrostatic equilibrium dp/dy = -rho g: interior slope and wall-to-wall pressure difference within committed tolerances of the exact profile, residual speed below a committed bound, error not growing with resolution.",
            reference: "Exact equilibrium of the linear EOS p = c^2 (rho - rho0) under dp/dy = -rho g: rho = A exp(-g y/c^2), A from mass conservation (src/verify/sph_2d_cases.rs, hydrostatic_pressure).",
            tolerance: "Per resolution, committed ceilings 1.3x the values measured 2026-12-24 (Re = 1, g = 8, t = 1.5, 10 columns): interior slope error (pair-averaged rows, which removes the undamped row-alternating pressure null mode of the symmetric SPH gradient) 3.56e-3 / 1.80e-3 / 1.15e-3 at 10 / 20 / 40 across, and not growing with resolution; wall-to-wall difference 7.9e-3 (measured 5.6-6.1e-3 at every resolution: a near-wall offset that does not converge, held by a ceiling); residual max |v| 2x measured. A 5 % error in the y pressure term shifts the slope by 4.8 %.",
            run: hydrostatic,
        },
        Case {
            name: "sph_stokes_mode_decay",
            requirement: "The slowest even Stokes eigenmode of the periodic no-slip channel (L_x = 1, k = 2 pi) shall decay at sigma = nu (k^2 + m^2) within a committed relative tolerance, the error not growing with resolution.",
            reference: "Separable Stokes eigenmode psi = cos(kx) phi(y) exp(-sigma t), root m of k tanh(k/2) = -m tan(m/2) (src/analytic/stokes_mode.rs, unit-tested: BCs to 1e-12, Rayleigh quotient = k^2 + m^2).",
            tolerance: "Per resolution, |sigma_SPH/sigma - 1| below 1.3x the values measured 2026-12-24 (Re = 20, amplitude 1e-3 U, fit over t in [0.05, 0.7]): -1.62e-2 / -2.80e-3 at 20 / 40 across (full tier 80 across: +2.9e-4, ceiling 1e-3), and not growing with resolution. A 5 % error in the y viscous term raises sigma by 0.05 D_v/D = 3.4 % (D_v/D = 0.675 from src/analytic/stokes_mode.rs).",
            run: stokes_mode,
        },
        Case {
            name: "sph_normal_stress_balance",
            requirement: "A channel at rest with a prescribed polymer stress tau_yy = s y shall relax to dp/dy = d tau_yy/dy (p - tau_yy uniform) within committed tolerances, residual speed below a committed bound.",
            reference: "Exact: at rest the momentum balance is div(-p I + tau) = 0, so p - tau_yy is uniform.",
            tolerance: "Per resolution, committed ceilings 1.3x the values measured 2026-12-24 (Re = 1, s = 8, t = 1.5): interior slope error (pair-averaged rows) 1.99e-3 / 3.76e-4 / 2.03e-4 at 10 / 20 / 40 across, not growing with resolution; wall-to-wall difference 7.9e-3 (measured 5.2-6.2e-3, non-converging near-wall offset as in the hydrostatic case); residual max |v| 2x measured. A sign error in the tau_yy term flips the slope (200 %).",
            run: normal_stress,
        },
    ]
}
