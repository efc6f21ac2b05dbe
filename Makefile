# Two entry points for a fresh machine (Python 3.11+ only): `make serve` and `make test`.
# Each creates .venv and installs the pinned package on first use; a stamp file keeps later runs fast.
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
BIN := $(VENV)/bin

.PHONY: serve simulate test lint format format-check bench clean cluster

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

serve: $(STAMP)
	$(BIN)/steakhouse serve $(ARGS)

# Three instances + HAProxy on loopback against the local PostgreSQL (README "Several instances").
cluster: $(STAMP)
	$(BIN)/steakhouse cluster --instances 3 $(ARGS)

simulate: $(STAMP)
	$(BIN)/steakhouse simulate --layout all --planner fov_aware --runs 3 $(ARGS)

test: $(STAMP)
	$(BIN)/ruff check backend tests bench
	$(BIN)/ruff format --check backend tests bench
	$(BIN)/mypy
	$(BIN)/python -m pytest $(ARGS)

lint: $(STAMP)
	$(BIN)/ruff check backend tests bench
	$(BIN)/ruff format --check backend tests bench
	$(BIN)/mypy

# Rewrites the code in ruff's format (line length 120, pyproject.toml); `make test` refuses
# unformatted code, `make format-check` says what it would change.
format: $(STAMP)
	$(BIN)/ruff format backend tests bench

format-check: $(STAMP)
	$(BIN)/ruff format --check backend tests bench

bench: $(STAMP)
	$(BIN)/python bench/engine.py
	$(BIN)/python bench/planner.py

clean:
	rm -rf $(VENV) data test-artifacts
