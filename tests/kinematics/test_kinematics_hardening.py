"""Hardening of kinematics: URDF validation and round trips, default tools, strict calibration and DH
input, UR IK that finds a solution for every reachable pose with an honest mask."""

import time

import numpy as np
import pytest

from bench.urdf_bench import chain_urdf  # the benchmark's chain, one generator for both
from frames.rotations import pose_error
from kinematics import KinematicsError, Revolute, Robot, URDFError, ur
from kinematics.ur.robot import Calibration, URRobot
from kinematics.ur.ros_urdf import ros_urdf


def test_joint_order_survives_a_round_trip_when_the_file_lists_children_first(rng):
    text = chain_urdf(6, reverse=True)
    r = Robot.from_urdf(text)
    assert r.joint_names == [f"j{i}" for i in range(5, -1, -1)]  # the file's own order
    back = Robot.from_urdf(r.to_urdf())
    assert back.joint_names == r.joint_names and back.tool == r.tool == "l6"
    q = rng.uniform(-1, 1, (20, 6))
    np.testing.assert_allclose(back.fk(q), r.fk(q), atol=1e-14)


def test_default_tool_is_the_end_of_the_longest_movable_chain():
    r = Robot.from_urdf(ros_urdf("ur5e"))
    assert r.tool == "tool0"  # not 'base', the file's last leaf, which never moves
    assert "longest chain of movable joints" in repr(r)
    # a tie between two arms of equal length: the file's last
    t = (
        "<robot name='y'><link name='r'/><link name='a'/><link name='b'/>"
        "<joint name='ja' type='continuous'><parent link='r'/><child link='a'/></joint>"
        "<joint name='jb' type='continuous'><parent link='r'/><child link='b'/></joint></robot>"
    )
    assert Robot.from_urdf(t).tool == "b"


def test_explicit_tool_and_base_survive_a_round_trip():
    r = Robot.from_urdf(ros_urdf("ur5e"), base="base", tool="flange")
    back = Robot.from_urdf(r.to_urdf())
    assert (back.base, back.tool) == ("base", "flange")


def test_to_urdf_escapes_names(rng):
    from frames import FrameTree, translation

    t = FrameTree('a"<&>')
    t.add_frame("b&c", 'a"<&>', translation([0, 0, 1]), joint=Revolute('j"1<', [0, 0, 1]))
    r = Robot(t, 'a"<&>', "b&c")
    back = Robot.from_urdf(r.to_urdf())
    assert back.joint_names == ['j"1<'] and back.tool == "b&c"
    q = rng.uniform(-1, 1, (5, 1))
    np.testing.assert_allclose(back.fk(q), r.fk(q), atol=1e-15)


def test_zero_dof_robot_batches():
    r = Robot.from_urdf(
        "<robot name='z'><link name='a'/><link name='b'/><joint name='f' type='fixed'>"
        "<parent link='a'/><child link='b'/><origin xyz='1 2 3'/></joint></robot>"
    )
    T = r.fk(np.zeros((5, 0)))
    assert T.shape == (5, 4, 4) and np.all(T[:, :3, 3] == [1, 2, 3])
    assert r.jacobian(np.zeros((5, 0))).shape == (5, 6, 0)


BASE = (
    "<robot name='m'><link name='a'/><link name='b'/><link name='c'/>"
    "<joint name='j1' type='continuous'><parent link='a'/><child link='b'/></joint>{}</robot>"
)


@pytest.mark.parametrize(
    "text, match",
    [
        (
            BASE.format(
                "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/><mimic joint='nope'/></joint>"
            ),
            "j2.*line 1.*mimics unknown joint 'nope'",
        ),
        (
            BASE.format("<joint name='j2' type='fixed'><parent link='b'/><child link='c'/></joint>").replace(
                "<joint name='j1' type='continuous'><parent link='a'/><child link='b'/></joint>",
                "<joint name='j1' type='continuous'><parent link='a'/><child link='b'/><mimic joint='j2'/></joint>",
            ),
            "mimics 'j2', a fixed joint",
        ),
        (
            BASE.format(
                "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/><mimic joint='j1'/></joint>"
            ).replace("<child link='b'/></joint>", "<child link='b'/><mimic joint='j2'/></joint>"),
            "cycle",
        ),
        ("<robot name='d'><link name='a'/><link name='a'/></robot>", "link 'a' is defined twice"),
        ("<robot name='e'></robot>", "defines no <link>"),
        (
            "<robot name='x' xmlns:xacro='http://wiki.ros.org/xacro'><xacro:macro name='m'/><link name='a'/></robot>",
            "xacro file",
        ),
        (
            BASE.format(
                "<joint name='j2' type='revolute'><parent link='b'/><child link='c'/>"
                "<limit lower='abc' upper='1'/></joint>"
            ),
            "j2.*limit lower.*line 1",
        ),
        (
            BASE.format(
                "<joint name='j2' type='revolute'><parent link='b'/><child link='c'/>"
                "<limit lower='0' upper='1'/><mimic joint='j1' multiplier='x'/></joint>"
            ),
            "mimic multiplier",
        ),
        (
            "<robot name='f'><link name='a'/>\n<joint name='k' type='continuous'>\n<parent link='a'/>"
            "<child link='zz'/></joint></robot>",
            "line 2.*'zz' is not defined",
        ),
        ("<robot><link name='a'/><oops></robot>", "malformed URDF XML at line 1"),
    ],
)
def test_malformed_urdf_is_a_urdf_error_with_the_element_and_line(text, match):
    with pytest.raises(URDFError, match=match):
        Robot.from_urdf(text)


