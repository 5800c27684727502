//! Verification cases of the SPH core (Newtonian channel flows; issue: SPH core).
//!
//! The detailed per-time threshold tests live in `verification/sph_newtonian_channel.rs`;
//! this case is the spatial-convergence study and the profile figure of the report.

use super::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};
use crate::analytic::newtonian::{couette_velocity, poiseuille_velocity};
use crate::sph::{ChannelConfig, ChannelKind, ChannelSim};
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

/// The SPH-core cases.
pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "sph_newtonian_convergence",
        requirement: "The SPH solver shall converge in space for Newtonian start-up Couette (order >= 1.5) and Poiseuille (order >= 1.0) flow, with max bin errors below committed per-resolution ceilings and <= 2 % of U at 40 particles across during the transient.",
        reference: "Exact Fourier series of start-up Couette and Poiseuille flow (src/analytic/newtonian.rs, derived and PDE-checked independently of SPH).",
        tolerance: "Order >= 1.5 (Couette, measured 1.65) and >= 1.0 (Poiseuille, measured 1.12 with the quadratic wall-velocity extension, whose errors are 2.6-8x smaller than Morris's per-pair extension at 10-40 across); per-resolution ceilings 1.3x the errors measured 2026-12-15 (full tier: 80 across too; the order is fitted over 10-40 across because at 80 the errors level off at ~2e-4 U, a resolution-independent floor the size of the weak-compressibility error, which made a 10-80 fit read 1.38 / 0.88); a clipped wall extension (Morris beta_max = 1.5) gives first-order slip of O(1e-2) and fails the ceilings. The 2 % bound at 40 across is the issue's transient threshold; measured 0.03 %.",
        run: convergence,
    }]
}
