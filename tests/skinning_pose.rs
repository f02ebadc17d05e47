//! The pose pipeline in caller-owned buffers (`Skeleton`, `Model::sample_into` with a cursor,
//! `local_to_model`, `blend_poses`, `joint_matrices_into`, palettes updated in place): against
//! the allocating path (`Model::joint_matrices`, `from_affines`) and against f64 computations
//! written here.
#![cfg(feature = "gltf")]

mod rng;

use dualquat::skinning::gltf::Model;
use dualquat::skinning::{blend_poses, BlendLayer, DqPalette, MatrixPalette, Skeleton, Trs};
use dualquat::{Engine, Error, Points};
use glam::{Affine3A, DMat4, DQuat, DVec3, Quat, Vec3};
use rng::Rng;

fn fox() -> Model {
    Model::load("tests/data/Fox.glb").unwrap()
}

fn close(a: &Affine3A, b: &Affine3A, tol: f32) -> bool {
    let (a, b) = (a.to_cols_array(), b.to_cols_array());
    let scale = a.iter().chain(&b).fold(1.0f32, |m, x| m.max(x.abs()));
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

/// The frame pipeline of one instance: sample, model space, joint matrices.
fn pipeline(m: &Model, t: f32, cur: &mut dualquat::skinning::gltf::Cursor) -> Vec<Affine3A> {
    let sk = m.skeleton();
    let mut local = vec![Trs::IDENTITY; sk.len()];
    let mut model = vec![Affine3A::IDENTITY; sk.len()];
    let mut mats = vec![Affine3A::IDENTITY; sk.palette_len()];
    m.sample_into(t, cur, &mut local).unwrap();
    sk.local_to_model(&local, &mut model).unwrap();
    sk.joint_matrices_into(&model, &mut mats).unwrap();
    mats
}

#[test]
fn fox_skeleton_is_topological_and_names_its_joints() {
    let m = fox();
    let sk = m.skeleton();
    assert_eq!(sk.palette_len(), m.joint_count());
    assert_eq!(sk.palette_len(), 24);
    for (j, p) in sk.parents().iter().enumerate() {
        if let Some(p) = p {
            assert!(*p < j);
        }
    }
    // Fox.glb names its joints `b_Root_00`, `b_Hip_01`, ... (read from the file's JSON).
    let hip = sk.find("b_Hip_01").expect("a joint named b_Hip_01");
    assert_eq!(sk.parents()[hip], sk.find("b_Root_00"));
    assert_eq!(sk.rest_pose().len(), sk.len());
    assert_eq!(sk.inverse_bind_matrices().len(), 24);
}

#[test]
fn sampled_pipeline_equals_joint_matrices_for_every_animation() {
    let m = fox();
    for a in 0..m.animations().len() {
        let (t0, t1) = m.animations()[a].time_range();
        let mut cur = m.cursor(a).unwrap();
        // Playback forward in small steps, then jumps back and past the end.
        let mut times: Vec<f32> = (0..200)
            .map(|i| t0 + (t1 - t0) * i as f32 / 150.0)
            .collect();
        times.extend([t0, t1 * 0.5, -3.0, t1 * 0.25, t1 + 5.0, t0 + 0.001]);
        for &t in &times {
            let got = pipeline(&m, t, &mut cur);
            let want = m.joint_matrices(Some(a), t);
            // The cursor finds the same keys as the search, so the same values.
            let fresh = pipeline(&m, t, &mut m.cursor(a).unwrap());
            assert_eq!(got, fresh, "animation {a} t={t}: cursor vs fresh");
            for (j, (g, w)) in got.iter().zip(&want).enumerate() {
                assert!(
                    close(g, w, 1e-6),
                    "animation {a} t={t} joint {j}: {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn sample_into_refuses_bad_input_without_writing() {
    let m = fox();
    let mut cur = m.cursor(0).unwrap();
    let n = m.skeleton().len();
    let mark = Trs {
        translation: Vec3::splat(7.0),
        ..Trs::IDENTITY
    };
    let mut out = vec![mark; n];
    for t in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(matches!(
            m.sample_into(t, &mut cur, &mut out),
            Err(Error::InvalidSkin(_))
        ));
    }
    let mut short = vec![mark; n - 1];
    assert!(m.sample_into(0.5, &mut cur, &mut short).is_err());
    assert!(out.iter().chain(&short).all(|x| *x == mark));
    assert!(m.cursor(m.animations().len()).is_none());
}

/// An f64 model-space computation: `T R S` matrices composed root first.
fn model_f64(parents: &[Option<usize>], local: &[Trs]) -> Vec<DMat4> {
    let mut out: Vec<DMat4> = Vec::new();
    for (j, l) in local.iter().enumerate() {
        let m = DMat4::from_scale_rotation_translation(
            l.scale.as_dvec3(),
            DQuat::from_array(l.rotation.to_array().map(f64::from)).normalize(),
            l.translation.as_dvec3(),
        );
        out.push(match parents[j] {
            Some(p) => out[p] * m,
            None => m,
        });
    }
    out
}

fn random_trs(r: &mut Rng, uniform: bool) -> Trs {
    let axis = DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0))
        .normalize()
        .as_vec3();
    let s = r.range(0.7, 1.4) as f32;
    Trs {
        translation: Vec3::new(
            r.range(-1.0, 1.0) as f32,
            r.range(-1.0, 1.0) as f32,
            r.range(-1.0, 1.0) as f32,
        ),
        rotation: Quat::from_axis_angle(axis, r.range(-3.0, 3.0) as f32),
        scale: if uniform {
            Vec3::splat(s)
        } else {
            Vec3::new(s, r.range(0.7, 1.4) as f32, r.range(0.7, 1.4) as f32)
        },
    }
}

#[test]
fn local_to_model_and_joint_matrices_match_f64() {
    let mut r = Rng(8);
    // A tree of 12 joints: parent of j is a random earlier joint (joint 0 and 5 roots).
    let parents: Vec<Option<usize>> = (0..12)
        .map(|j| (j != 0 && j != 5).then(|| (r.next_u64() % j as u64) as usize))
        .collect();
    let local: Vec<Trs> = (0..12).map(|_| random_trs(&mut r, false)).collect();
    let ibm: Vec<Affine3A> = (0..4)
        .map(|_| random_trs(&mut r, true).to_affine().inverse())
        .collect();
    let sk = Skeleton::new(
        (0..12).map(|j| format!("j{j}")).collect(),
        parents.clone(),
        local.clone(),
        vec![3, 11, 0, 7],
        ibm.clone(),
    )
    .unwrap();
    let mut model = vec![Affine3A::IDENTITY; 12];
    sk.local_to_model(&local, &mut model).unwrap();
    let want = model_f64(&parents, &local);
    for (g, w) in model.iter().zip(&want) {
        assert!(
            close(g, &Affine3A::from_mat4(w.as_mat4()), 2e-6),
            "{g} vs {w}"
        );
    }
    let mut mats = vec![Affine3A::ZERO; 4];
    sk.joint_matrices_into(&model, &mut mats).unwrap();
    for (p, (&j, m)) in [3usize, 11, 0, 7].iter().zip(&mats).enumerate() {
        let w = want[j] * glam::Mat4::from(ibm[p]).as_dmat4();
        assert!(
            close(m, &Affine3A::from_mat4(w.as_mat4()), 4e-6),
            "{m} vs {w}"
        );
    }
    // Wrong lengths: errors, nothing written.
    let mut short = vec![Affine3A::ZERO; 3];
    assert!(sk.joint_matrices_into(&model, &mut short).is_err());
    assert!(short.iter().all(|m| *m == Affine3A::ZERO));
    assert!(sk.local_to_model(&local[..11], &mut model).is_err());
    // Not topological, a palette joint out of range.
    assert!(Skeleton::new(
        vec!["a".into(), "b".into()],
        vec![Some(1), None],
        vec![Trs::IDENTITY; 2],
        vec![0],
        vec![Affine3A::IDENTITY]
    )
    .is_err());
    assert!(Skeleton::new(
        vec!["a".into()],
        vec![None],
        vec![Trs::IDENTITY],
        vec![1],
        vec![Affine3A::IDENTITY]
    )
    .is_err());
}

#[test]
fn blend_poses_matches_f64_weighted_means_and_masks() {
    let mut r = Rng(31);
    let n = 9;
    let a: Vec<Trs> = (0..n).map(|_| random_trs(&mut r, false)).collect();
    let mut b: Vec<Trs> = (0..n).map(|_| random_trs(&mut r, false)).collect();
    // b's rotations on the far hemisphere from a's for some joints: the same motion.
    for (j, x) in b.iter_mut().enumerate() {
        if j % 3 == 0 {
            x.rotation = -x.rotation;
        }
    }
    let c: Vec<Trs> = (0..n).map(|_| random_trs(&mut r, false)).collect();
    let mask: Vec<f32> = (0..n).map(|j| if j == 4 { 0.0 } else { 0.5 }).collect();
    let layers = [
        BlendLayer {
            pose: &a,
            weight: 0.6,
            mask: None,
        },
        BlendLayer {
            pose: &b,
            weight: 0.3,
            mask: None,
        },
        BlendLayer {
            pose: &c,
            weight: 0.8,
            mask: Some(&mask),
        },
    ];
    let mut out = vec![Trs::IDENTITY; n];
    blend_poses(&layers, &mut out).unwrap();
    for j in 0..n {
        // f64: weights, sign alignment to layer a's rotation, normalised sum.
        let w = [0.6f64, 0.3, 0.8 * f64::from(mask[j])];
        let ps = [&a[j], &b[j], &c[j]];
        let sum: f64 = w.iter().sum();
        let mut t = DVec3::ZERO;
        let mut s = DVec3::ZERO;
        let mut q = [0.0f64; 4];
        let q0 = ps[0].rotation.to_array().map(f64::from);
        for (x, wi) in ps.iter().zip(w) {
            t += x.translation.as_dvec3() * wi;
            s += x.scale.as_dvec3() * wi;
            let qi = x.rotation.to_array().map(f64::from);
            let d: f64 = (0..4).map(|k| qi[k] * q0[k]).sum();
            let sw = if d < 0.0 { -wi } else { wi };
            for k in 0..4 {
                q[k] += qi[k] * sw;
            }
        }
        let len = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        let g = &out[j];
        assert!((g.translation.as_dvec3() - t / sum).abs().max_element() < 1e-6);
        assert!((g.scale.as_dvec3() - s / sum).abs().max_element() < 1e-6);
        let gq = g.rotation.to_array();
        for k in 0..4 {
            assert!((f64::from(gq[k]) - q[k] / len).abs() < 1e-6, "joint {j}");
        }
    }
    // Blending a pose with itself gives it back; a zero-weight layer is ignored.
    let mut same = vec![Trs::IDENTITY; n];
    blend_poses(
        &[
            BlendLayer {
                pose: &a,
                weight: 2.0,
                mask: None,
            },
            BlendLayer {
                pose: &c,
                weight: 0.0,
                mask: None,
            },
            BlendLayer {
                pose: &a,
                weight: 1.0,
                mask: None,
            },
        ],
        &mut same,
    )
    .unwrap();
    for (x, y) in same.iter().zip(&a) {
        assert!(x.translation.abs_diff_eq(y.translation, 1e-6));
        assert!(x.rotation.abs_diff_eq(y.rotation, 1e-6));
    }
    // Bad input: errors, nothing written.
    let mut keep = vec![Trs::IDENTITY; n];
    for bad in [
        vec![],
        vec![BlendLayer {
            pose: &a[..3],
            weight: 1.0,
            mask: None,
        }],
        vec![BlendLayer {
            pose: &a,
            weight: f32::NAN,
            mask: None,
        }],
        vec![BlendLayer {
            pose: &a,
            weight: 1.0,
            mask: Some(&[-1.0; 9]),
        }],
    ] {
        assert!(blend_poses(&bad, &mut keep).is_err());
    }
    assert!(keep.iter().all(|x| *x == Trs::IDENTITY));
}

#[test]
fn palettes_updated_in_place_equal_new_ones_and_skin_the_same() {
    let m = fox();
    let sk = m.skeleton();
    let mut cur = m.cursor(0).unwrap();
    let mut local = vec![Trs::IDENTITY; sk.len()];
    let mut model = vec![Affine3A::IDENTITY; sk.len()];
    let mut lbs = MatrixPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]);
    let mut dqs = DqPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]).unwrap();
    let e = Engine::new().serial();
    let n = m.skin().len();
    let (mut p0, mut p1) = (Points::zeros(n), Points::zeros(n));
    for t in [0.1f32, 0.7, 1.3, 0.2] {
        m.sample_into(t, &mut cur, &mut local).unwrap();
        sk.local_to_model(&local, &mut model).unwrap();
        lbs.update_from_model(sk, &model).unwrap();
        dqs.update_from_model(sk, &model).unwrap();
        let mats = m.joint_matrices(Some(0), t);
        let lbs_new = MatrixPalette::from_affines(lbs.matrices());
        let dqs_new = DqPalette::from_affines(lbs.matrices()).unwrap();
        assert_eq!(lbs.is_rigid(), lbs_new.is_rigid());
        assert_eq!(dqs.dual_quats(), dqs_new.dual_quats());
        assert_eq!(dqs.scales(), dqs_new.scales());
        assert_eq!(dqs.is_coherent(), dqs_new.is_coherent());
        for (a, b) in lbs.matrices().iter().zip(&mats) {
            assert!(close(a, b, 1e-6));
        }
        e.skin_lbs(m.skin(), &lbs, &mut p0, None).unwrap();
        e.skin_lbs(m.skin(), &lbs_new, &mut p1, None).unwrap();
        assert_eq!(p0.to_vec3s(), p1.to_vec3s());
        e.skin_dqs(m.skin(), &dqs, &mut p0, None).unwrap();
        e.skin_dqs(m.skin(), &dqs_new, &mut p1, None).unwrap();
        assert_eq!(p0.to_vec3s(), p1.to_vec3s());
    }
    // A matrix DQS cannot represent: an error naming the entry, the palette unchanged.
    let before = dqs.dual_quats().to_vec();
    let mut mats = lbs.matrices().to_vec();
    mats[5] = Affine3A::from_scale(Vec3::new(1.0, 2.0, 1.0));
    assert!(matches!(
        dqs.update_from_affines(&mats),
        Err(Error::UnsupportedJoint { joint: 5, .. })
    ));
    assert_eq!(dqs.dual_quats(), &before[..]);
    // Another joint count: resized.
    lbs.update_from_affines(&mats[..3]);
    assert_eq!(lbs.len(), 3);
    assert_eq!(
        MatrixPalette::from_affines(&mats[..3]).matrices(),
        lbs.matrices()
    );
}

