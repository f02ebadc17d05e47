//! Each workload written once, generic over the [`Lanes`] trait: no arch code here.
//!
//! A workload is a [`Kernel`] (what one vector of lanes computes) plus a driver ([`map`] or
//! [`map_in_place`]) that walks the columns a whole vector at a time and finishes the last
//! `len % N` elements with a partial (masked) load and store, so no kernel reads or writes past
//! a column's end and the padding of a [`Points`](crate::Points) column is never written.
//! Everything is `#[inline(always)]`: the `#[target_feature]` entry points of `x86.rs`
//! instantiate these functions and the whole loop compiles with their features.
//!
//! Every element goes through the same sequence of operations whatever vector it lands in
//! (full, head, tail, any chunk of a parallel split), which is why parallel output is
//! bit-identical to serial output.

use super::Affine;

/// The widest vector any implementation has (AVX-512: 16 lanes): the size of the stack
/// buffers of the head and tail paths.
pub(crate) const MAX_LANES: usize = 16;

/// A vector of `N` `f32` lanes: what a workload needs of a SIMD register.
pub(crate) trait Lanes: Copy {
    /// Lanes per vector.
    const N: usize;
    /// Alignment in bytes at which a vector store covers whole cache lines (and at which
    /// [`store_stream`](Self::store_stream) streams); 0 when it does not matter.
    const ALIGN: usize;
    /// A lane mask, from a comparison.
    type Mask: Copy;

