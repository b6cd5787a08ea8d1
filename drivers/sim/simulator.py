"""A simulated UR controller on a loopback address, driven by ur_rtde's clients unchanged.

``RTDESimulator("ur5e", host="127.0.0.2").start()`` serves, on that address, what a UR controller
serves: the dashboard server (29999), the script ports (30001–30003) that ur_rtde's
``RTDEControlInterface`` uploads its control script to, and RTDE (30004) with output recipes (the
arm's state at the client's frequency) and input recipes (registers, speed slider, standard and
tool outputs). The arm is a :class:`~drivers.sim.controller.Controller` stepping at the
controller's rate (500 Hz e-Series, 125 Hz CB3) with framekin's kinematics; the commands of the
control script are carried out by :class:`~drivers.sim.urscript.ControlScript`. ur_rtde dials fixed
ports, so several simulators run side by side on 127.0.0.2, 127.0.0.3, ...

The arm can instead play back joint values (a CSV/NPZ file, or ``trajectory="demo"``: a smooth
built-in motion), carry a calibration (its FK then differs from the nominal model as a real arm's
does), measurement noise, and faults for tests (drop the connection, stall, send a malformed
package, or never answer).
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from drivers.sim.controller import Controller
from drivers.sim.event_loop import EventLoop
from drivers.sim.ports import DashboardSession, ScriptSession
from drivers.sim.rtde_service import RtdeClient, RtdeService
from drivers.sim.startup import CONTROLLER_PORTS, free_loopback_host, load_trajectory, warm_up_kernels
from frames.rotations import matrix_to_pose

__all__ = ["RTDESimulator", "SimulatorProcess", "load_trajectory", "free_loopback_host", "HOME", "CONTROLLER_PORTS"]

_LOG = logging.getLogger("framekin.sim")

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


CLOCK_NICE = -10  # the clock thread's nice value where it may take one (a controller runs real-time)


def _raise_priority() -> None:
    """Give the calling thread (the clock) nice :data:`CLOCK_NICE`, where this process may (root, or
    ``RLIMIT_NICE``); otherwise it keeps the normal priority. On a busy machine the packages then go
    out at their ticks although many clients poll beside it (ur_rtde's receive thread wakes about
    4,000 times a second)."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), CLOCK_NICE)
    except (OSError, AttributeError) as exc:  # not permitted, or not Linux
        _LOG.debug("clock thread keeps the normal priority (%s)", exc)


