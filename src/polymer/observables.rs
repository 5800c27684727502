//! Ensemble observables at one material point, each with its standard error over the
//! N_f configuration fields (SE = sample std / √N_f; fields are independent chains).
//!
//! * Kramers stress (METHOD.md §1.2), in units of n k T:
//!   τ_p/(nkT) = ⟨Σᵢ f(Qᵢ)**Q**ᵢ**Q**ᵢ⟩ − (M − 1)**I**; N1 = τxx − τyy, N2 = τyy − τzz.
//! * Molecular information (METHOD.md §5), computed only when asked for:
//!   stretch S = √⟨R²⟩/L with L = (M−1)√b (FENE) or √(⟨R²⟩/⟨R²⟩_eq), ⟨R²⟩_eq = 3(M−1)
//!   (Hookean); orientation angle χ = ½ atan2(2⟨G_xy⟩, ⟨G_xx⟩ − ⟨G_yy⟩) in degrees
//!   (Hur, Shaqfeh & Larson 2000); thickness δ₂ = √⟨G_yy⟩ (gradient direction), where
//!   **G** = (1/M)Σ_ν(**r**_ν − **r**_c)(**r**_ν − **r**_c) is the gyration tensor, built in O(M)
//!   from bead positions **r**₁ = 0, **r**_{ν+1} = **r**_ν + **Q**_ν.
//!   SEs of derived quantities use the delta method.

use super::spring::Spring;

/// Symmetric-tensor component order used throughout: xx, yy, zz, xy, xz, yz.
pub const COMPONENTS: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];

/// Index of xx, yy and xy in [`COMPONENTS`] order.
const XX: usize = 0;
const YY: usize = 1;
const XY: usize = 3;

/// One connector's term f(Q²)**Q****Q** of the Kramers sum (METHOD.md §1.2), in
/// [`COMPONENTS`] order, for the spring factor `f` = f(Q²) and **Q** = (x, y, z): the one
/// definition of the stress every path forms (the outputs' [`stress`], the coupling's
/// [`stress_means_xx_yy_xy`] in its scalar and AVX2 forms, the control variates).
#[inline(always)]
pub fn kramers_term(f: f64, x: f64, y: f64, z: f64) -> [f64; 6] {
    let (fx, fy) = (f * x, f * y);
    [fx * x, fy * y, f * z * z, fx * y, fx * z, fy * z]
}

/// Sum, sum of squares and cross moments accumulated sequentially (deterministic).
#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    s: f64,
    s2: f64,
}
impl Acc {
    #[inline(always)]
    fn add(&mut self, v: f64) {
        self.s += v;
        self.s2 += v * v;
    }
    fn mean_se(&self, n: f64) -> (f64, f64) {
        let m = self.s / n;
        if n < 2.0 {
            return (m, f64::NAN);
        }
        let var = ((self.s2 - n * m * m) / (n - 1.0)).max(0.0);
        (m, (var / n).sqrt())
    }
}

/// Polymer stress estimate at a point (units n k T).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StressEstimate {
    /// τ_p components (xx, yy, zz, xy, xz, yz).
    pub tau: [f64; 6],
    /// Standard errors of `tau`.
    pub tau_se: [f64; 6],
    /// First normal stress difference τxx − τyy and its SE.
    pub n1: f64,
    /// SE of N1.
    pub n1_se: f64,
    /// Second normal stress difference τyy − τzz.
    pub n2: f64,
    /// SE of N2.
    pub n2_se: f64,
    /// Mean square connector length ⟨Σᵢ Qᵢ²⟩/(M − 1), per spring.
    pub q2: f64,
    /// SE of `q2`.
    pub q2_se: f64,
}

/// Molecular information at a point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MolecularEstimate {
    /// Fractional stretch √⟨R²⟩/L (FENE) or √(⟨R²⟩/⟨R²⟩_eq) (Hookean).
    pub stretch: f64,
    /// SE of `stretch`.
    pub stretch_se: f64,
    /// Orientation angle χ in degrees (45° at rest limit of weak shear, → 0 in strong shear).
    pub orientation_angle: f64,
    /// SE of χ in degrees.
    pub orientation_angle_se: f64,
    /// Thickness √⟨G_yy⟩ in √(kT/H).
    pub thickness: f64,
    /// SE of thickness.
    pub thickness_se: f64,
    /// Mean gyration tensor (xx, yy, zz, xy, xz, yz).
    pub gyration: [f64; 6],
}

