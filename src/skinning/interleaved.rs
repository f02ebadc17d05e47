//! Skinning an interleaved vertex buffer in place (ozz-animation's `SkinningJob` is the
//! model): byte offsets of each attribute inside a vertex and one byte stride, reading the
//! bind pose and writing the skinned position (and normal) into the same buffer, at the same
//! or other offsets.
//!
//! Provides [`VertexLayout`], [`IndexFormat`], [`WeightFormat`] and
//! [`Engine::skin_lbs_interleaved`] / [`Engine::skin_dqs_interleaved`]. The layout is checked
//! against the buffer before anything is read (every field inside the vertex, the last vertex
//! inside the buffer, with checked arithmetic), then the indices and weights of every vertex
//! (inside the palette; finite, not negative, not all zero) in a pass of their own that reads
//! only them, shared by the team like the skinning, so a failed call writes nothing (one pass
//! that checked as it wrote could not take back what it wrote before the bad vertex).
//!
//! The validation reads a vector of vertices at a time with the backend's record loads
//! ([`SkinLanes::load_words4`](crate::kernel::lanes::SkinLanes::load_words4): one unaligned
//! 16-byte load a vertex and attribute, then a transpose in registers); u8 indices with f32
//! weights (glTF's common case) go through the backend's own check
//! ([`SkinLanes::check_u8_f32`](crate::kernel::lanes::SkinLanes::check_u8_f32), integer
//! compares, one test per 64 vertices), the other formats through shifts and masks in
//! fixed-length lane loops LLVM vectorises; a run of vertices with a failing lane is re-checked
//! one vertex at a time for the error's name.
//!
//! The SIMD backends then skin each part a vector at a time straight from the records
//! ([`drive_src`], the SoA kernels' walk with the vertices staged by the source): positions,
//! normals, the joints' word (word 3 of the normal's or the position's load when the indices
//! follow it) and the weights by the record loads, staged as the kernels' row offsets and
//! weights with no columns in between; the results go back with the strided byte output, or,
//! where the skinned position and normal are 24 consecutive bytes, with one 16-byte and one
//! 8-byte store a vertex. Every vertex goes through the SoA call's operations in its order:
//! the same bits. Near the buffer's end, where a 16-byte read would pass it, the fields are
//! read as stored. The reference backend runs the oracle 256 vertices at a time through stack
//! columns. No SoA copy of the mesh, and no read or write outside `buf`.
//!
//! The layout holds at most 4 influences a vertex (one joints and one weights array);
//! skins of 5 to 8 go through a [`Skin`](super::Skin) ([`Engine::skin_lbs`] and the like).

use super::kernel::{drive_src, Chunk, Out, Pal, VertexSource, Work};
use super::output::{OutputLayout, Strided};
use super::palette::{DqPalette, MatrixPalette};
use crate::error::Error;
use crate::kernel::lanes::{Lanes, Staged, MAX_LANES, SLOTS};
use crate::kernel::Workload;
use crate::par::{Cost, Split};
use crate::Engine;
use core::sync::atomic::{AtomicUsize, Ordering};

/// How joint indices are stored in the vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexFormat {
    /// One byte each.
    U8,
    /// Two bytes each, little-endian.
    U16,
}

/// How weights are stored in the vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightFormat {
    /// `f32`, little-endian.
    F32,
    /// Normalized `u8` (`c / 255`).
    Unorm8,
    /// Normalized `u16` (`c / 65535`), little-endian.
    Unorm16,
}

/// Where each attribute lies in a vertex of an interleaved buffer, in bytes. Floats are
/// little-endian and need no alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexLayout {
    /// Bytes from one vertex to the next.
    pub stride: usize,
    /// Bind-pose position: 3 `f32`.
    pub position: usize,
    /// Bind-pose normal: 3 `f32`, if the vertex has one.
    pub normal: Option<usize>,
    /// Joint indices: `influences` of them.
    pub joints: usize,
    /// Their format.
    pub joint_format: IndexFormat,
    /// Weights: `influences` of them, used as stored.
    pub weights: usize,
    /// Their format.
    pub weight_format: WeightFormat,
    /// Influences per vertex, 1 to 4 (a [`Skin`](super::Skin) takes up to 8).
    pub influences: usize,
    /// Where the skinned position is written: 3 `f32` (may be `position`: overwrite).
    pub out_position: usize,
    /// Where the skinned normal is written, if wanted (needs `normal`).
    pub out_normal: Option<usize>,
}

