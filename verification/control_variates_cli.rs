//! Control variates (`polymer.variance_reduction`) through the real `chainsph run` binary:
//! kill -9 + `--resume` continues byte for byte with a control variate on (homogeneous, 1-D
//! channel and SPH channel scenes, both control variates), the output does not depend on the
//! thread count, the main fields are not perturbed by the control (uncorrected molecular
//! columns identical to a run without it), and a checkpoint written with one control variate
//! is refused by a scene with another. Every run happens in its own directory under
//! `std::env::temp_dir()` (removed when the test passes, kept for inspection when it fails).

use std::collections::BTreeMap;
use std::sync::Mutex;

mod util;
use util::*;

// ---------------------------------------------------------------------------------------
// Scenes: small, but long enough (~1–2 s on 2 cores) to be killed mid-run.
// ---------------------------------------------------------------------------------------

/// Homogeneous start-up shear, FENE dumbbells b = 50 with the Hookean control, molecular
/// observables on (uncorrected): 200 rows.
const HOM_HK: &str = r#"[scene]
kind = "homogeneous"
flow = "shear"
rate = 1.0
t_end = 20.0
dt = 0.01
output_interval = 0.1

[polymer]
spring = "fene"
b = 50.0
beads = 2
fields = 1000
seed = 7
variance_reduction = "hookean"

[observables]
molecular = true
"#;

/// Homogeneous start-up shear, Hookean chains M = 3 with the equilibrium control
/// (κ = 0 twin fields, exact mean from the Rouse moments), trapezoidal: 200 rows.
const HOM_EQ: &str = r#"[scene]
kind = "homogeneous"
flow = "shear"
rate = 0.5
t_end = 20.0
dt = 0.01
output_interval = 0.1

[polymer]
spring = "hookean"
beads = 3
fields = 800
integrator = "trapezoidal"
seed = 9
variance_reduction = "equilibrium"
"#;

/// Couette start-up, FENE dumbbells b = 50 with the Hookean control, 1-D channel solver,
/// substeps 2: 200 output times.
const C1D_HK: &str = r#"[scene]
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
b = 50.0
beads = 2
fields = 500
seed = 3
substeps = 2
variance_reduction = "hookean"
"#;

/// Poiseuille start-up, Hookean dumbbells with the equilibrium control, SPH 10 across,
/// (Re, Wi, β) = (1, 0.5, 0.5): 100 output times.
const SPH_P_EQ: &str = r#"[scene]
kind = "poiseuille"
t_end = 1.0
output_interval = 0.01

[flow]
re = 1.0
wi = 0.5
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "hookean"
beads = 2
fields = 50
seed = 5
variance_reduction = "equilibrium"
"#;

/// Couette start-up, FENE dumbbells b = 50 with the Hookean control, SPH 10 across: 100
/// output times.
const SPH_C_HK: &str = r#"[scene]
kind = "couette"
t_end = 1.0
output_interval = 0.01

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10

[polymer]
spring = "fene"
b = 50.0
beads = 2
fields = 50
seed = 13
variance_reduction = "hookean"
"#;

/// (name, scene, --checkpoint-every) of every scene above.
const SCENES: [(&str, &str, &str); 5] = [
    ("hom_hk", HOM_HK, "1.0"),
    ("hom_eq", HOM_EQ, "1.0"),
    ("c1d_hk", C1D_HK, "0.1"),
    ("sph_p_eq", SPH_P_EQ, "0.05"),
    ("sph_c_hk", SPH_C_HK, "0.05"),
];

// ---------------------------------------------------------------------------------------
// Helpers (as in verification/robustness_cli.rs)
// ---------------------------------------------------------------------------------------

/// A fresh directory under the system temp dir; removed on drop unless the test panicked.
fn reference(name: &'static str, text: &'static str) -> Outputs {
    static REFS: Mutex<BTreeMap<&'static str, Outputs>> = Mutex::new(BTreeMap::new());
    if let Some(r) = REFS.lock().unwrap().get(name) {
        return r.clone();
    }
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
    REFS.lock().unwrap().insert(name, r.clone());
    r
}

/// The column `name` of a CSV file.
fn column(bytes: &[u8], name: &str) -> Vec<String> {
    let s = std::str::from_utf8(bytes).expect("UTF-8");
    let mut lines = s.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().to_string())
        .collect()
}

// ---------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------

/// Requirement (issue 13, README "Command line"): with a control variate on, `--checkpoint-every
/// T`, kill -9 mid-run, then `chainsph run --resume DIR` gives history.csv (and profile.csv)
/// byte-identical to an uninterrupted run, for homogeneous scenes with each control variate
/// (FENE + Hookean control, Hookean chains + equilibrium control), a 1-D Couette scene with the
/// Hookean control and substeps, and SPH Poiseuille (equilibrium) and Couette (Hookean) scenes;
/// every observation of checkpoint.bin during the run is a complete file. The control fields
/// and their Rouse moments are part of the checkpoint. Against: the uninterrupted run. Exact.
#[test]
fn control_variate_kill9_then_resume_is_byte_identical() {
    for (name, text, every) in SCENES {
        let r = reference(name, text);
        let d = TempDir::new(&format!("kill_{name}"));
        let (out, seen) = run_and_kill(&d, text, every);
        assert!(!seen.is_empty());
        // complete = magic header and a trailing checksum matching the rest (the postcard
        // body's length varies from checkpoint to checkpoint, so equal lengths prove nothing)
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
        assert!(
            got.history == r.history,
            "{name}: resumed history.csv differs from the uninterrupted run ({} vs {} bytes; first difference at byte {:?})",
            got.history.len(),
            r.history.len(),
            got.history.iter().zip(&r.history).position(|(a, b)| a != b)
        );
        assert!(
            got.profile == r.profile,
            "{name}: resumed profile.csv differs from the uninterrupted run"
        );
        let entries = only_entries(&out);
        assert!(
            !entries.iter().any(|e| e.ends_with(".tmp")),
            "{name}: a temporary checkpoint file was left behind: {entries:?}"
        );
    }
}

