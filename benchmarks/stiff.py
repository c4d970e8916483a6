"""Wall time, steps and lambda1 of the stiff solver ROS34PW2 against explicit DP5 on sticking cases.

For the sticking cases of the paper (Figs. 3, 7, 17, 18, parameters and initial conditions
from the captions, eps = 1e3) it integrates ``--time`` time units (default 2000, no transient)
of the smoothed model with the largest Lyapunov exponent (one tangent vector, in the error
control) by

* ``dp5`` at ``--dp5-rtols`` (its steps are bounded by stability while a mass sticks, so its
  cost hardly depends on the tolerance),
* ``ros34pw2`` at ``--ros-rtols``,
* a reference, ``dp5`` at ``--ref-rtol`` (default 1e-10),

with atol = rtol / 100. The error of a run is |lambda1 - lambda1_ref| and the largest
difference of its first 20 Poincare points (section y1dot=0:-) from the reference's. For a
chaotic orbit the trajectories separate, so lambda1 differences at the level of its standard
error (``stderr``, batch means) are sampling, not integration, error.

The speed-up at equal error: for each dp5 run, the cheapest ros34pw2 run whose lambda1 error
is not larger; wall(dp5) / wall(ros34pw2) and the ratio of steps. The issue's floor is 20.

Prints a table and writes ``benchmarks/out/stiff.csv``. Run from the repository root:
``nice .venv/bin/python benchmarks/stiff.py [--time 2000] [--cases fig03,fig07]``.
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

FIELDS = ("case", "method", "rtol", "wall_s", "n_steps", "n_rejected", "n_rhs", "lambda1", "stderr",
          "lambda1_err", "poincare_err", "n_crossings", "stick1", "stick2", "status")


def _settings(method, T, rtol):
    return Settings(method=method, rtol=rtol, atol=rtol * 1e-2, transient=0.0, time=T, exponents=1,
                    n_history=20, n_batches=10, max_steps=2_000_000_000)


def _run(name, method, rtol, T):
    params, x0 = CASES[name]
    t = time.perf_counter()
    res = compute_point("stickslip", params, x0, _settings(method, T, rtol))
    return res, time.perf_counter() - t


def _poincare_diff(a, b, k=20):
    k = min(k, len(a.poincare), len(b.poincare))
    if k == 0:
        return float("nan")
    return float(np.max(np.abs(a.poincare[:k, 1:] - b.poincare[:k, 1:])))


def _row(name, method, rtol, res, wall, ref):
    return dict(case=name, method=method, rtol=rtol, wall_s=wall, n_steps=res.stats["n_steps"],
                n_rejected=res.stats["n_rejected"], n_rhs=res.stats["n_rhs"],
                lambda1=float(res.exponents[0]), stderr=float(res.exponents_stderr[0]),
                lambda1_err=abs(float(res.exponents[0]) - float(ref.exponents[0])),
                poincare_err=_poincare_diff(res, ref), n_crossings=res.n_crossings,
                stick1=float(res.stick_fraction[0]), stick2=float(res.stick_fraction[1]), status=res.status)


def speedups(rows):
    """For each dp5 row: the cheapest ros34pw2 row of the same case with a lambda1 error not
    larger; returns (case, dp5 rtol, error, ros rtol, wall ratio, steps ratio) tuples."""
    out = []
    for d in (r for r in rows if r["method"] == "dp5"):
        cands = [r for r in rows if r["case"] == d["case"] and r["method"] == "ros34pw2"
                 and r["lambda1_err"] <= d["lambda1_err"]]
        if not cands:
            out.append((d["case"], d["rtol"], d["lambda1_err"], None, float("nan"), float("nan")))
            continue
        best = min(cands, key=lambda r: r["wall_s"])
        out.append((d["case"], d["rtol"], d["lambda1_err"], best["rtol"], d["wall_s"] / best["wall_s"],
                    d["n_steps"] / best["n_steps"]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--dp5-rtols", default="1e-4,1e-6,1e-8")
    ap.add_argument("--ros-rtols", default="1e-3,1e-4,1e-5,1e-6,1e-7,1e-8")
    ap.add_argument("--ref-rtol", type=float, default=1e-10)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "stiff.csv"))
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    dp5_rtols = [float(x) for x in args.dp5_rtols.split(",") if x]
    ros_rtols = [float(x) for x in args.ros_rtols.split(",") if x]

    # Compile (or load from the cache) both step families before timing anything.
    for method in ("dp5", "ros34pw2"):
        _run("fig03", method, 1e-6, 0.05)

    rows = []
    print(f"{'case':6} {'method':9} {'rtol':>7} {'wall s':>8} {'steps':>10} {'lambda1':>12} {'stderr':>8} "
          f"{'|dlam1|':>9} {'dPoinc':>9} {'stick1':>6} {'stick2':>6}")
    for name in names:
        ref, wall_ref = _run(name, "dp5", args.ref_rtol, args.time)
        todo = [("dp5", r) for r in dp5_rtols] + [("ros34pw2", r) for r in ros_rtols]
        case_rows = [_row(name, "dp5(ref)", args.ref_rtol, ref, wall_ref, ref)]
        for method, rtol in todo:
            res, wall = _run(name, method, rtol, args.time)
            case_rows.append(_row(name, method, rtol, res, wall, ref))
        for r in case_rows:
            print(f"{r['case']:6} {r['method']:9} {r['rtol']:7.0e} {r['wall_s']:8.2f} {r['n_steps']:10d} "
                  f"{r['lambda1']:12.8f} {r['stderr']:8.1e} {r['lambda1_err']:9.1e} {r['poincare_err']:9.1e} "
                  f"{r['stick1']:6.3f} {r['stick2']:6.3f}" + ("" if r["status"] == "ok" else f" {r['status']}"),
                  flush=True)
        rows += case_rows

    print("\nspeed-up of ros34pw2 at equal lambda1 error (cheapest ros34pw2 run with error <= the dp5 run's):")
    print(f"{'case':6} {'dp5 rtol':>8} {'|dlam1|':>9} {'ros rtol':>8} {'wall x':>8} {'steps x':>8}")
    for case, rt, err, rr, wx, sx in speedups(rows):
        rr_s = f"{rr:8.0e}" if rr is not None else "    none"
        print(f"{case:6} {rt:8.0e} {err:9.1e} {rr_s} {wx:8.1f} {sx:8.1f}")

    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        fh.write(f"# stickslip benchmarks/stiff.py time={args.time} machine={platform.machine()} "
                 f"python={platform.python_version()} cpus={os.cpu_count()}\n")
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in FIELDS})
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
