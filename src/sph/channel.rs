//! The periodic plane channel: start-up Couette and Poiseuille flow (METHOD.md §4.6, §6.2).
//!
//! Geometry and units (METHOD.md §1.4): walls at `y = 0` and `y = 1`, periodic in `x` with
//! width `L_x = N_x Δx`, `Δx = 1/N_y`; `ρ₀ = Re`, `η₀ = 1`, `η_s = β`. Fluid particles start
//! at rest on the lattice `((i + ½)Δx, (j + ½)Δx)`, `i < N_x`, `j < N_y`, with mass `ρ₀Δx²`;
//! `layers` rows of wall particles continue the lattice beyond each wall.
//!
//! * **Couette**: the top wall moves at `U = 1` from `t = 0⁺` (impulsive start), the bottom
//!   wall is fixed, no body force.
//! * **Poiseuille**: both walls fixed, body force per unit mass `g = 8/Re` in `x` (so `ρ₀ g = 8`
//!   and the steady Newtonian centreline speed is 1).
//!
//! The sound speed follows METHOD.md §4.4 with `U = L = 1`, `ν₀ = 1/Re`, `|f| = g`, the
//! polymer modulus `G_p` passed in by the coupling, and `δ = 0.01`.
//!
//! This module only builds and runs the simulation and exposes its data; writing files and
//! parsing scenes are done by the caller.

pub use super::equations::{max_principal_stress, BackgroundPressure, TENSION_SAFETY};
use super::equations::{sound_speed, EquationOfState, FluidParams, SoundSpeedInputs};
use super::implicit::Viscosity;
pub use super::integrator::{KappaView, TauViewMut};
use super::integrator::{SphSystem, StabilityGuard, TimeStepLimits, ViscousLimit};
use super::kernel::Kernel;
use super::particles::{BoundaryId, ParticleInit, ParticleKind, Particles};
use super::walls::{
    layers_for_support, push_wall_particles, WallLattice, WallSet, WallTauRule, WallVelocityRule,
    DEFAULT_BETA_MAX,
};
use super::{invalid, SphError};
use crate::geometry::Plane;
use serde::{Deserialize, Serialize};

/// Which channel flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ChannelKind {
    /// Lid-driven: top wall at speed 1, bottom fixed, no body force.
    Couette,
    /// Body-force driven between fixed walls, `g = 8/Re`.
    Poiseuille,
}

/// The channel's bottom wall `y = 0` (boundary 0; its particles are
/// [`ParticleKind::Wall`]`(BOTTOM)`).
pub const BOTTOM: BoundaryId = 0;

/// The channel's top wall `y = 1` (boundary 1, the Couette lid).
pub const TOP: BoundaryId = 1;

/// Target relative density variation `δ` of the sound-speed rule (METHOD.md §4.4).
pub const SOUND_SPEED_DELTA: f64 = 0.01;

