//! [`SkinLanes`] for [`F32x8`] and [`F32x16`]: the skinning kernels' lane operations (row
//! blends with clamped offsets, hardware gathers of the real parts, in-register transposes of
//! rows, and register lookups of palettes by field). They run only inside a token's
//! `#[target_feature]` entry (the parent module's soundness argument).

#[cfg(target_arch = "x86")]
use core::arch::x86::*;
#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::*;

use super::{F32x16, F32x8};
use crate::kernel::lanes::{
    self, Lanes, SignTable, SkinKernel, SkinLanes, Staged, WindowMode, WindowPlan, ROW, SLOTS,
};

/// Joints up to which the AVX2 skinning kernels read the palette by field from registers
/// ([`SkinLanes::lookup`]) rather than blending rows: 0, rows always. The lookup costs `2 T`
/// permutes and `2 T - 1` blends a slot and field (all on the shuffle ports), against a row
/// load and FMA per lane and slot plus the transposes; measured on a 2-core AMD EPYC (AVX2),
/// 64 joints, 4 influences, N = 1e4, default profile, same run: LBS 9.8-10.0 M vertices/s
/// by lookup against 39-41 by rows, DQS on a spread palette 12.6-13.0 against 32. The
/// lookup is kept (and tested against the palette's floats) for a threshold measured on
/// smaller palettes.
const AVX2_LOOKUP_JOINTS: usize = 0;

