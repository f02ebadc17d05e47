//! LBS and DQS written once, generic over [`Lanes`], and their dispatch.
//!
//! Provides: [`Chunk`] (the columns of one piece of a skinning call, [`Split`] for
//! `par::for_each`), [`Work`] (the [`Workload`]: the reference per vertex through the algebra
//! types, the SIMD backends through [`drive`]), the driver [`drive`] / `walk` (full vectors,
//! then one masked tail whose padding lanes carry weight 1 on joint 0, so no lane computes on
//! garbage or denormals), the two ways to the blended fields ([`blend_columns`] by register
//! lookup, or rows and a transpose) and the per-vector math [`lbs_vector`] / [`dqs_vector`].
//!
//! Every vertex goes through the same operations wherever it lands (full vector, tail, any
//! chunk), so parallel output is bit-identical to serial output.

use super::palette::COHERENT_MIN_DOT;
use super::palette::{DqPalette, MatrixPalette};
use super::reference::{self, Influences};
use crate::kernel::lanes::{
    Columns, Lanes, Row, SignTable, SkinKernel, Staged, COLUMN_JOINTS, MAX_LANES, ROW, SIGN_JOINTS,
    SLOTS,
};
use crate::kernel::Workload;
use crate::par::Split;
use glam::Vec3;

/// A joint index type of a skin (u8 or u16).
pub(crate) trait JointIndex: Copy + Into<u32> + Send + Sync {}
impl JointIndex for u8 {}
impl JointIndex for u16 {}
/// The interleaved path's stack columns (indices already checked against the palette).
impl JointIndex for u32 {}

/// A weight type of a skin (f32, unorm8, unorm16), read as `f32` lanes.
pub(crate) trait WeightElem: Copy + Send + Sync {
    /// The weight as `f32` (`c / 255`, `c / 65535` for the unorm types).
    fn to_f32(self) -> f32;
    /// `dst[l] = src[l].to_f32()` for the `dst.len() <= src.len()` lanes (one vector copy for
    /// `f32`, which LLVM does not make of the loop).
    #[inline(always)]
    fn to_f32s(src: &[Self], dst: &mut [f32]) {
        for (d, &x) in dst.iter_mut().zip(src) {
            *d = x.to_f32();
        }
    }
}
impl WeightElem for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    #[inline(always)]
    fn to_f32s(src: &[Self], dst: &mut [f32]) {
        dst.copy_from_slice(&src[..dst.len()]);
    }
}
impl WeightElem for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self) / 255.0
    }
}
impl WeightElem for u16 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self) / 65535.0
    }
}

/// The columns of one piece of a skinning call: bind-pose positions (and normals, tangents),
/// the influence columns ([`SLOTS`] entries; slots past `k` repeat slot 0 and are not read), and
/// where the results go (`out`). All columns have `out.len()` elements.
pub(crate) struct Chunk<'a, I, W, O> {
    pub pos: [&'a [f32]; 3],
    pub nrm: Option<[&'a [f32]; 3]>,
    /// Tangents `x, y, z, w` (`w`, the handedness, is copied).
    pub tan: Option<[&'a [f32]; 4]>,
    pub idx: [&'a [I]; SLOTS],
    pub w: [&'a [W]; SLOTS],
    pub out: O,
}

/// Where a skinning kernel writes: SoA columns ([`Soa`]) or a caller's vertex buffer
/// (`output.rs`). Every method is `#[inline(always)]` in every impl: they run inside the
/// backend's `#[target_feature]` function.
pub(crate) trait Out: Split {
    /// Vertices.
    fn len(&self) -> usize;
    /// Whether skinned normals are written.
    fn normals(&self) -> bool;
    /// Whether skinned tangents are written.
    fn tangents(&self) -> bool;
    /// Vertices `i..end` (one vector, `end - i <= L::N` lanes) of the results: positions,
    /// normals (when [`normals`](Self::normals)), tangents `x, y, z, w` (when
    /// [`tangents`](Self::tangents)).
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]);
    /// Vertex `i` of the results, from the oracle.
    fn put_one(&mut self, i: usize, p: Vec3, n: Option<Vec3>, t: Option<[f32; 4]>);
    /// What a kernel's loop over vertices `0..n` (`n <= len()`) writes through: for SoA
    /// columns, the columns cut to exactly `n` as locals (so a vector's `i..end`, `end <= n`,
    /// needs no bounds test of its own, and the columns are not reloaded through `self`
    /// every vector); for the other outputs, `self`.
    type Cursor<'b>: Put
    where
        Self: 'b;
    /// The [`Cursor`](Self::Cursor) over vertices `0..n`.
    fn cursor(&mut self, n: usize) -> Self::Cursor<'_>;
}

/// [`Out::Cursor`] and [`Out::cursor`] for an output that is its own cursor (every output
/// but SoA columns).
macro_rules! cursor_is_self {
    () => {
        type Cursor<'b>
            = &'b mut Self
        where
            Self: 'b;
        #[inline(always)]
        fn cursor(&mut self, _n: usize) -> &mut Self {
            self
        }
    };
}
pub(crate) use cursor_is_self;

/// One vector's results into an output ([`Out::put`]), through its [`Out::Cursor`].
pub(crate) trait Put {
    /// As [`Out::put`].
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]);
}

impl<T: Out> Put for &mut T {
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]) {
        T::put::<L>(self, i, end, p, n, t);
    }
}

/// [`Soa`]'s [`Out::Cursor`]: its columns cut to the loop's vertices.
pub(crate) struct SoaCursor<'b> {
    pos: [&'b mut [f32]; 3],
    nrm: Option<[&'b mut [f32]; 3]>,
}

impl Put for SoaCursor<'_> {
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], _t: [L; 4]) {
        store_out(&mut self.pos, p, i, end);
        if let Some(o) = self.nrm.as_mut() {
            store_out(o, n, i, end);
        }
    }
}

/// SoA output columns: positions and, optionally, normals.
pub(crate) struct Soa<'a> {
    pub pos: [&'a mut [f32]; 3],
    pub nrm: Option<[&'a mut [f32]; 3]>,
}

impl Split for Soa<'_> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (p0, p1) = self.pos.split_at(mid);
        let (n0, n1) = match self.nrm {
            Some(n) => {
                let (a, b) = n.split_at(mid);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        (Soa { pos: p0, nrm: n0 }, Soa { pos: p1, nrm: n1 })
    }
}

impl Out for Soa<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.pos[0].len()
    }
    #[inline(always)]
    fn normals(&self) -> bool {
        self.nrm.is_some()
    }
    #[inline(always)]
    fn tangents(&self) -> bool {
        false
    }
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]) {
        let len = self.len();
        self.cursor(len).put::<L>(i, end, p, n, t);
    }
    fn put_one(&mut self, i: usize, p: Vec3, n: Option<Vec3>, _t: Option<[f32; 4]>) {
        for c in 0..3 {
            self.pos[c][i] = p[c];
        }
        if let (Some(o), Some(n)) = (self.nrm.as_mut(), n) {
            for c in 0..3 {
                o[c][i] = n[c];
            }
        }
    }
    type Cursor<'b>
        = SoaCursor<'b>
    where
        Self: 'b;
    #[inline(always)]
    fn cursor(&mut self, n: usize) -> SoaCursor<'_> {
        let [a, b, c] = &mut self.pos;
        SoaCursor {
            pos: [&mut a[..n], &mut b[..n], &mut c[..n]],
            nrm: self
                .nrm
                .as_mut()
                .map(|[a, b, c]| [&mut a[..n], &mut b[..n], &mut c[..n]]),
        }
    }
}

impl<T: Sync> Split for Slice<'_, T> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at(mid);
        (Slice(a), Slice(b))
    }
}

/// A slice of any `Sync` element type, splittable.
pub(crate) struct Slice<'a, T>(pub &'a [T]);

impl<'a, I: Sync, W: Sync, O: Out> Split for Chunk<'a, I, W, O> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (p0, p1) = self.pos.split_at(mid);
        let (n0, n1) = match self.nrm {
            Some(n) => {
                let (a, b) = n.split_at(mid);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        let (t0, t1) = match self.tan {
            Some(n) => {
                let (a, b) = n.split_at(mid);
                (Some(a), Some(b))
            }
            None => (None, None),
        };
        let (i0, i1) = self.idx.map(|s| Slice(s)).split_at(mid);
        let (w0, w1) = self.w.map(|s| Slice(s)).split_at(mid);
        let (o0, o1) = self.out.split_at(mid);
        (
            Chunk {
                pos: p0,
                nrm: n0,
                tan: t0,
                idx: i0.map(|s| s.0),
                w: w0.map(|s| s.0),
                out: o0,
            },
            Chunk {
                pos: p1,
                nrm: n1,
                tan: t1,
                idx: i1.map(|s| s.0),
                w: w1.map(|s| s.0),
                out: o1,
            },
        )
    }
}

/// The palette a kernel reads: its SIMD table, its rows and how to treat it.
#[derive(Clone, Copy)]
pub(crate) enum Pal<'a> {
    Lbs(&'a MatrixPalette),
    /// A DQ palette (its joints for the oracle) and the table the SIMD kernels read.
    Dqs(&'a DqPalette, DqTable<'a>),
}

