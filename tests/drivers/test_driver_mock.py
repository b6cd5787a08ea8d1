"""URDriver against mocked ur_rtde interfaces: every method and fault, values checked by hand."""

import socket
import sys
import time

import numpy as np
import pytest

from drivers.errors import DriverConnectionError, DriverDataError, MissingDependencyError
from drivers.ur import URDriver, probe
from drivers.ur.monitor import read_monitor
from frames.rotations import matrix_to_pose, pose_error, pose_to_matrix
from kinematics import ur

Q = np.array([0.1, -1.2, 1.3, -0.4, 0.5, 0.6])


class FakeReceive:
    """Plays ur_rtde's RTDEReceiveInterface: getters return the last values, isConnected may drop."""

    def __init__(self, q=Q, pose=None, connected=None, reconnect_ok=True):
        self.q = list(q)
        self.pose = list(matrix_to_pose(ur.model("ur5e").fk(q))) if pose is None else list(pose)
        self.t = 0.0
        self.t0 = time.monotonic()
        self.connected = connected or (lambda t: True)
        self.reconnect_ok = reconnect_ok
        self.reconnects = 0

    def getTimestamp(self):
        # A 125 Hz package clock on wall time, frozen while disconnected (as ur_rtde's getters are).
        if self.connected(self.t):
            self.t = (time.monotonic() - self.t0) // 0.008 * 0.008
        return self.t

    def getActualQ(self):
        return self.q

    def getActualTCPPose(self):
        return self.pose

    def isConnected(self):
        return self.connected(self.t)

    def reconnect(self):
        self.reconnects += 1
        if self.reconnect_ok:
            self.connected = lambda t: True
        return self.reconnect_ok


class FakeControl:
    """ur_rtde 1.6's control interface as the controller sees it: input registers 0–11, of which
    getForwardKinematics(q, tcp) writes only 0–5 (its recipe has six values) and poseTrans all twelve."""

    def __init__(self):
        self.calls = []
        self.regs = [9.0] * 12  # stale values left by earlier commands

    def poseTrans(self, p_from, p_from_to):
        self.regs = list(p_from) + list(p_from_to)
        return list(p_from_to)

    def getForwardKinematics(self, q=(), tcp_offset=()):
        self.calls.append((list(q), list(tcp_offset)))
        self.regs[:6] = list(q)
        return matrix_to_pose(ur.model("ur5e", tcp_offset=self.regs[6:]).fk(np.array(self.regs[:6]))).tolist()


def driver(**kw):
    return URDriver("192.0.2.1", "ur5e", receive=kw.pop("receive", FakeReceive()), **kw)


def test_compare_hand_values():
    d = driver()
    c = d.compare()
    assert c.position_error < 1e-15 and c.rotation_error < 1e-12
    np.testing.assert_array_equal(c.q, Q)
    # The controller reports a TCP 3 mm off along x: the error must be exactly that.
    pose = np.array(FakeReceive().pose)
    pose[0] += 0.003
    c = driver(receive=FakeReceive(pose=pose)).compare()
    assert abs(c.position_error - 0.003) < 1e-12 and c.rotation_error < 1e-12


def test_compare_rotation_vector_at_pi_other_spelling():
    # A pose whose rotation is π: the controller may print either ±axis·π; errors compare matrices.
    q = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])
    T = ur.model("ur5e").fk(q)
    pose = matrix_to_pose(T)
    flipped = pose.copy()
    if abs(np.linalg.norm(pose[3:]) - np.pi) < 1e-9:
        flipped[3:] = -pose[3:]
    c = driver(receive=FakeReceive(q=q, pose=flipped)).compare()
    assert c.rotation_error < 1e-9


@pytest.mark.parametrize(
    "q, msg", [([0.1] * 5, "expected 6 values"), ([0, 0, float("nan"), 0, 0, 0], "NaN"), (["a"] * 6, "not numbers")]
)
def test_garbage_rejected(q, msg):
    with pytest.raises(DriverDataError, match=msg):
        driver(receive=FakeReceive(q=q, pose=[0] * 6)).read_joints()


