//! Verification cases of the SPH core (Newtonian channel flows; issue: SPH core).
//!
//! The detailed per-time threshold tests live in `verification/sph_newtonian_channel.rs`;
//! this case is the spatial-convergence study and the profile figure of the report.

use super::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};
use crate::analytic::newtonian::{
    couette_steady_velocity, couette_velocity, poiseuille_steady_velocity, poiseuille_velocity,
};
use crate::sph::{ChannelConfig, ChannelKind, ChannelSim, Viscosity};
use crate::stats::loglog_fit;

fn exact(kind: ChannelKind, y: f64, t: f64, re: f64) -> f64 {
    match kind {
        ChannelKind::Couette => couette_velocity(y, t, re),
        ChannelKind::Poiseuille => poiseuille_velocity(y, t, re),
    }
}

/// Run to `t` and return (bin centres, SPH u, exact u, max |error|).
fn profile_at(
    kind: ChannelKind,
    ny: usize,
    re: f64,
    t: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
    let cfg = ChannelConfig {
        kind,
        ..ChannelConfig::couette(re, ny)
    };
    let mut sim = match ChannelSim::new(&cfg) {
        Ok(s) => s,
        Err(_) => return (vec![], vec![], vec![], f64::NAN),
    };
    if sim.advance_to(t).is_err() {
        return (vec![], vec![], vec![], f64::NAN);
    }
    let rows = sim.profile(sim.default_bins());
    let y: Vec<f64> = rows.iter().map(|r| r.y).collect();
    let u: Vec<f64> = rows.iter().map(|r| r.u).collect();
    let ex: Vec<f64> = y.iter().map(|&y| exact(kind, y, t, re)).collect();
    let err = u
        .iter()
        .zip(&ex)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (y, u, ex, err)
}

