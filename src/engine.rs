//! [`Engine`]: the batch entry points, with the backend and the parallelism chosen once per
//! call.

use crate::batch::{flat_vec3s, flat_vec3s_mut, flat_xyz, flat_xyz_mut, DualQuats, Points};
use crate::error::{check_len, strided_window, Error};
use crate::kernel::{self, Affine, Backend, STREAM_MIN_BYTES};
use crate::par::{self, Strided, Triples};
use crate::DualQuat;
use glam::Vec3;

/// Runs batch calls on one [`Backend`], serially or split across cores.
///
/// Every entry point checks the lengths of its arguments first and returns
/// [`Error::LengthMismatch`] without touching the output when they disagree; NaN in the data
/// propagates to the elements it touches and never panics. The backend is fixed when the
/// engine is built, so a call never asks the CPU again; parallel calls split at multiples of
/// 16 elements and give bit-identical results to serial ones.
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
    backend: Backend,
    parallel: bool,
}

impl Default for Engine {
    fn default() -> Self {
        Self::new()
    }
}

impl Engine {
    /// The backend of `DUALQUAT_BACKEND` when it is set to an available one, else the
    /// [detected](Backend::detect) one; parallel above [`par::MIN_TASK`] elements per task.
    /// (Use [`Engine::from_env`] to see an error for a bad `DUALQUAT_BACKEND`.)
    #[must_use]
    pub fn new() -> Self {
        Self {
            backend: Backend::from_env().unwrap_or_else(|_| Backend::detect()),
            parallel: true,
        }
    }

    /// Like [`new`](Self::new) but an unknown or unavailable `DUALQUAT_BACKEND` is an error.
    pub fn from_env() -> Result<Self, Error> {
        Ok(Self {
            backend: Backend::from_env()?,
            parallel: true,
        })
    }

    /// The same engine on `backend`, or [`Error::BackendUnavailable`] when this CPU lacks it.
    ///
    /// ```
    /// use dualquat::{Backend, Engine};
    /// let e = Engine::new().with_backend(Backend::Reference).unwrap();
    /// assert_eq!(e.backend(), Backend::Reference);
    /// ```
    pub fn with_backend(self, backend: Backend) -> Result<Self, Error> {
        if backend.is_available() {
            Ok(Self { backend, ..self })
        } else {
            Err(Error::BackendUnavailable(backend))
        }
    }

    /// The same engine, one thread.
    #[must_use]
    pub fn serial(self) -> Self {
        Self {
            parallel: false,
            ..self
        }
    }

    /// The same engine, split across rayon's threads above [`par::MIN_TASK`] elements a task
    /// (one thread without the `parallel` feature).
    #[must_use]
    pub fn parallel(self) -> Self {
        Self {
            parallel: true,
            ..self
        }
    }

    /// The backend calls run on.
    #[must_use]
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// `true` unless [`serial`](Self::serial).
    #[must_use]
    pub fn is_parallel(&self) -> bool {
        self.parallel
    }

    /// `dst[i] = q.transform_point3(src[i])`, with `q` turned once into a 3x4 matrix (9 FMAs a
    /// point). `q` should be a unit dual quaternion (a rigid motion).
    ///
    /// Outputs over [`STREAM_MIN_BYTES`] a column are written with non-temporal stores.
    pub fn transform_points(
        &self,
        q: &DualQuat,
        src: &Points,
        dst: &mut Points,
    ) -> Result<(), Error> {
        check_len(src.len(), dst.len())?;
        let a = Affine::new(q);
        let n = src.len();
        let stream = streams(n);
        let b = self.backend;
        par::for_each(
            (src.columns(), dst.columns_mut()),
            n,
            self.parallel,
            &|(s, d)| {
                kernel::points(b, &a, s, d, stream);
            },
        );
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
        let a = Affine::new(q);
        let n = p.len();
        let b = self.backend;
        par::for_each(p.columns_mut(), n, self.parallel, &|c| {
            kernel::points_in_place(b, &a, c)
        });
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
        let a = Affine::new(q);
        let n = v.len();
        let b = self.backend;
        par::for_each(v.columns_mut(), n, self.parallel, &|c| {
            kernel::vectors_in_place(b, &a, c)
        });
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
        let b = self.backend;
        par::for_each(
            (q.columns(), src.columns(), dst.columns_mut()),
            n,
            self.parallel,
            &|(q, s, d)| {
                kernel::points_each(b, q, s, d, stream);
            },
        );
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
        let be = self.backend;
        par::for_each(
            (a.columns(), b.columns(), out.columns_mut()),
            n,
            self.parallel,
            &|(a, b, o)| {
                kernel::compose(be, a, b, o, stream);
            },
        );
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
        self.map_dqs(a, out, kernel::normalize)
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
        self.map_dqs(a, out, kernel::inverse)
    }

