//! Batching and the work partition: FENE dumbbells `LANES` at a time, and the split of
//! `points × fields` chains into thread-count-independent work items.

use super::mat3::{dot, mv};
use super::{ChainIntegrator, Scratch, StepContext, SweepStats};
use crate::polymer::error::PolymerError;
use crate::polymer::spring::fene_factor;

/// Dumbbells per batch in the FENE fast path: independent Newton iterations interleaved so
/// that their division/dependency latencies overlap.
pub(crate) const LANES: usize = super::lanes::W;

/// Dumbbells per lock-step group in [`ChainIntegrator::fene_dumbbells_direct`]: four
/// AVX-512 registers (eight AVX2 ones) of independent lanes, so that the spring solve's
/// dependency chain (Horner, division) overlaps across registers. Measured 2026-12-21 at
/// the bench setting (AVX-512, groups of 8 for the tail): 32 lanes 1.04× the step of 16
/// with the bench's 100 fields per point, whose tail group of 16 wasted 12 %.
pub(crate) const DLANES: usize = 32;

/// Lanes per group for the remainder of a point's fields after the groups of [`DLANES`]
/// (padded with zero connectors), so that a short tail costs at most 7 idle lanes.
pub(crate) const DLANES_TAIL: usize = 8;

impl ChainIntegrator {
    /// Whether [`Self::dumbbells_direct`] handles this step: dumbbells (one spring) with
    /// explicit Euler (any spring law), or Hookean dumbbells with the implicit flow term.
    pub(crate) fn dumbbells_direct_apply(&self) -> bool {
        self.chain.springs() == 1
            && (self.scheme == super::Scheme::Euler
                || (matches!(self.spring, crate::polymer::spring::Spring::Hookean)
                    && self.implicit_flow))
    }

