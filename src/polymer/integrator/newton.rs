//! Newton's method on a whole FENE chain: where the Gauss–Seidel sweep stalls or contracts
//! slowly (stiff neighbours, aθf ≳ 1: b = 2, Wi = 1000, Δt = 0.1 λ_H), the corrector's
//! chain solve.
//!
//! The corrector's fixed point (module docs of [`super`]) is **R** = 0 with
//!
//!   **R**ᵢ = (I − K)**Q**ᵢ + aθ(2**F**ᵢ − **F**ᵢ₋₁ − **F**ᵢ₊₁) − **b**ᵢ,  K = ½Δtκⁿ⁺¹,
//!
//! **b**ᵢ the iterate-independent part of Γ. **Unknowns: the spring forces F**ᵢ, with
//! **Q**ᵢ = **Q**(**F**ᵢ) = g**F**ᵢ, g = 2/(1 + √(1 + 4|**F**|²/b)) ([`q_of_force`], the
//! inverse of **F** = f(Q)**Q**): every **F** ∈ ℝ³ is admissible and |**Q**| < √b by
//! construction, and near the bound, where the connector Jacobian fI + (2f²/b)**QQ**ᵀ has
//! entries ~f² (10⁶ at f = 10³) and one ulp of **Q** moves **R** by ~εaθf²|Q|, the force
//! Jacobian stays O(1): diagonal (I − K)Gᵢ + 2aθI, off-diagonal −aθI, Gᵢ = ∂**Q**ᵢ/∂**F**ᵢ
//! (norm ≤ 1/fᵢ near the bound). One block-Thomas solve (3×3 blocks, scalar off-diagonal)
//! per iteration; a backtracking line search halves the step until ‖**R**‖ decreases
//! (Armijo, 1e-4). Converged when ‖**R**‖ ≤ ½tol·max(1, ‖**Q**ⁿ‖) evaluated in the force
//! unknowns (no pole round-off there); the stored connectors then satisfy the fixed point
//! to tol·max(1, ‖**Q**ⁿ‖) plus the round-off floor of re-evaluating **F** = f(Q)**Q**
//! ([`ChainIntegrator::fixed_point_residual_floor`]). Where Newton stalls at a minimum of
//! ‖**R**‖ that is not a root, [`super::continuation`] takes over.

use super::mat3::{dot, inv, mm, mv, Mat3, ZERO3};
use super::ChainIntegrator;
use crate::polymer::spring::fene_factor;

/// Work arrays of the chain Newton, one entry per spring.
#[derive(Debug, Clone, Default)]
pub(crate) struct NewtonWork {
    q: Vec<[f64; 3]>,
    r: Vec<[f64; 3]>,
    jac: Vec<Mat3>,
    v: Vec<[f64; 3]>,
    vtrial: Vec<[f64; 3]>,
    dinv: Vec<Mat3>,
    rp: Vec<[f64; 3]>,
    step: Vec<[f64; 3]>,
    trial: Vec<[f64; 3]>,
    rtrial: Vec<[f64; 3]>,
}

/// **R** from forces `f` and connectors `q` = Q(f) into `r`; returns ‖**R**‖².
pub(super) fn force_residual(
    k: &Mat3,
    a_th: f64,
    base: &[[f64; 3]],
    f: &[[f64; 3]],
    q: &[[f64; 3]],
    r: &mut [[f64; 3]],
) -> f64 {
    let ns = q.len();
    let mut n2 = 0.0;
    for i in 0..ns {
        let kq = mv(k, q[i]);
        for c in 0..3 {
            let mut nb = 0.0;
            if i > 0 {
                nb += f[i - 1][c];
            }
            if i + 1 < ns {
                nb += f[i + 1][c];
            }
            r[i][c] = q[i][c] - kq[c] + a_th * (2.0 * f[i][c] - nb) - base[i][c];
        }
        n2 += dot(r[i], r[i]);
    }
    n2
}

/// Newton iteration cap (each iteration is one block solve plus a short line search).
pub(super) const MAX_NEWTON: u32 = 100;

