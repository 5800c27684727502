//! The macro scale: weakly compressible 2-D SPH for mass and momentum (METHOD.md §1.1, §4).
//!
//! Units are those of METHOD.md §1.4: channel height `L = 1`, velocity scale `U = 1`, time
//! `L/U`, reference density `ρ₀ = Re`, total viscosity `η₀ = 1`, solvent viscosity
//! `η_s = β`, stress in `η₀U/L`.
//!
//! Module map:
//!
//! | module | holds |
//! |---|---|
//! | [`kernel`] | the quintic spline and Wendland C2 kernels (2-D normalisation, `dW/dr`) |
//! | [`particles`] | structure-of-arrays particle storage, including `τ_p` and `κ = ∇vᵀ` |
//! | [`neighbors`] | the cell list (periodic in `x`, minimum image) and per-particle pair lists |
//! | [`walls`] | wall sets of any shape ([`crate::geometry::Shape`]), wall lattices, Morris artificial velocities along the local normal, the wall `τ_p` and velocity extrapolations |
//! | [`equations`] | equation of state, sound speed, continuity + momentum rates, `κ` |
//! | [`implicit`] | the implicit (backward-Euler) solvent viscosity: matrix-free BiCGSTAB / CG solve of the Morris operator with the walls' artificial velocities |
//! | [`integrator`] | time-step limits, symplectic-Euler stepping, the stability guard |
//! | [`channel`] | the periodic plane channel (Couette / Poiseuille) set-up and runner |
//! | [`cylinder`] | the confined cylinder in a periodic cell: set-up, flow-rate controller, drag and lift |
//!
//! The time step is split as METHOD.md §4.7 recommends so that the Brownian-configuration-
//! field integrator can sit inside it: [`integrator::SphSystem::step`] uses the current
//! `τ_p` arrays, advances `v, x, ρ, p`, updates the neighbour lists and recomputes `κ` at the
//! new state while keeping the previous one in the `k??_prev` arrays. The coupling then calls
//! the polymer integrator with `(κⁿ, κⁿ⁺¹)`, writes `τ_p` at the fluid particles, and calls
//! [`integrator::SphSystem::mirror_wall_tau`] before the next step.

pub mod channel;
pub mod cylinder;
pub mod equations;
pub mod implicit;
pub mod integrator;
pub mod kernel;
pub mod neighbors;
pub mod particles;
pub mod walls;

pub use channel::{
    BackgroundPressure, ChannelConfig, ChannelKind, ChannelSim, ProfileRow, BOTTOM, TOP,
};
pub use cylinder::{CylinderConfig, CylinderForces, CylinderSim};
pub use equations::BoundaryForce;
pub use equations::{EquationOfState, FluidParams};
pub use implicit::{SolveStats, Viscosity};
pub use integrator::{SphState, SphSystem, StabilityGuard, TimeStepLimits, ViscousLimit};
pub use kernel::Kernel;
pub use particles::{BoundaryId, ParticleKind, Particles};
pub use walls::WallSet;

use thiserror::Error;

