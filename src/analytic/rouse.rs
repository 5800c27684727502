//! Hookean (Rouse) bead–spring chain, free draining: spectrum and exact
//! homogeneous start-up moments.
//!
//! Dimensionless throughout: time in the spring time constant λ_H = ζ/(4H),
//! connector lengths in √(kT/H), stress in n k T, velocity gradient
//! κ_{αβ} = ∂v_α/∂x_β in units of 1/λ_H (METHOD.md §1.3, §2.1).
//!
//! A chain of `M` beads has `M − 1` connectors. The Rouse transformation
//! Q̃_k = Σ_i S_{ki} Q_i (S orthonormal, METHOD.md §1.3) decouples the
//! Hookean chain into `M − 1` independent modes, mode k obeying
//! dQ̃_k = [κ·Q̃_k − (a_k/4) Q̃_k] dt + √(a_k/2) dW_k, so its second moment
//! C_k = ⟨Q̃_k Q̃_k⟩ satisfies
//!
//! dC_k/dt = κ C_k + C_k κᵀ − (C_k − I)/λ_k,   λ_k = 2/a_k,
//!
//! and the polymer stress is τ_p/(nkT) = Σ_k (C_k − I) (METHOD.md §1.2, §1.3).
//! The chain is therefore exactly an (M−1)-mode upper-convected Maxwell fluid.

use nalgebra::{Matrix3, SMatrix, SVector};
use std::f64::consts::PI;

/// Eigenvalues of the (M−1)×(M−1) Rouse matrix (A_ii = 2, A_{i,i±1} = −1):
/// a_k = 4 sin²(kπ/(2M)), k = 1..M−1 (METHOD.md §1.3).
///
/// Returns an empty vector for `beads < 2` (no connectors).
pub fn rouse_eigenvalues(beads: usize) -> Vec<f64> {
    let m = beads as f64;
    (1..beads)
        .map(|k| {
            let s = (k as f64 * PI / (2.0 * m)).sin();
            4.0 * s * s
        })
        .collect()
}

/// Rouse stress relaxation times in units of λ_H:
/// λ_k = 2/a_k = 1/(2 sin²(kπ/(2M))), k = 1..M−1, longest first
/// (METHOD.md §1.3). λ_1 = 1, 2, 3.4142, 5.2361, 20.432, 81.224 for
/// M = 2, 3, 4, 5, 10, 20.
///
/// Returns an empty vector for `beads < 2`.
pub fn relaxation_times(beads: usize) -> Vec<f64> {
    rouse_eigenvalues(beads)
        .into_iter()
        .map(|a| 2.0 / a)
        .collect()
}

/// Zero-shear-viscosity factor C = η_p0 / (n k T λ_H) of a free-draining
/// chain (METHOD.md §1.3):
///
/// C = (M² − 1)/3 · b/(b + 5)   (FENE springs of extensibility `b`),
/// C = (M² − 1)/3               (`b = None`, Hookean springs).
///
/// Precondition: `b > 0` when given. For `beads = 0` or `1` the factor is 0.
pub fn zero_shear_factor(beads: usize, b: Option<f64>) -> f64 {
    let m = beads as f64;
    let hookean = if beads == 0 { 0.0 } else { (m * m - 1.0) / 3.0 };
    match b {
        None => hookean,
        // Grouped as (M² − 1)/3 · [b/(b + 5)]: the order every run has used for G_p.
        Some(b) => hookean * (b / (b + 5.0)),
    }
}

/// Longest Rouse relaxation time λ₁/λ_H = 1/(2 sin²(π/(2M))) (METHOD.md §1.3; the first
/// entry of [`relaxation_times`], bit for bit). Hookean chains; FENE chains near
/// equilibrium. Precondition: `beads ≥ 2`.
pub fn longest_relaxation(beads: usize) -> f64 {
    let s = (PI / (2.0 * beads as f64)).sin();
    1.0 / (2.0 * s * s)
}

/// Flat index of component (i, j) of a 3×3 matrix in column-major order.
#[inline]
fn idx(i: usize, j: usize) -> usize {
    i + 3 * j
}

