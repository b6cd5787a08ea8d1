"""``python -m bench bags``: peak memory of ``framekin echo`` and ``view-frames`` on a long bag.

The bag (2,000,000 ``/tf`` messages, MCAP; 200,000 with ``--quick``) is written once into a
temporary folder from one serialized message whose stamp bytes are patched, so writing it costs
seconds, not the bag's worth of serialization. Each command runs in a fresh process; its peak
resident memory is the kernel's ``ru_maxrss`` of that child. For comparison, the same for the
whole bag read into a TransformBuffer (what echo did before it streamed).
"""

from __future__ import annotations

import resource
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _write(path: Path, n: int) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    msg = T["tf2_msgs/msg/TFMessage"](
        transforms=[
            T["geometry_msgs/msg/TransformStamped"](
                header=T["std_msgs/msg/Header"](
                    stamp=T["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="odom"
                ),
                child_frame_id="base",
                transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                    rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
            )
        ]
    )
    raw = bytearray(ts.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"))
    # CDR: 4 bytes encapsulation, 4 bytes sequence length, then the header's sec (int32), nanosec (uint32)
    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with w:
        c = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts)
        for k in range(n):
            ns = 1_700_000_000_000_000_000 + k * 1_000_000  # 1 kHz
            sec, nsec = divmod(ns, 10**9)
            struct.pack_into("<iI", raw, 8, sec, nsec)
            raw_x = struct.pack("<d", float(k) * 1e-3)
            i = raw.find(b"base") + 8  # after the child name (and its padding): translation.x
            raw[i : i + 8] = raw_x
            w.write(c, ns, bytes(raw))


def _peak(code: str) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    took = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss  # the largest child so far (KiB)
    return max(after, before) / 1024, took


def run(quick: bool = False) -> None:
    n = 200_000 if quick else 2_000_000
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / "long"
        t0 = time.perf_counter()
        _write(bag, n)
        print(f"\nbags: {n:,} /tf messages, MCAP, written in {time.perf_counter() - t0:.1f} s")
        cases = [
            (
                "framekin echo (streamed)",
                f"from framekin.cli import main; main(['echo', {str(bag)!r}, 'odom', 'base'])",
            ),
            (
                "framekin view-frames (streamed)",
                f"from framekin.cli import main; main(['view-frames', {str(bag)!r}, '-o', {str(Path(d) / 'f.dot')!r}])",
            ),
            (
                "TransformBuffer.from_bag (whole bag)",
                f"from frames import TransformBuffer; TransformBuffer.from_bag({str(bag)!r})",
            ),
        ]
        for name, code in cases:  # smallest first: ru_maxrss of children only grows
            peak, took = _peak(code)
            print(f"  {name:40s} peak {peak:8.0f} MiB  {took:6.1f} s")
