//! Dual quaternions from and to numpy arrays, and the batch algebra on them.
//!
//! This file provides the array readers every function uses ([`read`], [`read_dqs`]: any
//! array-like, converted to f64 once), numpy-style broadcasting over one batch dimension
//! ([`broadcast`], [`F64s::row`]), the one loop every function runs ([`map_batch`] over
//! [`per_dq`]'s or a broadcast's elements, then [`outputs`] cutting each result into its
//! arrays), and the Python functions `multiply`, `inverse`, `normalize`, `sclerp`, `from_matrix`,
//! `to_matrix`, `from_rotation_translation`, `to_rotation_translation`, `from_screw` and
//! `to_screw`. Each is the crate's f64 algebra (`DDualQuat`) per element, with the GIL
//! released and rayon's threads for large batches.

use crate::{numpy as np, Order};
use dualquat::{DDualQuat, DLine, DScrew, Dual, DualQuat};
use glam::{DMat4, DQuat, DVec3};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// An f64 array read from an array-like: its elements in C order and its batch length
/// (`None` when it has no batch dimension).
pub(crate) struct F64s {
    pub(crate) vals: Vec<f64>,
    pub(crate) batch: Option<usize>,
    /// The argument was a float32 ndarray (its values are exact in `vals`, but carry float32
    /// rounding: checks of them use the f32 tolerances).
    pub(crate) f32: bool,
}

impl F64s {
    /// The `width` values of broadcast element `i` (element 0 when not batched or of length
    /// 1).
    #[inline]
    pub(crate) fn row(&self, i: usize, width: usize) -> &[f64] {
        &self.vals[width * at(self.batch, i)..][..width]
    }

    /// The elements: the batch length, or 1.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.batch.unwrap_or(1)
    }
}

fn shape_str(inner: &[usize]) -> String {
    let parts: Vec<String> = inner.iter().map(|d| d.to_string()).collect();
    match parts.len() {
        0 => "()".into(),
        1 => format!("({},)", parts[0]),
        _ => format!("({})", parts.join(", ")),
    }
}

fn batched_str(inner: &[usize]) -> String {
    let parts: Vec<String> = inner.iter().map(|d| d.to_string()).collect();
    if parts.is_empty() {
        "(n,)".into()
    } else {
        format!("(n, {})", parts.join(", "))
    }
}

/// Reads `obj` (an ndarray of any real dtype, a list, a number...) as f64 with trailing shape
/// `inner` and at most one batch dimension. Non-contiguous or unaligned arrays are copied
/// once by numpy; an object that is not numeric raises numpy's own `TypeError`/`ValueError`.
pub(crate) fn read(obj: &Bound<'_, PyAny>, inner: &[usize], what: &str) -> PyResult<F64s> {
    let py = obj.py();
    let f32 = obj.cast::<PyArrayDyn<f32>>().is_ok();
    let arr = match obj.cast::<PyArrayDyn<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let np = np(py)?;
            np.asarray
                .bind(py)
                .call1((obj, np.float64.bind(py)))?
                .cast_into::<PyArrayDyn<f64>>()
                .map_err(|_| {
                    PyValueError::new_err(format!("{what} could not be read as float64"))
                })?
        }
    };
    let shape = arr.shape().to_vec();
    let batch = if shape.len() == inner.len() && shape == inner {
        None
    } else if shape.len() == inner.len() + 1 && shape[1..] == *inner {
        Some(shape[0])
    } else {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape {} or {}, got {}",
            shape_str(inner),
            batched_str(inner),
            shape_str(&shape)
        )));
    };
    let ro = arr.try_readonly().map_err(|e| crate::borrow_err(what, e))?;
    let vals = match ro.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => {
            drop(ro);
            // A fresh copy: aligned and contiguous (an unaligned array, say one unpickled
            // from an out-of-band buffer, is already "contiguous" to ascontiguousarray).
            let c = np(py)?
                .array
                .bind(py)
                .call1((&arr,))?
                .cast_into::<PyArrayDyn<f64>>()?;
            let r = c.try_readonly().map_err(|e| crate::borrow_err(what, e))?;
            r.as_slice()
                .map_err(|_| {
                    PyValueError::new_err(format!("{what}: numpy gave no contiguous copy"))
                })?
                .to_vec()
        }
    };
    Ok(F64s { vals, batch, f32 })
}

