"""The simulated controller's one event loop: every port served by one thread whatever the number
of connections, a client that does not read its answers held back (not the others), the dashboard's
quit answered before the close, an RTDE message split at every byte framed whole. Measured from
outside: threads, replies, wall-clock times."""

from __future__ import annotations

import socket
import struct
import threading
import time

import pytest

from drivers import rtde_protocol as rp
from drivers.rtde_protocol import MessageType as MT
from drivers.sim.event_loop import MAX_PENDING
from drivers.sim.simulator import RTDESimulator, free_loopback_host


def _ask(host, command, timeout=5.0):
    with socket.create_connection((host, 29999), timeout=timeout) as s:
        f = s.makefile("rw")
        f.readline()
        f.write(command + "\n")
        f.flush()
        return f.readline().strip()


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
            assert _ask(host, "robotmode") == "Robotmode: RUNNING"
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
                assert _ask(host, "robotmode") == "Robotmode: RUNNING"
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
