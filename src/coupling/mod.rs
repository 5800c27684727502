//! The polymer side of a coupled flow: configuration fields at every material point (SPH
//! particle or 1-D grid node), advanced with the local velocity gradient, giving the
//! polymer stress in flow units (METHOD.md §1.4, §2.2, §4.7).
//!
//! Units: flow time in L/U, κ in U/L. The polymer core works in λ_H units, so
//! Δt̂ = Δt/Wi and κ̂ = Wi·κ. Stress: τ_p = G_p [⟨Σᵢ f **Q**ᵢ**Q**ᵢ⟩ − (M − 1)**I**] in η₀U/L with
//! G_p = (1 − β)/Wi (`stress_scale = "dumbbell"`, convention A) or (1 − β)/(Wi·C),
//! C = (M² − 1)/3 · b/(b + 5) (`"zero_shear"`, convention B; METHOD.md §1.3).
//!
//! BCF rules: one table of Wiener increments per polymer step, shared by every point; all
//! points start from the same equilibrium fields. So two points with identical κ histories
//! have identical fields, and τ_p is smooth in space.
//!
//! Multi-rate stepping (`substeps = n`): the fields advance once every n flow steps with
//! Δt_Q = nΔt. For n = 1 the step uses κⁿ and κⁿ⁺¹ exactly (METHOD.md §4.7); for n > 1 both
//! are replaced by the trapezoidal time average of κ over the interval (a first-order
//! coupling error, measured in the verification suite).
//!
//! # The conformation model (`polymer.model = "conformation"`): the Oldroyd-B fluid
//!
//! With Hookean springs every scheme of the chain integrator is linear in the connectors, so
//! the second moments obey a closed recursion. In Rouse modes Yₖ = Σᵢ Uᵢₖ **Q**ᵢ (A = UΛUᵀ,
//! aₖ = 4 sin²(kπ/2M), METHOD.md §1.3) the step of §3 (Euler; semi-implicit = converged
//! Somasi, θ = 1; trapezoidal, θ = ½; a = Δt̂/4) reads Lₖ Yₖⁿ⁺¹ = Rₖ Yₖⁿ + **ξ**ₖ with
//! Lₖ = (1 + θ a aₖ)I − ½Δt̂ κ̂ⁿ⁺¹, Rₖ = (1 − (1 − θ) a aₖ)I + ½Δt̂ κ̂ⁿ (Euler: Lₖ = I,
//! Rₖ = (1 − a aₖ)I + Δt̂ κ̂ⁿ) and mode noise ⟨**ξ**ₖ**ξ**ₖᵀ⟩ = ½aₖΔt̂ I independent of Yⁿ
//! (connector noise covariance ½Δt̂ A, METHOD.md §2.1). Hence, exactly,
//!
//!   Cₖⁿ⁺¹ = Lₖ⁻¹ (Rₖ Cₖⁿ Rₖᵀ + ½aₖΔt̂ I) Lₖ⁻ᵀ,   Cₖ = ⟨YₖYₖᵀ⟩,  Cₖ(0) = I,
//!
//! the recursion [`RouseMoments`] implements (derived in the `polymer::control` module doc,
//! where it is the Hookean control variate's exact mean). The modes stay uncorrelated
//! (independent isotropic equilibrium start, diagonal mode noise), so Σᵢ⟨**Q**ᵢ**Q**ᵢ⟩ = Σₖ Cₖ
//! and τ_p = G_p [Σₖ Cₖ − (M − 1)**I**] (METHOD.md §1.2), with the same G_p
//! ([`stress_prefactor`]) and the same κⁿ, κⁿ⁺¹, Δt_Q and substep averages as the fields:
//! both models share this struct's κ bookkeeping, only the microscopic state differs.
//!
//! **Why it is the mean of the BCF scheme.** For a given κ history the recursion is the
//! expectation of the fields' own discrete step (same scheme, same Δt̂, the Gaussian noise
//! entering linearly), so E[τ_BCF] − τ_conformation = 0 at every step, not only as Δt → 0
//! (the semi-implicit chain step is the converged fixed point, to the corrector tolerance).
//! That makes the conformation model the cleanest comparator of BCF: any difference beyond
//! the fields' SE is a bug or, in a coupled flow, the O(1/N_f) feedback of the fields' own
//! random κ history (verification case `coupled_conformation`).
//!
//! **Multi-mode Oldroyd-B.** Each Cₖ obeys the upper-convected Maxwell equation with
//! relaxation time λₖ = 2λ_H/aₖ (METHOD.md §1.3): Cₖ − I relaxes like a UCM mode of modulus
//! G_p, so the Rouse chain is an (M − 1)-mode Oldroyd-B fluid with the Rouse spectrum,
//! viscosity weights G_p λₖ = (1 − β) λₖ/λ_H (`stress_scale = "dumbbell"`) or
//! (1 − β) λₖ/Σλ (`"zero_shear"`), as in `analytic::oldroyd_couette::WeightConvention`;
//! M = 2 is the single-mode Oldroyd-B fluid with λ = λ_H.
//!
//! Outputs: the same CSV columns as a fields run; every SE column is 0 (the mean is exact)
//! and the corrector-sweep counters stay empty. Only Hookean springs (the FENE moment
//! equation is not closed), no fields, seed, corrector keys or variance reduction, no
//! molecular observables, channel scenes only (scene validation refuses the rest).

