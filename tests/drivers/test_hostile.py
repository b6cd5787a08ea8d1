"""The driver against servers that misbehave on purpose (loopback, the real ur_rtde client): every
fault ends in DriverConnectionError within the timeout (+ 2 s, generous), nothing crashes or hangs."""

import socket
import struct
import threading
import time

import numpy as np
import pytest

pytest.importorskip("rtde_receive", reason="the ur extra (ur_rtde) is installed by .ci/run")

import contextlib

from drivers.errors import DriverConnectionError  # noqa: E402
from drivers.rtde_protocol import MessageType as MT  # noqa: E402
from drivers.rtde_protocol import pack  # noqa: E402
from drivers.sim.simulator import RTDESimulator, SimulatorProcess, free_loopback_host  # noqa: E402
from drivers.ur import URDriver  # noqa: E402

TIMEOUT = 1.0


@pytest.fixture(scope="module", autouse=True)
def compiled_kernels_on_disk():
    # The emulators run in child processes; the first calls here set up what they load lazily.
    from kinematics import ur

    ur.model("ur5e").fk(np.zeros(6))
    ur.model("ur5e").fk(np.zeros((3, 6)))


class Hostile:
    """A TCP server on a free 127.0.0.N:30004 whose ``behave(conn)`` misbehaves."""

    def __init__(self, behave):
        self.host = free_loopback_host()
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((self.host, 30004))
        self.sock.listen(16)
        self.sock.settimeout(0.1)
        self.stop = threading.Event()
        self.behave = behave
        self.conns = []
        self.th = threading.Thread(target=self._loop, daemon=True)
        self.th.start()

    def _loop(self):
        while not self.stop.is_set():
            try:
                c, _ = self.sock.accept()
            except OSError:
                continue
            self.conns.append(c)
            threading.Thread(target=self._run, args=(c,), daemon=True).start()

    def _run(self, c):
        with contextlib.suppress(OSError):
            self.behave(c, self.stop)

    def close(self):
        self.stop.set()
        for c in self.conns:
            with contextlib.suppress(OSError):
                c.close()
        self.sock.close()
        self.th.join(2)


def _read(c):
    head = c.recv(3)
    if len(head) < 3:
        return None, b""
    size, kind = struct.unpack(">HB", head)
    body = b""
    while len(body) < size - 3:
        body += c.recv(size - 3 - len(body))
    return kind, body


def _answer_version_then(after):
    def behave(c, stop):
        _read(c)
        c.sendall(pack(MT.REQUEST_PROTOCOL_VERSION, b"\x01"))
        after(c, stop)

    return behave


def _silent(c, stop):
    while not stop.wait(0.05):
        pass


def _garbage(c, stop):
    while not stop.is_set():
        c.sendall(bytes(range(7, 250)) * 4)
        time.sleep(0.01)


def _trickle(c, stop):
    for b in pack(MT.REQUEST_PROTOCOL_VERSION, b"\x01"):
        if stop.wait(1.5):
            return
        c.sendall(bytes([b]))
    _silent(c, stop)


def _tiny_header(c, stop):
    _read(c)
    c.sendall(struct.pack(">HB", 2, MT.REQUEST_PROTOCOL_VERSION))
    _silent(c, stop)


def _refuse_version(c, stop):
    _read(c)
    c.sendall(pack(MT.REQUEST_PROTOCOL_VERSION, b"\x00"))
    _silent(c, stop)


def _handshake_then_silent(c, stop):
    # answers the whole handshake (version, controller version, recipe, start), then sends no data
    while not stop.is_set():
        kind, body = _read(c)
        if kind is None:
            return
        if kind == MT.REQUEST_PROTOCOL_VERSION:
            c.sendall(pack(kind, b"\x01"))
        elif kind == MT.GET_URCONTROL_VERSION:
            c.sendall(pack(kind, struct.pack(">IIII", 5, 15, 0, 0)))
        elif kind == MT.CONTROL_PACKAGE_SETUP_OUTPUTS:
            names = [n for n in body[8:].decode().split(",") if n]
            types = {"timestamp": "DOUBLE", "robot_mode": "INT32", "safety_mode": "INT32"}
            c.sendall(pack(kind, b"\x01" + ",".join(types.get(n, "VECTOR6D") for n in names).encode()))
        elif kind in (MT.CONTROL_PACKAGE_START, MT.CONTROL_PACKAGE_PAUSE):
            c.sendall(pack(kind, b"\x01"))


FAULTS = {
    "version then silence": (_answer_version_then(_silent), "did not answer"),
    "version then garbage": (_answer_version_then(_garbage), "unexpected RTDE message type|malformed"),
    "garbage from the start": (_garbage, "unexpected RTDE message type|malformed"),
    "one byte every 1.5 s": (_trickle, "did not answer"),
    "header size < 3": (_tiny_header, r"malformed RTDE message \(size 2 < 3\)"),
    "refused protocol version": (_refuse_version, "refused RTDE protocol version 2"),
    "handshake, then silence": (_handshake_then_silent, "went silent|did not answer"),
}


