//! What the skinning kernels (`crate::skinning::kernel`) need of a register beyond
//! [`Lanes`]: [`SkinLanes`] (row blends, gathers of real parts, palette lookups by field,
//! row transposes, and the loads and stores of records in a caller's vertex buffer) and the
//! palette layouts they read ([`Row`], [`Columns`]). The defaults here are portable (one
//! float a lane through stack buffers); `kernel::x86` overrides them with register code.
//!
//! `SkinLanes` is a supertrait of [`Lanes`], so generic code bounded by `L: Lanes` calls
//! these methods as before; its methods ask `Self: Lanes` for the lane arithmetic.

use super::{Lanes, MAX_LANES};

/// Influence slots a kernel call stages (glTF's `JOINTS_0`/`JOINTS_1`: up to 8).
pub(crate) const SLOTS: usize = 8;

/// One vector's influences as the kernels stage them: per slot, each lane's row offset
/// (`joint * ROW`; [`SkinLanes::lookup`] divides by `ROW`), its weight as stored
/// (`ws`) and, for DQS with sign alignment, its sign-aligned weight (`sws`). Every offset is
/// at most [`max`](Self::max): the offsets are private and written only by methods that clamp
/// (so a backend that reads rows unchecked needs one comparison of `max` with its table a
/// vector, not one a lane). Cache-line aligned, so a vector store of a slot's lanes is never
/// split across lines and the per-lane loads that follow are forwarded from it.
#[derive(Clone)]
#[repr(C, align(64))]
pub(crate) struct Staged {
    offs: [[u32; MAX_LANES]; SLOTS],
    /// The weights as stored, as `f32`.
    pub ws: [[f32; MAX_LANES]; SLOTS],
    /// DQS's sign-aligned weights (the signed kernels only).
    pub sws: [[f32; MAX_LANES]; SLOTS],
    last: u32,
}

impl Staged {
    /// Offsets `min(joint, last) * ROW`; everything zero. Panics unless `last * ROW` fits
    /// an `i32` (the AVX-512 gathers read offsets as signed).
    #[inline(always)]
    pub(crate) fn new(last: u32) -> Self {
        assert!(last <= i32::MAX as u32 / ROW as u32);
        Self {
            offs: [[0; MAX_LANES]; SLOTS],
            ws: [[0.0; MAX_LANES]; SLOTS],
            sws: [[0.0; MAX_LANES]; SLOTS],
            last,
        }
    }
    /// The largest offset any lane may hold: `last * ROW`.
    #[inline(always)]
    pub(crate) fn max(&self) -> u32 {
        self.last * ROW as u32
    }
    /// The offsets, `[slot][lane]`, each at most [`max`](Self::max).
    #[inline(always)]
    pub(crate) fn offs(&self) -> &[[u32; MAX_LANES]; SLOTS] {
        &self.offs
    }
    /// Lanes `0..n` of slot `s`'s offsets from joints `ix[..n]` (clamped to `last`, times
    /// `ROW`). With `n` a constant (`L::N`) and `ix` exactly `n` long, a fixed-length loop
    /// LLVM turns into a few vector instructions (widen, clamp, shift) with no per-lane
    /// bounds checks.
    #[inline(always)]
    pub(crate) fn stage_offsets<I: Copy + Into<u32>>(&mut self, s: usize, n: usize, ix: &[I]) {
        let ix = &ix[..n];
        let last = self.last;
        let o = &mut self.offs[s][..n];
        for l in 0..n {
            let j: u32 = ix[l].into();
            o[l] = j.min(last) * ROW as u32;
        }
    }
    /// Lane `l` of slot `s`'s offset from joint `j` (clamped to `last`, times `ROW`).
    #[inline(always)]
    pub(crate) fn set_offset(&mut self, s: usize, l: usize, j: u32) {
        self.offs[s][l] = j.min(self.last) * ROW as u32;
    }
    /// Every lane of every slot joint 0 with weight 0, except slot 0 at weight 1 (the padding
    /// of a partial vector: a valid vertex, so no lane computes on garbage or divides by 0).
    #[inline(always)]
    pub(crate) fn clear(&mut self) {
        self.offs = [[0; MAX_LANES]; SLOTS];
        self.ws = [[0.0; MAX_LANES]; SLOTS];
        self.ws[0] = [1.0; MAX_LANES];
    }
}

