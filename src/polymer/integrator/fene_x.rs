//! The FENE spring solve with the implicit flow term for `N` lanes in lock step, written so
//! that every statement is one vector operation over the lanes (no per-lane branches: the
//! bracket, the bisection fallback and the convergence mask are selects).
//!
//! The equation is that of [`crate::polymer::fene`]'s s-form (METHOD.md §3.1/§3.2:
//! (sI − K)**Q** = **Γ**, s = 1 + c f(Q)), in the unknown x = s − 1 = c f(Q) ∈ [c, ∞) instead
//! of s (x keeps the digits that s − 1 loses when s ≈ 1). With s = 1 + x,
//!
//!   **v**(x) = adj(sI − K)**Γ** = **A** + x**B** + x²**C**,  **A** = **Γ** + adj1**Γ** + adj2**Γ**,
//!   **B** = 2**Γ** + adj1**Γ**, **C** = **Γ**;  D(x) = det(sI − K) (cubic, per step context),
//!
//!   P(x) = b(x − c)E(x) − x V(x) = 0,  E = D² (degree 6), V = |**v**|² (quartic, five
//!   coefficients per spring),
//!
//! with P(c) = −cV(c) ≤ 0 and P → +∞: the same polynomial as the s-form (times nothing: it
//! *is* P(s) at s = 1 + x). Its eight coefficients are b(x − c)E(x)'s, formed once per step
//! context ([`FlowX::pe`]), minus those of xV(x) (five subtractions per spring). Safeguarded
//! Newton from the caller's guess, with the s-form's bracket and stopping rules ([`S_RULE`]:
//! a Newton step ≤ 1e-9 x, or a bracket below 4ε; and [`PREDICTED_TOL`]: Newton's predicted
//! error after the step below ε x), and **Q** = **v**(x)/D(x) guarded as in
//! `FeneSolve::q`. Per iteration one Horner evaluation of P with its first and second
//! derivative (about 20 FMAs; evaluating the structured form b(x − c)D² − xV, as before
//! 2026-12-21, took as many FMAs and about 20 other operations) and one division, no
//! square root.
//!
//! Optionally the guess x₀ is first replaced by one step of the fixed-point map
//! x₁ = c/(1 − |**Q**(x₀)|²/b) = c·bE/(bE − V) at x₀, where admissible (bE > V, x₁ > c).
//! The map contracts by about c f²·2|Q|²/(b s), of order 1e-4 at the bench setting, so x₁
//! is close enough that one Newton step usually meets the predicted-error stop: measured
//! 2026-12-21, FENE b = 50 dumbbells, shear Wi = 1, Δt = 1e-3 λ_H, trapezoidal, 2.01 → 1.37
//! iterations per group of 8. Chain springs, whose guess is the previous sweep's iterate
//! and which take 1.00 iterations, do not use it.
//!
//! Dumbbells first try the map alone ([`fene_fp_lanes`]): iterated with a rigorous bound
//! on its contraction, it stops with the same precision after about three evaluations of
//! **v** and D, each cheaper than a Newton step, and needs neither V's coefficients nor P's
//! (measured 2026-12-21, the setting above: 2.95 map iterations per group of 8, no group
//! left to Newton, the dumbbell step 1.27× faster than map start + Newton, AVX2). Where
//! it will not stop within [`FP_MAX`] (a stretched lane or a large Δt: L̂ not small), the
//! group goes on with the Newton above from the map's last iterate, sharing its set-up.
//! With the AVX-512 dumbbell loop (measured 2026-12-22 against Newton alone, interleaved):
//! 1.05–1.07 at Δt = 1e-3 λ_H, 1.05 at 3e-3, 0.92–0.95 at 0.01 (where most groups go to
//! Newton).
//!
//! All lanes iterate until every lane has met the stopping rule (a converged lane's Newton
//! step is at round-off, so it stays put), which keeps the updates plain selects; if that has
//! not happened after [`MAX_IT`] iterations the group is reported (`ok = false`) and the
//! caller redoes it on the scalar path.

