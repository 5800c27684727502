//! One full SPH time step of start-up Couette flow (Newtonian, `Re = 1`, quintic kernel,
//! 10 columns) at 40, 80 and 160 particles across. Throughput is reported in fluid
//! particle-steps per second (`Throughput::Elements` = fluid particles; the wall particles,
//! 15 % / 8 % / 4 % extra, are part of the cost). A step is: rates (continuity, pressure,
//! Morris viscous, body force), kick–drift, stability guard, neighbour update (Verlet reuse or
//! rebuild) and the velocity gradient `κ`. The simulation is warmed up by 200 steps so that
//! the Verlet lists are in their steady rebuild cycle.
//!
//! Run: `cargo bench --bench sph_step -- --warm-up-time 1 --measurement-time 3`, and with
//! `RAYON_NUM_THREADS=1` for the single-core rate.

use chainsph::sph::{ChannelConfig, ChannelSim};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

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

criterion_group!(benches, couette_step);
criterion_main!(benches);
