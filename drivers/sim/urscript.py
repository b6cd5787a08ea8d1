"""What ur_rtde's control script does on a UR controller, done by the simulator.

``RTDEControlInterface`` uploads a URScript program (``def rtde_control(): ...``) and then talks to
it through RTDE registers: it writes a command number to ``input_int_register_0`` and arguments to
``input_double_register_0..`` (and ``input_int_register_1..``); the script answers through
``output_int_register_0`` (1 ready for a command, 2 done with it), results in
``output_double_register_0..5`` or ``output_int_register_1``, and async progress in
``output_int_register_2``. The register offset (0, or 24 with ``use_upper_range_registers``) and
waypoint paths (``movej(...)``/``movel(p[...])`` lines after ``# inject move path``) come from the
uploaded text. No URScript is interpreted: :class:`ControlScript` does what each command would.
"""

from __future__ import annotations

import logging
import math
import re

import numpy as np

from drivers.sim.motion import JointSpeed, Motion, Playback, Servo, ToolSpeed
from frames.rotations import matrix_to_pose, pose_to_matrix
from kinematics import trajectory as tr
from kinematics.errors import KinematicsError

__all__ = ["ControlScript", "parse_path", "CONTINUOUS"]

_LOG = logging.getLogger("framekin.sim")

READY, DONE = 1, 2
CONTINUOUS = {6, 9, 10, 11, 24, 25, 26, 27, 38, 58, 99}  # processed every cycle; the script stays ready
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_MOVE = re.compile(
    rf"(movej|movel|movep)\((p?)\[([^\]]*)\]\s*,\s*a\s*=\s*({_NUM})\s*,\s*v\s*=\s*({_NUM})\s*,\s*r\s*=\s*({_NUM})\s*\)"
)
_OFFSET = re.compile(r"global\s+reg_offset_(float|int)\s*=\s*(\d+)")


def parse_path(text: str) -> list[tuple[str, bool, np.ndarray, float, float, float]]:
    """The moves injected after ``# inject move path``: ``(kind, is_pose, target(6), a, v, r)`` each.

    Parameters
    ----------
    text : str

    Returns
    -------
    list[tuple[str, bool, ndarray, float, float, float]]
    """
    i = text.find("# inject move path\n")
    if i < 0:
        return []
    block = text[i:]
    end = re.search(r"^\s*end\s*$", block, re.M)
    block = block[: end.start()] if end else block
    out = []
    for m in _MOVE.finditer(block):
        target = np.array([float(x) for x in m.group(3).split(",")])
        if target.shape != (6,):
            raise ValueError(f"path move {m.group(0)!r}: expected 6 values")
        out.append((m.group(1), m.group(2) == "p", target, float(m.group(4)), float(m.group(5)), float(m.group(6))))
    return out


