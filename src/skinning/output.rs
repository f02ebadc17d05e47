//! Skinning from a [`Skin`]'s read-only bind data into a separate output buffer laid out as
//! the caller's GPU vertex buffer wants: positions, normals and tangents (`x, y, z, w`, the
//! handedness `w` copied) each at its own offset, one stride, only the attributes asked for.
//!
//! Provides [`OutputLayout`], [`Engine::skin_lbs_into`] / [`Engine::skin_dqs_into`] (a
//! `&mut [f32]`, offsets and stride in floats) and [`Engine::skin_lbs_into_bytes`] /
//! [`Engine::skin_dqs_into_bytes`] (a `&mut [u8]`, in bytes, floats written little-endian,
//! no alignment needed), and the batch calls [`Engine::skin_lbs_batch`] /
//! [`Engine::skin_dqs_batch`] (many instances in one call, split across cores).
//!
//! The layout is checked against the buffer before anything is written (every attribute
//! inside the stride, no two overlapping, the last vertex inside the buffer, with checked
//! arithmetic); nothing between or after the attributes is written. The kernels are the SoA
//! ones; only their last step differs (a strided store instead of a column store), so the
//! results are the SoA call's, bit for bit.

use super::kernel::{with_dq_table, Chunk, Out, Pal, Work};
use super::palette::{DqPalette, MatrixPalette};
use super::skin::{JointIndices, Skin, Weights};
use crate::error::Error;
use crate::kernel::lanes::{Lanes, WindowPlan, MAX_LANES};
use crate::par::{Cost, Split};
use crate::Engine;
use glam::Vec3;

/// Where each skinned attribute goes in every vertex of an output buffer: offsets from the
/// vertex's start and the stride from one vertex to the next, in floats for the `f32` calls
/// ([`Engine::skin_dqs_into`]) and in bytes for the byte calls
/// ([`Engine::skin_dqs_into_bytes`]). `None`: the attribute is not written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct OutputLayout {
    /// From one vertex to the next.
    pub stride: usize,
    /// The skinned position (3 floats).
    pub position: Option<usize>,
    /// The skinned normal (3 floats; the skin needs normals).
    pub normal: Option<usize>,
    /// The skinned tangent (4 floats: `x, y, z` skinned, `w` copied; the skin needs
    /// tangents).
    pub tangent: Option<usize>,
}

impl OutputLayout {
    /// Positions and normals in 8 floats a vertex (`x y z _ nx ny nz _`, offsets 0 and 4,
    /// each attribute 16-byte aligned): a common GPU layout, in floats.
    pub const POSITION_NORMAL_8: OutputLayout = OutputLayout {
        stride: 8,
        position: Some(0),
        normal: Some(4),
        tangent: None,
    };

    /// Checks the layout for `count` vertices of `skin` in a buffer of `len` units (`unit`
    /// bytes a float: 4 for bytes, 1 for floats).
    fn check(&self, skin: &Skin, len: usize, count: usize, unit: usize) -> Result<(), Error> {
        let bad = |m: String| Err(Error::InvalidSkin(format!("output layout: {m}")));
        if self.normal.is_some() && skin.normals.is_none() {
            return bad("normals asked for, but the skin has none".into());
        }
        if self.tangent.is_some() && skin.tangents.is_none() {
            return bad("tangents asked for, but the skin has none".into());
        }
        let fields: [Option<(&str, usize, usize)>; 3] = [
            self.position.map(|o| ("position", o, 3 * unit)),
            self.normal.map(|o| ("normal", o, 3 * unit)),
            self.tangent.map(|o| ("tangent", o, 4 * unit)),
        ];
        let mut end = 0usize;
        for (name, off, size) in fields.iter().flatten().copied() {
            match off.checked_add(size) {
                Some(e) if e <= self.stride => end = end.max(e),
                _ => {
                    return bad(format!(
                        "{name} (at {off}, {size} long) does not fit in the stride of {}",
                        self.stride
                    ))
                }
            }
        }
        for a in 0..3 {
            for b in a + 1..3 {
                if let (Some(x), Some(y)) = (fields[a], fields[b]) {
                    if x.1 < y.1 + y.2 && y.1 < x.1 + x.2 {
                        return bad(format!("{} and {} overlap", x.0, y.0));
                    }
                }
            }
        }
        if count == 0 || end == 0 {
            return Ok(());
        }
        let needed = (count - 1)
            .checked_mul(self.stride)
            .and_then(|v| v.checked_add(end));
        match needed {
            Some(n) if n <= len => Ok(()),
            _ => bad(format!(
                "{count} vertices of stride {} need {} units, the buffer has {len}",
                self.stride,
                needed.map_or("more than usize::MAX".to_string(), |n| n.to_string())
            )),
        }
    }
}

