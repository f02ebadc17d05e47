//! Dual quaternions `Q̂ = real + ε dual` (source §4): the types and their core algebra.
//!
//! This file provides [`DualQuat`] (f32) and [`DDualQuat`] (f64), generated from one macro
//! body (as glam generates `Quat` and `DQuat` from one template), with:
//! - the constants `IDENTITY` and `ZERO` and `from_real_dual`;
//! - the three conjugates (source §4.4), the dual-number norm (§4.5), normalisation, the
//!   general inverse (§4.6) and the unit fast path;
//! - the product (§4.3), the sandwich `Q̂ x Q̂*` (the source's `dualquat_transform`), and the
//!   transforms of points, vectors, lines and dual vectors, with their inverses, each computed
//!   in its own precision, and the `Vec3A` forms of the f32 point and vector transforms;
//! - operators `* + -`, `Neg`, `* scalar`, for values and references.
//!
//! Construction and conversion live in `dual_quat_construction.rs`, ln/exp/powf/ScLERP/nlerp
//! and Kavan's blend in `dual_quat_interpolation.rs`, screws in `screw.rs`.

use crate::algebra::dual::Dual;
use crate::algebra::dual_vec::{DDualVec3, DualVec3};
use crate::algebra::line::{DLine, Line};
use core::borrow::Borrow;
use core::ops::{Add, AddAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use glam::{DQuat, DVec3, Quat, Vec3, Vec3A, Vec4};

macro_rules! impl_dual_quat_core {
    ($dq:ident, $quat:ident, $vec:ident, $t:ident, $line:ident, $dvec:ident) => {
        /// A dual quaternion `real + ε dual` (source §4.1). A rigid motion (rotation `r`, then
        /// translation `t`) is the unit dual quaternion `r + ε ½ t r` (source §4.7.7).
        ///
        /// Quaternions are glam's, stored `(x, y, z, w)`, multiplied Hamilton-style
        /// (`i j = k`). Use [`from_wxyz`](Self::from_wxyz) / [`to_wxyz`](Self::to_wxyz) for
        /// the w-first `[rw, rx, ry, rz, dw, dx, dy, dz]` layout of the source document,
        /// dqrobotics and pytransform3d.
        ///
        /// Methods that take "a rigid motion" assume a unit dual quaternion
        /// ([`is_normalized`](Self::is_normalized)), as glam's `Quat::mul_vec3` assumes a unit
        /// quaternion; they do not check it.
        #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[repr(C)]
        pub struct $dq {
            /// The real part: the rotation `r` of a rigid motion.
            pub real: $quat,
            /// The dual part: `½ t r` for a rigid motion with translation `t`.
            pub dual: $quat,
        }

        impl Default for $dq {
            /// The identity.
            #[inline]
            fn default() -> Self {
                Self::IDENTITY
            }
        }

        impl $dq {
            /// The identity motion `1 + ε 0`.
            pub const IDENTITY: Self = Self::from_real_dual($quat::IDENTITY, $quat::from_xyzw(0.0, 0.0, 0.0, 0.0));
            /// All eight components zero.
            pub const ZERO: Self = Self::from_real_dual(
                $quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                $quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            );
            /// Tolerance of [`is_normalized`](Self::is_normalized), glam's for quaternions.
            pub const NORMALIZED_EPSILON: $t = 2e-4;

            /// `real + ε dual` (the source's `dualquat_quat`).
            #[inline]
            #[must_use]
            pub const fn from_real_dual(real: $quat, dual: $quat) -> Self {
                Self { real, dual }
            }

            /// The conjugate `Q* + ε Q'*` (source §4.4, `dualquat_conj`). For a unit dual
            /// quaternion it is the inverse.
            #[inline]
            #[must_use]
            pub fn conjugate(self) -> Self {
                Self::from_real_dual(self.real.conjugate(), self.dual.conjugate())
            }

            /// The dual conjugate `Q − ε Q'`.
            #[inline]
            #[must_use]
            pub fn dual_conjugate(self) -> Self {
                Self::from_real_dual(self.real, -self.dual)
            }

            /// The combined conjugate `Q* − ε Q'*`; `Q̂ (1 + ε p) Q̂‡` transforms the point `p`.
            #[inline]
            #[must_use]
            pub fn combined_conjugate(self) -> Self {
                Self::from_real_dual(self.real.conjugate(), -self.dual.conjugate())
            }

            /// `Q̂ Q̂* = |r|² + ε 2 (r·d)`, a dual number (source §4.5, `dualquat_norm`).
            #[inline]
            #[must_use]
            pub fn norm_squared(self) -> Dual<$t> {
                Dual::new(self.real.length_squared(), 2.0 * self.real.dot(self.dual))
            }

            /// The dual-number norm `|r| + ε (r·d)/|r|`, the square root of
            /// [`norm_squared`](Self::norm_squared). A unit dual quaternion has norm `1 + ε 0`.
            #[inline]
            #[must_use]
            pub fn norm(self) -> Dual<$t> {
                let n = self.real.length();
                Dual::new(n, self.real.dot(self.dual) / n)
            }

            /// Divides by the dual-number norm:
            /// `r/|r| + ε (d/|r| − r (r·d)/|r|³)`, so the result has `|r| = 1` and `r·d = 0`.
            ///
            /// A zero real part gives NaN components (use
            /// [`try_normalize`](Self::try_normalize) to get `None`).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::DQuat;
            /// let q = DDualQuat::from_real_dual(DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0),
            ///                                   DQuat::from_xyzw(1.0, 0.0, 0.0, 1.0));
            /// let n = q.normalize();
            /// assert!(n.is_normalized());
            /// assert!(n.real.dot(n.dual).abs() < 1e-15);
            /// ```
            #[inline]
            #[must_use]
            pub fn normalize(self) -> Self {
                let inv = 1.0 / self.real.length();
                let rd = self.real.dot(self.dual);
                Self::from_real_dual(
                    self.real * inv,
                    self.dual * inv - self.real * (rd * inv * inv * inv),
                )
            }

            /// [`normalize`](Self::normalize), or `None` when the real part is zero or a
            /// component is not finite.
            #[inline]
            #[must_use]
            pub fn try_normalize(self) -> Option<Self> {
                let n2 = self.real.length_squared();
                if n2.is_nan() || n2 <= 0.0 || !self.is_finite() || !n2.is_finite() {
                    return None;
                }
                let n = self.normalize();
                n.is_finite().then_some(n)
            }

            /// `true` when `|r| = 1` and `r·d = 0`, within glam's tolerance
            /// ([`NORMALIZED_EPSILON`](Self::NORMALIZED_EPSILON), the second scaled by
            /// `max(1, |d|)`).
            #[inline]
            #[must_use]
            pub fn is_normalized(self) -> bool {
                let eps = Self::NORMALIZED_EPSILON;
                (self.real.length_squared() - 1.0).abs() <= eps
                    && self.real.dot(self.dual).abs() <= eps * self.dual.length().max(1.0)
            }

            /// The general inverse `Q⁻¹ − ε Q⁻¹ Q' Q⁻¹` (source §4.6, `dualquat_inv`), valid
            /// for any non-zero real part (a zero real part gives non-finite components). For a
            /// unit dual quaternion it equals [`conjugate`](Self::conjugate), which is cheaper:
            /// see [`inverse_unit`](Self::inverse_unit).
            #[inline]
            #[must_use]
            pub fn inverse(self) -> Self {
                let ri = self.real.conjugate() * (1.0 / self.real.length_squared());
                Self::from_real_dual(ri, -(ri * self.dual * ri))
            }

            /// The inverse of a unit dual quaternion: its [`conjugate`](Self::conjugate).
            #[inline]
            #[must_use]
            pub fn inverse_unit(self) -> Self {
                self.conjugate()
            }

            /// The product `Q₁Q₂ + ε (Q₁Q₂' + Q₁'Q₂)` (source §4.3, `dualquat_mul`): the motion
            /// `rhs` first, then `self`.
            #[inline]
            #[must_use]
            pub fn mul_dual_quat(self, rhs: Self) -> Self {
                Self::from_real_dual(
                    self.real * rhs.real,
                    self.real * rhs.dual + self.dual * rhs.real,
                )
            }

            /// The sandwich `Q̂ x Q̂*` (source §4.7.5, `dualquat_transform`), as the source
            /// writes it, for any dual quaternions.
            #[inline]
            #[must_use]
            pub fn sandwich(self, x: Self) -> Self {
                self.mul_dual_quat(x).mul_dual_quat(self.conjugate())
            }

            /// The 4D dot product of the real parts; its sign tells whether two rigid motions
            /// lie in the same hemisphere.
            #[inline]
            #[must_use]
            pub fn real_dot(self, rhs: Self) -> $t {
                self.real.dot(rhs.real)
            }

            /// The rotation: the real part as it is (no sign canonicalisation).
            #[inline]
            #[must_use]
            pub fn rotation(self) -> $quat {
                self.real
            }

            /// The translation `t = 2 · dual · conj(real)` of a rigid motion.
            #[inline]
            #[must_use]
            pub fn translation(self) -> $vec {
                // The vector part of `2 d r*`: `2 (r.w d⃗ − d.w r⃗ + r⃗ × d⃗)`.
                let (r, d) = (self.real, self.dual);
                let rv = $vec::new(r.x, r.y, r.z);
                let dv = $vec::new(d.x, d.y, d.z);
                (dv * r.w - rv * d.w + rv.cross(dv)) * 2.0
            }

            /// `r p r* + t`: the point `p` moved by the rigid motion (equal to
            /// `Q̂ (1 + ε p) Q̂‡` with the combined conjugate).
            ///
            /// Each precision computes in itself (the f32 transform in f32, as the vector part
            /// of `(r p + 2 d) r*`), within `4 ε · max(1, |p|, |t|)` of the f64 result of
            /// the same input (DESIGN's budget); f64 users have `DDualQuat`. For bulk work use
            /// [`Engine`](crate::Engine).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::{DQuat, DVec3};
            /// let q = DDualQuat::from_rotation_translation(
            ///     DQuat::from_rotation_z(core::f64::consts::FRAC_PI_2), DVec3::new(1.0, 2.0, 3.0));
            /// let p = q.transform_point3(DVec3::X);
            /// assert!(p.abs_diff_eq(DVec3::new(1.0, 3.0, 3.0), 1e-12));
            /// ```
            #[inline]
            #[must_use]
            pub fn transform_point3(self, p: $vec) -> $vec {
                self.point_kernel(p)
            }

            /// `r v r*`: the direction or normal `v` rotated (translation does not apply).
            #[inline]
            #[must_use]
            pub fn transform_vector3(self, v: $vec) -> $vec {
                self.vector_kernel(v)
            }

            /// `r* (p − t) r`: the inverse motion applied to the point `p`.
            #[inline]
            #[must_use]
            pub fn inverse_transform_point3(self, p: $vec) -> $vec {
                self.inverse_point_kernel(p)
            }

            /// `r* v r`: the inverse rotation applied to `v`.
            #[inline]
            #[must_use]
            pub fn inverse_transform_vector3(self, v: $vec) -> $vec {
                self.conjugate().vector_kernel(v)
            }

            /// The line moved by the rigid motion: direction' = `r n r*`, moment' =
            /// `r m r* + t × direction'` (the source's `Q x Q*` on a line). Accepts a line or a
            /// reference to one.
            #[inline]
            #[must_use]
            pub fn transform_line(self, line: impl Borrow<$line>) -> $line {
                let line = line.borrow();
                let n = self.real.mul_vec3(line.direction());
                let m = self.real.mul_vec3(line.moment()) + self.translation().cross(n);
                $line::from_unit_plucker(n, m)
            }

            /// The inverse motion applied to a line.
            #[inline]
            #[must_use]
            pub fn inverse_transform_line(self, line: impl Borrow<$line>) -> $line {
                self.conjugate().transform_line(line)
            }

            /// The dual vector `v + ε w` moved by the rigid motion, `Q̂ (v + ε w) Q̂*` (source
            /// §4.7.5 with the source's `dualquat_transform`). Unlike
            /// [`transform_line`](Self::transform_line) the direction may have any length.
            #[inline]
            #[must_use]
            pub fn transform_dual_vec(self, x: $dvec) -> $dvec {
                self.sandwich(Self::from_dual_vec(x)).to_dual_vec()
            }

            /// The pure dual quaternion `(0, v) + ε (0, w)` of a dual vector (the source's
            /// `dualquat_vec` / `dualquat_bivect`).
            #[inline]
            #[must_use]
            pub fn from_dual_vec(x: $dvec) -> Self {
                Self::from_real_dual(
                    $quat::from_xyzw(x.real.x, x.real.y, x.real.z, 0.0),
                    $quat::from_xyzw(x.dual.x, x.dual.y, x.dual.z, 0.0),
                )
            }

            /// The vector parts of the real and the dual quaternion as a dual vector (the w
            /// components are dropped).
            #[inline]
            #[must_use]
            pub fn to_dual_vec(self) -> $dvec {
                $dvec::new(
                    $vec::new(self.real.x, self.real.y, self.real.z),
                    $vec::new(self.dual.x, self.dual.y, self.dual.z),
                )
            }

            /// `true` when all eight components are finite.
            #[inline]
            #[must_use]
            pub fn is_finite(self) -> bool {
                self.real.is_finite() && self.dual.is_finite()
            }

            /// `true` when any component is NaN.
            #[inline]
            #[must_use]
            pub fn is_nan(self) -> bool {
                self.real.is_nan() || self.dual.is_nan()
            }

            /// `true` when every component differs from `rhs`'s by at most `max_abs_diff`.
            #[inline]
            #[must_use]
            pub fn abs_diff_eq(self, rhs: impl Borrow<Self>, max_abs_diff: $t) -> bool {
                let rhs = rhs.borrow();
                self.real.abs_diff_eq(rhs.real, max_abs_diff)
                    && self.dual.abs_diff_eq(rhs.dual, max_abs_diff)
            }

            /// `true` when `self` and `rhs` describe the same rigid motion: `rhs` or `-rhs`
            /// within `max_abs_diff` per component (`Q̂` and `−Q̂` are the same motion).
            #[inline]
            #[must_use]
            pub fn same_motion(self, rhs: impl Borrow<Self>, max_abs_diff: $t) -> bool {
                let rhs = *rhs.borrow();
                self.abs_diff_eq(rhs, max_abs_diff) || self.abs_diff_eq(-rhs, max_abs_diff)
            }
        }

        impl Mul for $dq {
            type Output = Self;
            /// [`mul_dual_quat`](Self::mul_dual_quat).
            #[inline]
            fn mul(self, rhs: Self) -> Self {
                self.mul_dual_quat(rhs)
            }
        }
        impl Mul<&$dq> for $dq {
            type Output = $dq;
            #[inline]
            fn mul(self, rhs: &$dq) -> $dq {
                self.mul_dual_quat(*rhs)
            }
        }
        impl Mul<&$dq> for &$dq {
            type Output = $dq;
            #[inline]
            fn mul(self, rhs: &$dq) -> $dq {
                self.mul_dual_quat(*rhs)
            }
        }
        impl Mul<$dq> for &$dq {
            type Output = $dq;
            #[inline]
            fn mul(self, rhs: $dq) -> $dq {
                self.mul_dual_quat(rhs)
            }
        }
        impl MulAssign for $dq {
            #[inline]
            fn mul_assign(&mut self, rhs: Self) {
                *self = self.mul_dual_quat(rhs);
            }
        }
        impl Add for $dq {
            type Output = Self;
            /// Component-wise sum (source §4.2, `dualquat_add`).
            #[inline]
            fn add(self, rhs: Self) -> Self {
                Self::from_real_dual(self.real + rhs.real, self.dual + rhs.dual)
            }
        }
        impl AddAssign for $dq {
            #[inline]
            fn add_assign(&mut self, rhs: Self) {
                *self = *self + rhs;
            }
        }
        impl Sub for $dq {
            type Output = Self;
            #[inline]
            fn sub(self, rhs: Self) -> Self {
                Self::from_real_dual(self.real - rhs.real, self.dual - rhs.dual)
            }
        }
        impl SubAssign for $dq {
            #[inline]
            fn sub_assign(&mut self, rhs: Self) {
                *self = *self - rhs;
            }
        }
        impl Neg for $dq {
            type Output = Self;
            /// `−Q̂`: the same rigid motion.
            #[inline]
            fn neg(self) -> Self {
                Self::from_real_dual(-self.real, -self.dual)
            }
        }
        impl Mul<$t> for $dq {
            type Output = Self;
            #[inline]
            fn mul(self, rhs: $t) -> Self {
                Self::from_real_dual(self.real * rhs, self.dual * rhs)
            }
        }
        impl Mul<$dq> for $t {
            type Output = $dq;
            #[inline]
            fn mul(self, rhs: $dq) -> $dq {
                rhs * self
            }
        }
        impl Mul<Dual<$t>> for $dq {
            type Output = Self;
            /// The product with a dual number `a + ε b`: `a Q + ε (a Q' + b Q)`.
            #[inline]
            fn mul(self, rhs: Dual<$t>) -> Self {
                Self::from_real_dual(self.real * rhs.real, self.dual * rhs.real + self.real * rhs.dual)
            }
        }
        impl core::iter::Product for $dq {
            fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::IDENTITY, Mul::mul)
            }
        }
        impl core::fmt::Display for $dq {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                let [a, b, c, d, e, g, h, i] = [
                    self.real.w, self.real.x, self.real.y, self.real.z, self.dual.w, self.dual.x,
                    self.dual.y, self.dual.z,
                ];
                if let Some(p) = f.precision() {
                    write!(f, "[{a:.p$}, {b:.p$}, {c:.p$}, {d:.p$}] + ε [{e:.p$}, {g:.p$}, {h:.p$}, {i:.p$}]")
                } else {
                    write!(f, "[{a}, {b}, {c}, {d}] + ε [{e}, {g}, {h}, {i}]")
                }
            }
        }
    };
}

