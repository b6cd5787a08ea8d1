"""A 7-dof Franka Panda from one URDF (example-robot-data) for every library: FK and numerical IK.

The robot is the SRDF's ``arm`` group (``Robot.from_urdf(urdf, srdf=, group="arm")``: the 7 arm
joints, the fingers held, the end effector ``panda_hand_tcp`` as the tool). FK: batched N = 1e6
against framekin's numpy path and the write floor, single calls against pinocchio. IK: 500
random reachable poses, each solved from q = 0; every library's answer is judged by the same
check, its FK error (1e-10 m and 1e-10 rad through framekin's FK, which is tested against
pinocchio to 1e-15), not by its own tolerance (roboticstoolbox's ``tol`` bounds ½|e|², not the
error); position-only IK (``mask=[1, 1, 1, 0, 0, 0]``) on the same poses; and the UR5's
framekin/roboticstoolbox ratio measured the same way in the same run, to compare the ratios.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._timing import (
    ROUNDS,
    best_s,
    median_us,
    median_us_interleaved,
    optional,
    phase_us,
    print_floor_windows,
    row,
    warm_allocator,
    write_floors,
)

ARM = [f"panda_joint{i}" for i in range(1, 8)]
TOOL = "panda_hand_tcp"


def panda_urdf() -> Path | None:
    """The Panda URDF of the example-robot-data package, if installed."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        root = distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots")
    except PackageNotFoundError:
        return None
    p = Path(str(root)) / "panda_description/urdf/panda.urdf"
    return p if p.is_file() else None


def _errors(robot, q, T):
    from frames.rotations import pose_error

    dp, dr = pose_error(robot.fk(q), T)
    return np.asarray(dp), np.asarray(dr)


