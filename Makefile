# dmpjoin: `make demo` sets up and writes handwriting; `make test` sets up and runs lint, types, tests.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: demo test lint bench reproduce clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,robot,paper]"
	rm -f $(VENV)/.installed-*
	touch $@

demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/dmpjoin demo -o out

lint: $(STAMP)
	$(BIN)/ruff check src tests bench examples
	$(BIN)/ruff format --check src tests bench examples
	$(BIN)/mypy

test: lint
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[bench]"
	MPLBACKEND=Agg $(BIN)/python bench/run.py

reproduce: $(STAMP)
	MPLBACKEND=Agg $(BIN)/dmpjoin reproduce -o out/reproduce

clean:
	rm -rf $(VENV) out build *.egg-info src/*.egg-info .mypy_cache .pytest_cache .ruff_cache
