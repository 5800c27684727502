//! Implicit (backward-Euler) solvent viscosity: a matrix-free Krylov solve of the Morris
//! viscous operator inside the kick of [`crate::sph::SphSystem::step`] (issue 31 item 2;
//! Weiler, Koschier, Brand & Bender 2018, "A physically consistent implicit viscosity solver
//! for SPH fluids", Comput. Graph. Forum 37(2), who solve their SPH viscosity operator the same
//! way: matrix-free, Jacobi-preconditioned Krylov).
//!
//! **Scheme.** With [`Viscosity::Implicit`] the rates omit the Morris term, the kick gives
//! `v* = vⁿ + Δt (a_p + a_τ + f)` at the fluid particles, and then
//!
//! `(I − Δt L) vⁿ⁺¹ = v* + Δt c`,
//!
//! `(L u)_a = Σ_b K_ab (u_a − u_b)`, `K_ab = 2η_s m_b F_ab r²/(ρ_a ρ_b (r² + ε²h²))`
//!
//! (exactly the Morris term of [`crate::sph::equations`], `F = (dW/dr)/r < 0`, at the current
//! positions and densities), where a wall neighbour `B` enters with the wall rule's artificial
//! velocity, an affine function of the fluid velocities:
//! * [`WallVelocityRule::Quadratic`] (default): `u_B = Σ_b ω_Bb u_b + (1 − Σ_b ω_Bb) v_w`, the
//!   least-squares extension of [`crate::sph::walls::extrapolate_wall_velocity`] written with
//!   its weights ([`crate::sph::walls::wall_velocity_weights`]); it couples a fluid particle to
//!   the fluid particles around its wall neighbours' mirror images, so `L` is **not symmetric**;
//! * [`WallVelocityRule::Linear`] (Morris's per pair): `u_a − u_B = β_aB (u_a − v_w)`, a
//!   diagonal term per fluid particle.
//!
//! The constant parts (`v_w` terms) form `c`. Drift, density and pressure then use `vⁿ⁺¹` as in
//! the explicit step. The fluid–fluid part is self-adjoint in the mass inner product
//! `⟨x, y⟩ = Σ_a m_a x_a·y_a` (`m_a K_ab = 2η_s m_a m_b F_ab/(ρ_a ρ_b)` is symmetric) and
//! negative semi-definite, so `I − Δt L` is symmetric positive definite in it for the Morris
//! rule (diagonal wall term `−Δt K_aB β_aB > 0`), and merely positive-stable with the quadratic
//! extension.
//!
//! **Solvers and the choice.** The quadratic rule (the default, and what κ and the verified
//! channel accuracy rely on) is solved by right-preconditioned BiCGSTAB (van der Vorst 1992),
//! the Morris rule by preconditioned CG in the mass inner product; both with the Jacobi
//! preconditioner `D_a = 1 − Δt Σ_b K_ab` (the wall weights' own contribution `ω_Ba` is left
//! out of it). The alternative the issue names, CG on the symmetric part with the wall
//! extension lagged (`u_B` from `vⁿ`), was not taken: it leaves the coupling
//! `Δt Σ_B K_aB Σ_b ω_Bb u_bⁿ` explicit, and the extension weights are large: at 40 across
//! `Σ_b |ω_Bb|` = 1.6, 5.2, 7.4 and `Σ_b ω_Bb` = −1.4, −2.6, −2.9 for the three wall rows
//! (measured, `wall_weight_sizes`), so the explicit part is several times the implicit
//! diagonal `Δt Σ_B |K_aB|` it leaves, which (argued, not measured) brings back a step bound
//! of the order of the viscous limit next to the walls.
//! BiCGSTAB needs two operator applications per iteration, and at the channel settings it
//! converges in few iterations (measured numbers below), so exactness costs little.
//!
//! **Stopping rule.** `‖b − A x‖₂ ≤ tol ‖b‖₂` over both velocity components of all fluid
//! particles (`b` the right-hand side), checked on the recursively updated residual and
//! confirmed on the true residual before accepting; start value `v*`. A solve that does not
//! reach it within `max_iterations` stops the run with [`SphError::ViscousSolve`].
//!
//! **Determinism.** The operator is a gather over fluid particles (parallel when worthwhile,
//! each particle's sum sequential over its pairs in ascending neighbour index), the wall
//! extension and all dot products and updates are serial loops in index order, so the result
//! is bit-identical for any thread count.
//!
//! **Measured** (2026-12-24, `verification/sph_implicit_viscosity.rs`; quintic kernel,
//! 10 columns, default quadratic wall rule, Δt = the CFL limit unless said):
//! * *Operator.* `L vⁿ` equals the explicit Morris acceleration to `≤ 10⁻¹¹` of its largest
//!   value for both wall rules, `ε = 0` and `0.1`, on a channel and around a rotating circle
//!   (unit test `operator_is_the_explicit_morris_term`).
//! * *Iterations.* BiCGSTAB, tolerance 10⁻⁸, Re = 0.1: 7.7 per step (max 21, the impulsive
//!   start) for Couette at 40 across (Δt = 25× the viscous limit), 9.1–9.4 (max 12) for
//!   Poiseuille at 40 across (9×), 13.3 (max 18) at 80 across (18×). CG with the Morris
//!   rule: 9.9 per step (max 20), Couette 20 across (12.6×), steady error 2.8·10⁻⁵ U.
//! * *Tolerance.* Max bin difference from a 10⁻¹² solve after the start-up to t = 0.01 at 20
//!   across (Couette / Poiseuille): 5.7·10⁻³ / 9.8·10⁻³ U at 10⁻³, 8.0·10⁻⁴ / 1.0·10⁻³ at
//!   10⁻⁴, 3.5·10⁻⁶ / 1.0·10⁻⁵ at 10⁻⁶, 2.6·10⁻⁸ / 8.8·10⁻⁸ at 10⁻⁸ (5.0 / 5.2, 8.1 / 7.2
//!   iterations per step at 10⁻⁶, 10⁻⁸). The time error of backward Euler at the CFL step is
//!   2.5·10⁻³–5.5·10⁻³ U there, so 10⁻⁶ would do; the default [`DEFAULT_TOLERANCE`] = 10⁻⁸
//!   keeps the solve error below 10⁻⁷ U, far under the spatial error (~10⁻⁴ U) too, for
//!   ~60 % more iterations than 10⁻⁶, and leaves margin for long runs in which a per-step
//!   solve error could accumulate over the slowest mode's `1/(Δt λ_min)` ≈ 25 steps.
//! * *Accuracy.* Start-up at Re = 0.1, 40 across, against the exact series (max bin error at
//!   t/Re = 0.05, 0.1, 0.2, 0.5, 1, and steady): Couette 5.3·10⁻³, 2.6·10⁻³, 1.6·10⁻³,
//!   2.3·10⁻⁴, 2.8·10⁻⁵, 2.9·10⁻⁵ (explicit: 3.9·10⁻⁴, 2.8·10⁻⁴, 1.5·10⁻⁴, 3.3·10⁻⁶,
//!   2.4·10⁻⁵, 2.9·10⁻⁵); Poiseuille 1.2·10⁻³, 1.7·10⁻³, 1.6·10⁻³, 7.5·10⁻⁴, 9.9·10⁻⁵,
//!   1.4·10⁻⁴ (explicit 1.3·10⁻⁴ … 6.1·10⁻⁴, steady 1.4·10⁻⁴). The transient carries the
//!   first-order time error (measured order 1.04–1.07, Couette, 20 across); the steady state
//!   is the explicit scheme's.
//! * *Cost* (Poiseuille Re = 0.1 to t = 0.05, the faster of two runs, the machine shared
//!   with other builds at load average 4.5–5.8 on 2 cores, so ±30 %; `measure_cost`):
//!   40 across (400 fluid): explicit 6400 steps 3.18 s, implicit 716 steps 0.84 s (3.8×) on
//!   one thread; 5.73 s / 1.81 s (3.2×) on two. 80 across (800 fluid): explicit 25 600 steps
//!   22.0 s, implicit 1432 steps 3.63 s (6.1×) on one thread; 20.7 s / 3.94 s (5.2×) on two
//!   (the second thread gains nothing on the loaded machine). An implicit step costs 2.4–2.9×
//!   an explicit one (22–29 operator applications, each over a precomputed CSR of the pair
//!   coefficients), so the gain grows with the ratio of the CFL to the viscous limit, i.e.
//!   with resolution and with 1/Re; the error at t = 0.05 is 7.5·10⁻⁴ / 6.6·10⁻⁴ U against
//!   6.1·10⁻⁴ / 5.9·10⁻⁴ explicit.

