//! Flow past a confined cylinder in a periodic cell: the viscoelastic benchmark geometry
//! (Alves, Pinho & Oliveira 2001; Hulsen, Fattal & Kupferman 2005).
//!
//! **Geometry and units.** Lengths in the cylinder radius `R = 1`, velocities in the mean
//! velocity `U = 1` (flux per channel width), time `R/U`, viscosity `η₀ = 1`, so `ρ₀ = Re =
//! ρUR/η₀` and stress is in `η₀U/R`. The channel is `y ∈ [0, 2H]`, `H = R/b` for blockage
//! `b = R/H`, periodic in `x` with the cell length `L`; the cylinder's centre is
//! `(L/2, H)`. Three boundaries: [`BOTTOM`] (the plane `y = 0`), [`TOP`] (`y = 2H`) and
//! [`CYLINDER`] (the circle), all at rest. Fluid particles sit on the lattice
//! `((i + ½)Δx, (j + ½)Δx)`, `Δx = R/n` (`n` particles per radius), with the points whose
//! centre lies inside the cylinder removed (so the fluid volume `N_f Δx²` is the cell's area
//! minus the lattice area of the disc); the cylinder is filled by rings of equal arc spacing
//! ([`crate::geometry::Circle::lattice`]), the planes by rows, each to the kernel support.
//!
//! **The flow-rate controller.** The flow is driven by a uniform body force `g` in `x` (per
//! unit mass; `G = ρ₀g` per unit volume), adjusted after every step so that the mean velocity
//!
//! `Ū = Σ_a m_a v_x,a / (ρ₀ · 2H · L)`
//!
//! (the cell-averaged `x`-velocity with `u = 0` in the solid: the flux through the cell divided
//! by the channel width) is held at `U`. It is a proportional–integral controller on the
//! relative error `e = (U − Ū)/U`:
//!
//! `G = G₀ (1 + I + k_p e)`,   `dI/dt = e/τ_i`,
//!
//! with the feed-forward `G₀ = 3η₀U/H² + K₀η₀U/(2HL)` (the empty channel's Poiseuille force plus
//! a drag `K₀` = [`FEED_FORWARD_DRAG`], the Newtonian benchmark's, spread over the cell), so
//! the integral only has to correct the drag's departure from `K₀`. Why these gains: the mean
//! momentum responds to `G` on the channel's slowest viscous time `τ_v = ρ₀(2H)²/(π²η₀)`
//! (0.16 R/U at Re = 0.1, blockage 0.5) and to the polymer on `λ`; an integral time
//! `τ_i = max(`[`CONTROLLER_MIN_TIME`]`, τ_v)` with `k_p =` [`CONTROLLER_GAIN`] holds `U` to
//! the mean velocity within a few per cent from t ≈ 0.1 R/U without the start-up transient
//! leaving the density band (measured 2026-12-24 at 10 particles per radius, Re = 0.1:
//! `(k_p, τ_i) = (1, 0.08)` oscillates, U between 0.97 and 1.03; `(5, 0.1)` and `(10, 0.04)`
//! stop at t ≈ 0.1 with a wall-particle density deviation of 5 % from the start-up force
//! `G₀(1 + k_p)`; `(3, 0.16)` runs, with Ū at 0.97–0.99 U while the drag still drifts up by
//! ≈ 2 % per R/U). At steady state `e = 0` exactly, whatever `G₀`; the drag coefficient is
//! normalised by the measured `Ū` (Stokes drag is linear in `U`), so a residual controller
//! error does not bias `K` (by `U` while `|Ū| < 10⁻³ U`, at the start of a run).
//!
//! **The drag.** The force of the fluid on the cylinder is the sum of the pairwise forces of
//! the momentum equation between fluid particles and the cylinder's wall particles
//! ([`crate::sph::equations::boundary_forces`]: pressure, Morris viscous, polymer and
//! artificial-stress parts). In the periodic cell the body force acts on the fluid only,
//! whereas the benchmark is driven by a pressure gradient that also pushes on the cylinder;
//! writing `P = p − Gx` maps one onto the other with the same velocity, and the force of `P` on
//! the cylinder is `F_x + G·A_cyl` (`A_cyl` the solid's area; `reference_data/cylinder/README.md`
//! shows with an independent finite-element solve that without this term the periodic cell's
//! drag is 12.3, 8.8, 5.3 % low at `L = 10, 15, 30` and with it equal to the isolated
//! cylinder's to 10⁻⁶). Hence the drag coefficient
//!
//! `K = (F_x + G A_cyl)/(η₀Ū)`,   `A_cyl = 2HL − N_f Δx²`,
//!
//! the solid's area as the lattice represents it (the complement of the fluid volume on which
//! the body force acts), and the lift coefficient `F_y/(η₀U)`.

