//! Counter-based random streams keyed by (seed, purpose, step, field or block of fields).
//!
//! Every stream is an independent Xoshiro256++ generator whose 256-bit state is derived
//! from the key by SplitMix64 mixing (Steele, Lea & Flood 2014). A field's increments at a
//! step therefore depend only on (seed, step, field), never on which thread computes them
//! or in which order: results are identical for any `RAYON_NUM_THREADS`
//! (ARCHITECTURE.md, hoomd-rand pattern). The per-step tables draw their normals `LW`
//! streams at a time with the vector ziggurat of [`super::normal`]; the one-stream paths
//! (initial fields, reference studies) use `rand_distr::StandardNormal`.

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::chain::Chain;
use super::normal::{seed_state, splitmix64, LaneNormals, LW};

/// What a stream is used for; keeps streams for different purposes disjoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Equilibrium sampling of the initial fields.
    Initial = 1,
    /// Wiener increments of a time step, one stream per key (reference and study paths).
    Wiener = 2,
    /// Wiener increments of a time step in a [`NoiseTable`]: one stream per lane of
    /// [`LaneNormals`], keyed by (step, `LW` × block + lane).
    WienerLanes = 3,
}

/// The 64-bit key of the stream (seed, purpose, step, index): SplitMix64 mixing of each part
/// in turn.
pub fn key(seed: u64, purpose: Purpose, step: u64, index: u64) -> u64 {
    let k0 = splitmix64(seed ^ 0x5851_F42D_4C95_7F2D);
    let k1 = splitmix64(k0 ^ (purpose as u64));
    let k2 = splitmix64(k1 ^ step);
    splitmix64(k2 ^ index)
}

/// The generator for one (seed, purpose, step, field) key.
pub fn stream(seed: u64, purpose: Purpose, step: u64, field: u64) -> Xoshiro256PlusPlus {
    let st = seed_state(key(seed, purpose, step, field));
    let mut s = [0u8; 32];
    for (chunk, v) in s.chunks_exact_mut(8).zip(st) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(s)
}

/// The amplitude √(Δt̂/2) of the Wiener increments: Δ**B**ᵢ = √(Δt̂/2) Σⱼ Bᵢⱼ **ξ**ⱼ with
/// **ξ**ⱼ ~ N(0, I), the 1/√2 of the dimensionless connector SDE (METHOD.md §2.1, time in
/// λ_H). The one definition, used by [`NoiseTable::fill`] (every run) and by
/// [`chain_increments`] (the weak-order harness).
#[inline(always)]
pub fn increment_amplitude(dt: f64) -> f64 {
    (0.5 * dt).sqrt()
}

/// Draw the connector increments of one chain for one step into `db` (layout
/// `[x0,y0,z0, x1,y1,z1, …]`, length 3(M−1)):
/// Δ**B**ᵢ = √(Δt̂/2) Σⱼ Bᵢⱼ **ξ**ⱼ with **ξ**ⱼ ~ N(0, I) (see `chain`).
#[inline]
pub fn chain_increments(rng: &mut Xoshiro256PlusPlus, chain: &Chain, dt: f64, db: &mut [f64]) {
    let amp = increment_amplitude(dt);
    let ns = chain.springs();
    let mut prev = [0.0f64; 3];
    for i in 0..ns {
        let xi: [f64; 3] = [
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        ];
        let d = chain.noise_diag[i] * amp;
        let s = chain.noise_sub[i] * amp;
        for c in 0..3 {
            db[3 * i + c] = d * xi[c] + s * prev[c];
        }
        prev = xi;
    }
}

/// Fields per random stream in a [`NoiseTable`] (amortises stream set-up).
pub const FIELD_BLOCK: usize = 256;

/// One step's table of Wiener increments for all fields, shared by every material point
/// (the BCF rule, METHOD.md §2.2 rule 2). Layout: field-major, `3(M−1)` values per field.
#[derive(Debug, Clone)]
pub struct NoiseTable {
    /// Increments, `fields × 3(M−1)`.
    pub db: Vec<f64>,
    /// Values per field, 3(M − 1).
    pub stride: usize,
}

impl NoiseTable {
    /// An empty table for `fields` chains of `chain`.
    pub fn new(fields: usize, chain: &Chain) -> Self {
        let stride = 3 * chain.springs();
        NoiseTable {
            db: vec![0.0; fields * stride],
            stride,
        }
    }