// ---- Staging from record words (the interleaved path) -------------------------------------
impl Staged {
    /// Slot `s`'s offsets to be written whole (a backend's
    /// [`SkinLanes::stage_offsets_word`]), and the joint they clamp to: each lane written must
    /// be at most `last * ROW` ([`max`](Self::max)), which the gathers rely on.
    #[inline(always)]
    pub(crate) fn offsets_slot_mut(&mut self, s: usize) -> (&mut [u32; MAX_LANES], u32) {
        (&mut self.offs[s], self.last)
    }
    /// Lanes `0..n` of slot `s`'s offsets from the bit patterns of `words` (32-bit words of
    /// vertex records, moved as `f32`): joint `(bits >> shift) & mask`, clamped to `last`,
    /// times `ROW`. With `n` a constant (`L::N`), a fixed-length loop LLVM turns into a few
    /// vector instructions (shift, mask, clamp, shift).
    #[inline(always)]
    pub(crate) fn stage_offsets_bits(
        &mut self,
        s: usize,
        n: usize,
        words: &[f32],
        shift: u32,
        mask: u32,
    ) {
        let words = &words[..n];
        let last = self.last;
        let o = &mut self.offs[s][..n];
        for l in 0..n {
            let j = (words[l].to_bits() >> shift) & mask;
            o[l] = j.min(last) * ROW as u32;
        }
    }
}
// ---- (end of staging from record words) ----------------------------------------------------

// ---- Position + normal windows, planned once a call -----------------------------------------
/// How a call's 8-float position + normal windows are stored (see
/// [`SkinLanes::store_window8`]): the stride, the span of a whole vector's windows, and which
/// store fits the buffer's alignment, decided once a call rather than once a vector. Its
/// fields are private and set only by [`new`](Self::new), so `span` is always
/// `7 * stride + 8` and the stride-8 modes always have stride 8 (what the AVX2 store relies
/// on after one comparison of `span` with the slice's length).
#[derive(Clone, Copy, Debug)]
pub(crate) struct WindowPlan {
    stride: usize,
    span: usize,
    mode: WindowMode,
}

/// [`WindowPlan`]'s choice of store.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum WindowMode {
    /// Records of 8 floats back to back, the windows 32-byte aligned (or at any address
    /// other than 16 bytes past a 32-byte boundary).
    Stride8,
    /// Records of 8 floats back to back, the windows 16 bytes past a 32-byte boundary (a
    /// `Vec<f32>` from the system allocator often is): the aligned halves of two records.
    Stride8Shifted,
    /// Any stride of at least 8 floats.
    Any,
}

impl WindowPlan {
    /// The plan for windows `stride` floats apart (at least 8) whose first window starts at
    /// address `first` (only its alignment is used: any address is sound); `None` when the
    /// stride is below 8 or a vector's span overflows.
    #[inline]
    pub(crate) fn new(stride: usize, first: usize) -> Option<Self> {
        if stride < 8 {
            return None;
        }
        let span = stride.checked_mul(7)?.checked_add(8)?;
        let mode = match (stride, first % 32) {
            (8, 16) => WindowMode::Stride8Shifted,
            (8, _) => WindowMode::Stride8,
            _ => WindowMode::Any,
        };
        Some(Self { stride, span, mode })
    }
    /// Floats from one window to the next.
    #[inline(always)]
    pub(crate) fn stride(&self) -> usize {
        self.stride
    }
    /// Floats a whole vector's windows span: `7 * stride + 8`.
    #[inline(always)]
    pub(crate) fn span(&self) -> usize {
        self.span
    }
    /// The store chosen for the buffer's stride and alignment.
    #[inline(always)]
    pub(crate) fn mode(&self) -> WindowMode {
        self.mode
    }
}
// ---- (end of position + normal windows) ------------------------------------------------------

