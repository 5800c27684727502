//! Robustness: numerical extremes in the coupled (channel) solvers. The homogeneous-flow
//! extremes of the polymer core are in `polymer_extremes.rs`.
//!
//! * A run that goes unstable stops at once with a diagnosis (step, particle or bin/cell,
//!   position, quantity), exits non-zero and keeps every row written before — complete and
//!   finite, never a NaN row.
//! * FENE b = 2 at Wi = 100 in start-up Couette keeps every connector below √b with finite
//!   stress, on the 1-D solver and with SPH.
//! * The 1-D solver at the extremes of Wi and β gives finite output.

mod util;
use util::TempDir;

use std::path::Path;
use std::process::Command;

use chainsph::coupling::Solver;
use chainsph::polymer::Spring;
use chainsph::run::channel::ChannelRun;
use chainsph::scene::{parse_scene, ChannelScene, Scene};

const BIN: &str = env!("CARGO_BIN_EXE_chainsph");

/// Rows of a CSV file after checking that it is complete and finite: every line has the
/// header's column count, every value is a finite number, the file ends with a newline.
fn complete_finite_rows(path: &Path) -> Vec<Vec<f64>> {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        s.ends_with('\n'),
        "{} does not end with a newline (half-written row)",
        path.display()
    );
    let mut lines = s.lines();
    let ncol = lines.next().expect("header").split(',').count();
    lines
        .enumerate()
        .map(|(i, l)| {
            let v: Vec<f64> = l
                .split(',')
                .map(|c| {
                    c.parse::<f64>().unwrap_or_else(|_| {
                        panic!("{} row {}: {c:?} is not a number", path.display(), i + 1)
                    })
                })
                .collect();
            assert_eq!(
                v.len(),
                ncol,
                "{} row {}: {} columns, header has {ncol}",
                path.display(),
                i + 1,
                v.len()
            );
            assert!(
                v.iter().all(|x| x.is_finite()),
                "{} row {}: non-finite value in {l:?}",
                path.display(),
                i + 1
            );
            v
        })
        .collect()
}

/// The number after the first occurrence of `word ` in `s` that is followed by a number
/// (e.g. "SPH step failed …: step 11: …" → 11).
fn number_after(s: &str, word: &str) -> Option<f64> {
    let pat = format!("{word} ");
    s.match_indices(&pat).find_map(|(i, _)| {
        let rest = &s[i + pat.len()..];
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
            .unwrap_or(rest.len());
        rest[..end].trim_end_matches('.').parse().ok()
    })
}

/// An SPH scene with `[sph] dt` far above the stability limit, output every step.
fn unstable_scene(kind: &str, dt: f64, polymer: bool, density_error_limit: Option<f64>) -> String {
    let mut s = format!(
        "[scene]\nkind = \"{kind}\"\nt_end = 2.0\noutput_interval = {dt}\n\n[flow]\nre = 1.0\n{}\n[sph]\nparticles_across = 10\ndt = {dt}\nallow_unstable_dt = true\n",
        if polymer { "wi = 1.0\nbeta = 0.5\n" } else { "" }
    );
    if let Some(d) = density_error_limit {
        s.push_str(&format!("density_error_limit = {d}\n"));
    }
    if polymer {
        s.push_str("\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = 50\n");
    }
    s
}

