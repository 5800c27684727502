//! Robustness: scene validation (`chainsph::scene::parse_scene`).
//!
//! Requirement (README "Command line"): a bad key or value gets one message naming the key,
//! the value and the allowed range; nothing is accepted that the drivers cannot run. These
//! tests exercise every error path of `parse_scene` a user can reach (unknown keys in each
//! table, wrong types, missing keys, every range check, every combination check), the one
//! check made when the run is built (an SPH `dt` above the stability limit), and a
//! fixed-seed fuzz over mutated scene text (never a panic; errors always have a message; every
//! accepted scene satisfies the invariants the drivers rely on).

use chainsph::run::channel::ChannelRun;
use chainsph::scene::{parse_scene, ChannelSolver, Scene, SceneError, StressScale};

/// A valid homogeneous scene that sets every key a homogeneous scene accepts.
const HOMOGENEOUS: &str = r#"[scene]
kind = "homogeneous"
flow = "shear"
rate = 1.0
t_end = 1.0
dt = 0.01
output_interval = 0.1
flow_stop = 0.5

[polymer]
spring = "fene"
b = 50.0
beads = 3
fields = 100
integrator = "semi_implicit"
seed = 1
tolerance = 1e-10
max_sweeps = 200

[observables]
molecular = true

[output]
significant_figures = 10
"#;

/// A valid channel (SPH Couette + polymer) scene that sets every key a channel scene accepts.
const CHANNEL: &str = r#"[scene]
kind = "couette"
solver = "sph"
t_end = 1.0
output_interval = 0.1

[flow]
re = 1.0
wi = 1.0
beta = 0.5

[sph]
particles_across = 10
kernel = "quintic"
columns = 8
dt = 0.001
allow_unstable_dt = false
density_error_limit = 0.05

[polymer]
spring = "hookean"
beads = 2
fields = 100
integrator = "semi_implicit"
seed = 1
tolerance = 1e-10
max_sweeps = 200
stress_scale = "dumbbell"
substeps = 1

[observables]
molecular = true

[output]
significant_figures = 10
bins = 5
probes = [0.25, 0.5]
vtk = true
"#;

// ---------------------------------------------------------------------------------------
// A tiny line editor for the templates above ("key = value" lines under "[table]" headers).
// ---------------------------------------------------------------------------------------

fn header_name(line: &str) -> Option<&str> {
    let t = line.trim();
    if t.starts_with('[') && t.ends_with(']') && !t.starts_with("[[") {
        Some(t[1..t.len() - 1].trim())
    } else {
        None
    }
}

fn key_of(line: &str) -> Option<&str> {
    let t = line.trim();
    if t.starts_with('[') || t.starts_with('#') {
        return None;
    }
    t.split_once('=').map(|(k, _)| k.trim())
}

/// `text` with `table.key = value` (replacing the key's line, or appending it to the table;
/// the table is created at the end if absent).
fn set(text: &str, table: &str, key: &str, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cur = String::new();
    let mut last_in_table: Option<usize> = None;
    for i in 0..lines.len() {
        if let Some(h) = header_name(&lines[i]) {
            cur = h.to_string();
            if cur == table {
                last_in_table = Some(i);
            }
            continue;
        }
        if cur == table {
            if key_of(&lines[i]) == Some(key) {
                lines[i] = format!("{key} = {value}");
                return lines.join("\n") + "\n";
            }
            if !lines[i].trim().is_empty() {
                last_in_table = Some(i);
            }
        }
    }
    match last_in_table {
        Some(i) => lines.insert(i + 1, format!("{key} = {value}")),
        None => {
            lines.push(String::new());
            lines.push(format!("[{table}]"));
            lines.push(format!("{key} = {value}"));
        }
    }
    lines.join("\n") + "\n"
}

/// `text` without `table.key`.
fn del(text: &str, table: &str, key: &str) -> String {
    let mut cur = String::new();
    let mut out = Vec::new();
    let mut found = false;
    for l in text.lines() {
        if let Some(h) = header_name(l) {
            cur = h.to_string();
        } else if cur == table && key_of(l) == Some(key) {
            found = true;
            continue;
        }
        out.push(l);
    }
    assert!(found, "test bug: {table}.{key} is not in the template");
    out.join("\n") + "\n"
}

/// `text` without the whole `[table]`.
fn del_table(text: &str, table: &str) -> String {
    let mut cur = String::new();
    let mut out = Vec::new();
    for l in text.lines() {
        if let Some(h) = header_name(l) {
            cur = h.to_string();
        }
        if cur != table {
            out.push(l);
        }
    }
    out.join("\n") + "\n"
}

/// Newtonian channel scene: no polymer, no wi/beta, no molecular observables.
fn newtonian() -> String {
    let t = del_table(CHANNEL, "polymer");
    let t = del(&t, "flow", "wi");
    let t = del(&t, "flow", "beta");
    del_table(&t, "observables")
}

/// 1-D channel scene (no VTK).
fn one_d() -> String {
    del(
        &set(CHANNEL, "scene", "solver", "\"channel_1d\""),
        "output",
        "vtk",
    )
}

fn hom(table: &str, key: &str, value: &str) -> String {
    set(HOMOGENEOUS, table, key, value)
}

fn chan(table: &str, key: &str, value: &str) -> String {
    set(CHANNEL, table, key, value)
}

/// One error case: scene text and substrings its message must contain.
struct Case {
    name: String,
    text: String,
    needles: Vec<String>,
}