fn convergence(tier: Tier) -> CaseOutcome {
    let ny: Vec<usize> = match tier {
        Tier::Quick => vec![10, 20, 40],
        Tier::Full => vec![10, 20, 40, 80],
    };
    let re = 1.0;
    let mut out = CaseOutcome::default();
    let mut conv = Figure {
        name: "error_vs_spacing".into(),
        title: "SPH start-up channel flow: max bin error vs particle spacing (Re = 1)".into(),
        x_label: "particle spacing Δx (L)".into(),
        y_label: "max |u_SPH − u_exact| (U)".into(),
        log_x: true,
        log_y: true,
        series: vec![],
    };
    let mut table = Table {
        name: "error_vs_spacing".into(),
        header: vec![
            "flow (0 couette, 1 poiseuille)".into(),
            "t (L/U)".into(),
            "dx (L)".into(),
            "max_error (U)".into(),
        ],
        rows: vec![],
    };
    let mut headline = Vec::new();
    for (code, kind, t) in [
        (0.0, ChannelKind::Couette, 0.05),
        (1.0, ChannelKind::Poiseuille, 0.1),
    ] {
        let dx: Vec<f64> = ny.iter().map(|&n| 1.0 / n as f64).collect();
        let errs: Vec<f64> = ny.iter().map(|&n| profile_at(kind, n, re, t).3).collect();
        for (d, e) in dx.iter().zip(&errs) {
            table.rows.push(vec![code, t, *d, *e]);
        }
        // The order is fitted over 10–40 across. At 80 across (full tier) the errors level off
        // at ~2e-4 U in both flows (measured 2026-12-15: Couette 3.54e-4 → 1.95e-4,
        // Poiseuille 2.77e-4 → 2.03e-4 from 40 to 80 across), a resolution-independent floor
        // of the same size as the weak-compressibility error (Ma² = (U/c)² = 1 % of the
        // 1e-2-scale transient velocity change); a fit through it measured 1.38 / 0.88.
        // 80 across is held by its committed ceiling instead.
        let n_fit = ny.iter().filter(|&&n| n <= 40).count();
        let fit = loglog_fit(&dx[..n_fit], &errs[..n_fit]);
        let (lo, hi) = fit.slope_ci(0.95);
        headline.push(format!(
            "{kind:?} order {:.2} (95% CI [{lo:.2}, {hi:.2}])",
            fit.slope
        ));
        // Minimum order: 1.5 (Couette); 1.0 (Poiseuille). With the quadratic wall-velocity
        // extension (sph::walls::WallVelocityRule) the Poiseuille start-up errors fell at every
        // resolution (10/20/40 across: 1.07e-2/2.84e-3/7.29e-4 with Morris's per-pair linear
        // extension → 1.31e-3/4.71e-4/2.77e-4, measured 2026-12-15) and the steady error 50×,
        // but the remaining transient error near the wall converges at first order (observed
        // 1.12 over 10–40), so the order bound is 1 and the errors themselves are held by the
        // committed per-resolution ceilings below (1.3× the measurement).
        let min_order = match kind {
            ChannelKind::Couette => 1.5,
            ChannelKind::Poiseuille => 1.0,
        };
        out.checks.push(Check::at_least(
            format!("{kind:?} spatial order at t={t}"),
            fit.slope,
            min_order,
            0.0,
        ));
        for (&n, &e) in ny.iter().zip(&errs) {
            // Measured 2026-12-15 (Couette t = 0.05: 3.46e-3, 9.10e-4, 3.54e-4; Poiseuille
            // t = 0.1: 1.31e-3, 4.71e-4, 2.77e-4 at 10, 20, 40 across).
            let ceiling = match (kind, n) {
                (ChannelKind::Couette, 10) => Some(4.5e-3),
                (ChannelKind::Couette, 20) => Some(1.2e-3),
                (ChannelKind::Couette, 40) => Some(4.6e-4),
                (ChannelKind::Poiseuille, 10) => Some(1.7e-3),
                (ChannelKind::Poiseuille, 20) => Some(6.1e-4),
                (ChannelKind::Poiseuille, 40) => Some(3.6e-4),
                // 80 across (full tier): 1.3× the measurement of 2026-12-15 (1.95e-4, 2.03e-4).
                (ChannelKind::Couette, 80) => Some(2.6e-4),
                (ChannelKind::Poiseuille, 80) => Some(2.7e-4),
                _ => None,
            };
            if let Some(c) = ceiling {
                out.checks.push(Check::at_most(
                    format!("{kind:?} max error at {n} across, t={t}, committed ceiling (U)"),
                    e,
                    0.0,
                    c,
                ));
            }
        }
        out.checks.push(Check::at_most(
            format!("{kind:?} max error at 40 across, t={t} (U)"),
            errs[2],
            0.0,
            0.02,
        ));
        conv.series.push(Series {
            label: format!(
                "{kind:?}, t = {t}: order {:.2} [{lo:.2}, {hi:.2}]",
                fit.slope
            ),
            x: dx.clone(),
            y: errs.clone(),
            yerr: None,
            style: Style::Points,
        });
        let fitted: Vec<f64> = dx
            .iter()
            .map(|d| (fit.intercept + fit.slope * d.ln()).exp())
            .collect();
        conv.series.push(Series {
            label: format!("{kind:?} least-squares fit"),
            x: dx,
            y: fitted,
            yerr: None,
            style: Style::Dashed,
        });
    }
    // profile figure at 40 across
    let mut prof = Figure {
        name: "couette_profiles_40".into(),
        title: "Newtonian start-up Couette, 40 particles across, Re = 1".into(),
        x_label: "y (L)".into(),
        y_label: "u (U)".into(),
        ..Default::default()
    };
    let mut ptab = Table {
        name: "couette_profiles_40".into(),
        header: vec![
            "t (L/U)".into(),
            "y (L)".into(),
            "u_sph (U)".into(),
            "u_exact (U)".into(),
        ],
        rows: vec![],
    };
    for t in [0.05, 0.2, 1.0] {
        let (y, u, ex, _) = profile_at(ChannelKind::Couette, 40, re, t);
        for i in 0..y.len() {
            ptab.rows.push(vec![t, y[i], u[i], ex[i]]);
        }
        prof.series.push(Series {
            label: format!("SPH t = {t}"),
            x: y.clone(),
            y: u,
            yerr: None,
            style: Style::Points,
        });
        prof.series.push(Series {
            label: format!("series t = {t}"),
            x: y,
            y: ex,
            yerr: None,
            style: Style::Line,
        });
    }
    out.headline = headline.join("; ");
    out.tables = vec![table, ptab];
    out.figures = vec![conv, prof];
    out
}

