//! The `Chain` and `IkResult` classes: the crate's kinematics (`dualquat::kinematics`) on
//! numpy arrays.
//!
//! A `Chain` is built from a URDF (a file or its text, with base and tip link names) or from
//! screws (the home pose and one screw axis a joint, modern_robotics' `M` and `Slist.T`).
//! Its methods take one configuration `(n,)` or a batch `(m, n)` and return numpy arrays:
//! `fk` (poses as dual quaternions in `order`), `jacobian_space` / `jacobian_body`
//! (`(6, n)` / `(m, 6, n)`, rows `[ωx, ωy, ωz, vx, vy, vz]`), `ik` (the crate's
//! Levenberg-Marquardt with its options) and the helpers around them (`link_frames`,
//! `clamp`, `within_limits`, `random_configurations`). Batches of float64 go through the
//! crate's f64 `*_many` calls (split across rayon's threads); a float32 `(m, n)` batch of
//! `fk` / `jacobian_space` through its f32 SIMD batch kernel (`fk_batch`,
//! `jacobian_space_batch`). Every crate call runs with the GIL released.

use crate::dq::{dq_from, dq_to, map_batch, out_array, read, rigid_matrices, F64s};
use crate::{numpy as np, Order};
use dualquat::kinematics::{
    BatchJacobians, Chain as RustChain, IkOptions, IkSolution, Joint, JointKind, KinematicsError,
    SplitMix64,
};
use dualquat::{DDualQuat, DTwist, DualQuats, Engine};
use glam::DVec3;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Duration;

/// The crate's kinematics error as the Python exception a user expects: `FileNotFoundError`,
/// `PermissionError`, `OSError` for a URDF file that cannot be read, `ValueError` for
/// everything refused (the crate's message names the joint, link or argument).
fn kin_err(e: KinematicsError) -> PyErr {
    let msg = e.to_string();
    match &e {
        KinematicsError::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        _ => PyValueError::new_err(msg),
    }
}

/// Poses given as dual quaternions `(8,)` / `(m, 8)` in `order`, or as rigid homogeneous
/// matrices `(4, 4)` / `(m, 4, 4)` (told apart by the trailing shape); and the batch length.
fn poses(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    order: Order,
    what: &str,
) -> PyResult<(Vec<DDualQuat>, Option<usize>)> {
    let np = np(py)?;
    let arr = np.asarray.bind(py).call1((obj,))?;
    let shape = arr
        .cast::<PyUntypedArray>()
        .map(|a| a.shape().to_vec())
        .unwrap_or_default();
    let matrix = shape.len() >= 2 && shape[shape.len() - 2..] == [4, 4];
    if matrix {
        let a = read(obj, &[4, 4], what)?;
        return Ok((rigid_matrices(py, &a, what)?, a.batch));
    }
    let a = read(obj, &[8], what).map_err(|_| {
        PyValueError::new_err(format!(
            "{what} must be a dual quaternion (8,) / (m, 8) or a homogeneous matrix (4, 4) / \
             (m, 4, 4), got shape {shape:?}"
        ))
    })?;
    let qs = a.vals.chunks_exact(8).map(|c| dq_from(c, order)).collect();
    Ok((qs, a.batch))
}

