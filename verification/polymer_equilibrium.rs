//! Polymer core: equilibrium sampling and the stationary distribution of the integrator.
//! Each test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: the initial fields are exact equilibrium samples (⟨Q·Q⟩ = 3 or 3b/(b+5) per
/// spring, τ_p = 0, spring-length law) for Hookean and FENE b = 10, 50, M = 2 and 4.
/// Reference: Q ~ N(0, I); FENE Q²/b ~ Beta(3/2, b/2+1) (`analytic::fene_equilibrium`).
/// Tolerance: 4 standard errors on the moments (false-alarm rate 6e-5 per check); KS
/// p > 0.001 at a fixed seed.
#[test]
fn polymer_equilibrium_sampling() {
    chainsph::verify::assert_case("polymer_equilibrium_sampling");
}

/// Requirement: 3 λ_H of trapezoidal evolution with no flow (Δt = 0.01) keeps the
/// equilibrium distribution. Reference: the same exact law. Tolerance: 4 SE plus the
/// trapezoidal O(Δt²) bias allowance on ⟨Q²⟩ (0 for Hookean, where the scheme is exactly
/// stationary; 4e-4 for FENE, scaled from METHOD.md §3.3); KS p > 0.001.
#[test]
fn polymer_equilibrium_evolved() {
    chainsph::verify::assert_case("polymer_equilibrium_evolved");
}

/// Exact fact: the connector-noise matrix B is a factor of the Rouse matrix, B·Bᵀ = A
/// (METHOD.md §2.1: ⟨ΔBᵢΔBⱼᵀ⟩ = Aᵢⱼ Δt/2 · I), for M = 2 … 40.
#[test]
fn noise_matrix_factorises_the_rouse_matrix() {
    for beads in 2..=40usize {
        let ch = chainsph::polymer::Chain::new(beads);
        let a = ch.rouse_matrix();
        let bm = ch.noise_matrix();
        let n = beads - 1;
        for i in 0..n {
            for j in 0..n {
                let bbt: f64 = (0..n).map(|k| bm[i][k] * bm[j][k]).sum();
                assert!(
                    (bbt - a[i][j]).abs() < 1e-13,
                    "M={beads} ({i},{j}): {bbt} vs {}",
                    a[i][j]
                );
            }
        }
    }
}
