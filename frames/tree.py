"""FrameTree: named frames, each posed in its parent, looked up with tf2's meaning.

``lookup(target, source)`` returns ``T_target_source``: it maps coordinates in
``source`` to coordinates in ``target`` (the pose of ``source`` in ``target``).
Each edge parent→child is ``pose @ joint.transform(q)`` (the joint is optional).

Poses relative to the root are cached; an edit invalidates only the subtree
below the edited frame, so an unchanged lookup is two dictionary reads and one
4×4 product. One lock guards the structure and the cache: readers never see a
torn or stale result while another thread edits.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from frames._tree_caching import _EYE4, TreeCaches
from frames.checks import ORTHONORMAL_TOL, as_array, as_finite_array, check_rigid, orthonormal_columns
from frames.errors import (
    CycleError,
    DuplicateFrameError,
    FrameError,
    InvalidTransformError,
    UnknownFrameError,
    UnknownJointError,
)
from frames.transforms import _apply_unchecked, rigid_inverse
from frames.tree_io import TreePersistence

__all__ = ["FrameTree", "JointLike"]


class JointLike(Protocol):
    """What a tree edge (and a compiled chain) uses of a joint.

    ``name``; ``dof`` (0 for a fixed joint, 1 otherwise); ``mimic``: ``None`` or
    ``(source_joint, multiplier, offset)``, the joint then takes
    ``multiplier·q[source] + offset``; ``limits``: ``None`` or ``(lower, upper)``;
    a batched ``transform(q)`` → ``(..., 4, 4)``; ``to_dict()`` for saving (its
    ``"type"`` must be registered with :func:`frames.tree_io.register_joint_type`).

    Attributes
    ----------
    name : str
    dof : int
    mimic : tuple[str, float, float], optional
    limits : tuple[float, float], optional
    """

    name: str
    dof: int
    mimic: tuple[str, float, float] | None
    limits: tuple[float, float] | None

    def transform(self, q: Any) -> np.ndarray:
        """The joint's motion ``(..., 4, 4)`` at values ``q (...)``.

        Parameters
        ----------
        q : Any
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        ...

    def to_dict(self) -> dict[str, Any]:
        """Plain data with a registered ``"type"``."""
        ...


def _check_pose(pose, name: str) -> np.ndarray:
    """Validate one rigid 4×4 (orthonormal 3×3, det ±1, last row 0 0 0 1)."""
    a = np.array(pose, dtype=np.float64)
    if a.shape != (4, 4):
        return check_rigid(a, f"pose of frame {name!r}")
    (a0, b0, c0, x), (a1, b1, c1, y), (a2, b2, c2, z), r3 = a.tolist()
    # The translation is checked entry by entry (a sum of finite values can overflow).
    ok = (
        orthonormal_columns(a0, a1, a2, b0, b1, b2, c0, c1, c2)
        and math.isfinite(x)
        and math.isfinite(y)
        and math.isfinite(z)
    )
    if not (ok and r3 == [0.0, 0.0, 0.0, 1.0]):
        check_rigid(a, f"pose of frame {name!r}")  # raises with the precise reason
        raise InvalidTransformError(f"pose of frame {name!r}: last row must be exactly [0, 0, 0, 1], got {r3}")
    a.setflags(write=False)
    return a


def _check_joint(joint: Any, frame: str) -> None:
    """A joint must provide the whole :class:`JointLike` protocol (checked once, when added)."""
    missing = [a for a in ("name", "dof", "mimic", "limits", "transform") if not hasattr(joint, a)]
    if missing or not callable(joint.transform):
        raise FrameError(
            f"frame {frame!r}: joint {joint!r} lacks {missing or ['a callable transform']} (see frames.tree.JointLike)"
        )


