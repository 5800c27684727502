//! Start-up plane Couette flow of a multi-mode Oldroyd-B fluid: exact Fourier
//! series with per-mode matrix exponentials (METHOD.md §7.4).
//!
//! Setup and units: channel 0 ≤ y ≤ 1 (height H), lower wall fixed, upper wall
//! moving at u = 1 for t > 0 (impulsive start from rest, τ = 0); time in H/U,
//! stress in η₀U/H, Re = ρUH/η₀, β = η_s/η₀. The equations are
//!
//! Re u_t = β u_yy + ∂_y Σ_m τ_m,
//! Wi_m ∂_t τ_m + τ_m = (1 − β) w_m u_y,       τ_{p,xy} = Σ_m τ_m.
//!
//! A single Oldroyd-B mode is `modes = [(Wi, 1)]`. For a Hookean Rouse chain
//! (METHOD.md §1.3) the modes are Wi_m = λ_m Wi_H with weights λ_m/λ_H
//! (convention A, [`WeightConvention::Dumbbell`]) or λ_m/Σλ (convention B,
//! [`WeightConvention::ZeroShear`]).
//!
//! Series (derived for this module, generalising METHOD.md §7.4): with
//! k = nπ,
//!
//! u(y,t)     = y + Σ_{n≥1} a_n(t) sin(nπy),
//! τ_m(y,t)   = τ_m^hom(t) + Σ_{n≥1} c_{n,m}(t) cos(nπy),
//! τ_m^hom(t) = (1 − β) w_m (1 − e^{−t/Wi_m})   (balances the uniform shear
//!              rate 1 of the steady part u = y; it has no y-gradient),
//!
//! and, substituting into the two equations and projecting on sin/cos(nπy),
//!
//! Re ȧ_n       = −β k² a_n − k Σ_m c_{n,m},
//! Wi_m ċ_{n,m} = −c_{n,m} + (1 − β) w_m k a_n,
//!
//! with a_n(0) = 2(−1)ⁿ/(nπ) (the sine series of −y, so u(·,0⁺) = 0 inside)
//! and c_{n,m}(0) = 0. For one mode this reproduces METHOD.md §7.4
//! (c_n = −(Re ȧ_n + βk² a_n)/k). Each n is a linear system ẋ = A_n x of
//! dimension 1 + (number of modes), solved exactly as x(t) = exp(A_n t) x(0)
//! with nalgebra's Padé scaling-and-squaring exponential.
//!
//! Convergence: a_n decays like n⁻³ and c_{n,m} like n⁻² once the fast viscous
//! root has decayed (e^{−βk²t/Re}), so u and τ_p in the interior converge
//! quickly. In the total wall stress β u_y + τ_p the n⁻² parts cancel exactly
//! (per mode it equals −(−1)ⁿ Re ȧ_n / k), leaving an n⁻⁴ tail plus the fast
//! viscous term 2β e^{−βk²t/Re}; 600 terms are ample for t ≥ 0.05 at the
//! parameters of the reference tables (see the tests). τ_{p,xy} evaluated *at*
//! a wall converges only like n⁻¹ (non-alternating n⁻² terms); use more terms
//! there if it matters.

use crate::analytic::rouse::relaxation_times;
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// How Rouse-mode weights w_m are normalised (METHOD.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightConvention {
    /// Convention A: n k T = η_p/λ_H, weights w_m = λ_m/λ_H
    /// (they sum to (M² − 1)/3, so the true zero-shear polymer viscosity is
    /// (1 − β)(M² − 1)/3 in units of η₀).
    Dumbbell,
    /// Convention B: n k T = η_p/(λ_H C), weights w_m = λ_m/Σλ (sum 1, so the
    /// zero-shear polymer viscosity is exactly 1 − β).
    ZeroShear,
}

/// Start-up plane Couette of a multi-mode Oldroyd-B fluid (METHOD.md §7.4).
#[derive(Debug, Clone, PartialEq)]
pub struct OldroydCouette {
    /// Reynolds number ρUH/η₀ (> 0).
    pub re: f64,
    /// Viscosity ratio η_s/η₀ (0 < β ≤ 1).
    pub beta: f64,
    /// Polymer modes `(Wi_m, w_m)`: relaxation time in H/U and weight.
    pub modes: Vec<(f64, f64)>,
    /// Number of Fourier terms n = 1..n_terms.
    pub n_terms: usize,
}

