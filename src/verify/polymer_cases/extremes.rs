//! Extreme parameters: strong flow with nearly inextensible springs, long chains, the
//! Hookean and linear limits, and the admissible range of Δt.

use super::common::*;
use crate::analytic::rouse;
use crate::polymer::{
    observables, ChainIntegrator, ConfigFields, NoiseTable, PolymerError, Scheme, Spring, ZERO3,
};
use crate::run::homogeneous::HomogeneousState;
use crate::run::RunError;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Largest |Q|/√b over all fields and springs of point 0.
fn max_ratio(fields: &ConfigFields, b: f64) -> f64 {
    let (qx, qy, qz) = fields.point(0);
    (0..qx.len())
        .map(|i| (qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i]).sqrt())
        .fold(0.0, f64::max)
        / b.sqrt()
}

/// Largest relative residual, over fields, springs and components, of the semi-implicit
/// fixed point (METHOD.md §3.1, θ = 1, a = Δt/4, κ in λ_H units, constant over the step):
/// r = Q¹ − Q⁰ − ½Δt κ(Q⁰ + Q¹) + a(2F¹ᵢ − F¹ᵢ₋₁ − F¹ᵢ₊₁) − ΔBᵢ, F = f(Q)Q, divided by the
/// largest of the terms' magnitudes. Uses only the public fields and noise table.
fn fixed_point_residual(
    spring: &Spring,
    ns: usize,
    k: &crate::polymer::Mat3,
    dt: f64,
    q0: (&[f64], &[f64], &[f64]),
    q1: &ConfigFields,
    noise: &NoiseTable,
) -> f64 {
    let a = dt / 4.0;
    let force = |x: &[f64], y: &[f64], z: &[f64], i: usize| {
        let f = spring.factor(x[i] * x[i] + y[i] * y[i] + z[i] * z[i]);
        [f * x[i], f * y[i], f * z[i]]
    };
    let mut worst = 0.0f64;
    for fld in 0..q1.fields {
        let r = fld * ns..(fld + 1) * ns;
        let (x0, y0, z0) = (&q0.0[r.clone()], &q0.1[r.clone()], &q0.2[r.clone()]);
        let (x1, y1, z1) = (&q1.qx[r.clone()], &q1.qy[r.clone()], &q1.qz[r]);
        let db = noise.field(fld);
        for i in 0..ns {
            let v0 = [x0[i], y0[i], z0[i]];
            let v1 = [x1[i], y1[i], z1[i]];
            let fi = force(x1, y1, z1, i);
            let fm = if i > 0 {
                force(x1, y1, z1, i - 1)
            } else {
                [0.0; 3]
            };
            let fp = if i + 1 < ns {
                force(x1, y1, z1, i + 1)
            } else {
                [0.0; 3]
            };
            for c in 0..3 {
                let kq: f64 = (0..3).map(|j| k[c][j] * (v0[j] + v1[j])).sum();
                let af = 2.0 * fi[c] - fm[c] - fp[c];
                let terms = [v1[c], v0[c], 0.5 * dt * kq, a * af, db[3 * i + c]];
                let res = terms[0] - terms[1] - terms[2] + terms[3] - terms[4];
                let scale = terms.iter().fold(0.0f64, |m, t| m.max(t.abs()));
                worst = worst.max(res.abs() / scale.max(1e-300));
            }
        }
    }
    worst
}

/// FENE b = 2, Wi = 1000, Δt = 0.1: the semi-implicit scheme keeps |Q| < √b at every step
/// with finite stress; explicit Euler either stays valid or stops with the over-extension
/// diagnosis, never a NaN in the output.
/// Ceiling of the residual's round-off floor in `strong_flow`, in units of the tolerance.
const FLOOR_CEILING: f64 = 5.0;

