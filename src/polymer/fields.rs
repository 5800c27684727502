//! Configuration-field storage: `points × fields` chains of `M − 1` connectors each,
//! as structure-of-arrays (one array per Cartesian component).
//!
//! Index of connector `i` of field `k` at point `p`: `(p·N_f + k)·(M−1) + i`, so one chain's
//! connectors are contiguous in each component array (the Gauss–Seidel sweep walks them).
//! All three components are kept even in planar flows (METHOD.md §2.2 rule 5).

use rand_distr::{Beta, Distribution, StandardNormal};

use super::chain::Chain;
use super::noise::{stream, Purpose};
use super::spring::Spring;

/// Connector vectors of every chain at every material point (serialisable: the checkpoints
/// store them whole).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConfigFields {
    /// Number of material points (SPH particles; 1 for a homogeneous flow).
    pub points: usize,
    /// Number of configuration fields N_f per point.
    pub fields: usize,
    /// Connectors per chain, M − 1.
    pub springs: usize,
    /// x components.
    pub qx: Vec<f64>,
    /// y components.
    pub qy: Vec<f64>,
    /// z components.
    pub qz: Vec<f64>,
}

impl ConfigFields {
    /// Values per point (`fields × springs`).
    #[inline(always)]
    pub fn per_point(&self) -> usize {
        self.fields * self.springs
    }

    /// Fields sampled exactly from the equilibrium distribution (METHOD.md §2.2 rule 6):
    /// Hookean **Q** ~ N(0, I); FENE Q²/b ~ Beta(3/2, b/2 + 1) with a uniform direction.
    /// Springs of a free-draining chain are independent at equilibrium. Each field is
    /// drawn from its own keyed stream and the same fields are copied to every point
    /// (METHOD.md §2.2 rule 3), so all points start identical.
    pub fn equilibrium(
        points: usize,
        fields: usize,
        chain: &Chain,
        spring: &Spring,
        seed: u64,
    ) -> Self {
        let ns = chain.springs();
        let per = fields * ns;
        let mut qx = vec![0.0; per];
        let mut qy = vec![0.0; per];
        let mut qz = vec![0.0; per];
        let beta = match *spring {
            Spring::Fene { b } => {
                Some(Beta::new(1.5, 0.5 * b + 1.0).expect("b > 0 validated by the scene"))
            }
            Spring::Hookean => None,
        };
        for k in 0..fields {
            let mut rng = stream(seed, Purpose::Initial, 0, k as u64);
            for i in 0..ns {
                let n: [f64; 3] = [
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                ];
                let v = match (spring, &beta) {
                    (Spring::Fene { b }, Some(beta)) => {
                        let u: f64 = beta.sample(&mut rng);
                        let q = (u * b).sqrt();
                        let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
                        [q * n[0] / nn, q * n[1] / nn, q * n[2] / nn]
                    }
                    _ => n,
                };
                let idx = k * ns + i;
                qx[idx] = v[0];
                qy[idx] = v[1];
                qz[idx] = v[2];
            }
        }
        let rep = |v: Vec<f64>| {
            let mut out = Vec::with_capacity(points * per);
            for _ in 0..points {
                out.extend_from_slice(&v);
            }
            out
        };
        ConfigFields {
            points,
            fields,
            springs: ns,
            qx: rep(qx),
            qy: rep(qy),
            qz: rep(qz),
        }
    }

    /// Connector `i` of field `k` at point `p`.
    #[inline(always)]
    pub fn get(&self, p: usize, k: usize, i: usize) -> [f64; 3] {
        let idx = (p * self.fields + k) * self.springs + i;
        [self.qx[idx], self.qy[idx], self.qz[idx]]
    }

    /// Slices of point `p` (x, y, z components), `fields × springs` each.
    pub fn point(&self, p: usize) -> (&[f64], &[f64], &[f64]) {
        let per = self.per_point();
        let r = p * per..(p + 1) * per;
        (&self.qx[r.clone()], &self.qy[r.clone()], &self.qz[r])
    }

    /// Copy point `src`'s fields onto point `dst`.
    pub fn copy_point(&mut self, src: usize, dst: usize) {
        let per = self.per_point();
        for arr in [&mut self.qx, &mut self.qy, &mut self.qz] {
            arr.copy_within(src * per..(src + 1) * per, dst * per);
        }
    }
}
