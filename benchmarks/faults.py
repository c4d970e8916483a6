"""Fault injection: kill, corrupt, fill and feed garbage to the pipeline many times, and count.

The harness is ``tests/harness/faults.py`` (``tests/test_reliability.py`` runs a few trials of
the same functions); this entry runs its ``main`` with many:

    python benchmarks/faults.py                    # every fault, the default trial counts
    python benchmarks/faults.py --write-docs       # ... and regenerate docs/reliability.md
    python benchmarks/faults.py --only rank,workflow --trials 5 --seed 3
    stickslip bench faults --help                  # the options
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from harness import faults  # noqa: E402


def main(argv=None):
    return faults.main(argv)


if __name__ == "__main__":
    sys.exit(main())
