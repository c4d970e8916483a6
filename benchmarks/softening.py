"""Evidence for reading beta2 > 0 as a hardening spring (docs/model.md).

For every parameter set of the paper's captions and bifurcation scenes, integrate once with the
cubic term as printed in Eq. (7) (softening: beta2 -> -beta2 in our convention) and once as we
read it (hardening), from the caption's initial condition, and report when the printed model
escapes (|x| > 1e4) and how large the hardening orbit stays. Prints a table, writes CSV.

    python benchmarks/softening.py [--time 200]
"""
import argparse
import csv
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from stickslip_core.orbit import run_orbit
from stickslip_core.settings import Settings
from stickslip_core.formatting import plain_text

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "reproduce"))
from paper import CASES  # noqa: E402  reproduce/paper.py: the captions as data

SCENES = {  # SPEC's bifurcation families at one parameter value each
    "fig12 (xi2=1.2)": (dict(gamma=2.03, beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12,
                             beta2=0.2, xi1=0.1, xi2=1.2), (-0.1, 0, 0.2, 0)),
    "fig27 (gamma=0.3)": (dict(beta=1, v0=3, alpha0=0.003, alpha1=0.05, alpha2=0, beta1=0.2, beta2=2.34, xi1=0.45,
                               xi2=0.76, gamma=0.3), (1, -0.78, -2.32, 3)),
    "fig28 (gamma=0.2)": (dict(beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2,
                               xi1=0.1, xi2=0.7, gamma=0.2), (-0.1, 0, 0.2, 0)),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.splitlines()[0]))
    ap.add_argument("--time", type=float, default=200.0, help="integration time of each run")
    ap.add_argument("--out", default="benchmarks/out/softening.csv")
    args = ap.parse_args(argv)
    sets = {c.name: (c.params, c.x0) for c in CASES}
    sets.update(SCENES)
    s = Settings(method="auto", transient=0.0, time=args.time, n_history=2, n_batches=2)
    rows = []
    print(f"{'case':20s} {'beta2':>6s} {'printed (softening)':>22s} {'hardening: max|y|':>18s} {'wall s':>7s}")
    for name, (params, x0) in sets.items():
        t0 = time.perf_counter()
        soft = run_orbit("stickslip", {**params, "beta2": -params["beta2"]}, x0, s)
        hard = run_orbit("stickslip", params, x0, replace(s, max_poincare=64))
        esc = f"escapes at t={soft.t_end:.1f}" if soft.status == "escaped" else f"{soft.status} to t={soft.t_end:g}"
        bound = max(abs(hard.x_final[0]), abs(hard.x_final[2]))
        amp = max(bound, float(np.max(np.abs(hard.poincare[:, [1, 3]]))) if len(hard.poincare) else bound)
        wall = time.perf_counter() - t0
        print(f"{name:20s} {params['beta2']:6.3g} {esc:>22s} {amp:18.3g} {wall:7.1f}"
              + ("" if hard.status == "ok" else f"  hardening: {hard.status}"))
        rows.append(dict(case=name, beta2=params["beta2"], printed_status=soft.status, printed_t_end=soft.t_end,
                         hardening_status=hard.status, hardening_max_abs_y=amp, wall_s=wall))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