/// A buffer of floats a sink writes: `f32` slots, or bytes written little-endian.
pub(crate) trait Sink: Send + Sized {
    /// Elements (floats or bytes).
    fn units(&self) -> usize;
    /// Elements a float takes.
    const UNIT: usize;
    /// Splits at element `at`.
    fn split(self, at: usize) -> (Self, Self);
    /// `v` at element `at`.
    fn set(&mut self, at: usize, v: f32);
    /// Lanes `0..m` of three vectors as the `x, y, z` of `m` vertices `stride` apart from
    /// element `at`.
    fn store3<L: Lanes>(&mut self, at: usize, stride: usize, m: usize, v: [L; 3]);
    /// A position and a normal 4 floats apart in one 8-float window a vertex (the window
    /// inside the stride): [`store3`](Self::store3) of `p` at `at` and of `n` 4 floats on.
    /// Floats 3 and 7 of each window keep their values (the float buffer's version may read
    /// them and write them back unchanged: see [`SkinLanes::store_floats3x2`]).
    ///
    /// [`SkinLanes::store_floats3x2`]: crate::kernel::lanes::SkinLanes::store_floats3x2
    #[inline(always)]
    fn store3x2<L: Lanes>(&mut self, at: usize, stride: usize, m: usize, p: [L; 3], n: [L; 3]) {
        self.store3(at, stride, m, p);
        self.store3(at + 4 * Self::UNIT, stride, m, n);
    }
    /// This buffer as a [`Window8`] for `n` vertices by `l` (a float buffer whose layout is
    /// one: see there), else itself back.
    fn window8<'s>(self, l: &OutputLayout, n: usize) -> Result<Window8<'s>, Self>
    where
        Self: 's,
    {
        let _ = (l, n);
        Err(self)
    }
}

impl Sink for &mut [f32] {
    const UNIT: usize = 1;
    #[inline(always)]
    fn units(&self) -> usize {
        self.len()
    }
    #[inline]
    fn split(self, at: usize) -> (Self, Self) {
        self.split_at_mut(at.min(self.len()))
    }
    #[inline(always)]
    fn set(&mut self, at: usize, v: f32) {
        self[at] = v;
    }
    #[inline(always)]
    fn store3<L: Lanes>(&mut self, at: usize, stride: usize, m: usize, v: [L; 3]) {
        L::store_floats3(v, &mut self[at..], stride, m);
    }
    #[inline(always)]
    fn store3x2<L: Lanes>(&mut self, at: usize, stride: usize, m: usize, p: [L; 3], n: [L; 3]) {
        L::store_floats3x2(p, n, &mut self[at..], stride, m);
    }
    fn window8<'s>(self, l: &OutputLayout, n: usize) -> Result<Window8<'s>, Self>
    where
        Self: 's,
    {
        let first = |at: usize| self.as_ptr() as usize + at.saturating_mul(4);
        match Window8::offset(l).and_then(|at| Some((at, WindowPlan::new(l.stride, first(at))?))) {
            Some((at, plan)) => Ok(Window8 {
                buf: self,
                plan,
                at,
                n,
            }),
            None => Err(self),
        }
    }
}

impl Sink for &mut [u8] {
    const UNIT: usize = 4;
    #[inline(always)]
    fn units(&self) -> usize {
        self.len()
    }
    #[inline]
    fn split(self, at: usize) -> (Self, Self) {
        self.split_at_mut(at.min(self.len()))
    }
    #[inline(always)]
    fn set(&mut self, at: usize, v: f32) {
        self[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }
    #[inline(always)]
    fn store3<L: Lanes>(&mut self, at: usize, stride: usize, m: usize, v: [L; 3]) {
        L::store_words3(v, &mut self[at..], stride, m);
    }
    // `store3x2`: the default, two 3-float stores (a mapped GPU buffer is often
    // write-combining memory, where reading the padding back would be slow).
}

/// Skinned vertices into a caller's buffer by an [`OutputLayout`] (checked before this is
/// made, for `n` vertices).
pub(crate) struct Strided<S> {
    pub buf: S,
    pub l: OutputLayout,
    pub n: usize,
}

impl<S: Sink> Split for Strided<S> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mid = mid.min(self.n);
        let (a, b) = self.buf.split(mid.saturating_mul(self.l.stride));
        (
            Strided {
                buf: a,
                l: self.l,
                n: mid,
            },
            Strided {
                buf: b,
                l: self.l,
                n: self.n - mid,
            },
        )
    }
}

