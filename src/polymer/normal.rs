//! Standard normals for `LW` independent counter-keyed streams at once: the 256-layer
//! ziggurat of Marsaglia & Tsang (2000, J. Stat. Softw. 5(8)) with the independent layer and
//! value bits of Doornik (2005, "An improved ziggurat method to generate normal random
//! samples"), on Xoshiro256++ (Blackman & Vigna 2021), written over `LW` lanes so that the
//! generator, the layer look-up and the fast acceptance compile to vector code.
//!
//! One 64-bit draw `u` per try: layer i = the low 8 bits, value x = (2U − 1)·xᵢ with U from the
//! top 52 bits. The try is accepted at once when |2U − 1| < xᵢ₊₁/xᵢ (the rectangle inside the
//! density, 98.8 % of tries); otherwise that lane alone finishes on the scalar path
//! ([`finish`]): the wedge test fᵢ₊₁ + V(fᵢ − fᵢ₊₁) < exp(−x²/2) for i ≥ 1, Marsaglia's tail
//! sampler for i = 0 (x = r + a, a = −ln V₁/r, accepted when −2 ln V₂ > a²), or a new try.
//! The method is exact (no approximation of the normal law). Each lane's sequence is that of
//! the scalar generator [`ScalarNormal`] on the same stream, bitwise, whatever the other
//! lanes do; the tests check both that and the distribution.

use std::sync::OnceLock;

/// Lanes (independent streams) advanced together.
pub const LW: usize = 8;

/// Layers of the ziggurat.
const LAYERS: usize = 256;
/// Start of the tail, r (Marsaglia & Tsang 2000, 256 layers).
const R: f64 = 3.654_152_885_361_009;
/// Area of every layer, v (Marsaglia & Tsang 2000, 256 layers).
const V: f64 = 4.928_673_233_99e-3;

/// The ziggurat's tables: layer edges xᵢ (x₀ = v/f(r) the base strip's virtual width,
/// x₁ = r, xᵢ₊₁ = f⁻¹(v/xᵢ + f(xᵢ)), x₂₅₆ = 0), fᵢ = exp(−xᵢ²/2), and the fast-accept ratios
/// xᵢ₊₁/xᵢ.
struct Tables {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
    ratio: [f64; LAYERS],
    /// (xᵢ, xᵢ₊₁/xᵢ) side by side: one 16-byte load per lane in the vector pass.
    pair: [[f64; 2]; LAYERS],
}

fn density(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut x = [0.0; LAYERS + 1];
        x[0] = V / density(R);
        x[1] = R;
        for i in 2..LAYERS {
            x[i] = (-2.0 * (V / x[i - 1] + density(x[i - 1])).ln()).sqrt();
        }
        x[LAYERS] = 0.0;
        let mut f = [0.0; LAYERS + 1];
        for i in 0..=LAYERS {
            f[i] = density(x[i]);
        }
        let mut ratio = [0.0; LAYERS];
        for i in 0..LAYERS {
            ratio[i] = x[i + 1] / x[i];
        }
        let pair = std::array::from_fn(|i| [x[i], ratio[i]]);
        Tables { x, f, ratio, pair }
    })
}

/// SplitMix64 (Steele, Lea & Flood 2014): the key and seed mixer.
#[inline(always)]
pub(crate) fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The Xoshiro256++ state of the stream keyed by `key` (four SplitMix64 outputs from it):
/// the state `rand_xoshiro::Xoshiro256PlusPlus::from_seed` builds from the same 32 bytes,
/// as in [`super::noise::stream`].
pub fn seed_state(key: u64) -> [u64; 4] {
    let mut s = [0u64; 4];
    let mut z = key;
    for v in s.iter_mut() {
        z = splitmix64(z);
        *v = z;
    }
    s
}

/// One Xoshiro256++ step on a scalar state.
#[inline(always)]
fn next_scalar(s: &mut [u64; 4]) -> u64 {
    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    out
}

/// The value (2U − 1) ∈ [−1, 1) from the top 52 bits of `u`.
#[inline(always)]
fn signed_unit(u: u64) -> f64 {
    f64::from_bits((u >> 12) | 0x4000_0000_0000_0000) - 3.0
}

