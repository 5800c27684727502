//! Speed–accuracy trade-off cases (issue "verification harness"): for a grid of numerical
//! settings, the error against an independent reference, the error's own standard error and
//! the wall time, with the Pareto front (no other setting is both cheaper and more accurate)
//! and the cheapest setting that reaches 1 % and 0.1 % of the reference scale.
//!
//! * `tradeoff_homogeneous_fene`: FENE dumbbells (b = 50) in start-up shear at Wi = 1 against
//!   the Fokker–Planck reference `reference_data/fene_dumbbell_startup_b50_wi1.csv`, over
//!   Δt × N_f × integrator. The scenes are written as TOML, validated by
//!   [`crate::scene::parse_scene`] and advanced with
//!   [`crate::run::homogeneous::HomogeneousState`] (the driver's own state and step), so the
//!   fields can also be split into batches for a jackknife SE of the error.
//! * `tradeoff_couette_hookean`: start-up Couette of Hookean dumbbells at
//!   (Re, Wi, β) = (0.1, 1, 0.1) against the exact Oldroyd-B series
//!   ([`crate::analytic::oldroyd_couette::OldroydCouette`]), over solver × resolution × N_f ×
//!   polymer substeps, through the real channel driver [`crate::run::channel::run`] and its
//!   `history.csv`; the SE comes from independent replicas (different seeds).
//!
//! Wall times are measured with [`std::time::Instant`] and reported, never asserted. The
//! checks only use errors and their SEs: (i) the a-priori most accurate setting's error is
//! within a bound derived from its own statistical error, (ii) the error falls with N_f at
//! fixed other settings by more than 2 SE (pooled over the grid), (iii) for the homogeneous
//! case, the noise floor (RMS of the per-time SEs) falls as N_f^(−1/2).
//!
//! "Cheapest to reach a target" is the lowest measured wall time among the settings whose
//! error + 2 SE is at most the target (the point-estimate answer is added when it differs).

use std::path::Path;
use std::time::{Duration, Instant};

mod couette_fene;

use super::{Case, CaseOutcome, Check, Figure, Series, Style, Table, Tier};
use crate::analytic::oldroyd_couette::OldroydCouette;
use crate::coupling::Solver;
use crate::output::CsvTable;
use crate::polymer::observables;
use crate::run::Silent;
use crate::scene::{self, ChannelSolver, Scene};

/// A channel grid entry: (solver, particles_across, N_f, substeps, variance_reduction).
pub type ChannelSetting = (&'static str, usize, usize, usize, &'static str);

/// Seeds used per (solver, particles_across, N_f, substeps) without a control variate, reused
/// by the same setting with one (paired runs).
type SeedMap<'a> = Vec<((&'a str, usize, usize, usize), Vec<u64>)>;

/// The trade-off cases.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "tradeoff_homogeneous_fene",
            requirement: "For FENE dumbbells (b = 50) in start-up shear at Wi = 1, the report shall give the RMS error of tau_xy(t) over t = 0.1..5 (relative to the steady value) and the wall time for every setting of a grid dt x N_f x integrator (full: dt in {0.1, 0.05, 0.02, 0.01, 0.005}, N_f in {1e3, 4e3, 1.6e4, 6.4e4}, euler/semi_implicit/trapezoidal; quick: dt in {0.1, 0.02, 0.005} x N_f in {1e3, 6.4e4} x {euler, trapezoidal}), with its Pareto front and the cheapest settings reaching 1 % and 0.1 %; the error shall fall with N_f beyond 2 SE, its noise floor as N_f^(-1/2), and the finest trapezoidal setting shall be at its statistical floor.",
            reference: "reference_data/fene_dumbbell_startup_b50_wi1.csv: deterministic spectral Fokker-Planck solution of the FENE dumbbell, accurate to ~1e-7 (reference_data/README.md); steady tau_xy = 0.86747 nkT (row t = inf) sets the error scale.",
            tolerance: "Error SE by delete-one jackknife over 20 equal batches of the N_f fields (independent chains). (i) Finest trapezoidal setting: error <= 3 x its noise floor RMS_t(SE of tau_xy)/tau_ss (a bias-free estimator exceeds this with probability < 0.3 % even if all output times were fully correlated; the trapezoidal O(dt^2) bias at dt = 0.005 is far below it). (ii) Sum over (dt, integrator) of E(N_f min) - E(N_f max) >= 2 x its SE (pooled because one RMS error has few effective samples). (iii) Mean ratio of the noise floors at N_f min and max = sqrt(N_f max / N_f min) within 10 % (SE calibration). Cheapest to reach a target = lowest measured wall time among the settings with error + 2 SE <= target (the point-estimate answer is given too when it differs); timing enters only the report, never a check.",
            run: homogeneous_fene,
        },
        Case {
            name: "tradeoff_couette_hookean",
            requirement: "For start-up Couette flow of Hookean dumbbells at (Re, Wi, beta) = (0.1, 1, 0.1), the report shall give the error (RMS of u at y = 0.25, 0.5, 0.75 over the output times plus RMS of tau_p,xy(0.5)) and the wall time for a grid solver x particles_across x N_f x substeps (full, to t = 5: channel_1d x {10, 20, 40} x {250, 1000, 4000} x {1, 10, 50}, SPH with the solvent viscous limit x {10, 20} x {250, 1000} x {1, 10}, and the equilibrium control on channel_1d at 20 across and one SPH point; settings with a predicted run time above 10 s listed as skipped; quick: channel_1d at 10 and 20 across plus one small SPH point, to t = 1), with its Pareto front and the cheapest settings reaching 1 % and 0.1 %; the error shall fall with N_f beyond 2 SE.",
            reference: "Exact start-up Couette series of the Oldroyd-B fluid (the Hookean-dumbbell limit), analytic::oldroyd_couette::OldroydCouette::single_mode(0.1, 1, 0.1) with 600 Fourier terms (METHOD.md §7.4), itself checked against reference_data/oldroyd_couette_series_tables.md in verification/analytic_series.rs. Scales: U = 1 for u, eta0 U/L = 1 for tau_p (steady tau_p,xy = 1 - beta = 0.9).",
            tolerance: "Error and SE are the mean and standard error over independent replicas (different seeds; 4 quick, 3 full). (i) Best a-priori setting (channel_1d, finest resolution and most fields run, fewest substeps): error <= 3 x (its tau_p noise floor + the RMS tau_p SE of the replicas) + 4 x the resolution difference |E(N/2) - E(N)| (a Richardson-type allowance for the O(h^2) spatial error). (ii) Sum over (solver, resolution, substeps) of E(N_f min) - E(N_f max) >= 2 x its SE. Cheapest to reach a target = lowest measured wall time among the settings with error + 2 SE <= target.",
            run: couette_hookean,
        },
        Case {
            name: "tradeoff_couette_fene",
            requirement: "For start-up Couette flow of FENE dumbbells (b = 50) at (Re, Wi, beta) = (0.1, 1, 0.1) to t = 1, the report shall give the error (RMS of u at y = 0.25, 0.5, 0.75 plus RMS of tau_p,xy(0.5)) and the wall time for a grid solver x particles_across x N_f x substeps x variance_reduction (none / hookean) (full: channel_1d x {10, 20, 40} x {250, 1000, 4000} x {10, 50} and SPH with the solvent viscous limit x {10, 20} x {250, 1000} x {10}, each without and with the control, settings predicted above 10 s per run listed as skipped; quick: channel_1d at 10 across with N_f 250 and 1000 and at 20 across with N_f 250, substeps 10, both reductions), with its Pareto front, the cheapest setting reaching 1 % (error + 2 SE) and its wall time, and per pair the variance and cost factors; the Hookean control shall lower the error beyond 2 SE (pooled) and the error shall fall with N_f without it.",
            reference: "reference_data/fene_couette_b50_re0.1_wi1_beta0.1.csv: a converged run of the project's 1-D solver (40 across, N_f = 10 000 with the Hookean control, substeps 50, mean of 4 seeds, SEs over the seeds; generation in reference_data/README.md). Not independent of the polymer core, which is verified against the Fokker-Planck solution in polymer_fene_startup and polymer_control_variates.",
            tolerance: "Error and SE are the mean and standard error over 3 replicas (seeds, the same with and without the control). (i) Sum over pairs of E(none) - E(hookean) >= 2 x its SE (SE of independent runs: conservative for paired seeds). (ii) Sum over groups of E(N_f min) - E(N_f max) without control >= 2 SE. (iii) Best a-priori setting with the control: error <= 3 x (its tau_p noise floor + the reference's RMS SE of u and tau + SE) + 4 x the resolution difference. Timing enters only the report.",
            run: couette_fene::run,
        },
    ]
}

