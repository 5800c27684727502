//! The SPH equations (METHOD.md §4.2, §4.4, §4.6): equation of state, sound speed, the rates
//! `dρ/dt` and `dv/dt`, and the velocity gradient `κ`.
//!
//! Notation: `x_ab = x_a − x_b` (minimum image), `v_ab = v_a − v_b`, `V_b = m_b/ρ_b`,
//! `∇_a W_ab = F(r_ab) x_ab` with `F = (dW/dr)/r` ([`crate::sph::kernel`]).
//!
//! **Continuity, not density summation.** The density is evolved with
//! `dρ_a/dt = Σ_b m_b v_ab · ∇_a W_ab` (METHOD.md eq. 1 in §4.2). Reasons: (i) on the initial
//! lattice a unidirectional flow `v = u(y) e_x` gives `dρ/dt = 0` exactly (the pairs `±x_ab`
//! in a row cancel), so the start-up is free of the spurious pressure that summation's
//! lattice-sum error (`Σ_b m_b W_ab ≠ ρ₀` at the `10⁻³` level, different next to walls)
//! would create; (ii) it needs no kernel value, only the gradient factor already stored in the
//! pair list; (iii) wall particles enter through their true velocity, which is what enforces
//! no-penetration. Its known drawback, slow drift of mass conservation in long free-surface
//! runs, does not arise in the periodic channel; the stability guard bounds `|ρ/ρ₀ − 1|`.
//!
//! **Momentum** (METHOD.md eq. 2 in §4.2), for a fluid particle `a`:
//!
//! `dv_a/dt = − Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇_a W_ab`
//! `          + Σ_b m_b (η_a + η_b) F_ab r_ab² / (ρ_a ρ_b (r_ab² + ε²h²)) v_ab`      (Morris 1997)
//! `          + Σ_b m_b (τ_a/ρ_a² + τ_b/ρ_b²) · ∇_a W_ab + f`,
//!
//! with the **solvent** viscosity `η_s` in the Morris term (`x_ab·∇_aW_ab = F r²`), and
//! `v_ab = β_aB (v_a − v_w)` for wall neighbours (Morris artificial velocity,
//! [`crate::sph::walls`]). The polymer term is skipped when every `τ_p` is zero.
//!
//! **The Morris regulariser.** Morris et al. write `x_ab·∇W/(r² + 0.01h²)` to avoid dividing by
//! zero; here `x_ab·∇W/r² = F(r)` is evaluated in closed form and is finite at `r = 0`, so the
//! default is `ε = 0`. Keeping `ε² = 0.01` lowers the effective lattice viscosity by a
//! resolution-independent 0.6 % (quintic, `h = Δx`) or 1.5 % (Wendland C2, `h = 1.5Δx`):
//! computed as `Σ_b V_b (−F) y_ab² r²/(r² + ε²h²)` on the lattice, which is 1.0008 / 0.9974
//! for `ε = 0` and 0.9940 / 0.9849 for `ε² = 0.01`. [`FluidParams::viscous_epsilon`] restores it.
//!
//! **Velocity gradient** (METHOD.md §4.2), at fluid particles:
//!
//! `K_a = Σ_b V_b (v_b − v_a) ⊗ ∇_a W_ab`, and with the first-order correction (default on)
//! `κ_a = K_a L_a`, `L_a = M_a⁻¹`, `M_a = Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab`,
//!
//! so `κ_a^{αβ} = Σ_γ K_a^{αγ} L_a^{γβ}` approximates `∂v_α/∂x_β`. If the neighbour data are
//! exactly linear, `v_b − v_a = G (x_b − x_a)`, then `K_a = G M_a` and `κ_a = G` to round-off,
//! for any neighbour configuration with invertible `M_a`. Wall particles enter with the
//! Morris artificial velocity, `v_b − v_a = −β_aB (v_a − v_w)`, which for the default
//! `β_max` is the exact linear extension of a profile linear in the wall-normal coordinate;
//! hence `κ` is exact next to walls for linear shear (`verification/sph_velocity_gradient.rs`).
//! `M_a` is symmetric here (`∇W ∥ x_ab`).

