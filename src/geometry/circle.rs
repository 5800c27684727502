//! A circular solid (the cross-section of a cylinder), fluid outside: centre `c`, radius `R`,
//! angular speed `ω` (counter-clockwise positive; 0 for a cylinder at rest).
//!
//! With `r = |p − c|` and `e_r = (p − c)/r`:
//!
//! * signed distance `d(p) = r − R` (METHOD.md §9.4: `d_a = |x_a| − R` for a fluid particle,
//!   `d_B = R − |x_B|` the depth of a wall particle);
//! * normal `n(p) = e_r` (into the fluid); at the centre, where it is undefined, `(1, 0)`;
//! * nearest point `q(p) = c + R e_r`;
//! * mirror image `p̃ = p − 2 d n = c + (2R − r) e_r` (a reflection for `r < 2R`, i.e. within
//!   `R` of the surface, which is where wall particles and their kernel supports are);
//! * wall velocity at a surface point `q`: the rigid rotation `v_w = ω e_z × (q − c) =
//!   ω (−(q_y − c_y), q_x − c_x)`, of magnitude `ωR`, tangential.
//!
//! **Wall lattice** ([`Circle::lattice`], METHOD.md §9.4): rings of equal arc spacing fill the
//! solid to a depth of `layers` spacings below the surface. Ring `k = 0, 1, …` has radius
//! `r_k = R − (k + ½)Δx` and `n_k = round(2π r_k/Δx)` particles at angles
//! `θ_kj = 2π (j + ½ [k odd])/n_k` (odd rings staggered by half a spacing), each standing for
//! the area `A_k = π((R − kΔx)² − (R − (k+1)Δx)²)/n_k = 2π r_k Δx/n_k ≈ Δx²` of its share of the
//! ring's annulus (so the areas sum to the annulus exactly). Rings stop at the centre: a ring
//! with `r_k ≤ 0` is not made; a ring with `n_k ≤ 1` is replaced by one particle at the centre
//! standing for the disc left over.

use super::{invalid, GeometryError, Vec2};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A circular solid (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre `c`.
    pub centre: Vec2,
    /// Radius `R > 0`.
    pub radius: f64,
    /// Angular speed `ω` (counter-clockwise positive).
    pub omega: f64,
}

/// The wall particles of a circle: positions, the area each stands for, and its ring.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CircleLattice {
    /// Particle positions.
    pub points: Vec<Vec2>,
    /// Area per particle (`mass = ρ₀ × area`).
    pub areas: Vec<f64>,
    /// Ring index `k` of each particle.
    pub ring: Vec<usize>,
    /// Ring radii `r_k` (0 for a centre particle).
    pub ring_radius: Vec<f64>,
}

impl Circle {
    /// A circle of centre `centre`, radius `radius > 0` and angular speed `omega`.
    pub fn new(centre: Vec2, radius: f64, omega: f64) -> Result<Self, GeometryError> {
        if !(centre[0].is_finite() && centre[1].is_finite()) {
            return Err(invalid("centre", format!("{centre:?}"), "must be finite"));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(invalid("radius", radius, "must be positive and finite"));
        }
        if !omega.is_finite() {
            return Err(invalid("omega", omega, "must be finite"));
        }
        Ok(Circle {
            centre,
            radius,
            omega,
        })
    }

    /// `(p − c, |p − c|)`.
    #[inline(always)]
    fn offset(&self, p: Vec2) -> (Vec2, f64) {
        let d = [p[0] - self.centre[0], p[1] - self.centre[1]];
        (d, (d[0] * d[0] + d[1] * d[1]).sqrt())
    }

