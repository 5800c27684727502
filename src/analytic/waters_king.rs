//! Start-up plane Poiseuille flow of an Oldroyd-B fluid: the Waters & King
//! (1970) series (METHOD.md §7.5; OpenFOAM `WatersKing` utility, source S5 of METHOD.md §0).
//!
//! **Waters–King units.** Half-width h, ȳ = y/h ∈ [−1, 1] from the centreline,
//! T = t/λ, E = λν₀/h², β = ν_s/ν₀, velocity in U∞ = K h²/(3ν₀) (steady mean
//! velocity), stress in η₀U∞/h. Then (METHOD.md §7.5)
//!
//! u/U∞ = (3/2)(1 − ȳ²) + Σ_{k≥1} A_k(T) B_k(ȳ),
//! B_k = 48(−1)^k/((2k−1)π)³ · cos((2k−1)πȳ/2),
//! α_k = (2k−1)π√E/2,  b_k = (1 + βα_k²)/2,  c_k = √|b_k² − α_k²|,
//! A_k = e^{−b_k T}[ch(c_k T) + (b_k − α_k²) sh(c_k T)/c_k],
//!
//! with (ch, sh) = (cosh, sinh) for b_k ≥ α_k and (cos, sin) otherwise; A_k
//! solves Ä + 2bȦ + α²A = 0, A(0) = 1, Ȧ(0) = −α².
//!
//! **Polymer shear stress (derived here).** The constitutive law in these units
//! is ∂τ/∂T + τ = (1 − β) ∂u/∂ȳ with τ(0) = 0, so
//! τ = (1 − β)[−3ȳ(1 − e^{−T}) + Σ_k I_k(T) B_k′(ȳ)], I_k = ∫₀ᵀ e^{−(T−s)} A_k(s) ds.
//! Because A_k obeys the second-order ODE above, I_k = p A_k + q Ȧ_k − e^{−T}
//! with q = −1/(α²(1−β)), p = −βα² q; using Σ_k B_k′ = 3ȳ this collapses to
//!
//! τ_{xy} = −3(1 − β) ȳ + Σ_k G_k(T) B_k′(ȳ),
//! G_k = −βA_k − Ȧ_k/α_k² = (1 − β) e^{−b_k T}[ch(c_k T) + b_k sh(c_k T)/c_k],
//! B_k′ = −24(−1)^k/((2k−1)π)² · sin((2k−1)πȳ/2).
//!
//! **Convergence acceleration (exact rearrangement).** For large k,
//! A_k → A_∞(T) = (1 − 1/β) e^{−T/β} (plus a fast part ∝ e^{−βα²T}) and
//! G_k → G_∞(T) = (1 − β) e^{−T/β}, both with O(α_k⁻²) corrections. Using
//! Σ_k B_k = −(3/2)(1 − ȳ²) and Σ_k B_k′ = 3ȳ,
//!
//! u/U∞  = (3/2)(1 − ȳ²)(1 − A_∞) + Σ_k (A_k − A_∞) B_k,
//! τ_xy  = −3(1 − β) ȳ (1 − e^{−T/β}) + Σ_k (G_k − G_∞) B_k′,
//!
//! whose terms decay like k⁻⁵ and k⁻⁴ (instead of k⁻³, k⁻²) once the fast
//! viscous part has decayed. Terms are summed until a bound on the remaining
//! tail is below 1e-14.
//!
//! e^{−bT}cosh(cT) is evaluated as ½(e^{(c−b)T} + e^{−(c+b)T}) with
//! c − b = −α²/(b + c), so nothing overflows.
//!
//! **chainsph units** ([`WatersKing::velocity`], [`WatersKing::tau_p_xy`]):
//! channel 0 ≤ y ≤ 1 (L = 1, h = 1/2), both walls fixed, body force from t = 0;
//! velocity in U = Newtonian steady centreline speed (U∞ = 2U/3), time in L/U,
//! stress in η₀U/L, Re = ρUL/η₀, Wi = λU/L. Hence E = 4 Wi/Re, T = t/Wi,
//! ȳ = 2y − 1, u = (2/3)(u/U∞) and τ = (4/3) τ_WK.

