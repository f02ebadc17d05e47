"""transform_points / transform_vectors / transform_xyz against numpy and pytransform3d."""

import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from pytransform3d import trajectories as ptr
from pytransform3d import transformations as pt

import dualquat as dq
from conftest import random_dq

F32_EPS = np.finfo(np.float32).eps


def reference(q_wxyz, p):
    """R p + t in float64 from pytransform3d's matrix of the motion."""
    m = pt.transform_from_dual_quaternion(q_wxyz)
    return np.asarray(p, np.float64) @ m[:3, :3].T + m[:3, 3]


def f32_bound(p, q):
    """DESIGN's f32 budget: 4 eps32 max(1, |p|, |t|), per point."""
    t = pt.transform_from_dual_quaternion(q)[:3, 3]
    return 4 * F32_EPS * np.maximum(
        np.maximum(1.0, np.linalg.norm(p.astype(np.float64), axis=1)), np.linalg.norm(t)
    )


@pytest.mark.parametrize("n", [0, 1, 7, 16, 17, 1000, 100_003])
def test_f64_c_order_matches_numpy(rng, n):
    q = random_dq(rng)
    p = rng.uniform(-100, 100, (n, 3))
    out = dq.transform_points(q, p)
    assert out.shape == (n, 3) and out.dtype == np.float64
    np.testing.assert_allclose(out, reference(q, p), rtol=0, atol=1e-12 * 200)
    # the input is untouched
    assert out is not p


@pytest.mark.parametrize("n", [0, 1, 15, 16, 17, 4099, 70_001])
def test_f32_within_design_budget(rng, n):
    q = random_dq(rng)
    p = rng.uniform(-100, 100, (n, 3)).astype(np.float32)
    for qq in (q, q.astype(np.float32)):
        out = dq.transform_points(qq, p)
        assert out.dtype == np.float32 and out.shape == (n, 3)
        # against the f64 motion of the f32-rounded dual quaternion's source (within budget)
        ref = reference(q, p)
        err = np.abs(out.astype(np.float64) - ref).max(axis=1)
        # DESIGN's budget against the f64 motion of the same input; the dual quaternion itself
        # is rounded to f32 first, which may add as much again.
        assert np.all(err <= 2 * f32_bound(p, q)), err.max(initial=0)


def layouts(rng, dtype, n=1001):
    """The same points in every layout numpy can hand us: (name, array)."""
    base = rng.uniform(-50, 50, (n, 3)).astype(dtype)
    wide = np.zeros((n, 7), dtype)
    wide[:, 2:5] = base
    cols = np.ascontiguousarray(base.T)  # (3, n) -> .T is F-contiguous (n, 3)
    bigf = np.zeros((n + 5, 4), dtype, order="F")
    bigf[:n, :3] = base
    rev = np.ascontiguousarray(base[::-1])
    raw = np.zeros(n * 3 * base.itemsize + 1, np.uint8)
    unaligned = np.frombuffer(raw.data, dtype=dtype, count=3 * n, offset=1).reshape(n, 3)
    unaligned = unaligned.copy() if not unaligned.flags.writeable else unaligned
    unaligned[...] = base
    every_other = np.zeros((2 * n, 3), dtype)
    every_other[::2] = base
    return base, [
        ("C", base.copy()),
        ("F", np.asfortranarray(base)),
        ("rows of a wider array", wide[:, 2:5]),
        ("(3, n).T", cols.T),
        ("columns of a taller F array", bigf[:n, :3]),
        ("negative strides", rev[::-1]),
        ("unaligned", unaligned),
        ("every other row", every_other[::2]),
    ]


@pytest.mark.parametrize("n", [1001, 70_001])  # one block; many blocks, split across threads
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_every_layout_out_of_place_and_in_place(rng, dtype, n):
    q = random_dq(rng)
    base, cases = layouts(rng, dtype, n)
    expected = reference(q, base)
    tol = 1e-10 if dtype == np.float64 else 4 * F32_EPS * 200
    for name, arr in cases:
        before = arr.copy()
        out = dq.transform_points(q, arr)
        np.testing.assert_allclose(out, expected, atol=tol, rtol=0, err_msg=name)
        np.testing.assert_array_equal(arr, before, err_msg=f"{name}: input changed")
        # into a given out array of another layout: C, F, rows of a wider array (its other
        # fields untouched)
        for order in "CFW":
            wide = np.full((len(base), 5), 7.0, dtype)
            o = wide[:, 1:4] if order == "W" else np.zeros((len(base), 3), dtype, order=order)
            r = dq.transform_points(q, arr, out=o)
            assert r is o
            np.testing.assert_allclose(o, expected, atol=tol, rtol=0, err_msg=f"{name} -> {order}")
            if order == "W":
                assert np.all(wide[:, [0, 4]] == 7.0), name
        # in place
        r = dq.transform_points(q, arr, out=arr)
        assert r is arr
        np.testing.assert_allclose(arr, expected, atol=tol, rtol=0, err_msg=name)


