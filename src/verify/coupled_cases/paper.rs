//! The paper's start-up channel flows of FENE dumbbells and chains (Xu & Yu 2016; METHOD.md
//! §6.1 cases 2–3), computed by SPH at publication accuracy and set against a converged 1-D
//! reference: velocity and τ_p,xy at the probes vs t, profiles across the channel, the
//! molecular observables (stretch, orientation angle, thickness) and the influence of M, and
//! what each run cost.
//!
//! **Runs.** Per flow (Couette and Poiseuille at (Re, Wi, β) = (0.1, 1, 0.1), the committed
//! scenes' parameters) and model (FENE dumbbells b = 10 and 50, FENE chains M = 3, 5, 10 with
//! b = 50 per spring):
//! - one SPH run (seed 1) with the Hookean control variate (README "Variance reduction":
//!   35× the fields' worth of variance for M = 5 in shear at Wi = 1), the solvent viscous
//!   limit and a polymer step Δt_Q ≤ `DTQ`;
//! - the reference: the 1-D channel solver at the same resolution, N_f, control and Δt_Q bound
//!   for R other seeds (2…R+1; R = 160 for dumbbells, 32 for M = 3, 8 for M = 5, 10 in the
//!   full tier, see `setting`), independent of the SPH run. Its mean over the seeds is the
//!   reference curve, with the SE over the seeds (a true SE: independent replicas).
//!
//! **SE of the single SPH run.** Its τ_p SE is the per-field SE of its own corrected samples.
//! A velocity has no per-field form; its SE is the seed-to-seed standard deviation of the 1-D
//! runs at the same setting. The two solvers share the statistical structure exactly (same
//! N_f, control, Δt_Q, identical Wiener-table construction, every point of a height using the
//! same fields), and `coupled_fene_sph_vs_1d` shows the paired SPH − 1-D difference of one seed
//! is small next to that spread (its SE over seeds enters that case's tolerances).
//!
//! **Tolerance of SPH vs the reference** (no value from the run under test): discretisation,
//! the committed Newtonian start-up bounds of both solvers at this resolution
//! (`startup::committed_sph_bound`, `committed_1d_bound`, window from t_from = β·`T_FIRST`;
//! re-measured each run and checked against the ceilings) times `SAFETY`, as in
//! `coupled_fene_sph_vs_1d` (u: (ε_SPH + ε_div + ε_1D)·max(1, |u|); τ_p: (1 − β)·C_true/C_used ·
//! (ε_κ,SPH + ε_κ,1D)), plus k·√(SD² + SE_ref²) with k the Student-t factor at R − 1 dof for the
//! level of ±4 normal SE.
//!
//! **Error bars smaller than the symbols.** The reference's 2 SE must stay below `BAR_FRAC`
//! (1.5 %, the size of a symbol of the report's figures relative to the plot height) of the
//! range the curve spans, for every u probe and for τ_p,xy.
use super::common::*;
use super::startup::{committed_1d_bound, committed_sph_bound, DIV_REL, SAFETY};
use crate::analytic::oldroyd_couette::{OldroydCouette, WeightConvention};
use crate::analytic::waters_king::WatersKing;
use crate::coupling::Solver;
use crate::run::channel::Frame;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Largest polymer step Δt_Q (L/U) of the runs: the coupling error of the semi-implicit step is
/// O(Δt_Q/λ_H) relative (≤ 1e-3 here), below the statistical error.
const DTQ: f64 = 2e-3;
/// First comparison time (L/U): the Newtonian window starts at β·T_FIRST = 0.025, the window
/// of the committed bounds at both resolutions (thinner early layers are not compared).
const T_FIRST: f64 = 0.25;
/// Largest allowed 2 SE of the reference curve, as a fraction of the range the curve spans
/// (max − min over the output times): the size of a symbol in the report's figures.
const BAR_FRAC: f64 = 0.015;

/// One flow of the paper set.
struct Flow {
    kind: &'static str,
    u_probes: Vec<f64>,
    tau_probe: f64,
}

const RE: f64 = 0.1;
const WI: f64 = 1.0;
const BETA: f64 = 0.1;

