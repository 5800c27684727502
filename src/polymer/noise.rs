//! Counter-based random streams keyed by (seed, purpose, step, field or block of fields).
//!
//! Every stream is an independent Xoshiro256++ generator whose 256-bit state is derived
//! from the key by SplitMix64 mixing (Steele, Lea & Flood 2014). A field's increments at a
//! step therefore depend only on (seed, step, field), never on which thread computes them
//! or in which order: results are identical for any `RAYON_NUM_THREADS`
//! (ARCHITECTURE.md, hoomd-rand pattern). Normals come from `rand_distr::StandardNormal`
//! (a ziggurat sampler).

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::chain::Chain;

/// What a stream is used for; keeps streams for different purposes disjoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Equilibrium sampling of the initial fields.
    Initial = 1,
    /// Wiener increments of a time step.
    Wiener = 2,
}

#[inline(always)]
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator for one (seed, purpose, step, field) key.
pub fn stream(seed: u64, purpose: Purpose, step: u64, field: u64) -> Xoshiro256PlusPlus {
    let k0 = splitmix64(seed ^ 0x5851_F42D_4C95_7F2D);
    let k1 = splitmix64(k0 ^ (purpose as u64));
    let k2 = splitmix64(k1 ^ step);
    let k3 = splitmix64(k2 ^ field);
    let mut s = [0u8; 32];
    let mut z = k3;
    for chunk in s.chunks_exact_mut(8) {
        z = splitmix64(z);
        chunk.copy_from_slice(&z.to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(s)
}

/// Draw the connector increments of one chain for one step into `db` (layout
/// `[x0,y0,z0, x1,y1,z1, …]`, length 3(M−1)):
/// Δ**B**ᵢ = √(Δt̂/2) Σⱼ Bᵢⱼ **ξ**ⱼ with **ξ**ⱼ ~ N(0, I) (see `chain`).
#[inline]
pub fn chain_increments(rng: &mut Xoshiro256PlusPlus, chain: &Chain, dt: f64, db: &mut [f64]) {
    let amp = (0.5 * dt).sqrt();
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
pub const FIELD_BLOCK: usize = 64;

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
    /// of [`FIELD_BLOCK`] fields, each block drawn from its own stream keyed by
    /// (seed, step, block): deterministic for any thread count, and a field's increments do
    /// not depend on the total number of fields.
    pub fn fill(&mut self, seed: u64, step: u64, dt: f64, chain: &Chain) {
        use rayon::prelude::*;
        let stride = self.stride;
        self.db
            .par_chunks_mut(stride * FIELD_BLOCK)
            .enumerate()
            .for_each(|(blk, db)| {
                let mut rng = stream(seed, Purpose::Wiener, step, blk as u64);
                for f in db.chunks_exact_mut(stride) {
                    chain_increments(&mut rng, chain, dt, f);
                }
            });
    }

    /// Increments of field `k`.
    #[inline(always)]
    pub fn field(&self, k: usize) -> &[f64] {
        &self.db[k * self.stride..(k + 1) * self.stride]
    }
}
