//! Verification of the analytic reference solutions in `chainsph::analytic`
//! against numbers computed *outside* this code base:
//!
//! * METHOD.md §7.4 table and `reference_data/oldroyd_couette_series_tables.md`
//!   (start-up Couette, Oldroyd-B and Rouse M = 3; independent series code
//!   cross-checked by finite differences to ~1e-6);
//! * METHOD.md §7.5 table (Waters–King start-up Poiseuille centreline);
//! * METHOD.md §1.3 / §7.1 / §7.2 (Rouse spectrum, sums and start-up table).
//!
//! Every expected value below is a printed number from those documents or a
//! closed-form expression written out independently of the library code, so
//! each test can fail if the implementation is wrong.

use chainsph::analytic::oldroyd_couette::{OldroydCouette, WeightConvention};
use chainsph::analytic::rouse;
use chainsph::analytic::waters_king::WatersKing;
use nalgebra::Matrix3;
use std::time::Instant;

/// One printed row: t, u(0.25), u(0.5), u(0.75), τp(0.5), τ_wall(top).
type CouetteRow = [f64; 6];

/// METHOD.md §7.4, Re = 0.1, Wi = 1, β = 0.1 (E = 10), as printed.
const METHOD_7_4: [CouetteRow; 8] = [
    [0.05, 0.02452, 0.14941, 0.50983, 0.01654, 0.35464],
    [0.1, 0.14591, 0.38764, 0.71958, 0.06452, 0.30991],
    [0.2, 0.33052, 0.63093, 0.86244, 0.15732, 0.28987],
    [0.3, 0.34542, 0.63864, 0.85312, 0.23210, 0.31381],
    [0.5, 0.25207, 0.50297, 0.75238, 0.35410, 0.44094],
    [1.0, 0.25181, 0.50256, 0.75181, 0.56891, 0.66895],
    [2.0, 0.25000, 0.50000, 0.75000, 0.77820, 0.87819],
    [5.0, 0.25000, 0.50000, 0.75000, 0.89394, 0.99394],
];

/// Parses the markdown tables of `reference_data/oldroyd_couette_series_tables.md`:
/// returns (heading, rows) for every `###` section.
fn reference_tables() -> Vec<(String, Vec<CouetteRow>)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference_data/oldroyd_couette_series_tables.md"
    );
    let text = std::fs::read_to_string(path).expect("reference_data table file must exist");
    let mut out: Vec<(String, Vec<CouetteRow>)> = Vec::new();
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            out.push((h.to_string(), Vec::new()));
            continue;
        }
        let cells: Vec<&str> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(str::trim)
            .collect();
        if cells.len() != 6 {
            continue;
        }
        let nums: Option<Vec<f64>> = cells.iter().map(|c| c.parse::<f64>().ok()).collect();
        if let (Some(nums), Some(last)) = (nums, out.last_mut()) {
            let mut row = [0.0; 6];
            row.copy_from_slice(&nums);
            last.1.push(row);
        }
    }
    out
}

/// Compares every column of every row; returns the maximum absolute deviation.
fn check_couette(name: &str, flow: &OldroydCouette, rows: &[CouetteRow], tol: f64) -> f64 {
    let mut max_dev: f64 = 0.0;
    let mut failures = Vec::new();
    for row in rows {
        let s = flow.snapshot(row[0]);
        let got = [
            s.velocity(0.25),
            s.velocity(0.5),
            s.velocity(0.75),
            s.tau_p_xy(0.5),
            s.wall_shear_stress_top(),
        ];
        for (col, (&g, &r)) in got.iter().zip(&row[1..]).enumerate() {
            let dev = (g - r).abs();
            max_dev = max_dev.max(dev);
            if dev > tol {
                failures.push(format!("t={} col={} got {g:.7} ref {r}", row[0], col + 1));
            }
        }
    }
    println!(
        "{name}: {} rows, max |deviation| = {max_dev:.2e}",
        rows.len()
    );
    assert!(failures.is_empty(), "{name}: {failures:?}");
    max_dev
}

