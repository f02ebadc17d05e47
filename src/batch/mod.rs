//! Structure-of-arrays (SoA) stores for the batch engine: [`Points`] and [`DualQuats`].
//!
//! Each column is a `Vec<f32>`. A column the store allocates itself is padded with zeros to a
//! multiple of 16 floats and starts on a 64-byte boundary, so a 16-lane
//! store is one cache line; a column taken from the caller ([`Points::from_columns`]) is kept
//! as it is, unpadded. The padding is never part of the data (`len()` and the column views are
//! exact), and the kernels never read or write past a column's length (their last partial
//! vector is masked). The AoS <-> SoA transposes run in cache-sized blocks, and this module
//! holds the crate's only `bytemuck` casts.

mod dual_quats;
mod points;

use core::sync::atomic::{AtomicUsize, Ordering};
pub use dual_quats::DualQuats;
pub use points::Points;

/// The padding unit of every column: the widest kernel (AVX-512, 16 `f32` lanes).
pub(crate) const LANES: usize = 16;

/// Points per block of the AoS <-> SoA transposes (three 4 KiB column blocks: L1-sized).
pub(crate) const BLOCK: usize = 1024;

/// `n` rounded up to a multiple of [`LANES`].
#[inline]
pub(crate) const fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// Byte alignment of the columns a store allocates itself: one cache line, so a 16-lane
/// store never splits across two lines.
pub(crate) const ALIGN: usize = 64;

/// Columns of at least this many bytes are staggered (see [`Column::zeros`]).
const STAGGER_MIN_BYTES: usize = 64 << 10;
/// Distinct offsets given to large columns in turn, `STAGGER_STEP` bytes apart: 16 slots
/// spread a kernel's streams (up to 14 for one DQ per point) over the whole 4 KiB page.
const STAGGER_SLOTS: usize = 16;
/// Bytes between two stagger slots (4 cache lines).
const STAGGER_STEP: usize = 4096 / STAGGER_SLOTS;
/// The next large column's offset slot.
static NEXT_STAGGER: AtomicUsize = AtomicUsize::new(0);

/// One column: `cap` (a multiple of [`LANES`]) floats starting at `buf[off]`, where `off`
/// puts the start on an [`ALIGN`] boundary when the store allocated the column itself.
/// Everything past the data is zero.
#[derive(Debug, Default)]
pub(crate) struct Column {
    buf: Vec<f32>,
    off: usize,
    cap: usize,
}

impl Column {
    /// A zeroed, aligned column for `n` elements.
    pub(crate) fn zeros(n: usize) -> Self {
        let cap = padded(n);
        // Large columns come from fresh pages, all at the same offset within a 4 KiB page;
        // a kernel's input and output streams then alias in the low 12 address bits ("4K
        // aliasing": loads wait on unrelated stores). Each large column starts a different
        // number of cache lines into its allocation, so concurrent streams do not collide.
        let stagger = if cap * 4 >= STAGGER_MIN_BYTES {
            (NEXT_STAGGER.fetch_add(1, Ordering::Relaxed) % STAGGER_SLOTS) * (STAGGER_STEP / 4)
        } else {
            0
        };
        let slack = ALIGN / 4 - 1 + stagger;
        let buf = vec![0.0f32; cap + slack];
        let mis = buf.as_ptr() as usize % ALIGN;
        let off = if cap == 0 {
            0
        } else {
            ((ALIGN - mis) % ALIGN) / 4 + stagger
        };
        Self { buf, off, cap }
    }

    /// Takes `v` as it is: the caller's allocation (and so its alignment), no padding (the
    /// kernels never read past a column's length, so none is needed).
    pub(crate) fn from_vec(v: Vec<f32>) -> Self {
        let cap = v.len();
        Self {
            buf: v,
            off: 0,
            cap,
        }
    }

    /// The first `len` floats.
    #[inline]
    pub(crate) fn get(&self, len: usize) -> &[f32] {
        &self.buf[self.off..self.off + len]
    }

    /// The first `len` floats, mutable.
    #[inline]
    pub(crate) fn get_mut(&mut self, len: usize) -> &mut [f32] {
        &mut self.buf[self.off..self.off + len]
    }

    /// The first `len` floats as a `Vec` (moves the data down when the column had an
    /// aligning offset).
    pub(crate) fn into_vec(mut self, len: usize) -> Vec<f32> {
        self.buf.drain(..self.off);
        self.buf.truncate(len);
        self.buf
    }
}

impl Clone for Column {
    fn clone(&self) -> Self {
        let mut c = Self::zeros(self.cap);
        c.get_mut(self.cap).copy_from_slice(self.get(self.cap));
        c
    }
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
