//! Robustness of the `chainsph run` command line, through the real binary: bad input writes
//! nothing, SIGINT/SIGTERM stop cleanly with complete output, kill -9 + `--resume` continues
//! byte for byte, a damaged checkpoint is refused, and results do not depend on the thread
//! count. Every run happens in its own directory under `std::env::temp_dir()` (removed when
//! the test passes, kept for inspection when it fails).

mod util;
use util::*;

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;

// ---------------------------------------------------------------------------------------
// Scenes: small and fast, but long enough (0.6–2 s) to be interrupted mid-run.
// ---------------------------------------------------------------------------------------

/// Homogeneous FENE-chain start-up shear: 200 rows, ~1.5 s on 2 cores.
const HOM: &str = r#"[scene]
kind = "homogeneous"
flow = "shear"
rate = 2.0
t_end = 20.0
dt = 0.01
output_interval = 0.1

[polymer]
spring = "fene"
b = 20.0
beads = 3
fields = 1000
seed = 7

[observables]
molecular = true
"#;

/// Couette start-up, FENE dumbbells, 1-D channel solver: 200 output times, ~1 s.
const C1D: &str = r#"[scene]
kind = "couette"
solver = "channel_1d"
t_end = 2.0
output_interval = 0.01

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "fene"
b = 20.0
beads = 2
fields = 500
seed = 3
"#;

/// Couette start-up, Hookean dumbbells, SPH 10 particles across, Re = 1, N_f = 50: 200
/// output times, ~0.7 s.
const SPH_C: &str = r#"[scene]
kind = "couette"
t_end = 2.0
output_interval = 0.01

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "hookean"
beads = 2
fields = 50
seed = 5
"#;

/// Poiseuille start-up, FENE chains (M = 3), SPH 10 across, N_f = 50, t_end = 0.3.
const SPH_P: &str = r#"[scene]
kind = "poiseuille"
t_end = 0.3
output_interval = 0.01

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "fene"
b = 10.0
beads = 3
fields = 50
seed = 11

[observables]
molecular = true
"#;

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// Uninterrupted run of a scene with RAYON_NUM_THREADS = 2, computed once per test binary.
fn reference(name: &'static str, text: &'static str) -> &'static Outputs {
    static HOM_REF: OnceLock<Outputs> = OnceLock::new();
    static C1D_REF: OnceLock<Outputs> = OnceLock::new();
    static SPH_C_REF: OnceLock<Outputs> = OnceLock::new();
    static SPH_P_REF: OnceLock<Outputs> = OnceLock::new();
    let cell = match name {
        "hom" => &HOM_REF,
        "c1d" => &C1D_REF,
        "sph_c" => &SPH_C_REF,
        "sph_p" => &SPH_P_REF,
        _ => unreachable!(),
    };
    cell.get_or_init(|| {
        let d = TempDir::new(&format!("ref_{name}"));
        let s = write_scene(d.path(), "scene.toml", text);
        let out = d.path().join("out");
        let o = run_to_end(&s, &out, 2, &[]);
        assert!(
            o.status.success(),
            "reference run of {name} failed: {}",
            stderr(&o)
        );
        let r = outputs(&out);
        assert_complete_csv(&r.history, &format!("{name} reference history.csv"));
        assert!(
            r.history.iter().filter(|&&b| b == b'\n').count() > 20,
            "{name}: reference history too short"
        );
        if let Some(p) = &r.profile {
            assert_complete_csv(p, &format!("{name} reference profile.csv"));
        }
        r
    })
}

fn send_signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(child.id().to_string())
        .status()
        .expect("run kill");
    assert!(st.success(), "kill -{sig} failed");
}

// ---------------------------------------------------------------------------------------
// (a) bad input
// ---------------------------------------------------------------------------------------

