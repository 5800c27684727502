//! Weak convergence in Δt with coupled noise, and the equilibrium Δt bias of a FENE chain.

use super::common::*;
use crate::polymer::{ChainIntegrator, Scheme, Spring};
use crate::run::homogeneous::HomogeneousState;
use crate::stats::{loglog_fit, weighted_linear_fit, MeanSe};
use crate::verify::{CaseOutcome, Check, Tier};

/// Start-up shear rate and fixed time of the order study (λ_H units).
const WI: f64 = 1.0;
const T_FIX: f64 = 1.0;
/// Allowed deviation of a fitted order from theory.
const ORDER_TOL: f64 = 0.3;

fn scheme_label(s: Scheme) -> &'static str {
    match s {
        Scheme::Euler => "Euler-Maruyama",
        Scheme::SemiImplicit => "Somasi semi-implicit",
        Scheme::Trapezoidal => "trapezoidal",
    }
}

/// One component's error data over the fitted step sizes.
struct Series1 {
    name: &'static str,
    dts: Vec<f64>,
    err: Vec<f64>,
    se: Vec<f64>,
    /// Exact discrete-scheme error (Hookean only).
    exact: Option<Vec<f64>>,
}

/// Richardson coefficients of the exact discrete error e(h) = c₁h + c₂h² (+…) of the Hookean
/// recursion, from h and 2h: c₁ = (4e(h) − e(2h))/(2h), c₂ = (e(2h) − 2e(h))/(2h²).
fn recursion_constants(scheme: Scheme, t: f64, comp: (usize, usize), h: f64) -> (f64, f64) {
    let e = |dt: f64| {
        let n = (t / dt).round() as usize;
        let d = hookean_discrete_moments(2, scheme, &shear(WI), dt, n, n);
        let x = hookean_exact_moment(2, &shear(WI), t);
        d[1][comp] - x[comp]
    };
    let (e1, e2) = (e(h), e(2.0 * h));
    ((4.0 * e1 - e2) / (2.0 * h), (e2 - 2.0 * e1) / (2.0 * h * h))
}

/// Committed ceilings C of the FENE b = 10 Richardson differences |D(Δt)| = |E[X_Δt − X_Δt/2]|
/// ≤ C Δt^p (p the theory order) at t = 1, Wi = 1, per scheme, M and component (QxQx, QyQy,
/// QxQy, τ_xy, N1). Measured once (2026-12-15, full tier: 4e4–2e5 fields, six levels):
/// C_meas = max over Δt of (|D| + 2 SE)/Δt^p; committed 1.5 × C_meas.
fn fene_error_ceiling(scheme: Scheme, beads: usize, comp: usize) -> f64 {
    const EM: [[f64; 5]; 2] = [
        [0.15, 0.081, 0.074, 0.086, 0.26],
        [0.60, 0.41, 0.26, 1.6, 2.1],
    ];
    const SI: [[f64; 5]; 2] = [
        [0.137, 0.080, 0.042, 0.24, 0.23],
        [0.55, 0.37, 0.145, 1.08, 0.98],
    ];
    const TR: [[f64; 5]; 2] = [
        [0.065, 0.045, 0.049, 0.22, 0.16],
        [0.17, 0.12, 0.134, 0.46, 0.54],
    ];
    let m = usize::from(beads != 2);
    match scheme {
        Scheme::Euler => EM[m][comp],
        Scheme::SemiImplicit => SI[m][comp],
        Scheme::Trapezoidal => TR[m][comp],
    }
}

