"""Benchmarks (`python -m app bench ...`): figures, not pass/fail tests."""
