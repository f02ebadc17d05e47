//! The pose pipeline in caller-owned buffers: what a game's frame loop runs between sampling
//! an animation and skinning, with no allocation after set-up.
//!
//! Provides: [`Trs`] (a joint's local transform), [`Skeleton`] (joint names, parents in
//! topological order, the rest pose, the palette's joints and inverse bind matrices),
//! [`Skeleton::local_to_model`] (local pose to model space), [`blend_poses`] (two or more
//! local poses by weight, with per-joint masks), [`Skeleton::joint_matrices_into`] (the
//! skinning matrices `M_j = G_j · IBM_j`), and the in-place palette updates
//! [`MatrixPalette::update_from_model`] / [`DqPalette::update_from_model`].
//!
//! A frame: sample each instance's animation into its local pose (`gltf::Animation::
//! sample_into`, with a per-instance cursor), blend or edit local poses, `local_to_model`,
//! then update the instance's palettes in place and skin. Every step writes into buffers the
//! caller made once, checks their lengths first (nothing is written on error), and allocates
//! nothing.

use super::palette::{polar_rotation_scale, DqPalette, MatrixPalette, Sim};
use crate::error::Error;
use crate::DualQuat;
use glam::{Affine3A, Quat, Vec3, Vec4};

/// A joint's local transform: scale, then rotation, then translation (glTF's TRS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    /// Translation.
    pub translation: Vec3,
    /// Rotation (a unit quaternion).
    pub rotation: Quat,
    /// Scale, per axis.
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Trs {
    /// No motion.
    pub const IDENTITY: Trs = Trs {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// The transform as a matrix: `T · R · S`.
    #[inline]
    #[must_use]
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// `m` as a similarity when it is one: its polar decomposition's rotation and uniform scale,
/// and `m`'s 3x3 part within 4 f32 epsilons (relative to the scale) of `s R`.
fn similarity(m: &Affine3A) -> Option<Sim> {
    let (r, s) = polar_rotation_scale(m).ok()?;
    let back = Affine3A::from_scale_rotation_translation(Vec3::splat(s), r, Vec3::ZERO).matrix3;
    let d = (m.matrix3 - back).to_cols_array();
    let tol = 4.0 * f32::EPSILON * 4.0 * s;
    d.iter().all(|x| x.abs() <= tol).then_some(Sim {
        r,
        t: Vec3::from(m.translation),
        s,
    })
}

/// The local transform as a similarity, when its scale is uniform and positive.
#[inline]
fn local_sim(x: &Trs) -> Option<Sim> {
    let s = x.scale.x;
    (x.scale.y == s && x.scale.z == s && s > 0.0).then_some(Sim {
        r: x.rotation,
        t: x.translation,
        s,
    })
}

/// A skeleton: joints in topological order (every parent before its children), each with a
/// name, a parent and a rest pose, and the skin's palette: which joint each palette entry
/// follows and its inverse bind matrix.
///
/// The joints are every node a palette entry depends on (from the glTF loader: the skin's
/// joints and all their ancestors up to the scene root, so a non-joint ancestor's transform is
/// part of model space), so palette entry `p` is `model[palette_joints[p]] · IBM_p`.
///
/// ```
/// use dualquat::skinning::{Skeleton, Trs};
/// use glam::{Affine3A, Vec3};
/// let rest = [Trs::IDENTITY, Trs { translation: Vec3::Y, ..Trs::IDENTITY }];
/// let sk = Skeleton::new(
///     vec!["root".into(), "tip".into()],
///     vec![None, Some(0)],
///     rest.to_vec(),
///     vec![0, 1],
///     vec![Affine3A::IDENTITY, Affine3A::from_translation(-Vec3::Y)],
/// )?;
/// let mut model = vec![Affine3A::IDENTITY; 2];
/// sk.local_to_model(&rest, &mut model)?;
/// let mut mats = vec![Affine3A::ZERO; 2];
/// sk.joint_matrices_into(&model, &mut mats)?;
/// assert!(mats[1].abs_diff_eq(Affine3A::IDENTITY, 1e-6)); // rest pose: identity skinning
/// # Ok::<(), dualquat::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    names: Vec<String>,
    parents: Vec<Option<usize>>,
    rest: Vec<Trs>,
    palette_joints: Vec<usize>,
    inverse_bind: Vec<Affine3A>,
    /// Every inverse bind matrix as a similarity (rotation, uniform scale, translation),
    /// when each one is one within f32 rounding: the fast path of
    /// [`DqPalette::update_from_local`].
    inverse_bind_sim: Option<Vec<Sim>>,
}

impl Skeleton {
    /// A skeleton of `names.len()` joints.
    ///
    /// Errors ([`Error::InvalidSkin`]): lengths that differ (`names`, `parents`, `rest`; and
    /// `palette_joints`, `inverse_bind`), a parent that is not an earlier joint (the order
    /// must be topological), a palette joint out of range, an empty palette.
    pub fn new(
        names: Vec<String>,
        parents: Vec<Option<usize>>,
        rest: Vec<Trs>,
        palette_joints: Vec<usize>,
        inverse_bind: Vec<Affine3A>,
    ) -> Result<Skeleton, Error> {
        let bad = |m: String| Err(Error::InvalidSkin(format!("skeleton: {m}")));
        let n = names.len();
        if parents.len() != n || rest.len() != n {
            return bad(format!(
                "{n} names, {} parents, {} rest transforms",
                parents.len(),
                rest.len()
            ));
        }
        if let Some((j, p)) = parents
            .iter()
            .enumerate()
            .find_map(|(j, p)| p.filter(|&p| p >= j).map(|p| (j, p)))
        {
            return bad(format!(
                "joint {j}'s parent {p} does not come before it (joints must be in topological order)"
            ));
        }
        if palette_joints.is_empty() {
            return bad("an empty palette".into());
        }
        if palette_joints.len() != inverse_bind.len() {
            return bad(format!(
                "{} palette joints, {} inverse bind matrices",
                palette_joints.len(),
                inverse_bind.len()
            ));
        }
        if let Some(&j) = palette_joints.iter().find(|&&j| j >= n) {
            return bad(format!("palette joint {j} of {n} joints"));
        }
        let inverse_bind_sim = inverse_bind.iter().map(similarity).collect();
        Ok(Skeleton {
            names,
            parents,
            rest,
            palette_joints,
            inverse_bind,
            inverse_bind_sim,
        })
    }

    /// Joints (the length of a local pose and of model space).
    #[must_use]
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// `true` when the skeleton has no joints.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The joints' names (empty where the file gives none).
    #[must_use]
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Each joint's parent, an earlier joint (`None`: a root).
    #[must_use]
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parents
    }

    /// The rest pose (each joint's own local transform).
    #[must_use]
    pub fn rest_pose(&self) -> &[Trs] {
        &self.rest
    }

    /// The joint named exactly `name`.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Palette entries (the length of a palette and of `joint_matrices_into`'s output).
    #[must_use]
    pub fn palette_len(&self) -> usize {
        self.palette_joints.len()
    }

    /// The joint each palette entry follows.
    #[must_use]
    pub fn palette_joints(&self) -> &[usize] {
        &self.palette_joints
    }

    /// The palette entries' inverse bind matrices.
    #[must_use]
    pub fn inverse_bind_matrices(&self) -> &[Affine3A] {
        &self.inverse_bind
    }

    fn check(&self, what: &str, len: usize, want: usize) -> Result<(), Error> {
        if len == want {
            Ok(())
        } else {
            Err(Error::InvalidSkin(format!(
                "{what}: {len} entries, the skeleton needs {want}"
            )))
        }
    }

    /// Model space from a local pose: `model[j] = model[parent(j)] · local[j]` (a root's is
    /// its local transform), in one pass thanks to the topological order.
    ///
    /// Errors ([`Error::InvalidSkin`], nothing written): `local` or `model` not
    /// [`len`](Self::len) long.
    pub fn local_to_model(&self, local: &[Trs], model: &mut [Affine3A]) -> Result<(), Error> {
        self.check("local pose", local.len(), self.len())?;
        self.check("model space", model.len(), self.len())?;
        for j in 0..local.len() {
            let m = local[j].to_affine();
            model[j] = match self.parents[j] {
                Some(p) => model[p] * m,
                None => m,
            };
        }
        Ok(())
    }

    /// The skinning matrices `out[p] = model[palette_joints[p]] · IBM_p`.
    ///
    /// Errors ([`Error::InvalidSkin`], nothing written): `model` not [`len`](Self::len) long,
    /// `out` not [`palette_len`](Self::palette_len) long.
    pub fn joint_matrices_into(
        &self,
        model: &[Affine3A],
        out: &mut [Affine3A],
    ) -> Result<(), Error> {
        self.check("model space", model.len(), self.len())?;
        self.check("joint matrices", out.len(), self.palette_len())?;
        for ((o, &j), ibm) in out
            .iter_mut()
            .zip(&self.palette_joints)
            .zip(&self.inverse_bind)
        {
            *o = model[j] * *ibm;
        }
        Ok(())
    }
}

