"""Collision shapes: boxes, spheres, cylinders, capsules, half-spaces and meshes.

Every shape is centred at the origin of the frame (and pose) it is attached to; cylinders and
capsules lie along that frame's z axis. Sizes are checked when a shape is made: a non-positive or
non-finite size is a :class:`CollisionError` naming the shape and the value.

Primitives (sphere, capsule, box, half-space) are answered by the compiled core, exactly; a
cylinder or a mesh goes through coal (``pip install "framekin[collision]"``).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from frames.checks import check_input_file, mesh_limit, mesh_read_error
from kinematics.collision.primitives import BOX, CAPSULE, HALFSPACE, SPHERE
from kinematics.errors import KinematicsError

__all__ = ["Box", "Capsule", "CollisionError", "Cylinder", "HalfSpace", "Mesh", "Shape", "Sphere", "shape_from_dict"]

EXTERNAL = -1  # answered through coal


class CollisionError(KinematicsError, ValueError):
    """A scene, shape or query that cannot be answered; the message names the item."""


def _size(value: Any, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CollisionError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise CollisionError(f"{what} must be a positive finite length in metres, got {value!r}")
    return v


class Shape:
    """Base of the shapes: ``kind`` (the core's code), ``params`` (3 numbers), ``bound`` (radius)."""

    kind: int = EXTERNAL

    @property
    def params(self) -> np.ndarray:
        return np.zeros(3)

    @property
    def bound(self) -> float:
        """The radius of a sphere about the centre that holds the shape."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError


@dataclass(frozen=True)
class Sphere(Shape):
    """A ball of ``radius`` about the frame's origin.

    Attributes
    ----------
    radius : float
    """

    radius: float
    kind = SPHERE

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _size(self.radius, "Sphere radius"))

    @property
    def params(self) -> np.ndarray:
        return np.array([self.radius, 0.0, 0.0])

    @property
    def bound(self) -> float:
        return self.radius

    def to_dict(self) -> dict[str, Any]:
        return {"type": "sphere", "radius": self.radius}


@dataclass(frozen=True)
class Capsule(Shape):
    """The points within ``radius`` of the segment of ``length`` along z, centred (length 0: a sphere).

    Attributes
    ----------
    radius, length : float
    """

    radius: float
    length: float
    kind = CAPSULE

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _size(self.radius, "Capsule radius"))
        if self.length != 0:
            object.__setattr__(self, "length", _size(self.length, "Capsule length"))

    @property
    def params(self) -> np.ndarray:
        return np.array([self.radius, 0.5 * self.length, 0.0])

    @property
    def bound(self) -> float:
        return self.radius + 0.5 * self.length

    def to_dict(self) -> dict[str, Any]:
        return {"type": "capsule", "radius": self.radius, "length": self.length}


@dataclass(frozen=True)
class Box(Shape):
    """A box of edge lengths ``size = (x, y, z)``, centred.

    Attributes
    ----------
    size : tuple[float, float, float]
    """

    size: tuple[float, float, float]
    kind = BOX

    def __post_init__(self) -> None:
        s = tuple(np.ravel(np.asarray(self.size, dtype=object)).tolist())
        if len(s) != 3:
            raise CollisionError(f"Box size must be three edge lengths (x, y, z), got {self.size!r}")
        object.__setattr__(self, "size", tuple(_size(v, f"Box size[{i}]") for i, v in enumerate(s)))

    @property
    def params(self) -> np.ndarray:
        return 0.5 * np.array(self.size)

    @property
    def bound(self) -> float:
        return float(np.linalg.norm(self.params))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "box", "size": list(self.size)}


@dataclass(frozen=True)
class HalfSpace(Shape):
    """The solid below the frame's xy plane (``z ≤ 0``): a floor, a wall. Only for obstacles."""

    kind = HALFSPACE

    @property
    def bound(self) -> float:
        return math.inf

    def to_dict(self) -> dict[str, Any]:
        return {"type": "halfspace"}


@dataclass(frozen=True)
class Cylinder(Shape):
    """A cylinder of ``radius`` and ``length`` along z, centred (answered through coal).

    Attributes
    ----------
    radius, length : float
    """

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _size(self.radius, "Cylinder radius"))
        object.__setattr__(self, "length", _size(self.length, "Cylinder length"))

    @property
    def bound(self) -> float:
        return math.hypot(self.radius, 0.5 * self.length)

    def to_dict(self) -> dict[str, Any]:
        return {"type": "cylinder", "radius": self.radius, "length": self.length}


