//! Molecular information in channel flows (METHOD.md §5; `[observables] molecular = true`):
//! stretch, orientation angle and thickness vs t for M = 2, 3, 5, 10, with their known limits.
//!
//! * Hookean chains: ⟨G_yy⟩ stays at equilibrium in any v_x(y) flow (dQ_y has no flow term),
//!   thickness √(⟨Q²⟩/3 · (M² − 1)/(6M)) with ⟨Q²⟩ = 3.
//! * Steady Hookean dumbbell shear: tan 2χ = 1/Wi_local, Wi_local = Wi·du/dy.
//! * FENE: at t = 0 the equilibrium values √(3/((M−1)(b+5))) (stretch) and
//!   √(b/(b+5) · (M²−1)/(6M)) (thickness).
//! * Every model, both solvers: the molecular observables of a channel point equal, paired
//!   (same seed), those of the homogeneous driver advanced along that point's own local rate
//!   history (κ after every flow step, Wi-scaled, interval-averaged as METHOD.md §4.7 says).
//!   This replaces "stretch < 1" and "|Qᵢ| < √b", which the semi-implicit scheme guarantees
//!   by construction and so could not fail.

use super::common::*;
use crate::coupling::kappa2;
use crate::coupling::Solver;
use crate::polymer::{observables, ChainIntegrator, Mat3, Spring, ZERO3};
use crate::run::channel::ChannelRun;
use crate::run::homogeneous::HomogeneousState;
use crate::scene::{self, HomogeneousScene, Scene};
use crate::verify::{CaseOutcome, Check, Tier};

/// Tolerance of the paired replay: the coupled point and the homogeneous driver start from
/// the same fields (same seed) and use the same Wiener tables and the same step constants,
/// so they agree to round-off. Measured once (2026-12-15, quick tier, 2 threads): 0 for
/// every model (bitwise); 1e-9 absolute (stretch, thickness; angle in degrees) leaves room
/// for a reordered floating-point sum while any real difference — a missing Wi factor in κ
/// or Δt̂, a stale κ, observables of the wrong point — is O(1e-3) or more after one step.
const REPLAY_TOL: f64 = 1e-9;

/// The homogeneous driver (`run::homogeneous::HomogeneousState` of a parsed homogeneous
/// scene with the same chain, N_f and seed) advanced along one channel point's local rate
/// history: κ in λ_H units = Wi × κ_flow, Δt̂ = (flow time of the polymer interval)/Wi, with
/// the interval's trapezoidal mean κ when `substeps` > 1 (METHOD.md §4.7; coupling.rs).
struct Replay {
    scene: HomogeneousScene,
    integ: ChainIntegrator,
    st: HomogeneousState,
    wi: f64,
    substeps: usize,
    k_begin: Mat3,
    k_last: Mat3,
    k_sum: Mat3,
    pending: usize,
    dt_acc: f64,
}

impl Replay {
    fn new(spec: &Spec, k0: Mat3) -> Self {
        let m = spec.model.expect("polymer");
        let spring = match m.spring {
            Spring::Hookean => "spring = \"hookean\"\n".to_string(),
            Spring::Fene { b } => format!("spring = \"fene\"\nb = {b:?}\n"),
        };
        let text = format!(
            "[scene]\nkind = \"homogeneous\"\nflow = \"shear\"\nrate = 1.0\nt_end = 1.0\ndt = 0.001\noutput_interval = 1.0\n\n[polymer]\n{spring}beads = {}\nfields = {}\nintegrator = \"semi_implicit\"\nseed = {}\n",
            m.beads, spec.fields, spec.seed
        );
        let scene = match scene::parse_scene(&text) {
            Ok(Scene::Homogeneous(h)) => h,
            other => panic!("homogeneous replay scene: {:?}\n{text}", other.err()),
        };
        let integ = scene.polymer.integrator();
        let st = HomogeneousState::new(&scene);
        Replay {
            scene,
            integ,
            st,
            wi: spec.wi,
            substeps: spec.substeps,
            k_begin: k0,
            k_last: k0,
            k_sum: ZERO3,
            pending: 0,
            dt_acc: 0.0,
        }
    }