impl SkinLanes for F32x8 {
    /// A function of its own compiled for AVX2 + FMA (the features of the `Avx2` token's
    /// entry, the only place an `F32x8` kernel runs).
    #[inline(always)]
    fn enter<K: SkinKernel>(k: K) {
        #[inline(never)]
        #[target_feature(enable = "avx2,fma")]
        fn inner<K: SkinKernel>(k: K) {
            k.run::<F32x8>();
        }
        // SAFETY: `F32x8` kernels run only inside the `Avx2` token's entry (module docs),
        // made only where the CPU has AVX2 and FMA, the features `inner` is compiled for.
        unsafe { inner(k) }
    }
    /// One 32-byte read-modify-write a record (floats 3 and 7 loaded and stored back
    /// unchanged by a blend), for whole vectors whose last window ends inside `s`; else the
    /// two 3-float stores. Stride 8 (records back to back) has its own code: the stride a
    /// constant, and, when the windows start 16 bytes past a 32-byte boundary (a `Vec<f32>`
    /// from the system allocator often does), stores of 32-byte aligned halves of two
    /// records, so no access crosses a cache line ([`store_pos_nrm8_shifted`]).
    #[inline(always)]
    fn store_floats3x2(p: [Self; 3], n: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        match WindowPlan::new(stride, s.as_ptr() as usize) {
            Some(plan) => Self::store_window8(p, n, s, m, &plan),
            None if m > 0 => {
                Self::store_floats3(p, s, stride, m);
                Self::store_floats3(n, &mut s[4..], stride, m);
            }
            None => {}
        }
    }
    /// One comparison of `m` and one of the plan's span with `s` for a whole vector, then the
    /// store the plan chose ([`store_pos_nrm8`] or [`store_pos_nrm8_shifted`]); else the two
    /// 3-float stores.
    #[inline(always)]
    fn store_window8(p: [Self; 3], n: [Self; 3], s: &mut [f32], m: usize, plan: &WindowPlan) {
        if m < 8 || plan.span() > s.len() {
            if m > 0 {
                Self::store_floats3(p, s, plan.stride(), m);
                Self::store_floats3(n, &mut s[4..], plan.stride(), m);
            }
            return;
        }
        let a = s.as_mut_ptr();
        // SAFETY: AVX present (module docs); record `l < 8` reads and writes floats
        // `l * stride..l * stride + 8`, inside `s`: the plan's span `7 * stride + 8` is at
        // most `s.len()` (checked above; `WindowPlan::new` sets it so), and its stride-8
        // modes have stride 8 (the same 64 floats from `a`).
        unsafe {
            match plan.mode() {
                WindowMode::Stride8Shifted => store_pos_nrm8_shifted(p, n, a),
                WindowMode::Stride8 => store_pos_nrm8(p, n, a, 8),
                WindowMode::Any => store_pos_nrm8(p, n, a, plan.stride()),
            }
        }
    }
    #[inline(always)]
    fn transpose_rows(rows: &[lanes::Row; lanes::MAX_LANES], hi: bool) -> [Self; 16] {
        Self::transpose16(rows, hi)
    }
    /// Eight 128-bit row loads and a 4x4 transpose in each half, not hardware gathers: on
    /// the AMD EPYC (Zen 3) the 16 `vgatherdps` a vector of 4 slots needs cost about as
    /// much as the whole rest of the DQS kernel (measured: the spread palette ran at 0.43x
    /// the coherent one with gathers).
    #[inline(always)]
    fn gather_real(table: &[lanes::Row], st: &Staged, s: usize) -> [Self; 4] {
        Self::gather_real_rows(table, st, s)
    }
    /// The pivot's row of the bit table fetched once a vector (two `vpgatherdq`), then per
    /// slot two variable shifts of its halves by the slot's joint: no real parts, no dots,
    /// one gather of 4 qwords a lane quad instead of one of 8 dwords a slot.
    #[inline(always)]
    fn align_signs_table<const K: usize>(t: &SignTable, st: &mut Staged) {
        Self::align_signs_bits::<K>(t, st);
    }
    #[inline(always)]
    fn neg_bits(self) -> u64 {
        // SAFETY: AVX present (module docs).
        u64::from(unsafe { _mm256_movemask_ps(self.0) } as u32)
    }
    #[inline(always)]
    fn load_words4(bytes: &[u8], stride: usize) -> [Self; 4] {
        assert!(lanes::strided_span(8, stride, 16) <= bytes.len());
        // SAFETY: AVX2 present (module docs); record `l` reads bytes
        // `l * stride..l * stride + 16`, inside `bytes` (checked above).
        unsafe { Self::load_words4_raw(bytes.as_ptr(), stride) }
    }
    #[inline(always)]
    fn store_words3(v: [Self; 3], bytes: &mut [u8], stride: usize, m: usize) {
        if m < 8 || lanes::strided_span(8, stride, 12) > bytes.len() {
            return lanes::store_words3_scalar(v, bytes, stride, m);
        }
        // SAFETY: AVX2 present (module docs); record `l < 8` writes bytes
        // `l * stride..l * stride + 12`, inside `bytes` (checked above).
        unsafe { Self::store_words3_raw(v, bytes.as_mut_ptr(), stride) }
    }
    #[inline(always)]
    fn store_floats3(v: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        if m < 8 || lanes::strided_span(8, stride, 3) > s.len() {
            return lanes::scatter_strided(v, s, stride, m);
        }
        // SAFETY: AVX2 present (module docs); record `l < 8` writes floats
        // `l * stride..l * stride + 3`, inside `s` (checked above); `4 * stride` cannot
        // overflow since `7 * stride` fits a slice length of floats.
        unsafe { Self::store_words3_raw(v, s.as_mut_ptr().cast(), 4 * stride) }
    }
    #[inline(always)]
    fn blend_fields<const K: usize, const HI: bool, const SIGNED: bool>(
        table: &[lanes::Row],
        st: &Staged,
        rows: &mut [lanes::Row; 16],
    ) -> [Self; 16] {
        let _ = rows;
        blend_fields8::<K, HI, SIGNED>(table, st)
    }
    const LOOKUP_JOINTS: usize = AVX2_LOOKUP_JOINTS;
    /// A field's `16 T` joints are `2 T` vectors of 8; each slot's value is `vpermps` of each
    /// vector by the index lanes (bits 0-2), then a tree of `vblendvps` on index bits 3, 4
    /// and 5 (each moved to the sign bit by a shift): `2 T` permutes and `2 T - 1` blends a
    /// slot, registers only.
    #[inline(always)]
    fn lookup<const K: usize, const T: usize>(
        cols: &lanes::Columns,
        joints: usize,
        f: usize,
        st: &Staged,
    ) -> [Self; SLOTS] {
        // The kernels stage indices clamped to the last joint; a permute reads registers
        // only and uses the low bits, so even an index past the palette reads nothing outside
        // it (bits above 5 are ignored).
        let _ = joints;
        let idx = st.offs();
        let c = &cols.0[f];
        let mut out = [Self::splat(0.0); SLOTS];
        // SAFETY: AVX2 present (module docs); `c` is 64 floats, 64-byte aligned (`Columns`),
        // of which the first `16 T <= 64` are read as aligned vectors; `idx[s]` has 16
        // readable `u32`s (8 are read); the permutes and blends read registers only.
        unsafe {
            let p = c.as_ptr();
            let mut t = [_mm256_setzero_ps(); 8];
            for (v, tv) in t.iter_mut().enumerate().take(2 * T) {
                *tv = _mm256_load_ps(p.add(8 * v));
            }
            for s in 0..K {
                let i = _mm256_srli_epi32::<4>(_mm256_loadu_si256(idx[s].as_ptr().cast()));
                let b3 = _mm256_castsi256_ps(_mm256_slli_epi32::<28>(i));
                let q0 = _mm256_blendv_ps(
                    _mm256_permutevar8x32_ps(t[0], i),
                    _mm256_permutevar8x32_ps(t[1], i),
                    b3,
                );
                out[s] = Self(if T == 1 {
                    q0
                } else {
                    let b4 = _mm256_castsi256_ps(_mm256_slli_epi32::<27>(i));
                    let q1 = _mm256_blendv_ps(
                        _mm256_permutevar8x32_ps(t[2], i),
                        _mm256_permutevar8x32_ps(t[3], i),
                        b3,
                    );
                    let lo = _mm256_blendv_ps(q0, q1, b4);
                    if T == 2 {
                        lo
                    } else {
                        let q2 = _mm256_blendv_ps(
                            _mm256_permutevar8x32_ps(t[4], i),
                            _mm256_permutevar8x32_ps(t[5], i),
                            b3,
                        );
                        let q3 = _mm256_blendv_ps(
                            _mm256_permutevar8x32_ps(t[6], i),
                            _mm256_permutevar8x32_ps(t[7], i),
                            b3,
                        );
                        let hi = _mm256_blendv_ps(q2, q3, b4);
                        let b5 = _mm256_castsi256_ps(_mm256_slli_epi32::<26>(i));
                        _mm256_blendv_ps(lo, hi, b5)
                    }
                });
            }
        }
        out
    }
    #[inline(always)]
    fn blend_rows<const K: usize, const HI: bool, const SIGNED: bool>(
        table: &[lanes::Row],
        st: &Staged,
        rows: &mut [lanes::Row; 16],
    ) {
        let base = checked_base(table, st);
        let (o, ws) = (st.offs(), &st.ws);
        let sws = if SIGNED { &st.sws } else { &st.ws };
        for (l, out) in rows.iter_mut().enumerate().take(8) {
            // SAFETY: AVX + FMA present (module docs); every offset is at most `st.max()`,
            // whose row is in the table (`checked_base`), so the 16 floats from it are in the
            // table (unaligned loads); `out` is a 64-byte aligned row.
            unsafe {
                let (mut a, mut b) = (_mm256_setzero_ps(), _mm256_setzero_ps());
                for s in 0..K {
                    let r = base.add(o[s][l] as usize);
                    let sw = _mm256_set1_ps(sws[s][l]);
                    a = _mm256_fmadd_ps(_mm256_loadu_ps(r), sw, a);
                    if HI {
                        let w = if SIGNED { _mm256_set1_ps(ws[s][l]) } else { sw };
                        b = _mm256_fmadd_ps(_mm256_loadu_ps(r.add(8)), w, b);
                    }
                }
                _mm256_store_ps(out.0.as_mut_ptr(), a);
                if HI {
                    _mm256_store_ps(out.0.as_mut_ptr().add(8), b);
                }
            }
        }
    }
    // ---- Record stores of the interleaved path ----------------------------------------------
    /// A 16-byte and an 8-byte store a record, for whole vectors whose last record ends
    /// inside `bytes`; else the two 3-float stores.
    #[inline(always)]
    fn store_words6(p: [Self; 3], n: [Self; 3], bytes: &mut [u8], stride: usize, m: usize) {
        let fits = stride
            .checked_mul(7)
            .and_then(|x| x.checked_add(24))
            .is_some_and(|e| e <= bytes.len());
        if m < 8 || !fits {
            if m > 0 {
                Self::store_words3(p, bytes, stride, m);
                Self::store_words3(n, &mut bytes[12..], stride, m);
            }
            return;
        }
        // SAFETY: AVX present (module docs); record `l < 8` writes bytes
        // `l * stride..l * stride + 24`, inside `bytes` (checked above).
        unsafe { store_words6_raw(p, n, bytes.as_mut_ptr(), stride) }
    }
    // ---- (end of the record stores of the interleaved path) -------------------------------
    // ---- Record checks of the interleaved path ----------------------------------------------
    /// Eight records at a time, runs of eight vectors: the weights' and the joints' words by
    /// the record loads (`load_words4_raw`), the weights plus 0 (so -0 is +0) compared as
    /// signed integers (all of a vector's in `0..=f32::MAX`'s bits, the largest of each lane
    /// at least `f32::MIN_POSITIVE`'s), the joint bytes by an unsigned byte maximum against
    /// `palette_len - 1`; one test a run. Stops before the first run with a failing record,
    /// and before the first vector whose 16-byte reads would pass the end of `bytes`.
    #[inline(always)]
    fn check_u8_f32(
        bytes: &[u8],
        stride: usize,
        n: usize,
        joints: usize,
        weights: usize,
        k: usize,
        palette_len: usize,
    ) -> usize {
        if palette_len == 0 {
            return 0;
        }
        // Whole vectors whose reads stay inside `bytes`: the vector from record `r` reads up
        // to byte `(r + 7) * stride + reach`.
        let Some(reach) = joints.max(weights).checked_add(16) else {
            return 0;
        };
        let fit = match bytes.len().checked_sub(reach) {
            Some(room) if stride > 0 => room / stride + 1,
            Some(_) => n,
            None => 0,
        };
        let vectors = n.min(fit) / 8;
        let lim = (palette_len.min(256) - 1) as u8;
        let a = (bytes, stride, vectors, joints, weights, lim);
        match k {
            1 => check8::<1>(a),
            2 => check8::<2>(a),
            3 => check8::<3>(a),
            4 => check8::<4>(a),
            _ => 0,
        }
    }
    // ---- (end of the record checks of the interleaved path) -------------------------------
    // ---- Record staging of the interleaved path ---------------------------------------------
    #[inline(always)]
    fn stage_offsets_word(st: &mut Staged, s: usize, words: Self, shift: u32, mask: u32) {
        let (o, last) = st.offsets_slot_mut(s);
        // SAFETY: AVX2 present (module docs); the store writes lanes 0..8 of the slot's
        // 16-lane row. Each lane is `min(j, last) * ROW`, at most `last * ROW` (`Staged::new`
        // keeps that in an `i32`, so neither the product nor the unsigned minimum wraps).
        unsafe {
            let v = _mm256_castps_si256(words.0);
            let j = _mm256_and_si256(
                _mm256_srl_epi32(v, _mm_cvtsi32_si128(shift as i32)),
                _mm256_set1_epi32(mask as i32),
            );
            let j = _mm256_min_epu32(j, _mm256_set1_epi32(last as i32));
            let off = _mm256_mullo_epi32(j, _mm256_set1_epi32(ROW as i32));
            _mm256_storeu_si256(o.as_mut_ptr().cast(), off);
        }
    }
    #[inline(always)]
    fn flush_tiny(self) -> Self {
        // SAFETY: AVX present (module docs).
        unsafe {
            let tiny = _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, _mm256_set1_ps(f32::MIN_POSITIVE));
            Self(_mm256_andnot_ps(tiny, self.0))
        }
    }
    // ---- (end of the record staging of the interleaved path) --------------------------------
}

/// The table's first float once `st`'s largest offset is checked to be a row of it (every
/// offset in `st` then reads 16 floats inside the table). Panics otherwise, or on an empty
/// table.
#[inline(always)]
fn checked_base(table: &[lanes::Row], st: &Staged) -> *const f32 {
    assert!(!table.is_empty() && st.max() as usize <= (table.len() - 1) * ROW);
    table.as_ptr().cast::<f32>()
}

