"""UR calibration.conf: parsed, applied as DH deltas (checked by an independent DH product), IK still exact."""

import numpy as np
import pytest

from frames.rotations import pose_error
from kinematics import ur
from kinematics.errors import KinematicsError

CAL = """# written by the controller
[mounting]
delta_theta = [ 1.2e-05, -0.00031, 0.00042, -0.00011, 2.1e-05, 0.0 ]
delta_a = [ 0.00012, 0.0009, 0.0011, 1.1e-05, -4.2e-05, 0.0 ]
delta_d = [ 0.00021, 23.4561, -23.4533, -0.0027, 0.00013, 0.0 ]
delta_alpha = [ -0.0002, 0.00015, -0.0003, 0.0001, 2.2e-05, 0.0 ]
joint_checksum = [ -1, -1, -1, -1, -1, -1 ]
"""


def dh(d, a, alpha, theta):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def test_parse_and_apply(tmp_path, rng):
    p = tmp_path / "calibration.conf"
    p.write_text(CAL)
    cal = ur.read_calibration(p)
    assert cal.delta_d[1] == 23.4561 and cal.delta_theta[2] == 0.00042
    r = ur.model("ur5e", calibration=p)
    d = np.array([0.1625, 0, 0, 0.1333, 0.0997, 0.0996]) + cal.delta_d
    a = np.array([0, -0.425, -0.3922, 0, 0, 0]) + cal.delta_a
    al = np.array([np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0]) + cal.delta_alpha
    for q in rng.uniform(-3, 3, size=(10, 6)):
        ref = np.eye(4)
        for i in range(6):
            ref = ref @ dh(d[i], a[i], al[i], q[i] + cal.delta_theta[i])
        np.testing.assert_allclose(r.fk(q), ref, atol=1e-12)
    # The large delta_d cancel: calibrated and nominal arms differ by millimetres only.
    dp, _ = pose_error(r.fk(np.zeros(6)), ur.model("ur5e").fk(np.zeros(6)))
    assert 1e-4 < dp < 0.02
    # The round trip through the controller's text form.
    assert np.array_equal(ur.read_calibration(cal.to_conf()).delta_d, cal.delta_d)


def test_ik_on_calibrated_arm(rng):
    r = ur.model("ur5e", calibration=CAL)
    q = rng.uniform(-3, 3, size=(50, 6))
    T = r.fk(q)
    res = ur.ik(r, T)
    assert res.valid.any(axis=1).mean() > 0.95
    dp, dr = pose_error(r.fk(res.q), T[:, None])
    assert np.all(dp[res.valid] < 1e-10) and np.all(dr[res.valid] < 1e-10)


@pytest.mark.parametrize(
    "text, msg",
    [
        ("[other]\nx = 1\n", "no \\[mounting\\]"),
        ("[mounting]\ndelta_a = [1, 2]\n", "delta_theta"),
        (
            "[mounting]\n" + "".join(f"{k} = [1,2,3]\n" for k in ("delta_theta", "delta_a", "delta_d", "delta_alpha")),
            "six",
        ),
    ],
)
def test_bad_files(text, msg):
    with pytest.raises(KinematicsError, match=msg):
        ur.read_calibration(text)


def _with(key: str, line: str) -> str:
    return "\n".join(line if ln.startswith(key + " =") else ln for ln in CAL.splitlines()) + "\n"


@pytest.mark.parametrize(
    "text, msg",
    [
        # a repeated key: configparser would keep the last (the tool moves 10 mm without a word)
        (
            CAL.replace("delta_alpha", "delta_a = [ 0.01, 0, 0, 0, 0, 0 ]\ndelta_alpha", 1),
            "line 6: delta_a appears twice",
        ),
        (CAL + "[mounting]\ndelta_a = [0, 0, 0, 0, 0, 0]\n", "line 8: section \\[mounting\\] appears twice"),
        (
            _with("delta_d", "delta_d = [1e308, 0, 0, 0, 0, 0]"),
            "line 5: delta_d\\[0\\] = 1e\\+308 is beyond physical sense",
        ),
        (_with("delta_theta", "delta_theta = [0, 0, 0.2, 0, 0, 0]"), "line 3: delta_theta\\[2\\] = 0.2"),
        (_with("delta_a", "delta_a = [0, -0.15, 0, 0, 0, 0]"), "line 4: delta_a\\[1\\]"),
        (_with("delta_d", "delta_d = [0, 23.4, -23.2, 0, 0, 0]"), "line 5: delta_d\\[1:4\\].*sum"),
        (_with("delta_d", "delta_d = [0, 2e3, -2e3, 0, 0, 0]"), "line 5: delta_d\\[1:4\\].*each"),
        (_with("delta_alpha", "delta_alpha = [0, 0, 0, 0, 0, inf]"), "line 6"),
    ],
)
def test_calibration_values_beyond_sense_or_repeated_are_refused_with_their_line(text, msg):
    with pytest.raises(KinematicsError, match=msg):
        ur.read_calibration(text)