impl VertexLayout {
    fn check(&self, len: usize, count: usize) -> Result<(), Error> {
        let bad = |m: String| Err(Error::InvalidSkin(format!("interleaved layout: {m}")));
        if !(1..=4).contains(&self.influences) {
            return bad(format!("{} influences (1 to 4)", self.influences));
        }
        if self.out_normal.is_some() && self.normal.is_none() {
            return bad("out_normal without an input normal".into());
        }
        let k = self.influences;
        let fields = [
            Some(("position", self.position, 12)),
            Some(("joints", self.joints, self.index_bytes() * k)),
            Some(("weights", self.weights, self.weight_bytes() * k)),
            Some(("out_position", self.out_position, 12)),
            self.normal.map(|n| ("normal", n, 12)),
            self.out_normal.map(|n| ("out_normal", n, 12)),
        ];
        if let Some(n) = self.out_normal {
            if n < self.out_position.saturating_add(12) && self.out_position < n.saturating_add(12)
            {
                return bad("out_position and out_normal overlap".into());
            }
        }
        let mut end = 0usize;
        for (name, off, size) in fields.into_iter().flatten() {
            match off.checked_add(size) {
                Some(e) if e <= self.stride => end = end.max(e),
                _ => {
                    return bad(format!(
                        "{name} (bytes {off}..{}) does not fit in the stride of {} bytes",
                        off.saturating_add(size),
                        self.stride
                    ))
                }
            }
        }
        if count == 0 {
            return Ok(());
        }
        let needed = (count - 1)
            .checked_mul(self.stride)
            .and_then(|v| v.checked_add(end));
        match needed {
            Some(n) if n <= len => Ok(()),
            _ => bad(format!(
                "{count} vertices of stride {} need {} bytes, the buffer has {len}",
                self.stride,
                needed.map_or("more than usize::MAX".to_string(), |n| n.to_string())
            )),
        }
    }

    fn index_bytes(&self) -> usize {
        match self.joint_format {
            IndexFormat::U8 => 1,
            IndexFormat::U16 => 2,
        }
    }

    fn weight_bytes(&self) -> usize {
        match self.weight_format {
            WeightFormat::F32 => 4,
            WeightFormat::Unorm8 => 1,
            WeightFormat::Unorm16 => 2,
        }
    }

    #[inline]
    fn joint(&self, v: &[u8], s: usize) -> u16 {
        match self.joint_format {
            IndexFormat::U8 => u16::from(v[self.joints + s]),
            IndexFormat::U16 => {
                let o = self.joints + 2 * s;
                u16::from_le_bytes([v[o], v[o + 1]])
            }
        }
    }

    #[inline]
    fn weight(&self, v: &[u8], s: usize) -> f32 {
        match self.weight_format {
            WeightFormat::F32 => {
                let o = self.weights + 4 * s;
                f32::from_le_bytes([v[o], v[o + 1], v[o + 2], v[o + 3]])
            }
            WeightFormat::Unorm8 => f32::from(v[self.weights + s]) / 255.0,
            WeightFormat::Unorm16 => {
                let o = self.weights + 2 * s;
                f32::from(u16::from_le_bytes([v[o], v[o + 1]])) / 65535.0
            }
        }
    }

    /// The layout of the skinned attributes, as the strided output writes them.
    fn output(&self) -> OutputLayout {
        OutputLayout {
            stride: self.stride,
            position: Some(self.out_position),
            normal: self.out_normal,
            tangent: None,
        }
    }
}

/// The indices and weights of vertices `range`, one at a time, as the layout stores them:
/// the first vertex (in order) with an index past the palette, a weight that is negative or
/// not finite, or weights that are all zero, is the error.
fn check_vertices(
    l: &VertexLayout,
    buf: &[u8],
    range: core::ops::Range<usize>,
    palette_len: usize,
) -> Result<(), Error> {
    for i in range {
        let v = &buf[i * l.stride..];
        let mut sum = 0.0f32;
        for s in 0..l.influences {
            let j = usize::from(l.joint(v, s));
            if j >= palette_len {
                return Err(Error::JointOutOfRange {
                    joint: j,
                    palette_len,
                });
            }
            let w = l.weight(v, s);
            if !w.is_finite() || w < 0.0 {
                return Err(Error::BadWeights {
                    vertex: i,
                    reason: if w.is_finite() {
                        "a weight is negative"
                    } else {
                        "a weight is not finite"
                    },
                });
            }
            sum += w;
        }
        if sum < f32::MIN_POSITIVE {
            return Err(Error::BadWeights {
                vertex: i,
                reason: "all weights are zero (or subnormal)",
            });
        }
    }
    Ok(())
}

