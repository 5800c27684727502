//! Control variates in coupled SPH flows (`polymer.variance_reduction`, issue 13): the
//! seed-to-seed standard deviation of the centreline velocity with and without the control
//! variate at equal N_f, through the real scene layer and SPH channel driver.
//!
//! * Start-up Poiseuille, (Re, Wi, β) = (1, 0.5, 0.5), Hookean dumbbells, equilibrium
//!   control: the κ = 0 twin fields are the same at every particle (one set of Wiener
//!   processes for all points, METHOD.md §2.2), so the correction τ^ctrl − m_c is uniform in
//!   space. A uniform stress has no divergence in the continuum (and in the 1-D solver, where
//!   the ratio is 1 to round-off); in SPH its discrete divergence is not exactly zero, so the
//!   velocity changes slightly. Expected: variance ratio ≈ 1 (no gain for the velocity).
//! * Start-up Couette, (Re, Wi, β) = (0.1, 1, 0.1), FENE dumbbells b = 50, Hookean control
//!   (the natural control: Hookean fields with the same κ and noise, exact mean from the
//!   Rouse moments along each particle's κ history).
//!
//! The variance ratio Var(without)/Var(with) of u(y = 0.5) over the seeds is formed at every
//! output time t ≥ 0.5 and averaged; the same seeds are used with and without (paired: the
//! main fields are identical, only the correction differs), so the ratio measures the
//! control's effect, not seed luck.

use std::time::Instant;

