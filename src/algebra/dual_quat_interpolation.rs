//! The screw (Lie-group) logarithm, exponential and power of dual quaternions, ScLERP, nlerp
//! and Kavan's dual-quaternion linear blending.
//!
//! This file provides, for [`DualQuat`] and [`DDualQuat`] from one macro body:
//! - `ln`: `ln Q̂ = ½ θ̂ ŝ`, a pure dual quaternion, with θ in `[0, π]` (for `real.w < 0` the
//!   same motion `−Q̂` is used);
//! - `exp`, its inverse, and `powf(t) = exp(t ln Q̂)`: the screw motion `t θ̂` about the same
//!   axis;
//! - `sclerp` (`a (a⁻¹ b)^t`, shortest path) with `try_sclerp`, and `nlerp`;
//! - `blend`: Kavan's DLB, each influence's sign aligned to the first influence with a
//!   non-zero weight, weighted sum, normalised.
//!
//! The functions `k(φ) = φ / sin φ`, `h(φ) = (sin φ − φ cos φ)/sin³ φ`, `sinc φ` and
//! `g(φ) = (φ cos φ − sin φ)/φ³` have removable singularities at φ = 0; below a small φ they
//! are evaluated from their Taylor series, so the identity, tiny rotations and pure
//! translations are exact, not NaN. (Derivation: write `Q̂ = cos φ̂ + sin φ̂ ŝ` with the dual
//! half-angle `φ̂ = φ + ε φ'`; the dual part of each function follows from `f(a + εb) = f(a) +
//! ε b f'(a)` and, for a unit dual quaternion, `φ' sin φ = −dual.w`.)

use crate::algebra::dual_quat::{DDualQuat, DualQuat};
use glam::{DQuat, DVec3, Quat, Vec3};

/// What [`blend`] needs of a dual quaternion type; implemented by [`DualQuat`] and
/// [`DDualQuat`] only.
pub trait Blend: Sized + Copy + sealed::Sealed {
    /// The weight type (`f32` or `f64`).
    type Scalar: Copy;
    /// Kavan's dual-quaternion linear blend of weighted dual quaternions; see [`blend`].
    #[must_use]
    fn blend(influences: &[(Self::Scalar, Self)]) -> Option<Self>;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::DualQuat {}
    impl Sealed for super::DDualQuat {}
}

/// Kavan's dual-quaternion linear blending (DLB) of weighted unit dual quaternions: every
/// influence is negated where its real part points away from that of the first influence with
/// a non-zero weight (antipodality), the weighted sum is taken, and it is normalised.
///
/// Returns `None` when `influences` is empty, the weights sum to zero, a weight is not finite,
/// or the blended real part is zero.
///
/// ```
/// use dualquat::{blend, DDualQuat};
/// use glam::{DQuat, DVec3};
/// let a = DDualQuat::from_translation(DVec3::new(2.0, 0.0, 0.0));
/// let b = -DDualQuat::from_translation(DVec3::new(4.0, 0.0, 0.0)); // the same motion, negated
/// let m = blend(&[(0.5, a), (0.5, b)]).unwrap();
/// assert!(m.translation().abs_diff_eq(DVec3::new(3.0, 0.0, 0.0), 1e-12));
/// assert_eq!(blend::<DDualQuat>(&[(0.0, a)]), None);
/// ```
#[inline]
#[must_use]
pub fn blend<Q: Blend>(influences: &[(Q::Scalar, Q)]) -> Option<Q> {
    Q::blend(influences)
}