@dataclass(frozen=True)
class Mesh(Shape):
    """A triangle mesh read from ``path`` (STL, OBJ, DAE, ... through trimesh), scaled.

    ``scale`` is one number or three. ``convex=True`` uses the mesh's convex hull. The file is
    read when the shape is made: a file that cannot be read is a :class:`CollisionError`.

    Attributes
    ----------
    path : str
    scale : Any
    convex : bool
    vertices, faces : Any
    """

    path: str
    scale: Any = 1.0
    convex: bool = False
    vertices: Any = field(default=None, repr=False, compare=False)
    faces: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        sc = np.broadcast_to(np.asarray(self.scale, dtype=float), (3,))
        if not np.all(np.isfinite(sc)) or np.any(sc == 0):
            raise CollisionError(f"Mesh {self.path!r}: scale must be finite and non-zero, got {self.scale!r}")
        if self.vertices is None:
            v, f = _read_mesh(self.path)
            object.__setattr__(self, "vertices", v * sc)
            object.__setattr__(self, "faces", f)
        if self.convex and not spans_volume(self.vertices):
            raise CollisionError(
                f"Mesh {self.path!r}: convex=True, but its {len(self.vertices)} vertices lie in one plane or on one"
                " line: they have no convex hull with a volume (use convex=False, or a Box)"
            )

    @property
    def bound(self) -> float:
        return float(np.sqrt((self.vertices**2).sum(1).max())) if len(self.vertices) else 0.0

    def to_dict(self) -> dict[str, Any]:
        sc = self.scale if np.ndim(self.scale) == 0 else list(np.asarray(self.scale, dtype=float))
        return {"type": "mesh", "path": str(self.path), "scale": sc, "convex": self.convex}


def spans_volume(vertices) -> bool:
    """Whether points ``(m, 3)`` span a volume: at least four, not all in one plane or on one line
    (the thinnest direction at least 1e-6 of the widest). qhull needs that for a 3D hull.

    Parameters
    ----------
    vertices : array_like, shape (m, 3)

    Returns
    -------
    bool
    """
    v = np.asarray(vertices, dtype=float)
    if len(v) < 4:
        return False
    spread = np.linalg.svd(v - v.mean(0), compute_uv=False)
    return bool(spread[-1] > 1e-6 * spread[0])


def _read_mesh(path: str) -> tuple[np.ndarray, np.ndarray]:
    p = pathlib.Path(path)
    if not p.is_file():
        raise CollisionError(f"mesh {str(path)!r}: no such file")
    check_input_file(p, CollisionError, "mesh", mesh_limit())
    try:
        import trimesh
    except ImportError:
        raise CollisionError(f'reading mesh {str(path)!r} needs trimesh: pip install "framekin[collision]"') from None
    try:
        m: Any = trimesh.load(str(p), force="mesh")
        v, f = np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)
    except Exception as e:  # noqa: BLE001 - trimesh raises many kinds for a bad file
        raise CollisionError(f"mesh {str(path)!r} cannot be read: {mesh_read_error(str(p), e)}") from None
    if len(v) == 0 or len(f) == 0 or not np.all(np.isfinite(v)):
        raise CollisionError(f"mesh {str(path)!r} has no triangles (or non-finite vertices)")
    return v, f


def shape_from_dict(d: dict[str, Any]) -> Shape:
    """A shape from its :meth:`Shape.to_dict` form.

    Parameters
    ----------
    d : dict[str, Any]

    Returns
    -------
    Shape
    """
    kind = d.get("type")
    try:
        if kind == "sphere":
            return Sphere(d["radius"])
        if kind == "capsule":
            return Capsule(d["radius"], d["length"])
        if kind == "box":
            return Box(tuple(d["size"]))
        if kind == "cylinder":
            return Cylinder(d["radius"], d["length"])
        if kind == "halfspace":
            return HalfSpace()
        if kind == "mesh":
            return Mesh(d["path"], d.get("scale", 1.0), bool(d.get("convex", False)))
    except KeyError as e:
        raise CollisionError(f"shape {d!r}: missing {e.args[0]!r}") from None
    raise CollisionError(f"unknown shape type {kind!r} (sphere, capsule, box, cylinder, halfspace, mesh)")