/// Errors of the SPH solver. Every state-dependent failure names the step, the particle index,
/// its position and the offending quantity, so that a run can be diagnosed from the message.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SphError {
    /// A configuration value is outside its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as it appears in the configuration.
        name: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// What the admissible range is.
        reason: String,
    },
    /// A requested time step exceeds the stable limit and no override was given.
    #[error(
        "requested time step {requested:e} exceeds the stable limit {limit:e} (set by the \
         {limiting} limit); set allow_unstable_dt to override"
    )]
    TimeStepTooLarge {
        /// The requested step.
        requested: f64,
        /// The smallest of the stability limits.
        limit: f64,
        /// Which limit is the smallest (`"CFL"`, `"viscous"` or `"body force"`).
        limiting: &'static str,
    },
    /// The periodic box is too narrow for the minimum-image convention.
    #[error(
        "periodic box width {lx} is less than twice the interaction radius {radius}: the \
         minimum-image convention would miss pairs"
    )]
    BoxTooNarrow {
        /// Box width in `x`.
        lx: f64,
        /// Interaction (kernel support) radius.
        radius: f64,
    },
    /// The particle arrays do not describe a valid set (length mismatch, ordering).
    #[error("inconsistent particle data: {0}")]
    InconsistentParticles(String),
    /// A particle lies outside the periodic strip `[0, lx)` or has a non-finite coordinate
    /// when the cell list is built.
    #[error(
        "particle {index} at ({x}, {y}) is outside the periodic strip [0, {lx}) or not finite"
    )]
    OutOfDomain {
        /// Particle index.
        index: usize,
        /// Its `x`.
        x: f64,
        /// Its `y`.
        y: f64,
        /// Strip width.
        lx: f64,
    },
    /// A state variable became NaN or infinite.
    #[error("step {step}: particle {index} at ({x}, {y}) has non-finite {quantity} = {value}")]
    NonFinite {
        /// Step number at which the check failed (1 = after the first step).
        step: u64,
        /// Particle index.
        index: usize,
        /// Its `x` (may itself be non-finite).
        x: f64,
        /// Its `y`.
        y: f64,
        /// Name of the quantity (`"x"`, `"vy"`, `"rho"`, `"kappa_xy"`, ...).
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The density left the weakly compressible band `|ρ/ρ₀ − 1| ≤ limit`.
    #[error(
        "step {step}: particle {index} at ({x:.6}, {y:.6}): density deviation \
         rho/rho0 - 1 = {deviation:.4e} exceeds the limit {limit}"
    )]
    DensityDeviation {
        /// Step number.
        step: u64,
        /// Particle index.
        index: usize,
        /// Its `x`.
        x: f64,
        /// Its `y`.
        y: f64,
        /// `ρ/ρ₀ − 1`.
        deviation: f64,
        /// The configured bound.
        limit: f64,
    },
    /// The first-order gradient-correction matrix `Σ V_b (x_b − x_a) ⊗ ∇_a W_ab` of a fluid
    /// particle is singular (too few or collinear neighbours).
    #[error(
        "step {step}: particle {index} at ({x}, {y}): gradient-correction matrix is singular \
         (normalised determinant 4 det M/(tr M)^2 = {det:e}); too few or collinear neighbours"
    )]
    SingularCorrection {
        /// Step number.
        step: u64,
        /// Particle index.
        index: usize,
        /// Its `x`.
        x: f64,
        /// Its `y`.
        y: f64,
        /// The normalised determinant `4 det M/(tr M)²` found (1 for `M ∝ I`).
        det: f64,
    },
    /// No fluid particle lies within the search radius of a wall particle's mirror image.
    #[error(
        "wall particle {index} at ({x}, {y}): no fluid particle within {radius} of its mirror \
         image ({mx}, {my})"
    )]
    NoMirrorParticle {
        /// Wall particle index.
        index: usize,
        /// Its `x`.
        x: f64,
        /// Its `y`.
        y: f64,
        /// Mirror-image `x`.
        mx: f64,
        /// Mirror-image `y`.
        my: f64,
        /// Search radius used.
        radius: f64,
    },
    /// The implicit viscous solve ([`implicit`]) did not reach its tolerance.
    #[error(
        "step {step}: the implicit viscous solve did not converge: relative residual \
         {residual:e} after {iterations} iterations, tolerance {tolerance:e} (raise \
         viscous_tolerance or reduce dt)"
    )]
    ViscousSolve {
        /// Step number (the step being taken).
        step: u64,
        /// Krylov iterations done.
        iterations: usize,
        /// Relative residual `‖b − A x‖/‖b‖` reached.
        residual: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
    /// A boundary shape is invalid.
    #[error(transparent)]
    Geometry(#[from] crate::geometry::GeometryError),
}

/// Shorthand used by the validation helpers.
pub(crate) fn invalid(name: &'static str, value: impl std::fmt::Display, reason: &str) -> SphError {
    SphError::InvalidParameter {
        name,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}
