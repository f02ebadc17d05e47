//! [`Engine`]: the batch entry points, with the backend and the parallelism chosen once per
//! call.

use crate::batch::{flat_vec3s, flat_vec3s_mut, flat_xyz, flat_xyz_mut, DualQuats, Points};
use crate::error::{check_len, strided_window, Error};
use crate::kernel::workloads::{self as w, DqOp};
use crate::kernel::{Affine, Backend, Isa, STREAM_MIN_BYTES};
use crate::par::{self, Cost, Policy, Strided, Triples};
use crate::DualQuat;
use core::time::Duration;
use glam::Vec3;

/// Runs batch calls on one [`Backend`], serially or split across cores.
///
/// Every entry point checks the lengths of its arguments first and returns
/// [`Error::LengthMismatch`] without touching the output when they disagree; NaN in the data
/// propagates to the elements it touches and never panics. The backend is fixed when the
/// engine is built (the CPU is asked then, and never again by a call); each call dispatches
/// once, into a copy of the whole call compiled for that backend.
///
/// A parallel engine splits a call across rayon's threads only when the call's estimated
/// serial time (its bytes and its arithmetic per element, per workload) reaches the
/// [threshold](Self::with_parallel_threshold); the calling thread then works too, and never
/// waits for a worker to wake up. Parallel results are bit-identical to serial ones.
///
/// ```
/// use dualquat::{DualQuat, Engine, Points};
/// use glam::{Quat, Vec3};
///
/// let q = DualQuat::from_rotation_translation(Quat::from_rotation_z(core::f32::consts::FRAC_PI_2),
///                                             Vec3::new(1.0, 0.0, 0.0));
/// let src = Points::from_vec3s(&[Vec3::X, Vec3::Y]);
/// let mut dst = Points::zeros(2);
/// Engine::new().transform_points(&q, &src, &mut dst)?;
/// assert!(dst.get(0).unwrap().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
/// # Ok::<(), dualquat::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Engine {
    isa: Isa,
    policy: Policy,
}

const DEFAULT_POLICY: Policy = Policy {
    parallel: true,
    threshold_ns: None,
    spin_ns: None,
};

/// `DUALQUAT_BACKEND` read once per process for [`Engine::new`].
fn env_isa() -> Isa {
    static ENV: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *ENV.get_or_init(|| {
        Backend::from_env()
            .ok()
            .and_then(Isa::new)
            .unwrap_or_else(Isa::detected)
    })
}

// Per-element costs of each workload (bytes read + written, arithmetic), for the parallel
// decision: see `par::Cost`.
const POINTS: Cost = Cost { bytes: 24, ns: 0.1 };
const EACH: Cost = Cost { bytes: 56, ns: 0.5 };
const COMPOSE: Cost = Cost { bytes: 96, ns: 0.6 };
const DQ_MAP: Cost = Cost { bytes: 64, ns: 0.6 };
const SCLERP: Cost = Cost {
    bytes: 96,
    ns: 12.0,
};
const AOS: Cost = Cost { bytes: 24, ns: 0.2 };

/// The strided paths read and write whole strides (cache lines), and gather and scatter.
fn strided_cost(stride: usize) -> Cost {
    Cost {
        bytes: stride.saturating_mul(8).min(u32::MAX as usize) as u32,
        ns: 0.2,
    }
}

impl Default for Engine {
    fn default() -> Self {
        Self::new()
    }
}

impl Engine {
    /// The backend of `DUALQUAT_BACKEND` when it is set to an available one, else the
    /// [detected](Backend::detect) one (the variable is read once per process, on the first
    /// call); parallel with the automatic threshold (see
    /// [`parallel_threshold`](Self::parallel_threshold)).
    /// (Use [`Engine::from_env`] to see an error for a bad `DUALQUAT_BACKEND`.)
    #[must_use]
    pub fn new() -> Self {
        Self {
            isa: env_isa(),
            policy: DEFAULT_POLICY,
        }
    }

    /// Like [`new`](Self::new) but reads `DUALQUAT_BACKEND` now, and an unknown or
    /// unavailable name is an error.
    pub fn from_env() -> Result<Self, Error> {
        let b = Backend::from_env()?;
        Self::new().with_backend(b)
    }