/// [`SkinLanes::blend_fields`] for AVX2, 8 lanes: per lane, fields 0..8 blended in one
/// 256-bit accumulator and (with `HI`) fields 8..16 in another (the FMAs of the row path, in
/// its order); lanes `q` and `q + 4` then share a register per group of four fields (one
/// 128-bit half each) and a 4x4 transpose within halves gives four fields of all eight
/// lanes. No row goes through memory; 3 (LBS) or 2 (DQS, unit scales) transposes of four.
/// The four lane pairs are written out (not a loop), so every accumulator stays a register.
#[inline(always)]
fn blend_fields8<const K: usize, const HI: bool, const SIGNED: bool>(
    table: &[lanes::Row],
    st: &Staged,
) -> [F32x8; 16] {
    let base = checked_base(table, st);
    // SAFETY: AVX + FMA present (module docs); every offset in `st` reads 16 floats inside
    // the table (`checked_base`); the rest are register operations.
    unsafe {
        let p0 = pair8::<K, HI, SIGNED>(base, st, 0);
        let p1 = pair8::<K, HI, SIGNED>(base, st, 1);
        let p2 = pair8::<K, HI, SIGNED>(base, st, 2);
        let p3 = pair8::<K, HI, SIGNED>(base, st, 3);
        let [f0, f1, f2, f3] = transpose4_in_halves([p0.0, p1.0, p2.0, p3.0]);
        let [f4, f5, f6, f7] = transpose4_in_halves([p0.1, p1.1, p2.1, p3.1]);
        let z = F32x8(_mm256_setzero_ps());
        if HI {
            let [f8, f9, f10, f11] = transpose4_in_halves([p0.2, p1.2, p2.2, p3.2]);
            [f0, f1, f2, f3, f4, f5, f6, f7, f8, f9, f10, f11, z, z, z, z]
        } else {
            [f0, f1, f2, f3, f4, f5, f6, f7, z, z, z, z, z, z, z, z]
        }
    }
}

/// Lanes `q` and `q + 4` of [`blend_fields8`]: fields 0..4 of both (one 128-bit half each),
/// fields 4..8, and (with `HI`) fields 8..12.
///
/// # Safety
/// AVX + FMA present; every offset of `st` reads 16 floats from `base`.
#[inline(always)]
unsafe fn pair8<const K: usize, const HI: bool, const SIGNED: bool>(
    base: *const f32,
    st: &Staged,
    q: usize,
) -> (__m256, __m256, __m256) {
    let (o, ws) = (st.offs(), &st.ws);
    let sws = if SIGNED { &st.sws } else { &st.ws };
    // SAFETY: the caller's contract.
    unsafe {
        let (mut a0, mut a1) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        let (mut b0, mut b1) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        for s in 0..K {
            let (r0, r1) = (base.add(o[s][q] as usize), base.add(o[s][q + 4] as usize));
            let (w0, w1) = (_mm256_set1_ps(sws[s][q]), _mm256_set1_ps(sws[s][q + 4]));
            a0 = _mm256_fmadd_ps(_mm256_loadu_ps(r0), w0, a0);
            a1 = _mm256_fmadd_ps(_mm256_loadu_ps(r1), w1, a1);
            if HI {
                let (u0, u1) = if SIGNED {
                    (_mm256_set1_ps(ws[s][q]), _mm256_set1_ps(ws[s][q + 4]))
                } else {
                    (w0, w1)
                };
                b0 = _mm256_fmadd_ps(_mm256_loadu_ps(r0.add(8)), u0, b0);
                b1 = _mm256_fmadd_ps(_mm256_loadu_ps(r1.add(8)), u1, b1);
            }
        }
        (
            _mm256_permute2f128_ps::<0x20>(a0, a1),
            _mm256_permute2f128_ps::<0x31>(a0, a1),
            if HI {
                _mm256_permute2f128_ps::<0x20>(b0, b1)
            } else {
                _mm256_setzero_ps()
            },
        )
    }
}

impl SkinLanes for F32x16 {
    /// A function of its own compiled for the `Avx512` token's features (the only place an
    /// `F32x16` kernel runs).
    #[inline(always)]
    fn enter<K: SkinKernel>(k: K) {
        #[inline(never)]
        #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
        fn inner<K: SkinKernel>(k: K) {
            k.run::<F32x16>();
        }
        // SAFETY: `F32x16` kernels run only inside the `Avx512` token's entry (module docs),
        // made only where the CPU has these features, the ones `inner` is compiled for.
        unsafe { inner(k) }
    }
    /// All 16 fields whatever `hi` (one 16x16 transpose; the unused fields are not read).
    #[inline(always)]
    fn transpose_rows(rows: &[lanes::Row; lanes::MAX_LANES], hi: bool) -> [Self; 16] {
        let _ = hi;
        Self::transpose16(rows)
    }
    #[inline(always)]
    fn load_words4(bytes: &[u8], stride: usize) -> [Self; 4] {
        assert!(lanes::strided_span(16, stride, 16) <= bytes.len());
        // SAFETY: AVX-512F present (module docs); record `l` reads bytes
        // `l * stride..l * stride + 16`, inside `bytes` (checked above).
        unsafe { Self::load_words4_raw(bytes.as_ptr(), stride) }
    }
    #[inline(always)]
    fn store_words3(v: [Self; 3], bytes: &mut [u8], stride: usize, m: usize) {
        if m < 16 || lanes::strided_span(16, stride, 12) > bytes.len() {
            return lanes::store_words3_scalar(v, bytes, stride, m);
        }
        // SAFETY: AVX-512F present (module docs); record `l < 16` writes bytes
        // `l * stride..l * stride + 12`, inside `bytes` (checked above).
        unsafe { Self::store_words3_raw(v, bytes.as_mut_ptr(), stride) }
    }
    /// The engine's AVX-512 strided store (masked 3-float stores, fast on Intel's cores).
    #[inline(always)]
    fn store_floats3(v: [Self; 3], s: &mut [f32], stride: usize, m: usize) {
        Self::store_strided(v, s, stride, m);
    }
    #[inline(always)]
    fn gather_real(table: &[lanes::Row], st: &Staged, s: usize) -> [Self; 4] {
        Self::gather_real_hw(table, st, s)
    }
    /// AVX-512 keeps its hardware gathers of the real parts: the table version
    /// (`SkinLanes::align_signs_table`) has not been measured on an AVX-512 machine.
    const SIGN_TABLE: bool = false;
    const LOOKUP_JOINTS: usize = lanes::COLUMN_JOINTS;
    #[inline(always)]
    fn lookup<const K: usize, const T: usize>(
        cols: &lanes::Columns,
        joints: usize,
        f: usize,
        st: &Staged,
    ) -> [Self; SLOTS] {
        let idx = st.offs();
        let c = &cols.0[f];
        let mut out = [Self::splat(0.0); SLOTS];
        // SAFETY: AVX-512F present (module docs); `c` is 64 floats, 64-byte aligned
        // (`Columns`), read as four aligned vectors; the permutes read registers only.
        unsafe {
            // The kernels stage indices clamped to the last joint; a permute reads registers
            // only, so even an index past the palette could not read outside it.
            let _ = joints;
            let t0 = _mm512_load_ps(c.as_ptr());
            let t1 = _mm512_load_ps(c.as_ptr().add(16));
            let t2 = _mm512_load_ps(c.as_ptr().add(32));
            let t3 = _mm512_load_ps(c.as_ptr().add(48));
            for s in 0..K {
                let i = _mm512_srli_epi32::<4>(_mm512_loadu_si512(idx[s].as_ptr().cast()));
                out[s] = Self(if T == 1 {
                    _mm512_permutexvar_ps(i, t0)
                } else if T == 2 {
                    _mm512_permutex2var_ps(t0, i, t1)
                } else {
                    let lo = _mm512_permutex2var_ps(t0, i, t1);
                    let hi = _mm512_permutex2var_ps(t2, i, t3);
                    let k = _mm512_test_epi32_mask(i, _mm512_set1_epi32(32));
                    _mm512_mask_blend_ps(k, lo, hi)
                });
            }
        }
        out
    }
    #[allow(
        clippy::needless_range_loop,
        reason = "slot- and lane-indexed parallel arrays"
    )]
    #[inline(always)]
    fn blend_rows<const K: usize, const HI: bool, const SIGNED: bool>(
        table: &[lanes::Row],
        st: &Staged,
        rows: &mut [lanes::Row; 16],
    ) {
        // One vector a row: blending fields 8.. too costs nothing more.
        let base = checked_base(table, st);
        let (o, ws, sws) = (st.offs(), &st.ws, &st.sws);
        for (l, out) in rows.iter_mut().enumerate() {
            // SAFETY: AVX-512F present (module docs); every offset is at most `st.max()`,
            // whose row is in the table (`checked_base`), so the 16 floats from it are in the
            // table; `out` is a 64-byte aligned row.
            unsafe {
                let mut a = _mm512_setzero_ps();
                for s in 0..K {
                    let r = _mm512_loadu_ps(base.add(o[s][l] as usize));
                    // Fields 0..8 (the dual quaternion) by the signed weight, 8.. as stored
                    // (one broadcast when both are the same weights).
                    let w = if SIGNED {
                        _mm512_mask_blend_ps(
                            0xFF00,
                            _mm512_set1_ps(sws[s][l]),
                            _mm512_set1_ps(ws[s][l]),
                        )
                    } else {
                        _mm512_set1_ps(ws[s][l])
                    };
                    a = _mm512_fmadd_ps(r, w, a);
                }
                _mm512_store_ps(out.0.as_mut_ptr(), a);
            }
        }
    }
}

