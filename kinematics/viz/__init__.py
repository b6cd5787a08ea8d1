"""kinematics.viz: pictures of robots (solid or lines, URDF visual meshes), animations, workspace
maps and the interactive viewer; pyvista is imported only when a picture is made (extra ``viz``).
"""

from kinematics.viz.plot import animate, plot_reachability, plot_robot

__all__ = ["plot_robot", "animate", "plot_reachability"]
