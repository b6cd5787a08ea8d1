"""``python -m bench sim``: the simulated controller's RTDE package period while many clients stream.

A simulator in a child process (as ``framekin sim`` runs); N−1 ur_rtde ``RTDEReceiveInterface``
clients stream the default recipe at 500 Hz; one plain socket client streams ``timestamp`` and
``actual_q`` at 500 Hz and records when each package arrives. Reported: the arrival period's
median, p99 and maximum (target: p99 ≤ 2.5 ms with 40 clients), and the controller timestamps'
steps (a frozen clock shows as repeats).
"""

from __future__ import annotations

import socket
import struct
import time

import numpy as np


def _measure(host: str, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    from drivers import rtde_protocol as rp
    from drivers.rtde_protocol import MessageType as MT

    s = socket.create_connection((host, 30004), timeout=5)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    s.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
    rp.read_message(s)
    s.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 500.0) + b"timestamp,actual_q"))
    rp.read_message(s)
    s.sendall(rp.pack(MT.CONTROL_PACKAGE_START))
    rp.read_message(s)
    arrivals, stamps = [], []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg = rp.read_message(s)
        if msg is None:
            break
        kind, body = msg
        if kind == MT.DATA_PACKAGE:
            arrivals.append(time.perf_counter())
            stamps.append(struct.unpack(">d", body[1:9])[0])
    s.close()
    return np.diff(arrivals[50:]) * 1e3, np.diff(stamps[50:])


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
            dt, steps = _measure(host, seconds)
            for o in others:
                o.disconnect()
        print(
            f"  {n:3d} clients: period median {np.median(dt):5.2f} ms, p99 {np.percentile(dt, 99):5.2f} ms, "
            f"max {dt.max():6.2f} ms; controller time repeated in {np.mean(steps == 0) * 100:4.1f}% of packages"
        )
