//! Georeferenced precision: rigid motions of f64 coordinates (UTM, state plane: 1e5 to 1e7
//! metres), for point clouds whose files store millimetres at millions of metres.
//!
//! This file provides, on [`Engine`]:
//!
//! - [`Engine::transform_dvec3_columns_in_place`] (three f64 columns),
//!   [`Engine::transform_dvec3s_in_place`] (`&mut [DVec3]`) and
//!   [`Engine::transform_dvec3_vector_columns_in_place`] (directions): a **native f64
//!   kernel**. The motion becomes a 3x4 f64 matrix once per call; each point costs 9
//!   multiplies and 9 adds in f64 (LLVM vectorises the column loop), split across cores by
//!   the engine's own parallel policy and threshold ([`Engine::parallel_threshold`]). Its error is f64
//!   rounding: a few ulps of max(|p|, |t|), 1e-10 m at 1e6 m. This is what the `cloud`
//!   module uses by default, so LAS integers are the correctly rounded values of the motion.
//! - [`Engine::transform_dvec3_columns_local_f32_in_place`]: the same through the engine's
//!   f32 SIMD kernel in a **local frame** per block of [`GEO_BLOCK`] points: `c` = the centre
//!   of the block's bounding box, the offsets `p - c` rounded to f32 and rotated by
//!   [`Engine::transform_xyz_columns_in_place`], then `p' = (R (p - c))_f32 + (R c + t)` in
//!   f64. Its error is f64 rounding plus what the f32 kernel adds to the local offsets:
//!   about `2 ε₃₂ · r` in practice, DESIGN's `4 ε₃₂ · max(1, r)` at worst, with `r` the
//!   block's half-diagonal, independent of the distance from the origin.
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

use crate::error::check_len;
use crate::par::{self, Cost, Split};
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
        let a = Affine64::new(q);
        let n = p.len();
        par::run(Vec3s(p), n, self.policy(), COST64, &|c: Vec3s<'_>| {
            for v in c.0.iter_mut() {
                *v = a.point(*v);
            }
        });
        Ok(())
    }

    /// `p = q.transform_point3(p)` on three f64 columns through the engine's f32 SIMD kernel
    /// in a local frame: per block of 4096 points, `c` = the centre of the block's bounding
    /// box, `p - c` rounded to f32 and rotated by
    /// [`transform_xyz_columns_in_place`](Self::transform_xyz_columns_in_place), then
    /// `p' = (R (p - c))_f32 + (R c + t)` in f64. Error: f64 rounding plus what the f32 kernel
    /// adds to the local offsets, about `2 ε₃₂ · r` in practice and DESIGN's
    /// `4 ε₃₂ · max(1, r)` at worst, `r` the block's half-diagonal, however far the cloud is
    /// from the origin (Autzen: 3.2e-5 m, where a plain f32 pipeline errs by 8.2e-2 m).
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
        let mut a = Affine64::new(q);
        if rotate_only {
            a.t = DVec3::ZERO;
        }
        par::run(Cols64([x, y, z]), n, self.policy(), COST64, &|c: Cols64<
            '_,
        >| {
            let [x, y, z] = c.0;
            a.columns(x, y, z);
        });
        Ok(())
    }
}

/// One f64 point in place: 24 bytes read, 24 written, 18 flops (vectorised: well under the
/// memory time).
const COST64: Cost = Cost { bytes: 48, ns: 0.1 };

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

    #[inline]
    fn point(&self, p: DVec3) -> DVec3 {
        self.m.x_axis * p.x + self.m.y_axis * p.y + self.m.z_axis * p.z + self.t
    }

    /// The column loop, written so that LLVM vectorises it (no FMA calls: without the `fma`
    /// target feature `mul_add` is a library call).
    #[inline]
    fn columns(&self, x: &mut [f64], y: &mut [f64], z: &mut [f64]) {
        let (c0, c1, c2, t) = (self.m.x_axis, self.m.y_axis, self.m.z_axis, self.t);
        for ((x, y), z) in x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut()) {
            let (a, b, c) = (*x, *y, *z);
            *x = c0.x * a + c1.x * b + c2.x * c + t.x;
            *y = c0.y * a + c1.y * b + c2.y * c + t.y;
            *z = c0.z * a + c1.z * b + c2.z * c + t.z;
        }
    }
}

/// Three f64 columns, cut together for the engine's parallel split.
struct Cols64<'a>([&'a mut [f64]; 3]);

impl Split for Cols64<'_> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let [x, y, z] = self.0;
        let (x0, x1) = x.split_at_mut(mid);
        let (y0, y1) = y.split_at_mut(mid);
        let (z0, z1) = z.split_at_mut(mid);
        (Cols64([x0, y0, z0]), Cols64([x1, y1, z1]))
    }
}

/// `&mut [DVec3]`, cut for the engine's parallel split.
struct Vec3s<'a>(&'a mut [DVec3]);

impl Split for Vec3s<'_> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at_mut(mid);
        (Vec3s(a), Vec3s(b))
    }
}

/// The rotation of `q` alone, as the f32 dual quaternion the kernel takes.
fn rotation_f32(q: &DDualQuat) -> DualQuat {
    let r = q.real;
    DualQuat::from_rotation(Quat::from_xyzw(
        r.x as f32, r.y as f32, r.z as f32, r.w as f32,
    ))
}

/// Scratch f32 columns for one block's local offsets.
struct LocalBlock {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl LocalBlock {
    fn new(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
        }
    }

    /// One block (at most `GEO_BLOCK` points): centre, local f32 offsets, the engine's
    /// rotation, back to f64 around the moved centre.
    fn run(
        &mut self,
        engine: &Engine,
        q: &DDualQuat,
        rot: &DualQuat,
        [bx, by, bz]: [&mut [f64]; 3],
    ) -> Result<(), Error> {
        let k = bx.len();
        let c = DVec3::new(centre(bx), centre(by), centre(bz));
        for i in 0..k {
            self.x[i] = (bx[i] - c.x) as f32;
            self.y[i] = (by[i] - c.y) as f32;
            self.z[i] = (bz[i] - c.z) as f32;
        }
        let (lx, ly, lz) = (&mut self.x[..k], &mut self.y[..k], &mut self.z[..k]);
        engine.transform_xyz_columns_in_place(rot, lx, ly, lz)?;
        let moved = q.transform_point3(c);
        for i in 0..k {
            bx[i] = moved.x + f64::from(lx[i]);
            by[i] = moved.y + f64::from(ly[i]);
            bz[i] = moved.z + f64::from(lz[i]);
        }
        Ok(())
    }
}

/// The midpoint of the finite values of `v` (0 when there are none).
fn centre(v: &[f64]) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &a in v {
        if a.is_finite() {
            lo = lo.min(a);
            hi = hi.max(a);
        }
    }
    if lo <= hi {
        0.5 * (lo + hi)
    } else {
        0.0
    }
}
