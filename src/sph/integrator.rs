//! Time marching, time-step limits and the stability guard (METHOD.md §4.5, §4.7).
//!
//! **Scheme: symplectic Euler (kick–drift)**, METHOD.md §4.7 option 1:
//!
//! `vⁿ⁺¹ = vⁿ + Δt aⁿ`, `xⁿ⁺¹ = xⁿ + Δt vⁿ⁺¹`, `ρⁿ⁺¹ = ρⁿ + Δt (dρ/dt)ⁿ`, `pⁿ⁺¹ = p(ρⁿ⁺¹)`,
//!
//! with `aⁿ, (dρ/dt)ⁿ` from the state at `tⁿ` (including `τ_pⁿ`). Wall particles translate
//! with their wall speed (plane walls; the particles of a circle stay in place). Why this scheme: every force evaluation needs only the state at one
//! time level, so the polymer stress enters once per step, exactly where the configuration-field
//! update of METHOD.md §4.7 produces it; one neighbour build per step serves both `κⁿ⁺¹` and the
//! next step's rates; and since the viscous limit `Δt ∝ h²` is far below the inertial time
//! scales in the low-Re channel, the first-order time error (`O(Δt)`, `Δt ≈ 10⁻⁴`) is far below
//! the spatial error. A KDK variant would need the viscous rate (which depends on `v`) at the
//! half step and gains nothing here.
//!
//! **Order inside [`SphSystem::step`]** (the split METHOD.md §4.7 needs):
//!
//! 1. rates from the current state and the current `τ_p` arrays;
//! 2. kick, drift, density and pressure update; `t ← t + Δt`;
//! 3. stability guard on `x, y, v, ρ, p` (non-finite values; `|ρ/ρ₀ − 1|` bound);
//! 4. update the neighbour lists at `xⁿ⁺¹` (Verlet candidates reused while every particle has
//!    moved less than half the skin, [`VERLET_SKIN`]; pairs and kernel gradients recomputed);
//! 5. `κ_prev ← κⁿ`, then `κⁿ⁺¹` from `vⁿ⁺¹` at `xⁿ⁺¹`; guard on `κ`.
//!
//! The coupling then advances the configuration fields with `(κ_prev, κ)`, writes `τ_pⁿ⁺¹` at
//! the fluid particles and calls [`SphSystem::mirror_wall_tau`]; the next `step` uses them.
//!
//! **Implicit solvent viscosity** ([`crate::sph::Viscosity::Implicit`], [`crate::sph::implicit`]):
//! step 2 becomes kick without the Morris term (`v*`), the backward-Euler solve
//! `(I − Δt L) vⁿ⁺¹ = v* + Δt c` at the current positions, then drift, density and pressure
//! with `vⁿ⁺¹`; the explicit path is unchanged (bit for bit). The time-step limits then
//! report the viscous limit without binding it ([`TimeStepLimits::with_implicit_solvent`]).
//!
//! **Time-step limits** (METHOD.md §4.5): `Δt_CFL = 0.25 h/c`, `Δt_visc = 0.125 h² ρ₀/η_v`,
//! `Δt_f = 0.25 √(h/|f|)`, with `h` the kernel's smoothing length (`Δx` quintic, `1.5Δx`
//! Wendland C2; the Wendland runs of the verification suite are stable at its 2.25× larger
//! viscous step). The viscosity `η_v` of the viscous limit is chosen by [`ViscousLimit`]: the
//! total `η₀` (METHOD.md §4.5, the default), or the solvent's `η_s` plus what the polymer stress
//! can add viscously within one polymer step (see [`ViscousLimit::Solvent`] for why that is the
//! stiff part of the explicit scheme when `Δt_Q ≪ λ`).
//!
//! **Parallelism.** The per-particle loops (neighbour update, rates, `κ`) are gathers over
//! particles, run on the rayon pool when there are at least
//! `PAR_MIN_PARTICLES` (128, `neighbors.rs`) particles and more than one thread; each
//! particle's sums run sequentially over its pairs in ascending neighbour index, so results
//! are bit-identical for any thread count. `κ` is computed inside the pair refresh
//! ([`NeighborList::update_with`]), one sweep over the pair storage instead of two. The
//! `O(N)` loops (kick–drift, packing the neighbour data, the guards, the Verlet displacement
//! check, copying `κ`) run in tasks of `PAR_MIN_CHUNK` (1024) particles from 4096 particles
//! on: at 22 500 particles they were 8 % of the one-thread step, enough to hold two threads
//! to 1.85× by themselves. The guards scan in parallel for any failure and then find the
//! lowest failing index serially, so their errors do not depend on the thread count.

use super::equations::{
    boundary_forces, compute_rates, finish_gradient, gradient_pass, max_principal_stress,
    BackgroundPressure, BoundaryForce, FluidParams, GradientScratch, Rate, Rates,
};
use super::implicit::{SolveInput, SolveStats, Viscosity, ViscousSolver};
use super::kernel::KernelEval;
use super::neighbors::{use_parallel_min, CellList, NeighborList, PAR_MIN_CHUNK};
use super::particles::{ParticleKind, Particles};
use super::walls::{
    extrapolate_wall_pressure, extrapolate_wall_tau, extrapolate_wall_velocity, mirror_wall_tau,
    WallPressureRule, WallSet, WallTauRule, WallVelocityRule,
};
use super::SphError;
use rayon::prelude::*;

/// The stability limits on `Δt` and the chosen step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStepLimits {
    /// Smoothing length `h` used in the limits.
    pub h: f64,
    /// Sound speed `c`.
    pub sound_speed: f64,
    /// `0.25 h/c`.
    pub cfl: f64,
    /// `0.125 h² ρ₀/η_v` ([`ViscousLimit`]: `η_v = η₀`, or the solvent rule).
    pub viscous: f64,
    /// The viscosity `η_v` in the viscous limit (units of `η₀`).
    pub viscous_viscosity: f64,
    /// `0.25 √(h/|f|)`; infinite without body force.
    pub body_force: f64,
    /// The solvent viscosity is implicit ([`crate::sph::Viscosity::Implicit`]): `viscous` is
    /// reported but not binding; `explicit_viscous` takes its place.
    pub implicit_viscosity: bool,
    /// With implicit solvent viscosity, the limit of what stays explicit, the polymer's
    /// viscous response (see [`TimeStepLimits::with_implicit_solvent`]); infinite for a
    /// Newtonian fluid, and equal to `viscous` when the viscosity is explicit.
    pub explicit_viscous: f64,
    /// The step in use: the smallest limit unless a step was requested.
    pub dt: f64,
}