use crate::polymer::fene::{FlowPoly, S_RULE};
use crate::polymer::spring::fene_factor;

/// Iteration cap of the lock-step Newton (the scalar s-form allows 300; a group that needs
/// more than this goes to the scalar path). Measured 2026-12-15, FENE b = 50, shear Wi = 1,
/// Δt = 1e-3 λ_H (the bench setting): dumbbells from the time-n guess 2–3 iterations per
/// group of 8 (3 in the first step, 2 once the fields are stretched); M = 10 chains from the
/// previous sweep's iterate 1.7–2.0 per group of 4, averaged over the sweeps (with the step
/// rule alone; 2.06 and 1.00 with the predicted-error stop, [`PREDICTED_TOL`]).
pub(crate) const MAX_IT: usize = 60;

/// The predicted-error stop: after a Newton step s from x, the error of x − s is
/// |P''(ξ)| s²/(2P'(x)) (Taylor, ξ between x and the root); the solve stops when that,
/// with P'' taken at x, is at most ε·x_new, i.e. |P''| s² ≤ `PREDICTED_TOL`·x_new·P' with
/// `PREDICTED_TOL` = 2ε. The step rule alone ([`S_RULE`]: |s| ≤ 1e-9 x) needs one more
/// iteration whose step only confirms the round-off: measured 2026-12-21, FENE b = 50,
/// shear Wi = 1, Δt = 1e-3 λ_H (the bench setting), every dumbbell group took 3 iterations
/// with the step rule (second step ~1e-8 x, error after it ~1e-20 x) and 2.06 with this
/// one; M = 10 chains went from 1.95 to 1.00 per solve. At Δt = 1e-2 λ_H: dumbbells 3 → 3,
/// M = 10 chains 1.75 → 1.40.
pub(crate) const PREDICTED_TOL: f64 = 2.0 * f64::EPSILON;

/// Per-context polynomial coefficients of the x-form (module docs), lowest power first.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct FlowX {
    /// D(1 + x), degree 3.
    pub d: [f64; 4],
    /// b(x − c)E(x), E = D², degree 7: the part of P that is the same for every spring of
    /// the context (P = this − xV).
    pub pe: [f64; 8],
    /// The own coefficient c = ½θΔt that `pe` was formed with.
    pub c: f64,
    /// The FENE parameter b that `pe` was formed with (0 in a Hookean integrator's context).
    pub b: f64,
    /// 2/(c(1 + c − ‖K‖_F)), the factor of the contraction bound of the fixed-point map
    /// ([`fene_fp_lanes`]); +∞ where that bound is not used (‖K‖_F ≥ ½ or c = 0).
    pub lg: f64,
}

impl FlowX {
    /// From det(sI − K) = s³ − t1 s² + t2 s − t3, for the own coefficient c = ½θΔt and the
    /// FENE parameter b of the step (any b for a spring law that does not use the x-form).
    pub(crate) fn new(op: &FlowPoly, c: f64, b: f64) -> Self {
        let (t1, t2, t3) = (op.t1, op.t2, op.t3);
        // Taylor shift s = 1 + x
        let d = [1.0 - t1 + t2 - t3, 3.0 - 2.0 * t1 + t2, 3.0 - t1, 1.0];
        let mut e = [0.0; 7];
        for (i, di) in d.iter().enumerate() {
            for (j, dj) in d.iter().enumerate() {
                e[i + j] += di * dj;
            }
        }
        let mut pe = [0.0; 8];
        for k in 0..8 {
            let lower = if k > 0 { e[k - 1] } else { 0.0 };
            let own = if k < 7 { e[k] } else { 0.0 };
            pe[k] = b * (lower - c * own);
        }
        // K = adj1 + t1 I (the context's ½Δt κⁿ⁺¹)
        let mut kf2 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let kij = op.adj1[i][j] + if i == j { t1 } else { 0.0 };
                kf2 += kij * kij;
            }
        }
        let kf = kf2.sqrt();
        let lg = if c > 0.0 && kf < 0.5 {
            2.0 / (c * (1.0 + c - kf))
        } else {
            f64::INFINITY
        };
        FlowX { d, pe, c, b, lg }
    }
}

