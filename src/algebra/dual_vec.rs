//! Dual vectors `v + ε w` of Euclidean 3-vectors (source §2).
//!
//! This file provides [`DualVec3`] (f32) and [`DDualVec3`] (f64), generated from one macro body:
//! - sum and difference (source §2.2), product with a dual number (§2.3);
//! - the dual dot product (§2.4) and the dual cross product (§2.5);
//! - the bivector of a line, `v + ε (r × v)` (§2.6, the source's `dualquat_vec_rad`), and the
//!   point of its line closest to the origin (the source's `dualquat_getRad`).
//!
//! A dual vector carries no invariant: its real part need not be a unit vector. For a line
//! with a unit direction use [`Line`](crate::Line) / [`DLine`](crate::DLine).

use crate::algebra::dual::Dual;
use core::ops::{Add, Mul, Neg, Sub};
use glam::{DVec3, Vec3};

macro_rules! impl_dual_vec {
    ($name:ident, $vec:ident, $t:ident) => {
        /// A dual vector `real + ε dual` of 3-vectors (source §2.1). When it describes a line
        /// (a bivector), `real` is the direction and `dual` the moment about the origin.
        #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[repr(C)]
        pub struct $name {
            /// The real part `v`.
            pub real: $vec,
            /// The dual part `w`.
            pub dual: $vec,
        }

        impl $name {
            /// `0 + ε 0`.
            pub const ZERO: Self = Self::new($vec::ZERO, $vec::ZERO);

            /// The dual vector `real + ε dual`.
            #[inline]
            #[must_use]
            pub const fn new(real: $vec, dual: $vec) -> Self {
                Self { real, dual }
            }

            /// The bivector of the line along `direction` through `point`:
            /// `direction + ε (point × direction)` (source §2.6, `dualquat_vec_rad`).
            /// `direction` is kept as given (not normalised).
            #[inline]
            #[must_use]
            pub fn from_point_direction(point: $vec, direction: $vec) -> Self {
                Self::new(direction, point.cross(direction))
            }

            /// The product with a dual number, `a v + ε (a w + b v)` (source §2.3).
            #[inline]
            #[must_use]
            pub fn scale(self, d: Dual<$t>) -> Self {
                Self::new(self.real * d.real, self.dual * d.real + self.real * d.dual)
            }

            /// The dual dot product `v₁·v₂ + ε (v₁·w₂ + w₁·v₂)` (source §2.4).
            /// ```
            /// # use dualquat::{DDualVec3, Dual};
            /// # use glam::DVec3;
            /// let a = DDualVec3::new(DVec3::X, DVec3::new(0.0, 1.0, 0.0));
            /// let b = DDualVec3::new(DVec3::new(1.0, 2.0, 0.0), DVec3::new(3.0, 0.0, 0.0));
            /// // 1 + ε (1·3 + 1·2)
            /// assert_eq!(a.dot(b), Dual::new(1.0, 5.0));
            /// ```
            #[inline]
            #[must_use]
            pub fn dot(self, rhs: Self) -> Dual<$t> {
                Dual::new(
                    self.real.dot(rhs.real),
                    self.real.dot(rhs.dual) + self.dual.dot(rhs.real),
                )
            }

            /// The dual cross product `v₁×v₂ + ε (v₁×w₂ + w₁×v₂)` (source §2.5); it does not
            /// commute.
            /// ```
            /// # use dualquat::DDualVec3;
            /// # use glam::DVec3;
            /// let a = DDualVec3::new(DVec3::X, DVec3::ZERO);
            /// let b = DDualVec3::new(DVec3::Y, DVec3::Z);
            /// let c = a.cross(b); // x × y + ε (x × z + 0)
            /// assert_eq!(c, DDualVec3::new(DVec3::Z, -DVec3::Y));
            /// assert_eq!(b.cross(a), -c);
            /// ```
            #[inline]
            #[must_use]
            pub fn cross(self, rhs: Self) -> Self {
                Self::new(
                    self.real.cross(rhs.real),
                    self.real.cross(rhs.dual) + self.dual.cross(rhs.real),
                )
            }

            /// The dual length `|v| + ε (v·w)/|v|`, the square root of `self · self`.
            #[inline]
            #[must_use]
            pub fn length(self) -> Dual<$t> {
                self.dot(self).sqrt()
            }

            /// The point of the line `v + ε w` closest to the origin, `v × w / |v|²` (the
            /// source's `dualquat_getRad`). A zero real part gives NaN components.
            /// ```
            /// # use dualquat::DDualVec3;
            /// # use glam::DVec3;
            /// // The source's case 3: P = (10, 0, 0) + ε (0, 15, −20) gives R = (0, 2, 1.5).
            /// let p = DDualVec3::new(DVec3::new(10.0, 0.0, 0.0), DVec3::new(0.0, 15.0, -20.0));
            /// assert_eq!(p.closest_point_to_origin(), DVec3::new(0.0, 2.0, 1.5));
            /// ```
            #[inline]
            #[must_use]
            pub fn closest_point_to_origin(self) -> $vec {
                self.real.cross(self.dual) / self.real.length_squared()
            }

            /// `true` when all six components are finite.
            #[inline]
            #[must_use]
            pub fn is_finite(self) -> bool {
                self.real.is_finite() && self.dual.is_finite()
            }
        }

        impl Add for $name {
            type Output = Self;
            /// Source §2.2.
            #[inline]
            fn add(self, rhs: Self) -> Self {
                Self::new(self.real + rhs.real, self.dual + rhs.dual)
            }
        }
        impl Sub for $name {
            type Output = Self;
            #[inline]
            fn sub(self, rhs: Self) -> Self {
                Self::new(self.real - rhs.real, self.dual - rhs.dual)
            }
        }
        impl Neg for $name {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self::new(-self.real, -self.dual)
            }
        }
        impl Mul<Dual<$t>> for $name {
            type Output = Self;
            #[inline]
            fn mul(self, rhs: Dual<$t>) -> Self {
                self.scale(rhs)
            }
        }
        impl Mul<$name> for Dual<$t> {
            type Output = $name;
            #[inline]
            fn mul(self, rhs: $name) -> $name {
                rhs.scale(self)
            }
        }
        impl Mul<$t> for $name {
            type Output = Self;
            #[inline]
            fn mul(self, rhs: $t) -> Self {
                Self::new(self.real * rhs, self.dual * rhs)
            }
        }
    };
}

impl_dual_vec!(DualVec3, Vec3, f32);
impl_dual_vec!(DDualVec3, DVec3, f64);
