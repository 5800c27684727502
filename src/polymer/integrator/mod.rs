//! Time integrators for the connector SDE (METHOD.md §3), in λ_H time units.
//!
//! Notation: a = Δt/4 (Rouse coupling), (A**F**)ᵢ = 2**F**ᵢ − **F**ᵢ₋₁ − **F**ᵢ₊₁ with
//! **F**₀ = **F**_M = 0, Δ**B**ᵢ the connector increments of `noise`.
//!
//! * [`Scheme::Euler`]: **Q**ⁿ⁺¹ = **Q**ⁿ + Δt κⁿ·**Q**ⁿ − a(A**F**ⁿ) + Δ**B** (weak order 1).
//! * [`Scheme::SemiImplicit`]: the three-step predictor–corrector of Somasi et al. (2002)
//!   (METHOD.md §3.1). Its converged fixed point is
//!   **Q**ᵢⁿ⁺¹ = **Q**ᵢⁿ + ½Δt(κⁿ·**Q**ᵢⁿ + κⁿ⁺¹·**Q**ᵢⁿ⁺¹) − a(A**F**ⁿ⁺¹)ᵢ + Δ**B**ᵢ:
//!   backward Euler in the springs, trapezoidal in the flow term (weak order 1).
//! * [`Scheme::Trapezoidal`]: the same predictor–corrector with the springs trapezoidal
//!   (own-spring coefficient Δt/4 instead of Δt/2, Öttinger-type; weak order 2):
//!   **Q**ᵢⁿ⁺¹ = **Q**ᵢⁿ + ½Δt(κⁿ·**Q**ᵢⁿ + κⁿ⁺¹·**Q**ᵢⁿ⁺¹) − ½a[(A**F**ⁿ)ᵢ + (A**F**ⁿ⁺¹)ᵢ] + Δ**B**ᵢ.
//!
//! With θ = 1 (Somasi) or ½ (trapezoidal), one corrector sweep solves for each spring i in turn
//!
//!   (sI − K)**Q**ᵢ = **Γ**ᵢ,  s = 1 + 2aθ f(Qᵢ),  K = ½Δt κⁿ⁺¹,
//!   **Γ**ᵢ = **Q**ᵢⁿ + ½Δt κⁿ·**Q**ᵢⁿ − (1−θ)a(A**F**ⁿ)ᵢ + aθ(**F**ᵢ₋₁^new + **F**ᵢ₊₁^old) + Δ**B**ᵢ,
//!
//! with spring i − 1 already corrected in this sweep and spring i + 1 from the previous
//! iterate (the start on the first sweep: step 1 → step 2 → step 3 of METHOD.md §3.1).
//! FENE chains start from one explicit (Jacobi) step of the fixed-point map from the
//! predictor **Q**ᵖ, **Q**ᵢ⁰ = **Γ**ᵢ^base + ½Δtκⁿ⁺¹·**Q**ᵢᵖ − aθ(A**F**(**Q**ᵖ))ᵢ
//! (**Γ**^base: the iterate-free part of **Γ**), where that step contracts
//! ([`chain_step::jacobi_start_ok`]: not in the stiff regime, e.g. b = 2, Wi = 1000, where
//! the start stays **Q**ᵖ); Hookean chains from **Q**ᵖ. METHOD.md §3.1:
//! the start changes only the iteration count, not the fixed point. The predictor misses
//! the corrector by O(aθ f·Δ**B**) ~ Δt^{3/2}, set by this step's noise, which the
//! Jacobi step removes to the next order; the previous step's correction is no better start
//! (uncorrelated noise: √2 × the predictor's miss). Mean sweeps per step, FENE b = 50,
//! start-up shear Wi = 1 from equilibrium to t = 1, 2000 fields, measured 2026-12-15
//! (predictor → Jacobi start), semi-implicit / trapezoidal: Δt = 0.01, M = 3: 2 → 2 / 2 → 2;
//! M = 5: 3 → 2.03 / 3 → 2; M = 10: 3 → 2.08 / 3 → 2; Δt = 0.002, M = 3: 2 → 1.07 / 2 → 1;
//! M = 5: 2 → 1.24 / 2 → 1; M = 10: 2 → 1.37 / 2 → 1.
//! Sweeps repeat until ε = (Σᵢ|**Q**ᵢ^new − **Q**ᵢ^old|²)^½ < tol·max(1, ‖**Q**ⁿ‖).
//!
//! **Decision (documented deviation in the sweep, not in the fixed point).** METHOD.md §3.1
//! keeps κⁿ⁺¹·**Q**ᵢ on the previous iterate inside **Γ**. That sweep diverges once
//! ½Δt|κ| ≳ 1 + 2aθ (e.g. Wi = 1000, Δt = 0.1 λ_H: the iterate of a FENE spring cycles with
//! period 2). We put the flow term into the per-spring solve instead, so the iteration
//! contracts for any κΔt and is exact after one sweep for a dumbbell. The converged answer
//! is the same fixed point (a test checks it against the plain sweep, `implicit_flow = false`).
//! With κⁿ⁺¹ = 0 the FENE per-spring solve is exactly the cubic of METHOD.md §3.1
//! ([`fene_root`](super::spring::fene_root)); with κⁿ⁺¹ ≠ 0 it is the scalar equation
//! q = |(s(q)I − K)⁻¹**Γ**| on [0, √b), solved by safeguarded Newton, so |Q| < √b always.
//! Hookean springs have s constant: one precomputed 3×3 inverse, no root solve.

