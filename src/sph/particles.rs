//! Particle storage, structure of arrays.
//!
//! Every per-particle quantity is one `Vec<f64>` indexed by particle. The arrays are private to
//! keep their lengths equal; the public accessors hand out slices (which cannot change a
//! length). Fluid particles come first (`0..fluid_count()`), wall particles after them; the
//! coupling to the polymer scale relies on this ordering to address fluid particles as a
//! contiguous slice.
//!
//! Quantities (METHOD.md §1.4 units): position `(x, y)`, velocity `(vx, vy)`, density `rho`,
//! pressure `p`, mass, kind; the polymer extra stress `τ_p = (tau_xx, tau_xy, tau_yy)`
//! (symmetric; zero for Newtonian runs, written by the polymer coupling); the velocity gradient
//! `κ_{αβ} = ∂v_α/∂x_β` (`kxx, kxy, kyx, kyy`) at the current state and the one before the
//! last step (`k??_prev`), both zero at wall particles.

use super::SphError;

/// Index of a boundary in the wall set ([`crate::sph::walls::WallSet::boundaries`]).
pub type BoundaryId = u8;

/// What a particle represents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ParticleKind {
    /// A fluid particle, moved by the momentum equation.
    Fluid,
    /// A wall particle of boundary `id` of the wall set (in the plane channel
    /// [`crate::sph::channel::BOTTOM`] = 0 below `y = 0`, [`crate::sph::channel::TOP`] = 1
    /// above `y = 1`, moving with the lid speed in Couette flow).
    Wall(BoundaryId),
}

impl ParticleKind {
    /// True for wall particles.
    #[inline(always)]
    pub fn is_wall(self) -> bool {
        !matches!(self, ParticleKind::Fluid)
    }

    /// The boundary of a wall particle (`None` for fluid).
    #[inline(always)]
    pub fn boundary(self) -> Option<BoundaryId> {
        match self {
            ParticleKind::Fluid => None,
            ParticleKind::Wall(id) => Some(id),
        }
    }
}

/// Initial data of one particle for [`Particles::push`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Kind.
    pub kind: ParticleKind,
    /// Position `x` (must lie in the periodic strip `[0, lx)` of the system it is used in).
    pub x: f64,
    /// Position `y`.
    pub y: f64,
    /// Velocity `vx` (for wall particles: the wall's tangential speed).
    pub vx: f64,
    /// Velocity `vy` (zero for wall particles).
    pub vy: f64,
    /// Density.
    pub rho: f64,
    /// Mass.
    pub mass: f64,
}

/// The particle arrays (SoA). See the module documentation for the fields. Serialisable whole
/// (the SPH part of a checkpoint).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) vx: Vec<f64>,
    pub(crate) vy: Vec<f64>,
    pub(crate) rho: Vec<f64>,
    pub(crate) p: Vec<f64>,
    pub(crate) mass: Vec<f64>,
    pub(crate) kind: Vec<ParticleKind>,
    pub(crate) tau_xx: Vec<f64>,
    pub(crate) tau_xy: Vec<f64>,
    pub(crate) tau_yy: Vec<f64>,
    pub(crate) kxx: Vec<f64>,
    pub(crate) kxy: Vec<f64>,
    pub(crate) kyx: Vec<f64>,
    pub(crate) kyy: Vec<f64>,
    pub(crate) kxx_prev: Vec<f64>,
    pub(crate) kxy_prev: Vec<f64>,
    pub(crate) kyx_prev: Vec<f64>,
    pub(crate) kyy_prev: Vec<f64>,
    n_fluid: usize,
}

macro_rules! slice_accessors {
    ($($field:ident, $field_mut:ident, $doc:literal;)*) => {
        $(
            #[doc = concat!("All particles' ", $doc, ".")]
            pub fn $field(&self) -> &[f64] {
                &self.$field
            }
            #[doc = concat!("All particles' ", $doc, ", mutable.")]
            pub fn $field_mut(&mut self) -> &mut [f64] {
                &mut self.$field
            }
        )*
    };
}

