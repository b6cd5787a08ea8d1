"""Workspace maps: manipulability against a hand formula, streaming equals one pass, dask equals numpy."""

import numpy as np
import pytest

from kinematics import Robot, ur
from kinematics import workspace as ws


def planar_2r(l1=1.0, l2=0.5):
    # A planar 2R arm: Yoshikawa's manipulability of the linear xy part is |l1·l2·sin θ2|.
    return Robot.from_dh([(0, l1, 0), (0, l2, 0)], limits=[(-np.pi, np.pi)] * 2, name="2r")


def test_manipulability_hand_formula(rng):
    r = planar_2r()
    q = rng.uniform(-3, 3, size=(100, 2))
    J = r.jacobian(q)[:, :2, :]  # vx, vy rows
    np.testing.assert_allclose(ws.manipulability(J), np.abs(1.0 * 0.5 * np.sin(q[:, 1])), atol=1e-12)
    # Non-square (3×2: vx, vy, ωz): the product of the singular values, from an SVD.
    J3 = r.jacobian(q)[:, [0, 1, 5], :]
    expect = np.prod(np.linalg.svd(J3, compute_uv=False), axis=-1)
    np.testing.assert_allclose(ws.manipulability(J3), expect, atol=1e-12)
    # Redundant (2×3, more joints than rows): again the singular values.
    J23 = np.random.default_rng(0).normal(size=(10, 2, 3))
    np.testing.assert_allclose(ws.manipulability(J23), np.prod(np.linalg.svd(J23, compute_uv=False), -1), rtol=1e-12)


def test_map_counts_and_bounds():
    r = planar_2r()
    m = ws.reachability(r, samples=20000, voxel=0.1, seed=3)
    assert m.counts.sum() + m.outside == 20000 and m.outside == 0
    c = m.centers()
    assert np.all(np.linalg.norm(c[:, :2], axis=1) <= 1.5 + 0.1)  # never beyond l1 + l2
    assert np.all(np.abs(c[:, 2]) < 0.1)  # planar
    # Tight bounds: points outside are counted, never clipped into the box.
    small = ws.reachability(r, samples=20000, voxel=0.1, seed=3, bounds=([-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]))
    assert small.outside > 0 and small.counts.sum() + small.outside == 20000


def test_streaming_equals_single_pass(tmp_path):
    r = ur.model("ur5e")
    a = ws.reachability(r, samples=30000, voxel=0.1, seed=5, chunk=7000)
    q = np.concatenate([ws.sample_joints(r, min(7000, 30000 - s), 5, i) for i, s in enumerate(range(0, 30000, 7000))])
    b = ws.reachability(r, q=q, voxel=0.1, chunk=30000)
    assert np.array_equal(a.counts, b.counts) and np.array_equal(a.best, b.best)
    a.save(tmp_path / "m.npz")
    c = ws.ReachabilityMap.load(tmp_path / "m.npz")
    assert np.array_equal(c.counts, a.counts) and c.voxel == a.voxel


def test_label_and_ik_batch(rng):
    r = ur.model("ur5e")
    q = rng.uniform(-3, 3, size=(50, 6))
    poses = ws.label(r, q)
    from frames.rotations import pose_error, pose_to_matrix

    dp, dr = pose_error(pose_to_matrix(poses), r.fk(q))
    assert dp.max() < 1e-14 and dr.max() < 1e-12
    qs, ok = ws.ik_batch(r, r.fk(q))
    assert ok.mean() >= 0.98
    # the returned q reach their targets: checked by the independent hand-multiplied UR FK
    from kinematics.ur.analytic_ik import fk_nominal

    R, p = fk_nominal(r.dh, np.ascontiguousarray(qs[ok].T))
    np.testing.assert_allclose(np.stack(p, -1), r.fk(q[ok])[:, :3, 3], atol=1e-9)
    np.testing.assert_allclose(np.stack([np.stack(row, -1) for row in R], -2), r.fk(q[ok])[:, :3, :3], atol=1e-9)


def test_voxel_indexing_by_hand():
    # a 1 m box from (-1, -1, -1) with 0.5 m voxels: 4 x 4 x 4; worked by hand
    m = ws.ReachabilityMap.empty([-1, -1, -1], [1, 1, 1], 0.5)
    pts = np.array(
        [
            [-0.99, -0.99, -0.99],  # voxel (0, 0, 0)
            [0.0, 0.0, 0.0],  # exactly on a boundary: floor -> (2, 2, 2)
            [0.74, -0.26, 0.49],  # (3, 1, 2)
            [0.74, -0.26, 0.49],  # the same voxel again, smaller w
            [1.0, 0.0, 0.0],  # upper bound is open: outside
            [-1.01, 0.0, 0.0],
        ]
    )  # outside
    m.add(pts, np.array([0.1, 0.2, 0.5, 0.3, 9.0, 9.0]))
    assert m.shape == (4, 4, 4) and m.outside == 2
    assert m.counts[0, 0, 0] == 1 and m.counts[2, 2, 2] == 1 and m.counts[3, 1, 2] == 2 and m.counts.sum() == 4
    assert m.best[3, 1, 2] == 0.5 and m.best[2, 2, 2] == 0.2
    np.testing.assert_allclose(m.centers(), [[-0.75, -0.75, -0.75], [0.25, 0.25, 0.25], [0.75, -0.25, 0.25]])


def test_fine_voxels_accumulate_sparsely():
    import tracemalloc

    r = ur.model("ur5e")
    lo, hi = ws.default_bounds(r)
    tracemalloc.start()
    part = ws._sampled_chunk_map(r, 0, 20_000, 0, lo, hi, 0.005)  # a 5 mm grid: ~1.4e8 voxels
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(part.index) <= 20_000 and part.counts.sum() + part.outside == 20_000
    assert peak < 64 * 2**20  # a dense grid per chunk would be over 1 GB


def test_grid():
    r = planar_2r()
    g = ws.grid_joints(r, 5)
    assert g.shape == (25, 2) and g.min() == -np.pi and g.max() == np.pi


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed", reason="the dask extra is installed by .ci/run")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c,
        distributed.Client(c) as cl,
    ):
        yield cl


@pytest.mark.slow
def test_dask_cluster_equals_numpy(client):
    import dask.array as da

    r = ur.model("ur5e")
    lazy = ws.reachability(r, samples=40000, voxel=0.1, seed=9, chunk=10000, use_dask=True)
    m_dask = lazy.compute()
    m_np = ws.reachability(r, samples=40000, voxel=0.1, seed=9, chunk=10000)
    assert np.array_equal(m_dask.counts, m_np.counts) and np.array_equal(m_dask.best, m_np.best)
    # A user's own chunked dask array of joint values.
    q = np.random.default_rng(1).uniform(-3, 3, size=(20000, 6))
    qd = da.from_array(q, chunks=(5000, 6))
    m1 = ws.reachability(r, q=qd, voxel=0.1).compute()
    m2 = ws.reachability(r, q=q, voxel=0.1, chunk=5000)
    assert np.array_equal(m1.counts, m2.counts) and np.array_equal(m1.best, m2.best)
    poses = ws.label(r, qd)
    assert poses.chunks[0] == (5000,) * 4
    np.testing.assert_array_equal(poses.compute(), ws.label(r, q))