/// Words 0..4 of the records of `c <= L::N` vertices from byte `at` of `buf`, `stride` apart
/// (`size` bytes of each are the field, inside `buf` by the layout check): the backend's
/// record load when the vector's 16-byte reads stay inside `buf`, else a field at a time
/// (the other bytes and lanes zero).
#[inline(always)]
fn words<L: Lanes>(buf: &[u8], at: usize, stride: usize, c: usize, size: usize) -> [L; 4] {
    let span = (L::N - 1) * stride + 16;
    if c == L::N && buf.len() >= at && buf.len() - at >= span {
        return L::load_words4(&buf[at..], stride);
    }
    let mut w = [[0.0f32; MAX_LANES]; 4];
    for lane in 0..c {
        let o = at + lane * stride;
        let mut r = [0u8; 16];
        r[..size].copy_from_slice(&buf[o..o + size]);
        for (k, col) in w.iter_mut().enumerate() {
            col[lane] = f32::from_bits(u32::from_le_bytes([
                r[4 * k],
                r[4 * k + 1],
                r[4 * k + 2],
                r[4 * k + 3],
            ]));
        }
    }
    [
        L::load(&w[0]),
        L::load(&w[1]),
        L::load(&w[2]),
        L::load(&w[3]),
    ]
}

/// The joints and weights (as `f32`, not yet flushed) of `c` vertices from vertex `first`,
/// slot-major: `idx[s][lane]`, `w[s][lane]` for `s < influences`, lanes past `c` zero.
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn influences<L: Lanes>(
    l: &VertexLayout,
    buf: &[u8],
    first: usize,
    c: usize,
    idx: &mut [[u32; MAX_LANES]; 4],
    w: &mut [[f32; MAX_LANES]; 4],
) {
    let k = l.influences;
    let base = first * l.stride;
    let mut raw = [[0.0f32; MAX_LANES]; 4];
    let jw = words::<L>(buf, base + l.joints, l.stride, c, l.index_bytes() * k);
    for (d, v) in raw.iter_mut().zip(jw) {
        v.store(d);
    }
    // Fixed-length loops over a vector's lanes: LLVM turns them into vector shifts and masks.
    match l.joint_format {
        IndexFormat::U8 => {
            for s in 0..k {
                for lane in 0..L::N {
                    idx[s][lane] = (raw[0][lane].to_bits() >> (8 * s)) & 0xff;
                }
            }
        }
        IndexFormat::U16 => {
            for s in 0..k {
                for lane in 0..L::N {
                    idx[s][lane] = (raw[s / 2][lane].to_bits() >> (16 * (s % 2))) & 0xffff;
                }
            }
        }
    }
    let ww = words::<L>(buf, base + l.weights, l.stride, c, l.weight_bytes() * k);
    for (d, v) in raw.iter_mut().zip(ww) {
        v.store(d);
    }
    match l.weight_format {
        WeightFormat::F32 => {
            for s in 0..k {
                w[s][..L::N].copy_from_slice(&raw[s][..L::N]);
            }
        }
        WeightFormat::Unorm8 => {
            for s in 0..k {
                for lane in 0..L::N {
                    let q = (raw[0][lane].to_bits() >> (8 * s)) & 0xff;
                    w[s][lane] = q as f32 / 255.0;
                }
            }
        }
        WeightFormat::Unorm16 => {
            for s in 0..k {
                for lane in 0..L::N {
                    let q = (raw[s / 2][lane].to_bits() >> (16 * (s % 2))) & 0xffff;
                    w[s][lane] = q as f32 / 65535.0;
                }
            }
        }
    }
}

/// Vertices `stride` bytes apart, split at a vertex index.
struct Verts<'a> {
    buf: &'a mut [u8],
    stride: usize,
    n: usize,
}

impl Split for Verts<'_> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mid = mid.min(self.n);
        let at = mid.saturating_mul(self.stride).min(self.buf.len());
        let (a, b) = self.buf.split_at_mut(at);
        let stride = self.stride;
        (
            Verts {
                buf: a,
                stride,
                n: mid,
            },
            Verts {
                buf: b,
                stride,
                n: self.n - mid,
            },
        )
    }
}

const BLOCK: usize = 256;

