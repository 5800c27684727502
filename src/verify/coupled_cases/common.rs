//! Shared machinery of the coupled-flow cases: channel scene text built the way a user
//! writes it, a sampling driver around `ChannelRun`, replica ensembles, per-field paired
//! differences, the Newtonian discretisation-error measurement, and outcome helpers.

use std::time::Instant;

use rayon::prelude::*;

use crate::coupling::PolymerCoupling;
use crate::coupling::Solver;
use crate::polymer::Spring;
use crate::run::channel::{ChannelRun, Frame};
use crate::scene::{self, ChannelScene, Scene};
use crate::stats::MeanSe;

/// A polymer model: spring law and bead count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub spring: Spring,
    pub beads: usize,
}

impl Model {
    pub const fn hookean(beads: usize) -> Self {
        Model {
            spring: Spring::Hookean,
            beads,
        }
    }
    pub const fn fene(b: f64, beads: usize) -> Self {
        Model {
            spring: Spring::Fene { b },
            beads,
        }
    }
    /// C = (M² − 1)/3 · b/(b + 5) (b → ∞ for Hookean): the true zero-shear factor.
    pub fn c_true(&self) -> f64 {
        let m = self.beads as f64;
        let fb = match self.spring {
            Spring::Hookean => 1.0,
            Spring::Fene { b } => b / (b + 5.0),
        };
        (m * m - 1.0) / 3.0 * fb
    }
    /// Short label, e.g. `FENE b=10 M=3`.
    pub fn label(&self) -> String {
        match self.spring {
            Spring::Hookean => format!("Hookean M={}", self.beads),
            Spring::Fene { b } => format!("FENE b={b} M={}", self.beads),
        }
    }
    /// File-name tag, e.g. `fene10_m3`.
    pub fn tag(&self) -> String {
        match self.spring {
            Spring::Hookean => format!("hookean_m{}", self.beads),
            Spring::Fene { b } => format!("fene{b}_m{}", self.beads),
        }
    }
}

/// Stress-prefactor convention, as written in the scene (`polymer.stress_scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Convention A, G_p = (1 − β)/Wi.
    Dumbbell,
    /// Convention B, G_p = (1 − β)/(Wi C).
    ZeroShear,
}

impl Scale {
    pub fn key(&self) -> &'static str {
        match self {
            Scale::Dumbbell => "dumbbell",
            Scale::ZeroShear => "zero_shear",
        }
    }
    /// C_used: 1 (dumbbell) or C_true (zero_shear).
    pub fn c_used(&self, m: &Model) -> f64 {
        match self {
            Scale::Dumbbell => 1.0,
            Scale::ZeroShear => m.c_true(),
        }
    }
}

/// A channel scene, written as the TOML a user would write.
#[derive(Debug, Clone)]
pub struct Spec {
    /// "couette" | "poiseuille".
    pub kind: &'static str,
    /// "sph" | "channel_1d".
    pub solver: &'static str,
    pub n: usize,
    pub re: f64,
    pub wi: f64,
    pub beta: f64,
    /// None: Newtonian (no `[polymer]` table, β = 1).
    pub model: Option<Model>,
    pub fields: usize,
    pub seed: u64,
    pub substeps: usize,
    pub scale: Scale,
    pub t_end: f64,
    /// `[sph] dt` (caps the step of both solvers).
    pub dt: Option<f64>,
    /// `[sph] viscous_limit = "solvent"` (false: the default total-viscosity limit).
    pub solvent_viscous_limit: bool,
    pub molecular: bool,
    /// `[polymer] variance_reduction = "hookean"` (false: none).
    pub hookean_control: bool,
    /// `[polymer] model = "conformation"` (no fields, seed: the exact Hookean moments;
    /// false: the configuration fields).
    pub conformation: bool,
}

