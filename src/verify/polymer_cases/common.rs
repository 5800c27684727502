//! Shared machinery of the polymer-core cases: scene text, running the real homogeneous
//! driver with its history kept in memory, the exact discrete second-moment recursion of the
//! Hookean schemes, and a coupled-noise (common random numbers, optionally antithetic)
//! multi-level runner for step-size studies.

use std::path::{Path, PathBuf};

use nalgebra::Matrix3;
use rayon::prelude::*;

use crate::analytic::rouse;
use crate::polymer::noise::{chain_increments, stream, Purpose};
use crate::polymer::{
    observables, ChainIntegrator, ConfigFields, Mat3, Scheme, Scratch, Spring, ZERO3,
};
use crate::run::{RunError, Silent};
use crate::scene::{self, HomogeneousScene, Scene};
use crate::stats::MeanSe;
use crate::verify::Check;

/// Simple shear v_x = Wi·y in λ_H units: κ_xy = Wi.
pub fn shear(wi: f64) -> Mat3 {
    let mut k = ZERO3;
    k[0][1] = wi;
    k
}

/// `Mat3` → nalgebra.
pub fn to_na(k: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| k[i][j])
}

/// Name of a scheme as written in scene files.
pub fn scheme_key(s: Scheme) -> &'static str {
    match s {
        Scheme::Euler => "euler",
        Scheme::SemiImplicit => "semi_implicit",
        Scheme::Trapezoidal => "trapezoidal",
    }
}

/// Short label of a spring law.
pub fn spring_label(s: &Spring) -> String {
    match s {
        Spring::Hookean => "Hookean".to_string(),
        Spring::Fene { b } => format!("FENE b={b}"),
    }
}

/// A homogeneous scene, written as the TOML a user would write.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    /// "shear" | "none" | …
    pub flow: &'static str,
    pub rate: f64,
    pub t_end: f64,
    pub dt: f64,
    pub output_interval: f64,
    pub spring: Spring,
    pub beads: usize,
    pub fields: usize,
    pub scheme: Scheme,
    pub seed: u64,
    pub significant_figures: Option<usize>,
    pub molecular: bool,
}

impl SceneSpec {
    /// Start-up shear at `rate` with the given chain; 10 significant figures, no molecular output.
    pub fn shear(rate: f64, spring: Spring, beads: usize, fields: usize, scheme: Scheme) -> Self {
        SceneSpec {
            flow: "shear",
            rate,
            t_end: 1.0,
            dt: 0.01,
            output_interval: 0.1,
            spring,
            beads,
            fields,
            scheme,
            seed: 1,
            significant_figures: None,
            molecular: false,
        }
    }

    /// The scene file text.
    pub fn text(&self) -> String {
        let mut s = String::new();
        s.push_str("[scene]\nkind = \"homogeneous\"\n");
        s.push_str(&format!("flow = \"{}\"\n", self.flow));
        if self.flow != "none" {
            s.push_str(&format!("rate = {:?}\n", self.rate));
        }
        s.push_str(&format!(
            "t_end = {:?}\ndt = {:?}\noutput_interval = {:?}\n\n[polymer]\n",
            self.t_end, self.dt, self.output_interval
        ));
        match self.spring {
            Spring::Hookean => s.push_str("spring = \"hookean\"\n"),
            Spring::Fene { b } => s.push_str(&format!("spring = \"fene\"\nb = {b:?}\n")),
        }
        s.push_str(&format!(
            "beads = {}\nfields = {}\nintegrator = \"{}\"\nseed = {}\n",
            self.beads,
            self.fields,
            scheme_key(self.scheme),
            self.seed
        ));
        if self.molecular {
            s.push_str("\n[observables]\nmolecular = true\n");
        }
        if let Some(sf) = self.significant_figures {
            s.push_str(&format!("\n[output]\nsignificant_figures = {sf}\n"));
        }
        s
    }

    /// Parsed and validated by the real scene layer (panics with the validation message).
    pub fn scene(&self) -> HomogeneousScene {
        match scene::parse_scene(&self.text()) {
            Ok(Scene::Homogeneous(h)) => h,
            Ok(_) => panic!("not a homogeneous scene:\n{}", self.text()),
            Err(e) => panic!("scene rejected: {e}\n{}", self.text()),
        }
    }
}

/// A fresh, empty directory under the system temp dir, removed on drop.
pub fn temp_dir(tag: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("chainsph_{tag}_"))
        .tempdir()
        .expect("creating a temporary directory")
}

/// A CSV file read back: header and numeric rows (the output layer's reader).
pub type CsvData = crate::output::CsvTable;

/// Read a numeric CSV with a header; panics naming the file (a missing or malformed file is
/// a bug of the case).
pub fn read_csv(path: &Path) -> CsvData {
    CsvData::read(path).unwrap_or_else(|e| panic!("{e}"))
}

