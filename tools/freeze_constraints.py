"""Write constraints.txt: the exact versions of the project's dependency closure as installed in
the running environment (the one CI builds with ``make venv``), so that CI and a fresh clone
install what was tested while pyproject.toml's ranges stay open for users.

    .venv/bin/python tools/freeze_constraints.py            # rewrite constraints.txt
    .venv/bin/python tools/freeze_constraints.py --check    # exit 1 if it differs from the environment

The closure starts from pyproject.toml (the dependencies and the extras test and dask) and
follows the installed metadata (importlib.metadata) through every requirement whose
environment marker holds here; pip freeze of the whole environment would also pin what a
developer installed by hand.
"""
import argparse
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
EXTRAS = ("test", "dask")
HEADER = ("# The versions CI installs (make venv: pip install -c constraints.txt -e '.[test]'): the dependency\n"
          "# closure of stickslip[test,dask] as tested. Refresh after an upgrade that passed the tests:\n"
          "#   .venv/bin/python tools/freeze_constraints.py\n")


def _norm(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def _requires(name, extras):
    """(requirement, its extras) of an installed distribution, markers evaluated for ``extras``."""
    out = []
    for text in metadata.distribution(name).requires or ():
        req = Requirement(text)
        envs = [{"extra": e} for e in extras] or [{"extra": ""}]
        if req.marker is None or any(req.marker.evaluate(env) for env in envs):
            out.append(req)
    return out


def closure(pyproject=ROOT / "pyproject.toml", extras=EXTRAS):
    """{normalized name: installed version} of everything the project with ``extras`` needs."""
    project = tomllib.loads(Path(pyproject).read_text())["project"]
    todo = [Requirement(r) for r in project["dependencies"]]
    todo += [Requirement(r) for e in extras for r in project.get("optional-dependencies", {}).get(e, [])]
    seen, done = {}, set()
    while todo:
        req = todo.pop()
        key = (_norm(req.name), tuple(sorted(req.extras)))
        if key in done:
            continue
        done.add(key)
        try:
            seen[key[0]] = metadata.distribution(req.name).version
        except metadata.PackageNotFoundError:
            raise SystemExit(f"{req.name} is not installed: run make venv first") from None
        todo += _requires(req.name, req.extras)
    return seen


def text():
    return HEADER + "".join(f"{k}=={v}\n" for k, v in sorted(closure().items()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare, write nothing; exit 1 on a difference")
    args = ap.parse_args(argv)
    path = ROOT / "constraints.txt"
    new = text()
    if args.check:
        old = path.read_text() if path.exists() else ""
        if old != new:
            print(f"{path} differs from this environment; refresh it with tools/freeze_constraints.py",
                  file=sys.stderr)
            return 1
        return 0
    path.write_text(new)
    print(f"wrote {path}: {new.count('==')} pins")
    return 0


if __name__ == "__main__":
    sys.exit(main())
