//! Construction of and conversion between dual quaternions and other representations.
//!
//! This file provides, for [`DualQuat`] and [`DDualQuat`] from one macro body:
//! - w-first arrays `[rw, rx, ry, rz, dw, dx, dy, dz]` (`from_wxyz` / `to_wxyz`);
//! - `from_rotation`, `from_translation`, `from_rotation_translation` and back;
//! - glam-order arrays `[rx, ry, rz, rw, dx, dy, dz, dw]` (`from_array` / `to_array`, the
//!   memory layout); no `From<[T; 8]>`, whose order would not say which it is;
//! - 4x4 matrices (`Mat4`/`DMat4`) and glam affines (`Affine3A`/`DAffine3`): the plain forms
//!   take the polar (nearest) rotation and drop a uniform scale, the `try_` forms accept rigid
//!   matrices only, and `try_split_mat4` / `try_split_affine3` return a uniform scale beside
//!   the unit dual quaternion, with a [`MatrixError`] saying why a matrix is refused;
//! - the source's `dualquat_spatial(t, n, d)` ([`try_spatial`](DDualQuat::try_spatial)) and
//!   its Bottema & Roth form `dualquat_spatial_Bottema_p522`
//!   ([`try_spatial_bottema_roth`](DDualQuat::try_spatial_bottema_roth)), with the
//!   conversions `from_bottema_roth` / `to_bottema_roth`.

use crate::algebra::dual_quat::{DDualQuat, DualQuat};
use crate::algebra::matrix::{
    classify_f32, classify_f64, polar_rotation_f32, polar_rotation_f64, MatrixError,
};
use crate::algebra::quat::QuatExt;
use core::borrow::Borrow;
use glam::{Affine3A, DAffine3, DMat3, DMat4, DQuat, DVec3, Mat3, Mat4, Quat, Vec3};