use super::kernel::KernelEval;
use super::neighbors::{gather_loop, CellList, NeighborList};
use super::particles::{ParticleKind, Particles};
use super::walls::{wall_velocity_weights, WallSet, WallVelocityRule};
use super::SphError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Default relative residual of the implicit viscous solve (see the module documentation for
/// the measurement behind it).
pub const DEFAULT_TOLERANCE: f64 = 1e-8;

/// Default iteration cap of the implicit viscous solve.
pub const DEFAULT_MAX_ITERATIONS: usize = 500;

/// How the solvent (Morris) viscous term is integrated in time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Viscosity {
    /// Explicit, in the rates (symplectic Euler); bounded by the viscous step limit. The
    /// default: the verified channel results are bit-identical with it.
    #[default]
    Explicit,
    /// Backward Euler by a matrix-free Krylov solve (module documentation); the time step is
    /// then set by the CFL and body-force limits (and any explicit polymer remainder).
    Implicit {
        /// Relative residual `‖b − A x‖/‖b‖` to reach, in `(0, 1)`.
        tolerance: f64,
        /// Iteration cap (≥ 1).
        max_iterations: usize,
    },
}

impl Viscosity {
    /// [`Viscosity::Implicit`] with [`DEFAULT_TOLERANCE`] and [`DEFAULT_MAX_ITERATIONS`].
    pub fn implicit() -> Self {
        Viscosity::Implicit {
            tolerance: DEFAULT_TOLERANCE,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }

    /// True for [`Viscosity::Implicit`].
    pub fn is_implicit(&self) -> bool {
        matches!(self, Viscosity::Implicit { .. })
    }

    /// Check ranges: `0 < tolerance < 1`, `max_iterations ≥ 1`.
    pub fn validate(&self) -> Result<(), SphError> {
        if let Viscosity::Implicit {
            tolerance,
            max_iterations,
        } = *self
        {
            if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
                return Err(super::invalid(
                    "viscous_tolerance",
                    tolerance,
                    "the relative residual must lie in (0, 1)",
                ));
            }
            if max_iterations == 0 {
                return Err(super::invalid(
                    "viscous_max_iterations",
                    max_iterations,
                    "must be at least 1",
                ));
            }
        }
        Ok(())
    }
}

