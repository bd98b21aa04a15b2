# Two entry points for a fresh machine with Python 3.11+ and make:
#   make demo   - set up, then run a controller in the built-in simulator; leaves
#                 runs/demo.png (a picture of the run) and runs/demo.mcap (its log)
#   make test   - set up, then run the whole test suite
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: demo test setup bench clean

# the demo needs Scarab and what draws and records a run; the tests need the rest too
# (playwright, Ray, pyarrow...). setuptools' notes about editable installs are not for users.
PIP    := PYTHONWARNINGS=ignore $(BIN)/pip

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

$(VENV)/.installed-run: pyproject.toml | $(BIN)/python
	$(PIP) install -q -e '.[plot,mcap]'
	@touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(PIP) install -q -e '.[dev]'
	@touch $@ $(VENV)/.installed-run

setup: $(VENV)/.installed-dev

demo: $(VENV)/.installed-run
	@mkdir -p runs
	$(BIN)/scarab run specs/wanderer.yaml --sim worlds/arena.yaml --duration 60 --quiet --record runs/demo.mcap
	$(BIN)/scarab plot runs/demo.mcap -o runs/demo.png
	@echo "the run's picture: runs/demo.png; its log: runs/demo.mcap (scarab replay it, or open it in Foxglove)"

test: $(VENV)/.installed-dev
	$(BIN)/python -m pytest

bench: $(VENV)/.installed-dev
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) build *.egg-info
