"""Collision: framekin's Scene against pinocchio + coal on the same geometry, in one run.

- example-robot-data's UR5 with its collision meshes and SRDF: ``in_collision`` and ``distance`` a configuration
  against pinocchio's ``computeCollisions`` (both through coal's meshes);
- the same UR5 with boxes (each mesh's bounding box in its link frame) instead of meshes:
  framekin's compiled primitives against pinocchio + coal's boxes;
- example-robot-data's Panda (meshes, SRDF): ``in_collision`` against ``computeCollisions``;
- the catalog UR5e as capsules, self-collision: configurations per second, batched;
- ``check_path`` on random segments: distance queries against a dense 2 mrad sweep.
"""

from __future__ import annotations

import os

import numpy as np

from bench._timing import best_interleaved


def _ur5_files():
    from importlib.metadata import distribution

    share = str(distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    d = os.path.join(share, "example-robot-data", "robots", "ur_description")
    return share, os.path.join(d, "urdf", "ur5_robot.urdf"), os.path.join(d, "srdf", "ur5.srdf")


def _pinocchio(urdf, srdf, share, boxes: bool):
    import coal
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=[share])
    if boxes:
        for g in geom.geometryObjects:
            if not hasattr(g.geometry, "vertices"):
                continue
            v = np.asarray(g.geometry.vertices())
            lo, hi = v.min(0), v.max(0)
            g.geometry = coal.Box(*(hi - lo))
            g.placement = g.placement * pin.SE3(np.eye(3), 0.5 * (lo + hi))
    geom.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geom, srdf)
    return model, model.createData(), geom, pin.GeometryData(geom)


def _box_scene(scene_meshes):
    """framekin's scene with each mesh replaced by its bounding box (the same boxes as pinocchio's)."""
    from kinematics.collision import Box, Scene

    s = Scene(scene_meshes.root)
    s.add_robot(scene_meshes.robots[0].robot, geometry="none")
    for g in scene_meshes.geometry:
        if not hasattr(g.shape, "vertices"):  # a primitive already
            s.add_geometry(g.frame, g.shape, g.pose, g.name)
            continue
        v = g.shape.vertices
        lo, hi = v.min(0), v.max(0)
        T = np.eye(4)
        T[:3, 3] = 0.5 * (lo + hi)
        s.add_geometry(g.frame, Box(tuple(hi - lo)), g.pose @ T, g.name)
    s._srdf = scene_meshes._srdf
    s._changed()
    return s


def run(quick: bool = False) -> None:
    import pinocchio as pin

    from kinematics import ur
    from kinematics.collision import Scene

    share, urdf, srdf = _ur5_files()
    n = 200 if quick else 1000
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (n, 6))
    print(f"\ncollision: example-robot-data's UR5 (SRDF), {n} random configurations, per configuration")
    for boxes in (False, True):
        scene = Scene.from_urdf(urdf, srdf=srdf, mesh_path=[share])
        if boxes:
            scene = _box_scene(scene)
        model, data, geom, gdata = _pinocchio(urdf, srdf, share, boxes)

        def pin_all(model=model, data=data, geom=geom, gdata=gdata):
            for qi in q:
                pin.computeCollisions(model, data, geom, gdata, qi, True)

        # 9 rounds: one call of the boxes takes ~0.5 ms, where the machine's phases move a best of 3 by 20%
        ours, theirs = best_interleaved([lambda scene=scene: scene.in_collision(q), pin_all], rounds=9)
        agree = np.mean(
            [
                scene.in_collision(qi) == pin.computeCollisions(model, data, geom, gdata, qi, True)
                for qi in q[: min(n, 300)]
            ]
        )
        what = "boxes " if boxes else "meshes"
        print(
            f"  {what}: framekin in_collision {ours / n * 1e6:8.2f} µs   pinocchio+coal computeCollisions "
            f"{theirs / n * 1e6:8.2f} µs   ({theirs / ours:.2f}× faster; same answer on {100 * agree:.1f}%)"
        )
        if not boxes:
            _least(scene, model, data, geom, gdata, q[: 20 if quick else 100])
    _panda(share, n)
    robot = ur.model("ur5e")
    caps = Scene.from_robot(robot)
    N = 100_000 if quick else 1_000_000
    Q = np.random.default_rng(1).uniform(-np.pi, np.pi, (N, 6))
    (t,) = best_interleaved([lambda: caps.in_collision(Q)])
    print(f"  UR5e capsules, self-collision, batched N = {N:,}: {N / t / 1e6:.2f} M configurations/s")
    _paths(caps, 50 if quick else 200)


