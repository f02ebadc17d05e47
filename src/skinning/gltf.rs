//! Skinned meshes and animations of glTF 2.0 files (feature `gltf`).
//!
//! Provides [`Model`]: one glTF skin with every node that has a mesh and that skin (its
//! [`Instance`]s, sharing the skeleton: one palette a frame skins them all), the skin's
//! joints and inverse bind matrices, the node hierarchy, and the animations, sampled by the
//! glTF 2.0 rules: LINEAR (rotations by shortest-path slerp), STEP and CUBICSPLINE, with `t`
//! clamped to each channel's own time range. [`Model::load`] gives the model of the first
//! skinned node in `nodes` order, [`Model::load_all`] one model per skin, [`Model::pick`]
//! the one node named or numbered. [`Model::joint_matrices`] gives `M_j = G_j · IBM_j`, with
//! `G_j` joint `j`'s global transform from the scene root (non-joint ancestors included);
//! the skinned mesh node's own transform is ignored, as glTF 2.0 says.
//!
//! Decoded (`gltf_accessors.rs`, `gltf_mesh.rs`): sparse accessors wherever they are
//! (§3.6.2.3); KHR_mesh_quantization (integer and normalized positions, normals, tangents,
//! weights; for a skinned mesh the dequantisation is in the inverse bind matrices, as the
//! extension says, so nothing more is applied here); TRIANGLE_STRIP and TRIANGLE_FAN as
//! triangle lists; morph targets at the default weights (the node's, else the mesh's);
//! `JOINTS_n` / `WEIGHTS_n` sets compacted to a vertex's non-zero influences.
//!
//! Refused with [`Error::Gltf`], never a panic: malformed or truncated files, buffers shorter
//! than declared, accessors or sparse blocks outside their buffers, sparse indices out of
//! order or range, points and lines primitives, morph weights that do not match the targets,
//! a vertex with more than 4 non-zero influences (unless [`LoadOptions::keep_largest_four`]),
//! non-finite or decreasing key times, node cycles, required extensions other than
//! KHR_mesh_quantization.

pub use super::gltf_mesh::Instance;
use super::pose::{keep_first, take_first, FromLocal, PALETTE_NS_PER_JOINT};
use super::{
    gltf_accessors, gltf_mesh, DqPalette, MatrixPalette, OutputLayout, Skeleton, Skin, Trs,
};
use crate::error::Error;
use glam::{Affine3A, Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::util::ReadOutputs;
use gltf::animation::{Interpolation, Property};
use std::path::Path;

fn err(m: impl Into<String>) -> Error {
    Error::Gltf(m.into())
}

/// One primitive's range of the model's vertices and its triangles.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Primitive {
    /// The first vertex of the primitive in [`Model::skin`].
    pub first_vertex: usize,
    /// Its vertices.
    pub vertex_count: usize,
}

#[derive(Clone, Debug)]
enum Values {
    Vec3(Vec<Vec3>),
    Quat(Vec<Quat>),
}

#[derive(Clone, Debug)]
struct Channel {
    node: usize,
    /// The node's joint in the model's [`Skeleton`] (`None`: not part of it).
    joint: Option<usize>,
    path: Property,
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Values,
    /// A linear rotation channel's key pairs, prepared at load ([`Arc::of`]): empty for the
    /// other channels.
    arcs: Vec<Arc>,
}

/// What [`slerp_shortest`] computes from the two keys of one interval of a linear rotation
/// channel alone (the normalised keys, the second's sign, their angle), made once at load so
/// a sample computes only what depends on the time: the same operations on the same values,
/// so the same bits.
#[derive(Clone, Copy, Debug)]
struct Arc {
    /// The first key, normalised.
    a: Quat,
    /// The second key, normalised and on `a`'s side.
    b: Quat,
    /// `a · b` (at most 1) above 0.9995: a normalised lerp.
    lerp: bool,
    /// The angle `acos(a · b)` and its sine (when not `lerp`).
    th: f32,
    s: f32,
}

impl Arc {
    /// The interval from key `a` to key `b` (as stored: normalised here).
    fn of(a: Quat, b: Quat) -> Arc {
        let (a, b) = (a.normalize(), b.normalize());
        let b = if a.dot(b) < 0.0 { -b } else { b };
        let d = a.dot(b).min(1.0);
        let lerp = d > 0.9995;
        let th = if lerp { 0.0 } else { d.acos() };
        Arc {
            a,
            b,
            lerp,
            th,
            s: th.sin(),
        }
    }

    /// [`slerp_shortest`] of the interval's keys at `u`.
    #[inline]
    fn at(&self, u: f32) -> Quat {
        let (a, b, th, s) = (self.a, self.b, self.th, self.s);
        if self.lerp {
            return a.lerp(b, u).normalize();
        }
        let (wa, wb) = (((1.0 - u) * th).sin() / s, (u * th).sin() / s);
        Quat::from_vec4(glam::Vec4::from(a) * wa + glam::Vec4::from(b) * wb).normalize()
    }
}

/// An animation of the model: its name and channels.
#[derive(Clone, Debug)]
pub struct Animation {
    /// The animation's name, if the file gives one.
    pub name: Option<String>,
    channels: Vec<Channel>,
}

impl Animation {
    /// The earliest and latest key time over all channels (`(0, 0)` without channels).
    #[must_use]
    pub fn time_range(&self) -> (f32, f32) {
        let mut r = (f32::INFINITY, f32::NEG_INFINITY);
        for c in &self.channels {
            if let (Some(a), Some(b)) = (c.times.first(), c.times.last()) {
                r = (r.0.min(*a), r.1.max(*b));
            }
        }
        if r.0 > r.1 {
            (0.0, 0.0)
        } else {
            r
        }
    }
}