/// One dual quaternion from 8 values in `order`.
#[inline]
pub(crate) fn dq_from(v: &[f64], order: Order) -> DDualQuat {
    let a: [f64; 8] = [v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]];
    match order {
        Order::Wxyz => DDualQuat::from_wxyz(a),
        Order::Xyzw => DDualQuat::from_array(a),
    }
}

/// 8 values in `order`.
#[inline]
pub(crate) fn dq_to(q: DDualQuat, order: Order) -> [f64; 8] {
    match order {
        Order::Wxyz => q.to_wxyz(),
        Order::Xyzw => q.to_array(),
    }
}

/// A unit quaternion from 4 values in `order` (w first or last), normalised.
fn quat_from(v: &[f64], order: Order) -> DQuat {
    let q = match order {
        Order::Wxyz => DQuat::from_xyzw(v[1], v[2], v[3], v[0]),
        Order::Xyzw => DQuat::from_xyzw(v[0], v[1], v[2], v[3]),
    };
    let len = q.length();
    if len > 0.0 && len.is_finite() {
        q / len
    } else {
        DQuat::from_xyzw(f64::NAN, f64::NAN, f64::NAN, f64::NAN)
    }
}

fn quat_to(q: DQuat, order: Order) -> [f64; 4] {
    match order {
        Order::Wxyz => [q.w, q.x, q.y, q.z],
        Order::Xyzw => [q.x, q.y, q.z, q.w],
    }
}

/// One motion for all points, or one per point.
pub(crate) enum Motion {
    /// The same dual quaternion for every point.
    One(DDualQuat),
    /// Dual quaternion `i` for point `i`.
    Many(Vec<DDualQuat>),
}

/// Reads an (8,) or (n, 8) dual quaternion argument in `order`.
pub(crate) fn read_dqs(obj: &Bound<'_, PyAny>, order: Order, what: &str) -> PyResult<Motion> {
    let a = read(obj, &[8], what)?;
    Ok(match a.batch {
        None | Some(1) => Motion::One(dq_from(&a.vals, order)),
        Some(_) => Motion::Many(dqs_of(&a, order)),
    })
}

/// Every dual quaternion of an (8,) / (n, 8) argument.
pub(crate) fn dqs_of(a: &F64s, order: Order) -> Vec<DDualQuat> {
    a.vals.chunks_exact(8).map(|c| dq_from(c, order)).collect()
}

/// The batch length of arguments with these batch lengths (numpy broadcasting over one
/// dimension: equal lengths, or 1), `None` when none is batched.
pub(crate) fn broadcast(lens: &[Option<usize>]) -> PyResult<Option<usize>> {
    let mut out: Option<usize> = None;
    for &l in lens.iter().flatten() {
        out = match out {
            None => Some(l),
            Some(o) if o == l || l == 1 => Some(o),
            Some(1) => Some(l),
            Some(o) => {
                return Err(PyValueError::new_err(format!(
                    "batch lengths {o} and {l} do not broadcast (they must be equal, or 1)"
                )))
            }
        };
    }
    Ok(out)
}

/// The index into an argument of batch length `b` for output element `i`.
#[inline]
pub(crate) fn at(b: Option<usize>, i: usize) -> usize {
    match b {
        Some(n) if n > 1 => i,
        _ => 0,
    }
}

/// Output element `i` (`K` values) for `i < n`, in parallel for large batches, GIL released.
pub(crate) fn map_batch<const K: usize>(
    py: Python<'_>,
    n: usize,
    f: impl Fn(usize) -> [f64; K] + Sync + Send,
) -> Vec<f64> {
    py.detach(|| {
        let mut out = vec![0.0f64; n * K];
        out.par_chunks_mut(K)
            .with_min_len(2048)
            .enumerate()
            .for_each(|(i, c)| c.copy_from_slice(&f(i)));
        out
    })
}