    /// The same engine on `backend`, or [`Error::BackendUnavailable`] when this CPU lacks it.
    ///
    /// ```
    /// use dualquat::{Backend, Engine};
    /// let e = Engine::new().with_backend(Backend::Reference).unwrap();
    /// assert_eq!(e.backend(), Backend::Reference);
    /// ```
    pub fn with_backend(self, backend: Backend) -> Result<Self, Error> {
        match Isa::new(backend) {
            Some(isa) => Ok(Self { isa, ..self }),
            None => Err(Error::BackendUnavailable(backend)),
        }
    }

    /// The same engine, one thread.
    #[must_use]
    pub fn serial(self) -> Self {
        self.with_policy(false, self.policy.threshold_ns)
    }

    /// The same engine, split across rayon's threads when a call would take at least
    /// [`parallel_threshold`](Self::parallel_threshold) alone (one thread without the
    /// `parallel` feature).
    #[must_use]
    pub fn parallel(self) -> Self {
        self.with_policy(true, self.policy.threshold_ns)
    }

    /// The same engine, parallel for calls whose estimated serial time is at least
    /// `threshold` (`Duration::ZERO`: every call of 32 elements or more), instead of the
    /// automatic threshold. The estimate is the call's bytes at the bandwidth of the cache
    /// level its data fits in, plus its arithmetic, per workload; raise the threshold where
    /// the other cores are busy, lower it where the workers are kept awake.
    ///
    /// ```
    /// use dualquat::Engine;
    /// use std::time::Duration;
    /// let e = Engine::new().with_parallel_threshold(Duration::from_micros(500));
    /// assert_eq!(e.parallel_threshold(), Duration::from_micros(500));
    /// assert!(e.is_parallel());
    /// ```
    #[must_use]
    pub fn with_parallel_threshold(self, threshold: Duration) -> Self {
        let ns = u64::try_from(threshold.as_nanos()).unwrap_or(u64::MAX);
        self.with_policy(true, Some(ns))
    }

    /// The same engine, parallel with the automatic threshold (the default): 200 µs of
    /// estimated serial time, or twice the time rayon's workers recently took to join a
    /// call, whichever is larger (so calls stay serial while the workers sleep or the other
    /// cores are busy, and split sooner while the workers are awake). With
    /// `DUALQUAT_ADAPTIVE_SPLIT=1` in the environment (read once a process; off by default:
    /// on a quiet machine it cost the split calls 10-15 % of their gain in the throughput
    /// summary), the split calls of each kind (cost per element, power of two of the length)
    /// are timed; once they run slow next to the fastest one, a serial call is tried, and the
    /// kind runs serially while that is faster than 0.95x the split calls, with a split call
    /// every 4th to 128th call to see whether the machine has turned quiet.
    #[must_use]
    pub fn with_auto_parallel_threshold(self) -> Self {
        self.with_policy(true, None)
    }

    /// The estimated serial time from which a parallel engine splits a call, as of now
    /// (the automatic threshold moves with the measured join time of the workers).
    #[must_use]
    pub fn parallel_threshold(&self) -> Duration {
        Duration::from_nanos(self.policy.threshold_ns())
    }

    /// The parallel policy, for entry points outside this file (the batch skinning calls).
    pub(crate) fn policy(&self) -> Policy {
        self.policy
    }

    fn with_policy(self, parallel: bool, threshold_ns: Option<u64>) -> Self {
        Self {
            policy: Policy {
                parallel,
                threshold_ns,
                ..self.policy
            },
            ..self
        }
    }

