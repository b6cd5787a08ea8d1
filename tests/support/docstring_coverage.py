"""Which public functions and methods (with arguments) of frames, kinematics and drivers have a
numpydoc ``Parameters`` section: the measure behind the docs' API reference."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

PACKAGES = ("frames", "kinematics", "drivers")


def _public_modules():
    for name in PACKAGES:
        pkg = importlib.import_module(name)
        yield pkg
        for info in pkgutil.walk_packages(pkg.__path__, name + "."):
            if any(part.startswith("_") for part in info.name.split(".")):
                continue
            try:
                yield importlib.import_module(info.name)
            except ImportError:  # an optional dependency missing: its module is not public here
                continue


def _takes_arguments(fn) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return any(p.name not in ("self", "cls") for p in sig.parameters.values())


def public_callables() -> dict[str, object]:
    """``module.name`` (or ``module.Class.method``) → the function, for every public callable with
    arguments defined in a public module's ``__all__`` (each counted once, where it is defined)."""
    out: dict[str, object] = {}
    for mod in _public_modules():
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__ and _takes_arguments(obj):
                out[f"{mod.__name__}.{name}"] = obj
            elif inspect.isclass(obj) and obj.__module__ == mod.__name__:
                protocol = getattr(obj, "_is_protocol", False)  # a typing.Protocol: no constructor to document
                for attr, member in vars(obj).items():
                    if (attr.startswith("_") and attr != "__init__") or (protocol and attr == "__init__"):
                        continue
                    fn = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
                    if inspect.isfunction(fn) and fn.__name__ != "<lambda>" and _takes_arguments(fn):
                        out[f"{mod.__name__}.{name}.{attr}"] = fn
    return out


def documented(fn) -> bool:
    """A numpydoc ``Parameters`` section; an ``__init__`` may leave it to its class's docstring, whose
    ``Attributes`` section documents a dataclass's or named tuple's fields (its generated ``__init__``)."""
    doc = inspect.getdoc(fn) or ""
    if "Parameters\n----------" in doc:
        return True
    if fn.__name__ == "__init__":
        owner = fn.__qualname__.rsplit(".", 1)[0]
        mod = inspect.getmodule(fn) or importlib.import_module(fn.__module__)
        cls_doc = inspect.getdoc(getattr(mod, owner, None)) or ""
        return "Parameters\n----------" in cls_doc or "Attributes\n----------" in cls_doc
    return False


def coverage() -> tuple[int, int, list[str]]:
    """(documented, total, the names lacking a section)."""
    items = public_callables()
    missing = sorted(k for k, fn in items.items() if not documented(fn))
    return len(items) - len(missing), len(items), missing
