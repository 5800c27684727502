//! Multi-rate stepping (`[polymer] substeps = n`): the fields advance once per n flow steps
//! with Δt_Q = nΔt and the interval-averaged κ, and the flow sees τ_p refreshed only then.
//! Measured here: the error against n = 1 (same seed) in the Hookean start-up Couette case,
//! its order in Δt_Q, and the wall-time trade.
//!
//! Error metric. Runs with different n use the same initial fields but different Wiener
//! paths (the increments of polymer step k are drawn for step k with Δt_Q), so a single
//! difference u_n − u_1 mixes the O(Δt_Q) coupling error with an O(N_f^{-1/2}) statistical
//! part. Both are small early on, where the lag error is largest (the stress is building
//! up fastest): we take D_n = mean over seeds of the signed time average over 0 < t ≤ T_w
//! (T_w = 0.1, samples every 0.002) of the velocity difference averaged over the probes
//! y = 0.25, 0.5, 0.75, with its SE over seeds. The lag makes every sample of u_n − u_1
//! negative in this window, so the signed mean does not cancel.

use std::time::Instant;

use super::common::*;
use crate::coupling::Solver;
use crate::stats::{weighted_linear_fit, MeanSe};
use crate::verify::{CaseOutcome, Check, Tier};

const WINDOW: f64 = 0.1;
const DT_SAMPLE: f64 = 0.002;
const PROBES: [f64; 3] = [0.25, 0.5, 0.75];

/// Committed lag coefficient D_n/Δt_Q of the substep coupling in this window (U per L/U).
/// Measured once, 2026-12-15, quick tier (1-D, 12 cells, N_f = 1000, 12 seeds): −0.402,
/// −0.438, −0.477, −0.515, −0.527 (± 0.017) at n = 5, 10, 20, 50, 100 (Δt_Q = 6.9·10⁻⁴ …
/// 1.39·10⁻²); SPH at 10 across, n = 20, 8 seeds × 400 fields: −0.49 ± 0.07. Committed at the
/// n = 100 value with the allowance `LAG_REL`, so a coupling whose lag grows or shrinks by
/// more than that fails instead of moving its own reference (the order check alone would not
/// see a lag twice as large).
const LAG_COEFF: f64 = -0.527;
/// Allowed relative deviation from `LAG_COEFF` (besides the statistical allowance): covers
/// the measured drift of D_n/Δt_Q from n = 50 to 100 (2 %) and the other tier's Δt (the full
/// tier's cells give a 2.8× smaller Δt; not measured).
const LAG_REL: f64 = 0.25;
/// Student-t factor at `dof` for the two-sided level of ±4 normal SE.
fn k4(dof: f64) -> f64 {
    crate::stats::t_factor(dof, 4.0)
}

/// Probe-averaged velocity at the window's sample times for one run, and its wall time.
fn window_run(spec: &Spec, times: &[f64]) -> (Vec<f64>, f64) {
    let mut v = Vec::with_capacity(times.len());
    let secs = run_sampled(spec, times, |run, sc, _| {
        let f = run.frame(sc, spec.n);
        v.push(PROBES.iter().map(|&y| probe_u(run, &f, y)).sum::<f64>() / PROBES.len() as f64);
    });
    (v, secs)
}

/// Signed window mean of (u_n − u_1) per seed → D_n with SE.
fn window_error(runs_n: &[Vec<f64>], runs_1: &[Vec<f64>]) -> MeanSe {
    let per_seed: Vec<f64> = runs_n
        .iter()
        .zip(runs_1)
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x - y).sum::<f64>() / a.len() as f64)
        .collect();
    MeanSe::from_samples(&per_seed)
}

