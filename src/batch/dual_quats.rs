//! [`DualQuats`]: eight SoA columns.

use super::{Column, BLOCK};
use crate::DualQuat;

/// Dual quaternions in structure-of-arrays form: eight columns, in glam order
/// `real.x, real.y, real.z, real.w, dual.x, dual.y, dual.z, dual.w`.
///
/// Columns are padded with zeros to a multiple of 16 (the widest kernel's lanes); the padding is
/// internal.
///
/// ```
/// use dualquat::{DualQuat, DualQuats};
/// use glam::{Quat, Vec3};
///
/// let q = DualQuat::from_rotation_translation(Quat::from_rotation_z(0.5), Vec3::X);
/// let b = DualQuats::from_slice(&[DualQuat::IDENTITY, q]);
/// assert_eq!(b.len(), 2);
/// assert_eq!(b.get(1), Some(q));
/// assert_eq!(b.get(2), None);
/// ```
#[derive(Clone, Debug, Default)]
pub struct DualQuats {
    c: [Column; 8],
    len: usize,
}

impl DualQuats {
    /// `n` zero dual quaternions (not motions: see [`identity`](Self::identity)).
    #[must_use]
    pub fn zeros(n: usize) -> Self {
        Self {
            c: core::array::from_fn(|_| Column::zeros(n)),
            len: n,
        }
    }

    /// `n` identities.
    #[must_use]
    pub fn identity(n: usize) -> Self {
        let mut q = Self::zeros(n);
        q.c[3].get_mut(n).fill(1.0);
        q
    }

    /// The number of dual quaternions.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` when empty.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Transposes a slice into a new store.
    #[must_use]
    pub fn from_slice(v: &[DualQuat]) -> Self {
        let mut q = Self::zeros(v.len());
        for (b, src) in v.chunks(BLOCK).enumerate() {
            let o = b * BLOCK;
            let flat: &[f32] = bytemuck::cast_slice(src);
            for (k, col) in q.c.iter_mut().enumerate() {
                let col = &mut col.get_mut(o + src.len())[o..];
                for (i, d) in col.iter_mut().enumerate() {
                    *d = flat[i * 8 + k];
                }
            }
        }
        q
    }

    /// Element `i`, or `None` past the end.
    #[inline]
    #[must_use]
    pub fn get(&self, i: usize) -> Option<DualQuat> {
        (i < self.len).then(|| {
            let a: [f32; 8] = core::array::from_fn(|k| self.c[k].get(self.len)[i]);
            bytemuck::cast(a)
        })
    }

    /// Sets element `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[inline]
    pub fn set(&mut self, i: usize, q: DualQuat) {
        assert!(
            i < self.len,
            "index {i} out of range for {} dual quaternions",
            self.len
        );
        let a: [f32; 8] = bytemuck::cast(q);
        for (k, v) in a.into_iter().enumerate() {
            self.c[k].get_mut(self.len)[i] = v;
        }
    }

    /// The elements as a `Vec`.
    #[must_use]
    pub fn to_vec(&self) -> Vec<DualQuat> {
        let mut v = vec![DualQuat::ZERO; self.len];
        for (b, dst) in v.chunks_mut(BLOCK).enumerate() {
            let o = b * BLOCK;
            let m = dst.len();
            let flat: &mut [f32] = bytemuck::cast_slice_mut(dst);
            for (k, col) in self.c.iter().enumerate() {
                for (i, s) in col.get(o + m)[o..].iter().enumerate() {
                    flat[i * 8 + k] = *s;
                }
            }
        }
        v
    }

    /// Column `k` (0..8, glam order: real x y z w, dual x y z w), exactly `len()` floats.
    ///
    /// # Panics
    /// When `k >= 8`.
    #[inline]
    #[must_use]
    pub fn column(&self, k: usize) -> &[f32] {
        self.c[k].get(self.len)
    }

    /// The eight columns, exact length.
    #[inline]
    pub(crate) fn columns(&self) -> [&[f32]; 8] {
        let n = self.len;
        core::array::from_fn(|k| self.c[k].get(n))
    }

    /// The eight columns, exact length, mutable.
    #[inline]
    pub(crate) fn columns_mut(&mut self) -> [&mut [f32]; 8] {
        let n = self.len;
        let [a, b, c, d, e, f, g, h] = &mut self.c;
        [
            a.get_mut(n),
            b.get_mut(n),
            c.get_mut(n),
            d.get_mut(n),
            e.get_mut(n),
            f.get_mut(n),
            g.get_mut(n),
            h.get_mut(n),
        ]
    }
}

impl PartialEq for DualQuats {
    /// Equal lengths and equal values (padding does not count).
    fn eq(&self, o: &Self) -> bool {
        self.len == o.len && self.columns() == o.columns()
    }
}

impl From<&[DualQuat]> for DualQuats {
    fn from(v: &[DualQuat]) -> Self {
        Self::from_slice(v)
    }
}
