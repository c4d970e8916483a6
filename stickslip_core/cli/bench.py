"""``stickslip bench``: the benchmark scripts of ``benchmarks/`` as subcommands.

``stickslip bench point`` runs ``benchmarks/point.py``, ``stickslip bench work-precision`` runs
``benchmarks/work_precision.py``, and every other script there with a ``main`` function is a
subcommand named after its file (underscores as dashes). The arguments after the subcommand go
to the script unchanged (``stickslip bench point --help`` shows its own options).

The scripts live in the source tree, not in the installed package: the directory is
``benchmarks/`` next to the package (an editable install or a checkout), or ``$STICKSLIP_BENCHMARKS``.
"""
import argparse
import importlib.util
import inspect
import os
import sys
from pathlib import Path

from ..errors import InputError

_LEAD = {"point": "speed of one point against its error: kernels, time per point, SciPy at matched error, "
                  "start-up",
         "work-precision": "CPU time against lambda1 and Poincare error for every method and peer (SciPy, "
                           "JiTCODE); --write-docs writes docs/performance.md"}
_SKIP = {"bench_common"}


def benchmarks_dir():
    env = os.environ.get("STICKSLIP_BENCHMARKS")
    d = Path(env) if env else Path(__file__).resolve().parents[2] / "benchmarks"
    return d if d.is_dir() else None


def scripts():
    """name -> path of every benchmark script with a top-level ``def main(``."""
    d = benchmarks_dir()
    out = {}
    if d is None:
        return out
    for path in sorted(d.glob("*.py")):
        if path.stem.startswith("_") or path.stem in _SKIP:
            continue
        try:
            text = path.read_text()
        except OSError:
            continue
        if "\ndef main(" in text:
            out[path.stem.replace("_", "-")] = path
    return out


def _summary(path):
    try:
        doc = path.read_text().split('"""')[1]
    except (OSError, IndexError):
        return ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def add_parser(sub):
    p = sub.add_parser("bench", help="benchmarks: speed against error (point, work-precision, ...)",
                       description=__doc__.split("\n\n")[0] + " " + __doc__.split("\n\n")[1])
    bsub = p.add_subparsers(dest="bench", metavar="BENCHMARK")
    bsub.required = True
    found = scripts()
    for name in ("point", "work-precision"):
        found.setdefault(name, None)
    for name, path in found.items():
        # prefix_chars "+": every argument after the name, "--help" included, is the script's
        b = bsub.add_parser(name, add_help=False, prefix_chars="+",
                            help=_LEAD.get(name) or (_summary(path) if path else ""))
        b.add_argument("script_args", nargs=argparse.REMAINDER, help="arguments of the script (--help for its own)")
    return p


def run(args):
    path = scripts().get(args.bench)
    if path is None:
        raise InputError("bench", f"benchmark {args.bench!r} not found: the scripts live in the source tree "
                                  f"(benchmarks/ next to the package, or $STICKSLIP_BENCHMARKS)",
                         ", ".join(scripts()) or "a checkout with benchmarks/")
    module = load(path)
    argv = list(args.script_args)
    if inspect.signature(module.main).parameters:
        return module.main(argv) or 0
    saved = sys.argv
    sys.argv = [str(path)] + argv
    try:
        return module.main() or 0
    finally:
        sys.argv = saved


def load(path):
    """Import a benchmark script by path (its directory first on sys.path, for its helpers)."""
    d = str(Path(path).parent)
    if d not in sys.path:
        sys.path.insert(0, d)
    name = f"stickslip_bench_{Path(path).stem}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
