"""Chain (URDF or screws; FK, Jacobians, IK) against modern_robotics (Lynch & Park's own
library) on screw axes read here from the URDFs by an independent reader (xml.etree), and
against the crate's own Rust results (tests/data/kinematics_rust.json, written by the crate's
`kinematics` example)."""

import json
import pathlib
import xml.etree.ElementTree as ET

import modern_robotics as mr
import numpy as np
import pytest

import dualquat as dq
from conftest import DATA

HERE = pathlib.Path(__file__).resolve().parent
ROBOTS = {
    "ur5": (DATA / "ur5_robot.urdf", "base_link", "tool0"),
    "panda": (DATA / "panda.urdf", "panda_link0", "panda_hand_tcp"),
}


def rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def urdf_screws(path, base, tip):
    """modern_robotics' (Slist (6, n), M, names, lower, upper) of the chain, read with
    xml.etree and numpy only (not through the crate)."""
    robot = ET.parse(path).getroot()
    joints = {j.find("child").get("link"): j for j in robot.findall("joint")}
    seq, at = [], tip
    while at != base:
        j = joints[at]
        seq.append(j)
        at = j.find("parent").get("link")
    seq.reverse()
    t, s, names, lo, hi = np.eye(4), [], [], [], []
    for j in seq:
        o = j.find("origin")
        xyz = [float(v) for v in o.get("xyz", "0 0 0").split()] if o is not None else [0, 0, 0]
        r = [float(v) for v in o.get("rpy", "0 0 0").split()] if o is not None else [0, 0, 0]
        step = np.eye(4)
        step[:3, :3] = rpy(*r)
        step[:3, 3] = xyz
        t = t @ step
        if j.get("type") == "fixed":
            continue
        a = j.find("axis")
        ax = np.array([float(v) for v in a.get("xyz").split()]) if a is not None else np.array([1.0, 0, 0])
        w = t[:3, :3] @ (ax / np.linalg.norm(ax))
        p = t[:3, 3]
        s.append(np.r_[w, -np.cross(w, p)] if j.get("type") != "prismatic" else np.r_[0, 0, 0, w])
        names.append(j.get("name"))
        lim = j.find("limit")
        if j.get("type") == "continuous" or lim is None:
            lo.append(-np.inf)
            hi.append(np.inf)
        else:
            lo.append(float(lim.get("lower", 0)))
            hi.append(float(lim.get("upper", 0)))
    return np.array(s).T, t, names, np.array(lo), np.array(hi)


@pytest.fixture(params=sorted(ROBOTS))
def robot(request):
    path, base, tip = ROBOTS[request.param]
    slist, m, names, lo, hi = urdf_screws(path, base, tip)
    chain = dq.Chain.from_urdf(path, base, tip)
    return request.param, chain, slist, m, names, lo, hi


def configurations(rng, lo, hi, m):
    """m configurations within the limits (+-pi where a joint has none)."""
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return rng.uniform(lo, hi, (m, len(lo)))


def test_urdf_reads_the_screws_limits_and_names(robot):
    _, chain, slist, m, names, lo, hi = robot
    assert chain.dof == len(chain) == len(names)
    assert chain.joint_names == names
    np.testing.assert_allclose(chain.space_screws(), slist.T, atol=1e-14)
    np.testing.assert_allclose(dq.to_matrix(chain.home()), m, atol=1e-14)
    np.testing.assert_array_equal(chain.lower, lo)
    np.testing.assert_array_equal(chain.upper, hi)
    blist = mr.Adjoint(mr.TransInv(m)) @ slist
    np.testing.assert_allclose(chain.body_screws(), blist.T, atol=1e-13)
    assert set(chain.joint_kinds) <= {"revolute", "continuous", "prismatic"}


