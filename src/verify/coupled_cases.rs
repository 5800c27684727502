//! Verification cases of the multiscale (coupled SPH/1-D + configuration fields) method
//! (issue: coupled verification).
//!
//! Each case states one requirement, its reference and why its tolerance is what it is. The
//! quick tier is what `cargo test --release` runs (`verification/coupled_*.rs`): mostly the
//! 1-D channel solver, SPH at 12 particles across with small ensembles and t ≤ 1. The full
//! tier uses 20 across, N_f = 1000 and the whole time range, for the report.

mod bcf;
mod common;
mod conformation;
mod coverage;
mod fene;
mod molecular;
mod newtonian;
mod paper;
mod startup;
mod steady;
mod steady_state;
mod substeps;
mod viscous_limit;

#[doc(hidden)]
pub use steady_state::measure_v_noise_law;

use super::Case;

/// The coupled-flow cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "coupled_hookean_couette",
            requirement: "Start-up plane Couette flow of Hookean dumbbells shall reproduce the Oldroyd-B series: u at y = 0.25, 0.5, 0.75 and tau_p,xy at y = 0.5 over 0 < t <= 5 at (Re, Wi, beta) = (0.1, 1, 0.1) and (0.1, 1, 0.5), with the velocity overshoot max_t u(0.5, t) - 0.5 positive and equal to the series' overshoot, for both the 1-D channel solver and SPH.",
            reference: "OldroydCouette::single_mode(re, wi, beta) (METHOD.md §7.4; exact per-mode matrix exponentials, 600 terms, checked against an independent FD solution to 1e-6).",
            tolerance: "2 x (the solver's Newtonian start-up error at the same resolution and Re against analytic::newtonian from t = beta*0.05 on: eps_u*max(1, |u|) for u, (1-beta)*eps_kappa (at the probe) for tau_p; 1-D: committed ceilings (startup::committed_1d_bound, measured once 2026-12-15, each run re-measures and must stay below them); SPH: committed ceilings too (startup::committed_sph_bound, measured once 2026-12-15 with the extrapolated wall stress and quadratic wall velocities, re-measured and checked every run), and eps_u also includes the committed bound of its div(tau_p) operator, 1 % of the polymer share of the velocity (Poiseuille; zero for the uniform Couette stress), the threshold the fixed test sph_wall_stress enforces on every row) + k SE, SE over independent replicas (1-D: 24 seeds, k = Student-t quantile at 23 dof with the 4-sigma tail probability, SE never below the per-field SE of the seed mean for tau_p; SPH: 8 seeds with the 1-D runs of the same seeds as a control variate, k = Student-t at 7 dof). Quick tier: 12 across, N_f = 250, substeps 20; SPH t <= 1. A wrong G_p (x2) moves tau_p(0.5, t = 5) by ~0.9 and the overshoot by ~0.05, a wrong sign of div tau_p removes the overshoot, a halved noise amplitude lowers steady tau_p to ~0.25: all >> the tolerance (<= ~0.17 for tau_p at t = 5, dominated by 4 SE; <= ~0.03 for u).",
            run: startup::hookean_couette,
        },
        Case {
            name: "coupled_hookean_poiseuille",
            requirement: "Start-up plane Poiseuille flow of Hookean dumbbells shall reproduce the Waters-King centreline velocity u(0.5, t) (and tau_p,xy at y = 0.25) at (Re, Wi, beta) = (0.1, 1, 0.5) (E = 40), for the 1-D solver and SPH, including the centreline overshoot.",
            reference: "analytic::waters_king::WatersKing::new(re, wi, beta) (METHOD.md §7.5, S5; checked against an FD solution to 1e-5), itself checked here against METHOD.md's E = 1 table.",
            tolerance: "As coupled_hookean_couette, with the Newtonian Poiseuille error as the discretisation bound. The centreline velocity of a single BCF run has a large statistical error in Poiseuille (the sampled <Qy Qy> acts as a random polymer viscosity; sd ~ (1-beta) sqrt(2/N_f)), hence 40 1-D replicas (k = t quantile at 39 dof); the tolerance stays < 0.1 while a wrong G_p (x2) changes steady u_c by ~0.3-0.5 and a halved noise amplitude by > 0.3.",
            run: startup::hookean_poiseuille,
        },
        Case {
            name: "coupled_rouse_couette",
            requirement: "Start-up plane Couette flow of Hookean Rouse chains (M = 3) shall reproduce the multi-mode Oldroyd-B series of the matching weight convention, for stress_scale = \"dumbbell\" (weights lambda_m/lambda_H) and \"zero_shear\" (weights lambda_m/sum lambda), at (Re, Wi, beta) = (0.1, 1, 0.1) (1-D solver; the full tier adds SPH for the dumbbell scale).",
            reference: "OldroydCouette::rouse_chain(re, wi_h, beta, 3, WeightConvention::Dumbbell | ZeroShear) (METHOD.md §1.3, §7.4).",
            tolerance: "As coupled_hookean_couette (the tau_p bound scaled by C_true/C_used = 8/3 for the dumbbell scale). The two conventions differ by a factor 8/3 in G_p: steady tau_p(0.5) = 2.4 vs 0.9, far outside the tolerance, so each run can only pass against its own convention.",
            run: startup::rouse_couette,
        },
        Case {
            name: "coupled_conformation",
            requirement: "The conformation model (polymer.model = \"conformation\": exact Hookean second moments per point, the Oldroyd-B fluid) shall reproduce (1) the start-up Couette (Re, Wi, beta) = (0.1, 1, 0.1) and Poiseuille (0.1, 1, 0.5) series of Hookean dumbbells, u at the probes and tau_p,xy at y = 0.5 / 0.25, for the 1-D solver and SPH; (2) the multi-mode series of M = 3 Rouse chains in Couette under both stress-scale conventions (1-D; SPH for the dumbbell scale); with SE columns exactly 0; and (3) agree with Hookean configuration fields (BCF) in the same coupled 1-D Couette flow.",
            reference: "(1)-(2) OldroydCouette::single_mode, WatersKing::new, OldroydCouette::rouse_chain(.., 3, Dumbbell | ZeroShear) (METHOD.md §1.3, §7.4, §7.5); (3) the seed mean of BCF runs (N_f = 250, 16 seeds quick; 1000, 24 full) of the same scene with model = \"fields\".",
            tolerance: "(1)-(2): SAFETY = 2 x the committed Newtonian start-up error bounds of each solver at the same resolution, Re and window (startup::committed_1d_bound / committed_sph_bound: eps_u max(1, |u|) for u, (1-beta)(C_true/C_used) eps_kappa(probe) for tau_p; SPH Poiseuille + DIV_REL of the polymer share of u), as coupled_hookean_couette but with no statistical term (the model is deterministic); the coupled_hookean_* cases re-measure these bounds at the same settings. (3): k SE, k = Student-t at R-1 dof for the 4-sigma tail, SE over seeds never below the per-field SE of the seed mean (tau_p); the fields' mean differs from the moments only by an O(1/N_f) feedback bias of the random kappa history. Quick: 12 across / cells, moments every flow step (BCF comparison: dt_Q = 1.75e-3 for both models), SPH t <= 1, 1-D t <= 5 (Poiseuille 3). G_p x 1.05 moves steady tau_p(0.5) by 0.045, beyond the 1-D tolerance 0.028; a model that ignores kappa keeps tau_p = 0.",
            run: conformation::conformation_model,
        },
        Case {
            name: "coupled_fene_sph_vs_1d",
            requirement: "For FENE dumbbells (b = 10, 50) and FENE chains (M = 3, 5; b = 10 per spring), start-up Couette (Re, Wi, beta) = (0.1, 1, 0.1) and Poiseuille (0.1, 1, 0.5) computed by SPH shall agree with the 1-D channel solver run with the same N_f, seeds, dt and substeps: u at the probes and tau_p,xy at y = 0.5 (Couette) / 0.25 (Poiseuille), at t = 0.05 ... 0.5 (full tier 1.5).",
            reference: "The 1-D channel solver (channel1d.rs): an independent finite-difference discretisation of the same equations with the same polymer core (no analytic solution exists for FENE).",
            tolerance: "2 x (eps_SPH + eps_div + eps_1D) x max(1, |u|) + k SE of the difference. eps_SPH, eps_1D: the two solvers' Newtonian start-up errors at the same resolution and Re (window beta*0.05 x {1..20}), committed once (startup::committed_sph_bound / committed_1d_bound, measured 2026-12-15: quick Couette SPH 2.11e-3 / 1-D 3.31e-3, Poiseuille 7.41e-4 / 2.47e-4; full 16 across Couette 1.42e-3 / 1.89e-3, Poiseuille 7.41e-4 / 1.39e-4); each run re-measures them and fails if they exceed the committed ceilings (~1.3x). eps_div: SPH's div(tau_p) operator, at most DIV_REL = 1 % of the polymer's share of the velocity (the fixed threshold of sph_wall_stress; zero for the uniform Couette stress). For tau_p the kappa bounds scaled by (1-beta) C_true/C_used. k: Student-t at 7 dof for the level of +-4 normal SE. The runs share initial fields and Wiener tables, so the SE of the difference is estimated directly: per-field paired differences for tau_p (max with the seed-to-seed spread), per-seed differences over 8 seeds for u. Quick: 12 across, N_f = 100, substeps 40, t <= 0.5 (full: 16 across, N_f = 250, t <= 1.5). A sign error of the SPH polymer divergence or a G_p missing from the SPH sound speed/stress moves u by O(0.1) and tau_p by O(G_p), far outside (tolerances ~0.01-0.05).",
            run: fene::sph_vs_1d,
        },
        Case {
            name: "coupled_fene_core_vs_homogeneous",
            requirement: "In steady start-up Couette flow (Re, Wi, beta) = (0.1, 1, 0.1), the 1-D solver's polymer stress in the core cells shall equal the homogeneous-shear driver's at the local rate Wi*du/dy = Wi (lambda_H units): tau_p,xy/G_p and N1/G_p against the homogeneous tau_xy and N1 in n k T, for the four FENE models.",
            reference: "run::homogeneous (HomogeneousState of a parsed homogeneous scene: shear at rate Wi, dt = substeps*dt_flow/Wi, same model, N_f and seed), verified separately against Fokker-Planck data (polymer_fene_startup).",
            tolerance: "4 SE of the per-field paired difference (same seed and polymer step: identical initial fields and Wiener tables, so only the start-up kappa history differs) + committed allowances (issue 10 item 2, measured once 2026-12-15, quick tier): start-up memory D_half exp(-(T/2)/lambda_1) with D_half = 2e-4 (tau_xy) / 1.5e-3 (N1) nkT, 2x the largest measured |d(T/2)| (8.3e-5 / 7.3e-4, not resolved from 0), re-measured and checked (|d(T/2)| <= D_half + 4 SE); local-rate term 2 delta sum(lambda_k/lambda_H) (tau_xy) and 2 delta 4 Wi sum(lambda_k/lambda_H)^2 (N1) with the committed delta = 6e-4 >= the measured max |Wi kappa_xy - Wi| = 4.4e-4, enforced by its own check. A wrong kappa scaling (Wi factor), dt_hat or G_p gives an O(1) relative difference.",
            run: fene::core_vs_homogeneous,
        },
        Case {
            name: "coupled_channel_steady_state",
            requirement: "Start-up channel flows computed by SPH shall run to steady state (t >= 10 lambda_1) without transverse motion (largest bin-averaged |v| at every output <= 1e-3 U for Hookean dumbbells, <= 1e-3 U sqrt(2000/N_f) for FENE models: quick 2.24e-3 U at N_f = 400, full 4.47e-3 U at N_f = 100) and settle on the right steady state: Hookean dumbbell Poiseuille (Re, Wi, beta) = (1, 1, 0.5): time-averaged centreline velocity within 1 % + 4 SE of 1 and wall shear stress within 1 % + 4 SE of 4; FENE b = 50 dumbbells: the same wall stress, and the centreline velocity of the 1-D solver's steady state within 1 % + 4 SE (paired seeds). Full tier: the Hookean case at 40 across (N_f = 200, substeps 20, 8 SPH / 32 1-D seeds, t = 20), and FENE chains M = 5, b = 50 at Wi = 0.2 (lambda_1 = 1.05 L/U) at 16 across (N_f = 100, substeps 10, 8 SPH / 8 1-D seeds, t = 12) in Poiseuille and Couette.",
            reference: "Steady Oldroyd-B Poiseuille = Newtonian with eta_0 (u_c = 1); wall stress rho_0 g L/2 = 4 eta_0 U/L by the momentum balance (any model); Couette u(1/2) = 1/2 by symmetry; for FENE the 1-D channel solver's steady state (same N_f, seeds, dt, substeps: shared noise streams).",
            tolerance: "Committed: |v| <= 1e-3 U (Hookean: a floor independent of N_f, measured 4.2e-4 U at N_f = 100 and 4.5e-4 at 500, 12 across; 3.9e-4 U at 16/24 across with N_f = 2000) and 1e-3 U sqrt(2000/N_f) for FENE (the noise law measured 2026-12-24, b = 50, 12 across, 8 seeds: max |v| 2.90e-3 U at N_f = 100, 1.07e-3 at 400, falling at least as N_f^-1/2; steady_state::v_limit); the unstable code reached 6e-2 U; SPH discretisation 1 % (measured 2026-12-15, 16 across: wall stress 4.003/-3.996, centreline equal to the paired 1-D run to 2e-4); 1-D 0.2 %; plus the two-sided Student-t factor at (seeds - 1) dof for the level of +-4 SE times the SE over independent seeds of the time averages (t = 6...t_end: no batch-size assumption). Without the background pressure the runs go unstable at t ~ 7 (|v| check fails); with the old mirror wall rule the wall stress is ~8 % high; a G_p off by 10 % moves the Hookean u_c by 5 %.",
            run: steady_state::to_steady_state,
        },
        Case {
            name: "coupled_steady_couette_convention",
            requirement: "In steady Couette flow at small Wi (0.02) the polymer stress shall be uniform across the channel and the total wall shear stress shall equal beta + (1 - beta) C_true/C_used (C_true = (M^2-1)/3 b/(b+5), C_used = 1 for stress_scale \"dumbbell\", C_true for \"zero_shear\"), for Hookean M = 2, 3, 5 and FENE b = 10 M = 2, 3 under both scales (1-D), and for Hookean M = 3 (dumbbell scale, Wi = 0.05) in SPH.",
            reference: "METHOD.md §1.3, §7.6: eta_p0 = G_p lambda_H C_true, so the wall stress is beta + (1-beta) C_true for the dumbbell scale and exactly 1 for the zero_shear scale. (METHOD §1.3 writes the ratio as C_used/C_true; with C_used the factor inside G_p the correct ratio is C_true/C_used, which is what its two explicit values say.)",
            tolerance: "4 SE of the variance-reduced wall stress (each run carries rest-state twin fields with the same noise, subtracted per field: the O(1) equilibrium fluctuation cancels, SE drops from O(1) to O(Wi)) + semi-implicit stationary bias (dt_hat/2 relative) + FENE shear thinning (Wi lambda_1)^2 relative (< 0.5%). SPH: + 2 x the committed SPH_WALL_REL = 1.5e-3 (Newtonian steady wall-stress error measured once, 1.10e-3 at 10 and 20 across; re-measured each run against that ceiling) scaled by the wall stress. Uniformity: 4 paired SE + 1e-3 relative (1-D; runs end 10 lambda_1 after the start-up, where the exact Oldroyd-B start-up memory in the profile is <= 4.8e-5 relative; at 6 lambda_1 it was 2.6e-3 and failed the full tier), + a committed 1 % of eta_p (SPH); |u - y| <= (tau spread)/beta. The dumbbell and zero_shear values differ by factors 8/3 ... 8 (Hookean M = 3, 5) and 0.7 vs 1 (FENE M = 2): all far outside the few-% tolerance, as is a doubled G_p.",
            run: steady::convention,
        },
        Case {
            name: "coupled_bcf_rule",
            requirement: "The BCF rule shall hold in the coupled solvers: at rest all points' configuration fields stay bitwise identical (1-D cells, and SPH particles to round-off) and tau_p fluctuates about zero with std G_p sqrt((M-1) Var1/N_f) (Var1 = 1 Hookean, b/(b-2) FENE), identically at every point; in SPH Couette the particles of one row carry fields equal to round-off.",
            reference: "METHOD.md §2.2 (shared Wiener table, identical initial fields) and §3.3 (equilibrium std); Var1 from analytic::fene_equilibrium::var_fqxqy (= b/(b-2)).",
            tolerance: "Bitwise equality (0 differing cells; u, kappa exactly 0) for the 1-D rest state; 1e-12 relative for SPH at rest and 1e-8 within SPH Couette rows (round-off amplified by the step count). Std over 64 samples 3 lambda_1 apart: 4/sqrt(2(K-1)) = 36% relative + the exact semi-implicit stationary bias; means within 4 SE. A halved noise amplitude quarters the std and drives tau_xx to -0.75 G_p: caught.",
            run: bcf::rule,
        },
        Case {
            name: "coupled_molecular_information",
            requirement: "Channel runs with [observables] molecular = true shall produce stretch, orientation angle and thickness for M = 2, 3, 5, 10 (Hookean and FENE b = 10 chains, start-up Couette (0.1, 1, 0.1)) equal, paired (same seed), to the homogeneous driver advanced along each replayed point's own local rate history (1-D centre and wall cells; SPH two particles), and satisfying the known limits: Hookean thickness stays at sqrt(<Q^2>/3 (M^2-1)/(6M)), steady Hookean dumbbell tan 2 chi = 1/Wi_local, FENE equilibrium stretch and thickness at t = 0, FENE thickness not above equilibrium and (M >= 3) stretch significantly above it in shear, and the angle decreasing with M.",
            reference: "METHOD.md §5 (Hookean <G_yy> has no flow term; steady dumbbell <QQ> = [[1+2Wi^2, Wi],[Wi, 1]]; equilibrium stretch sqrt(3/((M-1)(b+5)))).",
            tolerance: "Paired replay: |coupled - homogeneous| <= 1e-9 (same initial fields, Wiener tables and step constants, so round-off only; measured 0, bitwise, 2026-12-15; a missing Wi factor in kappa or dt_hat, a stale kappa or observables of the wrong point differ by >= 1e-3); this replaces the by-construction checks stretch < 1 and |Q_i| < sqrt(b). Limits: 4 SE of each estimate (SEs of the observables module, delta method), + 2e-3 relative SI bias on the Hookean thickness, + 2x the remaining homogeneous start-up transient of the angle. 4 SE is <= 20% of the thickness and <= 15% of the equilibrium stretch at the quick N_f = 200, so a factor-2 error in the gyration tensor (thickness x1.41) or the contour length (stretch x2), or an orientation computed from <QQ> without the flow (45 deg instead of 22.5 deg), fails.",
            run: molecular::molecular,
        },
        Case {
            name: "channel_newtonian_parser",
            requirement: "Newtonian start-up Couette and Poiseuille flow (Re = 1, 20 across), written as scene text and run through the scene parser with solver = \"channel_1d\" and \"sph\", with no polymer (beta = 1) and with a Hookean polymer of vanishing G_p (beta = 0.999999, Wi = 1, N_f = 8), shall match the exact series at t = 0.05, 0.1, 0.2, 0.4, 1 and give the steady wall shear stress (Couette eta = 1; Poiseuille f/2 = 4) within committed ceilings that a 3 % viscosity error exceeds.",
            reference: "analytic::newtonian (exact Fourier series, eta0 = 1; unit-tested against the PDE); steady wall stress by the force balance.",
            tolerance: "Committed constants, measured once (2026-12-15, this setting, 2 threads) and set at 1.5-2x: max |u - series| over the sample times and profile points (1-D nodes, SPH row bins) <= 2.0e-3 (1-D Couette, measured 1.22e-3), 3.0e-4 (1-D Poiseuille, 1.57e-4), 2.0e-3 (SPH Couette, 9.1e-4), 1.0e-3 (SPH Poiseuille, 4.7e-4); steady wall stress error <= 2.0e-4 (1-D Couette, 1.04e-4), 3.0e-4 (1-D Poiseuille, 1.69e-4), 2.5e-3 (SPH Couette, 1.34e-3), 1.0e-3 (SPH Poiseuille, 4.9e-6; 0.159 with Morris's per-pair linear wall extension, whose first rows ran 2-4 % fast). A 3 % viscosity error (eta_s mapping, Morris or 1-D viscous term) moves u at the same points by 7.1e-3 (Couette transient) / 2.9e-2 (Poiseuille) = 3.6x / 5.8-97x the ceilings (checked: signal >= 2 x ceiling) and the Couette steady wall stress by 0.03 = 12-150x its ceilings; a body force off by 3 % moves Poiseuille u by 0.03.",
            run: newtonian::parser,
        },
        Case {
            name: "coupled_poiseuille_se_coverage",
            requirement: "The per-run standard error of the 1-D solver's start-up Poiseuille centreline velocity (Hookean dumbbells, (Re, Wi, beta) = (1, 0.5, 0.5), 16 cells, N_f = 64) shall be calibrated: over 100 seeds the fraction with |u_c - Waters-King| <= 2 SE lies in 0.90-0.99 at t = 0.5 and 1, and the spread over seeds equals the RMS per-run SE.",
            reference: "analytic::waters_king::WatersKing::new(1, 0.5, 0.5).velocity(0.5, t) (METHOD.md §7.5); the per-run SE is the closed-loop (flow-variability-including) delta-method SE of coverage.rs, computed from the per-field stresses of the run itself.",
            tolerance: "Coverage fraction in [0.90, 0.99] per time (binomial SD 0.021 around 0.954 for 100 seeds); sd over seeds / RMS per-run SE = 1 within 4/sqrt(2(R-1)) = 0.28; seed mean within 4 SE of Waters-King (covers the O(1/N_f) Jensen bias of the random polymer viscosity, measured +0.012/+0.022 = 1.6/1.7 SE at t = 0.5/1). Measured once (2026-12-15, 100 seeds, 2 threads): closed-loop SE coverage 0.92/0.91, sd/RMS SE 1.07/1.07; the conditional (fixed-flow-history) SE, the analogue of the profile *_se columns, gives coverage 0.94/0.94 but sd/RMS SE 0.98/0.79: it over-states the velocity SE by up to 27 % at t = 1 because the polymer stress responds to the shared velocity fluctuation like an added viscosity and damps it.",
            run: coverage::poiseuille_velocity,
        },
        Case {
            name: "coupled_substeps_trade",
            requirement: "Multi-rate stepping ([polymer] substeps = n) shall converge to the n = 1 solution as O(n dt): in Hookean start-up Couette (0.1, 1, 0.1) on the 1-D solver the error against n = 1 (same seeds) for n = 5, 10, 20, 50, 100 shall have a fitted order 1, and one SPH point (n = 20) shall follow the same law; the error and wall-time trade is reported.",
            reference: "First-order coupling error of the lagged stress (coupling.rs: tau_p refreshed every n steps, kappa averaged over the interval; METHOD.md §4.7).",
            tolerance: "Fitted log-log slope 1 +- 0.25 and its 95% CI containing 1; each error resolved at >= 3 SE (quick: 24 seeds x N_f = 1000, 12 cells; full: 64 seeds x N_f = 2000, 20 cells, where 24 seeds resolved n = 5 at only 2.9 SE); the lag coefficient D_n/dt_Q at n = 100 within 25 % + k SE of the committed -0.527 (measured 2026-12-15, quick tier; k: Student-t at 23 dof, +-4 SE level), so a lag that grows or shrinks cannot move its own reference; SPH (n = 20, 16 seeds x N_f = 400) within a factor 2 (+ k SE relative to the committed prediction, in log space) of the committed law at its dt_Q, so a vanishing SPH lag fails. A zeroth-order error (e.g. kappa not averaged, or a stale kappa_begin) gives slope ~0; a missing interval factor in dt_hat gives O(1) errors at every n.",
            run: substeps::trade,
        },
        Case {
            name: "coupled_solvent_viscous_limit",
            requirement: "SPH channel runs with [sph] viscous_limit = \"solvent\" (viscous time-step limit 0.125 h^2 rho_0/eta_v with eta_v = eta_s + G_p (M-1) dt_Q instead of the total eta_0) shall be stable and agree with the total-viscosity rule's run at the same polymer step: start-up Couette of Hookean dumbbells (Re, Wi, beta) = (0.1, 1, 0.1), 20 across, u at y = 0.25, 0.5, 0.75 and tau_p,xy(0.5) at every output time (quick: N_f = 200, t <= 1; full: N_f = 1000, t <= 5).",
            reference: "The same scene under the default total-viscosity rule (METHOD.md §4.5) with substeps = n and the same dt_Q = n dt_T (identical initial fields, Wiener tables and polymer step count), and the Oldroyd-B series in the figure.",
            tolerance: "Committed constants (2x the one-time measurement of 2026-12-15, 2 threads; never from the run judged): max |u_S - u_T| <= 3.2e-3 U (measured 1.59e-3 quick and full, at t <= 0.1 where the start-up shear wave is sharp), max |tau_S - tau_T| <= 7.5e-3 (measured 3.76e-3 quick, 2.48e-3 full); the large-step run's largest bin-averaged |v| <= 1e-3 U sqrt(2000/N_f) (the steady-state case's bound; measured 2.3e-4); the rule gives >= 9x fewer flow steps here (eta_0/eta_s = 10 less the polymer term; measured 10). The runs share noise, initial fields and polymer step count, so the difference is the flow solver's O(dt) time error, not statistics: the bounds are 1/8 (u) and 1/20 (tau) of the statistical error of one such run against the Oldroyd-B series at N_f = 1000 (1.3e-2 in u, 5.5e-2 SE in tau_p). The rule keeps a margin: the same scene (N_f = 1000, substeps 1) runs stably at 3x the CFL limit (dt = 1.19e-3, 3.8x the solvent rule) and is stopped by the stability monitor at 4x (1.58e-3, |v| = 0.11 U at t = 0.05), i.e. the real limit is set by the solvent and the sound speed, 38-51x above the total rule.",
            run: viscous_limit::solvent_limit,
        },
        Case {
            name: "paper_fene_chains",
            requirement: "The paper's start-up channel flows (Xu & Yu 2016; METHOD.md §6.1), Couette and Poiseuille at (Re, Wi, beta) = (0.1, 1, 0.1), FENE dumbbells b = 10 and 50 and FENE chains M = 3, 5, 10 (b = 50 per spring), computed by SPH (16 across, N_f = 500 with the Hookean control variate, solvent viscous limit, dt_Q <= 2e-3, t <= 3) shall agree with a converged 1-D reference at every comparison time t = 0.25 ... 3: u at the probes (Couette 0.25, 0.5, 0.75; Poiseuille 0.5, 0.25) and tau_p,xy at y = 0.5 / 0.25; the reference's error bars (2 SE) shall be smaller than the figures' symbols (<= 0.015 U and <= 1.5 % of max |tau_p,xy|). The report gives the histories, profiles at t = 0.5, 1, 2, 3, the molecular observables (stretch, orientation angle, thickness) vs t and across the channel with all M in one figure each, the FENE-free Oldroyd-B/Rouse curve for contrast, and each run's cost and accuracy. Quick tier: 12 across, N_f = 50, FENE b = 50 M = 2, 3, t <= 0.5.",
            reference: "The 1-D channel solver (channel1d.rs, verified against the Oldroyd-B and Waters-King series and paired with SPH in coupled_fene_sph_vs_1d): same resolution, N_f, control and dt_Q bound, the mean of R independent seeds (2..R+1, none shared with the SPH run; R = 160 for dumbbells, 32 for M = 3, 8 for M = 5, 10, set once from the error bars measured with 8 seeds), SE over the seeds.",
            tolerance: "Per comparison: 2 x (the committed Newtonian start-up bounds of both solvers at this resolution, window from t = beta * 0.25; re-measured each run against the ceilings) x max(1, |u|) for u (+ SPH's div(tau_p) bound, 1 % of the polymer share in Poiseuille), and 2 (1 - beta) C_true (eps_kappa SPH + eps_kappa 1-D) for tau_p, as in coupled_fene_sph_vs_1d; plus k sqrt(SD^2 + SE_ref^2) with k the Student-t factor at R - 1 dof for +-4 normal SE, SD the single-run SD (u: the 1-D seeds' SD at the same setting; tau_p: the SPH run's own per-field SE). Error-bar bounds committed (a symbol is ~1.5 % of the plot height). A wrong G_p, b or a missing control correction moves tau_p by O(G_p) and u by O(0.1), far outside.",
            run: paper::fene_chains,
        },
    ]
}
