//! The AoS paths (`x, y, z` triples) and the AoS <-> SoA transposes.

use super::kernels::{AffineK, RotateK};
use super::{interleaved, map_in_place, Kernel, Lanes, MAX_LANES};
use crate::kernel::Affine;

/// Points per block of the AoS paths: 3 KiB of stack SoA, L1-sized with the AoS block.
pub(crate) const AOS_BLOCK: usize = 256;

/// A cache-line aligned stack block of one SoA column.
#[repr(C, align(64))]
struct Block([f32; AOS_BLOCK]);

/// The vector of AoS points at `dst[i..i + 3 N]` (`src` the same range when given).
#[inline(always)]
fn aos_vector<L: Lanes, K: Kernel<L, 3, 3>>(k: &K, src: Option<&[f32]>, dst: &mut [f32], i: usize) {
    let g = 3 * L::N;
    let x = match src {
        Some(s) => L::load_xyz(&s[i..i + g]),
        None => L::load_xyz(&dst[i..i + g]),
    };
    L::store_xyz(k.apply(x), &mut dst[i..i + g]);
}

/// AoS points, a vector at a time through [`Lanes::load_xyz`] / [`Lanes::store_xyz`] when
/// those are native shuffles (as several memory streams past
/// [`STREAMS_MIN_BYTES`](super::STREAMS_MIN_BYTES), see [`interleaved`]; the last `len % N`
/// points through a zero-padded stack vector);
/// for the other lane types, 256 points at a time through L1-sized stack columns.
#[inline(always)]
fn aos_map<L: Lanes, K: Kernel<L, 3, 3>>(k: &K, src: Option<&[f32]>, dst: &mut [f32]) {
    if L::NATIVE_XYZ {
        let g = 3 * L::N;
        let full = dst.len() / g * g;
        let bytes = 4 * full * if src.is_some() { 2 } else { 1 };
        match interleaved(full / g, bytes) {
            Some(order) => {
                for v in order {
                    aos_vector(k, src, dst, v * g);
                }
            }
            None => {
                let mut i = 0;
                while i < full {
                    aos_vector(k, src, dst, i);
                    i += g;
                }
            }
        }
        if full < dst.len() {
            // the last `len % N` points through a zero-padded stack vector of points
            let mut buf = [0.0f32; 3 * MAX_LANES];
            let m = dst.len() - full;
            match src {
                Some(s) => buf[..m].copy_from_slice(&s[full..]),
                None => buf[..m].copy_from_slice(&dst[full..]),
            }
            let x = L::load_xyz(&buf);
            L::store_xyz(k.apply(x), &mut buf);
            dst[full..].copy_from_slice(&buf[..m]);
        }
        return;
    }
    let (mut bx, mut by, mut bz) = (
        Block([0.0; AOS_BLOCK]),
        Block([0.0; AOS_BLOCK]),
        Block([0.0; AOS_BLOCK]),
    );
    let (bx, by, bz) = (&mut bx.0, &mut by.0, &mut bz.0);
    let mut i = 0;
    while i < dst.len() {
        let e = (i + 3 * AOS_BLOCK).min(dst.len());
        let m = (e - i) / 3;
        match src {
            Some(s) => deinterleave(&s[i..e], &mut bx[..m], &mut by[..m], &mut bz[..m]),
            None => deinterleave(&dst[i..e], &mut bx[..m], &mut by[..m], &mut bz[..m]),
        }
        map_in_place(k, [&mut bx[..m], &mut by[..m], &mut bz[..m]]);
        interleave(&bx[..m], &by[..m], &bz[..m], &mut dst[i..e]);
        i = e;
    }
}

/// AoS points (`x, y, z` triples) transformed in place.
#[inline(always)]
pub(crate) fn aos_points_in_place<L: Lanes>(a: &Affine, flat: &mut [f32], rotate_only: bool) {
    let am = AffineK::<L>::new(a);
    if rotate_only {
        aos_map(&RotateK::<L> { m: am.m }, None, flat);
    } else {
        aos_map(&am, None, flat);
    }
}

/// AoS points transformed out of place (`dst.len() == src.len()`, a multiple of 3).
#[inline(always)]
pub(crate) fn aos_points<L: Lanes>(a: &Affine, src: &[f32], dst: &mut [f32]) {
    assert_eq!(src.len(), dst.len());
    aos_map(&AffineK::<L>::new(a), Some(src), dst);
}

#[inline(always)]
fn deinterleave(s: &[f32], x: &mut [f32], y: &mut [f32], z: &mut [f32]) {
    let s = &s[..3 * x.len()];
    let (y, z) = (&mut y[..x.len()], &mut z[..x.len()]);
    for (i, p) in s.chunks_exact(3).enumerate() {
        x[i] = p[0];
        y[i] = p[1];
        z[i] = p[2];
    }
}

