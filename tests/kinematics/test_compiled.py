"""The compiled evaluator (numba, extra ``fast``) against the numpy path and independent references."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast extra (numba) is installed by .ci/run")

from published import reference_fk  # noqa: E402
from robots import branchy_robot as _branchy  # noqa: E402

from kinematics import ur  # noqa: E402
from kinematics._chain_kernels import PARALLEL  # noqa: E402
from kinematics._sincos_kernels import BIG, sincos_array  # noqa: E402


def test_sincos_within_an_ulp_of_numpy(rng):
    quarter = np.arange(-400, 401) * (np.pi / 4)  # every quadrant's edges and middles, signs of both
    v = np.concatenate(
        [
            rng.uniform(-100, 100, 200_000),
            rng.uniform(-1e4, 1e4, 1000),
            rng.uniform(BIG * 0.99, BIG, 1000) * rng.choice([-1.0, 1.0], 1000),
            quarter,
            np.nextafter(quarter, np.inf),
            np.nextafter(quarter, -np.inf),
            [0.0, -0.0, np.pi, -np.pi / 2],
        ]
    )
    c, s = np.empty_like(v), np.empty_like(v)
    sincos_array(v, c, s)
    assert np.abs(c - np.cos(v)).max() <= 2.3e-16 and np.abs(s - np.sin(v)).max() <= 2.3e-16


@pytest.mark.parametrize("n", [1, 7, 255, 257, PARALLEL - 1, PARALLEL + 1])
@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), _branchy], ids=["ur5e", "mimic-prismatic-branch"])
def test_compiled_equals_numpy_fk_and_jacobian(make, n, rng):
    r = make()
    q = rng.uniform(-3, 3, (n, r.dof))
    for frame, base in ((None, None), ("d", "c") if r.name != "ur5e" else ("flange", "base_link")):
        ch = r.chain(frame, base)
        np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=1e-14)
        np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=1e-14)
        np.testing.assert_allclose(r.fk(q[0], frame=frame, base=base), ch.fk_single_numpy(q[0]), atol=1e-14)
    np.testing.assert_allclose(r.jacobian(q[0]), r.chain().jacobian_numpy(q[:1])[0], atol=1e-14)


def test_compiled_against_the_published_table(rng):
    r = ur.model("ur10e")
    q = rng.uniform(-3, 3, (300, 6))
    T = r.fk(q)
    for i in (0, 150, 299):
        np.testing.assert_allclose(T[i], reference_fk("ur10e", q[i]), atol=1e-12)
        np.testing.assert_allclose(r.fk(q[i]), reference_fk("ur10e", q[i]), atol=1e-12)


def test_huge_angles_take_the_library_sine(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (40, 6))
    q[3] = BIG * 3.3
    ch = r.chain()
    np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=1e-9)
    np.testing.assert_allclose(r.fk(q[3]), ch.fk_single_numpy(q[3]), atol=1e-9)


def test_out_writes_into_the_callers_array(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (4, 5, 6))
    out = np.empty((4, 5, 4, 4))
    assert r.fk(q, out=out) is out
    np.testing.assert_allclose(out, r.fk(q), atol=0)
    J = np.empty((4, 5, 6, 6))
    assert r.jacobian(q, out=J) is J
    np.testing.assert_allclose(J, r.jacobian(q), atol=0)
    from kinematics import JointValueError

    with pytest.raises(JointValueError, match="out must be"):
        r.fk(q, out=np.empty((4, 5, 3, 4)))
    frozen = np.empty((4, 5, 4, 4))
    frozen.setflags(write=False)  # numba refused it with a typing error (and tried to compile first)
    with pytest.raises(JointValueError, match=r"'ur5e': out must be a writeable .* read-only"):
        r.fk(q, out=frozen)
    with pytest.raises(JointValueError, match=r"out must be .* got list"):
        r.jacobian(q, out=[[0.0] * 6] * 6)
    with pytest.raises(JointValueError, match=r"out must be .* got float64 \(4, 5, 6, 6\), not C-contiguous"):
        r.jacobian(q, out=np.empty((4, 5, 6, 6), order="F"))


@pytest.mark.parametrize("env", [{"FRAMEKIN_BACKEND": "numpy"}, {"NUMBA_DISABLE_JIT": "1"}], ids=["forced", "jit-off"])
def test_numpy_backend_can_be_forced(env):
    """``FRAMEKIN_BACKEND=numpy`` forces the numpy path, and so does numba's ``NUMBA_DISABLE_JIT``
    (under it the kernels would run as Python, and the IR-emitting ones cannot run at all): FK,
    the Jacobian and UR IK answer (UR5e's DH table gives the zero pose's x, −0.8172 m)."""
    code = (
        "from frames._backend import use_numba; import numpy as np; from kinematics import ur\n"
        "r = ur.model('ur5e'); q = np.full((3, 6), 0.3); T = r.fk(q); r.jacobian(q)\n"
        "near = np.abs(ur.ik(r, T).q - q[:, None]).max(-1).min(-1)  # the branch that is q\n"
        "print(use_numba(), r.fk(np.zeros(6))[0, 3], near.max())"
    )
    run = [sys.executable, "-c", code]
    out = subprocess.run(run, capture_output=True, text=True, timeout=120, env={**os.environ, **env})
    flag, x, err = out.stdout.split()
    assert flag == "False" and abs(float(x) + 0.8172) < 1e-12 and float(err) < 1e-9, out.stderr


@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), _branchy], ids=["ur5e", "mimic-prismatic-branch"])
def test_compiled_lm_solves_and_agrees_with_the_numpy_loop(make, rng, monkeypatch):
    import kinematics.ik as ik

    r = make()
    lo, hi = r.sampling_limits()
    q_true = rng.uniform(lo, hi, (300, r.dof))
    T = r.fk(q_true)
    fast = r.ik(T)
    single = [r.ik(T[i]) for i in range(20)]
    monkeypatch.setattr(ik, "use_numba", lambda: False)
    slow = r.ik(T)
    assert fast.success.mean() >= 0.99 and slow.success.mean() >= 0.99
    from frames.rotations import pose_error

    dp, dr = pose_error(r.fk(fast.q[fast.success]), T[fast.success])  # checked by FK, not by the solver
    assert dp.max() <= 1e-10 and dr.max() <= 1e-10
    for i, s in enumerate(single):
        assert s.success == fast.success[i]
        if s.success:
            dp, dr = pose_error(r.fk(s.q), T[i])
            assert dp <= 1e-10 and dr <= 1e-10


def test_calls_allocate_their_output_and_a_few_mib_only(rng):
    """At N = 1e6 a bool per joint value (np.isfinite(q)) would be 6 MB: the check must not make one.
    With out=, a call allocates next to nothing; without, its output and next to nothing."""
    import tracemalloc

    r = ur.model("ur5e")
    n = 1_000_000
    q = rng.uniform(-3, 3, (n, 6))
    T, J = np.empty((n, 4, 4)), np.empty((n, 6, 6))
    r.fk(q[:20]), r.jacobian(q[:20]), r.fk(q[:20_000]), r.jacobian(q[:20_000])  # kernels loaded first
    calls = (
        (lambda: r.fk(q), T.nbytes),
        (lambda: r.jacobian(q), J.nbytes),
        (lambda: r.fk(q, out=T), 0),
        (lambda: r.jacobian(q, out=J), 0),
    )
    for f, out_bytes in calls:
        tracemalloc.start()
        f()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < out_bytes + 4 * 2**20, (out_bytes, peak)


def test_latency_paths_work_in_any_order(rng):
    q = rng.uniform(-3, 3, 6)
    ref = ur.model("ur5e")
    J_ref, T_ref = ref.chain().jacobian_numpy(q[None])[0], ref.chain().fk_single_numpy(q)
    r = ur.model("ur5e")  # a fresh robot: its default chain not compiled yet
    np.testing.assert_allclose(r.jacobian(q), J_ref, atol=1e-14)
    np.testing.assert_allclose(r.fk(q), T_ref, atol=1e-14)
    r2 = ur.model("ur5e")
    np.testing.assert_allclose(r2.fk(q, frame="flange"), ref.fk(q, frame="flange"), atol=1e-14)
    np.testing.assert_allclose(r2.jacobian(q, frame="flange"), ref.jacobian(q[None], frame="flange")[0], atol=1e-14)
    r2.tree.set_pose("base_link", r2.tree.pose("base_link"))  # an edit: the cached chains must follow
    np.testing.assert_allclose(r2.fk(q), T_ref, atol=1e-14)


class _Sub(np.ndarray):
    pass


def _layouts(q):
    """q as arrays the latency paths' compiled function (called without numba's type matching)
    must not be given: strided, read-only, unaligned, big-endian, float32, a subclass."""
    strided = np.repeat(q, 2)[::2]
    frozen = q.copy()
    frozen.setflags(write=False)
    raw = np.zeros(8 * len(q) + 1, np.uint8)
    unaligned = raw[1:].view(np.float64)
    unaligned[:] = q
    return {
        "strided": strided,
        "read-only": frozen,
        "unaligned": unaligned,
        "big-endian": q.astype(">f8"),
        "float32": q.astype(np.float32),
        "subclass": q.view(_Sub),
    }


def test_latency_paths_take_any_layout_of_q(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, 6)
    r.fk(q)  # the compiled function is loaded
    for name, a in _layouts(q).items():
        qa = np.asarray(a, dtype=float).reshape(6)  # the values as the caller meant them
        T, J = r.fk(a), r.jacobian(a)
        np.testing.assert_allclose(T.reshape(4, 4), r.chain().fk_single_numpy(qa), atol=1e-14, err_msg=name)
        np.testing.assert_allclose(J.reshape(6, 6), r.chain().jacobian_numpy(qa[None])[0], atol=1e-14, err_msg=name)


def _rot(axis: int, c: float, s: float) -> np.ndarray:
    """A turn about x (0) or z (2) from its cosine and sine, written out by hand."""
    R = np.eye(3)
    i, j = (1, 2) if axis == 0 else (0, 1)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def test_every_packed_constant_rebuilds_its_rotation(rng):
    """The kernel applies C's rotation as a signed permutation Q, then Rz(a)·Rx(b)·Rz(c); rebuilt
    here from the packed numbers, each equals the chain's constant. UR's DH constants (α = 0, ±90°)
    are all permutations: no turns at all."""
    from kinematics._packed import HEAD as _HEAD
    from kinematics._packed import REC, pack

    for r, all_perm in ((ur.model("ur5e"), True), (_branchy(), False)):
        ch = r.chain()
        P = pack(ch)
        flags = []
        for k in range(ch.size):
            o = _HEAD + REC * k
            Q = np.zeros((3, 3))
            for j in range(3):
                Q[int(P[o + 5 + j]), j] = P[o + 8 + j]
            R = Q
            if P[o + 4] < 0.5:
                ca, sa, cb, sb, cc, sc = P[o + 23 : o + 29]
                assert sb >= 0.8  # clear of gimbal lock
                R = Q @ _rot(2, ca, sa) @ _rot(0, cb, sb) @ _rot(2, cc, sc)
            flags.append(P[o + 4] > 0.5)
            np.testing.assert_allclose(R, ch.consts[k + 1][:3, :3], atol=1e-15)
            np.testing.assert_allclose(P[o + 11 : o + 14], ch.consts[k + 1][:3, 3], atol=0)
        assert all(flags) == all_perm


@pytest.mark.parametrize("angle", [0.0, 1e-9, 0.3, np.pi / 2, np.pi - 1e-9, np.pi])
def test_compiled_equals_numpy_for_any_constant_rotation(angle, rng):
    """Constants that are near-identity, near-half-turn or generic, on revolute, prismatic and mimic
    joints, against the numpy path's 4×4 products."""
    from scipy.spatial.transform import Rotation

    from kinematics.chain import Chain

    m = 7
    consts = np.tile(np.eye(4), (m + 1, 1, 1))
    axes = rng.normal(size=(m + 1, 3))
    consts[:, :3, :3] = Rotation.from_rotvec(angle * axes / np.linalg.norm(axes, axis=1, keepdims=True)).as_matrix()
    consts[1, :3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    consts[:, :3, 3] = rng.normal(size=(m + 1, 3))
    revolute = np.array([1, 1, 0, 1, 1, 0, 1], bool)
    ch = Chain(consts, revolute, np.array([0, 1, 2, 3, 4, 2, 5]), rng.normal(size=m), rng.normal(size=m), 6)
    ch._prepare_single()
    q = rng.uniform(-3, 3, (300, 6))
    tol = 1e-13  # the tool lies metres away here: 1e-14 relative
    np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=tol)
    np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=tol)
    for qi in q[:5]:
        np.testing.assert_allclose(ch.fk_single(qi), ch.fk_single_numpy(qi), atol=tol)


