"""constraints.txt pins the project's whole dependency closure at the versions installed here:
`make venv` installs with it (the versions CI tested), and a dependency added to pyproject.toml
without a refreshed file fails here instead of installing whatever is newest."""
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import freeze_constraints  # noqa: E402


def _pins(text):
    return dict(re.findall(r"^([a-z0-9-]+)==(\S+)$", text, re.M))


def test_the_constraints_pin_every_dependency_at_the_installed_version():
    pins = _pins((ROOT / "constraints.txt").read_text())
    need = freeze_constraints.closure()
    assert {"numpy", "numba", "mpi4py", "xarray", "dask", "pytest"} <= set(need)
    assert sorted(set(need) - set(pins)) == []                # nothing unpinned
    assert {k: v for k, v in need.items() if pins[k] != v} == {}


def test_make_venv_installs_with_the_constraints():
    make = (ROOT / "Makefile").read_text()
    assert "pip install --quiet -c constraints.txt -e '.[test]'" in make
    assert re.search(r"^\$\(STAMP\):.*constraints\.txt", make, re.M)


def test_a_dependency_missing_from_the_constraints_is_found(tmp_path):
    text = (ROOT / "pyproject.toml").read_text().replace('"pyyaml>=6.0",', '"pyyaml>=6.0", "pip>=20",')
    (tmp_path / "pyproject.toml").write_text(text)
    pins = _pins((ROOT / "constraints.txt").read_text())
    added = set(freeze_constraints.closure(tmp_path / "pyproject.toml")) - set(pins)
    assert added == {"pip"}
