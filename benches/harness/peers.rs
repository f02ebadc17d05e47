//! The peers: glam `Affine3A` AoS loops (serial and rayon), nalgebra `Isometry3` and
//! `UnitDualQuaternion`, ultraviolet's 8-wide SoA `Isometry3x8` / `Mat3x8`, the scalar
//! `DualQuat` loops, and the engine's own `Points` paths for the column workloads.

use std::hint::black_box as bb;

use dualquat::glam::{Affine3A, Quat, Vec3};
use dualquat::{DualQuat, Engine};
use rayon::prelude::*;

use super::call::{
    cols_in_place, cols_out, dq_vec_out, owned, skin_aos_call, soa_in_place, soa_out,
    strided_in_place, vec3s_in_place, vec3s_out, Call,
};
use super::data::{Data, Output};
use super::skin::{glam_dqs, glam_lbs, par_glam};
use super::workloads::{Peer, SCLERP_T};

/// Points a rayon task of the AoS peers.
const CHUNK: usize = 16 * 1024;

// --- glam Affine3A over AoS Vec3 ---------------------------------------------------------------

fn glam_points(a: &Affine3A, src: &[Vec3], out: &mut [Vec3]) {
    for (o, p) in out.iter_mut().zip(src) {
        *o = a.transform_point3(*p);
    }
}

fn glam_in_place(a: &Affine3A, v: &mut [Vec3], vectors: bool) {
    if vectors {
        v.iter_mut().for_each(|p| *p = a.transform_vector3(*p));
    } else {
        v.iter_mut().for_each(|p| *p = a.transform_point3(*p));
    }
}

pub const GLAM_AOS: Peer = Peer {
    id: "glam-affine3a-aos",
    name: "glam Affine3A AoS loop",
    parallel: false,
    make: |d| vec3s_out(d, move |s, o| glam_points(bb(&d.aff), s, o)),
};

pub const GLAM_AOS_PAR: Peer = Peer {
    id: "glam-affine3a-aos-rayon",
    name: "glam Affine3A AoS loop (rayon)",
    parallel: true,
    make: |d| {
        vec3s_out(d, move |s, o| {
            let a = bb(&d.aff);
            o.par_chunks_mut(CHUNK)
                .zip(s.par_chunks(CHUNK))
                .for_each(|(o, s)| glam_points(a, s, o));
        })
    },
};

pub const GLAM_IN_PLACE: Peer = Peer {
    id: "glam-affine3a-aos-in-place",
    name: "glam Affine3A AoS loop, in place",
    parallel: false,
    make: |d| vec3s_in_place(d, move |v| glam_in_place(bb(&d.aff), v, false)),
};

pub const GLAM_IN_PLACE_PAR: Peer = Peer {
    id: "glam-affine3a-aos-in-place-rayon",
    name: "glam Affine3A AoS in place (rayon)",
    parallel: true,
    make: |d| {
        vec3s_in_place(d, move |v| {
            let a = bb(&d.aff);
            v.par_chunks_mut(CHUNK)
                .for_each(|v| glam_in_place(a, v, false))
        })
    },
};

pub const GLAM_VECTORS: Peer = Peer {
    id: "glam-affine3a-vector3-aos",
    name: "glam transform_vector3 AoS loop",
    parallel: false,
    make: |d| vec3s_in_place(d, move |v| glam_in_place(bb(&d.aff), v, true)),
};

pub const GLAM_VECTORS_PAR: Peer = Peer {
    id: "glam-affine3a-vector3-aos-rayon",
    name: "glam transform_vector3 AoS (rayon)",
    parallel: true,
    make: |d| {
        vec3s_in_place(d, move |v| {
            let a = bb(&d.aff);
            v.par_chunks_mut(CHUNK)
                .for_each(|v| glam_in_place(a, v, true))
        })
    },
};

// --- glam over the caller's columns and vertex buffers ------------------------------------------

pub const GLAM_COLUMNS_IN_PLACE: Peer = Peer {
    id: "glam-affine3a-columns",
    name: "glam Affine3A loop over the columns",
    parallel: false,
    make: |d| {
        cols_in_place(d, move |[x, y, z]| {
            let a = bb(&d.aff);
            for ((x, y), z) in x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut()) {
                let p = a.transform_point3(Vec3::new(*x, *y, *z));
                (*x, *y, *z) = (p.x, p.y, p.z);
            }
        })
    },
};

pub const GLAM_COLUMNS_OUT: Peer = Peer {
    id: "glam-affine3a-columns",
    name: "glam Affine3A loop over the columns",
    parallel: false,
    make: |d| {
        cols_out(d, move |[x, y, z], [xo, yo, zo]| {
            let a = bb(&d.aff);
            for i in 0..x.len() {
                let p = a.transform_point3(Vec3::new(x[i], y[i], z[i]));
                (xo[i], yo[i], zo[i]) = (p.x, p.y, p.z);
            }
        })
    },
};