def test_wider_array_other_fields_untouched(rng):
    q = random_dq(rng)
    for dtype in (np.float32, np.float64):
        wide = rng.uniform(-1, 1, (999, 8)).astype(dtype)
        keep = wide.copy()
        dq.transform_points(q, wide[:, 1:4], out=wide[:, 1:4])
        np.testing.assert_array_equal(wide[:, [0, 4, 5, 6, 7]], keep[:, [0, 4, 5, 6, 7]])
        np.testing.assert_allclose(wide[:, 1:4], reference(q, keep[:, 1:4]), atol=1e-5)


def test_xyzw_order_is_the_same_motion(rng):
    q = random_dq(rng)
    p = rng.normal(size=(50, 3))
    glam = np.concatenate([q[1:4], q[:1], q[5:8], q[4:5]])
    np.testing.assert_allclose(
        dq.transform_points(glam, p, order="xyzw"), dq.transform_points(q, p), atol=1e-13
    )
    with pytest.raises(ValueError, match="order"):
        dq.transform_points(q, p, order="wxyz ")


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_one_motion_per_point_matches_pytransform3d(rng, dtype):
    n = 5000
    qs = np.array([random_dq(rng) for _ in range(n)])
    p = rng.normal(size=(n, 3)).astype(dtype)
    expected = ptr.batch_dq_prod_vector(qs, p.astype(np.float64))
    tol = 1e-12 if dtype == np.float64 else 1e-4
    np.testing.assert_allclose(dq.transform_points(qs, p), expected, atol=tol)
    f = np.asfortranarray(p)
    np.testing.assert_allclose(dq.transform_points(qs, f, out=f), expected, atol=tol)
    with pytest.raises(ValueError, match="dual quaternions for"):
        dq.transform_points(qs[:10], p)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_vectors_rotate_only(rng, dtype):
    q = random_dq(rng)
    r = pt.transform_from_dual_quaternion(q)[:3, :3]
    _, cases = layouts(rng, dtype, n=333)
    for name, v in cases:
        expected = v.astype(np.float64) @ r.T
        out = dq.transform_vectors(q, v)
        np.testing.assert_allclose(out, expected, atol=1e-5 if dtype == np.float32 else 1e-12, err_msg=name)
        dq.transform_vectors(q, v, out=v)
        np.testing.assert_allclose(v, expected, atol=1e-5 if dtype == np.float32 else 1e-12, err_msg=name)


