//! Polymer core: reproducibility. The thread-independence claim is a `chainsph::verify` case;
//! the snapshot pins a small run's history.csv (6 significant figures) against regressions.
//! The snapshot is a regression guard only: the physics of the same code paths is asserted
//! against exact and reference solutions by the other `polymer_*` targets.

/// Requirement: the same seed and scene give byte-identical history.csv with 1, 2 and 3 rayon
/// threads. Reference: the keyed noise streams make every increment independent of the
/// schedule. Tolerance: exact (0 differing bytes).
#[test]
fn polymer_thread_independence() {
    chainsph::verify::assert_case("polymer_thread_independence");
}

/// Regression snapshot: FENE (b = 10) chains, M = 3, N_f = 200, start-up shear Wi = 2,
/// semi-implicit Δt = 0.05 to t = 0.5, molecular observables on, written at 6 significant
/// figures (so the snapshot is insensitive to last-digit round-off but catches any change of
/// the stream keys, the sampler, the integrator or the observables).
#[test]
fn polymer_small_run_history_snapshot() {
    let text = r#"
[scene]
kind = "homogeneous"
flow = "shear"
rate = 2.0
t_end = 0.5
dt = 0.05
output_interval = 0.1

[polymer]
spring = "fene"
b = 10.0
beads = 3
fields = 200
integrator = "semi_implicit"
seed = 7

[observables]
molecular = true

[output]
significant_figures = 6
"#;
    let scene = match chainsph::scene::parse_scene(text).expect("valid scene") {
        chainsph::scene::Scene::Homogeneous(h) => h,
        _ => panic!("homogeneous scene expected"),
    };
    let dir = std::env::temp_dir().join(format!("chainsph_snapshot_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    chainsph::run::homogeneous::run(&scene, &dir, &mut chainsph::run::Silent).expect("run");
    let history = std::fs::read_to_string(dir.join("history.csv")).expect("history.csv");
    let _ = std::fs::remove_dir_all(&dir);
    insta::assert_snapshot!("polymer_small_fene_chain_history", history);
}