pub mod channel;

pub use channel::{
    Coupled, CoupledChannel, CoupledChannelState, CoupledCylinder, CoupledState, CoupledStepError,
    ParticleFlow,
};

use crate::polymer::observables::{self, MolecularEstimate, StressEstimate};
use crate::polymer::snapshot::{restore_control, restore_fields, ControlSnapshot, ShapeMismatch};
use crate::polymer::{
    ChainIntegrator, ConfigFields, ControlVariate, Mat3, NoiseTable, PolymerError, PolymerModel,
    PolymerParams, RouseMoments, StressScale, SweepStats, ZERO3,
};

/// The small interface every time-stepping solver of a scene offers to the drivers: the
/// coupled SPH channel, the 1-D channel and the homogeneous polymer state.
pub trait Solver {
    /// The evolving state (serialisable: checkpoints).
    type State: serde::Serialize + serde::de::DeserializeOwned;
    /// Why a step failed.
    type Error: std::error::Error + Send + Sync + 'static;
    /// Why a saved state does not fit this solver.
    type RestoreError: std::error::Error + Send + Sync + 'static;
    /// Simulated time (the scene's time unit).
    fn time(&self) -> f64;
    /// Time step.
    fn dt(&self) -> f64;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// Advance one step.
    fn step(&mut self) -> Result<(), Self::Error>;
    /// A copy of the evolving state.
    fn state(&self) -> Self::State;
    /// Continue from a state taken by [`Solver::state`] of a solver built from the same scene.
    fn restore(&mut self, state: Self::State) -> Result<(), Self::RestoreError>;
}

/// The configuration fields of a coupled flow with what advances and reads them: the shared
/// noise table, the control variate and the stress means of the last step.
struct FieldState {
    /// Private: [`PolymerCoupling::stress_components`] uses the means the step formed from
    /// these fields (`means`), so only the step and a restore may change them.
    fields: ConfigFields,
    noise: NoiseTable,
    /// Control variate (`polymer.variance_reduction`): advanced with the same κ and noise,
    /// used by [`PolymerCoupling::estimate`].
    control: Option<ControlVariate>,
    /// The main fields' stress means (τ_xx, τ_yy, τ_xy) in n k T per point, formed by the
    /// polymer step that produced the fields ([`ChainIntegrator::advance_with_means_from`]);
    /// `None` until a step has formed them, and after a restore.
    means: Option<Vec<[f64; 3]>>,
}

/// The microscopic state of every point (`polymer.model`).
enum Micro {
    /// Brownian configuration fields (boxed: the moments variant is much smaller).
    Fields(Box<FieldState>),
    /// The exact second moments Cₖ of every Rouse mode (Hookean only).
    Moments(RouseMoments),
}