/// Fourier coefficients of the solution at one time, for cheap evaluation at
/// many positions. Obtained from [`OldroydCouette::snapshot`].
#[derive(Debug, Clone, PartialEq)]
pub struct CouetteSnapshot {
    /// Time of the snapshot (H/U).
    pub t: f64,
    beta: f64,
    /// Uniform polymer stress Σ_m τ_m^hom(t).
    tau_hom: f64,
    /// a_n(t), n = 1..N.
    a: Vec<f64>,
    /// Σ_m c_{n,m}(t), n = 1..N.
    c: Vec<f64>,
}

impl OldroydCouette {
    /// Default number of Fourier terms (as used for the reference tables).
    pub const DEFAULT_TERMS: usize = 600;

    /// General multi-mode fluid with modes `(Wi_m, w_m)` and
    /// [`Self::DEFAULT_TERMS`] terms.
    ///
    /// Preconditions: `re > 0`, `0 < beta <= 1`, every `Wi_m > 0`.
    pub fn new(re: f64, beta: f64, modes: &[(f64, f64)]) -> Self {
        Self {
            re,
            beta,
            modes: modes.to_vec(),
            n_terms: Self::DEFAULT_TERMS,
        }
    }

    /// Single-mode Oldroyd-B (Hookean dumbbell): modes = [(Wi, 1)].
    pub fn single_mode(re: f64, wi: f64, beta: f64) -> Self {
        Self::new(re, beta, &[(wi, 1.0)])
    }

    /// Hookean Rouse chain of `beads` beads (METHOD.md §1.3, §7.4): modes
    /// Wi_m = λ_m · `wi_h` with λ_m = 1/(2 sin²(mπ/2M)) (in λ_H) and weights
    /// λ_m (convention A) or λ_m/Σλ (convention B).
    ///
    /// Preconditions: `beads >= 2`, `wi_h > 0`.
    pub fn rouse_chain(
        re: f64,
        wi_h: f64,
        beta: f64,
        beads: usize,
        convention: WeightConvention,
    ) -> Self {
        let lam = relaxation_times(beads);
        let norm = match convention {
            WeightConvention::Dumbbell => 1.0,
            WeightConvention::ZeroShear => lam.iter().sum(),
        };
        let modes: Vec<(f64, f64)> = lam.iter().map(|&l| (l * wi_h, l / norm)).collect();
        Self::new(re, beta, &modes)
    }

    /// Same fluid with `n` Fourier terms.
    pub fn with_terms(mut self, n: usize) -> Self {
        self.n_terms = n;
        self
    }

    /// Spatially uniform polymer stress Σ_m (1 − β) w_m (1 − e^{−t/Wi_m}).
    fn tau_hom(&self, t: f64) -> f64 {
        self.modes
            .iter()
            .map(|&(wi, w)| (1.0 - self.beta) * w * (-(-t / wi).exp_m1()))
            .sum()
    }

    /// Fills the per-Fourier-mode system matrix A_n for k = nπ, state
    /// x = (a_n, c_{n,1}, …, c_{n,K}):
    /// ȧ = (−βk² a − k Σ c)/Re, ċ_m = ((1−β) w_m k a − c_m)/Wi_m.
    fn fill_system_matrix(&self, k: f64, mut set: impl FnMut(usize, usize, f64)) {
        set(0, 0, -self.beta * k * k / self.re);
        for (m, &(wi, w)) in self.modes.iter().enumerate() {
            set(0, m + 1, -k / self.re);
            set(m + 1, 0, (1.0 - self.beta) * w * k / wi);
            set(m + 1, m + 1, -1.0 / wi);
        }
    }