// ---- Kavan's sign alignment by a table of joint pairs ---------------------------------------
/// Joints up to which the signed DQS kernels may align signs by a [`SignTable`] (one lookup a
/// lane and slot) instead of gathering every slot's real parts and taking its dot with the
/// pivot's.
pub(crate) const SIGN_JOINTS: usize = 64;

/// Kavan's flip of every ordered pair of a small palette's joints, for one kernel call, as
/// bits: bit `b` of row `a` is set where the real part of joint `b` has a negative dot with
/// joint `a`'s (`a` the pivot; the weight of `b` is then negated). The dot is the signed
/// kernels' own, at the same lane type, the same operations in the same order with joint `b`
/// in the slot's place and `a` in the pivot's (`q3 p3 + (q2 p2 + (q1 p1 + q0 p0))` by
/// `mul_add`, `mul` innermost), and the bit is that vector's `d < 0` (by
/// [`SkinLanes::neg_bits`] of the select the dot version makes), so each bit says what the
/// per-vertex dot says, bit for bit, NaN (never `< 0`) and `±0` included. One `u64` a row
/// ([`SIGN_JOINTS`] = 64 joints): 512 bytes, against the 16 KiB of the `f32` table of `-0.0`
/// and `+0.0` entries this replaced. The rows are private and written only by
/// [`new`](Self::new); bits of joints past the palette are 0 and rows past it are 0.
#[repr(C, align(64))]
pub(crate) struct SignTable {
    bits: [u64; SIGN_JOINTS],
    joints: u32,
}

impl SignTable {
    /// The table of `table`'s joints (at most [`SIGN_JOINTS`] rows, at least one; panics
    /// otherwise), computed at lane type `L`: `J` rows of `J` rounded up to `L::N` dots.
    #[inline(always)]
    pub(crate) fn new<L: Lanes>(table: &[Row]) -> Self {
        let joints = table.len();
        assert!(joints > 0 && joints <= SIGN_JOINTS && L::N <= 16);
        const { assert!(SIGN_JOINTS.is_multiple_of(MAX_LANES) && SIGN_JOINTS <= 64) };
        let mut t = Self {
            bits: [0; SIGN_JOINTS],
            joints: joints as u32,
        };
        // The real parts by field (joints past the palette's zero: a dot of 0, bit 0).
        let mut re = [[0.0f32; SIGN_JOINTS]; 4];
        for (j, r) in table.iter().enumerate() {
            for (f, col) in re.iter_mut().enumerate() {
                col[j] = r.0[f];
            }
        }
        let (zero, neg) = (L::zero(), L::splat(-0.0));
        for (ra, row) in table.iter().zip(t.bits.iter_mut()) {
            let p = [
                L::splat(ra.0[0]),
                L::splat(ra.0[1]),
                L::splat(ra.0[2]),
                L::splat(ra.0[3]),
            ];
            let mut bits = 0u64;
            let mut b = 0;
            // `b + N <= SIGN_JOINTS`: `b` a multiple of `N` (which divides 64) below it.
            while b < joints {
                let q = [
                    L::load(&re[0][b..]),
                    L::load(&re[1][b..]),
                    L::load(&re[2][b..]),
                    L::load(&re[3][b..]),
                ];
                // `align_signs`'s dot: `q` the slot's real part, `p` the pivot's.
                let d = q[3].mul_add(p[3], q[2].mul_add(p[2], q[1].mul_add(p[1], q[0].mul(p[0]))));
                bits |= L::select(d.lt(zero), neg, zero).neg_bits() << b;
                b += L::N;
            }
            *row = bits;
        }
        t
    }
    /// The palette's joints: every staged joint below this has a row, and its bits below
    /// this are its flips.
    #[inline(always)]
    pub(crate) fn joints(&self) -> u32 {
        self.joints
    }
    /// The rows ([`SIGN_JOINTS`] of them; those past the palette's are 0).
    #[inline(always)]
    pub(crate) fn bits(&self) -> &[u64; SIGN_JOINTS] {
        &self.bits
    }
}
// ---- (end of the sign table) ----------------------------------------------------------------

