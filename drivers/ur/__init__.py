"""drivers.ur: a real UR arm over ur_rtde: the driver (:mod:`drivers.ur.driver`, ``URDriver``), the
probe and the worker process that reads it, the monitor and its plots. ur_rtde is imported only
when used (extra ``ur``).
"""

from drivers.ur.driver import *  # noqa: F403
from drivers.ur.driver import __all__  # noqa: F401
