//! Throughput of the batch engine against its peers and against the memory system.
//!
//! ```text
//! cargo run --release --example throughput                  # N = 1e3, 5e4, 1e5, 1e7, all workloads
//! cargo run --release --example throughput -- --quick       # smaller N, fewer reps (< 30 s)
//! cargo run --release --example throughput -- --sizes 1e3,5e4 --workload oop,inplace
//! ```
//!
//! For each workload and size it prints one table: every available backend, serial and
//! parallel, then the peers measured in the same run (a glam `Affine3A` AoS loop, nalgebra,
//! ultraviolet's wide SoA types) and a streaming copy of the same number of bytes (the
//! bandwidth the workload can at best reach). Columns: million items per second, GB/s of state
//! (bytes read + written per item, listed in the title), the percentage of the streaming copy
//! with the same thread count, the ratio against the table's baseline loop, and the max abs
//! error against the scalar reference (the algebra types, element by element).
//!
//! Each cell is the best of several timed samples after a warm-up; a sample repeats the call
//! enough times to last at least ~50 µs. Absolute numbers drift between runs on a shared
//! machine: compare rows of one run.

use std::hint::black_box;
use std::io::Write as _;
use std::time::{Duration, Instant};

use dualquat::glam::{Affine3A, Quat, Vec3};
use dualquat::{Backend, DualQuat, DualQuats, Engine, Points};

use rayon::prelude::*;

// ---------------------------------------------------------------------------------------------
// Command line
// ---------------------------------------------------------------------------------------------

struct Args {
    quick: bool,
    sizes: Vec<usize>,
    workloads: Vec<Workload>,
    /// Wall time spent sampling one cell (after its warm-up).
    budget: Duration,
    /// Samples taken at least, whatever the budget.
    min_samples: usize,
    /// Passes over every cell of a table; each cell keeps its best.
    rounds: usize,
}

fn parse_size(s: &str) -> Result<usize, String> {
    let s = s.trim();
    let v: f64 = s
        .parse()
        .map_err(|_| format!("bad size {s:?} (try 1e5 or 100000)"))?;
    if !(1.0..=1e9).contains(&v) {
        return Err(format!("size {s:?} out of range 1..=1e9"));
    }
    Ok(v as usize)
}

fn usage() -> ! {
    eprintln!(
        "usage: throughput [--quick] [--sizes 1e3,1e5,1e7] [--workload KEY,..] [--budget-ms MS]\n\
         [--rounds R]\n\
         workload keys: {}",
        Workload::ALL
            .iter()
            .map(|w| w.key())
            .collect::<Vec<_>>()
            .join(", ")
    );
    std::process::exit(2)
}

fn parse_args() -> Args {
    let mut quick = false;
    let mut sizes = None;
    let mut workloads = None;
    let mut budget_ms = None;
    let mut rounds = None;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next().unwrap_or_else(|| {
                eprintln!("{name} needs a value");
                usage()
            })
        };
        match a.as_str() {
            "--quick" => quick = true,
            "--sizes" => {
                let v = value("--sizes");
                let parsed: Result<Vec<usize>, String> = v.split(',').map(parse_size).collect();
                sizes = Some(parsed.unwrap_or_else(|e| {
                    eprintln!("{e}");
                    usage()
                }));
            }
            "--workload" | "--workloads" => {
                let v = value("--workload");
                let mut ws = Vec::new();
                for key in v.split(',') {
                    match Workload::ALL.iter().find(|w| w.key() == key.trim()) {
                        Some(w) => ws.push(*w),
                        None => {
                            eprintln!("unknown workload {key:?}");
                            usage()
                        }
                    }
                }
                workloads = Some(ws);
            }
            "--budget-ms" => {
                let v = value("--budget-ms");
                budget_ms = Some(v.parse::<u64>().unwrap_or_else(|_| usage()));
            }
            "--rounds" => {
                let v = value("--rounds");
                rounds = Some(v.parse::<usize>().unwrap_or_else(|_| usage()).max(1));
            }
            "-h" | "--help" => usage(),
            other => {
                eprintln!("unknown argument {other:?}");
                usage()
            }
        }
    }
    // 1e3: L1; 5e4 and 1e5: L2 (1.2 / 2.4 MB for 24 B/pt, L2 is 2 MiB a core here);
    // 1e7: past L2 (240 MB; this VM reports a 300 MiB L3, so DRAM only for streamed outputs).
    let default_sizes = if quick {
        vec![1_000, 50_000, 1_000_000]
    } else {
        vec![1_000, 50_000, 100_000, 10_000_000]
    };
    Args {
        quick,
        sizes: sizes.unwrap_or(default_sizes),
        workloads: workloads.unwrap_or_else(|| Workload::ALL.to_vec()),
        budget: Duration::from_millis(budget_ms.unwrap_or(if quick { 12 } else { 50 })),
        min_samples: if quick { 1 } else { 2 },
        rounds: rounds.unwrap_or(if quick { 1 } else { 2 }),
    }
}

// ---------------------------------------------------------------------------------------------
// Workloads
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Workload {
    PointsOut,
    PointsInPlace,
    VectorsInPlace,
    PointsEach,
    Compose,
    Normalize,
    Sclerp,
    AosInPlace,
}

impl Workload {
    const ALL: [Workload; 8] = [
        Workload::PointsOut,
        Workload::PointsInPlace,
        Workload::VectorsInPlace,
        Workload::PointsEach,
        Workload::Compose,
        Workload::Normalize,
        Workload::Sclerp,
        Workload::AosInPlace,
    ];

