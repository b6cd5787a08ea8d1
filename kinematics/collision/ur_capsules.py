"""Capsule models of the catalog UR arms, sized from the DH table.

Each DH link ``i`` (frames ``link1`` … ``link6``) gets the capsule around the segment from the
previous frame's origin to its own: the base column (on ``base``, since the housing does not turn;
length d1 less a radius, so the capsule ends at the mounting plane), the upper arm
(``link2``, |a2|), the forearm (``link3``, |a3|) and the three wrist offsets (d4, d5, d6). Both
ends of each segment lie on the link's joint axes, so the segment is fixed in its link whatever q
is. ``link1`` also gets the shoulder housing, a capsule along joint 2's axis. Radii follow the
arm's size: the shoulder and elbow housings ``max(0.045, 0.11·|a2|)`` (UR5e: 47 mm), the wrists 0.75
of that. This is the kinematic skeleton thickened, not UR's outline: the upper arm's sideways
offset (in UR's ROS description, folded into d4 here) is not modelled, so give a margin when a
clearance matters (``in_collision(q, margin=...)``).
"""

from __future__ import annotations

import numpy as np

from frames.transforms import align_z, translation
from kinematics.collision.shapes import Capsule, Shape

__all__ = ["UR_ALLOWED", "robot_geometry", "ur_capsules", "ur_radii"]

# The base column and the upper arm meet at the shoulder by construction (UR's SRDF disables
# base_link against upper_arm_link for the same reason); joint-adjacent links are allowed anyway.
UR_ALLOWED = [("base", "link2")]


def ur_radii(robot) -> tuple[float, float]:
    """The (shoulder and elbow, wrist) capsule radii of a catalog arm.

    Parameters
    ----------
    robot : Robot
        The model (built once).

    Returns
    -------
    tuple[float, float]
    """
    a2 = abs(float(robot.dh[1][1]))  # the upper arm (row 2: d, a, alpha, offset)
    big = max(0.045, 0.11 * a2)
    return big, 0.75 * big


def ur_capsules(robot) -> list[tuple[str, np.ndarray, Shape]]:
    """``(frame, pose in the frame, Capsule)`` for each link of a catalog UR arm.

    Parameters
    ----------
    robot : Robot
        The model (built once).

    Returns
    -------
    list[tuple[str, ndarray, Shape]]
    """
    big, wrist = ur_radii(robot)
    names = ["base", "link1", "link2", "link3", "link4", "link5", "link6"]
    T0 = robot.fk_all(np.zeros(robot.dof), frames=names)
    out: list[tuple[str, np.ndarray, Shape]] = []
    for k in range(1, 7):
        prev, this = T0[names[k - 1]], T0[names[k]]
        a = (np.linalg.inv(this) @ prev[:, 3])[:3]  # the previous origin, in this link's frame
        length = float(np.linalg.norm(a))
        if length < 1e-9:
            continue
        u = a / length
        if k == 1:  # the base column ends a radius above the mounting plane (at a), so it never dips below it
            length -= big
        pose = translation(0.5 * length * u) @ align_z(u).T  # align_z turns u onto z; its transpose back
        if k == 1:  # the base housing does not turn: it is the base's (its pose in base == in link1 at q = 0)
            out.append(("base", np.linalg.inv(T0["base"]) @ this @ pose, Capsule(big, length)))
            continue
        out.append((names[k], pose, Capsule(big if k <= 3 else wrist, length)))
    # the shoulder housing: along joint 2's axis (link1's z), centred on it
    out.append(("link1", np.eye(4), Capsule(big, 2.0 * big)))
    return out


def robot_geometry(robot) -> tuple[list[tuple[str, np.ndarray, Shape]], list[tuple[str, str]]]:
    """A robot's own collision shapes and the pairs of them allowed to touch: the capsules of a
    catalog UR arm (``Scene.add_robot(geometry="auto")``); none for other robots (a URDF's
    collision elements come through ``Scene.from_urdf``).

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    tuple[list, list]
        ``(frame, pose, shape)`` triples and ``(frame, frame)`` pairs.
    """
    if getattr(robot, "dh", None) is not None and getattr(robot, "model_name", None):
        return ur_capsules(robot), UR_ALLOWED
    return [], []
