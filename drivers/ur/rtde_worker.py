"""ur_rtde's receive interface in a child process, so that a deadline can always end a call.

ur_rtde's C++ client blocks without a timeout on a controller that stops answering and
holds Python's lock while it waits (no thread can rescue it); ``reconnect()`` on a
still-connected interface even crashes the process. So the interface lives in a worker
process: every call is a message over a pipe with a deadline, and a worker that misses
its deadline (or dies) is killed and reported as :class:`DriverConnectionError`. One read
costs one pipe round trip (~0.1 ms), far below a 500 Hz period.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import time
from typing import Any

from drivers.errors import DriverConnectionError, MissingDependencyError

__all__ = ["ReceiveWorker", "Package", "read_package"]

Package = dict  # {"timestamp": float, "actual_q": list, "actual_TCP_pose": list, "connected": bool}


def _child(conn, keep: int) -> None:
    # A forked child holds copies of the parent's sockets; close them, or a peer that the parent
    # closes would never see the end of the connection.
    os.closerange(3, keep)
    os.closerange(keep + 1, 4096)
    iface = None
    while True:
        try:
            cmd, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            if cmd == "connect":
                host, frequency, variables = args
                if variables is None:  # the control interface (uploads UR's control script)
                    import rtde_control

                    iface = rtde_control.RTDEControlInterface(host)
                else:
                    import rtde_receive

                    iface = rtde_receive.RTDEReceiveInterface(host, frequency, variables)
                conn.send(("ok", None))
            elif cmd == "call":
                name, call_args = args
                conn.send(("ok", getattr(iface, name)(*call_args)))
            elif cmd == "read":
                patience = args
                pkg = read_package(iface)
                waited = time.monotonic() + patience
                while not pkg["actual_q"] and time.monotonic() < waited:  # no package yet after the handshake
                    time.sleep(0.002)
                    pkg = read_package(iface)
                if not pkg["actual_q"]:
                    conn.send(("error", f"no RTDE data package within {patience:.2g} s: the controller went silent"))
                else:
                    conn.send(("ok", pkg))
            elif cmd == "close":
                if iface is not None:
                    iface.disconnect()
                conn.send(("ok", None))
                return
        except Exception as exc:  # ur_rtde raises RuntimeError and friends: hand the message over
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


def read_package(iface) -> Package:
    """The newest package of an interface with ur_rtde's getters: q and the pose from one RTDE package
    (re-read when a package lands between the two reads), and the connection state.

    Parameters
    ----------
    iface : object

    Returns
    -------
    Package
    """
    for _ in range(3):
        ts = float(iface.getTimestamp())
        q, pose = iface.getActualQ(), iface.getActualTCPPose()
        if float(iface.getTimestamp()) == ts:
            break
    connected = bool(iface.isConnected()) if hasattr(iface, "isConnected") else True
    return {"timestamp": ts, "actual_q": q, "actual_TCP_pose": pose, "connected": connected}


class ReceiveWorker:
    """An ur_rtde interface in a child process; every call ends within its deadline.

    Parameters
    ----------
    host : str
        The controller's address.
    frequency : float
        RTDE output frequency (Hz).
    variables : list of str or None
        The output recipe of an ``RTDEReceiveInterface``; None makes an ``RTDEControlInterface``.
    timeout : float
        Seconds the connect may take before the worker is killed (and the default for later calls).
    """

    def __init__(self, host: str, frequency: float, variables: list[str] | None, timeout: float) -> None:
        module = "rtde_receive" if variables is not None else "rtde_control"
        try:
            __import__(module)  # say what is missing here, not in the child
        except ImportError:
            raise MissingDependencyError(f'{module} is part of ur_rtde: pip install "framekin[ur]"') from None
        self.host, self.timeout = host, timeout
        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_child, args=(child, child.fileno()), daemon=True)
        self._proc.start()
        child.close()
        self._call("connect", (host, frequency, variables), what="connect")

    def _call(self, cmd: str, args: Any = None, what: str = "read", timeout: float | None = None) -> Any:
        t = self.timeout if timeout is None else timeout
        try:
            self._conn.send((cmd, args))
            ready = self._conn.poll(t)
        except (OSError, ValueError):
            ready = False
        if not ready:
            dead = not self._proc.is_alive()
            self.kill()
            if dead:
                raise DriverConnectionError(
                    f"the ur_rtde client for {self.host} crashed during {what} (exit code {self._proc.exitcode})"
                )
            raise DriverConnectionError(
                f"{self.host} did not answer {what} within {t} s; the ur_rtde client was stopped"
            )
        try:
            status, value = self._conn.recv()
        except (EOFError, OSError):
            self.kill()
            raise DriverConnectionError(
                f"the ur_rtde client for {self.host} crashed during {what} (exit code {self._proc.exitcode})"
            ) from None
        if status == "error":
            raise DriverConnectionError(f"ur_rtde could not {what} {self.host}: {value}")
        return value

    def read(self, timeout: float | None = None) -> Package:
        """The newest package's timestamp, ``actual_q``, ``actual_TCP_pose`` and the connection state.

        Parameters
        ----------
        timeout : float, optional
            Seconds to wait.

        Returns
        -------
        Package
        """
        t = self.timeout if timeout is None else timeout
        return self._call("read", 0.8 * t, timeout=t)

    def call(self, name: str, *args: Any, timeout: float | None = None) -> Any:
        """``interface.name(*args)`` in the worker (e.g. ``getForwardKinematics``).

        Parameters
        ----------
        name : str
            A name.
        *args : Any
        timeout : float, optional
            Seconds to wait.

        Returns
        -------
        Any
        """
        return self._call("call", (name, args), what=name, timeout=timeout)

    @property
    def alive(self) -> bool:
        """Whether the worker process is still running."""
        return self._proc.is_alive()

    def kill(self) -> None:
        """Stop the worker at once (a hung ur_rtde call cannot be interrupted otherwise)."""
        if self._proc.is_alive():
            self._proc.kill()
        self._proc.join(timeout=2)
        with contextlib.suppress(OSError):
            self._conn.close()

    def close(self) -> None:
        """Disconnect politely (bounded by the timeout), then make sure the worker is gone."""
        if self._proc.is_alive():
            with contextlib.suppress(DriverConnectionError):
                self._call("close", what="disconnect", timeout=min(self.timeout, 1.0))
        deadline = time.monotonic() + 1.0
        while self._proc.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        self.kill()
