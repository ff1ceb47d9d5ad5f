# dfem: `make demo` and `make test` set everything up on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.dfem-installed
OUT ?= out

.PHONY: demo test bench peers lint meshes docs compile clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Reinstall only when the package metadata changes (editable install: code edits need nothing).
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test,docs]"
	$(BIN)/dfem compile
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dfem demo -o $(OUT)/demo

# both cores (pytest-xdist, at most two processes); the workers share numba's cache; the
# fifteen slowest tests are listed at the end (where the suite's time goes)
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --maxprocesses 2 --durations=15

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py $(BENCH_ARGS)

# The peer benchmark (benchmarks/peers/run.py): Kratos Multiphysics in its own venv, never in
# dfem's. PEERS_ARGS=--quick for a small mesh only.
PEER_VENV := .venv-peers
KRATOS_VERSION ?= 10.4.4

$(PEER_VENV)/bin/python:
	$(PY) -m venv $(PEER_VENV)
	$(PEER_VENV)/bin/python -m pip install --quiet "KratosMultiphysics==$(KRATOS_VERSION)" \
		"KratosStructuralMechanicsApplication==$(KRATOS_VERSION)" numpy

peers: $(STAMP) $(PEER_VENV)/bin/python
	$(BIN)/python benchmarks/peers/run.py --peer-python $(PEER_VENV)/bin/python $(PEERS_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/lint-imports

# The documentation site into docs/_build/html; any warning fails the build.
docs: $(STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs docs/_build/html

# the numba kernels, compiled once per dfem source (the install step does it too)
compile: $(STAMP)
	$(BIN)/dfem compile

meshes: $(STAMP)
	$(BIN)/dfem meshes

clean:
	rm -rf $(OUT) .pytest_cache docs/_build docs/generated docs/gallery docs/api.rst