/// The table a DQS kernel reads: the palette's own rows (and columns), or a copy with some
/// joints negated ([`with_dq_table`]), and whether the kernel aligns signs per vertex.
#[derive(Clone, Copy)]
pub(crate) struct DqTable<'a> {
    pub rows: &'a [Row],
    pub cols: Option<&'a Columns>,
    pub signed: bool,
}

impl<'a> Pal<'a> {
    /// The palette's own table; signs aligned per vertex unless the palette is coherent.
    pub(crate) fn dqs(p: &'a DqPalette) -> Self {
        Pal::Dqs(
            p,
            DqTable {
                rows: &p.table,
                cols: p.cols.as_deref(),
                signed: !p.coherent,
            },
        )
    }
}

/// Palettes of up to this many joints may be negated joint by joint into a stack copy for a
/// skin ([`with_dq_table`]); larger ones only skip the alignment when no joint needs it.
pub(crate) const FLIP_JOINTS: usize = 256;

/// Calls `f` with the DQ palette `p` as the kernels should read it for `skin`.
///
/// Kavan's alignment negates an influence of a vertex where its real part has a negative dot
/// with the pivot's. Only joints that share a vertex (non-zero weights) ever meet, so what
/// matters is the graph of the skin's joint pairs ([`JointPairs`](super::skin::JointPairs)):
/// when each joint can be given a sign `σⱼ` such that every pair's `σₐ σᵦ real(qₐ)·real(qᵦ)`
/// is above [`COHERENT_MIN_DOT`] (signs propagated along the pairs'
/// spanning forest, then every pair checked), the alignment would negate exactly the
/// influences whose `σ` differs from the pivot's. Blending the table with those joints
/// negated (`σⱼ qⱼ`) then gives `σ_pivot` times the aligned blend, bit for bit (negation is
/// exact), and the DQS output is even in the blend (a rotation matrix and a translation of
/// quadratic terms over `|b|²`): the same results without the alignment. The negated copy
/// lives on the stack (palettes of up to [`FLIP_JOINTS`] joints; larger palettes run without
/// alignment only when no joint needs negating); the by-field columns are copied too when
/// `cols` (the backend reads them). O(pairs + joints) a call, no allocation.
pub(crate) fn with_dq_table<R>(
    p: &DqPalette,
    skin: &super::Skin,
    cols: bool,
    f: impl FnOnce(Pal<'_>) -> R,
) -> R {
    let own = Pal::dqs(p);
    if p.coherent || skin.pairs.pairs.is_empty() {
        // Coherent, or no vertex with two influences: nothing to align either way.
        return f(Pal::Dqs(
            p,
            DqTable {
                rows: &p.table,
                cols: p.cols.as_deref(),
                signed: false,
            },
        ));
    }
    let n = p.len();
    if n <= 32 {
        flipped::<32, R>(p, skin, cols, f)
    } else if n <= COLUMN_JOINTS {
        flipped::<COLUMN_JOINTS, R>(p, skin, cols, f)
    } else if n <= FLIP_JOINTS {
        flipped::<FLIP_JOINTS, R>(p, skin, cols, f)
    } else if pairs_agree(&p.table, &skin.pairs.pairs, |_| false) {
        f(Pal::Dqs(
            p,
            DqTable {
                rows: &p.table,
                cols: p.cols.as_deref(),
                signed: false,
            },
        ))
    } else {
        f(own)
    }
}

/// The dot of two rows' real parts (the palette's coherence test's sum order).
#[inline]
fn real_dot(a: &Row, b: &Row) -> f32 {
    let (a, b) = (&a.0, &b.0);
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Whether every pair, each joint negated where `neg(j)`, has a real-part dot above
/// [`COHERENT_MIN_DOT`].
#[inline]
fn pairs_agree(t: &[Row], pairs: &[(u32, u32)], neg: impl Fn(usize) -> bool) -> bool {
    pairs.iter().all(|&(a, b)| {
        let (a, b) = (a as usize, b as usize);
        let d = real_dot(&t[a], &t[b]);
        let d = if neg(a) != neg(b) { -d } else { d };
        d > COHERENT_MIN_DOT
    })
}

/// [`with_dq_table`] for palettes of up to `J` joints.
fn flipped<const J: usize, R>(
    p: &DqPalette,
    skin: &super::Skin,
    want_cols: bool,
    f: impl FnOnce(Pal<'_>) -> R,
) -> R {
    let t = &p.table[..];
    let mut neg = [false; J];
    let mut any = false;
    for &(j, parent) in &skin.pairs.tree {
        let (j, parent) = (j as usize, parent as usize);
        if j != parent {
            neg[j] = neg[parent] != (real_dot(&t[j], &t[parent]) < 0.0);
            any |= neg[j];
        }
    }
    if !pairs_agree(t, &skin.pairs.pairs, |j| neg[j]) {
        return f(Pal::dqs(p));
    }
    let own_cols = p.cols.as_deref();
    if !any {
        return f(Pal::Dqs(
            p,
            DqTable {
                rows: t,
                cols: own_cols,
                signed: false,
            },
        ));
    }
    let mut rows = [Row([0.0; ROW]); J];
    for ((r, s), &ng) in rows.iter_mut().zip(t).zip(&neg) {
        *r = *s;
        if ng {
            for x in &mut r.0[..8] {
                *x = -*x;
            }
        }
    }
    let rows = &rows[..t.len()];
    match own_cols.filter(|_| want_cols && J <= COLUMN_JOINTS) {
        Some(c) => {
            let mut c = c.clone();
            for (j, &ng) in neg.iter().enumerate().take(t.len()) {
                if ng {
                    for field in &mut c.0[..8] {
                        field[j] = -field[j];
                    }
                }
            }
            f(Pal::Dqs(
                p,
                DqTable {
                    rows,
                    cols: Some(&c),
                    signed: false,
                },
            ))
        }
        None => f(Pal::Dqs(
            p,
            DqTable {
                rows,
                cols: None,
                signed: false,
            },
        )),
    }
}

/// One chunk of work for one backend.
pub(crate) struct Work<'a, I, W, O> {
    pub pal: Pal<'a>,
    pub k: usize,
    pub chunk: Chunk<'a, I, W, O>,
}

impl<I: JointIndex, W: WeightElem, O: Out> Workload for Work<'_, I, W, O> {
    fn reference(self) {
        self.oracle();
    }
    #[inline(always)]
    fn simd<L: Lanes>(self) {
        drive::<L, I, W, O>(self.pal, self.k, self.chunk);
    }
}

impl<I: JointIndex, W: WeightElem, O: Out> Work<'_, I, W, O> {
    /// The oracle: per vertex through [`reference`](mod@reference).
    fn oracle(self) {
        let Chunk {
            pos,
            nrm,
            tan,
            idx,
            w,
            mut out,
        } = self.chunk;
        let (want_n, want_t) = (out.normals(), out.tangents());
        for i in 0..out.len() {
            let mut inf: Influences = ([0; SLOTS], [0.0; SLOTS], self.k);
            for s in 0..self.k {
                inf.0[s] = idx[s][i].into() as usize;
                inf.1[s] = w[s][i].to_f32();
            }
            let p = Vec3::new(pos[0][i], pos[1][i], pos[2][i]);
            let n = nrm
                .filter(|_| want_n)
                .map(|c| Vec3::new(c[0][i], c[1][i], c[2][i]));
            let t = tan
                .filter(|_| want_t)
                .map(|c| [c[0][i], c[1][i], c[2][i], c[3][i]]);
            let tv = t.map(|t| Vec3::new(t[0], t[1], t[2]));
            let (p, n, tv) = match self.pal {
                Pal::Lbs(pal) => reference::lbs_vertex(pal, &inf, p, n, tv),
                Pal::Dqs(pal, _) => reference::dqs_vertex(pal, &inf, p, n, tv),
            };
            let t = match (t, tv) {
                (Some(t), Some(v)) => Some([v.x, v.y, v.z, t[3]]),
                _ => None,
            };
            out.put_one(i, p, n, t);
        }
    }
}

/// What [`drive`] and [`drive_src`] take from the palette: its rows, its columns where the
/// backend looks joints up in registers, the last joint (offsets `joint * ROW` in `u32`) and
/// the kernel's mode.
#[inline(always)]
fn kernel_plan<L: Lanes>(pal: Pal<'_>) -> (&[Row], Option<&Columns>, u32, u8) {
    let (table, joints, cols) = match pal {
        Pal::Lbs(p) => (&p.table[..], p.len(), p.cols.as_deref()),
        Pal::Dqs(p, t) => (t.rows, p.len(), t.cols),
    };
    // Palettes small enough for the backend's register lookup are read by field, without
    // rows or transposes (the same operations in the same order: the same results).
    let cols = cols.filter(|_| joints <= L::LOOKUP_JOINTS);
    // The engine checked the palette covers the skin; clamping keeps every row inside the
    // table whatever the indices, and the table has a row per joint.
    assert!(joints > 0 && table.len() == joints);
    // Element offsets `joint * ROW` are u32: a palette has far fewer than 2^28 joints.
    let last = u32::try_from(joints - 1)
        .ok()
        .filter(|&j| j <= u32::MAX / ROW as u32)
        .expect("palette too large for 32-bit row offsets");
    // DQS needs Kavan's sign alignment only where the palette is not coherent (some pair of
    // its canonical joints is not in one hemisphere, see `DqPalette`); a coherent palette
    // blends with the weights as stored, which gives the same motion (module docs).
    // The kernel's mode is a constant of its loop: LBS (12 fields), DQS of unit scales (8
    // fields) and DQS with scales (10 fields), each DQS as stored or sign-aligned.
    let mode = match pal {
        Pal::Lbs(_) => LBS,
        Pal::Dqs(p, t) if !p.unit_scale && t.signed => DQS_SCALED_SIGNED,
        Pal::Dqs(p, _) if !p.unit_scale => DQS_SCALED,
        Pal::Dqs(_, t) if t.signed => DQS_SIGNED,
        Pal::Dqs(..) => DQS,
    };
    (table, cols, last, mode)
}