/// Requirement (README "Command line"): a run that goes unstable stops with a diagnosis
/// naming the step, the particle (or profile bin), its position and the quantity, exits with
/// code 1 (not 0, not 130, not a panic), and keeps everything written before: history.csv and
/// profile.csv complete and finite (never a NaN row), with every output time up to the last
/// step before the failure. Against: three SPH runs with `[sph] dt` 8–80× the viscous limit
/// 1.25e-3 (`allow_unstable_dt = true`, output at every step), each caught by a different
/// guard: the density band (Couette, Newtonian), the polymer integrator (Couette, Hookean
/// dumbbells, density band widened to 0.99) and the output frame (Poiseuille, particles
/// through the walls leave profile bins empty). Assertion: exact for the exit code and the
/// finiteness; the last row's time must be within one step (dt) before the failure time the
/// message reports, i.e. no completed output time is lost. The `allow_unstable_dt` override
/// must be announced by one warning line.
#[test]
fn unstable_sph_run_stops_with_diagnosis() {
    let cases = [
        (
            "couette newtonian, density guard",
            unstable_scene("couette", 0.01, false, None),
            0.01,
            "density deviation",
        ),
        (
            "couette hookean, polymer guard",
            unstable_scene("couette", 0.05, true, Some(0.99)),
            0.05,
            "flow term",
        ),
        (
            "poiseuille newtonian, frame guard",
            unstable_scene("poiseuille", 0.1, false, Some(0.99)),
            0.1,
            "non-finite",
        ),
    ];
    for (name, text, dt, quantity) in cases {
        let d = TempDir::new("unstable");
        let scene = d.path().join("unstable.toml");
        std::fs::write(&scene, &text).unwrap();
        let out = d.path().join("out");
        let o = Command::new(BIN)
            .env_remove("RUST_BACKTRACE")
            .env("RAYON_NUM_THREADS", "2")
            .arg("run")
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("spawn");
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(
            o.status.code(),
            Some(1),
            "{name}: exit code {:?}:\n{err}",
            o.status.code()
        );
        assert!(!err.contains("panicked"), "{name}: panicked:\n{err}");
        // the override is announced once, as one warning
        assert!(
            err.contains("warning: time step"),
            "{name}: no warning about the unstable dt:\n{err}"
        );
        assert!(
            !err.contains("warning: warning:"),
            "{name}: doubled warning prefix:\n{err}"
        );
        let diag = err.lines().last().unwrap_or("").to_string();
        let step = number_after(&diag, "step")
            .unwrap_or_else(|| panic!("{name}: the diagnosis names no step: {diag}"));
        assert!(step >= 1.0, "{name}: step {step}");
        assert!(
            number_after(&diag, "particle").is_some() || number_after(&diag, "bin").is_some(),
            "{name}: the diagnosis names no particle or bin: {diag}"
        );
        assert!(
            diag.contains("(x, y) = (") || diag.contains(" at ("),
            "{name}: the diagnosis gives no position: {diag}"
        );
        // The stability monitor (bin-averaged transverse velocity, checked at output times)
        // may catch a blow-up before the per-step guard does; either diagnosis is right.
        assert!(
            diag.contains(quantity) || diag.contains("transverse velocity"),
            "{name}: the diagnosis does not name the quantity {quantity:?}: {diag}"
        );
        let t_fail = number_after(&diag, "t =")
            .unwrap_or_else(|| panic!("{name}: no failure time in {diag}"));
        let hist = complete_finite_rows(&out.join("history.csv"));
        let prof = complete_finite_rows(&out.join("profile.csv"));
        assert!(
            hist.len() >= 2,
            "{name}: only {} history rows: the run must fail after a few steps, not at once",
            hist.len()
        );
        let last_t = hist.last().map(|r| r[0]).unwrap_or(f64::NAN);
        assert!(
            last_t <= t_fail + 1e-9 && last_t >= t_fail - dt - 1e-9,
            "{name}: last history row at t = {last_t}, failure at t = {t_fail}: rows before the failure are missing"
        );
        for w in hist.windows(2) {
            assert!(
                (w[1][0] - w[0][0] - dt).abs() < 1e-9,
                "{name}: history rows are not one per step: {} → {}",
                w[0][0],
                w[1][0]
            );
        }
        assert_eq!(
            prof.len() % hist.len(),
            0,
            "{name}: profile.csv has a partial output time"
        );
        assert_eq!(
            prof.last().map(|r| r[0]),
            Some(last_t),
            "{name}: profile.csv and history.csv end at different times"
        );
    }
}

fn channel_scene(text: &str) -> ChannelScene {
    match parse_scene(text) {
        Ok(Scene::Channel(c)) => c,
        other => panic!("scene: {other:?}"),
    }
}

/// max |Q|²/b over every connector of every point and field (FENE only).
fn max_ratio2(run: &ChannelRun) -> f64 {
    let pc = run.polymer().expect("polymer");
    let Spring::Fene { b } = pc.params.spring else {
        panic!("FENE expected")
    };
    let f = pc.fields().expect("a fields-model coupling");
    let mut m = 0.0f64;
    for i in 0..f.qx.len() {
        let q2 = f.qx[i] * f.qx[i] + f.qy[i] * f.qy[i] + f.qz[i] * f.qz[i];
        // NaN must fail the bound, so compare through `max` only after the check
        assert!(q2.is_finite(), "non-finite connector {i}");
        m = m.max(q2 / b);
    }
    m
}