// ---------------------------------------------------------------------------------------
// Shared: grid points, Pareto front, cheapest settings, tables and figures.
// ---------------------------------------------------------------------------------------

/// One setting of a trade-off grid and what it gave.
#[derive(Debug, Clone)]
pub struct GridPoint {
    /// Readable setting, e.g. `dt=0.02 N_f=16000 trapezoidal`.
    pub label: String,
    /// Series (colour) the point belongs to in the figures (integrator or solver).
    pub group: String,
    /// Numeric setting columns (same order as the case's setting names).
    pub settings: Vec<f64>,
    /// Error (relative to the reference scale); NaN if the setting failed or was skipped.
    pub error: f64,
    /// Standard error of `error`.
    pub error_se: f64,
    /// The error a bias-free run would show from sampling noise alone (RMS of the SEs).
    pub noise: f64,
    /// Extra columns (case specific).
    pub extra: Vec<f64>,
    /// Wall time of one run [s] (mean over replicas), or the predicted time if skipped.
    pub wall: f64,
    /// Whether it ran (false: skipped by the tier's budget, or failed).
    pub ran: bool,
    /// Number of runs behind the numbers (replicas).
    pub runs: usize,
    /// Why it did not run / failed.
    pub note: String,
}

impl GridPoint {
    fn usable(&self) -> bool {
        self.ran && self.error.is_finite() && self.wall.is_finite()
    }
}

/// Pareto front: a usable point is on it if no other usable point has wall ≤ and error ≤
/// with at least one strictly smaller.
pub fn pareto_front(points: &[GridPoint]) -> Vec<bool> {
    points
        .iter()
        .map(|p| {
            p.usable()
                && !points.iter().any(|q| {
                    q.usable()
                        && q.wall <= p.wall
                        && q.error <= p.error
                        && (q.wall < p.wall || q.error < p.error)
                })
        })
        .collect()
}

/// The cheapest usable point whose error is at most `target`.
pub fn cheapest_reaching(points: &[GridPoint], target: f64) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.usable() && p.error <= target)
        .min_by(|a, b| {
            a.1.wall
                .partial_cmp(&b.1.wall)
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|(i, _)| i)
}

fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.3} %", 100.0 * v)
    } else {
        "n/a".into()
    }
}

/// The cheapest usable point whose error is at most `target` with 2 SE to spare.
pub fn cheapest_reaching_2se(points: &[GridPoint], target: f64) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.usable() && p.error + 2.0 * p.error_se.max(0.0) <= target)
        .min_by(|a, b| {
            a.1.wall
                .partial_cmp(&b.1.wall)
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|(i, _)| i)
}

fn describe(p: &GridPoint) -> String {
    format!(
        "{} (error {} ± {} SE, {:.3} s per run)",
        p.label,
        pct(p.error),
        pct(p.error_se),
        p.wall
    )
}