def test_fk_matches_modern_robotics(robot, rng):
    _, chain, slist, m, _, lo, hi = robot
    qs = configurations(rng, lo, hi, 64)
    poses = chain.fk(qs)
    assert poses.shape == (64, 8) and poses.dtype == np.float64
    theirs = np.array([mr.FKinSpace(m, slist, q) for q in qs])
    np.testing.assert_allclose(dq.to_matrix(poses), theirs, atol=1e-12)
    # one configuration: the same bits as its row of the batch
    one = chain.fk(qs[5])
    assert one.shape == (8,)
    np.testing.assert_array_equal(one, poses[5])
    # order="xyzw" is glam's order of the same values
    np.testing.assert_array_equal(chain.fk(qs[5], order="xyzw"), one[[1, 2, 3, 0, 5, 6, 7, 4]])
    # lists work, and the limits are not applied
    far = (hi if np.all(np.isfinite(hi)) else np.full(len(hi), 3.0)) + 0.5
    np.testing.assert_allclose(dq.to_matrix(chain.fk(list(far))), mr.FKinSpace(m, slist, far), atol=1e-12)


def test_jacobians_match_modern_robotics(robot, rng):
    _, chain, slist, m, _, lo, hi = robot
    n = chain.dof
    qs = configurations(rng, lo, hi, 32)
    blist = mr.Adjoint(mr.TransInv(m)) @ slist
    js = chain.jacobian_space(qs)
    jb = chain.jacobian_body(qs)
    assert js.shape == jb.shape == (32, 6, n)
    np.testing.assert_allclose(js, np.array([mr.JacobianSpace(slist, q) for q in qs]), atol=1e-12)
    np.testing.assert_allclose(jb, np.array([mr.JacobianBody(blist, q) for q in qs]), atol=1e-12)
    np.testing.assert_array_equal(chain.jacobian_space(qs[3]), js[3])
    np.testing.assert_array_equal(chain.jacobian_body(qs[3]), jb[3])


def test_link_frames_end_at_the_tip(robot, rng):
    _, chain, slist, m, _, lo, hi = robot
    qs = configurations(rng, lo, hi, 4)
    frames = chain.link_frames(qs)
    assert frames.shape == (4, chain.dof, 8)
    np.testing.assert_array_equal(chain.link_frames(qs[1]), frames[1])
    # the first joint's child link moves with the first exponential only: its frame relative
    # to the base at q is exp(S1 q1) times its home frame
    home1 = chain.link_frames(np.zeros(chain.dof))[0]
    e1 = mr.MatrixExp6(mr.VecTose3(slist[:, 0] * qs[2, 0]))
    np.testing.assert_allclose(dq.to_matrix(frames[2, 0]), e1 @ dq.to_matrix(home1), atol=1e-12)


def test_from_screws_is_the_urdf_chain(robot, rng):
    _, chain, slist, m, names, lo, hi = robot
    hand = dq.Chain.from_screws(m, slist.T, lower=lo, upper=hi, names=names)
    assert hand.joint_names == names and hand.dof == chain.dof
    assert hand.joint_kinds == chain.joint_kinds
    qs = configurations(rng, lo, hi, 16)
    np.testing.assert_allclose(hand.fk(qs), chain.fk(qs), atol=1e-14)
    np.testing.assert_allclose(hand.jacobian_space(qs), chain.jacobian_space(qs), atol=1e-14)
    # the home pose as a dual quaternion in either order
    h = dq.from_matrix(m)
    again = dq.Chain.from_screws(h[[1, 2, 3, 0, 5, 6, 7, 4]], slist.T, order="xyzw")
    np.testing.assert_allclose(again.fk(qs), chain.fk(qs), atol=1e-14)
    assert again.joint_names[0] == "joint1" and np.all(np.isinf(again.lower))