    /// One flow step of length `dt` that ended with the point's gradient `k` (flow units).
    fn flow_step(&mut self, k: Mat3, dt: f64) {
        for a in 0..3 {
            for b in 0..3 {
                self.k_sum[a][b] += 0.5 * (self.k_last[a][b] + k[a][b]);
            }
        }
        self.k_last = k;
        self.pending += 1;
        self.dt_acc += dt;
        if self.pending < self.substeps {
            return;
        }
        let scale = |m: &Mat3, s: f64| {
            let mut r = *m;
            r.iter_mut().flatten().for_each(|v| *v *= s);
            r
        };
        let dt_hat = self.dt_acc / self.wi;
        let (kn, kn1) = if self.substeps == 1 {
            (scale(&self.k_begin, self.wi), scale(&k, self.wi))
        } else {
            let avg = scale(&self.k_sum, self.wi / self.substeps as f64);
            (avg, avg)
        };
        let step = self.st.step;
        let ctx = self
            .integ
            .context(&kn, &kn1, dt_hat, step, 0)
            .expect("replay context");
        let p = &self.scene.polymer;
        self.st.noise.fill(p.seed, step, dt_hat, &self.integ.chain);
        self.integ
            .advance(
                &mut self.st.fields,
                std::slice::from_ref(&ctx),
                &self.st.noise,
                step,
            )
            .expect("replay step");
        self.st.step += 1;
        self.pending = 0;
        self.dt_acc = 0.0;
        self.k_sum = ZERO3;
        self.k_begin = k;
    }

    /// (stretch, angle, thickness) of the replayed ensemble.
    fn molecular(&self) -> [f64; 3] {
        let (qx, qy, qz) = self.st.fields.point(0);
        let m = observables::molecular(
            &self.scene.polymer.spring,
            self.st.fields.springs,
            qx,
            qy,
            qz,
        );
        [m.stretch, m.orientation_angle, m.thickness]
    }
}

/// Velocity gradient of point `p` as the coupling receives it (flow units).
fn point_kappa(run: &ChannelRun, p: usize) -> Mat3 {
    match run {
        ChannelRun::OneD(c) => c.kappa()[p],
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let k = sim.kappa();
            kappa2(k.xx[p], k.xy[p], k.yx[p], k.yy[p])
        }
    }
}

/// Molecular estimate at height `y`, quadratic interpolation of the per-point values and SEs
/// (1-D cells; SPH: mean over the particles of each bin).
fn mol_at(run: &ChannelRun, n: usize, y: f64) -> [f64; 6] {
    let pc = run.polymer().expect("polymer");
    let yc: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) / n as f64).collect();
    let w = interp_weights(&yc, y);
    let mut out = [0.0; 6];
    let mut add = |p: usize, wt: f64| {
        let m = pc.molecular(p).expect("a fields-model coupling");
        for (o, v) in out.iter_mut().zip(m.columns()) {
            *o += wt * v;
        }
    };
    match run {
        ChannelRun::OneD(_) => {
            for &(j, wj) in &w {
                add(j, wj);
            }
        }
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let ys = sim.particles().y();
            for &(b, wb) in &w {
                let members: Vec<usize> = (0..sim.fluid_count())
                    .filter(|&i| ((ys[i] * n as f64).floor().max(0.0) as usize).min(n - 1) == b)
                    .collect();
                let inv = 1.0 / members.len().max(1) as f64;
                for &i in &members {
                    add(i, wb * inv);
                }
            }
        }
    }
    out
}

/// Per-run time series at y = 0.5: t, stretch, SE, angle, SE, thickness, SE; plus the largest
/// deviation of the replayed points' molecular observables from the homogeneous replay.
struct MolSeries {
    t: Vec<f64>,
    v: Vec<[f64; 6]>,
    /// max over the replayed points and sample times of |coupled − replay| per observable
    /// (stretch, angle [deg], thickness); the angle only where the flow is not at rest.
    replay_dev: [f64; 3],
    /// All points' thickness deviations from equilibrium at the last time, |δ − δ_eq|/SE max.
    last_all_z: f64,
    frame_mol_ok: bool,
}

