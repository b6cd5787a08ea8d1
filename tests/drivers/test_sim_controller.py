"""The simulated UR controller driven by ur_rtde's own clients (control, receive, io, dashboard)."""

import math
import socket
import time

import numpy as np
import pytest

rtde_control = pytest.importorskip("rtde_control", reason="ur_rtde is installed by .ci/run (extra 'ur')")
import dashboard_client  # noqa: E402
import rtde_io  # noqa: E402
import rtde_receive  # noqa: E402
from published import reference_fk  # noqa: E402

from drivers.sim.simulator import HOME, SimulatorProcess, free_loopback_host  # noqa: E402
from drivers.ur import URDriver  # noqa: E402
from frames.rotations import pose_error, pose_to_matrix  # noqa: E402
from kinematics import trajectory as tr  # noqa: E402
from kinematics import ur  # noqa: E402

# The simulated controller's 500 Hz clock needs each step's kinematics well inside 2 ms, which the
# numpy path does not promise: the numpy pass of CI leaves these to the compiled pass.
pytestmark = pytest.mark.realtime

PERIOD = 1 / 500  # a UR5e controller step


def wait_for(cond, timeout=5.0, what="condition"):
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"{what} not met within {timeout} s")
        time.sleep(0.002)


class Arm:
    """The four ur_rtde clients on one simulator."""

    def __init__(self, host):
        self.host = host
        self.c = rtde_control.RTDEControlInterface(host)
        self.r = rtde_receive.RTDEReceiveInterface(host)
        self.io = rtde_io.RTDEIOInterface(host)
        self.db = dashboard_client.DashboardClient(host)
        self.db.connect()

    def close(self):
        for x in (self.c, self.r, self.io, self.db):
            x.disconnect()

    def q(self):
        return np.array(self.r.getActualQ())

    def home(self):
        # After an unlock or a new program the control client's own view of the safety bits may be a
        # few packages behind (it then refuses at once): retry while the controller says all is well.
        for _ in range(5):
            if self.c.moveJ(HOME.tolist(), 3.0, 3.0):
                break
            assert self.db.safetystatus() == "Safetystatus: NORMAL" and self.db.running()
            time.sleep(0.1)
        else:
            raise AssertionError("moveJ home refused five times")
        self.settle(HOME)

    def unlock(self):
        """The one recovery from every protective stop: the program stopped with the arm (the
        dashboard says so); unlock (refused for 5 s of controller time, 0.5 s at time scale 10),
        then upload the script again."""
        assert self.db.programState().startswith("STOPPED") and not self.db.running()
        assert not self.c.isProgramRunning()
        time.sleep(0.6)
        self.db.unlockProtectiveStop()
        wait_for(lambda: not self.r.isProtectiveStopped(), what="unlocked")
        assert self.c.reuploadScript()
        wait_for(lambda: self.c.isProgramRunning() and self.r.getRuntimeState() == 2, what="program running")
        assert self.db.programState().startswith("PLAYING") and self.db.running()

    def wait_controller(self, seconds):
        """Wait for ``seconds`` of controller time (its timestamps), whatever the machine's pace."""
        t0 = self.r.getTimestamp()
        wait_for(lambda: self.r.getTimestamp() > t0 + seconds, what=f"{seconds} s of controller time")

    def settle(self, q, tol=1e-6):
        """Wait for the receive client to see the arm at ``q`` (its view is a few packages behind)."""
        wait_for(lambda: np.abs(self.q() - q).max() <= tol, what=f"the arm at {np.round(q, 4).tolist()}")


@pytest.fixture(scope="module")
def realtime():
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host):
        arm = Arm(host)
        yield arm
        arm.close()


@pytest.fixture(scope="module")
def fast():
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, time_scale=10.0):
        arm = Arm(host)
        yield arm
        arm.close()


