//! Ensemble size: the N_f^(−1/2) law of the statistical error and the calibration of the
//! reported standard error, over independent replicas.

use rayon::prelude::*;

use super::common::*;
use crate::polymer::{Scheme, Spring};
use crate::run::homogeneous::HomogeneousState;
use crate::scene::HomogeneousScene;
use crate::stats::{loglog_fit, MeanSe};
use crate::verify::{CaseOutcome, Check, Tier};

/// Hookean dumbbells, start-up shear Wi = 1, semi-implicit Δt = 0.05, observed at t = 1.
const WI: f64 = 1.0;
const DT: f64 = 0.05;
const T_OBS: f64 = 1.0;

/// `spec` as parsed by the real scene layer, with `polymer_extra` (TOML lines) added to its
/// `[polymer]` table (e.g. `variance_reduction = "hookean"`).
pub(super) fn scene_with(spec: &SceneSpec, polymer_extra: &str) -> HomogeneousScene {
    let text = spec
        .text()
        .replace("[polymer]\n", &format!("[polymer]\n{polymer_extra}"));
    match crate::scene::parse_scene(&text) {
        Ok(crate::scene::Scene::Homogeneous(h)) => h,
        Ok(_) => panic!("not a homogeneous scene:\n{text}"),
        Err(e) => panic!("scene rejected: {e}\n{text}"),
    }
}

/// `observe` applied to the end states of `replicas` independent runs of `spec` (plus
/// `polymer_extra`) with seeds `seed0 + r`, in parallel over replicas (order preserved).
pub(super) fn replica_states<T: Send>(
    spec: &SceneSpec,
    polymer_extra: &str,
    replicas: usize,
    seed0: u64,
    observe: impl Fn(&HomogeneousState) -> T + Sync,
) -> Vec<T> {
    (0..replicas)
        .into_par_iter()
        .map(|r| {
            let mut sp = spec.clone();
            sp.seed = seed0 + r as u64;
            let sc = scene_with(&sp, polymer_extra);
            let integ = sc.polymer.integrator();
            let mut st = HomogeneousState::new(&sc);
            while st.step < sc.steps {
                st.advance(&sc, &integ).expect("replica run");
            }
            observe(&st)
        })
        .collect()
}

/// Fraction of (error, SE) pairs with |error| < 2 SE.
pub(super) fn fraction_within_2se(res: &[(f64, f64)]) -> f64 {
    res.iter().filter(|(e, s)| e.abs() < 2.0 * s).count() as f64 / res.len() as f64
}

