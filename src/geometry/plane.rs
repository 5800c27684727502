//! A straight wall: the line `n·x = c` with the fluid on the side `n·x > c`.
//!
//! * signed distance `d(p) = n·p − c` (evaluated as `n_x p_x + n_y p_y − c`);
//! * normal `n` (unit, into the fluid), the same everywhere;
//! * nearest point `q(p) = p − d(p) n`;
//! * mirror image `p̃ = p − 2 d(p) n`;
//! * wall velocity `v_w`, a constant vector along the wall (`v_w·n = 0`): a rigid translation
//!   of the line along itself, e.g. the Couette lid `v_w = (U, 0)`.
//!
//! **Horizontal planes** (`n = (0, ±1)`, the walls of the periodic channel) are evaluated with
//! the operations of the original plane-channel code, so that the channel results are
//! bit-identical: with `n_x = 0` the term `n_x p_x` is a signed zero and `d = n_y y − c` is
//! `y − y_w` (bottom, `n_y = 1`, `c = y_w`) or `y_w − y` (top, `n_y = −1`, `c = −y_w`) to the
//! last bit; the nearest point is `(x, y_w)` and the mirror `(x, 2 y_w − y)`, exactly, with
//! `y_w = c n_y`.

use super::{invalid, GeometryError, Vec2};
use serde::{Deserialize, Serialize};

/// A straight wall (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    normal: Vec2,
    offset: f64,
    velocity: Vec2,
}

impl Plane {
    /// The line through `point` with normal direction `normal` (normalised here; it points
    /// into the fluid) and wall velocity `velocity`, which must be tangential
    /// (`|v·n| ≤ 10⁻¹² |v|`).
    pub fn new(point: Vec2, normal: Vec2, velocity: Vec2) -> Result<Self, GeometryError> {
        let finite = |v: Vec2| v[0].is_finite() && v[1].is_finite();
        if !finite(point) {
            return Err(invalid("point", format!("{point:?}"), "must be finite"));
        }
        let len = normal[0].hypot(normal[1]);
        if !(len.is_finite() && len > 0.0) {
            return Err(invalid(
                "normal",
                format!("{normal:?}"),
                "must be finite and non-zero",
            ));
        }
        let n = [normal[0] / len, normal[1] / len];
        if !finite(velocity) {
            return Err(invalid(
                "velocity",
                format!("{velocity:?}"),
                "must be finite",
            ));
        }
        let vn = velocity[0] * n[0] + velocity[1] * n[1];
        if vn.abs() > 1e-12 * velocity[0].hypot(velocity[1]) {
            return Err(invalid(
                "velocity",
                format!("{velocity:?}"),
                "a plane wall can only move along itself (v·n = 0)",
            ));
        }
        Ok(Plane {
            normal: n,
            offset: n[0] * point[0] + n[1] * point[1],
            velocity,
        })
    }

    /// The horizontal line `y = y_w`, with the fluid above it (`fluid_above`, normal `(0, 1)`)
    /// or below it (normal `(0, −1)`), moving at `speed` in `x`.
    pub fn horizontal(y_w: f64, fluid_above: bool, speed: f64) -> Result<Self, GeometryError> {
        let ny = if fluid_above { 1.0 } else { -1.0 };
        Plane::new([0.0, y_w], [0.0, ny], [speed, 0.0])
    }

    /// Unit normal (into the fluid).
    #[inline(always)]
    pub fn normal(&self) -> Vec2 {
        self.normal
    }

    /// The constant `c` of the line `n·x = c`.
    #[inline(always)]
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The wall velocity (the same at every point of the line).
    #[inline(always)]
    pub fn velocity(&self) -> Vec2 {
        self.velocity
    }

    /// The same line moving with `velocity` instead (must be tangential).
    pub fn with_velocity(&self, velocity: Vec2) -> Result<Self, GeometryError> {
        let point = [self.normal[0] * self.offset, self.normal[1] * self.offset];
        let mut p = Plane::new(point, self.normal, velocity)?;
        // Keep the exact line (the point reconstruction may round).
        p.offset = self.offset;
        Ok(p)
    }

    /// `y_w` of a horizontal line (`None` otherwise).
    pub fn line_y(&self) -> Option<f64> {
        (self.normal[0] == 0.0).then_some(self.offset * self.normal[1])
    }

