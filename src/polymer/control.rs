//! Control variates for the configuration-field stress (variance reduction, issue 13).
//!
//! A second set of fields (the *control*) is advanced with the same Wiener increments as the
//! main fields; its stress has an exactly known mean m_c, so the per-field samples
//!
//!   τ̃ₖ = τₖ − c (τₖ^ctrl − m_c)
//!
//! have the mean of τₖ and, when τ and τ^ctrl are strongly correlated, a much smaller variance.
//! SEs are computed from the τ̃ₖ, so they stay true SEs (the fields are independent).
//!
//! * [`VarianceReduction::Hookean`] (Bonvin & Picasso 2001 type): Hookean control fields
//!   started from the main fields' own initial configurations (copied), advanced with the
//!   same κ history and scheme. Their exact mean comes from the Rouse-mode second-moment
//!   recursion [`RouseMoments`].
//! * [`VarianceReduction::Equilibrium`] (Öttinger, van den Brule & Hulsen 1997): control
//!   fields of the main spring law advanced with κ = 0. Hookean: exact mean from
//!   [`RouseMoments`] with κ = 0 (the discrete scheme's own mean, so no Δt bias is added);
//!   FENE: the continuous equilibrium mean ⟨Σ f**QQ**⟩ = (M − 1)**I** (τ = 0), exact up to the
//!   scheme's O(Δt) equilibrium bias (METHOD.md §3.3; 0 for trapezoidal at O(Δt)), which the
//!   corrected τ_xx, τ_yy carry (τ_xy, N1, N2 do not: the κ = 0 law is isotropic); its
//!   committed bound (0.4 Δt n k T per spring semi-implicit, Δt² trapezoidal) is checked by
//!   the verification case `polymer_equilibrium_control_bias`.
//!
//! **Discrete Rouse moments.** For a Hookean chain every scheme of
//! [`integrator`](super::integrator) is linear: with the connector matrix X = [**Q**₁ … **Q**_{M−1}],
//! Rouse matrix A = UΛUᵀ (Λ = diag aₖ, aₖ = 4 sin²(kπ/2M), `analytic::rouse`) and modes
//! Y = XU, mode k obeys (a = Δt/4, θ = 1 Somasi, ½ trapezoidal)
//!
//!   Lₖ Yₖⁿ⁺¹ = Rₖ Yₖⁿ + **ξ**ₖ,  Lₖ = (1 + θ a aₖ)I − ½Δt κⁿ⁺¹,  Rₖ = (1 − (1 − θ) a aₖ)I + ½Δt κⁿ,
//!
//! (Euler: Lₖ = I, Rₖ = (1 − a aₖ)I + Δt κⁿ), with ⟨**ξ**ₖ**ξ**ₖᵀ⟩ = ½aₖΔt I independent of Yⁿ
//! (connector noise covariance ½Δt A, METHOD.md §2.1). Hence the exact recursion of the
//! second moment Cₖ = ⟨YₖYₖᵀ⟩
//!
//!   Cₖⁿ⁺¹ = Lₖ⁻¹ (Rₖ Cₖⁿ Rₖᵀ + ½aₖΔt I) Lₖ⁻ᵀ,
//!
//! and Σᵢ⟨**Q**ᵢ**Q**ᵢ⟩ = Σₖ Cₖ (U orthogonal), τ/(nkT) = Σₖ Cₖ − (M − 1)**I** (METHOD.md §1.2–1.3).
//! Initial springs are independent and isotropic with ⟨**QQ**⟩ = c₀**I** (c₀ = 1 Hookean,
//! b/(b + 5) FENE), so Cₖ(0) = c₀**I** and the modes stay uncorrelated. This is the same
//! fixed point the corrector converges to, so for a Hookean main spring with the Hookean
//! control the corrected estimate equals Σₖ Cₖ − (M − 1)**I** to round-off.
//!
//! **Coefficient.** [`Coefficient::Fixed`] (c = 1: unbiased) or [`Coefficient::Optimal`]
//! (c* = Cov(τ, τ^ctrl)/Var(τ^ctrl) per component and output from the same samples; this
//! has an O(1/N_f) bias, measured in the verification case `polymer_control_variates`).
//!
//! Molecular observables (stretch, angle, thickness) are not corrected.

