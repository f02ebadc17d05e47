//! Georeferenced precision: rigid motions of f64 coordinates (UTM, state plane: 1e5 to 1e7
//! metres), for point clouds whose files store millimetres at millions of metres.
//!
//! This file provides, on [`Engine`]:
//!
//! - [`Engine::transform_dvec3_columns_in_place`] (three f64 columns),
//!   [`Engine::transform_dvec3s_in_place`] (`&mut [DVec3]`) and
//!   [`Engine::transform_dvec3_vector_columns_in_place`] (directions): a **native f64
//!   kernel**. The motion becomes a 3x4 f64 matrix once per call; each point costs 9
//!   multiplies and 9 adds in f64 (LLVM vectorises the column loop, inside the engine
//!   backend's `#[target_feature]` entry, so 4 doubles a vector on AVX2; no FMA contraction,
//!   so every backend gives the same bits), split across cores by
//!   the engine's own parallel policy and threshold ([`Engine::parallel_threshold`]). Its error is f64
//!   rounding: a few ulps of max(|p|, |t|), 1e-10 m at 1e6 m. This is what the `cloud`
//!   module uses by default, so LAS integers are the correctly rounded values of the motion.
//!   The same kernel out of place and on interleaved rows (the layouts numpy hands over):
//!   [`Engine::transform_dvec3s`] (`&[DVec3]` into `&mut [DVec3]`),
//!   [`Engine::transform_dvec3_columns`] (three columns into three),
//!   [`Engine::transform_dvec3_strided_in_place`] and its `_vectors` twin (points `stride`
//!   elements apart), [`Engine::transform_dvec3_strided`] (strided into strided, each with
//!   its own stride). Every one gives the bits of the in-place kernels.
//! - [`Engine::transform_dvec3_columns_local_f32_in_place`]: the same through the engine's
//!   f32 SIMD kernel in **local frames**: each block of [`GEO_BLOCK`] points is cut into
//!   runs of consecutive points whose bounding box spans at most 1024 units (metres) on every
//!   axis (a point that would stretch the box further starts the next run, so an outlier
//!   gets a frame of its own and moves no other point's error); `c` = the centre of the
//!   run's box, the offsets `p - c` rounded to f32 and rotated by
//!   [`Engine::transform_xyz_columns_in_place`] (one call a block), then
//!   `p' = (R (p - c))_f32 + (R c + t)` in f64. Its error is f64 rounding plus what the f32
//!   kernel adds to the local offsets: about `2 ε₃₂ · r` in practice, DESIGN's
//!   `4 ε₃₂ · max(1, r)` at worst, with `r` the half-diagonal of the point's run (at most
//!   887 m, so at most 4.3e-4 m), independent of the distance from the origin.
//!
//! Measured on `autzen_trim.laz` (110,000 points at 6.4e5 / 8.5e5 m; 37° about (1, -2, 0.5)
//! and a translation of (1000.25, -2000.5, 30.125) m; test `geo_error_on_autzen` in
//! `tests/cloud.rs`), the largest difference from an independent f64 motion: native f64
//! kernel 2.3e-10 m, local frame over the f32 kernel 3.2e-5 m, a plain f32 pipeline
//! 8.2e-2 m. The local-frame error is far below the file's half centimetre, yet it moves 75
//! of the 330,000 coordinates to the neighbouring 0.01 m integer (the exact value was within
//! 3e-5 m of a rounding boundary): hence the native kernel as the default for files.
//!
//! NaN in a coordinate propagates to that point only.

use crate::error::{check_len, strided_window};
use crate::kernel::lanes::Lanes;
use crate::kernel::Workload;
use crate::par::{Cost, Split};
use crate::{DDualQuat, DualQuat, Engine, Error};
use glam::{DMat3, DVec3, Quat};

/// Points a block of [`Engine::transform_dvec3_columns_local_f32_in_place`]: each block gets
/// its own local frame. Small enough that consecutive lidar points stay within metres to
/// hundreds of metres of the centre, large enough that the engine's per-call cost is nothing
/// beside the block's work.
pub const GEO_BLOCK: usize = 4096;