/// Iteration cap of [`fene_fp_lanes`]'s map (a group that has not met its stop by then, or
/// is projected not to, goes on with Newton). Measured 2026-12-22 (FENE b = 50 dumbbells,
/// AVX-512, 1 thread, interleaved against Newton alone): at Δt = 1e-3 λ_H every group
/// stops in 3; at Δt = 0.01 λ_H most groups carry a stretched lane (L̂ up to ~0.2) and go
/// to Newton; a cap of 8 let more groups finish by the map but was no faster.
pub(crate) const FP_MAX: usize = 4;

/// The stop of [`fene_fp_lanes`]: the bound on the error of the last iterate, relative to
/// s = 1 + x (the precision to which **Q** = (sI − K)⁻¹**Γ** depends on x).
pub(crate) const FP_TOL: f64 = 2.0 * f64::EPSILON;

/// FENE dumbbells' spring solve for `N` lanes in lock step by the fixed-point map
/// x ← φ(x) = c/(1 − |**Q**(x)|²/b) = c·bE/(bE − V) alone (module docs), with an a-posteriori
/// error bound instead of Newton: φ'(x) = (c f²/b)·d|**Q**|²/dx and d|**Q**|²/dx =
/// −2**Q**ᵀ(sI − K)⁻¹**Q**, so with |**Q**|² = b(1 − 1/f) and ‖(sI − K)⁻¹‖ ≤ 1/(1 + c − ‖K‖)
/// (s ≥ 1 + c, ‖K‖ ≤ ‖K‖_F < 1 + c)
///
///   |φ'| ≤ L̂ = 2c f(f − 1)/(1 + c − ‖K‖_F) = `lg`·x(x − c),  f = x/c,
///
/// where f is that of **Q**(ξ), ξ between x_k and the root x*: with δ = |x_{k+1} − x_k| and
/// L̂ ≤ ½, both ξ and φ(ξ) = c f lie below max(x_k, x_{k+1}) + δ, where L̂ is taken (it grows
/// with x). Then |x_{k+1} − x*| ≤ L̂/(1 − L̂)·δ (mean value theorem), and a lane has
/// converged when that is at most [`FP_TOL`]·(1 + x_{k+1}). Each iteration evaluates
/// **v**(x) = **A** + x**B** + x²**C** and D(x) directly (no quartic V, no degree-7 P): about
/// 25 operations and one division. At the bench setting L̂ ≈ 1e-4 and the time-n guess
/// x = c f(**Q**ⁿ) is within a few 1e-3 relative, so two iterations meet the stop.
///
/// The map stops early, for the whole group, as soon as one lane is projected to miss the
/// stop within [`FP_MAX`] (its bound times L̂ per iteration left), has L̂ > ½, or left
/// [c, ∞) or the finite numbers. Such a group, one whose **Q** would reach |**Q**|² ≥ b, and
/// every group of a context without a bound (`lg` = ∞) go on with the Newton of
/// [`fene_x_lanes`], with the same **A**, **B** and from the map's last iterate (from the
/// guess and its one-step start where there is no bound).
///
/// Returns **Q**, whether every lane converged to a finite **Q** (the map's stop, or Newton's
/// as in [`fene_x_lanes`]), and whether the map alone finished the group.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(crate) fn fene_fp_lanes<const N: usize>(
    op: &FlowPoly,
    fx: &FlowX,
    g: &[[f64; N]; 3],
    x0: &[f64; N],
) -> ([[f64; N]; 3], bool, bool) {
    let (av, bv) = flow_ab(op, g);
    if fx.lg == f64::INFINITY {
        let (q, _, ok) = fene_x_core(fx, g, &av, &bv, x0, true);
        return (q, ok & all_finite(&q), false);
    }
    let (c, b, lg) = (fx.c, fx.b, fx.lg);
    let d = &fx.d;
    let mut x = [0.0; N];
    for l in 0..N {
        let ok = x0[l] >= c && x0[l].is_finite();
        x[l] = if ok { x0[l] } else { c * (1.0 + 1e-3) };
    }
    let mut done = false;
    for it in 0..FP_MAX {
        // iterations left after this one, for the lanes' projected bounds
        let r = FP_MAX - 1 - it;
        let mut all = true;
        let mut hopeless = false;
        for l in 0..N {
            let xv = x[l];
            let dv = d_at(d, xv);
            let mut vv = 0.0;
            for k in 0..3 {
                let vk = v_at(av[k][l], bv[k][l], g[k][l], xv);
                vv = vk.mul_add(vk, vv);
            }
            let be = b * (dv * dv);
            let xn = c * be / (be - vv);
            let dx = (xn - xv).abs();
            let xh = xv.max(xn) + dx;
            let lh = lg * xh * (xh - c);
            let bound = lh * dx;
            let tol = FP_TOL * (1.0 - lh) * (1.0 + xn);
            // the bound after the r iterations left, each contracting by at most L̂: L̂ʳ·bound
            // (L̂ʳ by the bits of r < 8)
            let l2 = lh * lh;
            let mut proj = bound;
            if r & 1 != 0 {
                proj *= lh;
            }
            if r & 2 != 0 {
                proj *= l2;
            }
            if r & 4 != 0 {
                proj *= l2 * l2;
            }
            // non-short-circuit `&`/`|`: one vector expression over the lanes (NaN fails all)
            let admissible = (xn >= c) & (lh <= 0.5);
            all &= admissible & (bound <= tol);
            hopeless |= !(admissible & (proj <= tol));
            x[l] = xn;
        }
        if all {
            done = true;
            break;
        }
        if hopeless {
            break;
        }
    }
    if done {
        let mut q = [[0.0; N]; 3];
        let mut ok = true;
        for l in 0..N {
            let xv = x[l];
            let id = inv_d(d, xv);
            let mut r2 = 0.0;
            for k in 0..3 {
                let qk = v_at(av[k][l], bv[k][l], g[k][l], xv) * id;
                q[k][l] = qk;
                r2 = qk.mul_add(qk, r2);
            }
            ok &= r2 < b;
        }
        if ok {
            return (q, true, true);
        }
    }
    // Newton from the last iterate (at least one map step from the guess), with the same
    // A and B
    let (q, _, ok) = fene_x_core(fx, g, &av, &bv, &x, false);
    (q, ok & all_finite(&q), false)
}