/// `$go!(K, MODE)` for the kernel that slot count `$k` and mode `$mode` run: one kernel per
/// slot count 1, 2, 4 and 8 (3 slots run the 4-slot kernel, 5 to 7 the 8-slot one), and one
/// slot never aligns signs.
macro_rules! by_kernel {
    ($k:expr, $mode:expr, $go:ident) => {
        by_kernel!(@ $k, $mode, $go; 2 => 2, 3 | 4 => 4, _ => SLOTS)
    };
    (@ $k:expr, $mode:expr, $go:ident; $($kp:pat => $kk:expr),*) => {
        match ($k, $mode) {
            (1, LBS) => $go!(1, LBS),
            (1, DQS | DQS_SIGNED) => $go!(1, DQS),
            (1, _) => $go!(1, DQS_SCALED),
            $(
                ($kp, LBS) => $go!($kk, LBS),
                ($kp, DQS) => $go!($kk, DQS),
                ($kp, DQS_SIGNED) => $go!($kk, DQS_SIGNED),
                ($kp, DQS_SCALED) => $go!($kk, DQS_SCALED),
                ($kp, _) => $go!($kk, DQS_SCALED_SIGNED),
            )*
        }
    };
}

/// Walks the chunk a vector at a time (the last one partial, its padding lanes joint 0 with
/// weight 1): the blended fields of every lane by the backend's register lookup
/// ([`blend_columns`], palettes of up to [`Lanes::LOOKUP_JOINTS`] joints) or by rows
/// ([`Lanes::blend_fields`]: rows blended, then transposed), then
/// the SoA math. DQS aligns signs per vertex only on a palette that is not coherent.
#[inline(always)]
fn drive<L: Lanes, I: JointIndex, W: WeightElem, O: Out>(
    pal: Pal<'_>,
    k: usize,
    mut c: Chunk<'_, I, W, O>,
) {
    let n = c.out.len();
    if n == 0 {
        return;
    }
    let nrm = c.out.normals() && c.nrm.is_some();
    let tan = c.out.tangents() && c.tan.is_some();
    let (table, cols, last, mode) = kernel_plan::<L>(pal);
    for s in c.pos.iter().chain(c.nrm.iter().flatten()) {
        assert!(s.len() >= n);
    }
    for s in c.tan.iter().flatten() {
        assert!(s.len() >= n);
    }
    // Every slot (those past `k` repeat a used one): the kernels cut each to `n`.
    for s in 0..SLOTS {
        assert!(c.idx[s].len() >= n && c.w[s].len() >= n);
    }
    // One kernel per slot count 1, 2, 4 and 8: 3 slots run the 4-slot kernel and 5 to 7
    // the 8-slot one, with the slots past `k` on joint 0 at weight 0 (FMAs of zero, which
    // change no bit: an accumulator that starts at +0 is never -0, and `x + ±0 = x`; fewer
    // kernels to compile). One slot never needs the sign alignment.
    let a = (pal, table, cols, last, (nrm, tan), k);
    // Each kernel a function of its own at this lane type (`SkinLanes::enter`).
    macro_rules! go {
        ($kk:expr, $m:expr) => {
            L::enter(Walk::<'_, '_, '_, I, W, O, $kk, $m> { a, c: &mut c, n })
        };
    }
    by_kernel!(k, mode, go);
}

/// One kernel of [`drive`]: [`walk`] with its slot count and mode.
struct Walk<'a, 'c, 'd, I, W, O, const K: usize, const MODE: u8> {
    a: WalkArgs<'a>,
    c: &'c mut Chunk<'d, I, W, O>,
    n: usize,
}

impl<I: JointIndex, W: WeightElem, O: Out, const K: usize, const MODE: u8> SkinKernel
    for Walk<'_, '_, '_, I, W, O, K, MODE>
{
    #[inline(always)]
    fn run<L: Lanes>(self) {
        walk::<L, I, W, O, K, MODE>(self.a, self.c, self.n);
    }
}

/// [`walk`]'s modes: LBS (fields 0..12, weights as stored).
const LBS: u8 = 0;
/// DQS of unit scales, weights as stored (fields 0..8).
const DQS: u8 = 1;
/// DQS of unit scales with Kavan's sign alignment per vertex (fields 0..8).
const DQS_SIGNED: u8 = 2;
/// DQS with scales (fields 0..10), weights as stored.
const DQS_SCALED: u8 = 3;
/// DQS with scales (fields 0..10), sign-aligned.
const DQS_SCALED_SIGNED: u8 = 4;

#[inline(always)]
fn ld<L: Lanes>(s: &[f32], i: usize, end: usize) -> L {
    if end - i == L::N {
        L::load(&s[i..end])
    } else {
        L::load_partial(&s[i..end])
    }
}

/// `let $bl = Blender { .. }` for a kernel call of `$n` vertices at lane type `$L` with
/// `$K` slots, its sign table (where [`sign_table_pays`]) on the calling kernel's stack:
/// built in place, the local being written only in the branch that borrows it (a macro, so
/// the table lives in the caller's frame, as [`walk`] and [`walk_src`] need).
/// `$body` once for each slot `$s` below `$k` (at most [`SLOTS`]), `$s` a constant in each
/// copy: the kernels' per-slot steps over arrays of columns, which a loop over a variable
/// slot would keep in memory (and test every vector).
macro_rules! each_slot {
    ($s:ident, $k:expr, $body:block) => {{
        const { assert!($k <= 8 && SLOTS == 8) };
        each_slot!(@one $s, $k, $body, 0);
        each_slot!(@one $s, $k, $body, 1);
        each_slot!(@one $s, $k, $body, 2);
        each_slot!(@one $s, $k, $body, 3);
        each_slot!(@one $s, $k, $body, 4);
        each_slot!(@one $s, $k, $body, 5);
        each_slot!(@one $s, $k, $body, 6);
        each_slot!(@one $s, $k, $body, 7);
    }};
    (@one $s:ident, $k:expr, $body:block, $v:literal) => {
        if $v < $k {
            let $s: usize = $v;
            $body
        }
    };
}

macro_rules! blender {
    ($bl:ident, $L:ty, $K:expr, $n:expr, ($pal:expr, $table:expr, $cols:expr, $last:expr),
     ($signed:expr, $hi:expr, $fields:expr)) => {
        let tbl;
        let flips = if sign_table_pays::<$L>($signed, $table.len(), $n, $K) {
            tbl = SignTable::new::<$L>($table);
            Some(&tbl)
        } else {
            None
        };
        let $bl = Blender {
            flips,
            skip: skips_zero_slots($pal, $signed),
            tab: ($table, $cols, $last as usize + 1, $fields),
            sh: ($signed, $hi),
        };
    };
}

/// What [`walk`] reads besides the chunk: the palette, its table and columns, the last
/// joint, whether normals and tangents are written, and the slots used.
type WalkArgs<'a> = (
    Pal<'a>,
    &'a [Row],
    Option<&'a Columns>,
    u32,
    (bool, bool),
    usize,
);

