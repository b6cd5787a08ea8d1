"""What every picture gets (floor, scale, title, legend, tight camera, labels apart), the skeleton
shapes of DH arms, MP4 animations, the cut-open map and the interactive viewer.

Checked against UR's published DH lengths, hand-worked round numbers, VTK's own text metrics,
and pixels at FK-projected points (FK itself is checked against published values elsewhere).
"""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista", reason="the viz extra is installed by .ci/run; this guards bare installs")

from frames import FrameTree, rot_x, translation  # noqa: E402
from frames.viz.labels import label_boxes  # noqa: E402
from frames.viz.plot import plot_tree, screenshot, world_to_pixel  # noqa: E402
from frames.viz.scene import length_text, nice_step  # noqa: E402
from kinematics import ur  # noqa: E402
from kinematics.viz.plot import plot_robot  # noqa: E402
from tests.support.published import PUBLISHED  # noqa: E402

HOME = np.array([0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0])


def _orange(px) -> bool:
    r, g, b = (int(x) for x in px)
    return r > b + 60 and g > b + 20


def _orange_near(img, rc, radius=3) -> bool:
    r, c = rc
    patch = img[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1].reshape(-1, 3)
    return any(_orange(p) for p in patch)


def test_round_lengths_by_hand():
    assert [nice_step(x) for x in (0.37, 1.0, 0.099, 7.3, 0.0021)] == [0.2, 1.0, 0.05, 5.0, 0.002]
    assert length_text(0.05) == "50 mm" and length_text(0.5) == "0.5 m" and length_text(2.0) == "2 m"


def test_skeleton_is_sized_from_the_published_dh_table():
    from kinematics.viz.shapes import link_radius, skeleton_parts

    d1, a2, a3, d4, d5, d6 = PUBLISHED["ur5e"]
    r = ur.model("ur5e")
    assert link_radius(r) == pytest.approx(0.08 * abs(a2))  # the longest link: the upper arm
    parts = skeleton_parts(r)
    rad = 0.08 * abs(a2)
    lengths = sorted(
        round(max(np.ptp(np.array(p.mesh.bounds).reshape(3, 2), axis=1)) - rad, 4)
        for p in parts
        if p.color != "#505050" and p.frame.startswith("link") and p.mesh.n_points < 200 and p.color == "#f0a030"
    )
    # one cylinder per DH link (each one radius longer, for round joints), lengths as published
    assert lengths == sorted(round(abs(x), 4) for x in (d1, a2, a3, d4, d5, d6))


@pytest.mark.slow
def test_picture_has_floor_scale_title_legend_and_a_tight_camera(tmp_path):
    r = ur.model("ur5e")
    pl = plot_robot(r, HOME, off_screen=True, window_size=(640, 480))
    img = screenshot(pl, tmp_path / "arm.png")
    sc = pl._framekin_scene
    floor = sc["floor"]
    # at home the arm spans d1 + |a2| plus a housing in z (0.68 m): a grid step of a round 1-2-5
    # length near an eighth of that, 0.05 m; the scale bar is a round length too, and says so
    assert floor["step"] == 0.05
    assert floor["bar"] in (0.1, 0.2, 0.5, 1.0)
    assert np.linalg.norm(np.diff(floor["bar_ends"], axis=0)) == pytest.approx(floor["bar"])
    mid = world_to_pixel(pl, floor["bar_ends"].mean(0) + [0.1, 0, 0])  # on the bar, off its label
    assert (img[mid[0] - 2 : mid[0] + 3, mid[1] - 2 : mid[1] + 3] < 80).all(-1).any()  # the dark bar
    names = {n: k for n, k, _ in label_boxes(pl)}
    assert names[length_text(floor["bar"])] == "scale" and "tool0" in names and "base" in names
    assert sc["title"].startswith("ur5e at q = [0.00, -1.57, 1.57")
    # the camera is fitted: the arm's FK points span most of the picture in one direction
    pts = np.array([r.fk(HOME, f)[:3, 3] for f in r.tree.path(r.base, r.tool)])
    px = np.array([world_to_pixel(pl, p) for p in np.vstack([pts, floor["bar_ends"]])])
    span = (px.max(0) - px.min(0)) / np.array([480, 640])
    assert span.max() > 0.7 and (px.min(0) >= 0).all() and (px.max(0) < [480, 640]).all()
    pl.close()


