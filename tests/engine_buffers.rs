//! The engine over the caller's memory: three `f32` columns (in place and out of place) and
//! interleaved buffers (any offset and stride), on every backend, against an f64 computation
//! per element (`DDualQuat`, independent of the kernels) and against the reference backend;
//! bad views are errors that touch nothing; parallel output is bit-identical to serial output
//! from a plain thread, from inside a rayon pool and from several threads at once.
#![allow(clippy::needless_range_loop)]

use std::time::Duration;

use dualquat::{Backend, DDualQuat, DualQuat, Engine, Error, Points};
use glam::{DQuat, DVec3, Vec3};

mod rng;
use rng::Rng;

impl Rng {
    fn motion(&mut self) -> DualQuat {
        let axis = loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length() > 0.1 && v.length() <= 1.0 {
                break v.normalize();
            }
        };
        let q = DQuat::from_axis_angle(axis, self.range(-3.1, 3.1));
        let t = DVec3::new(
            self.range(-20.0, 20.0),
            self.range(-20.0, 20.0),
            self.range(-20.0, 20.0),
        );
        DDualQuat::from_rotation_translation(q, t).as_dualquat()
    }
    fn floats(&mut self, n: usize) -> Vec<f32> {
        (0..n).map(|_| self.range(-50.0, 50.0) as f32).collect()
    }
}

/// Lengths around every lane width, and one long enough for several parallel blocks.
const LENGTHS: [usize; 10] = [0, 1, 3, 4, 7, 15, 16, 17, 49, 70_001];

/// The strided test's lengths: every lane count's neighbours (4, 8, 16) and a long odd one.
const STRIDED_LENGTHS: [usize; 16] = [0, 1, 3, 4, 5, 7, 8, 9, 15, 16, 17, 24, 31, 33, 49, 20_001];

/// Serial and always-parallel engines of a backend.
fn engines(b: Backend) -> [Engine; 2] {
    let e = Engine::new().with_backend(b).unwrap();
    [e.serial(), e.with_parallel_threshold(Duration::ZERO)]
}

/// `q p` (or `q v` for vectors) in f64: what the f32 result must be within DESIGN's budget of.
fn exact(q: &DualQuat, p: Vec3, vector: bool) -> DVec3 {
    let q = q.as_ddualquat();
    if vector {
        q.transform_vector3(p.as_dvec3())
    } else {
        q.transform_point3(p.as_dvec3())
    }
}

/// DESIGN's budget: 4 eps max(1, |p|, |t|).
fn check(what: &str, q: &DualQuat, input: Vec3, got: Vec3, vector: bool) {
    let t = if vector {
        0.0
    } else {
        q.translation().length()
    };
    let tol = 4.0 * f64::from(f32::EPSILON) * 1f64.max(f64::from(input.length())).max(f64::from(t));
    let e = (got.as_dvec3() - exact(q, input, vector))
        .abs()
        .max_element();
    assert!(
        e <= tol,
        "{what}: {input:?} -> {got:?}, error {e:e} > {tol:e}"
    );
}

#[test]
fn columns_in_place_and_out_of_place_on_offset_slices() {
    let mut rng = Rng(11);
    for b in Backend::available() {
        for n in LENGTHS {
            let q = rng.motion();
            let src: [Vec<f32>; 3] = core::array::from_fn(|_| rng.floats(n + 5));
            let mut results: Vec<Vec<u32>> = Vec::new();
            for e in engines(b) {
                // offsets 1, 2, 3 into the caller's buffers: no column is aligned
                let (sx, sy, sz) = (&src[0][1..n + 1], &src[1][2..n + 2], &src[2][3..n + 3]);
                let (mut x, mut y, mut z) = (sx.to_vec(), sy.to_vec(), sz.to_vec());
                e.transform_xyz_columns_in_place(&q, &mut x, &mut y, &mut z)
                    .unwrap();
                let mut out: [Vec<f32>; 3] = core::array::from_fn(|_| vec![-7.0; n + 4]);
                {
                    let [ox, oy, oz] = &mut out;
                    e.transform_xyz_columns(
                        &q,
                        sx,
                        sy,
                        sz,
                        &mut ox[1..n + 1],
                        &mut oy[3..n + 3],
                        &mut oz[..n],
                    )
                    .unwrap();
                }
                assert!(out[0][0] == -7.0 && out[0][n + 1..].iter().all(|v| *v == -7.0));
                assert!(out[1][..3].iter().all(|v| *v == -7.0) && out[1][n + 3] == -7.0);
                assert!(out[2][n..].iter().all(|v| *v == -7.0));
                for i in 0..n {
                    let p = Vec3::new(sx[i], sy[i], sz[i]);
                    let a = Vec3::new(x[i], y[i], z[i]);
                    let o = Vec3::new(out[0][1 + i], out[1][3 + i], out[2][i]);
                    check(&format!("{b} in place n={n} i={i}"), &q, p, a, false);
                    assert_eq!(a, o, "{b}: in place and out of place differ at {i}");
                }
                // the same as the Points path of the same backend, bit for bit
                let mut pts = Points::from_columns(sx.to_vec(), sy.to_vec(), sz.to_vec()).unwrap();
                e.transform_points_in_place(&q, &mut pts).unwrap();
                assert_eq!(pts.xs(), &x[..]);
                assert_eq!(pts.zs(), &z[..]);
                results.push([x, y, z].concat().iter().map(|v| v.to_bits()).collect());
            }
            assert_eq!(results[0], results[1], "{b} n={n}: parallel != serial");
        }
    }
}

