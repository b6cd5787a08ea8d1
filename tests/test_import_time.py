"""Importing the packages and the CLI loads only what a call needs: pyvista, scipy, trimesh,
rosbags and ur_rtde load lazily, in the function that uses them (a fresh process each)."""

import subprocess
import sys

import pytest

HEAVY = ("pyvista", "vtk", "scipy", "trimesh", "rosbags", "rtde_receive", "rtde_control", "numba", "llvmlite")


@pytest.mark.parametrize(
    "code",
    [
        "import frames",
        "import kinematics",
        "import drivers",
        "import framekin.cli",
        "import numpy as np; from kinematics import ur; r = ur.model('ur5e'); ur.ik(r, r.fk(np.zeros(6)))",
    ],
)
def test_imports_load_nothing_heavy(code):
    probe = f"import sys; {code}; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
