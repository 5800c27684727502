//! Coupled channel flows run to steady state (t ≥ 10 λ₁): the SPH solution stays free of
//! transverse motion (the tensile instability, see `sph::channel::BackgroundPressure`) and
//! settles on the right steady state.
//!
//! Per parameter set, R seeds of SPH and of the 1-D solver (same N_f, seed, Δt and substeps,
//! so a seed's noise streams coincide step by step) are sampled every `OUTPUT` L/U. Per run:
//! the largest bin-averaged |v| over all outputs; the time averages over
//! `[t_avg, t_end]` (≥ 10 λ₁ of averaging) of the centreline velocity and the wall shear
//! stress. Statistics over seeds (independent replicas: the true SE of a time average, no
//! batch-size assumption), with two-sided Student-t factors at R − 1 degrees of freedom
//! for the 99.994 % level that is ±4 SE for a normal estimate.
//!
//! References: the steady Oldroyd-B (Hookean dumbbell) Poiseuille profile is the Newtonian
//! one with η₀, u_c = 1, and the steady wall shear stress of any Poiseuille flow is
//! ρ₀ g L/2 = 4 η₀U/L by the momentum balance; Couette: u(½) = ½ by symmetry for any model.
//! For FENE models the 1-D solver's steady state (an independent discretisation of the same
//! equations with the same polymer core) is the reference of the SPH values.

use super::common::*;
use crate::coupling::Solver;
use crate::stats::t_quantile;
use crate::verify::{CaseOutcome, Check, Tier};

/// Output interval of the samples (L/U).
const OUTPUT: f64 = 0.25;
/// Bound on the bin-averaged transverse velocity (U) at every output for N_f = 2000 fields:
/// stable runs measured 2026-12-15 (Hookean Poiseuille (1, 1, 0.5), 16 and 24 across,
/// N_f = 2000, to t = 20) stay ≤ 3.9·10⁻⁴ U; the unstable code reached 6·10⁻² U by t = 7.
pub const V_LIMIT: f64 = 1e-3;

/// The |v| bound of a set (issue 27 item 5.2). Hookean dumbbells: `V_LIMIT` itself at every
/// N_f — their largest |v| is a floor that does not fall with N_f (measured, 12 across, 8 seeds,
/// t ≤ 14: 4.2e-4 U at N_f = 100 on 2026-12-24, 4.5e-4 at N_f = 500 on 2026-12-15; full tier
/// 40 across N_f = 200: 2.9e-4). FENE models: `V_LIMIT`·√(2000/N_f), the stress-noise law,
/// measured 2026-12-24 (`measure_v_noise_law`, FENE b = 50 dumbbells, the quick set, 12 across,
/// 8 seeds, every output to t = 14): max |v| 2.90e-3 U at N_f = 100 and 1.07e-3 at N_f = 400
/// (max·√N_f 2.9e-2 → 2.1e-2: it falls at least as N_f^{−1/2}; RMS 7.1e-4 → 4.2e-4), against
/// the bound 4.47e-3 and 2.24e-3. Bounds at the tiers: quick, Hookean 1e-3 and FENE b = 50
/// (N_f = 400) 2.24e-3 U; full, Hookean (N_f = 200) 1e-3, FENE M = 5 chains (N_f = 100)
/// 4.47e-3 (measured 3.7e-3 Poiseuille, 1.5e-3 Couette, 2026-12-21). The tensile instability
/// grows through 1e-2 U, far above either.
pub fn v_limit(model: &Model, fields: usize) -> f64 {
    match model.spring {
        crate::polymer::Spring::Hookean => V_LIMIT,
        crate::polymer::Spring::Fene { .. } => V_LIMIT * (2000.0 / fields as f64).sqrt().max(1.0),
    }
}
/// Allowed discretisation error of the SPH centreline velocity and wall stress (relative):
/// the 1 %. Measured 2026-12-15 at 16 across (N_f = 2000, seed 21, t = 6…20): wall
/// stress 4.003 and −3.996 against 4; centreline 1.0151 against the 1-D run's 1.0149 of the
/// same seed (the shared-noise offset from 1 is statistical).
pub const SPH_REL: f64 = 0.01;
/// Allowed discretisation error of the 1-D solver's centreline velocity (relative):
/// second-order finite differences, u''Δy²/12 ≈ 5·10⁻⁴ at 12 cells; 2·10⁻³ allows the
/// one-step coupling lag (measured 1-D Hookean Poiseuille at 12 cells, N_f = 500, 32 seeds,
/// 2026-12-15: within its SE of 1).
pub const ONE_D_REL: f64 = 2e-3;
/// Two-sided level of the statistical allowance (±4 SE for a normal estimate).
const LEVEL: f64 = 0.999_937;