impl Spec {
    /// A polymer channel scene with the defaults of this suite (dumbbell scale, seed 1).
    #[allow(clippy::too_many_arguments)]
    pub fn polymer(
        kind: &'static str,
        solver: &'static str,
        n: usize,
        re: f64,
        wi: f64,
        beta: f64,
        model: Model,
        fields: usize,
    ) -> Self {
        Spec {
            kind,
            solver,
            n,
            re,
            wi,
            beta,
            model: Some(model),
            fields,
            seed: 1,
            substeps: 1,
            scale: Scale::Dumbbell,
            t_end: 1.0,
            dt: None,
            solvent_viscous_limit: false,
            molecular: false,
            hookean_control: false,
            conformation: false,
        }
    }

    /// A Newtonian channel scene (η = 1).
    pub fn newtonian(kind: &'static str, solver: &'static str, n: usize, re: f64) -> Self {
        Spec {
            kind,
            solver,
            n,
            re,
            wi: 0.0,
            beta: 1.0,
            model: None,
            fields: 0,
            seed: 1,
            substeps: 1,
            scale: Scale::Dumbbell,
            t_end: 1.0,
            dt: None,
            solvent_viscous_limit: false,
            molecular: false,
            hookean_control: false,
            conformation: false,
        }
    }

    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The scene file text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "[scene]\nkind = \"{}\"\nsolver = \"{}\"\nt_end = {:?}\noutput_interval = {:?}\n\n[flow]\nre = {:?}\n",
            self.kind, self.solver, self.t_end, self.t_end, self.re
        );
        if self.model.is_some() {
            s.push_str(&format!("wi = {:?}\nbeta = {:?}\n", self.wi, self.beta));
        }
        s.push_str(&format!("\n[sph]\nparticles_across = {}\n", self.n));
        if let Some(dt) = self.dt {
            s.push_str(&format!("dt = {dt:?}\n"));
        }
        if self.solvent_viscous_limit {
            s.push_str("viscous_limit = \"solvent\"\n");
        }
        if let Some(m) = self.model {
            s.push_str("\n[polymer]\n");
            match m.spring {
                Spring::Hookean => s.push_str("spring = \"hookean\"\n"),
                Spring::Fene { b } => s.push_str(&format!("spring = \"fene\"\nb = {b:?}\n")),
            }
            if self.conformation {
                s.push_str(&format!(
                    "model = \"conformation\"\nbeads = {}\nintegrator = \"semi_implicit\"\nstress_scale = \"{}\"\nsubsteps = {}\n",
                    m.beads,
                    self.scale.key(),
                    self.substeps
                ));
            } else {
                s.push_str(&format!(
                    "beads = {}\nfields = {}\nintegrator = \"semi_implicit\"\nseed = {}\nstress_scale = \"{}\"\nsubsteps = {}\n",
                    m.beads,
                    self.fields,
                    self.seed,
                    self.scale.key(),
                    self.substeps
                ));
            }
            if self.hookean_control {
                s.push_str("variance_reduction = \"hookean\"\n");
            }
            if self.molecular {
                s.push_str("\n[observables]\nmolecular = true\n");
            }
        }
        s
    }

    /// Parsed and validated by the real scene layer (panics with the validation message).
    pub fn scene(&self) -> ChannelScene {
        match scene::parse_scene(&self.text()) {
            Ok(Scene::Channel(c)) => c,
            Ok(_) => panic!("not a channel scene:\n{}", self.text()),
            Err(e) => panic!("scene rejected: {e}\n{}", self.text()),
        }
    }

    /// G_p of this scene (η₀U/L).
    pub fn g_p(&self) -> f64 {
        let m = self.model.expect("polymer scene");
        (1.0 - self.beta) / (self.wi * self.scale.c_used(&m))
    }
}

/// Build a run, panicking with the scene text on failure.
pub fn new_run(sc: &ChannelScene, spec: &Spec) -> ChannelRun {
    ChannelRun::new(sc).unwrap_or_else(|e| panic!("set-up failed: {e}\n{}", spec.text()))
}

/// Step `run` until its time first reaches `t` (to 1e-9 dt).
pub fn advance(run: &mut ChannelRun, t: f64, spec: &Spec) {
    let eps = 1e-9 * run.dt();
    while run.time() < t - eps {
        if let Err(e) = run.step() {
            panic!("run failed: {e}\n{}", spec.text());
        }
    }
}