/// A uniform in (0, 1) from the top 52 bits of `u` (never 0, so its logarithm is finite).
#[inline(always)]
fn open_unit(u: u64) -> f64 {
    ((u >> 12) as f64 + 0.5) * (1.0 / (1u64 << 52) as f64)
}

/// Finish a try whose fast test failed (`u` its draw): the wedge or tail test, then new
/// tries, all from the lane's second stream `s`. (A rejection sampler's output has the
/// target law whichever independent source feeds each try, so the first try may come from
/// the lane's main stream and the rest from its second one; keeping them apart lets the main
/// loop run without branches.)
#[cold]
fn finish(s: &mut [u64; 4], mut u: u64) -> f64 {
    let t = tables();
    loop {
        let i = (u & 0xFF) as usize;
        let w = signed_unit(u);
        let x = w * t.x[i];
        if w.abs() < t.ratio[i] {
            return x;
        }
        if i == 0 {
            loop {
                let a = -open_unit(next_scalar(s)).ln() / R;
                let b = -open_unit(next_scalar(s)).ln();
                if 2.0 * b > a * a {
                    return if w < 0.0 { -(R + a) } else { R + a };
                }
            }
        }
        let y = t.f[i + 1] + open_unit(next_scalar(s)) * (t.f[i] - t.f[i + 1]);
        if y < density(x) {
            return x;
        }
        u = next_scalar(s);
    }
}

/// The key of a lane's second stream (the one [`finish`] draws from).
fn second_key(key: u64) -> u64 {
    splitmix64(key ^ 0xD1B5_4A32_D192_ED03)
}

/// The scalar reference generator: one lane of [`LaneNormals`], the same sequence bitwise.
#[derive(Debug, Clone)]
pub struct ScalarNormal {
    s: [u64; 4],
    slow: [u64; 4],
}

impl ScalarNormal {
    /// The streams keyed by `key` (see [`seed_state`]).
    pub fn new(key: u64) -> Self {
        ScalarNormal {
            s: seed_state(key),
            slow: seed_state(second_key(key)),
        }
    }

    /// The next 64 random bits of the main stream.
    pub fn next_u64(&mut self) -> u64 {
        next_scalar(&mut self.s)
    }

    /// The next standard normal.
    pub fn sample(&mut self) -> f64 {
        let u = next_scalar(&mut self.s);
        let t = tables();
        let i = (u & 0xFF) as usize;
        let w = signed_unit(u);
        if w.abs() < t.ratio[i] {
            return w * t.x[i];
        }
        finish(&mut self.slow, u)
    }
}

/// `LW` lanes advanced together (structure of arrays: word k of every lane's main state in
/// `s[k]`), each with its second stream for the rare slow tries (seeded when first needed).
#[derive(Debug, Clone)]
pub struct LaneNormals {
    s: [[u64; LW]; 4],
    keys: [u64; LW],
    slow: [Option<[u64; 4]>; LW],
    raw: Vec<[u64; LW]>,
    reject: Vec<u8>,
}

impl LaneNormals {
    /// Lane j runs the streams keyed by `keys[j]`.
    pub fn new(keys: &[u64; LW]) -> Self {
        let mut g = LaneNormals {
            s: [[0; LW]; 4],
            keys: *keys,
            slow: [None; LW],
            raw: Vec::new(),
            reject: Vec::new(),
        };
        g.reseed(keys);
        g
    }

    /// Restart on the streams keyed by `keys` (keeps the work buffers).
    pub fn reseed(&mut self, keys: &[u64; LW]) {
        for (j, &k) in keys.iter().enumerate() {
            let st = seed_state(k);
            for w in 0..4 {
                self.s[w][j] = st[w];
            }
        }
        self.keys = *keys;
        self.slow = [None; LW];
    }

