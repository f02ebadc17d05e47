//! Joint palettes: [`MatrixPalette`] (LBS) and [`DqPalette`] (DQS).
//!
//! Provides: both palettes with their scalar form (for the reference) and a flat table the
//! SIMD kernels read (one 64-byte [`Row`] per joint, and [`Columns`] by field for palettes of
//! up to [`COLUMN_JOINTS`] joints), the
//! rigidity test that picks how LBS transforms normals, and the polar decomposition that
//! turns joint matrices into dual quaternions plus a uniform scale.

use crate::error::Error;
use crate::kernel::lanes::{Columns, Row, COLUMN_JOINTS};
use crate::DualQuat;
use glam::{Affine3A, DMat3, DQuat, DVec3, Quat, Vec3};

/// Floats per joint in the SIMD tables (one AVX-512 vector): LBS rows hold the 3x4 matrix
/// `[A | t]` row-major, then zeros; DQS rows the dual quaternion (glam order: real xyzw, dual
/// xyzw), the joint's uniform scale, 1 (the weight sum), then zeros.
pub(crate) const STRIDE: usize = crate::kernel::lanes::ROW;

/// Tolerance of the rigidity and uniform-scale tests, relative to the joint's scale.
pub const JOINT_TOLERANCE: f64 = 1e-3;

/// Joint matrices for linear-blend skinning: `M_j` as [`Affine3A`], plus a row-major 3x4
/// table for the SIMD kernels.
///
/// [`is_rigid`](Self::is_rigid) (every 3x3 part orthonormal with determinant +1 within
/// [`JOINT_TOLERANCE`]) decides how LBS transforms normals: with the blended matrix `A` itself
/// when the palette is rigid, with its cofactor matrix `det(A) A⁻ᵀ` (the inverse transpose,
/// scaled by the determinant: the same directions, no division) when it is not. Skinned
/// normals are not renormalised.
#[derive(Clone, Debug)]
pub struct MatrixPalette {
    pub(crate) mats: Vec<Affine3A>,
    pub(crate) table: Vec<Row>,
    /// The table by field, for palettes of up to [`COLUMN_JOINTS`] joints.
    pub(crate) cols: Option<Box<Columns>>,
    pub(crate) rigid: bool,
    /// Every matrix finite: a kernel may then skip a vector's slots whose weights are all
    /// zero (`0 · x` adds no bit to a blend only where `x` is finite).
    pub(crate) finite: bool,
    /// Model space of the last `update_from_local` (kept, so later updates allocate
    /// nothing).
    pub(crate) model: Vec<Affine3A>,
}

impl MatrixPalette {
    /// The palette of these joint matrices.
    #[must_use]
    pub fn from_affines(mats: &[Affine3A]) -> Self {
        let mut p = Self {
            mats: Vec::new(),
            table: Vec::new(),
            cols: None,
            rigid: true,
            finite: true,
            model: Vec::new(),
        };
        p.update_from_affines(mats);
        p
    }

    /// `n` joints (their contents set by [`set`](Self::set) before [`finish`](Self::finish));
    /// allocates only when `n` grows.
    pub(crate) fn resize(&mut self, n: usize) {
        self.mats.resize(n, Affine3A::IDENTITY);
        self.table.resize(n, Row([0.0; STRIDE]));
        resize_columns(&mut self.cols, n);
    }

    /// Joint `j`'s matrix and table row.
    #[inline]
    pub(crate) fn set(&mut self, j: usize, m: &Affine3A) {
        let (c, t) = (m.matrix3, m.translation);
        let row = &mut self.table[j].0;
        *row = [0.0; STRIDE];
        for r in 0..3 {
            row[4 * r..4 * r + 4].copy_from_slice(&[c.x_axis[r], c.y_axis[r], c.z_axis[r], t[r]]);
        }
        self.mats[j] = *m;
    }

    /// The columns and the rigidity test, once every joint is set.
    pub(crate) fn finish(&mut self) {
        self.rigid = self.mats.iter().all(is_rotation);
        self.finite = self.mats.iter().all(Affine3A::is_finite);
        fill_columns(&mut self.cols, &self.table);
    }

    /// Joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.mats.len()
    }

    /// `true` when the palette has no joints.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.mats.is_empty()
    }

    /// `true` when every joint is a rotation plus translation: LBS then transforms normals by
    /// the blended matrix, else by its cofactor (inverse-transpose) matrix.
    #[must_use]
    pub fn is_rigid(&self) -> bool {
        self.rigid
    }

    /// The joint matrices.
    #[must_use]
    pub fn matrices(&self) -> &[Affine3A] {
        &self.mats
    }
}

impl From<&[Affine3A]> for MatrixPalette {
    fn from(m: &[Affine3A]) -> Self {
        Self::from_affines(m)
    }
}

