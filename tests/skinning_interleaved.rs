//! The interleaved calls' validation (`skin_{lbs,dqs}_interleaved`): every vertex's joint
//! indices inside the palette, weights finite and not negative (-0 counts as 0), their sum not
//! below `f32::MIN_POSITIVE`, checked before anything is written, on every backend, at every
//! lane of a vector and in the tail, against an oracle written here one vertex at a time.

use dualquat::skinning::{DqPalette, IndexFormat, MatrixPalette, VertexLayout, WeightFormat};
use dualquat::{Backend, Engine, Error};
use glam::{Affine3A, Quat, Vec3};

/// pos 0..12, normal 12..24, joints u8 x 4 at 24, weights f32 x 4 at 28, out pos 44, out
/// normal 56 (the benchmark's 68-byte record).
const LAYOUT: VertexLayout = VertexLayout {
    stride: 68,
    position: 0,
    normal: Some(12),
    joints: 24,
    joint_format: IndexFormat::U8,
    weights: 28,
    weight_format: WeightFormat::F32,
    influences: 4,
    out_position: 44,
    out_normal: Some(56),
};

const JOINTS: usize = 24;

fn record(buf: &mut [u8], i: usize, joints: [u8; 4], w: [f32; 4]) {
    let v = &mut buf[i * 68..(i + 1) * 68];
    for c in 0..3 {
        let x = (i * 3 + c) as f32 * 0.01 - 0.5;
        v[4 * c..4 * c + 4].copy_from_slice(&x.to_le_bytes());
        v[12 + 4 * c..16 + 4 * c]
            .copy_from_slice(&(if c == 1 { 1.0f32 } else { 0.0 }).to_le_bytes());
    }
    v[24..28].copy_from_slice(&joints);
    for s in 0..4 {
        v[28 + 4 * s..32 + 4 * s].copy_from_slice(&w[s].to_le_bytes());
    }
}

/// What the documented rules say of a buffer: the first vertex (in order) that breaks one,
/// slot by slot (an index past the palette, then a weight that is negative or not finite),
/// then the sum.
fn oracle(joints: &[[u8; 4]], weights: &[[f32; 4]], palette_len: usize) -> Option<Error> {
    for (i, (j, w)) in joints.iter().zip(weights).enumerate() {
        let mut sum = 0.0f32;
        for s in 0..4 {
            if usize::from(j[s]) >= palette_len {
                return Some(Error::JointOutOfRange {
                    joint: usize::from(j[s]),
                    palette_len,
                });
            }
            let x = w[s];
            let negative = x < 0.0; // -0.0 is not below 0
            if x.is_nan() || x.is_infinite() || negative {
                return Some(Error::BadWeights {
                    vertex: i,
                    reason: "",
                });
            }
            sum += x;
        }
        if sum < f32::MIN_POSITIVE {
            return Some(Error::BadWeights {
                vertex: i,
                reason: "",
            });
        }
    }
    None
}

/// The call (DQS or LBS) on a copy of `buf` with [`LAYOUT`]: its result and the copy.
fn skin_copy(
    e: &Engine,
    buf: &[u8],
    n: usize,
    dqs: bool,
    (lp, dp): (&MatrixPalette, &DqPalette),
) -> (Result<(), Error>, Vec<u8>) {
    let mut b = buf.to_vec();
    let r = if dqs {
        e.skin_dqs_interleaved(&mut b, &LAYOUT, n, dp)
    } else {
        e.skin_lbs_interleaved(&mut b, &LAYOUT, n, lp)
    };
    (r, b)
}

fn same(got: &Result<(), Error>, want: &Option<Error>) -> bool {
    match (got, want) {
        (Ok(()), None) => true,
        (
            Err(Error::JointOutOfRange { joint, palette_len }),
            Some(Error::JointOutOfRange {
                joint: j,
                palette_len: p,
            }),
        ) => joint == j && palette_len == p,
        (Err(Error::BadWeights { vertex, .. }), Some(Error::BadWeights { vertex: v, .. })) => {
            vertex == v
        }
        _ => false,
    }
}

