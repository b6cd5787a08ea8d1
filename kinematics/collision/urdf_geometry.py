"""A scene from a URDF's ``<collision>`` elements and an SRDF's ``disable_collisions`` pairs."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from kinematics.collision.shapes import Box, CollisionError, Cylinder, Mesh, Shape, Sphere

__all__ = ["collision_shapes", "read_srdf_disabled", "scene_from_urdf"]


def collision_shapes(path, mesh_path: Sequence = ()) -> list[tuple[str, object, Shape]]:
    """``(link, origin 4x4, shape)`` for every ``<collision>`` element of the URDF at ``path``.

    Parameters
    ----------
    path : str or path-like
        A file name.
    mesh_path : Sequence, optional
        Folders to look for mesh files in.

    Returns
    -------
    list[tuple[str, object, Shape]]
    """
    from kinematics.io.urdf import parse_xml
    from kinematics.viz.visuals import parse_visuals, resolve_mesh

    root, _ = parse_xml(path)
    urdf_dir = os.path.dirname(os.path.abspath(os.fspath(path)))
    out: list[tuple[str, object, Shape]] = []
    for c in parse_visuals(root, "collision"):
        what = f"link {c.link!r} <collision>"
        try:
            if c.kind == "box":
                shape: Shape = Box((c.size[0], c.size[1], c.size[2]))
            elif c.kind == "cylinder":
                shape = Cylinder(*c.size)
            elif c.kind == "sphere":
                shape = Sphere(c.size[0])
            else:
                assert c.filename is not None
                shape = Mesh(str(resolve_mesh(c.filename, urdf_dir, mesh_path)), c.scale)
        except CollisionError as e:
            raise CollisionError(f"{what}: {e}") from None
        out.append((c.link, c.origin, shape))
    return out


def read_srdf_disabled(path) -> set[frozenset[str]]:
    """The link pairs an SRDF's ``<disable_collisions>`` elements name (any ``reason``).

    Parameters
    ----------
    path : str or path-like
        A file name.

    Returns
    -------
    set[frozenset[str]]
    """
    try:
        root = ET.parse(os.fspath(path)).getroot()
    except (OSError, ET.ParseError) as e:
        raise CollisionError(f"SRDF {os.fspath(path)!r} cannot be read: {e}") from None
    pairs = set()
    for el in root.iter("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        if not a or not b:
            raise CollisionError(
                f"SRDF {os.fspath(path)!r}: <disable_collisions> needs link1 and link2, got {el.attrib}"
            )
        pairs.add(frozenset((a, b)))
    return pairs


def scene_from_urdf(scene, path, srdf=None, mesh_path=None):
    """Fill ``scene`` with the URDF's robot, its collision shapes and the SRDF's allowed pairs.

    Parameters
    ----------
    scene : kinematics.collision.Scene
        The cell.
    path : str or path-like
        A file name.
    srdf : str or path-like, optional
        An SRDF file (or its text).
    mesh_path : sequence of path-like, optional
        Folders to look for mesh files in.
    """
    from kinematics.robot import Robot

    robot = Robot.from_urdf(path)
    shapes = collision_shapes(path, mesh_path or ())
    disabled = read_srdf_disabled(srdf) if srdf is not None else None
    if disabled is not None:
        unknown = sorted({n for pair in disabled for n in pair} - set(robot.tree.names))
        if unknown:
            raise CollisionError(f"SRDF {os.fspath(srdf)!r} names links the URDF does not have: {unknown}")
    scene.add_robot(robot, geometry="none")
    for link, origin, shape in shapes:
        scene.add_geometry(link, shape, origin)
    scene._srdf = disabled
    scene._changed()
    return scene
