//! The slowest even decaying eigenmode of the unsteady Stokes equations in a plane channel
//! with no-slip walls, periodic in `x` (the reference of the SPH case `sph_stokes_mode_decay`).
//!
//! Channel `0 < y < 1`, period `L_x` in `x`, `k = 2π/L_x`, `y' = y − ½`. The stream function
//! `ψ = cos(kx) φ(y') e^{−σt}` with
//!
//! `φ(y') = cosh(k y')/cosh(k/2) − cos(m y')/cos(m/2)`
//!
//! solves `(∂_t − ν∇²)∇²ψ = 0` for `σ = ν (k² + m²)`: the `cosh` part is harmonic (`∇² = 0`), the
//! `cos` part an eigenfunction of `∇²` with eigenvalue `−(k² + m²)`. `φ(±½) = 0` by construction
//! and `φ'(±½) = 0` is the root condition
//!
//! `k tanh(k/2) + m tan(m/2) = 0`,
//!
//! whose first root lies in `(π, 2π)` (there `m tan(m/2)` rises monotonically from `−∞` to 0
//! while the left term is a positive constant), so bisection brackets it. Velocities
//! `u = ∂ψ/∂y = cos(kx) φ'(y')`, `v = −∂ψ/∂x = k sin(kx) φ(y')`, times `e^{−σt}`; the pressure
//! balancing the harmonic part, `ρ ∂_t v_h = −∇p` (the `cos` part needs none), is
//! `p = ρ σ sinh(k y')/cosh(k/2) sin(kx) e^{−σt}`.
//!
//! Also provided: the share of the viscous dissipation carried by the `v` component,
//! `D_v/D = ∫|∇v|² / ∫(|∇u|² + |∇v|²)`; since `σ/ν` is the Rayleigh quotient
//! `∫|∇u|²/∫|u|²` of the Stokes operator, scaling the viscous term of the `y` momentum equation
//! by `1 + ε` changes `σ` by `ε D_v/D` to first order.

/// The slowest even mode for wavenumber `k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StokesChannelMode {
    /// Streamwise wavenumber `k = 2π/L_x`.
    pub k: f64,
    /// Transverse wavenumber `m ∈ (π, 2π)`, root of `k tanh(k/2) + m tan(m/2) = 0`.
    pub m: f64,
}

/// `k tanh(k/2) + m tan(m/2)`, zero at the mode's `m`.
pub fn root_function(k: f64, m: f64) -> f64 {
    k * (0.5 * k).tanh() + m * (0.5 * m).tan()
}