use super::kernel::Kernel;
use super::neighbors::{NeighborList, PAR_MIN_LEN};
use super::particles::Particles;
use super::walls::WallSet;
use super::SphError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Equation of state `p(ρ)` (METHOD.md §4.4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum EquationOfState {
    /// Morris (1997): `p = c² (ρ − ρ₀)`.
    Linear,
    /// Tait (Monaghan 1994, Batchelor): `p = (ρ₀ c²/γ) [(ρ/ρ₀)^γ − 1]`, usually `γ = 7`.
    Tait {
        /// Exponent `γ ≥ 1`.
        gamma: f64,
    },
}

impl EquationOfState {
    /// Pressure at density `rho` for reference density `rho0` and sound speed `c`.
    #[inline(always)]
    pub fn pressure(self, rho: f64, rho0: f64, c: f64) -> f64 {
        match self {
            EquationOfState::Linear => c * c * (rho - rho0),
            EquationOfState::Tait { gamma } => rho0 * c * c / gamma * ((rho / rho0).powf(gamma) - 1.0),
        }
    }
}

/// Inputs of the sound-speed rule of METHOD.md §4.4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoundSpeedInputs {
    /// Velocity scale `U`.
    pub velocity: f64,
    /// Length scale `L`.
    pub length: f64,
    /// Total kinematic viscosity `ν₀ = η₀/ρ₀`.
    pub kinematic_viscosity: f64,
    /// Body-force magnitude per unit mass `|f|`.
    pub body_force: f64,
    /// Polymer elastic modulus `G_p` (0 for a Newtonian fluid).
    pub elastic_modulus: f64,
    /// Reference density `ρ₀`.
    pub rho0: f64,
    /// Target relative density variation `δ` (0.01).
    pub delta: f64,
}

/// Sound speed `c = √max{U²/δ, ν₀U/(Lδ), |f|L/δ, G_p/(ρ₀δ)}` (METHOD.md §4.4; the last
/// entry is the elastic shear-wave speed squared over `δ`).
pub fn sound_speed(inp: &SoundSpeedInputs) -> Result<f64, SphError> {
    let checks = [
        ("velocity", inp.velocity, true),
        ("length", inp.length, false),
        ("kinematic_viscosity", inp.kinematic_viscosity, true),
        ("body_force", inp.body_force, true),
        ("g_p", inp.elastic_modulus, true),
        ("rho0", inp.rho0, false),
        ("delta", inp.delta, false),
    ];
    for (name, v, zero_ok) in checks {
        let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
        if !ok {
            return Err(super::invalid(
                name,
                v,
                if zero_ok { "must be finite and non-negative" } else { "must be positive and finite" },
            ));
        }
    }
    let d = inp.delta;
    let c2 = (inp.velocity * inp.velocity / d)
        .max(inp.kinematic_viscosity * inp.velocity / (inp.length * d))
        .max(inp.body_force * inp.length / d)
        .max(inp.elastic_modulus / (inp.rho0 * d));
    if !(c2 > 0.0) {
        return Err(super::invalid("sound_speed", c2, "all velocity, viscosity, force and modulus scales are zero"));
    }
    Ok(c2.sqrt())
}

/// Material and discretisation parameters of the fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidParams {
    /// Reference density `ρ₀` (= Re in the units of METHOD.md §1.4).
    pub rho0: f64,
    /// Solvent viscosity `η_s` (= β), used in the Morris viscous term.
    pub eta_s: f64,
    /// Sound speed `c`.
    pub sound_speed: f64,
    /// Equation of state.
    pub eos: EquationOfState,
    /// Body force per unit mass `f` (Poiseuille: `(8/Re, 0)`).
    pub body_force: [f64; 2],
    /// Kernel family.
    pub kernel: Kernel,
    /// Smoothing length `h`.
    pub h: f64,
    /// Apply the first-order correction `κ ← K M⁻¹` (default on).
    pub kappa_correction: bool,
    /// Regulariser `ε` of the Morris term, `r² + ε² h²` (default 0; Morris used 0.1).
    pub viscous_epsilon: f64,
}