/// One steady-state parameter set.
struct Set {
    kind: &'static str,
    re: f64,
    wi: f64,
    beta: f64,
    model: Model,
    /// Exact steady centreline velocity (None: compare with the 1-D solver).
    u_c: Option<f64>,
    /// Exact steady wall shear stress (None: compare with the 1-D solver).
    wall: Option<f64>,
    /// Committed magnitudes of the steady centreline velocity (U) and wall stress (η₀U/L)
    /// that scale the `SPH_REL` allowance of the paired SPH − 1-D checks (not the run's own
    /// 1-D values, so a drifting reference cannot widen its allowance). Measured 2026-12-15
    /// (`reports/full_steady_state`): Hookean Poiseuille 1 / 4 (exact); FENE b = 50 dumbbells
    /// Poiseuille 1.173, Couette 0.5 / 0.929; FENE chains M = 5 (Wi = 0.2) Poiseuille 0.2386,
    /// Couette 0.5 / 4.06; Hookean Couette 0.5 / 1 (exact).
    u_scale: f64,
    wall_scale: f64,
}

struct Settings {
    n: usize,
    fields: usize,
    seeds_sph: usize,
    seeds_1d: usize,
    substeps: usize,
    t_avg: f64,
    t_end: f64,
}

/// What one run gives.
#[derive(Clone, Debug, Default)]
struct RunStats {
    v_max: f64,
    u_c: f64,
    wall: f64,
    /// Samples for the figure: t, u_c, |v|max.
    t: Vec<f64>,
    uc_t: Vec<f64>,
    v_t: Vec<f64>,
    secs: f64,
}

fn run_one(spec: &Spec, times: &[f64], t_avg: f64) -> RunStats {
    let mut r = RunStats::default();
    let (mut su, mut sw, mut n) = (0.0, 0.0, 0usize);
    // Centreline: u = ½ in steady Couette (symmetry), the maximum in Poiseuille.
    let probe = 0.5;
    r.secs = run_sampled(spec, times, |run, sc, _| {
        let f = run.frame(sc, spec.n);
        let v = f.v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let u = probe_u(run, &f, probe);
        r.v_max = r.v_max.max(v);
        r.t.push(f.t);
        r.uc_t.push(u);
        r.v_t.push(v);
        if f.t >= t_avg - 1e-9 {
            su += u;
            // Mean of the two walls' magnitudes (they are equal in the exact flow).
            sw += 0.5 * (f.wall.0.abs() + f.wall.1.abs());
            n += 1;
        }
    });
    r.u_c = su / n as f64;
    r.wall = sw / n as f64;
    r
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let m = over(x);
    (m.mean, m.se)
}

/// Student-t allowance factor at `n − 1` degrees of freedom.
fn t_factor(n: usize) -> f64 {
    t_quantile((n - 1) as f64, LEVEL)
}

/// The SPH scene of a set at a tier's settings (seed 1).
fn sph_spec(set: &Set, st: &Settings) -> Spec {
    let mut base = Spec::polymer(
        set.kind, "sph", st.n, set.re, set.wi, set.beta, set.model, st.fields,
    );
    base.substeps = st.substeps;
    base.t_end = st.t_end;
    // The solvent viscous limit (README "SPH time step"; coupled_solvent_viscous_limit). At 12
    // across (Re = 1, quick tier) the CFL limit binds under either rule, so the results are
    // identical to the total rule's (checked 2026-12-15: every value of the case equal). Full
    // tier: at 16 across Δt grows by at most 1.13× (Hookean: viscous 4.88e-4 -> CFL 5.52e-4
    // L/U); at 40 across it doubles (7.8e-5 -> 1.56e-4 L/U; Δt_Q 1.56e-3 -> 3.12e-3 with
    // substeps 20, still below the quick tier's 4.3e-3).
    base.solvent_viscous_limit = true;
    base
}

/// Output times of a tier's settings.
fn output_times(st: &Settings) -> Vec<f64> {
    (1..=(st.t_end / OUTPUT).round() as usize)
        .map(|k| k as f64 * OUTPUT)
        .collect()
}

