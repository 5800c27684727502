//! Equilibrium statistics of a single FENE (Warner) spring.
//!
//! Dimensionless: length in √(kT/H), spring force F = f(Q) Q with
//! f = 1/(1 − Q²/b) (METHOD.md §1.2). The equilibrium density of the connector
//! vector is ∝ (1 − Q²/b)^{b/2} on |Q| < √b, so the spring length q = |Q| has
//!
//! p(q) = q² (1 − q²/b)^{b/2} / Z on [0, √b),
//!
//! and x = q²/b ~ Beta(3/2, b/2 + 1), with a uniform direction (METHOD.md §2.2,
//! rule 6). Moments used by the verification (METHOD.md §3.3, §7.1):
//!
//! * ⟨Q²⟩ = 3b/(b + 5); ⟨f Q²⟩ = 3 (equipartition), so ⟨f Q_x²⟩ = 1;
//! * for an isotropic direction ⟨n_x² n_y²⟩ = 1/15 and ⟨n_x⁴⟩ = 1/5, hence
//!   Var(f Q_x Q_y) = ⟨f² Q⁴⟩/15 and Var(f Q_x²) = ⟨f² Q⁴⟩/5 − 1;
//! * in closed form (Beta-function identity, derived here)
//!   ⟨f² Q⁴⟩ = b² B(7/2, b/2 − 1)/B(3/2, b/2 + 1) = 15 b/(b − 2) for b > 2,
//!   i.e. Var(f Q_x Q_y) = b/(b − 2) and Var(f Q_x²) = 3b/(b − 2) − 1.
//!   The Hookean limit (b → ∞) is 1 and 2. For b ≤ 2 the variances diverge.
//!
//! [`var_fqxqy`] and [`var_fqx2`] evaluate ⟨f²Q⁴⟩ by numerical (tanh–sinh)
//! quadrature of the density, independently of the closed form, which is
//! exposed separately as [`mean_f2q4_exact`].

use statrs::function::beta::{beta_reg, ln_beta};

/// ⟨Q²⟩ = 3b/(b + 5) at equilibrium (METHOD.md §7.1). `b = ∞` gives the
/// Hookean value 3. Precondition: `b > 0`.
pub fn mean_q2(b: f64) -> f64 {
    if b.is_infinite() {
        3.0
    } else {
        3.0 * b / (b + 5.0)
    }
}

/// Spring-length density p(q) = q²(1 − q²/b)^{b/2}/Z on [0, √b), zero
/// elsewhere. Via x = q²/b ~ Beta(3/2, b/2 + 1): p(q) = (2q/b) · Beta_pdf(x),
/// so Z = (b^{3/2}/2) B(3/2, b/2 + 1). Precondition: `b > 0`, finite.
pub fn length_pdf(b: f64, q: f64) -> f64 {
    if q.is_nan() || q <= 0.0 || q * q >= b {
        return 0.0;
    }
    let x = q * q / b;
    let ln_p =
        (2.0 * q / b).ln() + 0.5 * x.ln() + 0.5 * b * (-x).ln_1p() - ln_beta(1.5, 0.5 * b + 1.0);
    ln_p.exp()
}

/// Spring-length CDF P(|Q| ≤ q) = I_{q²/b}(3/2, b/2 + 1) (regularised
/// incomplete beta function). 0 for q ≤ 0, 1 for q ≥ √b. Precondition:
/// `b > 0`, finite; `q` not NaN.
pub fn length_cdf(b: f64, q: f64) -> f64 {
    if q <= 0.0 {
        return 0.0;
    }
    let x = q * q / b;
    if x >= 1.0 {
        return 1.0;
    }
    beta_reg(1.5, 0.5 * b + 1.0, x)
}

/// Closed form ⟨f² Q⁴⟩ = 15 b/(b − 2) (b > 2; +∞ for b ≤ 2; 15 for b = ∞).
pub fn mean_f2q4_exact(b: f64) -> f64 {
    if b.is_infinite() {
        15.0
    } else if b <= 2.0 {
        f64::INFINITY
    } else {
        15.0 * b / (b - 2.0)
    }
}

