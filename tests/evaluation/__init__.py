"""Tests of slipguard.evaluation (a package: its test_sweep.py must not clash with tests/cli/test_sweep.py)."""
