"""A robot with some joints held at fixed values: the same FK, fewer joints (``robot.lock``)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from frames import FrameTree
from kinematics.errors import KinematicsError

__all__ = ["lock_joints"]


def lock_joints(robot, values: Mapping[str, float]):
    """``robot`` with the joints named in ``values`` fixed there (mimics of them too).

    Each locked edge becomes the fixed pose ``pose @ joint.transform(value)``; the result is a
    plain :class:`~kinematics.robot.Robot` (a catalog arm's DH facts no longer describe it) whose
    joint order is the original one without the locked joints, with the same base, tool, visuals.

    Raises
    ------
    KinematicsError
        For a name that is not a joint of the robot or a value that is not a finite number.
    """
    from kinematics.robot import Robot

    if not isinstance(values, Mapping):
        raise KinematicsError(f"robot {robot.name!r}: lock takes a mapping joint name -> value, got {values!r}")
    held: dict[str, float] = {}
    for name, v in values.items():
        if name not in robot.joint_names:
            raise KinematicsError(f"robot {robot.name!r}: no joint {name!r} to lock; joints: {robot.joint_names}")
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if not math.isfinite(x) or isinstance(v, bool):
            raise KinematicsError(f"robot {robot.name!r}: lock value of {name!r} must be a finite number, got {v!r}")
        held[name] = x
    src = robot.tree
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
    out = Robot(tree, robot.base, robot.tool, [n for n in robot.joint_names if n not in held], robot.name)
    out.visuals, out.source_dir = list(getattr(robot, "visuals", [])), getattr(robot, "source_dir", None)
    return out
