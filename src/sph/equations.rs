//! The SPH equations (METHOD.md §4.2, §4.4, §4.6): equation of state, sound speed, the rates
//! `dρ/dt` and `dv/dt`, and the velocity gradient `κ`.
//!
//! Notation: `x_ab = x_a − x_b` (minimum image), `v_ab = v_a − v_b`, `V_b = m_b/ρ_b`,
//! `∇_a W_ab = F(r_ab) x_ab` with `F = (dW/dr)/r` ([`crate::sph::kernel`]).
//!
//! **Continuity, not density summation.** The density is evolved with
//! `dρ_a/dt = Σ_b m_b v_ab · ∇_a W_ab` (METHOD.md eq. 1 in §4.2). Reasons: (i) on the initial
//! lattice a unidirectional flow `v = u(y) e_x` gives `dρ/dt = 0` exactly (the pairs `±x_ab`
//! in a row cancel; once the rows have slid past each other the sums fluctuate, measured
//! `|ρ/ρ₀ − 1| ≤ 1.5·10⁻⁴` in the channel tests), so the start-up is free of the spurious
//! pressure that summation's lattice-sum error would create (`Σ_b m_b W_ab/ρ₀ − 1 = 6·10⁻⁵`
//! for the quintic, `5·10⁻³` for Wendland C2 with `h = 1.5Δx`, and different next to walls);
//! (ii) it needs no kernel value, only the gradient factor already stored in the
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
//! `v_ab = β_aB (v_a − v_w)` for wall neighbours (Morris artificial velocity along the local
//! normal of the neighbour's boundary, [`crate::sph::walls`]). The polymer term is skipped when every `τ_p` is zero.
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
use super::neighbors::{gather_loop, use_parallel_min, NeighborList, Pair, PAR_MIN_CHUNK};
use super::particles::{ParticleKind, Particles};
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
            EquationOfState::Tait { gamma } => {
                rho0 * c * c / gamma * ((rho / rho0).powf(gamma) - 1.0)
            }
        }
    }
}

/// Default safety factor of [`BackgroundPressure::Tension`]: the background pressure is kept
/// at 1.5 × the largest principal polymer stress seen so far.
///
/// Why (measured 2026-12-15, start-up Poiseuille, Hookean dumbbells, (Re, Wi, β) = (1, 1, 0.5),
/// 16 across, N_f = 200, substeps 5, to t = 12, largest principal τ_p ≈ 16 at the walls): with
/// `p_b = 0` the largest bin-averaged |v| grows from 1e-4 U at t = 5 to 6e-2 U at t = 7 (the
/// tensile instability of SPH: the total stress −p I + τ_p is tensile along the streamlines);
/// `p_b = 5` (below the tension) delays it to t ≈ 11; `p_b = 20` keeps |v| ≤ 2.6e-4 U to t = 12
/// with the steady centreline speed and wall stress within the N_f = 200 noise; a large
/// `p_b = ρ₀c² = 800` (Morris's p = c²ρ) is stable too but biases the centreline speed by
/// −3.6 % (the background pressure acts on the lattice disorder); Monaghan's artificial stress
/// (ε = 0.2) is stable but biases it by +4.5 %.
pub const TENSION_SAFETY: f64 = 1.5;

/// How the uniform background pressure `p_b` of the equation of state is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum BackgroundPressure {
    /// A fixed value (η₀U/L).
    Fixed(f64),
    /// `p_b = factor × max_a σ₁(τ_p,a)` (σ₁ the largest principal value of the polymer
    /// stress over all fluid particles), raised whenever the polymer stress is updated and
    /// never lowered, so the total stress `−p I + τ_p` stays compressive (no tensile
    /// instability). Zero for a Newtonian fluid.
    Tension {
        /// Safety factor (default [`TENSION_SAFETY`]).
        factor: f64,
    },
}

impl Default for BackgroundPressure {
    fn default() -> Self {
        BackgroundPressure::Tension {
            factor: TENSION_SAFETY,
        }
    }
}

/// Largest principal value of the 2-D stresses `(xx, xy, yy)` over all entries (0 if none
/// is positive).
pub fn max_principal_stress(xx: &[f64], xy: &[f64], yy: &[f64]) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..xx.len() {
        let mean = 0.5 * (xx[i] + yy[i]);
        let half = 0.5 * (xx[i] - yy[i]);
        m = m.max(mean + (half * half + xy[i] * xy[i]).sqrt());
    }
    m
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
                if zero_ok {
                    "must be finite and non-negative"
                } else {
                    "must be positive and finite"
                },
            ));
        }
    }
    let d = inp.delta;
    let c2 = (inp.velocity * inp.velocity / d)
        .max(inp.kinematic_viscosity * inp.velocity / (inp.length * d))
        .max(inp.body_force * inp.length / d)
        .max(inp.elastic_modulus / (inp.rho0 * d));
    if c2.is_nan() || c2 <= 0.0 {
        return Err(super::invalid(
            "sound_speed",
            c2,
            "all velocity, viscosity, force and modulus scales are zero",
        ));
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
    /// Uniform background pressure `p_b` added to the equation of state (default 0).
    pub background_pressure: f64,
    /// Monaghan (2000) artificial-stress coefficient `ε_a` (METHOD.md §4.3; 0 = off).
    pub artificial_stress: f64,
    /// Lattice spacing `Δx` (the reference distance of the artificial stress).
    pub spacing: f64,
    /// Time integration of the Morris term: in the rates (explicit, default) or by the
    /// implicit solve of [`crate::sph::implicit`] (then [`compute_rates`] omits it).
    pub viscosity: crate::sph::implicit::Viscosity,
}

