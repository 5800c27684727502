//! The scene file schema as written by users (TOML). Every table denies unknown keys, so a
//! misspelt key is an error that names it. Values are checked in [`super::validate`].

use serde::Deserialize;

/// Whole scene file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a scene file of TOML tables ([scene], [polymer], …)"
)]
pub struct RawScene {
    pub scene: Option<RawSceneTable>,
    pub polymer: Option<RawPolymer>,
    pub observables: Option<RawObservables>,
    pub flow: Option<RawFlow>,
    pub sph: Option<RawSph>,
    pub output: Option<RawOutput>,
    pub geometry: Option<RawGeometry>,
}

/// `[scene]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a [scene] table (kind = \"homogeneous\" | \"couette\" | \"poiseuille\", t_end, …)"
)]
pub struct RawSceneTable {
    pub kind: Option<String>,
    pub flow: Option<String>,
    pub rate: Option<f64>,
    pub t_end: Option<f64>,
    pub dt: Option<f64>,
    pub output_interval: Option<f64>,
    /// Homogeneous: the flow stops at this time (relaxation after cessation).
    pub flow_stop: Option<f64>,
    /// Channel scenes: "sph" (default) or "channel_1d".
    pub solver: Option<String>,
}

/// `[polymer]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a [polymer] table (model, spring, beads, fields, …)"
)]
pub struct RawPolymer {
    pub spring: Option<String>,
    pub b: Option<f64>,
    pub beads: Option<i64>,
    pub fields: Option<i64>,
    pub integrator: Option<String>,
    pub seed: Option<i64>,
    pub tolerance: Option<f64>,
    pub max_sweeps: Option<i64>,
    pub stress_scale: Option<String>,
    pub substeps: Option<i64>,
    pub variance_reduction: Option<String>,
    /// "fields" (default, BCF) or "conformation" (the Oldroyd-B moments, Hookean only).
    pub model: Option<String>,
}

/// `[observables]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an [observables] table (molecular = true | false)"
)]
pub struct RawObservables {
    pub molecular: Option<bool>,
}

/// `[flow]` (channel scenes).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a [flow] table (re, wi, beta)")]
pub struct RawFlow {
    pub re: Option<f64>,
    pub wi: Option<f64>,
    pub beta: Option<f64>,
}

/// `[geometry]` (cylinder scenes).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a [geometry] table (blockage, cell_length)"
)]
pub struct RawGeometry {
    /// R/H.
    pub blockage: Option<f64>,
    /// Periodic cell length in R.
    pub cell_length: Option<f64>,
}

/// `[sph]` (channel and cylinder scenes).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an [sph] table (particles_across or particles_per_radius, kernel, …)"
)]
pub struct RawSph {
    pub particles_across: Option<i64>,
    /// Cylinder scenes: lattice particles per radius.
    pub particles_per_radius: Option<i64>,
    /// Cylinder scenes: the sound speed in U (default from the gap's scales).
    pub sound_speed: Option<f64>,
    pub kernel: Option<String>,
    pub columns: Option<i64>,
    pub dt: Option<f64>,
    pub allow_unstable_dt: Option<bool>,
    pub density_error_limit: Option<f64>,
    pub wall_stress: Option<String>,
    pub transverse_velocity_limit: Option<f64>,
    pub background_pressure: Option<NumberOrWord>,
    pub artificial_stress: Option<f64>,
    pub viscous_limit: Option<String>,
    /// "explicit" (default) or "implicit" solvent viscosity.
    pub viscosity: Option<String>,
    /// Relative residual of the implicit viscous solve.
    pub viscous_tolerance: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an [output] table (significant_figures, bins, probes, vtk, figures)"
)]
pub struct RawOutput {
    /// Significant figures of CSV values (default 10).
    pub significant_figures: Option<i64>,
    /// Number of y-bins of profile.csv (channel scenes).
    pub bins: Option<i64>,
    /// Probe heights for history.csv (channel scenes).
    pub probes: Option<Vec<f64>>,
    /// Write a VTK particle snapshot at every output time (channel SPH scenes).
    pub vtk: Option<bool>,
    /// Write PNG figures of the run's CSVs at its end (default true).
    pub figures: Option<bool>,
}

/// A key that takes a number or a word (`background_pressure = 20.0` or `"auto"`).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum NumberOrWord {
    Number(f64),
    Word(String),
}