    /// Fill `out[n][j]` with lane j's next `out.len()` normals, in order: one vector pass
    /// (draws, layer look-up, fast test), then the slow tries of the rejected slots.
    pub fn fill(&mut self, out: &mut [[f64; LW]]) {
        self.raw.resize(out.len(), [0; LW]);
        self.reject.resize(out.len(), 0);
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512 F (checked just above).
                unsafe { fast_pass_avx512(&mut self.s, out, &mut self.raw, &mut self.reject) };
                self.slow_pass(out);
                return;
            }
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { fast_pass_avx2(&mut self.s, out, &mut self.raw, &mut self.reject) };
                self.slow_pass(out);
                return;
            }
        }
        fast_pass(&mut self.s, out, &mut self.raw, &mut self.reject);
        self.slow_pass(out);
    }

    fn slow_pass(&mut self, out: &mut [[f64; LW]]) {
        for ((o, u), &m) in out.iter_mut().zip(&self.raw).zip(&self.reject) {
            if m == 0 {
                continue;
            }
            for j in 0..LW {
                if m & (1 << j) != 0 {
                    let key = self.keys[j];
                    let st = self.slow[j].get_or_insert_with(|| seed_state(second_key(key)));
                    o[j] = finish(st, u[j]);
                }
            }
        }
    }
}

/// [`fast_pass`] in AVX2 (two registers of four lanes per state word; LLVM does not
/// vectorise the scalar form's 64-bit rotates and table look-ups by itself). The same
/// operations lane by lane, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fast_pass_avx2(
    s: &mut [[u64; LW]; 4],
    out: &mut [[f64; LW]],
    raw: &mut [[u64; LW]],
    reject: &mut [u8],
) {
    use std::arch::x86_64::*;
    const H: usize = LW / 4;
    let t = tables();
    let mut st: [[__m256i; H]; 4] = [[_mm256_setzero_si256(); H]; 4];
    for (k, w) in s.iter().enumerate() {
        for h in 0..H {
            st[k][h] = _mm256_loadu_si256(w.as_ptr().add(4 * h) as *const __m256i);
        }
    }
    let mask8 = _mm256_set1_epi64x(0xFF);
    let expo = _mm256_set1_epi64x(0x4000_0000_0000_0000);
    let three = _mm256_set1_pd(3.0);
    let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7FFF_FFFF_FFFF_FFFF));
    for ((o, r), m) in out.iter_mut().zip(raw.iter_mut()).zip(reject.iter_mut()) {
        let mut bits = 0i32;
        for h in 0..H {
            let (s0, s1, s2, s3) = (st[0][h], st[1][h], st[2][h], st[3][h]);
            let sum = _mm256_add_epi64(s0, s3);
            let rot = _mm256_or_si256(_mm256_slli_epi64::<23>(sum), _mm256_srli_epi64::<41>(sum));
            let u = _mm256_add_epi64(rot, s0);
            let tt = _mm256_slli_epi64::<17>(s1);
            let s2 = _mm256_xor_si256(s2, s0);
            let s3 = _mm256_xor_si256(s3, s1);
            let s1 = _mm256_xor_si256(s1, s2);
            let s0 = _mm256_xor_si256(s0, s3);
            let s2 = _mm256_xor_si256(s2, tt);
            let s3 = _mm256_or_si256(_mm256_slli_epi64::<45>(s3), _mm256_srli_epi64::<19>(s3));
            st[0][h] = s0;
            st[1][h] = s1;
            st[2][h] = s2;
            st[3][h] = s3;
            let w = _mm256_sub_pd(
                _mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64::<12>(u), expo)),
                three,
            );
            let (xi, ratio) = layer_pairs(t, _mm256_and_si256(u, mask8));
            let slow = _mm256_cmp_pd::<_CMP_GE_OQ>(_mm256_and_pd(w, abs), ratio);
            bits |= _mm256_movemask_pd(slow) << (4 * h);
            _mm256_storeu_si256(r.as_mut_ptr().add(4 * h) as *mut __m256i, u);
            _mm256_storeu_pd(o.as_mut_ptr().add(4 * h), _mm256_mul_pd(w, xi));
        }
        *m = bits as u8;
    }
    for (k, w) in s.iter_mut().enumerate() {
        for h in 0..H {
            _mm256_storeu_si256(w.as_mut_ptr().add(4 * h) as *mut __m256i, st[k][h]);
        }
    }
}