fn case(name: &str, text: String, needles: &[&str]) -> Case {
    Case {
        name: name.to_string(),
        text,
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// Check one case; returns a description of what is wrong, if anything.
///
/// Beyond the case's own substrings (key, value, allowed range as each error prints them),
/// every validation message (not the TOML library's) must be free of Rust debug syntax
/// (`Some(`, `None`, `Raw…` type names): the user wrote TOML, not Rust.
fn check(c: &Case) -> Option<String> {
    let r = std::panic::catch_unwind(|| parse_scene(&c.text));
    let r = match r {
        Ok(r) => r,
        Err(_) => return Some(format!("{}: parse_scene panicked", c.name)),
    };
    let e = match r {
        Ok(_) => {
            return Some(format!(
                "{}: accepted, but must be rejected\n--- scene ---\n{}",
                c.name, c.text
            ))
        }
        Err(e) => e,
    };
    let msg = e.to_string();
    let mut bad = Vec::new();
    for n in &c.needles {
        if !msg.contains(n.as_str()) {
            bad.push(format!("does not contain {n:?}"));
        }
    }
    match &e {
        SceneError::Parse(_) | SceneError::Io { .. } => {}
        _ => {
            for leak in ["Some(", "None", "Raw"] {
                if msg.contains(leak) {
                    bad.push(format!("shows Rust debug syntax {leak:?}"));
                }
            }
        }
    }
    if let SceneError::OutOfRange {
        key,
        value,
        allowed,
    } = &e
    {
        if key.is_empty() || value.is_empty() || allowed.is_empty() {
            bad.push("OutOfRange with an empty key, value or allowed range".into());
        }
    }
    if bad.is_empty() {
        None
    } else {
        Some(format!(
            "{}: message {msg:?}\n    {}",
            c.name,
            bad.join("\n    ")
        ))
    }
}

fn run_cases(cases: &[Case]) {
    let failures: Vec<String> = cases.iter().filter_map(check).collect();
    assert!(
        failures.is_empty(),
        "{} of {} error cases fail:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Requirement: the two templates the error cases are derived from are valid (otherwise an
/// error case could be rejected for an unrelated reason), and so are the derived Newtonian and
/// 1-D variants. Against: `parse_scene` returning Ok with the values written. Exact.
#[test]
fn templates_are_valid() {
    match parse_scene(HOMOGENEOUS) {
        Ok(Scene::Homogeneous(h)) => {
            assert_eq!(
                (h.steps, h.output_every, h.polymer.beads, h.polymer.fields),
                (100, 10, 3, 100)
            );
            assert_eq!(h.flow_stop, Some(0.5));
        }
        other => panic!("homogeneous template: {other:?}"),
    }
    match parse_scene(CHANNEL) {
        Ok(Scene::Channel(c)) => {
            assert_eq!(
                (c.particles_across, c.bins, c.columns, c.dt),
                (10, 5, Some(8), Some(0.001))
            );
            assert_eq!(c.probes, vec![0.25, 0.5]);
            assert!(c.vtk && c.molecular && c.polymer.is_some());
            assert_eq!(
                c.polymer.as_ref().map(|p| p.stress_scale),
                Some(StressScale::Dumbbell)
            );
        }
        other => panic!("channel template: {other:?}"),
    }
    match parse_scene(&newtonian()) {
        Ok(Scene::Channel(c)) => assert!(c.polymer.is_none() && c.wi.is_none() && c.beta == 1.0),
        other => panic!("newtonian variant: {other:?}\n{}", newtonian()),
    }
    match parse_scene(&one_d()) {
        Ok(Scene::Channel(c)) => assert_eq!(c.solver, ChannelSolver::Channel1d),
        other => panic!("1-D variant: {other:?}"),
    }
}

/// Requirement: a misspelt or unknown key in every table (and at the top level) is rejected
/// with a message naming the key and listing the keys that are allowed there. Against: the
/// TOML library's `unknown field` message, which names the key and the expected keys.
/// Assertion: substring match of the bad key and of one allowed key of the same table.
#[test]
fn unknown_keys_in_every_table() {
    let cases = vec![
        case(
            "scene.t_ned",
            hom("scene", "t_ned", "1.0"),
            &["t_ned", "unknown field", "`t_end`"],
        ),
        case(
            "polymer.bead",
            hom("polymer", "bead", "3"),
            &["bead", "unknown field", "`beads`"],
        ),
        case(
            "observables.molecule",
            hom("observables", "molecule", "true"),
            &["molecule", "`molecular`"],
        ),
        case(
            "output.sig_figs",
            hom("output", "sig_figs", "5"),
            &["sig_figs", "`significant_figures`"],
        ),
        case(
            "flow.Re",
            chan("flow", "Re", "1.0"),
            &["Re", "unknown field", "`re`"],
        ),
        case(
            "sph.particles_accross",
            chan("sph", "particles_accross", "10"),
            &["particles_accross", "`particles_across`"],
        ),
        case(
            "output.prob",
            chan("output", "prob", "[0.5]"),
            &["prob", "`probes`"],
        ),
        case(
            "polymer.stress",
            chan("polymer", "stress", "\"dumbbell\""),
            &["stress", "`stress_scale`"],
        ),
        case(
            "[polymers]",
            format!("{HOMOGENEOUS}\n[polymers]\nbeads = 2\n"),
            &["polymers", "`polymer`"],
        ),
        case(
            "top-level key",
            format!("seed = 1\n{HOMOGENEOUS}"),
            &["seed", "unknown field", "`scene`"],
        ),
    ];
    run_cases(&cases);
}

/// Requirement: a value of the wrong TOML type, a syntax error, an integer too large for its
/// key and a duplicated key are rejected with the line, the key and what type is expected.
/// Against: the TOML library's positioned message (the source line with the key and value).
/// Assertion: substring match of `key = value` (the quoted source line) and of the expected
/// type; for a table written as a scalar, also that no Rust type name leaks into the message.
#[test]
fn wrong_types_and_syntax() {
    let cases = vec![
        case(
            "t_end string",
            hom("scene", "t_end", "\"abc\""),
            &["t_end = \"abc\"", "expected f64"],
        ),
        case(
            "beads float",
            hom("polymer", "beads", "2.5"),
            &["beads = 2.5", "expected i64"],
        ),
        case(
            "seed string",
            hom("polymer", "seed", "\"one\""),
            &["seed = \"one\"", "expected i64"],
        ),
        case(
            "molecular int",
            hom("observables", "molecular", "1"),
            &["molecular = 1", "expected a boolean"],
        ),
        case(
            "kind int",
            hom("scene", "kind", "1"),
            &["kind = 1", "expected a string"],
        ),
        case(
            "probes scalar",
            chan("output", "probes", "0.5"),
            &["probes = 0.5", "expected a sequence"],
        ),
        case(
            "probes strings",
            chan("output", "probes", "[\"a\"]"),
            &["probes = [\"a\"]", "expected f64"],
        ),
        case(
            "allow_unstable_dt string",
            chan("sph", "allow_unstable_dt", "\"yes\""),
            &["allow_unstable_dt = \"yes\"", "expected a boolean"],
        ),
        case(
            "fields overflow",
            hom("polymer", "fields", "99999999999999999999"),
            &["fields = 99999999999999999999", "i64"],
        ),
        case(
            "missing value",
            hom("scene", "t_end", ""),
            &["t_end = ", "line"],
        ),
        case(
            "unterminated string",
            hom("polymer", "spring", "\"fene"),
            &["spring = \"fene", "line"],
        ),
        case(
            "duplicate key",
            format!("{HOMOGENEOUS}\n[scene]\n"),
            &["duplicate", "scene"],
        ),
        case(
            "duplicate t_end",
            HOMOGENEOUS.replace("dt = 0.01\n", "dt = 0.01\nt_end = 2.0\n"),
            &["duplicate key", "t_end = 2.0"],
        ),
    ];
    run_cases(&cases);
    // a table written as a scalar: the message must say a table is expected, in TOML terms
    for (name, text, key) in [
        ("scene scalar", "scene = 1\n".to_string(), "scene = 1"),
        (
            "polymer scalar",
            format!("polymer = 2\n{}", del_table(HOMOGENEOUS, "polymer")),
            "polymer = 2",
        ),
    ] {
        let e = parse_scene(&text).expect_err(name).to_string();
        assert!(e.contains(key), "{name}: {e}");
        assert!(
            !e.contains("Raw"),
            "{name}: the message shows the Rust type name: {e}"
        );
        assert!(
            e.contains("table"),
            "{name}: the message does not say a table is expected: {e}"
        );
    }
}

/// Requirement: every required key, when absent, is reported by its full dotted name with
/// what it must be. Against: `SceneError::Missing` for each key `parse_scene` requires.
/// Assertion: substring match of "missing", the backquoted key and the allowed text.
#[test]
fn missing_required_keys() {
    let n = newtonian();
    let cases = vec![
        case(
            "no [scene]",
            del_table(HOMOGENEOUS, "scene"),
            &["missing", "`scene`", "kind"],
        ),
        case("empty file", String::new(), &["missing", "`scene`"]),
        case(
            "scene.kind",
            del(HOMOGENEOUS, "scene", "kind"),
            &["missing", "`scene.kind`", "\"homogeneous\""],
        ),
        case(
            "scene.flow",
            del(HOMOGENEOUS, "scene", "flow"),
            &["missing", "`scene.flow`", "\"shear\""],
        ),
        case(
            "scene.rate",
            del(HOMOGENEOUS, "scene", "rate"),
            &["missing", "`scene.rate`", "rate"],
        ),
        case(
            "scene.t_end (hom)",
            del(HOMOGENEOUS, "scene", "t_end"),
            &["missing", "`scene.t_end`", "t_end > 0"],
        ),
        case(
            "scene.dt",
            del(HOMOGENEOUS, "scene", "dt"),
            &["missing", "`scene.dt`", "0 < dt ≤ 1"],
        ),
        case(
            "scene.output_interval (hom)",
            del(HOMOGENEOUS, "scene", "output_interval"),
            &["missing", "`scene.output_interval`", "output_interval"],
        ),
        case(
            "[polymer] (hom)",
            del_table(HOMOGENEOUS, "polymer"),
            &["missing", "`polymer`", "[polymer]"],
        ),
        case(
            "polymer.spring",
            del(HOMOGENEOUS, "polymer", "spring"),
            &["missing", "`polymer.spring`", "\"hookean\" | \"fene\""],
        ),
        case(
            "polymer.b (fene)",
            del(HOMOGENEOUS, "polymer", "b"),
            &["missing", "`polymer.b`", "spring = \"fene\""],
        ),
        case(
            "polymer.beads",
            del(HOMOGENEOUS, "polymer", "beads"),
            &["missing", "`polymer.beads`", "M ≥ 2"],
        ),
        case(
            "polymer.fields",
            del(HOMOGENEOUS, "polymer", "fields"),
            &["missing", "`polymer.fields`", "N_f ≥ 2"],
        ),
        case(
            "scene.t_end (chan)",
            del(CHANNEL, "scene", "t_end"),
            &["missing", "`scene.t_end`", "t_end > 0"],
        ),
        case(
            "scene.output_interval (chan)",
            del(CHANNEL, "scene", "output_interval"),
            &["missing", "`scene.output_interval`"],
        ),
        case(
            "[flow]",
            del_table(CHANNEL, "flow"),
            &["missing", "`flow`", "re"],
        ),
        case(
            "flow.re",
            del(CHANNEL, "flow", "re"),
            &["missing", "`flow.re`", "Re"],
        ),
        case(
            "flow.re (newtonian)",
            del(&n, "flow", "re"),
            &["missing", "`flow.re`"],
        ),
        case(
            "flow.wi",
            del(CHANNEL, "flow", "wi"),
            &["missing", "`flow.wi`", "[polymer]"],
        ),
        case(
            "flow.beta",
            del(CHANNEL, "flow", "beta"),
            &["missing", "`flow.beta`", "[polymer]"],
        ),
        case(
            "sph.particles_across",
            del(CHANNEL, "sph", "particles_across"),
            &["missing", "`sph.particles_across`", "4 ≤ N ≤ 2000"],
        ),
        case(
            "[sph] (1-D)",
            del_table(&one_d(), "sph"),
            &["missing", "`sph.particles_across`"],
        ),
        case(
            "polymer.spring (chan)",
            del(CHANNEL, "polymer", "spring"),
            &["missing", "`polymer.spring`"],
        ),
    ];
    run_cases(&cases);
}

/// Requirement: every value outside its allowed set or range is rejected with the key, the
/// value as given and the allowed range — including NaN, ±inf, zero, negative and too-large
/// values and enumerations with a wrong name. Against: `SceneError::OutOfRange` for each check
/// in `validate.rs`. Assertion: substring match of the backquoted key, of `: <value> ` as the
/// message prints it, and of the allowed range.
#[test]
fn homogeneous_range_checks() {
    let h = HOMOGENEOUS;
    let mut cases = vec![
        case(
            "kind",
            hom("scene", "kind", "\"channel\""),
            &["`scene.kind`", "\"channel\"", "\"couette\""],
        ),
        case(
            "flow",
            hom("scene", "flow", "\"extension\""),
            &["`scene.flow`", "\"extension\"", "\"planar_extension\""],
        ),
        case(
            "rate 2e6",
            hom("scene", "rate", "2e6"),
            &["`scene.rate`", ": 2000000 ", "|rate| ≤ 1e6"],
        ),
        case(
            "rate -2e6",
            hom("scene", "rate", "-2e6"),
            &["`scene.rate`", ": -2000000 ", "|rate| ≤ 1e6"],
        ),
        case(
            "rate nan",
            hom("scene", "rate", "nan"),
            &["`scene.rate`", ": NaN ", "|rate| ≤ 1e6"],
        ),
        case(
            "rate inf",
            hom("scene", "rate", "inf"),
            &["`scene.rate`", ": inf ", "|rate| ≤ 1e6"],
        ),
        case(
            "t_end 0",
            hom("scene", "t_end", "0.0"),
            &["`scene.t_end`", ": 0 ", "t_end > 0"],
        ),
        case(
            "t_end -1",
            hom("scene", "t_end", "-1.0"),
            &["`scene.t_end`", ": -1 ", "t_end > 0"],
        ),
        case(
            "t_end nan",
            hom("scene", "t_end", "nan"),
            &["`scene.t_end`", ": NaN ", "t_end > 0"],
        ),
        case(
            "t_end < dt",
            hom("scene", "t_end", "0.005"),
            &["`scene.t_end`", ": 0.005 ", "t_end ≥ dt = 0.01"],
        ),
        case(
            "t_end not a multiple of dt",
            hom("scene", "t_end", "1.005"),
            &["`scene.t_end`", ": 1.005 ", "whole multiple of dt = 0.01"],
        ),
        case(
            "dt 0",
            hom("scene", "dt", "0.0"),
            &["`scene.dt`", ": 0 ", "0 < dt ≤ 1"],
        ),
        case(
            "dt -0",
            hom("scene", "dt", "-0.0"),
            &["`scene.dt`", ": -0 ", "0 < dt ≤ 1"],
        ),
        case(
            "dt -0.01",
            hom("scene", "dt", "-0.01"),
            &["`scene.dt`", ": -0.01 ", "0 < dt ≤ 1"],
        ),
        case(
            "dt 2",
            hom("scene", "dt", "2.0"),
            &["`scene.dt`", ": 2 ", "0 < dt ≤ 1"],
        ),
        case(
            "dt -inf",
            hom("scene", "dt", "-inf"),
            &["`scene.dt`", ": -inf ", "0 < dt ≤ 1"],
        ),
        case(
            "too many steps",
            set(
                &hom("scene", "t_end", "1e9"),
                "scene",
                "output_interval",
                "1e8",
            ),
            &["`scene.dt`", ": 0.01 ", "1e10 steps"],
        ),
        case(
            "output_interval < dt",
            hom("scene", "output_interval", "0.001"),
            &[
                "`scene.output_interval`",
                ": 0.001 ",
                "dt = 0.01 ≤ output_interval ≤ t_end = 1",
            ],
        ),
        case(
            "output_interval > t_end",
            hom("scene", "output_interval", "2.0"),
            &[
                "`scene.output_interval`",
                ": 2 ",
                "output_interval ≤ t_end = 1",
            ],
        ),
        case(
            "output_interval not a multiple",
            hom("scene", "output_interval", "0.015"),
            &[
                "`scene.output_interval`",
                ": 0.015 ",
                "whole multiple of dt = 0.01",
            ],
        ),
        case(
            "flow_stop 0",
            hom("scene", "flow_stop", "0.0"),
            &["`scene.flow_stop`", ": 0 ", "0 < flow_stop ≤ t_end = 1"],
        ),
        case(
            "flow_stop -1",
            hom("scene", "flow_stop", "-1.0"),
            &["`scene.flow_stop`", ": -1 ", "0 < flow_stop ≤ t_end = 1"],
        ),
        case(
            "flow_stop > t_end",
            hom("scene", "flow_stop", "2.0"),
            &["`scene.flow_stop`", ": 2 ", "0 < flow_stop ≤ t_end = 1"],
        ),
        case(
            "flow_stop nan",
            hom("scene", "flow_stop", "nan"),
            &["`scene.flow_stop`", ": NaN "],
        ),
        case(
            "flow_stop not a multiple",
            hom("scene", "flow_stop", "0.505"),
            &[
                "`scene.flow_stop`",
                ": 0.505 ",
                "whole multiple of dt = 0.01",
            ],
        ),
        case(
            "spring",
            hom("polymer", "spring", "\"rubber\""),
            &["`polymer.spring`", "\"rubber\"", "\"hookean\" | \"fene\""],
        ),
        case(
            "b 0",
            hom("polymer", "b", "0.0"),
            &["`polymer.b`", ": 0 ", "0 < b ≤ 1e8"],
        ),
        case(
            "b -5",
            hom("polymer", "b", "-5.0"),
            &["`polymer.b`", ": -5 ", "0 < b ≤ 1e8"],
        ),
        case(
            "b nan",
            hom("polymer", "b", "nan"),
            &["`polymer.b`", ": NaN ", "0 < b ≤ 1e8"],
        ),
        case(
            "b inf",
            hom("polymer", "b", "inf"),
            &["`polymer.b`", ": inf ", "0 < b ≤ 1e8"],
        ),
        case(
            "b 2e8",
            hom("polymer", "b", "2e8"),
            &["`polymer.b`", ": 200000000 ", "0 < b ≤ 1e8"],
        ),
        case(
            "beads 1",
            hom("polymer", "beads", "1"),
            &["`polymer.beads`", ": 1 ", "2 ≤ beads ≤ 1000"],
        ),
        case(
            "beads 0",
            hom("polymer", "beads", "0"),
            &["`polymer.beads`", ": 0 ", "2 ≤ beads ≤ 1000"],
        ),
        case(
            "beads -3",
            hom("polymer", "beads", "-3"),
            &["`polymer.beads`", ": -3 ", "2 ≤ beads ≤ 1000"],
        ),
        case(
            "beads 1001",
            hom("polymer", "beads", "1001"),
            &["`polymer.beads`", ": 1001 ", "2 ≤ beads ≤ 1000"],
        ),
        case(
            "fields 0",
            hom("polymer", "fields", "0"),
            &["`polymer.fields`", ": 0 ", "2 ≤ fields"],
        ),
        case(
            "fields 1",
            hom("polymer", "fields", "1"),
            &["`polymer.fields`", ": 1 ", "2 ≤ fields"],
        ),
        case(
            "fields 1e9",
            hom("polymer", "fields", "1000000000"),
            &["`polymer.fields`", ": 1000000000 ", "fields ≤ 100000000"],
        ),
        case(
            "fields x beads memory",
            set(
                &hom("polymer", "fields", "100000000"),
                "polymer",
                "beads",
                "10",
            ),
            &["`polymer.fields`", ": 100000000 ", "8 GB"],
        ),
        case(
            "integrator",
            hom("polymer", "integrator", "\"rk4\""),
            &["`polymer.integrator`", "\"rk4\"", "\"semi_implicit\""],
        ),
        case(
            "seed -1",
            hom("polymer", "seed", "-1"),
            &["`polymer.seed`", ": -1 ", "0 ≤ seed"],
        ),
        case(
            "tolerance 0",
            hom("polymer", "tolerance", "0.0"),
            &["`polymer.tolerance`", ": 0 ", "0 < tolerance ≤ 1e-2"],
        ),
        case(
            "tolerance -1e-12",
            hom("polymer", "tolerance", "-1e-12"),
            &[
                "`polymer.tolerance`",
                ": -0.000000000001 ",
                "0 < tolerance ≤ 1e-2",
            ],
        ),
        case(
            "tolerance 0.1",
            hom("polymer", "tolerance", "0.1"),
            &["`polymer.tolerance`", ": 0.1 ", "0 < tolerance ≤ 1e-2"],
        ),
        case(
            "tolerance nan",
            hom("polymer", "tolerance", "nan"),
            &["`polymer.tolerance`", ": NaN "],
        ),
        case(
            "max_sweeps 0",
            hom("polymer", "max_sweeps", "0"),
            &["`polymer.max_sweeps`", ": 0 ", "1 ≤ max_sweeps ≤ 100000"],
        ),
        case(
            "max_sweeps -1",
            hom("polymer", "max_sweeps", "-1"),
            &["`polymer.max_sweeps`", ": -1 ", "1 ≤ max_sweeps"],
        ),
        case(
            "max_sweeps 100001",
            hom("polymer", "max_sweeps", "100001"),
            &["`polymer.max_sweeps`", ": 100001 ", "max_sweeps ≤ 100000"],
        ),
        case(
            "significant_figures 2",
            hom("output", "significant_figures", "2"),
            &[
                "`output.significant_figures`",
                ": 2 ",
                "3 ≤ significant_figures ≤ 17",
            ],
        ),
        case(
            "significant_figures 18",
            hom("output", "significant_figures", "18"),
            &[
                "`output.significant_figures`",
                ": 18 ",
                "3 ≤ significant_figures ≤ 17",
            ],
        ),
    ];
    // rate is checked only for flows with a rate; `flow = "none"` with rate 0 is fine
    cases.push(case(
        "flow none + rate",
        hom("scene", "flow", "\"none\""),
        &["`scene.rate`", "= 1 ", "flow = \"none\""],
    ));
    run_cases(&cases);
    let ok = set(&set(h, "scene", "flow", "\"none\""), "scene", "rate", "0.0");
    assert!(
        parse_scene(&ok).is_ok(),
        "flow = none with rate = 0 must be accepted: {:?}",
        parse_scene(&ok)
    );
}

/// Requirement: as `homogeneous_range_checks`, for every check of a channel scene (including
/// substeps and stress_scale, which only channel scenes accept, and the SPH-table checks).
/// Against: `SceneError::OutOfRange` for each channel check. Assertion: substring match of
/// key, printed value and allowed range.
#[test]
fn channel_range_checks() {
    let cases = vec![
        case(
            "kind",
            chan("scene", "kind", "\"Couette\""),
            &["`scene.kind`", "\"Couette\"", "\"couette\""],
        ),
        case(
            "solver",
            chan("scene", "solver", "\"lbm\""),
            &["`scene.solver`", "\"lbm\"", "\"sph\" | \"channel_1d\""],
        ),
        case(
            "t_end 0",
            chan("scene", "t_end", "0.0"),
            &["`scene.t_end`", ": 0 ", "0 < t_end ≤ 1e6"],
        ),
        case(
            "t_end 2e6",
            chan("scene", "t_end", "2e6"),
            &["`scene.t_end`", ": 2000000 ", "0 < t_end ≤ 1e6"],
        ),
        case(
            "t_end nan",
            chan("scene", "t_end", "nan"),
            &["`scene.t_end`", ": NaN "],
        ),
        case(
            "output_interval 0",
            chan("scene", "output_interval", "0.0"),
            &[
                "`scene.output_interval`",
                ": 0 ",
                "0 < output_interval ≤ t_end = 1",
            ],
        ),
        case(
            "output_interval > t_end",
            chan("scene", "output_interval", "2.0"),
            &[
                "`scene.output_interval`",
                ": 2 ",
                "output_interval ≤ t_end = 1",
            ],
        ),
        case(
            "re 0",
            chan("flow", "re", "0.0"),
            &["`flow.re`", ": 0 ", "0 < re ≤ 1e4"],
        ),
        case(
            "re -1",
            chan("flow", "re", "-1.0"),
            &["`flow.re`", ": -1 ", "0 < re ≤ 1e4"],
        ),
        case(
            "re 2e4",
            chan("flow", "re", "2e4"),
            &["`flow.re`", ": 20000 ", "0 < re ≤ 1e4"],
        ),
        case(
            "re inf",
            chan("flow", "re", "inf"),
            &["`flow.re`", ": inf "],
        ),
        case(
            "wi 0",
            chan("flow", "wi", "0.0"),
            &["`flow.wi`", ": 0 ", "0 < wi ≤ 1e4"],
        ),
        case(
            "wi 2e4",
            chan("flow", "wi", "2e4"),
            &["`flow.wi`", ": 20000 ", "0 < wi ≤ 1e4"],
        ),
        case(
            "wi nan",
            chan("flow", "wi", "nan"),
            &["`flow.wi`", ": NaN "],
        ),
        case(
            "beta 0",
            chan("flow", "beta", "0.0"),
            &["`flow.beta`", ": 0 ", "0 < beta < 1"],
        ),
        case(
            "beta 1",
            chan("flow", "beta", "1.0"),
            &["`flow.beta`", ": 1 ", "0 < beta < 1"],
        ),
        case(
            "beta 1.5",
            chan("flow", "beta", "1.5"),
            &["`flow.beta`", ": 1.5 ", "0 < beta < 1"],
        ),
        case(
            "beta -0.1",
            chan("flow", "beta", "-0.1"),
            &["`flow.beta`", ": -0.1 ", "0 < beta < 1"],
        ),
        case(
            "particles_across 3",
            chan("sph", "particles_across", "3"),
            &[
                "`sph.particles_across`",
                ": 3 ",
                "4 ≤ particles_across ≤ 2000",
            ],
        ),
        case(
            "particles_across 2001",
            chan("sph", "particles_across", "2001"),
            &[
                "`sph.particles_across`",
                ": 2001 ",
                "particles_across ≤ 2000",
            ],
        ),
        case(
            "kernel",
            chan("sph", "kernel", "\"gaussian\""),
            &[
                "`sph.kernel`",
                "\"gaussian\"",
                "\"quintic\" | \"wendland_c2\"",
            ],
        ),
        case(
            "columns 0",
            chan("sph", "columns", "0"),
            &["`sph.columns`", ": 0 ", "1 ≤ columns"],
        ),
        case(
            "sph.dt 0",
            chan("sph", "dt", "0.0"),
            &["`sph.dt`", ": 0 ", "0 < dt ≤ t_end = 1"],
        ),
        case(
            "sph.dt -1",
            chan("sph", "dt", "-1.0"),
            &["`sph.dt`", ": -1 ", "0 < dt ≤ t_end = 1"],
        ),
        case(
            "sph.dt > t_end",
            chan("sph", "dt", "2.0"),
            &["`sph.dt`", ": 2 ", "0 < dt ≤ t_end = 1"],
        ),
        case(
            "sph.dt nan",
            chan("sph", "dt", "nan"),
            &["`sph.dt`", ": NaN "],
        ),
        case(
            "viscous_limit word",
            chan("sph", "viscous_limit", "\"polymer\""),
            &[
                "`sph.viscous_limit`",
                "\"polymer\"",
                "\"total\"",
                "\"solvent\"",
            ],
        ),
        case(
            "viscosity word",
            chan("sph", "viscosity", "\"semi\""),
            &[
                "`sph.viscosity`",
                "\"semi\"",
                "\"explicit\"",
                "\"implicit\"",
            ],
        ),
        case(
            "viscous_tolerance 0.5",
            set(
                &chan("sph", "viscosity", "\"implicit\""),
                "sph",
                "viscous_tolerance",
                "0.5",
            ),
            &[
                "`sph.viscous_tolerance`",
                ": 0.5 ",
                "1e-12 ≤ viscous_tolerance ≤ 1e-3",
            ],
        ),
        case(
            "viscous_tolerance 0",
            set(
                &chan("sph", "viscosity", "\"implicit\""),
                "sph",
                "viscous_tolerance",
                "0.0",
            ),
            &[
                "`sph.viscous_tolerance`",
                ": 0 ",
                "1e-12 ≤ viscous_tolerance",
            ],
        ),
        case(
            "density_error_limit 0",
            chan("sph", "density_error_limit", "0.0"),
            &[
                "`sph.density_error_limit`",
                ": 0 ",
                "0 < density_error_limit < 1",
            ],
        ),
        case(
            "density_error_limit 1",
            chan("sph", "density_error_limit", "1.0"),
            &[
                "`sph.density_error_limit`",
                ": 1 ",
                "0 < density_error_limit < 1",
            ],
        ),
        case(
            "bins 0",
            chan("output", "bins", "0"),
            &["`output.bins`", ": 0 ", "1 ≤ bins"],
        ),
        case(
            "bins > particles_across",
            chan("output", "bins", "11"),
            &["`output.bins`", ": 11 ", "bins ≤ particles_across = 10"],
        ),
        case(
            "probe 0",
            chan("output", "probes", "[0.0]"),
            &["`output.probes[0]`", ": 0 ", "0 < y < 1"],
        ),
        case(
            "probe 1",
            chan("output", "probes", "[1.0]"),
            &["`output.probes[0]`", ": 1 ", "0 < y < 1"],
        ),
        case(
            "probe -0.1",
            chan("output", "probes", "[-0.1]"),
            &["`output.probes[0]`", ": -0.1 ", "0 < y < 1"],
        ),
        case(
            "second probe 1.5",
            chan("output", "probes", "[0.5, 1.5]"),
            &["`output.probes[1]`", ": 1.5 ", "0 < y < 1"],
        ),
        case(
            "probe nan",
            chan("output", "probes", "[0.5, 0.6, nan]"),
            &["`output.probes[2]`", ": NaN ", "0 < y < 1"],
        ),
        case(
            "stress_scale",
            chan("polymer", "stress_scale", "\"kramers\""),
            &[
                "`polymer.stress_scale`",
                "\"kramers\"",
                "\"dumbbell\" | \"zero_shear\"",
            ],
        ),
        case(
            "variance_reduction",
            chan("polymer", "variance_reduction", "\"rouse\""),
            &[
                "`polymer.variance_reduction`",
                "\"rouse\"",
                "\"none\" | \"equilibrium\" | \"hookean\"",
            ],
        ),
        case(
            "substeps 0",
            chan("polymer", "substeps", "0"),
            &["`polymer.substeps`", ": 0 ", "1 ≤ substeps ≤ 10000"],
        ),
        case(
            "substeps 10001",
            chan("polymer", "substeps", "10001"),
            &["`polymer.substeps`", ": 10001 ", "substeps ≤ 10000"],
        ),
        case(
            "fields 1 (chan)",
            chan("polymer", "fields", "1"),
            &["`polymer.fields`", ": 1 ", "2 ≤ fields"],
        ),
        case(
            "beads 1 (chan)",
            chan("polymer", "beads", "1"),
            &["`polymer.beads`", ": 1 ", "2 ≤ beads"],
        ),
        case(
            "significant_figures 0 (chan)",
            chan("output", "significant_figures", "0"),
            &[
                "`output.significant_figures`",
                ": 0 ",
                "3 ≤ significant_figures",
            ],
        ),
    ];
    run_cases(&cases);
}

/// Requirement: keys that do not apply to the scene (or to each other) are rejected naming
/// the key, its value as written and why: `b` for a Hookean spring; `stress_scale`,
/// `substeps`, `[sph]`, `[flow]`, `solver`, `bins`/`probes`/`vtk` in a homogeneous scene;
/// `scene.flow`/`rate`/`dt`/`flow_stop` in a channel scene; `wi` or β ≠ 1 without a
/// polymer; `allow_unstable_dt` without `sph.dt`; molecular observables without a polymer;
/// VTK output from the 1-D solver. Against: `SceneError::Conflict`. Assertion: substring
/// match of the key, the value and the reason; no Rust debug syntax (checked in `check`).
#[test]
fn combination_checks() {
    let n = newtonian();
    let one = one_d();
    let hookean_b = set(
        &hom("polymer", "spring", "\"hookean\""),
        "polymer",
        "b",
        "50.0",
    );
    let cases = vec![
        case(
            "b with hookean (hom)",
            hookean_b,
            &["`polymer.b`", "50", "spring = \"fene\""],
        ),
        case(
            "b with hookean (chan)",
            chan("polymer", "b", "10.0"),
            &["`polymer.b`", "10", "spring = \"fene\""],
        ),
        case(
            "viscous_tolerance without implicit",
            chan("sph", "viscous_tolerance", "1e-6"),
            &[
                "`sph.viscous_tolerance`",
                "0.000001",
                "sph.viscosity = \"implicit\"",
            ],
        ),
        case(
            "stress_scale in homogeneous",
            hom("polymer", "stress_scale", "\"zero_shear\""),
            &["`polymer.stress_scale`", "\"zero_shear\"", "channel scenes"],
        ),
        case(
            "substeps in homogeneous",
            hom("polymer", "substeps", "2"),
            &["`polymer.substeps`", "2", "channel scenes"],
        ),
        case(
            "[sph] in homogeneous",
            hom("sph", "particles_across", "10"),
            &["`sph`", "[sph]", "no SPH"],
        ),
        case(
            "[flow] in homogeneous",
            hom("flow", "re", "1.0"),
            &["`flow`", "[flow]", "channel scenes"],
        ),
        case(
            "solver in homogeneous",
            hom("scene", "solver", "\"sph\""),
            &["`scene.solver`", "\"sph\"", "channel scenes"],
        ),
        case(
            "bins in homogeneous",
            hom("output", "bins", "5"),
            &["`output.bins`", "5", "channel scenes"],
        ),
        case(
            "probes in homogeneous",
            hom("output", "probes", "[0.5]"),
            &["`output.probes`", "[0.5]", "channel scenes"],
        ),
        case(
            "vtk in homogeneous",
            hom("output", "vtk", "true"),
            &["`output.vtk`", "true", "channel SPH scenes"],
        ),
        case(
            "scene.flow in channel",
            chan("scene", "flow", "\"shear\""),
            &["`scene.flow`", "\"shear\"", "kind = \"homogeneous\""],
        ),
        case(
            "scene.rate in channel",
            chan("scene", "rate", "1.0"),
            &["`scene.rate`", "1", "[flow] wi"],
        ),
        case(
            "scene.dt in channel",
            chan("scene", "dt", "0.001"),
            &["`scene.dt`", "0.001", "[sph] dt"],
        ),
        case(
            "scene.flow_stop in channel",
            chan("scene", "flow_stop", "0.5"),
            &["`scene.flow_stop`", "0.5", "kind = \"homogeneous\""],
        ),
        case(
            "wi without [polymer]",
            set(&n, "flow", "wi", "1.0"),
            &["`flow.wi`", "1", "no [polymer]"],
        ),
        case(
            "beta without [polymer]",
            set(&n, "flow", "beta", "0.5"),
            &["`flow.beta`", "0.5", "beta = 1"],
        ),
        case(
            "allow_unstable_dt without dt",
            set(
                &del(CHANNEL, "sph", "dt"),
                "sph",
                "allow_unstable_dt",
                "true",
            ),
            &["`sph.allow_unstable_dt`", "true", "sph.dt"],
        ),
        case(
            "molecular without polymer",
            set(&n, "observables", "molecular", "true"),
            &["`observables.molecular`", "true", "Newtonian"],
        ),
        case(
            "vtk with channel_1d",
            set(&one, "output", "vtk", "true"),
            &["`output.vtk`", "true", "1-D channel solver"],
        ),
    ];
    run_cases(&cases);
    // the accepted neighbours of those combinations
    for (name, text) in [
        ("beta = 1 without polymer", set(&n, "flow", "beta", "1.0")),
        (
            "molecular = false without polymer",
            set(&n, "observables", "molecular", "false"),
        ),
        (
            "vtk = false with channel_1d",
            set(&one, "output", "vtk", "false"),
        ),
        (
            "allow_unstable_dt = false without dt",
            del(CHANNEL, "sph", "dt"),
        ),
    ] {
        assert!(
            parse_scene(&text).is_ok(),
            "{name} must be accepted: {:?}",
            parse_scene(&text)
        );
    }
}

/// Requirement: an SPH `dt` above the stability limit is refused unless
/// `allow_unstable_dt = true`, with a message naming `sph.dt`, its value, the limit and the
/// override; too few `columns` for the kernel support are refused naming `sph.columns`. These
/// checks need the SPH set-up (sound speed, h), so they are made when the run is built
/// (`ChannelRun::new`, and `channel::preflight`, which the CLI calls before writing anything;
/// the CLI side is in `robustness_cli`). Against: the stable limit printed by the set-up
/// (viscous limit 0.125 h² Re/η₀ ≈ 1.25e-3 for Re = 1, 10 particles across). Assertion:
/// substring match; the same scene with `allow_unstable_dt = true` (or a dt below the limit)
/// builds.
#[test]
fn sph_dt_above_stability_limit() {
    let text = chan("sph", "dt", "0.1");
    let Ok(Scene::Channel(sc)) = parse_scene(&text) else {
        panic!("scene must parse: {:?}", parse_scene(&text))
    };
    let e = match ChannelRun::new(&sc) {
        Ok(_) => panic!("dt = 0.1 is far above the SPH stability limit and must be refused"),
        Err(e) => e.to_string(),
    };
    for n in [
        "`sph.dt`",
        ": 0.1 ",
        "stability limit",
        "allow_unstable_dt = true",
    ] {
        assert!(e.contains(n), "message does not contain {n:?}: {e}");
    }
    let pre = chainsph::run::channel::preflight(&sc)
        .expect_err("preflight must refuse the same dt")
        .to_string();
    assert_eq!(
        pre, e,
        "preflight and the run build must give the same message"
    );
    for kernel in ["\"quintic\"", "\"wendland_c2\""] {
        let t = set(&chan("sph", "columns", "2"), "sph", "kernel", kernel);
        let Ok(Scene::Channel(sc)) = parse_scene(&t) else {
            panic!("columns = 2 parses (checked at build)")
        };
        let e = ChannelRun::new(&sc)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        for n in ["`sph.columns`", ": 2 ", "at least"] {
            assert!(
                e.contains(n),
                "kernel {kernel}, columns = 2: message does not contain {n:?}: {e:?}"
            );
        }
    }
    let Ok(Scene::Channel(sc)) = parse_scene(&set(&text, "sph", "allow_unstable_dt", "true"))
    else {
        panic!()
    };
    assert!(
        ChannelRun::new(&sc).is_ok(),
        "allow_unstable_dt = true must let the run be built"
    );
    // a dt below the limit builds without the override
    let Ok(Scene::Channel(sc)) = parse_scene(&chan("sph", "dt", "0.0005")) else {
        panic!()
    };
    assert!(
        ChannelRun::new(&sc).is_ok(),
        "dt below the limit must be accepted"
    );
}

// ---------------------------------------------------------------------------------------
// Fuzz
// ---------------------------------------------------------------------------------------

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const TOKENS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "+0.0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "10",
    "11",
    "50",
    "100",
    "1000",
    "1001",
    "2000",
    "2001",
    "100000000",
    "1.0",
    "0.5",
    "0.25",
    "0.1",
    "0.01",
    "0.015",
    "0.001",
    "1e-10",
    "1e-2",
    "2.0",
    "1.5",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e10",
    "1e9",
    "9223372036854775807",
    "-9223372036854775808",
    "99999999999999999999",
    "nan",
    "+nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "0x10",
    "0o7",
    "0b1",
    "1_000",
    "1e",
    "\"hookean\"",
    "\"fene\"",
    "\"\"",
    "\"shear\"",
    "\"none\"",
    "\"planar_extension\"",
    "\"uniaxial_extension\"",
    "\"homogeneous\"",
    "\"couette\"",
    "\"poiseuille\"",
    "\"channel_1d\"",
    "\"sph\"",
    "\"euler\"",
    "\"trapezoidal\"",
    "\"zero_shear\"",
    "\"wendland_c2\"",
    "\"λ\u{1F600}\"",
    "'literal'",
    "\"\\u0000\"",
    "\"a\nb\"",
    "true",
    "false",
    "[]",
    "[0.5]",
    "[0, 1]",
    "[nan]",
    "[0.1, 0.2, 0.3, 0.4, 0.9]",
    "[\"a\"]",
    "[[1]]",
    "{ a = 1 }",
    "{}",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "\"\"\"multi\"\"\"",
];

const KEYS: &[&str] = &[
    "kind",
    "flow",
    "rate",
    "t_end",
    "dt",
    "output_interval",
    "flow_stop",
    "solver",
    "spring",
    "b",
    "beads",
    "fields",
    "integrator",
    "seed",
    "tolerance",
    "max_sweeps",
    "stress_scale",
    "substeps",
    "molecular",
    "re",
    "wi",
    "beta",
    "particles_across",
    "kernel",
    "columns",
    "allow_unstable_dt",
    "density_error_limit",
    "significant_figures",
    "bins",
    "probes",
    "vtk",
    "scene",
    "polymer",
    "sph",
    "output",
    "observables",
    "t-end",
    "Beads",
    "fieldz",
    "",
    "\"quoted key\"",
    "a.b",
    "λ",
];

const GARBAGE: &[&str] = &[
    "\0",
    "\u{7f}",
    "\u{feff}",
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "=",
    "#",
    "\n",
    "\r",
    "\r\n",
    "\t",
    "\\",
    "λ",
    "η₀",
    "\u{1F600}",
    "\u{202e}",
    "{",
    "}",
    ",",
    ".",
    "-",
    "+",
    "e",
    " ",
    "[scene]",
    "[polymer]",
    "[[scene]]",
    "\u{10FFFF}",
    "\u{0301}",
];

fn pick<'a, R: rand::Rng>(rng: &mut R, v: &[&'a str]) -> &'a str {
    v[rng.random_range(0..v.len())]
}