/// Counters of the implicit solves of a system.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Solves done (one per step).
    pub solves: u64,
    /// Krylov iterations over all solves.
    pub iterations: u64,
    /// Operator applications over all solves (BiCGSTAB: 2 per iteration).
    pub applications: u64,
    /// Iterations of the last solve.
    pub last_iterations: usize,
    /// Largest iteration count of one solve.
    pub max_iterations: usize,
    /// Relative true residual reached by the last solve.
    pub last_residual: f64,
}

type V2 = [f64; 2];

/// Scratch and counters of the implicit viscous solve (one per [`crate::sph::SphSystem`]).
#[derive(Clone, Debug, Default)]
pub struct ViscousSolver {
    /// `2η_s/ρ_a` per fluid particle.
    coef: Vec<f64>,
    /// `V_b = m_b/ρ_b` per particle.
    vol: Vec<f64>,
    /// Quadratic rule: wall weights (CSR over wall particles) and the affine part
    /// `(1 − Σω) v_w`.
    w_off: Vec<usize>,
    w_idx: Vec<u32>,
    w_val: Vec<f64>,
    w_aff: Vec<V2>,
    /// Morris rule, per fluid particle: `Σ_B K_aB β_aB` and `Σ_B K_aB β_aB v_w`.
    lin_diag: Vec<f64>,
    lin_aff: Vec<V2>,
    /// Fluid rows of `L` (CSR over the pair lists).
    k_off: Vec<usize>,
    k_idx: Vec<u32>,
    k_val: Vec<f64>,
    /// Jacobi diagonal.
    diag: Vec<f64>,
    /// Wall values of the vector being multiplied.
    wu: Vec<V2>,
    vecs: [Vec<V2>; 8],
    stats: SolveStats,
}

/// Everything the operator reads, borrowed for one solve.
struct Op<'a> {
    n_fluid: usize,
    dt: f64,
    quadratic: bool,
    /// Fluid rows of `L` as CSR over the pair lists: `K_ab` and `b` (walls only with the
    /// quadratic rule; `b ≥ n_fluid` reads the wall value).
    k_off: &'a [usize],
    k_idx: &'a [u32],
    k_val: &'a [f64],
    w_off: &'a [usize],
    w_idx: &'a [u32],
    w_val: &'a [f64],
    w_aff: &'a [V2],
    lin_diag: &'a [f64],
    lin_aff: &'a [V2],
}

impl Op<'_> {
    /// `out = u − Δt L u` (`affine`: with the constant wall part, i.e. the full affine map;
    /// otherwise its linear part). `uf` is scratch: `u` followed by the wall values.
    fn apply(&self, u: &[V2], affine: bool, uf: &mut Vec<V2>, out: &mut [V2]) {
        let nf = self.n_fluid;
        uf.clear();
        uf.extend_from_slice(u);
        if self.quadratic {
            for k in 0..self.w_off.len() - 1 {
                let (mut sx, mut sy) = if affine {
                    (self.w_aff[k][0], self.w_aff[k][1])
                } else {
                    (0.0, 0.0)
                };
                for j in self.w_off[k]..self.w_off[k + 1] {
                    let (c, w) = (self.w_idx[j] as usize, self.w_val[j]);
                    sx += w * u[c][0];
                    sy += w * u[c][1];
                }
                uf.push([sx, sy]);
            }
        }
        let uf: &[V2] = uf;
        gather_loop!(
            nf,
            out.par_iter_mut().enumerate(),
            out.iter_mut().enumerate(),
            move |(a, o): (usize, &mut V2)| {
                let ua = u[a];
                let (mut sx, mut sy) = (0.0, 0.0);
                let (lo, hi) = (self.k_off[a], self.k_off[a + 1]);
                for (&b, &k) in self.k_idx[lo..hi].iter().zip(&self.k_val[lo..hi]) {
                    let ub = uf[b as usize];
                    sx += k * (ua[0] - ub[0]);
                    sy += k * (ua[1] - ub[1]);
                }
                if !self.quadratic {
                    let d = self.lin_diag[a];
                    sx += d * ua[0];
                    sy += d * ua[1];
                    if affine {
                        sx -= self.lin_aff[a][0];
                        sy -= self.lin_aff[a][1];
                    }
                }
                *o = [ua[0] - self.dt * sx, ua[1] - self.dt * sy];
            }
        );
    }
}