use super::equations::{
    sound_speed, BoundaryForce, EquationOfState, FluidParams, SoundSpeedInputs,
};
use super::implicit::Viscosity;
use super::integrator::{SphSystem, StabilityGuard, TimeStepLimits, ViscousLimit};
use super::kernel::Kernel;
use super::particles::{BoundaryId, ParticleInit, ParticleKind, Particles};
use super::walls::{
    layers_for_support, push_wall_particles, WallLattice, WallPressureRule, WallSet,
};
use super::{invalid, BackgroundPressure, SphError};
use crate::geometry::{Circle, Plane, Shape};
use serde::{Deserialize, Serialize};

/// The plane `y = 0` (boundary 0).
pub const BOTTOM: BoundaryId = 0;
/// The plane `y = 2H` (boundary 1).
pub const TOP: BoundaryId = 1;
/// The cylinder (boundary 2).
pub const CYLINDER: BoundaryId = 2;

/// The drag of the controller's feed-forward (the Newtonian benchmark at blockage 0.5,
/// Alves et al. 2001); only a starting value, the integral corrects it.
pub const FEED_FORWARD_DRAG: f64 = 132.36;

/// Proportional gain `k_p` of the flow-rate controller (module documentation).
pub const CONTROLLER_GAIN: f64 = 3.0;

/// Smallest integral time `τ_i` of the controller, `R/U`.
pub const CONTROLLER_MIN_TIME: f64 = 0.05;

/// Default particle-shifting coefficient `A` ([`SphSystem::set_shifting`]).
///
/// Why 20 (measured 2026-12-24, Newtonian, Re = 0.1, 10 particles per radius, c = 257 U,
/// controller (3, 0.16), K normalised by Ū, against the FEM 132.36): with `A = 0` the wake
/// disorders and the lattice reaching the front stagnation point forms a slowly moving plug,
/// K rises to 150–162 by t = 0.7–1.9; `A = 2` gives K = 131–134 until t ≈ 0.55, then 140–148
/// (the plug: centreline u 18 % low 2 R upstream); `A = 6` gives 136 at t = 1.5; `A = 20`
/// keeps K at 131.3–132.9 over t ∈ [0.6, 1.5] with the centreline speed at ±2 R fore–aft
/// symmetric to 0.5 % (1.007 / 1.012 U, FEM 1.00) and the largest |ρ/ρ₀ − 1| at 0.8 %. The
/// shift per step stays below `A h U Δt |∇C| ≤ 0.1 h`.
pub const DEFAULT_SHIFTING: f64 = 20.0;

/// Target relative density variation `δ` of the sound speed (METHOD.md §4.4).
pub const SOUND_SPEED_DELTA: f64 = 0.01;