/// Channel configuration. [`ChannelConfig::default`] gives a Newtonian Couette start-up at
/// `Re = 1`, 40 particles across.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ChannelConfig {
    /// Couette or Poiseuille.
    pub kind: ChannelKind,
    /// Reynolds number `Re = ρ₀UL/η₀` (= `ρ₀`). Must be positive.
    pub re: f64,
    /// Solvent viscosity ratio `β = η_s/η₀` in `[0, 1]` (1 for a Newtonian fluid).
    pub eta_s: f64,
    /// Fluid particles across the channel, `N_y` (`Δx = 1/N_y`). At least 4.
    pub particles_across: usize,
    /// Particle columns `N_x` (strip width `N_x Δx`). At least `⌈2 r_c/Δx⌉` (6 for both
    /// kernels) so that the minimum image is valid; default 10 (METHOD.md §6.2).
    pub columns: usize,
    /// Kernel (quintic with `h = Δx`, or Wendland C2 with `h = 1.5Δx`).
    pub kernel: Kernel,
    /// Requested time step; `None` uses the smallest stability limit.
    pub dt: Option<f64>,
    /// Accept a requested `dt` above the stability limit (a warning is then returned by
    /// [`ChannelSim::dt_warning`]).
    pub allow_unstable_dt: bool,
    /// Polymer elastic modulus `G_p`, used only in the sound speed (default 0).
    pub g_p: f64,
    /// Bound on `|ρ/ρ₀ − 1|` checked after every step (default 0.05).
    pub density_error_limit: f64,
    /// Equation of state (default linear, Morris 1997).
    pub eos: EquationOfState,
    /// First-order correction of `κ` (default on).
    pub kappa_correction: bool,
    /// Clip of the Morris artificial-velocity factor (default
    /// [`crate::sph::walls::DEFAULT_BETA_MAX`]; Morris et al. used 1.5, see
    /// [`crate::sph::walls`] for why that is not the default).
    pub beta_max: f64,
    /// Wall layers per wall; `None` = `max(3, ⌈r_c/Δx⌉)`.
    pub wall_layers: Option<usize>,
    /// Regulariser `ε` of the Morris term (`r² + ε²h²`; default 0, Morris used 0.1).
    pub viscous_epsilon: f64,
    /// Polymer stress of the wall particles (default linear extrapolation).
    pub wall_tau: WallTauRule,
    /// Wall velocities seen by `κ` (default quadratic extension).
    pub wall_velocity: WallVelocityRule,
    /// Wall velocities seen by the viscous term.
    pub viscous_wall_velocity: WallVelocityRule,
    /// Uniform background pressure added to the equation of state (default
    /// [`BackgroundPressure::Tension`]).
    pub background_pressure: BackgroundPressure,
    /// Monaghan artificial-stress coefficient `ε_a` (default 0 = off).
    pub artificial_stress: f64,
    /// Which viscosity bounds the viscous time-step limit (default the total `η₀`).
    pub viscous_limit: ViscousLimit,
    /// Explicit (default: the verified results stay bit-identical) or implicit solvent
    /// viscosity ([`crate::sph::implicit`]); implicit drops the solvent's viscous step limit.
    pub viscosity: Viscosity,
}

impl Default for ChannelConfig {
    fn default() -> Self {
        ChannelConfig {
            kind: ChannelKind::Couette,
            re: 1.0,
            eta_s: 1.0,
            particles_across: 40,
            columns: 10,
            kernel: Kernel::Quintic,
            dt: None,
            allow_unstable_dt: false,
            g_p: 0.0,
            density_error_limit: 0.05,
            eos: EquationOfState::Linear,
            kappa_correction: true,
            beta_max: DEFAULT_BETA_MAX,
            wall_layers: None,
            viscous_epsilon: 0.0,
            wall_tau: WallTauRule::Extrapolate,
            wall_velocity: WallVelocityRule::Quadratic,
            viscous_wall_velocity: WallVelocityRule::Quadratic,
            background_pressure: BackgroundPressure::default(),
            artificial_stress: 0.0,
            viscous_limit: ViscousLimit::Total,
            viscosity: Viscosity::Explicit,
        }
    }
}

impl ChannelConfig {
    /// Newtonian start-up Couette flow at `re` with `particles_across` particles across.
    pub fn couette(re: f64, particles_across: usize) -> Self {
        ChannelConfig {
            kind: ChannelKind::Couette,
            re,
            particles_across,
            ..Self::default()
        }
    }

    /// Newtonian start-up Poiseuille flow at `re` with `particles_across` particles across.
    pub fn poiseuille(re: f64, particles_across: usize) -> Self {
        ChannelConfig {
            kind: ChannelKind::Poiseuille,
            re,
            particles_across,
            ..Self::default()
        }
    }

    /// Lattice spacing `Δx = 1/N_y`.
    pub fn spacing(&self) -> f64 {
        1.0 / self.particles_across as f64
    }

    /// Body force per unit mass in `x`: `8/Re` for Poiseuille, 0 for Couette.
    pub fn body_force(&self) -> f64 {
        match self.kind {
            ChannelKind::Couette => 0.0,
            ChannelKind::Poiseuille => 8.0 / self.re,
        }
    }