def _record(arm, tmp_path, variables, action):
    path = str(tmp_path / "rec.csv")
    assert arm.r.startFileRecording(path, variables)
    time.sleep(0.05)
    action()
    time.sleep(0.05)
    arm.r.stopFileRecording()
    return np.genfromtxt(path, delimiter=",", names=True)


def _columns(rec, name, n=6):
    return np.column_stack([rec[f"{name}_{i}"] for i in range(n)])


@pytest.mark.slow
def test_movej_follows_the_synchronised_trapezoid(realtime, tmp_path):
    arm = realtime
    arm.home()
    q0 = arm.q()
    q1 = q0 + np.array([0.6, -0.3, 0.2, 0.0, 0.1, -0.4])
    v, a = 1.05, 1.4
    t0 = time.monotonic()
    rec = _record(arm, tmp_path, ["timestamp", "actual_q"], lambda: arm.c.moveJ(q1.tolist(), v, a))
    wall = time.monotonic() - t0 - 0.1
    arm.settle(q1)
    # by hand: the base joint has the longest way, 0.6 rad: v²/a = 0.7875 > 0.6, a triangle
    ta = math.sqrt(0.6 / a)
    duration = 2 * ta
    t, q = rec["timestamp"], _columns(rec, "actual_q")
    # The recording keeps 6 decimals (and may pair a timestamp with the next package's q): the start
    # from s = a·t²/2 and the end from d − s = a·(T − t)²/2 over the first and last tenth of the way.
    s0 = np.abs(q[:, 0] - q0[0])
    acc, dec = (s0 > 1e-3) & (s0 < 0.06), (0.6 - s0 > 1e-3) & (0.6 - s0 < 0.06)
    t_start = float(np.median(t[acc] - np.sqrt(2 * s0[acc] / a)))
    t_end = float(np.median(t[dec] + np.sqrt(2 * (0.6 - s0[dec]) / a)))
    assert abs((t_end - t_start) - duration) <= 2 * PERIOD
    np.testing.assert_allclose(q[-1], q1, atol=1e-6)
    moving = np.flatnonzero(t >= t_start)
    s, _, _ = tr.trapezoid_at(t[moving] - t_start, 0.6, v, a)  # every sample on the closed form
    off = np.abs(q[moving] - (q0 + s[:, None] / 0.6 * (q1 - q0))).max(axis=1)
    assert np.median(off) < 2e-6 and np.mean(off < 3e-6) > 0.95  # on the closed form, but for torn rows
    assert abs(wall - duration) < 0.5  # the call returns when the arm has arrived


@pytest.mark.slow
def test_movel_tcp_stays_on_the_line(realtime, tmp_path):
    arm = realtime
    arm.home()
    p0 = np.array(arm.r.getActualTCPPose())
    p1 = p0.copy()
    p1[2] -= 0.1
    rec = _record(arm, tmp_path, ["timestamp", "actual_TCP_pose"], lambda: arm.c.moveL(p1.tolist(), 0.25, 1.2))
    P = _columns(rec, "actual_TCP_pose")[:, :3]
    u = (p1[:3] - p0[:3]) / np.linalg.norm(p1[:3] - p0[:3])
    d = P - p0[:3]
    off = d - (d @ u)[:, None] * u
    assert np.linalg.norm(off, axis=1).max() < 1e-6
    wait_for(lambda: pose_error(pose_to_matrix(arm.r.getActualTCPPose()), pose_to_matrix(p1))[0] < 1e-9)
    dp, dr = pose_error(pose_to_matrix(arm.r.getActualTCPPose()), pose_to_matrix(p1))
    assert dp < 1e-9 and dr < 1e-9


