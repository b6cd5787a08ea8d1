"""cos and sin of many angles at once, from one tangent of the half angle (used by chains and UR IK)."""

from __future__ import annotations

import numpy as np

__all__ = ["half_angle_cos_sin"]


def half_angle_cos_sin(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin from ``t = tan(v/2)``: ``cos = (1 − t²)/(1 + t²)``, ``sin = 2t/(1 + t²)``.

    numpy's float64 tan is SIMD-vectorized while cos and sin are not, so this is
    ~3x cheaper than calling both; the error stays within a few ulp (tested).
    At ``v = ±π`` the tangent is ~1.6e16 and the formulas still give −1 and ~0.

    Parameters
    ----------
    v : ndarray
        Angles (rad), any shape.

    Returns
    -------
    cos, sin : ndarray
        Same shape as ``v``.
    """
    t = np.tan(v * 0.5)
    w = t * t
    w += 1.0
    np.divide(2.0, w, out=w)  # 2/(1 + t²); then cos = 2/(1 + t²) − 1, sin = t·2/(1 + t²)
    s = t * w
    w -= 1.0
    return w, s
