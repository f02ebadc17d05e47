//! LAS and LAZ through the `las` crate (with `laz`): raw point records in chunks, only their
//! X, Y, Z integers rewritten.
//!
//! This file provides `transform`: header kept (version, point format, scale, VLRs, EVLRs,
//! padding), bounds and counts recomputed by the writer, offsets changed only when needed so
//! that no coordinate overflows i32; records streamed through `las::PointData` slabs (the
//! crate's byte-level bulk path), so every attribute after the coordinates is copied byte for
//! byte.

use super::{CloudError, Counts, Job};
use glam::DVec3;
use las::{Builder, Header, PointDataBuilder, Reader, Transform, Writer};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// Points moved at a time inside a chunk: 8 K records (up to 0.5 MB) and three f64 columns
/// (192 KB) stay in L2.
const BLOCK: usize = 8192;

/// Leave this much of the i32 range free when keeping an offset (the header's bounds may be
/// stale by a few units).
const I32_MARGIN: f64 = 1024.0;

pub(super) fn transform(job: Job<'_>, file: File, compress: bool) -> Result<Counts, CloudError> {
    let Job {
        input,
        output,
        tmp,
        motion,
        progress,
    } = job;
    let mut reader = Reader::from_path(input).map_err(|e| las_error(input, e, "header"))?;
    let in_header = reader.header().clone();
    let total = in_header.number_of_points();
    let in_tf = *in_header.transforms();
    let out_header = output_header(&in_header, &motion.q, compress, input)?;
    let out_tf = *out_header.transforms();
    let units = integer_motion(&motion.q, &in_tf, &out_tf);
    let mut writer = Writer::new(BufWriter::new(file), out_header)
        .map_err(|e| las_error(output, e, "writing the header"))?;

    // Read with the input's format but the output's transforms: `fill_points` keeps the slab
    // (its format matches) and `write_points` accepts it (format and transforms match).
    let mut slab = PointDataBuilder::new()
        .with_format(*in_header.point_format())
        .with_transforms(out_tf)
        .build();
    let chunk = motion
        .chunk
        .min(usize::try_from(total).unwrap_or(usize::MAX))
        .max(1);
    let (mut x, mut y, mut z) = (vec![0.0; BLOCK], vec![0.0; BLOCK], vec![0.0; BLOCK]);
    let (mut done, mut chunks) = (0u64, 0u64);
    while done < total {
        let want = (total - done).min(chunk as u64);
        let got = reader
            .fill_points(want, &mut slab)
            .map_err(|e| read_error(input, e, done, total))?;
        if got == 0 {
            return Err(CloudError::truncated(
                input,
                format!("the header promises {total} points, the data ends after {done}"),
            ));
        }
        let n = usize::try_from(got).unwrap_or(usize::MAX);
        let rl = slab.record_len();
        let bytes = slab.resize_for(n);
        // Cache-sized blocks: decode, move and encode each while it is in L2 (one pass over
        // the slab instead of three, and columns that never leave the cache).
        motion.timed(|| -> Result<(), CloudError> {
            for (b, block) in bytes.chunks_mut(BLOCK * rl).enumerate() {
                let k = block.len() / rl;
                let (x, y, z) = (&mut x[..k], &mut y[..k], &mut z[..k]);
                let first = done + (b * BLOCK) as u64;
                if let Some(q) = &units {
                    for (i, rec) in block.chunks_exact(rl).enumerate() {
                        let r = &rec[..12];
                        x[i] = f64::from(raw(r, 0));
                        y[i] = f64::from(raw(r, 4));
                        z[i] = f64::from(raw(r, 8));
                    }
                    motion.points_f64_by(q, x, y, z)?;
                    // The plain loop; the first coordinate out of range (or NaN) stops it and
                    // is reported by `put`, which words the error.
                    let mut stop = None;
                    for (i, rec) in block.chunks_exact_mut(rl).enumerate() {
                        let (a, b, c) = (round_even(x[i]), round_even(y[i]), round_even(z[i]));
                        if !(fits(a) && fits(b) && fits(c)) {
                            stop = Some(i);
                            break;
                        }
                        let r = &mut rec[..12];
                        r[0..4].copy_from_slice(&(a as i32).to_le_bytes());
                        r[4..8].copy_from_slice(&(b as i32).to_le_bytes());
                        r[8..12].copy_from_slice(&(c as i32).to_le_bytes());
                    }
                    if let Some(i) = stop {
                        let rec = &mut block[i * rl..(i + 1) * rl];
                        let at = first + i as u64;
                        put(rec, 0, x[i], &UNIT, output, at, 'X')?;
                        put(rec, 4, y[i], &UNIT, output, at, 'Y')?;
                        put(rec, 8, z[i], &UNIT, output, at, 'Z')?;
                    }
                } else {
                    for (i, rec) in block.chunks_exact(rl).enumerate() {
                        x[i] = coord(rec, 0, &in_tf.x);
                        y[i] = coord(rec, 4, &in_tf.y);
                        z[i] = coord(rec, 8, &in_tf.z);
                    }
                    motion.points_f64(x, y, z)?;
                    for (i, rec) in block.chunks_exact_mut(rl).enumerate() {
                        let at = first + i as u64;
                        put(rec, 0, x[i], &out_tf.x, output, at, 'X')?;
                        put(rec, 4, y[i], &out_tf.y, output, at, 'Y')?;
                        put(rec, 8, z[i], &out_tf.z, output, at, 'Z')?;
                    }
                }
            }
            Ok(())
        })?;
        writer
            .write_points(&slab)
            .map_err(|e| las_error(output, e, "writing points"))?;
        done += got;
        chunks += 1;
        progress(done, total);
    }
    let inner = writer
        .into_inner()
        .map_err(|e| las_error(output, e, "closing"))?;
    let file = inner
        .into_inner()
        .map_err(|e| CloudError::io(tmp, e.into_error()))?;
    file.sync_all().map_err(|e| CloudError::io(tmp, e))?;
    Ok(Counts {
        points: done,
        chunks,
        normals: false,
    })
}