/// `q(s p)` of a palette entry, in f64 from the f32 values.
fn dq_apply(q: &dualquat::DualQuat, s: f32, p: DVec3) -> DVec3 {
    let r = DQuat::from_array(q.real.to_array().map(f64::from));
    let d = DQuat::from_array(q.dual.to_array().map(f64::from));
    let t = (d * r.conjugate()) * 2.0;
    r * (p * f64::from(s)) + DVec3::new(t.x, t.y, t.z)
}

#[test]
fn dq_palette_from_local_matches_f64_and_the_matrix_path() {
    let mut r = Rng(77);
    let parents: Vec<Option<usize>> = (0..14)
        .map(|j| (j != 0 && j != 6).then(|| (r.next_u64() % j as u64) as usize))
        .collect();
    let pj = vec![3usize, 13, 0, 7, 9, 6];
    let ibm: Vec<Affine3A> = (0..pj.len())
        .map(|_| random_trs(&mut r, true).to_affine().inverse())
        .collect();
    let sk = Skeleton::new(
        (0..14).map(|j| format!("j{j}")).collect(),
        parents.clone(),
        vec![Trs::IDENTITY; 14],
        pj.clone(),
        ibm.clone(),
    )
    .unwrap();
    let probes = [
        DVec3::new(0.3, -0.2, 0.9),
        DVec3::new(-1.0, 0.5, 0.25),
        DVec3::new(0.0, 0.0, 0.0),
    ];
    let mut fast = DqPalette::from_affines(&vec![Affine3A::IDENTITY; pj.len()]).unwrap();
    let mut slow = fast.clone();
    let mut model = vec![Affine3A::IDENTITY; 14];
    for round in 0..20 {
        let local: Vec<Trs> = (0..14).map(|_| random_trs(&mut r, true)).collect();
        fast.update_from_local(&sk, &local).unwrap();
        sk.local_to_model(&local, &mut model).unwrap();
        slow.update_from_model(&sk, &model).unwrap();
        let want = model_f64(&parents, &local);
        for (p, &j) in pj.iter().enumerate() {
            let m = want[j] * glam::Mat4::from(ibm[p]).as_dmat4();
            let scale = m.col(0).truncate().length();
            for &x in &probes {
                let w = m.transform_point3(x);
                let size = 1.0 + w.length().max(x.length() * scale) + m.col(3).truncate().length();
                let (q, s) = (fast.dual_quats()[p], fast.scales()[p]);
                let err = (dq_apply(&q, s, x) - w).length();
                assert!(
                    err <= 2e-6 * size,
                    "round {round} entry {p}: {err} of {size}"
                );
                let (q, s) = (slow.dual_quats()[p], slow.scales()[p]);
                let err = (dq_apply(&q, s, x) - w).length();
                assert!(
                    err <= 2e-6 * size,
                    "matrix path, round {round} entry {p}: {err}"
                );
            }
        }
        assert_eq!(fast.is_coherent(), slow.is_coherent(), "round {round}");
    }
    // A scale that is not exactly uniform takes the matrix path: the same palette as it, bit
    // for bit.
    let mut local: Vec<Trs> = (0..14).map(|_| random_trs(&mut r, true)).collect();
    local[4].scale.z *= 1.0 + 1e-6;
    fast.update_from_local(&sk, &local).unwrap();
    sk.local_to_model(&local, &mut model).unwrap();
    slow.update_from_model(&sk, &model).unwrap();
    assert_eq!(fast.dual_quats(), slow.dual_quats());
    assert_eq!(fast.scales(), slow.scales());
    // A zero scale: the matrix path's error, naming the entry; the palette unchanged.
    let before = fast.dual_quats().to_vec();
    local[13].scale = Vec3::ZERO;
    assert!(matches!(
        fast.update_from_local(&sk, &local),
        Err(Error::UnsupportedJoint { joint: 1, .. })
    ));
    assert_eq!(fast.dual_quats(), &before[..]);
    assert!(matches!(
        fast.update_from_local(&sk, &local[..13]),
        Err(Error::InvalidSkin(_))
    ));
    assert_eq!(fast.dual_quats(), &before[..]);
    // The matrix palette's `update_from_local` is `local_to_model` + `update_from_model`.
    let local: Vec<Trs> = (0..14).map(|_| random_trs(&mut r, false)).collect();
    let mut lbs = MatrixPalette::from_affines(&[Affine3A::IDENTITY]);
    lbs.update_from_local(&sk, &local).unwrap();
    sk.local_to_model(&local, &mut model).unwrap();
    assert_eq!(lbs.model_space(), &model[..]);
    let mut mats = vec![Affine3A::ZERO; pj.len()];
    sk.joint_matrices_into(&model, &mut mats).unwrap();
    assert_eq!(lbs.matrices(), &mats[..]);
}

