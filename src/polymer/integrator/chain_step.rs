//! The scalar reference path: one chain, one step, spring-by-spring Gauss–Seidel corrector
//! (the scheme logic of the module docs of [`super`]).

use super::mat3::{dot, mv};
use super::{ChainIntegrator, Scheme, StepContext};
use crate::polymer::fene::{fene_flow_solve, fene_root};
use crate::polymer::spring::{fene_factor, Spring};

/// Predicted remaining sweeps beyond which a FENE chain goes to the chain Newton
/// ([`sweep_is_slow`]). One Newton iteration (block-tridiagonal solve, line search, scalar)
/// costs several lane-batched sweeps, and Newton needs 1–3 iterations from a sweep iterate.
/// Measured 2026-12-15, 1 thread, shared machine, µs per chain-step (N = ∞ / 12 / 6 / 3):
/// FENE b = 2 M = 4 Wi = 1000 Δt = 0.1: 44 / 24 / 48 / 40 (N = ∞: 29 sweeps per step, most
/// at the round-off floor); b = 10 M = 4 Wi = 1 Δt = 0.5: 3.5 / 2.8 / 6.6 / 3.9;
/// Δt = 0.1: 1.5 / 1.1 / 2.1 / 1.6; b = 50 M = 10 Wi = 10 Δt = 0.01: 3.9 / 3.9 / 4.8 / 3.8
/// (noisy to ±30 % on the shared machine; N = 12 is never worse than the sweep alone).
const SWITCH_SWEEPS: f64 = 12.0;

/// Whether the Gauss–Seidel sweep hands a FENE chain to the chain Newton after `sweeps`
/// sweeps (from the third): it stopped contracting (ρ = ε/ε_prev ≥ 1), or at its measured
/// contraction ρ it would need more than N further sweeps to bring the
/// fixed-point residual `res` below `lim`: ln(res/lim) > N·ln(1/ρ), N = `SWITCH_SWEEPS`.
/// The sweep's own test is unchanged, so a chain the sweep converges in time is unchanged.
#[inline(always)]
pub(crate) fn sweep_is_slow(sweeps: u32, eps: f64, eps_prev: f64, res: f64, lim: f64) -> bool {
    if sweeps < 3 {
        return false;
    }
    let rho = eps / eps_prev;
    rho >= 1.0 || (res / lim).ln() > -rho.ln() * SWITCH_SWEEPS
}

/// Largest contraction estimate of the Jacobi step at which a FENE chain starts the
/// corrector from it ([`jacobi_start_ok`]); above it the start is the predictor. At the
/// scenes' settings (b = 50, Wi ≤ 10, Δt ≤ 0.01) the estimate is ≈ 0.01–0.1; it exceeds 1 in
/// the stiff regime (b = 2, Wi = 1000, Δt = 0.1: f ~ 10³, ½Δt|κ| = 50), where the Jacobi
/// step moves away from the fixed point.
const JACOBI_RHO: f64 = 0.5;

/// Whether a FENE chain starts the corrector from the Jacobi step (module docs of
/// [`super`]): the step's linearised contraction 4aθ·maxᵢ kᵢ + ½Δt‖κⁿ⁺¹‖_F < `JACOBI_RHO`,
/// with kᵢ = f + 2f²Qᵢ²/b the radial stiffness of spring i at time n (‖A‖ ≤ 4), `c_nb` = aθ,
/// `half_dt_k` = ½Δt‖κⁿ⁺¹‖_F, `stiff` = maxᵢ kᵢ.
#[inline(always)]
pub(crate) fn jacobi_start_ok(c_nb: f64, half_dt_k: f64, stiff: f64) -> bool {
    4.0 * c_nb * stiff + half_dt_k < JACOBI_RHO
}

/// ½Δt‖κ‖_F.
#[inline(always)]
pub(crate) fn half_dt_norm(dt: f64, k: &super::Mat3) -> f64 {
    let mut n2 = 0.0;
    for row in k {
        for v in row {
            n2 += v * v;
        }
    }
    0.5 * dt * n2.sqrt()
}

