//! Coupled method: the Brownian-configuration-field rules in the coupled solvers. Runs one
//! `chainsph::verify` case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: at rest all points' fields stay bitwise identical (1-D; SPH to round-off) and
/// τ_p fluctuates about 0 with std G_p √((M − 1) Var₁/N_f) identically everywhere; in SPH
/// Couette the particles of one row agree to round-off. Reference: METHOD.md §2.2, §3.3.
/// Tolerance: bitwise / 1e-12 / 1e-8; the std within 4 SE of a 64-sample std (36%) plus the
/// exact semi-implicit stationary bias — a halved noise amplitude (std/4) fails.
#[test]
fn coupled_bcf_rule() {
    chainsph::verify::assert_case("coupled_bcf_rule");
}