/// The layer look-up of the vector passes for four lanes: (xᵢ, xᵢ₊₁/xᵢ) of the layers in
/// `layer` by four 16-byte loads of [`Tables::pair`], transposed (cheaper than two gathers on
/// this machine kind).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn layer_pairs(
    t: &Tables,
    layer: std::arch::x86_64::__m256i,
) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let lo = _mm256_castsi256_si128(layer);
    let hi = _mm256_extracti128_si256::<1>(layer);
    let p = t.pair.as_ptr() as *const f64;
    let ld = |k: i64| _mm_loadu_pd(p.add(2 * k as usize));
    let p0 = ld(_mm_cvtsi128_si64(lo));
    let p1 = ld(_mm_extract_epi64::<1>(lo));
    let p2 = ld(_mm_cvtsi128_si64(hi));
    let p3 = ld(_mm_extract_epi64::<1>(hi));
    (
        _mm256_set_m128d(_mm_unpacklo_pd(p2, p3), _mm_unpacklo_pd(p0, p1)),
        _mm256_set_m128d(_mm_unpackhi_pd(p2, p3), _mm_unpackhi_pd(p0, p1)),
    )
}

/// [`fast_pass`] in AVX-512 F: one register per state word (`LW` = 8), native 64-bit
/// rotates, the failed fast tests as a mask register. The same operations lane by lane, so
/// the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn fast_pass_avx512(
    s: &mut [[u64; LW]; 4],
    out: &mut [[f64; LW]],
    raw: &mut [[u64; LW]],
    reject: &mut [u8],
) {
    use std::arch::x86_64::*;
    const _: () = assert!(LW == 8);
    let t = tables();
    let mut st = [_mm512_setzero_si512(); 4];
    for (k, w) in s.iter().enumerate() {
        st[k] = _mm512_loadu_si512(w.as_ptr() as *const __m512i);
    }
    let mask8 = _mm512_set1_epi64(0xFF);
    let expo = _mm512_set1_epi64(0x4000_0000_0000_0000);
    let three = _mm512_set1_pd(3.0);
    for ((o, r), m) in out.iter_mut().zip(raw.iter_mut()).zip(reject.iter_mut()) {
        let [s0, s1, s2, s3] = st;
        let u = _mm512_add_epi64(_mm512_rol_epi64::<23>(_mm512_add_epi64(s0, s3)), s0);
        let tt = _mm512_slli_epi64::<17>(s1);
        let s2 = _mm512_xor_si512(s2, s0);
        let s3 = _mm512_xor_si512(s3, s1);
        let s1 = _mm512_xor_si512(s1, s2);
        let s0 = _mm512_xor_si512(s0, s3);
        let s2 = _mm512_xor_si512(s2, tt);
        let s3 = _mm512_rol_epi64::<45>(s3);
        st = [s0, s1, s2, s3];
        let w = _mm512_sub_pd(
            _mm512_castsi512_pd(_mm512_or_si512(_mm512_srli_epi64::<12>(u), expo)),
            three,
        );
        // the look-up by layer_pairs on each half (two gathers were 0.8× as fast here)
        let layer = _mm512_and_si512(u, mask8);
        let (x0, r0) = layer_pairs(t, _mm512_castsi512_si256(layer));
        let (x1, r1) = layer_pairs(t, _mm512_extracti64x4_epi64::<1>(layer));
        let xi = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(x0), x1);
        let ratio = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(r0), r1);
        *m = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(_mm512_abs_pd(w), ratio);
        _mm512_storeu_si512(r.as_mut_ptr() as *mut __m512i, u);
        _mm512_storeu_pd(o.as_mut_ptr(), _mm512_mul_pd(w, xi));
    }
    for (k, w) in s.iter_mut().enumerate() {
        _mm512_storeu_si512(w.as_mut_ptr() as *mut __m512i, st[k]);
    }
}