/// The output header: the input's with the compression bit of the output's extension (the
/// laszip VLR dropped for LAS; the writer adds its own for LAZ) and offsets moved where the
/// transformed bounds would not fit i32 at the file's scale.
fn output_header(
    h: &Header,
    q: &crate::DDualQuat,
    compress: bool,
    input: &Path,
) -> Result<Header, CloudError> {
    let mut b = Builder::from(h.clone());
    b.point_format.is_compressed = compress;
    b.vlrs.retain(|v| !las::laz::is_laszip_vlr(v));
    if h.number_of_points() > 0 {
        let bounds = h.bounds();
        let (lo, hi) = (
            DVec3::new(bounds.min.x, bounds.min.y, bounds.min.z),
            DVec3::new(bounds.max.x, bounds.max.y, bounds.max.z),
        );
        // The transformed box's corners bound every transformed point (a rigid motion maps
        // the box onto a box whose corners these are).
        let (mut tlo, mut thi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for i in 0..8 {
            let c = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let t = q.transform_point3(c);
            tlo = tlo.min(t);
            thi = thi.max(t);
        }
        if tlo.is_finite() && thi.is_finite() {
            let t = &mut b.transforms;
            t.x = fit(t.x, tlo.x, thi.x);
            t.y = fit(t.y, tlo.y, thi.y);
            t.z = fit(t.z, tlo.z, thi.z);
        }
    }
    b.into_header()
        .map_err(|e| CloudError::malformed(input, format!("header: {e}")))
}

/// `t` when `[lo, hi]` fits the i32 range at its scale and offset, else the same scale with
/// the offset at the range's centre (a multiple of the scale, so "nice" values stay nice).
fn fit(t: Transform, lo: f64, hi: f64) -> Transform {
    let limit = f64::from(i32::MAX) - I32_MARGIN;
    let inside =
        |off: f64| ((lo - off) / t.scale).abs() <= limit && ((hi - off) / t.scale).abs() <= limit;
    if inside(t.offset) {
        return t;
    }
    let centre = 0.5 * (lo + hi);
    Transform {
        scale: t.scale,
        offset: (centre / t.scale).round() * t.scale,
    }
}

/// The scale and offset of integer units (see [`integer_motion`]).
const UNIT: Transform = Transform {
    scale: 1.0,
    offset: 0.0,
};

/// When the three axes share one scale (the usual case; the output keeps the input's), the
/// motion on the file's integers: `X' = R X + (R o + t - o') / s`, a rigid motion in units
/// of the scale. A point then costs three int -> f64 conversions, the f64 kernel and three
/// roundings, with no scaling on either side. Its f64 error stays about 1e-7 of a unit at
/// 2^31 units, so the integers are still the correctly rounded ones.
fn integer_motion(
    q: &crate::DDualQuat,
    a: &las::Vector<Transform>,
    b: &las::Vector<Transform>,
) -> Option<crate::DDualQuat> {
    let s = a.x.scale;
    let same = [a.y.scale, a.z.scale, b.x.scale, b.y.scale, b.z.scale]
        .iter()
        .all(|&v| v == s);
    if !same || s.is_nan() || s <= 0.0 {
        return None;
    }
    let o = DVec3::new(a.x.offset, a.y.offset, a.z.offset);
    let o2 = DVec3::new(b.x.offset, b.y.offset, b.z.offset);
    let c = (q.transform_point3(o) - o2) / s;
    Some(crate::DDualQuat::from_rotation_translation(q.real, c))
}

/// The raw i32 at byte `at` of a record.
#[inline]
fn raw(rec: &[u8], at: usize) -> i32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&rec[at..at + 4]);
    i32::from_le_bytes(b)
}

