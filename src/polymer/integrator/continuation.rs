//! Pseudo-arclength continuation in the flow strength: the last-resort solve of a FENE
//! chain's corrector when the Gauss–Seidel sweep and Newton from the sweep's iterate and
//! from **Q**ⁿ all fail (FENE b = 2, Wi = 1000, Δt = 0.1 λ_H: ~1 chain in 10⁴ per step).
//!
//! **Why Newton alone is not enough (measured 2026-12-15, b = 2, M = 4, Wi = 1000, Δt = 0.1,
//! the chains the quick tier of `polymer_extreme_strong_flow` stopped on).** The failures
//! are not round-off: Newton from **Q**ⁿ stalls at ‖**R**‖ ≈ 4.9 where the Jacobian becomes
//! singular (a local minimum of ‖**R**‖ that is not a root), because the root has a spring
//! flipped by the shear (Q_x of spring 1 from +1.41 to −1.39 in one step; forces f ≈ 30–80,
//! far below the round-off regime). Natural continuation of the roots of
//!
//!   **R**(**F**, t) = (I − tK)**Q**(**F**) + aθA**F** − **b** = 0,  K = ½Δtκⁿ⁺¹,
//!
//! from t = 0 reaches t = 1 for one such chain (det J > 0 on the whole path) but for another
//! the path folds back at t = 0.4255 (det J changes sign): no method that only moves t
//! forward can follow it. Arclength continuation follows the curve through its folds.
//!
//! **Why it must succeed.** In the force unknowns (**Q**(**F**) = g(|**F**|)**F**, the
//! inverse of **F** = f(Q)**Q**, so every **F** ∈ ℝ³ is admissible and |**Q**| < √b by
//! construction) **R**(·, 0) is the gradient of the strictly convex
//! Σᵢ U*(**F**ᵢ) + ½aθ**F**ᵀA**F** − **b**·**F** (U* the conjugate of the FENE potential):
//! one root, nonsingular. Roots cannot escape to infinity for t ∈ [0, 1] (‖A**F**‖ ≥
//! λ_min(A)‖**F**‖ while (I − tK)**Q** stays bounded), so the solution curve through (**F**₀, 0)
//! is a compact arc that cannot return to t = 0 (unique root there) and therefore reaches
//! t = 1 (the probability-one homotopy argument of Chow, Mallet-Paret & Yorke 1978, for a
//! regular curve). The continuation tracks it with a tangent predictor and a Newton
//! corrector on the bordered system; at the first crossing of t = 1 the chain Newton of
//! [`super::newton`] polishes the root to the corrector tolerance.
//!
//! Dense LU (nalgebra) on the (3(M−1)+1)² bordered system: this path is rare, so clarity
//! wins over the block-tridiagonal structure.

use super::mat3::{dot, Mat3};
use super::newton::{force_residual, q_of_force, NewtonWork, MAX_NEWTON};
use super::ChainIntegrator;
use nalgebra::{DMatrix, DVector};

/// Corrector iterations per continuation step before the step is halved.
const CORRECTOR_IT: usize = 8;
/// The passes of the continuation: (smallest cosine of the angle between consecutive
/// tangents of an accepted step, step budget). Measured 2026-12-15 on four chains the
/// sweep and Newton could not solve (b = 2, M = 4, Wi = 1000, Δt = 0.1): with cos ≥ 0.99
/// three reach t = 1 in 260–560 linear solves and one cycles on a closed branch it jumped
/// to (t between 0.63 and 0.81 for 5000 steps); with 0.999 all four reach it (580–1590
/// solves, the same roots as with 0.9999 at 1440–4100).
const PASSES: [(f64, usize); 2] = [(0.99, 300), (0.999, 5000)];
/// Smallest arclength step, relative to the metric scale σ, before giving up.
const MIN_STEP: f64 = 1e-9;

/// The continuation state: forces F (3·ns) then the scaled parameter σt.
struct Curve<'a> {
    ns: usize,
    b: f64,
    a_th: f64,
    k: Mat3,
    base: &'a [[f64; 3]],
    /// Metric weight of t (so that a unit step in t counts like a change of σ in the forces).
    sigma: f64,
}