/// Exponent `n` of Monaghan's artificial-stress factor `f_ab^n`, `f_ab = W(r_ab)/W(Δx)`.
pub const ARTIFICIAL_STRESS_EXPONENT: i32 = 4;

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
            return Err(super::invalid(
                "eta_s",
                self.eta_s,
                "must be finite and non-negative",
            ));
        }
        if !(self.viscous_epsilon.is_finite() && self.viscous_epsilon >= 0.0) {
            return Err(super::invalid(
                "viscous_epsilon",
                self.viscous_epsilon,
                "must be finite and non-negative",
            ));
        }
        for (name, v) in [
            ("background_pressure", self.background_pressure),
            ("artificial_stress", self.artificial_stress),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(super::invalid(name, v, "must be finite and non-negative"));
            }
        }
        if !(self.body_force[0].is_finite() && self.body_force[1].is_finite()) {
            return Err(super::invalid(
                "body_force",
                format!("{:?}", self.body_force),
                "must be finite",
            ));
        }
        self.viscosity.validate()?;
        if let EquationOfState::Tait { gamma } = self.eos {
            if !(gamma.is_finite() && gamma >= 1.0) {
                return Err(super::invalid(
                    "tait_gamma",
                    gamma,
                    "must be finite and at least 1",
                ));
            }
        }
        Ok(())
    }

    /// Pressure from the equation of state.
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.eos.pressure(rho, self.rho0, self.sound_speed) + self.background_pressure
    }

    /// The density of pressure `p`, the inverse of [`FluidParams::pressure`]:
    /// `ρ₀ + (p − p_b)/c²` (linear) or `ρ₀ [1 + γ(p − p_b)/(ρ₀c²)]^{1/γ}` (Tait).
    pub fn density(&self, p: f64) -> f64 {
        let c2 = self.sound_speed * self.sound_speed;
        let dp = p - self.background_pressure;
        match self.eos {
            EquationOfState::Linear => self.rho0 + dp / c2,
            EquationOfState::Tait { gamma } => {
                self.rho0 * (1.0 + gamma * dp / (self.rho0 * c2)).powf(1.0 / gamma)
            }
        }
    }
}

/// Time derivatives of one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rate {
    /// `dρ/dt`.
    pub drho: f64,
    /// `dv_x/dt` (zero at wall particles, which move rigidly).
    pub ax: f64,
    /// `dv_y/dt`.
    pub ay: f64,
}

/// Rates of all particles plus the per-particle scratch of [`compute_rates`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rates {
    /// One row per particle.
    pub rows: Vec<Rate>,
    /// Scratch: the neighbour data.
    nbr: Vec<NbrData>,
    /// Scratch: Monaghan's artificial stress `R = (R_xx, R_xy, R_yy)` per particle.
    art: Vec<[f64; 3]>,
}

/// Monaghan's (2000) artificial stress of one particle (METHOD.md §4.3): with the total
/// stress `σ = −p I + τ_p` rotated to its principal axes, `R'_ii = −ε_a σ'_ii/ρ²` where
/// `σ'_ii > 0` (tension) and 0 otherwise, rotated back.
pub fn artificial_stress(eps: f64, p: f64, rho: f64, txx: f64, txy: f64, tyy: f64) -> [f64; 3] {
    let (sxx, sxy, syy) = (txx - p, txy, tyy - p);
    let mean = 0.5 * (sxx + syy);
    let half = 0.5 * (sxx - syy);
    let rad = (half * half + sxy * sxy).sqrt();
    let (s1, s2) = (mean + rad, mean - rad);
    // Principal direction of s1: angle θ with tan 2θ = 2σxy/(σxx − σyy).
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (theta.cos(), theta.sin());
    let k = -eps / (rho * rho);
    let r1 = if s1 > 0.0 { k * s1 } else { 0.0 };
    let r2 = if s2 > 0.0 { k * s2 } else { 0.0 };
    [
        c * c * r1 + s * s * r2,
        c * s * (r1 - r2),
        s * s * r1 + c * c * r2,
    ]
}

/// What the pair loops read about a neighbour `b`, packed into one cache line (one gather per
/// pair instead of one per array).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct NbrData {
    vx: f64,
    vy: f64,
    mass: f64,
    /// `V_b = m_b/ρ_b`.
    vol: f64,
    /// `p_b/ρ_b²`.
    p_rho2: f64,
    /// Depth `d_B = −d_S(x_B)` of a wall particle below its boundary `S` (0 for fluid).
    wall_depth: f64,
    /// `x` of the wall particle's periodic image next to its boundary
    /// ([`WallSet::image`]); a fluid neighbour `a` is at `(wall_x + x_ab, y_a)` in that frame.
    wall_x: f64,
    /// The wall particle's boundary (0 for fluid).
    boundary: u32,
}

fn pack_neighbor_data(p: &Particles, walls: &WallSet, out: &mut Vec<NbrData>) {
    out.resize(p.len(), NbrData::default());
    gather_loop!(
        p.len(),
        min_len = PAR_MIN_CHUNK,
        out.par_iter_mut().enumerate(),
        out.iter_mut().enumerate(),
        |(i, o): (usize, &mut NbrData)| *o = neighbor_data(p, walls, i)
    );
}

