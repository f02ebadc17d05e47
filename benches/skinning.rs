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
use dualquat::glam::Vec3;
use dualquat::skinning::OutputLayout;
use dualquat::{Backend, Engine, Points};

/// The data and the glam loops live in the harness the throughput example shares (this
/// bench uses only its `skin` module; the harness allows the rest to go unused).
mod harness;
use harness::skin::{data, data_wide, glam_dqs, glam_lbs, interleaved, par_glam, Flips, JOINTS};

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

/// The vertices with 8 influences: slots 0-3 as they are, slots 4-7 on the joints 7 further
/// on (mod 32, the same half of the palette), every weight halved (the sum stays 1).
fn eight_influences(verts: &[harness::skin::Vertex]) -> dualquat::skinning::Skin {
    let pos: Vec<Vec3> = verts.iter().map(|v| v.pos).collect();
    let nrm: Vec<Vec3> = verts.iter().map(|v| v.nrm).collect();
    let j0: Vec<[u8; 4]> = verts.iter().map(|v| v.joints).collect();
    let j1: Vec<[u8; 4]> = verts
        .iter()
        .map(|v| v.joints.map(|j| (j & 32) | ((j + 7) & 31)))
        .collect();
    let w: Vec<[f32; 4]> = verts.iter().map(|v| v.weights.map(|x| 0.5 * x)).collect();
    dualquat::skinning::Skin::builder(&pos)
        .normals(&nrm)
        .joints_u8(&j0)
        .weights_f32(&w)
        .joints1_u8(&j1)
        .weights1_f32(&w)
        .influences(8)
        .build(JOINTS)
        .expect("skin")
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
        let ib = std::cell::RefCell::new(interleaved(&d.verts));
        let ib = &ib;
        // A stride-8 float vertex buffer (position, normal) for the `_into` calls.
        let vb = std::cell::RefCell::new(vec![0.0f32; 8 * n]);
        let vb = &vb;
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
        // The interleaved calls on the same vertices (one buffer, 68 bytes a vertex), for the
        // detected backend.
        for (name, e) in [
            ("serial", Engine::new().serial()),
            ("parallel", Engine::new().parallel()),
        ] {
            v.push((
                format!("lbs {}-{name}, interleaved", e.backend()),
                Box::new(move || {
                    let mut b = ib.borrow_mut();
                    let (buf, l) = &mut *b;
                    e.skin_lbs_interleaved(buf, l, n, &d.lbs).unwrap();
                }),
            ));
            v.push((
                format!("dqs {}-{name}, interleaved", e.backend()),
                Box::new(move || {
                    let mut b = ib.borrow_mut();
                    let (buf, l) = &mut *b;
                    e.skin_dqs_interleaved(buf, l, n, &d.dqs).unwrap();
                }),
            ));
        }
        // 8 influences a vertex (the same vertices, slots 4-7 on other joints, every weight
        // halved), serial: the cost of the second glTF set.
        let e = Engine::new().serial();
        let s8 = &*Box::leak(Box::new(eight_influences(&d.verts)));
        v.push((
            format!("lbs {}-serial, 8 influences", e.backend()),
            Box::new(move || {
                let mut o = o.borrow_mut();
                let o = &mut *o;
                e.skin_lbs(s8, &d.lbs, &mut o.p, Some(&mut o.n)).unwrap();
            }),
        ));
        v.push((
            format!("dqs {}-serial, 8 influences", e.backend()),
            Box::new(move || {
                let mut o = o.borrow_mut();
                let o = &mut *o;
                e.skin_dqs(s8, &d.dqs, &mut o.p, Some(&mut o.n)).unwrap();
            }),
        ));
        // Into a stride-8 float vertex buffer (position at 0, normal at 4), serial.
        let e = Engine::new().serial();
        let l8 = OutputLayout::POSITION_NORMAL_8;
        v.push((
            format!("lbs {}-serial, into stride 8", e.backend()),
            Box::new(move || {
                e.skin_lbs_into(&d.skin, &d.lbs, &mut vb.borrow_mut(), &l8)
                    .unwrap();
            }),
        ));
        v.push((
            format!("dqs {}-serial, into stride 8", e.backend()),
            Box::new(move || {
                e.skin_dqs_into(&d.skin, &d.dqs, &mut vb.borrow_mut(), &l8)
                    .unwrap();
            }),
        ));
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

/// `--one METHOD VARIANT N REPS [wide]`: one variant only (for `perf record`), e.g.
/// `--one lbs avx512-serial 10000 2000`, `--one dqs avx2-serial-interleaved 10000 500`,
/// `--one dqs avx2-serial-into8 10000 500`, `--one dqs avx2-serial 10000 500 wide` (the
/// spread palette) or `--one dqs glam 10000 500`.
fn one(a: &[String]) {
    let (method, variant) = (a[0].as_str(), a[1].as_str());
    let n: usize = a[2].parse().expect("N");
    let reps: usize = a[3].parse().expect("REPS");
    let wide = a.iter().any(|x| x == "wide");
    let d = data_wide(n, Flips::Random, false, wide);
    let (mut p, mut nn) = (Points::zeros(n), Points::zeros(n));
    let mut aos = vec![(Vec3::ZERO, Vec3::ZERO); n];
    let (mut ib, il) = interleaved(&d.verts);
    let mut vb = vec![0.0f32; 8 * n];
    let l8 = OutputLayout::POSITION_NORMAL_8;
    let e = engines()
        .into_iter()
        .find(|(name, _)| {
            name == variant
                .trim_end_matches("-interleaved")
                .trim_end_matches("-into8")
        })
        .map(|x| x.1);
    let t = Instant::now();
    for _ in 0..reps {
        match (method, &e) {
            ("lbs", Some(e)) if variant.ends_with("-interleaved") => {
                e.skin_lbs_interleaved(&mut ib, &il, n, &d.lbs).unwrap()
            }
            ("dqs", Some(e)) if variant.ends_with("-interleaved") => {
                e.skin_dqs_interleaved(&mut ib, &il, n, &d.dqs).unwrap()
            }
            ("lbs", Some(e)) if variant.ends_with("-into8") => {
                e.skin_lbs_into(&d.skin, &d.lbs, &mut vb, &l8).unwrap()
            }
            ("dqs", Some(e)) if variant.ends_with("-into8") => {
                e.skin_dqs_into(&d.skin, &d.dqs, &mut vb, &l8).unwrap()
            }
            ("lbs", Some(e)) => e.skin_lbs(&d.skin, &d.lbs, &mut p, Some(&mut nn)).unwrap(),
            ("dqs", Some(e)) => e.skin_dqs(&d.skin, &d.dqs, &mut p, Some(&mut nn)).unwrap(),
            ("lbs", None) => glam_lbs(&d.mats, &d.verts, &mut aos),
            _ => glam_dqs(&d.qq, &d.verts, &mut aos),
        }
        black_box((&p, &aos, &ib, &vb));
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{method} {variant} N={n}: {:.1} M vtx/s wall",
        (n * reps) as f64 / s / 1e6
    );
}

/// `--fox N`: the frame of N Fox instances (tests/data/Fox.glb, 1,728 vertices, 24 joints),
/// DQS with normals (from the triangles) into stride-8 float buffers, the current pipeline
/// two ways: step by step (`Model::sample_batch`, `Engine::dq_palettes_batch` (DQ palettes
/// from the local pose), `Engine::skin_dqs_batch`: three splits) and in one call
/// (`Model::frame_dqs_batch`: one split), each serial and parallel, the four frames
/// interleaved (300 µs idle after each), medians in ms. (The skinning example's
/// `--instances` prints the same with allocations.)
fn fox(n: usize) {
    use dualquat::glam::Affine3A;
    use dualquat::skinning::gltf::{FrameItem, FrameMesh, Model, SampleItem};
    use dualquat::skinning::{BatchItem, DqPalette, PaletteItem, Trs};
    let m = Model::load("tests/data/Fox.glb").expect("Fox.glb");
    let sk = m.skeleton();
    let p = m.skin().positions().to_vec3s();
    let mut nrm = vec![Vec3::ZERO; p.len()];
    for t in m.triangles() {
        let [a, b, c] = t.map(|k| p[k as usize]);
        for &k in t {
            nrm[k as usize] += (b - a).cross(c - a);
        }
    }
    let nrm: Vec<Vec3> = nrm.iter().map(|v| v.normalize_or(Vec3::Y)).collect();
    let skin = m.skin().clone().with_normals(&nrm).unwrap();
    let l8 = OutputLayout::POSITION_NORMAL_8;
    let ident = vec![Affine3A::IDENTITY; sk.palette_len()];
    struct Set {
        cur: Vec<dualquat::skinning::gltf::Cursor>,
        local: Vec<Vec<Trs>>,
        pal: Vec<DqPalette>,
        out: Vec<Vec<f32>>,
    }
    let make = || Set {
        cur: (0..n).map(|i| m.cursor(i % 3).unwrap()).collect(),
        local: vec![vec![Trs::IDENTITY; sk.len()]; n],
        pal: (0..n)
            .map(|_| DqPalette::from_affines(&ident).unwrap())
            .collect(),
        out: vec![vec![0.0f32; 8 * skin.len()]; n],
    };
    let ways = [
        ("steps, serial", Engine::new().serial(), false),
        ("steps, parallel", Engine::new(), false),
        ("one call, serial", Engine::new().serial(), true),
        ("one call, parallel", Engine::new(), true),
    ];
    let mut sets: Vec<Set> = ways.iter().map(|_| make()).collect();
    let mut ts = vec![Vec::new(); ways.len()];
    for f in 0..400 {
        let t = f as f32 / 60.0;
        let time = |i: usize| t + 0.37 * i as f32;
        for (k, (_, e, one)) in ways.iter().enumerate() {
            let s = &mut sets[k];
            let c0 = Instant::now();
            if *one {
                let mut meshes: Vec<[FrameMesh<'_>; 1]> = s
                    .out
                    .iter_mut()
                    .map(|o| {
                        [FrameMesh {
                            skin: &skin,
                            out: o,
                        }]
                    })
                    .collect();
                let mut items: Vec<FrameItem<'_, '_, DqPalette>> = s
                    .cur
                    .iter_mut()
                    .zip(s.local.iter_mut())
                    .zip(s.pal.iter_mut())
                    .zip(meshes.iter_mut())
                    .enumerate()
                    .map(|(i, (((c, l), p), ms))| FrameItem {
                        time: time(i),
                        cursor: Some(c),
                        local: l,
                        palette: p,
                        meshes: ms,
                    })
                    .collect();
                m.frame_dqs_batch(e, &mut items, &l8).unwrap();
            } else {
                let mut items: Vec<SampleItem<'_>> = s
                    .cur
                    .iter_mut()
                    .zip(s.local.iter_mut())
                    .enumerate()
                    .map(|(i, (c, l))| SampleItem {
                        time: time(i),
                        cursor: c,
                        local: l,
                    })
                    .collect();
                m.sample_batch(e, &mut items).unwrap();
                let mut items: Vec<PaletteItem<'_, DqPalette>> = s
                    .local
                    .iter()
                    .zip(s.pal.iter_mut())
                    .map(|(l, p)| PaletteItem {
                        local: l,
                        palette: p,
                    })
                    .collect();
                e.dq_palettes_batch(sk, &mut items).unwrap();
                let mut items: Vec<BatchItem<'_, DqPalette>> = s
                    .pal
                    .iter()
                    .zip(s.out.iter_mut())
                    .map(|(p, o)| BatchItem {
                        palette: p,
                        skin: &skin,
                        out: o,
                    })
                    .collect();
                e.skin_dqs_batch(&mut items, &l8).unwrap();
            }
            if f >= 20 {
                ts[k].push(c0.elapsed().as_secs_f64() * 1e3);
            }
            std::thread::sleep(Duration::from_micros(300));
        }
    }
    assert!(
        sets[1..].iter().all(|s| s.out == sets[0].out),
        "the four ways' outputs differ"
    );
    println!("{n} Fox instances, DQS with normals into stride-8 float buffers, {} backend, medians of 380 frames (four ways interleaved)\n", ways[0].1.backend());
    println!("| way | frame ms | spread (p10-p90) |");
    println!("|---|---|---|");
    let mut med = Vec::new();
    for ((name, _, _), v) in ways.iter().zip(&ts) {
        let mut v = v.clone();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
        med.push(q(0.5));
        println!("| {name} | {:.3} | {:.3}-{:.3} |", q(0.5), q(0.1), q(0.9));
    }
    println!(
        "\nparallel frame: steps {:.2}x their serial frame, one call {:.2}x its serial frame; one call parallel {:.2}x the steps parallel",
        med[0] / med[1],
        med[2] / med[3],
        med[1] / med[3]
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(k) = args.iter().position(|a| a == "--fox") {
        fox(args.get(k + 1).and_then(|s| s.parse().ok()).unwrap_or(100));
        return;
    }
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