def test_robot_fk_puts_the_tcp_where_the_control_script_reads_it():
    ctl = FakeControl()
    d = driver(control=ctl, tcp_offset=[0, 0, 0.1, 0, 0, 0])
    T = ur.model("ur5e", tcp_offset=[0, 0, 0.1, 0, 0, 0]).fk(Q)
    dp, dr = pose_error(pose_to_matrix(d.robot_fk(Q)), T)  # not the stale registers' TCP
    assert dp < 1e-12 and dr < 1e-12
    assert ctl.calls == [(Q.tolist(), [0, 0, 0.1, 0, 0, 0])]
    assert d.robot.tool == "tcp"


def test_missing_ur_rtde(monkeypatch):
    monkeypatch.setitem(sys.modules, "rtde_receive", None)
    with pytest.raises(MissingDependencyError, match=r'pip install "framekin\[ur\]"'):
        URDriver("127.0.0.1").read_joints()


@pytest.mark.slow
def test_monitor_survives_a_drop(tmp_path):
    # Disconnected between t = 0.05 and a reconnect; rows before and after are kept.
    rec = FakeReceive(connected=lambda t: not (0.05 < t < 1.0))
    d = driver(receive=rec)
    d.reconnect = lambda: rec.reconnect() or None
    s = d.monitor(0.4, rate=50, out=tmp_path / "m.csv", backoff=(0.01, 0.02))
    data = read_monitor(tmp_path / "m.csv")
    assert s.gaps >= 1 and s.reconnects >= 1 and s.rows >= 5
    assert any(st.startswith("gap") for st in data["status"])
    assert (data["status"] == "ok").sum() == s.rows
    assert s.position_error_max < 1e-12


def test_monitor_gives_up_with_rows_on_disk(tmp_path):
    rec = FakeReceive(connected=lambda t: t < 0.05, reconnect_ok=False)
    d = driver(receive=rec)

    def failing():
        raise DriverConnectionError("still down")

    d.reconnect = failing
    with pytest.raises(DriverConnectionError, match="reconnect attempts failed"):
        d.monitor(5.0, rate=100, out=tmp_path / "m.npz", max_retries=3, backoff=(0.01, 0.02))
    data = read_monitor(tmp_path / "m.npz")  # written even though the run failed
    assert (data["status"] == "ok").sum() >= 3


def test_monitor_rejects_garbage_rows(tmp_path):
    rec = FakeReceive()
    calls = {"n": 0}
    good = rec.getActualQ

    def sometimes_bad():
        calls["n"] += 1
        return [float("nan")] * 6 if calls["n"] % 3 == 0 else good()

    rec.getActualQ = sometimes_bad
    s = driver(receive=rec).monitor(0.2, rate=100, out=tmp_path / "m.csv")
    data = read_monitor(tmp_path / "m.csv")
    assert s.bad >= 2 and s.rows >= 5
    assert all("NaN" in st for st in data["status"] if st.startswith("bad"))


def test_probe_nothing_listening():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(DriverConnectionError, match=f"nothing is listening at 127.0.0.1:{port}"):
        probe("127.0.0.1", port, timeout=1.0)


@pytest.mark.slow
def test_probe_silent_host_times_out():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]
    t0 = time.monotonic()
    with pytest.raises(DriverConnectionError, match="did not answer the RTDE handshake .*within 0.5 s"):
        probe("127.0.0.1", port, timeout=0.5)
    assert time.monotonic() - t0 < 3
    srv.close()


