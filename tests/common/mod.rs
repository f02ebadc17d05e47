//! Shared helpers of the property tests: widening to f64, an f64 dual quaternion built on glam
//! alone (the test's own arithmetic, independent of the crate), and independent f64 closed
//! forms of screw motions.

#![allow(dead_code)]

use glam::{DQuat, DVec3, Quat, Vec3};

/// Widening to f64 and narrowing back, so that one test body serves both float types and the
/// independent computations run in f64.
pub trait Prec: Copy + core::fmt::Debug {
    /// The f64 counterpart.
    type W: Copy + core::fmt::Debug;
    /// Exact conversion to f64.
    fn wide(self) -> Self::W;
    /// Rounding from f64.
    fn narrow(w: Self::W) -> Self;
}

impl Prec for f32 {
    type W = f64;
    fn wide(self) -> f64 {
        f64::from(self)
    }
    fn narrow(w: f64) -> f32 {
        w as f32
    }
}
impl Prec for f64 {
    type W = f64;
    fn wide(self) -> f64 {
        self
    }
    fn narrow(w: f64) -> f64 {
        w
    }
}
impl Prec for Vec3 {
    type W = DVec3;
    fn wide(self) -> DVec3 {
        self.as_dvec3()
    }
    fn narrow(w: DVec3) -> Vec3 {
        w.as_vec3()
    }
}
impl Prec for DVec3 {
    type W = DVec3;
    fn wide(self) -> DVec3 {
        self
    }
    fn narrow(w: DVec3) -> DVec3 {
        w
    }
}
impl Prec for Quat {
    type W = DQuat;
    fn wide(self) -> DQuat {
        self.as_dquat()
    }
    fn narrow(w: DQuat) -> Quat {
        w.as_quat()
    }
}
impl Prec for DQuat {
    type W = DQuat;
    fn wide(self) -> DQuat {
        self
    }
    fn narrow(w: DQuat) -> DQuat {
        w
    }
}

/// Largest absolute component difference of two f64 vectors; NaN if any component is NaN
/// (`f64::max` would drop it).
pub fn err_v64(a: DVec3, b: DVec3) -> f64 {
    let d = a - b;
    nanmax(nanmax(d.x.abs(), d.y.abs()), d.z.abs())
}

/// `max` that propagates NaN.
pub fn nanmax(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// An f64 dual quaternion `r + ε d` as two glam quaternions, with its product written here
/// from source §4.3 on glam's Hamilton product.
#[derive(Clone, Copy, Debug)]
pub struct Dq64 {
    /// Real part.
    pub r: DQuat,
    /// Dual part.
    pub d: DQuat,
}

const ZQ: DQuat = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);

impl Dq64 {
    /// The identity.
    pub const ONE: Self = Self {
        r: DQuat::IDENTITY,
        d: ZQ,
    };

    /// `Q1 Q2 + ε (Q1 Q2' + Q1' Q2)`.
    pub fn mul(self, o: Self) -> Self {
        Self {
            r: self.r * o.r,
            d: self.r * o.d + self.d * o.r,
        }
    }

    /// Sum.
    pub fn add(self, o: Self) -> Self {
        Self {
            r: self.r + o.r,
            d: self.d + o.d,
        }
    }

    /// Product with a real number.
    pub fn scale(self, s: f64) -> Self {
        Self {
            r: self.r * s,
            d: self.d * s,
        }
    }

    /// Negation.
    pub fn neg(self) -> Self {
        self.scale(-1.0)
    }

    /// The exponential by its power series `Σ xⁿ/n!`: the definition, nothing else. Converges
    /// to f64 precision for the arguments used here (|x| ≲ 4).
    pub fn exp_series(self) -> Self {
        let mut term = Self::ONE;
        let mut sum = Self::ONE;
        for n in 1..80 {
            term = term.mul(self).scale(1.0 / f64::from(n));
            sum = sum.add(term);
        }
        sum
    }

    /// Translation `2 d r*` of a rigid motion.
    pub fn translation(self) -> DVec3 {
        (self.d * self.r.conjugate()).xyz() * 2.0
    }

    /// Divides by the dual-number norm (DESIGN "Precise meanings"), written out here.
    pub fn normalize_dual(self) -> Self {
        let n = self.r.length();
        let rd = self.r.dot(self.d);
        Self {
            r: self.r * (1.0 / n),
            d: self.d * (1.0 / n) - self.r * (rd / (n * n * n)),
        }
    }

