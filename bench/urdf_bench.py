"""Loading large URDF files: a serial chain of 100,000 links, in file order and reversed."""

from __future__ import annotations

import time

from kinematics import Robot

from ._timing import row


def chain_urdf(n: int, reverse: bool) -> str:
    links = [f'<link name="l{i}"/>' for i in range(n + 1)]
    joints = [
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>'
        for i in range(n)
    ]
    if reverse:
        links.reverse()
        joints.reverse()
    return "<robot name='c'>" + "".join(links + joints) + "</robot>"


def run(quick: bool = False) -> None:
    n = 10_000 if quick else 100_000
    print(f"\nurdf: a chain of {n:,} links")
    row("", "load (s)")
    for reverse in (False, True):
        text = chain_urdf(n, reverse)
        s = time.perf_counter()
        r = Robot.from_urdf(text)
        dt = time.perf_counter() - s
        assert r.dof == n
        row(f"framekin Robot.from_urdf ({'reversed' if reverse else 'file order'})", f"{dt:.2f}")
