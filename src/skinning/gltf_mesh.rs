//! The mesh side of the glTF loader ([`super::gltf`]): one skinned node's mesh turned into a
//! [`Skin`] and triangle list.
//!
//! - Attributes through [`super::gltf_accessors`]: float, or KHR_mesh_quantization's
//!   integer and normalized types (positions `i8/u8/i16/u16`, normalized or not; normals and
//!   tangents `i8/i16` normalized; weights `u8/u16` normalized), sparse or dense.
//! - Morph targets applied at the instance's default weights (the node's `weights`, else the
//!   mesh's, else zeros): `POSITION`, `NORMAL` and `TANGENT` deltas.
//! - `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` as triangle lists (glTF 2.0 §3.7.2.1;
//!   degenerate strip triangles dropped); points and lines refused, naming the primitive.
//! - Influences of every `JOINTS_n` / `WEIGHTS_n` set, compacted to the non-zero ones; more
//!   than [`MAX_INFLUENCES`] is an error, or with `keep_largest_four` the four largest kept
//!   and renormalised.

use super::gltf::{LoadOptions, Primitive};
use super::gltf_accessors::{expect, read_floats, read_uints};
use super::{Skin, SkinBuilder};
use crate::error::Error;
use glam::{Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use gltf::Semantic;

fn err(m: impl Into<String>) -> Error {
    Error::Gltf(m.into())
}

/// The most non-zero influences a vertex may keep in a [`Skin`] built by the loader (the
/// skinning kernels' limit, [`crate::skinning::MAX_INFLUENCES`]).
pub(crate) const MAX_INFLUENCES: usize = super::MAX_INFLUENCES;

/// One node with a mesh and a skin: its mesh skinned by the node's skin.
#[derive(Clone, Debug)]
pub struct Instance {
    pub(crate) node: usize,
    pub(crate) name: Option<String>,
    pub(crate) mesh: usize,
    pub(crate) gltf_skin: usize,
    pub(crate) skin: Skin,
    pub(crate) primitives: Vec<Primitive>,
    pub(crate) triangles: Vec<[u32; 3]>,
}

impl Instance {
    /// The node's index in the file's `nodes`.
    #[must_use]
    pub fn node(&self) -> usize {
        self.node
    }
    /// The node's name, if the file gives one.
    #[must_use]
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
    /// The index of its mesh in the file's `meshes`.
    #[must_use]
    pub fn mesh(&self) -> usize {
        self.mesh
    }
    /// The index of its skin in the file's `skins` (instances of one model share it, and so
    /// share the model's skeleton and palette).
    #[must_use]
    pub fn gltf_skin(&self) -> usize {
        self.gltf_skin
    }
    /// Its skinned vertices: every primitive's, in primitive order.
    #[must_use]
    pub fn skin(&self) -> &Skin {
        &self.skin
    }
    /// The primitives' vertex ranges in [`skin`](Self::skin).
    #[must_use]
    pub fn primitives(&self) -> &[Primitive] {
        &self.primitives
    }
    /// The triangles (of triangle, strip and fan primitives), as indices into
    /// [`skin`](Self::skin)'s vertices.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }
}

/// Per-vertex influences, compacted: slot `s < 4` in set 0, `4 <= s < 8` in set 1.
#[derive(Default)]
pub(crate) struct Influences {
    /// The most non-zero influences of any vertex (at least 1).
    pub(crate) slots: usize,
    pub(crate) joints: [Vec<[u16; 4]>; 2],
    pub(crate) weights: [Vec<[f32; 4]>; 2],
    /// The weights as stored (`u8` / `u16` codes), valid when `kind` is 1 or 2.
    pub(crate) raw: [Vec<[u16; 4]>; 2],
    /// 0 f32, 1 unorm8, 2 unorm16, 3 mixed or renormalised by the loader (stored as f32).
    pub(crate) kind: Option<u8>,
    pub(crate) u16_indices: bool,
}

impl Influences {
    /// Sets the builder's joints and weights (types kept where every set shares one).
    pub(crate) fn apply(&self, mut b: SkinBuilder, joint_count: usize) -> SkinBuilder {
        b = if self.u16_indices || joint_count > 256 {
            b.joints_u16(&self.joints[0])
        } else {
            b.joints_u8(&narrow(&self.joints[0]))
        };
        b = match self.kind {
            Some(1) => b.weights_unorm8(&narrow(&self.raw[0])),
            Some(2) => b.weights_unorm16(&self.raw[0]),
            _ => b.weights_f32(&self.weights[0]),
        };
        if self.slots > 4 {
            b = if self.u16_indices || joint_count > 256 {
                b.joints1_u16(&self.joints[1])
            } else {
                b.joints1_u8(&narrow(&self.joints[1]))
            };
            b = match self.kind {
                Some(1) => b.weights1_unorm8(&narrow(&self.raw[1])),
                Some(2) => b.weights1_unorm16(&self.raw[1]),
                _ => b.weights1_f32(&self.weights[1]),
            };
            return b.influences(self.slots);
        }
        b.influences(4)
    }
}

fn narrow(v: &[[u16; 4]]) -> Vec<[u8; 4]> {
    v.iter().map(|j| j.map(|c| c.min(255) as u8)).collect()
}

/// Loads node `node`'s mesh as skinned by its skin of `joint_count` joints.
pub(crate) fn load_instance(
    node: &gltf::Node<'_>,
    buffers: &[Vec<u8>],
    joint_count: usize,
    options: &LoadOptions,
) -> Result<Instance, Error> {
    let mesh = node.mesh().ok_or_else(|| err("the node has no mesh"))?;
    let gskin = node.skin().ok_or_else(|| err("the node has no skin"))?;
    let who = format!(
        "node {}{} (mesh {})",
        node.index(),
        node.name().map(|n| format!(" `{n}`")).unwrap_or_default(),
        mesh.index()
    );
    let morph_weights: Vec<f32> = node
        .weights()
        .or_else(|| mesh.weights())
        .map(<[f32]>::to_vec)
        .unwrap_or_default();
    let mut pos: Vec<Vec3> = Vec::new();
    let mut nrm: Vec<Vec3> = Vec::new();
    let mut tan: Vec<Vec4> = Vec::new();
    let (mut all_normals, mut all_tangents) = (true, true);
    let mut inf = Influences::default();
    let mut prims = Vec::new();
    let mut tris = Vec::new();
    for (pi, p) in mesh.primitives().enumerate() {
        let here = || format!("{who}, primitive {pi}");
        let first = pos.len();
        let a = p
            .get(&Semantic::Positions)
            .ok_or_else(|| err(format!("{}: no POSITION", here())))?;
        expect(
            &a,
            &format!("{}: POSITION", here()),
            Dimensions::Vec3,
            POSITION_TYPES,
        )?;
        let mut ppos: Vec<Vec3> = read_floats::<3>(&a, buffers, "POSITION")?
            .into_iter()
            .map(Vec3::from)
            .collect();
        let n = ppos.len();
        let mut pnrm: Option<Vec<Vec3>> = match p.get(&Semantic::Normals) {
            Some(a) => {
                expect(
                    &a,
                    &format!("{}: NORMAL", here()),
                    Dimensions::Vec3,
                    NORMAL_TYPES,
                )?;
                Some(
                    read_floats::<3>(&a, buffers, "NORMAL")?
                        .into_iter()
                        .map(Vec3::from)
                        .collect(),
                )
            }
            None => None,
        };
        let mut ptan: Option<Vec<Vec4>> = match p.get(&Semantic::Tangents) {
            Some(a) => {
                expect(
                    &a,
                    &format!("{}: TANGENT", here()),
                    Dimensions::Vec4,
                    NORMAL_TYPES,
                )?;
                Some(
                    read_floats::<4>(&a, buffers, "TANGENT")?
                        .into_iter()
                        .map(Vec4::from)
                        .collect(),
                )
            }
            None => None,
        };
        for (what, len) in [
            ("NORMAL", pnrm.as_ref().map(Vec::len)),
            ("TANGENT", ptan.as_ref().map(Vec::len)),
        ] {
            if let Some(l) = len.filter(|&l| l != n) {
                return Err(err(format!(
                    "{}: {l} {what} elements for {n} positions",
                    here()
                )));
            }
        }
        apply_morphs(
            &p,
            buffers,
            &morph_weights,
            &mut ppos,
            pnrm.as_mut(),
            ptan.as_mut(),
            &here,
        )?;
        read_influences(&p, buffers, n, first, &mut inf, options, &here)?;
        // Triangles, as model-wide vertex indices.
        let idx: Vec<u32> = match p.indices() {
            Some(a) => {
                expect(
                    &a,
                    &format!("{}: indices", here()),
                    Dimensions::Scalar,
                    &[
                        (DataType::U8, false),
                        (DataType::U16, false),
                        (DataType::U32, false),
                    ],
                )?;
                read_uints::<1>(&a, buffers, "indices")?
                    .into_iter()
                    .map(|[i]| i)
                    .collect()
            }
            None => (0..u32::try_from(n).map_err(|_| err("too many vertices"))?).collect(),
        };
        if let Some(&k) = idx.iter().find(|&&k| k as usize >= n) {
            return Err(err(format!(
                "{}: vertex index {k} is out of range ({n} vertices)",
                here()
            )));
        }
        let base = u32::try_from(first).map_err(|_| err("too many vertices"))?;
        triangulate(p.mode(), &idx, &mut tris, base)
            .map_err(|m| err(format!("{}: {m}", here())))?;
        match pnrm {
            Some(v) if all_normals => nrm.extend(v),
            _ => all_normals = false,
        }
        match ptan {
            Some(v) if all_tangents => tan.extend(v),
            _ => all_tangents = false,
        }
        pos.extend(ppos);
        prims.push(Primitive {
            first_vertex: first,
            vertex_count: n,
        });
    }
    let mut b = Skin::builder(&pos);
    if all_normals && nrm.len() == pos.len() {
        b = b.normals(&nrm);
    }
    if all_tangents && tan.len() == pos.len() {
        b = b.tangents(&tan);
    }
    let skin = inf
        .apply(b, joint_count)
        .renormalize(options.renormalize)
        .build(joint_count)?; // the builder's own error (e.g. Error::JointOutOfRange), as before
    Ok(Instance {
        node: node.index(),
        name: node.name().map(str::to_string),
        mesh: mesh.index(),
        gltf_skin: gskin.index(),
        skin,
        primitives: prims,
        triangles: tris,
    })
}

const POSITION_TYPES: &[(DataType, bool)] = &[
    (DataType::F32, false),
    (DataType::I8, false),
    (DataType::I8, true),
    (DataType::U8, false),
    (DataType::U8, true),
    (DataType::I16, false),
    (DataType::I16, true),
    (DataType::U16, false),
    (DataType::U16, true),
];
const NORMAL_TYPES: &[(DataType, bool)] = &[
    (DataType::F32, false),
    (DataType::I8, true),
    (DataType::I16, true),
];

/// Triangles of a primitive of mode `mode` over the vertex indices `idx`, offset by `base`,
/// appended to `out` (glTF 2.0 §3.7.2.1: strip triangle `i` is `(i, i+1, i+2)` for even `i`
/// and `(i+1, i, i+2)` for odd `i`, so every triangle keeps the first one's winding; fan
/// triangle `i` is `(i+1, i+2, 0)`). Strip triangles with a repeated vertex (the
/// degenerate joins of stitched strips) are dropped. Points and lines are an error.
pub(crate) fn triangulate(
    mode: Mode,
    idx: &[u32],
    out: &mut Vec<[u32; 3]>,
    base: u32,
) -> Result<(), String> {
    let mut push = |t: [u32; 3]| out.push(t.map(|k| k + base));
    match mode {
        Mode::Triangles => {
            // A count that is not a multiple of 3 (invalid glTF): the last 1 or 2 indices
            // make no triangle and are ignored, as before.
            for t in idx.chunks_exact(3) {
                push([t[0], t[1], t[2]]);
            }
        }
        Mode::TriangleStrip => {
            for i in 0..idx.len().saturating_sub(2) {
                let t = if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i + 1], idx[i], idx[i + 2]]
                };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    push(t);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 0..idx.len().saturating_sub(2) {
                push([idx[i + 1], idx[i + 2], idx[0]]);
            }
        }
        m => {
            return Err(format!(
                "mode {m:?} (points and lines are not supported: only TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN)"
            ))
        }
    }
    Ok(())
}

