//! Variance reduction by control variates (`polymer.variance_reduction`, `polymer::control`):
//! exactness for Hookean chains, unbiasedness against the Fokker–Planck reference, the
//! variance-reduction factors at equal N_f, and the calibration of the corrected SEs.

use std::time::Instant;

use super::common::*;
use super::ensemble::{fraction_within_2se, replica_states, scene_with};
use super::startup::FeneRef;
use crate::polymer::observables::{self, StressEstimate};
use crate::polymer::{Coefficient, Scheme, Spring};
use crate::run::homogeneous::HomogeneousState;
use crate::stats::{t_quantile, MeanSe};
use crate::verify::{CaseOutcome, Check, Tier};

/// One output of a run with a control variate: uncorrected, corrected (c = 1) and
/// optimal-coefficient estimates, and the control's exact mean stress (Rouse moments).
struct Rec {
    t: f64,
    raw: StressEstimate,
    cv: StressEstimate,
    opt: StressEstimate,
    exact: Option<[f64; 6]>,
}

fn observe(sc: &crate::scene::HomogeneousScene, st: &HomogeneousState) -> Rec {
    let sp = &sc.polymer.spring;
    let (qx, qy, qz) = st.fields.point(0);
    let raw = observables::stress(sp, st.fields.springs, qx, qy, qz);
    let cv = st.control.as_ref().expect("control variate");
    Rec {
        t: st.step as f64 * sc.dt,
        raw,
        cv: cv.corrected_stress_with(sp, &st.fields, 0, Coefficient::Fixed(1.0)),
        opt: cv.corrected_stress_with(sp, &st.fields, 0, Coefficient::Optimal),
        exact: cv.moments.as_ref().map(|m| m.mean_stress(0)),
    }
}

/// Run `spec` with `variance_reduction = vr` through the real scene layer, recording every
/// output interval (and t = 0).
fn run_rec(spec: &SceneSpec, vr: &str) -> Vec<Rec> {
    let sc = scene_with(spec, &format!("variance_reduction = \"{vr}\"\n"));
    let integ = sc.polymer.integrator();
    let mut st = HomogeneousState::new(&sc);
    let mut out = vec![observe(&sc, &st)];
    while st.step < sc.steps {
        st.advance(&sc, &integ).expect("control-variate run");
        if st.step.is_multiple_of(sc.output_every) || st.step == sc.steps {
            out.push(observe(&sc, &st));
        }
    }
    out
}

/// Wall time of a whole run of `spec` with `variance_reduction = vr` (s).
fn wall(spec: &SceneSpec, vr: &str) -> f64 {
    let sc = scene_with(spec, &format!("variance_reduction = \"{vr}\"\n"));
    let dir = temp_dir("cv_wall");
    let t0 = Instant::now();
    crate::run::homogeneous::run(&sc, dir.path(), &mut crate::run::Silent).expect("run");
    t0.elapsed().as_secs_f64()
}

/// Cost factor (wall time with / without), each the minimum of 3 alternating runs (the
/// machine is shared; the minimum is the least disturbed timing). Reported, never asserted.
fn cost_factor(spec: &SceneSpec, vr: &str) -> f64 {
    let (mut w0, mut w1) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        w0 = w0.min(wall(spec, "none"));
        w1 = w1.min(wall(spec, vr));
    }
    w1 / w0
}

