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
/// solves, the same roots as with 0.9999 at 1440–4100). The full tier (10⁷ chain-steps)
/// met a chain at step 244 that neither of the first two passes solved, hence the third.
const PASSES: [(f64, usize); 3] = [(0.99, 300), (0.999, 5000), (0.9999, 20000)];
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
        for _ in 0..max_steps {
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
            let turn_ok = t_next.as_ref().is_some_and(|tn| tn.dot(&t_here) >= min_cos);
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

#[cfg(test)]
mod tests {
    use super::super::{Scheme, Scratch, StepContext, ZERO3};
    use super::*;
    use crate::polymer::Spring;

    /// Four chains (x, y, z connectors at time n; increments) on which the quick tier of
    /// `polymer_extreme_strong_flow` (FENE b = 2, M = 4, Wi = 1000, Δt = 0.1, N_f = 1000 and
    /// 10 000, seed 6004) stopped before the continuation existed: step 54 field 665,
    /// step 58 field 859, step 33 field 8, full tier step 34 field 9342.
    type Fixture = ([f64; 3], [f64; 3], [f64; 3], [f64; 9]);
    const CHAINS: [Fixture; 4] = [
        (
            [-1.3745175485958459, 1.4110065257268727, 1.4103610769522588],
            [
                -0.061951502531297616,
                0.0427811889563836,
                0.06269613663931556,
            ],
            [
                -0.06553438750489125,
                -0.012516032760128805,
                0.010197662076807001,
            ],
            [
                -0.2700411582743953,
                0.013686931219170093,
                0.03225132862633501,
                -0.3921225899757519,
                -0.191528599024778,
                0.09192018019998259,
                0.6800625791562867,
                -0.07008697589070285,
                -0.26160325539971774,
            ],
        ),
        (
            [-1.4094894577045523, -1.4106727949884712, -1.409178542230755],
            [
                -0.05819913597855905,
                -0.03626980909319738,
                -0.04806552139006139,
            ],
            [
                -0.014981417444537275,
                -0.016417143867431653,
                0.004767375325734729,
            ],
            [
                -0.09109508462122312,
                0.4376430434723975,
                0.039031649081947006,
                -0.018431328917734288,
                0.06747723492923993,
                0.04967494374390821,
                0.2862647234161545,
                -0.14544498198848763,
                -0.14636968169949213,
            ],
        ),
        (
            [1.3931581780348448, 1.401627950039519, 1.4040463809189636],
            [
                0.07172392344814185,
                0.06801851659957685,
                0.08309997752263946,
            ],
            [
                -0.11129565897734844,
                -0.037939200704946316,
                -0.03991559480217619,
            ],
            [
                0.3519225173925104,
                -0.14730060446862098,
                0.03140580718420249,
                -0.011338532531152579,
                -0.23039670529435888,
                -0.08153622379095625,
                0.02532763208968386,
                -0.15888890018421964,
                -0.16324489048674914,
            ],
        ),
        (
            [-0.5831132298527146, 1.3910397505897165, 1.3851482177492527],
            [
                -0.0041478920922982925,
                0.11744502410396986,
                0.10779912338217269,
            ],
            [
                -0.27227073870428653,
                0.1136443154072174,
                -0.13716263761463787,
            ],
            [
                0.15622634668507462,
                0.7394316653347485,
                0.07051773112350003,
                0.24761835566624962,
                -0.7621238259804171,
                -0.2540579086203057,
                -0.16299238956478998,
                -0.2209076086093607,
                0.32828254748953,
            ],
        ),
    ];

    const B: f64 = 2.0;
    const DT: f64 = 0.1;

    fn setup() -> (ChainIntegrator, StepContext, Mat3) {
        let integ = ChainIntegrator::new(Spring::Fene { b: B }, 4, Scheme::SemiImplicit);
        let mut k = ZERO3;
        k[0][1] = 1000.0;
        let ctx = integ.context(&k, &k, DT, 0, 0).expect("context");
        (integ, ctx, k)
    }

    /// **b**ᵢ of the semi-implicit corrector (θ = 1: Qⁿ + ½Δtκ·Qⁿ + ΔB), as in step_chain.
    fn base_of(k: &Mat3, c: &Fixture) -> Vec<[f64; 3]> {
        (0..3)
            .map(|i| {
                let q = [c.0[i], c.1[i], c.2[i]];
                let mut r = [0.0; 3];
                for a in 0..3 {
                    let kq: f64 = (0..3).map(|j| k[a][j] * q[j]).sum();
                    r[a] = q[a] + 0.5 * DT * kq + c.3[3 * i + a];
                }
                r
            })
            .collect()
    }

    fn scale_of(c: &Fixture) -> f64 {
        (0..3)
            .map(|i| c.0[i] * c.0[i] + c.1[i] * c.1[i] + c.2[i] * c.2[i])
            .sum::<f64>()
            .sqrt()
            .max(1.0)
    }

    /// residual / (tol + floor) of a candidate step result and its max |Q|/√b
    fn judge(
        integ: &ChainIntegrator,
        ctx: &StepContext,
        c: &Fixture,
        q: &[[f64; 3]],
    ) -> (f64, f64) {
        let (x, y, z): (Vec<f64>, Vec<f64>, Vec<f64>) = (
            q.iter().map(|v| v[0]).collect(),
            q.iter().map(|v| v[1]).collect(),
            q.iter().map(|v| v[2]).collect(),
        );
        let q0 = [&c.0[..], &c.1[..], &c.2[..]];
        let q1 = [&x[..], &y[..], &z[..]];
        let r = integ.fixed_point_residual(ctx, q0, q1, &c.3);
        let fl = integ.fixed_point_residual_floor(ctx, q0, q1);
        let ratio = q.iter().map(|v| dot(*v, *v).sqrt()).fold(0.0, f64::max) / B.sqrt();
        (r / (integ.tol + fl), ratio)
    }

    /// On the first fixture chain Newton from Qⁿ stalls (a minimum of ‖R‖ that is not a
    /// root: spring 1 must flip), and the continuation reaches the corrector's fixed point:
    /// residual ≤ tol + floor, every |Q| < √b (measured 2026-12-15: 262 linear solves).
    #[test]
    fn continuation_solves_a_chain_where_newton_stalls() {
        let (integ, ctx, k) = setup();
        let c = &CHAINS[0];
        let base = base_of(&k, c);
        let q0: Vec<[f64; 3]> = (0..3).map(|i| [c.0[i], c.1[i], c.2[i]]).collect();
        let mut w = NewtonWork::default();
        let mut q = q0.clone();
        let newton = integ.chain_newton(DT, &k, B, &base, &mut q, scale_of(c), &mut w);
        assert!(newton.is_none(), "Newton from Q^n was expected to stall");
        let mut q = q0.clone();
        integ
            .chain_continuation(DT, &k, B, &base, &mut q, scale_of(c), &mut w)
            .expect("continuation reaches t = 1");
        let (r, ratio) = judge(&integ, &ctx, c, &q);
        assert!(r <= 1.0, "residual / (tol + floor) = {r}");
        assert!(ratio < 1.0, "max |Q|/sqrt(b) = {ratio}");
        // spring 1 flipped (Q_x from +1.41 to about -1.39)
        assert!(q[1][0] < -1.0, "spring 1: {:?}", q[1]);
    }

    /// The whole corrector (`step_chain`: sweep, Newton, continuation) solves all four
    /// fixture chains to residual ≤ tol + floor with every |Q| < √b (measured 2026-12-15:
    /// max |Q|/√b 0.982–0.994, floor/tol ≤ 1.6e-3, so the bound is essentially tol).
    #[test]
    fn corrector_solves_the_stiff_fixture_chains() {
        let (integ, ctx, _) = setup();
        for (n, c) in CHAINS.iter().enumerate() {
            let (mut x, mut y, mut z) = (c.0, c.1, c.2);
            let mut s = Scratch::default();
            s.ensure(3);
            integ
                .step_chain(&ctx, &mut x, &mut y, &mut z, &c.3, &mut s)
                .ok()
                .unwrap_or_else(|| panic!("chain {n}: corrector failed"));
            let q: Vec<[f64; 3]> = (0..3).map(|i| [x[i], y[i], z[i]]).collect();
            let (r, ratio) = judge(&integ, &ctx, c, &q);
            assert!(r <= 1.0, "chain {n}: residual / (tol + floor) = {r}");
            assert!(ratio < 1.0, "chain {n}: max |Q|/sqrt(b) = {ratio}");
        }
    }

    /// The residual check can fail: a root of the chain with one force perturbed by one part
    /// in 10⁶ is rejected (residual / (tol + floor) ≫ 1), as is a spring clamped below √b.
    #[test]
    fn residual_check_rejects_a_perturbed_root() {
        let (integ, ctx, _) = setup();
        let c = &CHAINS[1];
        let (mut x, mut y, mut z) = (c.0, c.1, c.2);
        let mut s = Scratch::default();
        s.ensure(3);
        integ
            .step_chain(&ctx, &mut x, &mut y, &mut z, &c.3, &mut s)
            .ok()
            .expect("corrector");
        let mut q: Vec<[f64; 3]> = (0..3).map(|i| [x[i], y[i], z[i]]).collect();
        assert!(judge(&integ, &ctx, c, &q).0 <= 1.0);
        q[1][1] *= 1.0 + 1e-6;
        let (r, _) = judge(&integ, &ctx, c, &q);
        assert!(r > 100.0, "perturbed: residual / (tol + floor) = {r}");
        let mut q2 = q.clone();
        q2[0] = [0.99 * B.sqrt(), 0.0, 0.0];
        assert!(judge(&integ, &ctx, c, &q2).0 > 1e6);
    }
}