impl F32x16 {
    /// Fields 0..4 of 16 rows: four hardware gathers.
    #[inline(always)]
    fn gather_real_hw(table: &[lanes::Row], st: &Staged, s: usize) -> [Self; 4] {
        let base = checked_base(table, st);
        // SAFETY: AVX-512F present (module docs); every offset is at most `st.max()`, a row
        // of the table (`checked_base`), and the field below 4, so every lane reads inside
        // `table` (offsets are below 2^31: `Staged::new` keeps `last * 16` in an `i32` and
        // the table is a slice of 64-byte rows).
        unsafe {
            let v = _mm512_load_si512(st.offs()[s].as_ptr().cast());
            [
                Self(_mm512_i32gather_ps::<4>(v, base)),
                Self(_mm512_i32gather_ps::<4>(v, base.add(1))),
                Self(_mm512_i32gather_ps::<4>(v, base.add(2))),
                Self(_mm512_i32gather_ps::<4>(v, base.add(3))),
            ]
        }
    }
}

impl F32x8 {
    /// Fields 0..4 of 8 rows: a 128-bit load a row, then a 4x4 transpose in each half.
    #[inline(always)]
    fn gather_real_rows(table: &[lanes::Row], st: &Staged, s: usize) -> [Self; 4] {
        let base = checked_base(table, st);
        let o = &st.offs()[s];
        // SAFETY: AVX present (module docs); every offset is at most `st.max()`, a row of the
        // table (`checked_base`), so each 4-float load is inside `table` (unaligned loads: an
        // offset need not be a multiple of the row).
        unsafe {
            transpose4_in_halves([
                halves(base, o[0], o[4]),
                halves(base, o[1], o[5]),
                halves(base, o[2], o[6]),
                halves(base, o[3], o[7]),
            ])
        }
    }

    /// [`SkinLanes::align_signs_table`] for 8 lanes by the bit table. Per lane the pivot is
    /// the first slot with `0 < w` (`pos`); a slot `s` is aligned only where a slot before it
    /// had `0 < w` ("found"), and then against that same first one, so one pivot vector (a
    /// blend of the slots' joints, last to first) serves every slot. Its rows: two
    /// `vpgatherdq` (lanes 0, 1, 4, 5 and 2, 3, 6, 7, so that a `vshufps` of the two gives
    /// the rows' low and high dwords in lane order). Per slot `s >= 1`, with `j` its joint:
    /// the half holding bit `j` (a blend on bit 5 of `j`), shifted right by `j & 31`, has the
    /// flip in bit 0; moved to the sign bit, cleared where not found, and XORed into the
    /// weight: `select(flip, -w, w)` bit for bit.
    #[allow(
        clippy::needless_range_loop,
        reason = "slot-indexed parallel arrays (the masks, the staged slots)"
    )]
    #[inline(always)]
    fn align_signs_bits<const K: usize>(t: &SignTable, st: &mut Staged) {
        // Every staged joint is at most `st.max() / ROW`, below `t.joints() <= 64` (checked):
        // a row of the table.
        assert!(st.max() / (ROW as u32) < t.joints());
        let bits = t.bits();
        assert!(t.joints() as usize <= bits.len());
        let base = bits.as_ptr().cast::<i64>();
        // SAFETY: AVX2 present (module docs); every gather index is a staged joint (an
        // offset / ROW, below `t.joints() <= bits.len()`, checked above), so each lane reads
        // a row of `bits` (8-byte scale). The loads and stores are of `st`'s own arrays of
        // at least 8 lanes; the offset loads read slot `s < K <= SLOTS` of `st.offs` (the
        // `asm!` returns its pointer unchanged: it emits nothing), a `[u32; 16]` at a
        // multiple of 64 bytes into the 64-byte aligned `Staged` (aligned for `__m256i`).
        unsafe {
            let zero = _mm256_setzero_ps();
            let w0 = _mm256_loadu_ps(st.ws[0].as_ptr());
            _mm256_storeu_ps(st.sws[0].as_mut_ptr(), w0);
            if K == 1 {
                return;
            }
            // Joints: offsets / ROW (a shift by 4). The offsets are read through a pointer
            // LLVM cannot see is `st.offs` (an empty `asm!` passes it through): with plain
            // (or volatile) loads of `st.offs` it took the blend's per-lane offsets
            // (`blend_fields8`'s scalar loads) out of these registers instead, by 16
            // `vpextrd`, spills and reloads a vector (~4.5 instructions a vertex).
            const { assert!(ROW == 16 && K <= SLOTS) };
            // (An address as `usize` through the `asm!`, which reads no memory; back to a
            // pointer by `as`, which takes the exposed provenance of `st.offs`.)
            let mut a = st.offs().as_ptr() as usize;
            core::arch::asm!("/* {0} */", inout(reg) a, options(pure, nomem, nostack, preserves_flags));
            let offs = a as *const [u32; lanes::MAX_LANES];
            // (A macro, not a closure: everything inlines into the `#[target_feature]` entry.)
            macro_rules! joint {
                ($s:expr) => {
                    _mm256_srli_epi32::<4>(_mm256_load_si256(offs.add($s).cast::<__m256i>()))
                };
            }
            // `!(0 < w)` of slots 0..K-1 (NaN included), as integer masks.
            let mut npos = [_mm256_setzero_si256(); SLOTS];
            npos[0] = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_NLT_UQ>(zero, w0));
            for s in 1..K - 1 {
                let w = _mm256_loadu_ps(st.ws[s].as_ptr());
                npos[s] = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_NLT_UQ>(zero, w));
            }
            // The pivot: the first of slots 0..K-1 with `0 < w` (lanes with none are never
            // found, their pivot unread).
            let mut pj = joint!(K - 2);
            for s in (0..K - 2).rev() {
                pj = _mm256_castps_si256(_mm256_blendv_ps(
                    _mm256_castsi256_ps(joint!(s)),
                    _mm256_castsi256_ps(pj),
                    _mm256_castsi256_ps(npos[s]),
                ));
            }
            // Lanes 0, 1, 4, 5 | 2, 3, 6, 7.
            let pq = _mm256_permute4x64_epi64::<0b11_01_10_00>(pj);
            let ga = _mm256_castsi256_ps(_mm256_i32gather_epi64::<8>(
                base,
                _mm256_castsi256_si128(pq),
            ));
            let gb = _mm256_castsi256_ps(_mm256_i32gather_epi64::<8>(
                base,
                _mm256_extracti128_si256::<1>(pq),
            ));
            let lo = _mm256_castps_si256(_mm256_shuffle_ps::<0b10_00_10_00>(ga, gb));
            let hi = _mm256_castps_si256(_mm256_shuffle_ps::<0b11_01_11_01>(ga, gb));
            let c31 = _mm256_set1_epi32(31);
            // Not found before slot `s`: `npos` of every slot before it.
            let mut nf = npos[0];
            for s in 1..K {
                let w = _mm256_loadu_ps(st.ws[s].as_ptr());
                let j = joint!(s);
                // The row's half of joint `j` (by its bit 5, moved to the sign bit), shifted
                // by `j & 31`: counts below 32, so LLVM keeps the bare `vpsrlvd` (with
                // counts it cannot bound it wraps the shift in a compare and a blend that
                // give AVX2's 0 for counts of 32 and more, 4 instructions a shift).
                let half = _mm256_castps_si256(_mm256_blendv_ps(
                    _mm256_castsi256_ps(lo),
                    _mm256_castsi256_ps(hi),
                    _mm256_castsi256_ps(_mm256_slli_epi32::<26>(j)),
                ));
                let bit = _mm256_srlv_epi32(half, _mm256_and_si256(j, c31));
                let flip = _mm256_andnot_si256(nf, _mm256_slli_epi32::<31>(bit));
                _mm256_storeu_ps(
                    st.sws[s].as_mut_ptr(),
                    _mm256_xor_ps(w, _mm256_castsi256_ps(flip)),
                );
                if s + 1 < K {
                    nf = _mm256_and_si256(nf, npos[s]);
                }
            }
        }
    }

    /// [`SkinLanes::load_words4`] once checked.
    ///
    /// # Safety
    /// AVX present; bytes `p + l * stride .. + 16` readable for `l < 8`.
    #[inline(always)]
    unsafe fn load_words4_raw(p: *const u8, stride: usize) -> [Self; 4] {
        // SAFETY: the caller's contract.
        unsafe {
            let mut r = [_mm256_setzero_ps(); 4];
            for (q, rq) in r.iter_mut().enumerate() {
                let lo = _mm_loadu_ps(p.add(q * stride).cast());
                let hi = _mm_loadu_ps(p.add((4 + q) * stride).cast());
                *rq = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi);
            }
            transpose4_in_halves(r)
        }
    }

    /// Lanes `0..8` of `v` as the `f32`s at `p + l * stride + 0..12` (bytes), nothing else.
    ///
    /// # Safety
    /// AVX present; bytes `p + l * stride .. + 12` writable for `l < 8`.
    #[inline(always)]
    unsafe fn store_words3_raw(v: [Self; 3], p: *mut u8, stride: usize) {
        // SAFETY: the caller's contract; `put3` writes 12 bytes at its address.
        unsafe {
            let r = untranspose3_in_halves(v);
            for (q, rq) in r.iter().enumerate() {
                put3(p.add(q * stride), _mm256_castps256_ps128(*rq));
                put3(p.add((4 + q) * stride), _mm256_extractf128_ps::<1>(*rq));
            }
        }
    }
}

