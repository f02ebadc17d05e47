//! The batch engine against the scalar reference and against f64: every available backend,
//! every workload, the lengths of DESIGN.md's accuracy budget, serial and parallel.
#![allow(clippy::needless_range_loop)] // index loops over several parallel arrays read best

use dualquat::{validate, Backend, DDualQuat, DualQuat, DualQuats, Engine, Error, Points};
use glam::{DQuat, DVec3, Quat, Vec3};

mod rng;
use rng::Rng;

impl Rng {
    /// Uniform in [lo, hi).
    fn f64(&mut self, lo: f64, hi: f64) -> f64 {
        self.range(lo, hi)
    }
    fn vec(&mut self, s: f64) -> Vec3 {
        Vec3::new(
            self.f64(-s, s) as f32,
            self.f64(-s, s) as f32,
            self.f64(-s, s) as f32,
        )
    }
    /// A unit dual quaternion from a random isometry (rotation from a random unit quaternion,
    /// translation in [-s, s]^3), never from 8 random floats.
    fn motion(&mut self, s: f64) -> DualQuat {
        let q = loop {
            let v = glam::DVec4::new(
                self.f64(-1.0, 1.0),
                self.f64(-1.0, 1.0),
                self.f64(-1.0, 1.0),
                self.f64(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                break DQuat::from_vec4(v / l);
            }
        };
        let t = DVec3::new(self.f64(-s, s), self.f64(-s, s), self.f64(-s, s));
        DDualQuat::from_rotation_translation(q, t).as_dualquat()
    }
}

/// Lengths from DESIGN.md for a backend of `lanes` lanes.
fn lengths(lanes: usize) -> Vec<usize> {
    let l = lanes.max(1);
    let mut v = vec![0, 1, l.saturating_sub(1), l, l + 1, 3 * l + 1, 100_003];
    v.dedup();
    v
}

/// Points taken from a slice that starts at an odd offset of a bigger buffer.
fn points(rng: &mut Rng, n: usize, s: f64) -> (Vec<Vec3>, Points) {
    let buf: Vec<Vec3> = (0..n + 3).map(|_| rng.vec(s)).collect();
    let v = buf[3..].to_vec();
    let p = Points::from_vec3s(&buf[3..]);
    (v, p)
}

fn engines(b: Backend) -> (Engine, Engine) {
    let e = Engine::new().with_backend(b).expect("available");
    // threshold zero: every call of 32 elements or more goes through the parallel team
    (
        e.serial(),
        e.with_parallel_threshold(std::time::Duration::ZERO),
    )
}

fn reference() -> Engine {
    Engine::new()
        .serial()
        .with_backend(Backend::Reference)
        .unwrap()
}

/// DESIGN's point budget: 4 eps max(1, |p|, |t|).
fn point_tol(p: Vec3, t: Vec3) -> f32 {
    4.0 * f32::EPSILON * 1f32.max(p.length()).max(t.length())
}

fn f64_point(q: &DualQuat, p: Vec3) -> DVec3 {
    q.as_ddualquat().transform_point3(p.as_dvec3())
}

/// Checks `out` against the reference output `want` (DESIGN budget) and against f64 (1e-6
/// relative), point by point, printing the worst error on failure.
#[allow(clippy::too_many_arguments)]
fn check_points(
    what: &str,
    b: Backend,
    input: &[Vec3],
    t: &[Vec3],
    out: &Points,
    want: &Points,
    exact64: &dyn Fn(usize) -> DVec3,
) {
    assert_eq!(out.len(), want.len());
    let (o, w) = (out.to_vec3s(), want.to_vec3s());
    for i in 0..o.len() {
        let tol = point_tol(input[i], t[i]);
        let err = (o[i] - w[i]).abs().max_element();
        assert!(
            err <= tol,
            "{what} {b} n={} i={i}: fast {:?} reference {:?}, error {err:e} > budget {tol:e}",
            o.len(),
            o[i],
            w[i]
        );
        let e64 = (o[i].as_dvec3() - exact64(i)).abs().max_element();
        let scale = 1f64.max(input[i].length() as f64).max(t[i].length() as f64);
        assert!(
            e64 <= 1e-6 * scale,
            "{what} {b} i={i}: fast {:?} vs f64 {:?}: error {e64:e} > 1e-6 * {scale}",
            o[i],
            exact64(i)
        );
    }
}

fn bits_points(p: &Points) -> Vec<u32> {
    [p.xs(), p.ys(), p.zs()]
        .concat()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

fn bits_dqs(q: &DualQuats) -> Vec<u32> {
    (0..8)
        .flat_map(|k| q.column(k).iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn one_motion_points_out_of_place_and_in_place() {
    let mut rng = Rng(1);
    for b in Backend::available() {
        for n in lengths(b.lanes()) {
            for scale in [10.0, 1e6] {
                let q = rng.motion(scale);
                let (v, p) = points(&mut rng, n, scale);
                let t = vec![q.translation(); n];
                let mut want = Points::zeros(n);
                reference().transform_points(&q, &p, &mut want).unwrap();
                let (ser, par) = engines(b);
                let mut a = Points::zeros(n);
                ser.transform_points(&q, &p, &mut a).unwrap();
                check_points("points", b, &v, &t, &a, &want, &|i| f64_point(&q, v[i]));
                let mut c = Points::zeros(n);
                par.transform_points(&q, &p, &mut c).unwrap();
                assert_eq!(
                    bits_points(&a),
                    bits_points(&c),
                    "{b} n={n}: parallel != serial"
                );
                let mut ip = p.clone();
                ser.transform_points_in_place(&q, &mut ip).unwrap();
                check_points("in place", b, &v, &t, &ip, &want, &|i| f64_point(&q, v[i]));
                let mut ipp = p.clone();
                par.transform_points_in_place(&q, &mut ipp).unwrap();
                assert_eq!(
                    bits_points(&ip),
                    bits_points(&ipp),
                    "{b} n={n}: in place parallel"
                );
                assert_eq!(
                    bits_points(&ip),
                    bits_points(&a),
                    "{b} n={n}: in place != out of place"
                );
            }
        }
    }
}

#[test]
fn one_motion_vectors_in_place() {
    let mut rng = Rng(2);
    for b in Backend::available() {
        for n in lengths(b.lanes()) {
            let q = rng.motion(100.0);
            let (v, p) = points(&mut rng, n, 1.0);
            let mut want = p.clone();
            reference()
                .transform_vectors_in_place(&q, &mut want)
                .unwrap();
            let (ser, par) = engines(b);
            let mut a = p.clone();
            ser.transform_vectors_in_place(&q, &mut a).unwrap();
            let zero = vec![Vec3::ZERO; n];
            let d = q.as_ddualquat();
            check_points("vectors", b, &v, &zero, &a, &want, &|i| {
                d.transform_vector3(v[i].as_dvec3())
            });
            let mut c = p.clone();
            par.transform_vectors_in_place(&q, &mut c).unwrap();
            assert_eq!(
                bits_points(&a),
                bits_points(&c),
                "{b} n={n}: parallel != serial"
            );
            // Out of place: the same vectors, the same budget.
            let mut o = Points::zeros(n);
            ser.transform_vectors(&q, &p, &mut o).unwrap();
            check_points("vectors out of place", b, &v, &zero, &o, &want, &|i| {
                d.transform_vector3(v[i].as_dvec3())
            });
            let mut op = Points::zeros(n);
            par.transform_vectors(&q, &p, &mut op).unwrap();
            assert_eq!(
                bits_points(&o),
                bits_points(&op),
                "{b} n={n}: parallel != serial"
            );
        }
    }
}

#[test]
fn one_motion_per_point() {
    let mut rng = Rng(3);
    for b in Backend::available() {
        for n in lengths(b.lanes()) {
            let qs: Vec<DualQuat> = (0..n + 1).map(|_| rng.motion(50.0)).collect();
            let qs = &qs[1..];
            let dq = DualQuats::from_slice(qs);
            let (v, p) = points(&mut rng, n, 20.0);
            let t: Vec<Vec3> = qs.iter().map(|q| q.translation()).collect();
            let mut want = Points::zeros(n);
            reference()
                .transform_points_each(&dq, &p, &mut want)
                .unwrap();
            let (ser, par) = engines(b);
            let mut a = Points::zeros(n);
            ser.transform_points_each(&dq, &p, &mut a).unwrap();
            check_points("each", b, &v, &t, &a, &want, &|i| f64_point(&qs[i], v[i]));
            let mut c = Points::zeros(n);
            par.transform_points_each(&dq, &p, &mut c).unwrap();
            assert_eq!(
                bits_points(&a),
                bits_points(&c),
                "{b} n={n}: parallel != serial"
            );
        }
    }
}

/// 8-component distance and size.
fn dq_err(a: DualQuat, b: DualQuat) -> f32 {
    let (a, b): ([f32; 8], [f32; 8]) = (bytemuck::cast(a), bytemuck::cast(b));
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn dq_size(a: DualQuat) -> f32 {
    let a: [f32; 8] = bytemuck::cast(a);
    a.iter().map(|x| x.abs()).fold(1.0, f32::max)
}

fn dq_err64(a: DualQuat, b: DDualQuat) -> f64 {
    let a: [f32; 8] = bytemuck::cast(a);
    let b: [f64; 8] = bytemuck::cast(b);
    a.iter()
        .zip(&b)
        .map(|(x, y)| (*x as f64 - y).abs())
        .fold(0.0, f64::max)
}

/// A slightly non-unit dual quaternion: a motion scaled by [0.5, 2] plus a dual part off the
/// `r·d = 0` constraint.
fn sloppy(rng: &mut Rng) -> DualQuat {
    let q = rng.motion(10.0);
    let s = rng.f64(0.5, 2.0) as f32;
    DualQuat::from_real_dual(
        q.real * s,
        q.dual * s + q.real * (rng.f64(-0.1, 0.1) as f32),
    )
}

#[test]
fn batch_compose_normalize_inverse() {
    let mut rng = Rng(4);
    for b in Backend::available() {
        for n in lengths(b.lanes()) {
            let xs: Vec<DualQuat> = (0..n).map(|_| rng.motion(10.0)).collect();
            let ys: Vec<DualQuat> = (0..n).map(|_| rng.motion(10.0)).collect();
            let zs: Vec<DualQuat> = (0..n).map(|_| sloppy(&mut rng)).collect();
            let (x, y, z) = (
                DualQuats::from_slice(&xs),
                DualQuats::from_slice(&ys),
                DualQuats::from_slice(&zs),
            );
            let (ser, par) = engines(b);
            type Op = fn(&Engine, &DualQuats, &DualQuats, &mut DualQuats) -> Result<(), Error>;
            let ops: [(&str, Op, &DualQuats, f32); 3] = [
                ("compose", |e, a, b, o| e.compose(a, b, o), &x, 8.0),
                ("normalize", |e, a, _, o| e.normalize(a, o), &z, 16.0),
                ("inverse", |e, a, _, o| e.inverse(a, o), &z, 16.0),
            ];
            for (name, op, a, k) in ops {
                let mut want = DualQuats::zeros(n);
                op(&reference(), a, &y, &mut want).unwrap();
                let mut got = DualQuats::zeros(n);
                op(&ser, a, &y, &mut got).unwrap();
                let mut gp = DualQuats::zeros(n);
                op(&par, a, &y, &mut gp).unwrap();
                assert_eq!(
                    bits_dqs(&got),
                    bits_dqs(&gp),
                    "{name} {b} n={n}: parallel != serial"
                );
                for i in 0..n {
                    let (g, w) = (got.get(i).unwrap(), want.get(i).unwrap());
                    let tol = k * f32::EPSILON * dq_size(w).max(dq_size(a.get(i).unwrap()));
                    let e = dq_err(g, w);
                    assert!(
                        e <= tol,
                        "{name} {b} n={n} i={i}: {g:?} vs {w:?}: {e:e} > {tol:e}"
                    );
                    let a64 = a.get(i).unwrap().as_ddualquat();
                    let exact = match name {
                        "compose" => a64 * ys[i].as_ddualquat(),
                        "normalize" => a64.normalize(),
                        _ => a64.inverse(),
                    };
                    // Relative to the size of the terms summed: |a| |b| for a product.
                    let size = match name {
                        "compose" => dq_size(a.get(i).unwrap()) * dq_size(ys[i]),
                        _ => dq_size(w),
                    };
                    let e64 = dq_err64(g, exact);
                    assert!(
                        e64 <= 1e-6 * size as f64,
                        "{name} {b} i={i}: vs f64 {e64:e}"
                    );
                }
            }
        }
    }
}

/// Pairs for ScLERP: random, equal, opposite sign, half-turn apart, pure translation apart,
/// small angles around the series switch (φ = 0.1).
fn sclerp_pairs(rng: &mut Rng, n: usize) -> (Vec<DualQuat>, Vec<DualQuat>) {
    let (mut xs, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let a = rng.motion(5.0);
        let b = match i % 7 {
            0 => a,
            1 => -a,
            2 => {
                a * DualQuat::from_rotation_translation(
                    Quat::from_axis_angle(rng.vec(1.0).normalize(), core::f32::consts::PI),
                    rng.vec(2.0),
                )
            }
            3 => a * DualQuat::from_translation(rng.vec(3.0)),
            4 => {
                a * DualQuat::from_rotation_translation(
                    Quat::from_axis_angle(rng.vec(1.0).normalize(), rng.f64(0.0, 0.4) as f32),
                    rng.vec(0.5),
                )
            }
            _ => rng.motion(5.0),
        };
        xs.push(a);
        ys.push(b);
    }
    (xs, ys)
}

#[test]
fn batch_sclerp() {
    let mut rng = Rng(5);
    for b in Backend::available() {
        let (mut worst, mut worst64) = (0.0f32, 0.0f64);
        for n in lengths(b.lanes()) {
            let (xs, ys) = sclerp_pairs(&mut rng, n);
            let (x, y) = (DualQuats::from_slice(&xs), DualQuats::from_slice(&ys));
            let (ser, par) = engines(b);
            for t in [0.0, 0.3, 0.5, 1.0, -0.5, 2.0] {
                let mut o = DualQuats::zeros(n);
                ser.sclerp(&x, &y, t, &mut o).unwrap();
                let mut op = DualQuats::zeros(n);
                par.sclerp(&x, &y, t, &mut op).unwrap();
                assert_eq!(
                    bits_dqs(&o),
                    bits_dqs(&op),
                    "sclerp {b} n={n}: parallel != serial"
                );
                for i in 0..n {
                    let g = o.get(i).unwrap();
                    let w = xs[i].sclerp(ys[i], t);
                    if b == Backend::Reference {
                        assert_eq!(g, w);
                    }
                    let (a64, b64) = (xs[i].as_ddualquat(), ys[i].as_ddualquat());
                    if xs[i].real.dot(ys[i].real).abs() < 1e-4 {
                        // Half a turn apart: the path (about n or about -n) is decided by the
                        // sign of a rounded zero, so f32 and f64 may differ; check the result
                        // is a rigid motion and the end points.
                        assert!(g.is_normalized(), "sclerp {b} i={i} t={t}: {g:?}");
                        if t == 0.0 {
                            assert!(g.same_motion(xs[i], 1e-4), "{b} i={i}: {g:?}");
                        }
                        if t == 1.0 {
                            assert!(g.same_motion(ys[i], 1e-4), "{b} i={i}: {g:?}");
                        }
                        continue;
                    }
                    let e = dq_err(g, w);
                    worst = worst.max(e / dq_size(w));
                    let tol = 64.0 * f32::EPSILON * dq_size(w);
                    assert!(
                        e <= tol,
                        "sclerp {b} n={n} i={i} t={t}: {g:?} vs {w:?}: {e:e} > {tol:e}"
                    );
                    let e64 = dq_err64(g, a64.sclerp(b64, t as f64));
                    worst64 = worst64.max(e64 / dq_size(w) as f64);
                    assert!(
                        e64 <= 1e-5 * dq_size(w) as f64,
                        "sclerp {b} i={i} t={t}: {e64:e} from f64"
                    );
                }
            }
        }
        println!(
            "sclerp {b}: worst error {:.1} eps of the result's size from the reference, {:.1} from f64",
            worst / f32::EPSILON,
            worst64 / f32::EPSILON as f64
        );
    }
}

#[test]
fn aos_conveniences_on_offset_slices() {
    let mut rng = Rng(6);
    for b in Backend::available() {
        for n in lengths(b.lanes()).into_iter().chain([257, 1025]) {
            let q = rng.motion(10.0);
            let buf: Vec<Vec3> = (0..n + 1).map(|_| rng.vec(10.0)).collect();
            let src = &buf[1..];
            let want: Vec<Vec3> = src.iter().map(|p| q.transform_point3(*p)).collect();
            let wantv: Vec<Vec3> = src.iter().map(|p| q.transform_vector3(*p)).collect();
            let (ser, par) = engines(b);
            for e in [ser, par] {
                let mut dst = vec![Vec3::ZERO; n + 1];
                e.transform_vec3s(&q, src, &mut dst[1..]).unwrap();
                let mut ip = buf.clone();
                e.transform_vec3s_in_place(&q, &mut ip[1..]).unwrap();
                assert_eq!(ip[0], buf[0]);
                let mut iv = buf.clone();
                e.transform_vec3s_vectors_in_place(&q, &mut iv[1..])
                    .unwrap();
                let xyz: Vec<[f32; 3]> = buf.iter().map(|p| p.to_array()).collect();
                let mut xo = vec![[0.0; 3]; n + 1];
                e.transform_xyz(&q, &xyz[1..], &mut xo[1..]).unwrap();
                let mut xi = xyz.clone();
                e.transform_xyz_in_place(&q, &mut xi[1..]).unwrap();
                for i in 0..n {
                    let tol = point_tol(src[i], q.translation());
                    for (what, got, w) in [
                        ("vec3s", dst[i + 1], want[i]),
                        ("vec3s in place", ip[i + 1], want[i]),
                        ("vectors in place", iv[i + 1], wantv[i]),
                        ("xyz", Vec3::from_array(xo[i + 1]), want[i]),
                        ("xyz in place", Vec3::from_array(xi[i + 1]), want[i]),
                    ] {
                        let err = (got - w).abs().max_element();
                        assert!(
                            err <= tol,
                            "{what} {b} n={n} i={i}: {got:?} vs {w:?}: {err:e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn special_motions() {
    let mut rng = Rng(7);
    let half_turn = |axis: Vec3| Quat::from_axis_angle(axis.normalize(), core::f32::consts::PI);
    let motions = [
        DualQuat::IDENTITY,
        DualQuat::from_rotation_translation(half_turn(Vec3::X), Vec3::ZERO),
        DualQuat::from_rotation_translation(
            half_turn(Vec3::new(1.0, -2.0, 0.5)),
            Vec3::new(3.0, 0.0, -1.0),
        ),
        DualQuat::from_translation(Vec3::new(1e6, -2e6, 5e5)),
        DualQuat::from_rotation_translation(Quat::from_rotation_z(0.7), Vec3::splat(1e6)),
    ];
    for b in Backend::available() {
        let n = 3 * b.lanes() + 1;
        for q in motions {
            for s in [1.0, 1e6] {
                let (v, p) = points(&mut rng, n, s);
                let t = vec![q.translation(); n];
                let mut want = Points::zeros(n);
                reference().transform_points(&q, &p, &mut want).unwrap();
                let mut got = Points::zeros(n);
                Engine::new()
                    .with_backend(b)
                    .unwrap()
                    .transform_points(&q, &p, &mut got)
                    .unwrap();
                check_points("special", b, &v, &t, &got, &want, &|i| f64_point(&q, v[i]));
            }
        }
    }
}

#[test]
fn nan_stays_in_its_point() {
    let mut rng = Rng(8);
    for b in Backend::available() {
        for n in [b.lanes() + 1, 40_000] {
            let q = rng.motion(3.0);
            let (_, mut p) = points(&mut rng, n, 3.0);
            let bad = n / 2;
            p.set(bad, Vec3::new(f32::NAN, 1.0, 1.0));
            let e = Engine::new().with_backend(b).unwrap();
            let mut o = Points::zeros(n);
            e.transform_points(&q, &p, &mut o).unwrap();
            let mut ip = p.clone();
            e.transform_points_in_place(&q, &mut ip).unwrap();
            let mut iv = p.clone();
            e.transform_vectors_in_place(&q, &mut iv).unwrap();
            let qs = DualQuats::from_slice(&vec![q; n]);
            let mut each = Points::zeros(n);
            e.transform_points_each(&qs, &p, &mut each).unwrap();
            for (what, r) in [
                ("points", &o),
                ("in place", &ip),
                ("vectors", &iv),
                ("each", &each),
            ] {
                for (i, v) in r.to_vec3s().into_iter().enumerate() {
                    if i == bad {
                        assert!(v.is_nan(), "{what} {b}: NaN lost at {i}");
                    } else {
                        assert!(v.is_finite(), "{what} {b}: NaN leaked to {i}: {v:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn large_outputs_take_the_streaming_path() {
    // Above STREAM_MIN_BYTES per column the SIMD backends use non-temporal stores after an
    // aligning head; the result must not change.
    // 512 KiB a column (the crate-private STREAM_MIN_BYTES) and an odd tail.
    let n = (512 << 10) / 4 + 1001;
    let mut rng = Rng(9);
    let q = rng.motion(10.0);
    let (_, p) = points(&mut rng, n, 10.0);
    let mut want = Points::zeros(n);
    reference().transform_points(&q, &p, &mut want).unwrap();
    for b in Backend::available() {
        let (ser, par) = engines(b);
        let mut a = Points::zeros(n);
        ser.transform_points(&q, &p, &mut a).unwrap();
        let mut c = Points::zeros(n);
        par.transform_points(&q, &p, &mut c).unwrap();
        assert_eq!(bits_points(&a), bits_points(&c));
        let mut ip = p.clone();
        ser.transform_points_in_place(&q, &mut ip).unwrap();
        assert_eq!(
            bits_points(&a),
            bits_points(&ip),
            "{b}: streamed != cached stores"
        );
        let r = validate::points(b, &q, &p).unwrap();
        assert!(r.max_abs <= 4.0 * f32::EPSILON * 40.0, "{r}");
        assert!(r.meets_point_budget(), "{r}");
    }
}

#[test]
fn validate_reports() {
    let mut rng = Rng(10);
    let n = 1000;
    let q = rng.motion(10.0);
    let (_, p) = points(&mut rng, n, 10.0);
    let qs = DualQuats::from_slice(&(0..n).map(|_| rng.motion(10.0)).collect::<Vec<_>>());
    for b in Backend::available() {
        let tol = 4.0 * f32::EPSILON * 40.0;
        for r in [
            validate::points(b, &q, &p).unwrap(),
            validate::vectors(b, &q, &p).unwrap(),
            validate::points_each(b, &qs, &p).unwrap(),
        ] {
            assert!(r.meets_point_budget(), "{r}");
        }
        for r in [
            validate::points(b, &q, &p).unwrap(),
            validate::vectors(b, &q, &p).unwrap(),
            validate::points_each(b, &qs, &p).unwrap(),
            validate::compose(b, &qs, &qs).unwrap(),
            validate::normalize(b, &qs).unwrap(),
            validate::inverse(b, &qs).unwrap(),
            validate::sclerp(b, &qs, &qs, 0.3).unwrap(),
        ] {
            assert_eq!(r.backend, b);
            assert_eq!(r.len, n);
            assert!(r.within(tol), "{r}");
            assert!(r.max_scaled <= 32.0 * f32::EPSILON, "{r}");
            assert!(r.max_ulp < 1 << 20, "{r}");
            if b == Backend::Reference {
                assert_eq!((r.max_abs, r.max_ulp, r.worst_index), (0.0, 0, None));
            }
        }
    }
    assert_eq!(
        validate::ulp_distance(1.0, f32::from_bits(1.0f32.to_bits() + 3)),
        3
    );
    assert_eq!(validate::ulp_distance(-0.0, 0.0), 0);
    assert_eq!(validate::ulp_distance(f32::NAN, 1.0), u32::MAX);
}

#[test]
fn length_mismatches_are_errors_and_leave_outputs_alone() {
    let q = DualQuat::from_translation(Vec3::X);
    let src = Points::zeros(5);
    let mut dst = Points::from_vec3s(&[Vec3::ONE; 4]);
    let e = Engine::new();
    assert_eq!(
        e.transform_points(&q, &src, &mut dst),
        Err(Error::LengthMismatch {
            expected: 5,
            found: 4
        })
    );
    assert_eq!(dst.to_vec3s(), vec![Vec3::ONE; 4]);
    let (a, b) = (DualQuats::identity(3), DualQuats::identity(2));
    let mut o = DualQuats::zeros(3);
    assert!(matches!(
        e.compose(&a, &b, &mut o),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        e.sclerp(&a, &b, 0.5, &mut o),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        e.normalize(&a, &mut DualQuats::zeros(1)),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        e.inverse(&b, &mut o),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        e.transform_points_each(&a, &src, &mut Points::zeros(3)),
        Err(Error::LengthMismatch { .. })
    ));
    let mut out = vec![Vec3::ZERO; 2];
    assert!(matches!(
        e.transform_vec3s(&q, &[Vec3::X; 3], &mut out),
        Err(Error::LengthMismatch { .. })
    ));
    assert_eq!(out, vec![Vec3::ZERO; 2]);
    assert!(matches!(
        e.transform_xyz(&q, &[[0.0; 3]; 3], &mut [[0.0; 3]; 1]),
        Err(Error::LengthMismatch { .. })
    ));
    let msg = Error::LengthMismatch {
        expected: 5,
        found: 4,
    }
    .to_string();
    assert!(msg.contains('5') && msg.contains('4'), "{msg}");
}

#[test]
fn backend_choice_errors() {
    for b in Backend::ALL {
        assert_eq!(Engine::new().with_backend(b).is_ok(), b.is_available());
        assert_eq!(b.name().parse::<Backend>(), Ok(b));
        assert_eq!(b.to_string().to_uppercase().parse::<Backend>(), Ok(b));
        if !b.is_available() {
            let err = Engine::new().with_backend(b).unwrap_err();
            assert_eq!(err, Error::BackendUnavailable(b));
            assert!(err.to_string().contains(b.name()), "{err}");
        }
    }
    let err = "sse9".parse::<Backend>().unwrap_err();
    assert_eq!(err, Error::UnknownBackend("sse9".into()));
    assert!(
        err.to_string().contains("sse9") && err.to_string().contains("avx512"),
        "{err}"
    );
    let unavailable = Error::BackendUnavailable(Backend::Avx512).to_string();
    assert!(
        unavailable.contains("avx512") && unavailable.contains("reference"),
        "{unavailable}"
    );
    assert!(Backend::detect().is_available());
    assert!(Backend::Reference.is_available() && Backend::Portable.is_available());
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx512f") {
        assert_eq!(
            Backend::detect(),
            Backend::Avx512,
            "a default build must reach AVX-512"
        );
    }
}

#[test]
fn dualquat_backend_env_var() {
    // Only values that cannot change what other tests run on: an unknown name, and (where the
    // CPU lacks one) an unavailable backend. Engine::new() falls back to detection.
    std::env::set_var("DUALQUAT_BACKEND", "no-such-backend");
    assert!(matches!(Backend::from_env(), Err(Error::UnknownBackend(s)) if s == "no-such-backend"));
    assert!(matches!(Engine::from_env(), Err(Error::UnknownBackend(_))));
    assert!(Engine::new().backend().is_available());
    if let Some(b) = Backend::ALL.into_iter().find(|b| !b.is_available()) {
        std::env::set_var("DUALQUAT_BACKEND", b.name());
        assert_eq!(Backend::from_env(), Err(Error::BackendUnavailable(b)));
    }
    std::env::remove_var("DUALQUAT_BACKEND");
    assert_eq!(Backend::from_env(), Ok(Backend::detect()));
}

#[test]
fn points_store_round_trips() {
    let mut rng = Rng(11);
    let v: Vec<Vec3> = (0..1500).map(|_| rng.vec(5.0)).collect();
    let p = Points::from_vec3s(&v);
    assert_eq!(p.len(), 1500);
    assert!(!p.is_empty() && Points::zeros(0).is_empty());
    assert_eq!(p.to_vec3s(), v);
    assert_eq!(p.xs().len(), 1500);
    let xyz: Vec<[f32; 3]> = v.iter().map(|p| p.to_array()).collect();
    assert_eq!(Points::from_xyz(&xyz), p);
    let va: Vec<glam::Vec3A> = v.iter().map(|p| glam::Vec3A::from(*p)).collect();
    assert_eq!(Points::from_vec3as(&va), p);
    let inter: Vec<f32> = v.iter().flat_map(|p| [p.x, p.y, p.z, 7.0, 8.0]).collect();
    assert_eq!(Points::from_interleaved(&inter, 5).unwrap(), p);
    assert!(matches!(
        Points::from_interleaved(&inter, 2),
        Err(Error::BadStride { stride: 2, .. })
    ));
    assert!(matches!(
        Points::from_interleaved(&inter[1..], 5),
        Err(Error::BadStride { .. })
    ));
    let c = Points::from_columns(p.xs().to_vec(), p.ys().to_vec(), p.zs().to_vec()).unwrap();
    assert_eq!(c, p);
    assert!(matches!(
        Points::from_columns(vec![0.0; 3], vec![0.0; 2], vec![0.0; 3]),
        Err(Error::LengthMismatch { .. })
    ));
    let mut w = vec![Vec3::ZERO; 1500];
    p.write_vec3s(&mut w).unwrap();
    assert_eq!(w, v);
    assert!(p.write_vec3s(&mut w[1..]).is_err());
    assert_eq!(p.get(1500), None);
    let (x, _, _) = p.clone().into_columns();
    assert_eq!(x, p.xs());

    let qs: Vec<DualQuat> = (0..1100).map(|_| rng.motion(3.0)).collect();
    let d = DualQuats::from_slice(&qs);
    assert_eq!(d.to_vec(), qs);
    assert_eq!(d.get(1099), Some(qs[1099]));
    assert_eq!(d.get(1100), None);
    assert_eq!(DualQuats::identity(3).to_vec(), vec![DualQuat::IDENTITY; 3]);
    assert_eq!(DualQuats::zeros(2).to_vec(), vec![DualQuat::ZERO; 2]);
}

#[test]
fn nan_stays_in_its_dual_quaternion() {
    let mut rng = Rng(12);
    for b in Backend::available() {
        let n = 3 * b.lanes() + 1;
        let mut xs: Vec<DualQuat> = (0..n).map(|_| rng.motion(2.0)).collect();
        let ys: Vec<DualQuat> = (0..n).map(|_| rng.motion(2.0)).collect();
        let bad = n / 2;
        xs[bad].dual.x = f32::NAN;
        let (x, y) = (DualQuats::from_slice(&xs), DualQuats::from_slice(&ys));
        let e = Engine::new().with_backend(b).unwrap();
        let mut outs = Vec::new();
        for k in 0..4 {
            let mut o = DualQuats::zeros(n);
            match k {
                0 => e.compose(&x, &y, &mut o),
                1 => e.normalize(&x, &mut o),
                2 => e.inverse(&x, &mut o),
                _ => e.sclerp(&x, &y, 0.4, &mut o),
            }
            .unwrap();
            outs.push(o);
        }
        for (k, o) in outs.iter().enumerate() {
            for (i, q) in o.to_vec().into_iter().enumerate() {
                if i == bad {
                    assert!(q.is_nan(), "op {k} {b}: NaN lost");
                } else {
                    assert!(q.is_finite(), "op {k} {b}: NaN leaked to {i}");
                }
            }
        }
    }
}

mod properties {
    //! Property tests: a unit dual quaternion from a random isometry (axis, angle,
    //! translation), random points, random length; every backend within DESIGN's budget of
    //! the reference, and parallel bit-identical to serial.
    use super::*;
    use proptest::prelude::*;

    fn motion() -> impl Strategy<Value = DualQuat> {
        (
            prop::array::uniform3(-1.0f32..1.0),
            0.0f32..core::f32::consts::TAU,
            prop::array::uniform3(-1e3f32..1e3),
        )
            .prop_filter("axis", |(a, _, _)| Vec3::from(*a).length() > 1e-3)
            .prop_map(|(a, angle, t)| {
                DualQuat::from_rotation_translation(
                    Quat::from_axis_angle(Vec3::from(a).normalize(), angle),
                    Vec3::from(t),
                )
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn every_backend_within_budget(
            q in motion(),
            pts in prop::collection::vec(prop::array::uniform3(-1e4f32..1e4), 0..80),
        ) {
            let v: Vec<Vec3> = pts.iter().map(|p| Vec3::from(*p)).collect();
            let p = Points::from_vec3s(&v);
            let mut want = Points::zeros(v.len());
            reference().transform_points(&q, &p, &mut want).unwrap();
            for b in Backend::available() {
                let mut got = Points::zeros(v.len());
                Engine::new().with_backend(b).unwrap().transform_points(&q, &p, &mut got).unwrap();
                for (i, (g, w)) in got.to_vec3s().into_iter().zip(want.to_vec3s()).enumerate() {
                    let tol = point_tol(v[i], q.translation());
                    prop_assert!((g - w).abs().max_element() <= tol, "{} i={}: {:?} vs {:?}", b, i, g, w);
                }
                let mut aos = v.clone();
                Engine::new().with_backend(b).unwrap().transform_vec3s_in_place(&q, &mut aos).unwrap();
                for (i, (g, w)) in aos.into_iter().zip(want.to_vec3s()).enumerate() {
                    prop_assert!((g - w).abs().max_element() <= point_tol(v[i], q.translation()));
                }
            }
        }
    }
}
