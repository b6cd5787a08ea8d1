"""frames: homogeneous transforms of the seed chapter, rotations, named frame trees and frames in time.

Conventions: metres and radians; column vectors, ``p_A = T_A_B @ p_B``; the seed's
row-vector matrices are the transposes (``M_seed == T.T``, see :mod:`frames.textbook`);
quaternions ``(x, y, z, w)``; UR pose vectors ``[x, y, z, rx, ry, rz]``.
"""

from . import rotations, textbook, transforms
from .buffer import TransformBuffer
from .errors import (
    ConnectivityError,
    CycleError,
    DuplicateFrameError,
    ExtrapolationError,
    FrameError,
    FrameFileError,
    InvalidTransformError,
    LookupTimeoutError,
    UnknownFrameError,
    UnknownJointError,
)
from .rotations import (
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
from .transforms import (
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
from .tree import FrameTree

__all__ = [
    "FrameTree",
    "TransformBuffer",
    "ConnectivityError",
    "ExtrapolationError",
    "LookupTimeoutError",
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
]
from importlib.metadata import PackageNotFoundError as _NotInstalled
from importlib.metadata import version as _version

try:
    __version__ = _version("framekin")  # written once, in pyproject.toml
except _NotInstalled:  # a source tree that is not installed
    __version__ = "unknown"