pub fn strong_flow(tier: Tier) -> CaseOutcome {
    let (nf, steps) = match tier {
        Tier::Quick => (1_000, 300),
        Tier::Full => (10_000, 1000),
    };
    let b = 2.0;
    let spring = Spring::Fene { b };
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    for beads in [2usize, 4] {
        let mut spec = SceneSpec::shear(1000.0, spring, beads, nf, Scheme::SemiImplicit);
        spec.dt = 0.1;
        spec.t_end = steps as f64 * 0.1;
        spec.output_interval = 0.1;
        spec.seed = 6000 + beads as u64;
        let sc = spec.scene();
        let integ = sc.polymer.integrator();
        let mut st = HomogeneousState::new(&sc);
        let mut worst = 0.0f64;
        let mut all_finite = true;
        let mut err = None;
        let mut ts = Vec::new();
        let mut ratios = Vec::new();
        let mut txy = Vec::new();
        let mut worst_res = 0.0f64;
        let mut worst_floor = 0.0f64;
        let ns = beads - 1;
        while st.step < sc.steps {
            let before = st.fields.clone();
            let step = st.step;
            if let Err(e) = st.advance(&sc, &integ) {
                err = Some(e.to_string());
                break;
            }
            // the fixed-point residual of every field's step, on the same fields and noise
            let k = crate::run::homogeneous::kappa_on_step(&sc, step as f64 * sc.dt);
            let ctx = integ
                .context(&k, &k, sc.dt, step, 0)
                .expect("context of a step that ran");
            for f in 0..nf {
                let r = f * ns..(f + 1) * ns;
                let res = integ.fixed_point_residual(
                    &ctx,
                    [
                        &before.qx[r.clone()],
                        &before.qy[r.clone()],
                        &before.qz[r.clone()],
                    ],
                    [
                        &st.fields.qx[r.clone()],
                        &st.fields.qy[r.clone()],
                        &st.fields.qz[r.clone()],
                    ],
                    st.noise.field(f),
                );
                let floor = integ.fixed_point_residual_floor(
                    &ctx,
                    [
                        &before.qx[r.clone()],
                        &before.qy[r.clone()],
                        &before.qz[r.clone()],
                    ],
                    [
                        &st.fields.qx[r.clone()],
                        &st.fields.qy[r.clone()],
                        &st.fields.qz[r.clone()],
                    ],
                );
                worst_res = worst_res.max(res / (integ.tol + floor));
                worst_floor = worst_floor.max(floor / integ.tol);
            }
            let r = max_ratio(&st.fields, b);
            worst = worst.max(r);
            let s = stress_of(&spring, &st.fields);
            all_finite &= s.tau.iter().chain(s.tau_se.iter()).all(|v| v.is_finite());
            ts.push(st.step as f64 * sc.dt);
            ratios.push(r);
            txy.push(s.tau[3]);
        }
        let lab = format!("semi-implicit M={beads}");
        // Dumbbells and 4-bead chains must both complete: for chains the sweep hands the
        // stiff springs (aθf ~ 25–75, residual at its round-off floor) to the force-unknown
        // Newton, and the chains where Newton stalls (a spring flipped by the shear, roots
        // not unique, folds on the path) to pseudo-arclength continuation in the flow
        // (polymer/integrator/continuation.rs). Mutation (2026-12-15): without the
        // continuation the quick tier stops at step 0 (field 591: Newton from the sweep's
        // iterate and from Qⁿ both stall).
        out.checks.push(ran_ok(
            &format!("{lab}: {steps} steps"),
            &err.clone().map_or(Ok(()), Err),
        ));
        if let Some(e) = &err {
            heads.push(format!("{lab}: STOPPED after {} steps: {e}", st.step));
        }
        // |Q| < √b at every step (by construction of every solve; checked, not assumed)
        out.checks.push(Check::at_most(
            format!("{lab}: max over steps, fields and springs of |Q|/sqrt(b) (must stay < 1)"),
            worst,
            1.0 - 1e-12,
            0.0,
        ));
        // Every step: the bound is the corrector's own tolerance (1e-10, scaled by
        // max(1, ‖Qⁿ‖)) plus the round-off floor of evaluating the residual of an f64 state
        // (8εaθ(Σᵢ(fᵢ²|Qᵢ|)²)^½, up to ~4e-10 at f ~ 3e3 here, above the tolerance itself;
        // `ChainIntegrator::fixed_point_residual_floor`), which the sweep's stopping test
        // (residual < tol) and the Newton's (residual in the force unknowns < tol/2, no pole
        // round-off) both guarantee. Reported as residual / (tol + floor).
        out.checks.push(Check::at_most(
            format!("{lab}: max over steps and fields of residual / (tol + round-off floor)"),
            worst_res,
            1.0,
            0.0,
        ));
        // The floor is a round-off bound computed from the state, so it is capped by a
        // committed ceiling: 5 × tol, 1.35× the largest measured (3.69 × tol, full tier,
        // 2026-12-15); a solve drifting closer to the bound cannot widen its own allowance.
        out.checks.push(Check::at_most(
            format!("{lab}: max round-off floor / tol (committed ceiling)"),
            worst_floor,
            0.0,
            FLOOR_CEILING,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: stress finite at every step (1 = yes)"),
            if all_finite { 1.0 } else { 0.0 },
            1.0,
            0.0,
        ));
        heads.push(format!(
            "{lab}: max |Q|/sqrt(b) = 1 - {:.2e}, max residual/(tol + floor) {worst_res:.3}, max floor/tol {worst_floor:.2}, mean sweeps (and Newton iterations, linear solves) {:.2}",
            1.0 - worst,
            st.sweeps.mean()
        ));
        out.tables.push(table(
            format!("fene_b2_wi1000_semi_implicit_m{beads}"),
            vec![
                ("t [lambda_H]", ts.clone()),
                ("max_ratio |Q|/sqrt(b)", ratios.clone()),
                ("tau_xy [nkT]", txy.clone()),
            ],
        ));
        out.figures.push(figure(
            format!("fene_b2_wi1000_max_extension_m{beads}"),
            format!(
                "FENE b = 2, Wi = 1000, dt = 0.1, semi-implicit, M = {beads}: 1 - max |Q|/sqrt(b)"
            ),
            "t [lambda_H]",
            "1 - max |Q|/sqrt(b)",
            false,
            vec![line(
                "1 - max over fields and springs",
                ts,
                ratios.iter().map(|r| 1.0 - r).collect(),
            )],
        ));

        // Explicit Euler through the real driver.
        let mut es = spec.clone();
        es.scheme = Scheme::Euler;
        let (res, hist) = run_scene(&es);
        let full = res
            .as_ref()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        let any_nan = hist.rows.iter().flatten().any(|v| !v.is_finite());
        out.checks.push(Check::abs(
            format!("Euler M={beads}: no NaN/inf in history.csv (1 = none)"),
            if any_nan { 0.0 } else { 1.0 },
            1.0,
            0.0,
        ));
        match res {
            Ok(_) => {
                heads.push(format!("Euler M={beads}: stayed valid"));
            }
            Err(RunError::Polymer {
                source:
                    PolymerError::OverExtended {
                        step,
                        field,
                        spring,
                        ratio,
                        ..
                    },
                ..
            }) => {
                let text = PolymerError::OverExtended {
                    step,
                    point: 0,
                    field,
                    spring,
                    ratio,
                }
                .to_string();
                let ok = [
                    format!("step {step}"),
                    format!("field {field}"),
                    format!("spring {spring}"),
                    format!("|Q|/sqrt(b) = {ratio:.6}"),
                ]
                .iter()
                .all(|s| text.contains(s.as_str()) && full.contains(s.as_str()));
                out.checks.push(Check::abs(
                    format!("Euler M={beads}: OverExtended message names step, field, spring and |Q|/sqrt(b) (1 = yes)"),
                    if ok { 1.0 } else { 0.0 },
                    1.0,
                    0.0,
                ));
                out.checks.push(Check::at_least(
                    format!("Euler M={beads}: reported |Q|/sqrt(b) >= 1"),
                    ratio,
                    1.0,
                    0.0,
                ));
                out.checks.push(Check::abs(
                    format!("Euler M={beads}: rows written before the stop = step + 1 (initial row + one per step)"),
                    hist.rows.len() as f64,
                    step as f64 + 1.0,
                    0.0,
                ));
                heads.push(format!("Euler M={beads}: stopped: {full}"));
            }
            Err(e) => {
                out.checks.push(Check::abs(
                    format!("Euler M={beads}: failed only by over-extension (1 = yes): {e}"),
                    0.0,
                    1.0,
                    0.0,
                ));
            }
        }
    }
    out.headline = heads.join("; ");
    out
}

