//! [`Skin`]: the bind-pose mesh and its influences in SoA, validated once when built.
//!
//! Provides: [`Skin`], [`SkinBuilder`], [`JointIndices`] (u8 or u16), [`Weights`] (f32,
//! unorm8 or unorm16), [`MAX_INFLUENCES`]. Influence slot `s` (0 to 7) of vertex `i` is
//! stored at `s * len + i`: one column per slot, so a vector of lanes loads contiguous
//! indices and weights.

use crate::batch::Points;
use crate::error::Error;
use glam::{Vec3, Vec4};

/// The most influences a vertex may have: two glTF sets (`JOINTS_0`/`WEIGHTS_0` for slots
/// 0-3, `JOINTS_1`/`WEIGHTS_1` for slots 4-7).
pub const MAX_INFLUENCES: usize = 8;

/// Joint indices of a skin, one column per influence slot (`slot * len + vertex`).
#[derive(Clone, Debug, PartialEq)]
pub enum JointIndices {
    /// One byte an index (palettes of up to 256 joints).
    U8(Vec<u8>),
    /// Two bytes an index.
    U16(Vec<u16>),
}

/// Weights of a skin, one column per influence slot (`slot * len + vertex`), read as stored.
#[derive(Clone, Debug, PartialEq)]
pub enum Weights {
    /// `f32` weights.
    F32(Vec<f32>),
    /// Normalized `u8` weights: `w = c / 255` (glTF's `UNSIGNED_BYTE`, normalized).
    Unorm8(Vec<u8>),
    /// Normalized `u16` weights: `w = c / 65535`.
    Unorm16(Vec<u16>),
}

impl Weights {
    /// Weight `k` of the flat storage as `f32`.
    #[inline]
    pub(crate) fn get(&self, k: usize) -> f32 {
        match self {
            Weights::F32(v) => v[k],
            Weights::Unorm8(v) => f32::from(v[k]) / 255.0,
            Weights::Unorm16(v) => f32::from(v[k]) / 65535.0,
        }
    }
}

impl JointIndices {
    #[inline]
    pub(crate) fn get(&self, k: usize) -> usize {
        match self {
            JointIndices::U8(v) => usize::from(v[k]),
            JointIndices::U16(v) => usize::from(v[k]),
        }
    }
}

/// A mesh in its bind pose with 1 to 8 joint influences per vertex, in SoA columns: what
/// [`Engine::skin_lbs`](crate::Engine::skin_lbs) and
/// [`Engine::skin_dqs`](crate::Engine::skin_dqs) read.
///
/// Built by [`Skin::builder`], which checks once that every joint index is below the palette
/// length given to [`SkinBuilder::build`] and that every vertex's weights are finite, not
/// negative and not all zero. Each skinning call then only compares
/// [`joint_bound`](Self::joint_bound) with its palette's length.
///
/// ```
/// use dualquat::skinning::Skin;
/// use glam::{Vec3, Vec4};
/// let skin = Skin::builder(&[Vec3::ZERO, Vec3::X])
///     .joints_u8(&[[0, 1, 0, 0], [1, 0, 0, 0]])
///     .weights_f32(&[[0.5, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
///     .influences(2)
///     .build(2)?;
/// assert_eq!(skin.len(), 2);
/// # Ok::<(), dualquat::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Skin {
    pub(crate) positions: Points,
    pub(crate) normals: Option<Points>,
    /// Tangents: `x, y, z` and the handedness `w`.
    pub(crate) tangents: Option<(Points, Vec<f32>)>,
    pub(crate) influences: usize,
    pub(crate) joints: JointIndices,
    pub(crate) weights: Weights,
    pub(crate) joint_bound: usize,
    /// Which joints share a vertex (for DQS's sign decision, see [`JointPairs`]).
    pub(crate) pairs: JointPairs,
}