use nalgebra::Matrix3;

use super::error::PolymerError;
use super::fields::ConfigFields;
use super::integrator::{ChainIntegrator, Mat3, Scheme, StepContext, SweepStats, ZERO3};
use super::noise::NoiseTable;
use super::observables::{kramers_term, stress_means_xx_yy_xy, StressEstimate};
use super::spring::Spring;

/// Which control variate (scene key `polymer.variance_reduction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VarianceReduction {
    /// No control variate (default).
    #[default]
    None,
    /// κ = 0 twin fields of the same spring law (Öttinger, van den Brule & Hulsen 1997).
    Equilibrium,
    /// Hookean fields with the same κ history, exact mean from the Rouse moments.
    Hookean,
}

impl VarianceReduction {
    /// The scene-file spelling.
    pub fn key(&self) -> &'static str {
        match self {
            VarianceReduction::None => "none",
            VarianceReduction::Equilibrium => "equilibrium",
            VarianceReduction::Hookean => "hookean",
        }
    }
}

/// Control-variate coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coefficient {
    /// A fixed c (1 is the unbiased standard choice).
    Fixed(f64),
    /// c* = Cov/Var from the same samples, per component and output (O(1/N_f) bias).
    Optimal,
}

fn to_na(k: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| k[i][j])
}

/// Exact discrete second moments Cₖ of every Rouse mode at every point (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct RouseMoments {
    scheme: Scheme,
    /// Rouse eigenvalues aₖ.
    ak: Vec<f64>,
    /// Cₖ per (point, mode), point-major.
    c: Vec<Matrix3<f64>>,
    points: usize,
}

impl RouseMoments {
    /// Moments of `beads`-bead chains at `points` points, Cₖ(0) = `c0`·I for every mode.
    pub fn new(points: usize, beads: usize, scheme: Scheme, c0: f64) -> Self {
        let ak = crate::analytic::rouse::rouse_eigenvalues(beads);
        let c = vec![Matrix3::identity() * c0; points * ak.len()];
        RouseMoments {
            scheme,
            ak,
            c,
            points,
        }
    }

    /// Number of points.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Number of Rouse modes M − 1.
    pub fn modes(&self) -> usize {
        self.ak.len()
    }

    /// One step of length `dt` (λ_H) with κⁿ = `kn[p]`, κⁿ⁺¹ = `kn1[p]` (λ_H units; slices of
    /// length 1 apply to every point).
    pub fn step(&mut self, kn: &[Mat3], kn1: &[Mat3], dt: f64) {
        let nm = self.ak.len();
        let id = Matrix3::<f64>::identity();
        let a = 0.25 * dt;
        for p in 0..self.points {
            let k0 = to_na(if kn.len() == 1 { &kn[0] } else { &kn[p] });
            let k1 = to_na(if kn1.len() == 1 { &kn1[0] } else { &kn1[p] });
            for (m, &ak) in self.ak.iter().enumerate() {
                let (l, r) = match self.scheme {
                    Scheme::Euler => (id, id * (1.0 - a * ak) + k0 * dt),
                    Scheme::SemiImplicit => {
                        (id * (1.0 + a * ak) - k1 * (0.5 * dt), id + k0 * (0.5 * dt))
                    }
                    Scheme::Trapezoidal => (
                        id * (1.0 + 0.5 * a * ak) - k1 * (0.5 * dt),
                        id * (1.0 - 0.5 * a * ak) + k0 * (0.5 * dt),
                    ),
                };
                // L is invertible whenever the field step is (ChainIntegrator::context checks it).
                let li = l
                    .try_inverse()
                    .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
                let c = &mut self.c[p * nm + m];
                let inner = r * *c * r.transpose() + id * (0.5 * ak * dt);
                let next = li * inner * li.transpose();
                // keep exact symmetry against round-off
                *c = (next + next.transpose()) * 0.5;
            }
        }
    }