#[inline(always)]
fn neighbor_data(p: &Particles, walls: &WallSet, i: usize) -> NbrData {
    let (wall_depth, wall_x, boundary) = match p.kind[i] {
        ParticleKind::Fluid => (0.0, 0.0, 0),
        ParticleKind::Wall(id) => {
            let q = walls.image(id, [p.x[i], p.y[i]]);
            (-walls.shape(id).signed_distance(q), q[0], id as u32)
        }
    };
    let rho = p.rho[i];
    NbrData {
        vx: p.vx[i],
        vy: p.vy[i],
        mass: p.mass[i],
        vol: p.mass[i] / rho,
        p_rho2: p.p[i] / (rho * rho),
        wall_depth,
        wall_x,
        boundary,
    }
}

/// Signed distance `d_a` of fluid particle `a` (at `y_a`, pair separation `x_ab = (dx, dy)`)
/// from wall neighbour `B`'s boundary: `a` is at `(x̂_B + dx, y_a)` in the frame of `B`'s image.
/// For a horizontal plane this is `±(y_a − y_w)` with the operations of the plane channel.
#[inline(always)]
fn wall_pair_distance(walls: &WallSet, nb: &NbrData, dx: f64, ya: f64) -> f64 {
    walls
        .shape(nb.boundary as u8)
        .signed_distance([nb.wall_x + dx, ya])
}

impl Rates {
    /// Empty rates (resized by [`compute_rates`]).
    pub fn new() -> Self {
        Self::default()
    }
}

/// Compute the [`Rates`] of every particle (formulas in the module documentation). Wall
/// particles get `dρ/dt` from their fluid neighbours only (wall–wall pairs of one rigid wall
/// contribute nothing). `nl` must be up to date with the current positions. Gather over
/// particles (parallel when worthwhile): bit-identical for any number of threads. With
/// [`crate::sph::Viscosity::Implicit`] in `params` the Morris term is left out (the
/// integrator solves it implicitly).
pub fn compute_rates(
    particles: &Particles,
    nl: &NeighborList,
    walls: &WallSet,
    params: &FluidParams,
    wall_velocity: Option<&[[f64; 2]]>,
    out: &mut Rates,
) {
    let n = particles.len();
    out.rows.resize(n, Rate::default());
    let Rates { rows, nbr, art } = out;
    let (ctx, polymer) = rate_context(particles, nl, walls, params, wall_velocity, nbr, art);
    let eps2 = ctx.eps2;
    macro_rules! run {
        ($poly:literal, $eps:literal, $visc:literal) => {
            gather_loop!(
                n,
                rows.par_iter_mut().enumerate(),
                rows.iter_mut().enumerate(),
                move |(a, o): (usize, &mut Rate)| *o = ctx.rates::<$poly, $eps, $visc>(a)
            )
        };
    }
    match (polymer, eps2 > 0.0, !params.viscosity.is_implicit()) {
        (false, false, true) => run!(false, false, true),
        (true, false, true) => run!(true, false, true),
        (false, true, true) => run!(false, true, true),
        (true, true, true) => run!(true, true, true),
        (false, _, false) => run!(false, false, false),
        (true, _, false) => run!(true, false, false),
    }
}

/// Fill the per-particle scratch (neighbour data, artificial stress) and build the context
/// of the pair terms; also returns whether any particle carries polymer stress.
fn rate_context<'a>(
    particles: &'a Particles,
    nl: &'a NeighborList,
    walls: &'a WallSet,
    params: &'a FluidParams,
    wall_velocity: Option<&'a [[f64; 2]]>,
    nbr: &'a mut Vec<NbrData>,
    art: &'a mut Vec<[f64; 3]>,
) -> (RateCtx<'a>, bool) {
    let n = particles.len();
    pack_neighbor_data(particles, walls, nbr);
    let polymer = particles.has_polymer_stress();
    let eps2 = params.viscous_epsilon * params.viscous_epsilon * params.h * params.h;
    art.clear();
    if params.artificial_stress > 0.0 {
        let e = params.artificial_stress;
        art.extend((0..n).map(|i| {
            artificial_stress(
                e,
                particles.p[i],
                particles.rho[i],
                particles.tau_xx[i],
                particles.tau_xy[i],
                particles.tau_yy[i],
            )
        }));
    }
    let w_dx = params.kernel.value(params.spacing, params.h);
    let ctx = RateCtx {
        p: particles,
        nl,
        walls,
        params,
        nbr,
        n_fluid: particles.fluid_count(),
        eps2,
        art,
        inv_w_dx: 1.0 / w_dx,
        wall_velocity,
    };
    (ctx, polymer)
}

/// The force one boundary's wall particles receive from the fluid, by part (units of force
/// per unit length, `η₀U`, in the scene's units). Each part is
/// `F_S = −Σ_{a fluid} Σ_{B ∈ S} m_a t_aB`, `t_aB` the pair's acceleration term of that part in
/// `a`'s momentum equation ([`compute_rates`]): the pair forces are equal and opposite
/// (pressure, polymer and artificial stress are symmetric in `a, b`; the viscous force is the
/// one the wall's artificial velocity exerts on the fluid), so this is the force of the fluid
/// on the body, the sum of the pairwise forces that the momentum equation uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundaryForce {
    /// Pressure part `(F_x, F_y)`.
    pub pressure: [f64; 2],
    /// Solvent (Morris viscous) part.
    pub viscous: [f64; 2],
    /// Polymer-stress part.
    pub polymer: [f64; 2],
    /// Monaghan artificial-stress part (zero when off).
    pub artificial: [f64; 2],
}

impl BoundaryForce {
    /// The total force `(F_x, F_y)`.
    pub fn total(&self) -> [f64; 2] {
        let mut f = [0.0; 2];
        for k in 0..2 {
            f[k] = self.pressure[k] + self.viscous[k] + self.polymer[k] + self.artificial[k];
        }
        f
    }
}

