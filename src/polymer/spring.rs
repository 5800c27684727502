//! Spring force laws for the connectors of a bead-spring chain.
//!
//! Dimensionless form (METHOD.md §1.2): lengths in √(kT/H), forces in √(kTH).
//! The connector tension is **F**(**Q**) = f(Q) **Q** with
//!
//! * Hookean: f = 1, energy φ = Q²/2, no maximum extension;
//! * FENE (Warner): f = 1/(1 − Q²/b), energy φ = −(b/2) ln(1 − Q²/b), maximum extension √b.

/// A spring law. `b` is the dimensionless FENE extensibility parameter b = H Q₀²/kT (per spring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spring {
    /// Linear spring, f = 1.
    Hookean,
    /// Warner FENE spring, f = 1/(1 − Q²/b), b > 0.
    Fene { b: f64 },
}

/// Relative safety margin below √b used only if round-off lands a root exactly on √b.
/// The bracketed root solve below never needs it in exact arithmetic (METHOD.md §3.1).
const FENE_EDGE: f64 = 1.0e-15;

impl Spring {
    /// Force factor f(Q²) such that **F** = f **Q**.
    /// For FENE the caller must guarantee Q² < b; beyond that the value is meaningless
    /// (the integrators check extension before calling this).
    #[inline(always)]
    pub fn factor(&self, q2: f64) -> f64 {
        match *self {
            Spring::Hookean => 1.0,
            Spring::Fene { b } => 1.0 / (1.0 - q2 / b),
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

/// The root q ∈ [0, √b) of q(1 + c/(1 − q²/b)) = gn, by safeguarded Newton.
/// Returns a value strictly below √b (clamped to √b(1 − 1e-15) only if round-off would
/// otherwise reach √b, which a test checks does not happen for |Γ| up to 1e8).
#[inline]
pub fn fene_root(gn: f64, c: f64, b: f64, q_guess: f64) -> f64 {
    let sb = b.sqrt();
    let inv_b = 1.0 / b;
    // Bracket: h(0) = −gn < 0, h → +∞ as q → √b; also q ≤ gn since h(gn) ≥ 0 when gn < √b.
    let mut lo = 0.0_f64;
    let mut hi = if gn < sb { gn } else { sb };
    let h = |q: f64| {
        let e = 1.0 - q * q * inv_b;
        (q + c * q / e - gn, e)
    };
    // Start right of the root if possible: the guess if it is already right of it,
    // otherwise hi (when hi = gn < √b, h(hi) ≥ 0).
    let mut q = if q_guess > 0.0 && q_guess < hi {
        q_guess
    } else {
        hi
    };
    if q >= sb {
        q = 0.5 * (lo + sb);
    }
    for _ in 0..100 {
        let (hv, e) = h(q);
        if hv == 0.0 {
            return q;
        }
        if hv > 0.0 {
            hi = q;
        } else {
            lo = q;
        }
        let dh = 1.0 + c * (1.0 + q * q * inv_b) / (e * e);
        let step = hv / dh;
        // a Newton step below round-off: converged at q
        if step.abs() <= 4.0 * f64::EPSILON * q {
            break;
        }
        let mut qn = q - step;
        let newton = qn > lo && qn < hi;
        if !newton {
            qn = 0.5 * (lo + hi);
        }
        // Stop on a Newton step below 1e-14·q: near the pole at √b convergence is not yet
        // quadratic when steps are ~1e-8·q (b = 2, |Γ| = 316 left q wrong by 3e-9).
        let done = (newton && (qn - q).abs() <= 1e-14 * qn) || hi - lo <= 2.0 * f64::EPSILON * hi;
        q = qn;
        if done {
            break;
        }
    }
    if q >= sb {
        sb * (1.0 - FENE_EDGE)
    } else {
        q
    }
}
