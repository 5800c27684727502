//! Typed, validated scene parameters. Every check names the key, the value and the range.

use super::error::SceneError;
use super::fingerprint::Fingerprint;
use super::raw::*;
pub use crate::polymer::params::{PolymerParams, StressScale};
use crate::polymer::{PolymerModel, Scheme, Spring};
use crate::sph::channel::BackgroundPressure;
pub use crate::sph::channel::ChannelKind;
use crate::sph::walls::WallTauRule;

/// Homogeneous flow type; κ̂ = rate × the shape matrix (λ_H units, κ_{αβ} = ∂v_α/∂x_β).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlowType {
    /// v_x = γ̇ y: κ_xy = rate.
    Shear,
    /// diag(ε̇, −ε̇, 0).
    PlanarExtension,
    /// diag(ε̇, −ε̇/2, −ε̇/2).
    UniaxialExtension,
    /// κ = 0 (equilibrium or relaxation).
    None,
}

impl FlowType {
    /// Velocity gradient for a given rate (λ_H units).
    pub fn kappa(&self, rate: f64) -> crate::polymer::Mat3 {
        let mut k = crate::polymer::ZERO3;
        match self {
            FlowType::Shear => k[0][1] = rate,
            FlowType::PlanarExtension => {
                k[0][0] = rate;
                k[1][1] = -rate;
            }
            FlowType::UniaxialExtension => {
                k[0][0] = rate;
                k[1][1] = -0.5 * rate;
                k[2][2] = -0.5 * rate;
            }
            FlowType::None => {}
        }
        k
    }
}

/// Validated homogeneous scene (time in λ_H).
#[derive(Debug, Clone, PartialEq)]
pub struct HomogeneousScene {
    pub flow: FlowType,
    pub rate: f64,
    pub t_end: f64,
    pub dt: f64,
    pub output_interval: f64,
    pub flow_stop: Option<f64>,
    pub polymer: PolymerParams,
    pub molecular: bool,
    pub significant_figures: usize,
    /// `[output] figures`: PNG figures of the CSVs at the end of the run (default true).
    pub figures: bool,
    /// Total steps.
    pub steps: u64,
    /// Steps between output rows.
    pub output_every: u64,
    /// The keys a checkpoint must agree on to be resumed from (see [`Fingerprint`]).
    pub fingerprint: Fingerprint,
}

/// Which discretisation a channel scene uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelSolver {
    Sph,
    Channel1d,
}

/// SPH kernel choice as written in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelChoice {
    Quintic,
    WendlandC2,
}

/// Default `[sph] transverse_velocity_limit` (U): the exact channel flows have v = 0; stable
/// SPH runs stay at bin-averaged |v| ≤ 3·10⁻⁴ U (measured 2026-12-15 on every committed scene),
/// while the tensile instability grows through 10⁻² U within about one L/U of its onset.
pub const DEFAULT_TRANSVERSE_VELOCITY_LIMIT: f64 = 1e-2;

/// Smallest `[sph] viscous_tolerance`: the tightest tolerance the verification runs use
/// (`verification/sph_implicit_viscosity.rs`, reached in ≤ 25 iterations); much below it the
/// residual's round-off floor (~10⁻¹⁶ × the condition number) comes within reach.
pub const VISCOUS_TOLERANCE_MIN: f64 = 1e-12;

/// Largest `[sph] viscous_tolerance`: at 10⁻³ the solve error (5.7·10⁻³ U at 20 across,
/// Re = 0.1, t = 0.01, measured 2026-12-24) is as large as backward Euler's time error at
/// the CFL step; above it the solve would dominate the error.
pub const VISCOUS_TOLERANCE_MAX: f64 = 1e-3;

/// Validated channel (Couette / Poiseuille) scene; time in L/U.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelScene {
    pub kind: ChannelKind,
    pub solver: ChannelSolver,
    pub t_end: f64,
    pub output_interval: f64,
    pub re: f64,
    /// Wi = λ_H U/L (None: Newtonian).
    pub wi: Option<f64>,
    /// β = η_s/η₀ (1 for Newtonian).
    pub beta: f64,
    pub polymer: Option<PolymerParams>,
    pub molecular: bool,
    pub particles_across: usize,
    pub kernel: KernelChoice,
    pub columns: Option<usize>,
    pub dt: Option<f64>,
    pub allow_unstable_dt: bool,
    pub density_error_limit: f64,
    /// Stop when a bin-averaged |v| exceeds this (U; `[sph] transverse_velocity_limit`).
    pub transverse_velocity_limit: f64,
    /// Polymer stress of the wall particles (`[sph] wall_stress`).
    pub wall_stress: WallTauRule,
    /// Background pressure (`[sph] background_pressure`).
    pub background_pressure: BackgroundPressure,
    /// Monaghan artificial-stress coefficient (`[sph] artificial_stress`).
    pub artificial_stress: f64,
    /// `[sph] viscous_limit = "solvent"`: the viscous time-step limit with the solvent
    /// viscosity plus the polymer's response within one polymer step
    /// ([`crate::sph::ViscousLimit::Solvent`]); false (`"total"`, default): the total η₀.
    pub solvent_viscous_limit: bool,
    /// `[sph] viscosity` (`"explicit"`, default, or `"implicit"`) with `viscous_tolerance`
    /// ([`crate::sph::Viscosity`]).
    pub viscosity: crate::sph::Viscosity,
    pub bins: usize,
    pub probes: Vec<f64>,
    pub vtk: bool,
    pub significant_figures: usize,
    /// `[output] figures`: PNG figures of the CSVs at the end of the run (default true).
    pub figures: bool,
    /// The keys a checkpoint must agree on to be resumed from (see [`Fingerprint`]).
    pub fingerprint: Fingerprint,
}

