//! The transverse (`y`) components of the SPH momentum equation and its pressure term
//! against exact references (METHOD.md §4.2, §4.4, §4.6). The plane channel flows of
//! `sph_newtonian_channel.rs` have `v_y ≈ 0` and a uniform pressure, so they cannot see an
//! error in the `y` pressure, `y` viscous or normal polymer stress terms; these three cases
//! can (each shown by a deliberate mutation, see `src/verify/sph_2d_cases.rs`). All are
//! deterministic Newtonian runs in the Poiseuille channel (both walls at rest) with the
//! body force replaced (`SphSystem::set_body_force`); one definition with the report: the
//! verification cases named below.

/// Requirement: a channel at rest under a uniform gravity `(0, −g)` (`Re = 1`, `g = 8`,
/// from uniform density, run to `t = 1.5`) shall relax to hydrostatic equilibrium.
///
/// Reference: for the linear EOS `p = c²(ρ − ρ₀)`, `dp/dy = −ρ g` gives
/// `ρ = A e^{−gy/c²}` with `A` from mass conservation (exact, `hydrostatic_pressure`).
/// Compared at 10 and 20 across (full tier 40): the interior slope of the row-mean pressure
/// (least squares over the rows one kernel support from both walls, adjacent rows averaged to
/// remove the row-alternating pressure that the symmetric SPH gradient cannot see), the
/// pressure difference between the first and last row pairs, and the residual speed.
///
/// Tolerance: committed per-resolution ceilings, 1.3× the values measured 2026-12-24 at these
/// settings (slope error 3.56e-3 / 1.80e-3 relative at 10 / 20 across, falling with `Δx`
/// as checked; wall-to-wall 5.8e-3 / 5.6e-3, a resolution-independent near-wall offset held by
/// the ceiling 7.9e-3; residual `|v|` ≤ 2e-5 U, 2× measured). A 5 % error in the `y` pressure
/// term shifts the slope by −4.8 %; a wrong pressure form (`2 p_a/ρ_a²`) leaves the interior
/// without a pressure force.
#[test]
fn hydrostatic_balance() {
    chainsph::verify::assert_case("sph_hydrostatic_balance");
}

/// Requirement: the slowest even Stokes eigenmode of the no-slip channel, periodic with
/// `L_x = 1` (`k = 2π`), started at amplitude `10⁻³ U` with its pressure (`Re = 20`), shall
/// decay at `σ = ν(k² + m²)`, `k tanh(k/2) = −m tan(m/2)`, `m = 4.358`, `σ = 2.923`.
///
/// Reference: `chainsph::analytic::stokes_mode` (unit-tested: BCs to 1e-12, root residual,
/// Rayleigh quotient `= k² + m²`). The amplitude is the projection of both velocity components
/// on the mode; `σ_SPH` is the least-squares slope of `ln a(t)` over `t ∈ [0.05, 0.7]` (two
/// e-folds). Advection is negligible (mode Reynolds number `ρ₀A/(ηk) = 3·10⁻³`, and the
/// quadratic terms project on wavenumbers 0 and `2k`, not on the mode); compressibility enters
/// at `O((σ/ck)²)`, `σ/ck = 0.047`.
///
/// Tolerance: `|σ_SPH/σ − 1|` below 1.3× the values measured 2026-12-24: −1.62e-2 at 20
/// across, −2.80e-3 at 40 across (full tier: +2.9e-4 at 80, ceiling 1e-3); the error must not
/// grow with resolution. A 5 % error in the `y` viscous term raises `σ` by
/// `0.05 D_v/D = 3.4 %` (`D_v/D = 0.675`, the share of the dissipation in `v`).
#[test]
fn stokes_mode_decay() {
    chainsph::verify::assert_case("sph_stokes_mode_decay");
}

/// Requirement: a channel at rest (`Re = 1`) with a prescribed polymer stress `τ_yy = 8y`
/// (`τ_xx = τ_xy = 0`, written at every fluid particle before each step, walls by linear
/// extrapolation, no polymer solver) shall relax to `dp/dy = dτ_yy/dy`.
///
/// Reference: at rest `∇·(−pI + τ) = 0`, so `p − τ_yy` is uniform (exact). Same measurement
/// as the hydrostatic case.
///
/// Tolerance: committed per-resolution ceilings, 1.3× the values measured 2026-12-24 (slope
/// error 1.99e-3 / 3.76e-4 at 10 / 20 across, falling with `Δx`; wall-to-wall ≤ 7.9e-3,
/// measured 5.2e-3 / 6.2e-3; residual `|v|` ≤ 2e-5 U). A sign error of `τ_yy` in the `y`
/// momentum equation flips the slope (200 %).
#[test]
fn normal_stress_balance() {
    chainsph::verify::assert_case("sph_normal_stress_balance");
}

/// Requirement: Newtonian creeping flow past the confined cylinder (blockage 0.5, cell 15 R,
/// Re = 0.1) at 10 particles per radius gives the drag within a committed ceiling of the
/// finite-element reference 132.35966, lift below 0.5 % of K, the mean velocity held, the
/// density in its band and a fore–aft symmetric centreline speed.
///
/// Reference and tolerance: `src/verify/cylinder_cases.rs` (the ceilings are committed
/// constants measured once, 2026-12-24: K −0.73 % at 10/R, ceiling 1.5 %).
#[test]
fn cylinder_newtonian() {
    chainsph::verify::assert_case("cylinder_newtonian");
}