/// The coordinate of the i32 at byte `at` of a record.
#[inline]
fn coord(rec: &[u8], at: usize, t: &Transform) -> f64 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&rec[at..at + 4]);
    t.scale * f64::from(i32::from_le_bytes(b)) + t.offset
}

/// Writes the correctly rounded integer of `(v - offset) / scale` at byte `at` (ties to
/// even), or [`CloudError::Overflow`].
#[inline]
fn put(
    rec: &mut [u8],
    at: usize,
    v: f64,
    t: &Transform,
    output: &Path,
    index: u64,
    axis: char,
) -> Result<(), CloudError> {
    let r = round_even((v - t.offset) / t.scale);
    if !(r >= f64::from(i32::MIN) && r <= f64::from(i32::MAX)) {
        return Err(overflow(output, index, axis, v, t));
    }
    rec[at..at + 4].copy_from_slice(&(r as i32).to_le_bytes());
    Ok(())
}

/// Whether an integral `v` fits i32 (false for NaN).
#[inline]
fn fits(v: f64) -> bool {
    (f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&v)
}

/// `v` rounded to the nearest integer, ties to even, for |v| < 2^51 (others, NaN included,
/// pass through unchanged or stay out of the i32 range): the sum with 1.5 · 2^52 rounds in
/// the FPU, no library call (`f64::round` is one without SSE4.1 at compile time).
#[inline]
fn round_even(v: f64) -> f64 {
    const M: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    if v.abs() < 2_251_799_813_685_248.0 {
        (v + M) - M
    } else {
        v
    }
}

#[cold]
fn overflow(output: &Path, index: u64, axis: char, v: f64, t: &Transform) -> CloudError {
    CloudError::Overflow {
        path: output.to_path_buf(),
        what: format!(
            "point {index}: {axis} = {v} is outside the i32 range at scale {} and offset {}",
            t.scale, t.offset
        ),
    }
}

/// A `las` error while reading the points, told as truncation when the data ran out.
fn read_error(input: &Path, e: las::Error, done: u64, total: u64) -> CloudError {
    if is_eof(&e) {
        CloudError::truncated(
            input,
            format!("the header promises {total} points, the data ends within the chunk after point {done}"),
        )
    } else {
        CloudError::malformed(
            input,
            format!("reading points after point {done} of {total}: {e}"),
        )
    }
}

fn is_eof(e: &las::Error) -> bool {
    match e {
        las::Error::Io(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
        _ => {
            let s = e.to_string().to_ascii_lowercase();
            s.contains("unexpected end") || s.contains("failed to fill whole buffer")
        }
    }
}

/// A `las` error, as a [`CloudError`] naming `path`.
fn las_error(path: &Path, e: las::Error, during: &str) -> CloudError {
    match e {
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            CloudError::truncated(path, format!("{during}: {io}"))
        }
        las::Error::Io(io) if io.kind() != std::io::ErrorKind::InvalidData => {
            CloudError::io(path, io)
        }
        e => CloudError::malformed(path, format!("{during}: {e}")),
    }
}