    /// Smallest admissible column count, `⌈2 r_c/Δx⌉`.
    pub fn min_columns(&self) -> usize {
        let support_over_dx = self.kernel.support_factor() * self.kernel.h_over_dx();
        ((2.0 * support_over_dx) - 1e-9).ceil() as usize
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), SphError> {
        self.viscosity.validate()?;
        if !(self.re.is_finite() && self.re > 0.0) {
            return Err(invalid("re", self.re, "must be positive and finite"));
        }
        if !(self.eta_s.is_finite() && (0.0..=1.0).contains(&self.eta_s)) {
            return Err(invalid(
                "eta_s",
                self.eta_s,
                "the viscosity ratio beta must lie in [0, 1]",
            ));
        }
        if self.particles_across < 4 {
            return Err(invalid(
                "particles_across",
                self.particles_across,
                "must be at least 4",
            ));
        }
        if self.columns < self.min_columns() {
            return Err(invalid(
                "columns",
                self.columns,
                &format!(
                    "must be at least {} (twice the kernel support in lattice spacings)",
                    self.min_columns()
                ),
            ));
        }
        if !(self.g_p.is_finite() && self.g_p >= 0.0) {
            return Err(invalid("g_p", self.g_p, "must be finite and non-negative"));
        }
        if !(self.density_error_limit.is_finite() && self.density_error_limit > 0.0) {
            return Err(invalid(
                "density_error_limit",
                self.density_error_limit,
                "must be positive and finite",
            ));
        }
        if let Some(dt) = self.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(invalid("dt", dt, "must be positive and finite"));
            }
        }
        if self.beta_max.is_nan() || self.beta_max < 1.0 {
            return Err(invalid("beta_max", self.beta_max, "must be at least 1"));
        }
        if !(self.viscous_epsilon.is_finite() && self.viscous_epsilon >= 0.0) {
            return Err(invalid(
                "viscous_epsilon",
                self.viscous_epsilon,
                "must be finite and non-negative",
            ));
        }
        if let Some(l) = self.wall_layers {
            let need = self.needed_layers();
            if l < need {
                return Err(invalid(
                    "wall_layers",
                    l,
                    &format!("must be at least {need} to fill the kernel support"),
                ));
            }
        }
        Ok(())
    }

    fn needed_layers(&self) -> usize {
        let dx = self.spacing();
        let h = self.kernel.h_over_dx() * dx;
        layers_for_support(self.kernel.support_radius(h), dx)
    }
}

/// One `y`-bin of a channel profile (averages over the fluid particles in the bin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileRow {
    /// Bin centre.
    pub y: f64,
    /// Mean `v_x`.
    pub u: f64,
    /// Mean `v_y`.
    pub v: f64,
    /// Mean density.
    pub rho: f64,
    /// Mean pressure.
    pub p: f64,
    /// Number of particles in the bin (all means are NaN when 0).
    pub count: usize,
}

/// A running channel simulation.
#[derive(Clone, Debug)]
pub struct ChannelSim {
    config: ChannelConfig,
    system: SphSystem,
    limits: TimeStepLimits,
    warning: Option<String>,
}

