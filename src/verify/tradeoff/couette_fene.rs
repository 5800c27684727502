//! `tradeoff_couette_fene`: start-up Couette of FENE dumbbells (b = 50) at
//! (Re, Wi, β) = (0.1, 1, 0.1) over solver × resolution × N_f × substeps × variance reduction
//! (none / the Hookean control variate, issue 13), through the real channel driver, against a
//! converged reference run of the 1-D solver (`reference_data/fene_couette_b50_re0.1_wi1_beta0.1.csv`:
//! 40 across, N_f = 10 000 with the Hookean control, substeps 50, mean of 4 seeds). FENE
//! Couette flow has no closed form; the reference is converged in resolution and fields far
//! below the 1 % target (its own SE is in the file and added to every error's noise), and the
//! polymer core it relies on is verified separately against the Fokker–Planck solution
//! (`polymer_fene_startup`, `polymer_control_variates`).

use std::path::Path;

use super::{
    cheapest_reaching_2se, couette_predicted_seconds, grid_table, headline, pareto_figure,
    pareto_front, pooled_difference, rms, timed_channel_run, variance_reduction_pairs,
    viscous_limit_line, z_check, ChannelSetting, GridPoint, SeedMap, COUETTE_BETA,
    COUETTE_FULL_BUDGET, COUETTE_OUT, COUETTE_RE, COUETTE_WI, PROBES,
};
use crate::output::CsvTable;
use crate::scene::{self, Scene};
use crate::verify::{CaseOutcome, Check, Tier};

/// The FENE b = 50 Couette scene text (as `couette_scene_text`, FENE spring).
#[allow(clippy::too_many_arguments)]
pub fn scene_text(
    solver: &str,
    t_end: f64,
    across: usize,
    fields: usize,
    substeps: usize,
    seed: u64,
    vr: &str,
) -> String {
    let vl = viscous_limit_line(solver);
    format!(
        "[scene]\nkind = \"couette\"\nsolver = \"{solver}\"\nt_end = {t_end:?}\noutput_interval = {COUETTE_OUT:?}\n\n\
         [flow]\nre = {COUETTE_RE:?}\nwi = {COUETTE_WI:?}\nbeta = {COUETTE_BETA:?}\n\n\
         [sph]\nparticles_across = {across}\nkernel = \"quintic\"\n{vl}\n\
         [polymer]\nspring = \"fene\"\nb = 50.0\nbeads = 2\nfields = {fields}\nintegrator = \"semi_implicit\"\nseed = {seed}\n\
         stress_scale = \"dumbbell\"\nsubsteps = {substeps}\nvariance_reduction = \"{vr}\"\n"
    )
}

/// The reference: u at the probes and τ_p,xy(0.5) with their SEs, per output time.
struct Reference {
    t: Vec<f64>,
    u: [Vec<f64>; 3],
    tau: Vec<f64>,
    /// RMS over times and probes of the reference's SEs (u and τ), added to the noise.
    noise_u: f64,
    noise_tau: f64,
}

const REFERENCE_FILE: &str = "fene_couette_b50_re0.1_wi1_beta0.1.csv";

impl Reference {
    fn load() -> Result<Self, String> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reference_data")
            .join(REFERENCE_FILE);
        let c = CsvTable::read(&path).map_err(|e| e.to_string())?;
        let u = [
            c.column("u_y0.25").map_err(|e| e.to_string())?,
            c.column("u_y0.5").map_err(|e| e.to_string())?,
            c.column("u_y0.75").map_err(|e| e.to_string())?,
        ];
        let se_u: Vec<f64> = ["u_y0.25_se", "u_y0.5_se", "u_y0.75_se"]
            .iter()
            .map(|n| c.column(n).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?
            .concat();
        Ok(Reference {
            t: c.column("t").map_err(|e| e.to_string())?,
            u,
            tau: c.column("tau_p_xy_y0.5").map_err(|e| e.to_string())?,
            noise_u: rms(&se_u),
            noise_tau: rms(&c.column("tau_p_xy_y0.5_se").map_err(|e| e.to_string())?),
        })
    }
    /// Linear interpolation of `v` (a column on the reference times) at `t`. Output times of
    /// a run are within one flow step of the nominal k·0.05; the interpolation error over at
    /// most 2e-4 L/U is below 1e-3 of the 1 % target.
    fn at(&self, v: &[f64], t: f64) -> Result<f64, String> {
        let n = self.t.len();
        if n < 2 || t < self.t[0] - 1e-9 || t > self.t[n - 1] + 1e-3 {
            return Err(format!("t = {t} outside the reference times"));
        }
        let k = self.t.partition_point(|&r| r <= t).clamp(1, n - 1);
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        let w = (t - t0) / (t1 - t0);
        Ok(v[k - 1] + w * (v[k] - v[k - 1]))
    }
}