#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn walk<L: Lanes, I: JointIndex, W: WeightElem, O: Out, const K: usize, const MODE: u8>(
    (pal, table, cols, last, (nrm, tan), k): WalkArgs<'_>,
    c: &mut Chunk<'_, I, W, O>,
    n: usize,
) {
    // Fields 8.. (LBS's third row, DQS's scale and weight sum) blended and transposed only
    // where they are read.
    let (scaled, hi, signed, fields) = mode_shape(MODE);
    let rigid = matches!(pal, Pal::Lbs(p) if p.rigid);
    let mut rows = [Row([0.0f32; ROW]); MAX_LANES];
    let mut st = Staged::new(last);
    blender!(bl, L, K, n, (pal, table, cols, last), (signed, hi, fields));
    // Slots `k..K` (3 slots in the 4-slot kernel, 5 to 7 in the 8-slot one) stay weight 0;
    // their offsets are staged from the chunk's repeated slot (whole vectors: a constant
    // slot count, so the slot loop unrolls).
    let used = k.min(K);
    // The columns as locals (not reloaded through `c` every vector), each cut to exactly
    // `n` (`drive` checked they hold that many): a vector's `i..end` (`end <= n`) then needs
    // no bounds test of its own.
    // Slot by slot with a constant index (`each_slot!`), so the arrays can live in registers
    // and their lengths stay known to be `n` (a loop over `s` kept them in memory and
    // tested each slot's two slices every vector).
    let (mut idx, mut wts) = (c.idx, c.w);
    each_slot!(s, K, {
        idx[s] = &idx[s][..n];
        wts[s] = &wts[s][..n];
    });
    let pos = [&c.pos[0][..n], &c.pos[1][..n], &c.pos[2][..n]];
    let nrm_in = match c.nrm {
        Some(s) if nrm => Some([&s[0][..n], &s[1][..n], &s[2][..n]]),
        _ => None,
    };
    let tan_in = match c.tan {
        Some(s) if tan => Some([&s[0][..n], &s[1][..n], &s[2][..n], &s[3][..n]]),
        _ => None,
    };
    let mut out = c.out.cursor(n);
    let mut i = 0;
    while i < n {
        let end = (i + L::N).min(n);
        let m = end - i;
        if m == L::N {
            each_slot!(s, K, {
                st.stage_offsets(s, L::N, &idx[s][i..end]);
                if s < used {
                    W::to_f32s(&wts[s][i..end], &mut st.ws[s][..L::N]);
                }
            });
        } else {
            // The last, partial vector: padding lanes are joint 0 with weight 1 (a valid
            // vertex: no lane computes on garbage or divides by zero). (From `c`'s columns:
            // a slot index that is not a constant would keep `idx` and `wts` in memory.)
            st.clear();
            for s in 0..used {
                let (ix, wx) = (&c.idx[s][i..end], &c.w[s][i..end]);
                for l in 0..m {
                    st.set_offset(s, l, ix[l].into());
                    st.ws[s][l] = wx[l].to_f32();
                }
            }
        }
        let f = bl.blend::<L, K>(&mut st, &mut rows);
        let p = [ld(pos[0], i, end), ld(pos[1], i, end), ld(pos[2], i, end)];
        let nv = match nrm_in {
            Some(s) => [ld(s[0], i, end), ld(s[1], i, end), ld(s[2], i, end)],
            _ => [L::zero(); 3],
        };
        let tv = match tan_in {
            Some(s) => [
                ld(s[0], i, end),
                ld(s[1], i, end),
                ld(s[2], i, end),
                ld(s[3], i, end),
            ],
            _ => [L::zero(); 4],
        };
        let t3 = [tv[0], tv[1], tv[2]];
        let (p, nv, t3) = if MODE == LBS {
            lbs_vector(&f, rigid, p, nv, t3, nrm, tan)
        } else {
            dqs_vector(&f, !scaled, p, nv, t3, nrm, tan)
        };
        out.put::<L>(i, end, p, nv, [t3[0], t3[1], t3[2], tv[3]]);
        i = end;
    }
}

/// Whether a signed kernel call over `n` vertices of `k` slots builds the [`SignTable`] of
/// its palette of `j` joints: where the backend aligns signs by one
/// ([`SkinLanes::SIGN_TABLE`](crate::kernel::lanes::SkinLanes::SIGN_TABLE)), the palette has
/// at most [`SIGN_JOINTS`] joints and the lookups pay for the table (once a kernel call,
/// that is a part of an engine call). Both ways give the same weights bit for bit
/// (`SignTable`), so the choice never changes a result.
///
/// The rule, `n (k - 1) >= 5 J² / N + 512` (`N` the lanes), fitted by timing on the AMD EPYC
/// (Zen 3, AVX2, 64 joints, 4 slots, the spread palette, table forced on and off): the bit
/// table's build (`J` rows of `J / N` dots and a `vmovmskps` each, ~6,700 instructions at 64
/// joints, ~0.8 µs) against a saving of ~9.4 instructions, ~1.3 ns, a vertex (67.0 -> 57.6
/// instructions; 8.9 -> 7.6 ns) broke even at 600 to 1,000 vertices; the portable backend
/// (`N = 4`, one lane at a time) at ~2,000 (~3 µs against ~1.6 ns a vertex). 64 joints,
/// 4 slots: from 1,024 vertices on AVX2, 1,878 portable; 16 joints: 224 and 278.
#[inline(always)]
fn sign_table_pays<L: Lanes>(signed: bool, j: usize, n: usize, k: usize) -> bool {
    signed && L::SIGN_TABLE && j <= SIGN_JOINTS && n * k.saturating_sub(1) >= 5 * j * j / L::N + 512
}

/// Kavan's sign alignment of one staged vector: `st.sws` from `st.ws` and the rows' real
/// parts (the signed kernels of [`walk`] and [`walk_src`]).
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn align_signs<L: Lanes, const K: usize>(table: &[Row], st: &mut Staged) {
    // Kavan's sign alignment for the whole vector, in one pass over the slots (no
    // slot's real parts kept past its own step): the pivot is the first slot with
    // w > 0; each later slot's weight is negated where its real part has a negative
    // dot with the pivot's (a select). A slot before the pivot has weight 0 and
    // keeps it (its sign changes nothing: `+0 ± 0 = +0` in the first FMA, `x ± 0 = x`
    // after), and the pivot's own dot is `|q|² > 0`: the results of aligning every
    // slot against the pivot, bit for bit.
    // Explicit loops (no `array::from_fn` closures): everything here must inline
    // into the backend's `#[target_feature]` function.
    let zero = L::zero();
    let mut pivot = L::gather_real(table, st, 0);
    // The pivot's weight so far (0 in lanes where no slot had w > 0 yet).
    let mut pw = L::load(&st.ws[0]);
    pw.store(&mut st.sws[0]);
    for s in 1..K {
        let q = L::gather_real(table, st, s);
        let w = L::load(&st.ws[s]);
        let d = q[3].mul_add(
            pivot[3],
            q[2].mul_add(pivot[2], q[1].mul_add(pivot[1], q[0].mul(pivot[0]))),
        );
        // Lanes whose pivot is not found yet keep the weight (it is 0, or this
        // slot is the pivot) and take this slot's real part as the pivot so far.
        let found = zero.lt(pw);
        let flip = L::select(found, d, zero).lt(zero);
        L::select(flip, w.neg(), w).store(&mut st.sws[s]);
        if s + 1 < K {
            for f in 0..4 {
                pivot[f] = L::select(found, pivot[f], q[f]);
            }
            pw = L::select(found, pw, w);
        }
    }
}

/// Whether [`blend_used`] may skip a vector's slots of zero weight: the palette's rows are
/// all finite (a DQ palette's always are; `0 · inf` would be NaN), and no sign alignment
/// (its pivot search reads every slot; the sign-aligning kernels keep their slots).
#[inline(always)]
fn skips_zero_slots(pal: Pal<'_>, signed: bool) -> bool {
    !signed
        && match pal {
            Pal::Lbs(p) => p.finite,
            Pal::Dqs(..) => true,
        }
}

/// `(scaled, hi, signed, fields)` of a kernel mode: DQS with scales, fields past 8 read,
/// Kavan's sign alignment, the fields blended (LBS 12, scaled DQS 10, DQS 8).
#[inline(always)]
const fn mode_shape(mode: u8) -> (bool, bool, bool, usize) {
    let scaled = mode == DQS_SCALED || mode == DQS_SCALED_SIGNED;
    let signed = mode == DQS_SIGNED || mode == DQS_SCALED_SIGNED;
    let fields = if mode == LBS {
        12
    } else if scaled {
        10
    } else {
        8
    };
    (scaled, mode == LBS || scaled, signed, fields)
}

/// How [`walk`] and [`walk_src`] get one staged vector's blended fields: the call's sign
/// table (if it built one), whether vectors may skip slots of zero weight
/// ([`skips_zero_slots`]), `(table, cols, joints, fields)` and `(signed, hi)` as [`blend`]'s.
struct Blender<'a> {
    flips: Option<&'a SignTable>,
    skip: bool,
    tab: (&'a [Row], Option<&'a Columns>, usize, usize),
    sh: (bool, bool),
}

impl Blender<'_> {
    /// In the signed kernels Kavan's alignment first (by the sign table where there is
    /// one, else by the dots), then [`blend_used`].
    #[inline(always)]
    fn blend<L: Lanes, const K: usize>(
        &self,
        st: &mut Staged,
        rows: &mut [Row; MAX_LANES],
    ) -> [L; ROW] {
        let (table, cols, joints, fields) = self.tab;
        if self.sh.0 {
            match self.flips {
                Some(t) => L::align_signs_table::<K>(t, st),
                None => align_signs::<L, K>(table, st),
            }
        }
        blend_used::<L, K>(self.skip, table, cols, joints, fields, self.sh, st, rows)
    }
}

/// [`blend`] over the slots one vector uses: with `skip`, the 4- and 8-slot kernels blend
/// only slots 0..2 (or 0..4) of a vector whose later slots have weight ±0 in every lane (a
/// glTF skin's vertices mostly have one or two influences: 85 % of the Fox's vectors). The
/// same bits as the whole blend: an FMA `r · (±0) + acc` with `r` finite is `acc` exactly
/// (the accumulators start at +0 and are never -0, as for the padding slots of `drive`).
#[allow(
    clippy::too_many_arguments,
    reason = "blend's arguments and the skip flag"
)]
#[inline(always)]
fn blend_used<L: Lanes, const K: usize>(
    skip: bool,
    table: &[Row],
    cols: Option<&Columns>,
    joints: usize,
    fields: usize,
    sh: (bool, bool),
    st: &Staged,
    rows: &mut [Row; MAX_LANES],
) -> [L; ROW] {
    if skip && K > 2 {
        if zero_from::<L, K>(st, 2) {
            return blend::<L, 2>(table, cols, joints, fields, sh, st, rows);
        }
        if K > 4 && zero_from::<L, K>(st, 4) {
            return blend::<L, 4>(table, cols, joints, fields, sh, st, rows);
        }
    }
    blend::<L, K>(table, cols, joints, fields, sh, st, rows)
}