/// Floats `a..a + 4` of `base` in the low half, `b..b + 4` in the high half.
///
/// # Safety
/// AVX present; both ranges readable.
#[inline(always)]
unsafe fn halves(base: *const f32, a: u32, b: u32) -> __m256 {
    // SAFETY: the caller's contract.
    unsafe {
        let lo = _mm_loadu_ps(base.add(a as usize));
        let hi = _mm_loadu_ps(base.add(b as usize));
        _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
    }
}

/// Four registers whose half `j` holds record `4 j + q` (`q` the register) as 4 words, to
/// four registers of one word each (lane `4 j + q` = record `4 j + q`).
///
/// # Safety
/// AVX present.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn transpose4_in_halves(r: [__m256; 4]) -> [F32x8; 4] {
    // Register shuffles only (safe inside this AVX function).
    let t0 = _mm256_castps_pd(_mm256_unpacklo_ps(r[0], r[1]));
    let t1 = _mm256_castps_pd(_mm256_unpackhi_ps(r[0], r[1]));
    let t2 = _mm256_castps_pd(_mm256_unpacklo_ps(r[2], r[3]));
    let t3 = _mm256_castps_pd(_mm256_unpackhi_ps(r[2], r[3]));
    [
        F32x8(_mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2))),
        F32x8(_mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2))),
        F32x8(_mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3))),
        F32x8(_mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3))),
    ]
}

/// The inverse of [`transpose4_in_halves`] for three words: register `q`, half `j`, holds
/// `x, y, z, z` of record `4 j + q`.
///
/// # Safety
/// AVX present.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn untranspose3_in_halves(v: [F32x8; 3]) -> [__m256; 4] {
    // Register shuffles only (safe inside this AVX function).
    let [x, y, z] = [v[0].0, v[1].0, v[2].0];
    let s0 = _mm256_castps_pd(_mm256_unpacklo_ps(x, y));
    let s1 = _mm256_castps_pd(_mm256_unpackhi_ps(x, y));
    let s2 = _mm256_castps_pd(_mm256_unpacklo_ps(z, z));
    let s3 = _mm256_castps_pd(_mm256_unpackhi_ps(z, z));
    [
        _mm256_castpd_ps(_mm256_unpacklo_pd(s0, s2)),
        _mm256_castpd_ps(_mm256_unpackhi_pd(s0, s2)),
        _mm256_castpd_ps(_mm256_unpacklo_pd(s1, s3)),
        _mm256_castpd_ps(_mm256_unpackhi_pd(s1, s3)),
    ]
}

/// Floats 0..3 of `x` at `p` (any alignment): one 8-byte and one 4-byte store.
///
/// # Safety
/// SSE2 (every x86-64 CPU); 12 bytes at `p` writable.
#[inline]
#[target_feature(enable = "sse2")]
unsafe fn put3(p: *mut u8, x: __m128) {
    // SAFETY: the caller's contract; unaligned writes of 8 and 4 bytes inside those 12.
    unsafe {
        core::ptr::write_unaligned(p.cast::<f64>(), _mm_cvtsd_f64(_mm_castps_pd(x)));
        core::ptr::write_unaligned(p.add(8).cast::<f32>(), _mm_cvtss_f32(_mm_movehl_ps(x, x)));
    }
}

// ---- The position + normal window stores of `SkinLanes::store_floats3x2` (AVX2). ----

/// [`SkinLanes::store_floats3x2`] of whole vectors: record `l`'s window `s + l * stride
/// .. + 8` (floats) becomes `p` at 0..3 and `n` at 4..7, floats 3 and 7 as they were.
///
/// The 128-bit halves are paired first (`x` with `nx`: records 0..4 in one register,
/// positions in its low half and normals in its high half, records 4..8 in another; 6
/// lane-crossing shuffles), then a 3x4 transpose inside the halves gives each record's
/// window (2 unpacks and 4 shuffles a group of four records): 18 shuffles, then a blend
/// with the window's old floats 3 and 7 and one 32-byte store a record.
///
/// # Safety
/// AVX present; floats `s + l * stride .. + 8` readable and writable for `l < 8`.
#[inline(always)]
unsafe fn store_pos_nrm8(p: [F32x8; 3], n: [F32x8; 3], s: *mut f32, stride: usize) {
    // SAFETY: the caller's contract; each window is read and written as one unaligned
    // 32-byte vector.
    unsafe {
        let x0 = _mm256_permute2f128_ps::<0x20>(p[0].0, n[0].0);
        let x1 = _mm256_permute2f128_ps::<0x31>(p[0].0, n[0].0);
        let y0 = _mm256_permute2f128_ps::<0x20>(p[1].0, n[1].0);
        let y1 = _mm256_permute2f128_ps::<0x31>(p[1].0, n[1].0);
        let z0 = _mm256_permute2f128_ps::<0x20>(p[2].0, n[2].0);
        let z1 = _mm256_permute2f128_ps::<0x31>(p[2].0, n[2].0);
        let w0 = windows4(x0, y0, z0);
        let w1 = windows4(x1, y1, z1);
        for q in 0..4 {
            put_window(s.add(q * stride), w0[q]);
            put_window(s.add((4 + q) * stride), w1[q]);
        }
    }
}

