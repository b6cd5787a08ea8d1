"""frames: homogeneous transforms of the seed chapter, rotations, named frame trees and frames in time.

Conventions: metres and radians; column vectors, ``p_A = T_A_B @ p_B``; the seed's
row-vector matrices are the transposes (``M_seed == T.T``, see :mod:`frames.textbook`);
quaternions ``(x, y, z, w)``; UR pose vectors ``[x, y, z, rx, ry, rz]``.
"""

from typing import TYPE_CHECKING, Any

from frames import rotations, transforms
from frames.errors import (
    ConnectivityError,
    CycleError,
    DuplicateFrameError,
    ExtrapolationError,
    FrameError,
    FrameFileError,
    FramekinError,
    InvalidTimeError,
    InvalidTransformError,
    LookupTimeoutError,
    UnknownFrameError,
    UnknownJointError,
)
from frames.poses import interpolate, transform
from frames.rotations import (
    matrix_to_pose,
    matrix_to_quat,
    matrix_to_rotvec,
    matrix_to_rpy,
    pose_error,
    pose_to_matrix,
    quat_to_matrix,
    rotvec_to_matrix,
    rpy_to_matrix,
)
from frames.transforms import (
    align_z,
    apply,
    axis_angle,
    blocks,
    coordinate_change,
    invert,
    rot_x,
    rot_y,
    rot_z,
    rotation_about_line,
    scaling,
    translation,
)
from frames.tree import FrameTree

__all__ = [
    "FrameTree",
    "TransformBuffer",
    "ConnectivityError",
    "ExtrapolationError",
    "LookupTimeoutError",
    "InvalidTimeError",
    "FramekinError",
    "FrameError",
    "UnknownFrameError",
    "UnknownJointError",
    "DuplicateFrameError",
    "CycleError",
    "InvalidTransformError",
    "FrameFileError",
    "transforms",
    "rotations",
    "textbook",
    "translation",
    "scaling",
    "rot_x",
    "rot_y",
    "rot_z",
    "axis_angle",
    "rotation_about_line",
    "align_z",
    "coordinate_change",
    "invert",
    "apply",
    "blocks",
    "rotvec_to_matrix",
    "matrix_to_rotvec",
    "quat_to_matrix",
    "matrix_to_quat",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "pose_to_matrix",
    "matrix_to_pose",
    "pose_error",
    "transform",
    "interpolate",
]
if TYPE_CHECKING:
    from frames import textbook
    from frames.buffer import TransformBuffer

# Loaded on first use, so that a script that only needs a tree does not pay for them at import.
_LAZY = {"TransformBuffer": ("buffer", "TransformBuffer"), "textbook": ("textbook", None)}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        mod = importlib.import_module(f"{__name__}.{module}")
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            v = version("framekin")  # written once, in pyproject.toml
        except PackageNotFoundError:  # a source checkout that is not installed: read pyproject.toml
            v = _version_from_checkout()
        globals()["__version__"] = v
        return v
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _version_from_checkout() -> str:
    import pathlib
    import re

    try:
        text = (pathlib.Path(__file__).resolve().parents[1] / "pyproject.toml").read_text(encoding="utf-8")
    except OSError:
        return "unknown"
    m = re.search(r'(?m)^version\s*=\s*"([^"]+)"', text)
    return f"{m.group(1)} (source checkout, not installed)" if m else "unknown"
