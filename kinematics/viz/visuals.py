"""What a URDF's ``<visual>`` elements say a link looks like, and where its mesh files are.

Plain data, no pyvista: :func:`parse_visuals` reads every link's visuals (box, cylinder,
sphere or mesh; origin; material colour, named in the link or at the top of the file), and
:func:`resolve_mesh` turns a ``package://``, ``file://`` or relative file name into a path.
Drawing them is :mod:`kinematics.viz.shapes`' job.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frames.rotations import rpy_to_matrix
from kinematics.errors import KinematicsError, URDFError

__all__ = ["Visual", "parse_visuals", "resolve_mesh", "MeshNotFoundError"]


class MeshNotFoundError(KinematicsError, FileNotFoundError):
    """A visual's mesh file is in none of the places searched; the message lists them."""


@dataclass
class Visual:
    """One ``<visual>`` of a link, in the link's frame.

    Attributes
    ----------
    link : str
    origin : ndarray, shape (4, 4)
        The geometry's pose in the link frame.
    kind : str
        ``"box"``, ``"cylinder"`` (axis along z, centred), ``"sphere"`` or ``"mesh"``.
    size : tuple of float
        box: (x, y, z) edge lengths; cylinder: (radius, length); sphere: (radius,); mesh: ().
    filename : str or None
        A mesh's file name as written in the URDF.
    scale : tuple of float
        A mesh's scale per axis.
    rgba : tuple of float or None
        The material colour (0..1), if the URDF gives one.

    Attributes
    ----------
    link : str
    origin : ndarray
    kind : str
    size : tuple[float, ...]
    filename : str, optional
    scale : tuple[float, float, float]
    rgba : tuple[float, float, float, float], optional
    material : str, optional
    """

    link: str
    origin: np.ndarray
    kind: str
    size: tuple[float, ...] = ()
    filename: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    rgba: tuple[float, float, float, float] | None = None
    material: str | None = field(default=None, repr=False)


def _floats(text: str | None, n: int, what: str, default: tuple | None = None) -> tuple[float, ...]:
    if text is None:
        if default is None:
            raise URDFError(f"{what}: missing")
        return default
    try:
        v = tuple(float(x) for x in text.split())
    except ValueError:
        raise URDFError(f"{what}: {text!r} is not {n} numbers") from None
    if len(v) != n or not all(map(math.isfinite, v)):
        raise URDFError(f"{what}: {text!r} must be {n} finite numbers")
    return v


def _rgba(material: ET.Element | None, what: str) -> tuple[float, float, float, float] | None:
    if material is None:
        return None
    color = material.find("color")
    if color is None:
        return None
    v = _floats(color.get("rgba"), 4, f"{what} <color rgba>")
    if not all(0.0 <= c <= 1.0 for c in v):
        raise URDFError(f"{what} <color rgba>: {v} must lie in 0..1")
    return v  # type: ignore[return-value]


