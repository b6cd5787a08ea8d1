"""Same question, same bits: within one process an answer does not depend on the batch size, on
``out=``, on a single or a batched call, on history or on which cache served it, on either
backend; the two backends agree within 1e-15 (the contract in DESIGN.md)."""

import contextlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from robots import branchy_robot

from frames import FrameTree
from frames.backend import core, numpy_backend
from frames.transforms import rot_x, rot_z
from kinematics import ur
from kinematics.chain import CHUNK, PARALLEL

BACKENDS = ["compiled", "numpy"] if core() is not None else ["numpy"]


def _backend(name):
    return numpy_backend() if name == "numpy" else contextlib.nullcontext()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), branchy_robot], ids=["ur5e", "mimic-prismatic-branch"])
def test_every_path_gives_the_same_bits(backend, make, rng):
    r = make()
    n = CHUNK + 130
    q = rng.uniform(-3, 3, (n, r.dof))
    with _backend(backend):
        T, J = r.fk(q), r.jacobian(q)
        out, Jout = np.empty_like(T), np.empty_like(J)
        r.fk(q, out=out)
        r.jacobian(q, out=Jout)
        np.testing.assert_array_equal(out, T)
        np.testing.assert_array_equal(Jout, J)
        for i in (0, 1, 127, 128, CHUNK - 1, CHUNK, n - 1):  # single calls: the same bits as the row
            np.testing.assert_array_equal(r.fk(q[i]), T[i])
            np.testing.assert_array_equal(r.jacobian(q[i]), J[i])
        for m in (1, 5, 33, 129):  # any batch size
            np.testing.assert_array_equal(r.fk(q[:m]), T[:m])
            np.testing.assert_array_equal(r.jacobian(q[-m:]), J[-m:])
        np.testing.assert_array_equal(r.fk(q.reshape(2, -1, r.dof)).reshape(-1, 4, 4), T)
        np.testing.assert_array_equal(r.fk(q[:7]), T[:7])  # and after all that: no history
        for f in r.tree.names[:4]:
            np.testing.assert_array_equal(r.fk_all(q[:3])[f], r.fk(q[:3], frame=f))


@pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
def test_parallel_batches_give_the_same_bits(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (PARALLEL + 333, 6))
    T, J = r.fk(q), r.jacobian(q)
    np.testing.assert_array_equal(T[-500:], r.fk(q[-500:]))
    np.testing.assert_array_equal(J[:500], r.jacobian(q[:500]))


@pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
def test_a_joint_value_on_a_quarter_turn_gives_its_bits_in_any_block(rng):
    """The kernels' sine and cosine take a second pass for values near a multiple of π/2 or large
    (fmath.hpp's sincos_block). Such a value must give the same pose alone as among random
    neighbours, and its neighbours the same poses as without it."""
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (300, 6))
    special = np.array([0.0, -np.pi / 2, np.pi, 3 * np.pi / 2, np.nextafter(np.pi / 2, 4), 2e4 * np.pi])
    T_plain = r.fk(q)
    q2 = q.copy()
    q2[130, :] = special  # the UR home pose's kind of values, in the second block of 128
    q2[131, 2] = 1e5 + 0.25  # beyond the polynomial: the C library's sine
    T = r.fk(q2)
    np.testing.assert_array_equal(T[130], r.fk(q2[130]))
    np.testing.assert_array_equal(T[131], r.fk(q2[131]))
    keep = np.ones(300, bool)
    keep[[130, 131]] = False
    np.testing.assert_array_equal(T[keep], T_plain[keep])


@pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_backends_agree_within_1e_15(seed):
    rng = np.random.default_rng(seed)
    r = ur.model("ur5e")
    q = rng.uniform(-2 * np.pi, 2 * np.pi, (50, 6))
    T, J = r.fk(q), r.jacobian(q)
    with numpy_backend():
        Tn, Jn = r.fk(q), r.jacobian(q)
    assert np.abs(T - Tn).max() <= 1e-15 and np.abs(J - Jn).max() <= 1e-15


@pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
def test_both_instruction_sets_give_the_same_bits(rng):
    c = core()
    if c.isa() != "avx2":
        pytest.skip("this processor has no AVX2: one instruction set only")
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (1000, 6))
    T, J = r.fk(q), r.jacobian(q)
    sol = ur.ik(r, T)
    from kinematics.collision import Scene

    cell = Scene.from_robot(r)
    hit, dist = cell.in_collision(q), cell.distance(q).distance
    try:
        c.set_isa("base")
        np.testing.assert_array_equal(r.fk(q), T)
        np.testing.assert_array_equal(r.jacobian(q), J)
        np.testing.assert_array_equal(ur.ik(r, T).q, sol.q)
        np.testing.assert_array_equal(cell.in_collision(q), hit)  # capsule pairs lane by lane
        np.testing.assert_array_equal(cell.distance(q).distance, dist)
    finally:
        c.set_isa("avx2")


@pytest.mark.parametrize("backend", BACKENDS)
def test_ur_ik_of_one_pose_is_its_row_of_a_batch(backend, rng):
    r = ur.model("ur10e")
    with _backend(backend):
        T = r.fk(rng.uniform(-3, 3, (300, 6)))
        batch = ur.ik(r, T)
        for i in (0, 63, 64, 299):
            one = ur.ik(r, T[i])
            np.testing.assert_array_equal(one.q, batch.q[i])
            np.testing.assert_array_equal(one.valid, batch.valid[i])


@pytest.mark.parametrize("backend", BACKENDS)
def test_tree_lookups_do_not_change_with_use(backend):
    with _backend(backend):
        t = FrameTree()
        t.add_frame("a", "world", rot_z(0.3) @ rot_x(0.2))
        t.add_frame("b", "a", rot_z(0.4))
        t.add_frame("c", "world", rot_x(1.1))
        first = t.lookup("c", "b")
        for _ in range(100):  # past any switch of caches
            np.testing.assert_array_equal(t.lookup("c", "b"), first)
        t.set_pose("a", rot_z(0.3) @ rot_x(0.2))  # an edit back to the same pose: the same answer
        np.testing.assert_array_equal(t.lookup("c", "b"), first)


@pytest.mark.skipif(core() is None, reason="the compiled core's two collision paths (numpy has one)")
def test_collision_from_joint_values_gives_the_bits_of_the_edge_path(rng):
    # the core answers primitive scenes from joint values, a block of poses at a time in column form;
    # scenes with meshes take the link edges first: both must give the distances bit for bit
    from frames.backend import kernel_array
    from kinematics.collision import Box, HalfSpace, Scene, Sphere
    from kinematics.collision import queries as Q

    robot = ur.model("ur5e")
    s = Scene()
    s.add_robot(robot, pose=rot_z(0.3), prefix="a/")  # a mount that is not the identity
    s.add_robot(
        robot, pose=rot_x(0.1) @ np.array([[1, 0, 0, 0.7], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]), prefix="b/"
    )  # the second robot's columns 6-11
    s.add_obstacle("floor", HalfSpace(), pose=np.eye(4))
    s.add_obstacle("post", Box((0.1, 0.1, 1.0)), pose=rot_z(0.2))
    s.add_geometry("a/wrist_3_link", Sphere(0.05))
    pk = s.compiled()
    for n in (1, 127, 300):
        q = np.ascontiguousarray(rng.uniform(-np.pi, np.pi, (n, 12)))
        fused = Q._pair_distances(pk, q, True)
        edges = Q._pair_distances(pk, q, True, F=Q._frames(pk, q))
        np.testing.assert_array_equal(fused[0], edges[0])
        np.testing.assert_array_equal(fused[1], edges[1])
        with numpy_backend():  # the numpy formulas on numpy's FK: the same distances to rounding
            d_np = Q._pair_distances(pk, q, False)[0]
        np.testing.assert_allclose(d_np, fused[0], rtol=0, atol=1e-12)
        hit = np.zeros(n, dtype=bool)
        core().collision_any_q(*Q._q_args(pk, kernel_array(q)), 0.0, hit, 2)
        np.testing.assert_array_equal(hit, (fused[0] <= 0).any(-1))
