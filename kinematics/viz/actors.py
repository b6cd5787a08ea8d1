"""A robot in a pyvista plotter that moves by matrices: built once, posed many times (extra ``viz``).

Every part (a URDF visual or a skeleton cylinder, see :mod:`kinematics.viz.shapes`) is one
actor per frame and colour, in that frame's coordinates; :meth:`RobotActors.pose` sets
each actor's matrix to the frame's FK pose. Animations and the interactive viewer move the
arm this way, at the cost of one render per frame, never rebuilding a mesh.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from frames.viz.plot import pyvista_module
from kinematics.errors import KinematicsError
from kinematics.viz.shapes import skeleton_parts, visual_parts

__all__ = ["RobotActors", "STYLES"]

STYLES = ("solid", "shapes", "lines")


class RobotActors:
    """The actors that draw ``robot`` in ``pl``; call :meth:`pose` to move them.

    Parameters
    ----------
    pl : pyvista.Plotter
        The plotter to draw into.
    robot : Robot
        The model (built once).
    style : str
        ``"solid"``: the URDF's visuals (meshes, boxes, ...) when it has any, else the
        skeleton; ``"shapes"``: always the skeleton (cylinders and joint housings sized from
        the link lengths); ``"lines"``: a stick figure through the joint origins.
    color : colour
        The links' colour (skeleton and lines; visuals keep their materials).
    mono : bool
        Every part in ``color`` (ghosts: one pale colour, so they read as secondary).
    opacity : float
        Below 1 for ghosts.
    base_pose : array_like, shape (4, 4), optional
        The robot's base in the plotter's frame.
    mesh_path : sequence of path-like
        Extra folders to find mesh files in.
    name : str
        Prefix of the actors' names (two robots in one plotter need different ones).
    """

    def __init__(
        self,
        pl,
        robot,
        style: str = "solid",
        color="#f0a030",
        opacity: float = 1.0,
        base_pose=None,
        mesh_path: Sequence[os.PathLike | str] = (),
        name: str = "robot",
        mono: bool = False,
    ) -> None:
        if style not in STYLES:
            raise KinematicsError(f"style must be one of {STYLES}, got {style!r}")
        pv = pyvista_module()
        self.pl, self.robot, self.style = pl, robot, style
        self.W = np.eye(4) if base_pose is None else np.asarray(base_pose, float)
        self.chain = robot.tree.path(robot.base, robot.tool)
        self.actors: list[tuple[str, Any]] = []
        self.stick = None
        if style == "lines":
            self.stick = pv.lines_from_points(np.zeros((len(self.chain), 3)))
            a = pl.add_mesh(self.stick, color=color, line_width=4, opacity=opacity, name=f"{name}_lines")
            self.frames = list(self.chain)
            self.actors.append(("", a))
            return
        parts = visual_parts(robot, mesh_path) if style == "solid" and robot.visuals else skeleton_parts(robot, color)
        groups: dict[tuple, list] = {}
        for p in parts:
            c = color if mono else p.color
            key = (p.frame, c if isinstance(c, str) else tuple(round(float(x), 4) for x in c))
            groups.setdefault(key, []).append(p.mesh)
        for k, ((frame, col), meshes) in enumerate(groups.items()):
            mesh = meshes[0] if len(meshes) == 1 else pv.merge(meshes)
            a = pl.add_mesh(
                mesh,
                color=col,
                opacity=opacity,
                smooth_shading=True,
                name=f"{name}_{k}",
                reset_camera=False,
                render=False,
            )
            self.actors.append((frame, a))
        self.frames = sorted({f for f, _ in self.actors})
        self._local_bounds = [(f, np.array(mesh_corners(a))) for f, a in self.actors]

    def poses(self, q) -> dict[str, np.ndarray]:
        """FK of every drawn frame at ``q (..., dof)``, in the plotter's frame (batched).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        dict[str, ndarray]
        """
        frames = sorted(set(self.frames) | set(self.chain))
        P = self.robot.fk_all(q, frames)
        return {f: self.W @ T for f, T in P.items()}

    def pose(self, q=None, poses: dict | None = None) -> None:
        """Move the actors to ``q`` (or to precomputed ``poses`` of :meth:`poses` for one q).

        Parameters
        ----------
        q : array_like, shape (..., dof), optional
            Joint values (rad; m for a prismatic joint).
        poses : dict, optional
        """
        P = poses if poses is not None else self.poses(q)
        if self.stick is not None:
            self.stick.points = np.array([P[f][:3, 3] for f in self.chain])
            return
        for f, a in self.actors:
            a.user_matrix = P[f]

    def points(self, poses: dict) -> np.ndarray:
        """World points that bound the drawn arm at ``poses`` (for the camera and the floor).

        Parameters
        ----------
        poses : dict

        Returns
        -------
        ndarray
        """
        if self.stick is not None:
            return np.array([poses[f][:3, 3] for f in self.chain])
        out = [np.array([poses[f][:3, 3] for f in self.chain])]
        for f, c in self._local_bounds:
            out.append(c @ poses[f][:3, :3].T + poses[f][:3, 3])
        return np.concatenate(out)


def mesh_corners(actor) -> list:
    """The 8 corners of an actor's mesh bounds, in its own (frame) coordinates."""
    b = actor.GetMapper().GetInput().GetBounds()
    return [[x, y, z] for x in b[0:2] for y in b[2:4] for z in b[4:6]]