impl Engine {
    /// [`skin_lbs`](Self::skin_lbs) over `count` vertices of an interleaved buffer, in place:
    /// see [`VertexLayout`]. Errors ([`Error::InvalidSkin`], [`Error::JointOutOfRange`],
    /// [`Error::BadWeights`]) come before anything is written.
    ///
    /// ```
    /// use dualquat::skinning::{IndexFormat, MatrixPalette, VertexLayout, WeightFormat};
    /// use dualquat::Engine;
    /// use glam::{Affine3A, Vec3};
    /// // position (12 bytes), joints u8 x 1, pad, weight f32 x 1: 20 bytes a vertex
    /// let mut buf = vec![0u8; 20];
    /// buf[0..4].copy_from_slice(&1.0f32.to_le_bytes());
    /// buf[16..20].copy_from_slice(&1.0f32.to_le_bytes());
    /// let layout = VertexLayout {
    ///     stride: 20, position: 0, normal: None, joints: 12, joint_format: IndexFormat::U8,
    ///     weights: 16, weight_format: WeightFormat::F32, influences: 1,
    ///     out_position: 0, out_normal: None,
    /// };
    /// let pal = MatrixPalette::from_affines(&[Affine3A::from_translation(Vec3::Y)]);
    /// Engine::new().skin_lbs_interleaved(&mut buf, &layout, 1, &pal)?;
    /// assert_eq!(f32::from_le_bytes(buf[4..8].try_into().unwrap()), 1.0);
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn skin_lbs_interleaved(
        &self,
        buf: &mut [u8],
        layout: &VertexLayout,
        count: usize,
        palette: &MatrixPalette,
    ) -> Result<(), Error> {
        self.skin_interleaved(buf, layout, count, Pal::Lbs(palette), palette.len())
    }

    /// [`skin_dqs`](Self::skin_dqs) over an interleaved buffer, in place; as
    /// [`skin_lbs_interleaved`](Self::skin_lbs_interleaved).
    pub fn skin_dqs_interleaved(
        &self,
        buf: &mut [u8],
        layout: &VertexLayout,
        count: usize,
        palette: &DqPalette,
    ) -> Result<(), Error> {
        self.skin_interleaved(buf, layout, count, Pal::dqs(palette), palette.len())
    }

    fn skin_interleaved(
        &self,
        buf: &mut [u8],
        l: &VertexLayout,
        count: usize,
        pal: Pal<'_>,
        palette_len: usize,
    ) -> Result<(), Error> {
        l.check(buf.len(), count)?;
        if count == 0 {
            return Ok(());
        }
        // Every vertex's indices and weights, before anything is written: one pass that
        // reads only the indices and weights, shared by the team like the skinning (each
        // part notes its first failing vertex; the first of all is the error).
        let bad = AtomicUsize::new(usize::MAX);
        let recs = Recs {
            buf,
            stride: l.stride,
            n: count,
            first: 0,
        };
        let check_cost = Cost {
            bytes: (l.index_bytes() + l.weight_bytes()).saturating_mul(l.influences) as u32,
            ns: 0.5,
        };
        self.run(recs, count, check_cost, |r: Recs<'_>| Check {
            l,
            r,
            palette_len,
            bad: &bad,
        });
        let first = bad.load(Ordering::Relaxed);
        if first < count {
            check_vertices(l, buf, first..first + 1, palette_len)?;
            // (Not reached: the vertex noted fails that check.)
            check_vertices(l, buf, 0..count, palette_len)?;
        }
        let l = *l;
        let verts = Verts {
            buf,
            stride: l.stride,
            n: count,
        };
        let cost = Cost {
            bytes: (2 * l.stride).min(u32::MAX as usize) as u32,
            ns: 4.0,
        };
        self.run(verts, count, cost, |v: Verts<'_>| Blocks { pal, l, v });
        Ok(())
    }
}

/// Vertices `first..first + n` of an interleaved buffer, `buf` from vertex `first` on, split
/// at a vertex index (read only: the validation pass).
struct Recs<'a> {
    buf: &'a [u8],
    stride: usize,
    n: usize,
    first: usize,
}

impl Split for Recs<'_> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mid = mid.min(self.n);
        let at = mid.saturating_mul(self.stride).min(self.buf.len());
        let (a, b) = self.buf.split_at(at);
        (
            Recs {
                buf: a,
                stride: self.stride,
                n: mid,
                first: self.first,
            },
            Recs {
                buf: b,
                stride: self.stride,
                n: self.n - mid,
                first: self.first + mid,
            },
        )
    }
}

/// The validation pass over one part: its first vertex that [`check_vertices`] refuses, if
/// any, noted in `bad` (the smallest index any part notes).
struct Check<'a> {
    l: &'a VertexLayout,
    r: Recs<'a>,
    palette_len: usize,
    bad: &'a AtomicUsize,
}

impl Workload for Check<'_> {
    fn reference(self) {
        if let Some(v) = first_bad_in(self.l, self.r.buf, 0..self.r.n, self.palette_len) {
            self.bad.fetch_min(self.r.first + v, Ordering::Relaxed);
        }
    }
    #[inline(always)]
    fn simd<L: Lanes>(self) {
        if let Some(v) = first_bad::<L>(self.l, self.r.buf, self.r.n, self.palette_len) {
            self.bad.fetch_min(self.r.first + v, Ordering::Relaxed);
        }
    }
}