impl StokesChannelMode {
    /// The mode for `k > 0` (bisection on `(π, 2π)` to round-off). Panics if `k` is not
    /// positive and finite.
    pub fn new(k: f64) -> Self {
        assert!(k.is_finite() && k > 0.0, "k must be positive and finite");
        let pi = std::f64::consts::PI;
        // f → −∞ as m → π⁺, f(2π⁻) = k tanh(k/2) > 0, monotone in between.
        let (mut lo, mut hi) = (pi * (1.0 + 1e-15), 2.0 * pi * (1.0 - 1e-15));
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if root_function(k, mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        StokesChannelMode {
            k,
            m: 0.5 * (lo + hi),
        }
    }

    /// The mode of a channel periodic with period `lx` (`k = 2π/lx`).
    pub fn for_period(lx: f64) -> Self {
        Self::new(2.0 * std::f64::consts::PI / lx)
    }

    /// Decay rate `σ = ν (k² + m²)` of the amplitude for kinematic viscosity `nu`.
    pub fn decay_rate(&self, nu: f64) -> f64 {
        nu * (self.k * self.k + self.m * self.m)
    }

    /// `φ` and its first four derivatives at `y' = y − ½`.
    pub fn phi_derivatives(&self, yp: f64) -> [f64; 5] {
        let (k, m) = (self.k, self.m);
        let ch = (0.5 * k).cosh();
        let cm = (0.5 * m).cos();
        let (c, s) = ((k * yp).cosh() / ch, (k * yp).sinh() / ch);
        let (co, si) = ((m * yp).cos() / cm, (m * yp).sin() / cm);
        [
            c - co,
            k * s + m * si,
            k * k * c + m * m * co,
            k.powi(3) * s - m.powi(3) * si,
            k.powi(4) * c - m.powi(4) * co,
        ]
    }

    /// `φ(y')`.
    pub fn phi(&self, yp: f64) -> f64 {
        self.phi_derivatives(yp)[0]
    }

    /// Velocity `(u, v)` of unit amplitude at `(x, y)` (channel coordinates, `0 < y < 1`), at
    /// `t = 0`.
    pub fn velocity(&self, x: f64, y: f64) -> [f64; 2] {
        let d = self.phi_derivatives(y - 0.5);
        let kx = self.k * x;
        [kx.cos() * d[1], self.k * kx.sin() * d[0]]
    }

    /// Pressure of unit amplitude at `(x, y)` for density `rho` and kinematic viscosity `nu`,
    /// at `t = 0` (zero mean; the harmonic part's balance, see the module documentation).
    pub fn pressure(&self, x: f64, y: f64, rho: f64, nu: f64) -> f64 {
        let s = (self.k * (y - 0.5)).sinh() / (0.5 * self.k).cosh();
        rho * self.decay_rate(nu) * s * (self.k * x).sin()
    }

    /// Largest speed `|(u, v)|` of the unit-amplitude mode (sampled on a fine grid in `y`;
    /// `|u|` peaks at `cos(kx) = ±1`, `|v|` at `sin(kx) = ±1`, so the largest of the two
    /// component maxima, which is what is returned).
    pub fn max_speed(&self) -> f64 {
        let n = 4000;
        let mut m: f64 = 0.0;
        for i in 0..=n {
            let d = self.phi_derivatives(-0.5 + i as f64 / n as f64);
            m = m.max(d[1].abs()).max((self.k * d[0]).abs());
        }
        m
    }

    /// `(∫|∇u|², ∫|∇v|², ∫|u|²)` over one period and the channel height, by composite Simpson
    /// quadrature in `y` with `n` (even) intervals (`x` averages of `cos²`, `sin²` are `½`).
    pub fn integrals(&self, n: usize) -> (f64, f64, f64) {
        let n = n.max(2) + n % 2;
        let k2 = self.k * self.k;
        let (mut gu, mut gv, mut e) = (0.0, 0.0, 0.0);
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let d = self.phi_derivatives(-0.5 + i as f64 / n as f64);
            // u = cos φ': |∇u|² = k² sin² φ'² + cos² φ''²; v = k sin φ: k²(k² cos² φ² + sin² φ'²).
            gu += w * (k2 * d[1] * d[1] + d[2] * d[2]);
            gv += w * k2 * (k2 * d[0] * d[0] + d[1] * d[1]);
            e += w * (d[1] * d[1] + k2 * d[0] * d[0]);
        }
        let s = 0.5 / (3.0 * n as f64);
        (gu * s, gv * s, e * s)
    }