/// Joint values `(n,)` or `(m, n)` for a chain of `n` joints.
fn configs(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<F64s> {
    read(obj, &[n], what)
}

/// A joint type from its name.
fn kind_named(s: &str, pitch: f64) -> PyResult<JointKind> {
    Ok(match s {
        "revolute" => JointKind::Revolute,
        "continuous" => JointKind::Continuous,
        "prismatic" => JointKind::Prismatic,
        "helical" => JointKind::Helical { pitch },
        _ => {
            return Err(PyValueError::new_err(format!(
                "joint type must be \"revolute\", \"continuous\", \"prismatic\" or \"helical\", \
                 got {s:?}"
            )))
        }
    })
}

/// The type a screw axis implies: `ω = 0` prismatic; `ω · v = 0` (within 1e-9) revolute, or
/// continuous when both limits are infinite; else helical of pitch `ω · v` (`|ω| = 1`).
fn kind_of(s: &DTwist, lower: f64, upper: f64) -> JointKind {
    if s.angular == DVec3::ZERO {
        return JointKind::Prismatic;
    }
    let pitch = s.angular.dot(s.linear);
    if pitch.abs() <= 1e-9 * (1.0 + s.linear.length()) {
        if lower == f64::NEG_INFINITY && upper == f64::INFINITY {
            JointKind::Continuous
        } else {
            JointKind::Revolute
        }
    } else {
        JointKind::Helical { pitch }
    }
}

/// Per-joint values of an optional argument: `n` values, or `default` for each.
fn per_joint(
    obj: Option<&Bound<'_, PyAny>>,
    n: usize,
    what: &str,
    default: f64,
) -> PyResult<Vec<f64>> {
    match obj {
        None => Ok(vec![default; n]),
        Some(o) => {
            let a = read(o, &[], what)?;
            match a.batch {
                Some(k) if k == n => Ok(a.vals),
                None => Ok(vec![a.vals[0]; n]),
                Some(k) => Err(PyValueError::new_err(format!(
                    "{what} must have one value a joint ({n}), got {k}"
                ))),
            }
        }
    }
}

/// A serial robot arm: joints with screw axes, limits and names, and the tip's home pose (see
/// the stub file).
#[pyclass(module = "dualquat", frozen, name = "Chain")]
pub(crate) struct Chain {
    chain: RustChain,
}

/// The outcome of an IK solve (see the stub file): scalars for one target, arrays for many.
#[pyclass(module = "dualquat", frozen, get_all, name = "IkResult")]
pub(crate) struct IkResult {
    q: Py<PyAny>,
    success: Py<PyAny>,
    iterations: Py<PyAny>,
    restarts: Py<PyAny>,
    position_error: Py<PyAny>,
    rotation_error: Py<PyAny>,
}

#[pymethods]
impl IkResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let r = |o: &Py<PyAny>| -> PyResult<String> { Ok(o.bind(py).repr()?.to_string()) };
        Ok(format!(
            "IkResult(success={}, iterations={}, restarts={}, position_error={}, \
             rotation_error={}, q={})",
            r(&self.success)?,
            r(&self.iterations)?,
            r(&self.restarts)?,
            r(&self.position_error)?,
            r(&self.rotation_error)?,
            r(&self.q)?
        ))
    }
}

/// The poses of a batch as an `(m, 8)` (or `(8,)`) float64 array in `order`.
fn pose_array<'py>(
    py: Python<'py>,
    qs: &[DDualQuat],
    batch: Option<usize>,
    order: Order,
) -> PyResult<Bound<'py, PyAny>> {
    let v = map_batch(py, qs.len(), |i| dq_to(qs[i], order));
    out_array(py, v, batch, &[8])
}

/// The f32 engine's joint columns of an `(m, n)` batch (joint `j`'s values over the
/// configurations).
fn f32_columns(a: &F64s, n: usize) -> Vec<Vec<f32>> {
    let m = a.len();
    (0..n)
        .map(|j| (0..m).map(|i| a.vals[i * n + j] as f32).collect())
        .collect()
}

/// The poses of a `DualQuats` as an `(m, 8)` float32 array in `order`.
fn f32_poses<'py>(py: Python<'py>, out: &DualQuats, order: Order) -> PyResult<Bound<'py, PyAny>> {
    // glam order in the SoA columns: real x y z w, dual x y z w
    let perm: [usize; 8] = match order {
        Order::Wxyz => [3, 0, 1, 2, 7, 4, 5, 6],
        Order::Xyzw => [0, 1, 2, 3, 4, 5, 6, 7],
    };
    let m = out.len();
    let cols: [&[f32]; 8] = std::array::from_fn(|k| out.column(perm[k]));
    let mut v = Vec::with_capacity(8 * m);
    for i in 0..m {
        v.extend(cols.iter().map(|c| c[i]));
    }
    Ok(PyArray1::from_vec(py, v).reshape([m, 8])?.into_any())
}

