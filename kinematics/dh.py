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

from collections.abc import Sequence

import numpy as np

from frames import FrameTree, rot_x, rot_z, translation
from frames.transforms import rigid_inverse

from .errors import KinematicsError
from .joints import Revolute

__all__ = ["dh_matrix", "robot_from_dh"]


def dh_matrix(d, a, alpha, theta, modified: bool = False) -> np.ndarray:
    """The 4×4 of one DH row at joint angle ``theta`` (batched)."""
    if modified:
        return rot_x(alpha) @ translation([a, 0.0, 0.0]) @ rot_z(theta) @ translation([0.0, 0.0, d])
    return rot_z(theta) @ translation([0.0, 0.0, d]) @ translation([a, 0.0, 0.0]) @ rot_x(alpha)


def _row(r) -> tuple[float, float, float, float]:
    if isinstance(r, dict):
        return float(r.get("d", 0)), float(r.get("a", 0)), float(r.get("alpha", 0)), float(r.get("offset", 0))
    r = [float(x) for x in r]
    if len(r) not in (3, 4):
        raise KinematicsError(f"DH row {r} must be (d, a, alpha[, offset]) or a dict with those keys")
    return (r[0], r[1], r[2], r[3] if len(r) == 4 else 0.0)


def robot_from_dh(rows: Sequence, modified: bool = False, *, base: str = "base", link_names=None,
                  joint_names=None, tool: str | None = None, tool_pose=None, limits=None, name: str = "dh_robot",
                  tree: FrameTree | None = None):
    """Build a serial robot from DH rows ``(d, a, alpha, theta_offset)``.

    Frames are ``base``, then one frame per row (``link_names``, default
    ``link1..linkN``: DH frame i), then optionally ``tool`` at ``tool_pose`` in the last.
    """
    from .robot import Robot

    rows = [_row(r) for r in rows]
    n = len(rows)
    link_names = list(link_names or [f"link{i + 1}" for i in range(n)])
    joint_names = list(joint_names or [f"joint{i + 1}" for i in range(n)])
    if len(link_names) != n or len(joint_names) != n:
        raise KinematicsError(f"{n} DH rows need {n} link and joint names")
    lims = limits if limits is not None else [None] * n
    t = tree if tree is not None else FrameTree(base)
    parent = base
    for i, (d, a, alpha, off) in enumerate(rows):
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
        point = Xi[:3, 3]                               # a point of that axis (the parent origin)
        t.add_frame(link_names[i], parent, fixed, joint=Revolute(joint_names[i], axis, point, lims[i]))
        parent = link_names[i]
    tip = parent
    if tool is not None:
        t.add_frame(tool, parent, np.eye(4) if tool_pose is None else tool_pose)
        tip = tool
    return Robot(t, base, tip, joint_names, name=name)
