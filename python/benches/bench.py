"""Same-run timings of the Python package (medians of interleaved rounds, with the spread).

    python benches/bench.py [--threads 1] [--quick]

1. transform_points on a (1e6, 3) float64 array, in place, into `out=` and into a new array,
   against numpy's `P @ R.T + t` (the usual numpy idiom; BLAS limited to the same thread
   count), Open3D's tensor `PointCloud.transform` and legacy `PointCloud.transform` (when
   open3d is installed), and the Rust engine's own time for each of the three calls
   (`_engine_seconds`, timed inside Rust);
2. per-call overhead: transform_points on a (16, 3) array, in place and out of place;
3. kinematics: Chain.fk / jacobian_space on a batch of UR5 configurations (float64 and the
   float32 SIMD batch) against a modern_robotics FKinSpace / JacobianSpace loop, and IK of a
   batch of Panda targets (when modern_robotics is installed);
4. Dask: 16 LAZ tiles through transform_file on a LocalCluster of 1 and of 2 worker processes.

`--threads` sets RAYON_NUM_THREADS, the BLAS and OpenMP thread counts before anything is
imported (default 1: one core against one core), and with 1 pins this process to one CPU for
parts 1 and 2 (Open3D's own thread pool included; the affinity is restored before Dask starts
its workers). The machine this was written on is shared with other builds, so only ratios
measured in the same run mean anything; the load average is printed before each part.
"""

import argparse
import os
import sys