impl Curve<'_> {
    fn forces(&self, x: &DVector<f64>) -> Vec<[f64; 3]> {
        (0..self.ns)
            .map(|i| [x[3 * i], x[3 * i + 1], x[3 * i + 2]])
            .collect()
    }

    fn t(&self, x: &DVector<f64>) -> f64 {
        x[3 * self.ns] / self.sigma
    }

    fn k_at(&self, t: f64) -> Mat3 {
        let mut k = self.k;
        for row in k.iter_mut() {
            for v in row.iter_mut() {
                *v *= t;
            }
        }
        k
    }

    /// **R**(**F**, t) (3·ns entries).
    fn residual(&self, x: &DVector<f64>) -> DVector<f64> {
        let f = self.forces(x);
        let q: Vec<[f64; 3]> = f.iter().map(|v| q_of_force(*v, self.b)).collect();
        let mut r = vec![[0.0; 3]; self.ns];
        force_residual(&self.k_at(self.t(x)), self.a_th, self.base, &f, &q, &mut r);
        DVector::from_iterator(3 * self.ns, r.into_iter().flatten())
    }

    /// The bordered Jacobian: rows 0..3ns are [∂**R**/∂**F** | ∂**R**/∂(σt)], the last row
    /// is `border`ᵀ.
    fn bordered(&self, x: &DVector<f64>, border: &DVector<f64>) -> DMatrix<f64> {
        let (ns, b) = (self.ns, self.b);
        let n = 3 * ns;
        let t = self.t(x);
        let kt = self.k_at(t);
        let mut m = DMatrix::zeros(n + 1, n + 1);
        for i in 0..ns {
            let f = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
            // Gᵢ = ∂Qᵢ/∂Fᵢ = gI + 2g'FFᵀ (see newton.rs)
            let sig = (1.0 + 4.0 * dot(f, f) / b).sqrt();
            let g = 2.0 / (1.0 + sig);
            let gp = -4.0 / (b * sig * (1.0 + sig) * (1.0 + sig));
            let mut gm = [[0.0; 3]; 3];
            for a in 0..3 {
                for c in 0..3 {
                    gm[a][c] = 2.0 * gp * f[a] * f[c] + if a == c { g } else { 0.0 };
                }
            }
            let q = q_of_force(f, b);
            for a in 0..3 {
                for c in 0..3 {
                    // ((I − tK)G)_ac
                    let mut v = gm[a][c];
                    for (e, row) in gm.iter().enumerate() {
                        v -= kt[a][e] * row[c];
                    }
                    m[(3 * i + a, 3 * i + c)] = v;
                }
                m[(3 * i + a, 3 * i + a)] += 2.0 * self.a_th;
                if i > 0 {
                    m[(3 * i + a, 3 * (i - 1) + a)] = -self.a_th;
                }
                if i + 1 < ns {
                    m[(3 * i + a, 3 * (i + 1) + a)] = -self.a_th;
                }
                // ∂R/∂t = −K Q, per unit of σt
                let kq: f64 = (0..3).map(|e| self.k[a][e] * q[e]).sum();
                m[(3 * i + a, n)] = -kq / self.sigma;
            }
        }
        for j in 0..=n {
            m[(n, j)] = border[j];
        }
        m
    }

    /// Unit tangent (in the σ-weighted metric) oriented along `prev`.
    fn tangent(&self, x: &DVector<f64>, prev: &DVector<f64>) -> Option<DVector<f64>> {
        let n = 3 * self.ns;
        let mut rhs = DVector::zeros(n + 1);
        rhs[n] = 1.0;
        let z = self.bordered(x, prev).lu().solve(&rhs)?;
        let norm = z.norm();
        if !norm.is_finite() || norm == 0.0 {
            return None;
        }
        Some(z / norm)
    }
}