/// Cylinder configuration (units in the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CylinderConfig {
    /// `Re = ρ₀UR/η₀` (= `ρ₀`), positive.
    pub re: f64,
    /// `β = η_s/η₀` in `[0, 1]`.
    pub eta_s: f64,
    /// Blockage `R/H` in `(0, 1)`.
    pub blockage: f64,
    /// Cell length `L` in `R`.
    pub cell_length: f64,
    /// Particles per radius `n` (`Δx = R/n`); `n·L` and `2n/b` must be whole numbers.
    pub particles_per_radius: usize,
    /// Kernel.
    pub kernel: Kernel,
    /// Requested time step (`None`: the smallest stability limit).
    pub dt: Option<f64>,
    /// Accept a requested `dt` above the stability limit.
    pub allow_unstable_dt: bool,
    /// Polymer modulus `G_p` (sound speed only).
    pub g_p: f64,
    /// Sound speed `c` in `U`; `None`: the rule of [`CylinderConfig::sound_speed`].
    pub sound_speed: Option<f64>,
    /// Bound on `|ρ/ρ₀ − 1|`.
    pub density_error_limit: f64,
    /// Background pressure rule.
    pub background_pressure: BackgroundPressure,
    /// Viscosity of the viscous time-step limit.
    pub viscous_limit: ViscousLimit,
    /// Proportional gain `k_p` of the flow-rate controller.
    pub controller_gain: f64,
    /// Integral time `τ_i` of the controller (R/U); `None`: [`CylinderConfig::controller_time`].
    pub controller_time: Option<f64>,
    /// Particle-shifting coefficient `A` ([`SphSystem::set_shifting`]; 0: off).
    pub shifting: f64,
    /// Explicit or implicit solvent viscosity ([`crate::sph::implicit`]).
    pub viscosity: Viscosity,
}

impl Default for CylinderConfig {
    fn default() -> Self {
        CylinderConfig {
            re: 0.1,
            eta_s: 1.0,
            blockage: 0.5,
            cell_length: 15.0,
            particles_per_radius: 10,
            kernel: Kernel::Quintic,
            dt: None,
            allow_unstable_dt: false,
            g_p: 0.0,
            sound_speed: None,
            density_error_limit: 0.05,
            background_pressure: BackgroundPressure::default(),
            viscous_limit: ViscousLimit::Total,
            controller_gain: CONTROLLER_GAIN,
            controller_time: None,
            shifting: DEFAULT_SHIFTING,
            viscosity: Viscosity::Explicit,
        }
    }
}

impl CylinderConfig {
    /// `Δx = 1/n`.
    pub fn spacing(&self) -> f64 {
        1.0 / self.particles_per_radius as f64
    }

    /// Half-width `H = R/b`.
    pub fn half_width(&self) -> f64 {
        1.0 / self.blockage
    }

    /// Particle columns `n L` and rows `2n/b` of the lattice.
    pub fn lattice_size(&self) -> (usize, usize) {
        let n = self.particles_per_radius as f64;
        (
            (n * self.cell_length).round() as usize,
            (2.0 * n * self.half_width()).round() as usize,
        )
    }

    /// The controller's feed-forward `G₀ = 3η₀U/H² + K₀η₀U/(2HL)` (force per unit volume).
    pub fn feed_forward_force(&self) -> f64 {
        let h = self.half_width();
        3.0 / (h * h) + FEED_FORWARD_DRAG / (2.0 * h * self.cell_length)
    }

    /// The controller's integral time `τ_i = max(0.05, τ_v)`, `τ_v = ρ₀(2H)²/(π²η₀)`.
    pub fn controller_time(&self) -> f64 {
        if let Some(t) = self.controller_time {
            return t;
        }
        let w = 2.0 * self.half_width();
        CONTROLLER_MIN_TIME.max(self.re * w * w / (std::f64::consts::PI.powi(2)))
    }

