"""Mounting a tree (or a robot) into another: names prefixed, joints driven, all or nothing."""

import numpy as np
import pytest

from frames import DuplicateFrameError, FrameTree, rot_z, translation
from kinematics import Revolute, ur


def test_two_arms_side_by_side_each_on_its_own_joints():
    robot = ur.model("ur5e")
    cell = FrameTree("world")
    left, right = translation([-0.5, 0, 0]), translation([0.5, 0, 0]) @ rot_z(np.pi)
    cell.attach(robot, parent="world", pose=left, prefix="a/")
    cell.attach(robot, parent="world", pose=right, prefix="b/")
    rng = np.random.default_rng(0)
    qa, qb = rng.uniform(-3, 3, (2, 6))
    joints = {
        **{"a/" + k: v for k, v in robot.joint_dict(qa).items()},
        **{"b/" + k: v for k, v in robot.joint_dict(qb).items()},
    }
    # composed by hand: mount @ the arm's own FK, then one tool in the other's frame
    Ta, Tb = left @ robot.fk(qa), right @ robot.fk(qb)
    np.testing.assert_allclose(cell.lookup("world", "a/tool0", joints=joints), Ta, atol=1e-14)
    np.testing.assert_allclose(cell.lookup("b/tool0", "a/tool0", joints=joints), np.linalg.inv(Tb) @ Ta, atol=1e-12)
    assert "a/base_link" in cell and cell.parent("a/base") == "world"


def test_batched_joints_through_the_mount():
    robot = ur.model("ur5e")
    cell = FrameTree("world")
    cell.attach(robot, parent="world", pose=translation([0, 0, 0.8]), prefix="arm/")
    q = np.random.default_rng(1).uniform(-3, 3, (5, 6))
    joints = {"arm/" + k: v for k, v in robot.joint_dict(q).items()}
    T = cell.lookup("world", "arm/tool0", joints=joints)
    np.testing.assert_allclose(T, translation([0, 0, 0.8]) @ robot.fk(q), atol=1e-14)


def test_a_plain_tree_with_a_mimic_joint_keeps_its_source_prefixed():
    gripper = FrameTree("hand")
    gripper.add_frame("left", "hand", joint=Revolute("finger", [0, 0, 1]))
    gripper.add_frame("right", "hand", joint=Revolute("finger_mimic", [0, 0, 1], mimic=("finger", -1.0, 0.0)))
    cell = FrameTree("world")
    cell.attach(gripper, parent="world", prefix="g/")
    assert cell.joint("g/right").mimic == ("g/finger", -1.0, 0.0)
    assert gripper.joint("right").mimic == ("finger", -1.0, 0.0)  # the original is untouched


def test_a_clash_adds_nothing_and_says_which_name():
    robot = ur.model("ur5e")
    cell = FrameTree("world")
    cell.attach(robot, parent="world", prefix="arm/")
    before = cell.names
    with pytest.raises(DuplicateFrameError, match="arm/base"):
        cell.attach(robot, parent="world", prefix="arm/")
    assert cell.names == before
