//! Verification cases of the polymer core (issue: polymer core).
//!
//! Each case states one requirement, its reference and why its tolerance is what it is; the
//! quick tier is what `cargo test --release` runs (`verification/polymer_*.rs`), the full tier
//! uses more fields, longer times and more step sizes for the report.

mod common;
mod equilibrium;
mod startup;

use super::Case;

/// The polymer-core cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "polymer_equilibrium_sampling",
            requirement: "The initial configuration fields shall be exact equilibrium samples: <Q.Q> = 3 (Hookean) or 3b/(b+5) (FENE) per spring, tau_p = 0, and the spring-length distribution equal to the exact density, for Hookean and FENE b = 10, 50 with M = 2 and 4.",
            reference: "Exact: Q ~ N(0, I) (Hookean); Q^2/b ~ Beta(3/2, b/2+1) with density q^2(1-q^2/b)^(b/2)/Z (FENE), analytic::fene_equilibrium (METHOD.md §2.2 rule 6, §7.1); equipartition <f Q Q> = I.",
            tolerance: "Moments within 4 SE (SE over the N_f independent chains); KS test of the pooled spring lengths with p > 0.001 at a fixed seed.",
            run: equilibrium::sampling,
        },
        Case {
            name: "polymer_equilibrium_evolved",
            requirement: "Evolving equilibrium fields with no flow for 3 lambda_H (full tier 10) with the trapezoidal scheme at dt = 0.01 shall keep the equilibrium distribution (same checks as the sampling case).",
            reference: "Same exact equilibrium as polymer_equilibrium_sampling (the SDE's stationary law).",
            tolerance: "4 SE plus the trapezoidal O(dt^2) bias allowance on <Q.Q>: 0 for Hookean (trapezoidal preserves N(0,I) exactly), 0.01 (dt/0.05)^2 = 4e-4 for FENE (METHOD.md §3.3: |bias| <= 0.005 +- 0.005 at dt = 0.05); KS p > 0.001.",
            run: equilibrium::evolved,
        },
        Case {
            name: "polymer_hookean_startup",
            requirement: "Hookean dumbbells and chains (M = 2, 3, 5, 10) in start-up shear at Wi = 1 and 10 shall reproduce tau_xy(t) and N1(t) of the exact Rouse normal-mode solution at every output time.",
            reference: "analytic::rouse::startup_shear (METHOD.md §7.2), exact; the semi-implicit scheme's exact discrete mean from the Rouse-mode second-moment recursion (common::hookean_discrete_moments) for the bias.",
            tolerance: "4 SE (over N_f chains) plus |exact discrete-scheme mean - exact solution|, the scheme's O(dt) bias computed exactly; dt = 0.01 (Wi = 1) and 0.0025 (Wi = 10) keep that bias well below 4 SE (headline).",
            run: startup::hookean,
        },
        Case {
            name: "polymer_fene_startup",
            requirement: "FENE dumbbells (b = 50) in start-up shear at Wi = 1 and 10 shall reproduce tau_xy(t) and N1(t) of the deterministic Fokker-Planck solution at every output time, resolving the Wi = 10 overshoot (peak 6.85 at t = 0.6).",
            reference: "reference_data/fene_dumbbell_startup_b50_wi{1,10}.csv: spectral Fokker-Planck solution, accurate to ~1e-7 (reference_data/README.md).",
            tolerance: "4 SE plus a Richardson bound on the semi-implicit O(dt) bias, 2(|D| + 2 SE_D) with D = E[X_dt - X_dt/2] from a coupled (antithetic) run on 2000 fields; peak time within one output interval plus the reference's peak-location uncertainty (0.081).",
            run: startup::fene,
        },
    ]
}
