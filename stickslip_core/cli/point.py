"""``stickslip point``: one parameter point, as JSON and plots."""
import argparse
import logging
import textwrap

from ..errors import InputError
from . import EXIT_CODES, POINT_FAILED

log = logging.getLogger("stickslip_core.cli.point")


class _Help(argparse.HelpFormatter):
    """Help with the defaults: argparse's own (``(default: ...)`` where one is set) and, in the
    epilog, every registered system with its parameters' and initial state's defaults (the
    registry is imported only when the help is shown: it loads numba)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default not in (None, False, [], argparse.SUPPRESS) and "%(default)" not in text:
            text += " (default: %(default)s)"
        return text

    def _format_text(self, text):
        if text != _SYSTEMS:
            return super()._format_text(text)
        return systems_text(self._width) + "\n\n" + super()._format_text(EXIT_CODES)


_SYSTEMS = "<the systems, from the registry>"


def systems_text(width=79):
    """Every registered system: its name, summary, parameter defaults, initial state and section."""
    from ..systems import REGISTRY
    lines = textwrap.wrap("systems (--system), with the defaults of their parameters (-p), initial state "
                          "(--x0) and section (--section):", width)
    for name, system in REGISTRY.items():
        lines += textwrap.wrap(f"{name}: {system.summary}", width, initial_indent="  ", subsequent_indent="    ")
        params = " ".join(f"{k}={v:.12g}" for k, v in system.defaults.items())
        x0 = ",".join(f"{v:.12g}" for v in system.default_x0)
        lines += textwrap.wrap(f"{params}; x0 {x0}; section {system.default_section}", width,
                               initial_indent="      ", subsequent_indent="      ", break_on_hyphens=False)
    return "\n".join(lines)


def add_parser(sub):
    from ..settings import METHOD_NAMES, Settings
    d = Settings()
    p = sub.add_parser("point", help="one parameter point: exponents, regime, Poincare set (JSON, plots)",
                       description="Integrate one parameter point and report exponents, regime, period, "
                                   "Poincare points and stick fractions.", epilog=_SYSTEMS, formatter_class=_Help)
    p.add_argument("--system", default="stickslip", help="system name, one of those listed below, an installed plugin's (stickslip systems) "
                                                      "or a plugin's package.module:ATTRIBUTE (docs/systems.md)")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="parameter value (repeatable); the others take the system's defaults (below)")
    p.add_argument("--x0", help="initial state, comma-separated (default: the system's, below)")
    p.add_argument("--transient", type=float, help=f"time discarded first (default: {d.transient:g})")
    p.add_argument("--time", type=float,
                   help=f"averaging and recording time after the transient (default: {d.time:g})")
    p.add_argument("--exponents", type=int,
                   help=f"number of Lyapunov exponents, 0 = the state alone (default: {d.exponents})")
    p.add_argument("--method", help=f"{', '.join(METHOD_NAMES)} (default: {d.method})")
    p.add_argument("--rtol", type=float, help=f"relative tolerance (default: {d.rtol:g})")
    p.add_argument("--atol", type=float, help=f"absolute tolerance (default: {d.atol:g})")
    p.add_argument("--h", type=float, help=f"fixed step of rk4 (default: {d.h:g})")
    p.add_argument("--section", help="Poincare section NAME=VALUE[:DIR], DIR +, - or both "
                                     "(default: the system's, below)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="any other setting (see stickslip_core.settings.Settings), repeatable")
    p.add_argument("--from", dest="from_atlas", metavar="ATLAS",
                   help="recompute a cell of this atlas from its stored scene and the cell's stored start "
                        "state (with --at); says whether the result is bitwise the stored one. The system, "
                        "parameters and settings are the atlas's: -p, --x0 and the settings options are refused")
    p.add_argument("--at", action="append", default=[], metavar="NAME=VALUE[,NAME=VALUE]",
                   help="with --from: the cell nearest to these values of the swept parameters")
    p.add_argument("--branch", help="with --from: the follow branch (up or down) of an atlas that has both")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--history", action="store_true", help="include the exponents' running history in the JSON")
    p.add_argument("--plot", metavar="DIR", help="write the point figures (PNG and PDF) into DIR")
    return p


def _pairs(items, field):
    out = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or not name:
            raise InputError(field, f"expected NAME=VALUE, got {item!r}", "NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def settings_from_args(args):
    from ..settings import Settings
    d = _pairs(args.set, "--set")
    for key in ("transient", "time", "exponents", "method", "rtol", "atol", "h", "section"):
        v = getattr(args, key)
        if v is not None:
            d[key] = v
    return Settings.from_dict(d, field_prefix="settings")


def from_atlas(args):
    """The point of ``--from ATLAS --at ...``: (system, params, x0, settings, view, index)."""
    from ..explore.views import AtlasView
    given = [o for o, v in (("-p", args.param), ("--x0", args.x0), ("--set", args.set)) if v] + \
        [f"--{k}" for k in ("transient", "time", "exponents", "method", "rtol", "atol", "h", "section")
         if getattr(args, k) is not None]
    if given or args.system != "stickslip":
        raise InputError(given[0] if given else "--system", "not with --from: the atlas's scene gives the system, parameters and settings",
                         "--from ATLAS --at NAME=VALUE alone (the scene stored in the atlas decides the rest)")
    if not args.at:
        raise InputError("--at", "missing with --from", "NAME=VALUE for each swept parameter of the atlas")
    view = AtlasView(args.from_atlas, "cli", field="--from")
    at = _pairs([item for text in args.at for item in text.split(",") if item.strip()], "--at")
    try:
        at = {k: float(v) for k, v in at.items()}
    except ValueError:
        raise InputError("--at", f"not numbers: {at}", "NAME=VALUE with a number") from None
    index = view.nearest(at)
    params, x0 = view.recompute_inputs(index, args.branch)
    return view.scene.system, params, x0, view.scene.settings, view, index


def _report_recomputed(view, index, branch, result, x0):
    """One log line: the recomputed cell against the stored one."""
    record = view.catalogue.record(result, x0, result.wall_s)
    diffs = view.compare_record(index, branch, record)
    cell = ", ".join(f"{d}={float(view.ds[d].values[i]):.10g}" for d, i in zip(view.swept, index))
    if diffs:
        text = "; ".join(f"{d['name']}: stored {d['stored']}, recomputed {d['recomputed']}" for d in diffs)
        log.warning("the cell %s of %s recomputed DIFFERS from the stored result: %s", cell, view.path.name, text)
    else:
        log.info("the cell %s of %s recomputed: bitwise the stored result (every variable but the wall time)",
                 cell, view.path.name)


def run(args):
    from ..point import compute_point
    from ..systems import get_system
    if args.from_atlas:
        system, params, x0, settings, view, index = from_atlas(args)
        result = compute_point(system, params, x0, settings)
        _report_recomputed(view, index, args.branch, result, x0)
        view.close()
        return _output(args, result)
    if args.at or args.branch:
        raise InputError("--at" if args.at else "--branch", "only with --from", "--from ATLAS --at NAME=VALUE")
    system = get_system(args.system)
    params = system.params(_pairs(args.param, "-p"), field_prefix="-p")
    x0 = None
    if args.x0 is not None:
        x0 = system.initial_state(args.x0.split(","), field_name="--x0")
    settings = settings_from_args(args)
    from ..cost import memory_limit_bytes, point_cost
    from ..formatting import format_bytes
    need, memory = point_cost(settings, system.dim)["memory_bytes"], memory_limit_bytes()
    if memory is not None and need > memory:     # refused before the allocation fails
        raise InputError("settings.max_poincare", f"{settings.max_poincare} section points take "
                         f"{format_bytes(need)}, this machine has {format_bytes(memory)}",
                         f"max_poincare <= {memory // (8 * (1 + system.dim))}")
    from .. import kernel_cache
    cache, cold = kernel_cache()
    if cold:
        log.info("compiling kernels (first run only, cached in %s)", cache)
    result = compute_point(system, params, x0, settings)
    return _output(args, result)


def _output(args, result):
    """The point's figures, JSON or summary, and its exit code."""
    if args.plot:
        from ..render import point_figures
        for path in point_figures(result, args.plot):
            log.info("wrote %s", path)
    if args.json:
        print(result.to_json(history=args.history))
    else:
        _print_summary(result)
    if result.status != "ok" or result.regime == "failed":
        log.warning("the point did not end well: status %s, regime %s%s; exit code %d", result.status,
                    result.regime, f" ({' '.join(result.message.split())})" if result.message else "", POINT_FAILED)
        return POINT_FAILED
    return 0


def _print_summary(r):
    lines = [f"system {r.system}  method {r.method}  status {r.status}" + (f" ({r.message})" if r.message else ""),
             f"regime {r.regime}" + (f", period {r.period}" if r.period else "")]
    if r.exponents.size:
        ex = ", ".join(f"{v:.4f} +- {s:.1e}" for v, s in zip(r.exponents, r.exponents_stderr))
        lines.append(f"exponents {ex}")
        lines.append(f"kaplan_yorke {r.kaplan_yorke:.3f}  divergence_mean {r.divergence_mean:.6g}  "
                     f"sum {float(r.exponents.sum()):.6g}")
    if r.stick_fraction.size:
        lines.append("stick_fraction " + ", ".join(f"{v:.3f}" for v in r.stick_fraction))
    lines.append(f"crossings {r.n_crossings}  steps {r.n_steps}  wall {r.wall_s:.2f} s")
    print("\n".join(lines))
