"""Scene: robots mounted in a world tree with obstacles, and which pairs are checked.

A scene owns a :class:`frames.FrameTree` (``scene.tree``). :meth:`Scene.add_robot` mounts every
frame of a robot in it (names prefixed, joints too), :meth:`Scene.add_obstacle` puts a shape on a
new frame, :meth:`Scene.add_geometry` a shape on any existing frame (a gripper on ``arm/tool0``).
The scene's joint vector is the robots' joints, robots in the order added.

Which pairs are checked (the allowed-collision matrix): never two shapes of one body (frames
joined by fixed edges) or two static shapes; by default not two bodies joined by a joint (without
an SRDF; with one, its ``disable_collisions`` pairs instead), nor a robot's root body and the
shapes on the frame it is mounted on. ``allow(a, b)`` and ``forbid(a, b)`` override per pair of
names (a link's frame name or an obstacle's name).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from frames import FrameTree
from frames.checks import check_rigid
from kinematics.collision.shapes import CollisionError, HalfSpace, Shape

__all__ = ["Geometry", "MountedRobot", "Scene"]


@dataclass
class Geometry:
    """A shape on a frame: ``name`` (the link or obstacle it belongs to), ``frame``, ``pose`` in it.

    Attributes
    ----------
    name, frame : str
    pose : ndarray
    shape : Shape
    """

    name: str
    frame: str
    pose: np.ndarray
    shape: Shape


@dataclass
class MountedRobot:
    """A robot in a scene: its ``prefix``, the frame it stands on, its joints' slice of q.

    Attributes
    ----------
    robot : Any
    prefix, parent : str
    start : int
    """

    robot: Any
    prefix: str
    parent: str
    start: int

    @property
    def stop(self) -> int:
        return self.start + self.robot.dof


class Scene:
    """A cell: a world frame tree, robots mounted in it, shapes on its frames.

    Parameters
    ----------
    root : str
        The world frame's name.
    """

    def __init__(self, root: str = "world") -> None:
        self.tree = FrameTree(root)
        self.robots: list[MountedRobot] = []
        self.geometry: list[Geometry] = []
        self._allowed: set[frozenset[str]] = set()
        self._forbidden: set[frozenset[str]] = set()
        self._srdf: set[frozenset[str]] | None = None
        self._compiled: Any = None

    @property
    def root(self) -> str:
        """The world frame."""
        return self.tree.root

    @property
    def dof(self) -> int:
        """Joint values per configuration: every robot's, in the order the robots were added."""
        return sum(r.robot.dof for r in self.robots)

    @property
    def joint_names(self) -> list[str]:
        """The scene's joints (prefixed), in q's order."""
        return [r.prefix + n for r in self.robots for n in r.robot.joint_names]

    def _changed(self) -> None:
        self._compiled = None

    # ------------------------------------------------------------ building
    def add_robot(self, robot, parent: str | None = None, pose=None, prefix: str = "", geometry: str = "auto"):
        """Mount ``robot`` under ``parent`` (the world by default) at ``pose``, names prefixed.

        ``geometry="auto"`` gives a catalog UR arm its capsule model
        (:func:`kinematics.collision.ur_capsules.ur_capsules`); other robots get their shapes
        from :meth:`add_geometry` or :meth:`from_urdf`. ``"none"`` adds no shapes.
        Returns the :class:`MountedRobot`.

        Parameters
        ----------
        robot : Robot
            The model (built once).
        parent : str, optional
            The parent frame's name.
        pose : array_like, shape (4, 4), optional
            A pose in the parent frame (4×4; identity when omitted).
        prefix : str, optional
            Put before every frame and joint name.
        geometry : str, optional
        """
        parent = self.root if parent is None else parent
        if geometry not in ("auto", "none"):
            raise CollisionError(f"add_robot: geometry must be 'auto' or 'none', got {geometry!r}")
        if any(r.prefix == prefix for r in self.robots):
            raise CollisionError(f"add_robot: prefix {prefix!r} is taken; give each robot its own prefix=")
        self.tree.attach(robot, parent, pose, prefix)
        mounted = MountedRobot(robot, prefix, parent, self.dof)
        self.robots.append(mounted)
        if geometry == "auto":
            from kinematics.collision.ur_capsules import robot_geometry

            shapes, allowed = robot_geometry(robot)
            for frame, local, shape in shapes:
                self.add_geometry(prefix + frame, shape, local)
            for a, b in allowed:
                self.allow(prefix + a, prefix + b)
        self._changed()
        return mounted

    def add_obstacle(self, name: str, shape: Shape, parent: str | None = None, pose=None) -> Geometry:
        """A new frame ``name`` under ``parent`` at ``pose``, holding ``shape``.

        Parameters
        ----------
        name : str
            A name.
        shape : Shape
            A collision shape.
        parent : str, optional
            The parent frame's name.
        pose : array_like, shape (4, 4), optional
            A pose in the parent frame (4×4; identity when omitted).

        Returns
        -------
        Geometry
        """
        if not isinstance(shape, Shape):
            raise CollisionError(f"obstacle {name!r}: {shape!r} is not a shape (Box, Sphere, Capsule, ...)")
        self.tree.add_frame(name, self.root if parent is None else parent, pose)
        return self.add_geometry(name, shape)

    def add_geometry(self, frame: str, shape: Shape, pose=None, name: str | None = None) -> Geometry:
        """Put ``shape`` on an existing ``frame`` at ``pose`` (in that frame); ``name`` its owner.

        Parameters
        ----------
        frame : str
            A frame name (default: the tool).
        shape : Shape
            A collision shape.
        pose : array_like, shape (4, 4), optional
            A pose in the parent frame (4×4; identity when omitted).
        name : str, optional
            A name.

        Returns
        -------
        Geometry
        """
        if not isinstance(shape, Shape):
            raise CollisionError(f"geometry on {frame!r}: {shape!r} is not a shape (Box, Sphere, Capsule, ...)")
        if frame not in self.tree:
            self.tree.pose(frame)  # raises UnknownFrameError with the closest names
        P = np.eye(4) if pose is None else check_rigid(pose, f"pose of the shape on {frame!r}")
        if P.shape != (4, 4):
            raise CollisionError(f"pose of the shape on {frame!r}: one 4x4 expected, got shape {P.shape}")
        if isinstance(shape, HalfSpace) and self._robot_of(frame) is not None:
            raise CollisionError(f"a half-space belongs to the world, not to a robot's frame ({frame!r})")
        g = Geometry(frame if name is None else name, frame, P, shape)
        self.geometry.append(g)
        self._changed()
        return g

    def allow(self, a: str, b: str) -> None:
        """Never check ``a`` against ``b`` (link frame or obstacle names).

        Parameters
        ----------
        a : str
            Acceleration (rad/s² in joint space, m/s² for the tool).
        b : str
        """
        key = self._pair_key(a, b)
        self._forbidden.discard(key)
        self._allowed.add(key)
        self._changed()

    def forbid(self, a: str, b: str) -> None:
        """Always check ``a`` against ``b``, even where the defaults allow them to touch.

        Parameters
        ----------
        a : str
            Acceleration (rad/s² in joint space, m/s² for the tool).
        b : str
        """
        key = self._pair_key(a, b)
        self._allowed.discard(key)
        self._forbidden.add(key)
        self._changed()

    def _pair_key(self, a: str, b: str) -> frozenset[str]:
        names = {g.name for g in self.geometry}
        for n in (a, b):
            if n not in names:
                raise CollisionError(f"no shape belongs to {n!r}; names with shapes: {sorted(names)}")
        return frozenset((a, b))

    # ------------------------------------------------------------ structure
    def _robot_of(self, frame: str) -> MountedRobot | None:
        """The robot whose frames hold ``frame`` (itself or an ancestor), if any."""
        for a in self.tree.ancestors(frame):
            if a == self.root:  # (a URDF rooted at "world" shares the scene's root: the world is no robot's)
                return None
            for r in self.robots:
                if a.startswith(r.prefix) and a[len(r.prefix) :] in r.robot.tree:
                    return r
        return None

    def body(self, frame: str) -> str:
        """The body ``frame`` moves with: itself or the nearest ancestor reached through a joint.

        Parameters
        ----------
        frame : str
            A frame name (default: the tool).

        Returns
        -------
        str
        """
        r = self._robot_of(frame)
        robot_root = None if r is None else r.prefix + r.robot.tree.root
        for a in self.tree.ancestors(frame):
            if self.tree.joint(a) is not None or a == self.root or a == robot_root:
                return a
        return self.root

    def active_pairs(self) -> list[tuple[int, int]]:
        """Indices into :attr:`geometry` of the pairs the queries check."""
        return list(self.compiled().pairs_list)

    def compiled(self):
        """The scene packed for the queries (rebuilt after an edit of the scene or of ``scene.tree``)."""
        if self._compiled is None or self._compiled.version != self.tree.version:
            from kinematics.collision.packed import pack_scene

            self._compiled = pack_scene(self)
        return self._compiled

    def is_checked(self, ga: Geometry, gb: Geometry) -> bool:
        """Whether the pair of shapes ``ga``, ``gb`` is checked (the rules in the module docstring).

        Parameters
        ----------
        ga, gb : Geometry

        Returns
        -------
        bool
        """
        return self._pair_checked(
            ga, self._robot_of(ga.frame), self.body(ga.frame), gb, self._robot_of(gb.frame), self.body(gb.frame)
        )

    def _pair_checked(self, ga, ra, ba, gb, rb, bb) -> bool:
        """:meth:`is_checked` with each shape's robot and body given (the packer finds them once a shape)."""
        key = frozenset((ga.name, gb.name))
        if ga.name == gb.name or (ra is None and rb is None) or ba == bb:
            return False
        if key in self._forbidden:
            return True
        if key in self._allowed:
            return False
        if ra is rb and ra is not None:
            if self._srdf is not None:
                return frozenset((ga.name[len(ra.prefix) :], gb.name[len(ra.prefix) :])) not in self._srdf
            return not (self._joined(ba, bb) or self._joined(bb, ba))
        # a robot's root body and the shapes on the frame it stands on touch by design
        for r, own, other in ((ra, ba, bb), (rb, bb, ba)):
            if r is not None and own == r.prefix + r.robot.tree.root and other == self.body(r.parent):
                return False
        return True

    def _joined(self, child_body: str, parent_body: str) -> bool:
        p = self.tree.parent(child_body)
        return p is not None and self.body(p) == parent_body

    # ------------------------------------------------------------ queries
    def preload(self) -> int:
        """Load now what the first query would: each mesh's and cylinder's coal geometry and each
        non-convex mesh's convex hull (pinocchio does it when it builds its geometry model). The
        first query then costs what the next ones do. Needs coal where the scene has them.

        Returns
        -------
        int
            How many shapes were loaded or already held.
        """
        from kinematics.collision.coal_pairs import coal_geometry, coal_hull
        from kinematics.collision.shapes import Cylinder, Mesh

        held = [g.shape for g in self.geometry if isinstance(g.shape, (Mesh, Cylinder))]
        for shape in held:
            coal_geometry(shape)
            coal_hull(shape)
        return len(held)

    def in_collision(self, q, margin: float = 0.0) -> np.ndarray:
        """Whether any checked pair is within ``margin`` (touching or overlapping at 0): bool ``(...)``.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        margin : float, optional
            A clearance that counts as contact (m).

        Returns
        -------
        ndarray
        """
        from kinematics.collision.queries import in_collision

        return in_collision(self, q, margin)

    def collision_free(self, q, robot=None) -> np.ndarray:
        """``~in_collision(q)``, for IK and workspace maps: with ``robot``, the scene must hold it alone.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        robot : Robot, optional
            The model (built once).

        Returns
        -------
        ndarray
        """
        from kinematics.collision.queries import collision_free

        return collision_free(self, q, robot)

    def colliding_pairs(self, q, margin: float = 0.0) -> set[tuple[str, str]]:
        """The pairs of names (links, obstacles) in contact at one configuration ``q (dof,)``.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        margin : float, optional
            A clearance that counts as contact (m).

        Returns
        -------
        set[tuple[str, str]]
        """
        from kinematics.collision.queries import colliding_pairs

        return colliding_pairs(self, q, margin)

    def distance(self, q):
        """The least signed distance over checked pairs; see :func:`kinematics.collision.queries.distance`.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        """
        from kinematics.collision.queries import distance

        return distance(self, q)

    def check_path(self, waypoints, tol: float = 1e-4):
        """Whether the joint-space segments between ``waypoints`` are free; see :mod:`kinematics.collision.path`.

        Parameters
        ----------
        waypoints : array_like, shape (n, dof)
        tol : float, optional
            Tolerance.
        """
        from kinematics.collision.path import check_path

        return check_path(self, waypoints, tol)

    # ------------------------------------------------------------ builders and files
    @classmethod
    def from_robot(cls, robot, root: str = "world", prefix: str = "") -> Scene:
        """A scene of one robot at the world's origin, with its collision shapes.

        Parameters
        ----------
        robot : Robot
            The model (built once).
        root : str, optional
        prefix : str, optional
            Put before every frame and joint name.

        Returns
        -------
        Scene
        """
        s = cls(root)
        s.add_robot(robot, prefix=prefix)
        return s

    @classmethod
    def from_urdf(cls, path, srdf=None, mesh_path=None, root: str = "world") -> Scene:
        """A scene of the URDF's robot with its ``<collision>`` shapes and the SRDF's disabled pairs.

        ``mesh_path`` lists folders to find ``package://`` meshes in (as for the visuals). Without
        an SRDF, links joined by a joint may touch; with one, exactly its ``disable_collisions``
        pairs may (whatever their ``reason``: adjacent, never, default).

        Parameters
        ----------
        path : str or path-like
            A file name.
        srdf : str or path-like, optional
            An SRDF file (or its text).
        mesh_path : sequence of path-like, optional
            Folders to look for mesh files in.
        root : str, optional

        Returns
        -------
        Scene
        """
        from kinematics.collision.urdf_geometry import scene_from_urdf

        return scene_from_urdf(cls(root), path, srdf, mesh_path)

    def save(self, path) -> None:
        """Write the scene as JSON (its own frames, the robots, shapes and pair rules; meshes by path).

        Parameters
        ----------
        path : str or path-like
            A file name.
        """
        from kinematics.collision.scene_io import save_scene

        save_scene(self, path)

    @classmethod
    def load(cls, path) -> Scene:
        """Read a scene written by :meth:`save`; a bad file is a :class:`CollisionError`.

        Parameters
        ----------
        path : str or path-like
            A file name.

        Returns
        -------
        Scene
        """
        from kinematics.collision.scene_io import load_scene

        return load_scene(cls, path)

    def plot(self, q=None, **kw):
        """Draw the cell at ``q``: see :func:`kinematics.collision.plot.plot_scene` (needs pyvista).

        Parameters
        ----------
        q : array_like, shape (..., dof), optional
            Joint values (rad; m for a prismatic joint).
        **kw
        """
        from kinematics.collision.plot import plot_scene

        return plot_scene(self, q, **kw)

    def __repr__(self) -> str:
        return (
            f"Scene(root={self.root!r}, robots={[r.prefix or r.robot.name for r in self.robots]}, "
            f"shapes={len(self.geometry)}, checked pairs={len(self.active_pairs())})"
        )
