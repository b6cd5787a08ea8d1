"""A scene from a published URDF and SRDF (example-robot-data's UR5, meshes) against pinocchio + coal."""

import os

import numpy as np
import pytest

from frames import FrameTree
from kinematics.collision import CollisionError, Scene

pin = pytest.importorskip("pinocchio", reason="pin is in the test extra")


def _share() -> str:
    from robot_data import example_robots

    return str(example_robots().parents[1])


@pytest.fixture(scope="module")
def ur5():
    share = _share()
    d = os.path.join(share, "example-robot-data", "robots", "ur_description")
    urdf, srdf = os.path.join(d, "urdf", "ur5_robot.urdf"), os.path.join(d, "srdf", "ur5.srdf")
    scene = Scene.from_urdf(urdf, srdf=srdf, mesh_path=[share])
    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=[share])
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, srdf)
    return scene, model, geom, urdf, srdf


def _pin_pairs(model, data, geom, gdata, q):
    pin.computeCollisions(model, data, geom, gdata, q, False)
    names = lambda i: model.frames[geom.geometryObjects[i].parentFrame].name  # noqa: E731
    return {
        frozenset((names(cp.first), names(cp.second)))
        for k, cp in enumerate(geom.collisionPairs)
        if gdata.collisionResults[k].isCollision()
    }


def test_the_same_pairs_are_checked(ur5):
    scene, model, geom, *_ = ur5
    names = lambda i: model.frames[geom.geometryObjects[i].parentFrame].name  # noqa: E731
    ref = {frozenset((names(cp.first), names(cp.second))) for cp in geom.collisionPairs}
    assert {frozenset(p) for p in scene.compiled().names} == ref


@pytest.mark.slow
def test_colliding_configurations_and_pairs_agree_with_pinocchio(ur5):
    scene, model, geom, *_ = ur5
    data, gdata = model.createData(), pin.GeometryData(geom)
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (2000, 6))  # the 2,000 configurations
    hit = scene.in_collision(q)
    ref = [_pin_pairs(model, data, geom, gdata, qi) for qi in q]
    assert sum(map(bool, ref)) >= 200  # collisions are exercised
    np.testing.assert_array_equal(hit, [bool(r) for r in ref])
    for qi, r in zip(q[:300], ref[:300]):
        assert {frozenset(p) for p in scene.colliding_pairs(qi)} == r


def test_the_bounding_boxes_before_coal_hold_every_vertex(ur5):
    from kinematics.collision.packed import bounding_boxes
    from kinematics.collision.queries import _flat, _frames, _world

    scene = ur5[0]
    pk = scene.compiled()
    boxed = bounding_boxes(pk)
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (5, 6))
    F = _frames(pk, _flat(scene, q)[0])
    Tw, Tb = _world(pk, F, 5), _world(boxed, F, 5)
    for i, shape in enumerate(pk.shapes):
        if not hasattr(shape, "vertices"):
            continue
        v = np.c_[shape.vertices, np.ones(len(shape.vertices))]
        world = v @ Tw[:, i].transpose(0, 2, 1)  # (5, m, 4): each configuration's vertices in the world
        local = np.einsum("cij,cmj->cmi", np.linalg.inv(Tb[:, i]), world)[..., :3]  # in the box's frame
        assert np.all(np.abs(local) <= boxed.params[i] + 1e-9)


@pytest.mark.slow
def test_minimum_distances_agree_with_coal_through_pinocchio(ur5):
    scene, model, geom, *_ = ur5
    data, gdata = model.createData(), pin.GeometryData(geom)
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (20, 6))
    ours = scene.distance(q).distance
    ref = []
    for qi in q:
        pin.computeDistances(model, data, geom, gdata, qi)
        ref.append(min(r.min_distance for r in gdata.distanceResults))
    np.testing.assert_allclose(ours, ref, atol=1e-4)  # the 0.1 mm (measured: 2e-9 m)


@pytest.mark.slow
def test_the_least_distance_skips_only_pairs_that_cannot_win(ur5):
    # distance() computes a mesh pair only where its box and hull bounds leave it a chance: the
    # answer must be the bits of computing every pair and taking the least
    from kinematics.collision.queries import _flat, _pair_distances

    scene = ur5[0]
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (40, 6))
    res = scene.distance(q)
    D, W = _pair_distances(scene.compiled(), _flat(scene, q)[0], True)
    k = D.argmin(1)
    assert (res.distance <= 0).any() and (res.distance > 0).any()  # both kinds of configuration
    np.testing.assert_array_equal(res.index, k)
    np.testing.assert_array_equal(res.distance, D[np.arange(40), k])
    np.testing.assert_array_equal(res.points.reshape(40, 6), W[np.arange(40), k])


