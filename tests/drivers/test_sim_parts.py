"""The simulated controller's parts without sockets: motions against closed forms, the controller's
safety and I/O, the dashboard's replies, the control script's register protocol and path parsing."""

import math

import numpy as np
import pytest

from drivers.sim.controller import IDLE, NORMAL, POWER_OFF, PROTECTIVE_STOP, RUNNING, Controller
from drivers.sim.dashboard import dashboard_reply
from drivers.sim.motion import MAX_JOINT_SPEED, Decelerate, JointSpeed, Servo
from drivers.sim.urscript import ControlScript, _fit_blend, parse_path
from kinematics import trajectory as tr
from kinematics import ur

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
DT = 1 / 500
SCRIPT = "def rtde_control():\n  read_input_integer_reg\n  signal_done_with_cmd\n  # inject move path\n{}  end\nend\n"


def controller(**kw):
    return Controller(ur.model("ur5e"), DT, HOME, **kw)


def run(motion, q, qd, n, fraction=1.0):
    out = []
    for _ in range(n):
        q, qd, done = motion.step(q, qd, DT, fraction)
        out.append((q, qd, done))
    return out


def test_decelerate_stops_in_v_over_a_after_v2_over_2a():
    qd0 = np.array([0.5, -0.25, 0, 0, 0, 0])
    steps = run(Decelerate(HOME, qd0, 2.0), HOME, qd0, 200)
    n_done = next(i for i, s in enumerate(steps) if s[2])
    assert (n_done + 1) * DT == pytest.approx(0.5 / 2.0, abs=DT)  # t = v/a for the leading joint
    np.testing.assert_allclose(steps[-1][0] - HOME, qd0 * 0.25 / 2, atol=1e-12)  # d = v·t/2, all joints
    assert np.all(steps[-1][1] == 0)


def test_joint_speed_ramps_at_a_and_holds():
    m = JointSpeed(np.array([0.3, 0.0, 0.0, 0.0, 0.0, -0.15]), 0.6)
    steps = run(m, HOME, np.zeros(6), 600)
    qd = np.array([s[1] for s in steps])
    assert qd[0, 0] == pytest.approx(0.6 * DT)  # a·dt per step, the leading joint
    assert np.argmax(qd[:, 0] >= 0.3) == pytest.approx(0.3 / 0.6 / DT - 1, abs=1)  # reaches v at v/a
    np.testing.assert_allclose(qd[-1], [0.3, 0, 0, 0, 0, -0.15])  # synchronised: the ratio kept
    half = run(JointSpeed(np.array([0.3, 0, 0, 0, 0, 0]), 0.6), HOME, np.zeros(6), 600, 0.5)
    assert half[-1][1][0] == pytest.approx(0.15)  # half the slider: half the speed


def test_servo_is_a_first_order_lag_capped_at_the_joint_speed():
    target = HOME + [0.01, 0, 0, 0, 0, 0]
    steps = run(Servo(target, lookahead=0.1, gain=300), HOME, np.zeros(6), 50)
    q = np.array([s[0][0] for s in steps])
    k = 1 / 0.1  # min(gain, 1/lookahead)
    np.testing.assert_allclose(q - HOME[0], 0.01 * (1 - (1 - k * DT) ** np.arange(1, 51)), rtol=1e-12)
    far = run(Servo(HOME + [2.0, 0, 0, 0, 0, 0], 0.03, 2000), HOME, np.zeros(6), 1)
    assert far[0][1][0] == pytest.approx(MAX_JOINT_SPEED)


@pytest.mark.slow
def test_playback_at_the_slider_fraction_takes_longer():
    from drivers.sim.motion import Playback

    traj = tr.move_j(HOME, HOME + [0.5, 0, 0, 0, 0, 0], rate=500)
    full = run(Playback(traj), HOME, np.zeros(6), 2000)
    half = run(Playback(traj), HOME, np.zeros(6), 2000, 0.5)
    n_full = next(i for i, s in enumerate(full) if s[2])
    n_half = next(i for i, s in enumerate(half) if s[2])
    assert n_half == pytest.approx(2 * n_full, abs=2)
    np.testing.assert_allclose(half[-1][0], full[-1][0])  # the same path, later


