//! Start-up channel flows of Hookean models against the exact Oldroyd-B solutions: dumbbells
//! in Couette (METHOD.md §7.4) and Poiseuille (Waters & King, §7.5), and the M = 3 Rouse
//! chain in Couette against the multi-mode series under both stress-scale conventions.
//!
//! Statistics. The velocity of a single run fluctuates with the noise realisation (the
//! shared-noise stress fluctuations differ between heights whose κ histories differ, and
//! their gradient drives u), so every solver is run as R independent replicas (seeds
//! 1..R) and the SE is the replica standard deviation / √R. The SPH mean uses the 1-D
//! replicas of the same seeds as a control variate (same N_f, seeds, Δt and substeps, so
//! the noise streams coincide): Ŝ = mean_{r≤R_s}(S_r − D_r) + mean_{r≤R_d} D_r, with the
//! variance of `common::control_variate`.
//!
//! Discretisation bound. Each solver's Newtonian start-up error at the same resolution and
//! Re (`common::newtonian_error`, window from β·t_first, see there), committed once as a
//! ceiling (`committed_1d_bound`, `committed_sph_bound`; each run re-measures it and fails if
//! it has grown past the ceiling, so a worse solver cannot widen its tolerance), times a safety factor
//! 2: ε_u·max(1, |u|) for velocities (the momentum equation is linear in u, so the error
//! scales with the velocity magnitude; the Newtonian flows have |u| ≤ U = 1), and (1 − β)(C_true/C_used)·ε_κ for τ_p,xy (τ_p is a relaxation
//! integral of (1 − β)(C_true/C_used)κ, so a κ error bounds it; ε_κ at the probe heights).
//! For SPH, ε_u also includes the velocity error of the ∇·τ_p operator on the stress shape,
//! which a Newtonian run does not exercise: ≤ `DIV_REL` of the polymer's share of the
//! velocity (the fixed threshold of `verification/sph_wall_stress.rs`), zero in Couette.
//! Probes: the 1-D solver's nodal velocities and both solvers' cell/bin values, with
//! quadratic interpolation (`common::probe_u`).

use super::common::*;
use crate::analytic::oldroyd_couette::{OldroydCouette, WeightConvention};
use crate::analytic::waters_king::WatersKing;
use crate::coupling::Solver;
use crate::verify::{CaseOutcome, Check, Tier};

/// Safety factor on the measured Newtonian discretisation error (≤ 2 per the issue).
pub const SAFETY: f64 = 2.0;
/// First comparison time (L/U).
pub(super) const T_FIRST: f64 = 0.05;

/// The exact reference of a set.
#[derive(Clone)]
pub(super) enum Reference {
    Couette(OldroydCouette),
    Poiseuille(WatersKing),
}

impl Reference {
    /// u at `ys` and τ_p,xy at `yt`, time `t`.
    pub(super) fn eval(&self, t: f64, ys: &[f64], yt: f64) -> (Vec<f64>, f64) {
        match self {
            Reference::Couette(o) => {
                let s = o.snapshot(t);
                (ys.iter().map(|&y| s.velocity(y)).collect(), s.tau_p_xy(yt))
            }
            Reference::Poiseuille(w) => (
                ys.iter().map(|&y| w.velocity(y, t)).collect(),
                w.tau_p_xy(yt, t),
            ),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            Reference::Couette(_) => "Oldroyd-B series (analytic::oldroyd_couette)",
            Reference::Poiseuille(_) => "Waters-King series (analytic::waters_king)",
        }
    }
}

/// One parameter set of a start-up study.
struct StartupSet {
    kind: &'static str,
    re: f64,
    wi: f64,
    beta: f64,
    model: Model,
    scale: Scale,
    reference: Reference,
    /// Velocity probes.
    probes: Vec<f64>,
    /// τ_p,xy probe.
    probe_tau: f64,
    /// Height whose velocity overshoot is checked and its steady value.
    overshoot: Option<(f64, f64)>,
    /// Window [t0, t1] where the overshoot maximum is searched.
    overshoot_window: (f64, f64),
    /// Run SPH for this set.
    sph: bool,
    tag: String,
}

/// Resolution and ensemble of a tier.
struct Settings {
    n: usize,
    fields: usize,
    seeds_1d: usize,
    seeds_sph: usize,
    /// Target polymer step Δt_Q (L/U); substeps = round(Δt_Q/Δt).
    dt_q: f64,
    t_end_1d: f64,
    t_end_sph: f64,
}

/// Per-run samples: actual t, u at probes, τ at the τ probe.
#[derive(Clone, Debug)]
struct Sample {
    t: f64,
    u: Vec<f64>,
    tau: f64,
    /// The run's own SE over fields of τ at the τ probe (conditional on the flow history).
    tau_se: f64,
}

