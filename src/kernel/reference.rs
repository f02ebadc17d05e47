//! The scalar oracle: plain loops, one element at a time, through the algebra types
//! ([`DualQuat::transform_point3`] and friends). Never `#[target_feature]`, never SIMD by
//! hand; every fast path is tested against it.

use crate::DualQuat;
use glam::{Quat, Vec3};

#[inline]
fn dq_at(c: &[&[f32]; 8], i: usize) -> DualQuat {
    DualQuat::from_real_dual(
        Quat::from_xyzw(c[0][i], c[1][i], c[2][i], c[3][i]),
        Quat::from_xyzw(c[4][i], c[5][i], c[6][i], c[7][i]),
    )
}

#[inline]
fn put_dq(c: &mut [&mut [f32]; 8], i: usize, q: DualQuat) {
    let a: [f32; 8] = bytemuck::cast(q);
    for (k, v) in a.into_iter().enumerate() {
        c[k][i] = v;
    }
}

/// `dst[i] = q.transform_point3(src[i])`.
pub(crate) fn points(q: &DualQuat, src: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let [dx, dy, dz] = dst;
    for i in 0..dx.len() {
        let p = q.transform_point3(Vec3::new(src[0][i], src[1][i], src[2][i]));
        dx[i] = p.x;
        dy[i] = p.y;
        dz[i] = p.z;
    }
}

/// `cols[i] = q.transform_point3(cols[i])` or, with `rotate_only`, `transform_vector3`.
pub(crate) fn in_place(q: &DualQuat, cols: [&mut [f32]; 3], rotate_only: bool) {
    let [x, y, z] = cols;
    for i in 0..x.len() {
        let v = Vec3::new(x[i], y[i], z[i]);
        let p = if rotate_only {
            q.transform_vector3(v)
        } else {
            q.transform_point3(v)
        };
        x[i] = p.x;
        y[i] = p.y;
        z[i] = p.z;
    }
}

/// `dst[i] = q[i].transform_point3(p[i])`.
pub(crate) fn points_each(q: [&[f32]; 8], p: [&[f32]; 3], dst: [&mut [f32]; 3]) {
    let [dx, dy, dz] = dst;
    for i in 0..dx.len() {
        let r = dq_at(&q, i).transform_point3(Vec3::new(p[0][i], p[1][i], p[2][i]));
        dx[i] = r.x;
        dy[i] = r.y;
        dz[i] = r.z;
    }
}

/// `out[i] = f(a[i], b[i])`.
pub(crate) fn binary(
    a: [&[f32]; 8],
    b: [&[f32]; 8],
    mut out: [&mut [f32]; 8],
    f: impl Fn(DualQuat, DualQuat) -> DualQuat,
) {
    for i in 0..out[0].len() {
        let r = f(dq_at(&a, i), dq_at(&b, i));
        put_dq(&mut out, i, r);
    }
}

/// `out[i] = f(a[i])`.
pub(crate) fn unary(a: [&[f32]; 8], mut out: [&mut [f32]; 8], f: impl Fn(DualQuat) -> DualQuat) {
    for i in 0..out[0].len() {
        let r = f(dq_at(&a, i));
        put_dq(&mut out, i, r);
    }
}

/// AoS points in place (`flat` is `x, y, z` triples).
pub(crate) fn aos_in_place(q: &DualQuat, flat: &mut [f32], rotate_only: bool) {
    for p in flat.chunks_exact_mut(3) {
        let v = Vec3::new(p[0], p[1], p[2]);
        let r = if rotate_only {
            q.transform_vector3(v)
        } else {
            q.transform_point3(v)
        };
        p.copy_from_slice(&r.to_array());
    }
}

/// AoS points out of place.
pub(crate) fn aos(q: &DualQuat, src: &[f32], dst: &mut [f32]) {
    for (s, d) in src.chunks_exact(3).zip(dst.chunks_exact_mut(3)) {
        let r = q.transform_point3(Vec3::new(s[0], s[1], s[2]));
        d.copy_from_slice(&r.to_array());
    }
}

/// AoS triples into columns, one point at a time.
pub(crate) fn deinterleave3(flat: &[f32], cols: [&mut [f32]; 3]) {
    let [x, y, z] = cols;
    for (i, p) in flat.chunks_exact(3).enumerate() {
        x[i] = p[0];
        y[i] = p[1];
        z[i] = p[2];
    }
}

/// Columns into AoS triples, one point at a time.
pub(crate) fn interleave3(cols: [&[f32]; 3], flat: &mut [f32]) {
    let [x, y, z] = cols;
    for (i, p) in flat.chunks_exact_mut(3).enumerate() {
        p[0] = x[i];
        p[1] = y[i];
        p[2] = z[i];
    }
}