    /// All lanes `x`.
    fn splat(x: f32) -> Self;
    /// Lanes from `s[..N]`. Panics when `s.len() < N`.
    fn load(s: &[f32]) -> Self;
    /// Writes the lanes to `s[..N]`. Panics when `s.len() < N`.
    fn store(self, s: &mut [f32]);
    /// Lanes from `s` (`s.len() < N`), the rest zero; never reads past `s`.
    #[inline(always)]
    fn load_partial(s: &[f32]) -> Self {
        let mut buf = [0.0f32; MAX_LANES];
        buf[..s.len()].copy_from_slice(s);
        Self::load(&buf)
    }
    /// Writes the first `s.len()` lanes (`s.len() < N`) to `s`; never writes past it.
    #[inline(always)]
    fn store_partial(self, s: &mut [f32]) {
        let mut buf = [0.0f32; MAX_LANES];
        self.store(&mut buf);
        let m = s.len();
        s.copy_from_slice(&buf[..m]);
    }
    /// `true` when [`load_xyz`](Self::load_xyz) / [`store_xyz`](Self::store_xyz) are register
    /// shuffles; the AoS paths then transpose a vector of points at a time, else an L1 block
    /// at a time through stack columns.
    const NATIVE_XYZ: bool = false;
    /// `N` points from `s[..3 N]` (`x, y, z` triples) as three SoA vectors.
    #[inline(always)]
    fn load_xyz(s: &[f32]) -> [Self; 3] {
        let mut c = [[0.0f32; MAX_LANES]; 3];
        for i in 0..Self::N {
            for (k, col) in c.iter_mut().enumerate() {
                col[i] = s[3 * i + k];
            }
        }
        [Self::load(&c[0]), Self::load(&c[1]), Self::load(&c[2])]
    }
    /// Three SoA vectors written as `N` `x, y, z` triples to `d[..3 N]`.
    #[inline(always)]
    fn store_xyz(v: [Self; 3], d: &mut [f32]) {
        let mut c = [[0.0f32; MAX_LANES]; 3];
        for (col, x) in c.iter_mut().zip(v) {
            x.store(col);
        }
        for i in 0..Self::N {
            for (k, col) in c.iter().enumerate() {
                d[3 * i + k] = col[i];
            }
        }
    }
    /// A non-temporal store to `s[..N]` when `s` is [`ALIGN`](Self::ALIGN)
    /// aligned (a plain store otherwise). Panics when `s.len() < N`.
    #[inline(always)]
    fn store_stream(self, s: &mut [f32]) {
        self.store(s);
    }
    /// Orders earlier non-temporal stores before later stores.
    #[inline(always)]
    fn stream_fence() {}
    /// `self + o`.
    fn add(self, o: Self) -> Self;
    /// `self - o`.
    #[allow(
        dead_code,
        reason = "part of the lane contract; the skinning workloads use it"
    )]
    fn sub(self, o: Self) -> Self;
    /// `self * o`.
    fn mul(self, o: Self) -> Self;
    /// `self / o`.
    fn div(self, o: Self) -> Self;
    /// `self * a + b`, fused where the hardware has FMA.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `-self` (flips the sign bit).
    fn neg(self) -> Self;
    /// Square root (correctly rounded).
    fn sqrt(self) -> Self;
    /// Largest integer not above each lane.
    fn floor(self) -> Self;
    /// `self < o`, per lane.
    #[allow(
        dead_code,
        reason = "part of the lane contract; the skinning workloads use it"
    )]
    fn lt(self, o: Self) -> Self::Mask;
    /// Per lane: `t` where `m` is set, else `f`.
    #[allow(
        dead_code,
        reason = "part of the lane contract; the skinning workloads use it"
    )]
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;

    /// All lanes zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// `self * a - b`.
    #[inline(always)]
    fn mul_sub(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b.neg())
    }
    /// `b - self * a`.
    #[inline(always)]
    fn neg_mul_add(self, a: Self, b: Self) -> Self {
        self.neg().mul_add(a, b)
    }
    /// `1 / sqrt(self)` (correctly rounded steps, not an estimate).
    #[inline(always)]
    #[allow(
        dead_code,
        reason = "part of the lane contract; the skinning workloads use it"
    )]
    fn rsqrt(self) -> Self {
        Self::splat(1.0).div(self.sqrt())
    }

    // ---- BEGIN skinning (issue 7): lane methods of the LBS/DQS kernels (src/skinning) ----
    /// One lane's blended palette row: `out = Σ_{s<k} w[s] · table[j[s]]` ([`ROW`] floats a
    /// row), in `ROW / N` vectors of this width (`mul_add`, slot order). Panics when a `j[s]`
    /// is past the table (indexing: never an out-of-bounds read).
    #[inline(always)]
    fn blend_row(table: &[[f32; ROW]], off: &[usize; 4], w: &[f32; 4], k: usize, out: &mut [f32; ROW]) {
        let mut acc = [Self::zero(); ROW];
        let v = ROW / Self::N;
        for s in 0..k {
            let row = &table[off[s]];
            let ws = Self::splat(w[s]);
            for c in 0..v {
                acc[c] = Self::load(&row[c * Self::N..]).mul_add(ws, acc[c]);
            }
        }
        for c in 0..v {
            acc[c].store(&mut out[c * Self::N..]);
        }
    }
    /// [`blend_row`](Self::blend_row) for dual-quaternion rows (real xyzw, dual xyzw, scale,
    /// 1, zeros): the weight of fields 0..8 takes the sign of the dot of the row's real part
    /// with the pivot's (the first slot with `w > 0`; chosen by selects, the sign applied to
    /// the weight's bits: no branch), fields 8.. the weight as stored, so `out[8] = Σ w s` and
    /// `out[9] = Σ w`.
    #[inline(always)]
    fn blend_row_dq(table: &[[f32; ROW]], off: &[usize; 4], w: &[f32; 4], k: usize, out: &mut [f32; ROW]) {
        let mut p = off[k - 1];
        for s in (0..k - 1).rev() {
            p = if w[s] > 0.0 { off[s] } else { p };
        }
        let pr = &table[p];
        // Lanes whose field (within the first vector) is below 8 take the signed weight.
        let mut first = [0.0f32; MAX_LANES];
        for (f, x) in first.iter_mut().enumerate() {
            *x = f as f32;
        }
        let low = Self::load(&first).lt(Self::splat(8.0));
        let mut acc = [Self::zero(); ROW];
        let v = ROW / Self::N;
        for s in 0..k {
            let r = &table[off[s]];
            // Unfused: `f32::mul_add` is a libm call without the `fma` target feature.
            let d = r[0] * pr[0] + r[1] * pr[1] + r[2] * pr[2] + r[3] * pr[3];
            let sw = f32::from_bits(w[s].to_bits() ^ (u32::from(d < 0.0) << 31));
            let (ws, wu) = (Self::splat(sw), Self::splat(w[s]));
            for c in 0..v {
                let wc = if c * Self::N >= 8 {
                    wu
                } else if (c + 1) * Self::N <= 8 {
                    ws
                } else {
                    Self::select(low, ws, wu)
                };
                acc[c] = Self::load(&r[c * Self::N..]).mul_add(wc, acc[c]);
            }
        }
        for c in 0..v {
            acc[c].store(&mut out[c * Self::N..]);
        }
    }
    /// `N` rows (lanes) to [`ROW`] vectors: vector `f` holds field `f` of every lane.
    #[inline(always)]
    fn transpose_rows(rows: &[[f32; ROW]; MAX_LANES]) -> [Self; ROW] {
        core::array::from_fn(|f| {
            let mut b = [0.0f32; MAX_LANES];
            for (l, x) in b.iter_mut().enumerate().take(Self::N) {
                *x = rows[l][f];
            }
            Self::load(&b)
        })
    }
    // ---- END skinning ----
}