/// Weak order of EM, Somasi SI and trapezoidal schemes, Hookean and FENE b = 10, M = 2 and 5.
#[allow(clippy::approx_constant, clippy::needless_range_loop)]
pub fn weak_order(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    // Cross-check of the exact discrete recursion against METHOD.md §7.7 (EM, M = 2, Wi = 1).
    for (t, comp, name, c1, c2) in [
        (1.0, (0, 0), "C_xx", 0.382, Some(0.206)),
        (1.0, (1, 1), "C_yy", 0.158, Some(0.063)),
        (1.0, (0, 1), "C_xy", 0.0, Some(-0.0668)),
        (5.0, (0, 0), "C_xx", 0.770, Some(0.318)),
    ] {
        let (m1, m2) = recursion_constants(Scheme::Euler, t, comp, 1e-3);
        out.checks.push(Check::abs(
            format!("§7.7 EM M=2 T={t} {name}: c_1 of exact recursion"),
            m1,
            c1,
            1e-3,
        ));
        if let Some(c2) = c2 {
            out.checks.push(Check::abs(
                format!("§7.7 EM M=2 T={t} {name}: c_2 of exact recursion"),
                m2,
                c2,
                2e-3,
            ));
        }
    }
    let (nf_h, nf_f) = match tier {
        Tier::Quick => (10_000, 5_000),
        Tier::Full => (100_000, 40_000),
    };
    let mut heads = Vec::new();
    let mut tab_rows: Vec<Vec<f64>> = Vec::new();
    let mut cfg_id = 0.0;
    for scheme in [Scheme::Euler, Scheme::SemiImplicit, Scheme::Trapezoidal] {
        for spring in [Spring::Hookean, Spring::Fene { b: 10.0 }] {
            for beads in [2usize, 5] {
                cfg_id += 1.0;
                let fene = !spring.is_hookean();
                let trap_fene = fene && scheme == Scheme::Trapezoidal;
                if trap_fene && beads == 5 && tier == Tier::Quick {
                    heads.push("trapezoidal FENE b=10 M=5: full tier only (needs ~1e5 chains of 4 springs to resolve its O(dt^2) error)".to_string());
                    continue;
                }
                // Euler over-extends FENE b = 10 springs at Δt ≳ 0.01 (METHOD.md §3): its FENE
                // study uses Δt₀ = 0.02. The trapezoidal FENE error is small (≈ 0.03 Δt²) and its
                // antithetic differences fluctuate like Δt^1.3 (not Δt²: the spring law is
                // nonlinear), so it uses Δt₀ = 0.25 and many more fields. Everything
                // else Δt₀ = 0.2. Five levels (full tier six), Δt₀/16 finest.
                let dt0 = if fene && scheme == Scheme::Euler {
                    0.02
                } else if trap_fene {
                    0.25
                } else {
                    0.2
                };
                // The trapezoidal-FENE error is resolved only down to Δt₀/8 even with 2e5 fields.
                let levels = match tier {
                    Tier::Full if !trap_fene => 6,
                    _ => 5,
                };
                let steps0 = (T_FIX / dt0).round() as usize;
                let integ = ChainIntegrator::new(spring, beads, scheme);
                let nf = match (fene, scheme, beads, tier) {
                    (false, _, _, _) => nf_h,
                    (true, Scheme::Trapezoidal, 2, Tier::Quick) => 60_000,
                    (true, Scheme::Trapezoidal, _, Tier::Full) => 200_000,
                    (true, Scheme::SemiImplicit, 5, Tier::Quick) => 3_000,
                    _ => nf_f,
                };
                let co = Coupled {
                    integ,
                    kappa: shear(WI),
                    dt0,
                    levels,
                    steps0,
                    record_every: steps0,
                    fields: nf,
                    seed: 4000 + cfg_id as u64,
                    antithetic: true,
                }
                .run();
                let label = format!(
                    "{} {} M={beads}",
                    scheme_label(scheme),
                    spring_label(&spring)
                );
                out.checks.push(Check::at_most(
                    format!("{label}: fraction of fields that failed (over-extension)"),
                    co.failed.len() as f64 / nf as f64,
                    0.0,
                    1e-3,
                ));
                let nfit = levels - 1;
                let dts: Vec<f64> = (0..nfit).map(|l| dt0 / (1u64 << l) as f64).collect();
                let comps: Vec<(usize, &'static str)> = if fene {
                    vec![
                        (0, "QxQx"),
                        (1, "QyQy"),
                        (3, "QxQy"),
                        (4, "tau_xy"),
                        (5, "N1"),
                    ]
                } else {
                    vec![(0, "QxQx"), (1, "QyQy"), (3, "QxQy")]
                };
                let mut series = Vec::new();
                for &(o, name) in &comps {
                    if fene {
                        // Richardson-type: D(Δt) = E[X_Δt − X_Δt/2] = c(1 − 2^−p)Δt^p(1 + O(Δt)).
                        let v: Vec<MeanSe> = (0..nfit).map(|l| co.diff(1, l, o)).collect();
                        series.push(Series1 {
                            name,
                            dts: dts.clone(),
                            err: v.iter().map(|m| m.mean).collect(),
                            se: v.iter().map(|m| m.se).collect(),
                            exact: None,
                        });
                    } else {
                        // Error against the exact Rouse solution: E[X_Δt − X_finest] (coupled,
                        // antithetic) + the finest level's exact discrete error.
                        let comp = match o {
                            0 => (0, 0),
                            1 => (1, 1),
                            _ => (0, 1),
                        };
                        let xe = hookean_exact_moment(beads, &shear(WI), T_FIX)[comp];
                        let disc_err = |dt: f64| {
                            let n = (T_FIX / dt).round() as usize;
                            hookean_discrete_moments(beads, scheme, &shear(WI), dt, n, n)[1][comp]
                                - xe
                        };
                        let dtf = dt0 / (1u64 << (levels - 1)) as f64;
                        let ef = disc_err(dtf);
                        let v: Vec<MeanSe> =
                            (0..nfit).map(|l| co.diff_to_finest(1, l, o)).collect();
                        let exact: Vec<f64> = dts.iter().map(|&d| disc_err(d)).collect();
                        series.push(Series1 {
                            name,
                            dts: dts.clone(),
                            err: v.iter().map(|m| m.mean + ef).collect(),
                            se: v.iter().map(|m| m.se).collect(),
                            exact: Some(exact),
                        });
                    }
                }
                let theory = scheme.weak_order();
                let mut fig_series = Vec::new();
                let mut parts = Vec::new();
                for s in &series {
                    let lab = format!("{label} {}", s.name);
                    // Hookean: measured error equals the exact discrete-scheme error.
                    if let Some(ex) = &s.exact {
                        for i in 0..s.dts.len() {
                            out.checks.push(Check::abs(
                                format!("{lab}: error at dt={} vs exact discrete error", s.dts[i]),
                                s.err[i],
                                ex[i],
                                4.0 * s.se[i] + 1e-9,
                            ));
                        }
                    }
                    let identically_zero = s
                        .exact
                        .as_ref()
                        .is_some_and(|ex| ex.iter().all(|e| e.abs() < 1e-12));
                    let resolved = s.err.iter().zip(&s.se).all(|(e, se)| e.abs() > 2.0 * se)
                        && !identically_zero;
                    let fit =
                        loglog_fit(&s.dts, &s.err.iter().map(|e| e.abs()).collect::<Vec<_>>());
                    let (lo, hi) = fit.slope_ci(0.95);
                    let ydata: Vec<f64> = s.err.iter().map(|e| e.abs()).collect();
                    if identically_zero {
                        for i in 0..s.dts.len() {
                            out.checks.push(Check::abs(
                                format!("{lab}: exact scheme, error at dt={}", s.dts[i]),
                                s.err[i],
                                0.0,
                                4.0 * s.se[i] + 1e-9,
                            ));
                        }
                        parts.push(format!("{}: exact (|e| <= 4 SE)", s.name));
                        fig_series.push(points(
                            format!("{}: exact for this scheme (zero error)", s.name),
                            s.dts.clone(),
                            ydata,
                            s.se.clone(),
                        ));
                        continue;
                    }
                    // Two-sided reference order: the slope of the exact discrete-scheme error
                    // over the same step sizes (Hookean; it is > theory where the leading
                    // constant vanishes, e.g. EM C_xy, METHOD.md §7.7), else the theory order.
                    let ref_order = match &s.exact {
                        Some(ex) => {
                            loglog_fit(&s.dts, &ex.iter().map(|e| e.abs()).collect::<Vec<_>>())
                                .slope
                        }
                        None => theory,
                    };
                    // Statistical SE of the fitted slope from the errors' own SEs (weighted fit
                    // of ln|e| with σ = SE/|e|, not rescaled by the residuals): the two-sided
                    // band is ±(0.3 + 3 σ_slope), so a precisely determined wrong order fails
                    // and a noisy one is not judged on its noise.
                    let slope_stat_se = {
                        let lx: Vec<f64> = s.dts.iter().map(|d| d.ln()).collect();
                        let ly: Vec<f64> = s.err.iter().map(|e| e.abs().ln()).collect();
                        let sy: Vec<f64> = s
                            .err
                            .iter()
                            .zip(&s.se)
                            .map(|(e, se)| se / e.abs())
                            .collect();
                        weighted_linear_fit(&lx, &ly, &sy).slope_se
                    };
                    let order_tol = ORDER_TOL + 3.0 * slope_stat_se;
                    if s.name == "QxQx" {
                        out.checks.push(Check::at_least(
                            format!("{lab}: error resolved, min |e|/SE"),
                            s.err
                                .iter()
                                .zip(&s.se)
                                .map(|(e, se)| (e / se).abs())
                                .fold(f64::INFINITY, f64::min),
                            2.0,
                            0.0,
                        ));
                        out.checks.push(Check::abs(
                            format!("{lab}: fitted weak order (two-sided)"),
                            fit.slope,
                            ref_order,
                            order_tol,
                        ));
                    } else if resolved {
                        // Two-sided: the fitted order within ±0.3 of the reference order (was
                        // one-sided "upper 95 % CI ≥ theory − 0.3", which a too-fast or noisy
                        // slope always passed).
                        out.checks.push(Check::abs(
                            format!("{lab}: fitted weak order (two-sided)"),
                            fit.slope,
                            ref_order,
                            order_tol,
                        ));
                    }
                    // Not resolved above noise at every Δt: no order check (the former
                    // envelope was anchored at this run's own largest-step error).
                    // Hookean components are checked at every Δt against the exact discrete
                    // error above; FENE components against a committed error-constant ceiling
                    // |D(Δt)| ≤ C Δt^theory + 4 SE (fixed threshold: fails if the bias grows).
                    if s.exact.is_none() {
                        let comp_i = comps.iter().position(|c| c.1 == s.name).unwrap_or(0);
                        let c = fene_error_ceiling(scheme, beads, comp_i);
                        for i in 0..s.dts.len() {
                            out.checks.push(Check::at_most(
                                format!(
                                    "{lab}: |D| at dt={} within committed ceiling {c} dt^{theory}",
                                    s.dts[i]
                                ),
                                s.err[i].abs(),
                                c * s.dts[i].powf(theory),
                                4.0 * s.se[i],
                            ));
                        }
                    }
                    let tag = if resolved || s.name == "QxQx" {
                        ""
                    } else {
                        " (not resolved above noise)"
                    };
                    parts.push(format!(
                        "{}: {:.2} [{:.2}, {:.2}]{tag}",
                        s.name, fit.slope, lo, hi
                    ));
                    fig_series.push(points(
                        format!(
                            "{}: slope {:.2} (95% CI [{:.2}, {:.2}]){tag}",
                            s.name, fit.slope, lo, hi
                        ),
                        s.dts.clone(),
                        ydata,
                        s.se.clone(),
                    ));
                    let fitted: Vec<f64> = s
                        .dts
                        .iter()
                        .map(|&d| (fit.intercept + fit.slope * d.ln()).exp())
                        .collect();
                    fig_series.push(dashed(format!("{} fit", s.name), s.dts.clone(), fitted));
                    if let Some(ex) = &s.exact {
                        fig_series.push(line(
                            format!("{}: exact discrete-scheme error", s.name),
                            s.dts.clone(),
                            ex.iter().map(|e| e.abs()).collect(),
                        ));
                    }
                    for i in 0..s.dts.len() {
                        tab_rows.push(vec![
                            cfg_id,
                            match scheme {
                                Scheme::Euler => 0.0,
                                Scheme::SemiImplicit => 1.0,
                                Scheme::Trapezoidal => 2.0,
                            },
                            if fene { 10.0 } else { f64::INFINITY },
                            beads as f64,
                            comps.iter().position(|c| c.1 == s.name).unwrap_or(0) as f64,
                            s.dts[i],
                            s.err[i],
                            s.se[i],
                            s.exact.as_ref().map(|e| e[i]).unwrap_or(f64::NAN),
                            fit.slope,
                            lo,
                            hi,
                        ]);
                    }
                }
                // Theory slope guide through the QxQx point at the largest step.
                if let Some(s) = series.first() {
                    let y0 = s.err[0].abs().max(1e-12);
                    fig_series.push(line(
                        format!("theory slope {theory}"),
                        s.dts.clone(),
                        s.dts
                            .iter()
                            .map(|&d| y0 * (d / s.dts[0]).powf(theory))
                            .collect(),
                    ));
                }
                out.figures.push(figure(
                    format!("weak_order_{}_{}_m{beads}", scheme_key(scheme), if fene { "fene10" } else { "hookean" }),
                    format!(
                        "{label}: weak error at t = {T_FIX}, Wi = {WI} ({}; N_f = {nf}, coupled antithetic noise)",
                        if fene { "|E[X_dt - X_dt/2]|" } else { "|E[X_dt] - exact|" }
                    ),
                    "dt [lambda_H]",
                    "|error| [kT/H]",
                    true,
                    fig_series,
                ));
                heads.push(format!("{label}: {}", parts.join(", ")));
            }
        }
    }
    out.tables.push(crate::verify::Table {
        name: "weak_order".into(),
        header: [
            "config_id",
            "scheme (0 EM, 1 SI, 2 trapezoidal)",
            "b (inf = Hookean)",
            "beads M",
            "component (0 QxQx, 1 QyQy, 2 QxQy, 3 tau_xy, 4 N1)",
            "dt [lambda_H]",
            "error [kT/H or nkT]",
            "error_se [kT/H or nkT]",
            "exact_discrete_error [kT/H]",
            "fitted_order",
            "order_ci_lo",
            "order_ci_hi",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: tab_rows,
    });
    out.headline = heads.join("; ");
    out
}

/// Corrected table of METHOD.md §3.3 (independent BD, 2·10⁴ chains from exact equilibrium,
/// 12 λ_H, each chain's ⟨Q²⟩ averaged over the last 6 λ_H, SE over chains 0.0026): equilibrium
/// ⟨Q²⟩ per spring of a FENE chain (M = 4, b = 10) with the Somasi scheme; exact value 2.
const SOMASI_TABLE: [(f64, f64); 4] = [
    (0.2, 1.9276),
    (0.1, 1.9608),
    (0.05, 1.9819),
    (0.025, 1.9904),
];
/// Standard error of every entry of [`SOMASI_TABLE`] (METHOD.md §3.3).
const SOMASI_TABLE_SE: f64 = 0.0026;
/// Trapezoidal column of METHOD.md §3.3 (from the earlier, time-correlated estimate; the
/// table states a scatter of ±0.005, not an SE).
const TRAP_TABLE: [(f64, f64); 3] = [(0.2, 2.002), (0.1, 2.000), (0.05, 1.995)];
const TRAP_TABLE_SCATTER: f64 = 0.005;
/// The reference protocol (METHOD.md §3.3): burn-in and averaging window (λ_H).
const EQ_BURN: f64 = 6.0;
const EQ_WINDOW: f64 = 6.0;

/// Time-averaged equilibrium ⟨Q²⟩ per spring, with the protocol of METHOD.md §3.3: each
/// chain's ⟨Q²⟩ (mean over its springs) averaged over the steps in (burn, burn + window], then
/// mean and SE over the N_f chains.
///
/// Why this SE is honest: with no flow the chains are independent (own initial sample, own
/// noise stream), so the per-chain time averages are i.i.d. and their sample SE is a true SE
/// whatever the autocorrelation time; the time average only lowers the variance. (A
/// batch-means SE of the ensemble mean over time would need batches ≥ 5 λ₁ ≈ 17 λ_H, since
/// λ₁ ≈ 3.4 λ_H for M = 4; the earlier 2 λ_H batches underestimated the SE.)
fn equilibrium_q2(scheme: Scheme, dt: f64, nf: usize, seed: u64) -> MeanSe {
    let mut spec = SceneSpec::shear(1.0, Spring::Fene { b: 10.0 }, 4, nf, scheme);
    spec.flow = "none";
    let n_burn = (EQ_BURN / dt).round() as u64;
    let n_win = (EQ_WINDOW / dt).round() as u64;
    spec.dt = dt;
    spec.t_end = (n_burn + n_win) as f64 * dt;
    spec.output_interval = spec.t_end;
    spec.seed = seed;
    let sc = spec.scene();
    let integ = sc.polymer.integrator();
    let mut st = HomogeneousState::new(&sc);
    let ns = st.fields.springs;
    let mut acc = vec![0.0; nf];
    while st.step < n_burn + n_win {
        st.advance(&sc, &integ).expect("equilibrium run");
        if st.step > n_burn {
            let (qx, qy, qz) = st.fields.point(0);
            for (k, a) in acc.iter_mut().enumerate() {
                let r = k * ns..(k + 1) * ns;
                let q2: f64 = qx[r.clone()]
                    .iter()
                    .zip(&qy[r.clone()])
                    .zip(&qz[r])
                    .map(|((x, y), z)| x * x + y * y + z * z)
                    .sum();
                *a += q2 / ns as f64;
            }
        }
    }
    let per_chain: Vec<f64> = acc.iter().map(|a| a / n_win as f64).collect();
    MeanSe::from_samples(&per_chain)
}

/// The resolved-bias check runs where the table's bias 2 − ⟨Q²⟩ is at least this many table
/// SEs ([`SOMASI_TABLE_SE`]), so that "> 3 SE" has power (≥ 5: a correct scheme fails it
/// with probability ≤ 2 % at the table's SE).
const BIAS_RESOLVABLE: f64 = 5.0;

/// Equilibrium Δt bias of ⟨Q²⟩ for a FENE chain, M = 4, b = 10 (METHOD.md §3.3).
pub fn equilibrium_bias(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    type Rows<'a> = &'a [(f64, f64)];
    let (nf, som, trap): (usize, Rows, Rows) = match tier {
        Tier::Quick => (12_000, &SOMASI_TABLE[..3], &TRAP_TABLE[..2]),
        Tier::Full => (20_000, &SOMASI_TABLE[..], &TRAP_TABLE[..]),
    };
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 5];
    let mut heads = Vec::new();
    let mut bias_dt = Vec::new();
    let mut bias = Vec::new();
    for (scheme, rows) in [(Scheme::SemiImplicit, som), (Scheme::Trapezoidal, trap)] {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let mut es = Vec::new();
        let mut refs = Vec::new();
        for (i, &(dt, tv)) in rows.iter().enumerate() {
            let m = equilibrium_q2(
                scheme,
                dt,
                nf,
                5000 + i as u64 + if scheme == Scheme::Trapezoidal { 50 } else { 0 },
            );
            let lab = format!("{} dt={dt}", scheme_label(scheme));
            // Somasi: the difference of two independent estimates of the same quantity (same
            // protocol), within 3 combined SE. Trapezoidal: the table's ±0.005 scatter + 3 SE.
            let tol = if scheme == Scheme::SemiImplicit {
                3.0 * (m.se * m.se + SOMASI_TABLE_SE * SOMASI_TABLE_SE).sqrt()
            } else {
                TRAP_TABLE_SCATTER + 3.0 * m.se
            };
            out.checks.push(Check::abs(
                format!("{lab}: <Q^2> vs METHOD §3.3 table"),
                m.mean,
                tv,
                tol,
            ));
            // The backward-Euler spring bias is negative and resolved, checked where the
            // table's bias is at least BIAS_RESOLVABLE table SEs (dt >= 0.05): at dt = 0.025 the
            // expected bias 0.0096 is 3.7 SE of the full tier's N_f = 20000, so "> 3 SE" would
            // fail about a quarter of the time at a correct scheme (it did once, 2026-12-15:
            // 0.0067 vs 3 SE = 0.0078, while 1.9933 agreed with the table's 1.9904).
            if scheme == Scheme::SemiImplicit && 2.0 - tv >= BIAS_RESOLVABLE * SOMASI_TABLE_SE {
                out.checks.push(Check::at_least(
                    format!("{lab}: bias 2 - <Q^2> (> 3 SE: negative bias resolved)"),
                    2.0 - m.mean,
                    3.0 * m.se,
                    0.0,
                ));
            }
            if scheme == Scheme::SemiImplicit {
                bias_dt.push(dt);
                bias.push(2.0 - m.mean);
            }
            heads.push(format!("{lab}: {:.4} ± {:.4} (table {tv})", m.mean, m.se));
            for (c, v) in [
                if scheme == Scheme::SemiImplicit {
                    1.0
                } else {
                    2.0
                },
                dt,
                m.mean,
                m.se,
                tv,
            ]
            .into_iter()
            .enumerate()
            {
                cols[c].push(v);
            }
            xs.push(dt);
            ys.push(m.mean);
            es.push(m.se);
            refs.push(tv);
        }
        out.figures.push(figure(
            format!("fene_m4_b10_equilibrium_q2_{}", scheme_key(scheme)),
            format!(
                "FENE chain M = 4, b = 10 at rest: <Q^2> vs dt, {} (N_f = {nf}, time-averaged)",
                scheme_label(scheme)
            ),
            "dt [lambda_H]",
            "<Q^2> per spring [kT/H]",
            false,
            vec![
                points("BCF (±2 SE)", xs.clone(), ys, es),
                dashed("METHOD.md §3.3 table", xs.clone(), refs),
                line("exact 3b/(b+5) = 2", xs.clone(), vec![2.0; xs.len()]),
            ],
        ));
    }
    let fit = loglog_fit(&bias_dt, &bias);
    let (lo, hi) = fit.slope_ci(0.95);
    heads.push(format!(
        "semi-implicit bias order {:.2} [{lo:.2}, {hi:.2}]",
        fit.slope
    ));
    out.tables.push(table(
        "fene_m4_b10_equilibrium_q2",
        vec![
            ("scheme (1 SI, 2 trapezoidal)", cols[0].clone()),
            ("dt [lambda_H]", cols[1].clone()),
            ("q2_bd [kT/H]", cols[2].clone()),
            ("q2_se [kT/H]", cols[3].clone()),
            ("q2_method_table [kT/H]", cols[4].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}