    /// (a_n(t), Σ_m c_{n,m}(t)) = first row / remaining rows of
    /// exp(A_n t)·(a_n(0), 0, …, 0), a_n(0) = 2(−1)ⁿ/(nπ).
    fn propagate(&self, n: usize, t: f64) -> (f64, f64) {
        let k = n as f64 * PI;
        let a0 = 2.0 * if n.is_multiple_of(2) { 1.0 } else { -1.0 } / k;
        // exp(A t) x0 = a0 · (first column of exp(A t)).
        macro_rules! fixed {
            ($d:literal) => {{
                let mut a = nalgebra::SMatrix::<f64, $d, $d>::zeros();
                self.fill_system_matrix(k, |i, j, v| a[(i, j)] = v);
                let e = (a * t).exp();
                let csum: f64 = (1..$d).map(|i| e[(i, 0)]).sum();
                (a0 * e[(0, 0)], a0 * csum)
            }};
        }
        match self.modes.len() {
            1 => fixed!(2),
            2 => fixed!(3),
            3 => fixed!(4),
            4 => fixed!(5),
            dimm1 => {
                let dim = dimm1 + 1;
                let mut a = DMatrix::<f64>::zeros(dim, dim);
                self.fill_system_matrix(k, |i, j, v| a[(i, j)] = v);
                let e = (a * t).exp();
                let csum: f64 = (1..dim).map(|i| e[(i, 0)]).sum();
                (a0 * e[(0, 0)], a0 * csum)
            }
        }
    }

    /// All Fourier coefficients at time `t >= 0` (exact matrix exponentials,
    /// one per Fourier term).
    pub fn snapshot(&self, t: f64) -> CouetteSnapshot {
        let (a, c) = (1..=self.n_terms).map(|n| self.propagate(n, t)).unzip();
        CouetteSnapshot {
            t,
            beta: self.beta,
            tau_hom: self.tau_hom(t),
            a,
            c,
        }
    }

    /// Velocity u(y, t) (in U) at 0 ≤ y ≤ 1, t ≥ 0.
    pub fn velocity(&self, y: f64, t: f64) -> f64 {
        self.snapshot(t).velocity(y)
    }

    /// Polymer shear stress τ_{p,xy}(y, t) in η₀U/H.
    pub fn tau_p_xy(&self, y: f64, t: f64) -> f64 {
        self.snapshot(t).tau_p_xy(y)
    }

    /// Total shear stress β u_y + τ_{p,xy} at the moving wall y = 1.
    pub fn wall_shear_stress_top(&self, t: f64) -> f64 {
        self.snapshot(t).wall_shear_stress_top()
    }
}

impl CouetteSnapshot {
    /// u(y) = y + Σ a_n sin(nπy).
    pub fn velocity(&self, y: f64) -> f64 {
        y + self
            .a
            .iter()
            .enumerate()
            .map(|(i, a)| a * ((i + 1) as f64 * PI * y).sin())
            .sum::<f64>()
    }

