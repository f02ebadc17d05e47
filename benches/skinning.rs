//! Skinning benches: workloads `lbs` and `dqs` (4 influences, position + normal, 64 joints),
//! each backend serial and parallel, against the glam AoS loops a game programmer writes (an
//! `Affine3A` palette for LBS; a `(Quat, Quat)` palette with `if dot < 0` for DQS).
//!
//! ```text
//! cargo bench --bench skinning                 # criterion: skin/{lbs,dqs}/BACKEND-MODE/N
//! cargo bench --bench skinning -- --ratios     # same-run ratios: medians of interleaved
//!                                              # rounds at 1e4, 1e6, 1e7 vertices, sign-flip
//!                                              # patterns, denormals flushed or not
//! ```

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput};
use dualquat::glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A, Vec4};
use dualquat::skinning::{DqPalette, MatrixPalette, Skin};
use dualquat::{Backend, DualQuat, Engine, Points};
use rayon::prelude::*;

const JOINTS: usize = 64;

/// The seeded SplitMix64 the tests share (`tests/rng`); this file adds its samplers.
#[allow(dead_code)]
#[path = "../tests/rng/mod.rs"]
mod rng;
use rng::Rng;

impl Rng {
    fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn signed(&mut self) -> f32 {
        self.unit() * 2.0 - 1.0
    }
    fn vec3(&mut self, s: f32) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed()) * s
    }
}

/// Which influences get a real part on the other hemisphere from the pivot's.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Flips {
    None,
    Random,
    All,
}

/// The game programmer's vertex.
#[derive(Clone, Copy)]
struct Vertex {
    pos: Vec3,
    nrm: Vec3,
    joints: [u8; 4],
    weights: [f32; 4],
}

struct Data {
    verts: Vec<Vertex>,
    skin: Skin,
    mats: Vec<Affine3A>,
    lbs: MatrixPalette,
    dqs: DqPalette,
    qq: Vec<(Quat, Quat)>,
}

/// `n` vertices with 4 influences. Joints 0..32 are rotations with `w > 0` within 60° of each
/// other; joints 32..64 are the same motions as dual quaternions of the other sign (so the
/// skinned results do not depend on the pattern, only the sign flips do). Such a palette is
/// coherent (`DqPalette::is_coherent`: DQS blends without per-vertex sign alignment). With
/// `wide`, the rotations take any angle up to ±3 rad instead: not coherent, so DQS aligns
/// every influence to its vertex's pivot (the general kernel).
fn data_wide(n: usize, flips: Flips, denormal: bool, wide: bool) -> Data {
    let mut r = Rng(42);
    let amp = if wide { 3.0 } else { 0.5 };
    let half: Vec<(Quat, Vec3)> = (0..JOINTS / 2)
        .map(|_| {
            let axis = r.vec3(1.0).normalize_or(Vec3::X);
            (Quat::from_axis_angle(axis, amp * r.signed()), r.vec3(2.0))
        })
        .collect();
    let mut dqs = Vec::new();
    let mut mats = Vec::new();
    for s in [1.0f32, -1.0] {
        for &(q, t) in &half {
            let d = DualQuat::from_rotation_translation(q, t);
            dqs.push(if s > 0.0 { d } else { -d });
            mats.push(Affine3A::from_rotation_translation(q, t));
        }
    }
    let mut verts = Vec::with_capacity(n);
    for _ in 0..n {
        let mut j = [0u8; 4];
        for (s, j) in j.iter_mut().enumerate() {
            let base = (r.next_u64() % 32) as u8;
            let other = match flips {
                Flips::None => false,
                Flips::All => s > 0,
                Flips::Random => r.next_u64() & 1 == 1,
            };
            *j = base + if other { 32 } else { 0 };
        }
        let mut w = [r.unit() + 0.1, r.unit(), r.unit(), r.unit()];
        if denormal {
            w[3] = 1e-40; // a denormal weight in the last slot
        }
        let sum: f32 = w.iter().sum();
        let w = w.map(|x| x / sum);
        let w = if denormal {
            [w[0], w[1], w[2], 1e-40]
        } else {
            w
        };
        verts.push(Vertex {
            pos: r.vec3(1.0),
            nrm: r.vec3(1.0).normalize_or(Vec3::Y),
            joints: j,
            weights: w,
        });
    }
    let pos: Vec<Vec3> = verts.iter().map(|v| v.pos).collect();
    let nrm: Vec<Vec3> = verts.iter().map(|v| v.nrm).collect();
    let jj: Vec<[u8; 4]> = verts.iter().map(|v| v.joints).collect();
    let ww: Vec<[f32; 4]> = verts.iter().map(|v| v.weights).collect();
    let skin = Skin::builder(&pos)
        .normals(&nrm)
        .joints_u8(&jj)
        .weights_f32(&ww)
        .build(JOINTS)
        .expect("skin");
    let qq = dqs.iter().map(|d| (d.real, d.dual)).collect();
    Data {
        verts,
        skin,
        lbs: MatrixPalette::from_affines(&mats),
        dqs: DqPalette::from_dual_quats(&dqs).expect("unit"),
        mats,
        qq,
    }
}