@pytest.mark.slow
def test_async_move_progress_and_stopj_stops_early(fast):
    arm = fast
    arm.home()
    q1 = HOME + np.array([1.5, 0, 0, 0, 0, 0])
    assert arm.c.moveJ(q1.tolist(), 0.5, 0.5, True)  # d/v + v/a = 4 s of controller time
    wait_for(lambda: arm.c.getAsyncOperationProgressEx().isAsyncOperationRunning(), what="async running")
    arm.wait_controller(1.0)  # accelerating all the while: 0.25 rad so far
    arm.c.stopJ(2.0)
    wait_for(lambda: arm.c.isSteady(), what="steady")
    q = arm.q()
    assert 0.05 < q[0] - HOME[0] < 1.4  # stopped on the way
    assert not arm.c.getAsyncOperationProgressEx().isAsyncOperationRunning()


@pytest.mark.slow
def test_path_with_blends_does_not_stop_at_the_waypoints(fast, tmp_path):
    arm = fast
    arm.home()
    a = HOME + [0.4, 0, 0, 0, 0, 0]
    b = a + [0, -0.3, 0.3, 0, 0, 0]
    path = [list(a) + [1.0, 1.4, 0.05], list(b) + [1.0, 1.4, 0.05], list(HOME) + [1.0, 1.4, 0.0]]
    rec = _record(arm, tmp_path, ["timestamp", "actual_qd"], lambda: arm.c.moveJ(path))
    arm.settle(HOME)
    t, speed = rec["timestamp"], np.abs(_columns(rec, "actual_qd")).max(axis=1)
    # the runs of motion (the first rows may still show the end of the move before)
    edges = np.flatnonzero(np.diff(np.r_[0, (speed > 1e-3).astype(int), 0]))
    starts, ends = edges[::2], edges[1::2] - 1
    last = t[ends[-1]] - t[starts[-1]]
    # stop-and-go, by hand: three synchronised triangles of 0.4, 0.3 and 0.4 rad at a = 1.4 (v = 1 is
    # never reached): 2·√(d/a) each
    stop_and_go = sum(2 * math.sqrt(d / 1.4) for d in (0.4, 0.3, 0.4))
    assert 0.7 * stop_and_go < last < stop_and_go  # one motion through all three, shorter for the blends


def test_ik_and_fk_agree_with_framekin(fast):
    arm = fast
    model = ur.model("ur5e")
    q = np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.6])
    arm.c.poseTrans([0.0] * 6, [0.0] * 6)  # zero TCP in registers 6–11 (see URDriver.robot_fk)
    pose = np.array(arm.c.getForwardKinematics(q.tolist(), [0.0] * 6))
    dp, dr = pose_error(pose_to_matrix(pose), reference_fk("ur5e", q))  # against UR's table by hand
    assert dp < 1e-9 and dr < 1e-9
    q_back = np.array(arm.c.getInverseKinematics(pose.tolist(), (q + 0.05).tolist()))
    np.testing.assert_allclose(q_back, q, atol=1e-9)  # the branch next to qnear, as UR picks it
    q_all = ur.ik(model, pose_to_matrix(pose))
    assert np.abs(q_all.q[q_all.valid] - np.mod(q_back + np.pi, 2 * np.pi) + np.pi).max(axis=1).min() < 1e-9


@pytest.mark.slow
def test_out_of_reach_is_a_protective_stop_that_unlock_clears(fast):
    arm = fast
    arm.home()
    far = np.array(arm.r.getActualTCPPose())
    far[0] += 2.0
    assert arm.c.moveL(far.tolist(), 0.25, 1.2) is False
    assert arm.db.safetystatus() == "Safetystatus: PROTECTIVE_STOP"
    wait_for(arm.r.isProtectiveStopped, what="protective stop in the RTDE state")
    with pytest.raises(RuntimeError, match="5s after occurrence"):
        arm.db.unlockProtectiveStop()  # too soon: a real arm refuses for 5 s
    arm.unlock()  # 6 s of controller time later
    assert arm.db.safetystatus() == "Safetystatus: NORMAL"
    arm.home()  # moves again


