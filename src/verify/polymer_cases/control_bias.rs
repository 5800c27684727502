//! The FENE equilibrium control variate's bias (issue 27 item 5.4).
//!
//! `variance_reduction = "equilibrium"` subtracts the control fields' stress minus its mean,
//! and for FENE springs it takes the continuum mean ⟨Σᵢ f QᵢQᵢ⟩ = (M − 1)**I**
//! (`ControlVariate::exact_mean`). The control fields are advanced at κ = 0 by the main
//! fields' own scheme, whose stationary law is not the continuum equilibrium: their mean
//! drifts, from the exact equilibrium sample at t = 0, to the scheme's stationary mean
//! (M − 1 + B(Δt))**I**, B = O(Δt) for the semi-implicit scheme (METHOD.md §3.3, the same
//! backward-Euler spring bias that shortens ⟨Q²⟩). The corrected estimate τ̃ = τ − (τ^ctrl −
//! m_c) therefore carries −B on τ_xx, τ_yy (and τ_zz); τ_xy, N1 and N2 stay unbiased (the
//! control's law at κ = 0 is isotropic, whatever the scheme).
//!
//! This case measures B where the verification suite uses the FENE equilibrium control
//! (`polymer_control_variates`: b = 50 dumbbells, semi-implicit, Δt = 0.01 λ_H) and at a 10×
//! larger step where it is resolved, and checks it against the committed bound
//! [`bias_bound`]; it also checks that the control's N1 is zero (the isotropy claim).
//!
//! Protocol (as `polymer_fene_equilibrium_bias`): N_f independent chains from exact
//! equilibrium at rest, burn-in `BURN` λ_H, then each chain's (1/3)Σᵢ f Qᵢ·Qᵢ − (M − 1) and
//! f(QₓQₓ − Q_yQ_y) averaged over the steps of the next `WINDOW` λ_H; mean and SE over the
//! chains (independent: a true SE whatever the autocorrelation time).

use super::common::*;
use crate::polymer::{ControlVariate, Scheme, Spring, VarianceReduction};
use crate::run::homogeneous::HomogeneousState;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Burn-in and averaging window (λ_H; λ₁ = λ_H for dumbbells): after 4 λ_H the drift from
/// the exact initial sample to the scheme's stationary mean is within e⁻⁴ ≈ 2 % of B.
const BURN: f64 = 4.0;
const WINDOW: f64 = 6.0;

/// Committed bound on |B| (n k T per spring, i.e. |τ_xx bias|/(M − 1) of the corrected
/// estimate) of the FENE equilibrium control at step `dt` (λ_H) with `scheme`:
/// `C_SI`·Δt for the semi-implicit scheme (first order), `C_TRAP`·Δt² for the trapezoidal
/// scheme (no O(Δt) term, METHOD.md §3.3). Measured once, 2026-12-24, b = 50 dumbbells,
/// N_f = 40 000, this case's protocol (burn-in 4 λ_H, window 6 λ_H; SE over the chains):
/// semi-implicit B = −2.53e-2 ± 2.1e-3 (Δt = 0.1), −1.46e-2 ± 2.1e-3 (0.05), −4.5e-3 ± 2.1e-3
/// (0.01), i.e. B/Δt = −0.253 ± 0.021, −0.293 ± 0.042 (a second run with burn-in 6 λ_H and
/// other seeds: −0.261 ± 0.021 at 0.1); trapezoidal B = −3.7e-3 ± 2.1e-3 at Δt = 0.1 (not
/// resolved from 0). `C_SI` = 0.4 ≈ the larger resolved |B/Δt| + 2.5 SE; `C_TRAP` = 1 puts
/// the bound 1e-2 at Δt = 0.1 above the trapezoidal value + 3 SE. The bounds this gives where
/// the suite uses the control (semi-implicit, Δt = 0.01): |B| ≤ 4e-3 n k T per spring, i.e.
/// 0.4 % of the equilibrium ⟨f QₓQₓ⟩ = 1; in τ_xy, N1, N2 nothing.
pub fn bias_bound(scheme: Scheme, dt: f64) -> f64 {
    match scheme {
        Scheme::Trapezoidal => C_TRAP * dt * dt,
        _ => C_SI * dt,
    }
}

/// See [`bias_bound`].
const C_SI: f64 = 0.4;
/// See [`bias_bound`].
const C_TRAP: f64 = 1.0;

