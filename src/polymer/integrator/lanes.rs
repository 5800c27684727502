//! Lane-batched chain steps: `N` chains advanced together through the predictor and every
//! Gauss–Seidel sweep, each arithmetic statement written over the `N` lanes so that it
//! compiles to vector code. The arithmetic per lane is that of the scalar reference path
//! ([`ChainIntegrator::step_chain`]) in the same order, with a per-lane convergence mask: a
//! lane that has converged is frozen while the others sweep on, so each lane stops after
//! exactly the sweeps its chain would take alone.
//!
//! Hookean springs with the implicit schemes are linear: the corrector's fixed point is one
//! block-tridiagonal system per chain with the same 3×3 blocks for every chain of a point,
//!
//!   D**Q**ᵢ − e(**Q**ᵢ₋₁ + **Q**ᵢ₊₁) = **b**ᵢ,  D = (1 + 2aθ)I − ½Δtκⁿ⁺¹, e = aθ,
//!
//! (the sweep's Γ with the neighbour forces moved left), solved exactly by block elimination
//! with the factors Pᵢ = (D − e²Pᵢ₋₁)⁻¹, P₀ = D⁻¹, precomputed per step context
//! ([`StepContext`]): forward **y**ᵢ = Pᵢ(**b**ᵢ + e**y**ᵢ₋₁), back **Q**ᵢ = **y**ᵢ + ePᵢ**Q**ᵢ₊₁.
//! Two 3×3 products per spring and no sweeps; the Gauss–Seidel iteration converges to the
//! same solution (to its tolerance), counted as one sweep.
//!
//! FENE springs: each sweep's spring solve is the lock-step x-form Newton of
//! [`super::fene_x`] over the `W` lanes (vector code, one division per iteration), from the
//! previous iterate's x = c f(Q); a group whose solve does not stop within its cap hands
//! its unfinished lanes to the scalar path.
//!
//! Batch widths. A sweep is one chain of dependent spring solves (spring i needs the new
//! force of spring i − 1), each a Newton iteration of a few dependent polynomial evaluations
//! and divisions, so a narrow batch leaves the core waiting on latency. Batches of
//! [`WIDE`] = 32 keep four independent 8-wide (AVX-512) or eight 4-wide (AVX2) chains of
//! operations in flight. FENE b = 50, M = 10, Δt = 1e-3 λ_H, shear Wi = 1, 1 thread: the
//! AVX-512 wide kernel ran 1.45–1.49× as fast as batches of `W` = 4 (AVX2), and the AVX2 wide
//! kernel 1.05× (measured interleaved in one process); Hookean M = 10 1.2× (implicit schemes)
//! and 1.07× (Euler), FENE M = 3 1.5×. Their cost is
//! the lock step: every lane sweeps until the slowest of the 32 has finished, which loses
//! where chains need many sweeps, so FENE contexts with ½Δt‖κⁿ⁺¹‖_F ≥ [`WIDE_HK`] keep
//! batches of `W` ([`ChainIntegrator::wide_lanes`]). A point's chains go in wide batches
//! first, then in batches of `W`, then one by one on the scalar path: the grouping depends on
//! the chain index and the context only, so every CPU and thread count gets the same bits.
//! The kernels are copies of one generic body compiled for AVX-512 and for AVX2 + FMA and
//! chosen at run time (the generic copy does the same arithmetic: `mul_add` is exact).
//!
//! On any failure (non-convergence, over-extension, non-finite) the batch returns `None`
//! without writing; the caller reruns its chains on the scalar path, which reports the error.

use super::chain_step::{half_dt_norm, jacobi_start_ok, sweep_is_slow};
use super::fene_x::{fene_x_lanes, FlowX};
use super::mat3::Mat3;
use super::{ChainIntegrator, Scheme, StepContext};
use crate::polymer::fene::{FeneSolve, FlowPoly, SafeNewton, S_RULE};
use crate::polymer::spring::{fene_factor, Spring};

