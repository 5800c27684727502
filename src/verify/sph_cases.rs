//! Verification cases of the SPH core (Newtonian channel flows; issue: SPH core).
//!
//! The detailed per-time threshold tests live in `verification/sph_newtonian_channel.rs`;
//! this case is the spatial-convergence study and the profile figure of the report.

use super::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};
use crate::analytic::newtonian::{couette_velocity, poiseuille_velocity};
use crate::sph::{ChannelConfig, ChannelSim, FlowKind};
use crate::stats::loglog_fit;

fn exact(kind: FlowKind, y: f64, t: f64, re: f64) -> f64 {
    match kind {
        FlowKind::Couette => couette_velocity(y, t, re),
        FlowKind::Poiseuille => poiseuille_velocity(y, t, re),
    }
}

/// Run to `t` and return (bin centres, SPH u, exact u, max |error|).
fn profile_at(kind: FlowKind, ny: usize, re: f64, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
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
        (0.0, FlowKind::Couette, 0.05),
        (1.0, FlowKind::Poiseuille, 0.1),
    ] {
        let dx: Vec<f64> = ny.iter().map(|&n| 1.0 / n as f64).collect();
        let errs: Vec<f64> = ny.iter().map(|&n| profile_at(kind, n, re, t).3).collect();
        for (d, e) in dx.iter().zip(&errs) {
            table.rows.push(vec![code, t, *d, *e]);
        }
        let fit = loglog_fit(&dx, &errs);
        let (lo, hi) = fit.slope_ci(0.95);
        headline.push(format!(
            "{kind:?} order {:.2} (95% CI [{lo:.2}, {hi:.2}])",
            fit.slope
        ));
        out.checks.push(Check::at_least(
            format!("{kind:?} spatial order at t={t}"),
            fit.slope,
            1.5,
            0.0,
        ));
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
        let (y, u, ex, _) = profile_at(FlowKind::Couette, 40, re, t);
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
        requirement: "The SPH solver shall converge in space at order ≥ 1.5 for Newtonian start-up Couette and Poiseuille flow, with max bin error ≤ 2 % of U at 40 particles across during the transient.",
        reference: "Exact Fourier series of start-up Couette and Poiseuille flow (src/analytic/newtonian.rs, derived and PDE-checked independently of SPH).",
        tolerance: "Order ≥ 1.5 is the issue's bound (measured ≈ 2); a first-order wall error (e.g. Morris β_max = 1.5) gives order ≈ 1 and fails. The 2 % bound at 40 across is the issue's transient threshold; measured ≈ 0.05 %.",
        run: convergence,
    }]
}
