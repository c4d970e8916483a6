"""Wall time of the exact (Filippov) model against explicit DP5 on the smoothed law.

For the sticking cases of the paper (Figs. 3, 7, 17, 18, parameters and initial conditions
from the captions) it integrates ``--time`` time units (default 2000, no transient) with the
largest Lyapunov exponent on

* ``stickslip_exact`` (method ``exact``: event-driven DP5 per mode, saltation matrices) at
  each tolerance of ``--rtols`` (default 1e-8 and 1e-6, atol = rtol/100) and once at a
  tolerance 1000x tighter than the tightest, whose differences (lambda1 and the first 20
  Poincare points, section y1dot=0:-) are the numerical error the speed was bought at;
* ``stickslip`` at eps = ``--eps`` (default 1e3) with method ``dp5`` at the same tolerance.

Both models put the tangent vector in the error norm (the default). In slip both need the
same steps (the velocity-weakening slip law makes the tangent dynamics grow at rates up to
gamma / xi there); the smoothed law adds the 1e-5..1e-4 steps of every stick, which the exact
model replaces by a few steps of its stick modes, so the speed-up is about
1 + (smoothed stick steps) / (slip steps) and is largest where sticks dominate.

The speed-up is wall(dp5) / wall(exact), and the same for this process's CPU time (steadier
on a shared machine); the issue's floor is 100. lambda1 of the two
models differs by the model error of eps (the smoothed law releases below the static limit,
by about 2 sqrt(2 gamma / (pi eps)), and does not truly stick), not by integration error.

A second table compares the two at equal accuracy as approximations of dry friction: the
smoothed run at the tightest tolerance differs from the exact reference by the model error of
eps (lambda1 and the first 20 Poincare points); the exact model is run at each of
``--loose-rtols`` too (default 1e-3..1e-7), each with the largest steps of ``--loose-h-max``
(default 0.1, the settings' default, and 1: the exact model's stick times and transitions are
events, so h_max only caps its steps while a mass slips, which at loose tolerances it does on
Figs. 17 and 18), and the speed-up there is CPU(dp5, smoothed, tightest rtol) / CPU(cheapest
exact run whose lambda1 and Poincare differences from the reference are both not larger than
the smoothed run's). The exact runs are timed as the median of ``--repeats`` runs (default 5:
they take milliseconds), the smoothed ones of ``--dp5-repeats`` (default 3): the
machine's speed drifts by 10-30% over minutes, which a single run of each would put into the ratio.

Prints the tables and writes ``benchmarks/out/exact.csv`` (and ``exact_accuracy.csv``). Run from the repository root:
``nice .venv/bin/python benchmarks/exact.py [--time 2000] [--eps 1e3] [--rtols 1e-8,1e-6]
[--cases fig03,fig07]``.
"""
import argparse
import csv
import os
import platform
import time
from pathlib import Path

import numpy as np

from stickslip_core.point import compute_point
from stickslip_core.settings import Settings
from stickslip_core.formatting import plain_text

CASES = {
    "fig03": (dict(gamma=3, beta=1, v0=0.2, alpha0=0, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1),
              (0.0, 0.2, 0.0, 0.2)),
    "fig07": (dict(gamma=3, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1,
                   xi2=0.1), (0.0, 0.0, 0.12, 0.0)),
    "fig17": (dict(gamma=3, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0, beta1=0.31, beta2=0.1, xi1=0.12,
                   xi2=2), (0.0, 0.7, 0.0, 0.0)),
    "fig18": (dict(gamma=2.09, beta=0.984, v0=0.043, alpha0=0.01, alpha1=0, alpha2=0.015, beta1=0.31, beta2=0.108,
                   xi1=0.07, xi2=2.23), (0.0, 5.0, 0.0, -5.0)),
}


def _settings(method, T, rtol, h_max=0.1):
    return Settings(method=method, rtol=rtol, atol=rtol * 1e-2, transient=0.0, time=T, exponents=1,
                    n_history=20, n_batches=10, max_steps=2_000_000_000, h_max=h_max)


def _timed(system, params, x0, settings, repeats=1):
    """Result, wall seconds and CPU seconds of this process (the machine may be shared); the
    medians over ``repeats`` runs."""
    walls, cpus = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        res = compute_point(system, params, x0, settings)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return res, float(np.median(walls)), float(np.median(cpus))