/// Requirement: a bad scene (or bad option) exits with code 1, prints one message naming the
/// offending key, and writes nothing — no output directory, no scene copy, no CSV — whether the
/// output directory is given (`--out`) or defaulted (`runs/<stem>` under the working
/// directory). This includes the checks made at set-up (`sph.dt` above the stability limit,
/// too few `sph.columns`), which README promises are made "before anything is written".
/// Against: the directory listing before and after. Exact.
#[test]
fn bad_input_writes_nothing() {
    let good_sph = SPH_C;
    let cases: Vec<(&str, String, Vec<&str>, Vec<&str>)> = vec![
        (
            "unknown key",
            HOM.replace("dt = 0.01", "dt = 0.01\ntimestep = 0.01"),
            vec!["timestep", "unknown field"],
            vec![],
        ),
        (
            "out of range",
            HOM.replace("beads = 3", "beads = 1"),
            vec!["`polymer.beads`", "1", "2 ≤ beads"],
            vec![],
        ),
        (
            "missing key",
            HOM.replace("fields = 1000\n", ""),
            vec!["`polymer.fields`", "missing"],
            vec![],
        ),
        (
            "not a multiple",
            HOM.replace("output_interval = 0.1", "output_interval = 0.123"),
            vec!["`scene.output_interval`", "0.123"],
            vec![],
        ),
        (
            "sph.dt above limit",
            good_sph.replace("particles_across = 10", "particles_across = 10\ndt = 0.1"),
            vec!["`sph.dt`", "0.1", "allow_unstable_dt"],
            vec![],
        ),
        (
            "sph.columns too few",
            good_sph.replace(
                "particles_across = 10",
                "particles_across = 10\ncolumns = 2",
            ),
            vec!["`sph.columns`", "2"],
            vec![],
        ),
        (
            "negative --checkpoint-every",
            HOM.to_string(),
            vec!["`--checkpoint-every`", "-1"],
            vec!["--checkpoint-every=-1"],
        ),
        (
            "zero --checkpoint-every",
            HOM.to_string(),
            vec!["`--checkpoint-every`", "0"],
            vec!["--checkpoint-every=0"],
        ),
        (
            "nan --checkpoint-every",
            HOM.to_string(),
            vec!["`--checkpoint-every`", "NaN"],
            vec!["--checkpoint-every=nan"],
        ),
    ];
    for (name, text, needles, extra) in &cases {
        for with_out in [true, false] {
            let d = TempDir::new("bad");
            let scene = write_scene(d.path(), "bad_scene.toml", text);
            let out = d.path().join("out");
            let mut c = cmd(Some(1));
            c.current_dir(d.path()).arg("run").arg(&scene).args(extra);
            if with_out {
                c.arg("--out").arg(&out);
            }
            let o = c.output().expect("spawn");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{name}: exit code {:?}, stderr:\n{err}",
                o.status.code()
            );
            assert!(!err.contains("panicked"), "{name}: panicked:\n{err}");
            for n in needles {
                assert!(
                    err.contains(n),
                    "{name}: message does not contain {n:?}:\n{err}"
                );
            }
            assert_eq!(
                only_entries(d.path()),
                vec!["bad_scene.toml".to_string()],
                "{name} (--out given: {with_out}): something was written"
            );
            // --check refuses the same input (set-up checks included) and writes nothing either
            if extra.is_empty() {
                let o = cmd(Some(1))
                    .current_dir(d.path())
                    .arg("run")
                    .arg(&scene)
                    .arg("--check")
                    .output()
                    .expect("spawn");
                assert_eq!(
                    o.status.code(),
                    Some(1),
                    "{name}: --check accepted it:\n{}",
                    stderr(&o)
                );
                assert_eq!(
                    only_entries(d.path()),
                    vec!["bad_scene.toml".to_string()],
                    "{name}: --check wrote something"
                );
            }
        }
    }
    // a scene file that does not exist: the message names the path, nothing is created
    let d = TempDir::new("missing");
    let o = cmd(Some(1))
        .current_dir(d.path())
        .arg("run")
        .arg("no_such_scene.toml")
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no_such_scene.toml"), "{}", stderr(&o));
    assert!(
        only_entries(d.path()).is_empty(),
        "something was written for a missing scene file"
    );
    // --resume of a directory that is not a run
    let o = cmd(Some(1))
        .arg("run")
        .arg("--resume")
        .arg(d.path().join("nothing"))
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("scene.toml"), "{}", stderr(&o));
    assert!(
        only_entries(d.path()).is_empty(),
        "--resume of a missing directory created something"
    );
}

