//! The ecosystem's traits, each behind its cargo feature (none is on by default).
//!
//! This file provides:
//! - `approx` (feature `approx`): `AbsDiffEq`, `RelativeEq` and `UlpsEq` for every algebra
//!   type, component by component (a [`DualQuat`]'s eight components, a [`Line`]'s direction
//!   and moment, a [`Screw`]'s axis and dual angle, ...), with `f32::EPSILON` / `f64::EPSILON`
//!   and 4 ulps as the defaults, as glam's own impls;
//! - `mint` (feature `mint`): a rigid motion from and to `(mint::Quaternion, mint::Vector3)`
//!   (rotation, translation); a [`Twist`] or a [`DualVec3`] from and to a pair of
//!   `mint::Vector3` (its two fields in order). glam's own mint conversions are switched on
//!   with it.
//!
//! `serde` (feature `serde`) is derived where each type is defined, with the field names as
//! they are (`real`/`dual`, `axis`/`angle`, `angular`/`linear`, `moment`/`force`; a line as
//! `direction`/`moment`, checked on the way in).

#[allow(unused_imports)]
use crate::{
    DDualQuat, DDualVec3, DLine, DScrew, DTwist, DWrench, Dual, DualQuat, DualVec3, Line, Screw,
    Twist, Wrench,
};

#[cfg(feature = "approx")]
mod approx_impls {
    use super::*;
    use approx::{AbsDiffEq, RelativeEq, UlpsEq};

    /// The components a type is compared by.
    trait Components<T, const N: usize> {
        fn components(&self) -> [T; N];
    }

    macro_rules! impl_approx {
        ($ty:ty, $t:ident, $n:literal, |$s:ident| $arr:expr) => {
            impl Components<$t, $n> for $ty {
                #[inline]
                fn components(&self) -> [$t; $n] {
                    let $s = self;
                    $arr
                }
            }
            impl AbsDiffEq for $ty {
                type Epsilon = $t;
                #[inline]
                fn default_epsilon() -> $t {
                    $t::EPSILON
                }
                #[inline]
                fn abs_diff_eq(&self, other: &Self, epsilon: $t) -> bool {
                    let (a, b) = (self.components(), other.components());
                    a.iter()
                        .zip(b.iter())
                        .all(|(x, y)| AbsDiffEq::abs_diff_eq(x, y, epsilon))
                }
            }
            impl RelativeEq for $ty {
                #[inline]
                fn default_max_relative() -> $t {
                    $t::EPSILON
                }
                #[inline]
                fn relative_eq(&self, other: &Self, epsilon: $t, max_relative: $t) -> bool {
                    let (a, b) = (self.components(), other.components());
                    a.iter()
                        .zip(b.iter())
                        .all(|(x, y)| RelativeEq::relative_eq(x, y, epsilon, max_relative))
                }
            }
            impl UlpsEq for $ty {
                #[inline]
                fn default_max_ulps() -> u32 {
                    4
                }
                #[inline]
                fn ulps_eq(&self, other: &Self, epsilon: $t, max_ulps: u32) -> bool {
                    let (a, b) = (self.components(), other.components());
                    a.iter()
                        .zip(b.iter())
                        .all(|(x, y)| UlpsEq::ulps_eq(x, y, epsilon, max_ulps))
                }
            }
        };
    }

    macro_rules! impl_approx_all {
        ($t:ident, $dq:ty, $dv:ty, $line:ty, $screw:ty, $twist:ty, $wrench:ty) => {
            impl_approx!(Dual<$t>, $t, 2, |s| [s.real, s.dual]);
            impl_approx!($dq, $t, 8, |s| s.to_array());
            impl_approx!($dv, $t, 6, |s| {
                let (a, b) = (s.real, s.dual);
                [a.x, a.y, a.z, b.x, b.y, b.z]
            });
            impl_approx!($line, $t, 6, |s| {
                let (a, b) = (s.direction(), s.moment());
                [a.x, a.y, a.z, b.x, b.y, b.z]
            });
            impl_approx!($screw, $t, 8, |s| {
                let (a, b) = (s.axis.direction(), s.axis.moment());
                [a.x, a.y, a.z, b.x, b.y, b.z, s.angle.real, s.angle.dual]
            });
            impl_approx!($twist, $t, 6, |s| s.to_array());
            impl_approx!($wrench, $t, 6, |s| {
                let (a, b) = (s.moment, s.force);
                [a.x, a.y, a.z, b.x, b.y, b.z]
            });
        };
    }

    impl_approx_all!(f32, DualQuat, DualVec3, Line, Screw, Twist, Wrench);
    impl_approx_all!(f64, DDualQuat, DDualVec3, DLine, DScrew, DTwist, DWrench);
}

#[cfg(feature = "mint")]
mod mint_impls {
    use super::*;
    use glam::{DQuat, DVec3, Quat, Vec3};

    macro_rules! impl_mint {
        ($t:ident, $dq:ident, $quat:ident, $vec:ident, $twist:ident, $dv:ident) => {
            impl From<(mint::Quaternion<$t>, mint::Vector3<$t>)> for $dq {
                /// `(rotation, translation)`: [`from_rotation_translation`]($dq::from_rotation_translation).
                #[inline]
                fn from((r, t): (mint::Quaternion<$t>, mint::Vector3<$t>)) -> Self {
                    Self::from_rotation_translation($quat::from(r), $vec::from(t))
                }
            }
            impl From<$dq> for (mint::Quaternion<$t>, mint::Vector3<$t>) {
                /// `(rotation(), translation())`.
                #[inline]
                fn from(q: $dq) -> Self {
                    (q.rotation().into(), q.translation().into())
                }
            }
            impl From<(mint::Vector3<$t>, mint::Vector3<$t>)> for $twist {
                /// `(angular, linear)`.
                #[inline]
                fn from((w, v): (mint::Vector3<$t>, mint::Vector3<$t>)) -> Self {
                    Self::new($vec::from(w), $vec::from(v))
                }
            }
            impl From<$twist> for (mint::Vector3<$t>, mint::Vector3<$t>) {
                /// `(angular, linear)`.
                #[inline]
                fn from(x: $twist) -> Self {
                    (x.angular.into(), x.linear.into())
                }
            }
            impl From<(mint::Vector3<$t>, mint::Vector3<$t>)> for $dv {
                /// `(real, dual)`.
                #[inline]
                fn from((a, b): (mint::Vector3<$t>, mint::Vector3<$t>)) -> Self {
                    Self::new($vec::from(a), $vec::from(b))
                }
            }
            impl From<$dv> for (mint::Vector3<$t>, mint::Vector3<$t>) {
                /// `(real, dual)`.
                #[inline]
                fn from(x: $dv) -> Self {
                    (x.real.into(), x.dual.into())
                }
            }
        };
    }

    impl_mint!(f32, DualQuat, Quat, Vec3, Twist, DualVec3);
    impl_mint!(f64, DDualQuat, DQuat, DVec3, DTwist, DDualVec3);
}