/// The sampled times of the Re = 1 series over Re (the diffusive time is Re L²/η₀).
const TIMES_OVER_RE: [f64; 5] = [0.05, 0.1, 0.2, 0.5, 1.0];

fn max_bin_error(sim: &ChannelSim, f: impl Fn(f64) -> f64) -> f64 {
    sim.profile(sim.default_bins())
        .iter()
        .map(|r| (r.u - f(r.y)).abs())
        .fold(0.0, f64::max)
}

fn bin_u(sim: &ChannelSim) -> Vec<f64> {
    sim.profile(sim.default_bins())
        .iter()
        .map(|r| r.u)
        .collect()
}

fn implicit_cfg(
    kind: ChannelKind,
    re: f64,
    n: usize,
    v: Viscosity,
    dt: Option<f64>,
) -> ChannelConfig {
    ChannelConfig {
        kind,
        viscosity: v,
        dt,
        ..ChannelConfig::couette(re, n)
    }
}

/// Start-up at `re`, `n` across, with `v` at the stable step: (dt, limiting, errors at the
/// times, steady error at 1.5 Re, max density deviation, iterations per step, max per step).
#[allow(clippy::type_complexity)]
fn startup_errors(
    kind: ChannelKind,
    re: f64,
    n: usize,
    v: Viscosity,
) -> Option<(f64, &'static str, Vec<f64>, f64, f64, f64, usize)> {
    let mut sim = ChannelSim::new(&implicit_cfg(kind, re, n, v, None)).ok()?;
    let mut errs = vec![];
    let mut dev: f64 = 0.0;
    for t in TIMES_OVER_RE.iter().map(|t| t * re) {
        while sim.time() < t - 1e-12 {
            let next = (sim.time() + 20.0 * sim.dt()).min(t);
            sim.advance_to(next).ok()?;
            dev = dev.max(sim.max_density_deviation());
        }
        errs.push(max_bin_error(&sim, |y| exact(kind, y, t, re)));
    }
    sim.advance_to(1.5 * re).ok()?;
    dev = dev.max(sim.max_density_deviation());
    let steady = max_bin_error(&sim, |y| match kind {
        ChannelKind::Couette => couette_steady_velocity(y),
        ChannelKind::Poiseuille => poiseuille_steady_velocity(y),
    });
    let st = sim.system().viscous_solve_stats();
    Some((
        sim.dt(),
        sim.limits().limiting(),
        errs,
        steady,
        dev,
        st.iterations as f64 / st.solves.max(1) as f64,
        st.max_iterations,
    ))
}

