//! Steady Couette flow at small Wi: uniform polymer stress and the wall shear stress that
//! diagnoses the stress-scale convention, β + (1 − β) C_true/C_used (METHOD.md §1.3, §7.6;
//! total wall stress β + (1 − β) C_true for "dumbbell", 1 for "zero_shear").
//!
//! Variance reduction (Öttinger, van den Brule & Hulsen 1997; METHOD.md §3.3): at small Wi
//! the polymer stress is O(Wi) while its fluctuation is O(1), so each run carries a second
//! set of configuration fields at rest (`PolymerCoupling` with κ = 0, the same parameters,
//! hence the same initial fields and the same Wiener table at every polymer step). Its
//! stress has exactly zero mean; subtracting it per field removes the O(1) equilibrium
//! fluctuation and leaves an SE of O(Wi). Raw values are reported alongside.

use super::common::*;
use super::startup::SAFETY;
use crate::coupling::PolymerCoupling;
use crate::coupling::Solver;
use crate::polymer::{Mat3, ZERO3};
use crate::run::channel::ChannelRun;
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Committed allowance for the SPH bin-to-bin spread of τ_p,xy in steady Couette, relative to
/// η_p (see the check).
const SPH_UNIFORMITY_REL: f64 = 0.01;

/// Committed bound on the SPH steady Couette wall-shear-stress discretisation error, relative
/// to the wall stress (the part of the wall-stress tolerance that is not statistical).
/// Measured once, 2026-12-15, Newtonian (η = 1) Couette at Re = 0.1 over t = ½t_end…t_end
/// (`startup::measure::measure_sph_wall`): 1.103·10⁻³ at 10 across (quick tier) and
/// 1.104·10⁻³ at 20 across (full tier). Each run re-measures it and fails if it has grown
/// past this ceiling. (Was 2 × the error measured by the run itself.)
pub const SPH_WALL_REL: f64 = 1.5e-3;

/// A rest-state twin of a run's polymer (one point, κ = 0), advanced with the same flow steps.
struct RestTwin {
    pc: PolymerCoupling,
}

impl RestTwin {
    fn new(spec: &Spec) -> Self {
        let sc = spec.scene();
        let p = sc.polymer.as_ref().expect("polymer");
        RestTwin {
            pc: PolymerCoupling::new(p, 1, spec.wi, spec.beta, &[ZERO3]),
        }
    }
    fn step(&mut self, dt: f64) {
        let k: [Mat3; 1] = [ZERO3];
        self.pc.after_flow_step(&k, dt).expect("rest twin step");
    }
}

/// Advance a run and its rest twin together until `t`.
fn advance_pair(run: &mut ChannelRun, twin: &mut RestTwin, t: f64, spec: &Spec) {
    let eps = 1e-9 * run.dt();
    while run.time() < t - eps {
        let dt = run.dt();
        if let Err(e) = run.step() {
            panic!("run failed: {e}\n{}", spec.text());
        }
        twin.step(dt);
    }
    let a = run.polymer().expect("polymer").poly_steps;
    assert_eq!(
        a, twin.pc.poly_steps,
        "run and rest twin take the same polymer steps"
    );
}

/// What one steady run gives.
struct SteadyResult {
    t: f64,
    /// Wall shear stress, bottom and top: raw, variance-reduced, SE (VR).
    wall_raw: [f64; 2],
    wall_vr: [f64; 2],
    wall_se: [f64; 2],
    wall_se_raw: [f64; 2],
    /// τ_p,xy per bin/cell: raw, and max |τ_j − τ_mid| with its paired SE.
    tau: Vec<f64>,
    y: Vec<f64>,
    spread: f64,
    spread_se: f64,
    /// max |u − y|.
    u_dev: f64,
    g_p: f64,
    seconds: f64,
}

