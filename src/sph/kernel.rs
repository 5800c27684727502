//! SPH smoothing kernels in two dimensions (METHOD.md §4.1).
//!
//! Both kernels are radial, `W(r, h) = α_2D(h) w(q)` with `q = r/h`, normalised so that
//! `∫ W dA = 1` over the plane. Their derivative `dW/dr = (α_2D/h) w'(q)` is given in closed
//! form, and so is the *gradient factor* `F(r) = (dW/dr)/r` with which
//! `∇_a W_ab = F(r_ab) (x_a − x_b)`; `F` is finite at `r = 0` for both kernels, which lets
//! the Morris viscous term be evaluated without a regularising `ε²` (see
//! [`crate::sph::equations`]).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The kernel family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Kernel {
    /// Quintic spline (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214; METHOD.md §4.1),
    /// support `3h`, used with `h = Δx`:
    ///
    /// `W = α [(3−q)⁵ − 6(2−q)⁵ + 15(1−q)⁵]` for `0 ≤ q < 1`,
    /// `α [(3−q)⁵ − 6(2−q)⁵]` for `1 ≤ q < 2`, `α (3−q)⁵` for `2 ≤ q < 3`, `0` beyond;
    /// `α = 7/(478 π h²)`.
    Quintic,
    /// Wendland C2 (Wendland 1995, Adv. Comput. Math. 4:389; 2-D normalisation as in Dehnen &
    /// Aly 2012, MNRAS 425:1068), support `2h`, used with `h = 1.5 Δx` so that the support
    /// radius is `3Δx` (≈ 28 neighbours, the same as the quintic with `h = Δx`):
    ///
    /// `W = α (1 − q/2)⁴ (2q + 1)` for `0 ≤ q < 2`, `0` beyond; `α = 7/(4 π h²)`.
    WendlandC2,
}

impl Kernel {
    /// Support radius in units of `h`: 3 (quintic) or 2 (Wendland C2).
    pub const fn support_factor(self) -> f64 {
        match self {
            Kernel::Quintic => 3.0,
            Kernel::WendlandC2 => 2.0,
        }
    }

    /// The smoothing length used with a lattice spacing `Δx`, as a ratio `h/Δx`:
    /// 1 for the quintic (Morris et al. 1997), 1.5 for Wendland C2 (support `3Δx`).
    pub const fn h_over_dx(self) -> f64 {
        match self {
            Kernel::Quintic => 1.0,
            Kernel::WendlandC2 => 1.5,
        }
    }

    /// Support radius `r_c` for smoothing length `h`; `W = ∇W = 0` for `r ≥ r_c`.
    pub fn support_radius(self, h: f64) -> f64 {
        self.support_factor() * h
    }

    /// 2-D normalisation `α_2D(h)`: `7/(478πh²)` (quintic), `7/(4πh²)` (Wendland C2).
    pub fn normalisation(self, h: f64) -> f64 {
        match self {
            Kernel::Quintic => 7.0 / (478.0 * PI * h * h),
            Kernel::WendlandC2 => 7.0 / (4.0 * PI * h * h),
        }
    }

    /// Kernel value `W(r, h)` (formulas on the variants). Negative `r` is treated as `|r|`.
    pub fn value(self, r: f64, h: f64) -> f64 {
        let q = r.abs() / h;
        let a = self.normalisation(h);
        match self {
            Kernel::Quintic => {
                let t3 = (3.0 - q).max(0.0);
                let t2 = (2.0 - q).max(0.0);
                let t1 = (1.0 - q).max(0.0);
                a * (pow5(t3) - 6.0 * pow5(t2) + 15.0 * pow5(t1))
            }
            Kernel::WendlandC2 => {
                if q >= 2.0 {
                    0.0
                } else {
                    let t = 1.0 - 0.5 * q;
                    a * t * t * t * t * (2.0 * q + 1.0)
                }
            }
        }
    }

    /// Radial derivative `dW/dr`:
    ///
    /// * quintic: `(α/h)(−5)[(3−q)⁴ − 6(2−q)⁴ + 15(1−q)⁴]` with the same piecewise ranges as `W`;
    /// * Wendland C2: `(α/h)(−5q)(1 − q/2)³` for `q < 2`.
    pub fn derivative(self, r: f64, h: f64) -> f64 {
        let q = r.abs() / h;
        let a = self.normalisation(h) / h;
        match self {
            Kernel::Quintic => {
                let t3 = (3.0 - q).max(0.0);
                let t2 = (2.0 - q).max(0.0);
                let t1 = (1.0 - q).max(0.0);
                -5.0 * a * (pow4(t3) - 6.0 * pow4(t2) + 15.0 * pow4(t1))
            }
            Kernel::WendlandC2 => {
                if q >= 2.0 {
                    0.0
                } else {
                    let t = 1.0 - 0.5 * q;
                    -5.0 * a * q * t * t * t
                }
            }
        }
    }

    /// Gradient factor `F(r) = (dW/dr)/r`, so that `∇_a W_ab = F(r_ab) x_ab`. Closed forms that
    /// are regular at `r = 0`:
    ///
    /// * quintic, `q < 1`: `(α/h²)(−5)(24 − 24q² + 10q³)` (the bracket of `dW/dr` divided by
    ///   `q`, expanded); `1 ≤ q < 3`: `(dW/dr)/r` directly;
    /// * Wendland C2: `(α/h²)(−5)(1 − q/2)³`.
    pub fn gradient_factor(self, r: f64, h: f64) -> f64 {
        KernelEval::new(self, h).gradient_factor_r2(r * r)
    }
}

