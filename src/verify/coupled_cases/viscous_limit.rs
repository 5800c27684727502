//! The solvent viscous time-step limit (`[sph] viscous_limit = "solvent"`,
//! [`crate::sph::ViscousLimit::Solvent`]) against the total-viscosity limit of METHOD.md §4.5.
//!
//! Two SPH runs of start-up Couette flow of Hookean dumbbells, (Re, Wi, β) = (0.1, 1, 0.1),
//! 20 across (where the viscous limit, not the CFL limit, binds under both rules), with the
//! **same polymer step** Δt_Q and so the same Wiener tables, initial fields and polymer step
//! count: the solvent rule's own step `Δt_S` with one substep, and `Δt_S/n` with `n` substeps,
//! `n` the smallest integer that puts `Δt_S/n` inside the total rule's limit. Paired like
//! this, their difference is the flow solver's time-discretisation error at the larger step,
//! not noise; the case bounds it by committed constants, checks that the large-step run stays
//! free of transverse motion, and that the rule gives at least [`MIN_STEP_RATIO`]× fewer flow
//! steps here (the speed it is for).

use super::common::*;
use crate::coupling::Solver;
use crate::output::plot::{figure, line};
use crate::run::channel::ChannelRun;
use crate::verify::{CaseOutcome, Check, Tier};

const RE: f64 = 1e-1;
const WI: f64 = 1.0;
const BETA: f64 = 0.1;
const N: usize = 20;
const PROBES: [f64; 3] = [0.25, 0.5, 0.75];
const OUTPUT: f64 = 0.05;

/// Committed bound on max over the output times and probes of |u_S − u_T| (U): 2× the
/// one-time measurement (2026-12-15, 2 threads: 1.59·10⁻³ in both tiers, at t ≤ 0.1 where
/// the start-up shear wave is sharp; quick N_f = 200, t ≤ 1; full N_f = 1000, t ≤ 5).
const U_BOUND: f64 = 3.2e-3;
/// Committed bound on max |τ_S − τ_T| of τ_p,xy at y = 0.5 (η₀U/L): 2× the larger of the
/// same measurement (quick 3.76·10⁻³, full 2.48·10⁻³).
const TAU_BOUND: f64 = 7.5e-3;
/// Committed bound on the largest bin-averaged |v| of the large-step run (U): the
/// steady-state case's 1e-3 U √(2000/N_f) (measured here 2.3·10⁻⁴ at N_f = 200).
fn v_bound(fields: usize) -> f64 {
    1e-3 * (2000.0 / fields as f64).sqrt()
}
/// The flow-step saving the rule must give at this setting: η₀/η_s = 10 less the polymer
/// term (measured 10: Δt_S = 3.116·10⁻⁴ against the total rule's 3.125·10⁻⁵).
const MIN_STEP_RATIO: f64 = 9.0;

struct Trace {
    t: Vec<f64>,
    u: Vec<[f64; 3]>,
    tau: Vec<f64>,
    max_v: f64,
    dt: f64,
    steps: u64,
    wall: f64,
}

fn trace(spec: &Spec) -> Result<Trace, String> {
    let sc = spec.scene();
    let start = std::time::Instant::now();
    let mut run = ChannelRun::new(&sc).map_err(|e| e.to_string())?;
    let k_end = (spec.t_end / OUTPUT).round() as usize;
    let mut tr = Trace {
        t: Vec::new(),
        u: Vec::new(),
        tau: Vec::new(),
        max_v: 0.0,
        dt: run.dt(),
        steps: 0,
        wall: 0.0,
    };
    let eps = 1e-9 * run.dt();
    for k in 1..=k_end {
        let t = k as f64 * OUTPUT;
        while run.time() < t - eps {
            run.step()
                .map_err(|e| format!("t = {:.4}: {e}", run.time()))?;
        }
        let f = run.frame(&sc, N);
        tr.t.push(run.time());
        tr.u.push(PROBES.map(|y| probe_u(&run, &f, y)));
        tr.tau.push(probe_txy(&f, 0.5));
        tr.max_v = f.v.iter().fold(tr.max_v, |m, v| m.max(v.abs()));
    }
    tr.steps = run.steps();
    tr.wall = start.elapsed().as_secs_f64();
    Ok(tr)
}

