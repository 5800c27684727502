//! The mutation list is part of the gate (`scripts/mutants.toml`, applied by
//! `scripts/mutants.sh`). This target builds nothing and runs no physics: it checks, on every
//! test run, that every mutation still reaches the code it was written for, so that a refactor
//! that moves or rewrites mutated code fails here at once instead of silently disarming the
//! mutation (which then "survives" nothing: its pattern matches nowhere).

use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct List {
    mutation: Vec<Mutation>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Mutation {
    name: String,
    what: String,
    caught: String,
    tests: Vec<String>,
    edit: Vec<Edit>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Edit {
    file: String,
    find: String,
    replace: String,
    count: usize,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load() -> List {
    let text = std::fs::read_to_string(root().join("scripts/mutants.toml"))
        .expect("scripts/mutants.toml is readable");
    toml::from_str(&text).expect("scripts/mutants.toml parses")
}

/// What is wrong with one edit against the source text `src` (None: it applies as listed).
fn edit_problem(e: &Edit, src: &str) -> Option<String> {
    let found = src.matches(e.find.as_str()).count();
    if found != e.count {
        return Some(format!(
            "`find` occurs {found} times in {}, the list says {}",
            e.file, e.count
        ));
    }
    if e.find == e.replace || src.replace(e.find.as_str(), &e.replace) == src {
        return Some(format!("the replacement does not change {}", e.file));
    }
    None
}

/// The `[[test]]` target names of Cargo.toml.
fn test_targets() -> BTreeSet<String> {
    let text = std::fs::read_to_string(root().join("Cargo.toml")).expect("Cargo.toml");
    let manifest: toml::Table = toml::from_str(&text).expect("Cargo.toml parses");
    manifest["test"]
        .as_array()
        .expect("[[test]] targets")
        .iter()
        .map(|t| t["name"].as_str().expect("test name").to_string())
        .collect()
}

/// Requirement: every listed mutation applies to today's source exactly as the list says
/// (each `find` text occurs `count` times in its file and the replacement changes it), names
/// are unique, and every test target a mutation's quick mode runs exists. Tolerance: exact.
#[test]
fn every_mutation_reaches_the_code() {
    let list = load();
    let targets = test_targets();
    let mut names = BTreeSet::new();
    let mut problems = Vec::new();
    for m in &list.mutation {
        if !names.insert(m.name.clone()) {
            problems.push(format!("{}: duplicate name", m.name));
        }
        if m.what.trim().is_empty() || m.caught.trim().is_empty() {
            problems.push(format!(
                "{}: `what` and `caught` must say something",
                m.name
            ));
        }
        if m.edit.is_empty() || m.tests.is_empty() {
            problems.push(format!("{}: needs at least one edit and one test", m.name));
        }
        for t in &m.tests {
            if !targets.contains(t) {
                problems.push(format!("{}: no test target `{t}` in Cargo.toml", m.name));
            }
        }
        for e in &m.edit {
            match std::fs::read_to_string(root().join(&e.file)) {
                Ok(src) => {
                    if let Some(p) = edit_problem(e, &src) {
                        problems.push(format!("{}: {p}", m.name));
                    }
                }
                Err(err) => problems.push(format!("{}: cannot read {}: {err}", m.name, e.file)),
            }
        }
    }
    assert!(
        problems.is_empty(),
        "the mutation list no longer matches the code (update scripts/mutants.toml with the \
         code it targets):\n  {}",
        problems.join("\n  ")
    );
}

/// Requirement: the check above fails when a listed pattern is edited away from its file (the
/// refactor it guards against), and when the text occurs more often than listed. Reference:
/// every edit of the list, applied to its own file's text changed in memory. Tolerance: exact.
#[test]
fn the_check_fails_when_a_pattern_is_edited_away() {
    let list = load();
    for m in &list.mutation {
        for e in &m.edit {
            let src = std::fs::read_to_string(root().join(&e.file)).expect("source");
            // the code moved or rewritten: the pattern no longer occurs
            let moved = src.replace(e.find.as_str(), "/* rewritten */");
            assert!(
                edit_problem(e, &moved).is_some(),
                "{}: a rewritten pattern must be reported",
                m.name
            );
            // a second copy of the code appeared: the mutation would reach one copy only if
            // the count were not checked
            let copied = format!("{src}\n{}", e.find);
            assert!(
                edit_problem(e, &copied).is_some(),
                "{}: an extra copy must be reported",
                m.name
            );
        }
    }
}
