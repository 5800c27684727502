//! Streaming memory bandwidth of one core (McCalpin STREAM-style copy and triad) on arrays far
//! larger than the caches, to express the polymer bench rows as a fraction of the memory bound
//! (a connector update moves 48 bytes: three f64 read, three written). Throughput::Bytes counts
//! bytes read + written (copy 16 B, triad 24 B per element; write-allocate traffic not counted,
//! as in STREAM). Run with `RAYON_NUM_THREADS=1` next to `polymer_step`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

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
    g.throughput(Throughput::Bytes((24 * N) as u64));
    g.bench_function("triad", |bn| {
        bn.iter(|| {
            let s = black_box(3.0);
            for ((o, x), y) in out.iter_mut().zip(&a).zip(&b) {
                *o = x + s * y;
            }
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