/// Exact second moment C(t) of one Rouse mode with relaxation time
/// `lambda_k` (in λ_H) under a constant velocity gradient `kappa`
/// (κ_{αβ} = ∂v_α/∂x_β, in 1/λ_H), starting from equilibrium C(0) = I:
///
/// dC/dt = κC + Cκᵀ − (C − I)/λ_k   (METHOD.md §1.3, §2.1).
///
/// The nine components form the linear system d(vec C)/dt = L vec C + vec(I)/λ_k
/// with L = I⊗κ + κ⊗I − I/λ_k. The inhomogeneous term is absorbed by the
/// 10×10 augmented matrix [[L, vec(I)/λ_k], [0, 0]], whose exponential applied
/// to (vec C(0), 1) gives (vec C(t), 1) exactly (no time stepping).
///
/// Preconditions: `lambda_k > 0`, `t >= 0`, all entries finite.
pub fn mode_second_moment(lambda_k: f64, kappa: &Matrix3<f64>, t: f64) -> Matrix3<f64> {
    let mut aug = SMatrix::<f64, 10, 10>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            let p = idx(i, j);
            for l in 0..3 {
                // (κC)_ij = Σ_l κ_il C_lj ; (Cκᵀ)_ij = Σ_l C_il κ_jl
                aug[(p, idx(l, j))] += kappa[(i, l)];
                aug[(p, idx(i, l))] += kappa[(j, l)];
            }
            aug[(p, p)] -= 1.0 / lambda_k;
        }
        aug[(idx(i, i), 9)] = 1.0 / lambda_k;
    }
    let propagator = (aug * t).exp();
    let mut x0 = SVector::<f64, 10>::zeros();
    for i in 0..3 {
        x0[idx(i, i)] = 1.0;
    }
    x0[9] = 1.0;
    let x = propagator * x0;
    Matrix3::from_fn(|i, j| x[idx(i, j)])
}

/// Exact polymer stress τ_p/(nkT) = Σ_k (C_k(t) − I) of an M-bead Hookean
/// chain at time `t` (in λ_H) after a constant velocity gradient `kappa`
/// (in 1/λ_H) is switched on at t = 0 from equilibrium (METHOD.md §1.2, §7.2).
///
/// Preconditions: `t >= 0`, finite `kappa`. Zero for `beads < 2`.
pub fn startup_stress(beads: usize, kappa: &Matrix3<f64>, t: f64) -> Matrix3<f64> {
    relaxation_times(beads)
        .into_iter()
        .map(|lk| mode_second_moment(lk, kappa, t) - Matrix3::identity())
        .fold(Matrix3::zeros(), |acc, m| acc + m)
}

