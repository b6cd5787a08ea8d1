"""``python -m bench sim``: the simulated controller's RTDE package period while many clients stream.

A simulator in a child process (as ``framekin sim`` runs); N−1 ur_rtde ``RTDEReceiveInterface``
clients stream the default recipe at 500 Hz; one plain socket client streams ``timestamp`` and
``actual_q`` at 500 Hz and records, for each package, when it reached the client's socket (the
kernel's receive timestamp, ``SO_TIMESTAMPNS``) and when the client read it. Reported for both: the
period's median, p99 and maximum (target: p99 ≤ 2.5 ms with 40 clients), the controller
timestamps' steps (a frozen clock shows as repeats), and the time the machine's hypervisor took
the cores away during the run (``steal`` in ``/proc/stat``: a virtual machine's cores paused, which
no program inside it can help).
"""

from __future__ import annotations

import os
import socket
import struct
import sys
import time

import numpy as np

_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux's value; Python does not name it
_PACKAGE = 3 + 1 + 8 + 6 * 8  # header, recipe id, timestamp, actual_q


def _steal_s() -> float:
    """Seconds of every core's steal time so far (0 where ``/proc/stat`` has none)."""
    try:
        with open("/proc/stat") as fh:
            fields = fh.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def _measure(host: str, seconds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Periods (ms) at the socket and as read, and the controller timestamps' steps (s)."""
    from drivers import rtde_protocol as rp
    from drivers.rtde_protocol import MessageType as MT

    s = socket.create_connection((host, 30004), timeout=5)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    kernel_stamps = sys.platform.startswith("linux")
    if kernel_stamps:
        s.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
    s.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
    rp.read_message(s)
    s.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 500.0) + b"timestamp,actual_q"))
    rp.read_message(s)
    s.sendall(rp.pack(MT.CONTROL_PACKAGE_START))
    rp.read_message(s)
    read, arrived, stamps = [], [], []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        data, anc, _, _ = s.recvmsg(_PACKAGE, 64)  # one package a call: each gets its own stamp
        while len(data) < _PACKAGE and data:  # split across segments: the rest follows at once
            data += s.recv(_PACKAGE - len(data))
        if not data:
            break
        size, kind = struct.unpack_from(">HB", data)
        assert size == _PACKAGE and kind == MT.DATA_PACKAGE, (size, kind)
        read.append(time.perf_counter())
        for _level, typ, raw in anc:
            if typ == _SO_TIMESTAMPNS:
                sec, ns = struct.unpack("qq", raw[:16])
                arrived.append(sec + ns * 1e-9)
        stamps.append(struct.unpack_from(">d", data, 4)[0])
    s.close()
    at_socket = np.diff(arrived[50:]) * 1e3 if len(arrived) == len(read) else np.full(1, np.nan)
    return at_socket, np.diff(read[50:]) * 1e3, np.diff(stamps[50:])


def _row(dt: np.ndarray) -> str:
    return f"median {np.median(dt):5.2f} ms, p99 {np.percentile(dt, 99):5.2f} ms, max {dt.max():6.2f} ms"


def run(quick: bool = False) -> None:
    try:
        import rtde_receive
    except ImportError:
        print("\nsim: needs ur_rtde (extra 'ur')")
        return
    from drivers.sim.simulator import SimulatorProcess, free_loopback_host

    seconds = 3.0 if quick else 10.0
    print(f"\nsim: RTDE package period at one client while others stream at 500 Hz ({seconds:g} s each)")
    for n in (1, 10, 40):
        host = free_loopback_host(None)
        with SimulatorProcess(model="ur5e", host=host):
            others = [rtde_receive.RTDEReceiveInterface(host, 500.0) for _ in range(n - 1)]
            time.sleep(0.5)
            steal0 = _steal_s()
            at_socket, as_read, steps = _measure(host, seconds)
            steal = _steal_s() - steal0
            for o in others:
                o.disconnect()
        print(f"  {n:3d} clients, at the socket: {_row(at_socket)}")
        print(f"               as read:       {_row(as_read)}")
        print(
            f"               controller time repeated in {np.mean(steps == 0) * 100:.1f}% of packages; "
            f"cores stolen by the hypervisor: {steal * 1e3:.0f} ms"
        )