def test_urdf_in_another_encoding_and_a_path_with_a_bracket(tmp_path):
    text = (
        '<?xml version="1.0" encoding="ISO-8859-1"?>\n<robot name="b\xe4r"><link name="\xe4"/>'
        '<link name="b"/><joint name="j" type="continuous"><parent link="\xe4"/><child link="b"/></joint>'
        "</robot>"
    )
    p = tmp_path / "a<b.urdf"
    p.write_bytes(text.encode("latin-1"))
    r = Robot.from_urdf(str(p))
    assert r.name == "b\xe4r" and r.base == "\xe4"
    with pytest.raises(URDFError, match="not a regular file"):
        Robot.from_urdf("/dev/zero")


@pytest.mark.slow
def test_urdf_loading_is_linear_in_any_order():
    # 20,000 links in reverse file order: the one-pass build (the old loop was quadratic)
    for reverse in (False, True):
        t0 = time.perf_counter()
        r = Robot.from_urdf(chain_urdf(20_000, reverse))
        assert r.dof == 20_000 and r.tool == "l20000"
        assert time.perf_counter() - t0 < 60  # a hang guard, not a benchmark (bench: python -m bench urdf)


# --------------------------------------------------------------- calibration and DH
GOOD = (
    "[mounting]\ndelta_theta = [0.1, 0, 0, 0, 0, 0]\ndelta_a = [0, 0, 0, 0, 0, 0]\n"
    "delta_d = [0, 0, 0, 0, 0, 0]\ndelta_alpha = [0, 0, 0, 0, 0, 0]\n"
)


@pytest.mark.parametrize(
    "bad, line",
    [
        ("delta_a = [0,0001; 0,0002; 0,0003]", 3),
        ("delta_a = [- 1e-4, 0, 0, 0, 0, 0]", 3),
        ("delta_a = [0, 0, 0, 0, 0, 0, 0]", 3),
        ("delta_a = [0, 0, 0, 0, 0]", 3),
        ("delta_a = 0, 0, 0, 0, 0, 0", 3),
        ("delta_a = [0, 0, 0, 0, 0, x]", 3),
        ("delta_a = [0, 0, 0, 0, 0, 1e999]", 3),
    ],
)
def test_calibration_is_parsed_strictly(bad, line):
    text = GOOD.replace("delta_a = [0, 0, 0, 0, 0, 0]", bad)
    with pytest.raises(KinematicsError, match=f"line {line}: delta_a"):
        ur.read_calibration(text)
    assert ur.read_calibration(GOOD).delta_theta[0] == 0.1


@pytest.mark.parametrize(
    "rows, match",
    [
        ([{"d": 0.1, "alfa": 0.2}], "unknown keys \\['alfa'\\]"),
        (["1234"], "is text"),
        ([[1, 2]], "must be"),
        ([[1, 2, 3, 4, 5]], "must be"),
        ([[1, 2, 1 + 1j]], "complex"),
        ("1234", "sequence of rows"),
        ([[0.1, 0, np.nan]], "NaN"),
    ],
)
def test_dh_rows_are_checked(rows, match):
    with pytest.raises(KinematicsError, match=match):
        Robot.from_dh(rows)


def test_dh_limits_must_match_the_rows():
    with pytest.raises(KinematicsError, match="2 DH rows need 2 limits"):
        Robot.from_dh([[0.1, 0, 0], [0.1, 0, 0]], limits=[(-1, 1)])
    with pytest.raises(KinematicsError, match="limits"):
        Robot.from_dh([[0.1, 0, 0]], limits=[(-1, 0, 1)])


def test_mimic_cycles_in_a_hand_built_tree_are_refused():
    from frames import FrameTree

    t = FrameTree()
    t.add_frame("a", "world", joint=Revolute("ja", [0, 0, 1], mimic=("jb", 1.0, 0.0)))
    t.add_frame("b", "a", joint=Revolute("jb", [0, 0, 1], mimic=("ja", 1.0, 0.0)))
    with pytest.raises(KinematicsError, match="cycle"):
        Robot(t, "world", "b")


