"""A 7-dof Franka Panda from one URDF (example-robot-data) for every library: FK and numerical IK.

FK: batched N = 1e6 against framekin's numpy path and the write floor, single calls against
pinocchio. IK: 500 random reachable poses, each solved from q = 0; every library's answer is
judged by the same check, its FK error (1e-10 m and 1e-10 rad through framekin's FK, which is
tested against pinocchio to 1e-15), not by its own tolerance (roboticstoolbox's ``tol`` bounds
½|e|², not the error).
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
    from kinematics.io.urdf import urdf_description

    d = urdf_description(path, tool="panda_link8")
    robot = Robot(d.tree, d.base, "panda_link8", ARM, name="panda")  # the 7 arm joints; fingers stay at 0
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
        fid = m.getFrameId("panda_link8")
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
        ets = rtb.Robot.URDF(f.name).ets(end="panda_link8")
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
