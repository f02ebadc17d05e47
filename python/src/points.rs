//! `transform_points`, `transform_vectors` and `transform_xyz`: the engine on numpy arrays.
//!
//! This file provides the three Python functions and, per float type ([`Float`]), which
//! engine entry point each layout of `arrays.rs` goes through:
//!
//! | points | f32 | f64 |
//! |---|---|---|
//! | rows, stride 3 (C order) | `transform_strided_in_place` (stride 3 is the AoS kernel); out of place `transform_xyz` | `transform_dvec3s_in_place`; out of place `transform_dvec3s` |
//! | rows, stride > 3 | `transform_strided_in_place` | `transform_dvec3_strided_in_place`; out of place (rows to rows, any strides) `transform_dvec3_strided` |
//! | columns (F order) | `transform_xyz_columns_in_place`; out of place `transform_xyz_columns` | `transform_dvec3_columns_in_place`; out of place `transform_dvec3_columns` |
//! | anything else | copied once by numpy into C order, moved, copied back | same |
//!
//! Out of place without a direct entry (f32 rows other than stride 3 to stride 3; rows into
//! columns or columns into rows, either type), `BLOCK` points at a time are copied into `out`
//! and moved there in place while in cache. Vectors use the `_vectors` entries where they
//! exist; elsewhere the pure rotation of the motion through the point entry (`R v + 0`, the
//! same values).