/// The first vertex of `range` that [`check_vertices`] refuses.
fn first_bad_in(
    l: &VertexLayout,
    buf: &[u8],
    range: core::ops::Range<usize>,
    palette_len: usize,
) -> Option<usize> {
    range
        .into_iter()
        .find(|&i| check_vertices(l, buf, i..i + 1, palette_len).is_err())
}

/// Vertices a [`first_bad`] flag covers: a failing flag is re-checked vertex by vertex.
const CHECK_RUN: usize = 64;

/// [`first_bad_in`] over the `n` vertices of `buf`, a vector at a time: only the indices'
/// and weights' words are read (the backend's record loads), and tested as integers in
/// fixed-length lane loops LLVM vectorises. Per lane: every index below the palette; every
/// f32 weight's bits those of a finite number not below 0 (`0..=f32::MAX`, or -0); and one
/// weight normal (an exponent field not 0: then the sum in any order is at least
/// `f32::MIN_POSITIVE`; unorm weights: one not 0). That is stricter than the rules only for
/// weights all subnormal that still add up to `f32::MIN_POSITIVE`: the flags of
/// [`CHECK_RUN`] vertices are or-ed, and a run with one set is handed to [`first_bad_in`],
/// which decides by the rules (so the answer is theirs).
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn first_bad<L: Lanes>(
    l: &VertexLayout,
    buf: &[u8],
    n: usize,
    palette_len: usize,
) -> Option<usize> {
    let k = l.influences;
    let limit = u32::try_from(palette_len).unwrap_or(u32::MAX);
    let st = l.stride;
    let (jsize, wsize) = (l.index_bytes() * k, l.weight_bytes() * k);
    // The bits of the unorm weights' words that hold the `k` slots.
    let keep = |bits: usize| {
        if bits >= 32 {
            u32::MAX
        } else {
            (1u32 << bits) - 1
        }
    };
    let (km0, km1) = match l.weight_format {
        WeightFormat::Unorm8 => (keep(8 * k), 0),
        WeightFormat::Unorm16 => (keep(16 * k), keep((16 * k).saturating_sub(32))),
        WeightFormat::F32 => (0, 0),
    };
    // The backend's check of u8 indices and f32 weights first (the records it passes need
    // no more), then the rest here.
    let done = match (l.joint_format, l.weight_format) {
        (IndexFormat::U8, WeightFormat::F32) => {
            L::check_u8_f32(buf, st, n, l.joints, l.weights, k, palette_len).min(n)
        }
        _ => 0,
    };
    let mut raw = [[0.0f32; MAX_LANES]; 4];
    let mut start = done;
    while start < n {
        let end = (start + CHECK_RUN).min(n);
        let mut bad = [0u32; MAX_LANES];
        let mut i = start;
        while i < end {
            let c = (end - i).min(L::N);
            let base = i * st;
            let jw = words::<L>(buf, base + l.joints, st, c, jsize);
            jw[0].store(&mut raw[0]);
            jw[1].store(&mut raw[1]);
            for s in 0..k {
                let (w, shift, mask) = match l.joint_format {
                    IndexFormat::U8 => (0, 8 * s, 0xff),
                    IndexFormat::U16 => (s / 2, 16 * (s % 2), 0xffff),
                };
                for lane in 0..L::N {
                    let j = (raw[w][lane].to_bits() >> shift) & mask;
                    bad[lane] |= u32::from(j >= limit);
                }
            }
            let ww = words::<L>(buf, base + l.weights, st, c, wsize);
            let mut any = [0u32; MAX_LANES];
            match l.weight_format {
                WeightFormat::F32 => {
                    for s in 0..k {
                        ww[s].store(&mut raw[s]);
                    }
                    for s in 0..k {
                        for lane in 0..L::N {
                            let x = raw[s][lane].to_bits();
                            bad[lane] |= u32::from((x > 0x7f7f_ffff) & (x != 0x8000_0000));
                            any[lane] |= x & 0x7f80_0000;
                        }
                    }
                }
                WeightFormat::Unorm8 | WeightFormat::Unorm16 => {
                    ww[0].store(&mut raw[0]);
                    ww[1].store(&mut raw[1]);
                    for lane in 0..L::N {
                        any[lane] = (raw[0][lane].to_bits() & km0) | (raw[1][lane].to_bits() & km1);
                    }
                }
            }
            for lane in 0..L::N {
                bad[lane] |= u32::from((any[lane] == 0) & (lane < c));
            }
            i += c;
        }
        let mut flagged = 0;
        for lane in 0..L::N {
            flagged |= bad[lane];
        }
        if flagged != 0 {
            if let Some(v) = first_bad_in(l, buf, start..end, palette_len) {
                return Some(v);
            }
        }
        start = end;
    }
    None
}

