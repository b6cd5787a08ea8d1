"""The simulated controller's one event loop: every port served by one thread whatever the number
of connections, a client that does not read its answers held back (not the others), the dashboard's
quit answered before the close, an RTDE message split at every byte framed whole. Measured from
outside: threads, replies, wall-clock times."""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time

import numpy as np
import pytest
from sim_clients import ask_dashboard

from drivers import rtde_protocol as rp
from drivers.rtde_protocol import MessageType as MT
from drivers.sim.event_loop import MAX_PENDING
from drivers.sim.simulator import RTDESimulator, free_loopback_host


@pytest.mark.slow
def test_one_thread_serves_every_connection_of_every_port():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim:
        time.sleep(0.2)
        before = threading.active_count()
        ports = (29999, 30001, 30002, 30003, 30004)
        idle = [socket.create_connection((host, ports[k % 5]), timeout=5) for k in range(300)]
        try:
            deadline = time.monotonic() + 5
            while sim.open_connections < 300 and time.monotonic() < deadline:
                time.sleep(0.02)
            assert sim.open_connections == 300
            assert threading.active_count() == before  # no thread per connection
            assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"
        finally:
            for s in idle:
                s.close()
        deadline = time.monotonic() + 5
        while sim.open_connections and time.monotonic() < deadline:
            time.sleep(0.02)
        assert sim.open_connections == 0


@pytest.mark.slow
def test_a_client_that_never_reads_its_answers_is_held_back_and_the_others_are_served():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim, socket.create_connection((host, 29999)) as greedy:
        greedy.setblocking(False)
        sent, line = 0, b"robotmode\n" * 1000
        worst = 0.0
        end = time.monotonic() + 3.0
        while time.monotonic() < end:  # send commands as fast as they go; read no answer
            try:
                sent += greedy.send(line)
            except BlockingIOError:
                t0 = time.monotonic()
                assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"
                worst = max(worst, time.monotonic() - t0)
                time.sleep(0.01)
        assert worst < 0.5, f"another client waited {worst:.2f} s"
        # held back: the simulator stopped reading it (its send blocked) instead of buffering every answer
        assert sent < 20_000_000, f"{sent} bytes of commands taken from a client that reads nothing"
        held = [c for c in sim._loop.open if c.port == 29999]
        assert held and max(len(c.pending) for c in held) <= MAX_PENDING
        greedy.setblocking(True)
        greedy.settimeout(10)
        got = 0
        while got < 10_000:  # its answers, in order, once it reads
            chunk = greedy.recv(65536)
            assert chunk
            got += chunk.count(b"Robotmode: RUNNING\n")


@pytest.mark.slow
def test_quit_is_answered_then_the_connection_closes():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host), socket.create_connection((host, 29999), timeout=5) as s:
        f = s.makefile("rb")
        f.readline()
        s.sendall(b"robotmode\nquit\nrobotmode\n")  # nothing after quit is answered
        assert f.readline() == b"Robotmode: RUNNING\n"
        assert f.readline() == b"Disconnected\n"
        assert f.readline() == b""  # closed by the controller


@pytest.mark.slow
def test_rtde_messages_split_at_every_byte_are_framed_whole():
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host), socket.create_connection((host, 30004), timeout=5) as s:
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        msgs = rp.pack(MT.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2)) + rp.pack(MT.GET_URCONTROL_VERSION)
        for k in range(len(msgs)):  # one byte a send, the two messages back to back
            s.sendall(msgs[k : k + 1])
            time.sleep(0.002)
        assert rp.read_message(s) == (MT.REQUEST_PROTOCOL_VERSION, b"\x01")
        kind, body = rp.read_message(s)
        assert kind == MT.GET_URCONTROL_VERSION and struct.unpack(">IIII", body) == (5, 15, 0, 0)


def _flood(host: str, port: int, stop: threading.Event) -> None:
    """Send commands to ``port`` as fast as the simulator takes them (and read what it answers)."""
    s = socket.create_connection((host, port), timeout=10)
    if port == 29999:
        msg = b"robotmode\n" * 5000
    elif port == 30002:
        msg = b"def p():\n  textmsg(1)\nend\n" * 2000  # a program each 27 bytes, each run and logged
    else:
        s.sendall(rp.pack(MT.CONTROL_PACKAGE_SETUP_INPUTS, b"speed_slider_mask,speed_slider_fraction"))
        rp.read_message(s)
        msg = rp.pack(MT.DATA_PACKAGE, b"\x01" + struct.pack(">Id", 1, 0.5)) * 4000

    def drain():
        with contextlib.suppress(OSError):
            while s.recv(65536):
                pass

    threading.Thread(target=drain, daemon=True).start()
    with contextlib.suppress(OSError):
        while not stop.is_set():
            s.sendall(msg)
    s.close()


@pytest.mark.slow
@pytest.mark.realtime
@pytest.mark.parametrize("port", [29999, 30002, 30004])
def test_a_client_flooding_one_port_leaves_the_clock_and_the_dashboard_on_time(port):
    """Measured: the RTDE package period at another client's socket (kernel receive stamps) and
    the dashboard's answer time while one client sends commands as fast as they go. Before the
    event loop paused for the clock, a program flood on 30002 spaced the packages 136 ms apart."""
    from bench.sim_bench import _measure
    from drivers.sim.simulator import SimulatorProcess

    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host):
        stop = threading.Event()
        flooder = threading.Thread(target=_flood, args=(host, port, stop), daemon=True)
        flooder.start()
        time.sleep(0.5)
        waits: list[float] = []

        def ask_often():
            for _ in range(10):
                t0 = time.monotonic()
                assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"
                waits.append(time.monotonic() - t0)
                time.sleep(0.2)

        asker = threading.Thread(target=ask_often)
        asker.start()
        at_socket, _, steps = _measure(host, 3.0)
        asker.join()
        stop.set()
        flooder.join(timeout=10)
    assert len(waits) == 10 and max(waits) < 0.5, f"the dashboard took {max(waits):.2f} s"
    p99 = float(np.percentile(at_socket, 99))
    assert p99 < 5.0, f"package period p99 {p99:.2f} ms while port {port} was flooded"
    assert np.median(steps) == pytest.approx(0.002, abs=1e-9)  # one controller tick a package


@pytest.mark.slow
def test_a_client_that_reads_none_of_its_answers_for_the_stall_timeout_is_dropped(caplog):
    import logging

    caplog.set_level(logging.INFO, logger="framekin.sim")
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim, socket.create_connection((host, 29999)) as greedy:
        sim._loop.stall_timeout = 1.0
        greedy.setblocking(False)
        with contextlib.suppress(BlockingIOError):
            for _ in range(2000):  # until the simulator stops reading it
                greedy.send(b"robotmode\n" * 1000)
        deadline = time.monotonic() + 10
        while sim.open_connections and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sim.open_connections == 0
        assert ask_dashboard(host, "robotmode") == "Robotmode: RUNNING"
    assert any("read none of its answers for 1 s" in r.getMessage() for r in caplog.records)