/// Which viscosity bounds the explicit viscous step `Δt_visc = 0.125 h² ρ₀/η_v`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ViscousLimit {
    /// `η_v = η₀`, the total viscosity (METHOD.md §4.5: "the polymer term is explicit too").
    /// Safe whatever the polymer's time scales; the default.
    #[default]
    Total,
    /// `η_v = min(η₀, η_s + G Δt_Q)`, `Δt_Q = n Δt` the polymer step (`n` substeps) and `G` the
    /// polymer's instantaneous shear modulus (`G_p (M − 1)` for `M − 1` springs near
    /// equilibrium), solved for `Δt`: `η_s Δt + G n Δt² = 0.125 h² ρ₀`.
    ///
    /// Why: the solvent stress is explicit and diffusive, so its grid-scale modes decay at
    /// `η_s k²/ρ₀` and set the classical limit with `η_s`. The polymer stress is not a viscosity
    /// on the scale of one step: over a polymer step it grows by `G Δt_Q κ` (the fields' affine
    /// stretch) and relaxes only on `λ ≫ Δt_Q`, so at grid scale it is an elastic coupling whose
    /// mode decays at `~G/η_s`, far below `1/Δt` (linear analysis of `ρ u_t = η_s u_yy + τ_y`,
    /// `λ τ_t + τ = η_p u_y`: roots `−η_s k²/ρ₀` and `−(1/λ + G/η_s)` for `η_s k ≫ √(ρ₀G)`). The
    /// term `G Δt_Q` is the stress the polymer can add per unit `κ` within one polymer step,
    /// treated as an explicit viscosity; it tends to `η_p` as `Δt_Q → λ`, and the cap `η₀`
    /// restores the total rule there. Measured (2026-12-15, start-up Couette, Hookean
    /// dumbbells, (Re, Wi, β) = (0.1, 1, 0.1), 20 across, N_f = 1000, `Δt_Q = 3·10⁻⁴`): stable to
    /// t = 5 with `Δt` 3.0·10⁻⁴ (9.6× the total rule's 3.125·10⁻⁵); u at the probes differs from
    /// the total rule's run by ≤ 1.3·10⁻³ U (at t ≤ 0.1; the statistical and spatial error
    /// against the Oldroyd-B series is 1.3·10⁻² at this N_f and resolution). Strongly
    /// stretched FENE chains respond more stiffly than `G_p (M − 1)`; the stability monitor
    /// of the channel driver stops such a run with a diagnosis.
    Solvent {
        /// Solvent viscosity `η_s` (units of `η₀`; must be positive).
        eta_s: f64,
        /// Instantaneous polymer modulus `G` (units of `η₀U/L`; 0 without polymer).
        modulus: f64,
        /// Flow steps per polymer step, `n ≥ 1`.
        substeps: usize,
    },
}

impl ViscousLimit {
    /// The viscous limit `Δt` for `V = 0.125 h² ρ₀` and total viscosity `eta0`, with the
    /// viscosity it used.
    fn step(&self, v: f64, eta0: f64) -> Result<(f64, f64), SphError> {
        match *self {
            ViscousLimit::Total => Ok((v / eta0, eta0)),
            ViscousLimit::Solvent {
                eta_s,
                modulus,
                substeps,
            } => {
                if !(eta_s.is_finite() && eta_s > 0.0) {
                    return Err(super::invalid(
                        "eta_s",
                        eta_s,
                        "must be positive for the solvent viscous limit (β > 0)",
                    ));
                }
                if !(modulus.is_finite() && modulus >= 0.0) {
                    return Err(super::invalid(
                        "polymer modulus",
                        modulus,
                        "must be finite and non-negative",
                    ));
                }
                let a = modulus * substeps.max(1) as f64;
                // η_s Δt + a Δt² = V (the positive root, written to avoid cancellation).
                let dt = 2.0 * v / (eta_s + (eta_s * eta_s + 4.0 * a * v).sqrt());
                let eta_v = (eta_s + a * dt).min(eta0);
                Ok((v / eta_v, eta_v))
            }
        }
    }
}

impl TimeStepLimits {
    /// Compute the three limits for smoothing length `h`, sound speed `c`, reference density
    /// `rho0`, total viscosity `eta0` and body-force magnitude `f`, with the total viscosity
    /// in the viscous limit ([`ViscousLimit::Total`]); `dt` is set to the smallest.
    pub fn new(h: f64, c: f64, rho0: f64, eta0: f64, f: f64) -> Result<Self, SphError> {
        Self::with_viscous_limit(h, c, rho0, eta0, f, &ViscousLimit::Total)
    }