/// How [`Model::load_with`] reads a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Divide each vertex's weights by their sum (off by default: weights are used as
    /// stored, as glTF requires them to sum to 1; unorm8 weights often sum to 0.996-1.004).
    /// The skin then holds `f32` weights.
    pub renormalize: bool,
    /// For a vertex with more than 4 non-zero influences (`JOINTS_1` / `WEIGHTS_1` and
    /// up): keep the 4 largest and divide them by their sum, as game engines do (off by
    /// default: such a vertex is an error). The skin then holds `f32` weights.
    pub keep_largest_four: bool,
}

/// Where each channel of one animation was last sampled: one per instance playing it
/// (from [`Model::cursor`]), so [`Model::sample_into`] finds the next keys in O(1) amortised.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cursor {
    animation: usize,
    keys: Vec<u32>,
}

impl Cursor {
    /// The animation this cursor plays.
    #[must_use]
    pub fn animation(&self) -> usize {
        self.animation
    }
}

/// One instance of [`Model::sample_batch`]: the time to sample, the instance's cursor (which
/// animation it plays) and its local pose.
#[derive(Debug)]
pub struct SampleItem<'a> {
    /// Seconds into the cursor's animation.
    pub time: f32,
    /// The instance's playback cursor.
    pub cursor: &'a mut Cursor,
    /// Where its local pose goes (the skeleton's length).
    pub local: &'a mut [Trs],
}

/// What sampling one channel costs the parallel decision (key step, slerp; measured on the
/// AMD EPYC at about 30 ns).
const CHANNEL_NS: f32 = 30.0;

/// One skinned mesh of a [`FrameItem`]: a skin of the model's skeleton and the float buffer
/// its skinned vertices go to (laid out by the batch's [`OutputLayout`]).
#[derive(Debug)]
pub struct FrameMesh<'a> {
    /// The bind data (instances may share one).
    pub skin: &'a Skin,
    /// Where its skinned vertices go.
    pub out: &'a mut [f32],
}

/// One character of [`Model::frame_dqs_batch`] / [`Model::frame_lbs_batch`]: what to sample,
/// its local pose and palette (updated in place), and the meshes its palette skins. Every
/// buffer is the caller's, made once.
#[derive(Debug)]
pub struct FrameItem<'a, 'm, P> {
    /// Seconds into the cursor's animation (unused without a cursor).
    pub time: f32,
    /// The character's playback cursor (which animation it plays); `None`: the rest pose.
    pub cursor: Option<&'a mut Cursor>,
    /// Its local pose (the skeleton's length), written by the sampling.
    pub local: &'a mut [Trs],
    /// Its palette ([`DqPalette`] or [`MatrixPalette`]), updated from the local pose.
    pub palette: &'a mut P,
    /// The meshes it skins (one for most characters; several where meshes share the
    /// skeleton, as a model's [`instances`](Model::instances) do).
    pub meshes: &'a mut [FrameMesh<'m>],
}

/// The skinned mesh of a glTF file with its skeleton and animations.
#[derive(Clone, Debug)]
pub struct Model {
    instances: Vec<Instance>,
    gltf_skin: usize,
    parents: Vec<Option<usize>>,
    rest: Vec<Trs>,
    joints: Vec<usize>,
    ibms: Vec<Affine3A>,
    animations: Vec<Animation>,
    skeleton: Skeleton,
}

impl Model {
    /// Loads a `.gltf` (buffers as data URIs or files beside it) or `.glb` file.
    pub fn load(path: impl AsRef<Path>) -> Result<Model, Error> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// [`load`](Self::load) with options.
    pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Model, Error> {
        let path = path.as_ref();
        let bytes =
            std::fs::read(path).map_err(|e| err(format!("cannot read {}: {e}", path.display())))?;
        Self::from_slice_with(&bytes, path.parent(), options)
    }

    /// Loads a glTF or GLB file held in memory; `base` is where external buffer files are
    /// looked for (`None`: external buffers are an error).
    pub fn from_slice(bytes: &[u8], base: Option<&Path>) -> Result<Model, Error> {
        Self::from_slice_with(bytes, base, &LoadOptions::default())
    }

    /// [`from_slice`](Self::from_slice) with options.
    pub fn from_slice_with(
        bytes: &[u8],
        base: Option<&Path>,
        options: &LoadOptions,
    ) -> Result<Model, Error> {
        let mut first = Self::load_models(bytes, base, options, true)?;
        Ok(first.swap_remove(0))
    }