@pytest.mark.slow
def test_floor_plane_stops_a_move_through_it(fast):
    arm = fast
    arm.home()
    p = np.array(arm.r.getActualTCPPose())
    p[2] = -0.05  # 5 cm below the base plane
    assert arm.c.moveL(p.tolist(), 0.5, 1.2) is False
    wait_for(arm.r.isProtectiveStopped, what="protective stop in the RTDE state")
    time.sleep(0.05)  # the receive client's view catches up with the stop
    assert 0.0 <= arm.r.getActualTCPPose()[2] < 2e-3  # stopped at the plane, not through it
    arm.unlock()
    arm.home()


def _span_10_to_90(rec, joint: int) -> float:
    """Controller seconds between the recorded joint passing 10% and 90% of its way, each crossing
    interpolated between samples (ur_rtde's recording samples the stream unevenly)."""
    t, q = rec["timestamp"], _columns(rec, "actual_q")[:, joint]
    s = np.abs(q - q[0]) / abs(q[-1] - q[0])  # 0 -> 1 along the way (monotonic for a trapezoid)
    return float(np.interp(0.9, s, t) - np.interp(0.1, s, t))


@pytest.mark.slow
def test_speed_slider_digital_and_analog_outputs(fast, tmp_path):
    arm = fast
    arm.home()
    assert arm.io.setSpeedSlider(0.5)
    wait_for(lambda: arm.r.getTargetSpeedFraction() == 0.5, what="slider")
    q1 = HOME + [0.0, 0.0, 0.0, 0.0, 0.0, 0.8]
    slow = _span_10_to_90(
        _record(arm, tmp_path, ["timestamp", "actual_q"], lambda: arm.c.moveJ(q1.tolist(), 1.05, 1.4)), 5
    )
    assert arm.io.setSpeedSlider(1.0)
    wait_for(lambda: arm.r.getTargetSpeedFraction() == 1.0, what="slider")
    full = _span_10_to_90(
        _record(arm, tmp_path, ["timestamp", "actual_q"], lambda: arm.c.moveJ(HOME.tolist(), 1.05, 1.4)), 5
    )
    # by hand: 0.8 rad at a = 1.4, v = 1.05 is a trapezoid of 0.8/1.05 + 1.05/1.4 = 1.512 s; 10% of
    # the way is passed at sqrt(2·0.08/1.4) = 0.338 s, 90% as long before the end: 0.836 s apart.
    # Half the slider halves the path's clock: twice that (the exact timing is tested without
    # sockets in test_sim_parts; ur_rtde's recording here samples the stream unevenly, up to 0.5 s
    # of controller time apart on a busy machine, which shifts the interpolated crossings).
    assert 0.75 < full < 1.1
    assert 1.6 < slow / full < 2.4
    assert arm.io.setStandardDigitalOut(2, True)
    wait_for(lambda: arm.r.getDigitalOutState(2), what="digital out 2")
    assert arm.io.setAnalogOutputVoltage(0, 0.3)
    wait_for(lambda: abs(arm.r.getStandardAnalogOutput0() - 0.3) < 1e-12, what="analog out")


def test_speedj_accelerates_as_asked_and_speedstop_stops(fast, tmp_path):
    arm = fast
    arm.home()

    def go():
        arm.c.speedJ([0.2, 0, 0, 0, 0, 0], 0.5, 0.002)
        arm.wait_controller(1.0)
        arm.c.speedStop(1.0)

    rec = _record(arm, tmp_path, ["timestamp", "actual_qd"], go)
    qd = rec["actual_qd_0"]
    assert qd.max() == pytest.approx(0.2, abs=1e-12)
    t = rec["timestamp"]
    top = t[qd >= 0.2 - 1e-12]
    # 0.4 s at a = 0.5 to reach 0.2 rad/s (the ramp itself is held to a·dt per step in test_sim_parts)
    assert top.min() - t[np.flatnonzero(qd > 0)[0]] == pytest.approx(0.4, abs=0.1)  # packages 20 ms apart here
    assert qd[-1] == 0.0  # speedStop brought it to rest
    wait_for(lambda: arm.c.isSteady(), what="steady")


