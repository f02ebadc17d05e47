//! The streaming references: what the memory system moves for a workload's bytes. Out of
//! place, a copy (one read stream, one write stream; AVX-512 `_mm512_stream_ps` non-temporal
//! stores once the output passes 1 MiB, AVX's `_mm256_stream_ps` without AVX-512, a plain
//! copy in cache); in place, `x = -x` over one buffer with 64-byte loads and stores.

use rayon::prelude::*;

/// Streams larger than this use non-temporal stores (DESIGN: ~1 MiB per stream).
const NT_THRESHOLD_BYTES: usize = 1 << 20;

/// Copy with AVX-512 non-temporal stores (`_mm512_stream_ps`): the output bypasses the
/// caches, so the copy moves 2 bytes per byte copied (no read-for-ownership of the
/// destination).
///
/// # Safety
///
/// The CPU must support AVX-512F (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn copy_nt_avx512(src: &[f32], dst: &mut [f32]) {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_stream_ps, _mm_sfence};
    let n = src.len().min(dst.len());
    let mut i = 0;
    // Scalar head up to a 64-byte boundary of `dst` (stream stores need an aligned address).
    while i < n && !(dst[i..].as_ptr() as usize).is_multiple_of(64) {
        dst[i] = src[i];
        i += 1;
    }
    while i + 64 <= n {
        // SAFETY: `i + 64 <= n <= src.len(), dst.len()`, so the four 16-lane reads and writes
        // are in bounds; `dst + i` is 64-byte aligned (head loop above, then steps of 256 B),
        // as `_mm512_stream_ps` requires; AVX-512F is guaranteed by this function's contract.
        unsafe {
            let s = src.as_ptr().add(i);
            let d = dst.as_mut_ptr().add(i);
            let a = _mm512_loadu_ps(s);
            let b = _mm512_loadu_ps(s.add(16));
            let c = _mm512_loadu_ps(s.add(32));
            let e = _mm512_loadu_ps(s.add(48));
            _mm512_stream_ps(d, a);
            _mm512_stream_ps(d.add(16), b);
            _mm512_stream_ps(d.add(32), c);
            _mm512_stream_ps(d.add(48), e);
        }
        i += 64;
    }
    // Order the weakly-ordered stream stores before anything after the copy.
    _mm_sfence();
    dst[i..n].copy_from_slice(&src[i..n]);
}

/// The same with AVX's 32-byte `_mm256_stream_ps`, for CPUs without AVX-512.
///
/// # Safety
///
/// The CPU must support AVX (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn copy_nt_avx(src: &[f32], dst: &mut [f32]) {
    use std::arch::x86_64::{_mm256_loadu_ps, _mm256_stream_ps, _mm_sfence};
    let n = src.len().min(dst.len());
    let mut i = 0;
    while i < n && !(dst[i..].as_ptr() as usize).is_multiple_of(32) {
        dst[i] = src[i];
        i += 1;
    }
    while i + 32 <= n {
        // SAFETY: `i + 32 <= n <= src.len(), dst.len()`, so the four 8-lane reads and writes
        // are in bounds; `dst + i` is 32-byte aligned (head loop above, then steps of 128 B),
        // as `_mm256_stream_ps` requires; AVX is guaranteed by this function's contract.
        unsafe {
            let s = src.as_ptr().add(i);
            let d = dst.as_mut_ptr().add(i);
            let a = _mm256_loadu_ps(s);
            let b = _mm256_loadu_ps(s.add(8));
            let c = _mm256_loadu_ps(s.add(16));
            let e = _mm256_loadu_ps(s.add(24));
            _mm256_stream_ps(d, a);
            _mm256_stream_ps(d.add(8), b);
            _mm256_stream_ps(d.add(16), c);
            _mm256_stream_ps(d.add(24), e);
        }
        i += 32;
    }
    _mm_sfence();
    dst[i..n].copy_from_slice(&src[i..n]);
}

/// Copy `src` to `dst`: non-temporal stores past the cache when the CPU has AVX-512 or AVX,
/// a plain copy otherwise.
pub fn stream_copy(src: &[f32], dst: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if dst.len() * 4 > NT_THRESHOLD_BYTES {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F was detected at run time just above.
            unsafe { copy_nt_avx512(src, dst) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX was detected at run time just above.
            unsafe { copy_nt_avx(src, dst) };
            return;
        }
    }
    dst.copy_from_slice(src);
}

pub fn stream_copy_par(src: &[f32], dst: &mut [f32]) {
    let threads = rayon::current_num_threads().max(1);
    // Chunks of whole cache lines, one per thread.
    let chunk = src.len().div_ceil(threads).div_ceil(16) * 16;
    dst.par_chunks_mut(chunk.max(16))
        .zip(src.par_chunks(chunk.max(16)))
        .for_each(|(d, s)| stream_copy(s, d));
}

/// Read and write one buffer in place (`x = -x`: no compiler can drop it), the
/// memory traffic of an in-place transform.
pub fn stream_in_place(buf: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: AVX-512F was detected at run time just above.
        unsafe { negate_avx512(buf) };
        return;
    }
    for v in buf.iter_mut() {
        *v = -*v;
    }
}

/// `x = -x` with 64-byte loads and stores (a default build would use 16-byte SSE ones, which
/// cannot keep up with L1/L2 and understate the in-place bandwidth).
///
/// # Safety
///
/// The CPU must support AVX-512F (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn negate_avx512(buf: &mut [f32]) {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_setzero_ps, _mm512_storeu_ps, _mm512_sub_ps};
    let n = buf.len();
    let zero = _mm512_setzero_ps();
    let mut i = 0;
    while i + 32 <= n {
        // SAFETY: `i + 32 <= n = buf.len()`: both 16-lane loads and stores are in bounds;
        // AVX-512F is guaranteed by this function's contract.
        unsafe {
            let p = buf.as_mut_ptr().add(i);
            let a = _mm512_loadu_ps(p);
            let b = _mm512_loadu_ps(p.add(16));
            _mm512_storeu_ps(p, _mm512_sub_ps(zero, a));
            _mm512_storeu_ps(p.add(16), _mm512_sub_ps(zero, b));
        }
        i += 32;
    }
    for v in &mut buf[i..] {
        *v = -*v;
    }
}

pub fn stream_in_place_par(buf: &mut [f32]) {
    let threads = rayon::current_num_threads().max(1);
    let chunk = buf.len().div_ceil(threads).div_ceil(16) * 16;
    buf.par_chunks_mut(chunk.max(16)).for_each(stream_in_place);
}
