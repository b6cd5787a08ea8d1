# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(VENV)/.installed: pyproject.toml CMakeLists.txt $(wildcard core/*.cpp core/*.hpp) | $(BIN)/python
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[all,test,dev,docs]"
	touch $@

.PHONY: demo test test-compiled test-numpy test-fast wheel-check check docs bench install
install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/python -m framekin demo --out out

# The whole suite on the compiled core, then again on the numpy path that checks it (there
# without the tests marked heavy, calibrated UR IK on 900,000 poses takes minutes in numpy, and
# realtime, the simulated controller's 500 Hz clock, which the numpy path cannot promise).
# test-fast: everything but the tests marked slow (0.4 s or more each), under a minute.
test: test-compiled test-numpy

test-compiled: $(VENV)/.installed
	$(BIN)/python -m pytest -q -p no:cacheprovider

test-numpy: $(VENV)/.installed
	FRAMEKIN_BACKEND=numpy $(BIN)/python -m pytest -q -p no:cacheprovider -m "not heavy and not realtime"

test-fast: $(VENV)/.installed
	$(BIN)/python -m pytest -q -p no:cacheprovider -m "not slow"

# A wheel built as a user's pip builds it, installed into a fresh venv, answers.
wheel-check: $(VENV)/.installed
	rm -rf build/wheel-check && $(BIN)/python -m build --wheel -C build-dir=build/wheel-check/cmake --outdir build/wheel-check/dist . >/dev/null
	$(PY) -m venv build/wheel-check/venv
	build/wheel-check/venv/bin/pip install -q build/wheel-check/dist/*.whl
	cd build/wheel-check && venv/bin/python -c "$$WHEEL_SMOKE"

# Lint, format, types, layers: CI fails on any finding.
check: $(VENV)/.installed
	$(BIN)/ruff check frames kinematics drivers framekin tests bench
	$(BIN)/ruff format --check frames kinematics drivers framekin tests bench
	$(BIN)/mypy
	$(BIN)/lint-imports

docs: $(VENV)/.installed
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict -q

bench: $(VENV)/.installed
	$(BIN)/pip install -q -e ".[bench]"
	$(BIN)/python -m bench

export WHEEL_SMOKE
define WHEEL_SMOKE
import numpy as np
from frames import backend
from kinematics import ur
assert backend.name().startswith("compiled"), backend.name()
r = ur.model("ur5e")
T = r.fk(np.zeros(6))
assert abs(T[0, 3] + 0.8172) < 1e-12, T
assert ur.ik(r, T).valid.any()
print("wheel:", backend.name(), "UR5e x at q = 0:", T[0, 3])
endef
