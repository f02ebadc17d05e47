"""Constructors, conversions and the batch algebra against pytransform3d and identities."""

import numpy as np
import pytest
from pytransform3d import transformations as pt

import dualquat as dq
from conftest import random_dq, random_pq


def same_motion(a, b, atol=1e-10):
    """q and -q are one motion."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    sign = np.where(np.sum(a[:, :4] * b[:, :4], axis=1) < 0, -1.0, 1.0)[:, None]
    np.testing.assert_allclose(a, sign * b, atol=atol)


def test_from_rotation_translation_matches_pytransform3d(rng):
    pqs = np.array([random_pq(rng) for _ in range(200)])
    ours = dq.from_rotation_translation(pqs[:, 3:], pqs[:, :3])
    theirs = np.array([pt.dual_quaternion_from_pq(x) for x in pqs])
    np.testing.assert_allclose(ours, theirs, atol=1e-14)
    # one rotation, many translations (broadcast); xyzw order
    one = dq.from_rotation_translation(pqs[0, 3:], pqs[:, :3])
    np.testing.assert_allclose(one[5], pt.dual_quaternion_from_pq(np.r_[pqs[5, :3], pqs[0, 3:]]), atol=1e-14)
    xyzw = dq.from_rotation_translation(np.r_[pqs[0, 4:], pqs[0, 3]], pqs[0, :3], order="xyzw")
    w = theirs[0]
    np.testing.assert_allclose(xyzw, np.r_[w[1:4], w[0], w[5:8], w[4]], atol=1e-14)
    q, t = dq.to_rotation_translation(ours)
    np.testing.assert_allclose(q, pqs[:, 3:], atol=1e-14)
    np.testing.assert_allclose(t, pqs[:, :3], atol=1e-12)
    with pytest.raises(ValueError, match="zero"):
        dq.from_rotation_translation([0, 0, 0, 0], [1, 2, 3])
    with pytest.raises(ValueError, match="broadcast"):
        dq.from_rotation_translation(pqs[:3, 3:], pqs[:4, :3])


def test_matrices_match_pytransform3d(rng):
    qs = np.array([random_dq(rng) for _ in range(100)])
    mats = np.array([pt.transform_from_dual_quaternion(q) for q in qs])
    np.testing.assert_allclose(dq.to_matrix(qs), mats, atol=1e-14)
    assert dq.to_matrix(qs[0]).shape == (4, 4)
    back = dq.from_matrix(mats)
    same_motion(back, np.array([pt.dual_quaternion_from_transform(m) for m in mats]), atol=1e-12)
    same_motion(back, qs, atol=1e-12)
    bad = mats.copy()
    bad[3, :3, :3] *= 2.0
    with pytest.raises(ValueError, match="matrix 3 is not a rigid motion.*scale"):
        dq.from_matrix(bad)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="reflection"):
        dq.from_matrix(mirror)
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        dq.from_matrix(np.eye(3))


def test_from_matrix_float32_with_its_own_tolerance(rng):
    """float32 matrices are checked in f32 (DualQuat::RIGID_EPSILON, 1e-4), float64 ones in
    f64 (DDualQuat::RIGID_EPSILON, 1e-9): a rotation computed in float32 is accepted, the
    same values with an error of 1e-6 in float64 are not, and float32 scales or shears
    beyond 1e-4 are still refused."""
    qs = np.array([random_dq(rng) for _ in range(32)])
    m64 = dq.to_matrix(qs)
    # the motions rebuilt in float32 arithmetic, as a float32 pipeline would hold them
    m32 = np.array([pt.transform_from_dual_quaternion(q) for q in qs]).astype(np.float32)
    m32 = m32 @ np.eye(4, dtype=np.float32)  # one more f32 rounding
    back = dq.from_matrix(m32)
    assert back.dtype == np.float64
    same_motion(back, qs, atol=1e-6 * 20)
    one = dq.from_matrix(m32[0])
    assert one.shape == (8,)
    # off by 1e-6 in float64: refused; the same in float32: accepted
    off = m64[0].copy()
    off[0, 0] += 1e-6
    with pytest.raises(ValueError, match="not a rigid motion"):
        dq.from_matrix(off)
    dq.from_matrix(off.astype(np.float32))
    # 1e-3 scale and a shear are refused in float32 too
    with pytest.raises(ValueError, match="matrix 2 is not a rigid motion"):
        bad = m32.copy()
        bad[2, :3, :3] *= np.float32(1.001)
        dq.from_matrix(bad)
    shear = np.eye(4, dtype=np.float32)
    shear[0, 1] = 1e-3
    with pytest.raises(ValueError, match="not a rigid motion"):
        dq.from_matrix(shear)


def test_multiply_is_matrix_product_and_matches_pytransform3d(rng):
    a = np.array([random_dq(rng) for _ in range(64)])
    b = np.array([random_dq(rng) for _ in range(64)])
    ab = dq.multiply(a, b)
    np.testing.assert_allclose(dq.to_matrix(ab), dq.to_matrix(a) @ dq.to_matrix(b), atol=1e-12)
    theirs = np.array([pt.concatenate_dual_quaternions(x, y) for x, y in zip(a, b)])
    np.testing.assert_allclose(ab, theirs, atol=1e-13)
    # broadcasting one with many, and unbatched with unbatched
    np.testing.assert_allclose(dq.multiply(a[0], b)[9], dq.multiply(a[0], b[9]), atol=0)
    assert dq.multiply(a[0], b[0]).shape == (8,)


def test_inverse_and_normalize(rng):
    a = np.array([random_dq(rng) for _ in range(50)])
    inv = dq.inverse(a)
    np.testing.assert_allclose(dq.to_matrix(inv), np.linalg.inv(dq.to_matrix(a)), atol=1e-12)
    np.testing.assert_allclose(inv, np.array([pt.dq_q_conj(x) for x in a]), atol=1e-14)
    scaled = a * 3.0
    n = dq.normalize(scaled)
    np.testing.assert_allclose(n, a, atol=1e-14)
    # the general inverse of a non-unit dual quaternion: a * a^-1 = 1
    np.testing.assert_allclose(dq.multiply(scaled, dq.inverse(scaled)), np.tile(np.eye(1, 8)[0], (50, 1)), atol=1e-13)


def test_sclerp_matches_pytransform3d(rng):
    a = np.array([random_dq(rng) for _ in range(40)])
    b = np.array([random_dq(rng) for _ in range(40)])
    for t in (0.0, 0.25, 0.5, 1.0):
        ours = dq.sclerp(a, b, t)
        theirs = np.array([pt.dual_quaternion_sclerp(x, y, t) for x, y in zip(a, b)])
        same_motion(ours, theirs, atol=1e-10)
    ts = np.linspace(0, 1, 40)
    ours = dq.sclerp(a[0], b[0], ts)
    assert ours.shape == (40, 8)
    same_motion(ours[13], dq.sclerp(a[0], b[0], ts[13]), atol=1e-15)
    # half way twice is the whole way
    h = dq.sclerp(a, b, 0.5)
    same_motion(dq.multiply(h, dq.multiply(dq.inverse(a), h)), b, atol=1e-10)


def test_screw_matches_pytransform3d(rng):
    for _ in range(50):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        p = rng.normal(size=3) * 5
        theta = rng.uniform(0.1, 3.0)
        disp = rng.uniform(-2, 2)
        ours = dq.from_screw(d, p, theta, disp)
        theirs = pt.dual_quaternion_from_screw_parameters(p, d, disp / theta, theta)
        same_motion(ours, theirs, atol=1e-12)
        direction, moment, angle, displacement = dq.to_screw(ours)
        q2, s2, h2, th2 = pt.screw_parameters_from_dual_quaternion(ours)
        # pytransform3d may report the axis reversed with the angle negated; ours has angle >= 0
        if th2 < 0:
            s2, th2 = -s2, -th2
        np.testing.assert_allclose(angle, th2, atol=1e-10)
        np.testing.assert_allclose(direction, s2, atol=1e-10)
        np.testing.assert_allclose(moment, np.cross(q2, s2), atol=1e-9)
        np.testing.assert_allclose(displacement, h2 * th2, atol=1e-9)
        np.testing.assert_allclose(moment, np.cross(p, d), atol=1e-9)


def test_screw_batches_broadcast_and_edge_cases():
    angles = np.linspace(0.1, 3.0, 11)
    many = dq.from_screw([0, 0, 2.0], [1.0, 0, 0], angles, 0.0)
    assert many.shape == (11, 8)
    d, m, a, s = dq.to_screw(many)
    np.testing.assert_allclose(a, angles, atol=1e-12)
    np.testing.assert_allclose(d, np.tile([0, 0, 1.0], (11, 1)), atol=1e-12)
    np.testing.assert_allclose(m, np.tile([0, -1.0, 0], (11, 1)), atol=1e-12)
    np.testing.assert_allclose(s, 0, atol=1e-12)
    # the identity: angle 0 about +X; a pure translation: angle 0, |t| along t/|t|
    d, m, a, s = dq.to_screw([1.0, 0, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(d, [1, 0, 0])
    assert a == 0 and s == 0
    d, m, a, s = dq.to_screw(dq.from_rotation_translation([1, 0, 0, 0], [0, 3.0, 4.0]))
    np.testing.assert_allclose(d, [0, 0.6, 0.8])
    assert a == 0 and abs(s - 5.0) < 1e-15
    with pytest.raises(ValueError, match="direction 0 is zero"):
        dq.from_screw([0, 0, 0], [0, 0, 0], 1.0, 0.0)
    with pytest.raises(ValueError, match="broadcast"):
        dq.from_screw(np.ones((3, 3)), np.ones((2, 3)), 1.0, 0.0)


def test_empty_batches():
    e = np.zeros((0, 8))
    assert dq.multiply(e, e).shape == (0, 8)
    assert dq.inverse(e).shape == (0, 8)
    assert dq.to_matrix(e).shape == (0, 4, 4)
    assert dq.from_matrix(np.zeros((0, 4, 4))).shape == (0, 8)
    assert [x.shape for x in dq.to_screw(e)] == [(0, 3), (0, 3), (0,), (0,)]
