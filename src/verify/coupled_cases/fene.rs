//! FENE dumbbells and chains in channel flows, where no analytic solution exists:
//! SPH against the 1-D channel solver (same N_f, seeds, Δt and substeps), and the 1-D
//! solver's steady Couette core against the homogeneous-shear driver at the local rate.
//!
//! Combining the statistical errors. Runs with the same seed, N_f and Δt_Q use identical
//! initial fields and identical Wiener tables at every polymer step, so their statistical
//! errors are strongly correlated and neither √(SE₁² + SE₂²) (independent) nor SE₁ + SE₂
//! (worst case) describes the difference. We estimate the error of the difference itself:
//! for τ_p from the per-field paired differences X_k(SPH) − X_k(1-D) (SE = sd_k/√N_f, the
//! fields being independent chains), for u (no per-field form) from the spread over seeds
//! of the per-seed differences (8 seeds, Student-t factor at 7 degrees of freedom for the
//! two-sided level of ±4 normal SE). What remains is the discretisation difference, bounded by
//! 2 × (ε_SPH + ε_div + ε_1D) × max(1, |u|): the two solvers' committed Newtonian start-up
//! error bounds (`startup::committed_sph_bound`, `startup::committed_1d_bound`, measured once;
//! each run re-measures them and fails if they have grown past the committed ceiling), plus
//! the SPH ∇·τ_p operator's error on the stress shape, ≤ `startup::DIV_REL` of the polymer's
//! share of the velocity (the fixed threshold `verification/sph_wall_stress.rs` enforces; zero
//! for the uniform Couette stress). No tolerance is computed from the run under test.
use super::common::*;
use super::startup::{committed_1d_bound, committed_sph_bound, DIV_REL, SAFETY};
use crate::coupling::Solver;
use crate::polymer::Mat3;
use crate::run::homogeneous::HomogeneousState;
use crate::scene::HomogeneousScene;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// The FENE models of the issue: dumbbells b = 10, 50 and chains M = 3, 5 (b = 10 per spring).
pub fn models() -> Vec<Model> {
    vec![
        Model::fene(10.0, 2),
        Model::fene(50.0, 2),
        Model::fene(10.0, 3),
        Model::fene(10.0, 5),
    ]
}

/// One channel flow of the comparison.
struct Flow {
    kind: &'static str,
    re: f64,
    wi: f64,
    beta: f64,
    u_probes: Vec<f64>,
    tau_probe: f64,
}

fn flows() -> Vec<Flow> {
    vec![
        Flow {
            kind: "couette",
            re: 0.1,
            wi: 1.0,
            beta: 0.1,
            u_probes: vec![0.25, 0.5, 0.75],
            tau_probe: 0.5,
        },
        // β = 0.5: at β = 0.1 the SPH Poiseuille run is tensile-unstable (see the report).
        Flow {
            kind: "poiseuille",
            re: 0.1,
            wi: 1.0,
            beta: 0.5,
            u_probes: vec![0.5, 0.25],
            tau_probe: 0.25,
        },
    ]
}

/// The SPH ∇·τ_p operator's error on the stress shape, as a fraction of the velocity: zero
/// for the uniform Couette stress, at most `DIV_REL` of the polymer's share otherwise
/// (η_p = (1 − β)·C_true/C_used against η_s = β).
pub(super) fn div_error(kind: &str, beta: f64, ratio: f64) -> f64 {
    match kind {
        "couette" => 0.0,
        _ => {
            let eta_p = (1.0 - beta) * ratio;
            DIV_REL * eta_p / (beta + eta_p)
        }
    }
}

/// Paired u difference of SPH and 1-D runs on the same noise streams (same seed, N_f, Δt,
/// substeps and control per pair): mean and SE over the seeds of the per-seed differences.
pub(super) fn paired_u(sph: &[f64], one_d: &[f64]) -> MeanSe {
    assert_eq!(sph.len(), one_d.len(), "one 1-D run per SPH run");
    let d: Vec<f64> = sph.iter().zip(one_d).map(|(a, b)| a - b).collect();
    MeanSe::from_samples(&d)
}