impl Engine {
    /// `p = q.transform_point3(p)` on three f64 columns the caller owns (equal lengths, else
    /// [`Error::LengthMismatch`] and nothing is touched), for georeferenced coordinates
    /// (1e5 to 1e7 m). A native f64 kernel: the motion becomes an f64 3x4 matrix once, each
    /// point 9 multiplies and 9 adds (vectorised), split across cores by the engine's parallel
    /// policy. Error: f64 rounding, a few ulps of max(|p|, |t|) (measured on the Autzen lidar
    /// survey at 6.4e5 / 8.5e5 m: 2.3e-10 m against an independent f64 computation). `q`
    /// should be a unit dual quaternion. NaN in a coordinate reaches that point only.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::{DQuat, DVec3};
    /// // A UTM-sized coordinate keeps its millimetres: f32 alone would round it to 0.06 m.
    /// let q = DDualQuat::from_rotation_translation(DQuat::from_rotation_z(0.3), DVec3::new(10.0, 0.0, 0.0));
    /// let p = DVec3::new(637_012.345, 851_234.567, 412.5);
    /// let (mut x, mut y, mut z) = (vec![p.x], vec![p.y], vec![p.z]);
    /// Engine::new().transform_dvec3_columns_in_place(&q, &mut x, &mut y, &mut z)?;
    /// let exact = q.transform_point3(p);
    /// assert!((DVec3::new(x[0], y[0], z[0]) - exact).abs().max_element() < 1e-9);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3_columns_in_place(
        &self,
        q: &DDualQuat,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
    ) -> Result<(), Error> {
        self.f64_columns(q, x, y, z, false)
    }

    /// [`transform_dvec3_columns_in_place`](Self::transform_dvec3_columns_in_place) for
    /// directions or normals: `v = R v` (rotation only, not renormalised).
    pub fn transform_dvec3_vector_columns_in_place(
        &self,
        q: &DDualQuat,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
    ) -> Result<(), Error> {
        self.f64_columns(q, x, y, z, true)
    }

    /// [`transform_dvec3_columns_in_place`](Self::transform_dvec3_columns_in_place) on
    /// `&mut [DVec3]` (AoS), with the same f64 kernel and error.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::DVec3;
    /// let mut v = vec![DVec3::new(5.0e6, 1.0e5, 0.25); 3];
    /// Engine::new().transform_dvec3s_in_place(&DDualQuat::from_translation(DVec3::X), &mut v)?;
    /// assert!(v.iter().all(|p| *p == DVec3::new(5.0e6 + 1.0, 1.0e5, 0.25)));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3s_in_place(&self, q: &DDualQuat, p: &mut [DVec3]) -> Result<(), Error> {
        self.geo64(q, false, p.len(), COST64, PartMut(p));
        Ok(())
    }

    /// `dst[i] = q.transform_point3(src[i])` on `&[DVec3]` into `&mut [DVec3]` (equal lengths,
    /// else [`Error::LengthMismatch`] and nothing is written): the f64 kernel of
    /// [`transform_dvec3s_in_place`](Self::transform_dvec3s_in_place) out of place, one pass
    /// over memory (no copy first), the same bits.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::DVec3;
    /// let src = vec![DVec3::new(5.0e6, 1.0e5, 0.25); 3];
    /// let mut dst = vec![DVec3::ZERO; 3];
    /// Engine::new().transform_dvec3s(&DDualQuat::from_translation(DVec3::X), &src, &mut dst)?;
    /// assert!(dst.iter().all(|p| *p == DVec3::new(5.0e6 + 1.0, 1.0e5, 0.25)));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3s(
        &self,
        q: &DDualQuat,
        src: &[DVec3],
        dst: &mut [DVec3],
    ) -> Result<(), Error> {
        check_len(src.len(), dst.len())?;
        self.geo64(q, false, src.len(), COST64_OUT, (Part(src), PartMut(dst)));
        Ok(())
    }

    /// `(xo, yo, zo)[i] = q.transform_point3((x, y, z)[i])` from three f64 columns into three
    /// more (all six of one length, else [`Error::LengthMismatch`] and nothing is written):
    /// the f64 kernel of
    /// [`transform_dvec3_columns_in_place`](Self::transform_dvec3_columns_in_place) out of
    /// place, the same bits.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::DVec3;
    /// let (x, y, z) = ([637_012.345], [851_234.567], [412.5]);
    /// let (mut xo, mut yo, mut zo) = ([0.0], [0.0], [0.0]);
    /// let q = DDualQuat::from_translation(DVec3::new(0.0, 0.0, 1.0));
    /// Engine::new().transform_dvec3_columns(&q, &x, &y, &z, &mut xo, &mut yo, &mut zo)?;
    /// assert_eq!((xo, yo, zo), (x, y, [413.5]));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn transform_dvec3_columns(
        &self,
        q: &DDualQuat,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        xo: &mut [f64],
        yo: &mut [f64],
        zo: &mut [f64],
    ) -> Result<(), Error> {
        let n = x.len();
        for l in [y.len(), z.len(), xo.len(), yo.len(), zo.len()] {
            check_len(n, l)?;
        }
        let src = [Part(x), Part(y), Part(z)];
        let dst = [PartMut(xo), PartMut(yo), PartMut(zo)];
        self.geo64(q, false, n, COST64_OUT, (src, dst));
        Ok(())
    }

    /// `p = q.transform_point3(p)` for `count` f64 points inside an interleaved buffer the
    /// caller owns, in elements: point `i` is `buf[offset + i * stride..][..3]` (rows of a
    /// wider array, a record with other fields beside the position). The f64 kernel of
    /// [`transform_dvec3s_in_place`](Self::transform_dvec3s_in_place) (the same bits), split
    /// across cores by the engine's policy; nothing else in `buf` is read or written. A
    /// `stride` below 3 is [`Error::BadStride`], a view past the end of `buf`
    /// [`Error::OutOfBounds`]; either way nothing is touched.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine, Error};
    /// use glam::DVec3;
    /// // x, y, z at offset 1 of 4-element records (a tag before them)
    /// let mut buf = [7.0, 1.0, 2.0, 3.0, 7.0, 4.0, 5.0, 6.0];
    /// let e = Engine::new();
    /// e.transform_dvec3_strided_in_place(&DDualQuat::from_translation(DVec3::X), &mut buf, 1, 4, 2)?;
    /// assert_eq!(buf, [7.0, 2.0, 2.0, 3.0, 7.0, 5.0, 5.0, 6.0]);
    /// assert!(matches!(e.transform_dvec3_strided_in_place(&DDualQuat::IDENTITY, &mut buf, 1, 4, 3),
    ///                  Err(Error::OutOfBounds { .. })));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3_strided_in_place(
        &self,
        q: &DDualQuat,
        buf: &mut [f64],
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Result<(), Error> {
        self.f64_strided(q, buf, offset, stride, count, false)
    }

    /// [`transform_dvec3_strided_in_place`](Self::transform_dvec3_strided_in_place) for
    /// directions or normals: `v = R v` (rotation only, not renormalised).
    pub fn transform_dvec3_strided_vectors_in_place(
        &self,
        q: &DDualQuat,
        buf: &mut [f64],
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Result<(), Error> {
        self.f64_strided(q, buf, offset, stride, count, true)
    }

    /// `count` f64 points from one interleaved buffer into another, each with its own stride
    /// (in elements): point `i` is read from `src[i * src_stride..][..3]` and written to
    /// `dst[i * dst_stride..][..3]` (slice each buffer at its first point's `x`). Any stride
    /// of at least 3 on either side (3 is C-order `(n, 3)` rows); nothing else in `dst` is
    /// written. The f64 kernel of [`transform_dvec3s`](Self::transform_dvec3s), the same
    /// bits. A stride below 3 is [`Error::BadStride`], a view past the end of either buffer
    /// [`Error::OutOfBounds`]; either way nothing is written.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::DVec3;
    /// // the x, y, z of (n, 5) records into packed (n, 3) rows
    /// let src = [1.0, 2.0, 3.0, -1.0, -1.0, 4.0, 5.0, 6.0, -1.0, -1.0];
    /// let mut dst = [0.0; 6];
    /// Engine::new().transform_dvec3_strided(&DDualQuat::from_translation(DVec3::Z), &src, 5, &mut dst, 3, 2)?;
    /// assert_eq!(dst, [1.0, 2.0, 4.0, 4.0, 5.0, 7.0]);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3_strided(
        &self,
        q: &DDualQuat,
        src: &[f64],
        src_stride: usize,
        dst: &mut [f64],
        dst_stride: usize,
        count: usize,
    ) -> Result<(), Error> {
        let sw = strided_window(src.len(), 0, src_stride, count)?;
        let dw = strided_window(dst.len(), 0, dst_stride, count)?;
        if count > 0 {
            let src = Stride(Part(&src[sw]), src_stride);
            let dst = Stride(PartMut(&mut dst[dw]), dst_stride);
            let cost = strided_cost64(src_stride.max(dst_stride));
            self.geo64(q, false, count, cost, (src, dst));
        }
        Ok(())
    }

    /// `p = q.transform_point3(p)` on three f64 columns through the engine's f32 SIMD kernel
    /// in local frames: per run of consecutive points whose bounding box spans at most 1024
    /// units on every axis (within blocks of 4096 points), `c` = the centre of the run's
    /// box, `p - c` rounded to f32 and rotated by
    /// [`transform_xyz_columns_in_place`](Self::transform_xyz_columns_in_place), then
    /// `p' = (R (p - c))_f32 + (R c + t)` in f64. Error: f64 rounding plus what the f32 kernel
    /// adds to the local offsets, about `2 ε₃₂ · r` in practice and DESIGN's
    /// `4 ε₃₂ · max(1, r)` at worst, `r` the half-diagonal of the point's run (at most 887),
    /// however far the cloud is from the origin and whatever outliers it holds (Autzen:
    /// 3.2e-5 m, where a plain f32 pipeline errs by 8.2e-2 m).
    /// Lengths as [`transform_dvec3_columns_in_place`](Self::transform_dvec3_columns_in_place).
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::{DQuat, DVec3};
    /// let q = DDualQuat::from_rotation_translation(DQuat::from_rotation_z(0.3), DVec3::new(10.0, 0.0, 0.0));
    /// let p = DVec3::new(637_012.345, 851_234.567, 412.5);
    /// let (mut x, mut y, mut z) = (vec![p.x], vec![p.y], vec![p.z]);
    /// Engine::new().transform_dvec3_columns_local_f32_in_place(&q, &mut x, &mut y, &mut z)?;
    /// let exact = q.transform_point3(p);
    /// assert!((DVec3::new(x[0], y[0], z[0]) - exact).abs().max_element() < 1e-6);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3_columns_local_f32_in_place(
        &self,
        q: &DDualQuat,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
    ) -> Result<(), Error> {
        let n = x.len();
        check_len(n, y.len())?;
        check_len(n, z.len())?;
        let rot = rotation_f32(q);
        let mut local = LocalBlock::new(n.min(GEO_BLOCK));
        let blocks = x
            .chunks_mut(GEO_BLOCK)
            .zip(y.chunks_mut(GEO_BLOCK))
            .zip(z.chunks_mut(GEO_BLOCK));
        for ((bx, by), bz) in blocks {
            local.run(self, q, &rot, [bx, by, bz])?;
        }
        Ok(())
    }

    fn f64_strided(
        &self,
        q: &DDualQuat,
        buf: &mut [f64],
        offset: usize,
        stride: usize,
        count: usize,
        rotate_only: bool,
    ) -> Result<(), Error> {
        let win = strided_window(buf.len(), offset, stride, count)?;
        if count > 0 {
            let rows = Stride(PartMut(&mut buf[win]), stride);
            self.geo64(q, rotate_only, count, strided_cost64(stride), rows);
        }
        Ok(())
    }

    fn f64_columns(
        &self,
        q: &DDualQuat,
        x: &mut [f64],
        y: &mut [f64],
        z: &mut [f64],
        rotate_only: bool,
    ) -> Result<(), Error> {
        let n = x.len();
        check_len(n, y.len())?;
        check_len(n, z.len())?;
        let cols = [PartMut(x), PartMut(y), PartMut(z)];
        self.geo64(q, rotate_only, n, COST64, cols);
        Ok(())
    }

    /// Every f64 entry after its checks: the motion as [`Affine64`] once (rotation only when
    /// `rotate_only`), then the `n` points of `rows` split as the engine's policy says.
    fn geo64<R: Rows64>(&self, q: &DDualQuat, rotate_only: bool, n: usize, cost: Cost, rows: R) {
        let mut a = Affine64::new(q);
        if rotate_only {
            a.t = DVec3::ZERO;
        }
        self.run(rows, n, cost, |rows| Geo64 { a: &a, rows });
    }
}

