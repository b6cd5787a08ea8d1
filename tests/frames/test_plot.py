"""Pictures: checked by their pixels, not just by the file existing."""
import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames import FrameTree, translation  # noqa: E402
from frames.plot import AXIS_COLORS, check_opengl, plot_tree, screenshot, world_to_pixel  # noqa: E402
from kinematics import ur  # noqa: E402
from kinematics.plot import plot_robot  # noqa: E402


def _colour_near(img, rc, rgb, radius=3, margin=40):
    # Shading darkens the tubes, so ask for the axis' channel to dominate, not for the exact colour.
    r, c = rc
    patch = img[max(r - radius, 0): r + radius + 1, max(c - radius, 0): c + radius + 1].reshape(-1, 3).astype(int)
    k = int(np.argmax(rgb))
    others = np.delete(patch, k, axis=1).max(1)
    return bool(np.any(patch[:, k] > others + margin))


def test_opengl_is_found():
    assert check_opengl()


def test_triad_colours_at_projected_pixels(tmp_path):
    t = FrameTree()
    t.add_frame("f", "world", translation([0.2, -0.1, 0.3]))
    pl = plot_tree(t, frames=["f"], scale=1.0, labels=False, off_screen=True, window_size=(400, 300))
    pl.camera_position = [(4, 3, 5), (0.2, -0.1, 0.3), (0, 0, 1)]
    img = screenshot(pl, tmp_path / "f.png")
    assert img.shape == (300, 400, 3)
    assert (tmp_path / "f.png").stat().st_size > 1000
    assert img.std() > 5  # not blank
    o = np.array([0.2, -0.1, 0.3])
    for i in range(3):
        # Half way along axis i of the frame must show that axis' colour.
        px = world_to_pixel(pl, o + 0.5 * np.eye(3)[i])
        assert _colour_near(img, px, AXIS_COLORS[i]), (i, px, img[px])
    pl.close()


def test_left_handed_frame_looks_different(tmp_path):
    imgs = []
    for axes in (([1, 0, 0], [0, 1, 0], [0, 0, 1]), ([1, 0, 0], [0, 1, 0], [0, 0, -1])):
        t = FrameTree()
        t.add_frame("f", "world", origin=[0, 0, 0], axes=axes)
        pl = plot_tree(t, frames=["f"], scale=1.0, labels=False, off_screen=True, window_size=(300, 300))
        pl.camera_position = [(3, 2, 4), (0, 0, 0), (0, 0, 1)]
        imgs.append(screenshot(pl, tmp_path / "x.png").astype(int))
        pl.close()
    assert np.abs(imgs[0] - imgs[1]).sum(-1).astype(bool).mean() > 0.005


def test_robot_picture(tmp_path):
    r = ur.model("ur5e")
    q = np.array([0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0])
    pl = plot_robot(r, q, ghosts=[np.zeros(6)], path=np.linspace(np.zeros(6), q, 20), off_screen=True,
                    window_size=(320, 240))
    pl.camera_position = "iso"
    img = screenshot(pl, tmp_path / "arm.png")
    assert img.shape == (240, 320, 3) and img.std() > 5
    # The link colour appears (orange tubes).
    assert np.any(np.abs(img.astype(int) - (240, 160, 48)).sum(-1) < 90)
    pl.close()


def test_animation_frame_count(tmp_path):
    from PIL import Image

    from kinematics.plot import animate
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


def test_no_opengl_is_a_clear_error(monkeypatch):
    import ctypes.util

    from frames.plot import RenderingUnavailable
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    with pytest.raises(RenderingUnavailable, match="apt-get install libegl1 libgl1-mesa-dri"):
        plot_tree(FrameTree(), off_screen=True)


def test_monitor_plot(tmp_path):
    from drivers.monitor import read_monitor
    from drivers.plot import plot_monitor
    from drivers.ur import COLUMNS
    rows = [[i * 0.1, "ok" if i != 5 else "gap (disconnected)", i * 0.1] + [0.0] * 18 + [1e-3 * i, 2e-3]
            for i in range(10)]
    p = tmp_path / "m.csv"
    p.write_text(",".join(COLUMNS) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    assert len(read_monitor(p)["time"]) == 10
    img = plot_monitor(p, tmp_path / "m.png", window_size=(400, 300))
    assert img.shape == (300, 400, 3) and (tmp_path / "m.png").stat().st_size > 1000
    # The error line is drawn blue, the gap marker red.
    assert np.any((img[..., 2] > 150) & (img[..., 0] < 80)) and np.any((img[..., 0] > 150) & (img[..., 2] < 80))


def test_screenshot_of_the_last_plotter(tmp_path):
    from frames.plot import screenshot as shot
    t = FrameTree()
    t.add_frame("a", "world", translation([1, 0, 0]))
    plot_tree(t, off_screen=True, window_size=(200, 150))
    img = shot(tmp_path / "last.png")
    assert img.shape == (150, 200, 3) and (tmp_path / "last.png").exists()


def test_own_plotter_and_map_picture(tmp_path):
    from kinematics import workspace as ws
    pl = pv.Plotter(off_screen=True, window_size=(300, 200))
    pl.add_mesh(pv.Sphere(radius=0.05), color="black")
    t = FrameTree()
    t.add_frame("a", "world", translation([0.5, 0, 0]))
    assert plot_tree(t, plotter=pl) is pl  # drawn into the user's plotter
    assert screenshot(pl, tmp_path / "own.png").std() > 5
    pl.close()
    m = ws.reachability(ur.model("ur3e"), samples=5000, voxel=0.1)
    pl = m.plot(tmp_path / "map.png", window_size=(300, 200))
    pl.close()
    from PIL import Image
    im = np.asarray(Image.open(tmp_path / "map.png").convert("RGB")).astype(int)
    assert im.shape == (200, 300, 3) and im.std() > 5
