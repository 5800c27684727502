//! Spring-update throughput of the polymer core (Throughput::Elements = springs advanced).
//!
//! (a) one material point, 10 000 fields, noise generated every step (homogeneous scene);
//! (b) 1000 points × 100 fields sharing one noise table per step (the SPH coupling), drawn
//!     every step;
//! (c) the noise table alone (normals per second).
//! Hookean Euler / semi-implicit / trapezoidal and FENE(b = 50) semi-implicit / trapezoidal,
//! M = 2 and M = 10, simple shear Wi = 1, Δt = 1e-3 λ_H. Run with `RAYON_NUM_THREADS=1` for
//! per-core numbers; `benches/stream.rs` gives the memory bound (48 bytes per update).

use chainsph::polymer::{ChainIntegrator, ConfigFields, Mat3, NoiseTable, Scheme, Spring, ZERO3};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::Instant;

/// Run `f` on a worker of the global pool, as the solvers' step loops do
/// (`chainsph::parallel::on_pool`): the timed loop's parallel calls then start on a worker
/// instead of waking one from the bench thread at every call.
fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    chainsph::parallel::on_pool(f)
}

fn shear() -> Mat3 {
    let mut k = ZERO3;
    k[0][1] = 1.0;
    k
}

fn setups() -> Vec<(&'static str, Spring, Scheme)> {
    vec![
        ("hookean_euler", Spring::Hookean, Scheme::Euler),
        (
            "hookean_semi_implicit",
            Spring::Hookean,
            Scheme::SemiImplicit,
        ),
        ("hookean_trapezoidal", Spring::Hookean, Scheme::Trapezoidal),
        (
            "fene_semi_implicit",
            Spring::Fene { b: 50.0 },
            Scheme::SemiImplicit,
        ),
        (
            "fene_trapezoidal",
            Spring::Fene { b: 50.0 },
            Scheme::Trapezoidal,
        ),
    ]
}

fn bench_single_point(c: &mut Criterion) {
    let mut g = c.benchmark_group("polymer_single_point");
    let nf = 10_000;
    for beads in [2usize, 10] {
        for (name, spring, scheme) in setups() {
            let integ = ChainIntegrator::new(spring, beads, scheme);
            let mut fields = ConfigFields::equilibrium(1, nf, &integ.chain, &spring, 1);
            let mut noise = NoiseTable::new(nf, &integ.chain);
            let k = shear();
            let dt = 1e-3;
            let ctx = integ.context(&k, &k, dt, 0, 0).expect("context");
            g.throughput(Throughput::Elements((nf * (beads - 1)) as u64));
            let mut step = 0u64;
            g.bench_function(BenchmarkId::new(name, format!("M{beads}")), |b| {
                b.iter_custom(|iters| {
                    on_pool(|| {
                        let t0 = Instant::now();
                        for _ in 0..iters {
                            noise.fill(1, step, dt, &integ.chain);
                            integ
                                .advance(&mut fields, std::slice::from_ref(&ctx), &noise, step)
                                .expect("step");
                            step += 1;
                        }
                        t0.elapsed()
                    })
                })
            });
        }
    }
    g.finish();
}

fn bench_shared_noise(c: &mut Criterion) {
    let mut g = c.benchmark_group("polymer_shared_noise");
    let (points, nf) = (1000, 100);
    for beads in [2usize, 10] {
        for (name, spring, scheme) in setups() {
            let integ = ChainIntegrator::new(spring, beads, scheme);
            let mut fields = ConfigFields::equilibrium(points, nf, &integ.chain, &spring, 1);
            let mut noise = NoiseTable::new(nf, &integ.chain);
            // every point its own shear rate, as in a channel
            let ctx: Vec<_> = (0..points)
                .map(|p| {
                    let mut k = ZERO3;
                    k[0][1] = 1.0 + p as f64 * 1e-3;
                    integ.context(&k, &k, 1e-3, 0, p).expect("context")
                })
                .collect();
            g.throughput(Throughput::Elements((points * nf * (beads - 1)) as u64));
            // One noise table per step shared by all points, as in the coupling (its cost,
            // 1/points of the updates, is included). A table reused for every step would add
            // the same increment each step: a drift that stretches the FENE chains towards
            // √b and times the fallback solves instead of the flow.
            let mut step = 0u64;
            g.bench_function(BenchmarkId::new(name, format!("M{beads}")), |b| {
                b.iter_custom(|iters| {
                    on_pool(|| {
                        let t0 = Instant::now();
                        for _ in 0..iters {
                            noise.fill(1, step, 1e-3, &integ.chain);
                            integ
                                .advance(&mut fields, &ctx, &noise, step)
                                .expect("step");
                            step += 1;
                        }
                        t0.elapsed()
                    })
                })
            });
        }
    }
    g.finish();
}

/// The noise table alone (normals per second): 10 000 fields, M = 2 and 10.
fn bench_noise(c: &mut Criterion) {
    let mut g = c.benchmark_group("noise_table_fill");
    let nf = 10_000;
    for beads in [2usize, 10] {
        let chain = chainsph::polymer::Chain::new(beads);
        let mut noise = NoiseTable::new(nf, &chain);
        g.throughput(Throughput::Elements((nf * 3 * (beads - 1)) as u64));
        let mut step = 0u64;
        g.bench_function(BenchmarkId::new("normals", format!("M{beads}")), |b| {
            b.iter_custom(|iters| {
                on_pool(|| {
                    let t0 = Instant::now();
                    for _ in 0..iters {
                        noise.fill(1, step, 1e-3, &chain);
                        step += 1;
                    }
                    t0.elapsed()
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_single_point, bench_shared_noise, bench_noise);
criterion_main!(benches);
