# The two front-door commands are `make demo` and `make test` (see README.md).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test lint bench regen figures clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/switchpot demo

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,bench]' || echo "benchmark peers unavailable: falling back to our own baselines"
	$(BIN)/python -m benchmarks

regen: $(STAMP)
	$(BIN)/switchpot regen

figures: $(STAMP)
	$(BIN)/switchpot figures --out figures

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache out figures