    /// As [`TimeStepLimits::new`] with the viscous limit chosen by `rule`.
    pub fn with_viscous_limit(
        h: f64,
        c: f64,
        rho0: f64,
        eta0: f64,
        f: f64,
        rule: &ViscousLimit,
    ) -> Result<Self, SphError> {
        for (name, v) in [("h", h), ("sound_speed", c), ("rho0", rho0), ("eta0", eta0)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(super::invalid(name, v, "must be positive and finite"));
            }
        }
        if !(f.is_finite() && f >= 0.0) {
            return Err(super::invalid(
                "body_force",
                f,
                "magnitude must be finite and non-negative",
            ));
        }
        let body_force = if f > 0.0 {
            0.25 * (h / f).sqrt()
        } else {
            f64::INFINITY
        };
        let (viscous, viscous_viscosity) = rule.step(0.125 * h * h * rho0, eta0)?;
        let mut l = TimeStepLimits {
            h,
            sound_speed: c,
            cfl: 0.25 * h / c,
            viscous,
            viscous_viscosity,
            body_force,
            implicit_viscosity: false,
            explicit_viscous: viscous,
            dt: 0.0,
        };
        l.dt = l.stable();
        Ok(l)
    }

    /// These limits with the solvent viscosity `eta_s` integrated implicitly
    /// ([`crate::sph::implicit`]): the viscous limit `viscous` is kept for the report, and
    /// what stays explicit is the polymer's viscous response, bounded like the explicit rule
    /// with the solvent removed: `Δt = 0.125 h²ρ₀/(η₀ − η_s)` for [`ViscousLimit::Total`]
    /// (the polymer viscosity), and `G n Δt² = 0.125 h²ρ₀` for [`ViscousLimit::Solvent`]
    /// (its `η_s Δt` term gone). Both are infinite for a Newtonian fluid, so `Δt` is then set
    /// by the CFL and body-force limits alone. `dt` is reset to the new smallest limit.
    pub fn with_implicit_solvent(mut self, eta_s: f64, rule: &ViscousLimit) -> Self {
        let v = self.viscous * self.viscous_viscosity;
        self.explicit_viscous = match *rule {
            ViscousLimit::Total => {
                let eta_p = self.viscous_viscosity - eta_s;
                if eta_p > 0.0 {
                    v / eta_p
                } else {
                    f64::INFINITY
                }
            }
            ViscousLimit::Solvent {
                modulus, substeps, ..
            } => {
                let a = modulus * substeps.max(1) as f64;
                if a > 0.0 {
                    (v / a).sqrt()
                } else {
                    f64::INFINITY
                }
            }
        };
        self.implicit_viscosity = true;
        self.dt = self.stable();
        self
    }

    /// The smallest of the binding limits (CFL, body force, and the viscous limit or, with
    /// implicit viscosity, the explicit polymer remainder).
    pub fn stable(&self) -> f64 {
        let visc = if self.implicit_viscosity {
            self.explicit_viscous
        } else {
            self.viscous
        };
        self.cfl.min(visc).min(self.body_force)
    }

    /// Name of the smallest limit: `"CFL"`, `"viscous"` (with implicit viscosity: `"polymer
    /// viscous"`) or `"body force"`.
    pub fn limiting(&self) -> &'static str {
        let s = self.stable();
        if s == self.cfl {
            "CFL"
        } else if self.implicit_viscosity && s == self.explicit_viscous {
            "polymer viscous"
        } else if !self.implicit_viscosity && s == self.viscous {
            "viscous"
        } else {
            "body force"
        }
    }

    /// Apply a requested step: `None` keeps the stable step; a smaller request is used as is;
    /// a larger one is an error unless `allow_unstable`, in which case it is used and a warning
    /// is returned for the caller to print.
    pub fn with_requested(
        mut self,
        requested: Option<f64>,
        allow_unstable: bool,
    ) -> Result<(Self, Option<String>), SphError> {
        let Some(dt) = requested else {
            self.dt = self.stable();
            return Ok((self, None));
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(super::invalid("dt", dt, "must be positive and finite"));
        }
        let limit = self.stable();
        let mut warning = None;
        if dt > limit {
            if !allow_unstable {
                return Err(SphError::TimeStepTooLarge {
                    requested: dt,
                    limit,
                    limiting: self.limiting(),
                });
            }
            warning = Some(format!(
                "warning: time step {dt:e} exceeds the stable limit {limit:e} ({} limit; CFL \
                 {:e}, viscous {:e}, body force {:e}); the run may blow up",
                self.limiting(),
                self.cfl,
                self.viscous,
                self.body_force
            ));
        }
        self.dt = dt;
        Ok((self, warning))
    }
}

/// The post-step checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityGuard {
    /// Bound on `|ρ/ρ₀ − 1|` at any particle (default 0.05).
    pub density_error_limit: f64,
}

impl Default for StabilityGuard {
    fn default() -> Self {
        StabilityGuard {
            density_error_limit: 0.05,
        }
    }
}

impl StabilityGuard {
    /// Check `x, y, vx, vy, ρ, p` for non-finite values and `|ρ/ρ₀ − 1|` against the bound, at
    /// every particle; report the lowest offending index.
    pub fn check_state(&self, p: &Particles, rho0: f64, step: u64) -> Result<(), SphError> {
        // A parallel scan for any failure; the error (lowest index) from the serial scan below.
        let limit = self.density_error_limit;
        let bad = |i: usize| {
            !(p.x[i].is_finite()
                && p.y[i].is_finite()
                && p.vx[i].is_finite()
                && p.vy[i].is_finite()
                && p.rho[i].is_finite()
                && p.p[i].is_finite())
                || (p.rho[i] / rho0 - 1.0).abs() > limit
        };
        if !any_particle(p.len(), bad) {
            return Ok(());
        }
        for i in 0..p.len() {
            let fields: [(&'static str, f64); 6] = [
                ("x", p.x[i]),
                ("y", p.y[i]),
                ("vx", p.vx[i]),
                ("vy", p.vy[i]),
                ("rho", p.rho[i]),
                ("p", p.p[i]),
            ];
            for (quantity, value) in fields {
                if !value.is_finite() {
                    return Err(SphError::NonFinite {
                        step,
                        index: i,
                        x: p.x[i],
                        y: p.y[i],
                        quantity,
                        value,
                    });
                }
            }
            let deviation = p.rho[i] / rho0 - 1.0;
            if deviation.abs() > self.density_error_limit {
                return Err(SphError::DensityDeviation {
                    step,
                    index: i,
                    x: p.x[i],
                    y: p.y[i],
                    deviation,
                    limit: self.density_error_limit,
                });
            }
        }
        Ok(())
    }

    /// Check `κ` at the fluid particles for non-finite values.
    pub fn check_kappa(&self, p: &Particles, step: u64) -> Result<(), SphError> {
        let bad = |i: usize| {
            !(p.kxx[i].is_finite()
                && p.kxy[i].is_finite()
                && p.kyx[i].is_finite()
                && p.kyy[i].is_finite())
        };
        if !any_particle(p.fluid_count(), bad) {
            return Ok(());
        }
        for i in 0..p.fluid_count() {
            let fields: [(&'static str, f64); 4] = [
                ("kappa_xx", p.kxx[i]),
                ("kappa_xy", p.kxy[i]),
                ("kappa_yx", p.kyx[i]),
                ("kappa_yy", p.kyy[i]),
            ];
            for (quantity, value) in fields {
                if !value.is_finite() {
                    return Err(SphError::NonFinite {
                        step,
                        index: i,
                        x: p.x[i],
                        y: p.y[i],
                        quantity,
                        value,
                    });
                }
            }
        }
        Ok(())
    }
}

/// True if `bad(i)` for some `i < n` (a parallel scan when worthwhile; the guards then find
/// the lowest such index serially, so their errors do not depend on the thread count).
fn any_particle(n: usize, bad: impl Fn(usize) -> bool + Sync + Send) -> bool {
    if use_parallel_min(n, PAR_MIN_CHUNK) {
        (0..n).into_par_iter().with_min_len(PAR_MIN_CHUNK).any(bad)
    } else {
        (0..n).any(bad)
    }
}

/// Wrap `x` into `[0, lx)`; NaN stays NaN (the guard reports it).
#[inline(always)]
fn wrap(x: f64, lx: f64) -> f64 {
    let mut x = x;
    if x >= lx {
        x -= lx;
    } else if x < 0.0 {
        x += lx;
    }
    if !(x >= 0.0 && x < lx) && x.is_finite() {
        x = x.rem_euclid(lx);
        if x >= lx {
            x = 0.0;
        }
    }
    x
}

/// Read-only view of `κ` at the fluid particles (`κ_{αβ} = ∂v_α/∂x_β`), current and previous.
#[derive(Clone, Copy, Debug)]
pub struct KappaView<'a> {
    /// `κ_xx`, current.
    pub xx: &'a [f64],
    /// `κ_xy`, current.
    pub xy: &'a [f64],
    /// `κ_yx`, current.
    pub yx: &'a [f64],
    /// `κ_yy`, current.
    pub yy: &'a [f64],
    /// `κ_xx` before the last step.
    pub xx_prev: &'a [f64],
    /// `κ_xy` before the last step.
    pub xy_prev: &'a [f64],
    /// `κ_yx` before the last step.
    pub yx_prev: &'a [f64],
    /// `κ_yy` before the last step.
    pub yy_prev: &'a [f64],
}

/// Mutable view of `τ_p` at the fluid particles.
#[derive(Debug)]
pub struct TauViewMut<'a> {
    /// `τ_xx`.
    pub xx: &'a mut [f64],
    /// `τ_xy`.
    pub xy: &'a mut [f64],
    /// `τ_yy`.
    pub yy: &'a mut [f64],
}