    /// Every skinned node of a `.gltf` or `.glb` file: one [`Model`] per glTF skin that a
    /// node with a mesh uses, in the order of each skin's first such node in `nodes`; each
    /// model's [`instances`](Self::instances) are the nodes using that skin, in `nodes`
    /// order, sharing its skeleton (so one palette a frame skins them all).
    pub fn load_all(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Vec<Model>, Error> {
        let path = path.as_ref();
        let bytes =
            std::fs::read(path).map_err(|e| err(format!("cannot read {}: {e}", path.display())))?;
        Self::from_slice_all(&bytes, path.parent(), options)
    }

    /// [`load_all`](Self::load_all) of a file held in memory.
    pub fn from_slice_all(
        bytes: &[u8],
        base: Option<&Path>,
        options: &LoadOptions,
    ) -> Result<Vec<Model>, Error> {
        Self::load_models(bytes, base, options, false)
    }

    /// The model of `models` (from [`load_all`](Self::load_all)) with the instance `key`
    /// names, holding only that instance: `key` is a skinned node's exact name, else its
    /// index in the file's `nodes` in decimal. Error: no such instance (the message lists
    /// them).
    pub fn pick(models: Vec<Model>, key: &str) -> Result<Model, Error> {
        let mut list = Vec::new();
        for m in &models {
            for i in &m.instances {
                list.push(format!(
                    "{} `{}`",
                    i.node(),
                    i.name().unwrap_or("(unnamed)")
                ));
            }
        }
        for m in models {
            if let Some(i) = m.find_instance(key) {
                return Ok(m.only_instance(i).expect("found"));
            }
        }
        Err(err(format!(
            "no skinned node `{key}` (the skinned nodes: {})",
            list.join(", ")
        )))
    }

    fn load_models(
        bytes: &[u8],
        base: Option<&Path>,
        options: &LoadOptions,
        only_first: bool,
    ) -> Result<Vec<Model>, Error> {
        let g = parse(bytes)?;
        let doc = &g.document;
        check_accessors(doc)?;
        // Buffers, each at least as long as declared.
        let mut buffers: Vec<Vec<u8>> = Vec::new();
        for b in doc.buffers() {
            let data = match b.source() {
                gltf::buffer::Source::Bin => g.blob.clone().ok_or_else(|| {
                    err(format!(
                        "buffer {} needs the GLB BIN chunk, which is missing",
                        b.index()
                    ))
                })?,
                gltf::buffer::Source::Uri(uri) => read_uri(uri, base)?,
            };
            if data.len() < b.length() {
                return Err(err(format!(
                    "buffer {} is truncated: {} bytes, {} declared",
                    b.index(),
                    data.len(),
                    b.length()
                )));
            }
            buffers.push(data);
        }
        gltf_accessors::check_all(doc, &buffers)?;

        // Node hierarchy.
        let n_nodes = doc.nodes().len();
        let mut parents = vec![None; n_nodes];
        for node in doc.nodes() {
            for c in node.children() {
                if parents[c.index()].is_some() {
                    return Err(err(format!("node {} has two parents", c.index())));
                }
                parents[c.index()] = Some(node.index());
            }
        }
        for start in 0..n_nodes {
            let (mut k, mut steps) = (start, 0);
            while let Some(p) = parents[k] {
                k = p;
                steps += 1;
                if steps > n_nodes {
                    return Err(err("the node hierarchy has a cycle"));
                }
            }
        }
        let rest: Vec<Trs> = doc
            .nodes()
            .map(|n| {
                let (t, r, s) = n.transform().decomposed();
                Trs {
                    translation: Vec3::from(t),
                    rotation: Quat::from_array(r),
                    scale: Vec3::from(s),
                }
            })
            .collect();

        // The skinned mesh nodes, grouped by skin in the order of each skin's first node.
        let mut groups: Vec<(gltf::Skin<'_>, Vec<gltf::Node<'_>>)> = Vec::new();
        for n in doc.nodes() {
            if let (Some(_), Some(s)) = (n.mesh(), n.skin()) {
                match groups.iter_mut().find(|g| g.0.index() == s.index()) {
                    Some(g) => g.1.push(n),
                    None => groups.push((s, vec![n])),
                }
            }
        }
        if groups.is_empty() {
            return Err(err("no node has both a mesh and a skin"));
        }
        if only_first {
            groups.truncate(1);
        }
        let mut models = Vec::with_capacity(groups.len());
        for (gskin, nodes) in &groups {
            models.push(Self::load_group(
                doc, &buffers, &parents, &rest, gskin, nodes, options,
            )?);
        }
        Ok(models)
    }

    /// The model of glTF skin `gskin` and the skinned nodes `nodes` that use it.
    #[allow(clippy::too_many_arguments)]
    fn load_group(
        doc: &gltf::Document,
        buffers: &[Vec<u8>],
        parents: &[Option<usize>],
        rest: &[Trs],
        gskin: &gltf::Skin<'_>,
        nodes: &[gltf::Node<'_>],
        options: &LoadOptions,
    ) -> Result<Model, Error> {
        let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).map(Vec::as_slice);
        let n_nodes = parents.len();
        let joints: Vec<usize> = gskin.joints().map(|j| j.index()).collect();
        if joints.is_empty() {
            return Err(err("the skin has no joints"));
        }
        let ibms: Vec<Affine3A> = match gskin.inverse_bind_matrices() {
            None => vec![Affine3A::IDENTITY; joints.len()],
            Some(a) => {
                check_type(
                    Some(a.clone()),
                    "inverseBindMatrices",
                    Dimensions::Mat4,
                    &[DataType::F32],
                )?;
                let m: Vec<Affine3A> =
                    gltf_accessors::read_floats::<16>(&a, buffers, "inverseBindMatrices")?
                        .iter()
                        .map(|m| Affine3A::from_mat4(Mat4::from_cols_array(m)))
                        .collect();
                if m.len() != joints.len() {
                    return Err(err(format!(
                        "{} inverse bind matrices for {} joints",
                        m.len(),
                        joints.len()
                    )));
                }
                m
            }
        };

        // The skeleton: the skin's joints and all their ancestors, parents first (by depth,
        // then node index).
        let mut needed = vec![false; n_nodes];
        for &j in &joints {
            let mut k = Some(j);
            while let Some(x) = k {
                if needed[x] {
                    break;
                }
                needed[x] = true;
                k = parents[x];
            }
        }
        let depth = |mut x: usize| {
            let mut d = 0usize;
            while let Some(p) = parents[x] {
                d += 1;
                x = p;
            }
            d
        };
        let mut order: Vec<(usize, usize)> = (0..n_nodes)
            .filter(|&x| needed[x])
            .map(|x| (depth(x), x))
            .collect();
        order.sort_unstable();
        let mut skel_of: Vec<Option<usize>> = vec![None; n_nodes];
        for (i, &(_, x)) in order.iter().enumerate() {
            skel_of[x] = Some(i);
        }
        let skeleton = Skeleton::new(
            order
                .iter()
                .map(|&(_, x)| {
                    doc.nodes()
                        .nth(x)
                        .and_then(|n| n.name())
                        .unwrap_or("")
                        .to_string()
                })
                .collect(),
            order
                .iter()
                .map(|&(_, x)| parents[x].and_then(|p| skel_of[p]))
                .collect(),
            order.iter().map(|&(_, x)| rest[x]).collect(),
            joints
                .iter()
                .map(|&j| skel_of[j].expect("every joint is in the skeleton"))
                .collect(),
            ibms.clone(),
        )?;

        // Every node of the group, its mesh skinned by this skin.
        let instances = nodes
            .iter()
            .map(|n| gltf_mesh::load_instance(n, buffers, joints.len(), options))
            .collect::<Result<Vec<_>, Error>>()?;

        // Animations.
        let mut animations = Vec::new();
        for a in doc.animations() {
            let mut channels = Vec::new();
            for (ci, c) in a.channels().enumerate() {
                let path = c.target().property();
                if path == Property::MorphTargetWeights {
                    continue;
                }
                let smp = c.sampler();
                check_type(
                    Some(smp.input()),
                    "animation input",
                    Dimensions::Scalar,
                    &[DataType::F32],
                )?;
                let (odims, otypes): (Dimensions, &[DataType]) = if path == Property::Rotation {
                    (
                        Dimensions::Vec4,
                        &[
                            DataType::F32,
                            DataType::I8,
                            DataType::U8,
                            DataType::I16,
                            DataType::U16,
                        ],
                    )
                } else {
                    (Dimensions::Vec3, &[DataType::F32])
                };
                check_type(Some(smp.output()), "animation output", odims, otypes)?;
                let r = c.reader(get);
                let times: Vec<f32> = r
                    .read_inputs()
                    .ok_or_else(|| {
                        err(format!(
                            "animation {} channel {ci}: no key times",
                            a.index()
                        ))
                    })?
                    .collect();
                let values = match r.read_outputs().ok_or_else(|| {
                    err(format!("animation {} channel {ci}: no values", a.index()))
                })? {
                    ReadOutputs::Translations(it) => Values::Vec3(it.map(Vec3::from).collect()),
                    ReadOutputs::Scales(it) => Values::Vec3(it.map(Vec3::from).collect()),
                    ReadOutputs::Rotations(it) => {
                        Values::Quat(it.into_f32().map(Quat::from_array).collect())
                    }
                    ReadOutputs::MorphTargetWeights(_) => continue,
                };
                let interpolation = c.sampler().interpolation();
                let per = if interpolation == Interpolation::CubicSpline {
                    3
                } else {
                    1
                };
                let nv = match &values {
                    Values::Vec3(v) => v.len(),
                    Values::Quat(v) => v.len(),
                };
                if !times.iter().all(|t| t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
                    return Err(err(format!(
                        "animation {} channel {ci}: key times not finite and increasing",
                        a.index()
                    )));
                }
                if times.is_empty() || nv != per * times.len() {
                    return Err(err(format!(
                        "animation {} channel {ci}: {nv} values for {} key times",
                        a.index(),
                        times.len()
                    )));
                }
                let node = c.target().node().index();
                let arcs = match &values {
                    Values::Quat(v) if interpolation == Interpolation::Linear => {
                        v.windows(2).map(|w| Arc::of(w[0], w[1])).collect()
                    }
                    _ => Vec::new(),
                };
                channels.push(Channel {
                    node,
                    joint: skel_of.get(node).copied().flatten(),
                    path,
                    interpolation,
                    times,
                    values,
                    arcs,
                });
            }
            animations.push(Animation {
                name: a.name().map(str::to_string),
                channels,
            });
        }
        Ok(Model {
            instances,
            gltf_skin: gskin.index(),
            parents: parents.to_vec(),
            rest: rest.to_vec(),
            joints,
            ibms,
            animations,
            skeleton,
        })
    }

    /// The first instance's skin (see [`instances`](Self::instances)): every primitive's
    /// vertices, in primitive order, with 4 influence slots.
    #[must_use]
    pub fn skin(&self) -> &Skin {
        &self.instances[0].skin
    }

    /// The first instance's primitives' vertex ranges.
    #[must_use]
    pub fn primitives(&self) -> &[Primitive] {
        &self.instances[0].primitives
    }

    /// The first instance's triangles (of its TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN
    /// primitives), as indices into its skin's vertices.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.instances[0].triangles
    }

