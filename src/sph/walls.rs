//! Plane walls made of boundary particles (Morris, Fox & Zhu 1997; METHOD.md §4.6).
//!
//! Two walls bound the fluid: the line `y = y_bottom` (fixed) and `y = y_top` (moving with a
//! tangential speed in Couette flow). Each is represented by `layers ≥ ⌈r_c/Δx⌉` rows of wall
//! particles on the fluid lattice, periodic in `x`, the first row `Δx/2` outside the wall
//! line. Wall particles move rigidly with their wall (the top rows translate and wrap
//! periodically) and carry the wall speed in their `vx`.
//!
//! **Artificial velocity** (METHOD.md §4.6). For a fluid particle `a` and a wall particle `B`
//! at normal distances `d_a, d_B` from the wall line, the wall is given the velocity
//!
//! `v_B = v_w − (d_B/d_a)(v_a − v_w)`, i.e. `v_a − v_B = β_aB (v_a − v_w)`,
//! `β_aB = min(β_max, 1 + d_B/d_a)`,
//!
//! the linear extension through the no-slip value at the wall line. It is used in the viscous
//! term and in the velocity gradient `κ` (not in the continuity equation, which uses the true
//! wall velocity `v_w`). Without clipping the extension is exact for any velocity that is a
//! linear function of the wall-normal coordinate, so `κ` is exact next to a wall for a linear
//! shear profile (`verification/sph_velocity_gradient.rs`).
//!
//! **Choice of `β_max`.** Morris et al. (1997) clip at `β_max = 1.5` to bound the artificial
//! velocity of a particle that approaches the wall. On the lattice every near-wall pair is
//! then clipped (the first fluid row, `d_a = Δx/2`, needs `β = 2, 4`), the wall drag is
//! under-estimated and the flow slips: measured with this code at 40 particles across,
//! `Re = 1`, the steady Poiseuille error is 1.96 % of `U` (4.6·10⁻³ for Couette), against
//! 8·10⁻⁴ (2·10⁻⁵) unclipped, and a 1-D row model of the discrete operator gives 8.8, 4.1,
//! 2.0, 0.96 % at 10, 20, 40, 80 across, i.e. first-order convergence. The default here is
//! [`DEFAULT_BETA_MAX`] `= 10`: a wall particle within the support has `d_B < r_c − d_a`, so
//! `1 + d_B/d_a < r_c/d_a` and the clip is inactive for every particle farther than
//! `r_c/10 = 0.3Δx` from the wall line (the lattice rows sit at `Δx/2`), while it still bounds
//! the extension as `d_a → 0`. Morris's value is [`MORRIS_BETA_MAX`]. The explicit viscous
//! step stays stable with the unclipped extension: the largest eigenvalue of the discrete
//! wall-bounded operator grows by about 1 % only.
//!
//! **Wall density and pressure.** Wall particles take part in the continuity equation with
//! their true (rigid) velocity, and their pressure follows from the equation of state, as in
//! Morris et al. (1997); this gives the wall a pressure response that resists penetration.
//!
//! **Polymer stress at wall particles** (needed in the symmetric `τ_p` sum), chosen by
//! [`WallTauRule`]:
//! * [`extrapolate_wall_tau`] (default, METHOD.md §4.6 option (a′)): every wall particle gets
//!   the value, at its own wall-normal position, of a kernel-weighted linear least-squares fit
//!   `τ(n) = τ̄ + g (n − n̄)` of the fluid `τ_p` around its mirror image (`n` the signed distance
//!   from the wall line into the fluid). Exact for uniform and for linear profiles, so the
//!   symmetric divergence on the first fluid rows has the interior's error.
//! * [`mirror_wall_tau`] (option (a), kept for comparison): copies the `τ_p` of the fluid
//!   particle nearest to the mirror image (zero normal gradient). First-order wrong whenever
//!   `τ_p` varies normal to the wall: with `τ_xy = a + b y` the quintic divergence on the
//!   first fluid row is `0.46 b` (`verification/sph_wall_stress.rs`).

use super::neighbors::CellList;
use super::particles::{ParticleInit, ParticleKind, Particles};
use super::SphError;
use serde::{Deserialize, Serialize};

