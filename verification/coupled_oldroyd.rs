//! Coupled method: start-up channel flows of Hookean models against the exact Oldroyd-B
//! solutions. Each test runs one `chainsph::verify` case at the quick tier (see
//! `src/verify/coupled_cases`).

/// Requirement: start-up Couette of Hookean dumbbells reproduces the Oldroyd-B series (u at
/// y = 0.25, 0.5, 0.75; τ_p,xy at 0.5; 0 < t ≤ 5) at (Re, Wi, β) = (0.1, 1, 0.1), (0.1, 1, 0.5),
/// including a positive velocity overshoot of the series' size, for the 1-D solver and SPH.
/// Reference: `OldroydCouette::single_mode` (METHOD.md §7.4). Tolerance: 2 × the solver's
/// measured Newtonian start-up error at the same resolution and Re + 4 SE over replicas —
/// small enough that a doubled G_p, a flipped ∇·τ_p or a halved noise amplitude fails.
#[test]
fn coupled_hookean_couette() {
    chainsph::verify::assert_case("coupled_hookean_couette");
}

/// Requirement: start-up Poiseuille of Hookean dumbbells reproduces the Waters–King
/// centreline velocity (and τ_p,xy at y = 0.25), overshoot included. Reference:
/// `analytic::waters_king` (METHOD.md §7.5). Tolerance: 2 × the Newtonian Poiseuille
/// error + 4 SE over 24 replicas (u_c is very noisy per run: random polymer viscosity).
#[test]
fn coupled_hookean_poiseuille() {
    chainsph::verify::assert_case("coupled_hookean_poiseuille");
}

/// Requirement: start-up Couette of Hookean M = 3 Rouse chains reproduces the multi-mode
/// series of the matching convention, for stress_scale "dumbbell" and "zero_shear".
/// Reference: `OldroydCouette::rouse_chain` (METHOD.md §1.3, §7.4). Tolerance: as above,
/// τ bound × C_true/C_used; the conventions differ by 8/3 in G_p, far outside it.
#[test]
fn coupled_rouse_couette() {
    chainsph::verify::assert_case("coupled_rouse_couette");
}