    /// The sound speed: the configured value, or METHOD.md §4.4's rule with the scales of the
    /// gap between cylinder and wall, where the flow is fastest and the viscous pressure
    /// largest: velocity `u_g = 1.5 U H/(H − R)` (the Poiseuille maximum of the gap's mean
    /// speed), length `H − R`, `ν₀ = 1/Re`, `|f| = G₀/ρ₀` and the modulus `G_p`, with
    /// `δ = 0.01`, and at least `√(Δp/(ρ₀δ))` for the pressure difference `Δp = K₀η₀U/(2R)`
    /// that carries the drag (K₀ = [`FEED_FORWARD_DRAG`]). Why the last term: at Re = 0.1 the
    /// rule's viscous term alone gives c = 55 U, and the pressure swing around the cylinder
    /// (fore–aft ≈ 60 η₀U/R) then compresses the fluid by more than 5 % (measured at 10
    /// particles per radius: the density guard stopped the run at t = 0.09 R/U); with
    /// c = 250 U the largest fluid |ρ/ρ₀ − 1| stays at 1–2 % to t = 1.5 R/U.
    pub fn sound_speed(&self) -> Result<f64, SphError> {
        if let Some(c) = self.sound_speed {
            return Ok(c);
        }
        let h = self.half_width();
        let c = sound_speed(&SoundSpeedInputs {
            velocity: 1.5 * h / (h - 1.0),
            length: h - 1.0,
            kinematic_viscosity: 1.0 / self.re,
            body_force: self.feed_forward_force() / self.re,
            elastic_modulus: self.g_p,
            rho0: self.re,
            delta: SOUND_SPEED_DELTA,
        })?;
        // The pressure difference that carries the drag, K₀η₀U over the diameter 2R.
        let dp = FEED_FORWARD_DRAG / 2.0;
        Ok(c.max((dp / (self.re * SOUND_SPEED_DELTA)).sqrt()))
    }

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), SphError> {
        if !(self.re.is_finite() && self.re > 0.0) {
            return Err(invalid("re", self.re, "must be positive and finite"));
        }
        if !(self.eta_s.is_finite() && (0.0..=1.0).contains(&self.eta_s)) {
            return Err(invalid("beta", self.eta_s, "must lie in [0, 1]"));
        }
        if !(self.blockage.is_finite() && self.blockage > 0.0 && self.blockage < 0.9) {
            return Err(invalid(
                "blockage",
                self.blockage,
                "R/H must lie in (0, 0.9) (the gap must hold the kernel support)",
            ));
        }
        if self.particles_per_radius < 4 {
            return Err(invalid(
                "particles_per_radius",
                self.particles_per_radius,
                "must be at least 4",
            ));
        }
        let n = self.particles_per_radius as f64;
        if !(self.cell_length.is_finite() && self.cell_length >= 4.0) {
            return Err(invalid(
                "cell_length",
                self.cell_length,
                "must be at least 4 R (the cylinder and its kernel support must fit the cell)",
            ));
        }
        let whole = |v: f64| (v - v.round()).abs() < 1e-9 * v.max(1.0);
        if !whole(n * self.cell_length) {
            return Err(invalid(
                "cell_length",
                self.cell_length,
                &format!(
                    "cell_length × particles_per_radius must be a whole number of columns \
                     (here {})",
                    n * self.cell_length
                ),
            ));
        }
        if !whole(2.0 * n / self.blockage) {
            return Err(invalid(
                "blockage",
                self.blockage,
                &format!(
                    "2 particles_per_radius/blockage must be a whole number of rows (here {})",
                    2.0 * n / self.blockage
                ),
            ));
        }
        if !(self.controller_gain.is_finite() && self.controller_gain >= 0.0) {
            return Err(invalid(
                "controller_gain",
                self.controller_gain,
                "must be finite and non-negative",
            ));
        }
        if let Some(t) = self.controller_time {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid("controller_time", t, "must be positive and finite"));
            }
        }
        if !(self.g_p.is_finite() && self.g_p >= 0.0) {
            return Err(invalid("g_p", self.g_p, "must be finite and non-negative"));
        }
        if let Some(c) = self.sound_speed {
            if !(c.is_finite() && c > 0.0) {
                return Err(invalid("sound_speed", c, "must be positive and finite"));
            }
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
        self.viscosity.validate()
    }
}

/// The flow-rate controller's state (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowController {
    /// Feed-forward force density `G₀`.
    pub feed_forward: f64,
    /// Integral time `τ_i`.
    pub integral_time: f64,
    /// Proportional gain `k_p`.
    pub gain: f64,
    /// The integral `I`.
    pub integral: f64,
}