// ---- BEGIN skinning (issue 7) ----
/// Floats in a palette row of the skinning kernels (a 3x4 matrix, or a dual quaternion and a
/// scale, padded): one AVX-512 vector.
pub(crate) const ROW: usize = 16;
// ---- END skinning ----

/// One vector's worth of a workload: `I` input columns to `O` output columns.
pub(crate) trait Kernel<L: Lanes, const I: usize, const O: usize> {
    /// Computes the outputs of one vector of elements.
    fn apply(&self, x: [L; I]) -> [L; O];
}

/// Runs `k` on elements `start..end` (fewer than `N`) through zero-filled stack buffers.
#[inline(always)]
fn partial<L: Lanes, K: Kernel<L, I, O>, const I: usize, const O: usize>(
    k: &K,
    src: &[&[f32]; I],
    dst: &mut [&mut [f32]; O],
    start: usize,
    end: usize,
) {
    let mut x = [L::zero(); I];
    for c in 0..I {
        x[c] = L::load_partial(&src[c][start..end]);
    }
    let y = k.apply(x);
    for c in 0..O {
        y[c].store_partial(&mut dst[c][start..end]);
    }
}

/// The outputs of the full vector of elements `i..i + N`.
#[inline(always)]
fn compute<L: Lanes, K: Kernel<L, I, O>, const I: usize, const O: usize>(
    k: &K,
    src: &[&[f32]; I],
    i: usize,
) -> [L; O] {
    let mut x = [L::zero(); I];
    for c in 0..I {
        x[c] = L::load(&src[c][i..i + L::N]);
    }
    k.apply(x)
}

/// Floats in a 64-byte cache line.
const LINE_FLOATS: usize = 16;

/// Streams two vectors of elements `i..i + 2N` when a vector is half a cache line (AVX2):
/// each output column's line is then written by two back-to-back non-temporal stores, so it
/// leaves the write-combining buffer whole. Writing 8 columns one half-line at a time let
/// lines leave half-filled and cost 2-4x (compose/normalize at 1e7, BENCHMARKS.md).
#[inline(always)]
fn full_line_pair<L: Lanes, K: Kernel<L, I, O>, const I: usize, const O: usize>(
    k: &K,
    src: &[&[f32]; I],
    dst: &mut [&mut [f32]; O],
    i: usize,
) {
    let y0 = compute(k, src, i);
    let y1 = compute(k, src, i + L::N);
    for c in 0..O {
        y0[c].store_stream(&mut dst[c][i..i + L::N]);
        y1[c].store_stream(&mut dst[c][i + L::N..i + 2 * L::N]);
    }
}

#[inline(always)]
fn full<L: Lanes, K: Kernel<L, I, O>, const I: usize, const O: usize, const STREAM: bool>(
    k: &K,
    src: &[&[f32]; I],
    dst: &mut [&mut [f32]; O],
    i: usize,
) {
    let y = compute(k, src, i);
    for c in 0..O {
        if STREAM {
            y[c].store_stream(&mut dst[c][i..i + L::N]);
        } else {
            y[c].store(&mut dst[c][i..i + L::N]);
        }
    }
}

/// The elements to process before `cols[0]` reaches `L::ALIGN`, when every column has the
/// same misalignment (then all of them are aligned after it); else `None`.
#[inline(always)]
fn align_head<L: Lanes, const O: usize>(cols: &[&mut [f32]; O]) -> Option<usize> {
    let a = L::ALIGN;
    if a == 0 {
        return None;
    }
    let mis = cols[0].as_ptr() as usize % a;
    if !mis.is_multiple_of(4) || cols.iter().any(|d| d.as_ptr() as usize % a != mis) {
        return None;
    }
    Some((((a - mis) % a) / 4).min(cols[0].len()))
}