/// Hookean chains with M = 20 and 30 in start-up shear against the exact Rouse solution.
pub fn long_chains(tier: Tier) -> CaseOutcome {
    let (nf, t_end) = match tier {
        Tier::Quick => (2_000, 3.0),
        Tier::Full => (10_000, 20.0),
    };
    let (wi, dt, out_dt) = (1.0, 0.01, 0.25);
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    for beads in [20usize, 30] {
        let mut spec = SceneSpec::shear(wi, Spring::Hookean, beads, nf, Scheme::SemiImplicit);
        spec.t_end = t_end;
        spec.dt = dt;
        spec.output_interval = out_dt;
        spec.seed = 7000 + beads as u64;
        let (res, h) = run_scene(&spec);
        out.checks.push(ran_ok(&format!("M={beads}"), &res));
        let steps = (t_end / dt).round() as usize;
        let every = (out_dt / dt).round() as usize;
        let disc =
            hookean_discrete_moments(beads, Scheme::SemiImplicit, &shear(wi), dt, steps, every);
        let (t, txy, txy_se, n1, n1_se) = (
            h.col("t"),
            h.col("tau_xy"),
            h.col("tau_xy_se"),
            h.col("n1"),
            h.col("n1_se"),
        );
        let mut max_z = 0.0f64;
        let mut ex_t = Vec::new();
        let mut ex_n = Vec::new();
        for r in 0..t.len() {
            let (et, en) = rouse::startup_shear(beads, wi, t[r]);
            let d = &disc[r];
            let (bt, bn) = ((d[(0, 1)] - et).abs(), (d[(0, 0)] - d[(1, 1)] - en).abs());
            out.checks.push(Check::abs(
                format!("M={beads} t={:.2}: tau_xy", t[r]),
                txy[r],
                et,
                4.0 * txy_se[r] + bt,
            ));
            out.checks.push(Check::abs(
                format!("M={beads} t={:.2}: N1", t[r]),
                n1[r],
                en,
                4.0 * n1_se[r] + bn,
            ));
            if r > 0 {
                max_z = max_z
                    .max(((txy[r] - et) / txy_se[r]).abs())
                    .max(((n1[r] - en) / n1_se[r]).abs());
            }
            ex_t.push(et);
            ex_n.push(en);
        }
        heads.push(format!(
            "M={beads}: max |z| {max_z:.2} (mean sweeps {:.2})",
            h.col("mean_sweeps").last().copied().unwrap_or(f64::NAN)
        ));
        out.figures.push(figure(
            format!("long_chain_m{beads}_tau_xy"),
            format!("Hookean chain M = {beads}, start-up shear Wi = 1: tau_xy (N_f = {nf}, semi-implicit dt = {dt})"),
            "t [lambda_H]",
            "tau_xy [nkT]",
            false,
            vec![points("BCF (±2 SE)", t.clone(), txy.clone(), txy_se.clone()), line("Rouse exact", t.clone(), ex_t.clone())],
        ));
        out.tables.push(table(
            format!("long_chain_m{beads}"),
            vec![
                ("t [lambda_H]", t),
                ("tau_xy_bd [nkT]", txy),
                ("tau_xy_se [nkT]", txy_se),
                ("tau_xy_exact [nkT]", ex_t),
                ("n1_bd [nkT]", n1),
                ("n1_se [nkT]", n1_se),
                ("n1_exact [nkT]", ex_n),
            ],
        ));
    }
    out.headline = heads.join("; ");
    out
}

