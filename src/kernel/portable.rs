//! The [`Lanes`] trait for glam's `Vec4` (4 lanes): runs wherever glam runs (SSE2, NEON,
//! wasm simd128 or scalar), with no `unsafe`.

use super::lanes::{gather_strided, scatter_strided, strided_span, Lanes, SkinLanes};
use glam::{BVec4A, Vec4};

/// The skinning operations' portable defaults (one float a lane through stack buffers).
impl SkinLanes for Vec4 {}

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
    fn load_strided(s: &[f32], stride: usize, m: usize) -> [Self; 3] {
        if m < 4 || stride < 3 || strided_span(4, stride, 3) > s.len() {
            return gather_strided(s, stride, m);
        }
        // Vectors built from the points' floats directly (no stack round trip, whose 4-byte
        // stores then 16-byte load cost a store-forwarding stall each).
        let (a, b) = (&s[..3], &s[stride..stride + 3]);
        let (c, d) = (
            &s[2 * stride..2 * stride + 3],
            &s[3 * stride..3 * stride + 3],
        );
        [
            Vec4::new(a[0], b[0], c[0], d[0]),
            Vec4::new(a[1], b[1], c[1], d[1]),
            Vec4::new(a[2], b[2], c[2], d[2]),
        ]
    }
    #[inline(always)]
    fn store_strided(v: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        if m < 4 || stride < 3 || strided_span(4, stride, 3) > s.len() {
            return scatter_strided(v, s, stride, m);
        }
        let [x, y, z] = [v[0].to_array(), v[1].to_array(), v[2].to_array()];
        for i in 0..4 {
            let p = &mut s[i * stride..i * stride + 3];
            (p[0], p[1], p[2]) = (x[i], y[i], z[i]);
        }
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
