//! The georeferenced f64 entry points of the engine (`src/geo.rs`), on their own: against an
//! independent f64 motion (Rodrigues' formula) at survey coordinates, lengths checked first,
//! NaN kept to its point, AoS == columns, serial == parallel.

mod cloud_common;

use cloud_common::Rigid;
use dualquat::{DDualQuat, Engine, Error};
use glam::DVec3;

/// SplitMix64 points in a 2 km box around (5e5, 5e6, 300) m: a UTM zone's magnitudes.
fn survey(n: usize) -> Vec<[f64; 3]> {
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            [
                5e5 + 2000.0 * next(),
                5e6 + 2000.0 * next(),
                300.0 + 50.0 * next(),
            ]
        })
        .collect()
}

fn columns(p: &[[f64; 3]]) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|k| p.iter().map(|v| v[k]).collect())
}

#[test]
fn native_f64_matches_the_independent_motion_at_survey_coordinates() {
    let m = Rigid::new([0.2, -1.0, 0.7], 123.0, [-4.5e5, 2.5e6, 12.25]);
    let p = survey(50_000);
    let [mut x, mut y, mut z] = columns(&p);
    Engine::new()
        .transform_dvec3_columns_in_place(&m.q, &mut x, &mut y, &mut z)
        .unwrap();
    let mut worst: f64 = 0.0;
    for (i, v) in p.iter().enumerate() {
        let e = m.point(*v);
        worst = worst
            .max((x[i] - e[0]).abs())
            .max((y[i] - e[1]).abs())
            .max((z[i] - e[2]).abs());
    }
    // A few f64 ulps of 5e6 m (an ulp is 9.3e-10 m there).
    assert!(worst < 8.0 * 5e6 * f64::EPSILON, "worst {worst} m");

    // Directions: rotation only.
    let [mut a, mut b, mut c] = columns(&p);
    Engine::new()
        .transform_dvec3_vector_columns_in_place(&m.q, &mut a, &mut b, &mut c)
        .unwrap();
    for (i, v) in p.iter().enumerate() {
        let e = m.vector(*v);
        assert!((a[i] - e[0]).abs() + (b[i] - e[1]).abs() + (c[i] - e[2]).abs() < 1e-8);
    }
}

#[test]
fn local_frame_over_the_f32_kernel_is_within_its_bound() {
    let m = Rigid::new([1.0, 1.0, 0.0], 33.0, [100.0, -50.0, 2.0]);
    let p = survey(20_000);
    let [mut x, mut y, mut z] = columns(&p);
    Engine::new()
        .transform_dvec3_columns_local_f32_in_place(&m.q, &mut x, &mut y, &mut z)
        .unwrap();
    // The box's half-diagonal is ~1415 m: DESIGN's 4 ε · r bounds every block's error.
    let bound = 4.0 * f64::from(f32::EPSILON) * 1415.0;
    for (i, v) in p.iter().enumerate() {
        let e = m.point(*v);
        let d = (x[i] - e[0])
            .abs()
            .max((y[i] - e[1]).abs())
            .max((z[i] - e[2]).abs());
        assert!(d < bound, "point {i}: {d} m");
    }
}

#[test]
fn lengths_are_checked_before_anything_is_touched() {
    let q = DDualQuat::from_translation(DVec3::X);
    let (mut x, mut y, mut z) = (vec![1.0; 3], vec![2.0; 3], vec![3.0; 2]);
    let e = Engine::new();
    for r in [
        e.transform_dvec3_columns_in_place(&q, &mut x, &mut y, &mut z),
        e.transform_dvec3_vector_columns_in_place(&q, &mut x, &mut y, &mut z),
        e.transform_dvec3_columns_local_f32_in_place(&q, &mut x, &mut y, &mut z),
    ] {
        assert_eq!(
            r,
            Err(Error::LengthMismatch {
                expected: 3,
                found: 2
            })
        );
    }
    assert_eq!((x, y, z), (vec![1.0; 3], vec![2.0; 3], vec![3.0; 2]));
}

#[test]
fn nan_stays_in_its_point_and_aos_equals_columns() {
    let m = Rigid::new([0.0, 0.0, 1.0], 90.0, [1.0, 2.0, 3.0]);
    let mut p = survey(10);
    p[4][1] = f64::NAN;
    for local in [false, true] {
        let [mut x, mut y, mut z] = columns(&p);
        let e = Engine::new();
        if local {
            e.transform_dvec3_columns_local_f32_in_place(&m.q, &mut x, &mut y, &mut z)
        } else {
            e.transform_dvec3_columns_in_place(&m.q, &mut x, &mut y, &mut z)
        }
        .unwrap();
        for i in 0..p.len() {
            let finite = x[i].is_finite() && y[i].is_finite() && z[i].is_finite();
            assert_eq!(finite, i != 4, "point {i} (local frame: {local})");
        }
        // x' = R₀₀ x + R₀₁ y + ... + t takes the NaN of y (R₀₁ = -1)
        assert!(x[4].is_nan());
    }
    let mut v: Vec<DVec3> = p.iter().map(|a| DVec3::from_array(*a)).collect();
    Engine::new()
        .transform_dvec3s_in_place(&m.q, &mut v)
        .unwrap();
    let [mut x, mut y, mut z] = columns(&p);
    Engine::new()
        .transform_dvec3_columns_in_place(&m.q, &mut x, &mut y, &mut z)
        .unwrap();
    for i in 0..p.len() {
        let c = DVec3::new(x[i], y[i], z[i]);
        assert!(
            v[i] == c || (i == 4 && v[i].x.is_nan()),
            "{i}: {:?} vs {c:?}",
            v[i]
        );
    }
}

#[test]
fn parallel_equals_serial_bit_for_bit() {
    let m = Rigid::new([3.0, -1.0, 2.0], 250.0, [7.0, 8.0, 9.0]);
    let p = survey(300_000);
    let run = |e: Engine| {
        let [mut x, mut y, mut z] = columns(&p);
        e.transform_dvec3_columns_in_place(&m.q, &mut x, &mut y, &mut z)
            .unwrap();
        [x, y, z]
    };
    let serial = run(Engine::new().serial());
    let parallel = run(Engine::new().with_parallel_threshold(std::time::Duration::ZERO));
    assert!(serial == parallel);
}
