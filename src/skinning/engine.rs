//! `Engine::skin_lbs` / `Engine::skin_dqs`: checks up front, then one dispatch per chunk.

use super::kernel::{with_dq_table, Chunk, JointIndex, Pal, Soa, WeightElem, Work};
use super::palette::{DqPalette, MatrixPalette};
use super::skin::{JointIndices, Skin, Weights};
use crate::batch::Points;
use crate::error::{check_len, Error};
use crate::par::Cost;
use crate::Engine;

/// What a vertex costs (SoA, 4 influences, position + normal: 68 bytes read and written) for
/// the engine's parallel decision: the arithmetic is what the AVX-512 kernel measures in L2
/// (about 3.5 ns a vertex in all, 64 joints) less the bytes' share at L2 bandwidth.
pub(crate) const LBS_COST: Cost = Cost { bytes: 68, ns: 2.4 };
/// As [`LBS_COST`], DQS (about 3.1 ns a vertex in all).
pub(crate) const DQS_COST: Cost = Cost { bytes: 68, ns: 2.0 };

impl Engine {
    /// Linear-blend skinning: `positions[i] = Σ wᵢ Mᵢ p` over the skin's influences, with the
    /// weights as stored; `normals[i]` (when given) by the blended matrix when the palette is
    /// rigid, else by its cofactor (inverse-transpose) matrix, not renormalised
    /// (see [`MatrixPalette`]).
    ///
    /// Errors (before anything is written): [`Error::LengthMismatch`] for outputs of another
    /// length, [`Error::JointOutOfRange`] when the palette has fewer joints than the skin
    /// uses, [`Error::InvalidSkin`] when normals are asked of a skin without them.
    ///
    /// ```
    /// use dualquat::skinning::{MatrixPalette, Skin};
    /// use dualquat::{Engine, Points};
    /// use glam::{Affine3A, Vec3};
    /// let skin = Skin::builder(&[Vec3::X])
    ///     .joints_u8(&[[0, 1, 0, 0]])
    ///     .weights_f32(&[[0.5, 0.5, 0.0, 0.0]])
    ///     .influences(2)
    ///     .build(2)?;
    /// let pal = MatrixPalette::from_affines(&[
    ///     Affine3A::IDENTITY,
    ///     Affine3A::from_translation(Vec3::new(0.0, 2.0, 0.0)),
    /// ]);
    /// let mut out = Points::zeros(1);
    /// Engine::new().skin_lbs(&skin, &pal, &mut out, None)?;
    /// assert!(out.get(0).unwrap().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
    /// # Ok::<(), dualquat::Error>(())
    /// ```
    pub fn skin_lbs(
        &self,
        skin: &Skin,
        palette: &MatrixPalette,
        positions: &mut Points,
        normals: Option<&mut Points>,
    ) -> Result<(), Error> {
        self.skin(skin, Pal::Lbs(palette), palette.len(), positions, normals)
    }

    /// Dual-quaternion skinning (Kavan's DLB): per vertex, the pivot is the first influence
    /// with a non-zero weight; influences whose real part has a negative dot with the pivot's
    /// are negated (a lane select, no branch); `b = Σ wᵢ qᵢ`, `c = b / |real(b)|`; the
    /// position is `c(s p)` with `s = Σ wᵢ sᵢ / Σ wᵢ` the blended uniform scale of the joints
    /// (1 for a palette of rigid motions), the normal `real(c) n` (unit when `n` is).
    ///
    /// On a palette whose joints all lie in one hemisphere ([`DqPalette::is_coherent`]) the
    /// sign test negates nothing, so the kernels skip it; the results are the same. Otherwise
    /// the call looks only at the joint pairs that share a vertex of this skin (recorded when
    /// it was built): where each joint can be given a sign that puts every such pair in one
    /// hemisphere, those joints are negated in a copy of the table on the stack (palettes of
    /// up to 256 joints) and the kernels again skip the alignment, with the same results
    /// bit for bit. O(pairs + joints) a call, no allocation.
    ///
    /// Errors: as [`skin_lbs`](Self::skin_lbs).
    pub fn skin_dqs(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        positions: &mut Points,
        normals: Option<&mut Points>,
    ) -> Result<(), Error> {
        let cols = self.backend() == crate::Backend::Avx512;
        with_dq_table(palette, skin, cols, |pal| {
            self.skin(skin, pal, palette.len(), positions, normals)
        })
    }

    /// [`skin_dqs`](Self::skin_dqs) on the palette's own table, ignoring the skin's joint
    /// pairs: per-vertex sign alignment wherever the palette is not coherent (the path the
    /// skin-aware table is tested against).
    #[cfg(test)]
    pub(crate) fn skin_dqs_aligned(
        &self,
        skin: &Skin,
        palette: &DqPalette,
        positions: &mut Points,
        normals: Option<&mut Points>,
    ) -> Result<(), Error> {
        self.skin(skin, Pal::dqs(palette), palette.len(), positions, normals)
    }

    fn skin(
        &self,
        skin: &Skin,
        pal: Pal<'_>,
        palette_len: usize,
        positions: &mut Points,
        normals: Option<&mut Points>,
    ) -> Result<(), Error> {
        let n = skin.len();
        check_len(n, positions.len())?;
        if let Some(o) = normals.as_ref() {
            if skin.normals.is_none() {
                return Err(Error::InvalidSkin(
                    "normals asked for, but the skin has none".into(),
                ));
            }
            check_len(n, o.len())?;
        }
        if skin.joint_bound > palette_len {
            return Err(Error::JointOutOfRange {
                joint: skin.joint_bound - 1,
                palette_len,
            });
        }
        if n == 0 {
            return Ok(());
        }
        let out_nrm = normals.map(|o| o.columns_mut());
        let out_pos = positions.columns_mut();
        match (&skin.joints, &skin.weights) {
            (JointIndices::U8(j), Weights::F32(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
            (JointIndices::U8(j), Weights::Unorm8(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
            (JointIndices::U8(j), Weights::Unorm16(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
            (JointIndices::U16(j), Weights::F32(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
            (JointIndices::U16(j), Weights::Unorm8(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
            (JointIndices::U16(j), Weights::Unorm16(w)) => {
                self.skin_run(skin, pal, j, w, out_pos, out_nrm)
            }
        }
        Ok(())
    }

    fn skin_run<I: JointIndex, W: WeightElem>(
        &self,
        skin: &Skin,
        pal: Pal<'_>,
        j: &[I],
        w: &[W],
        out_pos: [&mut [f32]; 3],
        out_nrm: Option<[&mut [f32]; 3]>,
    ) {
        let n = skin.len();
        let k = skin.influences;
        let slot = |s: usize| s.min(k - 1) * n;
        let chunk = Chunk {
            pos: skin.positions.columns(),
            nrm: skin.normals.as_ref().map(Points::columns),
            tan: None,
            idx: core::array::from_fn(|s| &j[slot(s)..slot(s) + n]),
            w: core::array::from_fn(|s| &w[slot(s)..slot(s) + n]),
            out: Soa {
                pos: out_pos,
                nrm: out_nrm,
            },
        };
        let cost = match pal {
            Pal::Lbs(_) => LBS_COST,
            Pal::Dqs(..) => DQS_COST,
        };
        self.run(chunk, n, cost, |c| Work { pal, k, chunk: c });
    }
}
