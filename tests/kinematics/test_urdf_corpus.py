"""Published URDFs (the example-robot-data package) against pinocchio: FK of every link and Jacobians.

Skips cleanly when either package is missing; both are in the ``test`` extra, so CI runs it.
"""

import glob
import os

import numpy as np
import pytest

from kinematics import Robot, URDFError

pin = pytest.importorskip("pinocchio")


def _corpus() -> list[str]:
    from robot_data import example_robot_data_share

    share = example_robot_data_share()
    if share is None:
        return []
    root = share / "example-robot-data" / "robots"
    return sorted(glob.glob(os.path.join(str(root), "**", "*.urdf"), recursive=True))


FILES = _corpus()
# Defects of the files themselves, refused with a clear URDFError (pinocchio loads them by ignoring the fault).
BROKEN = {"alex_psyonic_hands.urdf": "mimics unknown joint", "ur3.urdf": "defines no <link>"}


def test_the_corpus_is_there():
    if not FILES:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    assert len(FILES) >= 60


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=[os.path.basename(f) for f in FILES])
def test_fk_and_jacobian_match_pinocchio(path, rng):
    name = os.path.basename(path)
    if name in BROKEN:
        with pytest.raises(URDFError, match=BROKEN[name]):
            Robot.from_urdf(path)
        return
    robot = Robot.from_urdf(path)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    lo, hi = robot.sampling_limits()
    for q in rng.uniform(lo, hi, size=(3, robot.dof)):
        values = dict(zip(robot.joint_names, q))
        for n, j in robot.tree.joints.items():  # pinocchio treats mimic joints as independent ones
            if j.mimic is not None:
                src, m, o = j.mimic
                while n not in values:
                    values[n] = m * values[src] + o if src in values else None
                    if values[n] is None:
                        del values[n]
                        break
        qp = pin.neutral(model)
        for jid in range(1, model.njoints):
            jn, jm = model.names[jid], model.joints[jid]
            v = values[jn]
            if jm.nq == 2:  # a continuous joint: (cos, sin)
                qp[jm.idx_q : jm.idx_q + 2] = np.cos(v), np.sin(v)
            else:
                qp[jm.idx_q] = v
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, qp)
        links = [f for f in robot.tree.names if model.existFrame(f, pin.BODY)]
        ours = robot.fk_all(q, frames=links)
        for link in links:
            ref = data.oMf[model.getFrameId(link, pin.BODY)].homogeneous
            np.testing.assert_allclose(ours[link], ref, atol=1e-12, err_msg=f"{name}: {link}")
        tip = robot.tool
        if robot.dof == 0:  # pinocchio's frame Jacobian crashes on a model without joints
            assert robot.jacobian(q).shape == (6, 0)
            continue
        Jp = pin.getFrameJacobian(model, data, model.getFrameId(tip, pin.BODY), pin.LOCAL_WORLD_ALIGNED)
        Jref = np.zeros((6, robot.dof))
        col = {model.names[jid]: model.joints[jid].idx_v for jid in range(1, model.njoints)}
        for n, j in robot.tree.joints.items():
            if j.dof == 0:
                continue
            src, mult = n, 1.0
            while robot.tree.joints[src].mimic is not None:
                s2, m2, _ = robot.tree.joints[src].mimic
                src, mult = s2, mult * m2
            Jref[:, robot.joint_names.index(src)] += mult * Jp[:, col[n]]
        np.testing.assert_allclose(robot.jacobian(q), Jref, atol=1e-11, err_msg=f"{name}: jacobian of {tip}")
