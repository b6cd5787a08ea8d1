"""``framekin``: models, fk, ik, lookup, render, demo. Errors are one line and exit code 2."""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def _robot(name: str, tcp=None):
    from kinematics import ur
    return ur.model(name, tcp_offset=tcp)


def cmd_models(a) -> int:
    from kinematics import ur
    for m in ur.models():
        d1, a2, a3, d4, d5, d6 = ur.DH_TABLES[m]
        print(f"{m:<6} d1={d1:<9} a2={a2:<9} a3={a3:<9} d4={d4:<9} d5={d5:<8} d6={d6}")
    return 0


def cmd_fk(a) -> int:
    from frames.rotations import matrix_to_pose
    r = _robot(a.model, a.tcp)
    T = r.fk(np.array(a.q, float), frame=a.frame)
    pose = matrix_to_pose(T)
    if a.json:
        print(json.dumps({"model": r.name, "frame": a.frame or r.tool, "q": a.q, "matrix": T.tolist(),
                          "pose": pose.tolist()}))
    else:
        with np.printoptions(precision=6, suppress=True):
            print(T)
            print("pose [x y z rx ry rz]:", pose)
    return 0


def cmd_ik(a) -> int:
    from frames.rotations import pose_to_matrix
    from kinematics import ur
    r = _robot(a.model, a.tcp)
    res = ur.ik(r, pose_to_matrix(np.array(a.pose, float)))
    sols = res.q[res.valid]
    if a.json:
        print(json.dumps({"model": r.name, "solutions": sols.tolist()}))
    else:
        if not len(sols):
            print("no solution: the pose is out of reach")
            return 1
        with np.printoptions(precision=6, suppress=True):
            for s in sols:
                print(s)
    return 0


def cmd_lookup(a) -> int:
    from frames import FrameTree
    t = FrameTree.load(a.tree)
    T = t.lookup(a.target, a.source)
    if a.json:
        print(json.dumps(T.tolist()))
    else:
        with np.printoptions(precision=6, suppress=True):
            print(T)
    return 0


def cmd_render(a) -> int:
    from frames.plot import plot_robot, plot_tree, screenshot
    if a.what.endswith(".json"):
        from frames import FrameTree
        pl = plot_tree(FrameTree.load(a.what), off_screen=True)
    else:
        r = _robot(a.what, None)
        pl = plot_robot(r, np.array(a.q, float) if a.q else None, off_screen=True)
    pl.camera_position = "iso"
    screenshot(pl, a.output)
    print(f"wrote {a.output}")
    return 0


def cmd_sim(a) -> int:
    from drivers.rtde_sim import RTDESimulator
    sim = RTDESimulator(a.model, host=a.host, port=a.port, trajectory=a.trajectory, calibration=a.calibration,
                        noise=a.noise, drop_after=a.drop_after, stall_after=a.stall_after)
    sim.start()
    print(f"RTDE emulator of a {sim.robot.name} on {a.host}:{a.port}; Ctrl-C stops it", flush=True)
    try:
        sim.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0


def cmd_monitor_plot(a) -> int:
    from drivers.plot import plot_monitor
    plot_monitor(a.file, a.output)
    print(f"wrote {a.output}")
    return 0


def cmd_workspace(a) -> int:
    from kinematics import workspace as ws
    r = _robot(a.model, None)
    tty = sys.stderr.isatty()
    if a.dask or a.scheduler:
        lazy = ws.reachability(r, samples=int(a.samples), voxel=a.voxel, seed=a.seed, chunk=a.chunk, use_dask=True)
        if a.scheduler:  # a dask.distributed cluster: dask's own progress bar on a terminal
            from distributed import Client, progress
            with Client(a.scheduler) as client:
                fut = client.compute(lazy)
                if tty:
                    progress(fut)
                m = fut.result()
        else:
            from dask.diagnostics import ProgressBar
            with ProgressBar(out=sys.stderr) if tty else _null():
                m = lazy.compute()
    else:
        m = ws.reachability(r, samples=int(a.samples), voxel=a.voxel, seed=a.seed, chunk=a.chunk)
    m.save(a.output)
    occupied = int((m.counts > 0).sum())
    print(f"{r.name}: {int(a.samples):,} samples, {occupied:,} of {m.counts.size:,} voxels of {a.voxel} m reached, "
          f"best manipulability {m.best.max():.4g}; wrote {a.output}")
    if a.png:
        m.plot(a.png).close()
        print(f"wrote {a.png}")
    return 0


