"""Where example-robot-data's published robots are (the test extra installs the package)."""

from __future__ import annotations

from pathlib import Path

import pytest


def example_robot_data_share() -> Path | None:
    """``cmeel.prefix/share`` of the installed package (its ``example-robot-data/robots`` hold the
    URDFs, SRDFs and meshes), or None where it is not installed."""
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        return Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share")))
    except PackageNotFoundError:
        return None


def example_robots() -> Path:
    """The package's ``robots`` folder; the test fails where the test extra left it out."""
    share = example_robot_data_share()
    if share is None:
        pytest.fail("example-robot-data is not installed (it comes with the test extra)")
    return share / "example-robot-data" / "robots"
