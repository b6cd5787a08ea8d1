"""Commands about robots on the network: sim (a simulated UR controller) and plot-monitor."""

from __future__ import annotations

import contextlib


def cmd_sim(a) -> int:
    import logging
    import sys

    from drivers.sim.simulator import RTDESimulator

    sys.setswitchinterval(0.0005)  # the controller clock thread must not delay the servers' replies

    logging.basicConfig(level=sim_log_level(a.log_level), format="framekin sim: %(message)s")  # a line per event

    sim = RTDESimulator(
        a.model,
        host=a.host,
        port=a.port,
        trajectory=a.trajectory,
        calibration=a.calibration,
        noise=a.noise,
        drop_after=a.drop_after,
        stall_after=a.stall_after,
        time_scale=a.time_scale,
        tcp_offset=a.tcp_offset,
        floor=None if a.no_floor else a.floor,
        powered=not a.power_off,
        q0=a.q0,
        scene=a.scene,
        scene_margin=a.scene_margin,
    )
    logging.getLogger("framekin.sim").info(
        "loading the kinematics kernels (a machine's first start compiles them, about half a minute)"
    )
    sim.start()
    print(
        f"simulated {sim.robot.name} controller on {a.host} (dashboard 29999, scripts 30001-30003, "
        f"RTDE {a.port}); Ctrl-C stops it",
        flush=True,
    )
    with contextlib.suppress(KeyboardInterrupt):
        sim.serve_forever()
    return 0


def sim_log_level(name: str | None) -> int:
    """The simulator's log level: ``--log-level``, else DEBUG where ``FRAMEKIN_SIM_DEBUG`` is set
    (to anything but ``0`` or nothing), else INFO."""
    import logging
    import os

    if name:
        return getattr(logging, name.upper())
    return logging.DEBUG if os.environ.get("FRAMEKIN_SIM_DEBUG", "0") not in ("", "0") else logging.INFO


def cmd_monitor_plot(a) -> int:
    from drivers.ur.plot import plot_monitor

    plot_monitor(a.file, a.output)
    print(f"wrote {a.output}")
    return 0