use crate::arrays::{layout_of, slices, slices_mut, Cols, ColsMut, Layout};
use crate::dq::{read_dqs, Motion};
use crate::{borrow_err, engine_err, numpy as np, type_err, Order};
use dualquat::{DDualQuat, DualQuat, Engine, Error};
use glam::{DVec3, Vec3};
use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::{Element, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Points of a block of the fused copy-and-move (out of place between layouts without a
/// direct entry).
const BLOCK: usize = 4096;
/// Out of place in blocks: points from which the blocks are split across threads (below,
/// waking rayon's workers costs more than it saves).
const FUSED_PAR_MIN: usize = 1 << 16;
/// Bytes from which numpy asks for transparent huge pages for an array's data (its
/// `madvise(MADV_HUGEPAGE)` threshold, 4 MiB): results from this size are allocated here.
const HUGE_PAGE_MIN: usize = 1 << 22;
/// Per-point motions: points a rayon task takes at least.
const EACH_MIN: usize = 4096;

/// What each float type does with each layout.
pub(crate) trait Float: Element + Copy + Send + Sync + Default + 'static {
    /// numpy's name of the dtype.
    const NAME: &'static str;
    /// `buf[i*stride..][..3]` in place, `n` points.
    fn rows(
        e: &Engine,
        q: &DDualQuat,
        buf: &mut [Self],
        stride: usize,
        n: usize,
        vectors: bool,
    ) -> Result<(), Error>;
    /// Three columns in place.
    fn cols(e: &Engine, q: &DDualQuat, c: [&mut [Self]; 3], vectors: bool) -> Result<(), Error>;
    /// Out of place through one engine call, when the crate has one for these layouts.
    fn direct(
        e: &Engine,
        q: &DDualQuat,
        src: &Cols<'_, Self>,
        dst: &mut ColsMut<'_, Self>,
        vectors: bool,
    ) -> Option<Result<(), Error>>;
    /// One point by its own motion (scalar algebra).
    fn each(q: &DDualQuat, p: [Self; 3], vectors: bool) -> [Self; 3];
}

impl Float for f32 {
    const NAME: &'static str = "float32";
    fn rows(
        e: &Engine,
        q: &DDualQuat,
        buf: &mut [f32],
        stride: usize,
        n: usize,
        vectors: bool,
    ) -> Result<(), Error> {
        let q = q.as_dualquat();
        if vectors {
            e.transform_strided_vectors_in_place(&q, buf, 0, stride, n)
        } else {
            e.transform_strided_in_place(&q, buf, 0, stride, n)
        }
    }
    fn cols(e: &Engine, q: &DDualQuat, c: [&mut [f32]; 3], vectors: bool) -> Result<(), Error> {
        let q = f32_motion(q, vectors);
        let [x, y, z] = c;
        e.transform_xyz_columns_in_place(&q, x, y, z)
    }
    fn direct(
        e: &Engine,
        q: &DDualQuat,
        src: &Cols<'_, f32>,
        dst: &mut ColsMut<'_, f32>,
        vectors: bool,
    ) -> Option<Result<(), Error>> {
        let q = f32_motion(q, vectors);
        match (src, dst) {
            (Cols::Rows(s, 3), ColsMut::Rows(d, 3)) if !vectors => {
                Some(e.transform_xyz(&q, bytemuck::cast_slice(s), bytemuck::cast_slice_mut(d)))
            }
            (Cols::Cols([x, y, z]), ColsMut::Cols([xo, yo, zo])) => {
                Some(e.transform_xyz_columns(&q, x, y, z, xo, yo, zo))
            }
            _ => None,
        }
    }
    #[inline]
    fn each(q: &DDualQuat, p: [f32; 3], vectors: bool) -> [f32; 3] {
        let q = q.as_dualquat();
        let p = Vec3::from_array(p);
        if vectors {
            q.transform_vector3(p).to_array()
        } else {
            q.transform_point3(p).to_array()
        }
    }
}

/// The f32 motion, or its pure rotation for vectors.
fn f32_motion(q: &DDualQuat, vectors: bool) -> DualQuat {
    let q = q.as_dualquat();
    if vectors {
        DualQuat::from_rotation(q.real)
    } else {
        q
    }
}

/// The f64 motion, or its pure rotation for vectors (the same values as the `_vectors`
/// kernels: `R v + 0`).
fn f64_motion(q: &DDualQuat, vectors: bool) -> DDualQuat {
    if vectors {
        DDualQuat::from_rotation(q.real)
    } else {
        *q
    }
}

impl Float for f64 {
    const NAME: &'static str = "float64";
    fn rows(
        e: &Engine,
        q: &DDualQuat,
        buf: &mut [f64],
        stride: usize,
        n: usize,
        vectors: bool,
    ) -> Result<(), Error> {
        if stride == 3 {
            let q = f64_motion(q, vectors);
            return e.transform_dvec3s_in_place(&q, bytemuck::cast_slice_mut(&mut buf[..3 * n]));
        }
        if vectors {
            e.transform_dvec3_strided_vectors_in_place(q, buf, 0, stride, n)
        } else {
            e.transform_dvec3_strided_in_place(q, buf, 0, stride, n)
        }
    }
    fn cols(e: &Engine, q: &DDualQuat, c: [&mut [f64]; 3], vectors: bool) -> Result<(), Error> {
        let [x, y, z] = c;
        if vectors {
            e.transform_dvec3_vector_columns_in_place(q, x, y, z)
        } else {
            e.transform_dvec3_columns_in_place(q, x, y, z)
        }
    }
    fn direct(
        e: &Engine,
        q: &DDualQuat,
        src: &Cols<'_, f64>,
        dst: &mut ColsMut<'_, f64>,
        vectors: bool,
    ) -> Option<Result<(), Error>> {
        let q = f64_motion(q, vectors);
        match (src, dst) {
            (Cols::Rows(s, 3), ColsMut::Rows(d, 3)) => {
                Some(e.transform_dvec3s(&q, bytemuck::cast_slice(s), bytemuck::cast_slice_mut(d)))
            }
            (Cols::Rows(s, ss), ColsMut::Rows(d, ds)) => {
                let n = (s.len() - 3) / ss + 1;
                Some(e.transform_dvec3_strided(&q, s, *ss, d, *ds, n))
            }
            (Cols::Cols([x, y, z]), ColsMut::Cols([xo, yo, zo])) => {
                Some(e.transform_dvec3_columns(&q, x, y, z, xo, yo, zo))
            }
            _ => None,
        }
    }
    #[inline]
    fn each(q: &DDualQuat, p: [f64; 3], vectors: bool) -> [f64; 3] {
        let p = DVec3::from_array(p);
        if vectors {
            q.transform_vector3(p).to_array()
        } else {
            q.transform_point3(p).to_array()
        }
    }
}

/// Moves the points of `d` (`n` of them) in place.
fn apply<T: Float>(
    e: &Engine,
    q: &Motion,
    d: &mut ColsMut<'_, T>,
    n: usize,
    vectors: bool,
) -> Result<(), Error> {
    match (q, d) {
        (Motion::One(q), ColsMut::Rows(buf, stride)) => T::rows(e, q, buf, *stride, n, vectors),
        (Motion::One(q), ColsMut::Cols(c)) => {
            let [x, y, z] = c;
            T::cols(e, q, [&mut **x, &mut **y, &mut **z], vectors)
        }
        (Motion::Many(qs), ColsMut::Rows(buf, 3)) => {
            buf.par_chunks_mut(3)
                .with_min_len(EACH_MIN)
                .zip(qs.par_iter())
                .for_each(|(p, q)| {
                    let r = T::each(q, [p[0], p[1], p[2]], vectors);
                    p.copy_from_slice(&r);
                });
            Ok(())
        }
        (Motion::Many(qs), ColsMut::Rows(buf, stride)) => {
            for (i, q) in qs.iter().enumerate() {
                let p = &mut buf[i * *stride..i * *stride + 3];
                let r = T::each(q, [p[0], p[1], p[2]], vectors);
                p.copy_from_slice(&r);
            }
            Ok(())
        }
        (Motion::Many(qs), ColsMut::Cols([x, y, z])) => {
            x.par_iter_mut()
                .zip(y.par_iter_mut())
                .zip(z.par_iter_mut())
                .zip(qs.par_iter())
                .with_min_len(EACH_MIN)
                .for_each(|(((x, y), z), q)| {
                    let [a, b, c] = T::each(q, [*x, *y, *z], vectors);
                    (*x, *y, *z) = (a, b, c);
                });
            Ok(())
        }
    }
}

/// `dst = src` for two known layouts of `n` points.
fn copy<T: Float>(src: &Cols<'_, T>, dst: &mut ColsMut<'_, T>, n: usize) {
    match (src, dst) {
        (Cols::Rows(s, 3), ColsMut::Rows(d, 3)) => d[..3 * n].copy_from_slice(&s[..3 * n]),
        (Cols::Cols(s), ColsMut::Cols(d)) => {
            for k in 0..3 {
                d[k].copy_from_slice(s[k]);
            }
        }
        (src, dst) => {
            for i in 0..n {
                for k in 0..3 {
                    let v = match src {
                        Cols::Rows(s, st) => s[i * st + k],
                        Cols::Cols(c) => c[k][i],
                    };
                    match dst {
                        ColsMut::Rows(d, st) => d[i * *st + k] = v,
                        ColsMut::Cols(c) => c[k][i] = v,
                    }
                }
            }
        }
    }
}

/// Point `start + i` of `src`.
#[inline]
fn point<T: Float>(src: &Cols<'_, T>, i: usize) -> [T; 3] {
    match src {
        Cols::Rows(s, st) => [s[i * st], s[i * st + 1], s[i * st + 2]],
        Cols::Cols([x, y, z]) => [x[i], y[i], z[i]],
    }
}

/// A block of three columns, numbered, as the zipped chunk iterators give it.
type ColBlock<'a, T> = (usize, ((&'a mut [T], &'a mut [T]), &'a mut [T]));