/// Out of place: `dst[..][i] = k(src[..][i])` for `i < dst[0].len()`, with non-temporal
/// stores when `stream` (and the output columns can be aligned together).
///
/// Panics when a column is shorter than `dst[0]`.
#[inline(always)]
pub(crate) fn map<L: Lanes, K: Kernel<L, I, O>, const I: usize, const O: usize>(
    k: &K,
    mut src: [&[f32]; I],
    mut dst: [&mut [f32]; O],
    stream: bool,
) {
    assert!(L::N <= MAX_LANES);
    let n = dst[0].len();
    // Every column cut to exactly `n` (panics if one is shorter): the loop bound then proves
    // every access in range, so the body carries no per-column bounds checks.
    for s in src.iter_mut() {
        *s = &s[..n];
    }
    for d in dst.iter_mut() {
        let whole = core::mem::take(d);
        *d = &mut whole[..n];
    }
    // Align the stores when the output columns allow it (a 64-byte store that splits two
    // cache lines costs about twice as much), then stream or store.
    let head = align_head::<L, O>(&dst);
    let mut i = head.unwrap_or(0);
    if i > 0 {
        partial(k, &src, &mut dst, 0, i);
    }
    if stream && head.is_some() {
        if 2 * L::N == LINE_FLOATS {
            // Reach a line boundary of the first column (store-allocated columns are all
            // 64-byte aligned, so then every column is).
            if !(dst[0][i..].as_ptr() as usize).is_multiple_of(64) && i + L::N <= n {
                full::<L, K, I, O, true>(k, &src, &mut dst, i);
                i += L::N;
            }
            while i + 2 * L::N <= n {
                full_line_pair(k, &src, &mut dst, i);
                i += 2 * L::N;
            }
        }
        while i + L::N <= n {
            full::<L, K, I, O, true>(k, &src, &mut dst, i);
            i += L::N;
        }
        L::stream_fence();
    }
    while i + L::N <= n {
        full::<L, K, I, O, false>(k, &src, &mut dst, i);
        i += L::N;
    }
    if i < n {
        partial(k, &src, &mut dst, i, n);
    }
}

/// In place: `cols[..][i] = k(cols[..][i])` for `i < cols[0].len()`.
///
/// Panics when a column is shorter than the first.
#[inline(always)]
pub(crate) fn map_in_place<L: Lanes, K: Kernel<L, O, O>, const O: usize>(
    k: &K,
    mut cols: [&mut [f32]; O],
) {
    assert!(L::N <= MAX_LANES);
    let n = cols[0].len();
    for d in cols.iter_mut() {
        let whole = core::mem::take(d);
        *d = &mut whole[..n];
    }
    let mut i = align_head::<L, O>(&cols).unwrap_or(0);
    if i > 0 {
        let mut x = [L::zero(); O];
        for c in 0..O {
            x[c] = L::load_partial(&cols[c][..i]);
        }
        let y = k.apply(x);
        for c in 0..O {
            y[c].store_partial(&mut cols[c][..i]);
        }
    }
    while i + L::N <= n {
        let mut x = [L::zero(); O];
        for c in 0..O {
            x[c] = L::load(&cols[c][i..i + L::N]);
        }
        let y = k.apply(x);
        for c in 0..O {
            y[c].store(&mut cols[c][i..i + L::N]);
        }
        i += L::N;
    }
    if i < n {
        let mut x = [L::zero(); O];
        for c in 0..O {
            x[c] = L::load_partial(&cols[c][i..n]);
        }
        let y = k.apply(x);
        for c in 0..O {
            y[c].store_partial(&mut cols[c][i..n]);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Kernels
// ---------------------------------------------------------------------------------------

/// `R p + t` with a 3x4 matrix splatted across lanes: 9 FMAs a point.
struct AffineK<L> {
    m: [L; 12],
}

impl<L: Lanes> AffineK<L> {
    #[inline(always)]
    fn new(a: &Affine) -> Self {
        let mut m = [L::zero(); 12];
        for (d, s) in m.iter_mut().zip(a.m.iter()) {
            *d = L::splat(*s);
        }
        Self { m }
    }
}

impl<L: Lanes> Kernel<L, 3, 3> for AffineK<L> {
    #[inline(always)]
    fn apply(&self, [x, y, z]: [L; 3]) -> [L; 3] {
        let m = &self.m;
        let mut o = [L::zero(); 3];
        for (r, o) in o.iter_mut().enumerate() {
            let acc = x.mul_add(m[4 * r], m[4 * r + 3]);
            *o = z.mul_add(m[4 * r + 2], y.mul_add(m[4 * r + 1], acc));
        }
        o
    }
}

/// `R v`: directions and normals (the translation column is ignored).
struct RotateK<L> {
    m: [L; 12],
}

impl<L: Lanes> Kernel<L, 3, 3> for RotateK<L> {
    #[inline(always)]
    fn apply(&self, [x, y, z]: [L; 3]) -> [L; 3] {
        let m = &self.m;
        let mut o = [L::zero(); 3];
        for (r, o) in o.iter_mut().enumerate() {
            *o = z.mul_add(m[4 * r + 2], y.mul_add(m[4 * r + 1], x.mul(m[4 * r])));
        }
        o
    }
}

/// A quaternion in lanes, glam order.
#[derive(Clone, Copy)]
struct Q<L> {
    x: L,
    y: L,
    z: L,
    w: L,
}

impl<L: Lanes> Q<L> {
    #[inline(always)]
    fn from(a: &[L]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            z: a[2],
            w: a[3],
        }
    }

    /// Hamilton product `self * b`.
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        let a = self;
        Self {
            x: a.w
                .mul_add(b.x, a.x.mul_add(b.w, a.y.mul_sub(b.z, a.z.mul(b.y)))),
            y: a.w
                .mul_add(b.y, a.y.mul_add(b.w, a.z.mul_sub(b.x, a.x.mul(b.z)))),
            z: a.w
                .mul_add(b.z, a.z.mul_add(b.w, a.x.mul_sub(b.y, a.y.mul(b.x)))),
            w: a.w
                .mul_sub(b.w, a.x.mul_add(b.x, a.y.mul_add(b.y, a.z.mul(b.z)))),
        }
    }

    #[inline(always)]
    fn dot(self, b: Self) -> L {
        self.w.mul_add(
            b.w,
            self.z.mul_add(b.z, self.y.mul_add(b.y, self.x.mul(b.x))),
        )
    }

    #[inline(always)]
    fn scale(self, s: L) -> Self {
        Self {
            x: self.x.mul(s),
            y: self.y.mul(s),
            z: self.z.mul(s),
            w: self.w.mul(s),
        }
    }

    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            x: self.x.neg(),
            y: self.y.neg(),
            z: self.z.neg(),
            w: self.w.neg(),
        }
    }

    /// `-self` in the lanes where `m` is set.
    #[inline(always)]
    fn neg_where(self, m: L::Mask) -> Self {
        let n = self.neg();
        Self {
            x: L::select(m, n.x, self.x),
            y: L::select(m, n.y, self.y),
            z: L::select(m, n.z, self.z),
            w: L::select(m, n.w, self.w),
        }
    }

    #[inline(always)]
    fn conj(self) -> Self {
        Self {
            x: self.x.neg(),
            y: self.y.neg(),
            z: self.z.neg(),
            w: self.w,
        }
    }

    #[inline(always)]
    fn out(self, o: &mut [L]) {
        o[0] = self.x;
        o[1] = self.y;
        o[2] = self.z;
        o[3] = self.w;
    }
}