#[test]
fn fox_dq_palette_from_local_skins_as_the_matrix_path() {
    let m = fox();
    let sk = m.skeleton();
    let e = Engine::new().serial();
    let n = m.skin().len();
    let (mut p0, mut p1) = (Points::zeros(n), Points::zeros(n));
    let mut local = vec![Trs::IDENTITY; sk.len()];
    let mut model = vec![Affine3A::IDENTITY; sk.len()];
    let mut fast = DqPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]).unwrap();
    let mut slow = fast.clone();
    for a in 0..m.animations().len() {
        let mut cur = m.cursor(a).unwrap();
        for t in [0.0f32, 0.13, 0.5, 1.1, 2.7] {
            m.sample_into(t, &mut cur, &mut local).unwrap();
            fast.update_from_local(sk, &local).unwrap();
            sk.local_to_model(&local, &mut model).unwrap();
            slow.update_from_model(sk, &model).unwrap();
            e.skin_dqs(m.skin(), &fast, &mut p0, None).unwrap();
            e.skin_dqs(m.skin(), &slow, &mut p1, None).unwrap();
            let (a0, a1) = (p0.to_vec3s(), p1.to_vec3s());
            let size = a1.iter().fold(1.0f32, |s, v| s.max(v.length()));
            let worst = a0
                .iter()
                .zip(&a1)
                .map(|(x, y)| (*x - *y).length())
                .fold(0.0f32, f32::max);
            // The Fox is about 150 units tall: a few f32 roundings of that.
            assert!(
                worst <= 8.0 * f32::EPSILON * size,
                "animation {a} t={t}: {worst} of {size}"
            );
        }
    }
}