    /// The same engine, whose split calls leave the crate's helper threads spinning for
    /// `spin` after each call (so the next call of a frame finds them awake) before they
    /// park, instead of the default: `DUALQUAT_HELPER_SPIN_US` microseconds when that
    /// variable is set to a non-negative integer (read once per process), else 200 µs.
    /// `Duration::ZERO` parks them at once (for a process that shares its cores); a spin as
    /// long as the gap between two frames keeps a frame loop's helpers awake (their cores
    /// busy all along). The helpers follow the spin of the last split call.
    ///
    /// ```
    /// use dualquat::Engine;
    /// use std::time::Duration;
    /// let e = Engine::new().with_helper_spin(Duration::ZERO);
    /// assert_eq!(e.helper_spin(), Duration::ZERO);
    /// ```
    #[must_use]
    pub fn with_helper_spin(self, spin: Duration) -> Self {
        let ns = u64::try_from(spin.as_nanos()).unwrap_or(u64::MAX);
        Self {
            policy: Policy {
                spin_ns: Some(ns),
                ..self.policy
            },
            ..self
        }
    }

    /// How long the helper threads spin after this engine's split calls (see
    /// [`with_helper_spin`](Self::with_helper_spin)).
    #[must_use]
    pub fn helper_spin(&self) -> Duration {
        Duration::from_nanos(self.policy.spin_ns())
    }

    /// The backend calls run on.
    #[must_use]
    pub fn backend(&self) -> Backend {
        self.isa.backend()
    }

    /// `true` unless [`serial`](Self::serial).
    #[must_use]
    pub fn is_parallel(&self) -> bool {
        self.policy.parallel
    }

    /// Runs `make(part)` for parts of `parts` (`len` elements), split as the policy and the
    /// workload's `cost` say, each dispatched once on the engine's backend.
    #[inline]
    // pub(crate): `src/skinning/` and `src/geo.rs` run their workloads through it.
    pub(crate) fn run<S: par::Split, W: crate::kernel::Workload>(
        &self,
        parts: S,
        len: usize,
        cost: Cost,
        make: impl Fn(S) -> W + Sync,
    ) {
        let isa = self.isa;
        par::run(parts, len, self.policy, cost, &|p| isa.run(make(p)));
    }

    /// `dst[i] = q.transform_point3(src[i])`, with `q` turned once into a 3x4 matrix (9 FMAs a
    /// point). `q` should be a unit dual quaternion (a rigid motion).
    ///
    /// Outputs over 512 KiB a column are written with non-temporal stores (they bypass the
    /// caches, which pays once the output no longer fits in L2).
    pub fn transform_points(
        &self,
        q: &DualQuat,
        src: &Points,
        dst: &mut Points,
    ) -> Result<(), Error> {
        check_len(src.len(), dst.len())?;
        let n = src.len();
        self.points(q, src.columns(), dst.columns_mut(), n);
        Ok(())
    }

