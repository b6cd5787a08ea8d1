"""framekin sim with a cell: a move that would collide is a protective stop before contact."""

import subprocess
import sys
import time

import numpy as np
import pytest

from drivers.sim.startup import free_loopback_host
from frames import translation
from kinematics import ur
from kinematics.collision import Box, Scene

pytestmark = pytest.mark.realtime  # a simulator's clock (see test_sim_controller)
rtde_control = pytest.importorskip("rtde_control", reason="ur_rtde is installed by .ci/run (extra 'ur')")
rtde_receive = pytest.importorskip("rtde_receive")
dashboard_client = pytest.importorskip("dashboard_client")

HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
POST = [-0.247085893109786, -0.44573735315024837, 0.5]  # 0.8 rad around the base from the home TCP


@pytest.mark.slow
def test_a_move_into_a_post_stops_before_contact(tmp_path):
    robot = ur.model("ur5e")
    cell = Scene.from_robot(robot)
    cell.add_obstacle("post", Box((0.08, 0.08, 1.0)), pose=translation(POST))
    cell.save(tmp_path / "cell.json")
    target = HOME + [1.6, 0, 0, 0, 0, 0]
    assert not cell.in_collision(HOME) and not cell.check_path(np.stack([HOME, target])).ok
    host = free_loopback_host()
    cmd = [sys.executable, "-m", "framekin", "sim", "ur5e", "--host", host, "--time-scale", "10"]
    sim = subprocess.Popen(
        [*cmd, "--scene", str(tmp_path / "cell.json")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert "controller on" in sim.stdout.readline()  # it serves
        c, r = rtde_control.RTDEControlInterface(host), rtde_receive.RTDEReceiveInterface(host)
        db = dashboard_client.DashboardClient(host)
        db.connect()
        try:
            assert c.moveJ(HOME.tolist(), 3.0, 3.0)
            assert c.moveJ(target.tolist(), 1.05, 1.4) is False
            assert db.safetystatus() == "Safetystatus: PROTECTIVE_STOP"
            time.sleep(0.1)  # the receive client's view catches up
            q = np.array(r.getActualQ())
            assert 0.05 < q[0] < 1.6 and not cell.in_collision(q)  # it moved, and stopped short of the post
            assert cell.distance(q).distance < 0.05  # ... close to it: one step before contact
        finally:
            for x in (c, r, db):
                x.disconnect()
    finally:
        sim.terminate()
        err = sim.communicate(timeout=30)[1]
    assert "protective stop" in err and "link5 vs post" in err  # the log names the pair
