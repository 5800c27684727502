//! The polymer force next to the walls (METHOD.md §4.6): with a prescribed polymer stress
//! `τ_p(y)` on the particle lattice at rest (no noise), the symmetric SPH divergence on every
//! fluid row must equal `∂τ/∂y`. The wall particles' `τ_p` comes from the configured wall rule.
//!
//! * uniform `τ_p`: zero force to round-off;
//! * linear `τ_xy = a + b y`, `τ_yy = c + d y`: within 1 % of `|b|`, `|d|` on every row, at 20
//!   and 40 across, both kernels;
//! * quadratic `τ_xy = (y − ½)²`: the worst near-wall error falls at order ≥ 1 with `Δx`;
//! * the old mirror rule fails the linear check (first row ≈ 0.46 b with the quintic), so
//!   the check can fail.

use chainsph::sph::channel::BackgroundPressure;
use chainsph::sph::equations::{compute_rates, Rates};
use chainsph::sph::walls::WallTauRule;
use chainsph::sph::{ChannelConfig, ChannelSim, Kernel};

/// `(y, ρ a_x − f_x ρ, ρ a_y)` per fluid particle for the stress `tau(y) = (xx, xy, yy)`.
fn forces(
    kernel: Kernel,
    across: usize,
    rule: WallTauRule,
    exact_walls: bool,
    tau: impl Fn(f64) -> [f64; 3],
) -> Vec<(f64, f64, f64)> {
    let mut cfg = ChannelConfig::poiseuille(1.0, across);
    cfg.kernel = kernel;
    cfg.wall_tau = rule;
    cfg.background_pressure = BackgroundPressure::Fixed(0.0);
    let g = cfg.body_force();
    let mut sim = ChannelSim::new(&cfg).expect("channel");
    let n = sim.fluid_count();
    let y: Vec<f64> = sim.particles().y()[..n].to_vec();
    {
        let t = sim.tau_mut();
        for (i, &yi) in y.iter().enumerate() {
            let v = tau(yi);
            t.xx[i] = v[0];
            t.xy[i] = v[1];
            t.yy[i] = v[2];
        }
    }
    sim.sync_wall_tau().expect("wall tau");
    if exact_walls {
        // Reference: the exact τ(y) at the wall particles too.
        let p = sim.particles_mut();
        let yw: Vec<f64> = p.y().to_vec();
        let (xx, xy, yy) = p.tau_mut();
        for i in n..yw.len() {
            let v = tau(yw[i]);
            xx[i] = v[0];
            xy[i] = v[1];
            yy[i] = v[2];
        }
    }
    let sys = sim.system();
    let mut r = Rates::new();
    compute_rates(
        sys.particles(),
        sys.neighbors(),
        sys.walls(),
        sys.params(),
        None,
        &mut r,
    );
    let rho = sys.particles().rho();
    (0..n)
        .map(|i| (y[i], rho[i] * (r.rows[i].ax - g), rho[i] * r.rows[i].ay))
        .collect()
}

const KERNELS: [Kernel; 2] = [Kernel::Quintic, Kernel::WendlandC2];

#[test]
fn uniform_stress_gives_no_force() {
    for k in KERNELS {
        for n in [20, 40] {
            for (i, &(y, fx, fy)) in
                forces(k, n, WallTauRule::Extrapolate, false, |_| [5.0, 0.7, -0.3])
                    .iter()
                    .enumerate()
            {
                // Round-off of sums of ~100 terms of size |τ| |∇W| ~ 5·n².
                let tol = 1e-11 * (n * n) as f64;
                assert!(
                    fx.abs() < tol && fy.abs() < tol,
                    "{k:?} {n} across, particle {i} at y = {y}: force ({fx:e}, {fy:e})"
                );
            }
        }
    }
}