use std::f64::consts::PI;

/// Start-up Poiseuille flow of Oldroyd-B (METHOD.md §7.5).
///
/// Preconditions for all methods: `re > 0`, `wi > 0`, `0 < beta <= 1`
/// (β = 0, the UCM limit, is not supported by the accelerated series).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatersKing {
    /// Reynolds number ρUL/η₀ (U centreline speed, L channel height).
    pub re: f64,
    /// Weissenberg number λU/L.
    pub wi: f64,
    /// Viscosity ratio η_s/η₀.
    pub beta: f64,
}

/// Absolute tolerance on the bound of the neglected tail of each series.
const TAIL_TOL: f64 = 1e-14;
/// Hard cap on the number of terms (only reached for T ≲ 1e-9).
const MAX_TERMS: usize = 2_000_000;

/// Per-term quantities (A_k, G_k) at time T.
#[inline]
fn mode(alpha2: f64, beta: f64, t: f64) -> (f64, f64) {
    let alpha = alpha2.sqrt();
    let b = 0.5 * (1.0 + beta * alpha2);
    // E0 = e^{−bT} ch(cT), E1 = e^{−bT} sh(cT)/c
    let (e0, e1) = if b >= alpha {
        let c = ((b - alpha) * (b + alpha)).sqrt();
        if c * t < 1.0 {
            let x = c * t;
            let eb = (-b * t).exp();
            let sinhc = if x < 1e-4 {
                1.0 + x * x / 6.0
            } else {
                x.sinh() / x
            };
            (eb * x.cosh(), eb * t * sinhc)
        } else {
            let slow = (-alpha2 / (b + c) * t).exp(); // e^{(c−b)T}
            let fast = (-(b + c) * t).exp();
            (0.5 * (slow + fast), 0.5 * (slow - fast) / c)
        }
    } else {
        let c = ((alpha - b) * (alpha + b)).sqrt();
        let x = c * t;
        let eb = (-b * t).exp();
        let sinc = if x < 1e-4 {
            1.0 - x * x / 6.0
        } else {
            x.sin() / x
        };
        (eb * x.cos(), eb * t * sinc)
    };
    let a = e0 + (b - alpha2) * e1;
    let g = (1.0 - beta) * (e0 + b * e1);
    (a, g)
}

impl WatersKing {
    /// Flow with chainsph parameters (Re, Wi, β).
    pub fn new(re: f64, wi: f64, beta: f64) -> Self {
        Self { re, wi, beta }
    }

    /// Flow with Waters–King parameters (E, β); the chainsph-unit methods then
    /// correspond to Re = 1, Wi = E/4.
    pub fn from_elasticity(e: f64, beta: f64) -> Self {
        Self {
            re: 1.0,
            wi: e / 4.0,
            beta,
        }
    }

    /// Elasticity number E = λν₀/h² = 4 Wi/Re.
    pub fn elasticity(&self) -> f64 {
        4.0 * self.wi / self.re
    }

    /// Sums Σ_k (A_k − A_∞) B_k(ȳ) and Σ_k (G_k − G_∞) B_k′(ȳ), adaptively.
    fn sums(&self, ybar: f64, t: f64) -> (f64, f64) {
        let beta = self.beta;
        let e = self.elasticity();
        let slow = (-t / beta).exp();
        let a_inf = (1.0 - 1.0 / beta) * slow;
        let g_inf = (1.0 - beta) * slow;
        let (mut su, mut st) = (0.0, 0.0);
        let mut small_run = 0;
        for k in 1..=MAX_TERMS {
            let m = (2 * k - 1) as f64 * PI; // (2k−1)π
            let alpha2 = 0.25 * m * m * e;
            let (a, g) = mode(alpha2, beta, t);
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            let arg = 0.5 * m * ybar;
            let bu = 48.0 * sign / (m * m * m);
            let bt = -24.0 * sign / (m * m);
            let tu = (a - a_inf) * bu;
            let tt = (g - g_inf) * bt;
            su += tu * arg.cos();
            st += tt * arg.sin();
            // Tail bounds: the terms decay at least like k⁻⁴ once the fast part
            // e^{−βα²T} is negligible, so the tail is below |term|·k/3. Require
            // the bound on 3 consecutive terms so that an accidental zero of
            // A_k − A_∞ cannot stop the sum early.
            let fast_gone = beta * alpha2 * t > 40.0;
            if k >= 8 && fast_gone && (tu.abs() + tt.abs()) * k as f64 / 3.0 < TAIL_TOL {
                small_run += 1;
                if small_run >= 3 {
                    break;
                }
            } else {
                small_run = 0;
            }
        }
        (su, st)
    }

