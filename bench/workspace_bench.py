"""Workspace map of a UR5e from 1e7 joint samples: numpy path vs local dask; wall time and peak memory.

Each path runs in its own Python process so its peak resident memory is its own.
"""

from __future__ import annotations

import json
import subprocess
import sys

CODE = r"""
import json, resource, sys, time
from kinematics import ur, workspace as ws
mode, n = sys.argv[1], int(float(sys.argv[2]))
r = ur.model("ur5e")
t = time.perf_counter()
if mode == "numpy":
    m = ws.reachability(r, samples=n, voxel=0.05, seed=0, progress=False)
elif mode == "dask-threads":
    import dask
    with dask.config.set(scheduler="threads", num_workers=2):
        m = ws.reachability(r, samples=n, voxel=0.05, seed=0, use_dask=True).compute()
else:
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c, Client(c):
        t = time.perf_counter()
        m = ws.reachability(r, samples=n, voxel=0.05, seed=0, use_dask=True).compute()
wall = time.perf_counter() - t
# VmHWM is this process's own peak (ru_maxrss would also count the benchmark process it was forked from)
hwm = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")]
peak = hwm[0] / 1024 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"wall": wall, "peak_mb": peak,
                  "voxels": int((m.counts > 0).sum()), "total": int(m.counts.sum() + m.outside)}))
"""


def run(quick: bool = False) -> None:
    n = 1_000_000 if quick else 10_000_000
    print(f"\nworkspace: UR5e reachability map, {n:,} samples, 5 cm voxels (each path in its own process)")
    print(f"  {'path':<44}{'wall s':>16}{'samples/s':>16}{'peak MB':>16}")
    ref = None
    for mode in ("numpy", "dask-threads", "dask-localcluster-2proc"):
        out = subprocess.run([sys.executable, "-c", CODE, mode, str(n)], capture_output=True, text=True)
        if out.returncode != 0:
            print(f"  {mode:<44}failed: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
            continue
        d = json.loads(out.stdout.strip().splitlines()[-1])
        same = "" if ref is None else ("  same map" if (d["voxels"], d["total"]) == ref else "  DIFFERENT map")
        ref = ref or (d["voxels"], d["total"])
        print(f"  {mode:<44}{d['wall']:>16.2f}{n / d['wall']:>16,.0f}{d['peak_mb']:>16.0f}{same}")
    print("  (dask-localcluster peak MB is the client process only; each worker holds one chunk at a time)")