pub(crate) mod batch;
pub(crate) mod chain_step;
pub(crate) mod continuation;
pub(crate) mod fene_x;
pub(crate) mod lanes;
pub(crate) mod mat3;
pub(crate) mod newton;

pub use chain_step::Scratch;
pub use mat3::{Mat3, ZERO3};

use super::chain::Chain;
use super::error::PolymerError;
use super::fene::FlowPoly;
use super::spring::Spring;
use batch::LANES;
use chain_step::ChainFail;
use lanes::{W, WIDE};
use mat3::mm;

/// The integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Explicit Euler–Maruyama.
    Euler,
    /// Somasi et al. (2002) semi-implicit predictor–corrector (default).
    SemiImplicit,
    /// Trapezoidal (Öttinger-type) variant of the predictor–corrector.
    Trapezoidal,
}

impl Scheme {
    /// Theoretical weak order of the converged scheme (METHOD.md §3.3).
    pub fn weak_order(&self) -> f64 {
        match self {
            Scheme::Euler | Scheme::SemiImplicit => 1.0,
            Scheme::Trapezoidal => 2.0,
        }
    }
    /// Spring implicitness θ (1 backward Euler, ½ trapezoidal).
    pub(crate) fn theta(&self) -> f64 {
        match self {
            Scheme::Trapezoidal => 0.5,
            _ => 1.0,
        }
    }
}

/// Counters of corrector sweeps, summed over chains (deterministic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SweepStats {
    /// Chains advanced.
    pub chains: u64,
    /// Corrector sweeps, summed over chains.
    pub sweeps: u64,
    /// Largest sweep count of any chain.
    pub max_sweeps: u32,
}

impl SweepStats {
    /// Merge two counters.
    pub fn merge(self, o: SweepStats) -> SweepStats {
        SweepStats {
            chains: self.chains + o.chains,
            sweeps: self.sweeps + o.sweeps,
            max_sweeps: self.max_sweeps.max(o.max_sweeps),
        }
    }
    /// Mean sweeps per chain.
    pub fn mean(&self) -> f64 {
        if self.chains == 0 {
            0.0
        } else {
            self.sweeps as f64 / self.chains as f64
        }
    }
}

/// The per-(point, step) constants of one step: velocity gradients and the factored
/// implicit flow operator.
#[derive(Debug, Clone)]
pub struct StepContext {
    /// Time step Δt in λ_H.
    pub dt: f64,
    /// κⁿ (λ_H units).
    pub kn: Mat3,
    /// κⁿ⁺¹ (λ_H units).
    pub kn1: Mat3,
    /// Whether K = 0 (then the FENE solve is the plain cubic).
    pub(crate) k_zero: bool,
    /// Whether κⁿ⁺¹ = 0.
    pub(crate) kn1_zero: bool,
    /// Hookean: ((1 + c)I − K)⁻¹.
    pub(crate) hook_inv: Mat3,
    /// The implicit flow operator sI − K (FENE solves).
    pub(crate) flow: FlowPoly,
    /// The same operator's polynomials in x = s − 1 (the lock-step lane solve, `fene_x`).
    pub(crate) flow_x: fene_x::FlowX,
    /// Hookean chains (M ≥ 3; dumbbells keep their exact one-chain path, faster for one
    /// spring) with the implicit flow term: block-elimination factors Pᵢ of
    /// the linear corrector system (see `lanes`); empty otherwise.
    pub(crate) hook_factors: Vec<Mat3>,
}

