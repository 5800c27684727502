//! Homogeneous start-up of simple shear: Hookean chains against the exact Rouse solution,
//! FENE dumbbells (b = 50) against the deterministic Fokker–Planck reference.

use super::common::*;
use crate::analytic::rouse;
use crate::polymer::{ChainIntegrator, Scheme, Spring};
use crate::verify::{CaseOutcome, Check, Tier};

/// One start-up run through the real driver, reduced to (t, τ_xy, SE, N1, SE) columns.
struct Bd {
    t: Vec<f64>,
    txy: Vec<f64>,
    txy_se: Vec<f64>,
    n1: Vec<f64>,
    n1_se: Vec<f64>,
}

fn run_bd(spec: &SceneSpec) -> Bd {
    let (res, h) = run_scene(spec);
    if let Err(e) = res {
        panic!("start-up run failed: {e}\n{}", spec.text());
    }
    Bd {
        t: h.col("t"),
        txy: h.col("tau_xy"),
        txy_se: h.col("tau_xy_se"),
        n1: h.col("n1"),
        n1_se: h.col("n1_se"),
    }
}

/// Hookean chains, M = 2, 3, 5, 10, Wi = 1 and 10, semi-implicit scheme.
pub fn hookean(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let nf = match tier {
        Tier::Quick => 5_000,
        Tier::Full => 20_000,
    };
    let mut max_z_exact = 0.0f64;
    let mut max_z_disc = 0.0f64;
    let mut max_bias_over_4se = 0.0f64;
    let mut figs = Vec::new();
    let configs = [(1.0, 0.01, 0.1), (10.0, 0.0025, 0.05)];
    let t_end_of = |wi: f64, out_dt: f64, beads: usize| -> f64 {
        let l1 = rouse::relaxation_times(beads)[0];
        let t_end: f64 = match (tier, wi > 1.0) {
            (Tier::Quick, false) => 4.0,
            (Tier::Quick, true) => 2.0,
            (Tier::Full, false) => (3.0 * l1).max(5.0),
            (Tier::Full, true) => (1.5 * l1).max(3.0),
        };
        (t_end / out_dt).round() * out_dt
    };
    // The SE multiplier for the whole family of checks (τ_xy and N1 at every output time of
    // every configuration) at family-wise false-alarm probability 1e-3, at least 4. The
    // per-check 4 SE of before let the family's largest |z| decide: measured 2026-12-21
    // (full tier, 3556 checks, four seed sets): max |z| 2.66, 3.04, 3.11, 4.39 (the last
    // failed 20 checks of one correlated M = 10, Wi = 10 excursion; the earlier generator's
    // realisation gave 3.58).
    let family: usize = configs
        .iter()
        .flat_map(|&(wi, _, out_dt)| {
            [2usize, 3, 5, 10]
                .map(|m| 2 * ((t_end_of(wi, out_dt, m) / out_dt).round() as usize + 1))
        })
        .sum();
    let k = crate::stats::family_factor(family, 1e-3, 4.0);
    for (wi, dt, out_dt) in configs {
        let mut s_txy = Vec::new();
        let mut s_n1 = Vec::new();
        for (mi, beads) in [2usize, 3, 5, 10].into_iter().enumerate() {
            let t_end = t_end_of(wi, out_dt, beads);
            let mut spec = SceneSpec::shear(wi, Spring::Hookean, beads, nf, Scheme::SemiImplicit);
            spec.t_end = t_end;
            spec.dt = dt;
            spec.output_interval = out_dt;
            spec.seed = 2000 + 10 * mi as u64 + wi as u64;
            let bd = run_bd(&spec);
            let every = (out_dt / dt).round() as usize;
            let steps = (t_end / dt).round() as usize;
            let disc =
                hookean_discrete_moments(beads, Scheme::SemiImplicit, &shear(wi), dt, steps, every);
            let mut ex_txy = Vec::new();
            let mut ex_n1 = Vec::new();
            let mut bias_txy = Vec::new();
            let mut bias_n1 = Vec::new();
            for (r, &t) in bd.t.iter().enumerate() {
                let (txy, n1) = rouse::startup_shear(beads, wi, t);
                let d = &disc[r];
                let (dtxy, dn1) = (d[(0, 1)], d[(0, 0)] - d[(1, 1)]);
                ex_txy.push(txy);
                ex_n1.push(n1);
                bias_txy.push(dtxy - txy);
                bias_n1.push(dn1 - n1);
                let lab = format!("M={beads} Wi={wi} t={t:.2}");
                out.checks.push(Check::abs(
                    format!("{lab}: tau_xy"),
                    bd.txy[r],
                    txy,
                    k * bd.txy_se[r] + (dtxy - txy).abs(),
                ));
                out.checks.push(Check::abs(
                    format!("{lab}: N1"),
                    bd.n1[r],
                    n1,
                    k * bd.n1_se[r] + (dn1 - n1).abs(),
                ));
                if r > 0 {
                    max_z_exact = max_z_exact
                        .max(((bd.txy[r] - txy) / bd.txy_se[r]).abs())
                        .max(((bd.n1[r] - n1) / bd.n1_se[r]).abs());
                    max_z_disc = max_z_disc
                        .max(((bd.txy[r] - dtxy) / bd.txy_se[r]).abs())
                        .max(((bd.n1[r] - dn1) / bd.n1_se[r]).abs());
                    max_bias_over_4se = max_bias_over_4se
                        .max((dtxy - txy).abs() / (4.0 * bd.txy_se[r]))
                        .max((dn1 - n1).abs() / (4.0 * bd.n1_se[r]));
                }
            }
            out.tables.push(table(
                format!("hookean_startup_m{beads}_wi{wi}"),
                vec![
                    ("t [lambda_H]", bd.t.clone()),
                    ("tau_xy_bd [nkT]", bd.txy.clone()),
                    ("tau_xy_se [nkT]", bd.txy_se.clone()),
                    ("tau_xy_exact [nkT]", ex_txy.clone()),
                    ("tau_xy_dt_bias [nkT]", bias_txy),
                    ("n1_bd [nkT]", bd.n1.clone()),
                    ("n1_se [nkT]", bd.n1_se.clone()),
                    ("n1_exact [nkT]", ex_n1.clone()),
                    ("n1_dt_bias [nkT]", bias_n1),
                ],
            ));
            s_txy.push(points(
                format!("BCF M={beads}"),
                bd.t.clone(),
                bd.txy.clone(),
                bd.txy_se.clone(),
            ));
            s_txy.push(line(format!("Rouse exact M={beads}"), bd.t.clone(), ex_txy));
            s_n1.push(points(
                format!("BCF M={beads}"),
                bd.t.clone(),
                bd.n1.clone(),
                bd.n1_se.clone(),
            ));
            s_n1.push(line(format!("Rouse exact M={beads}"), bd.t.clone(), ex_n1));
        }
        figs.push(figure(
            format!("hookean_startup_tau_xy_wi{wi}"),
            format!("Hookean chains, start-up shear Wi = {wi}: tau_xy (BCF ±2 SE, N_f = {nf}, semi-implicit dt = {dt})"),
            "t [lambda_H]",
            "tau_xy [nkT]",
            false,
            s_txy,
        ));
        figs.push(figure(
            format!("hookean_startup_n1_wi{wi}"),
            format!("Hookean chains, start-up shear Wi = {wi}: N1 (BCF ±2 SE, N_f = {nf}, semi-implicit dt = {dt})"),
            "t [lambda_H]",
            "N1 [nkT]",
            false,
            s_n1,
        ));
    }
    // the family size above is derived from the output grid ahead of the runs: it must be
    // the number of checks the runs produced, or k would belong to another family
    assert_eq!(
        out.checks.len(),
        family,
        "polymer_hookean_startup: family size"
    );
    out.figures = figs;
    out.headline = format!(
        "max |z| vs exact Rouse {max_z_exact:.2}, vs exact discrete-scheme mean {max_z_disc:.2} (family threshold {k:.2} SE); max dt-bias/(4 SE) = {max_bias_over_4se:.3} ({} checks)",
        out.checks.len()
    );
    out
}