/// Out of place without a direct entry point: `BLOCK` points at a time are copied into the
/// output and moved there while they are in cache (one pass over memory, not a copy and then
/// a transform), the blocks split across rayon's threads for large calls. C-order and
/// column-major outputs; any other output is copied whole, then moved.
fn fused<T: Float>(
    e: &Engine,
    q: &DDualQuat,
    src: &Cols<'_, T>,
    dst: &mut ColsMut<'_, T>,
    n: usize,
    vectors: bool,
) -> Result<(), Error> {
    let serial = e.serial();
    // From a plain thread, a rayon call hands the whole job to the pool and waits: with one
    // thread in the pool that is a wake-up and no gain, so blocks stay on this thread.
    let parallel = e.is_parallel() && n >= FUSED_PAR_MIN && rayon::current_num_threads() > 1;
    match dst {
        ColsMut::Rows(d, 3) => {
            let block = |(b, c): (usize, &mut [T])| {
                let start = b * BLOCK;
                match src {
                    Cols::Rows(s, 3) => c.copy_from_slice(&s[3 * start..3 * start + c.len()]),
                    _ => {
                        for (i, p) in c.chunks_exact_mut(3).enumerate() {
                            p.copy_from_slice(&point(src, start + i));
                        }
                    }
                }
                let m = c.len() / 3;
                T::rows(&serial, q, c, 3, m, vectors)
            };
            let d = &mut d[..3 * n];
            if parallel {
                d.par_chunks_mut(3 * BLOCK).enumerate().try_for_each(block)
            } else {
                d.chunks_mut(3 * BLOCK).enumerate().try_for_each(block)
            }
        }
        ColsMut::Cols([x, y, z]) => {
            let block = |(b, ((xc, yc), zc)): ColBlock<'_, T>| {
                let start = b * BLOCK;
                match src {
                    Cols::Cols([sx, sy, sz]) => {
                        let r = start..start + xc.len();
                        xc.copy_from_slice(&sx[r.clone()]);
                        yc.copy_from_slice(&sy[r.clone()]);
                        zc.copy_from_slice(&sz[r]);
                    }
                    _ => {
                        for i in 0..xc.len() {
                            [xc[i], yc[i], zc[i]] = point(src, start + i);
                        }
                    }
                }
                T::cols(&serial, q, [xc, yc, zc], vectors)
            };
            if parallel {
                x.par_chunks_mut(BLOCK)
                    .zip(y.par_chunks_mut(BLOCK))
                    .zip(z.par_chunks_mut(BLOCK))
                    .enumerate()
                    .try_for_each(block)
            } else {
                x.chunks_mut(BLOCK)
                    .zip(y.chunks_mut(BLOCK))
                    .zip(z.chunks_mut(BLOCK))
                    .enumerate()
                    .try_for_each(block)
            }
        }
        _ => {
            copy(src, dst, n);
            apply(e, &Motion::One(*q), dst, n, vectors)
        }
    }
}

