"""Compare a real UR arm with the model, over ``ur_rtde`` (extra ``ur``: ``pip install "framekin[ur]"``).

``URDriver(host).compare()`` reads the controller's joints and TCP pose and
sets them beside framekin's forward kinematics; ``monitor`` streams such
comparisons to CSV or NPZ, reconnecting (with bounded backoff) when the robot
drops the connection, and flushing every row as it goes.

ur_rtde's C++ client blocks without a timeout on a host that accepts and never
answers, and holds Python's lock while it does, so no thread can rescue it. So
the driver makes its own RTDE handshake with one deadline
(:mod:`drivers.ur.rtde_probe`), and ur_rtde's interface lives in a worker process
(:mod:`drivers.ur.rtde_worker`) that is killed when a call misses its deadline.
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

from drivers.errors import DriverConnectionError, DriverDataError, MissingDependencyError
from drivers.ur.monitor import COLUMNS, Comparison, MonitorSummary, run_monitor
from drivers.ur.rtde_probe import RTDE_PORT, probe
from drivers.ur.rtde_worker import ReceiveWorker, read_package
from frames.rotations import matrix_to_pose, pose_error, pose_to_matrix

__all__ = ["URDriver", "Comparison", "MonitorSummary", "COLUMNS", "probe", "RECEIVE_VARIABLES", "RTDE_PORT"]

ABSURD = 1e3  # |value| beyond this is no reading of an arm (metres, radians)
Q_ABSURD = 4 * np.pi  # UR joints turn ±2π; more than 2π beyond that is no reading
RECEIVE_VARIABLES = [
    "timestamp",
    "actual_q",
    "actual_TCP_pose",
    "target_q",
    "target_TCP_pose",
    "robot_mode",
    "safety_mode",
]


class URDriver:
    """A UR arm read through ur_rtde, compared with a framekin model.

    Parameters
    ----------
    host : str
        The controller's address (RTDE port 30004).
    model : str or Robot
        A catalog name (``"ur5e"``) or a :class:`~kinematics.Robot`.
    tcp_offset : array_like (6,), optional
        The TCP as a UR pose vector in ``tool0`` (what the controller's TCP setting holds).
    calibration : path or text of ``calibration.conf``, optional
    timeout : float
        Seconds to wait for the controller's first answer.
    receive, control : objects with ur_rtde's interface, optional
        Used instead of creating ``RTDEReceiveInterface`` / ``RTDEControlInterface``.
    """

    def __init__(
        self,
        host: str,
        model="ur5e",
        tcp_offset=None,
        calibration=None,
        timeout: float = 2.0,
        receive=None,
        control=None,
        frequency: float = 125.0,
        port: int = RTDE_PORT,
    ) -> None:
        from kinematics import ur

        self.host, self.port, self.timeout, self.frequency = host, port, timeout, frequency
        self.robot = (
            ur.model(model, tcp_offset=tcp_offset, calibration=calibration) if isinstance(model, str) else model
        )
        self.tcp_offset = np.zeros(6) if tcp_offset is None else np.asarray(tcp_offset, float)
        self._receive = receive
        self._control = control
        self._deadline = 0.0  # the deadline of the public call under way (0: none)

    # ------------------------------------------------------------ connection
    @property
    def receive(self):
        """The receive interface: ur_rtde's in a worker process (connected on first use), or the injected one."""
        if self._receive is None:
            self._receive = self._connect_receive()
        return self._receive

    def _left(self) -> float:
        """Seconds left of the current call's deadline (one deadline per public call)."""
        return max(self._deadline - time.monotonic(), 0.05) if self._deadline else self.timeout

    def _connect_receive(self) -> ReceiveWorker:
        return self._connect(RECEIVE_VARIABLES, "reading a UR robot")

    def _connect(self, variables: list[str] | None, purpose: str) -> ReceiveWorker:
        module = "rtde_receive" if variables is not None else "rtde_control"
        try:
            __import__(module)  # what is missing is said before any network traffic
        except ImportError:
            raise MissingDependencyError(f'{purpose} needs ur_rtde: pip install "framekin[ur]"') from None
        probe(self.host, self.port, self._left())
        return ReceiveWorker(self.host, self.frequency, variables, self._left())

    @property
    def control(self):
        """The ur_rtde control interface (in a worker process), connected on first use."""
        if self._control is None:
            self._control = self._connect(None, "controller FK")
        return self._control

    def reconnect(self) -> None:
        """Drop the receive interface and connect afresh (handshake first).

        ur_rtde's own ``reconnect()`` on a still-connected interface crashes the process, so a
        worker is stopped and a new one started; an injected interface is disconnected, then asked
        to reconnect.
        """
        r = self._receive
        if isinstance(r, ReceiveWorker) or r is None:
            if r is not None:
                r.kill()
            self._receive = None
            self._deadline = time.monotonic() + self.timeout
            try:
                self._receive = self._connect_receive()
            finally:
                self._deadline = 0.0
            return
        probe(self.host, self.port, self.timeout)
        try:
            if hasattr(r, "disconnect"):
                r.disconnect()
            if hasattr(r, "reconnect") and r.reconnect():
                return
        except RuntimeError:
            pass
        raise DriverConnectionError(f"could not reconnect to {self.host}")

    def close(self) -> None:
        """Disconnect every interface this driver opened (bounded by the timeout)."""
        r, self._receive = self._receive, None
        if isinstance(r, ReceiveWorker):
            r.close()
        elif r is not None and hasattr(r, "disconnect"):
            with contextlib.suppress(RuntimeError):
                r.disconnect()
        if self._control is not None and hasattr(self._control, "disconnect"):
            with contextlib.suppress(RuntimeError):
                self._control.disconnect()

    def __enter__(self) -> URDriver:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --------------------------------------------------------------- reading
    @staticmethod
    def _vector(values, n: int, what: str, bound: float = ABSURD) -> np.ndarray:
        try:
            a = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise DriverDataError(f"{what}: not numbers ({values!r})") from None
        if a.shape != (n,):
            raise DriverDataError(f"{what}: expected {n} values, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise DriverDataError(f"{what}: contains NaN or infinity ({a.tolist()})")
        if np.any(np.abs(a) > bound):
            raise DriverDataError(f"{what}: absurd value {a.tolist()} (|value| > {bound:g})")
        return a

    def read_package(self) -> dict:
        """The newest RTDE package: ``timestamp``, ``actual_q``, ``actual_TCP_pose``, ``connected``."""
        fresh = not self._deadline
        if fresh:
            self._deadline = time.monotonic() + self.timeout
        try:
            r = self.receive
            if isinstance(r, ReceiveWorker):
                return r.read(self._left())
            return read_package(r)  # an injected interface: read as the worker reads ur_rtde's
        finally:
            if fresh:
                self._deadline = 0.0

    def read_joints(self) -> np.ndarray:
        """The measured joint positions (rad), controller order."""
        return self._vector(self.read_package()["actual_q"], 6, "actual_q", Q_ABSURD)

    def read_tcp_pose(self) -> np.ndarray:
        """The controller's TCP pose, UR pose vector ``[x, y, z, rx, ry, rz]`` in base."""
        return self._vector(self.read_package()["actual_TCP_pose"], 6, "actual_TCP_pose")

    def compare(self, package: dict | None = None) -> Comparison:
        """Read q and the TCP pose (from one RTDE package), predict the pose by FK, and report the difference.

        Parameters
        ----------
        package : dict, optional

        Returns
        -------
        Comparison
        """
        pkg = self.read_package() if package is None else package
        q = self._vector(pkg["actual_q"], 6, "actual_q", Q_ABSURD)
        measured = self._vector(pkg["actual_TCP_pose"], 6, "actual_TCP_pose")
        T = self.robot.fk(q)
        dp, dr = pose_error(pose_to_matrix(measured), T)
        return Comparison(float(pkg["timestamp"]), q, measured, matrix_to_pose(T), float(dp), float(dr))

    def robot_fk(self, q) -> np.ndarray:
        """The controller's own (calibrated) FK of ``q`` with this driver's TCP offset, as a pose vector.

        ur_rtde 1.6 sends ``getForwardKinematics(q, tcp_offset)``'s twelve values in a six-value
        input recipe, so the control script reads the TCP from input registers 6–11 as they were
        left. ``poseTrans(0, tcp_offset)`` (a twelve-value recipe) puts the TCP there first.

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        ndarray
        """
        q = self._vector(q, 6, "q")
        tcp = self.tcp_offset.tolist()
        self._deadline = time.monotonic() + self.timeout
        try:
            ctl = self.control

            def call(name, *args):
                if isinstance(ctl, ReceiveWorker):
                    return ctl.call(name, *args, timeout=self._left())
                return getattr(ctl, name)(*args)

            call("poseTrans", [0.0] * 6, tcp)
            pose = call("getForwardKinematics", q.tolist(), tcp)
        finally:
            self._deadline = 0.0
        return self._vector(pose, 6, "getForwardKinematics")

    # ------------------------------------------------------------- streaming
    def monitor(
        self,
        duration: float,
        rate: float = 10.0,
        out=None,
        max_retries: int = 5,
        backoff: tuple[float, float] = (0.1, 2.0),
        stale_after: float | None = None,
    ) -> MonitorSummary:
        """Compare for ``duration`` s at ``rate`` Hz, writing every row to ``out`` (CSV or NPZ).

        Rows are flushed as they are written. A dropped connection (``isConnected()``
        False, or the controller timestamp not advancing for ``stale_after`` s) is
        marked as a ``gap`` row and answered by reconnecting with exponential
        backoff; after ``max_retries`` failed attempts in a row the error is raised,
        with every row measured so far on disk. Malformed readings become
        ``rejected`` rows with the reason, never a crash.

        Parameters
        ----------
        duration : float
        rate : float, optional
            Samples per second (Hz).
        out : ndarray, optional
            An array to write the result into (C-contiguous float64 of the result's shape).
        max_retries : int, optional
        backoff : tuple[float, float], optional
        stale_after : float, optional

        Returns
        -------
        MonitorSummary
        """
        return run_monitor(
            self,
            duration,
            rate,
            out,
            max_retries,
            backoff,
            stale_after if stale_after is not None else max(3.0 / rate, 0.5),
        )