/// The joints that share a vertex of a skin, recorded when it is built: a DQS call decides
/// from these pairs alone whether Kavan's per-vertex sign alignment can negate anything,
/// and which joints to negate up front so that it cannot (`kernel::with_dq_table`).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct JointPairs {
    /// Every pair `(a, b)`, `a < b`, of joints that both have a non-zero weight in some
    /// vertex, sorted.
    pub pairs: Vec<(u32, u32)>,
    /// A spanning forest of the graph whose edges are `pairs`, breadth first: `(joint,
    /// parent)`, a root its own parent, each parent listed before its children. Joints in no
    /// pair are not listed.
    pub tree: Vec<(u32, u32)>,
}

impl JointPairs {
    /// The pairs of `joints` / `weights` (`k` slots of `n` vertices, slot-major).
    fn of(joints: &JointIndices, weights: &Weights, n: usize, k: usize, bound: usize) -> Self {
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        // A bitset of seen pairs for palettes up to 4096 joints (2 MiB at most), else a set.
        let dense = bound <= 4096;
        let mut seen = vec![
            0u64;
            if dense {
                (bound * bound).div_ceil(64)
            } else {
                0
            }
        ];
        let mut sparse = std::collections::HashSet::new();
        let mut used = [0u32; MAX_INFLUENCES];
        for i in 0..n {
            let mut m = 0;
            for s in 0..k {
                if weights.get(s * n + i) > 0.0 {
                    used[m] = joints.get(s * n + i) as u32;
                    m += 1;
                }
            }
            for x in 0..m {
                for y in x + 1..m {
                    let (a, b) = (used[x].min(used[y]), used[x].max(used[y]));
                    if a == b {
                        continue;
                    }
                    let new = if dense {
                        let bit = a as usize * bound + b as usize;
                        let (word, mask) = (&mut seen[bit / 64], 1u64 << (bit % 64));
                        let new = *word & mask == 0;
                        *word |= mask;
                        new
                    } else {
                        sparse.insert((a, b))
                    };
                    if new {
                        pairs.push((a, b));
                    }
                }
            }
        }
        pairs.sort_unstable();
        // Adjacency (CSR), then breadth first from each joint not yet reached.
        let mut start = vec![0usize; bound + 1];
        for &(a, b) in &pairs {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for j in 0..bound {
            start[j + 1] += start[j];
        }
        let mut fill = start.clone();
        let mut adj = vec![0u32; 2 * pairs.len()];
        for &(a, b) in &pairs {
            adj[fill[a as usize]] = b;
            fill[a as usize] += 1;
            adj[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
        let mut reached = vec![false; bound];
        let mut tree = Vec::new();
        for root in 0..bound {
            if reached[root] || start[root] == start[root + 1] {
                continue;
            }
            reached[root] = true;
            let first = tree.len();
            tree.push((root as u32, root as u32));
            let mut next = first;
            while next < tree.len() {
                let j = tree[next].0 as usize;
                next += 1;
                for &c in &adj[start[j]..start[j + 1]] {
                    if !reached[c as usize] {
                        reached[c as usize] = true;
                        tree.push((c, j as u32));
                    }
                }
            }
        }
        Self { pairs, tree }
    }
}

impl Skin {
    /// A builder for a skin over these bind-pose positions.
    pub fn builder(positions: &[Vec3]) -> SkinBuilder {
        SkinBuilder {
            positions: positions.to_vec(),
            normals: None,
            tangents: None,
            joints: None,
            weights: None,
            joints1: None,
            weights1: None,
            influences: 4,
            renormalize: false,
        }
    }

    /// Vertices.
    #[must_use]
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// `true` when the skin has no vertices.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Influences per vertex (1 to [`MAX_INFLUENCES`]).
    #[must_use]
    pub fn influences(&self) -> usize {
        self.influences
    }

    /// One more than the largest joint index the skin uses (0 for an empty skin): a palette
    /// needs at least this many joints.
    #[must_use]
    pub fn joint_bound(&self) -> usize {
        self.joint_bound
    }

    /// The bind-pose positions.
    #[must_use]
    pub fn positions(&self) -> &Points {
        &self.positions
    }

    /// The bind-pose normals, if the skin has them.
    #[must_use]
    pub fn normals(&self) -> Option<&Points> {
        self.normals.as_ref()
    }

    /// The bind-pose tangents (`x, y, z`) and their handedness `w`, if the skin has them.
    #[must_use]
    pub fn tangents(&self) -> Option<(&Points, &[f32])> {
        self.tangents.as_ref().map(|(p, w)| (p, &w[..]))
    }

    /// The joint indices (slot-major columns).
    #[must_use]
    pub fn joints(&self) -> &JointIndices {
        &self.joints
    }

    /// The weights (slot-major columns), as stored.
    #[must_use]
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// The skin with these bind-pose normals (one per vertex) in place of its own, for a
    /// mesh whose file has none (normals computed from its triangles, say).
    ///
    /// Errors: [`Error::InvalidSkin`] when `normals` is not one per vertex.
    pub fn with_normals(mut self, normals: &[Vec3]) -> Result<Skin, Error> {
        if normals.len() != self.len() {
            return Err(Error::InvalidSkin(format!(
                "{} normals for {} positions",
                normals.len(),
                self.len()
            )));
        }
        self.normals = Some(Points::from_vec3s(normals));
        Ok(self)
    }

    /// Influence `slot` of vertex `i`: `(joint, weight)`. Panics when out of range.
    #[must_use]
    pub fn influence(&self, i: usize, slot: usize) -> (usize, f32) {
        assert!(i < self.len() && slot < self.influences);
        let k = slot * self.len() + i;
        (self.joints.get(k), self.weights.get(k))
    }
}

/// Builds a [`Skin`]; see [`Skin::builder`].
///
/// Joints and weights are given per vertex as glTF holds them (`[_; 4]`, one `JOINTS_0` /
/// `WEIGHTS_0` element per vertex, slots 0-3; `JOINTS_1` / `WEIGHTS_1` for slots 4-7 by
/// [`joints1_u8`](Self::joints1_u8) and the like); [`influences`](Self::influences) says how
/// many slots are used (default 4; more than 4 needs the second set).
///
/// ```
/// use dualquat::skinning::Skin;
/// use glam::Vec3;
/// // 6 influences: slots 0-3 from the first set, 4-5 from the second.
/// let skin = Skin::builder(&[Vec3::X])
///     .joints_u8(&[[0, 1, 2, 3]])
///     .weights_f32(&[[0.2, 0.2, 0.2, 0.2]])
///     .joints1_u8(&[[4, 5, 0, 0]])
///     .weights1_f32(&[[0.1, 0.1, 0.0, 0.0]])
///     .influences(6)
///     .build(6)?;
/// assert_eq!(skin.influences(), 6);
/// assert_eq!(skin.influence(0, 5), (5, 0.1));
/// # Ok::<(), dualquat::Error>(())
/// ```
#[derive(Clone, Debug)]
#[must_use]
pub struct SkinBuilder {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    tangents: Option<Vec<Vec4>>,
    joints: Option<JointIndicesIn>,
    weights: Option<WeightsIn>,
    joints1: Option<JointIndicesIn>,
    weights1: Option<WeightsIn>,
    influences: usize,
    renormalize: bool,
}

#[derive(Clone, Debug)]
enum JointIndicesIn {
    U8(Vec<[u8; 4]>),
    U16(Vec<[u16; 4]>),
}

#[derive(Clone, Debug)]
enum WeightsIn {
    F32(Vec<[f32; 4]>),
    Unorm8(Vec<[u8; 4]>),
    Unorm16(Vec<[u16; 4]>),
}

impl JointIndicesIn {
    fn len(&self) -> usize {
        match self {
            JointIndicesIn::U8(v) => v.len(),
            JointIndicesIn::U16(v) => v.len(),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            JointIndicesIn::U8(_) => "u8",
            JointIndicesIn::U16(_) => "u16",
        }
    }
}

impl WeightsIn {
    fn name(&self) -> &'static str {
        match self {
            WeightsIn::F32(_) => "f32",
            WeightsIn::Unorm8(_) => "unorm8",
            WeightsIn::Unorm16(_) => "unorm16",
        }
    }
    fn len(&self) -> usize {
        match self {
            WeightsIn::F32(v) => v.len(),
            WeightsIn::Unorm8(v) => v.len(),
            WeightsIn::Unorm16(v) => v.len(),
        }
    }
    fn get(&self, i: usize, s: usize) -> f32 {
        match self {
            WeightsIn::F32(v) => v[i][s],
            WeightsIn::Unorm8(v) => f32::from(v[i][s]) / 255.0,
            WeightsIn::Unorm16(v) => f32::from(v[i][s]) / 65535.0,
        }
    }
}

impl SkinBuilder {
    /// Bind-pose normals, one per position.
    pub fn normals(mut self, normals: &[Vec3]) -> Self {
        self.normals = Some(normals.to_vec());
        self
    }
    /// Bind-pose tangents `x, y, z, w` (glTF's `TANGENT`: `w` = ±1, the bitangent's
    /// handedness), one per position. The skinning calls that write tangents
    /// ([`Engine::skin_dqs_into`](crate::Engine::skin_dqs_into) and the like) skin `x, y, z`
    /// and copy `w`.
    pub fn tangents(mut self, tangents: &[Vec4]) -> Self {
        self.tangents = Some(tangents.to_vec());
        self
    }
    /// One-byte joint indices.
    pub fn joints_u8(mut self, j: &[[u8; 4]]) -> Self {
        self.joints = Some(JointIndicesIn::U8(j.to_vec()));
        self
    }
    /// Two-byte joint indices.
    pub fn joints_u16(mut self, j: &[[u16; 4]]) -> Self {
        self.joints = Some(JointIndicesIn::U16(j.to_vec()));
        self
    }
    /// `f32` weights.
    pub fn weights_f32(mut self, w: &[[f32; 4]]) -> Self {
        self.weights = Some(WeightsIn::F32(w.to_vec()));
        self
    }
    /// Normalized `u8` weights (`c / 255`).
    pub fn weights_unorm8(mut self, w: &[[u8; 4]]) -> Self {
        self.weights = Some(WeightsIn::Unorm8(w.to_vec()));
        self
    }
    /// Normalized `u16` weights (`c / 65535`).
    pub fn weights_unorm16(mut self, w: &[[u16; 4]]) -> Self {
        self.weights = Some(WeightsIn::Unorm16(w.to_vec()));
        self
    }
    /// One-byte joint indices of slots 4-7 (glTF's `JOINTS_1`); the type must match the
    /// first set's ([`joints_u8`](Self::joints_u8)).
    pub fn joints1_u8(mut self, j: &[[u8; 4]]) -> Self {
        self.joints1 = Some(JointIndicesIn::U8(j.to_vec()));
        self
    }
    /// Two-byte joint indices of slots 4-7; the type must match the first set's.
    pub fn joints1_u16(mut self, j: &[[u16; 4]]) -> Self {
        self.joints1 = Some(JointIndicesIn::U16(j.to_vec()));
        self
    }
    /// `f32` weights of slots 4-7 (glTF's `WEIGHTS_1`); the type must match the first set's
    /// ([`weights_f32`](Self::weights_f32)).
    pub fn weights1_f32(mut self, w: &[[f32; 4]]) -> Self {
        self.weights1 = Some(WeightsIn::F32(w.to_vec()));
        self
    }
    /// Normalized `u8` weights of slots 4-7; the type must match the first set's.
    pub fn weights1_unorm8(mut self, w: &[[u8; 4]]) -> Self {
        self.weights1 = Some(WeightsIn::Unorm8(w.to_vec()));
        self
    }
    /// Normalized `u16` weights of slots 4-7; the type must match the first set's.
    pub fn weights1_unorm16(mut self, w: &[[u16; 4]]) -> Self {
        self.weights1 = Some(WeightsIn::Unorm16(w.to_vec()));
        self
    }
    /// Influence slots used per vertex, 1 to [`MAX_INFLUENCES`] (default 4); slots past it
    /// are ignored. More than 4 needs the second set (`joints1_*` and `weights1_*`).
    pub fn influences(mut self, k: usize) -> Self {
        self.influences = k;
        self
    }
    /// Divide each vertex's weights by their sum (off by default: weights are used as
    /// stored). The skin then stores `f32` weights.
    pub fn renormalize(mut self, on: bool) -> Self {
        self.renormalize = on;
        self
    }

    /// The skin, for use with palettes of at least `palette_len` joints. Subnormal `f32`
    /// weights are stored as 0 (see the crate's ARCHITECTURE.md, "Skinning").
    ///
    /// Errors: [`Error::InvalidSkin`] for missing or mismatched arrays (lengths, or a second
    /// set whose index or weight type differs from the first's, or only half of it), or an
    /// influence count outside 1..=8 (more than 4 without the second set); [`Error::JointOutOfRange`] for an index `>= palette_len`;
    /// [`Error::BadWeights`] for a weight that is not finite or negative, a vertex whose
    /// weights are all zero, or (with [`renormalize`](Self::renormalize)) finite weights whose
    /// sum overflows `f32`.
    pub fn build(self, palette_len: usize) -> Result<Skin, Error> {
        let n = self.positions.len();
        let k = self.influences;
        if !(1..=MAX_INFLUENCES).contains(&k) {
            return Err(Error::InvalidSkin(format!(
                "{k} influences per vertex (supported: 1 to {MAX_INFLUENCES})"
            )));
        }
        let joints = self
            .joints
            .ok_or_else(|| Error::InvalidSkin("no joint indices".into()))?;
        let weights = self
            .weights
            .ok_or_else(|| Error::InvalidSkin("no weights".into()))?;
        match (&self.joints1, &self.weights1) {
            (Some(j1), _) if j1.name() != joints.name() => {
                return Err(Error::InvalidSkin(format!(
                    "joint indices of slots 4-7 are {}, those of slots 0-3 {}",
                    j1.name(),
                    joints.name()
                )))
            }
            (_, Some(w1)) if w1.name() != weights.name() => {
                return Err(Error::InvalidSkin(format!(
                    "weights of slots 4-7 are {}, those of slots 0-3 {}",
                    w1.name(),
                    weights.name()
                )))
            }
            (Some(_), None) | (None, Some(_)) => {
                return Err(Error::InvalidSkin(
                    "slots 4-7 need both joint indices and weights".into(),
                ))
            }
            (None, None) if k > 4 => {
                return Err(Error::InvalidSkin(format!(
                    "{k} influences per vertex need slots 4-7 (joints1_* and weights1_*)"
                )))
            }
            _ => {}
        }
        for (what, len) in [("joint indices", joints.len()), ("weights", weights.len())]
            .into_iter()
            .chain(
                self.joints1
                    .as_ref()
                    .map(|v| ("joint indices of slots 4-7", v.len())),
            )
            .chain(
                self.weights1
                    .as_ref()
                    .map(|v| ("weights of slots 4-7", v.len())),
            )
            .chain(self.normals.as_ref().map(|v| ("normals", v.len())))
            .chain(self.tangents.as_ref().map(|v| ("tangents", v.len())))
        {
            if len != n {
                return Err(Error::InvalidSkin(format!(
                    "{len} {what} for {n} positions"
                )));
            }
        }
        let w1 = self.weights1.as_ref();
        // Weight `s` (0..8) of vertex `i`, as f32.
        let weight = |i: usize, s: usize| -> f32 {
            match (s, w1) {
                (0..=3, _) => weights.get(i, s),
                (_, Some(w1)) => w1.get(i, s - 4),
                _ => 0.0,
            }
        };
        // Weights: finite, not negative, not all zero.
        for i in 0..n {
            let mut sum = 0.0f32;
            for s in 0..k {
                let w = weight(i, s);
                if !w.is_finite() {
                    return Err(Error::BadWeights {
                        vertex: i,
                        reason: "a weight is not finite",
                    });
                }
                if w < 0.0 {
                    return Err(Error::BadWeights {
                        vertex: i,
                        reason: "a weight is negative",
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
        // Indices: inside the palette.
        let mut bound = 0usize;
        let mut check = |j: usize| -> Result<(), Error> {
            if j >= palette_len {
                return Err(Error::JointOutOfRange {
                    joint: j,
                    palette_len,
                });
            }
            bound = bound.max(j + 1);
            Ok(())
        };
        let joints = match (joints, self.joints1) {
            (JointIndicesIn::U8(v), j1) => {
                let v1 = match j1 {
                    Some(JointIndicesIn::U8(v1)) => v1,
                    _ => Vec::new(),
                };
                let col = slot_major(&v, &v1, k);
                for i in 0..n {
                    for s in 0..k {
                        check(usize::from(col[s * n + i]))?;
                    }
                }
                JointIndices::U8(col)
            }
            (JointIndicesIn::U16(v), j1) => {
                let v1 = match j1 {
                    Some(JointIndicesIn::U16(v1)) => v1,
                    _ => Vec::new(),
                };
                let col = slot_major(&v, &v1, k);
                for i in 0..n {
                    for s in 0..k {
                        check(usize::from(col[s * n + i]))?;
                    }
                }
                JointIndices::U16(col)
            }
        };
        let weights = if self.renormalize {
            let mut col = vec![0f32; k * n];
            for i in 0..n {
                let sum: f32 = (0..k).map(|s| weight(i, s)).sum();
                if !sum.is_finite() {
                    // Finite weights whose sum overflows: dividing by it would store zeros.
                    return Err(Error::BadWeights {
                        vertex: i,
                        reason: "the weights' sum overflows f32 (cannot renormalise)",
                    });
                }
                for s in 0..k {
                    col[s * n + i] = flush(weight(i, s) / sum);
                }
            }
            Weights::F32(col)
        } else {
            match (weights, self.weights1) {
                (WeightsIn::F32(v), w1) => {
                    let v1 = match w1 {
                        Some(WeightsIn::F32(v1)) => v1,
                        _ => Vec::new(),
                    };
                    Weights::F32(slot_major(&v, &v1, k).into_iter().map(flush).collect())
                }
                (WeightsIn::Unorm8(v), w1) => {
                    let v1 = match w1 {
                        Some(WeightsIn::Unorm8(v1)) => v1,
                        _ => Vec::new(),
                    };
                    Weights::Unorm8(slot_major(&v, &v1, k))
                }
                (WeightsIn::Unorm16(v), w1) => {
                    let v1 = match w1 {
                        Some(WeightsIn::Unorm16(v1)) => v1,
                        _ => Vec::new(),
                    };
                    Weights::Unorm16(slot_major(&v, &v1, k))
                }
            }
        };
        let pairs = JointPairs::of(&joints, &weights, n, k, bound);
        Ok(Skin {
            positions: Points::from_vec3s(&self.positions),
            normals: self.normals.as_deref().map(Points::from_vec3s),
            tangents: self.tangents.as_deref().map(|t| {
                let xyz: Vec<Vec3> = t.iter().map(|v| v.truncate()).collect();
                (Points::from_vec3s(&xyz), t.iter().map(|v| v.w).collect())
            }),
            influences: k,
            joints,
            weights,
            joint_bound: bound,
            pairs,
        })
    }
}

/// A subnormal weight (below `f32::MIN_POSITIVE`, 1.2e-38) stored as 0: it changes no
/// result by more than 1e-38 of a joint's motion, and no kernel lane then computes on
/// subnormals (which cost a microcode assist per operation on x86 unless FTZ/DAZ is set).
#[inline]
pub(crate) fn flush(w: f32) -> f32 {
    if w.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        w
    }
}

/// Slots `0..k` of the two sets (`v1` may be empty when `k <= 4`; else it has `v.len()`
/// elements) in slot-major columns: slot `s` of vertex `i` at `s * n + i`.
fn slot_major<T: Copy + Default>(v: &[[T; 4]], v1: &[[T; 4]], k: usize) -> Vec<T> {
    let n = v.len();
    let mut col = vec![T::default(); k * n];
    for s in 0..k {
        let dst = &mut col[s * n..(s + 1) * n];
        let src = if s < 4 { v } else { v1 };
        for (d, e) in dst.iter_mut().zip(src) {
            *d = e[s % 4];
        }
    }
    col
}
