"""An interactive robot viewer: one slider per joint, a label toggle and the live tool pose (extra ``viz``).

``framekin view MODEL_OR_URDF`` opens it in a window; :func:`show` (``robot.show()``) opens
it in Jupyter through pyvista's trame backend when trame is installed, and otherwise gives a
static picture. Moving a slider sets one joint and moves the arm's actors by their FK
matrices (see :mod:`kinematics.viz.actors`); nothing is rebuilt.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

import numpy as np

from frames.rotations import matrix_to_quat, matrix_to_rpy
from frames.viz.labels import add_labels, relabel, set_labels_visible
from frames.viz.plot import add_triad, new_plotter, pyvista_module, scene_scale
from frames.viz.scene import dress
from kinematics.viz.actors import RobotActors

__all__ = ["Viewer", "show", "pose_text"]


def pose_text(T: np.ndarray) -> str:
    """Position (m), quaternion (x, y, z, w) and roll-pitch-yaw (rad) of a pose, in three lines.

    Parameters
    ----------
    T : ndarray
        Homogeneous transforms.

    Returns
    -------
    str
    """
    p, quat, rpy = T[:3, 3], matrix_to_quat(T[:3, :3]), matrix_to_rpy(T[:3, :3])
    return (
        f"position  {p[0]:+.4f} {p[1]:+.4f} {p[2]:+.4f} m\n"
        f"quat xyzw {quat[0]:+.4f} {quat[1]:+.4f} {quat[2]:+.4f} {quat[3]:+.4f}\n"
        f"rpy       {rpy[0]:+.4f} {rpy[1]:+.4f} {rpy[2]:+.4f} rad"
    )


class Viewer:
    """A plotter with the robot, one slider per joint, a label toggle and the tool pose.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    q : array_like, shape (dof,), optional
        Joint values (rad; m for a prismatic joint).
    off_screen : bool, optional
        Render without a window (default: when there is no display).
    window_size : (int, int)
        Pixels (width, height).
    style : str
        As :func:`kinematics.viz.plot.plot_robot`.
    mesh_path : sequence of path-like
        Folders to look for mesh files in.

    Attributes
    ----------
    plotter : pyvista.Plotter
    q : ndarray, shape (dof,)
        The joint values shown.
    sliders : list
        One VTK slider widget per joint, in the robot's joint order.
    """

    def __init__(
        self,
        robot,
        q=None,
        off_screen: bool | None = None,
        window_size=(1200, 850),
        style: str = "solid",
        mesh_path: Sequence = (),
    ) -> None:
        pv = pyvista_module()
        self.robot = robot
        self.q = np.zeros(robot.dof) if q is None else robot.check_q(q).astype(float).copy()
        pl = self.plotter = new_plotter(None, off_screen, window_size)
        self.arm = RobotActors(pl, robot, style, mesh_path=mesh_path)
        # the floor and the camera fit the whole workspace, so the arm never leaves the picture
        lo, hi = robot.sampling_limits()
        rng = np.random.default_rng(0)
        reach = robot.fk(lo + (hi - lo) * rng.random((512, robot.dof)))[:, :3, 3]
        reach = reach[reach[:, 2] >= 0.0] if (reach[:, 2] >= 0.0).sum() > 16 else reach  # above the floor
        P = self.arm.poses(self.q)
        self.arm.pose(poses=P)
        pts = np.concatenate([self.arm.points(P), reach, [[0.0, 0.0, 0.0]]])
        s = 2.0 * scene_scale(pts)
        add_triad(pl, P[robot.base], s, robot.base, True)
        self._tool_axes = []
        for i, c in enumerate(((230, 40, 40), (40, 200, 40), (40, 80, 240))):  # a triad moved by its matrix
            d = np.eye(3)[i]
            self._tool_axes.append(
                pl.add_mesh(pv.Arrow(start=(0, 0, 0), direction=d, scale=s, shaft_radius=0.02), color=c)
            )
        self._tool_label = add_labels(pl, [P[robot.tool][:3, 3]], [robot.tool])[0]
        dress(pl, pts, f"{robot.name}: drag the sliders")
        self._pose = pl.add_text(" ", position=(window_size[0] - 540, window_size[1] - 110), font_size=10)
        self._pose.GetTextProperty().SetFontFamilyToCourier()
        self._pose.GetTextProperty().SetColor(0.05, 0.05, 0.05)
        self.sliders = []
        n = max(robot.dof, 1)
        for i, name in enumerate(robot.joint_names):
            y = 0.92 - 0.8 * i / n
            w = pl.add_slider_widget(
                lambda v, i=i: self.set_joint(i, v),
                [float(lo[i]), float(hi[i])],
                value=float(self.q[i]),
                title=f"{name} (rad)",
                pointa=(0.02, y),
                pointb=(0.26, y),
                style="modern",
                interaction_event="always",
                fmt="%.3f",
                title_height=0.018,
                slider_width=0.02,
                tube_width=0.004,
            )
            self.sliders.append(w)
        self.labels_on = True
        pl.add_checkbox_button_widget(self.show_labels, value=True, position=(10, 10), size=26, color_on="#3d6fa8")
        pl.add_text("labels", position=(42, 12), font_size=9, color="black")
        self.update()

    def set_joint(self, i: int, value: float) -> None:
        """Set joint ``i`` (rad or m) and redraw: what a slider does.

        Parameters
        ----------
        i : int
        value : float
            A value.
        """
        self.q[i] = float(value)
        self.update()

    def set_q(self, q) -> None:
        """Set every joint (and move the sliders to match).

        Parameters
        ----------
        q : array_like, shape (..., dof)
            Joint values (rad; m for a prismatic joint).
        """
        self.q = self.robot.check_q(q).astype(float).copy()
        for w, v in zip(self.sliders, self.q):
            w.GetRepresentation().SetValue(float(v))
        self.update()

    def show_labels(self, on: bool) -> None:
        """Show or hide the frame labels: what the check box does.

        Parameters
        ----------
        on : bool
        """
        self.labels_on = bool(on)
        set_labels_visible(self.plotter, self.labels_on)

    def update(self) -> None:
        """Move the arm, the tool triad and its label to ``q``; write the tool pose."""
        P = self.arm.poses(self.q)
        self.arm.pose(poses=P)
        T = P[self.robot.tool]
        for a in self._tool_axes:
            a.user_matrix = T
        relabel(self.plotter, self._tool_label, T[:3, 3], self.robot.tool)
        self.pose_text = f"{self.robot.tool} in {self.robot.base}:\n{pose_text(T)}"
        self._pose.SetInput(self.pose_text)

    def show(self, **kw):
        """Open the window (blocks until it is closed).

        Parameters
        ----------
        **kw
        """
        return self.plotter.show(**kw)


def _in_jupyter() -> bool:
    ip = sys.modules.get("IPython")
    shell = ip.get_ipython() if ip is not None and hasattr(ip, "get_ipython") else None
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def show(robot, q=None, path=None, **kw):
    """Look at ``robot``: sliders in Jupyter (trame) or a window; a static picture where neither works.

    In Jupyter with trame installed (``pip install trame trame-vtk trame-vuetify``), the
    viewer is interactive in the notebook; in Jupyter without it, a static image. Outside
    Jupyter, a window when there is a display; otherwise (a headless machine) the picture is
    written to ``path`` (default ``<name>.png``) and its path returned.

    Parameters
    ----------
    robot : Robot
        The model (built once).
    q : array_like, shape (dof,), optional
        Joint values (rad; m for a prismatic joint).
    path : str, optional
        A file name.
    **kw
        Passed to :class:`Viewer`.
    """
    if _in_jupyter():
        try:
            import trame  # noqa: F401

            backend = "trame"
        except ImportError:
            backend = "static"
        v = Viewer(robot, q, off_screen=backend == "static", **kw)
        return v.show(jupyter_backend=backend)
    if os.environ.get("DISPLAY") or sys.platform in ("darwin", "win32"):
        return Viewer(robot, q, off_screen=False, **kw).show()
    from frames.viz.plot import screenshot

    out = path or f"{robot.name}.png"
    v = Viewer(robot, q, off_screen=True, **kw)
    screenshot(v.plotter, out)
    v.plotter.close()
    print(f"no display: wrote {os.path.abspath(out)} instead of opening a window")
    return out
