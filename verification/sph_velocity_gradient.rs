//! Velocity-gradient verification (METHOD.md §4.2, §4.6): `κ_{αβ} = ∂v_α/∂x_β` with the
//! first-order correction `κ = K M⁻¹` is exact for linear velocity fields.
//!
//! Reference: the prescribed gradient `G` of a linear field `v = v₀ + G x`. Algebra: if the
//! neighbour data are linear, `K_a = G M_a` exactly, so `κ_a = G` up to round-off, on any
//! particle configuration with invertible `M_a`. Next to a wall the wall particles carry the
//! Morris artificial velocity, which for a profile linear in `y` is its exact linear extension
//! (unclipped `β`), and so is the default quadratic wall-velocity extension
//! ([`chainsph::sph::walls::WallVelocityRule::Quadratic`]), which is exact for quadratic
//! profiles too (`quadratic_profile_exact_next_to_walls`). Tolerance `1e-10·|G|`: the sums have ~28 terms of size `O(|G|)` and `M` is
//! well conditioned (normalised determinant ≈ 1), so round-off is `~1e-14`; any modelling
//! error (a missing wall term, a clipped extension, a sign) is `≥ 1e-3`.

use chainsph::sph::particles::{ParticleInit, ParticleKind, Particles};
use chainsph::sph::walls::WallVelocityRule;
use chainsph::sph::{
    ChannelConfig, ChannelSim, EquationOfState, FluidParams, Kernel, SphSystem, StabilityGuard,
    WallSet, BOTTOM,
};

/// Largest `|κ − G|` over the fluid particles of a simulation.
fn max_kappa_error(p: &Particles, g: [[f64; 2]; 2]) -> (f64, usize) {
    let mut worst = (0.0, 0);
    for i in 0..p.fluid_count() {
        let e = [
            p.kxx()[i] - g[0][0],
            p.kxy()[i] - g[0][1],
            p.kyx()[i] - g[1][0],
            p.kyy()[i] - g[1][1],
        ]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
        if e > worst.0 || e.is_nan() {
            worst = (e, i);
        }
    }
    worst
}

/// Impose `v_x = u0 + γ̇ y` on the fluid of a Couette channel and the matching wall speeds on
/// the wall particles (bottom `u0`, top `u0 + γ̇`); optionally shear the lattice first (row
/// `y` shifted by `s y` in `x`), then recompute `κ`.
fn shear_channel(cfg: &ChannelConfig, u0: f64, rate: f64, shift: f64) -> ChannelSim {
    let mut sim = ChannelSim::new(cfg).expect("channel");
    let lx = sim.system().lx();
    let p = sim.particles_mut();
    let kinds = p.kind().to_vec();
    let y = p.y().to_vec();
    for (i, k) in kinds.iter().enumerate() {
        let v = match k {
            ParticleKind::Fluid => u0 + rate * y[i],
            ParticleKind::Wall(BOTTOM) => u0,
            ParticleKind::Wall(_) => u0 + rate,
        };
        p.vx_mut()[i] = v;
        p.vy_mut()[i] = 0.0;
        if *k == ParticleKind::Fluid {
            p.x_mut()[i] = (p.x()[i] + shift * y[i]).rem_euclid(lx);
        }
    }
    sim.refresh().expect("refresh");
    sim
}

/// The solver shall compute `κ` exactly (to `1e-10`) for a linear shear `v_x = u₀ + γ̇ y` at
/// every fluid particle of the channel, including the three rows next to each wall, for both
/// kernels, on the lattice and on a sheared lattice (rows displaced as in Couette flow).
#[test]
fn linear_shear_exact_next_to_walls() {
    for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
        for shift in [0.0, 0.013, 0.31] {
            let cfg = ChannelConfig {
                kernel,
                particles_across: 20,
                ..ChannelConfig::couette(1.0, 20)
            };
            let (u0, rate) = (0.3, 2.5);
            let sim = shear_channel(&cfg, u0, rate, shift);
            let (err, at) = max_kappa_error(sim.particles(), [[0.0, rate], [0.0, 0.0]]);
            println!(
                "{kernel:?} shift {shift}: max |κ − G| = {err:.2e} (particle {at}, y = {:.4})",
                sim.particles().y()[at]
            );
            assert!(
                err <= 1e-10 * rate,
                "{kernel:?} shift {shift}: {err} at particle {at}"
            );
        }
    }
}

/// For contrast (documents the wall-treatment choice, see `sph::walls`): with Morris's clip
/// `β_max = 1.5` the wall extension is no longer linear and `κ` next to the wall is wrong by
/// `O(1)` of `γ̇`; without the first-order correction `κ` carries the lattice-sum error of
/// `M ≈ I` (≈ 1e-3). The solver's defaults must not show either error, which
/// `linear_shear_exact_next_to_walls` checks; here we check that the alternatives are really
/// worse, so that the exactness above is not an accident of the test field.
#[test]
fn alternatives_are_not_exact() {
    let base = ChannelConfig::couette(1.0, 20);
    let clipped = ChannelConfig {
        beta_max: 1.5,
        wall_velocity: WallVelocityRule::Linear,
        ..base.clone()
    };
    let sim = shear_channel(&clipped, 0.0, 1.0, 0.0);
    let (err_clip, _) = max_kappa_error(sim.particles(), [[0.0, 1.0], [0.0, 0.0]]);
    let uncorrected = ChannelConfig {
        kappa_correction: false,
        ..base
    };
    let sim = shear_channel(&uncorrected, 0.0, 1.0, 0.0);
    let (err_unc, _) = max_kappa_error(sim.particles(), [[0.0, 1.0], [0.0, 0.0]]);
    println!("beta_max = 1.5: max |κ − G| = {err_clip:.3e}; no correction: {err_unc:.3e}");
    assert!(
        err_clip > 1e-2,
        "clipped extension unexpectedly exact: {err_clip}"
    );
    assert!(
        err_unc > 1e-5,
        "uncorrected gradient unexpectedly exact: {err_unc}"
    );
}

