//! Equilibrium: exact initial sampling and the integrator's stationary distribution.

use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::common::*;
use crate::analytic::fene_equilibrium;
use crate::polymer::{Scheme, Spring};
use crate::run::homogeneous::HomogeneousState;
use crate::stats::{ks_p_value, ks_statistic};
use crate::verify::{CaseOutcome, Check, Tier};

/// KS p-value threshold (fixed seeds; a correct sampler fails one configuration with
/// probability 1e-3).
pub const KS_P_MIN: f64 = 1e-3;

/// The spring laws and bead counts of the equilibrium cases.
fn configs() -> Vec<(Spring, usize)> {
    let mut v = Vec::new();
    for s in [
        Spring::Hookean,
        Spring::Fene { b: 10.0 },
        Spring::Fene { b: 50.0 },
    ] {
        for m in [2usize, 4] {
            v.push((s, m));
        }
    }
    v
}

/// CDF of the spring length |Q| at equilibrium: χ₃ for Hookean (Q² ~ χ²₃), the
/// incomplete-beta law of `fene_equilibrium` for FENE.
fn length_cdf(s: &Spring) -> Box<dyn Fn(f64) -> f64> {
    match *s {
        Spring::Hookean => {
            let c = ChiSquared::new(3.0).expect("chi2");
            Box::new(move |q: f64| c.cdf(q * q))
        }
        Spring::Fene { b } => Box::new(move |q: f64| fene_equilibrium::length_cdf(b, q)),
    }
}

/// Exact length density (for the figure).
fn length_pdf(s: &Spring, q: f64) -> f64 {
    match *s {
        Spring::Hookean => (2.0 / std::f64::consts::PI).sqrt() * q * q * (-0.5 * q * q).exp(),
        Spring::Fene { b } => fene_equilibrium::length_pdf(b, q),
    }
}

/// Bias allowance of ⟨Q²⟩ for the evolved check. Hookean + trapezoidal: 0 (the trapezoidal
/// rule preserves N(0, I) exactly, see `hookean_discrete_moments`). FENE + trapezoidal
/// (weak order 2): METHOD.md §3.3 measured |⟨Q²⟩_trap − 2| ≤ 0.005 (± 0.005 scatter) at
/// Δt ≤ 0.05 for M = 4, b = 10; we allow 0.01·(Δt/0.05)², i.e. 4e-4 at Δt = 0.01.
fn trapezoidal_q2_allowance(s: &Spring, dt: f64) -> f64 {
    match s {
        Spring::Hookean => 0.0,
        Spring::Fene { .. } => 0.01 * (dt / 0.05).powi(2),
    }
}