#[test]
fn strided_points_and_vectors() {
    let mut rng = Rng(12);
    for b in Backend::available() {
        // every stride the vector paths treat differently (3: AoS; 4 and 8: AVX-512's
        // whole-vector loads; the rest 4 floats a point), odd lengths around each lane
        // count, unaligned starts (offsets 1, 2, 17)
        for stride in 3usize..=16 {
            for offset in [0usize, 1, 2, 17] {
                for n in STRIDED_LENGTHS {
                    if n > 1000 && offset > 1 {
                        continue; // the long length once per stride is enough
                    }
                    let q = rng.motion();
                    let len = if n == 0 {
                        offset
                    } else {
                        offset + (n - 1) * stride + 3
                    };
                    // one float of slack after the view: must stay untouched
                    let orig = rng.floats(len + 1);
                    let mut results = Vec::new();
                    for e in engines(b) {
                        for vector in [false, true] {
                            let mut buf = orig.clone();
                            if vector {
                                e.transform_strided_vectors_in_place(
                                    &q, &mut buf, offset, stride, n,
                                )
                            } else {
                                e.transform_strided_in_place(&q, &mut buf, offset, stride, n)
                            }
                            .unwrap();
                            for (k, (g, o)) in buf.iter().zip(&orig).enumerate() {
                                let inside = k >= offset
                                    && (k - offset) / stride < n
                                    && (k - offset) % stride < 3;
                                if !inside {
                                    assert_eq!(
                                        g.to_bits(),
                                        o.to_bits(),
                                        "{b} stride {stride} offset {offset}: float {k} outside the view changed"
                                    );
                                }
                            }
                            for i in 0..n {
                                let at = offset + i * stride;
                                let p = Vec3::from_slice(&orig[at..at + 3]);
                                let g = Vec3::from_slice(&buf[at..at + 3]);
                                check(
                                    &format!("{b} stride {stride} offset {offset} n={n} i={i}"),
                                    &q,
                                    p,
                                    g,
                                    vector,
                                );
                            }
                            results.push(buf);
                        }
                    }
                    assert_eq!(
                        results[0], results[2],
                        "{b} stride {stride}: parallel != serial"
                    );
                    assert_eq!(results[1], results[3]);
                }
            }
        }
    }
}

#[test]
fn bad_strided_views_are_errors_and_touch_nothing() {
    let e = Engine::new();
    let q = DualQuat::from_translation(Vec3::ONE);
    let orig: Vec<f32> = (0..40).map(|i| i as f32).collect();
    let mut buf = orig.clone();
    // 40 floats: stride 4, offset 1 holds points at 1, 5, ..., 37 (ends at 40): 10 points
    assert!(e.transform_strided_in_place(&q, &mut buf, 1, 4, 10).is_ok());
    buf.clone_from(&orig);
    for (offset, stride, count) in [(1, 4, 11), (2, 4, 10), (38, 4, 1), (0, 8, 6), (40, 3, 1)] {
        let r = e.transform_strided_in_place(&q, &mut buf, offset, stride, count);
        assert!(
            matches!(r, Err(Error::OutOfBounds { len: 40, .. })),
            "({offset}, {stride}, {count}): {r:?}"
        );
        let r = e.transform_strided_vectors_in_place(&q, &mut buf, offset, stride, count);
        assert!(matches!(r, Err(Error::OutOfBounds { .. })));
        assert_eq!(buf, orig);
    }
    for stride in [0, 1, 2] {
        let r = e.transform_strided_in_place(&q, &mut buf, 0, stride, 2);
        assert!(matches!(r, Err(Error::BadStride { .. })), "{r:?}");
    }
    // a count so large that offset + (count - 1) * stride overflows
    let r = e.transform_strided_in_place(&q, &mut buf, 1, 8, usize::MAX / 4);
    assert!(matches!(r, Err(Error::OutOfBounds { .. })));
    assert_eq!(buf, orig);
    // an empty view is fine anywhere
    assert!(e
        .transform_strided_in_place(&q, &mut buf, 1000, 2, 0)
        .is_ok());
    // column length mismatches
    let (mut x, mut y, mut z) = (vec![1.0; 5], vec![2.0; 5], vec![3.0; 4]);
    assert_eq!(
        e.transform_xyz_columns_in_place(&q, &mut x, &mut y, &mut z),
        Err(Error::LengthMismatch {
            expected: 5,
            found: 4
        })
    );
    assert_eq!((x[0], y[0], z[0]), (1.0, 2.0, 3.0));
    let (mut a, mut b, mut c) = (vec![0.0; 5], vec![0.0; 5], vec![0.0; 6]);
    assert!(e
        .transform_xyz_columns(&q, &x, &y, &x, &mut a, &mut b, &mut c)
        .is_err());
    assert!(a.iter().chain(&b).chain(&c).all(|v| *v == 0.0));
}

