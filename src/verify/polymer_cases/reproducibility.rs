//! Reproducibility: the homogeneous driver's output does not depend on the thread count.

use super::common::*;
use crate::polymer::{Scheme, Spring};
use crate::run::Silent;
use crate::verify::{CaseOutcome, Check, Tier};

/// The scene of the thread-independence check: FENE chains in shear, enough fields that the
/// integrator splits them into several parallel work items (chunks of 256 fields).
pub fn thread_scene(tier: Tier) -> SceneSpec {
    let mut s = SceneSpec::shear(
        2.0,
        Spring::Fene { b: 10.0 },
        4,
        3_000,
        Scheme::SemiImplicit,
    );
    s.t_end = match tier {
        Tier::Quick => 0.5,
        Tier::Full => 2.0,
    };
    s.dt = 0.01;
    s.output_interval = 0.05;
    s.seed = 42;
    s.molecular = true;
    s
}

/// Run `spec` through `run::homogeneous::run` inside a rayon pool of `threads` threads and
/// return the bytes of history.csv.
pub fn history_bytes(spec: &SceneSpec, threads: usize) -> Vec<u8> {
    let sc = spec.scene();
    let dir = temp_dir(&format!("threads{threads}"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| crate::run::homogeneous::run(&sc, dir.path(), &mut Silent))
        .expect("run");
    std::fs::read(dir.path().join("history.csv")).expect("history.csv")
}

/// Same seed and scene with 1, 2 and 3 threads: byte-identical history.csv.
pub fn thread_independence(tier: Tier) -> CaseOutcome {
    let spec = thread_scene(tier);
    let one = history_bytes(&spec, 1);
    let mut out = CaseOutcome::default();
    let mut heads = vec![format!("history.csv of {} bytes", one.len())];
    for n in [2usize, 3] {
        let other = history_bytes(&spec, n);
        let differing = one.iter().zip(&other).filter(|(a, b)| a != b).count()
            + one.len().abs_diff(other.len());
        out.checks.push(Check::abs(
            format!("bytes differing between 1 and {n} threads"),
            differing as f64,
            0.0,
            0.0,
        ));
        heads.push(format!("{n} threads: {differing} bytes differ"));
    }
    out.checks.push(Check::at_least(
        "history.csv is non-trivial (rows)",
        one.iter().filter(|&&c| c == b'\n').count() as f64,
        11.0,
        0.0,
    ));
    out.headline = heads.join("; ");
    out
}