/// Closed-form start-up of simple shear v_x = γ̇ y, Wi = λ_H γ̇, for an M-bead
/// Hookean chain (METHOD.md §7.2):
///
/// τ_xy/(nkT) = Σ_k Wi λ_k (1 − e^{−t/λ_k}),
/// N_1/(nkT)  = Σ_k 2 Wi² λ_k² [1 − (1 + t/λ_k) e^{−t/λ_k}],
///
/// with `t` in λ_H. Returns `(tau_xy, n1)` (N_2 = 0 for this model).
/// Precondition: `t >= 0`.
pub fn startup_shear(beads: usize, wi: f64, t: f64) -> (f64, f64) {
    relaxation_times(beads)
        .into_iter()
        .fold((0.0, 0.0), |(txy, n1), lk| {
            let e = (-t / lk).exp();
            (
                txy + wi * lk * (1.0 - e),
                n1 + 2.0 * wi * wi * lk * lk * (1.0 - (1.0 + t / lk) * e),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shear(wi: f64) -> Matrix3<f64> {
        let mut k = Matrix3::zeros();
        k[(0, 1)] = wi;
        k
    }

    #[test]
    fn eigenvalues_match_rouse_matrix() {
        // Independent check: a_k are eigenvalues of the tridiagonal Rouse matrix.
        for m in 2..=12usize {
            let n = m - 1;
            let a = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| {
                if i == j {
                    2.0
                } else if i.abs_diff(j) == 1 {
                    -1.0
                } else {
                    0.0
                }
            });
            let mut ev: Vec<f64> = a.symmetric_eigen().eigenvalues.iter().copied().collect();
            ev.sort_by(|x, y| x.total_cmp(y));
            let ours = rouse_eigenvalues(m);
            for (x, y) in ev.iter().zip(&ours) {
                assert!((x - y).abs() < 1e-12, "M={m}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn longest_relaxation_times_method_1_3() {
        let cases = [
            (2, 1.0),
            (3, 2.0),
            (4, 3.4142),
            (5, 5.2361),
            (10, 20.432),
            (20, 81.224),
        ];
        for (m, l1) in cases {
            let got = relaxation_times(m)[0];
            assert!(
                (got - l1).abs() < 6e-4 * l1.max(1.0),
                "M={m}: {got} vs {l1}"
            );
        }
        assert!(relaxation_times(1).is_empty());
    }

    #[test]
    fn spectrum_sums_method_7_1() {
        for m in 2..=20usize {
            let mf = m as f64;
            let l = relaxation_times(m);
            let s1: f64 = l.iter().sum();
            let s2: f64 = l.iter().map(|x| x * x).sum();
            let e1 = (mf * mf - 1.0) / 3.0;
            let e2 = (mf * mf - 1.0) * (2.0 * mf * mf + 7.0) / 45.0;
            assert!((s1 - e1).abs() < 1e-12 * e1, "M={m}");
            assert!((s2 - e2).abs() < 1e-12 * e2, "M={m}");
        }
    }

    #[test]
    fn longest_relaxation_is_first_relaxation_time() {
        for m in [2, 3, 4, 5, 10, 20, 100] {
            assert_eq!(longest_relaxation(m), relaxation_times(m)[0], "M = {m}");
        }
    }

    #[test]
    fn zero_shear_factor_values() {
        assert_eq!(zero_shear_factor(2, None), 1.0);
        assert!((zero_shear_factor(3, None) - 8.0 / 3.0).abs() < 1e-15);
        assert!((zero_shear_factor(2, Some(50.0)) - 50.0 / 55.0).abs() < 1e-15);
        assert!((zero_shear_factor(4, Some(10.0)) - 5.0 * 10.0 / 15.0).abs() < 1e-14);
    }

    #[test]
    fn matrix_exponential_matches_closed_form_shear() {
        for m in [2usize, 3, 4, 7] {
            for wi in [0.3, 1.0, 5.0] {
                for t in [0.0, 0.1, 1.0, 3.0, 6.0, 25.0] {
                    let s = startup_stress(m, &shear(wi), t);
                    let (txy, n1) = startup_shear(m, wi, t);
                    let scale = 1.0 + n1.abs();
                    assert!(
                        (s[(0, 1)] - txy).abs() < 1e-10 * scale,
                        "M={m} Wi={wi} t={t}"
                    );
                    assert!((s[(1, 0)] - txy).abs() < 1e-10 * scale);
                    assert!((s[(0, 0)] - s[(1, 1)] - n1).abs() < 1e-10 * scale);
                    assert!(s[(1, 1)].abs() < 1e-10 && s[(2, 2)].abs() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn dumbbell_moments_method_7_7() {
        // Exact Hookean dumbbell: C_xy = Wi(1−e^{−t}), C_xx = 1 + 2Wi²(1 − e^{−t} − t e^{−t}).
        let wi = 1.7;
        let t = 0.8;
        let c = mode_second_moment(1.0, &shear(wi), t);
        let e = (-t).exp();
        assert!((c[(0, 1)] - wi * (1.0 - e)).abs() < 1e-12);
        assert!((c[(0, 0)] - 1.0 - 2.0 * wi * wi * (1.0 - e - t * e)).abs() < 1e-12);
        assert!((c[(1, 1)] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn uniaxial_extension_steady_state() {
        // Planar/uniaxial elongation below the coil–stretch limit: the steady
        // UCM mode has C_xx = 1/(1 − 2 ε̇ λ) (independent closed form).
        let eps = 0.2;
        let k = Matrix3::from_diagonal(&nalgebra::Vector3::new(eps, -eps / 2.0, -eps / 2.0));
        let c = mode_second_moment(1.0, &k, 200.0);
        assert!((c[(0, 0)] - 1.0 / (1.0 - 2.0 * eps)).abs() < 1e-9);
        assert!((c[(1, 1)] - 1.0 / (1.0 + eps)).abs() < 1e-9);
    }

    #[test]
    fn startup_table_method_7_2() {
        // M = 4, Wi = 1: (t, τ_xy exact, N1 exact) as printed.
        let rows = [
            (1.0, 1.979, 1.702),
            (3.0, 3.529, 7.386),
            (6.0, 4.409, 14.88),
        ];
        for (t, txy, n1) in rows {
            let (a, b) = startup_shear(4, 1.0, t);
            assert!((a - txy).abs() < 6e-4, "t={t}: {a}");
            let tol_n1 = if n1 > 10.0 { 6e-3 } else { 6e-4 };
            assert!((b - n1).abs() < tol_n1, "t={t}: {b}");
        }
    }
}