@pytest.mark.slow
def test_check_path_with_meshes_skips_nothing_that_matters(ur5, monkeypatch):
    # a round of the path checker computes a mesh pair only where its bounds say it could touch or
    # set the step: with the bounds switched off (every pair computed) the steps must be the same
    # bits and the touching pairs the same; and a dense sweep (2 mrad) along real segments must
    # find no contact before the one check_path reports
    import kinematics.collision.least as least
    import kinematics.collision.queries as queries
    from kinematics.collision.path import _round
    from kinematics.collision.queries import _flat

    scene = ur5[0]
    pk = scene.compiled()
    rng = np.random.default_rng(5)
    qs = _flat(scene, rng.uniform(-np.pi, np.pi, (30, 6)))[0]
    speed = np.abs(rng.uniform(-1, 1, (30, 6))) @ pk.rate.T
    a, b = np.array(pk.pairs_list).T
    close = speed[:, a] + speed[:, b]
    d, step = _round(pk, qs, close, 1e-3)
    with monkeypatch.context() as m:
        m.setattr(queries, "_lower", lambda c, pk, F, Tw: np.full((len(Tw), len(pk.external_rows)), -np.inf))
        m.setattr(least, "hull_gap_at", lambda pk, T, row: None)
        d_all, step_all = _round(pk, qs, close, 1e-3)
    np.testing.assert_array_equal(step, step_all)
    touching = d_all.min(1) < 1e-3
    assert 0 < touching.sum() < 30
    np.testing.assert_array_equal(d.argmin(1)[touching], d_all.argmin(1)[touching])
    known = np.isfinite(d)
    np.testing.assert_array_equal(d[known], d_all[known])
    assert np.all(d_all[~known] >= 1e-3)
    free = [qi for qi in rng.uniform(-np.pi, np.pi, (40, 6)) if not scene.in_collision(qi)]
    met = 0
    for k in range(0, 20, 2):
        w = np.array([free[k], free[k + 1]])
        r = scene.check_path(w, tol=1e-3)
        steps = int(np.ceil(np.abs(w[1] - w[0]).max() / 2e-3)) + 1
        sweep = scene.in_collision(w[0] + np.linspace(0, 1, steps)[:, None] * (w[1] - w[0]))
        if sweep.any():
            met += 1
            assert not r.ok and r.first <= np.argmax(sweep) / (steps - 1) + 1e-9
    assert met >= 1  # these segments do hit something


def test_an_srdf_naming_an_unknown_link_is_refused(ur5, tmp_path):
    *_, urdf, _srdf = ur5
    bad = tmp_path / "bad.srdf"
    bad.write_text('<robot name="ur5"><disable_collisions link1="base_link" link2="shouldr_link"/></robot>')
    with pytest.raises(CollisionError, match="shouldr_link"):
        Scene.from_urdf(urdf, srdf=bad, mesh_path=[_share()])


def test_a_urdf_rooted_at_world_mounts_into_world(ur5):
    *_, urdf, _ = ur5
    from kinematics import Robot

    robot = Robot.from_urdf(urdf)
    assert robot.tree.root == "world"
    cell = FrameTree("world")
    cell.attach(robot, parent="world")
    assert cell.parent("base_link") == "world" and len(cell) == len(robot.tree)


def test_preload_loads_every_mesh_so_that_queries_read_no_file(ur5, monkeypatch, rng):
    """After Scene.preload() a query loads nothing: file reads and hull builds are switched off and
    the answers are those of a fresh scene that loads as it goes (and pinocchio's)."""
    from kinematics.collision import coal_pairs

    scene0, model, geom, urdf, srdf = ur5
    fresh = Scene.from_urdf(urdf, srdf=srdf, mesh_path=[_share()])  # its own shape objects: nothing held yet
    meshes = sum(type(g.shape).__name__ == "Mesh" for g in fresh.geometry)
    assert meshes > 0
    assert not any(id(g.shape) in coal_pairs._cache for g in fresh.geometry if type(g.shape).__name__ == "Mesh")
    assert fresh.preload() == meshes
    q = rng.uniform(-np.pi, np.pi, (40, 6))
    want = scene0.in_collision(q)

    def no_read(*a, **k):
        raise AssertionError("a query read a mesh after preload()")

    monkeypatch.setattr(coal_pairs, "_load_mesh", no_read)
    monkeypatch.setattr(coal_pairs, "_convex_hull", no_read)
    np.testing.assert_array_equal(fresh.in_collision(q), want)
    data, gdata = model.createData(), geom.createData()
    assert [bool(_pin_pairs(model, data, geom, gdata, qi)) for qi in q[:10]] == list(want[:10])
    assert fresh.preload() == meshes  # held already: nothing is loaded again