    /// The nodes with a mesh and this model's skin, in `nodes` order (at least one; the
    /// first is the one [`skin`](Self::skin), [`mesh_node`](Self::mesh_node) and the like
    /// describe). They share the skeleton: [`joint_matrices`](Self::joint_matrices),
    /// [`sample_into`](Self::sample_into) and the palettes built from them skin every one.
    #[must_use]
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// The instance whose node is named exactly `key`, else the one whose index in the
    /// file's `nodes` `key` spells in decimal.
    #[must_use]
    pub fn find_instance(&self, key: &str) -> Option<usize> {
        self.instances
            .iter()
            .position(|i| i.name() == Some(key))
            .or_else(|| {
                let n = key.parse::<usize>().ok()?;
                self.instances.iter().position(|i| i.node() == n)
            })
    }

    /// This model with only instance `i` (`None`: no such instance).
    #[must_use]
    pub fn only_instance(mut self, i: usize) -> Option<Model> {
        if i >= self.instances.len() {
            return None;
        }
        let keep = self.instances.swap_remove(i);
        self.instances = vec![keep];
        Some(self)
    }

    /// The index of this model's skin in the file's `skins`.
    #[must_use]
    pub fn gltf_skin(&self) -> usize {
        self.gltf_skin
    }

    /// Joints of the skin (the palette length).
    #[must_use]
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// The index in `nodes` of the skinned mesh node.
    #[must_use]
    pub fn mesh_node(&self) -> usize {
        self.instances[0].node
    }