# ------------------------------------------------------------------------ UR IK
def _random_calibration(rng):
    return Calibration(*(rng.normal(0, 1e-3, 6) for _ in range(4)))


@pytest.mark.slow
@pytest.mark.parametrize("name", ur.models())
def test_ur_ik_solves_every_reachable_pose_nominal(name, rng):
    r = ur.model(name)
    q = rng.uniform(-np.pi, np.pi, (100_000, 6))
    q[:1000, 4] = 0.0  # the wrist singularity, exactly
    q[1000:2000, 4] = np.pi
    q[2000:3000, 4] = rng.uniform(-1e-12, 1e-12, 1000)
    T = r.fk(q)
    res = ur.ik(r, T)
    assert res.valid.any(-1).all()
    _mask_is_honest(r, T, res)


@pytest.mark.slow
@pytest.mark.heavy  # 100,000 poses for each of nine arms: about 15 s each (minutes on the numpy path)
@pytest.mark.parametrize("name", ur.models())
def test_ur_ik_solves_every_reachable_pose_calibrated(name, rng):
    r = ur.model(name, calibration=_random_calibration(rng))
    assert isinstance(r, URRobot) and not r.is_nominal
    q = rng.uniform(-np.pi, np.pi, (100_000, 6))
    q[:500, 4] = 0.0  # the wrist singularity of the nominal arm (no longer exact on a calibrated one)
    T = r.fk(q)
    res = ur.ik(r, T)
    assert res.valid.any(-1).all()
    _mask_is_honest(r, T, res)


def test_ur_ik_wrist_singularity_example_from_the_issue():
    q = np.array(
        [1.2090552819039662, 0.6030009831086063, 0.0034522039687501227, -1.1877575559727973, 0.0, 0.2525874895031279]
    )
    r = ur.model("ur5e")
    T = r.fk(q)
    res = ur.ik(r, T)
    assert res.valid.any()
    _mask_is_honest(r, T[None], ur.ik(r, T[None]))


def _mask_is_honest(r, T, res):
    # valid branches reach the pose; checked with pose_error on the model's own FK
    sol, Ts = res.q[res.valid], np.broadcast_to(T[:, None], res.q.shape[:-1] + (4, 4))[res.valid]
    dp, dr = pose_error(r.fk(sol), Ts)
    assert dp.max() <= 1.01e-10 and dr.max() <= 1.01e-10
    assert np.all(res.q[~res.valid] == 0.0)


@pytest.mark.parametrize("calibrated", [False, True])
def test_ur_ik_skips_the_search_for_poses_beyond_reach(calibrated, rng, monkeypatch):
    """A pose farther from the base than the chain's link lengths add up to is out of reach for
    every configuration (triangle inequality): ``ur.ik`` flags it without the numerical search
    (which costs 10-50 ms a pose); poses inside that bound but unreachable are still searched."""
    import kinematics.ur.analytic_ik as ur_ik

    r = ur.model("ur5e", calibration=_random_calibration(rng) if calibrated else None)
    ch = r.chain("tool0")
    reach = np.linalg.norm(ch.consts[1:, :3, 3], axis=1).sum()
    assert ch.reach() == pytest.approx(reach, rel=1e-15)
    # the bound holds: no configuration's tool0 origin is beyond it
    q = rng.uniform(-np.pi, np.pi, (20_000, 6))
    q[:, 1:4] = rng.choice([0.0, np.pi], (20_000, 3)) + rng.normal(0, 1e-3, (20_000, 3))  # near full stretch
    assert not ur_ik._beyond_reach(ch, r.fk(q, frame="tool0"), 0.0).any()
    T = r.fk(rng.uniform(-np.pi, np.pi, (6, 6)), frame="tool0")
    origin = ch.consts[0, :3, 3]
    d = T[:, :3, 3] - origin
    unit = d / np.linalg.norm(d, axis=1, keepdims=True)
    T[:3, :3, 3] = origin + unit[:3] * reach * 1.001  # beyond the bound
    T[3:, :3, 3] = origin + unit[3:] * reach * 0.99  # inside it, but beyond the arm's real reach
    assert ur_ik._beyond_reach(ch, T, 1e-10).tolist() == [True] * 3 + [False] * 3
    searched = []
    real = ur_ik._search
    monkeypatch.setattr(ur_ik, "_search", lambda robot, T, *a: searched.append(len(T)) or real(robot, T, *a))
    res = ur.ik(r, T[:3])
    assert searched == [] and not res.valid.any() and np.all(res.q == 0.0)
    res = ur.ik(r, T)
    assert searched == [3]  # the three inside the bound
    assert not res.valid.any() and np.all(res.q == 0.0)


def test_ur_ik_refuses_a_non_catalog_robot():
    from kinematics.ur.analytic_ik import ik_all

    with pytest.raises(KinematicsError, match="not a UR catalog model"):
        ik_all(Robot.from_urdf(ros_urdf("ur5e")), np.eye(4))