impl_dual_quat_core!(DualQuat, Quat, Vec3, f32, Line, DualVec3);
impl_dual_quat_core!(DDualQuat, DQuat, DVec3, f64, DLine, DDualVec3);

// The point and vector transforms, each in its own precision (f32 in f32, as glam's
// `Quat::mul_vec3` does). Vectors: glam's rotation formula `v (w² − b·b) + 2 b (b·v) +
// 2 w (b × v)`. Points: `r p r* + t` with `t = 2 d r*` is `(r p + 2 d) r*`, two quaternion
// products with the translation folded into the first (`u = r p + 2 d`, then the vector
// part of `u r*`): ~45 operations a call, where the rotation and a separate `t` took ~65.
//
// The f32 forms are plain `f32` arithmetic, component by component (no SIMD types in the
// expression, no branches): a loop of calls under one motion then vectorises across points
// (LLVM computes 4 points a vector, with the motion's loads hoisted once it has checked
// that the output does not overlap them), which a `Vec3A`/`__m128` formulation, one point a
// register, cannot; one call stays short (BENCHMARKS.md, "Scalar algebra"). The `Vec3A`
// forms below keep glam's SIMD types.

/// `v (w² − b·b) + 2 b (b·v) + 2 w (b × v)`: glam's `Quat::mul_vec3` on plain floats, with
/// `b = (x, y, z)` (the operations in glam's order).
#[inline(always)]
fn rotate_f32([x, y, z, w]: [f32; 4], [vx, vy, vz]: [f32; 3]) -> [f32; 3] {
    let s = w * w - (x * x + y * y + z * z);
    let bv = (vx * x + vy * y + vz * z) * 2.0;
    let w2 = w * 2.0;
    let (cx, cy, cz) = (y * vz - z * vy, z * vx - x * vz, x * vy - y * vx);
    [
        (vx * s + x * bv) + cx * w2,
        (vy * s + y * bv) + cy * w2,
        (vz * s + z * bv) + cz * w2,
    ]
}