    /// Σₖ Cₖ = Σᵢ ⟨**Q**ᵢ**Q**ᵢ⟩ at point `p`.
    pub fn sum(&self, p: usize) -> Matrix3<f64> {
        let nm = self.ak.len();
        self.c[p * nm..(p + 1) * nm]
            .iter()
            .fold(Matrix3::zeros(), |s, c| s + c)
    }

    /// Exact mean stress Σₖ Cₖ − (M − 1)**I** at point `p`, components (xx, yy, zz, xy, xz, yz).
    pub fn mean_stress(&self, p: usize) -> [f64; 6] {
        let s = self.sum(p);
        let n = self.ak.len() as f64;
        [
            s[(0, 0)] - n,
            s[(1, 1)] - n,
            s[(2, 2)] - n,
            s[(0, 1)],
            s[(0, 2)],
            s[(1, 2)],
        ]
    }

    /// Flat state for checkpoints (9 values per point and mode).
    pub fn to_flat(&self) -> Vec<f64> {
        self.c.iter().flat_map(|m| m.iter().copied()).collect()
    }

    /// Restore from [`RouseMoments::to_flat`]; false if the length does not match.
    pub fn set_flat(&mut self, v: &[f64]) -> bool {
        if v.len() != 9 * self.c.len() {
            return false;
        }
        for (m, ch) in self.c.iter_mut().zip(v.chunks_exact(9)) {
            *m = Matrix3::from_column_slice(ch);
        }
        true
    }
}

/// Per-field sample vector: Σ f**QQ** (xx, yy, zz, xy, xz, yz), N1 and N2 of it, and
/// Σ Q²/(M − 1).
const NQ: usize = 9;

#[inline]
fn field_samples(spring: &Spring, qx: &[f64], qy: &[f64], qz: &[f64], out: &mut [f64; NQ]) {
    *out = [0.0; NQ];
    let ns = qx.len();
    for i in 0..ns {
        let (x, y, z) = (qx[i], qy[i], qz[i]);
        let q2 = x * x + y * y + z * z;
        let k = kramers_term(spring.factor(q2), x, y, z);
        for c in 0..6 {
            out[c] += k[c];
        }
        out[8] += q2;
    }
    out[6] = out[0] - out[1];
    out[7] = out[1] - out[2];
    out[8] /= ns as f64;
}

/// Control fields, their integrator and their exact mean.
#[derive(Debug, Clone)]
pub struct ControlVariate {
    /// Which control variate.
    pub kind: VarianceReduction,
    /// Coefficient rule.
    pub coefficient: Coefficient,
    /// Integrator of the control fields (Hookean, or the main spring for `Equilibrium`).
    pub integ: ChainIntegrator,
    /// The control fields (same layout as the main fields; one point for `Equilibrium`).
    pub fields: ConfigFields,
    /// Exact Rouse moments (None: FENE equilibrium control, mean (M − 1)**I**).
    pub moments: Option<RouseMoments>,
    /// ⟨**QQ**⟩ per spring of the initial configurations (c₀).
    c0: f64,
}

