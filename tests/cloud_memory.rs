//! A file far larger than the chunk streams in bounded memory: a 1.5 M-point LAS (format 0,
//! 20 bytes a point: 30 MB of records, 66 MB as one chunk's records plus f64 columns) goes
//! through in chunks of 64 K points while the process's peak resident memory grows by far
//! less than the file. Its own test binary, so no other test shares the process's peak.

mod cloud_common;

use cloud_common::{Rigid, Scratch};
use dualquat::cloud::{transform_file, Options};
use std::io::Write;

/// The process's peak resident set (VmHWM), in bytes; None off Linux.
fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Writes a LAS 1.2, point format 0 file of `n` points by hand (header of 227 bytes, no
/// VLRs), streaming its records: the test's own writer, independent of the code under test.
fn write_las(path: &std::path::Path, n: u32) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut h = vec![0u8; 227];
    h[0..4].copy_from_slice(b"LASF");
    h[24] = 1;
    h[25] = 2;
    h[94..96].copy_from_slice(&227u16.to_le_bytes()); // header size
    h[96..100].copy_from_slice(&227u32.to_le_bytes()); // offset to point data
    h[104] = 0; // point format 0
    h[105..107].copy_from_slice(&20u16.to_le_bytes());
    h[107..111].copy_from_slice(&n.to_le_bytes());
    h[111..115].copy_from_slice(&n.to_le_bytes()); // all first returns
    for (k, v) in [0.001f64, 0.001, 0.001, 500_000.0, 4_000_000.0, 0.0]
        .iter()
        .enumerate()
    {
        h[131 + 8 * k..139 + 8 * k].copy_from_slice(&v.to_le_bytes());
    }
    // bounds: max x, min x, max y, min y, max z, min z
    let b = [
        501_000.0f64,
        500_000.0,
        4_001_000.0,
        4_000_000.0,
        100.0,
        0.0,
    ];
    for (k, v) in b.iter().enumerate() {
        h[179 + 8 * k..187 + 8 * k].copy_from_slice(&v.to_le_bytes());
    }
    f.write_all(&h).unwrap();
    for i in 0..n {
        let mut r = [0u8; 20];
        r[0..4].copy_from_slice(&((i % 1_000_000) as i32).to_le_bytes());
        r[4..8].copy_from_slice(&((i / 1000) as i32).to_le_bytes());
        r[8..12].copy_from_slice(&((i % 100_000) as i32).to_le_bytes());
        r[12..14].copy_from_slice(&(i as u16).to_le_bytes());
        r[14] = 0b0000_1001; // return 1 of 1
        r[15] = 2; // ground
        f.write_all(&r).unwrap();
    }
    f.flush().unwrap();
}

#[test]
fn a_large_las_streams_in_bounded_memory() {
    let dir = Scratch::new("memory");
    let (src, dst) = (dir.path("big.las"), dir.path("big_out.las"));
    let n = 1_500_000u32;
    write_las(&src, n);
    let size = std::fs::metadata(&src).unwrap().len();
    let m = Rigid::new([0.0, 0.0, 1.0], 30.0, [10.0, 20.0, 0.5]);
    let chunk = 1 << 16;
    let before = peak_rss();
    let s = transform_file(
        &src,
        &dst,
        &m.q,
        &Options::default().with_chunk_points(chunk),
    )
    .unwrap();
    let after = peak_rss();
    assert_eq!(s.points, u64::from(n));
    assert_eq!(s.chunks, u64::from(n).div_ceil(chunk as u64));
    assert_eq!(std::fs::metadata(&dst).unwrap().len(), size);
    // Spot-check a few points against the independent motion.
    let mut r = las::Reader::from_path(&dst).unwrap();
    let pd = r.read_points(10).unwrap();
    for (i, (x, y)) in pd.x().zip(pd.y()).enumerate() {
        let p = [500_000.0 + i as f64 * 0.001, 4_000_000.0, 0.0];
        let e = m.point(p);
        assert!((x - e[0]).abs() <= 0.0005 + 1e-9 && (y - e[1]).abs() <= 0.0005 + 1e-9);
    }
    if let (Some(b), Some(a)) = (before, after) {
        let grew = a.saturating_sub(b);
        eprintln!(
            "peak RSS grew by {} KiB for a {} KiB file",
            grew / 1024,
            size / 1024
        );
        // One chunk: 64 K records (1.3 MB) + three f64 columns (1.5 MB), buffers; the file
        // is 30 MB and a whole-file read would be 66 MB.
        assert!(
            grew < size / 3,
            "peak RSS grew by {grew} bytes for a {size}-byte file"
        );
    }
}
