"""URDF: UR5e written the way UR's ROS description builds it, against the DH model; errors; round trips."""

import numpy as np
import pytest

from kinematics import Robot, ur
from kinematics.errors import URDFError
from kinematics.ur.ros_urdf import ros_urdf

PI = np.pi
UR5E_URDF = ros_urdf("ur5e")


@pytest.mark.parametrize("name", ur.models())
def test_ros_structure_urdf_matches_dh_every_model(name, rng):
    # Two independent constructions: UR's ROS link structure parsed from URDF vs the DH chain.
    r_urdf = Robot.from_urdf(ros_urdf(name), base="base", tool="tool0")
    q = rng.uniform(-PI, PI, size=(50, 6))
    np.testing.assert_allclose(r_urdf.fk(q), ur.model(name).fk(q), atol=1e-12)


def test_ros_structure_urdf_matches_dh(rng):
    r_urdf = Robot.from_urdf(UR5E_URDF, base="base", tool="tool0")
    assert r_urdf.joint_names == list(ur.JOINT_NAMES)
    r_dh = ur.model("ur5e")
    q = rng.uniform(-PI, PI, size=(200, 6))
    np.testing.assert_allclose(r_urdf.fk(q), r_dh.fk(q), atol=1e-12)
    np.testing.assert_allclose(
        r_urdf.fk(q, frame="flange", base="base_link"), r_dh.fk(q, frame="flange", base="base_link"), atol=1e-12
    )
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


@pytest.mark.parametrize(
    "text, msg",
    [
        ("<robot><link name='a'/>", "line 1"),
        (
            "<robot><link name='a'/><link name='b'/><joint name='j' type='floating'><parent link='a'/>"
            "<child link='b'/></joint></robot>",
            "floating",
        ),
        (
            "<robot><link name='a'/><joint name='j' type='fixed'><parent link='a'/><child link='zz'/></joint></robot>",
            "'zz' is not defined",
        ),
        (
            "<robot><link name='a'/><link name='b'/><joint name='j' type='fixed'><parent link='a'/><child link='b'/>"
            "</joint><joint name='k' type='fixed'><parent link='b'/><child link='a'/></joint></robot>",
            "root",
        ),
        (
            "<robot><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
            "<child link='b'/></joint></robot>",
            "needs <limit",
        ),
        ("<urdf/>", "expected <robot>"),
    ],
)
def test_errors(text, msg):
    with pytest.raises(URDFError, match=msg):
        Robot.from_urdf(text)


@pytest.mark.parametrize("name", ur.models())
def test_ros_structure_urdf_against_pinocchio_and_the_published_table(name, rng):
    pin = pytest.importorskip("pinocchio")
    from published import reference_fk

    text = ros_urdf(name)
    model = pin.buildModelFromXML(text)
    data = model.createData()
    r = Robot.from_urdf(text, base="base", tool="tool0")
    fid, bid = model.getFrameId("tool0"), model.getFrameId("base")
    for q in rng.uniform(-PI, PI, size=(5, 6)):
        pin.framesForwardKinematics(model, data, q)  # joint order as in the file: the controller's
        T_pin = data.oMf[bid].inverse() * data.oMf[fid]
        np.testing.assert_allclose(r.fk(q), T_pin.homogeneous, atol=1e-12)
        np.testing.assert_allclose(T_pin.homogeneous, reference_fk(name, q), atol=1e-12)