/// Requirement: the Oldroyd-B Couette series reproduces METHOD.md §7.4
/// (Re = 0.1, Wi = 1, β = 0.1), all 8 rows × 5 columns, with the default 600
/// terms. Tolerance 2e-5: the table is printed to 5 decimals (rounding ≤ 5e-6)
/// and its generator agreed with FD to ~1e-6; 2e-5 leaves room for both but
/// is far below any modelling error (a wrong initial condition, sign or
/// coupling coefficient changes these numbers at the 1e-2 level).
#[test]
fn couette_method_7_4_table() {
    let flow = OldroydCouette::single_mode(0.1, 1.0, 0.1);
    check_couette(
        "METHOD 7.4 (Re=0.1, Wi=1, beta=0.1)",
        &flow,
        &METHOD_7_4,
        2e-5,
    );
}

/// Requirement: single-mode Oldroyd-B Couette at Re = 0.1, Wi = 1, β = 0.5
/// against the first table of reference_data/oldroyd_couette_series_tables.md
/// (12 rows). Tolerance 2e-5 as for §7.4 (5-decimal printing).
#[test]
fn couette_reference_single_mode_beta_half() {
    let tables = reference_tables();
    let (head, rows) = tables
        .iter()
        .find(|(h, _)| h.contains("beta=0.5"))
        .expect("single-mode table present");
    assert_eq!(rows.len(), 12, "{head}");
    let flow = OldroydCouette::single_mode(0.1, 1.0, 0.5);
    check_couette(head, &flow, rows, 2e-5);
}

/// Requirement: the multi-mode (Rouse chain) extension, convention B
/// (weights λ_m/Σλ), M = 3, Re = 0.1, β = 0.1, Wi_H = 1, against the second
/// table of reference_data/oldroyd_couette_series_tables.md (12 rows). This
/// also checks `rouse_chain` builds the modes the table states
/// (Wi_k = 2, 2/3; w_k = 0.75, 0.25). Tolerance 2e-5 (5-decimal printing).
#[test]
fn couette_reference_rouse_m3_convention_b() {
    let tables = reference_tables();
    let (head, rows) = tables
        .iter()
        .find(|(h, _)| h.contains("Rouse chain M=3"))
        .expect("Rouse table present");
    assert_eq!(rows.len(), 12, "{head}");
    let flow = OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::ZeroShear);
    let expected_modes = [(2.0, 0.75), (2.0 / 3.0, 0.25)];
    for (m, e) in flow.modes.iter().zip(&expected_modes) {
        assert!(
            (m.0 - e.0).abs() < 1e-12 && (m.1 - e.1).abs() < 1e-12,
            "{m:?}"
        );
    }
    check_couette(head, &flow, rows, 2e-5);
}

/// Requirement: the early-time wall stress (t = 0.05, the slowest-converging
/// entry) is converged at 600 terms: compare against the same series with
/// 20 000 terms, and against the printed table value, for all three parameter
/// sets. Tolerance 1e-7 for the truncation change (the per-term tail decays
/// like n⁻⁴ plus a fast viscous Gaussian, so the 600-term truncation error
/// should be ≪ 2e-5).
#[test]
fn couette_wall_stress_truncation_converged() {
    let cases = [
        (OldroydCouette::single_mode(0.1, 1.0, 0.1), 0.35464),
        (OldroydCouette::single_mode(0.1, 1.0, 0.5), 0.61296),
        (
            OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::ZeroShear),
            0.33039,
        ),
    ];
    for (flow, printed) in cases {
        let w600 = flow.wall_shear_stress_top(0.05);
        let w20k = flow.clone().with_terms(20_000).wall_shear_stress_top(0.05);
        println!("t=0.05 wall: 600 terms {w600:.9}, 20000 terms {w20k:.9}, printed {printed}");
        assert!((w600 - w20k).abs() < 1e-7, "{w600} vs {w20k}");
        assert!((w20k - printed).abs() < 2e-5);
    }
}

/// Requirement: evaluation cost. 5 points × 20 times through the per-point
/// API (one snapshot per call, the worst case) must take < 1 s in release
/// mode (brief). Also checks that the answers are finite.
#[test]
fn couette_evaluation_is_fast() {
    let flow = OldroydCouette::rouse_chain(0.1, 1.0, 0.1, 3, WeightConvention::ZeroShear);
    let start = Instant::now();
    let mut acc = 0.0;
    for i in 0..20 {
        let t = 0.05 + 0.25 * i as f64;
        for j in 0..5 {
            acc += flow.velocity(0.1 + 0.2 * j as f64, t);
        }
    }
    let dt = start.elapsed().as_secs_f64();
    println!("100 Couette point evaluations: {dt:.3} s");
    assert!(acc.is_finite());
    assert!(dt < 1.0, "took {dt} s");
}

