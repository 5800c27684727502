//! Coupled method: multi-rate stepping (`[polymer] substeps`). Runs one `chainsph::verify`
//! case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: the error of substeps = n against n = 1 (same seeds) in Hookean start-up
/// Couette falls as O(n Δt) (1-D, n = 5…100; one SPH point at n = 20), with the wall-time
/// trade reported. Reference: the first-order lagged-stress coupling of `coupling.rs`.
/// Tolerance: fitted order 1 ± 0.25 with its 95% CI containing 1, every error resolved at
/// ≥ 3 SE; a zeroth-order coupling error would give order ~0.
#[test]
fn coupled_substeps_trade() {
    chainsph::verify::assert_case("coupled_substeps_trade");
}