fn mol_run(spec: &Spec, times: &[f64], eq_thickness: f64) -> MolSeries {
    let mut s = MolSeries {
        t: Vec::new(),
        v: Vec::new(),
        replay_dev: [0.0; 3],
        last_all_z: 0.0,
        frame_mol_ok: true,
    };
    let sc = spec.scene();
    let mut run = new_run(&sc, spec);
    // replayed points: 1-D the centre and the wall cells; SPH the first fluid particle of
    // the middle row and the one nearest the moving wall
    let points: Vec<usize> = match &run {
        ChannelRun::OneD(c) => vec![c.n / 2, 0, c.n - 1],
        ChannelRun::Sph(c) => {
            let sim = &c.sim;
            let ys = sim.particles().y();
            let nearest = |target: f64| {
                (0..sim.fluid_count())
                    .min_by(|&a, &b| {
                        (ys[a] - target)
                            .abs()
                            .partial_cmp(&(ys[b] - target).abs())
                            .expect("finite y")
                    })
                    .expect("fluid particles")
            };
            vec![nearest(0.5), nearest(1.0)]
        }
    };
    let mut replays: Vec<Replay> = points
        .iter()
        .map(|&p| Replay::new(spec, point_kappa(&run, p)))
        .collect();
    let mut all_times = vec![0.0];
    all_times.extend_from_slice(times);
    let eps = 1e-9 * run.dt();
    for (i, &t) in all_times.iter().enumerate() {
        while run.time() < t - eps {
            run.step()
                .unwrap_or_else(|e| panic!("run failed: {e}\n{}", spec.text()));
            let dt = run.dt();
            for (r, &p) in replays.iter_mut().zip(&points) {
                r.flow_step(point_kappa(&run, p), dt);
            }
        }
        let f = run.frame(&sc, spec.n);
        s.frame_mol_ok &=
            f.mol.len() == spec.n && f.mol.iter().all(|m| m.iter().all(|v| v.is_finite()));
        {
            let pc = run.polymer().expect("polymer");
            for (r, &p) in replays.iter().zip(&points) {
                let m = pc.molecular(p).expect("a fields-model coupling");
                let h = r.molecular();
                let c = [m.stretch, m.orientation_angle, m.thickness];
                for q in 0..3 {
                    if q == 1 && i == 0 {
                        continue; // the angle is undefined at rest
                    }
                    s.replay_dev[q] = s.replay_dev[q].max((c[q] - h[q]).abs());
                }
            }
        }
        s.t.push(f.t);
        s.v.push(mol_at(&run, spec.n, 0.5));
        if i + 1 == all_times.len() {
            let pc = run.polymer().expect("polymer");
            for p in 0..pc.points() {
                let m = pc.molecular(p).expect("a fields-model coupling");
                s.last_all_z = s
                    .last_all_z
                    .max((m.thickness - eq_thickness).abs() / m.thickness_se);
            }
        }
    }
    s
}

/// Steady Hookean-dumbbell orientation angle in homogeneous start-up shear at time t (flow
/// units, λ = Wi, rate γ̇): χ = ½ atan2(2C_xy, C_xx − C_yy), C_xy = Wiγ̇(1 − e^{−t/Wi}),
/// C_xx − C_yy = 2(Wiγ̇)²(1 − e^{−s} − s e^{−s}), s = t/Wi (degrees).
fn dumbbell_angle(wi_local: f64, s: f64) -> f64 {
    let cxy = wi_local * (1.0 - (-s).exp());
    let n = 2.0 * wi_local * wi_local * (1.0 - (-s).exp() - s * (-s).exp());
    (0.5 * (2.0 * cxy).atan2(n)).to_degrees()
}