/// glam over an interleaved buffer: read the `Vec3` at the stride, transform, write back.
fn glam_strided(a: &Affine3A, buf: &mut [f32], stride: usize, offset: usize) {
    for v in buf.chunks_exact_mut(stride) {
        let p = a.transform_point3(Vec3::from_slice(&v[offset..offset + 3]));
        p.write_to_slice(&mut v[offset..offset + 3]);
    }
}

fn glam_strided_call(d: &Data, stride: usize, offset: usize, par: bool) -> Call<'_> {
    strided_in_place(d, stride, offset, move |buf| {
        let a = bb(&d.aff);
        if par {
            buf.par_chunks_mut(CHUNK * stride)
                .for_each(|c| glam_strided(a, c, stride, offset));
        } else {
            glam_strided(a, buf, stride, offset);
        }
    })
}

pub const GLAM_STRIDED4: Peer = Peer {
    id: "glam-affine3a-strided",
    name: "glam Affine3A loop, stride 4",
    parallel: false,
    make: |d| glam_strided_call(d, 4, 0, false),
};

pub const GLAM_STRIDED4_PAR: Peer = Peer {
    id: "glam-affine3a-strided-rayon",
    name: "glam Affine3A loop, stride 4 (rayon)",
    parallel: true,
    make: |d| glam_strided_call(d, 4, 0, true),
};

pub const GLAM_STRIDED8: Peer = Peer {
    id: "glam-affine3a-strided",
    name: "glam Affine3A loop, stride 8",
    parallel: false,
    make: |d| glam_strided_call(d, 8, 1, false),
};

pub const GLAM_STRIDED8_PAR: Peer = Peer {
    id: "glam-affine3a-strided-rayon",
    name: "glam Affine3A loop, stride 8 (rayon)",
    parallel: true,
    make: |d| glam_strided_call(d, 8, 1, true),
};

// --- the engine's Points paths, the reference of the column workloads ---------------------------

const OK: &str = "the harness passes consistent lengths";

pub const POINTS_IN_PLACE: Peer = Peer {
    id: "points-in-place-serial",
    name: "dualquat Points in place, serial",
    parallel: false,
    make: |d| {
        let e = Engine::new().serial();
        soa_in_place(d, move |p| {
            e.transform_points_in_place(bb(&d.q), p).expect(OK)
        })
    },
};

pub const POINTS_IN_PLACE_PAR: Peer = Peer {
    id: "points-in-place-parallel",
    name: "dualquat Points in place, parallel",
    parallel: true,
    make: |d| {
        let e = Engine::new();
        soa_in_place(d, move |p| {
            e.transform_points_in_place(bb(&d.q), p).expect(OK)
        })
    },
};

pub const POINTS_OUT: Peer = Peer {
    id: "points-out-serial",
    name: "dualquat Points out of place, serial",
    parallel: false,
    make: |d| {
        let e = Engine::new().serial();
        soa_out(d, move |s, o| e.transform_points(bb(&d.q), s, o).expect(OK))
    },
};

pub const POINTS_OUT_PAR: Peer = Peer {
    id: "points-out-parallel",
    name: "dualquat Points out of place, parallel",
    parallel: true,
    make: |d| {
        let e = Engine::new();
        soa_out(d, move |s, o| e.transform_points(bb(&d.q), s, o).expect(OK))
    },
};

// --- scalar DualQuat loops -----------------------------------------------------------------------

pub const SCALAR_EACH: Peer = Peer {
    id: "scalar-dualquat-aos",
    name: "scalar DualQuat AoS loop",
    parallel: false,
    make: |d| {
        vec3s_out(d, move |s, o| {
            for ((o, q), p) in o.iter_mut().zip(bb(&d.a)).zip(s) {
                *o = q.transform_point3(*p);
            }
        })
    },
};

pub const GLAM_EACH: Peer = Peer {
    id: "glam-affine3a-each",
    name: "glam Affine3A per point (64 B)",
    parallel: false,
    make: |d| {
        let affs: Vec<Affine3A> = d.a.iter().map(|q| q.to_affine3()).collect();
        vec3s_out(d, move |s, o| {
            for ((o, a), p) in o.iter_mut().zip(bb(&affs)).zip(s) {
                *o = a.transform_point3(*p);
            }
        })
    },
};

fn scalar_dqs(d: &Data, f: fn(&DualQuat, &DualQuat) -> DualQuat) -> Call<'_> {
    dq_vec_out(d, move |o| {
        if d.b.is_empty() {
            for (o, a) in o.iter_mut().zip(bb(&d.a)) {
                *o = f(a, a);
            }
        } else {
            for ((o, a), b) in o.iter_mut().zip(bb(&d.a)).zip(bb(&d.b)) {
                *o = f(a, b);
            }
        }
    })
}

