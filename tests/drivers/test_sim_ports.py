"""The simulated controller's servers under load: descriptors past 1024, thousands of
connect/close cycles, pipelined dashboard commands past 64 KiB, a flood of unterminated program
text. Measured from outside: the replies, the wall clock, the process's resident memory."""

from __future__ import annotations

import logging
import resource
import socket
import threading
import time

import pytest
from sim_clients import ask_dashboard

from drivers.sim.simulator import RTDESimulator, free_loopback_host


def _rss_mib() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize() / 2**20


def _enough_descriptors(n: int) -> None:
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft >= n:
        return
    try:
        resource.setrlimit(resource.RLIMIT_NOFILE, (n, max(n, hard)))
    except (ValueError, OSError):
        pytest.fail(f"this test needs {n} open files; the limit is {soft} (hard {hard}): raise it with ulimit -n")


@pytest.mark.slow
def test_a_new_client_is_answered_past_1100_idle_connections():
    _enough_descriptors(4096)
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim:
        idle = [socket.create_connection((host, 29999), timeout=5) for _ in range(1100)]
        try:
            t0 = time.monotonic()
            assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"  # its descriptor is past 1024
            assert time.monotonic() - t0 < 2.0
            c0, w0 = sim.controller.t, time.monotonic()
            time.sleep(1.0)
            rate = (sim.controller.t - c0) / (time.monotonic() - w0)
            assert rate > 0.9, f"the controller clock ran at {rate:.2f} of real time"  # the clock keeps its rate
        finally:
            for s in idle:
                s.close()


@pytest.mark.slow
def test_connections_that_close_leave_nothing_behind():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim:
        for _ in range(300):  # warm up: the allocator's pools and the thread machinery
            socket.create_connection((host, 29999)).close()
        time.sleep(0.5)
        before = _rss_mib()
        for _ in range(8000):
            socket.create_connection((host, 29999)).close()
        deadline = time.monotonic() + 20
        while (sim.connections < 8300 or sim.open_connections) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sim.open_connections == 0  # every finished connection released
        grown = _rss_mib() - before
        assert grown < 6.0, f"{grown:.1f} MiB more after 8,000 connect/close cycles"
        assert sim.connections == 8300
        assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"


@pytest.mark.slow
def test_pipelined_dashboard_commands_past_64_kib_are_all_answered():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host), socket.create_connection((host, 29999), timeout=10) as s:
        f = s.makefile("rb")
        f.readline()
        n = 8000  # 8,000 × "robotmode\n" = 80 KB in one send, no line longer than 10 bytes
        sender = threading.Thread(target=s.sendall, args=(b"robotmode\n" * n,))
        sender.start()
        replies = [f.readline() for _ in range(n)]
        sender.join()
        assert replies == [b"Robotmode: RUNNING\n"] * n


@pytest.mark.slow
def test_unterminated_program_text_does_not_stall_the_dashboard(caplog):
    caplog.set_level(logging.INFO, logger="framekin.sim")
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host), socket.create_connection((host, 30002), timeout=10) as s:
        s.sendall(b"def flood():\n")
        worst = 0.0
        line = b'  textmsg("' + b"x" * 90 + b'")\n'
        for k in range(3000):  # ~300 KB of program text, no end yet
            s.sendall(line)
            if k % 300 == 0:
                t0 = time.monotonic()
                assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"
                worst = max(worst, time.monotonic() - t0)
        s.sendall(b"  if True:\n    textmsg(1)\n  end\nend\n")  # the nested end is indented; the last is not
        time.sleep(0.5)
        assert worst < 0.5, f"the dashboard took {worst:.2f} s to answer during the flood"
    assert any("program flood received" in r.getMessage() for r in caplog.records)