    /// The skeleton of the skin: its joints and their ancestors, parents first, with names,
    /// rest pose, palette joints and inverse bind matrices (for the pose pipeline: local
    /// pose, [`Skeleton::local_to_model`], the palettes' `update_from_model`).
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// A playback cursor for animation `animation` (`None` when there is no such
    /// animation): one per instance, made once, passed to every
    /// [`sample_into`](Self::sample_into) of that animation.
    #[must_use]
    pub fn cursor(&self, animation: usize) -> Option<Cursor> {
        self.animations.get(animation).map(|a| Cursor {
            animation,
            keys: vec![0; a.channels.len()],
        })
    }

    /// The local pose of the [`skeleton`](Self::skeleton) at `time` of animation
    /// `cursor`'s animation, into `out`: the rest pose, then every channel on a skeleton joint
    /// sampled as [`joint_matrices`](Self::joint_matrices) samples it (the same values). The
    /// cursor remembers each channel's key, so playback (time moving forward a little each
    /// call) finds its keys in a few steps, without a search; any time works, at the cost of
    /// a binary search. Allocates nothing.
    ///
    /// Errors ([`Error::InvalidSkin`], nothing written): a time that is not finite, `out` not
    /// the skeleton's length, a cursor of another model (its channel count differs).
    pub fn sample_into(
        &self,
        time: f32,
        cursor: &mut Cursor,
        out: &mut [Trs],
    ) -> Result<(), Error> {
        if !time.is_finite() {
            return Err(Error::InvalidSkin(format!(
                "animation time {time} is not finite"
            )));
        }
        let a = self
            .animations
            .get(cursor.animation)
            .filter(|a| a.channels.len() == cursor.keys.len())
            .ok_or_else(|| Error::InvalidSkin("a cursor of another model".into()))?;
        let n = self.skeleton.len();
        if out.len() != n {
            return Err(Error::InvalidSkin(format!(
                "local pose: {} entries, the skeleton needs {n}",
                out.len()
            )));
        }
        self.sample_checked(a, time, cursor, out);
        Ok(())
    }