/// `a` moved in place, whatever its layout (the `Other` ones through one C-order copy).
fn in_place<T: Float>(
    py: Python<'_>,
    a: &Bound<'_, PyArray2<T>>,
    q: &Motion,
    vectors: bool,
) -> PyResult<()> {
    let n = a.shape()[0];
    if n == 0 {
        return Ok(());
    }
    let e = Engine::new();
    let mut w = a
        .try_readwrite()
        .map_err(|err| borrow_err("the array", err))?;
    if let Some(mut d) = slices_mut(&mut w) {
        return py
            .detach(|| apply(&e, q, &mut d, n, vectors))
            .map_err(engine_err);
    }
    drop(w);
    let np = np(py)?;
    let tmp = np.array.bind(py).call1((a,))?.cast_into::<PyArray2<T>>()?;
    debug_assert_eq!(layout_of(&tmp), Layout::Rows { stride: 3 });
    in_place(py, &tmp, q, vectors)?;
    np.copyto.bind(py).call1((a, &tmp))?;
    Ok(())
}

/// The (n, 3) float32/float64 array `obj`, or the error that says why not.
enum Pts<'py> {
    F32(Bound<'py, PyArray2<f32>>),
    F64(Bound<'py, PyArray2<f64>>),
}

fn points_arg<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Pts<'py>> {
    let shape_ok = |shape: &[usize]| shape.len() == 2 && shape[1] == 3;
    let bad_shape = |shape: &[usize]| {
        PyValueError::new_err(format!("{what} must have shape (n, 3), got {shape:?}"))
    };
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        return if shape_ok(a.shape()) {
            Ok(Pts::F64(a.clone()))
        } else {
            Err(bad_shape(a.shape()))
        };
    }
    if let Ok(a) = obj.cast::<PyArray2<f32>>() {
        return if shape_ok(a.shape()) {
            Ok(Pts::F32(a.clone()))
        } else {
            Err(bad_shape(a.shape()))
        };
    }
    if let Ok(u) = obj.cast::<numpy::PyUntypedArray>() {
        if !shape_ok(u.shape()) {
            return Err(bad_shape(u.shape()));
        }
        let dt = u.dtype().str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{what} must be float32 or float64 in native byte order, got dtype {dt} (convert \
             it first, e.g. np.asarray({what}, dtype=np.float64))"
        )));
    }
    Err(type_err(
        what,
        "a numpy array of shape (n, 3), float32 or float64",
        obj,
    ))
}