def run(quick: bool = False) -> None:
    path = panda_urdf()
    if path is None:
        print("\npanda: not available (pip install example-robot-data)")
        return
    from kinematics import Robot

    robot = Robot.from_urdf(path, srdf=path.parent.parent / "srdf" / "panda.srdf", group="arm")
    assert robot.joint_names == ARM and robot.tool == TOOL
    lo, hi = robot.sampling_limits()
    rng = np.random.default_rng(0)
    N = 100_000 if quick else 1_000_000
    qb = lo + (hi - lo) * rng.random((N, 7))
    q1 = qb[0].copy()
    print(f"\npanda: 7-dof Franka Panda (example-robot-data URDF), batched N = {N:,}")
    row("", "single FK µs", "batch FK M/s")
    warm_allocator(N)
    fk_b = best_s(lambda: robot.fk(qb), ROUNDS)
    fk_np = best_s(lambda: robot.chain().fk_numpy(qb), ROUNDS)
    fill, fk_out, fresh = write_floors(N, lambda out: robot.fk(qb, out=out), 15)
    row("framekin, compiled", f"{median_us(lambda: robot.fk(q1)):.2f}", f"{N / fk_b / 1e6:.2f}")
    row("framekin numpy path", "", f"{N / fk_np / 1e6:.2f}")
    row("fill an existing (N, 4, 4) array (the write floor)", "", f"{N / fill / 1e6:.2f}")
    row("allocate and fill a new (N, 4, 4) array", "", f"{N / fresh / 1e6:.2f}")
    print(
        f"  batched FK: {fk_np / fk_b:.1f}x the numpy path; {fill / fk_out:.2f}x the write floor (out=), "
        f"{fresh / fk_b:.2f}x allocate-and-fill (without out=); machine phase {phase_us():.2f} us"
    )
    if not quick:  # the same ratio over 20 s of back-to-back pairs, in windows of 15
        print_floor_windows(N, lambda out: robot.fk(qb, out=out))
    pin = optional("pinocchio")
    if pin is not None:
        m = pin.buildModelFromUrdf(str(path))
        data = m.createData()
        fid = m.getFrameId(TOOL)
        idx = [m.joints[m.getJointId(j)].idx_q for j in ARM]
        qp = pin.neutral(m)

        def pin_fk():
            qp[idx] = q1
            pin.forwardKinematics(m, data, qp)
            return pin.updateFramePlacement(m, data, fid).homogeneous

        np.testing.assert_allclose(pin_fk(), robot.fk(q1), atol=1e-12)  # the same arm
        row("pinocchio forwardKinematics + frame (C++)", f"{median_us(pin_fk):.2f}")
        f_us, p_us = median_us_interleaved([lambda: robot.fk(q1), pin_fk])
        print(f"  side by side (interleaved rounds): single FK {f_us:.2f} against {p_us:.2f} µs = {f_us / p_us:.2f}x")

    n_ik = 100 if quick else 500
    targets = robot.fk(qb[:n_ik])
    q0 = np.zeros(7)
    it = iter(range(10**9))
    sols = [robot.ik(targets[i], q0=q0).q for i in range(n_ik)]
    dp, dr = _errors(robot, np.array(sols), targets)
    ok = (dp <= 1e-10) & (dr <= 1e-10) & robot.within_limits(np.array(sols))
    med = median_us(lambda: robot.ik(targets[next(it) % n_ik], q0=q0), n_ik)
    print(f"  numerical IK, {n_ik} random reachable poses from q = 0; success = FK error <= 1e-10 m / rad")
    row("", "median µs", "per second", "success")
    row("framekin robot.ik (LM)", f"{med:.0f}", f"{1e6 / med:,.0f}", f"{ok.mean() * 100:.1f}%")
    mask = [1, 1, 1, 0, 0, 0]
    pos = robot.ik(targets, q0=np.zeros((n_ik, 7)), mask=mask)
    p_ok = (_errors(robot, pos.q, targets)[0] <= 1e-10) & robot.within_limits(pos.q)
    it3 = iter(range(10**9))
    p_med = median_us(lambda: robot.ik(targets[next(it3) % n_ik], q0=q0, mask=mask), n_ik)
    row("framekin robot.ik, position only (mask)", f"{p_med:.0f}", f"{1e6 / p_med:,.0f}", f"{p_ok.mean() * 100:.1f}%")
    b_s = best_s(lambda: robot.ik(targets, q0=np.zeros((n_ik, 7))), 1)
    b_ok = robot.ik(targets, q0=np.zeros((n_ik, 7))).success
    row(
        f"framekin robot.ik, one batch of {n_ik}",
        f"{b_s / n_ik * 1e6:.0f}",
        f"{n_ik / b_s:,.0f}",
        f"{b_ok.mean() * 100:.1f}%",
    )
    rtb = optional("roboticstoolbox")
    if rtb is None:
        row("roboticstoolbox", "not installed")
        return
    import re
    import tempfile

    # the same file without its meshes: roboticstoolbox's loader would look for the package on disk
    bare = re.sub(r"<(visual|collision)>.*?</\1>", "", path.read_text(), flags=re.S)
    try:
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
            f.write(bare)
        ets = rtb.Robot.URDF(f.name).ets(end=TOOL)
    except Exception as exc:
        row("roboticstoolbox", f"cannot load the URDF ({type(exc).__name__})")
        return
    assert ets.n == 7
    np.testing.assert_allclose(np.asarray(ets.fkine(q1)), robot.fk(q1), atol=1e-9)  # the same arm
    it2 = iter(range(10**9))
    got = np.array([ets.ik_LM(T, q0=q0, tol=5e-21, joint_limits=True)[0] for T in targets])
    dp, dr = _errors(robot, got, targets)
    ok = (dp <= 1e-10) & (dr <= 1e-10) & robot.within_limits(got)
    rmed = median_us(lambda: ets.ik_LM(targets[next(it2) % n_ik], q0=q0, tol=5e-21, joint_limits=True), n_ik)
    row("roboticstoolbox ik_LM (C++)", f"{rmed:.0f}", f"{1e6 / rmed:,.0f}", f"{ok.mean() * 100:.1f}%")
    print(f"  framekin / roboticstoolbox median: {med / rmed:.2f}x")
    ur_ratio = _ur5_ratio(rtb, n_ik)
    print(f"  the UR5 in the same run, measured the same way: framekin / roboticstoolbox {ur_ratio:.2f}x")


def _ur5_ratio(rtb, n: int) -> float:
    """framekin's median LM time over roboticstoolbox ik_LM's on ``n`` random reachable UR5 poses from q = 0."""
    import os
    import tempfile

    from kinematics import ur
    from kinematics.ur.ros_urdf import ros_urdf

    ours = ur.model("ur5")  # as the kinematics bench: the catalog UR5 against its ROS URDF in roboticstoolbox
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as fh:
        fh.write(ros_urdf("ur5"))
    try:
        ets = rtb.Robot.URDF(fh.name).ets(end="tool0")
    finally:
        os.unlink(fh.name)
    lo, hi = ours.sampling_limits()
    qs = lo + (hi - lo) * np.random.default_rng(1).random((n, 6))
    targets = ours.fk(qs)
    theirs = [np.asarray(ets.fkine(q)) for q in qs]  # the same configurations (the ROS base is turned 180°)
    a, b = iter(range(10**9)), iter(range(10**9))
    ours_us = median_us(lambda: ours.ik(targets[next(a) % n]), n)
    theirs_us = median_us(lambda: ets.ik_LM(theirs[next(b) % n], tol=5e-21), n)
    return ours_us / theirs_us
