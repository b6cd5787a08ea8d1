"""Non-finite values from an ordinary ur_rtde call: the command fails, the controller's clock goes on."""

import logging
import time

import numpy as np
import pytest

from drivers.sim.controller import Controller
from drivers.sim.simulator import SimulatorProcess
from drivers.sim.startup import free_loopback_host
from kinematics import ur

HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]


class _Boom:
    target = None

    def step(self, q, qd, period, slider):
        raise ValueError("a motion that cannot go on")


def test_a_failing_motion_or_script_never_escapes_a_step(caplog):
    caplog.set_level(logging.INFO, logger="framekin.sim")
    c = Controller(ur.model("ur5e"), 0.002, HOME)
    c.motion = _Boom()
    c.step()  # no exception
    assert c.safety_mode != 1 and c.motion is None and "cannot continue" in caplog.text

    class _Script:
        def tick(self):
            raise FloatingPointError("NaN in a register")

        def on_protective_stop(self):
            pass

    c2 = Controller(ur.model("ur5e"), 0.002, HOME)
    c2.script, c2.program_running, c2.program_name = _Script(), True, "rtde_control"
    t0 = c2.t
    c2.step()
    assert not c2.program_running and c2.t > t0 and "runtime error" in caplog.text


@pytest.mark.slow
@pytest.mark.realtime  # a simulator's clock (see test_sim_controller)
def test_nan_and_inf_from_ur_rtde_fail_the_call_and_the_clock_goes_on():
    rtde_control = pytest.importorskip("rtde_control", reason="ur_rtde is installed by .ci/run (extra 'ur')")
    rtde_receive = pytest.importorskip("rtde_receive")
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, time_scale=10.0):
        c, r = rtde_control.RTDEControlInterface(host), rtde_receive.RTDEReceiveInterface(host)
        try:
            assert c.moveJ(HOME, 3.0, 3.0)
            pose = r.getActualTCPPose()
            pose[2] = float("nan")
            t = time.monotonic()
            assert c.moveL(pose, 0.25, 1.2) is False and time.monotonic() - t < 5.0
            assert c.speedJ([float("nan")] * 6, 0.5, 0.1) is False
            assert c.setTcp([0, 0, float("inf"), 0, 0, 0]) is False
            t0 = r.getTimestamp()
            time.sleep(0.3)
            assert r.getTimestamp() > t0  # the controller's time goes on
            assert c.reuploadScript()  # a runtime error stops the program, as on a real arm
            end = time.monotonic() + 5.0
            while not c.isProgramRunning() and time.monotonic() < end:
                time.sleep(0.02)
            assert c.moveJ(HOME, 3.0, 3.0)
            np.testing.assert_allclose(r.getActualQ(), HOME, atol=1e-3)
        finally:
            c.disconnect()
            r.disconnect()
