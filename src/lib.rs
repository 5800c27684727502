//! # chainsph
//!
//! Multiscale simulation of transient viscoelastic flow (Xu & Yu 2016, JNNFM 229:27–42):
//! weakly compressible SPH carries mass and momentum, and the polymer stress at every SPH
//! particle comes from Brownian configuration fields (BCF) of free-draining bead-spring
//! chains (Hookean or FENE springs, M beads), with no closed-form constitutive equation.
//!
//! ## Units
//! * Polymer core (`polymer`, homogeneous scenes): time in λ_H = ζ/4H, connector length in
//!   √(kT/H), stress in n k T, velocity gradient κ̂ = λ_H κ.
//! * Channel scenes: length in the channel height L, velocity in U, time in L/U, stress in
//!   η₀U/L; Re = ρUL/η₀, Wi = λ_H U/L, β = η_s/η₀.
//!
//! ## Modules
//! * [`polymer`]: springs, Rouse chains, integrators, configuration fields, observables.
//! * [`scene`]: scene files (TOML): validation and the drivers.
//! * [`run`]: stop requests, progress, summaries, run errors.
//! * [`output`]: CSV at fixed significant figures.

// Index loops over vector components and springs mirror the formulas they implement
// (Γᵢ, (A F)ᵢ, tensor components); iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod analytic;
pub mod channel1d;
pub mod coupling;
pub mod output;
pub mod polymer;
pub mod report;
pub mod run;
pub mod scene;
pub mod sph;
pub mod stats;
pub mod verify;