/// Reusable per-thread work arrays, one entry per spring.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    qn: Vec<[f64; 3]>,
    fnn: Vec<[f64; 3]>,
    base: Vec<[f64; 3]>,
    qold: Vec<[f64; 3]>,
    fold: Vec<[f64; 3]>,
    qnew: Vec<[f64; 3]>,
    fnew: Vec<[f64; 3]>,
    pub(crate) lanes: super::lanes::LaneScratch<{ super::lanes::W }>,
    pub(crate) lanes_wide: super::lanes::LaneScratch<{ super::lanes::WIDE }>,
    newton: super::newton::NewtonWork,
    /// Work copy of a chain for the Newton starts.
    qwork: Vec<[f64; 3]>,
}

impl Scratch {
    pub(crate) fn ensure(&mut self, ns: usize) {
        if self.qn.len() != ns {
            for v in [
                &mut self.qn,
                &mut self.fnn,
                &mut self.base,
                &mut self.qold,
                &mut self.fold,
                &mut self.qnew,
                &mut self.fnew,
            ] {
                v.clear();
                v.resize(ns, [0.0; 3]);
            }
        }
    }
}

/// Where a single chain step failed (the caller adds step/point/field).
pub(crate) enum ChainFail {
    NotConverged { sweeps: u32, residual: f64 },
    OverExtended { spring: usize, ratio: f64 },
    NonFinite { spring: usize, magnitude: f64 },
}
impl ChainIntegrator {
    /// Solve (sI − K)**Q** = **Γ** with s = 1 + c f(|Q|) for one spring.
    #[inline(always)]
    fn solve_spring(&self, ctx: &StepContext, g: [f64; 3], c: f64, q_guess: f64) -> [f64; 3] {
        match self.spring {
            Spring::Hookean => {
                if ctx.k_zero {
                    let s = 1.0 / (1.0 + c);
                    [g[0] * s, g[1] * s, g[2] * s]
                } else {
                    mv(&ctx.hook_inv, g)
                }
            }
            Spring::Fene { b } => {
                if ctx.k_zero {
                    let gn = dot(g, g).sqrt();
                    if gn == 0.0 {
                        return [0.0; 3];
                    }
                    let q = fene_root(gn, c, b, q_guess);
                    let s = q / gn;
                    [g[0] * s, g[1] * s, g[2] * s]
                } else {
                    fene_flow_solve(
                        &ctx.flow,
                        g,
                        c,
                        b,
                        1.0 + c / (1.0 - (q_guess * q_guess / b).min(1.0 - 1e-16)),
                    )
                }
            }
        }
    }