    /// Dumbbells in one straight loop over the connectors (no gather into lanes: a dumbbell's
    /// update is a handful of flops, so the lane path's transposition cost more than the
    /// update). The arithmetic is the lane path's, element by element:
    /// - Euler: **Q** ← **Q** + Δt κⁿ·**Q** − 2a f(Q²)**Q** + Δ**B** (a = Δt/4, METHOD §3.1);
    /// - Hookean, semi-implicit / trapezoidal: **Q** ← P(**Γ**), **Γ** = (1 − 2(1 − θ)a)**Q** +
    ///   ½Δt κⁿ·**Q** + Δ**B**, P = ((1 + 2aθ)I − ½Δtκⁿ⁺¹)⁻¹ (the exact one-spring solve; the
    ///   arithmetic of the one-chain path `step_chain`, so results are bitwise identical).
    ///
    /// Processes chains in order and stops before the first one whose result is not finite
    /// (or, FENE Euler, over-extended), returning its index unwritten: the scalar path then
    /// redoes it and names the error. Returns `chains` if all were advanced.
    /// Compiled for AVX2 when the CPU has it (no FMA contraction: the same bits either way).
    pub(crate) fn dumbbells_direct(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                return unsafe { self.dumbbells_direct_avx2(ctx, qx, qy, qz, db) };
            }
        }
        self.dumbbells_direct_body(ctx, qx, qy, qz, db)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn dumbbells_direct_avx2(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        self.dumbbells_direct_body(ctx, qx, qy, qz, db)
    }

    #[inline(always)]
    fn dumbbells_direct_body(
        &self,
        ctx: &StepContext,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let k = &ctx.kn;
        let sp = self.spring;
        let theta = self.scheme.theta();
        let ex = 1.0 - 2.0 * (1.0 - theta) * a;
        let inv = 1.0 / (1.0 + 2.0 * a * theta);
        let hdt = 0.5 * dt;
        let p = &ctx.hook_inv;
        use crate::polymer::spring::Spring;
        // one loop per case, so that each compiles without branches inside
        match (self.scheme == super::Scheme::Euler, sp) {
            (true, Spring::Hookean) => direct_loop(qx, qy, qz, db, |q, d| {
                let kq = mv(k, q);
                let mut v = [0.0; 3];
                for c in 0..3 {
                    v[c] = q[c] + dt * kq[c] - a * (2.0 * q[c]) + d[c];
                }
                (v, false)
            }),
            (true, Spring::Fene { b }) => direct_loop(qx, qy, qz, db, |q, d| {
                let f = sp.factor(dot(q, q));
                let kq = mv(k, q);
                let mut v = [0.0; 3];
                for c in 0..3 {
                    v[c] = q[c] + dt * kq[c] - a * (2.0 * (f * q[c])) + d[c];
                }
                (v, dot(v, v) >= b)
            }),
            _ if ctx.k_zero => direct_loop(qx, qy, qz, db, |q, d| {
                let mut v = [0.0; 3];
                for c in 0..3 {
                    v[c] = (ex * q[c] + d[c]) * inv;
                }
                (v, false)
            }),
            _ => direct_loop(qx, qy, qz, db, |q, d| {
                let kq = mv(k, q);
                let mut g = [0.0; 3];
                for c in 0..3 {
                    g[c] = ex * q[c] + hdt * kq[c] + d[c];
                }
                (mv(p, g), false)
            }),
        }
    }

    /// FENE dumbbells with the implicit flow term (semi-implicit / trapezoidal) in one loop
    /// over groups of [`DLANES`] connectors, the spring solve in lock step over the group:
    /// **Γ** = (1 − 2(1 − θ)a f(Qⁿ))**Q**ⁿ + ½Δt κⁿ·**Q**ⁿ + Δ**B**, then (sI − K)**Q** = **Γ**,
    /// s = 1 + c f(Q), c = 2aθ (METHOD.md §3.1), guess x = c f(Qⁿ), by the fixed-point map
    /// with its error bound ([`super::fene_x::fene_fp_lanes`]), or where that does not stop
    /// within its cap by the x-form Newton ([`super::fene_x::fene_x_lanes`], the s-form Newton
    /// of the scalar path). The tail group is padded with zero connectors and noise (their
    /// root is x = c, found at once).
    ///
    /// Stops before the first group with a lane that did not converge or is not finite and
    /// returns its first chain (unwritten): the scalar path redoes the rest and names any
    /// error. Returns `n` if all were advanced. Compiled for AVX-512, else AVX2,
    /// when the CPU has it (explicit `mul_add` and no contraction: the same bits on every path).
    pub(crate) fn fene_dumbbells_direct(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        {
            if super::lanes::avx512() {
                // SAFETY: the CPU supports AVX-512 F/VL/DQ, AVX2 and FMA (checked just above).
                return unsafe { self.fene_dumbbells_direct_avx512(ctx, b, qx, qy, qz, db) };
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                return unsafe { self.fene_dumbbells_direct_avx2(ctx, b, qx, qy, qz, db) };
            }
        }
        self.fene_dumbbells_direct_body(ctx, b, qx, qy, qz, db)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn fene_dumbbells_direct_avx2(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        self.fene_dumbbells_direct_body(ctx, b, qx, qy, qz, db)
    }

    /// The same for AVX-512 (the same arithmetic and grouping, so the same bits; eight f64
    /// lanes per register and 32 registers).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
    unsafe fn fene_dumbbells_direct_avx512(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        self.fene_dumbbells_direct_body(ctx, b, qx, qy, qz, db)
    }

    /// Groups of [`DLANES`], then the remainder in groups of [`DLANES_TAIL`].
    #[inline(always)]
    fn fene_dumbbells_direct_body(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
    ) -> usize {
        let n = qx.len();
        let full = n / DLANES * DLANES;
        let done = self.fene_dumbbell_groups::<DLANES>(ctx, b, qx, qy, qz, db, 0, full);
        if done < full {
            return done;
        }
        self.fene_dumbbell_groups::<DLANES_TAIL>(ctx, b, qx, qy, qz, db, full, n)
    }

    /// Connectors `start..end` in groups of `N` (the last one padded); returns the first
    /// connector of the first group that failed (unwritten), or `end`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    fn fene_dumbbell_groups<const N: usize>(
        &self,
        ctx: &StepContext,
        b: f64,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        db: &[f64],
        start: usize,
        end: usize,
    ) -> usize {
        let dt = ctx.dt;
        let a = 0.25 * dt;
        let theta = self.scheme.theta();
        let c = 2.0 * a * theta;
        let cex = 2.0 * (1.0 - theta) * a;
        let hdt = 0.5 * dt;
        let inv_b = 1.0 / b;
        debug_assert!(
            ctx.flow_x.b == b && ctx.flow_x.c == c,
            "context of another integrator"
        );
        let k = &ctx.kn;
        let mut i0 = start;
        while i0 < end {
            let m = N.min(end - i0);
            let mut q = [[0.0; N]; 3];
            let mut d = [[0.0; N]; 3];
            if m == N {
                q[0].copy_from_slice(&qx[i0..i0 + N]);
                q[1].copy_from_slice(&qy[i0..i0 + N]);
                q[2].copy_from_slice(&qz[i0..i0 + N]);
                let dg = &db[3 * i0..3 * (i0 + N)];
                for l in 0..N {
                    for cc in 0..3 {
                        d[cc][l] = dg[3 * l + cc];
                    }
                }
            } else {
                for l in 0..m {
                    q[0][l] = qx[i0 + l];
                    q[1][l] = qy[i0 + l];
                    q[2][l] = qz[i0 + l];
                    for cc in 0..3 {
                        d[cc][l] = db[3 * (i0 + l) + cc];
                    }
                }
            }
            let mut g = [[0.0; N]; 3];
            let mut x0 = [0.0; N];
            for l in 0..N {
                let (q0, q1, q2) = (q[0][l], q[1][l], q[2][l]);
                let f = 1.0 / (1.0 - (q0 * q0 + q1 * q1 + q2 * q2) * inv_b);
                let ex = 1.0 - cex * f;
                for cc in 0..3 {
                    let kq = k[cc][0] * q0 + k[cc][1] * q1 + k[cc][2] * q2;
                    g[cc][l] = ex * q[cc][l] + hdt * kq + d[cc][l];
                }
                x0[l] = c * f;
            }
            // the fixed-point map with its error bound; Newton where that does not stop
            let (qn, ok, _) = super::fene_x::fene_fp_lanes(&ctx.flow, &ctx.flow_x, &g, &x0);
            if !ok {
                return i0;
            }
            if m == N {
                // fixed-size copies: plain vector stores (a length-m copy is a memcpy call)
                qx[i0..i0 + N].copy_from_slice(&qn[0]);
                qy[i0..i0 + N].copy_from_slice(&qn[1]);
                qz[i0..i0 + N].copy_from_slice(&qn[2]);
            } else {
                qx[i0..i0 + m].copy_from_slice(&qn[0][..m]);
                qy[i0..i0 + m].copy_from_slice(&qn[1][..m]);
                qz[i0..i0 + m].copy_from_slice(&qn[2][..m]);
            }
            i0 += m;
        }
        end
    }

    /// FENE dumbbells (M = 2) with the implicit flow term, `LANES` at a time (the same
    /// arithmetic as the one-chain path, so results are identical). Returns the lane of a
    /// non-finite result, if any.
    #[inline]
    pub(crate) fn fene_dumbbells(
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
        let mut g = [[0.0; LANES]; 3];
        let mut s_guess = [0.0; LANES];
        for l in 0..LANES {
            let q = [qx[l], qy[l], qz[l]];
            let f = fene_factor(dot(q, q), b);
            let kq = mv(&ctx.kn, q);
            let ex = 1.0 - 2.0 * (1.0 - theta) * a * f;
            for k in 0..3 {
                g[k][l] = ex * q[k] + 0.5 * dt * kq[k] + db[3 * l + k];
            }
            s_guess[l] = 1.0 + c * f;
        }
        let qn = super::lanes::fene_flow_lanes(&ctx.flow, &g, c, b, &s_guess, &[false; LANES]);
        let mut bad = None;
        for l in 0..LANES {
            let q = [qn[0][l], qn[1][l], qn[2][l]];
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

/// The dumbbell loop of [`ChainIntegrator::dumbbells_direct`] for one update rule
/// `step(Q, ΔB) → (Q_new, over-extended)`, in blocks of 64 connectors: each block's results
/// go to a local buffer with one "bad" flag (no early exit inside the loop, so it compiles
/// to vector code) and are written only if all are good; otherwise the good ones before the
/// first bad one (not finite, beyond 1e200, or over-extended) are written and its index
/// returned. Returns `qx.len()` if all were advanced.
#[inline(always)]
fn direct_loop(
    qx: &mut [f64],
    qy: &mut [f64],
    qz: &mut [f64],
    db: &[f64],
    step: impl Fn([f64; 3], [f64; 3]) -> ([f64; 3], bool),
) -> usize {
    const BLOCK: usize = 64;
    let n = qx.len();
    let mut r = [[0.0f64; BLOCK]; 3];
    let mut bad = [false; BLOCK];
    let mut i0 = 0;
    while i0 < n {
        let m = BLOCK.min(n - i0);
        let mut any = false;
        for l in 0..m {
            let i = i0 + l;
            let (v, over) = step(
                [qx[i], qy[i], qz[i]],
                [db[3 * i], db[3 * i + 1], db[3 * i + 2]],
            );
            let r2 = dot(v, v);
            let b_l = !r2.is_finite() | (r2 > 1e200) | over;
            bad[l] = b_l;
            any |= b_l;
            for c in 0..3 {
                r[c][l] = v[c];
            }
        }
        let good = if any {
            bad[..m].iter().position(|&x| x).unwrap_or(m)
        } else {
            m
        };
        qx[i0..i0 + good].copy_from_slice(&r[0][..good]);
        qy[i0..i0 + good].copy_from_slice(&r[1][..good]);
        qz[i0..i0 + good].copy_from_slice(&r[2][..good]);
        if good < m {
            return i0 + good;
        }
        i0 += m;
    }
    n
}

/// Stress means (τ_xx, τ_yy, τ_xy) in n k T, one per point
/// ([`ChainIntegrator::advance_with_means`]).
pub type PointMeans = Vec<[f64; 3]>;

/// The step contexts of [`ChainIntegrator::advance_impl`]: given (one per point, or one for
/// every point), or made per point inside the parallel loop.
#[derive(Clone, Copy)]
enum Contexts<'a> {
    Given(&'a [StepContext]),
    Make(&'a (dyn Fn(usize) -> Result<StepContext, PolymerError> + Sync)),
}

/// One work item's outcome in [`ChainIntegrator::advance_with_means`]: its sweeps, and its
/// point's stress means when the item is a whole point.
type ItemOutcome = (Result<SweepStats, PolymerError>, Option<[f64; 3]>);

/// Split `points × fields` chains into work items that never cross a point boundary:
/// whole points when there are many, chunks of at most `max_fields` fields otherwise.
pub(crate) fn work_ranges(
    points: usize,
    fields: usize,
    max_fields: usize,
) -> Vec<(usize, usize, usize)> {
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
        fields: &mut crate::polymer::ConfigFields,
        ctx: &[StepContext],
        noise: &crate::polymer::NoiseTable,
        step: u64,
    ) -> Result<SweepStats, PolymerError> {
        self.advance_impl(fields, Contexts::Given(ctx), noise, step, false)
            .map(|(st, _)| st)
    }

    /// [`Self::advance`], and the new fields' stress means (τ_xx, τ_yy, τ_xy) in n k T per
    /// point ([`crate::polymer::observables::stress_means_xx_yy_xy`], bitwise the same), each
    /// computed by the thread that advanced the point right after it, while its connectors
    /// are still in cache: a separate pass reads all the fields from memory once more (a
    /// third of a Hookean dumbbell step's memory traffic). `None` when the work items are
    /// not whole points (fewer than 4 points): the caller then computes them itself.
    pub fn advance_with_means(
        &self,
        fields: &mut crate::polymer::ConfigFields,
        ctx: &[StepContext],
        noise: &crate::polymer::NoiseTable,
        step: u64,
    ) -> Result<(SweepStats, Option<PointMeans>), PolymerError> {
        self.advance_impl(fields, Contexts::Given(ctx), noise, step, true)
    }

    /// [`Self::advance_with_means`] with each point's context made by `make(p)` on the
    /// thread that advances the point, inside the same parallel loop (a separate parallel
    /// pass for the contexts did not scale on 2 threads: at 400 points it took 40 µs on one
    /// and 42–55 µs on two). Bitwise the same fields and means. A context error is reported
    /// like a field error, the first in (point, field) order; the other points may then have
    /// been advanced.
    pub fn advance_with_means_from(
        &self,
        fields: &mut crate::polymer::ConfigFields,
        make: &(dyn Fn(usize) -> Result<StepContext, PolymerError> + Sync),
        noise: &crate::polymer::NoiseTable,
        step: u64,
    ) -> Result<(SweepStats, Option<PointMeans>), PolymerError> {
        self.advance_impl(fields, Contexts::Make(make), noise, step, true)
    }

    fn advance_impl(
        &self,
        fields: &mut crate::polymer::ConfigFields,
        ctx: Contexts<'_>,
        noise: &crate::polymer::NoiseTable,
        step: u64,
        means: bool,
    ) -> Result<(SweepStats, Option<PointMeans>), PolymerError> {
        use rayon::prelude::*;
        let ns = fields.springs;
        let nf = fields.fields;
        let ranges = work_ranges(fields.points, nf, 256);
        // items that are field chunks (few points): each point's context once, before the
        // loop, rather than once per chunk
        let made: Vec<StepContext>;
        let ctx = match ctx {
            Contexts::Make(make) if ranges.len() != fields.points => {
                made = (0..fields.points).map(make).collect::<Result<_, _>>()?;
                Contexts::Given(&made)
            }
            c => c,
        };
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
        let results: Vec<ItemOutcome> = items
            .into_par_iter()
            .map_init(Scratch::default, |scratch, (p, k0, qx, qy, qz)| {
                let made;
                let c = match ctx {
                    Contexts::Given(c) if c.len() == 1 => &c[0],
                    Contexts::Given(c) => &c[p],
                    Contexts::Make(make) => match make(p) {
                        Ok(c) => {
                            made = c;
                            &made
                        }
                        Err(e) => return (Err(e), None),
                    },
                };
                let nz = &noise.db[k0 * 3 * ns..];
                let r = self.step_chains(c, qx, qy, qz, nz, k0, step, p, scratch);
                let whole_point = k0 == 0 && qx.len() == nf * ns;
                let m = (means && whole_point && r.is_ok()).then(|| {
                    crate::polymer::observables::stress_means_xx_yy_xy(&self.spring, ns, qx, qy, qz)
                });
                (r, m)
            })
            .collect();
        let mut total = SweepStats::default();
        let mut point_means = Vec::with_capacity(results.len());
        for (r, m) in results {
            total = total.merge(r?);
            point_means.push(m);
        }
        // one item per point, in point order, when every item is a whole point
        let point_means = (means && point_means.len() == fields.points)
            .then(|| point_means.into_iter().collect::<Option<Vec<_>>>())
            .flatten();
        Ok((total, point_means))
    }
}

#[cfg(test)]
mod tests {
    use crate::polymer::observables::stress_means_xx_yy_xy;
    use crate::polymer::{ChainIntegrator, ConfigFields, NoiseTable, Scheme, Spring, ZERO3};

    /// The means `advance_with_means` forms per point are bitwise those of a separate pass
    /// over the advanced fields, for dumbbells and chains of both spring laws, the fields
    /// themselves are those of `advance`, and with fewer than 4 points (work items that are
    /// field chunks) it returns none.
    #[test]
    fn fused_means_are_bitwise_the_separate_pass() {
        for (spring, beads) in [
            (Spring::Hookean, 2usize),
            (Spring::Fene { b: 50.0 }, 2),
            (Spring::Hookean, 5),
            (Spring::Fene { b: 20.0 }, 4),
        ] {
            for points in [3usize, 6] {
                let integ = ChainIntegrator::new(spring, beads, Scheme::SemiImplicit);
                let nf = 301;
                let mut a = ConfigFields::equilibrium(points, nf, &integ.chain, &spring, 7);
                let mut b = a.clone();
                let mut c = a.clone();
                let mut noise = NoiseTable::new(nf, &integ.chain);
                let kappa = |p: usize| {
                    let mut k = ZERO3;
                    k[0][1] = 2.0 + p as f64;
                    k
                };
                let make = |p: usize| integ.context(&kappa(p), &kappa(p), 0.01, 0, p);
                let ctx: Vec<_> = (0..points).map(|p| make(p).expect("context")).collect();
                for step in 0..5 {
                    noise.fill(3, step, 0.01, &integ.chain);
                    integ.advance(&mut a, &ctx, &noise, step).expect("advance");
                    let (_, m) = integ
                        .advance_with_means(&mut b, &ctx, &noise, step)
                        .expect("advance_with_means");
                    assert_eq!(a.qx, b.qx);
                    assert_eq!(a.qz, b.qz);
                    // the contexts made inside the parallel loop: the same bits
                    let (_, mc) = integ
                        .advance_with_means_from(&mut c, &make, &noise, step)
                        .expect("advance_with_means_from");
                    assert_eq!(b, c);
                    assert_eq!(m, mc);
                    match m {
                        None => assert!(points < 4, "{spring:?} M {beads}: no means"),
                        Some(m) => {
                            assert!(points >= 4);
                            assert_eq!(m.len(), points);
                            for (p, mp) in m.iter().enumerate() {
                                let (x, y, z) = b.point(p);
                                let r = stress_means_xx_yy_xy(&spring, b.springs, x, y, z);
                                assert_eq!(*mp, r, "{spring:?} M {beads} point {p}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// A context that fails while the contexts are made inside the parallel loop is
    /// reported with its point, the first failing point in point order.
    #[test]
    fn a_context_error_names_its_point() {
        let spring = Spring::Hookean;
        let integ = ChainIntegrator::new(spring, 2, Scheme::SemiImplicit);
        let (points, nf) = (8, 50);
        let mut f = ConfigFields::equilibrium(points, nf, &integ.chain, &spring, 7);
        let mut noise = NoiseTable::new(nf, &integ.chain);
        noise.fill(3, 0, 0.01, &integ.chain);
        // a velocity gradient whose flow term is singular at points 5 and 6
        let make = |p: usize| {
            let mut k = ZERO3;
            k[0][0] = if p == 5 || p == 6 { 1e4 } else { 1.0 };
            integ.context(&k, &k, 0.01, 0, p)
        };
        match integ.advance_with_means_from(&mut f, &make, &noise, 0) {
            Err(crate::polymer::PolymerError::SingularFlowTerm { point, .. }) => {
                assert_eq!(point, 5)
            }
            other => panic!("expected SingularFlowTerm at point 5, got {other:?}"),
        }
    }
}