    /// [`sample_into`](Self::sample_into) of many instances in one call, shared across
    /// cores by `engine`'s time-based policy (each item sampled as the one-item call does:
    /// the same values). Allocates nothing.
    ///
    /// Errors ([`Error::InvalidSkin`], naming the first bad item; checked before anything is
    /// written): a time that is not finite, a cursor of another model, a local pose not the
    /// skeleton's length.
    pub fn sample_batch(
        &self,
        engine: &crate::Engine,
        items: &mut [SampleItem<'_>],
    ) -> Result<(), Error> {
        let n = self.skeleton.len();
        let mut channels = 0usize;
        for (i, it) in items.iter().enumerate() {
            let bad = |m: String| Error::InvalidSkin(format!("batch item {i}: {m}"));
            if !it.time.is_finite() {
                return Err(bad(format!("animation time {} is not finite", it.time)));
            }
            let a = self
                .animations
                .get(it.cursor.animation)
                .filter(|a| a.channels.len() == it.cursor.keys.len())
                .ok_or_else(|| bad("a cursor of another model".into()))?;
            if it.local.len() != n {
                return Err(bad(format!(
                    "local pose: {} entries, the skeleton needs {n}",
                    it.local.len()
                )));
            }
            channels += a.channels.len();
        }
        let len = items.len();
        let per = channels as f32 / len.max(1) as f32;
        let cost = crate::par::Cost {
            bytes: (n * core::mem::size_of::<Trs>()).min(u32::MAX as usize) as u32,
            ns: per * CHANNEL_NS,
        };
        crate::par::run_grain(
            crate::par::Each(items),
            len,
            1,
            engine.policy(),
            cost,
            &|part: crate::par::Each<'_, SampleItem<'_>>| {
                for it in part.0.iter_mut() {
                    let a = &self.animations[it.cursor.animation];
                    self.sample_checked(a, it.time, it.cursor, it.local);
                }
            },
        );
        Ok(())
    }

    /// A whole frame of many characters in one call, split across cores once: per item,
    /// [`sample_into`](Self::sample_into) (or the rest pose without a cursor), then
    /// [`DqPalette::update_from_local`], then [`Engine::skin_dqs_into`](crate::Engine::skin_dqs_into)
    /// of each of its meshes by `layout` (in floats). Each item runs on one thread, start
    /// to end, so its local pose, palette and outputs are those of the step-by-step calls
    /// ([`sample_batch`](Self::sample_batch), [`Engine::dq_palettes_batch`](crate::Engine::dq_palettes_batch),
    /// [`Engine::skin_dqs_batch`](crate::Engine::skin_dqs_batch)), bit for bit, serial or
    /// parallel; the items are shared across cores by `engine`'s time-based policy (one
    /// split and join a frame, instead of one a step). Allocates nothing once every palette
    /// has been updated once.
    ///
    /// Errors, checked before anything is written (naming the first bad item:
    /// [`Error::InvalidSkin`] with `batch item i` in its message, or [`Error::InItem`]): a
    /// time that is not finite, a cursor of another model, a local pose not the skeleton's
    /// length, a mesh whose skin uses joints the skeleton's palette lacks
    /// ([`Error::JointOutOfRange`]) or whose buffer does not fit the layout (as
    /// [`Engine::skin_dqs_into`](crate::Engine::skin_dqs_into)). A joint DQS cannot
    /// represent is found only while the item runs: [`Error::InItem`] holding its
    /// [`Error::UnsupportedJoint`] (of the lowest failing item), after the other items are
    /// done; that item's local pose and cursor are sampled, its palette and meshes
    /// unchanged.
    ///
    /// ```
    /// use dualquat::skinning::gltf::{FrameItem, FrameMesh, Model};
    /// use dualquat::skinning::{DqPalette, OutputLayout, Trs};
    /// use dualquat::Engine;
    /// use glam::Affine3A;
    /// let m = Model::load("tests/data/Fox.glb")?;
    /// let sk = m.skeleton();
    /// let skin = m.skin().clone().with_normals(&vec![glam::Vec3::Y; m.skin().len()])?;
    /// // Made once: a character's cursor, local pose, palette and vertex buffer.
    /// let mut cursor = m.cursor(0).unwrap();
    /// let mut local = vec![Trs::IDENTITY; sk.len()];
    /// let mut palette = DqPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()])?;
    /// let layout = OutputLayout::POSITION_NORMAL_8;
    /// let mut vb = vec![0.0f32; skin.len() * layout.stride];
    /// // Each frame:
    /// let mut meshes = [FrameMesh { skin: &skin, out: &mut vb }];
    /// let mut items = [FrameItem {
    ///     time: 0.5,
    ///     cursor: Some(&mut cursor),
    ///     local: &mut local,
    ///     palette: &mut palette,
    ///     meshes: &mut meshes,
    /// }];
    /// m.frame_dqs_batch(&Engine::new(), &mut items, &layout)?;
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn frame_dqs_batch(
        &self,
        engine: &crate::Engine,
        items: &mut [FrameItem<'_, '_, DqPalette>],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.frame_batch(engine, items, layout)
    }

    /// [`frame_dqs_batch`](Self::frame_dqs_batch) with LBS: [`MatrixPalette::update_from_local`]
    /// and [`Engine::skin_lbs_into`](crate::Engine::skin_lbs_into) (the same bits as
    /// [`sample_batch`](Self::sample_batch), [`Engine::matrix_palettes_batch`](crate::Engine::matrix_palettes_batch)
    /// and [`Engine::skin_lbs_batch`](crate::Engine::skin_lbs_batch)). Errors: as
    /// [`frame_dqs_batch`](Self::frame_dqs_batch), except that every LBS palette can be
    /// built, so every error is found before anything is written.
    pub fn frame_lbs_batch(
        &self,
        engine: &crate::Engine,
        items: &mut [FrameItem<'_, '_, MatrixPalette>],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        self.frame_batch(engine, items, layout)
    }

    fn frame_batch<P: FromLocal>(
        &self,
        engine: &crate::Engine,
        items: &mut [FrameItem<'_, '_, P>],
        layout: &OutputLayout,
    ) -> Result<(), Error> {
        let sk = &self.skeleton;
        let (n, pal_len) = (sk.len(), sk.palette_len());
        let (mut channels, mut vertices) = (0usize, 0usize);
        for (i, it) in items.iter().enumerate() {
            let bad = |m: String| Error::InvalidSkin(format!("batch item {i}: {m}"));
            if let Some(c) = it.cursor.as_deref() {
                if !it.time.is_finite() {
                    return Err(bad(format!("animation time {} is not finite", it.time)));
                }
                let a = self
                    .animations
                    .get(c.animation)
                    .filter(|a| a.channels.len() == c.keys.len())
                    .ok_or_else(|| bad("a cursor of another model".into()))?;
                channels += a.channels.len();
            }
            if it.local.len() != n {
                return Err(bad(format!(
                    "local pose: {} entries, the skeleton needs {n}",
                    it.local.len()
                )));
            }
            for (k, m) in it.meshes.iter().enumerate() {
                super::output::check(m.skin, pal_len, layout, m.out.len(), 1).map_err(
                    |e| match e {
                        Error::InvalidSkin(s) => bad(format!("mesh {k}: {s}")),
                        e => Error::InItem {
                            item: i,
                            error: Box::new(e),
                        },
                    },
                )?;
                vertices = vertices.saturating_add(m.skin.len());
            }
        }
        if items.is_empty() {
            return Ok(());
        }
        // One item's cost for the parallel decision: the mean item's channels, joints and
        // vertices (bind data read and the layout's stride written).
        let len = items.len();
        let per = |x: usize| x as f32 / len as f32;
        let v = P::VERTEX_COST;
        let cost = crate::par::Cost {
            bytes: (per(vertices) * (44 + 4 * layout.stride) as f32).min(u32::MAX as f32) as u32,
            ns: per(channels) * CHANNEL_NS + n as f32 * PALETTE_NS_PER_JOINT + per(vertices) * v.ns,
        };
        let first_err = std::sync::Mutex::new(None);
        let one = engine.serial();
        crate::par::run_grain(
            crate::par::EachAt { start: 0, items },
            len,
            1,
            engine.policy(),
            cost,
            &|part: crate::par::EachAt<'_, FrameItem<'_, '_, P>>| {
                for (k, it) in part.items.iter_mut().enumerate() {
                    match it.cursor.as_deref_mut() {
                        Some(c) => {
                            let a = &self.animations[c.animation];
                            self.sample_checked(a, it.time, c, it.local);
                        }
                        None => it.local.copy_from_slice(sk.rest_pose()),
                    }
                    if let Err(e) = it.palette.update(sk, it.local) {
                        keep_first(&first_err, part.start + k, e);
                        continue;
                    }
                    for m in it.meshes.iter_mut() {
                        // Checked above (`output::check`): the call without its checks.
                        it.palette.skin_checked(&one, m.skin, m.out, layout);
                    }
                }
            },
        );
        take_first(first_err)
    }