/// RMS error of u at the probes, of τ_p,xy(0.5), the RMS τ SE, and the last time.
fn error(hist: &CsvTable, r: &Reference) -> Result<(f64, f64, f64, f64), String> {
    let t = hist.column("t").map_err(|e| e.to_string())?;
    let us: Vec<Vec<f64>> = PROBES
        .iter()
        .map(|y| hist.column(&format!("u_y{y}")).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let tau = hist.column("tau_p_xy_y0.5").map_err(|e| e.to_string())?;
    let tau_se = hist.column("tau_p_xy_se_y0.5").map_err(|e| e.to_string())?;
    let (mut eu, mut et, mut se) = (Vec::new(), Vec::new(), Vec::new());
    for (i, &ti) in t.iter().enumerate() {
        if ti <= 1e-12 {
            continue;
        }
        for (p, u) in us.iter().enumerate() {
            eu.push(u[i] - r.at(&r.u[p], ti)?);
        }
        et.push(tau[i] - r.at(&r.tau, ti)?);
        se.push(tau_se[i]);
    }
    if et.is_empty() {
        return Err("no output rows after t = 0".into());
    }
    Ok((rms(&eu), rms(&et), rms(&se), *t.last().unwrap_or(&0.0)))
}

/// (solver, particles_across, N_f, substeps, variance_reduction) of a tier, replicas, budget.
fn plan(tier: Tier) -> (Vec<ChannelSetting>, usize, f64) {
    let mut grid = Vec::new();
    match tier {
        Tier::Quick => {
            // 10 across at two N_f, 20 across at the smaller (the resolution pair of check
            // (iii)); ~20 s in all
            for vr in ["none", "hookean"] {
                for (across, nf) in [(10, 250), (10, 1000), (20, 250)] {
                    grid.push(("channel_1d", across, nf, 10, vr));
                }
            }
            (grid, 3, 1.6)
        }
        Tier::Full => {
            // The 1-D solver over the whole resolution x N_f x substeps grid; SPH (solvent
            // viscous limit) at 10 and 20 across with N_f up to 1000 and 10 substeps: the
            // 40-across and N_f = 4000 SPH points cost 30-200 s per run and the tier's hour
            // (issue 14) does not hold them. The per-run budget then skips what the
            // prediction puts above it.
            for vr in ["none", "hookean"] {
                for across in [10, 20, 40] {
                    for nf in [250, 1000, 4000] {
                        for ss in [10, 50] {
                            grid.push(("channel_1d", across, nf, ss, vr));
                        }
                    }
                }
                for across in [10, 20] {
                    for nf in [250, 1000] {
                        grid.push(("sph", across, nf, 10, vr));
                    }
                }
            }
            (grid, 3, COUETTE_FULL_BUDGET)
        }
    }
}

/// One replica: (RMS u error, RMS τ error, RMS τ SE, wall time).
type Run = (f64, f64, f64, f64);

/// End time (the reference's): start-up to t = 1 L/U.
const T_END: f64 = 1.0;

/// The case `tradeoff_couette_fene`.
pub fn run(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let reference = match Reference::load() {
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
    let ref_noise = reference.noise_u + reference.noise_tau;
    let (grid, replicas, budget) = plan(tier);
    let mut points: Vec<GridPoint> = Vec::new();
    let mut seed = 11_000u64;
    let mut used: SeedMap = Vec::new();
    for &(solver, across, nf, ss, vr) in &grid {
        let cv = vr != "none";
        let label = format!(
            "{solver} N={across} N_f={nf} substeps={ss}{}",
            if cv { " + Hookean control" } else { "" }
        );
        let mut gp = GridPoint {
            label,
            group: if cv {
                format!("{solver} + Hookean control")
            } else {
                solver.to_string()
            },
            settings: vec![
                if solver == "sph" { 0.0 } else { 1.0 },
                across as f64,
                nf as f64,
                ss as f64,
                if cv { 2.0 } else { 0.0 },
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
        let predicted = match scene::parse_scene(&scene_text(solver, T_END, across, nf, ss, 1, vr))
        {
            Ok(Scene::Channel(c)) => couette_predicted_seconds(&c),
            Ok(_) => Err("not a channel scene".into()),
            Err(e) => Err(format!("scene rejected: {e}")),
        };
        let predicted = match predicted {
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
        // the same seeds with and without the control (paired: the same main fields)
        let seeds: Vec<u64> = match used.iter().find(|(k, _)| *k == (solver, across, nf, ss)) {
            Some((_, s)) if cv => s.clone(),
            _ => (0..replicas)
                .map(|_| {
                    seed += 1;
                    seed
                })
                .collect(),
        };
        if !cv {
            used.push(((solver, across, nf, ss), seeds.clone()));
        }
        let mut res = Vec::new();
        let mut failure = None;
        for &s in &seeds {
            let text = scene_text(solver, T_END, across, nf, ss, s, vr);
            let r = timed_channel_run(&text, T_END, |h| error(h, &reference));
            match r {
                Ok(v) => res.push(v),
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        if let Some(e) = failure {
            gp.note = format!("failed: {e}");
            points.push(gp);
            continue;
        }
        let n = res.len() as f64;
        let mean = |f: fn(&Run) -> f64| res.iter().map(f).sum::<f64>() / n;
        let errs: Vec<f64> = res.iter().map(|x| x.0 + x.1).collect();
        let m = errs.iter().sum::<f64>() / n;
        let sd = (errs.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        gp.error = m;
        gp.error_se = sd / n.sqrt();
        // τ_p noise floor of the run plus the reference's own noise
        gp.noise = mean(|x| x.2) + ref_noise;
        gp.extra = vec![n, mean(|x| x.0), mean(|x| x.1), predicted];
        gp.wall = mean(|x| x.3);
        gp.ran = true;
        gp.runs = res.len();
        points.push(gp);
    }
    let front = pareto_front(&points);
    let find = |solver: f64, across: usize, nf: usize, ss: usize, vr: f64| {
        points
            .iter()
            .find(|p| p.settings == [solver, across as f64, nf as f64, ss as f64, vr])
    };

    // (i) the control variate lowers the error: pooled over every pair that ran
    let mut pairs = Vec::new();
    for p in points.iter().filter(|p| p.settings[4] == 0.0) {
        let s = &p.settings;
        if let Some(q) = find(s[0], s[1] as usize, s[2] as usize, s[3] as usize, 2.0) {
            pairs.push((p, q));
        }
    }
    let (d, se, n) = pooled_difference(&pairs);
    out.checks.push(z_check(
        format!("sum over {n} paired settings of E(none) - E(Hookean control) = {d:.4}, in units of its SE {se:.4}"),
        d,
        se,
        n,
    ));
    // (ii) without a control, the error falls with N_f (pooled)
    let nf_levels: Vec<usize> = {
        let mut v: Vec<usize> = grid.iter().map(|g| g.2).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (nf_min, nf_max) = (nf_levels[0], nf_levels[nf_levels.len() - 1]);
    let mut pairs_nf = Vec::new();
    for p in points
        .iter()
        .filter(|p| p.settings[2] == nf_min as f64 && p.settings[4] == 0.0)
    {
        let s = &p.settings;
        let other = nf_levels
            .iter()
            .rev()
            .filter(|&&n| n > nf_min)
            .find_map(|&n| find(s[0], s[1] as usize, n, s[3] as usize, 0.0).filter(|q| q.usable()));
        if let Some(q) = other {
            pairs_nf.push((p, q));
        }
    }
    let (d, se, n) = pooled_difference(&pairs_nf);
    out.checks.push(z_check(
        format!("sum over {n} groups without control of E(N_f={nf_min}) - E(largest N_f run, <= {nf_max}) = {d:.4}, in units of its SE {se:.4}"),
        d,
        se,
        n,
    ));
    // (iii) the best a-priori setting with the control (channel_1d, finest, most fields) is
    // within its noise of the reference, plus an O(h²) resolution allowance
    let best = points
        .iter()
        .filter(|p| p.usable() && p.settings[0] == 1.0 && p.settings[4] == 2.0)
        .max_by(|a, b| {
            (a.settings[1], a.settings[2], -a.settings[3])
                .partial_cmp(&(b.settings[1], b.settings[2], -b.settings[3]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
    if let Some(b) = best {
        let s = &b.settings;
        let coarse =
            find(s[0], s[1] as usize / 2, s[2] as usize, s[3] as usize, 2.0).filter(|p| p.usable());
        let res_allow = coarse
            .map(|c| 4.0 * (c.error - b.error).abs())
            .unwrap_or(0.0);
        out.checks.push(Check::at_most(
            format!(
                "best a-priori setting ({}): error <= 3 x (noise floor incl. reference {:.4} + SE {:.4}) + 4 x resolution difference {:.4}",
                b.label, b.noise, b.error_se, res_allow
            ),
            b.error,
            0.0,
            3.0 * (b.noise + b.error_se) + res_allow,
        ));
    }

    out.tables.push(grid_table(
        "tradeoff_grid",
        &[
            "solver [0=sph 1=channel_1d]",
            "particles_across [-]",
            "N_f [-]",
            "substeps [-]",
            "variance_reduction [0=none 2=hookean]",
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
        &format!("FENE b = 50 start-up Couette (Re, Wi, beta) = (0.1, 1, 0.1), t_end = {T_END}: error vs wall time, with and without the Hookean control"),
        "RMS error u(0.25, 0.5, 0.75) + RMS error tau_p,xy(0.5) [-]",
        &points,
        &front,
    ));
    let (vt, vh) = variance_reduction_pairs(&points, |p| {
        if p.settings[4] == 0.0 {
            return None;
        }
        let s = &p.settings;
        find(s[0], s[1] as usize, s[2] as usize, s[3] as usize, 0.0)
    });
    out.tables.push(vt);
    let sure = cheapest_reaching_2se(&points, 0.01)
        .map(|i| {
            format!(
                "1 % (error + 2 SE) reached in {:.2} s of wall time per run",
                points[i].wall
            )
        })
        .unwrap_or_else(|| "1 % (error + 2 SE) not reached in the grid".into());
    out.headline = format!(
        "{sure}; {}; {vh}; reference noise (RMS SE u + tau) {:.2e}",
        headline(&points, &front, 2),
        ref_noise
    );
    out
}