/// Jacobians as `(6, n)` (or `(m, 6, n)`) row-major values.
fn jacobian_rows(cols: &[DTwist]) -> impl Iterator<Item = f64> + '_ {
    (0..6).flat_map(move |r| cols.iter().map(move |c| c.to_array()[r]))
}

impl Chain {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Screw axes as an `(n, 6)` array of rows `[ω, v]`.
    fn screws_array<'py>(
        &self,
        py: Python<'py>,
        screws: Vec<DTwist>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let v = screws.iter().flat_map(|s| s.to_array()).collect();
        out_array(py, v, Some(self.dof()), &[6])
    }

    /// FK or Jacobians in f32 through the engine's batch kernel, for an `(m, n)` float32
    /// batch: `(poses (m, 8) float32, jacobians (m, 6, n) float32 or None)`.
    fn f32_batch<'py>(
        &self,
        py: Python<'py>,
        a: &F64s,
        order: Order,
        jac: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, PyAny>>)> {
        let n = self.dof();
        let m = a.len();
        let cols = f32_columns(a, n);
        let refs: Vec<&[f32]> = cols.iter().map(|c| &c[..]).collect();
        let mut out = DualQuats::zeros(m);
        let e = Engine::new();
        if !jac {
            py.detach(|| self.chain.fk_batch(&e, &refs, &mut out))
                .map_err(kin_err)?;
            return Ok((f32_poses(py, &out, order)?, None));
        }
        let mut j = BatchJacobians::zeros(n, m).map_err(kin_err)?;
        py.detach(|| self.chain.jacobian_space_batch(&e, &refs, &mut out, &mut j))
            .map_err(kin_err)?;
        let mut v = vec![0.0f32; m * 6 * n];
        for r in 0..6 {
            for c in 0..n {
                let col = j.column(r, c);
                for (i, x) in col.iter().enumerate() {
                    v[i * 6 * n + r * n + c] = *x;
                }
            }
        }
        let jarr = PyArray1::from_vec(py, v).reshape([m, 6, n])?.into_any();
        Ok((f32_poses(py, &out, order)?, Some(jarr)))
    }

    /// Space or body Jacobians of one configuration or many, in f64.
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        body: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof();
        let a = configs(q, n, "q")?;
        if a.f32 && a.batch.is_some() && !body {
            let (_, j) = self.f32_batch(py, &a, Order::Wxyz, true)?;
            return Ok(j.expect("asked for Jacobians"));
        }
        let c = &self.chain;
        let js = py
            .detach(|| {
                if body {
                    c.jacobian_body_many(&a.vals)
                } else {
                    c.jacobian_space_many(&a.vals)
                }
            })
            .map_err(kin_err)?;
        let v: Vec<f64> = js.iter().flat_map(|j| jacobian_rows(j.columns())).collect();
        out_array(py, v, a.batch, &[6, n])
    }
}

#[pymethods]
impl Chain {
    /// The chain from a URDF: `source` a path (str or os.PathLike) or the XML text itself (a
    /// str whose first non-blank character is `<`); `base` / `tip` link names (default: the
    /// root link, and the one deepest link below the base).
    #[staticmethod]
    #[pyo3(signature = (source, base = None, tip = None))]
    fn from_urdf(
        py: Python<'_>,
        source: &Bound<'_, PyAny>,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> PyResult<Self> {
        let chain = if let Ok(s) = source.cast::<PyString>() {
            let s = s.to_str()?;
            if s.trim_start().starts_with('<') {
                py.detach(|| RustChain::from_urdf(s, base, tip))
            } else {
                let p = PathBuf::from(s);
                py.detach(|| RustChain::from_urdf_file(&p, base, tip))
            }
        } else {
            let p: PathBuf = source.extract().map_err(|_| {
                crate::type_err("source", "a path (str or os.PathLike) or URDF text", source)
            })?;
            py.detach(|| RustChain::from_urdf_file(&p, base, tip))
        }
        .map_err(kin_err)?;
        Ok(Self { chain })
    }

