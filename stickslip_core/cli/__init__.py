"""The ``stickslip`` console script: a thin layer over the library.

Each subcommand lives in its own module here with ``add_parser(subparsers)`` and
``run(args) -> int``; bad input raises ``InputError``, printed as one line naming the field.
Exit codes: ``EXIT_CODES`` (the epilog of ``stickslip --help``). Messages that are not results
(progress, compiling, warnings, errors) go through ``logging`` to stderr in ``LOG_FORMAT``, at the
level ``-v``/``-q`` set; results (JSON, tables) go to stdout alone.
"""
import argparse
import importlib
import logging
import os
import re
import sys
import warnings

from ..errors import InputError
from ..lifetime import EXIT_OWNER_GONE, Interrupts, watch_owner

POINT_FAILED = 3     # stickslip point: computed, but its status is not ok or its regime is failed
EXIT_CODES = ("exit codes: 0 done; 1 a machine error (a full disk, a read-only directory); 2 bad input, "
              f"refused before any work; {POINT_FAILED} (stickslip point) the point was computed but did not end "
              "well: its status is not ok (escaped, max_steps, step_underflow, nonfinite, max_wall, error) "
              "or its regime is failed, and the output says which; 130 interrupted (Ctrl-C); "
              f"{EXIT_OWNER_GONE} the process named by STICKSLIP_OWNER (the workflow) ended first.")

LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"
LOG_DATE = "%Y-%m-%dT%H:%M:%S"
VERBOSITY = ("-v/--verbose and -q/--quiet go before or after the subcommand: default INFO (progress, "
             "compiling, warnings), -v DEBUG, -q errors only; all of it on stderr, results on stdout.")
SUBCOMMANDS = ("point", "sweep", "merge", "render", "info", "compare", "continue", "basins", "explore", "systems", "bench")


class Parser(argparse.ArgumentParser):
    """argparse, with a usage error as one line (like every other error of the CLI), exit code 2,
    and option values that start with a minus sign taken as values: ``--rtol -1e-6``, ``--x0
    -0.1,0.2,0,0``, ``--transient -inf`` (argparse alone reads them as unknown options, since
    only plain ``-1`` and ``-.5`` look like numbers to it; no option of ours starts with a digit)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._negative_number_matcher = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser():
    from .. import __version__
    parser = Parser(prog="stickslip", description="Bifurcation atlases of a two-degree-of-freedom "
                                     "stick-slip friction oscillator: points, sweeps, atlases, figures, benchmarks.",
                    epilog=VERBOSITY + " " + EXIT_CODES)
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    add_verbosity(parser, argparse.SUPPRESS)
    parser.set_defaults(verbose=0, quiet=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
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
        add_verbosity(p, argparse.SUPPRESS)
    return parser


def add_verbosity(parser, default):
    """-v/-q on the main parser and on each subcommand's (``default`` SUPPRESS: an option given
    before the subcommand is not reset by the subcommand's parser)."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", action="count", default=default,
                   help="more log lines on stderr (DEBUG); before or after the subcommand")
    g.add_argument("-q", "--quiet", action="store_true", default=default,
                   help="errors only on stderr; before or after the subcommand")


def configure_logging(verbose=0, quiet=False, stream=None):
    """One handler on stderr for the package's loggers (``stickslip_core.*``) and Python's warnings,
    in ``LOG_FORMAT``: ERROR with ``quiet``, DEBUG with ``verbose``, else INFO."""
    level = logging.ERROR if quiet else logging.DEBUG if verbose else logging.INFO
    handler = logging.StreamHandler(stream or sys.stderr)
    handler.setFormatter(logging.Formatter(LOG_FORMAT, LOG_DATE))
    for name in ("stickslip_core", "py.warnings"):
        logger = logging.getLogger(name)
        logger.handlers[:] = [handler]
        logger.setLevel(level)
        logger.propagate = False
    for name, logger in list(logging.Logger.manager.loggerDict.items()):
        if name.startswith("stickslip_core.") and isinstance(logger, logging.Logger):
            logger.setLevel(logging.NOTSET)     # a command's own quieting (sweep's points) ends with it
    warnings.showwarning = _log_warning
    return level


def _log_warning(message, category, filename, lineno, file=None, line=None):
    """Python's warnings as one log line (``logging.captureWarnings`` adds the source line)."""
    logging.getLogger("py.warnings").warning("%s: %s (%s:%d)", category.__name__, message, filename, lineno)




def _quiet_hdf5_unraisable(unraisable, default=sys.unraisablehook):
    """After a failed HDF5 write (a full disk) h5py reports every object it cannot release as an
    "Exception ignored" traceback; the one-line error below says what happened."""
    if "h5py" in repr(getattr(unraisable, "object", "")):
        return
    default(unraisable)


def main(argv=None):
    # before anything slow (the parser imports every subcommand; a rank's MPI starts in its run):
    # how a Ctrl-C and the end of the workflow that started this process end it (lifetime)
    with Interrupts():
        watch_owner()
        return _main(argv)


def _main(argv):
    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(args.verbose, args.quiet)
    sys.unraisablehook = _quiet_hdf5_unraisable
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"stickslip {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except OSError as exc:
        # the machine, not the input: a full disk, a read-only or vanished directory, file locks
        print(f"stickslip {args.command}: error: {os_error_text(exc)}", file=sys.stderr)
        if _hdf5_write_failed(exc):
            # HDF5 keeps a file it could not close and crashes (SIGSEGV) when it terminates at exit;
            # everything is reported and the temporary files are gone: leave without that
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(1)
        return 1
    except KeyboardInterrupt:
        print(f"stickslip {args.command}: interrupted", file=sys.stderr)
        return 130


def os_error_text(exc):
    """One line for an ``OSError``: the file, the reason, and for HDF5's refused file locks the
    setting that turns them off."""
    import errno
    text = " ".join(str(exc).split())
    if exc.filename and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    if exc.errno == errno.ENOSPC or "No space left" in text:
        text += " -- the disk is full; files written before are intact (every file is written under a " \
                "temporary name and renamed when complete)"
    elif "unable to lock" in text.lower() or "file locking" in text.lower():
        text += " -- HDF5 could not lock the file: another process has it open, or the file system " \
                "refuses locks (NFS, Lustre); stickslip needs no locks: set HDF5_USE_FILE_LOCKING=FALSE " \
                "(docs/reliability.md)"
    return text


def _hdf5_write_failed(exc):
    return "h5py" in sys.modules and ("file write failed" in str(exc) or "Can't close file" in str(exc))
