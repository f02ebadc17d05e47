//! Every workload, declared once: its key, title, state bytes per item, unit, how the engine
//! is called, its peers and its baseline. The example's tables, the criterion groups and the
//! `--workload` keys all follow from [`WORKLOADS`].

use std::hint::black_box as bb;

use dualquat::Engine;

use super::call::{
    cols_in_place, cols_out, dqs_out, skin_call, soa_in_place, soa_out, strided_in_place,
    vec3s_in_place, Call,
};
use super::data::{Data, Needs};
use super::peers as p;

/// The ScLERP parameter of the `sclerp` workload.
pub const SCLERP_T: f32 = 0.3;

/// The example's sections: one screen each.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Family {
    /// One rigid motion applied to SoA `Points`.
    Points,
    /// A dual quaternion per element: per-point transforms and batch algebra.
    Batch,
    /// The caller's own memory: AoS `Vec3`s, three `f32` columns, interleaved vertices.
    Layout,
    /// Skinning: LBS and DQS of a mesh with 4 influences a vertex.
    Skinning,
}

/// What the streaming reference of a workload is.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Stream {
    /// A copy of half the state bytes (a read stream and a write stream).
    Copy,
    /// `x = -x` over a buffer of half the state bytes.
    InPlace,
}

/// A peer: another crate's loop (or another engine path) over the same data.
pub struct Peer {
    /// Criterion id.
    pub id: &'static str,
    /// Table row.
    pub name: &'static str,
    /// Runs on every rayon thread.
    pub parallel: bool,
    pub make: for<'a> fn(&'a Data) -> Call<'a>,
}

pub struct Spec {
    pub key: &'static str,
    pub family: Family,
    pub title: &'static str,
    /// State bytes read + written per item.
    pub bytes: usize,
    pub unit: &'static str,
    pub needs: Needs,
    pub stream: Stream,
    /// The engine call (the output buffers are the table's).
    pub engine: for<'a> fn(Engine, &'a Data) -> Call<'a>,
    pub peers: &'static [Peer],
    /// The `id` of the peer the `x base` column divides by.
    pub baseline: &'static str,
}

impl Spec {
    pub fn by_key(key: &str) -> Option<&'static Spec> {
        WORKLOADS.iter().find(|s| s.key == key)
    }
    pub fn baseline_peer(&self) -> &'static Peer {
        self.peers
            .iter()
            .find(|p| p.id == self.baseline)
            .expect("baseline is one of the peers")
    }
}

const OK: &str = "the harness passes consistent lengths";