/// One part of an interleaved call: its vertices. The SIMD backends skin them a vector at a
/// time straight from the records ([`InPlace`], [`drive_src`]: the whole part in one
/// `#[target_feature]` function a kernel); the reference `BLOCK` at a time through stack
/// columns and the oracle ([`blocks`]).
struct Blocks<'a> {
    pal: Pal<'a>,
    l: VertexLayout,
    v: Verts<'a>,
}

/// What a block's kernel call reads: its stack columns, and the buffer it writes.
type BlockWork<'a> = Work<'a, u32, f32, Strided<&'a mut [u8]>>;

/// How [`blocks`] runs one block (the oracle; a trait, so the block loop stays generic).
trait RunBlock {
    fn run(w: BlockWork<'_>);
}

/// The oracle.
struct Oracle;

impl RunBlock for Oracle {
    #[inline(always)]
    fn run(w: BlockWork<'_>) {
        w.reference();
    }
}

impl Workload for Blocks<'_> {
    fn reference(self) {
        blocks::<glam::Vec4, Oracle>(self.pal, &self.l, self.v.buf, self.v.n);
    }
    #[inline(always)]
    fn simd<L: Lanes>(self) {
        let Blocks { pal, l, v } = self;
        let mut io = InPlace::new(l, v.buf, v.n);
        drive_src::<L, InPlace<'_>>(pal, l.influences, &mut io);
    }
}

/// The vertices of a part as the SIMD kernels read and write them: the records themselves
/// (a vector's fields by the backend's record loads, its results by the strided byte output,
/// or, where the skinned position and normal are 24 consecutive bytes, by one 16-byte and one
/// 8-byte store a record).
struct InPlace<'a> {
    out: Strided<&'a mut [u8]>,
    l: VertexLayout,
    /// Bytes of a vertex's joint indices.
    jbytes: usize,
    /// The joints' word is word 3 of the position's (`joints == position + 12`) or of the
    /// normal's (`joints == normal + 12`, the normal read): no load of its own.
    j_after_pos: bool,
    j_after_nrm: bool,
    /// `out_normal == out_position + 12`.
    out6: bool,
    /// The leading vertices whose 16-byte reads of every field stay inside the buffer: a
    /// vector of them is read by the record loads with no further test.
    fit: usize,
    /// The largest field offset plus 16: the bytes a vector's reads span past its first
    /// record's last one (0 where `fit` is 0).
    reach: usize,
}

impl<'a> InPlace<'a> {
    fn new(l: VertexLayout, buf: &'a mut [u8], n: usize) -> Self {
        let jbytes = l.index_bytes() * l.influences;
        let one_word = jbytes <= 4;
        let reach = [Some(l.position), l.normal, Some(l.joints), Some(l.weights)]
            .into_iter()
            .flatten()
            .max()
            .and_then(|o| o.checked_add(16));
        let (fit, reach) = match reach.and_then(|r| Some((r, buf.len().checked_sub(r)?))) {
            Some((r, room)) if l.stride > 0 => ((room / l.stride).saturating_add(1).min(n), r),
            _ => (0, 0),
        };
        InPlace {
            out: Strided {
                buf,
                l: l.output(),
                n,
            },
            l,
            jbytes,
            j_after_pos: one_word && l.position.checked_add(12) == Some(l.joints),
            j_after_nrm: one_word
                && l.out_normal.is_some()
                && l.normal.and_then(|o| o.checked_add(12)) == Some(l.joints),
            out6: l.out_normal == l.out_position.checked_add(12),
            fit,
            reach,
        }
    }
}

impl InPlace<'_> {
    /// The bytes the record loads of vertices `i..i + m` read (each field's 16 bytes a
    /// record), when they are a whole vector below `fit`: `base = i * stride` on, as long as
    /// every such vector's (so the record loads' own bounds checks are the same every
    /// vector, and leave the loop); `None` otherwise.
    #[inline(always)]
    fn records<L: Lanes>(&self, i: usize, m: usize) -> Option<&[u8]> {
        if m == L::N && i + L::N <= self.fit {
            // Vertex `i + N - 1 < fit` reads up to byte `(i + N - 1) * stride + reach`, at
            // most the buffer's length (`fit`): no sum here overflows.
            let (base, stride) = (i * self.l.stride, self.l.stride);
            Some(&self.out.buf[base..base + (L::N - 1) * stride + self.reach])
        } else {
            None
        }
    }
}

