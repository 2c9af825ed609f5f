# ancfpipe: every install step lives here (CI runs `make test` on a clean clone).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BUILT  := $(VENV)/.built
OUT    ?= out
JOBS   ?= 2
# test workers (pytest-xdist): one per core; a test file runs on one worker
TEST_WORKERS ?= auto

.DEFAULT_GOAL := help
.PHONY: help install generate check-generated build lint test test-fast bench report l-pipe gallery clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 18

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,dask]"
	touch $(STAMP) $(BUILT)

# the compiled core is rebuilt (without reinstalling) when its sources are newer than it
CORE_SOURCES := runtime/_core.pyx $(wildcard runtime/*.pxi runtime/*.h generated/*.c generated/*.h generated/*.pxd)
$(BUILT): $(STAMP) $(CORE_SOURCES)
	@if [ -f $(BUILT) ] && [ -z "$$(find $(CORE_SOURCES) -newer $(BUILT))" ]; then touch $(BUILT); \
	else $(MAKE) build; fi

# Byte-compiled runtime (as pip does for a regular install; an editable one is not compiled,
# and with PYTHONDONTWRITEBYTECODE set, as on CI, every start compiled 12k lines: 90 ms)
BYTECODE := $(VENV)/.bytecode
$(BYTECODE): $(BUILT) $(wildcard runtime/*.py runtime/*/*.py derive/*.py)
	$(PY) -m compileall -q runtime derive > /dev/null
	touch $(BYTECODE)

install: $(BYTECODE)  ## create .venv and install ancfpipe (editable) with test and derive deps

build: $(STAMP)  ## rebuild the compiled core after editing runtime/_core.pyx or generated/
	$(PY) -m pip install -q --no-deps --no-build-isolation -e . || $(PY) -m pip install -q --no-deps -e .
	touch $(BUILT)

generate: $(STAMP)  ## regenerate generated/ from derive/ (deterministic), then rebuild
	$(PY) -m derive -o generated
	$(MAKE) build

# the derivation's own check: it refuses (exit 2) under another SymPy or Python than
# generated/MANIFEST.json names, else fails (exit 1, with a diff) if generated/ is stale
check-generated: install  ## fail if regenerating would change generated/
	$(PY) -m derive --check -o generated

lint: install  ## the runtime's layers (import-linter's contract in pyproject.toml) and ruff on every .py
	$(VENV)/bin/lint-imports
	$(VENV)/bin/ruff check .

test: check-generated lint  ## the full test suite on every core (CI runs this; under 15 min)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile

test-fast: install  ## skip the slow time integrations and the derivation tests
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile -m "not slow and not derive"

bench: install  ## speed ratios: kernels vs lambdify/NumPy, steps, cost against mesh size, end to end, 1 and 2 workers (pool, Dask), the ETA
	$(PY) bench/bench_kernels.py
	@test ! -f bench/bench_runtime.py || $(PY) bench/bench_runtime.py
	$(PY) bench/bench_integrators.py
	$(PY) bench/bench_scaling.py
	$(PY) bench/bench_end_to_end.py
	$(PY) bench/bench_workers.py
	$(PY) bench/bench_eta.py

report: install  ## docs/accuracy.md + docs/accuracy/*.png: error against run time, measured now
	$(PY) bench/report.py

l-pipe: install  ## the main job: the paper's L-pipe (statics, stability, response at u = 8)
	$(VENV)/bin/ancfpipe run runtime/scenes/l_pipe.toml -o $(OUT)/l_pipe

gallery: install  ## run every shipped scene into gallery/ with an index page
	$(VENV)/bin/ancfpipe gallery -o gallery

clean:  ## remove build outputs (keeps .venv and generated/)
	rm -rf build *.egg-info runtime/*.so runtime/_core.c .pytest_cache $(OUT) $(BUILT) $(BYTECODE)
	find . -name __pycache__ -not -path './.venv/*' -prune -exec rm -rf {} +