ap = argparse.ArgumentParser()
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--quick", action="store_true", help="fewer rounds")
ap.add_argument("--no-dask", action="store_true")
ap.add_argument("--no-kinematics", action="store_true")
args = ap.parse_args()
for var in ("RAYON_NUM_THREADS", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = str(args.threads)

import logging  # noqa: E402
import pathlib  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import dualquat as dq  # noqa: E402
from dualquat import _native as native  # noqa: E402

ROUNDS = 5 if args.quick else 15
DATA = pathlib.Path(__file__).resolve().parents[2] / "tests" / "data"


def median_spread(xs):
    xs = sorted(xs)
    return statistics.median(xs), xs[0], xs[-1]


def interleaved(cases, rounds, reps=1):
    """{name: [seconds per call]} with the cases run in turn, round after round."""
    out = {name: [] for name in cases}
    for _ in range(rounds):
        for name, f in cases.items():
            t0 = time.perf_counter()
            for _ in range(reps):
                f()
            out[name].append((time.perf_counter() - t0) / reps)
    return out


def report(title, res, unit, scale, base=None):
    print(f"\n{title}")
    meds = {k: median_spread(v) for k, v in res.items()}
    for k, (m, lo, hi) in meds.items():
        ratio = f"  {meds[base][0] / m:6.1f}x {base}" if base and k != base else ""
        print(f"  {k:<34} {m * scale:9.3f} {unit}  (min {lo * scale:.3f}, max {hi * scale:.3f}){ratio}")
    return meds


def load():
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def bench_points():
    rng = np.random.default_rng(1)
    n = 1_000_000
    q = dq.from_rotation_translation([np.cos(0.3), 0.2, -0.3, np.sin(0.3)], [10.0, -3.0, 0.5])
    m = dq.to_matrix(q)
    r, t = np.ascontiguousarray(m[:3, :3]), m[:3, 3].copy()
    p = rng.uniform(-100, 100, (n, 3))
    inplace = p.copy()
    out = np.empty_like(p)
    np.testing.assert_allclose(dq.transform_points(q, p), p @ r.T + t, atol=1e-10)
    f32 = p.astype(np.float32)
    f32_out = np.empty_like(f32)
    fresh = p.copy()
    engine_out = np.empty_like(p)
    cases = {
        "numpy P @ R.T + t": lambda: p @ r.T + t,
        "numpy into out (matmul, add)": lambda: np.add(np.matmul(p, r.T, out=out), t, out=out),
        "transform_points f64 (new array)": lambda: dq.transform_points(q, p),
        "np.zeros + transform_points out=": lambda: dq.transform_points(q, p, out=np.zeros_like(p)),
        "transform_points f64 out=": lambda: dq.transform_points(q, p, out=out),
        "transform_points f64 in place": lambda: dq.transform_points(q, inplace, out=inplace),
        "transform_points f32 out=": lambda: dq.transform_points(q, f32, out=f32_out),
        "Rust engine alone: new array": lambda: native._engine_seconds(q, fresh, 1, mode="new"),
        "Rust engine alone: out=": lambda: native._engine_seconds(q, fresh, 1, mode="out", out=engine_out),
        "Rust engine alone: in place": lambda: native._engine_seconds(q, inplace, 1),
    }
    try:
        import open3d as o3d

        tensor = o3d.t.geometry.PointCloud(o3d.core.Tensor(p))
        legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p))
        np.testing.assert_allclose(tensor.clone().transform(o3d.core.Tensor(m)).point.positions.numpy(),
                                   p @ r.T + t, atol=1e-10)
        cases["Open3D tensor transform (in place)"] = lambda: tensor.transform(o3d.core.Tensor(m))
        cases["Open3D legacy transform (in place)"] = lambda: legacy.transform(m)
        o3d_version = o3d.__version__
    except ImportError as e:
        o3d_version = f"not installed ({e})"
    res = {name: [] for name in cases}
    for _ in range(ROUNDS):
        for name, f in cases.items():
            t0 = time.perf_counter()
            inner = f()
            # the engine rows report the time Rust measured, not the call's
            res[name].append(inner if name.startswith("Rust") else time.perf_counter() - t0)
    meds = report(f"(1e6, 3) points, {args.threads} thread(s), Open3D {o3d_version}; {load()}: "
                  "ms per call, M points/s = 1000/ms", res, "ms", 1e3, base="numpy P @ R.T + t")
    print("  binding / Rust engine alone, same call (medians):")
    for call, rust in [("transform_points f64 in place", "Rust engine alone: in place"),
                       ("transform_points f64 out=", "Rust engine alone: out="),
                       ("transform_points f64 (new array)", "Rust engine alone: new array")]:
        print(f"    {call:<34} {meds[call][0] / meds[rust][0]:.3f}")
    if "Open3D tensor transform (in place)" in meds:
        ours = meds["transform_points f64 in place"][0]
        for k in ("Open3D tensor transform (in place)", "Open3D legacy transform (in place)"):
            print(f"  ours in place vs {k}: {meds[k][0] / ours:.2f}x")
    return meds


def bench_overhead():
    q = dq.from_rotation_translation([1.0, 0, 0, 0], [1.0, 2.0, 3.0])
    p = np.zeros((16, 3))
    reps = 20_000
    cases = {
        "(16, 3) f64 in place": lambda: dq.transform_points(q, p, out=p),
        "(16, 3) f64 new array": lambda: dq.transform_points(q, p),
        "numpy P @ R.T + t (16, 3)": lambda: p @ np.eye(3) + q[5:8],
    }
    res = interleaved(cases, ROUNDS, reps=reps)
    report(f"per-call overhead ({load()}): us per call", res, "us", 1e6)


