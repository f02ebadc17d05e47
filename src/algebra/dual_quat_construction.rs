//! Construction of and conversion between dual quaternions and other representations.
//!
//! This file provides, for [`DualQuat`] and [`DDualQuat`] from one macro body:
//! - w-first arrays `[rw, rx, ry, rz, dw, dx, dy, dz]` (`from_wxyz` / `to_wxyz`);
//! - `from_rotation`, `from_translation`, `from_rotation_translation` and back;
//! - 4x4 matrices (`Mat4`/`DMat4`) and glam affines (`Affine3A`/`DAffine3`), with `try_`
//!   forms that check the matrix is rigid;
//! - the source's `dualquat_spatial(t, n, d)` ([`try_spatial`](DDualQuat::try_spatial)) and
//!   its Bottema & Roth form `dualquat_spatial_Bottema_p522`
//!   ([`try_spatial_bottema_roth`](DDualQuat::try_spatial_bottema_roth)), with the
//!   conversions `from_bottema_roth` / `to_bottema_roth`.

use crate::algebra::dual_quat::{DDualQuat, DualQuat};
use crate::algebra::quat::QuatExt;
use core::borrow::Borrow;
use glam::{Affine3A, DAffine3, DMat3, DMat4, DQuat, DVec3, Mat3, Mat4, Quat, Vec3};

