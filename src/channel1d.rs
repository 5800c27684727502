//! The 1-D channel reference solver: finite differences in y for a plane channel flow that
//! is uniform in x, with the same polymer core at every cell (METHOD.md §4.7 order).
//!
//! An independent discretisation of the same equations as the SPH solver, used to verify
//! SPH for FENE models (no analytic solution), and a fast path for plain channel scenes.
//!
//! Grid: N cells of width Δy = 1/N; velocity u at the nodes y_j = jΔy (j = 0..N, walls at
//! j = 0 and N), polymer fields and τ_p at the cell centres y_{j+½}, with the local velocity
//! gradient κ_xy = (u_{j+1} − u_j)/Δy there (staggered grid: second order in Δy).
//! Momentum, explicit in time (Re u_t = β u_yy + ∂τ_p,xy/∂y + f):
//!   Re (u_j^{n+1} − u_j^n)/Δt = β(u_{j+1} − 2u_j + u_{j−1})/Δy² + (τ_{j+½} − τ_{j−½})/Δy + f,
//! with Δt = 0.2 Re Δy²/η₀ (total viscosity, the polymer term being explicit) capped by
//! 0.5 Δy/√(G_p/Re) (elastic shear wave). Couette: u_0 = 0, u_N = 1 from t = 0⁺ (the same
//! impulsive start as SPH); Poiseuille: u_0 = u_N = 0, f = 8.

use crate::coupling::{kappa2, restore_polymer, CouplingState, PolymerCoupling, Solver};
use crate::polymer::snapshot::ShapeMismatch;
use crate::polymer::{Mat3, PolymerError, PolymerParams};
use crate::sph::channel::ChannelKind;

/// What a 1-D channel run is built from (the scene layer fills it from a validated channel
/// scene).
#[derive(Debug, Clone, PartialEq)]
pub struct Channel1dConfig {
    pub kind: ChannelKind,
    /// Number of cells N (Δy = 1/N).
    pub cells: usize,
    /// Re = ρUL/η₀.
    pub re: f64,
    /// β = η_s/η₀ (1 for Newtonian).
    pub beta: f64,
    /// Polymer parameters and Wi = λ_H U/L (None: Newtonian).
    pub polymer: Option<(PolymerParams, f64)>,
    /// Upper bound on the time step (L/U), if any.
    pub dt: Option<f64>,
}

/// A running 1-D channel simulation.
pub struct Channel1d {
    pub kind: ChannelKind,
    pub n: usize,
    pub dy: f64,
    pub re: f64,
    pub beta: f64,
    pub force: f64,
    /// Velocity at the nodes (N + 1 values).
    pub u: Vec<f64>,
    /// Polymer stress components at the centres (η₀U/L): xx, yy, xy.
    pub tau: Vec<[f64; 3]>,
    pub polymer: Option<PolymerCoupling>,
    pub t: f64,
    pub steps: u64,
    pub dt: f64,
}

impl Channel1d {
    /// Build at rest (Couette: the lid moving from t = 0⁺), polymer fields at equilibrium.
    pub fn new(scene: &Channel1dConfig) -> Self {
        let n = scene.cells;
        let dy = 1.0 / n as f64;
        let mut u = vec![0.0; n + 1];
        if scene.kind == ChannelKind::Couette {
            u[n] = 1.0;
        }
        let force = match scene.kind {
            ChannelKind::Couette => 0.0,
            ChannelKind::Poiseuille => 8.0,
        };
        let mut dt = 0.2 * scene.re * dy * dy;
        let mut me = Channel1d {
            kind: scene.kind,
            n,
            dy,
            re: scene.re,
            beta: scene.beta,
            force,
            u,
            tau: vec![[0.0; 3]; n],
            polymer: None,
            t: 0.0,
            steps: 0,
            dt: 0.0,
        };
        if let Some((p, wi)) = &scene.polymer {
            let k0 = me.kappa();
            let pc = PolymerCoupling::new(p, n, *wi, scene.beta, &k0);
            let c_el = (pc.g_p / scene.re).sqrt();
            dt = dt.min(0.5 * dy / c_el.max(1e-300));
            me.polymer = Some(pc);
        }
        if let Some(d) = scene.dt {
            dt = dt.min(d);
        }
        me.dt = dt;
        me
    }

    /// κ at the cell centres (flow units).
    pub fn kappa(&self) -> Vec<Mat3> {
        (0..self.n)
            .map(|j| kappa2(0.0, (self.u[j + 1] - self.u[j]) / self.dy, 0.0, 0.0))
            .collect()
    }