/// Requirement (README "Units of every output", issue 13 constraints): with a control variate
/// on, the same scene and seed give the same bytes for any thread count. Against:
/// RAYON_NUM_THREADS = 1 versus the reference run with 2, for every scene above. Exact.
#[test]
fn control_variate_thread_count_reproducibility() {
    for (name, text, _) in SCENES {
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
    }
}

/// Requirement (issue 13: molecular observables "left uncorrected and said so"; the control
/// must not perturb the main fields): the homogeneous FENE run with the Hookean control has
/// molecular columns (stretch, orientation angle, thickness and their SEs) byte-identical to
/// the same scene without a control variate, while the stress SE column differs (the
/// correction is on) and is smaller at t ≥ 0.5 in at least 95 % of the rows (measured
/// 2026-12-15 in this setting: every row; the variance factor is ≥ 10 over t ≤ 20).
/// Against: the run with `variance_reduction = "none"`. Exact / counted.
#[test]
fn control_variate_leaves_the_main_fields_alone() {
    let r = reference("hom_hk", HOM_HK);
    let d = TempDir::new("none");
    let scene = write_scene(
        d.path(),
        "scene_in.toml",
        &HOM_HK.replace(
            "variance_reduction = \"hookean\"",
            "variance_reduction = \"none\"",
        ),
    );
    let out = d.path().join("out");
    let o = run_to_end(&scene, &out, 2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let none = outputs(&out);
    // the molecular columns (names as the library writes them)
    for c in chainsph::polymer::observables::MolecularEstimate::COLUMNS {
        assert_eq!(
            column(&r.history, c),
            column(&none.history, c),
            "column {c} differs with the control variate on"
        );
    }
    let t: Vec<f64> = column(&r.history, "t")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    let se_cv: Vec<f64> = column(&r.history, "tau_xy_se")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    let se_no: Vec<f64> = column(&none.history, "tau_xy_se")
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    let sel: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= 0.5).collect();
    let smaller = sel.iter().filter(|&&i| se_cv[i] < se_no[i]).count();
    assert!(
        smaller as f64 >= 0.95 * sel.len() as f64,
        "tau_xy_se smaller with the control in only {smaller} of {} rows",
        sel.len()
    );
}

/// Requirement: a checkpoint written with one control variate is refused (exit code 1, a
/// message naming checkpoint.bin and `polymer.variance_reduction`, output untouched) when the
/// scene in the run directory now asks for another one: FENE hookean → equilibrium (same
/// field-array lengths), Hookean equilibrium → hookean (same lengths, both with Rouse
/// moments), and none → hookean. (hookean → none is not detected: a run without a control
/// writes no control block, and the reader does not check for trailing data.) Against: the
/// directory of a run killed mid-run. Exact.
#[test]
fn checkpoint_of_another_control_variate_is_refused() {
    for (name, text, every, to) in [
        ("hom_hk", HOM_HK, "1.0", "equilibrium"),
        ("hom_eq", HOM_EQ, "1.0", "hookean"),
        ("c1d_hk", C1D_HK, "0.1", "equilibrium"),
    ] {
        let d = TempDir::new(&format!("refuse_{name}"));
        let (out, _) = run_and_kill(&d, text, every);
        let before = outputs(&out);
        let scene = std::fs::read_to_string(out.join("scene.toml")).expect("scene.toml");
        let from = text
            .lines()
            .find(|l| l.starts_with("variance_reduction"))
            .unwrap();
        let changed: Vec<(String, String)> = vec![(
            format!("{from} -> {to}"),
            scene.replace(from, &format!("variance_reduction = \"{to}\"")),
        )];
        for (what, new_scene) in changed {
            assert_ne!(new_scene, scene, "{name}: scene not changed");
            std::fs::write(out.join("scene.toml"), &new_scene).unwrap();
            let o = cmd(Some(2))
                .arg("run")
                .arg("--resume")
                .arg(&out)
                .output()
                .expect("spawn");
            let err = stderr(&o);
            assert_eq!(
                o.status.code(),
                Some(1),
                "{name} {what}: exit {:?}:\n{err}",
                o.status.code()
            );
            assert!(!err.contains("panicked"), "{name} {what}: panicked:\n{err}");
            assert!(err.contains("checkpoint.bin"), "{name} {what}:\n{err}");
            assert_eq!(outputs(&out), before, "{name} {what}: output modified");
            std::fs::write(out.join("scene.toml"), &scene).unwrap();
        }
    }
    // none -> hookean: the checkpoint has no control block
    let plain = HOM_HK.replace("variance_reduction = \"hookean\"\n", "");
    let d = TempDir::new("refuse_none");
    let (out, _) = run_and_kill(&d, &plain, "1.0");
    let before = outputs(&out);
    let scene = std::fs::read_to_string(out.join("scene.toml")).expect("scene.toml");
    std::fs::write(
        out.join("scene.toml"),
        scene.replace("seed = 7\n", "seed = 7\nvariance_reduction = \"hookean\"\n"),
    )
    .unwrap();
    let o = cmd(Some(2))
        .arg("run")
        .arg("--resume")
        .arg(&out)
        .output()
        .expect("spawn");
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(1),
        "none -> hookean: exit {:?}:\n{err}",
        o.status.code()
    );
    assert!(err.contains("checkpoint.bin"), "none -> hookean:\n{err}");
    assert_eq!(outputs(&out), before, "none -> hookean: output modified");
}