    /// Signed distance `d(p) = n_x p_x + n_y p_y − c`.
    #[inline(always)]
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        self.normal[0] * p[0] + self.normal[1] * p[1] - self.offset
    }

    /// Nearest point `p − d(p) n`; `(x, y_w)` exactly for a horizontal line.
    #[inline(always)]
    pub fn nearest_point(&self, p: Vec2) -> Vec2 {
        if self.normal[0] == 0.0 {
            [p[0], self.offset * self.normal[1]]
        } else {
            let d = self.signed_distance(p);
            [p[0] - d * self.normal[0], p[1] - d * self.normal[1]]
        }
    }

    /// Mirror image `p − 2 d(p) n`; `(x, 2 y_w − y)` exactly for a horizontal line.
    #[inline(always)]
    pub fn mirror(&self, p: Vec2) -> Vec2 {
        if self.normal[0] == 0.0 {
            [p[0], 2.0 * (self.offset * self.normal[1]) - p[1]]
        } else {
            let d2 = 2.0 * self.signed_distance(p);
            [p[0] - d2 * self.normal[0], p[1] - d2 * self.normal[1]]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Horizontal walls: exact distances, normals, nearest points, mirrors and velocities, with
    /// the channel formulas bit for bit.
    #[test]
    fn horizontal_planes_exact() {
        let bottom = Plane::horizontal(0.0, true, 0.0).unwrap();
        let top = Plane::horizontal(1.0, false, 1.0).unwrap();
        assert_eq!(bottom.normal(), [0.0, 1.0]);
        assert_eq!(top.normal(), [0.0, -1.0]);
        assert_eq!(top.velocity(), [1.0, 0.0]);
        assert_eq!(bottom.line_y(), Some(0.0));
        assert_eq!(top.line_y(), Some(1.0));
        for &(x, y) in &[(0.3, 0.0125), (0.7, 0.9875), (0.1, -0.0375), (0.2, 1.0625)] {
            assert_eq!(
                bottom.signed_distance([x, y]).to_bits(),
                (y - 0.0).to_bits()
            );
            assert_eq!(top.signed_distance([x, y]), 1.0 - y);
            assert_eq!(-top.signed_distance([x, y]), y - 1.0);
            assert_eq!(bottom.nearest_point([x, y]), [x, 0.0]);
            assert_eq!(top.nearest_point([x, y]), [x, 1.0]);
            assert_eq!(bottom.mirror([x, y]), [x, 2.0 * 0.0 - y]);
            assert_eq!(top.mirror([x, y]), [x, 2.0 * 1.0 - y]);
        }
    }

    /// A tilted line: `d`, `n`, `q` and the velocity take their exact values.
    #[test]
    fn tilted_plane_exact_values() {
        // The line x + y = 1 (through (1, 0)), fluid on the side x + y > 1.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let p = Plane::new([1.0, 0.0], [2.0, 2.0], [-0.5, 0.5]).unwrap();
        assert!((p.normal()[0] - s).abs() < 1e-15 && (p.normal()[1] - s).abs() < 1e-15);
        assert!((p.signed_distance([1.0, 1.0]) - s).abs() < 1e-15);
        assert!((p.signed_distance([0.0, 0.0]) + s).abs() < 1e-15);
        let q = p.nearest_point([1.0, 1.0]);
        assert!((q[0] - 0.5).abs() < 1e-15 && (q[1] - 0.5).abs() < 1e-15);
        let m = p.mirror([1.0, 1.0]);
        assert!(m[0].abs() < 1e-15 && m[1].abs() < 1e-15);
        assert_eq!(p.velocity(), [-0.5, 0.5]);
        assert_eq!(p.line_y(), None);
    }

    /// Non-tangential velocities and degenerate normals are rejected.
    #[test]
    fn invalid_planes_rejected() {
        assert!(Plane::new([0.0, 0.0], [0.0, 1.0], [0.0, 1.0]).is_err());
        assert!(Plane::new([0.0, 0.0], [0.0, 0.0], [1.0, 0.0]).is_err());
        assert!(Plane::new([f64::NAN, 0.0], [0.0, 1.0], [1.0, 0.0]).is_err());
        assert!(Plane::horizontal(0.0, true, f64::INFINITY).is_err());
        let top = Plane::horizontal(1.0, false, 1.0).unwrap();
        let still = top.with_velocity([0.0, 0.0]).unwrap();
        assert_eq!(still.offset(), top.offset());
        assert_eq!(still.velocity(), [0.0, 0.0]);
    }
}