    /// One chain, one step. Returns the number of corrector sweeps (0 for Euler).
    #[inline]
    pub(crate) fn step_chain(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        s: &mut Scratch,
    ) -> Result<u32, ChainFail> {
        let ns = qx.len();
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let sp = self.spring;
        if ns == 1 && self.implicit_flow && self.scheme != Scheme::Euler {
            // Dumbbell: Γ has no neighbour terms and the flow term is in the solve, so the
            // corrector is exact in one sweep and the predictor is not needed.
            let q = [qx[0], qy[0], qz[0]];
            let q2 = dot(q, q);
            let f = sp.factor(q2);
            let kq = mv(&ctx.kn, q);
            let theta = self.scheme.theta();
            let ex = 1.0 - 2.0 * (1.0 - theta) * a * f;
            let g = [
                ex * q[0] + 0.5 * dt * kq[0] + db[0],
                ex * q[1] + 0.5 * dt * kq[1] + db[1],
                ex * q[2] + 0.5 * dt * kq[2] + db[2],
            ];
            let c = 2.0 * a * theta;
            // FENE: the same s-Newton as the batched path (bitwise-identical results whether
            // a dumbbell is stepped alone or in a batch).
            let qn = match sp {
                Spring::Fene { b } => fene_flow_solve(&ctx.flow, g, c, b, 1.0 + c * f),
                Spring::Hookean => self.solve_spring(ctx, g, c, q2.sqrt()),
            };
            let n2 = dot(qn, qn);
            if !n2.is_finite() || n2 > 1e200 {
                return Err(ChainFail::NonFinite {
                    spring: 0,
                    magnitude: n2.sqrt(),
                });
            }
            qx[0] = qn[0];
            qy[0] = qn[1];
            qz[0] = qn[2];
            return Ok(1);
        }
        let mut qnorm2 = 0.0;
        // largest radial stiffness f + 2f²Q²/b at time n (FENE; for `jacobi_start_ok`)
        let mut stiff = 0.0f64;
        // Time-n connectors and forces.
        for i in 0..ns {
            let q = [qx[i], qy[i], qz[i]];
            let q2 = dot(q, q);
            let f = sp.factor(q2);
            if let Spring::Fene { b } = sp {
                stiff = stiff.max(f + 2.0 * f * f * q2 / b);
            }
            qnorm2 += q2;
            s.qn[i] = q;
            s.fnn[i] = [f * q[0], f * q[1], f * q[2]];
        }
        let af = |fv: &[[f64; 3]], i: usize, c: usize| -> f64 {
            let mut v = 2.0 * fv[i][c];
            if i > 0 {
                v -= fv[i - 1][c];
            }
            if i + 1 < ns {
                v -= fv[i + 1][c];
            }
            v
        };
        if self.scheme == Scheme::Euler {
            for i in 0..ns {
                let kq = mv(&ctx.kn, s.qn[i]);
                let mut q = [0.0; 3];
                for c in 0..3 {
                    q[c] = s.qn[i][c] + dt * kq[c] - a * af(&s.fnn, i, c) + db[3 * i + c];
                }
                s.qnew[i] = q;
            }
            for i in 0..ns {
                let q = s.qnew[i];
                let q2 = dot(q, q);
                if !q2.is_finite() || q2 > 1e200 {
                    return Err(ChainFail::NonFinite {
                        spring: i,
                        magnitude: q2.sqrt(),
                    });
                }
                if let Spring::Fene { b } = sp {
                    if q2 >= b {
                        return Err(ChainFail::OverExtended {
                            spring: i,
                            ratio: (q2 / b).sqrt(),
                        });
                    }
                }
                qx[i] = q[0];
                qy[i] = q[1];
                qz[i] = q[2];
            }
            return Ok(0);
        }
        let theta = self.scheme.theta();
        let c_own = 2.0 * a * theta;
        let c_nb = a * theta;
        let c_ex = (1.0 - theta) * a;
        // Step 1: predictor (explicit Euler); base part of Γ.
        for i in 0..ns {
            let kq = mv(&ctx.kn, s.qn[i]);
            let mut qp = [0.0; 3];
            let mut base = [0.0; 3];
            for c in 0..3 {
                let afc = af(&s.fnn, i, c);
                qp[c] = s.qn[i][c] + dt * kq[c] - a * afc + db[3 * i + c];
                base[c] = s.qn[i][c] + 0.5 * dt * kq[c] - c_ex * afc + db[3 * i + c];
            }
            s.base[i] = base;
            s.qold[i] = qp;
            // The predictor's force is used for the not-yet-corrected neighbour on the first
            // sweep; if Euler over-extended a FENE spring, fall back to the time-n force
            // ([S2]'s choice), which changes only the iteration count.
            let q2 = dot(qp, qp);
            let ok = match sp {
                Spring::Fene { b } => q2 < b,
                Spring::Hookean => true,
            };
            s.fold[i] = if ok {
                let f = sp.factor(q2);
                [f * qp[0], f * qp[1], f * qp[2]]
            } else {
                s.fnn[i]
            };
        }
        if matches!(sp, Spring::Fene { .. })
            && jacobi_start_ok(c_nb, half_dt_norm(dt, &ctx.kn1), stiff)
        {
            // Step 1b: the start is one explicit (Jacobi) step of the fixed-point map from
            // the predictor (module docs of `super`).
            for i in 0..ns {
                let kq = mv(&ctx.kn1, s.qold[i]);
                let mut q = [0.0; 3];
                for c in 0..3 {
                    q[c] = s.base[i][c] + 0.5 * dt * kq[c] - c_nb * af(&s.fold, i, c);
                }
                s.qnew[i] = q;
            }
            for i in 0..ns {
                let q = s.qnew[i];
                let q2 = dot(q, q);
                s.fnew[i] = match sp {
                    Spring::Fene { b } if q2 >= b => s.fnn[i],
                    _ => {
                        let f = sp.factor(q2);
                        [f * q[0], f * q[1], f * q[2]]
                    }
                };
            }
            std::mem::swap(&mut s.qold, &mut s.qnew);
            std::mem::swap(&mut s.fold, &mut s.fnew);
        }
        let scale = qnorm2.sqrt().max(1.0);
        // A dumbbell's Γ does not depend on the iterate (no neighbours; the flow term is in the
        // solve, or zero), so one sweep is exact.
        let single = ns == 1 && (self.implicit_flow || ctx.kn1_zero);
        let mut sweeps = 0u32;
        let mut eps_prev = f64::INFINITY;
        loop {
            sweeps += 1;
            let mut eps2 = 0.0;
            for i in 0..ns {
                let mut g = s.base[i];
                if !self.implicit_flow {
                    let kq = mv(&ctx.kn1, s.qold[i]);
                    for c in 0..3 {
                        g[c] += 0.5 * dt * kq[c];
                    }
                }
                if i > 0 {
                    for c in 0..3 {
                        g[c] += c_nb * s.fnew[i - 1][c];
                    }
                }
                if i + 1 < ns {
                    for c in 0..3 {
                        g[c] += c_nb * s.fold[i + 1][c];
                    }
                }
                let guess = dot(s.qold[i], s.qold[i]).sqrt();
                let q = self.solve_spring(ctx, g, c_own, guess);
                let f = sp.factor(dot(q, q));
                s.fnew[i] = [f * q[0], f * q[1], f * q[2]];
                let d = [
                    q[0] - s.qold[i][0],
                    q[1] - s.qold[i][1],
                    q[2] - s.qold[i][2],
                ];
                eps2 += dot(d, d);
                s.qnew[i] = q;
            }
            if single {
                break;
            }
            let eps = eps2.sqrt();
            if !eps.is_finite() {
                return Err(ChainFail::NonFinite {
                    spring: 0,
                    magnitude: eps,
                });
            }
            // Convergence test: the fixed-point residual of this sweep's iterate (what the
            // tolerance means). The change ε only measures how far the *previous* iterate was,
            // so testing ε as well would pay one more sweep per step for nothing (measured:
            // FENE b = 50 chains, mean sweeps 5.33 → 4.33 at M = 10, Wi = 10, Δt = 0.002).
            let res = self.sweep_residual(ctx, s);
            if res < self.tol * scale {
                break;
            }
            // Hand the chain to Newton on the whole chain (FENE) when the sweep stopped
            // moving with the residual above tolerance (stiff neighbours, aθ‖J‖ ≳ 1, or a
            // residual at its round-off floor: f ≳ 10³), contracts too slowly to be the
            // cheaper solve (`sweep_is_slow`), or reached the cap.
            let stiff = eps < self.tol * scale;
            let slow = matches!(sp, Spring::Fene { .. })
                && self.implicit_flow
                && sweep_is_slow(sweeps, eps, eps_prev, res, self.tol * scale);
            eps_prev = eps;
            if stiff || slow || sweeps >= self.max_sweeps {
                if let Spring::Fene { b } = sp {
                    if let Some(it) = self.chain_fallback(ctx, b, s, scale) {
                        return self.write_chain(qx, qy, qz, s, sweeps + it);
                    }
                }
                return Err(ChainFail::NotConverged {
                    sweeps,
                    residual: res / scale,
                });
            }
            std::mem::swap(&mut s.qold, &mut s.qnew);
            std::mem::swap(&mut s.fold, &mut s.fnew);
        }
        self.write_chain(qx, qy, qz, s, sweeps)
    }