#[test]
fn interleaved_validation_matches_the_rules_at_every_lane() {
    let mats: Vec<Affine3A> = (0..JOINTS)
        .map(|j| {
            Affine3A::from_rotation_translation(
                Quat::from_rotation_y(0.1 * j as f32),
                Vec3::new(0.0, 0.01 * j as f32, 0.0),
            )
        })
        .collect();
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    let bad_weights = [
        -1.0f32,
        -1e-40, // a negative subnormal
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NAN,
        -f32::NAN,
        f32::from_bits(0x7f80_0001), // a signalling NaN
    ];
    let good_weights = [0.0f32, -0.0, f32::MAX, f32::MIN_POSITIVE, 1e-40, 1.0];
    for n in [1usize, 7, 8, 9, 16, 37, 300] {
        // Every case: one vertex changed at `at`, the others valid.
        let mut cases: Vec<(usize, [u8; 4], [f32; 4])> = Vec::new();
        for at in [0, n / 2, n.saturating_sub(1), 5.min(n - 1), 8.min(n - 1)] {
            for &b in &bad_weights {
                cases.push((at, [1, 2, 3, 4], [0.5, b, 0.25, 0.25]));
                cases.push((at, [1, 2, 3, 4], [b, 0.5, 0.25, 0.25]));
            }
            for &g in &good_weights {
                cases.push((at, [1, 2, 3, 4], [0.5, 0.25, 0.25, g]));
                cases.push((at, [1, 2, 3, 4], [g, 0.0, 0.0, 0.0])); // alone: the sum decides
            }
            cases.push((at, [1, 2, 3, 4], [0.0; 4]));
            cases.push((at, [1, 2, 3, 4], [-0.0; 4]));
            cases.push((at, [1, 2, 3, 4], [1e-40; 4])); // sum below MIN_POSITIVE
            cases.push((at, [1, 2, 3, JOINTS as u8], [0.25; 4]));
            cases.push((at, [255, 0, 0, 0], [0.25; 4]));
            cases.push((at, [JOINTS as u8 - 1, 0, 0, 0], [0.25; 4]));
        }
        for (at, cj, cw) in cases {
            let mut joints = vec![[0u8, 1, 2, 3]; n];
            let mut weights = vec![[0.4f32, 0.3, 0.2, 0.1]; n];
            joints[at] = cj;
            weights[at] = cw;
            let mut buf = vec![0u8; n * 68];
            for i in 0..n {
                record(&mut buf, i, joints[i], weights[i]);
            }
            let want = oracle(&joints, &weights, JOINTS);
            for b in Backend::available() {
                let e = Engine::new().serial().with_backend(b).unwrap();
                for dqs in [false, true] {
                    let (got, got_buf) = skin_copy(&e, &buf, n, dqs, (&lp, &dp));
                    assert!(
                        same(&got, &want),
                        "{b:?} n {n} vertex {at} {cj:?} {cw:?}: {got:?}, want {want:?}"
                    );
                    if got.is_err() {
                        assert_eq!(got_buf, buf, "{b:?}: written on error");
                    }
                }
            }
        }
    }
}

/// One vertex changed: its index, joints and weights.
type Change = (usize, [u8; 4], [f32; 4]);

