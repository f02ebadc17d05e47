//! Compare a backend with the reference on your own data.
//!
//! Each function runs the same call on the [`Backend::Reference`] engine and on the chosen
//! backend (both serial), and reports the largest differences: absolute, relative to the
//! result, scaled by the inputs, in ULPs, and where; and the absolute error of the fast path
//! against the exact motion (the same call in f64 through [`DDualQuat`]).
//!
//! Read the absolute figures on georeferenced data: the engine is f32, whose spacing at 1e6
//! is 0.0625, so points at UTM-sized coordinates come out a few centimetres to 0.1 m from
//! the exact motion ([`max_abs_exact`](Report::max_abs_exact)) even though the relative error
//! is a few ULP. Such data wants a local origin, or f64.
//!
//! ```
//! use dualquat::{validate, Backend, DualQuat, Points};
//! use glam::{Quat, Vec3};
//!
//! let q = DualQuat::from_rotation_translation(Quat::from_rotation_y(1.0), Vec3::new(1.0, 2.0, 3.0));
//! let p = Points::from_vec3s(&(0..100).map(|i| Vec3::splat(i as f32)).collect::<Vec<_>>());
//! let r = validate::points(Backend::detect(), &q, &p)?;
//! assert!(r.meets_point_budget(), "{r}");
//! # Ok::<(), dualquat::Error>(())
//! ```

use crate::batch::{DualQuats, Points};
use crate::error::Error;
use crate::kernel::Backend;
use crate::{DDualQuat, DualQuat, Engine};
use glam::DVec3;

/// How far a backend's output is from the reference's.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Report {
    /// The backend compared.
    pub backend: Backend,
    /// Elements compared.
    pub len: usize,
    /// Components compared (3 a point, 8 a dual quaternion).
    pub components: usize,
    /// The largest `|fast − reference|` over all components (infinite when one of them is
    /// NaN and the other not).
    pub max_abs: f32,
    /// The largest distance in units in the last place (`u32::MAX` for a NaN mismatch). It
    /// is huge for results near zero (`1e-9` and `-1e-9` are a billion ULP apart), so judge
    /// accuracy by [`max_scaled`](Self::max_scaled); this tells how many bits agree on
    /// results well away from zero.
    pub max_ulp: u32,
    /// The element with the largest absolute difference; `None` when all agree exactly.
    pub worst_index: Option<usize>,
    /// The largest `|fast − reference|` divided by the element's scale: `max(1, |p|, |t|)`
    /// (input point, translation) for the point workloads, `max(1, largest |component| of the
    /// reference result)` for the dual-quaternion ones. the crate's budget for point
    /// transforms is `max_scaled <= 4 f32::EPSILON` ([`meets_point_budget`](Self::meets_point_budget)).
    pub max_scaled: f32,
    /// The largest `|fast − reference|` divided by the size of the reference result (the
    /// length of the point, or the largest |component| of the dual quaternion).
    pub max_rel: f32,
    /// The largest `|fast − exact|` over all components, where `exact` is the same call on
    /// the same (f32) inputs computed in f64: what the f32 path costs, in the data's units.
    pub max_abs_exact: f64,
}

impl Report {
    /// `true` when [`max_abs`](Self::max_abs) is at most `tol`.
    #[must_use]
    pub fn within(&self, tol: f32) -> bool {
        self.max_abs <= tol
    }

    /// `true` when [`max_scaled`](Self::max_scaled) is within the crate's point budget (ARCHITECTURE.md),
    /// `4 f32::EPSILON`.
    #[must_use]
    pub fn meets_point_budget(&self) -> bool {
        self.max_scaled <= 4.0 * f32::EPSILON
    }
}

impl core::fmt::Display for Report {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} vs reference over {} elements: max abs {:e}, max rel {:e}, max {} ulp, \
             max scaled {:.2} eps; vs exact (f64): max abs {:e}",
            self.backend,
            self.len,
            self.max_abs,
            self.max_rel,
            self.max_ulp,
            self.max_scaled / f32::EPSILON,
            self.max_abs_exact
        )?;
        if let Some(i) = self.worst_index {
            write!(f, ", worst at {i}")?;
        }
        Ok(())
    }
}