def test_compare_pairs_q_and_pose_from_one_package():
    # The first q/pose pair is torn (a new package arrived between the reads); compare must re-read.
    model = ur.model("ur5e")
    q_new = Q + 0.05

    class Torn(FakeReceive):
        def __init__(self):
            super().__init__()
            self.calls = 0

        def getTimestamp(self):
            self.calls += 1
            return 0.0 if self.calls == 1 else 0.008

        def getActualQ(self):
            return list(Q) if self.calls == 1 else list(q_new)

        def getActualTCPPose(self):
            return list(matrix_to_pose(model.fk(q_new)))

    c = driver(receive=Torn()).compare()
    assert c.position_error < 1e-12 and np.allclose(c.q, q_new)


def test_monitor_marks_backward_stale_and_absurd_readings(tmp_path):
    import json

    rec = FakeReceive()
    clock = iter([0.008 * k for k in range(1, 6)] + [0.008 * 5, 0.008] + [0.1 + 0.008 * k for k in range(200)])
    state = {"t": 0.0, "n": 0}

    def ts():  # called twice per reading: advance once per reading
        state["n"] += 1
        if state["n"] % 2:
            state["t"] = next(clock)
        return state["t"]

    rec.getTimestamp = ts
    good = rec.getActualQ
    rec.getActualQ = lambda: [1e300] * 6 if 9 <= state["n"] // 2 <= 10 else good()
    s = driver(receive=rec).monitor(0.3, rate=100, out=tmp_path / "m.csv")
    d = read_monitor(tmp_path / "m.csv")
    st = list(d["status"])
    assert st[:5] == ["ok"] * 5
    assert st[5].startswith("stale") and st[6].startswith("backward")  # 0.04 again, then 0.008
    assert sum(x.startswith("bad") and "absurd" in x for x in st) == 2
    assert s.backward == 1 and s.stale == 1 and s.bad == 2 and s.rows == st.count("ok")
    ok_ts = d["timestamp"][np.char.startswith(d["status"], "ok")]
    assert len(set(ok_ts)) == len(ok_ts)  # one ok row per package
    assert json.loads((tmp_path / "m.summary.json").read_text())["rows"] == s.rows


@pytest.mark.slow
def test_monitor_writes_its_summary_on_sigterm(tmp_path):
    import json
    import signal
    import subprocess

    code = (
        "import sys, time\n"
        "sys.path.insert(0, {!r})\n"
        "from test_driver_mock import driver\n"
        "driver().monitor(60, rate=50, out={!r})\n"
    ).format(str(__import__("pathlib").Path(__file__).parent), str(tmp_path / "m.npz"))
    p = subprocess.Popen([sys.executable, "-c", code])
    deadline = time.monotonic() + 60
    while not (tmp_path / "m.partial.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    assert p.wait(30) == 0
    summary = json.loads((tmp_path / "m.summary.json").read_text())
    assert summary["interrupted"] and summary["rows"] >= 10
    assert read_monitor(tmp_path / "m.npz")["status"].size >= summary["rows"]


@pytest.mark.slow
def test_monitor_rows_stay_honest_across_reconnects(tmp_path):
    # A controller whose clock stops at 0.04 s while the link drops every fourth reading: after each
    # reconnect the client reads the same last package. One ok row per package, however many gaps.
    class Flaky(FakeReceive):
        calls = 0

        def getTimestamp(self):
            return min((time.monotonic() - self.t0) // 0.008 * 0.008, 0.04)

        def isConnected(self):
            self.calls += 1
            return self.calls % 4 != 0

        def reconnect(self):
            self.reconnects += 1
            return True

    rec = Flaky()
    d = driver(receive=rec)
    d.reconnect = lambda: rec.reconnect() or None
    s = d.monitor(0.4, rate=100, out=tmp_path / "m.csv", backoff=(0.001, 0.002), stale_after=10.0)
    data = read_monitor(tmp_path / "m.csv")
    ok = data["status"] == "ok"
    assert s.gaps >= 5
    stamps = data["timestamp"][ok]
    assert len(stamps) == len(set(stamps.tolist())) == s.rows  # never the same package twice as ok
    assert any(st.startswith("stale") for st in data["status"])