fn dot(x: &[V2], y: &[V2]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| a[0] * b[0] + a[1] * b[1])
        .sum()
}

/// Mass-weighted dot product `Σ m_a x_a·y_a`.
fn mdot(m: &[f64], x: &[V2], y: &[V2]) -> f64 {
    x.iter()
        .zip(y)
        .zip(m)
        .map(|((a, b), m)| m * (a[0] * b[0] + a[1] * b[1]))
        .sum()
}

fn norm(x: &[V2]) -> f64 {
    dot(x, x).sqrt()
}

/// The acceptance test of a solve: relative residual at or below the target.
#[inline(always)]
fn converged(residual: f64, target: f64, _iterations: usize) -> bool {
    residual <= target
}

/// Inputs of one solve that the system owns.
pub(crate) struct SolveInput<'a> {
    pub nl: &'a NeighborList,
    pub walls: &'a WallSet,
    pub kernel: &'a KernelEval,
    pub mirror_cells: &'a CellList,
    pub eta_s: f64,
    /// `ε² h²` of the Morris regulariser.
    pub eps2: f64,
}

impl ViscousSolver {
    /// Counters of the solves so far.
    pub fn stats(&self) -> &SolveStats {
        &self.stats
    }

    /// The coefficients of `L` at the current state: `2η_s/ρ_a`, `V_b`, and the wall rule's
    /// data (weights and affine part, or the per-particle Morris sums).
    fn prepare(&mut self, p: &Particles, inp: &SolveInput<'_>) -> Result<(), SphError> {
        let nf = p.fluid_count();
        let n = p.len();
        let quadratic = inp.walls.viscous_rule == WallVelocityRule::Quadratic;
        self.coef.clear();
        self.coef
            .extend((0..nf).map(|a| 2.0 * inp.eta_s * (1.0 / p.rho[a])));
        self.vol.clear();
        self.vol.extend((0..n).map(|b| p.mass[b] / p.rho[b]));
        self.w_aff.clear();
        self.lin_diag.clear();
        self.lin_aff.clear();
        if quadratic {
            wall_velocity_weights(
                p,
                inp.mirror_cells,
                inp.walls,
                inp.kernel,
                &mut self.w_off,
                &mut self.w_idx,
                &mut self.w_val,
            )?;
            for (k, w) in (nf..n).enumerate() {
                let s: f64 = self.w_val[self.w_off[k]..self.w_off[k + 1]].iter().sum();
                self.w_aff.push([(1.0 - s) * p.vx[w], (1.0 - s) * p.vy[w]]);
            }
        } else {
            self.w_off.clear();
            self.w_off.push(0);
            // Per wall particle: (x of its image next to the boundary, depth below it).
            let wall: Vec<(f64, f64, u8)> = (nf..n)
                .map(|w| match p.kind[w] {
                    ParticleKind::Wall(id) => {
                        let q = inp.walls.image(id, [p.x[w], p.y[w]]);
                        (q[0], -inp.walls.shape(id).signed_distance(q), id)
                    }
                    ParticleKind::Fluid => (0.0, 0.0, 0),
                })
                .collect();
            for a in 0..nf {
                let (mut d, mut cx, mut cy) = (0.0, 0.0, 0.0);
                for pr in inp.nl.of(a) {
                    let b = pr.j as usize;
                    if b < nf {
                        continue;
                    }
                    let (wx, depth, id) = wall[b - nf];
                    let da = inp.walls.shape(id).signed_distance([wx + pr.dx, p.y[a]]);
                    let mut visc = self.coef[a] * self.vol[b] * pr.f;
                    if inp.eps2 > 0.0 {
                        let r2 = pr.dx * pr.dx + pr.dy * pr.dy;
                        visc *= r2 / (r2 + inp.eps2);
                    }
                    let kb = visc * inp.walls.beta_from_distances(da, depth);
                    d += kb;
                    cx += kb * p.vx[b];
                    cy += kb * p.vy[b];
                }
                self.lin_diag.push(d);
                self.lin_aff.push([cx, cy]);
            }
        }
        // K_ab = 2η_s m_b F r²/(ρ_a ρ_b (r² + ε²h²)), in the explicit code's operation order.
        self.k_off.clear();
        self.k_idx.clear();
        self.k_val.clear();
        self.k_off.push(0);
        for a in 0..nf {
            let ca = self.coef[a];
            for pr in inp.nl.of(a) {
                let b = pr.j as usize;
                if b >= nf && !quadratic {
                    continue;
                }
                let mut visc = ca * self.vol[b] * pr.f;
                if inp.eps2 > 0.0 {
                    let r2 = pr.dx * pr.dx + pr.dy * pr.dy;
                    visc *= r2 / (r2 + inp.eps2);
                }
                self.k_idx.push(pr.j);
                self.k_val.push(visc);
            }
            self.k_off.push(self.k_idx.len());
        }
        Ok(())
    }

