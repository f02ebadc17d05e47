//! [`Lanes`] for [`F32x8`] (AVX2 + FMA, 8 lanes). Every method runs only inside the
//! [`Avx2`](super::Avx2) token's `#[target_feature]` entry (the parent module's soundness
//! argument), which is what each `// SAFETY: AVX2 present (module docs)` refers to.
//!
//! Contract beyond the trait's: the strided load reads 4 floats a point (the point and the
//! float after it) where that float lies inside the slice, and only the point's 3 floats
//! (masked loads, `vmaskmovps`) in the vector whose last point ends the slice; so it may read
//! the floats between points, never past the last point's `z`. The strided store writes only
//! the points' `x, y, z`, with plain 8- and 4-byte stores (no masked stores: `vmaskmovps` to
//! memory is microcoded on AMD Zen 1-3 and ran the strided path at a third of a scalar glam
//! loop).

#[cfg(target_arch = "x86")]
use core::arch::x86::*;
#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use super::F32x8;
use crate::kernel::lanes::{self, Lanes};

/// The AVX2 mask of the first `m` (< 8) lanes. Compiled for AVX2 (callers outside AVX2 code
/// need `unsafe` and must know the CPU has it).
#[inline]
#[target_feature(enable = "avx2")]
fn mask8(m: usize) -> __m256i {
    _mm256_cmpgt_epi32(
        _mm256_set1_epi32(m as i32),
        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
    )
}

/// Lane `i` of 8 interleaved points: where component `k` of point `i` lies among the three
/// vectors `a, b, c` (24 floats) is `3 i + k`; vector `(3 i + k) / 8`, lane `(3 i + k) % 8`.
/// For each component, the blend masks pick, lane by lane, the vector holding the component
/// of the point whose position in that vector is the lane; the permutation then sorts them.
const fn blend_masks(k: usize) -> (i32, i32) {
    // mask_b: lanes taken from b; mask_c: lanes taken from c (else a).
    let (mut mb, mut mc) = (0i32, 0i32);
    let mut i = 0;
    while i < 8 {
        let p = 3 * i + k;
        if p / 8 == 1 {
            mb |= 1 << (p % 8);
        }
        if p / 8 == 2 {
            mc |= 1 << (p % 8);
        }
        i += 1;
    }
    (mb, mc)
}

/// The permutation that moves component `k` of point `i` from lane `(3 i + k) % 8` to lane `i`.
const fn gather_perm(k: usize) -> [i32; 8] {
    let mut idx = [0i32; 8];
    let mut i = 0;
    while i < 8 {
        idx[i] = ((3 * i + k) % 8) as i32;
        i += 1;
    }
    idx
}

/// The inverse of [`gather_perm`]: lane `(3 i + k) % 8` takes lane `i`.
const fn scatter_perm(k: usize) -> [i32; 8] {
    let mut idx = [0i32; 8];
    let mut i = 0;
    while i < 8 {
        idx[(3 * i + k) % 8] = i as i32;
        i += 1;
    }
    idx
}

super::in_lane_transposes!(
    "avx",
    __m256,
    F32x8,
    _mm256_unpacklo_ps,
    _mm256_unpackhi_ps,
    _mm256_unpacklo_pd,
    _mm256_unpackhi_pd,
    _mm256_castps_pd,
    _mm256_castpd_ps
);

const GATHER8: [[i32; 8]; 3] = [gather_perm(0), gather_perm(1), gather_perm(2)];
const SCATTER8: [[i32; 8]; 3] = [scatter_perm(0), scatter_perm(1), scatter_perm(2)];
const BX: (i32, i32) = blend_masks(0);
const BY: (i32, i32) = blend_masks(1);
const BZ: (i32, i32) = blend_masks(2);

/// Registers `r[q]` (128-bit half `j`: point `4 j + q`, `x y z 0`) of the 8 points at
/// `p + i * stride` by masked loads of each point's 3 floats only: the strided load of the
/// vector that ends a view, out of the hot loop. Compiled for AVX2.
///
/// # Safety
/// The CPU has AVX2, and the floats `p + i * stride + 0..3`, `i < 8`, are readable.
#[cold]
#[inline(never)]
#[target_feature(enable = "avx2")]
unsafe fn load8_masked(p: *const f32, stride: usize) -> [__m256; 4] {
    let k = _mm_setr_epi32(-1, -1, -1, 0);
    let mut r = [_mm256_setzero_ps(); 4];
    for (q, rq) in r.iter_mut().enumerate() {
        // SAFETY: points q and 4 + q (< 8) are readable (the caller's contract); masked-off
        // floats are never accessed.
        unsafe {
            let lo = _mm_maskload_ps(p.add(q * stride), k);
            let hi = _mm_maskload_ps(p.add((4 + q) * stride), k);
            *rq = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi);
        }
    }
    r
}