impl MolecularEstimate {
    /// Names of the output columns of [`MolecularEstimate::columns`], in order.
    pub const COLUMNS: [&'static str; 6] = [
        "stretch",
        "stretch_se",
        "orientation_angle",
        "orientation_angle_se",
        "thickness",
        "thickness_se",
    ];

    /// The output columns in order ([`MolecularEstimate::COLUMNS`]): stretch, its SE,
    /// orientation angle, its SE, thickness, its SE.
    pub fn columns(&self) -> [f64; 6] {
        [
            self.stretch,
            self.stretch_se,
            self.orientation_angle,
            self.orientation_angle_se,
            self.thickness,
            self.thickness_se,
        ]
    }
}

/// Kramers stress of the chains in `qx, qy, qz` (`fields × springs` values each).
pub fn stress(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
) -> StressEstimate {
    let nf = qx.len() / springs;
    let mut acc = [Acc::default(); 6];
    let mut n1 = Acc::default();
    let mut n2 = Acc::default();
    let mut q2a = Acc::default();
    let sums = field_sums(nf, |k| {
        let mut t = [0.0f64; 6];
        let mut q2s = 0.0;
        for i in k * springs..(k + 1) * springs {
            let (x, y, z) = (qx[i], qy[i], qz[i]);
            let q2 = x * x + y * y + z * z;
            let k = kramers_term(spring.factor(q2), x, y, z);
            q2s += q2;
            for c in 0..6 {
                t[c] += k[c];
            }
        }
        for c in 0..6 {
            acc[c].add(t[c]);
        }
        n1.add(t[0] - t[1]);
        n2.add(t[1] - t[2]);
        q2a.add(q2s / springs as f64);
        t
    });
    let n = nf as f64;
    let mut out = StressEstimate::default();
    for c in 0..6 {
        // the mean from the same sums as `stress_means_xx_yy_xy` (bitwise equal); the SE
        // from the accumulator
        let m = sums[c] / n;
        let (_, se) = acc[c].mean_se(n);
        out.tau[c] = if c < 3 { m - springs as f64 } else { m };
        out.tau_se[c] = se;
    }
    (out.n1, out.n1_se) = n1.mean_se(n);
    (out.n2, out.n2_se) = n2.mean_se(n);
    (out.q2, out.q2_se) = q2a.mean_se(n);
    out
}

/// The mean Kramers stress components the flow needs, (τ_xx, τ_yy, τ_xy) in n k T, of the
/// chains in `qx, qy, qz`: [`stress`]'s means with the same arithmetic in the same order (so
/// bitwise equal to them), without the SEs, normal-stress differences and other components
/// that only the outputs need. The coupled step calls it after every polymer step, for the
/// main fields and for a control variate's.
///
/// Per field k the sums tₖ = Σᵢ f(Qᵢ²)(XᵢXᵢ, YᵢYᵢ, XᵢYᵢ) over its springs in order, then
/// `field_sums`' four partials (field k into partial k mod 4), so four consecutive fields
/// are the four lanes of one vector: an AVX2 loop when the CPU has it
/// (`field_blocks_avx2`; the tail fields on the scalar path). The compiler's own code for
/// this pass was scalar and 128-bit with bounds checks: 46 % of a Hookean dumbbell coupled step's
/// polymer time (`coupled_step` `fields_only`, 460 points × 1000 fields, 1 thread) and 8 %
/// of the FENE M = 5 paper scene's (2 threads), measured 2026-12-21.
pub fn stress_means_xx_yy_xy(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
) -> [f64; 3] {
    let nf = qx.len() / springs;
    let per_field = |k: usize| {
        let mut t = [0.0f64; 3];
        for i in k * springs..(k + 1) * springs {
            let (x, y, z) = (qx[i], qy[i], qz[i]);
            let k = kramers_term(spring.factor(x * x + y * y + z * z), x, y, z);
            t[0] += k[XX];
            t[1] += k[YY];
            t[2] += k[XY];
        }
        t
    };
    let mut p = [[0.0f64; 4]; 3];
    let mut first = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            let r = ..nf / 4 * 4 * springs;
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { field_blocks_avx2(spring, springs, &qx[r], &qy[r], &qz[r], &mut p) };
            first = nf / 4 * 4;
        }
    }
    add_field_partials(first, nf, &mut p, per_field);
    let acc = combine_partials(p);
    let n = nf as f64;
    let m = springs as f64;
    [acc[0] / n - m, acc[1] / n - m, acc[2] / n]
}

