//! Implicit solvent viscosity (`chainsph::sph::implicit`, issue 31 item 2) on Newtonian
//! start-up channel flows against the exact series.

use chainsph::analytic::newtonian::{
    couette_steady_velocity, couette_velocity, poiseuille_steady_velocity, poiseuille_velocity,
};
use chainsph::sph::{ChannelConfig, ChannelKind, ChannelSim, Viscosity};
use std::time::Instant;

fn exact(kind: ChannelKind, y: f64, t: f64, re: f64) -> f64 {
    match kind {
        ChannelKind::Couette => couette_velocity(y, t, re),
        ChannelKind::Poiseuille => poiseuille_velocity(y, t, re),
    }
}

fn steady(kind: ChannelKind, y: f64) -> f64 {
    match kind {
        ChannelKind::Couette => couette_steady_velocity(y),
        ChannelKind::Poiseuille => poiseuille_steady_velocity(y),
    }
}

fn bin_u(sim: &ChannelSim) -> Vec<f64> {
    sim.profile(sim.default_bins())
        .iter()
        .map(|r| r.u)
        .collect()
}

fn max_err(sim: &ChannelSim, f: impl Fn(f64) -> f64) -> f64 {
    sim.profile(sim.default_bins())
        .iter()
        .map(|r| (r.u - f(r.y)).abs())
        .fold(0.0, f64::max)
}

fn cfg(
    kind: ChannelKind,
    re: f64,
    n: usize,
    viscosity: Viscosity,
    dt: Option<f64>,
) -> ChannelConfig {
    ChannelConfig {
        kind,
        viscosity,
        dt,
        ..ChannelConfig::couette(re, n)
    }
}

/// Thresholds of `verification/sph_newtonian_channel.rs` (issue 3): transient, steady,
/// density.
const TRANSIENT_TOL: f64 = 0.02;
const STEADY_TOL: f64 = 0.01;
const DENSITY_TOL: f64 = 0.01;

/// The sampled times of the Re = 1 series scaled by Re (the diffusive time is Re L²/η₀).
const TIMES_OVER_RE: [f64; 5] = [0.05, 0.1, 0.2, 0.5, 1.0];

/// Run a start-up at `re`, `n` across with the implicit viscosity at the stable step (the CFL
/// limit); returns (errors at the times, steady error at `1.5 Re`, max density deviation,
/// iterations per step).
fn implicit_startup(kind: ChannelKind, re: f64, n: usize) -> (Vec<f64>, f64, f64, f64) {
    let mut sim = ChannelSim::new(&cfg(kind, re, n, Viscosity::implicit(), None)).unwrap();
    assert_eq!(sim.limits().limiting(), "CFL");
    assert!(sim.dt() > 8.0 * sim.limits().viscous);
    let mut errs = vec![];
    let mut dev: f64 = 0.0;
    for t in TIMES_OVER_RE.iter().map(|t| t * re) {
        while sim.time() < t - 1e-12 {
            let next = (sim.time() + 20.0 * sim.dt()).min(t);
            sim.advance_to(next).expect("stable run");
            dev = dev.max(sim.max_density_deviation());
        }
        errs.push(max_err(&sim, |y| exact(kind, y, t, re)));
    }
    sim.advance_to(1.5 * re).unwrap();
    dev = dev.max(sim.max_density_deviation());
    let es = max_err(&sim, |y| steady(kind, y));
    let st = sim.system().viscous_solve_stats();
    let per_step = st.iterations as f64 / st.solves as f64;
    println!(
        "{kind:?} Re={re} N_y={n} implicit: dt={:.3e} ({} limit; explicit viscous limit {:.3e}), {} steps, {per_step:.2} iterations/step (max {}); errors at t={:?}: {:?}; steady {es:.3e}; max |ρ/ρ₀−1| = {dev:.2e}",
        sim.dt(),
        sim.limits().limiting(),
        sim.limits().viscous,
        sim.step_count(),
        st.max_iterations,
        TIMES_OVER_RE.map(|t| t * re),
        errs.iter().map(|e| format!("{e:.3e}")).collect::<Vec<_>>(),
    );
    (errs, es, dev, per_step)
}