/// Run a FENE b = 2, Wi = 100 start-up Couette scene to the end, checking after every step
/// that every |Q| < √b and every stress is finite; returns the largest |Q|/√b seen.
fn strong_fene(solver: &str, fields: usize) -> f64 {
    let text = format!(
        "[scene]\nkind = \"couette\"\nsolver = \"{solver}\"\nt_end = 3.0\noutput_interval = 0.5\n\n[flow]\nre = 1.0\nwi = 100.0\nbeta = 0.5\n\n[sph]\nparticles_across = 10\n\n[polymer]\nspring = \"fene\"\nb = 2.0\nbeads = 2\nfields = {fields}\nseed = 3\n"
    );
    let scene = channel_scene(&text);
    let mut run = ChannelRun::new(&scene).expect("build");
    let mut worst = 0.0f64;
    let mut steps = 0u64;
    while run.time() < scene.t_end - 1e-9 * run.dt() {
        run.step()
            .unwrap_or_else(|e| panic!("{solver}: step {} failed: {e}", steps + 1));
        steps += 1;
        let r2 = max_ratio2(&run);
        assert!(
            r2 < 1.0,
            "{solver}: step {steps}: |Q|/√b = {} ≥ 1",
            r2.sqrt()
        );
        worst = worst.max(r2);
        let pc = run.polymer().unwrap();
        for (p, s) in pc.stress_components().iter().enumerate() {
            assert!(
                s.iter().all(|v| v.is_finite()),
                "{solver}: step {steps}: point {p} stress {s:?}"
            );
        }
    }
    let f = run.frame(&scene, scene.bins);
    let all =
        f.u.iter()
            .chain(&f.rho)
            .chain(f.tau.iter().flatten())
            .chain([&f.wall.0, &f.wall.1]);
    for v in all {
        assert!(
            v.is_finite(),
            "{solver}: non-finite value in the final frame"
        );
    }
    worst.sqrt()
}

/// Requirement: FENE dumbbells with b = 2 at Wi = 100 in start-up Couette flow (strain 3,
/// local λ_H γ̇ = 100) run on the 1-D solver with every connector strictly below its maximum
/// extension √b at every step and finite stress everywhere. Against: the FENE bound
/// |Q| < √b (METHOD.md §3.1; the semi-implicit solve brackets the root below √b). Exact
/// invariant. Also checks the test is at the extreme it claims: some connector reaches
/// |Q|/√b > 0.9 (equilibrium √⟨Q²⟩/√b = √(3/(b+5)) ≈ 0.65).
#[test]
fn fene_b2_wi100_couette_1d() {
    let worst = strong_fene("channel_1d", 200);
    assert!(
        worst > 0.9,
        "max |Q|/√b = {worst}: the flow did not stretch the springs near their limit"
    );
}

/// Requirement: as `fene_b2_wi100_couette_1d`, for the coupled SPH solver (10 particles
/// across, N_f = 50): every |Q| < √b at every step, finite stress. Against: the FENE bound.
/// Exact invariant; the extreme must be reached (max |Q|/√b > 0.9).
#[test]
fn fene_b2_wi100_couette_sph() {
    let worst = strong_fene("sph", 50);
    assert!(
        worst > 0.9,
        "max |Q|/√b = {worst}: the flow did not stretch the springs near their limit"
    );
}

/// Requirement: the 1-D channel solver at the corners of the admissible (Wi, β) range —
/// Hookean dumbbells (unbounded springs) in start-up Poiseuille flow with Wi ∈ {1e-3, 1e4} and
/// β ∈ {0.01, 0.99} — either runs to t_end with every frame finite or stops with an error;
/// it never produces a non-finite value silently. Against: finiteness of every frame. Exact.
/// (With its step limited by the viscous and the elastic-wave limits, the explicit 1-D solver
/// is stable at all four corners, so each must complete.)
#[test]
fn one_d_extreme_wi_beta_finite() {
    for wi in [1e-3, 1e4] {
        for beta in [0.01, 0.99] {
            let text = format!(
                "[scene]\nkind = \"poiseuille\"\nsolver = \"channel_1d\"\nt_end = 1.0\noutput_interval = 0.1\n\n[flow]\nre = 1.0\nwi = {wi}\nbeta = {beta}\n\n[sph]\nparticles_across = 10\n\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = 50\n"
            );
            let scene = channel_scene(&text);
            let mut run = ChannelRun::new(&scene).expect("build");
            let mut steps = 0u64;
            while run.time() < scene.t_end - 1e-9 * run.dt() {
                run.step().unwrap_or_else(|e| {
                    panic!("Wi = {wi}, β = {beta}: step {} failed: {e}", steps + 1)
                });
                steps += 1;
                if steps.is_multiple_of(50) {
                    let f = run.frame(&scene, scene.bins);
                    let ok =
                        f.u.iter()
                            .chain(f.tau.iter().flatten())
                            .chain([&f.wall.0, &f.wall.1])
                            .all(|v| v.is_finite());
                    assert!(
                        ok,
                        "Wi = {wi}, β = {beta}: non-finite frame at step {steps}"
                    );
                }
            }
            let f = run.frame(&scene, scene.bins);
            assert!(
                f.u.iter()
                    .chain(f.tau.iter().flatten())
                    .all(|v| v.is_finite()),
                "Wi = {wi}, β = {beta}: final frame"
            );
        }
    }
}