/// Default clip of the artificial-velocity factor `β` (see the module documentation).
pub const DEFAULT_BETA_MAX: f64 = 10.0;

/// Morris et al. (1997)'s clip `β_max = 1.5`.
pub const MORRIS_BETA_MAX: f64 = 1.5;

/// How wall particles get their polymer stress (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallTauRule {
    /// Linear least-squares extrapolation in the wall-normal distance (METHOD.md §4.6 a′).
    #[default]
    Extrapolate,
    /// Copy of the fluid particle nearest to the mirror image (METHOD.md §4.6 a).
    Mirror,
}

/// How the velocity gradient `κ` of a fluid particle sees its wall neighbours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallVelocityRule {
    /// Every wall particle gets one velocity, a quadratic extension of the near-wall fluid
    /// velocity through the no-slip value ([`extrapolate_wall_velocity`]): `κ` is exact for
    /// quadratic profiles next to the wall.
    #[default]
    Quadratic,
    /// Morris's per-pair linear extension `v_B = v_w − (d_B/d_a)(v_a − v_w)` (exact for linear
    /// profiles only: for `u = 4y(1 − y)` the first row's `κ_xy` is 2.2 % low at 16 across,
    /// 1.4 % at 24, 0.7 % at 48, an `O(Δx)` error that the polymer stress inherits).
    Linear,
}

/// Geometry and motion of the two walls.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallSet {
    /// The bottom wall line.
    pub y_bottom: f64,
    /// The top wall line.
    pub y_top: f64,
    /// Tangential (`x`) speed of the bottom wall.
    pub bottom_speed: f64,
    /// Tangential (`x`) speed of the top wall (the lid speed `U = 1` in Couette flow).
    pub top_speed: f64,
    /// Clip of the artificial-velocity factor `β` (≥ 1).
    pub beta_max: f64,
    /// Rule for the wall particles' polymer stress.
    pub tau_rule: WallTauRule,
    /// Rule for the wall velocities seen by `κ`.
    pub kappa_rule: WallVelocityRule,
    /// Rule for the wall velocities seen by the Morris viscous term.
    pub viscous_rule: WallVelocityRule,
}

impl WallSet {
    /// Tangential speed of the wall a particle of `kind` belongs to (zero for fluid).
    #[inline(always)]
    pub fn speed(&self, kind: ParticleKind) -> f64 {
        match kind {
            ParticleKind::Fluid => 0.0,
            ParticleKind::BottomWall => self.bottom_speed,
            ParticleKind::TopWall => self.top_speed,
        }
    }

    /// Normal distances `(d_a, d_B)` of a fluid particle at `y_a` and a wall particle of kind
    /// `wall` at `y_b` from that wall's line, both positive when `a` is inside the fluid and `B`
    /// inside the wall.
    #[inline(always)]
    pub fn distances(&self, wall: ParticleKind, y_a: f64, y_b: f64) -> (f64, f64) {
        match wall {
            ParticleKind::TopWall => (self.y_top - y_a, y_b - self.y_top),
            _ => (y_a - self.y_bottom, self.y_bottom - y_b),
        }
    }

    /// The artificial-velocity factor `β_aB = min(β_max, 1 + d_B/d_a)` (`β_max` if `d_a ≤ 0`,
    /// i.e. a particle on or beyond the wall line).
    #[inline(always)]
    pub fn beta(&self, wall: ParticleKind, y_a: f64, y_b: f64) -> f64 {
        let (da, db) = self.distances(wall, y_a, y_b);
        self.beta_from_distances(da, db)
    }

    /// `β = min(β_max, 1 + d_B/d_a)` from the normal distances (`β_max` if `d_a ≤ 0`).
    #[inline(always)]
    pub fn beta_from_distances(&self, da: f64, db: f64) -> f64 {
        if da > 0.0 {
            (1.0 + db / da).min(self.beta_max)
        } else {
            self.beta_max
        }
    }

    /// `(s, y_w)` such that a fluid particle's distance from the wall of `kind` is
    /// `d_a = s (y_a − y_w)` and a wall particle's depth is `d_B = s (y_w − y_B)`; `s = 0` for
    /// fluid.
    #[inline(always)]
    pub fn side(&self, kind: ParticleKind) -> (f64, f64) {
        match kind {
            ParticleKind::Fluid => (0.0, 0.0),
            ParticleKind::BottomWall => (1.0, self.y_bottom),
            ParticleKind::TopWall => (-1.0, self.y_top),
        }
    }