/// Validated cylinder scene (units R, U, η₀: time R/U, stress η₀U/R).
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderScene {
    pub t_end: f64,
    pub output_interval: f64,
    /// Re = ρUR/η₀, U the mean velocity.
    pub re: f64,
    /// Wi = λU/R (None: Newtonian).
    pub wi: Option<f64>,
    /// β = η_s/η₀.
    pub beta: f64,
    pub polymer: Option<PolymerParams>,
    /// R/H.
    pub blockage: f64,
    /// Cell length in R.
    pub cell_length: f64,
    pub particles_per_radius: usize,
    pub kernel: KernelChoice,
    pub dt: Option<f64>,
    pub allow_unstable_dt: bool,
    pub density_error_limit: f64,
    /// `[sph] sound_speed` (U); None: the rule of [`crate::sph::CylinderConfig::sound_speed`].
    pub sound_speed: Option<f64>,
    pub background_pressure: BackgroundPressure,
    /// `[sph] viscosity` (explicit or implicit solvent viscosity).
    pub viscosity: crate::sph::Viscosity,
    pub vtk: bool,
    pub significant_figures: usize,
    pub figures: bool,
    pub fingerprint: Fingerprint,
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub enum Scene {
    Homogeneous(HomogeneousScene),
    Channel(ChannelScene),
    Cylinder(CylinderScene),
}

fn req<T: Clone>(v: &Option<T>, key: &str, allowed: &str) -> Result<T, SceneError> {
    v.clone().ok_or_else(|| SceneError::missing(key, allowed))
}

fn check_f64(
    v: f64,
    key: &str,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<f64, SceneError> {
    if v.is_finite() && ok(v) {
        Ok(v)
    } else {
        Err(SceneError::range(key, v, allowed))
    }
}

fn check_int(v: i64, key: &str, lo: i64, hi: i64) -> Result<i64, SceneError> {
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(SceneError::range(
            key,
            v,
            &format!(
                "integer {lo} ≤ {key_short} ≤ {hi}",
                key_short = key.rsplit('.').next().unwrap_or(key)
            ),
        ))
    }
}

fn reject<T: std::fmt::Debug>(v: &Option<T>, key: &str, why: &str) -> Result<(), SceneError> {
    match v {
        Some(x) => Err(SceneError::conflict(key, format!("{x:?}"), why)),
        None => Ok(()),
    }
}

/// Like [`reject`] for a whole table: the value is shown as the table, not as its Rust form.
fn reject_table<T>(v: &Option<T>, table: &str, why: &str) -> Result<(), SceneError> {
    match v {
        Some(_) => Err(SceneError::conflict(
            table,
            format!("a [{table}] table"),
            why,
        )),
        None => Ok(()),
    }
}

/// Steps per interval, requiring the interval to be a whole number of steps.
fn whole_steps(interval: f64, dt: f64, key: &str) -> Result<u64, SceneError> {
    let n = (interval / dt).round();
    if n < 1.0 || ((n * dt - interval).abs() > 1e-6 * interval.abs().max(dt)) {
        return Err(SceneError::range(
            key,
            interval,
            &format!(
                "a positive whole multiple of dt = {dt} (nearest: {})",
                (n.max(1.0)) * dt
            ),
        ));
    }
    Ok(n as u64)
}

/// `[output] figures` (default true; the TOML type check makes anything but a boolean an
/// error naming the key).
fn figures_flag(raw: &RawScene) -> bool {
    raw.output.as_ref().and_then(|o| o.figures).unwrap_or(true)
}

/// The scene kinds.
const KIND_ALLOWED: &str = "\"homogeneous\" | \"couette\" | \"poiseuille\" | \"cylinder\"";

/// Parse and validate scene text. Nothing is written.
pub fn parse_scene(text: &str) -> Result<Scene, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
    let st = raw.scene.clone().ok_or_else(|| {
        SceneError::missing(
            "scene",
            "a [scene] table with kind = \"homogeneous\" | \"couette\" | \"poiseuille\" | \"cylinder\"",
        )
    })?;
    let kind = req(&st.kind, "scene.kind", KIND_ALLOWED)?;
    let fp = Fingerprint::of_text(text)?;
    match kind.as_str() {
        "homogeneous" => Ok(Scene::Homogeneous(homogeneous(&raw, &st, fp)?)),
        "couette" => Ok(Scene::Channel(channel(
            &raw,
            &st,
            ChannelKind::Couette,
            fp,
        )?)),
        "poiseuille" => Ok(Scene::Channel(channel(
            &raw,
            &st,
            ChannelKind::Poiseuille,
            fp,
        )?)),
        "cylinder" => Ok(Scene::Cylinder(cylinder(&raw, &st, fp)?)),
        other => Err(SceneError::range(
            "scene.kind",
            format!("\"{other}\""),
            KIND_ALLOWED,
        )),
    }
}