/// Requirement: with `RUST_BACKTRACE=1` (and `RUST_LIB_BACKTRACE=1`) exported, a user error
/// (bad scene key, out-of-range value, missing file, bad option) prints the message chain
/// only: exit code 1, the message names the key, and no line mentions "backtrace" or
/// "panicking" (a backtrace is for internal bugs, which panic). Against: the stderr text.
/// Exact.
#[test]
fn user_errors_print_no_backtrace() {
    let cases: Vec<(&str, String, Vec<&str>, Vec<&str>)> = vec![
        (
            "unknown key",
            HOM.replace("dt = 0.01", "dt = 0.01\ntimestep = 0.01"),
            vec!["timestep"],
            vec![],
        ),
        (
            "out of range",
            HOM.replace("beads = 3", "beads = 1"),
            vec!["`polymer.beads`"],
            vec![],
        ),
        (
            "set-up check",
            SPH_C.replace("particles_across = 10", "particles_across = 10\ndt = 0.1"),
            vec!["`sph.dt`"],
            vec![],
        ),
        (
            "bad option",
            HOM.to_string(),
            vec!["`--checkpoint-every`"],
            vec!["--checkpoint-every=-1"],
        ),
    ];
    for (name, text, needles, extra) in &cases {
        for check in [false, true] {
            let d = TempDir::new("bt");
            let scene = write_scene(d.path(), "bad_scene.toml", text);
            let mut c = Command::new(BIN);
            c.env("RUST_BACKTRACE", "1")
                .env("RUST_LIB_BACKTRACE", "1")
                .env("RAYON_NUM_THREADS", "1")
                .current_dir(d.path())
                .arg("run")
                .arg(&scene)
                .arg("--out")
                .arg(d.path().join("out"))
                .args(extra);
            if check {
                c.arg("--check");
            }
            let o = c.output().expect("spawn");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{name}: exit code, stderr:\n{err}"
            );
            for n in needles {
                assert!(err.contains(n), "{name}: message lacks {n:?}:\n{err}");
            }
            for line in err.lines() {
                let l = line.to_lowercase();
                assert!(
                    !l.contains("backtrace") && !l.contains("panicking"),
                    "{name} (--check {check}): backtrace-like line {line:?} in:\n{err}"
                );
            }
            assert!(err.starts_with("error: "), "{name}: {err}");
        }
    }
    let o = Command::new(BIN)
        .env("RUST_BACKTRACE", "full")
        .arg("run")
        .arg("/nonexistent/no_such_scene.toml")
        .output()
        .expect("spawn");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no_such_scene.toml"), "{err}");
    assert!(
        !err.to_lowercase().contains("backtrace") && !err.contains("panicking"),
        "{err}"
    );
}

/// The number after `key` in `text` (up to the next space or comma).
fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in:\n{text}"))
        + key.len();
    let t: String = text[i..]
        .trim_start()
        .chars()
        .take_while(|c| !c.is_whitespace() && *c != ',')
        .collect();
    t.parse()
        .unwrap_or_else(|_| panic!("no number after {key:?} ({t:?}) in:\n{text}"))
}

