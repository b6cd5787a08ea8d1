"""Universal Robots arms built in: DH tables, frames, TCP offsets and factory calibration.

Source of the tables: Universal Robots, "DH parameters for calculations of
kinematics and dynamics" (universal-robots.com support article), the same
numbers as ``config/<model>/default_kinematics.yaml`` of UR's ROS 2 description
(Universal_Robots_ROS2_Description). For every model a1 = a4 = a5 = a6 = 0,
d2 = d3 = 0, α = (π/2, 0, 0, π/2, −π/2, 0). Standard DH: link i is
``Rz(θi)·Tz(di)·Tx(ai)·Rx(αi)``.

Frames of a catalog robot: ``base`` (the controller's Base, DH frame 0, the
root), ``base_link`` (ROS, ``Rz(π)`` from ``base``), ``link1..link6`` (DH
frames 1..6), ``tool0`` (= DH frame 6, what the controller reports with a zero
TCP offset), ``flange`` and ``wrist_3_link`` (ROS), and ``tcp`` when a TCP
offset is given. Joint order is the controller's: base, shoulder, elbow,
wrist 1, wrist 2, wrist 3.
"""

from __future__ import annotations

import configparser
import re

import numpy as np

from frames import FrameTree, rot_z
from frames.checks import as_array, read_text
from frames.rotations import pose_to_matrix, rpy_to_matrix
from frames.transforms import rigid_inverse
from kinematics.errors import KinematicsError, ModelError
from kinematics.io.dh import dh_description
from kinematics.ur.robot import Calibration, URRobot

__all__ = [
    "DH_TABLES",
    "JOINT_NAMES",
    "ALPHA",
    "LIMIT",
    "model",
    "models",
    "dh_params",
    "read_calibration",
    "Calibration",
    "ik",
    "ik_nearest",
    "URRobot",
]

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)