    /// The operator on the prepared coefficients.
    fn op<'a>(&'a self, inp: &SolveInput<'a>, n_fluid: usize, dt: f64) -> Op<'a> {
        Op {
            n_fluid,
            dt,
            quadratic: inp.walls.viscous_rule == WallVelocityRule::Quadratic,
            k_off: &self.k_off,
            k_idx: &self.k_idx,
            k_val: &self.k_val,
            w_off: &self.w_off,
            w_idx: &self.w_idx,
            w_val: &self.w_val,
            w_aff: &self.w_aff,
            lin_diag: &self.lin_diag,
            lin_aff: &self.lin_aff,
        }
    }

    /// Solve `(I − Δt L) v = v* + Δt c` at the fluid particles, `v*` read from and `v` written
    /// to the particles' velocities (module documentation). `mirror_cells` must be built on
    /// the current positions; `step` is the number of the step being taken (for the error).
    pub(crate) fn solve(
        &mut self,
        p: &mut Particles,
        inp: &SolveInput<'_>,
        dt: f64,
        tolerance: f64,
        max_iterations: usize,
        step: u64,
    ) -> Result<(), SphError> {
        let nf = p.fluid_count();
        let quadratic = inp.walls.viscous_rule == WallVelocityRule::Quadratic;
        self.prepare(p, inp)?;
        let mut wu = std::mem::take(&mut self.wu);
        let mut vecs = std::mem::take(&mut self.vecs);
        let mut diag = std::mem::take(&mut self.diag);
        let op = self.op(inp, nf, dt);
        // Jacobi diagonal 1 − Δt Σ_b K_ab (the wall weights' self-coupling left out).
        diag.clear();
        for a in 0..nf {
            let mut s: f64 = op.k_val[op.k_off[a]..op.k_off[a + 1]].iter().sum();
            if !quadratic {
                s += op.lin_diag[a];
            }
            diag.push(1.0 - dt * s);
        }
        for v in vecs.iter_mut() {
            v.clear();
            v.resize(nf, [0.0; 2]);
        }
        let [x, bvec, r, r0, pv, vv, s, t] = &mut vecs;
        for a in 0..nf {
            x[a] = [p.vx[a], p.vy[a]];
        }
        // b = v* − A(0) (A(0) = −Δt × the constant wall part).
        let zero = vec![[0.0; 2]; nf];
        op.apply(&zero, true, &mut wu, t);
        for a in 0..nf {
            bvec[a] = [x[a][0] - t[a][0], x[a][1] - t[a][1]];
        }
        let bnorm = norm(bvec);
        let target = tolerance * bnorm;
        let mut iterations = 0usize;
        let mut applications = 1u64;
        let mut residual;
        loop {
            // r = b − A x (true residual).
            op.apply(x, false, &mut wu, t);
            applications += 1;
            for a in 0..nf {
                r[a] = [bvec[a][0] - t[a][0], bvec[a][1] - t[a][1]];
            }
            residual = norm(r);
            if bnorm == 0.0 || converged(residual, target, iterations) {
                break;
            }
            if iterations >= max_iterations {
                self.wu = wu;
                self.diag = diag;
                self.vecs = vecs;
                return Err(SphError::ViscousSolve {
                    step,
                    iterations,
                    residual: residual / bnorm,
                    tolerance,
                });
            }
            let (it, ap) = if quadratic {
                bicgstab(
                    &op,
                    &diag,
                    x,
                    r,
                    r0,
                    pv,
                    vv,
                    s,
                    t,
                    &mut wu,
                    target,
                    max_iterations - iterations,
                )
            } else {
                cg(
                    &op,
                    &p.mass[..nf],
                    &diag,
                    x,
                    r,
                    pv,
                    vv,
                    s,
                    &mut wu,
                    target,
                    max_iterations - iterations,
                )
            };
            iterations += it;
            applications += ap;
        }
        for a in 0..nf {
            p.vx[a] = x[a][0];
            p.vy[a] = x[a][1];
        }
        self.wu = wu;
        self.diag = diag;
        self.vecs = vecs;
        let st = &mut self.stats;
        st.solves += 1;
        st.iterations += iterations as u64;
        st.applications += applications;
        st.last_iterations = iterations;
        st.max_iterations = st.max_iterations.max(iterations);
        st.last_residual = if bnorm > 0.0 { residual / bnorm } else { 0.0 };
        Ok(())
    }
}

