//! Small statistics toolkit for the verification: means with standard errors,
//! a streaming (Welford) accumulator, straight-line fits with confidence
//! intervals, and goodness-of-fit tests (Kolmogorov–Smirnov, χ²).
//!
//! Conventions: all functions are infallible; invalid input (too few points,
//! mismatched lengths, degenerate abscissae) yields NaN fields rather than a
//! panic, as documented per function.

use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// `x > 0`, false for NaN (used to reject invalid input without panicking).
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Sample mean with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSe {
    /// Sample mean x̄ = Σx/n.
    pub mean: f64,
    /// Standard error of the mean s/√n, with the unbiased variance
    /// s² = Σ(x − x̄)²/(n − 1).
    pub se: f64,
    /// Number of samples.
    pub n: usize,
}

impl MeanSe {
    /// Two-pass mean and standard error of `samples`. `n = 0` gives NaN mean
    /// and se; `n = 1` gives NaN se.
    pub fn from_samples(samples: &[f64]) -> MeanSe {
        let n = samples.len();
        if n == 0 {
            return MeanSe {
                mean: f64::NAN,
                se: f64::NAN,
                n,
            };
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        let se = if n < 2 {
            f64::NAN
        } else {
            let ss: f64 = samples.iter().map(|x| (x - mean) * (x - mean)).sum();
            (ss / (n as f64 - 1.0) / n as f64).sqrt()
        };
        MeanSe { mean, se, n }
    }

    /// |mean − reference| / se (the z-score of a reference value).
    pub fn z_score(&self, reference: f64) -> f64 {
        (self.mean - reference).abs() / self.se
    }
}

/// Welford's streaming mean/variance accumulator. The result depends only on
/// the order of the pushes, so a fixed order gives bit-reproducible results.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Welford {
    n: usize,
    mean: f64,
    m2: f64,
}

impl Welford {
    /// Empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one sample: δ = x − x̄, x̄ += δ/n, M₂ += δ(x − x̄).
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// Combines two accumulators (Chan et al. pairwise update); deterministic
    /// for a fixed merge order.
    pub fn merge(&mut self, other: &Welford) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let n = self.n + other.n;
        let d = other.mean - self.mean;
        let nf = n as f64;
        self.mean += d * other.n as f64 / nf;
        self.m2 += other.m2 + d * d * self.n as f64 * other.n as f64 / nf;
        self.n = n;
    }

    /// Number of samples.
    pub fn count(&self) -> usize {
        self.n
    }

    /// Mean (NaN if empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.mean
        }
    }

    /// Unbiased variance M₂/(n − 1) (NaN for n < 2).
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            f64::NAN
        } else {
            self.m2 / (self.n as f64 - 1.0)
        }
    }

    /// Standard error √(variance/n).
    pub fn se(&self) -> f64 {
        (self.variance() / self.n as f64).sqrt()
    }

    /// As a [`MeanSe`].
    pub fn mean_se(&self) -> MeanSe {
        MeanSe {
            mean: self.mean(),
            se: self.se(),
            n: self.n,
        }
    }
}

/// Result of a straight-line fit y = intercept + slope·x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// Fitted slope.
    pub slope: f64,
    /// Fitted intercept.
    pub intercept: f64,
    /// Standard error of the slope.
    pub slope_se: f64,
    /// Standard error of the intercept.
    pub intercept_se: f64,
    /// Degrees of freedom n − 2.
    pub dof: f64,
    /// Residual sum of squares (weighted by 1/σ² for the weighted fit, i.e. χ²).
    pub rss: f64,
}

impl LinearFit {
    fn invalid() -> Self {
        LinearFit {
            slope: f64::NAN,
            intercept: f64::NAN,
            slope_se: f64::NAN,
            intercept_se: f64::NAN,
            dof: f64::NAN,
            rss: f64::NAN,
        }
    }

