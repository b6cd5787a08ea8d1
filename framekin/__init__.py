"""framekin's command line (``framekin ...`` or ``python -m framekin ...``).

The library itself is the three packages ``frames``, ``kinematics`` and ``drivers``.
"""

from importlib.metadata import PackageNotFoundError as _NotInstalled
from importlib.metadata import version as _version

try:
    __version__ = _version("framekin")  # written once, in pyproject.toml
except _NotInstalled:  # a source tree that is not installed
    __version__ = "unknown"