pub const SCALAR_COMPOSE: Peer = Peer {
    id: "scalar-dualquat-aos",
    name: "scalar DualQuat * DualQuat loop",
    parallel: false,
    make: |d| scalar_dqs(d, move |a, b| *a * *b),
};

pub const SCALAR_NORMALIZE: Peer = Peer {
    id: "scalar-dualquat-aos",
    name: "scalar DualQuat::normalize loop",
    parallel: false,
    make: |d| scalar_dqs(d, move |a, _| a.normalize()),
};

pub const SCALAR_SCLERP: Peer = Peer {
    id: "scalar-dualquat-aos",
    name: "scalar DualQuat::sclerp loop",
    parallel: false,
    make: |d| scalar_dqs(d, move |a, b| a.sclerp(b, SCLERP_T)),
};

// --- nalgebra ------------------------------------------------------------------------------------

fn na_quat(q: Quat) -> nalgebra::Quaternion<f32> {
    nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)
}

fn na_dq(q: &DualQuat) -> nalgebra::DualQuaternion<f32> {
    nalgebra::DualQuaternion::from_real_and_dual(na_quat(q.real), na_quat(q.dual))
}

fn na_udq(q: &DualQuat) -> nalgebra::UnitDualQuaternion<f32> {
    nalgebra::UnitDualQuaternion::new_unchecked(na_dq(q))
}

fn from_na_dq(q: &nalgebra::DualQuaternion<f32>) -> DualQuat {
    let (r, d) = (q.real, q.dual);
    DualQuat::from_real_dual(
        Quat::from_xyzw(r.i, r.j, r.k, r.w),
        Quat::from_xyzw(d.i, d.j, d.k, d.w),
    )
}

fn na_points(p: &[Vec3]) -> Vec<nalgebra::Point3<f32>> {
    p.iter()
        .map(|p| nalgebra::Point3::new(p.x, p.y, p.z))
        .collect()
}

fn from_na_points(p: &[nalgebra::Point3<f32>]) -> Output {
    Output::Points(p.iter().map(|p| Vec3::new(p.x, p.y, p.z)).collect())
}

pub const NALGEBRA_ISO: Peer = Peer {
    id: "nalgebra-isometry3",
    name: "nalgebra Isometry3 * Point3",
    parallel: false,
    make: |d| {
        let t = d.q.translation();
        let iso = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(t.x, t.y, t.z),
            nalgebra::UnitQuaternion::new_unchecked(na_quat(d.q.rotation())),
        );
        let src = na_points(&d.pts);
        let dst = src.clone();
        owned(
            dst,
            move |dst| {
                let iso = bb(&iso);
                for (o, p) in dst.iter_mut().zip(&src) {
                    *o = iso * p;
                }
            },
            |dst| from_na_points(dst),
        )
    },
};

pub const NALGEBRA_EACH: Peer = Peer {
    id: "nalgebra-unitdualquaternion",
    name: "nalgebra UnitDualQuaternion",
    parallel: false,
    make: |d| {
        let qs: Vec<_> = d.a.iter().map(na_udq).collect();
        let src = na_points(&d.pts);
        let dst = src.clone();
        owned(
            dst,
            move |dst| {
                for ((o, q), p) in dst.iter_mut().zip(bb(&qs)).zip(&src) {
                    *o = q.transform_point(p);
                }
            },
            |dst| from_na_points(dst),
        )
    },
};

fn nalgebra_pairs(d: &Data, compose: bool) -> Call<'_> {
    let a: Vec<_> = d.a.iter().map(na_udq).collect();
    let b: Vec<_> = d.b.iter().map(na_udq).collect();
    let out = a.clone();
    owned(
        out,
        move |out| {
            let it = out.iter_mut().zip(bb(&a)).zip(bb(&b));
            if compose {
                it.for_each(|((o, a), b)| *o = a * b);
            } else {
                // `sclerp` panics on (near-)antipodal rotations ("ambiguous configuration"),
                // which 1e7 random pairs contain: keep `a` there.
                it.for_each(|((o, a), b)| *o = a.try_sclerp(b, SCLERP_T, 1e-6).unwrap_or(*a));
            }
        },
        |out| Output::Dqs(out.iter().map(|q| from_na_dq(q.as_ref())).collect()),
    )
}

pub const NALGEBRA_COMPOSE: Peer = Peer {
    id: "nalgebra-unitdualquaternion",
    name: "nalgebra UnitDualQuaternion",
    parallel: false,
    make: |d| nalgebra_pairs(d, true),
};

pub const NALGEBRA_SCLERP: Peer = Peer {
    id: "nalgebra-unitdualquaternion",
    name: "nalgebra UnitDualQuaternion",
    parallel: false,
    make: |d| nalgebra_pairs(d, false),
};

