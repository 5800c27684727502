//! The coupled SPH channel (METHOD.md §4.7): an SPH system whose fluid particles each carry
//! configuration fields. One coupled step:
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
use crate::sph::{ChannelConfig, ChannelSim, SphError, SphState};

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

/// An SPH channel with (optionally) configuration fields at every fluid particle.
pub struct CoupledChannel {
    pub sim: ChannelSim,
    pub polymer: Option<PolymerCoupling>,
}

/// The evolving state of a [`CoupledChannel`] (serialisable: checkpoints).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CoupledChannelState {
    pub sph: SphState,
    pub polymer: Option<CouplingState>,
}

impl CoupledChannel {
    /// Build the SPH lattice of `cfg` and, with `polymer = Some((params, Wi))`, equilibrium
    /// fields at every fluid particle (β = `cfg.eta_s`).
    pub fn new(
        cfg: &ChannelConfig,
        polymer: Option<(&PolymerParams, f64)>,
    ) -> Result<Self, SphError> {
        let sim = ChannelSim::new(cfg)?;
        let polymer = polymer.map(|(p, wi)| {
            PolymerCoupling::new(p, sim.fluid_count(), wi, cfg.eta_s, &Self::kappa_of(&sim))
        });
        Ok(CoupledChannel { sim, polymer })
    }

    /// κ at every fluid particle as 3×3 matrices (flow units).
    pub fn kappa_of(sim: &ChannelSim) -> Vec<Mat3> {
        let k = sim.kappa();
        (0..k.xx.len())
            .map(|i| kappa2(k.xx[i], k.xy[i], k.yx[i], k.yy[i]))
            .collect()
    }

    /// One coupled step (see the module documentation).
    pub fn step(&mut self) -> Result<(), CoupledStepError> {
        let t = self.sim.time();
        let sim = &mut self.sim;
        sim.step()
            .map_err(|source| CoupledStepError::Sph { t, source })?;
        let Some(pc) = self.polymer.as_mut() else {
            return Ok(());
        };
        let k = Self::kappa_of(sim);
        let advanced = pc.after_flow_step(&k, sim.dt()).map_err(|source| {
            let particle = source.point();
            let p = sim.particles();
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
            let tau = sim.tau_mut();
            for (i, v) in s.iter().enumerate() {
                tau.xx[i] = v[0];
                tau.yy[i] = v[1];
                tau.xy[i] = v[2];
            }
            sim.sync_wall_tau()
                .map_err(|source| CoupledStepError::WallStress { t, source })?;
        }
        Ok(())
    }
}

impl Solver for CoupledChannel {
    type State = CoupledChannelState;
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
        CoupledChannel::step(self)
    }
    fn state(&self) -> CoupledChannelState {
        CoupledChannelState {
            sph: self.sim.system().state(),
            polymer: self.polymer.as_ref().map(PolymerCoupling::state),
        }
    }
    fn restore(&mut self, s: CoupledChannelState) -> Result<(), CoupledRestoreError> {
        self.sim.system_mut().restore(s.sph)?;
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
