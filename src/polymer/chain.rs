//! Rouse-chain bookkeeping for a free-draining M-bead chain (M − 1 connectors).
//!
//! Connector SDE in λ_H time units, lengths in √(kT/H) (METHOD.md §2.1):
//!
//! d**Q**ᵢ = [κ̂·**Q**ᵢ − ¼ Σⱼ Aᵢⱼ **F**ⱼ] dt̂ + (1/√2) Σⱼ Bᵢⱼ d**W**ⱼ,  with B Bᵀ = A,
//!
//! where A is the Rouse matrix (Aᵢᵢ = 2, Aᵢ,ᵢ±₁ = −1). We use for B the lower-bidiagonal
//! Cholesky factor of A, Bᵢᵢ = √((i+1)/i), Bᵢ₊₁,ᵢ = −√(i/(i+1)) (1-based i). This gives
//! exactly the connector-noise covariance ⟨ΔBᵢΔBⱼᵀ⟩ = Aᵢⱼ Δt/2 · I of the bead-difference
//! form (METHOD.md §2.1, "noise facts") with M − 1 instead of M normal triples per chain.
//! For M = 2: A = [2], B = [√2], and dQ = [κ̂Q − ½F]dt̂ + dW, the Hulsen dumbbell (§2.1).

/// Static description of a chain: number of beads and the derived matrices.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Number of beads M ≥ 2.
    pub beads: usize,
    /// Diagonal of the Cholesky factor B (length M − 1).
    pub noise_diag: Vec<f64>,
    /// Sub-diagonal of B: `noise_sub[i]` multiplies the normal of connector i − 1 in row i
    /// (`noise_sub[0]` = 0).
    pub noise_sub: Vec<f64>,
}

impl Chain {
    /// A chain of `beads` ≥ 2 beads (validated by the scene layer).
    pub fn new(beads: usize) -> Self {
        let ns = beads - 1;
        let mut noise_diag = Vec::with_capacity(ns);
        let mut noise_sub = Vec::with_capacity(ns);
        for i in 1..=ns {
            let fi = i as f64;
            noise_diag.push(((fi + 1.0) / fi).sqrt());
            noise_sub.push(if i == 1 {
                0.0
            } else {
                -((fi - 1.0) / fi).sqrt()
            });
        }
        Chain {
            beads,
            noise_diag,
            noise_sub,
        }
    }

    /// Number of connectors M − 1.
    #[inline(always)]
    pub fn springs(&self) -> usize {
        self.beads - 1
    }

    /// The Rouse matrix A ((M−1)×(M−1), row-major).
    pub fn rouse_matrix(&self) -> Vec<Vec<f64>> {
        let ns = self.springs();
        let mut a = vec![vec![0.0; ns]; ns];
        for i in 0..ns {
            a[i][i] = 2.0;
            if i > 0 {
                a[i][i - 1] = -1.0;
            }
            if i + 1 < ns {
                a[i][i + 1] = -1.0;
            }
        }
        a
    }

    /// The noise matrix B (lower bidiagonal, B Bᵀ = A), row-major.
    pub fn noise_matrix(&self) -> Vec<Vec<f64>> {
        let ns = self.springs();
        let mut m = vec![vec![0.0; ns]; ns];
        for i in 0..ns {
            m[i][i] = self.noise_diag[i];
            if i > 0 {
                m[i][i - 1] = self.noise_sub[i];
            }
        }
        m
    }

    /// Gyration-tensor weights wᵢⱼ = min(i,j)(M − max(i,j))/M² (1-based), so that
    /// **G** = Σᵢⱼ wᵢⱼ **Q**ᵢ**Q**ⱼ (METHOD.md §5). Used only as an independent check of the
    /// O(M) bead-position route in `observables`.
    pub fn gyration_weight(&self, i: usize, j: usize) -> f64 {
        let m = self.beads as f64;
        let (i, j) = (i as f64 + 1.0, j as f64 + 1.0);
        i.min(j) * (m - i.max(j)) / (m * m)
    }

    /// Contour length L = (M − 1)√b for FENE springs with per-spring b (METHOD.md §5, §8.2).
    pub fn contour_length(&self, b: f64) -> f64 {
        self.springs() as f64 * b.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The noise factor reproduces the Rouse matrix: B·Bᵀ = A for M = 2…12 (entries O(1),
    /// sums of two products of square roots: round-off ≤ a few ulps, tolerance 1e-14).
    #[test]
    fn noise_factor_times_its_transpose_is_the_rouse_matrix() {
        for beads in 2..=12 {
            let ch = Chain::new(beads);
            let (a, bm) = (ch.rouse_matrix(), ch.noise_matrix());
            let ns = ch.springs();
            for i in 0..ns {
                for j in 0..ns {
                    let bbt: f64 = (0..ns).map(|k| bm[i][k] * bm[j][k]).sum();
                    assert!((bbt - a[i][j]).abs() < 1e-14, "M {beads} ({i},{j}): {bbt}");
                }
            }
        }
    }
}
