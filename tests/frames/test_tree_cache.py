"""The compiled root-pose cache (change stamps, frames._root_pose_arrays) against the dict cache and an
independent product of stored edges, through random edits: add, remove, reparent (keeping the
pose or the world pose), set_pose and joint values."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from frames import FrameTree
from frames.backend import use_compiled
from frames.transforms import rot_z

pytestmark = pytest.mark.skipif(not use_compiled(), reason="the compiled core is switched off (FRAMEKIN_BACKEND=numpy)")


class SpinZ:
    """A minimal joint (the JointLike protocol): rotation about z by q, hand-written with rot_z."""

    dof, mimic, limits = 1, None, None

    def __init__(self, name):
        self.name = name

    def transform(self, q):
        return rot_z(q)

    def to_dict(self):
        return {"type": "spin", "name": self.name}


def _pose(rng):
    P = np.eye(4)
    P[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
    P[:3, 3] = rng.normal(size=3)
    return P


def _independent(t, values, name):
    # walk parents and multiply stored poses and joint motions, root first
    chain = []
    while name != t.root:
        j = t.joint(name)
        chain.append(t.pose(name) @ (rot_z(values.get(j.name, 0.0)) if j is not None else np.eye(4)))
        name = t.parent(name)
    out = np.eye(4)
    for E in reversed(chain):
        out = out @ E
    return out


@pytest.mark.slow
@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_compiled_cache_agrees_with_dict_cache_and_hand_product(seed):
    rng = np.random.default_rng(seed)
    fast, ref = FrameTree(), FrameTree()
    assert fast._build_fast()  # at once, not after HOT uses
    ref.HOT = 10**9  # the numpy path's dict cache, for good
    assert fast._fast is not None and ref._fast is None
    names, values, k = ["world"], {}, 0
    for _ in range(120):
        op = rng.integers(6) if len(names) > 3 else 0
        if op == 0:  # add, sometimes with a joint
            k += 1
            name, parent, P = f"f{k}", names[rng.integers(len(names))], _pose(rng)
            joint = SpinZ(f"j{k}") if rng.random() < 0.3 else None
            for t in (fast, ref):
                t.add_frame(name, parent, P, joint=joint)
            names.append(name)
        elif op == 1:  # set_pose of a fixed frame
            name = names[1 + rng.integers(len(names) - 1)]
            if fast.joint(name) is None:
                P = _pose(rng)
                for t in (fast, ref):
                    t.set_pose(name, P)
        elif op == 2:  # joint values
            joints = list(fast.joints)
            if joints:
                v = {joints[rng.integers(len(joints))]: float(rng.uniform(-3, 3))}
                values.update(v)
                for t in (fast, ref):
                    t.set_joints(v)
        elif op == 3:  # reparent, without making a cycle
            name, parent = names[1 + rng.integers(len(names) - 1)], names[rng.integers(len(names))]
            if name not in fast.ancestors(parent):
                keep = bool(rng.random() < 0.5)
                for t in (fast, ref):
                    t.reparent(name, parent, keep_world_pose=keep)
        elif op == 4:  # remove a subtree (its slots get reused by later frames)
            name = names[1 + rng.integers(len(names) - 1)]
            gone = set(fast.names)
            for t in (fast, ref):
                t.remove(name, recursive=True)
            gone -= set(fast.names)
            names = [n for n in names if n not in gone]
        a, b = names[rng.integers(len(names))], names[rng.integers(len(names))]
        got = fast.lookup(a, b)
        np.testing.assert_allclose(got, ref.lookup(a, b), atol=1e-9)
        expect = np.linalg.inv(_independent(fast, values, a)) @ _independent(fast, values, b)
        np.testing.assert_allclose(got, expect, atol=1e-9)
        assert got[3].tolist() == [0.0, 0.0, 0.0, 1.0]


def test_compiled_set_pose_refuses_what_the_checked_path_refuses():
    t = FrameTree()
    t.add_frame("a", "world")
    t._build_fast()
    bad = np.eye(4)
    bad[0, 0] = 1.01  # not orthonormal
    with pytest.raises(Exception, match="frame 'a'"):
        t.set_pose("a", bad)
    nan = np.eye(4)
    nan[1, 3] = np.nan
    with pytest.raises(Exception, match="frame 'a'"):
        t.set_pose("a", nan)
    row = np.eye(4)
    row[3, 0] = 1e-20  # the last row must be exactly 0 0 0 1
    with pytest.raises(Exception, match="last row"):
        t.set_pose("a", row)
    assert np.array_equal(t.lookup("world", "a"), np.eye(4))  # nothing was written
    with pytest.raises(KeyError):
        t.set_pose("nope", np.eye(4))
    with pytest.raises(Exception, match="root"):
        t.set_pose("world", np.eye(4))


def test_compiled_set_pose_takes_any_layout_and_dtype():
    rng = np.random.default_rng(3)
    P = _pose(rng)
    t = FrameTree()
    t.add_frame("a", "world")
    t._build_fast()
    t.set_pose("a", np.eye(4))  # the kernel's one specialization
    ro = P.copy()
    ro.setflags(write=False)
    ints = np.eye(4, dtype=int)
    ints[:3, 3] = [1, 2, 3]
    # Fortran order, read-only, float32, integers: the checked path takes what the kernel's declared
    # signature does not; each lands as the same pose
    f32 = ints.astype(np.float32)
    for pose, expect in ((np.asfortranarray(P), P), (ro, P), (f32, ints), (P, P), (ints, ints), (P, P)):
        t.set_pose("a", pose)
        np.testing.assert_array_equal(t.lookup("world", "a"), expect)
    with pytest.raises(Exception, match="frame 'a'"):
        t.set_pose("a", np.eye(3))  # a float64 C array of the wrong shape: the kernel refuses it
    np.testing.assert_array_equal(t.lookup("world", "a"), P)


def test_poses_set_on_the_compiled_path_survive_growth_slot_reuse_and_saving(tmp_path):
    # set_pose stores a fixed frame's pose as a view of the edge the kernel wrote: the cache's
    # arrays are reallocated when it grows and a removed frame's slot is reused
    rng = np.random.default_rng(5)
    t = FrameTree()
    t._build_fast()
    want = {}
    for k in range(3):
        t.add_frame(f"a{k}", "world")
        want[f"a{k}"] = _pose(rng)
        t.set_pose(f"a{k}", want[f"a{k}"])
    for k in range(300):  # 64 slots at first: several reallocations
        want[f"b{k}"] = _pose(rng)
        t.add_frame(f"b{k}", f"a{k % 3}", want[f"b{k}"])
    want["a1"] = _pose(rng)
    t.set_pose("a1", want["a1"])  # after the growth
    t.remove("b7")
    del want["b7"]
    t.add_frame("c", "b8", np.eye(4))  # into b7's slot
    want["c"] = _pose(rng)
    t.set_pose("c", want["c"])
    for name, P in want.items():
        got = t.pose(name)
        np.testing.assert_array_equal(got, P)
        got[0, 3] += 1.0  # a copy: the tree is untouched
    np.testing.assert_array_equal(t.pose("a1"), want["a1"])
    expect = want["a2"] @ want["b8"] @ want["c"]
    np.testing.assert_allclose(t.lookup("world", "c"), expect, atol=1e-12)
    t.save(tmp_path / "t.json")
    back = FrameTree.load(tmp_path / "t.json")
    for name, P in want.items():
        np.testing.assert_array_equal(back.pose(name), P)


def test_batched_stored_values_hand_over_to_the_dict_cache():
    t = FrameTree()
    t.add_frame("a", "world", joint=SpinZ("j"))
    t._build_fast()
    t.set_joints({"j": 0.5})
    np.testing.assert_allclose(t.lookup("world", "a"), rot_z(0.5), atol=1e-15)
    t.set_joints({"j": np.array([0.1, 0.2])})  # batched: the compiled cache gives up at the next lookup
    with pytest.raises(Exception, match="batched"):
        t.lookup("world", "a")
    assert t._fast is None
    np.testing.assert_allclose(t.lookup("world", "a", joints={"j": 0.3}), rot_z(0.3), atol=1e-15)


def test_a_tree_in_use_builds_its_cache_and_a_pickled_one_again():
    import pickle

    t = FrameTree()
    t.add_frame("a", "world", rot_z(0.3))
    t.add_frame("b", "a", rot_z(0.4))
    assert t._fast is None  # built at the first use
    first = t.lookup("world", "b")
    np.testing.assert_allclose(first, rot_z(0.7), atol=1e-15)
    assert t._fast is not None
    for _ in range(40):  # the same bits at every use (the dict cache never answers in between)
        np.testing.assert_array_equal(t.lookup("world", "b"), first)
    u = pickle.loads(pickle.dumps(t))
    assert u._fast is None  # rebuilt where it lands, once in use there
    for _ in range(u.HOT + 1):
        np.testing.assert_allclose(u.lookup("world", "b"), rot_z(0.7), atol=1e-15)
    assert u._fast is not None
