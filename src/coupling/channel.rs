//! The coupled SPH flows (METHOD.md §4.7), the plane channel and the cylinder: an SPH system
//! whose fluid particles each carry configuration fields (or conformation moments). One coupled step:
//!
//! 1. the SPH step (velocity Verlet with τ_p frozen at its value from the previous step);
//! 2. κ at every fluid particle from the new SPH state;
//! 3. the polymer step with κⁿ and κⁿ⁺¹ (or, with substeps, their interval average);
//! 4. when the fields advanced, τ_p written back into the SPH particle arrays and the wall
//!    particles' τ_p refreshed from it.
//!
//! A failure carries its data (time, particle index and position) in a typed error.

use thiserror::Error;

use super::{kappa2, restore_polymer, CouplingState, PolymerCoupling, Solver};
use crate::polymer::snapshot::ShapeMismatch;
use crate::polymer::{Mat3, PolymerError, PolymerParams};
use crate::sph::cylinder::CylinderState;
use crate::sph::{
    BackgroundPressure, ChannelConfig, ChannelSim, CylinderConfig, CylinderSim, SphError, SphState,
    SphSystem,
};

/// Why a coupled step failed (time in L/U).
#[derive(Debug, Error)]
pub enum CoupledStepError {
    #[error("SPH step failed at t = {t:.6} (L/U)")]
    Sph {
        t: f64,
        #[source]
        source: SphError,
    },
    #[error(
        "polymer integration failed at t = {t:.6} (L/U), particle {particle} at (x, y) = ({x:.5}, {y:.5})"
    )]
    Polymer {
        t: f64,
        particle: usize,
        x: f64,
        y: f64,
        #[source]
        source: PolymerError,
    },
    #[error("wall stress at t = {t:.6} (L/U)")]
    WallStress {
        t: f64,
        #[source]
        source: SphError,
    },
}

/// What the coupling needs of an SPH flow (the plane channel, the cylinder): its step, its
/// clock, its particle system and its background-pressure rule.
pub trait ParticleFlow {
    /// The flow's evolving state (checkpoints).
    type State: Clone + std::fmt::Debug + PartialEq + serde::Serialize + serde::de::DeserializeOwned;
    /// One flow step.
    fn advance(&mut self) -> Result<(), SphError>;
    /// Simulated time.
    fn time(&self) -> f64;
    /// Time step.
    fn dt(&self) -> f64;
    /// Steps taken.
    fn step_count(&self) -> u64;
    /// The particle system.
    fn system(&self) -> &SphSystem;
    /// The particle system, mutable.
    fn system_mut(&mut self) -> &mut SphSystem;
    /// How the background pressure follows the polymer stress.
    fn background_rule(&self) -> BackgroundPressure;
    /// The evolving state.
    fn flow_state(&self) -> Self::State;
    /// Continue from a state of a flow built from the same configuration.
    fn restore_flow(&mut self, s: Self::State) -> Result<(), SphError>;
}

impl ParticleFlow for ChannelSim {
    type State = SphState;
    fn advance(&mut self) -> Result<(), SphError> {
        self.step()
    }
    fn time(&self) -> f64 {
        ChannelSim::time(self)
    }
    fn dt(&self) -> f64 {
        ChannelSim::dt(self)
    }
    fn step_count(&self) -> u64 {
        ChannelSim::step_count(self)
    }
    fn system(&self) -> &SphSystem {
        ChannelSim::system(self)
    }
    fn system_mut(&mut self) -> &mut SphSystem {
        ChannelSim::system_mut(self)
    }
    fn background_rule(&self) -> BackgroundPressure {
        self.config().background_pressure
    }
    fn flow_state(&self) -> SphState {
        self.system().state()
    }
    fn restore_flow(&mut self, s: SphState) -> Result<(), SphError> {
        self.system_mut().restore(s)
    }
}

impl ParticleFlow for CylinderSim {
    type State = CylinderState;
    fn advance(&mut self) -> Result<(), SphError> {
        self.step()
    }
    fn time(&self) -> f64 {
        CylinderSim::time(self)
    }
    fn dt(&self) -> f64 {
        CylinderSim::dt(self)
    }
    fn step_count(&self) -> u64 {
        CylinderSim::step_count(self)
    }
    fn system(&self) -> &SphSystem {
        CylinderSim::system(self)
    }
    fn system_mut(&mut self) -> &mut SphSystem {
        CylinderSim::system_mut(self)
    }
    fn background_rule(&self) -> BackgroundPressure {
        self.config().background_pressure
    }
    fn flow_state(&self) -> CylinderState {
        self.state()
    }
    fn restore_flow(&mut self, s: CylinderState) -> Result<(), SphError> {
        self.restore(s)
    }
}

