"""Compare a real UR arm with the model, over ``ur_rtde`` (extra ``ur``: ``pip install "framekin[ur]"``).

``URDriver(host).compare()`` reads the controller's joints and TCP pose and
sets them beside framekin's forward kinematics; ``monitor`` streams such
comparisons to CSV or NPZ, reconnecting (with bounded backoff) when the robot
drops the connection, and flushing every row as it goes.

ur_rtde's C++ client blocks without a timeout on a host that accepts and never
answers, and holds Python's lock while it does, so no thread can rescue it.
Before every connect the driver therefore makes its own RTDE handshake (a
protocol-version request) with a timeout, and only then hands over to ur_rtde.
"""

from __future__ import annotations

import contextlib
import socket
import struct

import numpy as np

from frames.rotations import matrix_to_pose, pose_error, pose_to_matrix

from . import rtde_protocol as rp
from .errors import DriverConnectionError, DriverDataError, MissingDependencyError
from .monitor import COLUMNS, Comparison, MonitorSummary, run_monitor
from .rtde_protocol import MessageType as MT

__all__ = ["URDriver", "Comparison", "MonitorSummary", "COLUMNS", "probe", "RECEIVE_VARIABLES", "RTDE_PORT"]

RTDE_PORT = 30004
RECEIVE_VARIABLES = [
    "timestamp",
    "actual_q",
    "actual_TCP_pose",
    "target_q",
    "target_TCP_pose",
    "robot_mode",
    "safety_mode",
]


def probe(host: str, port: int = RTDE_PORT, timeout: float = 2.0) -> None:
    """Check that an RTDE server answers at ``host:port`` within ``timeout`` s, or raise.

    Parameters
    ----------
    host : str
    port : int
    timeout : float
        Seconds.

    Raises
    ------
    DriverConnectionError
    """
    where = f"{host}:{port}"
    try:
        s = socket.create_connection((host, port), timeout=timeout)
    except ConnectionRefusedError:
        raise DriverConnectionError(
            f"nothing is listening at {where} (connection refused): check that the robot "
            "is on, the IP address is right and RTDE is enabled"
        ) from None
    except TimeoutError:
        raise DriverConnectionError(
            f"no answer from {where} within {timeout} s: check the IP address and the network route to the robot"
        ) from None
    except OSError as exc:
        raise DriverConnectionError(f"cannot reach {where}: {exc.strerror or exc}") from None
    try:
        s.settimeout(timeout)
        s.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
        msg = rp.read_message(s)
        if msg is None:
            raise DriverConnectionError(f"{where} closed the connection during the RTDE handshake")
    except TimeoutError:
        raise DriverConnectionError(
            f"{where} accepted the connection but did not answer the RTDE handshake "
            f"within {timeout} s: is it a UR controller, and is it responsive?"
        ) from None
    except OSError as exc:
        raise DriverConnectionError(f"RTDE handshake with {where} failed: {exc}") from None
    finally:
        s.close()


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

    # ------------------------------------------------------------ connection
    @property
    def receive(self):
        """The ur_rtde receive interface, connected on first use."""
        if self._receive is None:
            self._receive = self._connect_receive()
        return self._receive

    def _connect_receive(self):
        try:
            import rtde_receive
        except ImportError:
            raise MissingDependencyError('reading a UR robot needs ur_rtde: pip install "framekin[ur]"') from None
        probe(self.host, self.port, self.timeout)
        try:
            return rtde_receive.RTDEReceiveInterface(self.host, self.frequency, RECEIVE_VARIABLES)
        except RuntimeError as exc:
            raise DriverConnectionError(f"ur_rtde could not connect to {self.host}:{self.port}: {exc}") from None

    @property
    def control(self):
        """The ur_rtde control interface (uploads UR's control script), connected on first use."""
        if self._control is None:
            try:
                import rtde_control
            except ImportError:
                raise MissingDependencyError('controller FK needs ur_rtde: pip install "framekin[ur]"') from None
            probe(self.host, self.port, self.timeout)
            try:
                self._control = rtde_control.RTDEControlInterface(self.host)
            except RuntimeError as exc:
                raise DriverConnectionError(f"ur_rtde control could not connect to {self.host}: {exc}") from None
        return self._control

    def reconnect(self) -> None:
        """Probe, then ask ur_rtde to reconnect (or make a new interface)."""
        probe(self.host, self.port, self.timeout)
        r = self._receive
        if r is not None and hasattr(r, "reconnect"):
            try:
                if r.reconnect():
                    return
            except RuntimeError:
                pass
        self._receive = None
        _ = self.receive

    def close(self) -> None:
        """Disconnect every ur_rtde interface this driver opened."""
        for iface in (self._receive, self._control):
            if iface is not None and hasattr(iface, "disconnect"):
                with contextlib.suppress(RuntimeError):
                    iface.disconnect()

    def __enter__(self) -> URDriver:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --------------------------------------------------------------- reading
    @staticmethod
    def _vector(values, n: int, what: str) -> np.ndarray:
        try:
            a = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise DriverDataError(f"{what}: not numbers ({values!r})") from None
        if a.shape != (n,):
            raise DriverDataError(f"{what}: expected {n} values, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise DriverDataError(f"{what}: contains NaN or infinity ({a.tolist()})")
        return a

    def read_joints(self) -> np.ndarray:
        """The measured joint positions (rad), controller order."""
        return self._vector(self.receive.getActualQ(), 6, "actual_q")

    def read_tcp_pose(self) -> np.ndarray:
        """The controller's TCP pose, UR pose vector ``[x, y, z, rx, ry, rz]`` in base."""
        return self._vector(self.receive.getActualTCPPose(), 6, "actual_TCP_pose")

    def compare(self) -> Comparison:
        """Read q and the TCP pose (from one RTDE package), predict the pose by FK, and report the difference."""
        r = self.receive
        for _ in range(3):
            # q and the pose must come from the same RTDE package: a package landing between the
            # two reads would pair joints and pose from different instants (millimetres when moving).
            ts = float(r.getTimestamp())
            q = self.read_joints()
            measured = self.read_tcp_pose()
            if float(r.getTimestamp()) == ts:
                break
        T = self.robot.fk(q)
        dp, dr = pose_error(pose_to_matrix(measured), T)
        return Comparison(ts, q, measured, matrix_to_pose(T), float(dp), float(dr))

    def robot_fk(self, q) -> np.ndarray:
        """The controller's own (calibrated) FK of ``q`` with this driver's TCP offset, as a pose vector.

        Both arguments are always passed: with ``q`` alone ur_rtde reuses stale registers.
        """
        q = self._vector(q, 6, "q")
        return self._vector(
            self.control.getForwardKinematics(q.tolist(), self.tcp_offset.tolist()), 6, "getForwardKinematics"
        )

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
