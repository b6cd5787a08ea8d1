"""FrameTree: lookups against hand values and independent products, edits, errors, threads."""

import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from frames import FrameTree, translation
from frames.errors import (
    CycleError,
    DuplicateFrameError,
    FrameError,
    InvalidTransformError,
    UnknownFrameError,
    UnknownJointError,
)


class ZJoint:
    """A test joint: rotation about z by q, written out by hand (no framekin code)."""

    dof, mimic, limits = 1, None, None

    def __init__(self, name):
        self.name = name

    def transform(self, q):
        q = np.asarray(q, float)
        c, s = np.cos(q), np.sin(q)
        T = np.zeros(q.shape + (4, 4))
        T[..., 0, 0], T[..., 0, 1], T[..., 1, 0], T[..., 1, 1] = c, -s, s, c
        T[..., 2, 2] = T[..., 3, 3] = 1
        return T


def hand_pose(t, yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0, t[0]], [s, c, 0, t[1]], [0, 0, 1, t[2]], [0, 0, 0, 1.0]])


@pytest.fixture
def scene():
    t = FrameTree()
    t.add_frame("table", "world", hand_pose([1, 0, 0.7], 0))
    t.add_frame("cup", "table", hand_pose([0.2, 0.1, 0], np.pi / 2))
    t.add_frame("camera", "world", origin=[0, 0, 2], axes=([1, 0, 0], [0, -1, 0], [0, 0, -1]))
    t.add_frame("mirror", "world", origin=[0, 1, 0], axes=([1, 0, 0], [0, 1, 0], [0, 0, -1]))  # left-handed
    return t


def test_lookup_hand_values(scene):
    # The cup origin in world: table (1, 0, 0.7) + (0.2, 0.1, 0).
    np.testing.assert_allclose(scene.lookup("world", "cup")[:3, 3], [1.2, 0.1, 0.7], atol=1e-15)
    # The camera looks down from z = 2 with y flipped: the cup is at (1.2, -0.1, 1.3) in the camera.
    np.testing.assert_allclose(scene.transform_points([0, 0, 0], "cup", "camera"), [1.2, -0.1, 1.3], atol=1e-15)
    # The mirror frame flips z about (0, 1, 0): the world point (0, 1, 0.5) is at z = -0.5 there.
    np.testing.assert_allclose(scene.transform_points([0, 1, 0.5], "world", "mirror"), [0, 0, -0.5], atol=1e-15)
    assert np.linalg.det(scene.lookup("world", "mirror")[:3, :3]) == pytest.approx(-1)
    np.testing.assert_allclose(scene.lookup("cup", "cup"), np.eye(4), atol=1e-15)
    # tf2 meaning: lookup(target, source) maps source coordinates into target.
    T = scene.lookup("table", "cup")
    np.testing.assert_allclose(T @ [1, 0, 0, 1], [0.2, 1.1, 0, 1], atol=1e-15)


def test_path_and_structure(scene):
    assert scene.path("cup", "camera") == ["cup", "table", "world", "camera"]
    assert scene.parent("cup") == "table" and scene.parent("world") is None
    assert scene.children("world") == ["table", "camera", "mirror"]
    assert "cup" in scene and "mug" not in scene
    assert list(scene) == ["world", "table", "cup", "camera", "mirror"] == scene.names
    assert len(scene) == 5


def test_errors_name_the_frame(scene):
    with pytest.raises(UnknownFrameError, match="'cpu'.*closest: 'cup'"):
        scene.lookup("world", "cpu")
    with pytest.raises(KeyError):
        scene.lookup("tabel", "world")
    with pytest.raises(DuplicateFrameError, match="'cup' already exists"):
        scene.add_frame("cup", "world")
    with pytest.raises(UnknownFrameError, match="'nowhere'"):
        scene.add_frame("x", "nowhere")
    bad = np.eye(4)
    bad[0, 1] = 1e-6
    with pytest.raises(InvalidTransformError, match="frame 'x'.*not orthonormal.*1e-06"):
        scene.add_frame("x", "world", bad)
    with pytest.raises(InvalidTransformError, match="NaN"):
        scene.add_frame("x", "world", np.full((4, 4), np.nan))
    with pytest.raises(InvalidTransformError, match="shape"):
        scene.add_frame("x", "world", np.eye(3))
    with pytest.raises(InvalidTransformError, match="zero length"):
        scene.add_frame("x", "world", origin=[0, 0, 0], axes=([0, 0, 0], [0, 1, 0], [0, 0, 1]))
    with pytest.raises(InvalidTransformError, match="length 2"):
        scene.add_frame("x", "world", origin=[0, 0, 0], axes=([2, 0, 0], [0, 1, 0], [0, 0, 1]))
    with pytest.raises(InvalidTransformError, match="not orthonormal"):
        scene.add_frame("x", "world", origin=[0, 0, 0], axes=([1, 0, 0], [1, 0, 0], [0, 0, 1]))
    assert "x" not in scene


def test_set_pose_invalidates_subtree(scene):
    before = scene.lookup("camera", "cup")
    scene.set_pose("table", hand_pose([2, 0, 0.7], 0))
    np.testing.assert_allclose(scene.lookup("world", "cup")[:3, 3], [2.2, 0.1, 0.7], atol=1e-15)
    assert not np.allclose(before, scene.lookup("camera", "cup"))
    with pytest.raises(FrameError, match="root"):
        scene.set_pose("world", np.eye(4))


