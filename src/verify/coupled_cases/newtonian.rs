//! Fixed-threshold Newtonian channel flows through the scene parser (issue 10, item 3).
//!
//! Each run is a scene text a user would write (`Spec::text` → `scene::parse_scene` →
//! `ChannelRun`), for both channel solvers (`solver = "sph"` and `"channel_1d"`), start-up
//! Couette and Poiseuille at Re = 1, compared with the exact series of `analytic::newtonian`
//! (η₀ = 1: `Re u_t = u_yy + f`). Two variants per flow:
//!
//! * no `[polymer]` table (β = 1): checks the Newtonian viscous term (SPH: Morris; 1-D:
//!   the three-point Laplacian) and the body force f = 8;
//! * a Hookean polymer with vanishing G_p: `beta = 0.999999`, Wi = 1, so η_s = β η₀ must be
//!   what the solvent term receives (the η_s mapping) while τ_p = G_p × O(1) ≤ 1e-6 is
//!   negligible.
//!
//! The thresholds are committed constants (never computed from the run): the maximum over
//! the sample times of the largest velocity error over the profile points (1-D: nodes; SPH:
//! one bin per particle row), and the steady wall shear stress at t = 1. Why they catch a 3 %
//! viscosity error: with η → 1.03 η the exact solution becomes u(y, t; Re/1.03) (Couette) and
//! u(y, t; Re/1.03)/1.03 (Poiseuille); its distance from the series at the same points
//! ([`viscosity_signal`]) is deterministic, and the case checks that it is at least twice the
//! committed ceiling, so a mutated run's error (≥ signal − error ≥ signal − ceiling) exceeds
//! the ceiling. The Couette steady wall stress is η u_y = η (a 3 % error shows as 0.03 there,
//! where the Couette velocity is viscosity independent); the Poiseuille wall stress is fixed
//! by the force balance (f/2 = 4) and checks the body force.

use super::common::*;
use crate::run::channel::ChannelRun;
use crate::verify::{CaseOutcome, Check, Tier};

/// Reynolds number of all runs (the transient lasts ≈ Re).
const RE: f64 = 1.0;
/// Particles across (SPH) / cells (1-D).
const N: usize = 20;
/// Sample times (L/U): transient (t ≤ 0.4) and nearly steady (t = 1: e^{−π²} = 5e-5).
const TIMES: [f64; 5] = [0.05, 0.1, 0.2, 0.4, 1.0];
/// β of the vanishing-polymer variant.
const BETA_VANISHING: f64 = 0.999999;
/// Relative viscosity error whose detection the case demonstrates.
const VISC_ERR: f64 = 0.03;

/// Committed ceilings (max velocity error over TIMES and the profile points, U; steady wall
/// shear stress error at t = 1, η₀U/L) per (solver, flow), from a one-time measurement
/// (2026-12-15, this case's setting: Re = 1, 20 across, quintic kernel, default SPH dt; both
/// variants, 2 threads), set at ≈ 1.5–2× the measured value (see the case's tolerance text
/// for the measured numbers).
fn ceilings(solver: &str, kind: &str) -> (f64, f64) {
    match (solver, kind) {
        ("channel_1d", "couette") => (U_1D_COUETTE, WALL_1D_COUETTE),
        ("channel_1d", _) => (U_1D_POISEUILLE, WALL_1D_POISEUILLE),
        (_, "couette") => (U_SPH_COUETTE, WALL_SPH_COUETTE),
        _ => (U_SPH_POISEUILLE, WALL_SPH_POISEUILLE),
    }
}
// Measured 2026-12-15 (both variants identical to 3 digits): 1-D Couette u 1.22e-3, wall
// 1.04e-4; 1-D Poiseuille u 1.57e-4, wall 1.69e-4; SPH Couette u 9.10e-4, wall 1.34e-3; SPH
// Poiseuille u 4.71e-4, wall 4.9e-6 (with the quadratic wall-velocity extension in the Morris
// term; with Morris's per-pair linear extension they were 3.21e-3 and 0.159, the first rows
// then running 2–4 % fast, which the SPH Poiseuille ceilings now exclude). 3 % viscosity
// signal in u at the same points: Couette 7.1e-3, Poiseuille 2.9e-2; in the Couette steady wall
// stress 0.03.
const U_1D_COUETTE: f64 = 2.0e-3;
const WALL_1D_COUETTE: f64 = 2.0e-4;
const U_1D_POISEUILLE: f64 = 3.0e-4;
const WALL_1D_POISEUILLE: f64 = 3.0e-4;
const U_SPH_COUETTE: f64 = 2.0e-3;
const WALL_SPH_COUETTE: f64 = 2.5e-3;
const U_SPH_POISEUILLE: f64 = 1.0e-3;
const WALL_SPH_POISEUILLE: f64 = 1.0e-3;

