"""FrameTree persistence: dictionaries, JSON files (atomic writes) and Graphviz text.

Joints are stored by their own ``to_dict()``, which names the joint ``type``
and the ``module`` that defines it; loading imports that module by name and
calls its ``joint_from_dict``. So ``frames`` needs no import of ``kinematics``.
"""
from __future__ import annotations

import importlib
import json
import os
import tempfile
from collections.abc import Mapping
from typing import Any, Callable

import numpy as np

from ._checks import read_text
from .errors import FrameError, FrameFileError

FORMAT = "framekin.FrameTree"
VERSION = 1

_JOINT_LOADERS: dict[str, Callable[[Mapping], Any]] = {}


def register_joint_loader(type_name: str, loader: Callable[[Mapping], Any]) -> None:
    """Let :func:`tree_from_dict` rebuild joints whose dictionary has ``type == type_name``."""
    _JOINT_LOADERS[type_name] = loader


def _joint_from_dict(d: Mapping, frame: str):
    t = d.get("type")
    if t not in _JOINT_LOADERS and isinstance(d.get("module"), str):
        try:
            importlib.import_module(d["module"])
        except ImportError as exc:
            raise FrameFileError(f"frame {frame!r}: joint module {d['module']!r} cannot be imported ({exc})") from None
    if t not in _JOINT_LOADERS:
        raise FrameFileError(f"frame {frame!r}: unknown joint type {t!r}; known: {sorted(_JOINT_LOADERS)}")
    return _JOINT_LOADERS[t](d)


def tree_to_dict(tree) -> dict:
    frames = []
    for name in tree._parent:
        if name == tree.root:
            continue
        j = tree._joint[name]
        if j is not None and not callable(getattr(j, "to_dict", None)):
            raise FrameError(f"frame {name!r}: joint {j!r} has no to_dict(); it cannot be saved")
        frames.append({
            "name": name,
            "parent": tree._parent[name],
            "pose": tree._pose[name].tolist(),  # Python floats: JSON repr round-trips exactly
            "joint": None if j is None else j.to_dict(),
        })
    values = {k: np.asarray(v).tolist() for k, v in tree._values.items()}
    return {"format": FORMAT, "version": VERSION, "root": tree.root, "frames": frames, "joint_values": values}


def tree_from_dict(cls, d: Mapping):
    if not isinstance(d, Mapping):
        raise FrameFileError(f"a tree description must be a mapping, got {type(d).__name__}")
    if d.get("format", FORMAT) != FORMAT:
        raise FrameFileError(f"not a framekin tree: format {d.get('format')!r}, expected {FORMAT!r}")
    if d.get("version", VERSION) > VERSION:
        raise FrameFileError(f"tree format version {d.get('version')} is newer than this framekin ({VERSION})")
    frames = d.get("frames")
    if not isinstance(frames, list):
        raise FrameFileError("tree description has no 'frames' list")
    # Build into a fresh object: a failure part way leaves nothing half-loaded.
    tree = cls(root=d.get("root", "world"))
    for i, f in enumerate(frames):
        try:
            name, parent, pose = f["name"], f["parent"], f.get("pose")
        except (KeyError, TypeError):
            raise FrameFileError(f"frames[{i}] must have 'name' and 'parent', got {f!r}") from None
        joint = f.get("joint")
        try:
            tree.add_frame(name, parent, pose, joint=None if joint is None else _joint_from_dict(joint, name))
        except FrameFileError:
            raise
        except FrameError as exc:
            raise FrameFileError(f"frames[{i}] ({name!r}): {exc}") from None
    values = d.get("joint_values") or {}
    try:
        tree.set_joints(values)
    except FrameError as exc:
        raise FrameFileError(f"joint_values: {exc}") from None
    return tree


def save_json(d: dict, path) -> None:
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    text = json.dumps(d, indent=1)
    fd, tmp = tempfile.mkstemp(prefix=".framekin-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)  # atomic on POSIX and Windows: the old file survives any crash before this
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def load_json(path) -> dict:
    text = read_text(path, FrameFileError, "tree")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FrameFileError(f"{os.fspath(path)!r} is not valid JSON (line {exc.lineno}, column {exc.colno}: "
                             f"{exc.msg}); the file may be truncated") from None


def tree_to_dot(tree) -> str:
    lines = ["digraph frames {", "  rankdir=TB;", "  node [shape=box];"]
    for name in tree._parent:
        lines.append(f"  {json.dumps(name)};")
    for name, parent in tree._parent.items():
        if parent is None:
            continue
        j = tree._joint[name]
        label = f" [label={json.dumps(j.name)}]" if j is not None else ""
        lines.append(f"  {json.dumps(parent)} -> {json.dumps(name)}{label};")
    lines.append("}")
    return "\n".join(lines) + "\n"
