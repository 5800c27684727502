//! Kernel verification (METHOD.md §4.1): normalisation, moments, compact support and the
//! derivative, for the quintic spline and Wendland C2 in two dimensions.
//!
//! The integrals are evaluated as lattice sums on a fine square lattice of spacing `δ = h/40`,
//! shifted off-centre by a fixed irrational offset so that no symmetry of the lattice makes a
//! moment vanish trivially. For a compactly supported function whose `k`-th derivative jumps
//! at the support edge the lattice-sum error is `O((δ/h)^{k+1})` (Poisson summation). The
//! quintic and its gradient are smooth to `k = 5`, `4` (measured errors `≈ 1e-14`, `2e-12`);
//! Wendland C2's gradient `∝ q(1 − q/2)³` has `k = 3` at the edge, `(1/40)⁴ ≈ 4e-7` times a
//! small constant (measured `3e-8`). The tolerance `1e-6` sits above these and far below any
//! wrong constant (a wrong normalisation or a derivative missing a factor is an `O(1)` error).

use chainsph::sph::kernel::{Kernel, KernelEval};

const KERNELS: [Kernel; 2] = [Kernel::Quintic, Kernel::WendlandC2];

/// Lattice sums `(∫W, ∫∇W, ∫x⊗∇W)` for a kernel centred at the origin.
fn lattice_moments(kernel: Kernel, h: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
    let d = h / 40.0;
    let rc = kernel.support_radius(h);
    let n = (rc / d).ceil() as i64 + 2;
    // Off-centre offsets (fractions of δ, irrational ratios).
    let (ox, oy) = ((2f64.sqrt() - 1.0) * d, 0.5 * (5f64.sqrt() - 1.0) * d);
    let (mut s0, mut s1, mut s2) = (0.0, [0.0; 2], [[0.0; 2]; 2]);
    for i in -n..=n {
        for j in -n..=n {
            let x = [i as f64 * d + ox, j as f64 * d + oy];
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            let w = kernel.value(r, h);
            let f = kernel.gradient_factor(r, h);
            let g = [f * x[0], f * x[1]];
            s0 += w * d * d;
            for (a, row) in s2.iter_mut().enumerate() {
                s1[a] += g[a] * d * d;
                for (b, v) in row.iter_mut().enumerate() {
                    *v += x[a] * g[b] * d * d;
                }
            }
        }
    }
    (s0, s1, s2)
}

/// The solver shall use kernels normalised to `∫W dA = 1`, with `∫∇W dA = 0` and
/// `∫x ⊗ ∇W dA = −I` (the last identity, integration by parts of the first, is what makes the
/// SPH gradient and the velocity gradient `κ` consistent). Reference: the exact continuum
/// integrals; several `h` check that the `1/h²` scaling of the normalisation is right.
#[test]
fn normalisation_and_moments() {
    for kernel in KERNELS {
        for h in [0.5, 1.0, 2.3] {
            let (s0, s1, s2) = lattice_moments(kernel, h);
            println!("{kernel:?} h={h}: ∫W-1 = {:.2e}, ∫∇W = ({:.2e}, {:.2e}), ∫x⊗∇W+I = [{:.2e} {:.2e}; {:.2e} {:.2e}]",
                s0 - 1.0, s1[0] * h, s1[1] * h, s2[0][0] + 1.0, s2[0][1], s2[1][0], s2[1][1] + 1.0);
            assert!((s0 - 1.0).abs() < 1e-6, "{kernel:?} h={h}: ∫W = {s0}");
            // ∇W scales as 1/h³; compare h·∫∇W with the O(1) scale.
            for (a, row) in s2.iter().enumerate() {
                assert!(
                    (s1[a] * h).abs() < 1e-6,
                    "{kernel:?} h={h}: ∫∇W[{a}] = {}",
                    s1[a]
                );
                for (b, v) in row.iter().enumerate() {
                    let want = if a == b { -1.0 } else { 0.0 };
                    assert!(
                        (v - want).abs() < 1e-6,
                        "{kernel:?} h={h}: ∫x⊗∇W[{a}][{b}] = {v}"
                    );
                }
            }
        }
    }
}

/// The solver shall use compactly supported kernels: `W`, `dW/dr` and the gradient factor are
/// exactly zero at and beyond the support radius (3h quintic, 2h Wendland C2), and `W`
/// approaches zero continuously from inside (`W(r_c − ε) = O(ε⁴)` or smaller, i.e. no jump that a
/// neighbour crossing the support would feel).
#[test]
fn compact_support() {
    for kernel in KERNELS {
        let h = 0.8;
        let rc = kernel.support_radius(h);
        let ke = KernelEval::new(kernel, h);
        for i in 0..=200 {
            let r = rc * (1.0 + i as f64 / 100.0);
            assert_eq!(kernel.value(r, h), 0.0, "{kernel:?} W({r})");
            assert_eq!(kernel.derivative(r, h), 0.0, "{kernel:?} W'({r})");
            assert_eq!(kernel.gradient_factor(r, h), 0.0, "{kernel:?} F({r})");
            assert_eq!(ke.gradient_factor_r2(r * r), 0.0, "{kernel:?} F_r2({r})");
        }
        let w0 = kernel.value(0.0, h);
        for eps in [1e-2, 1e-3] {
            let e = eps * h;
            let w = kernel.value(rc - e, h);
            assert!(
                w > 0.0 && w < w0 * 10.0 * eps.powi(4),
                "{kernel:?}: W(rc-{e}) = {w}"
            );
        }
        assert_eq!(ke.radius, rc);
    }
}

/// The solver's analytic `dW/dr` shall match the derivative of `W`: a central difference with
/// step `e = 1e-5 h` (truncation `e²|W'''|/6 ≈ 1e-11` relative, round-off `1e-16/e ≈ 1e-11`)
/// agrees to `1e-7` of `max|W'|` at 600 radii covering all pieces of the splines, including
/// the knots `q = 1, 2` of the quintic. The kernel gradient is `W'(r) x/r`, so this also fixes
/// the sign convention `∇_a W_ab ∥ x_a − x_b` with `W' ≤ 0`.
#[test]
fn derivative_matches_central_difference() {
    for kernel in KERNELS {
        let h = 1.3;
        let rc = kernel.support_radius(h);
        let e = 1e-5 * h;
        let scale = (0..1000)
            .map(|i| kernel.derivative(i as f64 * rc / 1000.0, h).abs())
            .fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for i in 1..600 {
            let r = i as f64 * (rc - 2.0 * e) / 600.0 + e;
            let fd = (kernel.value(r + e, h) - kernel.value(r - e, h)) / (2.0 * e);
            let an = kernel.derivative(r, h);
            assert!(an <= 0.0, "{kernel:?}: W'({r}) = {an} > 0");
            worst = worst.max((fd - an).abs() / scale);
        }
        println!("{kernel:?}: max |FD − W'|/max|W'| = {worst:.2e}");
        assert!(worst < 1e-7, "{kernel:?}: {worst}");
    }
}

/// The smoothing-length convention: the support is 3Δx for both kernels (quintic `h = Δx`,
/// Wendland C2 `h = 1.5Δx`), so both fill 3 wall layers; a change here must be deliberate.
#[test]
fn support_in_lattice_spacings() {
    for kernel in KERNELS {
        let dx = 0.025;
        let h = kernel.h_over_dx() * dx;
        assert!(
            (kernel.support_radius(h) / dx - 3.0).abs() < 1e-12,
            "{kernel:?}"
        );
    }
}