/// One seed's per-field values at the probe, (SPH, 1-D), for [`paired_tau_xy`].
pub(super) type FieldPair<'a> = (&'a [[f64; 3]], &'a [[f64; 3]]);

/// Paired τ_p,xy difference (n k T) of SPH and 1-D runs on the same noise streams, from the
/// per-field values at the probe of each (SPH, 1-D) pair of seeds: per-field paired
/// differences within each seed, then the mean over seeds; the SE is the larger of the
/// pooled per-field SE and the SE over the seeds' means (both true SEs: independent fields,
/// independent seeds). `n` of the result is the number of seeds.
pub(super) fn paired_tau_xy(pairs: &[FieldPair]) -> MeanSe {
    let seeds = pairs.len() as f64;
    let per_seed: Vec<MeanSe> = pairs.iter().map(|(a, b)| paired(a, b, 2)).collect();
    let mean = per_seed.iter().map(|m| m.mean).sum::<f64>() / seeds;
    let se_fields = (per_seed.iter().map(|m| m.se * m.se).sum::<f64>()).sqrt() / seeds;
    let se_seeds = if pairs.len() > 1 {
        MeanSe::from_samples(&per_seed.iter().map(|m| m.mean).collect::<Vec<_>>()).se
    } else {
        0.0
    };
    MeanSe {
        mean,
        se: se_fields.max(se_seeds),
        n: pairs.len(),
    }
}

/// Tolerance of a paired u difference (U): the discretisation bound
/// `SAFETY`·(ε_SPH + ε_div + ε_1D)·max(1, |u_ref|) with `u_ref` the 1-D runs' mean (never the
/// judged SPH run's), plus k·SE of the paired difference.
pub(super) fn u_tolerance(
    e_s: &DiscError,
    e_div: f64,
    e_d: &DiscError,
    u_ref: f64,
    k: f64,
    se: f64,
) -> f64 {
    SAFETY * (e_s.u + e_div + e_d.u) * u_ref.abs().max(1.0) + k * se
}

/// Tolerance of a paired τ_p,xy difference (η₀U/L): `SAFETY`·(1 − β)·C_true/C_used·
/// (ε_κ,SPH + ε_κ,1D) plus k·SE of the paired difference.
pub(super) fn tau_tolerance(
    beta: f64,
    ratio: f64,
    e_s: &DiscError,
    e_d: &DiscError,
    k: f64,
    se: f64,
) -> f64 {
    SAFETY * (1.0 - beta) * ratio * (e_s.kappa_probe + e_d.kappa_probe) + k * se
}

/// Per-seed, per-time record of one solver: actual t, u at probes, per-field values at the τ
/// probe, N1 from the frame.
struct Rec {
    t: f64,
    u: Vec<f64>,
    fields: Vec<[f64; 3]>,
}

fn record(spec: &Spec, times: &[f64], flow: &Flow) -> Vec<Rec> {
    let mut out = Vec::new();
    run_sampled(spec, times, |run, sc, _| {
        let f = run.frame(sc, spec.n);
        out.push(Rec {
            t: f.t,
            u: flow.u_probes.iter().map(|&y| probe_u(run, &f, y)).collect(),
            fields: per_field_at(run, spec.n, flow.tau_probe),
        });
    });
    out
}

