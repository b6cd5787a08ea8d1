"""A loopback RTDE emulator: a virtual UR arm that the real ``ur_rtde`` client can connect to.

``RTDESimulator("ur5e").start()`` listens on ``127.0.0.1:30004`` (ur_rtde
always dials 30004; use another loopback address such as 127.0.0.2 to run
several side by side) and streams ``U`` data packages at the frequency the
client asks for. The arm is a framekin :class:`~kinematics.Robot` following a
smooth built-in motion or joint values from a CSV/NPZ file; it can carry a
calibration (so it disagrees with the nominal model the way a real arm does),
measurement noise, and faults for tests (drop the connection, stall, send a
malformed package, or never answer at all).
"""

from __future__ import annotations

import contextlib
import logging
import os
import select
import socket
import struct
import threading
import time
from collections.abc import Sequence

import numpy as np

from frames.rotations import matrix_to_pose

from . import rtde_protocol as rp
from .rtde_protocol import MessageType as MT

__all__ = ["RTDESimulator", "load_trajectory", "free_loopback_host"]

_LOG = logging.getLogger("framekin.sim")

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


def load_trajectory(path) -> np.ndarray:
    """Joint values ``(n, 6)`` from a CSV (one row each, optional header) or an NPZ (array ``q``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    ndarray, shape (n, 6)
    """
    from frames._checks import check_input_file

    path = check_input_file(path, ValueError, "trajectory")
    if path.endswith(".npz"):
        with np.load(path) as z:
            q = np.asarray(z["q"] if "q" in z else z[z.files[0]], float)
    else:
        q = np.loadtxt(path, delimiter=",", ndmin=2, comments="#", skiprows=1 if not _first_is_numeric(path) else 0)
    if q.ndim != 2 or q.shape[1] < 6:
        raise ValueError(f"trajectory {path!r}: expected rows of 6 joint values, got shape {q.shape}")
    return q[:, -6:]


def _first_is_numeric(path: str) -> bool:
    with open(path, encoding="utf-8") as fh:
        first = fh.readline().split(",")[0].strip()
    try:
        float(first)
        return True
    except ValueError:
        return False


def free_loopback_host(port: int = 30004, start: int = 2) -> str:
    """A loopback address ``127.0.0.N`` whose ``port`` is free (for emulators side by side).

    Parameters
    ----------
    port : int
    start : int
        The first N of 127.0.0.N to try.

    Returns
    -------
    str
    """
    for n in list(range(start, 255)):
        host = f"127.0.0.{n}"
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.bind((host, port))
            return host
        except OSError:
            continue
        finally:
            s.close()
    raise OSError(f"no free loopback address for port {port}")


