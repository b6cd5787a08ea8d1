"""The README stays true: its two set-up commands and its worked example."""

import pathlib
import re

import numpy as np

README = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def test_first_two_commands_are_demo_and_test():
    block = re.search(r"```sh\n(.*?)```", README, re.S).group(1).splitlines()
    assert block[0].startswith("make demo") and block[1].startswith("make test")
    mk = (pathlib.Path(__file__).resolve().parents[1] / "Makefile").read_text()
    assert "python -m framekin demo" in mk and "-m pytest" in mk


def test_worked_example_runs_and_prints_what_it_says():
    code = re.search(r"A worked example.*?```python\n(.*?)```", README, re.S).group(1)
    ns: dict = {}
    exec(compile(code, "README", "exec"), ns)
    T = ns["T"]
    np.testing.assert_allclose(T @ [1, 0, 0, 1], [1, 1, 0, 1], atol=1e-15)
    np.testing.assert_allclose(ns["tree"].transform_points([0, 0, 0], "table", "camera"), [1, 0, 1.3], atol=1e-15)


def test_twenty_line_example_sees_the_tool_from_the_camera():
    code = re.search(r"## Twenty lines.*?```python\n(.*?)```", README, re.S).group(1)
    assert len(code.strip().splitlines()) <= 20
    ns: dict = {}
    exec(compile(code, "README", "exec"), ns)
    # by hand: the tool in world is the table's offset plus FK; the camera looks down with y flipped
    p_world = np.array([0.5, 0, 0.75]) + ns["T_base_tool"][:3, 3]
    expected = [p_world[0] - 0.5, -(p_world[1] - 0.4), -(p_world[2] - 2.0)]
    np.testing.assert_allclose(ns["T_camera_tool"][:3, 3], expected, atol=1e-14)


def test_readme_is_a_front_door():
    assert len(README.splitlines()) <= 300
    for link in re.findall(r"\]\((docs/[^)#]+)", README):
        assert (pathlib.Path(__file__).resolve().parents[1] / link).exists(), link
