"""Pictures: checked by their pixels, not just by the file existing."""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames import FrameError, FrameTree, translation  # noqa: E402
from frames.viz.plot import AXIS_COLORS, plot_tree, screenshot, world_to_pixel  # noqa: E402


def _colour_near(img, rc, rgb, radius=3, margin=40):
    # Shading darkens the tubes, so ask for the axis' channel to dominate, not for the exact colour.
    r, c = rc
    patch = img[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1].reshape(-1, 3).astype(int)
    k = int(np.argmax(rgb))
    others = np.delete(patch, k, axis=1).max(1)
    return bool(np.any(patch[:, k] > others + margin))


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


@pytest.mark.slow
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


def test_no_opengl_is_a_clear_error(monkeypatch):
    import ctypes.util

    from frames.viz.plot import RenderingUnavailable

    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)
    with pytest.raises(RenderingUnavailable, match="apt-get install libegl1 libgl1-mesa-dri"):
        plot_tree(FrameTree(), off_screen=True)


def test_screenshot_of_the_last_plotter(tmp_path):
    from frames.viz.plot import screenshot as shot

    t = FrameTree()
    t.add_frame("a", "world", translation([1, 0, 0]))
    plot_tree(t, off_screen=True, window_size=(200, 150))
    img = shot(tmp_path / "last.png")
    assert img.shape == (150, 200, 3) and (tmp_path / "last.png").exists()


def test_own_plotter_and_map_picture(tmp_path):
    pl = pv.Plotter(off_screen=True, window_size=(300, 200))
    pl.add_mesh(pv.Sphere(radius=0.05), color="black")
    t = FrameTree()
    t.add_frame("a", "world", translation([0.5, 0, 0]))
    assert plot_tree(t, plotter=pl) is pl  # drawn into the user's plotter
    assert screenshot(pl, tmp_path / "own.png").std() > 5
    pl.close()


def test_plot_trajectory_of_a_buffer(tmp_path):
    from frames import TransformBuffer
    from frames.viz.plot import plot_trajectory

    b = TransformBuffer(cache_time=None)
    t = np.linspace(0, 2, 21)
    b.set_transform("world", "robot", translation(np.c_[t, 0 * t, 0 * t]), t)  # 1 m/s along x
    pl = plot_trajectory(
        b, "robot", "world", times=np.linspace(0, 2, 21), every=10, scale=0.3, off_screen=True, window_size=(400, 300)
    )
    pl.camera_position = [(1.0, -4.0, 3.0), (1.0, 0.0, 0.0), (0, 0, 1)]
    img = screenshot(pl, tmp_path / "traj.png")
    # the triads at t = 0, 1, 2 s sit at x = 0, 1, 2 m: their z axes (blue) half way up
    for x in (0.0, 1.0, 2.0):
        assert _colour_near(img, world_to_pixel(pl, [x, 0, 0.15]), AXIS_COLORS[2]), x
    pl.close()
    with pytest.raises(FrameError, match="frame= and reference="):
        plot_trajectory(b)
