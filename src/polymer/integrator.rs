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
//! iterate (the predictor on the first sweep: step 1 → step 2 → step 3 of METHOD.md §3.1).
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

use super::chain::Chain;
use super::error::PolymerError;
use super::spring::{fene_root, Spring};

/// A 3×3 matrix, row-major: `m[α][β]`.
pub type Mat3 = [[f64; 3]; 3];

/// The zero matrix.
pub const ZERO3: Mat3 = [[0.0; 3]; 3];

#[inline(always)]
fn mv(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn mm(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = ZERO3;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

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
    fn theta(&self) -> f64 {
        match self {
            Scheme::Trapezoidal => 0.5,
            _ => 1.0,
        }
    }
}

/// Counters of corrector sweeps, summed over chains (deterministic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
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
    k_zero: bool,
    /// Whether κⁿ⁺¹ = 0.
    kn1_zero: bool,
    /// Hookean: ((1 + c)I − K)⁻¹.
    hook_inv: Mat3,
    /// adj(sI − K) = s²I + s·adj1 + adj2; det(sI − K) = s³ − t1 s² + t2 s − t3.
    adj1: Mat3,
    adj2: Mat3,
    t1: f64,
    t2: f64,
    t3: f64,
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
}

impl Scratch {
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
                v.resize(ns, [0.0; 3]);
            }
        }
    }
}

/// Where a single chain step failed (the caller adds step/point/field).
enum ChainFail {
    NotConverged { sweeps: u32, residual: f64 },
    OverExtended { spring: usize, ratio: f64 },
    NonFinite { spring: usize, magnitude: f64 },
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
    fn own_coeff(&self, dt: f64) -> f64 {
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
            adj1: ZERO3,
            adj2: ZERO3,
            t1: 0.0,
            t2: 0.0,
            t3: 0.0,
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
        ctx.adj1 = adj1;
        ctx.adj2 = adj2;
        ctx.t1 = t1;
        ctx.t2 = t2;
        ctx.t3 = t3;
        Ok(ctx)
    }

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
                        ctx,
                        g,
                        c,
                        b,
                        1.0 + c / (1.0 - (q_guess * q_guess / b).min(1.0 - 1e-16)),
                    )
                }
            }
        }
    }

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
        let ns = self.chain.springs();
        scratch.ensure(ns);
        let mut stats = SweepStats::default();
        let nchains = qx.len() / ns;
        let mut first = 0;
        if let (1, true, Spring::Fene { b }) = (
            ns,
            self.implicit_flow && self.scheme != Scheme::Euler,
            self.spring,
        ) {
            // FENE dumbbells: batched, one sweep each (exact, see the fast path in step_chain).
            let full = nchains / LANES * LANES;
            for ch in (0..full).step_by(LANES) {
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
            stats.chains += full as u64;
            stats.sweeps += full as u64;
            stats.max_sweeps = stats.max_sweeps.max(u32::from(full > 0));
            first = full;
        }
        for ch in first..nchains {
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
        Ok(stats)
    }

    /// One chain, one step. Returns the number of corrector sweeps (0 for Euler).
    #[inline]
    fn step_chain(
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
                Spring::Fene { b } => fene_flow_solve(ctx, g, c, b, 1.0 + c * f),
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
        // Time-n connectors and forces.
        for i in 0..ns {
            let q = [qx[i], qy[i], qz[i]];
            let f = sp.factor(dot(q, q));
            qnorm2 += dot(q, q);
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
        let scale = qnorm2.sqrt().max(1.0);
        // A dumbbell's Γ does not depend on the iterate (no neighbours; the flow term is in the
        // solve, or zero), so one sweep is exact.
        let single = ns == 1 && (self.implicit_flow || ctx.kn1_zero);
        let mut sweeps = 0u32;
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
            if eps < self.tol * scale {
                break;
            }
            if sweeps >= self.max_sweeps {
                return Err(ChainFail::NotConverged {
                    sweeps,
                    residual: eps / scale,
                });
            }
            std::mem::swap(&mut s.qold, &mut s.qnew);
            std::mem::swap(&mut s.fold, &mut s.fnew);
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
            qx[i] = q[0];
            qy[i] = q[1];
            qz[i] = q[2];
        }
        Ok(sweeps)
    }
}

/// Inputs of one FENE per-spring solve: **Γ** and its images under adj1, adj2.
#[derive(Clone, Copy)]
struct FeneSolve {
    g: [f64; 3],
    u: [f64; 3],
    w: [f64; 3],
}

