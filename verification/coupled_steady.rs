//! Coupled method: steady Couette flow and the stress-scale convention. Runs one
//! `chainsph::verify` case at the quick tier (see `src/verify/coupled_cases`).

/// Requirement: in steady Couette at small Wi, τ_p is uniform and the wall shear stress is
/// β + (1 − β) C_true/C_used ("dumbbell": β + (1 − β) C_true; "zero_shear": 1), 1-D for
/// Hookean M = 2, 3, 5 and FENE b = 10 M = 2, 3, SPH for Hookean M = 3. Reference: METHOD.md
/// §1.3, §7.6. Tolerance: 4 SE of the variance-reduced (rest-twin control variate) wall
/// stress + the semi-implicit bias and FENE thinning bounds; the conventions differ by far more.
#[test]
fn coupled_steady_couette_convention() {
    chainsph::verify::assert_case("coupled_steady_couette_convention");
}

/// Requirement: start-up Poiseuille (Hookean and FENE b = 50 dumbbells) in SPH runs to steady
/// state without transverse motion (|v| ≤ 1e-3 U Hookean, 1e-3 U·√(2000/N_f) FENE), with the centreline velocity and the wall
/// stress of the exact / 1-D steady state within 1 % + 4 SE (Student-t, seeds).
#[test]
fn coupled_channel_steady_state() {
    chainsph::verify::assert_case("coupled_channel_steady_state");
}

/// One-time measurement behind `steady_state::v_limit` (the |v| bound's N_f^{-1/2} law):
/// `cargo test --release --test coupled_steady v_noise_law -- --ignored --nocapture`.
#[test]
#[ignore = "one-time measurement (minutes): the noise law behind v_limit"]
fn v_noise_law() {
    for l in chainsph::verify::coupled_cases::measure_v_noise_law(true, &[100, 400]) {
        println!("{l}");
    }
}