def test_floor_and_joint_limits_stop_before_the_step():
    c = controller(floor=0.45)  # home's TCP is at z = 0.4879
    c.start(JointSpeed(np.array([0, 0.5, 0, 0, 0, 0]), 5.0))  # the shoulder lowers the arm
    for _ in range(500):
        c.step()
    assert c.safety_mode == PROTECTIVE_STOP and c.motion is None
    assert c.tcp[2, 3] >= 0.45  # stopped above the plane
    assert dashboard_reply(c, "safetystatus")[0] == "Safetystatus: PROTECTIVE_STOP"
    c2 = controller(floor=None)
    c2.q = np.array([6.28, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    c2.start(JointSpeed(np.array([0.5, 0, 0, 0, 0, 0]), 5.0))
    for _ in range(100):
        c2.step()
    assert c2.safety_mode == PROTECTIVE_STOP and c2.q[0] <= ur.LIMIT


def test_unlock_waits_five_controller_seconds():
    c = controller()
    c.protective_stop("test")
    assert "5s after occurrence" in c.unlock_protective_stop()
    for _ in range(int(5.0 / DT) + 1):
        c.step()
    assert c.unlock_protective_stop() == "Protective stop releasing" and c.safety_mode == NORMAL


def test_dashboard_power_sequence_and_unknown_commands():
    c = controller(powered=False)
    assert dashboard_reply(c, "robotmode") == ("Robotmode: POWER_OFF", False)
    assert dashboard_reply(c, "brake release")[0] == "Brake releasing" and c.robot_mode == POWER_OFF
    assert dashboard_reply(c, "power on") == ("Powering on", False) and c.robot_mode == IDLE
    assert dashboard_reply(c, "brake release")[0] == "Brake releasing" and c.robot_mode == RUNNING
    assert dashboard_reply(c, "running") == ("Program running: false", False)
    assert dashboard_reply(c, "PolyscopeVersion")[0].startswith("URSoftware 5.")
    assert dashboard_reply(c, "get robot model")[0] == "UR5"
    assert dashboard_reply(c, "jump") == ("could not understand: 'jump'", False)
    assert dashboard_reply(c, "quit") == ("Disconnected", True)


def test_inputs_apply_masks_and_the_slider_range():
    c = controller()
    c.apply_inputs({"standard_digital_output_mask": 0b101, "standard_digital_output": 0b111})
    assert c.digital_out == 0b101  # only the masked bits change
    c.apply_inputs({"standard_digital_output_mask": 0b001, "standard_digital_output": 0})
    assert c.digital_out == 0b100
    c.apply_inputs({"speed_slider_mask": 1, "speed_slider_fraction": 1.7})
    assert c.slider == 1.0  # the controller's range
    c.apply_inputs({"speed_slider_mask": 0, "speed_slider_fraction": 0.2})
    assert c.slider == 1.0  # without the mask bit nothing changes
    c.apply_inputs({"input_int_register_3": 7, "input_double_register_5": 0.5, "input_bit_register_70": True})
    assert c.register("input_int_register_3") == 7 and c.register("input_double_register_5") == 0.5
    assert c.register("input_bit_register_70") is True and c.register("actual_q") is None


def _script(c, path=""):
    s = ControlScript(c, SCRIPT.format(path))
    c.script, c.program_running = s, True
    return s


def _command(c, cmd, doubles=(), ints=()):
    c.in_int[0] = cmd
    for i, v in enumerate(ints, start=1):
        c.in_int[i] = v
    for i, v in enumerate(doubles):
        c.in_double[i] = v
    c.step()


def test_register_protocol_ready_done_clear():
    c = controller()
    _script(c)
    c.step()
    assert c.out_int[0] == 1  # ready
    q = HOME + [0.2, 0, 0, 0, 0, 0]
    _command(c, 1, list(q) + [1.05, 1.4], [0])  # movej, synchronous
    assert c.out_int[0] == 1 and c.motion is not None  # busy: not done yet
    n = 0
    while c.out_int[0] != 2:
        c.step()
        n += 1
    assert n * DT == pytest.approx(2 * math.sqrt(0.2 / 1.4), abs=2 * DT)  # the triangle's duration
    np.testing.assert_allclose(c.q, q, atol=1e-12)
    _command(c, 0)  # the client clears: ready again
    assert c.out_int[0] == 1
    _command(c, 46, [2.0, 0.0, 0.3, 0.0, 3.14, 0.0])  # an IK that fails stops the program, as UR's does
    assert not c.program_running


def test_path_parsing_and_blends_within_the_acceleration():
    text = SCRIPT.format(
        "\tsignal_async_progress(0)\n\tmovej([0.1,-1.5,1.5,-1.5,-1.5,0],a=1.4,v=1.05,r=0.02)\n"
        "\tsignal_async_progress(1)\n\tmovel(p[0.3,-0.2,0.4,0,3.14,0],a=1.2,v=0.25,r=0)\n"
    )
    path = parse_path(text)
    assert [(k, p) for k, p, *_ in path] == [("movej", False), ("movel", True)]
    np.testing.assert_array_equal(path[1][2], [0.3, -0.2, 0.4, 0, 3.14, 0])
    assert path[0][3:] == (1.4, 1.05, 0.02)
    W = np.array([[0.0], [1.0], [0.0]])  # there and back: the corner reverses the speed
    b = _fit_blend(W, 1.0, 2.0, 0.01, lambda d: np.abs(d).max(axis=-1))
    p = tr.path_j(W, 1.0, 2.0, blend=b, rate=2000)
    assert np.abs(p.qdd).max() == pytest.approx(2.0, rel=1e-6)  # exactly the acceleration, no more


@pytest.mark.slow
def test_the_simulated_moves_compile_nothing_at_run_time():
    # The compiled core is built when the package is installed: the warm-up and a simulated move
    # load no JIT (numba compiled kernels for seconds while holding Python's lock, and ur_rtde's
    # clients dropped and reconnected in a loop). A fresh process, so that nothing here counts.
    import subprocess
    import sys

    code = """
import sys
import numpy as np
from drivers.sim.controller import Controller
from drivers.sim.motion import Playback
from drivers.sim.startup import warm_up_kernels
from kinematics import ur
from kinematics import trajectory as tr

robot = ur.model("ur5e")
took = warm_up_kernels(robot)
home = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
down = robot.fk(home); down[2, 3] -= 0.1
c = Controller(robot, 1 / 500, home)
c.start(Playback(tr.move_l(robot, home, down, 0.25, 1.2)))
for _ in range(50):
    c.step()
print(sorted(m for m in ("numba", "llvmlite") if m in sys.modules), took)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    jits, took = out.stdout.rsplit(maxsplit=1)
    assert jits == "[]", out.stdout + out.stderr
    assert float(took) < 5.0, took  # imports and first calls only (numba's cold compile took 9-20 s)


@pytest.mark.slow
def test_loopback_addresses_are_reserved_across_processes():
    """Two processes (two test runs on one machine) asking at once never get the same address: each
    holds a lock on its address until it ends."""
    import subprocess
    import sys

    from drivers.sim.startup import free_loopback_host

    mine = free_loopback_host()
    code = "from drivers.sim.startup import free_loopback_host as f; print(f(), f())"
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout.split()
    assert len(other) == 2 and mine not in other and other[0] != other[1]


def test_integer_register_writes_out_of_range_are_refused(caplog):
    import logging
    import struct

    from drivers.sim.controller import Controller
    from drivers.sim.ports import run_program
    from kinematics import ur

    caplog.set_level(logging.INFO, logger="framekin.sim")
    c = Controller(ur.model("ur5e"), 0.002, [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    text = "\n".join(
        [
            "write_output_integer_register(0, 2147483648)",
            "write_output_integer_register(99, 1)",
            "write_output_integer_register(1, -7)",
        ]
    )
    run_program(c, "p", text, "peer")
    assert c.out_int[0] == 0 and c.out_int[1] == -7  # the 32-bit one is done, the others refused
    assert "2147483648) refused" in caplog.text and "(99, 1) refused" in caplog.text
    struct.pack("<" + "i" * len(c.out_int), *c.out_int)  # every register still packs as RTDE's int32


def test_a_command_reading_registers_an_earlier_command_left_says_so_once(caplog):
    import logging

    caplog.set_level(logging.INFO, logger="framekin.sim")
    c = controller()
    _script(c)
    tcp = [0.0, 0.0, 0.15, 0.0, 0.0, 0.0]

    def package(cmd, doubles):  # what ur_rtde's recipes send: the command and its values, one package
        fields = {"input_int_register_0": cmd}
        fields.update({f"input_double_register_{i}": v for i, v in enumerate(doubles)})
        c.apply_inputs(fields)
        c.step()
        c.apply_inputs({"input_int_register_0": 0})
        c.step()

    package(39, [0.0] * 6 + tcp)  # poseTrans(0, tcp): twelve values, as URDriver.robot_fk sends it
    package(44, HOME.tolist() + tcp)  # fk(q, tcp) with all twelve written: no note
    assert not [r for r in caplog.records if "earlier command left" in r.getMessage()]
    package(44, HOME.tolist())  # ur_rtde 1.6: the six-value recipe; 6-11 are poseTrans's
    package(44, HOME.tolist())
    notes = [r.getMessage() for r in caplog.records if "earlier command left" in r.getMessage()]
    assert len(notes) == 1 and "registers 6-11" in notes[0] and str([0.0, 0.0, 0.15, 0.0, 0.0, 0.0]) in notes[0]
    # and the answer is FK with that TCP (what the real script computes): checked by the DH product
    want = ur.model("ur5e", tcp_offset=tcp).fk(HOME)
    from frames.rotations import pose_to_matrix

    np.testing.assert_allclose(pose_to_matrix(c.out_double[:6]), want, atol=1e-12)


def test_queries_answer_the_truth_in_their_registers():
    c = controller()
    _script(c)
    c.step()
    _command(c, 26)  # getStepTime
    assert c.out_double[0] == DT
    _command(c, 58)  # getActualToolFlangePose: UR's published DH product (the flange is tool0)
    from published import reference_fk

    from frames.rotations import pose_to_matrix

    np.testing.assert_allclose(pose_to_matrix(c.out_double[:6]), reference_fk("ur5e", c.q), atol=1e-12)
    _command(c, 27, ints=[0])  # getActualJointPositionsHistory(0): the joints of the last step
    np.testing.assert_allclose(c.out_double[:6], c.q, atol=0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e308, -1e308])
def test_every_command_with_any_bad_register_fails_cleanly_and_the_clock_goes_on(bad, caplog):
    # Each entry point of the control script: every command number it answers, every input double
    # register set to the bad value. No exception leaves a step; the program stops (a runtime
    # error, logged with the command and the register) or the command never reads a double.
    import logging

    from drivers.sim.urscript import _COMMANDS

    caplog.set_level(logging.INFO, logger="framekin.sim")
    for cmd in sorted(_COMMANDS):
        c = controller()
        _script(c)
        c.step()
        caplog.clear()
        c.in_double[:] = [bad] * 48
        c.in_int[1] = 1
        t0 = c.t
        _command(c, cmd)
        for _ in range(5):
            c.step()
        assert c.t > t0 + 5 * DT * 0.99
        assert np.all(np.isfinite(c.q)) and np.all(np.isfinite(c.out_double)), cmd
        if (c.program_running and c.safety_mode == NORMAL) or cmd == 255:
            continue  # a command that reads no double (zero, watchdog kick ...), or stopScript itself
        text = caplog.text
        assert (
            f"command {cmd} (" in text
            and "input_double_register_" in text
            and repr(bad) in text
            or ("protective stop" in text)
        ), (cmd, text)


def test_rtde_inputs_out_of_range_are_refused_and_logged(caplog):
    import logging

    caplog.set_level(logging.INFO, logger="framekin.sim")
    c = controller()
    c.apply_inputs({"speed_slider_mask": 1, "speed_slider_fraction": 0.4})
    c.apply_inputs({"speed_slider_mask": 1, "speed_slider_fraction": math.nan})
    assert c.slider == 0.4 and "speed_slider_fraction nan refused" in caplog.text
    c.apply_inputs({"standard_analog_output_mask": 1, "standard_analog_output_0": math.inf})
    c.apply_inputs({"standard_analog_output_mask": 2, "standard_analog_output_1": 1.5})
    assert c.analog_out == [0.0, 0.0] and "standard_analog_output_1 = 1.5 refused" in caplog.text
    c.step()  # the clock goes on


def test_a_data_package_is_its_fields_packed_one_by_one():
    # The packer compiled per recipe against the protocol's one-field packing (rtde_protocol.field_bytes).
    from drivers import rtde_protocol as rp
    from drivers.sim.simulator import RTDESimulator

    sim = RTDESimulator("ur5e", host="127.0.0.1", port=0)
    sim.controller.out_int[12], sim.controller.out_double[13] = -7, 2.5
    recipe = ["timestamp", "actual_q", "actual_TCP_pose", "robot_mode", "joint_mode", "runtime_state"]
    recipe += ["output_int_register_12", "output_double_register_13", "actual_momentum", "output_bit_register_70"]
    recipe += ["ft_raw_wrench", "actual_digital_input_bits", "payload"]
    vals = sim._values(0.0)
    want = [b"\x01"]
    for name in recipe:
        v = vals.get(name)
        if v is None:
            v = sim.controller.register(name)
        typ = rp.OUTPUTS[name]
        if v is None:
            f = rp.TYPE_FORMATS[typ]
            v = [0] * int(f[0]) if f[0].isdigit() else (False if typ == "BOOL" else 0)
        want.append(rp.field_bytes(typ, v))
    assert sim._package(recipe, vals) == rp.pack(rp.MessageType.DATA_PACKAGE, b"".join(want))
    assert sim._package(recipe, vals) == sim._package(recipe, vals)  # the cached plan gives the same bytes
