"""Continuation of cycles (``stickslip continue``) against independent truth, and its cost.

A. Checks: the Bautin normal form's fold of cycles (analytic, lam = -1/4); the Neimark-Sacker
   point of ``torus`` (analytic: lam = 0, argument 2 pi beta); the period doubling
   of MatCont's adaptive control example (``lure``, beta = 1: alpha = 6.303020e-01, period
   6.364071, MatCont manual); the doubled branch's own doubling; a point of the period-doubling
   curve continued in (alpha, beta), checked by a one-parameter continuation in alpha at that
   beta.
B. The Fig. 28 family (xi2 = 0.7, gamma in [0.1, 0.3]): the period-3 cycle at gamma = 0.185
   continued both ways (at most 200 points each), CPU seconds of one process, correctors'
   evaluations, the special points.
C. The same family swept in follow mode (``stickslip sweep``, mode follow, both directions,
   step ``--step``): where the followed attractor changes its period or jumps. Each special
   point of B at which the branch's stability changes (what an attractor-following sweep can
   see) is matched with the nearest such change.
D. Floquet exponents log|mu1| / T at stable points of B against the second Lyapunov exponent
   of a long average (4000 time units) at the same parameters.

Prints the tables, writes ``benchmarks/out/continuation_*.csv`` and ``docs/continuation.md``.
Run from the repository root: ``nice .venv/bin/python benchmarks/continuation.py [--step 5e-4]``.
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_common as bc  # noqa: E402

from stickslip_core import continuation as C  # noqa: E402
from stickslip_core.atlas import open_atlas  # noqa: E402
from stickslip_core.point import compute_point  # noqa: E402
from stickslip_core.settings import Settings  # noqa: E402
from stickslip_core.formatting import plain_text  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "out"
TIGHT = Settings(rtol=1e-10, atol=1e-12)
FIG28 = dict(beta=21, v0=0.2, alpha0=0.0045, alpha1=0.01, alpha2=0.19, beta1=0.12, beta2=0.2, xi1=0.1, xi2=0.7,
             eps=1e3)
X0 = (-0.1, 0.0, 0.2, 0.0)
BIN = Path(sys.executable).parent


def _table(rows, keys, markdown=False):
    return bc.keyed_table(rows, keys, markdown, digits=10, small=0.0001)


def checks():
    rows = []
    lam = -0.1
    q = (1 + np.sqrt(1 + 4 * lam)) / 2
    # the kernels' first calls in a process load (or compile) them: not part of the cost
    C.continue_cycle("bautin", {"lam": lam}, [np.sqrt(q), 0.0], 1, "lam", TIGHT, 2 * np.pi, max_points=3)
    compute_point("stickslip", dict(FIG28, gamma=0.185), X0, Settings(transient=10, time=10, exponents=2))
    c0 = time.process_time()
    b = C.continue_cycle("bautin", {"lam": lam}, [np.sqrt(q), 0.0], 1, "lam", TIGHT, 2 * np.pi, direction=-1,
                         p_min=-0.3, p_max=0.05, ds=0.02, max_points=80)
    f = [s for s in b.specials if s.kind == "fold"][0]
    rows.append(dict(case="Bautin normal form, fold of cycles", quantity="lam", ours=f.cycle.param, reference=-0.25,
                     source="analytic", error=abs(f.cycle.param + 0.25), cpu_s=time.process_time() - c0))
    c0 = time.process_time()
    b = C.continue_cycle("torus", {"lam": -0.2, "beta": 0.3}, [1.0, 0.0, 0.0, 0.0], 1, "lam", TIGHT, 2 * np.pi,
                         direction=1, p_min=-0.3, p_max=0.2, ds=0.02, max_points=60)
    ns = [s for s in b.specials if s.kind == "neimark_sacker"][0]
    rows.append(dict(case="circle x Hopf normal form (torus), beta = 0.3: Neimark-Sacker", quantity="lam",
                     ours=ns.cycle.param, reference=0.0, source="analytic", error=abs(ns.cycle.param),
                     cpu_s=time.process_time() - c0))
    arg = float(np.max(np.angle(ns.cycle.multipliers[:2])))
    rows.append(dict(case="  the pair's argument there", quantity="arg mu", ours=arg, reference=2 * np.pi * 0.3,
                     source="analytic (2 pi beta)", error=abs(arg - 2 * np.pi * 0.3), cpu_s=float("nan")))
    r = compute_point("lure", {"alpha": 0.8}, None, Settings(transient=500, time=200))
    c0 = time.process_time()
    b = C.continue_cycle("lure", {"alpha": 0.8}, r.cycle.point, 1, "alpha", TIGHT, r.cycle.time, direction=-1,
                         p_min=0.4, p_max=1.0, ds=0.02, max_points=100)
    cpu = time.process_time() - c0
    pd = [s for s in b.specials if s.kind == "period_doubling"][0]
    rows.append(dict(case="Lur'e (MatCont adaptx), beta = 1: period doubling", quantity="alpha", ours=pd.cycle.param,
                     reference=0.6303020, source="MatCont manual (7 digits)", error=abs(pd.cycle.param - 0.6303020),
                     cpu_s=cpu))
    rows.append(dict(case="  the cycle there", quantity="period", ours=pd.cycle.time, reference=6.364071,
                     source="MatCont manual (7 digits)", error=abs(pd.cycle.time - 6.364071), cpu_s=float("nan")))
    second = [s for s in b.children[0].specials if s.kind == "period_doubling"] if b.children else []
    if second:
        rows.append(dict(case="  the doubled branch's doubling", quantity="alpha", ours=second[0].cycle.param,
                         reference=float("nan"), source="(cascade: below the first)", error=float("nan"),
                         cpu_s=float("nan")))
    c0 = time.process_time()
    b1 = C.continue_cycle("lure", {"alpha": 0.8}, r.cycle.point, 1, "alpha", TIGHT, r.cycle.time, direction=-1,
                          p_min=0.4, p_max=1.0, ds=0.02, max_points=100, switch=False)
    cur = C.continue_special(b1, b1.specials[0], "beta", TIGHT, p2_range=(0.8, 1.2), ds=0.01, ds_max=0.05,
                             max_points=40, direction=-1)
    cpu = time.process_time() - c0
    al, be = cur.points[5].params
    r2 = compute_point("lure", {"alpha": al + 0.1, "beta": be}, None, Settings(transient=500, time=200))
    b2 = C.continue_cycle("lure", {"alpha": al + 0.1, "beta": be}, r2.cycle.point, 1, "alpha", TIGHT, r2.cycle.time,
                          direction=-1, p_min=0.3, p_max=1.2, ds=0.02, switch=False)
    got = [s.cycle.param for s in b2.specials if s.kind == "period_doubling"][0]
    rows.append(dict(case=f"Lur'e PD curve in (alpha, beta) at beta = {be:.6f}", quantity="alpha", ours=al,
                     reference=got, source="1-parameter continuation at that beta", error=abs(al - got), cpu_s=cpu))
    return rows


def fig28_branch(max_points):
    r = compute_point("stickslip", dict(FIG28, gamma=0.185), X0, Settings(transient=500, time=400, exponents=1))
    c0 = time.process_time()
    w0 = time.perf_counter()
    both = [C.continue_cycle("stickslip", dict(FIG28, gamma=0.185), r.cycle.point, r.period, "gamma", Settings(),
                             r.cycle.time, direction=d, p_min=0.1, p_max=0.3, ds=5e-3, ds_max=1e-2,
                             max_points=max_points, switch=False) for d in (1, -1)]
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return both[0].joined(both[1]), cpu, wall, [len(b.points) for b in both]


def follow_sweep(step, work):
    n = int(round(0.2 / step)) + 1
    scene = {"name": "fig28_follow", "title": "Fig. 28 family, follow mode", "system": "stickslip",
             "params": dict(FIG28), "x0": dict(zip(("y1", "y1dot", "y2", "y2dot"), X0)),
             "sweep": [{"param": "gamma", "linspace": [0.1, 0.3, n]}], "mode": "follow",
             "follow": {"axis": "gamma", "direction": "both"}, "needs": ["poincare"],
             "settings": {"transient": 500, "time": 500, "stop_when_periodic": True}}
    path = Path(work) / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    chunk, atlas = Path(work) / "chunk.nc", Path(work) / "atlas.nc"
    w0 = time.perf_counter()
    subprocess.run([str(BIN / "stickslip"), "sweep", str(path), "--out", str(chunk), "--progress", "none"], check=True)
    subprocess.run([str(BIN / "stickslip"), "merge", str(chunk), "--out", str(atlas)], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - w0
    events = []
    with open_atlas(atlas) as ds:
        g = np.asarray(ds.gamma.values, float)
        for branch in [str(b) for b in ds.branch.values]:
            d = ds.sel(branch=branch)
            per = np.asarray(d.period.values)
            y = np.asarray(d.poincare.sel(state="y2").values, float)
            top = np.nanmax(np.where(np.isfinite(y), y, -np.inf), axis=1)
            order = range(len(g) - 1) if branch == "up" else range(len(g) - 1, 0, -1)
            for i in order:
                j = i + 1 if branch == "up" else i - 1
                jump = abs(top[j] - top[i]) > 0.02
                if per[i] != per[j] or jump:
                    events.append(dict(branch=branch, gamma_before=g[i], gamma_after=g[j], period_before=int(per[i]),
                                       period_after=int(per[j]), jump=bool(jump)))
    return events, wall, n


def match(branch, events, step):
    rows = []
    for s in branch.specials:
        i = s.index
        before, after = branch.points[i].stable, branch.points[min(i + 1, len(branch.points) - 1)].stable
        if before == after:
            continue
        near = min(events, key=lambda e: abs(0.5 * (e["gamma_before"] + e["gamma_after"]) - s.cycle.param))
        mid = 0.5 * (near["gamma_before"] + near["gamma_after"])
        rows.append(dict(special=s.kind, gamma=s.cycle.param, sweep=near["branch"],
                         sweep_change=f"{near['gamma_before']:.4f} -> {near['gamma_after']:.4f}: period "
                                      f"{near['period_before']} -> {near['period_after']}"
                                      + (" (jump)" if near["jump"] else ""),
                         distance=abs(mid - s.cycle.param), within_step=abs(mid - s.cycle.param) <= step))
    return rows


def multipliers(branch, k=3):
    stable = [q for q in branch.points if q.stable]
    picks = [stable[int(i)] for i in np.linspace(0, len(stable) - 1, k)] if stable else []
    rows = []
    for q in picks:
        floq = float(np.log(np.abs(q.multipliers[0])) / q.time)
        long = compute_point("stickslip", dict(FIG28, gamma=q.param), q.point, Settings(transient=200, time=4000,
                                                                                        exponents=2),
                             confirm_cycles=False)
        rows.append(dict(gamma=q.param, floquet_lambda2=floq, average_lambda2=float(long.exponents[1]),
                         average_stderr=float(long.exponents_stderr[1]),
                         difference=abs(floq - float(long.exponents[1]))))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=plain_text(__doc__.split("\n\n")[0]))
    ap.add_argument("--step", type=float, default=5e-4, help="the follow sweeps' step in gamma (default 5e-4)")
    ap.add_argument("--max-points", type=int, default=200)
    ap.add_argument("--docs", default=str(ROOT / "docs" / "continuation.md"))
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    print(bc.machine_note())
    a_rows = checks()
    a_keys = ["case", "quantity", "ours", "reference", "source", "error", "cpu_s"]
    print("\nA. Checks against independent truth")
    print(_table(a_rows, a_keys))
    br, cpu, wall, n_dir = fig28_branch(a.max_points)
    evals = [len(q.residuals) for q in br.points[1:]]
    b_rows = [dict(item="points (up + down)", value=f"{n_dir[0]} + {n_dir[1]}"),
              dict(item="CPU s, one process (both directions)", value=f"{cpu:.1f}"),
              dict(item="wall s", value=f"{wall:.1f}"),
              dict(item="CPU s per point", value=f"{cpu / max(len(br.points), 1):.3f}"),
              dict(item="corrector evaluations per point (mean, max)", value=f"{np.mean(evals):.2f}, {max(evals)}"),
              dict(item="gamma covered", value=f"{min(q.param for q in br.points):.5f} .. "
                                                f"{max(q.param for q in br.points):.5f}"),
              dict(item="why it ended", value=br.stop)]
    s_rows = [dict(kind=s.kind, gamma=s.cycle.param, bracket=s.bracket, period_time=s.cycle.time, note=s.note)
              for s in br.specials]
    print("\nB. Fig. 28 family, period-3 cycle from gamma = 0.185")
    print(_table(b_rows, ["item", "value"]))
    print(_table(s_rows, ["kind", "gamma", "bracket", "period_time", "note"]))
    with tempfile.TemporaryDirectory() as work:
        events, sweep_wall, n = follow_sweep(a.step, work)
    c_rows = match(br, events, a.step)
    print(f"\nC. Follow sweeps (up and down, {n} points, step {a.step:g}, {sweep_wall:.0f} s): stability changes "
          "of the branch against the sweeps' changes")
    print(_table(c_rows, ["special", "gamma", "sweep", "sweep_change", "distance", "within_step"]))
    d_rows = multipliers(br)
    print("\nD. Floquet exponent of the leading nontrivial multiplier against lambda2 of a long average")
    print(_table(d_rows, ["gamma", "floquet_lambda2", "average_lambda2", "average_stderr", "difference"]))
    bc.write_csv(OUT / "continuation_checks.csv", a_rows, a_keys)
    bc.write_csv(OUT / "continuation_specials.csv", s_rows, list(s_rows[0]) if s_rows else ["kind"])
    bc.write_csv(OUT / "continuation_follow.csv", c_rows, list(c_rows[0]) if c_rows else ["special"])
    bc.write_csv(OUT / "continuation_multipliers.csv", d_rows, list(d_rows[0]) if d_rows else ["gamma"])
    md = ["# Continuation of cycles: checks and cost", "",
          f"Generated by `python benchmarks/continuation.py` on {time.strftime('%Y-%m-%d %H:%M')} "
          f"({bc.machine_note()}); the script's docstring defines every table, the raw numbers are in "
          "`benchmarks/out/continuation_*.csv`.", "",
          "`stickslip continue` continues a cycle in one parameter by pseudo-arclength on the shooting "
          "formulation (the fixed point of the p-th return map to the section; Jacobian from the monodromy, "
          "the parameter derivative by central differences), with the step halved on a failed or jumping "
          "corrector and grown after a fast one. Along the branch the test functions of folds (the tangent's "
          "parameter component), period doublings (det(I + A)) and Neimark-Sacker points (prod (mu_i mu_j - 1)) "
          "are watched; a sign change is located by the Illinois method along the arclength. At a period "
          "doubling the doubled branch is entered along the eigenvector of -1 (the doubled map's branch point). "
          "Folds and period doublings are continued in two parameters on the cycle condition with "
          "det(A -+ I) = 0 (`--param2`). In the exact model a change of the number of stick phases a mass has "
          "in a period is a discontinuity-induced bifurcation (grazing-sliding): located by bisection and "
          "reported, and the branch goes on beyond it. CPU times exclude the kernels' loading (a warm-up "
          "call first).", "",
          "## A. Checks against independent truth", "",
          _table(a_rows, a_keys, True), "",
          "## B. The Fig. 28 family: cost of a branch", "",
          "The period-3 cycle at gamma = 0.185 (xi2 = 0.7, the smoothed law at eps = 1e3, default tolerances) "
          f"continued both ways, at most {a.max_points} points each, on one core:", "",
          _table(b_rows, ["item", "value"], True), "",
          _table(s_rows, ["kind", "gamma", "bracket", "period_time", "note"], True), "",
          "## C. Against the follow-mode sweeps", "",
          f"The same family swept in follow mode up and down ({n} points, step {a.step:g}, transient 500, "
          f"time 500, {sweep_wall:.0f} s wall on one process). Each special point where the branch changes "
          "stability, against the nearest change of the followed attractor (its period, or a jump of its "
          "section points):", "",
          _table(c_rows, ["special", "gamma", "sweep", "sweep_change", "distance", "within_step"], True), "",
          "The special points where stability does not change (a fold between two unstable parts, a doubling "
          "of an unstable cycle) have no attractor to show them; the branch diagram draws them "
          "(`stickslip continue --plot --over ATLAS`).", "",
          "## D. Multipliers against long averages", "",
          _table(d_rows, ["gamma", "floquet_lambda2", "average_lambda2", "average_stderr", "difference"], True), ""]
    Path(a.docs).write_text("\n".join(md))
    print(f"\nwrote {a.docs}")


if __name__ == "__main__":
    main()