/// Run a homogeneous scene through the real driver loop (`crate::run::homogeneous::collect`)
/// and keep `history.csv` in memory, rounded exactly as the file is written and read back
/// (`significant_figures`), so the values are those of the file. Returns the run error, if
/// any, together with whatever rows were taken.
pub fn run_scene(spec: &SceneSpec) -> (Result<crate::run::RunSummary, RunError>, CsvData) {
    crate::run::homogeneous::collect(&spec.scene(), &mut Silent)
}

/// Reference data file of this crate.
pub fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reference_data")
        .join(name)
}

// ---------------------------------------------------------------------------------------
// Exact discrete second moments of the Hookean schemes.
// ---------------------------------------------------------------------------------------

/// Exact expectation of Σᵢ **Q**ᵢ**Q**ᵢ (3×3) produced by `scheme` for a Hookean chain of
/// `beads` beads with constant κ (λ_H units) and step `dt`, from exact equilibrium, at steps
/// 0, `every`, 2·`every`, … ≤ `steps`.
///
/// Derivation (independent of the integrator code). The schemes are linear for Hookean
/// springs, and the Rouse transformation Q̃ₖ = Σᵢ Sₖᵢ Qᵢ decouples the converged fixed point
/// (METHOD.md §3.1) into modes with eigenvalue aₖ of A and a = Δt/4:
///
/// * Euler:        Q̃′ = [(1 − a aₖ)I + Δt κ] Q̃ + ΔB̃,
/// * Somasi SI:    [(1 + a aₖ)I − ½Δt κ] Q̃′ = (I + ½Δt κ) Q̃ + ΔB̃,
/// * trapezoidal:  [(1 + ½a aₖ)I − ½Δt κ] Q̃′ = [(1 − ½a aₖ)I + ½Δt κ] Q̃ + ΔB̃,
///
/// with ⟨ΔB̃ₖΔB̃ₖᵀ⟩ = aₖΔt/2 · I (B Bᵀ = A). Hence Cₖ′ = P Cₖ Pᵀ + (aₖΔt/2) R Rᵀ with
/// R = L⁻¹, P = R·(right-hand matrix), Cₖ(0) = I, and Σᵢ⟨QᵢQᵢ⟩ = Σₖ Cₖ (S orthonormal).
/// For M = 2 and Euler this is METHOD.md §7.7's recursion.
pub fn hookean_discrete_moments(
    beads: usize,
    scheme: Scheme,
    kappa: &Mat3,
    dt: f64,
    steps: usize,
    every: usize,
) -> Vec<Matrix3<f64>> {
    let k = to_na(kappa);
    let id = Matrix3::<f64>::identity();
    let a = 0.25 * dt;
    let nrec = steps / every + 1;
    let mut out = vec![Matrix3::<f64>::zeros(); nrec];
    for ak in rouse::rouse_eigenvalues(beads) {
        let (p, r) = match scheme {
            Scheme::Euler => (id * (1.0 - a * ak) + k * dt, id),
            Scheme::SemiImplicit => {
                let r = (id * (1.0 + a * ak) - k * (0.5 * dt))
                    .try_inverse()
                    .expect("invertible");
                (r * (id + k * (0.5 * dt)), r)
            }
            Scheme::Trapezoidal => {
                let r = (id * (1.0 + 0.5 * a * ak) - k * (0.5 * dt))
                    .try_inverse()
                    .expect("invertible");
                (r * (id * (1.0 - 0.5 * a * ak) + k * (0.5 * dt)), r)
            }
        };
        let noise = r * r.transpose() * (0.5 * ak * dt);
        let mut c = id;
        out[0] += c;
        for n in 1..=steps {
            c = p * c * p.transpose() + noise;
            if n % every == 0 {
                out[n / every] += c;
            }
        }
    }
    out
}

/// Exact Σₖ Cₖ(t) (= Σᵢ⟨QᵢQᵢ⟩) of a Hookean chain from `analytic::rouse`.
pub fn hookean_exact_moment(beads: usize, kappa: &Mat3, t: f64) -> Matrix3<f64> {
    let k = to_na(kappa);
    rouse::startup_stress(beads, &k, t) + Matrix3::identity() * (beads as f64 - 1.0)
}

// ---------------------------------------------------------------------------------------
// Coupled multi-level runner.
// ---------------------------------------------------------------------------------------

/// Per-field observables recorded by the coupled runner.
pub const OBS: [&str; 7] = ["QxQx", "QyQy", "QzQz", "QxQy", "tau_xy", "N1", "q2"];
/// Number of recorded observables.
pub const NOBS: usize = OBS.len();

