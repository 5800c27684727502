//! Polymer core: variance reduction by control variates (`polymer.variance_reduction`).
//! The test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: Hookean + Hookean control equals the exact Rouse moments to round-off; FENE
/// b = 50 with the Hookean control matches Fokker–Planck within 4 (corrected) SE; variance
/// reduced ≥ 20× (FENE, Wi = 1, 0.5 ≤ t ≤ 3), ≥ 10× (steady state), ≥ 10× (equilibrium control,
/// Hookean, Wi = 0.1); ±2 SE coverage in 0.90–0.99 over 400 replicas with each control.
/// Reference and tolerances: see the case definition.
#[test]
fn polymer_control_variates() {
    chainsph::verify::assert_case("polymer_control_variates");
}

/// Requirement: in coupled SPH start-up flows (Poiseuille, Hookean, equilibrium control;
/// Couette, FENE b = 50, Hookean control) the seed-to-seed variance of the centreline velocity
/// at equal N_f over 8 seeds is unchanged by the uniform equilibrium correction and reduced
/// ≥ 3× by the Hookean control. Reference and tolerances: see the case definition.
#[test]
fn polymer_control_variates_sph() {
    chainsph::verify::assert_case("polymer_control_variates_sph");
}

/// Requirement: the FENE equilibrium control variate's time-discrete bias of τ_xx, τ_yy (it
/// subtracts the continuum mean (M − 1)**I**) stays within its committed bound where the
/// suite uses it (b = 50 dumbbells, semi-implicit Δt = 0.01: |B| ≤ 4e-3 n k T per spring) and
/// at Δt = 0.05, 0.1 where it is resolved; N1 unbiased.
/// Reference: equipartition ⟨f**QQ**⟩ = **I**. Tolerance: the committed bound + 4 SE.
#[test]
fn polymer_equilibrium_control_bias() {
    chainsph::verify::assert_case("polymer_equilibrium_control_bias");
}