def test_from_screws_kinds_and_refusals():
    # a prismatic joint along z, a revolute about z through (1, 0, 0), a helical one
    w, p = np.array([0.0, 0, 1]), np.array([1.0, 0, 0])
    screws = [[0, 0, 0, 0, 0, 1], np.r_[w, -np.cross(w, p)], np.r_[w, 0.1 * w]]
    c = dq.Chain.from_screws(np.eye(4), screws, lower=-1.0, upper=2.0)
    assert c.joint_kinds == ["prismatic", "revolute", "helical"]
    t = dq.to_matrix(c.fk([0.5, 0.0, np.pi]))
    # the helical joint turns pi about z and rises 0.1 pi; the prismatic one lifts 0.5
    np.testing.assert_allclose(t[:3, 3], [0.0, 0.0, 0.5 + 0.1 * np.pi], atol=1e-15)
    np.testing.assert_allclose(t[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    with pytest.raises(ValueError, match="unit"):
        dq.Chain.from_screws(np.eye(4), [[0, 0, 2.0, 0, 0, 0]])
    with pytest.raises(ValueError, match=r"\(n, 6\)"):
        dq.Chain.from_screws(np.eye(4), [0, 0, 1.0, 0, 0, 0])
    with pytest.raises(ValueError, match="rigid"):
        dq.Chain.from_screws(np.diag([2.0, 2, 2, 1]), [[0, 0, 1.0, 0, 0, 0]])
    with pytest.raises(ValueError, match="one value a joint"):
        dq.Chain.from_screws(np.eye(4), [[0, 0, 1.0, 0, 0, 0]], lower=[0.0, 1.0])
    with pytest.raises(ValueError, match="two joints have this name"):
        dq.Chain.from_screws(np.eye(4), [[0, 0, 1.0, 0, 0, 0]] * 2, names=["a", "a"])
    with pytest.raises(ValueError, match="joint type"):
        dq.Chain.from_screws(np.eye(4), [[0, 0, 1.0, 0, 0, 0]], kinds=["ball"])


def test_urdf_from_text_and_pathlike_and_errors():
    path, base, tip = ROBOTS["ur5"]
    text = path.read_text()
    a = dq.Chain.from_urdf(text, base, tip)
    b = dq.Chain.from_urdf(str(path), base, tip)
    c = dq.Chain.from_urdf(pathlib.Path(path), base=base, tip=tip)
    assert a.joint_names == b.joint_names == c.joint_names
    assert (a.base_link, a.tip_link) == (base, tip)
    assert a.link_names[-1] == "wrist_3_link"
    assert "Chain(dof=6" in repr(a)
    with pytest.raises(ValueError, match="no link named 'nowhere'"):
        dq.Chain.from_urdf(path, base, "nowhere")
    with pytest.raises(FileNotFoundError):
        dq.Chain.from_urdf(HERE / "no_such_robot.urdf")
    with pytest.raises(ValueError, match="XML"):
        dq.Chain.from_urdf("<robot name='r'><link name='a'>")
    with pytest.raises(ValueError, match="mimic"):
        dq.Chain.from_urdf(ROBOTS["panda"][0], None, "panda_rightfinger")
    with pytest.raises(ValueError, match="several links"):
        dq.Chain.from_urdf(ROBOTS["panda"][0])
    with pytest.raises(TypeError):
        dq.Chain.from_urdf(42)


def test_bad_joint_values_are_refused(robot):
    _, chain, *_ = robot
    n = chain.dof
    with pytest.raises(ValueError, match=rf"\({n},\) or \(n, {n}\)"):
        chain.fk(np.zeros(n - 1))
    with pytest.raises(ValueError):
        chain.jacobian_space(np.zeros((3, n + 1)))
    # empty batches give empty results
    assert chain.fk(np.zeros((0, n))).shape == (0, 8)
    assert chain.jacobian_body(np.zeros((0, n))).shape == (0, 6, n)
    # NaN gives NaN, never an exception
    assert np.all(np.isnan(chain.fk(np.full(n, np.nan))))


def test_f32_batch_runs_the_simd_kernel_within_f32_rounding(robot, rng):
    _, chain, _, _, _, lo, hi = robot
    qs = configurations(rng, lo, hi, 1001)
    q32 = qs.astype(np.float32)
    p32 = chain.fk(q32)
    j32 = chain.jacobian_space(q32)
    assert p32.dtype == np.float32 and p32.shape == (1001, 8)
    assert j32.dtype == np.float32 and j32.shape == (1001, 6, chain.dof)
    # against f64 of the same (f32-rounded) joint values: a few f32 ulps times the joints
    p64 = chain.fk(q32.astype(np.float64))
    j64 = chain.jacobian_space(q32.astype(np.float64))
    eps = np.finfo(np.float32).eps
    # a unit dual quaternion's real part, and a dual part of half the tip's reach (<= 1.2 m)
    assert np.abs(p32 - p64).max() <= 8 * chain.dof * eps
    assert np.abs(j32 - j64).max() <= 8 * chain.dof * eps * 2
    # a float32 single configuration runs the f64 path
    assert chain.fk(q32[0]).dtype == np.float64


def test_clamp_limits_and_random_configurations(robot):
    _, chain, *_ = robot
    r = chain.random_configurations(500, seed=7)
    assert r.shape == (500, chain.dof)
    assert np.all(chain.within_limits(r))
    np.testing.assert_array_equal(r, chain.random_configurations(500, seed=7))
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    assert np.all(r >= lo) and np.all(r <= hi)
    out = r + 10.0
    assert not np.any(chain.within_limits(out))
    c = chain.clamp(out)
    assert np.all(chain.within_limits(c)) and c.shape == out.shape
    assert chain.within_limits(r[0]) is True


def test_ik_matches_modern_robotics_on_the_ur5(rng):
    path, base, tip = ROBOTS["ur5"]
    slist, m, _, lo, hi = urdf_screws(path, base, tip)
    chain = dq.Chain.from_urdf(path, base, tip)
    for _ in range(5):
        q_true = configurations(rng, lo * 0 - np.pi, hi * 0 + np.pi, 1)[0]
        target = mr.FKinSpace(m, slist, q_true)
        start = q_true + rng.uniform(-0.2, 0.2, 6)
        theirs, ok = mr.IKinSpace(slist, m, target, start, 1e-8, 1e-8)
        assert ok
        for tgt in (target, dq.from_matrix(target)):
            res = chain.ik(tgt, seed=start, max_time=None, position_tolerance=1e-9,
                           rotation_tolerance=1e-9)
            assert res.success is True and res.iterations >= 1
            assert res.position_error <= 1e-9 and res.rotation_error <= 1e-9
            # our solution put through modern_robotics' FK reaches the target, as theirs does
            np.testing.assert_allclose(mr.FKinSpace(m, slist, res.q), target, atol=1e-8)
            np.testing.assert_allclose(mr.FKinSpace(m, slist, theirs), target, atol=1e-6)
            # from the same nearby start both find the same branch
            np.testing.assert_allclose(res.q, theirs, atol=1e-6)


def test_ik_batch_on_the_panda_within_limits(rng):
    path, base, tip = ROBOTS["panda"]
    slist, m, _, lo, hi = urdf_screws(path, base, tip)
    chain = dq.Chain.from_urdf(path, base, tip)
    qs = configurations(rng, lo, hi, 24)
    targets = np.array([mr.FKinSpace(m, slist, q) for q in qs])
    res = chain.ik(targets, max_time=None)
    assert res.q.shape == (24, 7) and res.success.shape == (24,) and res.success.dtype == bool
    assert res.iterations.shape == res.restarts.shape == res.position_error.shape == (24,)
    assert res.success.sum() >= 22, res
    assert np.all(chain.within_limits(res.q))
    for q, t, ok, pe in zip(res.q, targets, res.success, res.position_error):
        reached = mr.FKinSpace(m, slist, q)
        assert abs(np.linalg.norm(reached[:3, 3] - t[:3, 3]) - pe) < 1e-9
        if ok:
            np.testing.assert_allclose(reached, t, atol=3e-6)
    # the batch is target by target what single solves give (restarts seeded per index)
    one = chain.ik(targets[3], max_time=None, random_seed=1)
    if res.restarts[3] == 0:
        np.testing.assert_allclose(one.q, res.q[3], atol=1e-12)
    # one seed for every target, or one a target; dual quaternion targets too
    r2 = chain.ik(dq.from_matrix(targets[:4]), seed=qs[:4], max_time=None)
    assert np.all(r2.success) and np.all(r2.iterations <= 3)
    r3 = chain.ik(targets[:2], seed=qs[0], max_time=None)
    assert r3.q.shape == (2, 7)
    assert "IkResult(success=" in repr(r3)


def test_ik_refusals():
    chain = dq.Chain.from_urdf(*ROBOTS["ur5"])
    with pytest.raises(ValueError, match="rigid"):
        chain.ik(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="seed"):
        chain.ik(np.eye(4)[None].repeat(3, 0), seed=np.zeros((2, 6)))
    with pytest.raises(ValueError, match="max_time"):
        chain.ik(np.eye(4), max_time=-1.0)
    with pytest.raises(ValueError, match="position_tolerance"):
        chain.ik(np.eye(4), position_tolerance=float("nan"))
    with pytest.raises(ValueError, match=r"\(8,\)"):
        chain.ik(np.zeros(7))
    with pytest.raises(ValueError, match="IK target"):
        chain.ik(np.zeros(8))
    # an unreachable target is no error
    far = np.eye(4)
    far[:3, 3] = [5.0, 0, 0]
    res = chain.ik(far, max_iterations=50, max_time=None)
    assert res.success is False and res.position_error > 3.0 and res.iterations == 50


RUST = json.loads((HERE / "data" / "kinematics_rust.json").read_text())


@pytest.mark.parametrize("case", RUST["fk"], ids=lambda c: f"{c['robot']}-{c['index']}")
def test_fk_and_jacobians_are_the_crates_own(case):
    """The bits the crate's `kinematics` example printed for the same joint values."""
    chain = dq.Chain.from_urdf(*ROBOTS[case["robot"]])
    q = np.array(case["q"])
    assert chain.joint_names == case["joints"]
    np.testing.assert_array_equal(dq.to_matrix(chain.fk(q)), case["pose"])
    np.testing.assert_array_equal(chain.jacobian_space(q), case["jacobian_space"])
    np.testing.assert_array_equal(chain.jacobian_body(q), case["jacobian_body"])
    # the batch path gives the same bits
    np.testing.assert_array_equal(chain.jacobian_space(q[None])[0], case["jacobian_space"])


@pytest.mark.parametrize("case", RUST["ik"], ids=lambda c: f"{c['robot']}-{c['index']}")
def test_ik_is_the_crates_own(case):
    """The crate's example solved the same target from the same seed with the default
    options: the same outcome."""
    chain = dq.Chain.from_urdf(*ROBOTS[case["robot"]])
    res = chain.ik(np.array(case["target"]), seed=np.array(case["seed"]))
    assert res.success == case["converged"]
    assert abs(res.iterations - case["iterations"]) <= 1
    np.testing.assert_allclose(res.q, case["q"], atol=1e-9)
    assert res.position_error <= 1e-6 and res.rotation_error <= 1e-6


def test_gil_released_during_batch_calls(rng):
    """While a thread runs a long FK / IK batch, the main thread keeps running Python: its
    largest gap between two steps stays well below the batch's duration."""
    import threading
    import time

    chain = dq.Chain.from_urdf(*ROBOTS["panda"])
    qs = chain.random_configurations(200_000, seed=3)
    targets = chain.fk(qs[:300])
    for call in (lambda: chain.fk(qs), lambda: chain.ik(targets, max_time=None)):
        t0 = time.perf_counter()
        call()
        alone = time.perf_counter() - t0
        done = threading.Event()

        def work():
            for _ in range(3):
                call()
            done.set()

        th = threading.Thread(target=work)
        gaps, last = [], time.perf_counter()
        th.start()
        while not done.is_set():
            now = time.perf_counter()
            gaps.append(now - last)
            last = now
        th.join()
        assert max(gaps) < 0.5 * 3 * alone, (max(gaps), alone)
