"""The compiled core (frames._core, C++) against the numpy path and independent references."""

import os
import subprocess
import sys

import numpy as np
import pytest
from published import reference_fk
from robots import branchy_robot as _branchy

from frames.backend import core, numpy_backend
from kinematics import ur
from kinematics.chain import PARALLEL

# the numpy pass of CI (FRAMEKIN_BACKEND=numpy) has no core to check; every other run does
pytestmark = pytest.mark.skipif(core() is None, reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")
BIG = 1e5  # core/fmath.hpp's SINCOS_BIG: beyond it the C library's sine serves


def _single_numpy(ch, q):
    return ch.fk_numpy(np.asarray(q, float)[None])[0]


@pytest.mark.parametrize("n", [1, 7, 255, 257, PARALLEL - 1, PARALLEL + 1])
@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), _branchy], ids=["ur5e", "mimic-prismatic-branch"])
def test_compiled_equals_numpy_fk_and_jacobian(make, n, rng):
    r = make()
    q = rng.uniform(-3, 3, (n, r.dof))
    for frame, base in ((None, None), ("d", "c") if r.name != "ur5e" else ("flange", "base_link")):
        ch = r.chain(frame, base)
        np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=1e-14)
        np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=1e-14)
        np.testing.assert_allclose(r.fk(q[0], frame=frame, base=base), _single_numpy(ch, q[0]), atol=1e-14)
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
    np.testing.assert_allclose(r.fk(q[3]), _single_numpy(ch, q[3]), atol=1e-9)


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
    frozen.setflags(write=False)
    with pytest.raises(JointValueError, match=r"'ur5e': out must be a writeable .* read-only"):
        r.fk(q, out=frozen)
    with pytest.raises(JointValueError, match=r"out must be .* got list"):
        r.jacobian(q, out=[[0.0] * 6] * 6)
    with pytest.raises(JointValueError, match=r"out must be .* got float64 \(4, 5, 6, 6\), not C-contiguous"):
        r.jacobian(q, out=np.empty((4, 5, 6, 6), order="F"))


def test_numpy_backend_can_be_forced():
    """``FRAMEKIN_BACKEND=numpy`` forces the numpy path: FK, the Jacobian and UR IK answer (UR5e's
    DH table gives the zero pose's x, −0.8172 m), and the core is never imported."""
    code = (
        "import sys; from frames import backend; import numpy as np; from kinematics import ur\n"
        "r = ur.model('ur5e'); q = np.full((3, 6), 0.3); T = r.fk(q); r.jacobian(q)\n"
        "near = np.abs(ur.ik(r, T).q - q[:, None]).max(-1).min(-1)  # the branch that is q\n"
        "print(backend.name(), 'frames._core' in sys.modules, r.fk(np.zeros(6))[0, 3], near.max())"
    )
    run = [sys.executable, "-c", code]
    out = subprocess.run(
        run, capture_output=True, text=True, timeout=120, env={**os.environ, "FRAMEKIN_BACKEND": "numpy"}
    )
    name, loaded, x, err = out.stdout.split()
    assert name == "numpy" and loaded == "False", out.stderr
    assert abs(float(x) + 0.8172) < 1e-12 and float(err) < 1e-9, out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: ur.model("ur5e"), _branchy], ids=["ur5e", "mimic-prismatic-branch"])
def test_compiled_lm_solves_and_agrees_with_the_numpy_loop(make, rng):
    r = make()
    lo, hi = r.sampling_limits()
    q_true = rng.uniform(lo, hi, (300, r.dof))
    T = r.fk(q_true)
    fast = r.ik(T)
    single = [r.ik(T[i]) for i in range(20)]
    with numpy_backend():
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


@pytest.mark.slow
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
    J_ref, T_ref = ref.chain().jacobian_numpy(q[None])[0], _single_numpy(ref.chain(), q)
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
    """q as arrays the latency paths' compiled function must not be given as they are: strided,
    read-only, unaligned, big-endian, float32, a subclass."""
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
        np.testing.assert_allclose(T.reshape(4, 4), _single_numpy(r.chain(), qa), atol=1e-14, err_msg=name)
        np.testing.assert_allclose(J.reshape(6, 6), r.chain().jacobian_numpy(qa[None])[0], atol=1e-14, err_msg=name)


