"""drivers: real robots. ``drivers.ur.URDriver`` compares a UR arm with the model over ur_rtde;
``drivers.sim`` is a simulated UR controller that ur_rtde's clients drive. ur_rtde is imported only when used."""

from drivers.errors import DriverConnectionError, DriverDataError, DriverError, MissingDependencyError

__all__ = ["DriverError", "DriverConnectionError", "DriverDataError", "MissingDependencyError"]