/// The polymer of every point of a coupled flow: configuration fields (`model = "fields"`)
/// or the exact Hookean second moments (`model = "conformation"`, the Oldroyd-B fluid), with
/// the κ bookkeeping and the stress prefactor shared by both.
pub struct PolymerCoupling {
    pub params: PolymerParams,
    /// The chain integrator (the fields' step; for the moments its scheme and its check of
    /// the implicit flow term).
    pub integ: ChainIntegrator,
    micro: Micro,
    /// Wi = λ_H U/L.
    pub wi: f64,
    /// Stress prefactor G_p in η₀U/L.
    pub g_p: f64,
    /// κ at the start of the current polymer interval (flow units), per point.
    kappa_begin: Vec<Mat3>,
    /// κ at the end of the last flow step, per point.
    kappa_last: Vec<Mat3>,
    /// Trapezoidal sum Σ ½(κ_last + κ_new) over the interval's flow steps, per point.
    kappa_sum: Vec<Mat3>,
    pending: usize,
    /// Flow time accumulated in the current interval (L/U).
    dt_acc: f64,
    /// Polymer steps taken (the noise-stream step index).
    pub poly_steps: u64,
    /// Corrector sweep counters (fields; always empty for the moments).
    pub sweeps: SweepStats,
}

/// G_p for parameters, Wi and β.
pub fn stress_prefactor(params: &PolymerParams, wi: f64, beta: f64) -> f64 {
    match params.stress_scale {
        StressScale::Dumbbell => (1.0 - beta) / wi,
        StressScale::ZeroShear => (1.0 - beta) / (wi * params.zero_shear_factor()),
    }
}

/// A 2-D velocity gradient as a 3×3 matrix.
pub fn kappa2(xx: f64, xy: f64, yx: f64, yy: f64) -> Mat3 {
    let mut k = ZERO3;
    k[0][0] = xx;
    k[0][1] = xy;
    k[1][0] = yx;
    k[1][1] = yy;
    k
}

fn scaled(k: &Mat3, s: f64) -> Mat3 {
    let mut r = *k;
    for row in r.iter_mut() {
        for v in row.iter_mut() {
            *v *= s;
        }
    }
    r
}

impl PolymerCoupling {
    /// Equilibrium fields (or moments) at `points` points, with κ(0) = `kappa0` per point
    /// (flow units).
    pub fn new(params: &PolymerParams, points: usize, wi: f64, beta: f64, kappa0: &[Mat3]) -> Self {
        let integ = params.integrator();
        let micro = match params.model {
            PolymerModel::Fields => {
                let fields = ConfigFields::equilibrium(
                    points,
                    params.fields,
                    &integ.chain,
                    &params.spring,
                    params.seed,
                );
                let noise = NoiseTable::new(params.fields, &integ.chain);
                let control = ControlVariate::new(params.variance_reduction, &integ, &fields);
                Micro::Fields(Box::new(FieldState {
                    fields,
                    noise,
                    control,
                    means: None,
                }))
            }
            // Hookean equilibrium: every connector ⟨QQ⟩ = I, modes uncorrelated (Cₖ(0) = I).
            PolymerModel::Conformation => Micro::Moments(RouseMoments::new(
                points,
                params.beads,
                params.scheme,
                params.spring.equilibrium_q2() / 3.0,
            )),
        };
        PolymerCoupling {
            params: params.clone(),
            integ,
            micro,
            wi,
            g_p: stress_prefactor(params, wi, beta),
            kappa_begin: kappa0.to_vec(),
            kappa_last: kappa0.to_vec(),
            kappa_sum: vec![ZERO3; points],
            pending: 0,
            dt_acc: 0.0,
            poly_steps: 0,
            sweeps: SweepStats::default(),
        }
    }

    /// Which model the points carry.
    pub fn model(&self) -> PolymerModel {
        match self.micro {
            Micro::Fields(_) => PolymerModel::Fields,
            Micro::Moments(_) => PolymerModel::Conformation,
        }
    }

    /// The connector fields of every point (read-only: see the field's note); `None` for the
    /// conformation model.
    pub fn fields(&self) -> Option<&ConfigFields> {
        match &self.micro {
            Micro::Fields(f) => Some(&f.fields),
            Micro::Moments(_) => None,
        }
    }

    /// The exact Rouse-mode moments of every point; `None` for the fields model.
    pub fn moments(&self) -> Option<&RouseMoments> {
        match &self.micro {
            Micro::Fields(_) => None,
            Micro::Moments(m) => Some(m),
        }
    }