macro_rules! impl_dual_quat_construction {
    ($dq:ident, $quat:ident, $vec:ident, $t:ident, $mat4:ident, $mat3:ident, $affine:ident,
     $rigid_eps:expr, $classify:ident, $polar:ident) => {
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

            /// From glam's order `[rx, ry, rz, rw, dx, dy, dz, dw]` (the memory layout, and
            /// glam's `Quat::from_array` twice). For the w-first order use
            /// [`from_wxyz`](Self::from_wxyz).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// let q = DDualQuat::from_array([0.0, 0.0, 0.0, 1.0, 0.5, 1.0, 1.5, 0.0]);
            /// assert_eq!(q.translation(), glam::DVec3::new(1.0, 2.0, 3.0));
            /// assert_eq!(q.to_array(), [0.0, 0.0, 0.0, 1.0, 0.5, 1.0, 1.5, 0.0]);
            /// ```
            #[inline]
            #[must_use]
            pub fn from_array(a: [$t; 8]) -> Self {
                Self::from_real_dual(
                    $quat::from_xyzw(a[0], a[1], a[2], a[3]),
                    $quat::from_xyzw(a[4], a[5], a[6], a[7]),
                )
            }

            /// To glam's order `[rx, ry, rz, rw, dx, dy, dz, dw]`.
            #[inline]
            #[must_use]
            pub fn to_array(self) -> [$t; 8] {
                let (r, d) = (self.real, self.dual);
                [r.x, r.y, r.z, r.w, d.x, d.y, d.z, d.w]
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

            /// From a 4x4 matrix (column vectors, translation in `w_axis`, last row
            /// `(0, 0, 0, 1)` assumed): the motion of the polar (nearest) rotation of the upper
            /// 3x3 and the translation. A uniform scale is dropped (use
            /// [`try_split_mat4`](Self::try_split_mat4) to get it, or
            /// [`try_from_mat4`](Self::try_from_mat4) to refuse it); a non-uniform scale or
            /// shear gives the nearest rotation. A singular, mirroring or non-finite 3x3 has
            /// no rotation: the result is NaN (never a wrong motion).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::{DMat4, DQuat, DVec3};
            /// let r = DQuat::from_rotation_y(0.5);
            /// let m = DMat4::from_scale_rotation_translation(DVec3::splat(2.0), r, DVec3::X);
            /// let q = DDualQuat::from_mat4(&m);
            /// assert!(q.same_motion(DDualQuat::from_rotation_translation(r, DVec3::X), 1e-12));
            /// assert!(DDualQuat::from_mat4(&DMat4::from_scale(DVec3::new(1.0, 1.0, -1.0))).is_nan());
            /// ```
            #[inline]
            #[must_use]
            pub fn from_mat4(m: impl Borrow<$mat4>) -> Self {
                let m: &$mat4 = m.borrow();
                Self::from_polar($mat3::from_mat4(*m), m.w_axis.truncate())
            }

            /// The motion of the polar rotation of `m3` and the translation `t`.
            #[inline]
            fn from_polar(m3: $mat3, t: $vec) -> Self {
                let r = $polar(&m3);
                if !r.is_finite() {
                    let nan = $quat::from_xyzw($t::NAN, $t::NAN, $t::NAN, $t::NAN);
                    return Self::from_real_dual(nan, nan);
                }
                Self::from_rotation_translation($quat::from_mat3(&r).normalize(), t)
            }

            /// A similarity `[s R | t]` split into its uniform scale `s > 0` and the rigid
            /// motion `(R, t)` (as glam's `Mat4::to_scale_rotation_translation`, with one
            /// scale): `m` is `to_scaled_mat4(s)` of the result. The error says why a matrix
            /// is not a similarity: [`MatrixError::NonFinite`], [`NotAffine`](MatrixError::NotAffine)
            /// (last row not `(0, 0, 0, 1)`), [`Singular`](MatrixError::Singular),
            /// [`Reflection`](MatrixError::Reflection) or [`NotUniform`](MatrixError::NotUniform)
            /// (a non-uniform scale or shear), each within
            /// [`RIGID_EPSILON`](Self::RIGID_EPSILON).
            ///
            /// ```
            /// # use dualquat::{DDualQuat, MatrixError};
            /// # use glam::{DMat4, DQuat, DVec3};
            /// let r = DQuat::from_rotation_z(1.0);
            /// let m = DMat4::from_scale_rotation_translation(DVec3::splat(3.0), r, DVec3::Y);
            /// let (s, q) = DDualQuat::try_split_mat4(&m).unwrap();
            /// assert!((s - 3.0).abs() < 1e-12);
            /// assert!(q.to_scaled_mat4(s).abs_diff_eq(m, 1e-12));
            /// let shear = DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0));
            /// assert_eq!(DDualQuat::try_split_mat4(&shear), Err(MatrixError::NotUniform));
            /// ```
            #[inline]
            pub fn try_split_mat4(m: impl Borrow<$mat4>) -> Result<($t, Self), MatrixError> {
                let m: &$mat4 = m.borrow();
                if !m.is_finite() {
                    return Err(MatrixError::NonFinite);
                }
                let eps = Self::RIGID_EPSILON;
                let row3 = m.row(3);
                if row3.x.abs() > eps
                    || row3.y.abs() > eps
                    || row3.z.abs() > eps
                    || (row3.w - 1.0).abs() > eps
                {
                    return Err(MatrixError::NotAffine);
                }
                let m3 = $mat3::from_mat4(*m);
                let s = $classify(&m3, eps)?;
                Ok((s, Self::from_polar(m3, m.w_axis.truncate())))
            }

            /// [`try_split_mat4`](Self::try_split_mat4) of glam's affine transform (which
            /// has no last row to check).
            #[inline]
            pub fn try_split_affine3(a: impl Borrow<$affine>) -> Result<($t, Self), MatrixError> {
                let a: &$affine = a.borrow();
                if !a.is_finite() {
                    return Err(MatrixError::NonFinite);
                }
                let m3 = $mat3::from(a.matrix3);
                let s = $classify(&m3, Self::RIGID_EPSILON)?;
                Ok((s, Self::from_polar(m3, $vec::from(a.translation))))
            }

            /// The 4x4 matrix `[s R | t]` of the motion after a uniform scale `s` (the
            /// inverse of [`try_split_mat4`](Self::try_split_mat4)).
            #[inline]
            #[must_use]
            pub fn to_scaled_mat4(self, scale: $t) -> $mat4 {
                $mat4::from_scale_rotation_translation(
                    $vec::splat(scale),
                    self.real,
                    self.translation(),
                )
            }

            /// glam's affine transform `[s R | t]` of the motion after a uniform scale `s`.
            #[inline]
            #[must_use]
            pub fn to_scaled_affine3(self, scale: $t) -> $affine {
                $affine::from_scale_rotation_translation(
                    $vec::splat(scale),
                    self.real,
                    self.translation(),
                )
            }

            /// From glam's affine transform, or `None` unless it is a finite rigid motion (an
            /// orthonormal 3x3 with determinant +1 within
            /// [`RIGID_EPSILON`](Self::RIGID_EPSILON)); for the reason, see
            /// [`try_split_affine3`](Self::try_split_affine3).
            #[inline]
            #[must_use]
            pub fn try_from_affine3(a: impl Borrow<$affine>) -> Option<Self> {
                let (s, q) = Self::try_split_affine3(a).ok()?;
                ((s - 1.0).abs() <= Self::RIGID_EPSILON).then_some(q)
            }

            /// From a 4x4 matrix, or `None` unless it is a finite rigid motion: an orthonormal
            /// upper 3x3 with determinant +1 and a last row `(0, 0, 0, 1)`, each within
            /// [`RIGID_EPSILON`](Self::RIGID_EPSILON). `None` for a reflection, any scale
            /// (uniform too), a shear, a singular or non-finite matrix; for the reason, or to
            /// keep a uniform scale, see [`try_split_mat4`](Self::try_split_mat4).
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

            /// From glam's affine transform, as [`from_mat4`](Self::from_mat4): the polar
            /// (nearest) rotation and the translation, a uniform scale dropped, NaN for a
            /// singular, mirroring or non-finite 3x3 (see
            /// [`try_from_affine3`](Self::try_from_affine3) and
            /// [`try_split_affine3`](Self::try_split_affine3) for checked conversions).
            #[inline]
            #[must_use]
            pub fn from_affine3(a: impl Borrow<$affine>) -> Self {
                let a: &$affine = a.borrow();
                Self::from_polar($mat3::from(a.matrix3), $vec::from(a.translation))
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
        impl From<$mat4> for $dq {
            /// [`from_mat4`]($dq::from_mat4): the polar rotation, a uniform scale dropped.
            #[inline]
            fn from(m: $mat4) -> Self {
                Self::from_mat4(&m)
            }
        }
    };
}

impl_dual_quat_construction!(
    DualQuat,
    Quat,
    Vec3,
    f32,
    Mat4,
    Mat3,
    Affine3A,
    1e-4,
    classify_f32,
    polar_rotation_f32
);
impl_dual_quat_construction!(
    DDualQuat,
    DQuat,
    DVec3,
    f64,
    DMat4,
    DMat3,
    DAffine3,
    1e-9,
    classify_f64,
    polar_rotation_f64
);