/// Reference rows of a FENE start-up CSV, looked up by time.
pub(super) struct FeneRef(pub(super) CsvData);

impl FeneRef {
    pub(super) fn load(name: &str) -> Self {
        FeneRef(read_csv(&reference_path(name)))
    }
    /// (τ_xy, N1) at time t (exact row match to 1e-9).
    pub(super) fn at(&self, t: f64) -> (f64, f64) {
        let ti = self
            .0
            .header
            .iter()
            .position(|h| h == "t")
            .expect("t column");
        let a = self
            .0
            .header
            .iter()
            .position(|h| h == "tau_xy")
            .expect("tau_xy column");
        let b = self
            .0
            .header
            .iter()
            .position(|h| h == "n1")
            .expect("n1 column");
        let row = self
            .0
            .rows
            .iter()
            .find(|r| (r[ti] - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no reference row at t = {t}"));
        (row[a], row[b])
    }
}

/// Committed ceilings (τ_xy, N1 in nkT) of the semi-implicit Δt bias |e(Δt)| ≈ |2D| of the
/// FENE b = 50 dumbbell start-up at the case's (Wi, Δt) = (1, 0.01) and (10, 0.002), over all
/// output times. Measured once (2026-12-15, full tier: coupled antithetic Δt / Δt/2 run on
/// 1e4 fields, t ≤ 15 and 10): Wi = 1: max|2D_τ| = 0.0025, max 2(|D_N1| + 2 SE) = 0.0045;
/// Wi = 10: max|2D_τ| = 0.0206 (at the overshoot, t = 0.4), max 2(|D_N1| + 2 SE) = 0.091.
/// Ceilings ≈ 1.5× those.
fn fene_bias_ceiling(wi: f64) -> (f64, f64) {
    if wi > 1.0 {
        (0.03, 0.14)
    } else {
        (0.004, 0.007)
    }
}

/// FENE dumbbells, b = 50, Wi = 1 and 10, semi-implicit scheme, against the Fokker–Planck
/// reference; the Δt bias bound committed ([`fene_bias_ceiling`]).
pub fn fene(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (nf, nc) = match tier {
        Tier::Quick => (10_000, 2_000),
        Tier::Full => (50_000, 10_000),
    };
    let b = 50.0;
    let spring = Spring::Fene { b };
    let mut heads = Vec::new();
    for (wi, dt, out_dt, file) in [
        (1.0, 0.01, 0.1, "fene_dumbbell_startup_b50_wi1.csv"),
        (10.0, 0.002, 0.04, "fene_dumbbell_startup_b50_wi10.csv"),
    ] {
        let t_end: f64 = match (tier, wi > 1.0) {
            (Tier::Quick, false) => 5.0,
            (Tier::Quick, true) => 2.0,
            (Tier::Full, false) => 15.0,
            (Tier::Full, true) => 10.0,
        };
        let reference = FeneRef::load(file);
        let mut spec = SceneSpec::shear(wi, spring, 2, nf, Scheme::SemiImplicit);
        spec.t_end = t_end;
        spec.dt = dt;
        spec.output_interval = out_dt;
        spec.seed = 3000 + wi as u64;
        let bd = run_bd(&spec);
        let every = (out_dt / dt).round() as usize;
        let co = Coupled {
            integ: ChainIntegrator::new(spring, 2, Scheme::SemiImplicit),
            kappa: shear(wi),
            dt0: dt,
            levels: 2,
            steps0: (t_end / dt).round() as usize,
            record_every: every,
            fields: nc,
            seed: 3100 + wi as u64,
            antithetic: true,
        }
        .run();
        assert_eq!(co.times.len(), bd.t.len());
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 10];
        let mut max_z = 0.0f64;
        let mut max_bias_ratio = 0.0f64;
        let (ceil_t, ceil_n) = fene_bias_ceiling(wi);
        // fixed-threshold test of the measured bias: max_t (|2D| − 4 SE_2D) ≤ ceiling
        let (mut grown_t, mut grown_n) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for (r, &t) in bd.t.iter().enumerate() {
            let (rt, rn) = reference.at(t);
            // First-order scheme: e(Δt) = 2 D + O(Δt²) with D = E[X_Δt − X_Δt/2]. The bias
            // allowance is the committed ceiling (never the run's own D); D is measured only to
            // check that the bias has not grown past it.
            let dtx = co.diff(r, 0, 4);
            let dn = co.diff(r, 0, 5);
            grown_t = grown_t.max(2.0 * dtx.mean.abs() - 8.0 * dtx.se);
            grown_n = grown_n.max(2.0 * dn.mean.abs() - 8.0 * dn.se);
            let bt = ceil_t;
            let bn = ceil_n;
            let lab = format!("Wi={wi} t={t:.2}");
            out.checks.push(Check::abs(
                format!("{lab}: tau_xy"),
                bd.txy[r],
                rt,
                4.0 * bd.txy_se[r] + bt,
            ));
            out.checks.push(Check::abs(
                format!("{lab}: N1"),
                bd.n1[r],
                rn,
                4.0 * bd.n1_se[r] + bn,
            ));
            if r > 0 {
                max_z = max_z
                    .max(((bd.txy[r] - rt) / bd.txy_se[r]).abs())
                    .max(((bd.n1[r] - rn) / bd.n1_se[r]).abs());
                max_bias_ratio = max_bias_ratio
                    .max(bt / (4.0 * bd.txy_se[r]))
                    .max(bn / (4.0 * bd.n1_se[r]));
            }
            for (c, v) in [
                t,
                bd.txy[r],
                bd.txy_se[r],
                rt,
                2.0 * dtx.mean,
                bt,
                bd.n1[r],
                bd.n1_se[r],
                rn,
                bn,
            ]
            .into_iter()
            .enumerate()
            {
                cols[c].push(v);
            }
        }
        out.checks.push(Check::at_most(
            format!("Wi={wi}: max_t (|2D| - 4 SE) of the tau_xy dt bias within its committed ceiling [nkT]"),
            grown_t,
            ceil_t,
            0.0,
        ));
        out.checks.push(Check::at_most(
            format!(
                "Wi={wi}: max_t (|2D| - 4 SE) of the N1 dt bias within its committed ceiling [nkT]"
            ),
            grown_n,
            ceil_n,
            0.0,
        ));
        if wi > 1.0 {
            // The overshoot must be resolved: the BD peak of τ_xy matches the reference peak.
            let (ip, &peak) = bd
                .txy
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .expect("rows");
            out.checks.push(Check::abs(
                "Wi=10: peak tau_xy",
                peak,
                6.8467,
                4.0 * bd.txy_se[ip] + cols[5][ip],
            ));
            out.checks.push(Check::abs(
                "Wi=10: time of peak tau_xy [lambda_H]",
                bd.t[ip],
                0.60,
                0.081,
            ));
            heads.push(format!(
                "Wi=10 peak tau_xy {peak:.3} at t = {:.2} (reference 6.847 at 0.60)",
                bd.t[ip]
            ));
        }
        heads.push(format!(
            "Wi={wi}: max |z| {max_z:.2}, max bias bound/(4 SE) {max_bias_ratio:.2}"
        ));
        out.tables.push(table(
            format!("fene_b50_startup_wi{wi}"),
            vec![
                ("t [lambda_H]", cols[0].clone()),
                ("tau_xy_bd [nkT]", cols[1].clone()),
                ("tau_xy_se [nkT]", cols[2].clone()),
                ("tau_xy_ref [nkT]", cols[3].clone()),
                ("tau_xy_dt_bias_richardson [nkT]", cols[4].clone()),
                ("tau_xy_dt_bias_bound [nkT]", cols[5].clone()),
                ("n1_bd [nkT]", cols[6].clone()),
                ("n1_se [nkT]", cols[7].clone()),
                ("n1_ref [nkT]", cols[8].clone()),
                ("n1_dt_bias_bound [nkT]", cols[9].clone()),
            ],
        ));
        // Reference line at its own (finer) resolution.
        let ti = reference.0.header.iter().position(|h| h == "t").expect("t");
        let rows: Vec<&Vec<f64>> = reference
            .0
            .rows
            .iter()
            .filter(|r| r[ti].is_finite() && r[ti] <= t_end + 1e-9)
            .collect();
        let rt: Vec<f64> = rows.iter().map(|r| r[ti]).collect();
        let rtx: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        let rn1: Vec<f64> = rows.iter().map(|r| r[2]).collect();
        for (q, ys, se, rv, unit) in [
            ("tau_xy", &cols[1], &cols[2], rtx, "tau_xy [nkT]"),
            ("n1", &cols[6], &cols[7], rn1, "N1 [nkT]"),
        ] {
            out.figures.push(figure(
                format!("fene_b50_startup_{q}_wi{wi}"),
                format!("FENE dumbbell b = 50, start-up shear Wi = {wi}: {q} (semi-implicit dt = {dt}, N_f = {nf})"),
                "t [lambda_H]",
                unit,
                false,
                vec![
                    points("BCF (±2 SE)", cols[0].clone(), ys.clone(), se.clone()),
                    line("Fokker-Planck reference", rt.clone(), rv),
                ],
            ));
        }
    }
    out.headline = heads.join("; ");
    out
}