    /// The control variate, if any (fields model only).
    pub fn control(&self) -> Option<&ControlVariate> {
        match &self.micro {
            Micro::Fields(f) => f.control.as_ref(),
            Micro::Moments(_) => None,
        }
    }

    /// Number of points.
    pub fn points(&self) -> usize {
        match &self.micro {
            Micro::Fields(f) => f.fields.points,
            Micro::Moments(m) => m.points(),
        }
    }

    /// Record one flow step of length `dt` (L/U) that ended with velocity gradients
    /// `kappa_new` (flow units, per point). Every `substeps` flow steps the fields advance;
    /// returns Ok(true) when they did (the caller then refreshes τ_p).
    pub fn after_flow_step(&mut self, kappa_new: &[Mat3], dt: f64) -> Result<bool, PolymerError> {
        let n = self.params.substeps;
        for p in 0..self.points() {
            let (s, l, k) = (&mut self.kappa_sum[p], &self.kappa_last[p], &kappa_new[p]);
            for a in 0..3 {
                for b in 0..3 {
                    s[a][b] += 0.5 * (l[a][b] + k[a][b]);
                }
            }
        }
        self.kappa_last.copy_from_slice(kappa_new);
        self.pending += 1;
        self.dt_acc += dt;
        if self.pending < n {
            return Ok(false);
        }
        let dt_hat = self.dt_acc / self.wi;
        self.dt_acc = 0.0;
        let wi = self.wi;
        let (kn, kn1): (Vec<Mat3>, Vec<Mat3>) = (0..self.points())
            .map(|p| {
                if n == 1 {
                    (scaled(&self.kappa_begin[p], wi), scaled(&kappa_new[p], wi))
                } else {
                    let avg = scaled(&self.kappa_sum[p], wi / n as f64);
                    (avg, avg)
                }
            })
            .unzip();
        match &mut self.micro {
            Micro::Fields(fs) => {
                let fs = &mut **fs;
                fs.noise
                    .fill(self.params.seed, self.poly_steps, dt_hat, &self.integ.chain);
                fs.means = None;
                // each point's context (a 3×3 inverse, the flow polynomial and the chain
                // factors) is made by the thread that advances the point; the first error in
                // point order is reported
                let (integ, step) = (&self.integ, self.poly_steps);
                let make = |p: usize| integ.context(&kn[p], &kn1[p], dt_hat, step, p);
                let (st, means) = self.integ.advance_with_means_from(
                    &mut fs.fields,
                    &make,
                    &fs.noise,
                    self.poly_steps,
                )?;
                fs.means = means;
                if let Some(cv) = fs.control.as_mut() {
                    cv.advance(&kn, &kn1, dt_hat, &fs.noise, self.poly_steps)?;
                }
                self.sweeps = self.sweeps.merge(st);
            }
            Micro::Moments(m) => {
                // The same admissibility check as the fields' step (the implicit flow term
                // Lₖ must be invertible), so both models refuse the same steps.
                if self.params.scheme != crate::polymer::Scheme::Euler {
                    for p in 0..kn.len() {
                        self.integ
                            .context(&kn[p], &kn1[p], dt_hat, self.poly_steps, p)?;
                    }
                }
                m.step(&kn, &kn1, dt_hat);
                if let Some(p) = (0..m.points()).find(|&p| {
                    m.mean_stress(p)
                        .iter()
                        .any(|v| !v.is_finite() || v.abs() > 1e150)
                }) {
                    let s = m.sum(p);
                    return Err(PolymerError::NonFinite {
                        step: self.poly_steps,
                        point: p,
                        field: 0,
                        spring: 0,
                        magnitude: s.trace().abs().sqrt(),
                    });
                }
            }
        }
        self.poly_steps += 1;
        self.pending = 0;
        for s in self.kappa_sum.iter_mut() {
            *s = ZERO3;
        }
        self.kappa_begin.copy_from_slice(kappa_new);
        Ok(true)
    }

