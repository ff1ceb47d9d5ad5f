# dfem: `make demo` and `make test` set everything up on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.dfem-installed
OUT ?= out

.PHONY: demo test bench lint meshes compile clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Reinstall only when the package metadata changes (editable install: code edits need nothing).
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	$(BIN)/dfem compile
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dfem demo -o $(OUT)/demo

# both cores (pytest-xdist, at most two processes); the workers share numba's cache
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --maxprocesses 2

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py $(BENCH_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check .

# the numba kernels, compiled once per dfem source (the install step does it too)
compile: $(STAMP)
	$(BIN)/dfem compile

meshes: $(STAMP)
	$(BIN)/dfem meshes

clean:
	rm -rf $(OUT) .pytest_cache
