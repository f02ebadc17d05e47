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
                    let mut got_buf = buf.clone();
                    let got = if dqs {
                        e.skin_dqs_interleaved(&mut got_buf, &LAYOUT, n, &dp)
                    } else {
                        e.skin_lbs_interleaved(&mut got_buf, &LAYOUT, n, &lp)
                    };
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