fn run<'py, T: Float>(
    py: Python<'py>,
    q: &Motion,
    p: &Bound<'py, PyArray2<T>>,
    out: Option<&Bound<'py, PyAny>>,
    vectors: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let n = p.shape()[0];
    if let Motion::Many(v) = q {
        if v.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} dual quaternions for {n} points (give one, or one per point)",
                v.len()
            )));
        }
    }
    if let Some(o) = out {
        // `out is points`, or another view of exactly the same elements (`a[:, :3]` twice).
        let same_view = o.cast::<PyArray2<T>>().is_ok_and(|d| {
            d.data() == p.data() && d.shape() == p.shape() && d.strides() == p.strides()
        });
        if o.as_ptr() == p.as_ptr() || same_view {
            let d = o.cast::<PyArray2<T>>()?;
            in_place(py, d, q, vectors)?;
            return Ok(o.clone());
        }
    }
    let Some(o) = out else {
        return new_result(py, q, p, vectors);
    };
    let dst = o
        .cast::<PyArray2<T>>()
        .map_err(|_| {
            type_err(
                "out",
                &format!("a {} numpy array of shape (n, 3), like points", T::NAME),
                o,
            )
        })?
        .clone();
    if dst.shape() != [n, 3] {
        return Err(PyValueError::new_err(format!(
            "out must have shape ({n}, 3) like points, got {:?}",
            dst.shape()
        )));
    }
    if n == 0 {
        return Ok(dst.into_any());
    }
    let src = p.try_readonly().map_err(|e| borrow_err("points", e))?;
    let mut w = dst.try_readwrite().map_err(|e| borrow_err("out", e))?;
    if let (Some(s), Some(mut d)) = (slices(&src), slices_mut(&mut w)) {
        py.detach(|| out_of_place(q, &s, &mut d, n, vectors))
            .map_err(engine_err)?;
        drop(w);
        return Ok(dst.into_any());
    }
    drop((src, w));
    np(py)?.copyto.bind(py).call1((&dst, p))?;
    in_place(py, &dst, q, vectors)?;
    Ok(dst.into_any())
}

/// `dst = q(src)` for two known layouts: the direct entry where the crate has one, else the
/// fused copy-and-move; per-point motions copied, then moved in place.
fn out_of_place<T: Float>(
    q: &Motion,
    s: &Cols<'_, T>,
    d: &mut ColsMut<'_, T>,
    n: usize,
    vectors: bool,
) -> Result<(), Error> {
    let e = Engine::new();
    if let Motion::One(q1) = q {
        if let Some(r) = T::direct(&e, q1, s, d, vectors) {
            return r;
        }
        return fused(&e, q1, s, d, n, vectors);
    }
    copy(s, d, n);
    apply(&e, q, d, n, vectors)
}