class _null:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def cmd_demo(a) -> int:
    from .demo import run
    return run(a.out)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="framekin", description="Frame trees and robot kinematics.")
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("models", help="list the built-in UR arms").set_defaults(fn=cmd_models)
    f = sub.add_parser("fk", help="forward kinematics: framekin fk ur5e q1 .. q6")
    f.add_argument("model")
    f.add_argument("q", nargs=6, type=float)
    f.add_argument("--frame")
    f.add_argument("--tcp", nargs=6, type=float, help="TCP offset as a UR pose vector")
    f.add_argument("--json", action="store_true")
    f.set_defaults(fn=cmd_fk)
    i = sub.add_parser("ik", help="all analytic IK solutions: framekin ik ur5e x y z rx ry rz")
    i.add_argument("model")
    i.add_argument("pose", nargs=6, type=float)
    i.add_argument("--tcp", nargs=6, type=float)
    i.add_argument("--json", action="store_true")
    i.set_defaults(fn=cmd_ik)
    lk = sub.add_parser("lookup", help="T_target_source from a saved tree: framekin lookup tree.json target source")
    lk.add_argument("tree")
    lk.add_argument("target")
    lk.add_argument("source")
    lk.add_argument("--json", action="store_true")
    lk.set_defaults(fn=cmd_lookup)
    rd = sub.add_parser("render", help="PNG of an arm (framekin render ur5e q1..q6 -o arm.png) or a tree.json")
    rd.add_argument("what")
    rd.add_argument("q", nargs="*", type=float)
    rd.add_argument("-o", "--output", default="render.png")
    rd.set_defaults(fn=cmd_render)
    sm = sub.add_parser("sim", help="run a loopback RTDE emulator: framekin sim ur5e --host 127.0.0.1")
    sm.add_argument("model")
    sm.add_argument("--host", default="127.0.0.1")
    sm.add_argument("--port", type=int, default=30004)
    sm.add_argument("--trajectory", help="CSV or NPZ of joint values to play back")
    sm.add_argument("--calibration", help="a calibration.conf for the virtual arm")
    sm.add_argument("--noise", type=float, default=0.0, help="std of joint measurement noise (rad)")
    sm.add_argument("--drop-after", type=int, help="close the connection after N packages")
    sm.add_argument("--stall-after", type=int, help="stop sending after N packages")
    sm.set_defaults(fn=cmd_sim)
    mp = sub.add_parser("plot-monitor", help="PNG of position/rotation error over time from a monitor file")
    mp.add_argument("file")
    mp.add_argument("-o", "--output", default="monitor.png")
    mp.set_defaults(fn=cmd_monitor_plot)
    w = sub.add_parser("workspace", help="voxel reachability map: framekin workspace ur5e --samples 1e7 -o ws.npz")
    w.add_argument("model")
    w.add_argument("--samples", type=float, default=1e6)
    w.add_argument("--voxel", type=float, default=0.05)
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--chunk", type=int, default=100_000)
    w.add_argument("--dask", action="store_true", help="run the chunks as dask tasks on this machine")
    w.add_argument("--scheduler", help="address of a dask.distributed scheduler to run the chunks on")
    w.add_argument("--png", help="also write a picture of the map")
    w.add_argument("-o", "--output", default="workspace.npz")
    w.set_defaults(fn=cmd_workspace)
    d = sub.add_parser("demo", help="the README's main job")
    d.add_argument("--out", default="out")
    d.set_defaults(fn=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.fn(args) or 0)
    except (Exception, KeyboardInterrupt) as exc:  # one clear line, never a traceback
        msg = str(exc) or type(exc).__name__
        print(f"framekin {args.cmd}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