    /// Two-sided confidence interval for the slope at confidence `level`
    /// (e.g. 0.95): slope ± t_{dof}((1 + level)/2) · slope_se, with the
    /// Student-t quantile from statrs. NaN bounds if dof < 1 or level ∉ (0, 1).
    pub fn slope_ci(&self, level: f64) -> (f64, f64) {
        let half = self.slope_se * t_quantile(self.dof, level);
        (self.slope - half, self.slope + half)
    }

    /// Same for the intercept.
    pub fn intercept_ci(&self, level: f64) -> (f64, f64) {
        let half = self.intercept_se * t_quantile(self.dof, level);
        (self.intercept - half, self.intercept + half)
    }
}

/// Two-sided Student-t quantile t_ν((1 + level)/2); NaN on invalid input.
pub fn t_quantile(dof: f64, level: f64) -> f64 {
    // comparisons are false for NaN, so NaN input is rejected too
    let valid = dof >= 1.0 && level > 0.0 && level < 1.0;
    if !valid {
        return f64::NAN;
    }
    match StudentsT::new(0.0, 1.0, dof) {
        Ok(t) => t.inverse_cdf(0.5 * (1.0 + level)),
        Err(_) => f64::NAN,
    }
}

/// Normal-SE multiplier for a family of `n` checks at family-wise false-alarm probability
/// `alpha` (Bonferroni: each check two-sided at alpha/n, k = Φ⁻¹(1 − alpha/(2n))), never
/// below `floor`. E.g. n = 3556, alpha = 1e-3: 5.14; n = 1: 3.29. NaN for n = 0 or alpha
/// outside (0, 1).
pub fn family_factor(n: usize, alpha: f64, floor: f64) -> f64 {
    if n == 0 || !(alpha > 0.0 && alpha < 1.0) {
        return f64::NAN;
    }
    match Normal::new(0.0, 1.0) {
        Ok(d) => d.inverse_cdf(1.0 - alpha / (2.0 * n as f64)).max(floor),
        Err(_) => f64::NAN,
    }
}

/// Student-t multiplier with the same two-sided tail probability as `z` normal standard
/// errors: t_ν⁻¹(Φ(z)) for ν = `dof` degrees of freedom (a mean over R replicas has
/// ν = R − 1). E.g. z = 4 (two-sided 6.3e-5): 5.48 at ν = 15, → 4 as ν → ∞. NaN for dof < 1 or non-finite z.
pub fn t_factor(dof: f64, z: f64) -> f64 {
    if !(dof >= 1.0 && z.is_finite()) {
        return f64::NAN;
    }
    let p = match Normal::new(0.0, 1.0) {
        Ok(n) => n.cdf(z),
        Err(_) => return f64::NAN,
    };
    match StudentsT::new(0.0, 1.0, dof) {
        Ok(t) => t.inverse_cdf(p),
        Err(_) => f64::NAN,
    }
}

/// Ordinary least squares y = a + b x (mean-centred two-pass formulas):
/// b = Sxy/Sxx, a = ȳ − b x̄, s² = RSS/(n − 2),
/// se(b) = √(s²/Sxx), se(a) = √(s²(1/n + x̄²/Sxx)).
///
/// Preconditions: equal lengths, n ≥ 3 for standard errors (n = 2 gives
/// NaN errors), not all x equal; otherwise all fields are NaN.
pub fn linear_fit(x: &[f64], y: &[f64]) -> LinearFit {
    let n = x.len();
    if n != y.len() || n < 2 {
        return LinearFit::invalid();
    }
    let nf = n as f64;
    let xm = x.iter().sum::<f64>() / nf;
    let ym = y.iter().sum::<f64>() / nf;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (xi, yi) in x.iter().zip(y) {
        sxx += (xi - xm) * (xi - xm);
        sxy += (xi - xm) * (yi - ym);
    }
    if !positive(sxx) {
        return LinearFit::invalid();
    }
    let slope = sxy / sxx;
    let intercept = ym - slope * xm;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| {
            let r = yi - intercept - slope * xi;
            r * r
        })
        .sum();
    let dof = nf - 2.0;
    let s2 = if dof > 0.0 { rss / dof } else { f64::NAN };
    LinearFit {
        slope,
        intercept,
        slope_se: (s2 / sxx).sqrt(),
        intercept_se: (s2 * (1.0 / nf + xm * xm / sxx)).sqrt(),
        dof,
        rss,
    }
}