/// A dual quaternion's 8 output lanes: the real part's columns, then the dual part's.
#[inline(always)]
fn dq_out<L: Lanes>(real: Q<L>, dual: Q<L>) -> [L; 8] {
    let mut o = [L::zero(); 8];
    real.out(&mut o[0..4]);
    dual.out(&mut o[4..8]);
    o
}

#[inline(always)]
fn cross<L: Lanes>(a: [L; 3], b: [L; 3]) -> [L; 3] {
    [
        a[1].mul_sub(b[2], a[2].mul(b[1])),
        a[2].mul_sub(b[0], a[0].mul(b[2])),
        a[0].mul_sub(b[1], a[1].mul(b[0])),
    ]
}

/// One dual quaternion per point: `r p r* + 2 (d r*).xyz`, with glam's `mul_vec3` formula
/// (valid for any real part, as the reference is).
struct EachK;

impl<L: Lanes> Kernel<L, 11, 3> for EachK {
    #[inline(always)]
    fn apply(&self, x: [L; 11]) -> [L; 3] {
        let r = Q::from(&x[0..4]);
        let d = Q::from(&x[4..8]);
        let p = [x[8], x[9], x[10]];
        let b = [r.x, r.y, r.z];
        let two = L::splat(2.0);
        // rotation: p (w² − b·b) + b (2 p·b) + (b × p)(2 w)
        let b2 = r.z.mul_add(r.z, r.y.mul_add(r.y, r.x.mul(r.x)));
        let s = r.w.mul_sub(r.w, b2);
        let pb = p[2]
            .mul_add(b[2], p[1].mul_add(b[1], p[0].mul(b[0])))
            .mul(two);
        let w2 = r.w.mul(two);
        let bp = cross(b, p);
        // translation: 2 (rw dv − dw rv + rv × dv)
        let dv = [d.x, d.y, d.z];
        let bd = cross(b, dv);
        let mut o = [L::zero(); 3];
        for k in 0..3 {
            let rot = bp[k].mul_add(w2, b[k].mul_add(pb, p[k].mul(s)));
            let t = r.w.mul_add(dv[k], d.w.neg_mul_add(b[k], bd[k])).mul(two);
            o[k] = rot.add(t);
        }
        o
    }
}

/// `a[i] * b[i]`.
struct ComposeK;