fn sample_run(spec: &Spec, times: &[f64], probes: &[f64], probe_tau: f64) -> (Vec<Sample>, f64) {
    let mut out = Vec::with_capacity(times.len());
    let secs = run_sampled(spec, times, |run, sc, _| {
        let f = run.frame(sc, spec.n);
        out.push(Sample {
            t: f.t,
            u: probes.iter().map(|&y| probe_u(run, &f, y)).collect(),
            tau: probe_txy(&f, probe_tau),
            tau_se: qinterp(&f.y, &tau_col(&f, 3), probe_tau),
        });
    });
    (out, secs)
}

/// The stable SPH step of a scene (built once; the 1-D replicas are forced to it so that the
/// noise streams of SPH and 1-D runs of one seed coincide step by step).
pub(super) fn sph_dt(spec: &Spec) -> f64 {
    let mut s = spec.clone();
    s.solver = "sph";
    let sc = s.scene();
    new_run(&sc, &s).dt()
}

/// Result of one set for one solver: per sample time, mean deviation from the reference and
/// its SE, per quantity (u at each probe, then τ).
struct SolverStats {
    t: Vec<f64>,
    /// [time][quantity] (mean deviation, SE).
    dev: Vec<Vec<(f64, f64)>>,
    /// [time][quantity] reference value.
    reference: Vec<Vec<f64>>,
}

/// Per run, per time, per quantity: deviation from the reference.
type Deviations = Vec<Vec<Vec<f64>>>;

/// (deviations, reference values [time][quantity], actual times).
fn deviations(
    runs: &[Vec<Sample>],
    r: &Reference,
    probes: &[f64],
    probe_tau: f64,
) -> (Deviations, Vec<Vec<f64>>, Vec<f64>) {
    // per run r, per time i, per quantity q
    let nq = probes.len() + 1;
    let nt = runs[0].len();
    let mut dev = vec![vec![vec![0.0; nq]; nt]; runs.len()];
    let mut reference = vec![vec![0.0; nq]; nt];
    let t: Vec<f64> = runs[0].iter().map(|s| s.t).collect();
    for i in 0..nt {
        let (ru, rt) = r.eval(runs[0][i].t, probes, probe_tau);
        for (q, v) in ru.iter().enumerate() {
            reference[i][q] = *v;
        }
        reference[i][nq - 1] = rt;
        for (k, run) in runs.iter().enumerate() {
            assert!(
                (run[i].t - runs[0][i].t).abs() < 1e-12,
                "replicas sample at the same times"
            );
            for q in 0..nq - 1 {
                dev[k][i][q] = run[i].u[q] - reference[i][q];
            }
            dev[k][i][nq - 1] = run[i].tau - reference[i][nq - 1];
        }
    }
    (dev, reference, t)
}

