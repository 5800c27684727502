//! Coverage of a channel quantity's standard error (issue 10, item 5): the 1-D solver's
//! start-up Poiseuille centreline velocity of Hookean dumbbells against Waters–King, over
//! many seeds, with a per-run SE that each run computes for itself.
//!
//! **What a true SE of the velocity is.** A run's u(y, t) is a functional of its N_f
//! configuration fields. The momentum equation of the 1-D solver is linear in u and τ_p, so
//! u = mean_k u^k exactly, where u^k solves the same discrete momentum equation driven by
//! field k's own stress G_p A^k_xy (the "open-loop" per-field velocity). The spread of the
//! u^k gives the SE *conditional on the flow history* (the same SE as the profile's `*_se`
//! columns give for τ_p): it treats κ(y, t) as fixed. But κ is shared and itself random: a
//! fluctuation of u changes κ for all fields, whose mean stress responds like an Oldroyd-B
//! fluid and feeds back on u. To first order in N_f^{-1/2} the fluctuation of u is
//! mean_k d^k with the closed-loop influence d^k of field k:
//!
//!   Re ∂_t d^k = β ∂_yy d^k + ∂_y G_p (s^k + a^k),  s^k = A^k_xy − mean_j A^j_xy,
//!   ∂_t a^k = Ā_yy ∂_y d^k − a^k/Wi,
//!
//! (the linearised mean-conformation response to d^k; exact closure for Hookean dumbbells,
//! where the field-mean ⟨QQ⟩ obeys the upper-convected Maxwell law; δA_yy = 0 in shear). The
//! closed-loop SE is sd_k(d^k)/√N_f: the delta-method SE of the run including the flow
//! variability. Both are computed in every run with the solver's own discretisation
//! (explicit steps, staggered grid) from the per-field stresses before each step.
//!
//! Measured once (2026-12-15, this case's quick setting): see the case's tolerance text.

use super::common::*;
use crate::analytic::waters_king::WatersKing;
use crate::coupling::Solver;
use crate::run::channel::ChannelRun;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

const RE: f64 = 1.0;
const WI: f64 = 0.5;
const BETA: f64 = 0.5;
/// Cells of the 1-D grid (node N/2 is the centreline).
const N: usize = 16;
const NF: usize = 64;
const TIMES: [f64; 2] = [0.5, 1.0];

/// Per-seed result at each sample time: (u_c, open-loop SE, closed-loop SE), and the largest
/// |mean_k u^k − u| over nodes and times (the linearity identity).
struct SeedResult {
    at: Vec<(f64, f64, f64)>,
    identity: f64,
}

fn sd_over_sqrt_n(v: &[f64]) -> f64 {
    MeanSe::from_samples(v).se
}

fn run_seed(seed: u64) -> SeedResult {
    let mut spec = Spec::polymer(
        "poiseuille",
        "channel_1d",
        N,
        RE,
        WI,
        BETA,
        Model::hookean(2),
        NF,
    );
    spec.seed = seed;
    spec.t_end = *TIMES.last().expect("times");
    let sc = spec.scene();
    let mut run = new_run(&sc, &spec);
    let (dt, dy, g_p, force) = match &run {
        ChannelRun::OneD(c) => (
            c.dt,
            c.dy,
            c.polymer.as_ref().expect("polymer").g_p,
            c.force,
        ),
        _ => unreachable!("1-D scene"),
    };
    let n = N;
    // open-loop per-field velocities u^k (full), closed-loop influences d^k and a^k
    let mut uo = vec![vec![0.0; n + 1]; NF];
    let mut d = vec![vec![0.0; n + 1]; NF];
    let mut a = vec![vec![0.0; n]; NF];
    let mut out = SeedResult {
        at: Vec::new(),
        identity: 0.0,
    };
    let eps = 1e-9 * dt;
    for &t in &TIMES {
        while run.time() < t - eps {
            // per-field A_xy (= Σ f QxQy, dumbbell) and the field-mean A_yy at every cell,
            // from the fields that produced the stress this step uses
            // (the solver starts with τ_p = 0 on its first step, whatever the initial fields)
            let first = run.steps() == 0;
            let (axy, ayy): (Vec<Vec<f64>>, Vec<f64>) = {
                let pc = run.polymer().expect("polymer");
                let mut axy = vec![vec![0.0; n]; NF];
                let mut ayy = vec![0.0; n];
                for j in 0..n {
                    let pf = per_field(pc, j);
                    for (k, v) in pf.iter().enumerate() {
                        axy[k][j] = if first { 0.0 } else { v[2] };
                        ayy[j] += (v[1] + 1.0) / NF as f64;
                    }
                }
                (axy, ayy)
            };
            let mean_xy: Vec<f64> = (0..n)
                .map(|j| axy.iter().map(|r| r[j]).sum::<f64>() / NF as f64)
                .collect();
            for k in 0..NF {
                let (u, dk, ak) = (&mut uo[k], &mut d[k], &mut a[k]);
                let un: Vec<f64> = (0..=n)
                    .map(|j| {
                        if j == 0 || j == n {
                            return 0.0;
                        }
                        let visc = BETA * (u[j + 1] - 2.0 * u[j] + u[j - 1]) / (dy * dy);
                        let pol = g_p * (axy[k][j] - axy[k][j - 1]) / dy;
                        u[j] + dt * (visc + pol + force) / RE
                    })
                    .collect();
                *u = un;
                let s = |j: usize| axy[k][j] - mean_xy[j];
                let dn: Vec<f64> = (0..=n)
                    .map(|j| {
                        if j == 0 || j == n {
                            return 0.0;
                        }
                        let visc = BETA * (dk[j + 1] - 2.0 * dk[j] + dk[j - 1]) / (dy * dy);
                        let pol = g_p * ((s(j) + ak[j]) - (s(j - 1) + ak[j - 1])) / dy;
                        dk[j] + dt * (visc + pol) / RE
                    })
                    .collect();
                *dk = dn;
                for j in 0..n {
                    let kap = (dk[j + 1] - dk[j]) / dy;
                    ak[j] += dt * (ayy[j] * kap - ak[j] / WI);
                }
            }
            run.step()
                .unwrap_or_else(|e| panic!("run failed: {e}\n{}", spec.text()));
        }
        let ChannelRun::OneD(c) = &run else {
            unreachable!()
        };
        for j in 0..=n {
            let m = uo.iter().map(|u| u[j]).sum::<f64>() / NF as f64;
            out.identity = out.identity.max((m - c.u[j]).abs());
        }
        let uc = c.u[n / 2];
        let se_open = sd_over_sqrt_n(&uo.iter().map(|u| u[n / 2]).collect::<Vec<_>>());
        let se_closed = sd_over_sqrt_n(&d.iter().map(|u| u[n / 2]).collect::<Vec<_>>());
        out.at.push((uc, se_open, se_closed));
    }
    out
}