fn sig_figs(raw: &RawScene) -> Result<usize, SceneError> {
    match raw.output.as_ref().and_then(|o| o.significant_figures) {
        Some(v) => Ok(check_int(v, "output.significant_figures", 3, 17)? as usize),
        None => Ok(10),
    }
}

/// Allowed values of `polymer.model`.
const MODEL_ALLOWED: &str = "\"fields\" (Brownian configuration fields) | \"conformation\" (the exact Hookean second moments: the Oldroyd-B fluid; channel scenes)";

/// `polymer.model`, and the keys the conformation model refuses: it has no fields, no noise
/// and no corrector, and its moment equation is closed only for Hookean springs.
fn polymer_model(p: &RawPolymer, channel: bool) -> Result<PolymerModel, SceneError> {
    let model = match p.model.as_deref() {
        None | Some("fields") => PolymerModel::Fields,
        Some("conformation") => PolymerModel::Conformation,
        Some(o) => {
            return Err(SceneError::range(
                "polymer.model",
                format!("\"{o}\""),
                MODEL_ALLOWED,
            ))
        }
    };
    if model == PolymerModel::Fields {
        return Ok(model);
    }
    if !channel {
        return Err(SceneError::conflict(
            "polymer.model",
            "\"conformation\"",
            "the homogeneous driver advances configuration fields only; model = \"conformation\" applies to channel scenes (kind = \"couette\" | \"poiseuille\"), so use model = \"fields\" here",
        ));
    }
    let needs_fields = "applies to model = \"fields\" only: model = \"conformation\" carries the exact second moments, with no configuration fields, noise or corrector";
    if let Some(s) = p.spring.as_deref() {
        if s != "hookean" {
            return Err(SceneError::conflict(
                "polymer.spring",
                format!("\"{s}\""),
                "model = \"conformation\" needs spring = \"hookean\" (the second-moment equation of FENE springs is not closed); use model = \"fields\" for FENE",
            ));
        }
    }
    reject(&p.fields, "polymer.fields", needs_fields)?;
    reject(&p.seed, "polymer.seed", needs_fields)?;
    reject(&p.tolerance, "polymer.tolerance", needs_fields)?;
    reject(&p.max_sweeps, "polymer.max_sweeps", needs_fields)?;
    match p.variance_reduction.as_deref() {
        None | Some("none") => {}
        Some(o) => {
            return Err(SceneError::conflict(
                "polymer.variance_reduction",
                format!("\"{o}\""),
                "model = \"conformation\" is exact (no statistical error to reduce): allowed \"none\"; a control variate needs model = \"fields\"",
            ))
        }
    }
    Ok(model)
}

