//! The FENE implicit solves (METHOD.md §3.1), one safeguarded Newton for both forms:
//!
//! * [`fene_root`]: the own-spring equation q(1 + c/(1 − q²/b)) = |Γ| in the length q
//!   (no flow term in the solve; the cubic of Somasi et al. 2002);
//! * [`fene_flow_solve`]: the same equation with the implicit flow term, in the unknown
//!   s = 1 + c f(Q) (polynomial P(s), see there).
//!
//! Both iterate [`SafeNewton`]: Newton steps kept inside a shrinking sign bracket, bisection
//! when a step leaves it; the two differ only in the stopping rule ([`NewtonRule`]).

use super::integrator::mat3::{dot, mv, Mat3};

/// Relative safety margin below √b used only if round-off lands a root exactly on √b.
/// The bracketed root solve below never needs it in exact arithmetic (METHOD.md §3.1).
const FENE_EDGE: f64 = 1.0e-15;

/// Stopping rule of a [`SafeNewton`] iteration.
pub(crate) struct NewtonRule {
    /// Stop after a Newton step |x_new − x| ≤ `step_tol`·(x_new − `shift`).
    pub step_tol: f64,
    /// Origin of the relative step test (0 for q, 1 for s).
    pub shift: f64,
    /// Stop when the bracket is below `bracket_tol`·hi.
    pub bracket_tol: f64,
}

/// q-form rule: near the pole at √b convergence is not yet quadratic when steps are ~1e-8·q
/// (b = 2, |Γ| = 316 left q wrong by 3e-9), so stop only on a step below 1e-14·q.
pub(crate) const Q_RULE: NewtonRule = NewtonRule {
    step_tol: 1e-14,
    shift: 0.0,
    bracket_tol: 2.0 * f64::EPSILON,
};

/// s-form rule: quadratic convergence, a Newton step below 1e-9 (s − 1) leaves ~1e-18
/// relative error.
pub(crate) const S_RULE: NewtonRule = NewtonRule {
    step_tol: 1e-9,
    shift: 1.0,
    bracket_tol: 4.0 * f64::EPSILON,
};

/// State of one safeguarded Newton iteration on h(x) (h increasing through its root) over
/// the bracket [lo, hi) (hi may be +∞: then a failed step doubles lo).
#[derive(Clone, Copy)]
pub(crate) struct SafeNewton {
    pub x: f64,
    pub lo: f64,
    pub hi: f64,
    pub done: bool,
}

impl SafeNewton {
    /// Start of the s-form: s ∈ [1 + c, ∞), from the guess if admissible.
    #[inline(always)]
    pub fn start_s(s_guess: f64, c: f64) -> Self {
        let lo = 1.0 + c;
        let x = if s_guess > lo && s_guess.is_finite() {
            s_guess
        } else {
            lo * (1.0 + 1e-3)
        };
        SafeNewton {
            x,
            lo,
            hi: f64::INFINITY,
            done: false,
        }
    }

    /// One update from h(x), h'(x) at the current x.
    #[inline(always)]
    pub fn update(&mut self, hv: f64, dh: f64, rule: &NewtonRule) {
        let xv = self.x;
        if hv == 0.0 {
            self.done = true;
            return;
        }
        if hv > 0.0 {
            self.hi = xv;
        } else {
            self.lo = xv;
        }
        let step = if dh > 0.0 { hv / dh } else { f64::NAN };
        // A Newton step below round-off at the current iterate: converged here (without this
        // a step that lands exactly on the bracket end would trigger a needless bisection).
        if step.abs() <= 4.0 * f64::EPSILON * xv {
            self.done = true;
            return;
        }
        let mut xn = xv - step;
        let newton = xn > self.lo && xn < self.hi;
        if !newton {
            xn = if self.hi.is_finite() {
                0.5 * (self.lo + self.hi)
            } else {
                2.0 * self.lo
            };
        }
        self.done = (newton && (xn - xv).abs() <= rule.step_tol * (xn - rule.shift))
            || (self.hi.is_finite() && (self.hi - self.lo) <= rule.bracket_tol * self.hi);
        self.x = xn;
    }
}

