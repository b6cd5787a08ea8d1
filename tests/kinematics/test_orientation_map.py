"""Reachability maps with orientation: which tool directions reach each voxel.

Checked against scipy's KD-tree (the nearest bin), a one-joint arm worked by hand (its tool
position and direction are cos/sin of the joint angle), the map without directions, and the
analytic UR IK (a voxel and direction the map claims is reached has an IK solution nearby).
"""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from kinematics import KinematicsError, Robot, ur, workspace
from kinematics.reachability_map import ReachabilityMap, direction_bins, nearest_direction


@pytest.mark.parametrize("k", [1, 7, 64, 200])
def test_bins_are_unit_spread_and_nearest_agrees_with_a_kd_tree(k):
    b = direction_bins(k)
    assert b.shape == (k, 3)
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), 1.0, atol=1e-15)
    assert np.array_equal(nearest_direction(b, b), np.arange(k))
    v = np.random.default_rng(k).normal(size=(5000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    _, ref = cKDTree(b).query(v)  # Euclidean nearest of unit vectors = largest dot product
    assert np.array_equal(nearest_direction(v, b), ref)
    if k >= 64:  # even spread: each bin's share of random directions near 1/k, every bin within ~2 bin radii
        share = np.bincount(ref, minlength=k) / len(v)
        assert share.min() > 0.25 / k and share.max() < 2.5 / k
        worst = np.arccos(np.clip(np.sum(v * b[ref], axis=1), -1, 1)).max()
        assert worst < 2.2 * np.sqrt(4 / k)  # a cap of solid angle 4π/k has radius ≈ 2/√k


def _one_joint_arm():
    # DH row (d=0, a=0.5, alpha=-π/2): tool at 0.5 (cos q, sin q, 0), its z axis Rz(q) Rx(-π/2) ẑ = (-sin q, cos q, 0)
    return Robot.from_dh([(0.0, 0.5, -np.pi / 2, 0.0)], limits=[(-np.pi, np.pi)])


@pytest.mark.slow
def test_one_joint_arm_worked_by_hand():
    robot = _one_joint_arm()
    q = np.linspace(-np.pi, np.pi, 2001, endpoint=False)[:, None]
    T = robot.fk(q)
    np.testing.assert_allclose(T[:, :3, 2], np.c_[-np.sin(q), np.cos(q), 0 * q], atol=1e-15)
    m = workspace.reachability(robot, q=q, voxel=0.1, bounds=([-1, -1, -0.5], [1, 1, 0.5]), directions=32)
    # by hand: each sample's voxel and bin, from the formulas above and the KD-tree
    p = 0.5 * np.c_[np.cos(q), np.sin(q), 0 * q]
    _, b = cKDTree(direction_bins(32)).query(np.c_[-np.sin(q), np.cos(q), 0 * q])
    vox = np.floor((p - m.lower) / 0.1).astype(int)
    want = {}
    for (i, j, l), bi in zip(vox, b):
        want.setdefault((i, j, l), set()).add(int(bi))
    counts = m.direction_counts()
    assert {tuple(x) for x in np.argwhere(counts > 0)} == set(want)
    for key, bins in want.items():
        assert counts[key] == len(bins)
        got = {int(x) for x in range(32) if m.reachable(m.lower + (np.array(key) + 0.5) * 0.1, direction_bins(32)[x])}
        assert got == bins
    assert np.array_equal(counts > 0, m.counts > 0)


@pytest.fixture(scope="module")
def ur5e_map():
    robot = ur.model("ur5e")
    return robot, workspace.reachability(robot, samples=300_000, voxel=0.1, directions=50, chunk=70_000)


@pytest.mark.slow
def test_directions_are_an_option_of_the_same_map(ur5e_map):
    robot, m = ur5e_map
    plain = workspace.reachability(robot, samples=300_000, voxel=0.1, chunk=70_000)
    assert np.array_equal(plain.counts, m.counts) and np.array_equal(plain.best, m.best)
    c = m.direction_counts()
    assert np.array_equal(c > 0, m.counts > 0) and np.all(c <= np.minimum(m.counts, 50))
    f = m.direction_fraction()
    assert f.max() <= 1.0 and f.max() > 0.8  # somewhere near the middle nearly every direction reaches
    # near the edge of reach (the shoulder sits at d1 above the base) few directions do
    centres = m.lower + (np.argwhere(m.counts > 0) + 0.5) * m.voxel
    r = np.linalg.norm(centres - [0, 0, 0.1625], axis=1)
    fr = f[m.counts > 0]
    assert fr[r > 0.95].mean() < 0.5 * fr[(r > 0.3) & (r < 0.6)].mean()


@pytest.mark.slow
def test_chunks_dask_merge_and_files_give_the_same_bits(ur5e_map, tmp_path):
    robot, m = ur5e_map
    again = workspace.reachability(robot, samples=300_000, voxel=0.1, directions=50, chunk=70_000, use_dask=True)
    assert np.array_equal(again.compute().directions, m.directions)
    q = workspace.sample_joints(robot, 40_000, seed=3)
    a = workspace.reachability(robot, q=q[:15_000], voxel=0.1, directions=50)
    b = workspace.reachability(robot, q=q[15_000:], voxel=0.1, directions=50)
    whole = workspace.reachability(robot, q=q, voxel=0.1, directions=50, chunk=7_000)
    assert np.array_equal(a.merge(b).directions, whole.directions)
    back = ReachabilityMap.load(m.save(tmp_path / "map"))
    assert back.n_directions == 50 and np.array_equal(back.directions, m.directions)
    with pytest.raises(KinematicsError, match="direction bins"):
        a.merge(workspace.reachability(robot, q=q[:10], voxel=0.1))


def _frames_with_z(z: np.ndarray, spins: np.ndarray) -> np.ndarray:
    """Rotations ``(n, s, 3, 3)`` whose z axis is each ``z (n, 3)``, spun about it by ``spins (s,)``."""
    x = np.cross(z, [0.3, 0.5, 0.8])
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    c, s = np.cos(spins)[:, None], np.sin(spins)[:, None]
    xs = c * x[:, None] + s * y[:, None]
    ys = -s * x[:, None] + c * y[:, None]
    return np.stack([xs, ys, np.broadcast_to(z[:, None], xs.shape)], axis=-1)


def _poses(z: np.ndarray, n: int, p, rng) -> np.ndarray:
    """``12 n`` tool poses ``(m, 4, 4)`` at ``p`` whose z axes are among ``z``, spun 12 ways about them."""
    R = _frames_with_z(z, np.linspace(0, 2 * np.pi, 12, endpoint=False)).reshape(-1, 3, 3)
    T = np.broadcast_to(np.eye(4), (12 * n, 4, 4)).copy()
    T[:, :3, :3] = R[rng.choice(len(R), 12 * n, replace=False)]
    T[:, :3, 3] = p
    return T


@pytest.mark.slow
def test_a_claimed_direction_has_an_analytic_ik_solution_nearby(ur5e_map):
    robot, m = ur5e_map
    bins = direction_bins(50)
    rng = np.random.default_rng(5)
    # random directions, grouped by their bin: a bin's share of the sphere
    v = rng.normal(size=(20_000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    owner = nearest_direction(v, bins)
    idx = np.argwhere(m.counts > 0)
    checked = 0
    for vox in idx[rng.choice(len(idx), 40, replace=False)]:
        lo = m.lower + vox * m.voxel
        for d in [i for i in range(50) if m.reachable(lo + 0.5 * m.voxel, bins[i])[()]][:3]:
            # some direction of the bin, some spin about it and some point of the voxel reach: search them,
            # the bin's centre at the voxel's centre first (an unreachable pose costs the IK's full search)
            T = _poses(bins[d][None], 1, lo + 0.5 * m.voxel, rng)
            found = bool(ur.ik(robot, T).valid.any())
            T = _poses(v[owner == d][:40], 20, lo + rng.random((240, 3)) * m.voxel, rng)
            for s in range(0, len(T), 12):
                if found:
                    break
                found = bool(ur.ik(robot, T[s : s + 12]).valid.any())
            assert found, (lo, bins[d])
            checked += 1
    assert checked > 40


def test_bad_direction_arguments_are_named():
    robot = _one_joint_arm()
    with pytest.raises(KinematicsError, match="1..4096"):
        workspace.reachability(robot, samples=10, directions=-3)
    with pytest.raises(KinematicsError, match="1..4096"):
        direction_bins(True)
    m = workspace.reachability(robot, samples=100, voxel=0.1)
    with pytest.raises(KinematicsError, match="records no tool directions"):
        m.reachable([0.5, 0, 0], direction=[0, 1, 0])
    m2 = workspace.reachability(robot, samples=100, voxel=0.1, directions=8)
    with pytest.raises(KinematicsError, match="non-zero"):
        m2.reachable([0.5, 0, 0], direction=[0, 0, 0])
    with pytest.raises(KinematicsError, match="tool_z"):
        m2.add(np.zeros((1, 3)), np.ones(1))
