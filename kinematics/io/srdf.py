"""SRDF files (MoveIt's semantic robot description): planning groups, end effectors, named
group states and the collision pairs to skip, for :meth:`kinematics.Robot.from_urdf`.

A group is any mix of ``<joint>``, ``<link>`` (the joint that moves the link), ``<chain
base_link= tip_link=>`` (the joints on the way) and nested ``<group>`` elements; its joints are
those the robot moves, in the robot's joint order. A group's default tool is the
``parent_link`` of the end effector whose ``parent_group`` is the group (or, as many files
write it, whose ``group`` is), else the tip of its last chain. ``<group_state>`` values are
named configurations.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

from frames.checks import read_bytes
from kinematics.errors import KinematicsError

__all__ = ["SRDF", "SRDFError", "read_srdf", "group_joints", "group_tool", "group_states"]


class SRDFError(KinematicsError, ValueError):
    """An SRDF that cannot be read or names what the robot does not have."""


@dataclass
class Group:
    """One ``<group>``: its elements as written."""

    joints: list[str] = field(default_factory=list)
    links: list[str] = field(default_factory=list)
    chains: list[tuple[str, str]] = field(default_factory=list)
    groups: list[str] = field(default_factory=list)


@dataclass
class SRDF:
    """What an SRDF says (names as written; :func:`check_names` holds them against a robot).

    Attributes
    ----------
    groups : dict[str, Group]
    end_effectors : list[dict[str, str]]
    states : dict[str, dict[str, dict[str, float]]]
        Group -> state name -> joint -> value
    disabled : set[frozenset[str]]
    path : str
    """

    groups: dict[str, Group]
    end_effectors: list[dict[str, str]]
    states: dict[str, dict[str, dict[str, float]]]  # group -> state name -> joint -> value
    disabled: set[frozenset[str]]
    path: str = "<text>"


def read_srdf(path_or_text: Any) -> SRDF:
    """Parse an SRDF file or text (a string starting with ``<``).

    Raises
    ------
    SRDFError
        Not readable, not XML, or an element without the attributes it needs (named with its
        line).

    Parameters
    ----------
    path_or_text : str or path-like

    Returns
    -------
    SRDF
    """
    text = isinstance(path_or_text, str) and path_or_text.lstrip().startswith("<")
    where = "<text>" if text else str(path_or_text)
    data = path_or_text if text else read_bytes(path_or_text, SRDFError, "SRDF")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise SRDFError(f"SRDF {where}: not XML ({exc})") from None

    def need(el: ET.Element, *names: str) -> list[str]:
        vals = [el.get(n) for n in names]
        if not all(vals):
            raise SRDFError(f"SRDF {where}: <{el.tag}> needs {', '.join(names)}, got {dict(el.attrib)}")
        return [str(v) for v in vals]

    groups: dict[str, Group] = {}
    for g in root.findall("group"):  # the robot's own groups (a <group> inside one is a reference)
        (name,) = need(g, "name")
        grp = groups.setdefault(name, Group())
        for el in g:
            if el.tag == "joint":
                grp.joints.append(need(el, "name")[0])
            elif el.tag == "link":
                grp.links.append(need(el, "name")[0])
            elif el.tag == "chain":
                base, tip = need(el, "base_link", "tip_link")
                grp.chains.append((base, tip))
            elif el.tag == "group":
                grp.groups.append(need(el, "name")[0])
    ees = [
        {
            "name": e.get("name", ""),
            "parent_link": need(e, "parent_link")[0],
            "group": e.get("group", ""),
            "parent_group": e.get("parent_group", ""),
        }
        for e in root.iter("end_effector")
    ]
    states: dict[str, dict[str, dict[str, float]]] = {}
    for s in root.iter("group_state"):
        name, group = need(s, "name", "group")
        vals: dict[str, float] = {}
        for j in s.iter("joint"):
            jn, v = need(j, "name", "value")
            try:
                x = float(v.split()[0])
            except (ValueError, IndexError):
                x = math.nan
            if not math.isfinite(x):
                raise SRDFError(f"SRDF {where}: group_state {name!r}: joint {jn!r} value {v!r} is not a number")
            vals[jn] = x
        states.setdefault(group, {})[name] = vals
    disabled = {frozenset(need(d, "link1", "link2")) for d in root.iter("disable_collisions")}
    return SRDF(groups, ees, states, disabled, where)


def check_names(srdf: SRDF, robot, joints: set[str]) -> None:
    """Every joint (of ``joints``: the URDF's, fixed ones included) and link the SRDF names exists
    in ``robot``; SRDFError naming the first that does not."""
    links = set(robot.tree.names)
    for gname, g in srdf.groups.items():
        for j in g.joints:
            if j not in joints:
                raise SRDFError(f"SRDF {srdf.path}: group {gname!r} names joint {j!r}, which the robot does not have")
        for link in g.links + [x for c in g.chains for x in c]:
            if link not in links:
                raise SRDFError(f"SRDF {srdf.path}: group {gname!r} names link {link!r}, which the robot does not have")
        for sub in g.groups:
            if sub not in srdf.groups:
                raise SRDFError(
                    f"SRDF {srdf.path}: group {gname!r} names group {sub!r}, which the SRDF does not define"
                )
    for e in srdf.end_effectors:
        if e["parent_link"] not in links:
            raise SRDFError(
                f"SRDF {srdf.path}: end effector {e['name']!r} has parent_link {e['parent_link']!r}, "
                "which the robot does not have"
            )
    for named in srdf.states.values():
        for sname, vals in named.items():
            for j in vals:
                if j not in joints:
                    raise SRDFError(
                        f"SRDF {srdf.path}: group_state {sname!r} names joint {j!r}, which the robot does not have"
                    )
    for pair in srdf.disabled:
        for link in pair:
            if link not in links:
                raise SRDFError(
                    f"SRDF {srdf.path}: disable_collisions names link {link!r}, which the robot does not have"
                )


def group_joints(srdf: SRDF, group: str, robot) -> list[str]:
    """The robot's moving joints in ``group`` (nested groups, links and chains resolved), in the
    robot's joint order.

    Parameters
    ----------
    srdf : SRDF
        An SRDF file (or its text).
    group : str
    robot : Robot
        The model (built once).

    Returns
    -------
    list of str
    """
    if group not in srdf.groups:
        raise SRDFError(f"SRDF {srdf.path}: no group {group!r}; groups: {sorted(srdf.groups)}")
    tree = robot.tree
    found: set[str] = set()
    seen: set[str] = set()

    def joint_of(link: str) -> str | None:
        j = tree.joint(link)
        return None if j is None or j.dof == 0 else j.name

    def walk(name: str) -> None:
        if name in seen:
            raise SRDFError(f"SRDF {srdf.path}: group {name!r} contains itself")
        seen.add(name)
        g = srdf.groups[name]
        found.update(g.joints)
        for link in g.links:
            j = joint_of(link)
            if j:
                found.add(j)
        for base, tip in g.chains:
            f = tip
            while f != base:
                j = joint_of(f)
                if j:
                    found.add(j)
                parent = tree.parent(f)
                if parent is None:
                    raise SRDFError(f"SRDF {srdf.path}: group {name!r}: chain tip {tip!r} is not below {base!r}")
                f = parent
        for sub in g.groups:
            walk(sub)
        seen.discard(name)

    walk(group)
    return [j for j in robot.joint_names if j in found]


def group_tool(srdf: SRDF, group: str) -> str | None:
    """The default tool of ``group``: its end effector's parent link, else its last chain's tip.

    Parameters
    ----------
    srdf : SRDF
        An SRDF file (or its text).
    group : str

    Returns
    -------
    str or None
    """
    for key in ("parent_group", "group"):
        for e in srdf.end_effectors:
            if e[key] == group:
                return e["parent_link"]
    g = srdf.groups.get(group)
    return g.chains[-1][1] if g is not None and g.chains else None


def group_states(srdf: SRDF, joints: list[str]) -> dict[str, dict[str, float]]:
    """Named configurations that give every one of ``joints`` a value (from any group's states).

    Parameters
    ----------
    srdf : SRDF
        An SRDF file (or its text).
    joints : list of str
        Joint values by name (rad; arrays for a batch).

    Returns
    -------
    dict
        State name → joint → value.
    """
    out: dict[str, dict[str, float]] = {}
    for named in srdf.states.values():
        for name, vals in named.items():
            if all(j in vals for j in joints):
                out.setdefault(name, {j: vals[j] for j in joints})
    return out