/// Variance-reduction factor of τ_xy (Var without / Var with, same fields, same N_f),
/// averaged over outputs with t_lo ≤ t ≤ t_hi, over `replicas` seeds: (mean, SE) for c = 1
/// and for the optimal coefficient. Var = N_f·SE² of the per-field samples (independent
/// fields), so the ratio is the ratio of the estimators' variances at equal N_f.
fn factor(
    spec: &SceneSpec,
    vr: &str,
    t_lo: f64,
    t_hi: f64,
    replicas: usize,
    seed0: u64,
) -> (MeanSe, MeanSe) {
    let per: Vec<(f64, f64)> = (0..replicas)
        .map(|r| {
            let mut sp = spec.clone();
            sp.seed = seed0 + r as u64;
            let recs = run_rec(&sp, vr);
            let sel: Vec<&Rec> = recs
                .iter()
                .filter(|x| x.t >= t_lo - 1e-9 && x.t <= t_hi + 1e-9)
                .collect();
            let n = sel.len() as f64;
            let f1 = sel
                .iter()
                .map(|x| (x.raw.tau_se[3] / x.cv.tau_se[3]).powi(2))
                .sum::<f64>()
                / n;
            let fo = sel
                .iter()
                .map(|x| (x.raw.tau_se[3] / x.opt.tau_se[3]).powi(2))
                .sum::<f64>()
                / n;
            (f1, fo)
        })
        .collect();
    let a: Vec<f64> = per.iter().map(|p| p.0).collect();
    let b: Vec<f64> = per.iter().map(|p| p.1).collect();
    (MeanSe::from_samples(&a), MeanSe::from_samples(&b))
}

/// Relative round-off allowance of the Hookean-exactness checks: the corrector of a Hookean
/// chain converges to tolerance 1e-10 (relative to max(1, |Q|)), and the control and main
/// fields run the same arithmetic, so the corrected samples are the exact mean to ~1e-15;
/// 1e-9 leaves room for the convergence tolerance of chains (measured 2026-12-15: max
/// deviation < 1e-13 for M = 2, 4, all schemes, Wi = 1, dt = 0.02, N_f = 200).
const EXACT_REL: f64 = 1e-9;

/// Allowance for the trapezoidal O(Δt²) bias of FENE b = 50 at Δt = 0.01 (Wi = 1) and
/// 0.002 (Wi = 10), on top of 4 corrected SEs: METHOD.md §3.3 bounds the trapezoidal
/// equilibrium ⟨Q²⟩ bias by 0.01 at Δt = 0.05, i.e. 4e-4 (Δt/0.01)²-scaled; we allow 1e-3
/// nkT in τ_xy and N1 (measured 2026-12-15, N_f = 20 000 with the Hookean control:
/// |mean − reference| ≤ 2.6 SE at every output without any allowance).
const TRAP_BIAS: f64 = 1e-3;