class RTDESimulator(RtdeService):
    """A simulated UR controller.

    Parameters
    ----------
    model : str or URRobot
        The arm (``calibration`` and ``tcp_offset`` are applied to a catalog name).
    host : str
        The loopback address to serve on.
    port : int
        The RTDE port (30004; 0 picks a free one and serves RTDE only, for protocol tests).
    trajectory : array (n, 6), path, "demo" or None
        Play back joint values at ``trajectory_rate`` Hz (looping) instead of obeying commands;
        ``"demo"``: a smooth built-in motion; None: the arm obeys ur_rtde's commands.
    time_scale : float
        The controller clock runs this many times faster than real time (timestamps too).
    floor : float or None
        A TCP below ``z = floor`` (m, in the base) is a protective stop; None switches it off.
    scene, scene_margin : Scene or path, float
        A cell holding the arm (a :class:`kinematics.collision.Scene` or its file): a move that
        would bring a checked pair within ``scene_margin`` of contact stops before it.
    powered : bool
        Start RUNNING (default); False: POWER_OFF (the dashboard's power on and brake release start it).
    q0 : array (6,)
        Joint values at start (UR's home pose by default).
    noise : float
        Standard deviation (rad) of the noise added to the published ``actual_q``.
    drop_after, stall_after, malformed_after : int, optional
        Faults: close the connection, stop sending (socket left open), or send one
        malformed package, after that many data packages.
    silent : bool
        Accept connections and never answer (a host that hangs).
    log_path : path, optional
        Append the controller timestamp of every data package sent to this file (written just
        before the package is sent: a package that was sent is always in it).
    """

    def __init__(
        self,
        model="ur5e",
        host: str = "127.0.0.1",
        port: int = 30004,
        trajectory=None,
        trajectory_rate: float = 125.0,
        calibration=None,
        tcp_offset=None,
        noise: float = 0.0,
        drop_after: int | None = None,
        stall_after: int | None = None,
        malformed_after: int | None = None,
        silent: bool = False,
        controller_version: Sequence[int] = (5, 15, 0, 0),
        seed: int = 0,
        log_path: str | os.PathLike | None = None,
        max_frequency: float | None = None,
        time_scale: float = 1.0,
        floor: float | None = 0.0,
        powered: bool = True,
        q0=None,
        scene=None,
        scene_margin: float = 0.0,
    ) -> None:
        from kinematics import ur

        self.robot = (
            ur.model(model, tcp_offset=tcp_offset, calibration=calibration) if isinstance(model, str) else model
        )
        self.host, self.port = host, port
        self.demo = isinstance(trajectory, str) and trajectory == "demo"
        if isinstance(trajectory, (str, os.PathLike)) and not self.demo:
            trajectory = load_trajectory(trajectory)
        self.trajectory = None if trajectory is None or self.demo else np.asarray(trajectory, float)
        self.trajectory_rate = trajectory_rate
        self.noise = noise
        self.drop_after, self.stall_after, self.malformed_after = drop_after, stall_after, malformed_after
        if not (isinstance(time_scale, (int, float)) and time_scale > 0):
            raise ValueError(f"time_scale must be a positive number, got {time_scale!r}")
        self.time_scale = float(time_scale)
        name = getattr(self.robot, "model_name", "ur5e")
        e_series = name.endswith("e") or name in ("ur20", "ur30")
        # e-Series controllers run and stream at 500 Hz, CB3 at 125 Hz (UR's RTDE guide)
        self.max_frequency = max_frequency or (500.0 if e_series else 125.0)
        start_q = HOME if q0 is None else np.asarray(q0, float)
        if isinstance(scene, (str, os.PathLike)):
            from kinematics.collision import Scene

            scene = Scene.load(scene)
        if scene is not None and (len(scene.robots) != 1 or scene.dof != 6):
            raise ValueError(f"the simulator's scene must hold its one arm (6 joints); this one has {scene.dof} joints")
        self.controller = Controller(
            self.robot, 1.0 / (500.0 if e_series else 125.0), start_q, floor, powered, scene, scene_margin
        )
        self._log = None if log_path is None else open(log_path, "a", encoding="utf-8")  # noqa: SIM115
        self.silent = silent
        self.controller_version = tuple(int(x) for x in controller_version)
        self._rng = np.random.default_rng(seed)
        self._socks: list[socket.socket] = []
        self._sock: socket.socket | None = None  # the RTDE listener
        self._threads: list[threading.Thread] = []  # the event loop and the clock
        self._stop = threading.Event()
        self._loop = EventLoop(self._stop)  # every port's connections, one thread
        self._owners: dict[str, RtdeClient] = {}  # input field -> the connection whose recipe holds it
        self._clients: set[RtdeClient] = set()  # the RTDE connections (streaming or not)
        self._plans: dict = {}  # recipe -> its packing (RtdeService._plan)
        self._warned: set = set()
        self._t0 = time.monotonic()
        self.packages_sent = 0

    @property
    def connections(self) -> int:
        """How many connections were accepted since the start (every port)."""
        return self._loop.accepted

    @property
    def open_connections(self) -> int:
        """How many connections are open now (every port)."""
        return len(self._loop.open)

    # ------------------------------------------------------------ the arm
    def joints_at(self, t: float) -> np.ndarray:
        """The arm's true joint values at controller time ``t`` (s since start).

        Parameters
        ----------
        t : float

        Returns
        -------
        ndarray
        """
        if self.trajectory is not None:
            i = int(t * self.trajectory_rate) % len(self.trajectory)
            return self.trajectory[i].copy()
        if self.demo:
            w = 2 * np.pi * np.array([0.05, 0.07, 0.09, 0.11, 0.13, 0.17])
            return HOME + 0.4 * np.sin(w * t + np.arange(6))
        return self.controller.q.copy()

    def _values(self, t: float) -> dict:
        """The RTDE output variables at controller time ``t`` (a played-back recording decides the
        joints; measurement noise added)."""
        vals = self.controller.values()
        if self.trajectory is not None or self.demo:  # played back: the recording decides
            q = self.joints_at(t)
            pose = matrix_to_pose(self.robot.fk(q))
            vals.update(timestamp=t, actual_q=q, target_q=q, actual_TCP_pose=pose, target_TCP_pose=pose)
        if self.noise:
            vals["actual_q"] = vals["actual_q"] + self._rng.normal(0, self.noise, 6)
        return vals

    # ---------------------------------------------------------- the server
    def start(self) -> RTDESimulator:
        """Listen and serve in background threads; returns self."""
        took = warm_up_kernels(self.robot)  # compile or load every kernel now, before any client waits
        if took > 1.0:
            _LOG.info("kernels ready in %.1f s (compiled on a first run, loaded from the cache after)", took)
        ctrl = self.controller
        servers: list[tuple[int, Any]] = [(self.port, lambda conn: RtdeClient(conn, self))]
        if self.port != 0:  # a full controller; port 0 is the bare RTDE server of protocol tests
            servers.append((29999, lambda conn: DashboardSession(conn, ctrl)))
            servers += [(p, lambda conn: ScriptSession(conn, ctrl)) for p in (30001, 30002, 30003)]
        try:
            for port, make_session in servers:
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind((self.host, port))
                s.listen(socket.SOMAXCONN)  # many idle clients must not queue behind each other
                self._socks.append(s)
                self._loop.listen(s, make_session)
        except OSError as exc:
            for s in self._socks:
                s.close()
            raise OSError(f"simulated controller: cannot listen on {self.host}:{port} ({exc})") from exc
        self._sock = self._socks[0]
        self._t0 = time.monotonic()
        self._threads = [
            threading.Thread(target=self._loop.run, name="sim-io", daemon=True),
            threading.Thread(target=self._clock, name="sim-clock", daemon=True),
        ]
        for th in self._threads:
            th.start()
        return self

    def stop(self) -> None:
        """Close every connection (the event loop does, as it ends) and join the threads."""
        self._stop.set()
        for th in self._threads:
            th.join(timeout=5)
        for s in self._socks:
            s.close()
        self._socks, self._sock = [], None

    def __enter__(self) -> RTDESimulator:
        return self.start() if self._sock is None else self

    def __exit__(self, *exc) -> None:
        self.stop()

    def serve_forever(self, parent_pid: int | None = None) -> None:
        """Block until interrupted (for ``framekin sim``), or until process ``parent_pid`` has ended.

        Parameters
        ----------
        parent_pid : int, optional
        """
        if self._sock is None:
            self.start()
        try:
            while not self._stop.wait(0.5):
                if parent_pid is not None and os.getppid() != parent_pid:
                    break  # orphaned (the parent was killed): a simulator nobody can stop would eat a core
        finally:
            self.stop()

    def _clock(self) -> None:
        """Step the controller so that its time keeps up with ``time_scale`` × the wall clock, and
        send the RTDE packages due after each step (:meth:`RtdeService._send_due`); sleep until the
        next step."""
        _raise_priority()
        ctrl, period, loop = self.controller, self.controller.period, self._loop
        t_wall0, t_ctrl0 = time.monotonic(), ctrl.t
        spin = 0.0002 if self.time_scale <= 1.0 else 0.0  # package timing matters at real time only
        while not self._stop.is_set():
            now = time.monotonic()
            goal = t_ctrl0 + (now - t_wall0) * self.time_scale
            n = 0
            while ctrl.t + 0.5 * period < goal and n < 2000:
                try:
                    ctrl.step()
                except Exception:  # noqa: BLE001 - nothing a client sends may stop the controller's time
                    _LOG.exception("controller step failed (the clock goes on)")
                    ctrl.t += period
                n += 1
            if n == 2000:  # the machine cannot keep up: the controller clock slows instead of jumping
                t_wall0, t_ctrl0 = time.monotonic(), ctrl.t
            try:  # packages go out at controller ticks, as a controller's do: those due within half a tick
                self._send_due(time.monotonic() + 0.5 * period / self.time_scale)
            except Exception:  # noqa: BLE001 - a client's package must not stop the clock either
                _LOG.exception("sending RTDE packages failed (the clock goes on)")
            now = time.monotonic()
            next_step = t_wall0 + (ctrl.t + 0.5 * period - t_ctrl0) / self.time_scale
            wake = max(min(next_step, now + 0.002), now + 0.0005)  # a faster clock steps in small batches
            loop.ticks += 1
            loop.clock_due = wake  # a busy event loop pauses for the next tick (EventLoop.pause_if_due)
            time.sleep(max(0.0, wake - now - spin))
            while time.monotonic() < wake:  # the last 0.2 ms at real time: sleep() overshoots by that much
                time.sleep(0)


