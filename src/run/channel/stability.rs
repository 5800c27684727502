//! Stability diagnosis of channel runs: the driver's frame check (no non-finite value reaches
//! the output) and the SPH transverse-velocity monitor (an observer).

use super::frame::{Frame, MOL_COLS, TAU_COLS};
use super::ChannelRun;
use crate::coupling::Solver;
use crate::run::driver::{Observer, Sample};
use crate::run::{EscapedParticle, NonFiniteAt, RunError, StabilityRecord};

/// Refuse to write a frame with a non-finite value: an unstable SPH run whose particles have
/// left their layers leaves profile bins empty (their averages are 0/0), and no NaN row may
/// reach the output. The run stops with a diagnosis (step, bin or cell, its height, the
/// quantity and, for SPH, the fluid particle farthest outside the channel) instead, keeping
/// every row written before.
pub(super) fn check_frame(run: &ChannelRun, f: &Frame) -> Result<(), RunError> {
    let mut bad: Option<(usize, &'static str, f64)> = None;
    'bins: for k in 0..f.y.len() {
        let mut vals: Vec<(&'static str, f64)> = vec![
            ("u", f.u[k]),
            ("v", f.v[k]),
            ("rho", f.rho[k]),
            ("p", f.p[k]),
        ];
        if let Some(t) = f.tau.get(k) {
            vals.extend(TAU_COLS.iter().copied().zip(t.iter().copied()));
        }
        if let Some(m) = f.mol.get(k) {
            vals.extend(MOL_COLS.iter().copied().zip(m.iter().copied()));
        }
        for (q, v) in vals {
            if !v.is_finite() {
                bad = Some((k, q, v));
                break 'bins;
            }
        }
    }
    let step = run.steps();
    let t = f.t;
    let unstable = |at| Err(RunError::NonFinite { step, t, at });
    let Some((k, quantity, value)) = bad else {
        for (quantity, value) in [
            ("wall_shear_stress_bottom", f.wall.0),
            ("wall_shear_stress_top", f.wall.1),
        ] {
            if !value.is_finite() {
                return unstable(NonFiniteAt::Wall { quantity, value });
            }
        }
        return Ok(());
    };
    let y = f.y[k];
    match run {
        ChannelRun::OneD(_) => unstable(NonFiniteAt::Cell {
            cell: k,
            y,
            quantity,
            value,
        }),
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let p = sim.particles();
            let (xs, ys) = (p.x(), p.y());
            let nf = sim.fluid_count();
            let nb = f.y.len();
            let bin_of = |yy: f64| {
                let b = yy * nb as f64;
                if b <= 0.0 {
                    0
                } else {
                    (b as usize).min(nb - 1)
                }
            };
            let particles = (0..nf).filter(|&i| bin_of(ys[i]) == k).count();
            let escaped = (0..nf)
                .map(|i| (i, (-ys[i]).max(ys[i] - 1.0)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|&(_, d)| d > 0.0 || d.is_nan())
                .map(|(i, d)| EscapedParticle {
                    index: i,
                    x: xs[i],
                    y: ys[i],
                    distance: d,
                });
            unstable(NonFiniteAt::Bin {
                bin: k,
                y,
                quantity,
                value,
                particles,
                escaped,
            })
        }
    }
}

/// The stability monitor of an SPH run (an observer after the CSV tables, so the frame that
/// trips it is kept in `profile.csv` and `history.csv` and no VTU snapshot is written for
/// it): records the largest bin-averaged |v| and particle |ρ/ρ₀ − 1| at the output times,
/// and stops the run when |v| exceeds `sph.transverse_velocity_limit`, naming the bin and
/// its fastest particle.
pub struct StabilityMonitor {
    limit: f64,
    pub record: StabilityRecord,
}

impl StabilityMonitor {
    /// A monitor stopping the run above `limit` (U).
    pub fn new(limit: f64) -> Self {
        StabilityMonitor {
            limit,
            record: StabilityRecord::default(),
        }
    }
}

impl Observer<ChannelRun> for StabilityMonitor {
    fn observe(&mut self, s: &Sample<'_, ChannelRun>) -> Result<(), RunError> {
        let ChannelRun::Sph(c) = s.solver else {
            return Ok(());
        };
        let (sim, f) = (&c.sim, s.frame);
        let rec = &mut self.record;
        rec.max_density_deviation = rec.max_density_deviation.max(sim.max_density_deviation());
        let worst =
            f.v.iter()
                .enumerate()
                .map(|(k, v)| (k, v.abs()))
                .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, v)) = worst else {
            return Ok(());
        };
        rec.max_transverse_velocity = rec.max_transverse_velocity.max(v);
        if v <= self.limit {
            return Ok(());
        }
        // The fluid particle of that bin with the largest |v_y|.
        let p = sim.particles();
        let nb = f.y.len();
        let (mut best, mut best_v) = (0usize, -1.0f64);
        for i in 0..sim.fluid_count() {
            let b = ((p.y()[i] * nb as f64).floor().max(0.0) as usize).min(nb - 1);
            if b == k && p.vy()[i].abs() > best_v {
                best = i;
                best_v = p.vy()[i].abs();
            }
        }
        Err(RunError::Unstable {
            step: s.solver.steps(),
            t: f.t,
            bin: k,
            y: f.y[k],
            value: v,
            limit: self.limit,
            particle: best,
            px: p.x()[best],
            py: p.y()[best],
            pv: p.vy()[best],
        })
    }
}