impl ChannelSim {
    /// Build the lattice, walls, parameters and time step from `config`.
    pub fn new(config: &ChannelConfig) -> Result<Self, SphError> {
        config.validate()?;
        let ny = config.particles_across;
        let nx = config.columns;
        let dx = config.spacing();
        let h = config.kernel.h_over_dx() * dx;
        let rho0 = config.re;
        let eta0 = 1.0;
        let mass = rho0 * dx * dx;
        let g = config.body_force();
        let c = sound_speed(&SoundSpeedInputs {
            velocity: 1.0,
            length: 1.0,
            kinematic_viscosity: eta0 / rho0,
            body_force: g,
            elastic_modulus: config.g_p,
            rho0,
            delta: SOUND_SPEED_DELTA,
        })?;
        let mut limits =
            TimeStepLimits::with_viscous_limit(h, c, rho0, eta0, g, &config.viscous_limit)?;
        if config.viscosity.is_implicit() {
            limits = limits.with_implicit_solvent(config.eta_s, &config.viscous_limit);
        }
        let (limits, warning) = limits.with_requested(config.dt, config.allow_unstable_dt)?;
        let lid = match config.kind {
            ChannelKind::Couette => 1.0,
            ChannelKind::Poiseuille => 0.0,
        };
        // The two plane boundaries: BOTTOM = y = 0 (fixed, fluid above), TOP = y = 1.
        let mut walls = WallSet::new(vec![
            Plane::horizontal(0.0, true, 0.0)?.into(),
            Plane::horizontal(1.0, false, lid)?.into(),
        ]);
        walls.beta_max = config.beta_max;
        walls.tau_rule = config.wall_tau;
        walls.kappa_rule = config.wall_velocity;
        walls.viscous_rule = config.viscous_wall_velocity;
        let layers = config.wall_layers.unwrap_or_else(|| config.needed_layers());
        let mut particles = Particles::with_capacity(nx * (ny + 2 * layers));
        for j in 0..ny {
            for i in 0..nx {
                particles.push(ParticleInit {
                    kind: ParticleKind::Fluid,
                    x: (i as f64 + 0.5) * dx,
                    y: (j as f64 + 0.5) * dx,
                    vx: 0.0,
                    vy: 0.0,
                    rho: rho0,
                    mass,
                })?;
            }
        }
        push_wall_particles(
            &mut particles,
            &walls,
            &WallLattice {
                columns: nx,
                dx,
                layers,
                rho0,
                mass,
            },
        )?;
        let params = FluidParams {
            rho0,
            eta_s: config.eta_s,
            sound_speed: c,
            eos: config.eos,
            body_force: [g, 0.0],
            kernel: config.kernel,
            h,
            kappa_correction: config.kappa_correction,
            viscous_epsilon: config.viscous_epsilon,
            background_pressure: match config.background_pressure {
                BackgroundPressure::Fixed(p) => p,
                BackgroundPressure::Tension { .. } => 0.0,
            },
            artificial_stress: config.artificial_stress,
            spacing: dx,
            viscosity: config.viscosity,
        };
        let guard = StabilityGuard {
            density_error_limit: config.density_error_limit,
        };
        let system = SphSystem::new(particles, walls, params, nx as f64 * dx, guard)?;
        Ok(ChannelSim {
            config: config.clone(),
            system,
            limits,
            warning,
        })
    }

    /// One step of size [`ChannelSim::dt`].
    pub fn step(&mut self) -> Result<(), SphError> {
        self.system.step(self.limits.dt)
    }

    /// Step from `time()` to `t_end`: `n − 1` steps of [`ChannelSim::dt`] and a final step of
    /// at most `dt` that lands on `t_end` (to within `10⁻⁶ dt`), where `n` is the smallest
    /// step count that reaches `t_end`. Returns the number of steps taken (0 if `t_end` is not
    /// ahead of `time()`).
    pub fn advance_to(&mut self, t_end: f64) -> Result<u64, SphError> {
        if !t_end.is_finite() {
            return Err(invalid("t_end", t_end, "must be finite"));
        }
        let dt = self.limits.dt;
        let remaining = t_end - self.time();
        if remaining <= 1e-6 * dt {
            return Ok(0);
        }
        let n = ((remaining / dt) - 1e-6).ceil().max(1.0) as u64;
        for _ in 1..n {
            self.system.step(dt)?;
        }
        let last = (t_end - self.time()).min(dt);
        if last > 0.0 {
            self.system.step(last)?;
        }
        Ok(n)
    }

    /// The configuration this simulation was built from.
    pub fn config(&self) -> &ChannelConfig {
        &self.config
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.system.time()
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.system.steps()
    }

    /// The time step in use.
    pub fn dt(&self) -> f64 {
        self.limits.dt
    }