/// The distance in ULPs between two floats (0 for two NaNs, `u32::MAX` for one NaN).
#[must_use]
pub fn ulp_distance(a: f32, b: f32) -> u32 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => return 0,
        (true, false) | (false, true) => return u32::MAX,
        _ => {}
    }
    let key = |x: f32| {
        let i = x.to_bits() as i32;
        if i < 0 {
            i64::from(i32::MIN) - i64::from(i)
        } else {
            i64::from(i)
        }
    };
    (key(a) - key(b)).unsigned_abs().min(u64::from(u32::MAX)) as u32
}

/// The absolute difference (0 for two NaNs, infinite for one).
fn abs_diff(a: f32, b: f32) -> f32 {
    match (a.is_nan(), b.is_nan()) {
        (true, true) => 0.0,
        (true, false) | (false, true) => f32::INFINITY,
        _ if a == b => 0.0,
        _ => (a - b).abs(),
    }
}

struct Acc {
    r: Report,
}

impl Acc {
    fn new(backend: Backend, len: usize, per: usize) -> Self {
        Self {
            r: Report {
                backend,
                len,
                components: len * per,
                max_abs: 0.0,
                max_ulp: 0,
                worst_index: None,
                max_scaled: 0.0,
                max_rel: 0.0,
                max_abs_exact: 0.0,
            },
        }
    }

    fn add(&mut self, i: usize, fast: f32, reference: f32, scale: f32, size: f32, exact: f64) {
        let d = abs_diff(fast, reference);
        self.r.max_scaled = self.r.max_scaled.max(d / scale);
        if d > 0.0 {
            self.r.max_rel = self.r.max_rel.max(d / size.max(f32::MIN_POSITIVE));
        }
        let e = if exact.is_nan() && fast.is_nan() {
            0.0
        } else if exact.is_nan() || fast.is_nan() {
            f64::INFINITY
        } else {
            (f64::from(fast) - exact).abs()
        };
        self.r.max_abs_exact = self.r.max_abs_exact.max(e);
        if d > self.r.max_abs || (d > 0.0 && self.r.worst_index.is_none()) {
            self.r.max_abs = d;
            self.r.worst_index = Some(i);
        }
        self.r.max_ulp = self.r.max_ulp.max(ulp_distance(fast, reference));
    }

    fn points(
        mut self,
        fast: &Points,
        reference: &Points,
        scale: &dyn Fn(usize) -> f32,
        exact: &dyn Fn(usize) -> DVec3,
    ) -> Report {
        for i in 0..fast.len() {
            let (f, r) = (
                fast.get(i).unwrap_or_default(),
                reference.get(i).unwrap_or_default(),
            );
            let (s, size, x) = (scale(i).max(1.0), r.length(), exact(i));
            for k in 0..3 {
                self.add(i, f[k], r[k], s, size, x[k]);
            }
        }
        self.r
    }

    fn dqs(
        mut self,
        fast: &DualQuats,
        reference: &DualQuats,
        exact: &dyn Fn(usize) -> DDualQuat,
    ) -> Report {
        for i in 0..fast.len() {
            let (f, r) = (
                xyzw8(fast.get(i).unwrap_or(DualQuat::ZERO)),
                xyzw8(reference.get(i).unwrap_or(DualQuat::ZERO)),
            );
            let e = exact(i);
            let x = [e.real.to_array(), e.dual.to_array()].concat();
            let size = r.iter().fold(0f32, |m, v| m.max(v.abs()));
            for k in 0..8 {
                self.add(i, f[k], r[k], size.max(1.0), size, x[k]);
            }
        }
        self.r
    }
}

fn engines(backend: Backend) -> Result<(Engine, Engine), Error> {
    let e = Engine::new().serial();
    Ok((
        e.with_backend(Backend::Reference)?,
        e.with_backend(backend)?,
    ))
}

/// [`Engine::transform_points`] on `backend` against the reference.
pub fn points(backend: Backend, q: &DualQuat, p: &Points) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (Points::zeros(p.len()), Points::zeros(p.len()));
    f.transform_points(q, p, &mut a)?;
    r.transform_points(q, p, &mut b)?;
    let t = q.translation().length();
    let pl = |i: usize| p.get(i).map_or(0.0, |v| v.length()).max(t);
    let q64 = q.as_ddualquat();
    let ex = |i: usize| q64.transform_point3(p.get(i).unwrap_or_default().as_dvec3());
    Ok(Acc::new(backend, p.len(), 3).points(&a, &b, &pl, &ex))
}