    fn key(self) -> &'static str {
        match self {
            Workload::PointsOut => "oop",
            Workload::PointsInPlace => "inplace",
            Workload::VectorsInPlace => "vectors",
            Workload::PointsEach => "each",
            Workload::Compose => "compose",
            Workload::Normalize => "normalize",
            Workload::Sclerp => "sclerp",
            Workload::AosInPlace => "aos",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Workload::PointsOut => "one DQ x points, out of place (transform_points)",
            Workload::PointsInPlace => "one DQ x points, in place (transform_points_in_place)",
            Workload::VectorsInPlace => "one DQ x vectors, in place (transform_vectors_in_place)",
            Workload::PointsEach => "one DQ per point (transform_points_each)",
            Workload::Compose => "compose a[i] * b[i] (compose)",
            Workload::Normalize => "normalize (normalize)",
            Workload::Sclerp => "ScLERP a[i] -> b[i], t = 0.3 (sclerp)",
            Workload::AosInPlace => "one DQ x AoS Vec3 points, in place (transform_vec3s_in_place)",
        }
    }

    /// State bytes read + written per item.
    fn bytes(self) -> usize {
        match self {
            // 12 B read + 12 B written per point.
            Workload::PointsOut
            | Workload::PointsInPlace
            | Workload::VectorsInPlace
            | Workload::AosInPlace => 24,
            // DQ (32 B) + point in (12 B) + point out (12 B).
            Workload::PointsEach => 56,
            // Two DQs in, one out.
            Workload::Compose | Workload::Sclerp => 96,
            // One DQ in, one out.
            Workload::Normalize => 64,
        }
    }

    fn unit(self) -> &'static str {
        match self {
            Workload::PointsOut
            | Workload::PointsInPlace
            | Workload::PointsEach
            | Workload::AosInPlace => "pts",
            Workload::VectorsInPlace => "vecs",
            Workload::Compose | Workload::Normalize | Workload::Sclerp => "DQs",
        }
    }

    /// Reads and writes the same buffer (its streaming reference is `x = -x` in place).
    fn in_place(self) -> bool {
        matches!(
            self,
            Workload::PointsInPlace | Workload::VectorsInPlace | Workload::AosInPlace
        )
    }

    /// The loop the "x base" column divides by.
    fn baseline(self) -> &'static str {
        match self {
            Workload::PointsOut | Workload::PointsInPlace | Workload::AosInPlace => {
                "glam Affine3A::transform_point3 AoS loop"
            }
            Workload::VectorsInPlace => "glam Affine3A::transform_vector3 AoS loop",
            Workload::PointsEach => "scalar DualQuat::transform_point3 AoS loop",
            Workload::Compose => "scalar DualQuat * DualQuat AoS loop",
            Workload::Normalize => "scalar DualQuat::normalize AoS loop",
            Workload::Sclerp => "scalar DualQuat::sclerp AoS loop",
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Data
// ---------------------------------------------------------------------------------------------

/// SplitMix64: small, fast, reproducible.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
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
}

fn gen_points(rng: &mut Rng, n: usize) -> Vec<Vec3> {
    (0..n).map(|_| rng.vec3(100.0)).collect()
}

fn gen_rigid(rng: &mut Rng, n: usize) -> Vec<DualQuat> {
    (0..n).map(|_| rng.rigid()).collect()
}

/// Dual quaternions off the unit manifold, for `normalize`: scaled, with r·d != 0.
fn gen_unnormalized(rng: &mut Rng, n: usize) -> Vec<DualQuat> {
    (0..n)
        .map(|_| {
            let q = rng.rigid();
            let s = 0.5 + (rng.signed() + 1.0);
            let noise = Quat::from_xyzw(rng.signed(), rng.signed(), rng.signed(), rng.signed());
            DualQuat::from_real_dual(q.real * s, q.dual * s + noise * 0.1)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Timing
// ---------------------------------------------------------------------------------------------

/// Best seconds per call of `f`: one warm-up call, then samples of `inner` calls each (enough
/// to last ~50 µs) until both `min_samples` and the time budget are reached.
/// (`main` repeats every table `rounds` times and keeps each cell's best, so a burst of load
/// from other processes on this shared machine hits one round of a cell, not all.)
fn time_best(args: &Args, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    f();
    let one = t.elapsed().as_secs_f64().max(1e-9);
    let inner = ((50e-6 / one).ceil() as usize).clamp(1, 100_000);
    // A call that alone takes half the budget is timed once more (the warm-up page-faults
    // fresh outputs, so it does not count).
    let min_samples = if one * 2.0 > args.budget.as_secs_f64() {
        1
    } else {
        args.min_samples
    };
    let start = Instant::now();
    let mut best = f64::INFINITY;
    let mut samples = 0;
    while samples < min_samples || (start.elapsed() < args.budget && samples < 1000) {
        let t = Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / inner as f64);
        samples += 1;
    }
    best
}

// ---------------------------------------------------------------------------------------------
// Streaming bandwidth: a copy of the same number of bytes (read stream + write stream)
// ---------------------------------------------------------------------------------------------

/// Streams larger than this use non-temporal stores (DESIGN: ~1 MiB per stream).
const NT_THRESHOLD_BYTES: usize = 1 << 20;

/// Copy with AVX-512 non-temporal stores (`_mm512_stream_ps`): the output bypasses the
/// caches, so the copy moves 2 bytes per byte copied (no read-for-ownership of the
/// destination).
///
/// # Safety
///
/// The CPU must support AVX-512F (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn copy_nt_avx512(src: &[f32], dst: &mut [f32]) {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_stream_ps, _mm_sfence};
    let n = src.len().min(dst.len());
    let mut i = 0;
    // Scalar head up to a 64-byte boundary of `dst` (stream stores need an aligned address).
    while i < n && !(dst[i..].as_ptr() as usize).is_multiple_of(64) {
        dst[i] = src[i];
        i += 1;
    }
    while i + 64 <= n {
        // SAFETY: `i + 64 <= n <= src.len(), dst.len()`, so the four 16-lane reads and writes
        // are in bounds; `dst + i` is 64-byte aligned (head loop above, then steps of 256 B),
        // as `_mm512_stream_ps` requires; AVX-512F is guaranteed by this function's contract.
        unsafe {
            let s = src.as_ptr().add(i);
            let d = dst.as_mut_ptr().add(i);
            let a = _mm512_loadu_ps(s);
            let b = _mm512_loadu_ps(s.add(16));
            let c = _mm512_loadu_ps(s.add(32));
            let e = _mm512_loadu_ps(s.add(48));
            _mm512_stream_ps(d, a);
            _mm512_stream_ps(d.add(16), b);
            _mm512_stream_ps(d.add(32), c);
            _mm512_stream_ps(d.add(48), e);
        }
        i += 64;
    }
    // Order the weakly-ordered stream stores before anything after the copy.
    _mm_sfence();
    dst[i..n].copy_from_slice(&src[i..n]);
}

/// The same with AVX's 32-byte `_mm256_stream_ps`, for CPUs without AVX-512.
///
/// # Safety
///
/// The CPU must support AVX (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn copy_nt_avx(src: &[f32], dst: &mut [f32]) {
    use std::arch::x86_64::{_mm256_loadu_ps, _mm256_stream_ps, _mm_sfence};
    let n = src.len().min(dst.len());
    let mut i = 0;
    while i < n && !(dst[i..].as_ptr() as usize).is_multiple_of(32) {
        dst[i] = src[i];
        i += 1;
    }
    while i + 32 <= n {
        // SAFETY: `i + 32 <= n <= src.len(), dst.len()`, so the four 8-lane reads and writes
        // are in bounds; `dst + i` is 32-byte aligned (head loop above, then steps of 128 B),
        // as `_mm256_stream_ps` requires; AVX is guaranteed by this function's contract.
        unsafe {
            let s = src.as_ptr().add(i);
            let d = dst.as_mut_ptr().add(i);
            let a = _mm256_loadu_ps(s);
            let b = _mm256_loadu_ps(s.add(8));
            let c = _mm256_loadu_ps(s.add(16));
            let e = _mm256_loadu_ps(s.add(24));
            _mm256_stream_ps(d, a);
            _mm256_stream_ps(d.add(8), b);
            _mm256_stream_ps(d.add(16), c);
            _mm256_stream_ps(d.add(24), e);
        }
        i += 32;
    }
    _mm_sfence();
    dst[i..n].copy_from_slice(&src[i..n]);
}