    /// `p[i] = q.transform_point3(p[i])`, in place.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine, Points};
    /// use glam::Vec3;
    /// let mut p = Points::from_vec3s(&[Vec3::ZERO, Vec3::ONE]);
    /// Engine::new().transform_points_in_place(&DualQuat::from_translation(Vec3::Z), &mut p)?;
    /// assert_eq!(p.to_vec3s(), vec![Vec3::Z, Vec3::new(1.0, 1.0, 2.0)]);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_points_in_place(&self, q: &DualQuat, p: &mut Points) -> Result<(), Error> {
        let n = p.len();
        self.in_place(q, p.columns_mut(), n, false);
        Ok(())
    }

    /// `v[i] = q.transform_vector3(v[i])`: directions or normals, rotation only, in place.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine, Points};
    /// use glam::{Quat, Vec3};
    /// let q = DualQuat::from_rotation_translation(Quat::from_rotation_z(core::f32::consts::FRAC_PI_2),
    ///                                             Vec3::splat(9.0));
    /// let mut n = Points::from_vec3s(&[Vec3::X]);
    /// Engine::new().transform_vectors_in_place(&q, &mut n)?;
    /// assert!(n.get(0).unwrap().abs_diff_eq(Vec3::Y, 1e-6)); // no translation
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_vectors_in_place(&self, q: &DualQuat, v: &mut Points) -> Result<(), Error> {
        let n = v.len();
        self.in_place(q, v.columns_mut(), n, true);
        Ok(())
    }

    /// `dst[i] = q.transform_vector3(src[i])`: directions or normals, rotation only, out of
    /// place (the point kernel with a zero translation).
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine, Points};
    /// use glam::{Quat, Vec3};
    /// let q = DualQuat::from_rotation_translation(Quat::from_rotation_z(core::f32::consts::FRAC_PI_2),
    ///                                             Vec3::splat(9.0));
    /// let src = Points::from_vec3s(&[Vec3::X]);
    /// let mut dst = Points::zeros(1);
    /// Engine::new().transform_vectors(&q, &src, &mut dst)?;
    /// assert!(dst.get(0).unwrap().abs_diff_eq(Vec3::Y, 1e-6)); // no translation
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_vectors(
        &self,
        q: &DualQuat,
        src: &Points,
        dst: &mut Points,
    ) -> Result<(), Error> {
        self.transform_points(&DualQuat::from_rotation(q.real), src, dst)
    }

    /// `dst[i] = q[i].transform_point3(src[i])`: one dual quaternion per point (all three
    /// lengths equal).
    ///
    /// ```
    /// use dualquat::{DualQuat, DualQuats, Engine, Points};
    /// use glam::Vec3;
    /// let q = DualQuats::from_slice(&[DualQuat::IDENTITY, DualQuat::from_translation(Vec3::X)]);
    /// let src = Points::from_vec3s(&[Vec3::Y, Vec3::Y]);
    /// let mut dst = Points::zeros(2);
    /// Engine::new().transform_points_each(&q, &src, &mut dst)?;
    /// assert_eq!(dst.to_vec3s(), vec![Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_points_each(
        &self,
        q: &DualQuats,
        src: &Points,
        dst: &mut Points,
    ) -> Result<(), Error> {
        let n = q.len();
        check_len(n, src.len())?;
        check_len(n, dst.len())?;
        let stream = streams(n);
        let parts = (q.columns(), src.columns(), dst.columns_mut());
        self.run(parts, n, EACH, |(q, p, dst)| w::Each { q, p, dst, stream });
        Ok(())
    }

    /// `out[i] = a[i] * b[i]` (the motion `b[i]` first, then `a[i]`).
    ///
    /// ```
    /// use dualquat::{DualQuat, DualQuats, Engine};
    /// use glam::Vec3;
    /// let a = DualQuats::from_slice(&[DualQuat::from_translation(Vec3::X)]);
    /// let b = DualQuats::from_slice(&[DualQuat::from_translation(Vec3::Y)]);
    /// let mut out = DualQuats::zeros(1);
    /// Engine::new().compose(&a, &b, &mut out)?;
    /// assert!(out.get(0).unwrap().translation().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn compose(&self, a: &DualQuats, b: &DualQuats, out: &mut DualQuats) -> Result<(), Error> {
        let n = a.len();
        check_len(n, b.len())?;
        check_len(n, out.len())?;
        let stream = streams(n);
        let parts = (a.columns(), b.columns(), out.columns_mut());
        self.run(parts, n, COMPOSE, |(x, y, out)| w::Compose {
            x,
            y,
            out,
            stream,
        });
        Ok(())
    }

    /// `out[i] = a[i].normalize()`: division by the dual-number norm, so each result has
    /// `|r| = 1` and `r·d = 0` (see [`DualQuat::normalize`]).
    ///
    /// ```
    /// use dualquat::{DualQuat, DualQuats, Engine};
    /// use glam::Quat;
    /// let q = DualQuat::from_real_dual(Quat::from_xyzw(0.0, 0.0, 0.0, 2.0), Quat::from_xyzw(1.0, 0.0, 0.0, 1.0));
    /// let mut out = DualQuats::zeros(1);
    /// Engine::new().normalize(&DualQuats::from_slice(&[q]), &mut out)?;
    /// assert!(out.get(0).unwrap().is_normalized());
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn normalize(&self, a: &DualQuats, out: &mut DualQuats) -> Result<(), Error> {
        self.map_dqs(a, out, DqOp::Normalize)
    }

    /// `out[i] = a[i].inverse()`: the general inverse (see [`DualQuat::inverse`]).
    ///
    /// ```
    /// use dualquat::{DualQuat, DualQuats, Engine};
    /// use glam::{Quat, Vec3};
    /// let q = DualQuat::from_rotation_translation(Quat::from_rotation_x(0.4), Vec3::new(1.0, 2.0, 3.0));
    /// let mut inv = DualQuats::zeros(1);
    /// Engine::new().inverse(&DualQuats::from_slice(&[q]), &mut inv)?;
    /// let p = Vec3::new(0.5, -1.0, 2.0);
    /// assert!(inv.get(0).unwrap().transform_point3(q.transform_point3(p)).abs_diff_eq(p, 1e-5));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn inverse(&self, a: &DualQuats, out: &mut DualQuats) -> Result<(), Error> {
        self.map_dqs(a, out, DqOp::Inverse)
    }

    /// `out[i] = op(a[i])` for a one-input dual-quaternion map: lengths checked, then one
    /// backend dispatch per part.
    fn map_dqs(&self, a: &DualQuats, out: &mut DualQuats, op: DqOp) -> Result<(), Error> {
        let n = a.len();
        check_len(n, out.len())?;
        let stream = streams(n);
        let parts = (a.columns(), out.columns_mut());
        self.run(parts, n, DQ_MAP, |(x, out)| w::DqMap { op, x, out, stream });
        Ok(())
    }

    /// `out[i] = a[i].sclerp(b[i], t)` (shortest path, see [`DualQuat::sclerp`]), for unit
    /// dual quaternions.
    ///
    /// The SIMD backends follow the algebra's steps (hemisphere flip, `conj(a) b`, the screw
    /// `ln` and `exp` with the same series below φ = 0.1; they also divide `conj(a) b` by its
    /// dual norm, which the scalar path leaves out for unit inputs)
    /// with polynomial `sin`/`cos` (Cody-Waite reduction, Cephes polynomials, ~2 ULP) and
    /// `atan2` (Cephes `atanf`); they agree with the reference to a few f32 ULPs of the
    /// result's size. The reference backend runs [`DualQuat::sclerp`] per element.
    ///
    /// ```
    /// use dualquat::{DualQuat, DualQuats, Engine};
    /// use glam::Vec3;
    /// let a = DualQuats::from_slice(&[DualQuat::IDENTITY]);
    /// let b = DualQuats::from_slice(&[DualQuat::from_translation(Vec3::new(2.0, 0.0, 0.0))]);
    /// let mut mid = DualQuats::zeros(1);
    /// Engine::new().sclerp(&a, &b, 0.5, &mut mid)?;
    /// assert!(mid.get(0).unwrap().translation().abs_diff_eq(Vec3::X, 1e-6));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn sclerp(
        &self,
        a: &DualQuats,
        b: &DualQuats,
        t: f32,
        out: &mut DualQuats,
    ) -> Result<(), Error> {
        let n = a.len();
        check_len(n, b.len())?;
        check_len(n, out.len())?;
        let stream = streams(n);
        let parts = (a.columns(), b.columns(), out.columns_mut());
        self.run(parts, n, SCLERP, |(x, y, out)| w::Sclerp {
            x,
            y,
            t,
            out,
            stream,
        });
        Ok(())
    }

    /// `v[i] = q.transform_point3(v[i])` on AoS `Vec3`s: L1-sized blocks are transposed into
    /// stack SoA buffers and run through the SIMD kernel.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine};
    /// use glam::Vec3;
    /// let mut v = vec![Vec3::ZERO; 5];
    /// Engine::new().transform_vec3s_in_place(&DualQuat::from_translation(Vec3::X), &mut v)?;
    /// assert!(v.iter().all(|p| *p == Vec3::X));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_vec3s_in_place(&self, q: &DualQuat, v: &mut [Vec3]) -> Result<(), Error> {
        self.aos_in_place(q, flat_vec3s_mut(v), false);
        Ok(())
    }

    /// `dst[i] = q.transform_point3(src[i])` on AoS `Vec3`s (equal lengths, else
    /// [`Error::LengthMismatch`]).
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine};
    /// use glam::Vec3;
    /// let src = [Vec3::ZERO, Vec3::X];
    /// let mut dst = [Vec3::ZERO; 2];
    /// Engine::new().transform_vec3s(&DualQuat::from_translation(Vec3::Y), &src, &mut dst)?;
    /// assert_eq!(dst, [Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_vec3s(
        &self,
        q: &DualQuat,
        src: &[Vec3],
        dst: &mut [Vec3],
    ) -> Result<(), Error> {
        check_len(src.len(), dst.len())?;
        self.aos(q, flat_vec3s(src), flat_vec3s_mut(dst));
        Ok(())
    }

    /// `v[i] = q.transform_vector3(v[i])` on AoS `Vec3`s (rotation only).
    pub fn transform_vec3s_vectors_in_place(
        &self,
        q: &DualQuat,
        v: &mut [Vec3],
    ) -> Result<(), Error> {
        self.aos_in_place(q, flat_vec3s_mut(v), true);
        Ok(())
    }

    /// [`transform_vec3s_in_place`](Self::transform_vec3s_in_place) for `[x, y, z]` arrays.
    pub fn transform_xyz_in_place(&self, q: &DualQuat, v: &mut [[f32; 3]]) -> Result<(), Error> {
        self.aos_in_place(q, flat_xyz_mut(v), false);
        Ok(())
    }

    /// [`transform_vec3s`](Self::transform_vec3s) for `[x, y, z]` arrays.
    pub fn transform_xyz(
        &self,
        q: &DualQuat,
        src: &[[f32; 3]],
        dst: &mut [[f32; 3]],
    ) -> Result<(), Error> {
        check_len(src.len(), dst.len())?;
        self.aos(q, flat_xyz(src), flat_xyz_mut(dst));
        Ok(())
    }

    /// `p = q.transform_point3(p)` on three columns the caller owns (equal lengths, else
    /// [`Error::LengthMismatch`] and nothing is touched): no copy, any alignment.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine};
    /// use glam::Vec3;
    /// let (mut x, mut y, mut z) = (vec![1.0f32, 2.0], vec![0.0f32; 2], vec![0.0f32; 2]);
    /// Engine::new().transform_xyz_columns_in_place(&DualQuat::from_translation(Vec3::Z), &mut x, &mut y, &mut z)?;
    /// assert_eq!((x, y, z), (vec![1.0, 2.0], vec![0.0, 0.0], vec![1.0, 1.0]));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_xyz_columns_in_place(
        &self,
        q: &DualQuat,
        x: &mut [f32],
        y: &mut [f32],
        z: &mut [f32],
    ) -> Result<(), Error> {
        let n = x.len();
        check_len(n, y.len())?;
        check_len(n, z.len())?;
        self.in_place(q, [x, y, z], n, false);
        Ok(())
    }

    /// `(xo, yo, zo)[i] = q.transform_point3((x, y, z)[i])` from three columns the caller
    /// owns into three more (all six of one length, else [`Error::LengthMismatch`] and
    /// nothing is touched): no copy, any alignment.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine};
    /// use glam::Vec3;
    /// let (x, y, z) = ([1.0f32], [2.0f32], [3.0f32]);
    /// let (mut xo, mut yo, mut zo) = ([0.0f32], [0.0f32], [0.0f32]);
    /// Engine::new().transform_xyz_columns(&DualQuat::from_translation(Vec3::X), &x, &y, &z,
    ///                                     &mut xo, &mut yo, &mut zo)?;
    /// assert_eq!((xo, yo, zo), ([2.0], [2.0], [3.0]));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn transform_xyz_columns(
        &self,
        q: &DualQuat,
        x: &[f32],
        y: &[f32],
        z: &[f32],
        xo: &mut [f32],
        yo: &mut [f32],
        zo: &mut [f32],
    ) -> Result<(), Error> {
        let n = x.len();
        for l in [y.len(), z.len(), xo.len(), yo.len(), zo.len()] {
            check_len(n, l)?;
        }
        self.points(q, [x, y, z], [xo, yo, zo], n);
        Ok(())
    }

    /// `p = q.transform_point3(p)` for `count` points inside an interleaved buffer the caller
    /// owns, in floats: point `i` is `buf[offset + i * stride..][..3]` (a vertex buffer with
    /// other attributes beside the position, say). Nothing else in `buf` is written (the SIMD
    /// paths may read the floats between points, never past the view's last `z`).
    /// A `stride` below 3 is [`Error::BadStride`]; a view past the end of `buf` is
    /// [`Error::OutOfBounds`]; either way nothing is touched.
    ///
    /// ```
    /// use dualquat::{DualQuat, Engine, Error};
    /// use glam::Vec3;
    /// // position at offset 1 of an 4-float vertex (a tag before it)
    /// let mut buf = [7.0f32, 1.0, 2.0, 3.0, 7.0, 4.0, 5.0, 6.0];
    /// let e = Engine::new();
    /// e.transform_strided_in_place(&DualQuat::from_translation(Vec3::X), &mut buf, 1, 4, 2)?;
    /// assert_eq!(buf, [7.0, 2.0, 2.0, 3.0, 7.0, 5.0, 5.0, 6.0]);
    /// assert!(matches!(e.transform_strided_in_place(&DualQuat::IDENTITY, &mut buf, 1, 4, 3),
    ///                  Err(Error::OutOfBounds { .. })));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_strided_in_place(
        &self,
        q: &DualQuat,
        buf: &mut [f32],
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Result<(), Error> {
        self.strided(q, buf, offset, stride, count, false)
    }

    /// [`transform_strided_in_place`](Self::transform_strided_in_place) for directions or
    /// normals: rotation only (`q.transform_vector3`).
    pub fn transform_strided_vectors_in_place(
        &self,
        q: &DualQuat,
        buf: &mut [f32],
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Result<(), Error> {
        self.strided(q, buf, offset, stride, count, true)
    }

    fn strided(
        &self,
        q: &DualQuat,
        buf: &mut [f32],
        offset: usize,
        stride: usize,
        count: usize,
        rotate_only: bool,
    ) -> Result<(), Error> {
        let win = strided_window(buf.len(), offset, stride, count)?;
        let a = Affine::new(q);
        let parts = Strided {
            buf: &mut buf[win],
            stride,
        };
        self.run(parts, count, strided_cost(stride), |s: Strided<'_>| {
            w::Strided {
                a: &a,
                buf: s.buf,
                stride: s.stride,
                rotate_only,
            }
        });
        Ok(())
    }

    /// `dst = q(src)` on columns of `n` elements (lengths checked by the caller).
    fn points(&self, q: &DualQuat, src: [&[f32]; 3], dst: [&mut [f32]; 3], n: usize) {
        let a = Affine::new(q);
        let stream = streams(n);
        self.run((src, dst), n, POINTS, |(src, dst)| w::Points {
            a: &a,
            src,
            dst,
            stream,
        });
    }

    /// `cols = q(cols)` (or its rotation) on columns of `n` elements.
    fn in_place(&self, q: &DualQuat, cols: [&mut [f32]; 3], n: usize, rotate_only: bool) {
        let a = Affine::new(q);
        self.run(cols, n, POINTS, |cols| w::InPlace {
            a: &a,
            cols,
            rotate_only,
        });
    }

    fn aos_in_place(&self, q: &DualQuat, flat: &mut [f32], rotate_only: bool) {
        let a = Affine::new(q);
        let n = flat.len() / 3;
        self.run(Triples(flat), n, AOS, |t: Triples<&mut [f32]>| w::Aos {
            a: &a,
            src: None,
            dst: t.0,
            rotate_only,
        });
    }

    fn aos(&self, q: &DualQuat, src: &[f32], dst: &mut [f32]) {
        let a = Affine::new(q);
        let n = src.len() / 3;
        let parts = (Triples(src), Triples(dst));
        self.run(
            parts,
            n,
            AOS,
            |(s, d): (Triples<&[f32]>, Triples<&mut [f32]>)| w::Aos {
                a: &a,
                src: Some(s.0),
                dst: d.0,
                rotate_only: false,
            },
        );
    }
}

/// Whether an output of `n` floats a column is large enough for non-temporal stores.
#[inline]
fn streams(n: usize) -> bool {
    n * core::mem::size_of::<f32>() > STREAM_MIN_BYTES
}