#[test]
fn batches_equal_the_one_item_calls_and_check_first() {
    use dualquat::skinning::gltf::SampleItem;
    use dualquat::skinning::PaletteItem;
    let m = fox();
    let sk = m.skeleton();
    let k = 9;
    // Every call split (threshold 0) and serial: both equal the one-item calls, bit for bit.
    for e in [
        Engine::new().with_parallel_threshold(std::time::Duration::ZERO),
        Engine::new().serial(),
    ] {
        let mut cur: Vec<_> = (0..k).map(|i| m.cursor(i % 3).unwrap()).collect();
        let mut cur1 = cur.clone();
        let mut local = vec![vec![Trs::IDENTITY; sk.len()]; k];
        let mut local1 = local.clone();
        let ident = vec![Affine3A::IDENTITY; sk.palette_len()];
        let mut dq = vec![DqPalette::from_affines(&ident).unwrap(); k];
        let mut dq1 = dq.clone();
        let mut mp = vec![MatrixPalette::from_affines(&ident); k];
        let mut mp1 = mp.clone();
        for f in 0..30 {
            let t = |i: usize| 0.05 * f as f32 + 0.4 * i as f32;
            let mut items: Vec<SampleItem<'_>> = cur
                .iter_mut()
                .zip(local.iter_mut())
                .enumerate()
                .map(|(i, (c, l))| SampleItem {
                    time: t(i),
                    cursor: c,
                    local: l,
                })
                .collect();
            m.sample_batch(&e, &mut items).unwrap();
            for (i, (((c, l), d), p)) in cur1
                .iter_mut()
                .zip(local1.iter_mut())
                .zip(dq1.iter_mut())
                .zip(mp1.iter_mut())
                .enumerate()
            {
                m.sample_into(t(i), c, l).unwrap();
                d.update_from_local(sk, l).unwrap();
                p.update_from_local(sk, l).unwrap();
            }
            assert_eq!(local, local1, "frame {f}");
            assert_eq!(cur, cur1);
            let mut items: Vec<PaletteItem<'_, DqPalette>> = local
                .iter()
                .zip(dq.iter_mut())
                .map(|(l, p)| PaletteItem {
                    local: l,
                    palette: p,
                })
                .collect();
            e.dq_palettes_batch(sk, &mut items).unwrap();
            let mut items: Vec<PaletteItem<'_, MatrixPalette>> = local
                .iter()
                .zip(mp.iter_mut())
                .map(|(l, p)| PaletteItem {
                    local: l,
                    palette: p,
                })
                .collect();
            e.matrix_palettes_batch(sk, &mut items).unwrap();
            for ((a, b), (x, y)) in dq.iter().zip(&dq1).zip(mp.iter().zip(&mp1)) {
                assert_eq!(a.dual_quats(), b.dual_quats());
                assert_eq!(a.scales(), b.scales());
                assert_eq!(a.is_coherent(), b.is_coherent());
                assert_eq!(x.matrices(), y.matrices());
            }
        }
        // Bad input: an error naming the item, nothing written.
        let mark = Trs {
            translation: Vec3::splat(7.0),
            ..Trs::IDENTITY
        };
        let mut marked = vec![vec![mark; sk.len()]; k];
        let mut short = vec![mark; sk.len() - 1];
        for bad in 0..3 {
            let mut items: Vec<SampleItem<'_>> = cur
                .iter_mut()
                .zip(marked.iter_mut())
                .map(|(c, l)| SampleItem {
                    time: 0.5,
                    cursor: c,
                    local: l,
                })
                .collect();
            match bad {
                0 => items[4].time = f32::NAN,
                1 => items[4].time = f32::INFINITY,
                _ => items[4].local = &mut short,
            }
            let err = m.sample_batch(&e, &mut items).unwrap_err();
            assert!(
                matches!(&err, Error::InvalidSkin(s) if s.contains("batch item 4")),
                "{err}"
            );
            assert!(marked.iter().flatten().chain(&short).all(|x| *x == mark));
        }
        let before: Vec<_> = dq.iter().map(|p| p.dual_quats().to_vec()).collect();
        let mut items: Vec<PaletteItem<'_, DqPalette>> = local
            .iter()
            .zip(dq.iter_mut())
            .map(|(l, p)| PaletteItem {
                local: l,
                palette: p,
            })
            .collect();
        items[6].local = &short;
        let err = e.dq_palettes_batch(sk, &mut items).unwrap_err();
        assert!(
            matches!(&err, Error::InvalidSkin(s) if s.contains("batch item 6")),
            "{err}"
        );
        assert!(dq
            .iter()
            .zip(&before)
            .all(|(p, b)| p.dual_quats() == &b[..]));
        // A joint DQS cannot represent in items 2 and 5: the error, their palettes unchanged.
        let mut zero = local[2].clone();
        let leaf = sk.palette_joints()[sk.palette_len() - 1];
        zero[leaf].scale = Vec3::ZERO;
        let mut items: Vec<PaletteItem<'_, DqPalette>> = local
            .iter()
            .zip(dq.iter_mut())
            .map(|(l, p)| PaletteItem {
                local: l,
                palette: p,
            })
            .collect();
        items[2].local = &zero;
        items[5].local = &zero;
        let err = e.dq_palettes_batch(sk, &mut items).unwrap_err();
        assert!(
            matches!(&err, Error::InItem { item: 2, error } if matches!(**error, Error::UnsupportedJoint { .. })),
            "{err}"
        );
        assert!(err.to_string().starts_with("batch item 2: joint "), "{err}");
        assert_eq!(dq[2].dual_quats(), &before[2][..]);
        assert_eq!(dq[5].dual_quats(), &before[5][..]);
    }
}