    /// The FENE chain solves after the sweep (the sweep's iterate in `s.qnew`, time n in
    /// `s.qn`): Newton on the chain from the sweep's iterate (if every spring is inside
    /// √b), then from **Q**ⁿ, then pseudo-arclength continuation in the flow strength
    /// ([`super::continuation`], which follows the roots through folds of the path). The
    /// solution goes to `s.qnew`; returns the iterations (linear solves) used.
    fn chain_fallback(
        &self,
        ctx: &StepContext,
        b: f64,
        s: &mut Scratch,
        scale: f64,
    ) -> Option<u32> {
        let inside = s.qnew.iter().all(|v| dot(*v, *v) < b);
        let starts: &[bool] = if inside { &[true, false] } else { &[false] };
        let mut q = std::mem::take(&mut s.qwork);
        for &from_sweep in starts {
            q.clear();
            q.extend_from_slice(if from_sweep { &s.qnew } else { &s.qn });
            if let Some(it) =
                self.chain_newton(ctx.dt, &ctx.kn1, b, &s.base, &mut q, scale, &mut s.newton)
            {
                s.qnew.copy_from_slice(&q);
                s.qwork = q;
                return Some(it);
            }
        }
        q.clear();
        q.extend_from_slice(&s.qn);
        let r = self.chain_continuation(ctx.dt, &ctx.kn1, b, &s.base, &mut q, scale, &mut s.newton);
        if r.is_some() {
            s.qnew.copy_from_slice(&q);
        }
        s.qwork = q;
        r
    }