#[test]
fn from_columns_keeps_the_callers_allocation() {
    for n in [1usize, 17, 1000, 4097] {
        let x: Vec<f32> = (0..n).map(|i| i as f32).collect();
        let (y, z) = (x.clone(), x.clone());
        let (px, cap) = (x.as_ptr(), x.capacity());
        let mut p = Points::from_columns(x, y, z).unwrap();
        assert_eq!(p.xs().as_ptr(), px, "n={n}: copied");
        Engine::new()
            .transform_points_in_place(&DualQuat::from_translation(Vec3::X), &mut p)
            .unwrap();
        assert_eq!(p.xs()[n - 1], n as f32);
        let (x, _, _) = p.into_columns();
        assert_eq!((x.as_ptr(), x.capacity(), x.len()), (px, cap, n));
    }
}

/// One big call, serial, as the bits every other way of calling must give.
fn big_case() -> (DualQuat, Vec<f32>, Vec<f32>, Vec<f32>) {
    let mut rng = Rng(13);
    let n = 300_017;
    (rng.motion(), rng.floats(n), rng.floats(n), rng.floats(n))
}

fn run(e: Engine, q: &DualQuat, x: &[f32], y: &[f32], z: &[f32]) -> Vec<u32> {
    let (mut a, mut b, mut c) = (x.to_vec(), y.to_vec(), z.to_vec());
    e.transform_xyz_columns_in_place(q, &mut a, &mut b, &mut c)
        .unwrap();
    [a, b, c].concat().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn parallel_is_bit_identical_from_any_thread() {
    let (q, x, y, z) = big_case();
    for b in Backend::available() {
        let [ser, par] = engines(b);
        let want = run(ser, &q, &x, &y, &z);
        assert_eq!(run(par, &q, &x, &y, &z), want, "{b}: plain thread");
        assert_eq!(
            run(Engine::new().with_backend(b).unwrap(), &q, &x, &y, &z),
            want
        );
        // from inside a rayon pool (the caller is a worker)
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let got = pool.install(|| run(par, &q, &x, &y, &z));
        assert_eq!(got, want, "{b}: inside a pool");
        // nested: parallel calls from inside parallel iterators
        let got: Vec<Vec<u32>> = pool.install(|| {
            use rayon::prelude::*;
            (0..4)
                .into_par_iter()
                .map(|_| run(par, &q, &x, &y, &z))
                .collect()
        });
        assert!(got.iter().all(|g| *g == want), "{b}: nested");
        // from several plain threads at once
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..4)
                .map(|_| s.spawn(|| run(par, &q, &x, &y, &z)))
                .collect();
            for h in hs {
                assert_eq!(h.join().unwrap(), want, "{b}: concurrent callers");
            }
        });
    }
}

#[test]
fn validate_shows_what_f32_costs_at_georeferenced_coordinates() {
    // UTM-sized coordinates: f32 spacing at 1e6 is 0.0625 m, so the exact motion of the f32
    // inputs rounds to within 0.03125 m per component at best; the fast path must report an
    // error of that order against f64 while agreeing with the reference to a few ULP.
    let mut rng = Rng(14);
    let pts: Vec<Vec3> = (0..5000)
        .map(|_| {
            Vec3::new(
                (5.0e5 + rng.range(0.0, 1000.0)) as f32,
                (4.9e6 + rng.range(0.0, 1000.0)) as f32,
                rng.range(0.0, 100.0) as f32,
            )
        })
        .collect();
    let p = Points::from_vec3s(&pts);
    let q = DualQuat::from_rotation_translation(
        glam::Quat::from_rotation_z(0.3),
        Vec3::new(10.0, -5.0, 1.0),
    );
    for b in Backend::available() {
        let r = dualquat::validate::points(b, &q, &p).unwrap();
        let spacing = 0.5; // f32 spacing at 4.9e6..8.4e6 (2^22..2^23): 0.5
        assert!(
            r.max_abs_exact >= 0.05 * spacing && r.max_abs_exact <= 4.0 * spacing,
            "{b}: {r}"
        );
        assert!(r.max_rel <= 4.0 * f32::EPSILON, "{b}: {r}");
        assert!(r.meets_point_budget(), "{b}: {r}");
    }
}
