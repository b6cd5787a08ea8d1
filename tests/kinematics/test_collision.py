"""Cells and collision: primitives against coal, the UR capsule model by hand, scenes, paths."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from frames import UnknownFrameError, backend, translation
from kinematics import ur
from kinematics.collision import Box, Capsule, CollisionError, Cylinder, HalfSpace, Mesh, Scene, Sphere
from kinematics.collision.primitives import BOX, CAPSULE, HALFSPACE, SPHERE, pair_distance
from kinematics.collision.queries import pair_distances

coal = pytest.importorskip("coal", reason="coal comes with the test extra (pin)")
KINDS = [SPHERE, CAPSULE, BOX, HALFSPACE]


def _poses(rng, n, spread=0.6):
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    T[:, :3, 3] = rng.uniform(-spread, spread, (n, 3))
    return T


def _params(rng, kind, n):
    if kind == SPHERE:
        return np.c_[rng.uniform(0.02, 0.3, n), np.zeros((n, 2))]
    if kind == CAPSULE:
        return np.c_[rng.uniform(0.02, 0.2, n), rng.uniform(0.0, 0.4, n), np.zeros(n)]
    if kind == BOX:
        return rng.uniform(0.02, 0.3, (n, 3))
    return np.zeros((n, 3))


def _coal_shape(kind, p):
    return {
        SPHERE: lambda: coal.Sphere(p[0]),
        CAPSULE: lambda: coal.Capsule(p[0], 2 * p[1]),
        BOX: lambda: coal.Box(*(2 * p)),
        HALFSPACE: lambda: coal.Halfspace(np.array([0, 0, 1.0]), 0.0),
    }[kind]()


def _coal_distance(ka, Ta, pa, kb, Tb, pb):
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.enable_signed_distance = True
    A, B = coal.Transform3s(Ta[:3, :3], Ta[:3, 3]), coal.Transform3s(Tb[:3, :3], Tb[:3, 3])
    return coal.distance(_coal_shape(ka, pa), A, _coal_shape(kb, pb), B, req, res)


@pytest.mark.parametrize(
    "ka,kb", [(a, b) for i, a in enumerate(KINDS) for b in KINDS[i:] if (a, b) != (HALFSPACE, HALFSPACE)]
)
def test_primitive_signed_distances_agree_with_coal(ka, kb):
    rng = np.random.default_rng(ka * 10 + kb)
    n = 600
    Ta, Tb, pa, pb = _poses(rng, n), _poses(rng, n), _params(rng, ka, n), _params(rng, kb, n)
    d, wa, wb = pair_distance(ka, Ta, pa, kb, Tb, pb)
    ref = np.array([_coal_distance(ka, Ta[i], pa[i], kb, Tb[i], pb[i]) for i in range(n)])
    assert (ref < 0).sum() > 20 and (ref > 0).sum() > 20  # both sides of contact are exercised
    np.testing.assert_allclose(d, ref, atol=1e-9)
    apart = ref > 0
    np.testing.assert_allclose(np.linalg.norm(wa - wb, axis=-1)[apart], d[apart], atol=1e-9)


def test_compiled_core_matches_the_numpy_formulas():
    if backend.core() is None:
        pytest.skip("the numpy pass: this compares the compiled core with numpy")
    robot = ur.model("ur5e")
    s = Scene.from_robot(robot)
    s.add_obstacle("floor", HalfSpace(), pose=translation([0, 0, -0.05]))
    s.add_obstacle("post", Box((0.1, 0.2, 1.0)), pose=translation([0.4, 0.2, 0.5]))
    s.add_obstacle("ball", Sphere(0.1), pose=translation([-0.3, 0.3, 0.4]))
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (500, 6))
    d = pair_distances(s, q)
    with backend.numpy_backend():
        d_np = pair_distances(s, q)
        hit_np = s.in_collision(q)
    np.testing.assert_allclose(d, d_np, atol=1e-15, rtol=0)
    np.testing.assert_array_equal(s.in_collision(q), hit_np)
    np.testing.assert_array_equal(hit_np, (d_np <= 0).any(-1))


def test_ur5e_capsules_distance_worked_by_hand():
    robot = ur.model("ur5e")
    s = Scene.from_robot(robot)
    # at q = 0 the upper arm runs from the shoulder (0, 0, d1) to the elbow (a2, 0, d1)
    s.add_obstacle("ball", Sphere(0.05), pose=translation([-0.2, 0.0, 0.1625 + 0.3]))
    big = 0.11 * 0.425  # the shoulder and elbow radius
    d, W = pair_distances(s, np.zeros(6), witnesses=True)
    rows = [k for k, n in enumerate(s.compiled().names) if "ball" in n]
    k = min(rows, key=lambda r: d[r])
    assert s.compiled().names[k] == ("link2", "ball")
    assert d[k] == pytest.approx(0.3 - 0.05 - big, abs=1e-12)
    np.testing.assert_allclose(W[k, 1], [-0.2, 0.0, 0.1625 + 0.25], atol=1e-12)  # on the ball, below its centre
    np.testing.assert_allclose(W[k, 0], [-0.2, 0.0, 0.1625 + big], atol=1e-12)  # on the upper arm, above its axis


def test_capsule_model_touches_nothing_at_home_and_folds_into_itself():
    robot = ur.model("ur5e")
    s = Scene.from_robot(robot)
    home = np.array([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0])
    assert not s.in_collision(home)
    folded = np.array([0, -np.pi / 2, 0, 0, 0, 0])  # the wrist reaches back down over the shoulder
    folded[2] = np.deg2rad(160)
    assert s.in_collision(folded) == bool(s.colliding_pairs(folded))


def test_batched_queries_keep_the_leading_shape_and_agree():
    s = Scene.from_robot(ur.model("ur5e"))
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (4, 5, 6))
    hit = s.in_collision(q)
    res = s.distance(q)
    assert hit.shape == (4, 5) and res.distance.shape == (4, 5) and res.points.shape == (4, 5, 2, 3)
    np.testing.assert_array_equal(hit, res.distance <= 0)
    for idx in np.ndindex(4, 5):
        assert bool(s.colliding_pairs(q[idx])) == hit[idx]


def test_two_arms_side_by_side_see_each_other():
    robot = ur.model("ur5e")
    s = Scene()
    s.add_robot(robot, pose=translation([-0.4, 0, 0]), prefix="a/")
    s.add_robot(robot, pose=translation([0.4, 0, 0]), prefix="b/")
    s.tree.add_frame("camera", "world", translation([0, 0, 2]))
    assert s.dof == 12 and s.joint_names[6] == "b/shoulder_pan_joint"
    # both arms stretched along +x: a's forearm runs through b's base column
    q = np.zeros(12)
    q[0], q[6] = np.pi, np.pi
    pairs = s.colliding_pairs(q)
    assert any(a.startswith("a/") and b.startswith("b/") for a, b in pairs)
    q_apart = q.copy()
    q_apart[0], q_apart[6] = 0.0, np.pi  # a reaches to -x, b to +x
    assert not s.in_collision(q_apart)
    joints = {n: v for n, v in zip(s.joint_names, q_apart)}
    expected = translation([0, 0, -2]) @ translation([-0.4, 0, 0]) @ robot.fk(q_apart[:6])
    np.testing.assert_allclose(s.tree.lookup("camera", "a/tool0", joints=joints), expected, atol=1e-14)


def test_allow_and_forbid_change_the_checked_pairs():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("ball", Sphere(0.05), pose=translation([-0.2, 0.0, 0.1625]))  # inside the upper arm
    assert s.colliding_pairs(np.zeros(6)) == {("link2", "ball")}
    s.allow("link2", "ball")
    assert not s.in_collision(np.zeros(6))
    n = len(s.active_pairs())
    s.forbid("link2", "link3")  # adjacent: allowed by default
    assert len(s.active_pairs()) == n + 1


def test_cylinders_go_through_coal():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("pillar", Cylinder(0.05, 1.0), pose=translation([-0.2, 0.4, 0.5]))
    d = pair_distances(s, np.zeros(6))
    rows = [k for k, n in enumerate(s.compiled().names) if "pillar" in n]
    k = min(rows, key=lambda r: d[r])
    # the upper arm's axis (y = 0, z = d1) passes 0.4 m from the pillar's axis (x = -0.2)
    assert s.compiled().names[k] == ("link2", "pillar")
    assert d[k] == pytest.approx(0.4 - 0.05 - 0.11 * 0.425, abs=1e-6)


@pytest.mark.slow
@pytest.mark.heavy  # thousands of rounds: minutes on the numpy path (CI runs it on the compiled one)
def test_check_path_misses_nothing_a_dense_sweep_finds():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("floor", HalfSpace(), pose=translation([0, 0, -0.01]))
    s.add_obstacle("post", Box((0.1, 0.1, 1.0)), pose=translation([0.45, 0.3, 0.5]))
    rng = np.random.default_rng(3)
    free = []
    while len(free) < 120:
        q = rng.uniform(-np.pi, np.pi, (2000, 6))
        free.extend(q[~s.in_collision(q)])
    q0, q1 = np.array(free[:60]), np.array(free[60:120])
    hits = dense_queries = path_queries = 0
    for a, b in zip(q0, q1):
        res = s.check_path(np.stack([a, b]))
        path_queries += res.queries
        steps = int(np.ceil(np.abs(b - a).max() / 0.002)) + 1  # 2 mrad: the dense reference
        ss = np.linspace(0, 1, steps)
        dense = s.in_collision(a + ss[:, None] * (b - a))
        dense_queries += steps
        if dense.any():
            hits += 1
            assert not res.ok and res.first <= ss[np.argmax(dense)] + 1e-12
            assert res.pair in s.compiled().names
    assert hits >= 5
    assert dense_queries >= 5 * path_queries


def test_check_path_reports_the_first_contact_in_waypoint_units():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("ball", Sphere(0.05), pose=translation([0.0, 0.3, 0.1625]))  # at shoulder height, 0.3 m out on +y
    home, swing = np.zeros(6), np.array([-np.pi / 2, 0, 0, 0, 0, 0])  # the stretched arm turns from -x to +y
    res = s.check_path(np.stack([home, home, swing]))
    # by hand: the upper arm's axis passes 0.3·sin(δ) from the ball's centre, δ the angle still to go;
    # contact at 0.3·sin(δ) = 0.05 + radius, i.e. at s = 1 − δ/(π/2) along the second segment
    delta = np.arcsin((0.05 + 0.11 * 0.425) / 0.3)
    assert not res.ok and res.pair == ("link2", "ball")
    assert res.first == pytest.approx(1 + 1 - delta / (np.pi / 2), abs=1e-3)
    assert res.first <= 1 + 1 - delta / (np.pi / 2)  # never after the contact
    assert s.check_path(np.stack([home, home])).ok


def test_bad_input_names_the_item(tmp_path):
    junk = tmp_path / "part.stl"
    junk.write_bytes(b"\x00\x01 not a mesh")
    with pytest.raises(CollisionError, match="part.stl"):
        Mesh(str(junk))
    with pytest.raises(CollisionError, match="Box size"):
        Box((0.1, -1, 0.1))
    with pytest.raises(CollisionError, match="Sphere radius"):
        Sphere(float("nan"))
    with pytest.raises(CollisionError, match="no such file"):
        Mesh("/nonexistent/part.stl")
    s = Scene.from_robot(ur.model("ur5e"))
    q = np.zeros(6)
    q[2] = np.nan
    with pytest.raises(CollisionError, match="elbow_joint"):
        s.in_collision(q)
    with pytest.raises(CollisionError, match=r"\(\.\.\., 6\)"):
        s.in_collision(np.zeros(5))
    with pytest.raises(CollisionError, match="no shape belongs to 'tabel'"):
        s.allow("link2", "tabel")
    with pytest.raises(UnknownFrameError):
        s.add_obstacle("post", Box((1, 1, 1)), parent="tabel")
    assert "post" not in s.tree


def test_the_cells_page_runs_as_written():
    import pathlib
    import re

    page = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "cells.md").read_text()
    ns: dict = {}
    exec(compile(re.search(r"```python\n(.*?)```", page, re.S).group(1), "docs/cells.md", "exec"), ns)
    cell = ns["cell"]
    assert cell.dof == 12 and cell.in_collision(ns["q"]).shape == (1000,)
    assert cell.in_collision(ns["q"][0]) == bool(cell.colliding_pairs(ns["q"][0]))


def test_save_and_load_give_the_same_answers(tmp_path):
    robot = ur.model("ur5e", tcp_offset=[0, 0, 0.1, 0, 0, 0])
    s = Scene()
    s.tree.add_frame("table", "world", translation([0, 0, 0.75]))
    s.add_obstacle("top", Box((1.2, 0.8, 0.04)), parent="table", pose=translation([0, 0, -0.02]))
    s.add_robot(robot, parent="table", prefix="arm/")
    s.tree.add_frame("gripper", "arm/tool0", translation([0, 0, 0.05]))
    s.add_geometry("gripper", Sphere(0.04))
    s.add_obstacle("post", Capsule(0.05, 0.8), pose=translation([0.5, 0.3, 1.2]))
    s.allow("arm/link6", "gripper")
    s.save(tmp_path / "cell.json")
    t = Scene.load(tmp_path / "cell.json")
    assert t.compiled().names == s.compiled().names and t.joint_names == s.joint_names
    q = np.random.default_rng(2).uniform(-np.pi, np.pi, (300, 6))
    np.testing.assert_array_equal(pair_distances(t, q), pair_distances(s, q))
    assert s.in_collision(q).any() and (~s.in_collision(q)).any()
    (tmp_path / "bad.json").write_text(
        '{"format": "framekin-scene", "root": "world", "frames": [], "robots": [{"parent": "tabel"}]}'
    )
    with pytest.raises(CollisionError, match="scene file"):
        Scene.load(tmp_path / "bad.json")
    (tmp_path / "cut.json").write_text((tmp_path / "cell.json").read_text()[:100])
    with pytest.raises(CollisionError, match="cut.json"):
        Scene.load(tmp_path / "cut.json")


def test_ik_flags_the_branches_that_collide():
    robot = ur.model("ur5e")
    s = Scene.from_robot(robot)
    s.add_obstacle("floor", HalfSpace(), pose=translation([0, 0, -0.01]))
    T = robot.fk(np.array([0.86, -1.45, -2.88, -3.04, 1.97, 2.59]))  # a free configuration; 3 of its 8 branches are
    res = ur.ik(robot, T, scene=s)
    assert res.valid.sum() == 8
    expected = ~s.in_collision(res.q)  # each branch on its own
    np.testing.assert_array_equal(res.free, res.valid & expected)
    assert 0 < res.free.sum() < 8  # some branches reach below the floor, some do not
    near = ur.ik_nearest(robot, T, res.q[~res.free][0], scene=s)
    assert near is not None and not s.in_collision(near)
    num = robot.ik(T, q0=res.q[res.free][0], scene=s)
    assert num.success and num.free
    with pytest.raises(CollisionError, match="alone"):
        two = Scene()
        two.add_robot(robot, prefix="a/")
        two.add_robot(robot, prefix="b/")
        ur.ik(robot, T, scene=two)


def test_reachability_counts_only_collision_free_samples():
    from kinematics import workspace as ws

    robot = ur.model("ur5e")
    s = Scene.from_robot(robot)
    s.add_obstacle("floor", HalfSpace(), pose=translation([0, 0, -0.01]))
    m = ws.reachability(robot, samples=20_000, voxel=0.1, seed=3, chunk=5_000, scene=s)
    q = np.concatenate([ws.sample_joints(robot, 5_000, 3, i) for i in range(4)])  # the same samples
    free = q[~s.in_collision(q)]
    ref = ws.reachability(robot, q=free, voxel=0.1)
    np.testing.assert_array_equal(m.counts, ref.counts)
    assert m.counts.sum() + m.outside == len(free) < len(q)
    pytest.importorskip("dask", reason="the dask extra is installed by .ci/run")
    lazy = ws.reachability(robot, samples=20_000, voxel=0.1, seed=3, chunk=5_000, scene=s, use_dask=True)
    np.testing.assert_array_equal(lazy.compute().counts, m.counts)  # the scene travels to the workers


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_yes_no_answers_agree_with_the_distances(margin):
    # in_collision's early exit takes shortcuts (boxes by the separating axis test alone, capsules by
    # squared distances); each answer must still be "some checked pair is within margin"
    robot = ur.model("ur5e")
    s = Scene()
    s.add_robot(robot, geometry="none")
    for k, size in enumerate([(0.1, 0.1, 0.2), (0.45, 0.1, 0.1), (0.4, 0.09, 0.09), (0.08, 0.08, 0.12)]):
        s.add_geometry(f"link{k + 2}", Box(size), translation([0.2 if k in (1, 2) else 0, 0, 0]))
    for k in (5, 6):
        s.add_geometry(f"link{k}", Capsule(0.04, 0.1))
    s.add_obstacle("post", Box((0.1, 0.1, 1.0)), pose=translation([0.3, 0.3, 0.5]) @ np.diag([1.0, 1, 1, 1]))
    s.add_obstacle("ball", Sphere(0.1), pose=translation([-0.4, 0.0, 0.4]))
    q = np.random.default_rng(7).uniform(-np.pi, np.pi, (3000, 6))
    hit = s.in_collision(q, margin)
    ref = (pair_distances(s, q) <= margin).any(-1)
    assert 0.05 < hit.mean() < 0.95
    np.testing.assert_array_equal(hit, ref)


def test_moving_an_obstacle_through_the_tree_is_seen():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("ball", Sphere(0.05), pose=translation([-0.2, 0.0, 0.1625]))  # inside the upper arm
    assert s.in_collision(np.zeros(6))
    s.tree.set_pose("ball", translation([-0.2, 0.0, 1.5]))  # an edit of the tree, not of the scene
    assert not s.in_collision(np.zeros(6))


def _ball_on_the_tool():
    """A UR5e without geometry but a ball of radius 0.05 on link6; q = 0 and the ball's centre there."""
    robot = ur.model("ur5e")
    s = Scene()
    s.add_robot(robot, geometry="none")
    s.add_geometry("link6", Sphere(0.05))
    q = np.zeros(6)
    return s, q, robot.fk(q, "link6")[:3, 3]


