# The two commands of the README: `make demo` and `make test`. Both bootstrap first.
PY := .venv/bin/python

.PHONY: bootstrap models demo test check lint typecheck unit fast bench clean

bootstrap:
	@./bootstrap.sh

# The model files (the bootstrap fetches them too).
models: bootstrap
	$(PY) -m app models

demo: bootstrap
	$(PY) -m app demo

lint: bootstrap
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

typecheck: bootstrap
	$(PY) -m mypy

unit:
	@./bootstrap.sh --test
	$(PY) -m pytest -q

test: lint typecheck unit

# The fast tier (under 2 minutes on 2 cores): lint, types, and every test not marked slow
# (whole sessions, processes, ROS, a browser run only in `make test`).
check: lint typecheck fast

fast:
	@./bootstrap.sh --test
	$(PY) -m pytest -q -m "not slow"

bench: bootstrap
	$(PY) -m app bench refinery

clean:
	rm -rf .venv .pytest_cache .mypy_cache .ruff_cache .hypothesis