/// The vector pass: every lane's next draw u, its fast-path value (2U − 1)·xᵢ (replaced later
/// where the fast test fails), u itself, and the mask of lanes whose fast test failed.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
fn fast_pass(
    s: &mut [[u64; LW]; 4],
    out: &mut [[f64; LW]],
    raw: &mut [[u64; LW]],
    reject: &mut [u8],
) {
    let t = tables();
    for ((o, r), m) in out.iter_mut().zip(raw.iter_mut()).zip(reject.iter_mut()) {
        *m = 0;
        for j in 0..LW {
            let mut st = [s[0][j], s[1][j], s[2][j], s[3][j]];
            let u = next_scalar(&mut st);
            for w in 0..4 {
                s[w][j] = st[w];
            }
            r[j] = u;
            let (w, i) = (signed_unit(u), (u & 0xFF) as usize);
            o[j] = w * t.x[i];
            *m |= u8::from(w.abs() >= t.ratio[i]) << j;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn tables_close_at_the_top() {
        let t = tables();
        // the recurrence must land near 0 at the top layer (v and r consistent)
        assert!(t.x[255] > 0.0 && t.x[255] < 0.3, "x255 = {}", t.x[255]);
        assert!((t.x[1] - R).abs() == 0.0);
        for i in 0..LAYERS {
            assert!(t.x[i + 1] < t.x[i]);
        }
    }

    #[test]
    fn the_generator_is_xoshiro256plusplus() {
        let key = 0x1234_5678_9abc_def0;
        let st = seed_state(key);
        let mut bytes = [0u8; 32];
        for (c, v) in bytes.chunks_exact_mut(8).zip(st) {
            c.copy_from_slice(&v.to_le_bytes());
        }
        let mut reference = Xoshiro256PlusPlus::from_seed(bytes);
        let mut ours = ScalarNormal::new(key);
        for _ in 0..1000 {
            assert_eq!(reference.next_u64(), ours.next_u64());
        }
    }

    #[test]
    fn lanes_are_the_scalar_streams_bitwise() {
        let keys: [u64; LW] = std::array::from_fn(|j| 77 + 1000 * j as u64);
        let mut lanes = LaneNormals::new(&keys);
        let n = 20_000; // ~ 240 slow-path tries per lane, tails included
        let mut out = vec![[0.0; LW]; n];
        lanes.fill(&mut out[..n / 2]);
        lanes.fill(&mut out[n / 2..]);
        for (j, &k) in keys.iter().enumerate() {
            let mut r = ScalarNormal::new(k);
            for (m, o) in out.iter().enumerate() {
                assert_eq!(o[j].to_bits(), r.sample().to_bits(), "lane {j} draw {m}");
            }
        }
    }

    /// Moments and tail probabilities of 8 × 10⁶ draws against the normal law, each within
    /// 4.5 of its standard error (a false alarm once in ~10⁵ runs; the seeds are fixed).
    /// A wrong layer table, ratio, wedge or tail shows up here: e.g. dropping the tail
    /// (P(|x| > r) = 2.6e-4) moves that probability by > 100 SE.
    #[test]
    fn draws_follow_the_normal_law() {
        let keys: [u64; LW] = std::array::from_fn(|j| 5 + j as u64);
        let mut lanes = LaneNormals::new(&keys);
        let n = 1_000_000;
        let mut out = vec![[0.0; LW]; n];
        lanes.fill(&mut out);
        let m = (n * LW) as f64;
        let (mut s1, mut s2, mut s4, mut s6) = (0.0, 0.0, 0.0, 0.0);
        let thresholds = [1.0, 2.0, 3.0, R, 4.5];
        let mut tail = [0.0; 5];
        for o in &out {
            for &x in o {
                let x2 = x * x;
                s1 += x;
                s2 += x2;
                s4 += x2 * x2;
                s6 += x2 * x2 * x2;
                for (c, &th) in tail.iter_mut().zip(&thresholds) {
                    if x.abs() > th {
                        *c += 1.0;
                    }
                }
            }
        }
        // E x = 0 (var 1), E x² = 1 (var 2), E x⁴ = 3 (var 96), E x⁶ = 15 (var 10170)
        for (est, mean, var, name) in [
            (s1 / m, 0.0, 1.0, "E x"),
            (s2 / m, 1.0, 2.0, "E x^2"),
            (s4 / m, 3.0, 96.0, "E x^4"),
            (s6 / m, 15.0, 10170.0, "E x^6"),
        ] {
            let se = (var / m).sqrt();
            assert!((est - mean).abs() < 4.5 * se, "{name} = {est}, SE {se}");
        }
        for (c, &th) in tail.iter().zip(&thresholds) {
            let p = statrs::function::erf::erfc(th / std::f64::consts::SQRT_2);
            let est = c / m;
            let se = (p * (1.0 - p) / m).sqrt();
            assert!(
                (est - p).abs() < 4.5 * se,
                "P(|x| > {th}) = {est}, exact {p}, SE {se}"
            );
        }
    }
}