/// `f` of each dual quaternion of the (8,) / (n, 8) argument `obj` (named `what`) read in
/// `order`, `K` values each; and the argument's batch length. The shared body of every
/// function of one dual-quaternion argument.
fn per_dq<const K: usize>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    order: Order,
    what: &str,
    f: impl Fn(DDualQuat) -> [f64; K] + Sync + Send,
) -> PyResult<(Vec<f64>, Option<usize>)> {
    let a = read(obj, &[8], what)?;
    let v = map_batch(py, a.len(), |i| f(dq_from(a.row(i, 8), order)));
    Ok((v, a.batch))
}

/// An output array of shape `[n] + inner` (or `inner` when `batch` is `None`).
pub(crate) fn out_array<'py>(
    py: Python<'py>,
    vals: Vec<f64>,
    batch: Option<usize>,
    inner: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut dims: Vec<usize> = batch.into_iter().collect();
    dims.extend_from_slice(inner);
    Ok(PyArray1::from_vec(py, vals).reshape(dims)?.into_any())
}

/// The arrays of shapes `[n] + inner` in `inners`, cut from rows of `vals` that hold each
/// output's values one after another (`vals.len()` is the batch length times their sum).
pub(crate) fn outputs<'py>(
    py: Python<'py>,
    vals: &[f64],
    batch: Option<usize>,
    inners: &[&[usize]],
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let widths: Vec<usize> = inners.iter().map(|s| s.iter().product()).collect();
    let row: usize = widths.iter().sum();
    let n = batch.unwrap_or(1);
    let mut cols: Vec<Vec<f64>> = widths.iter().map(|w| Vec::with_capacity(w * n)).collect();
    if row > 0 {
        for r in vals.chunks_exact(row) {
            let mut at = 0;
            for (c, w) in cols.iter_mut().zip(&widths) {
                c.extend_from_slice(&r[at..at + w]);
                at += w;
            }
        }
    }
    cols.into_iter()
        .zip(inners)
        .map(|(c, inner)| out_array(py, c, batch, inner))
        .collect()
}

/// `a * b` per element (`a` after `b`: `multiply(a, b)` applied to a point is `a(b(p))`).
#[pyfunction]
#[pyo3(signature = (a, b, *, order = "wxyz"))]
fn multiply<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (a, b) = (read(a, &[8], "a")?, read(b, &[8], "b")?);
    let batch = broadcast(&[a.batch, b.batch])?;
    let v = map_batch(py, batch.unwrap_or(1), |i| {
        dq_to(
            dq_from(a.row(i, 8), order) * dq_from(b.row(i, 8), order),
            order,
        )
    });
    out_array(py, v, batch, &[8])
}

/// The general inverse (source 4.6; the conjugate for unit dual quaternions).
#[pyfunction]
#[pyo3(signature = (a, *, order = "wxyz"))]
fn inverse<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (v, batch) = per_dq(py, a, order, "a", |q| dq_to(q.inverse(), order))?;
    out_array(py, v, batch, &[8])
}

/// Divides by the dual-number norm (unit real part, real ⟂ dual).
#[pyfunction]
#[pyo3(signature = (a, *, order = "wxyz"))]
fn normalize<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (v, batch) = per_dq(py, a, order, "a", |q| dq_to(q.normalize(), order))?;
    out_array(py, v, batch, &[8])
}

/// Screw linear interpolation `a (a⁻¹ b)^t`, shortest path; inputs normalised first.
#[pyfunction]
#[pyo3(signature = (a, b, t, *, order = "wxyz"))]
fn sclerp<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (a, b, t) = (read(a, &[8], "a")?, read(b, &[8], "b")?, read(t, &[], "t")?);
    let batch = broadcast(&[a.batch, b.batch, t.batch])?;
    let v = map_batch(py, batch.unwrap_or(1), |i| {
        let x = dq_from(a.row(i, 8), order).normalize();
        let y = dq_from(b.row(i, 8), order).normalize();
        dq_to(x.sclerp(y, t.row(i, 1)[0]), order)
    });
    out_array(py, v, batch, &[8])
}

/// A (4, 4) matrix (row-major as numpy holds it) as glam's column-major `DMat4`.
fn mat4_from(v: &[f64]) -> DMat4 {
    let mut a = [0.0; 16];
    a.copy_from_slice(&v[..16]);
    DMat4::from_cols_array(&a).transpose()
}