/// One input of [`blend_poses`]: a local pose, its weight, and optionally a per-joint mask
/// (joint `j` then counts with `weight · mask[j]`).
#[derive(Clone, Copy, Debug)]
pub struct BlendLayer<'a> {
    /// The local pose, one [`Trs`] a joint.
    pub pose: &'a [Trs],
    /// The layer's weight (finite, not negative).
    pub weight: f32,
    /// Per-joint factors (finite, not negative), or `None` for 1 everywhere.
    pub mask: Option<&'a [f32]>,
}

/// Blends local poses joint by joint: with `w_i` layer `i`'s weight times its mask at the
/// joint, translations and scales are `Σ w_i x_i / Σ w_i`; rotations are the normalised
/// `Σ ±w_i q_i`, each quaternion's sign aligned with the first layer's that weighs on the joint
/// (nlerp along the shorter arc, as engines blend animation layers). A joint on which no layer
/// weighs keeps the first layer's transform.
///
/// Errors ([`Error::InvalidSkin`], nothing written): no layers, a pose or mask whose length
/// differs from `out`'s, a weight or mask entry that is negative or not finite.
///
/// ```
/// use dualquat::skinning::{blend_poses, BlendLayer, Trs};
/// use glam::Vec3;
/// let a = [Trs::IDENTITY];
/// let b = [Trs { translation: Vec3::X, ..Trs::IDENTITY }];
/// let mut out = [Trs::IDENTITY];
/// blend_poses(
///     &[
///         BlendLayer { pose: &a, weight: 1.0, mask: None },
///         BlendLayer { pose: &b, weight: 3.0, mask: None },
///     ],
///     &mut out,
/// )?;
/// assert_eq!(out[0].translation, Vec3::new(0.75, 0.0, 0.0));
/// # Ok::<(), dualquat::Error>(())
/// ```
pub fn blend_poses(layers: &[BlendLayer<'_>], out: &mut [Trs]) -> Result<(), Error> {
    let bad = |m: String| Err(Error::InvalidSkin(format!("blend: {m}")));
    if layers.is_empty() {
        return bad("no layers".into());
    }
    let n = out.len();
    for (i, l) in layers.iter().enumerate() {
        if l.pose.len() != n {
            return bad(format!(
                "layer {i} has {} joints, the output {n}",
                l.pose.len()
            ));
        }
        if !(l.weight.is_finite() && l.weight >= 0.0) {
            return bad(format!("layer {i}'s weight {} (finite, >= 0)", l.weight));
        }
        if let Some(m) = l.mask {
            if m.len() != n {
                return bad(format!("layer {i}'s mask has {} entries for {n}", m.len()));
            }
            if let Some(x) = m.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return bad(format!("layer {i}'s mask holds {x} (finite, >= 0)"));
            }
        }
    }
    for (j, o) in out.iter_mut().enumerate() {
        let (mut t, mut s, mut r) = (Vec3::ZERO, Vec3::ZERO, Vec4::ZERO);
        let mut sum = 0.0f32;
        let mut pivot: Option<Vec4> = None;
        for l in layers {
            let w = l.weight * l.mask.map_or(1.0, |m| m[j]);
            if w <= 0.0 {
                continue;
            }
            let x = &l.pose[j];
            let q = Vec4::from(x.rotation);
            let p = *pivot.get_or_insert(q);
            let w_r = if q.dot(p) < 0.0 { -w } else { w };
            t += x.translation * w;
            s += x.scale * w;
            r += q * w_r;
            sum += w;
        }
        *o = if sum > 0.0 && sum.is_finite() {
            let inv = 1.0 / sum;
            let len = r.length();
            Trs {
                translation: t * inv,
                scale: s * inv,
                rotation: if len > 0.0 {
                    Quat::from_vec4(r / len)
                } else {
                    layers[0].pose[j].rotation
                },
            }
        } else {
            layers[0].pose[j]
        };
    }
    Ok(())
}