pub static WORKLOADS: [Spec; 14] = [
    // --- one DQ x SoA points -----------------------------------------------------------------
    Spec {
        key: "oop",
        family: Family::Points,
        title: "one DQ x points, out of place (transform_points)",
        bytes: 24,
        unit: "pts",
        needs: Needs::Points,
        stream: Stream::Copy,
        engine: |e, d| soa_out(d, move |s, o| e.transform_points(bb(&d.q), s, o).expect(OK)),
        peers: &[
            p::GLAM_AOS,
            p::GLAM_AOS_PAR,
            p::NALGEBRA_ISO,
            p::UV_ISO,
            p::UV_MAT,
        ],
        baseline: "glam-affine3a-aos",
    },
    Spec {
        key: "inplace",
        family: Family::Points,
        title: "one DQ x points, in place (transform_points_in_place)",
        bytes: 24,
        unit: "pts",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            soa_in_place(d, move |p| {
                e.transform_points_in_place(bb(&d.q), p).expect(OK)
            })
        },
        peers: &[p::GLAM_IN_PLACE, p::GLAM_IN_PLACE_PAR],
        baseline: "glam-affine3a-aos-in-place",
    },
    Spec {
        key: "vectors",
        family: Family::Points,
        title: "one DQ x vectors, in place (transform_vectors_in_place)",
        bytes: 24,
        unit: "vecs",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            soa_in_place(d, move |p| {
                e.transform_vectors_in_place(bb(&d.q), p).expect(OK)
            })
        },
        peers: &[p::GLAM_VECTORS, p::GLAM_VECTORS_PAR],
        baseline: "glam-affine3a-vector3-aos",
    },
    // --- a DQ per element ----------------------------------------------------------------------
    Spec {
        key: "each",
        family: Family::Batch,
        title: "one DQ per point (transform_points_each)",
        bytes: 56,
        unit: "pts",
        needs: Needs::Each,
        stream: Stream::Copy,
        engine: |e, d| {
            soa_out(d, move |s, o| {
                e.transform_points_each(bb(&d.qa), s, o).expect(OK)
            })
        },
        peers: &[p::SCALAR_EACH, p::GLAM_EACH, p::NALGEBRA_EACH],
        baseline: "scalar-dualquat-aos",
    },
    Spec {
        key: "compose",
        family: Family::Batch,
        title: "compose a[i] * b[i] (compose)",
        bytes: 96,
        unit: "DQs",
        needs: Needs::Pairs,
        stream: Stream::Copy,
        engine: |e, d| dqs_out(d, move |o| e.compose(bb(&d.qa), bb(&d.qb), o).expect(OK)),
        peers: &[p::SCALAR_COMPOSE, p::NALGEBRA_COMPOSE],
        baseline: "scalar-dualquat-aos",
    },
    Spec {
        key: "normalize",
        family: Family::Batch,
        title: "normalize (normalize)",
        bytes: 64,
        unit: "DQs",
        needs: Needs::Unnormalized,
        stream: Stream::Copy,
        engine: |e, d| dqs_out(d, move |o| e.normalize(bb(&d.qa), o).expect(OK)),
        peers: &[p::SCALAR_NORMALIZE, p::NALGEBRA_NORMALIZE],
        baseline: "scalar-dualquat-aos",
    },
    Spec {
        key: "sclerp",
        family: Family::Batch,
        title: "ScLERP a[i] -> b[i], t = 0.3 (sclerp)",
        bytes: 96,
        unit: "DQs",
        needs: Needs::Pairs,
        stream: Stream::Copy,
        engine: |e, d| {
            dqs_out(d, move |o| {
                e.sclerp(bb(&d.qa), bb(&d.qb), SCLERP_T, o).expect(OK)
            })
        },
        peers: &[p::SCALAR_SCLERP, p::NALGEBRA_SCLERP],
        baseline: "scalar-dualquat-aos",
    },
    // --- the caller's memory ---------------------------------------------------------------------
    Spec {
        key: "aos",
        family: Family::Layout,
        title: "one DQ x AoS Vec3 points, in place (transform_vec3s_in_place)",
        bytes: 24,
        unit: "pts",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            vec3s_in_place(d, move |v| {
                e.transform_vec3s_in_place(bb(&d.q), v).expect(OK)
            })
        },
        peers: &[p::GLAM_IN_PLACE, p::GLAM_IN_PLACE_PAR],
        baseline: "glam-affine3a-aos-in-place",
    },
    Spec {
        key: "columns",
        family: Family::Layout,
        title: "one DQ x three unaligned f32 columns, in place (transform_xyz_columns_in_place)",
        bytes: 24,
        unit: "pts",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            cols_in_place(d, move |[x, y, z]| {
                e.transform_xyz_columns_in_place(bb(&d.q), x, y, z)
                    .expect(OK)
            })
        },
        peers: &[
            p::POINTS_IN_PLACE,
            p::POINTS_IN_PLACE_PAR,
            p::GLAM_COLUMNS_IN_PLACE,
        ],
        baseline: "points-in-place-serial",
    },
    Spec {
        key: "columns_oop",
        family: Family::Layout,
        title: "one DQ x three unaligned f32 columns, out of place (transform_xyz_columns)",
        bytes: 24,
        unit: "pts",
        needs: Needs::Points,
        stream: Stream::Copy,
        engine: |e, d| {
            cols_out(d, move |[x, y, z], [xo, yo, zo]| {
                e.transform_xyz_columns(bb(&d.q), x, y, z, xo, yo, zo)
                    .expect(OK)
            })
        },
        peers: &[p::POINTS_OUT, p::POINTS_OUT_PAR, p::GLAM_COLUMNS_OUT],
        baseline: "points-out-serial",
    },
    Spec {
        key: "strided4",
        family: Family::Layout,
        title: "one DQ x vertex buffer, stride 4 floats, point at 0 (transform_strided_in_place)",
        bytes: 32,
        unit: "vtx",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            strided_in_place(d, 4, 0, move |buf| {
                e.transform_strided_in_place(bb(&d.q), buf, 0, 4, d.n)
                    .expect(OK)
            })
        },
        peers: &[p::GLAM_STRIDED4, p::GLAM_STRIDED4_PAR],
        baseline: "glam-affine3a-strided",
    },
    Spec {
        key: "strided8",
        family: Family::Layout,
        title: "one DQ x vertex buffer, stride 8 floats, point at 1 (transform_strided_in_place)",
        bytes: 64,
        unit: "vtx",
        needs: Needs::Points,
        stream: Stream::InPlace,
        engine: |e, d| {
            strided_in_place(d, 8, 1, move |buf| {
                e.transform_strided_in_place(bb(&d.q), buf, 1, 8, d.n)
                    .expect(OK)
            })
        },
        peers: &[p::GLAM_STRIDED8, p::GLAM_STRIDED8_PAR],
        baseline: "glam-affine3a-strided",
    },
    Spec {
        key: "lbs",
        family: Family::Skinning,
        title: "linear-blend skinning, 4 influences (u8, f32), position + normal, 64 joints (skin_lbs)",
        bytes: 68,
        unit: "vtx",
        needs: Needs::Skin,
        stream: Stream::Copy,
        engine: |e, d| {
            skin_call(d, move |p, n| {
                let s = d.skin();
                e.skin_lbs(&s.skin, bb(&s.lbs), p, Some(n)).expect(OK)
            })
        },
        peers: &[p::GLAM_LBS, p::GLAM_LBS_PAR],
        baseline: "glam-lbs-aos",
    },
    Spec {
        key: "dqs",
        family: Family::Skinning,
        title: "dual-quaternion skinning, 4 influences (u8, f32), position + normal, 64 joints (skin_dqs)",
        bytes: 68,
        unit: "vtx",
        needs: Needs::Skin,
        stream: Stream::Copy,
        engine: |e, d| {
            skin_call(d, move |p, n| {
                let s = d.skin();
                e.skin_dqs(&s.skin, bb(&s.dqs), p, Some(n)).expect(OK)
            })
        },
        peers: &[p::GLAM_DQS, p::GLAM_DQS_PAR],
        baseline: "glam-dqs-aos",
    },
];