fn polymer(p: &RawPolymer, channel: bool) -> Result<PolymerParams, SceneError> {
    let model = polymer_model(p, channel)?;
    let spring_s = req(&p.spring, "polymer.spring", "\"hookean\" | \"fene\"")?;
    let spring = match spring_s.as_str() {
        "hookean" => {
            reject(&p.b, "polymer.b", "b applies only to spring = \"fene\"")?;
            Spring::Hookean
        }
        "fene" => {
            let b = req(
                &p.b,
                "polymer.b",
                "required for spring = \"fene\": 0 < b ≤ 1e8",
            )?;
            Spring::Fene {
                b: check_f64(b, "polymer.b", |b| b > 0.0 && b <= 1e8, "0 < b ≤ 1e8")?,
            }
        }
        o => {
            return Err(SceneError::range(
                "polymer.spring",
                format!("\"{o}\""),
                "\"hookean\" | \"fene\"",
            ))
        }
    };
    let beads = check_int(
        req(&p.beads, "polymer.beads", "integer M ≥ 2")?,
        "polymer.beads",
        2,
        1000,
    )? as usize;
    let fields = match model {
        PolymerModel::Conformation => 0,
        PolymerModel::Fields => check_int(
            req(&p.fields, "polymer.fields", "integer N_f ≥ 2")?,
            "polymer.fields",
            2,
            100_000_000,
        )? as usize,
    };
    let scheme = match p.integrator.as_deref().unwrap_or("semi_implicit") {
        "semi_implicit" => Scheme::SemiImplicit,
        "trapezoidal" => Scheme::Trapezoidal,
        "euler" => Scheme::Euler,
        o => {
            return Err(SceneError::range(
                "polymer.integrator",
                format!("\"{o}\""),
                "\"semi_implicit\" | \"trapezoidal\" | \"euler\"",
            ))
        }
    };
    let seed = check_int(p.seed.unwrap_or(1), "polymer.seed", 0, i64::MAX)? as u64;
    let tolerance = check_f64(
        p.tolerance.unwrap_or(1e-10),
        "polymer.tolerance",
        |t| t > 0.0 && t <= 1e-2,
        "0 < tolerance ≤ 1e-2",
    )?;
    let max_sweeps = check_int(
        p.max_sweeps.unwrap_or(200),
        "polymer.max_sweeps",
        1,
        100_000,
    )? as u32;
    let stress_scale = match p.stress_scale.as_deref() {
        None | Some("dumbbell") => StressScale::Dumbbell,
        Some("zero_shear") => StressScale::ZeroShear,
        Some(o) => {
            return Err(SceneError::range(
                "polymer.stress_scale",
                format!("\"{o}\""),
                "\"dumbbell\" | \"zero_shear\"",
            ))
        }
    };
    if !channel {
        reject(
            &p.stress_scale,
            "polymer.stress_scale",
            "homogeneous scenes report τ_p in n k T; stress_scale applies to channel scenes",
        )?;
        reject(
            &p.substeps,
            "polymer.substeps",
            "substeps applies to channel scenes",
        )?;
    }
    let substeps = check_int(p.substeps.unwrap_or(1), "polymer.substeps", 1, 10_000)? as usize;
    let variance_reduction = match p.variance_reduction.as_deref() {
        None | Some("none") => crate::polymer::VarianceReduction::None,
        Some("equilibrium") => crate::polymer::VarianceReduction::Equilibrium,
        Some("hookean") => crate::polymer::VarianceReduction::Hookean,
        Some(o) => {
            return Err(SceneError::range(
                "polymer.variance_reduction",
                format!("\"{o}\""),
                "\"none\" | \"equilibrium\" | \"hookean\"",
            ))
        }
    };
    Ok(PolymerParams {
        spring,
        beads,
        fields,
        scheme,
        seed,
        tolerance,
        max_sweeps,
        stress_scale,
        substeps,
        variance_reduction,
        model,
    })
}

fn homogeneous(
    raw: &RawScene,
    st: &RawSceneTable,
    fingerprint: Fingerprint,
) -> Result<HomogeneousScene, SceneError> {
    reject_table(
        &raw.flow,
        "flow",
        "the [flow] table applies to channel scenes; homogeneous scenes use scene.rate",
    )?;
    reject_table(&raw.sph, "sph", "a homogeneous scene has no SPH")?;
    reject(&st.solver, "scene.solver", "applies to channel scenes")?;
    if let Some(o) = &raw.output {
        reject(&o.bins, "output.bins", "applies to channel scenes")?;
        reject(&o.probes, "output.probes", "applies to channel scenes")?;
        reject(&o.vtk, "output.vtk", "applies to channel SPH scenes")?;
    }
    let flow_s = req(
        &st.flow,
        "scene.flow",
        "\"shear\" | \"planar_extension\" | \"uniaxial_extension\" | \"none\"",
    )?;
    let flow = match flow_s.as_str() {
        "shear" => FlowType::Shear,
        "planar_extension" => FlowType::PlanarExtension,
        "uniaxial_extension" => FlowType::UniaxialExtension,
        "none" => FlowType::None,
        o => {
            return Err(SceneError::range(
                "scene.flow",
                format!("\"{o}\""),
                "\"shear\" | \"planar_extension\" | \"uniaxial_extension\" | \"none\"",
            ))
        }
    };
    let rate = if flow == FlowType::None {
        match st.rate {
            Some(r) if r != 0.0 => {
                return Err(SceneError::conflict(
                    "scene.rate",
                    r,
                    "flow = \"none\" has no rate (omit it or set 0)",
                ))
            }
            _ => 0.0,
        }
    } else {
        let r = req(
            &st.rate,
            "scene.rate",
            "Weissenberg number rate × λ_H, |rate| ≤ 1e6",
        )?;
        check_f64(r, "scene.rate", |r| r.abs() <= 1e6, "finite, |rate| ≤ 1e6")?
    };
    let t_end = check_f64(
        req(&st.t_end, "scene.t_end", "t_end > 0 in λ_H")?,
        "scene.t_end",
        |t| t > 0.0,
        "t_end > 0 (λ_H)",
    )?;
    let dt = check_f64(
        req(&st.dt, "scene.dt", "0 < dt ≤ 1 in λ_H")?,
        "scene.dt",
        |d| d > 0.0 && d <= 1.0,
        "0 < dt ≤ 1 (λ_H)",
    )?;
    if t_end < dt {
        return Err(SceneError::range(
            "scene.t_end",
            t_end,
            &format!("t_end ≥ dt = {dt}"),
        ));
    }
    let steps = whole_steps(t_end, dt, "scene.t_end")?;
    if steps > 10_000_000_000 {
        return Err(SceneError::range(
            "scene.dt",
            dt,
            "at most 1e10 steps: dt ≥ t_end/1e10",
        ));
    }
    let output_interval = check_f64(
        req(
            &st.output_interval,
            "scene.output_interval",
            "dt ≤ output_interval ≤ t_end",
        )?,
        "scene.output_interval",
        |o| o >= dt * (1.0 - 1e-9) && o <= t_end * (1.0 + 1e-9),
        &format!("dt = {dt} ≤ output_interval ≤ t_end = {t_end}"),
    )?;
    let output_every = whole_steps(output_interval, dt, "scene.output_interval")?;
    let flow_stop = match st.flow_stop {
        None => None,
        Some(fs) => {
            let fs = check_f64(
                fs,
                "scene.flow_stop",
                |f| f > 0.0 && f <= t_end,
                &format!("0 < flow_stop ≤ t_end = {t_end}"),
            )?;
            whole_steps(fs, dt, "scene.flow_stop")?;
            Some(fs)
        }
    };
    let p = raw.polymer.as_ref().ok_or_else(|| {
        SceneError::missing("polymer", "a [polymer] table (spring, beads, fields, …)")
    })?;
    let polymer = polymer(p, false)?;
    let bytes = polymer.fields as f64 * (polymer.beads - 1) as f64 * 3.0 * 8.0 * 2.0;
    if bytes > 8.0e9 {
        return Err(SceneError::range(
            "polymer.fields",
            polymer.fields,
            "fields × (beads − 1) small enough for ≤ 8 GB of connector storage",
        ));
    }
    let molecular = raw
        .observables
        .as_ref()
        .and_then(|o| o.molecular)
        .unwrap_or(false);
    Ok(HomogeneousScene {
        flow,
        rate,
        t_end,
        dt,
        output_interval,
        flow_stop,
        polymer,
        molecular,
        significant_figures: sig_figs(raw)?,
        figures: figures_flag(raw),
        steps,
        output_every,
        fingerprint,
    })
}

