//! Criterion benches of the batch engine, grouped `workload / backend-mode / N`, with peers.
//!
//! ```text
//! cargo bench --bench throughput                      # everything (a few minutes)
//! cargo bench --bench throughput -- points_out/       # one workload
//! cargo bench --bench throughput -- 'avx512-serial/100000'
//! ```
//!
//! Throughput is `Elements` (points or dual quaternions per second). Peers: a glam
//! `Affine3A` AoS loop, nalgebra (`Isometry3 * Point3`, `UnitDualQuaternion`), ultraviolet's
//! wide SoA `Isometry3x8` / `Mat3x8`, and the scalar `DualQuat` AoS loop. For the roofline and
//! the streaming-bandwidth comparison use `cargo run --release --example throughput`, which
//! measures both in the same run.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion};
use criterion::{measurement::WallTime, SamplingMode, Throughput};
use dualquat::glam::{Affine3A, Quat, Vec3};
use dualquat::{Backend, DualQuat, DualQuats, Engine, Points};

const SIZES: [usize; 3] = [1_000, 100_000, 1_000_000];
const SCLERP_T: f32 = 0.3;

/// SplitMix64, the same generator as the throughput example.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn signed(&mut self) -> f32 {
        ((self.next_u64() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
    fn vec3(&mut self, scale: f32) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed()) * scale
    }
    fn quat(&mut self) -> Quat {
        loop {
            let q = Quat::from_xyzw(self.signed(), self.signed(), self.signed(), self.signed());
            let n = q.length_squared();
            if n > 1e-3 && n <= 1.0 {
                return q.normalize();
            }
        }
    }
    fn rigid(&mut self) -> DualQuat {
        DualQuat::from_rotation_translation(self.quat(), self.vec3(10.0))
    }
    fn points(&mut self, n: usize) -> Vec<Vec3> {
        (0..n).map(|_| self.vec3(100.0)).collect()
    }
    fn rigids(&mut self, n: usize) -> Vec<DualQuat> {
        (0..n).map(|_| self.rigid()).collect()
    }
    fn unnormalized(&mut self, n: usize) -> Vec<DualQuat> {
        (0..n)
            .map(|_| {
                let q = self.rigid();
                let s = 1.5 + self.signed();
                let noise = Quat::from_xyzw(self.signed(), self.signed(), self.signed(), 0.0);
                DualQuat::from_real_dual(q.real * s, q.dual * s + noise * 0.1)
            })
            .collect()
    }
}

/// Every available backend, serial then parallel, with its bench name.
fn engines() -> Vec<(String, Engine)> {
    let mut v = Vec::new();
    for b in Backend::ALL {
        if !b.is_available() {
            continue;
        }
        let e = || Engine::new().with_backend(b).expect("available backend");
        v.push((format!("{}-serial", b.name()), e().serial()));
        v.push((format!("{}-parallel", b.name()), e().parallel()));
    }
    v
}

fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    // Flat sampling: the same iteration count in every sample, so a slow cell (the
    // reference at 1e6) takes 10 iterations, not criterion's linear 1 + 2 + ... + 10.
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_millis(300));
    g
}

fn na_dq(q: &DualQuat) -> nalgebra::DualQuaternion<f32> {
    let (r, d) = (q.real, q.dual);
    nalgebra::DualQuaternion::from_real_and_dual(
        nalgebra::Quaternion::new(r.w, r.x, r.y, r.z),
        nalgebra::Quaternion::new(d.w, d.x, d.y, d.z),
    )
}

fn na_udq(q: &DualQuat) -> nalgebra::UnitDualQuaternion<f32> {
    nalgebra::UnitDualQuaternion::new_unchecked(na_dq(q))
}

fn na_points(p: &[Vec3]) -> Vec<nalgebra::Point3<f32>> {
    p.iter()
        .map(|p| nalgebra::Point3::new(p.x, p.y, p.z))
        .collect()
}

fn uv_points(p: &[Vec3]) -> Vec<ultraviolet::Vec3x8> {
    p.chunks(8)
        .map(|c| {
            let mut a = [ultraviolet::Vec3::zero(); 8];
            for (d, p) in a.iter_mut().zip(c) {
                *d = ultraviolet::Vec3::new(p.x, p.y, p.z);
            }
            ultraviolet::Vec3x8::from(a)
        })
        .collect()
}

