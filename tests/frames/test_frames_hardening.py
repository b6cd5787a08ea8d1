"""Hardening of frames: files that round-trip after any edit, loading that runs no code, honest saves,
bad input rejected with a clear error (never a wrong number), consistent accessors under concurrent edits."""

import contextlib
import json
import math
import os
import sys
import threading
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import kinematics  # noqa: F401  (registers the joint types a saved tree may hold)
from frames import FrameTree, InvalidTransformError, axis_angle, quat_to_matrix, rot_x, rotvec_to_matrix, translation
from frames.errors import FrameFileError, UnknownFrameError, UnknownJointError
from kinematics import Revolute


def _reparented():
    t = FrameTree("world")
    t.add_frame("camera", "world", translation([0, 0, 1]))
    t.add_frame("robot", "world", translation([1, 0, 0]))
    t.reparent("camera", "robot")
    return t


def test_tree_saved_after_reparent_loads(tmp_path):
    t = _reparented()
    p = tmp_path / "t.json"
    t.save(p)
    u = FrameTree.load(p)
    # camera now sits at (0, 0, 1) in robot, which is at (1, 0, 0) in world: worked by hand
    assert np.array_equal(u.lookup("world", "camera")[:3, 3], [1.0, 0.0, 1.0])
    assert u.parent("camera") == "robot"
    assert t.copy().parent("camera") == "robot"


def test_loading_never_imports_a_module_named_by_the_file(tmp_path, monkeypatch):
    marker = tmp_path / "ran"
    (tmp_path / "evil_joint_mod.py").write_text(f"open({str(marker)!r}, 'w').write('x')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    d = {
        "format": "framekin.FrameTree",
        "version": 1,
        "root": "world",
        "frames": [
            {
                "name": "a",
                "parent": "world",
                "pose": np.eye(4).tolist(),
                "joint": {"type": "evil", "module": "evil_joint_mod", "name": "j"},
            }
        ],
    }
    p = tmp_path / "t.json"
    p.write_text(json.dumps(d))
    with pytest.raises(FrameFileError, match="unknown joint type 'evil'"):
        FrameTree.load(p)
    assert not marker.exists() and "evil_joint_mod" not in sys.modules


def test_registered_joint_types_come_from_the_installed_entry_point():
    from frames.tree_io import registered_joint_types

    assert {"revolute", "prismatic", "fixed"} <= set(registered_joint_types())


def test_save_keeps_mode_and_symlink_and_cleans_up(tmp_path, monkeypatch):
    t = _reparented()
    p = tmp_path / "t.json"
    t.save(p)
    os.chmod(p, 0o640)
    t.save(p)
    assert os.stat(p).st_mode & 0o777 == 0o640
    link = tmp_path / "link.json"
    link.symlink_to(p)
    t.add_frame("extra", "world")
    t.save(link)
    assert link.is_symlink() and "extra" in FrameTree.load(p)
    # An interrupted save leaves the old file and no temporary file
    import frames.tree_io as tio

    def boom(*a):
        raise KeyboardInterrupt

    monkeypatch.setattr(tio.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        t.save(p)
    monkeypatch.undo()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["link.json", "t.json"]
    # A temporary file left by a writer that died is cleaned up by the next save
    stale = tmp_path / ".t.json.framekin-999999999-abc.tmp"
    stale.write_text("{")
    other = tmp_path / ".other.json.framekin-999999999-abc.tmp"
    other.write_text("{")
    t.save(p)
    assert not stale.exists() and other.exists()


def test_new_file_gets_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        _reparented().save(tmp_path / "n.json")
    finally:
        os.umask(old)
    assert os.stat(tmp_path / "n.json").st_mode & 0o777 == 0o644


def _jointed():
    t = FrameTree("world")
    t.add_frame("link", "world", joint=Revolute("j1", [0, 0, 1]))
    t.add_frame("link2", "link", joint=Revolute("j2", [0, 0, 1]))
    return t


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, None, "1.0", 1 + 1j, [0.1, np.nan]])
def test_non_finite_or_non_numeric_joint_values_are_rejected(bad):
    t = _jointed()
    with pytest.raises(InvalidTransformError, match="j1"):
        t.lookup("world", "link2", joints={"j1": bad})
    with pytest.raises(InvalidTransformError, match="j1"):
        t.set_joints({"j2": 0.5, "j1": bad})
    assert t.joint_values == {"j1": 0.0, "j2": 0.0}  # nothing stored: all or nothing


def test_set_joints_unknown_name_stores_nothing():
    t = _jointed()
    with pytest.raises(UnknownJointError):
        t.set_joints({"j1": 0.3, "nope": 1.0})
    assert t.joint_values["j1"] == 0.0