pub const NALGEBRA_NORMALIZE: Peer = Peer {
    id: "nalgebra-dualquaternion",
    name: "nalgebra DualQuaternion (|r| only)",
    parallel: false,
    make: |d| {
        let src: Vec<_> = d.a.iter().map(na_dq).collect();
        let out = src.clone();
        owned(
            out,
            move |out| {
                for (o, a) in out.iter_mut().zip(bb(&src)) {
                    *o = a.normalize();
                }
            },
            |out| Output::Dqs(out.iter().map(from_na_dq).collect()),
        )
    },
};

// --- ultraviolet: 8 points per Vec3x8 --------------------------------------------------------------

fn uv_call(d: &Data, iso: bool) -> Call<'_> {
    use ultraviolet::{f32x8, Bivec3x8, Isometry3x8, Mat3x8, Rotor3, Rotor3x8, Vec3x8};
    let n = d.n;
    let wide: Vec<Vec3x8> = d
        .pts
        .chunks(8)
        .map(|c| {
            let mut a = [ultraviolet::Vec3::zero(); 8];
            for (dst, p) in a.iter_mut().zip(c) {
                *dst = ultraviolet::Vec3::new(p.x, p.y, p.z);
            }
            Vec3x8::from(a)
        })
        .collect();
    let (r, t) = (d.q.rotation(), d.q.translation());
    let r3 = Rotor3::from_quaternion_array([r.x, r.y, r.z, r.w]);
    let s = f32x8::splat;
    let rot = Rotor3x8::new(
        s(r3.s),
        Bivec3x8::new(s(r3.bv.xy), s(r3.bv.xz), s(r3.bv.yz)),
    );
    let tr = Vec3x8::splat(ultraviolet::Vec3::new(t.x, t.y, t.z));
    let isometry = Isometry3x8::new(tr, rot);
    let m = d.aff.matrix3;
    let col = |c: dualquat::glam::Vec3A| Vec3x8::splat(ultraviolet::Vec3::new(c.x, c.y, c.z));
    let mat = Mat3x8::new(col(m.x_axis), col(m.y_axis), col(m.z_axis));
    let out = wide.clone();
    owned(
        out,
        move |out| {
            if iso {
                let iso = bb(&isometry);
                for (o, p) in out.iter_mut().zip(&wide) {
                    *o = iso.transform_vec(*p);
                }
            } else {
                let (mat, tr) = bb((&mat, &tr));
                for (o, p) in out.iter_mut().zip(&wide) {
                    *o = *mat * *p + *tr;
                }
            }
        },
        move |out| {
            Output::Points(
                out.iter()
                    .flat_map(|w| <[ultraviolet::Vec3; 8]>::from(*w))
                    .take(n)
                    .map(|p| Vec3::new(p.x, p.y, p.z))
                    .collect(),
            )
        },
    )
}

pub const UV_ISO: Peer = Peer {
    id: "ultraviolet-isometry3x8",
    name: "ultraviolet Isometry3x8 (SoA x8)",
    parallel: false,
    make: |d| uv_call(d, true),
};

pub const UV_MAT: Peer = Peer {
    id: "ultraviolet-mat3x8",
    name: "ultraviolet Mat3x8 + t (SoA x8)",
    parallel: false,
    make: |d| uv_call(d, false),
};

// --- skinning: the glam AoS loops a game programmer writes ------------------------------------

pub const GLAM_LBS: Peer = Peer {
    id: "glam-lbs-aos",
    name: "glam LBS loop (Affine3A palette, AoS vertices)",
    parallel: false,
    make: |d| skin_aos_call(d, move |o| glam_lbs(bb(&d.skin().mats), &d.skin().verts, o)),
};

pub const GLAM_LBS_PAR: Peer = Peer {
    id: "glam-lbs-aos-rayon",
    name: "glam LBS loop (rayon)",
    parallel: true,
    make: |d| {
        skin_aos_call(d, move |o| {
            let s = d.skin();
            let m = bb(&s.mats);
            par_glam(|v, x| glam_lbs(m, v, x), &s.verts, o)
        })
    },
};

pub const GLAM_DQS: Peer = Peer {
    id: "glam-dqs-aos",
    name: "glam DQS loop ((Quat, Quat) palette, if dot < 0)",
    parallel: false,
    make: |d| skin_aos_call(d, move |o| glam_dqs(bb(&d.skin().qq), &d.skin().verts, o)),
};

pub const GLAM_DQS_PAR: Peer = Peer {
    id: "glam-dqs-aos-rayon",
    name: "glam DQS loop (rayon)",
    parallel: true,
    make: |d| {
        skin_aos_call(d, move |o| {
            let s = d.skin();
            let q = bb(&s.qq);
            par_glam(|v, x| glam_dqs(q, v, x), &s.verts, o)
        })
    },
};