def test_servoj_tracks_streamed_targets(fast):
    arm = fast
    arm.home()
    target = HOME + [0.05, 0, 0, 0, 0, 0]
    for _ in range(20):
        arm.c.servoJ(target.tolist(), 0.5, 0.5, 0.002, 0.1, 300)
        time.sleep(0.01)
    arm.c.servoStop(10.0)
    assert np.abs(arm.q() - target).max() < 1e-3


@pytest.mark.slow
def test_speedl_servol_stopl_and_a_triggered_protective_stop(fast):
    arm = fast
    arm.home()
    p0 = np.array(arm.r.getActualTCPPose())
    arm.c.speedL([0.0, 0.0, -0.05, 0.0, 0.0, 0.0], 0.5, 0.002)  # the TCP down at 5 cm/s
    wait_for(lambda: abs(arm.r.getActualTCPSpeed()[2] + 0.05) < 1e-5, what="tool speed")
    v = np.array(arm.r.getActualTCPSpeed())  # J·q̇ of the streamed joint speeds
    assert np.abs(v[[0, 1, 3, 4, 5]]).max() < 1e-5  # straight down, no rotation
    arm.wait_controller(0.3)  # 0.3 s at full speed: 1.5 cm more
    arm.c.stopL(0.5)
    wait_for(arm.c.isSteady, what="steady")
    p1 = np.array(arm.r.getActualTCPPose())
    assert np.abs(p1[:2] - p0[:2]).max() < 1e-9 and p1[2] < p0[2] - 0.01  # moved down, on the line
    target = p1.copy()
    target[0] += 0.01

    def error():
        return np.abs(np.array(arm.r.getActualTCPPose())[:3] - target[:3]).max()

    # Stream until the tool is there (e^(-10 s⁻¹ · t) of 1 cm is left after t s of controller
    # time), not for a fixed time: under load the first command can take effect late.
    end = time.monotonic() + 10
    while error() > 2e-5 and time.monotonic() < end:
        arm.c.servoL(target.tolist(), 0.5, 0.5, 0.002, 0.1, 300)
        time.sleep(0.01)
    arm.c.servoStop(10.0)
    wait_for(arm.c.isSteady, what="steady")
    assert error() < 1e-4
    arm.c.triggerProtectiveStop()
    wait_for(arm.r.isProtectiveStopped, what="the triggered stop")
    assert arm.db.safetystatus() == "Safetystatus: PROTECTIVE_STOP"
    arm.unlock()
    arm.home()


def test_tcp_offset_payload_and_safety_limit_queries(fast):
    arm = fast
    arm.home()
    tcp = [0.0, 0.0, 0.12, 0.0, 0.0, 0.0]
    assert arm.c.setTcp(tcp)
    np.testing.assert_allclose(arm.c.getTCPOffset(), tcp, atol=1e-15)
    expect = ur.model("ur5e", tcp_offset=tcp).fk(arm.q())
    wait_for(lambda: pose_error(pose_to_matrix(arm.r.getActualTCPPose()), expect)[0] < 1e-9, what="TCP moved")
    assert arm.c.setTcp([0.0] * 6)
    assert arm.c.setPayload(1.5, [0, 0, 0.05])
    wait_for(lambda: arm.r.getPayload() == 1.5, what="payload")
    assert arm.c.isJointsWithinSafetyLimits(HOME.tolist())
    assert not arm.c.isJointsWithinSafetyLimits([7.0, 0, 0, 0, 0, 0])  # beyond ±2π
    assert arm.c.isPoseWithinSafetyLimits(arm.r.getActualTCPPose())
    assert not arm.c.isPoseWithinSafetyLimits([2.0, 0, 0.3, 0, 3.14, 0])  # out of reach
    # fire-and-forget in ur_rtde 1.6: a call reads what an earlier one wrote
    wait_for(lambda: arm.c.getJointTorques() == [0.0] * 6, what="zero torques")