fn run_set(set: &StartupSet, st: &Settings, out: &mut CaseOutcome, heads: &mut Vec<String>) {
    let times_1d = sample_times(0.01, 1.0, 0.1, st.t_end_1d);
    let times_sph: Vec<f64> = times_1d
        .iter()
        .cloned()
        .filter(|&t| t <= st.t_end_sph + 1e-9)
        .collect();
    let marks = [
        0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0,
    ];
    let base = {
        let mut s = Spec::polymer(
            set.kind,
            "channel_1d",
            st.n,
            set.re,
            set.wi,
            set.beta,
            set.model,
            st.fields,
        );
        s.scale = set.scale;
        s
    };
    let mut spec_1d = base.clone();
    // The 1-D solver runs with SPH's Δt: then the replicas of one seed share their noise
    // streams step by step (the control variate of the SPH estimate), and the explicit
    // coupling's one-step stress lag, which the Newtonian bound does not see, is as small as
    // in SPH (at Re = 4 the 1-D solver's own Δt would be 4× larger).
    spec_1d.dt = Some(sph_dt(&base));
    // Substeps from the target polymer step Δt_Q (the multi-rate error is O(Δt_Q),
    // coupled_substeps), not a fixed count: at Re = 4 the flow step is 60× that at Re = 0.1.
    let dt_flow = new_run(&spec_1d.scene(), &spec_1d).dt();
    let substeps = ((st.dt_q / dt_flow).round() as usize).max(1);
    spec_1d.substeps = substeps;
    let base = {
        let mut b = base;
        b.substeps = substeps;
        b
    };
    spec_1d.t_end = st.t_end_1d;
    let seeds_1d: Vec<u64> = (1..=st.seeds_1d as u64).collect();
    let runs_1d = replicas(&seeds_1d, |s| {
        sample_run(
            &spec_1d.clone().with_seed(s),
            &times_1d,
            &set.probes,
            set.probe_tau,
        )
    });
    let secs_1d: f64 = runs_1d.iter().map(|r| r.1).sum::<f64>() / runs_1d.len() as f64;
    let runs_1d: Vec<Vec<Sample>> = runs_1d.into_iter().map(|r| r.0).collect();
    let (dev_1d, ref_1d, t_1d) = deviations(&runs_1d, &set.reference, &set.probes, set.probe_tau);

    let ratio = set.model.c_true() / set.scale.c_used(&set.model);
    let all_probes: Vec<f64> = set.probes.iter().cloned().chain([set.probe_tau]).collect();
    let t_from = set.beta * T_FIRST;
    // The 1-D discretisation bound is committed (committed_1d_bound); the same Newtonian
    // error is measured here only to check that it has not grown past the committed ceiling.
    let e_1d_meas = newtonian_error(
        set.kind,
        "channel_1d",
        st.n,
        set.re,
        t_from,
        st.t_end_1d,
        &all_probes,
    );
    let e_1d = committed_1d_bound(set.kind, st.n, set.re, t_from);
    ceiling_checks(out, &format!("{} 1-D", set.tag), &e_1d_meas, &e_1d);
    let nq = set.probes.len() + 1;
    // `r`: the reference value (velocities: the error bound scales with the velocity
    // magnitude, the equations being linear in u; the Newtonian flows have |u| ≤ U = 1).
    let tol_disc = |e: &DiscError, q: usize, r: f64| -> f64 {
        if q < nq - 1 {
            SAFETY * e.u * r.abs().max(1.0)
        } else {
            SAFETY * (1.0 - set.beta) * ratio * e.kappa_probe
        }
    };
    let qname = |q: usize| -> String {
        if q < nq - 1 {
            format!("u(y={})", set.probes[q])
        } else {
            format!("tau_p_xy(y={})", set.probe_tau)
        }
    };

    // 1-D statistics.
    let stats_1d = {
        let mut dev = Vec::new();
        for i in 0..t_1d.len() {
            let row: Vec<(f64, f64)> = (0..nq)
                .map(|q| {
                    let x: Vec<f64> = dev_1d.iter().map(|r| r[i][q]).collect();
                    let m = over(&x);
                    // Never below the per-field SE of the seed mean (τ; u has none).
                    let floor = if q == nq - 1 {
                        let r = runs_1d.len() as f64;
                        runs_1d
                            .iter()
                            .map(|run| run[i].tau_se.powi(2))
                            .sum::<f64>()
                            .sqrt()
                            / r
                    } else {
                        0.0
                    };
                    (m.mean, m.se.max(floor))
                })
                .collect();
            dev.push(row);
        }
        SolverStats {
            t: t_1d.clone(),
            dev,
            reference: ref_1d.clone(),
        }
    };

    // SPH with the 1-D control variate.
    let mut stats_sph = None;
    let mut e_sph = DiscError::default();
    let mut e_div = 0.0;
    let mut secs_sph = 0.0;
    if set.sph {
        let mut spec_s = base.clone();
        spec_s.solver = "sph";
        spec_s.t_end = st.t_end_sph;
        let seeds_s: Vec<u64> = (1..=st.seeds_sph as u64).collect();
        let runs_s = replicas(&seeds_s, |s| {
            sample_run(
                &spec_s.clone().with_seed(s),
                &times_sph,
                &set.probes,
                set.probe_tau,
            )
        });
        secs_sph = runs_s.iter().map(|r| r.1).sum::<f64>() / runs_s.len() as f64;
        let runs_s: Vec<Vec<Sample>> = runs_s.into_iter().map(|r| r.0).collect();
        let (dev_s, ref_s, t_s) = deviations(&runs_s, &set.reference, &set.probes, set.probe_tau);
        let mut dev = Vec::new();
        for i in 0..t_s.len() {
            let row: Vec<(f64, f64)> = (0..nq)
                .map(|q| {
                    let s: Vec<f64> = dev_s.iter().map(|r| r[i][q]).collect();
                    let d: Vec<f64> = dev_1d.iter().map(|r| r[i][q]).collect();
                    let m = control_variate(&s, &d);
                    (m.mean, m.se)
                })
                .collect();
            dev.push(row);
        }
        stats_sph = Some(SolverStats {
            t: t_s,
            dev,
            reference: ref_s,
        });
        // The SPH discretisation bound is committed (committed_sph_bound); the Newtonian error
        // is re-measured only to check that it has not grown past the committed ceiling.
        let e_sph_meas = newtonian_error(
            set.kind,
            "sph",
            st.n,
            set.re,
            t_from,
            st.t_end_sph,
            &all_probes,
        );
        e_sph = committed_sph_bound(set.kind, st.n, set.re, t_from);
        ceiling_checks(out, &format!("{} SPH", set.tag), &e_sph_meas, &e_sph);
        // + the SPH ∇·τ_p operator's error on the steady stress shape, which a Newtonian run
        // does not exercise: zero for the uniform Couette stress (to round-off), and for the
        // linear Poiseuille stress at most DIV_REL of ∂τ/∂y on every row by the fixed-threshold
        // test `verification/sph_wall_stress.rs`, i.e. at most DIV_REL of the polymer's share
        // of the velocity (the flow is linear in the force).
        e_div = match set.kind {
            "couette" => 0.0,
            _ => {
                let eta_p = (1.0 - set.beta) * ratio;
                DIV_REL * eta_p / (set.beta + eta_p)
            }
        };
        e_sph.u += e_div;
    }

    // Checks, tables and figures per solver.
    // SE multiplier: 1-D, Student-t at the replicas' R − 1 degrees of freedom with the tail
    // probability of 4 normal SE; SPH likewise at R_s − 1.
    let k_1d = crate::stats::t_factor(st.seeds_1d as f64 - 1.0, 4.0);
    let mut solver_list: Vec<(&str, &SolverStats, &DiscError, f64)> =
        vec![("1-D", &stats_1d, &e_1d, k_1d)];
    if let Some(s) = &stats_sph {
        // SPH: the control-variate SE has R_s − 1 degrees of freedom (R_s SPH seeds).
        let k_sph = crate::stats::t_factor(st.seeds_sph as f64 - 1.0, 4.0);
        solver_list.push(("SPH", s, &e_sph, k_sph));
    }
    for (sname, s, e, k_se) in solver_list {
        let mut worst = (0.0f64, String::new());
        for (i, &t) in s.t.iter().enumerate() {
            let nominal = times_1d[i];
            if !is_mark(nominal, &marks) {
                continue;
            }
            for q in 0..nq {
                let (m, se) = s.dev[i][q];
                let r = s.reference[i][q];
                let tol = tol_disc(e, q, r) + k_se * se;
                out.checks.push(Check::abs(
                    format!("{} {sname} t={t:.3}: {}", set.tag, qname(q)),
                    r + m,
                    r,
                    tol,
                ));
                if m.abs() / tol > worst.0 {
                    worst = (m.abs() / tol, format!("{} t={t:.2}", qname(q)));
                }
            }
        }
        // Overshoot.
        if let Some((yo, steady)) = set.overshoot {
            let q = set
                .probes
                .iter()
                .position(|&p| (p - yo).abs() < 1e-12)
                .expect("overshoot probe is a velocity probe");
            let idx: Vec<usize> = (0..s.t.len())
                .filter(|&i| s.t[i] >= set.overshoot_window.0 && s.t[i] <= set.overshoot_window.1)
                .collect();
            let (isim, vsim) = idx
                .iter()
                .map(|&i| (i, s.reference[i][q] + s.dev[i][q].0))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .expect("window");
            let vref = idx
                .iter()
                .map(|&i| s.reference[i][q])
                .fold(f64::NEG_INFINITY, f64::max);
            let se = s.dev[isim][q].1;
            let ov = vsim - steady;
            let ovr = vref - steady;
            out.checks.push(Check::abs(
                format!("{} {sname}: overshoot max_t u(y={yo}) - {steady}", set.tag),
                ov,
                ovr,
                tol_disc(e, q, vref) + k_se * se,
            ));
            // Statistical only (issue 10): the overshoot within k SE of the series, without
            // the discretisation allowance (a first-order SPH error shows here: the mirror
            // wall rule gave 0.8993 ± 0.0014 against 0.8819 in Poiseuille).
            out.checks.push(Check::abs(
                format!(
                    "{} {sname}: overshoot within k SE of the series (no discretisation allowance)",
                    set.tag
                ),
                ov,
                ovr,
                k_se * se,
            ));
            out.checks.push(Check::at_least(
                format!("{} {sname}: overshoot - 4 SE (must be > 0)", set.tag),
                ov - 4.0 * se,
                0.0,
                0.0,
            ));
            heads.push(format!(
                "{} {sname}: overshoot {ov:.4} ± {se:.4} (series {ovr:.4}) at t = {:.2}",
                set.tag, s.t[isim]
            ));
        }
        heads.push(format!(
            "{} {sname}: worst |dev|/tol {:.2} ({}); eps_u {:.2e}, eps_kappa(probe) {:.2e}",
            set.tag, worst.0, worst.1, e.u, e.kappa_probe
        ));
        // Table.
        let mut cols = vec![col("t [L/U]", s.t.clone())];
        for q in 0..nq {
            let unit = if q < nq - 1 { "[U]" } else { "[eta0 U/L]" };
            cols.push(col(
                format!("{}_sim {unit}", qname(q)),
                (0..s.t.len())
                    .map(|i| s.reference[i][q] + s.dev[i][q].0)
                    .collect(),
            ));
            cols.push(col(
                format!("{}_se {unit}", qname(q)),
                (0..s.t.len()).map(|i| s.dev[i][q].1).collect(),
            ));
            cols.push(col(
                format!("{}_ref {unit}", qname(q)),
                (0..s.t.len()).map(|i| s.reference[i][q]).collect(),
            ));
            cols.push(col(
                format!("{}_tol {unit}", qname(q)),
                (0..s.t.len())
                    .map(|i| tol_disc(e, q, s.reference[i][q]) + k_se * s.dev[i][q].1)
                    .collect(),
            ));
        }
        let stag = if sname == "SPH" { "sph" } else { "1d" };
        out.tables.push(table(format!("{}_{stag}", set.tag), cols));
        // Figures: velocity at the probes, τ at its probe; reference on a fine grid.
        let tf: Vec<f64> = sample_times(0.005, 1.0, 0.05, *s.t.last().expect("times"));
        let rf: Vec<(Vec<f64>, f64)> = tf
            .iter()
            .map(|&t| set.reference.eval(t, &set.probes, set.probe_tau))
            .collect();
        let mut su = Vec::new();
        for (q, &yp) in set.probes.iter().enumerate() {
            su.push(points(
                format!("{sname} y={yp} (±2 SE)"),
                s.t.clone(),
                (0..s.t.len())
                    .map(|i| s.reference[i][q] + s.dev[i][q].0)
                    .collect(),
                (0..s.t.len()).map(|i| s.dev[i][q].1).collect(),
            ));
            su.push(line(
                format!("series y={yp}"),
                tf.clone(),
                rf.iter().map(|r| r.0[q]).collect(),
            ));
        }
        out.figures.push(figure(
            format!("{}_{stag}_velocity", set.tag),
            format!(
                "{} {sname}: u(t) at the probes vs {}",
                set.tag,
                set.reference.name()
            ),
            "t [L/U]",
            "u [U]",
            false,
            su,
        ));
        out.figures.push(figure(
            format!("{}_{stag}_tau", set.tag),
            format!(
                "{} {sname}: tau_p,xy(y={}, t) vs {}",
                set.tag,
                set.probe_tau,
                set.reference.name()
            ),
            "t [L/U]",
            "tau_p,xy [eta0 U/L]",
            false,
            vec![
                points(
                    format!("{sname} (±2 SE)"),
                    s.t.clone(),
                    (0..s.t.len())
                        .map(|i| s.reference[i][nq - 1] + s.dev[i][nq - 1].0)
                        .collect(),
                    (0..s.t.len()).map(|i| s.dev[i][nq - 1].1).collect(),
                ),
                line("series", tf.clone(), rf.iter().map(|r| r.1).collect()),
            ],
        ));
    }
    heads.push(format!(
        "{}: substeps {substeps} (dt {dt_flow:.2e}), wall/run 1-D {secs_1d:.1} s{}",
        set.tag,
        if set.sph {
            format!(", SPH {secs_sph:.1} s")
        } else {
            String::new()
        }
    ));
    out.tables.push(table(
        format!("{}_discretisation_bound", set.tag),
        vec![
            col("solver (0 = 1-D, 1 = SPH)", vec![0.0, 1.0]),
            col("t_from [L/U]", vec![e_1d_meas.t_from, e_sph.t_from]),
            col("eps_u Newtonian [U]", vec![e_1d_meas.u, e_sph.u]),
            col(
                "eps_kappa Newtonian, all bins [U/L]",
                vec![e_1d_meas.kappa, e_sph.kappa],
            ),
            col(
                "eps_kappa Newtonian, probes [U/L]",
                vec![e_1d_meas.kappa_probe, e_sph.kappa_probe],
            ),
            col(
                "eps_wall Newtonian [eta0 U/L]",
                vec![e_1d_meas.wall, e_sph.wall],
            ),
            col("committed 1-D eps_u ceiling [U]", vec![e_1d.u, f64::NAN]),
            col(
                "committed 1-D eps_kappa(probe) ceiling [U/L]",
                vec![e_1d.kappa_probe, f64::NAN],
            ),
            col(
                "eps_div SPH div(tau_p) [U] (included in eps_u)",
                vec![0.0, e_div],
            ),
        ],
    ));
}

