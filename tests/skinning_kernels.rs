//! The skinning kernels' shared code paths against each other: a skin of 3 influences runs the
//! 4-slot kernel and one of 5 to 7 the 8-slot kernel, with the missing slots at weight 0; the
//! same vertices with those slots stored explicitly (weight 0 on some joint) must give the
//! same bits, on every backend, for LBS, DQS on a coherent palette and DQS with the sign
//! alignment (a spread palette, the pivot often a later slot), u8 and u16 indices, f32 and
//! unorm8 weights, whole vectors and tails. And the sign-aligning kernel against an f64
//! Kavan blend where the pivot is a later slot and a slot after it is antipodal.

#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read best in tests

mod rng;

use dualquat::skinning::{DqPalette, MatrixPalette, Skin};
use dualquat::{Backend, DualQuat, Engine, Points};
use glam::{Affine3A, DQuat, DVec3, Quat, Vec3};
use rng::Rng;

fn v3(r: &mut Rng, s: f64) -> Vec3 {
    Vec3::new(
        r.range(-s, s) as f32,
        r.range(-s, s) as f32,
        r.range(-s, s) as f32,
    )
}

fn below(r: &mut Rng, n: usize) -> usize {
    (r.next_u64() % n as u64) as usize
}

fn palette(r: &mut Rng, joints: usize, amp: f64) -> Vec<Affine3A> {
    (0..joints)
        .map(|_| {
            let axis = v3(r, 1.0).normalize_or(Vec3::X);
            Affine3A::from_rotation_translation(
                Quat::from_axis_angle(axis, r.range(-amp, amp) as f32),
                v3(r, 2.0),
            )
        })
        .collect()
}

/// Joints and weights of `n` vertices, 8 slots each; slots `k..8` weight 0 (random joints).
/// Every third vertex has a zero first weight (the DQS pivot is then a later slot).
fn influences(r: &mut Rng, n: usize, k: usize, joints: usize) -> (Vec<[u16; 8]>, Vec<[f32; 8]>) {
    let mut jj = vec![[0u16; 8]; n];
    let mut ww = vec![[0f32; 8]; n];
    for i in 0..n {
        let mut sum = 0.0;
        for s in 0..8 {
            jj[i][s] = below(r, joints) as u16;
            if s < k && !(s == 0 && k > 1 && i % 3 == 0) {
                ww[i][s] = r.range(0.05, 1.0) as f32;
                sum += ww[i][s];
            }
        }
        for s in 0..8 {
            ww[i][s] /= sum;
        }
    }
    (jj, ww)
}

/// A skin of `k` influences (slots `0..k` of `jj`, `ww`), u8 or u16 indices, f32 or unorm8
/// weights (the unorm8 ones from the f32 ones, a first non-zero slot kept non-zero).
fn skin(
    pos: &[Vec3],
    jj: &[[u16; 8]],
    ww: &[[f32; 8]],
    k: usize,
    u16_idx: bool,
    unorm: bool,
) -> Skin {
    let half = |h: usize| -> (Vec<[u16; 4]>, Vec<[f32; 4]>) {
        (
            jj.iter()
                .map(|j| [j[4 * h], j[4 * h + 1], j[4 * h + 2], j[4 * h + 3]])
                .collect(),
            ww.iter()
                .map(|w| [w[4 * h], w[4 * h + 1], w[4 * h + 2], w[4 * h + 3]])
                .collect(),
        )
    };
    let nrm: Vec<Vec3> = pos.iter().map(|p| p.normalize_or(Vec3::Y)).collect();
    let mut b = Skin::builder(pos).normals(&nrm).influences(k);
    let u8s = |v: &[[u16; 4]]| -> Vec<[u8; 4]> { v.iter().map(|j| j.map(|c| c as u8)).collect() };
    let q8 = |v: &[[f32; 4]]| -> Vec<[u8; 4]> {
        v.iter()
            .map(|w| w.map(|x| (x * 255.0).round().max(if x > 0.0 { 1.0 } else { 0.0 }) as u8))
            .collect()
    };
    for h in 0..if k > 4 { 2 } else { 1 } {
        let (j, w) = half(h);
        b = match (h, u16_idx) {
            (0, true) => b.joints_u16(&j),
            (0, false) => b.joints_u8(&u8s(&j)),
            (_, true) => b.joints1_u16(&j),
            (_, false) => b.joints1_u8(&u8s(&j)),
        };
        b = match (h, unorm) {
            (0, false) => b.weights_f32(&w),
            (0, true) => b.weights_unorm8(&q8(&w)),
            (_, false) => b.weights1_f32(&w),
            (_, true) => b.weights1_unorm8(&q8(&w)),
        };
    }
    b.build(64).expect("valid skin")
}