/// The force of the fluid on every boundary ([`BoundaryForce`]), one entry per boundary of
/// `walls`, from the same pair terms as [`compute_rates`] at the same state. Serial over the
/// fluid particles in index order (deterministic); cost one pass over the fluid pairs, so
/// call it at output times. `scratch` is resized as needed.
pub fn boundary_forces(
    particles: &Particles,
    nl: &NeighborList,
    walls: &WallSet,
    params: &FluidParams,
    wall_velocity: Option<&[[f64; 2]]>,
    scratch: &mut Rates,
) -> Vec<BoundaryForce> {
    let mut out = vec![BoundaryForce::default(); walls.boundaries.len()];
    let Rates { nbr, art, .. } = scratch;
    let (ctx, polymer) = rate_context(particles, nl, walls, params, wall_velocity, nbr, art);
    let eps = ctx.eps2 > 0.0;
    for a in 0..ctx.n_fluid {
        let me = ctx.fluid_side(a);
        for pr in nl.of(a) {
            let b = pr.j as usize;
            if b < ctx.n_fluid {
                continue;
            }
            let t = match (polymer, eps) {
                (false, false) => ctx.pair_terms::<false, false>(&me, pr),
                (true, false) => ctx.pair_terms::<true, false>(&me, pr),
                (false, true) => ctx.pair_terms::<false, true>(&me, pr),
                (true, true) => ctx.pair_terms::<true, true>(&me, pr),
            };
            let m = particles.mass[a];
            let f = &mut out[ctx.nbr[b].boundary as usize];
            for k in 0..2 {
                f.pressure[k] -= m * t.pressure[k];
                f.viscous[k] -= m * t.viscous[k];
                f.polymer[k] -= m * t.polymer[k];
                f.artificial[k] -= m * t.artificial[k];
            }
        }
    }
    out
}

struct RateCtx<'a> {
    p: &'a Particles,
    nl: &'a NeighborList,
    walls: &'a WallSet,
    params: &'a FluidParams,
    nbr: &'a [NbrData],
    n_fluid: usize,
    eps2: f64,
    /// Artificial stress per particle (empty when off).
    art: &'a [[f64; 3]],
    /// `1/W(Δx)`.
    inv_w_dx: f64,
    /// Extended wall-particle velocities for the viscous term (`None`: Morris per pair).
    wall_velocity: Option<&'a [[f64; 2]]>,
}

