//! [`Lanes`] for [`F32x16`] (AVX-512F + VL, 16 lanes). Every method runs only inside the
//! [`Avx512`](super::Avx512) token's `#[target_feature]` entry (the parent module's soundness
//! argument), which is what each `// SAFETY: AVX-512F present (module docs)` refers to.
//!
//! Contract beyond the trait's: the strided load reads whole vectors (strides 4 and 8) or 4
//! floats a point (other strides), so it may read the floats between points, but never past
//! the last point's `z` (`strided_span`; shorter views take the one-float path); the strided
//! store is masked to the points' `x, y, z`, so nothing between the points is written.

#[cfg(target_arch = "x86")]
use core::arch::x86::*;
#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use super::F32x16;
use crate::kernel::lanes::{self, Lanes};

/// `vpermt2ps` indices that gather component `k` of 16 interleaved points: first from the
/// first two vectors of 48 floats (`step` 0), then the rest from the third (`step` 1).
const fn gather_index(k: usize, step: usize) -> [i32; 16] {
    let mut idx = [0i32; 16];
    let mut i = 0;
    while i < 16 {
        let p = 3 * i + k; // position of point i's component k in the 48 floats
        idx[i] = if step == 0 {
            if p < 32 {
                p as i32
            } else {
                0
            }
        } else if p < 32 {
            i as i32
        } else {
            (16 + p - 32) as i32
        };
        i += 1;
    }
    idx
}

/// `vpermt2ps` indices that build output vector `v` (floats `16 v .. 16 v + 16`) of 16
/// interleaved points: `step` 0 takes `x` (0..16) and `y` (16..32), `step` 1 keeps those and
/// takes `z`.
const fn scatter_index(v: usize, step: usize) -> [i32; 16] {
    let mut idx = [0i32; 16];
    let mut j = 0;
    while j < 16 {
        let p = 16 * v + j;
        let (point, k) = (p / 3, p % 3);
        idx[j] = if step == 0 {
            match k {
                0 => point as i32,
                1 => (16 + point) as i32,
                _ => 0,
            }
        } else if k == 2 {
            (16 + point) as i32
        } else {
            j as i32
        };
        j += 1;
    }
    idx
}

const GATHER: [[[i32; 16]; 2]; 3] = [
    [gather_index(0, 0), gather_index(0, 1)],
    [gather_index(1, 0), gather_index(1, 1)],
    [gather_index(2, 0), gather_index(2, 1)],
];
const SCATTER: [[[i32; 16]; 2]; 3] = [
    [scatter_index(0, 0), scatter_index(0, 1)],
    [scatter_index(1, 0), scatter_index(1, 1)],
    [scatter_index(2, 0), scatter_index(2, 1)],
];

/// Sixteen `i32` indices as a vector. Compiled for AVX-512F (callers outside AVX-512 code
/// need `unsafe` and must know the CPU has it).
#[inline]
#[target_feature(enable = "avx512f")]
fn index16(idx: &[i32; 16]) -> __m512i {
    // SAFETY: 64 readable bytes (a `[i32; 16]`); unaligned load; AVX-512F enabled here.
    unsafe { _mm512_loadu_si512(idx.as_ptr().cast()) }
}

super::in_lane_transposes!(
    "avx512f",
    __m512,
    F32x16,
    _mm512_unpacklo_ps,
    _mm512_unpackhi_ps,
    _mm512_unpacklo_pd,
    _mm512_unpackhi_pd,
    _mm512_castps_pd,
    _mm512_castpd_ps
);

/// The floats that [`Lanes::load_strided`] of 16 points at `stride` reads on AVX-512: up to
/// the last point's `z` for stride 8, one float further otherwise (`usize::MAX` when that
/// overflows: then no buffer is long enough and the one-float path runs).
#[inline(always)]
fn strided_span(stride: usize) -> usize {
    lanes::strided_span(16, stride, if stride == 8 { 3 } else { 4 })
}

impl Lanes for F32x16 {
    const N: usize = 16;
    const ALIGN: usize = 64;
    type Mask = __mmask16;
    const NATIVE_XYZ: bool = true;

    #[inline(always)]
    fn load_xyz(s: &[f32]) -> [Self; 3] {
        let (a, b, c) = (
            Self::load(&s[..16]),
            Self::load(&s[16..32]),
            Self::load(&s[32..48]),
        );
        let mut out = [a; 3];
        for (k, o) in out.iter_mut().enumerate() {
            // SAFETY: AVX-512F present (module docs), so `index16` may run; pure register
            // shuffles.
            unsafe {
                let ab = _mm512_permutex2var_ps(a.0, index16(&GATHER[k][0]), b.0);
                *o = Self(_mm512_permutex2var_ps(ab, index16(&GATHER[k][1]), c.0));
            }
        }
        out
    }