/// Weighted least squares with known absolute standard deviations `sigma_y`
/// (weights w = 1/σ²; Numerical Recipes §15.2): with S = Σw, S_x = Σwx,
/// S_xx = Σwx², Δ = S S_xx − S_x² (computed mean-centred),
/// se(b) = √(S/Δ), se(a) = √(S_xx/Δ). The errors are *not* rescaled by
/// χ²/dof; `rss` holds χ² = Σ w r². [`LinearFit::slope_ci`] uses Student-t
/// with n − 2 dof, which is conservative for known σ.
///
/// Preconditions: equal lengths, n ≥ 2, all σ > 0, not all x equal;
/// otherwise all fields are NaN.
pub fn weighted_linear_fit(x: &[f64], y: &[f64], sigma_y: &[f64]) -> LinearFit {
    let n = x.len();
    if n != y.len() || n != sigma_y.len() || n < 2 || sigma_y.iter().any(|s| !positive(*s)) {
        return LinearFit::invalid();
    }
    let w: Vec<f64> = sigma_y.iter().map(|s| 1.0 / (s * s)).collect();
    let sw: f64 = w.iter().sum();
    let xm = w.iter().zip(x).map(|(w, x)| w * x).sum::<f64>() / sw;
    let ym = w.iter().zip(y).map(|(w, y)| w * y).sum::<f64>() / sw;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for ((wi, xi), yi) in w.iter().zip(x).zip(y) {
        sxx += wi * (xi - xm) * (xi - xm);
        sxy += wi * (xi - xm) * (yi - ym);
    }
    if !positive(sxx) {
        return LinearFit::invalid();
    }
    let slope = sxy / sxx;
    let intercept = ym - slope * xm;
    let rss: f64 = w
        .iter()
        .zip(x)
        .zip(y)
        .map(|((wi, xi), yi)| {
            let r = yi - intercept - slope * xi;
            wi * r * r
        })
        .sum();
    LinearFit {
        slope,
        intercept,
        // Var(b) = 1/Σw(x−x̄_w)² = S/Δ ; Var(a) = 1/S + x̄_w² Var(b) = S_xx/Δ
        slope_se: (1.0 / sxx).sqrt(),
        intercept_se: (1.0 / sw + xm * xm / sxx).sqrt(),
        dof: n as f64 - 2.0,
        rss,
    }
}

/// OLS fit of ln y against ln x; the slope is the observed power-law exponent
/// (convergence order). Preconditions as [`linear_fit`], and all x, y > 0
/// (otherwise NaN fields).
pub fn loglog_fit(x: &[f64], y: &[f64]) -> LinearFit {
    if x.iter().chain(y).any(|v| !positive(*v)) {
        return LinearFit::invalid();
    }
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    linear_fit(&lx, &ly)
}

/// One-sample Kolmogorov–Smirnov statistic D = sup_x |F_n(x) − F(x)|,
/// computed as max_i max(i/n − F(x_(i)), F(x_(i)) − (i − 1)/n) over the sorted
/// sample. Precondition: no NaN samples; 0 for an empty sample.
pub fn ks_statistic<F: Fn(f64) -> f64>(samples: &[f64], cdf: F) -> f64 {
    let mut s = samples.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len() as f64;
    s.iter().enumerate().fold(0.0, |d, (i, &x)| {
        let f = cdf(x);
        let up = (i as f64 + 1.0) / n - f;
        let lo = f - i as f64 / n;
        d.max(up).max(lo)
    })
}