/// The root q ∈ [0, √b) of q(1 + c/(1 − q²/b)) = gn, by safeguarded Newton.
/// Returns a value strictly below √b (clamped to √b(1 − 1e-15) only if round-off would
/// otherwise reach √b, which a test checks does not happen for |Γ| up to 1e8).
/// h(q) = q + cq/(1 − q²/b) − gn is strictly increasing and convex on [0, √b), so Newton
/// from a point right of the root converges monotonically; `q_guess` only affects the
/// iteration count.
#[inline]
pub fn fene_root(gn: f64, c: f64, b: f64, q_guess: f64) -> f64 {
    let sb = b.sqrt();
    let inv_b = 1.0 / b;
    // Bracket: h(0) = −gn < 0, h → +∞ as q → √b; also q ≤ gn since h(gn) ≥ 0 when gn < √b.
    let hi = if gn < sb { gn } else { sb };
    // Start right of the root if possible: the guess if it is already right of it,
    // otherwise hi (when hi = gn < √b, h(hi) ≥ 0).
    let mut q = if q_guess > 0.0 && q_guess < hi {
        q_guess
    } else {
        hi
    };
    if q >= sb {
        q = 0.5 * sb;
    }
    let mut nt = SafeNewton {
        x: q,
        lo: 0.0,
        hi,
        done: false,
    };
    for _ in 0..100 {
        let q = nt.x;
        let e = 1.0 - q * q * inv_b;
        let hv = q + c * q / e - gn;
        let dh = 1.0 + c * (1.0 + q * q * inv_b) / (e * e);
        nt.update(hv, dh, &Q_RULE);
        if nt.done {
            break;
        }
    }
    if nt.x >= sb {
        sb * (1.0 - FENE_EDGE)
    } else {
        nt.x
    }
}

/// The coefficients of the implicit flow operator sI − K of one step (K = ½Δt κⁿ⁺¹):
/// adj(sI − K) = s²I + s·adj1 + adj2, det(sI − K) = s³ − t1 s² + t2 s − t3.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FlowPoly {
    pub adj1: Mat3,
    pub adj2: Mat3,
    pub t1: f64,
    pub t2: f64,
    pub t3: f64,
}

/// Inputs of one FENE per-spring solve: **Γ** and its images under adj1, adj2.
#[derive(Clone, Copy)]
pub(crate) struct FeneSolve {
    pub g: [f64; 3],
    pub u: [f64; 3],
    pub w: [f64; 3],
}

impl FeneSolve {
    #[inline(always)]
    pub(crate) fn new(op: &FlowPoly, g: [f64; 3]) -> Self {
        FeneSolve {
            g,
            u: mv(&op.adj1, g),
            w: mv(&op.adj2, g),
        }
    }

    /// **v**(s) and D(s).
    #[inline(always)]
    pub(crate) fn vd(&self, op: &FlowPoly, sv: f64) -> ([f64; 3], f64) {
        let (g, u, w) = (self.g, self.u, self.w);
        let s2 = sv * sv;
        let v = [
            s2 * g[0] + sv * u[0] + w[0],
            s2 * g[1] + sv * u[1] + w[1],
            s2 * g[2] + sv * u[2] + w[2],
        ];
        (v, ((sv - op.t1) * sv + op.t2) * sv - op.t3)
    }

    /// P(s) and P'(s).
    #[inline(always)]
    pub(crate) fn p(&self, op: &FlowPoly, sv: f64, b: f64, c: f64) -> (f64, f64) {
        let (g, u) = (self.g, self.u);
        let (v, d) = self.vd(op, sv);
        let vp = [
            2.0 * sv * g[0] + u[0],
            2.0 * sv * g[1] + u[1],
            2.0 * sv * g[2] + u[2],
        ];
        let dp = (3.0 * sv - 2.0 * op.t1) * sv + op.t2;
        let e = sv - 1.0 - c;
        let vv = dot(v, v);
        let pv = b * e * d * d - (sv - 1.0) * vv;
        let pp = b * d * d + 2.0 * b * e * d * dp - vv - 2.0 * (sv - 1.0) * dot(v, vp);
        (pv, pp)
    }

    /// **Q** = **v**(s)/D(s), guarded so that |**Q**| < √b against round-off (a guard, not a
    /// clamp of a legitimate state: the exact root has |Q|² = b(1 − c/(s − 1)) < b).
    #[inline(always)]
    pub(crate) fn q(&self, op: &FlowPoly, sv: f64, b: f64, c: f64) -> [f64; 3] {
        let (v, d) = self.vd(op, sv);
        let id = 1.0 / d;
        let mut r = [v[0] * id, v[1] * id, v[2] * id];
        let rn2 = dot(r, r);
        if rn2 >= b {
            let x = b * (1.0 - c / (sv - 1.0));
            let sc = (x.min(b * (1.0 - 2e-15)) / rn2).sqrt();
            r = [r[0] * sc, r[1] * sc, r[2] * sc];
        }
        r
    }
}

