//! Lines in Plücker coordinates (source §1.8 and §2.6).
//!
//! This file provides [`Line`] (f32) and [`DLine`] (f64), generated from one macro body:
//! - construction from a point and a direction, through two points, and from Plücker
//!   coordinates, each with a `try_` form that returns `None` for a zero or non-finite
//!   direction;
//! - the unit direction, the moment `point × direction`, and the point closest to the origin
//!   (the source's `dualquat_getRad`);
//! - the dual angle `θ + ε d` between two lines (source §1.8), the distance between them, the
//!   closest points on each and their common perpendicular, with parallel and intersecting lines
//!   handled as the source describes.

use crate::algebra::dual::Dual;
use crate::algebra::dual_vec::{DDualVec3, DualVec3};
use core::borrow::Borrow;
use glam::{DVec3, Vec3};

macro_rules! impl_line {
    ($name:ident, $vec:ident, $t:ident, $dvec:ident, $parallel_eps:expr, $plucker:literal) => {
        /// A directed line in Plücker coordinates: a unit `direction` and its `moment`
        /// `point × direction` about the origin (source §2.6).
        ///
        /// The fields are private so the direction stays a unit vector; the moment is always
        /// perpendicular to it. With the `serde` feature it (de)serialises as
        /// `{ direction, moment }`, read back through [`try_from_plucker`](Self::try_from_plucker)
        /// (a zero or non-finite direction is an error).
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(try_from = $plucker))]
        pub struct $name {
            direction: $vec,
            moment: $vec,
        }

        impl $name {
            /// The X axis through the origin.
            pub const X_AXIS: Self = Self {
                direction: $vec::X,
                moment: $vec::ZERO,
            };
            /// The Y axis through the origin.
            pub const Y_AXIS: Self = Self {
                direction: $vec::Y,
                moment: $vec::ZERO,
            };
            /// The Z axis through the origin.
            pub const Z_AXIS: Self = Self {
                direction: $vec::Z,
                moment: $vec::ZERO,
            };

            /// Sines of the angle between two lines below this count as parallel.
            pub const PARALLEL_EPSILON: $t = $parallel_eps;

            /// The line through `point` along `direction` (normalised here).
            ///
            /// # Panics
            /// In debug builds, if `direction` is zero or not finite. In release builds such a
            /// direction gives a line with NaN components; use
            /// [`try_from_point_direction`](Self::try_from_point_direction) to get `None`.
            ///
            /// ```
            /// # use dualquat::DLine;
            /// # use glam::DVec3;
            /// let l = DLine::from_point_direction(DVec3::new(0.0, 2.0, 0.0), DVec3::new(3.0, 0.0, 0.0));
            /// assert_eq!(l.direction(), DVec3::X);
            /// assert_eq!(l.moment(), DVec3::new(0.0, 0.0, -2.0));
            /// ```
            #[inline]
            #[must_use]
            pub fn from_point_direction(point: $vec, direction: $vec) -> Self {
                let n = direction.normalize_or($vec::splat($t::NAN));
                debug_assert!(
                    n.is_finite(),
                    "Line direction must be non-zero and finite, got {direction:?}"
                );
                Self {
                    direction: n,
                    moment: point.cross(n),
                }
            }

            /// The line through `point` along `direction`, or `None` when `direction` is zero
            /// or either argument is not finite.
            #[inline]
            #[must_use]
            pub fn try_from_point_direction(point: $vec, direction: $vec) -> Option<Self> {
                let n = direction.try_normalize()?;
                let moment = point.cross(n);
                moment.is_finite().then_some(Self {
                    direction: n,
                    moment,
                })
            }

            /// The line through `a` and then `b`, directed from `a` to `b`.
            ///
            /// # Panics
            /// In debug builds, if the points coincide or are not finite (release builds give
            /// NaN components); see [`try_through`](Self::try_through).
            #[inline]
            #[must_use]
            pub fn through(a: $vec, b: $vec) -> Self {
                Self::from_point_direction(a, b - a)
            }

            /// The line through `a` and `b`, or `None` when they coincide or are not finite.
            #[inline]
            #[must_use]
            pub fn try_through(a: $vec, b: $vec) -> Option<Self> {
                Self::try_from_point_direction(a, b - a)
            }

            /// The line with Plücker coordinates `(direction, moment)`; both are divided by
            /// `|direction|`. The moment's component along the direction (which no line has) is
            /// removed: for a helical twist `(ω, v)`, whose `v` has the pitch part `h ω`, that
            /// part is lost; keep the twist as a [`Twist`](crate::Twist) /
            /// [`DTwist`](crate::DTwist) (its [`axis`](crate::DTwist::axis) is this line and
            /// its [`pitch`](crate::DTwist::pitch) the rest).
            ///
            /// # Panics
            /// In debug builds, if `direction` is zero or not finite; see
            /// [`try_from_plucker`](Self::try_from_plucker).
            #[inline]
            #[must_use]
            pub fn from_plucker(direction: $vec, moment: $vec) -> Self {
                let len = direction.length();
                debug_assert!(
                    len > 0.0 && len.is_finite(),
                    "Line direction must be non-zero and finite, got {direction:?}"
                );
                let len = if len > 0.0 { len } else { $t::NAN };
                let n = direction / len;
                let m = moment / len;
                Self {
                    direction: n,
                    moment: m - n * n.dot(m),
                }
            }

            /// [`from_plucker`](Self::from_plucker), or `None` for a zero or non-finite input.
            #[inline]
            #[must_use]
            pub fn try_from_plucker(direction: $vec, moment: $vec) -> Option<Self> {
                let len = direction.length();
                if !(len > 0.0 && len.is_finite() && moment.is_finite()) {
                    return None;
                }
                Some(Self::from_plucker(direction, moment))
            }

            /// A line from a direction that is already a unit vector and its moment, as
            /// computed by a rigid motion (no renormalisation).
            #[inline]
            pub(crate) fn from_unit_plucker(direction: $vec, moment: $vec) -> Self {
                Self { direction, moment }
            }

            /// The line `v + ε w` of a dual vector (bivector), or `None` for a zero real part.
            #[inline]
            #[must_use]
            pub fn try_from_dual_vec(v: $dvec) -> Option<Self> {
                Self::try_from_plucker(v.real, v.dual)
            }

            /// The unit direction.
            #[inline]
            #[must_use]
            pub fn direction(&self) -> $vec {
                self.direction
            }

            /// The moment `point × direction` of the line about the origin.
            #[inline]
            #[must_use]
            pub fn moment(&self) -> $vec {
                self.moment
            }

            /// The dual vector `direction + ε moment` (source §2.6).
            #[inline]
            #[must_use]
            pub fn to_dual_vec(&self) -> $dvec {
                $dvec::new(self.direction, self.moment)
            }

            /// The point of the line closest to the origin, `direction × moment` (the source's
            /// `dualquat_getRad`, with a unit direction).
            #[inline]
            #[must_use]
            pub fn closest_point_to_origin(&self) -> $vec {
                self.direction.cross(self.moment)
            }

            /// The point `closest_point_to_origin() + s · direction()`.
            #[inline]
            #[must_use]
            pub fn point_at(&self, s: $t) -> $vec {
                self.closest_point_to_origin() + self.direction * s
            }

            /// The distance from `p` to the line, `|p × direction − moment|`.
            #[inline]
            #[must_use]
            pub fn distance_to_point(&self, p: $vec) -> $t {
                (p.cross(self.direction) - self.moment).length()
            }

            /// The same line with the opposite direction.
            #[inline]
            #[must_use]
            pub fn reversed(&self) -> Self {
                Self {
                    direction: -self.direction,
                    moment: -self.moment,
                }
            }

            /// `true` when direction and moment are finite.
            #[inline]
            #[must_use]
            pub fn is_finite(&self) -> bool {
                self.direction.is_finite() && self.moment.is_finite()
            }

            /// The dual angle `θ + ε d` from `self` to `other` (source §1.8), defined by
            /// `cos(θ + ε d) = dual dot of the two lines`, θ in `[0, π]`:
            /// - skew lines: θ is the angle between the directions and `d` the signed distance
            ///   from `self` to `other` measured along `direction₁ × direction₂`;
            /// - intersecting lines: `d = 0`;
            /// - parallel (or antiparallel) lines: θ = 0 (or π) and `d` is the (non-negative)
            ///   perpendicular distance between them.
            ///
            /// ```
            /// # use dualquat::DLine;
            /// # use glam::DVec3;
            /// let a = DLine::from_point_direction(DVec3::ZERO, DVec3::X);
            /// let b = DLine::from_point_direction(DVec3::new(0.0, 0.0, 2.0), DVec3::Y);
            /// let d = a.dual_angle(&b);
            /// assert!((d.real - core::f64::consts::FRAC_PI_2).abs() < 1e-12);
            /// assert!((d.dual - 2.0).abs() < 1e-12);
            /// ```
            #[inline]
            #[must_use]
            pub fn dual_angle(&self, other: impl Borrow<Self>) -> Dual<$t> {
                let other: &Self = other.borrow();
                let c = self.direction.cross(other.direction);
                let s = c.length();
                let cos = self.direction.dot(other.direction);
                let theta = s.atan2(cos);
                if s > Self::PARALLEL_EPSILON {
                    let dual_dot =
                        self.direction.dot(other.moment) + self.moment.dot(other.direction);
                    Dual::new(theta, -dual_dot / s)
                } else {
                    Dual::new(theta, self.parallel_distance(other))
                }
            }

            /// The distance between the two lines (`|dual_angle(other).dual|`).
            #[inline]
            #[must_use]
            pub fn distance(&self, other: impl Borrow<Self>) -> $t {
                let other: &Self = other.borrow();
                self.dual_angle(other).dual.abs()
            }

            /// Perpendicular distance between two (near-)parallel lines.
            #[inline]
            fn parallel_distance(&self, other: impl Borrow<Self>) -> $t {
                let other: &Self = other.borrow();
                let w = other.closest_point_to_origin() - self.closest_point_to_origin();
                w.cross(self.direction).length()
            }

            /// The points `(p₁ on self, p₂ on other)` closest to each other, or `None` when the
            /// lines are parallel (every point of one is then equally close to the other).
            /// For intersecting lines both are the intersection.
            #[inline]
            #[must_use]
            pub fn closest_points(&self, other: impl Borrow<Self>) -> Option<($vec, $vec)> {
                let other: &Self = other.borrow();
                let c = self.direction.cross(other.direction);
                let c2 = c.length_squared();
                if c2.is_nan() || c2.sqrt() <= Self::PARALLEL_EPSILON {
                    return None;
                }
                let a1 = self.closest_point_to_origin();
                let a2 = other.closest_point_to_origin();
                let w = a1 - a2;
                let b = self.direction.dot(other.direction);
                let d = self.direction.dot(w);
                let e = other.direction.dot(w);
                let s1 = (b * e - d) / c2;
                let s2 = (e - b * d) / c2;
                Some((a1 + self.direction * s1, a2 + other.direction * s2))
            }

            /// The common perpendicular: the line through the closest points, directed along
            /// `direction₁ × direction₂`; `None` for parallel lines.
            #[inline]
            #[must_use]
            pub fn common_perpendicular(&self, other: impl Borrow<Self>) -> Option<Self> {
                let other: &Self = other.borrow();
                let (p1, _) = self.closest_points(other)?;
                Self::try_from_point_direction(p1, self.direction.cross(other.direction))
            }
        }
    };
}

/// The serialised form of a line, read back through `try_from_plucker`.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct PluckerFields<V> {
    direction: V,
    moment: V,
}

#[cfg(feature = "serde")]
macro_rules! impl_line_serde {
    ($name:ident, $vec:ident) => {
        impl TryFrom<PluckerFields<$vec>> for $name {
            type Error = &'static str;
            fn try_from(f: PluckerFields<$vec>) -> Result<Self, Self::Error> {
                Self::try_from_plucker(f.direction, f.moment)
                    .ok_or("a line needs a non-zero, finite direction and a finite moment")
            }
        }
    };
}
#[cfg(feature = "serde")]
impl_line_serde!(Line, Vec3);
#[cfg(feature = "serde")]
impl_line_serde!(DLine, DVec3);

impl_line!(Line, Vec3, f32, DualVec3, 1e-5, "PluckerFields<Vec3>");
impl_line!(DLine, DVec3, f64, DDualVec3, 1e-10, "PluckerFields<DVec3>");
