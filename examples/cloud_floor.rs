//! The point-cloud tool against its I/O floor: `dualquat::cloud::transform_file` beside the
//! time the format crate alone needs to read and write the same file the same way (same
//! chunks, no transform), in interleaved rounds; medians with their spread.
//!
//! ```text
//! cargo run --release --example cloud_floor -- [--rounds 5] [--las-points 10000000] [--ply-points 2000000] [--chunk N] [--dir DIR]
//! cargo run --release --example cloud_floor -- [--las-points N] --generate-only FILE.las   # just the LAS file
//! ```
//!
//! Files: tests/data/autzen_trim.laz (110,000 points), a generated LAS 1.2 format-3 file of
//! `--las-points` points, a generated binary little-endian PLY of `--ply-points` vertices
//! (x y z, nx ny nz float, rgb uchar). Generated files go to DIR (default: the system's
//! temporary folder) and are removed at the end.

use dualquat::cloud::{transform_file, Kernel, Options, DEFAULT_CHUNK};
use dualquat::DDualQuat;
use glam::{DQuat, DVec3};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn main() {
    let mut rounds = 5usize;
    let mut las_points = 10_000_000u64;
    let mut ply_points = 2_000_000u64;
    let mut dir = std::env::temp_dir();
    let mut chunk = DEFAULT_CHUNK;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--rounds" => rounds = v.parse().expect("--rounds N"),
            "--las-points" => las_points = v.parse().expect("--las-points N"),
            "--ply-points" => ply_points = v.parse().expect("--ply-points N"),
            "--dir" => dir = PathBuf::from(v),
            "--chunk" => chunk = v.parse().expect("--chunk N"),
            "--generate-only" => {
                generate_las(Path::new(&v), las_points);
                return;
            }
            a => panic!("unknown argument {a}"),
        }
        i += 2;
    }
    let dir = dir.join(format!("dualquat-cloud-floor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let q = DDualQuat::from_rotation_translation(
        DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 37f64.to_radians()),
        DVec3::new(1000.25, -2000.5, 30.125),
    );
    CHUNK.store(chunk, std::sync::atomic::Ordering::Relaxed);
    println!("# cloud_floor: {rounds} interleaved rounds, median [min, max] seconds; chunk {chunk} points");
    println!(
        "# engine backend {:?}, rayon threads {}",
        dualquat::Engine::new().backend(),
        rayon::current_num_threads()
    );
    println!();
    println!("| file | points | bytes copy | floor: format crate read+write | tool, f64 kernel (default) | tool, f32 kernel | tool (f64) adds to floor | tool M points/s |");
    println!("|---|---|---|---|---|---|---|---|");

    let autzen = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/autzen_trim.laz");
    bench(&autzen, "laz", rounds, &q, &dir, las_floor);
    let big = dir.join("generated.las");
    let t = Instant::now();
    generate_las(&big, las_points);
    eprintln!(
        "generated {} ({las_points} points) in {:.1} s",
        big.display(),
        t.elapsed().as_secs_f64()
    );
    bench(&big, "las", rounds, &q, &dir, las_floor);
    let ply = dir.join("generated.ply");
    generate_ply(&ply, ply_points);
    bench(&ply, "ply", rounds, &q, &dir, ply_floor);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The chunk of the run, for the tool and the floors alike.
static CHUNK: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(DEFAULT_CHUNK);

fn chunk() -> usize {
    CHUNK.load(std::sync::atomic::Ordering::Relaxed)
}

fn options() -> Options {
    Options::default().with_chunk_points(chunk())
}

/// Interleaved rounds of floor, tool (f64), tool (f32), bytes copy, in a rotating order.
fn bench(
    src: &Path,
    ext: &str,
    rounds: usize,
    q: &DDualQuat,
    dir: &Path,
    floor: fn(&Path, &Path) -> u64,
) {
    let out = dir.join(format!("out.{ext}"));
    let mut times = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut cpu = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut share = Vec::new();
    let mut points = 0;
    for r in 0..rounds + 1 {
        for k in 0..4 {
            let which = (k + r) % 4;
            let _ = std::fs::remove_file(&out);
            let t = Instant::now();
            let c0 = thread_cpu();
            match which {
                0 => points = floor(src, &out),
                1 => {
                    let s = transform_file(src, &out, q, &options()).unwrap();
                    points = s.points;
                    share.push(s.transform_seconds / s.seconds);
                }
                2 => {
                    let o = options().with_kernel(Kernel::F32);
                    points = transform_file(src, &out, q, &o).unwrap().points;
                }
                _ => copy(src, &out),
            }
            if r > 0 {
                // round 0 warms the caches
                times[which].push(t.elapsed().as_secs_f64());
                cpu[which].push(thread_cpu() - c0);
            }
        }
    }
    let _ = std::fs::remove_file(&out);
    let stat = |v: &Vec<f64>| {
        let mut v = v.clone();
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[0], v[v.len() - 1])
    };
    let cell = |(m, lo, hi): (f64, f64, f64)| format!("{m:.3} [{lo:.3}, {hi:.3}]");
    let sh = stat(&share);
    println!(
        "| {} (transform's share of the tool's wall time, same run) | {points} | | | {:.1} % [{:.1}, {:.1}] | | | |",
        src.file_name().unwrap().to_string_lossy(),
        100.0 * sh.0,
        100.0 * sh.1,
        100.0 * sh.2
    );
    for (what, t) in [("wall", &times), ("cpu", &cpu)] {
        let st = [stat(&t[0]), stat(&t[1]), stat(&t[2]), stat(&t[3])];
        println!(
            "| {} ({what}) | {points} | {} | {} | {} | {} | {:+.1} % | {:.2} |",
            src.file_name().unwrap().to_string_lossy(),
            cell(st[3]),
            cell(st[0]),
            cell(st[1]),
            cell(st[2]),
            100.0 * (st[1].0 / st[0].0 - 1.0),
            points as f64 / st[1].0 / 1e6
        );
    }
}

