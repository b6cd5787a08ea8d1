"""The pyvista meshes a robot is drawn with, each in its own frame (extra ``viz``).

Two sources, both giving ``{frame: [Part, ...]}`` so that a picture moves a part by
setting its actor's matrix to the frame's FK pose, never by rebuilding geometry:

- :func:`visual_parts`: a URDF's ``<visual>`` elements. Meshes (STL, OBJ, DAE, PLY, ...)
  load through trimesh (DAE needs pycollada), or pyvista's own readers without it;
  boxes, cylinders and spheres are built directly; material colours are kept.
- :func:`skeleton_parts`: for a model without visuals (the DH-built UR catalog arms),
  cylinders along each link and a housing on each joint axis, sized from the link
  lengths, so that no mesh download is needed.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from frames.checks import check_input_file, mesh_limit, mesh_read_error
from frames.viz.plot import RenderingUnavailable, pyvista_module
from kinematics.joints import Prismatic, Revolute
from kinematics.viz.visuals import MeshNotFoundError, Visual, resolve_mesh

__all__ = ["Part", "visual_parts", "skeleton_parts", "load_mesh", "load_mesh_parts", "link_radius"]

JOINT_COLOR = "#3d6fa8"  # joint housings: a blue that stays apart from the links' colour


@dataclass
class Part:
    """A mesh in the coordinates of ``frame``, drawn in ``color``.

    Attributes
    ----------
    frame : str
    mesh : Any
        Pyvista.PolyData
    color : Any
        A colour name, "#rrggbb" or an RGB(A) tuple in 0..1
    """

    frame: str
    mesh: Any  # pyvista.PolyData
    color: Any  # a colour name, "#rrggbb" or an RGB(A) tuple in 0..1


def _polydata(pv, tm):
    faces = np.asarray(tm.faces, dtype=np.int64)
    cells = np.hstack([np.full((len(faces), 1), 3, dtype=np.int64), faces]).ravel()
    color = None
    with contextlib.suppress(Exception):  # a mesh without a readable colour keeps the URDF's or the default
        c = tm.visual.main_color if hasattr(tm.visual, "main_color") else tm.visual.material.main_color
        color = tuple(float(x) / 255.0 for x in c[:3])
    return pv.PolyData(np.asarray(tm.vertices, float), cells), color


@functools.lru_cache(maxsize=256)
def _read(path: str) -> tuple:
    """``((mesh, colour or None), ...)``: one entry per material of the file (a DAE has several)."""
    pv = pyvista_module()
    trimesh = _trimesh()
    check_input_file(path, RenderingUnavailable, "mesh", mesh_limit())
    if trimesh is not None:
        try:
            loaded: Any = trimesh.load(path)
        except Exception as exc:  # trimesh raises many kinds; all mean "cannot read this file"
            raise RenderingUnavailable(f"cannot read mesh {path!r}: {mesh_read_error(path, exc)}") from None
        # a scene: its meshes with the scene graph's transforms applied, each keeping its material
        meshes = loaded.dump() if hasattr(loaded, "dump") else [loaded]
        out = tuple(_polydata(pv, m) for m in meshes if len(getattr(m, "faces", ())))
        if not out:
            raise RenderingUnavailable(f"mesh {path!r} holds no triangles")
        return out
    if Path(path).suffix.lower() in (".stl", ".obj", ".ply", ".vtk", ".vtp"):
        return ((pv.read(path).extract_surface().triangulate(), None),)
    raise RenderingUnavailable(f'mesh {path!r} needs trimesh (and pycollada for DAE): pip install "framekin[viz]"')


def _trimesh() -> Any:
    try:
        import trimesh
    except ImportError:
        return None
    return trimesh


def load_mesh_parts(path: os.PathLike | str, scale=(1.0, 1.0, 1.0)) -> list:
    """A mesh file as ``[(pyvista.PolyData, colour or None), ...]``, one per material (fresh copies).

    Parameters
    ----------
    path : os.PathLike | str
        A file name.
    scale : object, optional

    Returns
    -------
    list
    """
    out = []
    for mesh, color in _read(os.fspath(path)):
        mesh = mesh.copy()
        if tuple(scale) != (1.0, 1.0, 1.0):
            mesh.points = mesh.points * np.asarray(scale, float)
        out.append((mesh, color))
    return out


def load_mesh(path: os.PathLike | str, scale=(1.0, 1.0, 1.0)):
    """A mesh file as one pyvista PolyData (its materials merged) and its first colour, if any.

    Parameters
    ----------
    path : path-like
        A file name.
    scale : (float, float, float)

    Returns
    -------
    mesh : pyvista.PolyData
    color : tuple of float or None
    """
    parts = load_mesh_parts(path, scale)
    if len(parts) == 1:
        return parts[0]
    return pyvista_module().merge([m for m, _ in parts]), parts[0][1]


def _primitive(v: Visual):
    pv = pyvista_module()
    if v.kind == "box":
        x, y, z = v.size
        return pv.Box(bounds=(-x / 2, x / 2, -y / 2, y / 2, -z / 2, z / 2))
    if v.kind == "cylinder":  # URDF cylinders lie along z, centred on the origin
        return pv.Cylinder(center=(0, 0, 0), direction=(0, 0, 1), radius=v.size[0], height=v.size[1], resolution=32)
    return pv.Sphere(radius=v.size[0], theta_resolution=24, phi_resolution=16)


def visual_parts(robot, mesh_path: Sequence[os.PathLike | str] = (), color="#c8c8c8") -> list[Part]:
    """The robot's URDF visuals as parts in their links' frames.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    mesh_path : sequence of path-like
        Extra folders for ``package://`` and relative mesh names.
    color : colour
        For visuals with no material colour.

    Returns
    -------
    list of Part

    Raises
    ------
    kinematics.viz.visuals.MeshNotFoundError
        When a mesh file cannot be found (the message lists where it looked).
    """
    parts = []
    for v in robot.visuals:
        if v.link not in robot.tree:
            continue
        if v.kind == "mesh":
            assert v.filename is not None  # parse_visuals refuses a mesh without one
            try:
                found = resolve_mesh(v.filename, robot.source_dir, mesh_path)
            except MeshNotFoundError as exc:
                raise MeshNotFoundError(f"link {v.link!r}: {exc}; or draw without meshes: style='shapes'") from None
            pieces = load_mesh_parts(found, v.scale)
        else:
            pieces = [(_primitive(v), None)]
        for mesh, own in pieces:  # the URDF's material wins over the file's own colours
            col = v.rgba[:3] if v.rgba is not None else (own or color)
            parts.append(Part(v.link, mesh.transform(v.origin, inplace=False), col))
    return parts


def _segments(vec: np.ndarray) -> list[np.ndarray]:
    """Corners of an offset drawn as a staircase along z, then x, then y (a DH link: d, then a)."""
    pts, p = [np.zeros(3)], np.zeros(3)
    for i in (2, 0, 1):
        if abs(vec[i]) > 1e-9:
            p = p.copy()
            p[i] = vec[i]
            pts.append(p)
    return pts


def _edges(robot):
    """(parent, child, segment corners in the parent, in the child, joint anchor and axis in the parent)."""
    tree = robot.tree
    out = []
    for f in tree.names:
        if f == tree.root:
            continue
        p, P, j = tree.parent(f), tree.pose(f), tree.joint(f)
        if isinstance(j, Revolute):  # the joint turns the child about an axis through j.point
            anchor = P[:3, :3] @ j.point + P[:3, 3]
            out.append(
                (p, f, _segments(anchor), [j.point + s for s in _segments(-j.point)], anchor, P[:3, :3] @ j.axis)
            )
        else:
            axis = P[:3, :3] @ j.axis if isinstance(j, Prismatic) else None
            out.append((p, f, _segments(P[:3, 3]), [], P[:3, 3], axis))
    return out


def link_radius(robot) -> float:
    """The link radius :func:`skeleton_parts` uses: 8% of the longest straight link segment.

    Parameters
    ----------
    robot : Robot
        The model (built once).

    Returns
    -------
    float
    """
    longest = 0.0
    for _, _, a, b, _, _ in _edges(robot):
        for pts in (a, b):
            for u, w in zip(pts[:-1], pts[1:]):
                longest = max(longest, float(np.linalg.norm(w - u)))
    return max(0.08 * longest, 0.004) if longest else 0.02


def skeleton_parts(robot, color="#f0a030") -> list[Part]:
    """Cylinders along the links and a housing on each joint axis, in the frames they move with.

    The link radius is 8% of the longest link segment (about the proportions of a UR arm:
    34 mm for a UR5e's 425 mm upper arm); joint housings are 1.35 radii wide and 2.5 long;
    prismatic joints get a square block.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    color : colour
        Of the links.

    Returns
    -------
    list of Part
    """
    pv = pyvista_module()
    r = link_radius(robot)
    parts = []
    for parent, child, in_parent, in_child, anchor, axis in _edges(robot):
        for frame, pts in ((parent, in_parent), (child, in_child)):
            for u, w in zip(pts[:-1], pts[1:]):
                n = float(np.linalg.norm(w - u))
                if n > 1e-9:
                    cyl = pv.Cylinder(center=(u + w) / 2, direction=w - u, radius=r, height=n + r, resolution=24)
                    parts.append(Part(frame, cyl, color))
        if axis is None:
            continue
        if isinstance(robot.tree.joint(child), Revolute):
            housing = pv.Cylinder(center=anchor, direction=axis, radius=1.35 * r, height=2.5 * r, resolution=32)
        else:
            housing = pv.Cube(center=anchor, x_length=1.5 * r, y_length=1.5 * r, z_length=1.5 * r)
        parts.append(Part(parent, housing, JOINT_COLOR))
    base = pv.Cylinder(center=(0, 0, 0.5 * r), direction=(0, 0, 1), radius=1.6 * r, height=r, resolution=32)
    parts.append(Part(robot.base, base, "#505050"))
    return parts