impl RateCtx<'_> {
    #[inline(always)]
    fn rates<const POLYMER: bool, const EPS: bool, const VISC: bool>(&self, a: usize) -> Rate {
        let pairs = self.nl.of(a);
        let me = self.nbr[a];
        let (vxa, vya) = (me.vx, me.vy);
        if a >= self.n_fluid {
            // Wall particle: continuity only, from fluid neighbours.
            let mut drho = 0.0;
            for pr in pairs {
                let b = pr.j as usize;
                if b >= self.n_fluid {
                    continue;
                }
                let nb = &self.nbr[b];
                drho += nb.mass * pr.f * ((vxa - nb.vx) * pr.dx + (vya - nb.vy) * pr.dy);
            }
            return Rate {
                drho,
                ax: 0.0,
                ay: 0.0,
            };
        }
        let me_a = self.fluid_side_with::<POLYMER>(a);
        let (mut drho, mut ax, mut ay) = (0.0, 0.0, 0.0);
        for pr in pairs {
            let t = self.pair_terms::<POLYMER, EPS>(&me_a, pr);
            drho += t.drho;
            // The same additions in the same order as one accumulation per term.
            ax += t.pressure[0];
            ay += t.pressure[1];
            if VISC {
                ax += t.viscous[0];
                ay += t.viscous[1];
            }
            if POLYMER {
                ax += t.polymer[0];
                ay += t.polymer[1];
            }
            if !self.art.is_empty() {
                ax += t.artificial[0];
                ay += t.artificial[1];
            }
        }
        let f = self.params.body_force;
        Rate {
            drho,
            ax: ax + f[0],
            ay: ay + f[1],
        }
    }

    /// The fluid particle `a`'s side of its pair terms.
    #[inline(always)]
    fn fluid_side_with<const POLYMER: bool>(&self, a: usize) -> FluidSide {
        let p = self.p;
        let me = self.nbr[a];
        let inv_rho_a = 1.0 / p.rho[a];
        let (txa, tya, tyya) = if POLYMER {
            let s = inv_rho_a * inv_rho_a;
            (p.tau_xx[a] * s, p.tau_xy[a] * s, p.tau_yy[a] * s)
        } else {
            (0.0, 0.0, 0.0)
        };
        FluidSide {
            a,
            vxa: me.vx,
            vya: me.vy,
            pa: me.p_rho2,
            two_eta_over_rho_a: 2.0 * self.params.eta_s * inv_rho_a,
            txa,
            tya,
            tyya,
            ya: p.y[a],
        }
    }

    /// [`RateCtx::fluid_side_with`] with the polymer terms (zero stress gives zero terms).
    fn fluid_side(&self, a: usize) -> FluidSide {
        self.fluid_side_with::<true>(a)
    }

    /// The terms of pair `(a, b)` in fluid particle `a`'s rates (module documentation):
    /// `m_b v_ab·∇W` for the density and, per unit mass of `a`, the pressure, Morris viscous,
    /// polymer and artificial-stress accelerations. One definition serves the rates and the
    /// forces on the boundaries ([`boundary_forces`]).
    #[inline(always)]
    fn pair_terms<const POLYMER: bool, const EPS: bool>(
        &self,
        me: &FluidSide,
        pr: &super::neighbors::Pair,
    ) -> PairTerms {
        let p = self.p;
        let b = pr.j as usize;
        let nb = &self.nbr[b];
        let gx = pr.f * pr.dx;
        let gy = pr.f * pr.dy;
        let dvx = me.vxa - nb.vx;
        let dvy = me.vya - nb.vy;
        let drho = nb.mass * (dvx * gx + dvy * gy);
        // Pressure: −m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W.
        let pt = nb.mass * (me.pa + nb.p_rho2);
        let pressure = [-(pt * gx), -(pt * gy)];
        // Morris: m_b 2η_s F/(ρ_a ρ_b) v_ab = (2η_s/ρ_a) V_b F v_ab.
        let mut visc = me.two_eta_over_rho_a * nb.vol * pr.f;
        if EPS {
            let r2 = pr.dx * pr.dx + pr.dy * pr.dy;
            visc *= r2 / (r2 + self.eps2);
        }
        let (mut dvx_v, mut dvy_v) = (dvx, dvy);
        if b >= self.n_fluid {
            if let Some(wv) = self.wall_velocity {
                // Wall neighbour with its extended velocity.
                let v = wv[b - self.n_fluid];
                dvx_v = me.vxa - v[0];
                dvy_v = me.vya - v[1];
            } else {
                // Wall neighbour: v_a − v_B = β (v_a − v_w), v_w = (vx_b, vy_b).
                let da = wall_pair_distance(self.walls, nb, pr.dx, me.ya);
                visc *= self.walls.beta_from_distances(da, nb.wall_depth);
            }
        }
        let viscous = [visc * dvx_v, visc * dvy_v];
        let polymer = if POLYMER {
            let ir = 1.0 / p.rho[b];
            let s = ir * ir;
            let txx = me.txa + p.tau_xx[b] * s;
            let txy = me.tya + p.tau_xy[b] * s;
            let tyy = me.tyya + p.tau_yy[b] * s;
            [
                nb.mass * (txx * gx + txy * gy),
                nb.mass * (txy * gx + tyy * gy),
            ]
        } else {
            [0.0; 2]
        };
        let artificial = if !self.art.is_empty() {
            // Monaghan: m_b f_ab⁴ (R_a + R_b)·∇W, f_ab = W(r)/W(Δx).
            let r = (pr.dx * pr.dx + pr.dy * pr.dy).sqrt();
            let fab = self.params.kernel.value(r, self.params.h) * self.inv_w_dx;
            let fn_ = fab.powi(ARTIFICIAL_STRESS_EXPONENT);
            let (ra, rb) = (self.art[me.a], self.art[b]);
            let m = nb.mass * fn_;
            [
                m * ((ra[0] + rb[0]) * gx + (ra[1] + rb[1]) * gy),
                m * ((ra[1] + rb[1]) * gx + (ra[2] + rb[2]) * gy),
            ]
        } else {
            [0.0; 2]
        };
        PairTerms {
            drho,
            pressure,
            viscous,
            polymer,
            artificial,
        }
    }
}

/// What a pair's terms need of the fluid particle `a` (computed once per particle).
struct FluidSide {
    a: usize,
    vxa: f64,
    vya: f64,
    /// `p_a/ρ_a²`.
    pa: f64,
    /// `2η_s/ρ_a`.
    two_eta_over_rho_a: f64,
    /// `τ_p,a/ρ_a²` (zeros without polymer).
    txa: f64,
    tya: f64,
    tyya: f64,
    ya: f64,
}

/// One pair's contributions to fluid particle `a`'s rates ([`RateCtx::pair_terms`]).
#[derive(Clone, Copy, Debug)]
struct PairTerms {
    drho: f64,
    pressure: [f64; 2],
    viscous: [f64; 2],
    polymer: [f64; 2],
    artificial: [f64; 2],
}

/// Threshold on the normalised determinant `4 det M/(tr M)²` below which the correction matrix
/// is treated as singular (its condition number is then above ~ 4·10⁸).
pub const SINGULAR_NORMALISED_DET: f64 = 1e-8;

/// `κ` and the normalised correction determinant of one fluid particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GradientRow {
    /// `κ_xx`.
    pub kxx: f64,
    /// `κ_xy`.
    pub kxy: f64,
    /// `κ_yx`.
    pub kyx: f64,
    /// `κ_yy`.
    pub kyy: f64,
    /// `4 det M/(tr M)²` (1 when the correction is off).
    pub det: f64,
}

/// Scratch of [`velocity_gradient`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GradientScratch {
    /// One row per fluid particle (the last result).
    pub rows: Vec<GradientRow>,
    nbr: Vec<NbrData>,
}

/// Compute `κ` at every fluid particle (formulas in the module documentation) into the
/// particles' `k??` arrays; wall particles get `κ = 0`. `scratch.rows` receives, per fluid
/// particle, `κ` and the normalised determinant `4 det M_a/(tr M_a)²` (1 for `M_a ∝ I`, 0 for a
/// singular matrix; 1 when the correction is off).
///
/// Fails with [`SphError::SingularCorrection`] (naming the lowest offending index and `step`)
/// if the correction is on and the normalised determinant is `≤ 10⁻⁸` somewhere (`κ` is then
/// NaN there).
pub fn velocity_gradient(
    particles: &mut Particles,
    nl: &NeighborList,
    walls: &WallSet,
    params: &FluidParams,
    wall_velocity: Option<&[[f64; 2]]>,
    scratch: &mut GradientScratch,
    step: u64,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    {
        let (ctx, rows) = gradient_pass(particles, walls, params, wall_velocity, scratch);
        gather_loop!(
            n_fluid,
            rows.par_iter_mut().enumerate(),
            rows.iter_mut().enumerate(),
            move |(a, o): (usize, &mut GradientRow)| *o = ctx.row(a, nl.of(a))
        );
    }
    finish_gradient(particles, &scratch.rows, params.kappa_correction, step)
}