impl FlowController {
    /// The force density `G = G₀(1 + I + k_p e)` for the relative error `e`.
    pub fn force(&self, e: f64) -> f64 {
        self.feed_forward * (1.0 + self.integral + self.gain * e)
    }
}

/// What the observers read of a cylinder run at one time (units in the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderForces {
    /// Drag coefficient `K = (F_x + G A_cyl)/(η₀Ū)`.
    pub drag: f64,
    /// Lift coefficient `F_y/(η₀Ū)`.
    pub lift: f64,
    /// The force on the cylinder by part (without the `G A_cyl` term).
    pub parts: BoundaryForce,
    /// Mean velocity `Ū`.
    pub mean_velocity: f64,
    /// Body-force density `G = ρ₀g`.
    pub body_force: f64,
}

/// A running cylinder simulation.
#[derive(Clone, Debug)]
pub struct CylinderSim {
    config: CylinderConfig,
    system: SphSystem,
    limits: TimeStepLimits,
    warning: Option<String>,
    controller: FlowController,
    /// `2HL`.
    cell_area: f64,
    /// `A_cyl = 2HL − N_f Δx²`.
    solid_area: f64,
}

/// The evolving state of a [`CylinderSim`] beyond its SPH system (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CylinderState {
    /// The SPH state.
    pub sph: super::SphState,
    /// The controller.
    pub controller: FlowController,
    /// The body force per unit mass the controller set after the last step.
    pub body_force: f64,
}