impl MatrixPalette {
    /// Replaces the joint matrices, reusing the palette's storage (no allocation when the
    /// joint count stays the same): the same palette as
    /// [`from_affines`](Self::from_affines) of `mats`.
    pub fn update_from_affines(&mut self, mats: &[Affine3A]) {
        self.resize(mats.len());
        for (j, m) in mats.iter().enumerate() {
            self.set(j, m);
        }
        self.finish();
    }

    /// The palette of a skeleton in model space (`model[palette_joints[p]] · IBM_p`, as
    /// [`Skeleton::joint_matrices_into`]), written in place: no allocation when the palette
    /// already has the skeleton's palette length.
    ///
    /// Errors ([`Error::InvalidSkin`], nothing changed): `model` not the skeleton's length.
    pub fn update_from_model(
        &mut self,
        skeleton: &Skeleton,
        model: &[Affine3A],
    ) -> Result<(), Error> {
        skeleton.check("model space", model.len(), skeleton.len())?;
        self.resize(skeleton.palette_len());
        for (p, (&j, ibm)) in skeleton
            .palette_joints
            .iter()
            .zip(&skeleton.inverse_bind)
            .enumerate()
        {
            self.set(p, &(model[j] * *ibm));
        }
        self.finish();
        Ok(())
    }
}

