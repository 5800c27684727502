//! Polymer core: homogeneous start-up of simple shear against exact and reference solutions.
//! Each test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: Hookean dumbbells and Rouse chains (M = 2, 3, 5, 10) in start-up shear at
/// Wi = 1 and 10 give τ_xy(t) and N1(t) of the exact Rouse solution at every output time.
/// Reference: `analytic::rouse::startup_shear` (exact, METHOD.md §7.2). Tolerance: 4 SE
/// plus the semi-implicit scheme's O(Δt) bias, computed exactly from the Rouse-mode
/// recursion of the discrete scheme (Δt chosen so that it is ≪ 4 SE).
#[test]
fn polymer_hookean_startup() {
    chainsph::verify::assert_case("polymer_hookean_startup");
}

/// Requirement: FENE dumbbells (b = 50) in start-up shear at Wi = 1 and 10 match the
/// Fokker–Planck reference at every output time and resolve the Wi = 10 overshoot.
/// Reference: `reference_data/fene_dumbbell_startup_b50_wi{1,10}.csv` (deterministic, ~1e-7).
/// Tolerance: 4 SE plus a Richardson bound 2(|D| + 2 SE_D) on the semi-implicit Δt bias from
/// a coupled Δt/Δt/2 run (the bias itself is not known in closed form for FENE).
#[test]
fn polymer_fene_startup() {
    chainsph::verify::assert_case("polymer_fene_startup");
}
