# Two entry points, each doing its own set-up in .venv (works where the system
# Python refuses global installs, PEP 668):
#   make run    install, then run the main job (rotorcosim run, default scenario)
#   make test   install with test extras, then run the test suite on every core (pytest-xdist)
#   make test-fast   the same without the tests marked slow (notebooks, long co-simulations)
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.rotorcosim-installed

.PHONY: run test test-fast install clean-venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/rotorcosim run $(ARGS)

test: $(STAMP)
	$(BIN)/python -m pytest -n auto $(PYTEST_ARGS)

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -n auto $(PYTEST_ARGS)

clean-venv:
	rm -rf $(VENV)