/// One skinning kernel (a slot count and mode of `skinning::kernel`'s walk), run by
/// [`SkinLanes::enter`] at the lane type that enters it.
pub(crate) trait SkinKernel {
    /// The kernel at lane type `L`.
    fn run<L: Lanes>(self);
}

/// The skinning kernels' lane operations (see the module docs).
pub(crate) trait SkinLanes: Copy {
    /// Runs `k` at this lane type in a function of its own (not inlined into the caller),
    /// compiled with this backend's target features: each of a call's kernels (slot count x
    /// mode) is then its own function, so a debug build's stack frame holds one kernel's
    /// locals, not the sum of all of them, and LLVM allocates registers one kernel at a time.
    /// Called only from code already running at this lane type (inside its token's
    /// `#[target_feature]` entry). This version: a plain function boundary.
    #[inline(always)]
    fn enter<K: SkinKernel>(k: K)
    where
        Self: Lanes,
    {
        #[inline(never)]
        fn inner<L: Lanes, K: SkinKernel>(k: K) {
            k.run::<L>();
        }
        inner::<Self, K>(k);
    }
    /// The blended palette row of each of the `N` lanes: `rows[l] = Σ_{s<K} w · row(offs[s][l])`
    /// with `w = sws[s][l]` for fields 0..8 when `SIGNED` (else `ws[s][l]`) and `ws[s][l]` for
    /// fields 8.. (`mul_add` in slot order, the weights broadcast). Without `HI` only fields
    /// 0..8 are blended (a DQ palette of unit scales needs no more); fields 8.. of `rows` are
    /// then left as they are. `st` holds row offsets (`joint * ROW`) at most `st.max()`; the
    /// table must have a row at `st.max()` (checked: a panic otherwise). DQS passes its
    /// sign-aligned weights as `sws` (the dual quaternion's 8 fields) and uses the stored
    /// ones, `ws`, for the scale and 1 (so `rows[l][8] = Σ w s`, `rows[l][9] = Σ w`). This
    /// version indexes (with its bounds checks); the x86 backends load rows unchecked after
    /// the one check of `st.max()`.
    #[allow(
        clippy::needless_range_loop,
        reason = "slot- and lane-indexed parallel arrays"
    )]
    #[inline(always)]
    fn blend_rows<const K: usize, const HI: bool, const SIGNED: bool>(
        table: &[Row],
        st: &Staged,
        rows: &mut [Row; MAX_LANES],
    ) where
        Self: Lanes,
    {
        // Lanes whose field (within the first vector) is below 8 take the signed weight.
        let mut first = [0.0f32; MAX_LANES];
        for (f, x) in first.iter_mut().enumerate() {
            *x = f as f32;
        }
        let low = Self::load(&first).lt(Self::splat(8.0));
        let last = table.len().saturating_sub(1);
        let v = if HI {
            ROW / Self::N
        } else {
            8usize.div_ceil(Self::N)
        };
        let (offs, ws) = (st.offs(), &st.ws);
        let sws = if SIGNED { &st.sws } else { &st.ws };
        for (l, out) in rows.iter_mut().enumerate().take(Self::N) {
            let mut acc = [Self::zero(); ROW];
            for s in 0..K {
                let r = &table[(offs[s][l] as usize / ROW).min(last)].0;
                let (sw, wu) = (Self::splat(sws[s][l]), Self::splat(ws[s][l]));
                for c in 0..v {
                    let wc = if c * Self::N >= 8 {
                        wu
                    } else if (c + 1) * Self::N <= 8 {
                        sw
                    } else {
                        Self::select(low, sw, wu)
                    };
                    acc[c] = Self::load(&r[c * Self::N..]).mul_add(wc, acc[c]);
                }
            }
            for c in 0..v {
                acc[c].store(&mut out.0[c * Self::N..]);
            }
        }
    }
    /// [`blend_rows`](Self::blend_rows) into `rows`, then [`transpose_rows`](Self::transpose_rows):
    /// the blended fields of every lane, one vector a field (fields 8.. not meaningful
    /// without `HI`, nor fields 12.. with it). The AVX2 version keeps the blended rows in
    /// registers (`rows` unused): a 128-bit half of each lane pair's rows, then 4x4
    /// transposes within halves, with the same `mul_add`s in the same order (the same
    /// results).
    #[inline(always)]
    fn blend_fields<const K: usize, const HI: bool, const SIGNED: bool>(
        table: &[Row],
        st: &Staged,
        rows: &mut [Row; MAX_LANES],
    ) -> [Self; ROW]
    where
        Self: Lanes,
    {
        Self::blend_rows::<K, HI, SIGNED>(table, st, rows);
        Self::transpose_rows(rows, HI)
    }
    /// Fields 0..4 (a dual quaternion's real part) of the rows at slot `s`'s offsets in `st`
    /// for each lane, one vector a field (the same check of `st.max()` as
    /// [`blend_rows`](Self::blend_rows)).
    #[inline(always)]
    fn gather_real(table: &[Row], st: &Staged, s: usize) -> [Self; 4]
    where
        Self: Lanes,
    {
        let last = table.len().saturating_sub(1);
        let offs = &st.offs()[s];
        let mut out = [Self::zero(); 4];
        for (f, v) in out.iter_mut().enumerate() {
            let mut b = [0.0f32; MAX_LANES];
            for (x, &o) in b.iter_mut().zip(offs.iter()).take(Self::N) {
                *x = table[(o as usize / ROW).min(last)].0[f];
            }
            *v = Self::load(&b);
        }
        out
    }
    /// Whether the signed DQS kernels use [`align_signs_table`](Self::align_signs_table) on
    /// palettes of up to [`SIGN_JOINTS`] joints (true here and on AVX2; AVX-512 keeps its
    /// hardware gathers of the real parts: a table version is unmeasured there).
    const SIGN_TABLE: bool = true;
    /// Kavan's sign alignment of one staged vector by a [`SignTable`] of the palette the
    /// offsets of `st` index: `st.sws` from `st.ws`, the values the dot version
    /// (`skinning::kernel`'s `align_signs`) gives, bit for bit. Per lane, the pivot is the
    /// first slot with `0 < w`; every later slot's weight is negated (its sign bit flipped)
    /// where the table's bit (pivot joint, slot joint) is set; the pivot and the slots
    /// before it keep theirs. Every joint of `st` must be below `t.joints()` (a panic
    /// otherwise). This version: one lane at a time.
    #[allow(
        clippy::needless_range_loop,
        reason = "slot- and lane-indexed parallel arrays"
    )]
    #[inline(always)]
    fn align_signs_table<const K: usize>(t: &SignTable, st: &mut Staged)
    where
        Self: Lanes,
    {
        let (bits, joints) = (t.bits(), t.joints() as usize);
        for l in 0..Self::N {
            // The pivot's joint, once a slot with `0 < w` was seen.
            let mut pivot: Option<usize> = None;
            for s in 0..K {
                let j = st.offs[s][l] as usize / ROW;
                assert!(j < joints);
                let w = st.ws[s][l];
                let flip = match pivot {
                    Some(a) => bits[a] >> j & 1 == 1,
                    None => false,
                };
                st.sws[s][l] = if flip { -w } else { w };
                if pivot.is_none() && 0.0 < w {
                    pivot = Some(j);
                }
            }
        }
    }
    /// Bit `l` (`l < N`) set where lane `l`'s sign bit is; bits `N..` 0 (`vmovmskps` on x86).
    /// This version: through a stack copy.
    #[inline(always)]
    fn neg_bits(self) -> u64
    where
        Self: Lanes,
    {
        let mut b = [0.0f32; MAX_LANES];
        self.store(&mut b);
        let mut m = 0u64;
        for (l, x) in b.iter().enumerate().take(Self::N) {
            m |= u64::from(x.is_sign_negative()) << l;
        }
        m
    }
    /// Joints up to which this backend's [`lookup`](Self::lookup) runs from registers (by
    /// permutes); 0 when it has no such lookup and the kernels blend rows instead.
    const LOOKUP_JOINTS: usize = 0;
    /// Field `f` of joint `st.offs()[s][l] / ROW` for each lane and slot `s < K` (slots past
    /// `K` zero), from a palette of `joints` joints by field. Indices
    /// must be below `joints` (the kernels clamp them when they stage them); this version
    /// clamps again, the x86 ones
    /// permute registers, so no index reads outside the palette either way.
    /// This version reads one float a lane; AVX-512 and AVX2 load the field's vectors once
    /// and permute them by each slot's index lanes (AVX-512 `vpermt2ps` over pairs of
    /// 16-joint vectors; AVX2 `vpermps` within 8-joint vectors, then blends on index bits).
    ///
    /// `T` is the number of 16-joint blocks the palette spans (1, 2 or 4: `joints` at most 16,
    /// 32 or 64), a constant so the backend's code has no per-field branches.
    #[inline(always)]
    fn lookup<const K: usize, const T: usize>(
        cols: &Columns,
        joints: usize,
        f: usize,
        st: &Staged,
    ) -> [Self; SLOTS]
    where
        Self: Lanes,
    {
        let idx = st.offs();
        let last = joints.clamp(1, COLUMN_JOINTS) - 1;
        let mut out = [Self::zero(); SLOTS];
        for (s, o) in out.iter_mut().enumerate().take(K) {
            let mut b = [0.0f32; MAX_LANES];
            for (x, &j) in b.iter_mut().zip(idx[s].iter()).take(Self::N) {
                *x = cols.0[f][(j as usize / ROW).min(last)];
            }
            *o = Self::load(&b);
        }
        out
    }
    /// `N` rows (lanes) to [`ROW`] vectors: vector `f` holds field `f` of every lane. With
    /// `hi` false only fields 0..8 (the others zero).
    #[inline(always)]
    fn transpose_rows(rows: &[Row; MAX_LANES], hi: bool) -> [Self; ROW]
    where
        Self: Lanes,
    {
        let mut out = [Self::zero(); ROW];
        let fields = if hi { ROW } else { 8 };
        for (f, v) in out.iter_mut().enumerate().take(fields) {
            let mut b = [0.0f32; MAX_LANES];
            for (x, row) in b.iter_mut().zip(rows).take(Self::N) {
                *x = row.0[f];
            }
            *v = Self::load(&b);
        }
        out
    }
    /// Words 0..4 of `N` records `stride` bytes apart in `bytes` (record `l` from byte
    /// `l * stride`), transposed: lane `l` of vector `c` holds the bits of the little-endian
    /// 32-bit word at byte `l * stride + 4 c`, as an `f32` bit pattern (moved, never computed
    /// on). Reads 16 bytes a record. Panics unless `(N - 1) * stride + 16 <= bytes.len()`.
    /// The x86 versions: one unaligned 128-bit load a record and a 4x4 transpose.
    #[inline(always)]
    fn load_words4(bytes: &[u8], stride: usize) -> [Self; 4]
    where
        Self: Lanes,
    {
        assert!((Self::N - 1) * stride + 16 <= bytes.len());
        let mut c = [[0.0f32; MAX_LANES]; 4];
        for l in 0..Self::N {
            let r = &bytes[l * stride..l * stride + 16];
            for (k, col) in c.iter_mut().enumerate() {
                let w = [r[4 * k], r[4 * k + 1], r[4 * k + 2], r[4 * k + 3]];
                col[l] = f32::from_bits(u32::from_le_bytes(w));
            }
        }
        [
            Self::load(&c[0]),
            Self::load(&c[1]),
            Self::load(&c[2]),
            Self::load(&c[3]),
        ]
    }
    /// Lanes `0..m` (`m <= N`) of three vectors as the little-endian `f32`s at bytes
    /// `l * stride + 0..12` of `bytes` (`x, y, z` of record `l`); writes nothing else.
    /// Panics unless `m == 0` or `(m - 1) * stride + 12 <= bytes.len()`. The x86 versions
    /// (whole vectors): a 4x4 transpose and an 8-byte and a 4-byte store a record (no masked
    /// stores, which are slow on AMD's cores).
    #[inline(always)]
    fn store_words3(v: [Self; 3], bytes: &mut [u8], stride: usize, m: usize)
    where
        Self: Lanes,
    {
        store_words3_scalar(v, bytes, stride, m);
    }
    /// As [`store_words3`](Self::store_words3) into floats: lanes `0..m` as
    /// `s[l * stride..][..3]` (`stride` in floats); writes nothing else. Panics unless `m == 0`
    /// or `(m - 1) * stride + 3 <= s.len()`.
    #[inline(always)]
    fn store_floats3(v: [Self; 3], s: &mut [f32], stride: usize, m: usize)
    where
        Self: Lanes,
    {
        super::scatter_strided(v, s, stride, m);
    }
    /// A position and a normal in one 8-float window a record: lanes `0..m` of `p` as
    /// `s[l * stride..][..3]` and of `n` as `s[l * stride + 4..][..3]` (`stride` in floats,
    /// at least 8), the values of two [`store_floats3`](Self::store_floats3) calls. Floats 3
    /// and 7 of each window keep their values; a version may read them and write them back
    /// unchanged in the same store (the AVX2 one: one 32-byte read-modify-write a record,
    /// against four 8- and 4-byte stores). Panics unless `m == 0` or
    /// `(m - 1) * stride + 7 <= s.len()`.
    #[inline(always)]
    fn store_floats3x2(p: [Self; 3], n: [Self; 3], s: &mut [f32], stride: usize, m: usize)
    where
        Self: Lanes,
    {
        if m == 0 {
            return;
        }
        Self::store_floats3(p, s, stride, m);
        Self::store_floats3(n, &mut s[4..], stride, m);
    }
    /// [`store_floats3x2`](Self::store_floats3x2) into the windows a [`WindowPlan`] checked
    /// once a call: lanes `0..m` of `p` as `s[l * plan.stride()..][..3]` and of `n` 4 floats
    /// on, floats 3 and 7 of each window as they were. Panics unless `m == 0` or
    /// `(m - 1) * plan.stride() + 7 <= s.len()`. This version: `store_floats3x2`; the AVX2
    /// one tests only `m` and the plan's span for a whole vector, then takes the store the
    /// plan chose (stride 8, aligned or 16 bytes past a 32-byte boundary, or any stride).
    #[inline(always)]
    fn store_window8(p: [Self; 3], n: [Self; 3], s: &mut [f32], m: usize, plan: &WindowPlan)
    where
        Self: Lanes,
    {
        Self::store_floats3x2(p, n, s, plan.stride(), m);
    }
    // ---- Record stores of the interleaved path ----------------------------------------------
    /// A position and a normal as six consecutive little-endian `f32`s a record: lanes `0..m`
    /// of `p` at bytes `l * stride + 0..12` and of `n` at `l * stride + 12..24` of `bytes`;
    /// writes nothing else. Panics unless `m == 0` or `(m - 1) * stride + 24 <= bytes.len()`.
    /// This version: two [`store_words3`](Self::store_words3); the AVX2 one (whole vectors) a
    /// 16-byte and an 8-byte store a record.
    #[inline(always)]
    fn store_words6(p: [Self; 3], n: [Self; 3], bytes: &mut [u8], stride: usize, m: usize)
    where
        Self: Lanes,
    {
        if m == 0 {
            return;
        }
        Self::store_words3(p, bytes, stride, m);
        Self::store_words3(n, &mut bytes[12..], stride, m);
    }
    // ---- (end of the record stores of the interleaved path) -------------------------------
    // ---- Record checks of the interleaved path ----------------------------------------------
    /// How many leading records of `bytes` (`n` of them, record `l` from byte `l * stride`)
    /// this backend checked and passes: `k` (1 to 4) u8 joint indices at byte `joints`, each
    /// below `palette_len`, and `k` little-endian f32 weights at byte `weights`, each finite
    /// and not negative (-0 passes), one of them at least `f32::MIN_POSITIVE` (stricter than
    /// a sum of at least `f32::MIN_POSITIVE`, never looser). The records from the returned
    /// count on are the caller's to check (all of them when it is 0, a record that fails, or
    /// whole runs that hold one). This version: 0, none checked.
    #[inline(always)]
    fn check_u8_f32(
        bytes: &[u8],
        stride: usize,
        n: usize,
        joints: usize,
        weights: usize,
        k: usize,
        palette_len: usize,
    ) -> usize
    where
        Self: Lanes,
    {
        let _ = (bytes, stride, n, joints, weights, k, palette_len);
        0
    }
    // ---- (end of the record checks of the interleaved path) -------------------------------
    // ---- Record staging of the interleaved path ---------------------------------------------
    /// Slot `s`'s offsets from one word a lane (the bits of `words`, as
    /// [`load_words4`](Self::load_words4) gives them): `min((bits >> shift) & mask, last) *
    /// ROW`, what [`Staged::stage_offsets_bits`] stages from the same words. This version:
    /// through a stack copy; the x86 ones: four integer vector operations.
    #[inline(always)]
    fn stage_offsets_word(st: &mut Staged, s: usize, words: Self, shift: u32, mask: u32)
    where
        Self: Lanes,
    {
        let mut raw = [0.0f32; MAX_LANES];
        words.store(&mut raw);
        st.stage_offsets_bits(s, Self::N, &raw, shift, mask);
    }
    /// `self`, lanes below `f32::MIN_POSITIVE` as `+0` (weights, which are not negative, as a
    /// [`Skin`](crate::skinning::Skin) stores them): `select(self < MIN_POSITIVE, 0, self)`
    /// bit for bit. The x86 versions: a compare and an and-not.
    #[inline(always)]
    fn flush_tiny(self) -> Self
    where
        Self: Lanes,
    {
        Self::select(self.lt(Self::splat(f32::MIN_POSITIVE)), Self::zero(), self)
    }
    // ---- (end of the record staging of the interleaved path) --------------------------------
}

