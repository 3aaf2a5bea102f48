"""The tests' harness: live ``cprim`` processes and scratch databases (never product code).

Importable as ``harness`` from every test (tests/conftest.py puts ``tests/`` on the path)
and as ``tests.harness`` from the benchmarks (``python -m bench.X`` from the repository).
"""
