"""Every picture frames what it draws: the content's bounding box fills at least half the frame
(or of each panel), and nothing touches the edges.

"Content" is every pixel that differs from the background colour; the box is measured on the
screenshot itself, so it checks what a reader sees, whatever the code meant to draw.
"""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames import FrameTree, rot_z, translation  # noqa: E402
from frames.viz.labels import label_boxes  # noqa: E402
from frames.viz.plot import plot_trajectory, screenshot  # noqa: E402
from kinematics import ur, workspace  # noqa: E402
from kinematics.viz.plot import animate, plot_robot  # noqa: E402
from tests.support.robot_data import example_robots  # noqa: E402

HOME = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])


def _framing(img: np.ndarray, border: int = 2) -> tuple[float, bool]:
    """(bounding-box area of the content / frame area, whether any content lies within ``border`` px of an edge)."""
    bg = img[0, 0]
    rows, cols = np.nonzero(np.any(np.abs(img.astype(int) - bg) > 12, axis=-1))
    if len(rows) == 0:
        return 0.0, False
    h, w = img.shape[:2]
    fill = (rows.max() - rows.min() + 1) * (cols.max() - cols.min() + 1) / (h * w)
    touches = rows.min() < border or cols.min() < border or rows.max() >= h - border or cols.max() >= w - border
    return float(fill), bool(touches)


def _check(img):
    fill, touches = _framing(img)
    assert fill >= 0.5, fill
    assert not touches


def test_framing_measure_by_hand():
    img = np.full((100, 200, 3), 255, np.uint8)
    img[10:80, 20:170] = 0  # 70 x 150 of 100 x 200
    assert _framing(img) == pytest.approx((70 * 150 / 20000, False))
    img[0, 100] = 0
    assert _framing(img)[1]


@pytest.mark.slow
def test_robot_and_tree_pictures_are_framed(tmp_path):
    pl = plot_robot(ur.model("ur5e"), HOME, ghosts=[np.zeros(6)], off_screen=True, window_size=(640, 480))
    _check(screenshot(pl))
    assert "pale: q = [0.00" in pl._framekin_scene["title"]
    pl.close()
    world = FrameTree("world")
    world.add_frame("table", "world", translation([0.5, 0.0, 0.75]))  # a scene well above z = 0
    world.add_frame("cam", "table", translation([0.3, 0.2, 0.5]) @ rot_z(0.4))
    pl = plot_robot(ur.model("ur5e"), HOME, base_pose=world.lookup("world", "table"), off_screen=True)
    _check(screenshot(pl))
    pl.close()


@pytest.mark.slow
def test_trajectory_triads_are_not_cut(tmp_path):
    t = np.linspace(0, 2 * np.pi, 60)
    poses = np.stack([translation([np.cos(a), np.sin(a), 0.3 * a]) @ rot_z(a) for a in t])
    pl = plot_trajectory(poses, every=6, off_screen=True, window_size=(500, 400))
    _check(screenshot(pl))
    pl.close()


@pytest.mark.slow
def test_urdf_robot_with_an_end_effector_has_its_triad_at_the_tcp(tmp_path):
    from kinematics import Robot

    root = example_robots() / "panda_description"
    urdf, srdf = root / "urdf" / "panda.urdf", root / "srdf" / "panda.srdf"
    arm = Robot.from_urdf(urdf, srdf=srdf, group="arm")
    assert arm.tool == "panda_hand_tcp" and arm.dof == 7
    pl = arm.plot(np.zeros(7), off_screen=True, window_size=(500, 400))
    _check(screenshot(pl))
    assert "panda_hand_tcp" in [name for name, _, _ in label_boxes(pl)]
    pl.close()


@pytest.mark.slow
def test_map_picture_panels_are_framed(tmp_path):
    m = workspace.reachability(ur.model("ur3e"), samples=30_000, voxel=0.05, directions=20)
    pl = m.plot(tmp_path / "map.png", window_size=(900, 450))
    img = screenshot(pl)
    w = img.shape[1]
    split = next(c for c in range(w // 3, w) if np.all(img[:, c].astype(int).sum(-1) < 3 * 240))  # the panel border
    _check(img[:, : split - 1])
    for part in (img[: img.shape[0] // 2 - 1, split + 2 :], img[img.shape[0] // 2 + 2 :, split + 2 :]):
        _check(part)
    assert "tool directions" in pl.scalar_bar.GetTitle()
    pl.close()


@pytest.mark.slow
def test_animation_says_what_moves(tmp_path):
    r = ur.model("ur5e")
    traj = np.linspace(HOME, HOME + [0.8, 0, 0, 0, 0, 0], 5)
    animate(r, traj, tmp_path / "a.gif", window_size=(320, 240), fps=10)
    from PIL import Image

    with Image.open(tmp_path / "a.gif") as im:
        _check(np.asarray(im.convert("RGB")))