/// `[flow] wi, beta` and `[polymer]` of a flow scene (channel or cylinder): Wi and β are
/// required with a polymer and refused (β ≠ 1) without.
fn flow_polymer(
    raw: &RawScene,
    fl: &crate::scene::raw::RawFlow,
) -> Result<(Option<f64>, f64, Option<PolymerParams>), SceneError> {
    let out = match &raw.polymer {
        Some(p) => {
            let wi = check_f64(
                req(
                    &fl.wi,
                    "flow.wi",
                    "Wi = λ_H U/L > 0 (required with [polymer])",
                )?,
                "flow.wi",
                |w| w > 0.0 && w <= 1e4,
                "0 < wi ≤ 1e4",
            )?;
            let beta = check_f64(
                req(
                    &fl.beta,
                    "flow.beta",
                    "0 < β = η_s/η₀ < 1 (required with [polymer])",
                )?,
                "flow.beta",
                |b| b > 0.0 && b < 1.0,
                "0 < beta < 1",
            )?;
            (Some(wi), beta, Some(polymer(p, true)?))
        }
        None => {
            reject(
                &fl.wi,
                "flow.wi",
                "a Newtonian scene (no [polymer] table) has no Weissenberg number",
            )?;
            if let Some(b) = fl.beta {
                if b != 1.0 {
                    return Err(SceneError::conflict(
                        "flow.beta",
                        b,
                        "a Newtonian scene (no [polymer] table) has beta = 1",
                    ));
                }
            }
            (None, 1.0, None)
        }
    };
    Ok(out)
}

/// `[sph] kernel`.
fn kernel_key(sph: &crate::scene::raw::RawSph) -> Result<KernelChoice, SceneError> {
    Ok(match sph.kernel.as_deref().unwrap_or("quintic") {
        "quintic" => KernelChoice::Quintic,
        "wendland_c2" => KernelChoice::WendlandC2,
        o => {
            return Err(SceneError::range(
                "sph.kernel",
                format!("\"{o}\""),
                "\"quintic\" | \"wendland_c2\"",
            ))
        }
    })
}

/// `[sph] dt, allow_unstable_dt, density_error_limit`.
fn step_keys(
    sph: &crate::scene::raw::RawSph,
    t_end: f64,
) -> Result<(Option<f64>, bool, f64), SceneError> {
    let dt = match sph.dt {
        Some(d) => Some(check_f64(
            d,
            "sph.dt",
            |d| d > 0.0 && d <= t_end,
            &format!("0 < dt ≤ t_end = {t_end} (scene time units)"),
        )?),
        None => None,
    };
    let allow_unstable_dt = sph.allow_unstable_dt.unwrap_or(false);
    if allow_unstable_dt && dt.is_none() {
        return Err(SceneError::conflict(
            "sph.allow_unstable_dt",
            true,
            "only meaningful together with an explicit sph.dt",
        ));
    }
    let density_error_limit = check_f64(
        sph.density_error_limit.unwrap_or(0.05),
        "sph.density_error_limit",
        |d| d > 0.0 && d < 1.0,
        "0 < density_error_limit < 1",
    )?;
    Ok((dt, allow_unstable_dt, density_error_limit))
}

