//! The kernels, one per workload, and the generic calls the workloads of
//! [`kernel`](crate::kernel) run at each lane width.

use super::math::{atan2_pos, cross, dq_out, sin_cos, Q};
use super::{map, map_in_place, Kernel, Lanes};
use crate::kernel::Affine;

/// `R p + t` with a 3x4 matrix splatted across lanes: 9 FMAs a point.
pub(crate) struct AffineK<L> {
    pub(crate) m: [L; 12],
}

impl<L: Lanes> AffineK<L> {
    #[inline(always)]
    pub(crate) fn new(a: &Affine) -> Self {
        let mut m = [L::zero(); 12];
        for (d, s) in m.iter_mut().zip(a.m.iter()) {
            *d = L::splat(*s);
        }
        Self { m }
    }
}

impl<L: Lanes> Kernel<L, 3, 3> for AffineK<L> {
    #[inline(always)]
    fn apply(&self, [x, y, z]: [L; 3]) -> [L; 3] {
        let m = &self.m;
        let mut o = [L::zero(); 3];
        for (r, o) in o.iter_mut().enumerate() {
            let acc = x.mul_add(m[4 * r], m[4 * r + 3]);
            *o = z.mul_add(m[4 * r + 2], y.mul_add(m[4 * r + 1], acc));
        }
        o
    }
}

/// `R v`: directions and normals (the translation column is ignored).
pub(crate) struct RotateK<L> {
    pub(crate) m: [L; 12],
}

impl<L: Lanes> Kernel<L, 3, 3> for RotateK<L> {
    #[inline(always)]
    fn apply(&self, [x, y, z]: [L; 3]) -> [L; 3] {
        let m = &self.m;
        let mut o = [L::zero(); 3];
        for (r, o) in o.iter_mut().enumerate() {
            *o = z.mul_add(m[4 * r + 2], y.mul_add(m[4 * r + 1], x.mul(m[4 * r])));
        }
        o
    }
}

/// One dual quaternion per point: `r p r* + 2 (d r*).xyz`, with glam's `mul_vec3` formula
/// (valid for any real part, as the reference is).
struct EachK;

impl<L: Lanes> Kernel<L, 11, 3> for EachK {
    #[inline(always)]
    fn apply(&self, x: [L; 11]) -> [L; 3] {
        let r = Q::from(&x[0..4]);
        let d = Q::from(&x[4..8]);
        let p = [x[8], x[9], x[10]];
        let b = [r.x, r.y, r.z];
        let two = L::splat(2.0);
        // rotation: p (w² − b·b) + b (2 p·b) + (b × p)(2 w)
        let b2 = r.z.mul_add(r.z, r.y.mul_add(r.y, r.x.mul(r.x)));
        let s = r.w.mul_sub(r.w, b2);
        let pb = p[2]
            .mul_add(b[2], p[1].mul_add(b[1], p[0].mul(b[0])))
            .mul(two);
        let w2 = r.w.mul(two);
        let bp = cross(b, p);
        // translation: 2 (rw dv − dw rv + rv × dv)
        let dv = [d.x, d.y, d.z];
        let bd = cross(b, dv);
        let mut o = [L::zero(); 3];
        for k in 0..3 {
            let rot = bp[k].mul_add(w2, b[k].mul_add(pb, p[k].mul(s)));
            let t = r.w.mul_add(dv[k], d.w.neg_mul_add(b[k], bd[k])).mul(two);
            o[k] = rot.add(t);
        }
        o
    }
}

/// `a[i] * b[i]`.
struct ComposeK;

impl<L: Lanes> Kernel<L, 16, 8> for ComposeK {
    #[inline(always)]
    fn apply(&self, x: [L; 16]) -> [L; 8] {
        let (ar, ad) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let (br, bd) = (Q::from(&x[8..12]), Q::from(&x[12..16]));
        let real = ar.mul(br);
        let u = ar.mul(bd);
        let v = ad.mul(br);
        let dual = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        dq_out(real, dual)
    }
}

/// Division by the dual-number norm: `r/|r| + ε (d/|r| − r (r·d)/|r|³)`.
struct NormalizeK;

