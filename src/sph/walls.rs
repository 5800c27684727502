//! Walls of any shape made of boundary particles (Morris, Fox & Zhu 1997; METHOD.md §4.6,
//! §9.4).
//!
//! A [`WallSet`] is a list of boundaries ([`crate::geometry::Shape`]: planes, circles); a wall
//! particle of kind [`ParticleKind::Wall`]`(id)` belongs to boundary `id`. The plane channel
//! is two horizontal planes, `y = 0` (fixed, [`crate::sph::channel::BOTTOM`]) and `y = 1`
//! (moving with a tangential speed in Couette flow, [`crate::sph::channel::TOP`]), each
//! represented by `layers ≥ ⌈r_c/Δx⌉` rows of wall particles on the fluid lattice, periodic in
//! `x`, the first row `Δx/2` outside the wall line; a circle is represented by rings
//! ([`crate::geometry::Circle::lattice`]). Wall particles of a plane move rigidly with their
//! wall (the top rows translate and wrap periodically); those of a circle stay in place (a
//! rotating circle is mapped onto itself). Every wall particle carries in `(vx, vy)` the wall
//! velocity `v_w` of its boundary at its nearest surface point, and the solver takes the wall
//! velocity from there (so a caller may prescribe wall velocities particle by particle).
//!
//! **Local normal coordinates.** For a fluid particle `a` and a wall particle `B` of boundary
//! `S`: `d_a = d_S(x_a)`, the signed distance of `a` from `S` (positive in the fluid), and
//! `d_B = −d_S(x_B)`, the depth of `B` below the surface; the mirror image of `B` is
//! `x̃_B = x_B − 2 d_S(x_B) n_S(x_B)` ([`crate::geometry::Shape::mirror`]). A shape anchored in
//! `x` (a circle) is evaluated at the periodic image of a point nearest to its anchor. For a
//! horizontal plane `y = y_w` these are `d_a = ±(y_a − y_w)`, `d_B = ±(y_w − y_B)` and
//! `x̃_B = (x_B, 2 y_w − y_B)`, computed with the same floating-point operations as in the
//! former plane-channel code (see [`crate::geometry::plane`]), so the channel runs are
//! bit-identical.
//!
//! **Artificial velocity** (METHOD.md §4.6). For a fluid particle `a` and a wall particle `B`
//! at normal distances `d_a, d_B` from the wall, the wall is given the velocity
//!
//! `v_B = v_w − (d_B/d_a)(v_a − v_w)`, i.e. `v_a − v_B = β_aB (v_a − v_w)`,
//! `β_aB = min(β_max, 1 + d_B/d_a)`,
//!
//! the linear extension along the local normal through the no-slip value `v_w` (the wall
//! velocity carried by `B`, i.e. at `B`'s nearest surface point; for a plane or a circle at
//! rest the same at every surface point). It is used in the viscous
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
//!   from the wall's surface into the fluid, along the local normal). Exact for uniform and for linear profiles, so the
//!   symmetric divergence on the first fluid rows has the interior's error.
//! * [`mirror_wall_tau`] (option (a), kept for comparison): copies the `τ_p` of the fluid
//!   particle nearest to the mirror image (zero normal gradient). First-order wrong whenever
//!   `τ_p` varies normal to the wall: with `τ_xy = a + b y` the quintic divergence on the
//!   first fluid row is `0.46 b` (`verification/sph_wall_stress.rs`).

use super::neighbors::CellList;
use super::particles::{BoundaryId, ParticleInit, ParticleKind, Particles};
use super::SphError;
use crate::geometry::{Plane, Shape, Vec2};
use rayon::prelude::*;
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

/// How wall particles get their density and pressure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WallPressureRule {
    /// The continuity equation with the wall's rigid velocity and the equation of state
    /// (Morris et al. 1997; the plane channel's rule, exact there because the flow is
    /// parallel to the lattice rows).
    #[default]
    Continuity,
    /// The fluid pressure extrapolated linearly along the local normal
    /// ([`extrapolate_wall_pressure`]) and the density from the equation of state. Needed
    /// where the fluid flows past a curved wall: there the one-sided continuity sum of a wall
    /// particle does not vanish for a steady flow and its density drifts (measured on the
    /// cylinder at 10 particles per radius, Re = 0.1, c = 250 U: the largest wall-particle
    /// |ρ/ρ₀ − 1| grew 1.2, 2.2, 2.8 % at t = 0.1, 0.2, 0.3 R/U with continuity).
    Extrapolate,
}