def _run_sim(env_extra: dict, args: list[str]) -> str:
    """``framekin sim`` in a child process: ask the dashboard once, stop it, return what it logged."""
    import os
    import subprocess
    import sys

    host = free_loopback_host()
    env = dict(os.environ, **env_extra)
    p = subprocess.Popen(
        [sys.executable, "-m", "framekin", "sim", "ur5e", "--host", host, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                assert ask_dashboard(host, "robotmode", timeout=2) == "Robotmode: RUNNING"
                break
            except OSError:
                if time.monotonic() > deadline or p.poll() is not None:
                    raise
                time.sleep(0.2)
    finally:
        p.terminate()
        _, err = p.communicate(timeout=20)
    return err


@pytest.mark.slow
def test_framekin_sim_debug_and_log_level():
    err = _run_sim({"FRAMEKIN_SIM_DEBUG": "1"}, [])
    assert "dashboard 'robotmode' -> 'Robotmode: RUNNING'" in err and "connection 1 accepted" in err
    quiet = _run_sim({"FRAMEKIN_SIM_DEBUG": "1"}, ["--log-level", "warning"])  # the option wins
    assert "robotmode" not in quiet and "loading the kinematics" not in quiet
    plain = _run_sim({"FRAMEKIN_SIM_DEBUG": "0"}, [])
    assert "loading the kinematics" in plain and "robotmode" not in plain


@pytest.mark.slow
def test_a_program_whose_last_line_has_no_newline_runs(caplog):
    caplog.set_level(logging.INFO, logger="framekin.sim")
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host), socket.create_connection((host, 30002), timeout=10) as s:
        s.sendall(b"def first():\n  textmsg(1)\nend")  # no newline after end; the client then waits
        time.sleep(0.3)
        s.sendall(b"\ndef second():\n  textmsg(2)\n")
        s.sendall(b"en")  # the end line split across two sends
        time.sleep(0.1)
        s.sendall(b"d\n")
        time.sleep(0.3)
    got = [r.getMessage() for r in caplog.records if "received" in r.getMessage()]
    assert any("program first received" in x for x in got) and any("program second received" in x for x in got)


def _may_raise_priority() -> bool:
    """Whether this process may lower a thread's nice value (root with CAP_SYS_NICE, or
    RLIMIT_NICE), asked of a thread of its own."""
    import os

    result = []

    def probe():
        tid = threading.get_native_id()
        before = os.getpriority(os.PRIO_PROCESS, tid)
        try:
            os.setpriority(os.PRIO_PROCESS, tid, before - 1)
            result.append(True)
        except OSError:
            result.append(False)

    t = threading.Thread(target=probe)
    t.start()
    t.join()
    return result[0]


def test_the_clock_thread_takes_a_higher_priority_where_allowed():
    """The clock thread asks for nice CLOCK_NICE: it has it where the process may lower a nice
    value, and otherwise runs on at the process's own priority (no error)."""
    import os

    from drivers.sim import simulator

    own = os.getpriority(os.PRIO_PROCESS, 0)
    allowed = _may_raise_priority()
    with RTDESimulator("ur5e", host=free_loopback_host(None)) as sim:
        clock = next(t for t in threading.enumerate() if t.name == "sim-clock")
        deadline = time.monotonic() + 5
        want = simulator.CLOCK_NICE if allowed else own
        while os.getpriority(os.PRIO_PROCESS, clock.native_id) != want and time.monotonic() < deadline:
            time.sleep(0.01)
        assert os.getpriority(os.PRIO_PROCESS, clock.native_id) == want
        while sim.controller.t == 0.0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sim.controller.t > 0  # its time runs


def test_every_package_is_one_instant_of_the_controller_while_the_arm_moves():
    """Each RTDE data package is one snapshot: its TCP pose is the FK of its joints (exactly, the
    same model) and its timestamp is that of the same step, on every package read while the arm
    turns all six joints. (ur_rtde's file recorder samples fields in a thread of its own, so its
    rows can mix two packages: the sim-recording tutorial allows for that; the packages may not.)"""
    import struct

    import numpy as np

    from drivers import rtde_protocol as rp
    from drivers.rtde_protocol import MessageType as MT
    from drivers.sim.motion import JointSpeed
    from frames.rotations import matrix_to_pose
    from kinematics import ur

    host = free_loopback_host(None)
    with RTDESimulator("ur5e", host=host) as sim:
        sim.controller.start(JointSpeed(np.array([0.3, -0.2, 0.25, 0.4, -0.3, 0.5]), 2.0))
        with socket.create_connection((host, 30004), timeout=5) as s:
            s.sendall(rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)))
            rp.read_message(s)
            recipe = b"timestamp,actual_q,actual_TCP_pose"
            s.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_OUTPUTS, struct.pack(">d", 500.0) + recipe))
            rp.read_message(s)
            s.sendall(rp.pack(MT.CONTROL_PACKAGE_START))
            rp.read_message(s)
            rows = []
            while len(rows) < 300:
                kind, body = rp.read_message(s)
                if kind == MT.DATA_PACKAGE:
                    rows.append(struct.unpack(">13d", body[1 : 1 + 13 * 8]))
    rows = np.array(rows)
    q, pose = rows[:, 1:7], rows[:, 7:13]
    assert np.ptp(q, axis=0).min() > 0.01  # every joint moved while the packages were read
    fk = matrix_to_pose(ur.model("ur5e").fk(q))
    np.testing.assert_allclose(pose[:, :3], fk[:, :3], atol=1e-12)
    assert np.all(np.diff(rows[:, 0]) > 0)