    /// The chain of screw axes `screws` `(n, 6)` (rows `[ωx, ωy, ωz, vx, vy, vz]` in the base
    /// frame at home; modern_robotics' `Slist.T`) whose tip is at `home` when every joint is 0
    /// (a dual quaternion `(8,)` in `order` or a rigid `(4, 4)` matrix, modern_robotics' `M`).
    #[staticmethod]
    #[pyo3(signature = (home, screws, *, lower = None, upper = None, names = None, kinds = None, order = "wxyz"))]
    #[allow(clippy::too_many_arguments)]
    fn from_screws(
        py: Python<'_>,
        home: &Bound<'_, PyAny>,
        screws: &Bound<'_, PyAny>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        names: Option<Vec<String>>,
        kinds: Option<Vec<String>>,
        order: &str,
    ) -> PyResult<Self> {
        let order = Order::parse(order)?;
        let (h, hb) = poses(py, home, order, "home")?;
        if hb.is_some() {
            return Err(PyValueError::new_err(
                "home must be one pose, (8,) or (4, 4)",
            ));
        }
        let s = read(screws, &[6], "screws")?;
        let n = match s.batch {
            Some(n) => n,
            None => {
                return Err(PyValueError::new_err(
                    "screws must have shape (n, 6): one row [wx, wy, wz, vx, vy, vz] a joint \
                     (modern_robotics' Slist is (6, n): pass Slist.T)",
                ))
            }
        };
        let lo = per_joint(lower, n, "lower", f64::NEG_INFINITY)?;
        let hi = per_joint(upper, n, "upper", f64::INFINITY)?;
        let names = names.unwrap_or_else(|| (1..=n).map(|i| format!("joint{i}")).collect());
        if names.len() != n {
            return Err(PyValueError::new_err(format!(
                "names must have one name a joint ({n}), got {}",
                names.len()
            )));
        }
        if let Some(k) = &kinds {
            if k.len() != n {
                return Err(PyValueError::new_err(format!(
                    "kinds must have one type a joint ({n}), got {}",
                    k.len()
                )));
            }
        }
        let mut joints = Vec::with_capacity(n);
        for i in 0..n {
            let tw = DTwist::from_array(s.vals[6 * i..6 * i + 6].try_into().expect("6 values"));
            let kind = match &kinds {
                Some(k) => kind_named(&k[i], tw.angular.dot(tw.linear))?,
                None => kind_of(&tw, lo[i], hi[i]),
            };
            joints.push(Joint::new(names[i].clone(), kind, tw, lo[i], hi[i]).map_err(kin_err)?);
        }
        let chain = RustChain::new(joints, h[0]).map_err(kin_err)?;
        Ok(Self { chain })
    }

    /// Joints (degrees of freedom).
    #[getter]
    fn get_dof(&self) -> usize {
        self.dof()
    }

    fn __len__(&self) -> usize {
        self.dof()
    }