impl DqPalette {
    /// Replaces the joints by these matrices' dual quaternions and scales, reusing the
    /// palette's storage: the same palette as [`from_affines`](Self::from_affines) of `mats`.
    ///
    /// Errors: as [`from_affines`](Self::from_affines), naming the joint; the palette is then
    /// unchanged.
    pub fn update_from_affines(&mut self, mats: &[Affine3A]) -> Result<(), Error> {
        self.update_with(mats.len(), |j| mats[j])
    }

    /// The palette of a skeleton in model space (`model[palette_joints[p]] · IBM_p`), written
    /// in place: no allocation when the palette already has the skeleton's palette length.
    ///
    /// Errors: `model` not the skeleton's length ([`Error::InvalidSkin`]); a joint matrix
    /// DQS cannot represent ([`Error::UnsupportedJoint`], naming the palette entry). The
    /// palette is then unchanged.
    pub fn update_from_model(
        &mut self,
        skeleton: &Skeleton,
        model: &[Affine3A],
    ) -> Result<(), Error> {
        skeleton.check("model space", model.len(), skeleton.len())?;
        self.update_with(skeleton.palette_len(), |p| {
            model[skeleton.palette_joints[p]] * skeleton.inverse_bind[p]
        })
    }
}

impl MatrixPalette {
    /// The palette of a skeleton posed by the local pose `local`: model space
    /// ([`Skeleton::local_to_model`], kept in the palette: [`model_space`](Self::model_space)),
    /// then [`update_from_model`](Self::update_from_model). Allocates nothing once the palette
    /// has run an update of this skeleton's size.
    ///
    /// Errors ([`Error::InvalidSkin`], nothing changed): `local` not the skeleton's length.
    pub fn update_from_local(&mut self, skeleton: &Skeleton, local: &[Trs]) -> Result<(), Error> {
        skeleton.check("local pose", local.len(), skeleton.len())?;
        let mut model = core::mem::take(&mut self.model);
        model.resize(skeleton.len(), Affine3A::IDENTITY);
        let r = skeleton
            .local_to_model(local, &mut model)
            .and_then(|()| self.update_from_model(skeleton, &model));
        self.model = model;
        r
    }

    /// Model space (one matrix a skeleton joint) of the last
    /// [`update_from_local`](Self::update_from_local); empty before one.
    #[must_use]
    pub fn model_space(&self) -> &[Affine3A] {
        &self.model
    }
}