/// Requirement: Waters–King start-up Poiseuille centreline u_c/U∞ from
/// METHOD.md §7.5 (E = 1 and E = 10, β = 0.1), all 12 entries, evaluated in
/// Waters–King units and through the chainsph-unit wrapper (E = 4 Wi/Re,
/// t = Wi·T, u = (2/3) u/U∞). Tolerance: 2e-5 relative, widened to the
/// rounding half-unit of the printed digits where that is larger (0.17039 has
/// a 5e-6 rounding error, i.e. 2.9e-5 relative; 5.5975 is printed to 4
/// decimals).
#[test]
fn waters_king_centreline_method_7_5() {
    let times = [0.25, 0.5, 1.0, 2.0, 4.0, 6.0];
    // (E, printed values, decimals printed)
    let rows: [(f64, [f64; 6], [i32; 6]); 2] = [
        (
            1.0,
            [0.74999, 1.49255, 2.49542, 2.06787, 1.30846, 1.55914],
            [5, 5, 5, 5, 5, 5],
        ),
        (
            10.0,
            [5.5975, 4.2822, 0.17039, 1.57527, 1.49684, 1.50012],
            [4, 4, 5, 5, 5, 5],
        ),
    ];
    let mut max_rel: f64 = 0.0;
    for (e, vals, dec) in rows {
        let wk = WatersKing::from_elasticity(e, 0.1);
        // chainsph parameters with the same E: Re = 0.4, Wi = E·Re/4
        let re = 0.4;
        let cs = WatersKing::new(re, e * re / 4.0, 0.1);
        for ((&t, &v), &d) in times.iter().zip(&vals).zip(&dec) {
            let got = wk.velocity_wk(0.0, t);
            let rel = (got - v).abs() / v.abs();
            let tol = (2e-5f64).max(0.5 * 10f64.powi(-d) / v.abs() + 1e-6);
            max_rel = max_rel.max(rel);
            println!("WK E={e} T={t}: {got:.7} vs {v} (rel {rel:.2e})");
            assert!(
                rel < tol,
                "E={e} T={t}: got {got:.7} ref {v} (rel {rel:.2e})"
            );
            let got_cs = cs.velocity(0.5, t * cs.wi) * 1.5;
            assert!((got_cs - got).abs() < 1e-12, "wrapper E={e} T={t}");
        }
    }
    println!("Waters-King centreline: max relative deviation {max_rel:.2e}");
}

/// Requirement: Waters–King steady limit 1.5 (METHOD.md §7.5 "Steady: 1.5")
/// and the Newtonian start-up limit. For β = 1 the flow is Newtonian and
/// u_c/U∞ must equal the classical series
/// 3/2 − Σ_k 48(−1)^{k+1}/((2k−1)π)³ · e^{−((2k−1)π/2)² E T} with the
/// viscous time E·T = ν t/h² (written out independently here).
#[test]
fn waters_king_limits() {
    let wk = WatersKing::from_elasticity(1.0, 0.1);
    assert!((wk.velocity_wk(0.0, 100.0) - 1.5).abs() < 1e-12);
    let e = 0.7;
    let newt = WatersKing::from_elasticity(e, 1.0);
    for t in [0.05, 0.3, 1.0] {
        let mut u = 1.5;
        for k in 1..=2000 {
            let m = (2 * k - 1) as f64 * std::f64::consts::PI;
            let sign = if k % 2 == 1 { 1.0 } else { -1.0 };
            u -= 48.0 * sign / (m * m * m) * (-(m * m / 4.0) * e * t).exp();
        }
        let got = newt.velocity_wk(0.0, t);
        assert!((got - u).abs() < 1e-12, "T={t}: {got} vs {u}");
    }
}

/// Requirement: Rouse relaxation times λ_1 (METHOD.md §1.3, printed to 5
/// significant digits: tolerance = half a unit in the last printed digit).
#[test]
fn rouse_longest_relaxation_times() {
    let printed = [
        (2usize, 1.0, 1e-12),
        (3, 2.0, 1e-12),
        (4, 3.4142, 5e-5),
        (5, 5.2361, 5e-5),
        (10, 20.432, 5e-4),
        (20, 81.224, 5e-4),
    ];
    for (m, l1, tol) in printed {
        let got = rouse::relaxation_times(m)[0];
        assert!((got - l1).abs() <= tol, "M={m}: {got} vs {l1}");
        assert_eq!(rouse::relaxation_times(m).len(), m - 1);
    }
}

