//! The BCF rules in the coupled solvers (METHOD.md §2.2): one Wiener table per polymer step
//! shared by every material point, identical initial fields, so points with identical
//! velocity-gradient histories carry identical fields; at rest τ_p fluctuates about zero
//! with std G_p √((M − 1) Var₁/N_f) (§3.3), identically everywhere.

use super::common::*;
use crate::analytic::fene_equilibrium::{var_fqx2, var_fqxqy};
use crate::coupling::Solver;
use crate::coupling::{kappa2, PolymerCoupling};
use crate::polymer::{Mat3, Spring};
use crate::run::channel::{sph_config, ChannelRun};
use crate::sph::{ChannelSim, ParticleKind, SphSystem, TOP};
use crate::stats::MeanSe;
use crate::verify::{CaseOutcome, Check, Tier};

/// Var(f QxQy) and Var(f Qx²) per spring at equilibrium.
fn variances(s: &Spring) -> (f64, f64) {
    match *s {
        Spring::Hookean => (1.0, 2.0),
        Spring::Fene { b } => (var_fqxqy(b), var_fqx2(b)),
    }
}

/// Whether every point's fields equal point 0's bit for bit; else the largest |ΔQ|.
fn fields_identical(pc: &PolymerCoupling) -> (usize, f64) {
    let (x0, y0, z0) = pc.fields().expect("a fields-model coupling").point(0);
    let mut differing = 0;
    let mut maxd = 0.0f64;
    for p in 1..pc.points() {
        let (x, y, z) = pc.fields().expect("a fields-model coupling").point(p);
        let same = x == x0 && y == y0 && z == z0;
        if !same {
            differing += 1;
            for (a, b) in x
                .iter()
                .chain(y)
                .chain(z)
                .zip(x0.iter().chain(y0).chain(z0))
            {
                maxd = maxd.max((a - b).abs());
            }
        }
    }
    (differing, maxd)
}