/// One character of the frame tests: cursor, local pose, both palettes, two vertex buffers
/// (two meshes sharing the skeleton: the Fox skin with normals, and its first half).
#[derive(Clone)]
struct Char {
    cursor: Option<dualquat::skinning::gltf::Cursor>,
    local: Vec<Trs>,
    dq: DqPalette,
    mp: MatrixPalette,
    outs: [Vec<f32>; 2],
}

/// What [`one_call`] spoils in item 6 before the call.
#[derive(Clone, Copy, Debug)]
enum Spoil<'c> {
    Nothing,
    /// A NaN time.
    Time,
    /// A local pose one joint short.
    ShortPose,
    /// Mesh `k`'s buffer one float short.
    SmallOut(usize),
    /// A cursor of another model.
    Cursor(&'c dualquat::skinning::gltf::Cursor),
}

/// The frame of `chars` in one call (`frame_lbs_batch` or `frame_dqs_batch`), each
/// character's two vertex buffers its two meshes, item 6 spoiled as `spoil` says.
#[allow(
    clippy::too_many_arguments,
    reason = "the test's state, passed as it is"
)]
fn one_call(
    m: &Model,
    e: &Engine,
    chars: &mut [Char],
    skins: [&dualquat::skinning::Skin; 2],
    layout: &dualquat::skinning::OutputLayout,
    times: impl Fn(usize) -> f32,
    lbs: bool,
    spoil: Spoil<'_>,
) -> Result<(), Error> {
    use dualquat::skinning::gltf::{FrameItem, FrameMesh};
    let mut short = vec![Trs::IDENTITY; m.skeleton().len() - 1];
    let mut small = match spoil {
        Spoil::SmallOut(k) => vec![0.0f32; (skins[k].len() - 1) * layout.stride + 6],
        _ => Vec::new(),
    };
    let mut other = match spoil {
        Spoil::Cursor(c) => Some(c.clone()),
        _ => None,
    };
    let mut meshes: Vec<[FrameMesh<'_>; 2]> = Vec::new();
    let mut poses = Vec::new();
    for c in chars.iter_mut() {
        let [o0, o1] = &mut c.outs;
        meshes.push([
            FrameMesh {
                skin: skins[0],
                out: o0,
            },
            FrameMesh {
                skin: skins[1],
                out: o1,
            },
        ]);
        poses.push((&mut c.cursor, &mut c.local, &mut c.dq, &mut c.mp));
    }
    macro_rules! call {
        ($batch:ident, $pal:tt) => {{
            let mut items: Vec<_> = poses
                .into_iter()
                .zip(meshes.iter_mut())
                .enumerate()
                .map(|(i, (p, ms))| FrameItem {
                    time: times(i),
                    cursor: p.0.as_mut(),
                    local: p.1,
                    palette: p.$pal,
                    meshes: ms,
                })
                .collect();
            match spoil {
                Spoil::Nothing => {}
                Spoil::Time => items[6].time = f32::NAN,
                Spoil::ShortPose => items[6].local = &mut short,
                Spoil::SmallOut(k) => items[6].meshes[k].out = &mut small,
                Spoil::Cursor(_) => items[6].cursor = other.as_mut(),
            }
            m.$batch(e, &mut items, layout)
        }};
    }
    if lbs {
        call!(frame_lbs_batch, 3)
    } else {
        call!(frame_dqs_batch, 2)
    }
}

#[test]
fn frame_batch_equals_the_step_by_step_calls_and_checks_first() {
    use dualquat::skinning::gltf::{FrameItem, FrameMesh, SampleItem};
    use dualquat::skinning::{BatchItem, OutputLayout, PaletteItem, Skin};
    let m = fox();
    let sk = m.skeleton();
    let n = m.skin().len();
    let nrm: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(1.0, i as f32, 0.5).normalize())
        .collect();
    let full = m.skin().clone().with_normals(&nrm).unwrap();
    let half = {
        let p = full.positions().to_vec3s();
        let k = full.influences();
        let joints: Vec<[u8; 4]> = (0..n / 2)
            .map(|i| {
                core::array::from_fn(|s| {
                    if s < k {
                        full.influence(i, s).0 as u8
                    } else {
                        0
                    }
                })
            })
            .collect();
        let weights: Vec<[f32; 4]> = (0..n / 2)
            .map(|i| core::array::from_fn(|s| if s < k { full.influence(i, s).1 } else { 0.0 }))
            .collect();
        Skin::builder(&p[..n / 2])
            .normals(&nrm[..n / 2])
            .joints_u8(&joints)
            .weights_f32(&weights)
            .influences(k)
            .build(sk.palette_len())
            .unwrap()
    };
    let skins = [&full, &half];
    let layout = OutputLayout::POSITION_NORMAL_8;
    let ident = vec![Affine3A::IDENTITY; sk.palette_len()];
    let k = 11;
    let make = || -> Vec<Char> {
        (0..k)
            .map(|i| Char {
                // Character 3 stands in the rest pose.
                cursor: (i != 3).then(|| m.cursor(i % 3).unwrap()),
                local: vec![Trs::IDENTITY; sk.len()],
                dq: DqPalette::from_affines(&ident).unwrap(),
                mp: MatrixPalette::from_affines(&ident),
                outs: skins.map(|s| vec![0.5; s.len() * layout.stride]),
            })
            .collect()
    };
    let time = |f: usize, i: usize| 0.05 * f as f32 + 0.4 * i as f32;
    // The step-by-step frame: three batch calls, serial.
    let steps = |chars: &mut [Char], f: usize, lbs: bool| {
        let e = Engine::new().serial();
        let mut items: Vec<SampleItem<'_>> = Vec::new();
        for (i, c) in chars.iter_mut().enumerate() {
            match c.cursor.as_mut() {
                Some(cur) => items.push(SampleItem {
                    time: time(f, i),
                    cursor: cur,
                    local: &mut c.local,
                }),
                None => c.local.copy_from_slice(sk.rest_pose()),
            }
        }
        m.sample_batch(&e, &mut items).unwrap();
        macro_rules! palettes_and_skinning {
            ($pal:ident, $palettes:ident, $skinning:ident) => {{
                let mut items: Vec<_> = chars
                    .iter_mut()
                    .map(|c| PaletteItem {
                        local: &c.local,
                        palette: &mut c.$pal,
                    })
                    .collect();
                e.$palettes(sk, &mut items).unwrap();
                let mut items: Vec<_> = chars
                    .iter_mut()
                    .flat_map(|c| {
                        let (p, [o0, o1]) = (&c.$pal, &mut c.outs);
                        [(p, skins[0], o0), (p, skins[1], o1)]
                    })
                    .map(|(palette, skin, out)| BatchItem { palette, skin, out })
                    .collect();
                e.$skinning(&mut items, &layout).unwrap();
            }};
        }
        if lbs {
            palettes_and_skinning!(mp, matrix_palettes_batch, skin_lbs_batch);
        } else {
            palettes_and_skinning!(dq, dq_palettes_batch, skin_dqs_batch);
        }
    };
    let same = |a: &[Char], b: &[Char]| {
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.local, y.local);
            assert_eq!(x.cursor, y.cursor);
            assert_eq!(x.dq.dual_quats(), y.dq.dual_quats());
            assert_eq!(x.dq.scales(), y.dq.scales());
            assert_eq!(x.mp.matrices(), y.mp.matrices());
            for (o, p) in x.outs.iter().zip(&y.outs) {
                assert!(o.iter().zip(p).all(|(u, v)| u.to_bits() == v.to_bits()));
            }
        }
    };
    let call = |e: &Engine, c: &mut [Char], skins: [&Skin; 2], f: usize, lbs: bool, spoil| {
        one_call(&m, e, c, skins, &layout, |i| time(f, i), lbs, spoil)
    };
    for e in [
        Engine::new().with_parallel_threshold(std::time::Duration::ZERO),
        Engine::new().serial(),
    ] {
        for lbs in [false, true] {
            let (mut a, mut b) = (make(), make());
            for f in 0..12 {
                steps(&mut a, f, lbs);
                call(&e, &mut b, skins, f, lbs, Spoil::Nothing).unwrap();
                same(&a, &b);
            }
            // The gap floats of the layout stay as they were.
            assert!(b.iter().all(|c| c
                .outs
                .iter()
                .all(|o| o.chunks(8).all(|v| v[3] == 0.5 && v[7] == 0.5))));
            // The one call skins as the SoA call of the sampled palette does.
            let mut pos = Points::zeros(n);
            let mut nrm_out = Points::zeros(n);
            let one = Engine::new().serial();
            if lbs {
                one.skin_lbs(&full, &b[5].mp, &mut pos, Some(&mut nrm_out))
                    .unwrap();
            } else {
                one.skin_dqs(&full, &b[5].dq, &mut pos, Some(&mut nrm_out))
                    .unwrap();
            }
            for (v, p) in b[5].outs[0].chunks(8).zip(pos.to_vec3s()) {
                assert_eq!(Vec3::new(v[0], v[1], v[2]), p);
            }
        }
    }

    // Bad input: an error naming the item; nothing written (cursors, poses, palettes and
    // buffers as they were).
    let e = Engine::new().with_parallel_threshold(std::time::Duration::ZERO);
    let mut chars = make();
    call(&e, &mut chars, skins, 2, false, Spoil::Nothing).unwrap();
    let before = chars.clone();
    let other = Model::load("tests/data/gltf_loader/two_skins.gltf")
        .unwrap()
        .cursor(0)
        .unwrap();
    for (spoil, lbs) in [
        (Spoil::Time, false),
        (Spoil::ShortPose, true),
        (Spoil::SmallOut(0), false),
        (Spoil::SmallOut(1), true),
        (Spoil::Cursor(&other), false),
    ] {
        let mut c = chars.clone();
        let err = call(&e, &mut c, skins, 3, lbs, spoil).unwrap_err();
        assert!(
            matches!(&err, Error::InvalidSkin(s) if s.contains("batch item 6")),
            "{spoil:?}: {err}"
        );
        same(&c, &before);
    }
    // A skin using more joints than the palette: `JointOutOfRange` inside `InItem`.
    let p = full.positions().to_vec3s();
    let wide = Skin::builder(&p)
        .normals(&nrm)
        .joints_u8(&vec![[0, 0, 0, sk.palette_len() as u8]; n])
        .weights_f32(&vec![[0.5, 0.0, 0.0, 0.5]; n])
        .build(sk.palette_len() + 1)
        .unwrap();
    let mut c = chars.clone();
    let err = call(&e, &mut c, [&full, &wide], 3, false, Spoil::Nothing).unwrap_err();
    assert!(
        matches!(&err, Error::InItem { item: 0, error } if matches!(**error, Error::JointOutOfRange { .. })),
        "{err}"
    );
    same(&c, &before);
    // A joint DQS cannot represent, found only while the items run: a model whose rest pose
    // scales a joint by 0 (so every sampled pose does). The lowest item is named, palettes
    // and buffers stay as they were, the local poses hold the sampled pose.
    let mut json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("tests/data/gltf_loader/simple_skin_normals.gltf").unwrap(),
    )
    .unwrap();
    json["nodes"][2]["scale"] = serde_json::json!([0.0, 0.0, 0.0]);
    let flat = Model::from_slice(json.to_string().as_bytes(), None).unwrap();
    let fsk = flat.skeleton();
    let ident = vec![Affine3A::IDENTITY; fsk.palette_len()];
    let mut pals = vec![DqPalette::from_affines(&ident).unwrap(); 4];
    let mut curs: Vec<_> = (0..4).map(|_| flat.cursor(0).unwrap()).collect();
    let mut locals = vec![vec![Trs::IDENTITY; fsk.len()]; 4];
    let mut outs = vec![vec![0.5f32; 8 * flat.skin().len()]; 4];
    let mut meshes: Vec<[FrameMesh<'_>; 1]> = outs
        .iter_mut()
        .map(|o| {
            [FrameMesh {
                skin: flat.skin(),
                out: o,
            }]
        })
        .collect();
    let mut items: Vec<_> = curs
        .iter_mut()
        .zip(locals.iter_mut())
        .zip(pals.iter_mut())
        .zip(meshes.iter_mut())
        .enumerate()
        .map(|(i, (((c, l), p), ms))| FrameItem {
            time: 0.3,
            cursor: (i % 2 == 1).then_some(c),
            local: l,
            palette: p,
            meshes: ms,
        })
        .collect();
    let err = flat.frame_dqs_batch(&e, &mut items, &layout).unwrap_err();
    assert!(
        matches!(&err, Error::InItem { item: 0, error } if matches!(**error, Error::UnsupportedJoint { .. })),
        "{err}"
    );
    drop(items);
    assert!(pals
        .iter()
        .all(|p| p.dual_quats() == DqPalette::from_affines(&ident).unwrap().dual_quats()));
    assert!(outs.iter().flatten().all(|v| *v == 0.5));
    assert!(locals
        .iter()
        .all(|l| l.iter().any(|x| x.scale == Vec3::ZERO)));
}