/// CPU seconds of this thread so far (Linux: /proc/thread-self/schedstat; NaN elsewhere).
/// The format crates and the tool's streaming run on the calling thread; only the f64
/// kernel's share of a parallel chunk runs elsewhere, and it is small.
fn thread_cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// The file's bytes, read and written in 1 MiB blocks and synced: below any format.
fn copy(src: &Path, dst: &Path) {
    let mut r = File::open(src).unwrap();
    let mut w = File::create(dst).unwrap();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = std::io::Read::read(&mut r, &mut buf).unwrap();
        if n == 0 {
            break;
        }
        w.write_all(&buf[..n]).unwrap();
    }
    w.sync_all().unwrap();
}

/// The `las` crate alone: the same chunked byte-slab read and write, no transform.
fn las_floor(src: &Path, dst: &Path) -> u64 {
    let mut r = las::Reader::from_path(src).unwrap();
    let mut h = las::Builder::from(r.header().clone());
    h.point_format.is_compressed = dst.extension().is_some_and(|e| e == "laz");
    h.vlrs.retain(|v| !las::laz::is_laszip_vlr(v));
    let header = h.into_header().unwrap();
    let mut w = las::Writer::new(BufWriter::new(File::create(dst).unwrap()), header).unwrap();
    let mut pd = las::PointDataBuilder::new().for_header(r.header()).build();
    let mut n = 0;
    loop {
        let got = r.fill_points(chunk() as u64, &mut pd).unwrap();
        if got == 0 {
            break;
        }
        w.write_points(&pd).unwrap();
        n += got;
    }
    let f = w.into_inner().unwrap().into_inner().unwrap();
    f.sync_all().unwrap(); // the tool syncs before its rename: so does the floor
    n
}

/// `ply-rs-bw` alone: header, then every element read and written one by one.
fn ply_floor(src: &Path, dst: &Path) -> u64 {
    use ply_rs_bw::parser::{Parser, Reader};
    use ply_rs_bw::ply::DefaultElement;
    use ply_rs_bw::writer::Writer;
    let mut reader = Reader::new(BufReader::with_capacity(1 << 16, File::open(src).unwrap()));
    let p = Parser::<DefaultElement>::new();
    let header = p.read_header(&mut reader).unwrap();
    let wr = Writer::<DefaultElement>::new();
    let mut w = BufWriter::with_capacity(1 << 16, File::create(dst).unwrap());
    wr.write_header(&mut w, &header).unwrap();
    let mut n = 0;
    for def in header.elements.values() {
        for _ in 0..def.count {
            let e = p.read_little_endian_element(reader.get_mut(), def).unwrap();
            wr.write_little_endian_element(&mut w, &e, def).unwrap();
        }
        n += def.count as u64;
    }
    let _ = reader.get_mut().fill_buf();
    w.flush().unwrap();
    w.into_inner().unwrap().sync_all().unwrap();
    n
}

/// A LAS 1.2, point format 3 file (GPS time, RGB) of `n` points on a survey-sized grid.
fn generate_las(path: &Path, n: u64) {
    let mut b = las::Builder::from((1, 2));
    b.point_format = las::point::Format::new(3).unwrap();
    b.transforms = las::Vector {
        x: las::Transform {
            scale: 0.01,
            offset: 637_000.0,
        },
        y: las::Transform {
            scale: 0.01,
            offset: 851_000.0,
        },
        z: las::Transform {
            scale: 0.01,
            offset: 0.0,
        },
    };
    let header = b.into_header().unwrap();
    let mut w =
        las::Writer::new(BufWriter::new(File::create(path).unwrap()), header.clone()).unwrap();
    let chunk = 1 << 20;
    let mut done = 0;
    while done < n {
        let k = chunk.min(n - done);
        let pts = (done..done + k).map(|i| {
            let f = i as f64;
            las::Point {
                x: 637_000.0 + (i % 100_000) as f64 * 0.01,
                y: 851_000.0 + (i / 100_000) as f64 * 0.01,
                z: 100.0 + (f * 1e-3).sin() * 20.0,
                intensity: (i % 4096) as u16,
                return_number: 1,
                number_of_returns: 1,
                classification: las::point::Classification::Ground,
                gps_time: Some(f * 1e-5),
                color: Some(las::Color::new(i as u16, (i >> 3) as u16, 7)),
                ..Default::default()
            }
        });
        let pd = las::PointDataBuilder::new()
            .for_header(&header)
            .build_from_points(pts)
            .unwrap();
        w.write_points(&pd).unwrap();
        done += k;
    }
    w.close().unwrap();
}

/// A binary little-endian PLY of `n` vertices: x y z, nx ny nz (float), red green blue.
fn generate_ply(path: &Path, n: u64) {
    let mut w = BufWriter::new(File::create(path).unwrap());
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\n\
         property float y\nproperty float z\nproperty float nx\nproperty float ny\n\
         property float nz\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         end_header\n"
    )
    .unwrap();
    for i in 0..n {
        let f = i as f32;
        for v in [f * 1e-3, (f * 1e-4).sin(), 0.5, 0.0, 0.6, 0.8] {
            w.write_all(&v.to_le_bytes()).unwrap();
        }
        w.write_all(&[i as u8, 2, 3]).unwrap();
    }
    w.flush().unwrap();
}