fn run_set(set: &Set, st: &Settings, out: &mut CaseOutcome, heads: &mut Vec<String>) {
    let base = sph_spec(set, st);
    let times = output_times(st);
    let dt_sph = new_run(&base.scene(), &base).dt();
    let mut spec_1d = base.clone();
    spec_1d.solver = "channel_1d";
    spec_1d.dt = Some(dt_sph);
    let seeds_1d: Vec<u64> = (1..=st.seeds_1d as u64).collect();
    let seeds_s: Vec<u64> = (1..=st.seeds_sph as u64).collect();
    let r1 = replicas(&seeds_1d, |s| {
        run_one(&spec_1d.clone().with_seed(s), &times, st.t_avg)
    });
    let rs = replicas(&seeds_s, |s| {
        run_one(&base.clone().with_seed(s), &times, st.t_avg)
    });
    let lab = format!(
        "{} {} (Re, Wi, beta) = ({}, {}, {}), {} across, N_f = {}",
        set.kind,
        set.model.label(),
        set.re,
        set.wi,
        set.beta,
        st.n,
        st.fields
    );
    let tag = format!("{}_{}", set.kind, set.model.tag());

    // 1. No transverse motion.
    let v_max = rs.iter().map(|r| r.v_max).fold(0.0, f64::max);
    out.checks.push(Check::at_most(
        format!("{lab}: SPH largest bin-averaged |v| over all outputs and seeds (U)"),
        v_max,
        0.0,
        v_limit(&set.model, st.fields),
    ));

    // 2. Centreline velocity and wall stress.
    let uc_s: Vec<f64> = rs.iter().map(|r| r.u_c).collect();
    let uc_1: Vec<f64> = r1.iter().map(|r| r.u_c).collect();
    let w_s: Vec<f64> = rs.iter().map(|r| r.wall).collect();
    let w_1: Vec<f64> = r1.iter().map(|r| r.wall).collect();
    let (mu_s, se_s) = mean_se(&uc_s);
    let (mu_1, se_1) = mean_se(&uc_1);
    let (mw_s, sew_s) = mean_se(&w_s);
    let (mw_1, sew_1) = mean_se(&w_1);
    // Paired SPH − 1-D differences of the same seeds.
    let d_u: Vec<f64> = uc_s.iter().zip(&uc_1).map(|(a, b)| a - b).collect();
    let d_w: Vec<f64> = w_s.iter().zip(&w_1).map(|(a, b)| a - b).collect();
    let (md_u, sed_u) = mean_se(&d_u);
    let (md_w, sed_w) = mean_se(&d_w);
    let (ks, k1) = (t_factor(rs.len()), t_factor(r1.len()));
    let avg = format!("time average t = {}…{} L/U", st.t_avg, st.t_end);
    if let Some(exact) = set.u_c {
        out.checks.push(Check::abs(
            format!(
                "{lab}: 1-D centreline velocity, {avg}, {} seeds (U)",
                r1.len()
            ),
            mu_1,
            exact,
            ONE_D_REL * exact + k1 * se_1,
        ));
        out.checks.push(Check::abs(
            format!(
                "{lab}: SPH centreline velocity, {avg}, {} seeds (U)",
                rs.len()
            ),
            mu_s,
            exact,
            SPH_REL * exact + ks * se_s,
        ));
    }
    out.checks.push(Check::abs(
        format!(
            "{lab}: SPH - 1-D centreline velocity, paired over {} seeds (U)",
            rs.len()
        ),
        md_u,
        0.0,
        SPH_REL * set.u_scale + ks * sed_u,
    ));
    match set.wall {
        Some(exact) => {
            out.checks.push(Check::abs(
                format!("{lab}: SPH wall shear stress, {avg} (eta0 U/L)"),
                mw_s,
                exact,
                SPH_REL * exact + ks * sew_s,
            ));
            out.checks.push(Check::abs(
                format!("{lab}: 1-D wall shear stress, {avg} (eta0 U/L)"),
                mw_1,
                exact,
                ONE_D_REL * exact + k1 * sew_1,
            ));
        }
        None => {
            out.checks.push(Check::abs(
                format!("{lab}: SPH - 1-D wall shear stress, paired (eta0 U/L)"),
                md_w,
                0.0,
                SPH_REL * set.wall_scale + ks * sed_w,
            ));
        }
    }
    let secs: f64 = rs.iter().chain(&r1).map(|r| r.secs).sum();
    heads.push(format!(
        "{} {}, {} across: |v| <= {:.1e} U, u_c SPH {:.4} ± {:.4} / 1-D {:.4} ± {:.4}, wall SPH {:.4} ± {:.4} ({:.0} s of runs)",
        set.kind,
        set.model.label(),
        st.n,
        v_max,
        mu_s,
        se_s,
        mu_1,
        se_1,
        mw_s,
        sew_s,
        secs
    ));
    // A set of the full tier takes tens of minutes: say what it found as it finishes.
    eprintln!("  {}", heads.last().map(String::as_str).unwrap_or(""));

    // Table and figures: per-time means over seeds.
    let nt = rs[0].t.len();
    let t = rs[0].t.clone();
    let mean_at = |runs: &[RunStats], f: fn(&RunStats) -> &Vec<f64>| -> (Vec<f64>, Vec<f64>) {
        let mut m = vec![];
        let mut s = vec![];
        for i in 0..nt {
            let x: Vec<f64> = runs.iter().map(|r| f(r)[i]).collect();
            let (a, b) = mean_se(&x);
            m.push(a);
            s.push(b);
        }
        (m, s)
    };
    let (uc_sph, uc_sph_se) = mean_at(&rs, |r| &r.uc_t);
    let (uc_1d, uc_1d_se) = mean_at(&r1, |r| &r.uc_t);
    let v_worst: Vec<f64> = (0..nt)
        .map(|i| rs.iter().map(|r| r.v_t[i]).fold(0.0, f64::max))
        .collect();
    out.tables.push(table(
        format!("steady_{tag}"),
        vec![
            col("t [L/U]", t.clone()),
            col("u_c SPH [U]", uc_sph.clone()),
            col("u_c SPH SE [U]", uc_sph_se.clone()),
            col("u_c 1-D [U]", uc_1d.clone()),
            col("u_c 1-D SE [U]", uc_1d_se.clone()),
            col("max |v| SPH [U]", v_worst.clone()),
        ],
    ));
    let mut series = vec![
        points("SPH (mean of seeds, ±2 SE)", t.clone(), uc_sph, uc_sph_se),
        points("1-D (mean of seeds, ±2 SE)", t.clone(), uc_1d, uc_1d_se),
    ];
    if let Some(e) = set.u_c {
        series.push(line("exact steady state", vec![0.0, st.t_end], vec![e, e]));
    }
    out.figures.push(figure(
        format!("steady_{tag}_centreline"),
        format!("Start-up to steady state: {lab}"),
        "t [L/U]",
        "u(y = 0.5) [U]",
        false,
        series,
    ));
    let floor: Vec<f64> = v_worst.iter().map(|v| v.max(1e-12)).collect();
    out.figures.push(figure(
        format!("steady_{tag}_transverse_velocity"),
        format!("Largest bin-averaged |v| over the seeds: {lab}"),
        "t [L/U]",
        "max |v| [U]",
        false,
        vec![
            line("SPH", t, floor),
            dashed(
                "limit",
                vec![0.0, st.t_end],
                vec![
                    v_limit(&set.model, st.fields),
                    v_limit(&set.model, st.fields),
                ],
            ),
        ],
    ));
}