/// One f64 point in place: 24 bytes read, 24 written, 18 flops (vectorised: well under the
/// memory time).
const COST64: Cost = Cost { bytes: 48, ns: 0.1 };

/// One f64 point out of place: 24 bytes read, 24 written and 24 read for ownership of the
/// output's cache line.
const COST64_OUT: Cost = Cost { bytes: 72, ns: 0.1 };

/// One f64 point of a strided view: the whole record passes through the caches (read and
/// written back), `stride` elements of 8 bytes each way.
fn strided_cost64(stride: usize) -> Cost {
    Cost {
        bytes: stride.saturating_mul(16).min(u32::MAX as usize) as u32,
        ns: 0.2,
    }
}

/// A rigid motion as an f64 3x3 matrix (columns) and a translation.
#[derive(Clone, Copy)]
struct Affine64 {
    m: DMat3,
    t: DVec3,
}

impl Affine64 {
    fn new(q: &DDualQuat) -> Self {
        Self {
            m: DMat3::from_quat(q.real),
            t: q.translation(),
        }
    }

    /// `R (a, b, c) + t`, each row summed left to right: the one formula of every layout
    /// (no FMA calls: without the `fma` target feature `mul_add` is a library call; and
    /// without fast-math LLVM never fuses, so the bits are the same on every backend).
    #[inline(always)]
    fn xyz(&self, a: f64, b: f64, c: f64) -> [f64; 3] {
        let (c0, c1, c2, t) = (self.m.x_axis, self.m.y_axis, self.m.z_axis, self.t);
        [
            c0.x * a + c1.x * b + c2.x * c + t.x,
            c0.y * a + c1.y * b + c2.y * c + t.y,
            c0.z * a + c1.z * b + c2.z * c + t.z,
        ]
    }