/// `2 (r.w d⃗ − d.w r⃗ + r⃗ × d⃗)`: the translation of `r + ε d`, on plain floats, with the
/// sums grouped as glam's SIMD product `2 (d r*)` groups them (so the result is the same
/// bits as that product's, and the accuracy the contract test measured holds).
#[inline(always)]
fn translation_f32([x, y, z, w]: [f32; 4], [dx, dy, dz, dw]: [f32; 4]) -> [f32; 3] {
    [
        ((dx * w - dw * x) + (dz * y - dy * z)) * 2.0,
        ((dx * z - dw * y) + (dy * w - dz * x)) * 2.0,
        ((-(dw * z) - dx * y) + (dy * x + dz * w)) * 2.0,
    ]
}

impl DualQuat {
    #[inline]
    fn vector_kernel(self, v: Vec3) -> Vec3 {
        Vec3::from_array(rotate_f32(self.real.to_array(), v.to_array()))
    }
    /// The vector part of `(r p + 2 d) r*`, with `r p = (w p + b × p, −b·p)` and the
    /// vector part of `u r*` = `w u⃗ − u_w b + b × u⃗` (`b = (x, y, z)`).
    #[inline]
    fn point_kernel(self, p: Vec3) -> Vec3 {
        let [x, y, z, w] = self.real.to_array();
        let [dx, dy, dz, dw] = self.dual.to_array();
        let [px, py, pz] = p.to_array();
        let ux = (w * px + (y * pz - z * py)) + (dx + dx);
        let uy = (w * py + (z * px - x * pz)) + (dy + dy);
        let uz = (w * pz + (x * py - y * px)) + (dz + dz);
        let uw = (dw + dw) - (x * px + y * py + z * pz);
        Vec3::new(
            (w * ux - uw * x) + (y * uz - z * uy),
            (w * uy - uw * y) + (z * ux - x * uz),
            (w * uz - uw * z) + (x * uy - y * ux),
        )
    }
    #[inline]
    fn inverse_point_kernel(self, p: Vec3) -> Vec3 {
        let [x, y, z, w] = self.real.to_array();
        let [tx, ty, tz] = translation_f32([x, y, z, w], self.dual.to_array());
        Vec3::from_array(rotate_f32([-x, -y, -z, w], [p.x - tx, p.y - ty, p.z - tz]))
    }
    /// `t` as a `Vec3A`: the vector part of `2 d r*`, with glam's SIMD quaternion product.
    #[inline]
    fn translation3a(self) -> Vec3A {
        Vec3A::from_vec4(Vec4::from(self.dual * self.real.conjugate())) * 2.0
    }
}