/// Adds each morph target's deltas times its weight (POSITION, NORMAL, TANGENT `xyz`);
/// normals and tangents are renormalised when a delta touched them.
fn apply_morphs(
    p: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    weights: &[f32],
    pos: &mut [Vec3],
    mut nrm: Option<&mut Vec<Vec3>>,
    mut tan: Option<&mut Vec<Vec4>>,
    here: &dyn Fn() -> String,
) -> Result<(), Error> {
    let targets: Vec<_> = p.morph_targets().collect();
    if targets.is_empty() {
        return Ok(());
    }
    if !weights.is_empty() && weights.len() != targets.len() {
        return Err(err(format!(
            "{}: {} morph targets but {} default weights",
            here(),
            targets.len(),
            weights.len()
        )));
    }
    if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
        return Err(err(format!(
            "{}: morph target weight {w} is not finite",
            here()
        )));
    }
    let n = pos.len();
    let (mut touched_n, mut touched_t) = (false, false);
    for (k, t) in targets.iter().enumerate() {
        let w = weights.get(k).copied().unwrap_or(0.0);
        let what = |a: &str| format!("{}: morph target {k} {a}", here());
        let read3 =
            |a: Option<gltf::Accessor<'_>>, name: &str| -> Result<Option<Vec<Vec3>>, Error> {
                let Some(a) = a else { return Ok(None) };
                expect(&a, &what(name), Dimensions::Vec3, MORPH_TYPES)?;
                let v: Vec<Vec3> = read_floats::<3>(&a, buffers, &what(name))?
                    .into_iter()
                    .map(Vec3::from)
                    .collect();
                if v.len() != n {
                    return Err(err(format!(
                        "{}: {} elements for {n} vertices",
                        what(name),
                        v.len()
                    )));
                }
                Ok(Some(v))
            };
        if let Some(d) = read3(t.positions(), "POSITION")? {
            for (p, d) in pos.iter_mut().zip(d) {
                *p += w * d;
            }
        }
        if let Some(d) = read3(t.normals(), "NORMAL")? {
            if let Some(nv) = nrm.as_deref_mut() {
                for (x, d) in nv.iter_mut().zip(d) {
                    *x += w * d;
                }
                touched_n |= w != 0.0;
            }
        }
        if let Some(d) = read3(t.tangents(), "TANGENT")? {
            if let Some(tv) = tan.as_deref_mut() {
                for (x, d) in tv.iter_mut().zip(d) {
                    *x += (w * d).extend(0.0);
                }
                touched_t |= w != 0.0;
            }
        }
    }
    if touched_n {
        if let Some(nv) = nrm {
            for x in nv.iter_mut() {
                *x = x.normalize_or_zero();
            }
        }
    }
    if touched_t {
        if let Some(tv) = tan {
            for x in tv.iter_mut() {
                let v = x.truncate().normalize_or_zero();
                *x = v.extend(x.w);
            }
        }
    }
    Ok(())
}