    #[inline(always)]
    fn point(&self, p: &[f64]) -> [f64; 3] {
        self.xyz(p[0], p[1], p[2])
    }
}

/// f64 points in one of the layouts the entries take (in place, or a source and a
/// destination), cut for the engine's parallel split; [`apply`](Self::apply) moves them.
/// Each layout's loop is plain code, written so that LLVM vectorises the column loops.
trait Rows64: Split {
    fn apply(self, a: &Affine64);
}

/// The f64 kernel as a [`Workload`]: the engine runs it inside its backend's
/// `#[target_feature]` entry, so the vectorised loops use that CPU's vectors. Every
/// backend, the reference included, runs the same loop (the same bits).
struct Geo64<'a, R> {
    a: &'a Affine64,
    rows: R,
}

impl<R: Rows64> Workload for Geo64<'_, R> {
    #[inline(always)]
    fn reference(self) {
        self.rows.apply(self.a);
    }
    #[inline(always)]
    fn simd<L: Lanes>(self) {
        self.rows.apply(self.a);
    }
}

/// A read-only slice (a column, or `DVec3`s), cut at an element index.
struct Part<'a, T>(&'a [T]);

/// A slice to write, cut at an element index.
struct PartMut<'a, T>(&'a mut [T]);

/// Points `.1` elements apart in one buffer, from the first point's x to the last one's z
/// (so the last point may end right after its z), cut at a point index (as `par::Strided`
/// for f32).
struct Stride<S>(S, usize);