@pytest.mark.slow
@pytest.mark.parametrize("fault", list(FAULTS))
def test_every_fault_is_a_connection_error_within_the_timeout(fault):
    behave, match = FAULTS[fault]
    srv = Hostile(behave)
    try:
        t0 = time.monotonic()
        with pytest.raises(DriverConnectionError, match=match):
            URDriver(srv.host, timeout=TIMEOUT).read_joints()
        assert time.monotonic() - t0 < TIMEOUT + 2.0
    finally:
        srv.close()


@pytest.mark.slow
def test_monitor_against_a_stalling_emulator_neither_crashes_nor_hangs(tmp_path):
    # ur_rtde's reconnect() on a live interface used to crash the process here (SIGSEGV).
    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host, stall_after=50):  # each connection stalls after 50 packages
        t0 = time.monotonic()
        s = URDriver(host, timeout=TIMEOUT).monitor(
            2.0, rate=20, out=tmp_path / "s.npz", max_retries=2, backoff=(0.05, 0.1)
        )
        assert time.monotonic() - t0 < 2.0 + 2 * (TIMEOUT + 2.0) + 3.0
    assert s.gaps >= 1 and s.reconnects >= 1
    from drivers.ur.monitor import read_monitor

    data = read_monitor(tmp_path / "s.npz")  # written from the complete CSV although the run failed
    assert (data["status"] == "ok").sum() >= 1 and any(s.startswith("gap") for s in data["status"])
    import json

    summary = json.loads((tmp_path / "s.summary.json").read_text())
    assert summary["gaps"] >= 1 and summary["rows"] == (data["status"] == "ok").sum()


@pytest.mark.slow
@pytest.mark.realtime  # the outage's bound includes the simulator's restart, slower on the numpy path
def test_monitor_rows_match_what_the_emulator_sent_across_a_restart(tmp_path):
    host = free_loopback_host()
    log1, log2 = tmp_path / "sent1.txt", tmp_path / "sent2.txt"
    sim = SimulatorProcess(model="ur5e", host=host, log_path=str(log1)).start()
    result = {}

    def run():
        result["s"] = URDriver(host, timeout=TIMEOUT).monitor(
            8.0, rate=20, out=tmp_path / "m.csv", max_retries=20, backoff=(0.2, 0.5)
        )

    th = threading.Thread(target=run)
    th.start()
    time.sleep(2.0)  # (the first reading also loads the compiled kernels)
    sim.stop()  # killed ...
    time.sleep(3.0)
    sim2 = SimulatorProcess(model="ur5e", host=host, log_path=str(log2)).start()  # ... and back 3 s later
    th.join(30)
    sim2.stop()
    assert not th.is_alive()
    s = result["s"]
    from drivers.ur.monitor import read_monitor

    d = read_monitor(tmp_path / "m.csv")
    status, ts, t = d["status"], d["timestamp"], d["time"]
    sent = [set(np.loadtxt(p, ndmin=1).tolist()) for p in (log1, log2)]
    ok = np.char.startswith(status, "ok")
    gaps = np.flatnonzero(np.char.startswith(status, "gap"))
    assert len(gaps) == 1 and s.gaps == 1, list(status[:20])  # one outage, one row, with its duration
    dur = float(status[gaps[0]].split(";")[-1].split()[0])
    assert 2.0 < dur < 6.0
    before, after = ok & (np.arange(len(ok)) < gaps[0]), ok & (np.arange(len(ok)) > gaps[0])
    assert before.sum() >= 10 and after.sum() >= 5
    assert all(x in sent[0] for x in ts[before]) and all(x in sent[1] for x in ts[after])  # every row was sent
    assert len(set(ts[before])) == before.sum() and len(set(ts[after])) == after.sum()  # no package twice
    assert np.all(np.diff(t[after]) > 0.5 / 20)  # no catch-up burst after the reconnect
    assert s.rows == ok.sum()


@pytest.mark.slow
def test_emulator_survives_bad_clients_and_refuses_absurd_frequencies(caplog):
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim:
        c = socket.create_connection((host, 30004))
        c.sendall(struct.pack(">HB", 1, 86))  # an impossible size
        c2 = socket.create_connection((host, 30004))
        c2.sendall(pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 1e9) + b"timestamp,"))
        kind, body = _read(c2)
        assert kind == MT.CONTROL_PACKAGE_SETUP_OUTPUTS and body == b"\x00"  # refused
        idle = [socket.create_connection((host, 30004), timeout=5) for _ in range(300)]
        t0 = time.monotonic()
        c3 = socket.create_connection((host, 30004), timeout=5)
        c3.sendall(pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
        assert _read(c3) == (MT.REQUEST_PROTOCOL_VERSION, b"\x01")  # still serving others, promptly
        assert time.monotonic() - t0 < 5.0
        for x in idle + [c, c2, c3]:
            x.close()
        time.sleep(0.3)
    assert sim.connections >= 303
    assert any("bad client message" in r.getMessage() for r in caplog.records)


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["version then silence", "handshake, then silence", "header size < 3"])
def test_controller_fk_call_ends_within_the_timeout_too(fault):
    pytest.importorskip("rtde_control")
    srv = Hostile(FAULTS[fault][0])
    try:
        t0 = time.monotonic()
        with pytest.raises(DriverConnectionError):
            URDriver(srv.host, timeout=TIMEOUT).robot_fk(np.zeros(6))
        assert time.monotonic() - t0 < TIMEOUT + 2.0
    finally:
        srv.close()
