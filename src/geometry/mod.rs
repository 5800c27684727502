//! Boundaries of any shape for the wall-bounded SPH (METHOD.md §4.6, §9.4).
//!
//! A boundary is a curve that separates fluid from solid. Every shape answers four questions
//! about a point `p` of the plane (no periodicity here: the caller passes the periodic image of
//! `p` that lies next to the boundary, see [`crate::sph::walls`]):
//!
//! * [`Shape::signed_distance`] `d(p)`: positive in the fluid, negative inside the solid, zero
//!   on the surface;
//! * [`Shape::normal`] `n(p)`: the unit outward normal of the surface at the nearest point,
//!   pointing into the fluid (`∇d` where it exists);
//! * [`Shape::nearest_point`] `q(p) = p − d(p) n(p)`: the closest point of the surface;
//! * [`Shape::velocity`] `v_w(q)`: the wall velocity at a surface point `q` (rigid translation
//!   along the wall for a plane, rigid rotation `ω e_z × (q − c)` for a circle);
//!
//! and, derived from them, [`Shape::mirror`] `p̃ = p − 2 d(p) n(p)`, the mirror image across
//! the surface along the local normal (the point at the same distance on the other side).
//!
//! **Why an enum, not a trait object.** The wall terms are evaluated inside the SPH pair loops
//! and the per-wall-particle fits; a closed `enum Shape` dispatches with a jump on a tag the
//! compiler can inline (no virtual call, no heap box), keeps `Shape` `Copy` and serialisable,
//! and lets a wall set be a plain `Vec<Shape>`. Adding a shape is one small file with the four
//! formulas plus one arm in each method below; the compiler lists every `match` to update.
//!
//! Shapes: [`Plane`] (a line `n·x = c` with a tangential velocity), [`Circle`] (centre,
//! radius, angular speed; solid inside).

pub mod circle;
pub mod plane;

pub use circle::{Circle, CircleLattice};
pub use plane::Plane;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A point or vector of the plane `(x, y)`.
pub type Vec2 = [f64; 2];

/// Errors of the geometry constructors: a parameter out of range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// A shape parameter is outside its admissible range.
    #[error("invalid boundary parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// What the admissible range is.
        reason: String,
    },
}

pub(crate) fn invalid(
    name: &'static str,
    value: impl std::fmt::Display,
    reason: &str,
) -> GeometryError {
    GeometryError::InvalidParameter {
        name,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// A boundary shape (see the module documentation for the questions it answers).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A straight wall.
    Plane(Plane),
    /// A circular solid (cylinder cross-section).
    Circle(Circle),
}

impl Shape {
    /// Signed distance `d(p)`, positive in the fluid.
    #[inline(always)]
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        match self {
            Shape::Plane(s) => s.signed_distance(p),
            Shape::Circle(s) => s.signed_distance(p),
        }
    }

    /// Unit normal at the nearest surface point, pointing into the fluid.
    #[inline(always)]
    pub fn normal(&self, p: Vec2) -> Vec2 {
        match self {
            Shape::Plane(s) => s.normal(),
            Shape::Circle(s) => s.normal(p),
        }
    }

    /// The nearest point of the surface.
    #[inline(always)]
    pub fn nearest_point(&self, p: Vec2) -> Vec2 {
        match self {
            Shape::Plane(s) => s.nearest_point(p),
            Shape::Circle(s) => s.nearest_point(p),
        }
    }

    /// The wall velocity at the surface point `q`.
    #[inline(always)]
    pub fn velocity(&self, q: Vec2) -> Vec2 {
        match self {
            Shape::Plane(s) => s.velocity(),
            Shape::Circle(s) => s.velocity(q),
        }
    }

    /// The wall velocity at the surface point nearest to `p`, `v_w(q(p))`.
    #[inline(always)]
    pub fn velocity_near(&self, p: Vec2) -> Vec2 {
        match self {
            Shape::Plane(s) => s.velocity(),
            Shape::Circle(s) => s.velocity(s.nearest_point(p)),
        }
    }

    /// Mirror image `p̃ = p − 2 d(p) n(p)` across the surface along the local normal.
    #[inline(always)]
    pub fn mirror(&self, p: Vec2) -> Vec2 {
        match self {
            Shape::Plane(s) => s.mirror(p),
            Shape::Circle(s) => s.mirror(p),
        }
    }

    /// The `x` coordinate the shape is anchored at in a strip periodic in `x` (the circle's
    /// centre), or `None` if the shape is invariant under translation in `x` (a horizontal
    /// plane). A caller in a periodic strip evaluates an anchored shape at the periodic image
    /// of a point nearest to this coordinate.
    #[inline(always)]
    pub fn anchor_x(&self) -> Option<f64> {
        match self {
            Shape::Plane(_) => None,
            Shape::Circle(s) => Some(s.centre[0]),
        }
    }

    /// True if the shape is invariant under translation in `x`, so that it can bound a strip
    /// periodic in `x` without an anchor (horizontal planes).
    pub fn is_x_invariant(&self) -> bool {
        match self {
            Shape::Plane(s) => s.normal()[0] == 0.0,
            Shape::Circle(_) => false,
        }
    }

    /// True if wall particles of this shape are carried along by their velocity (a plane
    /// translating along itself is mapped onto itself); false if they stay where they are
    /// while carrying the surface velocity (a circle rotating about its centre is mapped onto
    /// itself, its particles need not move; moving them on straight lines would spiral them
    /// out of the solid).
    pub fn particles_translate(&self) -> bool {
        matches!(self, Shape::Plane(_))
    }
}

impl From<Plane> for Shape {
    fn from(p: Plane) -> Self {
        Shape::Plane(p)
    }
}

impl From<Circle> for Shape {
    fn from(c: Circle) -> Self {
        Shape::Circle(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The derived mirror is `p − 2 d n` for both shapes, and `d(mirror) = −d`.
    #[test]
    fn mirror_is_reflection_along_normal() {
        let shapes = [
            Shape::from(Plane::new([0.3, -0.2], [1.0, 2.0], [-2.0, 1.0]).unwrap()),
            Shape::from(Circle::new([0.5, 0.25], 0.2, 3.0).unwrap()),
        ];
        for s in shapes {
            for p in [[0.6, 0.5], [0.4, 0.3], [0.5, 0.6]] {
                let d = s.signed_distance(p);
                let n = s.normal(p);
                let m = s.mirror(p);
                let want = [p[0] - 2.0 * d * n[0], p[1] - 2.0 * d * n[1]];
                assert!((m[0] - want[0]).abs() < 1e-14 && (m[1] - want[1]).abs() < 1e-14);
                assert!((s.signed_distance(m) + d).abs() < 1e-14, "{s:?} {p:?}");
                let q = s.nearest_point(p);
                assert!(s.signed_distance(q).abs() < 1e-14);
                // The velocity near p is the velocity at its nearest point.
                assert_eq!(s.velocity_near(p), s.velocity(q));
            }
        }
    }
}