impl Particles {
    /// Empty storage.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empty storage with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Particles {
            x: v(),
            y: v(),
            vx: v(),
            vy: v(),
            rho: v(),
            p: v(),
            mass: v(),
            kind: Vec::with_capacity(n),
            tau_xx: v(),
            tau_xy: v(),
            tau_yy: v(),
            kxx: v(),
            kxy: v(),
            kyx: v(),
            kyy: v(),
            kxx_prev: v(),
            kxy_prev: v(),
            kyx_prev: v(),
            kyy_prev: v(),
            n_fluid: 0,
        }
    }

    /// Append a particle; returns its index. Pressure, `τ_p` and `κ` start at zero.
    ///
    /// Fails if a fluid particle is pushed after a wall particle (fluid must come first), or
    /// if the mass or density is not positive and finite.
    pub fn push(&mut self, init: ParticleInit) -> Result<usize, SphError> {
        if init.kind == ParticleKind::Fluid && self.n_fluid != self.len() {
            return Err(SphError::InconsistentParticles(
                "fluid particles must be pushed before wall particles".into(),
            ));
        }
        if !(init.mass.is_finite() && init.mass > 0.0) {
            return Err(super::invalid(
                "mass",
                init.mass,
                "must be positive and finite",
            ));
        }
        if !(init.rho.is_finite() && init.rho > 0.0) {
            return Err(super::invalid(
                "rho",
                init.rho,
                "must be positive and finite",
            ));
        }
        let i = self.len();
        self.x.push(init.x);
        self.y.push(init.y);
        self.vx.push(init.vx);
        self.vy.push(init.vy);
        self.rho.push(init.rho);
        self.p.push(0.0);
        self.mass.push(init.mass);
        self.kind.push(init.kind);
        for a in [
            &mut self.tau_xx,
            &mut self.tau_xy,
            &mut self.tau_yy,
            &mut self.kxx,
            &mut self.kxy,
            &mut self.kyx,
            &mut self.kyy,
            &mut self.kxx_prev,
            &mut self.kxy_prev,
            &mut self.kyx_prev,
            &mut self.kyy_prev,
        ] {
            a.push(0.0);
        }
        if init.kind == ParticleKind::Fluid {
            self.n_fluid += 1;
        }
        Ok(i)
    }

    /// Number of particles (fluid + wall).
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Number of fluid particles; they occupy indices `0..fluid_count()`.
    pub fn fluid_count(&self) -> usize {
        self.n_fluid
    }

    /// Particle kinds.
    pub fn kind(&self) -> &[ParticleKind] {
        &self.kind
    }

    slice_accessors! {
        x, x_mut, "x positions";
        y, y_mut, "y positions";
        vx, vx_mut, "x velocities";
        vy, vy_mut, "y velocities";
        rho, rho_mut, "densities";
        p, p_mut, "pressures";
        mass, mass_mut, "masses";
        tau_xx, tau_xx_mut, "polymer stress τ_xx";
        tau_xy, tau_xy_mut, "polymer stress τ_xy";
        tau_yy, tau_yy_mut, "polymer stress τ_yy";
        kxx, kxx_mut, "velocity gradient κ_xx = ∂v_x/∂x";
        kxy, kxy_mut, "velocity gradient κ_xy = ∂v_x/∂y";
        kyx, kyx_mut, "velocity gradient κ_yx = ∂v_y/∂x";
        kyy, kyy_mut, "velocity gradient κ_yy = ∂v_y/∂y";
        kxx_prev, kxx_prev_mut, "previous-step κ_xx";
        kxy_prev, kxy_prev_mut, "previous-step κ_xy";
        kyx_prev, kyx_prev_mut, "previous-step κ_yx";
        kyy_prev, kyy_prev_mut, "previous-step κ_yy";
    }

    /// The three polymer-stress arrays at once, mutable (`τ_xx, τ_xy, τ_yy`).
    pub fn tau_mut(&mut self) -> (&mut [f64], &mut [f64], &mut [f64]) {
        (&mut self.tau_xx, &mut self.tau_xy, &mut self.tau_yy)
    }

    /// True if any particle carries a non-zero polymer stress (then the momentum equation
    /// includes the `∇·τ_p` term).
    pub fn has_polymer_stress(&self) -> bool {
        let nz = |a: &[f64]| a.iter().any(|&t| t != 0.0);
        nz(&self.tau_xx) || nz(&self.tau_xy) || nz(&self.tau_yy)
    }

    /// Copy the current `κ` into the `k??_prev` arrays.
    pub(crate) fn store_kappa_as_previous(&mut self) {
        self.kxx_prev.copy_from_slice(&self.kxx);
        self.kxy_prev.copy_from_slice(&self.kxy);
        self.kyx_prev.copy_from_slice(&self.kyx);
        self.kyy_prev.copy_from_slice(&self.kyy);
    }
}
