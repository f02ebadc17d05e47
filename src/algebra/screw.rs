//! Screw displacements: a dual angle `θ + ε d` about a line (source §1.8, §2.6, §4.7.3-4.7.6).
//!
//! This file provides [`Screw`] (f32) and [`DScrew`] (f64) from one macro body, their
//! [`pitch`](DScrew::pitch), and the conversions to and from dual quaternions
//! (`from_screw`, the source's `dualquat_screw`; `to_screw`, with `try_to_screw`).

use crate::algebra::dual::Dual;
use crate::algebra::dual_quat::{DDualQuat, DualQuat};
use crate::algebra::line::{DLine, Line};
use core::borrow::Borrow;
use glam::{DQuat, DVec3, Quat, Vec3};

macro_rules! impl_screw {
    ($screw:ident, $dq:ident, $line:ident, $quat:ident, $vec:ident, $t:ident) => {
        /// A screw displacement: a rotation by `angle.real` about `axis` and a translation by
        /// `angle.dual` along it (source §1.8, §2.6).
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        pub struct $screw {
            /// The screw axis (unit direction, moment).
            pub axis: $line,
            /// The dual angle `θ + ε d`: rotation θ about the axis, translation d along it.
            pub angle: Dual<$t>,
        }

        impl $screw {
            /// The screw of `angle` about `axis`.
            #[inline]
            #[must_use]
            pub const fn new(axis: $line, angle: Dual<$t>) -> Self {
                Self { axis, angle }
            }

            /// The screw of `angle` about the axis through `point` along `direction`
            /// (normalised here), with `pitch` (translation per radian): the dual angle
            /// `θ + ε pitch θ`. An infinite pitch is a pure translation by `angle` along
            /// `direction` (`0 + ε ±angle`, the sign of the pitch), as a prismatic
            /// [`Twist::prismatic`](crate::Twist::prismatic) axis takes its joint value.
            ///
            /// # Panics
            /// In debug builds, if `direction` is zero or not finite (see
            /// [`Line::from_point_direction`](crate::Line::from_point_direction)).
            ///
            /// ```
            /// # use dualquat::{DDualQuat, DScrew};
            /// # use glam::DVec3;
            /// // Half a turn about z through (1, 0, 0), pitch 0.5: the origin goes to (2, 0, π/2).
            /// let s = DScrew::from_point_direction_pitch(DVec3::X, DVec3::Z, core::f64::consts::PI, 0.5);
            /// let p = DDualQuat::from_screw(s).transform_point3(DVec3::ZERO);
            /// assert!(p.abs_diff_eq(DVec3::new(2.0, 0.0, core::f64::consts::FRAC_PI_2), 1e-12));
            /// ```
            #[inline]
            #[must_use]
            pub fn from_point_direction_pitch(
                point: $vec,
                direction: $vec,
                angle: $t,
                pitch: $t,
            ) -> Self {
                let axis = $line::from_point_direction(point, direction);
                if pitch.is_infinite() {
                    return Self::new(axis, Dual::new(0.0, angle * pitch.signum()));
                }
                Self::new(axis, Dual::new(angle, pitch * angle))
            }

            /// The screw of `angle` about, and `translation` along, the line with Plücker
            /// coordinates `(direction, moment)` ([`from_plucker`]($line::from_plucker):
            /// both divided by `|direction|`, so any multiple of the pair is the same axis).
            ///
            /// # Panics
            /// In debug builds, if `direction` is zero or not finite.
            #[inline]
            #[must_use]
            pub fn from_plucker_angle_translation(
                direction: $vec,
                moment: $vec,
                angle: $t,
                translation: $t,
            ) -> Self {
                Self::new(
                    $line::from_plucker(direction, moment),
                    Dual::new(angle, translation),
                )
            }

            /// The pitch `d / θ`: translation per radian. A pure translation (θ = 0, d ≠ 0)
            /// has pitch ±∞ (the sign of d); the identity (θ = 0, d = 0) has pitch 0.
            #[inline]
            #[must_use]
            pub fn pitch(&self) -> $t {
                let Dual {
                    real: theta,
                    dual: d,
                } = self.angle;
                if theta == 0.0 {
                    if d == 0.0 {
                        0.0
                    } else {
                        d.signum() * $t::INFINITY
                    }
                } else {
                    d / theta
                }
            }
        }

        impl $dq {
            /// The dual quaternion of a screw displacement (source §4.7.3, `dualquat_screw`):
            /// `cos(θ̂/2) + sin(θ̂/2) ŝ`, that is
            /// `(n sin θ/2, cos θ/2) + ε (m sin θ/2 + n d/2 cos θ/2, −d/2 sin θ/2)`.
            ///
            /// ```
            /// # use dualquat::{DDualQuat, DLine, DScrew, Dual};
            /// # use glam::DVec3;
            /// // A half turn about the z axis through (1, 0, 0) moves the origin to (2, 0, 0).
            /// let axis = DLine::from_point_direction(DVec3::X, DVec3::Z);
            /// let q = DDualQuat::from_screw(DScrew::new(axis, Dual::new(core::f64::consts::PI, 0.0)));
            /// assert!(q.transform_point3(DVec3::ZERO).abs_diff_eq(DVec3::new(2.0, 0.0, 0.0), 1e-12));
            /// ```
            #[inline]
            #[must_use]
            pub fn from_screw(screw: impl Borrow<$screw>) -> Self {
                let screw = screw.borrow();
                let (theta, d) = (screw.angle.real, screw.angle.dual);
                let n = screw.axis.direction();
                let m = screw.axis.moment();
                let (sh, ch) = (0.5 * theta).sin_cos();
                let rv = n * sh;
                let dv = m * sh + n * (0.5 * d * ch);
                Self::from_real_dual(
                    $quat::from_xyzw(rv.x, rv.y, rv.z, ch),
                    $quat::from_xyzw(dv.x, dv.y, dv.z, -0.5 * d * sh),
                )
            }

            /// The screw of a rigid motion, θ in `[0, π]` (for `real.w < 0` the same motion
            /// `−Q̂` is used; `self` is normalised first).
            ///
            /// - The identity gives angle `0 + ε 0` about +X through the origin.
            /// - A pure translation `t` gives angle `0 + ε |t|` about the line through the
            ///   origin along `t/|t|` (pitch +∞).
            ///
            /// A zero or non-finite input gives NaN fields; see
            /// [`try_to_screw`](Self::try_to_screw).
            #[must_use]
            pub fn to_screw(self) -> $screw {
                let mut q = self.normalize();
                if q.real.w < 0.0 {
                    q = -q;
                }
                let r = q.real;
                let rv = $vec::new(r.x, r.y, r.z);
                let dv = $vec::new(q.dual.x, q.dual.y, q.dual.z);
                let s = rv.length();
                let t = q.translation();
                if s.is_nan() || s <= $t::EPSILON {
                    if !q.is_finite() {
                        let nan = $vec::splat($t::NAN);
                        return $screw::new(
                            $line::from_unit_plucker(nan, nan),
                            Dual::new($t::NAN, $t::NAN),
                        );
                    }
                    let len = t.length();
                    return if len > 0.0 {
                        $screw::new(
                            $line::from_unit_plucker(t / len, $vec::ZERO),
                            Dual::new(0.0, len),
                        )
                    } else {
                        $screw::new($line::X_AXIS, Dual::new(0.0, 0.0))
                    };
                }
                let n = rv / s;
                let theta = 2.0 * s.atan2(r.w);
                let d = t.dot(n);
                let m = (dv - n * (0.5 * d * r.w)) / s;
                $screw::new(
                    $line::from_unit_plucker(n, m - n * n.dot(m)),
                    Dual::new(theta, d),
                )
            }

            /// [`to_screw`](Self::to_screw), or `None` when `self` is not finite or its real
            /// part is zero.
            #[inline]
            #[must_use]
            pub fn try_to_screw(self) -> Option<$screw> {
                Some(self.try_normalize()?.to_screw())
            }
        }
    };
}

impl_screw!(Screw, DualQuat, Line, Quat, Vec3, f32);
impl_screw!(DScrew, DDualQuat, DLine, DQuat, DVec3, f64);
