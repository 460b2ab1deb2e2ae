# Two commands on a fresh machine: `make drill` runs the main job, `make test` runs the tests.
# Each creates .venv and installs Fireline into it on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: drill test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

drill: $(STAMP)
	$(BIN)/fireline drill --plot out/latest

# Tests of live processes time things on the wall clock: on a shared, loaded machine one
# rerun separates a slow moment from a fault (a rerun is reported in the summary, an "R").
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --reruns 1 --reruns-delay 2

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/fireline bench

clean:
	rm -rf $(VENV)
