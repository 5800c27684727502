//! Validated polymer parameters (the `[polymer]` table of a scene, METHOD.md §1, §4): what
//! the chain integrator, the configuration fields and the coupling are built from. The scene
//! layer parses and checks them; everything below it only reads them.

use super::{ChainIntegrator, Scheme, Spring, VarianceReduction};
use crate::analytic::rouse;

/// Stress prefactor convention of coupled flows (METHOD.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StressScale {
    /// Convention A: G_p = (1 − β)/Wi.
    Dumbbell,
    /// Convention B: G_p = (1 − β)/(Wi·C), C = (M²−1)/3 · b/(b+5).
    ZeroShear,
}

/// What the coupled flow carries at each material point (scene key `polymer.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PolymerModel {
    /// Brownian configuration fields (BCF, METHOD.md §2.2): N_f stochastic chains per point.
    #[default]
    Fields,
    /// The exact second moments of Hookean dumbbells or Rouse chains per point (the
    /// Oldroyd-B fluid, multi-mode for M > 2; no noise, no fields): see
    /// [`crate::coupling`]'s "conformation model" section.
    Conformation,
}

impl PolymerModel {
    /// The scene-file spelling.
    pub fn key(&self) -> &'static str {
        match self {
            PolymerModel::Fields => "fields",
            PolymerModel::Conformation => "conformation",
        }
    }
}

/// Validated `[polymer]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct PolymerParams {
    pub spring: Spring,
    pub beads: usize,
    /// N_f configuration fields per point; 0 for [`PolymerModel::Conformation`] (no fields).
    pub fields: usize,
    pub scheme: Scheme,
    pub seed: u64,
    pub tolerance: f64,
    pub max_sweeps: u32,
    pub stress_scale: StressScale,
    pub substeps: usize,
    /// Control variate (`polymer.variance_reduction`, default none).
    pub variance_reduction: VarianceReduction,
    /// `polymer.model` (default fields).
    pub model: PolymerModel,
}

impl PolymerParams {
    /// The integrator these parameters describe.
    pub fn integrator(&self) -> ChainIntegrator {
        let mut i = ChainIntegrator::new(self.spring, self.beads, self.scheme);
        i.tol = self.tolerance;
        i.max_sweeps = self.max_sweeps;
        i
    }

    /// Zero-shear viscosity factor C = (M² − 1)/3 · b/(b + 5) (b → ∞ for Hookean), from
    /// [`rouse::zero_shear_factor`].
    pub fn zero_shear_factor(&self) -> f64 {
        rouse::zero_shear_factor(self.beads, self.spring.extensibility())
    }

    /// Longest Rouse relaxation time λ₁/λ_H = 1/(2 sin²(π/2M)) (Hookean; FENE near
    /// equilibrium), from [`rouse::longest_relaxation`].
    pub fn longest_relaxation(&self) -> f64 {
        rouse::longest_relaxation(self.beads)
    }
}