    /// Mirror image of `y` across the line of wall `kind`.
    pub fn mirror_y(&self, kind: ParticleKind, y: f64) -> f64 {
        match kind {
            ParticleKind::TopWall => 2.0 * self.y_top - y,
            _ => 2.0 * self.y_bottom - y,
        }
    }

    /// Validate the geometry: `y_bottom < y_top`, finite speeds, `β_max ≥ 1`.
    pub fn validate(&self) -> Result<(), SphError> {
        if !(self.y_bottom.is_finite() && self.y_top.is_finite() && self.y_bottom < self.y_top) {
            return Err(super::invalid(
                "y_top",
                self.y_top,
                "wall lines must be finite with y_bottom < y_top",
            ));
        }
        if !(self.bottom_speed.is_finite() && self.top_speed.is_finite()) {
            return Err(super::invalid(
                "top_speed",
                self.top_speed,
                "wall speeds must be finite",
            ));
        }
        if self.beta_max.is_nan() || self.beta_max < 1.0 {
            return Err(super::invalid(
                "beta_max",
                self.beta_max,
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// Number of wall layers needed to fill the support `radius` on a lattice of spacing `dx`:
/// `max(3, ⌈radius/dx⌉)`.
pub fn layers_for_support(radius: f64, dx: f64) -> usize {
    // The small tolerance keeps radius = 3 dx at 3 layers despite rounding.
    (((radius / dx) - 1e-9).ceil() as usize).max(3)
}

/// Lattice of the wall particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallLattice {
    /// Particles per row (the fluid's column count).
    pub columns: usize,
    /// Lattice spacing `Δx`.
    pub dx: f64,
    /// Rows per wall.
    pub layers: usize,
    /// Initial density `ρ₀`.
    pub rho0: f64,
    /// Particle mass `ρ₀ Δx²`.
    pub mass: f64,
}

/// Append the bottom rows `y = y_bottom − (k + ½)Δx` and the top rows
/// `y = y_top + (k + ½)Δx`, `k = 0..layers`, at `x = (i + ½)Δx`, `i = 0..columns`.
pub fn push_wall_particles(
    particles: &mut Particles,
    walls: &WallSet,
    lattice: &WallLattice,
) -> Result<(), SphError> {
    for (kind, y0, sign, speed) in [
        (
            ParticleKind::BottomWall,
            walls.y_bottom,
            -1.0,
            walls.bottom_speed,
        ),
        (ParticleKind::TopWall, walls.y_top, 1.0, walls.top_speed),
    ] {
        for k in 0..lattice.layers {
            let y = y0 + sign * (k as f64 + 0.5) * lattice.dx;
            for i in 0..lattice.columns {
                particles.push(ParticleInit {
                    kind,
                    x: (i as f64 + 0.5) * lattice.dx,
                    y,
                    vx: speed,
                    vy: 0.0,
                    rho: lattice.rho0,
                    mass: lattice.mass,
                })?;
            }
        }
    }
    Ok(())
}

/// Set every wall particle's `τ_p` to that of the fluid particle nearest to its mirror image
/// across its wall line (METHOD.md §4.6 option (a); a zero-normal-gradient extension of the
/// polymer stress into the wall). Distances use the minimum image in `x`; ties go to the
/// lower particle index. `cells` must be built on the current positions.
///
/// Fails with [`SphError::NoMirrorParticle`] if no fluid particle lies within the cell list's
/// radius of a mirror image.
pub fn mirror_wall_tau(
    particles: &mut Particles,
    cells: &CellList,
    walls: &WallSet,
) -> Result<(), SphError> {
    let radius = cells.radius();
    let n_fluid = particles.fluid_count();
    for w in n_fluid..particles.len() {
        let kind = particles.kind[w];
        let mx = particles.x[w];
        let my = walls.mirror_y(kind, particles.y[w]);
        let mut best = usize::MAX;
        let mut best_r2 = radius * radius;
        cells.for_each_candidate(mx, my, |b| {
            if particles.kind[b] != ParticleKind::Fluid {
                return;
            }
            let dx = cells.min_image(particles.x[b] - mx);
            let dy = particles.y[b] - my;
            let r2 = dx * dx + dy * dy;
            if r2 < best_r2 || (r2 == best_r2 && b < best) {
                best = b;
                best_r2 = r2;
            }
        });
        if best == usize::MAX {
            return Err(SphError::NoMirrorParticle {
                index: w,
                x: particles.x[w],
                y: particles.y[w],
                mx,
                my,
                radius,
            });
        }
        particles.tau_xx[w] = particles.tau_xx[best];
        particles.tau_xy[w] = particles.tau_xy[best];
        particles.tau_yy[w] = particles.tau_yy[best];
    }
    Ok(())
}

/// The fluid particles within the cell list's radius of wall particle `w`'s mirror image, as
/// `(index, r²)` in ascending index (minimum image in `x`); the shared neighbourhood of the
/// wall extrapolations. Fails with [`SphError::NoMirrorParticle`] if there are none.
fn mirror_candidates(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    w: usize,
    cand: &mut Vec<(usize, f64)>,
) -> Result<(), SphError> {
    let radius = cells.radius();
    let r2max = radius * radius;
    let mx = particles.x[w];
    let my = walls.mirror_y(particles.kind[w], particles.y[w]);
    cand.clear();
    cells.for_each_candidate(mx, my, |b| {
        if particles.kind[b] != ParticleKind::Fluid {
            return;
        }
        let dx = cells.min_image(particles.x[b] - mx);
        let dy = particles.y[b] - my;
        let r2 = dx * dx + dy * dy;
        if r2 < r2max {
            cand.push((b, r2));
        }
    });
    if cand.is_empty() {
        return Err(SphError::NoMirrorParticle {
            index: w,
            x: particles.x[w],
            y: particles.y[w],
            mx,
            my,
            radius,
        });
    }
    cand.sort_unstable_by_key(|c| c.0);
    Ok(())
}

/// Set every wall particle's `τ_p` by linear extrapolation (METHOD.md §4.6 option (a′)).
///
/// For wall particle `w` with mirror image `x̃_w`, the fluid particles `b` with
/// `|x_b − x̃_w| < r_c` (minimum image in `x`) get weights `w_b = W(|x_b − x̃_w|)` and
/// wall-normal coordinates `n_b = s (y_b − y_w)` (`s`, `y_w` from [`WallSet::side`]); the
/// weighted least-squares line through `(n_b, τ_b)` is
/// `τ(n) = τ̄ + g (n − n̄)`, `n̄ = Σw n/Σw`, `τ̄ = Σw τ/Σw`, `g = Σw (n − n̄)(τ − τ̄)/Σw (n − n̄)²`,
/// and the wall particle receives `τ(n_w)`, `n_w = −d_w` its (negative) coordinate. Uniform and
/// linear profiles are reproduced exactly. If the candidates span less than `10⁻⁶ r_c` in `n`
/// (a degenerate set) the weighted mean `τ̄` is used. Sums run in ascending particle index, so
/// the result does not depend on the thread count. `cells` must be built on the current
/// positions with radius `kernel.radius`.
///
/// Fails with [`SphError::NoMirrorParticle`] if no fluid particle lies within the radius.
pub fn extrapolate_wall_tau(
    particles: &mut Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
) -> Result<(), SphError> {
    let radius = cells.radius();
    let n_fluid = particles.fluid_count();
    let mut cand: Vec<(usize, f64)> = Vec::new();
    for w in n_fluid..particles.len() {
        let (s, yw) = walls.side(particles.kind[w]);
        mirror_candidates(particles, cells, walls, w, &mut cand)?;
        let (mut sw, mut sn) = (0.0, 0.0);
        let mut st = [0.0; 3];
        for &(b, r2) in &cand {
            let wt = kernel.value(r2.sqrt());
            let n = s * (particles.y[b] - yw);
            sw += wt;
            sn += wt * n;
            st[0] += wt * particles.tau_xx[b];
            st[1] += wt * particles.tau_xy[b];
            st[2] += wt * particles.tau_yy[b];
        }
        if sw <= 0.0 {
            // Only candidates on the rim of the support: use the nearest one.
            let b = cand
                .iter()
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .map(|c| c.0)
                .unwrap_or(cand[0].0);
            particles.tau_xx[w] = particles.tau_xx[b];
            particles.tau_xy[w] = particles.tau_xy[b];
            particles.tau_yy[w] = particles.tau_yy[b];
            continue;
        }
        let nbar = sn / sw;
        let tbar = [st[0] / sw, st[1] / sw, st[2] / sw];
        let (mut snn, mut snt) = (0.0, [0.0; 3]);
        for &(b, r2) in &cand {
            let wt = kernel.value(r2.sqrt());
            let dn = s * (particles.y[b] - yw) - nbar;
            snn += wt * dn * dn;
            snt[0] += wt * dn * (particles.tau_xx[b] - tbar[0]);
            snt[1] += wt * dn * (particles.tau_xy[b] - tbar[1]);
            snt[2] += wt * dn * (particles.tau_yy[b] - tbar[2]);
        }
        let spread = 1e-6 * radius;
        let nw = s * (particles.y[w] - yw) - nbar;
        let value = |c: usize| {
            if snn > sw * spread * spread {
                tbar[c] + snt[c] / snn * nw
            } else {
                tbar[c]
            }
        };
        particles.tau_xx[w] = value(0);
        particles.tau_xy[w] = value(1);
        particles.tau_yy[w] = value(2);
    }
    Ok(())
}

/// Velocities of the wall particles for the velocity gradient `κ` ([`WallVelocityRule::Quadratic`]):
/// for wall particle `w` (wall speed `v_w`, depth `d_w`) and the fluid particles `b` within
/// `r_c` of its mirror image, weights `W(|x_b − x̃_w|)` and wall-normal coordinates `n_b`, the
/// weighted least-squares fit `v(n) − v_w = a n + c n²` (through the no-slip value at the wall
/// line) is evaluated at `n = −d_w`. The 2×2 normal equations
/// `[Σw n², Σw n³; Σw n³, Σw n⁴] (a, c) = (Σw n δv, Σw n² δv)` are solved per component; if
/// they are ill-conditioned (normalised determinant < 10⁻⁸) the linear fit `c = 0` is used.
/// Linear and quadratic profiles are reproduced exactly. `out[w − n_fluid]` receives `(vx, vy)`.
/// Sums in ascending particle index (thread-count independent).
pub fn extrapolate_wall_velocity(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
    out: &mut Vec<[f64; 2]>,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    out.clear();
    let mut cand: Vec<(usize, f64)> = Vec::new();
    for w in n_fluid..particles.len() {
        let (s, yw) = walls.side(particles.kind[w]);
        // The wall's velocity is the wall particle's own (rigid) velocity.
        let vw = [particles.vx[w], particles.vy[w]];
        mirror_candidates(particles, cells, walls, w, &mut cand)?;
        let (mut s2, mut s3, mut s4) = (0.0, 0.0, 0.0);
        let (mut r1, mut r2) = ([0.0; 2], [0.0; 2]);
        for &(b, rr) in &cand {
            let wt = kernel.value(rr.sqrt());
            let n = s * (particles.y[b] - yw);
            let dv = [particles.vx[b] - vw[0], particles.vy[b] - vw[1]];
            let (n2, n3) = (n * n, n * n * n);
            s2 += wt * n2;
            s3 += wt * n3;
            s4 += wt * n2 * n2;
            for c in 0..2 {
                r1[c] += wt * n * dv[c];
                r2[c] += wt * n2 * dv[c];
            }
        }
        // The wall particle's own coordinate (negative: outside the fluid).
        let nw = s * (particles.y[w] - yw);
        let det = s2 * s4 - s3 * s3;
        let mut v = vw;
        for c in 0..2 {
            let (a, q) = if s2 > 0.0 && det > 1e-8 * s2 * s4 {
                (
                    (r1[c] * s4 - r2[c] * s3) / det,
                    (s2 * r2[c] - s3 * r1[c]) / det,
                )
            } else if s2 > 0.0 {
                (r1[c] / s2, 0.0)
            } else {
                (0.0, 0.0)
            };
            v[c] += a * nw + q * nw * nw;
        }
        out.push(v);
    }
    Ok(())
}
