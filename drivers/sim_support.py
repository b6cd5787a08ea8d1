"""Helpers around the simulated controller: joint-value files to play back, free loopback addresses."""

from __future__ import annotations

import socket

import numpy as np

__all__ = ["load_trajectory", "free_loopback_host", "CONTROLLER_PORTS"]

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