/// The substeps study.
pub fn trade(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (re, wi, beta) = (0.1, 1.0, 0.1);
    let m = Model::hookean(2);
    let (n, nf, seeds, t_wall): (usize, usize, u64, f64) = match tier {
        Tier::Quick => (12, 1000, 24, 0.5),
        // Full tier 64 seeds: at 20 cells the lag at n = 5 is smaller (D_5 = -1.6e-4 U) and
        // with 24 seeds it was resolved at only 2.90 SE (2026-12-15, full report), below the
        // check's 3; 64 seeds give ~4.7 SE (SE ∝ seeds^-1/2).
        Tier::Full => (20, 2000, 64, 1.0),
    };
    let subs = [1usize, 5, 10, 20, 50, 100];
    let times: Vec<f64> = (1..=((WINDOW / DT_SAMPLE).round() as usize))
        .map(|i| i as f64 * DT_SAMPLE)
        .collect();
    let seed_list: Vec<u64> = (1..=seeds).collect();
    let base = {
        let mut s = Spec::polymer("couette", "channel_1d", n, re, wi, beta, m, nf);
        s.t_end = WINDOW;
        s
    };
    let dt = new_run(&base.scene(), &base).dt();
    // runs[k][seed] = window series for subs[k]
    let runs: Vec<Vec<Vec<f64>>> = subs
        .iter()
        .map(|&sb| {
            let mut s = base.clone();
            s.substeps = sb;
            replicas(&seed_list, |seed| {
                window_run(&s.clone().with_seed(seed), &times).0
            })
        })
        .collect();
    // Wall time per unit simulated time (single seed, 1-D, t ≤ t_wall).
    let wall: Vec<f64> = subs
        .iter()
        .map(|&sb| {
            let mut s = base.clone();
            s.substeps = sb;
            s.t_end = t_wall;
            let start = Instant::now();
            run_sampled(&s, &[t_wall], |_, _, _| {});
            start.elapsed().as_secs_f64() / t_wall
        })
        .collect();
    let errs: Vec<MeanSe> = (0..subs.len())
        .map(|k| window_error(&runs[k], &runs[0]))
        .collect();
    // Fit log|D_n| = p log(nΔt) + c over n ≥ 5 (n = 1 is the reference).
    let (xs, ys, sig): (Vec<f64>, Vec<f64>, Vec<f64>) = {
        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut s = Vec::new();
        for k in 1..subs.len() {
            x.push((subs[k] as f64 * dt).ln());
            y.push(errs[k].mean.abs().ln());
            s.push((errs[k].se / errs[k].mean.abs()).max(1e-3));
        }
        (x, y, s)
    };
    let fit = weighted_linear_fit(&xs, &ys, &sig);
    let (lo, hi) = fit.slope_ci(0.95);
    out.checks.push(Check::abs(
        "fitted order p of |D_n| vs n dt (n = 5..100)",
        fit.slope,
        1.0,
        0.25,
    ));
    out.checks.push(Check::abs(
        "95% CI of p contains 1 (1 = yes)",
        if lo <= 1.0 && hi >= 1.0 { 1.0 } else { 0.0 },
        1.0,
        0.0,
    ));
    for k in 1..subs.len() {
        // Every D_n must be resolved (|D|/SE ≥ 3) for the fit to mean anything.
        out.checks.push(Check::at_least(
            format!("n={}: |D_n| resolved (|D|/SE)", subs[k]),
            errs[k].mean.abs() / errs[k].se,
            3.0,
            0.0,
        ));
    }
    // The lag coefficient of the largest n (best resolved) against the committed value.
    {
        let last = subs.len() - 1;
        let dtq = subs[last] as f64 * dt;
        out.checks.push(Check::abs(
            format!(
                "1-D lag coefficient D_n/dt_Q at n = {} (U per L/U) vs committed LAG_COEFF",
                subs[last]
            ),
            errs[last].mean / dtq,
            LAG_COEFF,
            LAG_REL * LAG_COEFF.abs() + k4(seeds as f64 - 1.0) * errs[last].se / dtq,
        ));
    }
    // One SPH point: n = 20 against n = 1 at 10 across, against the committed lag law.
    let sph = {
        let (ns, nfs, sseeds) = match tier {
            Tier::Quick => (10, 400, 16u64),
            Tier::Full => (12, 1000, 16u64),
        };
        let mut s = Spec::polymer("couette", "sph", ns, re, wi, beta, m, nfs);
        s.t_end = WINDOW;
        let dts = new_run(&s.scene(), &s).dt();
        let sl: Vec<u64> = (1..=sseeds).collect();
        let mut s1 = s.clone();
        s1.substeps = 1;
        let mut s20 = s.clone();
        s20.substeps = 20;
        let start = Instant::now();
        let r1 = replicas(&sl, |seed| {
            window_run(&s1.clone().with_seed(seed), &times).0
        });
        let w1 = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let r20 = replicas(&sl, |seed| {
            window_run(&s20.clone().with_seed(seed), &times).0
        });
        let w20 = start.elapsed().as_secs_f64();
        let e = window_error(&r20, &r1);
        let dtq = 20.0 * dts;
        let predicted = LAG_COEFF * dtq;
        (
            e,
            dtq,
            predicted,
            w1 / (sseeds as f64 * WINDOW),
            w20 / (sseeds as f64 * WINDOW),
        )
    };
    let (e_s, dtq_s, pred_s, w1_s, w20_s) = sph;
    // SPH: same sign and size as the committed law within a factor 2 (+ the statistical
    // allowance in log space). SPH's D is a difference of two noisy runs, so this point is a
    // coarse check (a missing or reversed lag fails it); the 1-D check above is the sharp one.
    out.checks.push(Check::abs(
        format!(
            "SPH n=20 (dt_Q = {dtq_s:.2e}): ln(D / (LAG_COEFF dt_Q)) (ratio within 1/2..2 + t SE)"
        ),
        (e_s.mean / pred_s).max(1e-300).ln(),
        0.0,
        // SE relative to the committed prediction, not to the measured D: a vanishing lag
        // (D → 0) must not widen its own tolerance
        2f64.ln() + k4(e_s.n as f64 - 1.0) * e_s.se / pred_s.abs(),
    ));
    // Tables and figure.
    let dtq: Vec<f64> = subs.iter().map(|&s| s as f64 * dt).collect();
    out.tables.push(table(
        "substeps_trade",
        vec![
            col("substeps n", subs.iter().map(|&s| s as f64).collect()),
            col("dt_Q [L/U]", dtq.clone()),
            col(
                "D_n = window mean of u_n - u_1 [U]",
                errs.iter().map(|e| e.mean).collect(),
            ),
            col("SE of D_n [U]", errs.iter().map(|e| e.se).collect()),
            col("wall time per unit time, 1-D [s/(L/U)]", wall.clone()),
            col(
                "speed-up vs n=1",
                wall.iter().map(|w| wall[0] / w).collect(),
            ),
        ],
    ));
    out.tables.push(table(
        "substeps_sph_point",
        vec![
            col("dt_Q [L/U]", vec![dtq_s]),
            col("D_20 SPH [U]", vec![e_s.mean]),
            col("SE [U]", vec![e_s.se]),
            col("committed lag law LAG_COEFF dt_Q [U]", vec![pred_s]),
            col("SPH wall per unit time n=1 [s/(L/U)]", vec![w1_s]),
            col("SPH wall per unit time n=20 [s/(L/U)]", vec![w20_s]),
        ],
    ));
    let fit_x: Vec<f64> = dtq[1..].to_vec();
    let fit_y: Vec<f64> = fit_x
        .iter()
        .map(|x| (fit.intercept + fit.slope * x.ln()).exp())
        .collect();
    out.figures.push(figure(
        "substeps_error",
        format!("Multi-rate stepping, Hookean Couette (0.1, 1, 0.1), 1-D {n} cells, N_f = {nf}, {seeds} seeds: |D_n| vs dt_Q (±2 SE)"),
        "dt_Q = n dt [L/U]",
        "|window-mean u_n - u_1| [U]",
        true,
        vec![
            points("1-D", fit_x.clone(), errs[1..].iter().map(|e| e.mean.abs()).collect(), errs[1..].iter().map(|e| e.se).collect()),
            dashed(format!("fit, order {:.2}", fit.slope), fit_x.clone(), fit_y),
            points("SPH (n = 20)", vec![dtq_s], vec![e_s.mean.abs()], vec![e_s.se]),
        ],
    ));
    out.headline = format!(
        "order {:.2} (95% CI {:.2}..{:.2}); D_n [U] / speed-up: {}; SPH n=20: D {:.1e} ± {:.0e} (committed law {:.1e}), speed-up {:.1}x",
        fit.slope,
        lo,
        hi,
        (1..subs.len()).map(|k| format!("n={} {:.1e}/{:.0}x", subs[k], errs[k].mean, wall[0] / wall[k])).collect::<Vec<_>>().join(", "),
        e_s.mean,
        e_s.se,
        pred_s,
        w1_s / w20_s
    );
    out
}
