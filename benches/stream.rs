//! Streaming memory bandwidth of one core (McCalpin STREAM-style copy and triad) on arrays far
//! larger than the caches, to express the polymer bench rows as a fraction of the memory bound
//! (a connector update moves 48 bytes: three f64 read, three written). Throughput::Bytes counts
//! bytes read + written (copy 16 B, triad 24 B per element; write-allocate traffic not counted,
//! as in STREAM). Run with `RAYON_NUM_THREADS=1` next to `polymer_step`.
//!
//! `triad_pool` runs the same triad split over the rayon pool (every core at
//! `RAYON_NUM_THREADS` unset): the bound the 2-thread coupled step is measured against.
//! `*_12MB` repeats both on three 4 MiB arrays, the size of the field arrays of the
//! `coupled_step` bench (460 points × 1000 Hookean dumbbells: 11 MB), which may sit in the
//! last-level cache.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rayon::prelude::*;
use std::hint::black_box;

/// out = x + s·y, serially.
fn triad(out: &mut [f64], a: &[f64], b: &[f64]) {
    let s = black_box(3.0);
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x + s * y;
    }
}

/// The triad in 64 Ki-element chunks over the rayon pool. The hand-over to the pool
/// (`on_pool`, one per call) is inside the timed call: at 12 MB it is visible (on 1 thread
/// `triad_pool_12MB` read 307 µs against the serial triad's 190, 2026-12-21).
fn triad_pool(out: &mut [f64], a: &[f64], b: &[f64]) {
    const CH: usize = 1 << 16;
    chainsph::parallel::on_pool(|| {
        out.par_chunks_mut(CH)
            .zip(a.par_chunks(CH))
            .zip(b.par_chunks(CH))
            .for_each(|((o, x), y)| triad(o, x, y));
    });
}

/// 2²⁴ f64 = 128 MiB per array.
const N: usize = 1 << 24;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("stream");
    g.sample_size(10);
    let a: Vec<f64> = (0..N).map(|i| i as f64).collect();
    let b: Vec<f64> = (0..N).map(|i| 0.5 * i as f64).collect();
    let mut out = vec![0.0f64; N];
    g.throughput(Throughput::Bytes((16 * N) as u64));
    g.bench_function("copy", |bn| {
        bn.iter(|| {
            out.copy_from_slice(black_box(&a));
            black_box(&out);
        })
    });
    for (name, n) in [("", N), ("_12MB", 1 << 19)] {
        let (a, b, out) = (&a[..n], &b[..n], &mut out[..n]);
        g.throughput(Throughput::Bytes((24 * n) as u64));
        g.bench_function(format!("triad{name}"), |bn| {
            bn.iter(|| {
                triad(out, black_box(a), black_box(b));
                black_box(&out);
            })
        });
        g.bench_function(format!("triad_pool{name}"), |bn| {
            bn.iter(|| {
                triad_pool(out, black_box(a), black_box(b));
                black_box(&out);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