class ControlScript:
    """ur_rtde's control script running on a :class:`~drivers.sim.controller.Controller`.

    Parameters
    ----------
    ctrl : Controller
    text : str
    """

    def __init__(self, ctrl, text: str) -> None:
        self.c = ctrl
        offs = dict(_OFFSET.findall(text))
        self.off_f, self.off_i = int(offs.get("float", 0)), int(offs.get("int", 0))
        self.path = parse_path(text)
        self.executing = False
        self.waiting: Motion | None = None  # a synchronous move the script is blocked in
        self.async_motion: Motion | None = None
        self.progress = 0  # the last waypoint index written to the progress register
        self.wr_count = self.op_id = 0
        self.warned: set = set()  # commands (and notes) logged once
        # A command left in the register from before this program (a stopScript's 255 not yet
        # cleared when the next upload starts) is not this program's: it acts on what is written
        # after it started.
        self._since = ctrl.packages_in
        self._async_progress(-1)
        self._out_int(0, READY)

    # ------------------------------------------------------------ registers
    def _int(self, i: int) -> int:
        return self.c.in_int[i + self.off_i]

    def _f(self, i: int, n: int = 1):
        """Input double registers ``i .. i+n-1`` a command reads: where a value enters a command, so
        it is checked here, once. NaN, an infinity or a magnitude no UR quantity has (metres,
        radians, their rates, kilograms, newtons: |x| ≤ 1e6) is a runtime error of the program, as
        URScript raises for a non-finite argument."""
        v = self.c.in_double[i + self.off_f : i + self.off_f + n]
        for k, x in enumerate(v):
            if not abs(x) <= _MAX_VALUE:  # NaN compares False: caught too
                why = "not a finite number" if not math.isfinite(x) else f"out of range (|x| ≤ {_MAX_VALUE:g})"
                raise _ProgramError(f"input_double_register_{i + k + self.off_f} = {x!r} is {why}")
        return np.array(v) if n > 1 else v[0]

    def _out_int(self, i: int, v: int) -> None:
        self.c.out_int[i + self.off_i] = int(v)

    def _out_six(self, values) -> None:
        for k, x in enumerate(np.asarray(values, float)):
            self.c.out_double[k + self.off_f] = float(x)

    def _async_progress(self, value: int) -> None:
        """The 1.6 script's register 2: op id (bits 24–30), write count (16–23), running (15), progress."""
        self.wr_count = (self.wr_count + 1) % 128
        if value == 0:
            self.op_id = (self.op_id + 1) % 128
        reg = self.wr_count * 65536 + self.op_id * 16777216 + (value + 32768 if value >= 0 else 0)
        self._out_int(2, reg)

    # ----------------------------------------------------------------- loop
    def tick(self) -> None:
        """One controller cycle of the script's main loop."""
        c = self.c
        a = self.async_motion
        if a is not None:
            if c.motion is not a:
                self.async_motion = None
                self._async_progress(-1)
            elif self.path and a.progress > 0 and a.progress != self.progress:
                self.progress = a.progress  # one write per waypoint, as signal_async_progress(i)
                self._async_progress(a.progress)
        if self.waiting is not None:
            if c.motion is not self.waiting:  # finished (a protective stop drops it: on_protective_stop)
                self.waiting = None
                self._out_int(0, DONE)
            return
        cmd = self._int(0)
        if cmd and self._since and self.c.int_changed[self.off_i] <= self._since:
            cmd = 0
        if cmd in CONTINUOUS:
            self._run(cmd)
            self._out_int(0, READY)
        elif cmd == 0:
            self.executing = False
            self._out_int(0, READY)
        elif not self.executing:
            self.executing = True
            # a protective stop ends the command without "done", as on the real controller
            if self._run(cmd) and self.waiting is None and cmd != 255 and self.c.safety_mode == 1:
                self._out_int(0, DONE)

    def on_protective_stop(self) -> None:
        self.waiting = None
        if self.async_motion is not None:
            self.async_motion = None
            self._async_progress(-1)

    # ------------------------------------------------------------- commands
    def _run(self, cmd: int) -> bool:
        """Carry out one command; False when the program stopped."""
        fn = _COMMANDS.get(cmd)
        _LOG.debug("t = %.3f s: command %d", self.c.t, cmd)
        if fn is None:
            if cmd not in self.warned:
                _LOG.info("command %d is not simulated: answered done, nothing happens", cmd)
                self.warned.add(cmd)
            return True
        try:
            fn(self)
        except _ProgramError as exc:
            _LOG.info("the program stops: command %d (%s): %s", cmd, fn.__name__, exc)
            self.c.stop_program(f"a runtime error in command {cmd} ({fn.__name__})")
            return False
        return True

    def _move(self, make, async_: bool) -> None:
        """Start a planned move: refused with a protective stop where it cannot be done."""
        c = self.c
        if c.safety_mode != 1:  # refused without "done": the client sees the protective stop
            _LOG.info("move refused: the robot is in a protective stop")
            return
        why = c.can_move()
        if why is not None:
            raise _ProgramError(f"cannot move: {why}")
        if self.async_motion is not None:
            c.motion, self.async_motion = None, None
        try:
            motion = make()
        except KinematicsError as exc:
            c.protective_stop(str(exc))
            return
        c.start(motion)
        if async_:
            self.async_motion, self.progress = motion, 0
            self._async_progress(0)
        else:
            self.waiting = motion

    def _rate(self) -> float:
        return 1.0 / self.c.period

    def _move_j(self, q: np.ndarray, v: float, a: float) -> Motion:
        if not self.c.within_limits(q):
            raise KinematicsError(f"movej target {np.round(q, 4).tolist()} is outside the joint limits or the floor")
        return Playback(tr.move_j(self.c.q, q, v, a, rate=self._rate()))

    def _move_l(self, T: np.ndarray, v: float, a: float) -> Motion:
        return Playback(tr.move_l(self.c.robot, self.c.q, T, v, a, rate=self._rate()))

    def _ik(self, pose, q_ref=None) -> np.ndarray | None:
        from kinematics.ur import ik_nearest

        return ik_nearest(self.c.robot, pose_to_matrix(pose), self.c.q if q_ref is None else q_ref)

    def _ik_or_stop(self, pose) -> np.ndarray | None:
        q = self._ik(pose)
        if q is None:
            self.c.protective_stop(f"no IK solution for the pose {np.round(pose, 4).tolist()}: out of reach")
        return q

    def movej(self) -> None:
        q, v, a = self._f(0, 6), self._f(6), self._f(7)
        self._move(lambda: self._move_j(q, v, a), self._int(1) == 1)

    def movej_ik(self) -> None:
        q = self._ik_or_stop(self._f(0, 6))
        if q is not None:
            v, a = self._f(6), self._f(7)
            self._move(lambda: self._move_j(q, v, a), self._int(1) == 1)

    def movel(self) -> None:
        T, v, a = pose_to_matrix(self._f(0, 6)), self._f(6), self._f(7)
        self._move(lambda: self._move_l(T, v, a), self._int(1) == 1)

    def movel_fk(self) -> None:
        T, v, a = self.c.robot.fk(self._f(0, 6)), self._f(6), self._f(7)
        self._move(lambda: self._move_l(T, v, a), self._int(1) == 1)

    def move_path(self) -> None:
        self._move(self._path_motion, self._int(1) == 1)

    def _path_motion(self) -> Motion:
        """The injected path: runs of movej or movel waypoints, blended within a run."""
        if not self.path:
            raise KinematicsError("move_path: the uploaded script has no path")
        c, q, parts = self.c, self.c.q.copy(), []
        i = 0
        while i < len(self.path):
            kind = "j" if self.path[i][0] == "movej" else "l"
            j = i
            while j < len(self.path) and ("j" if self.path[j][0] == "movej" else "l") == kind:
                j += 1
            run = self.path[i:j]
            v, a = run[0][4], run[0][3]
            r = max(w[5] for w in run[:-1]) if len(run) > 1 else 0.0
            if kind == "j":
                targets: list[np.ndarray] = []
                for _, is_pose, tgt, *_ in run:
                    qt = self._ik(tgt, targets[-1] if targets else q) if is_pose else tgt
                    if qt is None or not c.within_limits(qt):
                        raise KinematicsError(f"path waypoint {np.round(tgt, 4).tolist()} cannot be reached")
                    targets.append(qt)
                W = np.vstack([q, targets])
                blend = _fit_blend(W, v, a, self._joint_blend(W, r, v), lambda d: np.abs(d).max(axis=-1))
                parts.append(tr.path_j(W, v, a, blend=blend, rate=self._rate()))
            else:
                poses = [pose_to_matrix(tgt) if is_pose else c.robot.fk(tgt) for _, is_pose, tgt, *_ in run]
                P = np.vstack([c.robot.fk(q)[None, :3, 3], np.array(poses)[:, :3, 3]])
                blend = _fit_blend(P, v, a, r / v, lambda d: np.linalg.norm(d, axis=-1))
                parts.append(tr.path_l(c.robot, q, np.array(poses), v, a, blend=blend * v, rate=self._rate()))
            q = parts[-1].q[-1]
            i = j
        traj = tr.concatenate(parts)
        tcp = self.c.robot.fk(traj.q)[:, :3, 3] if any(w[1] for w in self.path) else None  # once for all
        wps = np.array([self._target_q(w, traj, tcp) for w in self.path])
        times = np.array([traj.t[int(np.argmin(np.abs(traj.q - w).max(axis=1)))] for w in wps])
        return Playback(traj, waypoint_times=np.concatenate([[0.0], np.sort(times)[:-1]]))

    @staticmethod
    def _target_q(w, traj, tcp: np.ndarray | None) -> np.ndarray:
        """A waypoint's joint values: its own, or for a pose the sample whose TCP comes nearest."""
        _, is_pose, tgt, *_ = w
        if not is_pose or tcp is None:
            return tgt
        return traj.q[int(np.argmin(np.linalg.norm(tcp - tgt[:3], axis=1)))]

    def _joint_blend(self, W: np.ndarray, r: float, v: float) -> float:
        """A blend radius (m of the TCP) as blend seconds of a joint path: the TCP comes ``r`` from a
        waypoint that much before it."""
        if r <= 0 or len(W) < 3:
            return 0.0
        p = self.c.robot.fk(W)[:, :3, 3]
        dist = np.linalg.norm(np.diff(p, axis=0), axis=1)
        dur = np.abs(np.diff(W, axis=0)).max(axis=1) / v
        ok = dist > 1e-9
        if not ok.any():
            return 0.0
        return float(min((r / dist[ok] * dur[ok]).min(), 0.5 * dur[ok].min()))

    def speedj(self) -> None:
        qd, a = self._f(0, 6), self._f(6)
        m = self.c.motion
        if isinstance(m, JointSpeed):
            m.qd_target, m.a = qd, a
        elif self.c.can_move() is None:
            self.c.start(JointSpeed(qd, a))

    def speedl(self) -> None:
        xd, a = self._f(0, 6), self._f(6)
        m = self.c.motion
        if isinstance(m, ToolSpeed):
            m.xd_target, m.a = xd, a
        elif self.c.can_move() is None:
            self.c.start(ToolSpeed(self.c.robot, xd, a))

    def _servo(self, q: np.ndarray | None) -> None:
        if q is None:
            return
        look, gain = self._f(9), self._f(10)
        m = self.c.motion
        if not self.c.within_limits(q):
            self.c.protective_stop(f"servo target {np.round(q, 4).tolist()} is outside the joint limits or the floor")
        elif isinstance(m, Servo):
            m.update(q, look, gain)
        elif self.c.can_move() is None:
            self.c.start(Servo(q, look, gain))

    def servoj(self) -> None:
        self._servo(self._f(0, 6))

    def servol(self) -> None:
        self._servo(self._ik_or_stop(self._f(0, 6)))

    def _stop(self, a: float, tool: bool = False) -> None:
        c = self.c
        if self.async_motion is not None:
            self.async_motion = None
            self._async_progress(-1)
        if c.motion is not None:
            m = c.motion
            if tool and isinstance(m, ToolSpeed):
                m.stop(a)  # stopl of a tool motion keeps it on its line
                d: Motion = m
            else:
                d = c.stop_motion(a, tool)
            if self._int(1) != 1:  # asynchronous stop: done at once
                self.waiting = d

    def stopj(self) -> None:
        self._stop(self._f(0))

    def stopl(self) -> None:
        self._stop(self._f(0), tool=True)

    def speed_stop(self) -> None:
        self._stop(self._f(0) or 10.0, tool=isinstance(self.c.motion, ToolSpeed))

    def servo_stop(self) -> None:
        self._stop(self._f(0) or 10.0)

    def set_payload(self) -> None:
        self.c.payload, self.c.payload_cog = self._f(0), self._f(1, 3)

    def set_tcp(self) -> None:
        self.c.set_tcp(self._f(0, 6))

    def get_tcp_offset(self) -> None:
        self._out_six(self.c.tcp_offset())

    def ik_args(self) -> None:
        x, qnear = self._f(0, 6), self._f(6, 6)
        q = self._ik(x, qnear)
        if q is None:
            raise _ProgramError(f"get_inverse_kin: no solution for the pose {np.round(x, 4).tolist()}")
        self._out_six(q)

    def ik_default(self) -> None:
        x = self._f(0, 6)
        q = self._ik(x)
        if q is None:
            raise _ProgramError(f"get_inverse_kin: no solution for the pose {np.round(x, 4).tolist()}")
        self._out_six(q)

    def ik_has_solution(self) -> None:
        self._out_int(1, int(self._ik(self._f(0, 6)) is not None))

    def fk_default(self) -> None:
        self._out_six(matrix_to_pose(self.c.tcp))

    def fk_args(self) -> None:
        from kinematics import ur

        q, tcp = self._f(0, 6), self._f(6, 6)
        self._note_stale(6, 6, "getForwardKinematics(q, tcp_offset): the TCP", tcp)
        r = self.c.robot
        m = ur.model(r.model_name, tcp_offset=tcp, calibration=r.calibration)
        self._out_six(matrix_to_pose(m.fk(q)))

    def _note_stale(self, first: int, n: int, what: str, values) -> None:
        """Log once when input double registers ``first .. first+n-1`` were not written since the
        command register last changed: the command then reads what an earlier command left there."""
        c, since = self.c, self.c.int_changed[self.off_i]
        if all(c.double_written[i + self.off_f] >= since for i in range(first, first + n)):
            return
        key = ("stale", what)
        if key not in self.warned:
            self.warned.add(key)
            _LOG.info(
                "%s comes from input registers %d-%d as an earlier command left them (%s): ur_rtde 1.6 "
                "does not send it with this command (URDriver.robot_fk writes it first with poseTrans)",
                what,
                first + self.off_f,
                first + self.off_f + n - 1,
                np.round(np.asarray(values, float), 6).tolist(),
            )

    def flange_pose(self) -> None:
        self._out_six(matrix_to_pose(self.c.robot.fk(self.c.q, frame="tool0")))

    def pose_trans(self) -> None:
        self._out_six(matrix_to_pose(pose_to_matrix(self._f(0, 6)) @ pose_to_matrix(self._f(6, 6))))

    def pose_within(self) -> None:
        q = self._ik(self._f(0, 6))
        self._out_int(1, int(q is not None and self.c.within_limits(q)))

    def joints_within(self) -> None:
        self._out_int(1, int(self.c.within_limits(self._f(0, 6))))

    def is_steady(self) -> None:
        self._out_int(1, int(self.c.motion is None and float(np.abs(self.c.qd).max()) < 1e-9))

    def torques(self) -> None:
        self._out_six(np.zeros(6))  # no dynamics model: zeros, as the issue allows

    def step_time(self) -> None:
        self.c.out_double[self.off_f] = self.c.period

    def history(self) -> None:
        h = self.c.history
        k = min(max(self._int(1), 0), len(h) - 1) if h else 0
        self._out_six(h[-1 - k] if h else self.c.q)

    def target_waypoint(self) -> None:
        self._out_six(matrix_to_pose(self.c.robot.fk(self.c.target_q)))

    def protective_stop(self) -> None:
        self.c.protective_stop("triggerProtectiveStop() by the client")

    def set_watchdog(self) -> None:
        self.c.watchdog = self._f(0) or None
        self.c.last_input = self.c.t

    def kick_watchdog(self) -> None:
        self.c.last_input = self.c.t

    def jog_start(self) -> None:
        speeds, feature = self._f(0, 6), int(self._f(6))
        if feature == 1:  # tool feature: the speeds are in the TCP frame
            R = self.c.tcp[:3, :3]
            speeds = np.concatenate([R @ speeds[:3], R @ speeds[3:]])
        m = self.c.motion
        if isinstance(m, ToolSpeed):
            m.xd_target = speeds
        elif self.c.can_move() is None:
            self.c.start(ToolSpeed(self.c.robot, speeds, 0.5))

    def jog_stop(self) -> None:
        self._stop(1.2, tool=True)

    def zero(self) -> None:
        """Commands that change nothing a simulation shows (force mode, gravity, teach mode ...)."""

    def stop_script(self) -> None:
        self.c.stop_program("stopScript() by the client")


