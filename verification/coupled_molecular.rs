//! Coupled method: molecular information (stretch, orientation angle, thickness). Runs one
//! `chainsph::verify` case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: `[observables] molecular = true` channel runs produce stretch, angle and
/// thickness for M = 2, 3, 5, 10 that satisfy the known limits (Hookean thickness at
/// equilibrium, steady dumbbell tan 2χ = 1/Wi_local, FENE stretch < 1, equilibrium values at
/// t = 0). Reference: METHOD.md §5. Tolerance: 4 SE of each estimate plus stated bias and
/// transient allowances; the one-sided limits are strict.
#[test]
fn coupled_molecular_information() {
    chainsph::verify::assert_case("coupled_molecular_information");
}