/// FENE per-spring solve with the implicit flow term, in the unknown s = 1 + c f(Q) ≥ 1 + c:
/// with **v**(s) = adj(sI − K)**Γ** = s²**Γ** + s·adj1·**Γ** + adj2·**Γ** and D(s) = det(sI − K),
/// **Q** = **v**/D, and Q² = b(1 − c/(s − 1)) turns q = |(sI − K)⁻¹**Γ**| into the polynomial
///
///   P(s) = b(s − 1 − c)D(s)² − (s − 1)|**v**(s)|² = 0,
///
/// with P(1 + c) = −c|**v**|² ≤ 0 and P → +∞ as s → ∞. Safeguarded Newton on P (no square
/// roots, one division per iteration) from the time-n factor `s_guess`; the bracket keeps
/// s ∈ [1 + c, ∞), so |**Q**|² = b(1 − c/(s − 1)) < b. With K = 0 this is the cubic of
/// METHOD.md §3.1 multiplied by s⁴.
#[inline]
pub(crate) fn fene_flow_solve(
    op: &FlowPoly,
    g: [f64; 3],
    c: f64,
    b: f64,
    s_guess: f64,
) -> [f64; 3] {
    let fs = FeneSolve::new(op, g);
    let mut nt = SafeNewton::start_s(s_guess, c);
    for _ in 0..300 {
        let (pv, pp) = fs.p(op, nt.x, b, c);
        nt.update(pv, pp, &S_RULE);
        if nt.done {
            break;
        }
    }
    fs.q(op, nt.x, b, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The q-form root lies in [0, √b) and solves h(q) = 0 across b = 2…1000, |Γ| = 1e-6…1e3,
    /// c = 1e-4…1 and guesses on either side, as a backward error: |h(q)| ≤ 1e-13·(|Γ| +
    /// h'(q)·q), i.e. q is the exact root for data perturbed by 1e-13 relative. (Near the pole
    /// h' ~ 2c/(1 − q²/b)² is huge, so one ulp of q moves h by ε·h'·q: b = 2, |Γ| = 30,
    /// c = 1e-4 gives |h| = 2e-10 at q one ulp from the root.)
    #[test]
    fn fene_root_is_bracketed_and_solves_the_cubic() {
        for &b in &[2.0, 5.0, 10.0, 50.0, 100.0, 1000.0] {
            let sb: f64 = f64::sqrt(b);
            for &gn in &[1e-6, 1e-2, 0.5, 1.0, 3.0, 10.0, 30.0, 100.0, 1000.0] {
                for &c in &[1e-4, 1e-2, 0.05, 1.0] {
                    for &guess in &[0.0, 0.5 * sb, 0.999 * sb, 2.0 * sb] {
                        let q = fene_root(gn, c, b, guess);
                        assert!((0.0..sb).contains(&q), "b {b} gn {gn} c {c}: q {q}");
                        let e = 1.0 - q * q / b;
                        let h = q + c * q / e - gn;
                        let dh = 1.0 + c * (1.0 + q * q / b) / (e * e);
                        assert!(
                            h.abs() <= 1e-13 * (gn + dh * q),
                            "b {b} gn {gn} c {c}: h {h:e}"
                        );
                    }
                }
            }
        }
    }

    /// With K = 0 the s-form flow solve gives the same spring as the q-form root.
    #[test]
    fn flow_solve_without_flow_matches_the_root() {
        let op = FlowPoly::default();
        for &b in &[2.0, 50.0, 1000.0] {
            for &gn in &[0.3, 3.0, 300.0] {
                let c = 0.05;
                let g = [gn * 0.6, gn * 0.8, 0.0];
                let q = fene_flow_solve(&op, g, c, b, 1.0 + c);
                let qn = dot(q, q).sqrt();
                let r = fene_root(gn, c, b, 0.0);
                assert!((qn - r).abs() <= 1e-12 * r, "b {b} gn {gn}: {qn} vs {r}");
                assert!(qn * qn < b);
            }
        }
    }
}
