"""Joints on the edges of a frame tree: revolute (about any line), prismatic, fixed, mimic.

A revolute joint turns by the seed's simple algorithm (7.2.3): about the line
through ``point`` along unit ``axis``, ``R(θ) = T(P)·M(θ)·T(−P)`` with
``M = Â + cosθ(I − Â) + sinθ·A*`` (the chapter's ``T·Mᵀ·T⁻¹`` in row form).
``transform(q)`` is batched: ``q`` of shape ``(...)`` gives ``(..., 4, 4)``.
A joint with ``mimic=(source, multiplier, offset)`` takes the value
``multiplier·q[source] + offset`` and adds no degree of freedom.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from frames.checks import as_array, as_float_array
from frames.errors import InvalidTransformError
from frames.transforms import skew
from frames.tree_io import register_joint_type
from kinematics.errors import KinematicsError

__all__ = ["Joint", "Revolute", "Prismatic", "Fixed", "joint_from_dict", "JOINT_TYPES", "register"]


def _limits(limits: Any, name: str) -> tuple[float, float] | None:
    if limits is None:
        return None
    if type(limits) is tuple and len(limits) == 2 and all(type(x) is float for x in limits):
        lo, hi = limits  # plain floats (what parsers hand over): no numpy round trip
        if lo <= hi:
            return lo, hi
    a = as_float_array(limits, f"joint {name!r} limits", KinematicsError)
    if a.shape != (2,) or np.isnan(a).any() or a[0] > a[1]:
        raise KinematicsError(f"joint {name!r}: limits {limits!r} must be (lower, upper) with lower <= upper")
    return float(a[0]), float(a[1])


def _mimic(mimic: Any, name: str) -> tuple[str, float, float] | None:
    if mimic is None:
        return None
    if isinstance(mimic, (str, bytes)) or len(mimic) != 3:
        raise KinematicsError(f"joint {name!r}: mimic must be (source, multiplier, offset), got {mimic!r}")
    src = mimic[0]
    if not isinstance(src, str) or not src or src == name:
        raise KinematicsError(f"joint {name!r}: mimic source must be the name of another joint, got {src!r}")
    mo = as_float_array(mimic[1:], f"joint {name!r} mimic multiplier and offset", KinematicsError)
    if not np.isfinite(mo).all():
        raise KinematicsError(f"joint {name!r}: mimic multiplier and offset must be finite, got {mimic[1:]!r}")
    return src, float(mo[0]), float(mo[1])


def _vector(v: Any, what: str) -> np.ndarray:
    """One finite 3-vector (plain floats first: a URDF with 100,000 joints builds 100,000 of these)."""
    if (
        isinstance(v, (tuple, list))
        and len(v) == 3
        and all((type(x) is float or type(x) is int) and math.isfinite(x) for x in v)
    ):
        return np.array(v, dtype=np.float64)
    a = as_array(v, (3,), what)
    if a.shape != (3,):
        raise KinematicsError(f"{what}: expected one 3-vector, got shape {a.shape}")
    return a.copy()


def _unit_vector(v: Any, what: str) -> np.ndarray:
    if type(v) is tuple and len(v) == 3 and all(type(x) is float and math.isfinite(x) for x in v):
        x, y, z = v
    else:
        x, y, z = _vector(v, what).tolist()
    m = max(abs(x), abs(y), abs(z))
    if m == 0.0:
        raise InvalidTransformError(f"{what}: zero-length vector [{x}, {y}, {z}], expected a direction")
    x, y, z = x / m, y / m, z / m  # scaled first, so the norm neither overflows nor underflows
    n = math.sqrt(x * x + y * y + z * z)
    return np.array([x / n, y / n, z / n])


class Joint:
    """Common base: a name, optional limits ``(lower, upper)`` and optional mimic.

    Parameters
    ----------
    name : str
        A name.
    limits, mimic : object, optional
    """

    kind = "joint"
    dof = 1

    def __init__(self, name: str, limits=None, mimic=None) -> None:
        if not isinstance(name, str) or not name:
            raise KinematicsError(f"joint name must be a non-empty string, got {name!r}")
        self.name = name
        self.limits = _limits(limits, name)
        self.mimic = _mimic(mimic, name)

    def transform(self, q) -> np.ndarray:  # pragma: no cover - abstract
        """The edge's motion ``(..., 4, 4)`` at joint values ``q (...)`` (batched).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """Plain data for tree files: ``type`` (registered), ``name``, limits, mimic, geometry."""
        d: dict[str, Any] = {"type": self.kind, "name": self.name}
        if self.limits is not None:
            d["limits"] = list(self.limits)
        if self.mimic is not None:
            d["mimic"] = list(self.mimic)
        return d

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class Revolute(Joint):
    """Rotation about the line through ``point`` along ``axis`` (normalized).

    Without ``limits`` the joint is continuous.

    Parameters
    ----------
    name : str
        A name.
    axis : object
    point : array_like, shape (3,), optional
    limits, mimic : object, optional
    """

    kind = "revolute"

    def __init__(self, name: str, axis, point=(0.0, 0.0, 0.0), limits=None, mimic=None) -> None:
        super().__init__(name, limits, mimic)
        self.axis = _unit_vector(axis, f"joint {name!r} axis")
        self.point = _vector(point, f"joint {name!r} point")
        self._terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _rodrigues_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Â, I − Â and A* of 7.2.3, made on first use (building a 100,000-joint URDF needs none of them)
        if self._terms is None:
            a = self.axis
            hat = np.outer(a, a)
            self._terms = (hat, np.eye(3) - hat, skew(a))
        return self._terms

    def transform(self, q) -> np.ndarray:
        """``T(P)·M(q)·T(−P)`` with 7.2.3's ``M = Â + cos q (I − Â) + sin q·A*``, shape ``(..., 4, 4)``.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        hat, rest, star = self._rodrigues_terms()
        q = np.asarray(q, dtype=np.float64)
        c = np.cos(q)[..., None, None]
        s = np.sin(q)[..., None, None]
        M = hat + c * rest + s * star
        T = np.zeros(q.shape + (4, 4))
        T[..., :3, :3] = M
        T[..., :3, 3] = self.point - M @ self.point
        T[..., 3, 3] = 1.0
        return T

    def to_dict(self) -> dict[str, Any]:
        """As :meth:`Joint.to_dict`, with ``axis`` and ``point``."""
        d = super().to_dict()
        d["axis"] = self.axis.tolist()
        d["point"] = self.point.tolist()
        return d


class Prismatic(Joint):
    """Translation by ``q`` along the unit ``axis``.

    Parameters
    ----------
    name : str
        A name.
    axis : object
    limits, mimic : object, optional
    """

    kind = "prismatic"

    def __init__(self, name: str, axis, limits=None, mimic=None) -> None:
        super().__init__(name, limits, mimic)
        self.axis = _unit_vector(axis, f"joint {name!r} axis")

    def transform(self, q) -> np.ndarray:
        """Translation ``T(q·axis)`` (seed 7.2.1 (1)), shape ``(..., 4, 4)``.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        q = np.asarray(q, dtype=np.float64)
        T = np.zeros(q.shape + (4, 4))
        T[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
        T[..., :3, 3] = q[..., None] * self.axis
        return T

    def to_dict(self) -> dict[str, Any]:
        """As :meth:`Joint.to_dict`, with ``axis``."""
        d = super().to_dict()
        d["axis"] = self.axis.tolist()
        return d


class Fixed(Joint):
    """A joint that does not move (URDF ``fixed``): the identity, no degree of freedom.

    Parameters
    ----------
    name : str, optional
        A name.
    """

    kind = "fixed"
    dof = 0

    def __init__(self, name: str = "fixed") -> None:
        super().__init__(name)

    def transform(self, q=0.0) -> np.ndarray:
        """Identities of shape ``q.shape + (4, 4)``.

        Parameters
        ----------
        q : float, optional
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        q = np.asarray(q, dtype=np.float64)
        T = np.zeros(q.shape + (4, 4))
        T[..., [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
        return T


def joint_from_dict(d: Mapping) -> Joint:
    """Rebuild a joint from :meth:`Joint.to_dict` output.

    Parameters
    ----------
    d : mapping
        ``{"type": "revolute", "name": ..., "axis": ..., ...}``.

    Returns
    -------
    Joint
    """
    kind = d.get("type")
    cls = JOINT_TYPES.get(kind)  # type: ignore[arg-type]
    if cls is None:
        raise KinematicsError(f"unknown joint type {kind!r}; known: {sorted(JOINT_TYPES)}")
    unknown = set(d) - {"type", "module", "name", "axis", "point", "limits", "mimic"}
    if unknown:
        raise KinematicsError(f"{kind} joint: unknown keys {sorted(unknown)}")
    if cls is Fixed:
        return Fixed(d["name"])
    if cls is Prismatic:
        return Prismatic(d["name"], d["axis"], d.get("limits"), d.get("mimic"))
    return Revolute(d["name"], d["axis"], d.get("point", (0, 0, 0)), d.get("limits"), d.get("mimic"))


JOINT_TYPES: dict[str, type[Joint]] = {"revolute": Revolute, "prismatic": Prismatic, "fixed": Fixed}


def register() -> None:
    """Register these joint types with frames' tree loader (also the ``framekin.joint_types`` entry point)."""
    for kind in JOINT_TYPES:
        register_joint_type(kind, joint_from_dict)


register()