impl ControlVariate {
    /// The control for main fields `main` (at their initial state) advanced by `main_integ`;
    /// None for [`VarianceReduction::None`]. The control fields are a copy of `main`.
    pub fn new(
        kind: VarianceReduction,
        main_integ: &ChainIntegrator,
        main: &ConfigFields,
    ) -> Option<Self> {
        let c0 = main_integ.spring.equilibrium_q2() / 3.0;
        let mut integ = main_integ.clone();
        let moments = match kind {
            VarianceReduction::None => return None,
            VarianceReduction::Hookean => {
                integ.spring = Spring::Hookean;
                Some(RouseMoments::new(
                    main.points,
                    main_integ.chain.beads,
                    main_integ.scheme,
                    c0,
                ))
            }
            VarianceReduction::Equilibrium => match main_integ.spring {
                // κ = 0 everywhere: one point's moments serve all points.
                Spring::Hookean => Some(RouseMoments::new(
                    1,
                    main_integ.chain.beads,
                    main_integ.scheme,
                    c0,
                )),
                Spring::Fene { .. } => None,
            },
        };
        // The equilibrium control sees κ = 0 everywhere and all points start from the same
        // fields (METHOD.md §2.2 rule 3), so one point's control fields serve every point.
        let fields = if kind == VarianceReduction::Equilibrium {
            let (qx, qy, qz) = main.point(0);
            ConfigFields {
                points: 1,
                fields: main.fields,
                springs: main.springs,
                qx: qx.to_vec(),
                qy: qy.to_vec(),
                qz: qz.to_vec(),
            }
        } else {
            main.clone()
        };
        Some(ControlVariate {
            kind,
            coefficient: Coefficient::Fixed(1.0),
            integ,
            fields,
            moments,
            c0,
        })
    }

    /// Advance the control fields and their mean by one step: `kn`, `kn1` are the main fields'
    /// κⁿ, κⁿ⁺¹ per point (λ_H units, length 1 = every point), `noise` the main fields' table.
    pub fn advance(
        &mut self,
        kn: &[Mat3],
        kn1: &[Mat3],
        dt: f64,
        noise: &NoiseTable,
        step: u64,
    ) -> Result<SweepStats, PolymerError> {
        let ctx: Vec<StepContext> = match self.kind {
            VarianceReduction::Equilibrium => {
                vec![self.integ.context(&ZERO3, &ZERO3, dt, step, 0)?]
            }
            _ => (0..kn.len())
                .map(|p| self.integ.context(&kn[p], &kn1[p], dt, step, p))
                .collect::<Result<_, _>>()?,
        };
        if let Some(m) = self.moments.as_mut() {
            match self.kind {
                VarianceReduction::Equilibrium => m.step(&[ZERO3], &[ZERO3], dt),
                _ => m.step(kn, kn1, dt),
            }
        }
        self.integ.advance(&mut self.fields, &ctx, noise, step)
    }

    /// Exact mean of the control's per-field samples at point `p`: Σ f**QQ** (6), N1, N2 and
    /// Σ Q²/(M−1).
    pub fn exact_mean(&self, p: usize) -> [f64; NQ] {
        let ns = self.fields.springs as f64;
        match &self.moments {
            Some(m) => {
                let s = m.sum(if m.points() == 1 { 0 } else { p });
                [
                    s[(0, 0)],
                    s[(1, 1)],
                    s[(2, 2)],
                    s[(0, 1)],
                    s[(0, 2)],
                    s[(1, 2)],
                    s[(0, 0)] - s[(1, 1)],
                    s[(1, 1)] - s[(2, 2)],
                    s.trace() / ns,
                ]
            }
            // FENE at equilibrium: equipartition ⟨f QQ⟩ = I per spring, ⟨Q²⟩ = 3b/(b+5).
            None => [ns, ns, ns, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0 * self.c0],
        }
    }

    /// Means of the control fields' τ_xx, τ_yy, τ_xy at point `p` (n k T; the one shared
    /// point for `Equilibrium`, see [`ControlVariate::shared_point`]).
    pub fn control_means_xx_yy_xy(&self, p: usize) -> [f64; 3] {
        let q = if self.shared_point() { 0 } else { p };
        let (cx, cy, cz) = self.fields.point(q);
        stress_means_xx_yy_xy(&self.integ.spring, self.fields.springs, cx, cy, cz)
    }

    /// Whether one point's control fields serve every point (`Equilibrium`).
    pub fn shared_point(&self) -> bool {
        self.fields.points == 1
    }

