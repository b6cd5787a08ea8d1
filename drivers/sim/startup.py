"""Helpers around the simulated controller: joint-value files to play back, free loopback addresses."""

from __future__ import annotations

import socket

import numpy as np

__all__ = ["load_trajectory", "free_loopback_host", "warm_up_kernels", "CONTROLLER_PORTS"]

CONTROLLER_PORTS = (29999, 30001, 30002, 30003, 30004)  # dashboard, primary/secondary/real-time, RTDE


def load_joint_rows(path, what: str = "trajectory") -> np.ndarray:
    """Rows of joint values ``(n, k)`` from a CSV (one row each, optional header), an NPZ (array
    ``q``, else its first) or an NPY file; ``what`` names the file in errors.
    """
    from frames.checks import check_input_file

    path = check_input_file(path, ValueError, what)
    if path.endswith(".npz"):
        with np.load(path) as z:
            q = np.asarray(z["q"] if "q" in z else z[z.files[0]], float)
    elif path.endswith(".npy"):
        q = np.asarray(np.load(path), float)
    else:
        q = np.loadtxt(path, delimiter=",", ndmin=2, comments="#", skiprows=1 if not _first_is_numeric(path) else 0)
    if q.ndim != 2:
        raise ValueError(f"{what} {path!r}: expected rows of joint values, got shape {q.shape}")
    return q


def load_trajectory(path) -> np.ndarray:
    """Joint values ``(n, 6)``: the last six columns of :func:`load_joint_rows` (a time column may come first).

    Parameters
    ----------
    path : str or path-like
        A file name.

    Returns
    -------
    ndarray, shape (n, 6)
    """
    q = load_joint_rows(path, "trajectory")
    if q.shape[1] < 6:
        raise ValueError(f"trajectory {str(path)!r}: expected rows of 6 joint values, got shape {q.shape}")
    return q[:, -6:]


def warm_up_kernels(robot) -> float:
    """Run once every kinematic path the simulated controller can reach; returns the seconds taken.

    The compiled core is built ahead of time, so this only imports and sets up what those paths
    load lazily (the IK modules, their caches) before the servers start: a first client's call
    then waits for nothing, where a stall would make ur_rtde drop the connection and reconnect.

    Parameters
    ----------
    robot : Robot
        The model (built once).

    Returns
    -------
    float
    """
    import time

    from kinematics.ur.robot import URRobot

    t0 = time.perf_counter()
    q = np.zeros(robot.dof) + 0.3  # away from the singular zero pose
    T = robot.fk(q)  # the single-configuration kernel
    robot.fk(np.stack([q, q]))  # the batch kernel (paths, blends)
    robot.jacobian(q)  # TCP speed
    if isinstance(robot, URRobot):
        from kinematics import ur

        ur.ik_nearest(robot, T, q)  # moveL samples, get_inverse_kin
        # Out of reach, but not so far that the closed form's rescue skips its search (it does
        # beyond the chain's reach bound; a UR arm reaches at most 0.97-0.99 of it, as d4 lies
        # across the arm's plane): this runs the search's numerical solver (a batch LM).
        ch = robot.chain("tool0")
        far = np.eye(4)
        far[:3, 3] = ch.consts[0, :3, 3] + [0.998 * ch.reach(), 0.0, 0.0]
        ur.ik_nearest(robot, far @ robot.fk(np.zeros(6), frame=robot.tool, base="tool0"), q)
    else:
        far = T.copy()
        far[0, 3] += 10.0  # out of reach: every LM step and restart
        robot.ik(np.stack([T, far]), q0=q, restarts=0)
    return time.perf_counter() - t0


def _first_is_numeric(path: str) -> bool:
    with open(path, encoding="utf-8") as fh:
        first = fh.readline().split(",")[0].strip()
    try:
        float(first)
        return True
    except ValueError:
        return False


def free_loopback_host(port: int = 30004, start: int = 2) -> str:
    """A loopback address ``127.0.0.N`` whose ``port`` is free, reserved for this process (for
    emulators side by side, and test runs side by side on one machine).

    The reservation is an exclusive lock on a file per address (``framekin-loopback`` in the
    temporary directory), held until this process ends (the system drops it then, even after a
    crash): two processes asking at once never get the same address, where a bind-and-close check
    alone left a race between the check and the server's own bind.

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
        if host in _RESERVED:
            continue
        if not all(_free(host, p) for p in ports):
            continue
        if _reserve(host):
            return host
    raise OSError(f"no free loopback address for the ports {ports}")


_RESERVED: dict[str, int] = {}  # address -> the descriptor of its lock file, held until exit


def _reserve(host: str) -> bool:
    """Take the lock of ``host`` for this process; False where another process holds it."""
    import fcntl
    import os
    import tempfile

    folder = os.path.join(tempfile.gettempdir(), "framekin-loopback")
    os.makedirs(folder, exist_ok=True)
    fd = os.open(os.path.join(folder, host + ".lock"), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _RESERVED[host] = fd
    return True


def _free(host: str, port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind((host, port))
        return True
    except OSError:
        return False
    finally:
        s.close()
