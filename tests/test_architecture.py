"""The layout's rules (DESIGN.md), read from the sources: no private name or private module of one
package is imported by another, and every sub-package ships in the wheel (it has an __init__)."""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("frames", "kinematics", "drivers", "framekin")


def _imports(path: pathlib.Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, []


@pytest.mark.slow
def test_no_private_name_crosses_a_package():
    bad = []
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for line, module, names in _imports(path):
                top = module.split(".")[0]
                if top not in PACKAGES or top == pkg:
                    continue
                private_module = any(part.startswith("_") for part in module.split(".")[1:])
                private_names = [n for n in names if n.startswith("_")]
                if private_module or private_names:
                    bad.append(f"{path.relative_to(ROOT)}:{line}: {module} {private_names}")
    assert not bad, "\n".join(bad)


def test_every_package_directory_is_a_package():
    for pkg in PACKAGES:
        for d in [ROOT / pkg, *(p for p in (ROOT / pkg).rglob("*") if p.is_dir() and p.name != "__pycache__")]:
            if any(d.glob("*.py")):
                assert (d / "__init__.py").exists(), d