/// Why matrix `m` (`f32`: read from a float32 array) is not a rigid motion, or `None`. A
/// float64 matrix is checked in f64 within [`DDualQuat::RIGID_EPSILON`] (1e-9); a float32
/// one in f32 within [`DualQuat::RIGID_EPSILON`] (1e-4, what float32 storage of a rotation
/// computed in float32 carries), since its values cannot be orthonormal to 1e-9.
fn not_rigid(m: &DMat4, f32: bool) -> Option<String> {
    let (split, eps) = if f32 {
        let r = DualQuat::try_split_mat4(m.as_mat4()).map(|(s, _)| f64::from(s));
        (r, f64::from(DualQuat::RIGID_EPSILON))
    } else {
        (
            DDualQuat::try_split_mat4(m).map(|(s, _)| s),
            DDualQuat::RIGID_EPSILON,
        )
    };
    match split {
        Err(e) => Some(e.to_string()),
        Ok(s) if (s - 1.0).abs() > eps => Some(format!(
            "the matrix has a scale of {s} (a rigid motion has 1)"
        )),
        Ok(_) => None,
    }
}

/// The rigid motions of the (4, 4) / (n, 4, 4) argument `a` (each the nearest rotation of
/// its f64 values), or the `ValueError` naming the first matrix that is not one.
pub(crate) fn rigid_matrices(py: Python<'_>, a: &F64s, what: &str) -> PyResult<Vec<DDualQuat>> {
    let n = a.len();
    // Checked first, so a refusal names the first bad matrix.
    let bad = py.detach(|| {
        (0..n).find_map(|i| not_rigid(&mat4_from(a.row(i, 16)), a.f32).map(|why| (i, why)))
    });
    if let Some((i, why)) = bad {
        let at = if a.batch.is_some() {
            format!("{what} {i}")
        } else {
            format!("the {what}")
        };
        return Err(PyValueError::new_err(format!(
            "{at} is not a rigid motion: {why}"
        )));
    }
    Ok(py.detach(|| {
        (0..n)
            .into_par_iter()
            .with_min_len(2048)
            .map(|i| DDualQuat::from_mat4(mat4_from(a.row(i, 16))))
            .collect()
    }))
}

/// Rigid 4x4 matrices to dual quaternions; anything else is a `ValueError` naming the matrix.
#[pyfunction]
#[pyo3(signature = (m, *, order = "wxyz"))]
fn from_matrix<'py>(
    py: Python<'py>,
    m: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let a = read(m, &[4, 4], "m")?;
    let qs = rigid_matrices(py, &a, "matrix")?;
    let v = map_batch(py, qs.len(), |i| dq_to(qs[i], order));
    out_array(py, v, a.batch, &[8])
}

/// Dual quaternions to 4x4 homogeneous matrices (rotation, translation; last row 0 0 0 1).
#[pyfunction]
#[pyo3(signature = (dq, *, order = "wxyz"))]
fn to_matrix<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (v, batch) = per_dq(py, dq, order, "dq", |q| {
        q.to_mat4().transpose().to_cols_array()
    })?;
    out_array(py, v, batch, &[4, 4])
}

/// From a rotation quaternion (normalised here) and a translation: "rotate, then translate".
#[pyfunction]
#[pyo3(signature = (q, t, *, order = "wxyz"))]
fn from_rotation_translation<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let (q, t) = (read(q, &[4], "q")?, read(t, &[3], "t")?);
    let batch = broadcast(&[q.batch, t.batch])?;
    if let Some(i) = (0..q.vals.len() / 4).find(|&i| {
        let l = DQuat::from_slice(&q.vals[4 * i..]).length();
        !(l > 0.0 && l.is_finite())
    }) {
        return Err(PyValueError::new_err(format!(
            "quaternion {i} is zero or not finite: it has no rotation"
        )));
    }
    let v = map_batch(py, batch.unwrap_or(1), |i| {
        let r = quat_from(q.row(i, 4), order);
        let tr = DVec3::from_slice(t.row(i, 3));
        dq_to(DDualQuat::from_rotation_translation(r, tr), order)
    });
    out_array(py, v, batch, &[8])
}