fn random_token<R: rand::Rng>(rng: &mut R) -> String {
    match rng.random_range(0..10) {
        0 => format!("{}", rng.random_range(-1_000_000i64..1_000_000)),
        1 => format!(
            "{:e}",
            rng.random::<f64>() * 10f64.powi(rng.random_range(-320..310))
        ),
        2 => format!("{}", rng.random::<f64>() * 2.0 - 0.5),
        _ => pick(rng, TOKENS).to_string(),
    }
}

/// A random value of the same TOML type as `old` (integer, float, string, boolean, array).
fn same_type_token<R: rand::Rng>(rng: &mut R, old: &str) -> String {
    const FLOATS: &[&str] = &[
        "0.0",
        "-0.0",
        "1.0",
        "-1.0",
        "0.5",
        "2.0",
        "1e308",
        "-1e308",
        "1e-308",
        "5e-324",
        "nan",
        "-nan",
        "inf",
        "-inf",
        "0.001",
        "0.01",
        "0.015",
        "0.1",
        "0.25",
        "1e-10",
        "1e-2",
        "1e-300",
        "1e6",
        "2e6",
        "1e4",
        "2e4",
        "1e8",
        "2e8",
        "1e9",
        "0.005",
        "0.9999999999",
        "1.0000000001",
    ];
    const INTS: &[&str] = &[
        "0",
        "-0",
        "1",
        "2",
        "3",
        "4",
        "5",
        "6",
        "10",
        "11",
        "17",
        "18",
        "200",
        "1000",
        "1001",
        "2000",
        "2001",
        "10000",
        "10001",
        "100000",
        "100001",
        "100000000",
        "100000001",
        "-1",
        "9223372036854775807",
        "-9223372036854775808",
    ];
    const STRINGS: &[&str] = &[
        "\"hookean\"",
        "\"fene\"",
        "\"shear\"",
        "\"none\"",
        "\"planar_extension\"",
        "\"uniaxial_extension\"",
        "\"homogeneous\"",
        "\"couette\"",
        "\"poiseuille\"",
        "\"channel_1d\"",
        "\"sph\"",
        "\"euler\"",
        "\"trapezoidal\"",
        "\"semi_implicit\"",
        "\"dumbbell\"",
        "\"zero_shear\"",
        "\"quintic\"",
        "\"wendland_c2\"",
        "\"\"",
        "\"FENE\"",
        "\"λ\"",
    ];
    const ARRAYS: &[&str] = &[
        "[]",
        "[0.5]",
        "[0.0]",
        "[1.0]",
        "[0.1, 0.9]",
        "[0.5, nan]",
        "[-0.0]",
        "[0.25, 0.5, 0.75, 0.99]",
    ];
    if old.starts_with('"') {
        pick(rng, STRINGS).to_string()
    } else if old == "true" || old == "false" {
        if rng.random_bool(0.5) {
            "true"
        } else {
            "false"
        }
        .to_string()
    } else if old.starts_with('[') {
        pick(rng, ARRAYS).to_string()
    } else if old.contains('.') || old.contains('e') || old.contains("nan") || old.contains("inf") {
        match rng.random_range(0..3) {
            0 => format!(
                "{:e}",
                rng.random::<f64>() * 10f64.powi(rng.random_range(-12..8))
            ),
            _ => pick(rng, FLOATS).to_string(),
        }
    } else {
        match rng.random_range(0..3) {
            0 => format!("{}", rng.random_range(-10i64..3000)),
            _ => pick(rng, INTS).to_string(),
        }
    }
}