impl FluidParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<(), SphError> {
        let pos = |name, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(super::invalid(name, v, "must be positive and finite"))
            }
        };
        pos("rho0", self.rho0)?;
        pos("sound_speed", self.sound_speed)?;
        pos("h", self.h)?;
        if !(self.eta_s.is_finite() && self.eta_s >= 0.0) {
            return Err(super::invalid("eta_s", self.eta_s, "must be finite and non-negative"));
        }
        if !(self.viscous_epsilon.is_finite() && self.viscous_epsilon >= 0.0) {
            return Err(super::invalid("viscous_epsilon", self.viscous_epsilon, "must be finite and non-negative"));
        }
        if !(self.body_force[0].is_finite() && self.body_force[1].is_finite()) {
            return Err(super::invalid("body_force", format!("{:?}", self.body_force), "must be finite"));
        }
        if let EquationOfState::Tait { gamma } = self.eos {
            if !(gamma.is_finite() && gamma >= 1.0) {
                return Err(super::invalid("tait_gamma", gamma, "must be finite and at least 1"));
            }
        }
        Ok(())
    }

    /// Pressure from the equation of state.
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.eos.pressure(rho, self.rho0, self.sound_speed)
    }
}

/// Time derivatives of all particles: `dρ/dt` (fluid and wall) and `dv/dt` (fluid; zero at
/// wall particles, which move rigidly).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rates {
    /// `dρ/dt`.
    pub drho: Vec<f64>,
    /// `dv_x/dt`.
    pub ax: Vec<f64>,
    /// `dv_y/dt`.
    pub ay: Vec<f64>,
}

impl Rates {
    /// Zeroed rates for `n` particles.
    pub fn new(n: usize) -> Self {
        Rates {
            drho: vec![0.0; n],
            ax: vec![0.0; n],
            ay: vec![0.0; n],
        }
    }
}

/// Compute [`Rates`] for every particle (formulas in the module documentation). Wall particles
/// get `dρ/dt` from their fluid neighbours only (wall–wall pairs of one rigid wall contribute
/// nothing). `nl` must be built on the current positions; `out` is resized if needed.
/// Parallel gather over particles: bit-identical for any number of threads.
pub fn compute_rates(
    particles: &Particles,
    nl: &NeighborList,
    walls: &WallSet,
    params: &FluidParams,
    out: &mut Rates,
) {
    let n = particles.len();
    out.drho.resize(n, 0.0);
    out.ax.resize(n, 0.0);
    out.ay.resize(n, 0.0);
    let polymer = particles.has_polymer_stress();
    let eps2 = params.viscous_epsilon * params.viscous_epsilon * params.h * params.h;
    let ctx = RateCtx {
        p: particles,
        nl,
        walls,
        params,
        n_fluid: particles.fluid_count(),
        eps2,
    };
    let iter = (
        out.drho.par_iter_mut(),
        out.ax.par_iter_mut(),
        out.ay.par_iter_mut(),
    )
        .into_par_iter()
        .enumerate()
        .with_min_len(PAR_MIN_LEN);
    match (polymer, eps2 > 0.0) {
        (false, false) => iter.for_each(|(a, o)| write3(o, ctx.rates::<false, false>(a))),
        (true, false) => iter.for_each(|(a, o)| write3(o, ctx.rates::<true, false>(a))),
        (false, true) => iter.for_each(|(a, o)| write3(o, ctx.rates::<false, true>(a))),
        (true, true) => iter.for_each(|(a, o)| write3(o, ctx.rates::<true, true>(a))),
    }
}

#[inline(always)]
fn write3(o: (&mut f64, &mut f64, &mut f64), v: (f64, f64, f64)) {
    *o.0 = v.0;
    *o.1 = v.1;
    *o.2 = v.2;
}