/// Run `spec`, calling `at(run, scene, i)` when the time first reaches `times[i]`.
/// Returns the wall time (s).
pub fn run_sampled(
    spec: &Spec,
    times: &[f64],
    mut at: impl FnMut(&ChannelRun, &ChannelScene, usize),
) -> f64 {
    let sc = spec.scene();
    let start = Instant::now();
    let mut run = new_run(&sc, spec);
    for (i, &t) in times.iter().enumerate() {
        advance(&mut run, t, spec);
        at(&run, &sc, i);
    }
    start.elapsed().as_secs_f64()
}

pub use crate::run::channel::{interp_weights, qinterp};

/// Velocity at height `y` as the solver computes it: the 1-D solver's nodal values (not the
/// cell-centre averages of the frame, which smooth by u''Δy²/8), SPH bin means; quadratic
/// interpolation in both cases.
pub fn probe_u(run: &ChannelRun, f: &Frame, y: f64) -> f64 {
    match run {
        ChannelRun::OneD(c) => {
            let yn: Vec<f64> = (0..=c.n).map(|j| j as f64 * c.dy).collect();
            qinterp(&yn, &c.u, y)
        }
        ChannelRun::Sph { .. } => qinterp(&f.y, &f.u, y),
    }
}

/// τ_p,xy at height `y` (cell centres / bin means, quadratic interpolation).
pub fn probe_txy(f: &Frame, y: f64) -> f64 {
    qinterp(&f.y, &tau_col(f, 2), y)
}

/// Column `k` of the frame's polymer data (τxx, τyy, τxy, SE τxy, N1, SE N1).
pub fn tau_col(f: &Frame, k: usize) -> Vec<f64> {
    f.tau.iter().map(|a| a[k]).collect()
}

/// Run `f` for every seed in parallel (each replica is independent and deterministic).
pub fn replicas<T: Send>(seeds: &[u64], f: impl Fn(u64) -> T + Sync + Send) -> Vec<T> {
    seeds.par_iter().map(|&s| f(s)).collect()
}

/// Mean and SE over replicas of `x[r]`.
pub fn over(x: &[f64]) -> MeanSe {
    MeanSe::from_samples(x)
}

/// Control-variate estimate of E[S] from `s[r] ` (r < R_s) paired with `d[r]` (same seeds) and
/// the larger set `d_all` (first R_s entries are the paired ones):
/// Ŝ = mean_{r<R_s}(S_r − D_r) + mean_{all} D_r. Its variance, written per seed, is
/// Var(S − (1 − R_s/R_d) D)/R_s + (R_d − R_s) Var(D)/R_d².
pub fn control_variate(s: &[f64], d_all: &[f64]) -> MeanSe {
    // (callers guarantee the paired runs sample the same times with the same Δt)
    let rs = s.len();
    let rd = d_all.len();
    assert!(rs >= 2 && rd >= rs, "control variate needs 2 ≤ R_s ≤ R_d");
    let diff: Vec<f64> = (0..rs).map(|r| s[r] - d_all[r]).collect();
    let mean = diff.iter().sum::<f64>() / rs as f64 + d_all.iter().sum::<f64>() / rd as f64;
    let c = 1.0 - rs as f64 / rd as f64;
    let a: Vec<f64> = (0..rs).map(|r| s[r] - c * d_all[r]).collect();
    let var_a = sample_var(&a);
    let var_d = sample_var(d_all);
    let var = var_a / rs as f64 + (rd - rs) as f64 * var_d / (rd as f64 * rd as f64);
    MeanSe {
        mean,
        se: var.sqrt(),
        n: rs,
    }
}

/// Unbiased sample variance (NaN for fewer than 2 samples).
pub fn sample_var(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 {
        return f64::NAN;
    }
    let m = x.iter().sum::<f64>() / n as f64;
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n as f64 - 1.0)
}

// ---------------------------------------------------------------------------------------
// Per-field values (for paired differences between runs that share the noise streams).
// ---------------------------------------------------------------------------------------

