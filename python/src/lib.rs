//! `dualquat._native`: the Python extension module of the `dualquat` package.
//!
//! This crate provides the bindings only; every computation is the `dualquat` crate's, through
//! its public API. Its files, one concern each:
//!
//! - `lib.rs`: the module, the mapping of the crate's errors to Python exceptions, `order=`.
//! - `arrays.rs`: how a numpy array lies in memory, and the slices over it (all the `unsafe`).
//! - `dq.rs`: dual quaternions from and to arrays; the batch algebra (`multiply`, `inverse`,
//!   `sclerp`, `from_matrix`, `to_matrix`, `from_screw`, `to_screw`, ...).
//! - `points.rs`: `transform_points`, `transform_vectors`, `transform_xyz`.
//! - `files.rs`: `transform_file`.
//! - `skin.rs`: the `Skin` class (LBS and DQS from arrays).
//! - `kin.rs`: the `Chain` and `IkResult` classes (URDF or screws; FK, Jacobians, IK).
//! - `bench.rs`: `_engine_seconds`, the engine's own time of a call, for `benches/bench.py`.
//!
//! Every engine call runs with the GIL released (`Python::detach`); rayon's global pool (the
//! engine's threads) honours `RAYON_NUM_THREADS`. No function panics on input: every refusal
//! is a Python exception carrying the crate's message.

mod arrays;
mod bench;
mod dq;
mod files;
mod kin;
mod points;
mod skin;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

/// The memory order of the eight components of a dual quaternion in an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Order {
    /// `[rw, rx, ry, rz, dw, dx, dy, dz]`: pytransform3d, dqrobotics, the source document.
    Wxyz,
    /// `[rx, ry, rz, rw, dx, dy, dz, dw]`: glam, scipy (scalar-last).
    Xyzw,
}

impl Order {
    /// Parses the `order=` keyword.
    pub(crate) fn parse(s: &str) -> PyResult<Self> {
        match s {
            "wxyz" => Ok(Order::Wxyz),
            "xyzw" => Ok(Order::Xyzw),
            _ => Err(PyValueError::new_err(format!(
                "order must be \"wxyz\" (w first: pytransform3d, dqrobotics) or \"xyzw\" \
                 (w last: glam, scipy), got {s:?}"
            ))),
        }
    }
}

/// The crate's engine error as a `ValueError` with its message.
pub(crate) fn engine_err(e: dualquat::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// numpy's borrow refusal (an array already borrowed by a running call, overlapping the
/// output, or read-only) as a `ValueError` naming the argument.
pub(crate) fn borrow_err(what: &str, e: numpy::BorrowError) -> PyErr {
    match e {
        numpy::BorrowError::NotWriteable => {
            PyValueError::new_err(format!("{what} is read-only (its WRITEABLE flag is off)"))
        }
        _ => PyValueError::new_err(format!(
            "{what} shares memory with another array of this call (or one in use by a running \
             call): pass out=points for an in-place transform, or a separate out array"
        )),
    }
}

/// A `TypeError` naming what was expected and what came.
pub(crate) fn type_err(what: &str, expected: &str, got: &Bound<'_, PyAny>) -> PyErr {
    let kind = got
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    PyTypeError::new_err(format!("{what} must be {expected}, got {kind}"))
}

/// numpy's functions used for copies, looked up once.
pub(crate) struct Numpy {
    /// `numpy.array`
    pub(crate) array: Py<PyAny>,
    /// `numpy.copyto`
    pub(crate) copyto: Py<PyAny>,
    /// `numpy.asarray`
    pub(crate) asarray: Py<PyAny>,
    /// `numpy.float64`
    pub(crate) float64: Py<PyAny>,
}

static NUMPY: PyOnceLock<Numpy> = PyOnceLock::new();

/// The cached numpy functions.
pub(crate) fn numpy(py: Python<'_>) -> PyResult<&Numpy> {
    NUMPY.get_or_try_init(py, || {
        let np = py.import("numpy")?;
        Ok(Numpy {
            array: np.getattr("array")?.unbind(),
            copyto: np.getattr("copyto")?.unbind(),
            asarray: np.getattr("asarray")?.unbind(),
            float64: np.getattr("float64")?.unbind(),
        })
    })
}

/// Threads the engine splits large calls across: rayon's global pool, sized by
/// `RAYON_NUM_THREADS` when it is set before the first call, else one per core.
#[pyfunction]
fn num_threads() -> usize {
    rayon::current_num_threads()
}

/// The SIMD backend the f32 engine runs on (`"avx512"`, `"avx2"`, `"portable"` or
/// `"reference"`): the best this CPU has, or `DUALQUAT_BACKEND` when set to an available one.
#[pyfunction]
fn backend() -> String {
    dualquat::Engine::new().backend().to_string()
}

/// The Python module `dualquat._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(backend, m)?)?;
    points::register(m)?;
    dq::register(m)?;
    files::register(m)?;
    skin::register(m)?;
    kin::register(m)?;
    bench::register(m)?;
    Ok(())
}