def _poincare_diff(a, b, k=20):
    k = min(k, len(a.poincare), len(b.poincare))
    if k == 0:
        return float("nan")
    return float(np.max(np.abs(a.poincare[:k, 1:] - b.poincare[:k, 1:])))


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--eps", type=float, default=1e3)
    ap.add_argument("--rtols", default="1e-8,1e-6", help="tolerances (both models), comma-separated")
    ap.add_argument("--loose-rtols", default="1e-3,1e-4,1e-5,1e-6,1e-7",
                    help="further tolerances of the exact model for the equal-accuracy table")
    ap.add_argument("--loose-h-max", default="0.1,1",
                    help="largest steps of the exact model for the equal-accuracy table (0.1 is the default)")
    ap.add_argument("--repeats", type=int, default=5, help="runs per exact-model timing (median)")
    ap.add_argument("--dp5-repeats", type=int, default=3, help="runs per smoothed-model timing (median)")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "exact.csv"))
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    rtols = [float(r) for r in args.rtols.split(",") if r]

    # Compile (or load from the cache) both kernels before timing anything.
    p0, x0 = CASES["fig03"]
    compute_point("stickslip_exact", p0, x0, _settings("exact", 1.0, rtols[0]))
    compute_point("stickslip", dict(p0, eps=args.eps), x0, _settings("dp5", 0.01, rtols[0]))

    loose = sorted({float(r) for r in args.loose_rtols.split(",") if r} | set(rtols), reverse=True)
    h_maxes = [float(h) for h in args.loose_h_max.split(",") if h]
    default_h_max = Settings().h_max
    rows, acc_rows = [], []
    for name in names:
        params, x0 = CASES[name]
        ref = _timed("stickslip_exact", params, x0, _settings("exact", args.time, min(rtols) * 1e-3))[0]
        exact_runs = {}
        for rtol in rtols:
            ex, t_ex, c_ex = _timed("stickslip_exact", params, x0, _settings("exact", args.time, rtol), args.repeats)
            exact_runs[rtol, default_h_max] = (ex, c_ex)
            sm, t_sm, c_sm = _timed("stickslip", dict(params, eps=args.eps), x0, _settings("dp5", args.time, rtol),
                                    args.dp5_repeats)
            if rtol == min(rtols):
                smooth = (sm, c_sm, rtol)
            rows.append(dict(
                case=name, time=args.time, eps=args.eps, rtol=rtol,
                exact_wall_s=t_ex, exact_cpu_s=c_ex, exact_steps=ex.n_steps, exact_status=ex.status,
                exact_lambda1=float(ex.exponents[0]), exact_lambda1_stderr=float(ex.exponents_stderr[0]),
                exact_lambda1_err=abs(float(ex.exponents[0]) - float(ref.exponents[0])),
                exact_poincare_err=_poincare_diff(ex, ref),
                exact_stick1=float(ex.stick_fraction[0]), exact_stick2=float(ex.stick_fraction[1]),
                dp5_wall_s=t_sm, dp5_cpu_s=c_sm, dp5_steps=sm.n_steps, dp5_status=sm.status,
                dp5_lambda1=float(sm.exponents[0]), dp5_lambda1_stderr=float(sm.exponents_stderr[0]),
                model_poincare_diff=_poincare_diff(ex, sm),
                speedup=t_sm / t_ex, speedup_cpu=c_sm / c_ex,
            ))
            r = rows[-1]
            print(f"{name} rtol={rtol:g}: exact {t_ex:.3f} s ({ex.n_steps} steps), dp5 eps={args.eps:g} "
                  f"{t_sm:.1f} s ({sm.n_steps} steps): {r['speedup']:.0f}x wall, {r['speedup_cpu']:.0f}x cpu", flush=True)

        # Equal accuracy as an approximation of dry friction (the exact reference).
        for rtol in loose:
            for h_max in h_maxes:
                if (rtol, h_max) not in exact_runs:
                    ex, _, c_ex = _timed("stickslip_exact", params, x0, _settings("exact", args.time, rtol, h_max),
                                         args.repeats)
                    exact_runs[rtol, h_max] = (ex, c_ex)
        sm, c_sm, sm_rtol = smooth
        sm_l1 = abs(float(sm.exponents[0]) - float(ref.exponents[0]))
        sm_pc = _poincare_diff(sm, ref)
        for (rtol, h_max), (ex, c_ex) in sorted(exact_runs.items(), key=lambda kv: (kv[0][1], -kv[0][0])):
            l1 = abs(float(ex.exponents[0]) - float(ref.exponents[0]))
            pc = _poincare_diff(ex, ref)
            acc_rows.append(dict(case=name, exact_rtol=rtol, exact_h_max=h_max, exact_cpu_s=c_ex, exact_steps=ex.n_steps,
                                 exact_lambda1_err=l1, exact_poincare_err=pc, smooth_rtol=sm_rtol, smooth_cpu_s=c_sm,
                                 smooth_lambda1_err=sm_l1, smooth_poincare_err=sm_pc,
                                 as_accurate=bool(l1 <= sm_l1 and pc <= sm_pc), speedup_cpu=c_sm / c_ex))

    print()
    print(f"T = {args.time:g}, lambda1 only, smoothed law at eps = {args.eps:g}; num.err = |change| of the exact "
          f"model at rtol = {min(rtols) * 1e-3:g}; model = max |Poincare point difference| exact vs smoothed "
          f"(first 20; large where the orbits separate); {platform.machine()}, {os.cpu_count()} cpus")
    print(f"{'case':6} {'rtol':>6} {'exact s':>8} {'steps':>7} {'lambda1':>8} {'+-':>6} {'num.err':>8} "
          f"{'poinc.err':>9} {'dp5 s':>7} {'steps':>8} {'lambda1':>8} {'+-':>6} {'model':>7} {'x wall':>6} "
          f"{'x cpu':>6}")
    for r in rows:
        print(f"{r['case']:6} {r['rtol']:6.0e} {r['exact_wall_s']:8.3f} {r['exact_steps']:7d} "
              f"{r['exact_lambda1']:8.4f} {r['exact_lambda1_stderr']:6.4f} {r['exact_lambda1_err']:8.1e} "
              f"{r['exact_poincare_err']:9.1e} {r['dp5_wall_s']:7.2f} {r['dp5_steps']:8d} {r['dp5_lambda1']:8.4f} "
              f"{r['dp5_lambda1_stderr']:6.4f} {r['model_poincare_diff']:7.1e} {r['speedup']:6.0f} "
              f"{r['speedup_cpu']:6.0f}")
    print(f"\nEqual accuracy as an approximation of dry friction: differences from the exact model at rtol "
          f"{min(rtols) * 1e-3:g} (lambda1; first 20 Poincare points); CPU s (exact: median of {args.repeats})")
    print(f"{'case':6} {'model':>22} {'cpu s':>7} {'steps':>8} {'|dlam1|':>8} {'dPoinc':>8} {'as accurate':>11} "
          f"{'x cpu':>6}")
    for name in names:
        sel = [r for r in acc_rows if r["case"] == name]
        r0 = sel[0]
        label = "smoothed dp5 " + format(r0["smooth_rtol"], ".0e")
        print(f"{name:6} {label:>22} {r0['smooth_cpu_s']:7.3f} {'':>8} "
              f"{r0['smooth_lambda1_err']:8.1e} {r0['smooth_poincare_err']:8.1e}")
        for r in sel:
            label = f"exact {r['exact_rtol']:.0e} h_max {r['exact_h_max']:g}"
            verdict = "yes" if r["as_accurate"] else "no"
            print(f"{'':6} {label:>22} {r['exact_cpu_s']:7.4f} {r['exact_steps']:8d} {r['exact_lambda1_err']:8.1e} "
                  f"{r['exact_poincare_err']:8.1e} {verdict:>11} {r['speedup_cpu']:6.0f}")
        ok = [r for r in sel if r["as_accurate"]]
        if ok:
            best = min(ok, key=lambda r: r["exact_cpu_s"])
            print(f"{'':6} cheapest as accurate: exact at rtol {best['exact_rtol']:.0e}, h_max "
                  f"{best['exact_h_max']:g}, {best['speedup_cpu']:.0f}x cpu")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for path, table in ((out, rows), (out.with_name(out.stem + "_accuracy.csv"), acc_rows)):
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
        print(f"written {path}")
    return rows


if __name__ == "__main__":
    main()
