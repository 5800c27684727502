//! The micro scale: Brownian configuration fields of free-draining bead-spring chains.
//!
//! Usable on its own for homogeneous flows (no SPH). Dimensionless throughout: time in
//! λ_H = ζ/4H, connector lengths in √(kT/H), stress in n k T, velocity gradient κ̂ = λ_H κ.

pub mod chain;
pub mod control;
pub mod error;
pub mod fene;
pub mod fields;
pub mod integrator;
pub mod noise;
pub mod normal;
pub mod observables;
pub mod params;
pub mod snapshot;
pub mod spring;

pub use chain::Chain;
pub use control::{Coefficient, ControlVariate, RouseMoments, VarianceReduction};
pub use error::PolymerError;
pub use fields::ConfigFields;
pub use integrator::{ChainIntegrator, Mat3, Scheme, Scratch, StepContext, SweepStats, ZERO3};
pub use noise::NoiseTable;
pub use params::{PolymerModel, PolymerParams, StressScale};
pub use spring::Spring;