    /// The corrected τ_xx, τ_yy, τ_xy at point `p` (n k T) without standard errors, for the
    /// coupling's every-step stress: with a fixed coefficient c, x̄ − c (ȳ − μ), which is the
    /// mean of the corrected samples xₖ − c (yₖ − μ) of [`ControlVariate::corrected_stress`]
    /// rearranged (equal to round-off), in one pass over the main fields and no allocation.
    /// `ctrl` = [`ControlVariate::control_means_xx_yy_xy`] at `p` (computed once for a shared
    /// point). None for [`Coefficient::Optimal`], whose c needs the covariances.
    pub fn corrected_means_xx_yy_xy(
        &self,
        spring: &Spring,
        main: &ConfigFields,
        p: usize,
        ctrl: [f64; 3],
    ) -> Option<[f64; 3]> {
        if !matches!(self.coefficient, Coefficient::Fixed(_)) {
            return None;
        }
        let (mx, my, mz) = main.point(p);
        let x = stress_means_xx_yy_xy(spring, main.springs, mx, my, mz);
        self.corrected_means_from(x, p, ctrl)
    }

    /// [`ControlVariate::corrected_means_xx_yy_xy`] from the main fields' means `x`
    /// (τ_xx, τ_yy, τ_xy in n k T, as `stress_means_xx_yy_xy` gives them) at point `p`.
    pub fn corrected_means_from(&self, x: [f64; 3], p: usize, ctrl: [f64; 3]) -> Option<[f64; 3]> {
        let Coefficient::Fixed(c) = self.coefficient else {
            return None;
        };
        let mu = self.exact_mean(p);
        let ns = self.fields.springs as f64;
        let mu = [mu[0] - ns, mu[1] - ns, mu[3]];
        Some([0, 1, 2].map(|i| x[i] - c * (ctrl[i] - mu[i])))
    }

    /// Corrected stress estimate at point `p` of the main fields `main` (spring `spring`),
    /// SEs from the per-field corrected samples (see the module doc).
    pub fn corrected_stress(
        &self,
        spring: &Spring,
        main: &ConfigFields,
        p: usize,
    ) -> StressEstimate {
        self.corrected_stress_with(spring, main, p, self.coefficient)
    }

    /// [`ControlVariate::corrected_stress`] with an explicit coefficient rule.
    pub fn corrected_stress_with(
        &self,
        spring: &Spring,
        main: &ConfigFields,
        p: usize,
        coef: Coefficient,
    ) -> StressEstimate {
        let ns = main.springs;
        let nf = main.fields;
        let (mx, my, mz) = main.point(p);
        let (cx, cy, cz) = self
            .fields
            .point(if self.fields.points == 1 { 0 } else { p });
        let mut sm = vec![[0.0; NQ]; nf];
        let mut sc = vec![[0.0; NQ]; nf];
        for k in 0..nf {
            let r = k * ns..(k + 1) * ns;
            field_samples(
                spring,
                &mx[r.clone()],
                &my[r.clone()],
                &mz[r.clone()],
                &mut sm[k],
            );
            field_samples(
                &self.integ.spring,
                &cx[r.clone()],
                &cy[r.clone()],
                &cz[r],
                &mut sc[k],
            );
        }
        let mean_c = self.exact_mean(p);
        corrected_estimate(&sm, &sc, &mean_c, ns, coef)
    }
}