/// The boundaries and the wall rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallSet {
    /// The boundaries; wall particles of kind [`ParticleKind::Wall`]`(id)` belong to
    /// `boundaries[id]` (at most 256).
    pub boundaries: Vec<Shape>,
    /// Clip of the artificial-velocity factor `β` (≥ 1).
    pub beta_max: f64,
    /// Rule for the wall particles' polymer stress.
    pub tau_rule: WallTauRule,
    /// Rule for the wall velocities seen by `κ`.
    pub kappa_rule: WallVelocityRule,
    /// Rule for the wall velocities seen by the Morris viscous term.
    pub viscous_rule: WallVelocityRule,
    /// Rule for the wall particles' density and pressure.
    #[serde(default)]
    pub pressure_rule: WallPressureRule,
    /// Period in `x` of the strip (set by [`crate::sph::SphSystem::new`]); shapes anchored in
    /// `x` are evaluated at the periodic image nearest to their anchor.
    period: Option<f64>,
}

impl WallSet {
    /// A wall set of `boundaries` with the default rules ([`DEFAULT_BETA_MAX`], linear `τ_p`
    /// extrapolation, quadratic wall velocities).
    pub fn new(boundaries: Vec<Shape>) -> Self {
        WallSet {
            boundaries,
            beta_max: DEFAULT_BETA_MAX,
            tau_rule: WallTauRule::default(),
            kappa_rule: WallVelocityRule::default(),
            viscous_rule: WallVelocityRule::default(),
            pressure_rule: WallPressureRule::default(),
            period: None,
        }
    }

    /// The plane channel: boundary 0 the line `y = y_bottom` (fluid above, speed
    /// `bottom_speed` in `x`), boundary 1 the line `y = y_top` (fluid below, `top_speed`), with
    /// the default rules.
    pub fn plane_channel(
        y_bottom: f64,
        y_top: f64,
        bottom_speed: f64,
        top_speed: f64,
    ) -> Result<Self, SphError> {
        if !(y_bottom.is_finite() && y_top.is_finite() && y_bottom < y_top) {
            return Err(super::invalid(
                "y_top",
                y_top,
                "wall lines must be finite with y_bottom < y_top",
            ));
        }
        Ok(WallSet::new(vec![
            Plane::horizontal(y_bottom, true, bottom_speed)?.into(),
            Plane::horizontal(y_top, false, top_speed)?.into(),
        ]))
    }

    /// This wall set with plane boundary `id` moving at `velocity` (tangential) instead.
    /// Fails if `id` is not a plane.
    pub fn with_plane_velocity(mut self, id: BoundaryId, velocity: Vec2) -> Result<Self, SphError> {
        match self.boundaries.get(id as usize) {
            Some(Shape::Plane(p)) => {
                self.boundaries[id as usize] = p.with_velocity(velocity)?.into();
                Ok(self)
            }
            _ => Err(super::invalid(
                "boundary",
                id,
                "is not a plane of this wall set",
            )),
        }
    }

    /// Boundary `id`.
    #[inline(always)]
    pub fn shape(&self, id: BoundaryId) -> &Shape {
        &self.boundaries[id as usize]
    }

    /// The period in `x` the shapes are evaluated in (`None` before
    /// [`crate::sph::SphSystem::new`]).
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// Set the period in `x` (done by [`crate::sph::SphSystem::new`]).
    pub(crate) fn set_period(&mut self, lx: f64) {
        self.period = Some(lx);
    }

    /// The periodic image of `p` nearest to boundary `id`'s anchor (`p` itself for shapes
    /// invariant in `x`, or without a period).
    #[inline(always)]
    pub fn image(&self, id: BoundaryId, p: Vec2) -> Vec2 {
        match (self.shape(id).anchor_x(), self.period) {
            (Some(ax), Some(lx)) => {
                let d = (p[0] - ax).rem_euclid(lx);
                let d = if d > 0.5 * lx { d - lx } else { d };
                [ax + d, p[1]]
            }
            _ => p,
        }
    }

    /// Signed distance of `p` from boundary `id` (positive in the fluid), at `p`'s image.
    #[inline(always)]
    pub fn signed_distance(&self, id: BoundaryId, p: Vec2) -> f64 {
        self.shape(id).signed_distance(self.image(id, p))
    }

    /// Mirror image of `p` across boundary `id` along the local normal, with `x` wrapped into
    /// the strip for anchored shapes (planes: `(x, 2 y_w − y)` exactly).
    #[inline(always)]
    pub fn mirror(&self, id: BoundaryId, p: Vec2) -> Vec2 {
        let s = self.shape(id);
        let m = s.mirror(self.image(id, p));
        match (s.anchor_x(), self.period) {
            (Some(_), Some(lx)) => {
                let x = m[0].rem_euclid(lx);
                [if x >= lx { 0.0 } else { x }, m[1]]
            }
            _ => m,
        }
    }

