"""The version is written once (pyproject.toml) and read from a checkout too."""

import pathlib


def test_version_from_a_checkout_reads_pyproject():
    import re

    import frames

    text = (pathlib.Path(frames.__file__).resolve().parents[1] / "pyproject.toml").read_text()
    written = re.search(r'(?m)^version = "([^"]+)"', text).group(1)
    assert frames._version_from_checkout().startswith(written + " ")