/// Committed Newtonian start-up error bounds of the 1-D solver (η = 1, window t_from·{1 … 20}
/// up to the set's t_end, probes of the set), the discretisation part of the 1-D tolerances
/// (issue 10 item 2: never measured by the run under test). Measured once (2026-12-15): quick
/// tier (12 cells, Re = 0.1) by `newtonian_error` itself — Couette t_from = 0.005: eps_u
/// 3.313e-3, eps_kappa(probe) 1.288e-2; Couette 0.025: 4.594e-4, 1.506e-3; Poiseuille 0.025
/// (t ≤ 3): 2.475e-4, 9.09e-4 — and full tier (20 cells) by an independent re-implementation
/// of the same explicit scheme (Python, which reproduces the quick-tier eps_u and all-bin
/// eps_kappa to 7 digits): Couette 0.005: 1.215e-3, 4.14e-3; Couette 0.025: 1.657e-4,
/// 5.22e-4; Poiseuille 0.025 (t ≤ 5): 8.89e-5, 3.53e-4 (probe value ≤ 1.5× uncertain). The
/// ceilings are ≈ 1.2× (quick, deterministic values) and ≈ 1.3–1.5× (full) those; each run
/// checks its measured error against them, so a grown 1-D error fails instead of widening.
pub(super) fn committed_1d_bound(kind: &str, n: usize, re: f64, t_from: f64) -> DiscError {
    let key = (
        kind,
        n,
        (re * 1e3).round() as i64,
        (t_from * 1e4).round() as i64,
    );
    let (u, kappa_probe) = match key {
        ("couette", 12, 100, 50) => (4.0e-3, 1.55e-2),
        ("couette", 12, 100, 250) => (5.5e-4, 1.8e-3),
        ("poiseuille", 12, 100, 250) => (3.0e-4, 1.1e-3),
        ("couette", 20, 100, 50) => (1.6e-3, 6.0e-3),
        ("couette", 20, 100, 250) => (2.2e-4, 8.0e-4),
        ("poiseuille", 20, 100, 250) => (1.2e-4, 5.5e-4),
        // full tier of `fene::sph_vs_1d` (16 cells), measured 2026-12-15 by
        // `measure::measure_sph_bounds`: Couette 0.005: 1.891e-3, 6.441e-3; Poiseuille 0.025:
        // 1.390e-4, 5.360e-4.
        ("couette", 16, 100, 50) => (2.3e-3, 7.8e-3),
        ("poiseuille", 16, 100, 250) => (1.7e-4, 6.5e-4),
        // full tier of `paper::fene_chains`, measured 2026-12-15: 2.587e-4, 8.270e-4.
        ("couette", 16, 100, 250) => (3.4e-4, 1.1e-3),
        _ => panic!(
            "no committed 1-D Newtonian error bound for {kind}, {n} cells, Re = {re}, t_from = {t_from}: measure it once (common::newtonian_error) and add it to committed_1d_bound"
        ),
    };
    DiscError {
        u,
        kappa_probe,
        t_from,
        ..Default::default()
    }
}