/// Right-preconditioned BiCGSTAB (van der Vorst 1992) from `x` with residual `r` until the
/// recursive residual is at most `target` or `max_it` iterations; returns (iterations,
/// operator applications). Restarts its shadow residual on breakdown.
#[allow(clippy::too_many_arguments)]
fn bicgstab(
    op: &Op<'_>,
    diag: &[f64],
    x: &mut [V2],
    r: &mut [V2],
    r0: &mut [V2],
    p: &mut [V2],
    v: &mut [V2],
    s: &mut [V2],
    t: &mut [V2],
    wu: &mut Vec<V2>,
    target: f64,
    max_it: usize,
) -> (usize, u64) {
    let n = x.len();
    r0.copy_from_slice(r);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    p.iter_mut().for_each(|e| *e = [0.0; 2]);
    v.iter_mut().for_each(|e| *e = [0.0; 2]);
    let mut y = vec![[0.0; 2]; n];
    let mut apps = 0;
    for it in 1..=max_it {
        let rho_new = dot(r0, r);
        if rho_new == 0.0 || !rho_new.is_finite() {
            return (it - 1, apps);
        }
        let beta = (rho_new / rho) * (alpha / omega);
        rho = rho_new;
        for a in 0..n {
            for c in 0..2 {
                p[a][c] = r[a][c] + beta * (p[a][c] - omega * v[a][c]);
            }
        }
        for a in 0..n {
            y[a] = [p[a][0] / diag[a], p[a][1] / diag[a]];
        }
        op.apply(&y, false, wu, v);
        apps += 1;
        let rv = dot(r0, v);
        if rv == 0.0 || !rv.is_finite() {
            return (it, apps);
        }
        alpha = rho / rv;
        for a in 0..n {
            for c in 0..2 {
                x[a][c] += alpha * y[a][c];
                s[a][c] = r[a][c] - alpha * v[a][c];
            }
        }
        if converged(norm(s), target, it) {
            r.copy_from_slice(s);
            return (it, apps);
        }
        for a in 0..n {
            y[a] = [s[a][0] / diag[a], s[a][1] / diag[a]];
        }
        op.apply(&y, false, wu, t);
        apps += 1;
        let tt = dot(t, t);
        omega = if tt > 0.0 { dot(t, s) / tt } else { 0.0 };
        for a in 0..n {
            for c in 0..2 {
                x[a][c] += omega * y[a][c];
                r[a][c] = s[a][c] - omega * t[a][c];
            }
        }
        if converged(norm(r), target, it) || omega == 0.0 {
            return (it, apps);
        }
    }
    (max_it, apps)
}

