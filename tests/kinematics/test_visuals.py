"""URDF <visual> elements and mesh paths (no pyvista needed), and drawing them (pyvista).

References: scipy's Rotation for the URDF origin's fixed-axis roll-pitch-yaw, the files laid
out by hand in a temporary folder, and the published example-robot-data URDFs, whose visual
(DAE) and collision (STL) meshes of a link were made separately and must agree in size.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinematics import Robot
from kinematics.errors import URDFError
from kinematics.viz.visuals import MeshNotFoundError, resolve_mesh

URDF = """<robot name="toy">
  <material name="green"><color rgba="0.1 0.8 0.1 1"/></material>
  <link name="base"><visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.1" length="0.1"/></geometry>
    <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual></link>
  <link name="arm">
    <visual><origin xyz="0.25 0 0" rpy="0.1 0.2 0.3"/><geometry><box size="0.5 0.08 0.08"/></geometry>
      <material name="green"/></visual>
    <visual><geometry><sphere radius="0.06"/></geometry></visual>
    <visual><geometry><mesh filename="package://toy_description/meshes/tip.stl" scale="0.001"/></geometry></visual>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>
</robot>"""


def test_visuals_of_every_kind_with_origins_and_colours():
    r = Robot.from_urdf(URDF)
    kinds = [(v.link, v.kind) for v in r.visuals]
    assert kinds == [("base", "cylinder"), ("arm", "box"), ("arm", "sphere"), ("arm", "mesh")]
    cyl, box, sph, mesh = r.visuals
    assert cyl.size == (0.1, 0.1) and cyl.rgba == (0.5, 0.5, 0.5, 1.0)
    assert box.size == (0.5, 0.08, 0.08) and box.rgba == (0.1, 0.8, 0.1, 1.0)  # the named top-level material
    R = Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix()  # URDF rpy: fixed axes x, then y, then z
    np.testing.assert_allclose(box.origin[:3, :3], R, atol=1e-15)
    np.testing.assert_allclose(box.origin[:3, 3], [0.25, 0, 0])
    assert sph.size == (0.06,) and sph.rgba is None
    assert mesh.filename.endswith("tip.stl") and mesh.scale == (0.001, 0.001, 0.001)
    assert r.source_dir is None  # read from text: relative meshes resolve against mesh_path only


@pytest.mark.parametrize(
    "bad, match",
    [
        ('<box size="0.5 0.08"/>', "link 'arm' <visual> box size"),
        ('<cone radius="1"/>', "unknown geometry <cone>"),
        ('<cylinder radius="x" length="1"/>', "cylinder radius"),
    ],
)
def test_malformed_visuals_name_the_link(bad, match):
    text = URDF.replace('<box size="0.5 0.08 0.08"/>', bad)
    with pytest.raises(URDFError, match=match):
        Robot.from_urdf(text)


def test_mesh_paths_resolve_like_ros(tmp_path, monkeypatch):
    pkg = tmp_path / "ws" / "toy_description"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "tip.stl").write_text("solid x\nendsolid x\n")
    other = tmp_path / "elsewhere" / "gripper_pkg" / "m"
    other.mkdir(parents=True)
    (other / "f.obj").write_text("v 0 0 0\n")
    urdf_dir = pkg / "urdf"
    # package:// found from the URDF's own folder upwards (.../toy_description/urdf/robot.urdf)
    assert resolve_mesh("package://toy_description/meshes/tip.stl", urdf_dir) == pkg / "meshes" / "tip.stl"
    # another package through the user's search path (a folder holding the package)
    assert resolve_mesh("package://gripper_pkg/m/f.obj", urdf_dir, [tmp_path / "elsewhere"]) == other / "f.obj"
    # ... or through ROS_PACKAGE_PATH
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "elsewhere"))
    assert resolve_mesh("package://gripper_pkg/m/f.obj", None) == other / "f.obj"
    # relative to the URDF's folder, and file://
    assert resolve_mesh("../meshes/tip.stl", urdf_dir).resolve() == (pkg / "meshes" / "tip.stl").resolve()
    assert resolve_mesh(f"file://{other / 'f.obj'}", None) == other / "f.obj"
    with pytest.raises(MeshNotFoundError, match=r"'package://nope/x.stl' not found; looked in .*nope"):
        resolve_mesh("package://nope/x.stl", urdf_dir)


def _example_robot_data() -> Path:
    from robot_data import example_robots

    return example_robots()


def test_published_panda_meshes_load_and_match_their_collision_meshes():
    pytest.importorskip("trimesh", reason="meshes need the viz extra (trimesh)")
    pytest.importorskip("collada", reason="DAE meshes need pycollada (viz extra)")
    pytest.importorskip("pyvista")
    from kinematics.viz.shapes import load_mesh

    root = _example_robot_data()
    r = Robot.from_urdf(root / "panda_description/urdf/panda.urdf")
    assert [v.kind for v in r.visuals] == ["mesh"] * len(r.visuals) and len(r.visuals) == 11
    for v in r.visuals:
        if "finger" in v.filename:
            continue
        dae = resolve_mesh(v.filename, r.source_dir)
        stl = dae.parents[1] / "collision" / (dae.stem + ".stl")
        a, _ = load_mesh(dae)
        b, _ = load_mesh(stl)
        # two meshes of one link, authored separately: their bounding boxes agree within 2 cm
        np.testing.assert_allclose(np.array(a.bounds), np.array(b.bounds), atol=0.02, err_msg=v.link)


@pytest.mark.slow
def test_published_panda_is_drawn_with_its_meshes(tmp_path):
    pytest.importorskip("trimesh", reason="meshes need the viz extra (trimesh)")
    pytest.importorskip("collada", reason="DAE meshes need pycollada (viz extra)")
    pytest.importorskip("pyvista")
    from frames.viz.plot import screenshot, world_to_pixel

    root = _example_robot_data()
    r = Robot.from_urdf(root / "panda_description/urdf/panda.urdf", tool="panda_hand")
    q = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8, 0.02])  # 7 arm joints and the finger (m)
    pl = r.plot(q, off_screen=True, window_size=(500, 500), labels=False, floor=False)
    img = screenshot(pl, tmp_path / "panda.png").astype(int)
    background = img[2, 2]
    rng = np.random.default_rng(1)
    from kinematics.viz.shapes import load_mesh

    for link in ("panda_link3", "panda_link5"):  # mesh vertices, placed by FK, land on drawn pixels
        v = next(v for v in r.visuals if v.link == link)
        m, _ = load_mesh(resolve_mesh(v.filename, r.source_dir))
        T = r.fk(q, link) @ v.origin
        drawn = 0
        for p in np.asarray(m.points)[rng.choice(m.n_points, 20, replace=False)]:
            row, col = world_to_pixel(pl, T[:3, :3] @ p + T[:3, 3])
            drawn += int(np.abs(img[row, col] - background).sum() > 30)
        assert drawn >= 16, (link, drawn)  # a few may sit on the anti-aliased silhouette
    pl.close()