/// 1-D channel at rest: a Couette scene with the lid stopped (u_N = 0), the fields rebuilt
/// with κ(0) = 0. κ stays exactly 0 (all cells identical ⇒ ∂τ/∂y = 0 exactly).
fn rest_1d(out: &mut CaseOutcome, heads: &mut Vec<String>, tier: Tier) {
    let (wi, beta, re) = (0.1, 0.1, 0.1);
    let (nf, k_samples, sub) = match tier {
        Tier::Quick => (500, 64, 2),
        Tier::Full => (2000, 200, 1),
    };
    let models = [
        Model::hookean(2),
        Model::hookean(3),
        Model::fene(10.0, 2),
        Model::fene(10.0, 3),
    ];
    let idx: Vec<u64> = (0..models.len() as u64).collect();
    let res: Vec<_> = replicas(&idx, |i| {
        let m = models[i as usize];
        let mut spec = Spec::polymer("couette", "channel_1d", 4, re, wi, beta, m, nf);
        spec.substeps = sub;
        // One seed per model (Hookean and FENE dumbbells would otherwise share their draws).
        spec.seed = 11 + i;
        let spacing = 3.0 * crate::analytic::rouse::longest_relaxation(m.beads) * wi;
        spec.t_end = spacing * k_samples as f64;
        let sc = spec.scene();
        let mut run = new_run(&sc, &spec);
        if let ChannelRun::OneD(c) = &mut run {
            let n = c.n;
            c.u[n] = 0.0;
            let k0 = c.kappa();
            c.polymer = Some(PolymerCoupling::new(
                sc.polymer.as_ref().expect("polymer"),
                n,
                wi,
                beta,
                &k0,
            ));
        }
        let g_p = spec.g_p();
        let mut xy = Vec::new();
        let mut xx = Vec::new();
        let mut se = Vec::new();
        let mut differing = 0usize;
        let mut maxd = 0.0f64;
        let mut kmax = 0.0f64;
        let mut cell_spread = 0.0f64;
        let dt_hat = run.dt() * sub as f64 / wi;
        for s in 1..=k_samples {
            advance(&mut run, s as f64 * spacing, &spec);
            let f = run.frame(&sc, 4);
            let pc = run.polymer().expect("polymer");
            let (d, md) = fields_identical(pc);
            differing += d;
            maxd = maxd.max(md);
            if let ChannelRun::OneD(c) = &run {
                kmax = c.kappa().iter().map(|k| k[0][1].abs()).fold(kmax, f64::max);
                kmax = c.u.iter().map(|u| u.abs()).fold(kmax, f64::max);
            }
            let txy = tau_col(&f, 2);
            cell_spread =
                cell_spread.max(txy.iter().map(|v| (v - txy[0]).abs()).fold(0.0, f64::max));
            xy.push(txy[0] / g_p);
            xx.push(f.tau[0][0] / g_p);
            se.push(f.tau[0][3] / g_p);
        }
        (
            m,
            xy,
            xx,
            se,
            differing,
            maxd,
            kmax,
            cell_spread,
            dt_hat,
            g_p,
        )
    });
    let mut rows: Vec<Vec<f64>> = vec![Vec::new(); 9];
    for (k, (m, xy, xx, se, differing, maxd, kmax, spread, dt_hat, g_p)) in
        res.into_iter().enumerate()
    {
        let lab = format!("1-D at rest, {}", m.label());
        let ns = (m.beads - 1) as f64;
        let (v1, vxx) = variances(&m.spring);
        let sigma = (ns * v1 / nf as f64).sqrt();
        let sigma_xx = (ns * vxx / nf as f64).sqrt();
        let kk = xy.len() as f64;
        // Semi-implicit stationary bias at rest (Hookean, exact): ⟨Q̃ₖ²⟩ = 1/(1 + Δt̂ aₖ/8) per
        // component and mode, so τ_xx/nkT = Σₖ(vₖ − 1), std(τ_xy) scales by the mean vₖ.
        // For FENE the same formula is used as the bias estimate, doubled as the allowance.
        let ak = crate::analytic::rouse::rouse_eigenvalues(m.beads);
        let vk: Vec<f64> = ak.iter().map(|a| 1.0 / (1.0 + dt_hat * a / 8.0)).collect();
        let bias_xx: f64 = vk.iter().map(|v| v - 1.0).sum();
        let rel_sd_bias = 1.0 - vk.iter().map(|v| v * v).sum::<f64>() / ns;
        let fac = if m.spring.is_hookean() { 1.0 } else { 2.0 };
        let sd = MeanSe::from_samples(&xy);
        let std_xy = sd.se * kk.sqrt();
        let mean_xx = MeanSe::from_samples(&xx);
        let mean_se = MeanSe::from_samples(&se);
        out.checks.push(Check::abs(
            format!("{lab}: (cell, sample) pairs whose fields differ from cell 0 (bitwise)"),
            differing as f64,
            0.0,
            0.0,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: max |u|, |kappa| at rest"),
            kmax,
            0.0,
            0.0,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: max over samples of tau_p,xy spread across cells"),
            spread,
            0.0,
            0.0,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: std over time of tau_p,xy/G_p vs sqrt((M-1)Var1/N_f)"),
            std_xy,
            sigma,
            4.0 * sigma / (2.0 * (kk - 1.0)).sqrt() + fac * rel_sd_bias.abs() * sigma,
        ));
        out.checks.push(Check::abs(
            format!("{lab}: time mean of tau_p,xy/G_p"),
            sd.mean,
            0.0,
            4.0 * sigma / kk.sqrt(),
        ));
        out.checks.push(Check::abs(
            format!("{lab}: time mean of tau_p,xx/G_p"),
            mean_xx.mean,
            bias_xx,
            4.0 * sigma_xx / kk.sqrt() + (fac - 1.0) * bias_xx.abs(),
        ));
        out.checks.push(Check::abs(
            format!("{lab}: mean reported ensemble SE of tau_p,xy/G_p vs sqrt((M-1)Var1/N_f)"),
            mean_se.mean,
            sigma,
            4.0 * mean_se.se + fac * rel_sd_bias.abs() * sigma + 0.01 * sigma,
        ));
        heads.push(format!(
            "{lab}: std(tau_xy)/G_p {std_xy:.4} vs {sigma:.4}, fields bitwise identical: {} (max |dQ| {maxd:.1e})",
            differing == 0
        ));
        for (c, v) in [
            k as f64,
            m.beads as f64,
            g_p,
            std_xy,
            sigma,
            sd.mean,
            mean_xx.mean,
            bias_xx,
            differing as f64,
        ]
        .into_iter()
        .enumerate()
        {
            rows[c].push(v);
        }
        let _ = mean_xx.se;
    }
    out.tables.push(table(
        "rest_1d_fluctuations",
        vec![
            col("model index", rows[0].clone()),
            col("beads M", rows[1].clone()),
            col("G_p [eta0 U/L]", rows[2].clone()),
            col("std_t tau_xy/G_p [nkT]", rows[3].clone()),
            col("expected sqrt((M-1)Var1/N_f) [nkT]", rows[4].clone()),
            col("mean_t tau_xy/G_p [nkT]", rows[5].clone()),
            col("mean_t tau_xx/G_p [nkT]", rows[6].clone()),
            col("SI bias of tau_xx/G_p [nkT]", rows[7].clone()),
            col("differing (cell, sample) pairs", rows[8].clone()),
        ],
    ));
    out.figures.push(figure(
        "rest_1d_fluctuations",
        format!("At rest (1-D, lid stopped, N_f = {nf}): std over time of tau_p,xy/G_p vs G_p-free METHOD §3.3 value (±2 SE of the std)"),
        "model (Hookean M=2, Hookean M=3, FENE b=10 M=2, FENE b=10 M=3)",
        "std(tau_p,xy)/G_p [nkT]",
        false,
        vec![
            points("BCF at rest", rows[0].clone(), rows[3].clone(), rows[4].iter().map(|s| s / (2.0 * (k_samples as f64 - 1.0)).sqrt()).collect()),
            line("sqrt((M-1) Var1/N_f)", rows[0].clone(), rows[4].clone()),
        ],
    ));
}

