"""Denavit–Hartenberg rows as frame-tree edges.

A standard DH row ``(d, a, α, θ_offset)`` is ``Rz(θ)·Tz(d)·Tx(a)·Rx(α)``; a
modified (Craig) row is ``Rx(α)·Tx(a)·Rz(θ)·Tz(d)``. Either is exactly a fixed
pose plus a revolute joint about an arbitrary axis through a point (seed 7.2.3):
standard — the joint turns about the parent's z through its origin, then the
fixed ``Rz(offset)·Tz(d)·Tx(a)·Rx(α)`` follows. Written as an edge into the
child, the joint sits in the child frame: about the axis ``z_parent`` expressed
in child coordinates, through the parent origin expressed there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from frames import FrameTree, rot_x, rot_z, translation
from frames.checks import as_float_array
from frames.transforms import rigid_inverse
from kinematics.description import RobotDescription
from kinematics.errors import KinematicsError
from kinematics.joints import Revolute

__all__ = ["dh_matrix", "dh_description", "dh_row", "DH_KEYS"]

DH_KEYS = ("d", "a", "alpha", "offset")


def dh_matrix(d, a, alpha, theta, modified: bool = False) -> np.ndarray:
    """The 4×4 of one DH row at joint angle ``theta`` (batched).

    Parameters
    ----------
    d, a, alpha, theta : float or array_like
        The row's offset along z, length along x (m), twist and joint angle (rad); broadcast together.
    modified : bool
        Craig's convention instead of the standard one.

    Returns
    -------
    ndarray, shape (..., 4, 4)
    """
    if modified:
        return rot_x(alpha) @ translation([a, 0.0, 0.0]) @ rot_z(theta) @ translation([0.0, 0.0, d])
    return rot_z(theta) @ translation([0.0, 0.0, d]) @ translation([a, 0.0, 0.0]) @ rot_x(alpha)


def dh_row(r: Any, i: int = 0) -> tuple[float, float, float, float]:
    """One row ``(d, a, alpha, offset)`` from a sequence of 3–4 numbers or a mapping with those keys.

    Parameters
    ----------
    r : sequence of 3-4 numbers, or mapping
        ``(d, a, alpha[, offset])`` or ``{"d": .., "a": .., "alpha": .., "offset": ..}``.
    i : int
        The row's number, for messages.

    Returns
    -------
    tuple of 4 floats
    """
    what = f"DH row {i}"
    if isinstance(r, Mapping):
        unknown = [k for k in r if k not in DH_KEYS]
        if unknown:
            raise KinematicsError(f"{what}: unknown keys {unknown}; a row has {list(DH_KEYS)}")
        vals = as_float_array([r.get(k, 0.0) for k in DH_KEYS], what, KinematicsError)
    else:
        if isinstance(r, (str, bytes)):
            raise KinematicsError(f"{what}: {r!r} is text, expected (d, a, alpha[, offset]) numbers")
        vals = as_float_array(r, what, KinematicsError)
        if vals.shape not in ((3,), (4,)):
            raise KinematicsError(f"{what}: {r!r} must be (d, a, alpha[, offset]) or a mapping with keys {DH_KEYS}")
        vals = np.append(vals, 0.0) if len(vals) == 3 else vals
    if not np.all(np.isfinite(vals)):
        raise KinematicsError(f"{what}: {r!r} contains NaN or infinity")
    d, a, al, off = (float(x) for x in vals)
    return d, a, al, off


def dh_description(
    rows: Sequence | np.ndarray,
    modified: bool = False,
    *,
    base: str = "base",
    link_names=None,
    joint_names=None,
    tool: str | None = None,
    tool_pose=None,
    limits=None,
    name: str = "dh_robot",
    tree: FrameTree | None = None,
) -> RobotDescription:
    """A serial robot from DH rows ``(d, a, alpha, theta_offset)``.

    Frames are ``base``, then one frame per row (``link_names``, default
    ``link1..linkN``: DH frame i), then optionally ``tool`` at ``tool_pose`` in the last.
    ``limits``: one ``(lower, upper)`` or ``None`` per row. With ``tree`` the frames
    are added to that tree (which must hold ``base``).

    Parameters
    ----------
    rows : sequence of rows
        Each ``(d, a, alpha[, theta_offset])`` or a mapping with those keys (m, rad).
    modified : bool
        Craig's (modified) convention instead of the standard one.
    base, tool : str
        Frame names; ``tool`` (optional) is added at ``tool_pose`` (4×4) in the last link.
    link_names, joint_names : sequence of str, optional
    limits : sequence of (lower, upper) or None, optional
        One per row.
    name : str
    tree : FrameTree, optional
        Add the frames to this tree (it must hold ``base``).

    Returns
    -------
    RobotDescription
    """
    if isinstance(rows, (str, bytes)) or not isinstance(rows, (Sequence, np.ndarray)):
        raise KinematicsError(f"DH rows must be a sequence of rows, got {type(rows).__name__}")
    parsed = [dh_row(r, i) for i, r in enumerate(rows)]
    n = len(parsed)
    link_names = list(link_names or [f"link{i + 1}" for i in range(n)])
    joint_names = list(joint_names or [f"joint{i + 1}" for i in range(n)])
    if len(link_names) != n or len(joint_names) != n:
        raise KinematicsError(
            f"{n} DH rows need {n} link and joint names, got {len(link_names)} and {len(joint_names)}"
        )
    lims = list(limits) if limits is not None else [None] * n
    if len(lims) != n:
        raise KinematicsError(f"{n} DH rows need {n} limits (one (lower, upper) or None each), got {len(lims)}")
    t = tree if tree is not None else FrameTree(base)
    parent = base
    for i, (d, a, alpha, off) in enumerate(parsed):
        if modified:
            # Rx(α)·Tx(a) fixed, then the joint about the new z through the origin, then Rz(off)·Tz(d).
            fixed = rot_x(alpha) @ translation([a, 0, 0]) @ rot_z(off) @ translation([0, 0, d])
            # Edge = Rx Tx · Rz(q) · Rz(off) Tz(d) = fixed · [X⁻¹ Rz(q) X] with X = Rz(off) Tz(d)
            X = rot_z(off) @ translation([0, 0, d])
        else:
            fixed = rot_z(off) @ translation([0, 0, d]) @ translation([a, 0, 0]) @ rot_x(alpha)
            # Edge = Rz(q) · fixed = fixed · [fixed⁻¹ Rz(q) fixed]
            X = fixed
        Xi = rigid_inverse(X)
        axis = Xi[:3, :3] @ np.array([0.0, 0.0, 1.0])  # parent's joint axis seen from the child
        point = Xi[:3, 3]  # a point of that axis (the parent origin)
        t.add_frame(link_names[i], parent, fixed, joint=Revolute(joint_names[i], axis, point, lims[i]))
        parent = link_names[i]
    tip = parent
    if tool is not None:
        t.add_frame(tool, parent, np.eye(4) if tool_pose is None else tool_pose)
        tip = tool
    return RobotDescription(t, base, tip, joint_names, name)
