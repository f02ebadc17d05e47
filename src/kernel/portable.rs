//! The [`Lanes`] trait for glam's `Vec4` (4 lanes): runs wherever glam runs (SSE2, NEON,
//! wasm simd128 or scalar), with no `unsafe`.

use super::lanes::{self, Lanes};
use super::Affine;
use glam::{BVec4A, Vec4};

impl Lanes for Vec4 {
    const N: usize = 4;
    const ALIGN: usize = 0;
    type Mask = BVec4A;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        Vec4::from_slice(s)
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        self.write_to_slice(s);
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self * o
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self / o
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // Not `Vec4::mul_add`: without the `fma` target feature it calls the software `fmaf`
        // per lane (about 50x slower). Unfused here.
        self * a + b
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Vec4::sqrt(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Vec4::floor(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> BVec4A {
        self.cmplt(o)
    }
    #[inline(always)]
    fn select(m: BVec4A, t: Self, f: Self) -> Self {
        Vec4::select(m, t, f)
    }
}

/// See [`lanes::points`].
pub(crate) fn points(a: &Affine, src: [&[f32]; 3], dst: [&mut [f32]; 3], stream: bool) {
    lanes::points::<Vec4>(a, src, dst, stream);
}
/// See [`lanes::points_in_place`].
pub(crate) fn points_in_place(a: &Affine, cols: [&mut [f32]; 3]) {
    lanes::points_in_place::<Vec4>(a, cols);
}
/// See [`lanes::vectors_in_place`].
pub(crate) fn vectors_in_place(a: &Affine, cols: [&mut [f32]; 3]) {
    lanes::vectors_in_place::<Vec4>(a, cols);
}
/// See [`lanes::points_each`].
pub(crate) fn points_each(q: [&[f32]; 8], p: [&[f32]; 3], dst: [&mut [f32]; 3], stream: bool) {
    lanes::points_each::<Vec4>(q, p, dst, stream);
}
/// See [`lanes::compose`].
pub(crate) fn compose(a: [&[f32]; 8], b: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    lanes::compose::<Vec4>(a, b, out, stream);
}
/// See [`lanes::normalize`].
pub(crate) fn normalize(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    lanes::normalize::<Vec4>(a, out, stream);
}
/// See [`lanes::inverse`].
pub(crate) fn inverse(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    lanes::inverse::<Vec4>(a, out, stream);
}
/// See [`lanes::sclerp`].
pub(crate) fn sclerp(a: [&[f32]; 8], b: [&[f32]; 8], t: f32, out: [&mut [f32]; 8], stream: bool) {
    lanes::sclerp::<Vec4>(a, b, t, out, stream);
}
/// See [`lanes::aos_points_in_place`].
pub(crate) fn aos_points_in_place(a: &Affine, flat: &mut [f32], rotate_only: bool) {
    lanes::aos_points_in_place::<Vec4>(a, flat, rotate_only);
}
/// See [`lanes::aos_points`].
pub(crate) fn aos_points(a: &Affine, src: &[f32], dst: &mut [f32]) {
    lanes::aos_points::<Vec4>(a, src, dst);
}
/// See [`lanes::deinterleave3`].
pub(crate) fn deinterleave3(flat: &[f32], cols: [&mut [f32]; 3]) {
    lanes::deinterleave3::<Vec4>(flat, cols);
}
/// See [`lanes::interleave3`].
pub(crate) fn interleave3(cols: [&[f32]; 3], flat: &mut [f32]) {
    lanes::interleave3::<Vec4>(cols, flat);
}