    /// Check and write the corrected chain `s.qnew`.
    fn write_chain(
        &self,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        s: &Scratch,
        sweeps: u32,
    ) -> Result<u32, ChainFail> {
        for (i, &q) in s.qnew.iter().enumerate() {
            let q2 = dot(q, q);
            if !q2.is_finite() || q2 > 1e200 {
                return Err(ChainFail::NonFinite {
                    spring: i,
                    magnitude: q2.sqrt(),
                });
            }
            qx[i] = q[0];
            qy[i] = q[1];
            qz[i] = q[2];
        }
        Ok(sweeps)
    }

    /// Fixed-point residual of the sweep just finished, ‖**R**(**Q**^new)‖: spring i was solved
    /// with spring i + 1's previous force (and, for the plain sweep, κⁿ⁺¹ on its previous
    /// iterate), so **R**ᵢ = aθ(**F**ᵢ₊₁^old − **F**ᵢ₊₁^new) + ½Δtκⁿ⁺¹(**Q**ᵢ^old − **Q**ᵢ^new).
    /// Below the change ε by the factor ~aθ f ≪ 1 unless the springs are very stiff. The sweep
    /// stops when it is below tolerance (then **Q**^new solves the corrector to that
    /// tolerance: the spring solve is a contraction); a change ε below tolerance with a
    /// residual above it marks stiff neighbours (Newton on the chain).
    #[inline]
    fn sweep_residual(&self, ctx: &StepContext, s: &Scratch) -> f64 {
        let ns = s.qnew.len();
        let c_nb = 0.25 * ctx.dt * self.scheme.theta();
        let mut r2 = 0.0;
        for i in 0..ns {
            let mut r = [0.0; 3];
            if i + 1 < ns {
                for c in 0..3 {
                    r[c] = c_nb * (s.fold[i + 1][c] - s.fnew[i + 1][c]);
                }
            }
            if !self.implicit_flow {
                let d = [
                    s.qold[i][0] - s.qnew[i][0],
                    s.qold[i][1] - s.qnew[i][1],
                    s.qold[i][2] - s.qnew[i][2],
                ];
                let kd = mv(&ctx.kn1, d);
                for c in 0..3 {
                    r[c] += 0.5 * ctx.dt * kd[c];
                }
            }
            r2 += dot(r, r);
        }
        r2.sqrt()
    }
}

/// Rounding of **R**'s O(|**Q**|) terms (**Q**, **Q**ⁿ, the flow terms, Δ**B**) when it is
/// evaluated again from stored values, on the tolerance's scale (relative to
/// max(1, ‖**Q**ⁿ‖)): a committed 8ε (1.8·10⁻¹⁵, 2·10⁻⁵ of the default tolerance). A sweep
/// that stopped just inside the tolerance showed 1.000002 × tol on re-evaluation (2·10⁻¹⁶ on
/// this scale; 2026-12-15, FENE b = 10, M = 4, Δt = 10⁻⁴, full tier of `polymer_dt_range`).
pub const EVAL_FLOOR: f64 = 8.0 * f64::EPSILON;

impl ChainIntegrator {
    /// Round-off floor of the fixed-point residual of FENE connectors `q` (0 for Hookean):
    /// evaluating 1 − Q²/b loses ~2ε absolute, so **F** = f**Q** carries a relative error
    /// ~2εf and **R**ᵢ (coefficients 2aθ, aθ, aθ) ~8εaθ fᵢ|**F**ᵢ|; no f64 state does better
    /// (one ulp of **Q** moves **R** by aθ‖J‖ε|Q| ≈ 2εaθ f²Q²/b · |Q|). Returns
    /// 8εaθ(Σᵢ(fᵢ²|**Q**ᵢ|)²)^½ — negligible unless f ≳ 10³ (e.g. b = 2, Wi = 1000).
    pub(crate) fn residual_floor(&self, dt: f64, q: &[[f64; 3]]) -> f64 {
        let Spring::Fene { b } = self.spring else {
            return 0.0;
        };
        let a_th = 0.25 * dt * self.scheme.theta();
        let mut s2 = 0.0;
        for v in q {
            let q2 = dot(*v, *v);
            let f = fene_factor(q2, b);
            let t = f * f * q2.sqrt();
            s2 += t * t;
        }
        8.0 * f64::EPSILON * a_th * s2.sqrt()
    }

