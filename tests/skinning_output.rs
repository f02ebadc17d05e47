//! Skinning into a caller's vertex buffer (`skin_{lbs,dqs}_into`, `_into_bytes`) and many
//! instances in one call (`skin_{lbs,dqs}_batch`): bit for bit the SoA call's results,
//! tangents as an independent computation gives them, nothing outside the attributes
//! written, bad layouts refused before anything is written.

#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read best in tests

mod rng;

use dualquat::skinning::{BatchItem, DqPalette, MatrixPalette, OutputLayout, Skin};
use dualquat::{Backend, Engine, Error, Points};
use glam::{Affine3A, DMat3, DVec3, Quat, Vec3, Vec4};
use rng::Rng;

const SENTINEL: f32 = -777.0;

impl Rng {
    fn f(&mut self, lo: f64, hi: f64) -> f32 {
        self.range(lo, hi) as f32
    }
    fn v3(&mut self) -> Vec3 {
        Vec3::new(self.f(-1.0, 1.0), self.f(-1.0, 1.0), self.f(-1.0, 1.0))
    }
}

/// A palette of `joints` matrices: rigid (rotations up to ±`angle` rad), or with a
/// non-uniform scale (LBS only) when `scaled`.
fn mats(r: &mut Rng, joints: usize, angle: f64, scaled: bool) -> Vec<Affine3A> {
    (0..joints)
        .map(|_| {
            let axis = r.v3().normalize_or(Vec3::X);
            let m = Affine3A::from_rotation_translation(
                Quat::from_axis_angle(axis, r.f(-angle, angle)),
                r.v3() * 2.0,
            );
            if scaled {
                m * Affine3A::from_scale(Vec3::new(r.f(0.5, 1.5), r.f(0.5, 1.5), 1.0))
            } else {
                m
            }
        })
        .collect()
}

/// A skin of `n` vertices with normals and tangents, `k` influences; u16 indices when
/// `wide`, else u8; unorm8 weights when `unorm`, else f32.
fn skin(r: &mut Rng, n: usize, k: usize, joints: usize, wide: bool, unorm: bool) -> Skin {
    let pos: Vec<Vec3> = (0..n).map(|_| r.v3()).collect();
    let nrm: Vec<Vec3> = (0..n).map(|_| r.v3().normalize_or(Vec3::Y)).collect();
    let tan: Vec<Vec4> = (0..n)
        .map(|i| {
            r.v3()
                .normalize_or(Vec3::X)
                .extend(if i % 3 == 0 { -1.0 } else { 1.0 })
        })
        .collect();
    let jj: Vec<[u16; 4]> = (0..n)
        .map(|_| [0; 4].map(|_| (r.next_u64() % joints as u64) as u16))
        .collect();
    let ww: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let w = [0; 4].map(|_| r.f(0.05, 1.0));
            let s: f32 = w[..k].iter().sum();
            w.map(|x| x / s)
        })
        .collect();
    let mut b = Skin::builder(&pos)
        .normals(&nrm)
        .tangents(&tan)
        .influences(k);
    b = if wide {
        b.joints_u16(&jj)
    } else {
        b.joints_u8(&jj.iter().map(|j| j.map(|x| x as u8)).collect::<Vec<_>>())
    };
    b = if unorm {
        b.weights_unorm8(
            &ww.iter()
                .map(|w| w.map(|x| (x * 255.0).round() as u8))
                .collect::<Vec<_>>(),
        )
    } else {
        b.weights_f32(&ww)
    };
    b.build(joints).unwrap()
}

/// The skin with its tangents' `x, y, z` as normals (and no tangents).
fn tangents_as_normals(s: &Skin) -> Skin {
    let (t, _) = s.tangents().unwrap();
    let n = s.len();
    let k = s.influences();
    let mut jj = vec![[0u16; 4]; n];
    let mut ww = vec![[0f32; 4]; n];
    for i in 0..n {
        for slot in 0..k {
            let (j, w) = s.influence(i, slot);
            jj[i][slot] = j as u16;
            ww[i][slot] = w;
        }
    }
    Skin::builder(&s.positions().to_vec3s())
        .normals(&t.to_vec3s())
        .joints_u16(&jj)
        .weights_f32(&ww)
        .influences(k)
        .build(s.joint_bound())
        .unwrap()
}

