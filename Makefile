# Quick start: `make demo` and `make test` on a machine with Python 3.11.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all test-boundscheck install clean docs types

$(PY):
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) on PATH (or run: make PYTHON=python3 ...)"; exit 1; }
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@# compile the memetic search's numba kernels once (cached on disk; ~1 min CPU) so that its
	@# first time-limited run is compiled, not interpreted
	$(PY) -c "from heuristics.memetic import compile_kernels; print(f'memetic kernels ready in {compile_kernels():.1f} s')"
	$(PY) -c "from models.makespan.pricing import compile_kernels; print(f'pricing kernels ready in {compile_kernels():.1f} s')"
	$(PY) -c "from heuristics.kernels import compile_capacity_rows; print(f'capacity kernel ready in {compile_capacity_rows():.1f} s')"
	@touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(PY) -m reports.studies.demo --out reports/demo

# the manual and API reference (docs/, mkdocs.yml) into site/; a broken link, anchor or reference fails
docs: $(STAMP)
	$(VENV)/bin/mkdocs build --strict --site-dir site

# mypy on the instances/ core and edvrp/ ([tool.mypy] in pyproject.toml; the modules they import are read, not reported)
types: $(STAMP)
	$(VENV)/bin/mypy

# the tests on PYTEST_WORKERS processes (pytest-xdist), then those that assert wall-clock behaviour
# (marked serial) alone, so that no other worker takes their core
PYTEST_WORKERS ?= 2
test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	$(VENV)/bin/mkdocs build --strict --site-dir site
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) -m 'not slow and not serial' --durations=20
	$(PY) -m pytest -q -m 'serial and not slow'

test-all: $(STAMP)
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) -m 'not serial'
	$(PY) -m pytest -q -m serial

# The kernel tests once more with every index checked (issue 30): as plain Python, where numpy checks
# each index (tests/heuristics/test_boundscheck.py runs this part in `make test-all` too), then compiled with
# NUMBA_BOUNDSCHECK=1 into a numba cache of its own (the default one holds the unchecked code)
KERNEL_TESTS := tests/heuristics/test_memetic_kernels.py tests/heuristics/test_kernels.py tests/heuristics/test_interpreted.py
test-boundscheck: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(PY) -m pytest -q -p no:cacheprovider $(KERNEL_TESTS)
	NUMBA_BOUNDSCHECK=1 NUMBA_CACHE_DIR=$(VENV)/numba-boundscheck $(PY) -m pytest -q -p no:cacheprovider \
		$(KERNEL_TESTS) tests/models/makespan/test_pricing.py

clean:
	rm -rf $(VENV) .pytest_cache