/// Copy `src` to `dst`: non-temporal stores past the cache when the CPU has AVX-512 or AVX,
/// a plain copy otherwise.
fn stream_copy(src: &[f32], dst: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if dst.len() * 4 > NT_THRESHOLD_BYTES {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F was detected at run time just above.
            unsafe { copy_nt_avx512(src, dst) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX was detected at run time just above.
            unsafe { copy_nt_avx(src, dst) };
            return;
        }
    }
    dst.copy_from_slice(src);
}

fn stream_copy_par(src: &[f32], dst: &mut [f32]) {
    let threads = rayon::current_num_threads().max(1);
    // Chunks of whole cache lines, one per thread.
    let chunk = src.len().div_ceil(threads).div_ceil(16) * 16;
    dst.par_chunks_mut(chunk.max(16))
        .zip(src.par_chunks(chunk.max(16)))
        .for_each(|(d, s)| stream_copy(s, d));
}

/// Read and write one buffer in place (`x = -x`: no compiler can drop it), the
/// memory traffic of an in-place transform.
fn stream_in_place(buf: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: AVX-512F was detected at run time just above.
        unsafe { negate_avx512(buf) };
        return;
    }
    for v in buf.iter_mut() {
        *v = -*v;
    }
}

/// `x = -x` with 64-byte loads and stores (a default build would use 16-byte SSE ones, which
/// cannot keep up with L1/L2 and understate the in-place bandwidth).
///
/// # Safety
///
/// The CPU must support AVX-512F (checked with `is_x86_feature_detected!` by the caller).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn negate_avx512(buf: &mut [f32]) {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_setzero_ps, _mm512_storeu_ps, _mm512_sub_ps};
    let n = buf.len();
    let zero = _mm512_setzero_ps();
    let mut i = 0;
    while i + 32 <= n {
        // SAFETY: `i + 32 <= n = buf.len()`: both 16-lane loads and stores are in bounds;
        // AVX-512F is guaranteed by this function's contract.
        unsafe {
            let p = buf.as_mut_ptr().add(i);
            let a = _mm512_loadu_ps(p);
            let b = _mm512_loadu_ps(p.add(16));
            _mm512_storeu_ps(p, _mm512_sub_ps(zero, a));
            _mm512_storeu_ps(p.add(16), _mm512_sub_ps(zero, b));
        }
        i += 32;
    }
    for v in &mut buf[i..] {
        *v = -*v;
    }
}

fn stream_in_place_par(buf: &mut [f32]) {
    let threads = rayon::current_num_threads().max(1);
    let chunk = buf.len().div_ceil(threads).div_ceil(16) * 16;
    buf.par_chunks_mut(chunk.max(16)).for_each(stream_in_place);
}

/// Streaming GB/s (1 thread, all threads) for `total_bytes` of traffic: a copy of
/// `total_bytes / 2` bytes (out of place), or `x = -x` over `total_bytes / 2` bytes (in place).
fn stream_bandwidth(args: &Args, total_bytes: usize, in_place: bool) -> (f64, f64) {
    let floats = (total_bytes / 8).max(16);
    let src: Vec<f32> = (0..floats).map(|i| i as f32).collect();
    let bytes = (floats * 8) as f64;
    if in_place {
        let mut buf = src;
        let t1 = time_best(args, || stream_in_place(black_box(&mut buf)));
        let t2 = time_best(args, || stream_in_place_par(black_box(&mut buf)));
        return (bytes / t1 / 1e9, bytes / t2 / 1e9);
    }
    let mut dst = vec![0.0f32; floats];
    let t1 = time_best(args, || stream_copy(black_box(&src), black_box(&mut dst)));
    let t2 = time_best(args, || {
        stream_copy_par(black_box(&src), black_box(&mut dst))
    });
    (bytes / t1 / 1e9, bytes / t2 / 1e9)
}

// ---------------------------------------------------------------------------------------------
// Error against the reference
// ---------------------------------------------------------------------------------------------

/// The error of one path against the reference: the max abs difference and, for point
/// workloads, the max of `|err_i| / tol_i` with DESIGN's budget
/// `tol_i = 4 f32::EPSILON max(1, |p_i|, |t_i|)` (NaN where no budget applies).
#[derive(Clone, Copy, Debug)]
struct Err2 {
    abs: f32,
    tol: f32,
}