impl<T: Sync> Split for Part<'_, T> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at(mid.min(self.0.len()));
        (Part(a), Part(b))
    }
}

impl<T: Send> Split for PartMut<'_, T> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at_mut(mid.min(self.0.len()));
        (PartMut(a), PartMut(b))
    }
}

impl<S: Split> Split for Stride<S> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at(mid.saturating_mul(self.1));
        (Stride(a, self.1), Stride(b, self.1))
    }
}

/// Three columns in place.
impl Rows64 for [PartMut<'_, f64>; 3] {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        let [x, y, z] = self;
        for ((x, y), z) in x.0.iter_mut().zip(y.0.iter_mut()).zip(z.0.iter_mut()) {
            [*x, *y, *z] = a.xyz(*x, *y, *z);
        }
    }
}

/// Three columns into three more.
impl Rows64 for ([Part<'_, f64>; 3], [PartMut<'_, f64>; 3]) {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        let ([x, y, z], [xo, yo, zo]) = self;
        let src = x.0.iter().zip(y.0).zip(z.0);
        let dst = xo.0.iter_mut().zip(yo.0.iter_mut()).zip(zo.0.iter_mut());
        for (((x, y), z), ((xo, yo), zo)) in src.zip(dst) {
            [*xo, *yo, *zo] = a.xyz(*x, *y, *z);
        }
    }
}

/// `DVec3`s in place.
impl Rows64 for PartMut<'_, DVec3> {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        for v in self.0.iter_mut() {
            *v = DVec3::from_array(a.xyz(v.x, v.y, v.z));
        }
    }
}

/// `DVec3`s into `DVec3`s.
impl Rows64 for (Part<'_, DVec3>, PartMut<'_, DVec3>) {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        for (d, s) in self.1 .0.iter_mut().zip(self.0 .0) {
            *d = DVec3::from_array(a.xyz(s.x, s.y, s.z));
        }
    }
}

/// A strided view in place: each chunk starts at a point's x and holds at least its three
/// elements (the view ends at the last point's z).
impl Rows64 for Stride<PartMut<'_, f64>> {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        for p in self.0 .0.chunks_mut(self.1) {
            let v = a.point(p);
            p[..3].copy_from_slice(&v);
        }
    }
}

/// One strided view into another.
impl Rows64 for (Stride<Part<'_, f64>>, Stride<PartMut<'_, f64>>) {
    #[inline(always)]
    fn apply(self, a: &Affine64) {
        let a = *a;
        let (src, dst) = self;
        for (d, s) in dst.0 .0.chunks_mut(dst.1).zip(src.0 .0.chunks(src.1)) {
            let v = a.point(s);
            d[..3].copy_from_slice(&v);
        }
    }
}

/// The rotation of `q` alone, as the f32 dual quaternion the kernel takes.
fn rotation_f32(q: &DDualQuat) -> DualQuat {
    let r = q.real;
    DualQuat::from_rotation(Quat::from_xyzw(
        r.x as f32, r.y as f32, r.z as f32, r.w as f32,
    ))
}