/// An SPH channel at rest: the Couette set-up of `spec` with the lid stopped.
fn sph_rest_system(spec: &Spec) -> (SphSystem, f64) {
    let sc = spec.scene();
    let sim = ChannelSim::new(&sph_config(&sc)).expect("SPH set-up");
    let sys = sim.system();
    let mut particles = sys.particles().clone();
    for i in 0..particles.len() {
        if particles.kind()[i] == ParticleKind::Wall(TOP) {
            particles.vx_mut()[i] = 0.0;
        }
    }
    let walls = sys
        .walls()
        .clone()
        .with_plane_velocity(TOP, [0.0, 0.0])
        .expect("rest walls");
    let rest = SphSystem::new(particles, walls, *sys.params(), sys.lx(), *sys.guard())
        .expect("rest system");
    (rest, sim.dt())
}

fn sph_kappa(sys: &SphSystem) -> Vec<Mat3> {
    let p = sys.particles();
    (0..p.fluid_count())
        .map(|i| kappa2(p.kxx()[i], p.kxy()[i], p.kyx()[i], p.kyy()[i]))
        .collect()
}

/// SPH at rest: all particles' fields stay identical; SPH Couette: particles of one row agree
/// to round-off.
fn sph_checks(out: &mut CaseOutcome, heads: &mut Vec<String>, tier: Tier) {
    let (n, nf, steps, t_c) = match tier {
        Tier::Quick => (10, 64, 400, 0.3),
        Tier::Full => (20, 250, 2000, 1.0),
    };
    let m = Model::hookean(2);
    let mut spec = Spec::polymer("couette", "sph", n, 0.1, 0.1, 0.1, m, nf);
    spec.t_end = t_c;
    // Rest.
    let (mut sys, dt) = sph_rest_system(&spec);
    let sc = spec.scene();
    let p = sc.polymer.as_ref().expect("polymer");
    let mut pc = PolymerCoupling::new(
        p,
        sys.particles().fluid_count(),
        spec.wi,
        spec.beta,
        &sph_kappa(&sys),
    );
    let mut kmax = 0.0f64;
    let mut vmax = 0.0f64;
    for _ in 0..steps {
        sys.step(dt).expect("SPH rest step");
        let k = sph_kappa(&sys);
        kmax = k
            .iter()
            .map(|k| {
                k[0][1]
                    .abs()
                    .max(k[0][0].abs())
                    .max(k[1][0].abs())
                    .max(k[1][1].abs())
            })
            .fold(kmax, f64::max);
        let pp = sys.particles();
        vmax = pp.vx()[..pp.fluid_count()]
            .iter()
            .chain(&pp.vy()[..pp.fluid_count()])
            .map(|v| v.abs())
            .fold(vmax, f64::max);
        if pc.after_flow_step(&k, dt).expect("polymer step") {
            let s = pc.stress_components();
            let nfl = sys.particles().fluid_count();
            let (xx, xy, yy) = sys.particles_mut().tau_mut();
            for (i, v) in s.iter().enumerate().take(nfl) {
                xx[i] = v[0];
                yy[i] = v[1];
                xy[i] = v[2];
            }
            sys.wall_tau().expect("wall tau");
        }
    }
    let (differing, maxd) = fields_identical(&pc);
    let qscale = {
        let (x, _, _) = pc.fields().expect("a fields-model coupling").point(0);
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    };
    out.checks.push(Check::abs(
        format!("SPH at rest ({n} across, {steps} steps): max |Q_p - Q_0| / rms Q over particles and fields"),
        maxd / qscale,
        0.0,
        1e-12,
    ));
    heads.push(format!(
        "SPH at rest: {differing} of {} particles differ bitwise from particle 0 (max |dQ| {maxd:.1e}; max |kappa| {kmax:.1e}, max |v| {vmax:.1e})",
        pc.points() - 1
    ));
    out.tables.push(table(
        "sph_rest",
        vec![
            col("particles differing bitwise", vec![differing as f64]),
            col("max |dQ| [sqrt(kT/H)]", vec![maxd]),
            col("max |kappa| [U/L]", vec![kmax]),
            col("max |v| [U]", vec![vmax]),
        ],
    ));
    // Couette: rows.
    let mut spread_q = 0.0f64;
    let mut spread_t = 0.0f64;
    let mut spread_k = 0.0f64;
    let mut tau_scale = 0.0f64;
    run_sampled(&spec, &[t_c], |run, _, _| {
        if let ChannelRun::Sph(c) = run {
            let (sim, Some(pc)) = (&c.sim, &c.polymer) else {
                return;
            };
            let ys = sim.particles().y();
            let k = sim.kappa();
            let st = pc.stress_components();
            let rows = n;
            for b in 0..rows {
                let members: Vec<usize> = (0..sim.fluid_count())
                    .filter(|&i| {
                        ((ys[i] * rows as f64).floor().max(0.0) as usize).min(rows - 1) == b
                    })
                    .collect();
                let p0 = members[0];
                let (x0, y0, z0) = pc.fields().expect("a fields-model coupling").point(p0);
                for &p in &members[1..] {
                    let (x, y, z) = pc.fields().expect("a fields-model coupling").point(p);
                    for (a, c) in x
                        .iter()
                        .chain(y)
                        .chain(z)
                        .zip(x0.iter().chain(y0).chain(z0))
                    {
                        spread_q = spread_q.max((a - c).abs());
                    }
                    spread_t = spread_t.max((st[p][2] - st[p0][2]).abs());
                    spread_k = spread_k.max((k.xy[p] - k.xy[p0]).abs());
                }
                tau_scale = tau_scale.max(st[p0][2].abs());
            }
        }
    });
    out.checks.push(Check::abs(
        format!("SPH Couette t={t_c}: max |Q_p - Q_row| within rows [sqrt(kT/H)]"),
        spread_q,
        0.0,
        1e-8,
    ));
    out.checks.push(Check::abs(
        format!("SPH Couette t={t_c}: max |tau_p,xy(p) - tau_p,xy(row)| / max |tau_p,xy|"),
        spread_t / tau_scale,
        0.0,
        1e-8,
    ));
    heads.push(format!("SPH Couette rows: max |dQ| {spread_q:.1e}, max |d tau_xy| {spread_t:.1e}, max |d kappa_xy| {spread_k:.1e}"));
    out.tables.push(table(
        "sph_couette_rows",
        vec![
            col("max |dQ| within rows [sqrt(kT/H)]", vec![spread_q]),
            col("max |d tau_xy| within rows [eta0 U/L]", vec![spread_t]),
            col("max |d kappa_xy| within rows [U/L]", vec![spread_k]),
        ],
    ));
}

/// The BCF rule checks.
pub fn rule(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let mut heads = Vec::new();
    rest_1d(&mut out, &mut heads, tier);
    sph_checks(&mut out, &mut heads, tier);
    out.headline = heads.join("; ");
    out
}