/// One random mutation of `text`.
fn mutate<R: rand::Rng>(rng: &mut R, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let i = rng.random_range(0..lines.len());
    match rng.random_range(0..15) {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            let j = rng.random_range(0..=lines.len());
            lines.insert(j, l);
        }
        2 => {
            // change a value to any token (mostly type errors)
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&k| key_of(&lines[k]).is_some())
                .collect();
            if !keyed.is_empty() {
                let k = keyed[rng.random_range(0..keyed.len())];
                let key = key_of(&lines[k]).unwrap_or("").to_string();
                lines[k] = format!("{key} = {}", random_token(rng));
            }
        }
        9..=14 => {
            // change a value to one of the same TOML type (reaches the range checks)
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&k| key_of(&lines[k]).is_some())
                .collect();
            if !keyed.is_empty() {
                let k = keyed[rng.random_range(0..keyed.len())];
                let (key, old) = lines[k]
                    .split_once('=')
                    .map(|(a, b)| (a.trim().to_string(), b.trim().to_string()))
                    .unwrap_or_default();
                lines[k] = format!("{key} = {}", same_type_token(rng, &old));
            }
        }
        4 => {
            // rename a key (to another valid key, a misspelling, or garbage)
            if let Some(key) = key_of(&lines[i]).map(String::from) {
                let new = pick(rng, KEYS);
                lines[i] = lines[i].replacen(&key, new, 1);
            } else if header_name(&lines[i]).is_some() {
                lines[i] = format!("[{}]", pick(rng, KEYS));
            }
        }
        5 => {
            // insert a new key = value line somewhere
            let j = rng.random_range(0..=lines.len());
            let l = format!("{} = {}", pick(rng, KEYS), random_token(rng));
            lines.insert(j, l);
        }
        6 => {
            // insert garbage at a random char position
            let l = &lines[i];
            let pos: Vec<usize> = l
                .char_indices()
                .map(|(p, _)| p)
                .chain(std::iter::once(l.len()))
                .collect();
            let p = pos[rng.random_range(0..pos.len())];
            let g = if rng.random_bool(0.3) {
                char::from_u32(rng.random_range(0..0x11_0000u32))
                    .unwrap_or('\u{fffd}')
                    .to_string()
            } else {
                pick(rng, GARBAGE).to_string()
            };
            lines[i].insert_str(p, &g);
        }
        7 => {
            // truncate the whole text at a random char boundary
            let t = lines.join("\n");
            let pos: Vec<usize> = t.char_indices().map(|(p, _)| p).collect();
            if pos.is_empty() {
                return String::new();
            }
            let p = pos[rng.random_range(0..pos.len())];
            return t[..p].to_string();
        }
        3 | 8 => {
            // move a line to another position (keys into other tables)
            let l = lines.remove(i);
            let j = rng.random_range(0..=lines.len());
            lines.insert(j, l);
        }
        _ => unreachable!(),
    }
    let mut t = lines.join("\n");
    if rng.random_bool(0.9) {
        t.push('\n');
    }
    t
}

