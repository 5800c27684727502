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
//! ## Modules and layers
//!
//! Data flows one way: scene file → validated parameters → a solver → output files. Each
//! layer imports only the layers below it (checked by `grep -rn "use crate::\(scene\|run\|
//! output\|verify\|report\)"` over the physics modules, which must find nothing).
//!
//! | layer | module | what lives there |
//! | --- | --- | --- |
//! | 1 ground | [`analytic`] | closed-form and series references (Rouse spectrum λ_k, C, Oldroyd-B Couette, Waters–King, FENE equilibrium) |
//! | 1 ground | [`stats`] | means, standard errors, fits, Student-t factors |
//! | 2 physics | [`polymer`] | springs, Rouse chains, chain integrators, configuration fields, noise, observables, control variates, [`polymer::PolymerParams`] |
//! | 2 physics | [`geometry`] | boundary shapes (plane, circle): signed distance, normal, nearest point, mirror, wall velocity, the circle's ring lattice; below `sph`, imports nothing of the crate |
//! | 2 physics | [`sph`] | kernels, neighbour lists, WCSPH equations, walls, the channel set-up ([`sph::ChannelKind`]) |
//! | 3 coupling | [`coupling`] | polymer fields at every material point, advanced with the local κ, giving τ_p in flow units |
//! | 3 coupling | [`channel1d`] | the 1-D finite-difference channel reference solver |
//! | 4 parameters | [`scene`] | TOML scene files: parse, validate (every message names key, value, range), the physics fingerprint |
//! | 5 output | [`output`] | CSV at fixed significant figures, VTU, the checkpoint envelope, figure/table specifications and PNG rendering |
//! | 6 drivers | [`run`] | the one run loop ([`run::driver`]: output schedule, observers — CSV tables, in-memory collector, VTU, stability monitor — checkpoint/resume, stop requests, progress) used by the homogeneous and channel drivers; `--check`; run errors |
//! | 7 verification | [`verify`], [`report`] | the verification cases and the report that renders them |
//! | 8 CLI | `main.rs` | the `chainsph` command line (anyhow only here) |
//!
//! Within a layer modules may use each other (`channel1d` uses `coupling`); no module uses
//! one of a higher layer.

// Index loops over vector components and springs mirror the formulas they implement
// (Γᵢ, (A F)ᵢ, tensor components); iterator rewrites would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod analytic;
pub mod channel1d;
pub mod coupling;
pub mod geometry;
pub mod output;
pub mod parallel;
pub mod polymer;
pub mod report;
pub mod run;
pub mod scene;
pub mod sph;
pub mod stats;
pub mod verify;