/// [`Engine::transform_vectors_in_place`] on `backend` against the reference.
pub fn vectors(backend: Backend, q: &DualQuat, v: &Points) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (v.clone(), v.clone());
    f.transform_vectors_in_place(q, &mut a)?;
    r.transform_vectors_in_place(q, &mut b)?;
    let vl = |i: usize| v.get(i).map_or(0.0, |x| x.length());
    let q64 = q.as_ddualquat();
    let ex = |i: usize| q64.transform_vector3(v.get(i).unwrap_or_default().as_dvec3());
    Ok(Acc::new(backend, v.len(), 3).points(&a, &b, &vl, &ex))
}

/// [`Engine::transform_points_each`] on `backend` against the reference.
pub fn points_each(backend: Backend, q: &DualQuats, p: &Points) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (Points::zeros(p.len()), Points::zeros(p.len()));
    f.transform_points_each(q, p, &mut a)?;
    r.transform_points_each(q, p, &mut b)?;
    let pl = |i: usize| {
        let t = q.get(i).map_or(0.0, |d| d.translation().length());
        p.get(i).map_or(0.0, |v| v.length()).max(t)
    };
    let ex = |i: usize| {
        let d = q.get(i).unwrap_or(DualQuat::ZERO).as_ddualquat();
        d.transform_point3(p.get(i).unwrap_or_default().as_dvec3())
    };
    Ok(Acc::new(backend, p.len(), 3).points(&a, &b, &pl, &ex))
}

/// [`Engine::compose`] on `backend` against the reference.
pub fn compose(backend: Backend, x: &DualQuats, y: &DualQuats) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (DualQuats::zeros(x.len()), DualQuats::zeros(x.len()));
    f.compose(x, y, &mut a)?;
    r.compose(x, y, &mut b)?;
    let ex = |i: usize| d64(x, i) * d64(y, i);
    Ok(Acc::new(backend, x.len(), 8).dqs(&a, &b, &ex))
}

/// [`Engine::normalize`] on `backend` against the reference.
pub fn normalize(backend: Backend, x: &DualQuats) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (DualQuats::zeros(x.len()), DualQuats::zeros(x.len()));
    f.normalize(x, &mut a)?;
    r.normalize(x, &mut b)?;
    let ex = |i: usize| d64(x, i).normalize();
    Ok(Acc::new(backend, x.len(), 8).dqs(&a, &b, &ex))
}

/// [`Engine::inverse`] on `backend` against the reference.
pub fn inverse(backend: Backend, x: &DualQuats) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (DualQuats::zeros(x.len()), DualQuats::zeros(x.len()));
    f.inverse(x, &mut a)?;
    r.inverse(x, &mut b)?;
    let ex = |i: usize| d64(x, i).inverse();
    Ok(Acc::new(backend, x.len(), 8).dqs(&a, &b, &ex))
}

/// [`Engine::sclerp`] on `backend` against the reference.
pub fn sclerp(backend: Backend, x: &DualQuats, y: &DualQuats, t: f32) -> Result<Report, Error> {
    let (r, f) = engines(backend)?;
    let (mut a, mut b) = (DualQuats::zeros(x.len()), DualQuats::zeros(x.len()));
    f.sclerp(x, y, t, &mut a)?;
    r.sclerp(x, y, t, &mut b)?;
    let ex = |i: usize| d64(x, i).sclerp(d64(y, i), f64::from(t));
    Ok(Acc::new(backend, x.len(), 8).dqs(&a, &b, &ex))
}

/// The 8 components in glam order (real x y z w, dual x y z w).
fn xyzw8(q: DualQuat) -> [f32; 8] {
    let (r, d) = (q.real.to_array(), q.dual.to_array());
    [r[0], r[1], r[2], r[3], d[0], d[1], d[2], d[3]]
}

/// Element `i` of `q` in f64.
fn d64(q: &DualQuats, i: usize) -> DDualQuat {
    q.get(i).unwrap_or(DualQuat::ZERO).as_ddualquat()
}