impl FeneSolve {
    #[inline(always)]
    fn new(ctx: &StepContext, g: [f64; 3]) -> Self {
        FeneSolve {
            g,
            u: mv(&ctx.adj1, g),
            w: mv(&ctx.adj2, g),
        }
    }

    /// **v**(s) and D(s).
    #[inline(always)]
    fn vd(&self, ctx: &StepContext, sv: f64) -> ([f64; 3], f64) {
        let (g, u, w) = (self.g, self.u, self.w);
        let s2 = sv * sv;
        let v = [
            s2 * g[0] + sv * u[0] + w[0],
            s2 * g[1] + sv * u[1] + w[1],
            s2 * g[2] + sv * u[2] + w[2],
        ];
        (v, ((sv - ctx.t1) * sv + ctx.t2) * sv - ctx.t3)
    }

    /// P(s) and P'(s).
    #[inline(always)]
    fn p(&self, ctx: &StepContext, sv: f64, b: f64, c: f64) -> (f64, f64) {
        let (g, u) = (self.g, self.u);
        let (v, d) = self.vd(ctx, sv);
        let vp = [
            2.0 * sv * g[0] + u[0],
            2.0 * sv * g[1] + u[1],
            2.0 * sv * g[2] + u[2],
        ];
        let dp = (3.0 * sv - 2.0 * ctx.t1) * sv + ctx.t2;
        let e = sv - 1.0 - c;
        let vv = dot(v, v);
        let pv = b * e * d * d - (sv - 1.0) * vv;
        let pp = b * d * d + 2.0 * b * e * d * dp - vv - 2.0 * (sv - 1.0) * dot(v, vp);
        (pv, pp)
    }

