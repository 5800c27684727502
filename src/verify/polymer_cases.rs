//! Verification cases of the polymer core (issue: polymer core).
//!
//! Each case states one requirement, its reference and why its tolerance is what it is; the
//! quick tier is what `cargo test --release` runs (`verification/polymer_*.rs`), the full tier
//! uses more fields, longer times and more step sizes for the report.

mod common;
mod control_bias;
mod convergence;
mod ensemble;
mod equilibrium;
mod extremes;
mod reproducibility;
mod startup;
mod variance;
mod variance_sph;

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
            tolerance: "k SE (over N_f chains) plus |exact discrete-scheme mean - exact solution|, the scheme's O(dt) bias computed exactly; k = the family-wise normal quantile for all the case's checks at false-alarm probability 1e-3, at least 4 (stats::family_factor: 5.14 full tier, 4.81 quick); dt = 0.01 (Wi = 1) and 0.0025 (Wi = 10) keep that bias well below 4 SE (headline).",
            run: startup::hookean,
        },
        Case {
            name: "polymer_fene_startup",
            requirement: "FENE dumbbells (b = 50) in start-up shear at Wi = 1 and 10 shall reproduce tau_xy(t) and N1(t) of the deterministic Fokker-Planck solution at every output time, resolving the Wi = 10 overshoot (peak 6.85 at t = 0.6).",
            reference: "reference_data/fene_dumbbell_startup_b50_wi{1,10}.csv: spectral Fokker-Planck solution, accurate to ~1e-7 (reference_data/README.md).",
            tolerance: "4 SE plus a committed ceiling of the semi-implicit O(dt) bias (tau_xy 0.004 / N1 0.007 at Wi = 1, dt = 0.01; 0.03 / 0.14 at Wi = 10, dt = 0.002: 1.5x the full-tier Richardson measurement 2D, D = E[X_dt - X_dt/2] from a coupled antithetic run, 2026-12-15); the bias itself is re-measured (2000 fields) and must satisfy max_t(|2D| - 4 SE) <= ceiling; peak time within one output interval plus the reference's peak-location uncertainty (0.081).",
            run: startup::fene,
        },
        Case {
            name: "polymer_weak_order",
            requirement: "The weak order in dt of the error of <QQ> (and tau_p) at t = 1 in start-up shear (Wi = 1) shall be 1 for Euler-Maruyama and the Somasi semi-implicit scheme and 2 for the trapezoidal scheme, for Hookean and FENE (b = 10) chains with M = 2 and 5.",
            reference: "Theory (METHOD.md §3.3, §7.7). Hookean: error against the exact Rouse solution (analytic::rouse), measured as coupled differences to the finest level plus that level's exact discrete error; the exact discrete recursion is itself checked against METHOD.md §7.7's EM constants. FENE: Richardson-type successive differences D(dt) = E[X_dt - X_dt/2] = c(1 - 2^-p) dt^p, which need no reference.",
            tolerance: "Fitted log-log slope over 4 step sizes (dt0/1..dt0/8; full tier 5; dt0 = 0.2, Euler-FENE 0.02, trapezoidal-FENE 0.25): <QxQx> (resolved at > 2 SE) and every other component resolved at > 2 SE at every dt: fitted order within +-(0.3 + 3 sigma_slope) (two-sided; sigma_slope the slope's statistical SE propagated from the errors' SEs) of the reference order, which is the slope of the exact discrete-scheme error over the same dt (Hookean; it exceeds theory where the leading constant vanishes, e.g. EM C_xy ~ 2.3, METHOD.md §7.7) or the theory order (FENE); Hookean errors equal the exact discrete error within 4 SE at every dt; FENE Richardson differences |D(dt)| <= C dt^theory + 4 SE with committed error constants C (1.5x the full-tier measurement of 2026-12-15, per scheme, M and component), for every component, resolved or not; components that the scheme reproduces exactly (trapezoidal Hookean <QyQy>) within 4 SE of 0.",
            run: convergence::weak_order,
        },
        Case {
            name: "polymer_fene_equilibrium_bias",
            requirement: "At rest, the semi-implicit scheme's <Q^2> for a FENE chain (M = 4, b = 10) shall equal METHOD.md §3.3's corrected table (1.9276/1.9608/1.9819/1.9904 +- 0.0026 at dt = 0.2/0.1/0.05/0.025; quick tier the first three), with a resolved negative bias, and the trapezoidal scheme shall give 2.000 within the table's scatter.",
            reference: "METHOD.md §3.3 corrected table (independent BD re-computation: 2e4 chains from exact equilibrium, 12 lambda_H, per-chain <Q^2> averaged over the last 6 lambda_H, SE over chains 0.0026); trapezoidal column from the earlier estimate (scatter +-0.005); exact value 3b/(b+5) = 2.",
            tolerance: "Same protocol as the table (burn-in 6 lambda_H, per-chain time average over 6 lambda_H, SE over the N_f independent chains: a true SE whatever the autocorrelation time, lambda_1 ~ 3.4 lambda_H); Somasi: |measured - table| <= 3 sqrt(SE^2 + 0.0026^2) (quick N_f = 12000: ~0.013, a third of the 0.033 step between dt = 0.2 and 0.1); trapezoidal: 0.005 scatter + 3 SE; the negative SI bias 2 - <Q^2> must exceed 3 SE where the table's bias is >= 5 table SEs (dt >= 0.05; at dt = 0.025 the expected 0.0096 is 3.7 SE of N_f = 20000, a check a correct scheme fails ~24 % of the time).",
            run: convergence::equilibrium_bias,
        },
        Case {
            name: "polymer_equilibrium_control_bias",
            requirement: "The FENE equilibrium control variate (variance_reduction = \"equilibrium\", which subtracts the continuum mean (M - 1) I of the kappa = 0 control's sum f QQ) shall have a time-discrete bias B of tau_xx, tau_yy per spring within the committed bound (semi-implicit 0.4 dt, trapezoidal 1.0 dt^2 per spring in nkT) where the suite uses it (FENE b = 50 dumbbells, semi-implicit dt = 0.01: |B| <= 4e-3) and at dt = 0.05, 0.1 (semi-implicit, where B is resolved) and 0.1 (trapezoidal), and no bias of N1 (isotropy).",
            reference: "The continuum equilibrium <f QQ> = I per spring (equipartition, METHOD.md §7.1); the control fields' stationary law at kappa = 0 measured directly (N_f independent chains at rest, per-chain time averages).",
            tolerance: "Committed bound (measured once, control_bias::bias_bound) + 4 SE over the independent chains; N1: 4 SE.",
            run: control_bias::equilibrium_control_bias,
        },
        Case {
            name: "polymer_ensemble_size",
            requirement: "The statistical error of the BCF estimates shall fall as N_f^(-1/2) and the reported standard error shall be calibrated: over independent replicas (different seeds) the RMS error has log-log slope -1/2 in N_f and |error| < 2 SE in 90-99 % of the replicas.",
            reference: "Exact mean of the semi-implicit scheme for a Hookean dumbbell in start-up shear (Wi = 1, dt = 0.05, t = 1) from the Rouse-mode recursion (common::hookean_discrete_moments), so the dt bias is not counted as statistical error; quantities tau_xy and <Q^2>.",
            tolerance: "Slope in [-0.6, -0.4] over 4 sizes (100..6400; full 5 sizes to 25600); coverage fraction in [0.90, 0.99] per size with 400 replicas (binomial SD 0.011 around 0.954); RMS/mean SE = 1 within 4/sqrt(2R) + 5 %.",
            run: ensemble::scaling_and_coverage,
        },
        Case {
            name: "polymer_control_variates",
            requirement: "With polymer.variance_reduction the stress estimate shall stay unbiased with a true SE and a smaller variance: Hookean chains with the Hookean control equal the exact discrete Rouse moments to round-off (M = 2, 4, all schemes); FENE b = 50 dumbbells with the Hookean control match the Fokker-Planck references at Wi = 1 and 10 within 4 SE; FENE M = 5 chains with and without the control agree within 4 combined SE; the tau_xy variance at equal N_f falls >= 20x (FENE b = 50, Wi = 1, 0.5 <= t <= 3), >= 10x at steady state (10 <= t <= 12) and >= 10x for Hookean dumbbells with the equilibrium control at Wi = 0.1; the +-2 SE coverage over 400 replicas stays in 0.90-0.99 with each control variate and with the optimal coefficient at N_f >= 400 (checked at 400 and 1600; the optimal coefficient is claimed only from N_f = 400, variance::OPTIMAL_MIN_FIELDS: at N_f = 100 it under-covers, 0.886, reported), whose O(1/N_f) bias at N_f = 100 is below the SE.",
            reference: "Exact discrete Rouse-mode moments (polymer::control::RouseMoments, cross-checked against the independent common::hookean_discrete_moments); reference_data/fene_dumbbell_startup_b50_wi{1,10}.csv (Fokker-Planck); exact discrete Hookean mean (coverage, equilibrium control); an independent 100 000-field run (coverage, Hookean control).",
            tolerance: "Exactness: 1e-9 relative (corrector tolerance 1e-10; measured < 1e-13). Fokker-Planck: 4 corrected SE + 1e-3 for the trapezoidal O(dt^2) bias at dt = 0.01 / 0.002. Factors: the issue's thresholds on the mean over 8 seeds (CI reported). Coverage: [0.90, 0.99] (binomial SD 0.011 at 400 replicas). Optimal-c bias: |mean| + 2 SE below the mean reported SE at N_f = 100.",
            run: variance::control_variates,
        },
        Case {
            name: "polymer_control_variates_sph",
            requirement: "In coupled SPH start-up flows the control variates shall be measured at equal N_f by the seed-to-seed SD of the centreline velocity (8 seeds, with and without, same seeds): Poiseuille (Re, Wi, beta) = (1, 0.5, 0.5) Hookean with the equilibrium control (expected: no effect, the correction is uniform in space), Couette (0.1, 1, 0.1) FENE b = 50 with the Hookean control (variance reduced); full tier 12 across, N_f = 500, t = 3 / 2; quick tier 10 across, N_f = 50 / 100, t = 0.6 / 0.8.",
            reference: "The same runs without a control variate (paired seeds); the derivation that a uniform stress correction has no continuum divergence.",
            tolerance: "Couette/Hookean: mean over t >= 0.5 of Var(without)/Var(with) >= 3 (a (7, 7)-dof variance ratio scatters by ~5x; measured well above, see the headline). Poiseuille/equilibrium: |mean ratio - 1| <= 1e-3 (SPH discretisation of the divergence of a uniform stress only; measured 2.5e-5). Wall-time cost factor reported, never asserted.",
            run: variance_sph::control_variates_sph,
        },
        Case {
            name: "polymer_extreme_strong_flow",
            requirement: "For FENE b = 2 at Wi = 1000 and dt = 0.1 (quick tier N_f = 1000, 300 steps; full tier N_f = 10000, 1000 steps), the semi-implicit scheme shall run to completion for dumbbells and 4-bead chains, keeping every |Q| < sqrt(b) with finite stress and every step's fixed-point residual within the corrector tolerance plus its round-off floor, and explicit Euler shall either stay valid or stop with the over-extension diagnosis naming step, field, spring and |Q|/sqrt(b), never writing NaN.",
            reference: "The FENE bound |Q| < sqrt(b) (METHOD.md §3.1, §7.6); the corrector's fixed point (METHOD.md §3.1) evaluated by ChainIntegrator::fixed_point_residual on the stored fields and noise; PolymerError::OverExtended.",
            tolerance: "Exact for the invariants: completion (no error), max |Q|/sqrt(b) <= 1 - 1e-12, finite stresses. Residual: for every field and step, chain residual / (tol + floor) <= 1, tol = 1e-10·max(1, ||Q^n||) (the corrector tolerance) and floor = 8·eps·a·theta·(sum_i (f_i^2 |Q_i|)^2)^(1/2)/max(1, ||Q^n||) + 8 eps (re-evaluation rounding, committed), the floor itself capped by the committed ceiling 5 tol (1.35x the largest measured, 3.69 tol, full tier), the round-off of re-evaluating F = f(Q)Q from an f64 state (up to ~4e-10 here, above tol; negligible unless f >~ 1e3); a root clamped below sqrt(b) instead of solved leaves an O(1) residual. Euler: Display text contains the four items, history.csv free of NaN/inf.",
            run: extremes::strong_flow,
        },
        Case {
            name: "polymer_long_chains",
            requirement: "Hookean chains with M = 20 and 30 shall run and give tau_xy and N1 of the exact Rouse solution in start-up shear (Wi = 1).",
            reference: "analytic::rouse::startup_shear; semi-implicit bias from the exact Rouse-mode recursion.",
            tolerance: "4 SE plus the exact discrete-scheme bias at every output time.",
            run: extremes::long_chains,
        },
        Case {
            name: "polymer_hookean_and_linear_limits",
            requirement: "FENE chains with b = 1000 shall agree with the Hookean solution (M = 2, 4, Wi = 1), and at Wi = 0.01 tau_xy/Wi shall follow the linear-viscoelastic limit (Hookean M = 4 over time; FENE b = 10 dumbbell steady value b/(b+5)).",
            reference: "analytic::rouse (Hookean, exact at any Wi); zero-shear viscosity b/(b+5) of the FENE dumbbell (METHOD.md §1.3).",
            tolerance: "b = 1000: 4 SE + exact Hookean dt bias + 10/b = 1 % for finite extensibility (b/(b+5) and O(Wi^2/b) thinning). Wi = 0.01 (kappa = 0 twin control variate, exact zero mean): 4 SE + the exact trapezoidal bias (Hookean) or 1 % (FENE, covering the O(dt^2) bias and the O(Wi^2) nonlinearity).",
            run: extremes::limits,
        },
        Case {
            name: "polymer_dt_range",
            requirement: "The semi-implicit scheme shall run without error for dt from 1e-5 to 0.5 lambda_H (Hookean M = 4, FENE b = 10 M = 4 at Wi = 1, FENE b = 50 dumbbell at Wi = 10), with finite stress and |Q| < sqrt(b).",
            reference: "Robustness requirement (no reference value).",
            tolerance: "Exact: no error, finite stress; two-sided: every accepted step solves its fixed-point equation (METHOD.md §3.1) to a relative residual <= 1e-8 (measured <= 4.1e-10, 2026-12-15; replaces the by-construction max |Q|/sqrt(b) < 1, now only reported).",
            run: extremes::dt_range,
        },
        Case {
            name: "polymer_thread_independence",
            requirement: "The same seed and scene shall give a byte-identical history.csv with 1, 2 and 3 threads.",
            reference: "Counter-based noise streams keyed by (seed, purpose, step, field) (polymer::noise), deterministic reductions.",
            tolerance: "Exact: zero differing bytes.",
            run: reproducibility::thread_independence,
        },
    ]
}
