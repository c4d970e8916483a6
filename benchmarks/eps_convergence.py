"""Is the eps at which smoothing agrees with dry friction a property of the cell, or of the
numerics? For a handful of cells of the chaos_xi2_gamma family: the smoothed law at eps = 1e2 ..
1e6 and the exact model, each decided by the regime rule (``compute_point``, the default map's
settings), and the eps from which every larger one agrees (``compare``'s rule: regime and period
equal, lambda1 within the combined half-width or the relevance margin) at the map's settings and
at half the tolerance with twice the averaging time.

Prints the table and writes ``benchmarks/out/eps_convergence.csv``. Run from the repository
root: ``nice .venv/bin/python benchmarks/eps_convergence.py [--cells 4] [--jobs 2]``.
"""
import argparse
import csv
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from stickslip_core.compare import AGREEMENT, classify  # noqa: E402
from stickslip_core.lyapunov import quantile  # noqa: E402
from stickslip_core.point import compute_point  # noqa: E402
from stickslip_core.regimes import CODE  # noqa: E402
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
FAMILY = dict(xi1=0.1, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2)
X0 = [-0.1, 0.0, 0.2, 0.0]
EPS = (1e2, 1e3, 1e4, 1e5, 1e6)
# (xi2, gamma): a cycle, weak and strong chaos, and cells where the issue found the models apart
CELLS = ((1.2, 2.0), (0.5, 1.7), (0.4, 0.5), (1.3, 1.4), (0.5, 0.6), (0.7, 0.25))
# the eps-convergence map's settings (config/scenes/eps_convergence.yaml), then half the
# tolerance with twice the averaging time
SETTINGS = {"map": dict(transient=300, time=200, max_time=51200, n_batches=20, lambda_precision=0.1),
            "half rtol, twice the time": dict(transient=300, time=400, max_time=102400, n_batches=20, rtol=5e-9,
                                              atol=5e-11, lambda_precision=0.1)}


def run(job):
    name, (xi2, gamma), eps = job
    st = Settings(exponents=1, **SETTINGS[name]).validated()
    system = "stickslip_exact" if eps is None else "stickslip"
    params = dict(FAMILY, xi2=xi2, gamma=gamma, eps=1e3 if eps is None else eps)
    c0 = time.process_time()
    r = compute_point(system, params, X0, st)
    return {"settings": name, "xi2": xi2, "gamma": gamma, "eps": "exact" if eps is None else eps,
            "regime": r.regime, "period": r.period, "lambda1": float(r.exponents[0]),
            "half": float(quantile(st) * r.exponents_stderr[0]), "cpu_s": time.process_time() - c0}


def agree(a, b):
    """``compare``'s rule (``compare.classify``) on two rows."""
    flag = classify(CODE[a["regime"]], CODE[b["regime"]], a["period"], b["period"], a["lambda1"], b["lambda1"],
                    a["half"], b["half"])
    return int(flag) == AGREEMENT.index("agree")


def converged_eps(rows, exact):
    ok = [agree(r, exact) for r in rows]
    for i in range(len(rows)):
        if all(ok[i:]):
            return rows[i]["eps"]
    return float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--cells", type=int, default=len(CELLS))
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    cells = CELLS[:args.cells]
    jobs = [(name, c, e) for name in SETTINGS for c in cells for e in (*EPS, None)]
    with Pool(args.jobs) as pool:
        rows = pool.map(run, jobs, chunksize=1)
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "eps_convergence.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"{'xi2':>5} {'gamma':>6} " + " ".join(f"{n:>28}" for n in SETTINGS) + "   stable")
    for c in cells:
        got = []
        for name in SETTINGS:
            sel = [r for r in rows if r["settings"] == name and (r["xi2"], r["gamma"]) == c]
            exact = [r for r in sel if r["eps"] == "exact"][0]
            smooth = sorted([r for r in sel if r["eps"] != "exact"], key=lambda r: r["eps"])
            got.append(converged_eps(smooth, exact))
            labels = ",".join(f"{r['regime'][:4]}{r['period'] or ''}" for r in smooth)
            print(f"  {name}: exact {exact['regime']} {exact['period']} lambda1 {exact['lambda1']:.4f}; smoothed "
                  f"{labels}; cpu {sum(r['cpu_s'] for r in sel):.1f} s")
        same = all((isinstance(g, float) and np.isnan(g)) == (isinstance(got[0], float) and np.isnan(got[0]))
                   and (g == got[0] or (np.isnan(g) and np.isnan(got[0]))) for g in got)
        print(f"{c[0]:>5} {c[1]:>6} " + " ".join(f"{g:>28}" for g in got) + f"   {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