impl CylinderSim {
    /// Build the lattice, the three boundaries, the parameters and the time step.
    pub fn new(config: &CylinderConfig) -> Result<Self, SphError> {
        config.validate()?;
        let dx = config.spacing();
        let (nx, ny) = config.lattice_size();
        let h_half = config.half_width();
        let lx = nx as f64 * dx;
        let kernel_h = config.kernel.h_over_dx() * dx;
        let rho0 = config.re;
        let mass = rho0 * dx * dx;
        let c = config.sound_speed()?;
        let g0 = config.feed_forward_force();
        let mut limits = TimeStepLimits::with_viscous_limit(
            kernel_h,
            c,
            rho0,
            1.0,
            g0 / rho0,
            &config.viscous_limit,
        )?;
        if config.viscosity.is_implicit() {
            limits = limits.with_implicit_solvent(config.eta_s, &config.viscous_limit);
        }
        let (limits, warning) = limits.with_requested(config.dt, config.allow_unstable_dt)?;
        let circle = Circle::new([0.5 * lx, h_half], 1.0, 0.0)?;
        let mut walls = WallSet::new(vec![
            Plane::horizontal(0.0, true, 0.0)?.into(),
            Plane::horizontal(2.0 * h_half, false, 0.0)?.into(),
            Shape::Circle(circle),
        ]);
        walls.pressure_rule = WallPressureRule::Extrapolate;
        let layers = layers_for_support(config.kernel.support_radius(kernel_h), dx);
        let mut particles = Particles::with_capacity(nx * (ny + 2 * layers));
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                if circle.signed_distance([x, y]) <= 0.0 {
                    continue;
                }
                particles.push(ParticleInit {
                    kind: ParticleKind::Fluid,
                    x,
                    y,
                    vx: 0.0,
                    vy: 0.0,
                    rho: rho0,
                    mass,
                })?;
            }
        }
        let n_fluid = particles.len();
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
            eos: EquationOfState::Linear,
            body_force: [g0 / rho0, 0.0],
            kernel: config.kernel,
            h: kernel_h,
            kappa_correction: true,
            viscous_epsilon: 0.0,
            background_pressure: match config.background_pressure {
                BackgroundPressure::Fixed(p) => p,
                BackgroundPressure::Tension { .. } => 0.0,
            },
            artificial_stress: 0.0,
            spacing: dx,
            viscosity: config.viscosity,
        };
        let guard = StabilityGuard {
            density_error_limit: config.density_error_limit,
        };
        let mut system = SphSystem::new(particles, walls, params, lx, guard)?;
        system.set_shifting(config.shifting)?;
        let cell_area = 2.0 * h_half * lx;
        Ok(CylinderSim {
            config: config.clone(),
            system,
            limits,
            warning,
            controller: FlowController {
                feed_forward: g0,
                integral_time: config.controller_time(),
                gain: config.controller_gain,
                integral: 0.0,
            },
            cell_area,
            solid_area: cell_area - n_fluid as f64 * dx * dx,
        })
    }

    /// One step of [`CylinderSim::dt`], then the controller's update of the body force.
    pub fn step(&mut self) -> Result<(), SphError> {
        let dt = self.limits.dt;
        self.system.step(dt)?;
        let e = 1.0 - self.mean_velocity();
        self.controller.integral += e * dt / self.controller.integral_time;
        let g = self.controller.force(e) / self.config.re;
        self.system.set_body_force([g, 0.0])
    }

    /// The cell-averaged `x`-velocity `Ū = Σ m_a v_x,a/(ρ₀ 2HL)`.
    pub fn mean_velocity(&self) -> f64 {
        let p = self.system.particles();
        let n = p.fluid_count();
        let mut s = 0.0;
        for i in 0..n {
            s += p.mass[i] * p.vx[i];
        }
        s / (self.config.re * self.cell_area)
    }

    /// Drag, lift and the controller's state at the current time.
    pub fn forces(&mut self) -> Result<CylinderForces, SphError> {
        let parts = self.system.boundary_forces()?[CYLINDER as usize];
        let g = self.system.params().body_force[0] * self.config.re;
        let f = parts.total();
        let u = self.mean_velocity();
        // Normalised by Ū once the flow has started (by U while |Ū| < 10⁻³ U: the start).
        let norm = if u.abs() >= 1e-3 { u } else { 1.0 };
        Ok(CylinderForces {
            drag: (f[0] + g * self.solid_area) / norm,
            lift: f[1] / norm,
            parts,
            mean_velocity: u,
            body_force: g,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CylinderConfig {
        &self.config
    }
    /// Simulated time (R/U).
    pub fn time(&self) -> f64 {
        self.system.time()
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.system.steps()
    }
    /// The time step.
    pub fn dt(&self) -> f64 {
        self.limits.dt
    }
    /// The stability limits.
    pub fn limits(&self) -> &TimeStepLimits {
        &self.limits
    }
    /// A warning about a requested unstable step.
    pub fn dt_warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }
    /// `A_cyl = 2HL − N_f Δx²`.
    pub fn solid_area(&self) -> f64 {
        self.solid_area
    }
    /// The controller.
    pub fn controller(&self) -> &FlowController {
        &self.controller
    }
    /// The SPH system.
    pub fn system(&self) -> &SphSystem {
        &self.system
    }
    /// The SPH system, mutable.
    pub fn system_mut(&mut self) -> &mut SphSystem {
        &mut self.system
    }
    /// Fluid particle count.
    pub fn fluid_count(&self) -> usize {
        self.system.particles().fluid_count()
    }
    /// Largest `|ρ/ρ₀ − 1|` over the fluid.
    pub fn max_density_deviation(&self) -> f64 {
        let p = self.system.particles();
        let rho0 = self.system.params().rho0;
        p.rho()[..p.fluid_count()]
            .iter()
            .map(|&r| (r / rho0 - 1.0).abs())
            .fold(0.0, f64::max)
    }

    /// The state for a checkpoint.
    pub fn state(&self) -> CylinderState {
        CylinderState {
            sph: self.system.state(),
            controller: self.controller,
            body_force: self.system.params().body_force[0],
        }
    }

    /// Continue from a state of a simulation built from the same configuration.
    pub fn restore(&mut self, s: CylinderState) -> Result<(), SphError> {
        self.system.restore(s.sph)?;
        self.controller = s.controller;
        self.system.set_body_force([s.body_force, 0.0])
    }
}