def bench_kinematics():
    try:
        import modern_robotics as mr
    except ImportError:
        print("\nkinematics: modern_robotics not installed, skipped")
        return
    ur5 = dq.Chain.from_urdf(DATA / "ur5_robot.urdf", "base_link", "tool0")
    slist, m = ur5.space_screws().T.copy(), dq.to_matrix(ur5.home())
    m_cfg = 10_000
    qs = ur5.random_configurations(m_cfg, seed=5)
    q32 = qs.astype(np.float32)
    few = qs[:500]
    np.testing.assert_allclose(dq.to_matrix(ur5.fk(few[:3])), [mr.FKinSpace(m, slist, q) for q in few[:3]], atol=1e-12)
    cases = {
        "modern_robotics FKinSpace loop": lambda: [mr.FKinSpace(m, slist, q) for q in few],
        "Chain.fk f64 batch": lambda: ur5.fk(qs),
        "Chain.fk f32 batch (SIMD)": lambda: ur5.fk(q32),
        "Chain.fk one at a time": lambda: [ur5.fk(q) for q in few],
        "modern_robotics JacobianSpace loop": lambda: [mr.JacobianSpace(slist, q) for q in few],
        "Chain.jacobian_space f64 batch": lambda: ur5.jacobian_space(qs),
        "Chain.jacobian_space f32 batch (SIMD)": lambda: ur5.jacobian_space(q32),
    }
    per = {k: (len(few) if ("loop" in k or "one at" in k) else m_cfg) for k in cases}
    res = interleaved(cases, max(3, ROUNDS // 3))
    res = {k: [t / per[k] for t in v] for k, v in res.items()}
    report(f"kinematics, UR5, {args.threads} thread(s) ({load()}): us per configuration", res, "us", 1e6,
           base="modern_robotics FKinSpace loop")
    panda = dq.Chain.from_urdf(DATA / "panda.urdf", "panda_link0", "panda_hand_tcp")
    targets = panda.fk(panda.random_configurations(200, seed=9))
    t0 = time.perf_counter()
    sol = panda.ik(targets, max_time=None)
    dt = time.perf_counter() - t0
    print(f"  Chain.ik, 200 Panda targets from the middle of the ranges: {dt / 200 * 1e3:.3f} ms a target, "
          f"{sol.success.mean() * 100:.1f} % converged, {np.median(sol.iterations):.0f} iterations (median)")


def bench_dask():
    import laspy
    from dask.distributed import Client, LocalCluster

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "examples"))
    import dask_tiles

    with tempfile.TemporaryDirectory() as tmp:
        src = pathlib.Path(tmp) / "src"
        src.mkdir()
        las = laspy.read(DATA / "autzen_trim.laz")
        for i in range(16):  # 16 copies of the 110,000-point Autzen tile
            shutil.copy(DATA / "autzen_trim.laz", src / f"tile_{i:02}.laz")
        q = dq.from_rotation_translation([np.cos(0.2), 0, 0, np.sin(0.2)], [100.0, -50.0, 2.0])
        times = {}
        for workers in (1, 2):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None,
                                   env={"RAYON_NUM_THREADS": "1"}, silence_logs=logging.CRITICAL)
            with Client(cluster) as client:
                client.run(lambda: __import__("dualquat").num_threads())  # warm the workers
                dask_tiles.transform_tiles(client, src, pathlib.Path(tmp) / "warm", q)
                times[workers] = []
                for k in range(3 if args.quick else 5):
                    t0 = time.perf_counter()
                    dask_tiles.transform_tiles(client, src, pathlib.Path(tmp) / f"o{workers}_{k}", q)
                    times[workers].append(time.perf_counter() - t0)
            cluster.close()
        m1, m2 = statistics.median(times[1]), statistics.median(times[2])
        pts = 16 * len(las.points)
        print(f"\nDask: 16 LAZ tiles (1.76 M points) through transform_file, LocalCluster, 1 thread a "
              f"worker; {load()} after the runs")
        for w in (1, 2):
            m = statistics.median(times[w])
            print(f"  {w} worker(s): {m:.3f} s median (min {min(times[w]):.3f}, max {max(times[w]):.3f}), "
                  f"{pts / m / 1e6:.2f} M points/s")
        print(f"  2 workers / 1 worker: {m1 / m2:.2f}x")


if __name__ == "__main__":
    print(f"dualquat backend {dq.backend()}, {dq.num_threads()} rayon thread(s), numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")
    cpus = os.sched_getaffinity(0)
    if args.threads == 1:
        os.sched_setaffinity(0, {min(cpus)})
    bench_points()
    bench_overhead()
    if not args.no_kinematics:
        bench_kinematics()
    os.sched_setaffinity(0, cpus)
    if not args.no_dask:
        bench_dask()