def test_huge_vectors_keep_their_direction():
    # rotation vector 1e200 along x: the angle is 1e200 mod 2π (fmod is exact), the axis x
    R = rotvec_to_matrix([1e200, 0, 0])
    assert np.allclose(R, rot_x(math.fmod(1e200, 2 * math.pi))[:3, :3], atol=1e-12)
    # quaternion (1e200, 0, 0, 1e200) is (sin 45°, 0, 0, cos 45°) scaled: 90° about x
    assert np.allclose(quat_to_matrix([1e200, 0, 0, 1e200]), [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    assert np.allclose(axis_angle([3e300, 4e300, 0], 0.7), axis_angle([0.6, 0.8, 0], 0.7), atol=1e-15)
    tiny = axis_angle([3e-300, 4e-300, 0], 0.7)
    assert np.allclose(tiny, axis_angle([0.6, 0.8, 0], 0.7), atol=1e-15)
    ref = Rotation.from_rotvec(np.array([0.6, 0.8, 0]) * 0.7).as_matrix()
    assert np.allclose(tiny[:3, :3], ref, atol=1e-15)


def test_huge_translation_is_a_valid_pose():
    t = FrameTree()
    t.add_frame("far", "world", translation([1e308, 0, 0]))
    assert t.lookup("world", "far")[0, 3] == 1e308


@pytest.mark.parametrize(
    "bad, what",
    [([1 + 2j, 0, 0], "complex"), (["1", "2", "3"], "text"), ("1 2 3", "text"), ([[1, 2], [3]], "not an array")],
)
def test_complex_and_text_input_rejected(bad, what):
    with pytest.raises(InvalidTransformError, match=what):
        translation(bad)


def test_rotvec_batches_are_chunked():
    n = 200_000
    v = np.random.default_rng(0).normal(size=(n, 3))
    tracemalloc.start()
    R = rotvec_to_matrix(v)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < R.nbytes + 16 * 2**20
    assert np.allclose(R[:1000], Rotation.from_rotvec(v[:1000]).as_matrix(), atol=1e-14)


# ------------------------------------------------------------------ bad files
def _good_file(tmp_path):
    t = _jointed()
    t.add_frame("cam", "link2", translation([0.1, 0.2, 0.3]) @ rot_x(0.4))
    p = tmp_path / "good.json"
    t.save(p)
    return p


@pytest.mark.slow
@settings(max_examples=150)
@given(data=st.data())
def test_byte_mutations_load_or_raise_frame_file_error(tmp_path_factory, data):
    p = _good_file(tmp_path_factory.mktemp("m"))
    raw = bytearray(p.read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] = data.draw(st.integers(0, 255))
    p.write_bytes(bytes(raw))
    with contextlib.suppress(FrameFileError):
        FrameTree.load(p)


@pytest.mark.parametrize(
    "doc",
    [
        '{"frames": "x"}',
        '{"frames": [1]}',
        '{"frames": [{"name": 1, "parent": "world"}]}',
        '{"frames": [{"name": "a", "parent": "world", "pose": "abc"}]}',
        '{"frames": [{"name": "a", "parent": "world", "pose": [[1e999]]}]}',
        '{"frames": [{"name": "a", "parent": "world", "joint": 5}]}',
        '{"frames": [{"name": "a", "parent": "world", "joint": {"type": "revolute"}}]}',
        '{"frames": [{"name": "a", "parent": "world", "joint": {"type": "revolute", "name": "j", "axis": "zz"}}]}',
        '{"version": "1", "frames": []}',
        '{"root": 3, "frames": []}',
        "[1, 2]",
        '{"frames": [], "joint_values": 3}',
        '{"frames": [{"name": "a", "parent": "world", "pose": NaN}]}',
        "[" * 100000 + "]" * 100000,
        '{"frames": [], "x": ' + "9" * 5000 + "}",
    ],
)
def test_wrong_types_and_shapes_raise_frame_file_error(tmp_path, doc):
    p = tmp_path / "bad.json"
    p.write_text(doc)
    with pytest.raises(FrameFileError):
        FrameTree.load(p)


def test_non_utf8_device_and_folder_refused(tmp_path):
    p = tmp_path / "latin.json"
    p.write_bytes('{"frames": [], "root": "w\xe9lt"}'.encode("latin-1"))
    with pytest.raises(FrameFileError, match="not UTF-8"):
        FrameTree.load(p)
    with pytest.raises(FrameFileError, match="not a regular file"):
        FrameTree.load("/dev/zero")
    with pytest.raises(FrameFileError, match="not a regular file"):
        FrameTree.load(tmp_path)


# ----------------------------------------------------------------- concurrency
@pytest.mark.slow
def test_accessors_are_consistent_under_concurrent_edits():
    t = FrameTree()
    t.add_frame("a", "world")
    for i in range(50):
        t.add_frame(f"a{i}", "a", translation([i, 0, 0]))
    stop = threading.Event()
    errors = []

    def writer():
        k = 0
        while not stop.is_set():
            t.add_frame(f"tmp{k}", "a1", translation([k, 0, 0]))
            t.add_frame(f"tmpc{k}", f"tmp{k}")
            t.remove(f"tmp{k}", recursive=True)
            k += 1

    def reader():
        try:
            for _ in range(300):
                for n in t:
                    try:
                        t.ancestors(n)
                        t.path(n, "a7")
                    except UnknownFrameError:
                        pass  # removed between the snapshot and the call: a clear error, not a crash
                _ = t.joints, t.names, len(t), t.parent_first()
        except Exception as exc:  # pragma: no cover - what the test is looking for
            errors.append(exc)

    w = threading.Thread(target=writer)
    readers = [threading.Thread(target=reader) for _ in range(3)]
    w.start()
    for r in readers:
        r.start()
    for r in readers:
        r.join()
    stop.set()
    w.join()
    assert not errors