def _panda(share: str, n: int) -> None:
    """example-robot-data's Panda with its collision meshes and SRDF (44 pairs), fingers at 2 cm."""
    import pinocchio as pin

    from kinematics.collision import Scene

    d = os.path.join(share, "example-robot-data", "robots", "panda_description")
    urdf, srdf = os.path.join(d, "urdf", "panda.urdf"), os.path.join(d, "srdf", "panda.srdf")
    scene = Scene.from_urdf(urdf, srdf=srdf, mesh_path=[share])
    model, data, geom, gdata = _pinocchio(urdf, srdf, share, False)
    q = np.random.default_rng(2).uniform(-2.5, 2.5, (n, scene.dof))
    q[:, 7:] = 0.02
    qp = np.c_[q[:, :7], np.full((n, model.nq - 7), 0.02)]  # pinocchio has both fingers

    def pin_all():
        for qi in qp:
            pin.computeCollisions(model, data, geom, gdata, qi, True)

    ours, theirs = best_interleaved([lambda: scene.in_collision(q), pin_all], rounds=5)
    hit = scene.in_collision(q)
    agree = np.mean([pin.computeCollisions(model, data, geom, gdata, qi, True) == h for qi, h in zip(qp, hit)])
    print(
        f"  Panda meshes ({len(scene.compiled().pairs_list)} pairs): framekin in_collision {ours / n * 1e6:8.2f} µs   "
        f"pinocchio+coal {theirs / n * 1e6:8.2f} µs   ({theirs / ours:.2f}× faster; same answer on {100 * agree:.1f}%)"
    )


def _least(scene, model, data, geom, gdata, q) -> None:
    """The least distance over the checked pairs: framekin's distance() against pinocchio's
    computeDistances (every pair) and the least of its results."""
    import pinocchio as pin

    def pin_least():
        out = []
        for qi in q:
            pin.computeDistances(model, data, geom, gdata, qi)
            out.append(min(r.min_distance for r in gdata.distanceResults))
        return out

    ours, theirs = best_interleaved([lambda: scene.distance(q), pin_least])
    gap = np.max(np.abs(scene.distance(q).distance - np.array(pin_least())))
    print(
        f"  meshes: framekin distance {ours / len(q) * 1e6:9.1f} µs   pinocchio+coal computeDistances + min "
        f"{theirs / len(q) * 1e6:9.1f} µs   ({theirs / ours:.2f}× faster; largest difference {gap:.1e} m)"
    )


def _paths(scene, count: int) -> None:
    from frames import translation
    from kinematics.collision import Box, HalfSpace

    scene.add_obstacle("floor", HalfSpace(), pose=translation([0, 0, -0.01]))
    scene.add_obstacle("post", Box((0.1, 0.1, 1.0)), pose=translation([0.45, 0.3, 0.5]))
    rng = np.random.default_rng(3)
    free: list = []
    while len(free) < 2 * count:
        qs = rng.uniform(-np.pi, np.pi, (4000, 6))
        free.extend(qs[~scene.in_collision(qs)])
    dense = ca = hits = missed = 0
    for a, b in zip(free[:count], free[count : 2 * count]):
        res = scene.check_path(np.stack([a, b]))
        ca += res.queries
        ss = np.linspace(0, 1, int(np.ceil(np.abs(b - a).max() / 0.002)) + 1)
        sweep = scene.in_collision(a + ss[:, None] * (b - a))
        dense += len(ss)
        hits += bool(sweep.any())
        missed += bool(sweep.any()) and res.ok
    print(
        f"  check_path, {count} random segments among a floor and a post: {hits} collide in the 2 mrad sweep, "
        f"{missed} missed, {dense / ca:.1f}× fewer distance queries than the sweep"
    )