/// The LBS a game programmer writes with glam: blend the matrices, transform.
#[inline(never)]
fn glam_lbs(pal: &[Affine3A], verts: &[Vertex], out: &mut [(Vec3, Vec3)]) {
    for (v, o) in verts.iter().zip(out) {
        let mut m = Mat3A::ZERO;
        let mut t = Vec3A::ZERO;
        for k in 0..4 {
            let a = &pal[v.joints[k] as usize];
            let w = v.weights[k];
            m += a.matrix3 * w;
            t += a.translation * w;
        }
        *o = (
            Vec3::from(m * Vec3A::from(v.pos) + t),
            Vec3::from(m * Vec3A::from(v.nrm)),
        );
    }
}

/// The DQS a game programmer writes with glam: `if dot < 0` sign flips.
#[inline(never)]
fn glam_dqs(pal: &[(Quat, Quat)], verts: &[Vertex], out: &mut [(Vec3, Vec3)]) {
    for (v, o) in verts.iter().zip(out) {
        let pivot = pal[v.joints[0] as usize].0;
        let mut br = Vec4::ZERO;
        let mut bd = Vec4::ZERO;
        for k in 0..4 {
            let (r, d) = pal[v.joints[k] as usize];
            let mut w = v.weights[k];
            if r.dot(pivot) < 0.0 {
                w = -w;
            }
            br += Vec4::from(r) * w;
            bd += Vec4::from(d) * w;
        }
        let inv = 1.0 / br.length();
        let r = Quat::from_vec4(br * inv);
        let d = bd * inv;
        let rv = Vec3::new(r.x, r.y, r.z);
        let dv = Vec3::new(d.x, d.y, d.z);
        let t = 2.0 * (r.w * dv - d.w * rv + rv.cross(dv));
        *o = (r * v.pos + t, r * v.nrm);
    }
}

fn par_glam<F: Fn(&[Vertex], &mut [(Vec3, Vec3)]) + Sync>(
    f: F,
    verts: &[Vertex],
    out: &mut [(Vec3, Vec3)],
) {
    verts
        .par_chunks(16 * 1024)
        .zip(out.par_chunks_mut(16 * 1024))
        .for_each(|(v, o)| f(v, o));
}

struct Outs {
    p: Points,
    n: Points,
    aos: Vec<(Vec3, Vec3)>,
}

fn engines() -> Vec<(String, Engine)> {
    let mut v = Vec::new();
    for b in Backend::available()
        .into_iter()
        .filter(|b| *b != Backend::Reference)
    {
        let e = Engine::new().with_backend(b).expect("available");
        v.push((format!("{b}-serial"), e.serial()));
        v.push((format!("{b}-parallel"), e.parallel()));
    }
    v
}

fn criterion_benches(c: &mut Criterion) {
    for n in [10_000usize, 1_000_000] {
        let d = data(n, Flips::Random, false);
        let mut o = Outs {
            p: Points::zeros(n),
            n: Points::zeros(n),
            aos: vec![(Vec3::ZERO, Vec3::ZERO); n],
        };
        for method in ["lbs", "dqs"] {
            let mut g = c.benchmark_group(format!("skin/{method}"));
            g.throughput(Throughput::Elements(n as u64));
            g.sample_size(if n > 100_000 { 10 } else { 30 });
            g.measurement_time(Duration::from_secs(2));
            g.warm_up_time(Duration::from_millis(500));
            for (name, e) in engines() {
                g.bench_function(BenchmarkId::new(name, n), |b| {
                    b.iter(|| {
                        if method == "lbs" {
                            e.skin_lbs(&d.skin, &d.lbs, &mut o.p, Some(&mut o.n))
                                .unwrap();
                        } else {
                            e.skin_dqs(&d.skin, &d.dqs, &mut o.p, Some(&mut o.n))
                                .unwrap();
                        }
                        black_box(&o.p);
                    });
                });
            }
            g.bench_function(BenchmarkId::new("glam-aos-serial", n), |b| {
                b.iter(|| {
                    if method == "lbs" {
                        glam_lbs(&d.mats, &d.verts, &mut o.aos);
                    } else {
                        glam_dqs(&d.qq, &d.verts, &mut o.aos);
                    }
                    black_box(&o.aos);
                });
            });
            g.finish();
        }
    }
}

/// Rates (M vertices/s) of one variant over the rounds.
struct Series(Vec<f64>);