    /// **Q** = **v**(s)/D(s), guarded so that |**Q**| < √b against round-off (a guard, not a
    /// clamp of a legitimate state: the exact root has |Q|² = b(1 − c/(s − 1)) < b).
    #[inline(always)]
    fn q(&self, ctx: &StepContext, sv: f64, b: f64, c: f64) -> [f64; 3] {
        let (v, d) = self.vd(ctx, sv);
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

/// State of one safeguarded Newton iteration on P(s) over the bracket [lo, hi).
#[derive(Clone, Copy)]
struct Newton {
    s: f64,
    lo: f64,
    hi: f64,
    done: bool,
}

impl Newton {
    #[inline(always)]
    fn start(s_guess: f64, c: f64) -> Self {
        let lo = 1.0 + c;
        let s = if s_guess > lo && s_guess.is_finite() {
            s_guess
        } else {
            lo * (1.0 + 1e-3)
        };
        Newton {
            s,
            lo,
            hi: f64::INFINITY,
            done: false,
        }
    }

    /// One update from P(s), P'(s) at the current s.
    #[inline(always)]
    fn update(&mut self, pv: f64, pp: f64) {
        let sv = self.s;
        if pv == 0.0 {
            self.done = true;
            return;
        }
        if pv > 0.0 {
            self.hi = sv;
        } else {
            self.lo = sv;
        }
        let step = if pp > 0.0 { pv / pp } else { f64::NAN };
        // A Newton step below round-off at the current iterate: converged here (without this
        // a step that lands exactly on the bracket end would trigger a needless bisection).
        if step.abs() <= 4.0 * f64::EPSILON * sv {
            self.done = true;
            return;
        }
        let mut sn = sv - step;
        let newton = sn > self.lo && sn < self.hi;
        if !newton {
            sn = if self.hi.is_finite() {
                0.5 * (self.lo + self.hi)
            } else {
                2.0 * self.lo
            };
        }
        // quadratic convergence: a Newton step below 1e-9 (s − 1) leaves ~1e-18 relative error
        self.done = (newton && (sn - sv).abs() <= 1e-9 * (sn - 1.0))
            || (self.hi.is_finite() && (self.hi - self.lo) <= 4.0 * f64::EPSILON * self.hi);
        self.s = sn;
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
fn fene_flow_solve(ctx: &StepContext, g: [f64; 3], c: f64, b: f64, s_guess: f64) -> [f64; 3] {
    let fs = FeneSolve::new(ctx, g);
    let mut nt = Newton::start(s_guess, c);
    for _ in 0..300 {
        let (pv, pp) = fs.p(ctx, nt.s, b, c);
        nt.update(pv, pp);
        if nt.done {
            break;
        }
    }
    fs.q(ctx, nt.s, b, c)
}

/// Dumbbells per batch in the FENE fast path: independent Newton iterations interleaved so
/// that their division/dependency latencies overlap.
const LANES: usize = 4;

impl ChainIntegrator {
    /// FENE dumbbells (M = 2) with the implicit flow term, `LANES` at a time (the same
    /// arithmetic as the one-chain path, so results are identical). Returns the lane of a
    /// non-finite result, if any.
    #[inline]
    fn fene_dumbbells(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> Option<usize> {
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let theta = self.scheme.theta();
        let c = 2.0 * a * theta;
        let mut fs = [FeneSolve {
            g: [0.0; 3],
            u: [0.0; 3],
            w: [0.0; 3],
        }; LANES];
        let mut nt = [Newton {
            s: 0.0,
            lo: 0.0,
            hi: 0.0,
            done: false,
        }; LANES];
        for l in 0..LANES {
            let q = [qx[l], qy[l], qz[l]];
            let f = 1.0 / (1.0 - dot(q, q) / b);
            let kq = mv(&ctx.kn, q);
            let ex = 1.0 - 2.0 * (1.0 - theta) * a * f;
            let g = [
                ex * q[0] + 0.5 * dt * kq[0] + db[3 * l],
                ex * q[1] + 0.5 * dt * kq[1] + db[3 * l + 1],
                ex * q[2] + 0.5 * dt * kq[2] + db[3 * l + 2],
            ];
            fs[l] = FeneSolve::new(ctx, g);
            nt[l] = Newton::start(1.0 + c * f, c);
        }
        for _ in 0..300 {
            let mut active = false;
            for l in 0..LANES {
                if !nt[l].done {
                    let (pv, pp) = fs[l].p(ctx, nt[l].s, b, c);
                    nt[l].update(pv, pp);
                    active |= !nt[l].done;
                }
            }
            if !active {
                break;
            }
        }
        let mut bad = None;
        for l in 0..LANES {
            let q = fs[l].q(ctx, nt[l].s, b, c);
            if !dot(q, q).is_finite() && bad.is_none() {
                bad = Some(l);
            }
            qx[l] = q[0];
            qy[l] = q[1];
            qz[l] = q[2];
        }
        bad
    }
}

/// Split `points × fields` chains into work items that never cross a point boundary:
/// whole points when there are many, chunks of at most `max_fields` fields otherwise.
fn work_ranges(points: usize, fields: usize, max_fields: usize) -> Vec<(usize, usize, usize)> {
    // Independent of the thread count (the partition must not change results).
    let per = if points >= 4 {
        fields
    } else {
        max_fields.min(fields).max(1)
    };
    let mut out = Vec::new();
    for p in 0..points {
        let mut k = 0;
        while k < fields {
            let n = per.min(fields - k);
            out.push((p, k, n));
            k += n;
        }
    }
    out
}

impl ChainIntegrator {
    /// Advance every chain of `fields` by one step with the shared noise table `noise`
    /// (the BCF rule: the same increments at every point) and per-point contexts `ctx`
    /// (`ctx.len()` = number of points, or 1 to use the same context everywhere).
    /// Parallel over points (or field chunks for few points); the result does not depend
    /// on the thread count, and the reported error is the first in (point, field) order.
    pub fn advance(
        &self,
        fields: &mut super::ConfigFields,
        ctx: &[StepContext],
        noise: &super::NoiseTable,
        step: u64,
    ) -> Result<SweepStats, PolymerError> {
        use rayon::prelude::*;
        let ns = fields.springs;
        let nf = fields.fields;
        let ranges = work_ranges(fields.points, nf, 256);
        // carve mutable sub-slices in order
        let mut items = Vec::with_capacity(ranges.len());
        let (mut rx, mut ry, mut rz) = (&mut fields.qx[..], &mut fields.qy[..], &mut fields.qz[..]);
        for &(p, k0, n) in &ranges {
            let len = n * ns;
            let (ax, bx) = rx.split_at_mut(len);
            let (ay, by) = ry.split_at_mut(len);
            let (az, bz) = rz.split_at_mut(len);
            items.push((p, k0, ax, ay, az));
            rx = bx;
            ry = by;
            rz = bz;
        }
        let results: Vec<Result<SweepStats, PolymerError>> = items
            .into_par_iter()
            .map_init(Scratch::default, |scratch, (p, k0, qx, qy, qz)| {
                let c = if ctx.len() == 1 { &ctx[0] } else { &ctx[p] };
                let nz = &noise.db[k0 * 3 * ns..];
                self.step_chains(c, qx, qy, qz, nz, k0, step, p, scratch)
            })
            .collect();
        let mut total = SweepStats::default();
        for r in results {
            total = total.merge(r?);
        }
        Ok(total)
    }
}
