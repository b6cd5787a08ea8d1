"""The cell's picture: shapes in contact red, the closest pair joined by a line, a title that says so."""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames import translation  # noqa: E402
from frames.viz.plot import screenshot, world_to_pixel  # noqa: E402
from kinematics import ur  # noqa: E402
from kinematics.collision import Box, Scene  # noqa: E402

HOME = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])
POST = [-0.247085893109786, -0.44573735315024837, 0.5]


def _red(img) -> np.ndarray:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 90) & (r > 2.5 * g) & (r > 2.5 * b)  # red, lit or in shade


def _post_pixels(pl, img):
    r, c = world_to_pixel(pl, [POST[0], POST[1], 0.2])  # low on the post, away from the arm
    return img[max(r - 4, 0) : r + 5, max(c - 4, 0) : c + 5]


def _cell():
    s = Scene.from_robot(ur.model("ur5e"))
    s.add_obstacle("post", Box((0.08, 0.08, 1.0)), pose=translation(POST))
    return s


@pytest.mark.slow
def test_contact_is_red_and_named_in_the_title():
    s = _cell()
    q = HOME + [0.7, 0, 0, 0, 0, 0]  # the wrist inside the post
    assert s.colliding_pairs(q)
    pl = s.plot(q, off_screen=True, window_size=(640, 480))
    img = screenshot(pl)
    patch, title = _post_pixels(pl, img), pl._framekin_scene["title"]
    pl.close()
    assert _red(patch).mean() > 0.5  # the post is drawn red where it stands
    assert "in contact" in title and "vs post" in title


@pytest.mark.slow
def test_a_free_cell_has_no_red_and_shows_the_clearance():
    s = _cell()
    pl = s.plot(HOME, off_screen=True, window_size=(640, 480))
    img = screenshot(pl)
    patch, title = _post_pixels(pl, img), pl._framekin_scene["title"]
    pl.close()
    assert not _red(patch).any()  # grey: not in contact
    res = s.distance(HOME)
    assert f"clearance {1000 * res.distance:.1f} mm" in title