    /// [`Self::fixed_point_residual`]'s round-off floor on the same scale: the tolerance a
    /// step can be held to is `tol + fixed_point_residual_floor` (see `residual_floor`),
    /// plus the committed [`EVAL_FLOOR`] for re-evaluating **R** from stored values.
    pub fn fixed_point_residual_floor(
        &self,
        ctx: &StepContext,
        q0: [&[f64]; 3],
        q1: [&[f64]; 3],
    ) -> f64 {
        let ns = q0[0].len();
        let mut n2 = 0.0;
        let mut q = Vec::with_capacity(ns);
        for i in 0..ns {
            n2 += q0[0][i] * q0[0][i] + q0[1][i] * q0[1][i] + q0[2][i] * q0[2][i];
            q.push([q1[0][i], q1[1][i], q1[2][i]]);
        }
        EVAL_FLOOR + self.residual_floor(ctx.dt, &q) / n2.sqrt().max(1.0)
    }

    /// Fixed-point residual of one chain's step (not for Euler): with **R**ᵢ =
    /// **Q**ᵢ − **Q**ᵢⁿ − ½Δt(κⁿ·**Q**ᵢⁿ + κⁿ⁺¹·**Q**ᵢ) + aθ(A**F**)ᵢ + (1−θ)a(A**F**ⁿ)ᵢ − Δ**B**ᵢ
    /// (module docs), returns (Σᵢ|**R**ᵢ|²)^½ / max(1, ‖**Q**ⁿ‖), the scale of the corrector
    /// tolerance. `q0` are the time-n connectors (x, y, z slices of one chain), `q1` the
    /// candidate step result, `db` the increments. ∞ if a FENE spring of `q1` is at or past √b.
    pub fn fixed_point_residual(
        &self,
        ctx: &StepContext,
        q0: [&[f64]; 3],
        q1: [&[f64]; 3],
        db: &[f64],
    ) -> f64 {
        let ns = q0[0].len();
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let theta = self.scheme.theta();
        let get = |q: [&[f64]; 3], i: usize| [q[0][i], q[1][i], q[2][i]];
        let mut f0 = vec![[0.0; 3]; ns];
        let mut f1 = vec![[0.0; 3]; ns];
        let mut n2 = 0.0;
        for i in 0..ns {
            let (x, y) = (get(q0, i), get(q1, i));
            n2 += dot(x, x);
            if let Spring::Fene { b } = self.spring {
                if dot(y, y) >= b {
                    return f64::INFINITY;
                }
            }
            let (fx, fy) = (self.spring.factor(dot(x, x)), self.spring.factor(dot(y, y)));
            f0[i] = [fx * x[0], fx * x[1], fx * x[2]];
            f1[i] = [fy * y[0], fy * y[1], fy * y[2]];
        }
        let af = |fv: &[[f64; 3]], i: usize, c: usize| -> f64 {
            let mut v = 2.0 * fv[i][c];
            if i > 0 {
                v -= fv[i - 1][c];
            }
            if i + 1 < ns {
                v -= fv[i + 1][c];
            }
            v
        };
        let mut r2 = 0.0;
        for i in 0..ns {
            let (x, y) = (get(q0, i), get(q1, i));
            let (k0, k1) = (mv(&ctx.kn, x), mv(&ctx.kn1, y));
            for c in 0..3 {
                let r = y[c] - x[c] - 0.5 * dt * (k0[c] + k1[c])
                    + a * theta * af(&f1, i, c)
                    + (1.0 - theta) * a * af(&f0, i, c)
                    - db[3 * i + c];
                r2 += r * r;
            }
        }
        r2.sqrt() / n2.sqrt().max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::mat3::ZERO3;
    use super::*;

    fn flows() -> Vec<super::super::Mat3> {
        let mut shear = ZERO3;
        shear[0][1] = 50.0;
        let mut ext = ZERO3;
        ext[0][0] = 20.0;
        ext[1][1] = -10.0;
        ext[2][2] = -10.0;
        vec![ZERO3, shear, ext]
    }

    /// The Jacobi start (module docs of `super`) saves sweeps: FENE b = 50, M = 5, start-up
    /// shear Wi = 1, Δt = 0.002, 256 fields, 100 steps from equilibrium, both implicit
    /// schemes (lane path). Measured 2026-12-15: mean sweeps 1.25 (semi-implicit) and 1.00
    /// (trapezoidal) with the Jacobi start; 2.000 from the predictor (every chain takes
    /// two). The bound 1.6 fails if the start reverts to the predictor.
    #[test]
    fn jacobi_start_saves_sweeps() {
        use crate::polymer::{ConfigFields, NoiseTable};
        let nf = 256;
        let dt = 0.002;
        for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
            let integ = ChainIntegrator::new(Spring::Fene { b: 50.0 }, 5, scheme);
            let mut k = ZERO3;
            k[0][1] = 1.0;
            let ctx = integ.context(&k, &k, dt, 0, 0).expect("context");
            let mut f = ConfigFields::equilibrium(1, nf, &integ.chain, &integ.spring, 1);
            let mut noise = NoiseTable::new(nf, &integ.chain);
            let mut total = super::super::SweepStats::default();
            for step in 0..100 {
                noise.fill(1, step, dt, &integ.chain);
                let st = integ
                    .advance(&mut f, std::slice::from_ref(&ctx), &noise, step)
                    .expect("step");
                total = total.merge(st);
            }
            assert!(
                total.mean() <= 1.6,
                "{scheme:?}: mean sweeps {}",
                total.mean()
            );
        }
    }