/// Lanes (chains) per batch.
pub(crate) const W: usize = 4;
pub(crate) type Lane = [f64; W];
/// Lanes (chains) per wide batch (module docs).
pub(crate) const WIDE: usize = 32;
/// Largest ½Δt‖κⁿ⁺¹‖_F at which FENE chains go in wide batches. Above it a batch of 32 nearly
/// always holds a chain that needs many sweeps (or the chain Newton), and its lanes sweep in
/// lock step with it: at b = 50, M = 10, Δt = 0.01 λ_H, shear Wi = 10 (0.05) wide batches were
/// 0.84× the narrow ones, at Wi = 5 (0.025) 1.41×, at Δt = 3e-3 λ_H, Wi = 20 (0.03) 1.02×
/// (AVX-512, 1 thread, 200 points × 100 fields).
pub(crate) const WIDE_HK: f64 = 0.03;
pub(crate) type V3 = [Lane; 3];
const Z: V3 = [[0.0; W]; 3];

/// m·v in every lane (the operation order of `mat3::mv`).
#[inline(always)]
fn mv_l<const N: usize>(m: &Mat3, v: &[[f64; N]; 3]) -> [[f64; N]; 3] {
    let mut r = [[0.0; N]; 3];
    for a in 0..3 {
        for l in 0..N {
            r[a][l] = m[a][0] * v[0][l] + m[a][1] * v[1][l] + m[a][2] * v[2][l];
        }
    }
    r
}

#[inline(always)]
fn dot_l<const N: usize>(u: &[[f64; N]; 3], v: &[[f64; N]; 3]) -> [f64; N] {
    let mut r = [0.0; N];
    for l in 0..N {
        r[l] = u[0][l] * v[0][l] + u[1][l] * v[1][l] + u[2][l] * v[2][l];
    }
    r
}

/// (A**F**)ᵢ in every lane: 2**F**ᵢ − **F**ᵢ₋₁ − **F**ᵢ₊₁ (order of the scalar `af`).
#[inline(always)]
fn af_l<const N: usize>(f: &[[[f64; N]; 3]], i: usize) -> [[f64; N]; 3] {
    let ns = f.len();
    let mut r = [[0.0; N]; 3];
    for c in 0..3 {
        for l in 0..N {
            let mut v = 2.0 * f[i][c][l];
            if i > 0 {
                v -= f[i - 1][c][l];
            }
            if i + 1 < ns {
                v -= f[i + 1][c][l];
            }
            r[c][l] = v;
        }
    }
    r
}

/// Whether this CPU runs the AVX-512 copies of the kernels (AVX-512 F, VL, DQ, AVX2, FMA).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx512() -> bool {
    std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("avx512vl")
        && std::is_x86_feature_detected!("avx512dq")
        && std::is_x86_feature_detected!("fma")
}

/// Per-thread work arrays of the lane path, one entry per spring.
#[derive(Debug, Clone, Default)]
pub(crate) struct LaneScratch<const N: usize> {
    qn: Vec<[[f64; N]; 3]>,
    fnn: Vec<[[f64; N]; 3]>,
    base: Vec<[[f64; N]; 3]>,
    qold: Vec<[[f64; N]; 3]>,
    fold: Vec<[[f64; N]; 3]>,
    qnew: Vec<[[f64; N]; 3]>,
    fnew: Vec<[[f64; N]; 3]>,
}

impl<const N: usize> LaneScratch<N> {
    fn ensure(&mut self, ns: usize) {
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
                v.resize(ns, [[0.0; N]; 3]);
            }
        }
    }
}

/// Hookean block-elimination factors Pᵢ (module docs) for `ns` springs.
pub(crate) fn hookean_factors(d_inv: &Mat3, e: f64, ns: usize) -> Vec<Mat3> {
    use super::mat3::inv;
    let d = inv(d_inv);
    let mut p = Vec::with_capacity(ns);
    p.push(*d_inv);
    for i in 1..ns {
        let mut m = d;
        for (a, row) in m.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v -= e * e * p[i - 1][a][b];
            }
        }
        p.push(inv(&m));
    }
    p
}