impl<L: Lanes> Kernel<L, 16, 8> for ComposeK {
    #[inline(always)]
    fn apply(&self, x: [L; 16]) -> [L; 8] {
        let (ar, ad) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let (br, bd) = (Q::from(&x[8..12]), Q::from(&x[12..16]));
        let real = ar.mul(br);
        let u = ar.mul(bd);
        let v = ad.mul(br);
        let dual = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        dq_out(real, dual)
    }
}

/// Division by the dual-number norm: `r/|r| + ε (d/|r| − r (r·d)/|r|³)`.
struct NormalizeK;

impl<L: Lanes> Kernel<L, 8, 8> for NormalizeK {
    #[inline(always)]
    fn apply(&self, x: [L; 8]) -> [L; 8] {
        let (r, d) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let inv = L::splat(1.0).div(r.dot(r).sqrt());
        let rd = r.dot(d);
        let k = rd.mul(inv).mul(inv).mul(inv);
        let real = r.scale(inv);
        let dual = Q {
            x: r.x.neg_mul_add(k, d.x.mul(inv)),
            y: r.y.neg_mul_add(k, d.y.mul(inv)),
            z: r.z.neg_mul_add(k, d.z.mul(inv)),
            w: r.w.neg_mul_add(k, d.w.mul(inv)),
        };
        dq_out(real, dual)
    }
}

/// The general inverse `r⁻¹ − ε r⁻¹ d r⁻¹`.
struct InverseK;

impl<L: Lanes> Kernel<L, 8, 8> for InverseK {
    #[inline(always)]
    fn apply(&self, x: [L; 8]) -> [L; 8] {
        let (r, d) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let ri = r.conj().scale(L::splat(1.0).div(r.dot(r)));
        let dual = ri.mul(d).mul(ri).neg();
        dq_out(ri, dual)
    }
}

/// `sin` and `cos` of each lane: Cody-Waite reduction by π/2 (three-part constant) and the
/// Cephes `sinf` / `cosf` polynomials on [-π/4, π/4]; about 2 ULP for |x| up to a few thousand.
#[inline(always)]
fn sin_cos<L: Lanes>(x: L) -> (L, L) {
    let c = L::splat;
    let j = x.mul(c(core::f32::consts::FRAC_2_PI)).add(c(0.5)).floor();
    let r = j.neg_mul_add(c(1.570_312_5), x);
    let r = j.neg_mul_add(c(4.837_513e-4), r);
    let r = j.neg_mul_add(c(7.549_79e-8), r);
    let z = r.mul(r);
    let sp = z.mul_add(c(-1.951_529_6e-4), c(8.332_161e-3));
    let sp = z.mul_add(sp, c(-1.666_665_5e-1));
    let sr = r.mul(z).mul_add(sp, r);
    let cp = z.mul_add(c(2.443_315_7e-5), c(-1.388_731_6e-3));
    let cp = z.mul_add(cp, c(4.166_664_6e-2));
    let cr = z.mul(z).mul_add(cp, z.neg_mul_add(c(0.5), c(1.0)));
    // quadrant q = j mod 4, from floats only: swap sin/cos for odd q; sin < 0 for q = 2, 3;
    // cos < 0 for q = 1, 2.
    let q = j.sub(c(4.0).mul(j.mul(c(0.25)).floor()));
    let hi = q.mul(c(0.5)).floor();
    let odd = q.sub(hi.mul(c(2.0)));
    let q1 = q.add(c(1.0));
    let q1 = q1.sub(c(4.0).mul(q1.mul(c(0.25)).floor()));
    let hic = q1.mul(c(0.5)).floor();
    let swap = c(0.5).lt(odd);
    let sn = L::select(swap, cr, sr).mul(hi.neg_mul_add(c(2.0), c(1.0)));
    let cs = L::select(swap, sr, cr).mul(hic.neg_mul_add(c(2.0), c(1.0)));
    (sn, cs)
}

/// `atan2(y, x)` for `y, x >= 0` (the half angle of a rotation with `w >= 0`): reduced to
/// `[0, tan(π/8)]` with one division, then the Cephes `atanf` polynomial.
#[inline(always)]
fn atan2_pos<L: Lanes>(y: L, x: L) -> L {
    let c = L::splat;
    // atan2(y, x) = π/2 − atan(x / y) when y > x, so the ratio is in [0, 1].
    let swap = x.lt(y);
    let (num, den) = (L::select(swap, x, y), L::select(swap, y, x));
    // above tan(π/8): π/4 + atan((z − 1)/(z + 1)), with z = num / den
    let mid = c(0.414_213_57).mul(den).lt(num);
    let v = L::select(mid, num.sub(den), num).div(L::select(mid, num.add(den), den));
    let z = v.mul(v);
    let p = z.mul_add(c(8.053_744_5e-2), c(-1.387_768_5e-1));
    let p = z.mul_add(p, c(1.997_771_1e-1));
    let p = z.mul_add(p, c(-3.333_295e-1));
    let a = p
        .mul(z)
        .mul_add(v, v)
        .add(L::select(mid, c(core::f32::consts::FRAC_PI_4), L::zero()));
    L::select(swap, c(core::f32::consts::FRAC_PI_2).sub(a), a)
}