/// One particle's data in [`SphSystem::kick_drift`].
type KickItem<'a> = (
    ((&'a Rate, &'a ParticleKind), (&'a mut f64, &'a mut f64)),
    ((&'a mut f64, &'a mut f64), (&'a mut f64, &'a mut f64)),
);

/// Verlet skin as a fraction of the kernel support: candidates are kept within `1.1 r_c` and
/// rebuilt once a particle has moved `0.05 r_c` (every ~6 steps at the CFL limit with `U = 1`,
/// `c = 10`; every ~50 at the viscous limit of `Re = 1`, 40 across). Reduced where the strip
/// is too narrow for it (see [`SphSystem::new`]).
pub const VERLET_SKIN: f64 = 0.1;

/// A complete SPH state with its neighbour data: particles, walls, parameters, cell and pair
/// lists, scratch arrays, time and step counter. See the module documentation for
/// [`SphSystem::step`].
#[derive(Clone, Debug)]
pub struct SphSystem {
    particles: Particles,
    walls: WallSet,
    /// Per boundary: its wall particles are carried by their velocity (planes) or stay in
    /// place (circles), [`crate::geometry::Shape::particles_translate`].
    wall_translates: Vec<bool>,
    params: FluidParams,
    kernel: KernelEval,
    guard: StabilityGuard,
    cells: CellList,
    mirror_cells: CellList,
    /// The wall particles' extended velocities (quadratic rule), for `κ` and the viscous term.
    wall_velocity: Vec<[f64; 2]>,
    /// `wall_velocity` was computed from the current positions and velocities (by the `κ`
    /// update at the end of the last step), so the next step's viscous term can reuse it:
    /// the fit is a function of `x, y, v` alone. Cleared by anything that moves particles or
    /// changes velocities (`kick_drift`, `particles_mut`, `restore`).
    wall_velocity_fresh: bool,
    neighbors: NeighborList,
    rates: Rates,
    gradient: GradientScratch,
    /// Scratch and counters of the implicit viscous solve (unused when explicit).
    viscous: ViscousSolver,
    lx: f64,
    time: f64,
    steps: u64,
    /// Coefficient `A` of the particle shifting (0: off; [`SphSystem::set_shifting`]).
    shifting: f64,
    /// Scratch: the shifting displacements of the fluid particles.
    shift: Vec<[f64; 2]>,
}

impl SphSystem {
    /// Assemble a system on the strip `[0, lx)` (periodic in `x`). Builds the neighbour lists
    /// and `κ` at the initial state (and sets `κ_prev = κ`), and runs the guard on it.
    ///
    /// Fails on invalid parameters, on particles outside the strip, on a strip narrower than
    /// twice the kernel support, or on a degenerate initial state.
    pub fn new(
        particles: Particles,
        mut walls: WallSet,
        params: FluidParams,
        lx: f64,
        guard: StabilityGuard,
    ) -> Result<Self, SphError> {
        params.validate()?;
        walls.validate()?;
        if !(guard.density_error_limit.is_finite() && guard.density_error_limit > 0.0) {
            return Err(super::invalid(
                "density_error_limit",
                guard.density_error_limit,
                "must be positive and finite",
            ));
        }
        let kernel = KernelEval::new(params.kernel, params.h);
        walls.validate_in_strip(lx, kernel.radius)?;
        walls.set_period(lx);
        if let Some(i) = (0..particles.len()).find(|&i| match particles.kind[i] {
            ParticleKind::Fluid => false,
            ParticleKind::Wall(id) => id as usize >= walls.boundaries.len(),
        }) {
            return Err(SphError::InconsistentParticles(format!(
                "wall particle {i} belongs to boundary {:?}, but the wall set has {} boundaries",
                particles.kind[i].boundary(),
                walls.boundaries.len()
            )));
        }
        let wall_translates = walls
            .boundaries
            .iter()
            .map(|s| s.particles_translate())
            .collect();
        // The skin is limited so that the search radius still obeys the minimum image
        // (`lx ≥ 2 (r_c + skin)`); in the narrowest admissible strip it is zero.
        let skin = (VERLET_SKIN * kernel.radius)
            .min(0.5 * lx - kernel.radius)
            .max(0.0);
        let neighbors = NeighborList::new(kernel.radius, skin)?;
        let cells = CellList::new(lx, neighbors.search_radius())?;
        let mirror_cells = CellList::new(lx, kernel.radius)?;
        let n = particles.len();
        let mut sys = SphSystem {
            particles,
            walls,
            wall_translates,
            params,
            kernel,
            guard,
            cells,
            mirror_cells,
            wall_velocity: Vec::new(),
            wall_velocity_fresh: false,
            neighbors,
            rates: Rates::new(),
            gradient: GradientScratch::default(),
            viscous: ViscousSolver::default(),
            lx,
            time: 0.0,
            steps: 0,
            shifting: 0.0,
            shift: Vec::new(),
        };
        for i in 0..n {
            let rho = sys.particles.rho[i];
            sys.particles.p[i] = sys.params.pressure(rho);
        }
        sys.guard.check_state(&sys.particles, sys.params.rho0, 0)?;
        sys.refresh()?;
        sys.particles.store_kappa_as_previous();
        Ok(sys)
    }