/// Integrator for chains of one spring law and bead count.
#[derive(Debug, Clone)]
pub struct ChainIntegrator {
    /// Spring law.
    pub spring: Spring,
    /// Chain description.
    pub chain: Chain,
    /// Scheme.
    pub scheme: Scheme,
    /// Corrector tolerance (absolute on ε, scaled by max(1, ‖Qⁿ‖)).
    pub tol: f64,
    /// Sweep cap; hitting it is an error.
    pub max_sweeps: u32,
    /// Put κⁿ⁺¹ into the per-spring solve (default true; false gives the plain sweep of
    /// METHOD.md §3.1, kept for verification).
    pub implicit_flow: bool,
}

impl ChainIntegrator {
    /// A new integrator with the default tolerance 1e-10 and cap of 200 sweeps.
    pub fn new(spring: Spring, beads: usize, scheme: Scheme) -> Self {
        ChainIntegrator {
            spring,
            chain: Chain::new(beads),
            scheme,
            tol: 1e-10,
            max_sweeps: 200,
            implicit_flow: true,
        }
    }

    /// Own-spring implicit coefficient c = 2aθ = θΔt/2.
    #[inline(always)]
    pub(crate) fn own_coeff(&self, dt: f64) -> f64 {
        0.5 * self.scheme.theta() * dt
    }

    /// Precompute the step constants for velocity gradients `kn`, `kn1` (λ_H units) and
    /// time step `dt` (λ_H). Fails if (sI − K) can be singular for some admissible s.
    pub fn context(
        &self,
        kn: &Mat3,
        kn1: &Mat3,
        dt: f64,
        step: u64,
        point: usize,
    ) -> Result<StepContext, PolymerError> {
        let mut k = ZERO3;
        let mut k_zero = true;
        if self.implicit_flow && self.scheme != Scheme::Euler {
            for i in 0..3 {
                for j in 0..3 {
                    k[i][j] = 0.5 * dt * kn1[i][j];
                    if k[i][j] != 0.0 {
                        k_zero = false;
                    }
                }
            }
        }
        let c = self.own_coeff(dt);
        let mut ctx = StepContext {
            dt,
            kn: *kn,
            kn1: *kn1,
            k_zero,
            kn1_zero: kn1.iter().all(|r| r.iter().all(|&v| v == 0.0)),
            hook_inv: ZERO3,
            flow: FlowPoly::default(),
            flow_x: fene_x::FlowX::default(),
            hook_factors: Vec::new(),
        };
        if self.scheme == Scheme::Euler {
            return Ok(ctx);
        }
        if !k_zero {
            let km = nalgebra::Matrix3::from_fn(|i, j| k[i][j]);
            let eig = km
                .complex_eigenvalues()
                .iter()
                .map(|z| z.re)
                .fold(f64::NEG_INFINITY, f64::max);
            if eig >= (1.0 + c) * (1.0 - 1e-9) {
                // eig scales with dt: eig(dt') = eig·dt'/dt; c scales too, so bisect-free bound:
                // need ½dt'·e < 1 + θdt'/2 with e = 2eig/dt → dt' < 1/(e/2·... ) (e > θ).
                let e = 2.0 * eig / dt;
                let th = self.scheme.theta();
                let dt_max = if e > th {
                    2.0 / (e - th)
                } else {
                    f64::INFINITY
                };
                return Err(PolymerError::SingularFlowTerm {
                    step,
                    point,
                    eig,
                    limit: 1.0 + c,
                    dt_max,
                });
            }
        }
        let t1 = k[0][0] + k[1][1] + k[2][2];
        let k2 = mm(&k, &k);
        let trk2 = k2[0][0] + k2[1][1] + k2[2][2];
        let t2 = 0.5 * (t1 * t1 - trk2);
        let t3 = k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1])
            - k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0])
            + k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0]);
        let mut adj1 = k;
        let mut adj2 = ZERO3;
        for i in 0..3 {
            adj1[i][i] -= t1;
            for j in 0..3 {
                adj2[i][j] = k2[i][j] - t1 * k[i][j] + if i == j { t2 } else { 0.0 };
            }
        }
        let s = 1.0 + c;
        let det = s * s * s - t1 * s * s + t2 * s - t3;
        let mut hook_inv = ZERO3;
        for i in 0..3 {
            for j in 0..3 {
                hook_inv[i][j] =
                    (if i == j { s * s } else { 0.0 } + s * adj1[i][j] + adj2[i][j]) / det;
            }
        }
        ctx.hook_inv = hook_inv;
        let ns = self.chain.springs();
        if self.spring.is_hookean() && self.implicit_flow && ns >= 2 {
            ctx.hook_factors = lanes::hookean_factors(&hook_inv, 0.5 * c, ns);
        }
        ctx.flow = FlowPoly {
            adj1,
            adj2,
            t1,
            t2,
            t3,
        };
        let b = match self.spring {
            Spring::Fene { b } => b,
            Spring::Hookean => 0.0,
        };
        ctx.flow_x = fene_x::FlowX::new(&ctx.flow, c, b);
        Ok(ctx)
    }
}