    /// One explicit step.
    pub fn step(&mut self) -> Result<(), PolymerError> {
        let (n, dy, dt) = (self.n, self.dy, self.dt);
        let mut un = self.u.clone();
        for j in 1..n {
            let visc = self.beta * (self.u[j + 1] - 2.0 * self.u[j] + self.u[j - 1]) / (dy * dy);
            let pol = (self.tau[j][2] - self.tau[j - 1][2]) / dy;
            un[j] = self.u[j] + dt * (visc + pol + self.force) / self.re;
        }
        self.u = un;
        self.t += dt;
        self.steps += 1;
        let k = self.kappa();
        if let Some(pc) = self.polymer.as_mut() {
            if pc.after_flow_step(&k, dt)? {
                self.tau = pc.stress_components();
            }
        }
        Ok(())
    }

    /// Velocity at the cell centres, interpolated from the nodes with third-order Lagrange
    /// weights (`(−u_{j−1} + 9u_j + 9u_{j+1} − u_{j+2})/16`; next to a wall the quadratic
    /// `(3u_0 + 6u_1 − u_2)/8`), exact for the quadratic steady Poiseuille profile (the plain
    /// two-node mean would be low by `u''Δy²/8`).
    pub fn u_centres(&self) -> Vec<f64> {
        let (n, u) = (self.n, &self.u);
        if n < 3 {
            return (0..n).map(|j| 0.5 * (u[j] + u[j + 1])).collect();
        }
        (0..n)
            .map(|j| {
                if j == 0 {
                    (3.0 * u[0] + 6.0 * u[1] - u[2]) / 8.0
                } else if j == n - 1 {
                    (3.0 * u[n] + 6.0 * u[n - 1] - u[n - 2]) / 8.0
                } else {
                    (-u[j - 1] + 9.0 * u[j] + 9.0 * u[j + 1] - u[j + 2]) / 16.0
                }
            })
            .collect()
    }

    /// Total shear stress β u_y + τ_p,xy at the bottom and top walls, one-sided second order.
    pub fn wall_shear_stress(&self) -> (f64, f64) {
        let (n, dy) = (self.n, self.dy);
        let u = &self.u;
        let uy0 = (-3.0 * u[0] + 4.0 * u[1] - u[2]) / (2.0 * dy);
        let uy1 = (3.0 * u[n] - 4.0 * u[n - 1] + u[n - 2]) / (2.0 * dy);
        let t0 = 1.5 * self.tau[0][2] - 0.5 * self.tau[1][2];
        let t1 = 1.5 * self.tau[n - 1][2] - 0.5 * self.tau[n - 2][2];
        (self.beta * uy0 + t0, self.beta * uy1 + t1)
    }
}

/// The evolving state of a [`Channel1d`] (serialisable: checkpoints).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Channel1dState {
    pub u: Vec<f64>,
    pub tau: Vec<[f64; 3]>,
    pub t: f64,
    pub steps: u64,
    pub polymer: Option<CouplingState>,
}

impl Solver for Channel1d {
    type State = Channel1dState;
    type Error = PolymerError;
    type RestoreError = ShapeMismatch;

    fn time(&self) -> f64 {
        self.t
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn steps(&self) -> u64 {
        self.steps
    }
    fn step(&mut self) -> Result<(), PolymerError> {
        Channel1d::step(self)
    }
    fn state(&self) -> Channel1dState {
        Channel1dState {
            u: self.u.clone(),
            tau: self.tau.clone(),
            t: self.t,
            steps: self.steps,
            polymer: self.polymer.as_ref().map(PolymerCoupling::state),
        }
    }

    fn restore(&mut self, s: Channel1dState) -> Result<(), ShapeMismatch> {
        let cells = |what, found: usize, expected: usize| ShapeMismatch {
            what,
            found: format!("{found} values"),
            expected: format!("{expected} values"),
        };
        if s.u.len() != self.u.len() {
            return Err(cells("velocity", s.u.len(), self.u.len()));
        }
        if s.tau.len() != self.tau.len() {
            return Err(cells("stress", s.tau.len(), self.tau.len()));
        }
        restore_polymer(self.polymer.as_mut(), s.polymer)?;
        self.u = s.u;
        self.tau = s.tau;
        self.t = s.t;
        self.steps = s.steps;
        Ok(())
    }
}
