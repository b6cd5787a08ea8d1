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
