"""Commands about arms: models, fk, ik, workspace."""

from __future__ import annotations

import contextlib
import json
import sys

import numpy as np

from framekin.commands.common import check_frame, joint_values, load_robot, print_pose


def cmd_models(a) -> int:
    from kinematics import ur

    for m in ur.models():
        d1, a2, a3, d4, d5, d6 = ur.DH_TABLES[m]
        print(f"{m:<6} d1={d1:<9} a2={a2:<9} a3={a3:<9} d4={d4:<9} d5={d5:<8} d6={d6}")
    return 0


def cmd_fk(a) -> int:
    r = load_robot(a.model, a.tcp)
    check_frame(r, a.frame)
    check_frame(r, a.base)
    q = joint_values(r, a.q, a.deg)
    T = r.fk(q, frame=a.frame, base=a.base)
    print_pose(T, a.json, model=r.name, frame=a.frame or r.tool, base=a.base or r.base, q=q.tolist())
    return 0


def cmd_ik(a) -> int:
    from frames.rotations import pose_to_matrix
    from kinematics import ur
    from kinematics.ur.robot import URRobot

    r = load_robot(a.model, a.tcp)
    pose = np.asarray(a.pose, float)
    if a.deg:
        pose[3:] = np.radians(pose[3:])
    T = pose_to_matrix(pose)
    numerical = a.frame is not None or a.mask is not None  # the closed form is for the tool alone
    if numerical:
        res = r.ik(T, frame=a.frame, mask=a.mask)
        sols = [("numerical (LM)", res.q, bool(res.success))]
    elif isinstance(r, URRobot):
        res = ur.ik(r, T)
        sols = [
            (_branch_label(i, q) if v else f"{i + 1}", q, bool(v)) for i, (q, v) in enumerate(zip(res.q, res.valid))
        ]
    else:
        res = r.ik(T)
        sols = [("numerical (LM)", res.q, bool(res.success))]
    found = sum(v for _, _, v in sols)
    if a.json:
        print(
            json.dumps(
                {
                    "model": r.name,
                    "solutions": [q.tolist() for _, q, v in sols if v],
                    "branches": [{"branch": b, "q": q.tolist(), "valid": v} for b, q, v in sols],
                }
            )
        )
    else:
        with np.printoptions(precision=6, suppress=True):
            for b, q, v in sols:
                print(f"{'valid  ' if v else 'invalid'} {b:<40} {q if v else '(does not reach the pose)'}")
        if not found:
            print("no solution: the pose is out of reach")
    return 0 if found else 1


def _branch_label(i: int, q: np.ndarray) -> str:
    """What tells a UR solution from the others: the shoulder branch, the signs of θ5 (wrist) and θ3 (elbow)."""
    return (
        f"{i + 1}: shoulder {'+' if i < 4 else '-'}, wrist q5 {'>=' if q[4] >= 0 else '<'} 0, "
        f"elbow q3 {'>=' if q[2] >= 0 else '<'} 0"
    )


def cmd_workspace(a) -> int:
    from kinematics import workspace as ws

    r = load_robot(a.model)
    tty = sys.stderr.isatty()
    if a.dask or a.scheduler:
        lazy = ws.reachability(
            r, samples=a.samples, voxel=a.voxel, seed=a.seed, chunk=a.chunk, use_dask=True, directions=a.directions
        )
        if a.scheduler:  # a dask.distributed cluster: dask's own progress bar on a terminal
            from distributed import Client, progress

            with Client(a.scheduler) as client:
                fut = client.compute(lazy)
                if tty:
                    progress(fut)
                m = fut.result()
        else:
            from dask.diagnostics import ProgressBar

            with ProgressBar(out=sys.stderr) if tty else contextlib.nullcontext():
                m = lazy.compute()
    else:
        m = ws.reachability(r, samples=a.samples, voxel=a.voxel, seed=a.seed, chunk=a.chunk, directions=a.directions)
    written = m.save(a.output)
    occupied = int((m.counts > 0).sum())
    print(
        f"{r.name}: {a.samples:,} samples, {occupied:,} of {m.counts.size:,} voxels of {a.voxel} m reached, "
        f"best manipulability {m.best.max():.4g}; wrote {written}"
    )
    if m.n_directions:
        share = m.direction_fraction()[m.counts > 0]
        print(
            f"tool directions: of {m.n_directions}, a reached voxel has {share.mean():.0%} on average, "
            f"at most {share.max():.0%}"
        )
    if a.png:
        m.plot(a.png).close()
        print(f"wrote {a.png}")
    return 0


def _waypoints(path: str, dof: int) -> np.ndarray:
    from drivers.sim.startup import load_joint_rows

    q = load_joint_rows(path, "waypoints")
    if q.shape[1] != dof:
        raise ValueError(f"{path}: expected rows of {dof} joint values (the scene's joints), got shape {q.shape}")
    return q


def cmd_check_path(a) -> int:
    from kinematics.collision import Scene

    scene = Scene.load(a.scene)
    q = _waypoints(a.waypoints, scene.dof)
    if a.deg:
        q = np.deg2rad(q)
    res = scene.check_path(q, tol=a.tol)
    if a.json:
        print(
            json.dumps(
                {"ok": res.ok, "first": res.first, "pair": res.pair, "waypoints": len(q), "queries": res.queries}
            )
        )
    elif res.ok:
        print(f"free: {len(q)} waypoints, {len(q) - 1} segments checked ({res.queries} distance queries)")
    else:
        seg = int(res.first)
        where = f"{100 * (res.first - seg):.1f}% along segment {seg + 1}"
        print(f"collision at {res.first:.4f} ({where}): {res.pair[0]} vs {res.pair[1]}")
    return 0 if res.ok else 1