impl<S: Sink> Strided<S> {
    /// Whether the position and the normal share one 8-float window a vertex (the normal 4
    /// floats after the position, the window inside the stride, no tangent inside it), so
    /// [`Sink::store3x2`] may write both.
    #[inline(always)]
    fn pos_nrm_window(&self) -> bool {
        let u = S::UNIT;
        match (self.l.position, self.l.normal) {
            (Some(o), Some(q)) => {
                let end = o.saturating_add(8 * u);
                q.checked_sub(o) == Some(4 * u)
                    && end <= self.l.stride
                    && self
                        .l
                        .tangent
                        .is_none_or(|t| t.saturating_add(4 * u) <= o || t >= end)
            }
            _ => false,
        }
    }
}

impl<S: Sink> Out for Strided<S> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.n
    }
    #[inline(always)]
    fn normals(&self) -> bool {
        self.l.normal.is_some()
    }
    #[inline(always)]
    fn tangents(&self) -> bool {
        self.l.tangent.is_some()
    }
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], t: [L; 4]) {
        let (m, st) = (end - i, self.l.stride);
        let base = i * st;
        let u = S::UNIT;
        match (self.l.position, self.l.normal) {
            (Some(o), Some(_)) if self.pos_nrm_window() => {
                self.buf.store3x2(base + o, st, m, p, n);
            }
            (po, no) => {
                if let Some(o) = po {
                    self.buf.store3(base + o, st, m, p);
                }
                if let Some(o) = no {
                    self.buf.store3(base + o, st, m, n);
                }
            }
        }
        if let Some(o) = self.l.tangent {
            self.buf.store3(base + o, st, m, [t[0], t[1], t[2]]);
            let mut w = [0.0f32; MAX_LANES];
            t[3].store(&mut w);
            for (l, x) in w.iter().enumerate().take(m) {
                self.buf.set(base + l * st + o + 3 * u, *x);
            }
        }
    }
    fn put_one(&mut self, i: usize, p: Vec3, n: Option<Vec3>, t: Option<[f32; 4]>) {
        let base = i * self.l.stride;
        let u = S::UNIT;
        if let Some(o) = self.l.position {
            for c in 0..3 {
                self.buf.set(base + o + c * u, p[c]);
            }
        }
        if let (Some(o), Some(n)) = (self.l.normal, n) {
            for c in 0..3 {
                self.buf.set(base + o + c * u, n[c]);
            }
        }
        if let (Some(o), Some(t)) = (self.l.tangent, t) {
            for (c, x) in t.iter().enumerate() {
                self.buf.set(base + o + c * u, *x);
            }
        }
    }
    super::kernel::cursor_is_self!();
}

/// Skinned positions and normals into a float buffer whose layout puts the normal 4 floats
/// after the position in one 8-float window inside the stride, without tangents (as
/// [`OutputLayout::POSITION_NORMAL_8`]): [`Strided`] with the layout decided once a call, not
/// a vector, so a kernel's store is the window store and nothing else.
pub(crate) struct Window8<'a> {
    buf: &'a mut [f32],
    /// The stride and the store, chosen once a call.
    plan: WindowPlan,
    /// The position's offset (the normal's is 4 more).
    at: usize,
    n: usize,
}

impl Window8<'_> {
    /// The position's offset when `l` is such a window.
    fn offset(l: &OutputLayout) -> Option<usize> {
        match (l.position, l.normal, l.tangent) {
            (Some(o), Some(q), None)
                if q.checked_sub(o) == Some(4)
                    && o.checked_add(8).is_some_and(|e| e <= l.stride) =>
            {
                Some(o)
            }
            _ => None,
        }
    }
}

impl Split for Window8<'_> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mid = mid.min(self.n);
        let cut = mid.saturating_mul(self.plan.stride()).min(self.buf.len());
        let (a, b) = self.buf.split_at_mut(cut);
        let (plan, at) = (self.plan, self.at);
        (
            Window8 {
                buf: a,
                plan,
                at,
                n: mid,
            },
            Window8 {
                buf: b,
                plan,
                at,
                n: self.n - mid,
            },
        )
    }
}