    /// Signed distance `|p − c| − R`.
    #[inline(always)]
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        self.offset(p).1 - self.radius
    }

    /// Unit normal `e_r` (`(1, 0)` at the centre).
    #[inline(always)]
    pub fn normal(&self, p: Vec2) -> Vec2 {
        let (d, r) = self.offset(p);
        if r > 0.0 {
            [d[0] / r, d[1] / r]
        } else {
            [1.0, 0.0]
        }
    }

    /// Nearest surface point `c + R e_r`.
    #[inline(always)]
    pub fn nearest_point(&self, p: Vec2) -> Vec2 {
        let n = self.normal(p);
        [
            self.centre[0] + self.radius * n[0],
            self.centre[1] + self.radius * n[1],
        ]
    }

    /// Rigid-rotation velocity `ω (−(q_y − c_y), q_x − c_x)` at the surface point `q`.
    #[inline(always)]
    pub fn velocity(&self, q: Vec2) -> Vec2 {
        [
            -self.omega * (q[1] - self.centre[1]),
            self.omega * (q[0] - self.centre[0]),
        ]
    }

    /// Mirror image `c + (2R − r) e_r`.
    #[inline(always)]
    pub fn mirror(&self, p: Vec2) -> Vec2 {
        let (_, r) = self.offset(p);
        let n = self.normal(p);
        let s = 2.0 * self.radius - r;
        [self.centre[0] + s * n[0], self.centre[1] + s * n[1]]
    }

    /// The ring lattice of spacing `dx` filling the solid `layers` spacings deep (see the
    /// module documentation). Fails if `dx` is not positive and finite or `layers` is 0.
    pub fn lattice(&self, dx: f64, layers: usize) -> Result<CircleLattice, GeometryError> {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(invalid("dx", dx, "must be positive and finite"));
        }
        if layers == 0 {
            return Err(invalid("layers", layers, "must be at least 1"));
        }
        let mut out = CircleLattice::default();
        for k in 0..layers {
            let r_out = self.radius - k as f64 * dx;
            if r_out <= 0.0 {
                break;
            }
            let r_in = (r_out - dx).max(0.0);
            let rk = self.radius - (k as f64 + 0.5) * dx;
            let nk = if rk > 0.0 {
                (2.0 * PI * rk / dx).round() as usize
            } else {
                0
            };
            let annulus = PI * (r_out * r_out - r_in * r_in);
            if nk <= 1 {
                // The disc left over: one particle at the centre.
                out.points.push(self.centre);
                out.areas.push(PI * r_out * r_out);
                out.ring.push(k);
                out.ring_radius.push(0.0);
                break;
            }
            let phase = if k % 2 == 1 { 0.5 } else { 0.0 };
            for j in 0..nk {
                let theta = 2.0 * PI * (j as f64 + phase) / nk as f64;
                out.points.push([
                    self.centre[0] + rk * theta.cos(),
                    self.centre[1] + rk * theta.sin(),
                ]);
                out.areas.push(annulus / nk as f64);
                out.ring.push(k);
                out.ring_radius.push(rk);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Exact values of `d`, `n`, `q`, the mirror and the rotation velocity at chosen points.
    #[test]
    fn circle_exact_values() {
        let c = Circle::new([1.0, 2.0], 0.5, 2.0).unwrap();
        // (1 + 0.6, 2 + 0.8): r = 1, e_r = (0.6, 0.8).
        let p = [1.6, 2.8];
        assert!(close(c.signed_distance(p), 0.5, 1e-15));
        let n = c.normal(p);
        assert!(close(n[0], 0.6, 1e-15) && close(n[1], 0.8, 1e-15));
        let q = c.nearest_point(p);
        assert!(close(q[0], 1.3, 1e-15) && close(q[1], 2.4, 1e-15));
        // Mirror at r = 2R − 1 = 0: the centre.
        let m = c.mirror(p);
        assert!(close(m[0], 1.0, 1e-15) && close(m[1], 2.0, 1e-15));
        // Inside: r = 0.25 → d = −0.25, mirror at r = 0.75.
        let pi = [1.0, 2.25];
        assert_eq!(c.signed_distance(pi), -0.25);
        assert_eq!(c.normal(pi), [0.0, 1.0]);
        assert_eq!(c.mirror(pi), [1.0, 2.75]);
        assert_eq!(c.nearest_point(pi), [1.0, 2.5]);
        // v = ω e_z × (q − c) = 2 (−0.4, 0.3).
        let v = c.velocity(q);
        assert!(close(v[0], -0.8, 1e-15) && close(v[1], 0.6, 1e-15));
        // At rest: zero velocity everywhere.
        let still = Circle::new([0.0, 0.0], 1.0, 0.0).unwrap();
        assert_eq!(still.velocity([0.0, 1.0]), [-0.0, 0.0]);
        // The centre: d = −R, the conventional normal (1, 0).
        assert_eq!(c.signed_distance(c.centre), -0.5);
        assert_eq!(c.normal(c.centre), [1.0, 0.0]);
    }

    #[test]
    fn invalid_circles_rejected() {
        assert!(Circle::new([0.0, 0.0], 0.0, 0.0).is_err());
        assert!(Circle::new([0.0, 0.0], -1.0, 0.0).is_err());
        assert!(Circle::new([f64::NAN, 0.0], 1.0, 0.0).is_err());
        assert!(Circle::new([0.0, 0.0], 1.0, f64::INFINITY).is_err());
        let c = Circle::new([0.0, 0.0], 1.0, 0.0).unwrap();
        assert!(c.lattice(0.0, 3).is_err());
        assert!(c.lattice(0.1, 0).is_err());
    }

    /// The ring lattice: particle count within `layers/2` of the annulus area over `Δx²`, the
    /// areas summing to the annulus, every particle inside the solid and within the support
    /// depth, equal chords on every ring, and the ring radii `R − (k + ½)Δx`.
    #[test]
    fn ring_lattice_properties() {
        for (radius, dx, layers) in [(0.5, 0.05, 3), (1.0, 0.02, 4), (0.2, 0.0125, 3)] {
            let c = Circle::new([0.3, -0.1], radius, 0.0).unwrap();
            let lat = c.lattice(dx, layers).unwrap();
            let r_in = radius - layers as f64 * dx;
            let area = PI * (radius * radius - r_in * r_in);
            let n = lat.points.len() as f64;
            assert!(
                (n - area / (dx * dx)).abs() <= 0.5 * layers as f64,
                "count {n} vs {}",
                area / (dx * dx)
            );
            let sum: f64 = lat.areas.iter().sum();
            assert!(close(sum, area, 1e-12 * area), "{sum} vs {area}");
            for (i, &p) in lat.points.iter().enumerate() {
                let d = c.signed_distance(p);
                assert!(
                    d < 0.0 && d > -(layers as f64) * dx,
                    "particle {i}: d = {d}"
                );
                let k = lat.ring[i];
                assert!(close(
                    lat.ring_radius[i],
                    radius - (k as f64 + 0.5) * dx,
                    1e-15
                ));
                assert!(close(d, -(k as f64 + 0.5) * dx, 1e-14));
                // Each particle stands for about Δx² (within the rounding of n_k).
                assert!((lat.areas[i] / (dx * dx) - 1.0).abs() < 0.1);
            }
            for k in 0..layers {
                let ring: Vec<Vec2> = (0..lat.points.len())
                    .filter(|&i| lat.ring[i] == k)
                    .map(|i| lat.points[i])
                    .collect();
                let m = ring.len();
                let rk = radius - (k as f64 + 0.5) * dx;
                assert_eq!(m, (2.0 * PI * rk / dx).round() as usize);
                let chord = 2.0 * rk * (PI / m as f64).sin();
                for j in 0..m {
                    let (a, b) = (ring[j], ring[(j + 1) % m]);
                    let s = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                    assert!(close(s, chord, 1e-12), "ring {k}: {s} vs {chord}");
                }
                // Arc spacing within rounding of Δx.
                assert!((2.0 * PI * rk / m as f64 - dx).abs() <= 0.5 * dx / m as f64 + 1e-15);
            }
        }
    }

    /// A support deeper than the radius fills the disc and ends with a centre particle.
    #[test]
    fn small_circle_filled_to_the_centre() {
        let c = Circle::new([0.0, 0.0], 0.1, 0.0).unwrap();
        let lat = c.lattice(0.04, 4).unwrap();
        assert_eq!(*lat.points.last().unwrap(), [0.0, 0.0]);
        let sum: f64 = lat.areas.iter().sum();
        assert!(close(sum, PI * 0.01, 1e-14));
        assert!(lat.points.iter().all(|&p| c.signed_distance(p) < 0.0));
    }
}