/// Stride 8 with `s` 16 bytes past a 32-byte boundary: the 32-byte aligned blocks between
/// windows hold record `r`'s normal and record `r + 1`'s position, so the vector is written
/// as record 0's position (16 bytes), seven aligned 32-byte blocks and record 7's normal
/// (16 bytes), each a read-modify-write keeping floats 3 and 7 of every window: no access
/// crosses a cache line (a split one costs about two).
///
/// # Safety
/// AVX present; floats `s .. s + 64` readable and writable.
#[inline(always)]
unsafe fn store_pos_nrm8_shifted(p: [F32x8; 3], n: [F32x8; 3], s: *mut f32) {
    // SAFETY: the caller's contract: every access is inside `s .. s + 64`.
    unsafe {
        // Half j of rp[q] / rn[q]: record 4 j + q's position / normal (x, y, z, z).
        let (rp, rn) = (untranspose3_in_halves(p), untranspose3_in_halves(n));
        put_half(s, _mm256_castps256_ps128(rp[0]));
        for q in 0..3 {
            // Records q and 4 + q: the normal, then the next record's position.
            put_window(
                s.add(8 * q + 4),
                _mm256_permute2f128_ps::<0x20>(rn[q], rp[q + 1]),
            );
            put_window(
                s.add(8 * (4 + q) + 4),
                _mm256_permute2f128_ps::<0x31>(rn[q], rp[q + 1]),
            );
        }
        put_window(s.add(28), _mm256_permute2f128_ps::<0x30>(rn[3], rp[0]));
        put_half(s.add(60), _mm256_extractf128_ps::<1>(rn[3]));
    }
}

/// Three vectors whose halves hold fields `x, y, z` of four records (lanes 0..4 of a half)
/// to four registers of `x, y, z, z` a half (register `q`: record `q` of each half).
///
/// # Safety
/// AVX present.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn windows4(x: __m256, y: __m256, z: __m256) -> [__m256; 4] {
    // Register shuffles only (safe inside this AVX function).
    let lo = _mm256_unpacklo_ps(x, y); // x0 y0 x1 y1
    let hi = _mm256_unpackhi_ps(x, y); // x2 y2 x3 y3
    [
        _mm256_shuffle_ps::<0b00_00_01_00>(lo, z), // x0 y0 z0 z0
        _mm256_shuffle_ps::<0b01_01_11_10>(lo, z), // x1 y1 z1 z1
        _mm256_shuffle_ps::<0b10_10_01_00>(hi, z), // x2 y2 z2 z2
        _mm256_shuffle_ps::<0b11_11_11_10>(hi, z), // x3 y3 z3 z3
    ]
}

/// Floats 0..3 and 4..7 of `v` at `a`, floats 3 and 7 at `a` kept: one 32-byte load, blend
/// and store.
///
/// # Safety
/// AVX present; floats `a .. a + 8` readable and writable.
#[inline(always)]
unsafe fn put_window(a: *mut f32, v: __m256) {
    // SAFETY: the caller's contract.
    unsafe {
        let old = _mm256_loadu_ps(a);
        _mm256_storeu_ps(a, _mm256_blend_ps::<0b1000_1000>(v, old));
    }
}

/// Floats 0..3 of `v` at `a`, float 3 at `a` kept: one 16-byte load, blend and store.
///
/// # Safety
/// AVX present; floats `a .. a + 4` readable and writable.
#[inline(always)]
unsafe fn put_half(a: *mut f32, v: __m128) {
    // SAFETY: the caller's contract.
    unsafe {
        let old = _mm_loadu_ps(a);
        _mm_storeu_ps(a, _mm_blend_ps::<0b1000>(v, old));
    }
}

// ---- End of the window stores. ----

impl F32x16 {
    /// [`SkinLanes::load_words4`] once checked: a 128-bit load a record, four per register
    /// (register `q`, 128-bit lane `j` = record `4 j + q`), then the 4x4 transposes inside
    /// each 128-bit lane.
    ///
    /// # Safety
    /// AVX-512F present; bytes `p + l * stride .. + 16` readable for `l < 16`.
    #[inline(always)]
    unsafe fn load_words4_raw(p: *const u8, stride: usize) -> [Self; 4] {
        // SAFETY: the caller's contract.
        unsafe {
            let mut r = [_mm512_setzero_ps(); 4];
            for (q, rq) in r.iter_mut().enumerate() {
                let a = _mm_loadu_ps(p.add(q * stride).cast());
                let b = _mm_loadu_ps(p.add((4 + q) * stride).cast());
                let c = _mm_loadu_ps(p.add((8 + q) * stride).cast());
                let d = _mm_loadu_ps(p.add((12 + q) * stride).cast());
                let v = _mm512_castps128_ps512(a);
                let v = _mm512_insertf32x4::<1>(v, b);
                let v = _mm512_insertf32x4::<2>(v, c);
                *rq = _mm512_insertf32x4::<3>(v, d);
            }
            let t0 = _mm512_castps_pd(_mm512_unpacklo_ps(r[0], r[1]));
            let t1 = _mm512_castps_pd(_mm512_unpackhi_ps(r[0], r[1]));
            let t2 = _mm512_castps_pd(_mm512_unpacklo_ps(r[2], r[3]));
            let t3 = _mm512_castps_pd(_mm512_unpackhi_ps(r[2], r[3]));
            [
                Self(_mm512_castpd_ps(_mm512_unpacklo_pd(t0, t2))),
                Self(_mm512_castpd_ps(_mm512_unpackhi_pd(t0, t2))),
                Self(_mm512_castpd_ps(_mm512_unpacklo_pd(t1, t3))),
                Self(_mm512_castpd_ps(_mm512_unpackhi_pd(t1, t3))),
            ]
        }
    }

    /// Lanes `0..16` of `v` as the `f32`s at `p + l * stride + 0..12` (bytes), nothing else:
    /// the inverse in-lane transposes, then an 8-byte and a 4-byte store a record.
    ///
    /// # Safety
    /// AVX-512F present; bytes `p + l * stride .. + 12` writable for `l < 16`.
    #[inline(always)]
    unsafe fn store_words3_raw(v: [Self; 3], p: *mut u8, stride: usize) {
        // SAFETY: the caller's contract; `put3` writes 12 bytes at its address.
        unsafe {
            let [x, y, z] = [v[0].0, v[1].0, v[2].0];
            let s0 = _mm512_castps_pd(_mm512_unpacklo_ps(x, y));
            let s1 = _mm512_castps_pd(_mm512_unpackhi_ps(x, y));
            let s2 = _mm512_castps_pd(_mm512_unpacklo_ps(z, z));
            let s3 = _mm512_castps_pd(_mm512_unpackhi_ps(z, z));
            let r = [
                _mm512_castpd_ps(_mm512_unpacklo_pd(s0, s2)),
                _mm512_castpd_ps(_mm512_unpackhi_pd(s0, s2)),
                _mm512_castpd_ps(_mm512_unpacklo_pd(s1, s3)),
                _mm512_castpd_ps(_mm512_unpackhi_pd(s1, s3)),
            ];
            for (q, rq) in r.iter().enumerate() {
                put3(p.add(q * stride), _mm512_extractf32x4_ps::<0>(*rq));
                put3(p.add((4 + q) * stride), _mm512_extractf32x4_ps::<1>(*rq));
                put3(p.add((8 + q) * stride), _mm512_extractf32x4_ps::<2>(*rq));
                put3(p.add((12 + q) * stride), _mm512_extractf32x4_ps::<3>(*rq));
            }
        }
    }
}