impl Out for Window8<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.n
    }
    #[inline(always)]
    fn normals(&self) -> bool {
        true
    }
    #[inline(always)]
    fn tangents(&self) -> bool {
        false
    }
    #[inline(always)]
    fn put<L: Lanes>(&mut self, i: usize, end: usize, p: [L; 3], n: [L; 3], _t: [L; 4]) {
        let at = i * self.plan.stride() + self.at;
        L::store_window8(p, n, &mut self.buf[at..], end - i, &self.plan);
    }
    fn put_one(&mut self, i: usize, p: Vec3, n: Option<Vec3>, _t: Option<[f32; 4]>) {
        let at = i * self.plan.stride() + self.at;
        self.buf[at..at + 3].copy_from_slice(&p.to_array());
        if let Some(n) = n {
            self.buf[at + 4..at + 7].copy_from_slice(&n.to_array());
        }
    }
    super::kernel::cursor_is_self!();
}

/// What one output vertex costs the parallel decision: the SoA call's arithmetic (see
/// `engine.rs`) and the bytes of the bind data read plus the layout's stride written.
fn cost(pal: Pal<'_>, stride_bytes: usize) -> Cost {
    let base = match pal {
        Pal::Lbs(_) => super::engine::LBS_COST,
        Pal::Dqs(..) => super::engine::DQS_COST,
    };
    Cost {
        bytes: (44 + stride_bytes).min(u32::MAX as usize) as u32,
        ns: base.ns,
    }
}

/// The checks every call shares: the palette covers the skin, the layout fits the buffer.
pub(crate) fn check(
    skin: &Skin,
    palette_len: usize,
    l: &OutputLayout,
    units: usize,
    unit: usize,
) -> Result<(), Error> {
    if skin.joint_bound > palette_len {
        return Err(Error::JointOutOfRange {
            joint: skin.joint_bound - 1,
            palette_len,
        });
    }
    l.check(skin, units, skin.len(), unit)
}

/// The chunk of a whole skin writing into `out` (set-up once a call, outside the kernels).
#[inline]
fn chunk<'a, I, W, O>(skin: &'a Skin, j: &'a [I], w: &'a [W], out: O) -> Chunk<'a, I, W, O> {
    let n = skin.len();
    let k = skin.influences;
    let slot = |s: usize| s.min(k - 1) * n;
    Chunk {
        pos: skin.positions.columns(),
        nrm: skin.normals.as_ref().map(crate::Points::columns),
        tan: skin.tangents.as_ref().map(|(p, w)| {
            let [x, y, z] = p.columns();
            [x, y, z, &w[..]]
        }),
        idx: core::array::from_fn(|s| &j[slot(s)..slot(s) + n]),
        w: core::array::from_fn(|s| &w[slot(s)..slot(s) + n]),
        out,
    }
}

/// Calls `$body` with `$j` and `$w` bound to the skin's typed index and weight columns.
macro_rules! with_columns {
    ($skin:expr, |$j:ident, $w:ident| $body:expr) => {
        match (&$skin.joints, &$skin.weights) {
            (JointIndices::U8($j), Weights::F32($w)) => $body,
            (JointIndices::U8($j), Weights::Unorm8($w)) => $body,
            (JointIndices::U8($j), Weights::Unorm16($w)) => $body,
            (JointIndices::U16($j), Weights::F32($w)) => $body,
            (JointIndices::U16($j), Weights::Unorm8($w)) => $body,
            (JointIndices::U16($j), Weights::Unorm16($w)) => $body,
        }
    };
}