impl<L: Lanes> Kernel<L, 8, 8> for NormalizeK {
    #[inline(always)]
    fn apply(&self, x: [L; 8]) -> [L; 8] {
        let (r, d) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let inv = L::splat(1.0).div(r.dot(r).sqrt());
        let rd = r.dot(d);
        let k = rd.mul(inv).mul(inv).mul(inv);
        let real = r.scale(inv);
        let dual = Q {
            x: r.x.neg_mul_add(k, d.x.mul(inv)),
            y: r.y.neg_mul_add(k, d.y.mul(inv)),
            z: r.z.neg_mul_add(k, d.z.mul(inv)),
            w: r.w.neg_mul_add(k, d.w.mul(inv)),
        };
        dq_out(real, dual)
    }
}

/// The general inverse `r⁻¹ − ε r⁻¹ d r⁻¹`.
struct InverseK;

impl<L: Lanes> Kernel<L, 8, 8> for InverseK {
    #[inline(always)]
    fn apply(&self, x: [L; 8]) -> [L; 8] {
        let (r, d) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let ri = r.conj().scale(L::splat(1.0).div(r.dot(r)));
        let dual = ri.mul(d).mul(ri).neg();
        dq_out(ri, dual)
    }
}

/// `a (a* b)^t` on the shortest path, following [`DualQuat::sclerp`](crate::DualQuat::sclerp)
/// (hemisphere flip, screw `ln` with its series below φ = 0.1, scale by `t`, `exp` with its
/// series, compose) plus a division of `a* b` by its dual norm (which the scalar path leaves
/// out for unit inputs), with polynomial `sin`, `cos` and `atan2`.
struct SclerpK<L> {
    t: L,
}

impl<L: Lanes> Kernel<L, 16, 8> for SclerpK<L> {
    #[inline(always)]
    fn apply(&self, x: [L; 16]) -> [L; 8] {
        let c = L::splat;
        let (ar, ad) = (Q::from(&x[0..4]), Q::from(&x[4..8]));
        let (br, bd) = (Q::from(&x[8..12]), Q::from(&x[12..16]));
        // shortest path: b negated where real·real < 0
        let flip = ar.dot(br).lt(L::zero());
        let (br, bd) = (br.neg_where(flip), bd.neg_where(flip));
        // d = conj(a) * b
        let (cr, cd) = (ar.conj(), ad.conj());
        let dr = cr.mul(br);
        let u = cr.mul(bd);
        let v = cd.mul(br);
        let dd = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        // ln: normalise (dual norm), take w >= 0
        let inv = c(1.0).div(dr.dot(dr).sqrt());
        let k3 = dr.dot(dd).mul(inv).mul(inv).mul(inv);
        let nr = dr.scale(inv);
        let nd = Q {
            x: dr.x.neg_mul_add(k3, dd.x.mul(inv)),
            y: dr.y.neg_mul_add(k3, dd.y.mul(inv)),
            z: dr.z.neg_mul_add(k3, dd.z.mul(inv)),
            w: dr.w.neg_mul_add(k3, dd.w.mul(inv)),
        };
        let negw = nr.w.lt(L::zero());
        let (r, d) = (nr.neg_where(negw), nd.neg_where(negw));
        let s = r.z.mul_add(r.z, r.y.mul_add(r.y, r.x.mul(r.x))).sqrt();
        let phi = atan2_pos(s, r.w);
        let small = phi.lt(c(0.1));
        let uu = phi.mul(phi);
        let k_series = uu
            .mul(uu)
            .mul_add(c(7.0 / 360.0), uu.mul_add(c(1.0 / 6.0), c(1.0)));
        let h_series = uu
            .mul(uu)
            .mul_add(c(2.0 / 63.0), uu.mul_add(c(2.0 / 15.0), c(1.0 / 3.0)));
        let k = L::select(small, k_series, phi.div(s));
        let h = L::select(
            small,
            h_series,
            phi.neg_mul_add(r.w, s).div(s.mul(s).mul(s)),
        );
        // t ln: a = t k rv, b = t (k dv − h dw rv)
        let hd = h.mul(d.w);
        let la = [
            r.x.mul(k).mul(self.t),
            r.y.mul(k).mul(self.t),
            r.z.mul(k).mul(self.t),
        ];
        let lb = [
            r.x.neg_mul_add(hd, d.x.mul(k)).mul(self.t),
            r.y.neg_mul_add(hd, d.y.mul(k)).mul(self.t),
            r.z.neg_mul_add(hd, d.z.mul(k)).mul(self.t),
        ];
        // exp
        let phi2 = la[2]
            .mul_add(la[2], la[1].mul_add(la[1], la[0].mul(la[0])))
            .sqrt();
        let ab = la[2].mul_add(lb[2], la[1].mul_add(lb[1], la[0].mul(lb[0])));
        let (sn, cs) = sin_cos(phi2);
        let small2 = phi2.lt(c(0.1));
        let u2 = phi2.mul(phi2);
        let sinc_series = u2
            .mul(u2)
            .mul_add(c(1.0 / 120.0), u2.neg_mul_add(c(1.0 / 6.0), c(1.0)));
        let g_series = u2
            .mul(u2)
            .neg_mul_add(c(1.0 / 840.0), u2.mul_add(c(1.0 / 30.0), c(-1.0 / 3.0)));
        let sinc = L::select(small2, sinc_series, sn.div(phi2));
        let g = L::select(small2, g_series, phi2.mul_sub(cs, sn).div(u2.mul(phi2)));
        let abg = ab.mul(g);
        let er = Q {
            x: la[0].mul(sinc),
            y: la[1].mul(sinc),
            z: la[2].mul(sinc),
            w: cs,
        };
        let ed = Q {
            x: la[0].mul_add(abg, lb[0].mul(sinc)),
            y: la[1].mul_add(abg, lb[1].mul(sinc)),
            z: la[2].mul_add(abg, lb[2].mul(sinc)),
            w: ab.mul(sinc).neg(),
        };
        // a * e
        let real = ar.mul(er);
        let u = ar.mul(ed);
        let v = ad.mul(er);
        let dual = Q {
            x: u.x.add(v.x),
            y: u.y.add(v.y),
            z: u.z.add(v.z),
            w: u.w.add(v.w),
        };
        dq_out(real, dual)
    }
}