/// Shared body: sample (and optionally evolve) each configuration, check ⟨Q²⟩, τ_p = 0 and
/// the length distribution.
fn run_equilibrium(tier: Tier, evolve: bool) -> CaseOutcome {
    let (nf, t_end, dt) = match tier {
        Tier::Quick => (if evolve { 8_000 } else { 100_000 }, 3.0, 0.01),
        Tier::Full => (if evolve { 50_000 } else { 200_000 }, 10.0, 0.01),
    };
    let mut out = CaseOutcome::default();
    let mut min_p = 1.0f64;
    let mut max_z = 0.0f64;
    let mut tab_cols: Vec<(String, Vec<f64>)> = Vec::new();
    let mut figs = Vec::new();
    for (ci, (spring, beads)) in configs().into_iter().enumerate() {
        let mut spec = SceneSpec::shear(1.0, spring, beads, nf, Scheme::Trapezoidal);
        spec.flow = "none";
        spec.t_end = t_end;
        spec.dt = dt;
        spec.output_interval = t_end;
        spec.seed = 100 + ci as u64;
        let sc = spec.scene();
        let integ = sc.polymer.integrator();
        let mut st = HomogeneousState::new(&sc);
        if evolve {
            while st.step < sc.steps {
                st.advance(&sc, &integ).expect("equilibrium evolution");
            }
        }
        let label = format!("{} M={beads}", spring_label(&spring));
        let s = stress_of(&spring, &st.fields);
        let q2_ref = spring.equilibrium_q2();
        let allow = if evolve {
            trapezoidal_q2_allowance(&spring, dt)
        } else {
            0.0
        };
        out.checks.push(Check::abs(
            format!("{label}: <Q.Q> per spring"),
            s.q2,
            q2_ref,
            4.0 * s.q2_se + allow,
        ));
        max_z = max_z.max((s.q2 - q2_ref).abs() / s.q2_se);
        // Equipartition ⟨f QαQβ⟩ = δαβ per spring ⇒ τ_p = 0 exactly (METHOD.md §1.2).
        for (c, name) in [
            (0usize, "tau_xx"),
            (1, "tau_yy"),
            (2, "tau_zz"),
            (3, "tau_xy"),
        ] {
            out.checks.push(Check::abs(
                format!("{label}: {name} [nkT]"),
                s.tau[c],
                0.0,
                4.0 * s.tau_se[c],
            ));
            max_z = max_z.max(s.tau[c].abs() / s.tau_se[c]);
        }
        // Spring lengths pooled over springs (independent at equilibrium, free draining).
        let (qx, qy, qz) = st.fields.point(0);
        let lengths: Vec<f64> = (0..qx.len())
            .map(|i| (qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i]).sqrt())
            .collect();
        if let Spring::Fene { b } = spring {
            let mx = lengths.iter().cloned().fold(0.0, f64::max);
            out.checks.push(Check::at_most(
                format!("{label}: max |Q|/sqrt(b)"),
                mx / b.sqrt(),
                1.0,
                0.0,
            ));
        }
        let cdf = length_cdf(&spring);
        let d = ks_statistic(&lengths, &cdf);
        let p = ks_p_value(d, lengths.len());
        min_p = min_p.min(p);
        out.checks.push(Check::at_least(
            format!("{label}: KS p-value of |Q| (n = {})", lengths.len()),
            p,
            KS_P_MIN,
            0.0,
        ));
        // Histogram for the figure: 40 bins on [0, qmax).
        let qmax = spring.max_extension().unwrap_or(5.0);
        let nb = 40;
        let w = qmax / nb as f64;
        let mut counts = vec![0.0; nb];
        for &q in &lengths {
            let i = ((q / w) as usize).min(nb - 1);
            counts[i] += 1.0;
        }
        let n = lengths.len() as f64;
        let mid: Vec<f64> = (0..nb).map(|i| (i as f64 + 0.5) * w).collect();
        let dens: Vec<f64> = counts.iter().map(|c| c / (n * w)).collect();
        let dse: Vec<f64> = counts
            .iter()
            .map(|c| (c * (1.0 - c / n)).max(1.0).sqrt() / (n * w))
            .collect();
        let exact: Vec<f64> = (0..nb)
            .map(|i| (cdf((i + 1) as f64 * w) - cdf(i as f64 * w)) / w)
            .collect();
        let fine: Vec<f64> = (0..=200).map(|i| i as f64 * qmax / 200.0).collect();
        let pdf: Vec<f64> = fine.iter().map(|&q| length_pdf(&spring, q)).collect();
        let key = format!(
            "{}_m{beads}",
            spring_label(&spring).replace([' ', '='], "").to_lowercase()
        );
        tab_cols.push((format!("{key}_q [sqrt(kT/H)]"), mid.clone()));
        tab_cols.push((format!("{key}_density_bd [1/sqrt(kT/H)]"), dens.clone()));
        tab_cols.push((format!("{key}_density_se [1/sqrt(kT/H)]"), dse.clone()));
        tab_cols.push((format!("{key}_density_exact_binned [1/sqrt(kT/H)]"), exact));
        figs.push(figure(
            format!("length_density_{key}"),
            format!("{label}: spring-length density, KS p = {p:.3}"),
            "|Q| [sqrt(kT/H)]",
            "density [1/sqrt(kT/H)]",
            false,
            vec![
                points(format!("BCF, N_f = {nf} (±2 SE)"), mid, dens, dse),
                line("exact equilibrium density", fine, pdf),
            ],
        ));
    }
    out.tables.push(table(
        if evolve {
            "length_density_after_evolution"
        } else {
            "length_density_initial"
        },
        tab_cols
            .iter()
            .map(|(h, v)| (h.as_str(), v.clone()))
            .collect(),
    ));
    out.figures = figs;
    out.headline = format!(
        "{}: min KS p = {min_p:.3} (threshold {KS_P_MIN}), max |z| of <Q.Q> and tau_p = {max_z:.2} over 6 configurations",
        if evolve { format!("after {t_end} lambda_H of trapezoidal evolution at dt = {dt}") } else { "exact sampling".into() }
    );
    out
}

/// Exact equilibrium sampling of the initial fields.
pub fn sampling(tier: Tier) -> CaseOutcome {
    run_equilibrium(tier, false)
}

/// Stationary distribution of the trapezoidal integrator (flow "none").
pub fn evolved(tier: Tier) -> CaseOutcome {
    run_equilibrium(tier, true)
}
