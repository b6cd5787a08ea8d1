"""URDF in and out: revolute, continuous, prismatic, fixed and mimic joints.

A URDF joint places the child link at ``origin`` (xyz, rpy) in the parent and
moves it about / along ``axis`` given in the joint frame, so it is exactly a
frame-tree edge ``pose @ joint.transform(q)``. Floating and planar joints are
refused with a clear error (they are not single-axis joints).

Reading is in three small steps: :func:`parse_xml` (the XML, with the line of
every element, in the encoding the XML declaration names), :func:`parse_urdf`
(links and :class:`URDFJoint` records, every field checked) and
:func:`urdf_description` (the frame tree, built in one pass in any file order).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from xml.parsers import expat
from xml.sax.saxutils import quoteattr

import numpy as np

from frames import FrameTree
from frames.checks import read_bytes
from frames.rotations import matrix_to_rpy, rpy_to_matrix
from kinematics.description import RobotDescription
from kinematics.errors import KinematicsError, URDFError
from kinematics.joints import Prismatic, Revolute
from kinematics.viz.visuals import Visual, parse_visuals

__all__ = ["URDFJoint", "URDFDocument", "parse_xml", "parse_urdf", "urdf_description", "urdf_text"]

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
_HINT = re.compile(r'\s*framekin\s+base=("[^"]*")\s+tool=("[^"]*")\s*')


@dataclass
class URDFJoint:
    """One ``<joint>`` element, checked.

    Attributes
    ----------
    name : str
    type : str
        : revolute, continuous, prismatic or fixed
    parent, child : str
    xyz, rpy, axis : tuple[float, float, float]
    limits : tuple[float, float], optional
    mimic : tuple[str, float, float], optional
    index : int
        : position among the file's <joint> elements
    """

    name: str
    type: str  #: revolute, continuous, prismatic or fixed
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    limits: tuple[float, float] | None
    mimic: tuple[str, float, float] | None
    index: int = 0  #: position among the file's <joint> elements


@dataclass
class URDFDocument:
    """The links and joints of a URDF file, in file order.

    Attributes
    ----------
    name : str
    links : list[str]
    joints : list[URDFJoint]
    hint : tuple[str, str], optional
        : base and tool written by :func:`urdf_text`, if present
    lines : Callable[[str, int], int]
        : line of the k-th <link> or <joint>
    visuals : list[Visual]
        : the links' <visual> elements
    """

    name: str
    links: list[str]
    joints: list[URDFJoint]
    hint: tuple[str, str] | None  #: base and tool written by :func:`urdf_text`, if present
    lines: Callable[[str, int], int] = lambda tag, k: 0  #: line of the k-th <link> or <joint>
    visuals: list[Visual] = field(default_factory=list)  #: the links' <visual> elements

    def where(self, j: URDFJoint) -> str:
        """`` (line N)`` for a joint of this document, for messages.

        Parameters
        ----------
        j : URDFJoint

        Returns
        -------
        str
        """
        return _where(self.lines("joint", j.index))


def _where(line: int) -> str:
    return f" (line {line})" if line else ""


def parse_xml(path_or_text: Any) -> tuple[ET.Element, _Lines]:
    """The root element and the source lines of its ``<link>`` and ``<joint>`` children.

    A string that starts with ``<`` (after white space) is URDF text; anything else
    is a path. Bytes of a file are decoded as the XML declaration says.

    Parameters
    ----------
    path_or_text : str or path-like

    Returns
    -------
    root : xml.etree.ElementTree.Element
    lines : callable
        ``lines(tag, k)``: the line of the k-th ``<link>`` / ``<joint>`` (0 when unknown).
    """
    if isinstance(path_or_text, str) and path_or_text.lstrip().startswith("<"):
        data: bytes | str = path_or_text  # already decoded: its declaration no longer applies
    else:
        data = read_bytes(path_or_text, URDFError, "URDF")
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    try:
        parser.feed(data)
        root = parser.close()
    except ET.ParseError as exc:
        line, col = exc.position
        raise URDFError(
            f"malformed URDF XML at line {line}, column {col}: {exc.msg if hasattr(exc, 'msg') else exc}"
        ) from None
    except (LookupError, ValueError) as exc:  # an unknown encoding in the declaration
        raise URDFError(f"cannot decode the URDF: {exc}") from None
    return root, _Lines(data)


class _Lines:
    """Line numbers of the k-th ``<link>`` / ``<joint>`` child of ``<robot>``, found only when a message
    needs one (a second, slower pass that tracks lines; the first pass is ElementTree's C parser)."""

    def __init__(self, data: bytes | str) -> None:
        self._data = data
        self._lines: dict[str, list[int]] | None = None

    def mentions_xacro(self) -> bool:
        """Whether the text holds the word xacro at all."""
        return (b"xacro" in self._data) if isinstance(self._data, bytes) else ("xacro" in self._data)

    def __call__(self, tag: str, k: int) -> int:
        if self._lines is None:
            self._lines = {"link": [], "joint": []}
            p = expat.ParserCreate("utf-8") if isinstance(self._data, str) else expat.ParserCreate()
            depth = [0]

            def start(name: str, attrs: dict) -> None:
                depth[0] += 1
                if depth[0] == 2 and name in self._lines:  # type: ignore[operator]
                    self._lines[name].append(p.CurrentLineNumber)  # type: ignore[index]

            def end(name: str) -> None:
                depth[0] -= 1

            p.StartElementHandler, p.EndElementHandler = start, end
            with contextlib.suppress(expat.ExpatError):
                p.Parse(self._data.encode("utf-8") if isinstance(self._data, str) else self._data, True)
        got = self._lines.get(tag, [])
        return got[k] if k < len(got) else 0


def _numbers(text: str | None, n: int, what: str, default: tuple, line: int) -> tuple:
    if text is None:
        return default
    try:
        v = tuple(map(float, text.split()))
    except ValueError:
        raise URDFError(f"{what}{_where(line)}: {text!r} is not {n} numbers") from None
    if len(v) != n or not all(map(math.isfinite, v)):
        raise URDFError(f"{what}{_where(line)}: {text!r} must be {n} finite numbers")
    return v


def _number(el: ET.Element, key: str, default: float | None, what: str, line: int) -> float:
    raw = el.get(key)
    if raw is None:
        if default is None:
            raise URDFError(f"{what}{_where(line)}: needs {key}=...")
        return default
    return _numbers(raw, 1, f"{what} {key}", (default,), line)[0]


def parse_joint(j: ET.Element, line: int | Callable[[], int]) -> URDFJoint:
    """One ``<joint>`` element as a :class:`URDFJoint`; every malformed field raises URDFError.

    ``line`` is the element's line, or a function that finds it (called only for a message).
    """
    try:
        return _parse_joint(j, 0)
    except URDFError:
        if not callable(line):
            raise
    return _parse_joint(j, line())  # raises again, now with the line


def _parse_joint(j: ET.Element, line: int) -> URDFJoint:
    jn, jt = j.get("name"), j.get("type")
    if not jn:
        raise URDFError(f"a <joint>{_where(line)} has no name attribute")
    what = f"joint {jn!r}"
    if jt in ("floating", "planar"):
        raise URDFError(f"{what}{_where(line)}: type {jt!r} is not supported (only {', '.join(JOINT_TYPES)})")
    if jt not in JOINT_TYPES:
        raise URDFError(f"{what}{_where(line)}: unknown type {jt!r}; expected one of {', '.join(JOINT_TYPES)}")
    p, c = j.find("parent"), j.find("child")
    if p is None or c is None or not p.get("link") or not c.get("link"):
        raise URDFError(f"{what}{_where(line)}: needs <parent link=...> and <child link=...>")
    o = j.find("origin")
    xyz = _numbers(None if o is None else o.get("xyz"), 3, f"{what} origin xyz", (0.0, 0.0, 0.0), line)
    rpy = _numbers(None if o is None else o.get("rpy"), 3, f"{what} origin rpy", (0.0, 0.0, 0.0), line)
    ax = j.find("axis")
    axis = _numbers(None if ax is None else ax.get("xyz"), 3, f"{what} axis", (1.0, 0.0, 0.0), line)
    if jt != "fixed" and not any(axis):
        raise URDFError(f"{what}{_where(line)}: axis has zero length")
    limits = None
    if jt in ("revolute", "prismatic"):
        lim = j.find("limit")
        if lim is None:
            raise URDFError(f"{what}{_where(line)}: a {jt} joint needs <limit lower=... upper=...>")
        limits = (_number(lim, "lower", 0.0, f"{what} limit", line), _number(lim, "upper", 0.0, f"{what} limit", line))
        if limits[0] > limits[1]:
            raise URDFError(f"{what}{_where(line)}: limit lower {limits[0]} > upper {limits[1]}")
    mimic = None
    m = j.find("mimic")
    if m is not None and jt != "fixed":
        src = m.get("joint")
        if not src:
            raise URDFError(f"{what}{_where(line)}: <mimic> needs joint=...")
        mimic = (
            src,
            _number(m, "multiplier", 1.0, f"{what} mimic", line),
            _number(m, "offset", 0.0, f"{what} mimic", line),
        )
    return URDFJoint(jn, jt, p.get("link", ""), c.get("link", ""), xyz, rpy, axis, limits, mimic)


def parse_urdf(path_or_text: Any) -> URDFDocument:
    """Links and joints of a URDF, in file order, each checked.

    Parameters
    ----------
    path_or_text : str or path-like
        URDF text (starting with ``<``) or a file.

    Returns
    -------
    URDFDocument
    """
    root, lines = parse_xml(path_or_text)
    doc = _document(root, lines)
    return doc


def _document(root: ET.Element, lines: _Lines) -> URDFDocument:
    tag = root.tag
    if lines.mentions_xacro() and any(
        isinstance(e.tag, str) and (e.tag.startswith("xacro:") or "xacro}" in e.tag) for e in root.iter()
    ):  # a cheap text search first: walking 100,000 elements costs more than the rest of the checks
        raise URDFError("this is a xacro file, not URDF: expand it first (xacro model.urdf.xacro > model.urdf)")
    if tag != "robot":
        raise URDFError(f"the root element is <{tag}>, expected <robot>")
    links: list[str] = []
    for el in root.findall("link"):
        n = el.get("name")
        if not n:
            raise URDFError(f"a <link>{_where(lines('link', len(links)))} has no name attribute")
        links.append(n)
    if not links:
        raise URDFError("the URDF defines no <link>")
    joints = [parse_joint(j, functools.partial(lines, "joint", k)) for k, j in enumerate(root.findall("joint"))]
    for k, j in enumerate(joints):
        j.index = k
    hint = None
    for c in root.iter(ET.Comment):  # type: ignore[arg-type]  # ElementTree's documented way to find comments
        mm = _HINT.fullmatch(c.text or "")
        if mm:
            hint = (_unquote(mm[1]), _unquote(mm[2]))
    return URDFDocument(root.get("name", "urdf_robot"), links, joints, hint, lines, parse_visuals(root))


def _unquote(q: str) -> str:
    from xml.sax.saxutils import unescape

    return unescape(q[1:-1], {"&quot;": '"'})


def _check_structure(doc: URDFDocument) -> tuple[str, dict[str, list[URDFJoint]]]:
    """The root link and each link's child joints; duplicate, unknown, twice-parented links raise."""
    known: set[str] = set()
    for n in doc.links:
        if n in known:
            raise URDFError(f"link {n!r} is defined twice")
        known.add(n)
    names: set[str] = set()
    parent_of: dict[str, str] = {}
    children: dict[str, list[URDFJoint]] = {}
    for j in doc.joints:
        if j.name in names:
            raise URDFError(f"joint {j.name!r}{doc.where(j)} is defined twice")
        names.add(j.name)
        for link in (j.parent, j.child):
            if link not in known:
                raise URDFError(f"joint {j.name!r}{doc.where(j)}: link {link!r} is not defined by a <link> element")
        if j.child in parent_of:
            raise URDFError(f"link {j.child!r} is the child of two joints (a cycle or a second parent)")
        parent_of[j.child] = j.parent
        children.setdefault(j.parent, []).append(j)
    roots = [n for n in doc.links if n not in parent_of]
    if len(roots) != 1:
        raise URDFError(
            f"a URDF has exactly one root link; found {roots}"
            if roots
            else "every link is the child of a joint: the joints form a cycle, there is no root link"
        )
    by_name = {j.name: j for j in doc.joints}
    for j in doc.joints:
        if j.mimic is None:
            continue
        src = by_name.get(j.mimic[0])
        if src is None:
            raise URDFError(f"joint {j.name!r}{doc.where(j)}: mimics unknown joint {j.mimic[0]!r}")
        if src.type == "fixed":
            raise URDFError(f"joint {j.name!r}{doc.where(j)}: mimics {src.name!r}, a fixed joint")
        seen = [j.name]
        k: URDFJoint | None = src
        while k is not None and k.mimic is not None:
            seen.append(k.name)
            if k.mimic[0] in seen:
                raise URDFError(f"mimic joints form a cycle: {' -> '.join(seen + [k.mimic[0]])}")
            k = by_name.get(k.mimic[0])
    return roots[0], children


def urdf_description(path_or_text: Any, base: str | None = None, tool: str | None = None) -> RobotDescription:
    """A robot description from URDF text or a file path.

    The base is the root link (or ``base``). The tool is ``tool``, else the one a
    framekin-written file names, else the leaf at the end of the longest chain of
    movable joints (ties: the last such leaf in the file). Joints are ordered as in
    the file (mimic and fixed joints excluded).

    Parameters
    ----------
    path_or_text : str or path-like
        URDF text or a file.
    base, tool : str, optional
        Override the base (root link) and the tool.

    Returns
    -------
    RobotDescription

    Raises
    ------
    URDFError
        For every malformed input, naming the element and, where known, the line.
    """
    doc = parse_urdf(path_or_text)
    root, children = _check_structure(doc)
    tree = FrameTree(root)
    moves: dict[str, int] = {root: 0}  # movable joints from the root to each link
    order: list[URDFJoint] = []
    stack = [root]
    while stack:  # parents before children, whatever the file order: linear in the number of links
        link = stack.pop()
        for j in children.get(link, ()):
            order.append(j)
            moves[j.child] = moves[link] + (j.type != "fixed" and j.mimic is None)
            stack.append(j.child)
    if len(order) != len(doc.joints):
        placed = set(moves)
        lost = [j.child for j in doc.joints if j.child not in placed]
        raise URDFError(f"links {lost[:10]} are not connected to the root {root!r} (the joints form a cycle)")
    poses = np.zeros((len(order), 4, 4))
    poses[:, 3, 3] = 1.0
    if order:  # all origins in one batched call
        poses[:, :3, :3] = rpy_to_matrix(np.array([j.rpy for j in order]))
        poses[:, :3, 3] = np.array([j.xyz for j in order])
    tree.add_frames([j.child for j in order], [j.parent for j in order], poses, [_make_joint(j, doc) for j in order])
    notes: list[str] = []
    if base is None:
        base = doc.hint[0] if doc.hint and doc.hint[0] in moves else root
    if tool is None:
        if doc.hint and doc.hint[1] in moves:
            tool = doc.hint[1]
        else:
            tool = _default_tool(doc.links, children, moves)
            notes.append(f"tool {tool!r} chosen as the end of the longest chain of movable joints ({moves[tool]})")
    joint_names = [j.name for j in doc.joints if j.type != "fixed" and j.mimic is None]
    text = isinstance(path_or_text, str) and path_or_text.lstrip().startswith("<")
    source_dir = None if text else os.path.dirname(os.path.abspath(os.fspath(path_or_text)))
    return RobotDescription(tree, base, tool, joint_names, doc.name, notes, doc.visuals, source_dir)


def _default_tool(links: list[str], children: dict, moves: dict[str, int]) -> str:
    leaves = [n for n in links if not children.get(n)]
    best = max(moves[n] for n in leaves)
    return [n for n in leaves if moves[n] == best][-1]


def _make_joint(j: URDFJoint, doc: URDFDocument):
    if j.type == "fixed":
        return None
    try:
        if j.type == "prismatic":
            return Prismatic(j.name, j.axis, j.limits, j.mimic)
        return Revolute(j.name, j.axis, (0.0, 0.0, 0.0), j.limits, j.mimic)
    except (ValueError, KinematicsError) as exc:
        raise URDFError(f"joint {j.name!r}{doc.where(j)}: {exc}") from None


def _origin(T: np.ndarray, where: str) -> str:
    if np.linalg.det(T[:3, :3]) < 0:
        raise URDFError(f"{where}: a left-handed frame cannot be written to URDF (rpy describes rotations only)")
    xyz = " ".join(repr(float(x)) for x in T[:3, 3])
    rpy = " ".join(repr(float(x)) for x in matrix_to_rpy(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def urdf_text(d: RobotDescription) -> str:
    """URDF text of a robot description. Names are XML-escaped; movable joints are written in
    ``joint_names`` order and the base and tool in a comment, so reading it back gives the same robot.
    A revolute joint about a line off the frame origin gets a helper link ``<frame>__axis``.

    Parameters
    ----------
    d : RobotDescription
        E.g. ``robot.description``.

    Returns
    -------
    str
    """
    t = d.tree
    q = quoteattr
    out = [
        '<?xml version="1.0" encoding="utf-8"?>',
        f"<robot name={q(d.name)}>",
        f"  <!-- framekin base={q(d.base)} tool={q(d.tool)} -->",
    ]
    rank = {n: i for i, n in enumerate(d.joint_names)}
    joints_xml: list[tuple[float, str]] = []
    for n in t.names:
        out.append(f"  <link name={q(n)}/>")
        p = t.parent(n)
        if p is None:
            continue
        P, j = t.pose(n), t.joint(n)
        if j is None or j.dof == 0:
            joints_xml.append(
                (
                    np.inf,
                    f'  <joint name={q(p + "__to__" + n)} type="fixed"><parent link={q(p)}/>'
                    f"<child link={q(n)}/>{_origin(P, f'frame {n!r}')}</joint>",
                )
            )
            continue
        child = n
        point = j.point if isinstance(j, Revolute) else np.zeros(3)
        if np.any(point != 0):
            # P·T(p)·R(q)·T(−p): the joint sits at P·T(p); a fixed T(−p) leads on to the real child.
            child = f"{n}__axis"
            out.append(f"  <link name={q(child)}/>")
            Tp, Tm = np.eye(4), np.eye(4)
            Tp[:3, 3], Tm[:3, 3] = point, -point
            joints_xml.append(
                (
                    np.inf,
                    f'  <joint name={q(n + "__offset")} type="fixed"><parent link={q(child)}/>'
                    f"<child link={q(n)}/>{_origin(Tm, f'frame {n!r}')}</joint>",
                )
            )
            P = P @ Tp
        kind = "prismatic" if isinstance(j, Prismatic) else ("continuous" if j.limits is None else "revolute")
        lim = (
            ""
            if j.limits is None
            else f'<limit lower="{j.limits[0]!r}" upper="{j.limits[1]!r}" effort="0" velocity="0"/>'
        )
        mim = (
            ""
            if j.mimic is None
            else f'<mimic joint={q(j.mimic[0])} multiplier="{j.mimic[1]!r}" offset="{j.mimic[2]!r}"/>'
        )
        axis = " ".join(repr(float(x)) for x in j.axis)  # type: ignore[attr-defined]  # Revolute or Prismatic
        joints_xml.append(
            (
                rank.get(j.name, np.inf),
                f'  <joint name={q(j.name)} type="{kind}"><parent link={q(p)}/><child link={q(child)}/>'
                f'{_origin(P, f"frame {n!r}")}<axis xyz="{axis}"/>{lim}{mim}</joint>',
            )
        )
    joints_xml.sort(key=lambda x: x[0])  # stable: the rest keep tree order
    return "\n".join(out + [x for _, x in joints_xml] + ["</robot>"]) + "\n"
