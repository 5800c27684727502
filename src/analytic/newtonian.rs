//! Newtonian start-up flows in the plane channel, exact Fourier series (units of METHOD.md
//! §1.4: height 1, `ρ₀ = Re`, `η = 1`, time in `L/U`).
//!
//! Both flows obey `Re ∂u/∂t = ∂²u/∂y² + F` on `0 < y < 1` with `u(y, 0) = 0`.
//!
//! **Couette** (`F = 0`, `u(0,t) = 0`, `u(1,t) = 1` for `t > 0`). Write `u = y + w`; then
//! `Re w_t = w_yy`, `w(0) = w(1) = 0`, `w(y,0) = −y`. With the sine coefficients
//! `b_n = 2∫₀¹ (−y) sin(nπy) dy = 2(−1)ⁿ/(nπ)` (since `∫₀¹ y sin(nπy) dy = (−1)ⁿ⁺¹/(nπ)`) and
//! the decay `Re ȧ_n = −n²π² a_n`:
//!
//! `u(y,t) = y + Σ_{n≥1} 2(−1)ⁿ/(nπ) sin(nπy) exp(−n²π² t/Re)`.
//!
//! **Poiseuille** (`F = ρ₀ g = 8`, `u(0,t) = u(1,t) = 0`). The steady state solves
//! `u'' = −8`: `u_∞ = 4y(1 − y)` (centreline speed 1). With `u = u_∞ + w`,
//! `w(y,0) = −4y(1−y)` and `∫₀¹ y(1−y) sin(nπy) dy = 2(1 − (−1)ⁿ)/(nπ)³` (4/(nπ)³ for odd `n`,
//! 0 for even), `b_n = −8 · 4/(nπ)³ = −32/(nπ)³`:
//!
//! `u(y,t) = 4y(1−y) − Σ_{n odd} 32/(nπ)³ sin(nπy) exp(−n²π² t/Re)`.
//!
//! Both derivations are checked in the tests below against the PDE (finite-difference
//! residual), the boundary and initial conditions and the steady state.
//!
//! **Truncation.** For `t > 0` the series is summed up to the first `n` with
//! `n²π²t/Re > 40` (so every omitted term is below `e⁻⁴⁰ ≈ 4·10⁻¹⁸` times its coefficient,
//! and the tail is far below `10⁻¹⁵`), capped at [`MAX_TERMS`]; the cap binds only for
//! `t < 40 Re/(π² MAX_TERMS²) ≈ 4·10⁻¹² Re`. At `t ≤ 0` the initial condition is returned
//! (`u = 0` for `y < 1`; the Couette lid value 1 at `y = 1`). A non-positive or non-finite
//! `re` gives NaN.

use std::f64::consts::PI;

/// Largest number of series terms summed.
pub const MAX_TERMS: usize = 1_000_000;

/// Exponent beyond which terms are dropped: `n²π²t/Re > CUTOFF`.
const CUTOFF: f64 = 40.0;

fn terms(t: f64, re: f64) -> usize {
    let n = (CUTOFF * re / (PI * PI * t)).sqrt().ceil();
    if n.is_finite() {
        (n as usize).clamp(1, MAX_TERMS)
    } else {
        MAX_TERMS
    }
}

/// Start-up Couette velocity `u(y, t)` at Reynolds number `re` (series in the module docs).
pub fn couette_velocity(y: f64, t: f64, re: f64) -> f64 {
    if !(re.is_finite() && re > 0.0) {
        return f64::NAN;
    }
    if t <= 0.0 {
        return if y >= 1.0 { 1.0 } else { 0.0 };
    }
    let nmax = terms(t, re);
    let decay = PI * PI * t / re;
    let mut s = 0.0;
    for n in 1..=nmax {
        let nf = n as f64;
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        s += sign * 2.0 / (nf * PI) * (nf * PI * y).sin() * (-nf * nf * decay).exp();
    }
    y + s
}

/// Steady Couette velocity `u_∞ = y`.
pub fn couette_steady_velocity(y: f64) -> f64 {
    y
}

/// Start-up Poiseuille velocity `u(y, t)` at Reynolds number `re`, body force `ρ₀g = 8`
/// (series in the module docs).
pub fn poiseuille_velocity(y: f64, t: f64, re: f64) -> f64 {
    if !(re.is_finite() && re > 0.0) {
        return f64::NAN;
    }
    if t <= 0.0 {
        return 0.0;
    }
    let nmax = terms(t, re);
    let decay = PI * PI * t / re;
    let mut s = 0.0;
    for n in (1..=nmax).step_by(2) {
        let k = n as f64 * PI;
        s += 32.0 / (k * k * k) * (k * y).sin() * (-(n as f64).powi(2) * decay).exp();
    }
    poiseuille_steady_velocity(y) - s
}