/// [`SkinLanes::store_words3`] one float at a time through a stack buffer.
#[inline(always)]
pub(crate) fn store_words3_scalar<L: Lanes>(v: [L; 3], bytes: &mut [u8], stride: usize, m: usize) {
    let mut c = [[0.0f32; MAX_LANES]; 3];
    for (col, x) in c.iter_mut().zip(v) {
        x.store(col);
    }
    for l in 0..m.min(L::N) {
        let r = &mut bytes[l * stride..l * stride + 12];
        for (k, col) in c.iter().enumerate() {
            r[4 * k..4 * k + 4].copy_from_slice(&col[l].to_le_bytes());
        }
    }
}

/// Floats in a palette row of the skinning kernels (a 3x4 matrix, or a dual quaternion and a
/// scale, padded): one AVX-512 vector.
pub(crate) const ROW: usize = 16;

/// One palette row ([`ROW`] floats), aligned to 64 bytes so that a row is one cache line and
/// an AVX-512 load of it never splits across two.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Row(pub [f32; ROW]);

/// Joints a [`Columns`] palette holds: palettes up to this size are also kept by field, for
/// [`Lanes::lookup`].
pub(crate) const COLUMN_JOINTS: usize = 64;

/// A palette by field: `0[f][j]` is field `f` of joint `j` (joints past the palette's are
/// zero), each field four AVX-512 vectors of 16 joints.
#[derive(Clone, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct Columns(pub [[f32; COLUMN_JOINTS]; ROW]);
