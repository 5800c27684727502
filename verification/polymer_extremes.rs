//! Polymer core: extreme parameters (strong flow, long chains, limits, Δt range).
//! Each test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: FENE b = 2, Wi = 1000, Δt = 0.1: semi-implicit keeps every |Q| < √b with
/// finite stress at every step; explicit Euler stays valid or stops with an over-extension
/// error naming step, field, spring and |Q|/√b, never writing NaN. Reference: the FENE bound.
/// Tolerance: exact (these are invariants, not estimates).
#[test]
fn polymer_extreme_strong_flow() {
    chainsph::verify::assert_case("polymer_extreme_strong_flow");
}

/// Requirement: Hookean chains with M = 20 and 30 run and match the exact Rouse start-up
/// stresses. Reference: `analytic::rouse`. Tolerance: 4 SE plus the exact discrete Δt bias.
#[test]
fn polymer_long_chains() {
    chainsph::verify::assert_case("polymer_long_chains");
}

/// Requirement: b = 1000 reproduces the Hookean solution and Wi = 0.01 the linear limit.
/// Reference: `analytic::rouse`, η_p0 = b/(b+5). Tolerance: 4 SE + exact Δt bias + 1 %
/// finite-extensibility allowance (b = 1000) or 1 % nonlinearity/Δt allowance (FENE Wi = 0.01).
#[test]
fn polymer_hookean_and_linear_limits() {
    chainsph::verify::assert_case("polymer_hookean_and_linear_limits");
}

/// Requirement: Δt from 1e-5 to 0.5 λ_H runs without error (semi-implicit), finite stress,
/// |Q| < √b. Reference: none (robustness). Tolerance: exact.
#[test]
fn polymer_dt_range() {
    chainsph::verify::assert_case("polymer_dt_range");
}
