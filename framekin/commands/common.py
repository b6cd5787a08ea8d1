"""Helpers the commands share: loading a robot by catalog name or URDF path, joint values, pose printing."""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np


class UsageError(Exception):
    """A command-line argument that is wrong; the message says what is expected."""


def load_robot(what: str, tcp=None):
    """A catalog UR arm (``ur5e``) or a robot from a URDF file path."""
    from kinematics import Robot, ur

    if what.lower().endswith((".urdf", ".xml")) or os.sep in what or os.path.exists(what):
        if tcp is not None:
            raise UsageError("--tcp applies to catalog UR arms; for a URDF add the TCP as a frame")
        return Robot.from_urdf(what)
    return ur.model(what, tcp_offset=tcp)


def joint_values(robot, values: list[float], degrees: bool) -> np.ndarray:
    """The command line's joint values for ``robot``, in radians; the wrong count says what is needed."""
    if len(values) != robot.dof:
        raise UsageError(
            f"{robot.name} has {robot.dof} joints ({', '.join(robot.joint_names)}); "
            f"got {len(values)} value{'s' if len(values) != 1 else ''}"
        )
    q = np.asarray(values, float)
    return np.radians(q) if degrees else q


def check_frame(robot, frame: str | None) -> None:
    if frame is not None and frame not in robot.tree:
        raise UsageError(f"unknown frame {frame!r}; {robot.name} has: {', '.join(robot.tree.names)}")


def pose_record(T: np.ndarray) -> dict[str, Any]:
    """Translation, quaternion (x, y, z, w), RPY (rad), UR pose vector and the 4×4, as plain lists."""
    from frames.rotations import matrix_to_pose, matrix_to_quat, matrix_to_rpy

    rec: dict[str, Any] = {"translation": T[:3, 3].tolist(), "matrix": T.tolist()}
    if np.linalg.det(T[:3, :3]) > 0:
        rec["quaternion_xyzw"] = matrix_to_quat(T).tolist()
        rec["rpy"] = matrix_to_rpy(T).tolist()
        rec["pose"] = matrix_to_pose(T).tolist()
    else:  # a left-handed frame: no rotation describes it
        rec["left_handed"] = True
    return rec


def print_pose(T: np.ndarray, as_json: bool, **extra: Any) -> None:
    rec = {**extra, **pose_record(T)}
    if as_json:
        print(json.dumps(rec))
        return
    with np.printoptions(precision=6, suppress=True):
        for k, v in extra.items():
            print(f"{k}: {v}")
        print("translation [x y z] (m):      ", np.array(rec["translation"]))
        if "quaternion_xyzw" in rec:
            print("quaternion [x y z w]:         ", np.array(rec["quaternion_xyzw"]))
            rpy = np.array(rec["rpy"])
            print("rpy [roll pitch yaw] (rad):   ", rpy, f"  (deg: {np.degrees(rpy).round(4)})")
            print("UR pose [x y z rx ry rz]:     ", np.array(rec["pose"]))
        else:
            print("left-handed frame (det = -1): no quaternion or RPY describes it")
        print("matrix:")
        print(T)


def direction_count(text: str) -> int:
    """argparse type: a number of tool-direction bins, 0 (none) to 4096."""
    import argparse

    if not text.isdigit() or int(text) > 4096:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of directions in 0..4096")
    return int(text)


def positive_int(text: str) -> int:
    """argparse type: a whole number > 0 (``1e6`` allowed)."""
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v.is_integer() or v <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive whole number")
    return int(v)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    import argparse
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return v