/// The implicit solvent viscosity shall reproduce start-up Couette and Poiseuille flow at
/// `Re = 0.1`, 40 across, at the CFL step (25× / 9× the explicit viscous limit) within the
/// issue-3 thresholds (2 % of U in the transient, 1 % steady, `|ρ/ρ₀ − 1| ≤ 1 %`) and within
/// committed ceilings: 1.3× the errors measured 2026-12-24 (Couette 5.27e-3, 2.64e-3,
/// 1.61e-3, 2.28e-4, 2.79e-5, steady 2.93e-5; Poiseuille 1.24e-3, 1.73e-3, 1.61e-3, 7.48e-4,
/// 9.88e-5, steady 1.44e-4 at t/Re = 0.05, 0.1, 0.2, 0.5, 1, 1.5). The transient errors are
/// the first-order time error of backward Euler at this step (`temporal_order_is_one`; the
/// explicit run's are 3.9e-4 … 2.4e-5); the steady errors equal the explicit run's (2.93e-5,
/// 1.43e-4): backward Euler has the same fixed point.
#[test]
fn startup_re_0_1_at_the_cfl_step() {
    let ceilings = [
        (
            ChannelKind::Couette,
            [6.9e-3, 3.4e-3, 2.1e-3, 3.0e-4, 3.6e-5],
            3.8e-5,
        ),
        (
            ChannelKind::Poiseuille,
            [1.6e-3, 2.2e-3, 2.1e-3, 9.7e-4, 1.3e-4],
            1.9e-4,
        ),
    ];
    for (kind, transient, steady_ceiling) in ceilings {
        let (errs, es, dev, per_step) = implicit_startup(kind, 0.1, 40);
        for (i, (e, c)) in errs.iter().zip(transient).enumerate() {
            assert!(
                *e <= TRANSIENT_TOL && *e <= c,
                "{kind:?} t/Re = {}: error {e} above {} (committed ceiling {c})",
                TIMES_OVER_RE[i],
                TRANSIENT_TOL
            );
        }
        assert!(
            es <= STEADY_TOL && es <= steady_ceiling,
            "{kind:?}: steady error {es} above {STEADY_TOL} (ceiling {steady_ceiling})"
        );
        assert!(dev <= DENSITY_TOL, "{kind:?}: density deviation {dev}");
        // Measured 7.7 (Couette) and 9.1 (Poiseuille) iterations per step.
        assert!(per_step <= 20.0, "{kind:?}: {per_step} iterations per step");
    }
}

/// Backward Euler is first order in time: at `Re = 0.1`, 20 across, the max bin difference
/// of the start-up Couette profile at `t = 0.01` from a run at `Δt_CFL/32` (all with
/// tolerance 1e-12), for `Δt = Δt_CFL, Δt_CFL/2, Δt_CFL/4`, fits an order in `[0.9, 1.25]`
/// (least squares in log–log). Measured 2026-12-24 against `Δt_CFL/64`: 5.46e-3, 2.70e-3,
/// 1.31e-3, 6.10e-4 at `Δt_CFL/1, /2, /4, /8`, i.e. successive ratios 2.03, 2.06, 2.14
/// (the drift above 2 is the reference's own `Δt/64` error; removing it gives 2.00 ± 0.01),
/// order 1.04 over the first three. The bound admits that reference bias with a margin
/// and refuses zeroth (an inconsistent operator) and second order (a different scheme).
/// The error at `Δt_CFL` is held by a committed ceiling, 1.3× its measurement.
#[test]
fn temporal_order_is_one() {
    let (re, n, t) = (0.1, 20, 0.01);
    let tight = Viscosity::Implicit {
        tolerance: 1e-12,
        max_iterations: 500,
    };
    let kind = ChannelKind::Couette;
    let dtc = ChannelSim::new(&cfg(kind, re, n, tight, None))
        .unwrap()
        .dt();
    let run = |dt: f64| {
        let mut s = ChannelSim::new(&cfg(kind, re, n, tight, Some(dt))).unwrap();
        s.advance_to(t).unwrap();
        bin_u(&s)
    };
    let reference = run(dtc / 32.0);
    let steps = [1.0, 2.0, 4.0];
    let diffs: Vec<f64> = steps
        .iter()
        .map(|k| {
            run(dtc / k)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let dts: Vec<f64> = steps.iter().map(|k| dtc / k).collect();
    let fit = chainsph::stats::loglog_fit(&dts, &diffs);
    println!(
        "temporal order: dt = {dts:?}, max differences from dt/32 = {diffs:?}, order {:.3}",
        fit.slope
    );
    assert!(
        (0.9..=1.25).contains(&fit.slope),
        "temporal order {} outside [0.9, 1.25]",
        fit.slope
    );
    assert!(
        diffs[0] <= 7.0e-3,
        "time error at the CFL step {}",
        diffs[0]
    );
}

/// Wall time to the same simulated time, explicit vs implicit (run with RAYON_NUM_THREADS).
#[test]
#[ignore = "measurement"]
fn measure_cost() {
    let re = 0.1;
    let t = 0.05;
    let kind = ChannelKind::Poiseuille;
    let ns: Vec<usize> = std::env::var("MEASURE_N")
        .map(|s| s.split(',').map(|x| x.parse().unwrap()).collect())
        .unwrap_or(vec![40, 80]);
    for n in ns {
        for (label, v) in [
            ("explicit", Viscosity::Explicit),
            ("implicit", Viscosity::implicit()),
        ] {
            let mut sim = ChannelSim::new(&cfg(kind, re, n, v, None)).unwrap();
            let t0 = Instant::now();
            sim.advance_to(t).unwrap();
            let wall = t0.elapsed().as_secs_f64();
            let st = sim.system().viscous_solve_stats();
            println!(
                "{kind:?} Re={re} n={n} ({} fluid) {label}: threads {}, dt={:.3e} ({}), steps {}, wall {:.2} s ({:.3} ms/step), it/step {:.2} (max {}), applications/step {:.2}; max error vs series at t={t}: {:.3e}",
                sim.fluid_count(),
                rayon::current_num_threads(),
                sim.dt(),
                sim.limits().limiting(),
                sim.step_count(),
                wall,
                1e3 * wall / sim.step_count() as f64,
                st.iterations as f64 / st.solves.max(1) as f64,
                st.max_iterations,
                st.applications as f64 / st.solves.max(1) as f64,
                max_err(&sim, |y| exact(kind, y, t, re)),
            );
        }
    }
}
