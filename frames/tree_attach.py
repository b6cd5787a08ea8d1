"""Mount one frame tree into another: a robot on a table, a gripper on a flange.

:func:`attach_tree` copies every frame of ``other`` (its root included) under a frame of
``tree``, each name given a ``prefix``; joints are copied with prefixed names too (and their
mimic sources), so two arms of one model mounted side by side keep their own joint values
(``"arm1/shoulder_pan_joint"``). All or nothing: a clash with an existing name adds nothing.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from frames.errors import DuplicateFrameError, FrameError

__all__ = ["attach_tree", "prefixed_joint"]


def prefixed_joint(joint: Any, prefix: str) -> Any:
    """A copy of ``joint`` named ``prefix + name`` (a mimic source is prefixed the same way).

    Parameters
    ----------
    joint : Any
    prefix : str
        Put before every frame and joint name.

    Returns
    -------
    Any
    """
    if joint is None or not prefix:
        return joint
    j = copy.copy(joint)
    j.name = prefix + joint.name
    mimic = getattr(joint, "mimic", None)
    if mimic is not None:
        j.mimic = (prefix + mimic[0], mimic[1], mimic[2])
    return j


def attach_tree(tree, other, parent: str, pose=None, prefix: str = "") -> list[str]:
    """Copy ``other`` (a FrameTree, or an object with a ``.tree``, such as a Robot) under ``parent``.

    Parameters
    ----------
    tree : FrameTree
        The tree that receives the frames.
    other : FrameTree or Robot
        The tree to copy; its root frame becomes ``prefix + root`` under ``parent`` (or is
        ``parent`` itself when the names are equal: a URDF rooted at ``world``).
    parent : str
        An existing frame of ``tree``.
    pose : (4, 4) array_like, optional
        The pose of ``other``'s root in ``parent`` (identity by default).
    prefix : str
        Put before every copied frame and joint name.

    Returns
    -------
    list of str
        The new frame names, parents first.
    """
    src = getattr(other, "tree", other)
    if not isinstance(prefix, str):
        raise FrameError(f"attach: prefix must be a string, got {prefix!r}")
    order = [src.root, *src.parent_first()]
    if prefix + src.root == parent:  # a URDF whose root link is "world", mounted in "world": one frame
        if pose is not None:
            raise FrameError(f"attach: the tree's root {parent!r} is the frame it is mounted on; it cannot have a pose")
        order = order[1:]
    names = [prefix + n for n in order]
    clash = [n for n in names if n in tree]
    if clash:
        raise DuplicateFrameError(
            f"attach under {parent!r}: frame {clash[0]!r} already exists"
            f" ({len(clash)} of {len(names)} names clash; give another prefix=)"
        )
    root = src.root
    parents = [parent if n == root else prefix + str(src.parent(n)) for n in order]  # (root's children: parent)
    mount = np.eye(4) if pose is None else np.asarray(pose, dtype=float)
    poses = np.stack([mount if n == root else src.pose(n) for n in order])
    joints = [None if n == root else prefixed_joint(src.joint(n), prefix) for n in order]
    tree.add_frames(names, parents, poses, joints)
    return names