/// Whether every lane's |**Q**|² is finite.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn all_finite<const N: usize>(q: &[[f64; N]; 3]) -> bool {
    let mut ok = true;
    for l in 0..N {
        let r2 = q[0][l] * q[0][l] + q[1][l] * q[1][l] + q[2][l] * q[2][l];
        ok &= r2.is_finite();
    }
    ok
}

/// **A** = **Γ** + adj1**Γ** + adj2**Γ** and **B** = 2**Γ** + adj1**Γ** of **v**(x) =
/// **A** + x**B** + x²**Γ** (module docs), per lane.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
#[allow(clippy::type_complexity)]
fn flow_ab<const N: usize>(op: &FlowPoly, g: &[[f64; N]; 3]) -> ([[f64; N]; 3], [[f64; N]; 3]) {
    let m1 = &op.adj1;
    let m2 = &op.adj2;
    let mut av = [[0.0; N]; 3];
    let mut bv = [[0.0; N]; 3];
    for k in 0..3 {
        for l in 0..N {
            let (g0, g1, g2) = (g[0][l], g[1][l], g[2][l]);
            let u = m1[k][0] * g0 + m1[k][1] * g1 + m1[k][2] * g2;
            let w = m2[k][0] * g0 + m2[k][1] * g1 + m2[k][2] * g2;
            av[k][l] = g[k][l] + u + w;
            bv[k][l] = 2.0 * g[k][l] + u;
        }
    }
    (av, bv)
}