/// `[sph] background_pressure`.
fn background_pressure_key(
    sph: &crate::scene::raw::RawSph,
) -> Result<BackgroundPressure, SceneError> {
    let bp_allowed = "\"auto\" (1.5 × the largest principal polymer stress seen) or a number 0 ≤ p_b ≤ 1e6 (η₀U/L)";
    Ok(match &sph.background_pressure {
        None => BackgroundPressure::default(),
        Some(NumberOrWord::Word(w)) if w == "auto" => BackgroundPressure::default(),
        Some(NumberOrWord::Word(w)) => {
            return Err(SceneError::range(
                "sph.background_pressure",
                format!("\"{w}\""),
                bp_allowed,
            ))
        }
        Some(NumberOrWord::Number(v)) => BackgroundPressure::Fixed(check_f64(
            *v,
            "sph.background_pressure",
            |p| (0.0..=1e6).contains(&p),
            bp_allowed,
        )?),
    })
}

/// `[sph] viscosity, viscous_tolerance`.
fn viscosity_key(sph: &crate::scene::raw::RawSph) -> Result<crate::sph::Viscosity, SceneError> {
    Ok(match sph.viscosity.as_deref().unwrap_or("explicit") {
        "explicit" => {
            if let Some(t) = sph.viscous_tolerance {
                return Err(SceneError::conflict(
                    "sph.viscous_tolerance",
                    t,
                    "only meaningful with sph.viscosity = \"implicit\"",
                ));
            }
            crate::sph::Viscosity::Explicit
        }
        "implicit" => crate::sph::Viscosity::Implicit {
            tolerance: check_f64(
                sph.viscous_tolerance
                    .unwrap_or(crate::sph::implicit::DEFAULT_TOLERANCE),
                "sph.viscous_tolerance",
                |t| (VISCOUS_TOLERANCE_MIN..=VISCOUS_TOLERANCE_MAX).contains(&t),
                &format!(
                    "{VISCOUS_TOLERANCE_MIN:e} ≤ viscous_tolerance ≤ {VISCOUS_TOLERANCE_MAX:e} (relative residual of the implicit viscous solve)"
                ),
            )?,
            max_iterations: crate::sph::implicit::DEFAULT_MAX_ITERATIONS,
        },
        o => {
            return Err(SceneError::range(
                "sph.viscosity",
                format!("\"{o}\""),
                "\"explicit\" (in the rates, Δt ≤ 0.125 h²ρ₀/η) | \"implicit\" (backward Euler by a Krylov solve; Δt set by the CFL and body-force limits)",
            ))
        }
    })
}

/// `[scene] t_end, output_interval` of a flow scene, with the scene's time unit in the
/// messages.
fn time_keys(st: &RawSceneTable, unit: &str) -> Result<(f64, f64), SceneError> {
    let t_end = check_f64(
        req(&st.t_end, "scene.t_end", &format!("t_end > 0 in {unit}"))?,
        "scene.t_end",
        |t| t > 0.0 && t <= 1e6,
        &format!("0 < t_end ≤ 1e6 ({unit})"),
    )?;
    let output_interval = check_f64(
        req(
            &st.output_interval,
            "scene.output_interval",
            "0 < output_interval ≤ t_end",
        )?,
        "scene.output_interval",
        |o| o > 0.0 && o <= t_end * (1.0 + 1e-9),
        &format!("0 < output_interval ≤ t_end = {t_end}"),
    )?;
    Ok((t_end, output_interval))
}