/// The most a local frame's bounding box spans on any axis (coordinate units, metres for
/// georeferenced data): half-diagonal at most 887, so the f32 offsets carry at most
/// `4 ε₃₂ · 887` = 4.3e-4 of kernel error (DESIGN's bound), typically a quarter of that.
const FRAME_EXTENT: f64 = 1024.0;

/// Scratch f32 columns for one block's local offsets, and the block's frames.
struct LocalBlock {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// `(end, centre)` of each run of the block, in order (a run starts where the one
    /// before it ends).
    frames: Vec<(usize, DVec3)>,
}

impl LocalBlock {
    fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            frames: Vec::new(),
        }
    }

    /// One block (at most `GEO_BLOCK` points): frames, local f32 offsets, the engine's
    /// rotation (one call), back to f64 around each moved centre.
    fn run(
        &mut self,
        engine: &Engine,
        q: &DDualQuat,
        rot: &DualQuat,
        [bx, by, bz]: [&mut [f64]; 3],
    ) -> Result<(), Error> {
        let k = bx.len();
        frames(bx, by, bz, &mut self.frames);
        let mut start = 0;
        for &(end, c) in &self.frames {
            for i in start..end {
                self.x[i] = (bx[i] - c.x) as f32;
                self.y[i] = (by[i] - c.y) as f32;
                self.z[i] = (bz[i] - c.z) as f32;
            }
            start = end;
        }
        let (lx, ly, lz) = (&mut self.x[..k], &mut self.y[..k], &mut self.z[..k]);
        engine.transform_xyz_columns_in_place(rot, lx, ly, lz)?;
        let mut start = 0;
        for &(end, c) in &self.frames {
            let moved = q.transform_point3(c);
            for i in start..end {
                bx[i] = moved.x + f64::from(lx[i]);
                by[i] = moved.y + f64::from(ly[i]);
                bz[i] = moved.z + f64::from(lz[i]);
            }
            start = end;
        }
        Ok(())
    }
}