impl ChainIntegrator {
    /// Advance `chains` consecutive chains (connector slices of length `chains × (M−1)`)
    /// by one step. `noise` holds their increments (3(M−1) per chain), `first_field` is the
    /// field index of the first chain (for diagnostics), `step`/`point` likewise.
    #[allow(clippy::too_many_arguments)]
    pub fn step_chains(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        noise: &[f64],
        first_field: usize,
        step: u64,
        point: usize,
        scratch: &mut Scratch,
    ) -> Result<SweepStats, PolymerError> {
        self.step_chains_impl(
            ctx,
            qx,
            qy,
            qz,
            noise,
            first_field,
            step,
            point,
            scratch,
            true,
        )
    }

    /// [`Self::step_chains`] on the scalar reference path only (no lane batching; the FENE
    /// dumbbell batch is bitwise identical to its scalar form and stays). For tests that
    /// compare the lane-batched kernel against the reference.
    #[allow(clippy::too_many_arguments)]
    pub fn step_chains_scalar(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        noise: &[f64],
        first_field: usize,
        step: u64,
        point: usize,
        scratch: &mut Scratch,
    ) -> Result<SweepStats, PolymerError> {
        self.step_chains_impl(
            ctx,
            qx,
            qy,
            qz,
            noise,
            first_field,
            step,
            point,
            scratch,
            false,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn step_chains_impl(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        noise: &[f64],
        first_field: usize,
        step: u64,
        point: usize,
        scratch: &mut Scratch,
        use_lanes: bool,
    ) -> Result<SweepStats, PolymerError> {
        let ns = self.chain.springs();
        scratch.ensure(ns);
        let mut stats = SweepStats::default();
        let nchains = qx.len() / ns;
        let mut first = 0;
        if let (1, true, Spring::Fene { b }, true) = (
            ns,
            self.implicit_flow && self.scheme != Scheme::Euler,
            self.spring,
            use_lanes,
        ) {
            // FENE dumbbells, lock-step lanes; a group that fails goes to the paths below.
            first = self.fene_dumbbells_direct(ctx, b, qx, qy, qz, noise);
            stats.chains += first as u64;
            stats.sweeps += first as u64;
            stats.max_sweeps = stats.max_sweeps.max(u32::from(first > 0));
        }
        if let (1, true, Spring::Fene { b }) = (
            ns,
            self.implicit_flow && self.scheme != Scheme::Euler,
            self.spring,
        ) {
            // FENE dumbbells: batched, one sweep each (exact, see the fast path in step_chain).
            let full = (nchains - first) / LANES * LANES + first;
            for ch in (first..full).step_by(LANES) {
                let r = ch..ch + LANES;
                if let Some(l) = self.fene_dumbbells(
                    ctx,
                    b,
                    &mut qx[r.clone()],
                    &mut qy[r.clone()],
                    &mut qz[r],
                    &noise[3 * ch..3 * (ch + LANES)],
                ) {
                    return Err(PolymerError::NonFinite {
                        step,
                        point,
                        field: first_field + ch + l,
                        spring: 0,
                        magnitude: f64::NAN,
                    });
                }
            }
            stats.chains += (full - first) as u64;
            stats.sweeps += (full - first) as u64;
            stats.max_sweeps = stats.max_sweeps.max(u32::from(full > first));
            first = full;
        }
        if use_lanes && self.dumbbells_direct_apply() {
            let done = first
                + self.dumbbells_direct(
                    ctx,
                    &mut qx[first..],
                    &mut qy[first..],
                    &mut qz[first..],
                    &noise[3 * first..],
                );
            let sweeps = u32::from(self.scheme != Scheme::Euler);
            stats.chains += (done - first) as u64;
            stats.sweeps += (done - first) as u64 * sweeps as u64;
            if done > first {
                stats.max_sweeps = stats.max_sweeps.max(sweeps);
            }
            // the first chain that failed (if any) and the rest: the scalar path names the error
            first = done;
        } else if use_lanes
            && self.lanes_apply()
            && (ns >= 2 || !ctx.hook_factors.is_empty() || self.scheme == Scheme::Euler)
        {
            // batches of WIDE chains where they pay (`wide_lanes`), then of W; the grouping
            // depends only on the chain index and the context, never on the CPU or threads
            let (q, ids) = ([&mut *qx, &mut *qy, &mut *qz], (first_field, step, point));
            let mut ch = first;
            if self.wide_lanes(ctx) {
                let pick: fn(&mut Scratch) -> &mut lanes::LaneScratch<WIDE> = |s| &mut s.lanes_wide;
                ch = self.batches(ctx, q, noise, ids, ch, scratch, &mut stats, pick)?;
            }
            let q = [&mut *qx, &mut *qy, &mut *qz];
            let pick: fn(&mut Scratch) -> &mut lanes::LaneScratch<W> = |s| &mut s.lanes;
            ch = self.batches(ctx, q, noise, ids, ch, scratch, &mut stats, pick)?;
            first = ch;
        }
        self.scalar_range(
            ctx,
            [qx, qy, qz],
            noise,
            (first_field, step, point),
            first..nchains,
            scratch,
            &mut stats,
        )?;
        Ok(stats)
    }

    /// Advance chains `first..` in lane batches of `N` while a whole batch is left
    /// ([`Self::step_lanes`], with the work arrays `pick` selects); a chain a batch left
    /// (`None`: nothing written) is redone on the scalar path (the chain Newton, or the error
    /// that names it). Counts into `stats`; returns the first chain not done.
    #[allow(clippy::too_many_arguments)]
    fn batches<const N: usize>(
        &self,
        ctx: &StepContext,
        q: [&mut [f64]; 3],
        noise: &[f64],
        ids: (usize, u64, usize),
        first: usize,
        scratch: &mut Scratch,
        stats: &mut SweepStats,
        pick: fn(&mut Scratch) -> &mut lanes::LaneScratch<N>,
    ) -> Result<usize, PolymerError> {
        let ns = self.chain.springs();
        let [qx, qy, qz] = q;
        let mut ch = first;
        while ch + N <= qx.len() / ns {
            let r = ch * ns..(ch + N) * ns;
            let res = self.step_lanes(
                ctx,
                &mut qx[r.clone()],
                &mut qy[r.clone()],
                &mut qz[r],
                &noise[ch * 3 * ns..(ch + N) * 3 * ns],
                pick(scratch),
            );
            for (l, v) in res.into_iter().enumerate() {
                match v {
                    Some(sw) => {
                        stats.chains += 1;
                        stats.sweeps += sw as u64;
                        stats.max_sweeps = stats.max_sweeps.max(sw);
                    }
                    None => self.scalar_range(
                        ctx,
                        [&mut *qx, &mut *qy, &mut *qz],
                        noise,
                        ids,
                        ch + l..ch + l + 1,
                        scratch,
                        stats,
                    )?,
                }
            }
            ch += N;
        }
        Ok(ch)
    }

    /// Chains `range` of a slice on the scalar path, counted into `stats`.
    #[allow(clippy::too_many_arguments)]
    fn scalar_range(
        &self,
        ctx: &StepContext,
        q: [&mut [f64]; 3],
        noise: &[f64],
        (first_field, step, point): (usize, u64, usize),
        range: std::ops::Range<usize>,
        scratch: &mut Scratch,
        stats: &mut SweepStats,
    ) -> Result<(), PolymerError> {
        let ns = self.chain.springs();
        let [qx, qy, qz] = q;
        for ch in range {
            let r = ch * ns..(ch + 1) * ns;
            let db = &noise[ch * 3 * ns..(ch + 1) * 3 * ns];
            let res = self.step_chain(
                ctx,
                &mut qx[r.clone()],
                &mut qy[r.clone()],
                &mut qz[r],
                db,
                scratch,
            );
            let field = first_field + ch;
            match res {
                Ok(sw) => {
                    stats.chains += 1;
                    stats.sweeps += sw as u64;
                    stats.max_sweeps = stats.max_sweeps.max(sw);
                }
                Err(ChainFail::NotConverged { sweeps, residual }) => {
                    return Err(PolymerError::NotConverged {
                        step,
                        point,
                        field,
                        sweeps,
                        residual,
                        tol: self.tol,
                    })
                }
                Err(ChainFail::OverExtended { spring, ratio }) => {
                    return Err(PolymerError::OverExtended {
                        step,
                        point,
                        field,
                        spring,
                        ratio,
                    })
                }
                Err(ChainFail::NonFinite { spring, magnitude }) => {
                    return Err(PolymerError::NonFinite {
                        step,
                        point,
                        field,
                        spring,
                        magnitude,
                    })
                }
            }
        }
        Ok(())
    }
}