fn run(e: &Engine, s: &Skin, lbs: Option<&MatrixPalette>, dqs: Option<&DqPalette>) -> Vec<u32> {
    let n = s.len();
    let (mut p, mut q) = (Points::zeros(n), Points::zeros(n));
    match (lbs, dqs) {
        (Some(l), _) => e.skin_lbs(s, l, &mut p, Some(&mut q)).unwrap(),
        (_, Some(d)) => e.skin_dqs(s, d, &mut p, Some(&mut q)).unwrap(),
        _ => unreachable!(),
    }
    p.to_vec3s()
        .iter()
        .chain(q.to_vec3s().iter())
        .flat_map(|v| v.to_array().map(f32::to_bits))
        .collect()
}

#[test]
fn missing_slots_are_the_bits_of_explicit_zero_weights() {
    let mut r = Rng(2024);
    let coherent = palette(&mut r, 64, 0.5);
    let spread = palette(&mut r, 64, 3.1);
    let lp = MatrixPalette::from_affines(&coherent);
    let dc = DqPalette::from_affines(&coherent).unwrap();
    let ds = DqPalette::from_affines(&spread).unwrap();
    assert!(dc.is_coherent() && !ds.is_coherent());
    let mut case = 0;
    for (k, wide) in [(3, 4), (5, 8), (6, 8), (7, 8)] {
        for n in [1usize, 5, 8, 13, 16, 23, 200] {
            let (u16_idx, unorm) = (case % 2 == 1, case % 3 == 2);
            case += 1;
            let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r, 3.0)).collect();
            let (jj, ww) = influences(&mut r, n, k, 64);
            let a = skin(&pos, &jj, &ww, k, u16_idx, unorm);
            let b = skin(&pos, &jj, &ww, wide, u16_idx, unorm);
            assert_eq!((a.influences(), b.influences()), (k, wide));
            for be in Backend::available() {
                let e = Engine::new().serial().with_backend(be).unwrap();
                let what = format!("{be} k {k} n {n} u16 {u16_idx} unorm {unorm}");
                assert_eq!(
                    run(&e, &a, Some(&lp), None),
                    run(&e, &b, Some(&lp), None),
                    "lbs {what}"
                );
                assert_eq!(
                    run(&e, &a, None, Some(&dc)),
                    run(&e, &b, None, Some(&dc)),
                    "dqs {what}"
                );
                assert_eq!(
                    run(&e, &a, None, Some(&ds)),
                    run(&e, &b, None, Some(&ds)),
                    "spread {what}"
                );
            }
        }
    }
}

/// Kavan's blend in f64 of one vertex (pivot: the first slot with a non-zero weight).
fn kavan(dqs: &[DualQuat], j: &[usize], w: &[f32], p: Vec3) -> DVec3 {
    let dq = |k: usize| (dqs[k].real.as_dquat(), dqs[k].dual.as_dquat());
    let pivot = (0..j.len())
        .find(|&s| w[s] > 0.0)
        .map(|s| dq(j[s]).0)
        .unwrap();
    let zero = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let (mut br, mut bd) = (zero, zero);
    for s in 0..j.len() {
        let (r, d) = dq(j[s]);
        let ws = f64::from(w[s]) * if r.dot(pivot) < 0.0 { -1.0 } else { 1.0 };
        br += r * ws;
        bd += d * ws;
    }
    let len = br.length();
    let (r, d) = (br * (1.0 / len), bd * (1.0 / len));
    let t = (d * r.conjugate()) * 2.0;
    r * p.as_dvec3() + DVec3::new(t.x, t.y, t.z)
}