def test_refusals_are_clear():
    q = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
    with pytest.raises(TypeError, match="float32 or float64"):
        dq.transform_points(q, np.zeros((4, 3), np.int64))
    with pytest.raises(TypeError, match="float32 or float64"):
        dq.transform_points(q, np.zeros((4, 3), ">f8"))
    with pytest.raises(TypeError, match="numpy array"):
        dq.transform_points(q, [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        dq.transform_points(q, np.zeros((4, 4)))
    with pytest.raises(ValueError, match=r"shape \(8,\) or \(n, 8\)"):
        dq.transform_points(np.zeros(7), np.zeros((4, 3)))
    p = np.zeros((4, 3))
    with pytest.raises(TypeError, match="out must be a float64"):
        dq.transform_points(q, p, out=np.zeros((4, 3), np.float32))
    with pytest.raises(ValueError, match=r"out must have shape \(4, 3\)"):
        dq.transform_points(q, p, out=np.zeros((5, 3)))
    big = np.zeros((10, 3))
    with pytest.raises(ValueError, match="shares memory"):
        dq.transform_points(q, big[:5], out=big[2:7])
    ro = np.zeros((4, 3))
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        dq.transform_points(q, ro, out=ro)
    # a read-only input is fine out of place
    assert dq.transform_points(q, ro).shape == (4, 3)


def test_unaligned_and_strided_dual_quaternions(rng):
    q = random_dq(rng)
    raw = np.zeros(8 * 8 + 1, np.uint8)
    un = np.frombuffer(raw.data, dtype=np.float64, count=8, offset=1).copy()
    un = np.frombuffer(bytearray(raw.tobytes()), dtype=np.float64, count=8, offset=1)
    un[...] = q
    assert not un.flags.aligned
    p = rng.normal(size=(10, 3))
    np.testing.assert_allclose(dq.transform_points(un, p), reference(q, p), atol=1e-12)
    wide = np.zeros((8, 2))
    wide[:, 1] = q
    np.testing.assert_allclose(dq.transform_points(wide[:, 1], p), reference(q, p), atol=1e-12)
    np.testing.assert_allclose(dq.transform_points(list(q), p), reference(q, p), atol=1e-12)


def test_nan_stays_in_its_row(rng):
    q = random_dq(rng)
    p = rng.normal(size=(40, 3))
    p[7, 1] = np.nan
    out = dq.transform_points(q, p)
    assert np.isnan(out[7]).all()
    assert np.isfinite(np.delete(out, 7, axis=0)).all()


def test_values_of_the_rust_crate():
    # Literals asserted by the crate's own doc tests (src/algebra/dual_quat_construction.rs,
    # src/algebra/screw.rs): the w-first array [1, 0, 0, 0, 0, 0.5, 1, 1.5] is the translation
    # (1, 2, 3); half a turn about z through (1, 0, 0) with pitch 0.5 takes the origin to
    # (2, 0, pi/2).
    t = np.array([1.0, 0, 0, 0, 0, 0.5, 1, 1.5])
    np.testing.assert_array_equal(dq.transform_points(t, np.zeros((1, 3))), [[1.0, 2.0, 3.0]])
    s = dq.from_screw([0, 0, 1], [1, 0, 0], np.pi, 0.5 * np.pi)
    np.testing.assert_allclose(
        dq.transform_points(s, np.zeros((1, 3))), [[2.0, 0.0, np.pi / 2]], atol=1e-12
    )
    # src/geo.rs's doc test: a UTM-sized coordinate keeps its millimetres in f64.
    q = dq.from_rotation_translation([np.cos(0.15), 0, 0, np.sin(0.15)], [10.0, 0, 0])
    p = np.array([[637_012.345, 851_234.567, 412.5]])
    np.testing.assert_allclose(dq.transform_points(q, p), reference(q, p), atol=1e-9, rtol=0)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_transform_xyz_columns_and_structured_fields(rng, dtype):
    q = random_dq(rng)
    n = 2001
    p = rng.uniform(-20, 20, (n, 3)).astype(dtype)
    expected = reference(q, p)
    tol = 1e-10 if dtype == np.float64 else 1e-4
    x, y, z = (p[:, k].copy() for k in range(3))
    assert dq.transform_xyz(q, x, y, z) is None
    np.testing.assert_allclose(np.stack([x, y, z], 1), expected, atol=tol)
    # PDAL-style packed records: X, Y, Z fields at unaligned offsets, a stride of 27 bytes
    rec = np.dtype([("i", "u1"), ("X", dtype), ("Y", dtype), ("Z", dtype), ("c", "u2")], align=False)
    a = np.zeros(n, rec)
    a["i"], a["c"] = 7, 513
    a["X"], a["Y"], a["Z"] = p[:, 0], p[:, 1], p[:, 2]
    dq.transform_xyz(q, a["X"], a["Y"], a["Z"])
    np.testing.assert_allclose(np.stack([a["X"], a["Y"], a["Z"]], 1), expected, atol=tol)
    assert (a["i"] == 7).all() and (a["c"] == 513).all()
    with pytest.raises(ValueError, match="one length"):
        dq.transform_xyz(q, x, y, z[:-1])
    with pytest.raises(TypeError):
        dq.transform_xyz(q, x, y.astype(np.float16), z)
    e = np.zeros(0, dtype)
    dq.transform_xyz(q, e, e.copy(), e.copy())


def test_rayon_honours_rayon_num_threads():
    code = "import dualquat; print(dualquat.num_threads())"
    for k in ("1", "3"):
        env = dict(os.environ, RAYON_NUM_THREADS=k)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        assert out.stdout.strip() == k


def test_gil_released_during_the_engine_call(rng):
    # While one thread runs a long call, the main thread keeps running Python: its largest gap
    # between two steps stays well below the call's duration (it would be the whole call if
    # the GIL were held).
    q = random_dq(rng)
    p = rng.normal(size=(4_000_000, 3))
    t0 = time.perf_counter()
    dq.transform_points(q, p, out=p)
    alone = time.perf_counter() - t0
    done = threading.Event()

    def work():
        for _ in range(5):
            dq.transform_points(q, p, out=p)
        done.set()

    th = threading.Thread(target=work)
    gaps, last = [], time.perf_counter()
    th.start()
    while not done.is_set():
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
    th.join()
    assert max(gaps) < 0.5 * 5 * alone, (max(gaps), alone)