impl ChainIntegrator {
    /// Solve the FENE chain's corrector equations by safeguarded Newton from `q0` (every
    /// |**Q**ᵢ| < √b), `base` the **b**ᵢ above, `scale` = max(1, ‖**Q**ⁿ‖). Writes the solution
    /// into `q0` and returns the iteration count, or `None` (q0 untouched) if it fails.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn chain_newton(
        &self,
        dt: f64,
        kn1: &Mat3,
        b: f64,
        base: &[[f64; 3]],
        q0: &mut [[f64; 3]],
        scale: f64,
        w: &mut NewtonWork,
    ) -> Option<u32> {
        w.prepare(q0.len());
        let a_th = 0.25 * dt * self.scheme.theta();
        let mut k = ZERO3;
        for i in 0..3 {
            for j in 0..3 {
                k[i][j] = 0.5 * dt * kn1[i][j];
            }
        }
        // unknowns: the spring forces Fᵢ (every F ∈ ℝ³ is admissible), Qᵢ = g(|Fᵢ|²)Fᵢ
        // ([`q_of_force`]), so |Q| < √b always
        w.set_from_connectors(q0, b);
        let it = self.newton_core(&k, a_th, b, base, self.tol * scale, MAX_NEWTON, w)?;
        q0.copy_from_slice(&w.q);
        Some(it)
    }

    /// At most `max_it` Newton iterations on the chain equations with K = `k` (½Δtκⁿ⁺¹, or a
    /// fraction of it on the continuation path), from the forces in `w.v` (connectors
    /// `w.q`), to ‖**R**‖ ≤ `tol_abs`/2 in the force unknowns. Leaves the iterate in `w.v`,
    /// `w.q`; returns the iteration count, or `None` if it did not converge.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn newton_core(
        &self,
        k: &Mat3,
        a_th: f64,
        b: f64,
        base: &[[f64; 3]],
        tol_abs: f64,
        max_it: u32,
        w: &mut NewtonWork,
    ) -> Option<u32> {
        let ns = w.q.len();
        let k = *k;
        let q_of = |f: [f64; 3]| q_of_force(f, b);
        let e_nb = a_th;
        let mut r2 = force_residual(&k, a_th, base, &w.v, &w.q, &mut w.r);
        if !r2.is_finite() {
            return None;
        }
        let inside = |q: &[[f64; 3]]| q.iter().all(|v| dot(*v, *v) < b);
        for it in 0..max_it {
            // half the tolerance: R in the force unknowns has no pole round-off, and the
            // re-evaluation from the stored Q (fixed_point_residual) adds up to its floor
            let target = (0.5 * tol_abs).powi(2);
            if r2 <= target && inside(&w.q) {
                return Some(it);
            }
            // Jacobian in F: diagonal (I − K)Gᵢ + 2aθI, off-diagonal −aθI, with
            // Gᵢ = ∂Qᵢ/∂Fᵢ = gI + 2g'FFᵀ, g' = −4/(bσ(1 + σ)²), σ = √(1 + 4|F|²/b)
            for i in 0..ns {
                let f = w.v[i];
                let sig = (1.0 + 4.0 * dot(f, f) / b).sqrt();
                let g = 2.0 / (1.0 + sig);
                let gp = -4.0 / (b * sig * (1.0 + sig) * (1.0 + sig));
                let mut gm = ZERO3;
                for a in 0..3 {
                    for c in 0..3 {
                        gm[a][c] = 2.0 * gp * f[a] * f[c] + if a == c { g } else { 0.0 };
                    }
                }
                let mut ik = ZERO3;
                for a in 0..3 {
                    for c in 0..3 {
                        ik[a][c] = if a == c { 1.0 } else { 0.0 } - k[a][c];
                    }
                }
                let mut d = mm(&ik, &gm);
                for (a, row) in d.iter_mut().enumerate() {
                    row[a] += 2.0 * a_th;
                }
                w.jac[i] = d;
            }
            // block Thomas with scalar off-diagonal blocks: D'ᵢ = Dᵢ − a²θ²D'ᵢ₋₁⁻¹,
            // r'ᵢ = −Rᵢ + aθD'ᵢ₋₁⁻¹r'ᵢ₋₁, Δᵢ = D'ᵢ⁻¹(r'ᵢ + aθΔᵢ₊₁)
            w.dinv[0] = inv(&w.jac[0]);
            w.rp[0] = [-w.r[0][0], -w.r[0][1], -w.r[0][2]];
            for i in 1..ns {
                let mut d = w.jac[i];
                for a in 0..3 {
                    for c in 0..3 {
                        d[a][c] -= e_nb * e_nb * w.dinv[i - 1][a][c];
                    }
                }
                let x = mv(&w.dinv[i - 1], w.rp[i - 1]);
                w.dinv[i] = inv(&d);
                w.rp[i] = [
                    -w.r[i][0] + e_nb * x[0],
                    -w.r[i][1] + e_nb * x[1],
                    -w.r[i][2] + e_nb * x[2],
                ];
            }
            w.step[ns - 1] = mv(&w.dinv[ns - 1], w.rp[ns - 1]);
            for i in (0..ns - 1).rev() {
                let v = [
                    w.rp[i][0] + e_nb * w.step[i + 1][0],
                    w.rp[i][1] + e_nb * w.step[i + 1][1],
                    w.rp[i][2] + e_nb * w.step[i + 1][2],
                ];
                w.step[i] = mv(&w.dinv[i], v);
            }
            // backtracking line search (Armijo on ‖R‖)
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                for i in 0..ns {
                    let mut f = w.v[i];
                    for c in 0..3 {
                        f[c] += alpha * w.step[i][c];
                    }
                    w.vtrial[i] = f;
                    w.trial[i] = q_of(f);
                }
                let rt2 = force_residual(&k, a_th, base, &w.vtrial, &w.trial, &mut w.rtrial);
                let target = (0.5 * tol_abs).powi(2);
                if rt2.is_finite()
                    && (rt2 <= target || rt2.sqrt() <= (1.0 - 1e-4 * alpha) * r2.sqrt())
                {
                    std::mem::swap(&mut w.q, &mut w.trial);
                    std::mem::swap(&mut w.v, &mut w.vtrial);
                    std::mem::swap(&mut w.r, &mut w.rtrial);
                    r2 = rt2;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                return None;
            }
        }
        let target = (0.5 * tol_abs).powi(2);
        if r2 <= target && inside(&w.q) {
            return Some(max_it);
        }
        None
    }
}