/// Whether every lane of slots `from..K` has weight ±0 (its bits without the sign all 0:
/// one OR over the lanes, which LLVM vectorises).
#[inline(always)]
fn zero_from<L: Lanes, const K: usize>(st: &Staged, from: usize) -> bool {
    let mut bits = 0u32;
    for s in from..K {
        for x in &st.ws[s][..L::N] {
            bits |= x.to_bits() << 1;
        }
    }
    bits == 0
}

/// The blended fields of one staged vector ([`walk`] and [`walk_src`]): by field from the
/// columns where the backend looks joints up in registers, else by row; `(signed, hi)`: the
/// sign-aligned weights, and the fields past 8.
#[inline(always)]
fn blend<L: Lanes, const K: usize>(
    table: &[Row],
    cols: Option<&Columns>,
    joints: usize,
    fields: usize,
    (signed, hi): (bool, bool),
    st: &Staged,
    rows: &mut [Row; MAX_LANES],
) -> [L; ROW] {
    match (cols, signed, hi) {
        (Some(cols), _, _) if L::LOOKUP_JOINTS > 0 => match joints {
            0..=16 => blend_columns::<L, K, 1>(cols, joints, fields, signed, st),
            17..=32 => blend_columns::<L, K, 2>(cols, joints, fields, signed, st),
            _ => blend_columns::<L, K, 4>(cols, joints, fields, signed, st),
        },
        (_, false, true) => L::blend_fields::<K, true, false>(table, st, rows),
        (_, false, false) => L::blend_fields::<K, false, false>(table, st, rows),
        (_, true, true) => L::blend_fields::<K, true, true>(table, st, rows),
        (_, true, false) => L::blend_fields::<K, false, true>(table, st, rows),
    }
}

/// The blended fields `0..fields` of one vector from a palette by field: per slot, each
/// field of every lane's joint by [`Lanes::lookup`], weighted in SoA (`st` staged with joint
/// indices). With `signed`, the weights of fields 0..8 are `st.sws` (the sign-aligned ones
/// [`walk`] computed from the rows; the columns hold the same floats), fields 8.. keep the
/// stored weight. The same operations in the same order as the row path, so the same
/// results.
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn blend_columns<L: Lanes, const K: usize, const T: usize>(
    cols: &Columns,
    joints: usize,
    fields: usize,
    signed: bool,
    st: &Staged,
) -> [L; ROW] {
    // Explicit loops (no `array::from_fn` closures): everything here must inline into the
    // backend's `#[target_feature]` function.
    let mut f = [L::zero(); ROW];
    let (mut w, mut sw) = ([L::zero(); SLOTS], [L::zero(); SLOTS]);
    for s in 0..K {
        w[s] = L::load(&st.ws[s]);
        sw[s] = if signed { L::load(&st.sws[s]) } else { w[s] };
    }
    for c in 0..fields {
        let v = L::lookup::<K, T>(cols, joints, c, st);
        let ww = if c < 8 { &sw } else { &w };
        for s in 0..K {
            f[c] = v[s].mul_add(ww[s], f[c]);
        }
    }
    f
}

#[inline(always)]
fn store_out<L: Lanes>(o: &mut [&mut [f32]; 3], v: [L; 3], i: usize, end: usize) {
    for c in 0..3 {
        if end - i == L::N {
            v[c].store(&mut o[c][i..end]);
        } else {
            v[c].store_partial(&mut o[c][i..end]);
        }
    }
}

/// LBS of one vector from the blended rows `a` (`A = Σ wᵢ Mᵢ`, row-major 3x4): `p' = A p`,
/// `n' = A n` (rigid palette) or `cof(A) n`, `t' = A t` (a tangent lies in the surface: it
/// moves with the matrix itself).
#[inline(always)]
fn lbs_vector<L: Lanes>(
    a: &[L; ROW],
    rigid: bool,
    v: [L; 3],
    vn: [L; 3],
    vt: [L; 3],
    nrm: bool,
    tan: bool,
) -> ([L; 3], [L; 3], [L; 3]) {
    let m = [[a[0], a[1], a[2]], [a[4], a[5], a[6]], [a[8], a[9], a[10]]];
    let t = [a[3], a[7], a[11]];
    let tv = if tan { rotate(&m, vt) } else { [L::zero(); 3] };
    if !nrm || rigid {
        let (p, n) = affine(&m, t, v, vn, nrm);
        return (p, n, tv);
    }
    let (p, _) = affine(&m, t, v, vn, false);
    // Columns of A: c_j = (a[j], a[4 + j], a[8 + j]); cof(A) = [c1×c2, c2×c0, c0×c1].
    let (c0, c1, c2) = ([a[0], a[4], a[8]], [a[1], a[5], a[9]], [a[2], a[6], a[10]]);
    let (k0, k1, k2) = (cross(c1, c2), cross(c2, c0), cross(c0, c1));
    let [nx, ny, nz] = vn;
    let mut n = [L::zero(); 3];
    for (r, o) in n.iter_mut().enumerate() {
        *o = nz.mul_add(k2[r], ny.mul_add(k1[r], nx.mul(k0[r])));
    }
    (p, n, tv)
}

/// `M v` for a 3x3 matrix `m` by rows (the same operations as [`affine`]'s normal).
#[inline(always)]
fn rotate<L: Lanes>(m: &[[L; 3]; 3], v: [L; 3]) -> [L; 3] {
    let mut o = [L::zero(); 3];
    for r in 0..3 {
        o[r] = v[2].mul_add(m[r][2], v[1].mul_add(m[r][1], v[0].mul(m[r][0])));
    }
    o
}

/// `p' = M v + t` and (with `nrm`) `n' = M vn` for a 3x3 matrix `m` by rows: the last step of
/// both LBS (the blended matrix) and DQS (the rotation of the blended dual quaternion).
#[inline(always)]
fn affine<L: Lanes>(
    m: &[[L; 3]; 3],
    t: [L; 3],
    v: [L; 3],
    vn: [L; 3],
    nrm: bool,
) -> ([L; 3], [L; 3]) {
    let mut p = [L::zero(); 3];
    let mut n = [L::zero(); 3];
    for r in 0..3 {
        p[r] = v[2].mul_add(m[r][2], v[1].mul_add(m[r][1], v[0].mul_add(m[r][0], t[r])));
        if nrm {
            n[r] = vn[2].mul_add(m[r][2], vn[1].mul_add(m[r][1], vn[0].mul(m[r][0])));
        }
    }
    (p, n)
}

#[inline(always)]
fn cross<L: Lanes>(a: [L; 3], b: [L; 3]) -> [L; 3] {
    [
        a[1].mul_sub(b[2], a[2].mul(b[1])),
        a[2].mul_sub(b[0], a[0].mul(b[2])),
        a[0].mul_sub(b[1], a[1].mul(b[0])),
    ]
}

/// DQS of one vector from the blended rows `b` (`b = Σ ±wᵢ qᵢ` with the signs aligned to the
/// pivot, `b[8] = Σ wᵢ sᵢ`, `b[9] = Σ wᵢ`): `c = b / |real(b)|`, `p' = c(s p)` with
/// `s = b[8] / b[9]`, `n' = real(c) n`, `t' = real(c) t`.
///
/// Without a square root: with `r = real(b) = (x, y, z, w)`, `d = dual(b)` and
/// `k = 2 / |r|²`, the rotation of `c` is the matrix `I + k (…)` of the unnormalised `r`
/// and its translation `k (w d⃗ - d_w r⃗ + r⃗ × d⃗)`; one reciprocal a vector.
#[inline(always)]
fn dqs_vector<L: Lanes>(
    b: &[L; ROW],
    unit_scale: bool,
    v: [L; 3],
    vn: [L; 3],
    vt: [L; 3],
    nrm: bool,
    tan: bool,
) -> ([L; 3], [L; 3], [L; 3]) {
    let (x, y, z, w) = (b[0], b[1], b[2], b[3]);
    let n2 = w.mul_add(w, z.mul_add(z, y.mul_add(y, x.mul(x))));
    let k = L::splat(2.0).mul(n2.recip());
    let (kx, ky, kz) = (x.mul(k), y.mul(k), z.mul(k));
    let (xx, yy, zz) = (x.mul(kx), y.mul(ky), z.mul(kz));
    let (xy, xz, yz) = (x.mul(ky), x.mul(kz), y.mul(kz));
    let (wx, wy, wz) = (w.mul(kx), w.mul(ky), w.mul(kz));
    let one = L::splat(1.0);
    let m = [
        [one.sub(yy.add(zz)), xy.sub(wz), xz.add(wy)],
        [xy.add(wz), one.sub(xx.add(zz)), yz.sub(wx)],
        [xz.sub(wy), yz.add(wx), one.sub(xx.add(yy))],
    ];
    let (rv, dv, dw) = ([x, y, z], [b[4], b[5], b[6]], b[7]);
    let rxd = cross(rv, dv);
    let mut p = v;
    if !unit_scale {
        let sc = b[8].div(b[9]);
        p = [p[0].mul(sc), p[1].mul(sc), p[2].mul(sc)];
    }
    let mut t = [L::zero(); 3];
    for c in 0..3 {
        t[c] = w.mul_add(dv[c], dw.neg_mul_add(rv[c], rxd[c])).mul(k);
    }
    let tv = if tan { rotate(&m, vt) } else { [L::zero(); 3] };
    let (p, n) = affine(&m, t, p, vn, nrm);
    (p, n, tv)
}

