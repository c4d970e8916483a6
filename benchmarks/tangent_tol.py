"""The tangent vectors' tolerance: cost, exponent error and trace identity against
``Settings.tangent_tol_factor``.

The error norm controls the tangent vectors with rtol_t = rtol x factor and atol_t =
max(atol, rtol_t), both at most ``control.TANGENT_TOL_MAX`` = 1e-4 (``integrators.control``; the
cap does not bind at rtol 1e-8); the state keeps rtol and atol. For each factor
of ``--factors`` (default 1, 10, 100; 10 is the default) it runs, at the default rtol 1e-8 /
atol 1e-10:

A. one exponent, transient 500 + time 2000, by ``--method`` (default ``switch``, what ``auto``
   runs on these cases), on sticking points of the paper (Figs. 3, 7, 17, 18 from
   benchmarks/stiff.py) and of the default scenes (the Fig. 12 / 28 family: the chaos map's
   costliest points, a Fig. 28 and a Fig. 12 point): CPU s, steps, Rosenbrock steps, lambda1,
   its error against the same method at rtol 1e-10 with factor 1, its standard error, the
   period (equal periods: the state's accuracy is untouched);
B. all four exponents by DP5 (``auto`` with four), transient 100 + time 400, on Figs. 3, 7
   and 17: steps, lambda1, lambda2 and the relative difference of their sum from the mean
   divergence (the trace identity; tests/test_lyapunov.py asks 1e-5).

The lambda1 error of a chaotic point is sampling (its trajectories separate), not integration
error; compare it with the standard error. Prints the tables and writes
``benchmarks/out/tangent_tol.csv``. Run from the repository root:
``nice .venv/bin/python benchmarks/tangent_tol.py [--factors 1,10,100] [--method switch]``.
"""
import argparse
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_common as bc  # noqa: E402
from stiff import CASES  # noqa: E402
from stickslip_core.point import compute_point  # noqa: E402
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

_FAMILY = dict(beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1, eps=1e3)
_FAMILY_X0 = (-0.1, 0.0, 0.2, 0.0)
POINTS = {
    "fig03": CASES["fig03"], "fig07": CASES["fig07"], "fig17": CASES["fig17"], "fig18": CASES["fig18"],
    "map xi2 0.1 g 0.1": (dict(_FAMILY, xi2=0.1, gamma=0.1), _FAMILY_X0),
    "map xi2 0.1 g 0.6": (dict(_FAMILY, xi2=0.1, gamma=0.6), _FAMILY_X0),
    "map xi2 2.1 g 0.6": (dict(_FAMILY, xi2=2.1, gamma=0.6), _FAMILY_X0),
    "fig28 g 0.25": (dict(_FAMILY, xi2=0.7, gamma=0.25), _FAMILY_X0),
    "fig12 xi2 1.2": (dict(_FAMILY, xi2=1.2, gamma=2.03), _FAMILY_X0),
}
SPECTRUM = ("fig03", "fig07", "fig17")
FIELDS = ("part", "case", "method", "factor", "exponents", "cpu_s", "n_steps", "n_rosenbrock", "lambda1", "lambda2",
          "lambda1_err", "stderr", "regime", "period", "period_ref", "trace_rel")


def _point(name, settings):
    params, x0 = POINTS[name]
    c0 = time.process_time()
    res = compute_point("stickslip", params, x0, settings)
    return res, time.process_time() - c0


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--factors", default="1,10,100")
    ap.add_argument("--method", default="switch")
    ap.add_argument("--cases", default=",".join(POINTS))
    ap.add_argument("--no-spectrum", action="store_true", help="skip part B")
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "tangent_tol.csv"))
    args = ap.parse_args(argv)
    factors = [float(f) for f in args.factors.split(",") if f]
    names = [c for c in args.cases.split(",") if c]
    rows = []
    one = Settings(method=args.method, transient=500.0, time=2000.0, exponents=1)
    compute_point("stickslip", *POINTS["fig03"], replace(one, transient=0.0, time=1.0))   # compile outside timings
    print(f"A. one exponent, {args.method}, rtol 1e-8, transient 500 + time 2000; error against rtol 1e-10, factor 1")
    print(f"{'case':18s} {'factor':>6s} {'cpu s':>7s} {'steps':>8s} {'rosenb.':>8s} {'lambda1':>12s} {'|err|':>8s} "
          f"{'stderr':>8s} {'regime':>15s} {'period':>6s}")
    for name in names:
        ref, _ = _point(name, replace(one, rtol=1e-10, atol=1e-12, tangent_tol_factor=1.0))
        for f in factors:
            res, cpu = _point(name, replace(one, tangent_tol_factor=f))
            r = dict(part="A", case=name, method=args.method, factor=f, exponents=1, cpu_s=cpu,
                     n_steps=res.stats["n_steps"], n_rosenbrock=res.stats["n_decompositions"],
                     lambda1=float(res.exponents[0]), lambda2=float("nan"),
                     lambda1_err=abs(float(res.exponents[0] - ref.exponents[0])),
                     stderr=float(res.exponents_stderr[0]), regime=res.regime, period=res.period or 0,
                     period_ref=ref.period or 0, trace_rel=float("nan"))
            rows.append(r)
            print(f"{name:18s} {f:6g} {cpu:7.3f} {r['n_steps']:8d} {r['n_rosenbrock']:8d} {r['lambda1']:+12.8f} "
                  f"{r['lambda1_err']:8.1e} {r['stderr']:8.1e} {r['regime']:>15s} {r['period']:3d}/{r['period_ref']:<3d}",
                  flush=True)
    if not args.no_spectrum:
        four = Settings(method="dp5", transient=100.0, time=400.0, exponents=4)
        print("\nB. four exponents, dp5, rtol 1e-8, transient 100 + time 400")
        print(f"{'case':8s} {'factor':>6s} {'cpu s':>7s} {'steps':>9s} {'lambda1':>12s} {'lambda2':>12s} "
              f"{'|sum - div| / |div|':>20s}")
        for name in (n for n in SPECTRUM if n in names):
            for f in factors:
                res, cpu = _point(name, replace(four, tangent_tol_factor=f))
                div = float(res.divergence_mean)
                r = dict(part="B", case=name, method="dp5", factor=f, exponents=4, cpu_s=cpu,
                         n_steps=res.stats["n_steps"], n_rosenbrock=0, lambda1=float(res.exponents[0]),
                         lambda2=float(res.exponents[1]), lambda1_err=float("nan"),
                         stderr=float(res.exponents_stderr[0]), regime=res.regime, period=res.period or 0,
                         period_ref=0, trace_rel=abs(float(res.exponents.sum()) - div) / abs(div))
                rows.append(r)
                print(f"{name:8s} {f:6g} {cpu:7.2f} {r['n_steps']:9d} {r['lambda1']:+12.8f} {r['lambda2']:+12.8f} "
                      f"{r['trace_rel']:20.1e}", flush=True)
    bc.write_csv(Path(args.out), rows, FIELDS)
    print(f"\nwritten {args.out}; {platform.machine()}, {os.cpu_count()} cpus")


if __name__ == "__main__":
    main()
