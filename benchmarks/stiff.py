"""CPU time, steps and lambda1 of the stiff solvers ROS34PW2, Rodas5P and the DP5/Rodas5P switch
(what ``auto`` runs) against explicit DP5 on sticking cases, compared at equal error.

For the sticking cases of the paper (Figs. 3, 7, 17, 18 and points of the Fig. 12 / Fig. 28
families, parameters and initial conditions from the captions and SPEC's scene table,
eps = 1e3) it integrates ``--time`` time units (default 2000, no transient) of the smoothed
model with ``--exponents`` tangent vectors (default 1: lambda1; in the error control) by

* ``dp5`` at ``--dp5-rtols`` (its steps are bounded by stability while a mass sticks, so its
  cost hardly depends on the tolerance), atol = rtol / 100,
* ``ros34pw2`` at ``--ros-rtols``, atol = rtol / 100,
* ``rodas5p`` at ``--rodas-rtols`` with atol = rtol / 100 (the settings' default ratio) and at
  ``--rodas-rtols-unit-atol`` with atol = rtol: the tangent vectors are unit vectors, whose
  small components atol = rtol / 100 resolves far below what lambda1 needs,
* ``switch`` (DP5 or Rodas5P per step, ``driver._stiffness_switch``; ``auto`` on these cases) at
  ``--switch-rtols``, atol = rtol / 100,
* a reference, ``dp5`` at ``--ref-rtol`` (default 1e-10, atol / 100).

The error of a run is |lambda1 - lambda1_ref| (and |lambda_m - lambda_m_ref| of the last
exponent) and the largest difference of its first 20 Poincare points (section y1dot=0:-)
from the reference's. For a chaotic orbit the trajectories separate, so lambda1 differences at
the level of its standard error (``stderr``, batch means) are sampling, not integration, error.

Cost is the process CPU time (``cpu_s``; the wall time of a shared machine also counts the
other jobs' time slices). The speed-up at equal error: for each dp5 run and each stiff method,
the cheapest run of that method whose error is not larger: cpu(dp5) / cpu(method), for the
lambda1 error, for the Poincare error, and for both at once. The issue's floor is 20.

Prints the tables and writes ``benchmarks/out/stiff.csv`` (``--out``). Run from the repository
root: ``nice .venv/bin/python benchmarks/stiff.py [--time 2000] [--cases fig03,fig07]``.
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

# The Fig. 12 / Fig. 28 family (SPEC scene table; xi1 = 0.1 as in Fig. 28's caption).
_FIG12 = dict(gamma=2.03, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
              xi1=0.1)
_FIG12_X0 = (-0.1, 0.0, 0.2, 0.0)

CASES = {
    "fig03": (dict(gamma=3, beta=1, v0=0.2, alpha0=0, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1, xi2=0.1),
              (0.0, 0.2, 0.0, 0.2)),
    "fig07": (dict(gamma=3, beta=0.5, v0=0.2, alpha0=0.1, alpha1=0, alpha2=0, beta1=0.1, beta2=0.1, xi1=0.1,
                   xi2=0.1), (0.0, 0.0, 0.12, 0.0)),
    "fig17": (dict(gamma=3, beta=0.04, v0=0.2, alpha0=0.1, alpha1=0.03, alpha2=0, beta1=0.31, beta2=0.1, xi1=0.12,
                   xi2=2), (0.0, 0.7, 0.0, 0.0)),
    "fig18": (dict(gamma=2.09, beta=0.984, v0=0.043, alpha0=0.01, alpha1=0, alpha2=0.015, beta1=0.31, beta2=0.108,
                   xi1=0.07, xi2=2.23), (0.0, 5.0, 0.0, -5.0)),
    "f12x0.3": (dict(_FIG12, xi2=0.3), _FIG12_X0),
    "f12x0.7": (dict(_FIG12, xi2=0.7), _FIG12_X0),
    "f12x1.2": (dict(_FIG12, xi2=1.2), _FIG12_X0),
    "f12x2.0": (dict(_FIG12, xi2=2.0), _FIG12_X0),
    "f28g0.15": (dict(_FIG12, xi2=0.7, gamma=0.15), _FIG12_X0),
    "f28g0.25": (dict(_FIG12, xi2=0.7, gamma=0.25), _FIG12_X0),
}

STIFF = ("ros34pw2", "rodas5p", "switch")
FIELDS = ("case", "method", "rtol", "atol", "exponents", "cpu_s", "wall_s", "n_steps", "n_rejected", "n_rhs",
          "lambda1", "stderr", "lambda1_err", "lambda_last_err", "poincare_err", "n_crossings", "stick1", "stick2",
          "status")


def _settings(method, T, rtol, atol, m):
    return Settings(method=method, rtol=rtol, atol=atol, transient=0.0, time=T, exponents=m,
                    n_history=20, n_batches=10, max_steps=2_000_000_000)


def _run(name, method, rtol, T, atol=None, m=1):
    params, x0 = CASES[name]
    atol = rtol * 1e-2 if atol is None else atol
    c0, w0 = time.process_time(), time.perf_counter()
    res = compute_point("stickslip", params, x0, _settings(method, T, rtol, atol, m))
    return res, time.process_time() - c0, time.perf_counter() - w0


def _poincare_diff(a, b, k=20):
    k = min(k, len(a.poincare), len(b.poincare))
    if k == 0:
        return float("nan")
    return float(np.max(np.abs(a.poincare[:k, 1:] - b.poincare[:k, 1:])))


def _row(name, method, rtol, atol, m, res, cpu, wall, ref):
    return dict(case=name, method=method, rtol=rtol, atol=atol, exponents=m, cpu_s=cpu, wall_s=wall,
                n_steps=res.stats["n_steps"], n_rejected=res.stats["n_rejected"], n_rhs=res.stats["n_rhs"],
                lambda1=float(res.exponents[0]), stderr=float(res.exponents_stderr[0]),
                lambda1_err=abs(float(res.exponents[0]) - float(ref.exponents[0])),
                lambda_last_err=abs(float(res.exponents[-1]) - float(ref.exponents[-1])),
                poincare_err=_poincare_diff(res, ref), n_crossings=res.n_crossings,
                stick1=float(res.stick_fraction[0]), stick2=float(res.stick_fraction[1]), status=res.status)


def speedups(rows, method, keys=("lambda1_err",)):
    """For each dp5 row: the cheapest ``method`` row of the same case whose errors (``keys``) are
    all not larger; returns (case, dp5 rtol, dp5 errors, method rtol, method atol, cpu ratio,
    steps ratio) tuples (None / nan where no run of ``method`` is as accurate)."""
    out = []
    for d in (r for r in rows if r["method"] == "dp5"):
        errs = tuple(d[k] for k in keys)
        cands = [r for r in rows if r["case"] == d["case"] and r["method"] == method and r["status"] == "ok"
                 and all(r[k] <= d[k] for k in keys)]
        if not cands:
            out.append((d["case"], d["rtol"], errs, None, None, float("nan"), float("nan")))
            continue
        best = min(cands, key=lambda r: r["cpu_s"])
        out.append((d["case"], d["rtol"], errs, best["rtol"], best["atol"], d["cpu_s"] / best["cpu_s"],
                    d["n_steps"] / best["n_steps"]))
    return out


def _floats(text):
    return [float(x) for x in text.split(",") if x]


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--time", type=float, default=2000.0)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--exponents", type=int, default=1)
    ap.add_argument("--dp5-rtols", default="1e-4,1e-6,1e-8")
    ap.add_argument("--ros-rtols", default="1e-3,1e-4,1e-5,1e-6,1e-7,1e-8")
    ap.add_argument("--rodas-rtols", default="1e-4,1e-6,1e-8")
    ap.add_argument("--rodas-rtols-unit-atol", default="1e-4,1e-5,1e-6,1e-7,1e-8,3e-9,1e-9,3e-10")
    ap.add_argument("--switch-rtols", default="1e-4,1e-5,1e-6,1e-7,1e-8,1e-9")
    ap.add_argument("--ref-rtol", type=float, default=1e-10)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "stiff.csv"))
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    m = args.exponents
    todo = ([("dp5", r, r * 1e-2) for r in _floats(args.dp5_rtols)]
            + [("ros34pw2", r, r * 1e-2) for r in _floats(args.ros_rtols)]
            + [("rodas5p", r, r * 1e-2) for r in _floats(args.rodas_rtols)]
            + [("rodas5p", r, r) for r in _floats(args.rodas_rtols_unit_atol)]
            + [("switch", r, r * 1e-2) for r in _floats(args.switch_rtols)])

    # Compile (or load from the cache) every step family before timing anything.
    for method in ("dp5",) + STIFF:
        _run("fig03", method, 1e-6, 0.05, m=m)

    rows = []
    print(f"{'case':8} {'method':9} {'rtol':>7} {'atol':>7} {'cpu s':>7} {'wall s':>7} {'steps':>9} "
          f"{'lambda1':>12} {'stderr':>8} {'|dlam1|':>8} {'|dlam_m|':>8} {'dPoinc':>8} {'stick1':>6} {'stick2':>6}")
    for name in names:
        ref, cpu_ref, wall_ref = _run(name, "dp5", args.ref_rtol, args.time, m=m)
        case_rows = [_row(name, "dp5(ref)", args.ref_rtol, args.ref_rtol * 1e-2, m, ref, cpu_ref, wall_ref, ref)]
        for method, rtol, atol in todo:
            res, cpu, wall = _run(name, method, rtol, args.time, atol=atol, m=m)
            case_rows.append(_row(name, method, rtol, atol, m, res, cpu, wall, ref))
        for r in case_rows:
            print(f"{r['case']:8} {r['method']:9} {r['rtol']:7.0e} {r['atol']:7.0e} {r['cpu_s']:7.2f} "
                  f"{r['wall_s']:7.2f} {r['n_steps']:9d} {r['lambda1']:12.8f} {r['stderr']:8.1e} "
                  f"{r['lambda1_err']:8.1e} {r['lambda_last_err']:8.1e} {r['poincare_err']:8.1e} "
                  f"{r['stick1']:6.3f} {r['stick2']:6.3f}" + ("" if r["status"] == "ok" else f" {r['status']}"),
                  flush=True)
        rows += case_rows

    for keys, label in ((("lambda1_err",), "lambda1 error"), (("poincare_err",), "Poincare error"),
                        (("lambda1_err", "poincare_err"), "both errors")):
        print(f"\nCPU speed-up over dp5 at equal {label} (cheapest run with error <= the dp5 run's):")
        print(f"{'case':8} {'dp5 rtol':>8} {'error':>17} " + " ".join(f"{mt + ' rtol/atol':>22} {'cpu x':>6}"
                                                               f" {'steps x':>7}" for mt in STIFF))
        per = {mt: speedups(rows, mt, keys) for mt in STIFF}
        for i, base in enumerate(per[STIFF[0]]):
            case, rt, errs = base[:3]
            line = f"{case:8} {rt:8.0e} {' '.join(f'{e:8.1e}' for e in errs):>17}"
            for mt in STIFF:
                _, _, _, rr, ra, cx, sx = per[mt][i]
                tol = f"{rr:.0e}/{ra:.0e}" if rr is not None else "none"
                line += f" {tol:>22} {cx:6.1f} {sx:7.1f}"
            print(line)

    print("\nCPU seconds per point (2000 time units scaled from --time):")
    for name in names:
        cr = [r for r in rows if r["case"] == name]
        dp = min(r["cpu_s"] for r in cr if r["method"] == "dp5")
        line = f"{name:8} dp5 {dp * 2000.0 / args.time:6.2f}"
        for mt in STIFF:
            sel = [r for r in cr if r["method"] == mt and r["rtol"] == 1e-8 and r["atol"] == 1e-8] or \
                  [r for r in cr if r["method"] == mt and r["rtol"] == 1e-8]
            if sel:
                line += f"  {mt}@1e-8 {sel[0]['cpu_s'] * 2000.0 / args.time:6.2f}"
        print(line)

    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        fh.write(f"# stickslip benchmarks/stiff.py time={args.time} exponents={m} machine={platform.machine()} "
                 f"python={platform.python_version()} cpus={os.cpu_count()}\n")
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in FIELDS})
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
