"""The error hierarchy (DESIGN.md): one root, a branch per layer, each error also the built-in it
behaves like, so that ``except KeyError`` and ``except FramekinError`` both work."""

import pytest

import drivers.errors as de
import frames.errors as fe
import kinematics.errors as ke
from frames import FramekinError


@pytest.mark.parametrize(
    "cls, branch, builtin",
    [
        (fe.UnknownFrameError, fe.FrameError, KeyError),
        (fe.InvalidTransformError, fe.FrameError, ValueError),
        (fe.LookupTimeoutError, fe.FrameError, TimeoutError),
        (fe.ExtrapolationError, fe.FrameError, ValueError),
        (ke.JointValueError, ke.KinematicsError, ValueError),
        (ke.URDFError, ke.KinematicsError, ValueError),
        (de.DriverConnectionError, de.DriverError, ConnectionError),
        (de.DriverDataError, de.DriverError, ValueError),
    ],
)
def test_every_error_is_its_layer_the_root_and_its_builtin(cls, branch, builtin):
    assert issubclass(cls, branch) and issubclass(cls, FramekinError) and issubclass(cls, builtin)


def test_the_layers_are_separate_branches():
    # a driver's connection error is no geometry error, and no kinematics error either
    assert not issubclass(de.DriverError, fe.FrameError) and not issubclass(ke.KinematicsError, fe.FrameError)
    assert not issubclass(de.DriverError, ke.KinematicsError)