impl Engine {
    /// LBS of `skin` (as [`skin_lbs`](Self::skin_lbs), the same results bit for bit) into a
    /// caller's float buffer: vertex `i`'s attributes at `out[i * stride + offset..]` by
    /// `layout` (in floats). Nothing else in `out` is written.
    ///
    /// Errors (before anything is written): [`Error::InvalidSkin`] for a layout whose
    /// attributes overlap or leave the stride, a buffer too short for the skin's vertices,
    /// normals or tangents asked of a skin without them; [`Error::JointOutOfRange`] when the
    /// palette has fewer joints than the skin uses.
    ///
    /// ```
    /// use dualquat::skinning::{MatrixPalette, OutputLayout, Skin};
    /// use dualquat::Engine;
    /// use glam::{Affine3A, Vec3};
    /// let skin = Skin::builder(&[Vec3::X, Vec3::Y])
    ///     .normals(&[Vec3::Z, Vec3::Z])
    ///     .joints_u8(&[[0; 4], [0; 4]])
    ///     .weights_f32(&[[1.0, 0.0, 0.0, 0.0]; 2])
    ///     .influences(1)
    ///     .build(1)?;
    /// let pal = MatrixPalette::from_affines(&[Affine3A::from_translation(Vec3::Z)]);
    /// let mut vb = vec![0.0f32; 16]; // x y z _ nx ny nz _, twice
    /// Engine::new().skin_lbs_into(&skin, &pal, &mut vb, &OutputLayout::POSITION_NORMAL_8)?;
    /// assert_eq!(&vb[8..11], &[0.0, 1.0, 1.0]); // vertex 1's position: Y moved by +Z
    /// assert_eq!(&vb[12..15], &[0.0, 0.0, 1.0]); // its normal
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn skin_lbs_into(
        &self,
        skin: &Skin,
        palette: &MatrixPalette,
        out: &mut [f32],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.skin_into(skin, Pal::Lbs(palette), palette.len(), out, layout)
    }

    /// DQS of `skin` (as [`skin_dqs`](Self::skin_dqs), bit for bit) into a caller's float
    /// buffer; as [`skin_lbs_into`](Self::skin_lbs_into).
    pub fn skin_dqs_into(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        out: &mut [f32],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.skin_dqs_into_any(skin, palette, out, layout)
    }

    /// [`skin_lbs_into`](Self::skin_lbs_into) into a byte buffer (a mapped GPU vertex
    /// buffer): `layout` in bytes, floats written little-endian at any alignment.
    pub fn skin_lbs_into_bytes(
        &self,
        skin: &Skin,
        palette: &MatrixPalette,
        out: &mut [u8],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.skin_into(skin, Pal::Lbs(palette), palette.len(), out, layout)
    }

    /// [`skin_dqs_into`](Self::skin_dqs_into) into a byte buffer; as
    /// [`skin_lbs_into_bytes`](Self::skin_lbs_into_bytes).
    pub fn skin_dqs_into_bytes(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        out: &mut [u8],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.skin_dqs_into_any(skin, palette, out, layout)
    }

    fn skin_into<S: Sink>(
        &self,
        skin: &Skin,
        pal: Pal<'_>,
        palette_len: usize,
        out: S,
        l: &OutputLayout,
    ) -> Result<(), Error> {
        check(skin, palette_len, l, out.units(), S::UNIT)?;
        self.skin_into_checked(skin, pal, out, l);
        Ok(())
    }

    /// DQS's [`skin_into`](Self::skin_into): the palette's table as the skin needs it
    /// ([`with_dq_table`]).
    fn skin_dqs_into_any<S: Sink>(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        out: S,
        l: &OutputLayout,
    ) -> Result<(), Error> {
        check(skin, palette.len(), l, out.units(), S::UNIT)?;
        self.skin_dqs_into_checked(skin, palette, out, l);
        Ok(())
    }

    /// [`skin_dqs_into_any`](Self::skin_dqs_into_any) once the checks have passed.
    fn skin_dqs_into_checked<S: Sink>(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        out: S,
        l: &OutputLayout,
    ) {
        let cols = self.backend() == crate::Backend::Avx512;
        with_dq_table(palette, skin, cols, |pal| {
            self.skin_into_checked(skin, pal, out, l);
        });
    }

    /// [`skin_into`](Self::skin_into) once the checks have passed.
    fn skin_into_checked<S: Sink>(&self, skin: &Skin, pal: Pal<'_>, out: S, l: &OutputLayout) {
        let n = skin.len();
        if n == 0 {
            return;
        }
        let k = skin.influences;
        let cost = cost(pal, l.stride * 4 / S::UNIT);
        match out.window8(l, n) {
            Ok(o) => with_columns!(skin, |j, w| {
                self.run(chunk(skin, j, w, o), n, cost, |c| Work { pal, k, chunk: c })
            }),
            Err(out) => {
                let o = Strided { buf: out, l: *l, n };
                with_columns!(skin, |j, w| {
                    self.run(chunk(skin, j, w, o), n, cost, |c| Work { pal, k, chunk: c })
                });
            }
        }
    }
}