/// The s-form FENE flow solve in every unmasked lane, iterations interleaved over the lanes
/// (the scalar `fene_flow_solve` per lane: same start, updates and stopping rule; a lane
/// that has converged is skipped; lanes in `skip` are left 0), so its results are bitwise
/// those of the scalar path. Used by the reference path's dumbbell batch
/// (`fene_dumbbells`); the lane-batched paths use the lock-step x-form of
/// [`super::fene_x`] instead (vector code: the earlier lock-step attempt here failed to
/// vectorise because of its per-lane `done` mask stores and short-circuit conditions).
#[inline(always)]
pub(crate) fn fene_flow_lanes(
    op: &FlowPoly,
    g: &V3,
    c: f64,
    b: f64,
    s_guess: &Lane,
    skip: &[bool; W],
) -> V3 {
    let mut fs = [FeneSolve {
        g: [0.0; 3],
        u: [0.0; 3],
        w: [0.0; 3],
    }; W];
    let mut nt = [SafeNewton {
        x: 0.0,
        lo: 0.0,
        hi: 0.0,
        done: true,
    }; W];
    for l in 0..W {
        if !skip[l] {
            fs[l] = FeneSolve::new(op, [g[0][l], g[1][l], g[2][l]]);
            nt[l] = SafeNewton::start_s(s_guess[l], c);
        }
    }
    for _ in 0..300 {
        let mut active = false;
        for l in 0..W {
            if !nt[l].done {
                let (pv, pp) = fs[l].p(op, nt[l].x, b, c);
                nt[l].update(pv, pp, &S_RULE);
                active |= !nt[l].done;
            }
        }
        if !active {
            break;
        }
    }
    let mut r = Z;
    for l in 0..W {
        if !skip[l] {
            let q = fs[l].q(op, nt[l].x, b, c);
            for a in 0..3 {
                r[a][l] = q[a];
            }
        }
    }
    r
}

impl ChainIntegrator {
    /// Whether [`Self::step_lanes`] handles chains of this integrator (every scheme with the
    /// implicit flow term, Euler always; the plain sweep `implicit_flow = false` is scalar).
    pub(crate) fn lanes_apply(&self) -> bool {
        self.scheme == Scheme::Euler || self.implicit_flow
    }

    /// Whether the chains of this context go in batches of [`WIDE`] lanes (module docs):
    /// Hookean always; FENE where ½Δt‖κⁿ⁺¹‖_F < [`WIDE_HK`].
    pub(crate) fn wide_lanes(&self, ctx: &StepContext) -> bool {
        self.spring.is_hookean() || half_dt_norm(ctx.dt, &ctx.kn1) < WIDE_HK
    }

