"""The ``stickslip`` console script: a thin layer over the library.

Each subcommand lives in its own module here with ``add_parser(subparsers)`` and
``run(args) -> int``; bad input raises ``InputError``, printed as one line naming the field.
"""
import argparse
import importlib
import sys

from ..errors import InputError

SUBCOMMANDS = ("point", "sweep", "merge", "render", "info", "bench")


def build_parser():
    from .. import __version__
    parser = argparse.ArgumentParser(prog="stickslip", description="Bifurcation atlases of a two-degree-of-freedom "
                                     "stick-slip friction oscillator: points, sweeps, atlases, figures, benchmarks.")
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in SUBCOMMANDS:
        try:
            mod = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            continue
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run)
    return parser




def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"stickslip {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stickslip {args.command}: interrupted", file=sys.stderr)
        return 130