/// The quick tier's settings of the Hookean (`fene` false) and FENE b = 50 Poiseuille sets.
fn quick_settings(fene: bool) -> Settings {
    // t_end = 14 ≥ 10 λ₁ (λ₁ = Wi λ_H = 1 L/U), averages over 6…14.
    Settings {
        n: 12,
        fields: 400,
        seeds_sph: 8,
        seeds_1d: if fene { 8 } else { 32 },
        substeps: if fene { 10 } else { 5 },
        t_avg: 6.0,
        t_end: 14.0,
    }
}

/// A Poiseuille set (Re, Wi, β) = (1, Wi, 0.5); `exact`: the Oldroyd-B steady centreline.
fn pois_set(model: Model, wi: f64, exact: bool) -> Set {
    let (u_scale, wall_scale) = scales(&model, "poiseuille");
    Set {
        kind: "poiseuille",
        re: 1.0,
        wi,
        beta: 0.5,
        model,
        u_c: if exact { Some(1.0) } else { None },
        wall: Some(4.0),
        u_scale,
        wall_scale,
    }
}

/// Committed magnitudes (see `Set::u_scale`), by model and flow.
fn scales(model: &Model, kind: &str) -> (f64, f64) {
    match (
        model.beads,
        matches!(model.spring, crate::polymer::Spring::Fene { .. }),
        kind,
    ) {
        (2, false, "poiseuille") => (1.0, 4.0),
        (2, false, _) => (0.5, 1.0),
        (2, true, "poiseuille") => (1.173, 4.0),
        (2, true, _) => (0.5, 0.929),
        (_, _, "poiseuille") => (0.2386, 4.0),
        _ => (0.5, 4.06),
    }
}