/// Eight `i32` indices as a vector. Compiled for AVX (callers outside AVX code need `unsafe`
/// and must know the CPU has it).
#[inline]
#[target_feature(enable = "avx")]
fn index8(idx: &[i32; 8]) -> __m256i {
    // SAFETY: 32 readable bytes (a `[i32; 8]`); unaligned load; AVX enabled on this function.
    unsafe { _mm256_loadu_si256(idx.as_ptr().cast()) }
}

impl Lanes for F32x8 {
    const N: usize = 8;
    const ALIGN: usize = 32;
    type Mask = F32x8;
    const NATIVE_XYZ: bool = true;

    #[inline(always)]
    fn load_xyz(s: &[f32]) -> [Self; 3] {
        let (a, b, c) = (
            Self::load(&s[..8]),
            Self::load(&s[8..16]),
            Self::load(&s[16..24]),
        );
        // SAFETY: AVX2 present (module docs), so `index8` may run; pure register blends and
        // permutations.
        unsafe {
            let x = _mm256_blend_ps::<{ BX.1 }>(_mm256_blend_ps::<{ BX.0 }>(a.0, b.0), c.0);
            let y = _mm256_blend_ps::<{ BY.1 }>(_mm256_blend_ps::<{ BY.0 }>(a.0, b.0), c.0);
            let z = _mm256_blend_ps::<{ BZ.1 }>(_mm256_blend_ps::<{ BZ.0 }>(a.0, b.0), c.0);
            [
                Self(_mm256_permutevar8x32_ps(x, index8(&GATHER8[0]))),
                Self(_mm256_permutevar8x32_ps(y, index8(&GATHER8[1]))),
                Self(_mm256_permutevar8x32_ps(z, index8(&GATHER8[2]))),
            ]
        }
    }

    #[inline(always)]
    fn store_xyz(v: [Self; 3], d: &mut [f32]) {
        let d = &mut d[..24];
        // SAFETY: AVX2 present (module docs), so `index8` may run; pure register blends and
        // permutations.
        let (a, b, c) = unsafe {
            let x = _mm256_permutevar8x32_ps(v[0].0, index8(&SCATTER8[0]));
            let y = _mm256_permutevar8x32_ps(v[1].0, index8(&SCATTER8[1]));
            let z = _mm256_permutevar8x32_ps(v[2].0, index8(&SCATTER8[2]));
            // after the permutations, lane l of x, y, z holds the component that belongs at
            // lane l of one of a, b, c; the blend masks say which
            let a = _mm256_blend_ps::<{ !(BY.0 | BY.1) & 0xff }>(x, y);
            let a = _mm256_blend_ps::<{ !(BZ.0 | BZ.1) & 0xff }>(a, z);
            let b = _mm256_blend_ps::<{ BY.0 }>(x, y);
            let b = _mm256_blend_ps::<{ BZ.0 }>(b, z);
            let c = _mm256_blend_ps::<{ BY.1 }>(x, y);
            let c = _mm256_blend_ps::<{ BZ.1 }>(c, z);
            (Self(a), Self(b), Self(c))
        };
        a.store(&mut d[..8]);
        b.store(&mut d[8..16]);
        c.store(&mut d[16..24]);
    }

