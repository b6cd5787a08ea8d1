"""Pictures of robots, checked by their pixels at FK-projected points (kinematics.viz.plot)."""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames.viz.plot import screenshot, world_to_pixel  # noqa: E402
from kinematics import ur  # noqa: E402
from kinematics.viz.plot import plot_robot  # noqa: E402


def _orange_near(img, rc, radius=4):
    r, c = rc
    patch = img[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1].reshape(-1, 3).astype(int)
    return bool(np.any((patch[:, 0] > patch[:, 2] + 60) & (patch[:, 1] > patch[:, 2] + 20)))


@pytest.mark.slow
def test_robot_picture_links_at_fk_points(tmp_path):
    r = ur.model("ur5e")
    q = np.array([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0])
    pl = plot_robot(r, q, off_screen=True, window_size=(480, 360), labels=False)
    pl.camera_position = [(2.0, -2.5, 1.5), (-0.3, -0.1, 0.4), (0, 0, 1)]
    img = screenshot(pl, tmp_path / "arm.png")
    assert img.shape == (360, 480, 3)
    # the middle of the upper arm and of the forearm, from FK (hand DH checked elsewhere)
    p1, p2, p3 = (r.fk(q, frame=f)[:3, 3] for f in ("link1", "link2", "link3"))
    for a, b in ((p1, p2), (p2, p3)):
        assert _orange_near(img, world_to_pixel(pl, 0.5 * (a + b))), (a, b)
    pl.close()


@pytest.mark.slow
def test_animation_frame_count(tmp_path):
    from PIL import Image

    from kinematics.viz.plot import animate

    r = ur.model("ur3e")
    traj = np.linspace(np.zeros(6), [0.5, -1.0, 1.0, 0.0, 0.5, 0.0], 5)
    n = animate(r, traj, tmp_path / "a.gif", window_size=(160, 120))
    assert n == 5
    im = Image.open(tmp_path / "a.gif")
    assert im.n_frames == 5 and im.size == (160, 120)
    im.seek(0)
    first = np.asarray(im.convert("RGB")).astype(int)
    im.seek(4)
    last = np.asarray(im.convert("RGB")).astype(int)
    assert np.abs(first - last).sum() > 0  # the arm moved


@pytest.mark.slow
def test_map_picture(tmp_path):
    from PIL import Image

    from kinematics import workspace as ws

    m = ws.reachability(ur.model("ur3e"), samples=5000, voxel=0.1)
    pl = m.plot(tmp_path / "map.png", window_size=(300, 200))
    pl.close()
    im = np.asarray(Image.open(tmp_path / "map.png").convert("RGB")).astype(int)
    assert im.shape == (200, 300, 3) and im.std() > 5


@pytest.mark.slow
def test_lines_style_draws_a_stick_figure(tmp_path):
    r = ur.model("ur5e")
    q = np.array([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0])
    pl = plot_robot(r, q, off_screen=True, window_size=(480, 360), labels=False, style="lines")
    pl.camera_position = [(2.0, -2.5, 1.5), (-0.3, -0.1, 0.4), (0, 0, 1)]
    img = screenshot(pl, tmp_path / "lines.png")
    p1, p2, p3 = (r.fk(q, frame=f)[:3, 3] for f in ("link1", "link2", "link3"))
    for a, b in ((p1, p2), (p2, p3)):  # the link lines pass the FK-projected midpoints
        assert _orange_near(img, world_to_pixel(pl, 0.5 * (a + b)), radius=3), (a, b)
    dark = ((img < 90).all(-1)).sum()  # the solid style's joint-axis arrows are dark grey; lines have none
    pl.close()
    pl = plot_robot(r, q, off_screen=True, window_size=(480, 360), labels=False)
    pl.camera_position = [(2.0, -2.5, 1.5), (-0.3, -0.1, 0.4), (0, 0, 1)]
    dark_solid = ((screenshot(pl, tmp_path / "solid.png") < 90).all(-1)).sum()
    pl.close()
    assert dark < dark_solid
    with pytest.raises(Exception, match="style"):
        plot_robot(r, q, off_screen=True, style="mesh")