def _pose_from_axes(name: str, origin, axes) -> np.ndarray:
    """7.3: a frame given by its origin and unit axes u'x, u'y, u'z in parent coordinates."""
    if axes is None or len(axes) != 3:
        raise InvalidTransformError(f"frame {name!r}: axes must be (x_axis, y_axis, z_axis)")
    T = np.eye(4)
    for i, ax in enumerate(axes):
        v = as_array(ax, (3,), f"frame {name!r} axis {'xyz'[i]}")
        if v.ndim != 1:
            raise InvalidTransformError(f"frame {name!r}: axis {'xyz'[i]} must be one 3-vector")
        n = float(np.linalg.norm(v))
        if n < 1e-12:
            raise InvalidTransformError(f"frame {name!r}: axis {'xyz'[i]} has zero length")
        if abs(n - 1.0) > ORTHONORMAL_TOL:
            raise InvalidTransformError(
                f"frame {name!r}: axis {'xyz'[i]} = {v.tolist()} has length {n:.12g}, expected a unit vector"
            )
        T[:3, i] = v
    T[:3, 3] = [0, 0, 0] if origin is None else as_array(origin, (3,), f"frame {name!r} origin")
    return _check_pose(T, name)


class FrameTree(TreeCaches, TreePersistence):
    """A tree of named frames rooted at ``root``.

    Parameters
    ----------
    root : str
        Name of the root frame (``"world"`` by default).
    """

    def __init__(self, root: str = "world") -> None:
        if not isinstance(root, str) or not root:
            raise FrameError(f"root name must be a non-empty string, got {root!r}")
        self.root = root
        self._parent: dict[str, str | None] = {root: None}
        self._children: dict[str, list[str]] = {root: []}
        self._pose: dict[str, np.ndarray] = {root: _EYE4}
        self._joint: dict[str, JointLike | None] = {root: None}
        self._joint_frames: dict[str, list[str]] = {}  # joint name -> frames whose edge uses it
        self._values: dict[str, Any] = {}  # stored joint values (default 0)
        self._cache: dict[str, np.ndarray] = {root: _EYE4}  # T_root_frame
        self._cache_inv: dict[str, np.ndarray] = {root: _EYE4}  # T_frame_root
        self._lock = threading.RLock()
        self.version = 0  # bumped by every edit of structure or poses (compiled chains check it)
        # The compiled root-pose cache (frames._root_pose_arrays), built at the tree's first use.
        self._fast: Any = None
        self._pending: set[str] = set()  # joint frames whose edge the compiled cache still needs
        self._uses = 0  # lookups and set_poses on the dict cache so far

    def __getstate__(self) -> dict:
        # Pickling (e.g. to send a robot to dask workers): no lock, no cache.
        d = self.__dict__.copy()
        del d["_lock"]
        d["_cache"] = {self.root: _EYE4}
        d["_cache_inv"] = {self.root: _EYE4}
        d["_fast"] = None  # rebuilt where it lands, once in use: the core may be there or not
        d["_pending"] = set()
        d["_uses"] = 0
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        self._lock = threading.RLock()

    # ----------------------------------------------------------------- structure
    def _require_frame(self, name: str) -> None:
        if name not in self._parent:
            raise UnknownFrameError(name, self._parent)

    def add_frame(
        self, name: str, parent: str, pose=None, *, origin=None, axes=None, joint: JointLike | None = None
    ) -> None:
        """Add frame ``name`` under ``parent``.

        Give its pose in the parent as a 4×4 ``pose``, or as ``origin`` and
        ``axes=(x_axis, y_axis, z_axis)``: unit vectors in parent coordinates
        (seed 7.3's u'x, u'y, u'z; a left-handed set is allowed). With a
        ``joint`` the edge is ``pose @ joint.transform(q)``.

        Parameters
        ----------
        name : str
            A name.
        parent : str
            The parent frame's name.
        pose : array_like, shape (4, 4), optional
            A pose in the parent frame (4×4; identity when omitted).
        origin : array_like, shape (3,), optional
        axes : three array_like of shape (3,), optional
        joint : JointLike, optional
        """
        if not isinstance(name, str) or not name:
            raise FrameError(f"frame name must be a non-empty string, got {name!r}")
        if pose is not None and (origin is not None or axes is not None):
            raise FrameError(f"frame {name!r}: give either pose or origin/axes, not both")
        if pose is None:
            P = (
                _EYE4
                if origin is None and axes is None
                else _pose_from_axes(name, origin, axes if axes is not None else ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
            )
        else:
            P = _check_pose(pose, name)
            if P.ndim != 2:
                raise InvalidTransformError(f"pose of frame {name!r}: expected one 4×4, got shape {P.shape}")
        if joint is not None:
            _check_joint(joint, name)
        with self._lock:
            if name in self._parent:
                raise DuplicateFrameError(f"frame {name!r} already exists (parent {self._parent[name]!r})")
            self._require_frame(parent)
            self._parent[name] = parent
            self._children[name] = []
            self._children[parent].append(name)
            self._pose[name] = P
            self._joint[name] = joint
            if joint is not None:
                self._joint_frames.setdefault(joint.name, []).append(name)
            self._fast_add(name)
            self.version += 1

    def add_frames(self, names: Sequence[str], parents: Sequence[str], poses, joints=None) -> None:
        """Add many frames at once: all or none (batch form of :meth:`add_frame`).

        ``poses`` is ``(n, 4, 4)``, checked in one batched call; a parent may be an
        existing frame or one earlier in ``names``. ``joints`` is a sequence of joints
        or ``None`` entries.

        Parameters
        ----------
        names, parents : Sequence[str]
        poses : array_like, shape (n, 4, 4)
        joints : mapping of str to float or array_like, optional
            Joint values by name (rad; arrays for a batch).
        """
        names, parents = list(names), list(parents)
        n = len(names)
        P = check_rigid(poses, "poses of add_frames") if n else np.zeros((0, 4, 4))
        if P.shape != (n, 4, 4) or len(parents) != n:
            raise InvalidTransformError(
                f"add_frames: {n} names need {n} parents and poses (n, 4, 4), "
                f"got {len(parents)} parents and poses {P.shape}"
            )
        P = P.copy()
        P.setflags(write=False)
        joints = [None] * n if joints is None else list(joints)
        if len(joints) != n:
            raise FrameError(f"add_frames: {n} names need {n} joints (or None), got {len(joints)}")
        for name, j in zip(names, joints):
            if not isinstance(name, str) or not name:
                raise FrameError(f"frame name must be a non-empty string, got {name!r}")
            if j is not None:
                _check_joint(j, name)
        with self._lock:
            new: set[str] = set()
            for name, parent in zip(names, parents):
                if name in self._parent or name in new:
                    raise DuplicateFrameError(f"frame {name!r} already exists")
                if parent not in self._parent and parent not in new:
                    raise UnknownFrameError(parent, list(self._parent) + list(new))
                new.add(name)
            for name, parent, pose, j in zip(names, parents, P, joints):
                self._parent[name] = parent
                self._children[name] = []
                self._children[parent].append(name)
                self._pose[name] = pose
                self._joint[name] = j
                if j is not None:
                    self._joint_frames.setdefault(j.name, []).append(name)
            if self._fast is not None:  # one call for all: the joint frames' edges come at first lookup
                self._fast.add_many(names, parents, P)
                self._pending.update(n for n, j in zip(names, joints) if j is not None)
            self.version += 1

    def attach(self, other, parent: str, pose=None, prefix: str = "") -> list[str]:
        """Mount ``other`` (a FrameTree or a Robot) under ``parent``; see :func:`frames.tree_attach.attach_tree`.

        Parameters
        ----------
        other : object
        parent : str
            The parent frame's name.
        pose : array_like, shape (4, 4), optional
            A pose in the parent frame (4×4; identity when omitted).
        prefix : str, optional
            Put before every frame and joint name.

        Returns
        -------
        list[str]
        """
        from frames.tree_attach import attach_tree

        return attach_tree(self, other, parent, pose, prefix)

    def set_pose(self, name: str, pose) -> None:
        """Replace the fixed pose of ``name`` in its parent; only its subtree is recomputed.

        Parameters
        ----------
        name : str
            A name.
        pose : array_like, shape (4, 4)
            A pose in the parent frame (4×4; identity when omitted).
        """
        if type(pose) is np.ndarray and self._fast is not None:
            with self._lock:  # the compiled path: one call checks the matrix (shape too) and writes it
                fast = self._fast  # read again under the lock: another thread may have dropped it
                i = fast.index.get(name, 0) if fast is not None else 0
                try:  # TypeError: another dtype or layout than the kernel's (the checks below take it)
                    fixed = i and self._joint[name] is None
                    done = fixed and fast.set_kernel(i, pose, fast.I, fast.ER, ORTHONORMAL_TOL)
                except TypeError:
                    done = False
                if done:
                    self._pose[name] = fast.edges[i]  # a read-only view of what the kernel wrote
                    self.version += 1
                    return
        P = _check_pose(pose, name)  # unknown frames, joints, other inputs, and the precise errors
        with self._lock:
            self._count_use()
            self._require_frame(name)
            if name == self.root:
                raise FrameError(f"the root frame {name!r} has no pose to set")
            self._pose[name] = P
            self._changed(name)
            self.version += 1

    def set_joints(self, values: Mapping[str, Any]) -> None:
        """Store joint values used by lookups that pass no ``joints`` (default 0).

        Parameters
        ----------
        values : Mapping[str, Any]
        """
        with self._lock:
            checked = self._check_joint_values(values)  # all checked before any is stored
            for j, v in checked.items():
                self._values[j] = v
                for f in self._joint_frames[j]:
                    self._changed(f)

    def _check_joint_values(self, values: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """Joint name → float64 array; unknown joints and non-finite values raise."""
        if not isinstance(values, Mapping):
            raise FrameError(f"joint values must be a mapping joint name -> value, got {type(values).__name__}")
        out = {}
        for j, v in values.items():
            if j not in self._joint_frames:
                raise UnknownJointError(j, self._joint_frames)
            a = as_finite_array(v, f"joint {j!r} value")
            out[j] = a
        return out

    @property
    def joint_values(self) -> dict[str, Any]:
        """Stored joint values (joints never set are 0)."""
        with self._lock:
            return {j: self._values.get(j, 0.0) for j in self._joint_frames}

    def remove(self, name: str, recursive: bool = False) -> None:
        """Remove ``name``; with children, only when ``recursive`` (the subtree goes too).

        Parameters
        ----------
        name : str
            A name.
        recursive : bool, optional
        """
        with self._lock:
            self._require_frame(name)
            if name == self.root:
                raise FrameError(f"cannot remove the root frame {name!r}")
            if self._children[name] and not recursive:
                raise FrameError(
                    f"frame {name!r} has children {self._children[name]}; pass recursive=True to remove the subtree"
                )
            self._invalidate(name)
            self._children[self._parent_of(name)].remove(name)
            stack = [name]
            gone = []
            while stack:
                n = stack.pop()
                gone.append(n)
                stack.extend(self._children.pop(n))
                j = self._joint.pop(n)
                if j is not None:
                    fr = self._joint_frames[j.name]
                    fr.remove(n)
                    if not fr:
                        del self._joint_frames[j.name]
                        self._values.pop(j.name, None)
                del self._parent[n], self._pose[n]
            if self._fast is not None:
                self._fast.remove(gone)
                self._pending.difference_update(gone)
            self.version += 1

    def reparent(self, name: str, new_parent: str, keep_world_pose: bool = False) -> None:
        """Move ``name`` (with its subtree) under ``new_parent``; refuses cycles.

        By default the pose relative to the parent is kept; with
        ``keep_world_pose`` the pose is recomputed so the frame stays put in the root.

        Parameters
        ----------
        name : str
            A name.
        new_parent : str
        keep_world_pose : bool, optional
        """
        with self._lock:
            self._require_frame(name)
            self._require_frame(new_parent)
            if name == self.root:
                raise CycleError(f"cannot reparent the root frame {name!r}")
            a: str | None = new_parent
            while a is not None:
                if a == name:
                    raise CycleError(
                        f"reparenting {name!r} under {new_parent!r} would make a cycle "
                        f"({new_parent!r} is {name!r} or below it)"
                    )
                a = self._parent[a]
            if keep_world_pose:
                edge = self._root_pose(new_parent, inverse=True) @ self._root_pose(name)
                j = self._joint[name]
                if j is not None:
                    edge = edge @ rigid_inverse(self._joint_transform(j, self._values))
                self._pose[name] = _check_pose(edge, name)
            self._invalidate(name)
            self._children[self._parent_of(name)].remove(name)
            self._children[new_parent].append(name)
            self._parent[name] = new_parent
            if self._fast is not None:
                self._fast.reparent(name, new_parent)
                self._changed(name)  # its edge, when keep_world_pose gave it a new pose
            self.version += 1

    def parent(self, name: str) -> str | None:
        """Name of the parent frame (``None`` for the root).

        Parameters
        ----------
        name : str
            A name.

        Returns
        -------
        str | None
        """
        with self._lock:
            self._require_frame(name)
            return self._parent[name]

    def children(self, name: str) -> list[str]:
        """Names of the direct children, in insertion order.

        Parameters
        ----------
        name : str
            A name.

        Returns
        -------
        list[str]
        """
        with self._lock:
            self._require_frame(name)
            return list(self._children[name])

    def pose(self, name: str) -> np.ndarray:
        """The fixed pose of ``name`` in its parent (before its joint).

        Parameters
        ----------
        name : str
            A name.

        Returns
        -------
        ndarray
        """
        with self._lock:
            self._require_frame(name)
            return self._pose[name].copy()

    def joint(self, name: str) -> JointLike | None:
        """The joint on the edge into ``name``, if any.

        Parameters
        ----------
        name : str
            A name.

        Returns
        -------
        JointLike | None
        """
        with self._lock:
            self._require_frame(name)
            return self._joint[name]

    def ancestors(self, name: str) -> list[str]:
        """``name`` and its ancestors up to the root.

        Parameters
        ----------
        name : str
            A name.

        Returns
        -------
        list[str]
        """
        with self._lock:
            self._require_frame(name)
            out = []
            a: str | None = name
            while a is not None:
                out.append(a)
                a = self._parent[a]
            return out

    def path(self, source: str, target: str) -> list[str]:
        """Frames from ``source`` up to the common ancestor and down to ``target``.

        Parameters
        ----------
        source : str
            The frame whose pose (or points) is wanted.
        target : str
            The frame the result is expressed in.

        Returns
        -------
        list[str]
        """
        with self._lock:
            up, down = self._split_path(source, target)
        return up + down[::-1][1:]

    def split_path(self, source: str, target: str) -> tuple[list[str], list[str]]:
        """The two halves of :meth:`path`: ``up`` from ``source`` to the common ancestor and
        ``down`` from ``target`` to it (both end at the common ancestor).

        Parameters
        ----------
        source : str
            The frame whose pose (or points) is wanted.
        target : str
            The frame the result is expressed in.

        Returns
        -------
        tuple[list[str], list[str]]
        """
        with self._lock:
            return self._split_path(source, target)

    def _split_path(self, source: str, target: str) -> tuple[list[str], list[str]]:
        # up: source .. lca ; down: target .. lca
        a, b = self.ancestors(source), self.ancestors(target)
        sb = set(b)
        up = []
        for n in a:
            up.append(n)
            if n in sb:
                break
        lca = up[-1]
        down = b[: b.index(lca) + 1]
        return up, down

    def parent_first(self) -> list[str]:
        """Every frame but the root, each after its parent, otherwise in insertion order.

        Insertion order alone is not enough: after :meth:`reparent` a frame may come
        before its new parent.
        """
        with self._lock:
            done = {self.root}
            waiting: dict[str, list[str]] = {}
            out: list[str] = []
            for n in self._parent:
                if n == self.root:
                    continue
                p = self._parent[n]
                if p not in done:
                    waiting.setdefault(self._parent_of(n), []).append(n)
                    continue
                stack = [n]
                while stack:
                    x = stack.pop()
                    out.append(x)
                    done.add(x)
                    stack.extend(reversed(waiting.pop(x, [])))
            return out

    @property
    def names(self) -> list[str]:
        """All frame names, root first, in insertion order."""
        with self._lock:
            return list(self._parent)

    def __contains__(self, name: object) -> bool:
        return name in self._parent

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)  # a snapshot: edits while iterating do not disturb it

    def __len__(self) -> int:
        with self._lock:
            return len(self._parent)

    def __repr__(self) -> str:
        return f"FrameTree(root={self.root!r}, frames={len(self)}, joints={len(self._joint_frames)})"

    @property
    def joints(self) -> dict[str, JointLike]:
        """Joint name → joint object, in the order their frames were added."""
        out: dict[str, JointLike] = {}
        with self._lock:
            for j in self._joint.values():
                if j is not None and j.name not in out:
                    out[j.name] = j
        return out

    # ------------------------------------------------------------------ lookups
    def lookup(self, target: str, source: str, joints: Mapping[str, Any] | None = None) -> np.ndarray:
        """``T_target_source``: the pose of ``source`` in ``target`` (tf2's meaning).

        ``p_target = lookup(target, source) @ p_source``. ``joints`` maps joint
        names to values (scalars or arrays, broadcast together): the result is
        then shaped ``batch + (4, 4)``. Joints not named keep their stored values.

        Parameters
        ----------
        target : str
            The frame the result is expressed in.
        source : str
            The frame whose pose (or points) is wanted.
        joints : Mapping[str, Any], optional
            Joint values by name (rad; arrays for a batch).

        Returns
        -------
        ndarray
        """
        with self._lock:
            fast = self._fast
            if fast is not None and not joints and not self._pending:  # the compiled cache, one call
                t, s = fast.index.get(target), fast.index.get(source)
                if t is not None and s is not None:
                    out = np.empty((4, 4))
                    fast.lookup_kernel(t, s, fast.I, fast.ER, out)
                    return out
            if target not in self._parent:
                raise UnknownFrameError(target, self._parent)
            if source not in self._parent:
                raise UnknownFrameError(source, self._parent)
            if not joints:
                if self._fast is None:
                    self._count_use()
                if self._fast_ready():
                    return self._fast.lookup(target, source)
                return self._root_pose(target, inverse=True) @ self._root_pose(source)
            values = self._check_joint_values(joints)
            up, down = self._split_path(source, target)
            T_lca_src = self._chain(up, values)
            T_lca_tgt = self._chain(down, values)
        return rigid_inverse(T_lca_tgt) @ T_lca_src

    def transform_points(self, points, source: str, target: str, joints: Mapping[str, Any] | None = None) -> np.ndarray:
        """Map points ``(..., 3)`` given in ``source`` into ``target`` coordinates.

        Parameters
        ----------
        points : array_like, shape (..., 3)
            Points (m).
        source : str
            The frame whose pose (or points) is wanted.
        target : str
            The frame the result is expressed in.
        joints : Mapping[str, Any], optional
            Joint values by name (rad; arrays for a batch).

        Returns
        -------
        ndarray
        """
        p = as_array(points, (3,), f"points in frame {source!r}")
        return _apply_unchecked(self.lookup(target, source, joints), p)