    /// u/U∞ at ȳ ∈ [−1, 1] and T = t/λ ≥ 0 (Waters–King units).
    pub fn velocity_wk(&self, ybar: f64, t_over_lambda: f64) -> f64 {
        let t = t_over_lambda;
        if t <= 0.0 {
            return 0.0;
        }
        let a_inf = (1.0 - 1.0 / self.beta) * (-t / self.beta).exp();
        let (su, _) = self.sums(ybar, t);
        1.5 * (1.0 - ybar * ybar) * (1.0 - a_inf) + su
    }

    /// τ_{p,xy} in η₀U∞/h at ȳ ∈ [−1, 1] and T = t/λ ≥ 0 (Waters–King units).
    pub fn tau_p_xy_wk(&self, ybar: f64, t_over_lambda: f64) -> f64 {
        let t = t_over_lambda;
        if t <= 0.0 {
            return 0.0;
        }
        let (_, st) = self.sums(ybar, t);
        -3.0 * (1.0 - self.beta) * ybar * (-(-t / self.beta).exp_m1()) + st
    }

    /// Velocity (in U, the Newtonian steady centreline speed) at 0 ≤ y ≤ 1 and
    /// time t (in L/U): u = (2/3)·(u/U∞)(2y − 1, t/Wi).
    pub fn velocity(&self, y: f64, t: f64) -> f64 {
        2.0 / 3.0 * self.velocity_wk(2.0 * y - 1.0, t / self.wi)
    }

