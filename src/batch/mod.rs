//! Structure-of-arrays (SoA) stores for the batch engine: [`Points`] and [`DualQuats`].
//!
//! Each column is a `Vec<f32>` padded with zeros to a multiple of [`LANES`] floats, so a
//! kernel of any width can read whole vectors; the padding is never part of the data
//! (`len()` and the column views are exact) and the kernels never write it. The AoS <-> SoA
//! transposes run in cache-sized blocks, and this module holds the crate's only `bytemuck`
//! casts.

mod dual_quats;
mod points;

pub use dual_quats::DualQuats;
pub use points::Points;

/// The padding unit of every column: the widest kernel (AVX-512, 16 `f32` lanes).
pub const LANES: usize = 16;

/// Points per block of the AoS <-> SoA transposes (three 4 KiB column blocks: L1-sized).
pub(crate) const BLOCK: usize = 1024;

/// `n` rounded up to a multiple of [`LANES`].
#[inline]
pub(crate) const fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// A zeroed column of `padded(n)` floats.
#[inline]
pub(crate) fn column(n: usize) -> Vec<f32> {
    vec![0.0; padded(n)]
}

/// `&[Vec3]` as its flat `x, y, z, x, y, z, ...` floats.
#[inline]
pub(crate) fn flat_vec3s(v: &[glam::Vec3]) -> &[f32] {
    bytemuck::cast_slice(v)
}

/// `&mut [Vec3]` as its flat floats.
#[inline]
pub(crate) fn flat_vec3s_mut(v: &mut [glam::Vec3]) -> &mut [f32] {
    bytemuck::cast_slice_mut(v)
}

/// `&[[f32; 3]]` as its flat floats.
#[inline]
pub(crate) fn flat_xyz(v: &[[f32; 3]]) -> &[f32] {
    bytemuck::cast_slice(v)
}

/// `&mut [[f32; 3]]` as its flat floats.
#[inline]
pub(crate) fn flat_xyz_mut(v: &mut [[f32; 3]]) -> &mut [f32] {
    bytemuck::cast_slice_mut(v)
}
