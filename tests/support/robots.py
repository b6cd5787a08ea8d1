"""Small robots the tests share (built by hand, not references)."""

from frames import FrameTree
from frames.rotations import pose_to_matrix
from kinematics import Prismatic, Revolute, Robot


def branchy_robot() -> Robot:
    """Revolute joints about lines off the origin, a prismatic joint, a mimic joint and a branch;
    the tool ``c`` lies on one branch, frame ``d`` on the other."""
    t = FrameTree("base")
    t.add_frame(
        "a", "base", pose_to_matrix([0.1, 0.2, 0.3, 0.2, -0.1, 0.4]), joint=Revolute("j1", [0, 1, 1], [0.1, 0, 0])
    )
    t.add_frame("b", "a", pose_to_matrix([0.3, 0, 0, 0, 0.5, 0]), joint=Prismatic("j2", [1, 0.5, 0]))
    t.add_frame(
        "c", "b", pose_to_matrix([0, 0.2, 0, 0.3, 0, 0]), joint=Revolute("j3", [1, 0, 0], mimic=("j1", -0.5, 0.1))
    )
    t.add_frame("d", "a", pose_to_matrix([0, 0, 0.4, 0, 0, 0]), joint=Revolute("j4", [0, 0, 1], [0, 0.1, 0]))
    return Robot(t, "base", "c")