/// Longer buffers: the first failing vertex is the error wherever it lies (in a run the
/// backend's check passes, after it, with a second failing vertex further on), shared by the
/// team or serial, and nothing is written. Weights that are all subnormal but add up to
/// `f32::MIN_POSITIVE` pass (the rules), and skin like the SoA call.
#[test]
fn interleaved_validation_long_buffers_first_error_and_subnormal_sums() {
    let mats: Vec<Affine3A> = (0..JOINTS)
        .map(|j| {
            Affine3A::from_rotation_translation(Quat::from_rotation_z(0.05 * j as f32), Vec3::X)
        })
        .collect();
    let lp = MatrixPalette::from_affines(&mats);
    let dp = DqPalette::from_affines(&mats).unwrap();
    let sub = 5e-39f32; // subnormal; four of them add up to 2e-38 >= MIN_POSITIVE
    assert!(sub < f32::MIN_POSITIVE && 4.0 * sub >= f32::MIN_POSITIVE);
    for n in [64usize, 65, 127, 128, 129, 1000, 4099] {
        let mut cases: Vec<Vec<Change>> = Vec::new();
        for at in [0, 63, 64, 65, n / 3, n - 9, n - 8, n - 1] {
            let at = at.min(n - 1);
            cases.push(vec![(at, [1, 2, 3, 4], [0.5, f32::NAN, 0.25, 0.25])]);
            cases.push(vec![(at, [1, 2, JOINTS as u8, 4], [0.25; 4])]);
            cases.push(vec![(at, [1, 2, 3, 4], [0.0; 4])]);
            cases.push(vec![(at, [1, 2, 3, 4], [1e-40; 4])]);
            // A second bad vertex later: the first is the error.
            cases.push(vec![
                (at, [1, 2, 3, 4], [-1.0, 1.0, 0.0, 0.0]),
                ((at + 70).min(n - 1), [200, 2, 3, 4], [0.25; 4]),
            ]);
            // Valid by the rules, though no weight is normal.
            cases.push(vec![(at, [1, 2, 3, 4], [sub; 4])]);
        }
        for case in cases {
            let mut joints = vec![[0u8, 1, 2, 3]; n];
            let mut weights = vec![[0.4f32, 0.3, 0.2, 0.1]; n];
            for &(at, j, w) in &case {
                joints[at] = j;
                weights[at] = w;
            }
            let mut buf = vec![0u8; n * 68];
            for i in 0..n {
                record(&mut buf, i, joints[i], weights[i]);
            }
            let want = oracle(&joints, &weights, JOINTS);
            for b in Backend::available() {
                let serial = Engine::new().serial().with_backend(b).unwrap();
                let team = serial
                    .parallel()
                    .with_parallel_threshold(std::time::Duration::ZERO);
                for e in [&serial, &team] {
                    for dqs in [false, true] {
                        let (got, got_buf) = skin_copy(e, &buf, n, dqs, (&lp, &dp));
                        assert!(
                            same(&got, &want),
                            "{b:?} n {n} {case:?}: {got:?}, want {want:?}"
                        );
                        if got.is_err() {
                            assert_eq!(got_buf, buf, "{b:?}: written on error");
                        }
                    }
                }
            }
        }
    }
}

/// A small xorshift for the layouts test.
fn next(s: &mut u64) -> u64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    *s
}

fn unit(s: &mut u64) -> f32 {
    (next(s) >> 40) as f32 / (1u64 << 24) as f32
}