    /// Wall velocity of boundary `id` at the surface point nearest to `p`.
    pub fn velocity_near(&self, id: BoundaryId, p: Vec2) -> Vec2 {
        self.shape(id).velocity_near(self.image(id, p))
    }

    /// `β = min(β_max, 1 + d_B/d_a)` from the normal distances (`β_max` if `d_a ≤ 0`, i.e. a
    /// particle on or beyond the wall's surface).
    #[inline(always)]
    pub fn beta_from_distances(&self, da: f64, db: f64) -> f64 {
        if da > 0.0 {
            (1.0 + db / da).min(self.beta_max)
        } else {
            self.beta_max
        }
    }

    /// Validate: at least one and at most 256 boundaries, `β_max ≥ 1`.
    pub fn validate(&self) -> Result<(), SphError> {
        if self.boundaries.is_empty() || self.boundaries.len() > 1 + BoundaryId::MAX as usize {
            return Err(super::invalid(
                "boundaries",
                self.boundaries.len(),
                "a wall set needs 1 to 256 boundaries",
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

    /// Validate the boundaries for a strip `[0, lx)` periodic in `x` with interaction radius
    /// `radius`: planes must be horizontal (a tilted line is not periodic), and a circle with
    /// its support must fit in one period, `2 (R + r_c) ≤ lx` (each point then sees one image).
    pub fn validate_in_strip(&self, lx: f64, radius: f64) -> Result<(), SphError> {
        for s in &self.boundaries {
            match s {
                Shape::Plane(_) if !s.is_x_invariant() => {
                    return Err(super::invalid(
                        "boundaries",
                        format!("{s:?}"),
                        "a plane wall of a strip periodic in x must be horizontal",
                    ));
                }
                Shape::Circle(c) if 2.0 * (c.radius + radius) > lx => {
                    return Err(super::invalid(
                        "boundaries",
                        format!("{s:?}"),
                        &format!(
                            "a circle and its kernel support must fit in the period: 2 (R + r_c) = {} > lx = {lx}",
                            2.0 * (c.radius + radius)
                        ),
                    ));
                }
                _ => {}
            }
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
    /// Rows per wall (rings per circle).
    pub layers: usize,
    /// Initial density `ρ₀`.
    pub rho0: f64,
    /// Particle mass `ρ₀ Δx²` (of the plane rows; a ring particle has `ρ₀` times its area).
    pub mass: f64,
}

/// Append the wall particles of every boundary, in boundary order, each with the wall
/// velocity of its boundary at its nearest surface point:
///
/// * a horizontal plane `y = y_w` gets the rows `y = y_w − (k + ½)Δx n_y`, `k = 0..layers`,
///   at `x = (i + ½)Δx`, `i = 0..columns` (the rows outside the fluid, parallel to the wall);
/// * a circle gets the rings of [`crate::geometry::Circle::lattice`] with `layers` rings,
///   `x` wrapped into the strip `[0, columns Δx)`, mass `ρ₀ A_k`.
///
/// Fails on a plane that is not horizontal.
pub fn push_wall_particles(
    particles: &mut Particles,
    walls: &WallSet,
    lattice: &WallLattice,
) -> Result<(), SphError> {
    walls.validate()?;
    for (id, shape) in walls.boundaries.iter().enumerate() {
        let kind = ParticleKind::Wall(id as BoundaryId);
        match shape {
            Shape::Plane(plane) => {
                let y0 = plane.line_y().ok_or_else(|| {
                    super::invalid(
                        "boundaries",
                        format!("{plane:?}"),
                        "wall rows need a horizontal plane",
                    )
                })?;
                let sign = -plane.normal()[1];
                let v = plane.velocity();
                for k in 0..lattice.layers {
                    let y = y0 + sign * (k as f64 + 0.5) * lattice.dx;
                    for i in 0..lattice.columns {
                        particles.push(ParticleInit {
                            kind,
                            x: (i as f64 + 0.5) * lattice.dx,
                            y,
                            vx: v[0],
                            vy: v[1],
                            rho: lattice.rho0,
                            mass: lattice.mass,
                        })?;
                    }
                }
            }
            Shape::Circle(circle) => {
                let lx = lattice.columns as f64 * lattice.dx;
                let rings = circle.lattice(lattice.dx, lattice.layers)?;
                for (q, area) in rings.points.iter().zip(&rings.areas) {
                    let v = circle.velocity(circle.nearest_point(*q));
                    let x = q[0].rem_euclid(lx);
                    particles.push(ParticleInit {
                        kind,
                        x: if x >= lx { 0.0 } else { x },
                        y: q[1],
                        vx: v[0],
                        vy: v[1],
                        rho: lattice.rho0,
                        mass: lattice.rho0 * area,
                    })?;
                }
            }
        }
    }
    Ok(())
}

/// The boundary of wall particle `w` (an error naming it if it is a fluid particle, which
/// the callers' index ranges exclude).
#[inline(always)]
fn boundary_of(particles: &Particles, w: usize) -> Result<BoundaryId, SphError> {
    particles.kind[w].boundary().ok_or_else(|| {
        SphError::InconsistentParticles(format!("particle {w} after the fluid block is not a wall"))
    })
}

/// Set every wall particle's `τ_p` to that of the fluid particle nearest to its mirror image
/// across its boundary (METHOD.md §4.6 option (a); a zero-normal-gradient extension of the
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
        let id = boundary_of(particles, w)?;
        let [mx, my] = walls.mirror(id, [particles.x[w], particles.y[w]]);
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

/// A fluid candidate of a wall extrapolation: index, squared distance from the mirror image,
/// wall-normal coordinate `n_b = d_S(x_b)`.
type Candidate = (usize, f64, f64);

/// The fluid particles within the cell list's radius of wall particle `w`'s mirror image, as
/// `(index, r², n)` in ascending index (minimum image in `x`; `n` the signed distance from
/// `w`'s boundary); the shared neighbourhood of the wall extrapolations. Fails with
/// [`SphError::NoMirrorParticle`] if there are none.
fn mirror_candidates(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    w: usize,
    id: BoundaryId,
    cand: &mut Vec<Candidate>,
) -> Result<(), SphError> {
    let radius = cells.radius();
    let r2max = radius * radius;
    let [mx, my] = walls.mirror(id, [particles.x[w], particles.y[w]]);
    cand.clear();
    cells.for_each_candidate(mx, my, |b| {
        if particles.kind[b] != ParticleKind::Fluid {
            return;
        }
        let dx = cells.min_image(particles.x[b] - mx);
        let dy = particles.y[b] - my;
        let r2 = dx * dx + dy * dy;
        if r2 < r2max {
            cand.push((b, r2, 0.0));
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
    for c in cand.iter_mut() {
        c.2 = walls.signed_distance(id, [particles.x[c.0], particles.y[c.0]]);
    }
    Ok(())
}

/// Set every wall particle's `τ_p` by linear extrapolation along the local normal (METHOD.md
/// §4.6 option (a′), §9.4).
///
/// For wall particle `w` of boundary `S` with mirror image `x̃_w`, the fluid particles `b` with
/// `|x_b − x̃_w| < r_c` (minimum image in `x`) get weights `w_b = W(|x_b − x̃_w|)` and
/// wall-normal coordinates `n_b = d_S(x_b)` (the signed distance from `S`); the weighted
/// least-squares line through `(n_b, τ_b)` is
/// `τ(n) = τ̄ + g (n − n̄)`, `n̄ = Σw n/Σw`, `τ̄ = Σw τ/Σw`, `g = Σw (n − n̄)(τ − τ̄)/Σw (n − n̄)²`,
/// and the wall particle receives `τ(n_w)`, `n_w = d_S(x_w) = −d_w` its (negative) coordinate.
/// Uniform profiles and profiles linear in the normal distance are reproduced exactly, for any
/// shape. If the candidates span less than `10⁻⁶ r_c` in `n` (a degenerate set) the weighted
/// mean `τ̄` is used. Sums run in ascending particle index, so the result does not depend on
/// the thread count. `cells` must be built on the current positions with radius
/// `kernel.radius`.
///
/// Fails with [`SphError::NoMirrorParticle`] if no fluid particle lies within the radius.
pub fn extrapolate_wall_tau(
    particles: &mut Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
) -> Result<(), SphError> {
    let fitted = extrapolate_linear(particles, cells, walls, kernel, |p, b| {
        [p.tau_xx[b], p.tau_xy[b], p.tau_yy[b]]
    })?;
    let n_fluid = particles.fluid_count();
    for (k, t) in fitted.into_iter().enumerate() {
        particles.tau_xx[n_fluid + k] = t[0];
        particles.tau_xy[n_fluid + k] = t[1];
        particles.tau_yy[n_fluid + k] = t[2];
    }
    Ok(())
}

/// Set every wall particle's pressure by the linear extrapolation along the local normal of
/// [`extrapolate_wall_tau`] applied to the fluid pressure, and its density from the equation
/// of state ([`WallPressureRule::Extrapolate`]). The fit is exact for a pressure linear in the
/// wall-normal distance, so it carries the normal pressure gradient of the fluid, including
/// a hydrostatic one, into the wall (the role of Adami, Hu & Adams 2012's body-force term).
pub fn extrapolate_wall_pressure(
    particles: &mut Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
    params: &super::equations::FluidParams,
) -> Result<(), SphError> {
    let fitted = extrapolate_linear(particles, cells, walls, kernel, |p, b| [p.p[b]])?;
    let n_fluid = particles.fluid_count();
    for (k, [pw]) in fitted.into_iter().enumerate() {
        particles.p[n_fluid + k] = pw;
        particles.rho[n_fluid + k] = params.density(pw);
    }
    Ok(())
}

/// The weighted linear least-squares fit in the wall-normal coordinate of the `K` fluid
/// quantities `value(b)` around every wall particle's mirror image, evaluated at the wall
/// particle (formulas at [`extrapolate_wall_tau`]); one row per wall particle, in order.
fn extrapolate_linear<const K: usize>(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
    value: impl Fn(&Particles, usize) -> [f64; K],
) -> Result<Vec<[f64; K]>, SphError> {
    let radius = cells.radius();
    let n_fluid = particles.fluid_count();
    let mut cand: Vec<Candidate> = Vec::new();
    let mut out = Vec::with_capacity(particles.len() - n_fluid);
    for w in n_fluid..particles.len() {
        let id = boundary_of(particles, w)?;
        mirror_candidates(particles, cells, walls, w, id, &mut cand)?;
        let (mut sw, mut sn) = (0.0, 0.0);
        let mut st = [0.0; K];
        for &(b, r2, n) in &cand {
            let wt = kernel.value(r2.sqrt());
            sw += wt;
            sn += wt * n;
            let v = value(particles, b);
            for c in 0..K {
                st[c] += wt * v[c];
            }
        }
        if sw <= 0.0 {
            // Only candidates on the rim of the support: use the nearest one.
            let b = cand
                .iter()
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .map(|c| c.0)
                .unwrap_or(cand[0].0);
            out.push(value(particles, b));
            continue;
        }
        let nbar = sn / sw;
        let mut tbar = [0.0; K];
        for c in 0..K {
            tbar[c] = st[c] / sw;
        }
        let (mut snn, mut snt) = (0.0, [0.0; K]);
        for &(b, r2, n) in &cand {
            let wt = kernel.value(r2.sqrt());
            let dn = n - nbar;
            snn += wt * dn * dn;
            let v = value(particles, b);
            for c in 0..K {
                snt[c] += wt * dn * (v[c] - tbar[c]);
            }
        }
        let spread = 1e-6 * radius;
        let nw = walls.signed_distance(id, [particles.x[w], particles.y[w]]) - nbar;
        let mut row = [0.0; K];
        for c in 0..K {
            row[c] = if snn > sw * spread * spread {
                tbar[c] + snt[c] / snn * nw
            } else {
                tbar[c]
            };
        }
        out.push(row);
    }
    Ok(out)
}

/// Velocities of the wall particles for the velocity gradient `κ` ([`WallVelocityRule::Quadratic`]):
/// for wall particle `w` of boundary `S` (wall velocity `v_w`, the particle's own, depth
/// `d_w`) and the fluid particles `b` within `r_c` of its mirror image, weights
/// `W(|x_b − x̃_w|)` and wall-normal coordinates `n_b = d_S(x_b)`, the weighted least-squares
/// fit `v(n) − v_w = a n + c n²` (through the no-slip value at the surface) is evaluated at
/// `n = −d_w`. The 2×2 normal equations
/// `[Σw n², Σw n³; Σw n³, Σw n⁴] (a, c) = (Σw n δv, Σw n² δv)` are solved per component; if
/// they are ill-conditioned (normalised determinant < 10⁻⁸) the linear fit `c = 0` is used.
/// Profiles linear and quadratic in the normal distance are reproduced exactly (for a circle,
/// componentwise in the Cartesian velocity). `out[w − n_fluid]` receives `(vx, vy)`.
/// Sums in ascending particle index (thread-count independent).
pub fn extrapolate_wall_velocity(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
    out: &mut Vec<[f64; 2]>,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    let fit = |cand: &mut Vec<Candidate>, w: usize| -> Result<[f64; 2], SphError> {
        let id = boundary_of(particles, w)?;
        // The wall's velocity is the wall particle's own (rigid) velocity.
        let vw = [particles.vx[w], particles.vy[w]];
        mirror_candidates(particles, cells, walls, w, id, cand)?;
        let (mut s2, mut s3, mut s4) = (0.0, 0.0, 0.0);
        let (mut r1, mut r2) = ([0.0; 2], [0.0; 2]);
        for &(b, rr, n) in cand.iter() {
            let wt = kernel.value(rr.sqrt());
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
        let nw = walls.signed_distance(id, [particles.x[w], particles.y[w]]);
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
        Ok(v)
    };
    out.clear();
    // Each wall particle's fit is independent (about 6000 instructions each, serial it was
    // 5 % of a step at 22 500 fluid particles): parallel when worthwhile. Every fit is the
    // same sequential code either way, and the error reported is the lowest wall index's.
    if super::neighbors::use_parallel(particles.len() - n_fluid) {
        let fits: Vec<Result<[f64; 2], SphError>> = (n_fluid..particles.len())
            .into_par_iter()
            .with_min_len(super::neighbors::PAR_MIN_LEN)
            .map_init(Vec::new, |cand, w| fit(cand, w))
            .collect();
        for v in fits {
            out.push(v?);
        }
    } else {
        let mut cand: Vec<Candidate> = Vec::new();
        for w in n_fluid..particles.len() {
            out.push(fit(&mut cand, w)?);
        }
    }
    Ok(())
}

/// The quadratic wall-velocity extension of [`extrapolate_wall_velocity`] as an affine map of
/// the fluid velocities, for the implicit viscous solve ([`crate::sph::implicit`]): wall particle
/// `w` gets `v_w + Σ_b ω_wb (v_b − v_w)`, with the weights of the same least-squares fit,
///
/// `ω_wb = W_b [n_w (n_b S₄ − n_b² S₃) + n_w² (S₂ n_b² − S₃ n_b)]/det` (quadratic fit),
/// `ω_wb = W_b n_b n_w/S₂` (linear fallback), `ω_wb = 0` (no fit),
///
/// which follow from `a = (R₁S₄ − R₂S₃)/det`, `c = (S₂R₂ − S₃R₁)/det` with `R_k = Σ W_b n_bᵏ δv_b`.
/// The fit's branch depends on the positions only, so the map is affine in the velocities at
/// fixed positions. For wall particle `w` (in order), its candidates are
/// `index[offsets[k]..offsets[k + 1]]` with `weight[…]` (`k = w − n_fluid`). Agrees with
/// [`extrapolate_wall_velocity`] to round-off (tested).
pub fn wall_velocity_weights(
    particles: &Particles,
    cells: &CellList,
    walls: &WallSet,
    kernel: &super::kernel::KernelEval,
    offsets: &mut Vec<usize>,
    index: &mut Vec<u32>,
    weight: &mut Vec<f64>,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    offsets.clear();
    index.clear();
    weight.clear();
    offsets.push(0);
    let mut cand: Vec<Candidate> = Vec::new();
    for w in n_fluid..particles.len() {
        let id = boundary_of(particles, w)?;
        mirror_candidates(particles, cells, walls, w, id, &mut cand)?;
        let (mut s2, mut s3, mut s4) = (0.0, 0.0, 0.0);
        for &(_, rr, n) in &cand {
            let wt = kernel.value(rr.sqrt());
            let n2 = n * n;
            s2 += wt * n2;
            s3 += wt * n2 * n;
            s4 += wt * n2 * n2;
        }
        let nw = walls.signed_distance(id, [particles.x[w], particles.y[w]]);
        let det = s2 * s4 - s3 * s3;
        let quadratic = s2 > 0.0 && det > 1e-8 * s2 * s4;
        for &(b, rr, n) in &cand {
            let wt = kernel.value(rr.sqrt());
            let om = if quadratic {
                wt * (nw * (n * s4 - n * n * s3) + nw * nw * (s2 * n * n - s3 * n)) / det
            } else if s2 > 0.0 {
                wt * n * nw / s2
            } else {
                0.0
            };
            index.push(b as u32);
            weight.push(om);
        }
        offsets.push(index.len());
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;
    use crate::geometry::Circle;
    use crate::sph::equations::{EquationOfState, FluidParams};
    use crate::sph::integrator::{SphSystem, StabilityGuard};
    use crate::sph::kernel::Kernel;

    /// Lattice spacing of the circle test system.
    pub const DX: f64 = 0.05;
    /// Cylinder radius.
    pub const R: f64 = 0.3;
    /// Strip width (20 columns).
    pub const LX: f64 = 1.0;

    /// A strip `[0, 1) × (−0.7, 0.7)` of fluid on the lattice of spacing [`DX`] around a
    /// circle of radius [`R`] centred at `(cx, 0)` (fluid where `d ≥ Δx/2`), the circle's
    /// three rings of wall particles, quintic kernel, fluid at rest, `β_max = 10⁹` (no clip).
    pub fn circle_system(cx: f64, omega: f64) -> SphSystem {
        let circle = Circle::new([cx, 0.0], R, omega).expect("circle");
        let mut walls = WallSet::new(vec![circle.into()]);
        walls.beta_max = 1e9;
        walls.set_period(LX);
        let columns = (LX / DX).round() as usize;
        let mut p = Particles::new();
        for j in 0..28 {
            for i in 0..columns {
                let (x, y) = ((i as f64 + 0.5) * DX, -0.7 + (j as f64 + 0.5) * DX);
                if walls.signed_distance(0, [x, y]) >= 0.5 * DX {
                    p.push(ParticleInit {
                        kind: ParticleKind::Fluid,
                        x,
                        y,
                        vx: 0.0,
                        vy: 0.0,
                        rho: 1.0,
                        mass: DX * DX,
                    })
                    .expect("push");
                }
            }
        }
        let lattice = WallLattice {
            columns,
            dx: DX,
            layers: 3,
            rho0: 1.0,
            mass: DX * DX,
        };
        push_wall_particles(&mut p, &walls, &lattice).expect("rings");
        let params = FluidParams {
            rho0: 1.0,
            eta_s: 1.0,
            sound_speed: 10.0,
            eos: EquationOfState::Linear,
            body_force: [0.0, 0.0],
            kernel: Kernel::Quintic,
            h: DX,
            kappa_correction: true,
            viscous_epsilon: 0.0,
            background_pressure: 0.0,
            artificial_stress: 0.0,
            spacing: DX,
            viscosity: Default::default(),
        };
        SphSystem::new(p, walls, params, LX, StabilityGuard::default()).expect("system")
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::{circle_system, DX, R};
    use super::*;

    /// Exact signed distance of `p` from the circle at `(cx, 0)` in the unit strip.
    fn exact_d(cx: f64, p: [f64; 2]) -> f64 {
        let mut dx = p[0] - cx;
        dx -= dx.round();
        (dx * dx + p[1] * p[1]).sqrt() - R
    }

    /// The ring particles are inside the solid within the support, carry the rotation velocity
    /// of their nearest surface point, lie in the strip, and their mirror images are in the
    /// fluid at the same distance; the wall set's distances agree with the exact ones across
    /// the periodic seam.
    #[test]
    fn circle_walls_geometry() {
        for cx in [0.5, 0.05, 0.97] {
            let omega = 2.0;
            let sys = circle_system(cx, omega);
            let (p, walls) = (sys.particles(), sys.walls());
            assert!(p.len() > p.fluid_count());
            for w in p.fluid_count()..p.len() {
                let x = [p.x()[w], p.y()[w]];
                assert!((0.0..1.0).contains(&x[0]));
                let d = walls.signed_distance(0, x);
                assert!((d - exact_d(cx, x)).abs() < 1e-14);
                assert!(d < 0.0 && d > -3.0 * DX, "wall particle {w}: d = {d}");
                let m = walls.mirror(0, x);
                assert!((walls.signed_distance(0, m) + d).abs() < 1e-13);
                // Rotation velocity at the nearest surface point: magnitude ωR, tangential.
                let v = [p.vx()[w], p.vy()[w]];
                assert!(((v[0] * v[0] + v[1] * v[1]).sqrt() - omega * R).abs() < 1e-13);
                let vw = walls.velocity_near(0, x);
                assert!((vw[0] - v[0]).abs() < 1e-15 && (vw[1] - v[1]).abs() < 1e-15);
            }
        }
    }

    /// A non-horizontal plane in a periodic strip, a circle wider than the strip allows and
    /// a wall particle of a boundary that does not exist are errors, not panics.
    #[test]
    fn invalid_wall_sets_rejected() {
        let tilted = WallSet::new(vec![Plane::new([0.0, 0.0], [1.0, 1.0], [0.0, 0.0])
            .unwrap()
            .into()]);
        assert!(tilted.validate_in_strip(1.0, 0.15).is_err());
        let wide = WallSet::new(vec![crate::geometry::Circle::new([0.5, 0.0], 0.4, 0.0)
            .unwrap()
            .into()]);
        assert!(wide.validate_in_strip(1.0, 0.15).is_err());
        assert!(WallSet::new(vec![]).validate().is_err());
        let mut p = Particles::new();
        let walls = WallSet::plane_channel(0.0, 1.0, 0.0, 0.0).unwrap();
        assert!(push_wall_particles(
            &mut p,
            &tilted,
            &WallLattice {
                columns: 10,
                dx: 0.1,
                layers: 3,
                rho0: 1.0,
                mass: 0.01
            }
        )
        .is_err());
        assert!(walls.clone().with_plane_velocity(5, [1.0, 0.0]).is_err());
        assert!(walls.with_plane_velocity(1, [0.0, 1.0]).is_err());
    }

    /// The plane channel's wall rows are the former ones bit for bit: bottom rows at
    /// `y = 0 − (k + ½)Δx`, top rows at `y = 1 + (k + ½)Δx`, `x = (i + ½)Δx`, bottom first.
    #[test]
    fn plane_rows_as_before() {
        let walls = WallSet::plane_channel(0.0, 1.0, 0.0, 1.0).unwrap();
        let lattice = WallLattice {
            columns: 10,
            dx: 1.0 / 40.0,
            layers: 3,
            rho0: 1.0,
            mass: 1.0 / 1600.0,
        };
        let mut p = Particles::new();
        push_wall_particles(&mut p, &walls, &lattice).unwrap();
        let mut i = 0;
        for (kind, y0, sign, speed) in [
            (ParticleKind::Wall(0), 0.0, -1.0, 0.0),
            (ParticleKind::Wall(1), 1.0, 1.0, 1.0),
        ] {
            for k in 0..3 {
                let y: f64 = y0 + sign * (k as f64 + 0.5) * lattice.dx;
                for c in 0..10 {
                    assert_eq!(p.kind()[i], kind);
                    assert_eq!(
                        p.x()[i].to_bits(),
                        ((c as f64 + 0.5) * lattice.dx).to_bits()
                    );
                    assert_eq!(p.y()[i].to_bits(), y.to_bits());
                    assert_eq!((p.vx()[i], p.vy()[i]), (speed, 0.0));
                    i += 1;
                }
            }
        }
        assert_eq!(i, p.len());
    }

    /// The linear `τ_p` extrapolation along the local normal of a circle is exact for a
    /// uniform field and for fields linear in the normal distance `d`: every ring particle
    /// gets the field's value at its own (negative) `d`, to round-off.
    #[test]
    fn tau_extrapolation_exact_around_circle() {
        for cx in [0.5, 0.05] {
            let mut sys = circle_system(cx, 0.0);
            let n = sys.particles().fluid_count();
            let (x, y) = (sys.particles().x().to_vec(), sys.particles().y().to_vec());
            let walls = sys.walls().clone();
            let field = |d: f64| [2.5, 0.3 - 1.7 * d, -0.8 + 4.0 * d];
            {
                let (xx, xy, yy) = sys.tau_mut();
                for i in 0..n {
                    let t = field(walls.signed_distance(0, [x[i], y[i]]));
                    (xx[i], xy[i], yy[i]) = (t[0], t[1], t[2]);
                }
            }
            sys.wall_tau().expect("extrapolate");
            let p = sys.particles();
            for w in n..p.len() {
                let t = field(walls.signed_distance(0, [x[w], y[w]]));
                let got = [p.tau_xx()[w], p.tau_xy()[w], p.tau_yy()[w]];
                for c in 0..3 {
                    assert!(
                        (got[c] - t[c]).abs() < 1e-11,
                        "cx = {cx}, wall particle {w}, component {c}: {} vs {}",
                        got[c],
                        t[c]
                    );
                }
            }
        }
    }

    /// The quadratic wall-velocity extension along the local normal of a circle at rest is
    /// exact for `v = a d + b d²` (componentwise), as for a plane.
    #[test]
    fn velocity_extension_exact_around_circle() {
        let mut sys = circle_system(0.5, 0.0);
        let n = sys.particles().fluid_count();
        let walls = sys.walls().clone();
        let field = |d: f64| [0.7 * d - 2.0 * d * d, -0.3 * d + 0.5 * d * d];
        {
            let p = sys.particles_mut();
            for i in 0..n {
                let v = field(walls.signed_distance(0, [p.x()[i], p.y()[i]]));
                p.vx_mut()[i] = v[0];
                p.vy_mut()[i] = v[1];
            }
        }
        sys.refresh().expect("refresh");
        let p = sys.particles();
        let mut cells = CellList::new(1.0, sys.kernel().radius).unwrap();
        cells.build(p.x(), p.y()).unwrap();
        let mut out = Vec::new();
        extrapolate_wall_velocity(p, &cells, &walls, sys.kernel(), &mut out).unwrap();
        for w in n..p.len() {
            let want = field(walls.signed_distance(0, [p.x()[w], p.y()[w]]));
            let got = out[w - n];
            assert!(
                (got[0] - want[0]).abs() < 1e-11 && (got[1] - want[1]).abs() < 1e-11,
                "wall particle {w}: {got:?} vs {want:?}"
            );
        }
    }
}