    /// The three stability limits, the sound speed and the step in use.
    pub fn limits(&self) -> &TimeStepLimits {
        &self.limits
    }

    /// The warning produced when `allow_unstable_dt` let a too-large `dt` through.
    pub fn dt_warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }

    /// Lattice spacing `Δx`.
    pub fn spacing(&self) -> f64 {
        self.config.spacing()
    }

    /// The underlying SPH system.
    pub fn system(&self) -> &SphSystem {
        &self.system
    }

    /// The underlying SPH system, mutable (for the polymer coupling).
    pub fn system_mut(&mut self) -> &mut SphSystem {
        &mut self.system
    }

    /// All particles (fluid first).
    pub fn particles(&self) -> &Particles {
        self.system.particles()
    }

    /// All particles, mutable; call [`ChannelSim::refresh`] after moving particles or changing
    /// velocities.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.system.particles_mut()
    }

    /// Rebuild neighbour lists and `κ` after external edits.
    pub fn refresh(&mut self) -> Result<(), SphError> {
        self.system.refresh()
    }

    /// Number of fluid particles (indices `0..fluid_count()`).
    pub fn fluid_count(&self) -> usize {
        self.system.particles().fluid_count()
    }

    /// `κ` at the fluid particles, current and previous.
    pub fn kappa(&self) -> KappaView<'_> {
        self.system.kappa_view()
    }

    /// `τ_p` at the fluid particles, mutable. After writing, call
    /// [`ChannelSim::sync_wall_tau`] before the next step.
    pub fn tau_mut(&mut self) -> TauViewMut<'_> {
        self.system.tau_view_mut()
    }

    /// After new `τ_p` was written at the fluid particles: give the wall particles theirs by
    /// the configured [`WallTauRule`], and raise the background pressure if the
    /// configuration asks for [`BackgroundPressure::Tension`].
    pub fn sync_wall_tau(&mut self) -> Result<(), SphError> {
        self.system.sync_wall_tau(self.config.background_pressure)
    }

    /// The background pressure in use (η₀U/L).
    pub fn background_pressure(&self) -> f64 {
        self.system.params().background_pressure
    }

    /// Default number of profile bins: one per particle layer, `N_y`.
    pub fn default_bins(&self) -> usize {
        self.config.particles_across
    }

    /// Largest `|ρ/ρ₀ − 1|` over the fluid particles.
    pub fn max_density_deviation(&self) -> f64 {
        let p = self.system.particles();
        let rho0 = self.system.params().rho0;
        p.rho()[..p.fluid_count()]
            .iter()
            .map(|&r| (r / rho0 - 1.0).abs())
            .fold(0.0, f64::max)
    }

    /// Profile over `n_bins` equal bins of `y ∈ [0, 1]`: means of `v_x, v_y, ρ, p` of the fluid
    /// particles in each bin (particles outside `[0, 1]` count in the end bins). Empty for
    /// `n_bins = 0`.
    pub fn profile(&self, n_bins: usize) -> Vec<ProfileRow> {
        let mut rows = vec![
            ProfileRow {
                y: 0.0,
                u: 0.0,
                v: 0.0,
                rho: 0.0,
                p: 0.0,
                count: 0
            };
            n_bins
        ];
        if n_bins == 0 {
            return rows;
        }
        let p = self.system.particles();
        let p_bg = self.background_pressure();
        for i in 0..p.fluid_count() {
            let f = p.y()[i] * n_bins as f64;
            let k = if f <= 0.0 {
                0
            } else {
                (f as usize).min(n_bins - 1)
            };
            let r = &mut rows[k];
            r.u += p.vx()[i];
            r.v += p.vy()[i];
            r.rho += p.rho()[i];
            r.p += p.p()[i];
            r.count += 1;
        }
        for (k, r) in rows.iter_mut().enumerate() {
            r.y = (k as f64 + 0.5) / n_bins as f64;
            let c = r.count as f64;
            r.u /= c;
            r.v /= c;
            r.rho /= c;
            r.p = r.p / c - p_bg;
        }
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::equations::FluidParams;
    use crate::sph::SphError;

    fn all_arrays(p: &Particles) -> Vec<Vec<u64>> {
        [
            p.x(),
            p.y(),
            p.vx(),
            p.vy(),
            p.rho(),
            p.p(),
            p.kxx(),
            p.kxy(),
            p.kyx(),
            p.kyy(),
            p.kxx_prev(),
        ]
        .iter()
        .map(|a| a.iter().map(|v| v.to_bits()).collect())
        .collect()
    }

    /// The solver shall give bit-identical results for any number of threads (per-particle
    /// gathers, fixed summation order). 30 across × 40 columns gives 1200 fluid particles,
    /// above the threshold for the parallel path (asserted), with several Verlet rebuilds in
    /// 300 CFL-limited steps (`Re = 10`).
    #[test]
    fn bit_identical_for_any_thread_count() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                let cfg = ChannelConfig {
                    columns: 40,
                    ..ChannelConfig::couette(10.0, 30)
                };
                let mut sim = ChannelSim::new(&cfg).expect("sim");
                assert_eq!(
                    crate::sph::neighbors::use_parallel(sim.fluid_count()),
                    threads > 1,
                    "the parallel path is exercised with more than one thread"
                );
                for _ in 0..300 {
                    sim.step().expect("step");
                }
                assert!(sim.system().neighbors().rebuilds() > 3);
                all_arrays(sim.particles())
            })
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(4));
    }

    /// Results shall not depend on when the Verlet candidates were last rebuilt (a restart from
    /// a checkpoint rebuilds them): a copy forced to rebuild mid-run continues bit for bit.
    #[test]
    fn rebuild_history_does_not_change_results() {
        let mut a = ChannelSim::new(&ChannelConfig::couette(10.0, 20)).expect("sim");
        for _ in 0..53 {
            a.step().expect("step");
        }
        let mut b = a.clone();
        b.refresh().expect("forced rebuild");
        // b now has an extra rebuild at step 53, so its later rebuilds come at other steps.
        assert_eq!(
            b.system().neighbors().rebuilds(),
            a.system().neighbors().rebuilds() + 1
        );
        assert_eq!(all_arrays(a.particles()), all_arrays(b.particles()));
        for _ in 0..100 {
            a.step().expect("step");
            b.step().expect("step");
        }
        assert_eq!(all_arrays(a.particles()), all_arrays(b.particles()));
    }

    /// After `step()`, `κ_prev` holds the `κ` from before the step (the coupling contract of
    /// METHOD.md §4.7), and `κ` is the gradient at the new state.
    #[test]
    fn previous_kappa_is_kept() {
        let mut sim = ChannelSim::new(&ChannelConfig::couette(1.0, 20)).expect("sim");
        for _ in 0..50 {
            sim.step().expect("step");
        }
        let before: Vec<f64> = sim.kappa().xy.to_vec();
        sim.step().expect("step");
        assert_eq!(sim.kappa().xy_prev, &before[..]);
        assert_ne!(sim.kappa().xy, &before[..]);
        assert_eq!(sim.kappa().xy.len(), sim.fluid_count());
    }

    /// The mirror rule: every wall particle receives the τ of the fluid particle nearest to its
    /// mirror image (checked by brute force on a sheared lattice, after Couette steps moved the
    /// top wall by a fraction of a spacing).
    #[test]
    fn mirror_rule_copies_nearest_fluid_tau() {
        let mut cfg = ChannelConfig::couette(10.0, 20);
        cfg.wall_tau = WallTauRule::Mirror;
        cfg.background_pressure = BackgroundPressure::Fixed(0.0);
        let mut sim = ChannelSim::new(&cfg).expect("sim");
        for _ in 0..37 {
            sim.step().expect("step");
        }
        {
            let n = sim.fluid_count();
            let (x, y) = (
                sim.particles().x()[..n].to_vec(),
                sim.particles().y()[..n].to_vec(),
            );
            let tau = sim.tau_mut();
            for i in 0..n {
                tau.xx[i] = 1.0 + x[i];
                tau.xy[i] = 2.0 * y[i] + 10.0 * x[i];
                tau.yy[i] = i as f64;
            }
        }
        sim.sync_wall_tau().expect("mirror");
        let p = sim.particles();
        let lx = sim.system().lx();
        let walls = sim.system().walls().clone();
        for w in p.fluid_count()..p.len() {
            let id = p.kind()[w].boundary().expect("wall");
            let [mx, my] = walls.mirror(id, [p.x()[w], p.y()[w]]);
            let mut best = (f64::INFINITY, usize::MAX);
            for b in 0..p.fluid_count() {
                let mut dx = p.x()[b] - mx;
                if dx > 0.5 * lx {
                    dx -= lx;
                } else if dx < -0.5 * lx {
                    dx += lx;
                }
                let r2 = dx * dx + (p.y()[b] - my).powi(2);
                if r2 < best.0 {
                    best = (r2, b);
                }
            }
            let b = best.1;
            assert_eq!(p.tau_yy()[w], p.tau_yy()[b], "wall particle {w}");
            assert_eq!(p.tau_xy()[w], p.tau_xy()[b]);
            assert_eq!(p.tau_xx()[w], p.tau_xx()[b]);
        }
    }

    /// A requested step above the limit is an error unless overridden (then a warning is
    /// returned); a smaller one is used as given.
    #[test]
    fn requested_time_step() {
        let base = ChannelConfig::couette(1.0, 20);
        let stable = ChannelSim::new(&base).expect("sim").dt();
        let too_big = ChannelConfig {
            dt: Some(3.0 * stable),
            ..base.clone()
        };
        assert!(matches!(
            ChannelSim::new(&too_big),
            Err(SphError::TimeStepTooLarge { .. })
        ));
        let forced = ChannelConfig {
            allow_unstable_dt: true,
            ..too_big
        };
        let sim = ChannelSim::new(&forced).expect("sim");
        assert_eq!(sim.dt(), 3.0 * stable);
        assert!(sim.dt_warning().is_some());
        let small = ChannelConfig {
            dt: Some(0.5 * stable),
            ..base
        };
        let sim = ChannelSim::new(&small).expect("sim");
        assert_eq!(sim.dt(), 0.5 * stable);
        assert!(sim.dt_warning().is_none());
        assert_eq!(sim.limits().dt, sim.dt());
    }

    /// The stability guard shall stop a run that blows up with an error naming the step, the
    /// particle and the quantity, not a panic or silent NaN: an explicit step 30× above the
    /// viscous limit diverges within a few hundred steps.
    #[test]
    fn guard_reports_blow_up() {
        let cfg = ChannelConfig {
            dt: Some(30.0 * 0.125 * 0.05f64.powi(2)),
            allow_unstable_dt: true,
            ..ChannelConfig::couette(1.0, 20)
        };
        let mut sim = ChannelSim::new(&cfg).expect("sim");
        let mut err = None;
        for _ in 0..2000 {
            if let Err(e) = sim.step() {
                err = Some(e);
                break;
            }
        }
        let e = err.expect("an unstable run must be stopped");
        let msg = e.to_string();
        assert!(msg.starts_with("step "), "{msg}");
        match e {
            SphError::DensityDeviation { step, .. } | SphError::NonFinite { step, .. } => {
                assert!(step >= 1)
            }
            other => panic!("unexpected error {other}"),
        }
    }

    /// Degenerate states are errors: a particle without neighbours has a singular correction
    /// matrix; invalid configurations are rejected with the field name.
    #[test]
    fn degenerate_inputs_are_errors() {
        let mut p = Particles::new();
        for (x, y) in [(0.1, 0.5), (0.6, 0.5)] {
            p.push(ParticleInit {
                kind: ParticleKind::Fluid,
                x,
                y,
                vx: 0.0,
                vy: 0.0,
                rho: 1.0,
                mass: 1e-3,
            })
            .expect("push");
        }
        let params = FluidParams {
            rho0: 1.0,
            eta_s: 1.0,
            sound_speed: 10.0,
            eos: EquationOfState::Linear,
            body_force: [0.0, 0.0],
            kernel: Kernel::Quintic,
            h: 0.03,
            kappa_correction: true,
            viscous_epsilon: 0.0,
            background_pressure: 0.0,
            artificial_stress: 0.0,
            spacing: 0.03,
            viscosity: Default::default(),
        };
        let mut walls = WallSet::plane_channel(0.0, 1.0, 0.0, 0.0).expect("walls");
        walls.viscous_rule = WallVelocityRule::Linear;
        let r = SphSystem::new(p, walls, params, 1.0, StabilityGuard::default());
        assert!(
            matches!(r, Err(SphError::SingularCorrection { index: 0, .. })),
            "{r:?}"
        );

        for (cfg, name) in [
            (
                ChannelConfig {
                    re: 0.0,
                    ..Default::default()
                },
                "re",
            ),
            (
                ChannelConfig {
                    eta_s: 1.5,
                    ..Default::default()
                },
                "eta_s",
            ),
            (
                ChannelConfig {
                    columns: 5,
                    ..Default::default()
                },
                "columns",
            ),
            (
                ChannelConfig {
                    particles_across: 2,
                    ..Default::default()
                },
                "particles_across",
            ),
            (
                ChannelConfig {
                    wall_layers: Some(2),
                    ..Default::default()
                },
                "wall_layers",
            ),
            (
                ChannelConfig {
                    beta_max: 0.5,
                    ..Default::default()
                },
                "beta_max",
            ),
            (
                ChannelConfig {
                    dt: Some(f64::NAN),
                    ..Default::default()
                },
                "dt",
            ),
        ] {
            match ChannelSim::new(&cfg) {
                Err(SphError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: expected InvalidParameter, got {other:?}"),
            }
        }
    }

    /// The narrowest admissible strip (`min_columns`, 6 for both kernels: `lx = 2 r_c`) runs;
    /// the Verlet skin is then zero (candidates rebuilt every step) and the result equals that
    /// of a wider strip, since the flow is `x`-invariant.
    #[test]
    fn narrowest_strip_runs() {
        for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
            let narrow = ChannelConfig {
                kernel,
                columns: 6,
                ..ChannelConfig::couette(1.0, 12)
            };
            assert_eq!(narrow.min_columns(), 6);
            let wide = ChannelConfig {
                columns: 10,
                ..narrow.clone()
            };
            let mut a = ChannelSim::new(&narrow).expect("narrow");
            let mut b = ChannelSim::new(&wide).expect("wide");
            a.advance_to(0.02).expect("narrow run");
            b.advance_to(0.02).expect("wide run");
            let (pa, pb) = (a.profile(12), b.profile(12));
            for (ra, rb) in pa.iter().zip(&pb) {
                assert!(
                    (ra.u - rb.u).abs() < 1e-6,
                    "{kernel:?} y={}: {} vs {}",
                    ra.y,
                    ra.u,
                    rb.u
                );
            }
            assert_eq!(a.system().neighbors().rebuilds(), a.step_count() + 1);
        }
    }

    /// Profile bins: `n` equal bins over `[0, 1]`, centres at `(k + ½)/n`, all fluid particles
    /// counted once; one bin per row by default.
    #[test]
    fn profile_bins() {
        let sim = ChannelSim::new(&ChannelConfig::poiseuille(1.0, 16)).expect("sim");
        let rows = sim.profile(sim.default_bins());
        assert_eq!(rows.len(), 16);
        assert!(rows.iter().all(|r| r.count == 10));
        assert!((rows[3].y - 3.5 / 16.0).abs() < 1e-15);
        let coarse = sim.profile(5);
        assert_eq!(
            coarse.iter().map(|r| r.count).sum::<usize>(),
            sim.fluid_count()
        );
        assert!(sim.profile(0).is_empty());
    }
}