/// Per-field Kramers sums at point `p`, in n k T: [Σᵢ f QxQx, Σᵢ f QyQy, Σᵢ f QxQy] − the
/// equilibrium (M − 1) on the diagonal, so that their field mean is τ/(nkT).
pub fn per_field(pc: &PolymerCoupling, p: usize) -> Vec<[f64; 3]> {
    let f = pc
        .fields()
        .expect("per-field values need a fields-model coupling");
    let (qx, qy, qz) = f.point(p);
    fields_stress(&pc.params.spring, f.springs, qx, qy, qz)
}

/// Per-field Kramers stress (τ_xx, τ_yy, τ_xy) in n k T of the chains in `qx, qy, qz`
/// (`springs` connectors per field), from the crate's one definition of the term
/// ([`crate::polymer::observables::kramers_term`]).
pub fn fields_stress(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
) -> Vec<[f64; 3]> {
    let ns = springs;
    (0..qx.len() / ns)
        .map(|k| {
            let mut t = [-(ns as f64), -(ns as f64), 0.0];
            for i in k * ns..(k + 1) * ns {
                let (x, y, z) = (qx[i], qy[i], qz[i]);
                let q = crate::polymer::observables::kramers_term(
                    spring.factor(x * x + y * y + z * z),
                    x,
                    y,
                    z,
                );
                t[0] += q[0];
                t[1] += q[1];
                t[2] += q[3];
            }
            t
        })
        .collect()
}

/// Per-field values at height `yq` for a run: the weighted combination (interpolation
/// weights over the bins/cells at `y`) of per-field values, SPH bins averaging their particles.
/// Returns `fields` rows of [xx, yy, xy] in n k T (uncorrected: [`per_field`]).
pub fn per_field_at(run: &ChannelRun, n_bins: usize, yq: f64) -> Vec<[f64; 3]> {
    per_field_at_with(run, n_bins, yq, per_field)
}

fn per_field_at_with(
    run: &ChannelRun,
    n_bins: usize,
    yq: f64,
    per_point: fn(&PolymerCoupling, usize) -> Vec<[f64; 3]>,
) -> Vec<[f64; 3]> {
    let ycent: Vec<f64> = (0..n_bins)
        .map(|j| (j as f64 + 0.5) / n_bins as f64)
        .collect();
    let w = interp_weights(&ycent, yq);
    let pc = run.polymer().expect("polymer run");
    let nf = pc.fields().expect("a fields-model coupling").fields;
    let mut out = vec![[0.0; 3]; nf];
    match run {
        ChannelRun::OneD(_) => {
            for &(j, wj) in &w {
                for (o, v) in out.iter_mut().zip(per_point(pc, j)) {
                    for c in 0..3 {
                        o[c] += wj * v[c];
                    }
                }
            }
        }
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let ys = sim.particles().y();
            for &(b, wb) in &w {
                let members: Vec<usize> = (0..sim.fluid_count())
                    .filter(|&i| {
                        ((ys[i] * n_bins as f64).floor().max(0.0) as usize).min(n_bins - 1) == b
                    })
                    .collect();
                let inv = 1.0 / members.len().max(1) as f64;
                for &i in &members {
                    for (o, v) in out.iter_mut().zip(per_point(pc, i)) {
                        for c in 0..3 {
                            o[c] += wb * inv * v[c];
                        }
                    }
                }
            }
        }
    }
    out
}

/// Mean and SE over fields of component `c` of a − b (paired, same fields).
pub fn paired(a: &[[f64; 3]], b: &[[f64; 3]], c: usize) -> MeanSe {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x[c] - y[c]).collect();
    MeanSe::from_samples(&d)
}

/// Mean and SE over fields of component `c`.
pub fn field_mean(a: &[[f64; 3]], c: usize) -> MeanSe {
    let d: Vec<f64> = a.iter().map(|x| x[c]).collect();
    MeanSe::from_samples(&d)
}

