//! Spring force laws for the connectors of a bead-spring chain.
//!
//! Dimensionless form (METHOD.md §1.2): lengths in √(kT/H), forces in √(kTH).
//! The connector tension is **F**(**Q**) = f(Q) **Q** with
//!
//! * Hookean: f = 1, energy φ = Q²/2, no maximum extension;
//! * FENE (Warner): f = 1/(1 − Q²/b), energy φ = −(b/2) ln(1 − Q²/b), maximum extension √b.

/// The FENE (Warner) force factor f = 1/(1 − Q²/b), evaluated as b/(b − Q²) (one division):
/// the one definition of the law's factor. Every path that evaluates f calls it: the scalar
/// integrators through [`Spring::factor`], the lane kernels of `integrator::lanes` and
/// `integrator::fene_x`, the residual checks and the Kramers stress means. Meaningful for
/// Q² < b only (the callers keep Q² < b or select such lanes away).
#[inline(always)]
pub fn fene_factor(q2: f64, b: f64) -> f64 {
    b / (b - q2)
}

/// A spring law. `b` is the dimensionless FENE extensibility parameter b = H Q₀²/kT (per spring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spring {
    /// Linear spring, f = 1.
    Hookean,
    /// Warner FENE spring, f = 1/(1 − Q²/b), b > 0.
    Fene { b: f64 },
}

impl Spring {
    /// Force factor f(Q²) such that **F** = f **Q**.
    /// For FENE the caller must guarantee Q² < b; beyond that the value is meaningless
    /// (the integrators check extension before calling this).
    #[inline(always)]
    pub fn factor(&self, q2: f64) -> f64 {
        match *self {
            Spring::Hookean => 1.0,
            Spring::Fene { b } => fene_factor(q2, b),
        }
    }

    /// Spring potential energy φ(Q) in kT.
    pub fn energy(&self, q2: f64) -> f64 {
        match *self {
            Spring::Hookean => 0.5 * q2,
            Spring::Fene { b } => -0.5 * b * (1.0 - q2 / b).ln(),
        }
    }

    /// Maximum extension √b (None for Hookean springs).
    pub fn max_extension(&self) -> Option<f64> {
        match *self {
            Spring::Hookean => None,
            Spring::Fene { b } => Some(b.sqrt()),
        }
    }

    /// Whether the spring is Hookean (linear corrector, no root solve).
    #[inline(always)]
    pub fn is_hookean(&self) -> bool {
        matches!(self, Spring::Hookean)
    }

    /// The FENE extensibility b (None for Hookean springs, b → ∞).
    pub fn extensibility(&self) -> Option<f64> {
        match *self {
            Spring::Hookean => None,
            Spring::Fene { b } => Some(b),
        }
    }

    /// Equilibrium mean square length ⟨Q²⟩: 3 (Hookean), 3b/(b+5) (FENE). METHOD.md §7.1.
    pub fn equilibrium_q2(&self) -> f64 {
        match *self {
            Spring::Hookean => 3.0,
            Spring::Fene { b } => 3.0 * b / (b + 5.0),
        }
    }

    /// Solve the implicit own-spring equation **Q** + c f(Q) **Q** = **Γ** for **Q** (c > 0).
    ///
    /// Hookean: **Q** = **Γ**/(1 + c). FENE: **Q** ∥ **Γ**, **Q** = (q/|Γ|)**Γ** where q is the
    /// unique root in [0, √b) of h(q) = q(1 + c/(1 − q²/b)) − |Γ| (equivalently the middle
    /// root of q³ − |Γ|q² − b(1+c)q + b|Γ| = 0; METHOD.md §3.1, Somasi et al. 2002).
    /// h is strictly increasing and convex on [0, √b), so Newton from a point right of the
    /// root converges monotonically; the bracket [lo, hi) keeps every iterate inside (0, √b).
    /// `q_guess` (e.g. the previous iterate's length) only affects the iteration count.
    #[inline]
    pub fn solve_implicit(&self, g: [f64; 3], c: f64, q_guess: f64) -> [f64; 3] {
        match *self {
            Spring::Hookean => {
                let s = 1.0 / (1.0 + c);
                [g[0] * s, g[1] * s, g[2] * s]
            }
            Spring::Fene { b } => {
                let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                if gn == 0.0 {
                    return [0.0; 3];
                }
                let q = fene_root(gn, c, b, q_guess);
                let s = q / gn;
                [g[0] * s, g[1] * s, g[2] * s]
            }
        }
    }
}

pub use super::fene::fene_root;

#[cfg(test)]
mod tests {
    use super::*;

    /// F = ∇φ: central differences of `energy` against `factor`·Q, componentwise, for
    /// Hookean and FENE (b = 2, 50) springs from Q → 0 to |Q| = 0.95√b. The step
    /// h = 1e-6·max(1, |Q|) leaves a truncation error ~h²φ''' and a cancellation error
    /// ~1e-16 φ/h; 1e-6 relative (of |F| + 1) covers both with a margin of ~100
    /// (measured 2026-12-15: largest 3e-9 at |Q|/√b = 0.95, b = 2).
    #[test]
    fn force_is_the_gradient_of_the_energy() {
        for sp in [
            Spring::Hookean,
            Spring::Fene { b: 2.0 },
            Spring::Fene { b: 50.0 },
        ] {
            let qmax = sp.max_extension().unwrap_or(10.0) * 0.95;
            for &frac in &[1e-3, 0.1, 0.5, 0.8, 0.9, 1.0] {
                let dir = [0.48, -0.6, 0.64]; // unit vector
                let q = [
                    dir[0] * frac * qmax,
                    dir[1] * frac * qmax,
                    dir[2] * frac * qmax,
                ];
                let q2 = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                let f = sp.factor(q2(q));
                let fmag = f * q2(q).sqrt();
                let h = 1e-6 * q2(q).sqrt().max(1.0);
                for c in 0..3 {
                    let (mut qp, mut qm) = (q, q);
                    qp[c] += h;
                    qm[c] -= h;
                    let fd = (sp.energy(q2(qp)) - sp.energy(q2(qm))) / (2.0 * h);
                    let err = (fd - f * q[c]).abs() / (fmag + 1.0);
                    assert!(
                        err < 1e-6,
                        "{sp:?} |Q| = {} c {c}: fd {fd} vs {}",
                        frac * qmax,
                        f * q[c]
                    );
                }
            }
        }
    }

    /// The Hookean and FENE own-spring solves satisfy Q + c f(Q) Q = Γ.
    #[test]
    fn solve_implicit_solves_the_own_spring_equation() {
        let g = [3.0, -1.0, 0.5];
        for sp in [
            Spring::Hookean,
            Spring::Fene { b: 2.0 },
            Spring::Fene { b: 50.0 },
        ] {
            for c in [1e-3, 0.05, 1.0] {
                let q = sp.solve_implicit(g, c, 0.0);
                let f = sp.factor(q.iter().map(|v| v * v).sum());
                for k in 0..3 {
                    assert!(
                        (q[k] + c * f * q[k] - g[k]).abs() < 1e-12 * 4.0,
                        "{sp:?} c {c}"
                    );
                }
            }
        }
    }
}