/// Exact velocity with the viscosity multiplied by `visc` (η₀ = visc): `Re u_t = visc u_yy + f`
/// ⇔ `(Re/visc) u_t = u_yy + f/visc`.
pub fn series(kind: &str, y: f64, t: f64, visc: f64) -> f64 {
    match kind {
        "couette" => newtonian_velocity(kind, y, t, RE / visc),
        _ => newtonian_velocity(kind, y, t, RE / visc) / visc,
    }
}

/// Exact steady wall shear stress η u_y at (bottom, top): Couette (1, 1); Poiseuille (4, −4).
fn wall_exact(kind: &str) -> (f64, f64) {
    match kind {
        "couette" => (1.0, 1.0),
        _ => (4.0, -4.0),
    }
}

/// The profile points of a run at its current time: (y, u).
fn profile_points(run: &ChannelRun, f: &crate::run::channel::Frame) -> Vec<(f64, f64)> {
    match run {
        ChannelRun::OneD(c) => (1..c.n).map(|j| (j as f64 * c.dy, c.u[j])).collect(),
        ChannelRun::Sph { .. } => f.y.iter().copied().zip(f.u.iter().copied()).collect(),
    }
}

/// max over the points of |series(η × (1 + VISC_ERR)) − series(η)|: the error a 3 % viscosity
/// defect adds at these points.
pub fn viscosity_signal(kind: &str, points: &[(f64, f64, f64)]) -> f64 {
    points
        .iter()
        .map(|&(y, t, _)| (series(kind, y, t, 1.0 + VISC_ERR) - series(kind, y, t, 1.0)).abs())
        .fold(0.0, f64::max)
}

/// One run: (max velocity error, wall stress error at the last time, 3 % signal).
fn measure(spec: &Spec) -> (f64, f64, f64) {
    let kind = spec.kind;
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    let mut wall = (f64::NAN, f64::NAN);
    let mut spec = spec.clone();
    spec.t_end = *TIMES.last().expect("times");
    run_sampled(&spec, &TIMES, |run, sc, _| {
        let f = run.frame(sc, N);
        for (y, u) in profile_points(run, &f) {
            pts.push((y, f.t, u));
        }
        wall = f.wall;
    });
    let err = pts
        .iter()
        .map(|&(y, t, u)| (u - series(kind, y, t, 1.0)).abs())
        .fold(0.0, f64::max);
    let we = wall_exact(kind);
    let werr = (wall.0 - we.0).abs().max((wall.1 - we.1).abs());
    (err, werr, viscosity_signal(kind, &pts))
}

/// The case: both solvers × Couette/Poiseuille × (no polymer, vanishing polymer).
pub fn parser(_tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut heads = Vec::new();
    for (si, solver) in ["channel_1d", "sph"].into_iter().enumerate() {
        for (ki, kind) in ["couette", "poiseuille"].into_iter().enumerate() {
            let (u_tol, w_tol) = ceilings(solver, kind);
            let mut signal = 0.0f64;
            for poly in [false, true] {
                let spec = if poly {
                    let mut s = Spec::polymer(
                        kind,
                        solver,
                        N,
                        RE,
                        1.0,
                        BETA_VANISHING,
                        Model::hookean(2),
                        8,
                    );
                    s.seed = 11;
                    s
                } else {
                    Spec::newtonian(kind, solver, N, RE)
                };
                let (e, we, sig) = measure(&spec);
                signal = signal.max(sig);
                let lab = format!(
                    "{solver} {kind} {}",
                    if poly {
                        "beta=0.999999 polymer"
                    } else {
                        "no polymer"
                    }
                );
                out.checks.push(Check::abs(
                    format!("{lab}: max |u - series| over t <= 1 [U]"),
                    e,
                    0.0,
                    u_tol,
                ));
                out.checks.push(Check::abs(
                    format!("{lab}: steady wall shear stress error (t = 1)"),
                    we,
                    0.0,
                    w_tol,
                ));
                heads.push(format!("{lab}: u {e:.2e}, wall {we:.2e}"));
                rows.push(vec![si as f64, ki as f64, poly as u8 as f64, e, we, sig]);
            }
            // Sensitivity (deterministic): a 3 % viscosity error moves u by `signal` at the
            // sampled points; Couette's steady wall stress by 0.03.
            out.checks.push(Check::at_least(
                format!("{solver} {kind}: 3% viscosity signal in u / (2 x ceiling)"),
                signal / (2.0 * u_tol),
                1.0,
                0.0,
            ));
            heads.push(format!("{solver} {kind}: 3% viscosity signal {signal:.2e}"));
        }
    }
    out.tables.push(crate::verify::Table {
        name: "newtonian_parser_errors".into(),
        header: [
            "solver (0 channel_1d, 1 sph)",
            "flow (0 couette, 1 poiseuille)",
            "polymer (0 none, 1 beta = 0.999999)",
            "max_u_error [U]",
            "wall_stress_error_t1 [eta0 U/L]",
            "u_signal_of_3pct_viscosity [U]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    });
    out.headline = heads.join("; ");
    out
}
