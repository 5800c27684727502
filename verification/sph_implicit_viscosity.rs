//! Implicit solvent viscosity (`chainsph::sph::implicit`, issue 31 item 2) on Newtonian
//! start-up channel flows against the exact series; the checks are the verification case
//! `sph_implicit_viscosity` (src/verify/sph_cases.rs), the cost measurement is run by hand
//! (`RAYON_NUM_THREADS=1 cargo test --release --test sph_implicit_viscosity -- --ignored
//! --nocapture measure_cost`).

use chainsph::analytic::newtonian::{couette_velocity, poiseuille_velocity};
use chainsph::sph::{ChannelConfig, ChannelKind, ChannelSim, Viscosity};
use std::time::Instant;

fn exact(kind: ChannelKind, y: f64, t: f64, re: f64) -> f64 {
    match kind {
        ChannelKind::Couette => couette_velocity(y, t, re),
        ChannelKind::Poiseuille => poiseuille_velocity(y, t, re),
    }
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

/// The implicit solvent viscosity shall reproduce start-up Couette and Poiseuille flow at
/// `Re = 0.1`, 40 across, at the CFL step within committed ceilings (1.3× the 2026-12-24
/// measurement) and the issue-3 thresholds, with at most 20 Krylov iterations per step, and
/// be first order in time. One definition with the report: the verification case
/// `sph_implicit_viscosity` (src/verify/sph_cases.rs, where the constants are justified).
#[test]
fn implicit_viscosity_case() {
    chainsph::verify::assert_case("sph_implicit_viscosity");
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
            // The smaller wall time of two runs (the machine is shared).
            let mut wall = f64::INFINITY;
            let mut sim = ChannelSim::new(&cfg(kind, re, n, v, None)).unwrap();
            for _ in 0..2 {
                sim = ChannelSim::new(&cfg(kind, re, n, v, None)).unwrap();
                let t0 = Instant::now();
                sim.advance_to(t).unwrap();
                wall = wall.min(t0.elapsed().as_secs_f64());
            }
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