    /// Joint names, from the base.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain
            .joint_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// Joint types, from the base: "revolute", "continuous", "prismatic" or "helical".
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.chain
            .joints()
            .iter()
            .map(|j| j.kind().name())
            .collect()
    }

    /// Lower limits `(n,)` (radians or metres; -inf for continuous joints).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.chain.joints().iter().map(|j| j.lower()))
    }

    /// Upper limits `(n,)`.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.chain.joints().iter().map(|j| j.upper()))
    }

    /// The base link's name.
    #[getter]
    fn base_link(&self) -> String {
        self.chain.base_link().to_string()
    }

    /// The tip link's name.
    #[getter]
    fn tip_link(&self) -> String {
        self.chain.tip_link().to_string()
    }

    /// The names of the joints' child links, from the base.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.chain.link_names().to_vec()
    }

    /// The tip's pose at home (every joint 0), `(8,)` in `order`.
    #[pyo3(signature = (*, order = "wxyz"))]
    fn home<'py>(&self, py: Python<'py>, order: &str) -> PyResult<Bound<'py, PyAny>> {
        let order = Order::parse(order)?;
        out_array(py, dq_to(self.chain.home(), order).to_vec(), None, &[8])
    }

    /// The screw axes in the base frame at home, `(n, 6)` rows `[ω, v]`.
    fn space_screws<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.screws_array(py, self.chain.space_screws())
    }

    /// The screw axes in the tip frame at home, `(n, 6)` (modern_robotics' `Blist.T`).
    fn body_screws<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.screws_array(py, self.chain.body_screws())
    }

    /// The tip pose at `q` `(n,)` -> `(8,)`, or of each row of `(m, n)` -> `(m, 8)`, in
    /// `order`. float64 (any non-float32 input): the crate's f64 FK; a float32 `(m, n)` batch:
    /// its f32 SIMD kernel, float32 out.
    #[pyo3(signature = (q, *, order = "wxyz"))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        order: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let order = Order::parse(order)?;
        let a = configs(q, self.dof(), "q")?;
        if a.f32 && a.batch.is_some() {
            return Ok(self.f32_batch(py, &a, order, false)?.0);
        }
        let c = &self.chain;
        let ts = py.detach(|| c.fk_many(&a.vals)).map_err(kin_err)?;
        pose_array(py, &ts, a.batch, order)
    }

    /// The pose of every joint's child link at `q` `(n,)` -> `(n, 8)`; `(m, n)` ->
    /// `(m, n, 8)`.
    #[pyo3(signature = (q, *, order = "wxyz"))]
    fn link_frames<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        order: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let order = Order::parse(order)?;
        let n = self.dof();
        let a = configs(q, n, "q")?;
        let c = &self.chain;
        let frames: Vec<DDualQuat> = py
            .detach(|| {
                a.vals
                    .par_chunks(n.max(1))
                    .with_min_len(256)
                    .map(|q| c.link_frames(q))
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(kin_err)?
            .into_iter()
            .flatten()
            .collect();
        let v: Vec<f64> = frames.iter().flat_map(|f| dq_to(*f, order)).collect();
        let mut dims = vec![];
        dims.extend(a.batch);
        dims.extend([n, 8]);
        Ok(PyArray1::from_vec(py, v).reshape(dims)?.into_any())
    }

    /// The space Jacobian at `q`: `(6, n)`, or `(m, 6, n)` for `(m, n)` (a float32 batch
    /// through the f32 SIMD kernel, float32 out).
    fn jacobian_space<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.jacobians(py, q, false)
    }

    /// The body Jacobian at `q`: `(6, n)`, or `(m, 6, n)` (float64).
    fn jacobian_body<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.jacobians(py, q, true)
    }

    /// `q` clamped to the joint limits (same shape, float64).
    fn clamp<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof();
        let a = configs(q, n, "q")?;
        let joints = self.chain.joints();
        let v = a
            .vals
            .iter()
            .enumerate()
            .map(|(k, x)| joints[k % n.max(1)].clamp(*x))
            .collect();
        out_array(py, v, a.batch, &[n])
    }

    /// Whether each configuration is within the limits: a bool, or `(m,)` bools.
    fn within_limits<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof();
        let a = configs(q, n, "q")?;
        let ok: Vec<bool> = if n == 0 {
            vec![true; a.len()]
        } else {
            a.vals
                .chunks_exact(n)
                .map(|q| self.chain.within_limits(q).map_err(kin_err))
                .collect::<PyResult<_>>()?
        };
        match a.batch {
            None => Ok(pyo3::types::PyBool::new(py, ok[0]).to_owned().into_any()),
            Some(_) => Ok(PyArray1::from_vec(py, ok).into_any()),
        }
    }

    /// `m` configurations `(m, n)` drawn uniformly within the limits (continuous joints in
    /// [-pi, pi)) by the crate's seeded generator (the one IK restarts use).
    #[pyo3(signature = (m, *, seed = 1))]
    fn random_configurations<'py>(
        &self,
        py: Python<'py>,
        m: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut rng = SplitMix64::new(seed);
        let v: Vec<f64> = (0..m)
            .flat_map(|_| self.chain.random_configuration(&mut rng))
            .collect();
        out_array(py, v, Some(m), &[self.dof()])
    }

    /// Inverse kinematics: the joint values that put the tip at `target` (see the stub file).
    #[pyo3(signature = (
        target, *, seed = None, position_tolerance = 1e-6, rotation_tolerance = 1e-6,
        max_iterations = 1000, attempt_iterations = 40, max_time = Some(0.1),
        min_damping = 1e-9, random_seed = 1, order = "wxyz"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        seed: Option<&Bound<'py, PyAny>>,
        position_tolerance: f64,
        rotation_tolerance: f64,
        max_iterations: usize,
        attempt_iterations: usize,
        max_time: Option<f64>,
        min_damping: f64,
        random_seed: u64,
        order: &str,
    ) -> PyResult<IkResult> {
        let order = Order::parse(order)?;
        let n = self.dof();
        let (targets, batch) = poses(py, target, order, "target")?;
        let max_time = match max_time {
            None => None,
            Some(t) if t.is_finite() && t >= 0.0 => Some(Duration::from_secs_f64(t)),
            Some(t) => {
                return Err(PyValueError::new_err(format!(
                    "max_time must be a finite number of seconds >= 0 or None, got {t}"
                )))
            }
        };
        for (name, v) in [
            ("position_tolerance", position_tolerance),
            ("rotation_tolerance", rotation_tolerance),
            ("min_damping", min_damping),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(PyValueError::new_err(format!(
                    "{name} must be a finite number >= 0, got {v}"
                )));
            }
        }
        let opts = IkOptions {
            position_tolerance,
            rotation_tolerance,
            max_iterations,
            attempt_iterations,
            max_time,
            min_damping,
            seed: random_seed,
        };
        let seeds = match seed {
            None => None,
            Some(s) => {
                let a = configs(s, n, "seed")?;
                match (a.batch, batch) {
                    (None, None) => Some(a.vals),
                    // one seed for every target
                    (None, Some(m)) => Some(a.vals.repeat(m)),
                    (Some(k), Some(m)) if k == m => Some(a.vals),
                    (Some(k), _) => {
                        return Err(PyValueError::new_err(format!(
                            "seed must be one configuration (n,) or one a target ({}, {n}), got \
                             {k} configurations",
                            targets.len()
                        )))
                    }
                }
            }
        };
        let c = &self.chain;
        let sols: Vec<IkSolution> = py
            .detach(|| match batch {
                None => c.ik(&targets[0], seeds.as_deref(), &opts).map(|s| vec![s]),
                Some(_) => c.ik_many(&targets, seeds.as_deref(), &opts),
            })
            .map_err(kin_err)?;
        let m = sols.len();
        let qs: Vec<f64> = sols.iter().flat_map(|s| s.q.iter().copied()).collect();
        let q = out_array(py, qs, batch, &[n])?.unbind();
        let one = |f: &dyn Fn(&IkSolution) -> f64| -> PyResult<Py<PyAny>> {
            Ok(match batch {
                None => f(&sols[0]).into_pyobject(py)?.into_any().unbind(),
                Some(_) => PyArray1::from_iter(py, sols.iter().map(f))
                    .into_any()
                    .unbind(),
            })
        };
        let count = |f: &dyn Fn(&IkSolution) -> usize| -> PyResult<Py<PyAny>> {
            Ok(match batch {
                None => f(&sols[0]).into_pyobject(py)?.into_any().unbind(),
                Some(_) => PyArray1::from_iter(py, sols.iter().map(|s| f(s) as i64))
                    .into_any()
                    .unbind(),
            })
        };
        let success = match batch {
            None => pyo3::types::PyBool::new(py, sols[0].converged)
                .to_owned()
                .into_any()
                .unbind(),
            Some(_) => PyArray1::from_iter(py, sols.iter().map(|s| s.converged))
                .into_any()
                .unbind(),
        };
        debug_assert_eq!(m, targets.len());
        Ok(IkResult {
            q,
            success,
            iterations: count(&|s| s.iterations)?,
            restarts: count(&|s| s.restarts)?,
            position_error: one(&|s| s.position_error)?,
            rotation_error: one(&|s| s.rotation_error)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Chain(dof={}, base_link={:?}, tip_link={:?}, joints={:?})",
            self.dof(),
            self.chain.base_link(),
            self.chain.tip_link(),
            self.chain.joint_names()
        )
    }
}

/// Adds this file's classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Chain>()?;
    m.add_class::<IkResult>()?;
    Ok(())
}
