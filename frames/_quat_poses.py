"""Rigid poses as seven numbers ``(x, y, z, qx, qy, qz, qw)``: composition, in one formula that plain
floats, numpy columns and the compiled kernels (numba) all use."""

from __future__ import annotations

from typing import Any


def compose7(a: Any, b: Any) -> tuple:
    """``a ∘ b``: ``t = ta + R(qa)·tb``, ``q = qa·qb`` (a tuple of seven floats or arrays)."""
    ax, ay, az, qx, qy, qz, qw = a
    bx, by, bz, rx, ry, rz, rw = b
    # R(qa)·tb as tb + 2w(v × tb) + 2 v × (v × tb)
    cx, cy, cz = qy * bz - qz * by, qz * bx - qx * bz, qx * by - qy * bx
    cx, cy, cz = cx * 2.0, cy * 2.0, cz * 2.0
    dx, dy, dz = qy * cz - qz * cy, qz * cx - qx * cz, qx * cy - qy * cx
    return (
        ax + bx + qw * cx + dx,
        ay + by + qw * cy + dy,
        az + bz + qw * cz + dz,
        qw * rx + qx * rw + qy * rz - qz * ry,
        qw * ry - qx * rz + qy * rw + qz * rx,
        qw * rz + qx * ry - qy * rx + qz * rw,
        qw * rw - qx * rx - qy * ry - qz * rz,
    )


def inverse7(a: Any) -> tuple:
    """``a⁻¹ = (−R(q⁻¹)·t, q⁻¹)``: :func:`compose7` of ``(0, q⁻¹)`` and ``(−t, 1)``, written out (so that
    numba compiles it on its own)."""
    x, y, z, qx, qy, qz, qw = a
    px, py, pz, ux, uy, uz = -x, -y, -z, -qx, -qy, -qz
    cx, cy, cz = 2.0 * (uy * pz - uz * py), 2.0 * (uz * px - ux * pz), 2.0 * (ux * py - uy * px)
    dx, dy, dz = uy * cz - uz * cy, uz * cx - ux * cz, ux * cy - uy * cx
    return (px + qw * cx + dx, py + qw * cy + dy, pz + qw * cz + dz, ux, uy, uz, qw)