/// D(x) (coefficients lowest first) by Horner in fused steps.
#[inline(always)]
fn d_at(d: &[f64; 4], x: f64) -> f64 {
    let mut dv = d[3];
    for k in (0..3).rev() {
        dv = dv.mul_add(x, d[k]);
    }
    dv
}

/// 1/D(x), D by Horner in plain steps.
#[inline(always)]
fn inv_d(d: &[f64; 4], x: f64) -> f64 {
    1.0 / (((d[3] * x + d[2]) * x + d[1]) * x + d[0])
}

/// One component of **v**(x) = **A** + x**B** + x²**Γ**, fused: a + x(b + xγ).
#[inline(always)]
fn v_at(a: f64, b: f64, gamma: f64, x: f64) -> f64 {
    x.mul_add(x.mul_add(gamma, b), a)
}

/// Solve the x-form for `N` lanes of **Γ** (`g[component][lane]`) from the guesses `x0`
/// (x = c f; an inadmissible guess starts at c(1 + 1e-3), as the s-form). Returns **Q** per
/// lane, its spring factor f(Q) = x/c (the root satisfies |**Q**|² = b(1 − c/x) exactly, so
/// the caller needs no division 1/(1 − Q²/b) on its critical path; a lane the guard rescaled
/// gets f of the rescaled **Q**), and whether every lane met the stopping rule within
/// [`MAX_IT`] iterations. With `fixed_point_start` the guess is first improved by one step
/// of the fixed-point map (module docs).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub(crate) fn fene_x_lanes<const N: usize>(
    op: &FlowPoly,
    fx: &FlowX,
    g: &[[f64; N]; 3],
    x0: &[f64; N],
    fixed_point_start: bool,
) -> ([[f64; N]; 3], [f64; N], bool) {
    let (av, bv) = flow_ab(op, g);
    fene_x_core(fx, g, &av, &bv, x0, fixed_point_start)
}