// ---------------------------------------------------------------------------------------
// Newtonian discretisation error (the documented discretisation bound of the solvers).
// ---------------------------------------------------------------------------------------

/// Exact Newtonian shear rate ∂u/∂y of the start-up flows of `analytic::newtonian`:
/// Couette 1 + Σ 2(−1)ⁿ cos(nπy) e^{−n²π²t/Re}; Poiseuille 4 − 8y − Σ_odd 32/(nπ)² cos(nπy) e^{…}.
pub fn newtonian_shear_rate(kind: &str, y: f64, t: f64, re: f64) -> f64 {
    use std::f64::consts::PI;
    let decay = PI * PI * t / re;
    let nmax = ((40.0 / decay).sqrt().ceil() as usize).clamp(1, 1_000_000);
    let mut s = 0.0;
    match kind {
        "couette" => {
            for n in 1..=nmax {
                let nf = n as f64;
                let sign = if n.is_multiple_of(2) { 1.0 } else { -1.0 };
                s += sign * 2.0 * (nf * PI * y).cos() * (-nf * nf * decay).exp();
            }
            1.0 + s
        }
        _ => {
            for n in (1..=nmax).step_by(2) {
                let k = n as f64 * PI;
                s += 32.0 / (k * k) * (k * y).cos() * (-(n as f64).powi(2) * decay).exp();
            }
            4.0 - 8.0 * y - s
        }
    }
}

/// Exact Newtonian velocity.
pub fn newtonian_velocity(kind: &str, y: f64, t: f64, re: f64) -> f64 {
    match kind {
        "couette" => crate::analytic::newtonian::couette_velocity(y, t, re),
        _ => crate::analytic::newtonian::poiseuille_velocity(y, t, re),
    }
}

/// Measured Newtonian discretisation error of a solver at one resolution and Re.
#[derive(Debug, Clone, Copy, Default)]
pub struct DiscError {
    /// max |u − u_exact| over bins, probes and the sample times (U).
    pub u: f64,
    /// max |κ_xy − ∂u/∂y exact| over bins and sample times (U/L).
    pub kappa: f64,
    /// max |κ_xy − ∂u/∂y exact| at the probes (quadratic interpolation of the bin values).
    pub kappa_probe: f64,
    /// max |wall shear stress − exact| at both walls over the sample times (η₀U/L).
    pub wall: f64,
    /// First sample time (L/U).
    pub t_from: f64,
    /// Wall time of the measurement (s).
    pub seconds: f64,
}

/// The two checks that a re-measured Newtonian error (`measured`) has not grown past its
/// committed ceiling (`committed`): the committed value is what the tolerances use, the
/// measurement only guards it (issue 10 item 2).
pub fn ceiling_checks(
    out: &mut crate::verify::CaseOutcome,
    what: &str,
    measured: &DiscError,
    committed: &DiscError,
) {
    out.checks.push(crate::verify::Check::at_most(
        format!("{what} Newtonian eps_u (measured) within its committed ceiling"),
        measured.u,
        committed.u,
        0.0,
    ));
    out.checks.push(crate::verify::Check::at_most(
        format!("{what} Newtonian eps_kappa at the probes (measured) within its committed ceiling"),
        measured.kappa_probe,
        committed.kappa_probe,
        0.0,
    ));
}