use super::common::*;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Centreline velocity u(y = 0.5) at every output of a channel scene `text` (real scene layer
/// and driver) and the run's wall time [s].
fn centreline(text: &str) -> (Vec<f64>, Vec<f64>, f64) {
    let sc = match crate::scene::parse_scene(text) {
        Ok(crate::scene::Scene::Channel(c)) => c,
        Ok(_) => panic!("not a channel scene:\n{text}"),
        Err(e) => panic!("scene rejected: {e}\n{text}"),
    };
    let t0 = Instant::now();
    let (res, tables) = crate::run::channel::collect(&sc, &mut crate::run::Silent);
    res.expect("channel run");
    let wall = t0.elapsed().as_secs_f64();
    let h = tables.history;
    (h.col("t"), h.col("u_y0.5"), wall)
}

/// One coupled setting of the case.
struct Setting {
    label: String,
    /// Scene text without `seed` and `variance_reduction` (appended per run).
    body: String,
    vr: &'static str,
}

/// Start-up Poiseuille (1, 0.5, 0.5), Hookean dumbbells.
fn poiseuille(across: usize, nf: usize, t_end: f64) -> String {
    format!(
        "[scene]\nkind = \"poiseuille\"\nt_end = {t_end:?}\noutput_interval = 0.1\n\n[flow]\nre = 1.0\nwi = 0.5\nbeta = 0.5\n\n[sph]\nparticles_across = {across}\n\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = {nf}\n"
    )
}

/// Start-up Couette (0.1, 1, 0.1), FENE dumbbells b = 50, substeps 10.
fn couette_fene(across: usize, nf: usize, t_end: f64) -> String {
    format!(
        "[scene]\nkind = \"couette\"\nt_end = {t_end:?}\noutput_interval = 0.1\n\n[flow]\nre = 0.1\nwi = 1.0\nbeta = 0.1\n\n[sph]\nparticles_across = {across}\n\n[polymer]\nspring = \"fene\"\nb = 50.0\nbeads = 2\nfields = {nf}\nsubsteps = 10\n"
    )
}

/// Lower bound on the mean velocity-variance ratio of the FENE Couette setting with the
/// Hookean control. Measured 2026-12-15 (2 threads, seeds 1–8, mean over t ≥ 0.5): SPH 12
/// across N_f = 500 to t = 2: 15.2 (per-time range 4.7–34); SPH 10 across N_f = 100 to t = 0.8
/// (quick): 24.6 (12–45); 1-D solver 20 across N_f = 1000: 20–28 for t ≤ 1.5 and 6 at t = 2.
/// The 95 % range of one (7, 7)-dof variance ratio is a factor ~5 either way, so 3 is a
/// threshold a working control clears with room and a control that does nothing (ratio 1)
/// fails.
const COUETTE_MIN_RATIO: f64 = 3.0;

/// Allowed |mean ratio − 1| for the Poiseuille setting with the equilibrium control: the
/// uniform correction has zero continuum divergence, and the SPH discrete divergence of a
/// uniform stress is tiny on the near-regular lattice of a channel flow. Measured 2026-12-15:
/// |ratio − 1| = 2.5e-5 (12 across, N_f = 500, t ≤ 3) and 7e-6 (quick: 10 across, N_f = 50,
/// t ≤ 0.6); 1e-3 leaves a factor 40 and still fails any real variance change.
const POISEUILLE_RATIO_TOL: f64 = 1e-3;

/// The case `polymer_control_variates_sph`.
pub fn control_variates_sph(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    let full = tier == Tier::Full;
    let seeds = 8u64;
    // quick: Poiseuille to t = 0.6 only (outputs 0.5 and 0.6: the no-effect check needs no
    // long history), N_f = 50; Couette to t = 0.8, N_f = 100
    let (across, nf_p, nf_c, t_p, t_c) = if full {
        (12, 500, 500, 3.0, 2.0)
    } else {
        (10, 50, 100, 0.6, 0.8)
    };
    let settings = [
        Setting {
            label: format!(
                "SPH Poiseuille (1, 0.5, 0.5) Hookean, equilibrium control, {across} across, N_f = {nf_p}"
            ),
            body: poiseuille(across, nf_p, t_p),
            vr: "equilibrium",
        },
        Setting {
            label: format!(
                "SPH Couette (0.1, 1, 0.1) FENE b = 50, Hookean control, {across} across, N_f = {nf_c}"
            ),
            body: couette_fene(across, nf_c, t_c),
            vr: "hookean",
        },
    ];
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); 4];
    let mut srows: Vec<Vec<f64>> = vec![Vec::new(); 7];
    for (i, s) in settings.iter().enumerate() {
        // runs one after the other (each uses every thread), so that the wall times are
        // comparable
        let run = |v: &str| -> (Vec<f64>, Vec<Vec<f64>>, f64) {
            let mut t = Vec::new();
            let mut us = Vec::new();
            let mut wall = 0.0;
            for seed in 1..=seeds {
                let (tt, u, w) = centreline(&format!(
                    "{}seed = {seed}\nvariance_reduction = \"{v}\"\n",
                    s.body
                ));
                t = tt;
                us.push(u);
                wall += w;
            }
            (t, us, wall)
        };
        let (t, without, w0) = run("none");
        let (_, with, w1) = run(s.vr);
        let sd = |runs: &[Vec<f64>], k: usize| {
            let v: Vec<f64> = runs.iter().map(|r| r[k]).collect();
            MeanSe::from_samples(&v).se * (seeds as f64).sqrt()
        };
        let mut ratios = Vec::new();
        let (mut sd0, mut sd1) = (Vec::new(), Vec::new());
        for k in 0..t.len() {
            if t[k] >= 0.5 - 1e-9 {
                let (a, b) = (sd(&without, k), sd(&with, k));
                ratios.push((a / b).powi(2));
                sd0.push(a);
                sd1.push(b);
                for (c, v) in [i as f64, t[k], a, b].into_iter().enumerate() {
                    rows[c].push(v);
                }
            }
        }
        let n = ratios.len() as f64;
        let mean_ratio = ratios.iter().sum::<f64>() / n;
        let (lo, hi) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let cost = w1 / w0;
        heads.push(format!(
            "{}: centreline-velocity variance without/with over {seeds} seeds, mean over t >= 0.5 {mean_ratio:.3} (range {lo:.3}-{hi:.3}); RMS SD {:.2e} -> {:.2e} U; cost x{cost:.2}; variance gain at equal wall time {:.2}",
            s.label,
            rms(&sd0),
            rms(&sd1),
            mean_ratio / cost
        ));
        for (c, v) in [i as f64, mean_ratio, lo, hi, rms(&sd0), rms(&sd1), cost]
            .into_iter()
            .enumerate()
        {
            srows[c].push(v);
        }
        if s.vr == "equilibrium" {
            out.checks.push(Check::abs(
                format!(
                    "{}: mean velocity variance ratio (uniform correction, no effect)",
                    s.label
                ),
                mean_ratio,
                1.0,
                POISEUILLE_RATIO_TOL,
            ));
        } else {
            out.checks.push(Check::at_least(
                format!("{}: mean velocity variance ratio", s.label),
                mean_ratio,
                COUETTE_MIN_RATIO,
                0.0,
            ));
        }
        let sel: Vec<usize> = (0..rows[0].len())
            .filter(|&r| rows[0][r] == i as f64)
            .collect();
        let col = |c: usize| sel.iter().map(|&r| rows[c][r]).collect::<Vec<f64>>();
        out.figures.push(figure(
            format!("cv_sph_setting{i}_sd_u_centre"),
            format!("{}: SD of u(0.5) over {seeds} seeds", s.label),
            "t [L/U]",
            "SD of u(y = 0.5) [U]",
            true,
            vec![
                line("without control variate", col(1), col(2)),
                line(format!("with {} control", s.vr), col(1), col(3)),
            ],
        ));
    }
    for f in out.figures.iter_mut() {
        f.log_x = false;
    }
    out.tables.push(table(
        "cv_sph_centreline_sd",
        vec![
            (
                "setting (0 Poiseuille/equilibrium, 1 Couette FENE/hookean)",
                rows[0].clone(),
            ),
            ("t [L/U]", rows[1].clone()),
            ("sd_u_centre_without [U]", rows[2].clone()),
            ("sd_u_centre_with [U]", rows[3].clone()),
        ],
    ));
    out.tables.push(table(
        "cv_sph_summary",
        vec![
            ("setting", srows[0].clone()),
            ("mean_variance_ratio (t >= 0.5)", srows[1].clone()),
            ("min_ratio", srows[2].clone()),
            ("max_ratio", srows[3].clone()),
            ("rms_sd_without [U]", srows[4].clone()),
            ("rms_sd_with [U]", srows[5].clone()),
            ("cost_factor (wall with / without)", srows[6].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}