/// [`fene_x_lanes`] with **A** and **B** given ([`flow_ab`]).
#[inline(always)]
#[allow(clippy::needless_range_loop, clippy::type_complexity)]
fn fene_x_core<const N: usize>(
    fx: &FlowX,
    g: &[[f64; N]; 3],
    av: &[[f64; N]; 3],
    bv: &[[f64; N]; 3],
    x0: &[f64; N],
    fixed_point_start: bool,
) -> ([[f64; N]; 3], [f64; N], bool) {
    let (c, b) = (fx.c, fx.b);
    // V(x) = v0 + v1 x + v2 x² + v3 x³ + v4 x⁴
    let mut v = [[0.0; N]; 5];
    for l in 0..N {
        let (a0, a1, a2) = (av[0][l], av[1][l], av[2][l]);
        let (b0, b1, b2) = (bv[0][l], bv[1][l], bv[2][l]);
        let (c0, c1, c2) = (g[0][l], g[1][l], g[2][l]);
        v[0][l] = a0 * a0 + a1 * a1 + a2 * a2;
        v[1][l] = 2.0 * (a0 * b0 + a1 * b1 + a2 * b2);
        v[2][l] = (b0 * b0 + b1 * b1 + b2 * b2) + 2.0 * (a0 * c0 + a1 * c1 + a2 * c2);
        v[3][l] = 2.0 * (b0 * c0 + b1 * c1 + b2 * c2);
        v[4][l] = c0 * c0 + c1 * c1 + c2 * c2;
    }
    // P(x) = b(x − c)E(x) − xV(x), the context's part plus this spring's
    let mut p = [[0.0; N]; 8];
    for k in 0..8 {
        for l in 0..N {
            p[k][l] = if (1..=5).contains(&k) {
                fx.pe[k] - v[k - 1][l]
            } else {
                fx.pe[k]
            };
        }
    }
    let d = &fx.d;
    let mut x = [0.0; N];
    let mut lo = [c; N];
    let mut hi = [f64::INFINITY; N];
    for l in 0..N {
        let ok = x0[l] > c && x0[l].is_finite();
        x[l] = if ok { x0[l] } else { c * (1.0 + 1e-3) };
    }
    if fixed_point_start {
        // one step of the fixed-point map x ← c/(1 − |Q(x)|²/b) = c·bE/(bE − V) first
        // (module docs), kept where it is admissible
        for l in 0..N {
            let xv = x[l];
            let dv = d_at(d, xv);
            let be = b * (dv * dv);
            let mut vv = v[4][l];
            for k in (0..4).rev() {
                vv = vv.mul_add(xv, v[k][l]);
            }
            let den = be - vv;
            let x1 = c * be / den;
            x[l] = if den > 0.0 && x1 > c && x1 < f64::INFINITY {
                x1
            } else {
                xv
            };
        }
    }
    // Every lane iterates until all have met the stopping rule (a converged lane's Newton
    // step is at round-off: it stays put), so the state updates are plain selects.
    let mut all = false;
    for _ in 0..MAX_IT {
        all = true;
        for l in 0..N {
            let xv = x[l];
            // P, P', P''/2 by Horner
            let mut pv = p[7][l];
            let mut pp = 0.0f64;
            let mut p2 = 0.0f64;
            for k in (0..7).rev() {
                p2 = p2.mul_add(xv, pp);
                pp = pp.mul_add(xv, pv);
                pv = pv.mul_add(xv, p[k][l]);
            }
            let ppp = 2.0 * p2;
            // the update of `SafeNewton::update`, as selects
            let pos = pv > 0.0;
            let nhi = if pos { xv } else { hi[l] };
            let nlo = if pos { lo[l] } else { xv };
            let step = pv / pp;
            let xn_newton = xv - step;
            let newton = (pp > 0.0) & (xn_newton >= nlo) & (xn_newton <= nhi);
            let bis = if nhi < f64::INFINITY {
                0.5 * (nlo + nhi)
            } else {
                2.0 * nlo
            };
            let xn = if newton { xn_newton } else { bis };
            // [`PREDICTED_TOL`]: Newton's error after the step, |P''| s²/(2P'), within
            // ε x_new (the iteration that would only confirm it is skipped)
            let predicted = newton & (ppp.abs() * step * step <= PREDICTED_TOL * xn * pp);
            // non-short-circuit `&`/`|`: keeps the lanes one vector expression
            let conv = (newton & (step.abs() <= S_RULE.step_tol * xn))
                | predicted
                | ((nhi < f64::INFINITY) & ((nhi - nlo) <= S_RULE.bracket_tol * nhi));
            x[l] = xn;
            lo[l] = nlo;
            hi[l] = nhi;
            all &= conv;
        }
        if all {
            break;
        }
    }
    let mut q = [[0.0; N]; 3];
    let mut id = [0.0; N];
    for l in 0..N {
        let xv = x[l];
        id[l] = inv_d(d, xv);
    }
    for k in 0..3 {
        for l in 0..N {
            let xv = x[l];
            q[k][l] = (av[k][l] + xv * (bv[k][l] + xv * g[k][l])) * id[l];
        }
    }
    let inv_c = 1.0 / c;
    let mut f = [0.0; N];
    for l in 0..N {
        f[l] = x[l] * inv_c;
    }
    // guard |Q| < √b against round-off (FeneSolve::q): rare, so computed only when a lane
    // needs it (keeps the division and square root off the common path)
    let mut rn2 = [0.0; N];
    let mut over = false;
    for l in 0..N {
        rn2[l] = q[0][l] * q[0][l] + q[1][l] * q[1][l] + q[2][l] * q[2][l];
        over |= rn2[l] >= b;
    }
    if over {
        for l in 0..N {
            if rn2[l] >= b {
                let lim = (b * (1.0 - c / x[l])).min(b * (1.0 - 2e-15));
                let sc = (lim / rn2[l]).sqrt();
                let mut r2 = 0.0;
                for k in 0..3 {
                    q[k][l] *= sc;
                    r2 += q[k][l] * q[k][l];
                }
                f[l] = fene_factor(r2, b);
            }
        }
    }
    (q, f, all)
}