    /// `out[i] = f(a[i])` for a one-input dual-quaternion kernel: lengths checked, then one
    /// backend dispatch per chunk.
    fn map_dqs(&self, a: &DualQuats, out: &mut DualQuats, f: DqKernel) -> Result<(), Error> {
        let n = a.len();
        check_len(n, out.len())?;
        let stream = streams(n);
        let be = self.backend;
        par::for_each(
            (a.columns(), out.columns_mut()),
            n,
            self.parallel,
            &|(a, o)| f(be, a, o, stream),
        );
        Ok(())
    }

    /// `out[i] = a[i].sclerp(b[i], t)` (shortest path, see [`DualQuat::sclerp`]), for unit
    /// dual quaternions.
    ///
    /// The SIMD backends follow the algebra step by step (hemisphere flip, `conj(a) b`,
    /// dual-norm normalisation, the screw `ln` and `exp` with the same series below φ = 0.1)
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
        let be = self.backend;
        par::for_each_min(
            (a.columns(), b.columns(), out.columns_mut()),
            n,
            self.parallel,
            SCLERP_MIN_TASK,
            &|(a, b, o)| {
                kernel::sclerp(be, a, b, t, o, stream);
            },
        );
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
        let a = Affine::new(q);
        let b = self.backend;
        par::for_each([x, y, z], n, self.parallel, &|c| {
            kernel::points_in_place(b, &a, c)
        });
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
        let a = Affine::new(q);
        let stream = streams(n);
        let b = self.backend;
        par::for_each(([x, y, z], [xo, yo, zo]), n, self.parallel, &|(s, d)| {
            kernel::points(b, &a, s, d, stream);
        });
        Ok(())
    }

    /// `p = q.transform_point3(p)` for `count` points inside an interleaved buffer the caller
    /// owns, in floats: point `i` is `buf[offset + i * stride..][..3]` (a vertex buffer with
    /// other attributes beside the position, say). Nothing else in `buf` is read or written.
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
        let w = strided_window(buf.len(), offset, stride, count)?;
        let a = Affine::new(q);
        let b = self.backend;
        par::for_each(
            Strided {
                buf: &mut buf[w],
                stride,
            },
            count,
            self.parallel,
            &|s: Strided<'_>| kernel::strided_in_place(b, &a, s.buf, s.stride, rotate_only),
        );
        Ok(())
    }

    fn aos_in_place(&self, q: &DualQuat, flat: &mut [f32], rotate_only: bool) {
        let a = Affine::new(q);
        let b = self.backend;
        let n = flat.len() / 3;
        par::for_each(Triples(flat), n, self.parallel, &|t: Triples<
            &mut [f32],
        >| {
            kernel::aos_points_in_place(b, &a, t.0, rotate_only);
        });
    }

    fn aos(&self, q: &DualQuat, src: &[f32], dst: &mut [f32]) {
        let a = Affine::new(q);
        let b = self.backend;
        let n = src.len() / 3;
        par::for_each(
            (Triples(src), Triples(dst)),
            n,
            self.parallel,
            &|(s, d): (Triples<&[f32]>, Triples<&mut [f32]>)| {
                kernel::aos_points(b, &a, s.0, d.0);
            },
        );
    }
}

/// The smallest parallel task of [`Engine::sclerp`]: ScLERP costs ~15 ns an element (AVX-512,
/// one thread), so 2 K elements already outweigh a task's start-up.
const SCLERP_MIN_TASK: usize = 2048;

/// A one-input dual-quaternion kernel of `kernel`: backend, 8 input and 8 output columns,
/// streaming stores or not.
type DqKernel = fn(Backend, [&[f32]; 8], [&mut [f32]; 8], bool);

/// Whether an output of `n` floats a column is large enough for non-temporal stores.
#[inline]
fn streams(n: usize) -> bool {
    n * core::mem::size_of::<f32>() > STREAM_MIN_BYTES
}
