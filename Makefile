# Two entry points for a fresh machine (Python 3.11+ only): `make serve` and `make test`.
# Each creates .venv and installs the pinned package on first use; a stamp file keeps later runs fast.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BIN := $(VENV)/bin
# pytest-xdist processes for `make test` (each test module stays on one, so its server fixtures
# start once); TEST_WORKERS=0 runs everything in one process.
TEST_WORKERS ?= 2
# Says whether the compiled planner modules are in use; --fresh fails when they are stale.
NATIVE = $(BIN)/python -c 'import sys; from steakhouse import _native; sys.exit(_native.main(sys.argv[1:]))'

.PHONY: serve simulate test lint format format-check bench clean cluster native native-fresh docs

# The install also compiles the planner's hot modules with mypyc (setup.py; C compiler needed,
# else it installs pure Python and says so: same decisions, slower).
# A first run is silent for minutes otherwise (pip --quiet, then mypyc), so each step says what
# it does and how long it takes on a 2-core machine; later runs skip all of it.
$(STAMP): pyproject.toml setup.py
	@echo "steakhouse: setting up $(VENV) (first run or pyproject.toml/setup.py changed; about 2-4 min)"
	@echo "[1/4] creating the virtual environment $(VENV) (seconds)"
	@test -x $(BIN)/python || $(PY) -m venv $(VENV)
	@echo "[2/4] upgrading pip (seconds)"
	@$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "[3/4] installing the pinned dependencies and compiling the planner with mypyc (about 2-3 min)"
	@$(BIN)/python -m pip install --quiet -e '.[dev]'
	@echo "[4/4] checking the compiled planner modules (seconds)"
	@$(NATIVE)
	@touch $(STAMP)
	@echo "steakhouse: $(VENV) ready"

# Rebuild the compiled planner modules in place (backend/steakhouse/_native.py lists them).
native: $(STAMP)
	$(BIN)/python -m pip install --quiet --no-deps -e .
	@$(NATIVE)

# Rebuild them only if their sources changed since the last build (stale ones are never used:
# the pure-Python modules are, with a warning).
native-fresh: $(STAMP)
	@$(NATIVE) --fresh || $(MAKE) native

serve: $(STAMP) native-fresh
	$(BIN)/steakhouse serve $(ARGS)

# Three instances + HAProxy on loopback against the local PostgreSQL (README "Several instances").
cluster: $(STAMP)
	$(BIN)/steakhouse cluster --instances 3 $(ARGS)

simulate: $(STAMP)
	$(BIN)/steakhouse simulate --layout all --planner fov_aware --runs 3 $(ARGS)

test: $(STAMP) native-fresh
	$(BIN)/ruff check backend tests bench docs/hooks
	$(BIN)/ruff format --check backend tests bench docs/hooks
	$(BIN)/mypy
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile --durations 20 $(ARGS)

# The documentation site (docs/ -> site/); --strict fails on a broken link or a missing page. The
# reference pages are generated from the code at build time (docs/hooks/reference.py).
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

lint: $(STAMP)
	$(BIN)/ruff check backend tests bench docs/hooks
	$(BIN)/ruff format --check backend tests bench docs/hooks
	$(BIN)/mypy

# Rewrites the code in ruff's format (line length 120, pyproject.toml); `make test` refuses
# unformatted code, `make format-check` says what it would change.
format: $(STAMP)
	$(BIN)/ruff format backend tests bench docs/hooks

format-check: $(STAMP)
	$(BIN)/ruff format --check backend tests bench docs/hooks

bench: $(STAMP)
	$(BIN)/python bench/engine.py
	$(BIN)/python bench/planner.py

clean:
	rm -rf $(VENV) data test-artifacts build site backend/steakhouse/_native.json
	find backend -name '*.so' -delete
