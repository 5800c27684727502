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
//! **Polymer stress at wall particles** (needed in the symmetric `τ_p` sum):
//! [`mirror_wall_tau`] copies to every wall particle the `τ_p` of the fluid particle nearest to
//! its mirror image across its wall line (METHOD.md §4.6 option (a): zero normal gradient).

use super::neighbors::CellList;
use super::particles::{ParticleInit, ParticleKind, Particles};
use super::SphError;
use serde::{Deserialize, Serialize};

/// Default clip of the artificial-velocity factor `β` (see the module documentation).
pub const DEFAULT_BETA_MAX: f64 = 10.0;

/// Morris et al. (1997)'s clip `β_max = 1.5`.
pub const MORRIS_BETA_MAX: f64 = 1.5;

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
