//! Coupled method: FENE dumbbells and chains, where no analytic solution exists. Each test
//! runs one `chainsph::verify` case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: for FENE dumbbells (b = 10, 50) and chains (M = 3, 5) in start-up Couette and
/// Poiseuille, SPH agrees with the 1-D channel solver run with the same N_f, seeds, Δt and
/// substeps. Reference: the 1-D solver (an independent discretisation). Tolerance: 2 × the two
/// solvers' Newtonian errors + 4 SE of the *paired* difference (shared noise streams: per-field
/// differences for τ_p, per-seed differences for u).
#[test]
fn coupled_fene_sph_vs_1d() {
    chainsph::verify::assert_case("coupled_fene_sph_vs_1d");
}

/// Requirement: the 1-D solver's steady Couette core stress equals the homogeneous-shear
/// driver's at the local rate Wi (τ_p,xy/G_p and N1/G_p vs n k T). Reference:
/// `run::homogeneous`. Tolerance: 4 SE of the per-field paired difference + a derived bound
/// on the decaying start-up memory.
#[test]
fn coupled_fene_core_vs_homogeneous() {
    chainsph::verify::assert_case("coupled_fene_core_vs_homogeneous");
}

/// Requirement: the paper's start-up channel flows of FENE dumbbells and chains, SPH with the
/// Hookean control against a converged 1-D reference (independent seeds), with the
/// molecular observables and profiles. Reference: the 1-D solver. Tolerance: 2 × the two
/// solvers' committed Newtonian errors + k·√(SD² + SE_ref²) (Student-t at the reference's dof, ±4 SE level).
#[test]
fn paper_fene_chains() {
    chainsph::verify::assert_case("paper_fene_chains");
}