    /// Largest component difference to `o` or to `-o` (the same rigid motion).
    pub fn motion_err(self, o: Self) -> f64 {
        let e = |a: Self, b: Self| {
            let dr = a.r - b.r;
            let dd = a.d - b.d;
            [dr.x, dr.y, dr.z, dr.w, dd.x, dd.y, dd.z, dd.w]
                .into_iter()
                .fold(0.0, |m, x| nanmax(m, x.abs()))
        };
        let (p, n) = (e(self, o), e(self, o.neg()));
        if p.is_nan() || n.is_nan() {
            f64::NAN
        } else {
            p.min(n)
        }
    }
}

/// The screw parameters of the rigid motion `q` computed here: θ = 2 atan2(|v|, w) in [0, π]
/// (after taking `-q` when w < 0), the translation `d` along the rotation axis (|t| for a pure
/// translation), and `sin(θ/2)`, which says how well the axis is defined.
pub fn screw_params64(q: Dq64) -> (f64, f64, f64) {
    let q = if q.r.w < 0.0 { q.neg() } else { q };
    let q = q.normalize_dual();
    let v = q.r.xyz();
    let s = v.length();
    let t = q.translation();
    let theta = 2.0 * s.atan2(q.r.w);
    let d = if s > 0.0 { t.dot(v / s) } else { t.length() };
    (theta, d, s)
}

/// The screw motion `(r, t)` raised to the power τ, in closed form (f64), independent of the
/// crate: rotation `τ θ` about the screw axis (θ in [0, π], `-r` taken when w < 0) and
/// translation `τ d` along it. With the axis direction `n`, `u = t⊥`, `v = n × u` and the axis
/// point `c = ½ (u + cot(θ/2) v)`, the translation of the power is
/// `(I − R(τθ)) c + τ d n = ½ [(1 − cos β) u − sin β v + κ (1 − cos β) v + κ sin β u] + τ d n`
/// with `β = τ θ`, `κ = cot(θ/2)`: no cancellation as θ → 0 (κ sin β → 2τ).
pub fn screw_power64(r: DQuat, t: DVec3, tau: f64) -> (DQuat, DVec3) {
    let r = r.normalize();
    let r = if r.w < 0.0 { -r } else { r };
    let v = r.xyz();
    let s = v.length();
    if s == 0.0 {
        return (DQuat::IDENTITY, t * tau);
    }
    let n = v / s;
    let half = s.atan2(r.w);
    let theta = 2.0 * half;
    let d = t.dot(n);
    let u = t - n * d;
    let w = n.cross(u);
    let beta = tau * theta;
    let (sb, _) = beta.sin_cos();
    let one_minus_cb = 2.0 * (0.5 * beta).sin().powi(2);
    let kappa = half.cos() / half.sin();
    let tt = (u * one_minus_cb - w * sb + w * (kappa * one_minus_cb) + u * (kappa * sb)) * 0.5
        + n * (tau * d);
    (DQuat::from_axis_angle(n, beta), tt)
}

/// The screw logarithm `½ θ̂ ŝ` of the motion `(r, t)` in closed form (f64): real part
/// `½ θ n`, dual part `½ (θ m + d n)` with `θ m = θ c × n = ½ θ (t⊥ × n) + (θ/2) cot(θ/2) t⊥`.
/// `-r` is taken when w < 0 (as the crate's contract says).
pub fn ln_closed64(r: DQuat, t: DVec3) -> (DVec3, DVec3) {
    let r = r.normalize();
    let r = if r.w < 0.0 { -r } else { r };
    let v = r.xyz();
    let s = v.length();
    if s == 0.0 {
        return (DVec3::ZERO, t * 0.5);
    }
    let n = v / s;
    let half = s.atan2(r.w);
    let tpar = n * t.dot(n);
    let tperp = t - tpar;
    let f = half / half.tan();
    (n * half, (tperp.cross(n) * half + tperp * f + tpar) * 0.5)
}

/// The motion `x ↦ r x r* + t` applied to `p` (f64, glam only).
pub fn apply64(r: DQuat, t: DVec3, p: DVec3) -> DVec3 {
    r.mul_vec3(p) + t
}
