"""Harnesses shared by the tests and by the benchmarks that repeat them at scale: ``faults``
(fault injection; ``tests/test_reliability.py`` runs a few trials, ``benchmarks/faults.py``
many). Importable from the tests as ``harness``: pytest puts ``tests/`` on ``sys.path``
(``pythonpath`` in pyproject.toml, whatever the import mode)."""
