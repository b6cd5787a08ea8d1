"""Robot: a model (a FrameTree with joints, a base and a tool frame, built once)
evaluated at joint arrays ``q`` of shape ``(..., dof)``.

Chains between two frames are compiled on first use (:mod:`kinematics.chain`)
and cached; evaluation is then vectorized over any batch, in chunks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from frames import FrameTree
from frames.backend import core, kernel_array, threads
from frames.checks import as_float_array, first_nonfinite_row
from frames.errors import UnknownFrameError
from kinematics.chain import Chain, chain_items, check_out
from kinematics.description import RobotDescription
from kinematics.errors import JointValueError, KinematicsError

__all__ = ["Robot"]

_F64 = np.dtype(np.float64)


def _check_mimics(joints: Mapping, robot: str) -> None:
    """Every mimic names an existing movable joint, and following mimics never loops."""
    for name, j in joints.items():
        seen = [name]
        while j.mimic is not None:
            src = j.mimic[0]
            if src not in joints:
                raise KinematicsError(
                    f"robot {robot!r}: joint {seen[-1]!r} mimics unknown joint {src!r}; joints: {list(joints)}"
                )
            if joints[src].dof == 0:
                raise KinematicsError(f"robot {robot!r}: joint {seen[-1]!r} mimics {src!r}, which is fixed")
            if src in seen:
                raise KinematicsError(f"robot {robot!r}: mimic joints form a cycle {' -> '.join(seen + [src])}")
            seen.append(src)
            j = joints[src]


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

    def __init__(
        self, tree: FrameTree, base: str, tool: str, joint_names: Sequence[str] | None = None, name: str = "robot"
    ) -> None:
        for f in (base, tool):
            if f not in tree:
                raise UnknownFrameError(f, tree.names)
        self.tree, self.base, self.tool, self.name = tree, base, tool, name
        joints = tree.joints
        _check_mimics(joints, name)
        movable = [n for n, j in joints.items() if j.dof > 0 and j.mimic is None]
        if joint_names is None:
            joint_names = movable
        joint_names = list(joint_names)
        movable_set = set(movable)
        missing = [n for n in joint_names if n not in movable_set]
        if missing or len(set(joint_names)) != len(joint_names):
            raise KinematicsError(
                f"robot {name!r}: joint_names {joint_names} must be distinct movable "
                f"(non-mimic) joints of the tree; the tree has {movable}"
            )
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
        self._plans: dict[tuple, tuple] = {}  # fk_all's names and packed chains, by what was asked for
        self._tree_version = tree.version
        self._q_shape = (self.dof,)
        self._packed_tool: np.ndarray | None = None  # the default chain for the compiled latency path
        self.notes: list[str] = []  # how a builder chose what its source did not say
        self.visuals: list = []  # a URDF's <visual> elements (kinematics.viz.visuals.Visual)
        self.source_dir: str | None = None  # where mesh file names are resolved from
        self.states: dict[str, np.ndarray] = {}  # named configurations (an SRDF group's states)
        self.srdf: Any = None  # what an SRDF said (kinematics.io.srdf.SRDF), when one was read

    @classmethod
    def from_description(cls, d: RobotDescription, **kw) -> Robot:
        """Wrap a builder's :class:`RobotDescription`.

        Parameters
        ----------
        d : RobotDescription
        **kw

        Returns
        -------
        Robot
        """
        r = cls(d.tree, d.base, d.tool, d.joint_names, name=d.name, **kw)
        r.notes = list(d.notes)
        r.visuals, r.source_dir = list(d.visuals), d.source_dir
        return r

    @property
    def description(self) -> RobotDescription:
        """This robot as plain data (the tree is shared, not copied)."""
        return RobotDescription(
            self.tree,
            self.base,
            self.tool,
            list(self.joint_names),
            self.name,
            list(self.notes),
            list(self.visuals),
            self.source_dir,
        )

    # ---------------------------------------------------------------- basics
    @property
    def dof(self) -> int:
        """Number of joint values in ``q`` (movable joints that mimic none)."""
        return len(self.joint_names)

    def __repr__(self) -> str:
        how = f"; {'; '.join(self.notes)}" if self.notes else ""
        return f"{type(self).__name__}({self.name!r}, dof={self.dof}, base={self.base!r}, tool={self.tool!r}{how})"

    def _index_of(self, joint) -> tuple[int, float, float]:
        mimic = joint.mimic
        if mimic is None:
            if joint.name not in self._index:
                raise KinematicsError(
                    f"robot {self.name!r}: joint {joint.name!r} lies on the chain but is "
                    f"not one of joint_names {self.joint_names}"
                )
            return self._index[joint.name], 1.0, 0.0
        src, mult, off = mimic
        if src not in self._joints:
            raise KinematicsError(f"joint {joint.name!r} mimics unknown joint {src!r}")
        i, m, o = self._index_of(self._joints[src])
        return i, mult * m, mult * o + off

    def chain(self, frame: str | None = None, base: str | None = None) -> Chain:
        """The compiled chain from ``base`` (default the robot's base) to ``frame`` (default tool).

        Parameters
        ----------
        frame : str, optional
            A frame name (default: the tool).
        base : str, optional
            A frame name (default: the robot's base).

        Returns
        -------
        Chain
        """
        key = (base or self.base, frame or self.tool)
        if self._tree_version != self.tree.version:  # the tree was edited: recompile
            self._chains.clear()
            self._plans.clear()
            self._packed_tool = None
            self._tree_version = self.tree.version
        ch = self._chains.get(key)
        if ch is None:
            for f in key:
                if f not in self.tree:
                    raise UnknownFrameError(f, self.tree.names)
            ch = Chain.from_edges(chain_items(self.tree, key[0], key[1], self._index_of), self.dof)
            self._chains[key] = ch
            if key == (self.base, self.tool):
                self._packed_tool = ch.packed
        return ch

    def check_q(self, q, finite: bool = True) -> np.ndarray:
        """``q`` as float64 ``(..., dof)``; wrong shape or NaN raise :class:`JointValueError`.

        ``finite=False`` leaves the NaN check to the caller (the compiled kernels report the
        first bad row while they read q: see :meth:`_raise_nonfinite`).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        finite : bool, optional

        Returns
        -------
        ndarray
        """
        a = as_float_array(q, f"robot {self.name!r}: joint values", JointValueError)
        if a.ndim == 0 or a.shape[-1] != self.dof:
            raise JointValueError(
                f"robot {self.name!r}: q has shape {a.shape}, expected (..., {self.dof}) "
                f"in the order {self.joint_names}"
            )
        if finite:
            self._raise_nonfinite(a, first_nonfinite_row(a))
        return a

    def _raise_nonfinite(self, q: np.ndarray, row: int) -> None:
        """Raise :class:`JointValueError` for the first NaN or infinity of ``q`` in flat row ``row``
        (nothing when ``row`` is −1)."""
        if row < 0:
            return
        if q.ndim == 1:
            raise JointValueError(f"robot {self.name!r}: q = {q.tolist()} contains NaN or infinity")
        flat = q.reshape(-1, self.dof)
        at = np.unravel_index(row * self.dof + int(np.argmin(np.isfinite(flat[row]))), q.shape)
        raise JointValueError(
            f"robot {self.name!r}: q contains NaN or infinity (first at index {tuple(int(i) for i in at)})"
        )

    def sampling_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds to sample joints from: the limits, ±π for continuous joints."""
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """True where every joint of ``q (..., dof)`` lies within its limits (± ``tol``).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        tol : float, optional
            Tolerance.

        Returns
        -------
        ndarray
        """
        q = self.check_q(q)
        return np.all((q >= self.limits[:, 0] - tol) & (q <= self.limits[:, 1] + tol), axis=-1)

    # -------------------------------------------------------------- kinematics
    def _latency_packed(self, frame: str | None, base: str | None) -> np.ndarray | None:
        """The packed chain for the compiled core's single-configuration call, or None on the numpy
        path: the latency paths of :meth:`fk` and :meth:`jacobian`."""
        if core() is None:
            return None
        if frame is None and base is None and self._tree_version == self.tree.version:
            return self._packed_tool
        return self.chain(frame, base).packed

    def _check_out(self, out, shape: tuple) -> np.ndarray:
        """``out=`` must be a writeable C-contiguous float64 ndarray of ``shape`` (never ignored)."""
        try:
            return check_out(out, shape)
        except JointValueError as e:
            raise JointValueError(f"robot {self.name!r}: {e}") from None

    def fk(self, q, frame: str | None = None, base: str | None = None, out: np.ndarray | None = None) -> np.ndarray:
        """Pose of ``frame`` (default: the tool) in ``base`` (default: the robot's base).

        ``q (..., dof)`` gives ``(..., 4, 4)``. Values outside the limits are
        evaluated as given (nothing is clipped; see :meth:`within_limits`). NaN or infinity in q
        raises :class:`JointValueError` naming its first place; with ``out=``, some rows of
        ``out`` may have been written by then.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        frame : str, optional
            A frame name (default: the tool).
        base : str, optional
            A frame name (default: the robot's base).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).

        Returns
        -------
        ndarray
        """
        if out is None:
            # the latency path: one call of the compiled core, which takes q only as it should be
            # (one configuration, float64, C-contiguous, finite) and answers None otherwise
            P = self._latency_packed(frame, base)
            if P is not None:
                T = core().fk_one(q, P)  # type: ignore[union-attr]
                if T is not None:
                    return T
        ch = self.chain(frame, base)
        q = self.check_q(q, finite=False)
        if q.ndim == 1 and out is None:
            self._raise_nonfinite(q, first_nonfinite_row(q))
            return ch.fk_single(q)
        lead = q.shape[:-1]
        flat = q.reshape(math.prod(lead), self.dof)  # not -1: a 0-dof robot has size 0
        if out is not None:
            self._check_out(out, lead + (4, 4))
            self._raise_nonfinite(q, ch.fk_checked(flat, out.reshape(-1, 4, 4))[1])
            return out
        T, bad = ch.fk_checked(flat)
        self._raise_nonfinite(q, bad)
        return T.reshape(lead + (4, 4))

    def fk_all(self, q, frames: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """Poses in the base of every frame (or of ``frames``): name → ``(..., 4, 4)``.

        Each frame's pose is the one :meth:`fk` gives for it (the same chain, the same bits),
        all frames in one call of the compiled core (the poses are then views of one array).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        frames : Sequence[str], optional

        Returns
        -------
        dict[str, ndarray]
        """
        if not (type(q) is np.ndarray and q.dtype is _F64 and q.shape == self._q_shape and q.flags.carray):
            q = self.check_q(q, finite=False)  # (one configuration as it should be needs no check)
        lead = q.shape[:-1]
        flat = q.reshape(math.prod(lead), self.dof)  # not -1: a 0-dof robot has size 0
        names, pairs = self._frames_plan(frames)
        poses, bad = self.chain_poses(flat, pairs)
        self._raise_nonfinite(q, bad)
        return dict(zip(names, poses.reshape((len(names),) + lead + (4, 4))))

    def chain_poses(
        self,
        flat: np.ndarray,
        chains: Sequence[tuple[str, str]],
        out: np.ndarray | None = None,
        parallel_from: int = 10_000,
    ) -> tuple[np.ndarray, int]:
        """``T_base_frame`` for each ``(frame, base)`` of ``chains`` at ``flat (n, dof)``, frame-major.

        Returns the ``(k, n, 4, 4)`` poses (written into ``out`` when given) and the first row of
        ``flat`` with a non-finite value (-1: none). All chains in one call of the compiled core,
        on threads from ``parallel_from`` rows; :meth:`fk_all` and the collision queries use it.

        Parameters
        ----------
        flat : ndarray
        chains : Sequence[tuple[str, str]]
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).
        parallel_from : int, optional

        Returns
        -------
        tuple[ndarray, int]
        """
        key = tuple(chains)
        out = np.empty((len(key), len(flat), 4, 4)) if out is None else out
        c = core()
        if c is None:
            for i, (f, b) in enumerate(key):
                out[i] = self.chain(f, b).fk(flat)
            return out, first_nonfinite_row(flat)
        P, offsets = self._chains_plan(key)
        par = threads() if len(flat) >= parallel_from else 1
        return out, (c.fk_chains(kernel_array(flat), P, offsets, out, par) if key else -1)

    def _frames_plan(self, frames: Sequence[str] | None) -> tuple[list[str], tuple[tuple[str, str], ...]]:
        """For :meth:`fk_all`: the names asked for (every frame when ``frames`` is None, once each)
        and their chains from the base. Cached until the tree is edited."""
        if self._tree_version != self.tree.version:
            self.chain()  # drops the chains and plans of the old tree
        key = ("frames", None if frames is None else tuple(frames))
        plan = self._plans.get(key)
        if plan is None:
            names = list(dict.fromkeys(self.tree.names if frames is None else frames))
            plan = self._plans[key] = (names, tuple((f, self.base) for f in names))
        return plan

    def _chains_plan(self, chains: tuple[tuple[str, str], ...]) -> tuple[np.ndarray, np.ndarray]:
        """The packed chains one after another and where each starts (cached until the tree is edited)."""
        if self._tree_version != self.tree.version:
            self.chain()
        key = ("chains", chains)
        plan = self._plans.get(key)
        if plan is None:
            packs = [self.chain(f, b).packed for f, b in chains]  # raises UnknownFrameError for a bad name
            offsets = np.concatenate([[0], np.cumsum([len(p) for p in packs])]).astype(np.int64)
            plan = self._plans[key] = (np.concatenate(packs) if packs else np.zeros(0), offsets)
        return plan

    def jacobian(
        self, q, frame: str | None = None, base: str | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Geometric Jacobian ``(..., 6, dof)``: rows ``v_x, v_y, v_z, ω_x, ω_y, ω_z`` of ``frame``'s
        origin, expressed in ``base``.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        frame : str, optional
            A frame name (default: the tool).
        base : str, optional
            A frame name (default: the robot's base).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).

        Returns
        -------
        ndarray
        """
        if out is None:
            P = self._latency_packed(frame, base)  # the latency path, as in fk
            if P is not None:
                J = core().jac_one(q, P)  # type: ignore[union-attr]
                if J is not None:
                    return J
        q = self.check_q(q, finite=False)
        lead = q.shape[:-1]
        flat = q.reshape(math.prod(lead), self.dof)  # not -1: a 0-dof robot has size 0
        if out is not None:
            self._check_out(out, lead + (6, self.dof))
            self._raise_nonfinite(q, self.chain(frame, base).jacobian_checked(flat, out.reshape(-1, 6, self.dof))[1])
            return out
        J, bad = self.chain(frame, base).jacobian_checked(flat)
        self._raise_nonfinite(q, bad)
        return J.reshape(lead + (6, self.dof))

    def lookup(self, target: str, source: str, q) -> np.ndarray:
        """``T_target_source`` at joint values ``q`` (a compiled chain between any two frames).

        Parameters
        ----------
        target : str
            The frame the result is expressed in.
        source : str
            The frame whose pose (or points) is wanted.
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        return self.fk(q, frame=source, base=target)

    def joint_dict(self, q) -> dict[str, np.ndarray]:
        """``q (..., dof)`` as a mapping joint name → values, for :meth:`FrameTree.lookup`.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        dict[str, ndarray]
        """
        q = self.check_q(q)
        return {n: q[..., i] for i, n in enumerate(self.joint_names)}

    def lock(self, values: Mapping[str, float]) -> Robot:
        """This robot with the joints in ``values`` (name → value) held fixed: same FK, fewer joints.

        Each locked edge becomes the fixed pose ``pose @ joint.transform(value)`` (a mimic of a
        locked joint too); the result is a plain :class:`Robot` (a catalog arm's DH facts no
        longer describe it) with the original joint order less the locked joints, the same base,
        tool and visuals. An unknown name or a non-finite value is a :class:`KinematicsError`.

        Parameters
        ----------
        values : Mapping[str, float]

        Returns
        -------
        Robot
        """
        if not isinstance(values, Mapping):
            raise KinematicsError(f"robot {self.name!r}: lock takes a mapping joint name -> value, got {values!r}")
        held: dict[str, float] = {}
        for name, v in values.items():
            if name not in self.joint_names:
                raise KinematicsError(f"robot {self.name!r}: no joint {name!r} to lock; joints: {self.joint_names}")
            try:
                x = float(v)
            except (TypeError, ValueError):
                x = math.nan
            if not math.isfinite(x) or isinstance(v, bool):
                raise KinematicsError(f"robot {self.name!r}: lock value of {name!r} must be a finite number, got {v!r}")
            held[name] = x
        src = self.tree
        tree = FrameTree(src.root)
        for f in src.parent_first():
            j = src.joint(f)
            pose = src.pose(f)
            if j is not None and j.dof > 0:
                source, mult, off = (j.mimic[0], j.mimic[1], j.mimic[2]) if j.mimic else (j.name, 1.0, 0.0)
                if source in held:
                    tree.add_frame(f, str(src.parent(f)), pose @ j.transform(mult * held[source] + off))
                    continue
            tree.add_frame(f, str(src.parent(f)), pose, joint=j)
        out = Robot(tree, self.base, self.tool, [n for n in self.joint_names if n not in held], self.name)
        out.visuals, out.source_dir = list(self.visuals), self.source_dir
        return out

    def ik(self, T_target, q0=None, scene=None, **options):
        """Numerical inverse kinematics; see :func:`kinematics.ik.solve`.

        With a ``scene`` (a :class:`kinematics.collision.Scene` holding this robot alone), the
        result's ``free`` flags the solutions that are successful and collision-free.

        Parameters
        ----------
        T_target : array_like, shape (..., 4, 4)
        q0 : array_like, shape (..., dof), optional
            Start configuration (rad).
        scene : kinematics.collision.Scene, optional
            The cell.
        **options
        """
        from kinematics.ik import solve

        res = solve(self, T_target, q0=q0, **options)
        if scene is None:
            return res
        return res._replace(free=res.success & scene.collision_free(res.q, self))

    # ------------------------------------------------------------- builders
    @classmethod
    def from_dh(cls, rows, modified: bool = False, **kw) -> Robot:
        """Build from DH rows; see :func:`kinematics.io.dh.dh_description` for the options.

        Parameters
        ----------
        rows : object
        modified : bool, optional
        **kw

        Returns
        -------
        Robot
        """
        from kinematics.io.dh import dh_description

        return cls.from_description(dh_description(rows, modified=modified, **kw))

    @classmethod
    def from_urdf(
        cls, path_or_text, base: str | None = None, tool: str | None = None, srdf=None, group: str | None = None
    ) -> Robot:
        """Build from a URDF file or string; see :func:`kinematics.io.urdf.urdf_description`.

        With ``srdf`` (a file or text, :mod:`kinematics.io.srdf`) its names are checked against the
        URDF and kept as ``robot.srdf``; with ``group`` too the robot is that planning group: the
        joints outside it held fixed (at a named state that sets them, else 0 within the limits),
        the group's end effector (else its chain's tip) as the default tool, and the group states
        that set every joint of the group as ``robot.states`` (name → joint values).

        Parameters
        ----------
        path_or_text : str or path-like
        base : str, optional
            A frame name (default: the robot's base).
        tool : str, optional
        srdf : str or path-like, optional
            An SRDF file (or its text).
        group : str, optional

        Returns
        -------
        Robot
        """
        from kinematics.io.urdf import parse_xml, urdf_description

        robot = cls.from_description(urdf_description(path_or_text, base=base, tool=tool))
        if srdf is None:
            if group is not None:
                raise KinematicsError(f"robot {robot.name!r}: group={group!r} needs the SRDF that defines it (srdf=)")
            return robot
        from kinematics.io import srdf as srdf_io

        s = srdf_io.read_srdf(srdf)
        root, _ = parse_xml(path_or_text)
        srdf_io.check_names(s, robot, {str(j.get("name")) for j in root.findall("joint")})
        if group is not None:
            joints = srdf_io.group_joints(s, group, robot)
            others = [j for j in robot.joint_names if j not in joints]
            held = srdf_io.group_states(s, others)
            start = next(iter(held.values()), {})
            rest = dict(zip(robot.joint_names, np.clip(0.0, robot.limits[:, 0], robot.limits[:, 1]).tolist()))
            values = {j: start.get(j, rest[j]) for j in others}
            robot = robot.lock(values) if values else robot
            ee = tool or srdf_io.group_tool(s, group)
            if ee is not None and ee != robot.tool:
                robot = cls.from_description(replace(robot.description, tool=ee))
            robot.states = {
                n: np.array([v[j] for j in robot.joint_names])
                for n, v in srdf_io.group_states(s, robot.joint_names).items()
            }
        robot.srdf = s
        return robot

    def to_urdf(self) -> str:
        """URDF text of this robot (frames become links, edges joints; joint order, base and tool kept)."""
        from kinematics.io.urdf import urdf_text

        return urdf_text(self.description)

    def plot(self, q=None, **kw):
        """Draw the arm with pyvista; see :func:`kinematics.viz.plot.plot_robot`.

        Parameters
        ----------
        q : array_like, shape (..., dof), optional
            Joint values (rad; m for a prismatic joint).
        **kw
        """
        from kinematics.viz.plot import plot_robot

        return plot_robot(self, q, **kw)

    def show(self, q=None, **kw):
        """Look at the arm with joint sliders; see :func:`kinematics.viz.viewer.show`.

        Parameters
        ----------
        q : array_like, shape (..., dof), optional
            Joint values (rad; m for a prismatic joint).
        **kw
        """
        from kinematics.viz.viewer import show

        return show(self, q, **kw)

    # --------------------------------------------------------- persistence
    def to_dict(self) -> dict:
        """Plain data: name, base, tool, joint order and the tree (see :meth:`FrameTree.to_dict`)."""
        return {
            "name": self.name,
            "base": self.base,
            "tool": self.tool,
            "joint_names": self.joint_names,
            "tree": self.tree.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> Robot:
        """Rebuild from :meth:`to_dict` output.

        Parameters
        ----------
        d : Mapping

        Returns
        -------
        Robot
        """
        return cls(FrameTree.from_dict(d["tree"]), d["base"], d["tool"], d.get("joint_names"), d.get("name", "robot"))