/// Pack the neighbour data for `κ` at the current state and size `scratch.rows`; returns the
/// per-particle evaluator and the rows to fill (one per fluid particle), for
/// [`velocity_gradient`] or a pass fused into the pair refresh
/// ([`crate::sph::neighbors::NeighborList::update_with`]). Then call [`finish_gradient`].
pub(crate) fn gradient_pass<'a>(
    particles: &'a Particles,
    walls: &'a WallSet,
    params: &FluidParams,
    wall_velocity: Option<&'a [[f64; 2]]>,
    scratch: &'a mut GradientScratch,
) -> (GradientCtx<'a>, &'a mut [GradientRow]) {
    let n_fluid = particles.fluid_count();
    let GradientScratch { rows, nbr } = scratch;
    rows.resize(n_fluid, GradientRow::default());
    pack_neighbor_data(particles, walls, nbr);
    (
        GradientCtx {
            y: &particles.y,
            nbr,
            walls,
            wall_velocity,
            n_fluid,
            correct: params.kappa_correction,
        },
        rows,
    )
}

/// What the `κ` of one fluid particle reads.
#[derive(Clone, Copy)]
pub(crate) struct GradientCtx<'a> {
    y: &'a [f64],
    nbr: &'a [NbrData],
    walls: &'a WallSet,
    wall_velocity: Option<&'a [[f64; 2]]>,
    n_fluid: usize,
    correct: bool,
}

impl GradientCtx<'_> {
    /// `κ` and the normalised determinant of fluid particle `a` with neighbours `pairs`.
    #[inline(always)]
    pub(crate) fn row(&self, a: usize, pairs: &[Pair]) -> GradientRow {
        let (nbr, walls, n_fluid) = (self.nbr, self.walls, self.n_fluid);
        let (vxa, vya, ya) = (nbr[a].vx, nbr[a].vy, self.y[a]);
        let (mut kxx, mut kxy, mut kyx, mut kyy) = (0.0, 0.0, 0.0, 0.0);
        let (mut mxx, mut mxy, mut myy) = (0.0, 0.0, 0.0);
        for pr in pairs {
            let b = pr.j as usize;
            let nb = &nbr[b];
            let (mut dvx, mut dvy) = (nb.vx - vxa, nb.vy - vya);
            if let (true, Some(wv)) = (b >= n_fluid, self.wall_velocity) {
                // Extended wall velocity (one value per wall particle).
                let v = wv[b - n_fluid];
                dvx = v[0] - vxa;
                dvy = v[1] - vya;
            } else if b >= n_fluid {
                // Wall: v_B − v_a = −β (v_a − v_w) = β (v_w − v_a).
                let da = wall_pair_distance(walls, nb, pr.dx, ya);
                let beta = walls.beta_from_distances(da, nb.wall_depth);
                dvx *= beta;
                dvy *= beta;
            }
            let w = nb.vol * pr.f;
            let gx = w * pr.dx;
            let gy = w * pr.dy;
            kxx += dvx * gx;
            kxy += dvx * gy;
            kyx += dvy * gx;
            kyy += dvy * gy;
            // (x_b − x_a) = −(dx, dy).
            mxx -= pr.dx * gx;
            mxy -= pr.dx * gy;
            myy -= pr.dy * gy;
        }
        if self.correct {
            let d = mxx * myy - mxy * mxy;
            let tr = mxx + myy;
            let nd = 4.0 * d / (tr * tr);
            if nd > SINGULAR_NORMALISED_DET {
                let inv = 1.0 / d;
                let (ixx, ixy, iyy) = (myy * inv, -mxy * inv, mxx * inv);
                GradientRow {
                    kxx: kxx * ixx + kxy * ixy,
                    kxy: kxx * ixy + kxy * iyy,
                    kyx: kyx * ixx + kyy * ixy,
                    kyy: kyx * ixy + kyy * iyy,
                    det: nd,
                }
            } else {
                GradientRow {
                    kxx: f64::NAN,
                    kxy: f64::NAN,
                    kyx: f64::NAN,
                    kyy: f64::NAN,
                    det: nd,
                }
            }
        } else {
            GradientRow {
                kxx,
                kxy,
                kyx,
                kyy,
                det: 1.0,
            }
        }
    }
}

/// One fluid particle's row and `κ` entries in [`finish_gradient`].
type KappaItem<'a> = (
    &'a GradientRow,
    (&'a mut f64, (&'a mut f64, (&'a mut f64, &'a mut f64))),
);