/// Requirement: Σλ_k = (M²−1)/3 and Σλ_k² = (M²−1)(2M²+7)/45 (METHOD.md
/// §1.3/§7.1, "checked to machine precision for M ≤ 20"), and the zero-shear
/// factor C = (M²−1)/3 · b/(b+5). Tolerance 1e-12 relative (round-off of a
/// sum of ≤ 19 terms).
#[test]
fn rouse_sums() {
    for m in 2..=20usize {
        let mf = m as f64;
        let l = rouse::relaxation_times(m);
        let s1: f64 = l.iter().sum();
        let s2: f64 = l.iter().map(|x| x * x).sum();
        let e1 = (mf * mf - 1.0) / 3.0;
        let e2 = (mf * mf - 1.0) * (2.0 * mf * mf + 7.0) / 45.0;
        assert!((s1 / e1 - 1.0).abs() < 1e-12, "M={m}: {s1} vs {e1}");
        assert!((s2 / e2 - 1.0).abs() < 1e-12, "M={m}: {s2} vs {e2}");
        assert!((rouse::zero_shear_factor(m, None) - e1).abs() < 1e-12 * e1);
        let b = 10.0;
        assert!((rouse::zero_shear_factor(m, Some(b)) - e1 * b / (b + 5.0)).abs() < 1e-12 * e1);
    }
}

/// Requirement: homogeneous start-up shear of a Hookean chain, METHOD.md §7.2
/// table (M = 4, λ_H γ̇ = 1, "exact" column), through both the closed form and
/// the matrix-exponential route (`startup_stress` with κ = e_x e_y).
/// Tolerance: half a unit of the printed last digit (5e-4 for 4 significant
/// digits, 5e-3 for 14.88).
#[test]
fn rouse_startup_table_method_7_2() {
    let rows = [
        (1.0, 1.979, 1.702, 5e-4),
        (3.0, 3.529, 7.386, 5e-4),
        (6.0, 4.409, 14.88, 5e-3),
    ];
    let mut kappa = Matrix3::zeros();
    kappa[(0, 1)] = 1.0;
    let mut max_dev: f64 = 0.0;
    for (t, txy, n1, tol_n1) in rows {
        let (a, b) = rouse::startup_shear(4, 1.0, t);
        let s = rouse::startup_stress(4, &kappa, t);
        for (got, exp, tol) in [
            (a, txy, 5e-4),
            (b, n1, tol_n1),
            (s[(0, 1)], txy, 5e-4),
            (s[(0, 0)] - s[(1, 1)], n1, tol_n1),
        ] {
            max_dev = max_dev.max((got - exp).abs());
            assert!((got - exp).abs() <= tol, "t={t}: {got} vs {exp}");
        }
        // N2 = τ_yy − τ_zz = 0 and τ_yy = 0 for Hookean chains in shear.
        assert!(s[(1, 1)].abs() < 1e-12 && s[(2, 2)].abs() < 1e-12);
    }
    println!("Rouse start-up M=4: max |deviation| = {max_dev:.2e}");
}

/// Requirement: the matrix-exponential moment solver against an independent
/// closed form in a flow other than shear: steady uniaxial extension of one
/// UCM mode, C_xx = 1/(1 − 2ε̇λ), C_yy = 1/(1 + ε̇λ) (from setting dC/dt = 0 by
/// hand). Tolerance 1e-9 (t = 100 λ leaves a transient e^{−(1−2ε̇λ)t/λ} ~ 1e-18).
#[test]
fn rouse_mode_extension_steady() {
    let (lam, eps) = (2.0, 0.15);
    let k = Matrix3::from_diagonal(&nalgebra::Vector3::new(eps, -eps / 2.0, -eps / 2.0));
    let c = rouse::mode_second_moment(lam, &k, 100.0 * lam);
    assert!((c[(0, 0)] - 1.0 / (1.0 - 2.0 * eps * lam)).abs() < 1e-9);
    assert!((c[(1, 1)] - 1.0 / (1.0 + eps * lam)).abs() < 1e-9);
    assert!(c[(0, 1)].abs() < 1e-12);
}