impl ControlVariate {
    /// Per-field corrected samples xₖ − c (yₖ − μ) of sample quantity `q` at point `p` with a
    /// fixed coefficient `c`, for batch (jackknife) statistics. Layout of `q`: 0–5 Σ f**QQ**
    /// (xx, yy, zz, xy, xz, yz; τ = mean − (M − 1) on the diagonal), 6 N1, 7 N2,
    /// 8 Σ Q²/(M − 1). Their mean is [`ControlVariate::corrected_stress_with`] with
    /// [`Coefficient::Fixed`]`(c)`.
    pub fn corrected_field_samples(
        &self,
        spring: &Spring,
        main: &ConfigFields,
        p: usize,
        q: usize,
        c: f64,
    ) -> Vec<f64> {
        assert!(q < NQ, "sample quantity {q} out of range 0..{NQ}");
        let ns = main.springs;
        let (mx, my, mz) = main.point(p);
        let (cx, cy, cz) = self
            .fields
            .point(if self.fields.points == 1 { 0 } else { p });
        let mu = self.exact_mean(p)[q];
        let (mut a, mut b) = ([0.0; NQ], [0.0; NQ]);
        (0..main.fields)
            .map(|k| {
                let r = k * ns..(k + 1) * ns;
                field_samples(
                    spring,
                    &mx[r.clone()],
                    &my[r.clone()],
                    &mz[r.clone()],
                    &mut a,
                );
                field_samples(
                    &self.integ.spring,
                    &cx[r.clone()],
                    &cy[r.clone()],
                    &cz[r],
                    &mut b,
                );
                a[q] - c * (b[q] - mu)
            })
            .collect()
    }
}

/// Means and SEs of the corrected samples xₖ[q] − c_q(yₖ[q] − μ_q) for every quantity q
/// (centred passes over the fields, no per-quantity allocation).
fn corrected_mean_se(
    x: &[[f64; NQ]],
    y: &[[f64; NQ]],
    mu: &[f64; NQ],
    coef: Coefficient,
) -> ([f64; NQ], [f64; NQ]) {
    let n = x.len() as f64;
    let (mut mx, mut my) = ([0.0; NQ], [0.0; NQ]);
    for (a, b) in x.iter().zip(y) {
        for q in 0..NQ {
            mx[q] += a[q];
            my[q] += b[q];
        }
    }
    for q in 0..NQ {
        mx[q] /= n;
        my[q] /= n;
    }
    let c = match coef {
        Coefficient::Fixed(c) => [c; NQ],
        Coefficient::Optimal => {
            let (mut sxy, mut syy) = ([0.0; NQ], [0.0; NQ]);
            for (a, b) in x.iter().zip(y) {
                for q in 0..NQ {
                    let (dx, dy) = (a[q] - mx[q], b[q] - my[q]);
                    sxy[q] += dx * dy;
                    syy[q] += dy * dy;
                }
            }
            let mut c = [0.0; NQ];
            for q in 0..NQ {
                c[q] = if syy[q] > 0.0 { sxy[q] / syy[q] } else { 0.0 };
            }
            c
        }
    };
    let mut m = [0.0; NQ];
    for q in 0..NQ {
        m[q] = mx[q] - c[q] * (my[q] - mu[q]);
    }
    let mut ss = [0.0; NQ];
    for (a, b) in x.iter().zip(y) {
        for q in 0..NQ {
            let d = (a[q] - mx[q]) - c[q] * (b[q] - my[q]);
            ss[q] += d * d;
        }
    }
    let mut se = [f64::NAN; NQ];
    if n >= 2.0 {
        for q in 0..NQ {
            se[q] = (ss[q] / (n - 1.0) / n).sqrt();
        }
    }
    (m, se)
}