@pytest.mark.slow
def test_labels_of_close_frames_do_not_overlap(tmp_path):
    # the demo's world: tool0 and camera 6 cm apart, base and table 14 cm apart
    w = FrameTree("world")
    w.add_frame("table", "world", translation([0.5, 0.0, 0.75]))
    w.add_frame("base", "table", translation([0.1, 0.1, 0.0]))
    w.add_frame("tool0", "base", ur.model("ur5e").fk(HOME))
    w.add_frame("camera", "tool0", translation([0.0, 0.05, 0.03]) @ rot_x(-np.pi / 2))
    w.add_frame("mirror", "world", origin=[0, -0.6, 0], axes=([1, 0, 0], [0, 1, 0], [0, 0, -1]))
    pl = plot_tree(w, off_screen=True, window_size=(500, 400), scale=0.12)
    screenshot(pl, tmp_path / "w.png")
    boxes = label_boxes(pl)
    assert {n for n, _, _ in boxes} >= {"world", "table", "base", "tool0", "camera", "mirror"}
    for i, (n1, _, a) in enumerate(boxes):
        assert a[2] > a[0] and a[3] > a[1]
        assert a[0] >= 0 and a[1] >= 0 and a[2] <= 500 and a[3] <= 400, n1  # inside the window
        for n2, _, b in boxes[i + 1 :]:
            apart = a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
            assert apart, (n1, a, n2, b)
    # each label stays near its frame: within 170 px of the projected origin
    for name, _, (x0, y0, x1, y1) in boxes:
        if name in w:
            row, col = world_to_pixel(pl, w.lookup("world", name)[:3, 3])
            x, y = col, 400 - 1 - row
            d = np.hypot(max(x0 - x, 0, x - x1), max(y0 - y, 0, y - y1))
            assert d < 170, (name, d)
    assert pl._framekin_scene["left_handed"]  # the legend explains the mirror's ring
    pl.close()


@pytest.mark.slow
def test_ghosts_are_pale_and_see_through(tmp_path):
    r = ur.model("ur5e")
    q0 = np.zeros(6)
    pl = plot_robot(r, HOME, ghosts=[q0], off_screen=True, window_size=(640, 480), labels=False)
    img = screenshot(pl, tmp_path / "g.png")
    p = 0.5 * (r.fk(q0, "link2")[:3, 3] + r.fk(q0, "link3")[:3, 3])  # the ghost's forearm
    row, col = world_to_pixel(pl, p)
    ghost = img[row - 1 : row + 2, col - 1 : col + 2].reshape(-1, 3).astype(int)
    assert not any(_orange(x) for x in ghost)  # not the arm's colour
    assert np.median(ghost.min(1)) > 150 and (ghost != 255).any()  # drawn, but light: clearly secondary
    pl.close()


@pytest.mark.slow
def test_mp4_animation(tmp_path):
    ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="MP4 needs the video extra (imageio-ffmpeg)")
    from kinematics.viz.plot import animate

    r = ur.model("ur3e")
    traj = np.linspace(np.zeros(6), [1.0, -1.0, 1.0, 0.0, 0.5, 0.0], 12)
    assert animate(r, traj, tmp_path / "a.mp4", window_size=(320, 240), fps=12) == 12
    decoded = ffmpeg.read_frames(str(tmp_path / "a.mp4"))  # ffmpeg itself decodes the file
    meta = next(decoded)
    assert tuple(meta["size"]) == (320, 240) and meta["fps"] == pytest.approx(12)
    frames = [np.frombuffer(f, np.uint8).reshape(240, 320, 3) for f in decoded]
    assert len(frames) == 12
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1  # the arm moved
    with pytest.raises(Exception, match=r"\.gif or \.mp4"):
        animate(r, traj, tmp_path / "a.avi")


def _voxel_cells(renderer, label):
    return next(
        pv.wrap(a.GetMapper().GetInput())
        for a in renderer.actors.values()
        if a.GetMapper() is not None and label in pv.wrap(a.GetMapper().GetInput()).cell_data
    )


