"""Robot: a model (a FrameTree with joints, a base and a tool frame, built once)
evaluated at joint arrays ``q`` of shape ``(..., dof)``.

Chains between two frames are compiled on first use (:mod:`kinematics.chain`)
and cached; evaluation is then vectorized over any batch, in chunks.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from frames import FrameTree
from frames.errors import UnknownFrameError

from .chain import Chain, chain_items
from .errors import JointValueError, KinematicsError

__all__ = ["Robot"]


class Robot:
    """A kinematic model.

    Parameters
    ----------
    tree : FrameTree
        Frames and joints. Not copied: edit it only through the robot's owner.
    base, tool : str
        The frame poses are expressed in, and the default frame of :meth:`fk`.
    joint_names : sequence of str, optional
        Order of the entries of ``q`` (default: the tree's joints in insertion
        order, mimic and fixed joints excluded).
    name : str
        A label for messages.
    """

    def __init__(self, tree: FrameTree, base: str, tool: str, joint_names: Sequence[str] | None = None,
                 name: str = "robot") -> None:
        for f in (base, tool):
            if f not in tree:
                raise UnknownFrameError(f, tree.names)
        self.tree, self.base, self.tool, self.name = tree, base, tool, name
        joints = tree.joints
        movable = [n for n, j in joints.items() if getattr(j, "dof", 1) > 0 and getattr(j, "mimic", None) is None]
        if joint_names is None:
            joint_names = movable
        joint_names = list(joint_names)
        missing = [n for n in joint_names if n not in movable]
        if missing or len(set(joint_names)) != len(joint_names):
            raise KinematicsError(f"robot {name!r}: joint_names {joint_names} must be distinct movable "
                                  f"(non-mimic) joints of the tree; the tree has {movable}")
        self.joint_names: list[str] = joint_names
        self._joints = joints
        self._index = {n: i for i, n in enumerate(joint_names)}
        lim = np.full((len(joint_names), 2), (-np.inf, np.inf))
        for i, n in enumerate(joint_names):
            if joints[n].limits is not None:
                lim[i] = joints[n].limits
        lim.flags.writeable = False
        self.limits: np.ndarray = lim
        self._chains: dict[tuple[str, str], Chain] = {}
        self._tree_version = tree.version

    # ---------------------------------------------------------------- basics
    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof}, base={self.base!r}, tool={self.tool!r})"

    def _index_of(self, joint) -> tuple[int, float, float]:
        mimic = getattr(joint, "mimic", None)
        if mimic is None:
            if joint.name not in self._index:
                raise KinematicsError(f"robot {self.name!r}: joint {joint.name!r} lies on the chain but is "
                                      f"not one of joint_names {self.joint_names}")
            return self._index[joint.name], 1.0, 0.0
        src, mult, off = mimic
        if src not in self._joints:
            raise KinematicsError(f"joint {joint.name!r} mimics unknown joint {src!r}")
        i, m, o = self._index_of(self._joints[src])
        return i, mult * m, mult * o + off

    def chain(self, frame: str | None = None, base: str | None = None) -> Chain:
        """The compiled chain from ``base`` (default the robot's base) to ``frame`` (default tool)."""
        key = (base or self.base, frame or self.tool)
        if self._tree_version != self.tree.version:  # the tree was edited: recompile
            self._chains.clear()
            self._tree_version = self.tree.version
        ch = self._chains.get(key)
        if ch is None:
            for f in key:
                if f not in self.tree:
                    raise UnknownFrameError(f, self.tree.names)
            ch = Chain.from_edges(chain_items(self.tree, key[0], key[1], self._index_of), self.dof)
            self._chains[key] = ch
        return ch

    def check_q(self, q) -> np.ndarray:
        """``q`` as float64 ``(..., dof)``; wrong shape or NaN raise :class:`JointValueError`."""
        try:
            a = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise JointValueError(f"robot {self.name!r}: joint values are not numeric ({exc})") from None
        if a.ndim == 0 or a.shape[-1] != self.dof:
            raise JointValueError(f"robot {self.name!r}: q has shape {a.shape}, expected (..., {self.dof}) "
                                  f"in the order {self.joint_names}")
        if a.ndim == 1:
            if not math.isfinite(math.fsum(a.tolist())):
                raise JointValueError(f"robot {self.name!r}: q = {a.tolist()} contains NaN or infinity")
        elif not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise JointValueError(f"robot {self.name!r}: q contains NaN or infinity (first at index {tuple(bad)})")
        return a

    def sampling_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds to sample joints from: the limits, ±π for continuous joints."""
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """True where every joint of ``q (..., dof)`` lies within its limits (± ``tol``)."""
        q = self.check_q(q)
        return np.all((q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol), axis=-1)

    # -------------------------------------------------------------- kinematics
    def fk(self, q, frame: str | None = None, base: str | None = None) -> np.ndarray:
        """Pose of ``frame`` (default: the tool) in ``base`` (default: the robot's base).

        ``q (..., dof)`` gives ``(..., 4, 4)``. Values outside the limits are
        evaluated as given (nothing is clipped; see :meth:`within_limits`).
        """
        q = self.check_q(q)
        ch = self.chain(frame, base)
        if q.ndim == 1:
            return ch.fk_single(q)
        flat = q.reshape(-1, self.dof)
        return ch.fk(flat).reshape(q.shape[:-1] + (4, 4))

    def fk_all(self, q, frames: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """Poses in the base of every frame (or of ``frames``): name → ``(..., 4, 4)``."""
        q = self.check_q(q)
        flat = q.reshape(-1, self.dof)
        out = {}
        for f in (frames or self.tree.names):
            out[f] = self.chain(f).fk(flat).reshape(q.shape[:-1] + (4, 4))
        return out

    def jacobian(self, q, frame: str | None = None, base: str | None = None) -> np.ndarray:
        """Geometric Jacobian ``(..., 6, dof)``: rows ``v_x, v_y, v_z, ω_x, ω_y, ω_z`` of ``frame``'s
        origin, expressed in ``base``."""
        q = self.check_q(q)
        flat = q.reshape(-1, self.dof)
        return self.chain(frame, base).jacobian(flat).reshape(q.shape[:-1] + (6, self.dof))

    def lookup(self, target: str, source: str, q) -> np.ndarray:
        """``T_target_source`` at joint values ``q`` (a compiled chain between any two frames)."""
        return self.fk(q, frame=source, base=target)

    def joint_dict(self, q) -> dict[str, np.ndarray]:
        """``q (..., dof)`` as a mapping joint name → values, for :meth:`FrameTree.lookup`."""
        q = self.check_q(q)
        return {n: q[..., i] for i, n in enumerate(self.joint_names)}

    def ik(self, T_target, q0=None, **options):
        """Numerical inverse kinematics; see :func:`kinematics.ik.solve`."""
        from .ik import solve
        return solve(self, T_target, q0=q0, **options)

    # ------------------------------------------------------------- builders
    @classmethod
    def from_dh(cls, rows, modified: bool = False, **kw) -> "Robot":
        """Build from DH rows; see :func:`kinematics.dh.robot_from_dh`."""
        from .dh import robot_from_dh
        return robot_from_dh(rows, modified=modified, **kw)

    @classmethod
    def from_urdf(cls, path_or_text, **kw) -> "Robot":
        """Build from a URDF file or string; see :func:`kinematics.urdf.robot_from_urdf`."""
        from .urdf import robot_from_urdf
        return robot_from_urdf(path_or_text, **kw)

    def to_urdf(self) -> str:
        """URDF text of this robot (frames become links, edges joints)."""
        from .urdf import robot_to_urdf
        return robot_to_urdf(self)

    def plot(self, q=None, **kw):
        """Draw the arm with pyvista; see :func:`frames.plot.plot_robot`."""
        from frames.plot import plot_robot
        return plot_robot(self, q, **kw)

    # --------------------------------------------------------- persistence
    def to_dict(self) -> dict:
        return {"name": self.name, "base": self.base, "tool": self.tool, "joint_names": self.joint_names,
                "tree": self.tree.to_dict()}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Robot":
        return cls(FrameTree.from_dict(d["tree"]), d["base"], d["tool"], d.get("joint_names"), d.get("name", "robot"))