fn is_rotation(m: &Affine3A) -> bool {
    let a = DMat3::from_cols(
        m.matrix3.x_axis.as_dvec3(),
        m.matrix3.y_axis.as_dvec3(),
        m.matrix3.z_axis.as_dvec3(),
    );
    let e = a.transpose() * a - DMat3::IDENTITY;
    let err =
        e.x_axis.abs().max_element() + e.y_axis.abs().max_element() + e.z_axis.abs().max_element();
    err <= JOINT_TOLERANCE && a.determinant() > 0.0
}

/// Joints for dual-quaternion skinning: a unit dual quaternion and a uniform scale `s_j` per
/// joint (`M_j v = q_j(s_j v)`: the scale is applied before the rotation), plus a table for
/// the SIMD kernels.
#[derive(Clone, Debug)]
pub struct DqPalette {
    pub(crate) dqs: Vec<DualQuat>,
    pub(crate) scales: Vec<f32>,
    pub(crate) table: Vec<Row>,
    /// The table by field, for palettes of up to [`COLUMN_JOINTS`] joints.
    pub(crate) cols: Option<Box<Columns>>,
    pub(crate) unit_scale: bool,
    /// Every pair of the table's (canonical) real parts has a dot above [`COHERENT_MIN_DOT`]:
    /// Kavan's sign alignment then never flips anything, and the kernels skip it.
    pub(crate) coherent: bool,
    /// Each joint's dual quaternion and scale while an update decomposes them (kept, so
    /// later updates of as many joints allocate nothing).
    pub(crate) scratch: Vec<(DualQuat, f32)>,
    /// Model space of the last [`update_from_local`](Self::update_from_local) (kept, as
    /// `scratch`).
    pub(crate) model: Vec<Sim>,
    /// Model space as matrices, for the same call when a scale is not uniform.
    pub(crate) model_mats: Vec<Affine3A>,
}

/// A similarity transform: a uniform scale, then a rotation, then a translation
/// (`v -> r (s v) + t`). Composes without matrices: what the pose pipeline's fast path keeps
/// per joint when every scale is uniform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sim {
    pub r: Quat,
    pub t: Vec3,
    pub s: f32,
}

impl Sim {
    /// `self · o` (first `o`, then `self`).
    #[inline]
    pub(crate) fn mul(&self, o: &Sim) -> Sim {
        Sim {
            r: self.r * o.r,
            t: self.r * (o.t * self.s) + self.t,
            s: self.s * o.s,
        }
    }
}

/// The smallest dot of two canonical real parts for which [`DqPalette`] counts them as one
/// hemisphere: far above the rounding of an `f32` dot (about 1e-7), so the reference's
/// sign test (`dot < 0`, any summation order) gives the same answer as the table's.
pub(crate) const COHERENT_MIN_DOT: f32 = 1e-4;

/// Palettes of more joints skip the pairwise test (it costs `J² / 2` dots a palette) and
/// always take the sign-aligning kernel.
pub(crate) const COHERENT_MAX_JOINTS: usize = 1024;

impl DqPalette {
    /// The palette of these rigid motions (scale 1). Each is normalised (the dual-number
    /// norm) so the kernels see unit dual quaternions; a zero or non-finite one is
    /// [`Error::UnsupportedJoint`].
    pub fn from_dual_quats(q: &[DualQuat]) -> Result<Self, Error> {
        let mut p = Self::empty();
        p.scratch.reserve(q.len());
        for (j, d) in q.iter().enumerate() {
            let n = d.try_normalize().ok_or(Error::UnsupportedJoint {
                joint: j,
                reason: "zero or non-finite dual quaternion",
            })?;
            p.scratch.push((n, 1.0));
        }
        p.build();
        Ok(p)
    }

    /// The palette of these joint matrices: each 3x3 part is split by the polar decomposition
    /// `A = R S` (R the nearest rotation); `S` must be `s I` (a uniform scale) within
    /// [`JOINT_TOLERANCE`], `s` being the mean singular value (exactly 1 when within 4 f32
    /// epsilons of 1: a rotation rounded to f32).
    ///
    /// Errors, naming the joint ([`Error::UnsupportedJoint`]): a reflection (`det A < 0`), a
    /// singular or non-finite matrix, a non-uniform scale or shear.
    pub fn from_affines(mats: &[Affine3A]) -> Result<Self, Error> {
        let mut p = Self::empty();
        p.update_from_affines(mats)?;
        Ok(p)
    }

    fn empty() -> Self {
        Self {
            dqs: Vec::new(),
            scales: Vec::new(),
            table: Vec::new(),
            cols: None,
            unit_scale: true,
            coherent: true,
            scratch: Vec::new(),
            model: Vec::new(),
            model_mats: Vec::new(),
        }
    }

