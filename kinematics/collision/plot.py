"""The picture of a cell: robots as they look, their collision shapes translucent over them,
colliding pairs in red and the closest pair's witness points joined by a line.
"""

from __future__ import annotations

import numpy as np

from frames.viz.plot import new_plotter, pyvista_module
from kinematics.collision.queries import colliding_pairs, distance, world_poses

__all__ = ["plot_scene", "shape_mesh"]

_SHAPE = "#4f86c6"  # collision shapes: translucent blue
_HIT = "#e02020"  # shapes in contact: red
_OBSTACLE = "#9a9a9a"


def shape_mesh(shape, extent: float = 1.0):
    """A pyvista mesh of ``shape`` in its own frame (a half-space as a square of side ``extent``).

    Parameters
    ----------
    shape : Shape
        A collision shape.
    extent : float, optional
    """
    pv = pyvista_module()
    kind = type(shape).__name__
    if kind == "Sphere":
        return pv.Sphere(radius=shape.radius, theta_resolution=24, phi_resolution=16)
    if kind == "Capsule":
        return pv.Capsule(
            radius=shape.radius, cylinder_length=max(shape.length, 1e-9), direction=(0, 0, 1), resolution=24
        )
    if kind == "Box":
        x, y, z = (0.5 * v for v in shape.size)
        return pv.Box(bounds=(-x, x, -y, y, -z, z))
    if kind == "Cylinder":
        return pv.Cylinder(radius=shape.radius, height=shape.length, direction=(0, 0, 1), resolution=32)
    if kind == "HalfSpace":
        return pv.Plane(i_size=extent, j_size=extent, i_resolution=1, j_resolution=1)
    faces = np.hstack([np.full((len(shape.faces), 1), 3), shape.faces]).ravel()
    return pv.PolyData(np.asarray(shape.vertices, float), faces)


def plot_scene(
    scene, q=None, plotter=None, off_screen: bool | None = None, window_size=(1024, 768), visuals: bool = True
):
    """Draw ``scene`` at joint values ``q`` (zeros by default).

    Each robot is drawn as :meth:`Robot.plot` draws it (``visuals=False`` leaves that out), every
    collision shape translucent over it (blue; obstacles grey), the shapes of the pairs in contact
    red, and a black line between the closest pair's witness points. The title says how many
    pairs touch, or the clearance and between what.

    Returns
    -------
    pyvista.Plotter

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    q : array_like, shape (..., dof), optional
        Joint values (rad; m for a prismatic joint).
    plotter : pyvista.Plotter, optional
        The plotter to draw into (a new one when omitted).
    off_screen : bool, optional
        Render without a window (default: when there is no display).
    window_size : (int, int), optional
        Pixels (width, height).
    visuals : bool, optional
    """
    from frames.viz.scene import dress
    from kinematics.viz.plot import plot_robot

    pv = pyvista_module()
    q = np.zeros(scene.dof) if q is None else np.asarray(q, dtype=float)
    pl = new_plotter(plotter, off_screen, window_size)
    if visuals:
        for m in scene.robots:
            base = scene.tree.lookup(scene.root, m.prefix + m.robot.base)
            plot_robot(m.robot, q[m.start : m.stop], plotter=pl, base_pose=base, labels=False, floor=False)
    W = world_poses(scene, q)
    touching = colliding_pairs(scene, q) if scene.active_pairs() else set()
    hot = {n for pair in touching for n in pair}
    pts = [W[:, :3, 3]]
    size = max(float(np.ptp(W[:, :3, 3], axis=0).max()), 1.0)
    for g, T in zip(scene.geometry, W):
        mesh = shape_mesh(g.shape, 2.0 * size).transform(T, inplace=False)
        colour = _HIT if g.name in hot else (_SHAPE if scene._robot_of(g.frame) is not None else _OBSTACLE)
        pl.add_mesh(mesh, color=colour, opacity=0.35 if colour != _HIT else 0.85, smooth_shading=True)
        if type(g.shape).__name__ != "HalfSpace":
            pts.append(np.asarray(mesh.points))
    title = f"{len(scene.robots)} robot(s), {len(scene.geometry)} collision shapes"
    if scene.active_pairs():
        res = distance(scene, q)
        a, b = res.points[0], res.points[1]
        pl.add_mesh(pv.Line(a, b), color="black", line_width=4)
        pl.add_mesh(pv.PolyData(np.stack([a, b])), color="black", point_size=12, render_points_as_spheres=True)
        if touching:
            names = ", ".join(sorted(f"{x} vs {y}" for x, y in touching))
            title += f": in contact: {names}"
        else:
            title += f": clearance {1000 * float(res.distance):.1f} mm, {res.pair[0]} to {res.pair[1]}"
    dress(pl, np.concatenate(pts), title)
    return pl
