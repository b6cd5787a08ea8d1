"""Old import path of :mod:`drivers.sim.simulator` (kept working)."""

from drivers.sim.simulator import *  # noqa: F403
from drivers.sim.simulator import __all__  # noqa: F401