/// Cuts the points into runs of consecutive points whose bounding box (of finite
/// coordinates) spans at most [`FRAME_EXTENT`] on every axis, greedily: a point that would
/// stretch the box further starts the next run. Writes `(end, centre of the box)` a run
/// (a coordinate with no finite value in its run has centre 0).
fn frames(x: &[f64], y: &[f64], z: &[f64], out: &mut Vec<(usize, DVec3)>) {
    out.clear();
    let n = x.len();
    let mut i = 0;
    while i < n {
        let start = i;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        while i < n {
            let p = [x[i], y[i], z[i]];
            let (mut nlo, mut nhi) = (lo, hi);
            let mut wide = false;
            for a in 0..3 {
                if p[a].is_finite() {
                    nlo[a] = nlo[a].min(p[a]);
                    nhi[a] = nhi[a].max(p[a]);
                    wide |= nhi[a] - nlo[a] > FRAME_EXTENT;
                }
            }
            if wide && i > start {
                break;
            }
            (lo, hi) = (nlo, nhi);
            i += 1;
        }
        let mut c = [0.0f64; 3];
        for a in 0..3 {
            if lo[a] <= hi[a] {
                c[a] = 0.5 * (lo[a] + hi[a]);
            }
        }
        out.push((i, DVec3::from_array(c)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    fn motion() -> DDualQuat {
        let axis = DVec3::new(1.0, -2.0, 0.5).normalize();
        DDualQuat::from_rotation_translation(
            DQuat::from_axis_angle(axis, 37f64.to_radians()),
            DVec3::new(1000.25, -2000.5, 30.125),
        )
    }

    /// One outlier at 1e7 among points within 10 of the origin: it gets a frame of its own,
    /// and every other point's error against the f64 motion stays within DESIGN's
    /// `4 ε₃₂ · max(1, r)`, `r` the half-diagonal of a box of side 20 (its run), on every
    /// backend. (With one frame for the block, centred between the two, the others erred by
    /// about 0.3.)
    #[test]
    fn an_outlier_moves_no_other_points_error() {
        let n = 300;
        let mut pts: Vec<DVec3> = (0..n)
            .map(|i| {
                let f = i as f64;
                DVec3::new(
                    10.0 * (0.37 * f).sin(),
                    10.0 * (0.91 * f + 1.0).cos(),
                    10.0 * (0.13 * f).sin(),
                )
            })
            .collect();
        pts[140] = DVec3::new(1.0e7, -1.0e7, 5.0e6);
        let q = motion();
        let budget = 4.0 * f64::from(f32::EPSILON) * (3.0f64.sqrt() * 10.0);
        for b in crate::Backend::available() {
            let e = Engine::new().with_backend(b).unwrap();
            let mut x: Vec<f64> = pts.iter().map(|p| p.x).collect();
            let mut y: Vec<f64> = pts.iter().map(|p| p.y).collect();
            let mut z: Vec<f64> = pts.iter().map(|p| p.z).collect();
            e.transform_dvec3_columns_local_f32_in_place(&q, &mut x, &mut y, &mut z)
                .unwrap();
            for (i, p) in pts.iter().enumerate() {
                let exact = q.transform_point3(*p);
                let err = (DVec3::new(x[i], y[i], z[i]) - exact).length();
                let bound = if i == 140 { 1e-6 } else { budget };
                assert!(
                    err <= bound,
                    "{b}: point {i} errs by {err:e} (bound {bound:e})"
                );
            }
        }
    }

    /// Points at survey magnitudes (a 2 km box around (5e5, 5e6, 300) m), deterministic.
    fn survey(n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let f = i as f64;
                DVec3::new(
                    5e5 + 1000.0 * (0.37 * f).sin(),
                    5e6 + 1000.0 * (0.91 * f + 1.0).cos(),
                    300.0 + 50.0 * (0.13 * f).sin(),
                )
            })
            .collect()
    }

    /// The engines to check: every backend, serial and split at every length.
    fn engines() -> Vec<Engine> {
        let mut v = Vec::new();
        for b in crate::Backend::available() {
            let e = Engine::new().with_backend(b).unwrap();
            v.push(e.serial());
            v.push(e.with_parallel_threshold(std::time::Duration::ZERO));
        }
        v
    }

    /// The out-of-place and strided f64 entries give the bits of the in-place column kernel
    /// (the existing f64 path, itself held to an independent f64 motion in
    /// tests/cloud_geo.rs), and are within a few ulps of the scalar algebra's
    /// `transform_point3`, on every backend, serial and parallel, at lengths around the
    /// lane widths and a large odd one; the elements between strided points are untouched.
    #[test]
    fn f64_out_of_place_and_strided_match_the_in_place_kernel() {
        let q = motion();
        for n in [0, 1, 3, 4, 5, 8, 9, 17, 1001, 70_001] {
            let p = survey(n);
            let [mut x, mut y, mut z] =
                [0, 1, 2].map(|k| p.iter().map(|v| v[k]).collect::<Vec<f64>>());
            Engine::new()
                .serial()
                .transform_dvec3_columns_in_place(&q, &mut x, &mut y, &mut z)
                .unwrap();
            let want: Vec<DVec3> = (0..n).map(|i| DVec3::new(x[i], y[i], z[i])).collect();
            for (i, v) in p.iter().enumerate() {
                let exact = q.transform_point3(*v);
                assert!((want[i] - exact).abs().max_element() <= 8.0 * 5e6 * f64::EPSILON);
            }
            for e in engines() {
                // AoS out of place
                let mut dst = vec![DVec3::splat(-1.0); n];
                e.transform_dvec3s(&q, &p, &mut dst).unwrap();
                assert!(dst == want, "transform_dvec3s, n = {n}");
                // columns out of place
                let [sx, sy, sz] = [0, 1, 2].map(|k| p.iter().map(|v| v[k]).collect::<Vec<f64>>());
                let (mut xo, mut yo, mut zo) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                e.transform_dvec3_columns(&q, &sx, &sy, &sz, &mut xo, &mut yo, &mut zo)
                    .unwrap();
                assert!(
                    xo == x && yo == y && zo == z,
                    "transform_dvec3_columns, n = {n}"
                );
                // strided in place: offset 2, stride 7, a marker in every other element
                let (off, st) = (2, 7);
                let mut buf = vec![f64::from_bits(0x7FF8_DEAD_BEEF_0001); off + n * st];
                for (i, v) in p.iter().enumerate() {
                    buf[off + i * st..off + i * st + 3].copy_from_slice(&v.to_array());
                }
                let before = buf.clone();
                e.transform_dvec3_strided_in_place(&q, &mut buf, off, st, n)
                    .unwrap();
                for (k, (a, b)) in buf.iter().zip(&before).enumerate() {
                    let in_point = k >= off && (k - off) % st < 3 && (k - off) / st < n;
                    if in_point {
                        let (i, c) = ((k - off) / st, (k - off) % st);
                        assert_eq!(*a, want[i][c], "strided in place, n = {n}, point {i}");
                    } else {
                        assert_eq!(a.to_bits(), b.to_bits(), "element {k} between points");
                    }
                }
                // strided into strided (stride 7 into stride 4) and into C-order rows
                for dst_stride in [3, 4] {
                    let mut out = vec![-7.0; n * dst_stride];
                    let src = &before[off..];
                    e.transform_dvec3_strided(&q, src, st, &mut out, dst_stride, n)
                        .unwrap();
                    for i in 0..n {
                        assert_eq!(out[i * dst_stride..i * dst_stride + 3], want[i].to_array());
                        if dst_stride == 4 {
                            assert_eq!(out[i * 4 + 3], -7.0);
                        }
                    }
                }
            }
        }
    }

    /// Vectors through the strided entry: rotation only, as the vector column kernel.
    #[test]
    fn f64_strided_vectors_rotate_only() {
        let q = motion();
        let p = survey(33);
        let [mut x, mut y, mut z] = [0, 1, 2].map(|k| p.iter().map(|v| v[k]).collect::<Vec<f64>>());
        Engine::new()
            .transform_dvec3_vector_columns_in_place(&q, &mut x, &mut y, &mut z)
            .unwrap();
        let mut buf: Vec<f64> = p.iter().flat_map(|v| [v.x, v.y, v.z, 0.5]).collect();
        Engine::new()
            .transform_dvec3_strided_vectors_in_place(&q, &mut buf, 0, 4, p.len())
            .unwrap();
        for i in 0..p.len() {
            assert_eq!(buf[4 * i..4 * i + 4], [x[i], y[i], z[i], 0.5]);
            let exact = q.transform_vector3(p[i]);
            assert!((DVec3::new(x[i], y[i], z[i]) - exact).length() < 1e-8);
        }
    }

    /// Lengths, strides and bounds are checked before anything is written.
    #[test]
    fn f64_entries_check_before_writing() {
        let q = motion();
        let e = Engine::new();
        let src = survey(3);
        let mut dst = vec![DVec3::ZERO; 2];
        assert_eq!(
            e.transform_dvec3s(&q, &src, &mut dst),
            Err(Error::LengthMismatch {
                expected: 3,
                found: 2
            })
        );
        assert!(dst.iter().all(|v| *v == DVec3::ZERO));
        let (a, mut o) = (vec![1.0; 3], vec![0.0; 3]);
        let mut short = vec![0.0; 2];
        assert!(e
            .transform_dvec3_columns(&q, &a, &a, &a, &mut o.clone(), &mut short, &mut o)
            .is_err());
        assert!(o.iter().all(|v| *v == 0.0) && short.iter().all(|v| *v == 0.0));
        let mut buf = vec![1.0; 10];
        assert!(matches!(
            e.transform_dvec3_strided_in_place(&q, &mut buf, 0, 2, 3),
            Err(Error::BadStride { .. })
        ));
        assert!(matches!(
            e.transform_dvec3_strided_in_place(&q, &mut buf, 2, 4, 3),
            Err(Error::OutOfBounds {
                needed: 13,
                len: 10
            })
        ));
        let mut out = vec![0.0; 8];
        assert!(matches!(
            e.transform_dvec3_strided(&q, &buf, 3, &mut out, 3, 3),
            Err(Error::OutOfBounds { needed: 9, len: 8 })
        ));
        assert!(matches!(
            e.transform_dvec3_strided(&q, &buf, 5, &mut out, 3, 3),
            Err(Error::OutOfBounds {
                needed: 13,
                len: 10
            })
        ));
        assert!(buf.iter().all(|v| *v == 1.0) && out.iter().all(|v| *v == 0.0));
        // no points: any stride, nothing touched
        e.transform_dvec3_strided_in_place(&q, &mut buf, 0, 0, 0)
            .unwrap();
        e.transform_dvec3_strided(&q, &[], 0, &mut [], 0, 0)
            .unwrap();
    }

    /// Runs are cut where the box would pass the extent, NaN coordinates are left out of the
    /// boxes, and consecutive near points share a frame.
    #[test]
    fn frames_cut_by_extent() {
        let x = [0.0, 500.0, 1000.0, 1024.5, 5.0e6, f64::NAN, 3.0];
        let y = [0.0, 0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0];
        let z = [0.0; 7];
        let mut out = Vec::new();
        frames(&x, &y, &z, &mut out);
        let ends: Vec<usize> = out.iter().map(|f| f.0).collect();
        assert_eq!(ends, [3, 4, 6, 7]);
        assert_eq!(out[0].1, DVec3::new(500.0, 0.0, 0.0));
        assert_eq!(out[1].1, DVec3::new(1024.5, 0.0, 0.0));
        assert_eq!(out[2].1, DVec3::new(5.0e6, 0.0, 0.0));
        frames(&[], &[], &[], &mut out);
        assert!(out.is_empty());
    }
}