/// Asymptotic Kolmogorov survival function Q_KS(λ) = P(K > λ)
/// = 2 Σ_{j≥1} (−1)^{j−1} e^{−2j²λ²}, using for λ < 1.18 the equivalent
/// Jacobi-theta form 1 − (√(2π)/λ) Σ_{j≥1} e^{−(2j−1)²π²/(8λ²)}.
pub fn kolmogorov_sf(lambda: f64) -> f64 {
    use std::f64::consts::PI;
    if !positive(lambda) {
        return 1.0;
    }
    if lambda < 1.18 {
        let s: f64 = (1..=8)
            .map(|j| {
                let m = (2 * j - 1) as f64;
                (-m * m * PI * PI / (8.0 * lambda * lambda)).exp()
            })
            .sum();
        (1.0 - (2.0 * PI).sqrt() / lambda * s).clamp(0.0, 1.0)
    } else {
        let s: f64 = (1..=100)
            .map(|j| {
                let jf = j as f64;
                let sign = if j % 2 == 1 { 1.0 } else { -1.0 };
                sign * (-2.0 * jf * jf * lambda * lambda).exp()
            })
            .sum();
        (2.0 * s).clamp(0.0, 1.0)
    }
}

/// KS p-value for statistic `d` from `n` samples, with the usual small-n
/// correction (Stephens 1970; Numerical Recipes §14.3):
/// p = Q_KS((√n + 0.12 + 0.11/√n) d). For large n the 5 % critical value is
/// d ≈ 1.358/√n. Precondition: n ≥ 1.
pub fn ks_p_value(d: f64, n: usize) -> f64 {
    let sn = (n as f64).sqrt();
    kolmogorov_sf((sn + 0.12 + 0.11 / sn) * d)
}

/// Pearson χ² goodness of fit: statistic Σ (O − E)²/E with k − 1 degrees of
/// freedom, p = P(χ²_{k−1} ≥ statistic) from statrs. Preconditions: equal
/// lengths k ≥ 2, all expected > 0 (otherwise NaN, NaN).
pub fn chi_square_gof(counts: &[f64], expected: &[f64]) -> (f64, f64) {
    let dof = counts.len().saturating_sub(1);
    chi_square_gof_with_dof(counts, expected, dof)
}

/// As [`chi_square_gof`] with explicit degrees of freedom (e.g. k − 1 − number
/// of fitted parameters). Precondition: `dof >= 1`.
pub fn chi_square_gof_with_dof(counts: &[f64], expected: &[f64], dof: usize) -> (f64, f64) {
    if counts.len() != expected.len() || counts.len() < 2 || expected.iter().any(|e| !positive(*e))
    {
        return (f64::NAN, f64::NAN);
    }
    let stat: f64 = counts
        .iter()
        .zip(expected)
        .map(|(o, e)| (o - e) * (o - e) / e)
        .sum();
    let p = match ChiSquared::new(dof as f64) {
        Ok(c) if dof >= 1 => c.sf(stat),
        _ => f64::NAN,
    };
    (stat, p)
}

#[cfg(test)]
mod tests {

    #[test]
    fn family_factor_is_the_bonferroni_normal_quantile() {
        // Φ⁻¹(1 − 1e-3/2) = 3.2905, Φ⁻¹(1 − 1e-3/7112) = 5.136 (n = 3556)
        assert!((family_factor(1, 1e-3, 0.0) - 3.2905).abs() < 1e-3);
        assert!((family_factor(3556, 1e-3, 0.0) - 5.136).abs() < 1e-3);
        assert_eq!(family_factor(1, 1e-3, 4.0), 4.0);
        assert!(family_factor(0, 1e-3, 4.0).is_nan());
    }

