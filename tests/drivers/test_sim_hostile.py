"""The simulated controller against clients that misbehave: garbage on every port, a client killed
in the middle of a move, two control clients at once. It never crashes; each event is one log line."""

import logging
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sim_clients import ask_dashboard

from drivers.rtde_protocol import MessageType as MT
from drivers.rtde_protocol import pack, read_message
from drivers.sim.simulator import HOME, RTDESimulator, SimulatorProcess, free_loopback_host

ROOT = Path(__file__).resolve().parents[2]


def _serving(host):
    return ask_dashboard(host, "robotmode")


@pytest.mark.slow
def test_garbage_on_every_port_ends_only_that_connection(caplog):
    caplog.set_level(logging.INFO, logger="framekin.sim")
    host = free_loopback_host()
    with RTDESimulator("ur5e", host=host) as sim:
        d = socket.create_connection((host, 29999))
        d.sendall(b"x" * 70000)  # a dashboard "line" past 64 KiB, no newline
        s = socket.create_connection((host, 30002))
        s.sendall(bytes(range(256)) * 10 + b"\ndef nonsense():\n  movej(p[1,2])\nend\n")
        r = socket.create_connection((host, 30004))
        r.sendall(pack(MT.DATA_PACKAGE, b"\x07\x00\x00\x00\x01"))  # a package for a recipe never set up
        r2 = socket.create_connection((host, 30004))
        r2.sendall(pack(MT.CONTROL_PACKAGE_SETUP_INPUTS, b"input_int_register_0,no_such_input"))
        kind, body = read_message(r2)
        assert kind == MT.CONTROL_PACKAGE_SETUP_INPUTS and body == b"\x01INT32,NOT_FOUND"
        r2.sendall(pack(MT.DATA_PACKAGE, b"\x01\x00\x00\x00\x01" + b"\x00" * 4))  # refused recipe: ignored
        time.sleep(0.3)
        assert _serving(host) == "Robotmode: RUNNING"  # still serving
        for c in (d, s, r, r2):
            c.close()
        time.sleep(0.2)
        assert sim.controller.in_int[0] == 0  # nothing of the refused recipe was applied
    lines = [r.getMessage() for r in caplog.records]
    assert any("longer than 65536" in x for x in lines)
    assert any("program nonsense received" in x for x in lines)
    assert any("recipe 7, which was never set up" in x for x in lines)
    assert any("input recipe 1 refused: no_such_input (NOT_FOUND)" in x for x in lines)


CLIENT = """
import sys, rtde_control
c = rtde_control.RTDEControlInterface(sys.argv[1])
print("connected", flush=True)
c.moveJ([1.5, -1.5708, 1.5708, -1.5708, -1.5708, 0.0], 0.3, 0.3)  # 5 s: killed on the way
"""


@pytest.mark.slow
@pytest.mark.realtime  # moves at the controller's clock rate (see test_sim_controller)
def test_a_client_killed_mid_move_and_a_second_client():
    pytest.importorskip("rtde_control", reason="ur_rtde is installed by .ci/run (extra 'ur')")
    import rtde_control
    import rtde_receive

    host = free_loopback_host()
    with SimulatorProcess(model="ur5e", host=host):
        p = subprocess.Popen([sys.executable, "-c", CLIENT, host], stdout=subprocess.PIPE, text=True)
        assert p.stdout.readline().strip() == "connected"
        time.sleep(0.5)
        p.kill()  # mid-command: the socket closes under the move
        p.wait(10)
        end = time.monotonic() + 10  # the simulator notices, stops the program and the arm
        while ask_dashboard(host, "running") != "Program running: false":
            assert time.monotonic() < end
            time.sleep(0.02)
        r = rtde_receive.RTDEReceiveInterface(host)
        c = rtde_control.RTDEControlInterface(host)  # a new client takes over: its script replaces the old
        try:
            assert c.moveJ(HOME.tolist(), 1.5, 3.0)
            end = time.monotonic() + 5  # the receive client's view may be a few packages behind
            while np.abs(np.array(r.getActualQ()) - HOME).max() > 1e-6 and time.monotonic() < end:
                time.sleep(0.01)
            np.testing.assert_allclose(r.getActualQ(), HOME, atol=1e-6)
        finally:
            c.disconnect()
            r.disconnect()
        assert _serving(host) == "Robotmode: RUNNING"


@pytest.mark.slow
@pytest.mark.realtime  # moves at the controller's clock rate (see test_sim_controller)
def test_the_readme_user_script_runs_against_framekin_sim():
    pytest.importorskip("rtde_control", reason="ur_rtde is installed by .ci/run (extra 'ur')")
    script = (ROOT / "examples" / "sim_move.py").read_text()
    assert script.split('"""', 2)[2].strip() in (ROOT / "docs" / "sim.md").read_text()  # the manual shows this file
    host = free_loopback_host()
    sim = subprocess.Popen([sys.executable, "-m", "framekin", "sim", "ur5e", "--host", host], stdout=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120  # a slow machine: the simulator starts its servers after its warm-up
        while True:
            try:
                assert _serving(host) == "Robotmode: RUNNING"
                break
            except OSError:
                assert time.monotonic() < deadline and sim.poll() is None
                time.sleep(0.1)
        out = subprocess.run(
            [sys.executable, str(ROOT / "examples" / "sim_move.py"), host],
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        sim.terminate()
        sim.wait(10)
    assert out.returncode == 0, out.stderr
    assert "Robotmode: RUNNING | Safetystatus: NORMAL" in out.stdout
    tcp = [float(x) for x in out.stdout.split("TCP: [")[1].split("]")[0].split(",")]
    from frames.rotations import matrix_to_pose
    from kinematics import ur

    expect = matrix_to_pose(ur.model("ur5e").fk(HOME))
    np.testing.assert_allclose(tcp, expect - [0, 0, 0.1, 0, 0, 0], atol=1e-4)  # printed to 4 decimals


@pytest.mark.slow
def test_a_simulator_process_ends_when_its_parent_is_killed():
    # A test run killed by a timeout must not leave simulators behind: each would take a core's
    # share and slow every later run. The parent hard-exits without stopping its simulator.
    host = free_loopback_host()
    code = (
        "import os, sys\n"
        "from drivers.sim.simulator import SimulatorProcess\n"
        f"p = SimulatorProcess(model='ur5e', host={host!r}).start()\n"
        "print(p._proc.pid, flush=True)\n"
        "os._exit(0)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30, cwd=ROOT)
    pid = int(out.stdout.split()[0])
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and Path(f"/proc/{pid}").exists():
        state = Path(f"/proc/{pid}/stat").read_text().split()[2] if Path(f"/proc/{pid}/stat").exists() else "X"
        if state == "Z":  # exited, waiting for its reaper
            break
        time.sleep(0.1)
    alive = Path(f"/proc/{pid}/stat").exists() and Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    assert not alive, f"the orphaned simulator (pid {pid}) still runs 5 s after its parent died"
    with pytest.raises(OSError):
        socket.create_connection((host, 29999), timeout=1).close()


@pytest.mark.slow
def test_a_simulator_whose_port_is_taken_says_so_at_once():
    host = free_loopback_host()
    with socket.socket() as squatter:
        squatter.bind((host, 30004))
        squatter.listen()
        with pytest.raises(RuntimeError, match=rf"simulated controller on {host}:30004 exited on start \(code 1\)"):
            SimulatorProcess(model="ur5e", host=host).start()  # not after the 120 s start timeout
