//! Georeferenced precision: rigid motions of f64 coordinates (UTM, state plane: 1e5 to 1e7
//! metres) through the engine's f32 kernels, in a local frame.
//!
//! This file provides [`Engine::transform_dvec3_columns_in_place`] (three f64 columns),
//! [`Engine::transform_dvec3s_in_place`] (`&mut [DVec3]`) and [`GEO_BLOCK`].
//!
//! # Method: a local frame per block, not a native f64 kernel
//!
//! A plain f32 pipeline rounds a coordinate of 5e6 m to 0.5 m: an order of magnitude worse
//! than a lidar file's centimetres. Here the points go through the engine in blocks of
//! [`GEO_BLOCK`] points; for each block, in f64:
//!
//! 1. `c` = the centre of the block's bounding box;
//! 2. the local offsets `p - c` are rounded to f32 and rotated by the engine's f32 kernel
//!    ([`Engine::transform_xyz_columns_in_place`] with the rotation of `q` alone);
//! 3. `p' = (R (p - c))_f32 + q(c)`, with `q(c) = R c + t` computed in f64.
//!
//! So the error is the f64 rounding of the exact motion plus what the f32 kernel adds to the
//! local offsets: at most about `8 ε₃₂ · max(1, r)` with `r` the half-diagonal of the block's
//! bounding box (`ε₃₂ / 2` for rounding `p - c` to f32, the rotation rounded to f32 and the
//! kernel's `4 ε₃₂`, DESIGN's budget), independent of how far the cloud is from the origin.
//! Consecutive points of a lidar file are close, so `r` is metres to hundreds of metres, not
//! the survey's extent. Measured on `autzen_trim.laz` (110,000 points at 6.4e5 / 8.5e5 m,
//! 90° about +Z then a translation of (1000, -2000, 30) m, `tests/cloud.rs`): the largest
//! difference from the f64 motion is reported by the test `geo_error_on_autzen` and recorded
//! in BENCHMARKS.md ("Point-cloud files").
//!
//! NaN in a coordinate propagates to that point only (the block's centre ignores it).

use crate::error::check_len;
use crate::{DDualQuat, DualQuat, Engine, Error};
use glam::{DVec3, Quat};

/// Points a block of the georeferenced entry points: each block gets its own local frame.
/// Small enough that consecutive lidar points stay within metres to hundreds of metres of the
/// centre, large enough that the engine's per-call cost (a few tens of nanoseconds) is
/// nothing beside the block's work.
pub const GEO_BLOCK: usize = 4096;

impl Engine {
    /// `p = q.transform_point3(p)` on three f64 columns the caller owns (equal lengths, else
    /// [`Error::LengthMismatch`] and nothing is touched), through the f32 kernel in a local
    /// frame per block of [`GEO_BLOCK`] points (see the module docs of `geo.rs` for the
    /// error bound). `q` should be a unit dual quaternion.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::{DQuat, DVec3};
    /// // A UTM-sized coordinate keeps its millimetres: f32 alone would round it to 0.5 m.
    /// let q = DDualQuat::from_rotation_translation(DQuat::from_rotation_z(0.3), DVec3::new(10.0, 0.0, 0.0));
    /// let p = DVec3::new(637_012.345, 851_234.567, 412.5);
    /// let (mut x, mut y, mut z) = (vec![p.x], vec![p.y], vec![p.z]);
    /// Engine::new().transform_dvec3_columns_in_place(&q, &mut x, &mut y, &mut z)?;
    /// let exact = q.transform_point3(p);
    /// assert!((DVec3::new(x[0], y[0], z[0]) - exact).abs().max_element() < 1e-6);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3_columns_in_place(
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

    /// [`transform_dvec3_columns_in_place`](Self::transform_dvec3_columns_in_place) on
    /// `&mut [DVec3]` (AoS), with the same local frames and error bound.
    ///
    /// ```
    /// use dualquat::{DDualQuat, Engine};
    /// use glam::DVec3;
    /// let mut v = vec![DVec3::new(5.0e6, 1.0e5, 0.25); 3];
    /// Engine::new().transform_dvec3s_in_place(&DDualQuat::from_translation(DVec3::X), &mut v)?;
    /// assert!(v.iter().all(|p| (*p - DVec3::new(5.0e6 + 1.0, 1.0e5, 0.25)).length() < 1e-9));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn transform_dvec3s_in_place(&self, q: &DDualQuat, p: &mut [DVec3]) -> Result<(), Error> {
        let rot = rotation_f32(q);
        let m = p.len().min(GEO_BLOCK);
        let mut local = LocalBlock::new(m);
        let mut cols = [vec![0.0f64; m], vec![0.0f64; m], vec![0.0f64; m]];
        for block in p.chunks_mut(GEO_BLOCK) {
            let k = block.len();
            for (i, v) in block.iter().enumerate() {
                cols[0][i] = v.x;
                cols[1][i] = v.y;
                cols[2][i] = v.z;
            }
            let [cx, cy, cz] = &mut cols;
            local.run(self, q, &rot, [&mut cx[..k], &mut cy[..k], &mut cz[..k]])?;
            for (i, v) in block.iter_mut().enumerate() {
                *v = DVec3::new(cols[0][i], cols[1][i], cols[2][i]);
            }
        }
        Ok(())
    }
}

/// The rotation of `q` alone, as the f32 dual quaternion the kernel takes.
fn rotation_f32(q: &DDualQuat) -> DualQuat {
    let r = q.real;
    DualQuat::from_rotation(Quat::from_xyzw(r.x as f32, r.y as f32, r.z as f32, r.w as f32))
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