impl DqPalette {
    /// The palette of a skeleton posed by the local pose `local`, without matrices when it
    /// can: when every local scale is uniform and positive and every inverse bind matrix is a
    /// rotation, uniform scale and translation (glTF rigs usually are), model space is
    /// composed as (rotation, scale, translation) triples and each palette entry is
    /// `model[palette_joints[p]] · IBM_p` in that form: no polar decomposition. Otherwise it
    /// is [`Skeleton::local_to_model`] then [`update_from_model`](Self::update_from_model).
    /// Both give the same motions up to f32 rounding (tested against f64); the fast path is
    /// not bit-identical to the matrix path. Allocates nothing once the palette has run an
    /// update of this skeleton's size.
    ///
    /// Errors: `local` not the skeleton's length ([`Error::InvalidSkin`]); a joint DQS
    /// cannot represent ([`Error::UnsupportedJoint`], naming the palette entry: a zero,
    /// negative-determinant or non-uniform scale, a non-finite value). The palette is then
    /// unchanged.
    pub fn update_from_local(&mut self, skeleton: &Skeleton, local: &[Trs]) -> Result<(), Error> {
        skeleton.check("local pose", local.len(), skeleton.len())?;
        let Some(ibm) = skeleton.inverse_bind_sim.as_deref() else {
            return self.update_slow(skeleton, local);
        };
        let model = &mut self.model;
        model.resize(
            skeleton.len(),
            Sim {
                r: Quat::IDENTITY,
                t: Vec3::ZERO,
                s: 1.0,
            },
        );
        // Model space and the similarity test in one pass: a local scale that is not
        // uniform and positive leaves for the matrix path (`model` is this call's own
        // scratch: what it held is no result).
        let mut sim = true;
        for ((j, x), &parent) in local.iter().enumerate().zip(&skeleton.parents) {
            let Some(l) = local_sim(x) else {
                sim = false;
                break;
            };
            model[j] = match parent {
                Some(p) => model[p].mul(&l),
                None => l,
            };
        }
        if !sim {
            return self.update_slow(skeleton, local);
        }
        let n = skeleton.palette_len();
        self.scratch.resize(n, (DualQuat::IDENTITY, 1.0));
        for (p, ((&j, i), out)) in skeleton
            .palette_joints
            .iter()
            .zip(ibm)
            .zip(self.scratch.iter_mut())
            .enumerate()
        {
            let m = self.model[j].mul(i);
            let r = m.r.normalize();
            if !(r.is_finite() && m.t.is_finite() && m.s.is_finite() && m.s > 0.0) {
                return Err(Error::UnsupportedJoint {
                    joint: p,
                    reason: "non-finite or zero joint transform",
                });
            }
            *out = (DualQuat::from_rotation_translation(r, m.t), m.s);
        }
        self.build();
        Ok(())
    }

    /// [`update_from_local`](Self::update_from_local) through matrices (a non-uniform scale
    /// somewhere).
    #[cold]
    fn update_slow(&mut self, skeleton: &Skeleton, local: &[Trs]) -> Result<(), Error> {
        let mut model = core::mem::take(&mut self.model_mats);
        model.resize(skeleton.len(), Affine3A::IDENTITY);
        let r = skeleton
            .local_to_model(local, &mut model)
            .and_then(|()| self.update_from_model(skeleton, &model));
        self.model_mats = model;
        r
    }
}

/// One instance of [`Engine::dq_palettes_batch`] / [`Engine::matrix_palettes_batch`]: its
/// local pose and the palette to update from it.
#[derive(Debug)]
pub struct PaletteItem<'a, P> {
    /// The instance's local pose (the skeleton's length).
    pub local: &'a [Trs],
    /// Its palette, updated in place.
    pub palette: &'a mut P,
}

/// A palette updated from a local pose and skinning by it, for the batch calls (the
/// palette batches here, the frame batches of `gltf::Model`).
pub(crate) trait FromLocal: Send + Sync {
    /// What a skinned vertex costs the parallel decision (see `engine.rs`).
    #[cfg_attr(not(feature = "gltf"), allow(dead_code))]
    const VERTEX_COST: crate::par::Cost;
    /// `update_from_local`.
    fn update(&mut self, skeleton: &Skeleton, local: &[Trs]) -> Result<(), Error>;
    /// `skin_lbs_into` / `skin_dqs_into` by this palette, on `engine`, once the call's checks
    /// (`output::check` of the skin, the palette's length, the layout and the buffer) have
    /// passed: the frame batches check every mesh before anything runs, so the kernels'
    /// calls skip the second check.
    #[cfg_attr(not(feature = "gltf"), allow(dead_code))]
    fn skin_checked(
        &self,
        engine: &crate::Engine,
        skin: &crate::skinning::Skin,
        out: &mut [f32],
        layout: &crate::skinning::OutputLayout,
    );
}