/// The corrected [`StressEstimate`] from per-field samples of main (`sm`) and control (`sc`)
/// fields and the control's exact mean `mean_c` (layout of [`NQ`] samples).
fn corrected_estimate(
    sm: &[[f64; NQ]],
    sc: &[[f64; NQ]],
    mean_c: &[f64; NQ],
    springs: usize,
    coef: Coefficient,
) -> StressEstimate {
    let (m, se) = corrected_mean_se(sm, sc, mean_c, coef);
    let mut out = StressEstimate::default();
    for c in 0..6 {
        out.tau[c] = if c < 3 { m[c] - springs as f64 } else { m[c] };
        out.tau_se[c] = se[c];
    }
    (out.n1, out.n1_se) = (m[6], se[6]);
    (out.n2, out.n2_se) = (m[7], se[7]);
    (out.q2, out.q2_se) = (m[8], se[8]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polymer::Chain;

    fn shear(wi: f64) -> Mat3 {
        let mut k = ZERO3;
        k[0][1] = wi;
        k
    }

    /// Hookean main fields with the Hookean control: corrected = Rouse moments to round-off,
    /// with every scheme and M = 2, 4.
    #[test]
    fn hookean_control_is_exact() {
        for scheme in [Scheme::Euler, Scheme::SemiImplicit, Scheme::Trapezoidal] {
            for beads in [2, 4] {
                let integ = ChainIntegrator::new(Spring::Hookean, beads, scheme);
                let chain = Chain::new(beads);
                let mut f = ConfigFields::equilibrium(1, 64, &chain, &Spring::Hookean, 3);
                let mut cv = ControlVariate::new(VarianceReduction::Hookean, &integ, &f).unwrap();
                let mut noise = NoiseTable::new(64, &chain);
                let (k, dt) = (shear(2.0), 0.05);
                for step in 0..40 {
                    noise.fill(3, step, dt, &chain);
                    let ctx = integ.context(&k, &k, dt, step, 0).unwrap();
                    integ.advance(&mut f, &[ctx], &noise, step).unwrap();
                    cv.advance(&[k], &[k], dt, &noise, step).unwrap();
                }
                let e = cv.corrected_stress(&Spring::Hookean, &f, 0);
                let m = cv.moments.as_ref().unwrap().mean_stress(0);
                for c in 0..6 {
                    assert!(
                        (e.tau[c] - m[c]).abs() < 1e-9 * (1.0 + m[c].abs()),
                        "{scheme:?} M={beads} c={c}: {} vs {}",
                        e.tau[c],
                        m[c]
                    );
                    assert!(e.tau_se[c] < 1e-9 * (1.0 + m[c].abs()));
                }
            }
        }
    }

    /// FENE fields with the Hookean control after a few steps of shear.
    fn sheared_fene(kind: VarianceReduction) -> (ConfigFields, ControlVariate, Spring) {
        let sp = Spring::Fene { b: 50.0 };
        let integ = ChainIntegrator::new(sp, 2, Scheme::SemiImplicit);
        let chain = Chain::new(2);
        let mut f = ConfigFields::equilibrium(1, 128, &chain, &sp, 5);
        let mut cv = ControlVariate::new(kind, &integ, &f).unwrap();
        let mut noise = NoiseTable::new(128, &chain);
        let (k, dt) = (shear(1.0), 0.02);
        for step in 0..20 {
            noise.fill(5, step, dt, &chain);
            let ctx = integ.context(&k, &k, dt, step, 0).unwrap();
            integ.advance(&mut f, &[ctx], &noise, step).unwrap();
            cv.advance(&[k], &[k], dt, &noise, step).unwrap();
        }
        (f, cv, sp)
    }

    /// The per-field corrected samples average to the corrected estimate (c = 1, τ_xy), and
    /// their SD/√N_f is its SE.
    #[test]
    fn field_samples_average_to_the_corrected_estimate() {
        let (f, cv, sp) = sheared_fene(VarianceReduction::Hookean);
        let x = cv.corrected_field_samples(&sp, &f, 0, 3, 1.0);
        let e = cv.corrected_stress(&sp, &f, 0);
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let se = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        assert!((m - e.tau[3]).abs() < 1e-13, "{m} vs {}", e.tau[3]);
        assert!(
            (se - e.tau_se[3]).abs() < 1e-13 * (1.0 + se),
            "{se} vs {}",
            e.tau_se[3]
        );
    }

    /// The coupling's fast corrected means equal the full estimate's τ (both kinds, c = 1 and
    /// c = 0.7); the optimal coefficient has no fast form.
    #[test]
    fn fast_corrected_means_equal_the_estimate() {
        for kind in [VarianceReduction::Hookean, VarianceReduction::Equilibrium] {
            let (f, mut cv, sp) = sheared_fene(kind);
            for c in [1.0, 0.7] {
                cv.coefficient = Coefficient::Fixed(c);
                let e = cv.corrected_stress(&sp, &f, 0);
                let t = cv
                    .corrected_means_xx_yy_xy(&sp, &f, 0, cv.control_means_xx_yy_xy(0))
                    .unwrap();
                for (a, b) in t.iter().zip([e.tau[0], e.tau[1], e.tau[3]]) {
                    assert!(
                        (a - b).abs() < 1e-12 * (1.0 + b.abs()),
                        "{kind:?} c={c}: {a} vs {b}"
                    );
                }
            }
            cv.coefficient = Coefficient::Optimal;
            assert!(cv
                .corrected_means_xx_yy_xy(&sp, &f, 0, cv.control_means_xx_yy_xy(0))
                .is_none());
        }
    }

    /// A checkpoint snapshot restores the control exactly (through the checkpoint's serde
    /// format); a control of another kind with arrays of the same length refuses it.
    #[test]
    fn snapshot_round_trip_and_kind() {
        use crate::polymer::snapshot::ControlSnapshot;
        let (f, cv, sp) = sheared_fene(VarianceReduction::Hookean);
        let bytes = postcard::to_allocvec(&ControlSnapshot::of(&cv)).unwrap();
        let mut fresh = {
            let integ = ChainIntegrator::new(sp, 2, Scheme::SemiImplicit);
            let g = ConfigFields::equilibrium(1, 128, &Chain::new(2), &sp, 5);
            ControlVariate::new(VarianceReduction::Hookean, &integ, &g).unwrap()
        };
        let snap: ControlSnapshot = postcard::from_bytes(&bytes).unwrap();
        snap.restore(&mut fresh).unwrap();
        assert_eq!(fresh.fields.qx, cv.fields.qx);
        assert_eq!(fresh.moments, cv.moments);
        assert_eq!(
            fresh.corrected_stress(&sp, &f, 0).tau,
            cv.corrected_stress(&sp, &f, 0).tau
        );
        // an equilibrium control of the FENE fields (one point, same array lengths)
        let (_, mut other, _) = sheared_fene(VarianceReduction::Equilibrium);
        let snap: ControlSnapshot = postcard::from_bytes(&bytes).unwrap();
        let e = snap.restore(&mut other).unwrap_err().to_string();
        assert!(e.contains("variance_reduction"), "{e}");
    }

    /// The Rouse moments at κ = 0 with the trapezoidal scheme stay at I (it preserves N(0, I)).
    #[test]
    fn trapezoidal_equilibrium_is_stationary() {
        let mut m = RouseMoments::new(1, 5, Scheme::Trapezoidal, 1.0);
        for _ in 0..100 {
            m.step(&[ZERO3], &[ZERO3], 0.1);
        }
        let s = m.mean_stress(0);
        assert!(s.iter().all(|v| v.abs() < 1e-12), "{s:?}");
    }

    /// Optimal coefficient with perfectly correlated samples removes all variance; c = 1
    /// leaves the variance of x − y.
    #[test]
    fn optimal_coefficient_on_linear_samples() {
        let x: Vec<[f64; NQ]> = (0..100)
            .map(|i| [2.0 * (i as f64).sin() + 1.0; NQ])
            .collect();
        let y: Vec<[f64; NQ]> = (0..100).map(|i| [(i as f64).sin(); NQ]).collect();
        let mu = [0.0; NQ];
        let (m, se) = corrected_mean_se(&x, &y, &mu, Coefficient::Optimal);
        assert!(se.iter().all(|s| *s < 1e-12), "{se:?}");
        assert!(m.iter().all(|v| (v - 1.0).abs() < 1e-12), "{m:?}");
        let (m1, se1) = corrected_mean_se(&x, &y, &mu, Coefficient::Fixed(1.0));
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a[0] - b[0]).collect();
        let md = d.iter().sum::<f64>() / 100.0;
        let sd = (d.iter().map(|v| (v - md).powi(2)).sum::<f64>() / 99.0 / 100.0).sqrt();
        assert!((m1[0] - md).abs() < 1e-12 && (se1[0] - sd).abs() < 1e-12);
    }
}