def _fit_blend(W: np.ndarray, v: float, a: float, blend: float, length) -> float:
    """The shortest blend (s), at least ``blend``, for a path through ``W`` at speed ``v`` whose speed
    changes (from rest, through each corner, to rest) need no more than the acceleration ``a``."""
    if blend <= 0:
        return 0.0
    D = np.diff(W, axis=0)

    def need(b: float) -> float:  # a longer blend slows the short segments: need falls as b grows
        dur = np.maximum(length(D) / v, 2 * b)
        V = np.vstack([np.zeros(W.shape[1]), D / dur[:, None], np.zeros(W.shape[1])])
        return float(length(np.diff(V, axis=0)).max()) / (2 * a)

    if need(blend) <= blend:
        return blend
    lo, hi = blend, max(blend, v / a)  # need(v/a) <= v/a: no change of speed exceeds 2v
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if need(mid) <= mid else (mid, hi)
    return hi


_MAX_VALUE = 1e6


class _ProgramError(Exception):
    """What makes a URScript program stop (a runtime error on the real controller)."""


_COMMANDS = {
    1: ControlScript.movej,
    2: ControlScript.movej_ik,
    3: ControlScript.movel,
    4: ControlScript.movel_fk,
    6: ControlScript.zero,
    7: ControlScript.zero,
    8: ControlScript.zero,
    9: ControlScript.speedj,
    10: ControlScript.speedl,
    11: ControlScript.servoj,
    15: ControlScript.speed_stop,
    16: ControlScript.servo_stop,
    17: ControlScript.set_payload,
    18: ControlScript.zero,
    19: ControlScript.zero,
    20: ControlScript.zero,
    21: ControlScript.zero,
    24: ControlScript.servol,
    26: ControlScript.step_time,
    27: ControlScript.history,
    28: ControlScript.target_waypoint,
    29: ControlScript.set_tcp,
    30: ControlScript.ik_args,
    31: ControlScript.protective_stop,
    32: ControlScript.movel,
    33: ControlScript.stopl,
    34: ControlScript.stopj,
    35: ControlScript.set_watchdog,
    36: ControlScript.pose_within,
    37: ControlScript.joints_within,
    38: ControlScript.torques,
    39: ControlScript.pose_trans,
    40: ControlScript.get_tcp_offset,
    41: ControlScript.jog_start,
    42: ControlScript.jog_stop,
    43: ControlScript.fk_default,
    44: ControlScript.fk_args,
    45: ControlScript.move_path,
    46: ControlScript.ik_default,
    47: ControlScript.is_steady,
    58: ControlScript.flange_pose,
    59: ControlScript.zero,
    60: ControlScript.ik_has_solution,
    61: ControlScript.ik_has_solution,
    99: ControlScript.kick_watchdog,
    255: ControlScript.stop_script,
}