/// Words 0..4 of the records of vertices `i..i + m` from field offset `off` (`size` bytes of
/// the field, inside each record by the layout check): from `rec` (the vector's
/// [`InPlace::records`]) by the backend's record load, else as [`words`] from `buf`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn field_words<L: Lanes>(
    rec: Option<&[u8]>,
    buf: &[u8],
    i: usize,
    m: usize,
    stride: usize,
    off: usize,
    size: usize,
) -> [L; 4] {
    match rec {
        Some(r) => L::load_words4(&r[off..], stride),
        None => words::<L>(buf, i * stride + off, stride, m, size),
    }
}

impl Split for InPlace<'_> {
    fn split_at(self, mid: usize) -> (Self, Self) {
        let InPlace {
            out,
            l,
            jbytes,
            j_after_pos,
            j_after_nrm,
            out6,
            fit: _,
            reach: _,
        } = self;
        let (a, b) = out.split_at(mid);
        let part = |out| InPlace {
            out,
            l,
            jbytes,
            j_after_pos,
            j_after_nrm,
            out6,
            fit: 0,
            reach: 0,
        };
        // (A part's reach is not worked out again: 0 reads every vector through the checked
        // path. The calls split the `Verts`, never an `InPlace`.)
        (part(a), part(b))
    }
}

impl Out for InPlace<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.out.len()
    }
    #[inline(always)]
    fn normals(&self) -> bool {
        self.out.normals()
    }
    #[inline(always)]
    fn tangents(&self) -> bool {
        false
    }
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]) {
        let at = i * self.l.stride + self.l.out_position;
        if self.out6 && end - i == L::N && at < self.out.buf.len() {
            L::store_words6(p, n, &mut self.out.buf[at..], self.l.stride, L::N);
        } else {
            self.out.put::<L>(i, end, p, n, t);
        }
    }
    fn put_one(&mut self, i: usize, p: glam::Vec3, n: Option<glam::Vec3>, t: Option<[f32; 4]>) {
        self.out.put_one(i, p, n, t);
    }
    super::kernel::cursor_is_self!();
}

/// What [`InPlace::stage`](VertexSource::stage) reads besides the records.
#[derive(Clone, Copy)]
struct Plan {
    l: VertexLayout,
    jbytes: usize,
    j_after_pos: bool,
    j_after_nrm: bool,
}

impl VertexSource for InPlace<'_> {
    type Plan = Plan;
    #[inline(always)]
    fn plan(&self) -> Plan {
        Plan {
            l: self.l,
            jbytes: self.jbytes,
            j_after_pos: self.j_after_pos,
            j_after_nrm: self.j_after_nrm,
        }
    }
    #[allow(
        clippy::needless_range_loop,
        reason = "slot- and lane-indexed parallel arrays"
    )]
    #[inline(always)]
    fn stage<L: Lanes, const K: usize>(
        &self,
        plan: &Plan,
        i: usize,
        m: usize,
        k: usize,
        nrm: bool,
        st: &mut Staged,
    ) -> ([L; 3], [L; 3]) {
        // Slot loops over the kernel's `K` (constant: unrolled, constant shifts), `s < k`
        // the slots used (at most 4: the layout's).
        let k = k.min(4);
        let l = &plan.l;
        let jb = plan.jbytes;
        let (rec, buf, stride) = (self.records::<L>(i, m), &self.out.buf[..], l.stride);
        let psize = if plan.j_after_pos { 12 + jb } else { 12 };
        let pw = field_words::<L>(rec, buf, i, m, stride, l.position, psize);
        let mut jw = [pw[3], L::zero()];
        let mut nv = [L::zero(); 3];
        if let (true, Some(o)) = (nrm, l.normal) {
            let nsize = if plan.j_after_nrm { 12 + jb } else { 12 };
            let q = field_words::<L>(rec, buf, i, m, stride, o, nsize);
            nv = [q[0], q[1], q[2]];
            if plan.j_after_nrm {
                jw[0] = q[3];
            }
        }
        if !plan.j_after_pos && !plan.j_after_nrm {
            let q = field_words::<L>(rec, buf, i, m, stride, l.joints, jb);
            jw = [q[0], q[1]];
        }
        match l.joint_format {
            IndexFormat::U8 => {
                for s in 0..K.min(4) {
                    if s < k {
                        L::stage_offsets_word(st, s, jw[0], 8 * s as u32, 0xff);
                    }
                }
            }
            IndexFormat::U16 => {
                for s in 0..K.min(4) {
                    if s < k {
                        let shift = 16 * (s % 2) as u32;
                        L::stage_offsets_word(st, s, jw[s / 2], shift, 0xffff);
                    }
                }
            }
        }
        let mut raw = [[0.0f32; MAX_LANES]; 2];
        let ww = field_words::<L>(rec, buf, i, m, stride, l.weights, l.weight_bytes() * k);
        match l.weight_format {
            WeightFormat::F32 => {
                // Weights below `f32::MIN_POSITIVE` as 0, as a `Skin` stores them (they are
                // not negative: checked).
                for s in 0..K.min(4) {
                    if s < k {
                        ww[s].flush_tiny().store(&mut st.ws[s]);
                    }
                }
            }
            WeightFormat::Unorm8 => {
                ww[0].store(&mut raw[0]);
                for s in 0..k {
                    for lane in 0..L::N {
                        let q = (raw[0][lane].to_bits() >> (8 * s)) & 0xff;
                        st.ws[s][lane] = q as f32 / 255.0;
                    }
                }
            }
            WeightFormat::Unorm16 => {
                ww[0].store(&mut raw[0]);
                ww[1].store(&mut raw[1]);
                for s in 0..k {
                    for lane in 0..L::N {
                        let q = (raw[s / 2][lane].to_bits() >> (16 * (s % 2))) & 0xffff;
                        st.ws[s][lane] = q as f32 / 65535.0;
                    }
                }
            }
        }
        ([pw[0], pw[1], pw[2]], nv)
    }
}

