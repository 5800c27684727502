//! Closed-form and series reference solutions used to verify the solver.
//!
//! Everything here is deterministic and independent of the SPH / BCF machinery:
//!
//! * [`rouse`] — Hookean (Rouse) chain spectrum and exact homogeneous start-up
//!   moments (METHOD.md §1.3, §7.1, §7.2);
//! * [`oldroyd_couette`] — start-up plane Couette of a multi-mode Oldroyd-B
//!   fluid by a Fourier series with exact per-mode matrix exponentials (§7.4);
//! * [`waters_king`] — start-up plane Poiseuille of Oldroyd-B, Waters & King
//!   (1970) series (§7.5);
//! * [`fene_equilibrium`] — FENE spring equilibrium distribution and moments
//!   (§2.2 rule 6, §3.3, §7.1);
//! * `newtonian` — Newtonian start-up series (owned by the SPH work);
//! * [`stokes_mode`] — the slowest even decaying Stokes eigenmode of the periodic channel
//!   (root finder, velocity, pressure, decay rate).

pub mod fene_equilibrium;
pub mod newtonian;
pub mod oldroyd_couette;
pub mod rouse;
pub mod stokes_mode;
pub mod waters_king;