#[test]
fn sign_alignment_follows_a_later_pivot() {
    // Rotations about x by 0, 2.4 and 4.8 rad (joint 2 stored negated): joints 0 and 1, and
    // 1 and 2, are in one hemisphere, 0 and 2 are not, so no choice of signs makes every pair
    // agree and the kernel aligns per vertex. Joint 3: about y.
    let rt = |q: Quat, t: Vec3| DualQuat::from_rotation_translation(q, t);
    let dqs = vec![
        rt(Quat::from_rotation_x(0.0), Vec3::new(0.5, 0.0, 0.0)),
        rt(Quat::from_rotation_x(2.4), Vec3::new(0.0, 1.0, 0.0)),
        -rt(Quat::from_rotation_x(4.8), Vec3::new(0.0, 0.0, 1.0)),
        rt(Quat::from_rotation_y(1.0), Vec3::new(1.0, 1.0, 0.0)),
    ];
    let pal = DqPalette::from_dual_quats(&dqs).unwrap();
    assert!(!pal.is_coherent());
    let mut r = Rng(7);
    let n = 37;
    let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r, 2.0)).collect();
    // The pivot slot 0, 1 or 2 (zero weights before it, on joints on either side of it),
    // with a slot after it to negate (joint 2 against a pivot on joint 0) or not.
    let patterns: [([u8; 4], [f32; 4]); 4] = [
        ([0, 1, 2, 3], [0.4, 0.3, 0.2, 0.1]),
        ([3, 1, 2, 0], [0.0, 0.5, 0.3, 0.2]),
        ([2, 2, 0, 1], [0.0, 0.0, 0.5, 0.5]),
        ([2, 0, 1, 2], [0.0, 0.5, 0.3, 0.2]),
    ];
    let jj: Vec<[u8; 4]> = (0..n).map(|i| patterns[i % 4].0).collect();
    let ww: Vec<[f32; 4]> = (0..n).map(|i| patterns[i % 4].1).collect();
    let skin = Skin::builder(&pos)
        .joints_u8(&jj)
        .weights_f32(&ww)
        .build(4)
        .unwrap();
    for be in Backend::available() {
        let e = Engine::new().serial().with_backend(be).unwrap();
        let mut p = Points::zeros(n);
        e.skin_dqs(&skin, &pal, &mut p, None).unwrap();
        for i in 0..n {
            let j = jj[i].map(usize::from);
            let want = kavan(pal.dual_quats(), &j, &ww[i], pos[i]);
            let got = p.get(i).unwrap().as_dvec3();
            assert!(
                (got - want).abs().max_element() < 2e-5,
                "{be} vertex {i}: {got} vs {want}"
            );
        }
    }
}