    /// The body of [`sample_into`](Self::sample_into) once its checks have passed.
    fn sample_checked(&self, a: &Animation, time: f32, cursor: &mut Cursor, out: &mut [Trs]) {
        out.copy_from_slice(self.skeleton.rest_pose());
        for (c, hint) in a.channels.iter().zip(cursor.keys.iter_mut()) {
            if let Some(j) = c.joint {
                sample_hinted(c, time, hint, &mut out[j]);
            }
        }
    }

    /// The animations, in file order.
    #[must_use]
    pub fn animations(&self) -> &[Animation] {
        &self.animations
    }

    /// The animation named exactly `key`, else the one whose index `key` spells in decimal.
    #[must_use]
    pub fn find_animation(&self, key: &str) -> Option<usize> {
        self.animations
            .iter()
            .position(|a| a.name.as_deref() == Some(key))
            .or_else(|| {
                key.parse::<usize>()
                    .ok()
                    .filter(|&i| i < self.animations.len())
            })
    }

    /// The joint matrices `M_j = G_j · IBM_j` with the nodes at rest (their own TRS) or, with
    /// `animation`, sampled at `time` (clamped to each channel's range). An out-of-range
    /// animation index samples the rest pose.
    #[must_use]
    pub fn joint_matrices(&self, animation: Option<usize>, time: f32) -> Vec<Affine3A> {
        let mut local = self.rest.clone();
        if let Some(a) = animation.and_then(|i| self.animations.get(i)) {
            for c in &a.channels {
                if let Some(trs) = local.get_mut(c.node) {
                    sample(c, time, trs);
                }
            }
        }
        let mut global: Vec<Option<Affine3A>> = vec![None; local.len()];
        self.joints
            .iter()
            .zip(&self.ibms)
            .map(|(&j, ibm)| global_of(j, &self.parents, &local, &mut global) * *ibm)
            .collect()
    }
}

fn global_of(
    n: usize,
    parents: &[Option<usize>],
    local: &[Trs],
    memo: &mut [Option<Affine3A>],
) -> Affine3A {
    // The hierarchy has no cycles (checked at load): walk up, then compose down.
    let mut chain = vec![n];
    let mut k = n;
    while let Some(p) = parents[k] {
        if memo[k].is_some() {
            break;
        }
        chain.push(p);
        k = p;
    }
    let mut acc = Affine3A::IDENTITY;
    for &c in chain.iter().rev() {
        acc = match memo[c] {
            Some(g) => g,
            None => {
                let g = acc * local[c].to_affine();
                memo[c] = Some(g);
                g
            }
        };
    }
    acc
}

/// Samples channel `c` at `time` into `trs` (glTF 2.0 Appendix C).
fn sample(c: &Channel, time: f32, trs: &mut Trs) {
    let times = &c.times;
    let last = times.len() - 1;
    let t = time.clamp(times[0], times[last]);
    // k: the last key at or before t (0 when t is at the start).
    let k = times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(last);
    sample_at(c, t, k, trs);
}

/// [`sample`] with the key found from `hint` (the key of the previous call): a few steps
/// forward for playback, a binary search otherwise. The same key as [`sample`]'s search, so
/// the same result.
fn sample_hinted(c: &Channel, time: f32, hint: &mut u32, trs: &mut Trs) {
    let times = &c.times;
    let last = times.len() - 1;
    let t = time.clamp(times[0], times[last]);
    let mut k = (*hint as usize).min(last);
    if times[k] <= t {
        let mut steps = 0;
        while k < last && times[k + 1] <= t && steps < 4 {
            k += 1;
            steps += 1;
        }
        if k < last && times[k + 1] <= t {
            k = times
                .partition_point(|&x| x <= t)
                .saturating_sub(1)
                .min(last);
        }
    } else {
        k = times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(last);
    }
    *hint = u32::try_from(k).unwrap_or(u32::MAX);
    sample_at(c, t, k, trs);
}