def test_dashboard_replies_and_power_states(fast):
    arm = fast
    db = arm.db
    assert db.polyscopeVersion().startswith("5.") and db.isInRemoteControl()
    assert db.robotmode() == "Robotmode: RUNNING" and db.running()
    assert db.programState().startswith("PLAYING") and db.getRobotModel() == "UR5"
    assert db.getSerialNumber().isdigit()
    with socket.create_connection((arm.host, 29999), timeout=5) as s:
        f = s.makefile("rw")
        assert f.readline().startswith("Connected: Universal Robots Dashboard Server")
        f.write("fly to the moon\n")
        f.flush()
        assert f.readline().strip() == "could not understand: 'fly to the moon'"
    db.powerOff()
    wait_for(lambda: arm.r.getRobotMode() == 3, what="power off")
    assert not db.running()  # power off stops the program
    assert arm.c.moveJ(HOME.tolist(), 1.0, 1.0) is False  # and nothing moves
    db.powerOn()
    assert db.robotmode() == "Robotmode: IDLE"  # brakes still engaged
    db.brakeRelease()
    assert db.robotmode() == "Robotmode: RUNNING"
    assert arm.c.reuploadScript()  # returns before the program runs: wait for the RTDE state to say so
    wait_for(lambda: arm.c.isProgramRunning() and arm.r.getRuntimeState() == 2, what="program running")
    arm.home()


@pytest.mark.slow
def test_calibrated_controller_differs_from_the_nominal_model(tmp_path):
    path = tmp_path / "calibration.conf"
    path.write_text(
        "[mounting]\n"
        "delta_theta = [ 1.2e-05, -0.00031, 0.00042, -0.00011, 2.1e-05, 0.0 ]\n"
        "delta_a = [ 0.00012, 0.0009, 0.0011, 1.1e-05, -4.2e-05, 0.0 ]\n"
        "delta_d = [ 0.00021, 23.4561, -23.4533, -0.0027, 0.00013, 0.0 ]\n"
        "delta_alpha = [ -0.0002, 0.00015, -0.0003, 0.0001, 2.2e-05, 0.0 ]\n"
    )
    host = free_loopback_host()
    tcp = [0, 0, 0.05, 0, 0, 0]
    q = np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.6])
    sim = SimulatorProcess(model="ur5e", host=host, time_scale=10.0, calibration=str(path))
    with sim, URDriver(host, "ur5e", tcp_offset=tcp) as d:  # the driver's controller FK, in its worker
        pose = pose_to_matrix(d.robot_fk(q))
    dp, _ = pose_error(pose, ur.model("ur5e", tcp_offset=tcp).fk(q))
    assert 1e-4 < dp < 0.02  # millimetres off the nominal table, as a real arm
    dp, dr = pose_error(pose, ur.model("ur5e", tcp_offset=tcp, calibration=path).fk(q))
    assert dp < 1e-9 and dr < 1e-9


@pytest.mark.slow
def test_queries_ur_rtde_does_not_wait_for_answer_from_the_second_call(fast):
    # ur_rtde 1.6 sends these and reads the registers at once (its script signals ready, not done):
    # the first call shows what was there before, as on a real controller; the next one the truth.
    arm = fast
    arm.home()
    q = arm.q()
    checks = [
        (arm.c.getStepTime, lambda v: v == PERIOD),
        (lambda: arm.c.getActualJointPositionsHistory(0), lambda v: np.abs(np.array(v) - q).max() < 1e-12),
        (
            arm.c.getActualToolFlangePose,
            lambda v: pose_error(pose_to_matrix(v), reference_fk("ur5e", q))[0] < 1e-9,
        ),
        (arm.c.getJointTorques, lambda v: v == [0.0] * 6),  # documented: no dynamics model
    ]
    for call, ok in checks:
        call()
        wait_for(lambda call=call, ok=ok: ok(call()), what=f"{call} answering")