/// The case.
pub fn solvent_limit(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (fields, t_end) = match tier {
        Tier::Quick => (200, 1.0),
        Tier::Full => (1000, 5.0),
    };
    let mut base = Spec::polymer("couette", "sph", N, RE, WI, BETA, Model::hookean(2), fields);
    base.t_end = t_end;
    // The two rules' own steps (from the real scene layer).
    let limit = |solvent: bool| {
        let mut s = base.clone();
        s.solvent_viscous_limit = solvent;
        match ChannelRun::new(&s.scene()) {
            Ok(ChannelRun::Sph(c)) => c.sim.limits().stable(),
            _ => f64::NAN,
        }
    };
    let (dt_t, dt_rule) = (limit(false), limit(true));
    // The solvent run takes the rule's own step; the total run the largest step Δt_S/n within
    // its own limit, with n substeps, so that both advance the fields every Δt_S.
    let n = (dt_rule / dt_t * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let mut total = base.clone();
    total.substeps = n;
    total.dt = Some(dt_rule / n as f64);
    let mut solvent = base.clone();
    solvent.solvent_viscous_limit = true;
    out.checks.push(Check::at_least(
        "flow steps of the total rule / of the solvent rule (same dt_Q)",
        n as f64,
        MIN_STEP_RATIO,
        0.0,
    ));
    let (a, b) = match (trace(&total), trace(&solvent)) {
        (Ok(a), Ok(b)) => (a, b),
        (a, b) => {
            for (name, r) in [("total", a.err()), ("solvent", b.err())] {
                if let Some(e) = r {
                    out.checks.push(Check::abs(
                        format!("{name}-rule run completes ({e})"),
                        1.0,
                        0.0,
                        0.0,
                    ));
                }
            }
            out.headline = "a run failed".into();
            return out;
        }
    };
    let du =
        a.u.iter()
            .zip(&b.u)
            .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
            .fold(0.0, f64::max);
    let dtau = a
        .tau
        .iter()
        .zip(&b.tau)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    out.checks.push(Check::at_most(
        "max |u_S - u_T| at the probes and output times [U]",
        du,
        0.0,
        U_BOUND,
    ));
    out.checks.push(Check::at_most(
        "max |tau_S - tau_T| of tau_p,xy(0.5) [eta0 U/L]",
        dtau,
        0.0,
        TAU_BOUND,
    ));
    out.checks.push(Check::at_most(
        "large-step run: largest bin-averaged |v| [U]",
        b.max_v,
        0.0,
        v_bound(fields),
    ));
    let model = crate::analytic::oldroyd_couette::OldroydCouette::single_mode(RE, WI, BETA);
    let ts: Vec<f64> = (0..=200).map(|i| i as f64 * t_end / 200.0).collect();
    let mut series = Vec::new();
    for (k, &y) in PROBES.iter().enumerate() {
        series.push(line(
            format!("Oldroyd-B u({y})"),
            ts.clone(),
            ts.iter().map(|&t| model.velocity(y, t)).collect(),
        ));
        series.push(crate::output::plot::points_opt(
            format!("total rule dt = {:.3e}, u({y})", a.dt),
            a.t.clone(),
            a.u.iter().map(|u| u[k]).collect(),
            None,
        ));
        series.push(crate::output::plot::dashed(
            format!("solvent rule dt = {:.3e}, u({y})", b.dt),
            b.t.clone(),
            b.u.iter().map(|u| u[k]).collect(),
        ));
    }
    out.figures.push(figure(
        "viscous_limit_velocity",
        "Start-up Couette, Hookean dumbbells (0.1, 1, 0.1), 20 across: total vs solvent viscous limit, same polymer step",
        "t [L/U]",
        "u [U]",
        false,
        series,
    ));
    out.tables.push(crate::output::plot::table(
        "viscous_limit_runs",
        vec![
            ("rule (0 total, 1 solvent)", vec![0.0, 1.0]),
            ("dt [L/U]", vec![a.dt, b.dt]),
            ("substeps", vec![n as f64, 1.0]),
            ("flow steps", vec![a.steps as f64, b.steps as f64]),
            ("wall time [s]", vec![a.wall, b.wall]),
            ("max bin |v| [U]", vec![a.max_v, b.max_v]),
        ],
    ));
    out.headline = format!(
        "solvent rule dt = {:.3e} vs total {:.3e} ({n}x fewer flow steps, same dt_Q = {:.3e}); wall {:.1} s vs {:.1} s; max |du| = {du:.2e} U, max |dtau_p,xy(0.5)| = {dtau:.2e}",
        b.dt,
        a.dt,
        dt_rule,
        b.wall,
        a.wall
    );
    out
}