/// The implicit solvent viscosity (`crate::sph::implicit`) on Newtonian start-up channel
/// flows at Re = 0.1 and its temporal order. The full tier adds the explicit runs (19 200
/// steps each) for the figure.
fn implicit_viscosity(tier: Tier) -> CaseOutcome {
    let re = 0.1;
    let n = 40;
    let mut out = CaseOutcome::default();
    let mut fig = Figure {
        name: "implicit_startup_errors".into(),
        title: "Start-up at Re = 0.1, 40 across: max bin error vs time".into(),
        x_label: "t/Re".into(),
        y_label: "max |u_SPH − u_exact| (U)".into(),
        log_x: true,
        log_y: true,
        series: vec![],
    };
    let mut table = Table {
        name: "implicit_startup_errors".into(),
        header: vec![
            "flow (0 couette, 1 poiseuille)".into(),
            "viscosity (0 explicit, 1 implicit)".into(),
            "t/Re".into(),
            "max_error (U)".into(),
        ],
        rows: vec![],
    };
    let mut headline = vec![];
    // Committed ceilings: 1.3× the implicit errors measured 2026-12-24 at the CFL step
    // (Couette 5.27e-3, 2.64e-3, 1.61e-3, 2.28e-4, 2.79e-5, steady 2.93e-5; Poiseuille
    // 1.24e-3, 1.73e-3, 1.61e-3, 7.48e-4, 9.88e-5, steady 1.44e-4 at t/Re = 0.05 … 1, 1.5).
    // The transient errors are backward Euler's first-order time error at this step (the
    // explicit run's are 3.9e-4 … 2.4e-5); the steady errors are the explicit run's (2.93e-5,
    // 1.43e-4): the same fixed point. The issue-3 thresholds (2 % of U transient, 1 % steady,
    // |ρ/ρ₀ − 1| ≤ 1 %) hold with a wide margin.
    let cases = [
        (
            0.0,
            ChannelKind::Couette,
            [6.9e-3, 3.4e-3, 2.1e-3, 3.0e-4, 3.6e-5],
            3.8e-5,
        ),
        (
            1.0,
            ChannelKind::Poiseuille,
            [1.6e-3, 2.2e-3, 2.1e-3, 9.7e-4, 1.3e-4],
            1.9e-4,
        ),
    ];
    let mut variants = vec![(1.0, Viscosity::implicit())];
    if tier == Tier::Full {
        variants.push((0.0, Viscosity::Explicit));
    }
    for (code, kind, ceilings, steady_ceiling) in cases {
        for &(vcode, v) in &variants {
            let Some((dt, limiting, errs, steady, dev, per_step, max_it)) =
                startup_errors(kind, re, n, v)
            else {
                out.checks.push(Check::at_most(
                    format!("{kind:?} {v:?} start-up runs"),
                    f64::NAN,
                    0.0,
                    0.0,
                ));
                continue;
            };
            for (t, e) in TIMES_OVER_RE.iter().zip(&errs) {
                table.rows.push(vec![code, vcode, *t, *e]);
            }
            fig.series.push(Series {
                label: format!(
                    "{kind:?}, {} (Δt = {dt:.2e}, {limiting})",
                    if vcode > 0.5 { "implicit" } else { "explicit" }
                ),
                x: TIMES_OVER_RE.to_vec(),
                y: errs.clone(),
                yerr: None,
                style: if vcode > 0.5 {
                    Style::Points
                } else {
                    Style::Dashed
                },
            });
            if vcode < 0.5 {
                continue;
            }
            headline.push(format!(
                "{kind:?}: Δt = {dt:.2e} ({limiting}), {per_step:.1} iterations/step, worst error {:.2e}",
                errs.iter().cloned().fold(0.0, f64::max)
            ));
            out.checks.push(Check::at_least(
                format!("{kind:?} implicit step is the CFL limit (1 = yes)"),
                f64::from(u8::from(limiting == "CFL")),
                1.0,
                0.0,
            ));
            for ((t, e), c) in TIMES_OVER_RE.iter().zip(&errs).zip(ceilings) {
                out.checks.push(Check::at_most(
                    format!("{kind:?} implicit max error at t/Re={t}, committed ceiling (U)"),
                    *e,
                    0.0,
                    c,
                ));
            }
            out.checks.push(Check::at_most(
                format!("{kind:?} implicit steady error, committed ceiling (U)"),
                steady,
                0.0,
                steady_ceiling,
            ));
            out.checks.push(Check::at_most(
                format!("{kind:?} implicit max |rho/rho0 - 1|"),
                dev,
                0.0,
                0.01,
            ));
            // Measured 7.7 (Couette, max 21) and 9.1 (Poiseuille, max 12) per step.
            out.checks.push(Check::at_most(
                format!("{kind:?} Krylov iterations per step (max {max_it})"),
                per_step,
                0.0,
                20.0,
            ));
        }
    }
    // Temporal order: Couette at Re = 0.1, 20 across, t = 0.01, Δt = Δt_CFL/1, /2, /4 against
    // Δt_CFL/32 (tolerance 1e-12). Measured 2026-12-24 against Δt_CFL/64: 5.46e-3, 2.70e-3,
    // 1.31e-3, 6.10e-4 at /1, /2, /4, /8 (ratios 2.03, 2.06, 2.14; removing the reference's own
    // Δt/64 error gives 2.00 ± 0.01); against /32 the fitted order is 1.07. The bound [0.9,
    // 1.25] admits that reference bias and refuses zeroth (an inconsistent operator) and
    // second order (another scheme); the error at Δt_CFL is held by 1.3× its measurement.
    let tight = Viscosity::Implicit {
        tolerance: 1e-12,
        max_iterations: 500,
    };
    let kind = ChannelKind::Couette;
    let (n2, t) = (20, 0.01);
    let run = |dt: Option<f64>| -> Option<(f64, Vec<f64>)> {
        let mut s = ChannelSim::new(&implicit_cfg(kind, re, n2, tight, dt)).ok()?;
        s.advance_to(t).ok()?;
        Some((s.dt(), bin_u(&s)))
    };
    let order = (|| {
        let (dtc, _) = run(None)?;
        let (_, reference) = run(Some(dtc / 32.0))?;
        let mut dts = vec![];
        let mut diffs = vec![];
        for k in [1.0, 2.0, 4.0] {
            let (dt, u) = run(Some(dtc / k))?;
            dts.push(dt);
            diffs.push(
                u.iter()
                    .zip(&reference)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max),
            );
        }
        Some((dts, diffs))
    })();
    match order {
        Some((dts, diffs)) => {
            let fit = loglog_fit(&dts, &diffs);
            headline.push(format!("temporal order {:.2}", fit.slope));
            out.checks.push(Check::at_least(
                "temporal order (Couette, Re = 0.1, 20 across, t = 0.01)",
                fit.slope,
                0.9,
                0.0,
            ));
            out.checks.push(Check::at_most(
                "temporal order, upper bound",
                fit.slope,
                1.25,
                0.0,
            ));
            out.checks.push(Check::at_most(
                "time error at the CFL step, committed ceiling (U)",
                diffs[0],
                0.0,
                7.0e-3,
            ));
            out.tables.push(Table {
                name: "implicit_temporal_order".into(),
                header: vec![
                    "dt (L/U)".into(),
                    "max difference from dt_CFL/32 (U)".into(),
                ],
                rows: dts.iter().zip(&diffs).map(|(d, e)| vec![*d, *e]).collect(),
            });
        }
        None => out
            .checks
            .push(Check::at_least("temporal order runs", f64::NAN, 0.9, 0.0)),
    }
    out.headline = headline.join("; ");
    out.tables.insert(0, table);
    out.figures = vec![fig];
    out
}