    /// Rebuild the cell and neighbour lists and recompute `κ` at the current state, e.g. after
    /// the particle arrays were edited through [`SphSystem::particles_mut`]. `κ_prev` is left
    /// unchanged.
    pub fn refresh(&mut self) -> Result<(), SphError> {
        self.neighbors.invalidate();
        self.update_neighbors_and_gradient(false)
    }

    /// Update the neighbour lists at the current positions and compute `κ` there (with the
    /// wall velocities of the wall's [`WallVelocityRule`]) in the same sweep over the pairs
    /// ([`NeighborList::update_with`]); `κ → κ_prev` first if `store_previous`. Then the `κ`
    /// guard.
    fn update_neighbors_and_gradient(&mut self, store_previous: bool) -> Result<(), SphError> {
        let ext = match self.walls.kappa_rule {
            WallVelocityRule::Quadratic => {
                self.fit_wall_velocity()?;
                Some(&self.wall_velocity[..])
            }
            WallVelocityRule::Linear => None,
        };
        let p = &self.particles;
        let n_fluid = p.fluid_count();
        let kernel = self.kernel;
        let (ctx, rows) = gradient_pass(p, &self.walls, &self.params, ext, &mut self.gradient);
        self.neighbors.update_with(
            &mut self.cells,
            &p.x,
            &p.y,
            // Wall particles need only fluid neighbours (continuity of a rigid wall).
            |a, b| a < n_fluid || b < n_fluid,
            |r2| kernel.gradient_factor_inside(r2),
            rows,
            |a, pairs| ctx.row(a, pairs),
        )?;
        if store_previous {
            self.particles.store_kappa_as_previous();
        }
        finish_gradient(
            &mut self.particles,
            &self.gradient.rows,
            self.params.kappa_correction,
            self.steps,
        )?;
        self.guard.check_kappa(&self.particles, self.steps)
    }

    /// The quadratic wall-velocity extension at the current positions and velocities
    /// ([`extrapolate_wall_velocity`]), unless it is still fresh from an earlier call at the
    /// same state.
    fn fit_wall_velocity(&mut self) -> Result<(), SphError> {
        if !self.wall_velocity_fresh {
            self.mirror_cells
                .build(&self.particles.x, &self.particles.y)?;
            extrapolate_wall_velocity(
                &self.particles,
                &self.mirror_cells,
                &self.walls,
                &self.kernel,
                &mut self.wall_velocity,
            )?;
            self.wall_velocity_fresh = true;
        }
        Ok(())
    }

    /// Rebuild the cell and candidate lists from scratch and refresh the pairs (used after a
    /// checkpoint restore; `κ` is not recomputed).
    fn rebuild_neighbors(&mut self) -> Result<(), SphError> {
        self.neighbors.invalidate();
        self.update_neighbors()
    }

    fn update_neighbors(&mut self) -> Result<(), SphError> {
        let p = &self.particles;
        let n_fluid = p.fluid_count();
        let kernel = self.kernel;
        self.neighbors.update(
            &mut self.cells,
            &p.x,
            &p.y,
            // Wall particles need only fluid neighbours (continuity of a rigid wall).
            |a, b| a < n_fluid || b < n_fluid,
            |r2| kernel.gradient_factor_inside(r2),
        )?;
        Ok(())
    }