/// Tanh–sinh quadrature of g(x, 1 − x) over (0, 1); the complement is passed
/// separately so that integrands singular at x = 1 are evaluated accurately.
/// Step halving until two successive levels agree to 1e-15 relative.
fn tanh_sinh<G: Fn(f64, f64) -> f64>(g: G) -> f64 {
    use std::f64::consts::PI;
    let t_max = 6.0;
    let eval = |t: f64| -> f64 {
        let u = 0.5 * PI * t.sinh();
        let x = 1.0 / (1.0 + (-2.0 * u).exp());
        let xc = 1.0 / (1.0 + (2.0 * u).exp());
        let w = PI * t.cosh() * x * xc;
        if w == 0.0 || x == 0.0 || xc == 0.0 {
            0.0
        } else {
            g(x, xc) * w
        }
    };
    let mut h = 0.5;
    let mut prev = f64::NAN;
    let mut sum = 0.0;
    for level in 0..12 {
        let n = (t_max / h) as i64;
        sum = if level == 0 {
            (-n..=n).map(|j| eval(j as f64 * h)).sum::<f64>()
        } else {
            // reuse previous level: add the new odd points
            sum + (-n..=n)
                .filter(|j| j % 2 != 0)
                .map(|j| eval(j as f64 * h))
                .sum::<f64>()
        };
        let est = sum * h;
        if level > 2 && (est - prev).abs() <= 1e-15 * est.abs() {
            return est;
        }
        prev = est;
        h *= 0.5;
    }
    prev
}

/// Equilibrium moment ⟨x^p (1 − x)^r⟩ with x = Q²/b ~ Beta(3/2, b/2 + 1),
/// as the ratio of two tanh–sinh quadratures of x^{1/2+p}(1 − x)^{b/2+r} and
/// x^{1/2}(1 − x)^{b/2} (integrands evaluated in log form so that the
/// endpoint factors cannot overflow). Precondition: b/2 + r > −1.
fn beta_moment(b: f64, p: f64, r: f64) -> f64 {
    let pow = |x: f64, xc: f64, ex: f64, ec: f64| (ex * x.ln() + ec * xc.ln()).exp();
    let num = tanh_sinh(|x, xc| pow(x, xc, 0.5 + p, 0.5 * b + r));
    let den = tanh_sinh(|x, xc| pow(x, xc, 0.5, 0.5 * b));
    num / den
}

/// ⟨Q²⟩ = b⟨x⟩ by quadrature (equals [`mean_q2`]). Precondition: `b > 0`, finite.
pub fn mean_q2_quadrature(b: f64) -> f64 {
    b * beta_moment(b, 1.0, 0.0)
}

/// ⟨f Q²⟩ = b⟨x/(1 − x)⟩ by quadrature (equals 3 for every b, METHOD.md §7.1).
/// Precondition: `b > 0`, finite.
pub fn mean_fq2(b: f64) -> f64 {
    b * beta_moment(b, 1.0, -1.0)
}

/// ⟨f² Q⁴⟩ = b²⟨x²/(1 − x)²⟩ by quadrature. Precondition: `b > 2`, finite.
pub fn mean_f2q4(b: f64) -> f64 {
    b * b * beta_moment(b, 2.0, -2.0)
}

/// Var(f Q_x Q_y) = ⟨f²Q⁴⟩/15 at equilibrium (mean 0), by quadrature;
/// = b/(b − 2) exactly; 1 for Hookean (`b = ∞`); +∞ for b ≤ 2 (METHOD.md §3.3).
pub fn var_fqxqy(b: f64) -> f64 {
    if b.is_infinite() {
        1.0
    } else if b <= 2.0 {
        f64::INFINITY
    } else {
        mean_f2q4(b) / 15.0
    }
}