    #[inline(always)]
    fn load_strided(s: &[f32], stride: usize, m: usize) -> [Self; 3] {
        if m < 8 || stride < 3 || lanes::strided_span(8, stride, 3) > s.len() {
            return lanes::gather_strided(s, stride, m);
        }
        let p = s.as_ptr();
        // Register r[q], 128-bit half j, holds point 4 j + q (x y z and one more float).
        let r = if stride >= 4 && lanes::strided_span(8, stride, 4) <= s.len() {
            let mut r = [F32x8::zero().0; 4];
            // SAFETY: AVX2 present (module docs). Each load reads the 4 floats at
            // p + i * stride + 0..4, i < 8, inside `s` (checked above): the point and the
            // float after it, which lies before the next point (stride >= 4).
            unsafe {
                for (q, rq) in r.iter_mut().enumerate() {
                    let lo = _mm_loadu_ps(p.add(q * stride));
                    let hi = _mm_loadu_ps(p.add((4 + q) * stride));
                    *rq = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi);
                }
            }
            r
        } else {
            // The last vector of a view (or stride 3): only each point's 3 floats.
            // SAFETY: AVX2 present (module docs), so `load8_masked` may run; the 8 points'
            // floats p + i * stride + 0..3, i < 8, lie inside `s` (checked above).
            unsafe { load8_masked(p, stride) }
        };
        // SAFETY: AVX2 present (module docs), so `transpose_in_lanes` may run.
        unsafe { transpose_in_lanes(r) }
    }

    #[inline(always)]
    fn store_strided(v: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        if m < 8 || stride < 3 || lanes::strided_span(8, stride, 3) > s.len() {
            return lanes::scatter_strided(v, s, stride, m);
        }
        let p = s.as_mut_ptr();
        // Per point one 8-byte store (x y) and one 4-byte store (z): no masked stores
        // (`vmaskmovps` to memory is microcoded on AMD's Zen 1-3, ~10x a plain store) and
        // nothing but the point's 3 floats written.
        // SAFETY: AVX2 present (module docs). Every store writes floats p + i * stride + 0..2
        // (8 bytes) or + 2 (4 bytes) of a point i < 8, in bounds (checked above); unaligned
        // writes through `write_unaligned`.
        unsafe {
            let [x, y, z] = [v[0].0, v[1].0, v[2].0];
            // xy0: x0 y0 x1 y1 | x4 y4 x5 y5; xy1: x2 y2 x3 y3 | x6 y6 x7 y7
            let xy0 = _mm256_castps_pd(_mm256_unpacklo_ps(x, y));
            let xy1 = _mm256_castps_pd(_mm256_unpackhi_ps(x, y));
            let xy = [
                _mm256_castpd256_pd128(xy0),
                _mm256_castpd256_pd128(xy1),
                _mm256_extractf128_pd::<1>(xy0),
                _mm256_extractf128_pd::<1>(xy1),
            ];
            let zs = [_mm256_castps256_ps128(z), _mm256_extractf128_ps::<1>(z)];
            for (k, pair) in xy.iter().enumerate() {
                // points 2 k and 2 k + 1
                let i = 2 * k;
                let lo = p.add(i * stride);
                let hi = p.add((i + 1) * stride);
                lo.cast::<f64>().write_unaligned(_mm_cvtsd_f64(*pair));
                hi.cast::<f64>()
                    .write_unaligned(_mm_cvtsd_f64(_mm_unpackhi_pd(*pair, *pair)));
            }
            for (h, zh) in zs.iter().enumerate() {
                let q = p.add(4 * h * stride + 2);
                q.write_unaligned(_mm_cvtss_f32(*zh));
                q.add(stride)
                    .write_unaligned(_mm_cvtss_f32(_mm_shuffle_ps::<1>(*zh, *zh)));
                q.add(2 * stride)
                    .write_unaligned(_mm_cvtss_f32(_mm_shuffle_ps::<2>(*zh, *zh)));
                q.add(3 * stride)
                    .write_unaligned(_mm_cvtss_f32(_mm_shuffle_ps::<3>(*zh, *zh)));
            }
        }
    }

    #[inline(always)]
    fn splat(x: f32) -> Self {
        // SAFETY: AVX is present (module docs).
        unsafe { Self(_mm256_set1_ps(x)) }
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        assert!(s.len() >= 8);
        // SAFETY: 8 floats are readable (checked); unaligned load; AVX present.
        unsafe { Self(_mm256_loadu_ps(s.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        assert!(s.len() >= 8);
        // SAFETY: 8 floats are writable (checked); unaligned store; AVX present.
        unsafe { _mm256_storeu_ps(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn load_partial(s: &[f32]) -> Self {
        assert!(s.len() < 8);
        // SAFETY: AVX2 present (module docs), so `mask8` may run; the mask enables exactly the
        // first `s.len()` lanes, and masked-off lanes are neither read nor faulted on.
        unsafe { Self(_mm256_maskload_ps(s.as_ptr(), mask8(s.len()))) }
    }
    #[inline(always)]
    fn store_partial(self, s: &mut [f32]) {
        assert!(s.len() < 8);
        // SAFETY: as in `load_partial` (AVX2 present): only the first `s.len()` floats are
        // written.
        unsafe { _mm256_maskstore_ps(s.as_mut_ptr(), mask8(s.len()), self.0) }
    }
    #[inline(always)]
    fn store_stream(self, s: &mut [f32]) {
        assert!(s.len() >= 8);
        if (s.as_ptr() as usize).is_multiple_of(32) {
            // SAFETY: 8 writable floats at a 32-byte aligned address; AVX present.
            unsafe { _mm256_stream_ps(s.as_mut_ptr(), self.0) }
        } else {
            self.store(s);
        }
    }
    #[inline(always)]
    fn stream_fence() {
        // SAFETY: SSE is part of x86_64 and of every AVX CPU.
        unsafe { _mm_sfence() }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_add_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_sub_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_mul_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_div_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: FMA present (module docs).
        unsafe { Self(_mm256_fmadd_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn mul_sub(self, a: Self, b: Self) -> Self {
        // SAFETY: FMA present (module docs).
        unsafe { Self(_mm256_fmsub_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn neg_mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: FMA present (module docs).
        unsafe { Self(_mm256_fnmadd_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_sqrt_ps(self.0)) }
    }
    #[inline(always)]
    fn recip(self) -> Self {
        // SAFETY: AVX + FMA present (module docs). The 12-bit estimate and one Newton step
        // `x + x (1 - a x)`: about 23 bits.
        unsafe {
            let x = _mm256_rcp_ps(self.0);
            let e = _mm256_fnmadd_ps(self.0, x, _mm256_set1_ps(1.0));
            Self(_mm256_fmadd_ps(x, e, x))
        }
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_floor_ps(self.0)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn select(m: Self, t: Self, f: Self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe { Self(_mm256_blendv_ps(f.0, t.0, m.0)) }
    }
}
