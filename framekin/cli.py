"""``framekin``: the command line. Errors are one line on stderr and exit code 2; "no IK solution" is 1.

Units: metres and radians (``--deg``: joint values and pose rotations in degrees).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from framekin.commands import drivers as cmd_drivers
from framekin.commands import frames as cmd_frames
from framekin.commands import kinematics as cmd_kinematics
from framekin.commands.common import direction_count, positive_float, positive_int

ROBOT = "a catalog UR arm (ur5e, ur10e, ... see `framekin models`) or a URDF file"


def _version() -> str:
    import frames

    return str(frames.__version__)  # installed metadata, or pyproject.toml in a source checkout


def _tcp_option(p: argparse.ArgumentParser, flag: str) -> None:
    p.add_argument(
        flag,
        nargs=6,
        type=float,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help="TCP offset in tool0 as a UR pose vector (m, rad)",
    )


def _robot_args(p: argparse.ArgumentParser, tcp: bool = True) -> None:
    p.add_argument("model", help=ROBOT)
    p.add_argument("--deg", action="store_true", help="angles are in degrees (default radians)")
    if tcp:
        _tcp_option(p, "--tcp")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="framekin", description="Frame trees and robot kinematics. Units: metres and radians unless --deg."
    )
    p.add_argument("--version", action="version", version=f"framekin {_version()}")
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("models", help="list the built-in UR arms and their DH lengths (m)").set_defaults(
        fn=cmd_kinematics.cmd_models
    )

    f = sub.add_parser(
        "fk",
        help="forward kinematics: framekin fk ur5e q1 .. q6",
        description="Pose of the tool (or --frame) in the robot's base.",
    )
    _robot_args(f)
    f.add_argument("q", nargs="+", type=float, help="joint values, one per joint in the robot's order (rad)")
    f.add_argument("--frame", help="the frame to report (default: the tool)")
    f.add_argument("--base", help="the frame to express it in (default: the robot's base)")
    f.set_defaults(fn=cmd_kinematics.cmd_fk)

    i = sub.add_parser(
        "ik",
        help="inverse kinematics: framekin ik ur5e x y z rx ry rz",
        description="All closed-form solutions for a UR arm (each marked valid or not), "
        "numerical IK for a URDF. Exit code 1 when no solution reaches the pose.",
    )
    _robot_args(i)
    i.add_argument(
        "pose",
        nargs=6,
        type=float,
        metavar="P",
        help="target tool pose in base: x y z (m) and rotation vector rx ry rz (rad)",
    )
    i.add_argument("--frame", help="the frame to put at the pose (default the tool); numerical IK")
    i.add_argument(
        "--mask",
        nargs=6,
        type=float,
        metavar="W",
        help="weights of x y z rx ry rz in the error (position only: 1 1 1 0 0 0); numerical IK",
    )
    i.set_defaults(fn=cmd_kinematics.cmd_ik)

    lk = sub.add_parser(
        "lookup",
        help="T_target_source from a saved tree: framekin lookup tree.json target source",
        description="Prints translation, quaternion (x, y, z, w), RPY and the 4x4 T_target_source.",
    )
    lk.add_argument("tree", help="a tree file written by FrameTree.save")
    lk.add_argument("target", help="the frame to express the pose in")
    lk.add_argument("source", help="the frame whose pose is wanted")
    lk.add_argument("--json", action="store_true")
    lk.set_defaults(fn=cmd_frames.cmd_lookup)

    ec = sub.add_parser(
        "echo",
        help="a transform from a ROS bag or tree file, like tf2_echo",
        description="Prints translation (m), quaternion (x, y, z, w), RPY (rad) and the 4x4 "
        "T_target_source at --time (default: the latest common time).",
    )
    ec.add_argument("source_file", metavar="BAG_OR_TREE", help="a ROS 1/2 bag (needs the ros extra) or a tree .json")
    ec.add_argument("target", help="the frame to express the pose in")
    ec.add_argument("source", help="the frame whose pose is wanted")
    ec.add_argument("--time", type=float, help="seconds (the bag's header stamps; with --relative from its start)")
    ec.add_argument("--relative", action="store_true", help="--time and the printed times count from the bag's start")
    ec.add_argument(
        "--follow",
        action="store_true",
        help="print the transform every 1/--rate s of bag time through the bag (from --time), like tf2_echo",
    )
    ec.add_argument("--rate", type=positive_float, default=1.0, help="prints per second of bag time with --follow")
    ec.add_argument("--json", action="store_true", help="one JSON object per print")
    ec.set_defaults(fn=cmd_frames.cmd_echo)

    vf = sub.add_parser("view-frames", help="draw the frames of a bag or tree file with each edge's rate and span")
    vf.add_argument("source_file", metavar="BAG_OR_TREE")
    vf.add_argument("-o", "--output", default="frames.dot", help=".dot (always written), .png, .pdf or .svg")
    vf.set_defaults(fn=cmd_frames.cmd_view_frames)

    rd = sub.add_parser("render", help="PNG of an arm (framekin render ur5e q1..q6 -o arm.png) or a tree.json")
    rd.add_argument("what", help=ROBOT + ", or a tree .json file")
    rd.add_argument("q", nargs="*", type=float, help="joint values (rad; default all 0)")
    rd.add_argument("--deg", action="store_true", help="joint values in degrees")
    rd.add_argument("-o", "--output", help="the PNG to write (default: <name>.png here)")
    rd.set_defaults(fn=cmd_frames.cmd_render)

    vw = sub.add_parser("view", help="a window with the arm and one slider per joint (framekin view ur5e)")
    vw.add_argument("model", help=ROBOT)
    vw.add_argument("--q", nargs="+", type=float, help="joint values to start at (rad; default all 0)")
    vw.add_argument("--deg", action="store_true", help="--q in degrees")
    vw.add_argument("--mesh-path", action="append", default=[], help="a folder with the URDF's meshes (repeatable)")
    vw.add_argument("--style", choices=("solid", "shapes", "lines"), default="solid")
    vw.add_argument("--screenshot", metavar="PNG", help="write the viewer's first picture and exit (no window)")
    vw.set_defaults(fn=cmd_frames.cmd_view)

    sm = sub.add_parser(
        "sim",
        help="run a simulated UR controller that ur_rtde's clients drive: framekin sim ur5e --host 127.0.0.2",
    )
    sm.add_argument("model", help="a catalog UR arm")
    sm.add_argument("--host", default="127.0.0.1", help="a loopback address to listen on (127.0.0.N)")
    sm.add_argument("--port", type=int, default=30004, help="the RTDE port (the dashboard is 29999, scripts 30001-3)")
    sm.add_argument(
        "--trajectory", help="CSV or NPZ of joint values (rad) to play back instead of obeying commands; 'demo'"
    )
    sm.add_argument("--floor", type=float, default=0.0, help="protective stop below this z of the TCP (m, base)")
    sm.add_argument("--no-floor", action="store_true", help="no floor plane")
    sm.add_argument(
        "--scene", help="a cell (Scene.save) holding this arm: a move that would collide stops before contact"
    )
    sm.add_argument("--scene-margin", type=float, default=0.0, help="clearance that counts as contact (m)")
    sm.add_argument("--power-off", action="store_true", help="start powered off (dashboard: power on, brake release)")
    sm.add_argument("--q0", nargs=6, type=float, metavar="Q", help="joint values at start (rad; default UR's home)")
    sm.add_argument("--calibration", help="a calibration.conf for the virtual arm")
    sm.add_argument("--noise", type=float, default=0.0, help="std of joint measurement noise (rad)")
    sm.add_argument(
        "--log-level",
        choices=["debug", "info", "warning", "error"],
        help="how much the simulator logs (default info; FRAMEKIN_SIM_DEBUG=1 makes it debug)",
    )
    sm.add_argument("--drop-after", type=positive_int, help="close the connection after N packages")
    sm.add_argument("--stall-after", type=positive_int, help="stop sending after N packages")
    sm.add_argument(
        "--time-scale",
        type=positive_float,
        default=1.0,
        help="run the controller clock S times faster than real time (timestamps scaled to match)",
    )
    _tcp_option(sm, "--tcp-offset")
    sm.set_defaults(fn=cmd_drivers.cmd_sim)

    mp = sub.add_parser("plot-monitor", help="PNG of position/rotation error over time from a monitor file")
    mp.add_argument("file", help="a CSV or NPZ written by URDriver.monitor")
    mp.add_argument("-o", "--output", default="monitor.png")
    mp.set_defaults(fn=cmd_drivers.cmd_monitor_plot)

    w = sub.add_parser("workspace", help="voxel reachability map: framekin workspace ur5e --samples 1e7 -o ws.npz")
    w.add_argument("model", help=ROBOT)
    w.add_argument("--samples", type=positive_int, default=1_000_000, help="joint samples (e.g. 1e7)")
    w.add_argument("--voxel", type=positive_float, default=0.05, help="voxel edge (m)")
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--chunk", type=positive_int, default=100_000, help="samples per chunk")
    w.add_argument("--dask", action="store_true", help="run the chunks as dask tasks on this machine")
    w.add_argument("--scheduler", help="address of a dask.distributed scheduler to run the chunks on")
    w.add_argument(
        "--directions",
        type=direction_count,
        default=0,
        metavar="K",
        help="also record which of K tool directions (the tool's z axis) reach each voxel (e.g. 50)",
    )
    w.add_argument("--png", help="also write a picture of the map")
    w.add_argument("-o", "--output", default="workspace.npz", help="the map (.npz)")
    w.set_defaults(fn=cmd_kinematics.cmd_workspace)

    cp = sub.add_parser(
        "check-path",
        help="check the joint-space path through waypoints against a cell: framekin check-path cell.json q.csv",
    )
    cp.add_argument("scene", help="a scene file (Scene.save)")
    cp.add_argument("waypoints", help="CSV (one row of the scene's joint values each, optional header), .npy or .npz")
    cp.add_argument("--tol", type=positive_float, default=1e-4, help="a clearance below this counts as contact (m)")
    cp.add_argument("--deg", action="store_true", help="joint values are in degrees")
    cp.add_argument("--json", action="store_true", help="print one JSON object")
    cp.set_defaults(fn=cmd_kinematics.cmd_check_path)

    d = sub.add_parser("demo", help="the README's main job: UR5e FK, lookups, IK, pictures")
    d.add_argument("--out", default="out", help="folder for the pictures")
    d.set_defaults(fn=_demo)
    return p


def _demo(a) -> int:
    from framekin.commands.demo import run

    return run(a.out)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    # numpy's and VTK's warnings are noise on a user's terminal; the numbers and errors are what count.
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true" if not os.environ.get("DISPLAY") else "false")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return int(args.fn(args) or 0)
        except BrokenPipeError:  # `framekin fk ... | head -1`: the reader left; quiet, as Unix tools are
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's final flush does not complain
            return 0
        except (Exception, KeyboardInterrupt) as exc:  # one clear line, never a traceback
            msg = " ".join(str(exc).split()) or type(exc).__name__  # one line, whatever the message held
            if len(msg) > 600:
                msg = msg[:599] + "…"
            print(f"framekin {args.cmd}: error: {msg}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
