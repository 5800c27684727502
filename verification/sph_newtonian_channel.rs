//! Newtonian start-up channel flows against the exact series (issue 3 acceptance; METHOD.md
//! §7.4–7.6 in the Newtonian limit).
//!
//! Reference: `chainsph::analytic::newtonian` (Fourier series derived and unit-tested there
//! against the PDE; independent of the SPH code). Units of METHOD.md §1.4: `ρ₀ = Re`, `η = 1`,
//! `U = 1`, height 1. The SPH profile is the mean `v_x` of the fluid particles in each of the
//! `N_y` layer bins (one bin per particle row), compared with the series at the bin centre
//! (where the particles of the row sit, up to the small `y` drift of a weakly compressible
//! flow). The error is the maximum over all bins, in units of `U`.
//!
//! Issue thresholds at 40 particles across: `≤ 2 %` of `U` during the transient, `≤ 1 %` at
//! steady state, `|ρ/ρ₀ − 1| ≤ 1 %` throughout, spatial order `≥ 1.5`. The measured errors
//! (printed) are ~0.1 % or less, so the thresholds leave a margin for platform round-off but
//! catch any real defect: a wrong viscosity, wall treatment or time step shows at the percent
//! level (e.g. Morris's `β_max = 1.5` gives 2 % steady Poiseuille error at 40 across).
//!
//! Choice of `Re`: steps to steady state do not depend on `Re` when the viscous limit
//! `Δt = 0.125 h² Re` binds (the transient lasts `≈ Re`), so `Re = 1` (the METHOD.md range
//! 0.1–1) costs ~19 000 steps to `t = 1.5` (steady to `3·10⁻⁷`). `Re = 10` adds a case whose
//! whole sampled interval `t ≤ 1` is transient and where the CFL limit binds.

use chainsph::analytic::newtonian::{
    couette_steady_velocity, couette_velocity, poiseuille_steady_velocity, poiseuille_velocity,
};
use chainsph::sph::{ChannelConfig, ChannelKind, ChannelSim, Kernel};
use chainsph::stats::loglog_fit;

/// Issue 3 thresholds.
const TRANSIENT_TOL: f64 = 0.02;
const STEADY_TOL: f64 = 0.01;
const DENSITY_TOL: f64 = 0.01;
const MIN_ORDER: f64 = 1.5;

/// The sampled times of the issue.
const TIMES: [f64; 5] = [0.05, 0.1, 0.2, 0.5, 1.0];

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

/// Max over bins of `|u_SPH − u_ref|`.
fn profile_error(sim: &ChannelSim, reference: impl Fn(f64) -> f64) -> f64 {
    sim.profile(sim.default_bins())
        .iter()
        .map(|r| {
            assert!(r.count > 0, "empty bin at y = {}", r.y);
            (r.u - reference(r.y)).abs()
        })
        .fold(0.0, f64::max)
}

/// Advance to `t`, checking the density deviation every 20 steps; returns the largest seen.
fn advance_tracking_density(sim: &mut ChannelSim, t: f64) -> f64 {
    let mut dev: f64 = 0.0;
    while sim.time() < t - 1e-12 {
        let next = (sim.time() + 20.0 * sim.dt()).min(t);
        sim.advance_to(next).expect("stable run");
        dev = dev.max(sim.max_density_deviation());
    }
    dev
}

/// Run a start-up, compare at `times` with the series, and optionally at `t_steady` with the
/// steady profile. Returns `(errors at times, steady error, max density deviation)`.
fn startup(cfg: &ChannelConfig, times: &[f64], t_steady: Option<f64>) -> (Vec<f64>, f64, f64) {
    let mut sim = ChannelSim::new(cfg).expect("channel");
    let (kind, re) = (cfg.kind, cfg.re);
    let mut dev: f64 = 0.0;
    let mut errors = Vec::new();
    for &t in times {
        dev = dev.max(advance_tracking_density(&mut sim, t));
        assert!((sim.time() - t).abs() < 1e-6 * sim.dt());
        errors.push(profile_error(&sim, |y| exact(kind, y, t, re)));
    }
    let mut err_steady = f64::NAN;
    if let Some(ts) = t_steady {
        dev = dev.max(advance_tracking_density(&mut sim, ts));
        err_steady = profile_error(&sim, |y| steady(kind, y));
    }
    println!(
        "{:?} Re={} N_y={} {:?}: dt={:.3e} ({} limit), {} steps; errors at t={:?}: {:?}; steady: {:.3e}; max |ρ/ρ₀−1| = {:.2e}",
        kind,
        re,
        cfg.particles_across,
        cfg.kernel,
        sim.dt(),
        sim.limits().limiting(),
        sim.step_count(),
        times,
        errors.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>(),
        err_steady,
        dev
    );
    (errors, err_steady, dev)
}