const MORPH_TYPES: &[(DataType, bool)] = &[
    (DataType::F32, false),
    (DataType::I8, false),
    (DataType::I8, true),
    (DataType::I16, false),
    (DataType::I16, true),
];

/// Appends the primitive's `n` vertices' influences to `inf`: every `JOINTS_n` / `WEIGHTS_n`
/// set, zero weights dropped (set 0's slots kept in place when it is the only set), then at
/// most [`MAX_INFLUENCES`] (or, with `keep_largest_four`, the four largest renormalised).
fn read_influences(
    p: &gltf::Primitive<'_>,
    buffers: &[Vec<u8>],
    n: usize,
    first: usize,
    inf: &mut Influences,
    options: &LoadOptions,
    here: &dyn Fn() -> String,
) -> Result<(), Error> {
    // (joint, weight, raw code) per vertex.
    let mut per: Vec<Vec<(u16, f32, u16)>> = vec![Vec::new(); n];
    let mut set = 0u32;
    loop {
        let (ja, wa) = (
            p.get(&Semantic::Joints(set)),
            p.get(&Semantic::Weights(set)),
        );
        let (ja, wa) = match (ja, wa) {
            (None, None) => break,
            (Some(j), Some(w)) => (j, w),
            _ => {
                return Err(err(format!(
                    "{}: JOINTS_{set} and WEIGHTS_{set} must come together",
                    here()
                )))
            }
        };
        expect(
            &ja,
            &format!("{}: JOINTS_{set}", here()),
            Dimensions::Vec4,
            &[(DataType::U8, false), (DataType::U16, false)],
        )?;
        expect(
            &wa,
            &format!("{}: WEIGHTS_{set}", here()),
            Dimensions::Vec4,
            &[
                (DataType::F32, false),
                (DataType::U8, true),
                (DataType::U16, true),
            ],
        )?;
        if ja.data_type() == DataType::U16 {
            inf.u16_indices = true;
        }
        let kind = match wa.data_type() {
            DataType::U8 => 1,
            DataType::U16 => 2,
            _ => 0,
        };
        inf.kind = Some(match inf.kind {
            None => kind,
            Some(k) if k == kind => k,
            Some(_) => 3,
        });
        let jv = read_uints::<4>(&ja, buffers, "JOINTS")?;
        let wv = read_floats::<4>(&wa, buffers, "WEIGHTS")?;
        // The stored codes (the normalized values times 255 or 65535, exact).
        let scale = match kind {
            1 => 255.0,
            2 => 65535.0,
            _ => 0.0,
        };
        if jv.len() != n || wv.len() != n {
            return Err(err(format!(
                "{}: {} joints and {} weights for {n} positions (set {set})",
                here(),
                jv.len(),
                wv.len()
            )));
        }
        for i in 0..n {
            for s in 0..4 {
                let j = u16::try_from(jv[i][s]).map_err(|_| err("joint index over 65535"))?;
                per[i].push((j, wv[i][s], (wv[i][s] * scale).round() as u16));
            }
        }
        set += 1;
    }
    if set == 0 {
        return Err(err(format!("{}: no JOINTS_0 / WEIGHTS_0", here())));
    }
    for (i, v) in per.iter_mut().enumerate() {
        // One set: its slots stay where they are (zero-weight slots included).
        if set > 1 {
            v.retain(|e| e.1 != 0.0);
        }
        let nonzero = v.iter().filter(|e| e.1 != 0.0).count();
        if nonzero > MAX_INFLUENCES && !options.keep_largest_four {
            return Err(err(format!(
                "{}: vertex {} has {nonzero} non-zero influences (at most {MAX_INFLUENCES} \
                 supported; LoadOptions::keep_largest_four keeps the 4 largest)",
                here(),
                first + i
            )));
        }
        if nonzero > 4 && options.keep_largest_four {
            v.retain(|e| e.1 != 0.0);
            // The four largest (ties: the earlier set and slot), in their original order,
            // renormalised to sum 1.
            let mut order: Vec<usize> = (0..v.len()).collect();
            order.sort_by(|&a, &b| v[b].1.total_cmp(&v[a].1).then(a.cmp(&b)));
            let mut keep = order[..4].to_vec();
            keep.sort_unstable();
            let sum: f32 = keep.iter().map(|&k| v[k].1).sum();
            *v = keep.iter().map(|&k| (v[k].0, v[k].1 / sum, 0)).collect();
            inf.kind = Some(3);
        }
        inf.slots = inf.slots.max(v.len()).max(1);
        let mut j = [[0u16; 4]; 2];
        let mut w = [[0f32; 4]; 2];
        let mut r = [[0u16; 4]; 2];
        for (s, e) in v.iter().enumerate().take(8) {
            j[s / 4][s % 4] = e.0;
            w[s / 4][s % 4] = e.1;
            r[s / 4][s % 4] = e.2;
        }
        for k in 0..2 {
            inf.joints[k].push(j[k]);
            inf.weights[k].push(w[k]);
            inf.raw[k].push(r[k]);
        }
    }
    Ok(())
}