/// Seeds of the coverage study.
fn seeds(tier: Tier) -> Vec<u64> {
    let r = match tier {
        Tier::Quick => 100,
        Tier::Full => 400,
    };
    (0..r).map(|i| 9000 + i as u64).collect()
}

/// The case.
pub fn poiseuille_velocity(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let seeds = seeds(tier);
    let r = seeds.len();
    let res = replicas(&seeds, run_seed);
    let wk = WatersKing::new(RE, WI, BETA);
    let identity = res.iter().map(|s| s.identity).fold(0.0, f64::max);
    out.checks.push(Check::abs(
        "max |mean_k u^k - u| (linearity of the per-field decomposition) [U]",
        identity,
        0.0,
        1e-10,
    ));
    let mut heads = Vec::new();
    let mut rows = Vec::new();
    for (i, &t) in TIMES.iter().enumerate() {
        let uref = wk.velocity(0.5, t);
        let uc: Vec<f64> = res.iter().map(|s| s.at[i].0).collect();
        let so: Vec<f64> = res.iter().map(|s| s.at[i].1).collect();
        let scl: Vec<f64> = res.iter().map(|s| s.at[i].2).collect();
        let cover = |se: &[f64]| {
            uc.iter()
                .zip(se)
                .filter(|(u, s)| (*u - uref).abs() <= 2.0 * **s)
                .count() as f64
                / r as f64
        };
        let (c_open, c_closed) = (cover(&so), cover(&scl));
        let spread = MeanSe::from_samples(&uc);
        let sd = spread.se * (r as f64).sqrt();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let (rms_o, rms_c) = (rms(&so), rms(&scl));
        out.checks.push(Check::abs(
            format!("t={t}: fraction of seeds with |u_c - WK| <= 2 SE_closed"),
            c_closed,
            0.945,
            0.045,
        ));
        // sd over seeds / RMS per-run SE = 1 within 4 SD of a sample SD (1/sqrt(2(R-1)))
        out.checks.push(Check::abs(
            format!("t={t}: sd over seeds of u_c / RMS closed-loop SE"),
            sd / rms_c,
            1.0,
            4.0 / (2.0 * (r as f64 - 1.0)).sqrt(),
        ));
        // mean over seeds against Waters–King: Student-t (R − 1 dof) at the 4-SE tail
        out.checks.push(Check::abs(
            format!("t={t}: mean over seeds of u_c vs Waters-King [U]"),
            spread.mean,
            uref,
            crate::stats::t_factor(r as f64 - 1.0, 4.0) * spread.se,
        ));
        heads.push(format!(
            "t={t}: WK {uref:.4}, mean u_c {:.4} ± {:.4}; sd over seeds {sd:.4}; RMS SE closed-loop {rms_c:.4} (coverage {c_closed:.2}), conditional {rms_o:.4} (coverage {c_open:.2})",
            spread.mean, spread.se
        ));
        rows.push(vec![
            t,
            uref,
            spread.mean,
            spread.se,
            sd,
            rms_c,
            c_closed,
            rms_o,
            c_open,
        ]);
    }
    out.tables.push(table(
        "poiseuille_centreline_coverage",
        vec![
            col("t [L/U]", rows.iter().map(|r| r[0]).collect()),
            col("u_c_waters_king [U]", rows.iter().map(|r| r[1]).collect()),
            col(
                "u_c_mean_over_seeds [U]",
                rows.iter().map(|r| r[2]).collect(),
            ),
            col("u_c_mean_se [U]", rows.iter().map(|r| r[3]).collect()),
            col("u_c_sd_over_seeds [U]", rows.iter().map(|r| r[4]).collect()),
            col(
                "rms_se_closed_loop [U]",
                rows.iter().map(|r| r[5]).collect(),
            ),
            col("coverage_closed_loop", rows.iter().map(|r| r[6]).collect()),
            col(
                "rms_se_conditional [U]",
                rows.iter().map(|r| r[7]).collect(),
            ),
            col("coverage_conditional", rows.iter().map(|r| r[8]).collect()),
        ],
    ));
    out.headline = format!("{r} seeds, N_f = {NF}, {N} cells: {}", heads.join("; "));
    out
}