/// [`stress_means_xx_yy_xy`]'s partial sums over the whole four-field blocks of `qx, qy,
/// qz` (length a multiple of 4 × `springs`), one lane per field of a block: per lane t = 0,
/// then t += [`kramers_term`] (xx, yy, xy) over the field's springs in order, then p += t.
/// The scalar path's operations in its order, so the same bits; compiled with AVX2 the four
/// lanes are one ymm register (dumbbells load a block's four connectors with one vector
/// load, chains at stride `springs`).
#[inline(always)]
fn field_blocks(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
    p: &mut [[f64; 4]; 3],
) {
    let n = qx.len();
    let bl = 4 * springs;
    assert!(springs >= 1 && n.is_multiple_of(bl) && qy.len() == n && qz.len() == n);
    for ((bx, by), bz) in qx
        .chunks_exact(bl)
        .zip(qy.chunks_exact(bl))
        .zip(qz.chunks_exact(bl))
    {
        let mut t = [[0.0f64; 4]; 3];
        for i in 0..springs {
            for l in 0..4 {
                let j = l * springs + i;
                let (x, y, z) = (bx[j], by[j], bz[j]);
                let k = kramers_term(spring.factor(x * x + y * y + z * z), x, y, z);
                t[0][l] += k[XX];
                t[1][l] += k[YY];
                t[2][l] += k[XY];
            }
        }
        for c in 0..3 {
            for l in 0..4 {
                p[c][l] += t[c][l];
            }
        }
    }
}

/// [`field_blocks`] compiled for AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn field_blocks_avx2(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
    p: &mut [[f64; 4]; 3],
) {
    field_blocks(spring, springs, qx, qy, qz, p)
}

/// Σₖ `per_field(k)` over k < `nf`, component by component, in four partial sums (field k
/// into partial k mod 4, then (p₀ + p₁) + (p₂ + p₃)): a fixed order, so the same bits for
/// any thread count, and four independent addition chains instead of one (the single
/// running sum was latency-bound: a fifth of a Hookean M = 2 coupled step).
#[inline(always)]
fn field_sums<const C: usize>(nf: usize, per_field: impl FnMut(usize) -> [f64; C]) -> [f64; C] {
    let mut p = [[0.0f64; 4]; C];
    add_field_partials(0, nf, &mut p, per_field);
    combine_partials(p)
}

/// Add `per_field(k)` for `first` ≤ k < `nf` into [`field_sums`]' partial k mod 4, in order
/// (`first` a multiple of 4: the fields before it are already in `p`).
#[inline(always)]
fn add_field_partials<const C: usize>(
    first: usize,
    nf: usize,
    p: &mut [[f64; 4]; C],
    mut per_field: impl FnMut(usize) -> [f64; C],
) {
    debug_assert!(first.is_multiple_of(4));
    let full = nf / 4 * 4;
    for k0 in (first..full).step_by(4) {
        for l in 0..4 {
            let t = per_field(k0 + l);
            for c in 0..C {
                p[c][l] += t[c];
            }
        }
    }
    for k in full.max(first)..nf {
        let t = per_field(k);
        for c in 0..C {
            p[c][k - full] += t[c];
        }
    }
}

/// [`field_sums`]' final sum of the partials, (p₀ + p₁) + (p₂ + p₃).
#[inline(always)]
fn combine_partials<const C: usize>(p: [[f64; 4]; C]) -> [f64; C] {
    std::array::from_fn(|c| (p[c][0] + p[c][1]) + (p[c][2] + p[c][3]))
}

