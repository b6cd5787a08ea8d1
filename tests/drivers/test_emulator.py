"""The loopback RTDE emulator with the real ur_rtde client, end to end."""

import socket
import struct
import threading
import time

import numpy as np
import pytest

rtde_receive = pytest.importorskip("rtde_receive", reason="ur_rtde is installed by .ci/run (extra 'ur')")

from published import reference_fk  # noqa: E402

from drivers import rtde_protocol as rp  # noqa: E402
from drivers.errors import DriverConnectionError  # noqa: E402
from drivers.rtde_protocol import MessageType as MT  # noqa: E402
from drivers.sim.simulator import RTDESimulator, SimulatorProcess, free_loopback_host  # noqa: E402
from drivers.ur import RECEIVE_VARIABLES, URDriver  # noqa: E402
from frames.rotations import pose_error, pose_to_matrix  # noqa: E402

CAL = """[mounting]
delta_theta = [ 1.2e-05, -0.00031, 0.00042, -0.00011, 2.1e-05, 0.0 ]
delta_a = [ 0.00012, 0.0009, 0.0011, 1.1e-05, -4.2e-05, 0.0 ]
delta_d = [ 0.00021, 23.4561, -23.4533, -0.0027, 0.00013, 0.0 ]
delta_alpha = [ -0.0002, 0.00015, -0.0003, 0.0001, 2.2e-05, 0.0 ]
"""


@pytest.fixture(scope="module")
def sim():
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host) as sp:
        yield sp


@pytest.mark.slow
def test_real_client_reads_q_and_pose(sim):
    r = rtde_receive.RTDEReceiveInterface(sim.host, 125.0, RECEIVE_VARIABLES)
    try:
        time.sleep(0.05)
        q, pose = np.array(r.getActualQ()), np.array(r.getActualTCPPose())
        assert q.shape == (6,) and r.getRobotMode() == 7 and r.getSafetyMode() == 1
        dp, dr = pose_error(pose_to_matrix(pose), reference_fk("ur5e", q))
        assert dp < 1e-9 and dr < 1e-9
        t1 = r.getTimestamp()
        time.sleep(0.05)
        assert r.getTimestamp() > t1  # streaming
    finally:
        r.disconnect()


@pytest.mark.slow
def test_driver_against_emulator_agrees_with_fk(sim, tmp_path):
    with URDriver(sim.host, "ur5e") as d:
        c = d.compare()
        assert c.position_error < 1e-9 and c.rotation_error < 1e-9
        # and both against UR's table multiplied by hand (not the model the emulator and driver share)
        dp, dr = pose_error(pose_to_matrix(c.measured), reference_fk("ur5e", c.q))
        assert dp < 1e-9 and dr < 1e-9
        s = d.monitor(0.3, rate=50, out=tmp_path / "m.csv")
    assert s.rows >= 10 and s.position_error_max < 1e-9 and s.gaps == 0


@pytest.mark.slow
def test_calibrated_arm(tmp_path):
    path = tmp_path / "calibration.conf"
    path.write_text(CAL)
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, calibration=str(path)):
        with URDriver(host, "ur5e") as nominal:
            c = nominal.compare()
            assert 1e-4 < c.position_error < 0.02  # millimetres off, as a real arm
        with URDriver(host, "ur5e", calibration=path) as calibrated:
            c = calibrated.compare()
            assert c.position_error < 1e-9 and c.rotation_error < 1e-9


@pytest.mark.slow
def test_dropped_connection_reconnects(tmp_path):
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, drop_after=40), URDriver(host, "ur5e") as d:
        s = d.monitor(1.2, rate=50, out=tmp_path / "m.csv", backoff=(0.05, 0.2))
    assert s.rows > 10 and s.gaps >= 1 and s.reconnects >= 1


@pytest.mark.slow
def test_silent_host_raises_not_hangs():
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, silent=True):
        t0 = time.monotonic()
        with pytest.raises(DriverConnectionError, match=f"{host}:30004.*did not answer"):
            URDriver(host, "ur5e", timeout=0.5).compare()
        assert time.monotonic() - t0 < 5


@pytest.mark.slow
def test_two_emulators_side_by_side():
    h1 = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=h1):
        h2 = free_loopback_host(start=int(h1.rsplit(".", 1)[1]) + 1)
        with SimulatorProcess(model="ur10e", host=h2), URDriver(h1, "ur5e") as a, URDriver(h2, "ur10e") as b:
            assert a.compare().position_error < 1e-9 and b.compare().position_error < 1e-9


