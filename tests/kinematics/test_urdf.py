"""URDF: UR5e written the way UR's ROS description builds it, against the DH model; errors; round trips."""
import numpy as np
import pytest

from kinematics import Robot, ur
from kinematics.errors import URDFError

PI = np.pi
d1, a2, a3, d4, d5, d6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996

# Structure of ur_description's ur.urdf.xacro (joint origins from the DH values), UR5e numbers.
UR5E_URDF = f"""<?xml version="1.0"?>
<robot name="ur5e_ros">
  <link name="base_link"/><link name="base_link_inertia"/><link name="shoulder_link"/>
  <link name="upper_arm_link"/><link name="forearm_link"/><link name="wrist_1_link"/>
  <link name="wrist_2_link"/><link name="wrist_3_link"/><link name="flange"/><link name="tool0"/>
  <link name="base"/>
  <joint name="base_link-base_link_inertia" type="fixed"><parent link="base_link"/>
    <child link="base_link_inertia"/><origin xyz="0 0 0" rpy="0 0 {PI}"/></joint>
  <joint name="base_link-base_fixed_joint" type="fixed"><parent link="base_link"/>
    <child link="base"/><origin xyz="0 0 0" rpy="0 0 {PI}"/></joint>
  <joint name="shoulder_pan_joint" type="revolute"><parent link="base_link_inertia"/>
    <child link="shoulder_link"/><origin xyz="0 0 {d1}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-2 * PI}" upper="{2 * PI}" effort="150" velocity="3.14"/></joint>
  <joint name="shoulder_lift_joint" type="revolute"><parent link="shoulder_link"/>
    <child link="upper_arm_link"/><origin xyz="0 0 0" rpy="{PI / 2} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-2 * PI}" upper="{2 * PI}" effort="150" velocity="3.14"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="upper_arm_link"/>
    <child link="forearm_link"/><origin xyz="{a2} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-PI}" upper="{PI}" effort="150" velocity="3.14"/></joint>
  <joint name="wrist_1_joint" type="revolute"><parent link="forearm_link"/>
    <child link="wrist_1_link"/><origin xyz="{a3} 0 {d4}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-2 * PI}" upper="{2 * PI}" effort="28" velocity="6.28"/></joint>
  <joint name="wrist_2_joint" type="revolute"><parent link="wrist_1_link"/>
    <child link="wrist_2_link"/><origin xyz="0 {-d5} 0" rpy="{PI / 2} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-2 * PI}" upper="{2 * PI}" effort="28" velocity="6.28"/></joint>
  <joint name="wrist_3_joint" type="revolute"><parent link="wrist_2_link"/>
    <child link="wrist_3_link"/><origin xyz="0 {d6} 0" rpy="{PI / 2} {PI} {PI}"/><axis xyz="0 0 1"/>
    <limit lower="{-2 * PI}" upper="{2 * PI}" effort="28" velocity="6.28"/></joint>
  <joint name="wrist_3-flange" type="fixed"><parent link="wrist_3_link"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="0 {-PI / 2} {-PI / 2}"/></joint>
  <joint name="flange-tool0" type="fixed"><parent link="flange"/><child link="tool0"/>
    <origin xyz="0 0 0" rpy="{PI / 2} 0 {PI / 2}"/></joint>
</robot>
"""


def test_ros_structure_urdf_matches_dh(rng):
    r_urdf = Robot.from_urdf(UR5E_URDF, base="base", tool="tool0")
    assert r_urdf.joint_names == list(ur.JOINT_NAMES)
    np.testing.assert_allclose(r_urdf.limits[2], [-PI, PI])
    r_dh = ur.model("ur5e")
    q = rng.uniform(-PI, PI, size=(200, 6))
    np.testing.assert_allclose(r_urdf.fk(q), r_dh.fk(q), atol=1e-12)
    np.testing.assert_allclose(r_urdf.fk(q, frame="flange", base="base_link"),
                               r_dh.fk(q, frame="flange", base="base_link"), atol=1e-12)
    np.testing.assert_allclose(r_urdf.jacobian(q[:5]), r_dh.jacobian(q[:5]), atol=1e-12)


def test_to_urdf_round_trip_keeps_fk(rng, tmp_path):
    for r in (ur.model("ur3e"), Robot.from_urdf(UR5E_URDF, base="base", tool="tool0")):
        text = r.to_urdf()
        (tmp_path / "r.urdf").write_text(text)
        back = Robot.from_urdf(tmp_path / "r.urdf", base=r.base, tool=r.tool)
        q = rng.uniform(-3, 3, size=(50, 6))
        np.testing.assert_allclose(back.fk(q), r.fk(q), atol=1e-14)
        assert back.joint_names == r.joint_names


def test_mimic_prismatic_continuous():
    text = """<robot name="g"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="spin" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 2"/></joint>
      <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/>
        <axis xyz="0 1 0"/><limit lower="0" upper="0.1"/></joint>
      <joint name="follow" type="prismatic"><parent link="b"/><child link="d"/><origin xyz="-1 0 0"/>
        <axis xyz="0 1 0"/><limit lower="-0.1" upper="0"/><mimic joint="slide" multiplier="-1" offset="0.01"/></joint>
    </robot>"""
    r = Robot.from_urdf(text, tool="c")
    assert r.joint_names == ["spin", "slide"] and np.isinf(r.limits[0]).all()
    # spin π/2 turns x onto y; slide 0.05 along the turned y (now −x).
    np.testing.assert_allclose(r.fk([PI / 2, 0.05])[:3, 3], [-0.05, 1.0, 0], atol=1e-15)
    np.testing.assert_allclose(r.fk([0.0, 0.05], frame="d")[:3, 3], [-1, -0.04, 0], atol=1e-15)
    back = Robot.from_urdf(r.to_urdf(), tool="c")
    np.testing.assert_allclose(back.fk([[0.3, 0.02]], frame="d"), r.fk([[0.3, 0.02]], frame="d"), atol=1e-15)


@pytest.mark.parametrize("text, msg", [
    ("<robot><link name='a'/>", "line 1"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='floating'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "floating"),
    ("<robot><link name='a'/><joint name='j' type='fixed'><parent link='a'/><child link='zz'/></joint></robot>",
     "'zz' is not defined"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='fixed'><parent link='a'/><child link='b'/>"
     "</joint><joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint></robot>", "root"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
     "<child link='b'/></joint></robot>", "needs <limit"),
    ("<urdf/>", "expected <robot>"),
])
def test_errors(text, msg):
    with pytest.raises(URDFError, match=msg):
        Robot.from_urdf(text)