    /// Sets the palette to the `n` matrices `m(0..n)`: every joint decomposed first (into the
    /// scratch buffer, so an error leaves the palette as it was), then the table rebuilt in
    /// place. Allocates only when `n` grows.
    pub(crate) fn update_with(
        &mut self,
        n: usize,
        m: impl Fn(usize) -> Affine3A,
    ) -> Result<(), Error> {
        self.scratch.clear();
        for j in 0..n {
            let a = m(j);
            let (r, s) = polar_rotation_scale(&a)
                .map_err(|reason| Error::UnsupportedJoint { joint: j, reason })?;
            self.scratch.push((
                DualQuat::from_rotation_translation(r, Vec3::from(a.translation)),
                s,
            ));
        }
        self.build();
        Ok(())
    }

    /// The table from the scratch buffer's joints. It holds each joint in its canonical sign:
    /// negated where its real part has a negative dot with joint 0's (`q` and `-q` are the
    /// same motion, and Kavan's blend gives the same motion whichever sign a joint is stored
    /// with, because it aligns every influence to the vertex's pivot).
    /// [`coherent`](Self::coherent) then records whether every pair of canonical joints lies
    /// in one hemisphere.
    pub(crate) fn build(&mut self) {
        let n = self.scratch.len();
        // Written in place (the lengths change only when the joint count does): one pass,
        // no push.
        self.dqs.resize(n, DualQuat::IDENTITY);
        self.scales.resize(n, 1.0);
        self.table.resize(n, Row([0.0; STRIDE]));
        let r0 = self.scratch.first().map_or(Quat::IDENTITY, |q| q.0.real);
        let mut unit = true;
        for (((&(q, s), d), sc), row) in self
            .scratch
            .iter()
            .zip(self.dqs.iter_mut())
            .zip(self.scales.iter_mut())
            .zip(self.table.iter_mut())
        {
            *d = q;
            *sc = s;
            unit &= s == 1.0;
            let q = if q.real.dot(r0) < 0.0 { -q } else { q };
            let (a, b) = (q.real, q.dual);
            *row = Row([
                a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w, s, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            ]);
        }
        self.unit_scale = unit;
        self.coherent = coherent(&self.table);
        resize_columns(&mut self.cols, n);
        fill_columns(&mut self.cols, &self.table);
    }

    /// `true` when every pair of joints, each taken with the sign whose real part points the
    /// way of joint 0's, has a real-part dot above 1e-4 (palettes of up to 1024 joints; larger
    /// ones count as not coherent). Then Kavan's sign alignment flips nothing in the table's
    /// signs and DQS runs without it (the same results; about the cost of LBS); otherwise
    /// every vertex aligns its influences to its pivot with lane selects.
    #[must_use]
    pub fn is_coherent(&self) -> bool {
        self.coherent
    }

    /// Joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.dqs.len()
    }

    /// `true` when the palette has no joints.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.dqs.is_empty()
    }

    /// The joints' unit dual quaternions.
    #[must_use]
    pub fn dual_quats(&self) -> &[DualQuat] {
        &self.dqs
    }

    /// The joints' uniform scales (exactly 1 for a joint whose matrix is a rotation to within
    /// 4 f32 epsilons: a rig without scales blends as one of unit scales).
    #[must_use]
    pub fn scales(&self) -> &[f32] {
        &self.scales
    }
}

/// Whether a kernel on this CPU reads palettes by field: only the AVX-512 one does
/// (`SkinLanes::LOOKUP_JOINTS`: 0 for AVX2 and the portable backend, whose kernels blend
/// rows). Elsewhere the palettes keep no columns, and their updates skip filling them.
fn columns_read() -> bool {
    crate::Backend::Avx512.is_available()
}

/// Keeps a by-field table for palettes of up to [`COLUMN_JOINTS`] joints (allocated once)
/// where a kernel on this CPU reads it ([`columns_read`]).
fn resize_columns(cols: &mut Option<Box<Columns>>, n: usize) {
    if n > COLUMN_JOINTS || !columns_read() {
        *cols = None;
    } else if cols.is_none() {
        *cols = Some(Box::new(Columns([[0.0; COLUMN_JOINTS]; STRIDE])));
    }
}

/// The table by field (`cols[f][j] = table[j][f]`, zero past the table's joints).
fn fill_columns(cols: &mut Option<Box<Columns>>, table: &[Row]) {
    if let Some(c) = cols.as_mut() {
        // `resize_columns` keeps columns only for tables of up to COLUMN_JOINTS joints.
        let n = table.len().min(COLUMN_JOINTS);
        for (j, r) in table[..n].iter().enumerate() {
            for (f, x) in r.0.iter().enumerate() {
                c.0[f][j] = *x;
            }
        }
        for col in &mut c.0 {
            col[n..].fill(0.0);
        }
    }
}

