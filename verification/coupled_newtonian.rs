//! Fixed-threshold Newtonian channel flows through the scene parser, both channel solvers
//! (issue 10, item 3). The case is defined in `src/verify/coupled_cases/newtonian.rs`.

/// Requirement: Newtonian start-up Couette and Poiseuille (Re = 1, 20 across), as scene text,
/// for `solver = "channel_1d"` and `"sph"`, with no polymer and with a polymer of vanishing
/// G_p (β = 0.999999), match the exact series and the steady wall stress within committed
/// ceilings. Reference: `analytic::newtonian`. Tolerance: committed constants (measured once,
/// ≈ 1.5–2× margin) that a 3 % viscosity error exceeds (checked in the case).
#[test]
fn channel_newtonian_parser() {
    chainsph::verify::assert_case("channel_newtonian_parser");
}