/// Per-chain τ_xy = Σᵢ f QxQy of point 0.
fn chain_txy(spring: &Spring, f: &ConfigFields) -> Vec<f64> {
    let (qx, qy, qz) = f.point(0);
    let ns = f.springs;
    (0..f.fields)
        .map(|k| {
            (k * ns..(k + 1) * ns)
                .map(|i| {
                    let q2 = qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i];
                    spring.factor(q2) * qx[i] * qy[i]
                })
                .sum()
        })
        .collect()
}

/// Hookean limit (b = 1000) and linear limit (Wi = 0.01).
pub fn limits(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    // (a) b = 1000 against the exact Hookean solution.
    let nf = match tier {
        Tier::Quick => 5_000,
        Tier::Full => 40_000,
    };
    let b = 1000.0;
    for beads in [2usize, 4] {
        let (wi, dt, out_dt, t_end) = (1.0, 0.01, 0.25, 4.0);
        let mut spec = SceneSpec::shear(wi, Spring::Fene { b }, beads, nf, Scheme::SemiImplicit);
        spec.t_end = t_end;
        spec.dt = dt;
        spec.output_interval = out_dt;
        spec.seed = 8000 + beads as u64;
        let (res, h) = run_scene(&spec);
        out.checks.push(ran_ok(&format!("b=1000 M={beads}"), &res));
        let steps = (t_end / dt).round() as usize;
        let every = (out_dt / dt).round() as usize;
        let disc =
            hookean_discrete_moments(beads, Scheme::SemiImplicit, &shear(wi), dt, steps, every);
        let (t, txy, txy_se, n1, n1_se) = (
            h.col("t"),
            h.col("tau_xy"),
            h.col("tau_xy_se"),
            h.col("n1"),
            h.col("n1_se"),
        );
        let mut max_z = 0.0f64;
        for r in 1..t.len() {
            let (et, en) = rouse::startup_shear(beads, wi, t[r]);
            let d = &disc[r];
            // Allowance for finite extensibility: the FENE zero-shear factor b/(b+5) and the
            // O(Wi²/b) shear thinning differ from the Hookean values by < 10/b = 1 %.
            let fene_allow = 10.0 / b;
            let (bt, bn) = (
                (d[(0, 1)] - et).abs() + fene_allow * et.abs(),
                (d[(0, 0)] - d[(1, 1)] - en).abs() + fene_allow * en.abs(),
            );
            out.checks.push(Check::abs(
                format!("b=1000 M={beads} t={:.2}: tau_xy vs Hookean", t[r]),
                txy[r],
                et,
                4.0 * txy_se[r] + bt,
            ));
            out.checks.push(Check::abs(
                format!("b=1000 M={beads} t={:.2}: N1 vs Hookean", t[r]),
                n1[r],
                en,
                4.0 * n1_se[r] + bn,
            ));
            max_z = max_z
                .max(((txy[r] - et) / txy_se[r]).abs())
                .max(((n1[r] - en) / n1_se[r]).abs());
        }
        heads.push(format!("b=1000 M={beads}: max |z| vs Hookean {max_z:.2}"));
    }
    // (b) Wi = 0.01: τ_xy/Wi against the linear-viscoelastic limit, with the equilibrium
    // control variate (a κ = 0 twin with the same noise, whose τ_xy has mean exactly 0).
    let (nf2, t_end) = match tier {
        Tier::Quick => (2_000, 8.0),
        Tier::Full => (10_000, 12.0),
    };
    let wi = 0.01;
    let dt = 0.02;
    for (spring, beads) in [(Spring::Hookean, 4usize), (Spring::Fene { b: 10.0 }, 2)] {
        let integ = ChainIntegrator::new(spring, beads, Scheme::Trapezoidal);
        let mut flow =
            ConfigFields::equilibrium(1, nf2, &integ.chain, &spring, 9000 + beads as u64);
        let mut twin = flow.clone();
        let mut noise = NoiseTable::new(nf2, &integ.chain);
        let k = shear(wi);
        let cf = integ.context(&k, &k, dt, 0, 0).expect("context");
        let c0 = integ.context(&ZERO3, &ZERO3, dt, 0, 0).expect("context");
        let steps = (t_end / dt).round() as u64;
        let every = (0.5 / dt).round() as u64;
        let mut ts = Vec::new();
        let mut eta = Vec::new();
        let mut eta_se = Vec::new();
        let mut eta_ref = Vec::new();
        let lab = format!("Wi=0.01 {} M={beads}", spring_label(&spring));
        let disc = if spring.is_hookean() {
            hookean_discrete_moments(
                beads,
                Scheme::Trapezoidal,
                &k,
                dt,
                steps as usize,
                every as usize,
            )
        } else {
            Vec::new()
        };
        let mut failed = None;
        for n in 0..steps {
            noise.fill(9100 + beads as u64, n, dt, &integ.chain);
            if let Err(e) = integ.advance(&mut flow, std::slice::from_ref(&cf), &noise, n) {
                failed = Some(e.to_string());
                break;
            }
            integ
                .advance(&mut twin, std::slice::from_ref(&c0), &noise, n)
                .expect("twin");
            if (n + 1) % every == 0 {
                let t = (n + 1) as f64 * dt;
                let a = chain_txy(&spring, &flow);
                let z = chain_txy(&spring, &twin);
                let d: Vec<f64> = a.iter().zip(&z).map(|(x, y)| (x - y) / wi).collect();
                let m = MeanSe::from_samples(&d);
                let reference = match spring {
                    Spring::Hookean => rouse::startup_shear(beads, 1.0, t).0,
                    Spring::Fene { b } => b / (b + 5.0),
                };
                ts.push(t);
                eta.push(m.mean);
                eta_se.push(m.se);
                eta_ref.push(reference);
                // Hookean: exact at any Wi (the Rouse chain is linear), plus the trapezoidal
                // scheme's exact O(Δt²) bias from the Rouse-mode recursion. FENE: the steady
                // zero-shear value b/(b+5) (METHOD.md §1.3), checked for t ≥ 6 λ_H where the
                // transient has decayed below 1e-3; O(Wi²) nonlinearity 1e-4; 1 % allowance.
                let allow = match spring {
                    Spring::Hookean => {
                        (disc[((n + 1) / every) as usize][(0, 1)] / wi - reference).abs()
                    }
                    Spring::Fene { .. } => 0.01 * reference,
                };
                if spring.is_hookean() || t >= 6.0 - 1e-9 {
                    out.checks.push(Check::abs(
                        format!("{lab} t={t:.1}: tau_xy/Wi"),
                        m.mean,
                        reference,
                        4.0 * m.se + allow,
                    ));
                }
            }
        }
        out.checks.push(ran_ok(&lab, &failed.map_or(Ok(()), Err)));
        if let (Some(e), Some(s)) = (eta.last(), eta_se.last()) {
            heads.push(format!(
                "{lab}: tau_xy/Wi at t = {t_end} = {e:.4} ± {s:.4} (limit {:.4})",
                eta_ref.last().copied().unwrap_or(f64::NAN)
            ));
        }
        let key = format!(
            "wi0.01_{}_m{beads}",
            spring_label(&spring).replace([' ', '='], "").to_lowercase()
        );
        out.figures.push(figure(
            format!("linear_limit_{key}"),
            format!("{lab}: tau_xy/Wi (control variate: kappa = 0 twin with the same noise; N_f = {nf2})"),
            "t [lambda_H]",
            "tau_xy/Wi [nkT lambda_H]",
            false,
            vec![points("BCF (±2 SE)", ts.clone(), eta.clone(), eta_se.clone()), line("linear-viscoelastic limit", ts.clone(), eta_ref.clone())],
        ));
        out.tables.push(table(
            format!("linear_limit_{key}"),
            vec![
                ("t [lambda_H]", ts),
                ("tau_xy_over_wi_bd [nkT lambda_H]", eta),
                ("se", eta_se),
                ("limit [nkT lambda_H]", eta_ref),
            ],
        ));
    }
    out.headline = heads.join("; ");
    out
}

