//! Skinning with 1 to 8 influences a vertex (glTF's `JOINTS_0`/`WEIGHTS_0` and
//! `JOINTS_1`/`WEIGHTS_1`): every backend, every index and weight type, against an f64
//! LBS and DQS written here (not the crate's reference); the strided output and the
//! interleaved call against the SoA call bit for bit; the builder's checks of the second set.

#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read best in tests

mod rng;

use dualquat::skinning::{
    DqPalette, IndexFormat, MatrixPalette, OutputLayout, Skin, VertexLayout, WeightFormat,
};
use dualquat::{Backend, Engine, Error, Points};
use glam::{Affine3A, DMat3, DQuat, DVec3, Quat, Vec3};
use rng::Rng;

impl Rng {
    fn v3(&mut self, r: f64) -> Vec3 {
        Vec3::new(
            self.range(-r, r) as f32,
            self.range(-r, r) as f32,
            self.range(-r, r) as f32,
        )
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Rigid joints with rotations of any angle (so DQS aligns signs per vertex) or within 0.5
/// rad of the identity (a coherent DQ palette: DQS blends as stored).
fn palette(r: &mut Rng, joints: usize, spread: bool) -> Vec<Affine3A> {
    let amp = if spread { 3.1 } else { 0.5 };
    (0..joints)
        .map(|_| {
            let axis = r.v3(1.0).normalize_or(Vec3::X);
            let q = Quat::from_axis_angle(axis, r.range(-amp, amp) as f32);
            Affine3A::from_rotation_translation(q, r.v3(2.0))
        })
        .collect()
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum W {
    F32,
    U8,
    U16,
}

/// A mesh of `n` vertices with `k` influences: the joints and the weights as the skin reads
/// them (after quantisation), kept here for the f64 oracle.
struct Mesh {
    pos: Vec<Vec3>,
    nrm: Vec<Vec3>,
    joints: Vec<[u16; 8]>,
    w: Vec<[f32; 8]>,
    skin: Skin,
}

fn mesh(r: &mut Rng, n: usize, k: usize, joints: usize, u16_idx: bool, wk: W) -> Mesh {
    let pos: Vec<Vec3> = (0..n).map(|_| r.v3(3.0)).collect();
    let nrm: Vec<Vec3> = (0..n).map(|_| r.v3(1.0).normalize_or(Vec3::Y)).collect();
    let mut jj = vec![[0u16; 8]; n];
    let mut raw = vec![[0f64; 8]; n];
    for i in 0..n {
        for s in 0..k {
            jj[i][s] = r.below(joints) as u16;
            raw[i][s] = r.range(0.05, 1.0);
        }
        // Some vertices with a zero first weight: the DQS pivot is then a later slot.
        if k > 1 && i % 3 == 0 {
            raw[i][0] = 0.0;
        }
        let sum: f64 = raw[i].iter().sum();
        for x in raw[i].iter_mut() {
            *x /= sum;
        }
    }
    let half = |v: &[u16; 8], h: usize| [v[4 * h], v[4 * h + 1], v[4 * h + 2], v[4 * h + 3]];
    let j0: Vec<[u16; 4]> = jj.iter().map(|v| half(v, 0)).collect();
    let j1: Vec<[u16; 4]> = jj.iter().map(|v| half(v, 1)).collect();
    let mut b = Skin::builder(&pos).normals(&nrm).influences(k);
    let two = k > 4;
    if u16_idx {
        b = b.joints_u16(&j0);
        if two {
            b = b.joints1_u16(&j1);
        }
    } else {
        let n8 =
            |v: &[[u16; 4]]| -> Vec<[u8; 4]> { v.iter().map(|j| j.map(|c| c as u8)).collect() };
        b = b.joints_u8(&n8(&j0));
        if two {
            b = b.joints1_u8(&n8(&j1));
        }
    }
    let mut w = vec![[0f32; 8]; n];
    match wk {
        W::F32 => {
            for i in 0..n {
                w[i] = raw[i].map(|x| x as f32);
            }
            let s0: Vec<[f32; 4]> = w.iter().map(|v| [v[0], v[1], v[2], v[3]]).collect();
            let s1: Vec<[f32; 4]> = w.iter().map(|v| [v[4], v[5], v[6], v[7]]).collect();
            b = b.weights_f32(&s0);
            if two {
                b = b.weights1_f32(&s1);
            }
        }
        W::U8 => {
            let mut q = vec![[0u8; 8]; n];
            for i in 0..n {
                q[i] = raw[i].map(|x| (x * 255.0).round() as u8);
                if q[i][..k].iter().all(|&c| c == 0) {
                    q[i][k - 1] = 1;
                }
                w[i] = q[i].map(|c| f32::from(c) / 255.0);
            }
            let s0: Vec<[u8; 4]> = q.iter().map(|v| [v[0], v[1], v[2], v[3]]).collect();
            let s1: Vec<[u8; 4]> = q.iter().map(|v| [v[4], v[5], v[6], v[7]]).collect();
            b = b.weights_unorm8(&s0);
            if two {
                b = b.weights1_unorm8(&s1);
            }
        }
        W::U16 => {
            let mut q = vec![[0u16; 8]; n];
            for i in 0..n {
                q[i] = raw[i].map(|x| (x * 65535.0).round() as u16);
                w[i] = q[i].map(|c| f32::from(c) / 65535.0);
            }
            let s0: Vec<[u16; 4]> = q.iter().map(|v| [v[0], v[1], v[2], v[3]]).collect();
            let s1: Vec<[u16; 4]> = q.iter().map(|v| [v[4], v[5], v[6], v[7]]).collect();
            b = b.weights_unorm16(&s0);
            if two {
                b = b.weights1_unorm16(&s1);
            }
        }
    }
    let skin = b.build(joints).expect("valid skin");
    Mesh {
        pos,
        nrm,
        joints: jj,
        w,
        skin,
    }
}

/// f64 LBS of vertex `i`: Σ wᵢ (Aᵢ p + tᵢ), normal Σ wᵢ Aᵢ n (rigid palettes).
fn lbs64(m: &Mesh, mats: &[Affine3A], i: usize, k: usize) -> (DVec3, DVec3) {
    let (mut p, mut n) = (DVec3::ZERO, DVec3::ZERO);
    for s in 0..k {
        let a = &mats[m.joints[i][s] as usize];
        let r = DMat3::from_cols(
            a.matrix3.x_axis.as_dvec3(),
            a.matrix3.y_axis.as_dvec3(),
            a.matrix3.z_axis.as_dvec3(),
        );
        let w = f64::from(m.w[i][s]);
        p += w * (r * m.pos[i].as_dvec3() + a.translation.as_dvec3());
        n += w * (r * m.nrm[i].as_dvec3());
    }
    (p, n)
}

/// f64 DQS (Kavan's DLB) of vertex `i` from the palette's f32 dual quaternions.
fn dqs64(m: &Mesh, pal: &DqPalette, i: usize, k: usize) -> (DVec3, DVec3) {
    let dq = |j: usize| {
        let q = pal.dual_quats()[j];
        (q.real.as_dquat(), q.dual.as_dquat())
    };
    let pivot = (0..k)
        .find(|&s| m.w[i][s] != 0.0)
        .map(|s| dq(m.joints[i][s] as usize).0)
        .unwrap();
    let zero = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let (mut br, mut bd) = (zero, zero);
    for s in 0..k {
        let (r, d) = dq(m.joints[i][s] as usize);
        let w = f64::from(m.w[i][s]) * if r.dot(pivot) < 0.0 { -1.0 } else { 1.0 };
        br += r * w;
        bd += d * w;
    }
    let len = br.length();
    let (r, d) = (br * (1.0 / len), bd * (1.0 / len));
    let t = (d * r.conjugate()) * 2.0;
    (
        r * m.pos[i].as_dvec3() + DVec3::new(t.x, t.y, t.z),
        r * m.nrm[i].as_dvec3(),
    )
}

fn close(what: &str, got: Vec3, want: DVec3, scale: f64, tol: f64) {
    let e = (got.as_dvec3() - want).abs().max_element();
    assert!(
        e <= tol * scale.max(1.0),
        "{what}: got {got}, want {want}, error {e:e}"
    );
}

#[test]
fn one_to_eight_influences_match_f64_on_every_backend() {
    let mut r = Rng(81);
    let mut case = 0;
    for (joints, spread) in [(64, true), (64, false), (20, true), (100, true)] {
        let mats = palette(&mut r, joints, spread);
        let lp = MatrixPalette::from_affines(&mats);
        let dp = DqPalette::from_affines(&mats).unwrap();
        assert_eq!(dp.is_coherent(), !spread);
        for k in 1..=8 {
            for &n in &[1usize, 7, 16, 17, 333] {
                let wk = [W::F32, W::U8, W::U16][case % 3];
                let u16_idx = case % 2 == 1;
                case += 1;
                let m = mesh(&mut r, n, k, joints, u16_idx, wk);
                assert_eq!(m.skin.influences(), k);
                for b in Backend::available() {
                    let e = Engine::new().serial().with_backend(b).unwrap();
                    let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
                    let (mut q, mut qn) = (Points::zeros(n), Points::zeros(n));
                    e.skin_lbs(&m.skin, &lp, &mut p, Some(&mut nn)).unwrap();
                    e.skin_dqs(&m.skin, &dp, &mut q, Some(&mut qn)).unwrap();
                    for i in 0..n {
                        let sc = f64::from(m.pos[i].length()) + 4.0;
                        let what = format!("{b} k={k} n={n} {wk:?} u16 {u16_idx} vertex {i}");
                        let (wp, wn) = lbs64(&m, &mats, i, k);
                        close(&format!("lbs p {what}"), p.get(i).unwrap(), wp, sc, 1e-6);
                        close(&format!("lbs n {what}"), nn.get(i).unwrap(), wn, 1.0, 1e-6);
                        let (wp, wn) = dqs64(&m, &dp, i, k);
                        close(&format!("dqs p {what}"), q.get(i).unwrap(), wp, sc, 2e-6);
                        close(&format!("dqs n {what}"), qn.get(i).unwrap(), wn, 1.0, 2e-6);
                    }
                    // The validation helper agrees (the reference path at 8 slots too).
                    let v = dualquat::skinning::validate::skin_dqs(b, &m.skin, &dp).unwrap();
                    assert!(v.max_scaled <= 32.0 * f32::EPSILON, "{b} k={k}: {v}");
                    let v = dualquat::skinning::validate::skin_lbs(b, &m.skin, &lp).unwrap();
                    assert!(v.max_scaled <= 16.0 * f32::EPSILON, "{b} k={k}: {v}");
                }
            }
        }
    }
}

#[test]
fn eight_influences_into_a_vertex_buffer_and_in_parallel_are_the_soa_bits() {
    let mut r = Rng(82);
    let mats = palette(&mut r, 40, true);
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    for k in [5, 8] {
        let m = mesh(&mut r, 20_000 + 3, k, 40, false, W::F32);
        let n = m.skin.len();
        for b in Backend::available() {
            let e = Engine::new().with_backend(b).unwrap();
            let team = e.with_parallel_threshold(std::time::Duration::ZERO);
            for lbs in [true, false] {
                let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
                let (mut p2, mut n2) = (Points::zeros(n), Points::zeros(n));
                let mut vb = vec![0.0f32; 8 * n];
                if lbs {
                    e.serial()
                        .skin_lbs(&m.skin, &lp, &mut p, Some(&mut nn))
                        .unwrap();
                    team.skin_lbs(&m.skin, &lp, &mut p2, Some(&mut n2)).unwrap();
                    e.skin_lbs_into(&m.skin, &lp, &mut vb, &OutputLayout::POSITION_NORMAL_8)
                        .unwrap();
                } else {
                    e.serial()
                        .skin_dqs(&m.skin, &dp, &mut p, Some(&mut nn))
                        .unwrap();
                    team.skin_dqs(&m.skin, &dp, &mut p2, Some(&mut n2)).unwrap();
                    e.skin_dqs_into(&m.skin, &dp, &mut vb, &OutputLayout::POSITION_NORMAL_8)
                        .unwrap();
                }
                assert_eq!(p.to_vec3s(), p2.to_vec3s(), "{b} k={k} lbs {lbs}");
                assert_eq!(nn.to_vec3s(), n2.to_vec3s(), "{b} k={k} lbs {lbs}");
                for i in 0..n {
                    let got = Vec3::from_slice(&vb[8 * i..]);
                    let gn = Vec3::from_slice(&vb[8 * i + 4..]);
                    assert_eq!(
                        got.to_array().map(f32::to_bits),
                        p.get(i).unwrap().to_array().map(f32::to_bits)
                    );
                    assert_eq!(
                        gn.to_array().map(f32::to_bits),
                        nn.get(i).unwrap().to_array().map(f32::to_bits)
                    );
                }
            }
        }
    }
}

#[test]
fn second_set_is_checked() {
    let p = [Vec3::X, Vec3::Y];
    let j = [[0u8, 1, 0, 0], [1, 0, 0, 0]];
    let w = [[0.5f32, 0.5, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]];
    let base = || Skin::builder(&p).joints_u8(&j).weights_f32(&w);
    let invalid = |r: Result<Skin, Error>, what: &str| match r {
        Err(Error::InvalidSkin(m)) => m,
        other => panic!("{what}: {other:?}"),
    };
    // More than 4 without the second set; 0 and 9 influences.
    invalid(base().influences(5).build(2), "k 5 without set 1");
    invalid(base().influences(0).build(2), "k 0");
    invalid(
        base()
            .joints1_u8(&j)
            .weights1_f32(&w)
            .influences(9)
            .build(2),
        "k 9",
    );
    // Types of the second set differ from the first's.
    let m = invalid(
        base()
            .joints1_u16(&[[0u16; 4]; 2])
            .weights1_f32(&w)
            .influences(6)
            .build(2),
        "u16 after u8",
    );
    assert!(m.contains("u16") && m.contains("u8"), "{m}");
    let m = invalid(
        base()
            .joints1_u8(&j)
            .weights1_unorm8(&[[0u8; 4]; 2])
            .influences(6)
            .build(2),
        "unorm8 after f32",
    );
    assert!(m.contains("unorm8") && m.contains("f32"), "{m}");
    invalid(
        base()
            .joints1_u8(&j)
            .weights1_unorm16(&[[0u16; 4]; 2])
            .influences(6)
            .build(2),
        "unorm16 after f32",
    );
    // Half a set, or a set of another length.
    invalid(base().joints1_u8(&j).influences(6).build(2), "no weights1");
    invalid(
        base()
            .joints1_u8(&j[..1])
            .weights1_f32(&w)
            .influences(6)
            .build(2),
        "short joints1",
    );
    // The second set's indices and weights are checked as the first's.
    match base()
        .joints1_u8(&[[0, 0, 0, 0], [0, 7, 0, 0]])
        .weights1_f32(&w)
        .influences(6)
        .build(2)
    {
        Err(Error::JointOutOfRange { joint: 7, .. }) => {}
        other => panic!("index 7: {other:?}"),
    }
    match base()
        .joints1_u8(&j)
        .weights1_f32(&[[0.0, -1.0, 0.0, 0.0], [0.0; 4]])
        .influences(6)
        .build(2)
    {
        Err(Error::BadWeights { vertex: 0, .. }) => {}
        other => panic!("negative weight in slot 5: {other:?}"),
    }
    // Slots 4-7 are read: a vertex whose only weight is in slot 6.
    let s = Skin::builder(&[Vec3::X])
        .joints_u8(&[[0; 4]])
        .weights_f32(&[[0.0; 4]])
        .joints1_u8(&[[0, 0, 1, 0]])
        .weights1_f32(&[[0.0, 0.0, 1.0, 0.0]])
        .influences(7)
        .build(2)
        .unwrap();
    assert_eq!(s.influences(), 7);
    assert_eq!(s.influence(0, 6), (1, 1.0));
    let pal =
        MatrixPalette::from_affines(&[Affine3A::IDENTITY, Affine3A::from_translation(Vec3::Z)]);
    for b in Backend::available() {
        let mut out = Points::zeros(1);
        Engine::new()
            .with_backend(b)
            .unwrap()
            .skin_lbs(&s, &pal, &mut out, None)
            .unwrap();
        assert_eq!(out.get(0).unwrap(), Vec3::new(1.0, 0.0, 1.0), "{b}");
    }
    // Renormalising divides by the sum over all 8 slots.
    let s = base()
        .joints1_u8(&j)
        .weights1_f32(&[[1.0, 1.0, 0.0, 0.0], [0.0; 4]])
        .influences(6)
        .renormalize(true)
        .build(2)
        .unwrap();
    // Vertex 0: 0.5, 0.5 in slots 0-1 and 1, 1 in slots 4-5: a sum of 3.
    assert_eq!(s.influence(0, 0).1, 0.5 / 3.0);
    assert_eq!(s.influence(0, 4).1, 1.0 / 3.0);
}

/// Writes `m`'s vertices into an interleaved buffer of layout `l` (position, normal, indices
/// and weights in the layout's formats, the weights quantised as the skin holds them).
fn interleave(m: &Mesh, l: &VertexLayout, wk: W) -> Vec<u8> {
    let n = m.pos.len();
    let mut buf = vec![0xA5u8; n * l.stride];
    for i in 0..n {
        let v = &mut buf[i * l.stride..];
        for c in 0..3 {
            v[l.position + 4 * c..][..4].copy_from_slice(&m.pos[i][c].to_le_bytes());
            if let Some(o) = l.normal {
                v[o + 4 * c..][..4].copy_from_slice(&m.nrm[i][c].to_le_bytes());
            }
        }
        for s in 0..l.influences {
            match l.joint_format {
                IndexFormat::U8 => v[l.joints + s] = m.joints[i][s] as u8,
                IndexFormat::U16 => {
                    v[l.joints + 2 * s..][..2].copy_from_slice(&m.joints[i][s].to_le_bytes())
                }
            }
            let x = m.w[i][s];
            match wk {
                W::F32 => v[l.weights + 4 * s..][..4].copy_from_slice(&x.to_le_bytes()),
                W::U8 => v[l.weights + s] = (x * 255.0).round() as u8,
                W::U16 => v[l.weights + 2 * s..][..2]
                    .copy_from_slice(&((x * 65535.0).round() as u16).to_le_bytes()),
            }
        }
    }
    buf
}

#[test]
fn interleaved_results_are_the_soa_bits() {
    let mut r = Rng(83);
    let mats = palette(&mut r, 64, true);
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    let mut case = 0;
    for &n in &[1usize, 7, 8, 9, 31, 255, 256, 257, 1000 + 3] {
        for k in 1..=4 {
            let wk = [W::F32, W::U8, W::U16][case % 3];
            let u16_idx = case % 2 == 0;
            let normals = case % 4 != 3;
            case += 1;
            let m = mesh(&mut r, n, k, 64, u16_idx, wk);
            let (isz, wsz) = (
                if u16_idx { 2 } else { 1 },
                match wk {
                    W::F32 => 4,
                    W::U8 => 1,
                    W::U16 => 2,
                },
            );
            // Attributes packed in an odd order at odd offsets, the stride just long enough
            // (so the last vertex's fields end at the buffer's end), the skinned position
            // written over the bind one (in place) or beside it.
            let joints = 1;
            let weights = joints + isz * k;
            let position = weights + wsz * k;
            let normal = position + 12;
            let end = normal + if normals { 12 } else { 0 };
            let overwrite = case % 2 == 0;
            let out_position = if overwrite { position } else { end };
            let out_normal = if overwrite {
                Some(normal)
            } else {
                Some(end + 12)
            };
            let stride = if overwrite { end } else { end + 24 };
            let l = VertexLayout {
                stride,
                position,
                normal: normals.then_some(normal),
                joints,
                joint_format: if u16_idx {
                    IndexFormat::U16
                } else {
                    IndexFormat::U8
                },
                weights,
                weight_format: match wk {
                    W::F32 => WeightFormat::F32,
                    W::U8 => WeightFormat::Unorm8,
                    W::U16 => WeightFormat::Unorm16,
                },
                influences: k,
                out_position,
                out_normal: if normals { out_normal } else { None },
            };
            let buf = interleave(&m, &l, wk);
            for b in Backend::available() {
                let e = Engine::new().with_backend(b).unwrap();
                let team = e.with_parallel_threshold(std::time::Duration::ZERO);
                for lbs in [true, false] {
                    let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
                    let (mut b1, mut b2) = (buf.clone(), buf.clone());
                    if lbs {
                        e.serial()
                            .skin_lbs(&m.skin, &lp, &mut p, normals.then_some(&mut nn))
                            .unwrap();
                        e.serial()
                            .skin_lbs_interleaved(&mut b1, &l, n, &lp)
                            .unwrap();
                        team.skin_lbs_interleaved(&mut b2, &l, n, &lp).unwrap();
                    } else {
                        e.serial()
                            .skin_dqs(&m.skin, &dp, &mut p, normals.then_some(&mut nn))
                            .unwrap();
                        e.serial()
                            .skin_dqs_interleaved(&mut b1, &l, n, &dp)
                            .unwrap();
                        team.skin_dqs_interleaved(&mut b2, &l, n, &dp).unwrap();
                    }
                    assert_eq!(b1, b2, "{b} parallel");
                    let f = |v: &[u8], o: usize| {
                        Vec3::from_array(core::array::from_fn(|c| {
                            f32::from_le_bytes(v[o + 4 * c..o + 4 * c + 4].try_into().unwrap())
                        }))
                    };
                    for i in 0..n {
                        let v = &b1[i * stride..];
                        let what = format!("{b} lbs {lbs} n={n} k={k} {wk:?} vertex {i}");
                        let bits = |x: Vec3| x.to_array().map(f32::to_bits);
                        assert_eq!(bits(f(v, out_position)), bits(p.get(i).unwrap()), "{what}");
                        if normals {
                            assert_eq!(
                                bits(f(v, out_normal.unwrap())),
                                bits(nn.get(i).unwrap()),
                                "{what}"
                            );
                        }
                        // Nothing else in the vertex changed.
                        let w = &buf[i * stride..];
                        for (o, (x, y)) in v.iter().zip(w).enumerate().take(stride.min(v.len())) {
                            let written = (out_position..out_position + 12).contains(&o)
                                || (normals
                                    && (out_normal.unwrap()..out_normal.unwrap() + 12)
                                        .contains(&o));
                            if !written {
                                assert_eq!(x, y, "{what}: byte {o} changed");
                            }
                        }
                    }
                }
            }
        }
    }
}