impl DDualQuat {
    #[inline]
    fn vector_kernel(self, v: DVec3) -> DVec3 {
        self.real.mul_vec3(v)
    }
}

impl DDualQuat {
    #[inline]
    fn point_kernel(self, p: DVec3) -> DVec3 {
        self.real.mul_vec3(p) + self.translation()
    }
    #[inline]
    fn inverse_point_kernel(self, p: DVec3) -> DVec3 {
        self.real.conjugate().mul_vec3(p - self.translation())
    }
}

/// The `Vec3A` forms of the f32 transforms, as glam's `Affine3A::transform_point3a` and
/// `Quat::mul_vec3a` (16-byte aligned vectors, SIMD where glam has it).
impl DualQuat {
    /// [`transform_point3`](Self::transform_point3) on a [`Vec3A`].
    #[inline]
    #[must_use]
    pub fn transform_point3a(self, p: Vec3A) -> Vec3A {
        self.real.mul_vec3a(p) + self.translation3a()
    }

    /// [`transform_vector3`](Self::transform_vector3) on a [`Vec3A`].
    #[inline]
    #[must_use]
    pub fn transform_vector3a(self, v: Vec3A) -> Vec3A {
        self.real.mul_vec3a(v)
    }

    /// [`inverse_transform_point3`](Self::inverse_transform_point3) on a [`Vec3A`].
    #[inline]
    #[must_use]
    pub fn inverse_transform_point3a(self, p: Vec3A) -> Vec3A {
        self.real.conjugate().mul_vec3a(p - self.translation3a())
    }

    /// [`inverse_transform_vector3`](Self::inverse_transform_vector3) on a [`Vec3A`].
    #[inline]
    #[must_use]
    pub fn inverse_transform_vector3a(self, v: Vec3A) -> Vec3A {
        self.real.conjugate().mul_vec3a(v)
    }
}

impl DualQuat {
    /// The same dual quaternion in f64.
    #[inline]
    #[must_use]
    pub fn as_ddualquat(self) -> DDualQuat {
        DDualQuat::from_real_dual(self.real.as_dquat(), self.dual.as_dquat())
    }
}

impl DDualQuat {
    /// The same dual quaternion rounded to f32.
    #[inline]
    #[must_use]
    pub fn as_dualquat(self) -> DualQuat {
        DualQuat::from_real_dual(self.real.as_quat(), self.dual.as_quat())
    }
}