    /// Share `D_v/D` of the viscous dissipation carried by `v` (see the module documentation).
    pub fn dissipation_share_v(&self) -> f64 {
        let (gu, gv, _) = self.integrals(20_000);
        gv / (gu + gv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const KS: [f64; 5] = [0.3, PI, 2.0 * PI, 4.0 * PI, 30.0];

    /// The root lies in (π, 2π) and satisfies the equation to round-off (relative to the size
    /// of its terms).
    #[test]
    fn root_satisfies_equation() {
        for k in KS {
            let md = StokesChannelMode::new(k);
            assert!(md.m > PI && md.m < 2.0 * PI, "k = {k}: m = {}", md.m);
            let scale = k * (0.5 * k).tanh();
            let r = root_function(k, md.m);
            assert!(r.abs() < 1e-12 * scale.max(1.0), "k = {k}: residual {r}");
        }
        // Long-wave limit: k → 0 gives tan(m/2) → 0⁻, m → 2π; short waves m → π⁺.
        assert!(StokesChannelMode::new(1e-3).m > 2.0 * PI - 1e-3);
        assert!(StokesChannelMode::new(200.0).m < PI + 0.05);
    }

    /// No-slip and no-penetration at both walls: `φ = φ' = 0` at `y' = ±½` to 1e-12 (relative to
    /// the size of `φ'` inside).
    #[test]
    fn boundary_conditions_hold() {
        for k in KS {
            let md = StokesChannelMode::new(k);
            let scale = md.max_speed() / k.max(1.0);
            for yp in [-0.5, 0.5] {
                let d = md.phi_derivatives(yp);
                assert!(d[0].abs() < 1e-12, "k = {k}, y' = {yp}: phi = {}", d[0]);
                assert!(
                    d[1].abs() < 1e-12 * scale.max(1.0),
                    "k = {k}, y' = {yp}: phi' = {}",
                    d[1]
                );
            }
        }
    }

    /// The derivatives agree with central differences, and `ψ` solves the Stokes eigen
    /// problem `∇⁴ψ = −(k² + m²)∇²ψ`, i.e. `φ'''' − 2k²φ'' + k⁴φ = −(k² + m²)(φ'' − k²φ)`.
    #[test]
    fn solves_the_stokes_eigenproblem() {
        for k in [PI, 2.0 * PI, 4.0 * PI] {
            let md = StokesChannelMode::new(k);
            let (k2, s) = (k * k, k * k + md.m * md.m);
            for i in 0..=20 {
                let yp = -0.5 + i as f64 / 20.0;
                let d = md.phi_derivatives(yp);
                let h = 1e-5;
                for j in 0..4 {
                    let fd =
                        (md.phi_derivatives(yp + h)[j] - md.phi_derivatives(yp - h)[j]) / (2.0 * h);
                    let tol = 1e-6 * (1.0 + d[j + 1].abs() + d[j].abs() * k);
                    assert!((fd - d[j + 1]).abs() < tol, "k = {k}, y' = {yp}, order {j}");
                }
                let lhs = d[4] - 2.0 * k2 * d[2] + k2 * k2 * d[0];
                let rhs = -s * (d[2] - k2 * d[0]);
                assert!(
                    (lhs - rhs).abs() < 1e-10 * (d[4].abs() + s * s),
                    "k = {k}, y' = {yp}"
                );
            }
        }
    }

    /// `σ/ν` is the Rayleigh quotient `∫|∇u|²/∫|u|²` (an independent check of `m` and of the
    /// quadrature used for the dissipation share).
    #[test]
    fn rayleigh_quotient_is_the_decay_rate() {
        for k in [PI, 2.0 * PI, 4.0 * PI] {
            let md = StokesChannelMode::new(k);
            let (gu, gv, e) = md.integrals(20_000);
            let q = (gu + gv) / e;
            let want = md.decay_rate(1.0);
            assert!((q - want).abs() < 1e-9 * want, "k = {k}: {q} vs {want}");
            let share = md.dissipation_share_v();
            assert!(share > 0.0 && share < 1.0);
        }
    }

    /// The pressure balances the harmonic part: `∂_x p = ρσ φ_h' cos(kx)` (central
    /// difference), and the velocity is divergence free (`∂_x u + ∂_y v = 0`).
    #[test]
    fn pressure_and_divergence() {
        let md = StokesChannelMode::new(2.0 * PI);
        let (rho, nu, h) = (3.0, 0.5, 1e-6);
        let sigma = md.decay_rate(nu);
        for (x, y) in [(0.1, 0.2), (0.37, 0.5), (0.8, 0.93)] {
            let dpdx =
                (md.pressure(x + h, y, rho, nu) - md.pressure(x - h, y, rho, nu)) / (2.0 * h);
            let k = md.k;
            let yp = y - 0.5;
            let phih1 = k * (k * yp).sinh() / (0.5 * k).cosh();
            let want = rho * sigma * phih1 * (k * x).cos();
            assert!((dpdx - want).abs() < 1e-6 * (1.0 + want.abs()));
            let dudx = (md.velocity(x + h, y)[0] - md.velocity(x - h, y)[0]) / (2.0 * h);
            let dvdy = (md.velocity(x, y + h)[1] - md.velocity(x, y - h)[1]) / (2.0 * h);
            assert!((dudx + dvdy).abs() < 1e-6 * (1.0 + dudx.abs()));
        }
    }
}