    /// A dumbbell's corrector is exact after one sweep (the flow term is in the solve and
    /// there are no neighbours): the returned state satisfies the fixed point to round-off
    /// (residual ≤ 1e-12; Γ and F are O(10²) at most here, ε·10² ≈ 2e-14), Hookean and FENE,
    /// both implicit schemes, no flow, shear and extension.
    #[test]
    fn dumbbell_step_is_exact_after_one_sweep() {
        let db = [0.03, -0.02, 0.01];
        for sp in [
            Spring::Hookean,
            Spring::Fene { b: 2.0 },
            Spring::Fene { b: 50.0 },
        ] {
            for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
                let integ = ChainIntegrator::new(sp, 2, scheme);
                for k in flows() {
                    let ctx = integ.context(&k, &k, 0.01, 0, 0).expect("context");
                    let q0 = [0.7, 0.5, -0.2];
                    let (mut x, mut y, mut z) = ([q0[0]], [q0[1]], [q0[2]]);
                    let mut s = Scratch::default();
                    s.ensure(1);
                    let sw = integ
                        .step_chain(&ctx, &mut x, &mut y, &mut z, &db, &mut s)
                        .ok()
                        .expect("step");
                    assert_eq!(sw, 1);
                    let r = integ.fixed_point_residual(
                        &ctx,
                        [&[q0[0]], &[q0[1]], &[q0[2]]],
                        [&x, &y, &z],
                        &db,
                    );
                    assert!(r <= 1e-12, "{sp:?} {scheme:?} {k:?}: residual {r:e}");
                }
            }
        }
    }

    /// A chain's converged corrector satisfies the fixed point to the sweep tolerance: the
    /// residual after the stopping sweep is ≤ 10·tol (the stopping test bounds the last
    /// change, and the sweep contracts by ≥ 2 per sweep at these settings; measured
    /// 2026-12-15: ≤ 0.3·tol).
    #[test]
    fn chain_step_satisfies_the_fixed_point_to_tolerance() {
        for sp in [Spring::Hookean, Spring::Fene { b: 10.0 }] {
            for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
                let integ = ChainIntegrator::new(sp, 5, scheme);
                for k in flows() {
                    let ctx = integ.context(&k, &k, 0.01, 0, 0).expect("context");
                    let x0 = [0.3, -0.5, 0.9, 0.1];
                    let y0 = [0.2, 0.4, -0.3, 0.8];
                    let z0 = [-0.6, 0.1, 0.2, -0.4];
                    let db: Vec<f64> = (0..12).map(|i| 0.01 * ((i * 7 % 5) as f64 - 2.0)).collect();
                    let (mut x, mut y, mut z) = (x0, y0, z0);
                    let mut s = Scratch::default();
                    s.ensure(4);
                    integ
                        .step_chain(&ctx, &mut x, &mut y, &mut z, &db, &mut s)
                        .ok()
                        .expect("step");
                    let r = integ.fixed_point_residual(&ctx, [&x0, &y0, &z0], [&x, &y, &z], &db);
                    assert!(r <= 10.0 * integ.tol, "{sp:?} {scheme:?}: residual {r:e}");
                }
            }
        }
    }
}