/// Newtonian (η = 1) start-up error of `solver` at `n` across and `re`, over the sample times
/// t_from·{1, 1.5, 2, 3, 5, 10, 20} (and at most `t_to`).
///
/// Why this window: in the viscoelastic runs the sharpest velocity features are the viscous
/// layers of the solvent (diffusivity β/Re); a Newtonian layer (diffusivity 1/Re) has the same
/// thickness at the time β·t. So the Newtonian error from t_from = β·t_first on measures the
/// discretisation error of the same SPH operators on layers at least as thin as those of the
/// viscoelastic comparison from t_first on, at the same resolution and Re.
pub fn newtonian_error(
    kind: &'static str,
    solver: &'static str,
    n: usize,
    re: f64,
    t_from: f64,
    t_to: f64,
    probes: &[f64],
) -> DiscError {
    let mut spec = Spec::newtonian(kind, solver, n, re);
    let times: Vec<f64> = [1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|m| m * t_from)
        .filter(|&t| t <= t_to * (1.0 + 1e-9))
        .collect();
    spec.t_end = *times.last().expect("times");
    let mut e = DiscError {
        t_from,
        ..Default::default()
    };
    let wall_exact = |t: f64, top: bool| -> f64 {
        let y = if top { 1.0 } else { 0.0 };
        newtonian_shear_rate(kind, y, t, re)
    };
    e.seconds = run_sampled(&spec, &times, |run, sc, _| {
        let f = run.frame(sc, n);
        let t = f.t;
        match run {
            ChannelRun::OneD(c) => {
                for (j, u) in c.u.iter().enumerate() {
                    e.u =
                        e.u.max((u - newtonian_velocity(kind, j as f64 * c.dy, t, re)).abs());
                }
            }
            ChannelRun::Sph { .. } => {
                for (y, u) in f.y.iter().zip(&f.u) {
                    e.u = e.u.max((u - newtonian_velocity(kind, *y, t, re)).abs());
                }
            }
        }
        for &yp in probes {
            e.u =
                e.u.max((probe_u(run, &f, yp) - newtonian_velocity(kind, yp, t, re)).abs());
        }
        e.wall = e
            .wall
            .max((f.wall.0 - wall_exact(t, false)).abs())
            .max((f.wall.1 - wall_exact(t, true)).abs());
        let mut kb = Vec::new();
        match run {
            ChannelRun::OneD(c) => {
                for (j, k) in c.kappa().iter().enumerate() {
                    let y = (j as f64 + 0.5) * c.dy;
                    e.kappa = e
                        .kappa
                        .max((k[0][1] - newtonian_shear_rate(kind, y, t, re)).abs());
                    kb.push(k[0][1]);
                }
            }
            ChannelRun::Sph(c) => {
                let sim = &c.sim;
                let k = sim.kappa();
                let ys = sim.particles().y();
                let mut sum = vec![0.0; n];
                let mut cnt = vec![0usize; n];
                for (&y, &kxy) in ys.iter().zip(k.xy).take(sim.fluid_count()) {
                    let b = ((y * n as f64).floor().max(0.0) as usize).min(n - 1);
                    sum[b] += kxy;
                    cnt[b] += 1;
                }
                for b in 0..n {
                    let y = (b as f64 + 0.5) / n as f64;
                    let k = sum[b] / cnt[b].max(1) as f64;
                    e.kappa = e
                        .kappa
                        .max((k - newtonian_shear_rate(kind, y, t, re)).abs());
                    kb.push(k);
                }
            }
        }
        let yc: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) / n as f64).collect();
        for &yp in probes {
            e.kappa_probe = e
                .kappa_probe
                .max((qinterp(&yc, &kb, yp) - newtonian_shear_rate(kind, yp, t, re)).abs());
        }
    });
    e
}

// ---------------------------------------------------------------------------------------
// Outcome helpers.
// ---------------------------------------------------------------------------------------

/// The figure and table builders of the output layer.
pub use crate::output::plot::{dashed, figure, line, points, table};

/// `(name, values)` column helper.
pub fn col(name: impl Into<String>, v: Vec<f64>) -> (String, Vec<f64>) {
    (name.into(), v)
}

/// Sample times: every `fine` up to `t_fine`, then every `coarse` up to `t_end`.
pub fn sample_times(fine: f64, t_fine: f64, coarse: f64, t_end: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let nf = (t_fine.min(t_end) / fine).round() as usize;
    for i in 1..=nf {
        v.push(i as f64 * fine);
    }
    let mut t = t_fine + coarse;
    while t <= t_end + 1e-9 {
        v.push(t);
        t += coarse;
    }
    v
}

/// Whether `t` is (to 1e-9) one of `marks`.
pub fn is_mark(t: f64, marks: &[f64]) -> bool {
    marks.iter().any(|m| (m - t).abs() < 1e-9)
}
