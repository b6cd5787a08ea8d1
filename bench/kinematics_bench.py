"""FK, Jacobian and IK of a UR5 side by side: framekin, pinocchio, roboticstoolbox, pytransform3d, numpy floor.

All libraries load the same arm: UR5 from UR's DH table, written as URDF in the
structure of UR's ROS description (``kinematics.ur.ros_urdf.ros_urdf``).
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from kinematics import Robot, ur
from kinematics.ur.ros_urdf import ros_urdf

from ._timing import (
    J_ROUNDS,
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


def _first_use() -> None:
    """A fresh process's import and first FK, Jacobian and batch (the compiled core is built when
    the package is installed: nothing compiles here); best of 3 processes."""
    import subprocess
    import sys

    code = (
        "import time; t = [time.perf_counter()]; import numpy as np; from kinematics import ur; "
        "r = ur.model('ur5e'); t.append(time.perf_counter()); r.fk(np.zeros((20000, 6))); r.fk(np.zeros(6)); "
        "r.jacobian(np.zeros((10, 6))); r.jacobian(np.zeros(6)); t.append(time.perf_counter()); "
        "print(t[-1] - t[0], t[1] - t[0], t[2] - t[1])"
    )
    runs = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
        runs.append([float(x) for x in out.stdout.split()] or [float("nan")] * 3)
    best = min(runs)
    print(
        f"  first use in a fresh process: {best[0]:.2f} s (import and model {best[1]:.2f} s, the first FK, "
        f"Jacobian and batch calls {best[2]:.3f} s; runs {', '.join(f'{r[0]:.2f}' for r in runs)})"
    )


def run(quick: bool = False) -> None:
    text = ros_urdf("ur5")
    ours = ur.model("ur5")
    ours_urdf = Robot.from_urdf(text, base="base_link", tool="tool0")
    rng = np.random.default_rng(0)
    N = 100_000 if quick else 1_000_000
    qb = rng.uniform(-np.pi, np.pi, size=(N, 6))
    q1 = qb[0].copy()
    print(f"\nkinematics: UR5, batched N = {N:,}; single calls are medians")
    row("", "single FK µs", "batch FK M/s", "Jacobian µs", "batch J M/s")

    warm_allocator(N)
    floor = best_s(lambda: (np.cos(qb), np.sin(qb)), ROUNDS)
    row("numpy floor (np.cos + np.sin of q)", "", f"{N / floor / 1e6:.2f}")
    fk_b = best_s(lambda: ours.fk(qb), ROUNDS)
    nj = min(N, 100_000)  # the N for the batched Jacobian: under glibc's 32 MB mmap threshold, so a
    # repeated call reuses its pages (at 2e5 every call maps and zeroes 58 MB afresh)
    j_b = best_s(lambda: ours.jacobian(qb[:nj]), J_ROUNDS)
    row(
        "framekin (DH catalog)",
        f"{median_us(lambda: ours.fk(q1)):.1f}",
        f"{N / fk_b / 1e6:.2f}",
        f"{median_us(lambda: ours.jacobian(q1)):.1f}",
        f"{nj / j_b / 1e6:.2f}",
    )
    fk_u = best_s(lambda: ours_urdf.fk(qb), ROUNDS)
    row("framekin (same arm from URDF)", f"{median_us(lambda: ours_urdf.fk(q1)):.1f}", f"{N / fk_u / 1e6:.2f}")
    ch = ours.chain()
    fk_np = best_s(lambda: ch.fk_numpy(qb), ROUNDS)
    j_np = best_s(lambda: ch.jacobian_numpy(qb[:nj]), J_ROUNDS)
    row(
        "framekin numpy path (FRAMEKIN_BACKEND=numpy)",
        f"{median_us(lambda: ch._fk_floats(q1)):.1f}",
        f"{N / fk_np / 1e6:.2f}",
        "",
        f"{nj / j_np / 1e6:.2f}",
    )
    fill, fk_out, fresh = write_floors(N, lambda out: ours.fk(qb, out=out), 15)
    row("fill an existing (N, 4, 4) array (the write floor)", "", f"{N / fill / 1e6:.2f}")
    row("allocate and fill a new (N, 4, 4) array", "", f"{N / fresh / 1e6:.2f}")
    print(
        f"  framekin batched FK: {fk_np / fk_b:.1f}x its numpy path, {floor / fk_b:.1f}x the numpy sin/cos floor; "
        f"{fill / fk_out:.2f}x the write floor (fk with out=), {fresh / fk_b:.2f}x allocate-and-fill (fk without out=);"
        f" machine phase {phase_us():.2f} us (sum(range(100)): fast 0.75, slow up to 1.5)"
    )
    if not quick:  # the same ratio over 20 s of back-to-back pairs, in windows of 15
        print_floor_windows(N, lambda out: ours.fk(qb, out=out))
    if not quick:  # N = 1e7 into the caller's array: 1.28 GB of output
        big = rng.uniform(-np.pi, np.pi, size=(10_000_000, 6))
        fill, fk_out, _ = write_floors(len(big), lambda out: ours.fk(big, out=out), 5, fresh=False)
        print(
            f"  N = 10,000,000 with out=: {len(big) / fk_out / 1e6:.1f} M/s, fill {len(big) / fill / 1e6:.1f} M/s: "
            f"{fill / fk_out:.2f}x the write floor; machine phase {phase_us():.2f} us"
        )
        del big
    _first_use()

    pin = optional("pinocchio")
    if pin is None:
        row("pinocchio", "not installed")
    else:
        m = pin.buildModelFromXML(text)
        d = m.createData()
        fid = m.getFrameId("tool0")

        def pin_fk(q):
            pin.forwardKinematics(m, d, q)
            pin.updateFramePlacement(m, d, fid)
            return d.oMf[fid]

        def pin_j(q):
            return pin.computeFrameJacobian(m, d, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

        n_loop = 20_000
        loop = best_s(lambda: [pin_fk(q) for q in qb[:n_loop]], 2)
        jl = best_s(lambda: [pin_j(q) for q in qb[:n_loop]], 2)
        row(
            "pinocchio (C++, Python loop for batches)",
            f"{median_us(lambda: pin_fk(q1)):.2f}",
            f"{n_loop / loop / 1e6:.2f}",
            f"{median_us(lambda: pin_j(q1)):.2f}",
            f"{n_loop / jl / 1e6:.2f}",
        )
        # Same numbers? (tool0 in base_link)
        err = np.abs(pin_fk(q1).homogeneous - ours.fk(q1, base="base_link")).max()
        print(f"  pinocchio vs framekin tool0 pose: max difference {err:.1e}")
        f_us, p_us, fj_us, pj_us = median_us_interleaved(
            [lambda: ours.fk(q1), lambda: pin_fk(q1), lambda: ours.jacobian(q1), lambda: pin_j(q1)]
        )
        print(
            f"  side by side (interleaved rounds): single FK {f_us:.2f} against {p_us:.2f} µs = {f_us / p_us:.2f}x "
            f"pinocchio; single Jacobian {fj_us:.2f} against {pj_us:.2f} µs = {fj_us / pj_us:.2f}x"
        )

        def pin_all(q, as_arrays=True):  # every frame's placement, as 4×4 arrays as fk_all returns them
            pin.forwardKinematics(m, d, q)
            pin.updateFramePlacements(m, d)
            return [d.oMf[i].homogeneous for i in range(m.nframes)] if as_arrays else None

        a_us, pa_us, pp_us = median_us_interleaved(
            [lambda: ours_urdf.fk_all(q1), lambda: pin_all(q1), lambda: pin_all(q1, False)]
        )
        ours_all, pin_frames = ours_urdf.fk_all(q1), pin_all(q1)
        err_all = max(np.abs(ours_all[f.name] - T).max() for f, T in zip(m.frames, pin_frames) if f.name in ours_all)
        print(
            f"  every frame of the same URDF, one configuration (interleaved; the common frames differ by at most "
            f"{err_all:.1e}): framekin fk_all "
            f"({len(ours_urdf.tree.names)} frames) {a_us:.2f} µs; pinocchio ({m.nframes} frames) {pa_us:.2f} µs "
            f"with each frame's 4x4 as an array, {pp_us:.2f} µs for the placements alone"
        )

    rtb = optional("roboticstoolbox")
    if rtb is None:
        row("roboticstoolbox", "not installed")
    else:
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as fh:
            fh.write(text)
        try:
            r = rtb.Robot.URDF(fh.name)
        finally:
            os.unlink(fh.name)
        ets = r.ets(end="tool0")
        nb = min(N, 100_000)
        b = best_s(lambda: ets.fkine(qb[:nb]), 2)
        jb = best_s(lambda: [ets.jacob0(q) for q in qb[:20_000]], 2)
        row(
            "roboticstoolbox ETS (C extension)",
            f"{median_us(lambda: ets.fkine(q1)):.2f}",
            f"{nb / b / 1e6:.2f}",
            f"{median_us(lambda: ets.jacob0(q1)):.2f}",
            f"{20_000 / jb / 1e6:.2f}",
        )
        err = np.abs(np.asarray(ets.fkine(q1)) - ours.fk(q1, base="base_link")).max()
        print(f"  roboticstoolbox vs framekin tool0 pose: max difference {err:.1e}")

    ptm_mod = optional("pytransform3d.urdf")
    if ptm_mod is None:
        row("pytransform3d", "not installed")
    else:
        tm = ptm_mod.UrdfTransformManager()
        tm.load_urdf(text)
        names = list(ur.JOINT_NAMES)

        def ptm_fk(q):
            for n, v in zip(names, q):
                tm.set_joint(n, v)
            return tm.get_transform("tool0", "base_link")

        row("pytransform3d UrdfTransformManager", f"{median_us(lambda: ptm_fk(q1), 300):.1f}")

    print("\n  inverse kinematics (UR5)")
    row("", "per pose µs", "poses/s", "success")
    T = ours.fk(qb[:100_000])
    a = best_s(lambda: ur.ik(ours, T), 5)
    sol = ur.ik(ours, T)
    row(
        "framekin ur.ik analytic, all 8, batched",
        f"{a / len(T) * 1e6:.2f}",
        f"{len(T) / a:,.0f}",
        f"{sol.valid.any(-1).mean() * 100:.1f}%",
    )
    T1 = T[7].copy()
    row("framekin ur.ik analytic, one pose", f"{median_us(lambda: ur.ik(ours, T1)):.2f}", "", "")
    uai = optional("ur_analytic_ik")
    if uai is None:
        row("ur-analytic-ik (C++)", "not installed")
    else:
        s = __import__("time").perf_counter()
        got = [uai.ur5.inverse_kinematics(np.ascontiguousarray(Ti)) for Ti in T[:20_000]]
        dt = __import__("time").perf_counter() - s
        row(
            "ur-analytic-ik (C++), one pose",
            f"{median_us(lambda: uai.ur5.inverse_kinematics(T1)):.2f}",
            f"{20_000 / dt:,.0f}",
            f"{np.mean([len(g) > 0 for g in got]) * 100:.1f}%",
        )
        a_us, c_us = median_us_interleaved([lambda: ur.ik(ours, T1), lambda: uai.ur5.inverse_kinematics(T1)])
        print(f"  side by side (interleaved rounds): one pose {a_us:.2f} against {c_us:.2f} µs = {a_us / c_us:.2f}x")
    n_ik = 500 if not quick else 50  # random reachable poses, each solved from q = 0
    Ts = ours.fk(qb[:n_ik])
    it = iter(range(10**9))
    res = [ours.ik(Ts[i]) for i in range(n_ik)]
    med = median_us(lambda: ours.ik(Ts[next(it) % n_ik]), n_ik)
    row(
        "framekin robot.ik numerical (LM), single",
        f"{med:.0f}",
        f"{1e6 / med:,.0f}",
        f"{np.mean([r.success for r in res]) * 100:.1f}%",
    )
    b_ik = best_s(lambda: ours.ik(ours.fk(qb[:1000])), 1)
    rb = ours.ik(ours.fk(qb[:1000]))
    row(
        "framekin robot.ik numerical, batch of 1000",
        f"{b_ik / 1000 * 1e6:.0f}",
        f"{1000 / b_ik:,.0f}",
        f"{rb.success.mean() * 100:.1f}%",
    )
    if rtb is not None:
        from spatialmath import SE3

        targets = [SE3(np.asarray(ets.fkine(q))) for q in qb[:n_ik]]
        it2 = iter(range(10**9))

        from frames.rotations import pose_error

        # rtb's tol bounds ½|e|² (its default 1e-6 allows |e| ~ 1.4e-3): 5e-21 asks for |e| <= 1e-10, as
        # framekin's check; success is judged the same way for both, by the FK error of the answer
        got = np.array([ets.ik_LM(t.A, tol=5e-21)[0] for t in targets])
        dp, dr = pose_error(ours.fk(got), Ts)
        ok = (np.asarray(dp) <= 1e-10) & (np.asarray(dr) <= 1e-10)
        med = median_us(lambda: ets.ik_LM(targets[next(it2) % n_ik].A, tol=5e-21), n_ik)
        row(
            "roboticstoolbox ik_LM (C++), same 1e-10 check",
            f"{med:.0f}",
            f"{1e6 / med:,.0f}",
            f"{ok.mean() * 100:.1f}%",
        )
        lo_med = median_us(lambda: ets.ik_LM(targets[next(it2) % n_ik].A), n_ik)
        row("roboticstoolbox ik_LM, its default tol 1e-6", f"{lo_med:.0f}", f"{1e6 / lo_med:,.0f}")