// ------------------------------------------------------------------------------------------
// Kernels over a vertex source (the interleaved path): `walk`'s loop with each vector's
// influences staged into `Staged` by the source itself, straight from its records, and its
// positions and normals handed over in registers (no columns in between).
// ------------------------------------------------------------------------------------------

/// Vertices that a [`drive_src`] kernel reads a vector at a time and writes back through
/// [`Out`] (an in-place source: the records it reads are the ones it writes).
pub(crate) trait VertexSource: Out {
    /// What [`stage`](Self::stage) reads besides the records (the layout), taken once a
    /// kernel call into a local of the walk, so it is not reloaded after every vector's
    /// stores.
    type Plan: Copy;
    /// The plan.
    fn plan(&self) -> Self::Plan;
    /// Vertices `i..i + m` (`0 < m <= L::N`, `m < L::N` only for the last vector): slots
    /// `0..k` (`k <= K`, the kernel's slot count) of `st` (offsets from the joints; `ws` the weights as `f32`, any below
    /// `f32::MIN_POSITIVE` as +0, as a [`Skin`](super::Skin) stores them), lanes past `m`
    /// joint 0 at weight 0; no other slot written. Returns the bind positions and (with
    /// `nrm`) normals, lanes past `m` zero.
    fn stage<L: Lanes, const K: usize>(
        &self,
        plan: &Self::Plan,
        i: usize,
        m: usize,
        k: usize,
        nrm: bool,
        st: &mut Staged,
    ) -> ([L; 3], [L; 3]);
}

/// [`drive`] for a [`VertexSource`] (no tangents): the same kernel choice (slot count and
/// mode), each kernel [`walk_src`] in a function of its own at this lane type.
#[inline(always)]
pub(crate) fn drive_src<L: Lanes, S: VertexSource>(pal: Pal<'_>, k: usize, io: &mut S) {
    let n = io.len();
    if n == 0 {
        return;
    }
    let nrm = io.normals();
    let (table, cols, last, mode) = kernel_plan::<L>(pal);
    let a = (pal, table, cols, last, (nrm, false), k);
    macro_rules! go {
        ($kk:expr, $m:expr) => {
            L::enter(WalkSrc::<'_, '_, S, $kk, $m> { a, io, n })
        };
    }
    by_kernel!(k, mode, go);
}

/// One kernel of [`drive_src`]: [`walk_src`] with its slot count and mode.
struct WalkSrc<'a, 'c, S, const K: usize, const MODE: u8> {
    a: WalkArgs<'a>,
    io: &'c mut S,
    n: usize,
}

impl<S: VertexSource, const K: usize, const MODE: u8> SkinKernel for WalkSrc<'_, '_, S, K, MODE> {
    #[inline(always)]
    fn run<L: Lanes>(self) {
        walk_src::<L, S, K, MODE>(self.a, self.io, self.n);
    }
}

/// [`walk`] over a [`VertexSource`]: per vector the source stages the influences (slots past
/// `k` stay joint 0 at weight 0, which changes no bit, as in `walk`) and the padding lanes of
/// the last vector get weight 1 on joint 0 (as `walk`'s); the sign alignment, the blend and
/// the per-vector math are `walk`'s, in its order, so every vertex gets the bits the SoA call
/// gives it.
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
#[inline(always)]
fn walk_src<L: Lanes, S: VertexSource, const K: usize, const MODE: u8>(
    (pal, table, cols, last, (nrm, _), k): WalkArgs<'_>,
    io: &mut S,
    n: usize,
) {
    let (scaled, hi, signed, fields) = mode_shape(MODE);
    let rigid = matches!(pal, Pal::Lbs(p) if p.rigid);
    let mut rows = [Row([0.0f32; ROW]); MAX_LANES];
    let mut st = Staged::new(last);
    blender!(bl, L, K, n, (pal, table, cols, last), (signed, hi, fields));
    let used = k.min(K);
    let plan = io.plan();
    let mut i = 0;
    while i < n {
        let end = (i + L::N).min(n);
        let m = end - i;
        let (p, nv) = io.stage::<L, K>(&plan, i, m, used, nrm, &mut st);
        if m < L::N {
            for l in m..L::N {
                st.ws[0][l] = 1.0;
            }
        }
        let f = bl.blend::<L, K>(&mut st, &mut rows);
        let z = [L::zero(); 3];
        let (p, nv, _) = if MODE == LBS {
            lbs_vector(&f, rigid, p, nv, z, nrm, false)
        } else {
            dqs_vector(&f, !scaled, p, nv, z, nrm, false)
        };
        io.put::<L>(i, end, p, nv, [L::zero(); 4]);
        i = end;
    }
}