struct RateCtx<'a> {
    p: &'a Particles,
    nl: &'a NeighborList,
    walls: &'a WallSet,
    params: &'a FluidParams,
    n_fluid: usize,
    eps2: f64,
}

impl RateCtx<'_> {
    #[inline(always)]
    fn rates<const POLYMER: bool, const EPS: bool>(&self, a: usize) -> (f64, f64, f64) {
        let p = self.p;
        let pairs = self.nl.of(a);
        let (vxa, vya) = (p.vx[a], p.vy[a]);
        if a >= self.n_fluid {
            // Wall particle: continuity only, from fluid neighbours.
            let mut drho = 0.0;
            for pr in pairs {
                let b = pr.j as usize;
                if b >= self.n_fluid {
                    continue;
                }
                drho += p.mass[b] * pr.f * ((vxa - p.vx[b]) * pr.dx + (vya - p.vy[b]) * pr.dy);
            }
            return (drho, 0.0, 0.0);
        }
        let rho_a = p.rho[a];
        let inv_rho_a = 1.0 / rho_a;
        let pa = p.p[a] * inv_rho_a * inv_rho_a;
        let two_eta_over_rho_a = 2.0 * self.params.eta_s * inv_rho_a;
        let (txa, tya, tyya) = if POLYMER {
            let s = inv_rho_a * inv_rho_a;
            (p.tau_xx[a] * s, p.tau_xy[a] * s, p.tau_yy[a] * s)
        } else {
            (0.0, 0.0, 0.0)
        };
        let ya = p.y[a];
        let (mut drho, mut ax, mut ay) = (0.0, 0.0, 0.0);
        for pr in pairs {
            let b = pr.j as usize;
            let mb = p.mass[b];
            let inv_rho_b = 1.0 / p.rho[b];
            let gx = pr.f * pr.dx;
            let gy = pr.f * pr.dy;
            let dvx = vxa - p.vx[b];
            let dvy = vya - p.vy[b];
            drho += mb * (dvx * gx + dvy * gy);
            // Pressure.
            let pt = mb * (pa + p.p[b] * inv_rho_b * inv_rho_b);
            ax -= pt * gx;
            ay -= pt * gy;
            // Morris viscous term; wall neighbours carry the artificial velocity.
            let mut visc = mb * two_eta_over_rho_a * inv_rho_b * pr.f;
            if EPS {
                let r2 = pr.dx * pr.dx + pr.dy * pr.dy;
                visc *= r2 / (r2 + self.eps2);
            }
            if b >= self.n_fluid {
                let beta = self.walls.beta(p.kind[b], ya, p.y[b]);
                // v_a − v_B = β (v_a − v_w) with v_w = (vx_b, vy_b) the wall's velocity.
                visc *= beta;
            }
            ax += visc * dvx;
            ay += visc * dvy;
            if POLYMER {
                let s = inv_rho_b * inv_rho_b;
                let txx = txa + p.tau_xx[b] * s;
                let txy = tya + p.tau_xy[b] * s;
                let tyy = tyya + p.tau_yy[b] * s;
                ax += mb * (txx * gx + txy * gy);
                ay += mb * (txy * gx + tyy * gy);
            }
        }
        let f = self.params.body_force;
        (drho, ax + f[0], ay + f[1])
    }
}

/// Threshold on the normalised determinant `4 det M/(tr M)²` below which the correction matrix
/// is treated as singular (its condition number is then above ~ 4·10⁸).
pub const SINGULAR_NORMALISED_DET: f64 = 1e-8;