    #[test]
    fn t_factor_matches_tables_and_normal_limit() {
        // Normal limit (Φ(4) = 1 − 3.167e-5) and t_15 at that probability (5.48).
        assert!((t_factor(1e7, 4.0) - 4.0).abs() < 1e-4);
        let f15 = t_factor(15.0, 4.0);
        assert!(f15 > 5.3 && f15 < 5.7, "{f15}");
        // t_{∞}(0.975) = 1.96 ↔ z = 1.96; t_{10}(0.975) = 2.228 (standard table).
        assert!((t_factor(10.0, 1.959964) - 2.228).abs() < 2e-3);
        assert!(t_factor(0.5, 4.0).is_nan());
    }

    use super::*;

    #[test]
    fn mean_se_hand_values() {
        let m = MeanSe::from_samples(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.n, 4);
        assert!((m.mean - 2.5).abs() < 1e-15);
        // s² = 5/3, se = √(5/12)
        assert!((m.se - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert!(MeanSe::from_samples(&[]).mean.is_nan());
        assert!(MeanSe::from_samples(&[1.0]).se.is_nan());
        assert!((m.z_score(2.0) - 0.5 / m.se).abs() < 1e-15);
    }

    #[test]
    fn welford_matches_two_pass_and_merge() {
        let data: Vec<f64> = (0..1000)
            .map(|i| 1e6 + ((i * 37) % 101) as f64 * 0.01)
            .collect();
        let mut w = Welford::new();
        data.iter().for_each(|&x| w.push(x));
        let m = MeanSe::from_samples(&data);
        assert!((w.mean() - m.mean).abs() < 1e-9);
        assert!((w.se() - m.se).abs() < 1e-12);
        let (mut a, mut b) = (Welford::new(), Welford::new());
        data[..300].iter().for_each(|&x| a.push(x));
        data[300..].iter().for_each(|&x| b.push(x));
        a.merge(&b);
        assert_eq!(a.count(), 1000);
        assert!((a.mean() - m.mean).abs() < 1e-9);
        assert!((a.variance() - w.variance()).abs() < 1e-10);
        assert!(Welford::new().mean().is_nan());
    }

    #[test]
    fn ols_exact_line_has_zero_error() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.5];
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 0.5 * v).collect();
        let f = linear_fit(&x, &y);
        assert!((f.slope + 0.5).abs() < 1e-14 && (f.intercept - 2.0).abs() < 1e-14);
        assert!(f.slope_se.abs() < 1e-14 && f.intercept_se.abs() < 1e-14);
        assert_eq!(f.dof, 3.0);
    }

    #[test]
    fn ols_hand_dataset() {
        // x = 1..5, y = (2,4,5,4,5): b = 0.6, a = 2.2, RSS = 2.4, s² = 0.8,
        // Sxx = 10: se(b) = √0.08, se(a) = √(0.8·(0.2 + 0.9)) = √0.88.
        let f = linear_fit(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 5.0, 4.0, 5.0]);
        assert!((f.slope - 0.6).abs() < 1e-14);
        assert!((f.intercept - 2.2).abs() < 1e-14);
        assert!((f.rss - 2.4).abs() < 1e-13);
        assert!((f.slope_se - 0.08f64.sqrt()).abs() < 1e-14);
        assert!((f.intercept_se - 0.88f64.sqrt()).abs() < 1e-14);
        // t_{3, 0.975} = 3.182446305...
        let (lo, hi) = f.slope_ci(0.95);
        let half = 3.182_446_305_284_263 * 0.08f64.sqrt();
        assert!((lo - (0.6 - half)).abs() < 1e-8 && (hi - (0.6 + half)).abs() < 1e-8);
        assert!(linear_fit(&[1.0, 1.0], &[1.0, 2.0]).slope.is_nan());
        assert!(linear_fit(&[1.0, 2.0], &[1.0]).slope.is_nan());
    }

    #[test]
    fn weighted_hand_dataset() {
        // x = (0,1,2), y = (1,3,2), σ = (1,1,0.5): w = (1,1,4), S = 6, Sx = 9,
        // Sxx = 17, Sy = 12, Sxy = 19, Δ = 21: b = 6/21, a = 33/21,
        // se(b) = √(6/21), se(a) = √(17/21).
        let f = weighted_linear_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 2.0], &[1.0, 1.0, 0.5]);
        assert!((f.slope - 6.0 / 21.0).abs() < 1e-14);
        assert!((f.intercept - 33.0 / 21.0).abs() < 1e-14);
        assert!((f.slope_se - (6.0f64 / 21.0).sqrt()).abs() < 1e-14);
        assert!((f.intercept_se - (17.0f64 / 21.0).sqrt()).abs() < 1e-14);
        assert!(weighted_linear_fit(&[0.0, 1.0], &[1.0, 2.0], &[1.0, 0.0])
            .slope
            .is_nan());
    }

    #[test]
    fn loglog_recovers_power() {
        let x = [0.1, 0.05, 0.025, 0.0125];
        let y: Vec<f64> = x.iter().map(|h: &f64| 3.0 * h.powi(2)).collect();
        let f = loglog_fit(&x, &y);
        assert!((f.slope - 2.0).abs() < 1e-13);
        assert!((f.intercept - 3.0f64.ln()).abs() < 1e-12);
        assert!(loglog_fit(&[1.0, -1.0], &[1.0, 1.0]).slope.is_nan());
    }

    #[test]
    fn ks_statistic_hand_value() {
        // Sorted (0.1, 0.4, 0.7) vs U(0,1): D = max(1/3−0.1, 2/3−0.4, 1−0.7) = 0.3.
        let d = ks_statistic(&[0.7, 0.1, 0.4], |x| x.clamp(0.0, 1.0));
        assert!((d - 0.3).abs() < 1e-15);
    }

    #[test]
    fn kolmogorov_distribution_values() {
        // Classical critical values: Q(1.3581) = 0.05, Q(1.2238) = 0.10,
        // Q(1.6276) = 0.01, Q(1.0) = 0.26999967.
        assert!((kolmogorov_sf(1.3581) - 0.05).abs() < 2e-5);
        assert!((kolmogorov_sf(1.2238) - 0.10).abs() < 5e-5);
        assert!((kolmogorov_sf(1.6276) - 0.01).abs() < 2e-6);
        assert!((kolmogorov_sf(1.0) - 0.269_999_67).abs() < 1e-7);
        // both branches agree at the switch
        let a = kolmogorov_sf(1.18 - 1e-12);
        let b = kolmogorov_sf(1.18 + 1e-12);
        assert!((a - b).abs() < 1e-10);
        assert_eq!(kolmogorov_sf(0.0), 1.0);
    }

    #[test]
    fn ks_p_value_critical_d() {
        // Large n: the 5 % critical value is d ≈ 1.358/√n.
        for n in [10_000usize, 1_000_000] {
            let p = ks_p_value(1.358 / (n as f64).sqrt(), n);
            assert!((p - 0.05).abs() < 6e-4, "n={n}: p={p}");
        }
        // Any n: d = 1.3581/(√n + 0.12 + 0.11/√n) gives p = 0.05 by construction
        // of the small-n correction; at n = 100 the uncorrected 1.358/√n is
        // therefore significant at a level below 5 %.
        for n in [5usize, 20, 100] {
            let sn = (n as f64).sqrt();
            let p = ks_p_value(1.3581 / (sn + 0.12 + 0.11 / sn), n);
            assert!((p - 0.05).abs() < 1e-5, "n={n}: p={p}");
        }
        assert!(ks_p_value(1.358 / 10.0, 100) < 0.05);
    }

    #[test]
    fn chi_square_hand_value() {
        // stat = (100 + 0 + 100)/20 = 10; 2 dof: p = e^{−5}.
        let (s, p) = chi_square_gof(&[10.0, 20.0, 30.0], &[20.0, 20.0, 20.0]);
        assert!((s - 10.0).abs() < 1e-14);
        assert!((p - (-5.0f64).exp()).abs() < 1e-12);
        assert!(chi_square_gof(&[1.0], &[1.0]).0.is_nan());
    }
}