impl Err2 {
    fn max(self, o: Err2) -> Err2 {
        Err2 {
            abs: self.abs.max(o.abs),
            tol: self.tol.max(o.tol),
        }
    }
}

fn point_err(got: impl Fn(usize) -> Vec3, b: &[Vec3], scale: &[f32]) -> Err2 {
    let mut e = Err2 { abs: 0.0, tol: 0.0 };
    for (i, r) in b.iter().enumerate() {
        let d = (got(i) - *r).abs().max_element();
        e.abs = e.abs.max(d);
        e.tol = e.tol.max(d / (4.0 * f32::EPSILON * scale[i]));
    }
    e
}

fn max_abs_vec3(a: &[Vec3], b: &[Vec3], scale: &[f32]) -> Err2 {
    point_err(|i| a[i], b, scale)
}

fn max_abs_points(p: &Points, b: &[Vec3], scale: &[f32]) -> Err2 {
    let (x, y, z) = (p.xs(), p.ys(), p.zs());
    point_err(|i| Vec3::new(x[i], y[i], z[i]), b, scale)
}

fn dq_abs(a: &DualQuat, b: &DualQuat) -> f32 {
    let r = (dualquat::glam::Vec4::from(a.real) - dualquat::glam::Vec4::from(b.real)).abs();
    let d = (dualquat::glam::Vec4::from(a.dual) - dualquat::glam::Vec4::from(b.dual)).abs();
    r.max(d).max_element()
}

fn max_abs_dqs(a: &[DualQuat], b: &[DualQuat]) -> Err2 {
    Err2 {
        abs: a
            .iter()
            .zip(b)
            .fold(0.0f32, |m, (x, y)| m.max(dq_abs(x, y))),
        tol: f32::NAN,
    }
}

fn max_abs_dq_store(a: &DualQuats, b: &[DualQuat]) -> Err2 {
    max_abs_dqs(&a.to_vec(), b)
}

// ---------------------------------------------------------------------------------------------
// Rows and tables
// ---------------------------------------------------------------------------------------------

struct Row {
    name: String,
    threads: usize,
    secs: f64,
    err: Option<Err2>,
}

fn fmt_err(e: Option<Err2>) -> (String, String) {
    match e {
        None => ("-".to_string(), "-".to_string()),
        Some(e) => (
            if e.abs == 0.0 {
                "0".to_string()
            } else {
                format!("{:.1e}", e.abs)
            },
            if e.tol.is_nan() {
                "-".to_string()
            } else {
                format!("{:.2}", e.tol)
            },
        ),
    }
}

fn print_table(w: Workload, n: usize, rows: &[Row], base_secs: f64, bw: (f64, f64)) {
    println!();
    println!(
        "## {} | N = {} | {} B/{} | base: {} | {} {:.1} GB/s 1T, {:.1} GB/s {}T",
        w.title(),
        fmt_n(n),
        w.bytes(),
        w.unit().trim_end_matches('s'),
        w.baseline(),
        if w.in_place() {
            "in-place stream (x = -x)"
        } else {
            "stream copy"
        },
        bw.0,
        bw.1,
        rayon::current_num_threads()
    );
    println!(
        "{:<42} {:>3} {:>10} {:>8} {:>8} {:>8} {:>9} {:>7}",
        "path",
        "thr",
        format!("M {}/s", w.unit()),
        "GB/s",
        "%stream",
        "x base",
        "max err",
        "err/tol"
    );
    for r in rows {
        let rate = n as f64 / r.secs;
        let err = fmt_err(r.err);
        let gbs = rate * w.bytes() as f64 / 1e9;
        // A parallel row may use every stream the machine has; small copies do not gain from
        // threads (rayon's fork costs more than the copy), so take the better of the two.
        let stream = if r.threads > 1 { bw.0.max(bw.1) } else { bw.0 };
        println!(
            "{:<42} {:>3} {:>10.1} {:>8.2} {:>7.0}% {:>8.2} {:>9} {:>7}",
            r.name,
            r.threads,
            rate / 1e6,
            gbs,
            100.0 * gbs / stream,
            base_secs / r.secs,
            err.0,
            err.1
        );
    }
}

fn fmt_n(n: usize) -> String {
    // 1000 -> "1e3", 50000 -> "5e4"; other sizes as they are.
    let mut m = n;
    let mut e = 0;
    while m >= 10 && m.is_multiple_of(10) {
        m /= 10;
        e += 1;
    }
    if e >= 3 && m < 10 {
        if m == 1 {
            format!("1e{e}")
        } else {
            format!("{m}e{e}")
        }
    } else {
        n.to_string()
    }
}

struct Progress {
    done: usize,
    total: usize,
    start: Instant,
}