/// Relative force error of the SPH polymer divergence on a linear stress profile, every row:
/// the threshold that `verification/sph_wall_stress.rs` enforces (measured 7.95e-4 quintic,
/// 2.6e-3 Wendland C2, 2026-12-15).
pub const DIV_REL: f64 = 0.01;

/// Committed Newtonian start-up error bounds of the SPH solver (η = 1, window t_from·{1 … 20}
/// up to the set's SPH t_end, the set's probes), the discretisation part of the SPH
/// tolerances (issue 10 item 2). Measured once, 2026-12-15, by `newtonian_error` with the
/// extrapolated wall τ_p, the quadratic wall-velocity extension and the tension-following
/// background pressure (values in the comments), ceilings ≈ 1.3× those; each run re-measures
/// and must stay below them.
pub(super) fn committed_sph_bound(kind: &str, n: usize, re: f64, t_from: f64) -> DiscError {
    let key = (
        kind,
        n,
        (re * 1e3).round() as i64,
        (t_from * 1e4).round() as i64,
    );
    // Measured (eps_u, eps_kappa at the probes), Re = 0.1, SPH t_end 1 (quick) / 5 Couette,
    // 3 Poiseuille (full): Couette 12 across t_from 0.005: 2.108e-3, 1.981e-2; 0.025:
    // 2.717e-4, 2.329e-3; Poiseuille 12, 0.025: 7.406e-4, 1.264e-3; Couette 20, 0.005:
    // 9.925e-4, 7.187e-3; 0.025: 1.232e-4, 9.430e-4; Poiseuille 20, 0.025: 7.107e-4,
    // 1.405e-3 (`measure::measure_sph_bounds`).
    let (u, kappa_probe) = match key {
        ("couette", 12, 100, 50) => (2.8e-3, 2.6e-2),
        ("couette", 12, 100, 250) => (3.6e-4, 3.1e-3),
        ("poiseuille", 12, 100, 250) => (1.0e-3, 1.7e-3),
        ("couette", 20, 100, 50) => (1.3e-3, 9.5e-3),
        ("couette", 20, 100, 250) => (1.6e-4, 1.25e-3),
        ("poiseuille", 20, 100, 250) => (9.5e-4, 1.85e-3),
        // full tier of `fene::sph_vs_1d` (16 across), measured 2026-12-15: Couette 0.005:
        // 1.424e-3, 1.074e-2; Poiseuille 0.025: 7.408e-4, 1.369e-3.
        ("couette", 16, 100, 50) => (1.85e-3, 1.4e-2),
        ("poiseuille", 16, 100, 250) => (9.6e-4, 1.8e-3),
        // full tier of `paper::fene_chains` (16 across, window from 0.025, t_end 3), measured
        // 2026-12-15: 1.557e-4, 1.370e-3.
        ("couette", 16, 100, 250) => (2.0e-4, 1.8e-3),
        _ => panic!(
            "no committed SPH Newtonian error bound for {kind}, {n} across, Re = {re}, t_from = {t_from}: measure it once (common::newtonian_error) and add it to committed_sph_bound"
        ),
    };
    DiscError {
        u,
        kappa_probe,
        t_from,
        ..Default::default()
    }
}