/// Write the `κ` rows into the particles' `k??` arrays (wall particles get `κ = 0`) and check
/// the correction determinants (the error of [`velocity_gradient`]).
pub(crate) fn finish_gradient(
    particles: &mut Particles,
    rows: &[GradientRow],
    correct: bool,
    step: u64,
) -> Result<(), SphError> {
    let n_fluid = particles.fluid_count();
    let Particles {
        kxx, kxy, kyx, kyy, ..
    } = particles;
    let body = |(r, (xx, (xy, (yx, yy)))): KappaItem| {
        *xx = r.kxx;
        *xy = r.kxy;
        *yx = r.kyx;
        *yy = r.kyy;
    };
    if use_parallel_min(n_fluid, PAR_MIN_CHUNK) {
        rows.par_iter()
            .zip(
                kxx.par_iter_mut().zip(
                    kxy.par_iter_mut()
                        .zip(kyx.par_iter_mut().zip(kyy.par_iter_mut())),
                ),
            )
            .with_min_len(PAR_MIN_CHUNK)
            .for_each(body);
    } else {
        rows.iter()
            .zip(
                kxx.iter_mut()
                    .zip(kxy.iter_mut().zip(kyx.iter_mut().zip(kyy.iter_mut()))),
            )
            .for_each(body);
    }
    for k in [kxx, kxy, kyx, kyy] {
        k[n_fluid..].iter_mut().for_each(|v| *v = 0.0);
    }
    if correct {
        let bad = |r: &GradientRow| r.det.is_nan() || r.det <= SINGULAR_NORMALISED_DET;
        let any = if use_parallel_min(n_fluid, PAR_MIN_CHUNK) {
            rows.par_iter().with_min_len(PAR_MIN_CHUNK).any(bad)
        } else {
            rows.iter().any(bad)
        };
        if any {
            let a = rows.iter().position(bad).unwrap_or(0);
            return Err(SphError::SingularCorrection {
                step,
                index: a,
                x: particles.x[a],
                y: particles.y[a],
                det: rows[a].det,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::{ChannelConfig, ChannelSim};

    /// A 20-across Couette channel at rest (`Re = 1`, so `ρ₀ = 1`).
    fn channel() -> ChannelSim {
        ChannelSim::new(&ChannelConfig::couette(1.0, 20)).expect("channel")
    }

    fn rates_of(sim: &ChannelSim) -> Rates {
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
        r
    }

    /// Fluid particles at least one kernel support (3 rows) away from both walls.
    fn interior(sim: &ChannelSim) -> Vec<usize> {
        let y = sim.particles().y();
        (0..sim.fluid_count())
            .filter(|&i| y[i] > 0.2 && y[i] < 0.8)
            .collect()
    }

    /// Morris term, interior: for `v_x = y²`, `dv_x/dt = (η_s/ρ) ∇²v_x = 2`. The lattice sum of
    /// the quintic gives the Laplacian to its lattice-sum error (`1.0008`, see the module docs),
    /// so the tolerance is `2e-3` relative; a wrong factor 2 in `η_a + η_b` would be 100 %.
    #[test]
    fn viscous_term_gives_laplacian() {
        let mut sim = channel();
        let p = sim.particles_mut();
        for i in 0..p.fluid_count() {
            let y = p.y()[i];
            p.vx_mut()[i] = y * y;
        }
        sim.refresh().expect("refresh");
        let r = rates_of(&sim);
        for a in interior(&sim) {
            let Rate { ax, ay, .. } = r.rows[a];
            assert!((ax - 2.0).abs() < 2e-3 * 2.0, "particle {a}: ax = {ax}");
            assert!(ay.abs() < 1e-10, "particle {a}: ay = {ay}");
        }
    }

    /// Pressure term, interior: for `ρ = ρ₀(1 + ε(y − ½))`, `p = c²(ρ − ρ₀)`, the acceleration is
    /// `−∂_y p/ρ = −c²ρ₀ε/ρ`. Tolerance `1e-2` relative: lattice-sum error `1e-3` plus the
    /// `O(ε) = 1e-3` mismatch between `V = m/ρ` and the lattice cell. A sign error is 200 %.
    #[test]
    fn pressure_term_gives_minus_gradient() {
        let mut sim = channel();
        let eps = 1e-3;
        let (rho0, c) = (
            sim.system().params().rho0,
            sim.system().params().sound_speed,
        );
        let p = sim.particles_mut();
        for i in 0..p.len() {
            let rho = rho0 * (1.0 + eps * (p.y()[i] - 0.5));
            p.rho_mut()[i] = rho;
            p.p_mut()[i] = c * c * (rho - rho0);
        }
        sim.refresh().expect("refresh");
        let r = rates_of(&sim);
        for a in interior(&sim) {
            let rho = sim.particles().rho()[a];
            let want = -c * c * rho0 * eps / rho;
            let Rate { ax, ay, .. } = r.rows[a];
            assert!(
                (ay - want).abs() < 1e-2 * want.abs(),
                "particle {a}: ay = {ay}, want {want}"
            );
            assert!(ax.abs() < 1e-9 * want.abs(), "particle {a}: ax = {ax}");
        }
    }

    /// Polymer divergence, interior: for `τ_xx = 5`, `τ_xy = 0.7 y`, `τ_yy = −0.4 y` at rest,
    /// `dv/dt = ∇·τ/ρ = (0.7, −0.4)`; tolerance `2e-3` relative (lattice-sum error). Checks that
    /// the term is active when τ is non-zero, its sign, and the tensor index order.
    #[test]
    fn polymer_term_gives_stress_divergence() {
        let mut sim = channel();
        {
            let p = sim.particles_mut();
            let y = p.y().to_vec();
            let (xx, xy, yy) = p.tau_mut();
            for i in 0..y.len() {
                xx[i] = 5.0;
                xy[i] = 0.7 * y[i];
                yy[i] = -0.4 * y[i];
            }
        }
        sim.refresh().expect("refresh");
        let r = rates_of(&sim);
        for a in interior(&sim) {
            let Rate { ax, ay, drho } = r.rows[a];
            assert!((ax - 0.7).abs() < 2e-3 * 0.7, "particle {a}: ax = {ax}");
            assert!((ay + 0.4).abs() < 2e-3 * 0.4, "particle {a}: ay = {ay}");
            assert!(drho.abs() < 1e-12);
        }
    }

    /// Morris's artificial velocity along the local normal of a circle at rest: for every
    /// fluid–wall pair of the pair lists, `d_a` and `d_B` are the exact distances from the
    /// circle (also across the periodic seam), and for a velocity linear in the normal
    /// distance, `v = g d`, the extension `v_B = v_w − (d_B/d_a)(v_a − v_w)` through the no-slip
    /// value is the field's value at `B` exactly (to round-off), as for a plane.
    #[test]
    fn artificial_velocity_exact_for_circle() {
        use crate::sph::walls::test_support::{circle_system, R};
        for cx in [0.5, 0.02] {
            let sys = circle_system(cx, 0.0);
            let (p, walls, nl) = (sys.particles(), sys.walls(), sys.neighbors());
            let mut nbr = Vec::new();
            pack_neighbor_data(p, walls, &mut nbr);
            let exact_d = |x: f64, y: f64| {
                let mut dx = x - cx;
                dx -= dx.round();
                (dx * dx + y * y).sqrt() - R
            };
            let g = [0.8, -1.3];
            let mut pairs = 0;
            for a in 0..p.fluid_count() {
                let ya = p.y()[a];
                let da_exact = exact_d(p.x()[a], ya);
                let va = [g[0] * da_exact, g[1] * da_exact];
                for pr in nl.of(a) {
                    let b = pr.j as usize;
                    if b < p.fluid_count() {
                        continue;
                    }
                    let nb = &nbr[b];
                    let da = wall_pair_distance(walls, nb, pr.dx, ya);
                    let db = nb.wall_depth;
                    assert!((da - da_exact).abs() < 1e-14, "a = {a}: {da} vs {da_exact}");
                    let db_exact = -exact_d(p.x()[b], p.y()[b]);
                    assert!((db - db_exact).abs() < 1e-14);
                    let beta = walls.beta_from_distances(da, db);
                    let vw = [nb.vx, nb.vy];
                    let vb = [
                        va[0] - beta * (va[0] - vw[0]),
                        va[1] - beta * (va[1] - vw[1]),
                    ];
                    let want = [-g[0] * db_exact, -g[1] * db_exact];
                    assert!(
                        (vb[0] - want[0]).abs() < 1e-13 && (vb[1] - want[1]).abs() < 1e-13,
                        "pair ({a}, {b}): {vb:?} vs {want:?}"
                    );
                    pairs += 1;
                }
            }
            assert!(pairs > 100, "{pairs} fluid-wall pairs");
        }
    }

    /// For the plane channel the packed wall data are the former plane formulas bit for bit:
    /// `d_B = y_w − y_B` (bottom), `y_B − y_w` (top), and `d_a = y_a − 0`, `1 − y_a`.
    #[test]
    fn plane_pair_distances_as_before() {
        let sim = channel();
        let sys = sim.system();
        let (p, walls, nl) = (sys.particles(), sys.walls(), sys.neighbors());
        let mut nbr = Vec::new();
        pack_neighbor_data(p, walls, &mut nbr);
        for a in 0..p.fluid_count() {
            let ya = p.y()[a];
            for pr in nl.of(a) {
                let b = pr.j as usize;
                let Some(id) = p.kind()[b].boundary() else {
                    continue;
                };
                let yb = p.y()[b];
                let (s, yw) = if id == crate::sph::BOTTOM {
                    (1.0, 0.0)
                } else {
                    (-1.0, 1.0)
                };
                let da = wall_pair_distance(walls, &nbr[b], pr.dx, ya);
                assert_eq!(da.to_bits(), (s * (ya - yw)).to_bits());
                assert_eq!(nbr[b].wall_depth, s * (yw - yb));
            }
        }
    }

    /// The sound-speed rule takes the largest of its four entries (METHOD.md §4.4).
    #[test]
    fn sound_speed_rule() {
        let base = SoundSpeedInputs {
            velocity: 1.0,
            length: 1.0,
            kinematic_viscosity: 1.0 / 0.1,
            body_force: 0.0,
            elastic_modulus: 0.0,
            rho0: 0.1,
            delta: 0.01,
        };
        // ν₀U/(Lδ) = 1000 dominates at Re = 0.1.
        assert!((sound_speed(&base).unwrap() - 1000f64.sqrt()).abs() < 1e-12);
        let f = SoundSpeedInputs {
            body_force: 80.0,
            ..base
        };
        assert!((sound_speed(&f).unwrap() - 8000f64.sqrt()).abs() < 1e-12);
        let g = SoundSpeedInputs {
            elastic_modulus: 9.0,
            ..base
        };
        assert!((sound_speed(&g).unwrap() - 9000f64.sqrt()).abs() < 1e-12);
        let bad = SoundSpeedInputs { delta: 0.0, ..base };
        assert!(sound_speed(&bad).is_err());
    }

    /// Tait reduces to the linear law to first order in `ρ − ρ₀`.
    #[test]
    fn tait_linearises_to_linear() {
        let (rho0, c) = (2.0, 5.0);
        let t = EquationOfState::Tait { gamma: 7.0 };
        let d = 1e-6;
        let pt = t.pressure(rho0 + d, rho0, c);
        let pl = EquationOfState::Linear.pressure(rho0 + d, rho0, c);
        assert!((pt - pl).abs() < 1e-5 * pl.abs());
    }
}