    #[inline(always)]
    fn store_xyz(v: [Self; 3], d: &mut [f32]) {
        let d = &mut d[..48];
        for (j, chunk) in d.chunks_exact_mut(16).enumerate() {
            // SAFETY: AVX-512F present (module docs), so `index16` may run; pure register
            // shuffles.
            let w = unsafe {
                let xy = _mm512_permutex2var_ps(v[0].0, index16(&SCATTER[j][0]), v[1].0);
                Self(_mm512_permutex2var_ps(xy, index16(&SCATTER[j][1]), v[2].0))
            };
            w.store(chunk);
        }
    }

    #[inline(always)]
    fn load_strided(s: &[f32], stride: usize, m: usize) -> [Self; 3] {
        if m < 16 || stride < 4 || strided_span(stride) > s.len() {
            return lanes::gather_strided(s, stride, m);
        }
        let p = s.as_ptr();
        // Each register r[k] holds 4 points, one per 128-bit lane (x y z and one more
        // float); a 4x4 transpose inside each 128-bit lane gives x, y, z. Which point lands
        // in which lane is a fixed permutation of the 16, undone by `store_strided` (lanes
        // are independent in a kernel). The loads may read floats between the points (all
        // inside `s`); `store_strided` writes none of them.
        // SAFETY (all three cases): AVX-512F present (module docs); every float read lies
        // in p[..strided_span(stride)], in bounds (checked above): whole vectors at
        // p + 16 k (stride 4) and p + 32 k (stride 8), k <= 3; for stride 8 a masked load
        // at p + 32 k + 12 whose enabled floats are points 4 k + 2 and 4 k + 3 (masked-off
        // floats are never accessed); otherwise 4 floats at each point.
        // (Plain loops, no closures: everything here inlines into the caller's AVX-512 code.)
        let r: [__m512; 4] = unsafe {
            let mut r = [_mm512_setzero_ps(); 4];
            match stride {
                // 4 points a vector: lane j of r[k] is point 4 k + j.
                4 => {
                    for (k, rk) in r.iter_mut().enumerate() {
                        *rk = _mm512_loadu_ps(p.add(16 * k));
                    }
                }
                // 2 points a vector (at floats 0 and 8): lanes 0 and 2 of r[k] are points
                // 4 k and 4 k + 1 from one load; lanes 1 and 3 are 4 k + 2 and 4 k + 3 from
                // a load 4 floats before point 4 k + 2, merged in.
                8 => {
                    for (k, rk) in r.iter_mut().enumerate() {
                        let a = _mm512_loadu_ps(p.add(32 * k));
                        *rk = _mm512_mask_loadu_ps(a, 0x7070, p.add(32 * k + 12));
                    }
                }
                // Lane j of r[q] is point 4 j + q.
                _ => {
                    for (q, rq) in r.iter_mut().enumerate() {
                        let a = _mm512_castps128_ps512(_mm_loadu_ps(p.add(q * stride)));
                        let a = _mm512_insertf32x4::<1>(a, _mm_loadu_ps(p.add((4 + q) * stride)));
                        let a = _mm512_insertf32x4::<2>(a, _mm_loadu_ps(p.add((8 + q) * stride)));
                        *rq = _mm512_insertf32x4::<3>(a, _mm_loadu_ps(p.add((12 + q) * stride)));
                    }
                }
            }
            r
        };
        // SAFETY: AVX-512F present (module docs), so `transpose_in_lanes` may run.
        unsafe { transpose_in_lanes(r) }
    }

    #[inline(always)]
    fn store_strided(v: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        if m < 16 || stride < 4 || strided_span(stride) > s.len() {
            return lanes::scatter_strided(v, s, stride, m);
        }
        // SAFETY: AVX-512F present (module docs), so `untranspose_in_lanes` may run.
        let r = unsafe { untranspose_in_lanes([v[0].0, v[1].0, v[2].0]) };
        let p = s.as_mut_ptr();
        // The inverse of `load_strided`: the same registers, lanes and addresses, each store
        // masked to the x, y, z of its points, so nothing between the points is written.
        // SAFETY: AVX-512F + VL present (module docs); every enabled float is the x, y or z
        // of a point i <= 15, at p + i * stride + 0..3, in bounds (checked above), and
        // masked-off floats are never accessed.
        unsafe {
            match stride {
                4 => {
                    for (k, rk) in r.iter().enumerate() {
                        _mm512_mask_storeu_ps(p.add(16 * k), 0x7777, *rk);
                    }
                }
                8 => {
                    for (k, rk) in r.iter().enumerate() {
                        _mm512_mask_storeu_ps(p.add(32 * k), 0x0707, *rk);
                        _mm512_mask_storeu_ps(p.add(32 * k + 12), 0x7070, *rk);
                    }
                }
                _ => {
                    for (q, rq) in r.iter().enumerate() {
                        let (a0, a1) = (p.add(q * stride), p.add((4 + q) * stride));
                        let (a2, a3) = (p.add((8 + q) * stride), p.add((12 + q) * stride));
                        _mm_mask_storeu_ps(a0, 0b0111, _mm512_castps512_ps128(*rq));
                        _mm_mask_storeu_ps(a1, 0b0111, _mm512_extractf32x4_ps::<1>(*rq));
                        _mm_mask_storeu_ps(a2, 0b0111, _mm512_extractf32x4_ps::<2>(*rq));
                        _mm_mask_storeu_ps(a3, 0b0111, _mm512_extractf32x4_ps::<3>(*rq));
                    }
                }
            }
        }
    }