fn settings(tier: Tier, kind: &str) -> Settings {
    match (tier, kind) {
        (Tier::Quick, "couette") => Settings {
            n: 12,
            fields: 250,
            seeds_1d: 24,
            seeds_sph: 8,
            dt_q: 1.75e-3,
            t_end_1d: 5.0,
            t_end_sph: 1.0,
        },
        (Tier::Quick, _) => Settings {
            n: 12,
            fields: 250,
            seeds_1d: 40,
            seeds_sph: 8,
            dt_q: 1.75e-3,
            t_end_1d: 3.0,
            t_end_sph: 1.0,
        },
        (Tier::Full, "couette") => Settings {
            n: 20,
            fields: 1000,
            seeds_1d: 24,
            seeds_sph: 8,
            dt_q: 1e-3,
            t_end_1d: 5.0,
            t_end_sph: 5.0,
        },
        (Tier::Full, _) => Settings {
            n: 20,
            fields: 1000,
            seeds_1d: 40,
            seeds_sph: 8,
            dt_q: 1e-3,
            t_end_1d: 5.0,
            t_end_sph: 3.0,
        },
    }
}

/// Hookean dumbbells, start-up Couette, (Re, Wi, β) = (0.1, 1, 0.1) and (0.1, 1, 0.5).
pub fn hookean_couette(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let st = settings(tier, "couette");
    for (re, wi, beta, name) in [(0.1, 1.0, 0.1, "h1"), (0.1, 1.0, 0.5, "h3")] {
        let set = StartupSet {
            kind: "couette",
            re,
            wi,
            beta,
            model: Model::hookean(2),
            scale: Scale::Dumbbell,
            reference: Reference::Couette(OldroydCouette::single_mode(re, wi, beta)),
            probes: vec![0.25, 0.5, 0.75],
            probe_tau: 0.5,
            overshoot: Some((0.5, 0.5)),
            overshoot_window: (0.05, 1.0),
            sph: true,
            tag: format!("couette_{name}_re{re}_wi{wi}_beta{beta}"),
        };
        run_set(&set, &st, &mut out, &mut heads);
    }
    out.headline = heads.join("; ");
    out
}

