"""Helpers around the simulated controller: motion files, free loopback addresses, a child process.

ur_rtde's C++ client holds Python's lock while it waits for the controller, so a simulator
thread in the same process could never answer it: :class:`SimulatorProcess` runs one in a child.
"""

from __future__ import annotations

import os
import socket
import sys

import numpy as np

__all__ = ["load_trajectory", "free_loopback_host", "SimulatorProcess", "CONTROLLER_PORTS"]

CONTROLLER_PORTS = (29999, 30001, 30002, 30003, 30004)  # dashboard, primary/secondary/real-time, RTDE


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
    ports = CONTROLLER_PORTS if port is None else (port,)
    for n in range(start, 255):
        host = f"127.0.0.{n}"
        if all(_free(host, p) for p in ports):
            return host
    raise OSError(f"no free loopback address for the ports {ports}")


def _free(host: str, port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind((host, port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def _serve_in_child(kwargs: dict, ready) -> None:
    import logging

    from .rtde_sim import RTDESimulator

    logging.basicConfig(
        level=logging.DEBUG if os.environ.get("FRAMEKIN_SIM_DEBUG") else logging.INFO,
        format="framekin sim: %(message)s",
    )
    sys.setswitchinterval(0.0005)  # the controller clock thread must not delay the servers' replies
    sim = RTDESimulator(**kwargs)
    sim.start()
    ready.set()
    sim.serve_forever()


class SimulatorProcess:
    """Run a :class:`~drivers.rtde_sim.RTDESimulator` in a child process (keyword arguments as its).

    Use as a context manager; ``stop()`` terminates and joins it.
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