impl F32x16 {
    /// 16 rows of 16 floats to 16 vectors of one field each: the classic 4-stage in-register
    /// transpose (unpack, shuffle within 128-bit lanes, then two 128-bit lane shuffles).
    #[inline(always)]
    fn transpose16(rows: &[lanes::Row; lanes::MAX_LANES]) -> [Self; 16] {
        let mut r = [Self::zero().0; 16];
        for (ri, row) in r.iter_mut().zip(rows) {
            *ri = Self::load(&row.0).0;
        }
        // SAFETY: AVX-512F present (module docs); pure register shuffles.
        unsafe {
            let mut t = [r[0]; 16];
            for i in 0..8 {
                t[2 * i] = _mm512_unpacklo_ps(r[2 * i], r[2 * i + 1]);
                t[2 * i + 1] = _mm512_unpackhi_ps(r[2 * i], r[2 * i + 1]);
            }
            let mut u = [r[0]; 16];
            for g in 0..4 {
                let b = 4 * g;
                u[b] = _mm512_shuffle_ps::<0x44>(t[b], t[b + 2]);
                u[b + 1] = _mm512_shuffle_ps::<0xEE>(t[b], t[b + 2]);
                u[b + 2] = _mm512_shuffle_ps::<0x44>(t[b + 1], t[b + 3]);
                u[b + 3] = _mm512_shuffle_ps::<0xEE>(t[b + 1], t[b + 3]);
            }
            let mut v = [r[0]; 16];
            for c in 0..4 {
                v[c] = _mm512_shuffle_f32x4::<0x88>(u[c], u[c + 4]);
                v[c + 4] = _mm512_shuffle_f32x4::<0xDD>(u[c], u[c + 4]);
                v[c + 8] = _mm512_shuffle_f32x4::<0x88>(u[c + 8], u[c + 12]);
                v[c + 12] = _mm512_shuffle_f32x4::<0xDD>(u[c + 8], u[c + 12]);
            }
            let mut out = [Self::zero(); 16];
            for f in 0..8 {
                out[f] = Self(_mm512_shuffle_f32x4::<0x88>(v[f], v[f + 8]));
                out[f + 8] = Self(_mm512_shuffle_f32x4::<0xDD>(v[f], v[f + 8]));
            }
            out
        }
    }
}

impl F32x8 {
    /// 8 rows of 16 floats to 16 vectors of 8 lanes: two 8x8 in-register transposes (one,
    /// fields 0..8, without `hi`; the others are then zero).
    #[inline(always)]
    fn transpose16(rows: &[lanes::Row; lanes::MAX_LANES], hi: bool) -> [Self; 16] {
        let mut out = [Self::splat(0.0); 16];
        for h in 0..if hi { 2 } else { 1 } {
            let mut r = [Self::zero().0; 8];
            for (ri, row) in r.iter_mut().zip(rows) {
                *ri = Self::load(&row.0[8 * h..]).0;
            }
            // SAFETY: AVX present (module docs); pure register shuffles.
            unsafe {
                let mut t = [r[0]; 8];
                for i in 0..4 {
                    t[2 * i] = _mm256_unpacklo_ps(r[2 * i], r[2 * i + 1]);
                    t[2 * i + 1] = _mm256_unpackhi_ps(r[2 * i], r[2 * i + 1]);
                }
                let mut u = [r[0]; 8];
                for g in 0..2 {
                    let b = 4 * g;
                    u[b] = _mm256_shuffle_ps::<0x44>(t[b], t[b + 2]);
                    u[b + 1] = _mm256_shuffle_ps::<0xEE>(t[b], t[b + 2]);
                    u[b + 2] = _mm256_shuffle_ps::<0x44>(t[b + 1], t[b + 3]);
                    u[b + 3] = _mm256_shuffle_ps::<0xEE>(t[b + 1], t[b + 3]);
                }
                // u[4g + c], 128-bit lane j: rows 4g..4g+4 of column 4j + c.
                for c in 0..4 {
                    out[8 * h + c] = Self(_mm256_permute2f128_ps::<0x20>(u[c], u[c + 4]));
                    out[8 * h + c + 4] = Self(_mm256_permute2f128_ps::<0x31>(u[c], u[c + 4]));
                }
            }
        }
        out
    }
}

// ---- Record stores of the interleaved path ------------------------------------------------