fn channel(
    raw: &RawScene,
    st: &RawSceneTable,
    kind: ChannelKind,
    fingerprint: Fingerprint,
) -> Result<ChannelScene, SceneError> {
    reject(&st.flow, "scene.flow", "channel scenes have their flow set by the walls/body force; scene.flow applies to kind = \"homogeneous\"")?;
    reject(
        &st.rate,
        "scene.rate",
        "applies to kind = \"homogeneous\"; channel scenes use [flow] wi",
    )?;
    reject(
        &st.dt,
        "scene.dt",
        "channel scenes choose dt from the stability limits; set [sph] dt to force a smaller one",
    )?;
    reject(
        &st.flow_stop,
        "scene.flow_stop",
        "applies to kind = \"homogeneous\"",
    )?;
    let solver = match st.solver.as_deref().unwrap_or("sph") {
        "sph" => ChannelSolver::Sph,
        "channel_1d" => ChannelSolver::Channel1d,
        o => {
            return Err(SceneError::range(
                "scene.solver",
                format!("\"{o}\""),
                "\"sph\" | \"channel_1d\"",
            ))
        }
    };
    let (t_end, output_interval) = time_keys(st, "L/U")?;
    let fl = raw.flow.clone().ok_or_else(|| {
        SceneError::missing(
            "flow",
            "a [flow] table with re (and wi, beta for a polymer)",
        )
    })?;
    let re = check_f64(
        req(&fl.re, "flow.re", "Re = ρUL/η₀ > 0")?,
        "flow.re",
        |r| r > 0.0 && r <= 1e4,
        "0 < re ≤ 1e4",
    )?;
    let (wi, beta, polymer) = flow_polymer(raw, &fl)?;
    let sph = raw.sph.clone().unwrap_or_default();
    let particles_across = check_int(
        req(
            &sph.particles_across,
            "sph.particles_across",
            "integer 4 ≤ N ≤ 2000",
        )?,
        "sph.particles_across",
        4,
        2000,
    )? as usize;
    let kernel = kernel_key(&sph)?;
    let columns = match sph.columns {
        Some(c) => Some(check_int(c, "sph.columns", 1, 100_000)? as usize),
        None => None,
    };
    let (dt, allow_unstable_dt, density_error_limit) = step_keys(&sph, t_end)?;
    let wall_stress = match sph.wall_stress.as_deref().unwrap_or("extrapolate") {
        "extrapolate" => WallTauRule::Extrapolate,
        "mirror" => WallTauRule::Mirror,
        o => {
            return Err(SceneError::range(
                "sph.wall_stress",
                format!("\"{o}\""),
                "\"extrapolate\" | \"mirror\"",
            ))
        }
    };
    let background_pressure = background_pressure_key(&sph)?;
    let artificial_stress = check_f64(
        sph.artificial_stress.unwrap_or(0.0),
        "sph.artificial_stress",
        |e| (0.0..=1.0).contains(&e),
        "0 ≤ artificial_stress ≤ 1",
    )?;
    let solvent_viscous_limit = match sph.viscous_limit.as_deref().unwrap_or("total") {
        "total" => false,
        "solvent" => true,
        o => {
            return Err(SceneError::range(
                "sph.viscous_limit",
                format!("\"{o}\""),
                "\"total\" (0.125 h²ρ₀/η₀) | \"solvent\" (0.125 h²ρ₀/η_v, η_v = η_s + the polymer's response within one polymer step)",
            ))
        }
    };
    let viscosity = viscosity_key(&sph)?;
    let transverse_velocity_limit = check_f64(
        sph.transverse_velocity_limit
            .unwrap_or(DEFAULT_TRANSVERSE_VELOCITY_LIMIT),
        "sph.transverse_velocity_limit",
        |v| v > 0.0 && v <= 1e3,
        "0 < transverse_velocity_limit ≤ 1e3 (U)",
    )?;
    let out = raw.output.clone().unwrap_or_default();
    let bins = match out.bins {
        Some(b) => {
            let b = check_int(b, "output.bins", 1, 100_000)? as usize;
            if b > particles_across {
                return Err(SceneError::range("output.bins", b, &format!("1 ≤ bins ≤ particles_across = {particles_across} (at most one bin per particle layer)")));
            }
            b
        }
        None => particles_across,
    };
    let probes = out.probes.clone().unwrap_or_else(|| vec![0.25, 0.5, 0.75]);
    for (i, &y) in probes.iter().enumerate() {
        check_f64(
            y,
            &format!("output.probes[{i}]"),
            |y| y > 0.0 && y < 1.0,
            "0 < y < 1 (channel height L = 1)",
        )?;
    }
    let molecular = raw
        .observables
        .as_ref()
        .and_then(|o| o.molecular)
        .unwrap_or(false);
    if molecular
        && polymer
            .as_ref()
            .is_some_and(|p| p.model == PolymerModel::Conformation)
    {
        return Err(SceneError::conflict(
            "observables.molecular",
            true,
            "molecular observables (stretch, orientation angle, thickness) are sampled from configuration fields: use model = \"fields\", or molecular = false with model = \"conformation\"",
        ));
    }
    if molecular && polymer.is_none() {
        return Err(SceneError::conflict(
            "observables.molecular",
            true,
            "a Newtonian scene has no molecules",
        ));
    }
    let vtk = out.vtk.unwrap_or(false);
    if vtk && solver == ChannelSolver::Channel1d {
        return Err(SceneError::conflict(
            "output.vtk",
            true,
            "the 1-D channel solver has no particles",
        ));
    }
    Ok(ChannelScene {
        kind,
        solver,
        t_end,
        output_interval,
        re,
        wi,
        beta,
        polymer,
        molecular,
        particles_across,
        kernel,
        columns,
        dt,
        allow_unstable_dt,
        density_error_limit,
        transverse_velocity_limit,
        wall_stress,
        background_pressure,
        artificial_stress,
        solvent_viscous_limit,
        viscosity,
        bins,
        probes,
        vtk,
        significant_figures: sig_figs(raw)?,
        figures: figures_flag(raw),
        fingerprint,
    })
}