/// Δt from 1e-5 to 0.5 λ_H runs without error with the semi-implicit scheme.
/// Ceiling of the per-component relative fixed-point residual over the Δt range (this file's
/// independent `fixed_point_residual`: each component's residual over the largest of its
/// terms). The corrector's own contract is the chain residual ≤ 1e-10·max(1, ‖Qⁿ‖) (checked
/// separately and exactly); on a component much smaller than ‖Q‖ that is a larger relative
/// number. Measured 2026-12-15 (quick tier) with the sweep stopping on its residual: max
/// 8.8e-8 (FENE b = 10 M = 4 at Δt = 1e-4); with the extra confirming sweep of the earlier
/// rule it was 4.1e-10. Ceiling ≈ 10× the largest; a clamped or wrong root leaves ≥ 1e-3.
const DT_RANGE_RESIDUAL_TOL: f64 = 1e-6;

pub fn dt_range(tier: Tier) -> CaseOutcome {
    let nf = match tier {
        Tier::Quick => 500,
        Tier::Full => 5_000,
    };
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let dts = [1e-5, 1e-4, 1e-3, 1e-2, 0.1, 0.5];
    for (spring, beads, wi) in [
        (Spring::Hookean, 4usize, 1.0),
        (Spring::Fene { b: 10.0 }, 4, 1.0),
        (Spring::Fene { b: 50.0 }, 2, 10.0),
    ] {
        let mut sweeps = Vec::new();
        let mut worst_res = 0.0f64;
        let mut max_ratio_all = 0.0f64;
        for &dt in &dts {
            let steps = 50u64;
            let mut spec = SceneSpec::shear(wi, spring, beads, nf, Scheme::SemiImplicit);
            spec.dt = dt;
            spec.t_end = steps as f64 * dt;
            spec.output_interval = spec.t_end;
            spec.seed = 9500;
            let sc = spec.scene();
            let integ = sc.polymer.integrator();
            let mut st = HomogeneousState::new(&sc);
            let mut err = None;
            let mut worst = 0.0f64;
            let kappa = sc.flow.kappa(sc.rate);
            let mut res_dt = 0.0f64;
            let mut contract = 0.0f64;
            while st.step < sc.steps {
                let q0 = (
                    st.fields.qx.clone(),
                    st.fields.qy.clone(),
                    st.fields.qz.clone(),
                );
                let step = st.step;
                if let Err(e) = st.advance(&sc, &integ) {
                    err = Some(e.to_string());
                    break;
                }
                // The corrector's contract, on its own scale: chain residual ≤ tol + floor.
                if beads > 2 || spring.max_extension().is_some() {
                    let k = crate::run::homogeneous::kappa_on_step(&sc, step as f64 * sc.dt);
                    let ctx = integ
                        .context(&k, &k, sc.dt, step, 0)
                        .expect("context of a step that ran");
                    let ns = beads - 1;
                    for f in 0..nf {
                        let r = f * ns..(f + 1) * ns;
                        let before = [&q0.0[r.clone()], &q0.1[r.clone()], &q0.2[r.clone()]];
                        let after = [
                            &st.fields.qx[r.clone()],
                            &st.fields.qy[r.clone()],
                            &st.fields.qz[r.clone()],
                        ];
                        let res =
                            integ.fixed_point_residual(&ctx, before, after, st.noise.field(f));
                        let floor = integ.fixed_point_residual_floor(&ctx, before, after);
                        contract = contract.max(res / (integ.tol + floor));
                    }
                }
                if let Spring::Fene { b } = spring {
                    worst = worst.max(max_ratio(&st.fields, b));
                }
                res_dt = res_dt.max(fixed_point_residual(
                    &spring,
                    beads - 1,
                    &kappa,
                    sc.dt,
                    (&q0.0, &q0.1, &q0.2),
                    &st.fields,
                    &st.noise,
                ));
            }
            let lab = format!("{} M={beads} Wi={wi} dt={dt:e}", spring_label(&spring));
            out.checks.push(ran_ok(
                &format!("{lab}: {steps} steps"),
                &err.map_or(Ok(()), Err),
            ));
            let (qx, qy, qz) = st.fields.point(0);
            let s = observables::stress(&spring, st.fields.springs, qx, qy, qz);
            let fin = s.tau.iter().chain(&s.tau_se).all(|v| v.is_finite());
            out.checks.push(Check::abs(
                format!("{lab}: finite stress (1 = yes)"),
                if fin { 1.0 } else { 0.0 },
                1.0,
                0.0,
            ));
            // Two-sided in place of the by-construction |Q| < √b: every accepted step solves
            // its fixed-point equation.
            out.checks.push(Check::abs(
                format!("{lab}: max relative fixed-point residual"),
                res_dt,
                0.0,
                DT_RANGE_RESIDUAL_TOL,
            ));
            out.checks.push(Check::at_most(
                format!(
                    "{lab}: max over steps and fields of chain residual / (tol + round-off floor)"
                ),
                contract,
                1.0,
                0.0,
            ));
            worst_res = worst_res.max(res_dt);
            if spring.max_extension().is_some() {
                max_ratio_all = max_ratio_all.max(worst);
            }
            sweeps.push(st.sweeps.mean());
        }
        heads.push(format!(
            "{} M={beads} Wi={wi}: max residual {worst_res:.1e}, max |Q|/sqrt(b) {max_ratio_all:.4}, mean sweeps {}",
            spring_label(&spring),
            sweeps
                .iter()
                .map(|s| format!("{s:.1}"))
                .collect::<Vec<_>>()
                .join("/")
        ));
        out.tables.push(table(
            format!(
                "dt_range_{}_m{beads}",
                spring_label(&spring).replace([' ', '='], "").to_lowercase()
            ),
            vec![("dt [lambda_H]", dts.to_vec()), ("mean_sweeps", sweeps)],
        ));
    }
    out.headline = format!("dt = 1e-5 .. 0.5: {}", heads.join("; "));
    out
}