/// The SPH-core cases.
pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "sph_newtonian_convergence",
        requirement: "The SPH solver shall converge in space for Newtonian start-up Couette (order >= 1.5) and Poiseuille (order >= 1.0) flow, with max bin errors below committed per-resolution ceilings and <= 2 % of U at 40 particles across during the transient.",
        reference: "Exact Fourier series of start-up Couette and Poiseuille flow (src/analytic/newtonian.rs, derived and PDE-checked independently of SPH).",
        tolerance: "Order >= 1.5 (Couette, measured 1.65) and >= 1.0 (Poiseuille, measured 1.12 with the quadratic wall-velocity extension, whose errors are 2.6-8x smaller than Morris's per-pair extension at 10-40 across); per-resolution ceilings 1.3x the errors measured 2026-12-15 (full tier: 80 across too; the order is fitted over 10-40 across because at 80 the errors level off at ~2e-4 U, a resolution-independent floor the size of the weak-compressibility error, which made a 10-80 fit read 1.38 / 0.88); a clipped wall extension (Morris beta_max = 1.5) gives first-order slip of O(1e-2) and fails the ceilings. The 2 % bound at 40 across is the issue's transient threshold; measured 0.03 %.",
        run: convergence,
    }, Case {
        name: "sph_implicit_viscosity",
        requirement: "With [sph] viscosity = \"implicit\" (backward-Euler solvent viscosity, matrix-free BiCGSTAB solve of the Morris operator with the walls' artificial velocity) the SPH solver shall reproduce Newtonian start-up Couette and Poiseuille flow at Re = 0.1, 40 particles across, at the CFL step (25x / 9x the explicit viscous limit) within committed ceilings and the issue-3 thresholds, and be first order in time.",
        reference: "Exact Fourier series of start-up Couette and Poiseuille flow (src/analytic/newtonian.rs); for the order, a run at dt_CFL/32.",
        tolerance: "Per-time ceilings 1.3x the errors measured 2026-12-24 (transient: the first-order time error of backward Euler at the CFL step, <= 5.3e-3 U; steady: the explicit scheme's); |rho/rho0 - 1| <= 1 %; <= 20 Krylov iterations per step (measured 7.7 / 9.1); temporal order in [0.9, 1.25] (measured 1.07 against dt/32).",
        run: implicit_viscosity,
    }]
}