/// Time-averaged control bias B and N1 per chain at rest (see the module doc).
fn equilibrium_kramers(
    spring: Spring,
    beads: usize,
    scheme: Scheme,
    dt: f64,
    nf: usize,
    seed: u64,
) -> (MeanSe, MeanSe) {
    let mut spec = SceneSpec::shear(1.0, spring, beads, nf, scheme);
    spec.flow = "none";
    let n_burn = (BURN / dt).round() as u64;
    let n_win = (WINDOW / dt).round() as u64;
    spec.dt = dt;
    spec.t_end = (n_burn + n_win) as f64 * dt;
    spec.output_interval = spec.t_end;
    spec.seed = seed;
    let sc = spec.scene();
    let integ = sc.polymer.integrator();
    let mut st = HomogeneousState::new(&sc);
    let ns = st.fields.springs;
    // The mean the equilibrium control subtracts, from the control itself (ControlVariate::
    // exact_mean; built once, not advanced: at κ = 0 its fields would equal the main ones).
    let m_c = ControlVariate::new(VarianceReduction::Equilibrium, &integ, &st.fields)
        .expect("equilibrium control")
        .exact_mean(0);
    let m_diag = (m_c[0] + m_c[1] + m_c[2]) / 3.0;
    let mut acc = vec![[0.0f64; 2]; nf];
    while st.step < n_burn + n_win {
        st.advance(&sc, &integ).expect("equilibrium run");
        if st.step > n_burn {
            let (qx, qy, qz) = st.fields.point(0);
            for (k, a) in acc.iter_mut().enumerate() {
                let (mut tr, mut n1) = (0.0, 0.0);
                for i in k * ns..(k + 1) * ns {
                    let (x, y, z) = (qx[i], qy[i], qz[i]);
                    let q2 = x * x + y * y + z * z;
                    let f = spring.factor(q2);
                    tr += f * q2;
                    n1 += f * (x * x - y * y);
                }
                a[0] += tr / 3.0 - m_diag;
                a[1] += n1;
            }
        }
    }
    let per = |c: usize| {
        MeanSe::from_samples(
            &acc.iter()
                .map(|a| a[c] / n_win as f64 / ns as f64)
                .collect::<Vec<_>>(),
        )
    };
    (per(0), per(1))
}

/// The case.
pub fn equilibrium_control_bias(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let fene50 = Spring::Fene { b: 50.0 };
    // (spring, beads, scheme, dt): the suite's setting (semi-implicit, Δt = 0.01) and the
    // steps 0.1, 0.05 where B is resolved (the bound's linear law is checked there sharply;
    // at 0.01 the bound 4e-3 is 1.9 SE of the quick tier, so the check there catches a bias ≳ 3× it).
    let settings = [
        (fene50, 2, Scheme::SemiImplicit, 0.1),
        (fene50, 2, Scheme::SemiImplicit, 0.05),
        (fene50, 2, Scheme::SemiImplicit, 0.01),
        (fene50, 2, Scheme::Trapezoidal, 0.1),
    ];
    let nf = match tier {
        Tier::Quick => 40_000,
        Tier::Full => 160_000,
    };
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 6];
    for (i, &(spring, beads, scheme, dt)) in settings.iter().enumerate() {
        let (b, n1) = equilibrium_kramers(spring, beads, scheme, dt, nf, 7100 + i as u64);
        let bound = bias_bound(scheme, dt);
        let lab = format!(
            "{} M={beads} {scheme:?} dt={dt}",
            match spring {
                Spring::Fene { b } => format!("FENE b={b}"),
                Spring::Hookean => "Hookean".into(),
            }
        );
        out.checks.push(Check::abs(
            format!("{lab}: equilibrium-control bias B = <(1/3) sum f Q.Q>/(M-1) - 1 within the committed bound + 4 SE [nkT]"),
            b.mean,
            0.0,
            bound + 4.0 * b.se,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: control N1/(M-1) at rest (isotropy: tau_xy, N1, N2 unbiased) [nkT]"),
            n1.mean,
            0.0,
            4.0 * n1.se,
        ));
        heads.push(format!(
            "{lab}: B = {:+.2e} ± {:.1e} (B/dt = {:+.3}), bound {:.1e}; N1 {:+.1e} ± {:.1e}",
            b.mean,
            b.se,
            b.mean / dt,
            bound,
            n1.mean,
            n1.se
        ));
        for (c, v) in [beads as f64, dt, b.mean, b.se, bound, n1.mean]
            .into_iter()
            .enumerate()
        {
            cols[c].push(v);
        }
    }
    out.tables.push(table(
        "equilibrium_control_bias",
        vec![
            ("beads M", cols[0].clone()),
            ("dt [lambda_H]", cols[1].clone()),
            ("B [nkT per spring]", cols[2].clone()),
            ("SE(B)", cols[3].clone()),
            ("committed bound", cols[4].clone()),
            ("N1 per spring [nkT]", cols[5].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}