    /// Polymer stress (xx, yy, xy) in η₀U/L at every point, computed in parallel.
    /// With a control variate of fixed coefficient the corrected means without their SEs
    /// ([`ControlVariate::corrected_means_xx_yy_xy`]; the shared equilibrium control's means
    /// once for all points): the full estimate with SEs cost 12x the Hookean dumbbell step
    /// on the 1-D solver (measured 2026-12-15, tradeoff_couette_hookean full tier).
    /// Conformation model: G_p [Σₖ Cₖ − (M − 1)**I**] from the moments.
    pub fn stress_components(&self) -> Vec<[f64; 3]> {
        use rayon::prelude::*;
        let fs = match &self.micro {
            Micro::Fields(fs) => fs,
            Micro::Moments(m) => {
                return (0..m.points())
                    .map(|p| {
                        let t = m.mean_stress(p);
                        [self.g_p * t[0], self.g_p * t[1], self.g_p * t[3]]
                    })
                    .collect()
            }
        };
        let shared = fs
            .control
            .as_ref()
            .filter(|cv| cv.shared_point())
            .map(|cv| cv.control_means_xx_yy_xy(0));
        (0..self.points())
            .into_par_iter()
            .map(|p| {
                // the means the polymer step formed, else from the fields (the same bits)
                let main = fs.means.as_ref().map_or_else(
                    || {
                        let (qx, qy, qz) = fs.fields.point(p);
                        observables::stress_means_xx_yy_xy(
                            &self.params.spring,
                            fs.fields.springs,
                            qx,
                            qy,
                            qz,
                        )
                    },
                    |m| m[p],
                );
                let t = if let Some(cv) = &fs.control {
                    let ctrl = shared.unwrap_or_else(|| cv.control_means_xx_yy_xy(p));
                    match cv.corrected_means_from(main, p, ctrl) {
                        Some(t) => t,
                        None => {
                            let e = self.estimate(p);
                            [e.tau[0], e.tau[1], e.tau[3]]
                        }
                    }
                } else {
                    main
                };
                [self.g_p * t[0], self.g_p * t[1], self.g_p * t[2]]
            })
            .collect()
    }

    /// Kramers estimate at point `p` in n k T units (multiply by `g_p` for η₀U/L).
    /// With a control variate this is the corrected estimate (SEs from corrected samples).
    /// Conformation model: the exact mean, every SE 0.
    pub fn estimate(&self, p: usize) -> StressEstimate {
        let fs = match &self.micro {
            Micro::Fields(fs) => fs,
            Micro::Moments(m) => return moment_estimate(m, p),
        };
        if let Some(cv) = &fs.control {
            return cv.corrected_stress(&self.params.spring, &fs.fields, p);
        }
        let (qx, qy, qz) = fs.fields.point(p);
        observables::stress(&self.params.spring, fs.fields.springs, qx, qy, qz)
    }

    /// Molecular information at point `p` (`None` for the conformation model, whose scenes
    /// refuse `observables.molecular`).
    pub fn molecular(&self, p: usize) -> Option<MolecularEstimate> {
        let fs = match &self.micro {
            Micro::Fields(fs) => fs,
            Micro::Moments(_) => return None,
        };
        let (qx, qy, qz) = fs.fields.point(p);
        Some(observables::molecular(
            &self.params.spring,
            fs.fields.springs,
            qx,
            qy,
            qz,
        ))
    }
}

/// The exact stress of the moments at point `p` as a [`StressEstimate`] with zero SEs.
fn moment_estimate(m: &RouseMoments, p: usize) -> StressEstimate {
    let tau = m.mean_stress(p);
    let s = m.sum(p);
    let ns = m.modes() as f64;
    StressEstimate {
        tau,
        tau_se: [0.0; 6],
        n1: tau[0] - tau[1],
        n1_se: 0.0,
        n2: tau[1] - tau[2],
        n2_se: 0.0,
        q2: s.trace() / ns,
        q2_se: 0.0,
    }
}

/// The evolving microscopic state of a [`CouplingState`]: which model it belongs to is part
/// of the serialised form, so a checkpoint of one model is refused by the other.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MicroState {
    /// `model = "fields"`: the fields and the control variate.
    Fields {
        fields: Box<ConfigFields>,
        control: Option<ControlSnapshot>,
    },
    /// `model = "conformation"`: the Rouse-mode moments ([`RouseMoments::to_flat`]).
    Moments { moments: Vec<f64> },
}

