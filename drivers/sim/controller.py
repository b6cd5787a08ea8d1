"""The simulated UR controller's state: the arm, its modes, safety, registers and I/O.

One :class:`Controller` steps at the controller's rate (500 Hz e-Series, 125 Hz CB3) in
controller time; the servers of :mod:`drivers.sim.simulator` read and write it under its lock. Its
kinematics is framekin's (:func:`kinematics.ur.model`, calibration and TCP offset honoured).

Modes and bits follow UR's RTDE guide: ``robot_mode`` 3 POWER_OFF, 5 IDLE (powered, brakes
engaged), 7 RUNNING; ``safety_mode`` 1 NORMAL, 3 PROTECTIVE_STOP; ``robot_status_bits`` bit 0
power on, bit 1 program running; ``safety_status_bits`` bit 0 normal, bit 2 protective stopped;
``runtime_state`` 1 STOPPED, 2 PLAYING.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import deque
from typing import Any

import numpy as np

from drivers.sim.motion import Decelerate, Motion, ToolSpeed
from frames.rotations import matrix_to_pose

__all__ = ["Controller", "POWER_OFF", "IDLE", "RUNNING", "NORMAL", "PROTECTIVE_STOP", "UNLOCK_DELAY"]

POWER_OFF, IDLE, RUNNING = 3, 5, 7
NORMAL, PROTECTIVE_STOP = 1, 3
ROBOT_MODE_NAMES = {3: "POWER_OFF", 4: "POWER_ON", 5: "IDLE", 7: "RUNNING"}
UNLOCK_DELAY = 5.0  # s (controller time): a protective stop cannot be unlocked sooner, as on a real arm

_LOG = logging.getLogger("framekin.sim")


class Controller:
    """A virtual UR controller: the arm and everything its interfaces report.

    Parameters
    ----------
    robot : URRobot
        The arm (its TCP offset is the active TCP; ``set_tcp`` replaces it).
    period : float
        Controller step, s (1/500 e-Series, 1/125 CB3).
    q0 : array (6,)
        Joint values at power-up.
    floor : float or None
        A TCP below ``z = floor`` (m, in the base) is a protective stop; None switches it off.
    scene : kinematics.collision.Scene, optional
        A cell holding this arm (base at the scene's mount): a step that would bring a checked pair
        within ``margin`` of contact is a protective stop naming the pair, and
        ``isJointsWithinSafetyLimits`` says False for a colliding configuration.
    powered : bool
        Start RUNNING (power on, brakes released); False: POWER_OFF.
    """

    def __init__(
        self, robot, period: float, q0, floor: float | None = 0.0, powered: bool = True, scene=None, margin: float = 0.0
    ) -> None:
        from kinematics import ur

        self._ur = ur
        self.robot = robot
        self.period = float(period)
        self.floor = floor
        # a cell (kinematics.collision.Scene) holding this arm: a step that would bring a checked pair
        # within margin of contact is not taken (a protective stop naming the pair)
        self.scene, self.margin = scene, float(margin)
        if scene is not None:
            scene.in_collision(np.asarray(q0, float), self.margin)  # packs the cell now, not in a client's move
        self.lock = threading.RLock()
        self.t = 0.0
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(6)
        self.target_q = self.q.copy()
        self.tcp = robot.fk(self.q)
        self.tcp_speed = np.zeros(6)
        self.robot_mode = RUNNING if powered else POWER_OFF
        self.safety_mode = NORMAL
        self.stopped_at: float | None = None  # controller time of the last protective stop
        self.program_running = False
        self.program_name = "<unnamed>"
        self.motion: Motion | None = None
        self.in_int, self.in_double = [0] * 48, [0.0] * 48
        # For stale-register notes: the input package that last wrote each double register, and
        # the one that last changed each int register (a new command in the command register).
        self.packages_in = 0
        self.double_written, self.int_changed = [0] * 48, [0] * 48
        self.out_int, self.out_double = [0] * 48, [0.0] * 48
        self.in_bits = self.out_bits = 0  # bit registers 0..127
        self.digital_out = self.configurable_out = self.tool_out = 0
        self.analog_out = [0.0, 0.0]
        self.slider = 1.0  # target_speed_fraction
        self.payload, self.payload_cog = 0.0, np.zeros(3)
        self.history: deque[np.ndarray] = deque(maxlen=1000)  # actual_q of the last steps, newest last
        self.last_input = 0.0  # controller time of the last RTDE input package (the watchdog)
        self.watchdog: float | None = None  # minimum input frequency, Hz
        self.script: Any = None  # the running control script (drivers.sim.urscript.ControlScript)
        self._target_key, self._target_cache = b"", np.zeros(6)

    # ------------------------------------------------------------------ time
    def step(self) -> None:
        """One controller period: the control script, the motion, then the safety checks."""
        with self.lock:
            if self.script is not None and self.program_running:
                try:
                    self.script.tick()
                except Exception as e:  # a value the script cannot use (NaN, inf, ...): a runtime error
                    # stops the program, as URScript's does; the clock itself never stops
                    self.stop_program(f"runtime error in the control script: {type(e).__name__}: {e}")
            m = self.motion
            if m is not None and self.safety_mode == NORMAL and self.robot_mode == RUNNING:
                try:
                    q, qd, done = m.step(self.q, self.qd, self.period, self.slider)
                    T = self.robot.fk(q)
                except Exception as e:  # noqa: BLE001 - a motion that cannot go on stops the arm
                    self.protective_stop(f"the motion cannot continue: {type(e).__name__}: {e}")
                else:
                    self._take_step(m, q, qd, T, done)
            elif m is not None and self.safety_mode != NORMAL:
                self.motion = None
            if self.watchdog and self.t - self.last_input > 1.0 / self.watchdog and self.motion is not None:
                _LOG.info("watchdog: no RTDE input for %.3f s: the arm stops", self.t - self.last_input)
                self.stop_motion(10.0)
                self.watchdog = None
            # the tool's twist in the base (zero at rest: no Jacobian then, most steps of an idle arm)
            self.tcp_speed = self.robot.jacobian(self.q) @ self.qd if self.qd.any() else np.zeros(6)
            self.history.append(self.q.copy())
            self.t += self.period

    def _take_step(self, m, q, qd, T, done: bool) -> None:
        """Take the motion's step to ``q`` unless it breaks a limit: then the arm stops where it was."""
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self.protective_stop(f"the motion gave non-finite joint values {np.round(q, 4).tolist()}")
        elif not self._in_range(q):
            self.protective_stop(f"joint limit: q = {np.round(q, 4).tolist()} outside the robot's limits")
        elif self.floor is not None and T[2, 3] < self.floor:
            self.protective_stop(f"the TCP would go below the floor (z = {T[2, 3]:.4f} m < {self.floor} m)")
        elif self.scene is not None and self.scene.in_collision(q, self.margin):
            pairs = sorted(" vs ".join(p) for p in self.scene.colliding_pairs(q, self.margin))
            self.protective_stop(f"collision ahead: {', '.join(pairs)} (the arm stops before contact)")
        elif isinstance(m, ToolSpeed) and m.singular:
            self.protective_stop("speedl needs unbounded joint speed: a singularity")
        else:
            self.q, self.qd, self.tcp = q, qd, T
            if m.target is not None:
                self.target_q = m.target
            if done:
                self.motion = None

    # --------------------------------------------------------------- safety
    def protective_stop(self, reason: str) -> None:
        """Stop the arm at once and report a protective stop.

        One recovery for every kind (a move out of reach, the floor, a collision ahead, a joint
        limit, ``triggerProtectiveStop``), as an e-Series controller running ur_rtde's control script
        needs: the program stops with the arm, the dashboard's ``unlock protective stop`` (not within
        5 s) clears the stop, and the script is uploaded again (ur_rtde's ``reuploadScript()``).
        Until then the dashboard says ``STOPPED`` and ``Program running: false``: what a move does.

        Parameters
        ----------
        reason : str
        """
        with self.lock:
            self.motion = None
            self.qd = np.zeros(6)
            self.target_q = self.q.copy()
            if self.safety_mode != PROTECTIVE_STOP:
                _LOG.info("protective stop at t = %.3f s: %s", self.t, reason)
            self.safety_mode = PROTECTIVE_STOP
            self.stopped_at = self.t
            if self.script is not None:
                self.script.on_protective_stop()
            if self.program_running:
                self.stop_program(
                    "a protective stop; to go on: dashboard 'unlock protective stop' (5 s after it), "
                    "then upload the script again (ur_rtde: reuploadScript())"
                )

    def unlock_protective_stop(self) -> str:
        with self.lock:
            if self.safety_mode != PROTECTIVE_STOP:
                return "Protective stop releasing"
            assert self.stopped_at is not None
            if self.t - self.stopped_at < UNLOCK_DELAY:
                return (
                    "Cannot unlock protective stop until 5s after occurrence. "
                    "Always inspect cause of protective stop before unlocking"
                )
            self.safety_mode = NORMAL
            return "Protective stop releasing"

    def within_limits(self, q) -> bool:
        """``q`` within the joints' range and its TCP above the floor (UR's ``is_within_safety_limits``).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).

        Returns
        -------
        bool
        """
        q = np.asarray(q, float)
        if q.shape != (6,) or not np.all(np.isfinite(q)) or not self._in_range(q):
            return False
        if self.scene is not None and self.scene.in_collision(q, self.margin):
            return False
        return self.floor is None or self.robot.fk(q)[2, 3] >= self.floor - 1e-9

    def _in_range(self, q: np.ndarray) -> bool:
        """``q`` within the robot's joint limits (``robot.limits``; ±2π on a UR), without
        :meth:`Robot.within_limits`'s input checks: this runs every controller step."""
        lim = self.robot.limits
        return bool(np.all((q >= lim[:, 0]) & (q <= lim[:, 1])))

    def can_move(self) -> str | None:
        """Why the arm cannot move now, or None."""
        if self.robot_mode != RUNNING:
            return f"the robot is {ROBOT_MODE_NAMES.get(self.robot_mode, self.robot_mode)}, not RUNNING"
        if self.safety_mode != NORMAL:
            return "the robot is in a protective stop"
        return None

    # --------------------------------------------------------------- motion
    def start(self, motion: Motion) -> None:
        """Make ``motion`` what the arm does from the next step on (a deceleration keeps the speed).

        Parameters
        ----------
        motion : Motion
        """
        with self.lock:
            self.qd = np.zeros(6) if not isinstance(motion, Decelerate) else self.qd
            self.motion = motion

    def stop_motion(self, a: float, tool: bool = False) -> Decelerate:
        """Replace the motion by a deceleration with ``a`` (rad/s², or m/s² of the TCP with ``tool``).

        Parameters
        ----------
        a : float
            Acceleration (rad/s² in joint space, m/s² for the tool).
        tool : bool, optional

        Returns
        -------
        Decelerate
        """
        with self.lock:
            speed = float(np.linalg.norm(self.tcp_speed[:3])) if tool else None
            d = Decelerate(self.q, self.qd, a, speed)
            self.motion = d
            return d

    # ------------------------------------------------------------ power
    def power_on(self) -> None:
        with self.lock:
            if self.robot_mode == POWER_OFF:
                self.robot_mode = IDLE

    def power_off(self) -> None:
        with self.lock:
            self.motion = None
            self.qd = np.zeros(6)
            self.robot_mode = POWER_OFF
            self.stop_program("power off")

    def brake_release(self) -> None:
        with self.lock:
            if self.robot_mode in (IDLE, 4):
                self.robot_mode = RUNNING

    def stop_program(self, why: str) -> None:
        """Stop the running program (the dashboard then says STOPPED), logging ``why``.

        Parameters
        ----------
        why : str
        """
        with self.lock:
            if self.program_running:
                _LOG.info("program %s stopped: %s", self.program_name, why)
            self.program_running = False
            self.script = None
            if not isinstance(self.motion, Decelerate):
                self.motion = None
                self.qd = np.zeros(6)

    # ------------------------------------------------------------- TCP
    def set_tcp(self, pose) -> None:
        """Use the tool offset ``pose`` (a UR pose vector ``x y z rx ry rz`` in the flange) from now on.

        Parameters
        ----------
        pose : array_like, shape (6,)
            A pose in the parent frame (4×4; identity when omitted).
        """
        with self.lock:
            r = self.robot
            self.robot = self._ur.model(r.model_name, tcp_offset=np.asarray(pose, float), calibration=r.calibration)
            self.tcp = self.robot.fk(self.q)

    def tcp_offset(self) -> np.ndarray:
        off = self.robot.tcp_offset
        return np.zeros(6) if off is None else off.copy()

    # ------------------------------------------------------------- RTDE
    def values(self) -> dict:
        """The RTDE output variables now (names as UR's RTDE guide)."""
        with self.lock:
            pose = matrix_to_pose(self.tcp)
            running = self.robot_mode == RUNNING
            bits = (1 if self.robot_mode != POWER_OFF else 0) | (2 if self.program_running else 0)
            sbits = 1 if self.safety_mode == NORMAL else (4 | 1024)
            v = {
                "timestamp": self.t,
                "actual_q": self.q.copy(),
                "target_q": self.target_q.copy(),
                "actual_qd": self.qd.copy(),
                "target_qd": self.qd.copy(),
                "actual_TCP_pose": pose,
                "target_TCP_pose": self._target_pose(),
                "actual_TCP_speed": self.tcp_speed.copy(),
                "target_TCP_speed": self.tcp_speed.copy(),
                "robot_mode": self.robot_mode,
                "safety_mode": self.safety_mode,
                "safety_status": self.safety_mode,
                "runtime_state": 2 if self.program_running else 1,
                "speed_scaling": self.slider if running else 0.0,
                "target_speed_fraction": self.slider,
                "speed_scaling_combined": self.slider if running else 0.0,
                "joint_mode": [253 if running else (255 if self.robot_mode == IDLE else 239)] * 6,
                "robot_status_bits": bits,
                "safety_status_bits": sbits,
                "actual_digital_output_bits": self.digital_out | (self.configurable_out << 8) | (self.tool_out << 16),
                "standard_analog_output0": self.analog_out[0],
                "standard_analog_output1": self.analog_out[1],
                "payload": self.payload,
                "payload_cog": self.payload_cog.copy(),
                "tcp_offset": self.tcp_offset(),
                "actual_main_voltage": 48.0,
                "actual_robot_voltage": 48.0 if self.robot_mode != POWER_OFF else 0.0,
                "joint_temperatures": [30.0] * 6,
                "output_bit_registers0_to_31": self.out_bits & 0xFFFFFFFF,
                "output_bit_registers32_to_63": (self.out_bits >> 32) & 0xFFFFFFFF,
            }
            return v

    def register(self, name: str):
        """An RTDE register by its name (``output_int_register_3``, ``input_double_register_0`` ...);
        None for a name that is no register.

        Parameters
        ----------
        name : str
            A name.
        """
        kind, _, index = name.rpartition("_")
        if not index.isdigit():
            return None
        i = int(index)
        tables: dict[str, list] = {
            "output_int_register": self.out_int,
            "output_double_register": self.out_double,
            "input_int_register": self.in_int,
            "input_double_register": self.in_double,
        }
        table = tables.get(kind)
        if table is not None:
            return table[i] if i < len(table) else None
        if kind in ("output_bit_register", "input_bit_register") and i < 128:
            return bool(((self.out_bits if kind[0] == "o" else self.in_bits) >> i) & 1)
        return None

    def _target_pose(self) -> np.ndarray:
        key = self.target_q.tobytes()
        if self._target_key != key:
            self._target_key, self._target_cache = key, matrix_to_pose(self.robot.fk(self.target_q))
        return self._target_cache

    def apply_inputs(self, fields: dict) -> None:
        """One RTDE input package: registers, the speed slider, standard and tool outputs.

        Parameters
        ----------
        fields : dict
        """
        with self.lock:
            self.last_input = self.t
            self.packages_in += 1
            for name, val in fields.items():
                if name.startswith("input_int_register_"):
                    i = int(name.rsplit("_", 1)[1])
                    if self.in_int[i] != int(val):
                        self.int_changed[i] = self.packages_in
                    self.in_int[i] = int(val)
                elif name.startswith("input_double_register_"):
                    i = int(name.rsplit("_", 1)[1])
                    self.in_double[i] = float(val)
                    self.double_written[i] = self.packages_in
                elif name.startswith("input_bit_register_"):
                    i = int(name.rsplit("_", 1)[1])
                    self.in_bits = (self.in_bits | (1 << i)) if val else (self.in_bits & ~(1 << i))
            if fields.get("speed_slider_mask", 0) & 1:
                f = float(fields.get("speed_slider_fraction", self.slider))
                if math.isfinite(f):
                    self.slider = min(max(f, 0.0), 1.0)  # the controller's slider range
                else:
                    _LOG.info("speed_slider_fraction %r refused (not a number): the slider stays at %g", f, self.slider)
            for mask, value, attr in (
                ("standard_digital_output_mask", "standard_digital_output", "digital_out"),
                ("configurable_digital_output_mask", "configurable_digital_output", "configurable_out"),
                ("tool_digital_output_mask", "tool_digital_output", "tool_out"),
            ):
                m = int(fields.get(mask, 0))
                if m:
                    old = getattr(self, attr)
                    setattr(self, attr, (old & ~m) | (int(fields.get(value, 0)) & m))
            am = int(fields.get("standard_analog_output_mask", 0))
            for i in range(2):
                if am & (1 << i):
                    v = float(fields.get(f"standard_analog_output_{i}", 0.0))
                    if 0.0 <= v <= 1.0:  # a fraction of the output's range (NaN fails too)
                        self.analog_out[i] = v
                    else:
                        _LOG.info("standard_analog_output_%d = %r refused: a fraction 0..1 of the range", i, v)