/// `(q, t)`: the rotation quaternion (in `order`) and the translation of each dual quaternion.
#[pyfunction]
#[pyo3(signature = (dq, *, order = "wxyz"))]
fn to_rotation_translation<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let order = Order::parse(order)?;
    let (v, batch) = per_dq(py, dq, order, "dq", |q| {
        let [q0, q1, q2, q3] = quat_to(q.rotation(), order);
        let t = q.translation();
        [q0, q1, q2, q3, t.x, t.y, t.z]
    })?;
    let mut o = outputs(py, &v, batch, &[&[4], &[3]])?.into_iter();
    Ok((o.next().unwrap(), o.next().unwrap()))
}

/// The screw displacement: `angle` about the line through `point` along `direction`, and
/// `displacement` along it (the source document's θ + ε d about n + ε m). Arrays broadcast.
#[pyfunction]
#[pyo3(signature = (direction, point, angle, displacement, *, order = "wxyz"))]
fn from_screw<'py>(
    py: Python<'py>,
    direction: &Bound<'py, PyAny>,
    point: &Bound<'py, PyAny>,
    angle: &Bound<'py, PyAny>,
    displacement: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let order = Order::parse(order)?;
    let n_ = read(direction, &[3], "direction")?;
    let p = read(point, &[3], "point")?;
    let th = read(angle, &[], "angle")?;
    let d = read(displacement, &[], "displacement")?;
    let batch = broadcast(&[n_.batch, p.batch, th.batch, d.batch])?;
    if let Some(i) = (0..n_.vals.len() / 3).find(|&i| {
        let v = DVec3::from_slice(&n_.vals[3 * i..]);
        !(v.length() > 0.0 && v.is_finite())
    }) {
        return Err(PyValueError::new_err(format!(
            "direction {i} is zero or not finite: it has no screw axis"
        )));
    }
    let v = map_batch(py, batch.unwrap_or(1), |i| {
        let dir = DVec3::from_slice(n_.row(i, 3));
        let pt = DVec3::from_slice(p.row(i, 3));
        let q = match DLine::try_from_point_direction(pt, dir) {
            Some(axis) => DDualQuat::from_screw(DScrew::new(
                axis,
                Dual::new(th.row(i, 1)[0], d.row(i, 1)[0]),
            )),
            // A non-finite point (the direction was checked): NaN, never a wrong motion.
            None => DDualQuat::from_array([f64::NAN; 8]),
        };
        dq_to(q, order)
    });
    out_array(py, v, batch, &[8])
}

/// `(direction, moment, angle, displacement)` of each motion's screw, θ in [0, π].
#[pyfunction]
#[pyo3(signature = (dq, *, order = "wxyz"))]
#[allow(clippy::type_complexity)]
fn to_screw<'py>(
    py: Python<'py>,
    dq: &Bound<'py, PyAny>,
    order: &str,
) -> PyResult<(
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
)> {
    let order = Order::parse(order)?;
    let (v, batch) = per_dq(py, dq, order, "dq", |q| {
        let s = q.to_screw();
        let (dir, m) = (s.axis.direction(), s.axis.moment());
        [
            dir.x,
            dir.y,
            dir.z,
            m.x,
            m.y,
            m.z,
            s.angle.real,
            s.angle.dual,
        ]
    })?;
    let mut o = outputs(py, &v, batch, &[&[3], &[3], &[], &[]])?.into_iter();
    let mut next = || o.next().unwrap();
    Ok((next(), next(), next(), next()))
}

/// Adds this file's functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(multiply, m)?)?;
    m.add_function(wrap_pyfunction!(inverse, m)?)?;
    m.add_function(wrap_pyfunction!(normalize, m)?)?;
    m.add_function(wrap_pyfunction!(sclerp, m)?)?;
    m.add_function(wrap_pyfunction!(from_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(from_rotation_translation, m)?)?;
    m.add_function(wrap_pyfunction!(to_rotation_translation, m)?)?;
    m.add_function(wrap_pyfunction!(from_screw, m)?)?;
    m.add_function(wrap_pyfunction!(to_screw, m)?)?;
    Ok(())
}