    const NATIVE_SHIFT: bool = true;

    #[inline(always)]
    fn concat_shift(self, next: Self, a: usize) -> Self {
        // SAFETY: AVX-512F present (module docs); a register permutation: index l + a picks
        // lane l + a of `self` below 16 and lane l + a - 16 of `next` from 16 on.
        unsafe {
            let idx = _mm512_add_epi32(
                _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                _mm512_set1_epi32(a as i32),
            );
            Self(_mm512_permutex2var_ps(self.0, idx, next.0))
        }
    }

    #[inline(always)]
    fn splat(x: f32) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_set1_ps(x)) }
    }
    #[inline(always)]
    fn load(s: &[f32]) -> Self {
        assert!(s.len() >= 16);
        // SAFETY: 16 floats are readable (checked); unaligned load; AVX-512F present.
        unsafe { Self(_mm512_loadu_ps(s.as_ptr())) }
    }
    #[inline(always)]
    fn store(self, s: &mut [f32]) {
        assert!(s.len() >= 16);
        // SAFETY: 16 floats are writable (checked); unaligned store; AVX-512F present.
        unsafe { _mm512_storeu_ps(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn load_partial(s: &[f32]) -> Self {
        assert!(s.len() < 16);
        let k: __mmask16 = (1u16 << s.len()) - 1;
        // SAFETY: AVX-512F present; the mask enables exactly the first `s.len()` lanes, and
        // masked-off lanes are neither read nor faulted on.
        unsafe { Self(_mm512_maskz_loadu_ps(k, s.as_ptr())) }
    }
    #[inline(always)]
    fn store_partial(self, s: &mut [f32]) {
        assert!(s.len() < 16);
        let k: __mmask16 = (1u16 << s.len()) - 1;
        // SAFETY: as in `load_partial`: only the first `s.len()` floats are written.
        unsafe { _mm512_mask_storeu_ps(s.as_mut_ptr(), k, self.0) }
    }
    #[inline(always)]
    fn store_stream(self, s: &mut [f32]) {
        assert!(s.len() >= 16);
        if (s.as_ptr() as usize).is_multiple_of(64) {
            // SAFETY: 16 writable floats at a 64-byte aligned address; AVX-512F present.
            unsafe { _mm512_stream_ps(s.as_mut_ptr(), self.0) }
        } else {
            self.store(s);
        }
    }
    #[inline(always)]
    fn stream_fence() {
        // SAFETY: SSE is part of x86_64 and of every AVX-512 CPU.
        unsafe { _mm_sfence() }
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_add_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_sub_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_mul_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_div_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_fmadd_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn mul_sub(self, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_fmsub_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn neg_mul_add(self, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_fnmadd_ps(self.0, a.0, b.0)) }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        // SAFETY: AVX-512F present (module docs); the casts only reinterpret bits.
        unsafe {
            Self(_mm512_castsi512_ps(_mm512_xor_si512(
                _mm512_castps_si512(self.0),
                _mm512_set1_epi32(i32::MIN),
            )))
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_sqrt_ps(self.0)) }
    }
    #[inline(always)]
    fn recip(self) -> Self {
        // SAFETY: AVX-512F present (module docs). The 14-bit estimate and one Newton step
        // `x + x (1 - a x)`: full precision within an ulp or two.
        unsafe {
            let x = _mm512_rcp14_ps(self.0);
            let e = _mm512_fnmadd_ps(self.0, x, _mm512_set1_ps(1.0));
            Self(_mm512_fmadd_ps(x, e, x))
        }
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: AVX-512F present (module docs). Imm 0x09: round toward -inf, no exceptions.
        unsafe { Self(_mm512_roundscale_ps::<0x09>(self.0)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __mmask16 {
        // SAFETY: AVX-512F present (module docs).
        unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn select(m: __mmask16, t: Self, f: Self) -> Self {
        // SAFETY: AVX-512F present (module docs).
        unsafe { Self(_mm512_mask_blend_ps(m, f.0, t.0)) }
    }
}
