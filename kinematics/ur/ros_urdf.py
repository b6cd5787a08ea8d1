"""URDF text for a catalog UR arm in the structure of UR's ROS description.

The joint origins follow ``ur_description``'s ``ur_macro.xacro`` built from the
DH table (base_link → base_link_inertia turned by π, shoulder at d1, upper arm
turned π/2 about x, forearm at a2, wrist 1 at (a3, 0, d4), wrist 2 at
(0, −d5, 0) turned π/2, wrist 3 at (0, d6, 0) turned (π/2, π, π), then
flange and tool0). Use it to load the same arm into pinocchio, roboticstoolbox
or pytransform3d, or into :meth:`kinematics.Robot.from_urdf`.
"""

from __future__ import annotations

from math import pi

from kinematics.ur.catalog import DH_TABLES, _key

__all__ = ["ros_urdf"]


def ros_urdf(name: str) -> str:
    """URDF of UR model ``name`` with ROS link and joint names.

    Parameters
    ----------
    name : str
        A catalog model.

    Returns
    -------
    str
    """
    key = _key(name)
    d1, a2, a3, d4, d5, d6 = DH_TABLES[key]
    links = [
        "base_link",
        "base_link_inertia",
        "shoulder_link",
        "upper_arm_link",
        "forearm_link",
        "wrist_1_link",
        "wrist_2_link",
        "wrist_3_link",
        "flange",
        "tool0",
        "base",
    ]
    # (name, type, parent, child, xyz, rpy, lower/upper)
    joints = [
        ("base_link-base_link_inertia", "fixed", "base_link", "base_link_inertia", (0, 0, 0), (0, 0, pi), None),
        ("base_link-base_fixed_joint", "fixed", "base_link", "base", (0, 0, 0), (0, 0, pi), None),
        ("shoulder_pan_joint", "revolute", "base_link_inertia", "shoulder_link", (0, 0, d1), (0, 0, 0), 2 * pi),
        ("shoulder_lift_joint", "revolute", "shoulder_link", "upper_arm_link", (0, 0, 0), (pi / 2, 0, 0), 2 * pi),
        ("elbow_joint", "revolute", "upper_arm_link", "forearm_link", (a2, 0, 0), (0, 0, 0), 2 * pi),
        ("wrist_1_joint", "revolute", "forearm_link", "wrist_1_link", (a3, 0, d4), (0, 0, 0), 2 * pi),
        ("wrist_2_joint", "revolute", "wrist_1_link", "wrist_2_link", (0, -d5, 0), (pi / 2, 0, 0), 2 * pi),
        ("wrist_3_joint", "revolute", "wrist_2_link", "wrist_3_link", (0, d6, 0), (pi / 2, pi, pi), 2 * pi),
        ("wrist_3-flange", "fixed", "wrist_3_link", "flange", (0, 0, 0), (0, -pi / 2, -pi / 2), None),
        ("flange-tool0", "fixed", "flange", "tool0", (0, 0, 0), (pi / 2, 0, pi / 2), None),
    ]
    out = [f'<?xml version="1.0"?>\n<robot name="{key}">']
    out += [f'  <link name="{n}"/>' for n in links]
    for jn, jt, p, c, xyz, rpy, lim in joints:
        body = (
            f'<parent link="{p}"/><child link="{c}"/>'
            f'<origin xyz="{" ".join(map(repr, map(float, xyz)))}" rpy="{" ".join(map(repr, map(float, rpy)))}"/>'
        )
        if jt == "revolute" and lim is not None:
            body += f'<axis xyz="0 0 1"/><limit lower="{-lim!r}" upper="{lim!r}" effort="150" velocity="3.14"/>'
        out.append(f'  <joint name="{jn}" type="{jt}">{body}</joint>')
    return "\n".join(out + ["</robot>"]) + "\n"