def parse_visuals(root: ET.Element, element: str = "visual") -> list[Visual]:
    """Every link's ``<visual>`` elements (or ``<collision>`` ones), in file order.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        The ``<robot>`` element (see :func:`kinematics.io.urdf.parse_xml`).
    element : str
        ``"visual"``, or ``"collision"`` for the collision geometry (same form, no material).

    Returns
    -------
    list of Visual

    Raises
    ------
    URDFError
        For a malformed origin, geometry or colour, naming the link.
    """
    named = {}  # top-level materials: <material name="grey"><color rgba=.../></material>
    for m in root.findall("material"):
        if m.get("name"):
            named[m.get("name")] = _rgba(m, f"<material {m.get('name')!r}>")
    out: list[Visual] = []
    for link in root.findall("link"):
        name = link.get("name", "")
        for v in link.findall(element):
            what = f"link {name!r} <{element}>"
            o = v.find("origin")
            T = np.eye(4)
            if o is not None:
                T[:3, :3] = rpy_to_matrix(np.array(_floats(o.get("rpy"), 3, f"{what} origin rpy", (0.0, 0.0, 0.0))))
                T[:3, 3] = _floats(o.get("xyz"), 3, f"{what} origin xyz", (0.0, 0.0, 0.0))
            g = v.find("geometry")
            shape = next((c for c in g if isinstance(c.tag, str)), None) if g is not None else None  # not comments
            if shape is None:
                raise URDFError(f"{what} has no <geometry> shape (box, cylinder, sphere or mesh)")
            mat = v.find("material")
            rgba = _rgba(mat, what)
            mname = mat.get("name") if mat is not None else None
            if rgba is None and mname:
                rgba = named.get(mname)
            vis = Visual(name, T, shape.tag, rgba=rgba, material=mname)
            if shape.tag == "box":
                vis.size = _floats(shape.get("size"), 3, f"{what} box size")
            elif shape.tag == "cylinder":
                vis.size = (
                    _floats(shape.get("radius"), 1, f"{what} cylinder radius")[0],
                    _floats(shape.get("length"), 1, f"{what} cylinder length")[0],
                )
            elif shape.tag == "sphere":
                vis.size = _floats(shape.get("radius"), 1, f"{what} sphere radius")
            elif shape.tag == "mesh":
                vis.filename = shape.get("filename")
                if not vis.filename:
                    raise URDFError(f"{what} <mesh> has no filename")
                words = (shape.get("scale") or "1 1 1").split()
                words = words * 3 if len(words) == 1 else words  # one number: the same on every axis
                vis.scale = _floats(" ".join(words), 3, f"{what} mesh scale")  # type: ignore[assignment]
            else:
                raise URDFError(f"{what}: unknown geometry <{shape.tag}>; expected box, cylinder, sphere or mesh")
            out.append(vis)
    return out


def _package_roots(package: str, start: Path | None, search_path: Sequence[os.PathLike | str]) -> list[Path]:
    """Folders that may be ``package://package``, most specific first."""
    cands: list[Path] = []
    for d in search_path:  # a user folder: the package itself or a folder holding it
        d = Path(d)
        cands += [d, d / package] if d.name == package else [d / package, d]
    if start is not None:  # the URDF's own folder and its ancestors (…/package/urdf/robot.urdf)
        for a in [start, *start.parents]:
            if a.name == package:
                cands.append(a)
            cands.append(a / package)
    for var in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"):
        for d in filter(None, os.environ.get(var, "").split(os.pathsep)):
            cands += [Path(d) / package, Path(d) / "share" / package]
    return cands


def resolve_mesh(
    filename: str, urdf_dir: os.PathLike | str | None = None, search_path: Sequence[os.PathLike | str] = ()
) -> Path:
    """The file a URDF mesh name refers to.

    ``package://pkg/rest`` is looked up in ``search_path`` (folders that are, or hold,
    ``pkg``), then in the URDF's folder and its ancestors, then in ``ROS_PACKAGE_PATH`` /
    ``AMENT_PREFIX_PATH``. ``file://`` and absolute names are taken as they are; other names
    are relative to the URDF's folder, then to each ``search_path`` folder.

    Parameters
    ----------
    filename : str
    urdf_dir : path-like, optional
    search_path : sequence of path-like

    Returns
    -------
    pathlib.Path

    Raises
    ------
    MeshNotFoundError
        Naming the file and every folder searched.
    """
    start = Path(urdf_dir).resolve() if urdf_dir is not None else None
    tried: list[Path] = []
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        tried = [root / rest for root in _package_roots(package, start, search_path)]
    elif filename.startswith("file://"):
        tried = [Path(filename[len("file://") :])]
    elif os.path.isabs(filename):
        tried = [Path(filename)]
    else:
        tried = [d / filename for d in ([start] if start else []) + [Path(p) for p in search_path]]
    for p in tried:
        if p.is_file():
            return p
    seen = list(dict.fromkeys(str(p) for p in tried))
    where = f"looked in {seen[:8]}{' ...' if len(seen) > 8 else ''}" if seen else "no folder to look in"
    hint = "" if start is not None else " (the URDF was given as text, so it has no folder of its own)"
    raise MeshNotFoundError(
        f"mesh {filename!r} not found; {where}{hint}. Pass its folder: mesh_path=[...] (or set ROS_PACKAGE_PATH)"
    )