/// Molecular stretch, orientation angle and thickness of the chains in `qx, qy, qz`.
pub fn molecular(
    spring: &Spring,
    springs: usize,
    qx: &[f64],
    qy: &[f64],
    qz: &[f64],
) -> MolecularEstimate {
    let nf = qx.len() / springs;
    let m = (springs + 1) as f64;
    let mut r2 = Acc::default();
    let mut g = [Acc::default(); 6];
    // cross moment of X = Gxx − Gyy and Y = 2Gxy for the angle's SE
    let mut xy_cross = 0.0;
    let mut xa = Acc::default();
    let mut ya = Acc::default();
    for k in 0..nf {
        let base = k * springs;
        // bead positions relative to bead 1; centre of mass via running sums
        let (mut rx, mut ry, mut rz) = (0.0, 0.0, 0.0);
        let (mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0);
        let mut sm = [0.0f64; 6];
        for i in 0..=springs {
            if i > 0 {
                rx += qx[base + i - 1];
                ry += qy[base + i - 1];
                rz += qz[base + i - 1];
            }
            sx += rx;
            sy += ry;
            sz += rz;
            sm[0] += rx * rx;
            sm[1] += ry * ry;
            sm[2] += rz * rz;
            sm[3] += rx * ry;
            sm[4] += rx * rz;
            sm[5] += ry * rz;
        }
        r2.add(rx * rx + ry * ry + rz * rz);
        let (cx, cy, cz) = (sx / m, sy / m, sz / m);
        let gk = [
            sm[0] / m - cx * cx,
            sm[1] / m - cy * cy,
            sm[2] / m - cz * cz,
            sm[3] / m - cx * cy,
            sm[4] / m - cx * cz,
            sm[5] / m - cy * cz,
        ];
        for c in 0..6 {
            g[c].add(gk[c]);
        }
        let xk = gk[0] - gk[1];
        let yk = 2.0 * gk[3];
        xa.add(xk);
        ya.add(yk);
        xy_cross += xk * yk;
    }
    let n = nf as f64;
    let (r2m, r2se) = r2.mean_se(n);
    let norm = match spring.max_extension() {
        Some(sb) => (springs as f64 * sb).powi(2),
        None => 3.0 * springs as f64,
    };
    let stretch = (r2m / norm).sqrt();
    let stretch_se = if stretch > 0.0 {
        r2se / norm / (2.0 * stretch)
    } else {
        0.0
    };
    let mut gm = [0.0; 6];
    for c in 0..6 {
        gm[c] = g[c].mean_se(n).0;
    }
    let (xm, xse) = xa.mean_se(n);
    let (ym, yse) = ya.mean_se(n);
    let chi = 0.5 * ym.atan2(xm);
    let cov = if n > 1.0 {
        (xy_cross - n * xm * ym) / (n - 1.0) / n
    } else {
        0.0
    };
    let den = xm * xm + ym * ym;
    let var_chi = if den > 0.0 {
        0.25 * (xm * xm * yse * yse + ym * ym * xse * xse - 2.0 * xm * ym * cov) / (den * den)
    } else {
        f64::NAN
    };
    let (gyy, gyy_se) = g[1].mean_se(n);
    let thickness = gyy.max(0.0).sqrt();
    MolecularEstimate {
        stretch,
        stretch_se,
        orientation_angle: chi.to_degrees(),
        orientation_angle_se: var_chi.max(0.0).sqrt().to_degrees(),
        thickness,
        thickness_se: if thickness > 0.0 {
            gyy_se / (2.0 * thickness)
        } else {
            0.0
        },
        gyration: gm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flow's reduced stress is bitwise the full estimate's means (so using it in the
    /// coupled step changes no result), for both spring laws, dumbbells and chains.
    #[test]
    fn reduced_stress_means_are_bitwise_the_full_ones() {
        for (spring, springs) in [
            (Spring::Hookean, 1usize),
            (Spring::Hookean, 4),
            (Spring::Fene { b: 50.0 }, 1),
            (Spring::Fene { b: 10.0 }, 3),
        ] {
            // every tail length of the four-field blocks, and fields fewer than a block
            for nf in [1usize, 2, 3, 36, 37, 38, 39, 1001] {
                let n = nf * springs;
                let v = |k: usize, s: f64| -> Vec<f64> {
                    (0..n).map(|i| ((i * k) as f64 * s).sin() * 1.3).collect()
                };
                let (qx, qy, qz) = (v(7, 0.37), v(11, 0.21), v(5, 0.53));
                let full = stress(&spring, springs, &qx, &qy, &qz);
                let red = stress_means_xx_yy_xy(&spring, springs, &qx, &qy, &qz);
                assert_eq!(
                    red,
                    [full.tau[0], full.tau[1], full.tau[3]],
                    "{spring:?} {springs} {nf}"
                );
            }
        }
    }
}