def test_every_packed_constant_rebuilds_its_rotation(rng):
    """The core applies C's rotation as a signed permutation (column j is σ_j·e_{p_j}) or, when it is
    not one, as its 3×3; rebuilt here from the packed numbers, each equals the chain's constant.
    UR's DH constants (α = 0, ±90°) are all permutations."""
    from kinematics._packed import HEAD as _HEAD
    from kinematics._packed import REC, pack

    for r, all_perm in ((ur.model("ur5e"), True), (_branchy(), False)):
        ch = r.chain()
        P = pack(ch)
        flags = []
        for k in range(ch.size):
            o = _HEAD + REC * k
            R = P[o + 14 : o + 23].reshape(3, 3)
            if P[o + 4] > 0.5:
                R = np.zeros((3, 3))
                for j in range(3):
                    R[int(P[o + 5 + j]), j] = P[o + 8 + j]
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
    q = rng.uniform(-3, 3, (300, 6))
    tol = 1e-13  # the tool lies metres away here: 1e-14 relative
    np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=tol)
    np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=tol)
    for qi in q[:5]:
        np.testing.assert_allclose(ch.fk_single(qi), _single_numpy(ch, qi), atol=tol)


def test_constant_rotations_with_zeros_skip_their_terms_and_keep_the_answer(rng):
    """A constant rotation about one axis (the Panda's hand: Rz(−45°) after joint 7) renames the
    column it leaves fixed and builds the other two from two terms each (core/chain_kernel.hpp).
    Against the numpy path's full 4×4 products, and single calls against their batch rows."""
    from scipy.spatial.transform import Rotation

    from kinematics.chain import Chain

    def about(axis, a):
        return Rotation.from_rotvec(a * np.eye(3)[axis]).as_matrix()

    rots = [
        about(2, -np.pi / 4),
        about(0, 0.7),
        about(1, -2.1),
        about(2, 1.1) @ np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]),  # a turn after a signed permutation
        Rotation.from_rotvec([0.3, -0.4, 0.0]).as_matrix(),  # no zero entry
        about(0, np.pi / 2) @ about(2, 0.4),  # zeros in other places
        about(1, 0.25),
    ]
    m = len(rots)
    consts = np.tile(np.eye(4), (m + 1, 1, 1))
    consts[1:, :3, :3] = rots
    consts[:, :3, 3] = rng.normal(size=(m + 1, 3))
    revolute = np.array([1, 1, 0, 1, 1, 1, 1], bool)
    ch = Chain(consts, revolute, np.arange(m), np.ones(m), np.zeros(m), m)
    q = rng.uniform(-3, 3, (300, m))
    T, J = ch.fk(q), ch.jacobian(q)
    np.testing.assert_allclose(T, ch.fk_numpy(q), atol=1e-14)
    np.testing.assert_allclose(J, ch.jacobian_numpy(q), atol=1e-14)
    for i in (0, 129, 299):
        np.testing.assert_array_equal(ch.fk_single(q[i]), T[i])


@pytest.mark.parametrize("dof", range(1, 10))
def test_every_number_of_joints_reads_its_own_angles(dof, rng):
    """Each joint must get its own angle, for every number of joints and batches with partial
    blocks. Joints take q's columns in reverse order, so a column read for another would show."""
    from scipy.spatial.transform import Rotation

    from kinematics.chain import Chain

    consts = np.tile(np.eye(4), (dof + 1, 1, 1))
    consts[:, :3, :3] = Rotation.random(dof + 1, random_state=int(rng.integers(1 << 31))).as_matrix()
    consts[:, :3, 3] = rng.normal(size=(dof + 1, 3))
    ch = Chain(consts, np.ones(dof, bool), np.arange(dof)[::-1].copy(), np.ones(dof), np.zeros(dof), dof)
    for n in (3, 4, 133):
        q = rng.uniform(-3, 3, (n, dof))
        np.testing.assert_allclose(ch.fk(q), ch.fk_numpy(q), atol=1e-13)
        np.testing.assert_allclose(ch.jacobian(q), ch.jacobian_numpy(q), atol=1e-13)


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize("n", [300, PARALLEL + 700])
def test_nan_in_a_batch_names_its_first_place(backend, n, rng):
    """The core finds NaN and infinity while it reads q (no pass of its own); both backends name
    the first bad place, for FK and the Jacobian, with and without out=."""
    import contextlib

    with numpy_backend() if backend == "numpy" else contextlib.nullcontext():
        _nan_places(n, rng)