class RTDESimulator:
    """A virtual UR controller's RTDE interface.

    Parameters
    ----------
    model : str or Robot
        The arm whose kinematics produce ``actual_TCP_pose`` (``calibration`` is applied to it).
    trajectory : array (n, 6), path, or None
        Joint values played back at ``trajectory_rate`` Hz (looping); None: a smooth built-in motion.
    noise : float
        Standard deviation (rad) of the noise added to the published ``actual_q``.
    drop_after, stall_after, malformed_after : int, optional
        Faults: close the connection, stop sending (socket left open), or send one
        malformed package, after that many data packages.
    silent : bool
        Accept connections and never answer (a host that hangs).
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
    ) -> None:
        from kinematics import ur

        self.robot = (
            ur.model(model, tcp_offset=tcp_offset, calibration=calibration) if isinstance(model, str) else model
        )
        self.host, self.port = host, port
        if isinstance(trajectory, (str, os.PathLike)):
            trajectory = load_trajectory(trajectory)
        self.trajectory = None if trajectory is None else np.asarray(trajectory, float)
        self.trajectory_rate = trajectory_rate
        self.noise = noise
        self.drop_after, self.stall_after, self.malformed_after = drop_after, stall_after, malformed_after
        if not (isinstance(time_scale, (int, float)) and time_scale > 0):
            raise ValueError(f"time_scale must be a positive number, got {time_scale!r}")
        self.time_scale = float(time_scale)  # the controller clock runs this many times faster than real time
        # e-Series controllers stream at up to 500 Hz, CB3 at 125 Hz (UR's RTDE guide)
        name = getattr(self.robot, "model_name", "ur5e")
        self.max_frequency = max_frequency or (500.0 if name.endswith("e") or name in ("ur20", "ur30") else 125.0)
        self._log = None if log_path is None else open(log_path, "a", encoding="utf-8")  # noqa: SIM115
        self.silent = silent
        self.controller_version = tuple(int(x) for x in controller_version)
        self._rng = np.random.default_rng(seed)
        self._sock: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._conns: list[socket.socket] = []
        self._stop = threading.Event()
        self._t0 = time.monotonic()
        self.packages_sent = 0
        self.connections = 0

    # ------------------------------------------------------------ the arm
    def joints_at(self, t: float) -> np.ndarray:
        """The virtual arm's true joint values at time ``t`` (s since start)."""
        if self.trajectory is not None:
            i = int(t * self.trajectory_rate) % len(self.trajectory)
            return self.trajectory[i].copy()
        w = 2 * np.pi * np.array([0.05, 0.07, 0.09, 0.11, 0.13, 0.17])
        return HOME + 0.4 * np.sin(w * t + np.arange(6))

    def _values(self, names: list[str], t: float) -> dict:
        q = self.joints_at(t)
        T = self.robot.fk(q)
        pose = matrix_to_pose(T)
        measured = q + (self._rng.normal(0, self.noise, 6) if self.noise else 0.0)
        return {
            "timestamp": t,
            "actual_q": measured,
            "target_q": q,
            "actual_TCP_pose": pose,
            "target_TCP_pose": pose,
            "robot_mode": 7,
            "safety_mode": 1,
            "safety_status": 1,
            "runtime_state": 2,
            "speed_scaling": 1.0,
            "target_speed_fraction": 1.0,
            "speed_scaling_combined": 1.0,
            "joint_mode": [253] * 6,
            "robot_status_bits": 3,
        }

    # ---------------------------------------------------------- the server
    def start(self) -> RTDESimulator:
        """Listen on ``host:port`` and serve in background threads; returns self."""
        self.robot.fk(np.zeros(self.robot.dof))  # load the compiled kernels now, not in the first package
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((self.host, self.port))
        s.listen(socket.SOMAXCONN)  # many idle clients must not queue behind each other
        s.settimeout(0.1)
        self._sock = s
        self._t0 = time.monotonic()
        th = threading.Thread(target=self._accept_loop, name="rtde-sim-accept", daemon=True)
        th.start()
        self._threads.append(th)
        return self

    def stop(self) -> None:
        """Close every connection and join every thread."""
        self._stop.set()
        for c in list(self._conns):
            with contextlib.suppress(OSError):
                c.shutdown(socket.SHUT_RDWR)
            c.close()
        for th in self._threads:
            th.join(timeout=5)
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> RTDESimulator:
        return self.start() if self._sock is None else self

    def __exit__(self, *exc) -> None:
        self.stop()

    def serve_forever(self) -> None:
        """Block until interrupted (for ``framekin sim``)."""
        if self._sock is None:
            self.start()
        try:
            while not self._stop.wait(0.5):
                pass
        finally:
            self.stop()

    def _accept_loop(self) -> None:
        sock = self._sock
        assert sock is not None  # start() sets it before this thread runs
        while not self._stop.is_set():
            try:
                conn, _ = sock.accept()
            except (TimeoutError, OSError):
                continue
            self.connections += 1
            conn.settimeout(None)  # accepted sockets inherit the listener's 0.1 s timeout
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._conns.append(conn)
            th = threading.Thread(target=self._serve, args=(conn,), name="rtde-sim-conn", daemon=True)
            th.start()
            self._threads.append(th)

    def _serve(self, conn: socket.socket) -> None:
        try:
            peer = "{}:{}".format(*conn.getpeername()[:2])
        except OSError:
            peer = "?"
        recipe: list[str] = []
        period = 1 / 125.0
        streaming = False
        sent = 0
        next_t = time.monotonic()
        try:
            while not self._stop.is_set():
                timeout = max(0.0, next_t - time.monotonic()) if streaming else 0.25
                ready, _, _ = select.select([conn], [], [], timeout)
                if ready:
                    msg = rp.read_message(conn)
                    if msg is None:
                        return
                    if self.silent:
                        continue
                    kind, body = msg
                    if kind == MT.REQUEST_PROTOCOL_VERSION:
                        conn.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, b"\x01"))
                    elif kind == MT.GET_URCONTROL_VERSION:
                        conn.sendall(rp.pack(MT.GET_URCONTROL_VERSION, struct.pack(">IIII", *self.controller_version)))
                    elif kind == MT.CONTROL_PACKAGE_SETUP_OUTPUTS:
                        if len(body) < 8:
                            raise ValueError(f"output setup of {len(body)} bytes, expected a frequency and names")
                        freq = struct.unpack(">d", body[:8])[0]
                        recipe = [n for n in body[8:].decode().split(",") if n]
                        if not (0 < freq <= self.max_frequency):  # the controller refuses such a recipe
                            _LOG.info("%s: refused output frequency %g Hz (1..%g)", peer, freq, self.max_frequency)
                            recipe = []
                            conn.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, b"\x00"))
                            continue
                        period = 1.0 / freq
                        types = [rp.OUTPUTS.get(n, "NOT_FOUND") for n in recipe]
                        conn.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, b"\x01" + ",".join(types).encode()))
                    elif kind == MT.CONTROL_PACKAGE_SETUP_INPUTS:
                        names = [n for n in body.decode().split(",") if n]
                        conn.sendall(
                            rp.pack(
                                MT.CONTROL_PACKAGE_SETUP_INPUTS, b"\x01" + ",".join("IN_USE" for _ in names).encode()
                            )
                        )
                    elif kind == MT.CONTROL_PACKAGE_START:
                        streaming = bool(recipe) and all(n in rp.OUTPUTS for n in recipe)
                        conn.sendall(rp.pack(MT.CONTROL_PACKAGE_START, b"\x01" if streaming else b"\x00"))
                        next_t = time.monotonic()
                    elif kind == MT.CONTROL_PACKAGE_PAUSE:
                        streaming = False
                        conn.sendall(rp.pack(MT.CONTROL_PACKAGE_PAUSE, b"\x01"))
                    continue
                if not streaming:
                    continue
                if self.drop_after is not None and sent >= self.drop_after:
                    return
                if self.stall_after is not None and sent >= self.stall_after:
                    streaming = False  # keep the socket open, send nothing more
                    continue
                if self.malformed_after is not None and sent == self.malformed_after:
                    conn.sendall(struct.pack(">HB", 3 + 5, MT.DATA_PACKAGE) + b"\x01\xff\xff\xff\xff")
                    sent += 1
                    continue
                t_pkg = (time.monotonic() - self._t0) * self.time_scale  # the controller's (scaled) clock
                conn.sendall(self._package(recipe, t_pkg))
                sent += 1
                self.packages_sent += 1
                if self._log is not None:
                    self._log.write(f"{t_pkg!r}\n")
                    self._log.flush()
                next_t += period
                if next_t < time.monotonic() - 0.5:  # fell far behind (a paused debugger): resync
                    next_t = time.monotonic()
        except OSError:
            return
        except Exception as exc:  # a malformed client message: one line, this client only
            _LOG.warning("%s: closed, bad client message (%s: %s)", peer, type(exc).__name__, exc)
            return
        finally:
            with contextlib.suppress(OSError):
                conn.close()
            if conn in self._conns:
                self._conns.remove(conn)

    def _package(self, recipe: list[str], t: float) -> bytes:
        vals = self._values(recipe, t)
        out = [b"\x01"]
        for name in recipe:
            typ = rp.OUTPUTS[name]
            default = 0 if rp.TYPE_FORMATS[typ][0] not in "36" else [0] * int(rp.TYPE_FORMATS[typ][0])
            if typ == "BOOL":
                default = False
            out.append(rp.field_bytes(typ, vals.get(name, default)))
        return rp.pack(MT.DATA_PACKAGE, b"".join(out))


def _serve_in_child(kwargs: dict, ready) -> None:
    sim = RTDESimulator(**kwargs)
    sim.start()
    ready.set()
    sim.serve_forever()


class SimulatorProcess:
    """Run an :class:`RTDESimulator` in a child process.

    ur_rtde's C++ client holds Python's GIL while it waits for the controller,
    so an emulator thread in the same process could never answer it. A child
    process can. Use as a context manager; ``stop()`` terminates and joins it.
    """

    def __init__(self, **kwargs) -> None:
        import multiprocessing as mp

        self.kwargs = kwargs
        self.host = kwargs.get("host", "127.0.0.1")
        self.port = kwargs.get("port", 30004)
        ctx = mp.get_context("spawn")
        self._ready = ctx.Event()
        self._proc = ctx.Process(target=_serve_in_child, args=(kwargs, self._ready), daemon=True)

    def start(self, timeout: float = 30.0) -> SimulatorProcess:
        self._proc.start()
        if not self._ready.wait(timeout):
            self.stop()
            raise RuntimeError(f"RTDE emulator did not start on {self.host}:{self.port} within {timeout} s")
        return self

    def stop(self) -> None:
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join(timeout=10)

    def __enter__(self) -> SimulatorProcess:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