#[inline(always)]
fn interleave(x: &[f32], y: &[f32], z: &[f32], d: &mut [f32]) {
    let d = &mut d[..3 * x.len()];
    let (y, z) = (&y[..x.len()], &z[..x.len()]);
    for (i, p) in d.chunks_exact_mut(3).enumerate() {
        p[0] = x[i];
        p[1] = y[i];
        p[2] = z[i];
    }
}

/// `x, y, z` triples (`flat.len() == 3 x.len()`) into three columns, a vector of points at a
/// time through [`Lanes::load_xyz`].
#[inline(always)]
pub(crate) fn deinterleave3<L: Lanes>(flat: &[f32], cols: [&mut [f32]; 3]) {
    let [x, y, z] = cols;
    let n = x.len();
    let (flat, y, z) = (&flat[..3 * n], &mut y[..n], &mut z[..n]);
    let mut i = 0;
    if L::NATIVE_XYZ {
        while i + L::N <= n {
            let [a, b, c] = L::load_xyz(&flat[3 * i..3 * (i + L::N)]);
            a.store(&mut x[i..i + L::N]);
            b.store(&mut y[i..i + L::N]);
            c.store(&mut z[i..i + L::N]);
            i += L::N;
        }
    }
    deinterleave(&flat[3 * i..], &mut x[i..], &mut y[i..], &mut z[i..]);
}

/// Three columns into `x, y, z` triples (`flat.len() == 3 x.len()`), a vector of points at
/// a time through [`Lanes::store_xyz`].
#[inline(always)]
pub(crate) fn interleave3<L: Lanes>(cols: [&[f32]; 3], flat: &mut [f32]) {
    let [x, y, z] = cols;
    let n = x.len();
    let (flat, y, z) = (&mut flat[..3 * n], &y[..n], &z[..n]);
    let mut i = 0;
    if L::NATIVE_XYZ {
        while i + L::N <= n {
            let v = [
                L::load(&x[i..i + L::N]),
                L::load(&y[i..i + L::N]),
                L::load(&z[i..i + L::N]),
            ];
            L::store_xyz(v, &mut flat[3 * i..3 * (i + L::N)]);
            i += L::N;
        }
    }
    interleave(&x[i..], &y[i..], &z[i..], &mut flat[3 * i..]);
}

/// Points `stride` (> 3) floats apart in `buf` (element `i`'s `x` at `i * stride`; `buf`
/// ends with the last element's `z`), in place, a vector of points at a time through
/// [`Lanes::load_strided`] / [`Lanes::store_strided`] (whole-vector or 4-float loads and
/// masked stores on AVX-512, 4-float loads and 8 + 4-byte stores on AVX2, vectors built
/// from the floats on the portable backend) and the column kernels; nothing between the
/// points is written (the x86 paths may read it) and nothing past the last `z` is read. Past
/// [`STREAMS_MIN_BYTES`](super::STREAMS_MIN_BYTES) the vectors are walked as several memory
/// streams (see [`interleaved`]).
#[inline(always)]
pub(crate) fn strided_in_place<L: Lanes>(
    a: &Affine,
    buf: &mut [f32],
    stride: usize,
    rotate_only: bool,
) {
    let affine = AffineK::<L>::new(a);
    // One loop per kernel (the choice hoisted out of the loop, as in `aos_points_in_place`).
    if rotate_only {
        strided_map(&RotateK::<L> { m: affine.m }, buf, stride);
    } else {
        strided_map(&affine, buf, stride);
    }
}

/// `k` over the points of a strided buffer, in place: the full vectors (in order, or as
/// several streams past [`STREAMS_MIN_BYTES`](super::STREAMS_MIN_BYTES)), then the last
/// `count % N` points.
#[inline(always)]
fn strided_map<L: Lanes, K: Kernel<L, 3, 3>>(k: &K, buf: &mut [f32], stride: usize) {
    let count = crate::kernel::workloads::strided_count(buf.len(), stride);
    let full = count / L::N;
    match interleaved(full, 4 * buf.len()) {
        Some(order) => {
            for v in order {
                strided_vector(k, buf, stride, v * L::N, L::N);
            }
        }
        None => {
            for v in 0..full {
                strided_vector(k, buf, stride, v * L::N, L::N);
            }
        }
    }
    if full * L::N < count {
        strided_vector(k, buf, stride, full * L::N, count % L::N);
    }
}

/// The `m <= N` points of a strided buffer from point `i` on, in place.
#[inline(always)]
fn strided_vector<L: Lanes, K: Kernel<L, 3, 3>>(
    k: &K,
    buf: &mut [f32],
    stride: usize,
    i: usize,
    m: usize,
) {
    let s = &mut buf[i * stride..];
    let v = L::load_strided(s, stride, m);
    L::store_strided(k.apply(v), s, stride, m);
}