/// The case: start-up channel flows to steady state.
pub fn to_steady_state(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let (hookean, fene50) = (Model::hookean(2), Model::fene(50.0, 2));
    let pois = pois_set;
    let couette = |model: Model, wi: f64| Set {
        kind: "couette",
        re: 1.0,
        wi,
        beta: 0.5,
        model,
        u_c: Some(0.5),
        wall: None,
        u_scale: scales(&model, "couette").0,
        wall_scale: scales(&model, "couette").1,
    };
    match tier {
        Tier::Quick => {
            run_set(
                &pois(hookean, 1.0, true),
                &quick_settings(false),
                &mut out,
                &mut heads,
            );
            run_set(
                &pois(fene50, 1.0, false),
                &quick_settings(true),
                &mut out,
                &mut heads,
            );
        }
        Tier::Full => {
            // The case at 40 across (N_f = 200, 460 particles; Δt_Q = 3.1·10⁻³ with
            // substeps 20 is below the quick tier's 4.3·10⁻³). 8 seeds took 7129 s of runs
            // with the code of reports/full_steady_state; measured 2026-12-15 after the
            // kernel and SPH-loop work: 15 s per SPH run to t = 12 on the idle machine.
            let fine = Settings {
                n: 40,
                fields: 200,
                seeds_sph: 8,
                seeds_1d: 32,
                substeps: 20,
                t_avg: 6.0,
                t_end: 20.0,
            };
            run_set(&pois(hookean, 1.0, true), &fine, &mut out, &mut heads);
            // FENE chains M = 5 (λ₁ = 5.24 λ_H) at 16 across in both flows, 8 seeds:
            // Wi = 0.2 gives λ₁ = 1.05 L/U, so t_end = 12 ≥ 10 λ₁ with averages over 6…12.
            // Substeps 10 (was 5; Δt_Q = 5.5e-3 L/U = 0.028 λ_H, shared by the 1-D reference,
            // so the paired checks see no coupling lag; Poiseuille u_c 0.2486 ± 0.0036 against
            // 0.2386 ± 0.0036 at substeps 5, two independent-noise estimates 2 SE apart).
            // The 16-across dumbbell sets (FENE b = 50 Poiseuille and Couette, Hookean
            // Couette) were dropped for the full tier's hour (issue 14): the quick tier runs
            // Hookean and FENE b = 50 Poiseuille at 12 across, and reports/full_steady_state
            // holds all three at 16 across (PASS).
            let chain = Model::fene(50.0, 5);
            let st_c = Settings {
                n: 16,
                fields: 100,
                seeds_sph: 8,
                seeds_1d: 8,
                substeps: 10,
                t_avg: 6.0,
                t_end: 12.0,
            };
            run_set(&pois(chain, 0.2, false), &st_c, &mut out, &mut heads);
            run_set(&couette(chain, 0.2), &st_c, &mut out, &mut heads);
        }
    }
    out.headline = heads.join("; ");
    out
}

/// The one-time measurement behind [`v_limit`]: the largest and the RMS bin-averaged |v| of
/// the quick tier's SPH runs (8 seeds, every output to t = 14) of the FENE b = 50 (`fene`) or
/// the Hookean Poiseuille set at each of `fields`, one line per N_f. Run by the ignored test `v_noise_law` of
/// `verification/coupled_steady.rs`
/// (`cargo test --release --test coupled_steady v_noise_law -- --ignored --nocapture`).
#[doc(hidden)]
pub fn measure_v_noise_law(fene: bool, fields: &[usize]) -> Vec<String> {
    let mut lines = Vec::new();
    let model = if fene {
        Model::fene(50.0, 2)
    } else {
        Model::hookean(2)
    };
    {
        for &nf in fields {
            let st = Settings {
                fields: nf,
                ..quick_settings(fene)
            };
            let base = sph_spec(&pois_set(model, 1.0, !fene), &st);
            let times = output_times(&st);
            let seeds: Vec<u64> = (1..=st.seeds_sph as u64).collect();
            let rs = replicas(&seeds, |s| {
                run_one(&base.clone().with_seed(s), &times, st.t_avg)
            });
            let v_max = rs.iter().map(|r| r.v_max).fold(0.0, f64::max);
            let all: Vec<f64> = rs.iter().flat_map(|r| r.v_t.iter().copied()).collect();
            let rms = (all.iter().map(|v| v * v).sum::<f64>() / all.len() as f64).sqrt();
            let line = format!(
                "{} N_f = {nf}: max |v| {v_max:.4e} U, RMS {rms:.4e} U, max·sqrt(N_f) {:.4e}, RMS·sqrt(N_f) {:.4e}",
                model.label(),
                v_max * (nf as f64).sqrt(),
                rms * (nf as f64).sqrt()
            );
            eprintln!("{line}");
            lines.push(line);
        }
    }
    lines
}