    /// Advance by `dt` (see the module documentation for the order of operations). On error
    /// the state is left as it was when the check failed (time and step already advanced).
    pub fn step(&mut self, dt: f64) -> Result<(), SphError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(super::invalid("dt", dt, "must be positive and finite"));
        }
        if self.neighbors.len() != self.particles.len() {
            return Err(SphError::InconsistentParticles(
                "particles were added since the last neighbour build; call refresh()".into(),
            ));
        }
        if let Viscosity::Implicit {
            tolerance,
            max_iterations,
        } = self.params.viscosity
        {
            return self.step_implicit(dt, tolerance, max_iterations);
        }
        let ext = match self.walls.viscous_rule {
            WallVelocityRule::Quadratic => {
                // Usually fitted by the κ update at this same state (end of the last step).
                self.fit_wall_velocity()?;
                Some(&self.wall_velocity[..])
            }
            WallVelocityRule::Linear => None,
        };
        compute_rates(
            &self.particles,
            &self.neighbors,
            &self.walls,
            &self.params,
            ext,
            &mut self.rates,
        );
        if self.shifting > 0.0 {
            self.shifting_displacements(dt);
        }
        self.kick_drift(dt);
        self.finish_step(dt)
    }

    /// [`SphSystem::step`] with the implicit solvent viscosity ([`crate::sph::implicit`]):
    /// rates without the Morris term, kick to `v*`, the solve for `vⁿ⁺¹` at the current
    /// positions, then drift, density and pressure as in the explicit step.
    fn step_implicit(
        &mut self,
        dt: f64,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<(), SphError> {
        compute_rates(
            &self.particles,
            &self.neighbors,
            &self.walls,
            &self.params,
            None,
            &mut self.rates,
        );
        if self.shifting > 0.0 {
            self.shifting_displacements(dt);
        }
        self.wall_velocity_fresh = false;
        for (i, r) in self.rates.rows.iter().enumerate() {
            if self.particles.kind[i] == ParticleKind::Fluid {
                self.particles.vx[i] += dt * r.ax;
                self.particles.vy[i] += dt * r.ay;
            }
        }
        if self.walls.viscous_rule == WallVelocityRule::Quadratic {
            self.mirror_cells
                .build(&self.particles.x, &self.particles.y)?;
        }
        let (e, h) = (self.params.viscous_epsilon, self.params.h);
        self.viscous.solve(
            &mut self.particles,
            &SolveInput {
                nl: &self.neighbors,
                walls: &self.walls,
                kernel: &self.kernel,
                mirror_cells: &self.mirror_cells,
                eta_s: self.params.eta_s,
                eps2: e * e * h * h,
            },
            dt,
            tolerance,
            max_iterations,
            self.steps + 1,
        )?;
        let lx = self.lx;
        let params = self.params;
        let p = &mut self.particles;
        for (i, r) in self.rates.rows.iter().enumerate() {
            let drift = match p.kind[i] {
                ParticleKind::Fluid => {
                    p.y[i] += dt * p.vy[i];
                    true
                }
                ParticleKind::Wall(id) => self.wall_translates[id as usize],
            };
            if drift {
                p.x[i] = wrap(p.x[i] + dt * p.vx[i], lx);
            }
            p.rho[i] += dt * r.drho;
            p.p[i] = params.pressure(p.rho[i]);
        }
        self.finish_step(dt)
    }

    /// Steps 3–5 of the module documentation: time, guard, neighbours, `κ`.
    fn finish_step(&mut self, dt: f64) -> Result<(), SphError> {
        if self.shifting > 0.0 {
            self.apply_shift();
        }
        if self.walls.pressure_rule == WallPressureRule::Extrapolate {
            self.wall_pressure()?;
        }
        self.time += dt;
        self.steps += 1;
        self.guard
            .check_state(&self.particles, self.params.rho0, self.steps)?;
        self.update_neighbors_and_gradient(true)
    }

    /// Particle shifting (Lind et al. 2012, J. Comput. Phys. 231:1499; the diffusion
    /// coefficient of Skillen et al. 2013, CMAME 265:163): every fluid particle is displaced by
    /// `δr_a = −D ∇C_a`, `∇C_a = Σ_b V_b ∇_a W_ab` (the gradient of the particle concentration,
    /// wall particles included, so a particle is not pushed into a wall), `D = A h U Δt` with
    /// `U = 1` the velocity scale, and `|δr_a| ≤ 0.1 h`; its velocity is corrected to the new
    /// position to first order, `v_a ← v_a + κ_a δr_a`. The shift keeps the particle
    /// distribution near-uniform where the flow strains it (the wake of a body), which the
    /// Morris viscous operator and the pressure gradient need for their accuracy. Density and
    /// the polymer state are not corrected (first-order in `δr`, which is `O(h · A Δt)` per
    /// step).
    pub fn set_shifting(&mut self, coefficient: f64) -> Result<(), SphError> {
        if !(coefficient.is_finite() && coefficient >= 0.0) {
            return Err(super::invalid(
                "shifting",
                coefficient,
                "must be finite and non-negative",
            ));
        }
        self.shifting = coefficient;
        Ok(())
    }

    fn shifting_displacements(&mut self, dt: f64) {
        use rayon::prelude::*;
        let h = self.params.h;
        let d = self.shifting * h * dt;
        let max = 0.1 * h;
        let p = &self.particles;
        let nl = &self.neighbors;
        let n = p.fluid_count();
        self.shift.resize(n, [0.0; 2]);
        let body = |(a, o): (usize, &mut [f64; 2])| {
            let (mut gx, mut gy) = (0.0, 0.0);
            for pr in nl.of(a) {
                let b = pr.j as usize;
                let v = p.mass[b] / p.rho[b];
                gx += v * pr.f * pr.dx;
                gy += v * pr.f * pr.dy;
            }
            let (mut sx, mut sy) = (-d * gx, -d * gy);
            let len = (sx * sx + sy * sy).sqrt();
            if len > max {
                sx *= max / len;
                sy *= max / len;
            }
            *o = [sx, sy];
        };
        if super::neighbors::use_parallel(n) {
            self.shift.par_iter_mut().enumerate().for_each(body);
        } else {
            self.shift.iter_mut().enumerate().for_each(body);
        }
    }

    /// Move every fluid particle by its shifting displacement and correct its velocity to
    /// first order ([`SphSystem::set_shifting`]).
    fn apply_shift(&mut self) {
        let lx = self.lx;
        let p = &mut self.particles;
        for (i, &[sx, sy]) in self.shift.iter().enumerate() {
            p.x[i] = wrap(p.x[i] + sx, lx);
            p.y[i] += sy;
            p.vx[i] += p.kxx[i] * sx + p.kxy[i] * sy;
            p.vy[i] += p.kyx[i] * sx + p.kyy[i] * sy;
        }
    }

    /// Kick, drift, density and pressure update: `O(N)` with a few flops per particle,
    /// parallel over particles when worthwhile (each particle's update is the same sequential
    /// code either way).
    fn kick_drift(&mut self, dt: f64) {
        self.wall_velocity_fresh = false;
        let lx = self.lx;
        let params = self.params;
        let translates = &self.wall_translates;
        let Particles {
            x,
            y,
            vx,
            vy,
            rho,
            p,
            kind,
            ..
        } = &mut self.particles;
        let body = |(((r, kind), (x, y)), ((vx, vy), (rho, p))): KickItem| {
            let drift = match *kind {
                ParticleKind::Fluid => {
                    *vx += dt * r.ax;
                    *vy += dt * r.ay;
                    *y += dt * *vy;
                    true
                }
                // Wall particles of a plane translate rigidly with their (constant) wall
                // speed; those of a circle stay in place.
                ParticleKind::Wall(id) => translates[id as usize],
            };
            if drift {
                *x = wrap(*x + dt * *vx, lx);
            }
            *rho += dt * r.drho;
            *p = params.pressure(*rho);
        };
        let rows = &self.rates.rows;
        if use_parallel_min(rows.len(), PAR_MIN_CHUNK) {
            rows.par_iter()
                .zip(kind.par_iter())
                .zip(x.par_iter_mut().zip(y.par_iter_mut()))
                .zip(
                    vx.par_iter_mut()
                        .zip(vy.par_iter_mut())
                        .zip(rho.par_iter_mut().zip(p.par_iter_mut())),
                )
                .with_min_len(PAR_MIN_CHUNK)
                .for_each(body);
        } else {
            rows.iter()
                .zip(kind.iter())
                .zip(x.iter_mut().zip(y.iter_mut()))
                .zip(
                    vx.iter_mut()
                        .zip(vy.iter_mut())
                        .zip(rho.iter_mut().zip(p.iter_mut())),
                )
                .for_each(body);
        }
    }

    /// The wall particles' pressure and density by [`WallPressureRule::Extrapolate`].
    fn wall_pressure(&mut self) -> Result<(), SphError> {
        self.mirror_cells
            .build(&self.particles.x, &self.particles.y)?;
        extrapolate_wall_pressure(
            &mut self.particles,
            &self.mirror_cells,
            &self.walls,
            &self.kernel,
            &self.params,
        )
    }

    /// Set the wall particles' `τ_p` by the wall's [`WallTauRule`]
    /// ([`crate::sph::walls::extrapolate_wall_tau`] or [`crate::sph::walls::mirror_wall_tau`]).
    /// Call after writing `τ_p` at the fluid particles and before the next [`SphSystem::step`].
    pub fn wall_tau(&mut self) -> Result<(), SphError> {
        self.mirror_cells
            .build(&self.particles.x, &self.particles.y)?;
        match self.walls.tau_rule {
            WallTauRule::Extrapolate => extrapolate_wall_tau(
                &mut self.particles,
                &self.mirror_cells,
                &self.walls,
                &self.kernel,
            ),
            WallTauRule::Mirror => {
                mirror_wall_tau(&mut self.particles, &self.mirror_cells, &self.walls)
            }
        }
    }

    /// `κ` at the fluid particles, current and previous.
    pub fn kappa_view(&self) -> KappaView<'_> {
        let p = &self.particles;
        let n = p.fluid_count();
        KappaView {
            xx: &p.kxx()[..n],
            xy: &p.kxy()[..n],
            yx: &p.kyx()[..n],
            yy: &p.kyy()[..n],
            xx_prev: &p.kxx_prev()[..n],
            xy_prev: &p.kxy_prev()[..n],
            yx_prev: &p.kyx_prev()[..n],
            yy_prev: &p.kyy_prev()[..n],
        }
    }

    /// `τ_p` at the fluid particles, mutable. After writing, call
    /// [`SphSystem::sync_wall_tau`] before the next step.
    pub fn tau_view_mut(&mut self) -> TauViewMut<'_> {
        let n = self.particles.fluid_count();
        let (xx, xy, yy) = self.tau_mut();
        TauViewMut {
            xx: &mut xx[..n],
            xy: &mut xy[..n],
            yy: &mut yy[..n],
        }
    }

    /// After new `τ_p` was written at the fluid particles: give the wall particles theirs by
    /// the wall's [`WallTauRule`], and raise the background pressure to `factor` × the
    /// largest principal polymer stress for [`BackgroundPressure::Tension`].
    pub fn sync_wall_tau(&mut self, rule: BackgroundPressure) -> Result<(), SphError> {
        self.wall_tau()?;
        if let BackgroundPressure::Tension { factor } = rule {
            let n = self.particles.fluid_count();
            let p = &self.particles;
            let s = max_principal_stress(&p.tau_xx[..n], &p.tau_xy[..n], &p.tau_yy[..n]);
            self.raise_background_pressure(factor * s);
        }
        Ok(())
    }

    /// Raise the uniform background pressure to `p_b` if it is higher than the current one
    /// (it never decreases), and recompute every particle's pressure. Returns whether it
    /// changed.
    pub fn raise_background_pressure(&mut self, p_b: f64) -> bool {
        if p_b.is_nan() || p_b <= self.params.background_pressure {
            return false;
        }
        self.params.background_pressure = p_b;
        let (params, p) = (&self.params, &mut self.particles);
        for i in 0..p.len() {
            p.p[i] = params.pressure(p.rho[i]);
        }
        true
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The particles, mutable. After changing positions or velocities call
    /// [`SphSystem::refresh`] so that the neighbour lists and `κ` match the new state.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.wall_velocity_fresh = false;
        &mut self.particles
    }

    /// The `τ_p` arrays `(xx, xy, yy)` of all particles, mutable. Unlike
    /// [`SphSystem::particles_mut`] this keeps the derived data valid (neighbour lists, `κ`
    /// and the wall velocities depend on positions and velocities only).
    pub fn tau_mut(&mut self) -> (&mut [f64], &mut [f64], &mut [f64]) {
        self.particles.tau_mut()
    }

    /// Wall geometry and motion.
    pub fn walls(&self) -> &WallSet {
        &self.walls
    }

    /// Fluid parameters.
    pub fn params(&self) -> &FluidParams {
        &self.params
    }

    /// Replace the body force per unit mass `f` (both components), e.g. a gravity `(0, −g)`
    /// for a hydrostatic test. The sound speed and the time step were chosen when the system
    /// was built and are not changed: keep `|f|` at or below the magnitude they were chosen
    /// for (a channel's [`crate::sph::ChannelConfig::body_force`]), so that the density
    /// variation stays within `δ` and the body-force step limit holds. Fails on a non-finite
    /// component.
    pub fn set_body_force(&mut self, f: [f64; 2]) -> Result<(), SphError> {
        for v in f {
            if !v.is_finite() {
                return Err(super::invalid("body_force", v, "must be finite"));
            }
        }
        self.params.body_force = f;
        Ok(())
    }

    /// The force of the fluid on every boundary at the current state
    /// ([`crate::sph::equations::boundary_forces`], with the wall velocities of the viscous
    /// term's [`WallVelocityRule`]).
    pub fn boundary_forces(&mut self) -> Result<Vec<BoundaryForce>, SphError> {
        let ext = match self.walls.viscous_rule {
            WallVelocityRule::Quadratic => {
                self.fit_wall_velocity()?;
                Some(&self.wall_velocity[..])
            }
            WallVelocityRule::Linear => None,
        };
        Ok(boundary_forces(
            &self.particles,
            &self.neighbors,
            &self.walls,
            &self.params,
            ext,
            &mut self.rates,
        ))
    }

    /// The kernel bound to `h`.
    pub fn kernel(&self) -> &KernelEval {
        &self.kernel
    }

    /// The stability guard in use.
    pub fn guard(&self) -> &StabilityGuard {
        &self.guard
    }

    /// The neighbour lists at the current positions.
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// The rates computed in the last step (at the state before it; without the Morris term
    /// when the viscosity is implicit).
    pub fn rates(&self) -> &Rates {
        &self.rates
    }

    /// Counters of the implicit viscous solves (all zero when the viscosity is explicit).
    pub fn viscous_solve_stats(&self) -> &SolveStats {
        self.viscous.stats()
    }

    /// Normalised determinants `4 det M/(tr M)²` of the gradient correction, per fluid particle
    /// (Together with the last `κ`, in [`GradientScratch::rows`].)
    pub fn gradient_rows(&self) -> &GradientScratch {
        &self.gradient
    }

    /// Strip width.
    pub fn lx(&self) -> f64 {
        self.lx
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}

