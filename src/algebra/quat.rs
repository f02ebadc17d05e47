//! What glam's [`Quat`]/[`DQuat`] lack for kinematics (source §3).
//!
//! This file provides the extension trait [`QuatExt`], implemented for both from one macro body:
//! - w-first conversions `from_wxyz` / `to_wxyz` (the source's `quat(w, x, y, z)`);
//! - `try_from_axis_angle`, which normalises the axis like the source's `quat_rot`;
//! - the general inverse `Q*/N(Q)` of source §3.7 (glam's `inverse` is the conjugate, valid for
//!   unit quaternions only);
//! - the sandwich `Q x Q*` (the source's `quat_transform`);
//! - the quaternion `exp`, `ln` and `powf`.
//!
//! Everything else of source §3 is glam: `+` (`quat_add`), `*` (`quat_mul`), `* s`
//! (`quat_mul_scalar`), `conjugate` (`quat_conj`), `length_squared` (`quat_norm`), `normalize`
//! (`quat_normalize`), `mul_vec3` (the rotation of §3.8).

use glam::{DQuat, DVec3, Quat, Vec3};

/// Quaternion operations that glam does not provide. Implemented for [`Quat`] and [`DQuat`].
///
/// ```
/// use dualquat::QuatExt;
/// use glam::DQuat;
/// let q = DQuat::from_wxyz([1.0, 2.0, 3.0, 4.0]);
/// assert_eq!(q, DQuat::from_xyzw(2.0, 3.0, 4.0, 1.0));
/// assert_eq!(q.to_wxyz(), [1.0, 2.0, 3.0, 4.0]);
/// // The general inverse: q * q⁻¹ = 1 for a quaternion that is not a unit.
/// let p = q * q.general_inverse();
/// assert!(p.abs_diff_eq(DQuat::IDENTITY, 1e-15));
/// ```
pub trait QuatExt: Sized {
    /// The scalar type (`f32` or `f64`).
    type Scalar;
    /// The 3-vector type.
    type Vec3;

    /// From w-first components `[w, x, y, z]` (the source document, dqrobotics, Blender).
    #[must_use]
    fn from_wxyz(wxyz: [Self::Scalar; 4]) -> Self;
    /// To w-first components `[w, x, y, z]`.
    #[must_use]
    fn to_wxyz(self) -> [Self::Scalar; 4];
    /// The pure (vector) quaternion `(0, v)` (the source's `quat_vec`).
    #[must_use]
    fn from_vec3(v: Self::Vec3) -> Self;
    /// The rotation by `angle` radians about `axis`, which is normalised first (the source's
    /// `quat_rot(t, n)`); `None` when the axis is zero or not finite.
    #[must_use]
    fn try_from_axis_angle(axis: Self::Vec3, angle: Self::Scalar) -> Option<Self>;
    /// The general inverse `Q* / N(Q)` (source §3.7, `quat_inv`), valid for any non-zero
    /// quaternion. A zero quaternion gives non-finite components.
    #[must_use]
    fn general_inverse(self) -> Self;
    /// The sandwich product `self · x · self*` (source §3.8, `quat_transform`). For a unit
    /// `self` and a vector quaternion `x` it is the rotation of `x`; otherwise it also scales
    /// by `N(self)`.
    #[must_use]
    fn sandwich(self, x: Self) -> Self;
    /// The quaternion exponential `e^w (cos|v| + v/|v| sin|v|)`, exact near `v = 0`.
    #[must_use]
    fn exp(self) -> Self;
    /// The quaternion logarithm `ln|q| + v/|v| atan2(|v|, w)`. For a unit quaternion it is the
    /// pure quaternion `(0, ½ θ n)` with θ in `[0, 2π)`. A zero quaternion gives `-∞` in w; a negative real
    /// quaternion (a half turn about an undefined axis) takes the +X axis.
    #[must_use]
    fn ln(self) -> Self;
    /// `exp(t · ln(self))`: for a unit quaternion the rotation by `t θ` about the same axis.
    /// It does not pick the shorter arc: use it on `q` or `-q` as you need.
    #[must_use]
    fn powf(self, t: Self::Scalar) -> Self;
}

macro_rules! impl_quat_ext {
    ($quat:ident, $vec:ident, $t:ident) => {
        impl QuatExt for $quat {
            type Scalar = $t;
            type Vec3 = $vec;

            #[inline]
            fn from_wxyz([w, x, y, z]: [$t; 4]) -> Self {
                $quat::from_xyzw(x, y, z, w)
            }

            #[inline]
            fn to_wxyz(self) -> [$t; 4] {
                [self.w, self.x, self.y, self.z]
            }

            #[inline]
            fn from_vec3(v: $vec) -> Self {
                $quat::from_xyzw(v.x, v.y, v.z, 0.0)
            }

            #[inline]
            fn try_from_axis_angle(axis: $vec, angle: $t) -> Option<Self> {
                if !angle.is_finite() {
                    return None;
                }
                Some($quat::from_axis_angle(axis.try_normalize()?, angle))
            }

            #[inline]
            fn general_inverse(self) -> Self {
                self.conjugate() * (1.0 / self.length_squared())
            }

            #[inline]
            fn sandwich(self, x: Self) -> Self {
                self * x * self.conjugate()
            }

            #[inline]
            fn exp(self) -> Self {
                let v = $vec::new(self.x, self.y, self.z);
                let a = v.length();
                let ew = self.w.exp();
                let (s, c) = a.sin_cos();
                // sin(a)/a, with its series where the division loses precision.
                let sinc = if a < 1e-4 { 1.0 - a * a / 6.0 } else { s / a };
                let u = v * (ew * sinc);
                $quat::from_xyzw(u.x, u.y, u.z, ew * c)
            }

            #[inline]
            fn ln(self) -> Self {
                let v = $vec::new(self.x, self.y, self.z);
                let s = v.length();
                let n2 = self.length_squared();
                let phi = s.atan2(self.w);
                // A negative real quaternion is a half turn about an undefined axis: take +X.
                let u = if s > 0.0 {
                    v * (phi / s)
                } else if self.w < 0.0 {
                    $vec::X * core::$t::consts::PI
                } else {
                    $vec::ZERO
                };
                $quat::from_xyzw(u.x, u.y, u.z, 0.5 * n2.ln())
            }

            #[inline]
            fn powf(self, t: $t) -> Self {
                QuatExt::exp(QuatExt::ln(self) * t)
            }
        }
    };
}

impl_quat_ext!(Quat, Vec3, f32);
impl_quat_ext!(DQuat, DVec3, f64);