    /// u_y(y) = 1 + Σ a_n nπ cos(nπy).
    pub fn shear_rate(&self, y: f64) -> f64 {
        1.0 + self
            .a
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let k = (i + 1) as f64 * PI;
                a * k * (k * y).cos()
            })
            .sum::<f64>()
    }

    /// τ_{p,xy}(y) = Σ_m τ_m^hom + Σ_n (Σ_m c_{n,m}) cos(nπy).
    pub fn tau_p_xy(&self, y: f64) -> f64 {
        self.tau_hom
            + self
                .c
                .iter()
                .enumerate()
                .map(|(i, c)| c * ((i + 1) as f64 * PI * y).cos())
                .sum::<f64>()
    }

    /// Total shear stress β u_y + τ_{p,xy} at y, summed term by term,
    /// β + Σ_m τ_m^hom + Σ_n (β nπ a_n + Σ_m c_{n,m}) cos(nπy), so that the
    /// O(n⁻²) parts of the two series cancel inside each term.
    pub fn total_shear_stress(&self, y: f64) -> f64 {
        self.beta
            + self.tau_hom
            + self
                .a
                .iter()
                .zip(&self.c)
                .enumerate()
                .map(|(i, (a, c))| {
                    let k = (i + 1) as f64 * PI;
                    (self.beta * k * a + c) * (k * y).cos()
                })
                .sum::<f64>()
    }

    /// Total shear stress at the moving wall y = 1.
    pub fn wall_shear_stress_top(&self) -> f64 {
        self.total_shear_stress(1.0)
    }

    /// Total shear stress at the fixed wall y = 0.
    pub fn wall_shear_stress_bottom(&self) -> f64 {
        self.total_shear_stress(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent closed form of METHOD.md §7.4 for one mode: a_n from the
    /// roots s± of Wi Re s² + (Re + Wi β k²) s + k² = 0 (complex allowed).
    fn closed_form_single(re: f64, wi: f64, beta: f64, n: usize, t: f64) -> (f64, f64) {
        use nalgebra::Complex;
        let k = n as f64 * PI;
        let a0 = 2.0 * if n.is_multiple_of(2) { 1.0 } else { -1.0 } / k;
        let ad0 = -beta * k * k / re * a0;
        let qa = wi * re;
        let qb = re + wi * beta * k * k;
        let disc = Complex::new(qb * qb - 4.0 * qa * k * k, 0.0).sqrt();
        let sp = (-qb + disc) / (2.0 * qa);
        let sm = (-qb - disc) / (2.0 * qa);
        // C+ + C- = a0, s+ C+ + s- C- = ad0
        let cp = (ad0 - sm * a0) / (sp - sm);
        let cm = a0 - cp;
        let a = cp * (sp * t).exp() + cm * (sm * t).exp();
        let ad = cp * sp * (sp * t).exp() + cm * sm * (sm * t).exp();
        let c = -(re * ad + beta * k * k * a) / k;
        (a.re, c.re)
    }

    #[test]
    fn matrix_exponential_matches_closed_form() {
        for &(re, wi, beta) in &[(0.1, 1.0, 0.1), (0.1, 1.0, 0.5), (1.0, 1.0, 0.1)] {
            let f = OldroydCouette::single_mode(re, wi, beta).with_terms(40);
            for &t in &[0.05, 0.3, 1.0, 5.0] {
                let s = f.snapshot(t);
                for n in [1usize, 2, 5, 17, 40] {
                    let (a, c) = closed_form_single(re, wi, beta, n, t);
                    assert!(
                        (s.a[n - 1] - a).abs() < 1e-12,
                        "n={n} t={t}: {} vs {a}",
                        s.a[n - 1]
                    );
                    assert!(
                        (s.c[n - 1] - c).abs() < 1e-10,
                        "n={n} t={t}: {} vs {c}",
                        s.c[n - 1]
                    );
                }
            }
        }
    }

    #[test]
    fn initial_state_is_rest() {
        let f = OldroydCouette::single_mode(0.1, 1.0, 0.5).with_terms(4000);
        let s = f.snapshot(0.0);
        for y in [0.25, 0.5, 0.75] {
            assert!(s.velocity(y).abs() < 1e-3, "{}", s.velocity(y));
            assert!(s.tau_p_xy(y).abs() < 1e-14);
        }
    }

    #[test]
    fn steady_state_is_linear_shear() {
        let f = OldroydCouette::rouse_chain(0.3, 0.5, 0.2, 4, WeightConvention::Dumbbell);
        let s = f.snapshot(200.0);
        for y in [0.1, 0.5, 0.9] {
            assert!((s.velocity(y) - y).abs() < 1e-12);
            // convention A: polymer viscosity (1−β)(M²−1)/3 = 0.8·5
            assert!((s.tau_p_xy(y) - 0.8 * 5.0).abs() < 1e-9);
        }
        assert!((s.wall_shear_stress_top() - (0.2 + 4.0)).abs() < 1e-9);
    }

    #[test]
    fn rouse_weights() {
        let f = OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::ZeroShear);
        assert!((f.modes[0].0 - 2.0).abs() < 1e-14 && (f.modes[1].0 - 2.0 / 3.0).abs() < 1e-14);
        assert!((f.modes[0].1 - 0.75).abs() < 1e-14 && (f.modes[1].1 - 0.25).abs() < 1e-14);
        let g = OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::Dumbbell);
        assert!((g.modes[0].1 - 2.0).abs() < 1e-14);
    }

    #[test]
    fn momentum_balance_holds_pointwise() {
        // Re u_t = ∂_y(total stress), checked by central differences in t and y
        // on the summed series (an identity the coefficients must satisfy).
        let f = OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::ZeroShear);
        let (t, y, h, dy) = (0.3, 0.4, 1e-4, 1e-4);
        let ut = (f.velocity(y, t + h) - f.velocity(y, t - h)) / (2.0 * h);
        let s = f.snapshot(t);
        let sy = (s.total_shear_stress(y + dy) - s.total_shear_stress(y - dy)) / (2.0 * dy);
        assert!((f.re * ut - sy).abs() < 1e-5, "{} vs {}", f.re * ut, sy);
    }
}
