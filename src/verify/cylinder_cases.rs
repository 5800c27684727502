//! Verification of the confined cylinder (`crate::sph::cylinder`): the Newtonian drag
//! against the committed finite-element reference, the lift, the flow-rate controller, the
//! fore–aft symmetry of the creeping flow and the density band.
//!
//! Reference: `reference_data/cylinder/` (scikit-fem Taylor–Hood, periodic cell L = 15 R,
//! blockage 0.5, Re = 0.1: `K_volume + G·A_cyl` = 132.35966 ± 8·10⁻⁵, the isolated cylinder's
//! 132.35965; the creeping-flow benchmark 132.36 of Alves et al. 2001).

use super::{Case, CaseOutcome, Check, Table, Tier};
use crate::sph::cylinder::{CylinderConfig, CylinderSim, CYLINDER};

/// The finite-element drag at Re = 0.1, L = 15 R, blockage 0.5 (extrapolated, `K + G A_cyl`).
pub const FEM_DRAG_RE01: f64 = 132.35966;

/// Committed ceiling on |K_SPH/K_FEM − 1| at 10 particles per radius (quick tier): 2× the
/// −7.3·10⁻³ measured 2026-12-24 (Re = 0.1, c = 257 U, shifting A = 20, controller
/// (3, 0.16 R/U), K averaged over t ∈ [0.5, 1] R/U; within the window K moves by ±0.8 as the
/// controller settles).
pub const DRAG_CEILING_10: f64 = 0.015;

/// Ceiling on |lift|/K (the 0.5 %).
pub const LIFT_CEILING: f64 = 5e-3;

/// Ceiling on |Ū − U| averaged over the window (controller hold at 10 per radius).
pub const MEAN_VELOCITY_CEILING: f64 = 0.02;

/// Ceiling on the largest fluid |ρ/ρ₀ − 1| over the window.
pub const DENSITY_CEILING: f64 = 0.012;

/// Ceiling on the fore–aft asymmetry of the centreline speed, max over s ∈ [1.2, 3] R of
/// |u(x_c − s) − u(x_c + s)|/U (zero for Stokes flow; measured 7.2·10⁻² at t = 1).
pub const SYMMETRY_CEILING: f64 = 0.09;

/// Shepard interpolation of `v_x` of the fluid at `(x, y)` (minimum image in `x`).
fn centreline_u(sim: &CylinderSim, x: f64, y: f64) -> f64 {
    let sys = sim.system();
    let p = sys.particles();
    let k = sys.kernel();
    let lx = sys.lx();
    let (mut sw, mut su) = (0.0, 0.0);
    for a in 0..p.fluid_count() {
        let mut dx = p.x()[a] - x;
        dx -= lx * (dx / lx).round();
        let dy = p.y()[a] - y;
        let r = (dx * dx + dy * dy).sqrt();
        if r < k.radius {
            let w = k.value(r) * p.mass()[a] / p.rho()[a];
            sw += w;
            su += w * p.vx()[a];
        }
    }
    su / sw
}