/// Per-chain values: Σᵢ QxQx, Σ QyQy, Σ QzQz, Σ QxQy, τ_xy = Σ f QxQy, N1 = Σ f(QxQx − QyQy),
/// and Σ Q²/(M − 1).
fn chain_obs(spring: &Spring, qx: &[f64], qy: &[f64], qz: &[f64]) -> [f64; NOBS] {
    let mut o = [0.0; NOBS];
    let ns = qx.len();
    for i in 0..ns {
        let (x, y, z) = (qx[i], qy[i], qz[i]);
        let q2 = x * x + y * y + z * z;
        let f = spring.factor(q2);
        o[0] += x * x;
        o[1] += y * y;
        o[2] += z * z;
        o[3] += x * y;
        o[4] += f * x * y;
        o[5] += f * (x * x - y * y);
        o[6] += q2 / ns as f64;
    }
    o
}

/// A coupled step-size study: the same fields, advanced with step sizes Δt₀/2^ℓ,
/// ℓ = 0..levels−1, whose Wiener increments are sums of the finest level's increments
/// (drawn from `polymer::noise` streams keyed by (seed, fine step, field)). With
/// `antithetic`, each level ℓ ≥ 1 has a second path whose increments are the level-ℓ
/// increments with each pair inside a level-(ℓ−1) step swapped (Giles & Szpruch 2014): it
/// has the same law as the level-ℓ path and the same coarse sums, and averaging it with the
/// level-ℓ path cancels the leading O(Δt) per-field fluctuation of the coarse–fine difference.
#[derive(Debug, Clone)]
pub struct Coupled {
    pub integ: ChainIntegrator,
    pub kappa: Mat3,
    pub dt0: f64,
    pub levels: usize,
    /// Coarsest steps in total (t_end = steps0·dt0).
    pub steps0: usize,
    /// Record every this many coarse steps (and at t = 0).
    pub record_every: usize,
    pub fields: usize,
    pub seed: u64,
    pub antithetic: bool,
}

/// Result of a [`Coupled`] run.
#[derive(Debug, Clone)]
pub struct CoupledRun {
    pub levels: usize,
    pub antithetic: bool,
    /// Record times (λ_H).
    pub times: Vec<f64>,
    /// `obs[field][record][path][observable]`; paths: 0..levels standard, then antithetic
    /// paths of levels 1..levels−1.
    pub obs: Vec<FieldRecord>,
    /// Fields whose integration failed at some level (excluded from all estimates).
    pub failed: Vec<usize>,
}

/// Records of one field: `[record][path][observable]`.
type FieldRecord = Vec<Vec<[f64; NOBS]>>;

impl Coupled {
    fn npaths(&self) -> usize {
        if self.antithetic {
            2 * self.levels - 1
        } else {
            self.levels
        }
    }

