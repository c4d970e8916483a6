"""Harnesses shared by the tests and by the benchmarks that repeat them at scale: ``faults``
(fault injection; ``tests/test_reliability.py`` runs a few trials, ``benchmarks/faults.py``
many), ``browser`` (headless Chromium under WebDriver), ``derivatives`` (central differences of
a right-hand side), ``synthetic`` (large atlases through the package's own sweep with a cheap
point kernel) and ``workers`` (worker functions for the job tests). Importable from the tests as
``harness``: pytest puts ``tests/`` on ``sys.path`` (``pythonpath`` in pyproject.toml, whatever
the import mode)."""