/// Compute `κ` at every fluid particle (formulas in the module documentation) into the
/// particles' `k??` arrays; wall particles get `κ = 0`. `det` receives the normalised
/// determinant `4 det M_a/(tr M_a)²` per fluid particle (resized to the fluid count; 1 for
/// `M_a ∝ I`, 0 for a singular matrix; 1 when the correction is off).
///
/// Fails with [`SphError::SingularCorrection`] (naming the lowest offending index and `step`)
/// if the correction is on and the normalised determinant is `≤ 10⁻⁸` somewhere (`κ` is then
/// NaN there).
pub fn velocity_gradient(
    particles: &mut Particles,
    nl: &NeighborList,
    walls: &WallSet,
    params: &FluidParams,
    det: &mut Vec<f64>,
    step: u64,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    det.resize(n_fluid, 0.0);
    let Particles {
        x,
        y,
        vx,
        vy,
        rho,
        mass,
        kind,
        kxx,
        kxy,
        kyx,
        kyy,
        ..
    } = particles;
    let (y, vx, vy, rho, mass, kind): (&[f64], &[f64], &[f64], &[f64], &[f64], &[_]) =
        (y, vx, vy, rho, mass, kind);
    let correct = params.kappa_correction;
    for k in [&mut *kxx, &mut *kxy, &mut *kyx, &mut *kyy] {
        k[n_fluid..].iter_mut().for_each(|v| *v = 0.0);
    }
    (
        kxx[..n_fluid].par_iter_mut(),
        kxy[..n_fluid].par_iter_mut(),
        kyx[..n_fluid].par_iter_mut(),
        kyy[..n_fluid].par_iter_mut(),
        det.par_iter_mut(),
    )
        .into_par_iter()
        .enumerate()
        .with_min_len(PAR_MIN_LEN)
        .for_each(|(a, (oxx, oxy, oyx, oyy, odet))| {
            let (vxa, vya, ya) = (vx[a], vy[a], y[a]);
            let (mut kxx_, mut kxy_, mut kyx_, mut kyy_) = (0.0, 0.0, 0.0, 0.0);
            let (mut mxx, mut mxy, mut myy) = (0.0, 0.0, 0.0);
            for pr in nl.of(a) {
                let b = pr.j as usize;
                let vb = mass[b] / rho[b];
                let (dvx, dvy) = if b < n_fluid {
                    (vx[b] - vxa, vy[b] - vya)
                } else {
                    let beta = walls.beta(kind[b], ya, y[b]);
                    (-beta * (vxa - vx[b]), -beta * (vya - vy[b]))
                };
                let gx = vb * pr.f * pr.dx;
                let gy = vb * pr.f * pr.dy;
                kxx_ += dvx * gx;
                kxy_ += dvx * gy;
                kyx_ += dvy * gx;
                kyy_ += dvy * gy;
                // (x_b − x_a) = −(dx, dy).
                mxx -= pr.dx * gx;
                mxy -= pr.dx * gy;
                myy -= pr.dy * gy;
            }
            if correct {
                let d = mxx * myy - mxy * mxy;
                let tr = mxx + myy;
                let nd = 4.0 * d / (tr * tr);
                *odet = nd;
                if nd > SINGULAR_NORMALISED_DET {
                    let inv = 1.0 / d;
                    let (ixx, ixy, iyy) = (myy * inv, -mxy * inv, mxx * inv);
                    *oxx = kxx_ * ixx + kxy_ * ixy;
                    *oxy = kxx_ * ixy + kxy_ * iyy;
                    *oyx = kyx_ * ixx + kyy_ * ixy;
                    *oyy = kyx_ * ixy + kyy_ * iyy;
                } else {
                    *oxx = f64::NAN;
                    *oxy = f64::NAN;
                    *oyx = f64::NAN;
                    *oyy = f64::NAN;
                }
            } else {
                *odet = 1.0;
                *oxx = kxx_;
                *oxy = kxy_;
                *oyx = kyx_;
                *oyy = kyy_;
            }
        });
    if correct {
        for (a, &d) in det.iter().enumerate() {
            if !(d > SINGULAR_NORMALISED_DET) {
                return Err(SphError::SingularCorrection {
                    step,
                    index: a,
                    x: x[a],
                    y: y[a],
                    det: d,
                });
            }
        }
    }
    Ok(())
}
