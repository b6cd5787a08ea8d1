"""Saving and loading trees: bit-identical round trips, corrupt files, atomic writes, Graphviz."""

import json
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames import FrameTree
from frames.errors import FrameFileError


def _tree(rng):
    t = FrameTree("map")
    for i in range(30):
        pose = np.eye(4)
        pose[:3, :3] = Rotation.random(random_state=i).as_matrix()
        pose[:3, 3] = rng.normal(size=3)
        t.add_frame(f"f{i}", "map" if i == 0 else f"f{rng.integers(i)}", pose)
    return t


def test_round_trip_bit_identical(tmp_path, rng):
    t = _tree(rng)
    p = tmp_path / "tree.json"
    t.save(p)
    u = FrameTree.load(p)
    assert u.names == t.names and u.root == "map"
    for n in t.names:
        assert u.pose(n).tobytes() == t.pose(n).tobytes()
        assert u.parent(n) == t.parent(n)
    assert (
        FrameTree.from_dict(json.loads(json.dumps(t.to_dict()))).lookup("f3", "f7").tobytes()
        == t.lookup("f3", "f7").tobytes()
    )


def test_corrupt_and_truncated_files(tmp_path, rng):
    t = _tree(rng)
    p = tmp_path / "tree.json"
    t.save(p)
    text = p.read_text()
    p.write_text(text[: len(text) // 2])
    with pytest.raises(FrameFileError, match="truncated"):
        FrameTree.load(p)
    d = t.to_dict()
    d["frames"][5]["parent"] = "nope"
    with pytest.raises(FrameFileError, match=r"frames\[5\].*'nope'"):
        FrameTree.from_dict(d)
    d = t.to_dict()
    d["frames"][2]["pose"][0][0] = 2.0
    with pytest.raises(FrameFileError, match="not orthonormal"):
        FrameTree.from_dict(d)
    with pytest.raises(FrameFileError, match="format"):
        FrameTree.from_dict({"format": "something else", "frames": []})
    with pytest.raises(FrameFileError, match="cannot read"):
        FrameTree.load(tmp_path / "missing.json")


def test_save_is_atomic(tmp_path, rng, monkeypatch):
    t = _tree(rng)
    p = tmp_path / "tree.json"
    t.save(p)
    good = p.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        t.save(p)
    assert p.read_bytes() == good
    assert [f.name for f in tmp_path.iterdir()] == ["tree.json"]  # no temp file left


def test_to_dot(rng):
    t = FrameTree()
    t.add_frame("a", "world")
    t.add_frame("b", "a")
    dot = t.to_dot()
    assert dot.startswith("digraph") and '"world" -> "a";' in dot and '"a" -> "b";' in dot