def _serve_in_child(kwargs: dict, ready, parent_pid: int) -> None:
    import logging

    logging.basicConfig(
        level=logging.DEBUG if os.environ.get("FRAMEKIN_SIM_DEBUG", "0") not in ("", "0") else logging.INFO,
        format="framekin sim: %(message)s",
    )
    sys.setswitchinterval(0.0005)  # the controller clock thread must not delay the servers' replies
    sim = RTDESimulator(**kwargs)
    sim.start()
    ready.set()
    sim.serve_forever(parent_pid)


class SimulatorProcess:
    """Run an :class:`RTDESimulator` in a child process (keyword arguments as its).

    ur_rtde's C++ client holds Python's lock while it waits for the controller, so a simulator
    thread in the same process could never answer it; a child process can. Use as a context
    manager; ``stop()`` terminates and joins it.

    Parameters
    ----------
    **kwargs : object
    """

    def __init__(self, **kwargs) -> None:
        import multiprocessing as mp

        self.kwargs = kwargs
        self.host = kwargs.get("host", "127.0.0.1")
        self.port = kwargs.get("port", 30004)
        ctx = mp.get_context("spawn")
        self._ready = ctx.Event()
        self._proc = ctx.Process(target=_serve_in_child, args=(kwargs, self._ready, os.getpid()), daemon=True)

    def start(self, timeout: float = 120.0) -> SimulatorProcess:
        """Start the child process and return once every port answers (or raise why not).

        Parameters
        ----------
        timeout : float
            Seconds to wait for the servers (a cold start warms the kernels up first).

        Returns
        -------
        SimulatorProcess
            This object, for ``sim = SimulatorProcess(...).start()``.
        """
        self._proc.start()
        end = time.monotonic() + timeout  # a cold start compiles the kernels first: ~25 s here
        while not self._ready.wait(0.1):
            if not self._proc.is_alive():  # it said why on stderr (a port in use, a bad argument)
                code = self._proc.exitcode
                raise RuntimeError(f"simulated controller on {self.host}:{self.port} exited on start (code {code})")
            if time.monotonic() > end:
                self.stop()
                raise RuntimeError(f"simulated controller did not start on {self.host}:{self.port} within {timeout} s")
        return self

    def stop(self) -> None:
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=10)

    def __enter__(self) -> SimulatorProcess:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