@pytest.mark.parametrize("dof", range(1, 10))
def test_every_number_of_joints_reads_its_own_angles(dof, rng):
    """The batch kernel reads q four angles of four configurations at a time (the last four
    overlapping when 4 does not divide dof; one at a time below 4 and for the last n mod 4
    configurations): each joint must get its own angle. Joints take q's columns in reverse order,
    so a column read for another would show."""
    from scipy.spatial.transform import Rotation

    from kinematics.chain import Chain

    consts = np.tile(np.eye(4), (dof + 1, 1, 1))
    consts[:, :3, :3] = Rotation.random(dof + 1, random_state=int(rng.integers(1 << 31))).as_matrix()
    consts[:, :3, 3] = rng.normal(size=(dof + 1, 3))
    ch = Chain(consts, np.ones(dof, bool), np.arange(dof)[::-1].copy(), np.ones(dof), np.zeros(dof), dof)
    ch._prepare_single()
    for n in (3, 4, 133):
        q = rng.uniform(-3, 3, (n, dof))
        np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=1e-13)
        np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=1e-13)


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize("n", [300, PARALLEL + 700])
def test_nan_in_a_batch_names_its_first_place(backend, n, rng, monkeypatch):
    """The compiled kernels find NaN and infinity while they read q (no pass of their own); both
    backends name the first bad place, for FK and the Jacobian, with and without out=."""
    import kinematics.chain as chain_mod
    from kinematics import JointValueError

    if backend == "numpy":
        monkeypatch.setattr(chain_mod, "use_numba", lambda: False)
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (2, n // 2, 6))
    q[1, n // 2 - 3, 4] = np.inf
    q[1, n // 2 - 1, 0] = np.nan
    where = f"first at index \\(1, {n // 2 - 3}, 4\\)"
    with pytest.raises(JointValueError, match=where):
        r.fk(q)
    with pytest.raises(JointValueError, match=where):
        r.fk(q, out=np.empty(q.shape[:-1] + (4, 4)))
    with pytest.raises(JointValueError, match=where):
        r.jacobian(q)
    with pytest.raises(JointValueError, match=where):
        r.jacobian(q, out=np.empty(q.shape[:-1] + (6, 6)))
    with pytest.raises(JointValueError, match=r"q = \[.*inf.*\] contains NaN or infinity"):
        r.fk(q[1, n // 2 - 3])
    q[1, n // 2 - 3, 4] = q[1, n // 2 - 1, 0] = 0.5
    np.testing.assert_allclose(r.fk(q)[1, -1], reference_fk("ur5e", q[1, -1]), atol=1e-12)


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_a_chain_gives_nan_for_nan(backend, rng, monkeypatch):
    """Below the robot's boundary check, a chain evaluates what it is given: NaN rows come out NaN
    (never uninitialised memory) and the other rows are right."""
    import kinematics.chain as chain_mod

    if backend == "numpy":
        monkeypatch.setattr(chain_mod, "use_numba", lambda: False)
    ch = ur.model("ur5e").chain()
    q = rng.uniform(-3, 3, (600, 6))
    q[5, 2] = np.nan
    T, J = ch.fk(q), ch.jacobian(q)
    assert np.isnan(T[5, :3]).any() and np.isnan(J[5]).any()
    keep = np.arange(600) != 5
    np.testing.assert_allclose(T[keep][:3], [reference_fk("ur5e", x) for x in q[keep][:3]], atol=1e-12)


def _seven_joints():
    """7 joints: the Jacobian's rows of 42 entries end in two that are not a group of four."""
    from kinematics import Robot

    rows = [(0.34, 0, -1.5), (0, 0.1, 1.5), (0.4, 0, 1.5), (0, 0, -1.5), (0.4, 0, -1.5), (0, 0, 1.5), (0.1, 0, 0)]
    return Robot.from_dh(rows)


@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), _seven_joints], ids=["ur5e", "7-joints"])
@pytest.mark.parametrize("n", [7, 1001, PARALLEL + 333])
def test_outputs_written_past_the_cache_are_the_same(make, n, rng, monkeypatch):
    """Large outputs take non-temporal stores (above ``STREAM`` bytes, lowered here so that small
    ones do): FK and Jacobians equal the ordinary stores' bit for bit, with and without ``out=``,
    for batch sizes with partial blocks and groups of four, and the numpy path's to 1e-14; an
    output that is not 16-byte aligned (where those stores would fault) takes the ordinary ones."""
    from kinematics import _chain_kernels as k

    r = make()
    q = rng.uniform(-3, 3, (n, r.dof))
    T0, J0 = r.fk(q), r.jacobian(q)
    ch = r.chain()
    np.testing.assert_allclose(T0, ch.fk_numpy(q), atol=1e-14)
    np.testing.assert_allclose(J0, ch.jacobian_numpy(q), atol=1e-14)
    monkeypatch.setattr(k, "STREAM", 0)
    assert k.streaming(T0, J0) == 3
    np.testing.assert_array_equal(r.fk(q), T0)
    np.testing.assert_array_equal(r.jacobian(q), J0)
    np.testing.assert_array_equal(r.fk(q, out=np.empty((n, 4, 4))), T0)
    np.testing.assert_array_equal(r.jacobian(q, out=np.empty((n, 6, r.dof))), J0)
    raw = np.empty(n * 16 + 1)
    odd = raw[1:] if raw[1:].ctypes.data % 16 else raw[:-1]  # 8 mod 16
    odd = odd.reshape(n, 4, 4)
    assert odd.ctypes.data % 16 == 8 and k.streaming(odd, k.NO_J) == 0
    np.testing.assert_array_equal(r.fk(q, out=odd), T0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: ur.model("ur5e", tcp_offset=[0, 0, 0.1, 0, 0, 0]),
        _branchy,
        lambda: __import__("kinematics").Robot(_branchy().tree, "c", "d"),  # base on a branch: paths go up
    ],
    ids=["ur5e", "mimic-prismatic-branch", "based-at-a-leaf"],
)
def test_fk_all_in_one_pass_equals_a_chain_per_frame(make, rng):
    """The one-pass fk_all (every frame its predecessor's pose times one edge) against the numpy
    path's chain per frame, for one configuration, leading dimensions, none, and a batch above
    FRAMES_PASS (which takes a compiled chain per frame)."""
    from kinematics import JointValueError
    from kinematics.robot import FRAMES_PASS

    r = make()
    names = r.tree.names
    for shape in [(r.dof,), (2, 3, r.dof), (FRAMES_PASS + 1, r.dof)]:
        q = rng.uniform(-3, 3, shape)
        got = r.fk_all(q)
        assert list(got) == names
        for f in names:
            assert got[f].shape == shape[:-1] + (4, 4)
            want = r.chain(f).fk_numpy(q.reshape(-1, r.dof)).reshape(shape[:-1] + (4, 4))
            np.testing.assert_allclose(got[f], want, atol=1e-14, err_msg=f)
    assert {f: p.shape for f, p in r.fk_all(np.zeros((0, r.dof))).items()} == {f: (0, 4, 4) for f in names}
    sub = r.fk_all(q[0], [names[-1], names[1], names[-1]])  # a subset, one name twice
    assert list(sub) == [names[-1], names[1]]
    np.testing.assert_allclose(sub[names[-1]], r.fk(q[0], frame=names[-1]), atol=1e-14)
    bad = q[:2].copy()
    bad[1, 0] = np.nan
    with pytest.raises(JointValueError, match=r"NaN or infinity \(first at index \(1, 0\)\)"):
        r.fk_all(bad)
    moved = r.tree.pose(names[-1])
    moved[:3, 3] += 0.25
    r.tree.set_pose(names[-1], moved)  # an edited tree gets a new plan
    np.testing.assert_allclose(r.fk_all(q[0])[names[-1]], r.chain(names[-1]).fk_numpy(q[:1])[0], atol=1e-14)


_ODD_LAYOUTS = """
import numpy as np
from kinematics import ur
from kinematics import _chain_kernels as K, _frames_kernels as F, _ik_kernels as I, _ur_ik_kernels as U

def counts():
    kernels = (K._blocks, K.one, F.frames_serial, U.ik_serial, I.lm_solve_one, I.lm_runs_serial)
    return [len(f.signatures) for f in kernels]

r = ur.model("ur5e")
q = np.random.default_rng(0).uniform(-3, 3, (5, 6))
T = r.fk(q)
want = [r.fk(q), r.fk(q[0]), r.jacobian(q), r.jacobian(q[0]), r.fk_all(q)["link3"], r.fk_all(q[0])["link3"],
        ur.ik(r, T).q, ur.ik(r, T[0]).q, r.ik(T[0]).q, r.ik(T[:2]).q]
before = counts()

def odd(a):
    frozen = a.copy()
    frozen.setflags(write=False)
    return frozen, np.asfortranarray(a), np.repeat(a, 2, axis=-1)[..., ::2]

worst = 0.0
for qa in odd(q):
    got = [r.fk(qa), r.fk(qa[0]), r.jacobian(qa), r.jacobian(qa[0]), r.fk_all(qa)["link3"], r.fk_all(qa[0])["link3"]]
    worst = max([worst] + [float(np.abs(g - w).max()) for g, w in zip(got, want)])
for Ta in odd(T):
    got = [ur.ik(r, Ta).q, ur.ik(r, Ta[0]).q, r.ik(Ta[0]).q, r.ik(Ta[:2]).q]
    worst = max([worst] + [float(np.abs(g - w).max()) for g, w in zip(got, want[6:])])
print(before == counts(), before, counts(), worst)
"""


def test_odd_layouts_compile_no_kernel_of_their_own():
    """Read-only, Fortran-ordered and strided q and poses reach every compiled path in the one
    layout the kernels are compiled for (numba compiles a specialization, seconds on an empty
    cache, for each other layout), with the same answers. In a fresh process, so that no
    earlier test's calls count."""
    out = subprocess.run([sys.executable, "-c", _ODD_LAYOUTS], capture_output=True, text=True, timeout=600)
    same, *_, worst = out.stdout.split()
    assert same == "True" and float(worst) < 1e-14, out.stdout + out.stderr  # other paths, same kernels


_CACHE_USE = """
import sys
sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in repr(f)]  # an editable install maps the names
sys.path.insert(0, sys.argv[1])
import numpy as np
from kinematics import ur, _chain_kernels as K
ur.model("ur5e").fk(np.zeros((5, 6)))
s = K._blocks.stats
print(K.__file__, sum(s.cache_hits.values()), sum(s.cache_misses.values()))
"""


def test_a_cached_kernel_is_recompiled_when_a_file_it_uses_changes(tmp_path):
    """numba checks a cached kernel against its own file only; the batch kernel's IR comes from
    other files (`_blocks_ir.py` and the helpers it uses). Editing one of them must not leave the
    old machine code in use: a fresh copy of the packages compiles (a miss), loads (a hit), and
    compiles again after `_blocks_ir.py` changes."""
    import shutil

    root = Path(__file__).resolve().parents[2]
    for pkg in ("frames", "kinematics"):
        shutil.copytree(root / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def use():
        run = [sys.executable, "-c", _CACHE_USE, str(tmp_path)]
        out = subprocess.run(run, capture_output=True, text=True, env=env, timeout=300)
        where, hits, misses = out.stdout.split()
        assert where.startswith(str(tmp_path)), out.stderr
        return int(hits), int(misses)

    assert use() == (0, 1)
    assert use() == (1, 0)
    with open(tmp_path / "kinematics" / "_blocks_ir.py", "a") as f:
        f.write("\n# edited\n")
    assert use() == (0, 1)
    assert use() == (1, 0)


def test_lm_pose_error_and_solve_against_scipy_and_numpy(rng):
    """The LM kernel's pose error (IR): the position difference, then the rotation vector of
    ``R_G·R_Tᵀ``, against scipy's ``as_rotvec``, for random rotations and ones within 1e-9 of π
    (Shepperd's quaternion branch, each of the three cases that occur there: axes near x, y, z);
    its Cholesky solve against ``np.linalg.solve``, and False for a matrix that is not positive
    definite."""
    from numba import njit
    from scipy.spatial.transform import Rotation

    from kinematics._ik_ir import pose_error, solve_spd

    @njit
    def error_of(T, G, e):
        pose_error(T, G, e)

    @njit
    def solve(A, b, x):
        return solve_spd(A, b, x)

    axes = [rng.normal(size=3) for _ in range(20)] + [np.eye(3)[k] + 1e-3 * rng.normal(size=3) for k in range(3)]
    angles = [rng.uniform(0, np.pi) for _ in range(20)] + [np.pi - 1e-9, np.pi, np.pi - 1e-3]
    for axis, angle in zip(axes * 2, angles + angles[::-1]):
        T, G = np.eye(4), np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        T[:3, 3], G[:3, 3] = rng.normal(size=3), rng.normal(size=3)
        step = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()
        G[:3, :3] = step @ T[:3, :3]
        e = np.empty(6)
        error_of(T, G, e)
        np.testing.assert_allclose(e[:3], G[:3, 3] - T[:3, 3], atol=1e-15)
        want = Rotation.from_matrix(G[:3, :3] @ T[:3, :3].T).as_rotvec()
        if np.linalg.norm(want) > np.pi - 1e-6:  # at π, ±axis are the same rotation
            want = want if want @ e[3:] >= 0 else -want
        np.testing.assert_allclose(e[3:], want, atol=1e-8)
    for n in (1, 3, 6, 7):
        M = rng.normal(size=(n, n))
        A, b = M @ M.T + n * np.eye(n), rng.normal(size=n)
        x = np.empty(n)
        assert solve(A.copy(), b, x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12)
    assert not solve(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2), np.empty(2))