macro_rules! impl_dual_quat_construction {
    ($dq:ident, $quat:ident, $vec:ident, $t:ident, $mat4:ident, $mat3:ident, $affine:ident,
     $rigid_eps:expr) => {
        impl $dq {
            /// Tolerance of the rigidity check of [`try_from_mat4`](Self::try_from_mat4).
            pub const RIGID_EPSILON: $t = $rigid_eps;

            /// From the w-first array `[rw, rx, ry, rz, dw, dx, dy, dz]` (the source document,
            /// dqrobotics `vec8`, pytransform3d).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// let q = DDualQuat::from_wxyz([1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.5]);
            /// assert_eq!(q.translation(), glam::DVec3::new(1.0, 2.0, 3.0));
            /// assert_eq!(q.to_wxyz(), [1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.5]);
            /// ```
            #[inline]
            #[must_use]
            pub fn from_wxyz(a: [$t; 8]) -> Self {
                Self::from_real_dual(
                    $quat::from_xyzw(a[1], a[2], a[3], a[0]),
                    $quat::from_xyzw(a[5], a[6], a[7], a[4]),
                )
            }

            /// To the w-first array `[rw, rx, ry, rz, dw, dx, dy, dz]`.
            #[inline]
            #[must_use]
            pub fn to_wxyz(self) -> [$t; 8] {
                let (r, d) = (self.real, self.dual);
                [r.w, r.x, r.y, r.z, d.w, d.x, d.y, d.z]
            }

            /// The pure rotation `r + ε 0` (source §4.7.2); `rotation` should be a unit
            /// quaternion.
            #[inline]
            #[must_use]
            pub fn from_rotation(rotation: $quat) -> Self {
                Self::from_real_dual(rotation, $quat::from_xyzw(0.0, 0.0, 0.0, 0.0))
            }

            /// The pure translation `1 + ε ½ t` (source §4.7.6).
            #[inline]
            #[must_use]
            pub fn from_translation(translation: $vec) -> Self {
                let h = translation * 0.5;
                Self::from_real_dual($quat::IDENTITY, $quat::from_xyzw(h.x, h.y, h.z, 0.0))
            }

            /// The rigid motion "rotate by `rotation`, then translate by `translation`":
            /// `r + ε ½ t r` (source §4.7.7). `rotation` should be a unit quaternion.
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::{DQuat, DVec3};
            /// let r = DQuat::from_rotation_y(0.3);
            /// let t = DVec3::new(1.0, -2.0, 0.5);
            /// let q = DDualQuat::from_rotation_translation(r, t);
            /// assert!(q.translation().abs_diff_eq(t, 1e-15));
            /// assert_eq!(q.rotation(), r);
            /// ```
            #[inline]
            #[must_use]
            pub fn from_rotation_translation(rotation: $quat, translation: $vec) -> Self {
                let h = translation * 0.5;
                Self::from_real_dual(rotation, $quat::from_xyzw(h.x, h.y, h.z, 0.0) * rotation)
            }

            /// `(rotation(), translation())`.
            #[inline]
            #[must_use]
            pub fn to_rotation_translation(self) -> ($quat, $vec) {
                (self.rotation(), self.translation())
            }

            /// The source's `dualquat_spatial(t, n, d)`: rotation by `angle` about `axis`
            /// (normalised here, like the source's `quat_rot`), then translation by `d`.
            /// `None` when the axis is zero or an input is not finite.
            #[inline]
            #[must_use]
            pub fn try_spatial(angle: $t, axis: $vec, d: $vec) -> Option<Self> {
                let r = $quat::try_from_axis_angle(axis, angle)?;
                d.is_finite().then(|| Self::from_rotation_translation(r, d))
            }

            /// The source's `dualquat_spatial_Bottema_p522(t, n, d)`, computed as the source
            /// writes it: the same rotation, and a dual part of the opposite sign to ours. It
            /// equals `try_spatial(angle, axis, d)?.to_bottema_roth()`.
            #[inline]
            #[must_use]
            pub fn try_spatial_bottema_roth(angle: $t, axis: $vec, d: $vec) -> Option<Self> {
                let r = $quat::try_from_axis_angle(axis, angle)?;
                if !d.is_finite() {
                    return None;
                }
                let [r0, r1, r2, r3] = r.to_wxyz();
                let (d1, d2, d3) = (d.x, d.y, d.z);
                let dual = $quat::from_wxyz([
                    0.5 * (r1 * d1 + r2 * d2 + r3 * d3),
                    0.5 * (-r0 * d1 - r3 * d2 + r2 * d3),
                    0.5 * (r3 * d1 - r0 * d2 - r1 * d3),
                    0.5 * (-r2 * d1 + r1 * d2 - r0 * d3),
                ]);
                Some(Self::from_real_dual(r, dual))
            }

            /// Reads a dual quaternion written in the source's Bottema & Roth form (its dual
            /// part has the opposite sign to ours): our [`dual_conjugate`](Self::dual_conjugate).
            #[inline]
            #[must_use]
            pub fn from_bottema_roth(q: Self) -> Self {
                q.dual_conjugate()
            }

            /// Writes `self` in the source's Bottema & Roth form (the dual part negated).
            #[inline]
            #[must_use]
            pub fn to_bottema_roth(self) -> Self {
                self.dual_conjugate()
            }

            /// From a rigid 4x4 matrix (column vectors, translation in `w_axis`). The rotation
            /// is glam's `from_mat4` of the upper 3x3, which assumes it is orthonormal; use
            /// [`try_from_mat4`](Self::try_from_mat4) to have that checked.
            #[inline]
            #[must_use]
            pub fn from_mat4(m: impl Borrow<$mat4>) -> Self {
                let m: &$mat4 = m.borrow();
                let r = $quat::from_mat4(m).normalize();
                Self::from_rotation_translation(r, m.w_axis.truncate())
            }

            /// From a 4x4 matrix, or `None` unless it is a finite rigid motion: an orthonormal
            /// upper 3x3 with determinant +1 and a last row `(0, 0, 0, 1)`, each within
            /// [`RIGID_EPSILON`](Self::RIGID_EPSILON).
            #[inline]
            #[must_use]
            pub fn try_from_mat4(m: impl Borrow<$mat4>) -> Option<Self> {
                let m: &$mat4 = m.borrow();
                let eps = Self::RIGID_EPSILON;
                let row3 = m.row(3);
                if !m.is_finite()
                    || row3.x.abs() > eps
                    || row3.y.abs() > eps
                    || row3.z.abs() > eps
                    || (row3.w - 1.0).abs() > eps
                {
                    return None;
                }
                let r = $mat3::from_mat4(*m);
                let err = (r.transpose() * r - $mat3::IDENTITY).abs();
                let max = err
                    .x_axis
                    .max_element()
                    .max(err.y_axis.max_element())
                    .max(err.z_axis.max_element());
                if max > eps || r.determinant() <= 0.0 {
                    return None;
                }
                Some(Self::from_mat4(m))
            }

            /// The 4x4 matrix of the rigid motion (rotation in the upper 3x3, translation in
            /// `w_axis`).
            #[inline]
            #[must_use]
            pub fn to_mat4(self) -> $mat4 {
                $mat4::from_rotation_translation(self.real, self.translation())
            }

            /// From glam's affine transform, which should be rigid (see
            /// [`try_from_mat4`](Self::try_from_mat4) for a checked conversion).
            #[inline]
            #[must_use]
            pub fn from_affine3(a: impl Borrow<$affine>) -> Self {
                let a: &$affine = a.borrow();
                let r = $quat::from_mat3(&$mat3::from(a.matrix3)).normalize();
                Self::from_rotation_translation(r, $vec::from(a.translation))
            }

            /// glam's affine transform of the rigid motion.
            #[inline]
            #[must_use]
            pub fn to_affine3(self) -> $affine {
                $affine::from_rotation_translation(self.real, self.translation())
            }
        }

        impl From<$affine> for $dq {
            #[inline]
            fn from(a: $affine) -> Self {
                Self::from_affine3(&a)
            }
        }
        impl From<$dq> for $affine {
            #[inline]
            fn from(q: $dq) -> Self {
                q.to_affine3()
            }
        }
        impl From<$dq> for $mat4 {
            #[inline]
            fn from(q: $dq) -> Self {
                q.to_mat4()
            }
        }
        impl From<[$t; 8]> for $dq {
            /// [`from_wxyz`]($dq::from_wxyz): w-first.
            #[inline]
            fn from(a: [$t; 8]) -> Self {
                Self::from_wxyz(a)
            }
        }
        impl From<$dq> for [$t; 8] {
            /// [`to_wxyz`]($dq::to_wxyz): w-first.
            #[inline]
            fn from(q: $dq) -> Self {
                q.to_wxyz()
            }
        }
    };
}

impl_dual_quat_construction!(DualQuat, Quat, Vec3, f32, Mat4, Mat3, Affine3A, 1e-4);
impl_dual_quat_construction!(DDualQuat, DQuat, DVec3, f64, DMat4, DMat3, DAffine3, 1e-9);