fn flows() -> Vec<Flow> {
    vec![
        Flow {
            kind: "couette",
            u_probes: vec![0.25, 0.5, 0.75],
            tau_probe: 0.5,
        },
        Flow {
            kind: "poiseuille",
            u_probes: vec![0.5, 0.25],
            tau_probe: 0.25,
        },
    ]
}

/// Resolution, ensemble and times of a tier.
struct Setting {
    n: usize,
    fields: usize,
    /// Reference seeds for dumbbells, 3-bead chains and longer chains.
    ref_seeds: [u64; 3],
    t_end: f64,
    /// Output every `out_fine` up to `t_fine` (the early elastic oscillations), then every
    /// `out_dt`.
    out_fine: f64,
    t_fine: f64,
    out_dt: f64,
    marks: Vec<f64>,
    profile_times: Vec<f64>,
    models: Vec<Model>,
    /// Whether the error-bar size is checked.
    bars: bool,
}

fn setting(tier: Tier) -> Setting {
    match tier {
        Tier::Quick => Setting {
            n: 12,
            fields: 50,
            ref_seeds: [8, 8, 8],
            t_end: 0.5,
            out_fine: 0.025,
            t_fine: 0.25,
            out_dt: 0.05,
            marks: vec![0.25, 0.5],
            profile_times: vec![0.25, 0.5],
            models: vec![Model::fene(50.0, 2), Model::fene(50.0, 3)],
            bars: false,
        },
        Tier::Full => Setting {
            n: 16,
            fields: 500,
            // The 1-D reference is cheap (1-3 s per seed for dumbbells and M = 3), so it gets
            // the seeds its error bars need: with 8 seeds the full tier measured (2026-12-15)
            // 2 SE / range = 5.8 % (Couette b = 10 dumbbell tau_p, where the Hookean control
            // helps least), 3.5-3.7 % (Poiseuille M = 2 u and tau_p), 2.2 % (Poiseuille M = 3),
            // <= 1.4 % elsewhere; SE falls as seeds^(-1/2), so 160 / 32 seeds bring these to
            // 1.3 % / 1.1 %, below the 1.5 % of `BAR_FRAC`.
            ref_seeds: [160, 32, 8],
            t_end: 3.0,
            out_fine: 0.025,
            t_fine: 1.0,
            out_dt: 0.1,
            marks: vec![0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
            profile_times: vec![0.5, 1.0, 2.0, 3.0],
            models: vec![
                Model::fene(10.0, 2),
                Model::fene(50.0, 2),
                Model::fene(50.0, 3),
                Model::fene(50.0, 5),
                Model::fene(50.0, 10),
            ],
            bars: true,
        },
    }
}

impl Setting {
    fn seeds(&self, m: &Model) -> u64 {
        match m.beads {
            2 => self.ref_seeds[0],
            3 => self.ref_seeds[1],
            _ => self.ref_seeds[2],
        }
    }
}

/// What one run records at an output time.
#[derive(Clone)]
struct Sample {
    /// Nominal output time (L/U); the run's actual time is within one flow step after it.
    t_nominal: f64,
    t: f64,
    u: Vec<f64>,
    tau: f64,
    tau_se: f64,
    /// stretch, orientation angle (deg), thickness at the τ probe.
    mol: [f64; 3],
}

/// One run: samples at every output time, frames at the profile times, wall time.
struct Record {
    samples: Vec<Sample>,
    profiles: Vec<Frame>,
    seconds: f64,
    dt_q: f64,
    substeps: usize,
}

/// The scene of one run (model, solver, seed) with the given substeps.
fn spec_for(
    solver: &'static str,
    flow: &Flow,
    m: Model,
    st: &Setting,
    seed: u64,
    substeps: usize,
) -> Spec {
    let mut s = Spec::polymer(flow.kind, solver, st.n, RE, WI, BETA, m, st.fields);
    s.seed = seed;
    s.t_end = st.t_end;
    s.solvent_viscous_limit = true;
    s.hookean_control = true;
    s.molecular = true;
    s.substeps = substeps;
    s
}

/// The largest substeps with Δt_Q = substeps·Δt ≤ `DTQ` (Δt of the SPH solvent rule depends
/// on the substeps, so each candidate is set up and asked; Δt does not depend on the seed, so
/// this runs once per solver and model).
fn substeps_for(solver: &'static str, flow: &Flow, m: Model, st: &Setting) -> usize {
    let mut best = 1;
    for sub in 1..=64 {
        let s = spec_for(solver, flow, m, st, 1, sub);
        let dt = new_run(&s.scene(), &s).dt();
        if sub as f64 * dt <= DTQ * (1.0 + 1e-9) {
            best = sub;
        } else {
            break;
        }
    }
    best
}

/// One run's SD from the SE of a mean over independent runs.
fn sd(ms: &MeanSe) -> f64 {
    ms.se * (ms.n as f64).sqrt()
}

fn record(spec: &Spec, flow: &Flow, st: &Setting) -> Record {
    let times = sample_times(st.out_fine, st.t_fine, st.out_dt, st.t_end);
    let mut samples = Vec::new();
    let mut profiles = Vec::new();
    let mut dt_q = 0.0;
    let seconds = run_sampled(spec, &times, |run, sc, i| {
        let f = run.frame(sc, spec.n);
        dt_q = run.dt() * spec.substeps as f64;
        let col = |k: usize| tau_col(&f, k);
        let mol = |k: usize| -> f64 {
            let v: Vec<f64> = f.mol.iter().map(|a| a[k]).collect();
            qinterp(&f.y, &v, flow.tau_probe)
        };
        samples.push(Sample {
            t_nominal: times[i],
            t: f.t,
            u: flow.u_probes.iter().map(|&y| probe_u(run, &f, y)).collect(),
            tau: qinterp(&f.y, &col(2), flow.tau_probe),
            tau_se: qinterp(&f.y, &col(3), flow.tau_probe),
            mol: [mol(0), mol(1), mol(2)],
        });
        if st
            .profile_times
            .iter()
            .any(|&tp| (tp - times[i]).abs() < 1e-9)
        {
            profiles.push(f);
        }
    });
    Record {
        samples,
        profiles,
        seconds,
        dt_q,
        substeps: spec.substeps,
    }
}

/// Mean and SE over the reference seeds of `x(record)`.
fn over_refs(refs: &[Record], x: impl Fn(&Record) -> f64) -> MeanSe {
    MeanSe::from_samples(&refs.iter().map(x).collect::<Vec<_>>())
}

/// The FENE-free (Hookean chain, Oldroyd-B/Rouse) solution of the same flow, for contrast:
/// u at the probes and τ_p,xy at the τ probe at time `t`. None for Poiseuille chains (no
/// multi-mode Waters–King series in the crate).
enum Hookean {
    Couette(OldroydCouette),
    Poiseuille(WatersKing),
}

fn hookean_contrast(flow: &Flow, m: &Model) -> Option<Hookean> {
    match flow.kind {
        "couette" => Some(Hookean::Couette(OldroydCouette::rouse_chain(
            RE,
            WI,
            BETA,
            m.beads,
            WeightConvention::Dumbbell,
        ))),
        _ if m.beads == 2 => Some(Hookean::Poiseuille(WatersKing::new(RE, WI, BETA))),
        _ => None,
    }
}

impl Hookean {
    fn eval(&self, flow: &Flow, t: f64) -> (Vec<f64>, f64) {
        match self {
            Hookean::Couette(o) => {
                let s = o.snapshot(t);
                (
                    flow.u_probes.iter().map(|&y| s.velocity(y)).collect(),
                    s.tau_p_xy(flow.tau_probe),
                )
            }
            Hookean::Poiseuille(w) => (
                flow.u_probes.iter().map(|&y| w.velocity(y, t)).collect(),
                w.tau_p_xy(flow.tau_probe, t),
            ),
        }
    }
}

const MOL_NAMES: [(&str, &str); 3] = [
    ("stretch", "stretch sqrt(<R^2>)/L [-]"),
    ("orientation_angle", "orientation angle chi [deg]"),
    ("thickness", "thickness sqrt(<G_yy>) [sqrt(kT/H)]"),
];

/// The paper set: SPH against the converged 1-D reference for every flow and model.
pub fn fene_chains(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let st = setting(tier);
    let mut heads = Vec::new();
    // Trade-off table: one row per (flow, model).
    let mut cost: Vec<Vec<f64>> = vec![Vec::new(); 13];
    for (fi, flow) in flows().iter().enumerate() {
        let probes: Vec<f64> = flow
            .u_probes
            .iter()
            .cloned()
            .chain([flow.tau_probe])
            .collect();
        let t_from = BETA * T_FIRST;
        assert!(
            20.0 * t_from <= st.t_end + 1e-12,
            "Newtonian window inside t_end"
        );
        let e_s = committed_sph_bound(flow.kind, st.n, RE, t_from);
        let e_d = committed_1d_bound(flow.kind, st.n, RE, t_from);
        let e_s_meas = newtonian_error(flow.kind, "sph", st.n, RE, t_from, st.t_end, &probes);
        let e_d_meas =
            newtonian_error(flow.kind, "channel_1d", st.n, RE, t_from, st.t_end, &probes);
        ceiling_checks(&mut out, &format!("{} SPH", flow.kind), &e_s_meas, &e_s);
        ceiling_checks(&mut out, &format!("{} 1-D", flow.kind), &e_d_meas, &e_d);

        // All runs of this flow in parallel: per model the SPH run (seed 1) and the reference
        // seeds 2..=seeds+1 of the 1-D solver.
        // The b = 10 dumbbells only in Couette (the paper's FENE-dumbbell case); Poiseuille
        // is the chain case (METHOD.md §6.1 cases 2 and 4), with the b = 50 dumbbell as M = 2.
        let models: Vec<Model> = st
            .models
            .iter()
            .copied()
            .filter(|m| flow.kind == "couette" || *m != Model::fene(10.0, 2))
            .collect();
        let seeds: Vec<u64> = models.iter().map(|m| st.seeds(m)).collect();
        let jobs: Vec<(usize, &'static str, u64)> = (0..models.len())
            .flat_map(|mi| {
                std::iter::once((mi, "sph", 1))
                    .chain((2..=seeds[mi] + 1).map(move |s| (mi, "channel_1d", s)))
            })
            .collect();
        let subs: Vec<(usize, usize)> = models
            .iter()
            .map(|&m| {
                (
                    substeps_for("sph", flow, m, &st),
                    substeps_for("channel_1d", flow, m, &st),
                )
            })
            .collect();
        let idx: Vec<u64> = (0..jobs.len() as u64).collect();
        let mut recs: Vec<Option<Record>> = replicas(&idx, |j| {
            let (mi, solver, seed) = jobs[j as usize];
            let sub = if solver == "sph" {
                subs[mi].0
            } else {
                subs[mi].1
            };
            let spec = spec_for(solver, flow, models[mi], &st, seed, sub);
            Some(record(&spec, flow, &st))
        });
        let mut sph_all = Vec::new();
        let mut ref_all = Vec::new();
        for (mi, m) in models.iter().enumerate() {
            let mut sph = None;
            let mut refs = Vec::new();
            for (j, &(mj, solver, _)) in jobs.iter().enumerate() {
                if mj == mi {
                    let r = recs[j].take().expect("record");
                    if solver == "sph" {
                        sph = Some(r);
                    } else {
                        refs.push(r);
                    }
                }
            }
            let sph = sph.expect("SPH run");
            compare(
                &mut out,
                flow,
                m,
                &st,
                &sph,
                &refs,
                // Student-t factor at the reference's degrees of freedom, ±4 normal SE level
                crate::stats::t_factor(refs.len() as f64 - 1.0, 4.0),
                &e_s,
                &e_d,
                &mut cost,
                fi,
                &mut heads,
            );
            sph_all.push(sph);
            ref_all.push(refs);
        }
        influence_of_m(&mut out, flow, &models, &sph_all, &ref_all);
    }
    out.tables.push(table(
        "paper_cost_accuracy",
        vec![
            col("flow (0 couette, 1 poiseuille)", cost[0].clone()),
            col("beads M", cost[1].clone()),
            col("b", cost[2].clone()),
            col("N_f", cost[3].clone()),
            col("particles_across", cost[4].clone()),
            col("polymer step dt_Q [L/U]", cost[5].clone()),
            col("SPH wall time [s]", cost[6].clone()),
            col("1-D wall time per seed [s]", cost[7].clone()),
            col(
                "RMS |u_SPH - u_ref| over probes and marks [U]",
                cost[8].clone(),
            ),
            col("RMS SD of one run's u [U]", cost[9].clone()),
            col("RMS |tau_SPH - tau_ref| / max|tau_ref|", cost[10].clone()),
            col("RMS SE of SPH tau / max|tau_ref|", cost[11].clone()),
            col("worst check |error|/tol", cost[12].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}

/// Checks, tables and figures of one (flow, model).
#[allow(clippy::too_many_arguments)]
fn compare(
    out: &mut CaseOutcome,
    flow: &Flow,
    m: &Model,
    st: &Setting,
    sph: &Record,
    refs: &[Record],
    k: f64,
    e_s: &DiscError,
    e_d: &DiscError,
    cost: &mut [Vec<f64>],
    fi: usize,
    heads: &mut Vec<String>,
) {
    let tag = format!("{}_{}", flow.kind, m.tag());
    let lab = format!("{} {}", flow.kind, m.label());
    let ratio = m.c_true(); // C_true / C_used, dumbbell scale
    let e_div = match flow.kind {
        "couette" => 0.0,
        _ => {
            let eta_p = (1.0 - BETA) * ratio;
            DIV_REL * eta_p / (BETA + eta_p)
        }
    };
    let nt = sph.samples.len();
    assert!(refs.iter().all(|r| r.samples.len() == nt), "same outputs");
    let t: Vec<f64> = sph.samples.iter().map(|s| s.t).collect();
    let nu = flow.u_probes.len();
    // Reference means/SEs and single-run SDs per time.
    let u_ref: Vec<Vec<MeanSe>> = (0..nu)
        .map(|q| {
            (0..nt)
                .map(|i| over_refs(refs, |r| r.samples[i].u[q]))
                .collect()
        })
        .collect();
    let tau_ref: Vec<MeanSe> = (0..nt)
        .map(|i| over_refs(refs, |r| r.samples[i].tau))
        .collect();
    let mol_ref: Vec<Vec<MeanSe>> = (0..3)
        .map(|c| {
            (0..nt)
                .map(|i| over_refs(refs, |r| r.samples[i].mol[c]))
                .collect()
        })
        .collect();
    let tau_max = tau_ref.iter().map(|m| m.mean.abs()).fold(0.0, f64::max);
    let mut worst = (0.0f64, String::new());
    let (mut su, mut su_sd, mut nus) = (0.0, 0.0, 0usize);
    let (mut stau, mut stau_se, mut ntau) = (0.0, 0.0, 0usize);
    // Largest 2 SE of a reference curve relative to the range it spans.
    let bar = |c: &[MeanSe]| -> f64 {
        let hi = c.iter().map(|m| m.mean).fold(f64::NEG_INFINITY, f64::max);
        let lo = c.iter().map(|m| m.mean).fold(f64::INFINITY, f64::min);
        c.iter().map(|m| 2.0 * m.se).fold(0.0, f64::max) / (hi - lo)
    };
    let bar_u = u_ref.iter().map(|c| bar(c)).fold(0.0, f64::max);
    let bar_tau = bar(&tau_ref);
    for (i, s) in sph.samples.iter().enumerate() {
        if !is_mark(s.t_nominal, &st.marks) {
            continue;
        }
        for (q, &yp) in flow.u_probes.iter().enumerate() {
            let r = &u_ref[q][i];
            let d = s.u[q] - r.mean;
            let stat = (sd(r).powi(2) + r.se * r.se).sqrt();
            let tol = SAFETY * (e_s.u + e_div + e_d.u) * r.mean.abs().max(1.0) + k * stat;
            out.checks.push(Check::abs(
                format!("{lab} t={:.2}: u_SPH - u_ref at y={yp} [U]", t[i]),
                s.u[q],
                r.mean,
                tol,
            ));
            if d.abs() / tol > worst.0 {
                worst = (d.abs() / tol, format!("u(y={yp}) t={:.2}", t[i]));
            }
            su += d * d;
            su_sd += sd(r).powi(2);
            nus += 1;
        }
        let r = &tau_ref[i];
        let d = s.tau - r.mean;
        let stat = (s.tau_se * s.tau_se + r.se * r.se).sqrt();
        let tol = SAFETY * (1.0 - BETA) * ratio * (e_s.kappa_probe + e_d.kappa_probe) + k * stat;
        out.checks.push(Check::abs(
            format!(
                "{lab} t={:.2}: tau_p_xy SPH - ref at y={} [eta0 U/L]",
                t[i], flow.tau_probe
            ),
            s.tau,
            r.mean,
            tol,
        ));
        if d.abs() / tol > worst.0 {
            worst = (d.abs() / tol, format!("tau t={:.2}", t[i]));
        }
        stau += d * d;
        stau_se += s.tau_se * s.tau_se;
        ntau += 1;
    }
    // The error-bar bounds are the full tier's promise (the quick tier's N_f = 50 only
    // exercises the code path).
    if st.bars {
        out.checks.push(Check::at_most(
            format!("{lab}: largest 2 SE of the reference u / the range of its curve"),
            bar_u,
            BAR_FRAC,
            0.0,
        ));
        out.checks.push(Check::at_most(
            format!("{lab}: largest 2 SE of the reference tau_p_xy / the range of its curve"),
            bar_tau,
            BAR_FRAC,
            0.0,
        ));
    }
    let rms = |s: f64, n: usize| (s / n.max(1) as f64).sqrt();
    let ref_secs = refs.iter().map(|r| r.seconds).sum::<f64>() / refs.len() as f64;
    let b = match m.spring {
        crate::polymer::Spring::Fene { b } => b,
        crate::polymer::Spring::Hookean => f64::INFINITY,
    };
    for (c, v) in [
        fi as f64,
        m.beads as f64,
        b,
        st.fields as f64,
        st.n as f64,
        sph.dt_q,
        sph.seconds,
        ref_secs,
        rms(su, nus),
        rms(su_sd, nus),
        rms(stau, ntau) / tau_max,
        rms(stau_se, ntau) / tau_max,
        worst.0,
    ]
    .into_iter()
    .enumerate()
    {
        cost[c].push(v);
    }
    heads.push(format!(
        "{lab}: worst |SPH-ref|/tol {:.2} ({}), RMS u error {:.1e} U, tau {:.1} %, SPH {:.0} s (substeps {}, dt_Q {:.1e})",
        worst.0,
        worst.1,
        rms(su, nus),
        100.0 * rms(stau, ntau) / tau_max,
        sph.seconds,
        sph.substeps,
        sph.dt_q
    ));

    // History table and figures.
    let hook = hookean_contrast(flow, m);
    let hk: Vec<(Vec<f64>, f64)> = match &hook {
        Some(h) => t.iter().map(|&ti| h.eval(flow, ti)).collect(),
        None => Vec::new(),
    };
    let mut named = vec![col("t [L/U]", t.clone())];
    for (q, &yp) in flow.u_probes.iter().enumerate() {
        let g = |f: &dyn Fn(usize) -> f64| (0..nt).map(f).collect::<Vec<f64>>();
        named.push(col(
            format!("u(y={yp}) SPH [U]"),
            g(&|i| sph.samples[i].u[q]),
        ));
        named.push(col(
            format!("u(y={yp}) SD one run [U]"),
            g(&|i| sd(&u_ref[q][i])),
        ));
        named.push(col(format!("u(y={yp}) ref [U]"), g(&|i| u_ref[q][i].mean)));
        named.push(col(format!("u(y={yp}) ref SE [U]"), g(&|i| u_ref[q][i].se)));
    }
    let tp = flow.tau_probe;
    named.push(col(
        format!("tau_p_xy(y={tp}) SPH [eta0 U/L]"),
        sph.samples.iter().map(|s| s.tau).collect(),
    ));
    named.push(col(
        format!("tau_p_xy(y={tp}) SPH SE [eta0 U/L]"),
        sph.samples.iter().map(|s| s.tau_se).collect(),
    ));
    named.push(col(
        format!("tau_p_xy(y={tp}) ref [eta0 U/L]"),
        tau_ref.iter().map(|m| m.mean).collect(),
    ));
    named.push(col(
        format!("tau_p_xy(y={tp}) ref SE [eta0 U/L]"),
        tau_ref.iter().map(|m| m.se).collect(),
    ));
    for (c, (name, _)) in MOL_NAMES.iter().enumerate() {
        named.push(col(
            format!("{name}(y={tp}) SPH"),
            sph.samples.iter().map(|s| s.mol[c]).collect(),
        ));
        named.push(col(
            format!("{name}(y={tp}) ref"),
            mol_ref[c].iter().map(|m| m.mean).collect(),
        ));
        named.push(col(
            format!("{name}(y={tp}) ref SE"),
            mol_ref[c].iter().map(|m| m.se).collect(),
        ));
    }
    if !hk.is_empty() {
        for q in 0..nu {
            named.push(col(
                format!("u(y={}) Hookean (Oldroyd-B) [U]", flow.u_probes[q]),
                hk.iter().map(|h| h.0[q]).collect(),
            ));
        }
        named.push(col(
            format!("tau_p_xy(y={tp}) Hookean (Oldroyd-B) [eta0 U/L]"),
            hk.iter().map(|h| h.1).collect(),
        ));
    }
    out.tables
        .push(table(format!("paper_history_{tag}"), named));

    let mut us = Vec::new();
    for (q, &yp) in flow.u_probes.iter().enumerate() {
        us.push(points(
            format!("SPH u(y={yp}) (bars: one run)"),
            t.clone(),
            sph.samples.iter().map(|s| s.u[q]).collect(),
            u_ref[q].iter().map(sd).collect(),
        ));
        us.push(line(
            format!("1-D reference u(y={yp}), {} seeds", refs.len()),
            t.clone(),
            u_ref[q].iter().map(|m| m.mean).collect(),
        ));
        if !hk.is_empty() {
            us.push(dashed(
                format!("Hookean (Oldroyd-B) u(y={yp})"),
                t.clone(),
                hk.iter().map(|h| h.0[q]).collect(),
            ));
        }
    }
    out.figures.push(figure(
        format!("paper_velocity_{tag}"),
        format!(
            "{lab}: start-up velocity at the probes, SPH {} across, N_f = {} (Hookean control) vs the 1-D reference",
            st.n, st.fields
        ),
        "t [L/U]",
        "u [U]",
        false,
        us,
    ));
    let mut ts = vec![
        points(
            format!("SPH tau_p,xy(y={tp})"),
            t.clone(),
            sph.samples.iter().map(|s| s.tau).collect(),
            sph.samples.iter().map(|s| s.tau_se).collect(),
        ),
        points(
            format!(
                "1-D reference tau_p,xy(y={tp}) (±2 SE, {} seeds)",
                refs.len()
            ),
            t.clone(),
            tau_ref.iter().map(|m| m.mean).collect(),
            tau_ref.iter().map(|m| m.se).collect(),
        ),
    ];
    if !hk.is_empty() {
        ts.push(dashed(
            format!("Hookean (Oldroyd-B) tau_p,xy(y={tp})"),
            t.clone(),
            hk.iter().map(|h| h.1).collect(),
        ));
    }
    out.figures.push(figure(
        format!("paper_stress_{tag}"),
        format!("{lab}: polymer shear stress at y = {tp}"),
        "t [L/U]",
        "tau_p,xy [eta0 U/L]",
        false,
        ts,
    ));

    // Profiles at the profile times: u and τ_p,xy across the channel, SPH bins and the
    // reference's cells (same n), reference SE over seeds.
    let np = sph.profiles.len();
    let mut pu = Vec::new();
    let mut pt = Vec::new();
    let mut pcols = vec![col("y [L]", sph.profiles[0].y.clone())];
    for p in 0..np {
        let f = &sph.profiles[p];
        let ny = f.y.len();
        let ur: Vec<MeanSe> = (0..ny)
            .map(|j| over_refs(refs, |r| r.profiles[p].u[j]))
            .collect();
        let tr: Vec<MeanSe> = (0..ny)
            .map(|j| over_refs(refs, |r| r.profiles[p].tau[j][2]))
            .collect();
        let tt = f.t;
        pu.push(points(
            format!("SPH t={tt:.1}"),
            f.y.clone(),
            f.u.clone(),
            ur.iter().map(sd).collect(),
        ));
        pu.push(line(
            format!("reference t={tt:.1}"),
            f.y.clone(),
            ur.iter().map(|m| m.mean).collect(),
        ));
        pt.push(points(
            format!("SPH t={tt:.1}"),
            f.y.clone(),
            tau_col(f, 2),
            tau_col(f, 3),
        ));
        pt.push(line(
            format!("reference t={tt:.1}"),
            f.y.clone(),
            tr.iter().map(|m| m.mean).collect(),
        ));
        pcols.push(col(format!("u SPH t={tt:.2} [U]"), f.u.clone()));
        pcols.push(col(
            format!("u ref t={tt:.2} [U]"),
            ur.iter().map(|m| m.mean).collect(),
        ));
        pcols.push(col(
            format!("u ref SE t={tt:.2} [U]"),
            ur.iter().map(|m| m.se).collect(),
        ));
        pcols.push(col(
            format!("tau_p_xy SPH t={tt:.2} [eta0 U/L]"),
            tau_col(f, 2),
        ));
        pcols.push(col(
            format!("tau_p_xy SPH SE t={tt:.2} [eta0 U/L]"),
            tau_col(f, 3),
        ));
        pcols.push(col(
            format!("tau_p_xy ref t={tt:.2} [eta0 U/L]"),
            tr.iter().map(|m| m.mean).collect(),
        ));
        pcols.push(col(
            format!("tau_p_xy ref SE t={tt:.2} [eta0 U/L]"),
            tr.iter().map(|m| m.se).collect(),
        ));
        for (c, (name, _)) in MOL_NAMES.iter().enumerate() {
            pcols.push(col(
                format!("{name} SPH t={tt:.2}"),
                f.mol.iter().map(|a| a[c]).collect(),
            ));
        }
    }
    out.tables
        .push(table(format!("paper_profiles_{tag}"), pcols));
    out.figures.push(figure(
        format!("paper_profile_u_{tag}"),
        format!("{lab}: velocity across the channel (SPH bars: one run)"),
        "y [L]",
        "u [U]",
        false,
        pu,
    ));
    out.figures.push(figure(
        format!("paper_profile_tau_{tag}"),
        format!("{lab}: polymer shear stress across the channel"),
        "y [L]",
        "tau_p,xy [eta0 U/L]",
        false,
        pt,
    ));
}

/// One figure per molecular observable with every M: at the τ probe vs t, and across the
/// channel at the last profile time.
fn influence_of_m(
    out: &mut CaseOutcome,
    flow: &Flow,
    models: &[Model],
    sph: &[Record],
    refs: &[Vec<Record>],
) {
    let tp = flow.tau_probe;
    for (c, (name, axis)) in MOL_NAMES.iter().enumerate() {
        let mut sv = Vec::new();
        let mut sp = Vec::new();
        for (mi, m) in models.iter().enumerate() {
            let r = &refs[mi];
            let t: Vec<f64> = sph[mi].samples.iter().map(|s| s.t).collect();
            let nt = t.len();
            let ms: Vec<MeanSe> = (0..nt)
                .map(|i| over_refs(r, |x| x.samples[i].mol[c]))
                .collect();
            sv.push(points(
                format!("SPH {} (bars: one run)", m.label()),
                t.clone(),
                sph[mi].samples.iter().map(|s| s.mol[c]).collect(),
                ms.iter().map(sd).collect(),
            ));
            sv.push(line(
                format!("1-D reference {}", m.label()),
                t,
                ms.iter().map(|m| m.mean).collect(),
            ));
            let last = sph[mi].profiles.len() - 1;
            let f = &sph[mi].profiles[last];
            let ny = f.y.len();
            let pm: Vec<MeanSe> = (0..ny)
                .map(|j| over_refs(r, |x| x.profiles[last].mol[j][c]))
                .collect();
            sp.push(points(
                format!("SPH {} t={:.1}", m.label(), f.t),
                f.y.clone(),
                f.mol.iter().map(|a| a[c]).collect(),
                pm.iter().map(sd).collect(),
            ));
            sp.push(line(
                format!("1-D reference {}", m.label()),
                f.y.clone(),
                pm.iter().map(|m| m.mean).collect(),
            ));
        }
        out.figures.push(figure(
            format!("paper_{name}_vs_t_{}", flow.kind),
            format!(
                "{}: {name} at y = {tp} for every M (influence of M)",
                flow.kind
            ),
            "t [L/U]",
            axis,
            false,
            sv,
        ));
        out.figures.push(figure(
            format!("paper_{name}_profile_{}", flow.kind),
            format!(
                "{}: {name} across the channel at the last profile time, every M",
                flow.kind
            ),
            "y [L]",
            axis,
            false,
            sp,
        ));
    }
}