def _nan_places(n, rng):
    from kinematics import JointValueError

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
def test_a_chain_reports_nan_and_is_right_elsewhere(backend, rng):
    """Below the robot's boundary check, a chain reports the first row holding NaN; the rows of the
    batch without NaN that it computed are right."""
    import contextlib

    with numpy_backend() if backend == "numpy" else contextlib.nullcontext():
        ch = ur.model("ur5e").chain()
        q = rng.uniform(-3, 3, (600, 6))
        q[300, 2] = np.nan
        T, bad = ch.fk_checked(q)
        J, bad_j = ch.jacobian_checked(q)
        assert bad == bad_j == 300
        T_ok = ch.fk(q[:300])
    np.testing.assert_allclose(T_ok[:3], [reference_fk("ur5e", x) for x in q[:3]], atol=1e-12)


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
    from kinematics import chain as k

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
    assert odd.ctypes.data % 16 == 8 and k.streaming(odd) == 0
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
    """fk_all (every frame's chain in one call) against the numpy path's chain per frame, for one
    configuration, leading dimensions, none, and a batch; each frame's pose bit for bit what fk gives."""
    from kinematics import JointValueError

    FRAMES_PASS = 128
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
            np.testing.assert_array_equal(got[f], r.fk(q, frame=f), err_msg=f)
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


def test_odd_layouts_give_the_same_answers(rng):
    """Read-only, Fortran-ordered and strided q and poses reach every compiled path in the one
    layout the core takes, with the same answers (bit for bit: the same formula)."""
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, (5, 6))
    T = r.fk(q)
    want = [r.fk(q), r.fk(q[0]), r.jacobian(q), r.jacobian(q[0]), r.fk_all(q)["link3"], r.fk_all(q[0])["link3"]]
    want_ik = [ur.ik(r, T).q, ur.ik(r, T[0]).q, r.ik(T[0]).q, r.ik(T[:2]).q]

    def odd(a):
        frozen = a.copy()
        frozen.setflags(write=False)
        return frozen, np.asfortranarray(a), np.repeat(a, 2, axis=-1)[..., ::2]

    for qa in odd(q):
        got = [
            r.fk(qa),
            r.fk(qa[0]),
            r.jacobian(qa),
            r.jacobian(qa[0]),
            r.fk_all(qa)["link3"],
            r.fk_all(qa[0])["link3"],
        ]
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w)
    for Ta in odd(T):
        got = [ur.ik(r, Ta).q, ur.ik(r, Ta[0]).q, r.ik(Ta[0]).q, r.ik(Ta[:2]).q]
        for g, w in zip(got, want_ik):
            np.testing.assert_array_equal(g, w)


def test_lm_pose_error_and_solve_against_scipy_and_numpy(rng):
    """The LM kernel's pose error: the position difference, then the rotation vector of
    ``R_G·R_Tᵀ``, against scipy's ``as_rotvec``, for random rotations and ones within 1e-9 of π
    (Shepperd's quaternion branch, each of the three cases that occur there: axes near x, y, z);
    its Cholesky solve against ``np.linalg.solve``, and False for a matrix that is not positive
    definite."""
    from scipy.spatial.transform import Rotation

    error_of, solve = core().pose_error, core().solve_spd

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


def test_a_chain_refuses_an_out_of_another_layout(rng):
    """Chain.fk(q, out=<Fortran-ordered>) had returned an unwritten array: now refused, like every
    out= that is not a writeable C-contiguous float64 array of the right shape."""
    from kinematics import JointValueError

    ch = ur.model("ur5e").chain()
    q = rng.uniform(-3, 3, (5, 6))
    for bad in (np.empty((5, 4, 4), order="F"), np.empty((5, 4, 4), np.float32), np.empty((4, 4, 4))):
        with pytest.raises(JointValueError, match="out must be"):
            ch.fk(q, out=bad)
        with pytest.raises(JointValueError, match="out must be"):
            ch.jacobian(q, pose_out=bad)
