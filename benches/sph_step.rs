//! One full SPH time step, Newtonian, `Re = 1`, quintic kernel. Throughput is reported in
//! fluid particle-steps per second (`Throughput::Elements` = fluid particles; the wall
//! particles are part of the cost). A step is: rates (continuity, pressure, Morris viscous,
//! body force), kick–drift, stability guard, neighbour update (Verlet reuse or rebuild) and
//! the velocity gradient `κ`.
//!
//! * `sph_couette_step`: start-up Couette flow, 10 columns, 40, 80 and 160 particles across
//!   (wall particles 15 % / 8 % / 4 % extra), warmed up by 200 steps so that the Verlet
//!   lists are in their steady rebuild cycle; on the global pool.
//! * `sph_poiseuille_step`: Poiseuille flow at scale, 150 across × 150 columns (22 500 fluid
//!   particles) and 270 across × 300 columns (81 000), started from the steady profile
//!   `u = 4y(1 − y)` and stepped 100 times, so that the rows shear and the Verlet lists
//!   rebuild at the rate of a developed flow (about every 180 steps at the centre line); on a
//!   local pool of 1 and of 2 threads (parameter `size/threads`), timed on a worker of it.
//!
//! Run: `cargo bench --bench sph_step` (the whole file, about three minutes), and with
//! `RAYON_NUM_THREADS=1` for the single-core rate of the Couette group.

use chainsph::sph::{ChannelConfig, ChannelSim};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

fn couette_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("sph_couette_step");
    for ny in [40usize, 80, 160] {
        let mut sim = match ChannelSim::new(&ChannelConfig::couette(1.0, ny)) {
            Ok(s) => s,
            Err(e) => panic!("bench set-up failed: {e}"),
        };
        for _ in 0..200 {
            if let Err(e) = sim.step() {
                panic!("warm-up failed: {e}");
            }
        }
        group.throughput(Throughput::Elements(sim.fluid_count() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(ny), &ny, |b, _| {
            b.iter(|| {
                if let Err(e) = sim.step() {
                    panic!("step failed: {e}");
                }
                black_box(sim.time())
            })
        });
    }
    group.finish();
}

/// A Poiseuille channel `across × columns` at the steady profile, stepped 100 times.
fn developed_poiseuille(across: usize, columns: usize) -> ChannelSim {
    let cfg = ChannelConfig {
        columns,
        ..ChannelConfig::poiseuille(1.0, across)
    };
    let mut sim = ChannelSim::new(&cfg).unwrap_or_else(|e| panic!("bench set-up failed: {e}"));
    let p = sim.particles_mut();
    for i in 0..p.fluid_count() {
        let y = p.y()[i];
        p.vx_mut()[i] = 4.0 * y * (1.0 - y);
    }
    sim.refresh()
        .unwrap_or_else(|e| panic!("bench set-up failed: {e}"));
    for _ in 0..100 {
        sim.step().unwrap_or_else(|e| panic!("warm-up failed: {e}"));
    }
    sim
}

fn poiseuille_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("sph_poiseuille_step");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for (across, columns) in [(150usize, 150usize), (270, 300)] {
        let base = developed_poiseuille(across, columns);
        group.throughput(Throughput::Elements(base.fluid_count() as u64));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap_or_else(|e| panic!("thread pool: {e}"));
            let mut sim = base.clone();
            let id = BenchmarkId::from_parameter(format!("{}/{threads}", base.fluid_count()));
            group.bench_function(id, |b| {
                b.iter_custom(|iters| {
                    pool.install(|| {
                        let t0 = std::time::Instant::now();
                        for _ in 0..iters {
                            if let Err(e) = sim.step() {
                                panic!("step failed: {e}");
                            }
                        }
                        black_box(sim.time());
                        t0.elapsed()
                    })
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, couette_step, poiseuille_step);
criterion_main!(benches);