/// The invariants the drivers rely on for an accepted scene (returns what is violated).
fn invariants(s: &Scene) -> Vec<String> {
    let mut bad = Vec::new();
    let mut ck = |ok: bool, what: &str| {
        if !ok {
            bad.push(what.to_string());
        }
    };
    let poly = |p: &chainsph::scene::PolymerParams, ck: &mut dyn FnMut(bool, &str)| {
        ck(p.beads >= 2 && p.beads <= 1000, "2 ≤ beads ≤ 1000");
        ck(p.fields >= 2, "fields ≥ 2");
        ck(
            p.tolerance > 0.0 && p.tolerance <= 1e-2,
            "0 < tolerance ≤ 1e-2",
        );
        ck(p.max_sweeps >= 1, "max_sweeps ≥ 1");
        ck(p.substeps >= 1, "substeps ≥ 1");
        if let chainsph::polymer::Spring::Fene { b } = p.spring {
            ck(b.is_finite() && b > 0.0, "finite b > 0");
        }
    };
    match s {
        Scene::Homogeneous(h) => {
            ck(h.dt.is_finite() && h.dt > 0.0 && h.dt <= 1.0, "0 < dt ≤ 1");
            ck(h.t_end.is_finite() && h.t_end >= h.dt, "finite t_end ≥ dt");
            ck(h.rate.is_finite(), "finite rate");
            ck(
                h.steps >= 1 && h.steps <= 10_000_000_000,
                "1 ≤ steps ≤ 1e10",
            );
            ck(
                ((h.steps as f64) * h.dt - h.t_end).abs() <= 1e-6 * h.t_end,
                "steps·dt = t_end",
            );
            ck(
                h.output_every >= 1 && h.output_every <= h.steps,
                "1 ≤ output_every ≤ steps",
            );
            ck(
                h.output_interval.is_finite() && h.output_interval > 0.0,
                "output_interval > 0",
            );
            if let Some(fs) = h.flow_stop {
                ck(
                    fs.is_finite() && fs > 0.0 && fs <= h.t_end,
                    "0 < flow_stop ≤ t_end",
                );
            }
            ck(h.polymer.substeps == 1, "homogeneous substeps = 1");
            ck(
                h.polymer.stress_scale == StressScale::Dumbbell,
                "homogeneous stress_scale default",
            );
            ck(
                (3..=17).contains(&h.significant_figures),
                "3 ≤ significant_figures ≤ 17",
            );
            poly(&h.polymer, &mut ck);
        }
        Scene::Channel(c) => {
            ck(c.t_end.is_finite() && c.t_end > 0.0, "finite t_end > 0");
            ck(
                c.output_interval.is_finite() && c.output_interval > 0.0,
                "output_interval > 0",
            );
            ck(
                c.output_interval <= c.t_end * (1.0 + 1e-9),
                "output_interval ≤ t_end",
            );
            ck(c.re.is_finite() && c.re > 0.0, "re > 0");
            ck(c.polymer.is_some() == c.wi.is_some(), "wi iff polymer");
            match (&c.polymer, c.wi) {
                (Some(p), Some(wi)) => {
                    ck(wi.is_finite() && wi > 0.0, "wi > 0");
                    ck(c.beta > 0.0 && c.beta < 1.0, "0 < beta < 1");
                    poly(p, &mut ck);
                }
                _ => ck(
                    c.beta == 1.0 && !c.molecular,
                    "Newtonian: beta = 1, no molecular",
                ),
            }
            ck(c.particles_across >= 4, "particles_across ≥ 4");
            ck(
                c.bins >= 1 && c.bins <= c.particles_across,
                "1 ≤ bins ≤ particles_across",
            );
            ck(
                c.probes.iter().all(|y| *y > 0.0 && *y < 1.0),
                "probes in (0, 1)",
            );
            if let Some(dt) = c.dt {
                ck(
                    dt.is_finite() && dt > 0.0 && dt <= c.t_end,
                    "0 < sph.dt ≤ t_end",
                );
            }
            ck(
                !c.allow_unstable_dt || c.dt.is_some(),
                "allow_unstable_dt ⇒ sph.dt",
            );
            ck(!c.vtk || c.solver == ChannelSolver::Sph, "vtk ⇒ SPH");
            ck(c.columns.is_none_or(|n| n >= 1), "columns ≥ 1");
            ck(
                c.density_error_limit > 0.0 && c.density_error_limit < 1.0,
                "0 < density_error_limit < 1",
            );
            ck(
                (3..=17).contains(&c.significant_figures),
                "3 ≤ significant_figures ≤ 17",
            );
        }
        Scene::Cylinder(c) => {
            ck(c.t_end.is_finite() && c.t_end > 0.0, "finite t_end > 0");
            ck(c.re.is_finite() && c.re > 0.0, "finite re > 0");
            ck(c.blockage > 0.0 && c.blockage < 0.9, "0 < blockage < 0.9");
            ck(c.particles_per_radius >= 4, "particles_per_radius ≥ 4");
            if let Some(p) = &c.polymer {
                poly(p, &mut ck);
            }
        }
    }
    bad
}

