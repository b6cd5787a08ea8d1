"""framekin's command line (``framekin ...`` or ``python -m framekin ...``).

The library itself is the three packages ``frames``, ``kinematics`` and ``drivers``.
"""

__version__ = "0.1.0"