@pytest.mark.slow
def test_map_is_cut_open_through_the_base_axis_beside_two_slices(tmp_path):
    from kinematics import workspace as ws

    m = ws.reachability(ur.model("ur3e"), samples=20000, voxel=0.1)
    pl = m.plot(tmp_path / "map.png", window_size=(600, 300))
    idx = np.argwhere(m.counts > 0)
    centre = m.lower + (idx + 0.5) * m.voxel  # voxel centres, by hand
    pl.subplot(0)
    cubes = _voxel_cells(pl.renderer, "manipulability (m³)")
    assert cubes.n_cells == int((centre[:, 1] <= 0.5 * m.voxel).sum()) < len(idx)
    # each slice: the occupied voxels of the layer holding the base's origin (0 in [lower, lower + voxel))
    for panel, axis in ((1, 1), (2, 2)):
        pl.subplot(panel)
        k = int(np.floor(-m.lower[axis] / m.voxel))
        layer = idx[:, axis] == k
        assert _voxel_cells(pl.renderer, "manipulability (m³)").n_cells == int(layer.sum()) > 0
    pl.subplot(0)
    assert "20,000 samples" in pl._framekin_scene["title"]
    assert pl.scalar_bar.GetTitle() == "manipulability (m³)"
    pl.close()
    single = m.plot(tmp_path / "one.png", slices=False, window_size=(300, 300))
    assert single.shape == (1, 1)
    single.close()


@pytest.mark.slow
def test_viewer_sliders_move_the_arm_to_fk(tmp_path):
    from kinematics.viz.viewer import Viewer

    r = ur.model("ur5e")
    v = Viewer(r, HOME, off_screen=True, window_size=(800, 600))
    pl = v.plotter
    assert len(v.sliders) == 6

    def forearm(q):
        return 0.5 * (r.fk(q, "link2")[:3, 3] + r.fk(q, "link3")[:3, 3])

    q1 = HOME.copy()
    q1[0] = 2.0  # turn the shoulder: the forearm swings round
    before = screenshot(pl, tmp_path / "0.png")
    rc_new = world_to_pixel(pl, forearm(q1))
    assert _orange_near(before, world_to_pixel(pl, forearm(HOME))) and not _orange_near(before, rc_new)
    w = v.sliders[0]  # drive the slider as a mouse would: set its value, fire its event
    w.GetRepresentation().SetValue(2.0)
    w.InvokeEvent("InteractionEvent")
    np.testing.assert_allclose(v.q, q1)
    after = screenshot(pl, tmp_path / "1.png")
    assert _orange_near(after, rc_new)
    T = r.fk(q1)
    assert f"{T[0, 3]:+.4f} {T[1, 3]:+.4f} {T[2, 3]:+.4f}" in v.pose_text
    v.show_labels(False)  # the check box's callback
    screenshot(pl, tmp_path / "2.png")
    assert not any(it["text"].GetVisibility() for it in pl._framekin_labels.items)
    pl.close()


@pytest.mark.slow
def test_view_command_and_show_without_a_display(tmp_path, monkeypatch, capsys):
    from framekin.cli import main

    d1, a2, a3, d4, d5, d6 = PUBLISHED["ur5e"]
    assert main(["view", "ur5e", "--screenshot", str(tmp_path / "v.png")]) == 0
    out = capsys.readouterr().out
    # UR's published tool position at q = 0: (a2 + a3, -(d4 + d6), d1 - d5)
    assert f"{a2 + a3:+.4f} {-(d4 + d6):+.4f} {d1 - d5:+.4f} m" in out
    assert (tmp_path / "v.png").stat().st_size > 10000
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    assert ur.model("ur3e").show() == "ur3e.png" and (tmp_path / "ur3e.png").exists()


def test_viewer_and_animation_without_opengl_are_clear_errors(monkeypatch, tmp_path):
    import ctypes.util

    from frames.viz.plot import RenderingUnavailable
    from kinematics.viz.plot import animate
    from kinematics.viz.viewer import Viewer

    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None)  # a machine without libEGL/libGL
    r = ur.model("ur5e")
    with pytest.raises(RenderingUnavailable, match="libegl1 libgl1-mesa-dri"):
        Viewer(r, off_screen=True)
    with pytest.raises(RenderingUnavailable, match="no OpenGL library found"):
        animate(r, np.zeros((3, 6)), tmp_path / "a.gif")
