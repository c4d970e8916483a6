"""What a plugin system costs against a built-in one: the same model through the kernels' own
branch, through the plugin C entry point with the built-in kernels behind it (hand-written,
``plugins.compiled_system``: the indirect call alone), and generated from SymPy expressions
(``symbolic.symbolic_system``: the indirect call and the generated code). Prints a table and
writes ``benchmarks/out/plugins.csv``.

Cases: Lorenz (sigma 16, r 40, b 4; DP5 with the three exponents), and the stick-slip model of
the paper (Eq. 7, docs/model.md) in the Fig. 28 family at gamma 0.2, where the masses stick much
of the time (eps 1e3, the DP5/Rodas5P switch, one exponent). Each run is timed ``--repeats``
times, the three paths alternating, and the fastest of each is reported (the machine is shared);
the exponents' difference from the built-in run says what the speed was bought at (0 for the
hand-written path: the same machine code).

    python benchmarks/plugins.py --repeats 5
"""
import argparse
import csv
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp

import stickslip_core  # noqa: F401  first: numba's cache directory
from stickslip_core.formatting import plain_text
from stickslip_core.lyapunov import exponents_from_run
from stickslip_core.orbit import run_orbit
from stickslip_core.settings import Settings
from stickslip_core.systems import get_system, lorenz, stickslip
from stickslip_core.systems.plugins import compiled_system
from stickslip_core.systems.symbolic import symbolic_system

OUT = Path(__file__).resolve().parent / "out"


def _hand_written(name, module):
    return compiled_system(f"{name}_handwritten", module.STATE_NAMES, module.PARAM_NAMES, rhs=module.rhs,
                           jac=module.jac, hess_vec=module.hess_vec, defaults=module.DEFAULTS,
                           x0=module.DEFAULT_X0, section=module.DEFAULT_SECTION,
                           slip_velocities=getattr(module, "slip_velocities", None),
                           n_contacts=module.N_CONTACTS, rhs_jac=getattr(module, "rhs_jac", None),
                           hessian=getattr(module, "hessian", None))


def _symbolic_lorenz():
    x, y, z, s, r, b = sp.symbols("x y z sigma r b")
    return symbolic_system("lorenz_symbolic", (x, y, z), (s, r, b), [s * (y - x), r * x - y - x * z, x * y - b * z],
                           defaults=lorenz.DEFAULTS, x0=lorenz.DEFAULT_X0, section=lorenz.DEFAULT_SECTION)


def _symbolic_stickslip():
    y1, v1, y2, v2 = sp.symbols("y1 y1dot y2 y2dot")
    xi1, xi2, a0, a1, a2, beta, b1, b2, gamma, v0, eps = sp.symbols(" ".join(stickslip.PARAM_NAMES))

    def f(w):
        return 2 / sp.pi * sp.atan(eps * w) / (1 + gamma * sp.Abs(w))
    c = a0 * (v1 - v2)
    rhs = [v1, (-f(v1 - v0) - c - a1 * v1 - (1 + b1) * y1 - b2 * y1**3 + y2) / xi1,
           v2, (-beta * f(v2 - v0) + c - a2 * v2 - (1 + b1) * y2 - b2 * y2**3 + y1) / xi2]
    return symbolic_system("stickslip_symbolic", (y1, v1, y2, v2), stickslip.PARAM_NAMES, rhs,
                           contacts=[v1 - v0, v2 - v0], defaults=stickslip.DEFAULTS, x0=stickslip.DEFAULT_X0,
                           section=stickslip.DEFAULT_SECTION, positive=("xi1", "xi2", "eps"),
                           nonnegative=("gamma", "beta"))


# The Fig. 28 family at gamma = 0.2 (docs/paper.md): the masses stick much of the time.
FIG28 = dict(xi1=0.1, xi2=0.7, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
             gamma=0.2, eps=1e3)
CASES = {
    "lorenz": (lambda: (get_system("lorenz"), _hand_written("lorenz", lorenz), _symbolic_lorenz()),
               {}, None, Settings(method="dp5", transient=10, time=2000, exponents=3)),
    "stickslip": (lambda: (get_system("stickslip"), _hand_written("stickslip", stickslip), _symbolic_stickslip()),
                  FIG28, (-0.1, 0.0, 0.2, 0.0), Settings(method="switch", transient=10, time=200, exponents=1)),
}
PATHS = ("built-in", "hand-written plugin", "symbolic plugin")


def _run(system, params, x0, settings):
    t0 = time.perf_counter()
    run = run_orbit(system, params, x0, settings)
    wall = time.perf_counter() - t0
    return wall, run.stats["n_steps"], exponents_from_run(run).values


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scale", type=float, default=1.0, help="multiply each case's averaging time")
    args = ap.parse_args(argv)
    rows = []
    for case, (make, params, x0, settings) in CASES.items():
        systems = make()
        settings = replace(settings, time=settings.time * args.scale)
        for s in systems:
            _run(s, params, x0, replace(settings, transient=0.1, time=0.1))     # compiled or loaded before timing
        best = [math.inf] * len(systems)
        results = [None] * len(systems)
        for _ in range(args.repeats):
            for i, s in enumerate(systems):
                wall, steps, ex = _run(s, params, x0, settings)
                best[i] = min(best[i], wall)
                results[i] = (steps, ex)
        for i, path in enumerate(PATHS):
            steps, ex = results[i]
            diff = float(np.max(np.abs(ex - results[0][1])))
            rows.append(dict(case=case, path=path, n_steps=int(steps), wall_s=best[i],
                             us_per_step=1e6 * best[i] / steps, ratio=best[i] / best[0], lambda1=float(ex[0]),
                             max_exponent_difference=diff))
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "plugins.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"{'case':<10} {'path':<20} {'steps':>9} {'wall s':>8} {'us/step':>8} {'ratio':>6} {'lambda1':>9} "
          f"{'|d lambda|':>10}")
    for r in rows:
        print(f"{r['case']:<10} {r['path']:<20} {r['n_steps']:>9} {r['wall_s']:>8.3f} {r['us_per_step']:>8.3f} "
              f"{r['ratio']:>6.3f} {r['lambda1']:>9.5f} {r['max_exponent_difference']:>10.2e}")
    print(f"fastest of {args.repeats} alternating runs each; CSV: {OUT / 'plugins.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
