"""``stickslip bench``: the benchmark and reproduction scripts of the source tree as subcommands.

``SCRIPTS`` is the registry: each subcommand's script (a path relative to the repository root)
and the one line of plain text its ``--help`` entry shows. The arguments after the subcommand go
to the script unchanged (``stickslip bench point --help`` shows its own options). A script that
is not in the table is not a subcommand: add it there (``tests/test_bench.py`` checks that the
table and ``benchmarks/`` agree).

The scripts are not part of the installed package; they are found in the source tree, the
directory above the package (a checkout or an editable install), or in the tree whose
``benchmarks/`` directory ``$STICKSLIP_BENCHMARKS`` names. The table is known without the tree,
so ``--help`` lists every subcommand; running one without the tree is a one-line error.
"""
import argparse
import inspect
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..importing import import_file


@dataclass(frozen=True)
class Script:
    path: str           # relative to the repository root
    summary: str        # one line of plain text for --help


SCRIPTS = {
    "basins": Script("benchmarks/basins.py",
                     "basins of attraction: the matching thresholds, their cost, what the basin scenes show "
                     "(docs/basins.md)"),
    "bitwise": Script("benchmarks/bitwise.py",
                      "bitwise before/after of the default run's atlases and the paper's points at two commits"),
    "explore": Script("benchmarks/explore.py",
                      "the explorer: start-up, bytes and page-ready time for 201^2 to 1000^2 atlases (docs/explore.md)"),
    "continuation": Script("benchmarks/continuation.py",
                           "continuation of cycles against independent truth, and its cost (docs/continuation.md)"),
    "counter": Script("benchmarks/counter.py",
                      "the sweep's one-sided work counter against mpi4py.util.sync.Counter on 2 ranks"),
    "cost-model": Script("benchmarks/cost_model.py",
                         "from measured runs to the time of a 1000 x 1000 atlas on N cores (docs/cost_model.md)"),
    "eps": Script("benchmarks/eps.py",
                  "the smoothed law at eps = 1e1 .. 1e6 against the exact model (docs/eps.md)"),
    "eps-convergence": Script("benchmarks/eps_convergence.py",
                              "the eps from which smoothing agrees with dry friction, at two numerical settings"),
    "exact": Script("benchmarks/exact.py",
                    "wall time of the exact (Filippov) model against DP5 on the smoothed law"),
    "faults": Script("benchmarks/faults.py",
                     "fault injection, many trials each; --write-docs writes docs/reliability.md"),
    "paper": Script("reproduce/paper.py",
                    "the paper's point figures recomputed: figures and docs/paper.md (--out docs)"),
    "plugins": Script("benchmarks/plugins.py",
                      "what a plugin system costs against the same model built in (kernels by hand, from SymPy)"),
    "point": Script("benchmarks/point.py",
                    "speed of one point against its error: kernels, time per point, SciPy at matched error, "
                    "start-up"),
    "regimes": Script("benchmarks/regimes.py",
                      "the chaos map's label error against its cost on a long-run reference set "
                      "(docs/regimes.md)"),
    "scene-points": Script("benchmarks/scene_points.py",
                           "CPU time per point of the default scenes, with lambda1 over 2000 time units"),
    "softening": Script("benchmarks/softening.py",
                        "evidence for reading beta2 > 0 as a hardening spring (docs/model.md)"),
    "stiff": Script("benchmarks/stiff.py",
                    "the stiff solvers and the DP5/Rodas5P switch against DP5 on sticking cases, at equal error"),
    "sweep": Script("benchmarks/sweep.py",
                    "MPI scaling, MPI and I/O overhead, merge memory of a sweep"),
    "tangent-tol": Script("benchmarks/tangent_tol.py",
                          "the tangent vectors' tolerance factor: cost, exponent error, trace identity"),
    "work-precision": Script("benchmarks/work_precision.py",
                             "CPU time against lambda1 and Poincare error for every method and peer (SciPy, "
                             "JiTCODE); --write-docs writes docs/performance.md"),
}

DESCRIPTION = ("Run a benchmark or reproduction script of the source tree (benchmarks/, reproduce/). The "
               "arguments after its name go to the script unchanged: 'stickslip bench point --help' shows the "
               "script's own options. The scripts are not installed with the package: they are found in the "
               "checkout the package is imported from, or in the tree whose benchmarks/ directory "
               "$STICKSLIP_BENCHMARKS names.")


def benchmarks_dir():
    """The source tree's ``benchmarks/`` directory, or None where there is none."""
    env = os.environ.get("STICKSLIP_BENCHMARKS")
    d = Path(env) if env else Path(__file__).resolve().parents[2] / "benchmarks"
    return d if d.is_dir() else None


def source_root():
    """The repository root the registry's paths are relative to (the parent of
    ``benchmarks_dir()``), or None."""
    d = benchmarks_dir()
    return d.parent if d is not None else None


def script_path(name):
    """The path of subcommand ``name``'s script; ``InputError`` when the name is not registered,
    the source tree is not there, or the script is missing from it."""
    if name not in SCRIPTS:
        raise InputError("bench", f"unknown benchmark {name!r}", ", ".join(SCRIPTS))
    root = source_root()
    if root is None:
        where = os.environ.get("STICKSLIP_BENCHMARKS") or Path(__file__).resolve().parents[2] / "benchmarks"
        raise InputError("bench", f"benchmark {name!r} needs the source tree, and there is no benchmarks/ "
                                  f"directory at {where}: the scripts are not installed with the package; run "
                                  "it from a checkout (or an editable install), or set STICKSLIP_BENCHMARKS to "
                                  "a checkout's benchmarks/ directory")
    path = root / SCRIPTS[name].path
    if not path.is_file():
        raise InputError("bench", f"benchmark {name!r}: {SCRIPTS[name].path} is not in the source tree at {root}")
    return path


def add_parser(sub):
    p = sub.add_parser("bench", help="benchmarks and reproduction scripts (point, work-precision, paper, ...)",
                       description=DESCRIPTION)
    bsub = p.add_subparsers(dest="bench", metavar="BENCHMARK")
    bsub.required = True
    for name, script in SCRIPTS.items():
        # prefix_chars "+": every argument after the name, "--help" included, is the script's
        b = bsub.add_parser(name, add_help=False, prefix_chars="+", help=script.summary)
        b.add_argument("script_args", nargs=argparse.REMAINDER, help="arguments of the script (--help for its own)")
    return p


def run(args):
    path = script_path(args.bench)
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
    """Import a script by path (its directory first on sys.path, for its helpers)."""
    d = str(Path(path).parent)
    if d not in sys.path:
        sys.path.insert(0, d)
    return import_file(f"stickslip_bench_{Path(path).stem}", path)