    /// Run the study (parallel over fields; deterministic for any thread count).
    #[allow(clippy::needless_range_loop)]
    pub fn run(&self) -> CoupledRun {
        let ns = self.integ.chain.springs();
        let l = self.levels;
        let np = self.npaths();
        let nfine = 1usize << (l - 1);
        let dtf = self.dt0 / nfine as f64;
        let ctxs: Vec<_> = (0..l)
            .map(|lv| {
                let dt = self.dt0 / (1u64 << lv) as f64;
                self.integ
                    .context(&self.kappa, &self.kappa, dt, 0, 0)
                    .expect("step context")
            })
            .collect();
        let init = ConfigFields::equilibrium(
            1,
            self.fields,
            &self.integ.chain,
            &self.integ.spring,
            self.seed,
        );
        let nrec = self.steps0 / self.record_every + 1;
        let results: Vec<(FieldRecord, bool)> = (0..self.fields)
            .into_par_iter()
            .map_init(Scratch::default, |scratch, k| {
                let r0 = k * ns..(k + 1) * ns;
                let mut q: Vec<[Vec<f64>; 3]> = (0..np)
                    .map(|_| {
                        [
                            init.qx[r0.clone()].to_vec(),
                            init.qy[r0.clone()].to_vec(),
                            init.qz[r0.clone()].to_vec(),
                        ]
                    })
                    .collect();
                let mut rec = Vec::with_capacity(nrec);
                let snap = |q: &Vec<[Vec<f64>; 3]>| -> Vec<[f64; NOBS]> {
                    q.iter()
                        .map(|p| chain_obs(&self.integ.spring, &p[0], &p[1], &p[2]))
                        .collect()
                };
                rec.push(snap(&q));
                let mut fine = vec![0.0; nfine * 3 * ns];
                let mut lvl_inc = vec![0.0; nfine * 3 * ns];
                let mut ok = true;
                'steps: for c in 0..self.steps0 {
                    for j in 0..nfine {
                        let n = (c * nfine + j) as u64;
                        let mut rng = stream(self.seed, Purpose::Wiener, n, k as u64);
                        chain_increments(
                            &mut rng,
                            &self.integ.chain,
                            dtf,
                            &mut fine[j * 3 * ns..(j + 1) * 3 * ns],
                        );
                    }
                    for lv in 0..l {
                        let m = 1usize << lv; // substeps of this level per coarse step
                        let g = nfine / m; // fine increments per substep
                        for s in 0..m {
                            let dst = &mut lvl_inc[s * 3 * ns..(s + 1) * 3 * ns];
                            dst.iter_mut().for_each(|v| *v = 0.0);
                            for j in s * g..(s + 1) * g {
                                for (d, f) in
                                    dst.iter_mut().zip(&fine[j * 3 * ns..(j + 1) * 3 * ns])
                                {
                                    *d += f;
                                }
                            }
                        }
                        let mut paths = vec![(lv, false)];
                        if self.antithetic && lv >= 1 {
                            paths.push((l + lv - 1, true));
                        }
                        for (pi, swapped) in paths {
                            for s in 0..m {
                                let src = if swapped { s ^ 1 } else { s };
                                let inc = &lvl_inc[src * 3 * ns..(src + 1) * 3 * ns];
                                let [qx, qy, qz] = &mut q[pi];
                                let step = (c * m + s) as u64;
                                if self
                                    .integ
                                    .step_chains(&ctxs[lv], qx, qy, qz, inc, k, step, 0, scratch)
                                    .is_err()
                                {
                                    ok = false;
                                    break 'steps;
                                }
                            }
                        }
                    }
                    if (c + 1) % self.record_every == 0 {
                        rec.push(snap(&q));
                    }
                }
                (rec, ok)
            })
            .collect();
        let mut obs = Vec::with_capacity(self.fields);
        let mut failed = Vec::new();
        for (k, (rec, ok)) in results.into_iter().enumerate() {
            if !ok {
                failed.push(k);
            }
            obs.push(rec);
        }
        let times = (0..nrec)
            .map(|r| (r * self.record_every) as f64 * self.dt0)
            .collect();
        CoupledRun {
            levels: l,
            antithetic: self.antithetic,
            times,
            obs,
            failed,
        }
    }
}

impl CoupledRun {
    fn valid(&self) -> impl Iterator<Item = &FieldRecord> {
        self.obs
            .iter()
            .enumerate()
            .filter(|(k, _)| self.failed.binary_search(k).is_err())
            .map(|(_, o)| o)
    }

    /// Per-field coarse–fine difference X_lv − X_{lv+1} (antithetic: X_lv − ½(X_{lv+1} + X̃_{lv+1})).
    fn diff_field(&self, f: &[Vec<[f64; NOBS]>], r: usize, lv: usize, o: usize) -> f64 {
        let fine = if self.antithetic {
            0.5 * (f[r][lv + 1][o] + f[r][self.levels + lv][o])
        } else {
            f[r][lv + 1][o]
        };
        f[r][lv][o] - fine
    }

    /// D_lv = E[X_lv − X_{lv+1}] with its SE over the same fields.
    pub fn diff(&self, r: usize, lv: usize, o: usize) -> MeanSe {
        let v: Vec<f64> = self.valid().map(|f| self.diff_field(f, r, lv, o)).collect();
        MeanSe::from_samples(&v)
    }

    /// E[X_lv − X_finest] as the per-field sum of the differences D_lv … D_{L−2}, with SE.
    pub fn diff_to_finest(&self, r: usize, lv: usize, o: usize) -> MeanSe {
        let v: Vec<f64> = self
            .valid()
            .map(|f| {
                (lv..self.levels - 1)
                    .map(|j| self.diff_field(f, r, j, o))
                    .sum::<f64>()
            })
            .collect();
        MeanSe::from_samples(&v)
    }
}

// ---------------------------------------------------------------------------------------
// Small helpers for outcomes.
// ---------------------------------------------------------------------------------------

/// Kramers stress of point 0 of `fields`.
pub fn stress_of(spring: &Spring, fields: &ConfigFields) -> observables::StressEstimate {
    let (qx, qy, qz) = fields.point(0);
    observables::stress(spring, fields.springs, qx, qy, qz)
}

/// The figure and table builders of the output layer.
pub use crate::output::plot::{dashed, figure, line, points, table};

/// Check that a run's result is Ok, as a check (1 = ok).
pub fn ran_ok<T, E: std::fmt::Display>(label: &str, r: &Result<T, E>) -> Check {
    if let Err(e) = r {
        eprintln!("{label}: {e}");
    }
    Check::abs(
        format!("{label} ran without error (1 = yes)"),
        if r.is_ok() { 1.0 } else { 0.0 },
        1.0,
        0.0,
    )
}