/// The case `polymer_control_variates`.
pub fn control_variates(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let full = tier == Tier::Full;

    // (a) Hookean main fields with the Hookean control: corrected = Rouse moments to round-off;
    // the moments equal the independent recursion common::hookean_discrete_moments.
    let mut max_dev = 0.0f64;
    for scheme in [Scheme::Euler, Scheme::SemiImplicit, Scheme::Trapezoidal] {
        for beads in [2usize, 4] {
            let mut spec = SceneSpec::shear(1.0, Spring::Hookean, beads, 200, scheme);
            spec.dt = 0.02;
            spec.t_end = 2.0;
            spec.output_interval = 0.2;
            spec.seed = 11;
            let recs = run_rec(&spec, "hookean");
            let every = 10;
            let steps = 100;
            let disc = hookean_discrete_moments(beads, scheme, &shear(1.0), spec.dt, steps, every);
            let (mut dev, mut dev_ode, mut se_max) = (0.0f64, 0.0f64, 0.0f64);
            for (r, x) in recs.iter().enumerate() {
                let m = x.exact.expect("Rouse moments");
                let n = (beads - 1) as f64;
                let ode_ref = [disc[r][(0, 0)] - n, disc[r][(0, 1)]];
                for (c, &v) in [(0usize, &m[0]), (3, &m[3])] {
                    dev = dev.max((x.cv.tau[c] - v).abs() / (1.0 + v.abs()));
                    se_max = se_max.max(x.cv.tau_se[c] / (1.0 + v.abs()));
                }
                dev_ode = dev_ode
                    .max((m[0] - ode_ref[0]).abs() / (1.0 + ode_ref[0].abs()))
                    .max((m[3] - ode_ref[1]).abs() / (1.0 + ode_ref[1].abs()));
            }
            max_dev = max_dev.max(dev).max(dev_ode);
            let lab = format!("Hookean M={beads} {}", scheme_key(scheme));
            out.checks.push(Check::at_most(
                format!("{lab}: max rel |corrected - Rouse moments| (tau_xx, tau_xy)"),
                dev,
                0.0,
                EXACT_REL,
            ));
            out.checks.push(Check::at_most(
                format!("{lab}: max rel corrected SE"),
                se_max,
                0.0,
                EXACT_REL,
            ));
            out.checks.push(Check::at_most(
                format!("{lab}: max rel |Rouse moments - independent recursion|"),
                dev_ode,
                0.0,
                1e-12,
            ));
        }
    }
    heads.push(format!(
        "Hookean + Hookean control = Rouse moments to {max_dev:.1e}"
    ));

    // (b) Unbiased: FENE b = 50 dumbbells with the Hookean control vs Fokker–Planck.
    let b = 50.0;
    let fene = Spring::Fene { b };
    let nf_b = if full { 20_000 } else { 2_000 };
    let mut rows_b: Vec<Vec<f64>> = vec![Vec::new(); 7];
    for (wi, dt, out_dt, t_end, file) in [
        (
            1.0,
            0.01,
            0.1,
            if full { 15.0 } else { 5.0 },
            "fene_dumbbell_startup_b50_wi1.csv",
        ),
        (10.0, 0.002, 0.04, 2.0, "fene_dumbbell_startup_b50_wi10.csv"),
    ] {
        let reference = FeneRef::load(file);
        let mut spec = SceneSpec::shear(wi, fene, 2, nf_b, Scheme::Trapezoidal);
        spec.dt = dt;
        spec.t_end = t_end;
        spec.output_interval = out_dt;
        spec.seed = 5000 + wi as u64;
        let recs = run_rec(&spec, "hookean");
        let mut max_z = 0.0f64;
        for x in recs.iter().skip(1) {
            let (rt, rn) = reference.at(x.t);
            let lab = format!("FENE b=50 Wi={wi} t={:.2} (Hookean control)", x.t);
            out.checks.push(Check::abs(
                format!("{lab}: tau_xy"),
                x.cv.tau[3],
                rt,
                4.0 * x.cv.tau_se[3] + TRAP_BIAS,
            ));
            out.checks.push(Check::abs(
                format!("{lab}: N1"),
                x.cv.n1,
                rn,
                4.0 * x.cv.n1_se + TRAP_BIAS,
            ));
            max_z = max_z
                .max((x.cv.tau[3] - rt).abs() / x.cv.tau_se[3])
                .max((x.cv.n1 - rn).abs() / x.cv.n1_se);
            for (c, v) in [
                wi,
                x.t,
                x.cv.tau[3],
                x.cv.tau_se[3],
                x.raw.tau_se[3],
                rt,
                x.cv.n1,
            ]
            .into_iter()
            .enumerate()
            {
                rows_b[c].push(v);
            }
        }
        heads.push(format!("FENE Wi={wi} vs Fokker-Planck: max |z| {max_z:.2}"));
    }
    for wi in [1.0, 10.0] {
        let sel: Vec<usize> = (0..rows_b[0].len())
            .filter(|&i| rows_b[0][i] == wi)
            .collect();
        let col = |c: usize| sel.iter().map(|&i| rows_b[c][i]).collect::<Vec<f64>>();
        out.figures.push(figure(
            format!("cv_fene_b50_wi{wi}_tau_xy"),
            format!("FENE b = 50 dumbbells, start-up shear Wi = {wi}, N_f = {nf_b}: Hookean control variate (±2 corrected SE) vs Fokker-Planck"),
            "t [lambda_H]",
            "tau_xy [nkT]",
            false,
            vec![
                points("BCF with Hookean control (±2 SE)", col(1), col(2), col(3)),
                line("Fokker-Planck reference", col(1), col(5)),
            ],
        ));
        let mut f = figure(
            format!("cv_fene_b50_wi{wi}_se"),
            format!("FENE b = 50 dumbbells, Wi = {wi}, N_f = {nf_b}: SE of tau_xy with and without the Hookean control (same fields)"),
            "t [lambda_H]",
            "SE of tau_xy [nkT]",
            true,
            vec![
                line("without control", col(1), col(4)),
                line("with Hookean control (c = 1)", col(1), col(3)),
            ],
        );
        f.log_x = false;
        out.figures.push(f);
    }
    out.tables.push(table(
        "cv_fene_b50_vs_fokker_planck",
        vec![
            ("Wi", rows_b[0].clone()),
            ("t [lambda_H]", rows_b[1].clone()),
            ("tau_xy_cv [nkT]", rows_b[2].clone()),
            ("tau_xy_cv_se [nkT]", rows_b[3].clone()),
            ("tau_xy_uncorrected_se [nkT]", rows_b[4].clone()),
            ("tau_xy_ref [nkT]", rows_b[5].clone()),
            ("n1_cv [nkT]", rows_b[6].clone()),
        ],
    ));

    // FENE chains M = 5: with the Hookean control vs without (independent seeds).
    {
        let mut spec = SceneSpec::shear(
            1.0,
            fene,
            5,
            if full { 4000 } else { 1000 },
            Scheme::SemiImplicit,
        );
        spec.dt = 0.01;
        spec.t_end = 3.0;
        spec.output_interval = 0.5;
        spec.seed = 6001;
        let with = run_rec(&spec, "hookean");
        spec.seed = 6002;
        let (res, without) = run_scene(&spec);
        res.expect("FENE M = 5 run");
        let (txy, se) = (without.col("tau_xy"), without.col("tau_xy_se"));
        let mut max_z = 0.0f64;
        for (r, x) in with.iter().enumerate().skip(1) {
            let comb = (x.cv.tau_se[3].powi(2) + se[r].powi(2)).sqrt();
            out.checks.push(Check::abs(
                format!(
                    "FENE M=5 b=50 Wi=1 t={:.1}: tau_xy with vs without control",
                    x.t
                ),
                x.cv.tau[3],
                txy[r],
                4.0 * comb,
            ));
            max_z = max_z.max((x.cv.tau[3] - txy[r]).abs() / comb);
        }
        heads.push(format!("FENE M=5 with vs without: max |z| {max_z:.2}"));
    }

    // (c) Variance-reduction factors at equal N_f (8 seeds each, full tier 32 for the
    // steady-state setting; CI = mean ± t SE).
    let mut frows: Vec<Vec<f64>> = vec![Vec::new(); 10];
    struct F {
        label: &'static str,
        spring: Spring,
        beads: usize,
        wi: f64,
        dt: f64,
        vr: &'static str,
        t_lo: f64,
        t_hi: f64,
        nf: usize,
        required: Option<f64>,
        /// Full tier: seeds, and whether the lower 95 % CI bound must clear `required`
        /// (measured 2026-12-15, 32 seeds 7101–7132 of this setting: 11.15, CI [10.73, 11.57];
        /// 8 seeds: 10.5 [9.7, 11.3], so 8 cannot make the statement definite).
        full_reps: usize,
        ci_check: bool,
    }
    let settings = [
        F {
            label: "FENE b=50 M=2 Wi=1, hookean, 0.5<=t<=3",
            spring: fene,
            beads: 2,
            wi: 1.0,
            dt: 0.01,
            vr: "hookean",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 1000,
            required: Some(20.0),
            full_reps: 8,
            ci_check: false,
        },
        F {
            label: "FENE b=50 M=2 Wi=1, hookean, 10<=t<=12",
            spring: fene,
            beads: 2,
            wi: 1.0,
            dt: 0.01,
            vr: "hookean",
            t_lo: 10.0,
            t_hi: 12.0,
            nf: 1000,
            required: Some(10.0),
            full_reps: 32,
            ci_check: true,
        },
        F {
            label: "Hookean M=2 Wi=0.1, equilibrium, 0.5<=t<=3",
            spring: Spring::Hookean,
            beads: 2,
            wi: 0.1,
            dt: 0.01,
            vr: "equilibrium",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 1000,
            required: Some(10.0),
            full_reps: 8,
            ci_check: false,
        },
        F {
            label: "Hookean M=2 Wi=1, equilibrium, 0.5<=t<=3",
            spring: Spring::Hookean,
            beads: 2,
            wi: 1.0,
            dt: 0.01,
            vr: "equilibrium",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 1000,
            required: None,
            full_reps: 8,
            ci_check: false,
        },
        F {
            label: "FENE b=50 M=2 Wi=10, hookean, 0.5<=t<=3",
            spring: fene,
            beads: 2,
            wi: 10.0,
            dt: 0.002,
            vr: "hookean",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 1000,
            required: None,
            full_reps: 8,
            ci_check: false,
        },
        F {
            label: "FENE b=50 M=5 Wi=1, hookean, 0.5<=t<=3",
            spring: fene,
            beads: 5,
            wi: 1.0,
            dt: 0.01,
            vr: "hookean",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 500,
            required: None,
            full_reps: 8,
            ci_check: false,
        },
        F {
            label: "FENE b=50 M=2 Wi=1, equilibrium, 0.5<=t<=3",
            spring: fene,
            beads: 2,
            wi: 1.0,
            dt: 0.01,
            vr: "equilibrium",
            t_lo: 0.5,
            t_hi: 3.0,
            nf: 1000,
            required: None,
            full_reps: 8,
            ci_check: false,
        },
    ];
    for (i, s) in settings.iter().enumerate() {
        let mut spec = SceneSpec::shear(s.wi, s.spring, s.beads, s.nf, Scheme::SemiImplicit);
        spec.dt = s.dt;
        spec.t_end = s.t_hi;
        spec.output_interval = if s.dt < 0.005 { 0.1 } else { 0.5 };
        let reps = if full { s.full_reps } else { 8 };
        let t7 = t_quantile((reps - 1) as f64, 0.95);
        let (f1, fo) = factor(&spec, s.vr, s.t_lo, s.t_hi, reps, 7000 + 100 * i as u64);
        let cost = cost_factor(&spec, s.vr);
        if let Some(req) = s.required {
            out.checks.push(Check::at_least(
                format!(
                    "{}: variance-reduction factor (c = 1, N_f = {}, {reps} seeds)",
                    s.label, s.nf
                ),
                f1.mean,
                req,
                0.0,
            ));
            if full && s.ci_check {
                out.checks.push(Check::at_least(
                    format!(
                        "{}: lower 95 % CI bound of the factor (c = 1, N_f = {}, {reps} seeds)",
                        s.label, s.nf
                    ),
                    f1.mean - t7 * f1.se,
                    req,
                    0.0,
                ));
            }
        }
        heads.push(format!(
            "{} ({reps} seeds): {:.1} [{:.1}, {:.1}] (optimal c {:.1}), cost x{:.2}",
            s.label,
            f1.mean,
            f1.mean - t7 * f1.se,
            f1.mean + t7 * f1.se,
            fo.mean,
            cost
        ));
        for (c, v) in [
            i as f64,
            s.wi,
            s.nf as f64,
            f1.mean,
            f1.mean - t7 * f1.se,
            f1.mean + t7 * f1.se,
            fo.mean,
            fo.se,
            cost,
            f1.mean / cost,
        ]
        .into_iter()
        .enumerate()
        {
            frows[c].push(v);
        }
    }
    out.tables.push(table(
        "cv_variance_reduction_factors",
        vec![
            ("setting (index into the headline list)", frows[0].clone()),
            ("Wi", frows[1].clone()),
            ("N_f", frows[2].clone()),
            ("factor_c1 (Var without / with)", frows[3].clone()),
            ("factor_c1_ci95_lo", frows[4].clone()),
            ("factor_c1_ci95_hi", frows[5].clone()),
            ("factor_optimal_c", frows[6].clone()),
            ("factor_optimal_c_se", frows[7].clone()),
            ("cost_factor (wall with / without)", frows[8].clone()),
            ("variance_gain_at_equal_wall_time", frows[9].clone()),
        ],
    ));

    // (d) Calibration: coverage of ±2 SE over 400 replicas with each control variate, in the
    // setting of polymer_ensemble_size (dumbbells, start-up shear Wi = 1, SI dt = 0.05, t = 1).
    let replicas = if full { 1000 } else { 400 };
    let nf_d = 400;
    let mk = |spring: Spring, nf: usize| {
        let mut spec = SceneSpec::shear(1.0, spring, 2, nf, Scheme::SemiImplicit);
        spec.dt = 0.05;
        spec.t_end = 1.0;
        spec.output_interval = 1.0;
        spec
    };
    // Equilibrium control, Hookean: reference = exact discrete mean.
    let c = hookean_discrete_moments(2, Scheme::SemiImplicit, &shear(1.0), 0.05, 20, 20)[1];
    let pick = |st: &HomogeneousState, sp: &Spring, coef: Coefficient| {
        st.control
            .as_ref()
            .expect("control")
            .corrected_stress_with(sp, &st.fields, 0, coef)
    };
    let eq: Vec<(f64, f64)> = replica_states(
        &mk(Spring::Hookean, nf_d),
        "variance_reduction = \"equilibrium\"\n",
        replicas,
        8_000_000,
        |st| {
            let s = pick(st, &Spring::Hookean, Coefficient::Fixed(1.0));
            (s.tau[3] - c[(0, 1)], s.tau_se[3])
        },
    );
    // Hookean control, FENE b = 50: reference from one independent run with 100 000 fields
    // (its SE is ~1/16 of a replica's, adding < 0.4 % to the error variance).
    let big = replica_states(
        &mk(fene, 100_000),
        "variance_reduction = \"hookean\"\n",
        1,
        9_999_999,
        |st| pick(st, &fene, Coefficient::Fixed(1.0)),
    )[0];
    let hk: Vec<(f64, f64, f64, f64)> = replica_states(
        &mk(fene, nf_d),
        "variance_reduction = \"hookean\"\n",
        replicas,
        9_000_000,
        |st| {
            let s = pick(st, &fene, Coefficient::Fixed(1.0));
            let o = pick(st, &fene, Coefficient::Optimal);
            (
                s.tau[3] - big.tau[3],
                s.tau_se[3],
                o.tau[3] - big.tau[3],
                o.tau_se[3],
            )
        },
    );
    // Optimal coefficient above its threshold: N_f = 4 OPTIMAL_MIN_FIELDS (issue 27 item 5.3).
    let nf_big = 4 * OPTIMAL_MIN_FIELDS;
    let hk_big: Vec<(f64, f64)> = replica_states(
        &mk(fene, nf_big),
        "variance_reduction = \"hookean\"\n",
        replicas,
        9_700_000,
        |st| {
            let o = pick(st, &fene, Coefficient::Optimal);
            (o.tau[3] - big.tau[3], o.tau_se[3])
        },
    );
    // Optimal coefficient at small N_f = 100: its O(1/N_f) bias (paired with c = 1).
    let small: Vec<(f64, f64, f64)> = replica_states(
        &mk(fene, 100),
        "variance_reduction = \"hookean\"\n",
        replicas,
        9_500_000,
        |st| {
            let s = pick(st, &fene, Coefficient::Fixed(1.0));
            let o = pick(st, &fene, Coefficient::Optimal);
            (o.tau[3] - s.tau[3], o.tau_se[3], o.tau[3] - big.tau[3])
        },
    );
    let cov_eq = fraction_within_2se(&eq);
    let hk1: Vec<(f64, f64)> = hk.iter().map(|x| (x.0, x.1)).collect();
    let hko: Vec<(f64, f64)> = hk.iter().map(|x| (x.2, x.3)).collect();
    let sm_o: Vec<(f64, f64)> = small.iter().map(|x| (x.2, x.1)).collect();
    let cov_hk = fraction_within_2se(&hk1);
    let cov_hko = fraction_within_2se(&hko);
    let cov_smo = fraction_within_2se(&sm_o);
    let cov_big = fraction_within_2se(&hk_big);
    // The optimal coefficient is claimed (coverage checked) only at N_f >= OPTIMAL_MIN_FIELDS.
    assert_eq!(
        nf_d, OPTIMAL_MIN_FIELDS,
        "optimal-c coverage checked at the threshold"
    );
    let lab_big = format!("hookean control, FENE b=50, N_f={nf_big}, optimal c");
    for (lab, v) in [
        ("equilibrium control, Hookean, N_f=400", cov_eq),
        ("hookean control, FENE b=50, N_f=400, c=1", cov_hk),
        ("hookean control, FENE b=50, N_f=400, optimal c", cov_hko),
        (lab_big.as_str(), cov_big),
    ] {
        out.checks.push(Check::abs(
            format!("{lab}: fraction of |error| < 2 SE over {replicas} replicas"),
            v,
            0.945,
            0.045,
        ));
    }
    // RMS error / mean reported SE (1 for a calibrated SE), reported.
    let rms_ratio = |v: &[(f64, f64)]| {
        let n = v.len() as f64;
        (v.iter().map(|x| x.0 * x.0).sum::<f64>() / n).sqrt()
            / (v.iter().map(|x| x.1).sum::<f64>() / n)
    };
    heads.push(format!(
        "RMS error / mean SE: equilibrium {:.3}, hookean {:.3}, optimal c {:.3}, optimal c N_f=100 {:.3}",
        rms_ratio(&eq),
        rms_ratio(&hk1),
        rms_ratio(&hko),
        rms_ratio(&sm_o)
    ));
    let bias = MeanSe::from_samples(&small.iter().map(|x| x.0).collect::<Vec<_>>());
    let mean_se_small = small.iter().map(|x| x.1).sum::<f64>() / replicas as f64;
    out.checks.push(Check::at_most(
        "optimal c, N_f=100: |E[opt - fixed]| + 2 SE of it, relative to the mean reported SE",
        (bias.mean.abs() + 2.0 * bias.se) / mean_se_small,
        0.0,
        1.0,
    ));
    heads.push(format!(
        "coverage ±2 SE: equilibrium {cov_eq:.3}, hookean {cov_hk:.3} (optimal c {cov_hko:.3}, N_f={nf_big} {cov_big:.3}; N_f=100, below the optimal coefficient's N_f >= {OPTIMAL_MIN_FIELDS}, {cov_smo:.3}, not claimed); optimal-c bias at N_f=100 {:.2e} ± {:.1e} vs SE {:.2e}",
        bias.mean, bias.se, mean_se_small
    ));
    out.tables.push(table(
        "cv_coverage",
        vec![
            (
                "case (0 eq/Hookean, 1 hookean/FENE c=1, 2 optimal c, 3 optimal c N_f=100, 4 optimal c N_f=1600)",
                vec![0.0, 1.0, 2.0, 3.0, 4.0],
            ),
            (
                "fraction_within_2se",
                vec![cov_eq, cov_hk, cov_hko, cov_smo, cov_big],
            ),
            ("replicas", vec![replicas as f64; 5]),
            (
                "rms_error_over_mean_se",
                vec![
                    rms_ratio(&eq),
                    rms_ratio(&hk1),
                    rms_ratio(&hko),
                    rms_ratio(&sm_o),
                    rms_ratio(&hk_big),
                ],
            ),
        ],
    ));
    if full {
        coupled(&mut out, &mut heads);
    }
    out.headline = heads.join("; ");
    out
}