/// Worst relative error of the linear profile's force over all fluid particles.
fn linear_error(k: Kernel, n: usize, rule: WallTauRule) -> (f64, f64) {
    let (b, d) = (0.8, -0.5);
    let f = forces(k, n, rule, false, |y| {
        [2.0 + 3.0 * y, 0.3 + b * y, 1.0 + d * y]
    });
    let mut worst: (f64, f64) = (0.0, 0.0);
    for &(y, fx, fy) in &f {
        let e = ((fx - b).abs() / b.abs()).max((fy - d).abs() / d.abs());
        if e > worst.0 {
            worst = (e, y);
        }
    }
    worst
}

#[test]
fn linear_stress_gives_its_gradient_on_every_row() {
    for k in KERNELS {
        for n in [20, 40] {
            let (e, y) = linear_error(k, n, WallTauRule::Extrapolate);
            eprintln!("{k:?} {n} across: extrapolation, worst relative error {e:.3e} at y = {y}");
            assert!(
                e < 0.01,
                "{k:?} {n} across: worst relative force error {e:.4} at y = {y}"
            );
        }
    }
}

/// The zero-normal-gradient mirror rule loses about half the force on the first row (METHOD.md
/// §4.6): the linear check above would fail for it.
#[test]
fn mirror_rule_fails_the_linear_check() {
    for k in KERNELS {
        let (e, y) = linear_error(k, 20, WallTauRule::Mirror);
        eprintln!("{k:?} 20 across: mirror rule, worst relative error {e:.3e} at y = {y}");
        assert!(e > 0.1, "{k:?}: mirror rule error only {e:.4} (at y = {y})");
    }
}

/// Quadratic `τ_xy = (y − ½)²` over the three fluid rows next to each wall, at 20, 40, 80
/// across: the part of the force error due to the wall rule (the force with the rule minus
/// the force with the exact `τ(y)` at the wall particles) must fall at order ≥ 1 between
/// successive resolutions (a rule that is wrong at first order does not converge there at
/// all). The total error is reported too: with the Wendland C2 kernel (`h = 1.5Δx`) it also
/// holds the interior lattice-sum error, a resolution-independent ≈ 0.4 % of `∂τ/∂y`, which
/// flattens its apparent order to 0.9 (measured 2026-12-15: total 0.0786, 0.0406, 0.0216;
/// quintic 0.0618, 0.0305, 0.0149).
#[test]
fn quadratic_stress_converges_near_the_walls() {
    let quad = |y: f64| [0.0, (y - 0.5) * (y - 0.5), 0.0];
    for k in KERNELS {
        let (mut rule_errs, mut total_errs) = (vec![], vec![]);
        for n in [20usize, 40, 80] {
            let dx = 1.0 / n as f64;
            let f = forces(k, n, WallTauRule::Extrapolate, false, quad);
            let fe = forces(k, n, WallTauRule::Extrapolate, true, quad);
            let near = |y: f64| y < 3.0 * dx || y > 1.0 - 3.0 * dx;
            let (mut er, mut et) = (0.0f64, 0.0f64);
            for (a, b) in f.iter().zip(&fe) {
                if near(a.0) {
                    er = er.max((a.1 - b.1).abs());
                    et = et.max((a.1 - (2.0 * a.0 - 1.0)).abs());
                }
            }
            rule_errs.push(er);
            total_errs.push(et);
        }
        eprintln!("{k:?}: wall-rule errors {rule_errs:?}, total {total_errs:?}");
        for w in rule_errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            // Exactly first order (the fit's curvature error at the wall particles is
            // O(Δx²), the divergence divides by Δx): measured ratio 2.000; 0.99 allows round-off.
            assert!(
                order >= 0.99,
                "{k:?}: near-wall wall-rule errors {rule_errs:?}, observed order {order:.3}"
            );
        }
        // The total error converges too (order > 0.8 with the lattice-sum floor).
        for w in total_errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                order >= 0.8,
                "{k:?}: near-wall total errors {total_errs:?}, observed order {order:.3}"
            );
        }
    }
}