/// Headline: cheapest settings for 1 % and 0.1 % (with 2 SE to spare, and by the point
/// estimate alone when that differs), the front size and the grid size.
fn headline(points: &[GridPoint], front: &[bool], nf_col: usize) -> String {
    let mut parts = Vec::new();
    for target in [0.01, 0.001] {
        let sure = cheapest_reaching_2se(points, target);
        let point = cheapest_reaching(points, target);
        let mut s = match sure {
            Some(i) => format!(
                "cheapest to reach {} (error + 2 SE ≤ target): {}",
                pct(target),
                describe(&points[i])
            ),
            None => format!(
                "cheapest to reach {} (error + 2 SE ≤ target): none in the grid",
                pct(target)
            ),
        };
        match point {
            Some(j) if Some(j) != sure => s.push_str(&format!(
                " [by the point estimate alone: {}]",
                describe(&points[j])
            )),
            None => {
                let best = points.iter().filter(|p| p.usable()).min_by(|a, b| {
                    a.error
                        .partial_cmp(&b.error)
                        .unwrap_or(std::cmp::Ordering::Equal)
                });
                if let Some(b) = best {
                    s.push_str(&format!(" [smallest error in the grid: {}]", describe(b)));
                }
            }
            _ => {}
        }
        parts.push(s);
    }
    let ran = points.iter().filter(|p| p.usable()).count();
    let skipped = points
        .iter()
        .filter(|p| !p.ran && p.note.starts_with("skipped"))
        .count();
    let failed = points.len() - ran - skipped;
    // statistical floor: noise ∝ N_f^(-1/2), extrapolated from the largest-N_f setting run
    // without a control variate (the last setting column is the variance-reduction code)
    if let Some(p) = points
        .iter()
        .filter(|p| p.usable() && p.noise > 0.0 && p.settings.last() == Some(&0.0))
        .max_by(|a, b| {
            (a.settings[nf_col], -a.noise)
                .partial_cmp(&(b.settings[nf_col], -b.noise))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    {
        let nf = p.settings[nf_col];
        let need = |target: f64| nf * (p.noise / target).powi(2);
        parts.push(format!(
            "noise floor alone without a control variate (∝ N_f^-1/2, {} at N_f = {nf}): 1 % needs N_f ≈ {:.2e}, 0.1 % needs N_f ≈ {:.2e}",
            pct(p.noise),
            need(0.01),
            need(0.001)
        ));
    }
    parts.push(format!(
        "Pareto front: {} of {ran} settings run ({} skipped by the tier's budget, {failed} failed, grid of {}), total run time {:.1} s",
        front.iter().filter(|&&f| f).count(),
        skipped,
        points.len(),
        points.iter().filter(|p| p.ran).map(|p| p.wall * p.runs as f64).sum::<f64>()
    ));
    parts.join("; ")
}

fn grid_table(
    name: &str,
    setting_names: &[&str],
    extra_names: &[&str],
    points: &[GridPoint],
    front: &[bool],
) -> Table {
    let mut header: Vec<String> = setting_names.iter().map(|s| s.to_string()).collect();
    header.extend(
        ["error [-]", "error_se [-]", "noise_floor [-]"]
            .iter()
            .map(|s| s.to_string()),
    );
    header.extend(extra_names.iter().map(|s| s.to_string()));
    header.extend(
        ["wall_seconds [s]", "on_pareto_front [0/1]", "ran [0/1]"]
            .iter()
            .map(|s| s.to_string()),
    );
    let rows = points
        .iter()
        .zip(front)
        .map(|(p, &f)| {
            let mut r = p.settings.clone();
            r.extend([p.error, p.error_se, p.noise]);
            r.extend(&p.extra);
            r.extend([
                p.wall,
                if f { 1.0 } else { 0.0 },
                if p.ran { 1.0 } else { 0.0 },
            ]);
            r
        })
        .collect();
    Table {
        name: name.to_string(),
        header,
        rows,
    }
}

/// Error vs wall time (log–log), one marker series per group, the Pareto front as a line and
/// the 1 % / 0.1 % targets dashed.
fn pareto_figure(
    name: &str,
    title: &str,
    y_label: &str,
    points: &[GridPoint],
    front: &[bool],
) -> Figure {
    let mut groups: Vec<String> = Vec::new();
    for p in points.iter().filter(|p| p.usable()) {
        if !groups.contains(&p.group) {
            groups.push(p.group.clone());
        }
    }
    let mut series = Vec::new();
    for g in &groups {
        let sel: Vec<&GridPoint> = points
            .iter()
            .filter(|p| p.usable() && &p.group == g)
            .collect();
        series.push(Series {
            label: g.clone(),
            x: sel.iter().map(|p| p.wall).collect(),
            y: sel.iter().map(|p| p.error).collect(),
            yerr: Some(sel.iter().map(|p| p.error_se).collect()),
            style: Style::Points,
        });
    }
    let mut fr: Vec<&GridPoint> = points
        .iter()
        .zip(front)
        .filter(|(_, &f)| f)
        .map(|(p, _)| p)
        .collect();
    fr.sort_by(|a, b| {
        a.wall
            .partial_cmp(&b.wall)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    series.push(Series {
        label: "Pareto front".into(),
        x: fr.iter().map(|p| p.wall).collect(),
        y: fr.iter().map(|p| p.error).collect(),
        yerr: None,
        style: Style::Line,
    });
    let walls: Vec<f64> = points
        .iter()
        .filter(|p| p.usable())
        .map(|p| p.wall)
        .collect();
    let (w0, w1) = walls
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    if w0.is_finite() && w1 > 0.0 {
        for target in [0.01, 0.001] {
            series.push(Series {
                label: format!("target {}", pct(target)),
                x: vec![w0, w1],
                y: vec![target, target],
                yerr: None,
                style: Style::Dashed,
            });
        }
    }
    Figure {
        name: name.to_string(),
        title: title.to_string(),
        x_label: "wall time of one run [s]".into(),
        y_label: y_label.to_string(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// Variance-reduction axis: for every usable setting with a control variate and its usable
/// partner without (`partner`, same other settings and seed), the noise-floor variance factor
/// (noise without / noise with)², the cost factor (wall with / without), the variance gain at
/// equal wall time (factor / cost) and both errors. Returns the table and a headline part
/// (median and range over the pairs, and the cheapest setting reaching 1 % without any
/// control variate, for comparison with the overall cheapest).
fn variance_reduction_pairs<'a>(
    points: &'a [GridPoint],
    partner: impl Fn(&GridPoint) -> Option<&'a GridPoint>,
) -> (Table, String) {
    let mut rows = Vec::new();
    let (mut fs, mut cs, mut gs) = (Vec::new(), Vec::new(), Vec::new());
    for (i, p) in points.iter().enumerate() {
        let Some(q) = partner(p) else { continue };
        if !(p.usable() && q.usable() && p.noise > 0.0) {
            continue;
        }
        let j = points
            .iter()
            .position(|x| std::ptr::eq(x, q))
            .unwrap_or(usize::MAX);
        let f = (q.noise / p.noise).powi(2);
        let c = p.wall / q.wall;
        fs.push(f);
        cs.push(c);
        gs.push(f / c);
        rows.push(vec![
            i as f64,
            j as f64,
            f,
            c,
            f / c,
            q.error,
            q.error_se,
            p.error,
            p.error_se,
            // error of the setting without at the wall time of the one with (statistical
            // part scaled as wall^-1/2), next to the error with
            q.noise * (q.wall / p.wall).sqrt(),
            p.noise,
        ]);
    }
    let table = Table {
        name: "variance_reduction_pairs".into(),
        header: [
            "row with control (index into tradeoff_grid)",
            "row without (index into tradeoff_grid)",
            "variance_factor (noise without / with)^2 [-]",
            "cost_factor (wall with / without) [-]",
            "variance_gain_at_equal_wall_time [-]",
            "error_without [-]",
            "error_without_se [-]",
            "error_with [-]",
            "error_with_se [-]",
            "noise_without_at_wall_of_with [-]",
            "noise_with [-]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    };
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        if v.is_empty() {
            f64::NAN
        } else {
            v[v.len() / 2]
        }
    };
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let (f0, f1) = range(&fs);
    let (c0, c1) = range(&cs);
    let (g0, g1) = range(&gs);
    let n = fs.len();
    let mut h = format!(
        "control variate vs none over {n} paired settings (same seed, same N_f): variance factor median {:.1} (range {f0:.1}-{f1:.1}), cost factor median {:.2} ({c0:.2}-{c1:.2}), variance gain at equal wall time median {:.1} ({g0:.1}-{g1:.1})",
        med(&mut fs.clone()),
        med(&mut cs.clone()),
        med(&mut gs.clone()),
    );
    let plain: Vec<GridPoint> = points
        .iter()
        .filter(|p| p.settings.last() == Some(&0.0))
        .cloned()
        .collect();
    match cheapest_reaching_2se(&plain, 0.01) {
        Some(i) => h.push_str(&format!(
            "; without any control variate the cheapest to reach 1 % (error + 2 SE) is {}",
            describe(&plain[i])
        )),
        None => h.push_str("; without any control variate no setting reaches 1 % (error + 2 SE)"),
    }
    (table, h)
}

/// Run the channel scene `text` through the real driver loop with its `history.csv` kept in
/// memory (rounded as the file would be: [`crate::run::channel::collect`]) and judge it with
/// `error` (→ velocity error, stress error, noise floor, last sample time): returns the three
/// measures and the run's wall time (s). Fails if the run stops or the history ends before
/// `t_end`.
fn timed_channel_run(
    text: &str,
    t_end: f64,
    error: impl Fn(&CsvTable) -> Result<(f64, f64, f64, f64), String>,
) -> Result<(f64, f64, f64, f64), String> {
    let sc = match scene::parse_scene(text).map_err(|e| e.to_string())? {
        Scene::Channel(c) => c,
        _ => return Err("not a channel scene".into()),
    };
    let start = Instant::now();
    let (res, tables) = crate::run::channel::collect(&sc, &mut Silent);
    res.map_err(|e| e.to_string())?;
    let wall = start.elapsed().as_secs_f64();
    let (eu, et, noise, t_last) = error(&tables.history)?;
    if t_last < t_end - 1e-6 {
        return Err(format!("history ends at t = {t_last} < t_end = {t_end}"));
    }
    Ok((eu, et, noise, wall))
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Sum over matched pairs of E(a) − E(b) and its SE (independent runs).
fn pooled_difference(pairs: &[(&GridPoint, &GridPoint)]) -> (f64, f64, usize) {
    let mut d = 0.0;
    let mut v = 0.0;
    let mut n = 0;
    for (a, b) in pairs {
        if a.usable() && b.usable() && a.error_se.is_finite() && b.error_se.is_finite() {
            d += a.error - b.error;
            v += a.error_se * a.error_se + b.error_se * b.error_se;
            n += 1;
        }
    }
    (d, v.sqrt(), n)
}

/// A check "z = difference / SE ≥ 2" (NaN, hence failing, when nothing could be compared).
fn z_check(quantity: String, d: f64, se: f64, n: usize) -> Check {
    let z = if n > 0 && se > 0.0 { d / se } else { f64::NAN };
    Check::at_least(quantity, z, 2.0, 0.0)
}

// ---------------------------------------------------------------------------------------
// (a) Homogeneous FENE start-up.
// ---------------------------------------------------------------------------------------

const FENE_B: f64 = 50.0;
const FENE_WI: f64 = 1.0;
const HOMOG_T_END: f64 = 5.0;
const HOMOG_OUT: f64 = 0.1;
const JACKKNIFE_BATCHES: usize = 20;

fn scheme_code(s: &str) -> f64 {
    match s {
        "euler" => 0.0,
        "semi_implicit" => 1.0,
        _ => 2.0,
    }
}

/// The homogeneous start-up scene text.
pub fn homogeneous_scene_text(dt: f64, fields: usize, integrator: &str, seed: u64) -> String {
    format!(
        "[scene]\nkind = \"homogeneous\"\nflow = \"shear\"\nrate = {FENE_WI:?}\nt_end = {HOMOG_T_END:?}\ndt = {dt:?}\noutput_interval = {HOMOG_OUT:?}\n\n\
         [polymer]\nspring = \"fene\"\nb = {FENE_B:?}\nbeads = 2\nfields = {fields}\nintegrator = \"{integrator}\"\nseed = {seed}\n"
    )
}

/// τ_xy reference (t → value) and its steady value.
struct FeneReference {
    t: Vec<f64>,
    tau: Vec<f64>,
    steady: f64,
}

impl FeneReference {
    fn load() -> Result<Self, String> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reference_data")
            .join("fene_dumbbell_startup_b50_wi1.csv");
        let c = CsvTable::read(&path).map_err(|e| e.to_string())?;
        let t = c.column("t").map_err(|e| e.to_string())?;
        let tau = c.column("tau_xy").map_err(|e| e.to_string())?;
        let steady = t
            .iter()
            .zip(&tau)
            .find(|(t, _)| t.is_infinite())
            .map(|(_, v)| *v)
            .ok_or_else(|| format!("{}: no steady-state row (t = inf)", path.display()))?;
        Ok(FeneReference { t, tau, steady })
    }
    fn at(&self, t: f64) -> Result<f64, String> {
        self.t
            .iter()
            .position(|&r| (r - t).abs() < 1e-9)
            .map(|i| self.tau[i])
            .ok_or_else(|| format!("no reference row at t = {t}"))
    }
}

/// One homogeneous run: τ_xy(t) with SE, per-batch means, wall time.
struct HomogRun {
    t: Vec<f64>,
    tau: Vec<f64>,
    se: Vec<f64>,
    /// `[output][batch]` batch means of τ_xy.
    batches: Vec<Vec<f64>>,
    wall: f64,
}

fn run_homogeneous(
    dt: f64,
    fields: usize,
    integrator: &str,
    seed: u64,
    vr: &str,
) -> Result<HomogRun, String> {
    let mut text = homogeneous_scene_text(dt, fields, integrator, seed);
    if vr != "none" {
        // the [polymer] table is the last one of the text
        text.push_str(&format!("variance_reduction = \"{vr}\"\n"));
    }
    let sc = match scene::parse_scene(&text).map_err(|e| format!("scene rejected: {e}"))? {
        Scene::Homogeneous(h) => h,
        _ => return Err("not a homogeneous scene".into()),
    };
    let p = &sc.polymer;
    let springs = p.beads - 1;
    let mut wall = Duration::ZERO;
    let mut clock = Instant::now();
    let integ = p.integrator();
    let mut st = crate::run::homogeneous::HomogeneousState::new(&sc);
    let mut out = HomogRun {
        t: vec![],
        tau: vec![],
        se: vec![],
        batches: vec![],
        wall: 0.0,
    };
    let per_batch = fields / JACKKNIFE_BATCHES * springs;
    while st.step < sc.steps {
        st.advance(&sc, &integ).map_err(|e| e.to_string())?;
        if st.step.is_multiple_of(sc.output_every) || st.step == sc.steps {
            let (qx, qy, qz) = st.fields.point(0);
            let (s, b) = match &st.control {
                None => {
                    let s = observables::stress(&p.spring, springs, qx, qy, qz);
                    wall += clock.elapsed();
                    // batch means for the jackknife (not part of the timed cost)
                    let b: Vec<f64> = (0..JACKKNIFE_BATCHES)
                        .map(|k| {
                            let r = k * per_batch..(k + 1) * per_batch;
                            observables::stress(
                                &p.spring,
                                springs,
                                &qx[r.clone()],
                                &qy[r.clone()],
                                &qz[r],
                            )
                            .tau[3]
                        })
                        .collect();
                    (s, b)
                }
                Some(cv) => {
                    // corrected estimate (c = 1) as the driver writes it
                    let s = cv.corrected_stress(&p.spring, &st.fields, 0);
                    wall += clock.elapsed();
                    // batch means of the per-field corrected samples (untimed)
                    let x = cv.corrected_field_samples(&p.spring, &st.fields, 0, 3, 1.0);
                    let pb = fields / JACKKNIFE_BATCHES;
                    let b: Vec<f64> = (0..JACKKNIFE_BATCHES)
                        .map(|k| x[k * pb..(k + 1) * pb].iter().sum::<f64>() / pb as f64)
                        .collect();
                    (s, b)
                }
            };
            out.t.push(st.step as f64 * sc.dt);
            out.tau.push(s.tau[3]);
            out.se.push(s.tau_se[3]);
            out.batches.push(b);
            clock = Instant::now();
        }
    }
    wall += clock.elapsed();
    out.wall = wall.as_secs_f64();
    Ok(out)
}

/// RMS relative error, its jackknife SE and the noise floor of one run.
fn homogeneous_error(run: &HomogRun, reference: &FeneReference) -> Result<(f64, f64, f64), String> {
    let scale = reference.steady.abs();
    let refs: Vec<f64> = run
        .t
        .iter()
        .map(|&t| reference.at(t))
        .collect::<Result<_, _>>()?;
    let err_of = |means: &dyn Fn(usize) -> f64| -> f64 {
        let e: Vec<f64> = (0..run.t.len())
            .map(|i| (means(i) - refs[i]) / scale)
            .collect();
        rms(&e)
    };
    let e = err_of(&|i| run.tau[i]);
    let k = JACKKNIFE_BATCHES as f64;
    let loo: Vec<f64> = (0..JACKKNIFE_BATCHES)
        .map(|j| {
            err_of(&|i| {
                let b = &run.batches[i];
                (b.iter().sum::<f64>() - b[j]) / (k - 1.0)
            })
        })
        .collect();
    let mean = loo.iter().sum::<f64>() / k;
    let se = ((k - 1.0) / k * loo.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>()).sqrt();
    let noise = rms(&run.se) / scale;
    Ok((e, se, noise))
}

fn homogeneous_fene(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let reference = match FeneReference::load() {
        Ok(r) => r,
        Err(e) => {
            out.checks.push(Check::abs(
                format!("reference data readable: {e}"),
                0.0,
                1.0,
                0.0,
            ));
            out.headline = format!("reference not available: {e}");
            return out;
        }
    };
    let (dts, nfs, integrators): (Vec<f64>, Vec<usize>, Vec<&str>) = match tier {
        Tier::Quick => (
            vec![0.1, 0.02, 0.005],
            vec![1_000, 64_000],
            vec!["euler", "trapezoidal"],
        ),
        Tier::Full => (
            vec![0.1, 0.05, 0.02, 0.01, 0.005],
            vec![1_000, 4_000, 16_000, 64_000],
            vec!["euler", "semi_implicit", "trapezoidal"],
        ),
    };
    // The variance-reduction axis: the Hookean control variate (issue 13) at the smaller N_f
    // (with it, N_f = 1000 already has the noise of ~20 000 plain fields).
    let nfs_cv: Vec<usize> = match tier {
        Tier::Quick => vec![1_000, 4_000],
        Tier::Full => vec![1_000, 4_000, 16_000],
    };
    let mut points = Vec::new();
    let mut seed = 7_000u64;
    let mut seeds: Vec<((usize, u64, usize), u64)> = Vec::new();
    let mut runs: Vec<(&str, f64, usize, &str, u64)> = Vec::new();
    for integ in &integrators {
        for &dt in &dts {
            for &nf in &nfs {
                seed += 1;
                runs.push((integ, dt, nf, "none", seed));
                seeds.push(((scheme_code(integ) as usize, dt.to_bits(), nf), seed));
            }
        }
    }
    // the control-variate runs use the seed of the same setting without (paired: the same
    // main fields), or fresh seeds where there is none
    let mut fresh = 7_500u64;
    for integ in &integrators {
        for &dt in &dts {
            for &nf in &nfs_cv {
                let key = (scheme_code(integ) as usize, dt.to_bits(), nf);
                let sd = seeds.iter().find(|(k, _)| *k == key).map(|x| x.1);
                let sd = sd.unwrap_or_else(|| {
                    fresh += 1;
                    fresh
                });
                runs.push((integ, dt, nf, "hookean", sd));
            }
        }
    }
    {
        for &(integ, dt, nf, vr, seed) in &runs {
            {
                let cv = vr != "none";
                let label = if cv {
                    format!("dt={dt} N_f={nf} {integ} + Hookean control")
                } else {
                    format!("dt={dt} N_f={nf} {integ}")
                };
                let settings = vec![
                    dt,
                    nf as f64,
                    scheme_code(integ),
                    if cv { 2.0 } else { 0.0 },
                ];
                let mut gp = GridPoint {
                    label,
                    group: if cv {
                        format!("{integ} + Hookean control")
                    } else {
                        integ.to_string()
                    },
                    settings,
                    error: f64::NAN,
                    error_se: f64::NAN,
                    noise: f64::NAN,
                    extra: vec![],
                    wall: f64::NAN,
                    ran: false,
                    runs: 0,
                    note: String::new(),
                };
                match run_homogeneous(dt, nf, integ, seed, vr)
                    .and_then(|r| homogeneous_error(&r, &reference).map(|e| (r.wall, e)))
                {
                    Ok((wall, (e, se, noise))) => {
                        gp.error = e;
                        gp.error_se = se;
                        gp.noise = noise;
                        gp.wall = wall;
                        gp.ran = true;
                        gp.runs = 1;
                    }
                    Err(e) => gp.note = format!("failed: {e}"),
                }
                points.push(gp);
            }
        }
    }
    let front = pareto_front(&points);
    // (without a control variate: the group is the integrator's name)
    let find = |integ: &str, dt: f64, nf: usize| {
        points
            .iter()
            .find(|p| p.group == integ && p.settings[0] == dt && p.settings[1] == nf as f64)
    };

    let dt_min = dts[dts.len() - 1];
    let (nf_min, nf_max) = (nfs[0], nfs[nfs.len() - 1]);

    // (i) finest trapezoidal setting at its statistical floor
    if let Some(p) = find("trapezoidal", dt_min, nf_max) {
        out.checks.push(Check::at_most(
            format!("finest trapezoidal ({}): error <= 3 x noise floor", p.label),
            p.error,
            0.0,
            3.0 * p.noise,
        ));
    }
    // (ii) pooled decrease with N_f
    let mut pairs = Vec::new();
    for integ in &integrators {
        for &dt in &dts {
            if let (Some(a), Some(b)) = (find(integ, dt, nf_min), find(integ, dt, nf_max)) {
                pairs.push((a, b));
            }
        }
    }
    let (d, se, n) = pooled_difference(&pairs);
    out.checks.push(z_check(
        format!("sum over {n} (dt, integrator) pairs of E(N_f={nf_min}) - E(N_f={nf_max}) = {d:.4}, in units of its SE {se:.4}"),
        d,
        se,
        n,
    ));
    // (iii) the noise floor falls as N_f^(-1/2) (the fields are independent chains)
    let ratios: Vec<f64> = pairs
        .iter()
        .filter(|(a, b)| a.usable() && b.usable() && b.noise > 0.0)
        .map(|(a, b)| a.noise / b.noise)
        .collect();
    if !ratios.is_empty() {
        let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let expected = (nf_max as f64 / nf_min as f64).sqrt();
        out.checks.push(Check::abs(
            format!("noise floor ratio N_f={nf_min} / N_f={nf_max}, mean over {} pairs (sqrt of the N_f ratio)", ratios.len()),
            mean_ratio,
            expected,
            0.1 * expected,
        ));
    }

    out.tables.push(grid_table(
        "tradeoff_grid",
        &[
            "dt [lambda_H]",
            "N_f [-]",
            "integrator [0=euler 1=semi_implicit 2=trapezoidal]",
            "variance_reduction [0=none 2=hookean]",
        ],
        &[],
        &points,
        &front,
    ));
    let (vt, vh) = variance_reduction_pairs(&points, |p| {
        if p.settings[3] != 2.0 {
            return None;
        }
        let integ = match p.settings[2] as usize {
            0 => "euler",
            1 => "semi_implicit",
            _ => "trapezoidal",
        };
        find(integ, p.settings[0], p.settings[1] as usize)
    });
    out.tables.push(vt);
    out.figures.push(pareto_figure(
        "error_vs_cost",
        &format!(
            "FENE b=50 start-up shear Wi=1: RMS error of tau_xy vs wall time ({} settings)",
            points.len()
        ),
        "RMS error of tau_xy / tau_xy,steady [-]",
        &points,
        &front,
    ));
    // error vs N_f at the finest dt, with the noise floor
    let mut s_nf = Vec::new();
    let ni = integrators.len() as f64;
    for (ii, integ) in integrators.iter().enumerate() {
        let sel: Vec<&GridPoint> = nfs
            .iter()
            .filter_map(|&nf| find(integ, dt_min, nf))
            .filter(|p| p.usable())
            .collect();
        let shift = 1.04f64.powf(ii as f64 - 0.5 * (ni - 1.0));
        s_nf.push(Series {
            label: format!("{integ}, dt={dt_min}"),
            x: sel.iter().map(|p| p.settings[1] * shift).collect(),
            y: sel.iter().map(|p| p.error).collect(),
            yerr: Some(sel.iter().map(|p| p.error_se).collect()),
            style: Style::Points,
        });
    }
    if let Some(integ) = integrators.last() {
        let sel: Vec<&GridPoint> = nfs
            .iter()
            .filter_map(|&nf| find(integ, dt_min, nf))
            .filter(|p| p.usable())
            .collect();
        s_nf.push(Series {
            label: format!("noise floor RMS(SE)/tau_ss ({integ})"),
            x: sel.iter().map(|p| p.settings[1]).collect(),
            y: sel.iter().map(|p| p.noise).collect(),
            yerr: None,
            style: Style::Dashed,
        });
    }
    out.figures.push(Figure {
        name: "error_vs_fields".into(),
        title: format!(
            "FENE b=50, Wi=1: error vs number of fields at dt = {dt_min} (series offset sideways)"
        ),
        x_label: "N_f [-]".into(),
        y_label: "RMS error of tau_xy / tau_xy,steady [-]".into(),
        log_x: true,
        log_y: true,
        series: s_nf,
    });
    // error vs dt at the largest N_f
    let mut s_dt = Vec::new();
    for (ii, integ) in integrators.iter().enumerate() {
        let sel: Vec<&GridPoint> = dts
            .iter()
            .filter_map(|&dt| find(integ, dt, nf_max))
            .filter(|p| p.usable())
            .collect();
        let shift = 1.04f64.powf(ii as f64 - 0.5 * (ni - 1.0));
        s_dt.push(Series {
            label: format!("{integ}, N_f={nf_max}"),
            x: sel.iter().map(|p| p.settings[0] * shift).collect(),
            y: sel.iter().map(|p| p.error).collect(),
            yerr: Some(sel.iter().map(|p| p.error_se).collect()),
            style: Style::Points,
        });
    }
    out.figures.push(Figure {
        name: "error_vs_dt".into(),
        title: format!(
            "FENE b=50, Wi=1: error vs time step at N_f = {nf_max} (series offset sideways)"
        ),
        x_label: "dt [lambda_H]".into(),
        y_label: "RMS error of tau_xy / tau_xy,steady [-]".into(),
        log_x: true,
        log_y: true,
        series: s_dt,
    });
    out.headline = format!("{}; {vh}", headline(&points, &front, 1));
    out
}

// ---------------------------------------------------------------------------------------
// (b) Hookean start-up Couette.
// ---------------------------------------------------------------------------------------

const COUETTE_RE: f64 = 0.1;
const COUETTE_WI: f64 = 1.0;
const COUETTE_BETA: f64 = 0.1;
const COUETTE_OUT: f64 = 0.05;
const PROBES: [f64; 3] = [0.25, 0.5, 0.75];

/// Full tier of both Couette trade-offs: settings predicted above this many seconds per run
/// are skipped (and listed as skipped), so the two cases fit the tier's hour.
pub(crate) const COUETTE_FULL_BUDGET: f64 = 10.0;

/// The `[sph]` line that selects the solvent viscous limit for SPH runs (README "SPH time
/// step", verified against the total rule in `coupled_solvent_viscous_limit`): what the scenes
/// use, 10x fewer flow steps here. Empty for the 1-D solver, which has its own time step.
pub fn viscous_limit_line(solver: &str) -> &'static str {
    if solver == "sph" {
        "viscous_limit = \"solvent\"\n"
    } else {
        ""
    }
}

/// The Couette scene text (like scenes/couette_hookean.toml; SPH with the solvent viscous
/// limit).
pub fn couette_scene_text(
    solver: &str,
    t_end: f64,
    across: usize,
    fields: usize,
    substeps: usize,
    seed: u64,
) -> String {
    let vl = viscous_limit_line(solver);
    format!(
        "[scene]\nkind = \"couette\"\nsolver = \"{solver}\"\nt_end = {t_end:?}\noutput_interval = {COUETTE_OUT:?}\n\n\
         [flow]\nre = {COUETTE_RE:?}\nwi = {COUETTE_WI:?}\nbeta = {COUETTE_BETA:?}\n\n\
         [sph]\nparticles_across = {across}\nkernel = \"quintic\"\n{vl}\n\
         [polymer]\nspring = \"hookean\"\nbeads = 2\nfields = {fields}\nintegrator = \"semi_implicit\"\nseed = {seed}\n\
         stress_scale = \"dumbbell\"\nsubsteps = {substeps}\n"
    )
}

/// [`couette_scene_text`] with `polymer.variance_reduction = vr` (nothing added for "none").
pub fn couette_scene_text_vr(
    solver: &str,
    t_end: f64,
    across: usize,
    fields: usize,
    substeps: usize,
    seed: u64,
    vr: &str,
) -> String {
    let mut t = couette_scene_text(solver, t_end, across, fields, substeps, seed);
    if vr != "none" {
        // the [polymer] table is the last one of the text
        t.push_str(&format!("variance_reduction = \"{vr}\"\n"));
    }
    t
}

fn couette_label(solver: &str, across: usize, nf: usize, ss: usize, vr: &str) -> String {
    if vr == "none" {
        format!("{solver} N={across} N_f={nf} substeps={ss}")
    } else {
        format!("{solver} N={across} N_f={nf} substeps={ss} + {vr} control")
    }
}

fn vr_code(vr: &str) -> f64 {
    match vr {
        "none" => 0.0,
        "equilibrium" => 1.0,
        _ => 2.0,
    }
}

/// Predicted wall time [s] of one run, from the flow step count and polymer work the scene
/// implies (constants measured once on this 2-core machine kind; used only to decide which
/// settings a tier runs, never asserted). Polymer 10 ns per point-field step, re-measured
/// 2026-12-15 after the lane kernels (Hookean dumbbells, 20 across, N_f = 1000, t = 5,
/// substeps 1, machine shared with one build: 1-D 28.9 s wall against 24 s predicted; SPH
/// with the solvent limit 29.4 s against 37 s; the old 25 ns predicted 54 s and 85 s).
fn couette_predicted_seconds(sc: &scene::ChannelScene) -> Result<f64, String> {
    let run = crate::run::channel::ChannelRun::new(sc).map_err(|e| e.to_string())?;
    let steps = (sc.t_end / run.dt()).ceil();
    let points = run.polymer().map(|p| p.points()).unwrap_or(0) as f64;
    let p = sc.polymer.as_ref().ok_or("no polymer")?;
    let updates = steps / p.substeps as f64;
    let flow_per_step = match sc.solver {
        ChannelSolver::Sph => 1.1e-6 * points + 20e-6,
        ChannelSolver::Channel1d => 0.1e-6 * points + 1e-6,
    };
    Ok(steps * flow_per_step + updates * (40e-6 + 10e-9 * points * p.fields as f64))
}

fn couette_error(hist: &CsvTable, model: &OldroydCouette) -> Result<(f64, f64, f64, f64), String> {
    let t = hist.column("t").map_err(|e| e.to_string())?;
    let us: Vec<Vec<f64>> = PROBES
        .iter()
        .map(|y| hist.column(&format!("u_y{y}")).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let tau = hist.column("tau_p_xy_y0.5").map_err(|e| e.to_string())?;
    let tau_se = hist.column("tau_p_xy_se_y0.5").map_err(|e| e.to_string())?;
    let mut eu = Vec::new();
    let mut et = Vec::new();
    let mut se = Vec::new();
    for (i, &ti) in t.iter().enumerate() {
        if ti <= 1e-12 {
            continue;
        }
        let snap = model.snapshot(ti);
        for (k, &y) in PROBES.iter().enumerate() {
            eu.push(us[k][i] - snap.velocity(y));
        }
        et.push(tau[i] - snap.tau_p_xy(0.5));
        se.push(tau_se[i]);
    }
    if et.is_empty() {
        return Err("no output rows after t = 0".into());
    }
    Ok((rms(&eu), rms(&et), rms(&se), *t.last().unwrap_or(&0.0)))
}

/// What a tier of the Couette trade-off runs.
pub struct CouettePlan {
    /// End time (L/U).
    pub t_end: f64,
    /// Independent replicas (seeds) per setting.
    pub replicas: usize,
    /// Settings whose predicted time per run exceeds this [s] are skipped (listed as such).
    pub budget: f64,
    /// (solver, particles_across, N_f, substeps, variance_reduction).
    pub grid: Vec<ChannelSetting>,
}

/// The Couette grid of a tier.
pub fn couette_plan(tier: Tier) -> CouettePlan {
    let mut grid = Vec::new();
    match tier {
        Tier::Quick => {
            for across in [10, 20] {
                for nf in [250, 1000, 4000] {
                    for ss in [1, 10, 50] {
                        grid.push(("channel_1d", across, nf, ss, "none"));
                    }
                }
            }
            grid.push(("sph", 10, 250, 10, "none"));
            // variance-reduction axis: the equilibrium control (the one that applies to
            // Hookean dumbbells; the Hookean control would replace the fields by the exact
            // Oldroyd-B moments)
            for nf in [250, 1000, 4000] {
                grid.push(("channel_1d", 20, nf, 10, "equilibrium"));
            }
            CouettePlan {
                t_end: 1.0,
                replicas: 4,
                budget: 1.6,
                grid,
            }
        }
        Tier::Full => {
            // The 1-D solver over the whole resolution x N_f x substeps grid; SPH (solvent
            // viscous limit) at 10 and 20 across, N_f up to 1000, substeps 1 and 10: the
            // 40-across and N_f = 4000 SPH points cost 1-5 min per run to t = 5, more than
            // the tier's hour (issue 14) holds. The equilibrium control on the 1-D solver
            // at 20 across (the quick tier's axis) and on one SPH point. The per-run budget
            // then skips what the prediction puts above it.
            for across in [10, 20, 40] {
                for nf in [250, 1000, 4000] {
                    for ss in [1, 10, 50] {
                        grid.push(("channel_1d", across, nf, ss, "none"));
                    }
                }
            }
            for across in [10, 20] {
                for nf in [250, 1000] {
                    for ss in [1, 10] {
                        grid.push(("sph", across, nf, ss, "none"));
                    }
                }
            }
            for nf in [250, 1000, 4000] {
                grid.push(("channel_1d", 20, nf, 10, "equilibrium"));
            }
            grid.push(("sph", 20, 1000, 10, "equilibrium"));
            CouettePlan {
                t_end: 5.0,
                replicas: 3,
                budget: COUETTE_FULL_BUDGET,
                grid,
            }
        }
    }
}

/// Predicted seconds per run of every setting of a tier's Couette grid (skipped or not).
pub fn couette_predictions(tier: Tier) -> Vec<(String, f64)> {
    let plan = couette_plan(tier);
    plan.grid
        .iter()
        .map(|&(solver, across, nf, ss, vr)| {
            let label = couette_label(solver, across, nf, ss, vr);
            let p = match scene::parse_scene(&couette_scene_text_vr(
                solver, plan.t_end, across, nf, ss, 1, vr,
            )) {
                Ok(Scene::Channel(c)) => couette_predicted_seconds(&c).unwrap_or(f64::NAN),
                _ => f64::NAN,
            };
            (label, p)
        })
        .collect()
}

fn couette_hookean(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let model = OldroydCouette::single_mode(COUETTE_RE, COUETTE_WI, COUETTE_BETA);
    let CouettePlan {
        t_end,
        replicas,
        budget,
        grid,
    } = couette_plan(tier);
    let mut points = Vec::new();
    let mut seed = 9_000u64;
    // seeds of the runs without a control variate, so that the same setting with one reuses
    // them (paired: the same main fields)
    let mut used: SeedMap = Vec::new();
    let mut fresh = 9_500u64;
    for &(solver, across, nf, ss, vr) in &grid {
        let label = couette_label(solver, across, nf, ss, vr);
        let solver_code = if solver == "sph" { 0.0 } else { 1.0 };
        let mut gp = GridPoint {
            label,
            group: if vr == "none" {
                solver.to_string()
            } else {
                format!("{solver} + {vr} control")
            },
            settings: vec![
                solver_code,
                across as f64,
                nf as f64,
                ss as f64,
                vr_code(vr),
            ],
            error: f64::NAN,
            error_se: f64::NAN,
            noise: f64::NAN,
            extra: vec![0.0, f64::NAN, f64::NAN, f64::NAN],
            wall: f64::NAN,
            ran: false,
            runs: 0,
            note: String::new(),
        };
        let text0 = couette_scene_text_vr(solver, t_end, across, nf, ss, 1, vr);
        let sc0 = match scene::parse_scene(&text0) {
            Ok(Scene::Channel(c)) => c,
            Ok(_) => {
                gp.note = "failed: not a channel scene".into();
                points.push(gp);
                continue;
            }
            Err(e) => {
                gp.note = format!("failed: scene rejected: {e}");
                points.push(gp);
                continue;
            }
        };
        let predicted = match couette_predicted_seconds(&sc0) {
            Ok(p) => p,
            Err(e) => {
                gp.note = format!("failed: {e}");
                points.push(gp);
                continue;
            }
        };
        if predicted > budget {
            gp.wall = predicted;
            gp.note =
                format!("skipped: predicted {predicted:.1} s per run > tier budget {budget} s");
            points.push(gp);
            continue;
        }
        let mut errs = Vec::new();
        let mut eus = Vec::new();
        let mut ets = Vec::new();
        let mut noises = Vec::new();
        let mut walls = Vec::new();
        let mut failure = None;
        let partner_seeds = used
            .iter()
            .find(|(k, _)| *k == (solver, across, nf, ss))
            .map(|x| x.1.clone());
        let mut my_seeds = Vec::new();
        for r in 0..replicas {
            let seed = if vr == "none" {
                seed += 1;
                seed
            } else if let Some(s) = partner_seeds.as_ref().and_then(|v| v.get(r)) {
                *s
            } else {
                fresh += 1;
                fresh
            };
            my_seeds.push(seed);
            let text = couette_scene_text_vr(solver, t_end, across, nf, ss, seed, vr);
            let res = timed_channel_run(&text, t_end, |h| couette_error(h, &model));
            match res {
                Ok((eu, et, noise, wall)) => {
                    errs.push(eu + et);
                    eus.push(eu);
                    ets.push(et);
                    noises.push(noise);
                    walls.push(wall);
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        if vr == "none" {
            used.push(((solver, across, nf, ss), my_seeds));
        }
        if let Some(e) = failure {
            gp.note = format!("failed: {e}");
            points.push(gp);
            continue;
        }
        let r = errs.len() as f64;
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let m = mean(&errs);
        let sd = (errs.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (r - 1.0).max(1.0)).sqrt();
        gp.error = m;
        gp.error_se = sd / r.sqrt();
        gp.noise = mean(&noises);
        gp.extra = vec![r, mean(&eus), mean(&ets), predicted];
        gp.wall = mean(&walls);
        gp.ran = true;
        gp.runs = errs.len();
        points.push(gp);
    }
    let front = pareto_front(&points);
    // (without a control variate)
    let find = |solver: f64, across: usize, nf: usize, ss: usize| {
        points
            .iter()
            .find(|p| p.settings == [solver, across as f64, nf as f64, ss as f64, 0.0])
    };

    // (i) the a-priori best channel_1d setting that ran
    let best = points
        .iter()
        .filter(|p| p.usable() && p.settings[0] == 1.0 && p.settings[4] == 0.0)
        .max_by(|a, b| {
            (a.settings[1], a.settings[2], -a.settings[3])
                .partial_cmp(&(b.settings[1], b.settings[2], -b.settings[3]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
    if let Some(b) = best {
        let (across, nf, ss) = (
            b.settings[1] as usize,
            b.settings[2] as usize,
            b.settings[3] as usize,
        );
        let coarse = find(1.0, across / 2, nf, ss).filter(|p| p.usable());
        let res_allow = coarse
            .map(|c| 4.0 * (c.error - b.error).abs())
            .unwrap_or(f64::NAN);
        let tau_se = b.error_se;
        out.checks.push(Check::at_most(
            format!(
                "best a-priori setting ({}): error <= 3 x (noise floor {:.4} + SE {:.4}) + 4 x |E(N={}) - E(N={across})| = {:.4}",
                b.label,
                b.noise,
                tau_se,
                across / 2,
                res_allow
            ),
            b.error,
            0.0,
            3.0 * (b.noise + tau_se) + res_allow,
        ));
    }
    // (ii) pooled decrease with N_f
    let nf_levels: Vec<usize> = {
        let mut v: Vec<usize> = grid.iter().map(|g| g.2).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (nf_min, nf_max) = (nf_levels[0], nf_levels[nf_levels.len() - 1]);
    let mut pairs = Vec::new();
    for p in points
        .iter()
        .filter(|p| p.settings[2] == nf_min as f64 && p.settings[4] == 0.0)
    {
        let (s, a, ss) = (
            p.settings[0],
            p.settings[1] as usize,
            p.settings[3] as usize,
        );
        // compare with the largest N_f that ran at the same other settings
        let other = nf_levels
            .iter()
            .rev()
            .filter(|&&n| n > nf_min)
            .find_map(|&n| find(s, a, n, ss).filter(|q| q.usable()));
        if let Some(q) = other {
            pairs.push((p, q));
        }
    }
    let (d, se, n) = pooled_difference(&pairs);
    out.checks.push(z_check(
        format!("sum over {n} (solver, N, substeps) groups of E(N_f={nf_min}) - E(largest N_f run, <= {nf_max}) = {d:.4}, in units of its SE {se:.4}"),
        d,
        se,
        n,
    ));

    out.tables.push(grid_table(
        "tradeoff_grid",
        &[
            "solver [0=sph 1=channel_1d]",
            "particles_across [-]",
            "N_f [-]",
            "substeps [-]",
            "variance_reduction [0=none 1=equilibrium 2=hookean]",
        ],
        &[
            "replicas [-]",
            "error_u [U]",
            "error_tau_p_xy [eta0 U/L]",
            "predicted_seconds [s]",
        ],
        &points,
        &front,
    ));
    out.figures.push(pareto_figure(
        "error_vs_cost",
        &format!("Hookean start-up Couette (Re, Wi, beta) = (0.1, 1, 0.1), t_end = {t_end}: error vs wall time"),
        "RMS error u(0.25, 0.5, 0.75) + RMS error tau_p,xy(0.5) [-]",
        &points,
        &front,
    ));
    // error vs N_f per (solver, N) at the substeps that ran most often
    let mut s_nf = Vec::new();
    let mut keys: Vec<(f64, usize, usize)> = Vec::new();
    for p in points.iter().filter(|p| p.usable() && p.settings[4] == 0.0) {
        let k = (
            p.settings[0],
            p.settings[1] as usize,
            p.settings[3] as usize,
        );
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let nkeys = keys.len();
    for (ki, (s, a, ss)) in keys.into_iter().enumerate() {
        let sel: Vec<&GridPoint> = nf_levels
            .iter()
            .filter_map(|&n| find(s, a, n, ss))
            .filter(|p| p.usable())
            .collect();
        // offset series sideways (a few % in N_f) so that error bars at the same N_f stay apart
        let shift = 1.04f64.powf(ki as f64 - 0.5 * (nkeys as f64 - 1.0));
        s_nf.push(Series {
            label: format!(
                "{} N={a} substeps={ss}",
                if s == 0.0 { "sph" } else { "channel_1d" }
            ),
            x: sel.iter().map(|p| p.settings[2] * shift).collect(),
            y: sel.iter().map(|p| p.error).collect(),
            yerr: Some(sel.iter().map(|p| p.error_se).collect()),
            style: Style::Points,
        });
    }
    out.figures.push(Figure {
        name: "error_vs_fields".into(),
        title: "Hookean start-up Couette: error vs number of fields (series offset sideways)"
            .into(),
        x_label: "N_f [-]".into(),
        y_label: "RMS error u + RMS error tau_p,xy(0.5) [-]".into(),
        log_x: true,
        log_y: true,
        series: s_nf,
    });
    let (vt, vh) = variance_reduction_pairs(&points, |p| {
        if p.settings[4] == 0.0 {
            return None;
        }
        find(
            p.settings[0],
            p.settings[1] as usize,
            p.settings[2] as usize,
            p.settings[3] as usize,
        )
    });
    out.tables.push(vt);
    out.headline = format!("{}; {vh}", headline(&points, &front, 2));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gp(wall: f64, error: f64) -> GridPoint {
        GridPoint {
            label: format!("{wall}/{error}"),
            group: "g".into(),
            settings: vec![],
            error,
            error_se: 0.0,
            noise: 0.0,
            extra: vec![],
            wall,
            ran: true,
            runs: 1,
            note: String::new(),
        }
    }

    #[test]
    fn pareto_and_cheapest() {
        let pts = vec![
            gp(1.0, 0.1),
            gp(2.0, 0.05),
            gp(3.0, 0.07),
            gp(4.0, 0.005),
            gp(0.5, f64::NAN),
        ];
        assert_eq!(pareto_front(&pts), vec![true, true, false, true, false]);
        assert_eq!(cheapest_reaching(&pts, 0.06), Some(1));
        assert_eq!(cheapest_reaching(&pts, 0.001), None);
    }

    /// `cargo test --release --lib tradeoff::tests::print_couette_plan -- --ignored --nocapture`
    #[test]
    #[ignore = "diagnostic printout of the Couette trade-off plan, asserts nothing"]
    fn print_couette_plan() {
        for tier in [Tier::Quick, Tier::Full] {
            let plan = couette_plan(tier);
            let mut total = 0.0;
            for (l, p) in couette_predictions(tier) {
                let run = p <= plan.budget;
                if run {
                    total += p * plan.replicas as f64;
                }
                println!(
                    "{tier:?} {l:<45} predicted {p:>10.2} s {}",
                    if run { "run" } else { "skip" }
                );
            }
            println!("{tier:?}: predicted total {total:.0} s");
        }
    }

    #[test]
    fn scenes_validate() {
        assert!(matches!(
            scene::parse_scene(&homogeneous_scene_text(0.1, 1000, "euler", 1)),
            Ok(Scene::Homogeneous(_))
        ));
        assert!(matches!(
            scene::parse_scene(&couette_scene_text("sph", 1.0, 10, 250, 10, 1)),
            Ok(Scene::Channel(_))
        ));
    }
}