    /// Fill the table for step `step` with time step `dt` (λ_H units); parallel over blocks
    /// of [`FIELD_BLOCK`] fields. Block `blk` draws its normals from `LW` streams keyed by
    /// (seed, step, `LW`·blk + j), lane j serving the block's fields j, j + `LW`, … in order
    /// ([`LaneNormals`], vector code): deterministic for any thread count, and a field's
    /// increments do not depend on the total number of fields. Each field's increments are
    /// Δ**B**ᵢ = √(Δt̂/2)(Bᵢᵢ**ξ**ᵢ + Bᵢ,ᵢ₋₁**ξ**ᵢ₋₁), as in [`chain_increments`].
    pub fn fill(&mut self, seed: u64, step: u64, dt: f64, chain: &Chain) {
        use rayon::prelude::*;
        let stride = self.stride;
        let amp = increment_amplitude(dt);
        let ns = chain.springs();
        let diag: Vec<f64> = chain.noise_diag.iter().map(|d| d * amp).collect();
        let sub: Vec<f64> = chain.noise_sub.iter().map(|s| s * amp).collect();
        self.db
            .par_chunks_mut(stride * FIELD_BLOCK)
            .enumerate()
            .for_each_init(
                || (LaneNormals::new(&[0; LW]), Vec::new()),
                |(gen, xi): &mut (LaneNormals, Vec<[f64; LW]>), (blk, db)| {
                    let fields = db.len() / stride;
                    let rows = fields.div_ceil(LW);
                    let keys: [u64; LW] = std::array::from_fn(|j| {
                        key(seed, Purpose::WienerLanes, step, (LW * blk + j) as u64)
                    });
                    xi.resize(rows * stride, [0.0; LW]);
                    gen.reseed(&keys);
                    gen.fill(xi);
                    // a row of LW fields at a time: each increment component of the row is
                    // one LW-wide expression over the lanes, then stored to its LW fields
                    // (1.2–1.3× the whole fill against a loop over fields that read the lanes
                    // with stride LW, 10 000 fields, M = 2…10, 1 thread)
                    for (x, out) in xi.chunks_exact(stride).zip(db.chunks_mut(stride * LW)) {
                        let nfl = out.len() / stride;
                        for i in 0..ns {
                            for c in 0..3 {
                                let k = 3 * i + c;
                                let mut v = [0.0; LW];
                                for j in 0..LW {
                                    let prev = if i > 0 { x[k - 3][j] } else { 0.0 };
                                    v[j] = diag[i] * x[k][j] + sub[i] * prev;
                                }
                                for (j, &vj) in v.iter().enumerate().take(nfl) {
                                    out[j * stride + k] = vj;
                                }
                            }
                        }
                    }
                },
            );
    }

    /// Increments of field `k`.
    #[inline(always)]
    pub fn field(&self, k: usize) -> &[f64] {
        &self.db[k * self.stride..(k + 1) * self.stride]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's increments have the covariance ½Δt̂ Aᵢₖ δ_cd of the chain's Wiener
    /// increments (A the Rouse matrix, METHOD.md §2.1), no correlation between fields
    /// (neighbours in a lane, f and f + `LW`, and across lanes, f and f + 1) or between
    /// consecutive steps, each within 4.5 SE. M = 10, 2048 fields, 100 steps:
    /// 2·10⁵ chain increments per moment.
    #[test]
    fn table_covariance_and_independence() {
        let chain = Chain::new(10);
        let ns = chain.springs();
        let a = chain.rouse_matrix();
        let (nf, steps, dt) = (2048usize, 100u64, 0.02);
        let mut t = NoiseTable::new(nf, &chain);
        let mut prev = NoiseTable::new(nf, &chain);
        let s = 0.5 * dt;
        // sums of normalised products and their squares
        let mut acc: Vec<(String, f64, f64, f64, f64)> = Vec::new(); // name, expected, sum, sum2, n
        let mut add = |name: &str, expect: f64, x: f64| {
            if let Some(e) = acc.iter_mut().find(|e| e.0 == name) {
                e.2 += x;
                e.3 += x * x;
                e.4 += 1.0;
            } else {
                acc.push((name.to_string(), expect, x, x * x, 1.0));
            }
        };
        for step in 0..steps {
            std::mem::swap(&mut t, &mut prev);
            t.fill(7, step, dt, &chain);
            for f in 0..nf {
                let x = t.field(f);
                for c in 0..3 {
                    for i in [0, 4, 8] {
                        for k in [i, (i + 1).min(ns - 1), (i + 3).min(ns - 1)] {
                            let name = format!("A[{i}][{k}]");
                            add(&name, a[i][k], x[3 * i + c] * x[3 * k + c] / s);
                        }
                    }
                    if f + LW < nf {
                        let y = t.field(f + LW);
                        add("field f, f+LW", 0.0, x[3 * 2 + c] * y[3 * 2 + c] / s);
                    }
                    if f + 1 < nf {
                        let y = t.field(f + 1);
                        add("field f, f+1", 0.0, x[3 * 5 + c] * y[3 * 5 + c] / s);
                    }
                    if step > 0 {
                        let y = prev.field(f);
                        add("step n, n+1", 0.0, x[3 * 7 + c] * y[3 * 7 + c] / s);
                    }
                }
            }
        }
        for (name, expect, s1, s2, n) in acc {
            let mean = s1 / n;
            let se = ((s2 / n - mean * mean) / n).sqrt();
            assert!(
                (mean - expect).abs() < 4.5 * se,
                "{name}: {mean} vs {expect} (SE {se})"
            );
        }
    }
}