/// The dynamic state of an [`SphSystem`]: every particle array, the time, the step count
/// and the background pressure (which `auto` raises during a run). Neighbour lists and rates
/// are derived data, rebuilt on [`SphSystem::restore`]. Serialisable (checkpoints).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SphState {
    pub particles: Particles,
    pub time: f64,
    pub steps: u64,
    pub background_pressure: f64,
}

impl SphSystem {
    /// A copy of the dynamic state.
    pub fn state(&self) -> SphState {
        SphState {
            particles: self.particles.clone(),
            time: self.time,
            steps: self.steps,
            background_pressure: self.params.background_pressure,
        }
    }

    /// Continue from a state taken by [`SphSystem::state`] of a system with the same
    /// configuration (same particle count, fluid count and kinds); the neighbour lists are
    /// rebuilt from the restored positions (deterministic), so the run continues bit for bit
    /// as if uninterrupted.
    pub fn restore(&mut self, state: SphState) -> Result<(), SphError> {
        let (old, new) = (&self.particles, &state.particles);
        if new.len() != old.len() || new.fluid_count() != old.fluid_count() || new.kind != old.kind
        {
            return Err(SphError::InconsistentParticles(format!(
                "the saved state has {} particles ({} fluid), this system {} ({} fluid) or other kinds",
                new.len(),
                new.fluid_count(),
                old.len(),
                old.fluid_count()
            )));
        }
        self.particles = state.particles;
        self.wall_velocity_fresh = false;
        self.time = state.time;
        self.steps = state.steps;
        self.params.background_pressure = state.background_pressure;
        self.rebuild_neighbors()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_maps_into_strip() {
        let lx = 0.25;
        for (x, want) in [
            (0.3, 0.05),
            (-0.01, 0.24),
            (0.1, 0.1),
            (0.0, 0.0),
            (1.1, 0.1),
        ] {
            let w = wrap(x, lx);
            assert!(
                (w - want).abs() < 1e-12 && (0.0..lx).contains(&w),
                "{x} -> {w}"
            );
        }
        assert!(wrap(-1e-18, lx) < lx);
        assert!(wrap(f64::NAN, lx).is_nan());
    }

    #[test]
    fn limits_and_requests() {
        let l = TimeStepLimits::new(0.025, 10.0, 1.0, 1.0, 8.0).unwrap();
        assert!((l.cfl - 0.25 * 0.025 / 10.0).abs() < 1e-15);
        assert!((l.viscous - 0.125 * 0.025 * 0.025).abs() < 1e-15);
        assert!((l.body_force - 0.25 * (0.025f64 / 8.0).sqrt()).abs() < 1e-15);
        assert_eq!(l.limiting(), "viscous");
        assert_eq!(l.dt, l.viscous);
        let (s, w) = l.with_requested(Some(1e-5), false).unwrap();
        assert_eq!(s.dt, 1e-5);
        assert!(w.is_none());
        assert!(matches!(
            l.with_requested(Some(1e-3), false),
            Err(SphError::TimeStepTooLarge { .. })
        ));
        let (s, w) = l.with_requested(Some(1e-3), true).unwrap();
        assert_eq!(s.dt, 1e-3);
        assert!(w.is_some_and(|m| m.contains("exceeds")));
        assert!(l.with_requested(Some(-1.0), true).is_err());
    }

    #[test]
    fn solvent_viscous_limit() {
        // (Re, β) = (0.1, 0.1), h = 0.05, Hookean dumbbells G_p = 0.9, one substep.
        let (h, c, rho0) = (0.05, 31.6, 0.1);
        let v = 0.125 * h * h * rho0;
        let total = TimeStepLimits::new(h, c, rho0, 1.0, 0.0).unwrap();
        assert_eq!(total.viscous_viscosity, 1.0);
        assert!((total.viscous - v).abs() < 1e-18);
        let rule = |modulus: f64, substeps: usize| ViscousLimit::Solvent {
            eta_s: 0.1,
            modulus,
            substeps,
        };
        // Without polymer the solvent rule is the classical limit with η_s.
        let l = TimeStepLimits::with_viscous_limit(h, c, rho0, 1.0, 0.0, &rule(0.0, 1)).unwrap();
        assert!((l.viscous - v / 0.1).abs() < 1e-15 && l.viscous_viscosity == 0.1);
        // With it, Δt solves η_s Δt + G n Δt² = V, and η_v = η_s + G n Δt.
        for (g, n) in [(0.9, 1), (3.6, 5), (8.1, 50)] {
            let l = TimeStepLimits::with_viscous_limit(h, c, rho0, 1.0, 0.0, &rule(g, n)).unwrap();
            let dt = l.viscous;
            assert!((0.1 * dt + g * n as f64 * dt * dt - v).abs() < 1e-15 * v.max(1.0));
            assert!((l.viscous_viscosity - (0.1 + g * n as f64 * dt)).abs() < 1e-12);
            assert!(l.viscous > total.viscous && l.viscous < v / 0.1);
        }
        // A polymer step as long as the relaxation time gives back the total rule (cap η₀).
        let l = TimeStepLimits::with_viscous_limit(h, c, rho0, 1.0, 0.0, &rule(1e6, 1000)).unwrap();
        assert_eq!(l.viscous_viscosity, 1.0);
        assert!((l.viscous - total.viscous).abs() < 1e-18);
        // β = 0 has no solvent limit.
        assert!(TimeStepLimits::with_viscous_limit(
            h,
            c,
            rho0,
            1.0,
            0.0,
            &ViscousLimit::Solvent {
                eta_s: 0.0,
                modulus: 0.9,
                substeps: 1
            }
        )
        .is_err());
    }
}
