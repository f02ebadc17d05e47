//! The scalar oracle of skinning: one vertex at a time through glam's `Affine3A` (LBS) and the
//! crate's [`blend`](crate::blend) (Kavan's DLB) and `DualQuat::transform_point3` (DQS).

use super::palette::{DqPalette, MatrixPalette};
use crate::kernel::lanes::SLOTS;
use crate::DualQuat;
use glam::{Affine3A, Mat3A, Vec3, Vec3A};

/// One vertex's influences: joints, weights and how many are used (at most [`SLOTS`]).
pub(crate) type Influences = ([usize; SLOTS], [f32; SLOTS], usize);

/// The blended matrix `Σ wᵢ Mᵢ` of one vertex.
#[inline]
pub(crate) fn lbs_matrix(pal: &MatrixPalette, inf: &Influences) -> Affine3A {
    let (j, w, k) = inf;
    let mut m = Affine3A {
        matrix3: Mat3A::ZERO,
        translation: Vec3A::ZERO,
    };
    for s in 0..*k {
        let a = &pal.mats[j[s]];
        m.matrix3 += a.matrix3 * w[s];
        m.translation += a.translation * w[s];
    }
    m
}

/// LBS of one vertex: `(Σ wᵢ Mᵢ) p`, the normal by the blended matrix (rigid palette) or
/// its cofactor matrix (`det(A) A⁻ᵀ`: columns `a₁×a₂, a₂×a₀, a₀×a₁`), the tangent by the
/// blended matrix.
#[inline]
pub(crate) fn lbs_vertex(
    pal: &MatrixPalette,
    inf: &Influences,
    p: Vec3,
    n: Option<Vec3>,
    t: Option<Vec3>,
) -> (Vec3, Option<Vec3>, Option<Vec3>) {
    let m = lbs_matrix(pal, inf);
    let p = m.transform_point3(p);
    let n = n.map(|n| {
        if pal.rigid {
            m.transform_vector3(n)
        } else {
            let (a0, a1, a2) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis);
            Vec3::from(a1.cross(a2) * n.x + a2.cross(a0) * n.y + a0.cross(a1) * n.z)
        }
    });
    (p, n, t.map(|t| m.transform_vector3(t)))
}

/// DQS of one vertex: `c = blend(wᵢ, qᵢ)` (Kavan's DLB, signs aligned to the first non-zero
/// weight), `s = Σ wᵢ sᵢ / Σ wᵢ`, position `c(s p)`, normal and tangent rotated by `real(c)`.
#[inline]
pub(crate) fn dqs_vertex(
    pal: &DqPalette,
    inf: &Influences,
    p: Vec3,
    n: Option<Vec3>,
    t: Option<Vec3>,
) -> (Vec3, Option<Vec3>, Option<Vec3>) {
    let (j, w, k) = inf;
    let mut list = [(0.0f32, DualQuat::IDENTITY); SLOTS];
    let (mut ws, mut ss) = (0.0f32, 0.0f32);
    for s in 0..*k {
        list[s] = (w[s], pal.dqs[j[s]]);
        ws += w[s];
        ss += w[s] * pal.scales[j[s]];
    }
    let Some(c) = crate::blend(&list[..*k]) else {
        return (Vec3::NAN, n.map(|_| Vec3::NAN), t.map(|_| Vec3::NAN));
    };
    let scale = if pal.unit_scale { 1.0 } else { ss / ws };
    (
        c.transform_point3(p * scale),
        n.map(|n| c.real * n),
        t.map(|t| c.real * t),
    )
}