/// Run a steady Couette case and measure the wall stress with the rest-twin control variate.
fn steady(spec: &Spec) -> SteadyResult {
    let start = std::time::Instant::now();
    let sc = spec.scene();
    let mut run = new_run(&sc, spec);
    let mut twin = RestTwin::new(spec);
    advance_pair(&mut run, &mut twin, spec.t_end, spec);
    let f = run.frame(&sc, spec.n);
    let g_p = spec.g_p();
    let rest = per_field(&twin.pc, 0);
    let n = spec.n;
    let ycent: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) / n as f64).collect();
    // Per-field values at the first two and last two bins (the wall extrapolation uses them).
    let at_bin = |b: usize| per_field_at(&run, n, ycent[b]);
    let b0 = at_bin(0);
    let b1 = at_bin(1);
    let bn1 = at_bin(n - 1);
    let bn2 = at_bin(n - 2);
    let wall_fields = |a: &[[f64; 3]], b: &[[f64; 3]]| -> (MeanSe, MeanSe) {
        let vr: Vec<f64> = a
            .iter()
            .zip(b)
            .zip(&rest)
            .map(|((x, y), r)| 1.5 * x[2] - 0.5 * y[2] - r[2])
            .collect();
        let raw: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(x, y)| 1.5 * x[2] - 0.5 * y[2])
            .collect();
        (MeanSe::from_samples(&vr), MeanSe::from_samples(&raw))
    };
    let (vb, rb) = wall_fields(&b0, &b1);
    let (vt, rt) = wall_fields(&bn1, &bn2);
    let rest_mean = field_mean(&rest, 2).mean;
    let wall_raw = [f.wall.0, f.wall.1];
    let wall_vr = [f.wall.0 - g_p * rest_mean, f.wall.1 - g_p * rest_mean];
    // τ uniformity: paired differences of every bin to the middle bin.
    let mid = at_bin(n / 2);
    let mut spread = 0.0f64;
    let mut spread_se = 0.0f64;
    for &yb in &ycent {
        let d = paired(&per_field_at(&run, n, yb), &mid, 2);
        if (g_p * d.mean).abs() > spread {
            spread = (g_p * d.mean).abs();
            spread_se = g_p * d.se;
        }
    }
    let u_dev =
        f.y.iter()
            .zip(&f.u)
            .map(|(y, u)| (u - y).abs())
            .fold(0.0, f64::max);
    SteadyResult {
        t: f.t,
        wall_raw,
        wall_vr,
        wall_se: [g_p * vb.se, g_p * vt.se],
        wall_se_raw: [g_p * rb.se, g_p * rt.se],
        tau: tau_col(&f, 2),
        y: f.y.clone(),
        spread,
        spread_se,
        u_dev,
        g_p,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Steady Couette at small Wi: τ_p uniform, wall stress β + (1 − β) C_true/C_used.
pub fn convention(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (re, beta, wi) = (0.1, 0.1, 0.02);
    let (n, nf, sub, dt): (usize, usize, usize, f64) = match tier {
        Tier::Quick => (4, 1000, 4, 1e-4),
        Tier::Full => (8, 4000, 1, 1e-4),
    };
    let runs: Vec<(Model, Scale)> = vec![
        (Model::hookean(2), Scale::Dumbbell),
        (Model::hookean(3), Scale::Dumbbell),
        (Model::hookean(5), Scale::Dumbbell),
        (Model::fene(10.0, 2), Scale::Dumbbell),
        (Model::fene(10.0, 3), Scale::Dumbbell),
        (Model::hookean(3), Scale::ZeroShear),
        (Model::hookean(5), Scale::ZeroShear),
        (Model::fene(10.0, 2), Scale::ZeroShear),
        (Model::fene(10.0, 3), Scale::ZeroShear),
    ];
    let specs: Vec<Spec> = runs
        .iter()
        .enumerate()
        .map(|(k, &(m, scale))| {
            let mut s = Spec::polymer("couette", "channel_1d", n, re, wi, beta, m, nf);
            s.scale = scale;
            s.substeps = sub;
            s.dt = Some(dt);
            // independent noise per run
            s.seed = 21 + k as u64;
            // 10 longest relaxation times (Hookean bound) after the (fast, E = Wi/Re = 0.2)
            // start-up. The start-up memory left in tau_p's profile, from the exact Oldroyd-B
            // series (OldroydCouette, 8 cells, measured once 2026-12-15): M = 2 relative spread
            // 2.6e-3 at 6 lambda_1 (the full tier measured 1.97e-3 +- 1.7e-4, so the 1e-3
            // allowance below failed on a real deterministic effect), 5.6e-4 at 8, 4.8e-5 at
            // 10 lambda_1; M = 3: 5.6e-5 at 6, 3.4e-7 at 10; M = 5: < 1e-9.
            s.t_end = ((10.0 * crate::analytic::rouse::longest_relaxation(m.beads) * wi + 0.1)
                / (dt * sub as f64))
                .ceil()
                * dt
                * sub as f64;
            s
        })
        .collect();
    let idx: Vec<u64> = (0..specs.len() as u64).collect();
    let res: Vec<SteadyResult> = replicas(&idx, |i| steady(&specs[i as usize]));
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); 13];
    let mut heads = Vec::new();
    for (k, ((m, scale), r)) in runs.iter().zip(&res).enumerate() {
        let expected = beta + (1.0 - beta) * m.c_true() / scale.c_used(m);
        // Allowances: semi-implicit O(Δt̂) bias of the discrete stationary moments,
        // |bias| ≤ Δt̂·max aₖ/8 ≤ Δt̂/2 relative (Rouse-mode recursion, METHOD.md §3.1, §7.7),
        // and FENE shear thinning O((λ₁γ̇)²) ≤ (Wi λ₁/λ_H)² relative (< 0.5% here).
        let dt_hat = dt * sub as f64 / wi;
        let thinning = match m.spring {
            crate::polymer::Spring::Hookean => 0.0,
            crate::polymer::Spring::Fene { .. } => {
                (wi * crate::analytic::rouse::longest_relaxation(m.beads)).powi(2)
            }
        };
        let pol = expected - beta;
        let allowance = pol * (0.5 * dt_hat + thinning);
        let lab = format!("{} {}", m.label(), scale.key());
        for (w, wname) in [(0, "bottom"), (1, "top")] {
            let tol = 4.0 * r.wall_se[w] + allowance;
            out.checks.push(Check::abs(
                format!("{lab}: wall shear stress ({wname}, variance-reduced)"),
                r.wall_vr[w],
                expected,
                tol,
            ));
        }
        // τ_p uniform: every cell equals the middle one within 4 paired SE + 1e-3 relative
        // (20x the exact Oldroyd-B start-up memory left at 10 lambda_1, 4.8e-5 for M = 2,
        // see t_end above; at 6 lambda_1 it was 2.6e-3 and the full tier failed).
        out.checks.push(Check::abs(
            format!("{lab}: max_j |tau_p,xy(y_j) - tau_p,xy(mid)|"),
            r.spread,
            0.0,
            4.0 * r.spread_se + 1e-3 * pol,
        ));
        // u linear: β u_y + τ_p,xy = const, so |u − y| ≤ (τ spread)/β.
        out.checks.push(Check::abs(
            format!("{lab}: max |u - y| (steady Couette)"),
            r.u_dev,
            0.0,
            (r.spread + 4.0 * r.spread_se) / beta,
        ));
        heads.push(format!(
            "{lab}: wall {:.4} ± {:.4} (raw {:.3} ± {:.3}) vs {:.4}",
            0.5 * (r.wall_vr[0] + r.wall_vr[1]),
            r.wall_se[0],
            0.5 * (r.wall_raw[0] + r.wall_raw[1]),
            r.wall_se_raw[0],
            expected
        ));
        for (c, v) in [
            k as f64,
            m.beads as f64,
            match m.spring {
                crate::polymer::Spring::Hookean => f64::INFINITY,
                crate::polymer::Spring::Fene { b } => b,
            },
            if *scale == Scale::Dumbbell { 0.0 } else { 1.0 },
            m.c_true(),
            scale.c_used(m),
            expected,
            0.5 * (r.wall_vr[0] + r.wall_vr[1]),
            r.wall_se[0].max(r.wall_se[1]),
            0.5 * (r.wall_raw[0] + r.wall_raw[1]),
            r.wall_se_raw[0].max(r.wall_se_raw[1]),
            r.spread,
            r.seconds,
        ]
        .into_iter()
        .enumerate()
        {
            rows[c].push(v);
        }
        let _ = (&r.tau, &r.y, r.t, r.g_p);
    }
    // One SPH point: Hookean M = 3, dumbbell scale, Wi = 0.05.
    {
        let wi_s = 0.05;
        let m = Model::hookean(3);
        let (ns, nfs, subs, t_end) = match tier {
            Tier::Quick => (10, 250, 4, 0.8),
            Tier::Full => (20, 1000, 2, 1.5),
        };
        let mut s = Spec::polymer("couette", "sph", ns, re, wi_s, beta, m, nfs);
        s.substeps = subs;
        s.t_end = t_end;
        let r = steady(&s);
        let e = newtonian_error("couette", "sph", ns, re, 0.5 * t_end, t_end, &[0.5]);
        out.checks.push(Check::at_most(
            "SPH Newtonian steady Couette wall stress error (measured) within its committed ceiling SPH_WALL_REL",
            e.wall,
            SPH_WALL_REL,
            0.0,
        ));
        let expected = beta + (1.0 - beta) * m.c_true();
        let dt_hat = subs as f64 * new_run(&s.scene(), &s).dt() / wi_s;
        // SPH wall-stress discretisation: the committed Newtonian bound scaled by the total
        // viscosity, ×2, plus the O(Δt_Q) coupling lag of the polymer share.
        let tol_w = |w: usize| {
            4.0 * r.wall_se[w] + SAFETY * SPH_WALL_REL * expected + (expected - beta) * 0.5 * dt_hat
        };
        for (w, wname) in [(0, "bottom"), (1, "top")] {
            out.checks.push(Check::abs(
                format!("SPH Hookean M=3 dumbbell Wi=0.05: wall shear stress ({wname}, VR)"),
                r.wall_vr[w],
                expected,
                tol_w(w),
            ));
        }
        // τ uniformity: 4 paired SE + a committed 1 % of η_p. Bins differ only through their κ
        // histories, i.e. the feedback of the shared-noise stress fluctuations on u, which the
        // quadratic wall-velocity extension passes into the near-wall κ (measured 2026-12-15,
        // quick tier: max spread 6.9e-3 = 0.29 % of η_p = 2.4); a bin left out of the update or
        // a stale κ gives O(10 %). (Was 2 × the Newtonian κ error of the same run.)
        let tol_s = 4.0 * r.spread_se + SPH_UNIFORMITY_REL * (1.0 - beta) * m.c_true();
        out.checks.push(Check::abs(
            "SPH Hookean M=3 dumbbell Wi=0.05: max_bins |tau_p,xy - tau_p,xy(mid)|",
            r.spread,
            0.0,
            tol_s,
        ));
        heads.push(format!(
            "SPH Hookean M=3 dumbbell Wi=0.05: wall {:.4}/{:.4} ± {:.4} vs {:.4} ({:.1} s)",
            r.wall_vr[0], r.wall_vr[1], r.wall_se[0], expected, r.seconds
        ));
        out.tables.push(table(
            "steady_couette_sph_profile",
            vec![
                col("y [L]", r.y.clone()),
                col("tau_p_xy [eta0 U/L]", r.tau.clone()),
            ],
        ));
    }
    out.tables.push(table(
        "steady_couette_wall_stress",
        vec![
            col("run", rows[0].clone()),
            col("beads M", rows[1].clone()),
            col("b (inf = Hookean)", rows[2].clone()),
            col("scale (0 dumbbell, 1 zero_shear)", rows[3].clone()),
            col("C_true", rows[4].clone()),
            col("C_used", rows[5].clone()),
            col("expected wall stress [eta0 U/L]", rows[6].clone()),
            col("wall stress VR [eta0 U/L]", rows[7].clone()),
            col("SE VR [eta0 U/L]", rows[8].clone()),
            col("wall stress raw [eta0 U/L]", rows[9].clone()),
            col("SE raw [eta0 U/L]", rows[10].clone()),
            col("tau spread [eta0 U/L]", rows[11].clone()),
            col("wall time [s]", rows[12].clone()),
        ],
    ));
    out.figures.push(figure(
        "steady_couette_wall_stress",
        "Steady Couette wall shear stress at Wi = 0.02 (1-D, variance-reduced, ±2 SE) vs beta + (1-beta) C_true/C_used",
        "run index (see table)",
        "wall shear stress [eta0 U/L]",
        false,
        vec![
            points("1-D (VR)", rows[0].clone(), rows[7].clone(), rows[8].clone()),
            line("beta + (1-beta) C_true/C_used", rows[0].clone(), rows[6].clone()),
        ],
    ));
    out.headline = heads.join("; ");
    out
}