/// Steady Poiseuille velocity `u_∞ = 4y(1 − y)`.
pub fn poiseuille_steady_velocity(y: f64) -> f64 {
    4.0 * y * (1.0 - y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Finite-difference residual of `Re u_t − u_yy − F` (central differences, steps
    /// `dt = 1e-5 t` and `dy = 2e-4`; truncation `dy²|u_yyyy|/12 ≈ 3e-9 |u_yyyy|`, round-off
    /// `≈ 1e-16/dy² ≈ 3e-9`), relative to the size of the terms.
    fn residual(u: impl Fn(f64, f64) -> f64, y: f64, t: f64, re: f64, force: f64) -> (f64, f64) {
        let dt = 1e-5 * t;
        let dy = 2e-4;
        let ut = (u(y, t + dt) - u(y, t - dt)) / (2.0 * dt);
        let uyy = (u(y + dy, t) - 2.0 * u(y, t) + u(y - dy, t)) / (dy * dy);
        let r = re * ut - uyy - force;
        let scale = (re * ut).abs() + uyy.abs() + force.abs();
        (r, scale)
    }

    /// The series satisfy the PDE: residual below `1e-5` of the term sizes at interior points
    /// for several times and Reynolds numbers. A wrong coefficient or decay rate gives O(1).
    #[test]
    fn series_satisfy_the_pde() {
        for re in [0.1, 1.0, 10.0] {
            for t_over_re in [0.01, 0.03, 0.1, 0.3] {
                let t = t_over_re * re;
                for y in [0.1, 0.25, 0.5, 0.7, 0.9] {
                    let (r, s) = residual(|y, t| couette_velocity(y, t, re), y, t, re, 0.0);
                    assert!(
                        r.abs() <= 1e-5 * s.max(1e-3),
                        "Couette re={re} t={t} y={y}: {r} / {s}"
                    );
                    let (r, s) = residual(|y, t| poiseuille_velocity(y, t, re), y, t, re, 8.0);
                    assert!(
                        r.abs() <= 1e-5 * s.max(1e-3),
                        "Poiseuille re={re} t={t} y={y}: {r} / {s}"
                    );
                }
            }
        }
    }

    /// Boundary conditions hold at all times (sines vanish at 0 and 1; round-off only).
    #[test]
    fn boundary_conditions() {
        for t in [1e-4, 0.01, 0.1, 1.0] {
            assert!(couette_velocity(0.0, t, 1.0).abs() < 1e-12);
            assert!((couette_velocity(1.0, t, 1.0) - 1.0).abs() < 1e-12);
            assert!(poiseuille_velocity(0.0, t, 1.0).abs() < 1e-12);
            assert!(poiseuille_velocity(1.0, t, 1.0).abs() < 1e-12);
        }
    }

    /// Just after the start the fluid is still at rest away from the driving boundary: at
    /// `t = 1e-6 Re` the diffusion length is `√(t/Re) = 10⁻³`, so `u` at distance ≥ 0.05 from
    /// the lid is `erfc(25) ≈ 10⁻²⁷⁰`; the series (thousands of terms) must reproduce 0 to
    /// round-off, which tests the coefficients (they must sum to `−y` and `−4y(1−y)`).
    #[test]
    fn early_time_is_rest() {
        for re in [0.5, 2.0] {
            let t = 1e-6 * re;
            for y in [0.05, 0.3, 0.5, 0.8, 0.95] {
                assert!(couette_velocity(y, t, re).abs() < 1e-9, "y={y}");
                // Poiseuille from rest: u ≈ (8/Re) t inside, i.e. 8e-6.
                let want = 8.0 / re * t;
                assert!((poiseuille_velocity(y, t, re) - want).abs() < 1e-9, "y={y}");
            }
            assert!(
                (couette_velocity(0.999, t, re) - libm_erfc(0.001 / (2.0 * (t / re).sqrt()))).abs()
                    < 1e-6
            );
        }
    }

    /// `erfc` via the Abramowitz–Stegun 7.1.26 rational approximation (|error| < 1.5e-7).
    fn libm_erfc(x: f64) -> f64 {
        let t = 1.0 / (1.0 + 0.3275911 * x);
        let poly = t
            * (0.254829592
                + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
        poly * (-x * x).exp()
    }

    /// Late time gives the steady profiles; the slowest mode has decayed below `1e-15` at
    /// `t = 4 Re` (amplitude `≤ 1.03 e^{−4π²}`).
    #[test]
    fn late_time_is_steady() {
        for re in [0.1, 1.0, 10.0] {
            let t = 4.0 * re;
            for i in 0..=20 {
                let y = i as f64 / 20.0;
                assert!((couette_velocity(y, t, re) - couette_steady_velocity(y)).abs() < 1e-15);
                assert!(
                    (poiseuille_velocity(y, t, re) - poiseuille_steady_velocity(y)).abs() < 1e-15
                );
            }
        }
        assert!((poiseuille_steady_velocity(0.5) - 1.0).abs() < 1e-15);
    }

    /// The slowest mode alone reproduces the late-time deviation (checks the `n = 1`
    /// coefficients `−2/π` and `−32/π³` and the rate `π²/Re` independently of the sum).
    #[test]
    fn first_mode_at_late_time() {
        let re = 1.0;
        let t = 0.8;
        let y = 0.5;
        let e = (-PI * PI * t / re).exp();
        let c = couette_velocity(y, t, re) - y;
        assert!((c - (-2.0 / PI) * e).abs() < 1e-4 * e);
        let p = poiseuille_velocity(y, t, re) - 1.0;
        assert!((p - (-32.0 / PI.powi(3)) * e).abs() < 1e-3 * e);
    }

    #[test]
    fn invalid_reynolds_gives_nan() {
        assert!(couette_velocity(0.5, 0.1, 0.0).is_nan());
        assert!(poiseuille_velocity(0.5, 0.1, f64::NAN).is_nan());
    }
}
