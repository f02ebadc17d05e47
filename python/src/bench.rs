//! `_engine_seconds`: the Rust engine's own time for the call `transform_points` makes (in
//! place, into `out=`, into a new array), for `benches/bench.py` (the binding's overhead is
//! the difference). Not part of the API.

use crate::dq::{read_dqs, Motion};
use crate::{borrow_err, engine_err, Order};
use dualquat::Engine;
use glam::DVec3;
use numpy::{PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::time::Instant;

/// Median seconds of `reps` calls of the engine call that `transform_points` makes on a
/// C-order (n, 3) float64 array, timed in Rust with the GIL released: `mode` "in_place"
/// (`Engine::transform_dvec3s_in_place` on `points`), "out" (`Engine::transform_dvec3s` from
/// `points` into `out`, an array like it) or "new" (`transform_dvec3s` into a fresh zeroed
/// `Vec`, allocated and freed inside each timed call, as a new result array is).
#[pyfunction]
#[pyo3(signature = (dq, points, reps, *, mode = "in_place", out = None, order = "wxyz"))]
fn _engine_seconds(
    py: Python<'_>,
    dq: &Bound<'_, PyAny>,
    points: &Bound<'_, PyAny>,
    reps: usize,
    mode: &str,
    out: Option<&Bound<'_, PyAny>>,
    order: &str,
) -> PyResult<f64> {
    let Motion::One(q) = read_dqs(dq, Order::parse(order)?, "dq")? else {
        return Err(PyValueError::new_err("one dual quaternion"));
    };
    let c_order = || PyTypeError::new_err("points and out must be C-order (n, 3) float64 arrays");
    let a = points.cast::<PyArray2<f64>>().map_err(|_| c_order())?;
    let mut w = a.try_readwrite().map_err(|e| borrow_err("points", e))?;
    let s = w.as_slice_mut().map_err(|_| c_order())?;
    if s.len() % 3 != 0 {
        return Err(PyValueError::new_err("points must have shape (n, 3)"));
    }
    let v: &mut [DVec3] = bytemuck::cast_slice_mut(s);
    let e = Engine::new();
    let time = |f: &mut dyn FnMut() -> Result<(), dualquat::Error>| {
        let t = Instant::now();
        f().map(|_| t.elapsed().as_secs_f64())
    };
    let mut times = match mode {
        "in_place" => py.detach(|| {
            (0..reps.max(1))
                .map(|_| time(&mut || e.transform_dvec3s_in_place(&q, v)))
                .collect::<Result<Vec<f64>, _>>()
        }),
        "out" => {
            let o = out
                .ok_or_else(|| PyValueError::new_err("mode \"out\" needs out="))?
                .cast::<PyArray2<f64>>()
                .map_err(|_| c_order())?;
            let mut wo = o.try_readwrite().map_err(|e| borrow_err("out", e))?;
            let d: &mut [DVec3] =
                bytemuck::cast_slice_mut(wo.as_slice_mut().map_err(|_| c_order())?);
            let v: &[DVec3] = v;
            py.detach(|| {
                (0..reps.max(1))
                    .map(|_| time(&mut || e.transform_dvec3s(&q, v, d)))
                    .collect::<Result<Vec<f64>, _>>()
            })
        }
        "new" => {
            let v: &[DVec3] = v;
            py.detach(|| {
                (0..reps.max(1))
                    .map(|_| {
                        time(&mut || {
                            let mut d = vec![0.0f64; 3 * v.len()];
                            let r = e.transform_dvec3s(&q, v, bytemuck::cast_slice_mut(&mut d));
                            std::hint::black_box(&d);
                            r
                        })
                    })
                    .collect::<Result<Vec<f64>, _>>()
            })
        }
        _ => {
            return Err(PyValueError::new_err(
                "mode must be \"in_place\", \"out\" or \"new\"",
            ))
        }
    }
    .map_err(engine_err)?;
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// Adds this file's function to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_engine_seconds, m)?)?;
    Ok(())
}
