"""URDF in and out: revolute, continuous, prismatic, fixed and mimic joints.

A URDF joint places the child link at ``origin`` (xyz, rpy) in the parent and
moves it about / along ``axis`` given in the joint frame, so it is exactly a
frame-tree edge ``pose @ joint.transform(q)``. Floating and planar joints are
refused with a clear error (they are not single-axis joints).
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np

from frames import FrameTree
from frames._checks import read_text
from frames.rotations import matrix_to_rpy, rpy_to_matrix

from .errors import URDFError
from .joints import Prismatic, Revolute

__all__ = ["robot_from_urdf", "robot_to_urdf"]


def _floats(text: str | None, n: int, what: str, default) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        v = np.array([float(x) for x in text.split()])
    except ValueError:
        raise URDFError(f"{what}: {text!r} is not {n} numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise URDFError(f"{what}: {text!r} must be {n} finite numbers")
    return v


def _read(path_or_text) -> ET.Element:
    text = os.fspath(path_or_text) if not isinstance(path_or_text, str) else path_or_text
    if "<" not in text:
        text = read_text(text, URDFError, "URDF")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = exc.position
        raise URDFError(f"malformed URDF XML at line {line}, column {col}: {exc}") from None
    if root.tag != "robot":
        raise URDFError(f"the root element is <{root.tag}>, expected <robot>")
    return root


def robot_from_urdf(path_or_text, base: str | None = None, tool: str | None = None):
    """A :class:`Robot` from URDF text or a file path.

    The base is the root link (or ``base``); the tool is ``tool`` or the last
    leaf link in the file. Joints are ordered as in the file.
    """
    from .robot import Robot

    root = _read(path_or_text)
    name = root.get("name", "urdf_robot")
    links = [l.get("name") for l in root.findall("link")]
    if None in links:
        raise URDFError("a <link> has no name attribute")
    joints = root.findall("joint")
    parent_of: dict[str, str] = {}
    specs = []
    for j in joints:
        jn, jt = j.get("name"), j.get("type")
        if not jn:
            raise URDFError("a <joint> has no name attribute")
        p, c = j.find("parent"), j.find("child")
        if p is None or c is None or not p.get("link") or not c.get("link"):
            raise URDFError(f"joint {jn!r}: needs <parent link=...> and <child link=...>")
        pl, cl = p.get("link"), c.get("link")
        for l in (pl, cl):
            if l not in links:
                raise URDFError(f"joint {jn!r}: link {l!r} is not defined by a <link> element")
        if cl in parent_of:
            raise URDFError(f"link {cl!r} is the child of two joints (a cycle or a second parent)")
        parent_of[cl] = pl
        if jt in ("floating", "planar"):
            raise URDFError(f"joint {jn!r}: type {jt!r} is not supported (only revolute, continuous, "
                            "prismatic, fixed)")
        if jt not in ("revolute", "continuous", "prismatic", "fixed"):
            raise URDFError(f"joint {jn!r}: unknown type {jt!r}")
        specs.append((j, jn, jt, pl, cl))
    roots = [l for l in links if l not in parent_of]
    if len(roots) != 1:
        raise URDFError(f"URDF must have exactly one root link, found {roots or 'none (a cycle)'}")
    tree = FrameTree(roots[0])
    added = {roots[0]}
    pending = specs
    while pending:  # add joints whose parent is placed; a stall means a cycle
        rest = [s for s in pending if s[3] not in added]
        for s in pending:
            if s[3] in added:
                _add_joint(tree, *s)
                added.add(s[4])
        if len(rest) == len(pending):
            raise URDFError(f"links {[s[4] for s in rest]} are not connected to the root {roots[0]!r} (cycle)")
        pending = [s for s in rest if s[3] not in added or s[4] not in added]
    order = [s[1] for s in specs if s[2] != "fixed"
             and s[0].find("mimic") is None]
    leaves = [l for l in links if not tree.children(l)]
    return Robot(tree, base or roots[0], tool or leaves[-1], order, name=name)


def _add_joint(tree: FrameTree, j: ET.Element, jn: str, jt: str, parent: str, child: str) -> None:
    o = j.find("origin")
    xyz = _floats(None if o is None else o.get("xyz"), 3, f"joint {jn!r} origin xyz", (0, 0, 0))
    rpy = _floats(None if o is None else o.get("rpy"), 3, f"joint {jn!r} origin rpy", (0, 0, 0))
    P = np.eye(4)
    P[:3, :3] = rpy_to_matrix(rpy)
    P[:3, 3] = xyz
    joint = None
    if jt != "fixed":
        ax = j.find("axis")
        axis = _floats(None if ax is None else ax.get("xyz"), 3, f"joint {jn!r} axis", (1, 0, 0))
        if np.linalg.norm(axis) < 1e-12:
            raise URDFError(f"joint {jn!r}: axis has zero length")
        limits = None
        lim = j.find("limit")
        if jt in ("revolute", "prismatic"):
            if lim is None:
                raise URDFError(f"joint {jn!r}: a {jt} joint needs <limit lower=... upper=...>")
            limits = (float(lim.get("lower", 0)), float(lim.get("upper", 0)))
        mimic = None
        m = j.find("mimic")
        if m is not None:
            mimic = (m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0)))
        joint = (Prismatic(jn, axis, limits, mimic) if jt == "prismatic"
                 else Revolute(jn, axis, (0, 0, 0), limits, mimic))
        joint.urdf_type = jt
    tree.add_frame(child, parent, P, joint=joint)


def _origin(T: np.ndarray) -> str:
    if np.linalg.det(T[:3, :3]) < 0:
        raise URDFError("a left-handed frame cannot be written to URDF (rpy describes rotations only)")
    xyz = " ".join(repr(float(x)) for x in T[:3, 3])
    rpy = " ".join(repr(float(x)) for x in matrix_to_rpy(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def robot_to_urdf(robot) -> str:
    """URDF text; a revolute joint about a line off the frame origin gets a helper link."""
    t = robot.tree
    out = [f'<robot name="{robot.name}">']
    joints_xml = []
    for n in t.names:
        out.append(f'  <link name="{n}"/>')
        p = t.parent(n)
        if p is None:
            continue
        P, j = t.pose(n), t.joint(n)
        if j is None or getattr(j, "dof", 1) == 0:
            joints_xml.append(f'  <joint name="{p}__to__{n}" type="fixed"><parent link="{p}"/>'
                              f'<child link="{n}"/>{_origin(P)}</joint>')
            continue
        point = getattr(j, "point", np.zeros(3))
        child = n
        if np.linalg.norm(point) > 0:
            # P·T(p)·R(q)·T(−p): the joint sits at P·T(p); a fixed T(−p) leads on to the real child.
            child = f"{n}__axis"
            out.append(f'  <link name="{child}"/>')
            Tp, Tm = np.eye(4), np.eye(4)
            Tp[:3, 3], Tm[:3, 3] = point, -point
            joints_xml.append(f'  <joint name="{n}__offset" type="fixed"><parent link="{child}"/>'
                              f'<child link="{n}"/>{_origin(Tm)}</joint>')
            P = P @ Tp
        kind = "prismatic" if isinstance(j, Prismatic) else ("continuous" if j.limits is None else "revolute")
        lim = "" if j.limits is None else f'<limit lower="{j.limits[0]!r}" upper="{j.limits[1]!r}" effort="0" velocity="0"/>'
        mim = "" if j.mimic is None else f'<mimic joint="{j.mimic[0]}" multiplier="{j.mimic[1]!r}" offset="{j.mimic[2]!r}"/>'
        axis = " ".join(repr(float(x)) for x in j.axis)
        joints_xml.append(f'  <joint name="{j.name}" type="{kind}"><parent link="{p}"/><child link="{child}"/>'
                          f'{_origin(P)}<axis xyz="{axis}"/>{lim}{mim}</joint>')
    return "\n".join(out + joints_xml + ["</robot>"]) + "\n"