/// [`DqPalette::is_coherent`] of a table: every pair of real parts with a dot above
/// [`COHERENT_MIN_DOT`] (no allocation: it runs on every palette update).
#[allow(
    clippy::needless_range_loop,
    reason = "slot- and lane-indexed parallel arrays"
)]
fn coherent(table: &[Row]) -> bool {
    let n = table.len();
    if n > COHERENT_MAX_JOINTS {
        return false;
    }
    if n <= COHERENT_COLUMNS {
        return coherent_by_columns(table);
    }
    (0..n).all(|a| {
        let q = &table[a].0;
        let mut bad = false;
        for r in &table[a + 1..] {
            let b = &r.0;
            let d = q[0] * b[0] + q[1] * b[1] + q[2] * b[2] + q[3] * b[3];
            bad |= d <= COHERENT_MIN_DOT;
        }
        !bad
    })
}

/// Palettes of up to this many joints take [`coherent_by_columns`].
const COHERENT_COLUMNS: usize = 64;

/// [`coherent`] of a table of up to [`COHERENT_COLUMNS`] joints: the real parts copied into
/// four stack columns first, so each joint's dots with the later ones are one loop over
/// contiguous floats (vectorised), each dot summed in the same order as [`coherent`]'s (the
/// same answer, bit for bit).
#[allow(
    clippy::needless_range_loop,
    reason = "field- and joint-indexed parallel arrays"
)]
fn coherent_by_columns(table: &[Row]) -> bool {
    let n = table.len().min(COHERENT_COLUMNS);
    let mut c = [[0.0f32; COHERENT_COLUMNS]; 4];
    for (j, r) in table[..n].iter().enumerate() {
        for f in 0..4 {
            c[f][j] = r.0[f];
        }
    }
    let [x, y, z, w] = &c;
    (0..n).all(|a| {
        let (qx, qy, qz, qw) = (x[a], y[a], z[a], w[a]);
        let mut bad = false;
        for b in a + 1..n {
            let d = qx * x[b] + qy * y[b] + qz * z[b] + qw * w[b];
            bad |= d <= COHERENT_MIN_DOT;
        }
        !bad
    })
}

/// The nearest rotation of `m`'s 3x3 part and its uniform scale (the mean singular value),
/// computed in f64 by Higham's iteration `X ← (X + X⁻ᵀ) / 2`, or why there is none. A scale
/// within [`UNIT_SCALE_EPS`] f32 epsilons of 1 is returned as exactly 1 (see there).
pub(crate) fn polar_rotation_scale(m: &Affine3A) -> Result<(Quat, f32), &'static str> {
    let a = DMat3::from_cols(
        m.matrix3.x_axis.as_dvec3(),
        m.matrix3.y_axis.as_dvec3(),
        m.matrix3.z_axis.as_dvec3(),
    );
    if !a.is_finite() || !m.translation.as_dvec3().is_finite() {
        return Err("non-finite matrix");
    }
    let det = a.determinant();
    let size = a.x_axis.length() + a.y_axis.length() + a.z_axis.length();
    if det.abs() <= 1e-12 * size * size * size || size == 0.0 {
        return Err("singular matrix");
    }
    if det < 0.0 {
        return Err("reflection (negative determinant)");
    }
    let mut x = a;
    for _ in 0..64 {
        let next = (x + x.inverse().transpose()) * 0.5;
        let d = next - x;
        x = next;
        if d.x_axis.length_squared() + d.y_axis.length_squared() + d.z_axis.length_squared() < 1e-30
        {
            break;
        }
    }
    let s_mat = x.transpose() * a; // symmetric, positive definite: the stretch
    let s = (s_mat.x_axis.x + s_mat.y_axis.y + s_mat.z_axis.z) / 3.0;
    let e = s_mat - DMat3::from_diagonal(DVec3::splat(s));
    let off =
        e.x_axis.abs().max_element() + e.y_axis.abs().max_element() + e.z_axis.abs().max_element();
    if off > JOINT_TOLERANCE * s {
        return Err("non-uniform scale or shear");
    }
    let q = DQuat::from_mat3(&x).normalize();
    let s = if (s - 1.0).abs() <= UNIT_SCALE_EPS * f64::from(f32::EPSILON) {
        1.0
    } else {
        s as f32
    };
    Ok((q.as_quat(), s))
}

/// f32 epsilons within which [`polar_rotation_scale`] takes a scale as exactly 1: a rotation
/// stored in f32 (an inverse bind matrix, a joint matrix) has columns of length 1 only to
/// within a few epsilons, and a scale of `1 ± ε` would keep a whole palette off the unit-scale
/// DQS kernel (two fields fewer to blend, no division a vertex) for a difference of one
/// rounding in the skinned positions.
const UNIT_SCALE_EPS: f64 = 4.0;