/// [`fene_x_lanes`] compiled on its own for AVX2 + FMA, for the 4-lane chain batches
/// (inlined into their kernel, LLVM left parts of it scalar; the 32-lane kernels inline it).
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
#[allow(clippy::type_complexity)]
pub(crate) unsafe fn fene_x_avx2_outlined<const N: usize>(
    op: &FlowPoly,
    fx: &FlowX,
    g: &[[f64; N]; 3],
    x0: &[f64; N],
) -> ([[f64; N]; 3], [f64; N], bool) {
    fene_x_lanes(op, fx, g, x0, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polymer::fene::fene_flow_solve;
    use crate::polymer::integrator::mat3::ZERO3;
    use crate::polymer::integrator::{ChainIntegrator, Scheme};
    use crate::polymer::spring::Spring;

    /// No flow, simple shear (κ_xy = 20) and uniaxial extension (ε̇ = 2), in λ_H units.
    fn flows() -> [crate::polymer::integrator::mat3::Mat3; 3] {
        let mut shear = ZERO3;
        shear[0][1] = 20.0;
        let mut ext = ZERO3;
        ext[0][0] = 2.0;
        ext[1][1] = -1.0;
        ext[2][2] = -1.0;
        [ZERO3, shear, ext]
    }

    /// The dumbbell solve (the map, Newton where the map does not stop) converges and agrees
    /// with the scalar s-form `fene_flow_solve` to 1e-13 relative (of max(1, |Q|)) over
    /// b = 2…1000, |Γ| = 1e-3…30, shear / extension / no flow, Δt = 1e-3…0.1, from guesses
    /// off by 0…30 %, whichever finished it; and the map alone finishes every case at
    /// b ≥ 50, |Γ| ≤ 3, Δt ≤ 0.01 from guesses within 1 %, the dumbbell path's regime.
    #[test]
    fn fixed_point_map_matches_the_s_form() {
        let (mut stopped, mut required) = (0, 0);
        for k in flows() {
            for dt in [1e-3, 0.01, 0.1] {
                for b in [2.0, 10.0, 50.0, 1000.0] {
                    let integ = ChainIntegrator::new(Spring::Fene { b }, 2, Scheme::Trapezoidal);
                    let ctx = integ.context(&k, &k, dt, 0, 0).expect("context");
                    let c = 0.25 * dt;
                    let fx = ctx.flow_x;
                    for gn in [1e-3, 0.3, 1.0, 3.0, 30.0] {
                        for off in [0.0, 0.01, 0.3] {
                            let mut g = [[0.0; 8]; 3];
                            for l in 0..8 {
                                let t = 0.7 * l as f64 + 0.3;
                                g[0][l] = gn * t.cos();
                                g[1][l] = gn * t.sin() * 0.6;
                                g[2][l] = gn * t.sin() * 0.8;
                            }
                            // the guess: the reference root's x, off by `off` (alternating sign)
                            let mut x0 = [0.0; 8];
                            let mut r = [[0.0; 3]; 8];
                            for l in 0..8 {
                                r[l] = fene_flow_solve(
                                    &ctx.flow,
                                    [g[0][l], g[1][l], g[2][l]],
                                    c,
                                    b,
                                    1.0 + c,
                                );
                                let r2 = r[l][0] * r[l][0] + r[l][1] * r[l][1] + r[l][2] * r[l][2];
                                let sign = if l % 2 == 0 { 1.0 } else { -1.0 };
                                x0[l] = (c / (1.0 - r2 / b)) * (1.0 + sign * off);
                            }
                            let must = b >= 50.0 && gn <= 3.0 && dt <= 0.01 && off <= 0.01;
                            required += usize::from(must);
                            let (q, ok, by_map) = fene_fp_lanes(&ctx.flow, &fx, &g, &x0);
                            assert!(ok, "b {b} gn {gn} dt {dt} off {off} κ {k:?}: not converged");
                            assert!(
                                by_map || !must,
                                "b {b} gn {gn} dt {dt} off {off} κ {k:?}: the map did not stop"
                            );
                            stopped += usize::from(by_map);
                            for l in 0..8 {
                                let n = (r[l][0] * r[l][0] + r[l][1] * r[l][1] + r[l][2] * r[l][2])
                                    .sqrt();
                                for a in 0..3 {
                                    assert!(
                                        (q[a][l] - r[l][a]).abs() <= 1e-13 * n.max(1.0),
                                        "b {b} gn {gn} dt {dt} off {off} κ {k:?} lane {l}: {} vs {}",
                                        q[a][l],
                                        r[l][a]
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(stopped > required, "stopped {stopped}, required {required}");
    }

    /// The lock-step x-form agrees with the scalar s-form `fene_flow_solve` to 1e-13 relative
    /// (of max(1, |Q|)) over b = 2…1000, |Γ| = 1e-3…300, shear / extension / no flow,
    /// Δt = 1e-3…0.1, with and without the fixed-point start, converges in every lane, and
    /// returns f(Q) = x/c to 1e-13 f².
    #[test]
    fn x_form_matches_the_s_form() {
        for k in flows() {
            for dt in [1e-3, 0.01, 0.1] {
                for b in [2.0, 10.0, 50.0, 1000.0] {
                    let integ = ChainIntegrator::new(Spring::Fene { b }, 2, Scheme::SemiImplicit);
                    let ctx = integ.context(&k, &k, dt, 0, 0).expect("context");
                    let c = 0.5 * dt;
                    let fx = ctx.flow_x;
                    for (gn, fp) in [1e-3, 0.3, 1.0, 3.0, 30.0, 300.0]
                        .into_iter()
                        .flat_map(|gn| [(gn, false), (gn, true)])
                    {
                        let mut g = [[0.0; 4]; 3];
                        let mut x0 = [0.0; 4];
                        for l in 0..4 {
                            let t = 0.7 * l as f64 + 0.3;
                            g[0][l] = gn * t.cos();
                            g[1][l] = gn * t.sin() * 0.6;
                            g[2][l] = gn * t.sin() * 0.8;
                            x0[l] = c * (1.0 + l as f64);
                        }
                        let (q, f, ok) = fene_x_lanes(&ctx.flow, &fx, &g, &x0, fp);
                        for l in 0..4 {
                            assert!(ok, "b {b} gn {gn} dt {dt} lane {l} fixed-point start {fp}");
                            let r = fene_flow_solve(
                                &ctx.flow,
                                [g[0][l], g[1][l], g[2][l]],
                                c,
                                b,
                                1.0 + x0[l],
                            );
                            let n = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
                            let qn2 = q[0][l] * q[0][l] + q[1][l] * q[1][l] + q[2][l] * q[2][l];
                            assert!(qn2 < b);
                            // f = x/c is the spring factor of the returned Q (the condition
                            // of 1/(1 − Q²/b) grows like f, hence the tolerance ∝ f², scaled
                            // by the reference's f so it cannot grow with a worse lane result)
                            let fac = 1.0 / (1.0 - qn2 / b);
                            let fref = 1.0 / (1.0 - n * n / b);
                            assert!(
                                (f[l] - fac).abs() <= 1e-13 * fref * fref,
                                "b {b} gn {gn} dt {dt}: f {} vs {fac}",
                                f[l]
                            );
                            for a in 0..3 {
                                assert!(
                                    (q[a][l] - r[a]).abs() <= 1e-13 * n.max(1.0),
                                    "b {b} gn {gn} dt {dt} k {k:?}: {} vs {}",
                                    q[a][l],
                                    r[a]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