macro_rules! from_local {
    ($palette:ty, $cost:ident) => {
        impl FromLocal for $palette {
            const VERTEX_COST: crate::par::Cost = super::engine::$cost;
            fn update(&mut self, skeleton: &Skeleton, local: &[Trs]) -> Result<(), Error> {
                self.update_from_local(skeleton, local)
            }
            fn skin_checked(
                &self,
                engine: &crate::Engine,
                skin: &crate::skinning::Skin,
                out: &mut [f32],
                layout: &crate::skinning::OutputLayout,
            ) {
                super::output::AsPal::skin_checked(self, engine, skin, out, layout);
            }
        }
    };
}

from_local!(DqPalette, DQS_COST);
from_local!(MatrixPalette, LBS_COST);

/// What one palette update costs the parallel decision, per skeleton joint (measured on the
/// AMD EPYC: about 40 ns a joint for the DQ fast path, sampling not included).
pub(crate) const PALETTE_NS_PER_JOINT: f32 = 40.0;

impl crate::Engine {
    /// [`DqPalette::update_from_local`] of many instances of one skeleton in one call,
    /// shared across cores by the engine's time-based policy (each item one serial update:
    /// the same palette as the one-item call). Allocates nothing once every palette has been
    /// updated once.
    ///
    /// Errors: a local pose not the skeleton's length ([`Error::InvalidSkin`], naming the
    /// item; checked before any palette changes); a joint DQS cannot represent
    /// ([`Error::InItem`] holding the [`Error::UnsupportedJoint`] of the lowest failing
    /// item: that item's palette is unchanged, the other items' palettes are updated).
    pub fn dq_palettes_batch(
        &self,
        skeleton: &Skeleton,
        items: &mut [PaletteItem<'_, DqPalette>],
    ) -> Result<(), Error> {
        self.palettes_batch(skeleton, items)
    }

    /// [`MatrixPalette::update_from_local`] of many instances in one call; as
    /// [`dq_palettes_batch`](Self::dq_palettes_batch) (its only error: a local pose of the
    /// wrong length).
    pub fn matrix_palettes_batch(
        &self,
        skeleton: &Skeleton,
        items: &mut [PaletteItem<'_, MatrixPalette>],
    ) -> Result<(), Error> {
        self.palettes_batch(skeleton, items)
    }

    fn palettes_batch<P: FromLocal>(
        &self,
        skeleton: &Skeleton,
        items: &mut [PaletteItem<'_, P>],
    ) -> Result<(), Error> {
        for (i, it) in items.iter().enumerate() {
            skeleton
                .check("local pose", it.local.len(), skeleton.len())
                .map_err(|e| match e {
                    Error::InvalidSkin(m) => Error::InvalidSkin(format!("batch item {i}: {m}")),
                    e => e,
                })?;
        }
        let first_err: std::sync::Mutex<Option<(usize, Error)>> = std::sync::Mutex::new(None);
        let n = items.len();
        let cost = crate::par::Cost {
            bytes: 0,
            ns: PALETTE_NS_PER_JOINT * skeleton.len() as f32,
        };
        crate::par::run_grain(
            crate::par::EachAt { start: 0, items },
            n,
            1,
            self.policy(),
            cost,
            &|part: crate::par::EachAt<'_, PaletteItem<'_, P>>| {
                for (k, it) in part.items.iter_mut().enumerate() {
                    if let Err(e) = it.palette.update(skeleton, it.local) {
                        keep_first(&first_err, part.start + k, e);
                    }
                }
            },
        );
        take_first(first_err)
    }
}

/// The error [`keep_first`] kept, as [`Error::InItem`] naming its item.
pub(crate) fn take_first(slot: std::sync::Mutex<Option<(usize, Error)>>) -> Result<(), Error> {
    match slot
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
    {
        Some((item, e)) => Err(Error::InItem {
            item,
            error: Box::new(e),
        }),
        None => Ok(()),
    }
}

/// Keeps `(i, e)` in `slot` when no error of a lower item is there (the batch calls report
/// the lowest failing item, whichever thread found it first).
pub(crate) fn keep_first(slot: &std::sync::Mutex<Option<(usize, Error)>>, i: usize, e: Error) {
    let mut s = slot
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if s.as_ref().is_none_or(|(k, _)| i < *k) {
        *s = Some((i, e));
    }
}