/// A cylinder scene: `[scene] t_end, output_interval`, `[flow] re (wi, beta)`, `[geometry]
/// blockage, cell_length`, `[sph] particles_per_radius, kernel, dt, sound_speed, …`,
/// `[polymer]` as in channel scenes.
fn cylinder(
    raw: &RawScene,
    st: &RawSceneTable,
    fingerprint: Fingerprint,
) -> Result<CylinderScene, SceneError> {
    let homogeneous_only = "applies to kind = \"homogeneous\"";
    reject(&st.flow, "scene.flow", homogeneous_only)?;
    reject(&st.rate, "scene.rate", homogeneous_only)?;
    reject(&st.flow_stop, "scene.flow_stop", homogeneous_only)?;
    reject(
        &st.dt,
        "scene.dt",
        "cylinder scenes choose dt from the stability limits; set [sph] dt to force a smaller one",
    )?;
    reject(
        &st.solver,
        "scene.solver",
        "the cylinder is solved by SPH only (the 1-D solver is for channels)",
    )?;
    let (t_end, output_interval) = time_keys(st, "R/U")?;
    let fl = raw.flow.clone().ok_or_else(|| {
        SceneError::missing(
            "flow",
            "a [flow] table with re = ρUR/η₀ (and wi = λU/R, beta for a polymer)",
        )
    })?;
    let re = check_f64(
        req(&fl.re, "flow.re", "Re = ρUR/η₀ > 0")?,
        "flow.re",
        |r| r > 0.0 && r <= 100.0,
        "0 < re ≤ 100",
    )?;
    let (wi, beta, polymer) = flow_polymer(raw, &fl)?;
    let geo = raw.geometry.clone().unwrap_or_default();
    let blockage = check_f64(
        geo.blockage.unwrap_or(0.5),
        "geometry.blockage",
        |b| b > 0.0 && b < 0.9,
        "0 < blockage = R/H < 0.9",
    )?;
    let cell_length = check_f64(
        geo.cell_length.unwrap_or(15.0),
        "geometry.cell_length",
        |l| (4.0..=1000.0).contains(&l),
        "4 ≤ cell_length ≤ 1000 (R)",
    )?;
    let sph = raw.sph.clone().unwrap_or_default();
    reject(
        &sph.particles_across,
        "sph.particles_across",
        "cylinder scenes set the resolution by [sph] particles_per_radius",
    )?;
    reject(
        &sph.columns,
        "sph.columns",
        "cylinder scenes set the cell by [geometry] cell_length",
    )?;
    reject(
        &sph.wall_stress,
        "sph.wall_stress",
        "cylinder scenes use the linear extrapolation of τ_p into every wall",
    )?;
    reject(
        &sph.artificial_stress,
        "sph.artificial_stress",
        "not available in cylinder scenes",
    )?;
    reject(
        &sph.transverse_velocity_limit,
        "sph.transverse_velocity_limit",
        "the channel's transverse-velocity monitor does not apply past a cylinder",
    )?;
    reject(
        &sph.viscous_limit,
        "sph.viscous_limit",
        "cylinder scenes use the total η₀",
    )?;
    let n = check_int(
        sph.particles_per_radius.unwrap_or(20),
        "sph.particles_per_radius",
        4,
        400,
    )? as usize;
    let whole = |v: f64| (v - v.round()).abs() < 1e-9 * v.max(1.0);
    if !whole(n as f64 * cell_length) {
        return Err(SceneError::range(
            "geometry.cell_length",
            cell_length,
            &format!(
                "a multiple of 1/particles_per_radius = 1/{n} (a whole number of particle columns)"
            ),
        ));
    }
    if !whole(2.0 * n as f64 / blockage) {
        return Err(SceneError::range(
            "geometry.blockage",
            blockage,
            &format!(
                "a value with 2·particles_per_radius/blockage = 2·{n}/blockage a whole number of particle rows"
            ),
        ));
    }
    let kernel = kernel_key(&sph)?;
    let (dt, allow_unstable_dt, density_error_limit) = step_keys(&sph, t_end)?;
    let sound_speed = match sph.sound_speed {
        Some(c) => Some(check_f64(
            c,
            "sph.sound_speed",
            |c| c > 0.0 && c <= 1e5,
            "0 < sound_speed ≤ 1e5 (U)",
        )?),
        None => None,
    };
    let background_pressure = background_pressure_key(&sph)?;
    let viscosity = viscosity_key(&sph)?;
    let out = raw.output.clone().unwrap_or_default();
    reject(
        &out.bins,
        "output.bins",
        "cylinder scenes bin their field on the particle lattice",
    )?;
    reject(
        &out.probes,
        "output.probes",
        "cylinder scenes write the wake centreline instead of probes",
    )?;
    if raw.observables.as_ref().and_then(|o| o.molecular) == Some(true) {
        return Err(SceneError::conflict(
            "observables.molecular",
            true,
            "molecular observables are not yet written for cylinder scenes",
        ));
    }
    Ok(CylinderScene {
        t_end,
        output_interval,
        re,
        wi,
        beta,
        polymer,
        blockage,
        cell_length,
        particles_per_radius: n,
        kernel,
        dt,
        allow_unstable_dt,
        density_error_limit,
        sound_speed,
        background_pressure,
        viscosity,
        vtk: out.vtk.unwrap_or(false),
        significant_figures: sig_figs(raw)?,
        figures: figures_flag(raw),
        fingerprint,
    })
}