/// Molecular information for M = 2, 3, 5, 10 in start-up Couette flow, with sanity checks.
pub fn molecular(tier: Tier) -> CaseOutcome {
    let mut out = CaseOutcome::default();
    let (re, wi, beta) = (0.1, 1.0, 0.1);
    let (n, nf, sub, t_end, t_steady) = match tier {
        Tier::Quick => (12, 200, 20, 5.0, 10.0),
        // Substeps 20 as in the quick tier (Δt_Q ≈ 1e-3 L/U at 20 cells): with 10 the
        // FENE M = 10 run alone took ~450 s, the case's critical path in the full tier.
        Tier::Full => (20, 1000, 20, 10.0, 15.0),
    };
    let times = sample_times(0.05, 1.0, 0.25, t_end);
    let marks = [0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 7.5, 10.0];
    let beads = [2usize, 3, 5, 10];
    let b = 10.0;
    let mut heads = Vec::new();
    // (kind, model) runs in parallel: Hookean and FENE b = 10 chains.
    let mut models: Vec<Model> = beads.iter().map(|&m| Model::hookean(m)).collect();
    models.extend(beads.iter().map(|&m| Model::fene(b, m)));
    let eq_thick = |m: &Model| -> f64 {
        let q2 = match m.spring {
            Spring::Hookean => 3.0,
            Spring::Fene { b } => 3.0 * b / (b + 5.0),
        };
        let mm = m.beads as f64;
        (q2 / 3.0 * (mm * mm - 1.0) / (6.0 * mm)).sqrt()
    };
    let idx: Vec<u64> = (0..models.len() as u64).collect();
    let series: Vec<MolSeries> = replicas(&idx, |i| {
        let m = models[i as usize];
        let mut spec = Spec::polymer("couette", "channel_1d", n, re, wi, beta, m, nf);
        spec.substeps = sub;
        spec.molecular = true;
        spec.t_end = t_end;
        mol_run(&spec, &times, eq_thick(&m))
    });
    for (m, s) in models.iter().zip(&series) {
        let lab = m.label();
        let eq = eq_thick(m);
        out.checks.push(Check::abs(
            format!("{lab}: frame molecular columns present and finite (1 = yes)"),
            if s.frame_mol_ok { 1.0 } else { 0.0 },
            1.0,
            0.0,
        ));
        for (q, name) in ["stretch", "orientation angle [deg]", "thickness"]
            .iter()
            .enumerate()
        {
            out.checks.push(Check::abs(
                format!("{lab}: {name} at centre and wall cells vs homogeneous driver at the local rate history (paired)"),
                s.replay_dev[q],
                0.0,
                REPLAY_TOL,
            ));
        }
        match m.spring {
            Spring::Hookean => {
                // Thickness stays at equilibrium (semi-implicit bias on ⟨Q_y²⟩ at rest is
                // −Δt̂ aₖ/8 ≤ 2e-3 relative here, well below 4 SE).
                for (i, &t) in s.t.iter().enumerate() {
                    if i == 0 || is_mark(times[i - 1], &marks) {
                        out.checks.push(Check::abs(
                            format!("{lab} t={t:.2}: thickness at y=0.5 (equilibrium in shear)"),
                            s.v[i][4],
                            eq,
                            4.0 * s.v[i][5] + 2e-3 * eq,
                        ));
                    }
                }
                out.checks.push(Check::at_most(
                    format!("{lab} t={t_end}: max over cells |thickness - eq|/SE"),
                    s.last_all_z,
                    4.0,
                    0.0,
                ));
            }
            Spring::Fene { b } => {
                let l = (m.beads as f64 - 1.0) * b.sqrt();
                let s_eq = (3.0 / ((m.beads as f64 - 1.0) * (b + 5.0))).sqrt();
                let _ = l;
                out.checks.push(Check::abs(
                    format!("{lab} t=0: stretch (equilibrium sqrt(3/((M-1)(b+5))))"),
                    s.v[0][0],
                    s_eq,
                    4.0 * s.v[0][1],
                ));
                out.checks.push(Check::abs(
                    format!("{lab} t=0: thickness (equilibrium)"),
                    s.v[0][4],
                    eq,
                    4.0 * s.v[0][5],
                ));
                let last = s.v.last().expect("samples");
                out.checks.push(Check::at_most(format!("{lab} t={t_end}: thickness does not exceed equilibrium (FENE thins in shear)"), last[4], eq, 4.0 * last[5]));
                if m.beads >= 3 {
                    // significant growth (at M = 2, Wi = 1 the growth, ~6%, is below 4 SE at this N_f)
                    out.checks.push(Check::at_least(format!("{lab} t={t_end}: stretch - 4 SE exceeds equilibrium (chains stretch in shear)"), last[0] - 4.0 * last[1], s_eq, 0.0));
                }
                heads.push(format!(
                    "{lab}: stretch {:.3} → {:.3}, angle {:.1}°, thickness {:.3} → {:.3}",
                    s.v[0][0], last[0], last[2], s.v[0][4], last[4]
                ));
            }
        }
    }
    // FENE: the orientation angle at the end decreases with M (λ₁ grows like M², dumbbell scale).
    let fene_last: Vec<f64> = series[beads.len()..]
        .iter()
        .map(|s| s.v.last().expect("samples")[2])
        .collect();
    let fene_se: Vec<f64> = series[beads.len()..]
        .iter()
        .map(|s| s.v.last().expect("samples")[3])
        .collect();
    // The two ensembles are independent runs: the SE of the difference is the root sum of
    // squares (the sum used before overstated it up to √2).
    out.checks.push(Check::at_least(
        format!("FENE b={b}: angle(M=2) - angle(M=10) - 4 SE at t={t_end} [deg] (more elastic, more aligned)"),
        fene_last[0] - fene_last[3] - 4.0 * fene_se[0].hypot(fene_se[3]),
        0.0,
        0.0,
    ));
    // Steady Hookean dumbbell orientation: tan 2χ = 1/Wi_local.
    {
        let m = Model::hookean(2);
        let mut spec = Spec::polymer("couette", "channel_1d", n, re, wi, beta, m, 4 * nf);
        spec.substeps = sub;
        spec.molecular = true;
        spec.t_end = t_steady;
        let mut chi = [0.0; 6];
        let mut rate = 0.0;
        run_sampled(&spec, &[t_steady], |run, _, _| {
            chi = mol_at(run, n, 0.5);
            if let ChannelRun::OneD(c) = run {
                rate = 0.5 * (c.kappa()[n / 2 - 1][0][1] + c.kappa()[n / 2][0][1]);
            }
        });
        let wl = wi * rate;
        let expected = (0.5 * (1.0 / wl).atan()).to_degrees();
        // Remaining start-up transient: the homogeneous start-up angle one time unit late
        // (the channel flow is established by t ≈ 1), ×2.
        let transient = 2.0 * (dumbbell_angle(wl, (t_steady - 1.0) / wi) - expected).abs();
        out.checks.push(Check::abs(
            format!("Hookean M=2 steady Couette t={t_steady}: orientation angle = 0.5 atan(1/Wi_local) [deg]"),
            chi[2],
            expected,
            4.0 * chi[3] + transient,
        ));
        heads.push(format!(
            "Hookean dumbbell steady: chi {:.2}° ± {:.2}° vs {:.2}° (Wi_local {wl:.5})",
            chi[2], chi[3], expected
        ));
    }
    // Figures and tables: stretch, angle, thickness vs t at y = 0.5 for M = 2, 3, 5, 10.
    for (kind_i, kind) in ["hookean", "fene10"].iter().enumerate() {
        for (q, (qname, unit)) in [
            ("stretch", "[-]"),
            ("orientation_angle", "[deg]"),
            ("thickness", "[sqrt(kT/H)]"),
        ]
        .iter()
        .enumerate()
        {
            let mut ser = Vec::new();
            for (bi, &mm) in beads.iter().enumerate() {
                let s = &series[kind_i * beads.len() + bi];
                let (t, v, e): (Vec<f64>, Vec<f64>, Vec<f64>) = if q == 1 {
                    // the angle is undefined at t = 0 (rest)
                    (
                        s.t[1..].to_vec(),
                        s.v[1..].iter().map(|r| r[2]).collect(),
                        s.v[1..].iter().map(|r| r[3]).collect(),
                    )
                } else {
                    (
                        s.t.clone(),
                        s.v.iter().map(|r| r[2 * q]).collect(),
                        s.v.iter().map(|r| r[2 * q + 1]).collect(),
                    )
                };
                ser.push(points(format!("M={mm}"), t, v, e));
                if q == 2 {
                    let eq = eq_thick(&models[kind_i * beads.len() + bi]);
                    ser.push(line(
                        format!("equilibrium M={mm}"),
                        vec![0.0, t_end],
                        vec![eq, eq],
                    ));
                }
            }
            out.figures.push(figure(
                format!("molecular_{kind}_{qname}"),
                format!(
                    "{} chains, start-up Couette (Re, Wi, beta) = ({re}, {wi}, {beta}), y = 0.5: {qname} vs t (1-D, N_f = {nf}, ±2 SE)",
                    if kind_i == 0 { "Hookean".to_string() } else { format!("FENE b={b}") }
                ),
                "t [L/U]",
                &format!("{qname} {unit}"),
                false,
                ser,
            ));
        }
        for (bi, &mm) in beads.iter().enumerate() {
            let s = &series[kind_i * beads.len() + bi];
            out.tables.push(table(
                format!("molecular_{kind}_m{mm}_y0.5"),
                vec![
                    col("t [L/U]", s.t.clone()),
                    col("stretch [-]", s.v.iter().map(|r| r[0]).collect()),
                    col("stretch_se [-]", s.v.iter().map(|r| r[1]).collect()),
                    col(
                        "orientation_angle [deg]",
                        s.v.iter().map(|r| r[2]).collect(),
                    ),
                    col(
                        "orientation_angle_se [deg]",
                        s.v.iter().map(|r| r[3]).collect(),
                    ),
                    col("thickness [sqrt(kT/H)]", s.v.iter().map(|r| r[4]).collect()),
                    col(
                        "thickness_se [sqrt(kT/H)]",
                        s.v.iter().map(|r| r[5]).collect(),
                    ),
                ],
            ));
        }
    }
    // The SPH solver produces the same molecular output (one short FENE chain run).
    {
        let m = Model::fene(b, 3);
        let mut spec = Spec::polymer("couette", "sph", 10, re, wi, beta, m, 64);
        spec.substeps = 20;
        spec.molecular = true;
        spec.t_end = 0.2;
        let s = mol_run(&spec, &[0.1, 0.2], eq_thick(&m));
        out.checks.push(Check::abs(
            "SPH FENE b=10 M=3: frame molecular columns present and finite (1 = yes)",
            if s.frame_mol_ok { 1.0 } else { 0.0 },
            1.0,
            0.0,
        ));
        for (q, name) in ["stretch", "orientation angle [deg]", "thickness"]
            .iter()
            .enumerate()
        {
            out.checks.push(Check::abs(
                format!("SPH FENE b=10 M=3: {name} of two particles vs homogeneous driver at their rate history (paired)"),
                s.replay_dev[q],
                0.0,
                REPLAY_TOL,
            ));
        }
    }
    // The real driver's history table (the one history.csv is written from) carries the
    // molecular columns at the probes.
    {
        let m = Model::fene(b, 2);
        let mut spec = Spec::polymer("couette", "channel_1d", 4, re, wi, beta, m, 16);
        spec.molecular = true;
        spec.t_end = 0.01;
        let sc = spec.scene();
        let (res, tables) = crate::run::channel::collect(&sc, &mut crate::run::Silent);
        let ok = res.is_ok()
            && ["stretch_y0.5", "orientation_angle_y0.5", "thickness_y0.5"]
                .iter()
                .all(|c| tables.history.has(c));
        out.checks.push(Check::abs(
            "history.csv has stretch/orientation_angle/thickness probe columns (1 = yes)",
            if ok { 1.0 } else { 0.0 },
            1.0,
            0.0,
        ));
    }
    out.headline = heads.join("; ");
    out
}