/// An SPH flow with (optionally) configuration fields (or conformation moments) at every
/// fluid particle.
pub struct Coupled<S> {
    pub sim: S,
    pub polymer: Option<PolymerCoupling>,
}

/// The coupled plane channel.
pub type CoupledChannel = Coupled<ChannelSim>;

/// The coupled cylinder.
pub type CoupledCylinder = Coupled<CylinderSim>;

/// The evolving state of a [`Coupled`] flow (serialisable: checkpoints).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CoupledState<F> {
    pub sph: F,
    pub polymer: Option<CouplingState>,
}

/// The state of a [`CoupledChannel`].
pub type CoupledChannelState = CoupledState<SphState>;

impl CoupledChannel {
    /// Build the SPH lattice of `cfg` and, with `polymer = Some((params, Wi))`, equilibrium
    /// fields at every fluid particle (β = `cfg.eta_s`).
    pub fn new(
        cfg: &ChannelConfig,
        polymer: Option<(&PolymerParams, f64)>,
    ) -> Result<Self, SphError> {
        Ok(Coupled::with_polymer(
            ChannelSim::new(cfg)?,
            polymer,
            cfg.eta_s,
        ))
    }
}

impl CoupledCylinder {
    /// Build the cylinder of `cfg` and, with `polymer = Some((params, Wi))`, the polymer at
    /// every fluid particle (β = `cfg.eta_s`).
    pub fn new(
        cfg: &CylinderConfig,
        polymer: Option<(&PolymerParams, f64)>,
    ) -> Result<Self, SphError> {
        Ok(Coupled::with_polymer(
            CylinderSim::new(cfg)?,
            polymer,
            cfg.eta_s,
        ))
    }
}

impl<S: ParticleFlow> Coupled<S> {
    /// Equilibrium polymer at every fluid particle of `sim`.
    pub fn with_polymer(sim: S, polymer: Option<(&PolymerParams, f64)>, beta: f64) -> Self {
        let polymer = polymer.map(|(p, wi)| {
            let k = Self::kappa_of(sim.system());
            PolymerCoupling::new(p, k.len(), wi, beta, &k)
        });
        Coupled { sim, polymer }
    }

    /// κ at every fluid particle as 3×3 matrices (flow units).
    pub fn kappa_of(sys: &SphSystem) -> Vec<Mat3> {
        let k = sys.kappa_view();
        (0..k.xx.len())
            .map(|i| kappa2(k.xx[i], k.xy[i], k.yx[i], k.yy[i]))
            .collect()
    }

    /// One coupled step (see the module documentation).
    pub fn step(&mut self) -> Result<(), CoupledStepError> {
        let t = self.sim.time();
        let sim = &mut self.sim;
        sim.advance()
            .map_err(|source| CoupledStepError::Sph { t, source })?;
        let Some(pc) = self.polymer.as_mut() else {
            return Ok(());
        };
        let k = Self::kappa_of(sim.system());
        let advanced = pc.after_flow_step(&k, sim.dt()).map_err(|source| {
            let particle = source.point();
            let p = sim.system().particles();
            CoupledStepError::Polymer {
                t,
                particle,
                x: p.x()[particle],
                y: p.y()[particle],
                source,
            }
        })?;
        if advanced {
            let s = pc.stress_components();
            let rule = sim.background_rule();
            let sys = sim.system_mut();
            let tau = sys.tau_view_mut();
            for (i, v) in s.iter().enumerate() {
                tau.xx[i] = v[0];
                tau.yy[i] = v[1];
                tau.xy[i] = v[2];
            }
            sys.sync_wall_tau(rule)
                .map_err(|source| CoupledStepError::WallStress { t, source })?;
        }
        Ok(())
    }
}

impl<S: ParticleFlow> Solver for Coupled<S> {
    type State = CoupledState<S::State>;
    type Error = CoupledStepError;
    type RestoreError = CoupledRestoreError;

    fn time(&self) -> f64 {
        self.sim.time()
    }
    fn dt(&self) -> f64 {
        self.sim.dt()
    }
    fn steps(&self) -> u64 {
        self.sim.step_count()
    }
    fn step(&mut self) -> Result<(), CoupledStepError> {
        Coupled::step(self)
    }
    fn state(&self) -> Self::State {
        CoupledState {
            sph: self.sim.flow_state(),
            polymer: self.polymer.as_ref().map(PolymerCoupling::state),
        }
    }
    fn restore(&mut self, s: Self::State) -> Result<(), CoupledRestoreError> {
        self.sim.restore_flow(s.sph)?;
        restore_polymer(self.polymer.as_mut(), s.polymer)?;
        Ok(())
    }
}

/// Why a saved state does not fit a [`CoupledChannel`].
#[derive(Debug, Error)]
pub enum CoupledRestoreError {
    #[error(transparent)]
    Sph(#[from] SphError),
    #[error(transparent)]
    Polymer(#[from] ShapeMismatch),
}