/// One rigid motion (as a 3x4 matrix) applied to points, out of place.
#[inline(always)]
pub(crate) fn points<L: Lanes>(a: &Affine, src: [&[f32]; 3], dst: [&mut [f32]; 3], stream: bool) {
    map(&AffineK::<L>::new(a), src, dst, stream);
}

/// One rigid motion applied to points, in place.
#[inline(always)]
pub(crate) fn points_in_place<L: Lanes>(a: &Affine, cols: [&mut [f32]; 3]) {
    map_in_place(&AffineK::<L>::new(a), cols);
}

/// The rotation of one rigid motion applied to direction vectors, in place.
#[inline(always)]
pub(crate) fn vectors_in_place<L: Lanes>(a: &Affine, cols: [&mut [f32]; 3]) {
    let k = RotateK::<L> {
        m: AffineK::<L>::new(a).m,
    };
    map_in_place(&k, cols);
}

/// One dual quaternion per point, out of place.
#[inline(always)]
pub(crate) fn points_each<L: Lanes>(
    q: [&[f32]; 8],
    p: [&[f32]; 3],
    dst: [&mut [f32]; 3],
    stream: bool,
) {
    let src = [
        q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], p[0], p[1], p[2],
    ];
    map::<L, EachK, 11, 3>(&EachK, src, dst, stream);
}

/// `out[i] = a[i] * b[i]`.
#[inline(always)]
pub(crate) fn compose<L: Lanes>(
    a: [&[f32]; 8],
    b: [&[f32]; 8],
    out: [&mut [f32]; 8],
    stream: bool,
) {
    let mut src = [a[0]; 16];
    src[..8].copy_from_slice(&a);
    src[8..].copy_from_slice(&b);
    map::<L, ComposeK, 16, 8>(&ComposeK, src, out, stream);
}

/// `out[i] = a[i].normalize()`.
#[inline(always)]
pub(crate) fn normalize<L: Lanes>(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    map::<L, NormalizeK, 8, 8>(&NormalizeK, a, out, stream);
}

/// `out[i] = a[i].inverse()`.
#[inline(always)]
pub(crate) fn inverse<L: Lanes>(a: [&[f32]; 8], out: [&mut [f32]; 8], stream: bool) {
    map::<L, InverseK, 8, 8>(&InverseK, a, out, stream);
}

/// `out[i] = a[i].sclerp(b[i], t)`.
#[inline(always)]
pub(crate) fn sclerp<L: Lanes>(
    a: [&[f32]; 8],
    b: [&[f32]; 8],
    t: f32,
    out: [&mut [f32]; 8],
    stream: bool,
) {
    let mut src = [a[0]; 16];
    src[..8].copy_from_slice(&a);
    src[8..].copy_from_slice(&b);
    map::<L, SclerpK<L>, 16, 8>(&SclerpK { t: L::splat(t) }, src, out, stream);
}
