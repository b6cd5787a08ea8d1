"""The core's vectorizable arctangent and closed-form UR IK against numpy and the numpy path."""

import contextlib

import numpy as np
import pytest

from frames.backend import core, numpy_backend
from kinematics import ur

pytestmark = pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")


def atan2_array(y, x, out):
    core().atan2(np.ascontiguousarray(y), np.ascontiguousarray(x), out)


def acos_array(c, out):
    """acos as the UR IK kernel computes it: atan2(√((1 − c)(1 + c)), c)."""
    atan2_array(np.sqrt((1.0 - c) * (1.0 + c)), c, out)


def _ulps(got, want):
    return np.abs(got - want) / np.spacing(np.maximum(np.abs(want), np.finfo(float).tiny))


def test_atan2_within_an_ulp_of_numpy(rng):
    n = 400_000
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8, n)
    # the interval edges of the reduction (7/16, 11/16, 19/16, 39/16) and the axes
    edges = np.array([7 / 16, 11 / 16, 19 / 16, 39 / 16, 1.0, 0.5, 1.5])
    ye = np.concatenate(
        [edges, np.nextafter(edges, 0), np.nextafter(edges, 9), [1.0, -1.0, 0.0, -0.0, 0.0, 1e-300, 1e300]]
    )
    xe = np.concatenate([np.ones(21), [0.0, 0.0, 1.0, 1.0, -1.0, 1.0, 1e-300]])
    y, x = np.concatenate([y, ye, -ye, ye]), np.concatenate([x, xe, xe, -xe])
    out = np.empty_like(y)
    atan2_array(y, x, out)
    assert _ulps(out, np.arctan2(y, x)).max() <= 1.0
    zero = np.empty(2)
    atan2_array(np.array([0.0, -0.0]), np.array([0.0, 0.0]), zero)
    assert zero[0] == 0.0 and zero[1] == 0.0 and np.signbit(zero[1])  # as the C library's


def test_acos_within_two_ulps_of_numpy(rng):
    c = np.concatenate(
        [rng.uniform(-1, 1, 400_000), 1 - 10.0 ** rng.uniform(-16, 0, 2000), -1 + 10.0 ** rng.uniform(-16, 0, 2000)]
    )
    c = np.concatenate([c, [1.0, -1.0, 0.0, np.nextafter(1.0, 0), np.nextafter(-1.0, 0)]])
    out = np.empty_like(c)
    acos_array(c, out)
    assert _ulps(out, np.arccos(c)).max() <= 2.0
    assert out[-5] == 0.0 and out[-4] == np.pi


@pytest.mark.parametrize("name", ["ur5e", "ur10", "ur3e"])
def test_compiled_ur_ik_equals_the_numpy_path(name, rng):
    """Every branch of the blocks kernel against the numpy formulas of ``ur_ik._solve_nominal``
    (a separate implementation with the C library's functions): the same valid flags for random
    poses, the wrist singularity, a straight elbow and poses out of reach, and the same angles
    where the problem is well conditioned (at the singularities an ulp of input moves an angle by
    its square root: there both answers pass the FK check that ``valid`` is), through every block
    size (one pose, a partial block, many blocks on both threads)."""
    r = ur.model(name)
    q = rng.uniform(-np.pi, np.pi, (3000, 6))
    q[:100, 4] = 0.0
    q[100:200, 4] = np.pi
    q[200:300, 4] = rng.uniform(-1e-13, 1e-13, 100)
    q[300:400, 2] = 0.0  # elbow straight
    T = r.fk(q)
    T[400:410, :3, 3] = [3.0, 0.5, 0.2]  # out of reach of them all
    for n in (1, 37, len(T)):
        got = ur.ik(r, T[:n], q_ref=q[:n])
        with numpy_backend():
            want = ur.ik(r, T[:n], q_ref=q[:n])
        assert np.array_equal(got.valid, want.valid)
        d = np.abs(got.q - want.q)
        d = np.minimum(d, 2 * np.pi - d)  # ±π are the same angle
        assert d[400:][got.valid[400:]].max(initial=0.0) < 1e-9
    assert got.valid[:400].any(-1).all() and not got.valid[400:410].any()


def test_angles_are_wrapped_into_the_half_open_interval():
    """``URIKResult.q`` is in (−π, π] on both paths: a pose whose θ1 is exactly ±π gives π."""
    import kinematics.ur.analytic_ik as ur_ik

    r = ur.model("ur5e")
    T = r.fk([np.pi, -1.0, 1.2, -0.4, 0.9, -np.pi])
    for compiled in (True, False):
        with contextlib.nullcontext() if compiled else numpy_backend():
            q = ur.ik(r, T[None]).q
        assert q.min() > -np.pi and q.max() <= np.pi
    np.testing.assert_array_equal(ur_ik._wrap(np.array([np.pi, -np.pi, 3 * np.pi, 0.0])), [np.pi, np.pi, np.pi, 0.0])
