//! One coupled SPH + BCF step of start-up Couette flow at 40 particles across, N_f = 1000,
//! M = 2 and 10 (Throughput::Elements = particle × field × spring updates), against its two
//! halves measured alone: the Newtonian SPH step, and the field update with the same
//! per-particle velocity gradients. The coupling overhead is coupled / (SPH + fields).

use chainsph::coupling::{PolymerCoupling, Solver};
use chainsph::run::channel::ChannelRun;
use chainsph::scene::{parse_scene, Scene};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// `iters` calls of `f` timed on a worker of the rayon pool, as the run loop steps
/// (`chainsph::parallel::on_pool`).
fn timed_on_pool(iters: u64, mut f: impl FnMut() + Send) -> std::time::Duration {
    chainsph::parallel::on_pool(|| {
        let t0 = std::time::Instant::now();
        for _ in 0..iters {
            f();
        }
        t0.elapsed()
    })
}

fn scene(polymer: Option<(usize, &str)>) -> chainsph::scene::ChannelScene {
    let poly = match polymer {
        Some((m, spring)) => format!(
            "[polymer]\nspring = \"{spring}\"\n{}beads = {m}\nfields = 1000\nseed = 1\n",
            if spring == "fene" { "b = 50.0\n" } else { "" }
        ),
        None => String::new(),
    };
    let flow = if polymer.is_some() {
        "re = 0.1\nwi = 1.0\nbeta = 0.1\n"
    } else {
        "re = 0.1\n"
    };
    let text = format!(
        "[scene]\nkind = \"couette\"\nt_end = 1.0\noutput_interval = 0.1\n[flow]\n{flow}[sph]\nparticles_across = 40\n{poly}"
    );
    match parse_scene(&text).expect("valid bench scene") {
        Scene::Channel(c) => c,
        _ => unreachable!(),
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("coupled_step_40");
    g.sample_size(20);
    // warm the flow up a little so that κ is non-trivial
    let mut newton = ChannelRun::new(&scene(None)).expect("sph");
    for _ in 0..50 {
        newton.step().expect("step");
    }
    let n_fluid = match &newton {
        ChannelRun::Sph(c) => c.sim.fluid_count(),
        _ => unreachable!(),
    };
    g.throughput(Throughput::Elements(n_fluid as u64));
    g.bench_function("sph_only", |b| {
        b.iter_custom(|iters| timed_on_pool(iters, || newton.step().expect("step")))
    });
    for (m, spring) in [(2usize, "hookean"), (2, "fene"), (10, "fene")] {
        let sc = scene(Some((m, spring)));
        let mut run = ChannelRun::new(&sc).expect("coupled");
        for _ in 0..50 {
            run.step().expect("step");
        }
        let elements = (n_fluid * 1000 * (m - 1)) as u64;
        g.throughput(Throughput::Elements(elements));
        g.bench_function(BenchmarkId::new("coupled", format!("{spring}_M{m}")), |b| {
            b.iter_custom(|iters| timed_on_pool(iters, || run.step().expect("step")))
        });
        // the field update alone, with the same κ at every particle as the coupled run has now
        let (kappa, p) = match &run {
            ChannelRun::Sph(c) => (
                chainsph::coupling::CoupledChannel::kappa_of(c.sim.system()),
                c.polymer.as_ref().expect("polymer").params.clone(),
            ),
            _ => unreachable!(),
        };
        let mut pc = PolymerCoupling::new(&p, n_fluid, 1.0, 0.1, &kappa);
        let dt = run.dt();
        g.bench_function(
            BenchmarkId::new("fields_only", format!("{spring}_M{m}")),
            |b| {
                b.iter_custom(|iters| {
                    timed_on_pool(iters, || {
                        pc.after_flow_step(&kappa, dt).expect("fields");
                        std::hint::black_box(pc.stress_components());
                    })
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