def test_reparent_and_cycles(scene):
    with pytest.raises(CycleError, match="cycle"):
        scene.reparent("table", "cup")
    with pytest.raises(CycleError):
        scene.reparent("table", "table")
    world_before = scene.lookup("world", "cup")
    scene.reparent("cup", "camera", keep_world_pose=True)
    assert scene.parent("cup") == "camera"
    np.testing.assert_allclose(scene.lookup("world", "cup"), world_before, atol=1e-15)
    rel = scene.lookup("camera", "cup")
    scene.reparent("cup", "world")  # keeps the relative pose
    np.testing.assert_allclose(scene.lookup("world", "cup"), rel, atol=1e-15)


def test_remove(scene):
    with pytest.raises(FrameError, match="children"):
        scene.remove("table")
    scene.remove("table", recursive=True)
    assert "cup" not in scene and "table" not in scene
    with pytest.raises(FrameError, match="root"):
        scene.remove("world")


def test_joints_batched():
    t = FrameTree("base")
    t.add_frame("link", "base", hand_pose([0, 0, 0.5], 0), joint=ZJoint("j1"))
    t.add_frame("tip", "link", hand_pose([1, 0, 0], 0))
    q = np.array([0.0, np.pi / 2, np.pi])
    T = t.lookup("base", "tip", joints={"j1": q})
    assert T.shape == (3, 4, 4)
    np.testing.assert_allclose(T[:, :3, 3], [[1, 0, 0.5], [0, 1, 0.5], [-1, 0, 0.5]], atol=1e-15)
    # Stored values drive lookups without joints=...
    np.testing.assert_allclose(t.lookup("base", "tip")[:3, 3], [1, 0, 0.5])
    t.set_joints({"j1": np.pi / 2})
    np.testing.assert_allclose(t.lookup("base", "tip")[:3, 3], [0, 1, 0.5], atol=1e-15)
    np.testing.assert_allclose(t.lookup("tip", "base", joints={"j1": q})[1], np.linalg.inv(T[1]), atol=1e-15)
    with pytest.raises(UnknownJointError, match="'j2'.*closest: 'j1'"):
        t.lookup("base", "tip", joints={"j2": 0.1})


def _random_tree(rng, n=60):
    t = FrameTree()
    names = ["world"]
    for i in range(1, n):
        parent = names[rng.integers(len(names))]
        pose = np.eye(4)
        pose[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 31))).as_matrix()
        pose[:3, 3] = rng.normal(size=3)
        t.add_frame(f"f{i}", parent, pose)
        names.append(f"f{i}")
    return t, names


def _product_from_root(t, name):
    # An independent path product: walks parents and multiplies stored poses.
    chain = []
    while name != "world":
        chain.append(t.pose(name))
        name = t.parent(name)
    out = np.eye(4)
    for P in reversed(chain):
        out = out @ P
    return out


@pytest.mark.slow
@settings(max_examples=25)
@given(st.integers(0, 2**31 - 1))
def test_lookup_equals_independent_product_after_edits(seed):
    rng = np.random.default_rng(seed)
    t, names = _random_tree(rng)
    for _ in range(20):
        a, b = names[rng.integers(len(names))], names[rng.integers(len(names))]
        expect = np.linalg.inv(_product_from_root(t, a)) @ _product_from_root(t, b)
        np.testing.assert_allclose(t.lookup(a, b), expect, atol=1e-9)
        victim = names[1 + rng.integers(len(names) - 1)]
        t.set_pose(victim, hand_pose(rng.normal(size=3), rng.uniform(-3, 3)))


@pytest.mark.slow
def test_threads_never_see_torn_or_stale(rng):
    t = FrameTree()
    t.add_frame("a", "world")
    t.add_frame("b", "a", translation([0, 0, 1]))
    stop = threading.Event()
    bad = []

    def reader():
        while not stop.is_set():
            T = t.lookup("world", "b")
            x, y = T[0, 3], T[1, 3]
            # The writer always sets a = translation(k, k, 0): x == y in any consistent state.
            if x != y or T[2, 3] != 1.0:
                bad.append(T)

    threads = [threading.Thread(target=reader) for _ in range(3)]
    for th in threads:
        th.start()
    last = 0.0
    for k in range(2000):
        last = float(k)
        t.set_pose("a", translation([last, last, 0]))
        # The writer itself must see its own write at once (no stale cache).
        assert t.lookup("world", "b")[0, 3] == last
    stop.set()
    for th in threads:
        th.join()
    assert not bad


@pytest.mark.slow
@settings(max_examples=20)
@given(st.integers(0, 2**31 - 1))
def test_lookup_composes_and_inverts(seed):
    rng = np.random.default_rng(seed)
    t, names = _random_tree(rng, 30)
    a, b, c = (names[i] for i in rng.integers(len(names), size=3))
    np.testing.assert_allclose(t.lookup(a, b) @ t.lookup(b, c), t.lookup(a, c), atol=1e-9)
    np.testing.assert_allclose(t.lookup(a, b) @ t.lookup(b, a), np.eye(4), atol=1e-9)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(t.transform_points(t.transform_points(p, a, b), b, a), p, atol=1e-9)