macro_rules! impl_dual_quat_interpolation {
    ($dq:ident, $quat:ident, $vec:ident, $t:ident, $series:expr) => {
        impl $dq {
            /// Below this half-angle the removable singularities are evaluated by series.
            const SERIES_EPSILON: $t = $series;

            /// The screw logarithm `ln Q̂ = ½ θ̂ ŝ = ½ (θ n) + ε ½ (θ m + d n)`: a pure dual
            /// quaternion (both w components zero), with θ in `[0, π]`. `self` is normalised
            /// first; for `real.w < 0` the same motion `−Q̂` is used, so `exp(ln Q̂)` is `Q̂` or
            /// `−Q̂`. The identity gives zero; a pure translation `t` gives `ε ½ t`.
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::{DQuat, DVec3};
            /// let q = DDualQuat::from_rotation_translation(DQuat::from_rotation_x(1.0), DVec3::new(0.0, 1.0, 2.0));
            /// assert!(q.ln().exp().same_motion(q, 1e-12));
            /// ```
            #[must_use]
            pub fn ln(self) -> Self {
                let (a, b, _) = self.normalize().ln_parts();
                Self::from_real_dual(
                    $quat::from_xyzw(a.x, a.y, a.z, 0.0),
                    $quat::from_xyzw(b.x, b.y, b.z, 0.0),
                )
            }

            /// The vector parts `(a, b)` of the screw logarithm of a unit dual quaternion (no
            /// normalisation here; `−Q̂` taken for `real.w < 0`) and the half-angle `φ = |a|`.
            #[inline]
            fn ln_parts(self) -> ($vec, $vec, $t) {
                let q = if self.real.w < 0.0 { -self } else { self };
                let (r, d) = (q.real, q.dual);
                let rv = $vec::new(r.x, r.y, r.z);
                let dv = $vec::new(d.x, d.y, d.z);
                let s = rv.length();
                let c = r.w;
                let phi = s.atan2(c);
                let (k, h) = if phi < Self::SERIES_EPSILON {
                    let u = phi * phi;
                    (
                        1.0 + u / 6.0 + 7.0 * u * u / 360.0,
                        1.0 / 3.0 + 2.0 * u / 15.0 + 2.0 * u * u / 63.0,
                    )
                } else {
                    let inv = 1.0 / s;
                    (phi * inv, (s - phi * c) * (inv * inv * inv))
                };
                (rv * k, dv * k - rv * (h * d.w), phi)
            }

            /// The exponential. For a pure dual quaternion `ξ = a + ε b` (w components zero)
            /// it is the unit dual quaternion `cos φ̂ + sinc(φ̂) ξ` with the dual angle
            /// `φ̂ = |a| + ε (a·b)/|a|`; non-zero w components `w + ε w'` scale the result by
            /// `e^w (1 + ε w')`.
            #[must_use]
            pub fn exp(self) -> Self {
                let a = $vec::new(self.real.x, self.real.y, self.real.z);
                let b = $vec::new(self.dual.x, self.dual.y, self.dual.z);
                let mut q = Self::exp_pure(a, b, a.length());
                let (wr, wd) = (self.real.w, self.dual.w);
                if wr != 0.0 || wd != 0.0 {
                    let alpha = wr.exp();
                    q = Self::from_real_dual(
                        q.real * alpha,
                        q.dual * alpha + q.real * (alpha * wd),
                    );
                }
                q
            }

            /// The exponential of the pure dual quaternion `a + ε b` with `phi = |a|` given.
            #[inline]
            fn exp_pure(a: $vec, b: $vec, phi: $t) -> Self {
                let ab = a.dot(b);
                let (sn, cs) = phi.sin_cos();
                let (sinc, g) = if phi < Self::SERIES_EPSILON {
                    let u = phi * phi;
                    (
                        1.0 - u / 6.0 + u * u / 120.0,
                        -1.0 / 3.0 + u / 30.0 - u * u / 840.0,
                    )
                } else {
                    let inv = 1.0 / phi;
                    (sn * inv, (phi * cs - sn) * (inv * inv * inv))
                };
                let rv = a * sinc;
                let dv = b * sinc + a * (ab * g);
                Self::from_real_dual(
                    $quat::from_xyzw(rv.x, rv.y, rv.z, cs),
                    $quat::from_xyzw(dv.x, dv.y, dv.z, -ab * sinc),
                )
            }

            /// `exp(t ln Q̂)` of a unit dual quaternion, without normalising it and with the
            /// half-angle of the power taken as `|t| φ` (no second square root).
            #[inline]
            fn pow_unit(self, t: $t) -> Self {
                let (a, b, phi) = self.ln_parts();
                Self::exp_pure(a * t, b * t, phi * t.abs())
            }

            /// `exp(t ln Q̂)`: the screw motion of `t θ̂` about the same axis (θ in `[0, π]`,
            /// so `powf(1)` is `Q̂` or `−Q̂`, `powf(0)` is the identity and `powf(½)` composed
            /// with itself is the motion).
            #[inline]
            #[must_use]
            pub fn powf(self, t: $t) -> Self {
                self.normalize().pow_unit(t)
            }

            /// Screw linear interpolation `a (a⁻¹ b)^t` along the shortest path (`rhs` is
            /// negated when `real·real < 0`), for unit `self` and `rhs`: constant linear and
            /// angular speed along one screw; `t = 0` gives `self`, `t = 1` gives `±rhs`.
            /// Non-finite inputs propagate as NaN; see [`try_sclerp`](Self::try_sclerp).
            ///
            /// ```
            /// # use dualquat::DDualQuat;
            /// # use glam::{DQuat, DVec3};
            /// let a = DDualQuat::IDENTITY;
            /// let b = DDualQuat::from_rotation_translation(DQuat::from_rotation_z(1.0), DVec3::new(0.0, 0.0, 4.0));
            /// let m = a.sclerp(b, 0.5);
            /// assert!((m * m).same_motion(b, 1e-12));
            /// ```
            #[inline]
            #[must_use]
            pub fn sclerp(self, rhs: impl core::borrow::Borrow<Self>, t: $t) -> Self {
                let rhs = *rhs.borrow();
                let b = if self.real.dot(rhs.real) < 0.0 {
                    -rhs
                } else {
                    rhs
                };
                // The relative motion of two unit dual quaternions is a unit one: no
                // normalisation before its power.
                self * (self.conjugate() * b).pow_unit(t)
            }

            /// [`sclerp`](Self::sclerp), or `None` when an input is not finite or a real part
            /// is zero (both are normalised first).
            #[inline]
            #[must_use]
            pub fn try_sclerp(self, rhs: impl core::borrow::Borrow<Self>, t: $t) -> Option<Self> {
                if !t.is_finite() {
                    return None;
                }
                let a = self.try_normalize()?;
                let b = rhs.borrow().try_normalize()?;
                let m = a.sclerp(b, t);
                m.is_finite().then_some(m)
            }

            /// Normalised linear interpolation `normalize((1 − t) a + t b)`, `rhs` negated when
            /// `real·real < 0`: cheaper than [`sclerp`](Self::sclerp), not constant speed.
            #[inline]
            #[must_use]
            pub fn nlerp(self, rhs: impl core::borrow::Borrow<Self>, t: $t) -> Self {
                let rhs = *rhs.borrow();
                let b = if self.real.dot(rhs.real) < 0.0 {
                    -rhs
                } else {
                    rhs
                };
                (self * (1.0 - t) + b * t).normalize()
            }

            /// Kavan's dual-quaternion linear blend; see the free function [`blend`].
            #[inline]
            #[must_use]
            pub fn blend(influences: &[($t, Self)]) -> Option<Self> {
                let pivot = match influences.first() {
                    Some(&(w, q)) if w != 0.0 => q.real,
                    _ => influences.iter().find(|(w, _)| *w != 0.0)?.1.real,
                };
                let zero = $quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
                let (mut r, mut d) = (zero, zero);
                let mut wsum: $t = 0.0;
                for &(w, q) in influences {
                    let sw = if q.real.dot(pivot) < 0.0 { -w } else { w };
                    r += q.real * sw;
                    d += q.dual * sw;
                    wsum += w;
                }
                // A NaN or infinite weight shows in their sum (as does a sum that overflows),
                // a NaN or infinite real part in |r|², a dual part (or an |r| so small that
                // 1/|r|³ overflows) in the normalised dual part. The normalisation is
                // `normalize`'s, with |r|² reused.
                let n2 = r.length_squared();
                if !wsum.is_finite() || wsum == 0.0 || !(n2 > 0.0 && n2.is_finite()) {
                    return None;
                }
                let inv = 1.0 / n2.sqrt();
                let rd = r.dot(d);
                let dual = d * inv - r * (rd * inv * inv * inv);
                dual.is_finite()
                    .then(|| Self::from_real_dual(r * inv, dual))
            }
        }

        impl Blend for $dq {
            type Scalar = $t;
            #[inline]
            fn blend(influences: &[($t, Self)]) -> Option<Self> {
                $dq::blend(influences)
            }
        }
    };
}

impl_dual_quat_interpolation!(DualQuat, Quat, Vec3, f32, 0.1);
impl_dual_quat_interpolation!(DDualQuat, DQuat, DVec3, f64, 1e-3);
