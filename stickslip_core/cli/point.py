"""``stickslip point``: one parameter point, as JSON and plots."""
import json
import sys

from ..errors import InputError
from . import EXIT_CODES, POINT_FAILED


def add_parser(sub):
    p = sub.add_parser("point", help="one parameter point: exponents, regime, Poincare set (JSON, plots)",
                       description="Integrate one parameter point and report exponents, regime, period, "
                                   "Poincare points and stick fractions.", epilog=EXIT_CODES)
    p.add_argument("--system", default="stickslip", help="system name (stickslip, stickslip_exact, lorenz, "
                                                         "hyperrossler; default stickslip)")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="parameter value (repeatable); the others take the system's defaults")
    p.add_argument("--x0", help="initial state a,b,c,d (default: the system's)")
    p.add_argument("--transient", type=float, help="time discarded first (default 500)")
    p.add_argument("--time", type=float, help="averaging and recording time after the transient (default 2000)")
    p.add_argument("--exponents", type=int, help="number of Lyapunov exponents (0 = the state alone)")
    p.add_argument("--method", help="auto (default), dp5, dop853, rk4, paper, ros34pw2, rodas5p, switch, exact")
    p.add_argument("--rtol", type=float)
    p.add_argument("--atol", type=float)
    p.add_argument("--h", type=float, help="fixed step of rk4")
    p.add_argument("--section", help="Poincare section NAME=VALUE[:DIR], DIR +, - or both (default y1dot=0:-)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="any other setting (see stickslip_core.settings.Settings), repeatable")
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


def run(args):
    from ..point import compute_point
    from ..systems import get_system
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
    result = compute_point(system, params, x0, settings)
    if args.plot:
        from ..render import point_figures
        for path in point_figures(result, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print(result.to_json(history=args.history))
    else:
        _print_summary(result)
    if result.status != "ok" or result.regime == "failed":
        print(f"stickslip point: the point did not end well: status {result.status}, regime {result.regime}"
              + (f" ({' '.join(result.message.split())})" if result.message else "")
              + f"; exit code {POINT_FAILED}", file=sys.stderr)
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