# model: (d1, a2, a3, d4, d5, d6) in metres, from the article cited above.
DH_TABLES: dict[str, tuple[float, float, float, float, float, float]] = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
    "ur3e": (0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
    "ur5e": (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
    "ur10e": (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
    "ur16e": (0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655),
    "ur20": (0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543),
    "ur30": (0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543),
}

LIMIT = 2 * np.pi  # every UR joint turns ±360°


def models() -> list[str]:
    """Names of the catalog models (lower case)."""
    return list(DH_TABLES)


def _key(name: str) -> str:
    k = str(name).lower().replace("-", "").replace("_", "").replace(" ", "")
    if k not in DH_TABLES:
        import difflib

        close = difflib.get_close_matches(k, DH_TABLES, n=3)
        raise ModelError(
            f"unknown UR model {name!r}; known: {', '.join(DH_TABLES)}"
            + (f" (closest: {', '.join(close)})" if close else "")
        )
    return k


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_SIX = re.compile(r"\[\s*" + _NUM + r"(?:\s*,\s*" + _NUM + r"){5}\s*\]")


def read_calibration(path_or_text) -> Calibration:
    """Read a UR ``calibration.conf``: section ``[mounting]`` with ``delta_theta``,
    ``delta_a``, ``delta_d``, ``delta_alpha``, each exactly ``[n1, n2, n3, n4, n5, n6]``.

    Anything else (a decimal comma, a sign apart from its number, five or seven
    values, a repeated key or section, a value that is not finite or beyond physical
    sense) is a :class:`KinematicsError` naming the line: a calibration read wrong
    would move the model by millimetres without a word.

    Physical sense: every delta is at most 0.1 (metres or radians), except ``delta_d`` of
    joints 2–4, whose axes are parallel: only their sum moves the arm, so each may be large
    (up to 1000 m, the controller's calibration trades them off) while the sum is at most 0.1 m.

    Parameters
    ----------
    path_or_text : str or path-like
        The file, or its text.

    Returns
    -------
    Calibration
    """
    text = str(path_or_text)
    if "\n" not in text and "[" not in text:
        text = read_text(text, KinematicsError, "calibration")
    cp = configparser.ConfigParser(strict=True, interpolation=None)
    try:
        cp.read_string(text)
    except configparser.DuplicateSectionError as exc:
        raise KinematicsError(f"calibration line {exc.lineno}: section [{exc.section}] appears twice") from None
    except configparser.DuplicateOptionError as exc:
        raise KinematicsError(
            f"calibration line {exc.lineno}: {exc.option} appears twice in [{exc.section}] (which one is meant?)"
        ) from None
    except configparser.Error as exc:
        raise KinematicsError(f"calibration: not an INI file ({exc})") from None
    if "mounting" not in cp:
        raise KinematicsError("calibration: no [mounting] section")
    out = {}
    for key in Calibration.KEYS:
        raw = cp["mounting"].get(key)
        if raw is None:
            raise KinematicsError(f"calibration: [mounting] has no {key}")
        line = _line_of(text, key)
        if not _SIX.fullmatch(raw.strip()):
            raise KinematicsError(
                f"calibration line {line}: {key} = {raw.strip()!r}; expected six numbers "
                "as [n1, n2, n3, n4, n5, n6] (decimal point, comma between values)"
            )
        vals = np.array([float(x) for x in raw.strip()[1:-1].split(",")])
        if not np.all(np.isfinite(vals)):
            raise KinematicsError(f"calibration line {line}: {key} holds a value out of range ({raw.strip()!r})")
        _check_sense(key, vals, line)
        out[key] = vals
    return Calibration(**out)


_MAX_DELTA = 0.1  # m or rad: a factory calibration corrects millimetres and milliradians
_MAX_PARALLEL_D = 1000.0  # m: each of d2..d4 (their sum is what moves the arm)


def _check_sense(key: str, vals: np.ndarray, line: int) -> None:
    big = [i for i, v in enumerate(vals) if abs(v) > _MAX_DELTA and not (key == "delta_d" and 1 <= i <= 3)]
    if big:
        i = big[0]
        raise KinematicsError(
            f"calibration line {line}: {key}[{i}] = {float(vals[i])!r} is beyond physical sense "
            f"(|delta| ≤ {_MAX_DELTA} m or rad)"
        )
    if key == "delta_d":
        par = vals[1:4]
        if np.any(np.abs(par) > _MAX_PARALLEL_D) or abs(float(par.sum())) > _MAX_DELTA:
            raise KinematicsError(
                f"calibration line {line}: delta_d[1:4] = {par.tolist()} is beyond physical sense "
                f"(each ≤ {_MAX_PARALLEL_D:g} m, their sum ≤ {_MAX_DELTA} m: the axes are parallel)"
            )


def _line_of(text: str, key: str) -> int:
    for i, line in enumerate(text.splitlines(), 1):
        if line.strip().startswith(key):
            return i
    return 0


def dh_params(name: str, calibration: Calibration | None = None) -> np.ndarray:
    """DH rows ``(6, 4)``: ``d, a, alpha, theta_offset`` per joint, calibrated if given.

    Parameters
    ----------
    name : str
        A catalog model.
    calibration : Calibration, optional

    Returns
    -------
    ndarray, shape (6, 4)
    """
    d1, a2, a3, d4, d5, d6 = DH_TABLES[_key(name)]
    rows = np.array(
        [
            [d1, 0, ALPHA[0], 0],
            [0, a2, ALPHA[1], 0],
            [0, a3, ALPHA[2], 0],
            [d4, 0, ALPHA[3], 0],
            [d5, 0, ALPHA[4], 0],
            [d6, 0, ALPHA[5], 0],
        ],
        dtype=float,
    )
    if calibration is not None:
        rows[:, 0] += calibration.delta_d
        rows[:, 1] += calibration.delta_a
        rows[:, 2] += calibration.delta_alpha
        rows[:, 3] += calibration.delta_theta
    return rows


def model(name: str, tcp_offset=None, calibration=None):
    """A catalog UR robot: ``fk(q)`` is what the controller reports.

    Parameters
    ----------
    name : str
        ``"ur5e"``, ``"UR10e"``, ... (see :func:`models`).
    tcp_offset : array_like (6,), optional
        The TCP as a UR pose vector in ``tool0``; adds frame ``tcp``, the tool frame.
    calibration : str, path or Calibration, optional
        A ``calibration.conf`` (path or text) whose deltas are added to the DH table.
    """
    key = _key(name)
    cal = calibration if isinstance(calibration, Calibration) or calibration is None else read_calibration(calibration)
    rows = dh_params(key, cal)
    t = FrameTree("base")
    t.add_frame("base_link", "base", rot_z(np.pi))
    dh_description(
        rows,
        base="base",
        link_names=[f"link{i}" for i in range(1, 7)],  # fills the tree t
        joint_names=list(JOINT_NAMES),
        limits=[(-LIMIT, LIMIT)] * 6,
        name=key,
        tree=t,
    )
    t.add_frame("tool0", "link6")
    T_flange_tool0 = np.eye(4)
    T_flange_tool0[:3, :3] = rpy_to_matrix([np.pi / 2, 0, np.pi / 2])
    t.add_frame("flange", "tool0", rigid_inverse(T_flange_tool0))
    T_w3_flange = np.eye(4)
    T_w3_flange[:3, :3] = rpy_to_matrix([0, -np.pi / 2, -np.pi / 2])
    t.add_frame("wrist_3_link", "flange", rigid_inverse(T_w3_flange))
    tool = "tool0"
    if tcp_offset is not None:
        t.add_frame("tcp", "tool0", pose_to_matrix(tcp_offset))
        tool = "tcp"
    return URRobot(
        t,
        "base",
        tool,
        list(JOINT_NAMES),
        name=key,
        model_name=key,
        dh=rows,
        nominal_dh=dh_params(key),
        calibration=cal,
        tcp_offset=None if tcp_offset is None else as_array(tcp_offset, (6,), "tcp_offset"),
    )


def ik(name_or_model, T, q_ref=None, tol: float = 1e-10, scene=None):
    """All analytic inverse-kinematics solutions; see :func:`kinematics.ur.analytic_ik.ik_all`.

    ``name_or_model`` is a catalog name (``"ur5e"``) or a :class:`URRobot` from :func:`model`.

    Parameters
    ----------
    name_or_model : str or URRobot
    T : array_like, shape (..., 4, 4)
        Tool poses in ``base``.
    q_ref : array_like, shape (..., 6), optional
    tol : float
    scene : kinematics.collision.Scene, optional
        A cell holding this arm alone: ``free`` then flags the valid branches that collide with
        nothing (all branches of all poses in one batched query).

    Returns
    -------
    URIKResult
        ``q (..., 8, 6)``, ``valid (..., 8)`` and, with a scene, ``free (..., 8)``.
    """
    if not _IK_ALL:
        from kinematics.ur.analytic_ik import ik_all

        _IK_ALL.append(ik_all)  # imported once (an import statement per call costs a microsecond)
    robot = model(name_or_model) if isinstance(name_or_model, str) else name_or_model
    res = _IK_ALL[0](robot, T, q_ref=q_ref, tol=tol)
    if scene is None:
        return res
    return res._replace(free=res.valid & scene.collision_free(res.q, robot))


_IK_ALL: list = []


def ik_nearest(name_or_model, T, q_ref, tol: float = 1e-10, scene=None) -> np.ndarray | None:
    """The IK solution closest to ``q_ref``, as UR's ``get_inverse_kin(x, qnear)`` picks it.

    Every valid branch of :func:`ik` is shifted by whole turns, joint by joint, to lie nearest
    ``q_ref`` within the joints' ±2π range; the branch with the smallest largest joint change wins.

    Parameters
    ----------
    name_or_model : str or URRobot
    T : array_like (4, 4)
        One tool pose in ``base``.
    q_ref : array_like (6,)
        The joint values to stay near (the arm's present ones).
    tol : float
    scene : kinematics.collision.Scene, optional
        Only branches that collide with nothing in this cell (holding the arm alone) count.

    Returns
    -------
    ndarray (6,) or None
        None when no branch reaches the pose (collision-free, with a scene).
    """
    robot = model(name_or_model) if isinstance(name_or_model, str) else name_or_model
    ref = np.asarray(q_ref, dtype=float)
    res = ik(robot, T, q_ref=ref, tol=tol, scene=scene)
    ok = res.valid if res.free is None else res.free
    if not ok.any():
        return None
    Q = res.q[ok]
    Q = Q + 2 * np.pi * np.round((ref - Q) / (2 * np.pi))  # the nearest turn of each joint
    Q = np.where(Q > LIMIT, Q - 2 * np.pi, np.where(Q < -LIMIT, Q + 2 * np.pi, Q))
    return Q[np.argmin(np.abs(Q - ref).max(axis=1))].copy()