/// One DQ x points: out of place, in place, vectors in place, AoS in place; with peers.
fn bench_one_dq(c: &mut Criterion) {
    let engines = engines();
    for (wname, kind) in [
        ("points_out", 0),
        ("points_in_place", 1),
        ("vectors_in_place", 2),
        ("aos_vec3s_in_place", 3),
    ] {
        let mut g = group(c, wname);
        for n in SIZES {
            let mut rng = Rng(0x5EED_0000 + n as u64);
            let q = rng.rigid();
            let aff: Affine3A = q.to_affine3();
            let pts = rng.points(n);
            let soa = Points::from_vec3s(&pts);
            g.throughput(Throughput::Elements(n as u64));
            for (name, eng) in &engines {
                let id = BenchmarkId::new(name.as_str(), n);
                match kind {
                    0 => {
                        let mut out = Points::zeros(n);
                        g.bench_function(id, |b| {
                            b.iter(|| {
                                eng.transform_points(black_box(&q), black_box(&soa), &mut out)
                                    .unwrap()
                            })
                        });
                    }
                    1 | 2 => {
                        let mut p = soa.clone();
                        g.bench_function(id, |b| {
                            b.iter(|| {
                                if kind == 1 {
                                    eng.transform_points_in_place(black_box(&q), &mut p)
                                } else {
                                    eng.transform_vectors_in_place(black_box(&q), &mut p)
                                }
                                .unwrap()
                            })
                        });
                    }
                    _ => {
                        let mut v = pts.clone();
                        g.bench_function(id, |b| {
                            b.iter(|| {
                                eng.transform_vec3s_in_place(black_box(&q), black_box(&mut v))
                                    .unwrap()
                            })
                        });
                    }
                }
            }
            // Peers.
            let mut out = pts.clone();
            g.bench_function(BenchmarkId::new("glam-affine3a-aos", n), |b| {
                b.iter(|| {
                    let a = black_box(&aff);
                    match kind {
                        0 => {
                            for (o, p) in out.iter_mut().zip(&pts) {
                                *o = a.transform_point3(*p);
                            }
                        }
                        2 => {
                            for p in out.iter_mut() {
                                *p = a.transform_vector3(*p);
                            }
                        }
                        _ => {
                            for p in out.iter_mut() {
                                *p = a.transform_point3(*p);
                            }
                        }
                    }
                    black_box(&mut out);
                })
            });
            if kind == 0 {
                let t = q.translation();
                let r = q.rotation();
                let iso = nalgebra::Isometry3::from_parts(
                    nalgebra::Translation3::new(t.x, t.y, t.z),
                    nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                        r.w, r.x, r.y, r.z,
                    )),
                );
                let src = na_points(&pts);
                let mut dst = src.clone();
                g.bench_function(BenchmarkId::new("nalgebra-isometry3", n), |b| {
                    b.iter(|| {
                        let iso = black_box(&iso);
                        for (o, p) in dst.iter_mut().zip(&src) {
                            *o = iso * p;
                        }
                        black_box(&mut dst);
                    })
                });
                bench_ultraviolet(&mut g, n, &q, &aff, &pts);
            }
        }
        g.finish();
    }
}

fn bench_ultraviolet(
    g: &mut BenchmarkGroup<'_, WallTime>,
    n: usize,
    q: &DualQuat,
    aff: &Affine3A,
    pts: &[Vec3],
) {
    use ultraviolet::{f32x8, Bivec3x8, Isometry3x8, Mat3x8, Rotor3, Rotor3x8, Vec3x8};
    let r = q.rotation();
    let t = q.translation();
    let r3 = Rotor3::from_quaternion_array([r.x, r.y, r.z, r.w]);
    let rot = Rotor3x8::new(
        f32x8::splat(r3.s),
        Bivec3x8::new(
            f32x8::splat(r3.bv.xy),
            f32x8::splat(r3.bv.xz),
            f32x8::splat(r3.bv.yz),
        ),
    );
    let tr = Vec3x8::splat(ultraviolet::Vec3::new(t.x, t.y, t.z));
    let iso = Isometry3x8::new(tr, rot);
    let m = aff.matrix3;
    let col = |c: dualquat::glam::Vec3A| Vec3x8::splat(ultraviolet::Vec3::new(c.x, c.y, c.z));
    let mat = Mat3x8::new(col(m.x_axis), col(m.y_axis), col(m.z_axis));
    let src = uv_points(pts);
    let mut dst = src.clone();
    g.bench_function(BenchmarkId::new("ultraviolet-isometry3x8", n), |b| {
        b.iter(|| {
            let iso = black_box(&iso);
            for (o, p) in dst.iter_mut().zip(&src) {
                *o = iso.transform_vec(*p);
            }
            black_box(&mut dst);
        })
    });
    g.bench_function(BenchmarkId::new("ultraviolet-mat3x8", n), |b| {
        b.iter(|| {
            let (mat, tr) = black_box((&mat, &tr));
            for (o, p) in dst.iter_mut().zip(&src) {
                *o = *mat * *p + *tr;
            }
            black_box(&mut dst);
        })
    });
}

