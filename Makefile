# The README's two commands. Both create .venv in the repo root and install into it, from
# uv.lock: every package at the version and hash the lock names (`make lock` refreshes it).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_DIR ?= demo-out
# uv installs from the lock and checks it; the same version as in the Dockerfile.
UV_VERSION := 0.13.15
UV := $(BIN)/uv
export UV_PROJECT_ENVIRONMENT := $(VENV)
export UV_PYTHON_DOWNLOADS := never

.PHONY: test demo lint lock lock-check bench clean

$(UV):
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet 'uv==$(UV_VERSION)'

# Every installed module is compiled to bytecode here: where PYTHONDONTWRITEBYTECODE is set,
# Python caches none, and each of the hundreds of processes the tests start would compile
# sqlalchemy, fastapi, scipy... again (2 s of CPU for a `cprim serve`). The Makefile is a
# prerequisite so that a venv made by an older rule is compiled too.
$(STAMP): pyproject.toml uv.lock Makefile | $(UV)
	@$(UV) sync --locked --extra dev --compile-bytecode --quiet || { \
	  echo "make: could not install from uv.lock (out of date with pyproject.toml? run 'make lock')" >&2; \
	  exit 1; }
	touch $(STAMP)

# Re-resolve every dependency to the newest release that pyproject.toml allows, into uv.lock.
lock: | $(UV)
	$(UV) lock --upgrade

# uv.lock is current: it satisfies pyproject.toml. Needs no registry.
lock-check: | $(UV)
	@$(UV) lock --check --offline --quiet || { \
	  echo "make: uv.lock does not match pyproject.toml; run 'make lock' and commit uv.lock" >&2; \
	  exit 1; }

lint: $(STAMP) lock-check
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The project's own modules compiled too (only those changed since; __pycache__ is ignored).
test: lint
	$(BIN)/python -m compileall -q schemas pipeline services bench
	$(BIN)/python -m pytest -n 2 -q

demo: $(STAMP)
	$(BIN)/cprim demo --out $(DEMO_DIR)

bench: $(STAMP)
	$(BIN)/python -m bench.learn_speed

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache .mypy_cache .ruff_cache