fn newtonian(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (t_end, from) = match tier {
        Tier::Quick => (1.0, 0.5),
        Tier::Full => (2.0, 1.0),
    };
    let cfg = CylinderConfig {
        particles_per_radius: 10,
        ..CylinderConfig::default()
    };
    let mut sim = match CylinderSim::new(&cfg) {
        Ok(s) => s,
        Err(e) => {
            out.headline = format!("set-up failed: {e}");
            return out;
        }
    };
    let every = 0.05;
    let mut next = from;
    let mut rows = Vec::new();
    let mut max_rho: f64 = 0.0;
    while sim.time() < t_end - 1e-9 {
        if let Err(e) = sim.step() {
            out.headline = format!("run failed at t = {:.4}: {e}", sim.time());
            return out;
        }
        if sim.time() >= next - 1e-12 {
            next += every;
            match sim.forces() {
                Ok(f) => rows.push(vec![
                    sim.time(),
                    f.drag,
                    f.lift,
                    f.mean_velocity,
                    f.body_force,
                ]),
                Err(e) => {
                    out.headline = format!("forces failed: {e}");
                    return out;
                }
            }
            max_rho = max_rho.max(sim.max_density_deviation());
        }
    }
    let n = rows.len().max(1) as f64;
    let mean = |k: usize| rows.iter().map(|r| r[k]).sum::<f64>() / n;
    let (k, lift, u) = (mean(1), mean(2), mean(3));
    let max_lift = rows.iter().map(|r| r[2].abs()).fold(0.0, f64::max);
    // fore–aft symmetry of the centreline speed
    let shape = *sim.system().walls().shape(CYLINDER);
    let crate::geometry::Shape::Circle(c) = shape else {
        out.headline = "the cylinder boundary is not a circle".into();
        return out;
    };
    let [xc, yc] = c.centre;
    let mut asym: f64 = 0.0;
    for i in 0..=18 {
        let s = 1.2 + 0.1 * i as f64;
        let d = (centreline_u(&sim, xc - s, yc) - centreline_u(&sim, xc + s, yc)).abs();
        asym = asym.max(d);
    }
    out.checks.push(Check::abs(
        "drag K relative error vs FEM (10/R)",
        k / FEM_DRAG_RE01 - 1.0,
        0.0,
        DRAG_CEILING_10,
    ));
    out.checks.push(Check::at_most(
        "max |lift|/K",
        max_lift / k.abs(),
        0.0,
        LIFT_CEILING,
    ));
    out.checks.push(Check::abs(
        "mean velocity - U",
        u - 1.0,
        0.0,
        MEAN_VELOCITY_CEILING,
    ));
    out.checks.push(Check::at_most(
        "max |rho/rho0 - 1|",
        max_rho,
        0.0,
        DENSITY_CEILING,
    ));
    out.checks.push(Check::at_most(
        "fore-aft asymmetry of centreline u (U)",
        asym,
        0.0,
        SYMMETRY_CEILING,
    ));
    out.tables.push(Table {
        name: "cylinder_newtonian_history".into(),
        header: [
            "t (R/U)",
            "drag K",
            "lift",
            "mean_velocity (U)",
            "body_force (eta0 U/R^2)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    });
    out.headline = format!(
        "K = {k:.3} at 10/R ({:+.2} % vs FEM {FEM_DRAG_RE01}), mean lift {lift:.1e}, U = {u:.4}, fore-aft asymmetry {asym:.3e} U",
        100.0 * (k / FEM_DRAG_RE01 - 1.0)
    );
    out
}

/// The cylinder cases.
pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "cylinder_newtonian",
        requirement: "Newtonian creeping flow (Re = 0.1) past the confined cylinder (blockage 0.5, periodic cell 15 R) at 10 particles per radius shall give the drag coefficient K = (F_x + G A_cyl)/(eta0 U) within a committed ceiling of the finite-element reference, a lift below 0.5 % of K, the mean velocity held by the controller, the density within its band and a fore-aft symmetric centreline speed.",
        reference: "reference_data/cylinder (scikit-fem Taylor-Hood P2-P1, 4 meshes, Richardson-extrapolated): K + G A_cyl = 132.35966 +- 8e-5 for the periodic cell L = 15 R at Re = 0.1, equal to the isolated cylinder's 132.35965 (benchmark 132.36, Alves et al. 2001). Exact flow: no lift, fore-aft symmetric (Stokes reversibility).",
        tolerance: "Quick tier: 10 particles per radius, t = 1 R/U, averages over t in [0.5, 1]. Committed ceilings from the values measured 2026-12-24 (Re = 0.1, c = 257 U, particle shifting A = 20, controller (3, 0.16 R/U)): K -0.73 % from the FEM value (ceiling 1.5 %, 2x: K moves by +-0.8 within the window while the controller settles); |U_mean - U| 1.61e-2 (ceiling 2e-2); largest |rho/rho0 - 1| 0.93e-2 (ceiling 1.2e-2); fore-aft asymmetry of the centreline speed over s in [1.2, 3] R 7.2e-2 U (ceiling 9e-2; the Stokes flow is symmetric); lift 0.5 % of K (the issue's bound; measured 1e-12). A mean velocity computed over the fluid area instead of the cell (the controller holding a 5.5 % wrong U) moves K by -5 %; a dropped pressure part of the force, by about -60 %. The resolution study (20 and 40 per radius) is not yet part of the case",
        run: newtonian,
    }]
}