/// One instance of a batch: its palette, its skin and its output buffer (floats, laid out by
/// the batch's [`OutputLayout`]).
#[derive(Debug)]
pub struct BatchItem<'a, P> {
    /// The instance's palette.
    pub palette: &'a P,
    /// Its skin (instances may share one).
    pub skin: &'a Skin,
    /// Where its skinned vertices go.
    pub out: &'a mut [f32],
}

/// A run of batch items, split at an item index.
struct Items<'s, 'a, P>(&'s mut [BatchItem<'a, P>]);

impl<P: Sync> Split for Items<'_, '_, P> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at_mut(mid.min(self.0.len()));
        (Items(a), Items(b))
    }
}

/// A palette of a batch item: its joints, its per-vertex cost, and one call whose checks
/// ([`check`]) have passed (also the frame batches' skinning, `pose::FromLocal`).
pub(crate) trait AsPal: Sync {
    fn len(&self) -> usize;
    fn cost(&self, stride_bytes: usize) -> Cost;
    fn skin_checked(&self, e: &Engine, skin: &Skin, out: &mut [f32], l: &OutputLayout);
}

impl AsPal for MatrixPalette {
    fn len(&self) -> usize {
        MatrixPalette::len(self)
    }
    fn cost(&self, stride_bytes: usize) -> Cost {
        cost(Pal::Lbs(self), stride_bytes)
    }
    fn skin_checked(&self, e: &Engine, skin: &Skin, out: &mut [f32], l: &OutputLayout) {
        e.skin_into_checked(skin, Pal::Lbs(self), out, l);
    }
}

impl AsPal for DqPalette {
    fn len(&self) -> usize {
        DqPalette::len(self)
    }
    fn cost(&self, stride_bytes: usize) -> Cost {
        cost(Pal::dqs(self), stride_bytes)
    }
    fn skin_checked(&self, e: &Engine, skin: &Skin, out: &mut [f32], l: &OutputLayout) {
        e.skin_dqs_into_checked(skin, self, out, l);
    }
}

impl Engine {
    /// LBS of many instances in one call: item `i`'s skin by its palette into its buffer, by
    /// one `layout` (in floats), each result the one of
    /// [`skin_lbs_into`](Self::skin_lbs_into) on that item, bit for bit. The items are shared
    /// across cores by the engine's time-based policy (so 100 small characters, each below
    /// the parallel threshold, use every core).
    ///
    /// Errors (before anything is written): as [`skin_lbs_into`](Self::skin_lbs_into), for
    /// the first item that fails, wrapped with its index in [`Error::InvalidSkin`]'s message
    /// or as [`Error::JointOutOfRange`].
    pub fn skin_lbs_batch(
        &self,
        items: &mut [BatchItem<'_, MatrixPalette>],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.batch(items, layout)
    }

    /// DQS of many instances in one call; as [`skin_lbs_batch`](Self::skin_lbs_batch).
    pub fn skin_dqs_batch(
        &self,
        items: &mut [BatchItem<'_, DqPalette>],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.batch(items, layout)
    }

    fn batch<P: AsPal>(
        &self,
        items: &mut [BatchItem<'_, P>],
        l: &OutputLayout,
    ) -> Result<(), Error> {
        let mut vertices = 0usize;
        for (i, it) in items.iter().enumerate() {
            check(it.skin, it.palette.len(), l, it.out.len(), 1).map_err(|e| match e {
                Error::InvalidSkin(m) => Error::InvalidSkin(format!("batch item {i}: {m}")),
                e => e,
            })?;
            vertices = vertices.saturating_add(it.skin.len());
        }
        if items.is_empty() {
            return Ok(());
        }
        // One item's cost for the parallel decision: the mean item's vertices at the
        // per-vertex cost.
        let per = vertices as f64 / items.len() as f64;
        let v = items[0].palette.cost(l.stride * 4);
        let c = Cost {
            bytes: (per * f64::from(v.bytes)).min(f64::from(u32::MAX)) as u32,
            ns: (per * f64::from(v.ns)) as f32,
        };
        // The items are shared across cores; each is then one serial call of its own (one
        // dispatch an item: the same code as the one-instance call, so the same results).
        let n = items.len();
        let one = self.serial();
        crate::par::run_grain(Items(items), n, 1, self.policy(), c, &|part: Items<
            '_,
            '_,
            P,
        >| {
            for it in part.0.iter_mut() {
                it.palette.skin_checked(&one, it.skin, &mut *it.out, l);
            }
        });
        Ok(())
    }
}
