"""robot.lock (same FK, fewer joints) and ReachabilityMap.reachable (points in reached voxels)."""

import numpy as np
import pytest

from frames import FrameTree, translation
from kinematics import KinematicsError, Prismatic, Revolute, Robot, ur
from kinematics import workspace as ws


def test_locking_a_joint_keeps_fk():
    robot = ur.model("ur5e")
    locked = robot.lock({"wrist_3_joint": 0.3, "shoulder_pan_joint": -1.0})
    assert locked.joint_names == robot.joint_names[1:5] and locked.dof == 4
    q = np.random.default_rng(0).uniform(-3, 3, (100, 4))
    full = np.column_stack([np.full(100, -1.0), q, np.full(100, 0.3)])
    np.testing.assert_allclose(locked.fk(q), robot.fk(full), atol=1e-14)
    np.testing.assert_allclose(locked.jacobian(q[0]), robot.jacobian(full[0])[:, 1:5], atol=1e-14)
    assert robot.dof == 6  # the original is untouched


def test_locking_a_mimic_source_fixes_its_mimic():
    t = FrameTree("base")
    t.add_frame("a", "base", translation([0, 0, 0.1]), joint=Revolute("j1", [0, 0, 1]))
    t.add_frame("left", "a", translation([0.05, 0, 0]), joint=Prismatic("finger", [1, 0, 0]))
    t.add_frame(
        "right", "a", translation([-0.05, 0, 0]), joint=Prismatic("finger_m", [1, 0, 0], mimic=("finger", -1.0, 0.0))
    )
    robot = Robot(t, "base", "right")
    locked = robot.lock({"finger": 0.02})
    assert locked.joint_names == ["j1"]
    for th in (0.0, 0.7):
        np.testing.assert_allclose(locked.fk([th]), robot.fk([th, 0.02]), atol=1e-15)
        # by hand: the right finger slides to x = -0.05 - 0.02 in a, turned by j1
        c, s = np.cos(th), np.sin(th)
        np.testing.assert_allclose(locked.fk([th])[:3, 3], [-0.07 * c, -0.07 * s, 0.1], atol=1e-15)


def test_lock_refuses_unknown_joints_and_bad_values():
    robot = ur.model("ur5e")
    with pytest.raises(KinematicsError, match="no joint 'elbow'"):
        robot.lock({"elbow": 0.0})
    with pytest.raises(KinematicsError, match="finite"):
        robot.lock({"elbow_joint": float("nan")})


def test_reachable_points_are_in_counted_voxels():
    robot = ur.model("ur5e")
    q = ws.sample_joints(robot, 20_000, 0, 0)
    m = ws.reachability(robot, q=q, voxel=0.1)
    tips = robot.fk(q)[:, :3, 3]
    inside = np.all((tips >= m.lower) & (tips < m.lower + 0.1 * np.array(m.shape)), axis=-1)
    assert m.reachable(tips)[inside].all()  # every sample's own voxel was counted
    assert not m.reachable([[10.0, 0, 0], [0, 0, -10.0]]).any()  # far outside
    assert m.reachable(tips[:6].reshape(2, 3, 3)).shape == (2, 3)
    near = m.fraction_reachable([-0.3, -0.3, 0.0], [0.3, 0.3, 0.3])
    far = m.fraction_reachable(m.lower, m.lower + 0.1)  # a corner voxel of the box
    assert near > 0.5 and far == 0.0
    with pytest.raises(KinematicsError, match="finite"):
        m.reachable([np.nan, 0, 0])


def test_the_kinematics_page_example_runs():
    import pathlib
    import re

    page = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "kinematics.md").read_text()
    code = re.search(r"## Locking joints, asking a map.*?```python\n(.*?)```", page, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "docs/kinematics.md", "exec"), ns)
    assert ns["arm"].dof == 5
    np.testing.assert_array_equal(ns["m"].reachable([[0.4, 0.1, 0.3], [3.0, 0.0, 0.0]]), [True, False])
