//! Typed errors of the polymer core. Each names where it happened and what to change.

use thiserror::Error;

/// A failure of the chain integrator. `step` is the time-step index (0-based), `point` the
/// material point (SPH particle or 0 for a homogeneous flow), `field` the configuration
/// field, `spring` the connector (0-based).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolymerError {
    /// The semi-implicit corrector hit its sweep cap.
    #[error(
        "semi-implicit corrector did not converge at step {step}, point {point}, field {field}: \
         residual {residual:.3e} after {sweeps} sweeps (tolerance {tol:.1e}); reduce dt or raise \
         [polymer] max_sweeps"
    )]
    NotConverged {
        step: u64,
        point: usize,
        field: usize,
        sweeps: u32,
        residual: f64,
        tol: f64,
    },
    /// Explicit Euler pushed a FENE spring to or past its maximum extension √b.
    #[error(
        "Euler-Maruyama over-extended a FENE spring at step {step}: point {point}, field {field}, \
         spring {spring}, |Q|/sqrt(b) = {ratio:.6} (must stay < 1); use integrator = \
         \"semi_implicit\" or \"trapezoidal\", or a smaller dt"
    )]
    OverExtended {
        step: u64,
        point: usize,
        field: usize,
        spring: usize,
        ratio: f64,
    },
    /// A connector became non-finite (e.g. an unbounded Hookean chain in strong extension).
    #[error(
        "non-finite or overflowing connector at step {step}: point {point}, field {field}, spring \
         {spring} (|Q| = {magnitude:e}); Hookean springs are unbounded above the coil-stretch \
         transition: use FENE springs, a lower rate, or a shorter run"
    )]
    NonFinite {
        step: u64,
        point: usize,
        field: usize,
        spring: usize,
        magnitude: f64,
    },
    /// The implicit flow term of the corrector is singular for this step size.
    #[error(
        "semi-implicit flow term is singular at step {step}, point {point}: (dt/2)·max Re eig(κ) = \
         {eig:.4} ≥ 1 + c = {limit:.4}; reduce dt below {dt_max:.3e} (λ_H units)"
    )]
    SingularFlowTerm {
        step: u64,
        point: usize,
        eig: f64,
        limit: f64,
        dt_max: f64,
    },
}

impl PolymerError {
    /// The material point (SPH particle or grid cell) at which the step failed.
    pub fn point(&self) -> usize {
        match self {
            PolymerError::NotConverged { point, .. }
            | PolymerError::OverExtended { point, .. }
            | PolymerError::NonFinite { point, .. }
            | PolymerError::SingularFlowTerm { point, .. } => *point,
        }
    }
}