/// `a (a* b)^t` on the shortest path, mirroring [`DualQuat::sclerp`](crate::DualQuat::sclerp)
/// step by step (hemisphere flip, dual-norm normalisation, screw `ln` with its series below
/// φ = 0.1, scale by `t`, `exp` with its series, compose), with polynomial `sin`, `cos` and
/// `atan2`.
struct SclerpK<L> {
    t: L,
}

impl<L: Lanes> Kernel<L, 16, 8> for SclerpK<L> {
    #[inline(always)]
    fn apply(&self, x: [L; 16]) -> [L; 8] {
        let c = L::splat;
        let (ar, ad) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let (br, bd) = (Q::from(&x[8..12]), Q::from(&x[12..16]));
        // shortest path: b negated where real·real < 0
        let flip = ar.dot(br).lt(L::zero());
        let (br, bd) = (br.neg_where(flip), bd.neg_where(flip));
        // d = conj(a) * b
        let (cr, cd) = (ar.conj(), ad.conj());
        let dr = cr.mul(br);
        let u = cr.mul(bd);
        let v = cd.mul(br);
        let dd = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        // ln: normalise (dual norm), take w >= 0
        let inv = c(1.0).div(dr.dot(dr).sqrt());
        let k3 = dr.dot(dd).mul(inv).mul(inv).mul(inv);
        let nr = dr.scale(inv);
        let nd = Q {
            x: dr.x.neg_mul_add(k3, dd.x.mul(inv)),
            y: dr.y.neg_mul_add(k3, dd.y.mul(inv)),
            z: dr.z.neg_mul_add(k3, dd.z.mul(inv)),
            w: dr.w.neg_mul_add(k3, dd.w.mul(inv)),
        };
        let negw = nr.w.lt(L::zero());
        let (r, d) = (nr.neg_where(negw), nd.neg_where(negw));
        let s = r.z.mul_add(r.z, r.y.mul_add(r.y, r.x.mul(r.x))).sqrt();
        let phi = atan2_pos(s, r.w);
        let small = phi.lt(c(0.1));
        let uu = phi.mul(phi);
        let k_series = uu
            .mul(uu)
            .mul_add(c(7.0 / 360.0), uu.mul_add(c(1.0 / 6.0), c(1.0)));
        let h_series = uu
            .mul(uu)
            .mul_add(c(2.0 / 63.0), uu.mul_add(c(2.0 / 15.0), c(1.0 / 3.0)));
        let k = L::select(small, k_series, phi.div(s));
        let h = L::select(
            small,
            h_series,
            phi.neg_mul_add(r.w, s).div(s.mul(s).mul(s)),
        );
        // t ln: a = t k rv, b = t (k dv − h dw rv)
        let hd = h.mul(d.w);
        let la = [
            r.x.mul(k).mul(self.t),
            r.y.mul(k).mul(self.t),
            r.z.mul(k).mul(self.t),
        ];
        let lb = [
            r.x.neg_mul_add(hd, d.x.mul(k)).mul(self.t),
            r.y.neg_mul_add(hd, d.y.mul(k)).mul(self.t),
            r.z.neg_mul_add(hd, d.z.mul(k)).mul(self.t),
        ];
        // exp
        let phi2 = la[2]
            .mul_add(la[2], la[1].mul_add(la[1], la[0].mul(la[0])))
            .sqrt();
        let ab = la[2].mul_add(lb[2], la[1].mul_add(lb[1], la[0].mul(lb[0])));
        let (sn, cs) = sin_cos(phi2);
        let small2 = phi2.lt(c(0.1));
        let u2 = phi2.mul(phi2);
        let sinc_series = u2
            .mul(u2)
            .mul_add(c(1.0 / 120.0), u2.neg_mul_add(c(1.0 / 6.0), c(1.0)));
        let g_series = u2
            .mul(u2)
            .neg_mul_add(c(1.0 / 840.0), u2.mul_add(c(1.0 / 30.0), c(-1.0 / 3.0)));
        let sinc = L::select(small2, sinc_series, sn.div(phi2));
        let g = L::select(small2, g_series, phi2.mul_sub(cs, sn).div(u2.mul(phi2)));
        let abg = ab.mul(g);
        let er = Q {
            x: la[0].mul(sinc),
            y: la[1].mul(sinc),
            z: la[2].mul(sinc),
            w: cs,
        };
        let ed = Q {
            x: la[0].mul_add(abg, lb[0].mul(sinc)),
            y: la[1].mul_add(abg, lb[1].mul(sinc)),
            z: la[2].mul_add(abg, lb[2].mul(sinc)),
            w: ab.mul(sinc).neg(),
        };
        // a * e
        let real = ar.mul(er);
        let u = ar.mul(ed);
        let v = ad.mul(er);
        let dual = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        dq_out(real, dual)
    }
}

