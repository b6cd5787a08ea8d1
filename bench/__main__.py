"""Run the benchmarks: ``python -m bench [SUITE ...] [--quick]`` (suites: the keys of ``SUITES``)."""

from __future__ import annotations

import importlib
import os
import platform
import sys

SUITES = {
    "startup": "bench.startup_bench",
    "frames": "bench.frames_bench",
    "buffer": "bench.buffer_bench",
    "kinematics": "bench.kinematics_bench",
    "urdf": "bench.urdf_bench",
    "workspace": "bench.workspace_bench",
    "panda": "bench.panda_bench",
    "pictures": "bench.pictures_bench",
    "collision": "bench.collision_bench",
    "bags": "bench.bag_bench",
    "sim": "bench.sim_bench",
}


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    chosen = [a for a in argv if not a.startswith("-")] or list(SUITES)
    for name in chosen:
        if name not in SUITES:
            print(f"unknown benchmark {name!r}; choose from {', '.join(SUITES)}", file=sys.stderr)
            return 2
    import numpy as np

    print(
        f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores, "
        f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', 'unset')}"
    )
    for name in chosen:
        try:
            mod = importlib.import_module(SUITES[name])
        except ModuleNotFoundError as exc:
            print(f"\n{name}: not available ({exc})")
            continue
        mod.run(quick=quick)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