/// Smallest N_f at which the optimal control-variate coefficient (`Coefficient::Optimal`,
/// c* = Cov/Var estimated from the same N_f samples) is claimed calibrated: the ±2 SE coverage
/// is checked in 0.90–0.99 at N_f = 400 and 1600 (Hookean control, FENE b = 50, start-up shear
/// Wi = 1, t = 1). Below it the estimated c* and the SE that ignores its noise under-cover:
/// measured 2026-12-21 (full tier, 1000 replicas) at N_f = 100 coverage 0.886 and RMS
/// error / mean SE 1.21, against 0.914 and 1.07 at N_f = 400. The suite computes N_f = 100 only
/// for the O(1/N_f) bias check and reports its coverage as not claimed; nothing outside the
/// verification uses the optimal coefficient (the scene layer fixes c = 1).
pub const OPTIMAL_MIN_FIELDS: usize = 400;

/// Centreline velocity u(y = 0.5) at every output of a 1-D channel scene `text` (real scene
/// layer and driver).
fn centreline(text: &str) -> (Vec<f64>, Vec<f64>) {
    let sc = match crate::scene::parse_scene(text) {
        Ok(crate::scene::Scene::Channel(c)) => c,
        Ok(_) => panic!("not a channel scene:\n{text}"),
        Err(e) => panic!("scene rejected: {e}\n{text}"),
    };
    let (res, tables) = crate::run::channel::collect(&sc, &mut crate::run::Silent);
    res.expect("channel run");
    let h = tables.history;
    (h.col("t"), h.col("u_y0.5"))
}