/// Requirement: `run --check` answers what the run will be instead of a debug dump: for
/// channel scenes the particles (fluid/wall) or grid, the fields, Δt with the condition that
/// limits it, flow and polymer steps, total spring-updates, memory and an estimated wall time
/// from a calibration; for homogeneous scenes the same without particles. The counts are
/// consistent (flow steps = ⌈t_end/Δt⌉, polymer steps = flow steps / substeps,
/// spring-updates = polymer steps × chains × (M − 1)), no Rust debug dump is printed, and
/// nothing is written. Against: the scene's parameters; the directory listing. Exact.
#[test]
fn check_prints_the_plan_and_writes_nothing() {
    let sph_sub = SPH_C.replace("seed = 5", "seed = 5\nsubsteps = 4");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "sph",
            sph_sub,
            vec![
                "particles:",
                "fluid +",
                "wall",
                "N_f = 50",
                "time step:",
                "limited by the",
                "flow steps",
                "polymer steps",
                "spring-updates:",
                "memory:",
                "field arrays",
                "calibration:",
                "wall time:",
                "estimate",
            ],
        ),
        (
            "c1d",
            C1D.to_string(),
            vec![
                "grid:",
                "N_f = 500",
                "time step:",
                "limited by the",
                "flow steps",
                "spring-updates:",
                "memory:",
                "wall time:",
                "estimate",
            ],
        ),
        (
            "hom",
            HOM.to_string(),
            vec![
                "N_f = 1000",
                "time step:",
                "2000 polymer steps",
                "spring-updates:",
                "memory:",
                "field arrays",
                "wall time:",
                "estimate",
            ],
        ),
    ];
    for (name, text, needles) in &cases {
        let d = TempDir::new("check");
        let scene = write_scene(d.path(), "s.toml", text);
        let o = cmd(Some(2))
            .current_dir(d.path())
            .arg("run")
            .arg(&scene)
            .arg("--check")
            .output()
            .expect("spawn");
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        assert_eq!(o.status.code(), Some(0), "{name}: {}\n{out}", stderr(&o));
        for n in needles {
            assert!(
                out.contains(n),
                "{name}: --check output lacks {n:?}:\n{out}"
            );
        }
        assert!(
            !out.contains("ChannelScene") && !out.contains("HomogeneousScene"),
            "{name}: still a debug dump:\n{out}"
        );
        assert_eq!(
            only_entries(d.path()),
            vec!["s.toml".to_string()],
            "{name}: --check wrote something"
        );
        if *name == "sph" {
            let dt = number_after(&out, "Δt =");
            let flow = number_after(&out, "steps:");
            assert_eq!(flow, (2.0 / dt - 1e-9).ceil(), "flow steps vs Δt:\n{out}");
            let poly = number_after(&out, "flow steps,");
            assert_eq!(poly, (flow / 4.0).floor(), "polymer steps:\n{out}");
            let fluid = number_after(&out, "particles:");
            let updates = number_after(&out, "spring-updates:");
            let want = poly * fluid * 50.0;
            assert!(
                (updates - want).abs() <= 1e-3 * want,
                "spring-updates {updates} vs {want}:\n{out}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// (b) signals
// ---------------------------------------------------------------------------------------

/// Requirement: SIGINT and SIGTERM during a run stop it after the current step with exit
/// code 130, and the output written so far is complete: every history.csv (and profile.csv)
/// line has the header's column count and ends with a newline, and the rows are a byte prefix
/// of an uninterrupted run's rows (the stop loses nothing and corrupts nothing). Against: the
/// uninterrupted reference run of the same scene. Signals are sent once the run has written
/// at least 5 rows; the test fails if the run finished before the signal (exit code 0).
#[test]
fn signals_stop_cleanly() {
    for (name, text) in [("hom", HOM), ("sph_c", SPH_C)] {
        let r = reference(name, text);
        for sig in ["INT", "TERM"] {
            let d = TempDir::new(&format!("sig_{name}_{sig}"));
            let scene = write_scene(d.path(), "scene_in.toml", text);
            let out = d.path().join("out");
            let mut child = cmd(Some(2))
                .arg("run")
                .arg(&scene)
                .arg("--out")
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("spawn");
            let h = out.join("history.csv");
            wait_until(&mut child, "5 history rows", || lines_in(&h) >= 6);
            send_signal(&child, sig);
            let o = child.wait_with_output().expect("wait");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(130),
                "{name} SIG{sig}: exit code {:?}:\n{err}",
                o.status.code()
            );
            assert!(err.contains("stopped by signal"), "{name} SIG{sig}: {err}");
            // the figures are drawn from what was written before the stop
            let png = if name == "hom" {
                "history_tau_xy.png"
            } else {
                "history_u.png"
            };
            assert!(
                out.join(png).is_file(),
                "{name} SIG{sig}: no {png} after the stop:\n{err}"
            );
            let got = outputs(&out);
            assert_complete_csv(&got.history, &format!("{name} SIG{sig} history.csv"));
            assert!(
                got.history.len() < r.history.len(),
                "{name} SIG{sig}: not interrupted (full output)"
            );
            assert!(
                r.history.starts_with(&got.history),
                "{name} SIG{sig}: history.csv is not a prefix of the uninterrupted run's"
            );
            if let (Some(p), Some(rp)) = (&got.profile, &r.profile) {
                assert_complete_csv(p, &format!("{name} SIG{sig} profile.csv"));
                assert!(
                    rp.starts_with(p),
                    "{name} SIG{sig}: profile.csv is not a prefix of the uninterrupted run's"
                );
                // profile and history describe the same output times
                let times = |b: &[u8]| -> std::collections::BTreeSet<String> {
                    std::str::from_utf8(b)
                        .unwrap()
                        .lines()
                        .skip(1)
                        .map(|l| l.split(',').next().unwrap().to_string())
                        .collect()
                };
                assert_eq!(
                    times(p),
                    times(&got.history),
                    "{name} SIG{sig}: profile.csv and history.csv have different output times"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// (c) kill -9 and resume
// ---------------------------------------------------------------------------------------

/// Requirement: `--checkpoint-every T`, then kill -9 mid-run, then `chainsph run --resume
/// DIR` gives history.csv (and profile.csv) byte-identical to an uninterrupted run, for a
/// homogeneous scene, a 1-D channel scene and an SPH channel scene; the checkpoint is replaced
/// atomically: every observation of checkpoint.bin during the run is a complete file (magic
/// header, trailing checksum of the rest matching), successive checkpoints are new files (a new inode: written
/// to checkpoint.tmp and renamed, never rewritten in place), and no checkpoint.tmp is left once
/// the run completes. Against: the uninterrupted reference run of the same scene. Exact.
#[test]
fn kill9_then_resume_is_byte_identical() {
    for (name, text, every) in [
        ("hom", HOM, "1.0"),
        ("c1d", C1D, "0.1"),
        ("sph_c", SPH_C, "0.1"),
    ] {
        let r = reference(name, text);
        let d = TempDir::new(&format!("kill_{name}"));
        let (out, seen) = run_and_kill(&d, text, every);
        assert!(!seen.is_empty());
        for s in &seen {
            assert!(
                s.complete,
                "{name}: a partial checkpoint.bin was visible during the run: {s:?}"
            );
        }
        let killed = outputs(&out);
        assert!(
            killed.history.len() < r.history.len(),
            "{name}: the run was not killed mid-run"
        );
        let o = cmd(Some(2))
            .arg("run")
            .arg("--resume")
            .arg(&out)
            .arg("--checkpoint-every")
            .arg(every)
            .output()
            .expect("spawn resume");
        assert!(o.status.success(), "{name}: resume failed:\n{}", stderr(&o));
        let got = outputs(&out);
        assert!(got.history == r.history, "{name}: resumed history.csv differs from the uninterrupted run ({} vs {} bytes; first difference at byte {:?})",
            got.history.len(), r.history.len(), got.history.iter().zip(&r.history).position(|(a, b)| a != b));
        assert!(
            got.profile == r.profile,
            "{name}: resumed profile.csv differs from the uninterrupted run"
        );
        let entries = only_entries(&out);
        assert!(
            !entries.iter().any(|e| e.ends_with(".tmp")),
            "{name}: a temporary checkpoint file was left behind: {entries:?}"
        );
        let final_ck =
            look(&out.join("checkpoint.bin")).expect("checkpoint.bin after the resumed run");
        assert!(final_ck.complete, "{name}: final checkpoint {final_ck:?}");
    }
}

/// Requirement: resuming from a damaged checkpoint — truncated, emptied, with a wrong
/// header, with one flipped byte in its data, missing, or from a scene that no longer matches
/// — fails with exit code 1 and a clear message naming the checkpoint file (never a panic,
/// never a silent continuation from wrong data), and leaves the existing output untouched.
/// Against: the directory of a completed homogeneous run with checkpoints, and of an SPH run.
/// Exact.
#[test]
fn damaged_checkpoint_is_refused() {
    let small_hom = HOM
        .replace("t_end = 20.0", "t_end = 2.0")
        .replace("fields = 1000", "fields = 200");
    let small_sph = SPH_C.replace("t_end = 2.0", "t_end = 0.2");
    for (name, text, every) in [
        ("hom", small_hom.as_str(), "0.5"),
        ("sph", small_sph.as_str(), "0.05"),
    ] {
        let base = TempDir::new(&format!("damage_{name}"));
        let scene = write_scene(base.path(), "scene_in.toml", text);
        let out = base.path().join("out");
        let o = run_to_end(&scene, &out, 2, &["--checkpoint-every", every]);
        assert!(o.status.success(), "{}", stderr(&o));
        let ck = std::fs::read(out.join("checkpoint.bin")).expect("checkpoint written");
        assert!(ck.len() > 64);
        let n = ck.len();
        let mut flipped_mid = ck.clone();
        flipped_mid[n / 2] ^= 0x10;
        let mut flipped_end = ck.clone();
        flipped_end[n - 3] ^= 0x01;
        let mut bad_magic = ck.clone();
        bad_magic[..8].copy_from_slice(b"NOTACHKP");
        // (what, new checkpoint bytes or None to delete it, new scene text)
        type Variant = (&'static str, Option<Vec<u8>>, Option<String>);
        let variants: Vec<Variant> = vec![
            ("truncated to half", Some(ck[..n / 2].to_vec()), None),
            ("truncated by 1 byte", Some(ck[..n - 1].to_vec()), None),
            ("truncated to 12 bytes", Some(ck[..12].to_vec()), None),
            ("empty", Some(Vec::new()), None),
            ("wrong header", Some(bad_magic), None),
            ("flipped byte in the middle", Some(flipped_mid), None),
            ("flipped byte near the end", Some(flipped_end), None),
            ("missing", None, None),
            (
                "scene changed",
                Some(ck.clone()),
                Some(text.replace("fields = ", "fields = 1")),
            ),
        ];
        for (what, bytes, new_scene) in variants {
            let d = TempDir::new("damaged");
            let dir = d.path().join("run");
            std::fs::create_dir_all(&dir).unwrap();
            for f in only_entries(&out) {
                std::fs::copy(out.join(&f), dir.join(&f)).unwrap();
            }
            match &bytes {
                Some(b) => std::fs::write(dir.join("checkpoint.bin"), b).unwrap(),
                None => std::fs::remove_file(dir.join("checkpoint.bin")).unwrap(),
            }
            if let Some(s) = &new_scene {
                std::fs::write(dir.join("scene.toml"), s).unwrap();
            }
            let before = outputs(&dir);
            let o = cmd(Some(2))
                .arg("run")
                .arg("--resume")
                .arg(&dir)
                .output()
                .expect("spawn");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{name}, {what}: exit code {:?}, stderr:\n{err}",
                o.status.code()
            );
            assert!(
                !err.contains("panicked"),
                "{name}, {what}: panicked:\n{err}"
            );
            assert!(
                err.contains("checkpoint.bin"),
                "{name}, {what}: the message does not name the checkpoint file:\n{err}"
            );
            assert_eq!(
                outputs(&dir),
                before,
                "{name}, {what}: the existing output was modified by a failed resume"
            );
        }
    }
}

/// `chainsph run --resume DIR` on 2 threads.
fn resume(dir: &Path) -> Output {
    cmd(Some(2))
        .arg("run")
        .arg("--resume")
        .arg(dir)
        .output()
        .expect("spawn resume")
}

/// Requirement: a checkpoint records the scene's physics fingerprint. Editing `[flow] wi` in
/// the run directory's scene.toml between the checkpoint and `--resume` is refused with exit
/// code 1 and a message naming `flow.wi` (and the checkpoint file), leaving the output
/// untouched; editing only `scene.t_end` resumes and continues to the new end time, byte for
/// byte as a run made with that end time from the start. Against: the 1-D Couette scene run to
/// t_end = 1 with checkpoints, then the uninterrupted reference run to t_end = 2. Exact.
#[test]
fn resume_refuses_changed_physics_and_allows_a_new_t_end() {
    let short = C1D.replace("t_end = 2.0", "t_end = 1.0");
    let base = TempDir::new("fingerprint");
    let scene = write_scene(base.path(), "scene_in.toml", &short);
    let out = base.path().join("out");
    let o = run_to_end(&scene, &out, 2, &["--checkpoint-every", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = outputs(&out);
    std::fs::write(
        out.join("scene.toml"),
        short.replace("wi = 1.0", "wi = 2.0"),
    )
    .unwrap();
    let o = resume(&out);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "changed wi: stderr:\n{err}");
    assert!(
        err.contains("flow.wi") && err.contains("checkpoint.bin"),
        "the message does not name flow.wi and the checkpoint:\n{err}"
    );
    assert!(
        !err.contains("scene.t_end") || err.contains("only scene.t_end"),
        "an unchanged key is named as changed:\n{err}"
    );
    assert!(
        outputs(&out) == before,
        "a refused resume modified the output"
    );
    std::fs::write(out.join("scene.toml"), C1D).unwrap();
    let o = resume(&out);
    assert!(
        o.status.success(),
        "resume with a new t_end failed:\n{}",
        stderr(&o)
    );
    let r = reference("c1d", C1D);
    let got = outputs(&out);
    assert!(
        got.history == r.history && got.profile == r.profile,
        "resumed to the new t_end, the output differs from the uninterrupted run ({} vs {} history bytes)",
        got.history.len(),
        r.history.len()
    );
}

// ---------------------------------------------------------------------------------------
// (d) reproducibility across thread counts
// ---------------------------------------------------------------------------------------

/// Requirement (README "Units of every output"): the same scene and seed give the same bytes
/// for any thread count. Against: RAYON_NUM_THREADS = 1 versus the reference run with 2, for
/// a homogeneous scene, Couette on the 1-D solver, Couette with SPH and Poiseuille with SPH
/// (FENE chains, molecular observables). Exact (byte comparison of history.csv and
/// profile.csv).
#[test]
fn thread_count_reproducibility() {
    for (name, text) in [
        ("hom", HOM),
        ("c1d", C1D),
        ("sph_c", SPH_C),
        ("sph_p", SPH_P),
    ] {
        let r = reference(name, text);
        let d = TempDir::new(&format!("threads_{name}"));
        let scene = write_scene(d.path(), "scene_in.toml", text);
        let out = d.path().join("out");
        let o = run_to_end(&scene, &out, 1, &[]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let got = outputs(&out);
        assert!(
            got.history == r.history,
            "{name}: history.csv differs between 1 and 2 threads"
        );
        assert!(
            got.profile == r.profile,
            "{name}: profile.csv differs between 1 and 2 threads"
        );
        if name != "hom" {
            assert!(
                r.profile.is_some(),
                "{name}: channel run without profile.csv"
            );
        }
    }
}