impl ChainIntegrator {
    /// Solve the chain's corrector equations by pseudo-arclength continuation in the flow
    /// (module docs), starting from the forces of `q0` (any admissible chain: Qⁿ) for the
    /// t = 0 solve. `kn1` κⁿ⁺¹, `base` the iterate-independent **b**ᵢ, `scale` =
    /// max(1, ‖**Q**ⁿ‖). Writes the solution into `q0` and returns the number of linear
    /// solves, or `None` if the curve could not be followed to t = 1.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn chain_continuation(
        &self,
        dt: f64,
        kn1: &Mat3,
        b: f64,
        base: &[[f64; 3]],
        q0: &mut [[f64; 3]],
        scale: f64,
        w: &mut NewtonWork,
    ) -> Option<u32> {
        let ns = q0.len();
        let n = 3 * ns;
        let a_th = 0.25 * dt * self.scheme.theta();
        let mut k = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                k[i][j] = 0.5 * dt * kn1[i][j];
            }
        }
        // t = 0: the convex problem, by the chain Newton (globally convergent there)
        w.prepare(ns);
        w.set_from_connectors(q0, b);
        let loose = 1e-8 * scale;
        let mut count = self.newton_core(&[[0.0; 3]; 3], a_th, b, base, loose, MAX_NEWTON, w)?;
        let fnorm = w.forces().iter().map(|v| dot(*v, *v)).sum::<f64>().sqrt();
        let cv = Curve {
            ns,
            b,
            a_th,
            k,
            base,
            sigma: fnorm.max(1.0),
        };
        let mut x0 = DVector::zeros(n + 1);
        for (i, v) in w.forces().iter().enumerate() {
            for c in 0..3 {
                x0[3 * i + c] = v[c];
            }
        }
        // a fast pass with a loose turning test first (any root it reaches is a root: the
        // polish at t = 1 checks it), then a careful one that cannot jump between branches
        for (min_cos, max_steps) in PASSES {
            let (r, c) = self.follow(&cv, &x0, min_cos, max_steps, scale, w);
            count += c;
            if r {
                q0.copy_from_slice(w.connectors());
                return Some(count);
            }
        }
        None
    }

    /// Follow the curve of `cv` from its t = 0 root `x0` until the polish at t = 1
    /// succeeds (solution in `w`, returns true) or the step budget is spent; also returns
    /// the linear solves used.
    fn follow(
        &self,
        cv: &Curve,
        x0: &DVector<f64>,
        min_cos: f64,
        max_steps: usize,
        scale: f64,
        w: &mut NewtonWork,
    ) -> (bool, u32) {
        let (ns, b, a_th, k, base) = (cv.ns, cv.b, cv.a_th, cv.k, cv.base);
        let n = 3 * ns;
        let loose = 1e-8 * scale;
        let mut count = 0u32;
        let mut x = x0.clone();
        let mut tau = DVector::zeros(n + 1);
        tau[n] = 1.0;
        let mut h = 0.1 * cv.sigma;
        let Some(mut t_here) = cv.tangent(&x, &tau) else {
            return (false, 1);
        };
        count += 1;
        for _step in 0..max_steps {
            #[cfg(test)]
            if std::env::var("CDBG").is_ok() {
                eprintln!("cont step {_step} t {:.6} h {h:.3e} F0 {:.3} {:.3}", cv.t(&x), x[0], x[1]);
            }
            // predictor along the tangent, Newton corrector on the hyperplane ⟂ τ through the
            // predicted point; the step is rejected (halved) unless the corrector contracts
            // (each correction ≤ half the previous, the first ≤ h/2) and the tangent turns by
            // less than ~8° (so the corrector cannot land on another branch of the curve)
            let xp = &x + h * &t_here;
            let mut xc = xp.clone();
            let mut ok = false;
            let mut last = 0.5 * h;
            for _ in 0..CORRECTOR_IT {
                let r = cv.residual(&xc);
                let mut rhs = DVector::zeros(n + 1);
                for j in 0..n {
                    rhs[j] = -r[j];
                }
                rhs[n] = -t_here.dot(&(&xc - &xp));
                let d = cv.bordered(&xc, &t_here).lu().solve(&rhs);
                count += 1;
                let Some(d) = d else { break };
                let dn = d.norm();
                if !dn.is_finite() || dn > last {
                    break;
                }
                last = 0.5 * dn;
                xc += &d;
                if cv.residual(&xc).norm() <= loose {
                    ok = true;
                    break;
                }
            }
            let t_next = if ok { cv.tangent(&xc, &t_here) } else { None };
            count += u32::from(ok);
            let turn_ok = t_next
                .as_ref()
                .is_some_and(|tn| tn.dot(&t_here) >= min_cos);
            if !turn_ok {
                h *= 0.5;
                if h < MIN_STEP * cv.sigma {
                    return (false, count);
                }
                continue;
            }
            if cv.t(&xc) >= 1.0 {
                // crossed t = 1: polish at t = 1 from the secant point between the two
                let (t0, t1) = (cv.t(&x), cv.t(&xc));
                let s = (1.0 - t0) / (t1 - t0);
                let xs = &x + s * (&xc - &x);
                for i in 0..ns {
                    w.v_mut()[i] = [xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]];
                }
                w.set_connectors_from_forces(b);
                if let Some(it) =
                    self.newton_core(&k, a_th, b, base, self.tol * scale, MAX_NEWTON, w)
                {
                    return (true, count + it);
                }
                // too far from the root on the curve: shorter steps near t = 1
                count += MAX_NEWTON;
                h *= 0.25;
                if h < MIN_STEP * cv.sigma {
                    return (false, count);
                }
                continue;
            }
            x = xc;
            t_here = t_next.expect("checked");
            h *= 1.5;
        }
        (false, count)
    }
}