/// Var(f Q_x²) = ⟨f²Q⁴⟩/5 − ⟨f Q_x²⟩² with ⟨f Q_x²⟩ = 1, by quadrature;
/// = 3b/(b − 2) − 1 exactly; 2 for Hookean (`b = ∞`); +∞ for b ≤ 2
/// (METHOD.md §3.3).
pub fn var_fqx2(b: f64) -> f64 {
    if b.is_infinite() {
        2.0
    } else if b <= 2.0 {
        f64::INFINITY
    } else {
        mean_f2q4(b) / 5.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_q2_and_equipartition() {
        for b in [3.0, 10.0, 20.0, 50.0, 100.0, 120.0] {
            let q2 = mean_q2_quadrature(b);
            assert!((q2 - mean_q2(b)).abs() < 1e-12, "b={b}: {q2}");
            assert!((mean_fq2(b) - 3.0).abs() < 1e-11, "b={b}: {}", mean_fq2(b));
        }
        assert_eq!(mean_q2(f64::INFINITY), 3.0);
    }

    #[test]
    fn quadrature_matches_closed_form_f2q4() {
        for b in [2.5, 3.0, 5.0, 10.0, 50.0, 100.0, 1000.0] {
            let q = mean_f2q4(b);
            let e = mean_f2q4_exact(b);
            assert!((q - e).abs() < 1e-10 * e, "b={b}: {q} vs {e}");
        }
    }

    #[test]
    fn variances_vs_method_3_3() {
        // METHOD.md §3.3 quotes (b, Var(fQxQy), Var(fQx²)). Those numbers are
        // sampled estimates: the exact values b/(b−2), 3b/(b−2)−1 differ from
        // them by up to 0.015 (b = 50: 2.125 vs 2.11). Tolerance 0.016.
        let rows = [
            (10.0, 1.250, 2.76),
            (50.0, 1.040, 2.11),
            (100.0, 1.021, 2.07),
        ];
        for (b, v1, v2) in rows {
            assert!((var_fqxqy(b) - v1).abs() < 2e-3, "b={b}: {}", var_fqxqy(b));
            assert!((var_fqx2(b) - v2).abs() < 0.016, "b={b}: {}", var_fqx2(b));
            assert!((var_fqxqy(b) - b / (b - 2.0)).abs() < 1e-10);
        }
        assert_eq!(var_fqxqy(f64::INFINITY), 1.0);
        assert_eq!(var_fqx2(f64::INFINITY), 2.0);
        assert!(var_fqxqy(2.0).is_infinite());
    }

    #[test]
    fn pdf_integrates_to_cdf() {
        for b in [5.0f64, 10.0, 50.0] {
            let qmax = b.sqrt();
            let n = 20_000;
            let mut acc = 0.0;
            let h = qmax / n as f64;
            for i in 0..n {
                // Simpson on each cell
                let a = i as f64 * h;
                acc += h / 6.0
                    * (length_pdf(b, a) + 4.0 * length_pdf(b, a + 0.5 * h) + length_pdf(b, a + h));
                if (i + 1) % 5000 == 0 {
                    let c = length_cdf(b, a + h);
                    assert!((acc - c).abs() < 1e-9, "b={b} q={}: {acc} vs {c}", a + h);
                }
            }
            assert!((acc - 1.0).abs() < 1e-9);
        }
        assert_eq!(length_cdf(10.0, -1.0), 0.0);
        assert_eq!(length_cdf(10.0, 4.0), 1.0);
        assert_eq!(length_pdf(10.0, 4.0), 0.0);
    }

    #[test]
    fn pdf_shape_is_unnormalised_formula() {
        // Ratio test against q²(1 − q²/b)^{b/2} directly.
        let b = 10.0;
        let raw = |q: f64| q * q * (1.0 - q * q / b).powf(b / 2.0);
        let r1 = length_pdf(b, 0.7) / raw(0.7);
        let r2 = length_pdf(b, 2.3) / raw(2.3);
        assert!((r1 / r2 - 1.0).abs() < 1e-12);
    }
}
