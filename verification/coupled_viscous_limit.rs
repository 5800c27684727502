//! Coupled method: the solvent viscous time-step limit (`[sph] viscous_limit = "solvent"`).
//! Runs one `chainsph::verify` case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: SPH start-up Couette of Hookean dumbbells (0.1, 1, 0.1) at 20 across run with
/// the solvent rule's ~9x larger step stays stable and agrees with the total rule's run at the
/// same polymer step (paired noise) within committed bounds on u and tau_p,xy. Reference: the
/// total-viscosity rule of METHOD.md §4.5.
#[test]
fn coupled_solvent_viscous_limit() {
    chainsph::verify::assert_case("coupled_solvent_viscous_limit");
}
