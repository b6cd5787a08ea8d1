"""Old import path of :mod:`drivers.ur.monitor` (kept working)."""

from drivers.ur.monitor import *  # noqa: F403
from drivers.ur.monitor import __all__  # noqa: F401