impl MicroState {
    fn model(&self) -> PolymerModel {
        match self {
            MicroState::Fields { .. } => PolymerModel::Fields,
            MicroState::Moments { .. } => PolymerModel::Conformation,
        }
    }
}

/// The evolving state of a [`PolymerCoupling`] (serialisable: checkpoints): the fields or
/// moments, the κ bookkeeping of the current polymer interval, the step and sweep counters
/// and the control variate. Everything else is rebuilt from the scene.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CouplingState {
    pub micro: MicroState,
    pub kappa_begin: Vec<Mat3>,
    pub kappa_last: Vec<Mat3>,
    pub kappa_sum: Vec<Mat3>,
    pub pending: usize,
    pub dt_acc: f64,
    pub poly_steps: u64,
    pub sweeps: SweepStats,
}

impl PolymerCoupling {
    /// A copy of the evolving state.
    pub fn state(&self) -> CouplingState {
        let micro = match &self.micro {
            Micro::Fields(fs) => MicroState::Fields {
                fields: Box::new(fs.fields.clone()),
                control: fs.control.as_ref().map(ControlSnapshot::of),
            },
            Micro::Moments(m) => MicroState::Moments {
                moments: m.to_flat(),
            },
        };
        CouplingState {
            micro,
            kappa_begin: self.kappa_begin.clone(),
            kappa_last: self.kappa_last.clone(),
            kappa_sum: self.kappa_sum.clone(),
            pending: self.pending,
            dt_acc: self.dt_acc,
            poly_steps: self.poly_steps,
            sweeps: self.sweeps,
        }
    }

    /// Continue from a state taken by [`PolymerCoupling::state`] for the same scene. A state
    /// of the other `polymer.model` is refused (nothing is changed then).
    pub fn restore(&mut self, s: CouplingState) -> Result<(), ShapeMismatch> {
        let np = self.points();
        let expected = format!("\"{}\"", self.model().key());
        if s.micro.model() != self.model() {
            return Err(ShapeMismatch {
                what: "polymer.model",
                found: format!("\"{}\"", s.micro.model().key()),
                expected: expected.clone(),
            });
        }
        for (what, k) in [
            ("kappa_begin", &s.kappa_begin),
            ("kappa_last", &s.kappa_last),
            ("kappa_sum", &s.kappa_sum),
        ] {
            if k.len() != np {
                return Err(ShapeMismatch {
                    what,
                    found: format!("{} points", k.len()),
                    expected: format!("{np} points"),
                });
            }
        }
        match (&mut self.micro, s.micro) {
            (Micro::Fields(fs), MicroState::Fields { fields, control }) => {
                fs.means = None;
                restore_fields(&mut fs.fields, *fields, "connector fields")?;
                restore_control(fs.control.as_mut(), control)?;
            }
            (Micro::Moments(m), MicroState::Moments { moments }) => {
                let n = 9 * m.points() * m.modes();
                if !m.set_flat(&moments) {
                    return Err(ShapeMismatch {
                        what: "conformation moments",
                        found: format!("{} values", moments.len()),
                        expected: format!("{n} values (9 per point and Rouse mode)"),
                    });
                }
            }
            // the models were compared above
            (_, micro) => {
                return Err(ShapeMismatch {
                    what: "polymer.model",
                    found: format!("\"{}\"", micro.model().key()),
                    expected,
                })
            }
        }
        self.kappa_begin = s.kappa_begin;
        self.kappa_last = s.kappa_last;
        self.kappa_sum = s.kappa_sum;
        self.pending = s.pending;
        self.dt_acc = s.dt_acc;
        self.poly_steps = s.poly_steps;
        self.sweeps = s.sweeps;
        Ok(())
    }
}

/// Restore optional polymer fields: both present (restored) or both absent.
pub fn restore_polymer(
    pc: Option<&mut PolymerCoupling>,
    saved: Option<CouplingState>,
) -> Result<(), ShapeMismatch> {
    match (pc, saved) {
        (Some(pc), Some(s)) => pc.restore(s),
        (None, None) => Ok(()),
        (pc, s) => {
            let has = |b: bool| if b { "polymer fields" } else { "none" }.to_string();
            Err(ShapeMismatch {
                what: "polymer",
                found: has(s.is_some()),
                expected: has(pc.is_some()),
            })
        }
    }
}