#[inline(always)]
fn pow4(t: f64) -> f64 {
    let t2 = t * t;
    t2 * t2
}

#[inline(always)]
fn pow5(t: f64) -> f64 {
    pow4(t) * t
}

/// A kernel bound to one smoothing length, with the constants of the hot loop precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelEval {
    /// The kernel family.
    pub kernel: Kernel,
    /// Smoothing length `h`.
    pub h: f64,
    /// Support radius `r_c`.
    pub radius: f64,
    /// `r_c²`.
    pub radius2: f64,
    inv_h: f64,
    /// `α_2D/h²`, the prefactor of the gradient factor.
    grad_prefactor: f64,
}

impl KernelEval {
    /// Bind `kernel` to the smoothing length `h`.
    pub fn new(kernel: Kernel, h: f64) -> Self {
        let radius = kernel.support_radius(h);
        KernelEval {
            kernel,
            h,
            radius,
            radius2: radius * radius,
            inv_h: 1.0 / h,
            grad_prefactor: kernel.normalisation(h) / (h * h),
        }
    }

    /// Gradient factor `F = (dW/dr)/r` as a function of `r²` (formulas on
    /// [`Kernel::gradient_factor`]); zero for `r² ≥ r_c²`.
    #[inline(always)]
    pub fn gradient_factor_r2(&self, r2: f64) -> f64 {
        if r2 >= self.radius2 {
            return 0.0;
        }
        let r = r2.sqrt();
        let q = r * self.inv_h;
        match self.kernel {
            Kernel::Quintic => {
                let bracket_over_q = if q < 1.0 {
                    24.0 + q * q * (10.0 * q - 24.0)
                } else {
                    let t3 = 3.0 - q;
                    let t2 = (2.0 - q).max(0.0);
                    (pow4(t3) - 6.0 * pow4(t2)) / q
                };
                -5.0 * self.grad_prefactor * bracket_over_q
            }
            Kernel::WendlandC2 => {
                let t = 1.0 - 0.5 * q;
                -5.0 * self.grad_prefactor * t * t * t
            }
        }
    }

    /// Gradient factor for `r² < r_c²` (the caller guarantees it), without branches so that
    /// loops over pairs can be vectorised: the quintic's two forms are both evaluated and one
    /// is selected (`(t₃⁴ − 6t₂⁴)/q` is finite for the `q ≥ 1` it is used at).
    #[inline(always)]
    pub fn gradient_factor_inside(&self, r2: f64) -> f64 {
        let q = r2.sqrt() * self.inv_h;
        match self.kernel {
            Kernel::Quintic => {
                let inner = 24.0 + q * q * (10.0 * q - 24.0);
                let t3 = 3.0 - q;
                let t2 = (2.0 - q).max(0.0);
                let outer = (pow4(t3) - 6.0 * pow4(t2)) / q.max(1.0);
                // Arithmetic blend (both terms finite), so that no branch is generated.
                let m = (q < 1.0) as u8 as f64;
                let bracket_over_q = m * inner + (1.0 - m) * outer;
                -5.0 * self.grad_prefactor * bracket_over_q
            }
            Kernel::WendlandC2 => {
                let t = 1.0 - 0.5 * q;
                -5.0 * self.grad_prefactor * t * t * t
            }
        }
    }

    /// Kernel value `W(r)`.
    pub fn value(&self, r: f64) -> f64 {
        self.kernel.value(r, self.h)
    }

    /// Kernel derivative `dW/dr`.
    pub fn derivative(&self, r: f64) -> f64 {
        self.kernel.derivative(r, self.h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free inside-support form equals the checked form everywhere inside.
    #[test]
    fn inside_form_matches() {
        for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
            let k = KernelEval::new(kernel, 0.7);
            for i in 0..1000 {
                let r = i as f64 * 0.999 * k.radius / 1000.0;
                let (a, b) = (k.gradient_factor_r2(r * r), k.gradient_factor_inside(r * r));
                assert!(
                    (a - b).abs() <= 1e-14 * a.abs(),
                    "{kernel:?} r={r}: {a} vs {b}"
                );
            }
        }
    }

    /// The closed-form gradient factor must equal `(dW/dr)/r` (a different code path) for
    /// `r > 0`, including across the piecewise boundaries `q = 1, 2`. Tolerance: `(dW/dr)/r`
    /// loses `≈ log10(100/q)` digits to cancellation in the quintic bracket at small `q`.
    #[test]
    fn gradient_factor_matches_derivative_over_r() {
        for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
            let h = 0.37;
            for i in 1..400 {
                let r = i as f64 * kernel.support_radius(h) / 380.0;
                let f = kernel.gradient_factor(r, h);
                let g = kernel.derivative(r, h) / r;
                let scale = kernel.normalisation(h) / (h * h) * (1.0 + h / r);
                assert!(
                    (f - g).abs() <= 1e-12 * scale,
                    "{kernel:?} r={r}: {f} vs {g}"
                );
            }
        }
    }

    /// `F(0)` is the limit `W''(0)`: for the quintic `−120 α/h²`, for Wendland `−5 α/h²`.
    #[test]
    fn gradient_factor_at_origin_is_finite_limit() {
        let h = 0.5;
        let q = Kernel::Quintic;
        let w = Kernel::WendlandC2;
        assert!((q.gradient_factor(0.0, h) + 120.0 * q.normalisation(h) / (h * h)).abs() < 1e-9);
        assert!((w.gradient_factor(0.0, h) + 5.0 * w.normalisation(h) / (h * h)).abs() < 1e-12);
    }
}