/// `out=None`: from 4 MiB, the result in a fresh allocation of this crate (`vec![0; 3n]`,
/// the allocator's zeroed pages), written by the engine with the GIL released and handed to
/// numpy without a copy (`PyArray2::from_owned_array`); C order, or F order when `points` is
/// column-major. (A numpy `zeros` array of a million points cost twice the engine call here:
/// numpy asks for transparent huge pages on large arrays, whose faults stall on compaction
/// on a busy machine.) Points of a layout that must be copied go through numpy's copy.
fn new_result<'py, T: Float>(
    py: Python<'py>,
    q: &Motion,
    p: &Bound<'py, PyArray2<T>>,
    vectors: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let n = p.shape()[0];
    let fortran = matches!(layout_of(p), Layout::Cols { .. });
    if 3 * n * size_of::<T>() < HUGE_PAGE_MIN {
        // Small: numpy's own array is quicker to make (no container object).
        let dst = PyArray2::<T>::zeros(py, [n, 3], fortran);
        return run(py, q, p, Some(dst.as_any()), vectors);
    }
    let src = p.try_readonly().map_err(|e| borrow_err("points", e))?;
    let mut v = vec![T::default(); 3 * n];
    if n > 0 {
        let Some(s) = slices(&src) else {
            drop(src);
            let dst = PyArray2::<T>::zeros(py, [n, 3], false);
            np(py)?.copyto.bind(py).call1((&dst, p))?;
            in_place(py, &dst, q, vectors)?;
            return Ok(dst.into_any());
        };
        py.detach(|| {
            let mut d = if fortran {
                let (x, yz) = v.split_at_mut(n);
                let (y, z) = yz.split_at_mut(n);
                ColsMut::Cols([x, y, z])
            } else {
                ColsMut::Rows(&mut v[..], 3)
            };
            out_of_place(q, &s, &mut d, n, vectors)
        })
        .map_err(engine_err)?;
    }
    drop(src);
    let a = Array2::from_shape_vec((n, 3).set_f(fortran), v)
        .map_err(|e| PyValueError::new_err(format!("result array: {e}")))?;
    Ok(PyArray2::from_owned_array(py, a).into_any())
}

fn transform<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    order: &str,
    vectors: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let what = if vectors { "vectors" } else { "points" };
    let p = points_arg(points, what)?;
    let q = read_dqs(dq, order, "dq")?;
    match p {
        Pts::F32(p) => run(py, &q, &p, out, vectors),
        Pts::F64(p) => run(py, &q, &p, out, vectors),
    }
}

/// `p' = R p + t` for every row of an (n, 3) float32 or float64 array.
///
/// `dq`: one dual quaternion (8,) or one per point (n, 8), in `order` ("wxyz": w first,
/// pytransform3d/dqrobotics; "xyzw": glam/scipy). `out=None` returns a new array (F order
/// for column-major input); `out=points` (or a view of exactly the same elements) works in
/// place; any other `out` must have the same dtype and shape and not overlap `points`.
/// C-order rows, rows of a wider array and column-major arrays are used without a copy;
/// other layouts (unaligned, strides that are not whole elements, negative) are copied once
/// by numpy. Other dtypes are a TypeError, other shapes a ValueError. float32 points run the
/// f32 SIMD engine, float64 points its f64 kernel; the GIL is released meanwhile.
#[pyfunction]
#[pyo3(signature = (dq, points, *, out = None, order = "wxyz"))]
fn transform_points<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    transform(py, dq, points, out, order, false)
}

/// `v' = R v` (rotation only) for every row of an (n, 3) float32 or float64 array:
/// directions, normals. Arguments and layouts as in `transform_points`.
#[pyfunction]
#[pyo3(signature = (dq, vectors, *, out = None, order = "wxyz"))]
fn transform_vectors<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    vectors: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    transform(py, dq, vectors, out, order, true)
}

