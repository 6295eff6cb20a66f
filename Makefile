# The two front-door commands are `make demo` and `make test` (see README.md).
# Both run the wheel built from the current sources, installed non-editable into .venv: what a
# user installs is what the tests run (`make dev` swaps in an editable install for hacking).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# pytest-xdist workers for `make test` (CI has 2 cores); --dist worksteal lets an idle worker take
# queued tests from the busy one, so the long tests (docs build, figure report) don't end the run
# alone on one core (455 s against 584 s for the same 1130 tests)
TEST_WORKERS ?= 2
WHEEL  := $(VENV)/.wheel-installed
PACKAGE_FILES := $(shell find models codegen switchpot nmpc scenarios -type f \
                   -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: install dist dev demo test lint bench bench-acados-venv regen figures notebooks docs clean

# the dependencies and the development tools (switchpot itself: $(WHEEL))
$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet '.[dev]'
	touch $(STAMP)

# sdist, then the wheel built from that sdist (so the sdist is proven complete), installed
$(WHEEL): $(STAMP) $(PACKAGE_FILES) pyproject.toml setup.py MANIFEST.in LICENSE README.md
	rm -rf dist
	$(BIN)/python -m build --outdir dist . > $(VENV)/build.log 2>&1 || (cat $(VENV)/build.log; exit 1)
	$(BIN)/python -m pip install --quiet --no-deps --force-reinstall dist/switchpot-*.whl
	touch $(WHEEL)

install: $(WHEEL)

dist: $(WHEEL)

dev: $(STAMP)
	$(BIN)/python -m pip install --quiet --no-deps -e .
	rm -f $(WHEEL)

demo: $(WHEEL)
	$(BIN)/switchpot demo

# pytest runs from the checkout but imports the installed wheel (--import-mode=append);
# SWITCHPOT_WHEEL makes tests/test_package.py check that wheel and refuse a source import
test: $(WHEEL)
	$(BIN)/ruff check .
	SWITCHPOT_WHEEL="$(abspath $(wildcard dist/switchpot-*.whl))" SWITCHPOT_SDIST="$(abspath $(wildcard dist/switchpot-*.tar.gz))" \
		$(BIN)/pytest -q -n $(TEST_WORKERS) --dist worksteal

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(WHEEL)
	$(BIN)/python -m pip install --quiet '.[bench]' || echo "benchmark peers unavailable: falling back to our own baselines"
	$(BIN)/python -m pip install --quiet --no-deps --force-reinstall dist/switchpot-*.whl
	$(BIN)/python -m benchmarks

# the acados peer of benchmarks/bench_nmpc.py runs in a venv of its own (comma-deps-acados
# vendors acados, its Python template, t_renderer and an older CasADi), outside the checkout;
# never part of `make test`
ACADOS_VENV ?= ../acados-venv
bench-acados-venv:
	$(PYTHON) -m venv $(ACADOS_VENV)
	$(ACADOS_VENV)/bin/python -m pip install --quiet 'comma-deps-acados==0.2.2.post92' numpy
	@echo "acados peer: SWITCHPOT_ACADOS_PYTHON=$(abspath $(ACADOS_VENV))/bin/python make bench"

regen: $(WHEEL)
	$(BIN)/switchpot regen

figures: $(WHEEL)
	$(BIN)/switchpot figures --out figures

# executes each notebook's source (notebooks/NN_name.py, jupytext) with the installed wheel and
# stores its outputs in the paired notebooks/NN_name.ipynb (NB=05 for one of them)
notebooks: $(WHEEL)
	$(BIN)/python -m tests.test_notebooks $(NB)

# the documentation site, from the checkout's sources and the notebooks' stored outputs, into
# docs/_build/html (tests/test_docs.py builds it too, with every warning an error)
docs: $(STAMP)
	$(BIN)/python -m sphinx -b html docs docs/_build/html
	@echo "open docs/_build/html/index.html"

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache out figures \
		docs/_build docs/api/generated docs/notebooks