/// Requirement: `parse_scene` never panics on any text, returns a non-empty message for every
/// rejected text, is deterministic, and every accepted scene satisfies the invariants the
/// drivers rely on (dt > 0, fields ≥ 2, beads ≥ 2, bins ≤ particles_across, probes inside the
/// channel, …). Against: 20000 mutated scenes (1–3 random mutations each of the two full
/// templates and of their Newtonian/1-D/minimal variants; fixed seed, so reproducible).
/// Assertion: exact (no panic, no violated invariant). The fuzz must also be meaningful: at
/// least 5 % of cases accepted and at least 20 % of rejections from validation (not TOML syntax),
/// otherwise it would only be testing the TOML parser.
#[test]
fn fuzz_mutated_scenes() {
    let minimal_h = "[scene]\nkind = \"homogeneous\"\nflow = \"shear\"\nrate = 1.0\nt_end = 1.0\ndt = 0.01\noutput_interval = 0.1\n[polymer]\nspring = \"hookean\"\nbeads = 2\nfields = 10\n";
    let minimal_c = "[scene]\nkind = \"poiseuille\"\nt_end = 1.0\noutput_interval = 0.1\n[flow]\nre = 1.0\n[sph]\nparticles_across = 10\n";
    let bases = [
        HOMOGENEOUS.to_string(),
        CHANNEL.to_string(),
        newtonian(),
        one_d(),
        minimal_h.to_string(),
        minimal_c.to_string(),
    ];
    for b in &bases {
        assert!(parse_scene(b).is_ok(), "fuzz base must be valid:\n{b}");
    }
    // a caught panic still prints through the default hook: useful when the test fails
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x0005_CE4E_F022);
    let cases = 20000;
    let (mut ok, mut parse_err, mut valid_err) = (0usize, 0usize, 0usize);
    let mut failures = Vec::new();
    let start = std::time::Instant::now();
    for n in 0..cases {
        let mut text = bases[rng.random_range(0..bases.len())].clone();
        for _ in 0..rng.random_range(1..=3) {
            text = mutate(&mut rng, &text);
        }
        let r = std::panic::catch_unwind(|| parse_scene(&text));
        match r {
            Err(_) => failures.push(format!("case {n}: parse_scene panicked on\n{text}")),
            Ok(r) => {
                if parse_scene(&text) != r {
                    failures.push(format!("case {n}: not deterministic on\n{text}"));
                }
                match &r {
                    Ok(s) => {
                        ok += 1;
                        let bad = invariants(s);
                        if !bad.is_empty() {
                            failures.push(format!(
                                "case {n}: accepted scene violates {bad:?}:\n{text}\n{s:#?}"
                            ));
                        }
                    }
                    Err(e) => {
                        if matches!(e, SceneError::Parse(_)) {
                            parse_err += 1;
                        } else {
                            valid_err += 1;
                        }
                        if e.to_string().trim().is_empty() {
                            failures.push(format!("case {n}: empty error message for\n{text}"));
                        }
                    }
                }
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    eprintln!("fuzz: {cases} cases in {secs:.2} s: {ok} accepted, {parse_err} TOML errors, {valid_err} validation errors");
    assert!(
        failures.is_empty(),
        "{} failures, first ones:\n{}",
        failures.len(),
        failures
            .iter()
            .take(5)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n\n")
    );
    assert!(
        ok * 20 >= cases,
        "only {ok} of {cases} mutated scenes accepted: the fuzz does not reach the accepted paths"
    );
    assert!(
        valid_err * 5 >= parse_err + valid_err,
        "only {valid_err} validation errors: the fuzz mostly tests TOML syntax"
    );
}

/// The channel template with `polymer.model = "conformation"`: no fields, seed, corrector keys
/// or molecular observables.
fn conformation() -> String {
    let mut t = set(CHANNEL, "polymer", "model", "\"conformation\"");
    for k in ["fields", "seed", "tolerance", "max_sweeps"] {
        t = del(&t, "polymer", k);
    }
    del(&t, "observables", "molecular")
}

/// Requirement: `polymer.model = "conformation"` (the Oldroyd-B moments) is accepted for a
/// Hookean channel scene, and every key that needs configuration fields is refused with one
/// message naming the key, the value and what is allowed: FENE springs, `fields`, `seed`,
/// `tolerance`, `max_sweeps`, a variance reduction, molecular observables, a homogeneous
/// scene and an unknown model. Against: the messages of `scene::validate`. Substring match.
#[test]
fn conformation_model_refusals() {
    match parse_scene(&conformation()) {
        Ok(Scene::Channel(c)) => {
            let p = c.polymer.expect("polymer");
            assert_eq!(p.model, chainsph::polymer::PolymerModel::Conformation);
            assert_eq!(p.fields, 0);
        }
        other => panic!("conformation template: {other:?}\n{}", conformation()),
    }
    let c = conformation();
    let fene = set(
        &set(&c, "polymer", "spring", "\"fene\""),
        "polymer",
        "b",
        "10.0",
    );
    let hom_conf = set(HOMOGENEOUS, "polymer", "model", "\"conformation\"");
    let cases = vec![
        case(
            "conformation + fene",
            fene,
            &[
                "polymer.spring",
                "\"fene\"",
                "hookean",
                "model = \"fields\"",
            ],
        ),
        case(
            "conformation + fields",
            set(&c, "polymer", "fields", "100"),
            &["polymer.fields", "100", "model = \"fields\""],
        ),
        case(
            "conformation + seed",
            set(&c, "polymer", "seed", "3"),
            &["polymer.seed", "3", "model = \"fields\""],
        ),
        case(
            "conformation + tolerance",
            set(&c, "polymer", "tolerance", "1e-8"),
            &["polymer.tolerance", "model = \"fields\""],
        ),
        case(
            "conformation + max_sweeps",
            set(&c, "polymer", "max_sweeps", "10"),
            &["polymer.max_sweeps", "10", "model = \"fields\""],
        ),
        case(
            "conformation + hookean control",
            set(&c, "polymer", "variance_reduction", "\"hookean\""),
            &["polymer.variance_reduction", "\"hookean\"", "\"none\""],
        ),
        case(
            "conformation + molecular",
            set(&c, "observables", "molecular", "true"),
            &["observables.molecular", "true", "model = \"fields\""],
        ),
        case(
            "conformation in a homogeneous scene",
            hom_conf,
            &["polymer.model", "\"conformation\"", "channel scenes"],
        ),
        case(
            "unknown model",
            set(&c, "polymer", "model", "\"moments\""),
            &[
                "polymer.model",
                "\"moments\"",
                "\"fields\"",
                "\"conformation\"",
            ],
        ),
    ];
    run_cases(&cases);
    // variance_reduction = "none" is allowed with the conformation model
    assert!(parse_scene(&set(&c, "polymer", "variance_reduction", "\"none\"")).is_ok());
}