/// Hookean dumbbells, start-up Poiseuille, centreline velocity (and τ_p,xy at y = 0.25)
/// against Waters–King at (0.1, 1, 0.5) (E = 40), SPH and 1-D.
///
/// Not included: (Re, Wi, β) = (4, 1, 0.1) (E = 1, METHOD §7.5's table row). There SPH is
/// tensile-unstable (v_y grows exponentially once τ_xx ≳ 8, run stops at t ≈ 1.5 on the
/// density guard), and the 1-D solver at 12 cells deviates by 4e-3 at t = 0.5, ~10× its
/// Newtonian bound: at β/Re = 0.025 the elastic shear wave is under-resolved and its
/// dispersion error is not what a Newtonian start-up measures.
pub fn hookean_poiseuille(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let st = settings(tier, "poiseuille");
    {
        let (re, wi, beta, sph) = (0.1, 1.0, 0.5, true);
        let w = WatersKing::new(re, wi, beta);
        let set = StartupSet {
            kind: "poiseuille",
            re,
            wi,
            beta,
            model: Model::hookean(2),
            scale: Scale::Dumbbell,
            reference: Reference::Poiseuille(w),
            probes: vec![0.5],
            probe_tau: 0.25,
            overshoot: Some((0.5, 1.0)),
            overshoot_window: (0.02, 1.0),
            sph,
            tag: format!("poiseuille_re{re}_wi{wi}_beta{beta}_E{}", w.elasticity()),
        };
        run_set(&set, &st, &mut out, &mut heads);
    }
    // The series against METHOD.md §7.5's independent table (E = 1, β = 0.1; u_c/U∞ at t/λ).
    let w = WatersKing::from_elasticity(1.0, 0.1);
    for (t, v) in [
        (0.25, 0.74999),
        (0.5, 1.49255),
        (1.0, 2.49542),
        (2.0, 2.06787),
        (4.0, 1.30846),
        (6.0, 1.55914),
    ] {
        out.checks.push(Check::abs(
            format!("Waters-King u_c/U_inf (E=1, beta=0.1) t/lambda={t} vs METHOD table"),
            w.velocity_wk(0.0, t),
            v,
            1e-4,
        ));
    }
    out.headline = heads.join("; ");
    out
}