// ------------------------------------------------------------------------------------------
// (end of the vertex-source kernels)
// ------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    //! The kernels' internal choices give what the path they replace gives: the register
    //! lookup of small palettes (by field) the rows and transposes, bit for bit; the coherent
    //! DQS blend (no sign alignment) the sign-aligning one.
    use super::super::{DqPalette, MatrixPalette, Skin};
    use crate::{Backend, DualQuat, Engine, Points};
    use glam::{Affine3A, Quat, Vec3};

    fn lcg(s: &mut u64) -> f32 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }

    fn setup(joints: usize, angle: f32) -> (Skin, Vec<Affine3A>) {
        let mut s = 5u64;
        let mats: Vec<Affine3A> = (0..joints)
            .map(|_| {
                let axis = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)).normalize_or(Vec3::X);
                let t = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s));
                Affine3A::from_rotation_translation(
                    Quat::from_axis_angle(axis, angle * lcg(&mut s)),
                    t,
                )
            })
            .collect();
        let n = 1000 + 7;
        let pos: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)))
            .collect();
        let jj: Vec<[u8; 4]> = (0..n)
            .map(|_| {
                [0; 4].map(|_| ((lcg(&mut s) + 1.0) * 0.5 * joints as f32) as u8 % joints as u8)
            })
            .collect();
        let ww: Vec<[f32; 4]> = (0..n)
            .map(|_| {
                let w = [0; 4].map(|_| lcg(&mut s).abs() + 0.01);
                let t: f32 = w.iter().sum();
                w.map(|x| x / t)
            })
            .collect();
        let skin = Skin::builder(&pos)
            .normals(&pos)
            .joints_u8(&jj)
            .weights_f32(&ww)
            .build(joints)
            .unwrap();
        (skin, mats)
    }

    fn run(
        e: &Engine,
        skin: &Skin,
        lbs: Option<&MatrixPalette>,
        dqs: Option<&DqPalette>,
    ) -> Vec<Vec3> {
        let (mut p, mut n) = (Points::zeros(skin.len()), Points::zeros(skin.len()));
        match (lbs, dqs) {
            (Some(l), _) => e.skin_lbs(skin, l, &mut p, Some(&mut n)).unwrap(),
            (_, Some(d)) => e.skin_dqs(skin, d, &mut p, Some(&mut n)).unwrap(),
            _ => unreachable!(),
        }
        let mut v = p.to_vec3s();
        v.extend(n.to_vec3s());
        v
    }

    #[test]
    fn register_lookup_equals_rows_and_coherent_equals_signed() {
        for b in Backend::available() {
            let e = Engine::new().serial().with_backend(b).unwrap();
            for (joints, angle) in [(12, 3.0), (30, 0.5), (64, 3.0), (64, 0.5)] {
                let (skin, mats) = setup(joints, angle);
                let lp = MatrixPalette::from_affines(&mats);
                let mut rows = lp.clone();
                rows.cols = None;
                assert_eq!(
                    run(&e, &skin, Some(&lp), None),
                    run(&e, &skin, Some(&rows), None)
                );
                let dqs: Vec<DualQuat> = mats
                    .iter()
                    .enumerate()
                    .map(|(j, m)| {
                        let (_, r, t) = m.to_scale_rotation_translation();
                        let d = DualQuat::from_rotation_translation(r, t);
                        if j % 2 == 1 {
                            -d
                        } else {
                            d
                        }
                    })
                    .collect();
                let dp = DqPalette::from_dual_quats(&dqs).unwrap();
                assert_eq!(
                    dp.is_coherent(),
                    angle < 1.0,
                    "{joints} joints, angle {angle}"
                );
                let mut drows = dp.clone();
                drows.cols = None;
                let got = run(&e, &skin, None, Some(&dp));
                assert_eq!(got, run(&e, &skin, None, Some(&drows)), "{b:?} {joints}");
                if dp.coherent {
                    let mut signed = dp.clone();
                    signed.coherent = false;
                    for (a, c) in got.iter().zip(run(&e, &skin, None, Some(&signed))) {
                        assert!(a.abs_diff_eq(c, 1e-6), "{b:?} {joints}: {a} vs {c}");
                    }
                }
            }
        }
    }

    /// What [`super::with_dq_table`] picks for `skin`: (aligned per vertex, a negated copy).
    fn picked(dp: &DqPalette, skin: &Skin) -> (bool, bool) {
        super::with_dq_table(dp, skin, true, |p| match p {
            super::Pal::Dqs(_, t) => {
                // The by-field columns (AVX-512's lookup) hold the table the kernel reads.
                if let Some(c) = t.cols {
                    for (j, r) in t.rows.iter().enumerate() {
                        for (f, x) in r.0.iter().enumerate() {
                            assert_eq!(c.0[f][j].to_bits(), x.to_bits(), "joint {j} field {f}");
                        }
                    }
                }
                (t.signed, !core::ptr::eq(t.rows.as_ptr(), dp.table.as_ptr()))
            }
            super::Pal::Lbs(_) => unreachable!(),
        })
    }

    /// The engine's DQS (skin-aware table) and the per-vertex alignment on the palette's own
    /// table, positions and normals, by `skin_dqs` and by `skin_dqs_into`.
    fn dqs_both(e: &Engine, skin: &Skin, dp: &DqPalette) -> (Vec<Vec3>, Vec<Vec3>) {
        let n = skin.len();
        let (mut p, mut q) = (Points::zeros(n), Points::zeros(n));
        let (mut pn, mut qn) = (Points::zeros(n), Points::zeros(n));
        e.skin_dqs(skin, dp, &mut p, Some(&mut pn)).unwrap();
        e.skin_dqs_aligned(skin, dp, &mut q, Some(&mut qn)).unwrap();
        let mut vb = vec![0.0f32; 8 * n];
        e.skin_dqs_into(
            skin,
            dp,
            &mut vb,
            &crate::skinning::OutputLayout::POSITION_NORMAL_8,
        )
        .unwrap();
        for i in 0..n {
            assert_eq!(&vb[8 * i..8 * i + 3], &p.get(i).unwrap().to_array());
            assert_eq!(&vb[8 * i + 4..8 * i + 7], &pn.get(i).unwrap().to_array());
        }
        let mut a = p.to_vec3s();
        a.extend(pn.to_vec3s());
        let mut b = q.to_vec3s();
        b.extend(qn.to_vec3s());
        (a, b)
    }

    /// A chain of `joints` joints, each 0.5 to 0.9 rad from the one before (so the palette as
    /// a whole spans every rotation and is not coherent), stored with random signs; vertices
    /// on 1 to 4 consecutive joints of the chain (some weights zero).
    fn chain(joints: usize, n: usize, seed: u64) -> (Skin, DqPalette) {
        let mut s = seed;
        let mut r = Quat::IDENTITY;
        let dqs: Vec<DualQuat> = (0..joints)
            .map(|_| {
                let axis = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)).normalize_or(Vec3::X);
                r = (r * Quat::from_axis_angle(axis, 0.5 + 0.4 * lcg(&mut s).abs())).normalize();
                let t = Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s));
                let d = DualQuat::from_rotation_translation(r, t);
                if lcg(&mut s) < 0.0 {
                    -d
                } else {
                    d
                }
            })
            .collect();
        let pos: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)))
            .collect();
        let nrm: Vec<Vec3> = pos.iter().map(|p| p.normalize_or(Vec3::Z)).collect();
        let mut jj = Vec::new();
        let mut ww = Vec::new();
        for i in 0..n {
            let c = ((lcg(&mut s) + 1.0) * 0.5 * (joints - 3) as f32) as usize % (joints - 3);
            let mut w = [0; 4].map(|_| lcg(&mut s).abs() + 0.01);
            if i % 5 == 0 {
                w[0] = 0.0;
            }
            if i % 7 == 0 {
                w[3] = 0.0;
            }
            let t: f32 = w.iter().sum();
            jj.push([c as u8, c as u8 + 1, c as u8 + 2, c as u8 + 3]);
            ww.push(w.map(|x| x / t));
        }
        let skin = Skin::builder(&pos)
            .normals(&nrm)
            .joints_u8(&jj)
            .weights_f32(&ww)
            .build(joints)
            .unwrap();
        (skin, DqPalette::from_dual_quats(&dqs).unwrap())
    }

    #[test]
    fn skin_aware_signs_equal_per_vertex_alignment_bit_for_bit() {
        let mut copies = 0;
        for b in Backend::available() {
            let e = Engine::new().serial().with_backend(b).unwrap();
            for (joints, seed) in [(16, 1), (24, 2), (40, 3), (64, 4), (100, 5), (200, 6)] {
                let (skin, dp) = chain(joints, 1000 + 13, seed);
                assert!(!dp.is_coherent(), "{joints}");
                let (signed, copied) = picked(&dp, &skin);
                assert!(!signed, "{joints} joints");
                copies += usize::from(copied);
                let (a, c) = dqs_both(&e, &skin, &dp);
                assert_eq!(a, c, "{b:?} {joints}");
                // And the reference (Kavan's DLB per vertex through the algebra types).
                let r = crate::skinning::validate::skin_dqs(b, &skin, &dp).unwrap();
                assert!(r.max_scaled <= 32.0 * f32::EPSILON, "{b:?} {joints}: {r}");
            }
            // A random spread palette on random vertices: the pairs cannot all agree, so the
            // kernel aligns per vertex.
            let (skin, mats) = setup(64, 3.0);
            let dp = DqPalette::from_affines(&mats).unwrap();
            assert_eq!(picked(&dp, &skin), (true, false));
            let (a, c) = dqs_both(&e, &skin, &dp);
            assert_eq!(a, c);
        }
        assert!(copies > 0);
    }

    /// Random spread palettes on skins of few vertices (few pairs): whatever the table the
    /// call picks, the same results as the per-vertex alignment.
    #[test]
    fn skin_aware_signs_on_random_spread_palettes() {
        let mut s = 99u64;
        let mut copies = 0;
        for round in 0..60 {
            let joints = [6, 12, 30, 64][round % 4];
            let (full, mats) = setup(joints, 3.0);
            let dp = DqPalette::from_affines(&mats).unwrap();
            let mut dqs = dp.dual_quats().to_vec();
            for d in &mut dqs {
                if lcg(&mut s) < 0.0 {
                    *d = -*d;
                }
            }
            let dp = DqPalette::from_dual_quats(&dqs).unwrap();
            let m = 1 + round % 9;
            let skin = Skin::builder(&full.positions().to_vec3s()[..m])
                .normals(&full.normals().unwrap().to_vec3s()[..m])
                .joints_u8(
                    &(0..m)
                        .map(|i| [0, 1, 2, 3].map(|x| full.influence(i, x).0 as u8))
                        .collect::<Vec<_>>(),
                )
                .weights_f32(
                    &(0..m)
                        .map(|i| [0, 1, 2, 3].map(|x| full.influence(i, x).1))
                        .collect::<Vec<_>>(),
                )
                .build(joints)
                .unwrap();
            copies += usize::from(picked(&dp, &skin).1);
            for b in Backend::available() {
                let e = Engine::new().serial().with_backend(b).unwrap();
                let (a, c) = dqs_both(&e, &skin, &dp);
                assert_eq!(a, c, "{b:?} round {round}");
            }
        }
        assert!(copies > 0, "{copies}");
    }

    /// Fox in its animations: every palette runs without per-vertex alignment on this skin
    /// (negating joints where needed), with the aligned results bit for bit.
    #[cfg(feature = "gltf")]
    #[test]
    fn fox_palettes_need_no_per_vertex_alignment() {
        let m = crate::skinning::gltf::Model::load("tests/data/Fox.glb").unwrap();
        let skin = m.skin().clone();
        let nrm: Vec<Vec3> = skin
            .positions()
            .to_vec3s()
            .iter()
            .map(|p| p.normalize_or(Vec3::Z))
            .collect();
        let skin = skin.with_normals(&nrm).unwrap();
        let mut spread = 0;
        for b in Backend::available() {
            let e = Engine::new().serial().with_backend(b).unwrap();
            for a in 0..m.animations().len() {
                for f in 0..40 {
                    let mats = m.joint_matrices(Some(a), f as f32 * 0.05);
                    let dp = DqPalette::from_affines(&mats).unwrap();
                    let (signed, _) = picked(&dp, &skin);
                    assert!(!signed, "animation {a} frame {f}");
                    spread += usize::from(!dp.is_coherent());
                    let (x, y) = dqs_both(&e, &skin, &dp);
                    assert_eq!(x, y, "{b:?} animation {a} frame {f}");
                }
            }
        }
        assert!(spread > 0, "{spread}");
    }

    /// Kavan's alignment by the sign table ([`super::SignTable`]) against the dot version
    /// ([`super::align_signs`]), bit for bit, lane by lane, on every backend and slot count:
    /// random real parts (not unit: the table takes whatever the rows hold) with a NaN, an
    /// infinite, a zero (dots of `±0`), a subnormal, a huge (products overflow) and a negated
    /// joint; joints staged past the palette (clamped); zero and `-0` weights before the
    /// pivot, vertices of all-zero weights. And each flip against an f64 dot where the f32
    /// one cannot round across 0.
    #[test]
    fn sign_table_equals_the_dot_alignment() {
        use crate::kernel::lanes::{Lanes, Row, Staged, MAX_LANES, ROW, SLOTS};
        use crate::kernel::{Isa, Workload};

        type Sws = [[f32; MAX_LANES]; SLOTS];
        struct Both<'a, const K: usize> {
            table: &'a [Row],
            st: &'a [Staged],
            out: &'a mut Vec<(Sws, Sws, usize)>,
        }
        impl<const K: usize> Both<'_, K> {
            fn go<L: Lanes>(self) {
                let t = super::SignTable::new::<L>(self.table);
                for st in self.st {
                    let (mut a, mut b) = (st.clone(), st.clone());
                    super::align_signs::<L, K>(self.table, &mut a);
                    L::align_signs_table::<K>(&t, &mut b);
                    self.out.push((a.sws, b.sws, L::N));
                }
            }
        }
        impl<const K: usize> Workload for Both<'_, K> {
            fn reference(self) {
                self.go::<glam::Vec4>();
            }
            #[inline(always)]
            fn simd<L: Lanes>(self) {
                self.go::<L>();
            }
        }
        fn check<const K: usize>(b: Backend, table: &[Row], st: &[Staged], exact: &[bool]) {
            let mut out = Vec::new();
            Isa::new(b).unwrap().run(Both::<K> {
                table,
                st,
                out: &mut out,
            });
            let j = table.len();
            let re = |k: usize| {
                table[k].0[..4]
                    .iter()
                    .map(|&x| f64::from(x))
                    .collect::<Vec<_>>()
            };
            let mut flips = 0;
            for ((a, t, n), st) in out.iter().zip(st) {
                for l in 0..*n {
                    let mut pivot = None;
                    for s in 0..K {
                        let what = format!("{b} J {j} K {K} slot {s} lane {l}");
                        assert_eq!(a[s][l].to_bits(), t[s][l].to_bits(), "{what}");
                        let k = (st.offs()[s][l] as usize / ROW).min(j - 1);
                        let w = st.ws[s][l];
                        let flipped = a[s][l].to_bits() != w.to_bits();
                        if let Some(p) = pivot {
                            // Where the f64 dot is clear of 0 (and the rows finite and not
                            // huge), it says what the kernel did.
                            let (x, y) = (re(p), re(k));
                            let d: f64 = (0..4).map(|f| x[f] * y[f]).sum();
                            if exact[p] && exact[k] && d.abs() > 1e-4 {
                                assert_eq!(flipped, d < 0.0, "{what}: dot {d}");
                            }
                            flips += usize::from(flipped);
                        } else {
                            assert!(!flipped, "{what}");
                        }
                        if pivot.is_none() && 0.0 < w {
                            pivot = Some(k);
                        }
                    }
                }
            }
            assert!(K == 1 || j < 5 || flips > 0, "{b} J {j} K {K}: no flips");
        }

        let mut s = 31u64;
        for joints in [1usize, 2, 5, 16, 17, 31, 32, 33, 63, 64] {
            let mut table: Vec<Row> = (0..joints)
                .map(|_| {
                    let mut r = Row([0.0; ROW]);
                    for x in &mut r.0[..8] {
                        *x = lcg(&mut s);
                    }
                    r
                })
                .collect();
            // `exact`: the f64 check applies (finite, not huge, not subnormal).
            let mut exact = vec![true; joints];
            let specials: [[f32; 4]; 6] = [
                [f32::NAN, 0.5, -0.5, 0.1],
                [f32::INFINITY, -0.2, 0.3, 0.4],
                [0.0, -0.0, 0.0, -0.0],
                [1e-40, -1e-39, 3e-41, 0.0],
                [3e38, -3e38, 3e38, 1.0],
                [-0.25, 0.5, 0.75, -1.0],
            ];
            for (k, sp) in specials.iter().enumerate() {
                let j = 1 + 3 * k;
                if j < joints {
                    table[j].0[..4].copy_from_slice(sp);
                    exact[j] = k == 5;
                }
            }
            if joints > 20 {
                // A joint and its negation.
                let q = table[16].0;
                for (x, &y) in table[19].0[..4].iter_mut().zip(&q) {
                    *x = -y;
                }
            }
            let mut st = Vec::new();
            for v in 0..40 {
                let mut x = Staged::new(joints as u32 - 1);
                for sl in 0..SLOTS {
                    for l in 0..MAX_LANES {
                        // Joints up to 3 past the palette: clamped to its last. Every
                        // fifth vector only the joints either side of the bit table's
                        // halves (31 | 32) and its ends (0, 63), where the palette has them.
                        let u = (lcg(&mut s) + 1.0) * 0.5;
                        let j = if v % 5 == 3 {
                            [0u32, 30, 31, 32, 33, 62, 63][(u * 6.99) as usize]
                        } else {
                            (u * (joints + 3) as f32) as u32
                        };
                        x.set_offset(sl, l, j);
                        let r = lcg(&mut s);
                        x.ws[sl][l] = match v % 4 {
                            // All-zero vertices in every other lane.
                            0 if l % 2 == 0 => 0.0,
                            // Zero and -0 weights (before the pivot, often).
                            1 if r < -0.3 => -0.0,
                            _ if r < 0.0 => 0.0,
                            _ => r,
                        };
                    }
                }
                st.push(x);
            }
            for b in Backend::available() {
                check::<1>(b, &table, &st, &exact);
                check::<2>(b, &table, &st, &exact);
                check::<4>(b, &table, &st, &exact);
                check::<{ SLOTS }>(b, &table, &st, &exact);
            }
        }
    }

    /// `skin_dqs_aligned` (the per-vertex alignment on the palette's own table), positions
    /// then normals.
    fn aligned(e: &Engine, skin: &Skin, dp: &DqPalette) -> Vec<Vec3> {
        let (mut p, mut n) = (Points::zeros(skin.len()), Points::zeros(skin.len()));
        e.skin_dqs_aligned(skin, dp, &mut p, Some(&mut n)).unwrap();
        let mut v = p.to_vec3s();
        v.extend(n.to_vec3s());
        v
    }

    /// The signed kernel with the sign table (a call of many vertices) against the dot
    /// version (calls of a few vertices, below the table's threshold), bit for bit, on
    /// random spread palettes: every backend, 2, 4 and 8 slots, serial and split.
    #[test]
    fn sign_table_calls_equal_small_calls() {
        let mut s = 7u64;
        for (joints, n, k) in [(64usize, 5003usize, 4usize), (20, 3500, 2), (33, 2000, 8)] {
            let (full, _) = setup(joints, 3.0);
            let mats: Vec<Affine3A> = (0..joints)
                .map(|_| {
                    let axis =
                        Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)).normalize_or(Vec3::X);
                    Affine3A::from_rotation_translation(
                        Quat::from_axis_angle(axis, 3.0 * lcg(&mut s)),
                        Vec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)),
                    )
                })
                .collect();
            let dqs: Vec<DualQuat> = DqPalette::from_affines(&mats)
                .unwrap()
                .dual_quats()
                .iter()
                .map(|&d| if lcg(&mut s) < 0.0 { -d } else { d })
                .collect();
            let dp = DqPalette::from_dual_quats(&dqs).unwrap();
            assert!(!dp.is_coherent());
            let pos: Vec<Vec3> = (0..n)
                .map(|i| full.positions().get(i % full.len()).unwrap() * 1.5)
                .collect();
            let mut jj = vec![[0u8; 4]; n];
            let mut jj1 = vec![[0u8; 4]; n];
            let mut ww = vec![[0f32; 4]; n];
            let mut ww1 = vec![[0f32; 4]; n];
            for i in 0..n {
                for sl in 0..k {
                    let j = ((lcg(&mut s) + 1.0) * 0.5 * joints as f32) as usize % joints;
                    // Zero weights (a later pivot) in some slots.
                    let w = if (i + sl) % 5 == 0 {
                        0.0
                    } else {
                        lcg(&mut s).abs() + 0.01
                    };
                    if sl < 4 {
                        (jj[i][sl], ww[i][sl]) = (j as u8, w);
                    } else {
                        (jj1[i][sl - 4], ww1[i][sl - 4]) = (j as u8, w);
                    }
                }
                if ww[i].iter().chain(&ww1[i]).all(|&w| w == 0.0) {
                    ww[i][k - 1] = 1.0;
                }
            }
            let build = |r: core::ops::Range<usize>| {
                let mut b = Skin::builder(&pos[r.clone()])
                    .normals(&pos[r.clone()])
                    .influences(k)
                    .joints_u8(&jj[r.clone()])
                    .weights_f32(&ww[r.clone()]);
                if k > 4 {
                    b = b.joints1_u8(&jj1[r.clone()]).weights1_f32(&ww1[r]);
                }
                b.build(joints).unwrap()
            };
            let skin = build(0..n);
            let rows = &dp.table[..];
            assert!(super::sign_table_pays::<glam::Vec4>(
                true,
                rows.len(),
                n,
                k.next_power_of_two()
            ));
            for b in Backend::available() {
                for e in [Engine::new().serial(), Engine::new().parallel()] {
                    let e = e.with_backend(b).unwrap();
                    let got = aligned(&e, &skin, &dp);
                    let (mut p, mut q) = (Vec::new(), Vec::new());
                    let mut i = 0;
                    while i < n {
                        let m = (1 + i % 13).min(n - i);
                        assert!(!super::sign_table_pays::<glam::Vec4>(
                            true,
                            rows.len(),
                            m,
                            8
                        ));
                        let v = aligned(&e, &build(i..i + m), &dp);
                        p.extend_from_slice(&v[..m]);
                        q.extend_from_slice(&v[m..]);
                        i += m;
                    }
                    p.extend(q);
                    assert_eq!(got.len(), p.len());
                    for (x, (a, c)) in got.iter().zip(&p).enumerate() {
                        assert_eq!(
                            a.to_array().map(f32::to_bits),
                            c.to_array().map(f32::to_bits),
                            "{b:?} J {joints} k {k} vertex {x}"
                        );
                    }
                }
                let r = crate::skinning::validate::skin_dqs(b, &skin, &dp).unwrap();
                assert!(r.max_scaled <= 32.0 * f32::EPSILON, "{b:?} {joints}: {r}");
            }
        }
    }
}
