"""What the simulated controller's arm is doing, one controller step at a time.

Each motion advances the joint values by one step ``dt`` (controller seconds) and says when it has
finished. Planned moves (movej, movel, paths) are :class:`Playback` of a trajectory from
:mod:`kinematics.trajectory`, whose clock runs at the speed slider's fraction (a UR slows the whole
path, never leaves it). Speed and servo commands follow their targets the way the URScript manual
describes ``speedj``/``speedl`` (accelerate towards the speed with ``a``) and ``servoj`` (track the
target, smoothed over the lookahead time, stiffness capped by the gain).
"""

from __future__ import annotations

import numpy as np

from frames.rotations import rotvec_to_matrix
from kinematics.trajectory import Trajectory, sample
from kinematics.ur import ik_nearest

__all__ = ["Motion", "Playback", "Decelerate", "JointSpeed", "ToolSpeed", "Servo", "MAX_JOINT_SPEED"]

MAX_JOINT_SPEED = np.pi  # rad/s: the base and shoulder of an e-Series arm (the wrists allow 2π)


class Motion:
    """One controller command being carried out."""

    #: the joint values the motion is heading for (None for speed commands)
    target: np.ndarray | None = None
    #: index of the path waypoint being moved to (async progress)
    progress: int = 0

    def step(self, q: np.ndarray, qd: np.ndarray, dt: float, fraction: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """The joint values and speeds after ``dt``; True when the motion is over.

        Parameters
        ----------
        q : ndarray
            Joint values (rad; m for a prismatic joint).
        qd : ndarray
        dt : float
            Time step (s).
        fraction : float

        Returns
        -------
        tuple[ndarray, ndarray, bool]
        """
        raise NotImplementedError


class Playback(Motion):
    """A planned trajectory, its clock advanced by ``dt·fraction`` (the speed slider).

    Parameters
    ----------
    traj : Trajectory
    waypoint_times : ndarray, optional
    """

    def __init__(self, traj: Trajectory, waypoint_times: np.ndarray | None = None) -> None:
        self.traj = traj
        self.tau = 0.0
        self.target = traj.q[-1].copy()
        self.waypoint_times = np.zeros(1) if waypoint_times is None else np.asarray(waypoint_times, float)

    def step(self, q, qd, dt, fraction):
        self.tau = min(self.tau + dt * fraction, self.traj.duration)
        qn, qdn = sample(self.traj, self.tau)
        self.progress = int(np.searchsorted(self.waypoint_times, self.tau, side="right")) - 1
        done = self.tau >= self.traj.duration
        return qn, (np.zeros_like(qn) if done else qdn * fraction), done


class Decelerate(Motion):
    """``stopj(a)`` / ``stopl(a)``: every joint slows at the same relative rate, all stop together.

    Parameters
    ----------
    q : ndarray
        Joint values (rad; m for a prismatic joint).
    qd : ndarray
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).
    tool_speed : float, optional
    """

    def __init__(self, q: np.ndarray, qd: np.ndarray, a: float, tool_speed: float | None = None) -> None:
        speed = float(np.abs(qd).max()) if tool_speed is None else tool_speed
        self.q0, self.qd0 = q.copy(), qd.copy()
        self.t_stop = speed / a if speed > 0 and a > 0 else 0.0
        self.t = 0.0
        self.target = q + 0.5 * qd * self.t_stop

    def step(self, q, qd, dt, fraction):
        self.t = min(self.t + dt, self.t_stop)
        if self.t_stop == 0.0:
            return self.q0.copy(), np.zeros_like(self.qd0), True
        k = self.t / self.t_stop
        qn = self.q0 + self.qd0 * self.t * (1 - 0.5 * k)
        return qn, self.qd0 * (1 - k), self.t >= self.t_stop


def _approach(current: np.ndarray, goal: np.ndarray, a: float, dt: float) -> np.ndarray:
    """``current`` moved towards ``goal`` by at most ``a·dt`` in its largest coordinate (synchronised)."""
    delta = goal - current
    big = float(np.abs(delta).max())
    return goal.copy() if big <= a * dt else current + delta * (a * dt / big)


class JointSpeed(Motion):
    """``speedj(qd, a)``: joint speeds approach ``qd`` with acceleration ``a`` and hold it.

    Parameters
    ----------
    qd : ndarray
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).
    """

    def __init__(self, qd: np.ndarray, a: float) -> None:
        self.qd_target, self.a = np.asarray(qd, float), float(a)

    def step(self, q, qd, dt, fraction):
        qdn = _approach(qd, self.qd_target * fraction, self.a, dt)
        return q + 0.5 * (qd + qdn) * dt, qdn, False


class ToolSpeed(Motion):
    """``speedl(xd, a)``: the tool's twist (m/s, rad/s, in the base) approaches ``xd`` with ``a``.

    The commanded pose is integrated exactly (translation ``v·dt``, rotation ``exp(ω·dt)``) and
    the joints follow it by IK on the branch they are on, so the tool moves on the twist's line;
    where that needs more than the joint speed limit (a singularity) it flags ``singular``.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    xd : ndarray
    a : float
        Acceleration (rad/s² in joint space, m/s² for the tool).
    """

    def __init__(self, robot, xd: np.ndarray, a: float) -> None:
        self.robot, self.xd_target, self.a = robot, np.asarray(xd, float), float(a)
        self.twist = np.zeros(6)
        self.singular = False
        self.stopping = False  # stopl: the twist falls to zero on the same line, then the motion ends
        self.pose: np.ndarray | None = None

    def stop(self, a: float) -> None:
        """Bring the tool to rest at the linear acceleration ``a`` (m/s²), as speedStop does.

        Parameters
        ----------
        a : float
            Acceleration (rad/s² in joint space, m/s² for the tool).
        """
        self.xd_target, self.a, self.stopping = np.zeros(6), float(a), True

    def step(self, q, qd, dt, fraction):
        self.twist = _approach(self.twist, self.xd_target * fraction, self.a, dt)
        T = (self.robot.fk(q) if self.pose is None else self.pose).copy()
        T[:3, 3] += self.twist[:3] * dt
        T[:3, :3] = rotvec_to_matrix(self.twist[3:] * dt) @ T[:3, :3]
        qn = ik_nearest(self.robot, T, q)
        if qn is None or float(np.abs(qn - q).max()) > MAX_JOINT_SPEED * dt:
            self.singular = True  # out of reach, or a joint would need more than its speed limit
            return q, qd, False
        self.pose = T
        done = self.stopping and not self.twist.any()
        return qn, (np.zeros_like(qn) if done else (qn - q) / dt), done


class Servo(Motion):
    """``servoj(q, t, lookahead_time, gain)``: track the latest target.

    The joints move towards the target at ``k·(target − q)`` with ``k = min(gain, 1/lookahead_time)``
    s⁻¹ (a longer lookahead smooths more, a lower gain is softer), capped at the arm's joint speed.

    Parameters
    ----------
    target : ndarray
        The frame the result is expressed in.
    lookahead, gain : float
    """

    def __init__(self, target: np.ndarray, lookahead: float, gain: float) -> None:
        self.update(target, lookahead, gain)

    def update(self, target: np.ndarray, lookahead: float, gain: float) -> None:
        """A new servo target and its tracking: the gain is capped at ``1 / lookahead`` (servoj's rule).

        Parameters
        ----------
        target : ndarray, shape (6,)
            Joint values (rad).
        lookahead : float
            Seconds (0.03-0.2 on a UR).
        gain : float
            Proportional gain (100-2000 on a UR).
        """
        self.target = np.asarray(target, float).copy()
        self.k = min(float(gain), 1.0 / max(float(lookahead), 1e-3))

    def step(self, q, qd, dt, fraction):
        assert self.target is not None  # set by update
        qdn = (self.target - q) * min(self.k, 1.0 / dt) * fraction
        big = float(np.abs(qdn).max())
        if big > MAX_JOINT_SPEED:
            qdn *= MAX_JOINT_SPEED / big
        return q + qdn * dt, qdn, False
