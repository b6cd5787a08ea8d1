"""The catalog facts of a Universal Robots arm, declared: :class:`URRobot` and :class:`Calibration`.

Kept apart from :mod:`kinematics.ur` (the catalog and its builder) so that the
closed-form solver :mod:`kinematics.ur.analytic_ik` needs only this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from frames import FrameTree
from kinematics.robot import Robot

__all__ = ["URRobot", "Calibration"]


@dataclass
class Calibration:
    """Factory calibration deltas (``calibration.conf`` ``[mounting]``), six values each.

    Attributes
    ----------
    delta_theta, delta_a, delta_d, delta_alpha : ndarray
    """

    delta_theta: np.ndarray = field(default_factory=lambda: np.zeros(6))
    delta_a: np.ndarray = field(default_factory=lambda: np.zeros(6))
    delta_d: np.ndarray = field(default_factory=lambda: np.zeros(6))
    delta_alpha: np.ndarray = field(default_factory=lambda: np.zeros(6))

    KEYS = ("delta_theta", "delta_a", "delta_d", "delta_alpha")

    def to_conf(self) -> str:
        """Text in the controller's ``calibration.conf`` form."""

        def fmt(v: np.ndarray) -> str:
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"

        return "[mounting]\n" + "".join(f"{k} = {fmt(getattr(self, k))}\n" for k in self.KEYS)


class URRobot(Robot):
    """A catalog UR arm: a :class:`Robot` whose catalog facts are declared fields.

    Attributes
    ----------
    model_name : str
        The catalog key (``"ur5e"``).
    dh : ndarray (6, 4)
        The DH rows ``d, a, alpha, theta_offset`` the model is built from (calibrated if given).
    nominal_dh : ndarray (6, 4)
        UR's published rows for the model.
    calibration : Calibration or None
    tcp_offset : ndarray (6,) or None
        The TCP as a UR pose vector in ``tool0``.

    Parameters
    ----------
    tree : FrameTree
        A frame tree.
    base : str
        A frame name (default: the robot's base).
    tool : str
    joint_names : Sequence[str], optional
    name : str, optional
        A name.
    model_name : str
    dh, nominal_dh : ndarray
    calibration : Calibration, optional
    tcp_offset : ndarray, optional
    """

    def __init__(
        self,
        tree: FrameTree,
        base: str,
        tool: str,
        joint_names: Sequence[str] | None = None,
        name: str = "ur",
        *,
        model_name: str,
        dh: np.ndarray,
        nominal_dh: np.ndarray,
        calibration: Calibration | None = None,
        tcp_offset: np.ndarray | None = None,
    ) -> None:
        super().__init__(tree, base, tool, joint_names, name)
        self.model_name = model_name
        self.dh = np.array(dh, dtype=float)
        self.nominal_dh = np.array(nominal_dh, dtype=float)
        self.dh.flags.writeable = self.nominal_dh.flags.writeable = False
        self._nominal = bool(np.array_equal(self.dh, self.nominal_dh))
        self.calibration = calibration
        self.tcp_offset = None if tcp_offset is None else np.array(tcp_offset, dtype=float)

    @property
    def is_nominal(self) -> bool:
        """True when the DH rows are UR's published ones (the closed form is then exact)."""
        return self._nominal

    # The names of the first release.
    @property
    def ur_model(self) -> str:
        """The first release's name of :attr:`model_name`."""
        return self.model_name

    @property
    def ur_dh(self) -> np.ndarray:
        """The first release's name of :attr:`dh`."""
        return self.dh
