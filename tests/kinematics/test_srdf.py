"""SRDF planning groups on example-robot-data's published Panda (URDF + SRDF), checked against the
file as written and against the full robot's FK; bad SRDFs named."""

from __future__ import annotations

import numpy as np
import pytest
from robot_data import example_robots

from kinematics import KinematicsError, Robot
from kinematics.io.srdf import SRDFError


def _panda():
    d = example_robots() / "panda_description"
    return d / "urdf/panda.urdf", d / "srdf/panda.srdf"


def test_the_arm_group_is_the_seven_joints_with_the_end_effector_as_tool():
    urdf, srdf = _panda()
    full = Robot.from_urdf(urdf)
    arm = Robot.from_urdf(urdf, srdf=srdf, group="arm")
    assert arm.joint_names == [f"panda_joint{i}" for i in range(1, 8)]  # the file's <joint> list
    assert arm.tool == "panda_hand_tcp"  # <end_effector parent_link="panda_hand_tcp" group="arm"/>
    # The default state of arm_and_hand sets the finger (0.001) and every arm joint.
    default = arm.states["default"]
    np.testing.assert_allclose(default, [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])
    # Same FK as the full robot with the finger where the locked arm holds it (the default state's 0.001).
    q = np.random.default_rng(2).uniform(-1, 1, size=(20, 7))
    qf = np.zeros((20, full.dof))
    for k, name in enumerate(full.joint_names):
        qf[:, k] = q[:, arm.joint_names.index(name)] if name in arm.joint_names else 0.001
    np.testing.assert_allclose(arm.fk(q), full.fk(qf, frame="panda_hand_tcp"), atol=1e-14)
    hand_and_arm = Robot.from_urdf(urdf, srdf=srdf, group="arm_and_hand")  # nested groups
    assert set(hand_and_arm.joint_names) == set(full.joint_names)
    assert arm.srdf is not None and frozenset(("panda_link0", "panda_link1")) in arm.srdf.disabled


def test_a_chain_group_and_a_link_group():
    urdf, _ = _panda()
    text = """<robot name="p">
      <group name="lower"><chain base_link="panda_link0" tip_link="panda_link4"/></group>
      <group name="wrist"><link name="panda_link7"/><link name="panda_link6"/></group>
    </robot>"""
    lower = Robot.from_urdf(urdf, srdf=text, group="lower")
    assert lower.joint_names == ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4"]
    assert lower.tool == "panda_link4"  # the chain's tip
    wrist = Robot.from_urdf(urdf, srdf=text, group="wrist")
    assert wrist.joint_names == ["panda_joint6", "panda_joint7"]


@pytest.mark.parametrize(
    "text, msg",
    [
        ('<robot><group name="g"><joint name="nope"/></group></robot>', "joint 'nope'"),
        ('<robot><group name="g"><link name="nope"/></group></robot>', "link 'nope'"),
        ('<robot><group name="g"><group name="h"/></group></robot>', "group 'h'"),
        ('<robot><disable_collisions link1="panda_link0" link2="x"/></robot>', "link 'x'"),
        ('<robot><end_effector name="e" parent_link="x"/></robot>', "parent_link 'x'"),
        (
            '<robot><group_state name="s" group="g"><joint name="panda_joint1" value="a"/></group_state></robot>',
            "not a number",
        ),
        ("<robot><group", "not XML"),
    ],
)
def test_bad_srdfs_name_the_item(text, msg):
    urdf, _ = _panda()
    with pytest.raises(SRDFError, match=msg):
        Robot.from_urdf(urdf, srdf=text)


def test_an_unknown_group_or_a_group_without_srdf():
    urdf, srdf = _panda()
    with pytest.raises(SRDFError, match="no group 'legs'; groups: \\['arm', 'arm_and_hand', 'hand'\\]"):
        Robot.from_urdf(urdf, srdf=srdf, group="legs")
    with pytest.raises(KinematicsError, match="needs the SRDF"):
        Robot.from_urdf(urdf, group="arm")
