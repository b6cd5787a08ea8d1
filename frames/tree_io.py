"""FrameTree persistence: dictionaries, JSON files (atomic writes) and Graphviz text.

Joints are stored by their own ``to_dict()``, whose ``"type"`` names a
registered joint type. Loading never imports a module named by the file:
only types registered with :func:`register_joint_type` (the kinematics
package registers its own, also through the ``framekin.joint_types`` entry
point of the installed distribution) can be rebuilt.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from frames.checks import read_text
from frames.errors import FrameError, FrameFileError, FramekinError

FORMAT = "framekin.FrameTree"
VERSION = 1
MAX_NESTING = 64  # a tree file is a flat list of frames; deeper JSON is not one of ours

_JOINT_TYPES: dict[str, Callable[[Mapping], Any]] = {}


def register_joint_type(type_name: str, loader: Callable[[Mapping], Any]) -> None:
    """Let :func:`tree_from_dict` rebuild joints whose dictionary has ``type == type_name``.

    Parameters
    ----------
    type_name : str
        The ``"type"`` a joint's ``to_dict()`` writes.
    loader : callable
        ``loader(d) -> joint``.
    """
    _JOINT_TYPES[type_name] = loader


register_joint_loader = register_joint_type  # the earlier name


def registered_joint_types() -> list[str]:
    """Names of the joint types a tree file may contain."""
    _load_entry_points()
    return sorted(_JOINT_TYPES)


_entry_points_loaded = False


def _load_entry_points() -> None:
    # Installed distributions declare their joint types (group "framekin.joint_types"): the
    # code that runs is chosen by what is installed, never by the content of a file.
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="framekin.joint_types"):
        try:
            register = ep.load()
        except Exception:  # a broken third-party plugin must not break loading trees
            continue
        register()


def _joint_from_dict(d: Any, frame: str) -> Any:
    if not isinstance(d, Mapping):
        raise FrameFileError(f"frame {frame!r}: joint must be a mapping, got {type(d).__name__}")
    t = d.get("type")
    if t not in _JOINT_TYPES:
        _load_entry_points()
    if not isinstance(t, str) or t not in _JOINT_TYPES:
        raise FrameFileError(f"frame {frame!r}: unknown joint type {t!r}; registered: {sorted(_JOINT_TYPES)}")
    try:
        return _JOINT_TYPES[t](d)
    except (FramekinError, KeyError, TypeError, ValueError) as exc:
        raise FrameFileError(f"frame {frame!r}: bad {t} joint {dict(d)!r}: {exc}") from None


def tree_to_dict(tree: Any) -> dict:
    """The tree as plain data, frames listed parent first (so any reader can rebuild it in one pass).

    Parameters
    ----------
    tree : FrameTree

    Returns
    -------
    dict
    """
    frames = []
    for name in tree.parent_first():
        j = tree._joint[name]
        if j is not None and not callable(getattr(j, "to_dict", None)):
            raise FrameError(f"frame {name!r}: joint {j!r} has no to_dict(); it cannot be saved")
        frames.append(
            {
                "name": name,
                "parent": tree._parent[name],
                "pose": tree._pose[name].tolist(),  # Python floats: JSON repr round-trips exactly
                "joint": None if j is None else j.to_dict(),
            }
        )
    values = {k: v.tolist() for k, v in tree._values.items()}
    return {"format": FORMAT, "version": VERSION, "root": tree.root, "frames": frames, "joint_values": values}


def tree_from_dict(cls: Any, d: Any) -> Any:
    """Rebuild a tree; every malformed description raises :class:`FrameFileError`, nothing half-built.

    Parameters
    ----------
    cls : type
        :class:`FrameTree` or a subclass.
    d : mapping

    Returns
    -------
    FrameTree
    """
    if not isinstance(d, Mapping):
        raise FrameFileError(f"a tree description must be a mapping, got {type(d).__name__}")
    if d.get("format", FORMAT) != FORMAT:
        raise FrameFileError(f"not a framekin tree: format {d.get('format')!r}, expected {FORMAT!r}")
    version = d.get("version", VERSION)
    if not isinstance(version, int) or isinstance(version, bool):
        raise FrameFileError(f"tree format version must be an integer, got {version!r}")
    if version > VERSION:
        raise FrameFileError(f"tree format version {version} is newer than this framekin ({VERSION})")
    frames = d.get("frames")
    if not isinstance(frames, list):
        raise FrameFileError("tree description has no 'frames' list")
    root = d.get("root", "world")
    if not isinstance(root, str) or not root:
        raise FrameFileError(f"root must be a non-empty string, got {root!r}")
    tree = cls(root=root)  # a fresh object: a failure part way leaves nothing half-loaded
    for i, f in enumerate(frames):
        if not isinstance(f, Mapping) or "name" not in f or "parent" not in f:
            raise FrameFileError(f"frames[{i}] must be a mapping with 'name' and 'parent', got {f!r:.200}")
        name, parent, pose, joint = f["name"], f["parent"], f.get("pose"), f.get("joint")
        if not isinstance(name, str) or not isinstance(parent, str):
            raise FrameFileError(f"frames[{i}]: name and parent must be strings, got {name!r}, {parent!r}")
        try:
            tree.add_frame(name, parent, pose, joint=None if joint is None else _joint_from_dict(joint, name))
        except FrameFileError:
            raise
        except (FramekinError, TypeError, ValueError) as exc:
            raise FrameFileError(f"frames[{i}] ({name!r}): {exc}") from None
    values = d.get("joint_values") or {}
    try:
        tree.set_joints(values)
    except (FramekinError, TypeError, ValueError) as exc:
        raise FrameFileError(f"joint_values: {exc}") from None
    return tree


_TEMP_RE = re.compile(r"^\.(?P<base>.+)\.framekin-(?P<pid>\d+)-[^.]+\.tmp$")


def _remove_stale_temps(folder: str, base: str) -> None:
    """Remove temporary files that an interrupted save of ``base`` left (their writer is gone)."""
    try:
        names = os.listdir(folder)
    except OSError:
        return
    for n in names:
        m = _TEMP_RE.match(n)
        if not m or m["base"] != base:
            continue
        pid = int(m["pid"])
        if pid != os.getpid() and _alive(pid):
            continue  # another process is saving right now
        with contextlib.suppress(OSError):
            os.unlink(os.path.join(folder, n))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def save_json(d: dict, path: Any) -> None:
    """Write ``d`` as JSON atomically: a temporary file beside the target, then a rename.

    The file keeps the permission bits of the file it replaces (new files get the
    usual ``0o666 & ~umask``); a symbolic link is kept and its target replaced.

    Parameters
    ----------
    d : dict
    path : str or path-like
    """
    path = os.path.realpath(os.fspath(path))  # write through a link, keep the link
    folder, base = os.path.split(path)
    _remove_stale_temps(folder, base)
    text = json.dumps(d, indent=1)
    try:
        mode = os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.framekin-{os.getpid()}-", suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)  # atomic on POSIX and Windows: the old file survives any crash before this
    except BaseException:  # KeyboardInterrupt included: never leave the temporary file behind
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _depth_limited(text: str, where: str) -> None:
    depth = deepest = 0
    in_str = esc = False
    for ch in text:  # a cheap bracket count (strings skipped) before json's recursive parser runs
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > MAX_NESTING:
                    raise FrameFileError(f"{where}: JSON nested deeper than {MAX_NESTING} levels; not a tree file")
        elif ch in "]}":
            depth -= 1


def _finite_float(s: str) -> float:
    x = float(s)
    if not math.isfinite(x):
        raise ValueError(f"number {s} is out of range")
    return x


def _no_constant(s: str) -> float:
    raise ValueError(f"{s} is not a number a tree file may hold")


def load_json(path: Any) -> Any:
    """Read a tree file's JSON; every defect (encoding, nesting, numbers, syntax) is a FrameFileError.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    object
    """
    where = repr(os.fspath(path))
    text = read_text(path, FrameFileError, "tree")
    _depth_limited(text, where)
    try:
        return json.loads(text, parse_float=_finite_float, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise FrameFileError(
            f"{where} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); the file may be truncated"
        ) from None
    except (ValueError, RecursionError) as exc:  # huge numbers, NaN/Infinity, int digit limits
        raise FrameFileError(f"{where}: {exc}") from None


def tree_to_dot(tree: Any) -> str:
    """Graphviz text of a tree: one node a frame, one edge parent → child labelled with its joint.

    Parameters
    ----------
    tree : FrameTree

    Returns
    -------
    str
    """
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


_Tree = TypeVar("_Tree", bound="TreePersistence")


class TreePersistence:
    """The persistence half of :class:`~frames.FrameTree` (a mixin: the tree holds the lock)."""

    _lock: Any

    def to_dict(self) -> dict:
        """A JSON-ready description (frame order, poses, joints, stored joint values)."""
        with self._lock:
            return tree_to_dict(self)

    @classmethod
    def from_dict(cls: type[_Tree], d: Mapping) -> _Tree:
        """Rebuild a tree from :meth:`to_dict` output; all-or-nothing."""
        return tree_from_dict(cls, d)

    def save(self, path) -> None:
        """Write JSON atomically (temporary file, then rename)."""
        save_json(self.to_dict(), path)

    @classmethod
    def load(cls: type[_Tree], path) -> _Tree:
        """Read a tree written by :meth:`save`; a corrupt file raises FrameFileError."""
        return cls.from_dict(load_json(path))

    def to_dot(self) -> str:
        """Graphviz text: one node a frame, one edge parent → child, labelled with its joint."""
        with self._lock:
            return tree_to_dot(self)

    def copy(self: _Tree) -> _Tree:
        """An independent copy (joint objects are shared; they are immutable)."""
        return type(self).from_dict(self.to_dict())
