"""What a short-lived process costs: a fresh Python that imports framekin and answers one FK, one
Jacobian and one UR IK, against pinocchio's import, model and FK + Jacobian, and the CLI's
``framekin fk ur5e ...`` (each best of several fresh processes, warm OS cache, side by side)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time

FRAMEKIN = (
    "import numpy as np\n"
    "from kinematics import ur\n"
    "r = ur.model('ur5e')\n"
    "q = np.array([0.1, -1.2, 1.1, -0.4, 0.9, 0.3])\n"
    "T = r.fk(q); J = r.jacobian(q); s = ur.ik(r, T)\n"
    "assert s.valid.any()\n"
)

PINOCCHIO = (
    "import numpy as np, pinocchio as pin\n"
    "m = pin.buildModelFromUrdf({urdf!r}); d = m.createData(); f = m.getFrameId('tool0')\n"
    "q = np.array([0.1, -1.2, 1.1, -0.4, 0.9, 0.3])\n"
    "pin.forwardKinematics(m, d, q); pin.updateFramePlacement(m, d, f); T = d.oMf[f].homogeneous\n"
    "J = pin.computeFrameJacobian(m, d, q, f, pin.LOCAL_WORLD_ALIGNED)\n"
)


def _best(cmd: list[str], runs: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        times.append(time.perf_counter() - t0)
        if out.returncode:
            raise RuntimeError(f"{cmd[:3]} failed: {out.stderr[-500:]}")
    return min(times), times


def run(quick: bool = False) -> None:
    import tempfile

    from kinematics.ur.ros_urdf import ros_urdf

    runs = 3 if quick else 7
    print(f"\nstartup: fresh processes, best of {runs} (warm OS cache)")
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as fh:
        fh.write(ros_urdf("ur5e"))
    base, _ = _best([sys.executable, "-c", "pass"], runs)
    ours, ours_all = _best([sys.executable, "-c", FRAMEKIN], runs)
    print(f"  python -c pass: {base * 1e3:.0f} ms")
    print(f"  framekin import + model + FK + Jacobian + UR IK: {ours * 1e3:.0f} ms")
    pin_t = float("nan")
    try:
        import pinocchio  # noqa: F401

        pin_t, _ = _best([sys.executable, "-c", PINOCCHIO.format(urdf=fh.name)], runs)
        print(f"  pinocchio import + model + FK + Jacobian: {pin_t * 1e3:.0f} ms")
    except ImportError:
        print("  pinocchio: not installed (pip install framekin[bench])")
    cli = shutil.which("framekin")
    cli_cmd = [cli] if cli else [sys.executable, "-m", "framekin"]
    cli_t, _ = _best(cli_cmd + ["fk", "ur5e", "0.1", "-1.2", "1.1", "-0.4", "0.9", "0.3"], runs)
    print(f"  framekin fk ur5e ... (the CLI): {cli_t * 1e3:.0f} ms")
    print(
        f"  ratios to pinocchio's script: framekin script {ours / pin_t:.2f}x (target <= 1.2), "
        f"CLI {cli_t / pin_t:.2f}x (target <= 1.5); framekin runs {', '.join(f'{t * 1e3:.0f}' for t in ours_all)} ms"
    )