/// Channel `c` at the clamped time `t`, whose key is `k`, into `trs`.
fn sample_at(c: &Channel, t: f32, k: usize, trs: &mut Trs) {
    let times = &c.times;
    let last = times.len() - 1;
    let (k1, u, dt) = if k == last || c.interpolation == Interpolation::Step {
        (k, 0.0, 0.0)
    } else {
        let dt = times[k + 1] - times[k];
        let u = if dt > 0.0 {
            ((t - times[k]) / dt).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (k + 1, u, dt)
    };
    match &c.values {
        Values::Vec3(v) => {
            let val = match c.interpolation {
                Interpolation::CubicSpline => hermite(
                    v[3 * k + 1],
                    v[3 * k + 2] * dt,
                    v[3 * k1 + 1],
                    v[3 * k1] * dt,
                    u,
                ),
                _ => v[k].lerp(v[k1], u),
            };
            if c.path == Property::Translation {
                trs.translation = val;
            } else {
                trs.scale = val;
            }
        }
        Values::Quat(v) => {
            let q = match c.interpolation {
                Interpolation::CubicSpline => {
                    let h = |i: usize| glam::Vec4::from(v[i]);
                    let r = hermite4(
                        h(3 * k + 1),
                        h(3 * k + 2) * dt,
                        h(3 * k1 + 1),
                        h(3 * k1) * dt,
                        u,
                    );
                    Quat::from_vec4(r).normalize()
                }
                Interpolation::Step => v[k].normalize(),
                // Keys k and k + 1 as prepared at load; the last key alone as before.
                Interpolation::Linear => match c.arcs.get(k).filter(|_| k1 == k + 1) {
                    Some(arc) => arc.at(u),
                    None => slerp_shortest(v[k].normalize(), v[k1].normalize(), u),
                },
            };
            trs.rotation = q;
        }
    }
}

fn hermite(p0: Vec3, m0: Vec3, p1: Vec3, m1: Vec3, s: f32) -> Vec3 {
    let (s2, s3) = (s * s, s * s * s);
    p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + m0 * (s3 - 2.0 * s2 + s)
        + p1 * (-2.0 * s3 + 3.0 * s2)
        + m1 * (s3 - s2)
}

fn hermite4(p0: glam::Vec4, m0: glam::Vec4, p1: glam::Vec4, m1: glam::Vec4, s: f32) -> glam::Vec4 {
    let (s2, s3) = (s * s, s * s * s);
    p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + m0 * (s3 - 2.0 * s2 + s)
        + p1 * (-2.0 * s3 + 3.0 * s2)
        + m1 * (s3 - s2)
}

/// Slerp along the shorter arc (`b` negated when `a · b < 0`).
fn slerp_shortest(a: Quat, b: Quat, u: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let d = a.dot(b).min(1.0);
    if d > 0.9995 {
        return a.lerp(b, u).normalize();
    }
    let th = d.acos();
    let s = th.sin();
    let (wa, wb) = (((1.0 - u) * th).sin() / s, (u * th).sin() / s);
    Quat::from_vec4(glam::Vec4::from(a) * wa + glam::Vec4::from(b) * wb).normalize()
}

/// Parses and validates the JSON, with one exception to the `gltf` crate's validation: a
/// required `KHR_mesh_quantization` is accepted (its attribute types are decoded here).
fn parse(bytes: &[u8]) -> Result<gltf::Gltf, Error> {
    use gltf::json::validation::Validate;
    let g = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| err(format!("malformed file: {e}")))?;
    let root = g.document.as_json();
    // gltf-json's own POSITION check indexes `accessors` before the index is validated
    // (a panic on a bad index): checked here first.
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            for (sem, a) in &p.attributes {
                if a.value() >= root.accessors.len() {
                    return Err(err(format!(
                        "malformed file: meshes[{mi}].primitives[{pi}] attribute {sem:?} names accessor {}, of {}",
                        a.value(),
                        root.accessors.len()
                    )));
                }
            }
        }
    }
    // Nor does it check animation channel targets (`Channel::target().node()` unwraps).
    for (ai, a) in root.animations.iter().enumerate() {
        for (ci, c) in a.channels.iter().enumerate() {
            let bad_path = !matches!(c.target.path, gltf::json::validation::Checked::Valid(_));
            if c.target.node.value() >= root.nodes.len() || bad_path {
                return Err(err(format!(
                    "malformed file: animations[{ai}].channels[{ci}] targets node {} ({} nodes){}",
                    c.target.node.value(),
                    root.nodes.len(),
                    if bad_path {
                        " with an unknown path"
                    } else {
                        ""
                    }
                )));
            }
        }
    }
    let ours: Vec<String> = root
        .extensions_required
        .iter()
        .enumerate()
        .filter(|(_, e)| e.as_str() == "KHR_mesh_quantization")
        .map(|(i, e)| format!("extensionsRequired[{i}] = \"{e}\""))
        .collect();
    let mut errors = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path, e| {
        let path = path();
        let unsupported = e == gltf::json::validation::Error::Unsupported;
        if unsupported && path.as_str().starts_with("extensionsRequired[") {
            if !ours.iter().any(|o| o == path.as_str()) {
                errors.push(format!(
                    "{path}: a required extension that is not supported"
                ));
            }
        } else {
            errors.push(format!("{path}: {e}"));
        }
    });
    if errors.is_empty() {
        Ok(g)
    } else {
        Err(err(format!("malformed file: {}", errors.join("; "))))
    }
}

fn read_uri(uri: &str, base: Option<&Path>) -> Result<Vec<u8>, Error> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or_else(|| err("a data URI that is not base64"))?;
        use base64::Engine as _;
        return base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| err(format!("bad base64 in a data URI: {e}")));
    }
    let base =
        base.ok_or_else(|| err(format!("external buffer `{uri}` with no base directory")))?;
    let path = base.join(percent_decode(uri));
    std::fs::read(&path).map_err(|e| err(format!("cannot read buffer {}: {e}", path.display())))
}

fn percent_decode(s: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push(h * 16 + l);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// `a` has the shape the gltf readers will read it as (they assume it: a mismatch would be a
/// panic or garbage there), else an error naming `what`.
fn check_type(
    a: Option<gltf::Accessor<'_>>,
    what: &str,
    dims: gltf::accessor::Dimensions,
    types: &[gltf::accessor::DataType],
) -> Result<(), Error> {
    if let Some(a) = a {
        if a.dimensions() != dims || !types.contains(&a.data_type()) {
            return Err(err(format!(
                "{what} (accessor {}) is {:?} {:?}, expected {dims:?} of {types:?}",
                a.index(),
                a.dimensions(),
                a.data_type()
            )));
        }
    }
    Ok(())
}

/// Every accessor inside its buffer view and every view inside its buffer (checked
/// arithmetic), so the gltf readers never index out of range or overflow.
fn check_accessors(doc: &gltf::Document) -> Result<(), Error> {
    for v in doc.views() {
        let end = v.offset().checked_add(v.length());
        if end.is_none_or(|e| e > v.buffer().length()) {
            return Err(err(format!(
                "buffer view {} runs past its buffer",
                v.index()
            )));
        }
    }
    for a in doc.accessors() {
        if a.count() == 0 {
            return Err(err(format!("accessor {} has no elements", a.index())));
        }
        if let Some(v) = a.view() {
            let size = a.size();
            let stride = v.stride().unwrap_or(size);
            let end = stride
                .checked_mul(a.count() - 1)
                .and_then(|x| x.checked_add(size))
                .and_then(|x| x.checked_add(a.offset()));
            if end.is_none_or(|e| e > v.length()) {
                return Err(err(format!(
                    "accessor {} runs past its buffer view",
                    a.index()
                )));
            }
        }
    }
    Ok(())
}
