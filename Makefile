# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[all,test,dev,docs]"
	touch $@

.PHONY: demo test check docs bench install clean-numba
install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/python -m framekin demo --out out

test: $(VENV)/.installed
	$(BIN)/python -m pytest -q -p no:cacheprovider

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

# numba drops a cached kernel when its own file changes, not when a kernel it calls from another
# file does: after editing one kernel module in a checkout, clear them all.
clean-numba:
	find frames kinematics -name '*.nbi' -delete -o -name '*.nbc' -delete