    /// Polymer shear stress τ_{p,xy} (in η₀U/L) at 0 ≤ y ≤ 1 and time t (L/U):
    /// τ = (4/3) τ_WK(2y − 1, t/Wi).
    pub fn tau_p_xy(&self, y: f64, t: f64) -> f64 {
        4.0 / 3.0 * self.tau_p_xy_wk(2.0 * y - 1.0, t / self.wi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain (unaccelerated) METHOD.md §7.5 series, many terms.
    fn direct_velocity(e: f64, beta: f64, ybar: f64, t: f64, n: usize) -> f64 {
        let mut u = 1.5 * (1.0 - ybar * ybar);
        for k in 1..=n {
            let m = (2 * k - 1) as f64 * PI;
            let alpha = 0.5 * m * e.sqrt();
            let b = 0.5 * (1.0 + beta * alpha * alpha);
            let a = if b >= alpha {
                let c = (b * b - alpha * alpha).sqrt();
                let ch = 0.5 * (((c - b) * t).exp() + (-(c + b) * t).exp());
                let sh = 0.5 * (((c - b) * t).exp() - (-(c + b) * t).exp());
                ch + (b - alpha * alpha) / c * sh
            } else {
                let c = (alpha * alpha - b * b).sqrt();
                (-b * t).exp() * ((c * t).cos() + (b - alpha * alpha) / c * (c * t).sin())
            };
            let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
            u += a * 48.0 * sign / (m * m * m) * (0.5 * m * ybar).cos();
        }
        u
    }

    #[test]
    fn accelerated_matches_direct_series() {
        for &(e, beta) in &[(1.0, 0.1), (10.0, 0.1), (0.3, 0.6)] {
            let f = WatersKing::from_elasticity(e, beta);
            for &t in &[0.25, 1.0, 4.0] {
                for &yb in &[0.0, 0.3, -0.8] {
                    let d = direct_velocity(e, beta, yb, t, 200_000);
                    let a = f.velocity_wk(yb, t);
                    assert!((a - d).abs() < 1e-9, "E={e} t={t} ȳ={yb}: {a} vs {d}");
                }
            }
        }
    }

    #[test]
    fn accelerated_stress_matches_direct_series() {
        // Unaccelerated τ = −3(1−β)ȳ + Σ G_k B_k′ with G_k = −βA_k − Ȧ_k/α²,
        // Ȧ_k taken by a central difference of A_k (independent of the
        // simplified closed form G_k = (1−β)e^{−bT}[ch + b sh/c]).
        for &(e, beta) in &[(1.0, 0.1), (10.0, 0.1), (0.3, 0.6)] {
            let f = WatersKing::from_elasticity(e, beta);
            for &t in &[0.25, 1.0, 4.0] {
                for &yb in &[0.5, -0.3] {
                    let mut tau = -3.0 * (1.0 - beta) * yb;
                    for k in 1..=20_000usize {
                        let m = (2 * k - 1) as f64 * PI;
                        let alpha2 = 0.25 * m * m * e;
                        let h = 1e-6 * t;
                        let ad =
                            (mode(alpha2, beta, t + h).0 - mode(alpha2, beta, t - h).0) / (2.0 * h);
                        let g = -beta * mode(alpha2, beta, t).0 - ad / alpha2;
                        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                        tau += g * (-24.0 * sign / (m * m)) * (0.5 * m * yb).sin();
                    }
                    let acc = f.tau_p_xy_wk(yb, t);
                    assert!(
                        (acc - tau).abs() < 1e-6,
                        "E={e} T={t} ȳ={yb}: {acc} vs {tau}"
                    );
                }
            }
        }
    }

    #[test]
    fn initial_and_steady_states() {
        let f = WatersKing::new(1.0, 0.25, 0.1);
        for y in [0.1, 0.5, 0.8] {
            assert!(f.velocity(y, 1e-7).abs() < 1e-4);
            assert!(f.tau_p_xy(y, 1e-7).abs() < 1e-4);
            let us = 4.0 * y * (1.0 - y);
            assert!((f.velocity(y, 200.0) - us).abs() < 1e-12);
            assert!((f.tau_p_xy(y, 200.0) - 0.9 * (4.0 - 8.0 * y)).abs() < 1e-12);
        }
    }

    #[test]
    fn constitutive_and_momentum_balance() {
        // chainsph units: Wi τ_t + τ = (1−β) u_y and Re u_t = β u_yy + τ_y + 8,
        // checked by central differences on the summed series.
        let f = WatersKing::new(0.5, 0.4, 0.2);
        let (y, t, h) = (0.3, 0.37, 1e-4);
        let tau_t = (f.tau_p_xy(y, t + h) - f.tau_p_xy(y, t - h)) / (2.0 * h);
        let u_y = (f.velocity(y + h, t) - f.velocity(y - h, t)) / (2.0 * h);
        let lhs = f.wi * tau_t + f.tau_p_xy(y, t);
        assert!((lhs - 0.8 * u_y).abs() < 1e-6, "{lhs} vs {}", 0.8 * u_y);
        let u_t = (f.velocity(y, t + h) - f.velocity(y, t - h)) / (2.0 * h);
        let u_yy = (f.velocity(y + h, t) - 2.0 * f.velocity(y, t) + f.velocity(y - h, t)) / (h * h);
        let tau_y = (f.tau_p_xy(y + h, t) - f.tau_p_xy(y - h, t)) / (2.0 * h);
        let rhs = 0.2 * u_yy + tau_y + 8.0;
        assert!((f.re * u_t - rhs).abs() < 1e-4, "{} vs {rhs}", f.re * u_t);
    }
}