/// SPH against the 1-D solver for every FENE model in Couette and Poiseuille.
pub fn sph_vs_1d(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (n, nf, seeds, sub, t_end): (usize, usize, u64, usize, f64) = match tier {
        Tier::Quick => (12, 100, 8, 40, 0.5),
        // t ≤ 1.5 (was 2: 530 s of the full tier's hour, issue 14; the start-up and the
        // elastic ringing are over by t ≈ 1, λ₁ = 1)
        Tier::Full => (16, 250, 8, 20, 1.5),
    };
    let times: Vec<f64> = sample_times(0.025, 0.5, 0.25, t_end);
    let marks = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 1.0, 1.5, 2.0];
    // SE multiplier: Student-t at the seeds' degrees of freedom, tail of 4 normal SE.
    let k = crate::stats::t_factor(seeds as f64 - 1.0, 4.0);
    let mut heads = Vec::new();
    for flow in flows() {
        let probes: Vec<f64> = flow
            .u_probes
            .iter()
            .cloned()
            .chain([flow.tau_probe])
            .collect();
        let t_from = flow.beta * marks[0];
        // The Newtonian window t_from·{1 … 20} lies inside t_end, as in the start-up cases
        // whose committed bounds are reused.
        assert!(
            20.0 * t_from <= t_end + 1e-12,
            "Newtonian window inside t_end"
        );
        let e_s = committed_sph_bound(flow.kind, n, flow.re, t_from);
        let e_d = committed_1d_bound(flow.kind, n, flow.re, t_from);
        let e_s_meas = newtonian_error(flow.kind, "sph", n, flow.re, t_from, t_end, &probes);
        let e_d_meas = newtonian_error(flow.kind, "channel_1d", n, flow.re, t_from, t_end, &probes);
        ceiling_checks(&mut out, &format!("{} SPH", flow.kind), &e_s_meas, &e_s);
        ceiling_checks(&mut out, &format!("{} 1-D", flow.kind), &e_d_meas, &e_d);
        let mut worst = (0.0f64, String::new());
        let mut last_div = 0.0;
        for m in models() {
            let mut base = Spec::polymer(flow.kind, "sph", n, flow.re, flow.wi, flow.beta, m, nf);
            base.substeps = sub;
            base.t_end = t_end;
            let dt = new_run(&base.scene(), &base).dt();
            base.dt = Some(dt);
            let g_p = base.g_p();
            let ratio = m.c_true() / base.scale.c_used(&m);
            // SPH ∇·τ_p operator error: zero for the uniform Couette stress, at most DIV_REL
            // of the polymer's share of the velocity otherwise (see the module doc).
            let e_div = div_error(flow.kind, flow.beta, ratio);
            last_div = e_div;
            let seed_list: Vec<u64> = (1..=seeds).collect();
            let recs: Vec<(Vec<Rec>, Vec<Rec>)> = replicas(&seed_list, |s| {
                let ss = base.clone().with_seed(s);
                let mut sd = ss.clone();
                sd.solver = "channel_1d";
                (record(&ss, &times, &flow), record(&sd, &times, &flow))
            });
            let tag = format!("{}_{}", flow.kind, m.tag());
            let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 1 + 5 * (flow.u_probes.len() + 1)];
            for (i, &nominal) in times.iter().enumerate() {
                let t = recs[0].0[i].t;
                assert!(
                    recs.iter()
                        .all(|r| (r.0[i].t - t).abs() < 1e-12 && (r.1[i].t - t).abs() < 1e-12),
                    "SPH and 1-D sample the same times"
                );
                cols[0].push(t);
                let mut c = 1;
                for (q, &yp) in flow.u_probes.iter().enumerate() {
                    let md = paired_u(
                        &recs.iter().map(|r| r.0[i].u[q]).collect::<Vec<_>>(),
                        &recs.iter().map(|r| r.1[i].u[q]).collect::<Vec<_>>(),
                    );
                    let us = recs.iter().map(|r| r.0[i].u[q]).sum::<f64>() / seeds as f64;
                    // The bound scales with the velocity magnitude (linear momentum equation):
                    // the reference's, the 1-D runs' mean over the seeds, never the judged SPH
                    // run's own (issue 27 item 5.1: a runaway SPH velocity widened its bound).
                    let u1 = recs.iter().map(|r| r.1[i].u[q]).sum::<f64>() / seeds as f64;
                    let tol = u_tolerance(&e_s, e_div, &e_d, u1, k, md.se);
                    for v in [us, u1, md.mean, md.se, tol] {
                        cols[c].push(v);
                        c += 1;
                    }
                    if is_mark(nominal, &marks) {
                        out.checks.push(Check::abs(
                            format!("{tag} t={t:.3}: u_SPH - u_1D at y={yp}"),
                            md.mean,
                            0.0,
                            tol,
                        ));
                        if md.mean.abs() / tol > worst.0 {
                            worst = (md.mean.abs() / tol, format!("{tag} u(y={yp}) t={t:.2}"));
                        }
                    }
                }
                // τ_p,xy: per-field paired differences within each seed, then over seeds.
                let pairs: Vec<FieldPair> = recs
                    .iter()
                    .map(|r| (&r.0[i].fields[..], &r.1[i].fields[..]))
                    .collect();
                let pd = paired_tau_xy(&pairs);
                let (d, se) = (g_p * pd.mean, g_p * pd.se);
                let ts = g_p
                    * recs
                        .iter()
                        .map(|r| field_mean(&r.0[i].fields, 2).mean)
                        .sum::<f64>()
                    / seeds as f64;
                let tol = tau_tolerance(flow.beta, ratio, &e_s, &e_d, k, se);
                for v in [ts, ts - d, d, se, tol] {
                    cols[c].push(v);
                    c += 1;
                }
                if is_mark(nominal, &marks) {
                    out.checks.push(Check::abs(
                        format!("{tag} t={t:.3}: tau_p_xy SPH - 1D at y={}", flow.tau_probe),
                        d,
                        0.0,
                        tol,
                    ));
                    if d.abs() / tol > worst.0 {
                        worst = (d.abs() / tol, format!("{tag} tau t={t:.2}"));
                    }
                }
            }
            let mut named = vec![col("t [L/U]", cols[0].clone())];
            let mut c = 1;
            let qn: Vec<String> = flow
                .u_probes
                .iter()
                .map(|y| format!("u(y={y}) [U]"))
                .chain([format!("tau_p_xy(y={}) [eta0 U/L]", flow.tau_probe)])
                .collect();
            for q in &qn {
                for what in ["SPH", "1D", "SPH-1D", "SE(SPH-1D)", "tol"] {
                    named.push(col(format!("{q} {what}"), cols[c].clone()));
                    c += 1;
                }
            }
            out.tables
                .push(table(format!("fene_sph_vs_1d_{tag}"), named));
            // Figure: SPH and 1-D τ_p,xy(t) at the probe, and u at the first probe.
            let tcol = cols[0].clone();
            let nu = flow.u_probes.len();
            out.figures.push(figure(
                format!("fene_sph_vs_1d_{tag}"),
                format!("{} {}: SPH vs 1-D (same N_f = {nf}, seeds, dt); bars: ±2 SE of the paired difference", flow.kind, m.label()),
                "t [L/U]",
                "tau_p,xy [eta0 U/L] / u [U]",
                false,
                vec![
                    points(format!("SPH tau_p,xy(y={})", flow.tau_probe), tcol.clone(), cols[1 + 5 * nu].clone(), cols[4 + 5 * nu].clone()),
                    line(format!("1-D tau_p,xy(y={})", flow.tau_probe), tcol.clone(), cols[2 + 5 * nu].clone()),
                    points(format!("SPH u(y={})", flow.u_probes[0]), tcol.clone(), cols[1].clone(), cols[4].clone()),
                    line(format!("1-D u(y={})", flow.u_probes[0]), tcol.clone(), cols[2].clone()),
                ],
            ));
        }
        heads.push(format!(
            "{}: eps_div SPH (last model) {:.1e}; worst |SPH-1D|/tol {:.2} ({}); measured eps_u SPH {:.1e} 1D {:.1e}, eps_kappa(probe) SPH {:.1e} 1D {:.1e} (committed {:.1e} {:.1e} {:.1e} {:.1e})",
            flow.kind, last_div, worst.0, worst.1, e_s_meas.u, e_d_meas.u, e_s_meas.kappa_probe, e_d_meas.kappa_probe, e_s.u, e_d.u, e_s.kappa_probe, e_d.kappa_probe
        ));
    }
    out.headline = heads.join("; ");
    out
}