// ---------------------------------------------------------------------------------------
// Workloads: what the entry points of portable.rs and x86.rs instantiate.
// ---------------------------------------------------------------------------------------

/// One rigid motion (as a 3x4 matrix) applied to points, out of place.
#[inline(always)]
pub(crate) fn points<L: Lanes>(a: &Affine, src: [&[f32]; 3], dst: [&mut [f32]; 3], stream: bool) {
    map(&AffineK::<L>::new(a), src, dst, stream);
}

/// One rigid motion applied to points, in place.
#[inline(always)]
pub(crate) fn points_in_place<L: Lanes>(a: &Affine, cols: [&mut [f32]; 3]) {
    map_in_place(&AffineK::<L>::new(a), cols);
}

/// The rotation of one rigid motion applied to direction vectors, in place.
#[inline(always)]
pub(crate) fn vectors_in_place<L: Lanes>(a: &Affine, cols: [&mut [f32]; 3]) {
    let k = RotateK::<L> {
        m: AffineK::<L>::new(a).m,
    };
    map_in_place(&k, cols);
}

/// One dual quaternion per point, out of place.
#[inline(always)]
pub(crate) fn points_each<L: Lanes>(
    q: [&[f32]; 8],
    p: [&[f32]; 3],
    dst: [&mut [f32]; 3],
    stream: bool,
) {
    let src = [
        q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], p[0], p[1], p[2],
    ];
    map::<L, EachK, 11, 3>(&EachK, src, dst, stream);
}

/// `out[i] = a[i] * b[i]`.
#[inline(always)]
pub(crate) fn compose<L: Lanes>(
    a: [&[f32]; 8],
    b: [&[f32]; 8],
    out: [&mut [f32]; 8],
    stream: bool,
) {
    let mut src = [a[0]; 16];
    src[..8].copy_from_slice(&a);
    src[8..].copy_from_slice(&b);
    map::<L, ComposeK, 16, 8>(&ComposeK, src, out, stream);
}

/// `out[i] = a[i].normalize()`.
#[inline(always)]
pub(crate) fn normalize<L: Lanes>(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    map::<L, NormalizeK, 8, 8>(&NormalizeK, a, out, stream);
}

/// `out[i] = a[i].inverse()`.
#[inline(always)]
pub(crate) fn inverse<L: Lanes>(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    map::<L, InverseK, 8, 8>(&InverseK, a, out, stream);
}

/// `out[i] = a[i].sclerp(b[i], t)`.
#[inline(always)]
pub(crate) fn sclerp<L: Lanes>(
    a: [&[f32]; 8],
    b: [&[f32]; 8],
    t: f32,
    out: [&mut [f32]; 8],
    stream: bool,
) {
    let mut src = [a[0]; 16];
    src[..8].copy_from_slice(&a);
    src[8..].copy_from_slice(&b);
    map::<L, SclerpK<L>, 16, 8>(&SclerpK { t: L::splat(t) }, src, out, stream);
}

/// Points per block of the AoS paths: 3 KiB of stack SoA, L1-sized with the AoS block.
pub(crate) const AOS_BLOCK: usize = 256;

/// A cache-line aligned stack block of one SoA column.
#[repr(C, align(64))]
struct Block([f32; AOS_BLOCK]);

/// AoS points, a vector at a time through [`Lanes::load_xyz`] / [`Lanes::store_xyz`] when
/// those are native shuffles (the last `len % N` points through a zero-padded stack vector);
/// for the other lane types, 256 points at a time through L1-sized stack columns.
#[inline(always)]
fn aos_map<L: Lanes, K: Kernel<L, 3, 3>>(k: &K, src: Option<&[f32]>, dst: &mut [f32]) {
    if L::NATIVE_XYZ {
        let g = 3 * L::N;
        let full = dst.len() / g * g;
        let mut i = 0;
        while i < full {
            let x = match src {
                Some(s) => L::load_xyz(&s[i..i + g]),
                None => L::load_xyz(&dst[i..i + g]),
            };
            L::store_xyz(k.apply(x), &mut dst[i..i + g]);
            i += g;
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
