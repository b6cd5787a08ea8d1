"""The README's main job: a UR5e, FK, frame lookups, IK back, and pictures written to PNG."""

from __future__ import annotations

import os

import numpy as np

from frames import FrameTree, rot_x, translation
from frames.rotations import matrix_to_pose, pose_error
from kinematics import ur


def run(out: str = "out") -> int:
    np.set_printoptions(precision=4, suppress=True)
    os.makedirs(out, exist_ok=True)
    robot = ur.model("ur5e")
    home = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
    print(f"{robot}: joints {robot.joint_names}")
    print("FK at q = 0 (UR publishes (-0.8172, -0.2329, 0.0628), rotvec (pi/2, 0, 0)):")
    print("  pose =", matrix_to_pose(robot.fk(np.zeros(6))))
    T = robot.fk(home)
    print("FK at home", home.round(4), "->\n", T)

    # A world with the robot on a table and a camera bolted to the flange.
    world = FrameTree("world")
    world.add_frame("table", "world", translation([0.5, 0.0, 0.75]))
    world.add_frame("base", "table", translation([0.1, 0.1, 0.0]))
    world.add_frame("tool0", "base", T)
    world.add_frame("camera", "tool0", translation([0.0, 0.05, 0.03]) @ rot_x(-np.pi / 2))
    world.add_frame("mirror", "world", origin=[0, -0.6, 0], axes=([1, 0, 0], [0, 1, 0], [0, 0, -1]))  # left-handed
    print("camera in world:\n", world.lookup("world", "camera"))
    p = world.transform_points([0.0, 0.0, 1.0], "camera", "world")
    print("a point 1 m in front of the camera, in world:", p)
    print("the same point in the left-handed mirror frame:", world.transform_points(p, "world", "mirror"))

    sols = ur.ik(robot, T)
    print(f"analytic IK: {int(sols.valid.sum())} of 8 solutions reach the pose")
    num = robot.ik(T, q0=home + 0.1)
    dp, dr = pose_error(robot.fk(num.q), T)
    print(
        f"numerical IK from a nearby start: success={bool(num.success)}, q={num.q.round(6)}, "
        f"error {float(dp):.1e} m / {float(dr):.1e} rad"
    )

    try:
        from frames.viz.plot import plot_tree, screenshot
        from kinematics.viz.plot import plot_robot

        # each picture frames its camera on what it draws, with a floor grid, a scale bar and a legend
        pl = plot_robot(robot, home, ghosts=[np.zeros(6)], off_screen=True, window_size=(900, 700))
        screenshot(pl, os.path.join(out, "ur5e.png"))
        pl.close()
        pl = plot_tree(
            world, off_screen=True, window_size=(900, 700), scale=0.12, title="a UR5e on a table, in 'world'"
        )
        _draw_table(pl, world)
        plot_robot(robot, home, plotter=pl, labels=False, base_pose=world.lookup("world", "base"))
        screenshot(pl, os.path.join(out, "world.png"))
        pl.close()
        pictures = ["ur5e.png", "world.png"] + _more_pictures(robot, home, out)
        print("pictures: " + ", ".join(f"{out}/{p}" for p in pictures))
    except Exception as exc:  # the numbers above are the main job; say why there is no picture
        print(f"no pictures: {exc}")
        return 1
    return 0


def _draw_table(pl, world) -> None:
    """The table the UR5e stands on: a 0.8 m x 0.7 m top under the frame 'table', four legs to the floor."""
    from frames.viz.plot import pyvista_module
    from frames.viz.scene import dress

    pv = pyvista_module()
    x, y, z = world.lookup("world", "table")[:3, 3]
    top = (x - 0.4, x + 0.4, y - 0.35, y + 0.35, z - 0.04, z)
    pl.add_mesh(pv.Box(top), color="#b08a60")
    for lx in (top[0] + 0.03, top[1] - 0.07):
        for ly in (top[2] + 0.03, top[3] - 0.07):
            pl.add_mesh(pv.Box((lx, lx + 0.04, ly, ly + 0.04, 0.0, z - 0.04)), color="#8a6a48")
    dress(pl, [[top[0], top[2], 0.0], [top[1], top[3], z]])


def _more_pictures(robot, home: np.ndarray, out: str) -> list[str]:
    """The viewer (as it opens), an animation, and a workspace map cut open through the base axis."""
    from frames.viz.plot import screenshot
    from kinematics import workspace
    from kinematics.viz.plot import animate
    from kinematics.viz.viewer import Viewer

    v = Viewer(robot, home, off_screen=True, window_size=(1000, 700))
    screenshot(v.plotter, os.path.join(out, "viewer.png"))
    v.plotter.close()
    goal = home + np.array([1.2, 0.5, -0.6, 0.3, 0.4, 0.0])
    animate(robot, np.linspace(home, goal, 40), os.path.join(out, "motion.gif"), window_size=(480, 360))
    m = workspace.reachability(robot, samples=200_000, voxel=0.05)
    m.plot(os.path.join(out, "workspace.png")).close()
    made = ["viewer.png", "motion.gif", "workspace.png"]
    panda = _published_panda()
    if panda is not None:  # a URDF with meshes, when example-robot-data (the test extra) is installed
        from kinematics import Robot

        # the SRDF's arm group: 7 joints, the fingers held, the end effector panda_hand_tcp as the tool
        arm = Robot.from_urdf(panda, srdf=panda.replace("/urdf/panda.urdf", "/srdf/panda.srdf"), group="arm")
        pl = arm.plot([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8], off_screen=True, window_size=(900, 700))
        screenshot(pl, os.path.join(out, "panda.png"))
        pl.close()
        made.append("panda.png")
    return made


def _published_panda() -> str | None:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        root = distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")
    except PackageNotFoundError:
        return None
    p = os.path.join(str(root), "panda_description", "urdf", "panda.urdf")
    return p if os.path.isfile(p) else None