/// The interleaved call gives the SoA call's bits on layouts that take each of its read and
/// write paths: the joints' word right after the normal (the benchmark's record) or after the
/// position, or apart; the skinned position and normal as 24 consecutive bytes or apart; a
/// buffer with no byte after the last vertex's last field; every backend, serial and shared
/// by the team, LBS and DQS (sign-aligned and coherent palettes).
#[test]
fn interleaved_layouts_give_the_soa_bits() {
    use dualquat::skinning::Skin;
    use dualquat::Points;
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let joints = 64;
    let spread: Vec<Affine3A> = (0..joints)
        .map(|_| {
            let axis =
                Vec3::new(unit(&mut s) - 0.5, unit(&mut s) - 0.5, unit(&mut s) + 0.1).normalize();
            Affine3A::from_rotation_translation(
                Quat::from_axis_angle(axis, 6.0 * unit(&mut s) - 3.0),
                Vec3::new(unit(&mut s), unit(&mut s), unit(&mut s)),
            )
        })
        .collect();
    let near: Vec<Affine3A> = (0..joints)
        .map(|j| {
            Affine3A::from_rotation_translation(
                Quat::from_rotation_y(0.004 * j as f32),
                Vec3::new(0.0, 0.01 * j as f32, 0.0),
            )
        })
        .collect();
    // (stride, position, normal, joints, weights, out_position, out_normal)
    let layouts: [(usize, usize, usize, usize, usize, usize, usize); 5] = [
        (68, 0, 12, 24, 28, 44, 56), // the benchmark's: joints after the normal, out 24 bytes
        (72, 0, 16, 12, 28, 44, 60), // joints after the position; outputs apart
        (80, 4, 16, 40, 48, 64, 28), // joints apart; outputs apart (after and between)
        (48, 20, 32, 44, 4, 20, 32), // in place over the bind pose, joints at the end
        (60, 0, 12, 24, 28, 0, 12),  // in place, joints after the normal
    ];
    for (stride, position, normal, jo, wo, op, on) in layouts {
        for k in 1..=4usize {
            let l = VertexLayout {
                stride,
                position,
                normal: Some(normal),
                joints: jo,
                joint_format: IndexFormat::U8,
                weights: wo,
                weight_format: WeightFormat::F32,
                influences: k,
                out_position: op,
                out_normal: Some(on),
            };
            for n in [1usize, 7, 8, 9, 15, 16, 17, 63, 64, 65, 300, 1001] {
                let pos: Vec<Vec3> = (0..n)
                    .map(|_| Vec3::new(unit(&mut s), unit(&mut s), unit(&mut s)) * 2.0 - 1.0)
                    .collect();
                let nrm: Vec<Vec3> = pos.iter().map(|p| p.normalize_or(Vec3::Y)).collect();
                let jj: Vec<[u8; 4]> = (0..n)
                    .map(|_| [0; 4].map(|_| (next(&mut s) % joints as u64) as u8))
                    .collect();
                let ww: Vec<[f32; 4]> = (0..n)
                    .map(|i| {
                        let mut w = [0; 4].map(|_| unit(&mut s) + 0.01);
                        if i % 5 == 0 {
                            w[1] = 0.0;
                        }
                        if i % 11 == 0 {
                            w[0] = 1e-40; // subnormal: stored as 0 by both calls
                        }
                        let t: f32 = w[..k].iter().sum();
                        w.map(|x| x / t)
                    })
                    .collect();
                // Fields in the layout; other bytes a pattern. The buffer ends at the last
                // vertex's last field.
                let end = [
                    position + 12,
                    normal + 12,
                    jo + k,
                    wo + 4 * k,
                    op + 12,
                    on + 12,
                ]
                .into_iter()
                .max()
                .unwrap();
                let mut buf: Vec<u8> = (0..(n - 1) * stride + end).map(|i| (i * 7) as u8).collect();
                for i in 0..n {
                    let v = &mut buf[i * stride..];
                    for c in 0..3 {
                        v[position + 4 * c..][..4].copy_from_slice(&pos[i][c].to_le_bytes());
                        v[normal + 4 * c..][..4].copy_from_slice(&nrm[i][c].to_le_bytes());
                    }
                    v[jo..jo + k].copy_from_slice(&jj[i][..k]);
                    for q in 0..k {
                        v[wo + 4 * q..][..4].copy_from_slice(&ww[i][q].to_le_bytes());
                    }
                }
                let skin = Skin::builder(&pos)
                    .normals(&nrm)
                    .joints_u8(&jj)
                    .weights_f32(&ww)
                    .influences(k)
                    .build(joints)
                    .unwrap();
                for (pi, mats) in [&spread, &near].into_iter().enumerate() {
                    let lp = MatrixPalette::from_affines(mats);
                    let dp = DqPalette::from_affines(mats).unwrap();
                    for b in Backend::available() {
                        let e = Engine::new().serial().with_backend(b).unwrap();
                        let team = e
                            .parallel()
                            .with_parallel_threshold(std::time::Duration::ZERO);
                        for dqs in [false, true] {
                            let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
                            let (mut b1, mut b2) = (buf.clone(), buf.clone());
                            if dqs {
                                e.skin_dqs(&skin, &dp, &mut p, Some(&mut nn)).unwrap();
                                e.skin_dqs_interleaved(&mut b1, &l, n, &dp).unwrap();
                                team.skin_dqs_interleaved(&mut b2, &l, n, &dp).unwrap();
                            } else {
                                e.skin_lbs(&skin, &lp, &mut p, Some(&mut nn)).unwrap();
                                e.skin_lbs_interleaved(&mut b1, &l, n, &lp).unwrap();
                                team.skin_lbs_interleaved(&mut b2, &l, n, &lp).unwrap();
                            }
                            let what = format!("{b:?} dqs {dqs} palette {pi} layout {l:?} n {n}");
                            assert_eq!(b1, b2, "{what}: team");
                            let f = |v: &[u8], o: usize, c: usize| {
                                f32::from_le_bytes(v[o + 4 * c..o + 4 * c + 4].try_into().unwrap())
                            };
                            let mut want = buf.clone();
                            for i in 0..n {
                                let (wp, wn) = (p.get(i).unwrap(), nn.get(i).unwrap());
                                for c in 0..3 {
                                    let v = &mut want[i * stride..];
                                    v[op + 4 * c..][..4].copy_from_slice(&wp[c].to_le_bytes());
                                    v[on + 4 * c..][..4].copy_from_slice(&wn[c].to_le_bytes());
                                }
                                for c in 0..3 {
                                    let (g, w) = (f(&b1[i * stride..], op, c), wp[c]);
                                    assert_eq!(g.to_bits(), w.to_bits(), "{what}: vertex {i}");
                                }
                            }
                            // Every other byte as it was.
                            assert_eq!(b1, want, "{what}");
                        }
                    }
                }
            }
        }
    }
}