/// **Q**(**F**) = g**F**, g = 2/(1 + √(1 + 4|**F**|²/b)): the connector of force **F**
/// (the root of q/(1 − q²/b) = |**F**|), so |**Q**| < √b for every **F**.
#[inline]
pub(super) fn q_of_force(f: [f64; 3], b: f64) -> [f64; 3] {
    let g = 2.0 / (1.0 + (1.0 + 4.0 * dot(f, f) / b).sqrt());
    [g * f[0], g * f[1], g * f[2]]
}

impl NewtonWork {
    /// Forces of the current iterate.
    pub(super) fn forces(&self) -> &[[f64; 3]] {
        &self.v
    }
    /// Forces of the current iterate, to overwrite (then `set_connectors_from_forces`).
    pub(super) fn v_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.v
    }
    /// Connectors of the current iterate.
    pub(super) fn connectors(&self) -> &[[f64; 3]] {
        &self.q
    }
    /// Iterate from admissible connectors: **F** = f(Q)**Q**, then **Q** = **Q**(**F**).
    pub(super) fn set_from_connectors(&mut self, q0: &[[f64; 3]], b: f64) {
        for (i, q) in q0.iter().enumerate() {
            let f = fene_factor(dot(*q, *q), b);
            self.v[i] = [f * q[0], f * q[1], f * q[2]];
        }
        self.set_connectors_from_forces(b);
    }
    /// **Q**ᵢ = **Q**(**F**ᵢ) for the stored forces.
    pub(super) fn set_connectors_from_forces(&mut self, b: f64) {
        for i in 0..self.v.len() {
            self.q[i] = q_of_force(self.v[i], b);
        }
    }
    pub(super) fn prepare(&mut self, ns: usize) {
        for v in [
            &mut self.q,
            &mut self.r,
            &mut self.rp,
            &mut self.step,
            &mut self.trial,
            &mut self.rtrial,
            &mut self.v,
            &mut self.vtrial,
        ] {
            v.clear();
            v.resize(ns, [0.0; 3]);
        }
        for v in [&mut self.jac, &mut self.dinv] {
            v.clear();
            v.resize(ns, ZERO3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Scheme, Scratch, StepContext};
    use super::*;
    use crate::polymer::Spring;

    /// From the time-n state, the chain Newton reaches the corrector's fixed point (residual
    /// ≤ tol + floor, via `fixed_point_residual`) and agrees with the converged Gauss–Seidel
    /// sweep to 1e-9 (both stop at tol = 1e-10 on differently defined errors), FENE b = 10,
    /// M = 5, shear κ = 20, Δt = 0.05, both implicit schemes.
    #[test]
    fn chain_newton_reaches_the_sweep_fixed_point() {
        for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
            let integ = ChainIntegrator::new(Spring::Fene { b: 10.0 }, 5, scheme);
            let mut k = ZERO3;
            k[0][1] = 20.0;
            let dt = 0.05;
            let ctx: StepContext = integ.context(&k, &k, dt, 0, 0).expect("context");
            let x0 = [0.3, -0.5, 0.9, 0.1];
            let y0 = [0.2, 0.4, -0.3, 0.8];
            let z0 = [-0.6, 0.1, 0.2, -0.4];
            let db: Vec<f64> = (0..12).map(|i| 0.05 * ((i * 7 % 5) as f64 - 2.0)).collect();
            // base part bᵢ of Γ (as in step_chain)
            let (a, th) = (0.25 * dt, scheme.theta());
            let q0: Vec<[f64; 3]> = (0..4).map(|i| [x0[i], y0[i], z0[i]]).collect();
            let f0: Vec<[f64; 3]> = q0
                .iter()
                .map(|q| {
                    let f = 1.0 / (1.0 - dot(*q, *q) / 10.0);
                    [f * q[0], f * q[1], f * q[2]]
                })
                .collect();
            let base: Vec<[f64; 3]> = (0..4)
                .map(|i| {
                    let kq = mv(&k, q0[i]);
                    let mut r = [0.0; 3];
                    for c in 0..3 {
                        let mut af = 2.0 * f0[i][c];
                        if i > 0 {
                            af -= f0[i - 1][c];
                        }
                        if i < 3 {
                            af -= f0[i + 1][c];
                        }
                        r[c] = q0[i][c] + 0.5 * dt * kq[c] - (1.0 - th) * a * af + db[3 * i + c];
                    }
                    r
                })
                .collect();
            let n0 = q0.iter().map(|q| dot(*q, *q)).sum::<f64>().sqrt().max(1.0);
            let mut qn = q0.clone();
            let mut w = NewtonWork::default();
            let it = integ
                .chain_newton(dt, &k, 10.0, &base, &mut qn, n0, &mut w)
                .expect("newton converges");
            assert!(it >= 1);
            let (xs, ys, zs): (Vec<f64>, Vec<f64>, Vec<f64>) = (
                qn.iter().map(|q| q[0]).collect(),
                qn.iter().map(|q| q[1]).collect(),
                qn.iter().map(|q| q[2]).collect(),
            );
            let r = integ.fixed_point_residual(&ctx, [&x0, &y0, &z0], [&xs, &ys, &zs], &db);
            let fl = integ.fixed_point_residual_floor(&ctx, [&x0, &y0, &z0], [&xs, &ys, &zs]);
            assert!(r <= integ.tol + fl, "{scheme:?}: residual {r:e}");
            let (mut x, mut y, mut z) = (x0, y0, z0);
            let mut s = Scratch::default();
            s.ensure(4);
            integ
                .step_chain(&ctx, &mut x, &mut y, &mut z, &db, &mut s)
                .ok()
                .expect("sweep");
            for i in 0..4 {
                for (u, v) in [(x[i], xs[i]), (y[i], ys[i]), (z[i], zs[i])] {
                    assert!((u - v).abs() < 1e-9, "{scheme:?} spring {i}: {u} vs {v}");
                }
            }
        }
    }
}