/// One DQ per point (56 B/pt); peers: the scalar DualQuat loop and nalgebra.
fn bench_each(c: &mut Criterion) {
    let engines = engines();
    let mut g = group(c, "points_each");
    for n in SIZES {
        let mut rng = Rng(0x5EED_1000 + n as u64);
        let pts = rng.points(n);
        let dqs = rng.rigids(n);
        let soa = Points::from_vec3s(&pts);
        let qs = DualQuats::from_slice(&dqs);
        g.throughput(Throughput::Elements(n as u64));
        for (name, eng) in &engines {
            let mut out = Points::zeros(n);
            g.bench_function(BenchmarkId::new(name.as_str(), n), |b| {
                b.iter(|| {
                    eng.transform_points_each(black_box(&qs), black_box(&soa), &mut out)
                        .unwrap()
                })
            });
        }
        let mut out = pts.clone();
        g.bench_function(BenchmarkId::new("scalar-dualquat-aos", n), |b| {
            b.iter(|| {
                for ((o, q), p) in out.iter_mut().zip(&dqs).zip(&pts) {
                    *o = q.transform_point3(*p);
                }
                black_box(&mut out);
            })
        });
        let nq: Vec<_> = dqs.iter().map(na_udq).collect();
        let src = na_points(&pts);
        let mut dst = src.clone();
        g.bench_function(BenchmarkId::new("nalgebra-unitdualquaternion", n), |b| {
            b.iter(|| {
                for ((o, q), p) in dst.iter_mut().zip(&nq).zip(&src) {
                    *o = q.transform_point(p);
                }
                black_box(&mut dst);
            })
        });
    }
    g.finish();
}

/// compose, normalize, sclerp over dual-quaternion batches; peers: scalar loop, nalgebra.
fn bench_dq_batches(c: &mut Criterion) {
    let engines = engines();
    for wname in ["compose", "normalize", "sclerp"] {
        let mut g = group(c, wname);
        // ScLERP is compute-bound (the scalar algebra on every backend): two sizes suffice.
        let sizes: &[usize] = if wname == "sclerp" {
            &SIZES[..2]
        } else {
            &SIZES
        };
        for &n in sizes {
            let mut rng = Rng(0x5EED_2000 + n as u64);
            let a = if wname == "normalize" {
                rng.unnormalized(n)
            } else {
                rng.rigids(n)
            };
            let bq = rng.rigids(n);
            let sa = DualQuats::from_slice(&a);
            let sb = DualQuats::from_slice(&bq);
            g.throughput(Throughput::Elements(n as u64));
            for (name, eng) in &engines {
                let mut out = DualQuats::from_slice(&a);
                g.bench_function(BenchmarkId::new(name.as_str(), n), |b| {
                    b.iter(|| {
                        match wname {
                            "compose" => eng.compose(black_box(&sa), black_box(&sb), &mut out),
                            "normalize" => eng.normalize(black_box(&sa), &mut out),
                            _ => eng.sclerp(black_box(&sa), black_box(&sb), SCLERP_T, &mut out),
                        }
                        .unwrap()
                    })
                });
            }
            let mut out = a.clone();
            g.bench_function(BenchmarkId::new("scalar-dualquat-aos", n), |b| {
                b.iter(|| {
                    for ((o, x), y) in out.iter_mut().zip(&a).zip(&bq) {
                        *o = match wname {
                            "compose" => *x * *y,
                            "normalize" => x.normalize(),
                            _ => x.sclerp(y, SCLERP_T),
                        };
                    }
                    black_box(&mut out);
                })
            });
            if wname == "normalize" {
                let na: Vec<_> = a.iter().map(na_dq).collect();
                let mut dst = na.clone();
                g.bench_function(BenchmarkId::new("nalgebra-dualquaternion", n), |b| {
                    b.iter(|| {
                        for (o, x) in dst.iter_mut().zip(&na) {
                            *o = x.normalize();
                        }
                        black_box(&mut dst);
                    })
                });
            } else {
                let na: Vec<_> = a.iter().map(na_udq).collect();
                let nb: Vec<_> = bq.iter().map(na_udq).collect();
                let mut dst = na.clone();
                let compose = wname == "compose";
                g.bench_function(BenchmarkId::new("nalgebra-unitdualquaternion", n), |b| {
                    b.iter(|| {
                        for ((o, x), y) in dst.iter_mut().zip(&na).zip(&nb) {
                            *o = if compose {
                                x * y
                            } else {
                                // `sclerp` panics on (near-)antipodal rotations.
                                x.try_sclerp(y, SCLERP_T, 1e-6).unwrap_or(*x)
                            };
                        }
                        black_box(&mut dst);
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, bench_one_dq, bench_each, bench_dq_batches);
criterion_main!(benches);
