"""Two UR5e on a table with a post between them: the picture in docs/images/cell.png.

python examples/cell.py [out.png]
"""

import sys

import numpy as np

from frames import translation
from frames.viz.plot import screenshot
from kinematics import ur
from kinematics.collision import Box, Scene

robot = ur.model("ur5e")
cell = Scene()
cell.tree.add_frame("table", "world", translation([0, 0, 0.0]))
cell.add_obstacle("top", Box((1.6, 0.8, 0.04)), parent="table", pose=translation([0, 0, -0.02]))
cell.add_robot(robot, parent="table", pose=translation([-0.45, 0, 0]), prefix="a/")
cell.add_robot(robot, parent="table", pose=translation([0.45, 0, 0]), prefix="b/")
cell.add_obstacle("post", Box((0.08, 0.08, 0.8)), parent="table", pose=translation([0, 0.35, 0.4]))
q = np.r_[[0.4, -1.2, 1.6, -1.9, -1.57, 0.0], [2.6, -1.3, 1.5, -1.8, -1.57, 0.0]]
print("in collision:", cell.in_collision(q), "| closest:", cell.distance(q).pair)
screenshot(cell.plot(q, off_screen=True), sys.argv[1] if len(sys.argv) > 1 else "cell.png")
