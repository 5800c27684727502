//! Polymer core: statistical error versus ensemble size, and calibration of the reported SE.
//! The test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: RMS error over 400 independent replicas falls as N_f^(−1/2) (fitted slope in
/// [−0.6, −0.4] over N_f = 100…6400), and |error| < 2 SE in 90–99 % of replicas.
/// Reference: the exact mean of the semi-implicit scheme (Hookean dumbbell, start-up shear,
/// Rouse-mode recursion), so the Δt bias does not enter. Tolerance: the slope band of the
/// issue; the coverage band is ±4 binomial SDs around the nominal 95.4 %.
#[test]
fn polymer_ensemble_size() {
    chainsph::verify::assert_case("polymer_ensemble_size");
}