    /// Advance `N` consecutive chains (slices of `N·(M−1)` connectors, increments
    /// `N·3(M−1)`) by one step. Returns the sweeps per lane; `None` for a lane that the
    /// scalar path must redo (nothing written for it): it failed, or its sweep stalled or
    /// contracted too slowly (the scalar path then goes to the chain Newton). Runs the
    /// AVX-512 copy of the kernel for [`WIDE`] batches where the CPU has it, else the AVX2 +
    /// FMA copy, else the generic one (the same arithmetic).
    pub(crate) fn step_lanes<const N: usize>(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        s: &mut LaneScratch<N>,
    ) -> [Option<u32>; N] {
        #[cfg(target_arch = "x86_64")]
        {
            if N == WIDE && avx512() {
                // SAFETY: the CPU supports the features enabled (checked just above).
                return unsafe { self.step_lanes_avx512(ctx, qx, qy, qz, db, s) };
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                return unsafe { self.step_lanes_avx2(ctx, qx, qy, qz, db, s) };
            }
        }
        self.lanes_body(ctx, qx, qy, qz, db, s, |op, fx, g, x0| {
            fene_x_lanes(op, fx, g, x0, false)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
    unsafe fn step_lanes_avx512<const N: usize>(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        s: &mut LaneScratch<N>,
    ) -> [Option<u32>; N] {
        self.lanes_body(ctx, qx, qy, qz, db, s, |op, fx, g, x0| {
            fene_x_lanes(op, fx, g, x0, false)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn step_lanes_avx2<const N: usize>(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        s: &mut LaneScratch<N>,
    ) -> [Option<u32>; N] {
        self.lanes_body(ctx, qx, qy, qz, db, s, |op, fx, g, x0| {
            if N == W {
                // SAFETY: this function is only entered on a CPU with AVX2 and FMA.
                unsafe { super::fene_x::fene_x_avx2_outlined(op, fx, g, x0) }
            } else {
                fene_x_lanes(op, fx, g, x0, false)
            }
        })
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn lanes_body<const N: usize>(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        s: &mut LaneScratch<N>,
        solve: impl Fn(&FlowPoly, &FlowX, &[[f64; N]; 3], &[f64; N]) -> ([[f64; N]; 3], [f64; N], bool),
    ) -> [Option<u32>; N] {
        let ns = qx.len() / N;
        s.ensure(ns);
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let (hook, b) = match self.spring {
            Spring::Hookean => (true, 1.0),
            Spring::Fene { b } => (false, b),
        };
        // The spring factor in every lane: 1 for Hookean springs, the one FENE definition
        // (`fene_factor`, the scalar path's bits) for FENE. A lane with Q² ≥ b gets a
        // meaningless value, which the callers select away.
        let fac = |q2: &[f64; N]| {
            let mut r = [1.0; N];
            if !hook {
                for l in 0..N {
                    r[l] = fene_factor(q2[l], b);
                }
            }
            r
        };
        // the lanes' connectors and increments, bounds checked once here: the per-element
        // checks of the strided gathers below were a tenth of the kernel's instructions
        assert!(qx.len() == N * ns && qy.len() == N * ns && qz.len() == N * ns);
        assert!(db.len() >= N * 3 * ns);
        // SAFETY: l < N, i < ns, c < 3 at every call, so the index is below N·3·ns ≤ db.len().
        let dbi =
            |l: usize, i: usize, c: usize| unsafe { *db.get_unchecked(l * 3 * ns + 3 * i + c) };
        // Time-n connectors and forces.
        let mut qnorm2 = [0.0; N];
        // largest radial stiffness per lane (FENE; the scalar path's `stiff`)
        let mut stiff = [0.0f64; N];
        for i in 0..ns {
            let mut q = [[0.0; N]; 3];
            for l in 0..N {
                let idx = l * ns + i;
                // SAFETY: idx = l·ns + i < N·ns = qx.len() = qy.len() = qz.len() (asserted above).
                unsafe {
                    q[0][l] = *qx.get_unchecked(idx);
                    q[1][l] = *qy.get_unchecked(idx);
                    q[2][l] = *qz.get_unchecked(idx);
                }
            }
            let q2 = dot_l(&q, &q);
            let fl = fac(&q2);
            let mut f = [[0.0; N]; 3];
            for l in 0..N {
                qnorm2[l] += q2[l];
                stiff[l] = stiff[l].max(fl[l] + 2.0 * fl[l] * fl[l] * q2[l] / b);
            }
            for c in 0..3 {
                for l in 0..N {
                    f[c][l] = fl[l] * q[c][l];
                }
            }
            s.qn[i] = q;
            s.fnn[i] = f;
        }
        if self.scheme == Scheme::Euler {
            for i in 0..ns {
                let kq = mv_l(&ctx.kn, &s.qn[i]);
                let afv = af_l(&s.fnn, i);
                let mut q = [[0.0; N]; 3];
                for c in 0..3 {
                    for l in 0..N {
                        q[c][l] = s.qn[i][c][l] + dt * kq[c][l] - a * afv[c][l] + dbi(l, i, c);
                    }
                }
                let q2 = dot_l(&q, &q);
                let mut bad = false;
                for &v in &q2 {
                    bad |= !v.is_finite() || v > 1e200 || (!hook && v >= b);
                }
                if bad {
                    return [None; N];
                }
                s.qnew[i] = q;
            }
            self.scatter(qx, qy, qz, s);
            return [Some(0); N];
        }
        let theta = self.scheme.theta();
        let c_own = 2.0 * a * theta;
        let c_nb = a * theta;
        let c_ex = (1.0 - theta) * a;
        debug_assert!(hook || (ctx.flow_x.b == b && ctx.flow_x.c == c_own));
        // Step 1: predictor (explicit Euler) and the base part of Γ.
        for i in 0..ns {
            let kq = mv_l(&ctx.kn, &s.qn[i]);
            let afv = af_l(&s.fnn, i);
            let mut qp = [[0.0; N]; 3];
            let mut base = [[0.0; N]; 3];
            for c in 0..3 {
                for l in 0..N {
                    let (q, d, f) = (s.qn[i][c][l], dbi(l, i, c), afv[c][l]);
                    qp[c][l] = q + dt * kq[c][l] - a * f + d;
                    base[c][l] = q + 0.5 * dt * kq[c][l] - c_ex * f + d;
                }
            }
            s.base[i] = base;
            if hook {
                continue;
            }
            let q2 = dot_l(&qp, &qp);
            let fl = fac(&q2);
            let mut fo = [[0.0; N]; 3];
            for c in 0..3 {
                for l in 0..N {
                    // over-extended predictor: the time-n force (as on the scalar path)
                    fo[c][l] = if q2[l] < b {
                        fl[l] * qp[c][l]
                    } else {
                        s.fnn[i][c][l]
                    };
                }
            }
            s.qold[i] = qp;
            s.fold[i] = fo;
        }
        if !hook {
            // Step 1b: the start is one Jacobi step of the fixed-point map from the
            // predictor (module docs of `super`; the scalar path's arithmetic and order),
            // in the lanes that pass `jacobi_start_ok` (the others keep the predictor).
            let hk = half_dt_norm(dt, &ctx.kn1);
            let mut use_j = [false; N];
            for l in 0..N {
                use_j[l] = jacobi_start_ok(c_nb, hk, stiff[l]);
            }
            for i in 0..ns {
                let kq = mv_l(&ctx.kn1, &s.qold[i]);
                let afv = af_l(&s.fold, i);
                let mut q = [[0.0; N]; 3];
                for c in 0..3 {
                    for l in 0..N {
                        let j = s.base[i][c][l] + 0.5 * dt * kq[c][l] - c_nb * afv[c][l];
                        q[c][l] = if use_j[l] { j } else { s.qold[i][c][l] };
                    }
                }
                s.qnew[i] = q;
            }
            for i in 0..ns {
                let q2 = dot_l(&s.qnew[i], &s.qnew[i]);
                let fl = fac(&q2);
                let mut fo = [[0.0; N]; 3];
                for c in 0..3 {
                    for l in 0..N {
                        let fj = if q2[l] < b {
                            fl[l] * s.qnew[i][c][l]
                        } else {
                            s.fnn[i][c][l]
                        };
                        fo[c][l] = if use_j[l] { fj } else { s.fold[i][c][l] };
                    }
                }
                s.fnew[i] = fo;
            }
            std::mem::swap(&mut s.qold, &mut s.qnew);
            std::mem::swap(&mut s.fold, &mut s.fnew);
        }
        if hook && !ctx.hook_factors.is_empty() {
            // Exact block elimination (module docs); y into qold, Q into qnew.
            let e = c_nb;
            let p = &ctx.hook_factors;
            for i in 0..ns {
                let mut r = s.base[i];
                if i > 0 {
                    for c in 0..3 {
                        for l in 0..N {
                            r[c][l] += e * s.qold[i - 1][c][l];
                        }
                    }
                }
                s.qold[i] = mv_l(&p[i], &r);
            }
            s.qnew[ns - 1] = s.qold[ns - 1];
            for i in (0..ns - 1).rev() {
                let pq = mv_l(&p[i], &s.qnew[i + 1]);
                let mut q = [[0.0; N]; 3];
                for c in 0..3 {
                    for l in 0..N {
                        q[c][l] = s.qold[i][c][l] + e * pq[c][l];
                    }
                }
                s.qnew[i] = q;
            }
            for i in 0..ns {
                let q2 = dot_l(&s.qnew[i], &s.qnew[i]);
                let mut bad = false;
                for &v in &q2 {
                    bad |= !v.is_finite() || v > 1e200;
                }
                if bad {
                    return [None; N];
                }
            }
            self.scatter(qx, qy, qz, s);
            return [Some(1); N];
        }
        if hook {
            // Hookean without factors (not produced by `context`, kept for safety): predictor.
            for i in 0..ns {
                let kq = mv_l(&ctx.kn, &s.qn[i]);
                let afv = af_l(&s.fnn, i);
                let mut qp = [[0.0; N]; 3];
                for c in 0..3 {
                    for l in 0..N {
                        qp[c][l] = s.qn[i][c][l] + dt * kq[c][l] - a * afv[c][l] + dbi(l, i, c);
                    }
                }
                s.qold[i] = qp;
                s.fold[i] = qp;
            }
        }
        let mut scale = [0.0; N];
        for l in 0..N {
            scale[l] = qnorm2[l].sqrt().max(1.0);
        }
        let mut done = [false; N];
        let mut sweeps = [0u32; N];
        let mut eps_prev = [f64::INFINITY; N];
        let mut handoff = [false; N];
        // lanes whose lock-step spring solve did not converge (the scalar path redoes them)
        let mut solve_fail = [false; N];
        loop {
            let mut eps2 = [0.0f64; N];
            for i in 0..ns {
                let mut g = s.base[i];
                if i > 0 {
                    for c in 0..3 {
                        for l in 0..N {
                            g[c][l] += c_nb * s.fnew[i - 1][c][l];
                        }
                    }
                }
                if i + 1 < ns {
                    for c in 0..3 {
                        for l in 0..N {
                            g[c][l] += c_nb * s.fold[i + 1][c][l];
                        }
                    }
                }
                // Q and its spring factor f(Q) (the FENE solve returns f = x/c: no division)
                let (q, fq) = if hook {
                    if ctx.k_zero {
                        let sc = 1.0 / (1.0 + c_own);
                        let mut q = g;
                        for v in q.iter_mut().flatten() {
                            *v *= sc;
                        }
                        (q, [1.0; N])
                    } else {
                        (mv_l(&ctx.hook_inv, &g), [1.0; N])
                    }
                } else {
                    // guess: the previous iterate's x = c f(Q_old) (the scalar path's s-form
                    // guess 1 + c f, clamped alike); K = 0 is the cubic, the same solve
                    let qo2 = dot_l(&s.qold[i], &s.qold[i]);
                    let mut x0 = [0.0; N];
                    for l in 0..N {
                        x0[l] = c_own / (1.0 - (qo2[l] / b).min(1.0 - 1e-16));
                    }
                    let (q, fq, ok) = solve(&ctx.flow, &ctx.flow_x, &g, &x0);
                    if !ok {
                        for l in 0..N {
                            solve_fail[l] |= !done[l];
                        }
                    }
                    (q, fq)
                };
                let mut fnew = [[0.0; N]; 3];
                let mut qnew = [[0.0; N]; 3];
                for l in 0..N {
                    let fl = fq[l];
                    let mut d2 = 0.0;
                    for c in 0..3 {
                        let d = q[c][l] - s.qold[i][c][l];
                        d2 += d * d;
                    }
                    if done[l] {
                        for c in 0..3 {
                            qnew[c][l] = s.qold[i][c][l];
                            fnew[c][l] = s.fold[i][c][l];
                        }
                    } else {
                        eps2[l] += d2;
                        for c in 0..3 {
                            qnew[c][l] = q[c][l];
                            fnew[c][l] = fl * q[c][l];
                        }
                    }
                }
                s.qnew[i] = qnew;
                s.fnew[i] = fnew;
            }
            // fixed-point residual of this sweep (as `sweep_residual` on the scalar path)
            let mut res2 = [0.0; N];
            for i in 1..ns {
                for c in 0..3 {
                    for l in 0..N {
                        let d = c_nb * (s.fold[i][c][l] - s.fnew[i][c][l]);
                        res2[l] += d * d;
                    }
                }
            }
            let mut all = true;
            for l in 0..N {
                if done[l] {
                    continue;
                }
                sweeps[l] += 1;
                let eps = eps2[l].sqrt();
                let res = res2[l].sqrt();
                let lim = self.tol * scale[l];
                // the scalar path's test: converged when this iterate's fixed-point residual
                // is within tolerance
                if solve_fail[l] {
                    done[l] = true;
                    handoff[l] = true;
                } else if eps.is_finite() && res < lim {
                    done[l] = true;
                } else if !eps.is_finite()
                    || eps < lim
                    || sweeps[l] >= self.max_sweeps
                    || (!hook && sweep_is_slow(sweeps[l], eps, eps_prev[l], res, lim))
                {
                    // non-finite, stopped moving with the residual above tolerance (stiff
                    // neighbours), at the cap, or contracting too slowly: the scalar path
                    // redoes this lane (Newton on the chain, or the error)
                    done[l] = true;
                    handoff[l] = true;
                } else {
                    all = false;
                }
                eps_prev[l] = eps;
            }
            if all {
                break;
            }
            std::mem::swap(&mut s.qold, &mut s.qnew);
            std::mem::swap(&mut s.fold, &mut s.fnew);
        }
        for i in 0..ns {
            let q2 = dot_l(&s.qnew[i], &s.qnew[i]);
            for (l, &v) in q2.iter().enumerate() {
                if !v.is_finite() || v > 1e200 {
                    handoff[l] = true;
                }
            }
        }
        self.scatter_lanes(qx, qy, qz, s, &handoff);
        let mut out = [None; N];
        for l in 0..N {
            if !handoff[l] {
                out[l] = Some(sweeps[l]);
            }
        }
        out
    }

    /// [`Self::scatter`] for the lanes not handed off.
    #[inline(always)]
    fn scatter_lanes<const N: usize>(
        &self,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        s: &LaneScratch<N>,
        skip: &[bool; N],
    ) {
        let ns = s.qnew.len();
        assert!(qx.len() == N * ns && qy.len() == N * ns && qz.len() == N * ns);
        for i in 0..ns {
            for l in 0..N {
                if skip[l] {
                    continue;
                }
                let idx = l * ns + i;
                // SAFETY: idx = l·ns + i < N·ns = the slices' length (asserted above).
                unsafe {
                    *qx.get_unchecked_mut(idx) = s.qnew[i][0][l];
                    *qy.get_unchecked_mut(idx) = s.qnew[i][1][l];
                    *qz.get_unchecked_mut(idx) = s.qnew[i][2][l];
                }
            }
        }
    }

    /// Write every lane's new connectors back ([`Self::scatter_lanes`] with no lane skipped).
    #[inline(always)]
    fn scatter<const N: usize>(
        &self,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        s: &LaneScratch<N>,
    ) {
        self.scatter_lanes(qx, qy, qz, s, &[false; N]);
    }
}

#[cfg(test)]
mod tests {
    use super::super::mat3::ZERO3;
    use super::super::Scratch;
    use super::*;
    use crate::polymer::{ConfigFields, NoiseTable};

    /// No flow, weak shear (κ_xy = 2: FENE chains in wide batches at Δt = 0.01), strong shear
    /// (κ_xy = 20) and uniaxial extension (ε̇ = 5: both in batches of `W` at Δt = 0.01), λ_H units.
    fn flows() -> Vec<Mat3> {
        let mut weak = ZERO3;
        weak[0][1] = 2.0;
        let mut shear = ZERO3;
        shear[0][1] = 20.0;
        let mut ext = ZERO3;
        ext[0][0] = 5.0;
        ext[1][1] = -2.5;
        ext[2][2] = -2.5;
        vec![ZERO3, weak, shear, ext]
    }

    /// Lane-batched and scalar reference paths agree to 1e-12 relative (of max(1, |Q|)) on the
    /// same fields and noise over 5 steps, for every spring law, scheme and M = 2, 3, 5, 10,
    /// with 45 fields (chains: a wide batch of 32, three batches of `W` and a scalar
    /// remainder, or eleven batches of `W` where `wide_lanes` is false; FENE dumbbells: one
    /// lock-step group of 32, a tail group of 8 and a zero-padded one of 5). The corrector tolerance is
    /// lowered to 1e-13 here because the Hookean lane path solves its linear system exactly
    /// while the scalar sweep stops within the tolerance.
    #[test]
    fn lanes_agree_with_the_scalar_reference() {
        let nf = 45;
        for sp in [
            Spring::Hookean,
            Spring::Fene { b: 10.0 },
            Spring::Fene { b: 50.0 },
        ] {
            for scheme in [Scheme::Euler, Scheme::SemiImplicit, Scheme::Trapezoidal] {
                for beads in [2usize, 3, 5, 10] {
                    let mut integ = ChainIntegrator::new(sp, beads, scheme);
                    integ.tol = 1e-13;
                    let ns = beads - 1;
                    for (n, k) in flows().into_iter().enumerate() {
                        let dt = if scheme == Scheme::Euler { 1e-3 } else { 0.01 };
                        let ctx = integ.context(&k, &k, dt, 0, 0).expect("context");
                        // both batch widths are exercised
                        if scheme != Scheme::Euler && !sp.is_hookean() {
                            assert_eq!(integ.wide_lanes(&ctx), n < 2, "flow {n}");
                        }
                        let mut fa = ConfigFields::equilibrium(1, nf, &integ.chain, &sp, 3);
                        let mut fb = fa.clone();
                        let mut fc = fa.clone();
                        let mut noise = NoiseTable::new(nf, &integ.chain);
                        let (mut sa, mut sb) = (Scratch::default(), Scratch::default());
                        for step in 0..5 {
                            noise.fill(9, step, dt, &integ.chain);
                            let ra = integ.step_chains(
                                &ctx, &mut fa.qx, &mut fa.qy, &mut fa.qz, &noise.db, 0, step, 0,
                                &mut sa,
                            );
                            let rb = integ.step_chains_scalar(
                                &ctx, &mut fb.qx, &mut fb.qy, &mut fb.qz, &noise.db, 0, step, 0,
                                &mut sb,
                            );
                            // one chain at a time: the single-chain scalar path throughout
                            for f in 0..nf {
                                let r = f * ns..(f + 1) * ns;
                                integ
                                    .step_chains_scalar(
                                        &ctx,
                                        &mut fc.qx[r.clone()],
                                        &mut fc.qy[r.clone()],
                                        &mut fc.qz[r],
                                        noise.field(f),
                                        f,
                                        step,
                                        0,
                                        &mut sb,
                                    )
                                    .expect("single");
                            }
                            let (ra, rb) = (ra.expect("lanes"), rb.expect("scalar"));
                            assert_eq!(ra.chains, rb.chains);
                            if !sp.is_hookean() {
                                assert_eq!(ra.sweeps, rb.sweeps, "{sp:?} {scheme:?} M {beads}");
                            }
                        }
                        // the FENE dumbbell batch is bitwise identical to the one-chain path
                        if beads == 2 && !sp.is_hookean() && scheme != Scheme::Euler {
                            assert_eq!(fb, fc);
                        }
                        for j in 0..nf * ns {
                            let (a, b) = (
                                [fa.qx[j], fa.qy[j], fa.qz[j]],
                                [fc.qx[j], fc.qy[j], fc.qz[j]],
                            );
                            let n = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt().max(1.0);
                            for c in 0..3 {
                                assert!(
                                    (a[c] - b[c]).abs() <= 1e-12 * n,
                                    "{sp:?} {scheme:?} M {beads} κ {k:?} j {j}: {} vs {}",
                                    a[c],
                                    b[c]
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// A FENE dumbbell group whose lock-step solve fails (here a NaN noise increment in field
    /// 42, the third lane of the second tail group of 8 after a group of 32) is left to the
    /// reference path, which names that field; the groups before it are written.
    #[test]
    fn fene_dumbbell_group_failure_goes_to_the_reference_path() {
        let sp = Spring::Fene { b: 50.0 };
        let integ = ChainIntegrator::new(sp, 2, Scheme::SemiImplicit);
        let nf = 50;
        let mut k = ZERO3;
        k[0][1] = 1.0;
        let ctx = integ.context(&k, &k, 0.01, 0, 0).expect("context");
        let mut f = ConfigFields::equilibrium(1, nf, &integ.chain, &sp, 3);
        let f0 = f.clone();
        let mut noise = NoiseTable::new(nf, &integ.chain);
        noise.fill(9, 0, 0.01, &integ.chain);
        noise.db[3 * 42 + 1] = f64::NAN;
        let mut sc = Scratch::default();
        let r = integ.step_chains(
            &ctx, &mut f.qx, &mut f.qy, &mut f.qz, &noise.db, 0, 0, 0, &mut sc,
        );
        match r {
            Err(crate::polymer::PolymerError::NonFinite { field, .. }) => assert_eq!(field, 42),
            other => panic!("expected NonFinite at field 42, got {other:?}"),
        }
        for j in 0..40 {
            assert_ne!(f.qx[j], f0.qx[j], "groups before the failing one written");
        }
    }

    /// The Hookean block elimination satisfies the corrector's fixed point to round-off
    /// (residual ≤ 1e-13; entries O(1), ~30 operations per spring), M = 3 and 10, both
    /// implicit schemes, with and without flow.
    #[test]
    fn hookean_block_elimination_is_exact() {
        for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
            for beads in [3usize, 10] {
                let integ = ChainIntegrator::new(Spring::Hookean, beads, scheme);
                let ns = beads - 1;
                for k in flows() {
                    let ctx = integ.context(&k, &k, 0.05, 0, 0).expect("context");
                    let f0 = ConfigFields::equilibrium(1, W, &integ.chain, &Spring::Hookean, 5);
                    let mut f1 = f0.clone();
                    let mut noise = NoiseTable::new(W, &integ.chain);
                    noise.fill(2, 0, 0.05, &integ.chain);
                    let mut s = LaneScratch::default();
                    let sw = integ
                        .step_lanes(&ctx, &mut f1.qx, &mut f1.qy, &mut f1.qz, &noise.db, &mut s);
                    assert_eq!(sw, [Some(1); W]);
                    for l in 0..W {
                        let r = l * ns..(l + 1) * ns;
                        let res = integ.fixed_point_residual(
                            &ctx,
                            [&f0.qx[r.clone()], &f0.qy[r.clone()], &f0.qz[r.clone()]],
                            [&f1.qx[r.clone()], &f1.qy[r.clone()], &f1.qz[r.clone()]],
                            &noise.db[3 * l * ns..3 * (l + 1) * ns],
                        );
                        assert!(res <= 1e-13, "{scheme:?} M {beads} lane {l}: {res:e}");
                    }
                }
            }
        }
    }
}