/// [`SkinLanes::store_words6`] of whole vectors: `p.x, p.y, p.z, n.x` of record `l` as one
/// 16-byte store at `dst + l * stride`, `n.y, n.z` as one 8-byte store 16 bytes on.
///
/// # Safety
/// AVX present; bytes `dst + l * stride .. + 24` writable for `l < 8`.
#[inline(always)]
unsafe fn store_words6_raw(p: [F32x8; 3], n: [F32x8; 3], dst: *mut u8, stride: usize) {
    // SAFETY: the caller's contract; every store is unaligned and inside a record's 24 bytes.
    unsafe {
        // The 4x4 transpose within halves is its own inverse: register `q`, half `j`, holds
        // words 0..4 (p.x, p.y, p.z, n.x) of record `4 j + q`.
        let r = transpose4_in_halves([p[0].0, p[1].0, p[2].0, n[0].0]);
        for (q, rq) in r.iter().enumerate() {
            _mm_storeu_ps(dst.add(q * stride).cast(), _mm256_castps256_ps128(rq.0));
            _mm_storeu_ps(
                dst.add((4 + q) * stride).cast(),
                _mm256_extractf128_ps::<1>(rq.0),
            );
        }
        // (n.y, n.z) pairs: `lo` holds records 0, 1 | 4, 5, `hi` records 2, 3 | 6, 7.
        let lo = _mm256_castps_pd(_mm256_unpacklo_ps(n[1].0, n[2].0));
        let hi = _mm256_castps_pd(_mm256_unpackhi_ps(n[1].0, n[2].0));
        for (h, v) in [(0, lo), (2, hi)] {
            let (a, b) = (_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
            for (base, x) in [(h, a), (4 + h, b)] {
                _mm_storel_pd(dst.add(base * stride + 16).cast(), x);
                _mm_storeh_pd(dst.add((base + 1) * stride + 16).cast(), x);
            }
        }
    }
}

// ---- (end of the record stores of the interleaved path) ------------------------------------

// ---- Record checks of the interleaved path ------------------------------------------------

/// [`SkinLanes::check_u8_f32`] over `vectors` whole vectors of eight records, `K` slots:
/// `(bytes, stride, vectors, joints, weights, palette_len - 1 as a byte)`, every read of
/// those vectors inside `bytes` (the caller's check). Runs of eight vectors, one test a run;
/// returns the records before the first failing run, or all of them.
#[inline(always)]
fn check8<const K: usize>(
    (bytes, stride, vectors, joints, weights, lim): (&[u8], usize, usize, usize, usize, u8),
) -> usize {
    assert!(
        vectors == 0
            || lanes::strided_span(vectors.saturating_mul(8), stride, joints.max(weights) + 16)
                <= bytes.len()
    );
    let keep = if K == 4 {
        u32::MAX
    } else {
        (1u32 << (8 * K)) - 1
    };
    let mut v = 0;
    // SAFETY: AVX2 present (module docs); vector `v < vectors` reads 16 bytes from `joints`
    // and from `weights` of records `8 v..8 v + 8`, inside `bytes` (asserted above); the rest
    // are register operations.
    unsafe {
        let p = bytes.as_ptr();
        let limv = _mm256_set1_epi8(lim as i8);
        let keepv = _mm256_set1_epi32(keep as i32);
        let zero = _mm256_setzero_ps();
        let top = _mm256_set1_epi32(0x7f7f_ffff);
        let normal = _mm256_set1_epi32(0x007f_ffff);
        while v < vectors {
            let run = v;
            let end = (v + 8).min(vectors);
            let (mut hi, mut lo) = (_mm256_setzero_si256(), _mm256_set1_epi32(i32::MAX));
            let mut least = _mm256_set1_epi32(i32::MAX);
            let mut jok = _mm256_set1_epi32(-1);
            while v < end {
                let at = p.add(v * 8 * stride);
                let w = F32x8::load_words4_raw(at.add(weights), stride);
                let j = F32x8::load_words4_raw(at.add(joints), stride)[0];
                // Plus 0: -0 becomes +0, every other weight keeps its bits.
                let x0 = _mm256_castps_si256(_mm256_add_ps(w[0].0, zero));
                let (mut mx, mut mn) = (x0, x0);
                for ws in &w[1..K] {
                    let x = _mm256_castps_si256(_mm256_add_ps(ws.0, zero));
                    mx = _mm256_max_epi32(mx, x);
                    mn = _mm256_min_epi32(mn, x);
                }
                hi = _mm256_max_epi32(hi, mx);
                lo = _mm256_min_epi32(lo, mn);
                least = _mm256_min_epi32(least, mx);
                let jb = _mm256_and_si256(_mm256_castps_si256(j.0), keepv);
                jok = _mm256_and_si256(jok, _mm256_cmpeq_epi8(_mm256_max_epu8(jb, limv), limv));
                v += 1;
            }
            // Bits above f32::MAX's (inf, NaN), below 0 (negative), a lane whose largest
            // weight is not normal, or a joint byte above the last joint.
            let bad = _mm256_or_si256(
                _mm256_or_si256(
                    _mm256_cmpgt_epi32(hi, top),
                    _mm256_cmpgt_epi32(_mm256_setzero_si256(), lo),
                ),
                _mm256_or_si256(
                    _mm256_cmpgt_epi32(normal, least),
                    _mm256_xor_si256(jok, _mm256_set1_epi32(-1)),
                ),
            );
            if _mm256_testz_si256(bad, bad) == 0 {
                return run * 8;
            }
        }
    }
    vectors * 8
}

// ---- (end of the record checks of the interleaved path) ------------------------------------

#[cfg(test)]
mod tests {
    //! Every backend's register lookup against the palette's own floats, lane by lane, for
    //! each palette size class (`T` = 1, 2, 4: up to 16, 32 and 64 joints) and slot count.
    use crate::kernel::lanes::{
        self, Columns, Lanes, Staged, COLUMN_JOINTS, MAX_LANES, ROW, SLOTS,
    };
    use crate::kernel::{Isa, Workload};
    use crate::Backend;

    /// Results of `lookup::<K, T>` for every field, as floats: `[field][slot][lane]`.
    type Got = Vec<[[f32; MAX_LANES]; SLOTS]>;

    struct Lookup<'a, const K: usize, const T: usize> {
        cols: &'a Columns,
        st: &'a Staged,
        out: &'a mut Got,
    }

    impl<const K: usize, const T: usize> Lookup<'_, K, T> {
        fn go<L: Lanes>(self) {
            for f in 0..ROW {
                let v = L::lookup::<K, T>(self.cols, 16 * T, f, self.st);
                let mut r = [[0.0f32; MAX_LANES]; SLOTS];
                for (d, x) in r.iter_mut().zip(v) {
                    x.store(d);
                }
                self.out.push(r);
            }
        }
    }

    impl<const K: usize, const T: usize> Workload for Lookup<'_, K, T> {
        fn reference(self) {
            self.go::<glam::Vec4>();
        }
        #[inline(always)]
        fn simd<L: Lanes>(self) {
            self.go::<L>();
        }
    }

    fn check<const K: usize, const T: usize>(b: Backend, cols: &Columns, seed: u32) {
        let joints = 16 * T;
        let mut idx = [[0u32; MAX_LANES]; SLOTS];
        let mut s = seed;
        for slot in idx.iter_mut() {
            for j in slot.iter_mut() {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *j = (s >> 8) % joints as u32;
            }
        }
        let mut st = Staged::new(joints as u32 - 1);
        for (sl, lanes) in idx.iter().enumerate() {
            for (l, &j) in lanes.iter().enumerate() {
                st.set_offset(sl, l, j);
            }
        }
        let mut got = Got::new();
        Isa::new(b).unwrap().run(Lookup::<K, T> {
            cols,
            st: &st,
            out: &mut got,
        });
        let n = match b {
            Backend::Avx512 => 16,
            Backend::Avx2 => 8,
            _ => 4,
        };
        for (f, r) in got.iter().enumerate() {
            for (sl, lanes) in r.iter().enumerate() {
                for (l, &x) in lanes.iter().enumerate().take(n) {
                    let want = if sl < K {
                        cols.0[f][idx[sl][l] as usize]
                    } else {
                        0.0
                    };
                    assert_eq!(
                        x.to_bits(),
                        want.to_bits(),
                        "{b}: K {K} T {T} field {f} slot {sl} lane {l}"
                    );
                }
            }
        }
    }

    #[test]
    fn register_lookup_reads_the_palettes_floats() {
        let mut cols = Columns([[0.0; COLUMN_JOINTS]; ROW]);
        for (f, c) in cols.0.iter_mut().enumerate() {
            for (j, x) in c.iter_mut().enumerate() {
                // distinct, with both signs and a subnormal-free spread of exponents
                *x = (f as f32 + 1.0) * 1000.0 + j as f32 * if j % 2 == 0 { 1.5 } else { -0.25 };
            }
        }
        for b in Backend::available() {
            if b == Backend::Reference {
                continue;
            }
            for seed in [1, 7, 12345] {
                check::<4, 1>(b, &cols, seed);
                check::<4, 2>(b, &cols, seed);
                check::<4, 4>(b, &cols, seed);
                check::<1, 4>(b, &cols, seed);
                check::<3, 2>(b, &cols, seed);
                check::<2, 1>(b, &cols, seed);
                check::<8, 4>(b, &cols, seed);
                check::<8, 1>(b, &cols, seed);
            }
        }
    }

    /// `blend_fields` against `blend_rows` then `transpose_rows` of the same backend.
    struct Fields<'a, const K: usize, const HI: bool, const SIGNED: bool> {
        table: &'a [lanes::Row],
        st: &'a Staged,
        out: &'a mut Vec<(u32, u32)>,
    }

    impl<const K: usize, const HI: bool, const SIGNED: bool> Fields<'_, K, HI, SIGNED> {
        fn go<L: Lanes>(self) {
            let mut rows = [lanes::Row([0.0; ROW]); MAX_LANES];
            let a = L::blend_fields::<K, HI, SIGNED>(self.table, self.st, &mut rows);
            let mut rows = [lanes::Row([0.0; ROW]); MAX_LANES];
            L::blend_rows::<K, HI, SIGNED>(self.table, self.st, &mut rows);
            let b = L::transpose_rows(&rows, HI);
            for f in 0..if HI { 12 } else { 8 } {
                let (mut x, mut y) = ([0.0f32; MAX_LANES], [0.0f32; MAX_LANES]);
                a[f].store(&mut x);
                b[f].store(&mut y);
                for l in 0..L::N {
                    self.out.push((x[l].to_bits(), y[l].to_bits()));
                }
            }
        }
    }

    impl<const K: usize, const HI: bool, const SIGNED: bool> Workload for Fields<'_, K, HI, SIGNED> {
        fn reference(self) {
            self.go::<glam::Vec4>();
        }
        #[inline(always)]
        fn simd<L: Lanes>(self) {
            self.go::<L>();
        }
    }

    #[test]
    fn blend_fields_equals_rows_then_transpose() {
        let mut s = 3u32;
        let mut next = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            s >> 8
        };
        let table: Vec<lanes::Row> = (0..40)
            .map(|_| {
                let mut r = [0.0f32; ROW];
                for x in &mut r {
                    *x = next() as f32 / (1 << 23) as f32 - 1.0;
                }
                lanes::Row(r)
            })
            .collect();
        // Some joints past the table: staging clamps them to the last row.
        let mut st = Staged::new(table.len() as u32 - 1);
        for sl in 0..SLOTS {
            for l in 0..MAX_LANES {
                st.set_offset(sl, l, next() % 44);
                st.ws[sl][l] = next() as f32 / (1 << 24) as f32;
                st.sws[sl][l] = if next() % 2 == 0 {
                    st.ws[sl][l]
                } else {
                    -st.ws[sl][l]
                };
            }
        }
        assert!(st.offs().iter().flatten().any(|&o| o == 39 * ROW as u32));
        for b in Backend::available() {
            let mut out = Vec::new();
            macro_rules! k {
                ($($k:literal),*) => {
                    $(
                        Isa::new(b).unwrap().run(Fields::<$k, true, true> { table: &table, st: &st, out: &mut out });
                        Isa::new(b).unwrap().run(Fields::<$k, true, false> { table: &table, st: &st, out: &mut out });
                        Isa::new(b).unwrap().run(Fields::<$k, false, true> { table: &table, st: &st, out: &mut out });
                        Isa::new(b).unwrap().run(Fields::<$k, false, false> { table: &table, st: &st, out: &mut out });
                    )*
                };
            }
            k!(1, 2, 3, 4, 8);
            assert!(!out.is_empty());
            for (i, (x, y)) in out.iter().enumerate() {
                assert_eq!(x, y, "{b}: value {i}");
            }
        }
    }
}