/// A block's stack columns.
struct Cols {
    pos: [[f32; BLOCK]; 3],
    nrm: [[f32; BLOCK]; 3],
    idx: [[u32; BLOCK]; 4],
    w: [[f32; BLOCK]; 4],
}

/// Skins the `n` vertices of `buf` (the last one may end before the stride), `BLOCK` at a
/// time: each block's attributes read a vector at a time by `G`'s record loads into stack
/// columns, skinned by `R` and written back into `buf` by the strided output.
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn blocks<G: Lanes, R: RunBlock>(pal: Pal<'_>, l: &VertexLayout, buf: &mut [u8], n: usize) {
    let has_n = l.out_normal.is_some();
    let k = l.influences;
    let st = l.stride;
    let out = l.output();
    // Made once a part (not a block): the columns of a block only ever hold its vertices.
    let mut c = Cols {
        pos: [[0.0; BLOCK]; 3],
        nrm: [[0.0; BLOCK]; 3],
        idx: [[0; BLOCK]; 4],
        w: [[0.0; BLOCK]; 4],
    };
    let (mut idx, mut w) = ([[0u32; MAX_LANES]; 4], [[0.0f32; MAX_LANES]; 4]);
    let mut start = 0;
    while start < n {
        let m = (n - start).min(BLOCK);
        let mut i = 0;
        while i < m {
            let cnt = (m - i).min(G::N);
            let v = start + i;
            let p = words::<G>(buf, v * st + l.position, st, cnt, 12);
            for a in 0..3 {
                p[a].store(&mut c.pos[a][i..]);
            }
            if let (true, Some(o)) = (has_n, l.normal) {
                let q = words::<G>(buf, v * st + o, st, cnt, 12);
                for a in 0..3 {
                    q[a].store(&mut c.nrm[a][i..]);
                }
            }
            influences::<G>(l, buf, v, cnt, &mut idx, &mut w);
            // Whole vectors into the columns (a block is a multiple of the lanes); weights
            // below `f32::MIN_POSITIVE` stored as 0, as a `Skin` stores them (they are not
            // negative: checked), by a select, not a branch a lane.
            let tiny = G::splat(f32::MIN_POSITIVE);
            for s in 0..k {
                c.idx[s][i..i + G::N].copy_from_slice(&idx[s][..G::N]);
                let x = G::load(&w[s]);
                G::select(x.lt(tiny), G::zero(), x).store(&mut c.w[s][i..]);
            }
            i += cnt;
        }
        // Slots past `k` repeat the last used one and are not read (explicit arrays, no
        // closures: all of this inlines into the backend's function).
        let mut si = [&c.idx[0][..m]; SLOTS];
        let mut sw = [&c.w[0][..m]; SLOTS];
        for s in 0..SLOTS {
            si[s] = &c.idx[s.min(k - 1)][..m];
            sw[s] = &c.w[s.min(k - 1)][..m];
        }
        let at = start * st;
        let chunk = Chunk {
            pos: [&c.pos[0][..m], &c.pos[1][..m], &c.pos[2][..m]],
            nrm: if has_n {
                Some([&c.nrm[0][..m], &c.nrm[1][..m], &c.nrm[2][..m]])
            } else {
                None
            },
            idx: si,
            w: sw,
            tan: None,
            out: Strided {
                buf: &mut buf[at..],
                l: out,
                n: m,
            },
        };
        R::run(Work { pal, k, chunk });
        start += m;
    }
}