/// A joint matrix that is a rotation to within a few f32 roundings (an inverse bind matrix as
/// files store them) has a scale of exactly 1, so a rig without scales runs the unit-scale
/// DQS kernel: the Fox's palettes in its animations, by the fast path and the matrix path,
/// and palettes from such matrices; a real scale (1 + 1e-5) is kept.
#[test]
fn rotations_rounded_in_f32_have_unit_scale() {
    let m = fox();
    let sk = m.skeleton();
    let mut local = vec![Trs::IDENTITY; sk.len()];
    let mut fast = DqPalette::from_affines(&vec![Affine3A::IDENTITY; sk.palette_len()]).unwrap();
    let mut slow = fast.clone();
    let mut model = vec![Affine3A::IDENTITY; sk.len()];
    for a in 0..m.animations().len() {
        let mut c = m.cursor(a).unwrap();
        for f in 0..20 {
            m.sample_into(f as f32 * 0.1, &mut c, &mut local).unwrap();
            fast.update_from_local(sk, &local).unwrap();
            sk.local_to_model(&local, &mut model).unwrap();
            slow.update_from_model(sk, &model).unwrap();
            assert!(
                fast.scales().iter().all(|&s| s == 1.0),
                "{:?}",
                fast.scales()
            );
            assert!(
                slow.scales().iter().all(|&s| s == 1.0),
                "{:?}",
                slow.scales()
            );
        }
    }
    let mut r = Rng(5);
    for round in 0..200 {
        let axis = Vec3::new(
            r.range(-1.0, 1.0) as f32,
            r.range(-1.0, 1.0) as f32,
            r.range(-1.0, 1.0) as f32,
        )
        .normalize_or(Vec3::X);
        let q = Quat::from_axis_angle(axis, r.range(-3.0, 3.0) as f32);
        let mut a = Affine3A::from_rotation_translation(q, Vec3::new(1.0, -2.0, 0.5));
        // One or two roundings off in each column.
        for c in [
            &mut a.matrix3.x_axis,
            &mut a.matrix3.y_axis,
            &mut a.matrix3.z_axis,
        ] {
            let k = (r.next_u64() % 5) as i32 - 2;
            *c *= 1.0 + k as f32 * f32::EPSILON;
        }
        let p = DqPalette::from_affines(&[a]).unwrap();
        assert_eq!(p.scales(), &[1.0], "round {round}");
        let scaled = a * Affine3A::from_scale(Vec3::splat(1.0 + 1e-5));
        let p = DqPalette::from_affines(&[scaled]).unwrap();
        assert!(
            (p.scales()[0] - (1.0 + 1e-5)).abs() < 1e-6,
            "round {round}: {:?}",
            p.scales()
        );
    }
}