def test_emulator_protocol_and_faults_with_a_raw_client():
    # Our own minimal client: checks the bytes, the malformed-package fault, and clean shutdown.
    before = set(threading.enumerate())
    sim = RTDESimulator("ur5e", host="127.0.0.1", port=0, malformed_after=2)
    sim.port = 0
    sim.start()
    port = sim._sock.getsockname()[1]
    c = socket.create_connection(("127.0.0.1", port), timeout=2)
    c.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
    assert rp.read_message(c) == (MT.REQUEST_PROTOCOL_VERSION, b"\x01")
    c.sendall(rp.pack(MT.GET_URCONTROL_VERSION))
    kind, body = rp.read_message(c)
    assert kind == MT.GET_URCONTROL_VERSION and struct.unpack(">IIII", body)[:2] == (5, 15)
    c.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 100.0) + b"timestamp,actual_q,bogus,"))
    kind, body = rp.read_message(c)
    assert kind == MT.CONTROL_PACKAGE_SETUP_OUTPUTS and body[1:].decode() == "DOUBLE,VECTOR6D,NOT_FOUND"
    c.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 100.0) + b"timestamp,actual_q,"))
    assert rp.read_message(c)[1][1:] == b"DOUBLE,VECTOR6D"
    c.sendall(rp.pack(MT.CONTROL_PACKAGE_START))
    assert rp.read_message(c) == (MT.CONTROL_PACKAGE_START, b"\x01")
    sizes = [len(rp.read_message(c)[1]) for _ in range(4)]
    assert sizes[:2] == [1 + 8 + 48] * 2 and sizes[2] == 5  # the third package is the malformed one
    c.sendall(rp.pack(MT.CONTROL_PACKAGE_PAUSE))
    c.close()
    sim.stop()
    time.sleep(0.05)
    # every thread the simulator started is joined; the kernels' pool (started by the warm-up's
    # batch IK) is the process's, kept for later calls
    left = [t.name for t in set(threading.enumerate()) - before if not t.name.startswith("framekin-kernel")]
    assert left == []


def test_trajectory_file_and_noise(tmp_path):
    q = np.array([[0.1 * i, -1.0, 1.0, 0.0, 0.5, 0.0] for i in range(5)])
    p = tmp_path / "traj.csv"
    p.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(map(str, row)) for row in q) + "\n")
    sim = RTDESimulator("ur5e", trajectory=p, trajectory_rate=10.0, noise=1e-3, seed=1)
    np.testing.assert_array_equal(sim.joints_at(0.25), q[2])  # 10 rows per second
    np.testing.assert_array_equal(sim.joints_at(0.55), q[0])  # loops
    vals = sim._values(0.0)
    assert 0 < np.abs(vals["actual_q"] - q[0]).max() < 1e-2  # measurement noise on actual_q only
    dp, _ = pose_error(pose_to_matrix(vals["actual_TCP_pose"]), reference_fk("ur5e", q[0]))
    assert dp < 1e-12
    np.savez(tmp_path / "traj.npz", q=q)
    assert np.array_equal(RTDESimulator("ur5e", trajectory=tmp_path / "traj.npz").trajectory, q)


@pytest.mark.slow
def test_framekin_sim_command(tmp_path):
    # The README's way: `framekin sim ur5e --host 127.0.0.N` in another process, then a driver.
    import subprocess
    import sys

    from drivers.ur import probe

    host = free_loopback_host()
    proc = subprocess.Popen(
        [sys.executable, "-m", "framekin", "sim", "ur5e", "--host", host],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120  # a slow machine: the simulator starts its servers after its warm-up
        while True:
            try:
                probe(host, timeout=0.5)
                break
            except DriverConnectionError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise
                time.sleep(0.1)
        with URDriver(host, "ur5e") as d:
            assert d.compare().position_error < 1e-9
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert "simulated ur5e controller on" in proc.stdout.read()


@pytest.mark.slow
def test_time_scale_runs_the_controller_clock_faster():
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, time_scale=10.0) as sim:
        d = URDriver(sim.host, timeout=2.0)
        d.read_package()
        time.sleep(0.3)  # past the first packages of the stream
        t1, w1 = d.read_package()["timestamp"], time.monotonic()
        time.sleep(0.5)
        t2, w2 = d.read_package()["timestamp"], time.monotonic()
        d.close()
    assert 6.0 < (t2 - t1) / (w2 - w1) < 14.0  # ten controller seconds per second, within the sampling