/// Hookean Rouse chain (M = 3) start-up Couette against the multi-mode series, under both
/// stress-scale conventions (1-D solver; the full tier adds SPH for the dumbbell scale).
pub fn rouse_couette(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let mut st = settings(tier, "couette");
    if tier == Tier::Quick {
        st.seeds_1d = 12;
    }
    // (Until 2026-12-15 the SPH run was cut at t = 2 here: with M = 3 on the dumbbell scale the
    // steady N1 ≈ 8 η₀U/L made it tensile-unstable at t ≈ 3. The tension-following background
    // pressure, sph::channel::BackgroundPressure, removes that instability.)
    let (re, wi, beta) = (0.1, 1.0, 0.1);
    for (scale, conv) in [
        (Scale::Dumbbell, WeightConvention::Dumbbell),
        (Scale::ZeroShear, WeightConvention::ZeroShear),
    ] {
        let set = StartupSet {
            kind: "couette",
            re,
            wi,
            beta,
            model: Model::hookean(3),
            scale,
            reference: Reference::Couette(OldroydCouette::rouse_chain(re, wi, beta, 3, conv)),
            probes: vec![0.25, 0.5, 0.75],
            probe_tau: 0.5,
            overshoot: None,
            overshoot_window: (0.0, 0.0),
            sph: tier == Tier::Full && scale == Scale::Dumbbell,
            tag: format!("rouse_m3_{}_re{re}_wi{wi}_beta{beta}", scale.key()),
        };
        run_set(&set, &st, &mut out, &mut heads);
    }
    out.headline = heads.join("; ");
    out
}

#[cfg(test)]
mod measure {
    use super::*;

    /// Prints the SPH steady Couette wall-stress errors behind `steady::SPH_WALL_REL`
    /// (`cargo test --release --lib measure_sph_wall -- --ignored --nocapture`).
    #[test]
    #[ignore = "one-time measurement behind steady::SPH_WALL_REL"]
    fn measure_sph_wall() {
        for (n, t_end) in [(10, 0.8), (20, 1.5)] {
            let e = newtonian_error("couette", "sph", n, 0.1, 0.5 * t_end, t_end, &[0.5]);
            println!(
                "SPH couette n={n} t = {}..{t_end}: eps_wall {:.4e}",
                0.5 * t_end,
                e.wall
            );
        }
    }

    /// Prints the SPH Newtonian start-up errors that `committed_sph_bound` commits
    /// (`cargo test --release --lib measure_sph_bounds -- --ignored --nocapture`).
    #[test]
    #[ignore = "one-time measurement behind committed_sph_bound"]
    fn measure_sph_bounds() {
        for (kind, n, t_from, t_end, probes) in [
            ("couette", 12, 0.005, 1.0, vec![0.25, 0.5, 0.75, 0.5]),
            ("couette", 12, 0.025, 1.0, vec![0.25, 0.5, 0.75, 0.5]),
            ("poiseuille", 12, 0.025, 1.0, vec![0.5, 0.25]),
            ("couette", 20, 0.005, 5.0, vec![0.25, 0.5, 0.75, 0.5]),
            ("couette", 20, 0.025, 5.0, vec![0.25, 0.5, 0.75, 0.5]),
            ("poiseuille", 20, 0.025, 3.0, vec![0.5, 0.25]),
            // the full tier of `fene::sph_vs_1d`
            ("couette", 16, 0.005, 2.0, vec![0.25, 0.5, 0.75, 0.5]),
            ("poiseuille", 16, 0.025, 2.0, vec![0.5, 0.25]),
            // the full tier of `paper::fene_chains`
            ("couette", 16, 0.025, 3.0, vec![0.25, 0.5, 0.75, 0.5]),
        ] {
            for solver in ["sph", "channel_1d"] {
                let e = newtonian_error(kind, solver, n, 0.1, t_from, t_end, &probes);
                println!(
                    "{solver} {kind} n={n} t_from={t_from} t_end={t_end}: eps_u {:.4e} eps_kappa_probe {:.4e}",
                    e.u, e.kappa_probe
                );
            }
        }
    }
}