/// The homogeneous scene text matching a 1-D Couette run: shear at rate Wi (λ_H units), step
/// Δt_Q/Wi, same model, N_f and seed.
fn homogeneous_scene(
    m: &Model,
    rate: f64,
    dt: f64,
    t_end: f64,
    nf: usize,
    seed: u64,
) -> HomogeneousScene {
    let mut s = format!("[scene]\nkind = \"homogeneous\"\nflow = \"shear\"\nrate = {rate:?}\nt_end = {t_end:?}\ndt = {dt:?}\noutput_interval = {t_end:?}\n\n[polymer]\n");
    match m.spring {
        crate::polymer::Spring::Hookean => s.push_str("spring = \"hookean\"\n"),
        crate::polymer::Spring::Fene { b } => {
            s.push_str(&format!("spring = \"fene\"\nb = {b:?}\n"))
        }
    }
    s.push_str(&format!(
        "beads = {}\nfields = {nf}\nintegrator = \"semi_implicit\"\nseed = {seed}\n",
        m.beads
    ));
    match crate::scene::parse_scene(&s) {
        Ok(crate::scene::Scene::Homogeneous(h)) => h,
        other => panic!("homogeneous scene rejected: {:?}\n{s}", other.err()),
    }
}

/// Per-field values of a homogeneous state (point 0), same layout as [`per_field`].
fn homogeneous_fields(state: &HomogeneousState, sc: &HomogeneousScene) -> Vec<[f64; 3]> {
    let (qx, qy, qz) = state.fields.point(0);
    fields_stress(&sc.polymer.spring, state.fields.springs, qx, qy, qz)
}

