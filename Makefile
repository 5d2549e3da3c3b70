# The two commands of the README: `make demo` and `make test`. Both bootstrap first.
PY := .venv/bin/python

.PHONY: bootstrap bootstrap-test models demo test check lint typecheck unit fast bench clean

# What a cell runs on (the demo, the nodes); bootstrap-test adds what the tests and linters need.
bootstrap:
	@./bootstrap.sh

bootstrap-test:
	@./bootstrap.sh --test

# The model files (the bootstrap fetches them too).
models: bootstrap
	$(PY) -m app models

demo: bootstrap
	$(PY) -m app demo

lint: bootstrap-test
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

typecheck: bootstrap-test
	$(PY) -m mypy

unit: bootstrap-test
	$(PY) -m pytest -q

test: lint typecheck unit

# The fast tier (under 2 minutes on 2 cores): lint, types, and every test not marked slow
# (whole sessions, processes, ROS, a browser run only in `make test`).
check: lint typecheck fast

fast: bootstrap-test
	$(PY) -m pytest -q -m "not slow"

bench: bootstrap
	$(PY) -m app bench refinery

clean:
	rm -rf .venv .pytest_cache .mypy_cache .ruff_cache .hypothesis