/// The 4- and 8-slot kernels blend only the slots a vector uses (every lane's later weights
/// zero: most glTF vertices have one or two influences). Each lane is its own vertex, so a
/// vertex must get the same bits whether its vector skips slots or not: against the same skin
/// with the other half of the vertices given every slot a weight (no vector of it skips), and
/// the vertices of at most 2 (or 4) influences against a 2- (or 4-) influence skin of them,
/// for LBS, coherent and spread DQS, on every backend, whole vectors and tails. An LBS palette
/// with a NaN joint that only zero weights name keeps its NaN (no skipping on a non-finite
/// palette: `0 · NaN` is NaN in the whole blend).
#[test]
fn slots_of_zero_weight_in_a_whole_vector_are_skipped_without_changing_a_bit() {
    let mut r = Rng(77);
    let coherent = palette(&mut r, 64, 0.5);
    let spread = palette(&mut r, 64, 3.1);
    let mut poisoned = coherent.clone();
    poisoned[63] = Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
    let lp = MatrixPalette::from_affines(&coherent);
    let lnan = MatrixPalette::from_affines(&poisoned);
    let dc = DqPalette::from_affines(&coherent).unwrap();
    let ds = DqPalette::from_affines(&spread).unwrap();
    // Influences a vertex uses: per vector of 8, all 1-2, or one lane with up to `wide`.
    let uses = |i: usize, wide: usize| -> usize {
        match (i / 8) % 4 {
            0 | 2 => 1 + i % 2,
            1 if i % 8 == 5 => 3 + (i / 32) % 2,
            3 if i % 8 == 2 => wide,
            _ => 1 + (i / 3) % 2,
        }
    };
    let mut case = 0;
    for wide in [4usize, 8] {
        for n in [7usize, 8, 21, 64, 203] {
            let (u16_idx, unorm) = (case % 2 == 1, case % 3 == 2);
            case += 1;
            let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r, 3.0)).collect();
            let (mut jj, mut ww) = influences(&mut r, n, 8, 63);
            let (fj, fw) = influences(&mut r, n, 8, 63);
            let c: Vec<usize> = (0..n).map(|i| uses(i, wide)).collect();
            for i in 0..n {
                // A zero first weight (a later DQS pivot) only where a second one follows.
                if c[i] == 1 {
                    ww[i][0] = 1.0;
                }
                let sum: f32 = ww[i][..c[i]].iter().sum();
                for s in 0..8 {
                    ww[i][s] = if s < c[i] { ww[i][s] / sum } else { 0.0 };
                }
                if i % 2 == 0 {
                    jj[i][wide - 1] = 63; // the NaN joint (at weight 0 unless c[i] == wide)
                }
            }
            // Half `h` of the vertices given `wide` non-zero weights (`fw`), the rest as is.
            let filled = |h: usize| -> (Vec<[u16; 8]>, Vec<[f32; 8]>) {
                let (mut j, mut w) = (jj.clone(), ww.clone());
                for i in (h..n).step_by(2) {
                    let sum: f32 = fw[i][..wide].iter().sum::<f32>() + 0.05 * wide as f32;
                    for s in 0..8 {
                        w[i][s] = if s < wide {
                            (fw[i][s] + 0.05) / sum
                        } else {
                            0.0
                        };
                    }
                    j[i] = fj[i];
                }
                (j, w)
            };
            let a = skin(&pos, &jj, &ww, wide, u16_idx, unorm);
            let fewer: Vec<(usize, Skin)> = [2usize, 4]
                .into_iter()
                .filter(|&k| k < wide)
                .map(|k| (k, skin(&pos, &jj, &ww, k, u16_idx, unorm)))
                .collect();
            let halves: Vec<Skin> = (0..2)
                .map(|h| {
                    let (j, w) = filled(h);
                    skin(&pos, &j, &w, wide, u16_idx, unorm)
                })
                .collect();
            for be in Backend::available() {
                let e = Engine::new().serial().with_backend(be).unwrap();
                let pals: [(&str, Option<&MatrixPalette>, Option<&DqPalette>); 4] = [
                    ("lbs", Some(&lp), None),
                    ("lbs nan", Some(&lnan), None),
                    ("dqs", None, Some(&dc)),
                    ("spread", None, Some(&ds)),
                ];
                for (name, l, d) in pals {
                    let what = format!("{name} {be} wide {wide} n {n} u16 {u16_idx} unorm {unorm}");
                    let got = run(&e, &a, l, d);
                    // Vertex i's 3 position words, then (after 3 n) its 3 normal words.
                    let vertex = |v: &[u32], i: usize| {
                        [&v[3 * i..3 * i + 3], &v[3 * (n + i)..3 * (n + i) + 3]].concat()
                    };
                    let nan = name == "lbs nan";
                    for (h, other) in halves.iter().enumerate() {
                        let want = run(&e, other, l, d);
                        for i in (0..n).filter(|i| i % 2 != h) {
                            assert_eq!(vertex(&got, i), vertex(&want, i), "{what} vertex {i}");
                            if nan && i % 2 == 0 {
                                assert!(f32::from_bits(got[3 * i]).is_nan(), "{what} vertex {i}");
                            }
                        }
                    }
                    for (k, s) in &fewer {
                        let want = run(&e, s, l, d);
                        for i in (0..n).filter(|&i| c[i] <= *k && !nan) {
                            assert_eq!(
                                vertex(&got, i),
                                vertex(&want, i),
                                "{what} vs {k} vertex {i}"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Position `i` of `run`'s result (positions first), in f64.
fn position(bits: &[u32], i: usize) -> glam::DVec3 {
    Vec3::new(
        f32::from_bits(bits[3 * i]),
        f32::from_bits(bits[3 * i + 1]),
        f32::from_bits(bits[3 * i + 2]),
    )
    .as_dvec3()
}

/// The DQS results of the vertices skinned 7 at a time (too few for the sign table: the
/// per-vertex dots), positions then normals, as `run` lays out one call's.
fn seven_at_a_time(
    e: &Engine,
    pal: &DqPalette,
    (pos, jj, ww): (&[Vec3], &[[u16; 8]], &[[f32; 8]]),
    k: usize,
    u16_idx: bool,
) -> Vec<u32> {
    let n = pos.len();
    let (mut p, mut q) = (Vec::new(), Vec::new());
    for c in (0..n).step_by(7) {
        let m = 7.min(n - c);
        let part = skin(
            &pos[c..c + m],
            &jj[c..c + m],
            &ww[c..c + m],
            k,
            u16_idx,
            false,
        );
        let v = run(e, &part, None, Some(pal));
        p.extend_from_slice(&v[..3 * m]);
        q.extend_from_slice(&v[3 * m..]);
    }
    p.extend(q);
    p
}

/// A spread palette of 64 joints (rotations up to 3.1 rad) whose dual quaternions have random
/// signs: no per-joint sign assignment makes it coherent, so the sign-aligning kernel runs.
fn spread_signed_palette(r: &mut Rng) -> DqPalette {
    let mats = palette(r, 64, 3.1);
    let dqs: Vec<DualQuat> = DqPalette::from_affines(&mats)
        .unwrap()
        .dual_quats()
        .iter()
        .map(|&d| {
            if r.next_u64().is_multiple_of(2) {
                -d
            } else {
                d
            }
        })
        .collect();
    let pal = DqPalette::from_dual_quats(&dqs).unwrap();
    assert!(!pal.is_coherent());
    pal
}

/// A spread palette of 64 joints (rotations up to ±3.1 rad, random signs) on 12000 vertices
/// of 4 influences, every third with a zero first weight: a call large enough for the sign
/// table (the kernels' pair table of Kavan's flips), against the f64 Kavan blend, every
/// backend, serial and split; and the same vertices skinned 7 at a time (too few for the
/// table: the per-vertex dots), bit for bit.
#[test]
fn sign_table_call_follows_kavan() {
    let mut r = Rng(4242);
    let pal = spread_signed_palette(&mut r);
    let n = 12000;
    let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r, 2.0)).collect();
    let (jj, ww) = influences(&mut r, n, 4, 64);
    let whole = skin(&pos, &jj, &ww, 4, false, false);
    for be in Backend::available() {
        for e in [Engine::new().serial(), Engine::new().parallel()] {
            let e = e.with_backend(be).unwrap();
            let got = run(&e, &whole, None, Some(&pal));
            let p = seven_at_a_time(&e, &pal, (&pos, &jj, &ww), 4, false);
            assert!(
                got == p,
                "{be}: the whole call and the 7-vertex calls differ"
            );
            for i in 0..n {
                let j: Vec<usize> = jj[i][..4].iter().map(|&x| usize::from(x)).collect();
                let want = kavan(pal.dual_quats(), &j, &ww[i][..4], pos[i]);
                let got = position(&got, i);
                assert!(
                    (got - want).abs().max_element() < 5e-5,
                    "{be} vertex {i}: {got} vs {want}"
                );
            }
        }
    }
}

/// The sign table's bit rows (one `u64` a pivot joint, read in two 32-bit halves by AVX2)
/// on a spread palette of 64 joints (random signs): vertices whose joints are only those
/// either side of the halves (30, 31 | 32, 33) and the ends (0, 63), the pivot in any slot
/// (zero and `-0` weights before it, on any of those joints), 2, 4 and 8 influences, u8 and
/// u16 indices. A call large enough for the table against the same vertices 7 at a time (too
/// few for it: the per-vertex dots), bit for bit, every backend, serial and split; and
/// against the f64 Kavan blend.
#[test]
fn sign_table_bit_halves_and_late_pivots() {
    let mut r = Rng(3131);
    let pal = spread_signed_palette(&mut r);
    let edge = [0u16, 30, 31, 32, 33, 62, 63];
    let n = 16000;
    let pos: Vec<Vec3> = (0..n).map(|_| v3(&mut r, 2.0)).collect();
    for (case, k) in [2usize, 4, 8].into_iter().enumerate() {
        let mut jj = vec![[0u16; 8]; n];
        let mut ww = vec![[0f32; 8]; n];
        for i in 0..n {
            // The pivot: slot `p` (every slot before it weight +0 or -0).
            let p = below(&mut r, k);
            for s in 0..8 {
                jj[i][s] = edge[below(&mut r, edge.len())];
                ww[i][s] = if s >= k {
                    0.0
                } else if s < p {
                    if r.next_u64().is_multiple_of(2) {
                        -0.0
                    } else {
                        0.0
                    }
                } else if s > p && r.next_u64().is_multiple_of(4) {
                    // Zero weights after the pivot too (aligned like any other).
                    -0.0
                } else {
                    r.range(0.05, 1.0) as f32
                };
            }
        }
        let u16_idx = case % 2 == 1;
        let whole = skin(&pos, &jj, &ww, k, u16_idx, false);
        assert_eq!(whole.influences(), k);
        for be in Backend::available() {
            for e in [Engine::new().serial(), Engine::new().parallel()] {
                let e = e.with_backend(be).unwrap();
                let got = run(&e, &whole, None, Some(&pal));
                let p = seven_at_a_time(&e, &pal, (&pos, &jj, &ww), k, u16_idx);
                assert!(
                    got == p,
                    "{be} k {k}: the whole call and the 7-vertex calls differ"
                );
                for i in (0..n).step_by(5) {
                    let j: Vec<usize> = jj[i][..k].iter().map(|&x| usize::from(x)).collect();
                    let want = kavan(pal.dual_quats(), &j, &ww[i][..k], pos[i]);
                    let got = position(&got, i);
                    assert!(
                        (got - want).abs().max_element() < 5e-5,
                        "{be} k {k} vertex {i}: {got} vs {want}"
                    );
                }
            }
        }
    }
}
