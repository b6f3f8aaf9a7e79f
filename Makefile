# Two commands do everything from a fresh clone: `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: run test bench lint clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Stamps re-install only when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.installed

run: $(VENV)/.installed
	MPLBACKEND=Agg $(BIN)/aimc reproduce --out $(OUT)

test: $(VENV)/.installed-test
	$(BIN)/ruff check .
	MPLBACKEND=Agg $(BIN)/python -m pytest

bench: $(VENV)/.installed-test
	MPLBACKEND=Agg $(BIN)/python -m benchmarks

lint: $(VENV)/.installed-test
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache
	find src -name "*.nbi" -delete -o -name "*.nbc" -delete  # numba caches