impl Series {
    fn median(&self) -> f64 {
        let mut v = self.0.clone();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
    fn spread(&self) -> (f64, f64) {
        let lo = self.0.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self.0.iter().copied().fold(0.0, f64::max);
        (lo, hi)
    }
}

/// A named call to time.
type Variant<'a> = (String, Box<dyn FnMut() + 'a>);

/// Runs every variant once per round, rounds interleaved, and returns each one's rates.
fn rounds(n: usize, rounds: usize, variants: &mut [Variant<'_>]) -> Vec<Series> {
    let reps = (2_000_000 / n).max(1);
    let mut out: Vec<Series> = variants.iter().map(|_| Series(Vec::new())).collect();
    for (_, f) in variants.iter_mut() {
        f(); // warm up: page in the outputs
    }
    for _ in 0..rounds {
        for (k, (_, f)) in variants.iter_mut().enumerate() {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            let s = t.elapsed().as_secs_f64();
            out[k].0.push((n * reps) as f64 / s / 1e6);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    out
}

fn report(title: &str, names: &[String], s: &[Series], base: &[(&str, usize)]) {
    println!("\n{title}\n");
    println!("| variant | M vtx/s (median) | spread (min-max) | vs glam loop |");
    println!("|---|---|---|---|");
    for (name, ser) in names.iter().zip(s) {
        let (lo, hi) = ser.spread();
        let b = base
            .iter()
            .find(|(m, _)| name.starts_with(m))
            .map(|&(_, k)| s[k].median());
        let ratio = b.map_or("".into(), |b| format!("{:.2}x", ser.median() / b));
        println!(
            "| {name} | {:.0} | {lo:.0}-{hi:.0} | {ratio} |",
            ser.median()
        );
    }
}

#[allow(deprecated)] // _mm_getcsr / _mm_setcsr: the only way to set FTZ/DAZ on stable
fn set_ftz_daz(on: bool) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: MXCSR bits 15 (FTZ) and 6 (DAZ) only change how this thread rounds denormals.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        let c = _mm_getcsr();
        _mm_setcsr(if on { c | 0x8040 } else { c & !0x8040 });
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = on;
}

/// [`data_wide`] with the coherent palette.
fn data(n: usize, flips: Flips, denormal: bool) -> Data {
    data_wide(n, flips, denormal, false)
}

fn ratios() {
    let quick = std::env::args().any(|a| a == "--quick");
    let sizes: &[usize] = if quick {
        &[10_000]
    } else {
        &[10_000, 1_000_000, 10_000_000]
    };
    let nrounds = if quick { 3 } else { 7 };
    println!("skinning, same-run ratios: {nrounds} interleaved rounds, median and spread; 4 influences (u8 indices, f32 weights), position + normal, {JOINTS} joints, random sign flips");
    for &n in sizes {
        let d = data(n, Flips::Random, false);
        let dw = data_wide(n, Flips::Random, false, true);
        let dw = &dw;
        let o = std::cell::RefCell::new(Outs {
            p: Points::zeros(n),
            n: Points::zeros(n),
            aos: vec![(Vec3::ZERO, Vec3::ZERO); n],
        });
        let mut v: Vec<Variant<'_>> = Vec::new();
        let (d, o) = (&d, &o);
        v.push((
            "lbs glam-aos-serial".into(),
            Box::new(move || {
                let mut o = o.borrow_mut();
                glam_lbs(&d.mats, &d.verts, &mut o.aos);
            }),
        ));
        v.push((
            "lbs glam-aos-parallel".into(),
            Box::new(move || {
                let mut o = o.borrow_mut();
                par_glam(|v, x| glam_lbs(&d.mats, v, x), &d.verts, &mut o.aos);
            }),
        ));
        v.push((
            "dqs glam-aos-serial".into(),
            Box::new(move || {
                let mut o = o.borrow_mut();
                glam_dqs(&d.qq, &d.verts, &mut o.aos);
            }),
        ));
        v.push((
            "dqs glam-aos-parallel".into(),
            Box::new(move || {
                let mut o = o.borrow_mut();
                par_glam(|v, x| glam_dqs(&d.qq, v, x), &d.verts, &mut o.aos);
            }),
        ));
        for (name, e) in engines() {
            v.push((
                format!("lbs {name}"),
                Box::new(move || {
                    let mut o = o.borrow_mut();
                    let o = &mut *o;
                    e.skin_lbs(&d.skin, &d.lbs, &mut o.p, Some(&mut o.n))
                        .unwrap();
                }),
            ));
            v.push((
                format!("dqs {name}"),
                Box::new(move || {
                    let mut o = o.borrow_mut();
                    let o = &mut *o;
                    e.skin_dqs(&d.skin, &d.dqs, &mut o.p, Some(&mut o.n))
                        .unwrap();
                }),
            ));
        }
        // The general DQS kernel (a palette that is not coherent: per-vertex sign alignment),
        // for the detected backend.
        for (name, e) in [
            ("serial", Engine::new().serial()),
            ("parallel", Engine::new().parallel()),
        ] {
            v.push((
                format!("dqs {}-{name}, wide palette (not coherent)", e.backend()),
                Box::new(move || {
                    let mut o = o.borrow_mut();
                    let o = &mut *o;
                    e.skin_dqs(&dw.skin, &dw.dqs, &mut o.p, Some(&mut o.n))
                        .unwrap();
                }),
            ));
        }
        let names: Vec<String> = v.iter().map(|x| x.0.clone()).collect();
        let s = rounds(n, nrounds, &mut v);
        report(&format!("N = {n}"), &names, &s, &[("lbs", 0), ("dqs", 2)]);
    }
    // Sign-flip patterns and denormals, one thread, L2-sized.
    let n = 20_000;
    let e = Engine::new().serial();
    let mut names = Vec::new();
    let mut v: Vec<Variant<'static>> = Vec::new();
    for (flips, den, wide) in [
        (Flips::None, false, false),
        (Flips::Random, false, false),
        (Flips::All, false, false),
        (Flips::Random, true, false),
        (Flips::None, false, true),
        (Flips::Random, false, true),
        (Flips::All, false, true),
    ] {
        let d = data_wide(n, flips, den, wide);
        assert_eq!(d.dqs.is_coherent(), !wide);
        let mut p = Points::zeros(n);
        let mut nn = Points::zeros(n);
        let mut aos = vec![(Vec3::ZERO, Vec3::ZERO); n];
        let name = format!(
            "{flips:?} flips{}{}",
            if den { ", denormal weights" } else { "" },
            if wide { ", wide (not coherent)" } else { "" }
        );
        names.push(format!("dqs {} {name}", e.backend()));
        names.push(format!("lbs {} {name}", e.backend()));
        names.push(format!("dqs glam-aos {name}"));
        let d = std::rc::Rc::new(d);
        let d2 = d.clone();
        let d3 = d.clone();
        let mut p2 = Points::zeros(n);
        let mut n2 = Points::zeros(n);
        v.push((
            String::new(),
            Box::new(move || e.skin_dqs(&d.skin, &d.dqs, &mut p, Some(&mut nn)).unwrap()),
        ));
        v.push((
            String::new(),
            Box::new(move || {
                e.skin_lbs(&d2.skin, &d2.lbs, &mut p2, Some(&mut n2))
                    .unwrap()
            }),
        ));
        v.push((
            String::new(),
            Box::new(move || glam_dqs(&d3.qq, &d3.verts, &mut aos)),
        ));
    }
    for ftz in [false, true] {
        set_ftz_daz(ftz);
        let s = rounds(n, nrounds, &mut v);
        report(
            &format!(
                "N = {n}, one thread, FTZ/DAZ {}",
                if ftz { "on" } else { "off" }
            ),
            &names,
            &s,
            &[],
        );
    }
    set_ftz_daz(false);
}

/// `--one METHOD VARIANT N REPS`: one variant only (for `perf stat`), e.g.
/// `--one lbs avx512-serial 10000 2000` or `--one dqs glam 10000 500`.
fn one(a: &[String]) {
    let (method, variant) = (a[0].as_str(), a[1].as_str());
    let n: usize = a[2].parse().expect("N");
    let reps: usize = a[3].parse().expect("REPS");
    let d = data(n, Flips::Random, false);
    let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
    let mut aos = vec![(Vec3::ZERO, Vec3::ZERO); n];
    let e = engines()
        .into_iter()
        .find(|(name, _)| name == variant)
        .map(|x| x.1);
    let t = Instant::now();
    for _ in 0..reps {
        match (method, &e) {
            ("lbs", Some(e)) => e.skin_lbs(&d.skin, &d.lbs, &mut p, Some(&mut nn)).unwrap(),
            ("dqs", Some(e)) => e.skin_dqs(&d.skin, &d.dqs, &mut p, Some(&mut nn)).unwrap(),
            ("lbs", None) => glam_lbs(&d.mats, &d.verts, &mut aos),
            _ => glam_dqs(&d.qq, &d.verts, &mut aos),
        }
        black_box((&p, &aos));
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{method} {variant} N={n}: {:.1} M vtx/s wall",
        (n * reps) as f64 / s / 1e6
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args.iter().position(|a| a == "--one") {
        one(&args[k + 1..]);
        return;
    }
    if std::env::args().any(|a| a == "--ratios") {
        ratios();
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    criterion_benches(&mut c);
    c.final_summary();
}
