"""Every tutorial under docs/tutorials runs as written: its python blocks, in order, in one namespace,
in a scratch folder (each page checks its own results against values worked another way)."""

import os
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs" / "tutorials").glob("*.md"))
MARKS = {"sim-recording.md": [pytest.mark.realtime]}  # drives the simulated controller at its clock rate


def _blocks(page: pathlib.Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), re.S)


@pytest.mark.slow
@pytest.mark.parametrize("page", [pytest.param(p, id=p.name, marks=MARKS.get(p.name, [])) for p in PAGES])
def test_tutorial_runs_as_written(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("CI", os.environ.get("CI", "1"))  # pictures off screen
    blocks = _blocks(page)
    assert blocks, f"{page.name} has no python block"
    ns: dict = {"__name__": "__tutorial__"}
    for k, code in enumerate(blocks):
        exec(compile(code, f"docs/tutorials/{page.name} (block {k + 1})", "exec"), ns)


def test_every_tutorial_is_in_the_site_navigation():
    nav = (ROOT / "mkdocs.yml").read_text()
    assert PAGES and all(f"tutorials/{p.name}" in nav for p in PAGES)