/// Committed bound of the local-rate deviation |Wi·κ_xy − Wi| in the core cells at T/2 and T
/// (shared-noise stress fluctuations, a random quantity). Measured once over seeds
/// (2026-12-21, quick tier, N_f = 250, four models, both cells, both times, 11 seeds =
/// 88 values, the vector-ziggurat noise): rms 2.7e-4, largest 8.9e-4 (FENE b = 10 M = 2,
/// seed 1 — the suite's seed). The bound is 4.4 × the rms. (The first bound, 6e-4, was
/// 1.4 × the largest of one seed's eight values and failed on the next noise realisation.)
const RATE_DEV_MAX: f64 = 1.2e-3;
/// Committed ceilings (τ_xy, N1 in nkT) of the paired core-cell difference at T/2, the
/// start-up memory that decays by exp(−(T/2)/λ₁) until T. Measured once (2026-12-15, quick
/// tier, four models, both cells): max |d_τ| = 8.3e-5 (± 2.0e-4), max |d_N1| = 7.3e-4
/// (± 7.4e-4): not resolved from zero; ceilings ≈ 2× the largest.
const HALF_TIME_DIFF_MAX: (f64, f64) = (2e-4, 1.5e-3);

/// The 1-D solver's stress in the core of steady Couette flow against the homogeneous-shear
/// driver at the local rate Wi·γ̇ (γ̇ = 1).
pub fn core_vs_homogeneous(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (re, wi, beta) = (0.1, 1.0, 0.1);
    let (n, nf, sub): (usize, usize, usize) = match tier {
        Tier::Quick => (4, 250, 4),
        Tier::Full => (8, 2000, 4),
    };
    let mut heads = Vec::new();
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); 12];
    let results: Vec<(Model, Vec<[f64; 11]>, f64)> = models()
        .into_iter()
        .map(|m| {
            let lam1 = wi * crate::analytic::rouse::longest_relaxation(m.beads);
            let mut spec = Spec::polymer("couette", "channel_1d", n, re, wi, beta, m, nf);
            spec.substeps = sub;
            let sc = spec.scene();
            let mut run = new_run(&sc, &spec);
            let dt_q = run.dt() * sub as f64;
            // T: 4 longest (Hookean-bound) relaxation times after a start-up of ~2 L/U, a whole
            // number of polymer steps.
            let t_end = ((4.0 * lam1 + 2.0) / dt_q).ceil() * dt_q;
            let hs = homogeneous_scene(&m, wi, dt_q / wi, t_end / wi, nf, spec.seed);
            let integ = hs.polymer.integrator();
            let mut hstate = HomogeneousState::new(&hs);
            let g_p = spec.g_p();
            let mut rec = Vec::new();
            for frac in [0.5, 1.0] {
                let target_steps = (frac * t_end / dt_q).round() as u64;
                while run.polymer().expect("polymer").poly_steps < target_steps {
                    if let Err(e) = run.step() {
                        panic!("1-D run failed: {e}");
                    }
                }
                while hstate.step < target_steps {
                    hstate.advance(&hs, &integ).expect("homogeneous step");
                }
                let hf = homogeneous_fields(&hstate, &hs);
                let pc = run.polymer().expect("polymer");
                let f = run.frame(&sc, n);
                for cell in [n / 2 - 1, n / 2] {
                    let cf = per_field(pc, cell);
                    let dxy = paired(&cf, &hf, 2);
                    let dn1: Vec<f64> = cf
                        .iter()
                        .zip(&hf)
                        .map(|(a, b)| (a[0] - a[1]) - (b[0] - b[1]))
                        .collect();
                    let dn1 = MeanSe::from_samples(&dn1);
                    let c1 = field_mean(&cf, 2);
                    let h1 = field_mean(&hf, 2);
                    let n1c: Vec<f64> = cf.iter().map(|a| a[0] - a[1]).collect();
                    let n1h: Vec<f64> = hf.iter().map(|a| a[0] - a[1]).collect();
                    let n1c = MeanSe::from_samples(&n1c);
                    let n1h = MeanSe::from_samples(&n1h);
                    // κ at the cell (flow units) → local rate.
                    let k: Mat3 = match &run {
                        crate::run::channel::ChannelRun::OneD(c) => c.kappa()[cell],
                        _ => unreachable!(),
                    };
                    rec.push([
                        run.time(),
                        f.y[cell],
                        c1.mean,
                        h1.mean,
                        dxy.mean,
                        dxy.se,
                        (c1.se * c1.se + h1.se * h1.se).sqrt(),
                        n1c.mean - n1h.mean,
                        dn1.se,
                        wi * k[0][1],
                        g_p * c1.mean,
                    ]);
                    let _ = (n1c.se, n1h.se);
                }
            }
            (m, rec, t_end)
        })
        .collect();
    for (m, rec, t_end) in &results {
        let lam1 = wi * crate::analytic::rouse::longest_relaxation(m.beads);
        // rec: [half-time cell a, half-time cell b, end cell a, end cell b]
        // The allowances are committed (issue 10 item 2): the start-up memory uses the
        // committed ceiling of |d(T/2)| (re-measured below and checked against it), the rate
        // term the committed bound RATE_DEV_MAX that the local-Wi check enforces.
        // Rate allowance: the shared-noise stress fluctuations leave the local rate Wi·κ_xy off
        // Wi by |δ| ~ 1e-6; linear response bounds the stress change by |δ|·Σλₖ/λ_H (τ_xy)
        // and |δ|·4 Wi Σ(λₖ/λ_H)² (N1) (Hookean bounds; FENE shear-thins), ×2.
        let lams = crate::analytic::rouse::relaxation_times(m.beads);
        let s1: f64 = lams.iter().sum();
        let s2: f64 = lams.iter().map(|l| l * l).sum();
        for c in 0..2 {
            let half = &rec[c];
            let end = &rec[2 + c];
            let delta = RATE_DEV_MAX;
            let (d_half_t, d_half_n) = HALF_TIME_DIFF_MAX;
            let memory = (-(end[0] - half[0]) / lam1).exp();
            let allowance = d_half_t * memory + 2.0 * delta * s1;
            out.checks.push(Check::abs(
                format!(
                    "{} cell y={:.3} t={:.1}: paired tau_xy difference at T/2 within its committed ceiling [nkT]",
                    m.label(),
                    half[1],
                    half[0]
                ),
                half[4],
                0.0,
                d_half_t + 4.0 * half[5],
            ));
            out.checks.push(Check::abs(
                format!(
                    "{} cell y={:.3} t={:.1}: paired N1 difference at T/2 within its committed ceiling [nkT]",
                    m.label(),
                    half[1],
                    half[0]
                ),
                half[7],
                0.0,
                d_half_n + 4.0 * half[8],
            ));
            heads.push(format!(
                "{} y={:.3}: d(T/2) tau {:+.2e} ± {:.1e}, N1 {:+.2e} ± {:.1e}; |Wi_local - Wi| {:.1e}",
                m.label(),
                half[1],
                half[4],
                half[5],
                half[7],
                half[8],
                (end[9] - wi).abs().max((half[9] - wi).abs())
            ));
            let tol = 4.0 * end[5] + allowance;
            out.checks.push(Check::abs(
                format!(
                    "{} cell y={:.3} t={:.1}: tau_xy/G_p (1-D) - tau_xy (homogeneous) [nkT]",
                    m.label(),
                    end[1],
                    end[0]
                ),
                end[4],
                0.0,
                tol,
            ));
            let allowance_n1 = d_half_n * memory + 2.0 * delta * 4.0 * wi * s2;
            out.checks.push(Check::abs(
                format!(
                    "{} cell y={:.3}: N1/G_p (1-D) - N1 (homogeneous) [nkT]",
                    m.label(),
                    end[1]
                ),
                end[7],
                0.0,
                4.0 * end[8] + allowance_n1,
            ));
            out.checks.push(Check::abs(
                format!(
                    "{} cell y={:.3}: local Wi = Wi kappa_xy (worse of T/2 and T)",
                    m.label(),
                    end[1]
                ),
                if (end[9] - wi).abs() >= (half[9] - wi).abs() {
                    end[9]
                } else {
                    half[9]
                },
                wi,
                RATE_DEV_MAX,
            ));
            heads.push(format!(
                "{} y={:.3}: tau/G_p {:.4} vs homogeneous {:.4} (paired diff {:+.1e} ± {:.1e}; unpaired SE {:.1e})",
                m.label(),
                end[1],
                end[2],
                end[3],
                end[4],
                end[5],
                end[6]
            ));
            for (k, v) in [
                end[0], end[1], end[2], end[3], end[4], end[5], end[6], end[7], end[8], end[9],
                end[10], tol,
            ]
            .into_iter()
            .enumerate()
            {
                rows[k].push(v);
            }
        }
        let _ = t_end;
    }
    out.tables.push(table(
        "core_vs_homogeneous",
        vec![
            col("t [L/U]", rows[0].clone()),
            col("y [L]", rows[1].clone()),
            col("tau_xy/G_p 1-D [nkT]", rows[2].clone()),
            col("tau_xy homogeneous [nkT]", rows[3].clone()),
            col("paired diff [nkT]", rows[4].clone()),
            col("paired SE [nkT]", rows[5].clone()),
            col("unpaired SE [nkT]", rows[6].clone()),
            col("N1 diff [nkT]", rows[7].clone()),
            col("N1 paired SE [nkT]", rows[8].clone()),
            col("local Wi [-]", rows[9].clone()),
            col("tau_xy 1-D [eta0 U/L]", rows[10].clone()),
            col("tolerance [nkT]", rows[11].clone()),
        ],
    ));
    let x: Vec<f64> = (0..rows[2].len()).map(|i| i as f64).collect();
    out.figures.push(figure(
        "core_vs_homogeneous",
        "Steady Couette core (1-D, cells y = 0.375, 0.625) vs homogeneous shear at rate Wi: tau_xy/nkT per model (FENE b=10 M=2, b=50 M=2, b=10 M=3, b=10 M=5)",
        "case index (model, cell)",
        "tau_xy [nkT]",
        false,
        vec![
            points("1-D tau_p,xy/G_p (±2 unpaired SE)", x.clone(), rows[2].clone(), rows[6].clone()),
            line("homogeneous tau_xy", x, rows[3].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}