fn xyz_run<'py, T: Float>(
    py: Python<'py>,
    q: &Motion,
    cols: [Bound<'py, PyArray1<T>>; 3],
) -> PyResult<()> {
    let n = cols[0].len();
    if let Motion::Many(v) = q {
        if v.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} dual quaternions for {n} points (give one, or one per point)",
                v.len()
            )));
        }
    }
    if n == 0 {
        return Ok(());
    }
    let [a, b, c] = &cols;
    let names = ["x", "y", "z"];
    let mut wa = a.try_readwrite().map_err(|e| borrow_err(names[0], e))?;
    let mut wb = b.try_readwrite().map_err(|e| borrow_err(names[1], e))?;
    let mut wc = c.try_readwrite().map_err(|e| borrow_err(names[2], e))?;
    if let (Ok(x), Ok(y), Ok(z)) = (wa.as_slice_mut(), wb.as_slice_mut(), wc.as_slice_mut()) {
        let e = Engine::new();
        let mut d = ColsMut::Cols([x, y, z]);
        return py
            .detach(|| apply(&e, q, &mut d, n, false))
            .map_err(engine_err);
    }
    drop((wa, wb, wc));
    // Strided or unaligned columns (fields of a structured array, say): one contiguous copy
    // each, moved, copied back.
    let np = np(py)?;
    let tmp: Vec<Bound<'py, PyArray1<T>>> = cols
        .iter()
        .map(|col| {
            np.array
                .bind(py)
                .call1((col,))?
                .cast_into::<PyArray1<T>>()
                .map_err(PyErr::from)
        })
        .collect::<PyResult<_>>()?;
    xyz_run(py, q, [tmp[0].clone(), tmp[1].clone(), tmp[2].clone()])?;
    for (col, t) in cols.iter().zip(&tmp) {
        np.copyto.bind(py).call1((col, t))?;
    }
    Ok(())
}

fn column<'py, T: Element>(obj: &Bound<'py, PyAny>) -> Option<Bound<'py, PyArray1<T>>> {
    obj.cast::<PyArray1<T>>().ok().cloned()
}

fn xyz_typed<'py, T: Float>(
    py: Python<'py>,
    q: &Motion,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    z: &Bound<'py, PyAny>,
) -> PyResult<Option<()>> {
    let Some(a) = column::<T>(x) else {
        return Ok(None);
    };
    let expected = format!("a 1-D {} numpy array like x", T::NAME);
    let b = column::<T>(y).ok_or_else(|| type_err("y", &expected, y))?;
    let c = column::<T>(z).ok_or_else(|| type_err("z", &expected, z))?;
    let n = a.len();
    if b.len() != n || c.len() != n {
        return Err(PyValueError::new_err(format!(
            "x, y and z must have one length, got {n}, {} and {}",
            b.len(),
            c.len()
        )));
    }
    xyz_run(py, q, [a, b, c]).map(Some)
}

/// `(x, y, z) = R (x, y, z) + t` in place on three 1-D float32 or float64 columns of one
/// dtype and length. Contiguous columns go straight to the engine's column kernels; strided
/// or packed ones (fields of a structured array) are copied once and written back.
#[pyfunction]
#[pyo3(signature = (dq, x, y, z, *, order = "wxyz"))]
fn transform_xyz<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    z: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<()> {
    let order = Order::parse(order)?;
    let q = read_dqs(dq, order, "dq")?;
    if xyz_typed::<f64>(py, &q, x, y, z)?.is_some() || xyz_typed::<f32>(py, &q, x, y, z)?.is_some()
    {
        return Ok(());
    }
    Err(type_err(
        "x",
        "a 1-D float32 or float64 numpy array in native byte order",
        x,
    ))
}

/// Adds this file's functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(transform_points, m)?)?;
    m.add_function(wrap_pyfunction!(transform_vectors, m)?)?;
    m.add_function(wrap_pyfunction!(transform_xyz, m)?)?;
    Ok(())
}
