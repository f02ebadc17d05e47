//! Accessor decoding for the glTF loader ([`super::gltf`]): every component type (`i8`, `u8`,
//! `i16`, `u16`, `u32`, `f32`), normalized or not (glTF 2.0 §3.11, and KHR_mesh_quantization's
//! integer attributes), strided buffer views, and sparse accessors (§3.6.2.3: the dense values,
//! or zeros without a `bufferView`, then the sparse values substituted at their indices).
//!
//! Everything is bounds-checked with checked arithmetic before any read: an accessor or a
//! sparse block outside its view, a view outside its buffer, sparse indices that are not
//! strictly increasing or not below `count`, are [`Error::Gltf`] naming the accessor.

use crate::error::Error;
use gltf::accessor::{DataType, Dimensions};

fn err(m: impl Into<String>) -> Error {
    Error::Gltf(m.into())
}

/// The bytes of a buffer view (`offset .. offset + length`), checked against its buffer.
fn view_bytes<'b>(
    view: &gltf::buffer::View<'_>,
    buffers: &'b [Vec<u8>],
) -> Result<&'b [u8], Error> {
    let buf = buffers.get(view.buffer().index()).ok_or_else(|| {
        err(format!(
            "buffer view {} names a missing buffer",
            view.index()
        ))
    })?;
    let end = view.offset().checked_add(view.length());
    end.and_then(|e| buf.get(view.offset()..e))
        .ok_or_else(|| err(format!("buffer view {} runs past its buffer", view.index())))
}

/// Bytes of one component.
fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// Component `c` of type `t` at `b` (little-endian), as f32: normalized per glTF 2.0 §3.11
/// (`c / max` unsigned, `max(c / max, -1)` signed) when `normalized`, else its value.
fn component(b: &[u8], t: DataType, normalized: bool) -> f32 {
    match (t, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (DataType::U8, false) => f32::from(b[0]),
        (DataType::U8, true) => f32::from(b[0]) / 255.0,
        (DataType::I8, false) => f32::from(b[0] as i8),
        (DataType::I8, true) => (f32::from(b[0] as i8) / 127.0).max(-1.0),
        (DataType::U16, false) => f32::from(u16::from_le_bytes([b[0], b[1]])),
        (DataType::U16, true) => f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (DataType::I16, false) => f32::from(i16::from_le_bytes([b[0], b[1]])),
        (DataType::I16, true) => (f32::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0),
        (DataType::U32, false) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        (DataType::U32, true) => {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / 4_294_967_295.0
        }
    }
}

/// Component `c` of an integer type as `u32` (`None` for a negative or `f32` component).
fn component_u32(b: &[u8], t: DataType) -> Option<u32> {
    match t {
        DataType::U8 => Some(u32::from(b[0])),
        DataType::U16 => Some(u32::from(u16::from_le_bytes([b[0], b[1]]))),
        DataType::U32 => Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        DataType::I8 => u32::try_from(b[0] as i8).ok(),
        DataType::I16 => u32::try_from(i16::from_le_bytes([b[0], b[1]])).ok(),
        DataType::F32 => None,
    }
}

/// The byte layout of an accessor's elements in its view: element `i` starts at
/// `offset + i * stride` and has `comps` components of `size` bytes each (matrix columns
/// padded to 4 bytes, §3.6.2.4).
struct Layout {
    comps: usize,
    size: usize,
    /// Byte offset of each component inside an element.
    at: Vec<usize>,
    elem: usize,
}

fn layout(a: &gltf::Accessor<'_>) -> Layout {
    let size = component_size(a.data_type());
    let (cols, rows) = match a.dimensions() {
        Dimensions::Scalar => (1, 1),
        Dimensions::Vec2 => (1, 2),
        Dimensions::Vec3 => (1, 3),
        Dimensions::Vec4 => (1, 4),
        Dimensions::Mat2 => (2, 2),
        Dimensions::Mat3 => (3, 3),
        Dimensions::Mat4 => (4, 4),
    };
    // Matrix columns start on 4-byte boundaries.
    let col_bytes = if cols > 1 {
        (rows * size).div_ceil(4) * 4
    } else {
        rows * size
    };
    let mut at = Vec::with_capacity(cols * rows);
    for c in 0..cols {
        for r in 0..rows {
            at.push(c * col_bytes + r * size);
        }
    }
    Layout {
        comps: cols * rows,
        size,
        at,
        elem: cols * col_bytes,
    }
}

/// `count` elements of `elem` bytes, `stride` apart from `offset`, all inside `bytes`.
fn check_range(
    bytes: &[u8],
    offset: usize,
    stride: usize,
    count: usize,
    elem: usize,
    what: impl Fn() -> String,
) -> Result<(), Error> {
    if count == 0 {
        return Ok(());
    }
    let end = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(elem))
        .and_then(|x| x.checked_add(offset));
    if end.is_none_or(|e| e > bytes.len()) {
        return Err(err(format!("{} runs past its buffer view", what())));
    }
    Ok(())
}