/// Jacobi-preconditioned CG in the mass inner product (the Morris rule's operator is
/// self-adjoint and positive definite in it) from `x` with residual `r`; stops on the
/// Euclidean residual `‖r‖ ≤ target`. Returns (iterations, operator applications).
#[allow(clippy::too_many_arguments)]
fn cg(
    op: &Op<'_>,
    m: &[f64],
    diag: &[f64],
    x: &mut [V2],
    r: &mut [V2],
    p: &mut [V2],
    q: &mut [V2],
    z: &mut [V2],
    wu: &mut Vec<V2>,
    target: f64,
    max_it: usize,
) -> (usize, u64) {
    let n = x.len();
    for a in 0..n {
        z[a] = [r[a][0] / diag[a], r[a][1] / diag[a]];
    }
    p.copy_from_slice(z);
    let mut rz = mdot(m, r, z);
    for it in 1..=max_it {
        op.apply(p, false, wu, q);
        let pq = mdot(m, p, q);
        if pq <= 0.0 || !pq.is_finite() {
            return (it, it as u64);
        }
        let alpha = rz / pq;
        for a in 0..n {
            for c in 0..2 {
                x[a][c] += alpha * p[a][c];
                r[a][c] -= alpha * q[a][c];
            }
        }
        if converged(norm(r), target, it) {
            return (it, it as u64);
        }
        for a in 0..n {
            z[a] = [r[a][0] / diag[a], r[a][1] / diag[a]];
        }
        let rz_new = mdot(m, r, z);
        let beta = rz_new / rz;
        rz = rz_new;
        for a in 0..n {
            for c in 0..2 {
                p[a][c] = z[a][c] + beta * p[a][c];
            }
        }
    }
    (max_it, max_it as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::equations::{compute_rates, FluidParams, Rates};
    use crate::sph::integrator::SphSystem;
    use crate::sph::walls::test_support::circle_system;
    use crate::sph::{ChannelConfig, ChannelSim};

    /// `L v` at the current state of `sys`, through the implicit operator (`Δt = 1`:
    /// `L v = v − A(v)`, affine wall part included).
    fn implicit_laplacian(sys: &SphSystem) -> Vec<V2> {
        let p = sys.particles();
        let nf = p.fluid_count();
        let mut cells = CellList::new(sys.lx(), sys.kernel().radius).unwrap();
        cells.build(p.x(), p.y()).unwrap();
        let e = sys.params().viscous_epsilon * sys.params().h;
        let inp = SolveInput {
            nl: sys.neighbors(),
            walls: sys.walls(),
            kernel: sys.kernel(),
            mirror_cells: &cells,
            eta_s: sys.params().eta_s,
            eps2: e * e,
        };
        let mut solver = ViscousSolver::default();
        solver.prepare(p, &inp).unwrap();
        let u: Vec<V2> = (0..nf).map(|a| [p.vx()[a], p.vy()[a]]).collect();
        let mut out = vec![[0.0; 2]; nf];
        let mut wu = Vec::new();
        solver.op(&inp, nf, 1.0).apply(&u, true, &mut wu, &mut out);
        (0..nf)
            .map(|a| [u[a][0] - out[a][0], u[a][1] - out[a][1]])
            .collect()
    }

    /// The explicit Morris acceleration: the rates with it minus the rates without it.
    fn explicit_laplacian(sys: &SphSystem) -> Vec<V2> {
        let p = sys.particles();
        let mut params = *sys.params();
        let rates = |params: &FluidParams, ext: Option<&[[f64; 2]]>| {
            let mut r = Rates::new();
            compute_rates(p, sys.neighbors(), sys.walls(), params, ext, &mut r);
            r
        };
        let mut ext = Vec::new();
        let extv = if sys.walls().viscous_rule == WallVelocityRule::Quadratic {
            let mut cells = CellList::new(sys.lx(), sys.kernel().radius).unwrap();
            cells.build(p.x(), p.y()).unwrap();
            crate::sph::walls::extrapolate_wall_velocity(
                p,
                &cells,
                sys.walls(),
                sys.kernel(),
                &mut ext,
            )
            .unwrap();
            Some(&ext[..])
        } else {
            None
        };
        params.viscosity = Viscosity::Explicit;
        let with = rates(&params, extv);
        params.viscosity = Viscosity::implicit();
        let without = rates(&params, extv);
        (0..p.fluid_count())
            .map(|a| {
                [
                    with.rows[a].ax - without.rows[a].ax,
                    with.rows[a].ay - without.rows[a].ay,
                ]
            })
            .collect()
    }

    fn assert_same_operator(sys: &SphSystem, label: &str) {
        let (imp, exp) = (implicit_laplacian(sys), explicit_laplacian(sys));
        let scale = exp
            .iter()
            .map(|v| v[0].abs().max(v[1].abs()))
            .fold(0.0, f64::max);
        assert!(scale > 1.0, "{label}: a non-trivial test field ({scale})");
        for (a, (i, e)) in imp.iter().zip(&exp).enumerate() {
            for c in 0..2 {
                assert!(
                    (i[c] - e[c]).abs() <= 1e-11 * scale,
                    "{label}: particle {a} component {c}: implicit {} vs explicit {}",
                    i[c],
                    e[c]
                );
            }
        }
    }

    /// The implicit operator is the explicit Morris term (with the walls' artificial velocity
    /// of either rule, on a channel with a moving lid and around a rotating circle, `ε` on and
    /// off) to round-off: `L vⁿ` equals the explicit viscous acceleration at every fluid
    /// particle within `10⁻¹¹` of its largest value.
    #[test]
    fn operator_is_the_explicit_morris_term() {
        for rule in [WallVelocityRule::Quadratic, WallVelocityRule::Linear] {
            for eps in [0.0, 0.1] {
                let cfg = ChannelConfig {
                    viscous_wall_velocity: rule,
                    viscous_epsilon: eps,
                    ..ChannelConfig::couette(1.0, 12)
                };
                let mut sim = ChannelSim::new(&cfg).unwrap();
                {
                    let p = sim.particles_mut();
                    for i in 0..p.fluid_count() {
                        let (x, y) = (p.x()[i], p.y()[i]);
                        p.vx_mut()[i] = (3.0 * y).sin() + 0.1 * (6.0 * x).cos();
                        p.vy_mut()[i] = 0.2 * y * y * (1.0 - y) + 0.05 * (11.0 * x).sin();
                    }
                }
                sim.refresh().unwrap();
                assert_same_operator(sim.system(), &format!("channel {rule:?} eps {eps}"));
            }
            let mut sys = circle_system(0.37, 1.5);
            let mut walls = sys.walls().clone();
            walls.viscous_rule = rule;
            {
                let p = sys.particles_mut();
                for i in 0..p.fluid_count() {
                    let (x, y) = (p.x()[i], p.y()[i]);
                    p.vx_mut()[i] = (2.0 * y).cos() * x;
                    p.vy_mut()[i] = (5.0 * x).sin() + y * y;
                }
            }
            let sys = SphSystem::new(
                sys.particles().clone(),
                walls,
                *sys.params(),
                sys.lx(),
                *sys.guard(),
            )
            .unwrap();
            assert_same_operator(&sys, &format!("circle {rule:?}"));
        }
    }

    fn implicit_couette(re: f64, n: usize, columns: usize, viscosity: Viscosity) -> ChannelSim {
        let cfg = ChannelConfig {
            columns,
            viscosity,
            ..ChannelConfig::couette(re, n)
        };
        ChannelSim::new(&cfg).unwrap()
    }

    /// Bit-identical for any thread count: 1200 fluid particles (the parallel path, asserted),
    /// 60 implicit steps at the CFL limit of `Re = 0.1`.
    #[test]
    fn implicit_bit_identical_for_any_thread_count() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = implicit_couette(0.1, 30, 40, Viscosity::implicit());
                assert_eq!(
                    crate::sph::neighbors::use_parallel(sim.fluid_count()),
                    threads > 1
                );
                assert_eq!(sim.limits().limiting(), "CFL");
                for _ in 0..60 {
                    sim.step().unwrap();
                }
                assert!(sim.system().viscous_solve_stats().iterations > 60);
                let p = sim.particles();
                [p.x(), p.y(), p.vx(), p.vy(), p.rho(), p.kxy()]
                    .iter()
                    .map(|a| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
    }

    /// Measurement for the module documentation (the lagged-symmetric alternative): sizes of
    /// the quadratic wall-extension weights per wall row, 40 across.
    #[test]
    #[ignore = "measurement"]
    fn wall_weight_sizes() {
        let sim = ChannelSim::new(&ChannelConfig::couette(0.1, 40)).unwrap();
        let sys = sim.system();
        let p = sys.particles();
        let mut cells = CellList::new(sys.lx(), sys.kernel().radius).unwrap();
        cells.build(p.x(), p.y()).unwrap();
        let (mut off, mut idx, mut w) = (vec![], vec![], vec![]);
        wall_velocity_weights(
            p,
            &cells,
            sys.walls(),
            sys.kernel(),
            &mut off,
            &mut idx,
            &mut w,
        )
        .unwrap();
        for k in 0..off.len() - 1 {
            let ws = &w[off[k]..off[k + 1]];
            let sabs: f64 = ws.iter().map(|v| v.abs()).sum();
            let sum: f64 = ws.iter().sum();
            let mx = ws.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if k % 10 == 0 {
                println!(
                    "wall {k} y={:.4}: sum {sum:.3}, sum|w| {sabs:.3}, max|w| {mx:.3}",
                    p.y()[p.fluid_count() + k]
                );
            }
        }
    }

    /// The Morris (per-pair, symmetric) wall rule is solved by CG in the mass inner product:
    /// start-up Couette at `Re = 0.1`, 20 across, at the CFL step reaches the linear steady
    /// profile (`t = 0.15`, slowest mode `4·10⁻⁷`) within `10⁻⁴` U (measured 2.8·10⁻⁵) in
    /// under 20 iterations per step (measured 9.9, max 20).
    #[test]
    fn morris_rule_solved_by_cg() {
        let cfg = ChannelConfig {
            viscous_wall_velocity: WallVelocityRule::Linear,
            viscosity: Viscosity::implicit(),
            ..ChannelConfig::couette(0.1, 20)
        };
        let mut sim = ChannelSim::new(&cfg).unwrap();
        sim.advance_to(0.15).unwrap();
        let err = sim
            .profile(20)
            .iter()
            .map(|r| (r.u - r.y).abs())
            .fold(0.0, f64::max);
        let st = *sim.system().viscous_solve_stats();
        let per_step = st.iterations as f64 / st.solves as f64;
        println!(
            "Morris rule, CG: steady error {err:.3e}, {per_step:.2} iterations/step (max {})",
            st.max_iterations
        );
        assert!(err < 1e-4, "steady error {err}");
        assert!(per_step < 20.0 && st.last_residual <= 1e-8);
    }

    /// A solve that cannot reach its tolerance stops the step with an error naming the step,
    /// the iterations, the residual reached and the tolerance; the time-step limits report
    /// the viscous limit without binding it.
    #[test]
    fn unconverged_solve_is_an_error() {
        let v = Viscosity::Implicit {
            tolerance: 1e-14,
            max_iterations: 1,
        };
        let mut sim = implicit_couette(0.1, 20, 10, v);
        let l = *sim.limits();
        assert!(l.implicit_viscosity && l.viscous < l.cfl && l.dt == l.cfl);
        assert_eq!(l.explicit_viscous, f64::INFINITY);
        match sim.step() {
            Err(SphError::ViscousSolve {
                step: 1,
                iterations: 1,
                residual,
                tolerance,
            }) => {
                assert!(residual > tolerance && tolerance == 1e-14, "{residual}");
            }
            other => panic!("expected ViscousSolve, got {other:?}"),
        }
        assert!(Viscosity::Implicit {
            tolerance: 0.0,
            max_iterations: 5
        }
        .validate()
        .is_err());
        assert!(Viscosity::Implicit {
            tolerance: 1e-8,
            max_iterations: 0
        }
        .validate()
        .is_err());
    }
}