/// Replicas × sizes; each replica a different seed, run through the real scene layer.
pub fn scaling_and_coverage(tier: Tier) -> CaseOutcome {
    let (replicas, sizes): (usize, Vec<usize>) = match tier {
        Tier::Quick => (400, vec![100, 400, 1600, 6400]),
        Tier::Full => (1000, vec![100, 400, 1600, 6400, 25600]),
    };
    let steps = (T_OBS / DT).round() as usize;
    // Reference: the exact mean of the discrete scheme (so the Δt bias is not an error here).
    let c = hookean_discrete_moments(2, Scheme::SemiImplicit, &shear(WI), DT, steps, steps)[1];
    let ref_txy = c[(0, 1)];
    let ref_q2 = c.trace();
    let mut out = CaseOutcome::default();
    let mut rms_rows: Vec<Vec<f64>> = Vec::new();
    let mut heads = Vec::new();
    for (qi, (qname, reference)) in [("tau_xy", ref_txy), ("q2", ref_q2)]
        .into_iter()
        .enumerate()
    {
        let mut rms = Vec::new();
        let mut rms_se = Vec::new();
        let mut mean_se = Vec::new();
        let mut covs = Vec::new();
        let mut zs_all = Vec::new();
        for (si, &nf) in sizes.iter().enumerate() {
            let mut spec = SceneSpec::shear(WI, Spring::Hookean, 2, nf, Scheme::SemiImplicit);
            spec.dt = DT;
            spec.t_end = T_OBS;
            spec.output_interval = T_OBS;
            let res: Vec<(f64, f64)> =
                replica_states(&spec, "", replicas, 1_000_000 * (si as u64 + 1), |st| {
                    let s = stress_of(&Spring::Hookean, &st.fields);
                    if qi == 0 {
                        (s.tau[3] - reference, s.tau_se[3])
                    } else {
                        (s.q2 - reference, s.q2_se)
                    }
                });
            let e2: Vec<f64> = res.iter().map(|(e, _)| e * e).collect();
            let m2 = MeanSe::from_samples(&e2);
            let r = m2.mean.sqrt();
            rms.push(r);
            rms_se.push(m2.se / (2.0 * r));
            mean_se.push(res.iter().map(|(_, s)| s).sum::<f64>() / replicas as f64);
            let inside = fraction_within_2se(&res);
            covs.push(inside);
            zs_all.extend(res.iter().map(|(e, s)| e / s));
            out.checks.push(Check::abs(
                format!("{qname}, N_f={nf}: fraction of |error| < 2 SE over {replicas} replicas"),
                inside,
                0.945,
                0.045,
            ));
            out.checks.push(Check::abs(
                format!("{qname}, N_f={nf}: RMS error / mean reported SE"),
                r / mean_se[si],
                1.0,
                // RMS of R replicas has relative SE ≈ sqrt(Var(e²))/(2 R^½ σ²) ≈ 1/sqrt(2R) for
                // Gaussian errors: allow 4 of those plus 5 % for the non-Gaussian tails.
                4.0 / (2.0 * replicas as f64).sqrt() + 0.05,
            ));
        }
        let nfs: Vec<f64> = sizes.iter().map(|&n| n as f64).collect();
        let fit = loglog_fit(&nfs, &rms);
        let (lo, hi) = fit.slope_ci(0.95);
        out.checks.push(Check::abs(
            format!("{qname}: fitted slope of RMS error vs N_f"),
            fit.slope,
            -0.5,
            0.1,
        ));
        let pooled = zs_all.iter().filter(|z| z.abs() < 2.0).count() as f64 / zs_all.len() as f64;
        heads.push(format!(
            "{qname}: RMS slope {:.3} [{lo:.3}, {hi:.3}]; coverage of ±2 SE {} (pooled {pooled:.3})",
            fit.slope,
            covs.iter().map(|c| format!("{c:.3}")).collect::<Vec<_>>().join("/")
        ));
        let fitted: Vec<f64> = nfs
            .iter()
            .map(|&n| (fit.intercept + fit.slope * n.ln()).exp())
            .collect();
        let theory: Vec<f64> = nfs
            .iter()
            .map(|&n| rms[0] * (n / nfs[0]).powf(-0.5))
            .collect();
        out.figures.push(figure(
            format!("ensemble_rms_{qname}"),
            format!("Hookean dumbbell, start-up shear Wi = 1, t = 1: RMS error of {qname} over {replicas} replicas"),
            "N_f",
            &format!("RMS error of {qname} [{}]", if qi == 0 { "nkT" } else { "kT/H" }),
            true,
            vec![
                points(format!("RMS error (±2 SE); slope {:.3} (95% CI [{lo:.3}, {hi:.3}])", fit.slope), nfs.clone(), rms.clone(), rms_se.clone()),
                dashed("fit", nfs.clone(), fitted),
                line("theory slope -1/2", nfs.clone(), theory),
                points("mean reported SE", nfs.clone(), mean_se.clone(), vec![0.0; nfs.len()]),
            ],
        ));
        for i in 0..sizes.len() {
            rms_rows.push(vec![
                qi as f64, nfs[i], rms[i], rms_se[i], mean_se[i], covs[i], fit.slope, lo, hi,
            ]);
        }
    }
    out.tables.push(crate::verify::Table {
        name: "ensemble_rms_and_coverage".into(),
        header: [
            "quantity (0 tau_xy [nkT], 1 q2 [kT/H])",
            "N_f",
            "rms_error",
            "rms_error_se",
            "mean_reported_se",
            "fraction_within_2se",
            "fitted_slope",
            "slope_ci_lo",
            "slope_ci_hi",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: rms_rows,
    });
    out.headline = heads.join("; ");
    out
}