/// Checks every accessor (dense part and sparse blocks) against its views and buffers, as
/// [`decode`] will read it, so a file is refused before anything is built.
pub(crate) fn check_all(doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<(), Error> {
    for a in doc.accessors() {
        decode_raw(&a, buffers, |_, _| Ok(()))?;
    }
    Ok(())
}

/// Walks the accessor's elements after sparse substitution: `f(i, bytes of element i,
/// component layout)`. The dense values come from the view, or are zeros without one.
fn decode_raw(
    a: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    mut f: impl FnMut(usize, &[u8]) -> Result<(), Error>,
) -> Result<(), Error> {
    let name = || format!("accessor {}", a.index());
    let l = layout(a);
    let count = a.count();
    if count == 0 {
        return Err(err(format!("{} has no elements", name())));
    }
    let zeros = vec![0u8; l.elem];
    // Sparse substitutions, checked first: (index, value bytes) in increasing index order.
    let mut sparse: Vec<(usize, &[u8])> = Vec::new();
    if let Some(s) = a.sparse() {
        let n = s.count();
        if n == 0 || n > count {
            return Err(err(format!(
                "{}: {n} sparse values for {count} elements",
                name()
            )));
        }
        let iv = s.indices().view();
        let ib = view_bytes(&iv, buffers)?;
        let isz = s.indices().index_type().size();
        let ioff = s.indices().offset();
        check_range(ib, ioff, isz, n, isz, || {
            format!("{}'s sparse indices", name())
        })?;
        let vv = s.values().view();
        let vb = view_bytes(&vv, buffers)?;
        let voff = s.values().offset();
        check_range(vb, voff, l.elem, n, l.elem, || {
            format!("{}'s sparse values", name())
        })?;
        let mut last: Option<usize> = None;
        for k in 0..n {
            let b = &ib[ioff + k * isz..];
            let idx = match isz {
                1 => usize::from(b[0]),
                2 => usize::from(u16::from_le_bytes([b[0], b[1]])),
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
            };
            if idx >= count || last.is_some_and(|p| idx <= p) {
                return Err(err(format!(
                    "{}: sparse index {idx} (entry {k}) is not below {count} and increasing",
                    name()
                )));
            }
            last = Some(idx);
            let off = voff + k * l.elem;
            sparse.push((idx, &vb[off..off + l.elem]));
        }
    }
    let dense: Option<(&[u8], usize, usize)> = match a.view() {
        Some(v) => {
            let bytes = view_bytes(&v, buffers)?;
            let stride = v.stride().unwrap_or(l.elem);
            if stride < l.elem {
                return Err(err(format!(
                    "{}: byte stride {stride} is shorter than its {}-byte elements",
                    name(),
                    l.elem
                )));
            }
            check_range(bytes, a.offset(), stride, count, l.elem, name)?;
            Some((bytes, a.offset(), stride))
        }
        None if a.sparse().is_some() => None,
        None => {
            return Err(err(format!(
                "{} has neither a buffer view nor sparse values",
                name()
            )))
        }
    };
    let mut next = 0;
    for i in 0..count {
        let e: &[u8] = if sparse.get(next).is_some_and(|s| s.0 == i) {
            next += 1;
            sparse[next - 1].1
        } else {
            match dense {
                Some((b, off, stride)) => &b[off + i * stride..off + i * stride + l.elem],
                None => &zeros,
            }
        };
        f(i, e)?;
    }
    Ok(())
}

/// The accessor as `N`-component float elements (normalized integers mapped per §3.11,
/// other integers by value), after sparse substitution. Errors: another element shape than
/// `N` components, or anything [`check_all`] refuses; `what` names the use in the message.
pub(crate) fn read_floats<const N: usize>(
    a: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<Vec<[f32; N]>, Error> {
    let l = layout(a);
    if l.comps != N {
        return Err(err(format!(
            "{what} (accessor {}) is {:?}, expected {N} components",
            a.index(),
            a.dimensions()
        )));
    }
    let (t, norm) = (a.data_type(), a.normalized());
    let mut out = Vec::with_capacity(a.count());
    decode_raw(a, buffers, |_, e| {
        let mut v = [0f32; N];
        for (c, x) in v.iter_mut().enumerate() {
            *x = component(&e[l.at[c]..l.at[c] + l.size], t, norm);
        }
        out.push(v);
        Ok(())
    })?;
    Ok(out)
}

/// The accessor as `N`-component unsigned integer elements (indices, joint indices), after
/// sparse substitution. Errors: a float or normalized accessor, a negative component, another
/// shape than `N` components.
pub(crate) fn read_uints<const N: usize>(
    a: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<Vec<[u32; N]>, Error> {
    let l = layout(a);
    let t = a.data_type();
    if l.comps != N || t == DataType::F32 || a.normalized() {
        return Err(err(format!(
            "{what} (accessor {}) is {:?} of {:?}{}, expected {N} unsigned integer components",
            a.index(),
            a.dimensions(),
            t,
            if a.normalized() { " (normalized)" } else { "" }
        )));
    }
    let mut out = Vec::with_capacity(a.count());
    decode_raw(a, buffers, |i, e| {
        let mut v = [0u32; N];
        for (c, x) in v.iter_mut().enumerate() {
            *x = component_u32(&e[l.at[c]..l.at[c] + l.size], t).ok_or_else(|| {
                err(format!(
                    "{what} (accessor {}) element {i} has a negative component",
                    a.index()
                ))
            })?;
        }
        out.push(v);
        Ok(())
    })?;
    Ok(out)
}

/// `a`'s component type is one of `types` and its shape `dims`, else an error naming `what`.
pub(crate) fn expect(
    a: &gltf::Accessor<'_>,
    what: &str,
    dims: Dimensions,
    types: &[(DataType, bool)],
) -> Result<(), Error> {
    if a.dimensions() != dims || !types.contains(&(a.data_type(), a.normalized())) {
        let names: Vec<String> = types
            .iter()
            .map(|(t, n)| format!("{t:?}{}", if *n { " normalized" } else { "" }))
            .collect();
        return Err(err(format!(
            "{what} (accessor {}) is {:?} of {:?}{}, expected {dims:?} of {}",
            a.index(),
            a.dimensions(),
            a.data_type(),
            if a.normalized() { " normalized" } else { "" },
            names.join(", ")
        )));
    }
    Ok(())
}