enum P<'a> {
    L(&'a MatrixPalette),
    D(&'a DqPalette),
}

fn soa(e: &Engine, s: &Skin, p: &P<'_>) -> (Points, Points) {
    let (mut a, mut b) = (Points::zeros(s.len()), Points::zeros(s.len()));
    match p {
        P::L(p) => e.skin_lbs(s, p, &mut a, Some(&mut b)).unwrap(),
        P::D(p) => e.skin_dqs(s, p, &mut a, Some(&mut b)).unwrap(),
    }
    (a, b)
}

fn into(e: &Engine, s: &Skin, p: &P<'_>, buf: &mut [f32], l: &OutputLayout) -> Result<(), Error> {
    match p {
        P::L(p) => e.skin_lbs_into(s, p, buf, l),
        P::D(p) => e.skin_dqs_into(s, p, buf, l),
    }
}

fn into_bytes(
    e: &Engine,
    s: &Skin,
    p: &P<'_>,
    buf: &mut [u8],
    l: &OutputLayout,
) -> Result<(), Error> {
    match p {
        P::L(p) => e.skin_lbs_into_bytes(s, p, buf, l),
        P::D(p) => e.skin_dqs_into_bytes(s, p, buf, l),
    }
}

fn bits(v: Vec3) -> [u32; 3] {
    v.to_array().map(f32::to_bits)
}

/// LBS tangent in f64: `(Σ w M) t` (the 3x3 part only).
fn lbs_tangent64(s: &Skin, mats: &[Affine3A], i: usize, t: Vec3) -> DVec3 {
    let mut a = DMat3::ZERO;
    for slot in 0..s.influences() {
        let (j, w) = s.influence(i, slot);
        let m = &mats[j].matrix3;
        a += DMat3::from_cols(
            m.x_axis.as_dvec3(),
            m.y_axis.as_dvec3(),
            m.z_axis.as_dvec3(),
        ) * f64::from(w);
    }
    a * t.as_dvec3()
}

#[test]
fn strided_output_is_the_soa_result_and_tangents_are_right() {
    let mut r = Rng(3);
    let layouts = [
        OutputLayout::POSITION_NORMAL_8,
        OutputLayout {
            stride: 13,
            position: Some(1),
            normal: Some(5),
            tangent: Some(9),
        },
        OutputLayout {
            stride: 4,
            position: None,
            normal: None,
            tangent: Some(0),
        },
        OutputLayout {
            stride: 3,
            position: Some(0),
            normal: None,
            tangent: None,
        },
    ];
    for b in Backend::available() {
        let e = Engine::new().serial().with_backend(b).unwrap();
        for (n, k, joints, wide, unorm) in [
            (0, 4, 5, false, false),
            (1, 1, 3, false, false),
            (17, 2, 20, true, false),
            (33, 3, 64, false, true),
            (301, 4, 80, true, true),
        ] {
            let s = skin(&mut r, n, k, joints, wide, unorm);
            let tn = tangents_as_normals(&s);
            for (angle, scaled) in [(0.5, false), (3.0, false), (1.0, true)] {
                let m = mats(&mut r, joints, angle, scaled);
                let lp = MatrixPalette::from_affines(&m);
                let dp = DqPalette::from_affines(&m).ok();
                let mut pals = vec![P::L(&lp)];
                if let Some(d) = dp.as_ref() {
                    pals.push(P::D(d));
                }
                for p in &pals {
                    let (sp, sn) = soa(&e, &s, p);
                    let (_, tnn) = soa(&e, &tn, p);
                    for l in &layouts {
                        let len = n * l.stride + 5;
                        let mut buf = vec![SENTINEL; len];
                        into(&e, &s, p, &mut buf, l).unwrap();
                        let mut bytes = vec![0xA5u8; n * (4 * l.stride + 1) + 7];
                        let lb = OutputLayout {
                            stride: 4 * l.stride + 1,
                            position: l.position.map(|o| 4 * o + 1),
                            normal: l.normal.map(|o| 4 * o + 1),
                            tangent: l.tangent.map(|o| 4 * o + 1),
                        };
                        into_bytes(&e, &s, p, &mut bytes, &lb).unwrap();
                        let mut touched = vec![false; len];
                        let mut btouched = vec![false; bytes.len()];
                        let rd = |i: usize, o: usize| -> Vec3 {
                            Vec3::new(buf[i + o], buf[i + o + 1], buf[i + o + 2])
                        };
                        let rb = |at: usize| -> f32 {
                            f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
                        };
                        for i in 0..n {
                            let v = i * l.stride;
                            let vb = i * lb.stride;
                            let mut mark = |o: usize, c: usize, ob: usize| {
                                for x in 0..c {
                                    touched[v + o + x] = true;
                                    for y in 0..4 {
                                        btouched[vb + ob + 4 * x + y] = true;
                                    }
                                }
                            };
                            if let Some(o) = l.position {
                                assert_eq!(bits(rd(v, o)), bits(sp.get(i).unwrap()), "{b} pos");
                                let ob = lb.position.unwrap();
                                let g = Vec3::new(rb(vb + ob), rb(vb + ob + 4), rb(vb + ob + 8));
                                assert_eq!(bits(g), bits(sp.get(i).unwrap()), "{b} bytes pos");
                                mark(o, 3, ob);
                            }
                            if let Some(o) = l.normal {
                                assert_eq!(bits(rd(v, o)), bits(sn.get(i).unwrap()), "{b} nrm");
                                mark(o, 3, lb.normal.unwrap());
                            }
                            if let Some(o) = l.tangent {
                                let t = rd(v, o);
                                let (tin, tw) = s.tangents().unwrap();
                                assert_eq!(buf[v + o + 3], tw[i], "{b}: w copied");
                                let ob = lb.tangent.unwrap();
                                assert_eq!(rb(vb + ob + 12), tw[i]);
                                let rigid = matches!(p, P::D(_)) || lp.is_rigid();
                                if rigid {
                                    // A rigid joint moves tangents as it moves normals.
                                    assert_eq!(bits(t), bits(tnn.get(i).unwrap()), "{b} tan");
                                }
                                if let P::L(_) = p {
                                    let want = lbs_tangent64(&s, &m, i, tin.get(i).unwrap());
                                    assert!(
                                        (t.as_dvec3() - want).abs().max_element() < 1e-5,
                                        "{b} lbs tangent {t} vs {want}"
                                    );
                                }
                                mark(o, 4, ob);
                            }
                        }
                        for (x, t) in buf.iter().zip(&touched) {
                            if !t {
                                assert_eq!(*x, SENTINEL, "{b}: wrote outside the attributes");
                            }
                        }
                        for (x, t) in bytes.iter().zip(&btouched) {
                            if !t {
                                assert_eq!(*x, 0xA5, "{b}: wrote outside the attributes");
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn bad_output_layouts_are_refused_without_writing() {
    let mut r = Rng(5);
    let s = skin(&mut r, 10, 4, 8, false, false);
    let no_nt = Skin::builder(&s.positions().to_vec3s())
        .joints_u8(&[[0; 4]; 10])
        .weights_f32(&[[1.0, 0.0, 0.0, 0.0]; 10])
        .build(1)
        .unwrap();
    let lp = MatrixPalette::from_affines(&mats(&mut r, 8, 1.0, false));
    let small = MatrixPalette::from_affines(&mats(&mut r, 3, 1.0, false));
    let e = Engine::new();
    let l8 = OutputLayout::POSITION_NORMAL_8;
    let cases: Vec<(&Skin, &MatrixPalette, OutputLayout, usize)> = vec![
        // Overlap.
        (
            &s,
            &lp,
            OutputLayout {
                stride: 8,
                position: Some(0),
                normal: Some(2),
                tangent: None,
            },
            80,
        ),
        // Outside the stride.
        (
            &s,
            &lp,
            OutputLayout {
                stride: 6,
                position: Some(0),
                normal: None,
                tangent: Some(3),
            },
            60,
        ),
        // Buffer too short by one float.
        (&s, &lp, l8, 9 * 8 + 7 - 1),
        // Normals and tangents of a skin without them.
        (&no_nt, &lp, l8, 80),
        (
            &no_nt,
            &lp,
            OutputLayout {
                stride: 4,
                position: None,
                normal: None,
                tangent: Some(0),
            },
            40,
        ),
        // A palette too short for the skin.
        (&s, &small, l8, 80),
        // An offset so large that the end overflows.
        (
            &s,
            &lp,
            OutputLayout {
                stride: usize::MAX,
                position: Some(usize::MAX - 1),
                normal: None,
                tangent: None,
            },
            80,
        ),
    ];
    for (sk, p, l, len) in cases {
        let mut buf = vec![SENTINEL; len];
        let r = e.skin_lbs_into(sk, p, &mut buf, &l);
        assert!(
            matches!(
                r,
                Err(Error::InvalidSkin(_) | Error::JointOutOfRange { .. })
            ),
            "{l:?}: {r:?}"
        );
        assert!(buf.iter().all(|x| *x == SENTINEL));
    }
    // Exactly long enough (the last vertex ends at its normal's z): fine.
    let mut buf = vec![SENTINEL; 9 * 8 + 7];
    e.skin_lbs_into(&s, &lp, &mut buf, &l8).unwrap();
}

#[test]
fn batch_results_equal_the_one_instance_calls_bit_for_bit() {
    let mut r = Rng(11);
    let skins: Vec<Skin> = (0..3)
        .map(|i| skin(&mut r, 500 + 37 * i, 4 - i % 2, 30, i == 1, i == 2))
        .collect();
    let m: Vec<Vec<Affine3A>> = (0..40)
        .map(|i| mats(&mut r, 30, if i % 2 == 0 { 0.5 } else { 3.0 }, false))
        .collect();
    let lps: Vec<MatrixPalette> = m.iter().map(|x| MatrixPalette::from_affines(x)).collect();
    let dps: Vec<DqPalette> = m
        .iter()
        .map(|x| DqPalette::from_affines(x).unwrap())
        .collect();
    let l = OutputLayout {
        stride: 12,
        position: Some(0),
        normal: Some(4),
        tangent: Some(8),
    };
    for b in Backend::available() {
        let one = Engine::new().serial().with_backend(b).unwrap();
        // Parallel from the first nanosecond, so the batch is split whatever its size.
        let engines = [
            one,
            Engine::new()
                .with_backend(b)
                .unwrap()
                .parallel()
                .with_parallel_threshold(std::time::Duration::ZERO),
        ];
        let sk = |i: usize| &skins[i % 3];
        let want_l: Vec<Vec<f32>> = (0..40)
            .map(|i| {
                let mut o = vec![SENTINEL; sk(i).len() * 12];
                one.skin_lbs_into(sk(i), &lps[i], &mut o, &l).unwrap();
                o
            })
            .collect();
        let want_d: Vec<Vec<f32>> = (0..40)
            .map(|i| {
                let mut o = vec![SENTINEL; sk(i).len() * 12];
                one.skin_dqs_into(sk(i), &dps[i], &mut o, &l).unwrap();
                o
            })
            .collect();
        for e in &engines {
            let mut outs: Vec<Vec<f32>> =
                (0..40).map(|i| vec![SENTINEL; sk(i).len() * 12]).collect();
            let mut items: Vec<BatchItem<'_, MatrixPalette>> = outs
                .iter_mut()
                .enumerate()
                .map(|(i, o)| BatchItem {
                    palette: &lps[i],
                    skin: sk(i),
                    out: o,
                })
                .collect();
            e.skin_lbs_batch(&mut items, &l).unwrap();
            drop(items);
            for (g, w) in outs.iter().zip(&want_l) {
                assert!(
                    g.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{b} lbs"
                );
            }
            let mut outs: Vec<Vec<f32>> =
                (0..40).map(|i| vec![SENTINEL; sk(i).len() * 12]).collect();
            let mut items: Vec<BatchItem<'_, DqPalette>> = outs
                .iter_mut()
                .enumerate()
                .map(|(i, o)| BatchItem {
                    palette: &dps[i],
                    skin: sk(i),
                    out: o,
                })
                .collect();
            e.skin_dqs_batch(&mut items, &l).unwrap();
            drop(items);
            for (g, w) in outs.iter().zip(&want_d) {
                assert!(
                    g.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{b} dqs"
                );
            }
        }
    }
    // A bad item: an error naming it, nothing written to any item.
    let e = Engine::new();
    let mut outs: Vec<Vec<f32>> = (0..3)
        .map(|i| vec![SENTINEL; skins[i].len() * 12])
        .collect();
    outs[2].pop();
    let mut items: Vec<BatchItem<'_, DqPalette>> = outs
        .iter_mut()
        .enumerate()
        .map(|(i, o)| BatchItem {
            palette: &dps[i],
            skin: &skins[i],
            out: o,
        })
        .collect();
    let err = e.skin_dqs_batch(&mut items, &l).unwrap_err();
    assert!(format!("{err}").contains("batch item 2"), "{err}");
    drop(items);
    assert!(outs.iter().flatten().all(|x| *x == SENTINEL));
}

/// A position and a normal in one 8-float window (the AVX2 path writes the window with one
/// 32-byte store, reading the two padding floats and writing them back): every backend's
/// results bit for bit the SoA call's, the padding and everything outside the attributes
/// bit for bit as they were (distinct values, NaN payloads among them), with the buffer
/// ending right after the last normal (the last vectors' windows then pass its end) or later,
/// parallel and serial.
#[test]
fn position_normal_window_keeps_the_padding_bit_for_bit() {
    let mut r = Rng(11);
    let layouts = [
        OutputLayout::POSITION_NORMAL_8,
        OutputLayout {
            stride: 11,
            position: Some(2),
            normal: Some(6),
            tangent: None,
        },
        OutputLayout {
            stride: 12,
            position: Some(4),
            normal: Some(8),
            tangent: Some(0),
        },
        OutputLayout {
            stride: 12,
            position: Some(0),
            normal: Some(4),
            tangent: Some(8),
        },
        // Normal before the position: not a window, the two 3-float stores.
        OutputLayout {
            stride: 8,
            position: Some(4),
            normal: Some(0),
            tangent: None,
        },
    ];
    let fill = |i: usize| -> f32 {
        if i % 5 == 3 {
            f32::from_bits(0x7fc0_0000 | (i as u32 & 0x3f_ffff)) // a NaN with a payload
        } else {
            -(i as f32) - 0.25
        }
    };
    for b in Backend::available() {
        for e in [
            Engine::new().serial().with_backend(b).unwrap(),
            Engine::new().with_backend(b).unwrap(),
        ] {
            for (n, k, joints) in [
                (8, 4, 24),
                (16, 2, 12),
                (23, 4, 64),
                (64, 3, 30),
                (2053, 4, 40),
            ] {
                let s = skin(&mut r, n, k, joints, true, false);
                let m = mats(&mut r, joints, 3.0, false);
                let lp = MatrixPalette::from_affines(&m);
                let dp = DqPalette::from_affines(&m).unwrap();
                for p in [P::L(&lp), P::D(&dp)] {
                    let (sp, sn) = soa(&e, &s, &p);
                    for l in &layouts {
                        let end = [l.position, l.normal]
                            .iter()
                            .flatten()
                            .map(|o| o + 3)
                            .chain(l.tangent.map(|o| o + 4))
                            .max()
                            .unwrap();
                        for extra in [0, 1, 9] {
                            let len = (n - 1) * l.stride + end + extra;
                            let mut buf: Vec<f32> = (0..len).map(fill).collect();
                            into(&e, &s, &p, &mut buf, l).unwrap();
                            let mut attr = vec![false; len];
                            for i in 0..n {
                                let v = i * l.stride;
                                let (po, no) = (l.position.unwrap(), l.normal.unwrap());
                                let g = |o: usize| {
                                    Vec3::new(buf[v + o], buf[v + o + 1], buf[v + o + 2])
                                };
                                assert_eq!(
                                    bits(g(po)),
                                    bits(sp.get(i).unwrap()),
                                    "{b} {l:?} pos {i}"
                                );
                                assert_eq!(
                                    bits(g(no)),
                                    bits(sn.get(i).unwrap()),
                                    "{b} {l:?} nrm {i}"
                                );
                                for o in [po, no] {
                                    attr[v + o..v + o + 3].fill(true);
                                }
                                if let Some(o) = l.tangent {
                                    attr[v + o..v + o + 4].fill(true);
                                }
                            }
                            for (i, x) in buf.iter().enumerate() {
                                if !attr[i] {
                                    assert_eq!(
                                        x.to_bits(),
                                        fill(i).to_bits(),
                                        "{b} {l:?} n {n}: float {i} changed"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The position + normal window at every alignment of the buffer's start (float offsets 0
/// to 7 into a 64-byte aligned allocation: 32-byte aligned, 16 bytes past, and the rest),
/// stride 8 (records back to back, the AVX2 path's own code for each alignment) and 16: the
/// SoA results bit for bit, the padding and the floats before and after the buffer bit for
/// bit as they were (NaN payloads among them), serial and split across cores, vectors whole
/// and not.
#[test]
fn position_normal_window_at_every_alignment() {
    #[repr(C, align(64))]
    #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
    struct Line([f32; 16]);
    let mut r = Rng(23);
    let fill = |i: usize| -> f32 {
        if i % 3 == 1 {
            f32::from_bits(0x7f80_0001 + (i as u32 & 0x3f_ffff)) // NaNs with payloads
        } else {
            i as f32 + 0.5
        }
    };
    for b in Backend::available() {
        // Parallel from the first nanosecond: the vertices are split across cores.
        for e in [
            Engine::new().serial().with_backend(b).unwrap(),
            Engine::new()
                .with_backend(b)
                .unwrap()
                .parallel()
                .with_parallel_threshold(std::time::Duration::ZERO),
        ] {
            for (n, k, joints) in [(8, 4, 24), (40, 4, 64), (61, 2, 30), (1024, 4, 40)] {
                let s = skin(&mut r, n, k, joints, false, false);
                let m = mats(&mut r, joints, 3.0, false);
                let lp = MatrixPalette::from_affines(&m);
                let dp = DqPalette::from_affines(&m).unwrap();
                for p in [P::L(&lp), P::D(&dp)] {
                    let (sp, sn) = soa(&e, &s, &p);
                    for (stride, po) in [(8, 0), (16, 0), (16, 8), (12, 4)] {
                        let l = OutputLayout {
                            stride,
                            position: Some(po),
                            normal: Some(po + 4),
                            tangent: None,
                        };
                        for off in 0..8 {
                            for extra in [0, 1] {
                                let len = (n - 1) * stride + po + 7 + extra;
                                let total = off + len + 16;
                                let mut lines = vec![Line([0.0; 16]); total.div_ceil(16)];
                                let all: &mut [f32] = bytemuck::cast_slice_mut(&mut lines);
                                for (i, x) in all.iter_mut().enumerate() {
                                    *x = fill(i);
                                }
                                into(&e, &s, &p, &mut all[off..off + len], &l).unwrap();
                                let mut attr = vec![false; all.len()];
                                for i in 0..n {
                                    let v = off + i * stride + po;
                                    let g = |o: usize| Vec3::new(all[o], all[o + 1], all[o + 2]);
                                    let what = format!("{b} {l:?} n {n} off {off} +{extra}");
                                    assert_eq!(
                                        bits(g(v)),
                                        bits(sp.get(i).unwrap()),
                                        "{what}: pos {i}"
                                    );
                                    assert_eq!(
                                        bits(g(v + 4)),
                                        bits(sn.get(i).unwrap()),
                                        "{what}: nrm {i}"
                                    );
                                    attr[v..v + 3].fill(true);
                                    attr[v + 4..v + 7].fill(true);
                                }
                                for (i, x) in all.iter().enumerate() {
                                    if !attr[i] {
                                        assert_eq!(
                                            x.to_bits(),
                                            fill(i).to_bits(),
                                            "{b} {l:?} n {n} off {off}: float {i} changed"
                                        );
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}