@pytest.mark.parametrize("convex", [False, True])
def test_a_ball_in_a_notch_touches_the_hull_only(tmp_path, convex):
    # a U of three boxes (pillars x in +-[0.1, 0.3], a bar below, y in +-0.1) with a ball of radius
    # 0.05 on the tool at the notch's centre: 0.05 from either pillar's inner face (worked by hand),
    # inside the U's hull; the hull shortcut of in_collision must not see the hull as the mesh
    trimesh = pytest.importorskip("trimesh")
    parts = [trimesh.creation.box(extents=(0.2, 0.2, 0.5), transform=translation([x, 0.0, 0.25])) for x in (-0.2, 0.2)]
    parts.append(trimesh.creation.box(extents=(0.6, 0.2, 0.1), transform=translation([0.0, 0.0, 0.05])))
    path = tmp_path / "u.stl"
    trimesh.util.concatenate(parts).export(path)
    s, q, centre = _ball_on_the_tool()
    s.add_obstacle("u", Mesh(path, convex=convex), pose=translation(centre - [0.0, 0.0, 0.35]))
    assert bool(s.in_collision(q)) == convex
    if not convex:
        assert s.distance(q).distance == pytest.approx(0.05, abs=1e-6)
        assert s.in_collision(q, margin=0.051) and not s.in_collision(q, margin=0.049)


def test_a_flat_mesh_works_as_triangles_and_is_refused_as_a_hull(tmp_path):
    # a 1 m square plate (two triangles) 0.2 m under a ball of radius 0.05 on the tool: 0.15 m apart
    # (worked by hand); as convex=True it has no hull with a volume (coal's qhull would crash on it)
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "plate.stl"
    trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]]).export(path)
    s, q, centre = _ball_on_the_tool()
    s.add_obstacle("plate", Mesh(path), pose=translation(centre - [0.5, 0.5, 0.2]))
    assert s.distance(q).distance == pytest.approx(0.15, abs=1e-9)
    assert not s.in_collision(q) and s.in_collision(q, margin=0.16)
    with pytest.raises(CollisionError, match="plate.stl.*one plane"):
        Mesh(path, convex=True)