/// The default wall-velocity rule extends the near-wall velocity quadratically through the
/// no-slip value, so `κ` is exact (to `1e-10`) for the steady Poiseuille profile
/// `u = 4y(1 − y)` on every row, both kernels; Morris's per-pair linear extension is first-order
/// wrong there (first row 2.2 % low at 16 across, measured 2026-12-15), which this test shows
/// too so that the exactness is not an accident of the field.
#[test]
fn quadratic_profile_exact_next_to_walls() {
    for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
        for (rule, exact) in [
            (WallVelocityRule::Quadratic, true),
            (WallVelocityRule::Linear, false),
        ] {
            let cfg = ChannelConfig {
                kernel,
                wall_velocity: rule,
                ..ChannelConfig::poiseuille(1.0, 16)
            };
            let mut sim = ChannelSim::new(&cfg).expect("channel");
            let nf = sim.fluid_count();
            {
                let p = sim.particles_mut();
                for i in 0..nf {
                    let y = p.y()[i];
                    p.vx_mut()[i] = 4.0 * y * (1.0 - y);
                }
            }
            sim.refresh().expect("refresh");
            let (p, mut worst) = (sim.particles(), 0.0f64);
            for i in 0..nf {
                let y = p.y()[i];
                let e = (p.kxy()[i] - 4.0 * (1.0 - 2.0 * y))
                    .abs()
                    .max(p.kxx()[i].abs())
                    .max(p.kyx()[i].abs())
                    .max(p.kyy()[i].abs());
                worst = worst.max(e);
            }
            println!("{kernel:?} {rule:?}: max |κ − κ_exact| = {worst:.3e}");
            if exact {
                assert!(worst < 1e-10 * 4.0, "{kernel:?} {rule:?}: {worst}");
            } else {
                assert!(
                    worst > 1e-2,
                    "{kernel:?} {rule:?} unexpectedly exact: {worst}"
                );
            }
        }
    }
}

/// splitmix64, for reproducible position jitter.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The solver shall compute `κ` exactly (to `1e-10 |G|`) for a general linear field
/// `v = v₀ + G x` (non-symmetric `G` with all four entries non-zero) away from walls, on a
/// regular lattice and on a lattice jittered by up to ±0.25Δx, for both kernels. The patch is
/// an isolated 24 × 24 block in a strip much wider than it, so no periodic image and no wall
/// is within reach; edge particles have truncated supports, where the correction must still
/// give `G`.
#[test]
fn general_linear_field_exact_away_from_walls() {
    let g = [[0.3, -1.2], [0.7, -0.45]];
    let v0 = [0.2, -0.1];
    for kernel in [Kernel::Quintic, Kernel::WendlandC2] {
        for jitter in [0.0, 0.25] {
            let dx = 0.05;
            let n = 24;
            let mut seed = 1234u64;
            let mut p = Particles::new();
            for j in 0..n {
                for i in 0..n {
                    let x = 1.0 + (i as f64 + jitter * (2.0 * splitmix(&mut seed) - 1.0)) * dx;
                    let y = 0.2 + (j as f64 + jitter * (2.0 * splitmix(&mut seed) - 1.0)) * dx;
                    p.push(ParticleInit {
                        kind: ParticleKind::Fluid,
                        x,
                        y,
                        vx: v0[0] + g[0][0] * x + g[0][1] * y,
                        vy: v0[1] + g[1][0] * x + g[1][1] * y,
                        rho: 1.0,
                        mass: dx * dx,
                    })
                    .expect("push");
                }
            }
            let mut walls = WallSet::plane_channel(-10.0, 10.0, 0.0, 0.0).expect("walls");
            walls.beta_max = 10.0;
            walls.viscous_rule = WallVelocityRule::Linear;
            let params = FluidParams {
                rho0: 1.0,
                eta_s: 1.0,
                sound_speed: 10.0,
                eos: EquationOfState::Linear,
                body_force: [0.0, 0.0],
                kernel,
                h: kernel.h_over_dx() * dx,
                kappa_correction: true,
                viscous_epsilon: 0.0,
                background_pressure: 0.0,
                artificial_stress: 0.0,
                spacing: 0.03,
                viscosity: Default::default(),
            };
            let sys =
                SphSystem::new(p, walls, params, 5.0, StabilityGuard::default()).expect("system");
            let (err, at) = max_kappa_error(sys.particles(), g);
            println!("{kernel:?} jitter {jitter}: max |κ − G| = {err:.2e} (particle {at})");
            assert!(err <= 1e-10, "{kernel:?} jitter {jitter}: {err} at {at}");
        }
    }
}