/// Full tier: coupled start-up flows (1-D solver), SD of the centreline velocity over 8 seeds
/// with and without the control variate at equal N_f.
fn coupled(out: &mut CaseOutcome, heads: &mut Vec<String>) {
    use rayon::prelude::*;
    let seeds = 8u64;
    let settings = [
        (
            "Poiseuille (1, 0.5, 0.5) Hookean, equilibrium control, N_f = 2000",
            "kind = \"poiseuille\"\nsolver = \"channel_1d\"\nt_end = 3.0\noutput_interval = 0.1\n\n[flow]\nre = 1.0\nwi = 0.5\nbeta = 0.5\n\n[sph]\nparticles_across = 20\n\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = 2000\n",
            "equilibrium",
        ),
        (
            "Couette (0.1, 1, 0.1) FENE b = 50, Hookean control, N_f = 1000",
            "kind = \"couette\"\nsolver = \"channel_1d\"\nt_end = 2.0\noutput_interval = 0.1\n\n[flow]\nre = 0.1\nwi = 1.0\nbeta = 0.1\n\n[sph]\nparticles_across = 20\n\n[polymer]\nspring = \"fene\"\nb = 50.0\nbeads = 2\nfields = 1000\nsubsteps = 10\n",
            "hookean",
        ),
    ];
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); 4];
    for (i, (label, body, vr)) in settings.iter().enumerate() {
        let run = |v: &str| -> (Vec<f64>, Vec<Vec<f64>>) {
            let r: Vec<(Vec<f64>, Vec<f64>)> = (1..=seeds)
                .into_par_iter()
                .map(|s| {
                    centreline(&format!(
                        "[scene]\n{body}seed = {s}\nvariance_reduction = \"{v}\"\n"
                    ))
                })
                .collect();
            (r[0].0.clone(), r.into_iter().map(|x| x.1).collect())
        };
        let (t, without) = run("none");
        let (_, with) = run(vr);
        let sd = |runs: &Vec<Vec<f64>>, k: usize| {
            let v: Vec<f64> = runs.iter().map(|r| r[k]).collect();
            MeanSe::from_samples(&v).se * (seeds as f64).sqrt()
        };
        let mut ratios = Vec::new();
        for k in 0..t.len() {
            if t[k] >= 0.5 - 1e-9 {
                let (a, b) = (sd(&without, k), sd(&with, k));
                ratios.push((a / b).powi(2));
                for (c, v) in [i as f64, t[k], a, b].into_iter().enumerate() {
                    rows[c].push(v);
                }
            }
        }
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
        heads.push(format!(
            "{label}: centreline-velocity variance without/with over {seeds} seeds, mean over t >= 0.5: {mean_ratio:.2}"
        ));
        if *vr == "equilibrium" {
            // The κ = 0 control is the same at every point, so its correction is uniform in
            // space and has no divergence: the velocity is unchanged (to round-off).
            out.checks.push(Check::abs(
                format!("{label}: velocity variance ratio (uniform correction, no effect)"),
                mean_ratio,
                1.0,
                1e-6,
            ));
        } else {
            // Measured 2026-12-15 (same setting, 8 seeds): ratios 20-28 for t <= 1.5, 6 at t = 2;
            // the 95 % range of a (7, 7)-dof variance ratio is a factor ~5 either way.
            out.checks.push(Check::at_least(
                format!("{label}: mean velocity variance ratio"),
                mean_ratio,
                3.0,
                0.0,
            ));
        }
    }
    out.tables.push(table(
        "cv_coupled_centreline_sd",
        vec![
            (
                "setting (0 Poiseuille/equilibrium, 1 Couette/hookean)",
                rows[0].clone(),
            ),
            ("t [L/U]", rows[1].clone()),
            ("sd_u_centre_without [U]", rows[2].clone()),
            ("sd_u_centre_with [U]", rows[3].clone()),
        ],
    ));
}
