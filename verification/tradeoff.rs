//! Speed–accuracy trade-off cases (quick tier). The full grids, their CSV tables, the
//! error-vs-cost figures with the Pareto front and the cheapest settings for 1 % and 0.1 %
//! are written by `chainsph verify --tier full --case tradeoff_homogeneous_fene
//! tradeoff_couette_hookean`. No check here depends on wall time (which is only reported).

/// Requirement: for FENE dumbbells (b = 50) in start-up shear at Wi = 1, the RMS error of
/// τ_xy(t) relative to the steady value, with its SE and the wall time, over a grid
/// Δt × N_f × integrator (quick: {0.1, 0.02, 0.005} × {1e3, 6.4e4} × {euler, trapezoidal});
/// the error must fall with N_f and the finest trapezoidal setting must sit at its
/// statistical floor.
/// Reference: `reference_data/fene_dumbbell_startup_b50_wi1.csv`, a deterministic
/// Fokker–Planck solution accurate to ~1e-7.
/// Tolerances: error ≤ 3 × the noise floor RMS_t(SE)/τ_ss for the finest trapezoidal setting
/// (a bias-free run exceeds it with probability < 0.3 % even if the output times were fully
/// correlated); the pooled decrease E(N_f min) − E(N_f max) over all (Δt, integrator) pairs
/// at least 2 of its SEs (jackknife over 20 batches of fields, pooled because one RMS error has
/// few effective samples); the noise-floor ratio = √(N_f ratio) within 10 %.
#[test]
fn tradeoff_homogeneous_fene() {
    chainsph::verify::assert_case("tradeoff_homogeneous_fene");
}

/// Requirement: for start-up Couette of Hookean dumbbells at (Re, Wi, β) = (0.1, 1, 0.1),
/// the error (RMS of u at y = 0.25/0.5/0.75 plus RMS of τ_p,xy(0.5) over the output times)
/// with its SE and the wall time over a grid solver × resolution × N_f × substeps (quick:
/// channel_1d at 10 and 20 across and one SPH point, to t = 1); the error must fall with N_f.
/// Reference: the exact Oldroyd-B start-up series (`analytic::oldroyd_couette`, 600 terms),
/// itself checked against an independent table in `verification/analytic_series.rs`.
/// Tolerances: SE over 4 independent replicas (seeds); the best a-priori channel_1d setting's
/// error ≤ 3 × (its τ_p noise floor + SE) + 4 × the change of error when the resolution is
/// halved (an O(h²) Richardson-type allowance); the pooled decrease with N_f ≥ 2 SE.
#[test]
fn tradeoff_couette_hookean() {
    chainsph::verify::assert_case("tradeoff_couette_hookean");
}

/// Requirement: for start-up Couette of FENE dumbbells (b = 50) at (Re, Wi, β) = (0.1, 1, 0.1)
/// to t = 1, the error against the converged reference and the wall time over a grid
/// solver × resolution × N_f × substeps × variance reduction (none / Hookean control); the
/// Hookean control must lower the error beyond 2 SE (pooled over the paired settings), the
/// error must fall with N_f without it, and the best a-priori setting must be within its noise
/// (plus a resolution allowance) of the reference. The headline reports the cheapest setting
/// reaching 1 % (error + 2 SE) and its wall time.
/// Reference: `reference_data/fene_couette_b50_re0.1_wi1_beta0.1.csv` (converged 1-D run).
#[test]
fn tradeoff_couette_fene() {
    chainsph::verify::assert_case("tradeoff_couette_fene");
}