fn check_startup(cfg: &ChannelConfig, t_steady: Option<f64>) {
    let (errors, err_steady, dev) = startup(cfg, &TIMES, t_steady);
    for (t, e) in TIMES.iter().zip(&errors) {
        assert!(
            *e <= TRANSIENT_TOL,
            "{:?} Re={} t={t}: error {e} > {TRANSIENT_TOL}",
            cfg.kind,
            cfg.re
        );
    }
    if t_steady.is_some() {
        assert!(
            err_steady <= STEADY_TOL,
            "{:?} Re={}: steady error {err_steady} > {STEADY_TOL}",
            cfg.kind,
            cfg.re
        );
    }
    assert!(
        dev <= DENSITY_TOL,
        "{:?} Re={}: density deviation {dev} > {DENSITY_TOL}",
        cfg.kind,
        cfg.re
    );
}

/// The solver shall reproduce start-up plane Couette flow (impulsive lid, `Re = 1`) at 40
/// particles across within 2 % of `U` at `t = 0.05 … 1` and within 1 % at steady state
/// (`t = 1.5`, slowest mode `< 3·10⁻⁷`), with `|ρ/ρ₀ − 1| ≤ 1 %`.
#[test]
fn couette_startup_40_across() {
    check_startup(&ChannelConfig::couette(1.0, 40), Some(1.5));
}

/// The solver shall reproduce start-up plane Poiseuille flow (body force `8/Re` from rest,
/// `Re = 1`) at 40 particles across within 2 % of `U` at `t = 0.05 … 1` and within 1 % of
/// `4y(1 − y)` at steady state (`t = 1.5`), with `|ρ/ρ₀ − 1| ≤ 1 %`.
#[test]
fn poiseuille_startup_40_across() {
    check_startup(&ChannelConfig::poiseuille(1.0, 40), Some(1.5));
}

/// The same thresholds at `Re = 10`, where all sampled times lie in the transient (the slowest
/// mode still has 37 % of its initial amplitude at `t = 1`) and the CFL limit sets `Δt`.
#[test]
fn transients_at_re_10() {
    check_startup(&ChannelConfig::couette(10.0, 40), None);
    check_startup(&ChannelConfig::poiseuille(10.0, 40), None);
}

/// Fit the observed order `p` of `error ∝ Δx^p` and print it with its 95 % confidence interval.
fn fitted_order(label: &str, ny: &[usize], errors: &[f64]) -> f64 {
    let dx: Vec<f64> = ny.iter().map(|&n| 1.0 / n as f64).collect();
    let fit = loglog_fit(&dx, errors);
    let (lo, hi) = fit.slope_ci(0.95);
    println!("{label}: N_y = {ny:?}, errors = {errors:?}, order = {:.2} ± {:.2} (95 % CI [{lo:.2}, {hi:.2}])", fit.slope, fit.slope_se);
    assert!(fit.slope.is_finite(), "{label}: fit failed");
    fit.slope
}

/// The solver shall converge in space at order `≥ 1.5`: the maximum bin error at a fixed
/// early time (Couette `t = 0.05`, Poiseuille `t = 0.1`, `Re = 1`, where the error is well above
/// the `≈ 1e-4` floor set by the lattice-sum error of the kernel) fitted over `N_y = 10, 20, 40`
/// by least squares in log–log. One definition with the report: the verification case
/// `sph_newtonian_convergence` (src/verify/sph_cases.rs).
#[test]
fn spatial_convergence() {
    chainsph::verify::assert_case("sph_newtonian_convergence");
}

/// Full tier: 80 particles across for both flows to steady state (same thresholds), the
/// four-resolution Poiseuille convergence study, and the Wendland C2 kernel at 40 across.
#[test]
#[ignore = "full tier: ~4x the steps of the 40-across runs on 4x the particles (about 2 min on 2 cores)"]
fn full_tier() {
    check_startup(&ChannelConfig::couette(1.0, 80), Some(1.5));
    check_startup(&ChannelConfig::poiseuille(1.0, 80), Some(1.5));
    for kind in [ChannelKind::Couette, ChannelKind::Poiseuille] {
        let cfg = ChannelConfig {
            kind,
            kernel: Kernel::WendlandC2,
            ..ChannelConfig::couette(1.0, 40)
        };
        check_startup(&cfg, Some(1.5));
    }
    let ny = [10, 20, 40, 80];
    let errors: Vec<f64> = ny
        .iter()
        .map(|&n| startup(&ChannelConfig::poiseuille(1.0, n), &[0.1], None).0[0])
        .collect();
    let order = fitted_order("Poiseuille t=0.1 (full tier)", &ny, &errors);
    assert!(order >= MIN_ORDER, "order {order} < {MIN_ORDER}");
}