impl Progress {
    fn step(&mut self, what: &str) {
        self.done += 1;
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[2K[{:>3}/{}] {:>5.1}s {what}",
            self.done,
            self.total,
            self.start.elapsed().as_secs_f64()
        );
        let _ = err.flush();
    }
    fn finish(&self) {
        eprintln!(
            "\r\x1b[2Kdone in {:.1}s",
            self.start.elapsed().as_secs_f64()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// One workload at one size
// ---------------------------------------------------------------------------------------------

/// The fixed data set of one size.
struct Data {
    q: DualQuat,
    aff: Affine3A,
    pts: Vec<Vec3>,
    soa: Points,
    a: Vec<DualQuat>,
    b: Vec<DualQuat>,
    raw: Vec<DualQuat>,
    /// The scalar reference output of the workload (points or dual quaternions).
    refp: Vec<Vec3>,
    refq: Vec<DualQuat>,
    /// `max(1, |p_i|, |t_i|)`: the scale of the error budget of point `i`.
    scale: Vec<f32>,
    /// `a`, `b` and `raw` as SoA stores, built once for every cell.
    qa: DualQuats,
    qb: DualQuats,
    qraw: DualQuats,
}

impl Data {
    fn new(n: usize, w: Workload) -> Data {
        let mut rng = Rng(0x5EED_0000 + n as u64);
        let q = rng.rigid();
        let pts = gen_points(&mut rng, n);
        let needs_dqs = matches!(
            w,
            Workload::PointsEach | Workload::Compose | Workload::Sclerp
        );
        let a = if needs_dqs {
            gen_rigid(&mut rng, n)
        } else {
            Vec::new()
        };
        let b = if matches!(w, Workload::Compose | Workload::Sclerp) {
            gen_rigid(&mut rng, n)
        } else {
            Vec::new()
        };
        let raw = if w == Workload::Normalize {
            gen_unnormalized(&mut rng, n)
        } else {
            Vec::new()
        };
        let mut d = Data {
            q,
            aff: q.to_affine3(),
            soa: Points::from_vec3s(&pts),
            pts,
            a,
            b,
            raw,
            refp: Vec::new(),
            refq: Vec::new(),
            scale: Vec::new(),
            qa: DualQuats::zeros(0),
            qb: DualQuats::zeros(0),
            qraw: DualQuats::zeros(0),
        };
        d.qa = DualQuats::from_slice(&d.a);
        d.qb = DualQuats::from_slice(&d.b);
        d.qraw = DualQuats::from_slice(&d.raw);
        let t = q.translation().length();
        d.scale = if w == Workload::PointsEach {
            d.pts
                .iter()
                .zip(&d.a)
                .map(|(p, q)| p.length().max(q.translation().length()).max(1.0))
                .collect()
        } else if matches!(
            w,
            Workload::Compose | Workload::Normalize | Workload::Sclerp
        ) {
            Vec::new()
        } else {
            d.pts.iter().map(|p| p.length().max(t).max(1.0)).collect()
        };
        d.refp = d.reference_points(w);
        d.refq = d.reference_dqs(w);
        d
    }

    /// The scalar reference output, element by element through the algebra types.
    fn reference_points(&self, w: Workload) -> Vec<Vec3> {
        match w {
            Workload::PointsOut | Workload::PointsInPlace | Workload::AosInPlace => self
                .pts
                .iter()
                .map(|p| self.q.transform_point3(*p))
                .collect(),
            Workload::VectorsInPlace => self
                .pts
                .iter()
                .map(|p| self.q.transform_vector3(*p))
                .collect(),
            Workload::PointsEach => self
                .a
                .iter()
                .zip(&self.pts)
                .map(|(q, p)| q.transform_point3(*p))
                .collect(),
            _ => Vec::new(),
        }
    }

    fn reference_dqs(&self, w: Workload) -> Vec<DualQuat> {
        match w {
            Workload::Compose => self.a.iter().zip(&self.b).map(|(a, b)| *a * *b).collect(),
            Workload::Normalize => self.raw.iter().map(|q| q.normalize()).collect(),
            Workload::Sclerp => self
                .a
                .iter()
                .zip(&self.b)
                .map(|(a, b)| a.sclerp(b, SCLERP_T))
                .collect(),
            _ => Vec::new(),
        }
    }
}

const SCLERP_T: f32 = 0.3;

/// Seconds per call above which a cell is timed in the first round only.
const SLOW_CALL: f64 = 0.05;

fn backends() -> Vec<Backend> {
    Backend::ALL
        .into_iter()
        .filter(|b| b.is_available())
        .collect()
}

/// Time the engine on `w`; returns (seconds per call, max abs error of the first call).
fn time_engine(args: &Args, w: Workload, eng: &Engine, d: &Data) -> (f64, Err2) {
    let n = d.pts.len();
    match w {
        Workload::PointsOut => {
            let mut out = Points::zeros(n);
            eng.transform_points(&d.q, &d.soa, &mut out)
                .expect("transform_points");
            let err = max_abs_points(&out, &d.refp, &d.scale);
            let t = time_best(args, || {
                eng.transform_points(black_box(&d.q), black_box(&d.soa), black_box(&mut out))
                    .unwrap()
            });
            (t, err)
        }
        Workload::PointsInPlace | Workload::VectorsInPlace => {
            let mut p = d.soa.clone();
            let run = |p: &mut Points| {
                if w == Workload::PointsInPlace {
                    eng.transform_points_in_place(black_box(&d.q), black_box(p))
                } else {
                    eng.transform_vectors_in_place(black_box(&d.q), black_box(p))
                }
                .unwrap()
            };
            run(&mut p);
            let err = max_abs_points(&p, &d.refp, &d.scale);
            // Repeated application drifts the data along the screw axis (|t| <= 17 per call);
            // it stays finite and far from denormals for any sample count used here.
            let t = time_best(args, || run(&mut p));
            (t, err)
        }
        Workload::PointsEach => {
            let qs = &d.qa;
            let mut out = Points::zeros(n);
            eng.transform_points_each(qs, &d.soa, &mut out)
                .expect("transform_points_each");
            let err = max_abs_points(&out, &d.refp, &d.scale);
            let t = time_best(args, || {
                eng.transform_points_each(black_box(qs), black_box(&d.soa), black_box(&mut out))
                    .unwrap()
            });
            (t, err)
        }
        Workload::Compose | Workload::Sclerp => {
            let (a, b) = (&d.qa, &d.qb);
            let mut out = DualQuats::zeros(n);
            let run = |out: &mut DualQuats| {
                if w == Workload::Compose {
                    eng.compose(black_box(a), black_box(b), black_box(out))
                } else {
                    eng.sclerp(black_box(a), black_box(b), SCLERP_T, black_box(out))
                }
                .unwrap()
            };
            run(&mut out);
            let err = max_abs_dq_store(&out, &d.refq);
            let t = time_best(args, || run(&mut out));
            (t, err)
        }
        Workload::Normalize => {
            let src = &d.qraw;
            let mut out = DualQuats::zeros(n);
            eng.normalize(src, &mut out).expect("normalize");
            let err = max_abs_dq_store(&out, &d.refq);
            let t = time_best(args, || {
                eng.normalize(black_box(src), black_box(&mut out)).unwrap()
            });
            (t, err)
        }
        Workload::AosInPlace => {
            let mut v = d.pts.clone();
            eng.transform_vec3s_in_place(&d.q, &mut v)
                .expect("transform_vec3s_in_place");
            let err = max_abs_vec3(&v, &d.refp, &d.scale);
            let t = time_best(args, || {
                eng.transform_vec3s_in_place(black_box(&d.q), black_box(&mut v))
                    .unwrap()
            });
            (t, err)
        }
    }
}

fn threads_of(parallel: bool, n: usize) -> usize {
    // The engine stays serial below its threshold; what matters for the %stream column is
    // how many streams could run, so a "parallel" row counts as all threads.
    let _ = n;
    if parallel {
        rayon::current_num_threads()
    } else {
        1
    }
}

/// The peers and the baseline loop; returns (rows, baseline seconds).
fn time_peers(args: &Args, w: Workload, d: &Data) -> (Vec<Row>, f64) {
    let n = d.pts.len();
    let mut rows = Vec::new();
    let refp = d.refp.as_slice();
    let refq = d.refq.as_slice();
    let aff = d.aff;
    let push = |rows: &mut Vec<Row>, name: &str, threads: usize, secs: f64, err: Err2| {
        rows.push(Row {
            name: name.to_string(),
            threads,
            secs,
            err: Some(err),
        })
    };
    let base;
    match w {
        Workload::PointsOut => {
            let mut out = vec![Vec3::ZERO; n];
            let glam = |out: &mut [Vec3]| {
                let a = black_box(&aff);
                for (o, p) in out.iter_mut().zip(black_box(&d.pts)) {
                    *o = a.transform_point3(*p);
                }
            };
            glam(&mut out);
            let err = max_abs_vec3(&out, refp, &d.scale);
            base = time_best(args, || glam(black_box(&mut out)));
            push(&mut rows, "glam Affine3A AoS loop", 1, base, err);

            let glam_par = |out: &mut [Vec3]| {
                let a = black_box(&aff);
                out.par_chunks_mut(16 * 1024)
                    .zip(d.pts.par_chunks(16 * 1024))
                    .for_each(|(o, p)| {
                        for (o, p) in o.iter_mut().zip(p) {
                            *o = a.transform_point3(*p);
                        }
                    });
            };
            let t = time_best(args, || glam_par(black_box(&mut out)));
            push(
                &mut rows,
                "glam Affine3A AoS loop (rayon)",
                rayon::current_num_threads(),
                t,
                err,
            );

            let (e, t) = nalgebra_points(args, d, refp);
            push(&mut rows, "nalgebra Isometry3 * Point3", 1, t, e);
            let (e, t1, t2) = ultraviolet_points(args, d, refp);
            push(&mut rows, "ultraviolet Isometry3x8 (SoA x8)", 1, t1, e);
            push(&mut rows, "ultraviolet Mat3x8 + t (SoA x8)", 1, t2, e);
        }
        Workload::PointsInPlace | Workload::AosInPlace | Workload::VectorsInPlace => {
            let mut v = d.pts.clone();
            let vectors = w == Workload::VectorsInPlace;
            let glam = |v: &mut [Vec3]| {
                let a = black_box(&aff);
                if vectors {
                    for p in v.iter_mut() {
                        *p = a.transform_vector3(*p);
                    }
                } else {
                    for p in v.iter_mut() {
                        *p = a.transform_point3(*p);
                    }
                }
            };
            glam(&mut v);
            let err = max_abs_vec3(&v, refp, &d.scale);
            base = time_best(args, || glam(black_box(&mut v)));
            let name = if vectors {
                "glam transform_vector3 AoS loop"
            } else {
                "glam Affine3A AoS loop, in place"
            };
            push(&mut rows, name, 1, base, err);
            let glam_par = |v: &mut [Vec3]| v.par_chunks_mut(16 * 1024).for_each(glam);
            let t = time_best(args, || glam_par(black_box(&mut v)));
            push(
                &mut rows,
                &format!("{name} (rayon)"),
                rayon::current_num_threads(),
                t,
                err,
            );
        }
        Workload::PointsEach => {
            let mut out = vec![Vec3::ZERO; n];
            let scalar = |out: &mut [Vec3]| {
                for ((o, q), p) in out.iter_mut().zip(black_box(&d.a)).zip(black_box(&d.pts)) {
                    *o = q.transform_point3(*p);
                }
            };
            scalar(&mut out);
            let err = max_abs_vec3(&out, refp, &d.scale);
            base = time_best(args, || scalar(black_box(&mut out)));
            push(&mut rows, "scalar DualQuat AoS loop", 1, base, err);

            let affs: Vec<Affine3A> = d.a.iter().map(|q| q.to_affine3()).collect();
            let glam = |out: &mut [Vec3]| {
                for ((o, a), p) in out.iter_mut().zip(black_box(&affs)).zip(black_box(&d.pts)) {
                    *o = a.transform_point3(*p);
                }
            };
            glam(&mut out);
            let err = max_abs_vec3(&out, refp, &d.scale);
            let t = time_best(args, || glam(black_box(&mut out)));
            push(&mut rows, "glam Affine3A per point (64 B)", 1, t, err);

            let (e, t) = nalgebra_each(args, d, refp);
            push(&mut rows, "nalgebra UnitDualQuaternion", 1, t, e);
        }
        Workload::Compose | Workload::Normalize | Workload::Sclerp => {
            let src = if w == Workload::Normalize {
                &d.raw
            } else {
                &d.a
            };
            let mut out = src.clone();
            let scalar = |out: &mut [DualQuat]| match w {
                Workload::Compose => {
                    for ((o, a), b) in out.iter_mut().zip(black_box(&d.a)).zip(black_box(&d.b)) {
                        *o = *a * *b;
                    }
                }
                Workload::Normalize => {
                    for (o, a) in out.iter_mut().zip(black_box(&d.raw)) {
                        *o = a.normalize();
                    }
                }
                _ => {
                    for ((o, a), b) in out.iter_mut().zip(black_box(&d.a)).zip(black_box(&d.b)) {
                        *o = a.sclerp(b, SCLERP_T);
                    }
                }
            };
            scalar(&mut out);
            let err = max_abs_dqs(&out, refq);
            base = time_best(args, || scalar(black_box(&mut out)));
            push(&mut rows, "scalar DualQuat AoS loop", 1, base, err);
            let (e, t) = nalgebra_dqs(args, w, d, refq);
            let name = match w {
                Workload::Normalize => "nalgebra DualQuaternion (|r| only)",
                _ => "nalgebra UnitDualQuaternion",
            };
            push(&mut rows, name, 1, t, e);
        }
    }
    (rows, base)
}

// ---------------------------------------------------------------------------------------------
// Peers: nalgebra and ultraviolet
// ---------------------------------------------------------------------------------------------

fn na_quat(q: Quat) -> nalgebra::UnitQuaternion<f32> {
    nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

fn na_iso(q: &DualQuat) -> nalgebra::Isometry3<f32> {
    let t = q.translation();
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(t.x, t.y, t.z),
        na_quat(q.rotation()),
    )
}

fn na_udq(q: &DualQuat) -> nalgebra::UnitDualQuaternion<f32> {
    nalgebra::UnitDualQuaternion::new_unchecked(na_dq(q))
}

fn na_dq(q: &DualQuat) -> nalgebra::DualQuaternion<f32> {
    let (r, d) = (q.real, q.dual);
    nalgebra::DualQuaternion::from_real_and_dual(
        nalgebra::Quaternion::new(r.w, r.x, r.y, r.z),
        nalgebra::Quaternion::new(d.w, d.x, d.y, d.z),
    )
}

fn from_na_dq(q: &nalgebra::DualQuaternion<f32>) -> DualQuat {
    let (r, d) = (q.real, q.dual);
    DualQuat::from_real_dual(
        Quat::from_xyzw(r.i, r.j, r.k, r.w),
        Quat::from_xyzw(d.i, d.j, d.k, d.w),
    )
}

fn nalgebra_points(args: &Args, d: &Data, refp: &[Vec3]) -> (Err2, f64) {
    let iso = na_iso(&d.q);
    let src: Vec<nalgebra::Point3<f32>> = d
        .pts
        .iter()
        .map(|p| nalgebra::Point3::new(p.x, p.y, p.z))
        .collect();
    let mut out = src.clone();
    let run = |out: &mut [nalgebra::Point3<f32>]| {
        let iso = black_box(&iso);
        for (o, p) in out.iter_mut().zip(black_box(&src)) {
            *o = iso * p;
        }
    };
    run(&mut out);
    let got: Vec<Vec3> = out.iter().map(|p| Vec3::new(p.x, p.y, p.z)).collect();
    let err = max_abs_vec3(&got, refp, &d.scale);
    (err, time_best(args, || run(black_box(&mut out))))
}

fn nalgebra_each(args: &Args, d: &Data, refp: &[Vec3]) -> (Err2, f64) {
    let qs: Vec<nalgebra::UnitDualQuaternion<f32>> = d.a.iter().map(na_udq).collect();
    let src: Vec<nalgebra::Point3<f32>> = d
        .pts
        .iter()
        .map(|p| nalgebra::Point3::new(p.x, p.y, p.z))
        .collect();
    let mut out = src.clone();
    let run = |out: &mut [nalgebra::Point3<f32>]| {
        for ((o, q), p) in out.iter_mut().zip(black_box(&qs)).zip(black_box(&src)) {
            *o = q.transform_point(p);
        }
    };
    run(&mut out);
    let got: Vec<Vec3> = out.iter().map(|p| Vec3::new(p.x, p.y, p.z)).collect();
    let err = max_abs_vec3(&got, refp, &d.scale);
    (err, time_best(args, || run(black_box(&mut out))))
}

fn nalgebra_dqs(args: &Args, w: Workload, d: &Data, refq: &[DualQuat]) -> (Err2, f64) {
    match w {
        Workload::Normalize => {
            let src: Vec<nalgebra::DualQuaternion<f32>> = d.raw.iter().map(na_dq).collect();
            let mut out = src.clone();
            let run = |out: &mut [nalgebra::DualQuaternion<f32>]| {
                for (o, a) in out.iter_mut().zip(black_box(&src)) {
                    *o = a.normalize();
                }
            };
            run(&mut out);
            let got: Vec<DualQuat> = out.iter().map(from_na_dq).collect();
            let err = max_abs_dqs(&got, refq);
            (err, time_best(args, || run(black_box(&mut out))))
        }
        _ => {
            let a: Vec<nalgebra::UnitDualQuaternion<f32>> = d.a.iter().map(na_udq).collect();
            let b: Vec<nalgebra::UnitDualQuaternion<f32>> = d.b.iter().map(na_udq).collect();
            let mut out = a.clone();
            let compose = w == Workload::Compose;
            let run = |out: &mut [nalgebra::UnitDualQuaternion<f32>]| {
                let it = out.iter_mut().zip(black_box(&a)).zip(black_box(&b));
                if compose {
                    for ((o, a), b) in it {
                        *o = a * b;
                    }
                } else {
                    // `sclerp` panics on (near-)antipodal rotations ("ambiguous
                    // configuration"), which 1e7 random pairs contain: keep `a` there.
                    for ((o, a), b) in it {
                        *o = a.try_sclerp(b, SCLERP_T, 1e-6).unwrap_or(*a);
                    }
                }
            };
            run(&mut out);
            let got: Vec<DualQuat> = out.iter().map(|q| from_na_dq(q.as_ref())).collect();
            let err = max_abs_dqs(&got, refq);
            (err, time_best(args, || run(black_box(&mut out))))
        }
    }
}

/// ultraviolet's wide SoA: 8 points per `Vec3x8`. Returns (err, Isometry3x8 s, Mat3x8 s).
fn ultraviolet_points(args: &Args, d: &Data, refp: &[Vec3]) -> (Err2, f64, f64) {
    use ultraviolet::{f32x8, Bivec3x8, Isometry3x8, Mat3x8, Rotor3, Rotor3x8, Vec3x8};
    let n = d.pts.len();
    let wide: Vec<Vec3x8> = d
        .pts
        .chunks(8)
        .map(|c| {
            let mut a = [ultraviolet::Vec3::zero(); 8];
            for (dst, p) in a.iter_mut().zip(c) {
                *dst = ultraviolet::Vec3::new(p.x, p.y, p.z);
            }
            Vec3x8::from(a)
        })
        .collect();
    let r = d.q.rotation();
    let t = d.q.translation();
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
    let m = d.aff.matrix3;
    let col = |c: dualquat::glam::Vec3A| Vec3x8::splat(ultraviolet::Vec3::new(c.x, c.y, c.z));
    let mat = Mat3x8::new(col(m.x_axis), col(m.y_axis), col(m.z_axis));

    let mut out = wide.clone();
    let run_iso = |out: &mut [Vec3x8]| {
        let iso = black_box(&iso);
        for (o, p) in out.iter_mut().zip(black_box(&wide)) {
            *o = iso.transform_vec(*p);
        }
    };
    let run_mat = |out: &mut [Vec3x8]| {
        let (mat, tr) = black_box((&mat, &tr));
        for (o, p) in out.iter_mut().zip(black_box(&wide)) {
            *o = *mat * *p + *tr;
        }
    };
    run_iso(&mut out);
    let unpack = |v: &[Vec3x8]| -> Vec<Vec3> {
        v.iter()
            .flat_map(|w| <[ultraviolet::Vec3; 8]>::from(*w))
            .take(n)
            .map(|p| Vec3::new(p.x, p.y, p.z))
            .collect()
    };
    let e1 = max_abs_vec3(&unpack(&out), refp, &d.scale);
    run_mat(&mut out);
    let e2 = max_abs_vec3(&unpack(&out), refp, &d.scale);
    let t1 = time_best(args, || run_iso(black_box(&mut out)));
    let t2 = time_best(args, || run_mat(black_box(&mut out)));
    (e1.max(e2), t1, t2)
}

// ---------------------------------------------------------------------------------------------
// Main
// ---------------------------------------------------------------------------------------------

fn cpu_features() -> String {
    #[cfg(target_arch = "x86_64")]
    {
        let f = |name: &str, on: bool| format!("{name}={}", if on { "yes" } else { "no" });
        [
            f("avx2", std::arch::is_x86_feature_detected!("avx2")),
            f("fma", std::arch::is_x86_feature_detected!("fma")),
            f("avx512f", std::arch::is_x86_feature_detected!("avx512f")),
        ]
        .join(" ")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        format!("arch {} (no x86 features)", std::env::consts::ARCH)
    }
}

fn main() {
    let args = parse_args();
    let backends = backends();
    println!("# dualquat throughput");
    println!(
        "cpu: {} | threads: {} | detected backend: {} | available: {}",
        cpu_features(),
        rayon::current_num_threads(),
        Backend::detect().name(),
        backends
            .iter()
            .map(|b| b.name())
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "build: {} | mode: {} | sizes: {} | each cell: best over {} rounds of >= {} samples in {} ms after a warm-up",
        if cfg!(target_feature = "avx2") {
            "target features include avx2 (native?)"
        } else {
            "default target features (runtime dispatch)"
        },
        if args.quick { "quick" } else { "full" },
        args.sizes.iter().map(|n| fmt_n(*n)).collect::<Vec<_>>().join(", "),
        args.rounds,
        args.min_samples,
        args.budget.as_millis()
    );

    let mut prog = Progress {
        done: 0,
        total: args.sizes.len()
            * args.workloads.len()
            * (1 + args.rounds * (2 + 2 * backends.len())),
        start: Instant::now(),
    };
    for &w in &args.workloads {
        for &n in &args.sizes {
            prog.step(&format!("{} N={} data", w.key(), fmt_n(n)));
            let d = Data::new(n, w);
            let mut best: Vec<Row> = Vec::new();
            let mut bw = (0.0f64, 0.0f64);
            let mut base = f64::INFINITY;
            let mut peers_secs = 0.0;
            for round in 0..args.rounds {
                let r = format!(
                    "{} N={} round {}/{}",
                    w.key(),
                    fmt_n(n),
                    round + 1,
                    args.rounds
                );
                prog.step(&format!("{r} streaming"));
                let b = stream_bandwidth(&args, n * w.bytes(), w.in_place());
                bw = (bw.0.max(b.0), bw.1.max(b.1));
                let mut rows = Vec::new();
                for &b in &backends {
                    for parallel in [false, true] {
                        let mode = if parallel { "parallel" } else { "serial" };
                        prog.step(&format!("{r} {} {mode}", b.name()));
                        let eng = Engine::new().with_backend(b).expect("available backend");
                        let eng = if parallel {
                            eng.parallel()
                        } else {
                            eng.serial()
                        };
                        // A cell slower than SLOW_CALL a call is compute-bound and long
                        // enough to average out bursts: one round is enough.
                        if let Some(prev) = best.get(rows.len()).filter(|r| r.secs > SLOW_CALL) {
                            rows.push(Row {
                                name: prev.name.clone(),
                                err: prev.err,
                                ..*prev
                            });
                            continue;
                        }
                        let (secs, err) = time_engine(&args, w, &eng, &d);
                        rows.push(Row {
                            name: format!("dualquat {} {mode}", b.name()),
                            threads: threads_of(parallel, n),
                            secs,
                            err: Some(err),
                        });
                    }
                }
                prog.step(&format!("{r} peers"));
                // Peers that took over a second in the first round (ScLERP and the big sizes)
                // keep their first-round times.
                if round == 0 || peers_secs < 1.0 {
                    let t = Instant::now();
                    let (peers, b) = time_peers(&args, w, &d);
                    peers_secs = t.elapsed().as_secs_f64();
                    base = base.min(b);
                    rows.extend(peers);
                } else {
                    rows.extend(best[rows.len()..].iter().map(|r| Row {
                        name: r.name.clone(),
                        err: r.err,
                        ..*r
                    }));
                }
                if best.is_empty() {
                    best = rows;
                } else {
                    for (b, r) in best.iter_mut().zip(rows) {
                        b.secs = b.secs.min(r.secs);
                    }
                }
            }
            print_table(w, n, &best, base, bw);
            let _ = std::io::stdout().flush();
        }
    }
    prog.finish();
}
