"""Cells: robots mounted in a world with obstacles; collision and distance queries; checked paths.

``Scene`` (a world FrameTree, robots, shapes, the allowed-collision rules), the shapes ``Box``,
``Sphere``, ``Cylinder``, ``Capsule``, ``HalfSpace`` and ``Mesh``, and the queries
``scene.in_collision(q)``, ``scene.colliding_pairs(q)``, ``scene.distance(q)`` and
``scene.check_path(waypoints)``, all batched over ``q (..., dof)``.
"""

from kinematics.collision.path import PathCheck, check_path
from kinematics.collision.queries import DistanceResult, colliding_pairs, distance, in_collision, pair_distances
from kinematics.collision.scene import Geometry, Scene
from kinematics.collision.shapes import Box, Capsule, CollisionError, Cylinder, HalfSpace, Mesh, Shape, Sphere

__all__ = [
    "Box",
    "Capsule",
    "CollisionError",
    "Cylinder",
    "DistanceResult",
    "Geometry",
    "HalfSpace",
    "Mesh",
    "PathCheck",
    "Scene",
    "Shape",
    "Sphere",
    "check_path",
    "colliding_pairs",
    "distance",
    "in_collision",
    "pair_distances",
]
